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
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn random_four_bars(g in 1.0..10.0f64, a in 0.2..10.0f64, b in 0.2..10.0f64, c in 0.2..10.0f64,
                        theta in 0.0..std::f64::consts::TAU, up in any::<bool>(), omega in -3.0..3.0f64) {
        let o4 = DVec2::new(g, 0.0);
        let pa = a * DVec2::new(theta.cos(), theta.sin());
        let d = (o4 - pa).length();
        // Keep away from toggles, where finite differences lose their accuracy.
        prop_assume!(d > (b - c).abs() + 0.05 * (b + c) && d < 0.95 * (b + c));
        prop_assume!(omega.abs() > 0.1);
        let x = (d * d + b * b - c * c) / (2.0 * d);
        let h = (b * b - x * x).sqrt();
        let e = (o4 - pa) / d;
        let pb = pa + e * x + e.perp() * if up { h } else { -h };
        let sin_mu = (pb - pa).normalize().perp_dot((pb - o4).normalize());
        prop_assume!(sin_mu.abs() > 0.2);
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
    fn random_slider_cranks(a in 0.2..10.0f64, b in 0.2..20.0f64, offset in -5.0..5.0f64,
                            theta in 0.0..std::f64::consts::TAU, right in any::<bool>(), dir in 0.0..std::f64::consts::PI) {
        // The slider line passes through P = offset·n̂ with direction û = e^{i·dir}.
        let u = DVec2::new(dir.cos(), dir.sin());
        let p = offset * u.perp();
        let pa = a * DVec2::new(theta.cos(), theta.sin());
        let dist = (pa - p).perp_dot(u); // distance of A from the line
        prop_assume!(dist.abs() < 0.9 * b);
        let along = (pa - p).dot(u) + if right { 1.0 } else { -1.0 } * (b * b - dist * dist).sqrt();
        let pb = p + along * u;
        prop_assume!((pb - pa).length() > 0.1 && p.length() > 1e-3);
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
