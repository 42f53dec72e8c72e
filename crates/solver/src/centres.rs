//! Instant centres of relative motion: for every pair of rigid bodies (the ground included) the point
//! at which their relative velocity vanishes at one state, and the bodies that have them.
//!
//! Every rigid body m moves with a velocity field v_m(P) = v_m(A) + ω_m J (P − A), where A is any point
//! of the body (here one of its joints, the body's anchor), ω_m its angular velocity and J the quarter
//! turn. Two bodies a and b move alike at P when v_a(P) = v_b(P). With w = v_a(A) − v_b(A), the
//! relative velocity at a's anchor A, and Δω = ω_a − ω_b, that is w + Δω J (P − A) = 0, so (J² = −1)
//!
//! P = A + J w / Δω.
//!
//! When Δω vanishes against |w| the relative motion is a translation and the centre lies at infinity
//! in the direction J w (perpendicular to the relative velocity); when both vanish the bodies do not
//! move relative to each other at this instant and the centre is undefined. Kennedy's theorem (the
//! three centres of any three bodies are collinear) holds for these points: in homogeneous
//! coordinates I_ab ∝ (J w, Δω) is a difference g_a − g_b of per-body vectors, so I_ab − I_ac + I_bc = 0.
//!
//! The bodies are those a user sees plus the ones the model leaves implicit: the ground, each rigid
//! link, each slider's block (it turns with its carrier and carries the sliding joint) and, for an
//! extensible link, its cylinder (at its first joint) and its rod (at its second), which share an
//! angle but slide along each other. A pair that shares a joint has that joint for its centre (a
//! primary centre, of a pin); a block and its carrier have theirs at infinity across the slide.

use glam::DVec2;

use crate::complex::{cross, i_times};
use crate::format::GROUND;
use crate::plan::State;
use crate::system::{LoopSystem, Role};

/// How a body of [`Centres`] arises from the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyKind {
    /// The ground.
    Ground,
    /// A rigid link.
    Link,
    /// The cylinder of an extensible link (its first joint).
    Cylinder,
    /// The rod of an extensible link (its second joint).
    Rod,
    /// The block of a slider, turning with its carrier.
    Block,
}

/// One rigid body for the instant centres.
#[derive(Debug, Clone, PartialEq)]
pub struct CentreBody {
    /// `ground`, the link's id, `L cylinder`/`L rod` for an extensible link L, `S block` for a slider S.
    pub name: String,
    /// How it arises.
    pub kind: BodyKind,
    /// The joints it carries (indices into [`LoopSystem::joints`]); the first is its anchor.
    pub joints: Vec<usize>,
    /// The vector whose angle is the body's (its ω is the body's); for the ground, a vector fixed in
    /// angle (which turns only in an inverted state), `None` when there is none.
    pub angle: Option<usize>,
}

/// Why a pair's centre is known without computing it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Primary {
    /// The two bodies share this joint (a pin): the centre is the joint.
    Pin(usize),
    /// A slider's block and its carrier (this slider vector): the centre is at infinity across the
    /// slide.
    Slide(usize),
}

/// One pair of bodies, `a < b` (indices into [`Centres::bodies`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CentrePair {
    /// The first body.
    pub a: usize,
    /// The second body.
    pub b: usize,
    /// Set when the pair is joined directly.
    pub primary: Option<Primary>,
}

/// Where the instant centre of a pair is at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InstantCentre {
    /// A point of the plane.
    At(DVec2),
    /// At infinity in this direction (a unit vector, up to its sign): the relative motion is a
    /// translation perpendicular to it.
    Infinity(DVec2),
    /// The two bodies do not move relative to each other at this instant.
    Undefined,
}

impl InstantCentre {
    /// Its homogeneous coordinates, scale-free, of unit length: a point P as ((P − c)/s, 1), a point
    /// at infinity in direction d as (d, 0), with c and s a centre and size of the mechanism; `None`
    /// when it is undefined. Two centres are the same point when these agree up to their sign.
    pub fn homogeneous(&self, c: DVec2, s: f64) -> Option<[f64; 3]> {
        let h = match *self {
            InstantCentre::At(p) => {
                let q = (p - c) / s;
                [q.x, q.y, 1.0]
            }
            InstantCentre::Infinity(d) => [d.x, d.y, 0.0],
            InstantCentre::Undefined => return None,
        };
        let n = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
        Some(h.map(|x| x / n))
    }

    /// The point, when it is one.
    pub fn point(&self) -> Option<DVec2> {
        match *self {
            InstantCentre::At(p) => Some(p),
            _ => None,
        }
    }
}

/// A `--centres` list that names no pair.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PairError {
    /// An item is not `A:B` with two different bodies.
    #[error("`{0}` is not a pair of two different bodies: write A:B, each a body's number or name")]
    NotAPair(String),
    /// A body is neither a number nor a name of the mechanism's.
    #[error("`{item}`: no body `{body}`; the bodies are {known}")]
    UnknownBody {
        /// The item.
        item: String,
        /// The body it names.
        body: String,
        /// The bodies, numbered.
        known: String,
    },
}

/// A relative angular velocity smaller than this fraction of |w| / size puts the centre at infinity
/// (further than 10¹⁰ sizes away).
pub const INFINITY_RATIO: f64 = 1e-10;
/// Relative motion below this fraction of the state's fastest motion counts as none.
pub const REST_RATIO: f64 = 1e-12;

/// The bodies of a mechanism and all their pairs, found once; [`Centres::compute`] then gives every
/// pair's centre at a state without allocating.
#[derive(Debug, Clone, PartialEq)]
pub struct Centres {
    /// The bodies, ground first, then links (the cylinder and rod of an extensible link in its place),
    /// then slider blocks.
    pub bodies: Vec<CentreBody>,
    /// Every pair (a, b) with a < b, in order of a then b.
    pub pairs: Vec<CentrePair>,
    size: f64,
}

impl Centres {
    /// The bodies of `system` and their pairs. Bodies with no known joint (a loop-form vector without
    /// joints) cannot be placed and are left out.
    pub fn new(system: &LoopSystem) -> Centres {
        let mut bodies = Vec::new();
        for b in system.bodies() {
            let extensible = b
                .reference
                .is_some_and(|v| matches!(system.vectors[v].role, Role::Extensible { .. }));
            if extensible {
                let v = b.reference.unwrap_or_default();
                for (end, kind, word) in [
                    (system.vectors[v].from, BodyKind::Cylinder, "cylinder"),
                    (system.vectors[v].to, BodyKind::Rod, "rod"),
                ] {
                    if let Some(j) = end {
                        bodies.push(CentreBody {
                            name: format!("{} {word}", b.name),
                            kind,
                            joints: vec![j.0],
                            angle: Some(v),
                        });
                    }
                }
                continue;
            }
            if b.joints.is_empty() {
                continue;
            }
            let kind = if b.angle.is_none() && b.reference.is_none() {
                BodyKind::Ground
            } else {
                BodyKind::Link
            };
            // The ground turns only in an inverted state (seen from another body), where every
            // vector fixed in angle carries its ω.
            let angle = if kind == BodyKind::Ground {
                system
                    .vectors
                    .iter()
                    .position(|v| matches!(v.theta, crate::system::Angle::Fixed(_)))
            } else {
                b.reference
            };
            bodies.push(CentreBody {
                name: b.name.clone(),
                kind,
                joints: b.joints.clone(),
                angle,
            });
        }
        let mut slides = Vec::new();
        for (k, v) in system.vectors.iter().enumerate() {
            if let (Role::Slider { slider, on }, Some(j)) = (&v.role, v.to) {
                let carrier = on.as_deref().unwrap_or(GROUND);
                // A prismatic pair's block is a link already: the slide is its pair with the carrier.
                if let Some(block) = system.block_of_slider(k)
                    && let Some(b) = bodies.iter().position(|x| x.name == block)
                {
                    slides.push((b, carrier.to_string(), k));
                    continue;
                }
                slides.push((bodies.len(), carrier.to_string(), k));
                bodies.push(CentreBody {
                    name: format!("{slider} block"),
                    kind: BodyKind::Block,
                    joints: vec![j.0],
                    angle: Some(k),
                });
            }
        }
        let mut pairs = Vec::with_capacity(bodies.len() * bodies.len().saturating_sub(1) / 2);
        for a in 0..bodies.len() {
            for b in a + 1..bodies.len() {
                let pin = bodies[a]
                    .joints
                    .iter()
                    .find(|j| bodies[b].joints.contains(j))
                    .map(|&j| Primary::Pin(j));
                let slide = slides.iter().find_map(|(block, carrier, k)| {
                    let other = if *block == a {
                        b
                    } else if *block == b {
                        a
                    } else {
                        return None;
                    };
                    (bodies[other].name == *carrier && bodies[other].kind != BodyKind::Block)
                        .then_some(Primary::Slide(*k))
                });
                pairs.push(CentrePair {
                    a,
                    b,
                    primary: pin.or(slide),
                });
            }
        }
        Centres {
            bodies,
            pairs,
            size: system.size(),
        }
    }

    /// The index of the pair of bodies `a` and `b` (in either order).
    pub fn pair_index(&self, a: usize, b: usize) -> Option<usize> {
        let (a, b) = (a.min(b), a.max(b));
        let n = self.bodies.len();
        (a != b && b < n).then(|| a * (2 * n - a - 1) / 2 + (b - a - 1))
    }

    /// The index of the body named `name`.
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }

    /// Body `m`'s anchor (position and velocity) and angular velocity at `state`.
    fn motion(&self, m: usize, state: &State) -> (DVec2, DVec2, f64) {
        let body = &self.bodies[m];
        let j = state.joints[body.joints[0]];
        let omega = body.angle.map_or(0.0, |v| state.vectors[v].omega);
        (j.p, j.v, omega)
    }

    /// The fastest motion of `state`, |v| of a joint or |ω|·size: the scale of "no relative motion".
    fn speed(&self, state: &State) -> f64 {
        let joints = state.joints.iter().map(|j| j.v.length()).fold(0.0, f64::max);
        let turns = state.vectors.iter().map(|v| v.omega.abs()).fold(0.0, f64::max);
        joints.max(turns * self.size)
    }

    /// The centre of pair `pair` at `state`: a primary centre where the pair is joined (the pin's
    /// position; across the slide for a block and its carrier), else by the module's formula.
    pub fn centre(&self, pair: usize, state: &State) -> InstantCentre {
        self.centre_with(pair, state, self.speed(state))
    }

    /// The centre of bodies `a` and `b` by the module's formula from their velocities alone, whatever
    /// joins them.
    pub fn between(&self, a: usize, b: usize, state: &State) -> InstantCentre {
        self.formula(a, b, state, self.speed(state))
    }

    fn centre_with(&self, pair: usize, state: &State, speed: f64) -> InstantCentre {
        let CentrePair { a, b, primary } = self.pairs[pair];
        match primary {
            Some(Primary::Pin(j)) => InstantCentre::At(state.joints[j].p),
            Some(Primary::Slide(k)) => {
                InstantCentre::Infinity(i_times(crate::complex::unit(state.vectors[k].theta)))
            }
            None => self.formula(a, b, state, speed),
        }
    }

    fn formula(&self, a: usize, b: usize, state: &State, speed: f64) -> InstantCentre {
        let (pa, va, wa) = self.motion(a, state);
        let (pb, vb, wb) = self.motion(b, state);
        // b's velocity at a's anchor, then the relative velocity there.
        let w = va - (vb + wb * i_times(pa - pb));
        let dw = wa - wb;
        let rest = REST_RATIO * speed;
        if w.length() <= rest && (dw * self.size).abs() <= rest {
            return InstantCentre::Undefined;
        }
        if (dw * self.size).abs() <= INFINITY_RATIO * w.length() {
            return InstantCentre::Infinity(i_times(w).normalize());
        }
        InstantCentre::At(pa + i_times(w) / dw)
    }

    /// Every pair's centre at `state`, into `out` (resized to the pairs; allocates only when it grows).
    pub fn compute(&self, state: &State, out: &mut Vec<InstantCentre>) {
        let speed = self.speed(state);
        out.clear();
        out.extend((0..self.pairs.len()).map(|k| self.centre_with(k, state, speed)));
    }

    /// The centres of the pairs `pairs` (indices into [`Centres::pairs`]) at `state`, in that order,
    /// into `out` (allocates only when it grows).
    pub fn compute_some(&self, state: &State, pairs: &[usize], out: &mut Vec<InstantCentre>) {
        let speed = self.speed(state);
        out.clear();
        out.extend(pairs.iter().map(|&k| self.centre_with(k, state, speed)));
    }

    /// The pairs named by `spec`: comma-separated items `A:B`, each body by its number (the ground is
    /// 1, as in the labels) or its name; `all` (or an empty spec) for every pair. In the order given,
    /// each once.
    ///
    /// # Errors
    /// A [`PairError`] naming the item that is not a pair of two different known bodies.
    pub fn parse_pairs(&self, spec: &str) -> Result<Vec<usize>, PairError> {
        let spec = spec.trim();
        if spec.is_empty() || spec == "all" {
            return Ok((0..self.pairs.len()).collect());
        }
        let mut out = Vec::new();
        for item in spec.split(',').map(str::trim) {
            let Some((a, b)) = item.split_once(':') else {
                return Err(PairError::NotAPair(item.to_string()));
            };
            let body = |name: &str| -> Result<usize, PairError> {
                let name = name.trim();
                let by_number = name
                    .parse::<usize>()
                    .ok()
                    .filter(|&n| (1..=self.bodies.len()).contains(&n))
                    .map(|n| n - 1);
                by_number
                    .or_else(|| self.body_index(name))
                    .ok_or_else(|| PairError::UnknownBody {
                        item: item.to_string(),
                        body: name.to_string(),
                        known: self
                            .bodies
                            .iter()
                            .enumerate()
                            .map(|(k, b)| format!("{} {}", k + 1, b.name))
                            .collect::<Vec<_>>()
                            .join(", "),
                    })
            };
            let (a, b) = (body(a)?, body(b)?);
            let Some(k) = self.pair_index(a, b) else {
                return Err(PairError::NotAPair(item.to_string()));
            };
            if !out.contains(&k) {
                out.push(k);
            }
        }
        Ok(out)
    }

    /// What pair `pair` is, in words: `ground – coupler`, with `pin A` or `slide s` when it is primary.
    pub fn describe(&self, system: &LoopSystem, pair: usize) -> String {
        let p = self.pairs[pair];
        let names = format!("{} – {}", self.bodies[p.a].name, self.bodies[p.b].name);
        match p.primary {
            Some(Primary::Pin(j)) => format!("{names} (pin {})", system.joints[j].name),
            Some(Primary::Slide(k)) => format!("{names} (slide {})", system.vectors[k].name),
            None => names,
        }
    }

    /// The label of pair `pair`: `I₁₃` with the bodies numbered from 1 (the ground is 1).
    pub fn label(&self, pair: usize) -> String {
        let p = self.pairs[pair];
        let sub = |n: usize| -> String {
            n.to_string()
                .chars()
                .map(|c| char::from_u32(0x2080 + c.to_digit(10).unwrap_or(0)).unwrap_or(c))
                .collect()
        };
        if self.bodies.len() > 9 {
            format!("I{},{}", sub(p.a + 1), sub(p.b + 1))
        } else {
            format!("I{}{}", sub(p.a + 1), sub(p.b + 1))
        }
    }
}

impl Centres {
    /// Kennedy's lines through the centre of pair `pair` at `state`: for every third body c whose
    /// centres with the pair's two bodies are both points, c's index and those two centres, on one
    /// line with the pair's own.
    pub fn kennedy_lines(&self, pair: usize, state: &State) -> Vec<(usize, DVec2, DVec2)> {
        let CentrePair { a, b, .. } = self.pairs[pair];
        let speed = self.speed(state);
        (0..self.bodies.len())
            .filter(|&c| c != a && c != b)
            .filter_map(|c| {
                let ac = self.centre_with(self.pair_index(a, c)?, state, speed).point()?;
                let bc = self.centre_with(self.pair_index(b, c)?, state, speed).point()?;
                Some((c, ac, bc))
            })
            .collect()
    }
}

/// The collinearity of three centres, scale-free: the determinant of their homogeneous coordinates
/// ([`InstantCentre::homogeneous`]), each of unit length. 0 for collinear; at most 1. `None` when a
/// centre is undefined.
pub fn collinearity(centres: [InstantCentre; 3], c: DVec2, s: f64) -> Option<f64> {
    let [r0, r1, r2] = centres.map(|k| k.homogeneous(c, s));
    let rows = [r0?, r1?, r2?];
    let [r0, r1, r2] = rows;
    let det = r0[0] * (r1[1] * r2[2] - r1[2] * r2[1]) - r0[1] * (r1[0] * r2[2] - r1[2] * r2[0])
        + r0[2] * (r1[0] * r2[1] - r1[1] * r2[0]);
    Some(det.abs())
}

/// The intersection of line p + t·d with line q + u·e, or `None` when they are parallel (to 1e-12).
pub fn intersect(p: DVec2, d: DVec2, q: DVec2, e: DVec2) -> Option<DVec2> {
    let den = cross(d, e);
    if den.abs() <= 1e-12 * d.length() * e.length() {
        return None;
    }
    Some(p + d * (cross(q - p, e) / den))
}

impl Centres {
    /// Where a point `p` of the plane at `state` sits in body `m`'s frame (origin its anchor, axes
    /// turned by its angle), and back: [`Centres::to_body`] then [`Centres::from_body`] at another state
    /// carries a point with the body.
    pub fn to_body(&self, m: usize, state: &State, p: DVec2) -> DVec2 {
        let (origin, turn) = self.pose(m, state);
        crate::complex::mul_conj(p - origin, turn)
    }

    /// The point of body `m`'s frame at local coordinates `local`, at `state` (see
    /// [`Centres::to_body`]).
    pub fn from_body(&self, m: usize, state: &State, local: DVec2) -> DVec2 {
        let (origin, turn) = self.pose(m, state);
        origin + crate::complex::mul(local, turn)
    }

    fn pose(&self, m: usize, state: &State) -> (DVec2, DVec2) {
        let body = &self.bodies[m];
        let theta = body.angle.map_or(0.0, |v| state.vectors[v].theta);
        (state.joints[body.joints[0]].p, crate::complex::unit(theta))
    }

    /// The centrodes of pair `pair` over a run (`states`), drawn at `now`: the fixed centrode (the
    /// path of the centre in the first body's frame, carried with that body to its pose at `now`; for
    /// a pair with the ground, the path in the plane) and the moving centrode (the same in the second
    /// body's frame), which touch at the centre at `now` and roll on each other as the mechanism
    /// moves. Each is a list of polylines, broken where the centre is at infinity or undefined, farther
    /// than `reach` from `centre`, or jumps more than half the mechanism's size between two states
    /// (where it passes through infinity).
    pub fn centrodes(
        &self,
        pair: usize,
        states: &[State],
        now: &State,
        centre: DVec2,
        reach: f64,
    ) -> [Vec<Vec<DVec2>>; 2] {
        let CentrePair { a, b, .. } = self.pairs[pair];
        let mut out: [Vec<Vec<DVec2>>; 2] = [Vec::new(), Vec::new()];
        for (side, body) in [a, b].into_iter().enumerate() {
            let mut line: Vec<DVec2> = Vec::new();
            for s in states {
                let point = self
                    .centre(pair, s)
                    .point()
                    .map(|p| self.from_body(body, now, self.to_body(body, s, p)))
                    .filter(|p| (*p - centre).length() <= reach);
                let jump = match (point, line.last()) {
                    (Some(p), Some(q)) => (p - *q).length() > 0.5 * self.size,
                    _ => false,
                };
                if point.is_none() || jump {
                    if line.len() > 1 {
                        out[side].push(std::mem::take(&mut line));
                    }
                    line.clear();
                }
                line.extend(point);
            }
            if line.len() > 1 {
                out[side].push(line);
            }
        }
        out
    }
}
