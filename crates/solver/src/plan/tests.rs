//! The plan's own tests.
use super::*;
use crate::Mechanism;

/// The state check is not a check that cannot fail: a solved state with one variable's value,
/// rate or acceleration moved by a part in 10⁶ is refused, naming the loop and the level — for
/// terms that only turn (the four-bar, Jansen's plates) and for terms that also slide (the
/// slider-crank's slider, the quick-return's sliding block).
/// `clone_from` gives a state equal to its source, into buffers of any size (a run recomputed
/// over the states of another mechanism's).
#[test]
fn clone_from_copies_into_buffers_of_any_size() {
    let four = crate::Mechanism::default_four_bar();
    let six =
        crate::Mechanism::from_json(include_str!("../../../../assets/examples/watt2-sixbar.json")).unwrap();
    let (a, b) = (four.initial_state().unwrap(), six.initial_state().unwrap());
    let mut into = a.clone();
    into.clone_from(&b);
    assert_eq!(into, b);
    into.clone_from(&a);
    assert_eq!(into, a);
}

#[test]
fn the_state_check_refuses_a_state_that_does_not_close() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/examples/");
    for name in ["fourbar-crank-rocker", "jansen", "slider-crank", "quick-return"] {
        let text = std::fs::read_to_string(format!("{root}{name}.json")).unwrap();
        let m = Mechanism::from_json(&text).unwrap();
        let plan = &m.plan;
        let mut good = m.initial_state().unwrap();
        plan.solve(&m.input_at(0.3), Branching::Nearest, &mut good)
            .unwrap();
        assert!(plan.verify(&good, true, RESIDUAL_TOL).is_ok(), "{name}");
        // Every unknown angle and length, at every level.
        let mut refused = 0;
        let angles = (0..m.system.angles.len())
            .filter(|&k| m.system.angles[k].kind == VarKind::Unknown)
            .map(|k| (true, k));
        let lengths = (0..m.system.lengths.len())
            .filter(|&k| m.system.lengths[k].kind == VarKind::Unknown)
            .map(|k| (false, k));
        for (angle, k) in angles.chain(lengths) {
            for level in ["position", "velocity", "acceleration"] {
                let mut bad = good.clone();
                let var = if angle {
                    &mut bad.angles[k + 1]
                } else {
                    &mut bad.lengths[k + 1]
                };
                let nudge = |x: &mut f64| *x += 1e-6 * x.abs().max(1.0);
                match level {
                    "position" => {
                        nudge(&mut var.value);
                        if angle {
                            var.unit = unit(var.value);
                        }
                    }
                    "velocity" => nudge(&mut var.rate),
                    _ => nudge(&mut var.accel),
                }
                match plan.verify(&bad, true, RESIDUAL_TOL) {
                    Err(SolveError::Residual {
                        loop_name,
                        level: found,
                        residual,
                        tolerance,
                    }) => {
                        assert_eq!(found, level, "{name}: variable {k} (angle {angle})");
                        assert!(residual > tolerance, "{name}");
                        assert!(plan.loop_names.contains(&loop_name), "{name}: {loop_name}");
                        refused += 1;
                    }
                    other => panic!("{name}: {level} of variable {k} (angle {angle}) moved: {other:?}"),
                }
            }
        }
        assert!(refused >= 3, "{name}: {refused}");
    }
}

/// A plan solves with the tolerances it was built with: a state check asking for exact zeros
/// refuses the Newton-solved Stephenson III that the default check passes, and a block given one
/// Newton iteration from the sketch does not converge, 0.3 rad of the driver away.
#[test]
fn a_plan_solves_with_its_options() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/examples/");
    let text = std::fs::read_to_string(format!("{root}stephenson3-sixbar.json")).unwrap();
    let m = Mechanism::from_json(&text).unwrap();
    // Away from the sketch, so that the block iterates and rounds.
    let mut input = m.initial_input();
    input[0].value += 0.3;
    let solve = |options: SolveOptions| {
        let plan = SolvePlan::with_options(&m.system, options).unwrap();
        assert_eq!(*plan.options(), options);
        let mut s = plan.seed_state(&m.system);
        plan.solve(&input, Branching::Nearest, &mut s)
    };
    assert!(solve(SolveOptions::default()).is_ok());
    let exact = SolveOptions {
        residual: 0.0,
        ..SolveOptions::default()
    };
    assert!(
        matches!(solve(exact), Err(SolveError::Residual { .. })),
        "{:?}",
        solve(exact)
    );
    let hasty = SolveOptions {
        block_iterations: 1,
        ..SolveOptions::default()
    };
    assert!(
        matches!(solve(hasty), Err(SolveError::NoConvergence { .. })),
        "{:?}",
        solve(hasty)
    );
}

/// `solve_vectors` gives the vectors `solve` gives, bit for bit, and leaves the joints as they
/// were; `write_joints` then gives the joints `solve` gives — over a turn of every example.
#[test]
fn vectors_alone_then_joints_on_demand() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/examples/");
    for entry in std::fs::read_dir(root).unwrap() {
        let path = entry.unwrap().path();
        let m = Mechanism::from_json(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let (mut full, mut lean) = (m.initial_state().unwrap(), m.initial_state().unwrap());
        let mut input = m.initial_input();
        let theta0 = input[0].value;
        for k in 1..=36 {
            input[0].value = theta0 + 0.01 * f64::from(k);
            let before = lean.joints.clone();
            let (a, b) = (
                m.plan.solve(&input, Branching::Nearest, &mut full),
                m.plan.solve_vectors(&input, Branching::Nearest, &mut lean),
            );
            if a.is_err() {
                assert!(b.is_err(), "{path:?}");
                break;
            }
            b.unwrap();
            assert_eq!(full.vectors, lean.vectors, "{path:?} step {k}");
            assert_eq!(
                lean.joints, before,
                "{path:?} step {k}: the joints are left as they were"
            );
            m.plan.write_joints(&mut lean);
            assert_eq!(full.joints, lean.joints, "{path:?} step {k}");
        }
    }
}
