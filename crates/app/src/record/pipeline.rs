//! Rows formatted on worker threads while the run goes on: a long recording spends most of its time
//! turning numbers into text, which the run's own thread would otherwise do between its steps.
//!
//! Each recorded step is copied into the current chunk (its buffers reused: nothing allocated per
//! step once the chunks exist); a full chunk goes to the next of the workers, round robin, and the
//! text of the chunks comes back in the order they were sent — the oldest chunk's text is written
//! before its worker gets the next — so the output is the same, byte for byte, as formatting every
//! row in turn. Where no thread can be started (a browser), the chunks are formatted in place.

use std::collections::VecDeque;
use std::io::{self, Write};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};

use nbar_solver::{DriverValue, State};

/// One recorded step, as the recorder was handed it.
#[derive(Debug, Clone)]
pub struct Row {
    /// The step's index.
    pub step: usize,
    /// Its time.
    pub t: f64,
    /// The drivers' values.
    pub input: Vec<DriverValue>,
    /// The state solved.
    pub state: State,
}

/// A row's output as it is formatted: text (CSV, JSON) or bytes (protobuf) — a format writes one
/// of the two — and the ends of the pieces a format marks (an MCAP recording's two messages a step).
#[derive(Debug, Default)]
pub struct Text {
    /// The text so far.
    pub text: String,
    /// The bytes so far.
    pub bytes: Vec<u8>,
    ends: Vec<usize>,
}

impl Text {
    /// Marks the end of a piece of the output (in the text, or in the bytes).
    pub fn mark(&mut self) {
        self.ends.push(self.text.len() + self.bytes.len());
    }

    fn clear(&mut self) {
        self.text.clear();
        self.bytes.clear();
        self.ends.clear();
    }
}

/// Appends one row's text.
pub type Format = dyn Fn(&Row, &mut Text) + Send + Sync;

/// A formatted chunk, as the sink is handed it (oldest first): its rows, their text or bytes, and
/// the ends of the pieces the format marked.
pub struct Chunk<'a> {
    /// The rows.
    pub rows: &'a [Row],
    /// Their text.
    pub text: &'a str,
    /// Their bytes.
    pub bytes: &'a [u8],
    /// The marked ends, in `text` or in `bytes`.
    pub ends: &'a [usize],
}

impl Chunk<'_> {
    /// What the format wrote: the bytes, or the text as bytes.
    pub fn data(&self) -> &[u8] {
        if self.bytes.is_empty() {
            self.text.as_bytes()
        } else {
            self.bytes
        }
    }
}

/// Where formatted chunks go.
pub type Sink<'s> = dyn FnMut(Chunk<'_>) -> io::Result<()> + 's;

/// A sink writing the text to `out`.
pub fn to_writer(out: &mut dyn Write) -> impl FnMut(Chunk<'_>) -> io::Result<()> + '_ {
    move |c: Chunk<'_>| out.write_all(c.text.as_bytes())
}

/// Rows per chunk: about a megabyte of text for a mechanism of a dozen vectors.
const CHUNK: usize = 1024;

/// The most worker threads.
const MAX_WORKERS: usize = 4;

/// A chunk of rows and the text formatted from it.
struct Job {
    rows: Vec<Row>,
    len: usize,
    text: Text,
}

impl Job {
    /// Formats the job's rows.
    fn format(&mut self, format: &Format) {
        self.text.clear();
        for row in &self.rows[..self.len] {
            format(row, &mut self.text);
        }
    }

    fn chunk(&self) -> Chunk<'_> {
        Chunk {
            rows: &self.rows[..self.len],
            text: &self.text.text,
            bytes: &self.text.bytes,
            ends: &self.text.ends,
        }
    }
}

struct Worker {
    to: SyncSender<Job>,
    from: Receiver<Job>,
}

/// Formats rows on worker threads, in order; see the module.
pub struct Pipeline {
    format: Arc<Format>,
    workers: Vec<Worker>,
    /// The workers holding a chunk, oldest first.
    busy: VecDeque<usize>,
    /// Chunks sent so far (the next goes to worker `sent % workers`).
    sent: usize,
    current: Job,
    spare: Vec<Job>,
}

impl Pipeline {
    /// Starts up to [`MAX_WORKERS`] workers (one per core the machine offers; none where threads
    /// cannot be started, and then [`Pipeline::push`] formats in place).
    pub fn new(format: Arc<Format>) -> Pipeline {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let mut workers = Vec::new();
        for _ in 0..cores.clamp(1, MAX_WORKERS) {
            match spawn(Arc::clone(&format)) {
                Some(w) => workers.push(w),
                None => break,
            }
        }
        Pipeline {
            format,
            workers,
            busy: VecDeque::new(),
            sent: 0,
            current: Job::empty(),
            spare: Vec::new(),
        }
    }

    /// Records one step; the chunks formatted by then go to `sink`, in order.
    ///
    /// # Errors
    /// The sink's, or when a worker has stopped.
    pub fn push(
        &mut self,
        sink: &mut Sink<'_>,
        step: usize,
        t: f64,
        input: &[DriverValue],
        state: &State,
    ) -> io::Result<()> {
        let job = &mut self.current;
        match job.rows.get_mut(job.len) {
            Some(row) => {
                (row.step, row.t) = (step, t);
                row.input.clear();
                row.input.extend_from_slice(input);
                row.state.clone_from(state);
            }
            None => job.rows.push(Row {
                step,
                t,
                input: input.to_vec(),
                state: state.clone(),
            }),
        }
        job.len += 1;
        if job.len == CHUNK {
            self.dispatch(sink)?;
        }
        Ok(())
    }

    /// Sends the current chunk to the next worker, first handing the sink the chunk that worker
    /// holds (the oldest in flight, by the round robin); without workers, formats it here.
    fn dispatch(&mut self, sink: &mut Sink<'_>) -> io::Result<()> {
        if self.workers.is_empty() {
            self.current.format(&*self.format);
            let done = sink(self.current.chunk());
            self.current.len = 0;
            return done;
        }
        let w = self.sent % self.workers.len();
        if self.busy.len() == self.workers.len() {
            self.collect(sink)?;
        }
        let next = self.spare.pop().unwrap_or_else(Job::empty);
        let job = std::mem::replace(&mut self.current, next);
        self.workers[w].to.send(job).map_err(|_| stopped())?;
        self.busy.push_back(w);
        self.sent += 1;
        Ok(())
    }

    /// Hands the sink the oldest chunk in flight.
    fn collect(&mut self, sink: &mut Sink<'_>) -> io::Result<()> {
        let Some(w) = self.busy.pop_front() else {
            return Ok(());
        };
        let mut job = self.workers[w].from.recv().map_err(|_| stopped())?;
        let done = sink(job.chunk());
        job.len = 0;
        self.spare.push(job);
        done
    }

    /// Formats what is left and hands the sink every chunk, in order.
    ///
    /// # Errors
    /// The sink's, or when a worker has stopped.
    pub fn finish(&mut self, sink: &mut Sink<'_>) -> io::Result<()> {
        if self.current.len > 0 {
            self.dispatch(sink)?;
        }
        while !self.busy.is_empty() {
            self.collect(sink)?;
        }
        Ok(())
    }
}

impl Job {
    fn empty() -> Job {
        Job {
            rows: Vec::new(),
            len: 0,
            text: Text::default(),
        }
    }
}

/// A worker: formats each chunk it is sent and sends it back; ends when the pipeline is dropped.
fn spawn(format: Arc<Format>) -> Option<Worker> {
    let (to, jobs) = sync_channel::<Job>(1);
    let (done, from) = sync_channel::<Job>(1);
    std::thread::Builder::new()
        .name("nbar-format".into())
        .spawn(move || {
            for mut job in jobs {
                job.format(&*format);
                if done.send(job).is_err() {
                    break;
                }
            }
        })
        .ok()?;
    Some(Worker { to, from })
}

fn stopped() -> io::Error {
    io::Error::other("a formatting thread stopped")
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// The pipeline's output is every row formatted in turn, in order, whatever the number of
    /// chunks (none full, one, several and a partial one).
    #[test]
    fn rows_come_out_in_order() {
        let m = nbar_solver::Mechanism::default_four_bar();
        let state = m.initial_state().unwrap();
        let format: Arc<Format> = Arc::new(|row: &Row, out: &mut Text| {
            out.text.push_str(&format!("{} {}\n", row.step, row.t));
            out.mark();
        });
        for n in [0, 5, CHUNK, 3 * CHUNK + 7] {
            let mut p = Pipeline::new(Arc::clone(&format));
            let mut out = Vec::new();
            let mut marks = 0;
            let mut sink = |c: Chunk<'_>| {
                assert_eq!(c.ends.len(), c.rows.len());
                marks += c.ends.len();
                out.extend_from_slice(c.text.as_bytes());
                Ok(())
            };
            for k in 0..n {
                p.push(&mut sink, k, k as f64 * 0.5, &[], &state).unwrap();
            }
            p.finish(&mut sink).unwrap();
            assert_eq!(marks, n);
            let expected: String = (0..n).map(|k| format!("{} {}\n", k, k as f64 * 0.5)).collect();
            assert_eq!(String::from_utf8(out).unwrap(), expected, "{n} rows");
        }
    }
}
