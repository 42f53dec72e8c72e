//! Property tests: random assemblable four-bars and slider-cranks close to 1e-12 × size, reproduce the
//! sketched pose, and agree with central finite differences to 1e-6 relative.
#![allow(clippy::unwrap_used)]

use crate::common;

use common::assert_closes;
use glam::DVec2;
use nbar_solver::{
    DriverSpec, Mechanism, Sketch, format::SketchJoint, format::SketchLink, format::SketchSlider,
};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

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
        assert!(d <= 1e-12 * m.system().size(), "joint {} off by {d:e}", js.id);
    }
    assert_closes(m, &s, 1e-12);
    // Random poses include violent ones (a link turning 16 times faster than the crank): check the
    // accelerations against differences of the velocities there, which stay accurate.
    common::check_rates_by_finite_differences_of_velocities(m, 0.0, &s, 1e-6);
}

proptest! {
    #![proptest_config(ProptestConfig { max_global_rejects: 1 << 20, rng_seed: RngSeed::Fixed(0x6e62_6172), ..ProptestConfig::default() })]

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
        prop_assume!(ratio_ok(&[g, a, (pb - pa).length(), (pb - o4).length()]));
        let sketch = Sketch {
            form: None, name: None, description: None,
            joints: vec![j("O2", DVec2::ZERO, true), j("O4", o4, true), j("A", pa, false), j("B", pb, false)],
            links: vec![l("a", "O2", "A"), l("b", "A", "B"), l("c", "O4", "B")],
            sliders: vec![], points: vec![], ends: vec![], dynamics: None, tolerances: None, shapes: None,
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
            sliders: vec![SketchSlider { id: "s".into(), joint: "B".into(), on: "ground".into(), through: "P".into(), block: None,
                                         toward: None, angle_deg: Some(dir.to_degrees()) }],
            points: vec![], ends: vec![], dynamics: None, tolerances: None, shapes: None,
            drivers: vec![DriverSpec::angle("crank", "O2", 1.0)],
        };
        let m = Mechanism::from_sketch(&sketch).unwrap();
        check_pose(&m, &sketch);
    }
}

fn pt(x: f64, y: f64) -> DVec2 {
    DVec2::new(x, y)
}

/// |sin| of the angle at `at` between the links to `p` and `q`: far from 0 means far from a toggle.
fn sin_at(at: DVec2, p: DVec2, q: DVec2) -> f64 {
    (p - at).normalize().perp_dot((q - at).normalize()).abs()
}

/// Link ratios up to 5:1. Beyond, random poses come close enough to singular ones (in complex time)
/// that finite differences in doubles, not the solver, lose the 1e-6: on such a case (ratio 9.6, a
/// 1.7 rocker with a 16.5 coupler) nbar's α agreed with 60-digit differences to 1e-12 while the
/// double-precision differences were off by 1e-6.
fn ratio_ok(lengths: &[f64]) -> bool {
    let (lo, hi) = lengths
        .iter()
        .fold((f64::MAX, 0.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
    hi < 5.0 * lo
}

proptest! {
    #![proptest_config(ProptestConfig { max_global_rejects: 1 << 20, rng_seed: RngSeed::Fixed(0x6e62_6172), ..ProptestConfig::default() })]

    /// Random Watt II six-bars in any assembled pose.
    #[test]
    fn random_watt_six_bars(c in proptest::collection::vec(-10.0..10.0f64, 14)) {
        let (o2, o4, o6) = (pt(c[0], c[1]), pt(c[2], c[3]), pt(c[4], c[5]));
        let (a, b, cc, d) = (pt(c[6], c[7]), pt(c[8], c[9]), pt(c[10], c[11]), pt(c[12], c[13]));
        let lengths = [(a - o2).length(), (b - a).length(), (b - o4).length(), (cc - o4).length(), (cc - b).length(),
                       (d - cc).length(), (d - o6).length(), (o4 - o2).length(), (o6 - o4).length()];
        prop_assume!(ratio_ok(&lengths) && lengths.iter().all(|&l| l > 0.5));
        prop_assume!(sin_at(b, a, o4) > 0.2 && sin_at(d, cc, o6) > 0.2 && sin_at(o4, b, cc) > 0.2);
        let sketch = Sketch {
            form: None, name: None, description: None,
            joints: vec![j("O2", o2, true), j("O4", o4, true), j("O6", o6, true), j("A", a, false), j("B", b, false), j("C", cc, false), j("D", d, false)],
            links: vec![l("L2", "O2", "A"), l("L3", "A", "B"),
                        SketchLink { id: "L4".into(), joints: vec!["O4".into(), "B".into(), "C".into()], ground: false, extensible: false },
                        l("L5", "C", "D"), l("L6", "O6", "D")],
            sliders: vec![], points: vec![], ends: vec![], dynamics: None, tolerances: None, shapes: None,
            drivers: vec![DriverSpec::angle("L2", "O2", 1.0)],
        };
        let m = Mechanism::from_sketch(&sketch).unwrap();
        check_pose(&m, &sketch);
    }

    /// A four-bar with a chain of dyads hung from its joints, each to a new ground pivot.
    #[test]
    fn random_dyad_chains(c in proptest::collection::vec(-10.0..10.0f64, 8), dyads in proptest::collection::vec((0usize..100, -10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64), 1..5)) {
        let (o2, o4, a, b) = (pt(c[0], c[1]), pt(c[2], c[3]), pt(c[4], c[5]), pt(c[6], c[7]));
        let mut lengths = vec![(a - o2).length(), (b - a).length(), (b - o4).length(), (o4 - o2).length()];
        prop_assume!(sin_at(b, a, o4) > 0.2);
        let mut joints = vec![j("O2", o2, true), j("O4", o4, true), j("A", a, false), j("B", b, false)];
        let mut links = vec![l("a", "O2", "A"), l("b", "A", "B"), l("c", "O4", "B")];
        let mut moving = vec![("A".to_string(), a), ("B".to_string(), b)];
        for (k, (pick, nx, ny, gx, gy)) in dyads.iter().enumerate() {
            let (pname, p) = moving[pick % moving.len()].clone();
            let (n, g) = (pt(*nx, *ny), pt(*gx, *gy));
            prop_assume!(sin_at(n, p, g) > 0.2);
            lengths.push((n - p).length());
            lengths.push((g - n).length());
            let (nn, gn) = (format!("N{k}"), format!("G{k}"));
            joints.push(j(&nn, n, false));
            joints.push(j(&gn, g, true));
            links.push(l(&format!("d{k}"), &pname, &nn));
            links.push(l(&format!("e{k}"), &gn, &nn));
            moving.push((nn, n));
        }
        prop_assume!(ratio_ok(&lengths) && lengths.iter().all(|&x| x > 0.5));
        let sketch = Sketch { form: None, name: None, description: None, joints, links, sliders: vec![], points: vec![], ends: vec![], dynamics: None, tolerances: None, shapes: None, drivers: vec![DriverSpec::angle("a", "O2", 1.0)] };
        let m = Mechanism::from_sketch(&sketch).unwrap();
        prop_assert_eq!(m.plan().steps().len(), 1 + dyads.len());
        check_pose(&m, &sketch);
    }

    /// Inversion keeps the new ground still and relative motion unchanged; the loop form keeps every
    /// value; a start the linkage cannot reach is a typed error, never a panic or a non-finite number.
    #[test]
    fn random_four_bars_invert_convert_and_fail_cleanly(c in proptest::collection::vec(-10.0..10.0f64, 6), theta0 in -720.0..720.0f64) {
        let (o4, a, b) = (pt(c[0], c[1]), pt(c[2], c[3]), pt(c[4], c[5]));
        let lengths = [a.length(), (b - a).length(), (b - o4).length(), o4.length()];
        prop_assume!(ratio_ok(&lengths) && lengths.iter().all(|&x| x > 0.5) && sin_at(b, a, o4) > 0.2);
        let sketch = Sketch {
            form: None, name: None, description: None,
            joints: vec![j("O2", DVec2::ZERO, true), j("O4", o4, true), j("A", a, false), j("B", b, false)],
            links: vec![l("a", "O2", "A"), l("b", "A", "B"), l("c", "O4", "B")],
            sliders: vec![], points: vec![], ends: vec![], dynamics: None, tolerances: None, shapes: None,
            drivers: vec![DriverSpec::angle("a", "O2", 1.0)],
        };
        let m = Mechanism::from_sketch(&sketch).unwrap();
        let s = m.initial_state().unwrap();
        let size = m.system().size();
        for g in m.system().inversions() {
            let inv = nbar_solver::Inversion::of(m.system(), &g, &s).invert(&s);
            let w = s.vectors[g.reference.unwrap()].omega;
            for &jj in &g.joints {
                prop_assert!(inv.joints[jj].v.length() <= 1e-12 * size * (1.0 + w.abs()));
                prop_assert!(inv.joints[jj].a.length() <= 1e-11 * size * (1.0 + w * w));
            }
            for (x, y) in s.vectors.iter().zip(&inv.vectors) {
                prop_assert!((y.omega - (x.omega - w)).abs() <= 1e-12 * (1.0 + w.abs()));
            }
        }
        let text = nbar_solver::MechanismFile::Loops(m.to_loop_file()).to_json();
        let back = Mechanism::from_json(&text).unwrap();
        let s2 = back.initial_state().unwrap();
        for (x, y) in s.joints.iter().zip(&s2.joints) {
            prop_assert!((x.p - y.p).length() <= 1e-9 * size && (x.a - y.a).length() <= 1e-8 * size);
        }
        let mut moved = sketch.clone();
        moved.drivers[0].law_mut().initial = Some(theta0);
        let m2 = Mechanism::from_sketch(&moved).unwrap();
        match m2.initial_state() {
            Ok(st) => {
                prop_assert!(st.vectors.iter().all(|v| v.theta.is_finite() && v.omega.is_finite() && v.alpha.is_finite()));
                prop_assert!(st.joints.iter().all(|x| x.p.is_finite() && x.v.is_finite() && x.a.is_finite()));
            }
            Err(e) => prop_assert!(matches!(e, nbar_solver::SolveError::CannotClose { .. } | nbar_solver::SolveError::Singular { .. }), "{e}"),
        }
    }
}

/// The sketch-form examples, by file name.
fn example_sketches() -> Vec<(&'static str, Sketch)> {
    let files: [(&str, &str); 10] = [
        (
            "crank-cylinder",
            include_str!("../../../../assets/examples/crank-cylinder.json"),
        ),
        (
            "elliptical-trammel",
            include_str!("../../../../assets/examples/elliptical-trammel.json"),
        ),
        (
            "fourbar-crank-rocker",
            include_str!("../../../../assets/examples/fourbar-crank-rocker.json"),
        ),
        ("jansen", include_str!("../../../../assets/examples/jansen.json")),
        (
            "quick-return",
            include_str!("../../../../assets/examples/quick-return.json"),
        ),
        (
            "slider-crank",
            include_str!("../../../../assets/examples/slider-crank.json"),
        ),
        (
            "stephenson3-sixbar",
            include_str!("../../../../assets/examples/stephenson3-sixbar.json"),
        ),
        (
            "triad-tenbar",
            include_str!("../../../../assets/examples/triad-tenbar.json"),
        ),
        (
            "triple-rocker",
            include_str!("../../../../assets/examples/triple-rocker.json"),
        ),
        (
            "watt2-sixbar",
            include_str!("../../../../assets/examples/watt2-sixbar.json"),
        ),
    ];
    files
        .into_iter()
        .map(
            |(name, text)| match nbar_solver::MechanismFile::from_json(text).unwrap() {
                nbar_solver::MechanismFile::Sketch(s) => (name, s),
                nbar_solver::MechanismFile::Loops(_) => panic!("{name} is not a sketch"),
            },
        )
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 96,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x5eed_0f14),
        ..ProptestConfig::default()
    })]

    /// A plan refitted to a sketch whose joints moved (and whose driver's rate changed) is the plan
    /// made afresh: both build or both refuse with the same error, and the states they solve —
    /// at the start and along 40 steps of a simulation — are identical to the last bit. Every
    /// sketch-form example, moves from a hundredth of its size to a third of it.
    #[test]
    fn a_refitted_plan_solves_as_a_new_one(
        pick in 0usize..10,
        moves in proptest::collection::vec((any::<usize>(), -1.0..1.0f64, -1.0..1.0f64), 1..4),
        scale in prop_oneof![Just(0.01), Just(0.05), Just(0.33)],
        rate in prop_oneof![Just(None), (0.2..3.0f64).prop_map(Some)],
    ) {
        let (name, sketch) = example_sketches().swap_remove(pick);
        let m = Mechanism::from_sketch(&sketch).unwrap();
        let size = m.system().size();
        let mut moved = sketch.clone();
        for (j, dx, dy) in &moves {
            let n = moved.joints.len();
            let joint = &mut moved.joints[j % n];
            joint.x += dx * scale * size;
            joint.y += dy * scale * size;
        }
        if let (Some(w), Some(d)) = (rate, moved.drivers.first_mut()) {
            let law = d.law_mut();
            law.rate = law.rate.map(|_| w);
        }
        let fresh = Mechanism::from_sketch(&moved);
        let refitted = m.rebuilt(&moved);
        match (&fresh, &refitted) {
            (Err(a), Err(b)) => prop_assert_eq!(a.to_string(), b.to_string(), "{}", name),
            (Ok(a), Ok((b, kept))) => {
                prop_assert!(*kept, "{}: joints moved, the plan was planned again", name);
                prop_assert_eq!(a.initial_state(), b.initial_state(), "{}", name);
                let options = || nbar_solver::SimulationOptions {
                    schedule: nbar_solver::Schedule::Time { dt: 0.05, steps: 40 },
                    ..Default::default()
                };
                if let (Ok(mut sa), Ok(mut sb)) = (
                    nbar_solver::Simulation::new(a, options()),
                    nbar_solver::Simulation::new(b, options()),
                ) {
                    loop {
                        let (ra, rb) = (sa.advance(), sb.advance());
                        prop_assert_eq!(&ra, &rb, "{}", name);
                        prop_assert_eq!(sa.state(), sb.state(), "{}", name);
                        if !matches!(ra, Ok(true)) {
                            break;
                        }
                    }
                }
            }
            _ => prop_assert!(false, "{}: fresh {:?}, refitted {:?}", name, fresh.as_ref().err(), refitted.as_ref().err()),
        }
    }
}
