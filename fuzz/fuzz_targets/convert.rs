//! Any bytes that make a mechanism: sketch → loop form → mechanism, and loop form → sketch →
//! mechanism, solve to the same joint positions.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nbar_solver::{Mechanism, MechanismFile};

fuzz_target!(|data: &[u8]| {
    let Ok(m) = Mechanism::from_bytes(data) else { return };
    let Ok(s0) = m.initial_state() else { return };
    let size = m.system.size();
    let loops = MechanismFile::Loops(m.to_loop_file()).to_json();
    let via_loops = Mechanism::from_json(&loops).expect("the loop form of a valid mechanism is valid");
    let s1 = via_loops.initial_state().expect("the loop form solves like the original");
    for (a, b) in s0.joints.iter().zip(&s1.joints) {
        assert!((a.p - b.p).length() <= 1e-6 * size, "{} vs {}", a.p, b.p);
    }
    if let Ok(sketch) = via_loops.to_sketch() {
        let text = MechanismFile::Sketch(sketch).to_json();
        let back = Mechanism::from_json(&text).expect("the sketch of a valid mechanism is valid");
        let s2 = back.initial_state().expect("the sketch solves like the original");
        for (a, b) in s0.joints.iter().zip(&s2.joints) {
            assert!((a.p - b.p).length() <= 1e-6 * size, "{} vs {}", a.p, b.p);
        }
    }
});
