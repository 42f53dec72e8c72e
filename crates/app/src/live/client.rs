//! One connected client of a live view, on a thread of its own: the handshake (the client must
//! offer `foxglove.websocket.v1`), the server's greeting, its subscriptions, and the frames the run
//! queued for it — a bounded queue that the run never waits on: when it is full the frame is dropped
//! and counted, and the client is told (a warning status, at most once a second, and at the end).

use std::io::ErrorKind;
use std::net::TcpStream;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use tungstenite::handshake::server::{ErrorResponse, Request as HttpRequest, Response};
use tungstenite::{Message, WebSocket};

use super::protocol::{self, Level, Request, SUBPROTOCOL};

/// A message the run queued for the clients: its channel, log time and bytes (shared by all).
#[derive(Debug, Clone)]
pub struct Frame {
    /// The channel's id.
    pub channel: u32,
    /// The log time, ns.
    pub log_time: u64,
    /// The encoded message.
    pub payload: Arc<[u8]>,
}

/// What the run and a client's thread share.
#[derive(Debug, Default)]
pub struct Shared {
    /// Per channel (by id − 1), the client's subscription id.
    pub subscriptions: Mutex<[Option<u32>; 2]>,
    /// Frames dropped because the queue was full.
    pub dropped: AtomicU64,
    /// Frames sent.
    pub sent: AtomicU64,
    /// False once the client has gone.
    pub alive: AtomicBool,
}

impl Shared {
    /// Whether the client has subscribed to every channel.
    pub fn subscribed_to_all(&self) -> bool {
        self.subscriptions
            .lock()
            .is_ok_and(|s| s.iter().all(Option::is_some))
    }
}

/// How long a read waits before the thread looks at its queue again.
const POLL: Duration = Duration::from_millis(2);

/// Accepts the WebSocket handshake only with the protocol's subprotocol, and selects it.
fn handshake(stream: TcpStream) -> Option<WebSocket<TcpStream>> {
    let select = |req: &HttpRequest, mut response: Response| -> Result<Response, ErrorResponse> {
        let offered = req.headers().get_all("Sec-WebSocket-Protocol").iter().any(|h| {
            h.to_str()
                .is_ok_and(|s| s.split(',').any(|p| p.trim() == SUBPROTOCOL))
        });
        if !offered {
            let mut refusal = ErrorResponse::new(Some(format!("this server speaks {SUBPROTOCOL} only\n")));
            *refusal.status_mut() = tungstenite::http::StatusCode::BAD_REQUEST;
            return Err(refusal);
        }
        response.headers_mut().insert(
            "Sec-WebSocket-Protocol",
            tungstenite::http::HeaderValue::from_static(SUBPROTOCOL),
        );
        Ok(response)
    };
    tungstenite::accept_hdr(stream, select).ok()
}

/// Serves one client until it leaves or the run ends (its queue closes): the greeting, then its
/// requests and its frames in turn.
pub fn serve(stream: TcpStream, greeting: Arc<[String; 2]>, queue: Receiver<Frame>, shared: Arc<Shared>) {
    shared.alive.store(true, Ordering::SeqCst);
    drop(stream.set_nodelay(true));
    if let Some(mut ws) = handshake(stream) {
        drop(ws.get_ref().set_read_timeout(Some(POLL)));
        let greeted = greeting
            .iter()
            .all(|g| ws.send(Message::text(g.as_str())).is_ok());
        if greeted {
            drop(run(&mut ws, &queue, &shared));
        }
        drop(ws.close(None));
        drop(ws.flush());
    }
    shared.alive.store(false, Ordering::SeqCst);
}

/// The client's loop; `Err` when the connection failed, `Ok` when the client left or the run ended.
fn run(ws: &mut WebSocket<TcpStream>, queue: &Receiver<Frame>, shared: &Shared) -> tungstenite::Result<()> {
    let mut told = (0, Instant::now());
    loop {
        if !read_requests(ws, shared)? {
            return Ok(());
        }
        let ended = match queue.recv_timeout(POLL) {
            Ok(first) => {
                send(ws, shared, &first)?;
                // What else is waiting, then one flush.
                while let Ok(f) = queue.try_recv() {
                    send(ws, shared, &f)?;
                }
                false
            }
            Err(RecvTimeoutError::Timeout) => false,
            Err(RecvTimeoutError::Disconnected) => true,
        };
        let dropped = shared.dropped.load(Ordering::SeqCst);
        if dropped > told.0 && (ended || told.1.elapsed() >= Duration::from_secs(1)) {
            let message = format!(
                "nbar: {dropped} messages dropped so far: this client reads slower than the run, which does not wait for it"
            );
            ws.write(Message::text(protocol::status(Level::Warning, &message)))?;
            told = (dropped, Instant::now());
        }
        if ended {
            let sent = shared.sent.load(Ordering::SeqCst);
            let message = format!("nbar: the run has ended; {sent} messages sent, {dropped} dropped");
            ws.write(Message::text(protocol::status(Level::Info, &message)))?;
            return ws.flush();
        }
        ws.flush()?;
    }
}

/// Writes one frame where the client subscribed to its channel.
fn send(ws: &mut WebSocket<TcpStream>, shared: &Shared, f: &Frame) -> tungstenite::Result<()> {
    let subscription = shared
        .subscriptions
        .lock()
        .ok()
        .and_then(|s| s.get(f.channel as usize - 1).copied().flatten());
    if let Some(id) = subscription {
        ws.write(Message::binary(protocol::message_data(
            id, f.log_time, &f.payload,
        )))?;
        shared.sent.fetch_add(1, Ordering::SeqCst);
    }
    Ok(())
}

/// Handles what the client has sent; false when it closed the connection.
fn read_requests(ws: &mut WebSocket<TcpStream>, shared: &Shared) -> tungstenite::Result<bool> {
    loop {
        match ws.read() {
            Ok(Message::Text(text)) => match protocol::parse_request(text.as_str()) {
                Ok(Request::Subscribe(pairs)) => {
                    if let Ok(mut s) = shared.subscriptions.lock() {
                        for (id, channel) in pairs {
                            if let Some(slot) = s.get_mut((channel as usize).wrapping_sub(1)) {
                                *slot = Some(id);
                            }
                        }
                    }
                }
                Ok(Request::Unsubscribe(ids)) => {
                    if let Ok(mut s) = shared.subscriptions.lock() {
                        s.iter_mut()
                            .filter(|x| x.is_some_and(|x| ids.contains(&x)))
                            .for_each(|x| *x = None);
                    }
                }
                Ok(Request::Other) => {}
                Err(e) => {
                    let message = format!("nbar: a request it cannot read: {e}");
                    ws.write(Message::text(protocol::status(Level::Warning, &message)))?;
                }
            },
            Ok(Message::Close(_)) => return Ok(false),
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) =>
            {
                return Ok(true);
            }
            Err(tungstenite::Error::ConnectionClosed | tungstenite::Error::AlreadyClosed) => {
                return Ok(false);
            }
            Err(e) => return Err(e),
        }
    }
}
