//! Forces on the loop solution: statics and kinetostatics (inverse dynamics). Given a solved state
//! (positions, velocities, accelerations), the Newton–Euler equations of every moving body
//!
//!   Σ F = m a_G,   Σ M_G = I_G α,
//!
//! are linear in the unknown forces: at every pin the force it exerts on each body there (the pin is
//! massless: the forces on it, from the bodies, from loads and springs at it and from extensible links
//! ending at it, sum to zero, so one body's share is the rest's negative — the ground's is never
//! written), at every slider the normal force N and moment M its carrier exerts on its block (a
//! massless block at the sliding joint, or the link that is its block), and every driver's effort: a
//! torque from the ground on an angle-driven link, a force along a length-driven slider or
//! extensible link (whose axial force is otherwise zero: an undriven telescoping link carries none).
//! Friction is not modelled. The equations are assembled per step into one square system, whose
//! structure (which unknown enters which equation) is found once ([`ForcePlan::new`]), and solved
//! by LU with partial pivoting; a singular system is a redundant (over-constrained) set of joints.
//!
//! Statics is the same with the inertia terms off. The mass properties, gravity, loads and springs
//! are the file's `dynamics` (see [`Dynamics`]).

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::complex::cross;
use crate::error::ModelError;
use crate::model::check_number;
use crate::state::State;
use crate::system::{DriverTarget, LoopSystem, Role, VarKind};

/// The dynamics of a mechanism file, in either form: mass properties of its links, gravity, loads
/// and springs.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dynamics {
    /// Gravity, in file units per s² (for example `[0, -9.81]` with lengths in metres).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<[f64; 2]>,
    /// The links' masses (a link not listed is massless).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub masses: Vec<MassSpec>,
    /// Forces at joints and torques on links.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub loads: Vec<LoadSpec>,
    /// Linear springs between two joints.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub springs: Vec<SpringSpec>,
}

/// A link's mass properties.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassSpec {
    /// The link (its id, or a loop-form body's name).
    pub link: String,
    /// Its mass.
    pub mass: f64,
    /// Its centre of mass where it is in the sketch (default: the centroid of its joints).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub com: Option<[f64; 2]>,
    /// Its moment of inertia about the centre of mass (default: a slender bar's m·L²/12 for a
    /// binary link, a uniform plate's for a plate: the polar second moment of its joints' polygon,
    /// moved to the centre of mass).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<f64>,
}

/// A load: a force at a joint (fixed in the ground's frame), or a torque on a link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadSpec {
    /// Optional id, for outputs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<String>,
    /// The joint a force acts at.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint: Option<String>,
    /// The force, `[fx, fy]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force: Option<[f64; 2]>,
    /// The link a torque acts on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link: Option<String>,
    /// The torque, counter-clockwise positive.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque: Option<f64>,
}

/// A linear spring between two joints: it pulls them together with k·(l − l₀) when stretched.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringSpec {
    /// Its id.
    pub id: String,
    /// One end's joint.
    pub from: String,
    /// The other end's joint.
    pub to: String,
    /// Its stiffness (force per length).
    pub stiffness: f64,
    /// Its free length (default: the distance in the sketch, so it is relaxed there).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub free_length: Option<f64>,
}

/// The most unknown forces a plan solves: its dense system per step holds their square (3 000
/// unknowns: 72 MB, a thousand moving bodies).
pub const MAX_UNKNOWNS: usize = 3_000;

/// Why forces cannot be found for a mechanism.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ForceError {
    /// A name in `dynamics` is not in the mechanism, or a value is bad.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The equations and the unknown forces do not match in number.
    #[error(
        "the force equations ({equations}: three per moving body) and the unknown forces ({unknowns}: two per pin between bodies, two per slider, one per driver) differ: {why}"
    )]
    Count {
        /// Equations.
        equations: usize,
        /// Unknowns.
        unknowns: usize,
        /// What makes them differ, as far as it is known.
        why: String,
    },
    /// The mechanism has more unknown forces than [`MAX_UNKNOWNS`].
    #[error("the force equations have {0} unknowns, more than the {MAX_UNKNOWNS} nbar solves")]
    TooLarge(usize),
    /// The force system is singular at this state: redundant constraints (a joint that adds no
    /// freedom the others do not remove), or a pose where a driver cannot move the mechanism.
    #[error(
        "the force system is singular at this pose: redundant (over-constrained) joints, or a driver at a dead centre"
    )]
    Singular,
    /// A driver that forces cannot be given to: an open chain's end driven along a path (the
    /// actuators are at its joints).
    #[error("driver `{0}` drives an open chain's end: forces need the chain's joints driven")]
    EndDriver(String),
}

/// A body whose equations are written: a link with its mass properties, or a massless slider block.
#[derive(Debug, Clone, PartialEq)]
struct EqBody {
    name: String,
    /// The vector whose angle is the body's (for its frame and rates); `None` for a block.
    reference: Option<usize>,
    /// A block's joint (its centre).
    joint: Option<usize>,
    /// The slider vector a block's angle is that of.
    slider: Option<usize>,
    /// The centre of mass in the body's frame (see [`crate::Body::point`]).
    com: DVec2,
    mass: f64,
    inertia: f64,
}

/// A pin: the joint, the sides there, which side takes the rest (`reference`: `None` for the ground)
/// and the first unknown column of the other body sides.
#[derive(Debug, Clone, PartialEq)]
struct Pin {
    joint: usize,
    bodies: Vec<(usize, Option<usize>)>,
    struts: Vec<(usize, f64)>,
    reference: Option<usize>,
    /// Whether its equilibrium is written as two equations of its own (struts only).
    own_rows: Option<usize>,
}

/// A slider's pair forces: its vector, its block and carrier (equation bodies, `None` for the
/// ground), and its columns (normal force, moment, and the driver's force when driven).
#[derive(Debug, Clone, PartialEq)]
struct SliderPair {
    vector: usize,
    joint: usize,
    block: usize,
    carrier: Option<usize>,
    normal: usize,
    moment: usize,
    driven: Option<usize>,
}

/// An extensible link: its vector and the column of its axial force when driven.
#[derive(Debug, Clone, PartialEq)]
struct Strut {
    vector: usize,
    driven: Option<usize>,
}

/// The forces of one state.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Forces {
    /// Each driver's effort, in the system's driver order: a torque (angle drivers), a force
    /// (length drivers; positive pushes the slider along its line, or extends the link).
    pub efforts: Vec<f64>,
    /// The force each pin exerts on each body at it: (joint, body, force), the body `None` for the
    /// ground's share (see [`ForcePlan::body_name`]).
    pub reactions: Vec<(usize, Option<usize>, DVec2)>,
    /// Each slider's normal force and moment on its block, by slider vector.
    pub sliders: Vec<(usize, f64, f64)>,
    /// Each spring's tension (positive when stretched).
    pub springs: Vec<f64>,
    /// The power the drivers put in (Σ effort · rate).
    pub input_power: f64,
    /// The kinetic energy.
    pub kinetic_energy: f64,
    /// The solve's working memory, kept between steps so that a step allocates nothing.
    work: Work,
}

/// The buffers of one solve: the matrix and right-hand side, the pivots, each body's kinematics and
/// each joint's load.
#[derive(Debug, Clone, Default, PartialEq)]
struct Work {
    a: Vec<f64>,
    rhs: Vec<f64>,
    piv: Vec<usize>,
    kin: Vec<([DVec2; 3], f64, f64)>,
    at_joint: Vec<DVec2>,
}

/// The plan of a mechanism's force equations, built once.
#[derive(Debug, Clone, PartialEq)]
pub struct ForcePlan {
    bodies: Vec<EqBody>,
    pins: Vec<Pin>,
    sliders: Vec<SliderPair>,
    struts: Vec<Strut>,
    /// Angle drivers: (driver index, equation body, column).
    torques: Vec<(usize, usize, usize)>,
    /// Driver index → column of its effort.
    effort_column: Vec<usize>,
    gravity: DVec2,
    /// Loads at joints: (joint, force); torques on bodies: (body, torque).
    joint_loads: Vec<(usize, DVec2)>,
    torque_loads: Vec<(usize, f64)>,
    /// Springs: (from, to, stiffness, free length).
    springs: Vec<(usize, usize, f64, f64)>,
    n: usize,
    /// The moment rows are divided by this length (the mechanism's size), so that both kinds of
    /// row have entries of one magnitude.
    scale: f64,
    /// Whether the inertia terms are on (kinetostatics) or off (statics).
    pub inertial: bool,
}

/// The polar second moment about its centroid of the polygon `pts` (counter-clockwise or not),
/// per unit area, and its centroid and area: J = Σ (xᵢyᵢ₊₁ − xᵢ₊₁yᵢ)(xᵢ² + xᵢxᵢ₊₁ + xᵢ₊₁² + yᵢ² + yᵢyᵢ₊₁ + yᵢ₊₁²)/12.
fn polygon_inertia(pts: &[DVec2]) -> Option<(f64, DVec2, f64)> {
    let n = pts.len();
    let (mut area2, mut c, mut j) = (0.0, DVec2::ZERO, 0.0);
    for k in 0..n {
        let (p, q) = (pts[k], pts[(k + 1) % n]);
        let w = cross(p, q);
        area2 += w;
        c += w * (p + q);
        j += w * (p.x * p.x + p.x * q.x + q.x * q.x + p.y * p.y + p.y * q.y + q.y * q.y);
    }
    if area2.abs() < 1e-300 {
        return None;
    }
    let area = area2 / 2.0;
    let centroid = c / (3.0 * area2);
    // About the origin, then moved to the centroid (parallel axes).
    let j_origin = j / 12.0;
    let j_c = j_origin - area * centroid.length_squared();
    Some(((j_c / area).abs(), centroid, area.abs()))
}

/// The convex hull of points, counter-clockwise (monotone chain): a plate's outline.
fn convex_hull(pts: &[DVec2]) -> Vec<DVec2> {
    let mut p = pts.to_vec();
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let mut hull: Vec<DVec2> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(
                    hull[hull.len() - 1] - hull[hull.len() - 2],
                    q - hull[hull.len() - 2],
                ) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

impl ForcePlan {
    /// The force equations of `system` with `dynamics` (gravity, masses, loads, springs): which
    /// unknowns enter which body's equations. Statics when `inertial` is false.
    ///
    /// # Errors
    /// When `dynamics` names what the mechanism lacks or holds a bad value, a driver is an end's, or
    /// the equations and unknowns differ in number.
    pub fn new(system: &LoopSystem, dynamics: &Dynamics, inertial: bool) -> Result<ForcePlan, ForceError> {
        let seed = |j: usize| system.joints[j].seed;
        // Equation bodies: links (not extensible), then massless slider blocks.
        let mut bodies: Vec<EqBody> = Vec::new();
        let mut struts: Vec<Strut> = Vec::new();
        let all = system.bodies();
        for b in all.iter().filter(|b| b.name != "ground") {
            let reference = b.reference;
            if reference.is_some_and(|r| matches!(system.vectors[r].role, Role::Extensible { .. })) {
                struts.push(Strut {
                    vector: reference.unwrap_or_default(),
                    driven: None,
                });
                continue;
            }
            bodies.push(EqBody {
                name: b.name.clone(),
                reference,
                joint: None,
                slider: None,
                com: DVec2::ZERO,
                mass: 0.0,
                inertia: 0.0,
            });
        }
        let body_index = |name: &str, bodies: &[EqBody]| bodies.iter().position(|b| b.name == name);
        // Mass properties.
        for (k, m) in dynamics.masses.iter().enumerate() {
            let item = format!("mass of `{}`", m.link);
            if dynamics.masses[..k].iter().any(|x| x.link == m.link) {
                return Err(ModelError::DuplicateId {
                    kind: "link in dynamics.masses",
                    id: m.link.clone(),
                }
                .into());
            }
            let mass = check_number(&item, "mass", m.mass)?;
            if mass < 0.0 {
                return Err(ModelError::BadValue {
                    item,
                    field: "mass",
                    message: "must not be negative".into(),
                }
                .into());
            }
            let Some(e) = body_index(&m.link, &bodies) else {
                return Err(ModelError::UnknownId {
                    kind: "moving rigid link",
                    id: m.link.clone(),
                    referrer: "dynamics.masses".into(),
                }
                .into());
            };
            let Some(body) = all.iter().find(|b| b.name == m.link) else {
                continue;
            };
            let pts: Vec<DVec2> = body.joints.iter().map(|&j| seed(j)).collect();
            let centroid = pts.iter().copied().sum::<DVec2>() / pts.len().max(1) as f64;
            let com = match m.com {
                Some([x, y]) => DVec2::new(check_number(&item, "com", x)?, check_number(&item, "com", y)?),
                None => centroid,
            };
            let inertia = match m.inertia {
                Some(i) => check_number(&item, "inertia", i)?,
                None if pts.len() == 2 => mass * (pts[1] - pts[0]).length_squared() / 12.0,
                None => {
                    let hull = convex_hull(&pts);
                    match polygon_inertia(&hull) {
                        Some((per_area, c, _)) => mass * (per_area + (c - com).length_squared()),
                        None => 0.0,
                    }
                }
            };
            // The centre of mass in the body's frame, from the sketch.
            let eb = &mut bodies[e];
            eb.mass = mass;
            eb.inertia = inertia;
            eb.com = match eb.reference {
                Some(r) => {
                    let v = &system.vectors[r];
                    let origin = v.from.map_or(DVec2::ZERO, seed);
                    crate::complex::mul_conj(com - origin, crate::complex::unit(v.seed_theta))
                }
                None => com,
            };
        }
        // Slider blocks: massless bodies at the sliding joint unless a link is the block.
        let mut sliders = Vec::new();
        for (k, v) in system.vectors.iter().enumerate() {
            let Role::Slider { slider, on } = &v.role else {
                continue;
            };
            let Some(joint) = v.to else { continue };
            let block = match system.block_of_slider(k).and_then(|b| body_index(&b, &bodies)) {
                Some(b) => b,
                None => {
                    bodies.push(EqBody {
                        name: format!("{slider} block"),
                        reference: None,
                        joint: Some(joint),
                        slider: Some(k),
                        com: DVec2::ZERO,
                        mass: 0.0,
                        inertia: 0.0,
                    });
                    bodies.len() - 1
                }
            };
            let carrier = on.as_deref().and_then(|c| body_index(c, &bodies));
            sliders.push(SliderPair {
                vector: k,
                joint,
                block,
                carrier,
                normal: 0,
                moment: 0,
                driven: None,
            });
        }
        // Pins: the sides at every joint (bodies and strut ends gathered in one pass each, so that
        // the plan of a large mechanism is linear in its size).
        let joints_of: std::collections::HashMap<&str, &[usize]> = all
            .iter()
            .map(|b| (b.name.as_str(), b.joints.as_slice()))
            .collect();
        let mut body_sides: Vec<Vec<(usize, Option<usize>)>> = vec![Vec::new(); system.joints.len()];
        for (e, b) in bodies.iter().enumerate() {
            match b.joint {
                Some(bj) => body_sides[bj].push((e, None)),
                None => (joints_of
                    .get(b.name.as_str())
                    .into_iter()
                    .flat_map(|js| js.iter()))
                .for_each(|&j| body_sides[j].push((e, None))),
            }
        }
        let mut strut_ends: Vec<Vec<(usize, f64)>> = vec![Vec::new(); system.joints.len()];
        for (s, st) in struts.iter().enumerate() {
            let v = &system.vectors[st.vector];
            if let Some(j) = v.from {
                strut_ends[j].push((s, 1.0));
            }
            if let Some(j) = v.to {
                strut_ends[j].push((s, -1.0));
            }
        }
        let mut pins = Vec::new();
        for (j, (sides, strut_sides)) in body_sides.into_iter().zip(strut_ends).enumerate() {
            let ground = system.joints[j].ground;
            // Every joint with something at it: a joint of one body only still passes its loads on.
            if sides.len() + strut_sides.len() + usize::from(ground) < 1 {
                continue;
            }
            let reference = if ground { None } else { sides.first().map(|s| s.0) };
            pins.push(Pin {
                joint: j,
                bodies: sides,
                struts: strut_sides,
                reference,
                own_rows: None,
            });
        }
        // Columns: each pin's non-reference body sides, then sliders, drivers.
        let mut n = 0;
        for p in &mut pins {
            for side in &mut p.bodies {
                if Some(side.0) != p.reference {
                    side.1 = Some(n);
                    n += 2;
                }
            }
        }
        for s in &mut sliders {
            s.normal = n;
            s.moment = n + 1;
            n += 2;
        }
        let mut torques = Vec::new();
        let mut effort_column = Vec::with_capacity(system.drivers.len());
        for (d, driver) in system.drivers.iter().enumerate() {
            match driver.target {
                DriverTarget::Angle(a) => {
                    let root = system.angles[a].root;
                    let Role::Link { link } = &system.vectors[root].role else {
                        return Err(ForceError::EndDriver(driver.name.clone()));
                    };
                    let Some(e) = body_index(link, &bodies) else {
                        return Err(ForceError::EndDriver(driver.name.clone()));
                    };
                    torques.push((d, e, n));
                }
                DriverTarget::Length(l) => {
                    let root = system.lengths[l].root;
                    if let Some(s) = sliders.iter_mut().find(|s| s.vector == root) {
                        s.driven = Some(n);
                    } else if let Some(st) = struts.iter_mut().find(|s| s.vector == root) {
                        st.driven = Some(n);
                    } else {
                        return Err(ForceError::EndDriver(driver.name.clone()));
                    }
                }
                DriverTarget::Path { .. } => return Err(ForceError::EndDriver(driver.name.clone())),
            }
            effort_column.push(n);
            n += 1;
        }
        if n > MAX_UNKNOWNS {
            return Err(ForceError::TooLarge(n));
        }
        // Rows: three per body, two per pin with no body to take the rest.
        let mut rows = 3 * bodies.len();
        for p in &mut pins {
            if p.reference.is_none() && !system.joints[p.joint].ground {
                p.own_rows = Some(rows);
                rows += 2;
            }
        }
        if rows != n {
            let undriven = (system.angles.iter())
                .filter(|a| {
                    a.kind == VarKind::Unknown && matches!(system.vectors[a.root].role, Role::Virtual { .. })
                })
                .count();
            let why = if undriven > 0 {
                "an open chain's end is free (its chain needs its joints driven and its end unloaded)"
                    .to_string()
            } else if rows > n {
                "more equations than forces: a body is free to move that no driver holds".to_string()
            } else {
                "more forces than equations: redundant joints over-constrain the mechanism".to_string()
            };
            return Err(ForceError::Count {
                equations: rows,
                unknowns: n,
                why,
            });
        }
        // Loads and springs.
        let joint = |id: &str, referrer: &str| {
            system.joint_index(id).ok_or_else(|| {
                ForceError::from(ModelError::UnknownId {
                    kind: "joint",
                    id: id.into(),
                    referrer: referrer.into(),
                })
            })
        };
        let mut joint_loads = Vec::new();
        let mut torque_loads = Vec::new();
        for (k, l) in dynamics.loads.iter().enumerate() {
            let item =
                l.id.as_ref()
                    .map_or_else(|| format!("loads[{k}]"), |id| format!("load `{id}`"));
            match (&l.joint, l.force, &l.link, l.torque) {
                (Some(j), Some([fx, fy]), None, None) => {
                    let f = DVec2::new(
                        check_number(&item, "force", fx)?,
                        check_number(&item, "force", fy)?,
                    );
                    joint_loads.push((joint(j, &item)?, f));
                }
                (None, None, Some(link), Some(t)) => {
                    let Some(e) = body_index(link, &bodies) else {
                        return Err(ModelError::UnknownId {
                            kind: "moving rigid link",
                            id: link.clone(),
                            referrer: item,
                        }
                        .into());
                    };
                    torque_loads.push((e, check_number(&item, "torque", t)?));
                }
                _ => {
                    return Err(ModelError::BadValue {
                        item,
                        field: "load",
                        message: "give a `joint` and a `force`, or a `link` and a `torque`".into(),
                    }
                    .into());
                }
            }
        }
        let mut springs = Vec::new();
        for s in &dynamics.springs {
            let item = format!("spring `{}`", s.id);
            let (a, b) = (joint(&s.from, &item)?, joint(&s.to, &item)?);
            let k = check_number(&item, "stiffness", s.stiffness)?;
            let l0 = match s.free_length {
                Some(l) if check_number(&item, "free_length", l)? < 0.0 => {
                    return Err(ModelError::BadValue {
                        item,
                        field: "free_length",
                        message: "must not be negative".into(),
                    }
                    .into());
                }
                Some(l) => l,
                None => (seed(b) - seed(a)).length(),
            };
            springs.push((a, b, k, l0));
        }
        let g = dynamics.gravity.unwrap_or([0.0, 0.0]);
        Ok(ForcePlan {
            bodies,
            pins,
            sliders,
            struts,
            torques,
            effort_column,
            gravity: DVec2::new(
                check_number("gravity", "x", g[0])?,
                check_number("gravity", "y", g[1])?,
            ),
            joint_loads,
            torque_loads,
            springs,
            n,
            scale: system.size(),
            inertial,
        })
    }

    /// The number of unknown forces (the size of the linear system solved per step).
    pub fn unknowns(&self) -> usize {
        self.n
    }

    /// A body's centre of mass, its acceleration, its angular velocity and acceleration at `state`.
    fn kinematics(&self, system: &LoopSystem, state: &State, e: usize) -> ([DVec2; 3], f64, f64) {
        let b = &self.bodies[e];
        match (b.reference, b.joint) {
            (Some(r), _) => {
                let v = state.vectors[r];
                let origin = system.vectors[r]
                    .from
                    .map(|j| state.joints[j])
                    .unwrap_or_default();
                let d = crate::complex::mul(crate::complex::unit(v.theta), b.com);
                let jd = crate::complex::i_times(d);
                (
                    [
                        origin.p + d,
                        origin.v + v.omega * jd,
                        origin.a + v.alpha * jd - v.omega * v.omega * d,
                    ],
                    v.omega,
                    v.alpha,
                )
            }
            (None, Some(j)) => {
                let s = state.joints[j];
                let (w, al) = b
                    .slider
                    .map_or((0.0, 0.0), |k| (state.vectors[k].omega, state.vectors[k].alpha));
                ([s.p, s.v, s.a], w, al)
            }
            _ => ([DVec2::ZERO; 3], 0.0, 0.0),
        }
    }

    /// Solves the force equations at `state` into `out`.
    ///
    /// # Errors
    /// When the system is singular there (see [`ForceError::Singular`]).
    pub fn solve(&self, system: &LoopSystem, state: &State, out: &mut Forces) -> Result<(), ForceError> {
        let n = self.n;
        let mut work = std::mem::take(&mut out.work);
        let Work {
            a,
            rhs,
            piv,
            kin,
            at_joint,
        } = &mut work;
        a.clear();
        a.resize(n * n, 0.0);
        rhs.clear();
        rhs.resize(n, 0.0);
        piv.resize(n, 0);
        kin.clear();
        kin.extend((0..self.bodies.len()).map(|e| self.kinematics(system, state, e)));
        at_joint.clear();
        at_joint.resize(system.joints.len(), DVec2::ZERO);
        let scale = self.scale;
        let kin = &*kin;
        // Adds a force (per column: its coefficients) acting at point p on body e to e's rows.
        let add_force = |a: &mut [f64], e: usize, p: DVec2, col: usize, dir: DVec2| {
            let g = kin[e].0[0];
            a[(3 * e) * n + col] += dir.x;
            a[(3 * e + 1) * n + col] += dir.y;
            a[(3 * e + 2) * n + col] += cross(p - g, dir) / scale;
        };
        let add_known = |rhs: &mut [f64], e: usize, p: DVec2, f: DVec2| {
            let g = kin[e].0[0];
            rhs[3 * e] -= f.x;
            rhs[3 * e + 1] -= f.y;
            rhs[3 * e + 2] -= cross(p - g, f) / scale;
        };
        // Inertia and gravity.
        for (e, b) in self.bodies.iter().enumerate() {
            let ([_, _, acc], _, alpha) = kin[e];
            let (ma, ia) = if self.inertial {
                (b.mass * acc, b.inertia * alpha)
            } else {
                (DVec2::ZERO, 0.0)
            };
            rhs[3 * e] += ma.x - b.mass * self.gravity.x;
            rhs[3 * e + 1] += ma.y - b.mass * self.gravity.y;
            rhs[3 * e + 2] += ia / scale;
        }
        for &(e, t) in &self.torque_loads {
            rhs[3 * e + 2] -= t / scale;
        }
        // The loads and springs at each joint, on its pin.
        for &(j, f) in &self.joint_loads {
            at_joint[j] += f;
        }
        out.springs.clear();
        for &(p, q, k, l0) in &self.springs {
            let d = state.joints[q].p - state.joints[p].p;
            let l = d.length();
            let tension = k * (l - l0);
            let u = if l > 0.0 { d / l } else { DVec2::ZERO };
            at_joint[p] += tension * u;
            at_joint[q] -= tension * u;
            out.springs.push(tension);
        }
        // Pins: the reference side takes the load at the pin, the struts' pulls and minus the others.
        for pin in &self.pins {
            let p = state.joints[pin.joint].p;
            for &(e, col) in &pin.bodies {
                if let Some(c) = col {
                    add_force(a, e, p, c, DVec2::X);
                    add_force(a, e, p, c + 1, DVec2::Y);
                }
            }
            let strut_pull = |s: usize, sign: f64| {
                let v = state.vectors[self.struts[s].vector];
                sign * crate::complex::unit(v.theta)
            };
            match (pin.reference, pin.own_rows) {
                (Some(r), _) => {
                    add_known(rhs, r, p, at_joint[pin.joint]);
                    for &(e, col) in &pin.bodies {
                        if let (Some(c), true) = (col, e != r) {
                            add_force(a, r, p, c, -DVec2::X);
                            add_force(a, r, p, c + 1, -DVec2::Y);
                        }
                    }
                    for &(s, sign) in &pin.struts {
                        if let Some(c) = self.struts[s].driven {
                            add_force(a, r, p, c, strut_pull(s, sign));
                        }
                    }
                }
                (None, Some(row)) => {
                    // Σ strut pulls + load = 0 at a pin between extensible links only.
                    for &(s, sign) in &pin.struts {
                        if let Some(c) = self.struts[s].driven {
                            let u = strut_pull(s, sign);
                            a[row * n + c] += u.x;
                            a[(row + 1) * n + c] += u.y;
                        }
                    }
                    rhs[row] -= at_joint[pin.joint].x;
                    rhs[row + 1] -= at_joint[pin.joint].y;
                }
                (None, None) => {}
            }
        }
        // Sliders: N along the normal and M on the block, their negatives on the carrier; a driven
        // slider's force along its line.
        for s in &self.sliders {
            let u = crate::complex::unit(state.vectors[s.vector].theta);
            let nrm = crate::complex::i_times(u);
            let p = state.joints[s.joint].p;
            add_force(a, s.block, p, s.normal, nrm);
            a[(3 * s.block + 2) * n + s.moment] += 1.0 / scale;
            if let Some(c) = s.carrier {
                add_force(a, c, p, s.normal, -nrm);
                a[(3 * c + 2) * n + s.moment] -= 1.0 / scale;
            }
            if let Some(col) = s.driven {
                add_force(a, s.block, p, col, u);
                if let Some(c) = s.carrier {
                    add_force(a, c, p, col, -u);
                }
            }
        }
        for &(_, e, col) in &self.torques {
            a[(3 * e + 2) * n + col] += 1.0 / scale;
        }
        if n > 0 && !crate::block::lu_factor(n, a, piv) {
            out.work = work;
            return Err(ForceError::Singular);
        }
        if n > 0 {
            crate::block::lu_solve(n, a, piv, rhs);
        }
        let x = &*rhs;
        // The results, with each reference side's share.
        out.efforts.clear();
        out.efforts.extend(self.effort_column.iter().map(|&c| x[c]));
        out.reactions.clear();
        for pin in &self.pins {
            let mut rest = at_joint[pin.joint];
            for &(s, sign) in &pin.struts {
                if let Some(c) = self.struts[s].driven {
                    let v = state.vectors[self.struts[s].vector];
                    rest += x[c] * sign * crate::complex::unit(v.theta);
                }
            }
            for &(e, col) in &pin.bodies {
                if let Some(c) = col {
                    let f = DVec2::new(x[c], x[c + 1]);
                    rest -= f;
                    out.reactions.push((pin.joint, Some(e), f));
                }
            }
            if pin.own_rows.is_none() && !pin.bodies.is_empty() {
                out.reactions.push((pin.joint, pin.reference, rest));
            }
        }
        out.sliders.clear();
        out.sliders
            .extend(self.sliders.iter().map(|s| (s.vector, x[s.normal], x[s.moment])));
        // Power in, and the kinetic energy.
        out.input_power = 0.0;
        for (d, driver) in system.drivers.iter().enumerate() {
            let rate = match driver.target {
                DriverTarget::Angle(a) => state.angles[a + 1].rate,
                DriverTarget::Length(l) => state.lengths[l + 1].rate,
                DriverTarget::Path { .. } => 0.0,
            };
            out.input_power += out.efforts[d] * rate;
        }
        out.kinetic_energy = (self.bodies.iter().zip(kin))
            .map(|(b, ([_, v, _], w, _))| 0.5 * b.mass * v.length_squared() + 0.5 * b.inertia * w * w)
            .sum();
        out.work = work;
        Ok(())
    }

    /// The power balance's other side at `state`: d(KE)/dt − (the power of gravity, loads and
    /// springs) = Σ m a_G·v_G + I α ω − Σ m g·v_G − Σ F·v_J − Σ τ ω + k(l − l₀) l̇, which the drivers'
    /// power must equal (ideal joints do no work).
    pub fn power_needed(&self, state: &State, system: &LoopSystem) -> f64 {
        let mut p = 0.0;
        for (e, b) in self.bodies.iter().enumerate() {
            let ([_, v, acc], w, al) = self.kinematics(system, state, e);
            if self.inertial {
                p += b.mass * acc.dot(v) + b.inertia * al * w;
            }
            p -= b.mass * self.gravity.dot(v);
        }
        for &(j, f) in &self.joint_loads {
            p -= f.dot(state.joints[j].v);
        }
        for &(e, t) in &self.torque_loads {
            p -= t * self.kinematics(system, state, e).1;
        }
        for &(a, b, k, l0) in &self.springs {
            let d = state.joints[b].p - state.joints[a].p;
            let l = d.length();
            if l > 0.0 {
                let ldot = d.dot(state.joints[b].v - state.joints[a].v) / l;
                p += k * (l - l0) * ldot;
            }
        }
        p
    }

    /// The name of a reaction's body (see [`Forces::reactions`]): a link, a slider's block, or
    /// `ground` for `None`.
    pub fn body_name(&self, body: Option<usize>) -> &str {
        body.map_or("ground", |e| self.bodies[e].name.as_str())
    }

    /// The sides of the reactions [`ForcePlan::solve`] writes, in its order: (joint, body).
    pub fn reaction_names(&self, system: &LoopSystem) -> Vec<(String, String)> {
        let mut out = Vec::new();
        for pin in &self.pins {
            let j = &system.joints[pin.joint].name;
            for &(e, col) in &pin.bodies {
                if col.is_some() {
                    out.push((j.clone(), self.bodies[e].name.clone()));
                }
            }
            if pin.own_rows.is_none() && !pin.bodies.is_empty() {
                out.push((j.clone(), self.body_name(pin.reference).to_string()));
            }
        }
        out
    }
}
