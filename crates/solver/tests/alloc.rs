//! No allocation per step: a global allocator that counts, and the solve, the sweep, the simulation step and
//! the run recorded into reused buffers, and the instant centres and the forces of a step checked to
//! make none once warmed up, on a four-bar, a
//! slider-crank, Jansen's linkage and a ten-bar solved by blocks.
#![allow(clippy::unwrap_used)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nbar_solver::{Branching, Mechanism, Schedule, Simulation, SimulationOptions};

struct Counting;

thread_local! {
    /// This thread's allocations: the test harness's other threads (its timer, its output capture,
    /// busier on a loaded machine) allocate too, and are not what is measured.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

/// Counts one allocation on this thread (none while the thread is being torn down).
fn count() {
    // An error here is a thread being torn down, where nothing is measured.
    ALLOCATIONS.try_with(|c| c.set(c.get() + 1)).unwrap_or_default();
}

// SAFETY: every call is forwarded to the system allocator unchanged; the counter only counts.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller's contract is the system allocator's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

fn examples() -> Vec<(&'static str, Mechanism)> {
    [
        (
            "four-bar",
            include_str!("../../../assets/examples/fourbar-crank-rocker.json"),
        ),
        (
            "slider-crank",
            include_str!("../../../assets/examples/slider-crank.json"),
        ),
        ("jansen", include_str!("../../../assets/examples/jansen.json")),
        (
            "triad-tenbar",
            include_str!("../../../assets/examples/triad-tenbar.json"),
        ),
    ]
    .into_iter()
    .map(|(name, text)| (name, Mechanism::from_json(text).unwrap()))
    .collect()
}

/// One test runs them all: the counter is process-wide, so nothing else may run beside it.
#[test]
fn a_step_allocates_nothing() {
    for (name, m) in examples() {
        // SolvePlan::solve along a sweep of the first driver.
        let mut state = m.initial_state().unwrap();
        let mut input = m.initial_input();
        let theta0 = input[0].value;
        let n = allocations_during(|| {
            for k in 1..=90 {
                input[0].value = theta0 + 0.01 * k as f64;
                m.plan().solve(&input, Branching::Nearest, &mut state).unwrap();
            }
        });
        assert_eq!(n, 0, "{name}: SolvePlan::solve allocated {n} times in 90 steps");
        // SolvePlan::sweep into a sweep of the same size as the last.
        let values: Vec<f64> = (1..=90).map(|k| theta0 + 0.01 * k as f64).collect();
        let mut sweep = nbar_solver::Sweep::default();
        let mut swept = m.initial_state().unwrap();
        let start = swept.clone();
        m.plan().sweep(&input, &values, &mut swept, &mut sweep).unwrap();
        let n = allocations_during(|| {
            swept.clone_from(&start);
            m.plan().sweep(&input, &values, &mut swept, &mut sweep).unwrap();
        });
        assert_eq!(n, 0, "{name}: SolvePlan::sweep of 90 samples allocated {n} times");
        // Simulation::advance, once warmed up (its event list and buffers made).
        let options = SimulationOptions {
            schedule: Schedule::Time {
                dt: m.turn_dt(),
                steps: 200,
            },
            ..Default::default()
        };
        let mut sim = Simulation::new(&m, options).unwrap();
        for _ in 0..5 {
            assert!(sim.advance().unwrap());
        }
        let n = allocations_during(|| {
            for _ in 0..90 {
                assert!(sim.advance().unwrap());
            }
        });
        assert_eq!(
            n, 0,
            "{name}: Simulation::advance allocated {n} times in 90 steps"
        );
        // A run's states kept by copying each into a buffer made before (as the sketcher does).
        let mut kept = vec![sim.state().clone(); 50];
        let n = allocations_during(|| {
            for slot in &mut kept {
                sim.advance().unwrap();
                slot.clone_from(sim.state());
            }
        });
        assert_eq!(n, 0, "{name}: keeping 50 states allocated {n} times");
        // trace(): its allocations (the simulation, the paths, the events) do not grow with the
        // steps, for a joint and a point of a link.
        let body = m.system().bodies()[1].clone();
        let points = [
            nbar_solver::TracePoint::Joint(m.system().joints.len() - 1),
            nbar_solver::TracePoint::OnBody(body, glam::DVec2::new(0.3, 0.2)),
        ];
        let traced = |steps: usize| {
            let options = SimulationOptions {
                schedule: Schedule::Time {
                    dt: m.turn_dt(),
                    steps,
                },
                ..Default::default()
            };
            let mut out = None;
            let n = allocations_during(|| out = Some(nbar_solver::trace(&m, options, &points).unwrap()));
            let (paths, _) = out.unwrap();
            assert!(paths.iter().all(|p| p.len() == steps + 1), "{name}");
            n
        };
        let (short, long) = (traced(100), traced(300));
        assert_eq!(
            short, long,
            "{name}: trace() allocated {short} times in 100 steps, {long} in 300"
        );
        // Every instant centre of a step, into a buffer kept for the run (what a recording with
        // --centres does each step).
        let centres = nbar_solver::Centres::new(m.system());
        let all: Vec<usize> = (0..centres.pairs.len()).collect();
        let mut out = Vec::new();
        centres.compute_some(sim.state(), &all, &mut out);
        let n = allocations_during(|| {
            for _ in 0..50 {
                sim.advance().unwrap();
                centres.compute(sim.state(), &mut out);
                centres.compute_some(sim.state(), &all, &mut out);
            }
        });
        assert_eq!(n, 0, "{name}: the centres of 50 steps allocated {n} times");
        // The forces of a step (every rigid link given a mass, gravity on), into a buffer kept for
        // the run (what a recording with --forces does each step).
        let links: Vec<String> = (m.system().bodies().into_iter())
            .filter(|b| b.name != "ground" && b.joints.len() >= 2)
            .map(|b| b.name)
            .collect();
        let masses = (links.iter())
            .map(|b| nbar_solver::forces::MassSpec {
                link: b.clone(),
                mass: 1.0,
                com: None,
                inertia: None,
            })
            .collect();
        // A torque by a time table, a spring and a rotational damper on the first link.
        let first = links[0].clone();
        let dynamics = nbar_solver::forces::Dynamics {
            gravity: Some([0.0, -9.81]),
            masses,
            loads: vec![nbar_solver::forces::LoadSpec {
                id: Some("out".into()),
                link: Some(first.clone()),
                torque: Some(1.0),
                time_table: Some(vec![[0.0, 1.0], [1.0, 2.0]]),
                ..Default::default()
            }],
            springs: vec![nbar_solver::forces::SpringSpec {
                id: "k".into(),
                from: nbar_solver::forces::Attachment::Point {
                    link: "ground".into(),
                    at: [0.0, 1.0],
                },
                to: nbar_solver::forces::Attachment::Point {
                    link: first.clone(),
                    at: [0.5, 0.5],
                },
                stiffness: 2.0,
                free_length: None,
            }],
            dampers: vec![nbar_solver::forces::DamperSpec {
                id: "c".into(),
                from: None,
                to: None,
                links: Some([first, "ground".into()]),
                coefficient: 0.5,
            }],
            output: Some("out".into()),
        };
        let plan = nbar_solver::forces::ForcePlan::new(m.system(), &dynamics, true).unwrap();
        let mut forces = nbar_solver::forces::Forces::default();
        plan.solve(m.system(), sim.state(), sim.time(), &mut forces)
            .unwrap();
        let n = allocations_during(|| {
            for _ in 0..50 {
                sim.advance().unwrap();
                plan.solve(m.system(), sim.state(), sim.time(), &mut forces)
                    .unwrap();
            }
        });
        assert_eq!(n, 0, "{name}: the forces of 50 steps allocated {n} times");
    }
}
