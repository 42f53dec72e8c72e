//! Tolerance bands against mechanisms built within the tolerances: edge-length sensitivities
//! against central differences of the loop-form file with that length changed, and the bands
//! against a seeded Monte Carlo run of sketches with every hole moved at random within ±t.
#![allow(clippy::unwrap_used)]

use nbar_solver::sensitivity::Dimension;
use nbar_solver::tolerance::ToleranceError;
use nbar_solver::{Branching, Mechanism, State};

use crate::common::{example, sweep};

/// The drivers' values a state was solved at.
fn input_of(m: &Mechanism, s: &State) -> Vec<nbar_solver::DriverValue> {
    (m.system().drivers.iter())
        .map(|d| {
            let value = match d.target {
                nbar_solver::DriverTarget::Angle(a) => s.vectors[m.system().angles[a].root].theta,
                nbar_solver::DriverTarget::Length(l) => s.vectors[m.system().lengths[l].root].r,
                nbar_solver::DriverTarget::Path { .. } => unreachable!(),
            };
            nbar_solver::DriverValue {
                value,
                rate: d.rate,
                accel: d.accel,
            }
        })
        .collect()
}

#[test]
fn edge_length_sensitivities_match_central_differences_of_the_loop_file() {
    for name in ["fourbar-crank-rocker.json", "jansen.json", "watt2-sixbar.json"] {
        let lf = example(name).to_loop_file();
        let m = Mechanism::from_loop_file(&lf).unwrap();
        let size = m.plan().size();
        let states: Vec<State> = sweep(&m, 30, m.turn_dt() * 11.0).into_iter().step_by(6).collect();
        let tols = m.uniform_tolerances(0.0, 1e-3 * size).unwrap();
        assert!(tols.len() >= 3, "{name}");
        for state in &states {
            for t in &tols {
                let Dimension::Length(k) = t.dimension else {
                    unreachable!()
                };
                let exact = &m.sensitivities(state, &[t.dimension]).unwrap()[0];
                let vname = &m.system().vectors[k].name;
                let h = 1e-6 * size;
                let moved = |by: f64| {
                    let mut f = lf.clone();
                    let v = f.vectors.iter_mut().find(|v| &v.id == vname).unwrap();
                    v.r = serde_json::json!(v.r.as_f64().unwrap() + by);
                    let mm = Mechanism::from_loop_file(&f).unwrap();
                    let mut s = state.clone();
                    mm.plan()
                        .solve(&input_of(&m, state), Branching::Nearest, &mut s)
                        .unwrap();
                    s
                };
                let (p, q) = (moved(h), moved(-h));
                for j in 0..m.system().joints.len() {
                    let fd = (p.joints[j].p - q.joints[j].p) / (2.0 * h);
                    assert!(
                        (fd - exact.joints[j]).length() <= 1e-6 * (1.0 + fd.length()),
                        "{name}: ∂{}/∂{vname}.length: exact {:?}, central differences {fd:?}",
                        m.system().joints[j].name,
                        exact.joints[j]
                    );
                }
            }
        }
    }
}

/// Holes moved at random within ±t (uniform, seeded): no joint strays past its worst-case band
/// (but for the second-order term, t²/size), the largest stray comes within a fifth of it, and the
/// root-mean-square stray is the RSS band over √3 (a uniform error's σ is t/√3) to 20 %.
#[test]
fn bands_hold_against_a_monte_carlo_run_of_built_mechanisms() {
    let mut rng = fastrand::Rng::with_seed(33);
    for name in ["fourbar-crank-rocker.json", "jansen.json", "watt2-sixbar.json"] {
        let m = example(name);
        let size = m.plan().size();
        let t = 1e-3 * size;
        let tols = m.uniform_tolerances(t, 0.0).unwrap();
        let sketch = m.sketch().unwrap().clone();
        for state in sweep(&m, 24, m.turn_dt() * 15.0).iter().step_by(8) {
            let bands = m.bands(state, &tols).unwrap();
            let n = m.system().joints.len();
            let (mut most, mut sum2) = (vec![0.0f64; n], vec![0.0f64; n]);
            let samples = 300;
            for _ in 0..samples {
                let mut s = sketch.clone();
                for tol in &tols {
                    let Dimension::Coordinate { joint, x } = tol.dimension else {
                        unreachable!()
                    };
                    let id = &m.system().joints[joint].name;
                    *s.coordinate_mut(id, x).unwrap() += t * (2.0 * rng.f64() - 1.0);
                }
                // A slider's joint moved off its line makes no mechanism: not one built.
                let Ok((mm, _)) = m.rebuilt(&s) else { continue };
                let mut st = state.clone();
                for (j, joint) in mm.system().joints.iter().enumerate() {
                    if joint.ground {
                        st.joints[j].p = joint.seed;
                    }
                }
                mm.plan()
                    .solve(&input_of(&m, state), Branching::Nearest, &mut st)
                    .unwrap();
                for j in 0..n {
                    let d = (st.joints[j].p - state.joints[j].p).length();
                    most[j] = most[j].max(d);
                    sum2[j] += d * d;
                }
            }
            for j in 0..n {
                let name_j = &m.system().joints[j].name;
                assert!(
                    most[j] <= bands.worst[j] + 50.0 * t * t / size,
                    "{name}: {name_j} strayed {} > {}",
                    most[j],
                    bands.worst[j]
                );
                if bands.rss[j] > 0.0 {
                    assert!(
                        most[j] >= 0.2 * bands.worst[j],
                        "{name}: {name_j}: {} of {}",
                        most[j],
                        bands.worst[j]
                    );
                    let rms = (sum2[j] / samples as f64).sqrt();
                    let want = bands.rss[j] / 3f64.sqrt();
                    assert!(
                        (rms / want - 1.0).abs() <= 0.2,
                        "{name}: {name_j}: rms {rms}, rss/√3 {want}"
                    );
                }
            }
        }
    }
}

#[test]
fn bad_tolerances_are_named() {
    let m = example("fourbar-crank-rocker.json");
    let err = m.uniform_tolerances(-0.1, 0.0).unwrap_err();
    assert!(
        matches!(err, ToleranceError::Bad { .. }) && err.to_string().contains("-0.1"),
        "{err}"
    );
    let err = m.uniform_tolerances(0.0, 100.0).unwrap_err();
    assert!(err.to_string().contains("as large as the length itself"), "{err}");
    let err = m.uniform_tolerances(f64::NAN, 0.0).unwrap_err();
    assert!(err.to_string().contains("finite"), "{err}");
}

/// A file's own tolerances: its defaults, its values by joint and by edge, σ read as ±3σ; the
/// same bands as the uniform ones when it gives one value to all; names it does not have refused.
#[test]
fn a_files_tolerances_are_read_by_name_and_default() {
    let base = example("fourbar-crank-rocker.json").sketch().unwrap().clone();
    let with = |json: serde_json::Value| {
        let mut s = base.clone();
        s.tolerances = Some(serde_json::from_value(json).unwrap());
        Mechanism::from_sketch(&s).unwrap()
    };
    let m = with(serde_json::json!({"holes": 0.05, "joints": {"B": 0.01}, "links": {"L3": 0.02}}));
    let tols = m.file_tolerances().unwrap().unwrap();
    let of = |name: &str| {
        tols.iter()
            .find(|t| m.dimension_name(t.dimension) == name)
            .map(|t| t.plus_minus)
    };
    assert_eq!(
        (of("A.x"), of("B.y"), of("L3.length"), of("L2.length")),
        (Some(0.05), Some(0.01), Some(0.02), None)
    );
    assert_eq!(tols.len(), 4 * 2 + 1);
    let sigma = with(serde_json::json!({"holes": 0.01, "sigma": true}))
        .file_tolerances()
        .unwrap()
        .unwrap();
    assert!(sigma.iter().all(|t| (t.plus_minus - 0.03).abs() < 1e-15));
    let same = with(serde_json::json!({"holes": 0.04, "lengths": 0.04}));
    let state = same.initial_state().unwrap();
    assert_eq!(
        same.bands(&state, &same.file_tolerances().unwrap().unwrap())
            .unwrap(),
        same.bands(&state, &same.uniform_tolerances(0.04, 0.04).unwrap())
            .unwrap()
    );
    let err = with(serde_json::json!({"joints": {"Q": 0.1}}))
        .file_tolerances()
        .unwrap_err();
    assert!(err.to_string().contains("no joint or point `Q`"), "{err}");
    let err = with(serde_json::json!({"links": {"nothing": 0.1}}))
        .file_tolerances()
        .unwrap_err();
    assert!(err.to_string().contains("no fixed edge `nothing`"), "{err}");
    let err = with(serde_json::json!({"joints": {"A": -0.1}}))
        .file_tolerances()
        .unwrap_err();
    assert!(
        err.to_string().contains("A.x") && err.to_string().contains("non-negative"),
        "{err}"
    );
    assert!(example("jansen.json").file_tolerances().unwrap().is_none());
}

/// The band plan (sparse direct changes, one LU a state) gives the bands that summing
/// `Mechanism::sensitivities` (a singular value decomposition a state, every dimension dense)
/// gives, to 10⁻¹² of the largest, at every step of a turn of the four-bar, Jansen's leg, Watt II,
/// Stephenson III (its loops solved together) and the slider-crank.
#[test]
fn the_band_plan_sums_the_sensitivities() {
    for name in [
        "fourbar-crank-rocker.json",
        "jansen.json",
        "watt2-sixbar.json",
        "stephenson3-sixbar.json",
        "offset-slider-crank.json",
    ] {
        let m = example(name);
        let tols = m.uniform_tolerances(0.05, 0.03).unwrap();
        let dims: Vec<Dimension> = tols.iter().map(|t| t.dimension).collect();
        let plan = m.band_plan(&tols).unwrap();
        for s in sweep(&m, 72, 5.0 * m.turn_dt()) {
            let fast = plan.bands(&s).unwrap();
            let sens = m.sensitivities(&s, &dims).unwrap();
            let n = m.system().joints.len();
            let (mut worst, mut rss) = (vec![0.0f64; n], vec![0.0f64; n]);
            for (g, t) in sens.iter().zip(&tols) {
                for (j, p) in g.joints.iter().enumerate() {
                    worst[j] += t.plus_minus * p.length();
                    rss[j] += (t.plus_minus * p.length()).powi(2);
                }
            }
            let scale = worst.iter().copied().fold(1e-300, f64::max);
            for j in 0..n {
                assert!(
                    (fast.worst[j] - worst[j]).abs() <= 1e-12 * scale,
                    "{name} {j}: {} {}",
                    fast.worst[j],
                    worst[j]
                );
                assert!((fast.rss[j] - rss[j].sqrt()).abs() <= 1e-12 * scale, "{name} {j}");
            }
        }
    }
}
