//! Simulation over time (paper §3.1.1): drivers stepped by their rate and acceleration, the branch
//! followed continuously, limit (toggle) positions located by bisection and handled as the user chose.
//!
//! Each driver follows θ(t) = θ₀ + ω₀(t − t₀) + ½α(t − t₀)² over a segment starting at t₀ — the same
//! values as stepping θ ← θ + ωΔt + ½αΔt², ω ← ω + αΔt, but evaluated at t = k·Δt directly, so that
//! rounding does not accumulate over long runs. A `reverse` at a limit starts a new segment there with
//! the rate and acceleration negated: the driver rocks back, as a non-Grashof input does.

mod change;
mod limits;
mod schedule;
mod settings;
mod trace;

pub use crate::mechanism::DEFAULT_DT;
pub use settings::{RunSettings, ScheduleError, check_times};

pub use trace::{TracePoint, trace};

use crate::error::SolveError;
use crate::mechanism::Mechanism;
use crate::plan::{Branching, Configuration, DriverValue, State};
use glam::DVec2;

/// Bisection stops when the driver's interval is this small (rad, or length × the mechanism's size).
pub const LIMIT_TOLERANCE: f64 = 1e-9;

/// A change point is bracketed to this fraction of a step before the branch through it is taken: far
/// enough from the pose itself that the positions on either side are accurate (within ~1e-6 rad of a
/// change point the two roots are too close to tell apart in doubles), near enough to place it.
const CHANGE_BRACKET: f64 = 1e-4;

/// Below this ratio of a block Jacobian's smallest to largest pivot, a block that stops converging is
/// at a fold (a limit) rather than failing.
const FOLD_CONDITIONING: f64 = 1e-4;

/// A solved pose whose rate systems are conditioned worse than this (squared ratio, see
/// `State::conditioning`: a relative determinant below 1e-3) is next to a change point, unless it
/// is a fold.
const NEAR_SINGULAR: f64 = 1e-6;

/// The spacing of the neighbours that give a pose next to a change point its values by continuity
/// (rad, or the mechanism's size): far enough out that their own solves keep ~10 digits of their
/// rates, near enough that the sixth-order combination's truncation, ~h⁶, is at rounding level.
const CONTINUITY_SPACING: f64 = 5e-3;

/// How closely the fourth- and sixth-order combinations of a continuity stencil must agree: positions
/// relative to the mechanism's size, velocities and accelerations relative to the fastest joint's
/// (the fourth-order error, O(h⁴), bounds the sixth-order one's, O(h⁶), many times over).
const STENCIL_AGREEMENT: [f64; 3] = [1e-11, 1e-9, 1e-7];

/// The narrowest spacing [`Simulation::through_singular`] tries (rad, or the mechanism's size): at
/// 1/4096 of [`CONTINUITY_SPACING`], branches that bend faster than this are beyond doubles anyway.
const MIN_CONTINUITY_SPACING: f64 = CONTINUITY_SPACING / 4096.0;

/// The estimated error of a pose solved directly at `conditioning` (the squared relative determinant
/// d² of its rate systems, [`State::conditioning`]), as a multiple of [`STENCIL_AGREEMENT`]: a root
/// that is nearly double is found to ~ε/d of the size, its rates to ~ε/d², its accelerations to
/// ~ε/d³ (with a safety factor of 10), so that [`Simulation::through_singular`] can tell whether a
/// continuity stencil that does not meet its agreement is still the better value.
fn direct_error(conditioning: f64) -> f64 {
    let d = conditioning.sqrt().max(f64::MIN_POSITIVE);
    let eps = 10.0 * f64::EPSILON;
    (eps / d / STENCIL_AGREEMENT[0])
        .max(eps / (d * d) / STENCIL_AGREEMENT[1])
        .max(eps / (d * d * d) / STENCIL_AGREEMENT[2])
}

/// The largest joint speed of a state.
fn speed(s: &State) -> f64 {
    s.joints.iter().map(|j| j.v.length()).fold(0.0, f64::max)
}

/// A block that stops converging where the joints move this many times faster than at the start of
/// the step is at a fold (its speeds grow as 1/√δ at a distance δ from it): a limit.
const FOLD_SPEEDUP: f64 = 30.0;

/// What a run does when the next driver value has no assembly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OnLimit {
    /// End the run at the limit.
    #[default]
    Stop,
    /// Reverse the driver and go back.
    Reverse,
}

/// How the drivers advance.
#[derive(Debug, Clone, PartialEq)]
pub enum Schedule {
    /// `steps` steps of `dt` seconds: step k is at t = k·dt.
    Time {
        /// The time step (s).
        dt: f64,
        /// How many steps after the initial state.
        steps: usize,
    },
    /// The first driver from `from` to `to` (rad, or length) in `steps` equal steps; the other drivers
    /// keep their initial values, and every driver's rate and acceleration are its initial ones.
    Sweep {
        /// First value.
        from: f64,
        /// Last value.
        to: f64,
        /// How many steps after the first.
        steps: usize,
    },
    /// Step k at the k-th of these times (s), which increase strictly (see [`check_times`]): the
    /// explicit, uneven times a comparison with other software asks for. The run starts from the
    /// sketch at t = 0 and follows the branch from there to the first time.
    Times(Vec<f64>),
}

/// The most times a [`Schedule::Times`] may list.
pub const MAX_TIMES: usize = 10_000_000;

/// The most limits one step of a `reverse` run may reverse at (a time step that spans the motion
/// between its limits many times over samples a blur of whole strokes: it is refused at once rather
/// than walked through, limit by limit).
pub const MAX_REVERSALS: usize = 32;

/// Options of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationOptions {
    /// How the drivers advance.
    pub schedule: Schedule,
    /// What to do at a limit position.
    pub on_limit: OnLimit,
    /// The configuration to start in (default: the one nearest the sketch).
    pub configuration: Option<Configuration>,
    /// Which branch to follow where two branches meet (a change point).
    pub at_change_point: AtChangePoint,
    /// A pose to start from instead of the sketch: its configuration, and the seed of every block
    /// (whose other assemblies no configuration names — see [`Mechanism::assemblies_at`]). Takes
    /// the place of `configuration`. It must be a state of this mechanism.
    ///
    /// [`Mechanism::assemblies_at`]: crate::Mechanism::assemblies_at
    pub start: Option<State>,
    /// The time the run starts at on the drivers' laws (s): each driver starts from its value and
    /// rate at this time, θ(t₀) = θ₀ + ωt₀ + ½αt₀², θ̇(t₀) = ω + αt₀, with its acceleration, and
    /// the run's own times count from 0 there (the sketcher's playback restarted mid-run).
    pub start_time: f64,
}

/// What a run does at a change point, where two assembly branches meet and cross (a parallelogram or
/// a kite with all its links in line, a block at a bifurcation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AtChangePoint {
    /// Follow the branch on which the velocities are continuous: the motion the mechanism makes
    /// (a parallelogram stays a parallelogram).
    #[default]
    Continue,
    /// Take the other branch there (the velocities jump: a parallelogram turns into an
    /// anti-parallelogram).
    Switch,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions {
            schedule: Schedule::Time { dt: 0.01, steps: 100 },
            on_limit: OnLimit::Stop,
            configuration: None,
            at_change_point: AtChangePoint::Continue,
            start: None,
            start_time: 0.0,
        }
    }
}

impl SimulationOptions {
    /// One turn of `m`'s first driver (see [`Mechanism::turn_dt`] and [`Mechanism::turn_steps`])
    /// in `steps` steps (default the turn's own); the rest as [`SimulationOptions::default`]. The
    /// run that `nbar check --tolerance` and `--interference` go over.
    pub fn turn(m: &Mechanism, steps: Option<usize>) -> SimulationOptions {
        let dt = m.turn_dt();
        let own = m.turn_steps(dt);
        let steps = steps.unwrap_or(own);
        SimulationOptions {
            schedule: Schedule::Time {
                dt: own as f64 * dt / steps.max(1) as f64,
                steps,
            },
            ..SimulationOptions::default()
        }
    }
}

/// Something that happened during a run that the user must be told about.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Event {
    /// A driver reached a value beyond which the mechanism does not assemble.
    Limit {
        /// The step after which the limit lies.
        step: usize,
        /// The time of the limit.
        t: f64,
        /// The driver's value at the limit (rad or length), to [`LIMIT_TOLERANCE`].
        value: f64,
        /// Why the next value fails.
        reason: SolveError,
    },
    /// The driver was reversed at a limit.
    Reversed {
        /// The step after which it reversed.
        step: usize,
    },
    /// The run passed a change point: two assembly branches met and crossed, and the run took the
    /// branch `taken` (the configuration's roots are named by the sign of their loops' triangles, so a
    /// branch that is continuous through the change point changes its configuration there).
    ChangePoint {
        /// The step whose interval holds the change point (the step reached after it).
        step: usize,
        /// The time of the change point.
        t: f64,
        /// The first driver's value there (rad or length), to [`LIMIT_TOLERANCE`].
        value: f64,
        /// The configuration before.
        from: Configuration,
        /// The configuration after.
        to: Configuration,
        /// Which branch the run followed.
        taken: AtChangePoint,
    },
    /// The solve failed at a value where the mechanism is not at a limit (a block of loops that did
    /// not converge however small the step): the run ends with this error.
    Failed {
        /// The step the run had reached.
        step: usize,
        /// The time where it failed.
        t: f64,
        /// The first driver's value there.
        value: f64,
        /// The failure.
        reason: SolveError,
    },
}

#[derive(Debug, Clone, Copy)]
struct Segment {
    t0: f64,
    value: f64,
    rate: f64,
    accel: f64,
}

impl Segment {
    fn at(&self, t: f64) -> DriverValue {
        let s = t - self.t0;
        DriverValue {
            value: self.value + self.rate * s + 0.5 * self.accel * s * s,
            rate: self.rate + self.accel * s,
            accel: self.accel,
        }
    }
}

/// A run in progress: call [`Simulation::advance`] for each next state.
#[derive(Debug, Clone)]
pub struct Simulation<'m> {
    mechanism: &'m Mechanism,
    options: SimulationOptions,
    segments: Vec<Segment>,
    input: Vec<DriverValue>,
    /// The drivers of the solve in progress (a buffer, so that a step allocates nothing).
    next_input: Vec<DriverValue>,
    /// Whether `next_input` holds the drivers of the step just reached (its one solve was at the
    /// step), so that accepting it need not evaluate them again.
    next_input_at_step: bool,
    state: State,
    trial: State,
    /// The last state reached inside the current step while it is subdivided.
    base: State,
    /// Neighbours of a singular pose, whose rates give the pose's by continuity.
    near: [State; 6],
    /// The lower-order combination of the same neighbours, whose difference estimates the error.
    lower: State,
    step: usize,
    t: f64,
    finished: bool,
    events: Vec<Event>,
    tolerance: Vec<f64>,
}

impl<'m> Simulation<'m> {
    /// Starts a run: solves the initial state (step 0).
    ///
    /// # Errors
    /// When the schedule is invalid or the mechanism does not assemble at its first step.
    pub fn new(mechanism: &'m Mechanism, options: SimulationOptions) -> Result<Simulation<'m>, SolveError> {
        let sys = &mechanism.system;
        let segments: Vec<Segment> = sys
            .drivers
            .iter()
            .map(|d| {
                // At t₀ = 0 the law's own numbers, not re-evaluated (the same digits).
                let (value, rate) = if options.start_time == 0.0 {
                    (d.value, d.rate)
                } else {
                    let now = d.at(options.start_time);
                    (now.value, now.rate)
                };
                Segment {
                    t0: 0.0,
                    value,
                    rate,
                    accel: d.accel,
                }
            })
            .collect();
        let tolerance = sys
            .drivers
            .iter()
            .map(|d| {
                if d.is_angle() {
                    LIMIT_TOLERANCE
                } else {
                    LIMIT_TOLERANCE * sys.size()
                }
            })
            .collect();
        let mut sim = Simulation {
            mechanism,
            segments,
            input: Vec::new(),
            next_input: Vec::new(),
            next_input_at_step: false,
            state: mechanism.plan.seed_state(sys),
            trial: mechanism.plan.seed_state(sys),
            base: mechanism.plan.seed_state(sys),
            near: std::array::from_fn(|_| mechanism.plan.seed_state(sys)),
            lower: mechanism.plan.seed_state(sys),
            step: 0,
            t: 0.0,
            finished: false,
            events: Vec::new(),
            tolerance,
            options,
        };
        // A list of times starts from the sketch at t = 0, and follows the branch to the first.
        let lead_in = match &sim.options.schedule {
            Schedule::Times(times) => times.first().copied().filter(|&t| t != 0.0),
            _ => None,
        };
        sim.input = match lead_in {
            Some(_) => sim.input_at(0.0),
            None => sim.input_for(0),
        };
        if let Some(start) = &sim.options.start {
            let seed = &sim.state;
            if start.joints.len() != seed.joints.len()
                || start.vectors.len() != seed.vectors.len()
                || start.configuration.0.len() != seed.configuration.0.len()
            {
                return Err(SolveError::ForeignState);
            }
            sim.state.clone_from(start);
        }
        match &sim.options.configuration {
            _ if sim.options.start.is_some() => {
                mechanism
                    .plan
                    .solve(&sim.input, Branching::Keep, &mut sim.state)?
            }
            Some(c) => {
                sim.state.configuration = c.clone();
                mechanism
                    .plan
                    .solve(&sim.input, Branching::Keep, &mut sim.state)?;
            }
            None => mechanism
                .plan
                .solve(&sim.input, Branching::Nearest, &mut sim.state)?,
        }
        if lead_in.is_some() {
            match sim.reach(0)? {
                Reached::Step => sim.accept(0),
                Reached::Limit { reason, .. } => return Err(reason),
            }
        }
        Ok(sim)
    }

    /// The mechanism it runs.
    pub fn mechanism(&self) -> &'m Mechanism {
        self.mechanism
    }

    /// The current state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// The current drivers' values.
    pub fn input(&self) -> &[DriverValue] {
        &self.input
    }

    /// The current step number (0 is the initial state).
    pub fn step(&self) -> usize {
        self.step
    }

    /// The current time.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// What happened so far.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// The total number of steps the schedule asks for.
    pub fn planned_steps(&self) -> usize {
        match &self.options.schedule {
            Schedule::Time { steps, .. } | Schedule::Sweep { steps, .. } => *steps,
            Schedule::Times(times) => times.len().saturating_sub(1),
        }
    }

    /// Advances one step. Returns `Ok(true)` with a new state, `Ok(false)` when the run has ended
    /// (all steps done, or stopped at a limit: see [`Simulation::events`]), or the error of a failure
    /// that is not a limit (also recorded as [`Event::Failed`]).
    ///
    /// # Errors
    /// When a step cannot be solved for a reason other than a limit (which the options stop at or reverse at).
    pub fn advance(&mut self) -> Result<bool, SolveError> {
        if self.finished || self.step >= self.planned_steps() {
            self.finished = true;
            return Ok(false);
        }
        let next = self.step + 1;
        let mut reversals = 0;
        let reached = loop {
            match self.reach(next) {
                Ok(Reached::Limit { f, reason }) => match self.at_limit(next, f, reason, reversals) {
                    // The step ran on past the other limit: go on from where it now stands.
                    Ok(None) => reversals += 1,
                    Ok(Some(done)) => return Ok(done),
                    Err(e) => break Err(e),
                },
                other => break other,
            }
        };
        match reached {
            Ok(Reached::Step) => {
                self.accept(next);
                Ok(true)
            }
            Ok(Reached::Limit { .. }) => unreachable!("limits are handled above"),
            Err(reason) => {
                self.finished = true;
                let input = self.value_at(next, 1.0);
                self.events.push(Event::Failed {
                    step: self.step,
                    t: self.time_at(next, 1.0),
                    value: input.first().map_or(0.0, |d| d.value),
                    reason: reason.clone(),
                });
                Err(reason)
            }
        }
    }
}

/// Largest mismatch between a step's end and the motion predicted from either end, relative to how
/// far the joints moved in the step (see [`consistent`]).
const STEP_TOLERANCE: f64 = 0.1;

/// Whether the state `b`, reached a time `tau` after `a`, continues `a`'s motion. For every joint, the
/// misses of the second-order prediction from `a` (p + vτ + ½aτ²), of the prediction back from `b`,
/// and of the velocities (v + aτ, times τ to make it a length) must stay within [`STEP_TOLERANCE`] ×
/// what that joint moved, plus a hundredth of what the fastest joint moved. On a smooth branch the
/// misses are O(τ³) against displacements O(τ), so a small enough step passes; a step that jumps to
/// another branch — near a fold, where two branches come close; at a change point, onto the branch
/// whose velocity jumps; across a gap where the mechanism does not assemble — misses by as much as
/// it moves, and is subdivided.
fn consistent(plan: &crate::SolvePlan, a: &State, b: &State, tau: f64) -> bool {
    if tau == 0.0 {
        return true;
    }
    // Only the joints the plan moves: the misses of every other joint are zero.
    let (x, y) = (&a.joints, &b.joints);
    let moved_most = (plan.moving_joints())
        .map(|j| (y[j].p - x[j].p).length_squared())
        .fold(0.0f64, f64::max)
        .sqrt();
    let floor = 0.01 * moved_most + 1e-9 * plan.size();
    plan.moving_joints().all(|j| {
        let (x, y) = (&x[j], &y[j]);
        let ahead = x.p + tau * (x.v + 0.5 * tau * x.a);
        let back = y.p - tau * (y.v - 0.5 * tau * y.a);
        let speed_ahead = (x.v + tau * x.a - y.v) * tau;
        let speed_back = (y.v - tau * y.a - x.v) * tau;
        let misses = [ahead - y.p, back - x.p, speed_ahead, speed_back];
        let bound = STEP_TOLERANCE * (y.p - x.p).length() + floor;
        // Squares (one square root a joint); where they overflow, the lengths.
        let miss2 = misses.iter().map(|m| m.length_squared()).fold(0.0f64, f64::max);
        let bound2 = bound * bound;
        if miss2.is_finite() && bound2.is_finite() {
            miss2 <= bound2
        } else {
            misses.iter().map(|m| m.length()).fold(0.0f64, f64::max) <= bound
        }
    })
}

/// How a step ended.
enum Reached {
    /// At the step, in `trial`.
    Step,
    /// At a limit a fraction `f` of the way (the state there in `base`).
    Limit { f: f64, reason: SolveError },
}
