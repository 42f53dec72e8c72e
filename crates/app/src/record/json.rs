//! Numbers and states as JSON, written directly (long runs write millions of them): the state of a
//! step and its schema, the events of a run, and the JSON recorder.

use std::io::{self, Write};

use nbar_solver::{AtChangePoint, DriverValue, Event, LoopSystem, State};
use serde_json::{Value, json};

use super::centres::CentreColumns;
use super::forces::ForceColumns;
use super::number::push_number;
use super::pipeline::{Pipeline, Row, Text, to_writer};
use super::recorder::{Recorder, vector_info};

/// Appends a JSON string literal.
fn push_str(buf: &mut String, s: &str) {
    buf.push_str(&Value::from(s).to_string());
}

/// Appends `{"k0":x0,"k1":x1,…}`.
fn push_fields(buf: &mut String, keys: &[&str], values: &[f64]) {
    buf.push('{');
    for (i, (k, v)) in keys.iter().zip(values).enumerate() {
        if i > 0 {
            buf.push(',');
        }
        buf.push('"');
        buf.push_str(k);
        buf.push_str("\":");
        push_number(buf, *v);
    }
    buf.push('}');
}

/// [`push_state_json`] of a recorded row (no centres: a pipelined recording has none).
pub(super) fn push_row_json(buf: &mut String, system: &LoopSystem, row: &Row) {
    push_state_json(buf, system, row.step, row.t, &row.input, &row.state, None);
}

/// Appends one step as a JSON object: `{"step", "t", "drivers": [{value, rate, accel}], "vectors":
/// {name: {r, theta, v, omega, a, alpha}}, "joints": {name: {x, y, vx, vy, ax, ay}}}` and, with
/// `centres` (already updated to `state`), `"centres": {…}` — the message of the MCAP state channel,
/// described by [`state_schema`]. Written directly, without building a tree, because long runs write
/// millions of them.
pub fn push_state_json(
    buf: &mut String,
    system: &LoopSystem,
    step: usize,
    t: f64,
    input: &[DriverValue],
    state: &State,
    centres: Option<&CentreColumns>,
) {
    use std::fmt::Write as _;
    write!(buf, "{{\"step\":{step},\"t\":").unwrap_or_default();
    push_number(buf, t);
    buf.push_str(",\"drivers\":[");
    for (i, d) in input.iter().enumerate() {
        if i > 0 {
            buf.push(',');
        }
        push_fields(buf, &["value", "rate", "accel"], &[d.value, d.rate, d.accel]);
    }
    buf.push_str("],\"vectors\":{");
    for (i, (v, s)) in system.vectors.iter().zip(&state.vectors).enumerate() {
        if i > 0 {
            buf.push(',');
        }
        push_str(buf, &v.name);
        buf.push(':');
        push_fields(
            buf,
            &["r", "theta", "v", "omega", "a", "alpha"],
            &[s.r, s.theta, s.v, s.omega, s.a, s.alpha],
        );
    }
    buf.push_str("},\"joints\":{");
    for (i, (j, s)) in system.joints.iter().zip(&state.joints).enumerate() {
        if i > 0 {
            buf.push(',');
        }
        push_str(buf, &j.name);
        buf.push(':');
        push_fields(
            buf,
            &["x", "y", "vx", "vy", "ax", "ay"],
            &[s.p.x, s.p.y, s.v.x, s.v.y, s.a.x, s.a.y],
        );
    }
    buf.push('}');
    if let Some(c) = centres {
        c.push_json(buf);
    }
    buf.push('}');
}

fn object_of_numbers(fields: &[&str]) -> Value {
    let props: serde_json::Map<String, Value> = fields
        .iter()
        .map(|f| (f.to_string(), json!({"type": "number"})))
        .collect();
    json!({"type": "object", "properties": props, "required": fields, "additionalProperties": false})
}

/// The JSON Schema of [`push_state_json`] for this mechanism: every vector and joint is required (and
/// every chosen centre, with `centres`; every force, with `forces`).
pub fn state_schema(
    system: &LoopSystem,
    centres: Option<&CentreColumns>,
    forces: Option<&super::forces::ForceColumns>,
) -> Value {
    let vector = object_of_numbers(&["r", "theta", "v", "omega", "a", "alpha"]);
    let joint = object_of_numbers(&["x", "y", "vx", "vy", "ax", "ay"]);
    let names = |it: Vec<&String>| -> Vec<String> { it.into_iter().cloned().collect() };
    let vnames = names(system.vectors.iter().map(|v| &v.name).collect());
    let jnames = names(system.joints.iter().map(|j| &j.name).collect());
    let vprops: serde_json::Map<String, Value> = vnames.iter().map(|n| (n.clone(), vector.clone())).collect();
    let jprops: serde_json::Map<String, Value> = jnames.iter().map(|n| (n.clone(), joint.clone())).collect();
    let mut schema = json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "nbar.State",
        "description": "Kinematic state of a mechanism at one step: lengths in the file's unit, angles in rad, time in s.",
        "type": "object",
        "properties": {
            "step": {"type": "integer", "minimum": 0},
            "t": {"type": "number"},
            "drivers": {
                "type": "array",
                "minItems": system.drivers.len(),
                "maxItems": system.drivers.len(),
                "items": object_of_numbers(&["value", "rate", "accel"])
            },
            "vectors": {"type": "object", "properties": vprops, "required": vnames, "additionalProperties": false},
            "joints": {"type": "object", "properties": jprops, "required": jnames, "additionalProperties": false}
        },
        "required": ["step", "t", "drivers", "vectors", "joints"],
        "additionalProperties": false
    });
    if let Some(c) = centres {
        schema["properties"]["centres"] = c.schema();
        push_required(&mut schema, "centres");
    }
    if let Some(f) = forces {
        schema["properties"]["forces"] = f.schema();
        push_required(&mut schema, "forces");
    }
    schema
}

/// Adds `field` to a schema's required fields.
fn push_required(schema: &mut Value, field: &str) {
    if let Some(r) = schema["required"].as_array_mut() {
        r.push(json!(field));
    }
}

/// The events of a run as JSON.
pub fn events_json(system: &LoopSystem, events: &[Event]) -> Value {
    let driver = system.drivers.first().map(|d| d.name.clone()).unwrap_or_default();
    Value::Array(
        events
            .iter()
            .map(|e| match e {
                Event::Limit { step, t, value, reason } => {
                    json!({"event": "limit", "step": step, "t": t, "driver": driver, "value": value, "reason": reason.to_string()})
                }
                Event::Reversed { step } => json!({"event": "reversed", "step": step}),
                Event::ChangePoint {
                    step,
                    t,
                    value,
                    from,
                    to,
                    taken,
                } => {
                    let taken = match taken {
                        AtChangePoint::Continue => "continue",
                        AtChangePoint::Switch => "switch",
                    };
                    json!({"event": "change-point", "step": step, "t": t, "driver": driver, "value": value, "from": from.to_string(), "to": to.to_string(), "taken": taken})
                }
                Event::Failed { step, t, value, reason } => {
                    json!({"event": "failed", "step": step, "t": t, "driver": driver, "value": value, "reason": reason.to_string()})
                }
                _ => json!({"event": "other"}),
            })
            .collect(),
    )
}

/// JSON: `{"mechanism", "columns": {vectors, joints, drivers}, "steps": [state_json …], "events": […]}`,
/// written as it goes (memory does not grow with the run).
pub struct JsonRecorder<'s, W: Write> {
    out: W,
    system: &'s LoopSystem,
    first: bool,
    buf: String,
    centres: Option<CentreColumns>,
    forces: Option<ForceColumns>,
    /// The steps after the first formatted on worker threads, when there are no centres or forces
    /// to solve per step.
    pipeline: Option<Pipeline>,
}

impl<'s, W: Write> JsonRecorder<'s, W> {
    /// Writes the head of the document; with `centres`, the bodies and the chosen pairs.
    ///
    /// # Errors
    /// When the opening of the document cannot be written to `out`.
    pub fn new(out: W, system: &'s LoopSystem, centres: Option<CentreColumns>) -> io::Result<Self> {
        Self::with_forces(out, system, centres, None)
    }

    /// As [`JsonRecorder::new`], with each step's forces (`"forces": {name: value}`, `null` where
    /// the force equations are singular) and their names in the head (`nbar simulate --forces`).
    ///
    /// # Errors
    /// When the opening of the document cannot be written to `out`.
    pub fn with_forces(
        mut out: W,
        system: &'s LoopSystem,
        centres: Option<CentreColumns>,
        forces: Option<ForceColumns>,
    ) -> io::Result<Self> {
        let mut head = json!({
            "mechanism": system.name,
            "vectors": vector_info(system),
            "joints": system.joints.iter().map(|j| &j.name).collect::<Vec<_>>(),
            "drivers": system.drivers.iter().map(|d| &d.name).collect::<Vec<_>>(),
        });
        if let Some(c) = &centres {
            head["bodies"] = c.bodies_json();
            head["centres"] = c.pairs_json();
        }
        if let Some(f) = &forces {
            head["forces"] = json!(f.csv_header());
        }
        let text = head.to_string();
        // Reopen the object to append the steps array.
        write!(out, "{},\"steps\":[", &text[..text.len() - 1])?;
        let pipeline = (centres.is_none() && forces.is_none()).then(|| {
            let system = std::sync::Arc::new(system.clone());
            Pipeline::new(std::sync::Arc::new(move |row: &Row, buf: &mut Text| {
                buf.text.push_str(",\n");
                push_row_json(&mut buf.text, &system, row);
            }))
        });
        Ok(JsonRecorder {
            out,
            system,
            first: true,
            buf: String::new(),
            centres,
            forces,
            pipeline,
        })
    }
}

impl<W: Write> Recorder for JsonRecorder<'_, W> {
    fn record(&mut self, step: usize, t: f64, input: &[DriverValue], state: &State) -> io::Result<()> {
        if !self.first {
            if let Some(p) = &mut self.pipeline {
                return p.push(&mut to_writer(&mut self.out), step, t, input, state);
            }
            self.out.write_all(b",")?;
        }
        self.first = false;
        self.buf.clear();
        self.buf.push('\n');
        if let Some(c) = &mut self.centres {
            c.update(state);
        }
        push_state_json(
            &mut self.buf,
            self.system,
            step,
            t,
            input,
            state,
            self.centres.as_ref(),
        );
        if let Some(f) = &mut self.forces {
            f.update_into_object(&mut self.buf, state, t)?;
        }
        self.out.write_all(self.buf.as_bytes())
    }

    fn finish(mut self: Box<Self>, events: &[Event]) -> io::Result<()> {
        if let Some(p) = &mut self.pipeline {
            p.finish(&mut to_writer(&mut self.out))?;
        }
        write!(
            self.out,
            "\n],\"events\":{}}}\n",
            events_json(self.system, events)
        )?;
        self.out.flush()
    }
}
