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
    /// `out` then holds the samples before it.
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
        for (i, &value) in values.iter().enumerate() {
            let d = DriverValue { value, ..first };
            // The time the first driver takes to get here at its rate: what the root choice
            // predicts over (the others do not move).
            state.step_hint = self.hint_from(0, &d, state).unwrap_or(0.0);
            state.step_time = None;
            state.conditioning = 1.0;
            self.set_driver(0, &d, state).map_err(|e| fail(i, e))?;
            if let Err(e) = self.run_steps(Branching::Nearest, state, true, false) {
                out.samples = i;
                return Err(fail(i, e));
            }
            for (var, v) in state.angles[1..].iter().enumerate() {
                out.angles[3 * var * n + i] = v.value;
                out.angles[(3 * var + 1) * n + i] = v.rate;
                out.angles[(3 * var + 2) * n + i] = v.accel;
            }
            for (var, v) in state.lengths[1..].iter().enumerate() {
                out.lengths[3 * var * n + i] = v.value;
                out.lengths[(3 * var + 1) * n + i] = v.rate;
                out.lengths[(3 * var + 2) * n + i] = v.accel;
            }
            let b = self.branches;
            out.configurations[i * b..(i + 1) * b].copy_from_slice(&state.configuration.0);
        }
        if n > 0 {
            self.write_outputs(state, false);
            self.write_joints(state);
        }
        Ok(())
    }
}
