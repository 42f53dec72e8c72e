//! Multi-loop mechanisms through a full crank turn, assembly configurations, and the typed error of a
//! mechanism that cannot be solved loop by loop.
#![allow(clippy::unwrap_used)]

use crate::common;

use common::{assert_closes, check_rates_by_finite_differences, example, sweep};
use glam::DVec2;
use nbar_solver::{Configuration, Error, Mechanism, PlanError};

const N: usize = 360;
const DT: f64 = std::f64::consts::TAU / N as f64;

#[test]
fn watt_ii_full_turn_closes_and_agrees_with_finite_differences() {
    let m = example("watt2-sixbar.json");
    assert_eq!(m.plan().steps().len(), 2);
    for (k, s) in sweep(&m, N, DT).iter().enumerate() {
        assert_closes(&m, s, 1e-12);
        if k % 30 == 0 {
            check_rates_by_finite_differences(&m, k as f64 * DT, s, 1e-6);
        }
    }
}

#[test]
fn jansen_full_turn_closes_keeps_its_shape_and_agrees_with_finite_differences() {
    let m = example("jansen.json");
    assert_eq!(m.plan().steps().len(), 3);
    let states = sweep(&m, N, DT);
    let j = |s: &nbar_solver::State, name: &str| s.joints[m.system().joint_index(name).unwrap()].p;
    // The holy numbers, checked as distances between the solved joints.
    let bars = [
        ("B", "C", 41.5),
        ("B", "E", 40.1),
        ("C", "E", 55.8),
        ("B", "F", 39.3),
        ("E", "G", 39.4),
        ("F", "G", 36.7),
        ("G", "H", 65.7),
        ("F", "H", 49.0),
        ("A", "C", 50.0),
        ("A", "F", 61.9),
        ("O", "A", 15.0),
    ];
    for (k, s) in states.iter().enumerate() {
        assert_closes(&m, s, 1e-12);
        for (a, b, len) in bars {
            let d = (j(s, a) - j(s, b)).length();
            assert!((d - len).abs() < 1e-11, "step {k}: |{a}{b}| = {d}, not {len}");
        }
        if k % 30 == 0 {
            check_rates_by_finite_differences(&m, k as f64 * DT, s, 1e-6);
        }
    }
    // Independently: place each joint by intersecting two circles (the dyad construction), taking the
    // intersection nearest the previous step's joint.
    let circles = |p: DVec2, r1: f64, q: DVec2, r2: f64, near: DVec2| -> DVec2 {
        let d = q - p;
        let dl = d.length();
        let x = (dl * dl + r1 * r1 - r2 * r2) / (2.0 * dl);
        let h = (r1 * r1 - x * x).sqrt();
        let e = d / dl;
        let s1 = p + e * x + e.perp() * h;
        let s2 = p + e * x - e.perp() * h;
        if (s1 - near).length() < (s2 - near).length() {
            s1
        } else {
            s2
        }
    };
    let mut prev = states[0].clone();
    for (k, s) in states.iter().enumerate() {
        let th = k as f64 * DT;
        let o = DVec2::ZERO;
        let b = DVec2::new(-38.0, -7.8);
        let a = o + 15.0 * DVec2::new(th.cos(), th.sin());
        let c = circles(a, 50.0, b, 41.5, j(&prev, "C"));
        let f = circles(a, 61.9, b, 39.3, j(&prev, "F"));
        let e = circles(b, 40.1, c, 55.8, j(&prev, "E"));
        let g = circles(e, 39.4, f, 36.7, j(&prev, "G"));
        let h = circles(g, 65.7, f, 49.0, j(&prev, "H"));
        for (name, p) in [("C", c), ("F", f), ("E", e), ("G", g), ("H", h)] {
            assert!(
                (j(s, name) - p).length() < 1e-11,
                "step {k} joint {name}: {} vs {p}",
                j(s, name)
            );
        }
        prev = s.clone();
    }
}

#[test]
fn four_bar_has_two_configurations_open_and_crossed() {
    let m = Mechanism::default_four_bar();
    let input = m.initial_input();
    let configs = m.configurations(&input).unwrap();
    assert_eq!(configs.len(), 2);
    let open = m.initial_state().unwrap();
    let other = configs.iter().find(|c| **c != open.configuration).unwrap();
    let crossed = m.solve_configuration(&input, other).unwrap();
    // The crossed assembly mirrors B in the line A–O4: A = (2, 0), O4 = (6, 0), so B' = (x_B, −y_B).
    let b = open.joints[3].p;
    let b2 = crossed.joints[3].p;
    assert!((b2 - DVec2::new(b.x, -b.y)).length() < 1e-13, "{b} vs {b2}");
    assert_closes(&m, &crossed, 1e-12);
    // Continuing each configuration through a turn keeps it: the sign of (O4 − A) × (B − A) is constant.
    for config in &configs {
        let mut s = m.solve_configuration(&input, config).unwrap();
        let sign0 = (s.joints[1].p - s.joints[2].p)
            .perp_dot(s.joints[3].p - s.joints[2].p)
            .signum();
        for k in 1..N {
            m.plan()
                .solve(
                    &m.input_at(k as f64 * DT),
                    nbar_solver::Branching::Nearest,
                    &mut s,
                )
                .unwrap();
            let sign = (s.joints[1].p - s.joints[2].p)
                .perp_dot(s.joints[3].p - s.joints[2].p)
                .signum();
            assert_eq!(sign, sign0, "branch flipped at step {k}");
            assert_eq!(&s.configuration, config);
        }
    }
}

#[test]
fn jansen_lists_all_eight_assemblies_and_each_closes() {
    let m = example("jansen.json");
    let input = m.initial_input();
    let configs = m.configurations(&input).unwrap();
    assert_eq!(configs.len(), 8);
    for c in &configs {
        let s = m.solve_configuration(&input, c).unwrap();
        assert_closes(&m, &s, 1e-12);
    }
    assert!(configs.contains(&m.initial_state().unwrap().configuration));
    // A configuration of the wrong size is a typed error.
    assert!(m.solve_configuration(&input, &Configuration(vec![0])).is_err());
}

#[test]
fn an_under_and_over_constrained_mechanism_is_reported_unsolvable() {
    let text = std::fs::read_to_string(format!(
        "{}/../../tests/data/unsolvable.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let err = Mechanism::from_json(&text).unwrap_err();
    let Error::Plan(PlanError::NotSequential(stuck)) = &err else {
        panic!("expected NotSequential, got {err}");
    };
    assert_eq!(stuck.len(), 1);
    let msg = err.to_string();
    assert!(msg.contains("under-constrained"), "{msg}");
    assert!(msg.contains("has 3 unknowns: θ(b), θ(c), θ(d)"), "{msg}");
}

#[test]
fn a_toggle_is_a_typed_error_not_a_nan() {
    // A triple-rocker four-bar driven past its limit: ground 4, crank 3, coupler 2, rocker 2.
    // At θ₂ = 180° the distance A–O4 = 7 > 2 + 2, so the loop cannot close.
    let m = Mechanism::from_json(
        r#"{"joints":[{"id":"O2","x":0,"y":0,"ground":true},{"id":"O4","x":4,"y":0,"ground":true},
             {"id":"A","x":3,"y":0},{"id":"B","x":3.5,"y":1.9364916731037085}],
            "links":[{"id":"a","joints":["O2","A"]},{"id":"b","joints":["A","B"]},{"id":"c","joints":["O4","B"]}],
            "drivers":[{"kind":"angle","link":"a","about":"O2","omega":1}]}"#,
    )
    .unwrap();
    let mut s = m.initial_state().unwrap();
    let err = m
        .plan()
        .solve(
            &m.input_at(std::f64::consts::PI),
            nbar_solver::Branching::Nearest,
            &mut s,
        )
        .unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("loop 1 cannot close"), "{msg}");
    // The gap is |A O4| − (b + c) = 7 − 4 = 3.
    let nbar_solver::SolveError::CannotClose { gap, .. } = err else {
        panic!()
    };
    assert!((gap - 3.0).abs() < 1e-12, "{gap}");
}
