//! A live view of a run over the Foxglove WebSocket protocol (`nbar simulate … --live`): a server
//! bound to the one address given, which advertises the state and scene channels (protobuf, the
//! same messages as an MCAP recording's) and sends each step to every client that subscribed, as
//! the run computes it — at the run's pace (a second of t a second) or as fast as it goes.
//!
//! Each client has a thread and a bounded queue of its own. The run never waits on a client: a
//! frame that finds a client's queue full is dropped for that client, counted, and the client is
//! told; the memory a client can hold is its queue's. The server stops with the run: the clients
//! are sent what is queued, told the run has ended, and the connections closed.

mod client;
pub mod protocol;

use std::io::{self, ErrorKind};
use std::net::{SocketAddr, TcpListener};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use nbar_solver::{Body, DriverValue, Event, Mechanism, State};

use crate::record::{Recorder, SCENE_TOPIC, STATE_MESSAGE, STATE_TOPIC, SceneProto};
use crate::record::{push_state_proto, scene_descriptor, state_descriptor};
use client::{Frame, Shared};
use protocol::Channel;

/// Frames a client's queue holds (a few seconds of a run at 1 000 steps/s: two a step).
pub const QUEUE: usize = 8192;

/// Why a live view could not start.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// The port is taken.
    #[error("{0} is in use (another live view, or another server): give another port with --live HOST:PORT")]
    InUse(SocketAddr),
    /// The address is not one of this machine's.
    #[error("{0} is not an address of this machine")]
    NotHere(SocketAddr),
    /// Binding failed otherwise.
    #[error("cannot listen on {0}: {1}")]
    Bind(SocketAddr, io::Error),
}

/// The server: its listener's thread and its clients.
pub struct LiveServer {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    clients: Arc<Clients>,
    acceptor: Option<JoinHandle<()>>,
}

impl LiveServer {
    /// Listens on `addr` (port 0: any free port) and greets each client that connects with the
    /// server's info and the channels of `m`.
    ///
    /// # Errors
    /// When the address cannot be listened on ([`LiveError`]).
    pub fn start(addr: SocketAddr, m: &Mechanism) -> Result<LiveServer, LiveError> {
        let listener = TcpListener::bind(addr).map_err(|e| match e.kind() {
            ErrorKind::AddrInUse => LiveError::InUse(addr),
            ErrorKind::AddrNotAvailable => LiveError::NotHere(addr),
            _ => LiveError::Bind(addr, e),
        })?;
        let addr = listener.local_addr().map_err(|e| LiveError::Bind(addr, e))?;
        listener
            .set_nonblocking(true)
            .map_err(|e| LiveError::Bind(addr, e))?;
        let (scene_name, scene_schema) = scene_descriptor();
        let channels = [
            Channel {
                id: 1,
                topic: STATE_TOPIC,
                schema_name: STATE_MESSAGE.into(),
                schema: state_descriptor(),
            },
            Channel {
                id: 2,
                topic: SCENE_TOPIC,
                schema_name: scene_name,
                schema: scene_schema,
            },
        ];
        let session = format!("{:?}", std::time::SystemTime::now());
        let name = m.system().name.clone().unwrap_or_default();
        let greeting = Arc::new([
            protocol::server_info(&name, &session),
            protocol::advertise(&channels),
        ]);
        let stop = Arc::new(AtomicBool::new(false));
        let clients = Arc::new(Mutex::new(Vec::new()));
        let (stop_a, clients_a) = (Arc::clone(&stop), Arc::clone(&clients));
        let acceptor = std::thread::Builder::new()
            .name("nbar-live".into())
            .spawn(move || accept(&listener, &greeting, &stop_a, &clients_a))
            .map_err(|e| LiveError::Bind(addr, e))?;
        Ok(LiveServer {
            addr,
            stop,
            clients,
            acceptor: Some(acceptor),
        })
    }

    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Whether some client has subscribed to both channels.
    pub fn has_subscriber(&self) -> bool {
        (self.clients.lock()).is_ok_and(|c| c.iter().any(|s| s.shared.subscribed_to_all()))
    }

    /// Waits until a client subscribes to both channels, or `stop` says to give up; false then.
    pub fn wait_for_subscriber(&self, stop: &dyn Fn() -> bool) -> bool {
        while !self.has_subscriber() {
            if stop() {
                return false;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        true
    }

    /// Queues a frame for every client (a full queue drops it for that client, counted).
    fn publish(&self, channel: u32, log_time: u64, payload: &Arc<[u8]>) {
        let Ok(clients) = self.clients.lock() else {
            return;
        };
        for Slot { queue, shared, .. } in clients.iter() {
            if !shared.alive.load(Ordering::SeqCst) {
                continue;
            }
            let frame = Frame {
                channel,
                log_time,
                payload: Arc::clone(payload),
            };
            if let Err(TrySendError::Full(_)) = queue.try_send(frame) {
                shared.dropped.fetch_add(1, Ordering::SeqCst);
            }
        }
    }

    /// Sends a step to every client: its state and its scene (drawn by `scene`) at its log time,
    /// encoded into `bytes` (a buffer kept by the caller).
    pub fn send_step(&self, bytes: &mut Vec<u8>, scene: &mut SceneProto, step: Step<'_>) {
        bytes.clear();
        let at = (step.step, step.t);
        push_state_proto(
            bytes,
            step.system,
            at,
            step.input,
            step.state,
            None,
            None,
            &mut Vec::new(),
        );
        self.publish(1, step.log_time, &Arc::from(bytes.as_slice()));
        bytes.clear();
        scene.push(bytes, step.state, &[], step.log_time);
        self.publish(2, step.log_time, &Arc::from(bytes.as_slice()));
    }

    /// Frames sent and dropped, over every client so far.
    pub fn counts(&self) -> (u64, u64) {
        let Ok(clients) = self.clients.lock() else {
            return (0, 0);
        };
        clients.iter().fold((0, 0), |(s, d), slot| {
            let c = &slot.shared;
            (
                s + c.sent.load(Ordering::SeqCst),
                d + c.dropped.load(Ordering::SeqCst),
            )
        })
    }

    /// Stops: no more clients; each is sent what is queued and told the run has ended (waiting at
    /// most `grace` for them), and its connection closed.
    pub fn stop(mut self, grace: Duration) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(a) = self.acceptor.take() {
            drop(a.join());
        }
        let clients = self
            .clients
            .lock()
            .map(|mut c| std::mem::take(&mut *c))
            .unwrap_or_default();
        let deadline = Instant::now() + grace;
        let mut threads = Vec::new();
        for Slot { queue, thread, .. } in clients {
            drop(queue);
            threads.push(thread);
        }
        for t in threads {
            while !t.is_finished() && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(5));
            }
            if t.is_finished() {
                drop(t.join());
            }
        }
    }
}

impl Drop for LiveServer {
    /// A server dropped without [`LiveServer::stop`] (a run that failed or was interrupted) stops
    /// listening; its clients' queues close with it.
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
    }
}

/// A connected client: its queue, what its thread shares, and the thread.
struct Slot {
    queue: SyncSender<Frame>,
    shared: Arc<Shared>,
    thread: JoinHandle<()>,
}

type Clients = Mutex<Vec<Slot>>;

/// The listener's loop: each connection gets a thread and a queue, until `stop`.
fn accept(listener: &TcpListener, greeting: &Arc<[String; 2]>, stop: &AtomicBool, clients: &Clients) {
    while !stop.load(Ordering::SeqCst) {
        match listener.accept() {
            Ok((stream, _)) => {
                drop(stream.set_nonblocking(false));
                drop(stream.set_write_timeout(Some(Duration::from_secs(30))));
                let (tx, rx) = sync_channel(QUEUE);
                let shared = Arc::new(Shared::default());
                shared.alive.store(true, Ordering::SeqCst);
                let (g, s) = (Arc::clone(greeting), Arc::clone(&shared));
                let thread = std::thread::Builder::new()
                    .name("nbar-live-client".into())
                    .spawn(move || client::serve(stream, g, rx, s));
                if let (Ok(thread), Ok(mut c)) = (thread, clients.lock()) {
                    c.push(Slot {
                        queue: tx,
                        shared,
                        thread,
                    });
                }
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => std::thread::sleep(Duration::from_millis(10)),
            Err(_) => std::thread::sleep(Duration::from_millis(10)),
        }
    }
}

/// One step as a live view sends it.
#[derive(Debug, Clone, Copy)]
pub struct Step<'a> {
    /// The mechanism's loop system.
    pub system: &'a nbar_solver::LoopSystem,
    /// The step's index.
    pub step: usize,
    /// Its time.
    pub t: f64,
    /// Its log time, ns.
    pub log_time: u64,
    /// The drivers' values.
    pub input: &'a [DriverValue],
    /// The state.
    pub state: &'a State,
}

/// A live view fed step by step (the sketcher's): the server, the scene of the build it was made
/// for, and the (build, step) last sent, so that a step is sent once however many frames show it.
pub struct Feed {
    server: LiveServer,
    scene: Option<(u64, SceneProto)>,
    sent: Option<(u64, usize)>,
    bytes: Vec<u8>,
}

impl Feed {
    /// A feed on `server`.
    pub fn new(server: LiveServer) -> Feed {
        Feed {
            server,
            scene: None,
            sent: None,
            bytes: Vec::new(),
        }
    }

    /// The address it serves.
    pub fn addr(&self) -> SocketAddr {
        self.server.addr()
    }

    /// Whether step `k` of build `generation` was the last sent.
    pub fn has_sent(&self, generation: u64, k: usize) -> bool {
        self.sent == Some((generation, k))
    }

    /// Sends `step` of build `generation` (the scene drawn anew for a new build).
    pub fn send(&mut self, generation: u64, step: Step<'_>) {
        if self.scene.as_ref().is_none_or(|(g, _)| *g != generation) {
            self.scene = Some((generation, SceneProto::new(step.system, &step.system.bodies())));
        }
        if let Some((_, scene)) = &mut self.scene {
            self.server.send_step(&mut self.bytes, scene, step);
        }
        self.sent = Some((generation, step.step));
    }

    /// Stops serving (see [`LiveServer::stop`]), waiting a second at most for the clients.
    pub fn stop(self) {
        self.server.stop(Duration::from_secs(1));
    }
}

/// How a live view paces the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pace {
    /// A second of the run's t a second of the clock (a sweep: a millisecond a step).
    RealTime,
    /// As fast as the run goes; a client that reads slower drops frames.
    Fast,
}

/// A run's recorder that serves each step live: encodes it as the MCAP recorder does (protobuf)
/// and queues it for the clients, at the pace asked.
pub struct LiveRecorder<'m> {
    server: Option<LiveServer>,
    mechanism: &'m Mechanism,
    scene: SceneProto,
    pace: Pace,
    sweep: bool,
    started: Option<(Instant, u64)>,
    bytes: Vec<u8>,
}

impl<'m> LiveRecorder<'m> {
    /// Serves the run of `m` (drawn as `bodies`) on `server`.
    pub fn new(server: LiveServer, m: &'m Mechanism, bodies: &[Body], pace: Pace, sweep: bool) -> Self {
        LiveRecorder {
            server: Some(server),
            mechanism: m,
            scene: SceneProto::new(m.system(), bodies),
            pace,
            sweep,
            started: None,
            bytes: Vec::new(),
        }
    }

    /// The server, to ask for its counts.
    pub fn server(&self) -> Option<&LiveServer> {
        self.server.as_ref()
    }
}

impl Recorder for LiveRecorder<'_> {
    fn record(&mut self, step: usize, t: f64, input: &[DriverValue], state: &State) -> io::Result<()> {
        let Some(server) = &self.server else {
            return Ok(());
        };
        let ns = if self.sweep {
            step as u64 * 1_000_000
        } else {
            (t.max(0.0) * 1e9).round() as u64
        };
        if self.pace == Pace::RealTime {
            let (start, first) = *self.started.get_or_insert((Instant::now(), ns));
            let due = start + Duration::from_nanos(ns.saturating_sub(first));
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
        let system = self.mechanism.system();
        let at = Step {
            system,
            step,
            t,
            log_time: ns,
            input,
            state,
        };
        server.send_step(&mut self.bytes, &mut self.scene, at);
        Ok(())
    }

    fn finish(mut self: Box<Self>, _events: &[Event]) -> io::Result<()> {
        if let Some(s) = self.server.take() {
            s.stop(Duration::from_secs(10));
        }
        Ok(())
    }
}
