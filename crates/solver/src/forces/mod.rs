//! Forces on the loop solution: statics and kinetostatics (inverse dynamics). Given a solved state
//! (positions, velocities, accelerations), the Newton–Euler equations of every moving body
//!
//!   Σ F = m a_G,   Σ M_G = I_G α,
//!
//! are linear in the unknown forces: at every pin the force it exerts on each body there (the pin is
//! massless: the forces on it, from the bodies, from loads, springs and dampers at it and from
//! extensible links ending at it, sum to zero, so one body's share is the rest's negative — the
//! ground's is never written), at every slider the normal force N and moment M its carrier exerts on
//! its block (a massless block at the sliding joint, or the link that is its block), and every
//! driver's effort: a torque from the ground on an angle-driven link, a force along a length-driven
//! slider or extensible link (whose axial force is otherwise zero: an undriven telescoping link
//! carries none). Friction is not modelled. The equations are assembled per step into one square
//! system, whose structure (which unknown enters which equation) is found once ([`ForcePlan::new`]),
//! and solved by LU with partial pivoting; a singular system is a redundant (over-constrained) set
//! of joints.
//!
//! Statics is the same with the inertia terms off. The mass properties, gravity, loads, springs and
//! dampers are the file's `dynamics` (see [`Dynamics`]).

mod assemble;
mod build;
mod listing;
mod loads;
mod sparse;

use glam::DVec2;

pub use crate::format::{Attachment, DamperSpec, Dynamics, LoadFrame, LoadSpec, MassSpec, SpringSpec, Table};
pub use build::default_inertia;
pub use listing::{ForceRun, StepForces};

use crate::complex::{cross, i_times, mul, unit};
use crate::error::ModelError;
use crate::format::GROUND;
use crate::state::{JointState, State};
use crate::system::{DriverTarget, LoopSystem};

/// Where an attachment (of a spring or damper) is at `state`: a joint's position, a fixed point, or
/// the point of a link that was at `at` in the sketch, carried with it. `None` when it names what the
/// mechanism lacks.
pub fn attachment_point(system: &LoopSystem, a: &Attachment, state: &State) -> Option<DVec2> {
    match a {
        Attachment::Joint(j) => Some(state.joints.get(system.joint_index(j)?)?.p),
        Attachment::Point { link, at } => {
            let at = DVec2::new(at[0], at[1]);
            let body = system.body(link)?;
            let Some(r) = body.reference else {
                return Some(at);
            };
            let v = &system.vectors[r];
            let origin = v.from.map_or(DVec2::ZERO, |j| system.joints[j].seed);
            let local = crate::complex::mul_conj(at - origin, unit(v.seed_theta));
            Some(body.point(system, state, local)[0])
        }
    }
}

/// The relative tolerance of the power balance every checked solve passes
/// ([`ForcePlan::solve_checked`]): the drivers' power and d(KE)/dt minus the power of gravity,
/// loads, springs and dampers agree to this fraction of the larger (or of 1e-12, near zero).
pub const POWER_TOLERANCE: f64 = 1e-9;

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
    /// freedom the others do not remove), or a pose where a driver cannot move the mechanism. It
    /// names an unknown the equations leave undetermined (one of the dependent set).
    #[error(
        "the force system is singular at this pose: redundant (over-constrained) joints, or a driver at a dead centre ({0} is not determined)"
    )]
    Singular(String),
    /// The solved forces fail the power balance (see [`ForcePlan::power_needed`]): an error, not an
    /// output.
    #[error(
        "the forces fail the power balance: the drivers put in {input:e} where the motion needs {needed:e}"
    )]
    PowerBalance {
        /// The drivers' power.
        input: f64,
        /// The power the motion needs.
        needed: f64,
    },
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
    /// Its angle's unit vector from the state: the angle variable's slot in
    /// [`State::angles`] (none for a fixed angle) and e^{i·offset}, so that a step reads the unit
    /// the kinematics keeps instead of taking a sine and cosine again.
    turn: (Option<usize>, DVec2),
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

/// Where a force acts: on the pin at a joint (shared by the bodies there), at a point of an
/// equation body (in its frame, see [`ForcePlan::point`]), or at a fixed point (on the ground: it
/// moves nothing, but a spring or damper there pulls its other end).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Place {
    Joint(usize),
    Body(usize, DVec2),
    Ground(DVec2),
}

/// What a load is.
#[derive(Debug, Clone, PartialEq)]
enum LoadKind {
    /// A force, fixed in the ground's frame (`turns_with` none) or in a body's (then `f` is in its
    /// frame).
    Force { f: DVec2, turns_with: Option<usize> },
    /// A torque on a body.
    Torque(usize, f64),
    /// A force along a slider's line (index into the sliders), constant or against its travel.
    Along {
        slider: usize,
        force: f64,
        table: Option<Table>,
    },
}

/// A load, where it acts, and its factor against time.
#[derive(Debug, Clone, PartialEq)]
struct Load {
    id: Option<String>,
    place: Place,
    kind: LoadKind,
    time: Option<Table>,
}

/// A spring or a linear damper's two ends; a rotational damper's two bodies (`None`: the ground).
#[derive(Debug, Clone, PartialEq)]
enum Element {
    Spring {
        ends: [Place; 2],
        stiffness: f64,
        free: f64,
    },
    Linear {
        ends: [Place; 2],
        c: f64,
    },
    Rotational {
        bodies: [Option<usize>; 2],
        c: f64,
    },
}

/// The force a pin exerts on one body at it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reaction {
    /// The pin's joint.
    pub joint: usize,
    /// The body (an index of the plan's bodies, [`ForcePlan::body_name`]); `None` for the ground's
    /// share.
    pub body: Option<usize>,
    /// The force on the body.
    pub force: DVec2,
}

/// A slider's normal force and moment on its block (from its carrier).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SliderForce {
    /// The slider's vector.
    pub vector: usize,
    /// The normal force, across the line.
    pub normal: f64,
    /// The moment.
    pub moment: f64,
}

/// The forces of one state.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Forces {
    /// Each driver's effort, in the system's driver order: a torque (angle drivers), a force
    /// (length drivers; positive pushes the slider along its line, or extends the link).
    pub efforts: Vec<f64>,
    /// The force each pin exerts on each body at it (see [`ForcePlan::body_name`]).
    pub reactions: Vec<Reaction>,
    /// Each slider's normal force and moment on its block.
    pub sliders: Vec<SliderForce>,
    /// Each spring's tension (positive when stretched), in the order of `dynamics.springs`.
    pub springs: Vec<f64>,
    /// Each damper's force (linear: positive when it resists extension) or torque (rotational: on
    /// its first link, against the first link's turning relative to the second), in the order of
    /// `dynamics.dampers`.
    pub dampers: Vec<f64>,
    /// The output load's magnitude over the first driver's effort (`dynamics.output`); `None`
    /// without an output, or where the effort is zero.
    pub mechanical_advantage: Option<f64>,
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
    /// The sparse solve's solution, by column, and its pivots' reciprocals.
    x: Vec<f64>,
    inv: Vec<f64>,
}

/// The position, velocity and acceleration of the point `local` of a body in the frame `f`
/// (origin, unit vector of its angle, ω, α): p = o + d, v = v_o + ω i d, a = a_o + α i d − ω² d,
/// d = e^{iθ}·local.
fn point_in(f: (JointState, DVec2, f64, f64), local: DVec2) -> [DVec2; 3] {
    let (o, u, w, al) = f;
    let d = mul(u, local);
    let jd = i_times(d);
    [o.p + d, o.v + w * jd, o.a + al * jd - w * w * d]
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
    loads: Vec<Load>,
    /// Springs, then dampers, in the file's order.
    elements: Vec<Element>,
    /// The index in `loads` of the output load.
    output: Option<usize>,
    n: usize,
    /// The moment rows are divided by this length (the mechanism's size), so that both kinds of
    /// row have entries of one magnitude.
    scale: f64,
    /// Whether the inertia terms are on (kinetostatics) or off (statics).
    pub inertial: bool,
    /// The sparse elimination, found at the first dense solve.
    sparse: std::sync::OnceLock<Option<sparse::Sparse>>,
}

impl ForcePlan {
    /// The number of unknown forces (the size of the linear system solved per step).
    pub fn unknowns(&self) -> usize {
        self.n
    }

    /// A body's frame at `state`: its origin (position, velocity, acceleration), the unit vector
    /// of its angle, its angular velocity and acceleration. A link's origin is its reference
    /// vector's tail and its angle that vector's; a block's, its joint and its slider's line.
    fn frame(&self, system: &LoopSystem, state: &State, e: usize) -> (JointState, DVec2, f64, f64) {
        let b = &self.bodies[e];
        let u = match b.turn {
            (Some(slot), off) => mul(state.angles[slot].unit, off),
            (None, u) => u,
        };
        match (b.reference, b.joint) {
            (Some(r), _) => {
                let v = state.vectors[r];
                let origin = system.vectors[r]
                    .from
                    .map(|j| state.joints[j])
                    .unwrap_or_default();
                (origin, u, v.omega, v.alpha)
            }
            (None, Some(j)) => {
                let v = b.slider.map(|k| state.vectors[k]).unwrap_or_default();
                (state.joints[j], u, v.omega, v.alpha)
            }
            _ => (JointState::default(), DVec2::X, 0.0, 0.0),
        }
    }

    /// The position, velocity and acceleration of the point `local` of body `e` (in its frame):
    /// p = o + d, v = v_o + ω i d, a = a_o + α i d − ω² d with d = e^{iθ} local.
    fn point(&self, system: &LoopSystem, state: &State, e: usize, local: DVec2) -> [DVec2; 3] {
        point_in(self.frame(system, state, e), local)
    }

    /// A body's centre of mass (position, velocity, acceleration), its angular velocity and
    /// acceleration at `state`.
    fn kinematics(&self, system: &LoopSystem, state: &State, e: usize) -> ([DVec2; 3], f64, f64) {
        let f = self.frame(system, state, e);
        (point_in(f, self.bodies[e].com), f.2, f.3)
    }

    /// A place's position and velocity at `state`.
    fn place(&self, system: &LoopSystem, state: &State, p: Place) -> (DVec2, DVec2) {
        match p {
            Place::Joint(j) => (state.joints[j].p, state.joints[j].v),
            Place::Body(e, local) => {
                let [p, v, _] = self.point(system, state, e, local);
                (p, v)
            }
            Place::Ground(p) => (p, DVec2::ZERO),
        }
    }

    /// A load's value at `state` and `time`: its force in the ground's frame (zero for a torque) or
    /// its torque, or the force along its slider.
    fn load_value(&self, system: &LoopSystem, state: &State, time: f64, l: &Load) -> (DVec2, f64) {
        let factor = l.time.as_ref().map_or(1.0, |t| t.at(time));
        match &l.kind {
            LoadKind::Force { f, turns_with } => {
                let f = match turns_with {
                    Some(e) => mul(self.frame(system, state, *e).1, *f),
                    None => *f,
                };
                (factor * f, 0.0)
            }
            LoadKind::Torque(_, t) => (DVec2::ZERO, factor * t),
            LoadKind::Along { slider, force, table } => {
                let travel = state.vectors[self.sliders[*slider].vector].r;
                let f = table.as_ref().map_or(*force, |t| t.at(travel));
                (DVec2::ZERO, factor * f)
            }
        }
    }

    /// The relative angular velocity of a rotational damper's bodies.
    fn relative_omega(&self, system: &LoopSystem, state: &State, bodies: [Option<usize>; 2]) -> f64 {
        let w = |b: Option<usize>| b.map_or(0.0, |e| self.frame(system, state, e).2);
        w(bodies[0]) - w(bodies[1])
    }

    /// A spring's or linear damper's direction from its first end to its second, its length and its
    /// rate of change (l̇ = u·(v₂ − v₁)).
    fn stretch(&self, system: &LoopSystem, state: &State, ends: [Place; 2]) -> (DVec2, f64, f64) {
        let (p0, v0) = self.place(system, state, ends[0]);
        let (p1, v1) = self.place(system, state, ends[1]);
        let d = p1 - p0;
        let l = d.length();
        let u = if l > 0.0 { d / l } else { DVec2::ZERO };
        (u, l, u.dot(v1 - v0))
    }

    /// Solves the force equations at `state`, at `time` (for loads with a time table), into `out`.
    ///
    /// # Errors
    /// When the system is singular there (see [`ForceError::Singular`]).
    pub fn solve(
        &self,
        system: &LoopSystem,
        state: &State,
        time: f64,
        out: &mut Forces,
    ) -> Result<(), ForceError> {
        let n = self.n;
        let mut work = std::mem::take(&mut out.work);
        self.assemble(system, state, time, &mut work, out);
        // The first solve of a plan not prepared finds the sparse elimination's row order at its
        // state, and assembles the system again: every step is then solved the same way.
        if n > 0 && self.sparse.get().is_none() {
            self.prepare(system, state)?;
            self.assemble(system, state, time, &mut work, out);
        }
        // The sparse elimination; the dense LU, on the system assembled afresh, where a pivot of
        // its order is too small at this pose.
        let sparse = self.sparse.get().and_then(Option::as_ref);
        let fast = n > 0 && sparse.is_some_and(|sp| sp.factor(n, &mut work.a, &mut work.inv));
        if let (true, Some(sp)) = (fast, sparse) {
            sp.solve(n, &work.a, &work.inv, &mut work.rhs, &mut work.x);
            std::mem::swap(&mut work.rhs, &mut work.x);
        } else if n > 0 {
            self.assemble(system, state, time, &mut work, out);
            if let Err(col) = crate::block::lu_factor_at(n, &mut work.a, &mut work.piv) {
                out.work = work;
                return Err(ForceError::Singular(self.unknown_name(system, col)));
            }
            crate::block::lu_solve(n, &work.a, &work.piv, &mut work.rhs);
        }
        let Work {
            rhs, at_joint, kin, ..
        } = &work;
        self.read_out(system, state, time, rhs, at_joint, kin, out);
        out.work = work;
        Ok(())
    }

    /// Finds the sparse elimination's row order at `state` (by a dense LU with partial pivoting of
    /// the system there), unless it is found already: a plan's first solve does this at its own
    /// state, so that two plans prepared at one state solve every state to the same digits.
    ///
    /// # Errors
    /// When the system is singular at `state`.
    pub fn prepare(&self, system: &LoopSystem, state: &State) -> Result<(), ForceError> {
        if self.n == 0 || self.sparse.get().is_some() {
            return Ok(());
        }
        let mut out = Forces::default();
        let mut work = Work::default();
        self.assemble(system, state, 0.0, &mut work, &mut out);
        if let Err(col) = crate::block::lu_factor_at(self.n, &mut work.a, &mut work.piv) {
            return Err(ForceError::Singular(self.unknown_name(system, col)));
        }
        self.sparse.get_or_init(|| {
            let order = sparse::order_of(&work.piv);
            Some(sparse::Sparse::new(self.n, &self.pattern(), &order))
        });
        Ok(())
    }

    /// [`ForcePlan::solve`], then the power balance checked (to [`POWER_TOLERANCE`]): the numbers
    /// in `out` are fit to show.
    ///
    /// # Errors
    /// When the system is singular, or the solution fails the power balance.
    pub fn solve_checked(
        &self,
        system: &LoopSystem,
        state: &State,
        time: f64,
        out: &mut Forces,
    ) -> Result<(), ForceError> {
        self.solve(system, state, time, out)?;
        let needed = self.power_needed(state, system, time);
        let input = out.input_power;
        let scale = input.abs().max(needed.abs()).max(1e-12);
        if !((input - needed).abs() <= POWER_TOLERANCE * scale) {
            return Err(ForceError::PowerBalance { input, needed });
        }
        Ok(())
    }

    /// The power balance's other side at `state` and `time`: d(KE)/dt − (the power of gravity,
    /// loads, springs and dampers) = Σ m a_G·v_G + I α ω − Σ m g·v_G − Σ F·v_P − Σ τ ω − Σ F_s ṡ
    /// plus Σ k(l − l₀) l̇ + Σ c l̇² + Σ c (ω₁ − ω₂)², which the drivers' power must equal (ideal
    /// joints do no work). Computed from the kinematics alone, not from the solve.
    pub fn power_needed(&self, state: &State, system: &LoopSystem, time: f64) -> f64 {
        let mut p = 0.0;
        for (e, b) in self.bodies.iter().enumerate() {
            let ([_, v, acc], w, al) = self.kinematics(system, state, e);
            if self.inertial {
                p += b.mass * acc.dot(v) + b.inertia * al * w;
            }
            p -= b.mass * self.gravity.dot(v);
        }
        for l in &self.loads {
            let (f, t) = self.load_value(system, state, time, l);
            p -= match l.kind {
                LoadKind::Force { .. } => f.dot(self.place(system, state, l.place).1),
                LoadKind::Torque(e, _) => t * self.frame(system, state, e).2,
                LoadKind::Along { slider, .. } => t * state.vectors[self.sliders[slider].vector].v,
            };
        }
        for el in &self.elements {
            p += match *el {
                Element::Spring {
                    ends,
                    stiffness,
                    free,
                } => {
                    let (_, l, rate) = self.stretch(system, state, ends);
                    stiffness * (l - free) * rate
                }
                Element::Linear { ends, c } => c * self.stretch(system, state, ends).2.powi(2),
                Element::Rotational { bodies, c } => c * self.relative_omega(system, state, bodies).powi(2),
            };
        }
        p
    }

    /// What the unknown of column `col` is, in words: "the force of pin `A` on `L3`", "the normal
    /// force of slider `s`", "the effort of driver `d`".
    pub fn unknown_name(&self, system: &LoopSystem, col: usize) -> String {
        for pin in &self.pins {
            for &(e, c) in &pin.bodies {
                if c.is_some_and(|c| col == c || col == c + 1) {
                    return format!(
                        "the force of pin `{}` on `{}`",
                        system.joints[pin.joint].name, self.bodies[e].name
                    );
                }
            }
        }
        for s in &self.sliders {
            let name = &system.vectors[s.vector].name;
            if col == s.normal {
                return format!("the normal force of slider `{name}`");
            }
            if col == s.moment {
                return format!("the moment of slider `{name}`");
            }
        }
        match self.effort_column.iter().position(|&c| c == col) {
            Some(d) => format!("the effort of driver `{}`", system.drivers[d].name),
            None => format!("unknown {col}"),
        }
    }

    /// The name of a reaction's body (see [`Forces::reactions`]): a link, a slider's block, or
    /// `ground` for `None`.
    pub fn body_name(&self, body: Option<usize>) -> &str {
        body.map_or(GROUND, |e| self.bodies[e].name.as_str())
    }

    /// The (joint, body) of each reaction [`ForcePlan::solve`] writes, in its order (the body `None`
    /// for the ground's share).
    pub fn reaction_sides(&self) -> impl Iterator<Item = (usize, Option<usize>)> + '_ {
        self.pins.iter().flat_map(|pin| {
            let others = (pin.bodies.iter())
                .filter(|(_, col)| col.is_some())
                .map(move |&(e, _)| (pin.joint, Some(e)));
            let rest =
                (pin.own_rows.is_none() && !pin.bodies.is_empty()).then_some((pin.joint, pin.reference));
            others.chain(rest)
        })
    }

    /// The names of the reactions [`ForcePlan::solve`] writes, in its order: (joint, body).
    pub fn reaction_names(&self, system: &LoopSystem) -> Vec<(String, String)> {
        self.reaction_sides()
            .map(|(j, b)| (system.joints[j].name.clone(), self.body_name(b).to_string()))
            .collect()
    }
}
