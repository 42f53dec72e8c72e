//! The sketcher's live view (desktop): View → "Live view in Foxglove" serves the run over the
//! Foxglove WebSocket protocol (`crate::live`), and each step the sketcher shows — while it plays,
//! scrubs or is edited — is sent to the clients: the same state and scene messages as
//! `nbar simulate --live`, in the frame on show (an inversion's when one is chosen).

use crate::live::{Feed, LiveError, LiveServer, Step};

use super::state::NbarApp;

/// The address the live view is served at: Foxglove's default.
pub const LIVE_ADDR: &str = "127.0.0.1:8765";

impl NbarApp {
    /// Starts (at [`LIVE_ADDR`], or at a free port when that one is taken) or stops the live view,
    /// saying where in the status line.
    pub(crate) fn set_live(&mut self, on: bool) {
        if !on {
            if let Some(live) = self.live.take() {
                live.stop();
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
                self.live = Some(Feed::new(server));
            }
            Err(e) => self.status = format!("live view: {e}"),
        }
    }

    /// Sends the step on show (in the frame on show) to the live view's clients, once per (build,
    /// step).
    pub(crate) fn feed_live(&mut self) {
        let (k, generation) = (self.step(), self.generation);
        let Some(mut live) = self.live.take() else {
            return;
        };
        if let Some(solved) = &self.solved
            && self.error.is_none()
            && !live.has_sent(generation, k)
            && let Some(state) = solved.run.states.get(k)
        {
            let run = &solved.run;
            let t = run.times.get(k).copied().unwrap_or(0.0);
            let step = Step {
                system: solved.mechanism.system(),
                step: k,
                t,
                log_time: (t.max(0.0) * 1e9).round() as u64,
                input: run.inputs.get(k).map_or(&[], Vec::as_slice),
                state: &self.seen(state),
            };
            live.send(generation, step);
        }
        self.live = Some(live);
    }
}
