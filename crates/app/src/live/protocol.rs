//! The parts of the Foxglove WebSocket protocol (subprotocol `foxglove.websocket.v1`) a live view
//! speaks: the server's `serverInfo`, `advertise` and `status` JSON messages and its binary
//! message-data frames; the client's `subscribe` and `unsubscribe`.

use serde_json::{Value, json};

/// The WebSocket subprotocol a client must offer.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";

/// A channel a live view advertises: its id, topic, schema name and schema (the
/// `FileDescriptorSet` of a protobuf message).
#[derive(Debug, Clone)]
pub struct Channel {
    /// The id clients subscribe to.
    pub id: u32,
    /// The topic (`/nbar/state`, `/nbar/scene`).
    pub topic: &'static str,
    /// The full name of the message.
    pub schema_name: String,
    /// The serialised `FileDescriptorSet`.
    pub schema: Vec<u8>,
}

/// The `serverInfo` message: the server's name, no optional capability, and what it serves in
/// `metadata`.
pub fn server_info(mechanism: &str, session: &str) -> String {
    json!({
        "op": "serverInfo",
        "name": format!("nbar {}", env!("CARGO_PKG_VERSION")),
        "capabilities": [],
        "metadata": {"mechanism": mechanism},
        "sessionId": session,
    })
    .to_string()
}

/// The `advertise` message of `channels` (protobuf, their schemas in base64).
pub fn advertise(channels: &[Channel]) -> String {
    let list: Vec<Value> = channels
        .iter()
        .map(|c| {
            json!({
                "id": c.id,
                "topic": c.topic,
                "encoding": "protobuf",
                "schemaName": c.schema_name,
                "schema": data_encoding::BASE64.encode(&c.schema),
                "schemaEncoding": "protobuf",
            })
        })
        .collect();
    json!({"op": "advertise", "channels": list}).to_string()
}

/// How serious a status message is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// For information.
    Info = 0,
    /// Something the client should know (frames dropped).
    Warning = 1,
}

/// A `status` message.
pub fn status(level: Level, message: &str) -> String {
    json!({"op": "status", "level": level as u8, "message": message}).to_string()
}

/// A message-data frame: opcode 1, the subscription id and the log time (little-endian), then the
/// message.
pub fn message_data(subscription: u32, log_time_ns: u64, payload: &[u8]) -> Vec<u8> {
    let mut frame = Vec::with_capacity(13 + payload.len());
    frame.push(1);
    frame.extend_from_slice(&subscription.to_le_bytes());
    frame.extend_from_slice(&log_time_ns.to_le_bytes());
    frame.extend_from_slice(payload);
    frame
}

/// What a client asked.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Request {
    /// Subscriptions: (subscription id, channel id) pairs.
    Subscribe(Vec<(u32, u32)>),
    /// Subscription ids to end.
    Unsubscribe(Vec<u32>),
    /// Anything else (ignored: this server offers no other capability).
    Other,
}

/// What is wrong with a client's message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct RequestError(String);

/// Reads a client's JSON message.
///
/// # Errors
/// When it is not JSON, has no `op`, or a subscription's numbers are not 32-bit unsigned ones.
pub fn parse_request(text: &str) -> Result<Request, RequestError> {
    parse(text).map_err(RequestError)
}

fn parse(text: &str) -> Result<Request, String> {
    let v: Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let number = |v: &Value, what: &str| -> Result<u32, String> {
        v.as_u64()
            .and_then(|n| u32::try_from(n).ok())
            .ok_or_else(|| format!("{what} is not a 32-bit unsigned number"))
    };
    match v["op"].as_str() {
        Some("subscribe") => {
            let list = v["subscriptions"]
                .as_array()
                .ok_or("subscribe: no subscriptions")?;
            let pairs = list
                .iter()
                .map(|s| {
                    Ok((
                        number(&s["id"], "a subscription's id")?,
                        number(&s["channelId"], "channelId")?,
                    ))
                })
                .collect::<Result<_, String>>()?;
            Ok(Request::Subscribe(pairs))
        }
        Some("unsubscribe") => {
            let list = v["subscriptionIds"]
                .as_array()
                .ok_or("unsubscribe: no subscriptionIds")?;
            let ids = (list.iter())
                .map(|s| number(s, "a subscription id"))
                .collect::<Result<_, String>>()?;
            Ok(Request::Unsubscribe(ids))
        }
        Some(_) => Ok(Request::Other),
        None => Err("no op".into()),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn requests_are_read_and_bad_ones_named() {
        let sub = r#"{"op":"subscribe","subscriptions":[{"id":0,"channelId":1},{"id":7,"channelId":2}]}"#;
        assert_eq!(parse_request(sub), Ok(Request::Subscribe(vec![(0, 1), (7, 2)])));
        let unsub = r#"{"op":"unsubscribe","subscriptionIds":[7]}"#;
        assert_eq!(parse_request(unsub), Ok(Request::Unsubscribe(vec![7])));
        assert_eq!(parse_request(r#"{"op":"getParameters"}"#), Ok(Request::Other));
        assert!(parse_request("{").unwrap_err().to_string().contains("not JSON"));
        let bad = r#"{"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]}"#;
        assert!(parse_request(bad).unwrap_err().to_string().contains("id"));
    }

    #[test]
    fn frames_are_laid_out_as_the_protocol_says() {
        let f = message_data(0x0102_0304, 0x1122_3344_5566_7788, b"xy");
        assert_eq!(f[0], 1);
        assert_eq!(&f[1..5], &[4, 3, 2, 1]);
        assert_eq!(&f[5..13], &0x1122_3344_5566_7788_u64.to_le_bytes());
        assert_eq!(&f[13..], b"xy");
        let ad: Value = serde_json::from_str(&advertise(&[Channel {
            id: 3,
            topic: "/t",
            schema_name: "a.B".into(),
            schema: vec![0xff, 0],
        }]))
        .unwrap();
        assert_eq!(ad["channels"][0]["schema"], "/wA=");
    }
}
