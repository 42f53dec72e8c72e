//! Property tests: random assemblable four-bars and slider-cranks close to 1e-12 × size, reproduce the
//! sketched pose, and agree with central finite differences to 1e-6 relative.
#![allow(clippy::unwrap_used)]

mod common;

use common::{assert_closes, check_rates_by_finite_differences};
use glam::DVec2;
use nbar_solver::{DriverSpec, Mechanism, Sketch, SketchJoint, SketchLink, SketchSlider};
use proptest::prelude::*;

fn j(id: &str, p: DVec2, ground: bool) -> SketchJoint {
    SketchJoint {
        id: id.into(),
        x: p.x,
        y: p.y,
        ground,
    }
}

fn l(id: &str, a: &str, b: &str) -> SketchLink {
    SketchLink {
        id: id.into(),
        joints: vec![a.into(), b.into()],
        ground: false,
        extensible: false,
    }
}

fn check_pose(m: &Mechanism, sketch: &Sketch) {
    let s = m.initial_state().unwrap();
    for (js, st) in sketch.joints.iter().zip(&s.joints) {
        let d = (DVec2::new(js.x, js.y) - st.p).length();
        assert!(d <= 1e-12 * m.system.size(), "joint {} off by {d:e}", js.id);
    }
    assert_closes(m, &s, 1e-12);
    check_rates_by_finite_differences(m, 0.0, &s, 1e-6);
}

proptest! {
    #![proptest_config(ProptestConfig { max_global_rejects: 1 << 20, ..ProptestConfig::default() })]

    #[test]
    fn random_four_bars(g in 1.0..10.0f64, a in 0.2..10.0f64, theta in 0.0..std::f64::consts::TAU,
                        bx in -10.0..10.0f64, by in -10.0..10.0f64, omega in -3.0..3.0f64) {
        // Any pose A, B is an assembly of the four-bar whose lengths it implies.
        let o4 = DVec2::new(g, 0.0);
        let pa = a * DVec2::new(theta.cos(), theta.sin());
        let pb = DVec2::new(bx, by);
        prop_assume!((pb - pa).length() > 0.2 && (pb - o4).length() > 0.2 && omega.abs() > 0.1);
        // Keep away from toggles (coupler and rocker in line), where finite differences lose accuracy.
        let sin_mu = (pb - pa).normalize().perp_dot((pb - o4).normalize());
        prop_assume!(sin_mu.abs() > 0.2);
        // Link ratios beyond 10:1 grow the higher derivatives until the finite differences, not the
        // solver, are the limit (checked against 60-digit differences on such a case).
        let lengths = [g, a, (pb - pa).length(), (pb - o4).length()];
        let (lo, hi) = lengths.iter().fold((f64::MAX, 0.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
        prop_assume!(hi < 10.0 * lo);
        let sketch = Sketch {
            form: None, name: None, description: None,
            joints: vec![j("O2", DVec2::ZERO, true), j("O4", o4, true), j("A", pa, false), j("B", pb, false)],
            links: vec![l("a", "O2", "A"), l("b", "A", "B"), l("c", "O4", "B")],
            sliders: vec![],
            drivers: vec![DriverSpec::angle("a", "O2", omega)],
        };
        let m = Mechanism::from_sketch(&sketch).unwrap();
        check_pose(&m, &sketch);
    }

    #[test]
    fn random_slider_cranks(a in 0.2..10.0f64, extra in 0.2..15.0f64, offset in -5.0..5.0f64, right in any::<bool>(),
                            theta in 0.0..std::f64::consts::TAU, dir in 0.0..std::f64::consts::PI) {
        // The slider line passes through P = offset·n̂ with direction û = e^{i·dir}; the rod is longer
        // than the distance of A from the line by at least 1/0.9, so the pose is away from a toggle.
        let u = DVec2::new(dir.cos(), dir.sin());
        let p = offset * u.perp();
        let pa = a * DVec2::new(theta.cos(), theta.sin());
        let dist = (pa - p).perp_dot(u);
        let b = dist.abs() / 0.9 + extra;
        let along = (pa - p).dot(u) + if right { 1.0 } else { -1.0 } * (b * b - dist * dist).sqrt();
        let pb = p + along * u;
        prop_assume!(p.length() > 1e-3);
        let sketch = Sketch {
            form: None, name: None, description: None,
            joints: vec![j("O2", DVec2::ZERO, true), j("P", p, true), j("A", pa, false), j("B", pb, false)],
            links: vec![l("crank", "O2", "A"), l("rod", "A", "B")],
            sliders: vec![SketchSlider { id: "s".into(), joint: "B".into(), on: "ground".into(), through: "P".into(),
                                         toward: None, angle_deg: Some(dir.to_degrees()) }],
            drivers: vec![DriverSpec::angle("crank", "O2", 1.0)],
        };
        let m = Mechanism::from_sketch(&sketch).unwrap();
        check_pose(&m, &sketch);
    }
}
