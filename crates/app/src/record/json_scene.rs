//! The scene of a step as a JSON `foxglove.SceneUpdate` (the MCAP recording's `--mcap-encoding
//! json` form), and a JSON Schema of the parts of Foxglove's schema it uses.

use nbar_solver::{Body, LoopSystem, State};
use serde_json::Value;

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
/// schema that they use, with its field names, types and required fields): `scene_schema.json`,
/// read in (a literal instead of code that builds it: smaller in the browser's bundle).
pub fn scene_update_schema() -> Value {
    serde_json::from_str(include_str!("scene_schema.json")).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    /// The schema file reads as the schema of `foxglove.SceneUpdate` (not the `null` a broken file
    /// would give).
    #[test]
    fn the_scene_schema_reads() {
        let s = super::scene_update_schema();
        assert_eq!(s["title"], "foxglove.SceneUpdate");
        assert_eq!(s["required"], serde_json::json!(["deletions", "entities"]));
    }
}
