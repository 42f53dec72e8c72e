//! A run's schedule turned into the drivers' values: at a step of the current segment, a fraction
//! of the way to the next step, or at a value of the swept driver.

use super::*;

impl Simulation<'_> {
    /// The drivers' values the schedule gives at step k, on the current segment (every step of a run
    /// that has not reversed): evaluated from the driver law at t = k·dt, never accumulated.
    pub fn drivers_at_step(&self, k: usize) -> Vec<DriverValue> {
        self.input_for(k)
    }

    pub(super) fn time_of(&self, k: usize) -> f64 {
        match &self.options.schedule {
            Schedule::Time { dt, .. } => k as f64 * dt,
            Schedule::Sweep { .. } => 0.0,
            Schedule::Times(times) => times.get(k).copied().unwrap_or(0.0),
        }
    }

    /// The drivers at step k (and, for a time schedule, at any time t via [`Self::input_at`]).
    pub(super) fn input_for(&self, k: usize) -> Vec<DriverValue> {
        let mut out = Vec::with_capacity(self.segments.len());
        self.input_into(k, &mut out);
        out
    }

    /// [`Self::input_for`] into `out`, reusing its buffer.
    pub(super) fn input_into(&self, k: usize, out: &mut Vec<DriverValue>) {
        match self.options.schedule {
            Schedule::Time { .. } | Schedule::Times(_) => self.input_at_into(self.time_of(k), out),
            Schedule::Sweep { .. } => self.sweep_input_into(self.sweep_value(k), out),
        }
    }

    /// The first driver's value at step k of a sweep (0 for a time schedule).
    pub(super) fn sweep_value(&self, k: usize) -> f64 {
        match self.options.schedule {
            Schedule::Sweep { from, to, steps } => {
                let f = if steps == 0 { 0.0 } else { k as f64 / steps as f64 };
                from + (to - from) * f
            }
            _ => 0.0,
        }
    }

    pub(super) fn input_at(&self, t: f64) -> Vec<DriverValue> {
        let mut out = Vec::with_capacity(self.segments.len());
        self.input_at_into(t, &mut out);
        out
    }

    pub(super) fn input_at_into(&self, t: f64, out: &mut Vec<DriverValue>) {
        out.clear();
        out.extend(self.segments.iter().map(|s| s.at(t)));
    }

    pub(super) fn sweep_input_into(&self, value: f64, out: &mut Vec<DriverValue>) {
        out.clear();
        out.extend(self.segments.iter().map(|s| s.at(s.t0)));
        if let Some(first) = out.first_mut() {
            first.value = value;
        }
    }

    /// The time a fraction `f` of the way from the current step to step `next`.
    pub(super) fn time_at(&self, next: usize, f: f64) -> f64 {
        if f == 1.0 {
            // The step itself, exactly at its time (t + (T − t) may miss T by an ulp).
            return self.time_of(next);
        }
        self.t + f * (self.time_of(next) - self.t)
    }

    /// The drivers a fraction `f` of the way from the current step to step `next` (f may pass 1, to
    /// look beyond the step).
    pub(super) fn value_at(&self, next: usize, f: f64) -> Vec<DriverValue> {
        let mut out = Vec::with_capacity(self.segments.len());
        self.value_into(next, f, &mut out);
        out
    }

    /// [`Self::value_at`] into `out`, reusing its buffer.
    pub(super) fn value_into(&self, next: usize, f: f64, out: &mut Vec<DriverValue>) {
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
    pub(super) fn driver_value(&self, i: usize, next: usize, f: f64) -> f64 {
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
    pub(super) fn span(&self, next: usize, lo: f64, hi: f64) -> f64 {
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
    pub(super) fn tiny(&self, next: usize, lo: f64, hi: f64) -> bool {
        self.tolerance
            .iter()
            .enumerate()
            .take(self.segments.len())
            .all(|(i, tol)| (self.driver_value(i, next, lo) - self.driver_value(i, next, hi)).abs() <= *tol)
    }
}
