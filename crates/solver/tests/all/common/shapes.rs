//! Generators of random mechanisms of every class, as sketch JSON from random coordinates (`None`
//! where the coordinates make no mechanism), shared by the differential and instant-centre tests.

use glam::DVec2;
use proptest::prelude::*;
use serde_json::{Value, json};

/// The crank's angular acceleration is this × a coordinate in [−5, 5]: |α| ≤ 0.1 rad/s², so that ω
/// stays within 1 ± 0.63 over the turn. (With |α| up to 5 the crank turns up to 2 rad a step and
/// reverses; `fast_cranks_long` runs those in the long run — docs/ACCURACY.md.)
pub const ACCEL: f64 = 0.02;
pub fn joint(id: &str, p: DVec2, ground: bool) -> Value {
    json!({"id": id, "x": p.x, "y": p.y, "ground": ground})
}

pub fn link(id: &str, joints: &[&str]) -> Value {
    json!({"id": id, "joints": joints})
}

pub fn crank_driver(link: &str, about: &str, omega: f64, alpha: f64) -> Value {
    json!({"kind": "angle", "link": link, "about": about, "omega": omega, "alpha": alpha})
}

pub fn pt(c: &[f64], k: usize) -> DVec2 {
    DVec2::new(c[2 * k], c[2 * k + 1])
}

// ---- generators: a JSON sketch from random coordinates, or `None` when they make no mechanism ----

pub fn four_bar(c: &[f64]) -> Value {
    json!({
        "joints": [joint("O2", pt(c, 0), true), joint("O4", pt(c, 1), true), joint("A", pt(c, 2), false), joint("B", pt(c, 3), false)],
        "links": [link("crank", &["O2", "A"]), link("coupler", &["A", "B"]), link("rocker", &["O4", "B"])],
        "drivers": [crank_driver("crank", "O2", 1.0, ACCEL * c[8])],
    })
}

/// A four-bar with a change point: lengths x + y = z + w assigned to the links in random order,
/// assembled by intersecting circles.
pub fn change_point_four_bar(x: f64, y: f64, z: f64, perm: usize, theta: f64, root: bool) -> Option<Value> {
    let w = x + y - z;
    if w < 0.2 {
        return None;
    }
    let mut l = [x, y, z, w];
    // Rotate the assignment: ground, crank, coupler, rocker.
    l.rotate_left(perm % 4);
    if perm / 4 % 2 == 1 {
        l.swap(1, 3);
    }
    let [g, a, b, r] = l;
    let o2 = DVec2::ZERO;
    let o4 = DVec2::new(g, 0.0);
    let pa = a * DVec2::from_angle(theta);
    let d = o4 - pa;
    let dl = d.length();
    let xx = (dl * dl + b * b - r * r) / (2.0 * dl);
    let h2 = b * b - xx * xx;
    if !(h2 > 1e-6 * b * b) {
        return None;
    }
    let e = d / dl;
    let h = h2.sqrt() * if root { 1.0 } else { -1.0 };
    let pb = pa + e * xx + e.perp() * h;
    Some(json!({
        "joints": [joint("O2", o2, true), joint("O4", o4, true), joint("A", pa, false), joint("B", pb, false)],
        "links": [link("crank", &["O2", "A"]), link("coupler", &["A", "B"]), link("rocker", &["O4", "B"])],
        "drivers": [crank_driver("crank", "O2", 1.0, 0.0)],
    }))
}

pub fn slider_crank(c: &[f64]) -> Value {
    let o = pt(c, 0);
    let p = pt(c, 1);
    let dir = DVec2::from_angle(c[4]);
    let b = p + c[5] * dir;
    json!({
        "joints": [joint("O", o, true), joint("P", p, true), joint("A", pt(c, 3), false), joint("B", b, false)],
        "links": [link("crank", &["O", "A"]), link("rod", &["A", "B"])],
        "sliders": [{"id": "s", "joint": "B", "on": "ground", "through": "P", "angle_deg": c[4].to_degrees()}],
        "drivers": [crank_driver("crank", "O", 1.0, ACCEL * c[8])],
    })
}

/// A slider-crank whose ground line passes through a point of the frame given by coordinates (no
/// joint there), at a random angle.
pub fn point_line_slider_crank(c: &[f64]) -> Value {
    let o = pt(c, 0);
    let p = pt(c, 1);
    let dir = DVec2::from_angle(c[4]);
    let b = p + c[5] * dir;
    json!({
        "joints": [joint("O", o, true), joint("A", pt(c, 3), false), joint("B", b, false)],
        "links": [link("crank", &["O", "A"]), link("rod", &["A", "B"])],
        "sliders": [{"id": "s", "joint": "B", "on": "ground", "through": [p.x, p.y], "angle_deg": c[4].to_degrees()}],
        "drivers": [crank_driver("crank", "O", 1.0, ACCEL * c[8])],
    })
}

/// An inverted slider-crank whose slot on the rocker is offset from the rocker's joints: the line
/// passes through a point of the rocker given by coordinates, parallel to the rocker.
pub fn offset_slot_inverted_slider_crank(c: &[f64]) -> Value {
    let o2 = pt(c, 0);
    let o4 = pt(c, 1);
    let a = pt(c, 2);
    let k = 1.2 + c[5].abs();
    let cpt = o4 + k * (a - o4);
    // The slot: through a point beside the rocker's line, offset by up to 0.4 of the rocker, with
    // A on it.
    let e = (cpt - o4).normalize();
    let offset = 0.08 * c[6] * (cpt - o4).length();
    let on_slot = a + e.perp() * offset;
    let through = on_slot - e * 0.3 * (cpt - o4).length();
    json!({
        "joints": [joint("O2", o2, true), joint("O4", o4, true), joint("A", on_slot, false), joint("C", cpt, false)],
        "links": [link("crank", &["O2", "A"]), link("rocker", &["O4", "C"])],
        "sliders": [{"id": "s", "joint": "A", "on": "rocker", "through": [through.x, through.y], "angle_deg": e.y.atan2(e.x).to_degrees()}],
        "drivers": [crank_driver("crank", "O2", 1.0, ACCEL * c[8])],
    })
}

/// An inverted slider-crank (the quick return's core): the crank's end slides along the rocker.
pub fn inverted_slider_crank(c: &[f64]) -> Value {
    let o2 = pt(c, 0);
    let o4 = pt(c, 1);
    let a = pt(c, 2);
    let k = 1.2 + c[5].abs();
    let cpt = o4 + k * (a - o4);
    json!({
        "joints": [joint("O2", o2, true), joint("O4", o4, true), joint("A", a, false), joint("C", cpt, false)],
        "links": [link("crank", &["O2", "A"]), link("rocker", &["O4", "C"])],
        "sliders": [{"id": "s", "joint": "A", "on": "rocker", "through": "O4", "toward": "C"}],
        "drivers": [crank_driver("crank", "O2", 1.0, ACCEL * c[8])],
    })
}

pub fn watt1(c: &[f64]) -> Value {
    let ids = ["O2", "O4", "A", "B", "C", "D", "E"];
    json!({
        "joints": ids.iter().enumerate().map(|(k, id)| joint(id, pt(c, k), k < 2)).collect::<Vec<_>>(),
        "links": [link("crank", &["O2", "A"]), link("coupler", &["A", "B", "C"]), link("rocker", &["O4", "B", "D"]),
                  link("CE", &["C", "E"]), link("ED", &["E", "D"])],
        "drivers": [crank_driver("crank", "O2", 1.0, 0.0)],
    })
}

pub fn watt2(c: &[f64]) -> Value {
    let ids = ["O2", "O4", "O6", "A", "B", "C", "D"];
    json!({
        "joints": ids.iter().enumerate().map(|(k, id)| joint(id, pt(c, k), k < 3)).collect::<Vec<_>>(),
        "links": [link("crank", &["O2", "A"]), link("coupler", &["A", "B"]), link("rocker", &["O4", "B", "C"]),
                  link("CD", &["C", "D"]), link("out", &["O6", "D"])],
        "drivers": [crank_driver("crank", "O2", 1.0, 0.0)],
    })
}

/// Stephenson I: the ground is a ternary link (a four-bar whose coupler plate drives a dyad to a third
/// ground pivot).
pub fn stephenson1(c: &[f64]) -> Value {
    let ids = ["O2", "O4", "O6", "A", "B", "C", "D"];
    json!({
        "joints": ids.iter().enumerate().map(|(k, id)| joint(id, pt(c, k), k < 3)).collect::<Vec<_>>(),
        "links": [link("crank", &["O2", "A"]), link("coupler", &["A", "B", "C"]), link("rocker", &["O4", "B"]),
                  link("CD", &["C", "D"]), link("out", &["O6", "D"])],
        "drivers": [crank_driver("crank", "O2", 1.0, 0.0)],
    })
}

/// Stephenson II: the ground is the binary link between the two ternary links; driven by one of them.
pub fn stephenson2(c: &[f64]) -> Value {
    let ids = ["Oa", "Ob", "P", "Q", "S", "U", "X"];
    json!({
        "joints": ids.iter().enumerate().map(|(k, id)| joint(id, pt(c, k), k < 2)).collect::<Vec<_>>(),
        "links": [link("T1", &["Oa", "P", "Q"]), link("T2", &["Ob", "S", "U"]), link("PS", &["P", "S"]),
                  link("QX", &["Q", "X"]), link("XU", &["X", "U"])],
        "drivers": [crank_driver("T1", "Oa", 1.0, 0.0)],
    })
}

/// Stephenson III: the ground is a binary link of the two-binary chain; driven from the crank, its two
/// loops close only together (a block).
pub fn stephenson3(c: &[f64]) -> Value {
    let ids = ["Oa", "Ob", "R", "P", "Q", "S", "U"];
    json!({
        "joints": ids.iter().enumerate().map(|(k, id)| joint(id, pt(c, k), k < 2)).collect::<Vec<_>>(),
        "links": [link("crank", &["Ob", "R"]), link("T1", &["Oa", "P", "Q"]), link("T2", &["R", "S", "U"]),
                  link("B1", &["P", "S"]), link("B2", &["Q", "U"])],
        "drivers": [crank_driver("crank", "Ob", 1.0, 0.0)],
    })
}

/// A shipped example with every joint moved at random by up to `spread` × its size.
pub fn perturbed(name: &str, c: &[f64], spread: f64) -> Value {
    let path = format!("{}/../../assets/examples/{name}", env!("CARGO_MANIFEST_DIR"));
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let joints = v["joints"].as_array_mut().unwrap();
    let (lo, hi) = joints.iter().fold((f64::MAX, f64::MIN), |(lo, hi), j| {
        let (x, y) = (j["x"].as_f64().unwrap(), j["y"].as_f64().unwrap());
        (lo.min(x).min(y), hi.max(x).max(y))
    });
    let size = hi - lo;
    for (k, j) in joints.iter_mut().enumerate() {
        let x = j["x"].as_f64().unwrap() + spread * size * c[(2 * k) % c.len()];
        let y = j["y"].as_f64().unwrap() + spread * size * c[(2 * k + 1) % c.len()];
        j["x"] = json!(x);
        j["y"] = json!(y);
    }
    v
}

/// A sketch with every joint's coordinates multiplied by `k` (and the points of slider lines given
/// by coordinates with them): the same mechanism at another scale.
pub fn scaled(v: &Value, k: f64) -> Value {
    let mut v = v.clone();
    for j in v["joints"].as_array_mut().unwrap() {
        j["x"] = json!(j["x"].as_f64().unwrap() * k);
        j["y"] = json!(j["y"].as_f64().unwrap() * k);
    }
    for s in v
        .get_mut("sliders")
        .and_then(Value::as_array_mut)
        .into_iter()
        .flatten()
    {
        if let Some(p) = s["through"].as_array_mut() {
            p.iter_mut().for_each(|x| *x = json!(x.as_f64().unwrap() * k));
        }
    }
    v
}

pub fn coords(n: usize) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(-5.0..5.0f64, n)
}

pub fn unit_coords(n: usize) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(-1.0..1.0f64, n)
}

/// The lengths (three free, the fourth closing s + l = p + q), their assignment to the links, the
/// crank's angle and the assembly of a change-point four-bar.
pub fn change_point_coords() -> impl Strategy<Value = (f64, f64, f64, usize, f64, bool)> {
    (
        0.3..5.0f64,
        0.3..5.0f64,
        0.3..5.0f64,
        0usize..8,
        0.0..std::f64::consts::TAU,
        any::<bool>(),
    )
}

// ---- open chains, closed by the virtual ground vector ----

/// A 2R arm from a ground pivot, both joints driven (forward kinematics).
pub fn arm_2r(c: &[f64]) -> Value {
    json!({
        "joints": [joint("O", pt(c, 0), true), joint("A", pt(c, 1), false), joint("E", pt(c, 2), false)],
        "links": [link("upper", &["O", "A"]), link("fore", &["A", "E"])],
        "drivers": [crank_driver("upper", "O", 1.0, ACCEL * c[6]), crank_driver("fore", "A", 0.2 * c[7], ACCEL * c[8])],
    })
}

/// A 3R arm from a ground pivot, its last link a plate with a tool point, every joint driven.
pub fn arm_3r(c: &[f64]) -> Value {
    json!({
        "joints": [joint("O", pt(c, 0), true), joint("A", pt(c, 1), false), joint("B", pt(c, 2), false), joint("E", pt(c, 3), false), joint("T", pt(c, 4), false)],
        "links": [link("l1", &["O", "A"]), link("l2", &["A", "B"]), link("l3", &["B", "E", "T"])],
        "drivers": [crank_driver("l1", "O", 1.0, ACCEL * c[10]), crank_driver("l2", "A", 0.3 * c[11], 0.0), crank_driver("l3", "B", -0.2 * c[12], ACCEL * c[13])],
    })
}

/// An RP arm: a link turning about a ground pivot, a block sliding along it (driven in and out).
pub fn arm_rp(c: &[f64]) -> Value {
    let o = pt(c, 0);
    let a = pt(c, 1);
    let e = o + (0.3 + 0.1 * c[4].abs()) * (a - o);
    json!({
        "joints": [joint("O", o, true), joint("A", a, false), joint("E", e, false)],
        "links": [link("arm", &["O", "A"])],
        "sliders": [{"id": "s", "joint": "E", "on": "arm", "through": "O", "toward": "A"}],
        "drivers": [crank_driver("arm", "O", 1.0, ACCEL * c[5]), {"kind": "length", "slider": "s", "v": 0.1 * c[6], "a": 0.0}],
    })
}

/// A four-bar with an open branch: a link pinned to the coupler's joint B, its angle driven.
pub fn branched_four_bar(c: &[f64]) -> Value {
    let mut v = four_bar(c);
    v["joints"]
        .as_array_mut()
        .unwrap()
        .push(joint("E", pt(c, 4), false));
    v["links"]
        .as_array_mut()
        .unwrap()
        .push(link("branch", &["B", "E"]));
    v["drivers"]
        .as_array_mut()
        .unwrap()
        .push(crank_driver("branch", "B", 0.5 * c[9], 0.0));
    v
}

/// A 2R arm whose free end is driven along a straight line through its sketched place, at a random
/// direction (inverse kinematics: both joint angles unknown, two configurations).
pub fn arm_2r_line(c: &[f64]) -> Value {
    let e = pt(c, 2);
    json!({
        "joints": [joint("O", pt(c, 0), true), joint("A", pt(c, 1), false), joint("E", e, false)],
        "links": [link("upper", &["O", "A"]), link("fore", &["A", "E"])],
        "ends": [{"joint": "E", "from": "O"}],
        "drivers": [{"kind": "line", "end": "E", "angle_deg": 36.0 * c[6], "v": 0.2 * c[7], "a": 0.02 * c[8]}],
    })
}

/// A 2R arm whose free end goes round a circle about a point near it.
pub fn arm_2r_circle(c: &[f64]) -> Value {
    let e = pt(c, 2);
    let centre = e + 0.1 * DVec2::new(c[6], c[7]);
    json!({
        "joints": [joint("O", pt(c, 0), true), joint("A", pt(c, 1), false), joint("E", e, false)],
        "links": [link("upper", &["O", "A"]), link("fore", &["A", "E"])],
        "ends": [{"joint": "E", "from": "O"}],
        "drivers": [{"kind": "circle", "end": "E", "centre": [centre.x, centre.y], "omega": 1.0, "alpha": ACCEL * c[8]}],
    })
}

/// A 3R arm: its first joint driven, its end along a line (the two other angles unknown).
pub fn arm_3r_line(c: &[f64]) -> Value {
    json!({
        "joints": [joint("O", pt(c, 0), true), joint("A", pt(c, 1), false), joint("B", pt(c, 2), false), joint("E", pt(c, 3), false)],
        "links": [link("l1", &["O", "A"]), link("l2", &["A", "B"]), link("l3", &["B", "E"])],
        "ends": [{"joint": "E", "from": "O"}],
        "drivers": [crank_driver("l1", "O", 0.2 * c[8], 0.0), {"kind": "line", "end": "E", "angle_deg": 36.0 * c[9], "v": 0.2}],
    })
}

// ---- prismatic pairs between two bodies (a block that keeps its carrier's angle) ----

/// A Scotch yoke at random: a crank's pin slides in a slot of a yoke that translates along a ground
/// line (the yoke the block of a prismatic pair with the ground), the guide and the slot at random
/// angles.
pub fn scotch_yoke(c: &[f64]) -> Option<Value> {
    let (o, a, g) = (pt(c, 0), pt(c, 1), pt(c, 2));
    let (u, w) = (
        DVec2::from_angle(c[6]),
        DVec2::from_angle(c[6] + 0.5 + 0.25 * c[7].abs()),
    );
    // A − G = t u + s w.
    let d = a - g;
    let det = u.perp_dot(w);
    let t = d.perp_dot(w) / det;
    let y = g + t * u;
    let r = y + (1.0 + 0.2 * c[8].abs()) * u;
    Some(json!({
        "joints": [joint("O", o, true), joint("A", a, false), joint("Y", y, false), joint("R", r, false)],
        "links": [link("crank", &["O", "A"]), link("yoke", &["Y", "R"])],
        "sliders": [
            {"id": "guide", "joint": "Y", "on": "ground", "through": [g.x, g.y], "angle_deg": c[6].to_degrees(), "block": "yoke"},
            {"id": "slot", "joint": "A", "on": "yoke", "through": "Y", "angle_deg": w.y.atan2(w.x).to_degrees()},
        ],
        "drivers": [crank_driver("crank", "O", 1.0, ACCEL * c[9])],
    }))
}

/// A slider-crank whose piston is a block (a link over the wrist pin and a point of its crown) that
/// translates along a ground line at a random angle.
pub fn block_slider_crank(c: &[f64]) -> Value {
    let (o, p) = (pt(c, 0), pt(c, 1));
    let dir = DVec2::from_angle(c[4]);
    let b = p + c[5] * dir;
    let crown = b + 0.3 * DVec2::new(c[6], c[7]);
    json!({
        "joints": [joint("O", o, true), joint("P", p, true), joint("A", pt(c, 3), false), joint("B", b, false), joint("C", crown, false)],
        "links": [link("crank", &["O", "A"]), link("rod", &["A", "B"]), link("piston", &["B", "C"])],
        "sliders": [{"id": "s", "joint": "B", "on": "ground", "through": "P", "angle_deg": c[4].to_degrees(), "block": "piston"}],
        "drivers": [crank_driver("crank", "O", 1.0, ACCEL * c[8])],
    })
}

/// An inverted slider-crank whose swinging block is a link: the crank's pin A is a joint of a block
/// [A, D] that slides along the rocker and turns with it.
pub fn swinging_block(c: &[f64]) -> Value {
    let (o2, o4, a) = (pt(c, 0), pt(c, 1), pt(c, 2));
    let k = 1.2 + c[5].abs();
    let cpt = o4 + k * (a - o4);
    let d = a + 0.3 * DVec2::new(c[6], c[7]);
    json!({
        "joints": [joint("O2", o2, true), joint("O4", o4, true), joint("A", a, false), joint("C", cpt, false), joint("D", d, false)],
        "links": [link("crank", &["O2", "A"]), link("rocker", &["O4", "C"]), link("block", &["A", "D"])],
        "sliders": [{"id": "s", "joint": "A", "on": "rocker", "through": "O4", "toward": "C", "block": "block"}],
        "drivers": [crank_driver("crank", "O2", 1.0, ACCEL * c[8])],
    })
}

/// A 2R arm whose end goes round a closed table of five points from its sketched place (a random
/// pentagon a tenth of the coordinates across), or along an open table of them to its last point.
pub fn arm_2r_table(c: &[f64], closed: bool) -> Value {
    let e = pt(c, 2);
    let points: Vec<[f64; 2]> = (0..5)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 5.0 + 0.3 * c[6];
            let q = if closed {
                e + 0.5 * (DVec2::from_angle(a) - DVec2::from_angle(0.3 * c[6])) * (1.0 + 0.2 * c[7].abs())
            } else {
                e + 0.3 * k as f64 * DVec2::new(1.0, 0.4 * (a.sin()))
            };
            [q.x, q.y]
        })
        .collect();
    json!({
        "joints": [joint("O", pt(c, 0), true), joint("A", pt(c, 1), false), joint("E", e, false)],
        "links": [link("upper", &["O", "A"]), link("fore", &["A", "E"])],
        "ends": [{"joint": "E", "from": "O"}],
        "drivers": [{"kind": "points", "end": "E", "points": points, "closed": closed, "v": 0.1 + 0.05 * c[8].abs()}],
    })
}
