//! Mechanisms whose loops close only together: a Stephenson III six-bar driven from the crank of its
//! five-link loop, and a ten-bar with a class-III triad between two closed-form loops.
#![allow(clippy::unwrap_used)]

use crate::common;

use common::{assert_closes, check_rates_by_finite_differences, example, sweep};
use nbar_solver::plan::PositionCase;
use nbar_solver::{Branching, DriverValue, Mechanism, SolveError};

const N: usize = 360;
const DT: f64 = std::f64::consts::TAU / N as f64;

#[test]
fn stephenson_iii_full_turn_closes_to_1e_12_and_agrees_with_finite_differences() {
    let m = example("stephenson3-sixbar.json");
    let cases: Vec<PositionCase> = m.plan().steps().iter().map(|s| s.case).collect();
    assert_eq!(cases, [PositionCase::LoopBlock]);
    assert_eq!(m.plan().steps()[0].block_loops.len(), 2);
    for (k, s) in sweep(&m, N, DT).iter().enumerate() {
        let [p, v, a] = m.plan().residuals(m.system(), s);
        assert!(
            p <= 1e-12 && v <= 1e-12 && a <= 1e-12,
            "step {k}: {p:e} {v:e} {a:e}"
        );
        if k % 20 == 0 {
            check_rates_by_finite_differences(&m, k as f64 * DT, s, 1e-6);
        }
    }
}

#[test]
fn stephenson_iii_matches_the_same_linkage_driven_sequentially() {
    // Driven from L2 the same linkage is two four-bar loops solved in closed form. Feed it the block
    // solution's θ₂, ω₂, α₂ and take the configuration nearest the block's pose: every joint must
    // move identically. L2 only rocks while L6 turns, so at L2's dead points (ω₂ = 0) the L2-driven
    // linkage is at a toggle, where its closed form is ill-conditioned (a position there moves as
    // the square root of a change of θ₂, so 1e-16 of rounding shows as 1e-8); poses are compared
    // where |ω₂| is at least a tenth of its largest value, away from those points.
    let block = example("stephenson3-sixbar.json");
    let text = std::fs::read_to_string(format!(
        "{}/../../assets/examples/stephenson3-sixbar.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
    .replace(
        r#""link": "L6",
      "about": "O6""#,
        r#""link": "L2",
      "about": "O2""#,
    );
    let seq = Mechanism::from_json(&text).unwrap();
    assert!(
        seq.plan()
            .steps()
            .iter()
            .all(|s| s.case != PositionCase::LoopBlock),
        "driven from L2 it is sequential"
    );
    let l2 = block.system().vector_index("L2").unwrap();
    let states = sweep(&block, N, DT);
    let w_max = states
        .iter()
        .map(|s| s.vectors[l2].omega.abs())
        .fold(0.0, f64::max);
    let mut worst = [0.0f64; 3];
    let mut compared_rates = 0;
    for s in &states {
        let v = s.vectors[l2];
        let input = [DriverValue {
            value: v.theta,
            rate: v.omega,
            accel: v.alpha,
        }];
        let pose_distance = |x: &nbar_solver::State| {
            x.joints
                .iter()
                .zip(&s.joints)
                .map(|(a, b)| (a.p - b.p).length())
                .fold(0.0, f64::max)
        };
        let candidates = seq.configurations(&input).unwrap();
        let best = candidates
            .iter()
            .filter_map(|c| {
                let mut st = seq.plan().seed_state(seq.system());
                st.configuration = c.clone();
                seq.plan()
                    .solve_position(&input, Branching::Keep, &mut st)
                    .ok()
                    .map(|()| st)
            })
            .min_by(|a, b| pose_distance(a).total_cmp(&pose_distance(b)))
            .unwrap();
        if v.omega.abs() >= 0.1 * w_max {
            worst[0] = worst[0].max(pose_distance(&best));
            let full = seq.solve_configuration(&input, &best.configuration).unwrap();
            for (a, b) in s.joints.iter().zip(&full.joints) {
                worst[1] = worst[1].max((a.v - b.v).length());
                worst[2] = worst[2].max((a.a - b.a).length());
            }
            compared_rates += 1;
        }
    }
    eprintln!(
        "worst differences: position {:e}, velocity {:e}, acceleration {:e} ({compared_rates} poses)",
        worst[0], worst[1], worst[2]
    );
    assert!(compared_rates > N / 4);
    // Even there the L2-driven closed form amplifies rounding by ~max|ω₂|/|ω₂| per derivative (up to
    // 10² at the edge of the compared range): 1e-12, 1e-10 and 1e-8 leave that margin.
    assert!(
        worst[0] < 1e-12 && worst[1] < 1e-10 && worst[2] < 1e-8,
        "{worst:?}"
    );
}

#[test]
fn triad_ten_bar_keeps_closed_forms_before_and_after_the_block() {
    let m = example("triad-tenbar.json");
    let cases: Vec<PositionCase> = m.plan().steps().iter().map(|s| s.case).collect();
    assert_eq!(
        cases,
        [PositionCase::Case4, PositionCase::LoopBlock, PositionCase::Case4]
    );
    for (k, s) in sweep(&m, N, DT).iter().enumerate() {
        assert_closes(&m, s, 1e-12);
        if k % 30 == 0 {
            check_rates_by_finite_differences(&m, k as f64 * DT, s, 1e-6);
        }
    }
}

/// A triad linkage that reaches a limit near 251.6° of its crank.
const LIMITED: &str = r#"{"joints":[{"id":"P","x":0,"y":0,"ground":true},{"id":"X","x":4,"y":0,"ground":true},
    {"id":"a","x":0.5,"y":2},{"id":"b","x":2,"y":1.5},{"id":"d","x":1.5,"y":3.5},{"id":"e","x":3.5,"y":2.5},{"id":"f","x":4.5,"y":1.5}],
   "links":[{"id":"T1","joints":["P","a","b"]},{"id":"T2","joints":["d","e","f"]},{"id":"b1","joints":["a","d"]},
            {"id":"b2","joints":["b","e"]},{"id":"crank","joints":["X","f"]}],
   "drivers":[{"kind":"angle","link":"crank","about":"X","omega":1}]}"#;

#[test]
fn newton_failure_is_a_clear_bounded_error() {
    let m = Mechanism::from_json(LIMITED).unwrap();
    let mut s = m.initial_state().unwrap();
    // Far beyond the limit the block cannot close: a typed error after a bounded number of iterations.
    let input = [DriverValue {
        value: 300f64.to_radians(),
        rate: 1.0,
        accel: 0.0,
    }];
    let err = m.plan().solve(&input, Branching::Nearest, &mut s).unwrap_err();
    match &err {
        SolveError::NoConvergence {
            loop_names,
            iterations,
            residual,
        } => {
            assert_eq!(loop_names, "1, 2");
            assert!(*iterations <= nbar_solver::plan::MAX_ITERATIONS);
            assert!(residual.is_finite() && *residual > 1e-6, "{residual}");
        }
        SolveError::Singular { .. } => {}
        other => panic!("unexpected {other}"),
    }
    assert!(err.to_string().contains("1, 2"), "{err}");
    // A run stops there as at any limit, with the limit located.
    let options = nbar_solver::SimulationOptions {
        schedule: nbar_solver::Schedule::Time { dt: DT, steps: N },
        ..Default::default()
    };
    let mut sim = nbar_solver::Simulation::new(&m, options).unwrap();
    while sim.advance().unwrap() {}
    let Some(nbar_solver::Event::Limit { value, .. }) = sim.events().first() else {
        panic!("{:?}", sim.events())
    };
    // The fold at 114.7286°: the natural-coordinate solver of the differential tests stops there too
    // (the 251.6° found before the factorisation was fixed was a false limit).
    assert!(
        (value.to_degrees() - 114.7286).abs() < 0.001,
        "{}",
        value.to_degrees()
    );
}

#[test]
fn other_assemblies_of_a_block_are_found_from_seeds() {
    let m = example("stephenson3-sixbar.json");
    let input = m.initial_input();
    let found = m.plan().assemblies(m.system(), &input, 64);
    assert!(found.len() >= 2, "found {}", found.len());
    let first = m.initial_state().unwrap();
    assert!(
        found[0]
            .joints
            .iter()
            .zip(&first.joints)
            .all(|(a, b)| (a.p - b.p).length() < 1e-9)
    );
    for s in &found {
        let [p, _, _] = m.plan().residuals(m.system(), s);
        assert!(p < 1e-12, "{p:e}");
        // Every assembly keeps the link lengths: |A − B| of the plate is that of the sketch.
        let (a, b) = (
            m.system().joint_index("A").unwrap(),
            m.system().joint_index("B").unwrap(),
        );
        let d0 = (first.joints[a].p - first.joints[b].p).length();
        assert!(((s.joints[a].p - s.joints[b].p).length() - d0).abs() < 1e-12);
    }
}

/// The assemblies of a mechanism with a block are listed whole (positions and rates, every loop
/// closed) with the sketch's first, and a run started in any of them starts there and goes on in
/// it: its second step is nearer its own first pose than any other assembly's.
#[test]
fn a_run_starts_in_any_assembly_of_a_block() {
    use nbar_solver::{Schedule, Simulation, SimulationOptions};
    for file in ["stephenson3-sixbar.json", "triad-tenbar.json"] {
        let m = example(file);
        let input = m.initial_input();
        let all = m.assemblies_at(&input, 64).unwrap();
        assert!(all.len() >= 2, "{file}: {} assemblies", all.len());
        let first = m.initial_state().unwrap();
        let distance = |a: &nbar_solver::State, b: &nbar_solver::State| {
            a.joints
                .iter()
                .zip(&b.joints)
                .map(|(p, q)| (p.p - q.p).length())
                .fold(0.0, f64::max)
        };
        assert!(
            distance(&all[0], &first) < 1e-9,
            "{file}: the sketch's assembly first"
        );
        for (n, pose) in all.iter().enumerate() {
            let [p, v, a] = m.plan().residuals(m.system(), pose);
            assert!(
                p < 1e-12 && v < 1e-9 && a < 1e-9,
                "{file} #{n}: {p:e} {v:e} {a:e}"
            );
            let options = SimulationOptions {
                schedule: Schedule::Time { dt: 1e-3, steps: 3 },
                start: Some(pose.clone()),
                ..Default::default()
            };
            let mut sim = Simulation::new(&m, options).unwrap();
            assert!(
                distance(sim.state(), pose) < 1e-9 * m.system().size(),
                "{file} #{n}: starts there"
            );
            assert!(sim.advance().unwrap());
            let next = sim.state();
            let own = distance(next, pose);
            for (k, other) in all.iter().enumerate().filter(|(k, _)| *k != n) {
                assert!(
                    own < distance(next, other),
                    "{file} #{n}: after a step it is nearer #{n} than #{k}"
                );
            }
        }
        // A state of another mechanism is refused, not used.
        let other = example("fourbar-crank-rocker.json").initial_state().unwrap();
        let options = SimulationOptions {
            start: Some(other),
            ..Default::default()
        };
        assert!(matches!(
            Simulation::new(&m, options),
            Err(SolveError::ForeignState)
        ));
    }
}

/// Past a fold, where the loops cannot close, a block's Newton solve gives up at the first
/// iteration that no step (down to a millionth of Newton's) can improve — not after all 60
/// iterations, each halving its step twenty times — and a run still stops at the limit, on the pose
/// just before it, which solves.
#[test]
fn newton_past_a_fold_gives_up_at_once() {
    // The shipped Stephenson III with its joints moved so that its crank meets a limit.
    let path = format!(
        "{}/../../assets/examples/stephenson3-sixbar.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let moved = [
        ("O2", -0.7714, -1.8563),
        ("O4", 1.9412, -2.4165),
        ("O6", -4.0158, 8.431),
        ("A", -1.5987, -1.7602),
        ("B", 6.9212, 2.6969),
        ("C", 5.963, 3.586),
        ("D", -3.7096, 8.0976),
    ];
    for j in v["joints"].as_array_mut().unwrap() {
        let &(_, x, y) = moved.iter().find(|(id, _, _)| j["id"] == *id).unwrap();
        (j["x"], j["y"]) = (x.into(), y.into());
    }
    let m = Mechanism::from_json(&v.to_string()).unwrap();
    let options = nbar_solver::SimulationOptions {
        schedule: nbar_solver::Schedule::Time { dt: DT, steps: N },
        ..Default::default()
    };
    let mut sim = nbar_solver::Simulation::new(&m, options).unwrap();
    while sim.advance().unwrap() {}
    let Some(&nbar_solver::Event::Limit { value, .. }) = sim.events().first() else {
        panic!("no limit: {:?}", sim.events());
    };
    let last = sim.input()[0];
    assert!(value > last.value, "the crank turns forward to its limit");
    // From the last pose, at a hundredth of a step to three steps past the limit: a third of the
    // iterations at most (7 to 10 here; before, all 60).
    for f in [0.01, 0.1, 0.5, 1.0, 3.0] {
        let mut state = sim.state().clone();
        let beyond = DriverValue {
            value: value + f * DT,
            ..last
        };
        match m.plan().solve(&[beyond], Branching::Nearest, &mut state) {
            Err(SolveError::NoConvergence { iterations, .. }) => {
                assert!(
                    iterations <= nbar_solver::plan::MAX_ITERATIONS / 3,
                    "{f}: {iterations} iterations"
                )
            }
            other => panic!("{f} of a step past the fold: {other:?}"),
        }
    }
    let mut state = sim.state().clone();
    assert!(m.plan().solve(&[last], Branching::Keep, &mut state).is_ok());
}
