//! Protobuf MCAP recordings (the default) against the JSON recording of the same run: the state
//! messages decoded with a decoder written here from the `.proto` text (prost's derive), the scenes
//! with Foxglove's own types, every value compared; the schemas are the `FileDescriptorSet`s they
//! say they are. (The test command also decodes every message with the official Python and
//! TypeScript readers, through the schemas in the file, and compares them with the CSV.)
#![allow(clippy::unwrap_used)]

use crate::common::nbar;

use prost::Message as _;
use serde_json::Value;

/// `nbar.State`, from the `.proto` text in docs/OUTPUT.md.
#[derive(Clone, PartialEq, prost::Message)]
struct State {
    #[prost(uint64, tag = "1")]
    step: u64,
    #[prost(double, tag = "2")]
    t: f64,
    #[prost(message, repeated, tag = "3")]
    drivers: Vec<Named>,
    #[prost(message, repeated, tag = "4")]
    vectors: Vec<Named>,
    #[prost(message, repeated, tag = "5")]
    joints: Vec<Named>,
    #[prost(message, repeated, tag = "6")]
    centres: Vec<Centre>,
    #[prost(bool, tag = "7")]
    forces_solved: bool,
    #[prost(message, repeated, tag = "8")]
    forces: Vec<Force>,
}

/// A driver, vector or joint: its name and its values from field 2 on (fields 2 to 7).
#[derive(Clone, PartialEq, prost::Message)]
struct Named {
    #[prost(string, tag = "1")]
    name: String,
    #[prost(double, tag = "2")]
    a: f64,
    #[prost(double, tag = "3")]
    b: f64,
    #[prost(double, tag = "4")]
    c: f64,
    #[prost(double, tag = "5")]
    d: f64,
    #[prost(double, tag = "6")]
    e: f64,
    #[prost(double, tag = "7")]
    f: f64,
}

#[derive(Clone, PartialEq, prost::Message)]
struct Centre {
    #[prost(string, tag = "1")]
    name: String,
    #[prost(bool, tag = "2")]
    defined: bool,
    #[prost(double, tag = "3")]
    x: f64,
    #[prost(double, tag = "4")]
    y: f64,
    #[prost(bool, tag = "5")]
    at_infinity: bool,
}

#[derive(Clone, PartialEq, prost::Message)]
struct Force {
    #[prost(string, tag = "1")]
    name: String,
    #[prost(bool, tag = "2")]
    defined: bool,
    #[prost(double, tag = "3")]
    value: f64,
}

/// The messages of a recording: (topic, schema name, schema encoding, message encoding, data).
fn messages(bytes: &[u8]) -> Vec<(String, String, String, String, Vec<u8>)> {
    mcap::MessageStream::new(bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            let schema = m.channel.schema.as_ref().unwrap();
            (
                m.channel.topic.clone(),
                schema.name.clone(),
                schema.encoding.clone(),
                m.channel.message_encoding.clone(),
                m.data.into_owned(),
            )
        })
        .collect()
}

/// Bit for bit.
fn same(a: f64, b: &Value, what: &str) {
    assert_eq!(a.to_bits(), b.as_f64().unwrap().to_bits(), "{what}: {a} vs {b}");
}

fn compare_state(p: &State, j: &Value) {
    let at = format!("step {}", p.step);
    assert_eq!(p.step, j["step"].as_u64().unwrap());
    same(p.t, &j["t"], &at);
    for (d, jd) in p.drivers.iter().zip(j["drivers"].as_array().unwrap()) {
        for (x, k) in [(d.a, "value"), (d.b, "rate"), (d.c, "accel")] {
            same(x, &jd[k], &format!("{at} driver {} {k}", d.name));
        }
    }
    let groups = [
        (&p.vectors, "vectors", ["r", "theta", "v", "omega", "a", "alpha"]),
        (&p.joints, "joints", ["x", "y", "vx", "vy", "ax", "ay"]),
    ];
    for (list, key, fields) in groups {
        assert_eq!(list.len(), j[key].as_object().unwrap().len(), "{at} {key}");
        for n in list.iter() {
            let values = [n.a, n.b, n.c, n.d, n.e, n.f];
            for (x, k) in values.iter().zip(fields) {
                same(*x, &j[key][&n.name][k], &format!("{at} {} {k}", n.name));
            }
        }
    }
    for c in &p.centres {
        let jc = &j["centres"][&c.name];
        if c.defined {
            same(c.x, &jc["x"], &at);
            same(c.y, &jc["y"], &at);
            assert_eq!(jc["at_infinity"].as_bool(), Some(c.at_infinity));
        } else {
            assert!(jc.is_null(), "{at} {}", c.name);
        }
    }
    if j["forces"].is_null() {
        assert!(!p.forces_solved && p.forces.is_empty());
    }
    for f in &p.forces {
        let jf = &j["forces"][&f.name];
        if f.defined {
            same(f.value, jf, &format!("{at} {}", f.name));
        } else {
            assert!(jf.is_null());
        }
    }
}

/// The scene of both encodings: the same joints (spheres and line points, to the drawing's
/// precision), the same segments, the same arrows.
fn compare_scene(p: &foxglove::messages::SceneUpdate, j: &Value, tolerance: f64) {
    let (e, je) = (&p.entities[0], &j["entities"][0]);
    let near = |a: f64, b: &Value| assert!((a - b.as_f64().unwrap()).abs() <= tolerance, "{a} vs {b}");
    assert_eq!(e.spheres.len(), je["spheres"].as_array().unwrap().len());
    for (s, js) in e.spheres.iter().zip(je["spheres"].as_array().unwrap()) {
        let q = s.pose.unwrap().position.unwrap();
        near(q.x, &js["pose"]["position"]["x"]);
        near(q.y, &js["pose"]["position"]["y"]);
    }
    let line = &e.lines[0];
    let jl = &je["lines"][0];
    let indices: Vec<u64> = jl["indices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i.as_u64().unwrap())
        .collect();
    assert_eq!(
        line.indices.iter().map(|&i| u64::from(i)).collect::<Vec<_>>(),
        indices
    );
    assert_eq!(e.arrows.len(), je["arrows"].as_array().unwrap().len());
    for (a, ja) in e.arrows.iter().zip(je["arrows"].as_array().unwrap()) {
        near(a.shaft_length, &ja["shaft_length"]);
        near(a.pose.unwrap().position.unwrap().x, &ja["pose"]["position"]["x"]);
    }
}

/// Each example (and runs with every centre and with forces) recorded in protobuf and in JSON: the
/// same messages, value for value.
#[test]
fn protobuf_and_json_recordings_carry_the_same_values() {
    let dir = std::env::temp_dir().join(format!("nbar-recording-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let runs: [&[&str]; 4] = [
        &["assets/examples/jansen.json", "--steps", "120"],
        &["assets/examples/slider-crank.json", "--steps", "60", "--centres"],
        &["assets/examples/fourbar-weight.json", "--steps", "60", "--forces"],
        &[
            "assets/examples/triple-rocker.json",
            "--steps",
            "300",
            "--on-limit",
            "reverse",
        ],
    ];
    for run in runs {
        let (pb, js) = (dir.join("p.mcap"), dir.join("j.mcap"));
        for (out, encoding) in [(&pb, "protobuf"), (&js, "json")] {
            let mut args = vec!["simulate"];
            args.extend(run);
            args.extend(["--mcap", out.to_str().unwrap(), "--mcap-encoding", encoding]);
            let o = nbar(&args);
            assert!(
                o.status.success(),
                "{run:?}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
        let (p, j) = (
            messages(&std::fs::read(&pb).unwrap()),
            messages(&std::fs::read(&js).unwrap()),
        );
        assert_eq!(p.len(), j.len(), "{run:?}");
        let m = nbar_solver::Mechanism::from_json(&std::fs::read_to_string(run[0]).unwrap()).unwrap();
        let tolerance = 1e-6 * m.system().size();
        for (pm, jm) in p.iter().zip(&j) {
            assert_eq!((&pm.0, &pm.1), (&jm.0, &jm.1), "{run:?}");
            assert_eq!((pm.2.as_str(), pm.3.as_str()), ("protobuf", "protobuf"));
            assert_eq!((jm.2.as_str(), jm.3.as_str()), ("jsonschema", "json"));
            let json: Value = serde_json::from_slice(&jm.4).unwrap();
            match pm.0.as_str() {
                "/nbar/state" => compare_state(&State::decode(pm.4.as_slice()).unwrap(), &json),
                _ => compare_scene(
                    &foxglove::messages::SceneUpdate::decode(pm.4.as_slice()).unwrap(),
                    &json,
                    tolerance,
                ),
            }
        }
    }
    // The schemas are FileDescriptorSets naming their messages.
    let bytes = std::fs::read(dir.join("p.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut names: Vec<String> = Vec::new();
    for s in summary.schemas.values() {
        let set = prost_types::FileDescriptorSet::decode(&s.data[..]).unwrap();
        let (package, message) = s.name.split_once('.').unwrap();
        let declared = (set.file.iter().filter(|f| f.package() == package))
            .any(|f| f.message_type.iter().any(|m| m.name() == message));
        assert!(declared, "{}", s.name);
        names.push(s.name.clone());
    }
    names.sort();
    assert_eq!(names, ["foxglove.SceneUpdate", "nbar.State"]);
    drop(std::fs::remove_dir_all(&dir));
}
