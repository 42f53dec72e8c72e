//! The MCAP recorder: per step the state (`nbar.State`) and the 3-D scene (`foxglove.SceneUpdate`),
//! in protobuf with their schemas as `FileDescriptorSet`s (or, asked for, as JSON with JSON
//! Schemas); the mechanism file as an attachment, the run's events and the version as metadata.

use std::collections::BTreeMap;
use std::io::{self, Seek, Write};
use std::sync::{Arc, Mutex};

use nbar_solver::{Body, DriverValue, Event, Mechanism, State};

use super::centres::CentreColumns;
use super::forces::ForceColumns;
use super::json::{events_json, push_row_json, push_state_json, state_schema};
use super::json_scene::{push_scene_update, scene_update_schema};
use super::pipeline::{Chunk, Pipeline, Row, Text};
use super::proto_scene::{SceneProto, scene_descriptor};
use super::proto_state::{STATE_MESSAGE, push_state_proto, state_descriptor};
use super::recorder::{Recorder, vector_info};

/// Topic of the per-step state.
pub const STATE_TOPIC: &str = "/nbar/state";
/// Topic of the 3-D scene.
pub const SCENE_TOPIC: &str = "/nbar/scene";

/// How a recording's messages are encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum McapEncoding {
    /// Binary protobuf: Foxglove's own `foxglove.SceneUpdate` and nbar's `nbar.State`, each
    /// channel's schema a `FileDescriptorSet` in the file. The default: several times faster to
    /// write than JSON, and smaller.
    #[default]
    Protobuf,
    /// JSON text, each channel's schema a JSON Schema (`--mcap-encoding json`).
    Json,
}

impl McapEncoding {
    /// The name of the encoding, as MCAP's registry spells it (a channel's message encoding).
    pub fn name(self) -> &'static str {
        match self {
            McapEncoding::Protobuf => "protobuf",
            McapEncoding::Json => "json",
        }
    }
}

/// MCAP: a state channel and a `foxglove.SceneUpdate` channel per step (with the pins' forces as
/// arrows when it records forces), the mechanism file as an attachment and the nbar version as
/// metadata. Message times are the run's t in nanoseconds; in a sweep (where t does not advance)
/// each step counts one millisecond.
pub struct McapRecorder<'m, W: Write + Seek> {
    writer: mcap::Writer<W>,
    mechanism: &'m Mechanism,
    bodies: Vec<Body>,
    state_channel: u16,
    scene_channel: u16,
    sweep: bool,
    encoding: McapEncoding,
    buf: String,
    bytes: Vec<u8>,
    /// The forces' values of a step (a buffer kept for the run).
    values: Vec<f64>,
    scene: SceneProto,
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

/// Writes one message.
fn write_message<W: Write + Seek>(
    writer: &mut mcap::Writer<W>,
    channel: u16,
    (step, ns): (usize, u64),
    data: &[u8],
) -> io::Result<()> {
    let header = mcap::records::MessageHeader {
        channel_id: channel,
        sequence: step as u32,
        log_time: ns,
        publish_time: ns,
    };
    writer.write_to_known_channel(&header, data).map_err(mcap_error)
}

/// Writes a formatted chunk's messages: per row, its state message and its scene update (the two
/// pieces the format marked).
fn write_chunk<W: Write + Seek>(
    writer: &mut mcap::Writer<W>,
    channels: [u16; 2],
    sweep: bool,
    c: &Chunk<'_>,
) -> io::Result<()> {
    let (data, mut from) = (c.data(), 0);
    for (k, row) in c.rows.iter().enumerate() {
        let ns = log_time(sweep, row.step, row.t);
        for (piece, channel) in channels.into_iter().enumerate() {
            let to = c.ends[2 * k + piece];
            write_message(writer, channel, (row.step, ns), &data[from..to])?;
            from = to;
        }
    }
    Ok(())
}

fn mcap_error(e: mcap::McapError) -> io::Error {
    io::Error::other(e)
}

/// How a recording is written.
#[derive(Debug, Clone, Default)]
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
    /// How the messages are encoded.
    pub encoding: McapEncoding,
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

/// The pipeline's format of a row (no centres, no forces): its state message, then its scene.
fn row_format(
    m: &Mechanism,
    bodies: &[Body],
    sweep: bool,
    encoding: McapEncoding,
    scene: &SceneProto,
) -> Arc<super::pipeline::Format> {
    let (system, bodies) = (Arc::new(m.system().clone()), bodies.to_vec());
    match encoding {
        McapEncoding::Json => Arc::new(move |row: &Row, out: &mut Text| {
            push_row_json(&mut out.text, &system, row);
            out.mark();
            let ns = log_time(sweep, row.step, row.t);
            push_scene_update(&mut out.text, &system, &bodies, &row.state, &[], ns);
            out.mark();
        }),
        McapEncoding::Protobuf => {
            // Each worker takes a scene message from the pool for a row and puts it back: one
            // per worker, made once.
            let (pool, first) = (Mutex::new(Vec::<SceneProto>::new()), scene.clone());
            Arc::new(move |row: &Row, out: &mut Text| {
                let at = (row.step, row.t);
                push_state_proto(
                    &mut out.bytes,
                    &system,
                    at,
                    &row.input,
                    &row.state,
                    None,
                    None,
                    &mut Vec::new(),
                );
                out.mark();
                let taken = pool.lock().ok().and_then(|mut p| p.pop());
                let mut scene = taken.unwrap_or_else(|| first.clone());
                scene.push(&mut out.bytes, &row.state, &[], log_time(sweep, row.step, row.t));
                out.mark();
                if let Ok(mut p) = pool.lock() {
                    p.push(scene);
                }
            })
        }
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

    /// The two channels (state, scene) and their schemas.
    fn channels(writer: &mut mcap::Writer<W>, m: &Mechanism, how: &McapOptions) -> io::Result<[u16; 2]> {
        let ((state_name, state_data), (scene_name, scene_data), schema_encoding) = match how.encoding {
            McapEncoding::Json => {
                let state = state_schema(m.system(), how.centres.as_ref(), how.forces.as_ref());
                let state = (STATE_MESSAGE.to_string(), state.to_string().into_bytes());
                let scene = (
                    "foxglove.SceneUpdate".to_string(),
                    scene_update_schema().to_string().into_bytes(),
                );
                (state, scene, "jsonschema")
            }
            McapEncoding::Protobuf => (
                (STATE_MESSAGE.to_string(), state_descriptor()),
                scene_descriptor(),
                "protobuf",
            ),
        };
        let state = (writer.add_schema(&state_name, schema_encoding, &state_data)).map_err(mcap_error)?;
        let scene = (writer.add_schema(&scene_name, schema_encoding, &scene_data)).map_err(mcap_error)?;
        let encoding = how.encoding.name();
        let none = BTreeMap::new();
        Ok([
            (writer.add_channel(state, STATE_TOPIC, encoding, &none)).map_err(mcap_error)?,
            (writer.add_channel(scene, SCENE_TOPIC, encoding, &none)).map_err(mcap_error)?,
        ])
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
        let [state_channel, scene_channel] = Self::channels(&mut writer, mechanism, &how)?;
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
        let scene = SceneProto::new(system, &bodies);
        let pipeline = (how.centres.is_none() && how.forces.is_none())
            .then(|| Pipeline::new(row_format(mechanism, &bodies, sweep, how.encoding, &scene)));
        Ok(McapRecorder {
            pipeline,
            writer,
            mechanism,
            bodies,
            state_channel,
            scene_channel,
            sweep,
            encoding: how.encoding,
            buf: String::new(),
            bytes: Vec::new(),
            values: Vec::new(),
            scene,
            centres: how.centres,
            forces: how.forces,
            arrow_scale: None,
        })
    }

    /// The pins' forces at `state` (already solved) as arrows, at the run's scale (fixed at the
    /// first step with forces); none without forces.
    fn arrows(&mut self, state: &State) -> Vec<(glam::DVec2, glam::DVec2)> {
        let Some(f) = &self.forces else {
            return Vec::new();
        };
        let mut arrows = f.pin_forces(state);
        let max = arrows.iter().map(|(_, v)| v.length()).fold(0.0, f64::max);
        if self.arrow_scale.is_none() && max > 0.0 {
            self.arrow_scale = Some(0.25 * self.mechanism.system().size() / max);
        }
        let k = self.arrow_scale.unwrap_or(0.0);
        arrows.retain(|(_, v)| v.length() > 1e-12 * max);
        arrows.iter_mut().for_each(|(_, v)| *v *= k);
        arrows
    }

    /// Records a step one message after the other (with centres or forces, which are solved here).
    fn record_here(&mut self, step: usize, t: f64, input: &[DriverValue], state: &State) -> io::Result<()> {
        let ns = log_time(self.sweep, step, t);
        let system = self.mechanism.system();
        if let Some(c) = &mut self.centres {
            c.update(state);
        }
        match self.encoding {
            McapEncoding::Json => {
                self.buf.clear();
                push_state_json(
                    &mut self.buf,
                    system,
                    step,
                    t,
                    input,
                    state,
                    self.centres.as_ref(),
                );
                if let Some(f) = &mut self.forces {
                    f.update_into_object(&mut self.buf, state, t)?;
                }
                write_message(
                    &mut self.writer,
                    self.state_channel,
                    (step, ns),
                    self.buf.as_bytes(),
                )?;
                let arrows = self.arrows(state);
                self.buf.clear();
                push_scene_update(&mut self.buf, system, &self.bodies, state, &arrows, ns);
                write_message(
                    &mut self.writer,
                    self.scene_channel,
                    (step, ns),
                    self.buf.as_bytes(),
                )
            }
            McapEncoding::Protobuf => {
                if let Some(f) = &mut self.forces {
                    f.update(state, t)?;
                }
                self.bytes.clear();
                let (centres, forces) = (self.centres.as_ref(), self.forces.as_ref());
                push_state_proto(
                    &mut self.bytes,
                    system,
                    (step, t),
                    input,
                    state,
                    centres,
                    forces,
                    &mut self.values,
                );
                write_message(&mut self.writer, self.state_channel, (step, ns), &self.bytes)?;
                let arrows = self.arrows(state);
                self.bytes.clear();
                self.scene.push(&mut self.bytes, state, &arrows, ns);
                write_message(&mut self.writer, self.scene_channel, (step, ns), &self.bytes)
            }
        }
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
        self.record_here(step, t, input, state)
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
    /// over several chunks of a run of Jansen's leg, in both encodings.
    #[test]
    fn threaded_messages_are_the_messages_in_turn() {
        let m = Mechanism::from_json(include_str!("../../../../assets/examples/jansen.json")).unwrap();
        for encoding in [McapEncoding::Json, McapEncoding::Protobuf] {
            let options = nbar_solver::SimulationOptions {
                schedule: nbar_solver::Schedule::Time {
                    dt: m.turn_dt(),
                    steps: 2200,
                },
                ..Default::default()
            };
            let mut sim = nbar_solver::Simulation::new(&m, options).unwrap();
            let how = McapOptions {
                compressed: true,
                encoding,
                ..Default::default()
            };
            let bodies = m.system().bodies();
            let mut scene = SceneProto::new(m.system(), &bodies);
            let mut out = std::io::Cursor::new(Vec::new());
            let mut rec = Box::new(
                McapRecorder::new(&mut out, &m, ("jansen.json", b"{}"), how, bodies.clone()).unwrap(),
            );
            assert!(rec.pipeline.is_some());
            let mut expected = Vec::new();
            loop {
                let (step, t, s) = (sim.step(), sim.time(), sim.state());
                rec.record(step, t, sim.input(), s).unwrap();
                let ns = log_time(false, step, t);
                let (mut state, mut drawn) = (String::new(), String::new());
                let (mut state_bytes, mut scene_bytes) = (Vec::new(), Vec::new());
                if encoding == McapEncoding::Json {
                    push_state_json(&mut state, m.system(), step, t, sim.input(), s, None);
                    push_scene_update(&mut drawn, m.system(), &bodies, s, &[], ns);
                    (state_bytes, scene_bytes) = (state.into_bytes(), drawn.into_bytes());
                } else {
                    push_state_proto(
                        &mut state_bytes,
                        m.system(),
                        (step, t),
                        sim.input(),
                        s,
                        None,
                        None,
                        &mut Vec::new(),
                    );
                    scene.push(&mut scene_bytes, s, &[], ns);
                }
                expected.push((STATE_TOPIC, step as u32, ns, state_bytes));
                expected.push((SCENE_TOPIC, step as u32, ns, scene_bytes));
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
                    assert_eq!(m.channel.message_encoding, encoding.name());
                    (m.channel.topic.clone(), m.sequence, m.log_time, m.data.to_vec())
                })
                .collect();
            assert_eq!(got.len(), expected.len());
            for (g, e) in got.iter().zip(&expected) {
                assert_eq!((g.0.as_str(), g.1, g.2), (e.0, e.1, e.2));
                assert!(
                    g.3 == e.3,
                    "{encoding:?}, step {}: the {} message differs",
                    e.1,
                    e.0
                );
            }
        }
    }
}
