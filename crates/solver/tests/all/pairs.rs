//! Prismatic pairs between two bodies (a block that translates along its carrier and keeps its
//! angle), against closed forms derived separately: the Scotch yoke's simple harmonic travel and a
//! slider-crank's piston, whose crown point moves with the wrist pin; both file forms and the
//! conversions keep the pair; the instant centre of the block and its carrier is at infinity and
//! primary; bad pairs are refused by name. Random yokes, pistons and swinging blocks against the
//! natural-coordinate solver are in `differential.rs`.
#![allow(clippy::unwrap_used)]

use crate::common;

use common::sweep;
use glam::DVec2;
use nbar_solver::{Centres, InstantCentre, Mechanism, centres::Primary};
use serde_json::json;

/// The Scotch yoke of the examples (crank r = 1.5 at 1 rad/s from 30°): the yoke's travel along
/// the ground is x = r cos θ, its speed −rω sin θ and acceleration −rω² cos θ; its angle never
/// changes, and the pin's travel in the slot is r sin θ.
#[test]
fn the_scotch_yoke_moves_in_simple_harmonic_motion() {
    let m = common::example("scotch-yoke.json");
    let (y, r, a) = (
        m.system().joint_index("Y").unwrap(),
        m.system().joint_index("R").unwrap(),
        m.system().joint_index("A").unwrap(),
    );
    let dt = m.turn_dt();
    for (k, s) in sweep(&m, 360, dt).iter().enumerate() {
        let th = 30f64.to_radians() + k as f64 * dt;
        let (x, v, acc) = (1.5 * th.cos(), -1.5 * th.sin(), -1.5 * th.cos());
        let (py, pr) = (s.joints[y], s.joints[r]);
        assert!(
            (py.p - DVec2::new(x, 0.0)).length() <= 1e-12,
            "step {k}: Y {}",
            py.p
        );
        assert!((py.v - DVec2::new(v, 0.0)).length() <= 1e-12);
        assert!((py.a - DVec2::new(acc, 0.0)).length() <= 1e-12);
        // The yoke translates: R keeps its place on it.
        assert!((pr.p - py.p - DVec2::new(3.0, 0.0)).length() <= 1e-12);
        assert!((pr.v - py.v).length() <= 1e-12 && (pr.a - py.a).length() <= 1e-12);
        assert!((s.joints[a].p.y - 1.5 * th.sin()).abs() <= 1e-12);
    }
    // The centres: yoke–ground and pin block–yoke are slides (at infinity, primary).
    let c = Centres::new(m.system());
    let s = m.initial_state().unwrap();
    let body = |n: &str| c.bodies.iter().position(|b| b.name == n).unwrap();
    let pair = |a: usize, b: usize| {
        c.pairs
            .iter()
            .position(|p| p.a == a.min(b) && p.b == a.max(b))
            .unwrap()
    };
    let yoke_ground = pair(body("ground"), body("yoke"));
    assert!(matches!(c.pairs[yoke_ground].primary, Some(Primary::Slide(_))));
    assert!(matches!(c.centre(yoke_ground, &s), InstantCentre::Infinity(d) if d.x.abs() < 1e-12));
    assert!(
        !c.bodies.iter().any(|b| b.name == "guide block"),
        "the yoke is the guide's block"
    );
}

/// A slider-crank whose piston is a block [B, C]: B follows the textbook closed form
/// x = r cos θ + √(l² − (r sin θ − e)²) along the line (offset e), and C = B + (C₀ − B₀) always.
#[test]
fn a_piston_block_carries_its_crown_with_the_wrist_pin() {
    let (r, l, e) = (1.0, 3.5, 0.4);
    let th0: f64 = 0.7;
    let xb = r * th0.cos() + (l * l - (r * th0.sin() - e).powi(2)).sqrt();
    let crown = DVec2::new(xb + 0.3, e + 0.8);
    let text = json!({
        "joints": [
            {"id": "O", "x": 0, "y": 0, "ground": true},
            {"id": "A", "x": r * th0.cos(), "y": r * th0.sin()},
            {"id": "B", "x": xb, "y": e},
            {"id": "C", "x": crown.x, "y": crown.y}
        ],
        "links": [{"id": "crank", "joints": ["O", "A"]}, {"id": "rod", "joints": ["A", "B"]}, {"id": "piston", "joints": ["B", "C"]}],
        "sliders": [{"id": "s", "joint": "B", "on": "ground", "through": [0, e], "angle_deg": 0, "block": "piston"}],
        "drivers": [{"kind": "angle", "link": "crank", "about": "O", "omega": 2.0, "alpha": 0.0}],
    })
    .to_string();
    let m = Mechanism::from_json(&text).unwrap();
    assert_eq!(m.system().mobility(), 1);
    let (b, c) = (
        m.system().joint_index("B").unwrap(),
        m.system().joint_index("C").unwrap(),
    );
    for (k, s) in sweep(&m, 200, 0.02).iter().enumerate() {
        let th = th0 + 2.0 * 0.02 * k as f64;
        let x = r * th.cos() + (l * l - (r * th.sin() - e).powi(2)).sqrt();
        assert!((s.joints[b].p - DVec2::new(x, e)).length() <= 1e-12, "step {k}");
        assert!((s.joints[c].p - s.joints[b].p - (crown - DVec2::new(xb, e))).length() <= 1e-12);
        assert!((s.joints[c].v - s.joints[b].v).length() <= 1e-12);
    }
    // The loop form and a sketch written back keep the block.
    let loops = Mechanism::from_json(&serde_json::to_string(&m.to_loop_file()).unwrap()).unwrap();
    let back = loops.to_sketch().unwrap();
    assert_eq!(back.sliders[0].block.as_deref(), Some("piston"));
    let again = Mechanism::from_sketch(&back).unwrap();
    let c2 = again.system().joint_index("C").unwrap();
    for (p, q) in sweep(&m, 50, 0.02).iter().zip(&sweep(&again, 50, 0.02)) {
        assert!(
            (p.joints[c].p - q.joints[c2].p).length() <= 1e-12,
            "{} vs {}",
            p.joints[c].p,
            q.joints[c2].p
        );
    }
}

/// Bad prismatic pairs are refused with a message naming them.
#[test]
fn bad_blocks_are_refused_by_name() {
    let yoke = |slider: serde_json::Value, drivers: serde_json::Value| {
        json!({
            "joints": [{"id": "O", "x": 0, "y": 0, "ground": true}, {"id": "A", "x": 1, "y": 1}, {"id": "Y", "x": 1, "y": 0}, {"id": "R", "x": 3, "y": 0}],
            "links": [{"id": "crank", "joints": ["O", "A"]}, {"id": "yoke", "joints": ["Y", "R"]}],
            "sliders": [slider, {"id": "slot", "joint": "A", "on": "yoke", "through": "Y", "angle_deg": 90}],
            "drivers": drivers,
        })
        .to_string()
    };
    let crank = json!([{"kind": "angle", "link": "crank", "omega": 1}]);
    let guide = |block: &str, joint: &str| json!({"id": "guide", "joint": joint, "on": "ground", "through": "O", "angle_deg": 0, "block": block});
    for (text, want) in [
        (yoke(guide("nope", "Y"), crank.clone()), "`nope`"),
        (
            yoke(guide("crank", "Y"), crank.clone()),
            "is not a joint of its block `crank`",
        ),
        (
            yoke(
                guide("yoke", "Y"),
                json!([{"kind": "angle", "link": "yoke", "omega": 1}]),
            ),
            "keeps its carrier's angle",
        ),
        (
            yoke(
                json!({"id": "guide", "joint": "Y", "on": "yoke", "through": "R", "angle_deg": 0, "block": "yoke"}),
                crank.clone(),
            ),
            "is its carrier",
        ),
    ] {
        let e = Mechanism::from_json(&text).expect_err(&text).to_string();
        assert!(e.contains(want), "{text}\n→ {e}\n(wanted `{want}`)");
    }
}
