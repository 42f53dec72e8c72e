//! Any bytes: parse → plan → initial solve → a few simulation steps. Nothing panics, and every state
//! handed out is finite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nbar_solver::{Mechanism, OnLimit, Schedule, Simulation, SimulationOptions, State};

fn assert_finite(s: &State) {
    for v in &s.vectors {
        assert!(v.r.is_finite() && v.theta.is_finite() && v.v.is_finite());
        assert!(v.omega.is_finite() && v.a.is_finite() && v.alpha.is_finite());
    }
    for j in &s.joints {
        assert!(j.p.is_finite() && j.v.is_finite() && j.a.is_finite());
    }
}

fuzz_target!(|data: &[u8]| {
    let Ok(m) = Mechanism::from_bytes(data) else { return };
    let Ok(state) = m.initial_state() else { return };
    assert_finite(&state);
    let _ = m.configurations(&m.initial_input());
    for on_limit in [OnLimit::Stop, OnLimit::Reverse] {
        let options = SimulationOptions { schedule: Schedule::Time { dt: 0.05, steps: 8 }, on_limit, configuration: None };
        let Ok(mut sim) = Simulation::new(&m, options) else { return };
        while let Ok(true) = sim.advance() {
            assert_finite(sim.state());
        }
    }
});
