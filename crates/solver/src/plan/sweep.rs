//! A batched sweep: the plan solved at many values of the first driver in one call, the variables
//! kept as structure-of-arrays columns (each angle's and each length's value, rate and acceleration
//! over the sweep), for plots, precomputed runs and synthesis loops that read a few angles over
//! many inputs. Per sample it does a step's solve and state check and nothing else: the drivers
//! other than the first are set once, the step's time for the root choice is the first driver's
//! change at its rate, and the vectors' and joints' outputs are left to [`Sweep::state_at`], on
//! demand. Branch continuity is the solve's: each sample continues from the one before.

use super::*;

/// The variables of a sweep, structure of arrays: see [`SolvePlan::sweep`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sweep {
    samples: usize,
    /// The length of each column: the samples asked for (more than were solved, after a stop).
    stride: usize,
    /// Angle variable a's value, rate and acceleration at sample i: `angles[(3a + f)·stride + i]`.
    angles: Vec<f64>,
    /// Likewise for the length variables.
    lengths: Vec<f64>,
    /// The configuration at each sample: `configurations[i·branches + b]`.
    configurations: Vec<u8>,
    branches: usize,
    /// The batched solve's working variables: every angle slot's and length slot's variable at
    /// each sample, sample by sample (`[i·slots + slot]`, slot 0 the constant: each sample's
    /// variables together, as in a state), and a step's circle intersections with its known
    /// velocity and acceleration sums.
    angle_slots: Vec<VarState>,
    length_slots: Vec<VarState>,
    frames: Vec<(cases::Frame4, DVec2, DVec2)>,
    /// Each sample's time for the root choice, and the conditioning of its rate equations.
    taus: Vec<f64>,
    conditioning: Vec<f64>,
}

impl Sweep {
    /// The number of samples solved.
    pub fn len(&self) -> usize {
        self.samples
    }

    /// Whether no sample was solved.
    pub fn is_empty(&self) -> bool {
        self.samples == 0
    }

    /// Angle variable `var`'s (system order) values, rates and accelerations over the sweep.
    pub fn angle(&self, var: usize) -> [&[f64]; 3] {
        column(&self.angles, var, self.stride, self.samples)
    }

    /// Length variable `var`'s values, rates and accelerations over the sweep.
    pub fn length(&self, var: usize) -> [&[f64]; 3] {
        column(&self.lengths, var, self.stride, self.samples)
    }

    /// Sample `i` as a whole state (vectors and joints written), into `state` (a state of the
    /// same plan).
    ///
    /// # Panics
    /// When `i` is not a sample of the sweep.
    pub fn state_at(&self, plan: &SolvePlan, i: usize, state: &mut State) {
        assert!(i < self.samples, "sample {i} of a sweep of {}", self.samples);
        let n = self.stride;
        let read = |columns: &[f64], var: usize| {
            let at = |f: usize| columns[(3 * var + f) * n + i];
            (at(0), at(1), at(2))
        };
        for var in 0..state.angles.len() - 1 {
            let (value, rate, accel) = read(&self.angles, var);
            state.angles[var + 1] = VarState {
                value,
                unit: unit(value),
                rate,
                accel,
            };
        }
        for var in 0..state.lengths.len() - 1 {
            let (value, rate, accel) = read(&self.lengths, var);
            state.lengths[var + 1] = VarState {
                value,
                unit: DVec2::X,
                rate,
                accel,
            };
        }
        let b = self.branches;
        state
            .configuration
            .0
            .copy_from_slice(&self.configurations[i * b..(i + 1) * b]);
        plan.write_outputs(state, false);
        plan.write_joints(state);
    }

    fn resize(&mut self, angles: usize, lengths: usize, branches: usize, samples: usize) {
        self.samples = samples;
        self.stride = samples;
        self.branches = branches;
        self.angles.resize(3 * angles * samples, 0.0);
        self.lengths.resize(3 * lengths * samples, 0.0);
        self.configurations.resize(branches * samples, 0);
    }
}

/// Writes sample `i`'s variables (`vars`, a state's slots: the constant slot 0 left out) into
/// the value, rate and acceleration columns of `columns` (`n` long each).
fn put_sample(columns: &mut [f64], n: usize, i: usize, vars: &[VarState]) {
    for (var, v) in vars[1..].iter().enumerate() {
        columns[3 * var * n + i] = v.value;
        columns[(3 * var + 1) * n + i] = v.rate;
        columns[(3 * var + 2) * n + i] = v.accel;
    }
}

fn column(columns: &[f64], var: usize, stride: usize, n: usize) -> [&[f64]; 3] {
    let at = |f: usize| &columns[(3 * var + f) * stride..(3 * var + f) * stride + n];
    [at(0), at(1), at(2)]
}

/// A sweep that stopped: the sample it could not solve, and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("sample {index} of the sweep (first driver at {value}): {error}")]
pub struct SweepError {
    /// The sample's index.
    pub index: usize,
    /// The first driver's value there.
    pub value: f64,
    /// Why it could not be solved.
    pub error: SolveError,
}

impl SolvePlan {
    /// Solves positions, velocities and accelerations at each of `values` of the first driver in
    /// turn, continuing from `state` (each sample's roots nearest the motion's prediction from the
    /// one before, as [`SolvePlan::solve`] with [`Branching::Nearest`] chooses them), the other
    /// drivers, and the first driver's rate and acceleration, held at `input`'s. Every sample
    /// passes the state check. The variables go into `out` (its buffers reused: a sweep of the
    /// size of the last allocates nothing); `state` is left at the last sample solved, its vectors
    /// and joints written.
    ///
    /// # Errors
    /// When `input` is not one value per driver (or there is none), or a sample cannot be solved:
    /// `out` then holds the samples before it, and `state`, as after a failed solve, need not be a
    /// solved state (solve on from one of `out`'s, through [`Sweep::state_at`]).
    pub fn sweep(
        &self,
        input: &[DriverValue],
        values: &[f64],
        state: &mut State,
        out: &mut Sweep,
    ) -> Result<(), SweepError> {
        let fail = |index: usize, error: SolveError| SweepError {
            index,
            value: values.get(index).copied().unwrap_or(f64::NAN),
            error,
        };
        if input.len() != self.drivers.len() || input.is_empty() {
            return Err(fail(
                0,
                SolveError::InputCount {
                    expected: self.drivers.len(),
                    got: input.len(),
                },
            ));
        }
        if state.configuration.0.len() != self.branches {
            return Err(fail(
                0,
                SolveError::ConfigurationSize {
                    expected: self.branches,
                    got: state.configuration.0.len(),
                },
            ));
        }
        let (na, nl, n) = (state.angles.len() - 1, state.lengths.len() - 1, values.len());
        out.resize(na, nl, self.branches, n);
        for (k, d) in input.iter().enumerate().skip(1) {
            self.set_driver(k, d, state).map_err(|e| fail(0, e))?;
        }
        let first = input[0];
        if self.batchable() {
            return self.sweep_dyads(first, values, state, out);
        }
        for (i, &value) in values.iter().enumerate() {
            let d = DriverValue { value, ..first };
            // The time the first driver takes to get here at its rate: what the root choice
            // predicts over (the others do not move).
            state.step_hint = self.hint_from(0, &d, state).unwrap_or(0.0);
            state.step_time = None;
            state.conditioning = 1.0;
            let solved = (self.set_driver(0, &d, state))
                .and_then(|()| self.run_steps(Branching::Nearest, state, true, false));
            if let Err(e) = solved {
                out.samples = i;
                return Err(fail(i, e));
            }
            put_sample(&mut out.angles, n, i, &state.angles);
            put_sample(&mut out.lengths, n, i, &state.lengths);
            let b = self.branches;
            out.configurations[i * b..(i + 1) * b].copy_from_slice(&state.configuration.0);
        }
        if n > 0 {
            self.write_outputs(state, false);
            self.write_joints(state);
        }
        Ok(())
    }

    /// Whether the batched solve applies: every step a compiled dyad, the first driver an angle or
    /// a length.
    fn batchable(&self) -> bool {
        self.steps
            .iter()
            .all(|s| s.fast.is_some() && s.prepared4.is_some())
            && matches!(
                self.drivers.first(),
                Some(DriverTarget::Angle(_) | DriverTarget::Length(_))
            )
    }

    /// The sweep of a plan of dyads, step by step over all samples rather than sample by sample:
    /// each step's circle intersections (two square roots and a division, in series, for each
    /// sample) are independent from one sample to the next, so they are computed for every sample
    /// first, where the processor overlaps them; then, in order, each sample's root (which needs
    /// the sample before: the root choice predicts from it), angles and rates. The arithmetic of
    /// each sample is the solve's own, operation for operation, so the digits are the same; so is
    /// the order of failure (a step stops the later steps at the first sample it fails at, and a
    /// sample is checked only once every step has solved it).
    fn sweep_dyads(
        &self,
        first: DriverValue,
        values: &[f64],
        state: &mut State,
        out: &mut Sweep,
    ) -> Result<(), SweepError> {
        let fail = |(index, error): (usize, SolveError)| SweepError {
            index,
            value: values[index],
            error,
        };
        let mut failure = None;
        let mut limit = values.len();
        let mut stop = |found: Option<(usize, SolveError)>, limit: &mut usize| {
            if let Some(found) = found {
                *limit = found.0;
                failure = Some(fail(found));
            }
        };
        stop(self.batch_drivers(first, values, state, out), &mut limit);
        for step in &self.steps {
            stop(self.batch_step(step, limit, state, out), &mut limit);
        }
        let counts = (state.angles.len(), state.lengths.len());
        stop(self.batch_check(limit, counts, out), &mut limit);
        self.batch_finish(limit, state, out);
        failure.map_or(Ok(()), Err)
    }

    /// The working variables of a batched sweep: every slot at the state's value for every sample
    /// (the constant slot, the drivers held), the first driver's the sweep's values, and each
    /// sample's time for the root choice. The first sample whose value is not finite, if any.
    fn batch_drivers(
        &self,
        first: DriverValue,
        values: &[f64],
        state: &State,
        out: &mut Sweep,
    ) -> Option<(usize, SolveError)> {
        let n = values.len();
        out.angle_slots.clear();
        out.length_slots.clear();
        for _ in 0..n {
            out.angle_slots.extend_from_slice(&state.angles);
            out.length_slots.extend_from_slice(&state.lengths);
        }
        let (slot, is_angle) = match self.drivers[0] {
            DriverTarget::Angle(a) => (a + 1, true),
            DriverTarget::Length(l) => (l + 1, false),
            DriverTarget::Path { .. } => unreachable!("a path driver is not batched"),
        };
        let (slots, stride, mut old) = if is_angle {
            (&mut out.angle_slots, state.angles.len(), state.angles[slot])
        } else {
            (&mut out.length_slots, state.lengths.len(), state.lengths[slot])
        };
        out.taus.clear();
        out.conditioning.clear();
        out.conditioning.resize(n, 1.0);
        // `old`: the driver's variable before each sample (the state's, then the sample before).
        for (i, &value) in values.iter().enumerate() {
            if !(value.is_finite() && first.rate.is_finite() && first.accel.is_finite()) {
                let what = "the value of driver 1".to_string();
                return Some((i, SolveError::NonFinite { what }));
            }
            // The time the driver takes to get here at its previous rate (as the solve's).
            let tau = if old.rate == 0.0 {
                0.0
            } else {
                let tau = (value - old.value) / old.rate;
                if tau.is_finite() { tau } else { 0.0 }
            };
            out.taus.push(tau);
            old = VarState {
                value,
                unit: if is_angle { unit(value) } else { DVec2::X },
                rate: first.rate,
                accel: first.accel,
            };
            slots[i * stride + slot] = old;
        }
        None
    }

    /// One dyad step over the first `limit` samples of a batched sweep: the circle intersections
    /// of all, then each sample's root, angles and rates in order. The first sample it fails at.
    fn batch_step(
        &self,
        step: &Step,
        limit: usize,
        state: &State,
        out: &mut Sweep,
    ) -> Option<(usize, SolveError)> {
        let (Some(range), Some(p)) = (step.fast, &step.prepared4) else {
            unreachable!("every step of a batched plan is a dyad");
        };
        let (n, na, nl) = (out.stride, state.angles.len(), state.lengths.len());
        let mut failure = None;
        out.frames.clear();
        for i in 0..n.min(limit) {
            let angles = &out.angle_slots[i * na..(i + 1) * na];
            let lengths = &out.length_slots[i * nl..(i + 1) * nl];
            let [k, v, a] = self.known_sums(step, range, |s| angles[s], |s| lengths[s], true);
            match cases::case4_frame(k, p) {
                Ok(f) => out.frames.push((f, v, a)),
                Err(e) => {
                    failure = Some((i, self.fail(step, e)));
                    break;
                }
            }
        }
        let limit = limit.min(out.frames.len());
        let slots = [step.angles[0] + 1, step.angles[1] + 1];
        // The step's angle as it was before sample i: the state's, then the sample before.
        let before = |out: &Sweep, s: usize, i: usize| match i {
            0 => state.angles[s],
            _ => out.angle_slots[(i - 1) * na + s],
        };
        for i in 0..limit {
            let (f, v, a) = out.frames[i];
            let second = step.branch.is_some_and(|slot| {
                let prev = [&before(out, slots[0], i), &before(out, slots[1], i)];
                let second = self.second_root(&f, p, prev, out.taus[i]);
                out.configurations[i * self.branches + slot] = u8::from(second);
                second
            });
            let tip = f.tip(if second { -1.0 } else { 1.0 });
            let units = f.units(tip, p);
            let rates = self.dyad_rates(step, &f, tip, v, a, p);
            for (g, &slot) in slots.iter().enumerate() {
                let mut x = before(out, slot, i);
                super::kernel::set_angle(&mut x, units[g]);
                if let Ok((w, al, _)) = &rates {
                    (x.rate, x.accel) = (w[g], al[g]);
                }
                out.angle_slots[i * na + slot] = x;
            }
            match rates {
                Ok((_, _, rel2)) => out.conditioning[i] = out.conditioning[i].min(rel2),
                Err(e) => return Some((i, e)),
            }
        }
        failure
    }

    /// Each of the first `limit` samples' check, as the solve's: the first that fails.
    fn batch_check(
        &self,
        limit: usize,
        (na, nl): (usize, usize),
        out: &Sweep,
    ) -> Option<(usize, SolveError)> {
        (0..limit).find_map(|i| {
            let angles = &out.angle_slots[i * na..(i + 1) * na];
            let lengths = &out.length_slots[i * nl..(i + 1) * nl];
            let bad = (angles[1..].iter().chain(&lengths[1..]))
                .position(|v| !(v.value.is_finite() && v.rate.is_finite() && v.accel.is_finite()));
            let checked = match bad {
                Some(bad) => Err(SolveError::NonFinite {
                    what: format!("solved variable {}", bad + 1),
                }),
                None => self.verify_with(|s| angles[s], |s| lengths[s], true, self.options.residual),
            };
            checked.err().map(|e| (i, e))
        })
    }

    /// The columns of the first `limit` samples, and the state at the last of them.
    fn batch_finish(&self, limit: usize, state: &mut State, out: &mut Sweep) {
        let (n, na, nl) = (out.stride, state.angles.len(), state.lengths.len());
        for i in 0..limit {
            put_sample(&mut out.angles, n, i, &out.angle_slots[i * na..(i + 1) * na]);
            put_sample(&mut out.lengths, n, i, &out.length_slots[i * nl..(i + 1) * nl]);
        }
        out.samples = limit;
        let Some(last) = limit.checked_sub(1) else {
            return;
        };
        state
            .angles
            .copy_from_slice(&out.angle_slots[last * na..(last + 1) * na]);
        state
            .lengths
            .copy_from_slice(&out.length_slots[last * nl..(last + 1) * nl]);
        let b = self.branches;
        state
            .configuration
            .0
            .copy_from_slice(&out.configurations[last * b..(last + 1) * b]);
        state.step_hint = out.taus[last];
        state.conditioning = out.conditioning[last];
        self.write_outputs(state, false);
        self.write_joints(state);
    }
}
