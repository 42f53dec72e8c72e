//! The batched sweep ([`SolvePlan::sweep`]) against the solves it batches: at every sample the same
//! variables, configuration, vectors and joints as [`SolvePlan::solve`] called in turn at the same
//! inputs, for every shipped mechanism (closed-form loops, sliders, blocks, path drivers) and for
//! random four-bars, slider-cranks and Watt II six-bars; and a sweep that meets a limit stops at the
//! sample where the solves stop, with the samples before it kept.
#![allow(clippy::unwrap_used)]

use crate::common;

use nbar_solver::{Branching, Mechanism, Sweep};

/// The shipped examples, each with its name.
fn shipped() -> Vec<(String, Mechanism)> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/examples");
    let mut all: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    all.sort();
    all.into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (p.display().to_string(), Mechanism::from_json(&text).unwrap())
        })
        .collect()
}

/// A small deterministic generator of coordinates in [−1, 1).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// Random mechanisms of three classes (those that assemble as generated).
fn random() -> Vec<(String, Mechanism)> {
    let mut rng = Lcg(0x5eed);
    let mut out = Vec::new();
    for k in 0..60 {
        let c: Vec<f64> = (0..16).map(|_| 3.0 * rng.next()).collect();
        let (class, sketch) = match k % 3 {
            0 => ("four-bar", common::shapes::four_bar(&c)),
            1 => ("slider-crank", common::shapes::slider_crank(&c)),
            _ => ("Watt II", common::shapes::watt2(&c)),
        };
        if let Ok(m) = Mechanism::from_json(&sketch.to_string()) {
            out.push((format!("random {class} {k}"), m));
        }
    }
    assert!(out.len() >= 20, "only {} random mechanisms assemble", out.len());
    out
}

/// Sweeps `m`'s first driver over a turn (or its range of lengths) in 240 samples and compares each
/// sample with the solve at the same input, in turn from the same initial state.
fn compare(name: &str, m: &Mechanism) {
    let input = m.initial_input();
    let first = input[0];
    let span = if m.first_driver_is_angle() {
        std::f64::consts::TAU
    } else {
        0.5 * m.system().size()
    };
    let values: Vec<f64> = (1..=240).map(|k| first.value + span * k as f64 / 240.0).collect();
    let start = m.initial_state().unwrap();
    let mut swept_state = start.clone();
    let mut sweep = Sweep::default();
    let swept = m.plan().sweep(&input, &values, &mut swept_state, &mut sweep);
    let mut state = start.clone();
    let mut at = start.clone();
    let mut each = input.clone();
    let size = m.system().size();
    for (i, &value) in values.iter().enumerate() {
        each[0].value = value;
        if let Err(e) = m.plan().solve(&each, Branching::Nearest, &mut state) {
            let stopped = swept
                .as_ref()
                .err()
                .unwrap_or_else(|| panic!("{name}: the solve stops at sample {i} ({e}), the sweep does not"));
            assert_eq!(stopped.index, i, "{name}: the sweep stops elsewhere ({stopped})");
            assert_eq!(stopped.error, e, "{name}");
            assert_eq!(sweep.len(), i, "{name}: the samples before the stop");
            return;
        }
        assert!(
            i < sweep.len(),
            "{name}: the sweep stopped at {i}: {:?}",
            swept.as_ref().err()
        );
        sweep.state_at(m.plan(), i, &mut at);
        assert_eq!(at.configuration, state.configuration, "{name}: sample {i}");
        for (k, (a, b)) in at.vectors.iter().zip(&state.vectors).enumerate() {
            assert_eq!(a, b, "{name}: sample {i}, vector {k}");
        }
        for (k, (a, b)) in at.joints.iter().zip(&state.joints).enumerate() {
            let d = [
                (a.p - b.p).length() / size,
                (a.v - b.v).length(),
                (a.a - b.a).length(),
            ];
            let scale = [1.0, 1.0 + b.v.length(), 1.0 + b.a.length()];
            for (d, s) in d.iter().zip(scale) {
                assert!(*d <= 1e-12 * s, "{name}: sample {i}, joint {k} off by {d:e}");
            }
        }
    }
    assert!(swept.is_ok(), "{name}: {:?}", swept.err());
    assert_eq!(
        swept_state.vectors, state.vectors,
        "{name}: the state left at the last sample"
    );
}

#[test]
fn a_sweep_is_the_solves_in_turn() {
    for (name, m) in shipped().into_iter().chain(random()) {
        compare(&name, &m);
    }
}

#[test]
fn a_sweep_meets_a_limit_where_the_solves_do() {
    let m = common::example("triple-rocker.json");
    let input = m.initial_input();
    let values: Vec<f64> = (1..=360).map(|k| input[0].value + k as f64 * 0.02).collect();
    let mut state = m.initial_state().unwrap();
    let mut sweep = Sweep::default();
    let e = m
        .plan()
        .sweep(&input, &values, &mut state, &mut sweep)
        .unwrap_err();
    assert!(e.index > 0 && e.index < values.len(), "{e}");
    assert_eq!(sweep.len(), e.index);
    assert!(e.to_string().contains(&format!("sample {}", e.index)), "{e}");
    compare("triple-rocker", &m);
}

#[test]
fn a_sweep_refuses_a_wrong_input() {
    let m = common::example("jansen.json");
    let mut state = m.initial_state().unwrap();
    let mut sweep = Sweep::default();
    let e = m
        .plan()
        .sweep(&[], &[0.0, 0.1], &mut state, &mut sweep)
        .unwrap_err();
    assert_eq!(e.index, 0);
    assert!(matches!(
        e.error,
        nbar_solver::SolveError::InputCount { expected: 1, got: 0 }
    ));
    let mut bad = m.initial_input();
    bad[0].rate = f64::NAN;
    let e = m
        .plan()
        .sweep(&bad, &[0.0, 0.1], &mut state, &mut sweep)
        .unwrap_err();
    assert!(
        matches!(e.error, nbar_solver::SolveError::NonFinite { .. }),
        "{e}"
    );
    // A value that is not a number stops the sweep there, batched (Jansen's dyads) or not (a
    // slider-crank), the samples before it kept.
    for name in ["jansen.json", "slider-crank.json"] {
        let m = common::example(name);
        let mut state = m.initial_state().unwrap();
        let values = [0.1, 0.2, f64::NAN, 0.4];
        let e = m
            .plan()
            .sweep(&m.initial_input(), &values, &mut state, &mut sweep)
            .unwrap_err();
        assert_eq!((e.index, sweep.len()), (2, 2), "{name}: {e}");
        assert!(
            matches!(e.error, nbar_solver::SolveError::NonFinite { .. }),
            "{name}: {e}"
        );
    }
}
