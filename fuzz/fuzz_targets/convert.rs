//! Any bytes that make a mechanism: sketch → loop form → mechanism, and loop form → sketch →
//! mechanism, solve to the same joint positions (joints matched by name: the loop form lists them in
//! the order its vectors meet them).
#![no_main]

use libfuzzer_sys::fuzz_target;
use nbar_solver::{Mechanism, MechanismFile, State};

fn same_pose(a: &Mechanism, sa: &State, b: &Mechanism, sb: &State) {
    let size = a.system.size();
    for (j, p) in a.system.joints.iter().zip(&sa.joints) {
        let k = b.system.joint_index(&j.name).expect("every joint survives the conversion");
        let q = sb.joints[k].p;
        assert!((p.p - q).length() <= 1e-6 * size, "joint {}: {} vs {q}", j.name, p.p);
    }
}

fuzz_target!(|data: &[u8]| {
    let Ok(m) = Mechanism::from_bytes(data) else { return };
    let Ok(s0) = m.initial_state() else { return };
    let loops = MechanismFile::Loops(m.to_loop_file()).to_json();
    let via_loops = Mechanism::from_json(&loops).expect("the loop form of a valid mechanism is valid");
    let s1 = via_loops.initial_state().expect("the loop form solves like the original");
    same_pose(&m, &s0, &via_loops, &s1);
    if let Ok(sketch) = via_loops.to_sketch() {
        let text = MechanismFile::Sketch(sketch).to_json();
        let back = Mechanism::from_json(&text).expect("the sketch of a valid mechanism is valid");
        let s2 = back.initial_state().expect("the sketch solves like the original");
        same_pose(&m, &s0, &back, &s2);
    }
});
