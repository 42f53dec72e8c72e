//! A run as a person asks for it — the command line's flags, the sketcher's run panel — and the one
//! mapping from it to [`SimulationOptions`], so that both build the same run: the time step (given,
//! or a 360th of the first driver's turn), the steps (given, or one turn), a sweep in the units the
//! user types (degrees for an angle), what to do at a limit and at a change point. Also the check
//! of a list of times.

use serde::{Deserialize, Serialize};

use super::{AtChangePoint, MAX_TIMES, OnLimit, Schedule, SimulationOptions};
pub use crate::error::ScheduleError;
use crate::mechanism::Mechanism;

/// Checks a list of times for [`Schedule::Times`]: at least one, at most [`MAX_TIMES`], finite,
/// increasing.
///
/// # Errors
/// When a time is not finite or the times do not increase (the error gives its index).
pub fn check_times(times: &[f64]) -> Result<(), ScheduleError> {
    if times.is_empty() {
        return Err(ScheduleError::NoTimes);
    }
    if times.len() > MAX_TIMES {
        return Err(ScheduleError::TooManyTimes {
            count: times.len(),
            limit: MAX_TIMES,
        });
    }
    for (k, &t) in times.iter().enumerate() {
        if !t.is_finite() {
            return Err(ScheduleError::NonFiniteTime { index: k, value: t });
        }
        if k > 0 && t <= times[k - 1] {
            return Err(ScheduleError::NotIncreasing {
                index: k,
                value: t,
                previous: times[k - 1],
            });
        }
    }
    Ok(())
}

/// A run's settings as a person gives them; [`RunSettings::options`] makes the simulation's options.
/// Persisted with the sketcher's session (every field has a default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RunSettings {
    /// Time step (s); 0: a 360th of a turn of the first driver ([`Mechanism::turn_dt`]).
    pub dt: f64,
    /// Number of steps; 0: one turn of the first driver at that time step (360 steps when it is
    /// not a turning angle).
    pub steps: usize,
    /// Sweep the first driver from..to (degrees for an angle) instead of stepping time.
    pub sweep: Option<(f64, f64)>,
    /// Stop or reverse at a limit position.
    pub reverse_at_limit: bool,
    /// At a change point, take the other branch (the velocities jump) instead of the continuous one.
    pub switch_at_change_point: bool,
}

impl Default for RunSettings {
    /// One turn of the first driver in 360 steps, rocking back at its limits.
    fn default() -> Self {
        RunSettings {
            dt: 0.0,
            steps: 0,
            sweep: None,
            reverse_at_limit: true,
            switch_at_change_point: false,
        }
    }
}

impl RunSettings {
    /// The run's time step: [`RunSettings::dt`], or a 360th of the first driver's turn.
    ///
    /// # Errors
    /// When `dt` is negative or not a number, or a 360th of the turn is not a step a run can take.
    pub fn time_step(&self, m: &Mechanism) -> Result<f64, ScheduleError> {
        if self.dt != 0.0 {
            return if self.dt.is_finite() && self.dt > 0.0 {
                Ok(self.dt)
            } else {
                Err(ScheduleError::TimeStep(self.dt))
            };
        }
        let dt = m.turn_dt();
        if dt.is_finite() && dt > 0.0 {
            return Ok(dt);
        }
        let (driver, rate) = m
            .system()
            .drivers
            .first()
            .map_or((String::new(), 0.0), |d| (d.name.clone(), d.rate));
        Err(ScheduleError::Unsteppable { driver, rate, dt })
    }

    /// The simulation's options: the schedule (a sweep of the first driver, its ends converted to
    /// radians for an angle; else steps of the time step), at most `max_steps` steps, and what to
    /// do at limits and change points. No configuration, start pose or start time: a caller sets
    /// those on the result.
    ///
    /// # Errors
    /// As [`RunSettings::time_step`], and when a sweep's ends are not finite.
    pub fn options(&self, m: &Mechanism, max_steps: usize) -> Result<SimulationOptions, ScheduleError> {
        let schedule = match self.sweep {
            Some((from, to)) => {
                if !(from.is_finite() && to.is_finite()) {
                    return Err(ScheduleError::Sweep { from, to });
                }
                // As many steps as a turn at the time step would take (a sweep needs no time step).
                let dt = if self.dt > 0.0 { self.dt } else { m.turn_dt() };
                let steps = match self.steps {
                    0 => m.turn_steps(dt),
                    n => n,
                }
                .min(max_steps);
                let (from, to) = if m.first_driver_is_angle() {
                    (from.to_radians(), to.to_radians())
                } else {
                    (from, to)
                };
                Schedule::Sweep { from, to, steps }
            }
            None => {
                let dt = self.time_step(m)?;
                let steps = match self.steps {
                    0 => m.turn_steps(dt),
                    n => n,
                }
                .min(max_steps);
                Schedule::Time { dt, steps }
            }
        };
        Ok(self.with_schedule(schedule))
    }

    /// The simulation's options for `schedule` (a list of times, say), with what these settings do
    /// at limits and change points.
    pub fn with_schedule(&self, schedule: Schedule) -> SimulationOptions {
        SimulationOptions {
            schedule,
            on_limit: if self.reverse_at_limit {
                OnLimit::Reverse
            } else {
                OnLimit::Stop
            },
            at_change_point: if self.switch_at_change_point {
                AtChangePoint::Switch
            } else {
                AtChangePoint::Continue
            },
            ..SimulationOptions::default()
        }
    }
}
