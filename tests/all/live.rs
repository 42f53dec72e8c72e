//! The live view (`nbar simulate … --live`) against a WebSocket client written here (tungstenite's):
//! what it refuses to serve and says why, a client that leaves mid-run, a client too slow for the
//! run (frames dropped and the client told; the run goes on), an interrupted run, the address bound.
//! (The test command also runs Foxglove's own protocol client against it, `scripts/mcap-check/live.mjs`,
//! comparing every message with the CSV of the run.)
#![allow(clippy::unwrap_used)]

use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;
use tungstenite::client::IntoClientRequest;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

use crate::common::nbar;

type Ws = WebSocket<MaybeTlsStream<TcpStream>>;

fn scratch(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("nbar-live-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Starts `nbar simulate ARGS --live 127.0.0.1:0` and reads the address it says it serves.
fn start(args: &[&str]) -> (Child, String, BufReader<std::process::ChildStderr>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_nbar"))
        .arg("simulate")
        .args(args)
        .args(["--live", "127.0.0.1:0"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    err.read_line(&mut line).unwrap();
    let addr = line
        .split("ws://")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .unwrap_or_else(|| panic!("no address in {line:?}"))
        .to_string();
    (child, addr, err)
}

/// Connects offering the protocol, reads the greeting and subscribes to both channels.
fn subscribe(addr: &str) -> Ws {
    let mut request = format!("ws://{addr}").into_client_request().unwrap();
    request
        .headers_mut()
        .insert("Sec-WebSocket-Protocol", "foxglove.websocket.v1".parse().unwrap());
    let (mut ws, response) = tungstenite::connect(request).unwrap();
    assert_eq!(
        response.headers()["Sec-WebSocket-Protocol"],
        "foxglove.websocket.v1"
    );
    let mut ops = Vec::new();
    for _ in 0..2 {
        let v: Value = serde_json::from_str(ws.read().unwrap().to_text().unwrap()).unwrap();
        ops.push(v["op"].as_str().unwrap().to_string());
        if v["op"] == "advertise" {
            let topics: Vec<&str> = (v["channels"].as_array().unwrap().iter())
                .map(|c| c["topic"].as_str().unwrap())
                .collect();
            assert_eq!(topics, ["/nbar/state", "/nbar/scene"]);
        }
    }
    assert_eq!(ops, ["serverInfo", "advertise"]);
    let sub = r#"{"op":"subscribe","subscriptions":[{"id":10,"channelId":1},{"id":11,"channelId":2}]}"#;
    ws.send(Message::text(sub)).unwrap();
    ws
}

/// Reads until the server closes: (binary frames, status messages).
fn read_all(ws: &mut Ws) -> (usize, Vec<String>) {
    let (mut frames, mut statuses) = (0, Vec::new());
    loop {
        match ws.read() {
            Ok(Message::Binary(b)) => {
                assert_eq!(b[0], 1, "a message-data frame");
                let id = u32::from_le_bytes([b[1], b[2], b[3], b[4]]);
                assert!(id == 10 || id == 11, "subscription {id}");
                frames += 1;
            }
            Ok(Message::Text(t)) => {
                let v: Value = serde_json::from_str(t.as_str()).unwrap();
                assert_eq!(v["op"], "status");
                statuses.push(v["message"].as_str().unwrap().to_string());
            }
            Ok(_) => {}
            Err(_) => return (frames, statuses),
        }
    }
}

fn wait(child: &mut Child, within: Duration) -> Option<i32> {
    let until = Instant::now() + within;
    while Instant::now() < until {
        if let Some(status) = child.try_wait().unwrap() {
            return status.code();
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    drop(child.kill());
    panic!("the run did not end within {within:?}");
}

/// A port in use, an address that is not loopback, one that is not this machine's, and one that
/// is not an address: each refused with what is wrong, before the run and before any output.
#[test]
fn a_live_view_refuses_what_it_cannot_serve() {
    let d = scratch("refuse");
    let csv = d.join("out.csv");
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port().to_string();
    let cases = [
        (vec!["--live", &port], "is in use"),
        (vec!["--live", "0.0.0.0:8765"], "not a loopback address"),
        (
            vec!["--live", "192.0.2.1:9", "--live-any"],
            "not an address of this machine",
        ),
        (vec!["--live", "here:there"], "expected HOST:PORT"),
    ];
    for (extra, wanted) in cases {
        let mut args = vec![
            "simulate",
            "assets/examples/fourbar-crank-rocker.json",
            "--csv",
            csv.to_str().unwrap(),
        ];
        args.extend(extra.iter().copied());
        let o = nbar(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{extra:?}: {err}");
        assert!(err.contains(wanted), "{extra:?}: {err}");
        assert!(!csv.exists(), "{extra:?}: an output was written");
    }
    assert!(
        String::from_utf8_lossy(
            &nbar(&[
                "simulate",
                "assets/examples/fourbar-crank-rocker.json",
                "--live",
                "0.0.0.0:1"
            ])
            .stderr
        )
        .contains("--live-any")
    );
    drop(std::fs::remove_dir_all(&d));
}

/// A client that offers no subprotocol is refused; one that subscribes, reads a little and goes
/// leaves the run whole (its CSV complete); the server listens on the address given only (not on
/// 127.0.0.2, another loopback address).
#[test]
fn a_live_client_that_leaves_mid_run_leaves_the_run_whole() {
    let d = scratch("leave");
    let csv = d.join("out.csv");
    let (mut child, addr, _err) = start(&[
        "assets/examples/jansen.json",
        "--steps",
        "600",
        "--dt",
        "0.002",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let plain = tungstenite::connect(format!("ws://{addr}"));
    assert!(plain.is_err(), "a client without the subprotocol was served");
    let port = addr.rsplit(':').next().unwrap();
    assert!(
        TcpStream::connect(format!("127.0.0.2:{port}")).is_err(),
        "listening beyond 127.0.0.1"
    );
    let mut ws = subscribe(&addr);
    let mut frames = 0;
    while frames < 20 {
        if ws.read().unwrap().is_binary() {
            frames += 1;
        }
    }
    drop(ws);
    assert_eq!(wait(&mut child, Duration::from_secs(30)), Some(0));
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count();
    assert_eq!(rows, 602, "header and 601 steps");
    drop(std::fs::remove_dir_all(&d));
}

/// `--live-fast` with a client that does not read for two seconds: the run does not wait for it —
/// the client's frames beyond its queue are dropped — and it is told so, and told at the end how
/// many were sent.
#[test]
fn a_slow_live_client_drops_frames_and_is_told() {
    let (mut child, addr, _err) = start(&["assets/examples/jansen.json", "--steps", "40000", "--live-fast"]);
    let mut ws = subscribe(&addr);
    std::thread::sleep(Duration::from_secs(2));
    let (frames, statuses) = read_all(&mut ws);
    assert_eq!(wait(&mut child, Duration::from_secs(30)), Some(0));
    assert!(frames < 80_002, "{frames} frames: none dropped");
    assert!(
        frames >= nbar_app::live::QUEUE,
        "{frames} frames: fewer than a queue"
    );
    assert!(
        statuses.iter().any(|s| s.contains("dropped so far")),
        "{statuses:?}"
    );
    let end = statuses.iter().find(|s| s.contains("the run has ended")).unwrap();
    assert!(
        end.contains(&format!("{frames} messages sent")),
        "{end} ({frames} read)"
    );
}

/// A live run interrupted (SIGINT) while a client watches: status 130, "interrupted", no output
/// written, and the client's connection closed.
#[test]
fn a_live_run_interrupted_writes_nothing() {
    let d = scratch("interrupt");
    let csv = d.join("out.csv");
    let (mut child, addr, mut err) = start(&[
        "assets/examples/fourbar-crank-rocker.json",
        "--steps",
        "10000",
        "--dt",
        "0.01",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let mut ws = subscribe(&addr);
    std::thread::sleep(Duration::from_millis(500));
    Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert_eq!(wait(&mut child, Duration::from_secs(30)), Some(130));
    let mut rest = String::new();
    drop(std::io::Read::read_to_string(&mut err, &mut rest));
    assert!(rest.contains("interrupted"), "{rest}");
    assert!(!csv.exists());
    let (frames, _) = read_all(&mut ws);
    assert!(frames > 0);
    drop(std::fs::remove_dir_all(&d));
}
