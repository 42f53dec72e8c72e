//! Benchmark hooks, kept out of the product: built into the browser bundle only with the
//! `bench-hooks` feature (the end-to-end test times them there), and included by the native
//! benchmark (`benches/drag.rs`) from this file, so both time the same code.

use nbar_solver::Mechanism;

/// Jansen's linkage, as shipped.
pub const JANSEN: &str = include_str!("../../../assets/examples/jansen.json");

/// Solves a full turn of Jansen's linkage in 360 steps of its crank, `reps` times: positions,
/// velocities and accelerations of every vector and joint at each step, into one state (the solve
/// alone, no allocation per step), for comparing the browser with native on the same code. Returns
/// the last x of joint H so that the work is observable.
pub fn jansen_sweeps(reps: u32) -> f64 {
    let Ok(m) = Mechanism::from_json(JANSEN) else {
        return f64::NAN;
    };
    let Ok(mut state) = m.initial_state() else {
        return f64::NAN;
    };
    let mut input = m.initial_input();
    let theta0 = input.first().map_or(0.0, |d| d.value);
    let h = m.system().joints.iter().position(|j| j.name == "H").unwrap_or(0);
    for _ in 0..reps {
        for k in 0..=360 {
            if let Some(first) = input.first_mut() {
                first.value = theta0 + std::f64::consts::TAU * k as f64 / 360.0;
            }
            if m.plan()
                .solve(&input, nbar_solver::Branching::Nearest, &mut state)
                .is_err()
            {
                return f64::NAN;
            }
        }
    }
    state.joints.get(h).map_or(f64::NAN, |j| j.p.x)
}
