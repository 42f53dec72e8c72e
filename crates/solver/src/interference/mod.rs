//! Interference over a run: will the links, as they are built, pass each other?
//!
//! Each moving link is a shape on a layer (see [`geometry`]): a bar a capsule of its width along
//! its two joints, a plate its outline through its joints rounded by half its width; each pin is a
//! disc of the pin's radius that passes through every layer from the lowest to the highest of the
//! bodies it joins (the ground is layer 0, so a ground pivot rises from the frame). Two links on
//! one layer that share no joint must keep clear of each other, and a pin must keep clear of every
//! link of a layer it passes through that it does not join.
//!
//! For each such pair the least clearance over the run is found — sampled at every step, then
//! refined between the steps beside the least by golden-section search on the drivers' values (the
//! mechanism solved at each, continuing the branch) — with where it happens (step, drivers,
//! points); and the first contact, where the clearance first falls to zero, located between the two
//! steps that bracket it by bisection to 10⁻¹² of that step's travel.
//!
//! Defaults are those a person would use: widths and pin radii as the sketcher draws them, and
//! layers by a greedy colouring of the links, so that links sharing a pin are on different layers.
//!
//! Sliders: a slider's joint rides on its carrier, so its link and the carrier meet there (they are
//! never checked as a pair, and take different layers). At the joint is the slider's block, a
//! rectangle along the rail (its length and width as drawn, or the file's), which passes through
//! the layers of the bodies it joins like a pin and must keep clear of every other link of those
//! layers. The rail is its carrier (or the frame) and is not a shape of its own.

pub mod geometry;
mod layers;

pub use layers::{Suggestion, suggest_layers};

use glam::DVec2;

use crate::format::Shapes;
use crate::{Body, Branching, DriverValue, Mechanism, State};

/// A bar's width as drawn, × the mechanism's size.
pub const DRAWN_WIDTH: f64 = 0.044;
/// A pin's radius as drawn, × the mechanism's size.
pub const DRAWN_PIN_RADIUS: f64 = 0.0121;
/// A slider block's length along its rail and width across it as drawn, × the mechanism's size.
pub const DRAWN_BLOCK: [f64; 2] = [0.12, 0.07];

/// A shape: a link (by body index) or a pin (by joint index).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// A moving link, by its index in [`crate::LoopSystem::bodies`].
    Link(usize),
    /// A pin, by its joint's index.
    Pin(usize),
    /// A slider's block, by its joint's index.
    Block(usize),
}

/// A slider's block as built: a rectangle centred on its joint along the slider's vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockShape {
    /// Its joint.
    pub joint: usize,
    /// The slider's vector (its angle is the rail's direction).
    pub vector: usize,
    /// Half its length along the rail and half its width across.
    pub half: DVec2,
}

/// A link as built.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkShape {
    /// Its index among the bodies.
    pub body: usize,
    /// Its joints (the core's points, in outline order).
    pub joints: Vec<usize>,
    /// Its joints and the sliders' joints that ride on it (the joints it meets others at).
    pub meets: Vec<usize>,
    /// Half its width.
    pub radius: f64,
    /// Its layer (1 and up).
    pub layer: u32,
}

/// A pin as built.
#[derive(Debug, Clone, PartialEq)]
pub struct PinShape {
    /// Its joint.
    pub joint: usize,
    /// Its boss's radius.
    pub radius: f64,
    /// The bodies it joins (indices among the bodies; the ground is 0).
    pub bodies: Vec<usize>,
    /// The layers it passes through, lowest to highest.
    pub span: (u32, u32),
}

/// What is wrong with a file's shapes.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShapeError {
    /// A width or radius that is not a positive number.
    #[error("shapes: {item}: {value} is not a positive length")]
    Length {
        /// The item (`width`, `pin_radius`, `links.L3.width`).
        item: String,
        /// Its value.
        value: f64,
    },
    /// A layer that is not a whole number from 1.
    #[error("shapes: links.{link}.layer: {value} is not a whole number from 1 (the ground is layer 0)")]
    Layer {
        /// The link.
        link: String,
        /// Its value.
        value: f64,
    },
    /// A link the sketch does not have.
    #[error("shapes: links.{0}: the sketch has no moving link of that id")]
    NoLink(String),
}

/// The shapes of a mechanism as built.
#[derive(Debug, Clone, PartialEq)]
pub struct Build {
    /// The bodies (ground first), as [`crate::LoopSystem::bodies`] lists them.
    pub bodies: Vec<Body>,
    /// Its moving links.
    pub links: Vec<LinkShape>,
    /// Its pins.
    pub pins: Vec<PinShape>,
    /// Its sliders' blocks.
    pub blocks: Vec<BlockShape>,
    /// The sliders' joints, with the body that carries each (the ground is 0): a slider's pin
    /// joins its carrier through the block.
    pub riding: Vec<(usize, usize)>,
}

fn positive(item: &str, value: f64) -> Result<f64, ShapeError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ShapeError::Length {
            item: item.into(),
            value,
        })
    }
}

impl Build {
    /// The shapes of `m` from `shapes` (the file's, or none for the defaults).
    ///
    /// # Errors
    /// When a width or radius is not positive, a layer not a whole number from 1, or a link named
    /// that the mechanism does not have ([`ShapeError`]).
    pub fn new(m: &Mechanism, shapes: Option<&Shapes>) -> Result<Build, ShapeError> {
        let sys = m.system();
        let size = sys.size();
        let empty = Shapes::default();
        let s = shapes.unwrap_or(&empty);
        let width = s
            .width
            .map(|w| positive("width", w))
            .transpose()?
            .unwrap_or(DRAWN_WIDTH * size);
        let pin =
            (s.pin_radius.map(|r| positive("pin_radius", r)).transpose()?).unwrap_or(DRAWN_PIN_RADIUS * size);
        let bodies = sys.bodies();
        for name in s.links.keys() {
            if !bodies.iter().skip(1).any(|b| &b.name == name) {
                return Err(ShapeError::NoLink(name.clone()));
            }
        }
        // The sliders' joints, by the body that carries them (the ground is 0).
        let riding: Vec<(usize, usize)> = (sys.vectors.iter())
            .filter_map(|v| match &v.role {
                crate::system::Role::Slider { on, .. } => {
                    let carrier = match on {
                        Some(id) => bodies.iter().position(|b| &b.name == id)?,
                        None => 0,
                    };
                    Some((carrier, v.to?.0))
                }
                _ => None,
            })
            .collect();
        let mut links: Vec<LinkShape> = Vec::new();
        for (k, b) in bodies.iter().enumerate().skip(1) {
            let given = s.links.get(&b.name);
            let w = match given.and_then(|l| l.width) {
                Some(w) => positive(&format!("links.{}.width", b.name), w)?,
                None => width,
            };
            let layer = match given.and_then(|l| l.layer) {
                Some(v) if v.fract() == 0.0 && (1.0..=f64::from(u16::MAX)).contains(&v) => Some(v as u32),
                Some(v) => {
                    return Err(ShapeError::Layer {
                        link: b.name.clone(),
                        value: v,
                    });
                }
                None => None,
            };
            let mut meets = b.joints.clone();
            for &(c, j) in &riding {
                if c == k && !meets.contains(&j) {
                    meets.push(j);
                }
            }
            links.push(LinkShape {
                body: k,
                joints: b.joints.clone(),
                meets,
                radius: 0.5 * w,
                layer: layer.unwrap_or(0),
            });
        }
        assign_layers(&mut links);
        let pins = pins(&bodies, &links, sys.joints.len(), pin, &riding);
        let block = |item: &str, given: Option<f64>, drawn: f64| -> Result<f64, ShapeError> {
            Ok(0.5
                * given
                    .map(|v| positive(item, v))
                    .transpose()?
                    .unwrap_or(drawn * size))
        };
        let half = DVec2::new(
            block("block_length", s.block_length, DRAWN_BLOCK[0])?,
            block("block_width", s.block_width, DRAWN_BLOCK[1])?,
        );
        // A prismatic pair's block is a link of its own, already a shape.
        let blocks = (sys.vectors.iter().enumerate())
            .filter(|(k, v)| {
                matches!(v.role, crate::system::Role::Slider { .. }) && sys.block_of_slider(*k).is_none()
            })
            .filter_map(|(k, v)| {
                Some(BlockShape {
                    joint: v.to?.0,
                    vector: k,
                    half,
                })
            })
            .collect();
        Ok(Build {
            bodies,
            links,
            pins,
            blocks,
            riding,
        })
    }

    /// The same shapes with the links on `layers` (in the order of [`Build::links`]; see
    /// [`suggest_layers`]), the pins' spans following.
    pub fn with_layers(&self, layers: &[u32]) -> Build {
        let mut links = self.links.clone();
        for (l, &layer) in links.iter_mut().zip(layers) {
            l.layer = layer;
        }
        let radius = self.pins.first().map_or(0.0, |p| p.radius);
        let pins = pins(&self.bodies, &links, self.pins.len(), radius, &self.riding);
        Build {
            bodies: self.bodies.clone(),
            links,
            pins,
            blocks: self.blocks.clone(),
            riding: self.riding.clone(),
        }
    }

    /// The pairs that must keep clear: links on one layer that share no joint, then each pin (a
    /// slider's block in its place) against every link of a layer it passes through that it does
    /// not join.
    pub fn pairs(&self) -> Vec<(Part, Part)> {
        let mut pairs = Vec::new();
        for (i, a) in self.links.iter().enumerate() {
            for b in &self.links[i + 1..] {
                if a.layer == b.layer && !a.meets.iter().any(|j| b.meets.contains(j)) {
                    pairs.push((Part::Link(a.body), Part::Link(b.body)));
                }
            }
        }
        for p in &self.pins {
            let Some(part) = self.part_at(p.joint) else {
                continue;
            };
            for l in &self.links {
                if !p.bodies.contains(&l.body) && (p.span.0..=p.span.1).contains(&l.layer) {
                    pairs.push((part, Part::Link(l.body)));
                }
            }
        }
        pairs
    }

    /// The part at joint `j`: its pin, or a slider's block (none where the block is a link of a
    /// prismatic pair, which is a shape already).
    pub fn part_at(&self, j: usize) -> Option<Part> {
        if !self.slides(j) {
            Some(Part::Pin(j))
        } else if self.blocks.iter().any(|b| b.joint == j) {
            Some(Part::Block(j))
        } else {
            None
        }
    }

    /// Whether joint `j` is a slider's: a block on its carrier, not a pin.
    pub fn slides(&self, j: usize) -> bool {
        self.riding.iter().any(|&(_, r)| r == j)
    }

    /// A part's name: the link's id, or `pin J`.
    pub fn name(&self, m: &Mechanism, part: Part) -> String {
        match part {
            Part::Link(b) => self.bodies[b].name.clone(),
            Part::Pin(j) => format!("pin {}", m.system().joints[j].name),
            Part::Block(j) => {
                let k = self.blocks.iter().find(|b| b.joint == j).map(|b| b.vector);
                match k.map(|k| &m.system().vectors[k].role) {
                    Some(crate::system::Role::Slider { slider, .. }) => format!("block {slider}"),
                    _ => format!("block at {}", m.system().joints[j].name),
                }
            }
        }
    }

    /// The core's points and radius of `part` at `state`.
    fn core(&self, part: Part, state: &State, out: &mut Vec<DVec2>) -> f64 {
        out.clear();
        match part {
            Part::Link(b) => {
                let l = self.links.iter().find(|l| l.body == b);
                out.extend(self.bodies[b].joints.iter().map(|&j| state.joints[j].p));
                l.map_or(0.0, |l| l.radius)
            }
            Part::Pin(j) => {
                out.push(state.joints[j].p);
                self.pins[j].radius
            }
            Part::Block(j) => {
                if let Some(b) = self.blocks.iter().find(|b| b.joint == j) {
                    let along = crate::complex::unit(state.vectors[b.vector].theta);
                    let (u, v) = (b.half.x * along, b.half.y * crate::complex::i_times(along));
                    let c = state.joints[j].p;
                    out.extend([c - u - v, c + u - v, c + u + v, c - u + v]);
                }
                0.0
            }
        }
    }

    /// The clearance of a pair at `state` (negative: they overlap) and the closest points.
    pub fn clearance(
        &self,
        pair: (Part, Part),
        state: &State,
        scratch: &mut [Vec<DVec2>; 2],
    ) -> (f64, DVec2, DVec2) {
        let [a, b] = scratch;
        let ra = self.core(pair.0, state, a);
        let rb = self.core(pair.1, state, b);
        let (d, p, q) = geometry::core_distance(a, b);
        (d - ra - rb, p, q)
    }
}

/// The pins of `joints` joints, each passing through the layers of the bodies it joins (a slider's
/// pin its carrier's too, through the block).
fn pins(
    bodies: &[Body],
    links: &[LinkShape],
    joints: usize,
    radius: f64,
    riding: &[(usize, usize)],
) -> Vec<PinShape> {
    (0..joints)
        .map(|j| {
            let mut at: Vec<usize> = (bodies.iter().enumerate())
                .filter(|(_, b)| b.joints.contains(&j))
                .map(|(k, _)| k)
                .collect();
            for &(c, r) in riding {
                if r == j && !at.contains(&c) {
                    at.push(c);
                }
            }
            let layers = at.iter().map(|&k| layer_of(links, k));
            let span = (layers.clone().min().unwrap_or(0), layers.max().unwrap_or(0));
            PinShape {
                joint: j,
                radius,
                bodies: at,
                span,
            }
        })
        .collect()
}

/// A link's layer (the ground: 0).
fn layer_of(links: &[LinkShape], body: usize) -> u32 {
    links.iter().find(|l| l.body == body).map_or(0, |l| l.layer)
}

/// Gives every link without a layer the lowest layer from 1 that no link sharing a joint with it
/// has (a greedy colouring of the links' graph, in the order of the bodies).
fn assign_layers(links: &mut [LinkShape]) {
    for i in 0..links.len() {
        if links[i].layer != 0 {
            continue;
        }
        let taken: Vec<u32> = (links.iter().enumerate())
            .filter(|(k, l)| *k != i && l.layer != 0 && l.meets.iter().any(|j| links[i].meets.contains(j)))
            .map(|(_, l)| l.layer)
            .collect();
        links[i].layer = (1..).find(|n| !taken.contains(n)).unwrap_or(1);
    }
}

/// Where a pair comes closest, or first touches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Approach {
    /// The step at or after which it happens (between it and the next where located).
    pub step: usize,
    /// The fraction of the way to the next step (0 at a step).
    pub between: f64,
    /// The first driver's value there.
    pub driver: f64,
    /// The clearance there.
    pub clearance: f64,
    /// The closest points, on the first part and on the second.
    pub points: (DVec2, DVec2),
}

/// A pair's clearance over the run.
#[derive(Debug, Clone, PartialEq)]
pub struct Clearance {
    /// The pair.
    pub pair: (Part, Part),
    /// The least clearance and where.
    pub least: Approach,
    /// The first contact, if the clearance falls to zero.
    pub contact: Option<Approach>,
}

/// The run the clearances are found over: its states and the drivers' values at each.
#[derive(Debug, Clone, Copy)]
pub struct Run<'a> {
    /// The states, step 0 first.
    pub states: &'a [State],
    /// The drivers' values at each.
    pub inputs: &'a [Vec<DriverValue>],
}

impl Run<'_> {
    /// The state a fraction `s` of the way from step `k` to the next (solved from step k's state,
    /// continuing its branch, at the drivers' values in between); step k's where it does not solve.
    fn between(&self, m: &Mechanism, k: usize, s: f64, out: &mut State) -> f64 {
        out.clone_from(&self.states[k]);
        let (a, b) = (&self.inputs[k], &self.inputs[(k + 1).min(self.inputs.len() - 1)]);
        let input: Vec<DriverValue> = (a.iter().zip(b))
            .map(|(x, y)| DriverValue {
                value: x.value + s * (y.value - x.value),
                rate: x.rate + s * (y.rate - x.rate),
                accel: x.accel + s * (y.accel - x.accel),
            })
            .collect();
        if m.plan().solve_position(&input, Branching::Nearest, out).is_err() {
            out.clone_from(&self.states[k]);
        }
        input.first().map_or(0.0, |d| d.value)
    }
}

/// The clearance of one pair along a run, at its steps and between them.
struct Along<'a> {
    m: &'a Mechanism,
    build: &'a Build,
    run: Run<'a>,
    pair: (Part, Part),
    state: State,
    scratch: [Vec<DVec2>; 2],
}

impl Along<'_> {
    /// At `between` of the way from step `k` to the next.
    fn at(&mut self, k: usize, between: f64) -> Approach {
        // At a step, its own state; between steps, one solved there.
        let (driver, state) = if between == 0.0 {
            let driver = self
                .run
                .inputs
                .get(k)
                .and_then(|i| i.first())
                .map_or(0.0, |d| d.value);
            (driver, &self.run.states[k])
        } else {
            (self.run.between(self.m, k, between, &mut self.state), &self.state)
        };
        let (clearance, p, q) = self.build.clearance(self.pair, state, &mut self.scratch);
        Approach {
            step: k,
            between,
            driver,
            clearance,
            points: (p, q),
        }
    }

    /// At `u` steps past step `from` (u in [0, steps]).
    fn at_u(&mut self, from: usize, steps: usize, u: f64) -> Approach {
        let k = (u.floor() as usize).min(steps - 1);
        self.at(from + k, u - k as f64)
    }

    /// The least clearance: the least sampled, refined by golden-section search over the steps
    /// beside it.
    fn least(&mut self, sampled: &[Approach]) -> Approach {
        let mut least = sampled
            .iter()
            .copied()
            .fold(sampled[0], |a, b| if b.clearance < a.clearance { b } else { a });
        let n = sampled.len();
        if n < 2 {
            return least;
        }
        let from = least.step.saturating_sub(1).min(n - 2);
        let steps = if least.step == 0 || least.step + 1 >= n {
            1
        } else {
            2
        };
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let (mut lo, mut hi) = (0.0, steps as f64);
        while hi - lo > 1e-12 {
            let (x1, x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
            let (a1, a2) = (self.at_u(from, steps, x1), self.at_u(from, steps, x2));
            for a in [a1, a2] {
                if a.clearance < least.clearance {
                    least = a;
                }
            }
            if a1.clearance < a2.clearance {
                hi = x2;
            } else {
                lo = x1;
            }
        }
        least
    }

    /// The first contact: the first step at which the clearance is zero or less, located by
    /// bisection between it and the step before.
    fn contact(&mut self, sampled: &[Approach], least: &Approach) -> Option<Approach> {
        match sampled.iter().position(|a| a.clearance <= 0.0) {
            Some(0) => Some(sampled[0]),
            Some(k) => {
                let (mut lo, mut hi, mut found) = (0.0, 1.0, sampled[k]);
                while hi - lo > 1e-12 {
                    let mid = 0.5 * (lo + hi);
                    let a = self.at(k - 1, mid);
                    if a.clearance <= 0.0 {
                        (hi, found) = (mid, a);
                    } else {
                        lo = mid;
                    }
                }
                Some(found)
            }
            // Touching only between two steps (found by the refinement).
            None => (least.clearance <= 0.0).then_some(*least),
        }
    }
}

/// Every pair's clearance over `run` (see the module); none for a run without states.
pub fn clearances(m: &Mechanism, build: &Build, run: Run<'_>) -> Vec<Clearance> {
    clearances_of(m, build, run, build.pairs())
}

/// The clearances over `run` of `pairs`.
fn clearances_of(m: &Mechanism, build: &Build, run: Run<'_>, pairs: Vec<(Part, Part)>) -> Vec<Clearance> {
    let Some(first) = run.states.first() else {
        return Vec::new();
    };
    let mut along = Along {
        m,
        build,
        run,
        pair: (Part::Pin(0), Part::Pin(0)),
        state: first.clone(),
        scratch: [Vec::new(), Vec::new()],
    };
    pairs
        .into_iter()
        .map(|pair| {
            along.pair = pair;
            let sampled: Vec<Approach> = (0..run.states.len()).map(|k| along.at(k, 0.0)).collect();
            let least = along.least(&sampled);
            let contact = along.contact(&sampled, &least);
            Clearance { pair, least, contact }
        })
        .collect()
}
