//! The properties the fuzz targets check, one function each, shared by the targets (`#[path]`) and
//! by the solver's test that replays every reproducer in `fuzz/regressions` and `fuzz/artifacts`
//! (`crates/solver/tests/all/fuzz_replay.rs`). Each panics where its property fails.

use nbar_solver::{Mechanism, MechanismFile, OnLimit, Schedule, Simulation, SimulationOptions, State};

/// Any bytes: reading a mechanism file of either form returns a value or a typed error, and a file
/// that reads writes back to JSON that reads again to the same file.
pub fn parse(data: &[u8]) {
    if let Ok(file) = MechanismFile::from_bytes(data) {
        let text = file.to_json();
        let again = MechanismFile::from_json(&text).expect("a written file reads back");
        assert_eq!(again.to_json(), text);
    }
}

fn assert_finite(s: &State) {
    for v in &s.vectors {
        assert!(v.r.is_finite() && v.theta.is_finite() && v.v.is_finite());
        assert!(v.omega.is_finite() && v.a.is_finite() && v.alpha.is_finite());
    }
    for j in &s.joints {
        assert!(j.p.is_finite() && j.v.is_finite() && j.a.is_finite());
    }
}

/// Any bytes: parse → plan → initial solve → a few simulation steps (stopping and reversing at
/// limits). Nothing panics, and every state handed out is finite.
pub fn solve(data: &[u8]) {
    let Ok(m) = Mechanism::from_bytes(data) else {
        return;
    };
    let Ok(state) = m.initial_state() else { return };
    assert_finite(&state);
    if let Ok(configurations) = m.configurations(&m.initial_input()) {
        assert!(
            !configurations.is_empty(),
            "a mechanism that solves has a configuration"
        );
    }
    for on_limit in [OnLimit::Stop, OnLimit::Reverse] {
        let options = SimulationOptions {
            schedule: Schedule::Time { dt: 0.05, steps: 8 },
            on_limit,
            ..SimulationOptions::default()
        };
        let Ok(mut sim) = Simulation::new(&m, options) else {
            return;
        };
        while let Ok(true) = sim.advance() {
            assert_finite(sim.state());
        }
    }
}

fn same_pose(a: &Mechanism, sa: &State, b: &Mechanism, sb: &State) {
    let size = a.system().size();
    for (j, p) in a.system().joints.iter().zip(&sa.joints) {
        let k = b
            .system()
            .joint_index(&j.name)
            .expect("every joint survives the conversion");
        let q = sb.joints[k].p;
        assert!(
            (p.p - q).length() <= 1e-6 * size,
            "joint {}: {} vs {q}",
            j.name,
            p.p
        );
    }
}

/// Any bytes that make a mechanism: sketch → loop form → mechanism, and loop form → sketch →
/// mechanism, solve to the same joint positions (joints matched by name: the loop form lists them in
/// the order its vectors meet them).
pub fn convert(data: &[u8]) {
    let Ok(m) = Mechanism::from_bytes(data) else {
        return;
    };
    let Ok(s0) = m.initial_state() else { return };
    let loops = MechanismFile::Loops(m.to_loop_file()).to_json();
    let via_loops = Mechanism::from_json(&loops).expect("the loop form of a valid mechanism is valid");
    let s1 = via_loops
        .initial_state()
        .expect("the loop form solves like the original");
    same_pose(&m, &s0, &via_loops, &s1);
    if let Ok(sketch) = via_loops.to_sketch() {
        let text = MechanismFile::Sketch(sketch).to_json();
        let back = Mechanism::from_json(&text).expect("the sketch of a valid mechanism is valid");
        let s2 = back.initial_state().expect("the sketch solves like the original");
        same_pose(&m, &s0, &back, &s2);
    }
}
