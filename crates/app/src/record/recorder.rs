//! What every recorder shares: the [`Recorder`] trait, and what the columns and vectors of a run
//! are (for headers and metadata).

use std::io;

use nbar_solver::format::GROUND;
use nbar_solver::{DriverValue, Event, LoopSystem, State, system::Role};
use serde_json::{Value, json};

/// A destination of per-step records.
pub trait Recorder {
    /// Records one step.
    ///
    /// # Errors
    /// When the output cannot be written.
    fn record(&mut self, step: usize, t: f64, input: &[DriverValue], state: &State) -> io::Result<()>;
    /// Writes what closes the output (the events of the run, indexes) and flushes it.
    ///
    /// # Errors
    /// When what closes the output cannot be written or flushed.
    fn finish(self: Box<Self>, events: &[Event]) -> io::Result<()>;
}

/// Column names of a run: step, t, each driver's value, rate and acceleration, each vector's six
/// values and each joint's six values.
pub fn columns(system: &LoopSystem) -> Vec<String> {
    let mut c = vec!["step".to_string(), "t".to_string()];
    for d in &system.drivers {
        for f in ["value", "rate", "accel"] {
            c.push(format!("driver.{}.{f}", d.name));
        }
    }
    for v in &system.vectors {
        for f in ["r", "theta", "v", "omega", "a", "alpha"] {
            c.push(format!("{}.{f}", v.name));
        }
    }
    for j in &system.joints {
        for f in ["x", "y", "vx", "vy", "ax", "ay"] {
            c.push(format!("{}.{f}", j.name));
        }
    }
    c
}

/// What each vector of a run stands for, so that outputs map to the mechanism's links without a
/// conversion: `{"name", "from", "to", "body", "slider", "kind"}` — its tail and head joints (`null`
/// where a loop-form file names none), the body it belongs to (a link's id, or `ground`; a slider's
/// travel belongs to its carrier; `null` for a virtual vector, which no body carries), the slider it
/// is the travel of (or `null`), and its kind (`ground`, `link`, `slider`, `extensible` or
/// `virtual`).
pub fn vector_info(system: &LoopSystem) -> Value {
    let joint = |j: Option<nbar_solver::system::JointId>| j.map(|j| system.joints[j].name.clone());
    let list: Vec<Value> = system
        .vectors
        .iter()
        .map(|v| {
            let (body, slider, kind) = match &v.role {
                Role::Ground => (Some(GROUND.to_string()), None, "ground"),
                Role::Link { link } => (Some(link.clone()), None, "link"),
                Role::Extensible { link } => (Some(link.clone()), None, "extensible"),
                Role::Virtual { .. } => (None, None, "virtual"),
                Role::Slider { slider, on } => (
                    Some(on.clone().unwrap_or_else(|| GROUND.into())),
                    Some(slider.clone()),
                    "slider",
                ),
            };
            json!({
                "name": v.name,
                "from": joint(v.from),
                "to": joint(v.to),
                "body": body,
                "slider": slider,
                "kind": kind,
            })
        })
        .collect();
    Value::Array(list)
}
