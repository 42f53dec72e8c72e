//! Points given by their coordinates: slider lines through a point (`"through": [x, y]`) — the
//! offset slider-crank against its closed form, the file round trip, the loop form, and the errors —
//! and points of links (`"points"`, a coupler point) against the coupler's rigid motion.
#![allow(clippy::unwrap_used)]

use crate::common;

use glam::DVec2;
use nbar_solver::{Branching, Mechanism, format::LinePoint};
use serde_json::json;

/// An offset slider-crank: crank r about O = 0, rod l, the slider's line through P = (px, py) at
/// angle φ. In the line's frame (u = e^{iφ}, n = i u), A = r e^{iθ} is at a = (A − P)·u along it and
/// h = (A − P)·n across it, so the slider is at s = a + √(l² − h²) along the line (the root the
/// sketch starts on), and ṡ, s̈ follow from differentiating that (checked here by central
/// differences of the closed form).
#[test]
fn an_offset_slider_crank_follows_its_closed_form() {
    let (r, l, p, phi) = (1.3, 4.1, DVec2::new(0.4, -0.9), 0.35f64);
    let u = DVec2::from_angle(phi);
    let s_of = |theta: f64| {
        let a = DVec2::from_angle(theta) * r - p;
        let (along, across) = (a.dot(u), a.perp_dot(u));
        along + (l * l - across * across).sqrt()
    };
    let b0 = p + u * s_of(0.0);
    let sketch = json!({
        "joints": [{"id": "O", "x": 0.0, "y": 0.0, "ground": true}, {"id": "A", "x": r, "y": 0.0}, {"id": "B", "x": b0.x, "y": b0.y}],
        "links": [{"id": "crank", "joints": ["O", "A"]}, {"id": "rod", "joints": ["A", "B"]}],
        "sliders": [{"id": "s", "joint": "B", "on": "ground", "through": [p.x, p.y], "angle_deg": phi.to_degrees()}],
        "drivers": [{"kind": "angle", "link": "crank", "about": "O", "omega": 1.0, "alpha": 0.0}],
    });
    let m = Mechanism::from_json(&sketch.to_string()).unwrap();
    let b = m.system().joint_index("B").unwrap();
    let slide = m.system().vectors.iter().position(|v| v.name == "s").unwrap();
    let mut state = m.initial_state().unwrap();
    for k in 0..72 {
        let t = k as f64 * std::f64::consts::TAU / 72.0;
        m.plan()
            .solve(&m.input_at(t), Branching::Nearest, &mut state)
            .unwrap();
        let want = p + u * s_of(t);
        assert!(
            (state.joints[b].p - want).length() < 1e-12,
            "θ = {t}: {} vs {want}",
            state.joints[b].p
        );
        assert!((state.vectors[slide].r - s_of(t)).abs() < 1e-12);
        let h = 1e-5;
        let v = (s_of(t + h) - s_of(t - h)) / (2.0 * h);
        let a = (s_of(t + h) - 2.0 * s_of(t) + s_of(t - h)) / (h * h);
        assert!((state.vectors[slide].v - v).abs() < 1e-8, "ṡ at {t}");
        assert!((state.vectors[slide].a - a).abs() < 1e-4, "s̈ at {t}");
    }
    // The point is the slider line's origin, a point of the frame named after the slider.
    let line = m
        .system()
        .joint_index(&nbar_solver::format::line_point_name("s"))
        .unwrap();
    assert!(m.system().joints[line].ground);
    assert_eq!(m.system().joints[line].seed, p);

    // The file keeps the coordinates; the loop form (where the point is a joint) moves the same way.
    let file = m.sketch().cloned().unwrap();
    assert_eq!(file.sliders[0].through, LinePoint::At([p.x, p.y]));
    let again = Mechanism::from_json(&serde_json::to_string(&file).unwrap()).unwrap();
    let looped = Mechanism::from_json(&serde_json::to_string(&m.to_loop_file()).unwrap()).unwrap();
    for other in [again, looped] {
        let mut s = other.initial_state().unwrap();
        other
            .plan()
            .solve(&other.input_at(1.0), Branching::Nearest, &mut s)
            .unwrap();
        let want = p + u * s_of(1.0);
        let j = other.system().joint_index("B").unwrap();
        assert!((s.joints[j].p - want).length() < 1e-12);
    }
}

/// A slot offset on a moving link: the same motion as the link carrying a joint at that point (the
/// old workaround), and a slot on an extensible link is refused, naming the slider.
#[test]
fn an_offset_slot_on_a_link_moves_with_it() {
    let c = [
        0.0, 0.0, 3.0, 0.5, 0.8, 1.9, 0.0, 0.4, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    ];
    let sketch = common::shapes::offset_slot_inverted_slider_crank(&c);
    let m = Mechanism::from_json(&sketch.to_string()).unwrap();
    // The workaround: a joint at the point, on the rocker.
    let mut helper = sketch.clone();
    let at = helper["sliders"][0]["through"].clone();
    helper["joints"]
        .as_array_mut()
        .unwrap()
        .push(json!({"id": "P", "x": at[0], "y": at[1]}));
    helper["links"][1]["joints"]
        .as_array_mut()
        .unwrap()
        .push(json!("P"));
    helper["sliders"][0]["through"] = json!("P");
    let w = Mechanism::from_json(&helper.to_string()).unwrap();
    let (mut s, mut t) = (m.initial_state().unwrap(), w.initial_state().unwrap());
    let a = (
        m.system().joint_index("A").unwrap(),
        w.system().joint_index("A").unwrap(),
    );
    for k in 0..36 {
        let time = k as f64 * 0.1;
        m.plan()
            .solve(&m.input_at(time), Branching::Nearest, &mut s)
            .unwrap();
        w.plan()
            .solve(&w.input_at(time), Branching::Nearest, &mut t)
            .unwrap();
        assert!((s.joints[a.0].p - t.joints[a.1].p).length() < 1e-12, "step {k}");
        assert!((s.joints[a.0].v - t.joints[a.1].v).length() < 1e-11, "step {k}");
    }

    let bad = json!({
        "joints": [{"id": "O", "x": 0.0, "y": 0.0, "ground": true}, {"id": "Q", "x": 3.0, "y": 0.0, "ground": true}, {"id": "A", "x": 1.0, "y": 1.0}],
        "links": [{"id": "cyl", "joints": ["O", "A"], "extensible": true}, {"id": "crank", "joints": ["Q", "A"]}],
        "sliders": [{"id": "s9", "joint": "A", "on": "cyl", "through": [0.5, 0.5], "angle_deg": 45.0}],
    });
    let e = Mechanism::from_json(&bad.to_string()).unwrap_err().to_string();
    assert!(e.contains("s9") && e.contains("extensible link `cyl`"), "{e}");
}

/// A coupler point of the default four-bar, given in `"points"`: at every step it is where the
/// coupler's rigid motion carries it, P = A + e^{i(θ₃ − θ₃⁰)}(P⁰ − A⁰), with the velocity and
/// acceleration of a point of a rigid body (v = v_A + ω₃ J(P − A), a = a_A + (α₃ J − ω₃²)(P − A)); the
/// file keeps it; and a point on a missing or extensible link, or with a joint's id, is refused,
/// naming it.
#[test]
fn a_coupler_point_moves_with_its_link() {
    let mut sketch: serde_json::Value =
        serde_json::to_value(nbar_solver::Sketch::default_four_bar()).unwrap();
    let p0 = DVec2::new(3.5, 4.5);
    sketch["points"] = json!([{"id": "P", "on": "L3", "x": p0.x, "y": p0.y}]);
    let m = Mechanism::from_json(&sketch.to_string()).unwrap();
    let (a, p) = (
        m.system().joint_index("A").unwrap(),
        m.system().joint_index("P").unwrap(),
    );
    let coupler = m.system().vectors.iter().position(|v| v.name == "L3").unwrap();
    let mut s = m.initial_state().unwrap();
    let (a0, th0) = (s.joints[a].p, s.vectors[coupler].theta);
    for k in 0..90 {
        m.plan()
            .solve(&m.input_at(k as f64 * 0.07), Branching::Nearest, &mut s)
            .unwrap();
        let (ja, v) = (s.joints[a], s.vectors[coupler]);
        let d = DVec2::from_angle(v.theta - th0).rotate(p0 - a0);
        let j = |z: DVec2| DVec2::new(-z.y, z.x);
        assert!((s.joints[p].p - (ja.p + d)).length() < 1e-12, "step {k}");
        assert!(
            (s.joints[p].v - (ja.v + v.omega * j(d))).length() < 1e-11,
            "step {k}"
        );
        let acc = ja.a + v.alpha * j(d) - v.omega * v.omega * d;
        assert!((s.joints[p].a - acc).length() < 1e-10, "step {k}");
    }
    let file = m.sketch().cloned().unwrap();
    assert_eq!(file.points.len(), 1);
    assert_eq!(
        file.links.iter().find(|l| l.id == "L3").unwrap().joints,
        ["A", "B"],
        "the link is as drawn"
    );
    for (point, says) in [
        (json!({"id": "Q", "on": "L9", "x": 1.0, "y": 1.0}), "point `Q`"),
        (json!({"id": "A", "on": "L3", "x": 1.0, "y": 1.0}), "`A`"),
    ] {
        let mut bad = sketch.clone();
        bad["points"] = json!([point]);
        let e = Mechanism::from_json(&bad.to_string()).unwrap_err().to_string();
        assert!(e.contains(says), "{e}");
    }
    let mut bad = sketch.clone();
    bad["links"][1]["extensible"] = json!(true);
    let e = Mechanism::from_json(&bad.to_string()).unwrap_err().to_string();
    assert!(e.contains("point `P`") && e.contains("extensible"), "{e}");
}
