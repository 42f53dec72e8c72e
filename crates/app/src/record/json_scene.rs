//! The scene of a step as a JSON `foxglove.SceneUpdate` (the MCAP recording's `--mcap-encoding
//! json` form), and a JSON Schema of the parts of Foxglove's schema it uses.

use nbar_solver::{Body, LoopSystem, State};
use serde_json::{Value, json};

use super::number::{COORDINATE_TOLERANCE, push_coordinate, push_number};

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
