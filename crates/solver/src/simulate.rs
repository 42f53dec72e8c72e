//! Simulation over time (paper §3.1.1): drivers stepped by their rate and acceleration, the branch
//! followed continuously, limit (toggle) positions located by bisection and handled as the user chose.
//!
//! Each driver follows θ(t) = θ₀ + ω₀(t − t₀) + ½α(t − t₀)² over a segment starting at t₀ — the same
//! values as stepping θ ← θ + ωΔt + ½αΔt², ω ← ω + αΔt, but evaluated at t = k·Δt directly, so that
//! rounding does not accumulate over long runs. A `reverse` at a limit starts a new segment there with
//! the rate and acceleration negated: the driver rocks back, as a non-Grashof input does.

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

/// Checks the times of a [`Schedule::Times`]: at least one, at most [`MAX_TIMES`], each finite and
/// each after the one before. The error names the first time that is not (0-based index).
///
/// # Errors
/// When a time is not finite or the times do not increase (the message gives its index).
pub fn check_times(times: &[f64]) -> Result<(), String> {
    if times.is_empty() {
        return Err("no times given".into());
    }
    if times.len() > MAX_TIMES {
        return Err(format!("{} times given; at most {MAX_TIMES}", times.len()));
    }
    for (k, &t) in times.iter().enumerate() {
        if !t.is_finite() {
            return Err(format!(
                "time {k} is {t}: times must be finite numbers of seconds"
            ));
        }
        if k > 0 && t <= times[k - 1] {
            return Err(format!(
                "time {k} ({t} s) is not after time {} ({} s): times must increase",
                k - 1,
                times[k - 1]
            ));
        }
    }
    Ok(())
}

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
            .map(|d| Segment {
                t0: 0.0,
                value: d.value,
                rate: d.rate,
                accel: d.accel,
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

    /// The drivers' values the schedule gives at step k, on the current segment (every step of a run
    /// that has not reversed): evaluated from the driver law at t = k·dt, never accumulated.
    pub fn drivers_at_step(&self, k: usize) -> Vec<DriverValue> {
        self.input_for(k)
    }

    fn time_of(&self, k: usize) -> f64 {
        match &self.options.schedule {
            Schedule::Time { dt, .. } => k as f64 * dt,
            Schedule::Sweep { .. } => 0.0,
            Schedule::Times(times) => times.get(k).copied().unwrap_or(0.0),
        }
    }

    /// The drivers at step k (and, for a time schedule, at any time t via [`Self::input_at`]).
    fn input_for(&self, k: usize) -> Vec<DriverValue> {
        let mut out = Vec::with_capacity(self.segments.len());
        self.input_into(k, &mut out);
        out
    }

    /// [`Self::input_for`] into `out`, reusing its buffer.
    fn input_into(&self, k: usize, out: &mut Vec<DriverValue>) {
        match self.options.schedule {
            Schedule::Time { .. } | Schedule::Times(_) => self.input_at_into(self.time_of(k), out),
            Schedule::Sweep { .. } => self.sweep_input_into(self.sweep_value(k), out),
        }
    }

    /// The first driver's value at step k of a sweep (0 for a time schedule).
    fn sweep_value(&self, k: usize) -> f64 {
        match self.options.schedule {
            Schedule::Sweep { from, to, steps } => {
                let f = if steps == 0 { 0.0 } else { k as f64 / steps as f64 };
                from + (to - from) * f
            }
            _ => 0.0,
        }
    }

    fn input_at(&self, t: f64) -> Vec<DriverValue> {
        let mut out = Vec::with_capacity(self.segments.len());
        self.input_at_into(t, &mut out);
        out
    }

    fn input_at_into(&self, t: f64, out: &mut Vec<DriverValue>) {
        out.clear();
        out.extend(self.segments.iter().map(|s| s.at(t)));
    }

    fn sweep_input_into(&self, value: f64, out: &mut Vec<DriverValue>) {
        out.clear();
        out.extend(self.segments.iter().map(|s| s.at(s.t0)));
        if let Some(first) = out.first_mut() {
            first.value = value;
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

    /// The time a fraction `f` of the way from the current step to step `next`.
    fn time_at(&self, next: usize, f: f64) -> f64 {
        if f == 1.0 {
            // The step itself, exactly at its time (t + (T − t) may miss T by an ulp).
            return self.time_of(next);
        }
        self.t + f * (self.time_of(next) - self.t)
    }

    /// The drivers a fraction `f` of the way from the current step to step `next` (f may pass 1, to
    /// look beyond the step).
    fn value_at(&self, next: usize, f: f64) -> Vec<DriverValue> {
        let mut out = Vec::with_capacity(self.segments.len());
        self.value_into(next, f, &mut out);
        out
    }

    /// [`Self::value_at`] into `out`, reusing its buffer.
    fn value_into(&self, next: usize, f: f64, out: &mut Vec<DriverValue>) {
        match self.options.schedule {
            Schedule::Time { .. } | Schedule::Times(_) => self.input_at_into(self.time_at(next, f), out),
            Schedule::Sweep { .. } => {
                let here = self.input.first().map_or(0.0, |d| d.value);
                let there = if self.segments.is_empty() {
                    0.0
                } else {
                    self.sweep_value(next)
                };
                let value = if f == 1.0 {
                    there
                } else {
                    here + f * (there - here)
                };
                self.sweep_input_into(value, out);
            }
        }
    }

    /// The value of driver `i` a fraction `f` of the way to step `next`, as [`Self::value_at`] gives
    /// it, without making the whole list.
    fn driver_value(&self, i: usize, next: usize, f: f64) -> f64 {
        let Some(seg) = self.segments.get(i) else {
            return 0.0;
        };
        match self.options.schedule {
            Schedule::Time { .. } | Schedule::Times(_) => seg.at(self.time_at(next, f)).value,
            Schedule::Sweep { .. } if i == 0 => {
                let here = self.input.first().map_or(0.0, |d| d.value);
                if f == 1.0 {
                    self.sweep_value(next)
                } else {
                    here + f * (self.sweep_value(next) - here)
                }
            }
            Schedule::Sweep { .. } => seg.at(seg.t0).value,
        }
    }

    /// The time from fraction `lo` to fraction `hi` of the step: for a sweep, the time the first
    /// driver takes at its (constant) rate, 0 when it has none.
    fn span(&self, next: usize, lo: f64, hi: f64) -> f64 {
        match self.options.schedule {
            Schedule::Time { .. } | Schedule::Times(_) => self.time_at(next, hi) - self.time_at(next, lo),
            Schedule::Sweep { .. } => match self.segments.first() {
                Some(seg) if seg.at(seg.t0).rate != 0.0 => {
                    (self.driver_value(0, next, hi) - self.driver_value(0, next, lo)) / seg.at(seg.t0).rate
                }
                _ => 0.0,
            },
        }
    }

    /// Whether the drivers at fractions `lo` and `hi` of the step differ by no more than the limit
    /// tolerance: the interval can no longer be told apart.
    fn tiny(&self, next: usize, lo: f64, hi: f64) -> bool {
        self.tolerance
            .iter()
            .enumerate()
            .take(self.segments.len())
            .all(|(i, tol)| (self.driver_value(i, next, lo) - self.driver_value(i, next, hi)).abs() <= *tol)
    }

    /// Moves from the current state to step `next`, leaving the result in `self.trial`.
    ///
    /// Each two-root loop keeps its assembly — the sign of its triangle, which cannot change away from a
    /// singular pose — and takes the root nearest the motion's prediction. A result that does not
    /// continue the motion (see [`consistent`]) halves the step, so the motion does not depend on the
    /// step size. A change of sign that does continue it is a change point: bracketed to
    /// [`CHANGE_BRACKET`] of a step from a pose clear of it, stepped across and reported as
    /// [`Event::ChangePoint`]; a pose next to one takes its values from the branch on either side
    /// ([`Self::through_singular`]). A failure halves the step too (the predictor then starts nearer;
    /// after a success the next try is the nearest fraction that failed, not the step's end):
    /// at a pose with no assembly beyond, located to [`LIMIT_TOLERANCE`], it is a limit; a block of
    /// loops that does not converge even so, away from a fold, is an error, never a limit.
    fn reach(&mut self, next: usize) -> Result<Reached, SolveError> {
        let mut input = std::mem::take(&mut self.next_input);
        let reached = self.reach_with(next, &mut input);
        self.next_input = input;
        reached
    }

    /// [`Self::reach`], the drivers of each solve written into `input`.
    fn reach_with(&mut self, next: usize, input: &mut Vec<DriverValue>) -> Result<Reached, SolveError> {
        let plan = &self.mechanism.plan;
        // Most steps are one solve that continues the motion, on the same branch, clear of any
        // singular pose: tried straight from the current state, with no copy of it kept. Anything
        // else goes the whole way below, that solve standing as its first.
        self.value_into(next, 1.0, input);
        self.trial.copy_variables_from(&self.state);
        let tau = self.span(next, 0.0, 1.0);
        self.trial.step_time = Some(tau);
        let first = plan.solve(input, Branching::Nearest, &mut self.trial);
        if first.is_ok()
            && self.trial.conditioning >= NEAR_SINGULAR
            && self.trial.configuration == self.state.configuration
            && consistent(plan, &self.state, &self.trial, tau)
        {
            self.next_input_at_step = true;
            return Ok(Reached::Step);
        }
        self.next_input_at_step = false;
        self.base.clone_from(&self.state);
        let (mut f0, mut f) = (0.0f64, 1.0f64);
        // The nearest fraction of the step at which a solve failed (no assembly there, or none found
        // from the base of that time): after a success, the next try goes there rather than back to
        // the end of the step, so that a limit is bracketed in one bisection, not in one per pose
        // reached on the way.
        let mut failed_at = f64::INFINITY;
        // A bound on the solves of one step, so a pathological input cannot hang the run.
        let mut budget = 4096usize;
        let mut first = Some(first);
        loop {
            budget = budget.saturating_sub(1);
            let tau = self.span(next, f0, f);
            // The first try is the one made above (the whole step from the same state, into the
            // trial); each later one is solved here.
            let result = first.take().unwrap_or_else(|| {
                self.value_into(next, f, input);
                // The trial's outputs are read only once its solve has succeeded, and it writes
                // them all.
                self.trial.copy_variables_from(&self.base);
                self.trial.step_time = Some(tau);
                plan.solve(input, Branching::Nearest, &mut self.trial)
            });
            // Whether the step is as small as it gets: asked only where a step went wrong.
            let tiny = move |sim: &Self| budget == 0 || sim.tiny(next, f0, f);
            match result {
                Ok(()) => {
                    // Next to a change point (nearly singular, yet moving at its usual speed and
                    // assembling on either side) positions and rates solved here have lost digits:
                    // they come from the branch on either side instead. Where that fails (the
                    // neighbours do not all assemble, as near a fold) the solve stands.
                    let next_to_change = self.trial.conditioning < NEAR_SINGULAR
                        && speed(&self.trial) <= FOLD_SPEEDUP * speed(&self.state).max(f64::MIN_POSITIVE)
                        && self.assembles(next, f + self.continuity_spacing(next));
                    if next_to_change {
                        let direct = direct_error(self.trial.conditioning);
                        if let Ok(reached) = self.through_singular(next, f0, f, direct) {
                            std::mem::swap(&mut self.base, &mut self.trial);
                            f0 = reached;
                            if f0 >= 1.0 {
                                std::mem::swap(&mut self.base, &mut self.trial);
                                return Ok(Reached::Step);
                            }
                            f = 1.0;
                            continue;
                        }
                        // The attempt may have overwritten the trial: solve it again.
                        self.trial.clone_from(&self.base);
                        self.trial.step_time = Some(tau);
                        plan.solve(input, Branching::Nearest, &mut self.trial)?;
                    }
                    let flipped = self.trial.configuration != self.base.configuration;
                    let continues = consistent(plan, &self.base, &self.trial, tau);
                    if !continues && !tiny(self) {
                        f = 0.5 * (f0 + f);
                        continue;
                    }
                    if !continues && flipped {
                        // However small the step, the only assembly ahead is the other branch
                        // turning back: the two branches meet at a fold, a limit of the drivers.
                        return Ok(Reached::Limit {
                            f: f0,
                            reason: self.fold_reason(),
                        });
                    }
                    if flipped {
                        // Two branches cross in (f0, f]: bracket the crossing to CHANGE_BRACKET by
                        // bisection, every probe solved from the base (which stays clear of the
                        // crossing, where the roots cannot be told apart), then step across it.
                        let (_, hi, at, crosses) = self.bracket_crossing(next, f0, f);
                        if crosses {
                            if hi < f {
                                f = hi;
                            }
                            self.change_point(next, at, hi)?;
                        } else {
                            // The branches come close without meeting: the root on the base's
                            // branch continues the motion, or the step is halved.
                            self.trial.clone_from(&self.base);
                            self.trial.step_time = Some(tau);
                            let kept = plan.solve(input, Branching::Keep, &mut self.trial);
                            if kept.is_err() || !consistent(plan, &self.base, &self.trial, tau) {
                                if tiny(self) {
                                    return Err(kept.err().unwrap_or_else(|| self.fold_reason()));
                                }
                                f = 0.5 * (f0 + f);
                                continue;
                            }
                        }
                    }
                    std::mem::swap(&mut self.base, &mut self.trial);
                    f0 = f;
                }
                Err(e @ SolveError::Singular { .. }) if tiny(self) => {
                    // Within the tolerance of a singular pose: a change point if the mechanism
                    // assembles beyond it, else a limit.
                    let h = self.continuity_spacing(next);
                    if !self.assembles(next, f + h) {
                        return Ok(Reached::Limit { f: f0, reason: e });
                    }
                    let reached = self.through_singular(next, f0, f, f64::INFINITY)?;
                    std::mem::swap(&mut self.base, &mut self.trial);
                    f0 = reached;
                }
                Err(
                    e @ (SolveError::CannotClose { .. }
                    | SolveError::OutOfReach { .. }
                    | SolveError::PastPathEnd { .. }
                    | SolveError::Degenerate { .. }
                    | SolveError::Singular { .. }
                    | SolveError::NoConvergence { .. }),
                ) => {
                    if !tiny(self) {
                        failed_at = failed_at.min(f);
                        f = 0.5 * (f0 + f);
                        continue;
                    }
                    // A block that does not converge however near the last pose: a limit if that
                    // pose is a fold (no assembly beyond) — its Jacobian singular, the joints' speeds
                    // blowing up as they approach it — else a failure.
                    let fold = plan.block_conditioning(&self.base) < FOLD_CONDITIONING
                        || speed(&self.base) > FOLD_SPEEDUP * speed(&self.state);
                    if matches!(e, SolveError::NoConvergence { .. }) && !fold {
                        return Err(e);
                    }
                    return Ok(Reached::Limit { f: f0, reason: e });
                }
                Err(e) => return Err(e),
            }
            if f0 >= 1.0 {
                std::mem::swap(&mut self.base, &mut self.trial);
                return Ok(Reached::Step);
            }
            if f0 >= failed_at {
                // Reached after all (the failure was of a solve from farther away).
                failed_at = f64::INFINITY;
            }
            f = failed_at.min(1.0);
        }
    }

    /// The reason for a fold between `self.base` and `self.trial`: the first two-root loop whose root
    /// differs is at its toggle (the first two-root loop, when none differs).
    fn fold_reason(&self) -> SolveError {
        let plan = &self.mechanism.plan;
        let slot = (self.base.configuration.0.iter())
            .zip(&self.trial.configuration.0)
            .position(|(a, b)| a != b)
            .unwrap_or(0);
        let loop_name = plan
            .steps()
            .iter()
            .find(|s| s.branch == Some(slot))
            .map(|s| self.mechanism.system.loops[s.loop_index].name.clone())
            .unwrap_or_default();
        SolveError::Singular { loop_name }
    }

    /// Whether the mechanism assembles at fraction `f` of the step, continuing from `self.base`.
    fn assembles(&mut self, next: usize, f: f64) -> bool {
        let input = self.value_at(next, f);
        self.near[0].clone_from(&self.base);
        self.mechanism
            .plan
            .solve_position(&input, Branching::Nearest, &mut self.near[0])
            .is_ok()
    }

    /// Spacing, as a fraction of the step, of the neighbours that give a pose near a change point its
    /// values by continuity: [`CONTINUITY_SPACING`] in the first driver's units (rad, or lengths of the
    /// mechanism's size).
    fn continuity_spacing(&self, next: usize) -> f64 {
        let (a, b) = (self.value_at(next, 0.0), self.value_at(next, 1.0));
        let span = match (a.first(), b.first(), self.mechanism.system.drivers.first()) {
            (Some(a), Some(b), Some(d)) => {
                let unit = if d.is_angle() {
                    1.0
                } else {
                    self.mechanism.system.size()
                };
                (b.value - a.value).abs() / unit
            }
            _ => 0.0,
        };
        if span > 0.0 {
            CONTINUITY_SPACING / span
        } else {
            0.05
        }
    }

    /// The state at fraction `f` of the step, a pose at or next to a change point that the branch
    /// passes through, into `self.trial`: every variable's value, rate and acceleration from the
    /// states at f ± h, f ± 2h, f ± 3h on the branch, by the sixth-order central combination
    /// x(f) = 1.5·S₁ − 0.6·S₂ + 0.1·S₃ with Sₖ = (x(f + kh) + x(f − kh))/2 (truncation O(h⁶)), which
    /// the loops' own check then verifies. The neighbours lie far enough out that their own solves
    /// are well conditioned; the ones before are solved from the base going back, the ones after by
    /// continuing across the pose from f − h.
    ///
    /// The branches near a change point bend on a scale of their own — a kite whose crank nearly
    /// reaches the rocker's pivot whips its coupler round within a few milliradians — so the spacing
    /// starts at [`CONTINUITY_SPACING`] and is quartered, down to [`MIN_CONTINUITY_SPACING`], until the
    /// stencil is one smooth motion and accurate:
    /// - from the base to f − h, from each neighbour to the next and across the pose from f − h to
    ///   f + h, every step continues the one before ([`consistent`]) — a stencil wider than the bend
    ///   could otherwise pass on the other branch, the one whose velocities jump;
    /// - the fourth-order combination of the same neighbours, x(f) = (4·S₁ − S₂)/3, agrees with the
    ///   sixth-order one to [`STENCIL_AGREEMENT`] (positions to the mechanism's size, velocities and
    ///   accelerations to the fastest joint's): its error, O(h⁴), bounds the sixth-order one's. Where
    ///   quartering the spacing no longer shrinks that difference eightfold, rounding in the
    ///   neighbours dominates it, and the best spacing found stands;
    /// - the combination passes the loops' check.
    ///
    /// Where the branches cross between f − h and f + h, the crossing is placed by the rate systems'
    /// determinants, which pass through zero linearly: at f + h·(d₋ − d₊)/(d₋ + d₊), d∓ their
    /// relative sizes at f ∓ h. A crossing at or before f is a change point (the pose at f is on the
    /// branch beyond it), one after f is left to the next stretch. With [`AtChangePoint::Switch`] the
    /// run takes the other branch past the crossing: the pose at f + 2h solved with the assembly
    /// before it kept (when f + 2h lies beyond the step, in the next step). Returns the fraction of
    /// the step reached.
    ///
    /// `direct` is the estimated error of the pose's own solve, in the same units as the stencil's
    /// ([`direct_error`]; infinite when it failed). Where no spacing meets the agreement, the best
    /// stencil stands only if it beats that: a few milliradians from a crossing the branch can bend
    /// so sharply that no stencil resolves it while the pose's own solve is still good to ~1e-13 of
    /// the size. The pose's own solve then stands (an error is returned).
    fn through_singular(&mut self, next: usize, f0: f64, f: f64, direct: f64) -> Result<f64, SolveError> {
        let mut h = self.continuity_spacing(next);
        let floor = h * MIN_CONTINUITY_SPACING / CONTINUITY_SPACING;
        let mut best: Option<(f64, f64)> = None;
        loop {
            match self.stencil(next, f0, f, h) {
                Ok(Some(error)) if error <= 1.0 => return self.keep_stencil(next, f, h),
                // Rounding, not truncation, now dominates: the wider spacing was the better one.
                Ok(Some(error)) if best.is_some_and(|(_, e)| error > e / 8.0) => break,
                Ok(Some(error)) => best = Some((h, error)),
                Ok(None) | Err(_) if h > floor => {}
                Ok(None) => break,
                Err(e) => return Err(e),
            }
            if h <= floor {
                break;
            }
            h *= 0.25;
        }
        match best {
            Some((h, error)) if error < direct && matches!(self.stencil(next, f0, f, h), Ok(Some(_))) => {
                self.keep_stencil(next, f, h)
            }
            _ => Err(self.fold_reason()),
        }
    }

    /// Records the change point, if the stencil just kept in `self.trial` crossed one, and with
    /// [`AtChangePoint::Switch`] takes the other branch beyond it (see [`Self::through_singular`]).
    fn keep_stencil(&mut self, next: usize, f: f64, h: f64) -> Result<f64, SolveError> {
        if self.trial.configuration == self.base.configuration {
            return Ok(f);
        }
        let at = f + self.crossing_offset(h);
        let before = self.base.configuration.clone();
        if self.options.at_change_point == AtChangePoint::Continue {
            self.record_change_point(next, at, before, AtChangePoint::Continue);
            return Ok(f);
        }
        let beyond = f + 2.0 * h;
        if beyond > 1.0 {
            // Too near the step's end to leave the crossing behind within it: the pose keeps the
            // assembly before the crossing, and the next step takes the other branch beyond it
            // (the crossing is then found again, bracketed, and switched by `change_point`).
            self.trial.configuration = before;
            return Ok(f);
        }
        let input = self.value_at(next, beyond);
        self.trial.clone_from(&self.near[0]);
        self.trial.step_time = Some(self.span(next, f - h, beyond));
        self.mechanism
            .plan
            .solve(&input, Branching::Keep, &mut self.trial)?;
        // Kept through the crossing: the trial's configuration is the one before it.
        self.record_change_point(next, at, before, AtChangePoint::Switch);
        Ok(beyond)
    }

    /// Where the branches cross, as an offset from the middle of the stencil of spacing `h` whose
    /// neighbours at ∓h are `near[0]` and `near[3]`: the rate systems' relative determinants (the
    /// square roots of [`State::conditioning`]) shrink linearly towards the crossing.
    fn crossing_offset(&self, h: f64) -> f64 {
        let (dm, dp) = (self.near[0].conditioning.sqrt(), self.near[3].conditioning.sqrt());
        if dm + dp > 0.0 {
            (h * (dm - dp) / (dm + dp)).clamp(-h, h)
        } else {
            0.0
        }
    }

    /// One try of [`Self::through_singular`] at spacing `h`, into `self.trial`: `None` when the stencil
    /// is not one smooth motion or its combination fails the loops' check, else its estimated error
    /// as a multiple of [`STENCIL_AGREEMENT`].
    fn stencil(&mut self, next: usize, f0: f64, f: f64, h: f64) -> Result<Option<f64>, SolveError> {
        let plan = &self.mechanism.plan;
        let size = plan.size();
        // near[0..3] at f − h, f − 2h, f − 3h, each from the one before (the first from the base);
        // near[3..6] at f + h, f + 2h, f + 3h, the first continuing across the pose from f − h.
        let offsets = [-1.0, -2.0, -3.0, 1.0, 2.0, 3.0];
        for k in 0..6 {
            let at = f + offsets[k] * h;
            let (from_f, from) = match k {
                0 => (f0, None),
                3 => (f - h, Some(0)),
                _ => (f + offsets[k - 1] * h, Some(k - 1)),
            };
            let input = self.value_at(next, at);
            let tau = self.span(next, from_f, at);
            let (done, rest) = self.near.split_at_mut(k);
            let target = &mut rest[0];
            let from = from.map_or(&self.base, |j| &done[j]);
            target.clone_from(from);
            target.step_time = Some(tau);
            plan.solve(&input, Branching::Nearest, target)?;
            if !consistent(plan, from, target, tau) {
                return Ok(None);
            }
        }
        // The pose at f takes the assembly of the side of the crossing it lies on.
        let input = self.value_at(next, f);
        let side = if self.crossing_offset(h) > 0.0 { 0 } else { 3 };
        self.trial.clone_from(&self.near[side]);
        plan.solve_position(&input, Branching::Keep, &mut self.trial)?;
        self.lower.clone_from(&self.trial);
        let [m1, m2, m3, p1, p2, p3] = &self.near;
        let sixth = [
            (0.75, m1),
            (0.75, p1),
            (-0.3, m2),
            (-0.3, p2),
            (0.05, m3),
            (0.05, p3),
        ];
        let fourth = [
            (2.0 / 3.0, m1),
            (2.0 / 3.0, p1),
            (-1.0 / 6.0, m2),
            (-1.0 / 6.0, p2),
        ];
        if plan.blend_rates(&mut self.trial, &sixth).is_err() {
            return Ok(None);
        }
        // The pose's own conditioning, from the neighbours' by the same linear law.
        let (dm, dp) = (self.near[0].conditioning.sqrt(), self.near[3].conditioning.sqrt());
        let d = 0.5 * (dm + dp) * (self.crossing_offset(h) / h).abs();
        self.trial.conditioning = d * d;
        plan.blend_unchecked(&mut self.lower, &fourth);
        let (a, b) = (&self.trial.joints, &self.lower.joints);
        let most = |pick: &dyn Fn(&crate::plan::JointState) -> DVec2| {
            a.iter()
                .map(|j| pick(j).length())
                .fold(f64::MIN_POSITIVE, f64::max)
        };
        let (vmax, amax) = (most(&|j| j.v), most(&|j| j.a));
        let error = a.iter().zip(b).fold(0.0f64, |e, (x, y)| {
            e.max((x.p - y.p).length() / (STENCIL_AGREEMENT[0] * size))
                .max((x.v - y.v).length() / (STENCIL_AGREEMENT[1] * vmax))
                .max((x.a - y.a).length() / (STENCIL_AGREEMENT[2] * amax))
        });
        Ok(Some(error))
    }

    /// Narrows the interval (lo, hi] in which the configuration changes from the base's, probing from
    /// `self.base` each time, until it is [`CHANGE_BRACKET`] wide, or a probe comes so near the
    /// crossing that it is nearly singular (there the roots cannot be told apart). `self.trial` holds
    /// the changed state at `hi` on entry and on return. Returns the bracket's ends, the crossing
    /// placed in it by the rate systems' relative determinants (which pass through zero linearly
    /// there), and whether the branches really cross: the assembly changes only through a singular
    /// pose, so a change across a narrow bracket whose ends are well conditioned and do not continue
    /// one another is a jump to the other root where the branches come close without meeting.
    fn bracket_crossing(&mut self, next: usize, lo: f64, hi: f64) -> (f64, f64, f64, bool) {
        let from = lo;
        let (mut lo, mut hi) = (lo, hi);
        // The rate systems' relative determinants at the bracket's ends.
        let mut d_lo = self.base.conditioning.sqrt();
        // Whether near[1] holds the state at `lo` (else the base does).
        let mut lo_probed = false;
        let mut singular = false;
        for _ in 0..64 {
            if hi - lo <= CHANGE_BRACKET {
                break;
            }
            let mid = 0.5 * (lo + hi);
            let input = self.value_at(next, mid);
            let tau = self.span(next, from, mid);
            let probe = &mut self.near[0];
            probe.clone_from(&self.base);
            probe.step_time = Some(tau);
            let ok = self
                .mechanism
                .plan
                .solve(&input, Branching::Nearest, probe)
                .is_ok();
            if ok && probe.conditioning < NEAR_SINGULAR {
                // Next to the crossing the roots cannot be told apart: the bracket stops here, its
                // end clear of it.
                singular = true;
                break;
            }
            if ok && probe.configuration != self.base.configuration {
                hi = mid;
                std::mem::swap(&mut self.trial, &mut self.near[0]);
            } else {
                if ok {
                    d_lo = probe.conditioning.sqrt();
                    self.near.swap(0, 1);
                    lo_probed = true;
                }
                lo = mid;
            }
        }
        let d_hi = self.trial.conditioning.sqrt();
        let at = if d_lo + d_hi > 0.0 {
            lo + (hi - lo) * d_lo / (d_lo + d_hi)
        } else {
            0.5 * (lo + hi)
        };
        let low = if lo_probed { &self.near[1] } else { &self.base };
        let crosses = singular || consistent(&self.mechanism.plan, low, &self.trial, self.span(next, lo, hi));
        (lo, hi, at, crosses)
    }

    /// Records the change point found between `self.base` and `self.trial`, at fraction `at` of the
    /// step, and with [`AtChangePoint::Switch`] re-solves at `f` on the other branch (the base's roots
    /// kept).
    fn change_point(&mut self, next: usize, at: f64, f: f64) -> Result<(), SolveError> {
        let taken = self.options.at_change_point;
        if taken == AtChangePoint::Switch {
            let input = self.value_at(next, f);
            self.trial.clone_from(&self.base);
            self.mechanism
                .plan
                .solve(&input, Branching::Keep, &mut self.trial)?;
        }
        self.record_change_point(next, at, self.base.configuration.clone(), taken);
        Ok(())
    }

    /// Records a change point at fraction `at` of the step, from configuration `from` to the
    /// trial's.
    fn record_change_point(&mut self, next: usize, at: f64, from: Configuration, taken: AtChangePoint) {
        self.events.push(Event::ChangePoint {
            step: next,
            t: self.time_at(next, at),
            value: self.value_at(next, at).first().map_or(0.0, |d| d.value),
            from,
            to: self.trial.configuration.clone(),
            taken,
        });
    }

    fn accept(&mut self, step: usize) {
        std::mem::swap(&mut self.state, &mut self.trial);
        if std::mem::take(&mut self.next_input_at_step) {
            // The same values `input_into` gives: a step's drivers are evaluated at its own time.
            std::mem::swap(&mut self.input, &mut self.next_input);
        } else {
            let mut input = std::mem::take(&mut self.input);
            self.input_into(step, &mut input);
            self.input = input;
        }
        self.step = step;
        self.t = self.time_of(step);
    }

    /// Handles the limit found a fraction `f` of the way to step `next` (the state there is
    /// `self.base`): stops, or reverses the drivers there. Returns whether the run goes on, or `None`
    /// when the reversed motion runs past the other limit before step `next`: the run then stands
    /// between steps (its state and time moved to a pose on the way back) and the step is reached
    /// from there, limit by limit — at most [`MAX_REVERSALS`] of them.
    fn at_limit(
        &mut self,
        next: usize,
        f: f64,
        reason: SolveError,
        reversals: usize,
    ) -> Result<Option<bool>, SolveError> {
        let limit = self.value_at(next, f);
        let t_limit = self.time_at(next, f);
        self.events.push(Event::Limit {
            step: self.step,
            t: t_limit,
            value: limit.first().map_or(0.0, |d| d.value),
            reason: reason.clone(),
        });
        match (self.options.on_limit, &self.options.schedule) {
            (OnLimit::Reverse, Schedule::Time { .. } | Schedule::Times(_)) => {
                for (seg, d) in self.segments.iter_mut().zip(&limit) {
                    *seg = Segment {
                        t0: t_limit,
                        value: d.value,
                        rate: -d.rate,
                        accel: -d.accel,
                    };
                }
                self.events.push(Event::Reversed { step: self.step });
                // Leaving the limit, both roots nearly coincide: keep the configuration explicitly.
                // A step whose drivers turn half a turn or more from the limit could land, modulo a
                // turn, back inside the range it has run past: it is taken from a pose on the way.
                let input = self.input_for(next);
                if self.turns_far(&limit, &input) {
                    return self.leave_limit(next, t_limit, reversals, reason);
                }
                self.trial.clone_from(&self.state);
                match self
                    .mechanism
                    .plan
                    .solve(&input, Branching::Keep, &mut self.trial)
                {
                    Ok(()) => {
                        self.accept(next);
                        Ok(Some(true))
                    }
                    Err(e) => self.leave_limit(next, t_limit, reversals, e),
                }
            }
            _ => {
                self.finished = true;
                Ok(Some(false))
            }
        }
    }

    /// After a reversal at time `t_limit` whose step does not end within the assembly (the motion
    /// back reaches the other limit first): moves the run to the limit, then along the reversed
    /// motion to the farthest of t_limit + (t_next − t_limit)/2ᵏ that assembles with the assembly
    /// kept, so that the step can be reached from there (`Ok(None)`). `failed` is the error of the
    /// solve at the step itself, returned when no such pose is found.
    fn leave_limit(
        &mut self,
        next: usize,
        t_limit: f64,
        reversals: usize,
        failed: SolveError,
    ) -> Result<Option<bool>, SolveError> {
        if reversals + 1 >= MAX_REVERSALS {
            self.finished = true;
            return Err(SolveError::TooManyReversals {
                reversals: reversals + 1,
            });
        }
        std::mem::swap(&mut self.state, &mut self.base);
        self.t = t_limit;
        self.input = self.input_at(t_limit);
        let t_next = self.time_of(next);
        let mut f = 0.5;
        for _ in 0..1100 {
            let t = t_limit + f * (t_next - t_limit);
            let input = self.input_at(t);
            f *= 0.5;
            if self.turns_far(&self.input, &input) {
                continue;
            }
            self.trial.clone_from(&self.state);
            if (self.mechanism.plan)
                .solve(&input, Branching::Keep, &mut self.trial)
                .is_ok()
            {
                std::mem::swap(&mut self.state, &mut self.trial);
                self.t = t;
                self.input = input;
                return Ok(None);
            }
        }
        self.finished = true;
        Err(failed)
    }

    /// Whether an angle driver turns half a turn or more from `a` to `b`, where a pose solved at `b`
    /// directly could be another than the motion reaches.
    fn turns_far(&self, a: &[DriverValue], b: &[DriverValue]) -> bool {
        (self.mechanism.system.drivers.iter())
            .zip(a.iter().zip(b))
            .any(|(d, (a, b))| d.is_angle() && !((b.value - a.value).abs() < std::f64::consts::PI))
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

/// A point whose path a run traces: a joint, or a point fixed on a link (a coupler point), given in
/// the link's frame (see [`crate::Body::point`]).
#[derive(Debug, Clone, PartialEq)]
pub enum TracePoint {
    /// A joint, by index.
    Joint(usize),
    /// A point of a body at local coordinates.
    OnBody(crate::links::Body, glam::DVec2),
}

impl TracePoint {
    /// The point's position at `state`.
    pub fn position(&self, mechanism: &Mechanism, state: &State) -> glam::DVec2 {
        match self {
            TracePoint::Joint(j) => state.joints.get(*j).map(|s| s.p).unwrap_or_default(),
            TracePoint::OnBody(body, local) => body.point(&mechanism.system, state, *local)[0],
        }
    }
}

/// Runs `options` and returns the path of each point (one position per step, the initial state
/// first), with the run's events.
///
/// # Errors
/// When the mechanism does not solve at a step.
pub fn trace(
    mechanism: &Mechanism,
    options: SimulationOptions,
    points: &[TracePoint],
) -> Result<(Vec<Vec<glam::DVec2>>, Vec<Event>), SolveError> {
    let mut sim = Simulation::new(mechanism, options)?;
    let mut paths: Vec<Vec<glam::DVec2>> = points
        .iter()
        .map(|p| {
            let mut v = Vec::with_capacity(sim.planned_steps() + 1);
            v.push(p.position(mechanism, sim.state()));
            v
        })
        .collect();
    while sim.advance()? {
        for (p, path) in points.iter().zip(&mut paths) {
            path.push(p.position(mechanism, sim.state()));
        }
    }
    Ok((paths, sim.events().to_vec()))
}
