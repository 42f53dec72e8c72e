//! nbar against the 40-digit reference solutions in `tests/reference/` (natural coordinates and
//! Newton–Raphson in mpmath, a method independent of the loop equations): every sample of every
//! reference, fed both as a sketch and in loop form, must match to 1e-13 absolute (the references are
//! of size ≤ 10 with ω = 1 rad/s, so this is ~1e-14 relative; doubles carry ~1e-16).
#![allow(clippy::unwrap_used)]

use glam::DVec2;
use nbar_solver::{Branching, LoopFile, Mechanism, Sketch, State, system::Role};
use serde_json::{Value, json};

const TOL: f64 = 1e-13;

fn reference(name: &str) -> Value {
    let path = format!("{}/tests/reference/{name}", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

/// The reference's joints, links, sliders and driver as an nbar sketch.
fn as_sketch(r: &Value) -> Sketch {
    let joints: Vec<Value> = r["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| json!({"id": j["name"], "x": j["x"], "y": j["y"], "ground": j["ground"]}))
        .collect();
    let links: Vec<Value> = r["links"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| json!({"id": l["name"], "joints": l["joints"], "ground": l["ground"]}))
        .collect();
    let sliders: Vec<Value> = r["sliders"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| match s["type"].as_str().unwrap() {
            "on_ground_line" => {
                let d = &s["direction"];
                let deg = d[1].as_f64().unwrap().atan2(d[0].as_f64().unwrap()).to_degrees();
                json!({"id": s["name"], "joint": s["joint"], "on": "ground", "through": s["line_point"], "angle_deg": deg})
            }
            "along_link" => json!({"id": s["name"], "joint": s["joint"], "on": s["link"],
                                   "through": s["line_from_to"][0], "toward": s["line_from_to"][1]}),
            other => panic!("slider type {other}"),
        })
        .collect();
    let d = &r["driver"];
    let sketch = json!({
        "joints": joints, "links": links, "sliders": sliders,
        "drivers": [{"kind": "angle", "link": d["link"], "about": d["ground_joint"], "toward": d["moving_joint"],
                     "theta0_deg": d["theta0_deg"], "omega": d["omega_rad_per_time"], "alpha": d["alpha_rad_per_time2"]}]
    });
    serde_json::from_value(sketch).unwrap()
}

/// The reference's `vector_loop` block as an nbar loop-form file.
fn as_loop_file(r: &Value) -> LoopFile {
    let vl = &r["vector_loop"];
    let ties: Vec<&Value> = vl["angle_relations"].as_array().unwrap().iter().collect();
    let vectors: Vec<Value> = vl["vectors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| {
            let name = v["name"].as_str().unwrap();
            let r_val = if v["r_known"].as_bool().unwrap() { v["r"].clone() } else { json!({"unknown": v["r"]}) };
            let theta = if let Some(t) = ties.iter().find(|t| t["vector"] == name) {
                json!({"tie": t["theta_equals"], "plus_deg": t["plus_offset_deg"]})
            } else if v["is_driver"].as_bool().unwrap() {
                json!("driven")
            } else if v["theta_known"].as_bool().unwrap() {
                v["theta_deg"].clone()
            } else {
                json!({"unknown": v["theta_deg"]})
            };
            json!({"id": name, "from": v["from"], "to": v["to"], "body": v["body"], "r": r_val, "theta_deg": theta})
        })
        .collect();
    let loops: Vec<Value> = vl["loops"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| {
            let terms: Vec<String> = l["terms"]
                .as_array()
                .unwrap()
                .iter()
                .map(|t| {
                    format!(
                        "{}{}",
                        if t[0].as_i64().unwrap() < 0 { "-" } else { "+" },
                        t[1].as_str().unwrap()
                    )
                })
                .collect();
            json!({"id": l["name"], "terms": terms})
        })
        .collect();
    let d = &vl["driver"];
    let first = &r["joints"][0];
    serde_json::from_value(json!({
        "form": "loops",
        "origin": {"joint": first["name"], "x": first["x"], "y": first["y"]},
        "vectors": vectors, "loops": loops,
        "drivers": [{"kind": "angle", "vector": d["vector"], "theta0_deg": d["theta0_deg"], "omega": d["omega"], "alpha": d["alpha"]}]
    }))
    .unwrap()
}

fn wrap(x: f64) -> f64 {
    x.sin().atan2(x.cos())
}

fn close(what: &str, k: usize, ours: f64, theirs: &Value) {
    let theirs = theirs.as_f64().unwrap_or_else(|| panic!("{what}: not a number"));
    assert!(
        (ours - theirs).abs() <= TOL,
        "sample {k} {what}: nbar {ours} vs reference {theirs} (diff {:e})",
        (ours - theirs).abs()
    );
}

/// Compares every sample: moving joints (x, y, vx, vy, ax, ay), vectors by their joints (r, ṙ, r̈, θ, ω,
/// α), links (θ from first to second joint, ω, α) and sliders (s, ṡ, s̈).
fn compare(m: &Mechanism, r: &Value) {
    let samples = r["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 72);
    let mut state: State = m.initial_state().unwrap();
    let sys = m.system();
    let joint = |s: &State, name: &str| s.joints[sys.joint_index(name).unwrap()];
    for sample in samples {
        let k = sample["k"].as_u64().unwrap() as usize;
        let t = sample["t"].as_f64().unwrap();
        m.plan()
            .solve(&m.input_at(t), Branching::Nearest, &mut state)
            .unwrap();
        for (name, j) in sample["joints"].as_object().unwrap() {
            let ours = joint(&state, name);
            for (field, v) in [
                ("x", ours.p.x),
                ("y", ours.p.y),
                ("vx", ours.v.x),
                ("vy", ours.v.y),
                ("ax", ours.a.x),
                ("ay", ours.a.y),
            ] {
                close(&format!("joint {name} {field}"), k, v, &j[field]);
            }
        }
        // Vectors, matched by the joints they join.
        for v in r["vector_loop"]["vectors"].as_array().unwrap() {
            let (from, to) = (
                sys.joint_index(v["from"].as_str().unwrap()),
                sys.joint_index(v["to"].as_str().unwrap()),
            );
            let Some(idx) = sys
                .vectors
                .iter()
                .position(|x| x.from.map(|j| j.0) == from && x.to.map(|j| j.0) == to)
            else {
                // nbar may join two ground joints by a different vector; ground vectors never move.
                continue;
            };
            let ours = state.vectors[idx];
            let theirs = &sample["vectors"][v["name"].as_str().unwrap()];
            let name = v["name"].as_str().unwrap();
            close(&format!("vector {name} r"), k, ours.r, &theirs["r"]);
            close(&format!("vector {name} ṙ"), k, ours.v, &theirs["r_dot"]);
            close(&format!("vector {name} r̈"), k, ours.a, &theirs["r_ddot"]);
            close(
                &format!("vector {name} θ"),
                k,
                wrap(ours.theta - theirs["theta_rad"].as_f64().unwrap()),
                &json!(0.0),
            );
            close(&format!("vector {name} ω"), k, ours.omega, &theirs["omega"]);
            close(&format!("vector {name} α"), k, ours.alpha, &theirs["alpha"]);
        }
        for (name, l) in sample["links"].as_object().unwrap() {
            let spec = r["links"]
                .as_array()
                .unwrap()
                .iter()
                .find(|x| x["name"] == name.as_str())
                .unwrap();
            let edge = l
                .get("edge")
                .cloned()
                .unwrap_or_else(|| json!([spec["joints"][0], spec["joints"][1]]));
            let d: DVec2 =
                joint(&state, edge[1].as_str().unwrap()).p - joint(&state, edge[0].as_str().unwrap()).p;
            close(
                &format!("link {name} θ"),
                k,
                wrap(d.to_angle() - l["theta_rad"].as_f64().unwrap()),
                &json!(0.0),
            );
            let body = sys
                .vectors
                .iter()
                .position(|v| matches!(&v.role, Role::Link { link } if link == name))
                .unwrap_or_else(|| panic!("no vector for link {name}"));
            close(
                &format!("link {name} ω"),
                k,
                state.vectors[body].omega,
                &l["omega"],
            );
            close(
                &format!("link {name} α"),
                k,
                state.vectors[body].alpha,
                &l["alpha"],
            );
        }
        if let Some(sliders) = sample.get("sliders").and_then(|s| s.as_object()) {
            for (name, s) in sliders {
                let idx = sys
                    .vectors
                    .iter()
                    .position(|v| matches!(&v.role, Role::Slider { slider, .. } if slider == name))
                    .or_else(|| {
                        // In loop form the slider is the vector with a variable length.
                        sys.vectors
                            .iter()
                            .position(|v| matches!(v.role, Role::Slider { .. }))
                    })
                    .unwrap();
                let ours = state.vectors[idx];
                close(&format!("slider {name} s"), k, ours.r, &s["s"]);
                close(&format!("slider {name} ṡ"), k, ours.v, &s["s_dot"]);
                close(&format!("slider {name} s̈"), k, ours.a, &s["s_ddot"]);
            }
        }
        let [p, v, a] = m.plan().residuals(sys, &state);
        assert!(
            p.max(v).max(a) <= 1e-12 * sys.size(),
            "sample {k}: residuals {p:e} {v:e} {a:e}"
        );
    }
}

fn check_both_forms(name: &str) {
    let r = reference(name);
    let sketch = Mechanism::from_sketch(&as_sketch(&r)).unwrap();
    compare(&sketch, &r);
    let loops = Mechanism::from_loop_file(&as_loop_file(&r)).unwrap();
    compare(&loops, &r);
}

#[test]
fn reference_four_bar_crank_rocker_open() {
    check_both_forms("fourbar_crank_rocker_open.json");
}

#[test]
fn reference_slider_crank_offset() {
    check_both_forms("slider_crank_offset.json");
}

#[test]
fn reference_watt_ii_six_bar() {
    check_both_forms("sixbar_watt2.json");
}
