//! The two file forms: the shipped examples, the default mechanism, sketch ↔ loop-form conversion
//! without loss of meaning, and the paper's default drivers.
#![allow(clippy::unwrap_used)]

use crate::common;

use common::{assert_closes, example};
use nbar_solver::plan::PositionCase;
use nbar_solver::{LoopFile, Mechanism, MechanismFile, Sketch, State};

const SKETCHES: [&str; 10] = [
    "fourbar-crank-rocker.json",
    "slider-crank.json",
    "quick-return.json",
    "watt2-sixbar.json",
    "jansen.json",
    "elliptical-trammel.json",
    "crank-cylinder.json",
    "triple-rocker.json",
    "stephenson3-sixbar.json",
    "triad-tenbar.json",
];

#[test]
fn the_default_asset_is_the_built_in_default() {
    let text = std::fs::read_to_string(format!(
        "{}/../../assets/examples/fourbar-crank-rocker.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let MechanismFile::Sketch(s) = MechanismFile::from_json(&text).unwrap() else {
        panic!("not a sketch")
    };
    assert_eq!(s, Sketch::default_four_bar());
}

#[test]
fn the_loop_form_four_bar_solves_like_the_sketch() {
    let loops = example("fourbar-loops.json");
    let sketch = Mechanism::default_four_bar();
    let (a, b) = (loops.initial_state().unwrap(), sketch.initial_state().unwrap());
    for name in ["A", "B"] {
        let pa = a.joints[loops.system().joint_index(name).unwrap()].p;
        let pb = b.joints[sketch.system().joint_index(name).unwrap()].p;
        assert!((pa - pb).length() < 1e-14, "{name}: {pa} vs {pb}");
        let va = a.joints[loops.system().joint_index(name).unwrap()].a;
        let vb = b.joints[sketch.system().joint_index(name).unwrap()].a;
        assert!((va - vb).length() < 1e-14, "{name}: {va} vs {vb}");
    }
}

fn same_motion(m1: &Mechanism, s1: &State, m2: &Mechanism, s2: &State) {
    for (j, js) in m1.system().joints.iter().zip(&s1.joints) {
        let k = m2
            .system()
            .joint_index(&j.name)
            .unwrap_or_else(|| panic!("joint {} lost", j.name));
        let other = s2.joints[k];
        assert!(
            (js.p - other.p).length() < 1e-9,
            "joint {}: {} vs {}",
            j.name,
            js.p,
            other.p
        );
        assert!((js.v - other.v).length() < 1e-9, "joint {} velocity", j.name);
        assert!((js.a - other.a).length() < 1e-9, "joint {} acceleration", j.name);
    }
}

#[test]
fn sketch_to_loop_form_and_back_keeps_the_meaning() {
    for name in SKETCHES {
        let m = example(name);
        let original = m.sketch().cloned().unwrap();
        // Sketch → loop-form JSON → mechanism: same motion.
        let json = MechanismFile::Loops(m.to_loop_file()).to_json();
        let via_loops = Mechanism::from_json(&json).unwrap_or_else(|e| panic!("{name}: {e}\n{json}"));
        let (s1, s2) = (m.initial_state().unwrap(), via_loops.initial_state().unwrap());
        same_motion(&m, &s1, &via_loops, &s2);
        assert_eq!(m.plan().steps().len(), via_loops.plan().steps().len());
        // … → sketch again: the same joints, links, sliders and drivers.
        let back = via_loops.to_sketch().unwrap();
        assert_eq!(back.joints.len(), original.joints.len(), "{name}");
        for j in &original.joints {
            let b = back.joints.iter().find(|b| b.id == j.id).unwrap();
            assert!(
                (b.x - j.x).abs() < 1e-9 && (b.y - j.y).abs() < 1e-9,
                "{name} joint {}",
                j.id
            );
            assert_eq!(b.ground, j.ground, "{name} joint {}", j.id);
        }
        for l in &original.links {
            let b = back
                .links
                .iter()
                .find(|b| b.id == l.id)
                .unwrap_or_else(|| panic!("{name}: link {} lost", l.id));
            let (mut x, mut y) = (l.joints.clone(), b.joints.clone());
            x.sort();
            y.sort();
            assert_eq!(x, y, "{name} link {}", l.id);
            assert_eq!(b.extensible, l.extensible);
        }
        assert_eq!(back.sliders.len(), original.sliders.len());
        for s in &original.sliders {
            let b = back.sliders.iter().find(|b| b.id == s.id).unwrap();
            assert_eq!(
                (&b.joint, &b.on, &b.through),
                (&s.joint, &s.on, &s.through),
                "{name} slider {}",
                s.id
            );
        }
        assert_eq!(back.drivers.len(), original.drivers.len());
        // And the rebuilt sketch moves the same way, through a quarter turn.
        let again = Mechanism::from_sketch(&back).unwrap();
        let mut a = m.initial_state().unwrap();
        let mut b = again.initial_state().unwrap();
        for k in 0..20 {
            let t = k as f64 * 0.05; // 0.95 s: within the triple-rocker's ±68° swing
            m.plan()
                .solve(&m.input_at(t), nbar_solver::Branching::Nearest, &mut a)
                .unwrap();
            again
                .plan()
                .solve(&again.input_at(t), nbar_solver::Branching::Nearest, &mut b)
                .unwrap();
            same_motion(&m, &a, &again, &b);
        }
    }
}

#[test]
fn loop_form_to_sketch_and_back_keeps_the_meaning() {
    let m = example("fourbar-loops.json");
    let sketch = m.to_sketch().unwrap();
    let text = MechanismFile::Sketch(sketch).to_json();
    let again = Mechanism::from_json(&text).unwrap();
    let (a, b) = (m.initial_state().unwrap(), again.initial_state().unwrap());
    same_motion(&m, &a, &again, &b);
    // The loop file written back parses to the same file.
    let lf: LoopFile = m.to_loop_file();
    let MechanismFile::Loops(reread) =
        MechanismFile::from_json(&MechanismFile::Loops(lf.clone()).to_json()).unwrap()
    else {
        panic!()
    };
    assert_eq!(reread, lf);
}

fn sketch(json: &str) -> Mechanism {
    Mechanism::from_json(json).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn default_drivers_four_bar_drives_the_first_moving_link() {
    let m = sketch(
        r#"{"joints":[{"id":"O2","x":0,"y":0,"ground":true},{"id":"O4","x":6,"y":0,"ground":true},
            {"id":"A","x":2,"y":0},{"id":"B","x":0,"y":6.708203932499369}],
           "links":[{"id":"L2","joints":["O2","A"]},{"id":"L3","joints":["A","B"]},{"id":"L4","joints":["O4","B"]}]}"#,
    );
    let drivers = &m.sketch().unwrap().drivers;
    assert_eq!(drivers.len(), 1);
    assert_eq!(drivers[0].link(), Some("L2"));
    assert_eq!(drivers[0].about_toward().0, Some("O2"));
    assert_eq!(m.system().drivers[0].rate, 1.0);
}

#[test]
fn default_drivers_five_bar_drives_all_but_the_last_two() {
    // Ground O1–O5 and moving links a, b, c, d in loop order: a and b are driven, c and d solved.
    let m = sketch(
        r#"{"joints":[{"id":"O1","x":0,"y":0,"ground":true},{"id":"O5","x":5,"y":0,"ground":true},
            {"id":"P","x":0,"y":2},{"id":"Q","x":2.5,"y":4},{"id":"R","x":5,"y":2}],
           "links":[{"id":"a","joints":["O1","P"]},{"id":"b","joints":["P","Q"]},{"id":"c","joints":["Q","R"]},{"id":"d","joints":["R","O5"]}]}"#,
    );
    let driven: Vec<&str> = m
        .sketch()
        .as_ref()
        .unwrap()
        .drivers
        .iter()
        .map(|d| d.link().unwrap())
        .collect();
    assert_eq!(driven, ["a", "b"]);
    assert_eq!(m.plan().steps()[0].case, PositionCase::Case4);
    assert_closes(&m, &m.initial_state().unwrap(), 1e-12);
}

#[test]
fn default_three_link_loop_makes_the_last_link_variable_in_length() {
    let m = sketch(
        r#"{"joints":[{"id":"O2","x":0,"y":0,"ground":true},{"id":"O3","x":5,"y":1,"ground":true},{"id":"A","x":2,"y":0}],
           "links":[{"id":"crank","joints":["O2","A"]},{"id":"arm","joints":["A","O3"]}]}"#,
    );
    let s = m.sketch().unwrap();
    assert!(s.links.iter().find(|l| l.id == "arm").unwrap().extensible);
    assert_eq!(s.drivers[0].link(), Some("crank"));
    assert_eq!(m.plan().steps()[0].case, PositionCase::Case1);
    let st = m.initial_state().unwrap();
    assert!((st.vectors[m.system().vector_index("arm").unwrap()].r - 10f64.sqrt()).abs() < 1e-14);
}

#[test]
fn every_example_loads_solves_and_closes() {
    for name in SKETCHES.iter().chain(&["fourbar-loops.json"]) {
        let m = example(name);
        let s = m.initial_state().unwrap();
        assert_closes(&m, &s, 1e-12);
    }
}

#[test]
fn the_examples_in_the_format_document_load_and_solve() {
    let doc =
        std::fs::read_to_string(format!("{}/../../docs/FORMAT.md", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let blocks: Vec<&str> = doc
        .split("```json\n")
        .skip(1)
        .map(|b| b.split("```").next().unwrap())
        .collect();
    assert_eq!(blocks.len(), 3, "one example of each form, then a synthesis spec");
    let spec = nbar_solver::synthesis::SynthesisSpec::from_json(blocks[2]).unwrap();
    assert_eq!(spec.problem().unwrap().0.targets.len(), 4);
    let sketch = Mechanism::from_json(blocks[0]).unwrap();
    assert!(sketch.sketch().is_some());
    assert_eq!(
        sketch.initial_state().unwrap().joints[3].p,
        example("slider-crank.json").initial_state().unwrap().joints[3].p
    );
    let loops = Mechanism::from_json(blocks[1]).unwrap();
    assert!(loops.sketch().is_none());
    // The loop-form Watt II takes the sketched assembly: D = (5.0654…, 2.3767…) at θ₂ = 0.
    let s = loops.initial_state().unwrap();
    let d = s.joints[loops.system().joint_index("D").unwrap()].p;
    assert!(
        (d - glam::DVec2::new(5.065446847434773, 2.3767843111975697)).length() < 1e-12,
        "{d}"
    );
    assert_closes(&loops, &s, 1e-12);
}

/// Found by the `convert` fuzz target (fuzz/regressions/convert-id-with-space.json): a link id with a
/// leading space was trimmed when the loop form was read back, and its vector was then not found.
#[test]
fn regression_ids_with_spaces_survive_the_loop_form() {
    let m = sketch(
        r#"{"joints":[{"id":"O2","x":0,"y":0,"ground":true},{"id":"O4","x":4,"y":0,"ground":true},
            {"id":"A","x":3,"y":0},{"id":"B","x":3.5,"y":1.9364916731037085}],
           "links":[{"id":"input","joints":["O2","A"]},{"id":" coupler","joints":["A","B"]},{"id":"output","joints":["O4","B"]}]}"#,
    );
    let text = MechanismFile::Loops(m.to_loop_file()).to_json();
    let back = Mechanism::from_json(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert!(back.system().vector_index(" coupler").is_some());
    same_motion(
        &m,
        &m.initial_state().unwrap(),
        &back,
        &back.initial_state().unwrap(),
    );
}

/// A link between two ground joints is part of the ground: a four-bar with its frame drawn as a link
/// solves like one without, and driving that link is refused by name.
#[test]
fn a_link_between_ground_joints_is_ground() {
    let with = r#"{"joints":[{"id":"J1","x":0,"y":0,"ground":true},{"id":"J2","x":1,"y":1},{"id":"J3","x":5,"y":3},{"id":"J4","x":6,"y":0,"ground":true}],
      "links":[{"id":"L1","joints":["J1","J2"]},{"id":"L2","joints":["J2","J3"]},{"id":"L3","joints":["J3","J4"]},{"id":"L4","joints":["J4","J1"]}]}"#;
    let without = r#"{"joints":[{"id":"J1","x":0,"y":0,"ground":true},{"id":"J2","x":1,"y":1},{"id":"J3","x":5,"y":3},{"id":"J4","x":6,"y":0,"ground":true}],
      "links":[{"id":"L1","joints":["J1","J2"]},{"id":"L2","joints":["J2","J3"]},{"id":"L3","joints":["J3","J4"]}]}"#;
    let a = nbar_solver::Mechanism::from_json(with).unwrap();
    let b = nbar_solver::Mechanism::from_json(without).unwrap();
    assert_eq!(a.system().loops.len(), 1);
    let (sa, sb) = (a.initial_state().unwrap(), b.initial_state().unwrap());
    for (p, q) in sa.joints.iter().zip(&sb.joints) {
        assert!((p.p - q.p).length() < 1e-15 && (p.v - q.v).length() < 1e-15);
    }
    let driven = with.replace(
        r#"]}]}"#,
        r#"]}],"drivers":[{"kind":"angle","link":"L4","about":"J4"}]}"#,
    );
    let err = nbar_solver::Mechanism::from_json(&driven)
        .unwrap_err()
        .to_string();
    assert!(err.contains("L4") && err.contains("ground"), "{err}");
}

/// Ids of the user's that look like the names nbar makes up for vectors (`ground:O4`, `L3:C`) do not
/// collide with them: the user's link keeps its name, the made-up one gets `~2`, and the mechanism
/// solves, converts to loop form and back, and gives the same motion. An empty id is named by its
/// place in the file.
#[test]
fn ids_like_made_up_vector_names_and_empty_ids() {
    let four_bar = |coupler: &str, rocker: &str| {
        format!(
            r#"{{"joints":[{{"id":"O2","x":0,"y":0,"ground":true}},{{"id":"O4","x":6,"y":0,"ground":true}},{{"id":"A","x":2,"y":0}},{{"id":"B","x":0,"y":6.708203932499369}},{{"id":"C","x":1,"y":4}}],"links":[{{"id":"L2","joints":["O2","A"]}},{{"id":"{coupler}","joints":["A","B","C"]}},{{"id":"{rocker}","joints":["O4","B"]}}]}}"#
        )
    };
    let plain = Mechanism::from_json(&four_bar("L3", "L4")).unwrap();
    for (coupler, rocker) in [("ground:O4", "L4"), ("L3", "L3:C"), ("ground:O4", "ground:O4~2")] {
        let m = Mechanism::from_json(&four_bar(coupler, rocker))
            .unwrap_or_else(|e| panic!("{coupler}, {rocker}: {e}"));
        let names: Vec<&str> = m.system().vectors.iter().map(|v| v.name.as_str()).collect();
        let mut unique = names.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), names.len(), "{names:?}");
        assert!(names.contains(&coupler) && names.contains(&rocker), "{names:?}");
        let back = Mechanism::from_json(&serde_json::to_string(&m.to_loop_file()).unwrap()).unwrap();
        let (a, b, c) = (
            plain.initial_state().unwrap(),
            m.initial_state().unwrap(),
            back.initial_state().unwrap(),
        );
        for k in 0..a.joints.len() {
            assert!((a.joints[k].p - b.joints[k].p).length() < 1e-12);
            assert!((a.joints[k].v - c.joints[k].v).length() < 1e-12);
        }
    }
    let empty = four_bar("L3", "L4").replace(r#"{"id":"C","x":1"#, r#"{"id":"","x":1"#);
    let err = Mechanism::from_json(&empty).unwrap_err().to_string();
    assert!(err.contains("joints[4] has an empty id"), "{err}");
    let empty = four_bar("L3", " ");
    let err = Mechanism::from_json(&empty).unwrap_err().to_string();
    assert!(err.contains("links[2] has an empty id"), "{err}");
}

/// A JSON value with every number as a double, so that `1` and `1.0` compare equal.
fn numbers_as_doubles(v: &serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    match v {
        Value::Number(n) => serde_json::json!(n.as_f64()),
        Value::Array(a) => Value::Array(a.iter().map(numbers_as_doubles).collect()),
        Value::Object(o) => Value::Object(
            o.iter()
                .map(|(k, x)| (k.clone(), numbers_as_doubles(x)))
                .collect(),
        ),
        other => other.clone(),
    }
}

/// Every shipped file's drivers — sketches and loop forms — read into the typed drivers and write
/// back as the same JSON objects, field for field: the tagged enum keeps the file format. The
/// bad-input corpus's drivers too, one by one, wherever a driver reads at all (its other faults
/// aside); the unit tests beside the reader cover each kind's every field.
#[test]
fn every_files_drivers_write_back_as_read() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut kinds = std::collections::BTreeSet::new();
    let mut count = 0;
    for dir in [
        "assets/examples",
        "tests/data",
        "tests/reference",
        "tests/bad-inputs",
    ] {
        for entry in std::fs::read_dir(root.join(dir)).unwrap() {
            let path = entry.unwrap().path();
            let Ok(text) = std::fs::read_to_string(&path) else {
                continue;
            };
            let Ok(given) = serde_json::from_str::<serde_json::Value>(&text) else {
                continue;
            };
            let Some(drivers) = given.get("drivers").and_then(|d| d.as_array()) else {
                continue;
            };
            for d in drivers {
                let Ok(spec) = serde_json::from_value::<nbar_solver::DriverSpec>(d.clone()) else {
                    assert!(dir.ends_with("bad-inputs"), "{}: {d}", path.display());
                    continue;
                };
                let written = serde_json::to_value(&spec).unwrap();
                assert_eq!(
                    numbers_as_doubles(&written),
                    numbers_as_doubles(d),
                    "{}",
                    path.display()
                );
                kinds.insert(spec.kind().word());
                count += 1;
            }
        }
    }
    assert!(count >= 40, "{count} drivers");
    assert!(kinds.len() >= 3, "{kinds:?}");
}

/// A link whose id is a name the compiler makes for a plate's second edge (`L4:C` for plate L4's
/// edge to C) is a link of its own: the generated vector takes a fresh name, every vector's name
/// stays unique, and the mechanism moves exactly as with the link's first name.
#[test]
fn a_link_named_like_a_generated_vector_is_its_own_link() {
    let path = format!(
        "{}/../../assets/examples/watt2-sixbar.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(path).unwrap();
    let renamed = text.replace("\"L5\"", "\"L4:C\"");
    assert_ne!(renamed, text);
    let (a, b) = (
        Mechanism::from_json(&text).unwrap(),
        Mechanism::from_json(&renamed).unwrap(),
    );
    let names: std::collections::BTreeSet<_> = b.system().vectors.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names.len(), b.system().vectors.len(), "{names:?}");
    assert!(names.contains("L4:C"));
    let (sa, sb) = (a.initial_state().unwrap(), b.initial_state().unwrap());
    for (j, joint) in a.system().joints.iter().enumerate() {
        let k = b.system().joint_index(&joint.name).unwrap();
        assert_eq!(sa.joints[j].p, sb.joints[k].p, "{}", joint.name);
    }
}
