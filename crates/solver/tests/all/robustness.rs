//! Behaviour at and near toggle positions, and a long soak run (ignored by default: run it with
//! `cargo test --release -p nbar-solver --test robustness -- --ignored`).
#![allow(clippy::unwrap_used)]

use crate::common;

use common::{assert_closes, example};
use nbar_solver::{Event, Mechanism, OnLimit, Schedule, Simulation, SimulationOptions};

fn triple_rocker() -> Mechanism {
    example("triple-rocker.json")
}

/// The triple-rocker's input limit, |A − O4| = b + c: 9 + 16 − 24 cos θ = 16.
fn limit() -> f64 {
    (3.0f64 / 8.0).acos()
}

fn sweep(m: &Mechanism, from: f64, to: f64, steps: usize) -> (Vec<f64>, Vec<Event>) {
    let options = SimulationOptions {
        schedule: Schedule::Sweep { from, to, steps },
        on_limit: OnLimit::Stop,
        configuration: None,
        ..Default::default()
    };
    let mut sim = Simulation::new(m, options).unwrap();
    let mut seen = vec![sim.input()[0].value];
    while sim.advance().unwrap() {
        let s = sim.state();
        assert!(
            s.vectors
                .iter()
                .all(|v| v.theta.is_finite() && v.omega.is_finite() && v.alpha.is_finite())
        );
        assert!(
            s.joints
                .iter()
                .all(|j| j.p.is_finite() && j.v.is_finite() && j.a.is_finite())
        );
        assert_closes(m, s, 1e-12);
        seen.push(sim.input()[0].value);
    }
    (seen, sim.events().to_vec())
}

#[test]
fn a_sweep_to_within_1e_9_rad_of_a_toggle_stays_finite_and_on_its_branch() {
    let m = triple_rocker();
    for gap in [1e-9, 1e-10] {
        let (seen, events) = sweep(&m, 0.0, limit() - gap, 200);
        assert_eq!(seen.len(), 201, "gap {gap}: {events:?}");
        assert!(events.is_empty(), "gap {gap}: {events:?}");
    }
}

#[test]
fn a_sweep_across_a_toggle_stops_within_1e_9_rad_of_it() {
    let m = triple_rocker();
    for steps in [7, 100, 1000] {
        let (seen, events) = sweep(&m, 0.0, limit() + 0.01, steps);
        let Some(Event::Limit { value, .. }) = events.first() else {
            panic!("{events:?}")
        };
        assert!(
            (value - limit()).abs() <= 1e-9,
            "{steps} steps: {value} vs {}",
            limit()
        );
        assert!(seen.iter().all(|&x| x <= limit()));
        assert!(!events.iter().any(|e| matches!(e, Event::ChangePoint { .. })));
    }
}

#[test]
fn the_output_dead_point_of_a_crank_rocker_is_exact_and_finite() {
    // Crank and coupler in line (extended): |O2 B| = 2 + 7 = 9 = |O4 B| with O4 = (6, 0), so
    // B = (3, √72), the crank points at B: θ₂ = atan2(√72, 3), and there the rocker stops, ω₄ = 0.
    let m = Mechanism::default_four_bar();
    let th = 72f64.sqrt().atan2(3.0);
    let (seen, events) = sweep(&m, 0.0, th, 90);
    assert!(events.is_empty());
    assert!((seen.last().unwrap() - th).abs() < 1e-15);
    let mut s = m.initial_state().unwrap();
    m.plan()
        .solve(
            &[nbar_solver::DriverValue {
                value: th,
                rate: 1.0,
                accel: 0.0,
            }],
            nbar_solver::Branching::Nearest,
            &mut s,
        )
        .unwrap();
    let w4 = s.vectors[m.system().vector_index("L4").unwrap()].omega;
    assert!(w4.abs() < 1e-13, "ω₄ = {w4}");
    let b = s.joints[m.system().joint_index("B").unwrap()].p;
    assert!((b - glam::DVec2::new(3.0, 72f64.sqrt())).length() < 1e-13, "{b}");
}

#[test]
#[ignore = "a long soak: run in release with --ignored"]
fn soak_jansen_ten_million_steps() {
    let m = example("jansen.json");
    let dt = 1e-3;
    let steps = 10_000_000;
    let options = SimulationOptions {
        schedule: Schedule::Time { dt, steps },
        on_limit: OnLimit::Stop,
        configuration: None,
        ..Default::default()
    };
    let mut sim = Simulation::new(&m, options).unwrap();
    let start = std::time::Instant::now();
    while sim.advance().unwrap() {}
    let elapsed = start.elapsed();
    assert_eq!(sim.step(), steps);
    assert!(sim.events().is_empty(), "{:?}", sim.events());
    let t = steps as f64 * dt;
    let expected = m.system().drivers[0].value + m.system().drivers[0].rate * t;
    let got = sim.input()[0].value;
    assert!(
        (got - expected).abs() <= 1e-12 * expected.abs(),
        "{got} vs {expected}"
    );
    let [p, v, a] = m.plan().residuals(m.system(), sim.state());
    let size = m.system().size();
    assert!(
        p <= 1e-12 * size && v <= 1e-12 * size && a <= 1e-12 * size,
        "{p:e} {v:e} {a:e}"
    );
    eprintln!(
        "soak: {steps} steps in {:.2} s ({:.0} ns/step), driver {got} rad (expected {expected}), residuals {p:.1e} {v:.1e} {a:.1e}",
        elapsed.as_secs_f64(),
        elapsed.as_nanos() as f64 / steps as f64
    );
}

/// Worst cases within the item limit are built and solved right: a loop-form file whose extra
/// vectors form one chain of 19 990 angle ties (each walked once), and a chain of 5 000 dyads (plan
/// built by counts kept up to date, loops from a breadth-first forest). How long they take (release:
/// 0.1 s and 0.2 s, where they took minutes) is the `worst cases` benchmark's, not this test's.
#[test]
fn worst_cases_within_the_limits_are_built_in_near_linear_time() {
    let base: serde_json::Value =
        serde_json::from_str(include_str!("../../../../assets/examples/fourbar-loops.json")).unwrap();
    let n = 19_990;
    let ties = common::chains::tie_chain(base, n);
    let start = std::time::Instant::now();
    let m = Mechanism::from_json(&ties.to_string()).unwrap();
    eprintln!("19 990 ties: built in {:?}", start.elapsed());
    // The first of the chain is tied to r3 through all the others: its offset is their sum.
    let s = m.initial_state().unwrap();
    let (t0, r3) = (
        m.system().vector_index("t0").unwrap(),
        m.system().vector_index("r3").unwrap(),
    );
    let d = (s.vectors[t0].theta - s.vectors[r3].theta).to_degrees();
    assert!((d - 0.001 * n as f64).abs() < 1e-6, "{d}");

    let text = common::chains::dyad_chain(5000).to_string();
    let start = std::time::Instant::now();
    let m = Mechanism::from_json(&text).unwrap();
    let s = m.initial_state().unwrap();
    eprintln!("5 000 dyads: built and solved in {:?}", start.elapsed());
    assert_eq!(m.system().loops.len(), 5000);
    assert!(m.system().loops.iter().all(|l| l.terms.len() <= 5), "short loops");
    assert!(m.plan().residuals(m.system(), &s).iter().all(|r| *r < 1e-9));

    // A ladder of 3 990 cells (19 962 items), drawn without drivers: its mobility is one a cell,
    // and the default drivers go one to each cell (not all into the first, which left the rest
    // "needing another driver"). Its loops come from Horton's candidates in rounds of growing
    // length (all of length 4 here), its blocks are searched only near the loops that changed.
    let text = ladder(3990);
    let start = std::time::Instant::now();
    let m = Mechanism::from_json(&text).unwrap();
    let s = m.initial_state().unwrap();
    eprintln!("ladder of 3 990 cells: built and solved in {:?}", start.elapsed());
    assert!(start.elapsed().as_secs_f64() < 20.0, "{:?}", start.elapsed());
    assert_eq!(m.system().loops.len(), 3990);
    assert!(m.system().loops.iter().all(|l| l.terms.len() == 4), "short loops");
    assert!(m.plan().residuals(m.system(), &s).iter().all(|r| *r < 1e-9));
    assert_each_cell_is_driven(&m, 3990);
}

/// A ladder of `cells` irregular four-bar cells along two rails, its first rung the ground, no
/// drivers: mobility `cells`.
fn ladder(cells: usize) -> String {
    let b = |i: f64| (i + 0.15 * (1.3 * i).cos(), 0.1 * (0.7 * i).sin());
    let t = |i: f64| (i + 0.1 * (1.1 * i).sin() + 0.2, 1.0 + 0.2 * (0.9 * i).cos());
    let mut joints = Vec::new();
    let mut links = Vec::new();
    for i in 0..=cells {
        let (bx, by) = b(i as f64);
        let (tx, ty) = t(i as f64);
        joints.push(serde_json::json!({"id": format!("B{i}"), "x": bx, "y": by, "ground": i == 0}));
        joints.push(serde_json::json!({"id": format!("T{i}"), "x": tx, "y": ty, "ground": i == 0}));
        if i > 0 {
            links.push(serde_json::json!({"id": format!("bot{i}"), "joints": [format!("B{}", i - 1), format!("B{i}")]}));
            links.push(serde_json::json!({"id": format!("top{i}"), "joints": [format!("T{}", i - 1), format!("T{i}")]}));
            links.push(
                serde_json::json!({"id": format!("rung{i}"), "joints": [format!("B{i}"), format!("T{i}")]}),
            );
        }
    }
    serde_json::json!({"joints": joints, "links": links}).to_string()
}

/// One default driver in each cell of a ladder.
fn assert_each_cell_is_driven(m: &Mechanism, cells: usize) {
    let drivers = &m.sketch().unwrap().drivers;
    assert_eq!(drivers.len(), cells);
    let mut cell_of: Vec<usize> = drivers
        .iter()
        .map(|d| {
            let link = d.link().unwrap();
            link.trim_start_matches(|c: char| c.is_ascii_alphabetic())
                .parse()
                .unwrap()
        })
        .collect();
    cell_of.sort_unstable();
    assert_eq!(cell_of, (1..=cells).collect::<Vec<_>>());
}

/// A small ladder with its default drivers runs: every cell moves, every step closes.
#[test]
fn a_ladder_of_cells_gets_a_default_driver_in_each_cell_and_runs() {
    let m = Mechanism::from_json(&ladder(4)).unwrap();
    assert_each_cell_is_driven(&m, 4);
    let mut sim = Simulation::new(
        &m,
        SimulationOptions {
            schedule: Schedule::Time { dt: 0.01, steps: 20 },
            ..SimulationOptions::default()
        },
    )
    .unwrap();
    while sim.advance().unwrap() {
        let r = m.plan().residuals(m.system(), sim.state());
        assert!(r.iter().all(|x| *x < 1e-10), "{r:?}");
    }
    assert_eq!(sim.step(), 20);
}
