//! Recording a run: every vector's r, θ, ṙ, ω, r̈, α and every joint's position, velocity and
//! acceleration per step, as CSV, as JSON, or as an MCAP recording that opens in Foxglove; and output
//! files written atomically (a temporary file renamed over the target on success), so that a failed run
//! never leaves a half file.

use std::collections::BTreeMap;
use std::io::{self, Seek, Write};
use std::path::{Path, PathBuf};

use nbar_solver::{AtChangePoint, Body, DriverValue, Event, LoopSystem, Mechanism, Role, State};
use serde_json::{Value, json};

/// A destination of per-step records.
pub trait Recorder {
    /// Records one step.
    fn record(&mut self, step: usize, t: f64, input: &[DriverValue], state: &State) -> io::Result<()>;
    /// Writes what closes the output (the events of the run, indexes) and flushes it.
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
/// travel belongs to its carrier), the slider it is the travel of (or `null`), and its kind
/// (`ground`, `link`, `slider` or `extensible`).
pub fn vector_info(system: &LoopSystem) -> Value {
    let joint = |j: Option<usize>| j.map(|j| system.joints[j].name.clone());
    let list: Vec<Value> = system
        .vectors
        .iter()
        .map(|v| {
            let (body, slider, kind) = match &v.role {
                Role::Ground => ("ground".to_string(), None, "ground"),
                Role::Link { link } => (link.clone(), None, "link"),
                Role::Extensible { link } => (link.clone(), None, "extensible"),
                Role::Slider { slider, on } => (
                    on.clone().unwrap_or_else(|| "ground".into()),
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

/// Quotes a CSV field when it needs it (RFC 4180): for the recorders and the sketcher's plot export.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// CSV: comment lines (`#`) naming the mechanism and, per vector, what [`vector_info`] gives; one
/// header row of [`columns`]; one row per step. Numbers in the shortest form that reads back to the
/// same double.
pub struct CsvRecorder<W: Write> {
    out: W,
    line: String,
}

impl<W: Write> CsvRecorder<W> {
    /// Writes the header.
    pub fn new(mut out: W, system: &LoopSystem) -> io::Result<Self> {
        // One line each; a name cannot break out of its comment line.
        let one_line = |s: &str| s.replace(['\n', '\r'], " ");
        writeln!(
            out,
            "# nbar {}: {}",
            env!("CARGO_PKG_VERSION"),
            one_line(system.name.as_deref().unwrap_or("unnamed mechanism"))
        )?;
        for v in vector_info(system).as_array().into_iter().flatten() {
            let field = |k: &str| one_line(v[k].as_str().unwrap_or("-"));
            writeln!(
                out,
                "# vector {}: from {} to {}, body {}, slider {}, kind {}",
                field("name"),
                field("from"),
                field("to"),
                field("body"),
                field("slider"),
                field("kind")
            )?;
        }
        let header: Vec<String> = columns(system).iter().map(|c| csv_field(c)).collect();
        writeln!(out, "{}", header.join(","))?;
        Ok(CsvRecorder {
            out,
            line: String::new(),
        })
    }
}

impl<W: Write> Recorder for CsvRecorder<W> {
    fn record(&mut self, step: usize, t: f64, input: &[DriverValue], state: &State) -> io::Result<()> {
        use std::fmt::Write as _;
        self.line.clear();
        // Writing to a String cannot fail.
        let _ = write!(self.line, "{step},{t}");
        for d in input {
            let _ = write!(self.line, ",{},{},{}", d.value, d.rate, d.accel);
        }
        for v in &state.vectors {
            let _ = write!(
                self.line,
                ",{},{},{},{},{},{}",
                v.r, v.theta, v.v, v.omega, v.a, v.alpha
            );
        }
        for j in &state.joints {
            let _ = write!(
                self.line,
                ",{},{},{},{},{},{}",
                j.p.x, j.p.y, j.v.x, j.v.y, j.a.x, j.a.y
            );
        }
        self.line.push('\n');
        self.out.write_all(self.line.as_bytes())
    }

    fn finish(mut self: Box<Self>, _events: &[Event]) -> io::Result<()> {
        self.out.flush()
    }
}

/// Appends x in the shortest form that reads back to the same double: plain for ordinary magnitudes,
/// with an exponent for very small or very large ones (both valid JSON and CSV numbers).
pub fn push_number(buf: &mut String, x: f64) {
    use std::fmt::Write as _;
    let a = x.abs();
    // Writing to a String cannot fail.
    let _ = if a == 0.0 || (1e-5..1e16).contains(&a) {
        write!(buf, "{x}")
    } else {
        write!(buf, "{x:e}")
    };
}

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

/// Appends one step as a JSON object: `{"step", "t", "drivers": [{value, rate, accel}], "vectors":
/// {name: {r, theta, v, omega, a, alpha}}, "joints": {name: {x, y, vx, vy, ax, ay}}}` — the message of
/// the MCAP state channel, described by [`state_schema`]. Written directly, without building a tree,
/// because long runs write millions of them.
pub fn push_state_json(
    buf: &mut String,
    system: &LoopSystem,
    step: usize,
    t: f64,
    input: &[DriverValue],
    state: &State,
) {
    use std::fmt::Write as _;
    let _ = write!(buf, "{{\"step\":{step},\"t\":");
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
    buf.push_str("}}");
}

fn object_of_numbers(fields: &[&str]) -> Value {
    let props: serde_json::Map<String, Value> = fields
        .iter()
        .map(|f| (f.to_string(), json!({"type": "number"})))
        .collect();
    json!({"type": "object", "properties": props, "required": fields, "additionalProperties": false})
}

/// The JSON Schema of [`state_json`] for this mechanism: every vector and joint is required.
pub fn state_schema(system: &LoopSystem) -> Value {
    let vector = object_of_numbers(&["r", "theta", "v", "omega", "a", "alpha"]);
    let joint = object_of_numbers(&["x", "y", "vx", "vy", "ax", "ay"]);
    let names = |it: Vec<&String>| -> Vec<String> { it.into_iter().cloned().collect() };
    let vnames = names(system.vectors.iter().map(|v| &v.name).collect());
    let jnames = names(system.joints.iter().map(|j| &j.name).collect());
    let vprops: serde_json::Map<String, Value> = vnames.iter().map(|n| (n.clone(), vector.clone())).collect();
    let jprops: serde_json::Map<String, Value> = jnames.iter().map(|n| (n.clone(), joint.clone())).collect();
    json!({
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
    })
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
}

impl<'s, W: Write> JsonRecorder<'s, W> {
    /// Writes the head of the document.
    pub fn new(mut out: W, system: &'s LoopSystem) -> io::Result<Self> {
        let head = json!({
            "mechanism": system.name,
            "vectors": vector_info(system),
            "joints": system.joints.iter().map(|j| &j.name).collect::<Vec<_>>(),
            "drivers": system.drivers.iter().map(|d| &d.name).collect::<Vec<_>>(),
        });
        let text = head.to_string();
        // Reopen the object to append the steps array.
        write!(out, "{},\"steps\":[", &text[..text.len() - 1])?;
        Ok(JsonRecorder {
            out,
            system,
            first: true,
            buf: String::new(),
        })
    }
}

impl<W: Write> Recorder for JsonRecorder<'_, W> {
    fn record(&mut self, step: usize, t: f64, input: &[DriverValue], state: &State) -> io::Result<()> {
        if !self.first {
            self.out.write_all(b",")?;
        }
        self.first = false;
        self.buf.clear();
        self.buf.push('\n');
        push_state_json(&mut self.buf, self.system, step, t, input, state);
        self.out.write_all(self.buf.as_bytes())
    }

    fn finish(mut self: Box<Self>, events: &[Event]) -> io::Result<()> {
        write!(
            self.out,
            "\n],\"events\":{}}}\n",
            events_json(self.system, events)
        )?;
        self.out.flush()
    }
}

/// Appends a `foxglove.SceneUpdate` message drawing the mechanism in the x–y plane: each link as a
/// line through its joints (closed for a plate), each joint as a sphere (ground joints grey).
pub fn push_scene_update(
    buf: &mut String,
    system: &LoopSystem,
    bodies: &[Body],
    state: &State,
    log_time_ns: u64,
) {
    use std::fmt::Write as _;
    const IDENTITY: &str = r#""orientation":{"x":0,"y":0,"z":0,"w":1}"#;
    let size = system.size();
    let point = |buf: &mut String, x: f64, y: f64| {
        buf.push_str("{\"x\":");
        push_number(buf, x);
        buf.push_str(",\"y\":");
        push_number(buf, y);
        buf.push_str(",\"z\":0}");
    };
    let _ = write!(
        buf,
        r#"{{"deletions":[],"entities":[{{"timestamp":{{"sec":{},"nsec":{}}},"frame_id":"world","id":"mechanism","lifetime":{{"sec":0,"nsec":0}},"frame_locked":false,"metadata":[],"arrows":[],"cubes":[],"cylinders":[],"triangles":[],"texts":[],"models":[],"spheres":["#,
        log_time_ns / 1_000_000_000,
        log_time_ns % 1_000_000_000
    );
    let d = 0.03 * size;
    for (i, (j, s)) in system.joints.iter().zip(&state.joints).enumerate() {
        if i > 0 {
            buf.push(',');
        }
        buf.push_str("{\"pose\":{\"position\":");
        point(buf, s.p.x, s.p.y);
        let _ = write!(buf, ",{IDENTITY}}},\"size\":{{\"x\":");
        push_number(buf, d);
        buf.push_str(",\"y\":");
        push_number(buf, d);
        buf.push_str(",\"z\":");
        push_number(buf, d);
        buf.push_str(if j.ground {
            r#"},"color":{"r":0.45,"g":0.45,"b":0.45,"a":1}}"#
        } else {
            r#"},"color":{"r":0.9,"g":0.5,"b":0.1,"a":1}}"#
        });
    }
    buf.push_str("],\"lines\":[");
    let mut first = true;
    for b in bodies.iter().filter(|b| b.angle.is_some() && b.joints.len() >= 2) {
        if !first {
            buf.push(',');
        }
        first = false;
        let _ = write!(
            buf,
            r#"{{"type":{},"pose":{{"position":{{"x":0,"y":0,"z":0}},{IDENTITY}}},"thickness":"#,
            if b.joints.len() > 2 { 1 } else { 0 }
        );
        push_number(buf, 0.01 * size);
        buf.push_str(r#","scale_invariant":false,"color":{"r":0.2,"g":0.4,"b":0.8,"a":1},"colors":[],"indices":[],"points":["#);
        for (i, &j) in b.joints.iter().enumerate() {
            if i > 0 {
                buf.push(',');
            }
            point(buf, state.joints[j].p.x, state.joints[j].p.y);
        }
        buf.push_str("]}");
    }
    buf.push_str("]}]}");
}

/// A JSON Schema for the `foxglove.SceneUpdate` messages nbar writes (the parts of the published
/// schema that they use, with its field names, types and required fields).
pub fn scene_update_schema() -> Value {
    let number = json!({"type": "number"});
    let xyz = json!({"type": "object", "properties": {"x": number, "y": number, "z": number}, "required": ["x", "y", "z"]});
    let quaternion = json!({"type": "object", "properties": {"x": number, "y": number, "z": number, "w": number}, "required": ["x", "y", "z", "w"]});
    let pose = json!({"type": "object", "properties": {"position": xyz, "orientation": quaternion}, "required": ["position", "orientation"]});
    let color = json!({"type": "object", "properties": {"r": number, "g": number, "b": number, "a": number}, "required": ["r", "g", "b", "a"]});
    let time = json!({"type": "object", "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}, "required": ["sec", "nsec"]});
    let line = json!({
        "title": "foxglove.LinePrimitive",
        "type": "object",
        "properties": {
            "type": {"enum": [0, 1, 2]},
            "pose": pose, "thickness": number, "scale_invariant": {"type": "boolean"},
            "points": {"type": "array", "items": xyz},
            "color": color, "colors": {"type": "array", "items": color},
            "indices": {"type": "array", "items": {"type": "integer", "minimum": 0}}
        },
        "required": ["type", "pose", "thickness", "scale_invariant", "points", "color", "colors", "indices"]
    });
    let sphere = json!({
        "title": "foxglove.SpherePrimitive",
        "type": "object",
        "properties": {"pose": pose, "size": xyz, "color": color},
        "required": ["pose", "size", "color"]
    });
    let unused = json!({"type": "array", "maxItems": 0});
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "foxglove.SceneUpdate",
        "description": "An update to the entities displayed in a 3D scene",
        "type": "object",
        "properties": {
            "deletions": {"type": "array", "maxItems": 0},
            "entities": {"type": "array", "items": {
                "title": "foxglove.SceneEntity",
                "type": "object",
                "properties": {
                    "timestamp": time, "frame_id": {"type": "string"}, "id": {"type": "string"},
                    "lifetime": time, "frame_locked": {"type": "boolean"},
                    "metadata": {"type": "array", "items": {"type": "object", "properties": {"key": {"type": "string"}, "value": {"type": "string"}}, "required": ["key", "value"]}},
                    "arrows": unused, "cubes": unused, "spheres": {"type": "array", "items": sphere},
                    "cylinders": unused, "lines": {"type": "array", "items": line},
                    "triangles": unused, "texts": unused, "models": unused
                },
                "required": ["timestamp", "frame_id", "id", "lifetime", "frame_locked", "metadata", "arrows", "cubes",
                             "spheres", "cylinders", "lines", "triangles", "texts", "models"]
            }}
        },
        "required": ["deletions", "entities"]
    })
}

/// Topic of the per-step state.
pub const STATE_TOPIC: &str = "/nbar/state";
/// Topic of the 3-D scene.
pub const SCENE_TOPIC: &str = "/nbar/scene";

/// MCAP: a state channel (JSON, [`state_schema`]) and a `foxglove.SceneUpdate` channel per step, the
/// mechanism file as an attachment and the nbar version as metadata. Message times are the run's t in
/// nanoseconds; in a sweep (where t does not advance) each step counts one millisecond.
pub struct McapRecorder<'m, W: Write + Seek> {
    writer: mcap::Writer<W>,
    mechanism: &'m Mechanism,
    bodies: Vec<Body>,
    state_channel: u16,
    scene_channel: u16,
    sweep: bool,
    buf: String,
}

fn mcap_error(e: mcap::McapError) -> io::Error {
    io::Error::other(e)
}

impl<'m, W: Write + Seek> McapRecorder<'m, W> {
    /// Starts the recording; `file` is the mechanism file's name and bytes, attached as they are.
    pub fn new(
        out: W,
        mechanism: &'m Mechanism,
        file: (&str, &[u8]),
        sweep: bool,
        bodies: Vec<Body>,
    ) -> io::Result<Self> {
        Self::start(out, mechanism, file, sweep, bodies, true)
    }

    fn start(
        out: W,
        mechanism: &'m Mechanism,
        file: (&str, &[u8]),
        sweep: bool,
        bodies: Vec<Body>,
        seek: bool,
    ) -> io::Result<Self> {
        let options = mcap::WriteOptions::new()
            .profile("")
            .disable_seeking(!seek)
            .library(format!("nbar {}", env!("CARGO_PKG_VERSION")));
        let mut writer = options.create(out).map_err(mcap_error)?;
        let system = &mechanism.system;
        let state_schema = writer
            .add_schema(
                "nbar.State",
                "jsonschema",
                state_schema(system).to_string().as_bytes(),
            )
            .map_err(mcap_error)?;
        let scene_schema = writer
            .add_schema(
                "foxglove.SceneUpdate",
                "jsonschema",
                scene_update_schema().to_string().as_bytes(),
            )
            .map_err(mcap_error)?;
        let state_channel = writer
            .add_channel(state_schema, STATE_TOPIC, "json", &BTreeMap::new())
            .map_err(mcap_error)?;
        let scene_channel = writer
            .add_channel(scene_schema, SCENE_TOPIC, "json", &BTreeMap::new())
            .map_err(mcap_error)?;
        writer
            .attach(&mcap::Attachment {
                log_time: 0,
                create_time: 0,
                name: file.0.to_string(),
                media_type: "application/json".into(),
                data: std::borrow::Cow::Borrowed(file.1),
            })
            .map_err(mcap_error)?;
        let mut meta = BTreeMap::new();
        meta.insert("version".to_string(), env!("CARGO_PKG_VERSION").to_string());
        meta.insert("mechanism".to_string(), system.name.clone().unwrap_or_default());
        meta.insert("vectors".to_string(), vector_info(system).to_string());
        writer
            .write_metadata(&mcap::records::Metadata {
                name: "nbar".into(),
                metadata: meta,
            })
            .map_err(mcap_error)?;
        Ok(McapRecorder {
            writer,
            mechanism,
            bodies,
            state_channel,
            scene_channel,
            sweep,
            buf: String::new(),
        })
    }
}

impl<'m, W: Write> McapRecorder<'m, mcap::write::NoSeek<W>> {
    /// Starts a recording to an output that cannot seek (standard output, a pipe): it is written as
    /// it goes, each chunk buffered until it is complete, so memory stays bounded by a chunk and the
    /// summary, however long the run.
    pub fn streaming(
        out: W,
        mechanism: &'m Mechanism,
        file: (&str, &[u8]),
        sweep: bool,
        bodies: Vec<Body>,
    ) -> io::Result<Self> {
        Self::start(
            mcap::write::NoSeek::new(out),
            mechanism,
            file,
            sweep,
            bodies,
            false,
        )
    }
}

impl<W: Write + Seek> Recorder for McapRecorder<'_, W> {
    fn record(&mut self, step: usize, t: f64, input: &[DriverValue], state: &State) -> io::Result<()> {
        let ns = if self.sweep {
            step as u64 * 1_000_000
        } else {
            (t.max(0.0) * 1e9).round() as u64
        };
        let system = &self.mechanism.system;
        let sequence = step as u32;
        self.buf.clear();
        push_state_json(&mut self.buf, system, step, t, input, state);
        self.writer
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: self.state_channel,
                    sequence,
                    log_time: ns,
                    publish_time: ns,
                },
                self.buf.as_bytes(),
            )
            .map_err(mcap_error)?;
        self.buf.clear();
        push_scene_update(&mut self.buf, system, &self.bodies, state, ns);
        self.writer
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: self.scene_channel,
                    sequence,
                    log_time: ns,
                    publish_time: ns,
                },
                self.buf.as_bytes(),
            )
            .map_err(mcap_error)
    }

    fn finish(mut self: Box<Self>, events: &[Event]) -> io::Result<()> {
        let mut meta = BTreeMap::new();
        meta.insert(
            "events".to_string(),
            events_json(&self.mechanism.system, events).to_string(),
        );
        self.writer
            .write_metadata(&mcap::records::Metadata {
                name: "nbar.events".into(),
                metadata: meta,
            })
            .map_err(mcap_error)?;
        self.writer.finish().map_err(mcap_error)?;
        Ok(())
    }
}

/// A file written under a temporary name beside its target and renamed over it by [`commit`]; dropped
/// without a commit, the temporary file is removed and the target is untouched.
///
/// The temporary name is `.STEM.nbar-PID.tmp` in the target's folder, STEM the target's name (cut,
/// with a hash of the whole name, where it would not fit the 255 bytes a name may have), so that a
/// temporary left by a killed run is recognisable: creating an atomic file removes the temporaries of
/// the same target whose process no longer runs.
///
/// [`commit`]: AtomicFile::commit
pub struct AtomicFile {
    target: PathBuf,
    temp: PathBuf,
    file: Option<io::BufWriter<std::fs::File>>,
}

/// The longest target name kept whole in a temporary's name (bytes): with the dot, `.nbar-`, a
/// process id and `.tmp` it stays within the 255 bytes of a file name.
const TEMP_STEM_MAX: usize = 200;

/// The STEM of a target's temporary names (see [`AtomicFile`]).
fn temp_stem(name: &str) -> String {
    if name.len() <= TEMP_STEM_MAX {
        return name.to_string();
    }
    let mut cut = TEMP_STEM_MAX - 17;
    while !name.is_char_boundary(cut) {
        cut -= 1;
    }
    // FNV-1a: stable across runs and platforms, so a later run finds the same stem.
    let hash = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    });
    format!("{}~{hash:016x}", &name[..cut])
}

/// Whether process `pid` still runs (where that cannot be known, a temporary younger than a day is
/// taken to be in use).
fn process_runs(pid: u32, temp: &Path) -> bool {
    if cfg!(target_os = "linux") {
        return Path::new(&format!("/proc/{pid}")).exists();
    }
    std::fs::metadata(temp)
        .and_then(|m| m.modified())
        .ok()
        .and_then(|t| t.elapsed().ok())
        .is_none_or(|age| age.as_secs() < 86_400)
}

/// Removes the temporaries of `stem` in `dir` left by runs that no longer run.
fn remove_stale(dir: &Path, stem: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let prefix = format!(".{stem}.nbar-");
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name
            .to_str()
            .and_then(|n| n.strip_prefix(&prefix))
            .and_then(|n| n.strip_suffix(".tmp"))
            .and_then(|n| n.parse::<u32>().ok())
        else {
            continue;
        };
        let path = entry.path();
        if pid != std::process::id() && !process_runs(pid, &path) {
            let _ = std::fs::remove_file(&path);
        }
    }
}

impl AtomicFile {
    /// Creates the temporary file in the target's folder (removing stale ones of the same target).
    pub fn create(target: &Path) -> io::Result<AtomicFile> {
        let dir = target
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let Some(name) = target.file_name() else {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "not a file name (a folder, or `..`)",
            ));
        };
        let stem = temp_stem(&name.to_string_lossy());
        remove_stale(dir, &stem);
        let temp = dir.join(format!(".{stem}.nbar-{}.tmp", std::process::id()));
        let file = std::fs::File::create(&temp)?;
        Ok(AtomicFile {
            target: target.to_path_buf(),
            temp,
            file: Some(io::BufWriter::new(file)),
        })
    }

    /// Flushes and syncs the temporary file, so that only the rename is left to [`Self::commit`]: a
    /// command with several outputs prepares them all before it renames any.
    pub fn prepare(&mut self) -> io::Result<()> {
        if let Some(f) = &mut self.file {
            f.flush()?;
            f.get_ref().sync_all()?;
        }
        Ok(())
    }

    /// Flushes, syncs and renames the temporary file over the target.
    pub fn commit(mut self) -> io::Result<()> {
        self.prepare()?;
        // Closed before the rename (some systems refuse to rename an open file).
        drop(self.file.take());
        std::fs::rename(&self.temp, &self.target).inspect_err(|_| {
            let _ = std::fs::remove_file(&self.temp);
        })
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match &mut self.file {
            Some(f) => f.write(buf),
            None => Err(io::Error::other("file already committed")),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match &mut self.file {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}

impl Seek for AtomicFile {
    fn seek(&mut self, pos: io::SeekFrom) -> io::Result<u64> {
        match &mut self.file {
            Some(f) => f.seek(pos),
            None => Err(io::Error::other("file already committed")),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// Reads a mechanism file, at most [`nbar_solver::MAX_FILE_BYTES`] of it (a larger file, or an endless
/// one such as `/dev/zero`, is refused after reading one byte more), opening it once (a FIFO can be
/// read only once).
pub fn read_input(path: &Path) -> io::Result<Vec<u8>> {
    use std::io::Read;
    let limit = nbar_solver::MAX_FILE_BYTES as u64;
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(limit + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!(
                "larger than {} MiB, the most a mechanism file may hold",
                limit >> 20
            ),
        ));
    }
    Ok(bytes)
}

/// Writes `bytes` to `target` atomically.
pub fn write_atomic(target: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut f = AtomicFile::create(target)?;
    f.write_all(bytes)?;
    f.commit()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn an_uncommitted_file_leaves_the_old_one_intact() {
        let dir = std::env::temp_dir().join(format!("nbar-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("out.csv");
        std::fs::write(&target, "old").unwrap();
        {
            let mut f = AtomicFile::create(&target).unwrap();
            f.write_all(b"half a new fi").unwrap();
            // A failure here: dropped without commit.
        }
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old");
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "the temporary file is removed"
        );
        write_atomic(&target, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn numbers_read_back_exactly() {
        for x in [
            0.0,
            -0.0,
            1.0,
            -2.5,
            1e-20,
            6.02e23,
            1.0 / 3.0,
            f64::MIN_POSITIVE,
            1e15,
            1e16,
            123456.789e-10,
        ] {
            let mut s = String::new();
            push_number(&mut s, x);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{x} → {s}");
            assert_eq!(
                serde_json::from_str::<f64>(&s).unwrap().to_bits(),
                x.to_bits(),
                "{x} → {s}"
            );
        }
    }

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(csv_field("a.r"), "a.r");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"x\""), "\"say \"\"x\"\"\"");
    }
}
