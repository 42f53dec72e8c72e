//! The CSV recorder: plain RFC 4180 CSV — one header row, one row per step — that every reader
//! opens (Python's `csv`, pandas, R, spreadsheets); on request, comment lines naming the mechanism
//! and its vectors before the header. And CSV quoting, which the sketcher's plot export uses too.

use std::io::{self, Write};

use nbar_solver::{DriverValue, Event, LoopSystem, State};

use super::centres::CentreColumns;
use super::forces::ForceColumns;
use super::number::push_number;
use super::pipeline::{Pipeline, Row, Text, to_writer};
use super::recorder::{Recorder, columns, vector_info};

/// Quotes a CSV field when it needs it (RFC 4180): for the recorders and the sketcher's plot export.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// CSV: one header row of [`columns`] (then the centres' and the forces' columns, when asked for)
/// and one row per step, numbers in the shortest form that reads back to the same double
/// ([`push_number`]). With metadata, comment lines (`#`) first: the mechanism, what
/// [`vector_info`] gives per vector, each centre pair, the forces' columns.
pub struct CsvRecorder<W: Write> {
    out: W,
    line: String,
    centres: Option<CentreColumns>,
    forces: Option<ForceColumns>,
    /// The rows formatted on worker threads, when there are no centres or forces to solve per row.
    pipeline: Option<Pipeline>,
}

impl<W: Write> CsvRecorder<W> {
    /// Writes the header; with `centres`, a comment line per pair and its columns.
    ///
    /// # Errors
    /// When the comment lines or the header cannot be written to `out`.
    pub fn new(out: W, system: &LoopSystem, centres: Option<CentreColumns>) -> io::Result<Self> {
        Self::with_forces(out, system, centres, None)
    }

    /// As [`CsvRecorder::new`], with the forces' columns after the centres' (`nbar simulate
    /// --forces`).
    ///
    /// # Errors
    /// When the header cannot be written to `out`.
    pub fn with_forces(
        out: W,
        system: &LoopSystem,
        centres: Option<CentreColumns>,
        forces: Option<ForceColumns>,
    ) -> io::Result<Self> {
        Self::with_metadata(out, system, centres, forces, false)
    }

    /// As [`CsvRecorder::with_forces`], with the comment lines before the header when `metadata`
    /// (`nbar simulate --csv-metadata`; readers then skip them, as pandas does with `comment="#"`).
    ///
    /// # Errors
    /// When the comment lines or the header cannot be written to `out`.
    pub fn with_metadata(
        mut out: W,
        system: &LoopSystem,
        centres: Option<CentreColumns>,
        forces: Option<ForceColumns>,
        metadata: bool,
    ) -> io::Result<Self> {
        // One line each; a name cannot break out of its comment line.
        let one_line = |s: &str| s.replace(['\n', '\r'], " ");
        let mut notes = Comments {
            out: &mut out,
            on: metadata,
        };
        writeln!(
            notes,
            "# nbar {}: {}",
            env!("CARGO_PKG_VERSION"),
            one_line(system.name.as_deref().unwrap_or("unnamed mechanism"))
        )?;
        for v in vector_info(system).as_array().into_iter().flatten() {
            let field = |k: &str| one_line(v[k].as_str().unwrap_or("-"));
            writeln!(
                notes,
                "# vector {}: from {} to {}, body {}, slider {}, kind {}",
                field("name"),
                field("from"),
                field("to"),
                field("body"),
                field("slider"),
                field("kind")
            )?;
        }
        let mut header: Vec<String> = columns(system).iter().map(|c| csv_field(c)).collect();
        if let Some(c) = &centres {
            for (n, d) in c.names().iter().zip(c.described()) {
                writeln!(
                    notes,
                    "# centre {n}: {}; x, y, at_infinity = 0, or the direction and 1 at infinity, or empty where the bodies do not move relative to each other",
                    one_line(d)
                )?;
            }
            header.extend(c.csv_header().iter().map(|f| csv_field(f)));
        }
        if let Some(f) = &forces {
            writeln!(
                notes,
                "# forces: each driver's effort, the force each pin exerts on each body at it (x, y), each slider's normal force and moment on its block, each spring's tension, the drivers' power and the kinetic energy; empty where the force equations are singular"
            )?;
            header.extend(f.csv_header().iter().map(|f| csv_field(f)));
        }
        writeln!(notes.out, "{}", header.join(","))?;
        let pipeline = (centres.is_none() && forces.is_none()).then(|| {
            Pipeline::new(std::sync::Arc::new(|row: &Row, line: &mut Text| {
                push_row(&mut line.text, row.step, row.t, &row.input, &row.state);
                line.text.push('\n');
            }))
        });
        Ok(CsvRecorder {
            out,
            line: String::new(),
            centres,
            forces,
            pipeline,
        })
    }
}

/// The comment lines' writer: passes them on when metadata is asked for, drops them otherwise.
struct Comments<'a, W: Write> {
    out: &'a mut W,
    on: bool,
}

impl<W: Write> Write for Comments<'_, W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.on {
            self.out.write(buf)
        } else {
            Ok(buf.len())
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

impl<W: Write> Recorder for CsvRecorder<W> {
    fn record(&mut self, step: usize, t: f64, input: &[DriverValue], state: &State) -> io::Result<()> {
        if let Some(p) = &mut self.pipeline {
            return p.push(&mut to_writer(&mut self.out), step, t, input, state);
        }
        self.line.clear();
        push_row(&mut self.line, step, t, input, state);
        if let Some(c) = &mut self.centres {
            c.update(state);
            c.push_csv(&mut self.line);
        }
        if let Some(f) = &mut self.forces {
            f.update(state, t)?;
            f.push_csv(&mut self.line);
        }
        self.line.push('\n');
        self.out.write_all(self.line.as_bytes())
    }

    fn finish(mut self: Box<Self>, _events: &[Event]) -> io::Result<()> {
        if let Some(p) = &mut self.pipeline {
            p.finish(&mut to_writer(&mut self.out))?;
        }
        self.out.flush()
    }
}

/// Appends a step's row without its line end: the step, t, each driver's value, rate and
/// acceleration, each vector's six values and each joint's six (the [`columns`]).
fn push_row(line: &mut String, step: usize, t: f64, input: &[DriverValue], state: &State) {
    use std::fmt::Write as _;
    // Writing to a String cannot fail.
    write!(line, "{step}").unwrap_or_default();
    let mut put = |x: f64| {
        line.push(',');
        push_number(line, x);
    };
    put(t);
    for d in input {
        [d.value, d.rate, d.accel].into_iter().for_each(&mut put);
    }
    for v in &state.vectors {
        [v.r, v.theta, v.v, v.omega, v.a, v.alpha]
            .into_iter()
            .for_each(&mut put);
    }
    for j in &state.joints {
        [j.p.x, j.p.y, j.v.x, j.v.y, j.a.x, j.a.y]
            .into_iter()
            .for_each(&mut put);
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// The rows formatted on worker threads are the rows formatted in turn, byte for byte, over
    /// several chunks of a run of Jansen's leg.
    #[test]
    fn threaded_rows_are_the_rows_in_turn() {
        let m = nbar_solver::Mechanism::from_json(include_str!("../../../../assets/examples/jansen.json"))
            .unwrap();
        let options = nbar_solver::SimulationOptions {
            schedule: nbar_solver::Schedule::Time {
                dt: m.turn_dt(),
                steps: 2500,
            },
            ..Default::default()
        };
        let mut sim = nbar_solver::Simulation::new(&m, options).unwrap();
        let mut threaded = Box::new(CsvRecorder::new(Vec::new(), m.system(), None).unwrap());
        assert!(threaded.pipeline.is_some());
        let mut expected = String::new();
        loop {
            let s = sim.state();
            threaded.record(sim.step(), sim.time(), sim.input(), s).unwrap();
            push_row(&mut expected, sim.step(), sim.time(), sim.input(), s);
            expected.push('\n');
            if !sim.advance().unwrap() {
                break;
            }
        }
        let Some(mut p) = threaded.pipeline.take() else {
            unreachable!()
        };
        p.finish(&mut to_writer(&mut threaded.out)).unwrap();
        let text = String::from_utf8(threaded.out).unwrap();
        let rows = text.lines().filter(|l| !l.starts_with('#')).skip(1);
        assert_eq!(rows.count(), 2501);
        assert!(text.ends_with(&expected), "the threaded rows differ");
    }
}
