//! The sketcher's live view (desktop): View → "Live view in Foxglove" serves the run over the
//! Foxglove WebSocket protocol (`crate::live`), and each step the sketcher shows — while it plays,
//! scrubs or is edited — is sent to the clients: the same state and scene messages as
//! `nbar simulate --live`, in the frame on show (an inversion's when one is chosen).

use crate::live::{LiveError, LiveServer, Step};
use crate::record::SceneProto;

use super::state::NbarApp;

/// The address the live view is served at: Foxglove's default.
pub const LIVE_ADDR: &str = "127.0.0.1:8765";

/// A live view being served.
pub struct SketchLive {
    server: LiveServer,
    /// The scene of the build it was made for (its generation).
    scene: Option<(u64, SceneProto)>,
    /// The (build, step) last sent.
    sent: Option<(u64, usize)>,
    bytes: Vec<u8>,
}

impl SketchLive {
    /// The address it listens on.
    pub fn addr(&self) -> std::net::SocketAddr {
        self.server.addr()
    }
}

impl NbarApp {
    /// Starts (at [`LIVE_ADDR`], or at a free port when that one is taken) or stops the live view,
    /// saying where in the status line.
    pub(crate) fn set_live(&mut self, on: bool) {
        if !on {
            if let Some(live) = self.live.take() {
                live.server.stop(std::time::Duration::from_secs(1));
            }
            self.status = "live view stopped".into();
            return;
        }
        if self.live.is_some() {
            return;
        }
        let Some(solved) = &self.solved else {
            self.status = "live view: the sketch does not solve yet".into();
            return;
        };
        let wanted: std::net::SocketAddr = LIVE_ADDR
            .parse()
            .unwrap_or_else(|_| ([127, 0, 0, 1], 8765).into());
        let started = match LiveServer::start(wanted, &solved.mechanism) {
            Err(LiveError::InUse(_)) => LiveServer::start((wanted.ip(), 0).into(), &solved.mechanism),
            other => other,
        };
        match started {
            Ok(server) => {
                self.status = format!(
                    "live view at ws://{} (in Foxglove: Open connection, Foxglove WebSocket)",
                    server.addr()
                );
                self.live = Some(SketchLive {
                    server,
                    scene: None,
                    sent: None,
                    bytes: Vec::new(),
                });
            }
            Err(e) => self.status = format!("live view: {e}"),
        }
    }

    /// Sends the step on show to the live view's clients, once per (build, step).
    pub(crate) fn feed_live(&mut self) {
        let k = self.step();
        let generation = self.generation;
        let (Some(live), Some(solved)) = (&mut self.live, &self.solved) else {
            return;
        };
        if self.error.is_some() || live.sent == Some((generation, k)) || k >= solved.run.states.len() {
            return;
        }
        let system = solved.mechanism.system();
        if live.scene.as_ref().is_none_or(|(g, _)| *g != generation) {
            live.scene = Some((generation, SceneProto::new(system, &system.bodies())));
        }
        let run = &solved.run;
        let state = &run.states[k];
        let shown = match self.settings.ground.as_ref().and_then(|g| system.body(g)) {
            Some(body) => {
                std::borrow::Cow::Owned(nbar_solver::Inversion::of(system, &body, state).invert(state))
            }
            None => std::borrow::Cow::Borrowed(state),
        };
        let t = run.times.get(k).copied().unwrap_or(0.0);
        let step = Step {
            system,
            step: k,
            t,
            log_time: (t.max(0.0) * 1e9).round() as u64,
            input: run.inputs.get(k).map_or(&[], Vec::as_slice),
            state: &shown,
        };
        if let Some((_, scene)) = &mut live.scene {
            live.server.send_step(&mut live.bytes, scene, step);
        }
        live.sent = Some((generation, k));
    }
}
