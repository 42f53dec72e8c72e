//! nbar's state message in protobuf, `nbar.State`: the schema (a `FileDescriptorSet`, written into
//! every recording so that any reader decodes it without nbar) and an encoder that writes a step
//! straight into a reused buffer — nothing allocated per step.
//!
//! The message, as a `.proto` file would say it ([`STATE_PROTO`]): the step, t, and per driver,
//! vector and joint (in the file's order, each with its name) the same values, names and units as
//! the JSON state message and the CSV columns; the chosen instant centres and the forces when the
//! run records them. Every field is written, zeros and negative zeros included, so that a value
//! reads back with every bit it had.

use nbar_solver::{DriverValue, InstantCentre, LoopSystem, State};
use prost::Message as _;
use prost::encoding::{WireType, encode_key, encode_varint, encoded_len_varint};
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet};

use super::centres::CentreColumns;
use super::forces::ForceColumns;

/// The schema of the state message as a `.proto` file (the descriptor [`state_descriptor`] builds
/// says the same; docs/OUTPUT.md shows it).
pub const STATE_PROTO: &str = r#"syntax = "proto3";
package nbar;

// A driver's value (rad or length), rate (per s) and acceleration (per s²).
message Driver { string name = 1; double value = 2; double rate = 3; double accel = 4; }
// A vector's length and angle (rad) and their first and second time derivatives.
message Vector { string name = 1; double r = 2; double theta = 3; double v = 4; double omega = 5; double a = 6; double alpha = 7; }
// A joint's position, velocity and acceleration.
message Joint { string name = 1; double x = 2; double y = 3; double vx = 4; double vy = 5; double ax = 6; double ay = 7; }
// An instant centre (I1_3: bodies 1 and 3, the ground is 1): a point, or a direction at infinity;
// not defined where the two bodies do not move relative to each other.
message Centre { string name = 1; bool defined = 2; double x = 3; double y = 4; bool at_infinity = 5; }
// A force, torque, power or mechanical advantage by its CSV name; not defined where it has no value
// (a mechanical advantage where the effort is zero).
message Force { string name = 1; bool defined = 2; double value = 3; }
// One step of a run.
message State {
  uint64 step = 1;
  double t = 2;
  repeated Driver drivers = 3;
  repeated Vector vectors = 4;
  repeated Joint joints = 5;
  repeated Centre centres = 6;
  // Whether the force equations had a solution at this pose (false at a dead centre: no forces).
  bool forces_solved = 7;
  repeated Force forces = 8;
}
"#;

/// The full name of the state message.
pub const STATE_MESSAGE: &str = "nbar.State";

/// One field of a descriptor: a scalar (`type_name` none) or a message of the `nbar` package.
fn field(name: &str, number: i32, ty: Type, repeated: bool, type_name: Option<&str>) -> FieldDescriptorProto {
    FieldDescriptorProto {
        name: Some(name.into()),
        number: Some(number),
        label: Some(if repeated {
            Label::Repeated
        } else {
            Label::Optional
        } as i32),
        r#type: Some(ty as i32),
        type_name: type_name.map(|t| format!(".nbar.{t}")),
        json_name: Some(json_name(name)),
        ..Default::default()
    }
}

/// protobuf's JSON name of a field: lower camel case.
fn json_name(name: &str) -> String {
    let mut out = String::new();
    let mut up = false;
    for c in name.chars() {
        if c == '_' {
            up = true;
        } else if up {
            out.extend(c.to_uppercase());
            up = false;
        } else {
            out.push(c);
        }
    }
    out
}

/// A message of named doubles (the driver, vector and joint messages): `name` = 1, then each of
/// `values` from 2 on.
fn named_doubles(message: &str, values: &[&str]) -> DescriptorProto {
    let mut fields = vec![field("name", 1, Type::String, false, None)];
    fields
        .extend((values.iter().enumerate()).map(|(k, v)| field(v, k as i32 + 2, Type::Double, false, None)));
    DescriptorProto {
        name: Some(message.into()),
        field: fields,
        ..Default::default()
    }
}

/// The fields of each named-doubles message, in field order (after the name).
const DRIVER: [&str; 3] = ["value", "rate", "accel"];
const VECTOR: [&str; 6] = ["r", "theta", "v", "omega", "a", "alpha"];
const JOINT: [&str; 6] = ["x", "y", "vx", "vy", "ax", "ay"];

/// The schema of [`STATE_PROTO`] as a serialised `FileDescriptorSet` (what an MCAP schema record of
/// encoding `protobuf` holds).
pub fn state_descriptor() -> Vec<u8> {
    let message = |name: &str, fields: Vec<FieldDescriptorProto>| DescriptorProto {
        name: Some(name.into()),
        field: fields,
        ..Default::default()
    };
    let centre = message(
        "Centre",
        vec![
            field("name", 1, Type::String, false, None),
            field("defined", 2, Type::Bool, false, None),
            field("x", 3, Type::Double, false, None),
            field("y", 4, Type::Double, false, None),
            field("at_infinity", 5, Type::Bool, false, None),
        ],
    );
    let force = message(
        "Force",
        vec![
            field("name", 1, Type::String, false, None),
            field("defined", 2, Type::Bool, false, None),
            field("value", 3, Type::Double, false, None),
        ],
    );
    let state = message(
        "State",
        vec![
            field("step", 1, Type::Uint64, false, None),
            field("t", 2, Type::Double, false, None),
            field("drivers", 3, Type::Message, true, Some("Driver")),
            field("vectors", 4, Type::Message, true, Some("Vector")),
            field("joints", 5, Type::Message, true, Some("Joint")),
            field("centres", 6, Type::Message, true, Some("Centre")),
            field("forces_solved", 7, Type::Bool, false, None),
            field("forces", 8, Type::Message, true, Some("Force")),
        ],
    );
    let file = FileDescriptorProto {
        name: Some("nbar/State.proto".into()),
        package: Some("nbar".into()),
        message_type: vec![
            named_doubles("Driver", &DRIVER),
            named_doubles("Vector", &VECTOR),
            named_doubles("Joint", &JOINT),
            centre,
            force,
            state,
        ],
        syntax: Some("proto3".into()),
        ..Default::default()
    };
    FileDescriptorSet { file: vec![file] }.encode_to_vec()
}

/// A double field (every field number here is under 16: a one-byte key).
fn put_double(buf: &mut Vec<u8>, tag: u32, x: f64) {
    encode_key(tag, WireType::SixtyFourBit, buf);
    buf.extend_from_slice(&x.to_le_bytes());
}

fn put_bool(buf: &mut Vec<u8>, tag: u32, b: bool) {
    encode_key(tag, WireType::Varint, buf);
    buf.push(u8::from(b));
}

/// The length of a string field's encoding (key, length, bytes).
fn string_len(s: &str) -> usize {
    1 + encoded_len_varint(s.len() as u64) + s.len()
}

fn put_string(buf: &mut Vec<u8>, tag: u32, s: &str) {
    encode_key(tag, WireType::LengthDelimited, buf);
    encode_varint(s.len() as u64, buf);
    buf.extend_from_slice(s.as_bytes());
}

/// A sub-message's key and length.
fn open(buf: &mut Vec<u8>, tag: u32, len: usize) {
    encode_key(tag, WireType::LengthDelimited, buf);
    encode_varint(len as u64, buf);
}

/// A named-doubles message as field `tag`: the name, then each value from field 2.
fn put_named(buf: &mut Vec<u8>, tag: u32, name: &str, values: &[f64]) {
    open(buf, tag, string_len(name) + 9 * values.len());
    put_string(buf, 1, name);
    for (k, &x) in values.iter().enumerate() {
        put_double(buf, k as u32 + 2, x);
    }
}

/// Appends one step's `nbar.State` (see [`STATE_PROTO`]) to `buf`: with `centres` (already updated
/// to `state`) their values, and with `forces` (already solved at `state`) theirs, written from
/// `values` (a buffer kept by the caller).
#[allow(clippy::too_many_arguments)]
pub fn push_state_proto(
    buf: &mut Vec<u8>,
    system: &LoopSystem,
    (step, t): (usize, f64),
    input: &[DriverValue],
    state: &State,
    centres: Option<&CentreColumns>,
    forces: Option<&ForceColumns>,
    values: &mut Vec<f64>,
) {
    encode_key(1, WireType::Varint, buf);
    encode_varint(step as u64, buf);
    put_double(buf, 2, t);
    for (d, v) in system.drivers.iter().zip(input) {
        put_named(buf, 3, &d.name, &[v.value, v.rate, v.accel]);
    }
    for (v, s) in system.vectors.iter().zip(&state.vectors) {
        put_named(buf, 4, &v.name, &[s.r, s.theta, s.v, s.omega, s.a, s.alpha]);
    }
    for (j, s) in system.joints.iter().zip(&state.joints) {
        put_named(buf, 5, &j.name, &[s.p.x, s.p.y, s.v.x, s.v.y, s.a.x, s.a.y]);
    }
    if let Some(c) = centres {
        for (name, centre) in c.names().iter().zip(c.values()) {
            let (defined, p, at_infinity) = match *centre {
                InstantCentre::At(p) => (true, p, false),
                InstantCentre::Infinity(d) => (true, d, true),
                InstantCentre::Undefined => (false, glam::DVec2::ZERO, false),
            };
            open(buf, 6, string_len(name) + 2 + 9 + 9 + 2);
            put_string(buf, 1, name);
            put_bool(buf, 2, defined);
            put_double(buf, 3, p.x);
            put_double(buf, 4, p.y);
            put_bool(buf, 5, at_infinity);
        }
    }
    if let Some(f) = forces {
        let solved = f.values_into(values);
        put_bool(buf, 7, solved);
        if solved {
            for (name, &x) in f.csv_header().iter().zip(values.iter()) {
                let defined = x.is_finite();
                open(buf, 8, string_len(name) + 2 + 9);
                put_string(buf, 1, name);
                put_bool(buf, 2, defined);
                put_double(buf, 3, if defined { x } else { 0.0 });
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// The descriptor decodes as a `FileDescriptorSet` whose messages and fields are those of the
    /// `.proto` text, field by field (name, number, type, repeated or not).
    #[test]
    fn the_descriptor_says_what_the_proto_text_says() {
        let set = FileDescriptorSet::decode(state_descriptor().as_slice()).unwrap();
        let file = &set.file[0];
        let mut listed = Vec::new();
        for m in &file.message_type {
            for f in &m.field {
                let ty = match f.r#type() {
                    Type::Message => f.type_name().trim_start_matches(".nbar.").to_string(),
                    Type::Uint64 => "uint64".into(),
                    Type::Double => "double".into(),
                    Type::Bool => "bool".into(),
                    Type::String => "string".into(),
                    other => format!("{other:?}"),
                };
                let rep = if f.label() == Label::Repeated {
                    "repeated "
                } else {
                    ""
                };
                listed.push(format!("{}: {rep}{ty} {} = {}", m.name(), f.name(), f.number()));
            }
        }
        // The same list read from the text: `message M { … }` blocks with `[repeated] T name = N;`.
        let mut from_text = Vec::new();
        let text: String = STATE_PROTO
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .collect::<Vec<_>>()
            .join(" ");
        for block in text.split("message ").skip(1) {
            let (name, body) = block.split_once('{').unwrap();
            let body = body.split('}').next().unwrap();
            for decl in body.split(';').map(str::trim).filter(|d| !d.is_empty()) {
                let (lhs, number) = decl.split_once('=').unwrap();
                let words: Vec<&str> = lhs.split_whitespace().collect();
                let (rep, ty, field) = match words.as_slice() {
                    ["repeated", ty, f] => ("repeated ", *ty, *f),
                    [ty, f] => ("", *ty, *f),
                    _ => panic!("{decl}"),
                };
                from_text.push(format!("{}: {rep}{ty} {field} = {}", name.trim(), number.trim()));
            }
        }
        assert_eq!(listed, from_text);
    }
}
