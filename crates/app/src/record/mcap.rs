//! The MCAP recorder: the per-step state (JSON, with its schema) and a `foxglove.SceneUpdate` per
//! step, the mechanism file as an attachment, the run's events and the version as metadata.

use std::collections::BTreeMap;
use std::io::{self, Seek, Write};

use nbar_solver::{Body, DriverValue, Event, LoopSystem, Mechanism, State};
use serde_json::{Value, json};

use super::centres::CentreColumns;
use super::forces::ForceColumns;
use super::json::{events_json, push_row_json, push_state_json, state_schema};
use super::number::{COORDINATE_TOLERANCE, push_coordinate, push_number};
use super::pipeline::{Chunk, Pipeline, Row, Text};
use super::recorder::{Recorder, vector_info};

/// An identity rotation, as a scene's poses write it.
const IDENTITY: &str = r#""orientation":{"x":0,"y":0,"z":0,"w":1}"#;

/// Appends a `foxglove.SceneUpdate` message drawing the mechanism in the x–y plane: the links as one
/// line list over the joints (a segment a link, a plate's outline closed), each joint as a sphere
/// (ground joints grey), and each of `arrows` (a tail and the arrow's vector) as a red arrow: the
/// pins' forces. Its coordinates are written at the precision they are drawn at (see
/// `push_coordinate`): the state message beside it carries every digit.
pub fn push_scene_update(
    buf: &mut String,
    system: &LoopSystem,
    bodies: &[Body],
    state: &State,
    arrows: &[(glam::DVec2, glam::DVec2)],
    log_time_ns: u64,
) {
    use std::fmt::Write as _;
    let size = system.size();
    let tolerance = COORDINATE_TOLERANCE * size;
    let point = |buf: &mut String, x: f64, y: f64| {
        buf.push_str("{\"x\":");
        push_coordinate(buf, x, tolerance);
        buf.push_str(",\"y\":");
        push_coordinate(buf, y, tolerance);
        buf.push_str(",\"z\":0}");
    };
    write!(
        buf,
        r#"{{"deletions":[],"entities":[{{"timestamp":{{"sec":{},"nsec":{}}},"frame_id":"world","id":"mechanism","lifetime":{{"sec":0,"nsec":0}},"frame_locked":false,"metadata":[],"cubes":[],"cylinders":[],"triangles":[],"texts":[],"models":[],"arrows":["#,
        log_time_ns / 1_000_000_000,
        log_time_ns % 1_000_000_000
    ).unwrap_or_default();
    for (i, (from, v)) in arrows.iter().enumerate() {
        if i > 0 {
            buf.push(',');
        }
        // The arrow points along +x of its pose: turned about z by the force's angle.
        let (len, half) = (v.length(), 0.5 * v.to_angle());
        buf.push_str("{\"pose\":{\"position\":");
        point(buf, from.x, from.y);
        buf.push_str(",\"orientation\":{\"x\":0,\"y\":0,\"z\":");
        push_number(buf, half.sin());
        buf.push_str(",\"w\":");
        push_number(buf, half.cos());
        buf.push_str("}},\"shaft_length\":");
        push_number(buf, 0.8 * len);
        buf.push_str(",\"shaft_diameter\":");
        push_number(buf, 0.008 * size);
        buf.push_str(",\"head_length\":");
        push_number(buf, 0.2 * len);
        buf.push_str(",\"head_diameter\":");
        push_number(buf, 0.024 * size);
        buf.push_str(r#","color":{"r":0.8,"g":0.12,"b":0.12,"a":1}}"#);
    }
    buf.push_str("],\"spheres\":[");
    let d = 0.03 * size;
    for (i, (j, s)) in system.joints.iter().zip(&state.joints).enumerate() {
        if i > 0 {
            buf.push(',');
        }
        buf.push_str("{\"pose\":{\"position\":");
        point(buf, s.p.x, s.p.y);
        write!(buf, ",{IDENTITY}}},\"size\":{{\"x\":").unwrap_or_default();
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
    push_links(buf, bodies, state, size, &point);
    buf.push_str("]}]}");
}

/// The links of a scene update: one line list over the joints, each joint's position once (by
/// `point`), a segment a link and a plate's outline closed; nothing where no link moves.
fn push_links(
    buf: &mut String,
    bodies: &[Body],
    state: &State,
    size: f64,
    point: &dyn Fn(&mut String, f64, f64),
) {
    use std::fmt::Write as _;
    let mut links = bodies
        .iter()
        .filter(|b| b.angle.is_some() && b.joints.len() >= 2)
        .peekable();
    if links.peek().is_some() {
        buf.push_str(r#"{"type":2,"pose":{"position":{"x":0,"y":0,"z":0},"#);
        buf.push_str(IDENTITY);
        buf.push_str(r#"},"thickness":"#);
        push_number(buf, 0.01 * size);
        buf.push_str(
            r#","scale_invariant":false,"color":{"r":0.2,"g":0.4,"b":0.8,"a":1},"colors":[],"indices":["#,
        );
        let mut first = true;
        for b in links {
            let n = b.joints.len();
            let segments = if n > 2 { n } else { 1 };
            for k in 0..segments {
                let (from, to) = (b.joints[k], b.joints[(k + 1) % n]);
                if !first {
                    buf.push(',');
                }
                first = false;
                write!(buf, "{from},{to}").unwrap_or_default();
            }
        }
        buf.push_str("],\"points\":[");
        for (i, s) in state.joints.iter().enumerate() {
            if i > 0 {
                buf.push(',');
            }
            point(buf, s.p.x, s.p.y);
        }
        buf.push_str("]}");
    }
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
    let arrow = json!({
        "title": "foxglove.ArrowPrimitive",
        "type": "object",
        "properties": {
            "pose": pose, "shaft_length": number, "shaft_diameter": number, "head_length": number,
            "head_diameter": number, "color": color
        },
        "required": ["pose", "shaft_length", "shaft_diameter", "head_length", "head_diameter", "color"]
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
                    "arrows": {"type": "array", "items": arrow}, "cubes": unused, "spheres": {"type": "array", "items": sphere},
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

/// MCAP: a state channel (JSON, [`state_schema`]) and a `foxglove.SceneUpdate` channel per step
/// (with the pins' forces as arrows when it records forces), the mechanism file as an attachment
/// and the nbar version as metadata. Message times are the run's t in
/// nanoseconds; in a sweep (where t does not advance) each step counts one millisecond.
pub struct McapRecorder<'m, W: Write + Seek> {
    writer: mcap::Writer<W>,
    mechanism: &'m Mechanism,
    bodies: Vec<Body>,
    state_channel: u16,
    scene_channel: u16,
    sweep: bool,
    buf: String,
    centres: Option<CentreColumns>,
    forces: Option<ForceColumns>,
    /// Length per unit force of the force arrows: fixed at the first step with forces, so that the
    /// arrows' lengths compare over the run.
    arrow_scale: Option<f64>,
    /// Both messages of each step formatted on worker threads, when there are no centres or
    /// forces to solve per step.
    pipeline: Option<Pipeline>,
}

/// A message's log time: the step's time in nanoseconds, or a millisecond a step for a sweep.
fn log_time(sweep: bool, step: usize, t: f64) -> u64 {
    if sweep {
        step as u64 * 1_000_000
    } else {
        (t.max(0.0) * 1e9).round() as u64
    }
}

/// Writes a formatted chunk's messages: per row, its state message and its scene update (the two
/// pieces the format marked).
fn write_chunk<W: Write + Seek>(
    writer: &mut mcap::Writer<W>,
    channels: [u16; 2],
    sweep: bool,
    c: &Chunk<'_>,
) -> io::Result<()> {
    let mut from = 0;
    for (k, row) in c.rows.iter().enumerate() {
        let ns = log_time(sweep, row.step, row.t);
        for (piece, channel) in channels.into_iter().enumerate() {
            let to = c.ends[2 * k + piece];
            writer
                .write_to_known_channel(
                    &mcap::records::MessageHeader {
                        channel_id: channel,
                        sequence: row.step as u32,
                        log_time: ns,
                        publish_time: ns,
                    },
                    &c.text.as_bytes()[from..to],
                )
                .map_err(mcap_error)?;
            from = to;
        }
    }
    Ok(())
}

fn mcap_error(e: mcap::McapError) -> io::Error {
    io::Error::other(e)
}

/// How a recording is written.
#[derive(Debug, Clone)]
pub struct McapOptions {
    /// The run is a sweep, whose time does not advance: log times one millisecond a step.
    pub sweep: bool,
    /// Chunks compressed with zstd where the build has it (natively; a browser's bundle goes
    /// without the C library and writes them uncompressed).
    pub compressed: bool,
    /// The instant centres the state messages carry, if any.
    pub centres: Option<CentreColumns>,
    /// The forces the state messages carry and the scene draws as arrows, if any.
    pub forces: Option<ForceColumns>,
}

/// The compression of a recording's chunks (see [`McapOptions::compressed`]).
fn chunk_compression(compressed: bool) -> Option<mcap::Compression> {
    if !compressed {
        return None;
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        Some(mcap::Compression::Zstd)
    }
    #[cfg(target_arch = "wasm32")]
    {
        None
    }
}

impl<'m, W: Write + Seek> McapRecorder<'m, W> {
    /// Starts the recording; `file` is the mechanism file's name and bytes, attached as they are.
    ///
    /// # Errors
    /// When the MCAP header, schemas, channels or the attachment cannot be written to `out`.
    pub fn new(
        out: W,
        mechanism: &'m Mechanism,
        file: (&str, &[u8]),
        how: McapOptions,
        bodies: Vec<Body>,
    ) -> io::Result<Self> {
        Self::start(out, mechanism, file, how, bodies, true)
    }

    fn start(
        out: W,
        mechanism: &'m Mechanism,
        file: (&str, &[u8]),
        how: McapOptions,
        bodies: Vec<Body>,
        seek: bool,
    ) -> io::Result<Self> {
        let sweep = how.sweep;
        let options = mcap::WriteOptions::new()
            .profile("")
            .compression(chunk_compression(how.compressed))
            .disable_seeking(!seek)
            .library(format!("nbar {}", env!("CARGO_PKG_VERSION")));
        // zstd's fastest level: a recording is written far more often than it is moved. On the
        // writing thread: zstd's own workers would split no 1 MB chunk, only copy it about and make
        // the writer wait for it (a 10⁶-step recording took 7 % longer that way, docs/BENCHMARKS.md).
        #[cfg(not(target_arch = "wasm32"))]
        let options = options.compression_level(1).compression_threads(0);
        let mut writer = options.create(out).map_err(mcap_error)?;
        let system = mechanism.system();
        let state_schema = writer
            .add_schema(
                "nbar.State",
                "jsonschema",
                state_schema(system, how.centres.as_ref(), how.forces.as_ref())
                    .to_string()
                    .as_bytes(),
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
        let pipeline = (how.centres.is_none() && how.forces.is_none()).then(|| {
            let (system, bodies) = (std::sync::Arc::new(system.clone()), bodies.clone());
            Pipeline::new(std::sync::Arc::new(move |row: &Row, out: &mut Text| {
                push_row_json(&mut out.text, &system, row);
                out.mark();
                let ns = log_time(sweep, row.step, row.t);
                push_scene_update(&mut out.text, &system, &bodies, &row.state, &[], ns);
                out.mark();
            }))
        });
        Ok(McapRecorder {
            pipeline,
            writer,
            mechanism,
            bodies,
            state_channel,
            scene_channel,
            sweep,
            buf: String::new(),
            centres: how.centres,
            forces: how.forces,
            arrow_scale: None,
        })
    }
}

impl<'m, W: Write> McapRecorder<'m, mcap::write::NoSeek<W>> {
    /// Starts a recording to an output that cannot seek (standard output, a pipe): it is written as
    /// it goes, each chunk buffered until it is complete, so memory stays bounded by a chunk and the
    /// summary, however long the run.
    ///
    /// # Errors
    /// When the MCAP header, schemas or channels cannot be written to `out`.
    pub fn streaming(
        out: W,
        mechanism: &'m Mechanism,
        file: (&str, &[u8]),
        how: McapOptions,
        bodies: Vec<Body>,
    ) -> io::Result<Self> {
        Self::start(mcap::write::NoSeek::new(out), mechanism, file, how, bodies, false)
    }
}

impl<W: Write + Seek> Recorder for McapRecorder<'_, W> {
    fn record(&mut self, step: usize, t: f64, input: &[DriverValue], state: &State) -> io::Result<()> {
        if let Some(p) = &mut self.pipeline {
            let channels = [self.state_channel, self.scene_channel];
            let (writer, sweep) = (&mut self.writer, self.sweep);
            return p.push(
                &mut |c| write_chunk(writer, channels, sweep, &c),
                step,
                t,
                input,
                state,
            );
        }
        let ns = log_time(self.sweep, step, t);
        let system = self.mechanism.system();
        let sequence = step as u32;
        self.buf.clear();
        if let Some(c) = &mut self.centres {
            c.update(state);
        }
        push_state_json(
            &mut self.buf,
            system,
            step,
            t,
            input,
            state,
            self.centres.as_ref(),
        );
        let mut arrows = Vec::new();
        if let Some(f) = &mut self.forces {
            f.update_into_object(&mut self.buf, state, t)?;
            arrows = f.pin_forces(state);
            let max = arrows.iter().map(|(_, v)| v.length()).fold(0.0, f64::max);
            if self.arrow_scale.is_none() && max > 0.0 {
                self.arrow_scale = Some(0.25 * system.size() / max);
            }
            let k = self.arrow_scale.unwrap_or(0.0);
            arrows.retain(|(_, v)| v.length() > 1e-12 * max);
            arrows.iter_mut().for_each(|(_, v)| *v *= k);
        }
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
        push_scene_update(&mut self.buf, system, &self.bodies, state, &arrows, ns);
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
        if let Some(p) = &mut self.pipeline {
            let channels = [self.state_channel, self.scene_channel];
            let (writer, sweep) = (&mut self.writer, self.sweep);
            p.finish(&mut |c| write_chunk(writer, channels, sweep, &c))?;
        }
        let mut meta = BTreeMap::new();
        meta.insert(
            "events".to_string(),
            events_json(self.mechanism.system(), events).to_string(),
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

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// Messages formatted on worker threads come out as the recorder formats them one by one: per
    /// step, the state message then the scene update, each with the step's sequence and log time,
    /// over several chunks of a run of Jansen's leg.
    #[test]
    fn threaded_messages_are_the_messages_in_turn() {
        let m = Mechanism::from_json(include_str!("../../../../assets/examples/jansen.json")).unwrap();
        let options = nbar_solver::SimulationOptions {
            schedule: nbar_solver::Schedule::Time {
                dt: m.turn_dt(),
                steps: 2200,
            },
            ..Default::default()
        };
        let mut sim = nbar_solver::Simulation::new(&m, options).unwrap();
        let how = McapOptions {
            sweep: false,
            compressed: true,
            centres: None,
            forces: None,
        };
        let bodies = m.system().bodies();
        let mut out = std::io::Cursor::new(Vec::new());
        let mut rec =
            Box::new(McapRecorder::new(&mut out, &m, ("jansen.json", b"{}"), how, bodies.clone()).unwrap());
        assert!(rec.pipeline.is_some());
        let mut expected = Vec::new();
        loop {
            let (step, t, s) = (sim.step(), sim.time(), sim.state());
            rec.record(step, t, sim.input(), s).unwrap();
            let ns = log_time(false, step, t);
            let mut state = String::new();
            push_state_json(&mut state, m.system(), step, t, sim.input(), s, None);
            let mut scene = String::new();
            push_scene_update(&mut scene, m.system(), &bodies, s, &[], ns);
            expected.push((STATE_TOPIC, step as u32, ns, state));
            expected.push((SCENE_TOPIC, step as u32, ns, scene));
            if !sim.advance().unwrap() {
                break;
            }
        }
        rec.finish(sim.events()).unwrap();
        let bytes = out.into_inner();
        let got: Vec<_> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| {
                let m = m.unwrap();
                let text = String::from_utf8(m.data.to_vec()).unwrap();
                (m.channel.topic.clone(), m.sequence, m.log_time, text)
            })
            .collect();
        assert_eq!(got.len(), expected.len());
        for (g, e) in got.iter().zip(&expected) {
            assert_eq!((g.0.as_str(), g.1, g.2), (e.0, e.1, e.2));
            assert!(g.3 == e.3, "step {}: the {} message differs", e.1, e.0);
        }
    }
}
