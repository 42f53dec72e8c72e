//! Solve speed: one full position/velocity/acceleration step, one step of a simulation and a
//! 360-step crank sweep, for the four-bar, slider-crank, Watt II six-bar and Jansen's linkage. The
//! plan is built once, outside the timed loop; each step continues the branch from the previous
//! state, as a simulation does.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nbar_solver::{Branching, DriverValue, Mechanism};

// The generated worst cases, shared with the solver's tests.
#[path = "../tests/all/common/chains.rs"]
mod chains;
mod common;
use common::{HandJansen, Pva, hand_written_four_bar, hand_written_four_bar_complete};

const EXAMPLES: [(&str, &str); 6] = [
    (
        "four-bar",
        include_str!("../../../assets/examples/fourbar-crank-rocker.json"),
    ),
    (
        "slider-crank",
        include_str!("../../../assets/examples/slider-crank.json"),
    ),
    (
        "watt-ii",
        include_str!("../../../assets/examples/watt2-sixbar.json"),
    ),
    ("jansen", include_str!("../../../assets/examples/jansen.json")),
    (
        "stephenson-iii",
        include_str!("../../../assets/examples/stephenson3-sixbar.json"),
    ),
    (
        "triad-ten-bar",
        include_str!("../../../assets/examples/triad-tenbar.json"),
    ),
];

fn inputs(m: &Mechanism) -> Vec<Vec<DriverValue>> {
    (0..360)
        .map(|k| m.input_at(k as f64 * std::f64::consts::TAU / 360.0))
        .collect()
}

fn bench(c: &mut Criterion) {
    for (name, text) in EXAMPLES {
        let Ok(m) = Mechanism::from_json(text) else {
            panic!("{name} does not load");
        };
        let inputs = inputs(&m);
        let Ok(mut state) = m.initial_state() else {
            panic!("{name} does not solve");
        };
        let mut k = 0;
        c.bench_function(&format!("{name}/step"), |b| {
            b.iter(|| {
                k = (k + 1) % inputs.len();
                let r = m
                    .plan()
                    .solve(black_box(&inputs[k]), Branching::Nearest, &mut state);
                black_box(r.is_ok())
            })
        });
        // The vectors alone (no joints): what a caller reading angles and lengths pays.
        c.bench_function(&format!("{name}/step-vectors"), |b| {
            b.iter(|| {
                k = (k + 1) % inputs.len();
                let r = m
                    .plan()
                    .solve_vectors(black_box(&inputs[k]), Branching::Nearest, &mut state);
                black_box(r.is_ok())
            })
        });
        // One step of a simulation (the schedule's drivers, branch continuity, limits, the state
        // kept), against the bare solve above: the simulation's own cost.
        let options = nbar_solver::SimulationOptions {
            schedule: nbar_solver::Schedule::Time {
                dt: m.turn_dt(),
                steps: usize::MAX / 2,
            },
            ..Default::default()
        };
        let Ok(mut sim) = nbar_solver::Simulation::new(&m, options) else {
            panic!("{name} does not simulate");
        };
        c.bench_function(&format!("{name}/simulation-step"), |b| {
            b.iter(|| black_box(sim.advance().is_ok()))
        });
        // Every pair's instant centre at a solved state (what `--centres` adds to a step), against
        // the step above.
        let centres = nbar_solver::Centres::new(m.system());
        let mut out = Vec::new();
        c.bench_function(&format!("{name}/centres-all-pairs"), |b| {
            b.iter(|| {
                centres.compute(black_box(&state), &mut out);
                black_box(out.len())
            })
        });
        // The same 360 inputs as one batched sweep (`SolvePlan::sweep`: the variables into
        // columns, the vectors and joints left on demand), against the loop of solves below.
        let values: Vec<f64> = inputs.iter().map(|i| i[0].value).collect();
        let base = inputs[0].clone();
        let mut sweep = nbar_solver::Sweep::default();
        c.bench_function(&format!("{name}/sweep-batched-360"), |b| {
            b.iter(|| {
                let r = m.plan().sweep(&base, black_box(&values), &mut state, &mut sweep);
                black_box(r.is_ok())
            })
        });
        c.bench_function(&format!("{name}/sweep-360"), |b| {
            b.iter(|| {
                for input in &inputs {
                    let r = m.plan().solve(black_box(input), Branching::Nearest, &mut state);
                    black_box(r.is_ok());
                }
            })
        });
    }
}

fn baseline(c: &mut Criterion) {
    let mut k = 0u32;
    c.bench_function("hand-written-four-bar/step", |b| {
        b.iter(|| {
            k = (k + 1) % 360;
            black_box(hand_written_four_bar(black_box(k as f64 * 0.0174), 1.0, 0.0))
        })
    });
    let mut out = [0.0; 48];
    c.bench_function("hand-written-four-bar-complete/step", |b| {
        b.iter(|| {
            k = (k + 1) % 360;
            hand_written_four_bar_complete(black_box(k as f64 * 0.0174), 1.0, 0.0, &mut out);
            black_box(&out);
        })
    });
    let Ok(m) = Mechanism::from_json(include_str!("../../../assets/examples/jansen.json")) else {
        panic!("jansen does not load");
    };
    let hand = HandJansen::checked(&m);
    let (mut joints, mut angles) = ([Pva::default(); 6], [0.0; 18]);
    let mut k = 0u32;
    c.bench_function("hand-written-jansen/step", |b| {
        b.iter(|| {
            k = (k + 1) % 360;
            let theta = black_box(k as f64 * std::f64::consts::TAU / 360.0);
            hand.step(theta, 1.0, 0.0, &mut joints, &mut angles);
            black_box((&joints, &angles));
        })
    });
}

/// Kinetostatics at a solved step (masses on every link, gravity; the fourbar-weight and
/// jansen-gravity examples): the force solve alone, and the kinematic step with the force solve,
/// against the kinematic step alone measured in the same run (the target: ≤ 2×).
fn forces(c: &mut Criterion) {
    for (name, text) in [
        (
            "four-bar",
            include_str!("../../../assets/examples/fourbar-weight.json"),
        ),
        (
            "jansen",
            include_str!("../../../assets/examples/jansen-gravity.json"),
        ),
    ] {
        let Ok(m) = Mechanism::from_json(text) else {
            panic!("{name} does not load");
        };
        let Ok(plan) = m.force_plan(true) else {
            panic!("{name}: no force plan");
        };
        let inputs = inputs(&m);
        let Ok(mut state) = m.initial_state() else {
            panic!("{name} does not solve");
        };
        let mut f = nbar_solver::forces::Forces::default();
        let mut k = 0;
        c.bench_function(&format!("{name}/forces-kinematic-step"), |b| {
            b.iter(|| {
                k = (k + 1) % inputs.len();
                black_box(
                    m.plan()
                        .solve(black_box(&inputs[k]), Branching::Nearest, &mut state)
                        .is_ok(),
                )
            })
        });
        c.bench_function(&format!("{name}/forces-solve"), |b| {
            b.iter(|| black_box(plan.solve(m.system(), black_box(&state), 0.0, &mut f).is_ok()))
        });
        c.bench_function(&format!("{name}/forces-step"), |b| {
            b.iter(|| {
                k = (k + 1) % inputs.len();
                let ok = m
                    .plan()
                    .solve(black_box(&inputs[k]), Branching::Nearest, &mut state)
                    .is_ok();
                black_box(ok && plan.solve(m.system(), &state, 0.0, &mut f).is_ok())
            })
        });
    }
}

/// Worst cases within the item limit, built from their files (compile and plan) and solved once:
/// a loop-form file whose extra vectors form one chain of 19 990 angle ties, and a chain of 5 000
/// dyads. Near-linear building keeps each near 0.1–0.2 s in release (they once took minutes); the
/// bad-input corpus, read, planned and solved file by file, beside them.
fn worst_cases(c: &mut Criterion) {
    let Ok(loops) = serde_json::from_str::<serde_json::Value>(include_str!(
        "../../../assets/examples/fourbar-loops.json"
    )) else {
        panic!("the loop-form four-bar does not read");
    };
    let ties = chains::tie_chain(loops, 19_990).to_string();
    let dyads = chains::dyad_chain(5000).to_string();
    let mut group = c.benchmark_group("worst-cases");
    group.sample_size(10);
    for (name, text) in [("19990-ties", &ties), ("5000-dyads", &dyads)] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let m = Mechanism::from_json(black_box(text));
                black_box(m.map(|m| m.initial_state().is_ok()).unwrap_or(false))
            })
        });
    }
    let corpus: Vec<Vec<u8>> =
        std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/bad-inputs"))
            .into_iter()
            .flatten()
            .flatten()
            .filter(|e| e.path().extension().is_some_and(|x| x == "json"))
            .filter_map(|e| std::fs::read(e.path()).ok())
            .collect();
    group.bench_function("bad-input-corpus", |b| {
        b.iter(|| {
            for bytes in &corpus {
                black_box(
                    Mechanism::from_bytes(bytes)
                        .map(|m| m.initial_state().is_ok())
                        .ok(),
                );
            }
        })
    });
    group.finish();
}

/// Interference over a 360-step run of Jansen's leg (every pair, the least refined between steps,
/// contacts located), against the run itself.
fn interference(c: &mut Criterion) {
    use nbar_solver::interference::{Build, Run, clearances};
    let Ok(m) = Mechanism::from_json(include_str!("../../../assets/examples/jansen.json")) else {
        panic!("jansen does not load");
    };
    let inputs = inputs(&m);
    let mut states = Vec::new();
    let Ok(mut state) = m.initial_state() else {
        panic!("jansen: no initial state");
    };
    for input in &inputs {
        if m.plan().solve(input, Branching::Nearest, &mut state).is_err() {
            panic!("jansen does not solve");
        }
        states.push(state.clone());
    }
    let Ok(build) = Build::new(&m, None) else {
        panic!("jansen: no shapes");
    };
    c.bench_function("interference/jansen-360", |b| {
        b.iter(|| {
            black_box(clearances(
                &m,
                &build,
                Run {
                    states: &states,
                    inputs: &inputs,
                },
            ))
        })
    });
    c.bench_function("interference/jansen-run-360", |b| {
        b.iter(|| {
            let mut s = states[0].clone();
            for input in &inputs {
                black_box(m.plan().solve(input, Branching::Nearest, &mut s).is_ok());
            }
            black_box(s)
        })
    });
}

/// The tolerance bands of every joint at each step of a 360-step run (every hole and link length
/// ±0.05), against the run itself: the four-bar, Jansen's leg, Watt II.
fn tolerance(c: &mut Criterion) {
    for (name, json) in [
        (
            "four-bar",
            include_str!("../../../assets/examples/fourbar-crank-rocker.json"),
        ),
        ("jansen", include_str!("../../../assets/examples/jansen.json")),
        (
            "watt2",
            include_str!("../../../assets/examples/watt2-sixbar.json"),
        ),
    ] {
        let Ok(m) = Mechanism::from_json(json) else {
            panic!("{name} does not load");
        };
        let inputs = inputs(&m);
        let Ok(mut state) = m.initial_state() else {
            panic!("{name}: no initial state");
        };
        let mut states = Vec::new();
        for input in &inputs {
            if m.plan().solve(input, Branching::Nearest, &mut state).is_err() {
                panic!("{name} does not solve");
            }
            states.push(state.clone());
        }
        let Ok(tols) = m.uniform_tolerances(0.05, 0.05) else {
            panic!("{name}: no tolerances");
        };
        c.bench_function(&format!("tolerance/{name}-bands-360"), |b| {
            b.iter(|| black_box(m.widest_bands(&states, &tols).is_ok()))
        });
        c.bench_function(&format!("tolerance/{name}-run-360"), |b| {
            b.iter(|| {
                let mut s = states[0].clone();
                for input in &inputs {
                    black_box(m.plan().solve(input, Branching::Nearest, &mut s).is_ok());
                }
                black_box(s)
            })
        });
    }
}

criterion_group!(
    benches,
    baseline,
    bench,
    forces,
    worst_cases,
    interference,
    tolerance
);
criterion_main!(benches);
