//! Reaching the next step: the step subdivided where the solve fails or jumps, limits located by
//! bisection to [`LIMIT_TOLERANCE`], and a limit stopped at or reversed at as the options say.

use super::*;

impl Simulation<'_> {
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
    pub(super) fn reach(&mut self, next: usize) -> Result<Reached, SolveError> {
        let mut input = std::mem::take(&mut self.next_input);
        let reached = self.reach_with(next, &mut input);
        self.next_input = input;
        reached
    }

    /// [`Self::reach`], the drivers of each solve written into `input`.
    pub(super) fn reach_with(
        &mut self,
        next: usize,
        input: &mut Vec<DriverValue>,
    ) -> Result<Reached, SolveError> {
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
            let step = Try {
                next,
                f0,
                f,
                tau,
                spent: budget == 0,
            };
            let flow = match result {
                Ok(()) => self.solved(step, &mut f0, &mut f, input)?,
                Err(e) => self.failed(step, e, &mut f0, &mut f, &mut failed_at)?,
            };
            match flow {
                Flow::Again => continue,
                Flow::Done(reached) => return Ok(reached),
                Flow::On => {}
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

    /// After a try at fraction `step.f` solved: past a change point by continuity, halved where the
    /// motion does not continue, a fold's limit where only the other branch turns back, a crossing
    /// of branches bracketed and stepped across; else the pose is the new base.
    fn solved(
        &mut self,
        step: Try,
        f0: &mut f64,
        f: &mut f64,
        input: &mut [DriverValue],
    ) -> Result<Flow, SolveError> {
        let plan = &self.mechanism.plan;
        // Next to a change point (nearly singular, yet moving at its usual speed and
        // assembling on either side) positions and rates solved here have lost digits:
        // they come from the branch on either side instead. Where that fails (the
        // neighbours do not all assemble, as near a fold) the solve stands.
        let next_to_change = self.trial.conditioning < NEAR_SINGULAR
            && speed(&self.trial) <= FOLD_SPEEDUP * speed(&self.state).max(f64::MIN_POSITIVE)
            && self.assembles(step.next, *f + self.continuity_spacing(step.next));
        if next_to_change {
            let direct = direct_error(self.trial.conditioning);
            if let Ok(reached) = self.through_singular(step.next, *f0, *f, direct) {
                std::mem::swap(&mut self.base, &mut self.trial);
                *f0 = reached;
                if *f0 >= 1.0 {
                    std::mem::swap(&mut self.base, &mut self.trial);
                    return Ok(Flow::Done(Reached::Step));
                }
                *f = 1.0;
                return Ok(Flow::Again);
            }
            // The attempt may have overwritten the trial: solve it again.
            self.trial.clone_from(&self.base);
            self.trial.step_time = Some(step.tau);
            plan.solve(input, Branching::Nearest, &mut self.trial)?;
        }
        let flipped = self.trial.configuration != self.base.configuration;
        let continues = consistent(plan, &self.base, &self.trial, step.tau);
        if !continues && !step.tiny(self) {
            *f = 0.5 * (*f0 + *f);
            return Ok(Flow::Again);
        }
        if !continues && flipped {
            // However small the step, the only assembly ahead is the other branch
            // turning back: the two branches meet at a fold, a limit of the drivers.
            return Ok(Flow::Done(Reached::Limit {
                f: *f0,
                reason: self.fold_reason(),
            }));
        }
        if flipped {
            // Two branches cross in (f0, f]: bracket the crossing to CHANGE_BRACKET by
            // bisection, every probe solved from the base (which stays clear of the
            // crossing, where the roots cannot be told apart), then step across it.
            let (_, hi, at, crosses) = self.bracket_crossing(step.next, *f0, *f);
            if crosses {
                if hi < *f {
                    *f = hi;
                }
                self.change_point(step.next, at, hi)?;
            } else {
                // The branches come close without meeting: the root on the base's
                // branch continues the motion, or the step is halved.
                self.trial.clone_from(&self.base);
                self.trial.step_time = Some(step.tau);
                let kept = plan.solve(input, Branching::Keep, &mut self.trial);
                if kept.is_err() || !consistent(plan, &self.base, &self.trial, step.tau) {
                    if step.tiny(self) {
                        return Err(kept.err().unwrap_or_else(|| self.fold_reason()));
                    }
                    *f = 0.5 * (*f0 + *f);
                    return Ok(Flow::Again);
                }
            }
        }
        std::mem::swap(&mut self.base, &mut self.trial);
        *f0 = *f;
        Ok(Flow::On)
    }

    /// After a try at fraction `step.f` failed: halved while the step can shrink (the failure's
    /// fraction kept), then at a singular pose a change point or a limit, at a fold a limit, else
    /// the error.
    fn failed(
        &mut self,
        step: Try,
        e: SolveError,
        f0: &mut f64,
        f: &mut f64,
        failed_at: &mut f64,
    ) -> Result<Flow, SolveError> {
        let plan = &self.mechanism.plan;
        match e {
            e @ SolveError::Singular { .. } if step.tiny(self) => {
                // Within the tolerance of a singular pose: a change point if the mechanism
                // assembles beyond it, else a limit.
                let h = self.continuity_spacing(step.next);
                if !self.assembles(step.next, *f + h) {
                    return Ok(Flow::Done(Reached::Limit { f: *f0, reason: e }));
                }
                let reached = self.through_singular(step.next, *f0, *f, f64::INFINITY)?;
                std::mem::swap(&mut self.base, &mut self.trial);
                *f0 = reached;
                Ok(Flow::On)
            }
            e @ (SolveError::CannotClose { .. }
            | SolveError::OutOfReach { .. }
            | SolveError::PastPathEnd { .. }
            | SolveError::Degenerate { .. }
            | SolveError::Singular { .. }
            | SolveError::NoConvergence { .. }) => {
                if !step.tiny(self) {
                    *failed_at = failed_at.min(*f);
                    *f = 0.5 * (*f0 + *f);
                    return Ok(Flow::Again);
                }
                // A block that does not converge however near the last pose: a limit if that
                // pose is a fold (no assembly beyond) — its Jacobian singular, the joints' speeds
                // blowing up as they approach it — else a failure.
                let fold = plan.block_conditioning(&self.base) < FOLD_CONDITIONING
                    || speed(&self.base) > FOLD_SPEEDUP * speed(&self.state);
                if matches!(e, SolveError::NoConvergence { .. }) && !fold {
                    return Err(e);
                }
                Ok(Flow::Done(Reached::Limit { f: *f0, reason: e }))
            }
            e => Err(e),
        }
    }

    /// The reason for a fold between `self.base` and `self.trial`: the first two-root loop whose root
    /// differs is at its toggle (the first two-root loop, when none differs).
    pub(super) fn fold_reason(&self) -> SolveError {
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
    pub(super) fn assembles(&mut self, next: usize, f: f64) -> bool {
        let input = self.value_at(next, f);
        self.near[0].clone_from(&self.base);
        self.mechanism
            .plan
            .solve_position(&input, Branching::Nearest, &mut self.near[0])
            .is_ok()
    }

    pub(super) fn accept(&mut self, step: usize) {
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
    pub(super) fn at_limit(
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
    pub(super) fn leave_limit(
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
    pub(super) fn turns_far(&self, a: &[DriverValue], b: &[DriverValue]) -> bool {
        (self.mechanism.system.drivers.iter())
            .zip(a.iter().zip(b))
            .any(|(d, (a, b))| d.is_angle() && !((b.value - a.value).abs() < std::f64::consts::PI))
    }
}

/// One try at a step: to fraction `f` from the base at `f0` (taking `tau` of the first driver), and
/// whether the step's budget of solves is spent.
#[derive(Clone, Copy)]
struct Try {
    next: usize,
    f0: f64,
    f: f64,
    tau: f64,
    spent: bool,
}

impl Try {
    /// Whether the step is as small as it gets (asked only where a step went wrong).
    fn tiny(self, sim: &Simulation<'_>) -> bool {
        self.spent || sim.tiny(self.next, self.f0, self.f)
    }
}

/// Where a step goes after one try.
enum Flow {
    /// Try again (the fractions changed).
    Again,
    /// The step ended.
    Done(Reached),
    /// The base moved on: the next try is chosen from the fractions.
    On,
}
