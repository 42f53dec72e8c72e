//! Runs a mechanism for instruction counts (docs/BENCHMARKS.md): `steps FILE SWEEPS` solves
//! `SWEEPS` sweeps of 360 crank steps with [`SolvePlan::solve`](nbar_solver::SolvePlan::solve);
//! `steps FILE SWEEPS sim` runs as many steps of a [`Simulation`]. Under
//! `valgrind --tool=callgrind`, the difference of two runs (say 10 and 20 sweeps) over 3 600 is the
//! cost of one step, free of start-up.

use nbar_solver::{Branching, Mechanism, Schedule, Simulation, SimulationOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (Some(file), Some(sweeps)) = (args.get(1), args.get(2)) else {
        return Err("usage: steps FILE SWEEPS [sim]".into());
    };
    let m = Mechanism::from_json(&std::fs::read_to_string(file)?)?;
    let sweeps: usize = sweeps.parse()?;
    let dt = std::f64::consts::TAU / 360.0;
    let mut solved = 0;
    if args.get(3).is_some_and(|s| s == "sim") {
        let options = SimulationOptions {
            schedule: Schedule::Time {
                dt,
                steps: 360 * sweeps,
            },
            ..Default::default()
        };
        let mut sim = Simulation::new(&m, options)?;
        while sim.advance()? {
            solved += 1;
        }
    } else {
        let inputs: Vec<_> = (0..360).map(|k| m.input_at(k as f64 * dt)).collect();
        let mut state = m.initial_state()?;
        for _ in 0..sweeps {
            for input in &inputs {
                m.plan()
                    .solve(std::hint::black_box(input), Branching::Nearest, &mut state)?;
                solved += 1;
            }
        }
    }
    println!("{solved} steps");
    Ok(())
}
