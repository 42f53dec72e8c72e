//! Solving a plan at run time: positions step by step in plan order (closed forms, or Newton for a
//! block), the root choice, the joints and outputs, and the check every solved state passes.

use super::*;

use super::kernel::MAX_PREDICTED_TURN;

impl SolvePlan {
    /// Solves positions, velocities and accelerations at the drivers' values `input` (one per driver,
    /// in system order), overwriting `state`. Allocates nothing.
    ///
    /// # Errors
    /// When a loop cannot close at this input (a limit, a singular pose), or the solved state fails the loop check at position, velocity or acceleration level.
    pub fn solve(
        &self,
        input: &[DriverValue],
        branching: Branching,
        state: &mut State,
    ) -> Result<(), SolveError> {
        self.run(input, branching, state, true)?;
        self.write_joints(state);
        Ok(())
    }

    /// As [`SolvePlan::solve`], writing the vectors' values (r, θ and their rates) but not the
    /// joints' positions, velocities and accelerations, which are left as they were: for a caller
    /// that reads angles and lengths only (a synthesis loop, a plot of θ). [`SolvePlan::write_joints`]
    /// fills them in on demand. The state check is the same.
    ///
    /// # Errors
    /// As [`SolvePlan::solve`].
    pub fn solve_vectors(
        &self,
        input: &[DriverValue],
        branching: Branching,
        state: &mut State,
    ) -> Result<(), SolveError> {
        self.run(input, branching, state, true)
    }

    /// As [`SolvePlan::solve`], positions only (velocities and accelerations are left as they were).
    ///
    /// # Errors
    /// When a loop cannot close at this input, or the solved positions fail the loop check.
    pub fn solve_position(
        &self,
        input: &[DriverValue],
        branching: Branching,
        state: &mut State,
    ) -> Result<(), SolveError> {
        self.run(input, branching, state, false)?;
        self.write_joints(state);
        Ok(())
    }

    pub(super) fn run(
        &self,
        input: &[DriverValue],
        branching: Branching,
        state: &mut State,
        rates: bool,
    ) -> Result<(), SolveError> {
        if input.len() != self.drivers.len() {
            return Err(SolveError::InputCount {
                expected: self.drivers.len(),
                got: input.len(),
            });
        }
        if state.configuration.0.len() != self.branches {
            return Err(SolveError::ConfigurationSize {
                expected: self.branches,
                got: state.configuration.0.len(),
            });
        }
        // How long the drivers take to move to `input` at their previous rates: the time over which a
        // two-root step predicts its unknowns (u + u̇·τ + ½ü·τ²) to choose the root that continues the
        // motion, and from which the blocks start Newton. From the first driver that was moving.
        state.step_hint = 0.0;
        state.conditioning = 1.0;
        if let Some(tau) = state.step_time.take() {
            state.step_hint = if tau.is_finite() { tau } else { 0.0 };
        } else {
            for (k, d) in input.iter().enumerate() {
                if let Some(tau) = self.hint_from(k, d, state) {
                    state.step_hint = tau;
                    break;
                }
            }
        }
        for (k, d) in input.iter().enumerate() {
            self.set_driver(k, d, state)?;
        }
        self.run_steps(branching, state, rates, true)
    }

    /// The time driver `k` takes to move to `d` at its previous rate in `state`, when it was
    /// moving (0 where that is not finite); `None` when it was not, or its path has no point there.
    #[inline]
    pub(super) fn hint_from(&self, k: usize, d: &DriverValue, state: &State) -> Option<f64> {
        let (old, new) = match self.drivers[k] {
            DriverTarget::Angle(a) => (state.angles[a + 1], d.value),
            DriverTarget::Length(l) => (state.lengths[l + 1], d.value),
            // A path: from its length (the virtual vector's r), as the path gives it.
            DriverTarget::Path { length, angle } => {
                let near = state.angles[angle + 1].value;
                let (r, _) = self.path_polar(k, d, near).ok()?;
                (state.lengths[length + 1], r[0])
            }
        };
        if old.rate == 0.0 {
            return None;
        }
        let tau = (new - old.value) / old.rate;
        Some(if tau.is_finite() { tau } else { 0.0 })
    }

    /// Sets driver `k` to `d` in `state`'s variables (a path driver: the free end's polar
    /// coordinates along its path).
    ///
    /// # Errors
    /// When `d` is not finite, or a path driver's end leaves its path or passes its base.
    #[inline]
    pub(super) fn set_driver(&self, k: usize, d: &DriverValue, state: &mut State) -> Result<(), SolveError> {
        if !(d.value.is_finite() && d.rate.is_finite() && d.accel.is_finite()) {
            return Err(SolveError::NonFinite {
                what: format!("the value of driver {}", k + 1),
            });
        }
        match self.drivers[k] {
            DriverTarget::Angle(a) => {
                state.angles[a + 1] = VarState {
                    value: d.value,
                    unit: unit(d.value),
                    rate: d.rate,
                    accel: d.accel,
                }
            }
            DriverTarget::Length(l) => {
                state.lengths[l + 1] = VarState {
                    value: d.value,
                    unit: DVec2::X,
                    rate: d.rate,
                    accel: d.accel,
                }
            }
            DriverTarget::Path { length, angle } => {
                let near = state.angles[angle + 1].value;
                let ([r, dr, ddr], [th, w, al]) = match self.path_polar(k, d, near) {
                    Ok(polar) => polar,
                    Err(crate::system::PathStop::AtBase) => {
                        return Err(SolveError::Degenerate {
                            loop_name: self.path_loop(length.0).1,
                            what: "the free end's path passes through the base of its virtual vector",
                        });
                    }
                    Err(crate::system::PathStop::PastEnd) => {
                        let (end, loop_name) = self.path_loop(length.0);
                        return Err(SolveError::PastPathEnd { end, loop_name });
                    }
                };
                state.lengths[length + 1] = VarState {
                    value: r,
                    unit: DVec2::X,
                    rate: dr,
                    accel: ddr,
                };
                state.angles[angle + 1] = VarState {
                    value: th,
                    unit: unit(th),
                    rate: w,
                    accel: al,
                };
            }
        }
        Ok(())
    }

    /// Solves the steps in plan order from the drivers set in `state`, checks the state and (with
    /// `outputs`) writes the vectors' values.
    ///
    /// # Errors
    /// As [`SolvePlan::solve`].
    #[inline]
    pub(super) fn run_steps(
        &self,
        branching: Branching,
        state: &mut State,
        rates: bool,
        outputs: bool,
    ) -> Result<(), SolveError> {
        for step in &self.steps {
            if let Some(b) = step.block {
                self.block_step(&self.blocks[b], state, rates)?;
                continue;
            }
            if let (Some(range), Some(p)) = (step.fast, &step.prepared4) {
                self.dyad_step(step, range, p, branching, state, rates)?;
                continue;
            }
            self.position_step(step, branching, state)?;
            if rates {
                self.rate_steps(step, state)?;
            }
        }
        // Never hand out a non-finite value.
        if let Some(bad) = state
            .angles
            .iter()
            .chain(&state.lengths)
            .position(|v| !(v.value.is_finite() && v.rate.is_finite() && v.accel.is_finite()))
        {
            return Err(SolveError::NonFinite {
                what: format!("solved variable {}", bad + 1),
            });
        }
        self.verify(state, rates, self.options.residual)?;
        if outputs {
            self.write_outputs(state, false);
        }
        Ok(())
    }

    /// Sets every variable's value, rate and acceleration in `state` to Σ wᵢ·(that of `parts[i]`), then
    /// checks the loops and writes the outputs as a solve does. This gives a pose at or next to a
    /// change point — where the loops do not determine the rates, and determine the positions only to
    /// ~√ε — the positions and rates of the branch through it, from states solved on either side
    /// (weights of a central difference stencil, Σ wᵢ = 1).
    ///
    /// # Errors
    /// When the blended rates fail the loop check at velocity or acceleration level.
    pub fn blend_rates(&self, state: &mut State, parts: &[(f64, &State)]) -> Result<(), SolveError> {
        self.blend(state, parts);
        // The combination is exact to its order and to the neighbours' own accuracy, not to rounding:
        // it is held to a hundred times the solver's tolerance.
        self.verify(state, true, 100.0 * self.options.residual)?;
        self.write_outputs(state, false);
        self.write_joints(state);
        Ok(())
    }

    /// [`Self::blend_rates`] without the loops' check: a lower-order combination whose difference from
    /// the checked one estimates that one's error. Its outputs are written, never returned to a caller
    /// of the crate.
    pub(crate) fn blend_unchecked(&self, state: &mut State, parts: &[(f64, &State)]) {
        self.blend(state, parts);
        self.write_outputs(state, false);
        self.write_joints(state);
    }

    pub(super) fn blend(&self, state: &mut State, parts: &[(f64, &State)]) {
        let blend = |pick: &dyn Fn(&State) -> VarState| {
            parts.iter().fold((0.0, 0.0, 0.0), |(x, r, a), (w, p)| {
                let v = pick(p);
                (x + w * v.value, r + w * v.rate, a + w * v.accel)
            })
        };
        for k in 1..state.angles.len() {
            let (value, rate, accel) = blend(&|p: &State| p.angles[k]);
            state.angles[k] = VarState {
                value,
                unit: unit(value),
                rate,
                accel,
            };
        }
        for k in 1..state.lengths.len() {
            let (value, rate, accel) = blend(&|p: &State| p.lengths[k]);
            state.lengths[k] = VarState {
                value,
                unit: DVec2::X,
                rate,
                accel,
            };
        }
    }

    /// Driver `k`'s path point in polar form (see [`crate::system::EndPath::polar`]).
    fn path_polar(
        &self,
        k: usize,
        d: &DriverValue,
        near: f64,
    ) -> Result<([f64; 3], [f64; 3]), crate::system::PathStop> {
        match &self.paths[k] {
            Some(path) => path.polar(d.value, d.rate, d.accel, near),
            None => Err(crate::system::PathStop::PastEnd),
        }
    }

    /// The end and the loop of the virtual vector whose length this is, for messages.
    fn path_loop(&self, length: usize) -> (String, String) {
        (self.ends.iter())
            .find(|e| e.length == Some(length))
            .map_or_else(Default::default, |e| {
                (e.end.clone(), self.loop_names[e.loop_index].clone())
            })
    }

    pub(super) fn fail(&self, step: &Step, f: CaseFailure) -> SolveError {
        let loop_name = self.loop_names[step.loop_index].clone();
        if let CaseFailure::Gap(gap) = f
            && let Some(end) = self
                .ends
                .iter()
                .find(|e| e.loop_index == step.loop_index && e.driven)
        {
            return SolveError::OutOfReach {
                end: end.end.clone(),
                loop_name,
                gap,
            };
        }
        match f {
            CaseFailure::Gap(gap) => SolveError::CannotClose { loop_name, gap },
            CaseFailure::Degenerate(what) => SolveError::Degenerate { loop_name, what },
        }
    }

    #[inline]
    pub(super) fn position_step(
        &self,
        step: &Step,
        branching: Branching,
        state: &mut State,
    ) -> Result<(), SolveError> {
        let mut k = step.k_const;
        let mut a = step.a_const.unwrap_or([DVec2::ZERO; 2]);
        let a_known = step.a_const.is_some();
        let mut b = [DVec2::ZERO; 2];
        for t in &self.terms[step.terms.0 as usize..step.terms.1 as usize] {
            let s = &self.sources[t.vector as usize];
            match t.class {
                Class::Known if t.constant => {}
                Class::Known => {
                    let (r, _, _) = self.r_of(s, state);
                    let (u, _, _) = self.theta_of(s, state);
                    k += t.sign * r * u;
                }
                Class::Angle(_) if a_known => {}
                Class::Angle(g) => {
                    let (r, _, _) = self.r_of(s, state);
                    a[g as usize] += t.sign * r * s.unit;
                }
                Class::Length(l) => {
                    let (u, _, _) = self.theta_of(s, state);
                    b[l as usize] += t.sign * u;
                }
                Class::Both(_, l) => b[l as usize] += t.sign * s.unit,
            }
        }
        let roots: [Root; 2] = match step.case {
            PositionCase::Case1 => {
                let (r, _) = cases::case1(k, a[0], b[0], step.nonnegative).map_err(|f| self.fail(step, f))?;
                r
            }
            PositionCase::Case2 => cases::case2(k, a[0], b[0]).map_err(|f| self.fail(step, f))?,
            PositionCase::Case3 => {
                let r = cases::case3(k, b[0], b[1]).map_err(|f| self.fail(step, f))?;
                [r, r]
            }
            // Constant groups (`prepared4`) are solved by the compiled dyad step instead.
            PositionCase::Case4 => cases::case4(k, a[0], a[1]).map_err(|f| self.fail(step, f))?,
            PositionCase::OneAngle => {
                let (u, miss) = cases::one_angle(k, a[0]).map_err(|f| self.fail(step, f))?;
                self.check_closure(step, miss, self.position_tolerance(step, state))?;
                let r = Root {
                    len: [0.0; 2],
                    unit: [u, DVec2::ZERO],
                };
                [r, r]
            }
            PositionCase::OneLength => {
                let (rho, miss) = cases::one_length(k, b[0]).map_err(|f| self.fail(step, f))?;
                self.check_closure(step, miss, self.position_tolerance(step, state))?;
                let r = Root {
                    len: [rho, 0.0],
                    unit: [DVec2::ZERO; 2],
                };
                [r, r]
            }
            // Blocks are solved by `block_step`; a plain loop never has this case.
            PositionCase::Closure | PositionCase::LoopBlock => {
                self.check_closure(step, k.length(), self.position_tolerance(step, state))?;
                return Ok(());
            }
        };
        self.take_root(step, &roots, branching, state)
    }

    /// Takes the root of a two-root step that the branching asks for and writes the unknowns.
    #[inline]
    pub(super) fn take_root(
        &self,
        step: &Step,
        roots: &[Root; 2],
        branching: Branching,
        state: &mut State,
    ) -> Result<(), SolveError> {
        let choice = match step.branch {
            None => 0,
            Some(slot) => match branching {
                Branching::Keep => state.configuration.0[slot].min(1) as usize,
                Branching::Nearest => {
                    let tau = state.step_hint;
                    let d0 = self.distance(step, &roots[0], state, tau);
                    let d1 = self.distance(step, &roots[1], state, tau);
                    let c = usize::from(d1 < d0);
                    state.configuration.0[slot] = c as u8;
                    c
                }
            },
        };
        let root = roots[choice];
        for g in 0..step.n_angles as usize {
            super::kernel::set_angle(&mut state.angles[step.angles[g] + 1], root.unit[g]);
        }
        for l in 0..step.n_lengths as usize {
            state.lengths[step.lengths[l] + 1].value = root.len[l];
        }
        Ok(())
    }

    /// The closure tolerance of a loop with fewer than two unknowns: relative to the sum of its known
    /// lengths (and at least to the mechanism's size).
    pub(super) fn position_tolerance(&self, step: &Step, state: &State) -> f64 {
        let sum: f64 = self.terms[step.terms.0 as usize..step.terms.1 as usize]
            .iter()
            .map(|t| self.r_of(&self.sources[t.vector as usize], state).0.abs())
            .sum();
        self.options.closure * sum.max(self.size)
    }

    pub(super) fn check_closure(&self, step: &Step, miss: f64, tol: f64) -> Result<(), SolveError> {
        if miss > tol || !miss.is_finite() {
            return Err(SolveError::OverConstrained {
                loop_name: self.loop_names[step.loop_index].clone(),
                residual: miss,
            });
        }
        Ok(())
    }

    /// How far a root is from where the motion so far predicts the step's unknowns, τ later:
    /// Σ |e^{iφ} − e^{iφ̂}|² + Σ ((ρ − ρ̂)/size)² with φ̂ = φ + ωτ + ½ατ² and ρ̂ = ρ + ṙτ + ½r̈τ² (the
    /// previous values themselves when τ = 0 or the rates are unknown). Away from a singular pose the
    /// root that continues the motion is O(τ³) from the prediction and the other root a finite distance;
    /// at a change point, where both roots meet and cross, the prediction still tells the branch whose
    /// velocity is continuous (O(τ²) away) from the one that turns off (O(τ) away).
    #[inline]
    pub(super) fn distance(&self, step: &Step, root: &Root, state: &State, tau: f64) -> f64 {
        let mut d = 0.0;
        for g in 0..step.n_angles as usize {
            // A prediction over more than a fraction of a turn means nothing (the input jumped):
            // then the previous value is the reference.
            let predicted = self.predicted(&state.angles[step.angles[g] + 1], tau);
            d += (root.unit[g] - predicted).length_squared();
        }
        for l in 0..step.n_lengths as usize {
            let v = &state.lengths[step.lengths[l] + 1];
            let change = tau * (v.rate + 0.5 * tau * v.accel);
            let predicted = if change.abs() < MAX_PREDICTED_TURN * self.size {
                v.value + change
            } else {
                v.value
            };
            let e = (root.len[l] - predicted) / self.size;
            d += e * e;
        }
        d
    }

    /// Fills the per-vector outputs from the variables, and the fixed joints with `all`, skipping
    /// what never changes (constant vectors, ground joints) unless `all`.
    #[inline]
    pub(super) fn write_outputs(&self, state: &mut State, all: bool) {
        let vectors: &[u32] = if all {
            &self.all_vectors
        } else {
            &self.moving_vectors
        };
        for &k in vectors {
            let s = &self.sources[k as usize];
            let (r, v, a) = self.r_of(s, state);
            let x = state.angles[s.aslot];
            state.vectors[k as usize] = VectorState {
                r,
                theta: x.value + s.offset,
                v,
                omega: x.rate,
                a,
                alpha: x.accel,
            };
        }
        if all {
            for &(j, placement) in &self.placement {
                if let JointPlacement::Fixed(p) = placement {
                    state.joints[j] = JointState {
                        p,
                        v: DVec2::ZERO,
                        a: DVec2::ZERO,
                    };
                }
            }
        }
    }
}
