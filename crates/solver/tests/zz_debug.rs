#![allow(clippy::unwrap_used)]
mod common;
use common::natural::{Natural, march};
use glam::DVec2;
use nbar_solver::*;
#[test]
fn dbg() {
    let text = std::env::var("DBG_JSON").unwrap();
    let m = Mechanism::from_json(&text).unwrap();
    let sketch = m.sketch.clone().unwrap();
    let nat = Natural::new(&sketch);
    let dt = std::f64::consts::TAU / 96.0;
    let steps: usize = std::env::var("DBG_STEPS").map(|s| s.parse().unwrap()).unwrap_or(3);
    let sub: usize = std::env::var("DBG_SUB").map(|s| s.parse().unwrap()).unwrap_or(1);
    let mut sim = Simulation::new(&m, SimulationOptions { schedule: Schedule::Time { dt: dt / sub as f64, steps: steps * sub }, ..Default::default() }).unwrap();
    let guess: Vec<DVec2> = sketch.joints.iter().map(|j| DVec2::new(j.x, j.y)).collect();
    let mut sol = nat.solve(sim.input(), &guess).unwrap();
    let mut t0 = 0.0;
    loop {
        let s = sim.state();
        if sim.step() % sub == 0 {
            println!("step {} t {:.4} conf {} | nbar {:?}", sim.step(), sim.time(), s.configuration, s.joints.iter().map(|j| (j.p, j.v)).collect::<Vec<_>>());
            println!("      natural {:?} cond {:e}", sol.p.iter().zip(&sol.v).collect::<Vec<_>>(), sol.cond);
        }
        if !sim.advance().unwrap() { break; }
        let t = sim.time();
        match march(&nat, &|t| m.input_at(t), &sol, t0, t, m.system.size()) { Some(s) => sol = s, None => { println!("natural stops"); break; } }
        t0 = t;
    }
    println!("{:?}", sim.events());
}
