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
use crate::system::DriverTarget;

/// Bisection stops when the driver's interval is this small (rad, or length × the mechanism's size).
pub const LIMIT_TOLERANCE: f64 = 1e-9;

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
#[derive(Debug, Clone, Copy, PartialEq)]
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
}

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions {
            schedule: Schedule::Time { dt: 0.01, steps: 100 },
            on_limit: OnLimit::Stop,
            configuration: None,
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
    /// The nearest root changed: the mechanism moved to another configuration.
    BranchSwitch {
        /// The step at which it happened.
        step: usize,
        /// Before.
        from: Configuration,
        /// After.
        to: Configuration,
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
    state: State,
    trial: State,
    step: usize,
    t: f64,
    finished: bool,
    events: Vec<Event>,
    tolerance: Vec<f64>,
}

impl<'m> Simulation<'m> {
    /// Starts a run: solves the initial state (step 0).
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
            .map(|d| match d.target {
                DriverTarget::Angle(_) => LIMIT_TOLERANCE,
                DriverTarget::Length(_) => LIMIT_TOLERANCE * sys.size(),
            })
            .collect();
        let mut sim = Simulation {
            mechanism,
            segments,
            input: Vec::new(),
            state: mechanism.plan.seed_state(sys),
            trial: mechanism.plan.seed_state(sys),
            step: 0,
            t: 0.0,
            finished: false,
            events: Vec::new(),
            tolerance,
            options,
        };
        sim.input = sim.input_for(0);
        match &sim.options.configuration {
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
        match self.options.schedule {
            Schedule::Time { steps, .. } | Schedule::Sweep { steps, .. } => steps,
        }
    }

    /// The drivers' values the schedule gives at step k, on the current segment (every step of a run
    /// that has not reversed): evaluated from the driver law at t = k·dt, never accumulated.
    pub fn drivers_at_step(&self, k: usize) -> Vec<DriverValue> {
        self.input_for(k)
    }

    fn time_of(&self, k: usize) -> f64 {
        match self.options.schedule {
            Schedule::Time { dt, .. } => k as f64 * dt,
            Schedule::Sweep { .. } => 0.0,
        }
    }

    /// The drivers at step k (and, for a time schedule, at any time t via [`Self::input_at`]).
    fn input_for(&self, k: usize) -> Vec<DriverValue> {
        match self.options.schedule {
            Schedule::Time { .. } => self.input_at(self.time_of(k)),
            Schedule::Sweep { from, to, steps } => {
                let f = if steps == 0 { 0.0 } else { k as f64 / steps as f64 };
                self.sweep_input(from + (to - from) * f)
            }
        }
    }

    fn input_at(&self, t: f64) -> Vec<DriverValue> {
        self.segments.iter().map(|s| s.at(t)).collect()
    }

    fn sweep_input(&self, value: f64) -> Vec<DriverValue> {
        let mut input: Vec<DriverValue> = self.segments.iter().map(|s| s.at(s.t0)).collect();
        if let Some(first) = input.first_mut() {
            first.value = value;
        }
        input
    }

    /// Advances one step. Returns `Ok(true)` with a new state, `Ok(false)` when the run has ended
    /// (all steps done, or stopped at a limit: see [`Simulation::events`]), or the error of a failure
    /// that is not a limit.
    pub fn advance(&mut self) -> Result<bool, SolveError> {
        if self.finished || self.step >= self.planned_steps() {
            self.finished = true;
            return Ok(false);
        }
        let next = self.step + 1;
        let input = self.input_for(next);
        match self.try_solve(&input, Branching::Nearest) {
            Ok(()) => {
                self.accept(next, input);
                Ok(true)
            }
            Err(
                e @ (SolveError::CannotClose { .. }
                | SolveError::Singular { .. }
                | SolveError::Degenerate { .. }
                | SolveError::NoConvergence { .. }),
            ) => self.at_limit(next, e),
            Err(e) => Err(e),
        }
    }

    fn try_solve(&mut self, input: &[DriverValue], branching: Branching) -> Result<(), SolveError> {
        self.trial.clone_from(&self.state);
        self.mechanism.plan.solve(input, branching, &mut self.trial)
    }

    fn accept(&mut self, step: usize, input: Vec<DriverValue>) {
        if self.trial.configuration != self.state.configuration {
            self.events.push(Event::BranchSwitch {
                step,
                from: self.state.configuration.clone(),
                to: self.trial.configuration.clone(),
            });
        }
        std::mem::swap(&mut self.state, &mut self.trial);
        self.input = input;
        self.step = step;
        self.t = self.time_of(step);
    }

    /// Locates the limit between the current step (assembles) and `next` (does not) by bisection on
    /// the schedule's parameter, then stops or reverses.
    fn at_limit(&mut self, next: usize, reason: SolveError) -> Result<bool, SolveError> {
        let (mut lo, mut hi) = (0.0f64, 1.0f64); // fraction of the way from this step to the next
        let here = self.input.clone();
        let there = self.input_for(next);
        let value_at = |sim: &Self, f: f64| -> Vec<DriverValue> {
            match sim.options.schedule {
                Schedule::Time { .. } => {
                    let t = sim.t + f * (sim.time_of(next) - sim.t);
                    sim.input_at(t)
                }
                Schedule::Sweep { .. } => {
                    sim.sweep_input(here[0].value + f * (there[0].value - here[0].value))
                }
            }
        };
        let mut probe = self.state.clone();
        for _ in 0..200 {
            let spread = value_at(self, hi)
                .iter()
                .zip(value_at(self, lo))
                .zip(&self.tolerance)
                .all(|((a, b), tol)| (a.value - b.value).abs() <= *tol);
            if spread {
                break;
            }
            let mid = 0.5 * (lo + hi);
            probe.clone_from(&self.state);
            if self
                .mechanism
                .plan
                .solve_position(&value_at(self, mid), Branching::Nearest, &mut probe)
                .is_ok()
            {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let limit = value_at(self, lo);
        let t_limit = self.t + lo * (self.time_of(next) - self.t);
        self.events.push(Event::Limit {
            step: self.step,
            t: t_limit,
            value: limit.first().map_or(0.0, |d| d.value),
            reason,
        });
        match (self.options.on_limit, self.options.schedule) {
            (OnLimit::Reverse, Schedule::Time { .. }) => {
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
                let input = self.input_for(next);
                match self.try_solve(&input, Branching::Keep) {
                    Ok(()) => {
                        self.accept(next, input);
                        Ok(true)
                    }
                    Err(e) => {
                        self.finished = true;
                        Err(e)
                    }
                }
            }
            _ => {
                self.finished = true;
                Ok(false)
            }
        }
    }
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
