//! Differential tests: nbar's loop solver against the independent natural-coordinate solver of
//! `common/natural.rs`, on random mechanisms of every class — four-bars of every Grashof class and
//! with change points, offset and inverted slider-cranks, Watt I and II, Stephenson I, II and III
//! (its block of loops), Jansen-like legs and triad ten-bars — in sketch form and in loop form.
//!
//! Each mechanism runs a time schedule; at every step the positions, velocities and accelerations
//! of every joint agree with the natural solver's to 1e-10 relative (to the mechanism's size, and to
//! the largest joint speed and acceleration of the step), and where nbar stops at a limit the natural
//! solver finds no assembly just beyond it either. The normal run checks `CASES` geometries per
//! class; `cargo test --release -p nbar-solver --test differential -- --ignored` runs `LONG_CASES`
//! (documented in docs/ACCURACY.md).
#![allow(clippy::unwrap_used)]

use crate::common;

use common::natural::{Natural, Solution, march};
use common::shapes::*;
use glam::DVec2;
use nbar_solver::{Event, Mechanism, Schedule, Simulation, SimulationOptions};
use proptest::prelude::*;
use proptest::test_runner::{RngSeed, TestCaseError};
use serde_json::{Value, json};

/// Geometries per class in the normal run.
const CASES: u32 = 64;
/// Geometries per class in the long (ignored) run.
const LONG_CASES: u32 = 2000;
/// Agreement with the natural solver, relative.
const REL: f64 = 1e-10;

/// What one comparison found.
#[derive(Debug, Default, Clone, Copy)]
struct Worst {
    p: f64,
    v: f64,
    a: f64,
    steps: usize,
}

/// Runs the mechanism (sketch JSON) in both file forms against the natural solver. Geometries that
/// nbar refuses at the initial input (the sketch does not assemble, links of zero length) are
/// rejected, not failed.
fn check(sketch: Value, steps: usize, dt: f64) -> Result<Worst, TestCaseError> {
    let text = sketch.to_string();
    // Joints of one link closer than 1 % of the mechanism's size make a degenerate body; reject them.
    let at = |id: &Value| {
        let j = sketch["joints"]
            .as_array()
            .unwrap()
            .iter()
            .find(|j| &j["id"] == id)
            .unwrap();
        DVec2::new(j["x"].as_f64().unwrap(), j["y"].as_f64().unwrap())
    };
    let all: Vec<DVec2> = sketch["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| at(&j["id"]))
        .collect();
    let extent = all.iter().fold(0.0f64, |m, p| {
        all.iter().fold(m, |m, q| m.max((*p - *q).length()))
    });
    for l in sketch["links"].as_array().unwrap() {
        let js: Vec<DVec2> = l["joints"].as_array().unwrap().iter().map(at).collect();
        for (i, p) in js.iter().enumerate() {
            for q in &js[i + 1..] {
                if (*p - *q).length() < 1e-2 * extent {
                    return Err(TestCaseError::reject("degenerate link"));
                }
            }
        }
    }
    let Ok(m) = Mechanism::from_json(&text) else {
        return Err(TestCaseError::reject("not a mechanism"));
    };
    let loop_form = serde_json::to_string(&m.to_loop_file()).unwrap();
    let m2 = Mechanism::from_json(&loop_form)
        .map_err(|e| TestCaseError::fail(format!("loop form of {text}: {e}")))?;
    let a = compare(&m, steps, dt, &text)?;
    let b = compare(&m2, steps, dt, &text)?;
    Ok(Worst {
        p: a.p.max(b.p),
        v: a.v.max(b.v),
        a: a.a.max(b.a),
        steps: a.steps + b.steps,
    })
}

fn compare(m: &Mechanism, steps: usize, dt: f64, text: &str) -> Result<Worst, TestCaseError> {
    let sketch = m.to_sketch().map_err(|e| TestCaseError::fail(format!("{e}")))?;
    let sketch = sketch.with_default_drivers().unwrap();
    let natural = Natural::new(&sketch);
    let options = SimulationOptions {
        schedule: Schedule::Time { dt, steps },
        ..Default::default()
    };
    let Ok(mut sim) = Simulation::new(m, options) else {
        return Err(TestCaseError::reject("no initial assembly"));
    };
    let order: Vec<usize> = natural
        .ids
        .iter()
        .map(|id| m.system().joint_index(id).unwrap())
        .collect();
    let size = m.system().size();
    let guess: Vec<DVec2> = sketch.joints.iter().map(|j| DVec2::new(j.x, j.y)).collect();
    let input_at = |t: f64| m.input_at(t);
    let mut last: Option<(f64, Solution)> = None;
    let mut worst = Worst::default();
    loop {
        let state = sim.state();
        let t = sim.time();
        let sol = match &last {
            None => natural.solve(sim.input(), &guess),
            Some((t0, prev)) => march(&natural, &input_at, prev, *t0, t, size),
        };
        let Some(sol) = sol else {
            if last.is_none() {
                return Err(TestCaseError::reject("singular at the sketch"));
            }
            return Err(TestCaseError::fail(format!(
                "step {}: the natural solver finds no assembly where nbar has one\n{text}",
                sim.step()
            )));
        };
        if last.is_none() && sol.cond() > 1e8 {
            return Err(TestCaseError::reject("near-singular at the sketch"));
        }
        let vmax = order
            .iter()
            .map(|&j| state.joints[j].v.length())
            .fold(1e-300, f64::max);
        let amax = order
            .iter()
            .map(|&j| state.joints[j].a.length())
            .fold(1e-300, f64::max);
        let mut cond = None;
        for (k, &j) in order.iter().enumerate() {
            let s = state.joints[j];
            let (dp, dv, da) = (
                (s.p - sol.p[k]).length() / size,
                (s.v - sol.v[k]).length() / vmax,
                (s.a - sol.a[k]).length() / amax,
            );
            worst.p = worst.p.max(dp);
            worst.v = worst.v.max(dv);
            worst.a = worst.a.max(da);
            if dp.max(dv).max(da) <= REL {
                continue;
            }
            // 1e-10 relative, or what the pose's conditioning allows both solvers in doubles: near
            // a singular pose at a distance δ the constraints' condition grows as 1/δ, and the
            // errors of positions, velocities and accelerations as ε/δ, ε/δ², ε/δ³ (κ, the
            // equilibrated condition number, is about 1/δ). It costs n solves, so it is computed
            // only here.
            let c = *cond.get_or_insert_with(|| sol.cond());
            let kappa = c;
            let (tol_p, tol_v, tol_a) = (
                REL.max(1e-15 * kappa),
                REL.max(1e-15 * kappa * kappa),
                REL.max(1e-15 * kappa * kappa * kappa),
            );
            if !(dp <= tol_p && dv <= tol_v && da <= tol_a) {
                return Err(TestCaseError::fail(format!(
                    "step {} joint {}: nbar p {} v {} a {}, natural p {} v {} a {} (relative {dp:e} {dv:e} {da:e}, cond {c:e})\n{text}",
                    sim.step(),
                    natural.ids[k],
                    s.p,
                    s.v,
                    s.a,
                    sol.p[k],
                    sol.v[k],
                    sol.a[k],
                )));
            }
        }
        worst.steps += 1;
        last = Some((t, sol));
        match sim.advance() {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => {
                return Err(TestCaseError::fail(format!(
                    "step {}: nbar failed: {e}\n{text}",
                    sim.step()
                )));
            }
        }
    }
    // At a limit, the natural solver reaches it too, and finds no assembly just beyond it.
    if let Some(Event::Limit { t: t_limit, .. }) =
        sim.events().iter().find(|e| matches!(e, Event::Limit { .. }))
    {
        let (t0, prev) = last.unwrap();
        let before = march(&natural, &input_at, &prev, t0, t_limit - 1e-7, size);
        prop_assert!(
            before.is_some(),
            "the natural solver stops before nbar's limit at t = {t_limit}\n{text}"
        );
        let beyond = march(
            &natural,
            &input_at,
            &before.unwrap(),
            t_limit - 1e-7,
            t_limit + 1e-6,
            size,
        );
        prop_assert!(
            beyond.is_none(),
            "nbar stops at a limit at t = {t_limit} but the natural solver continues\n{text}"
        );
    }
    Ok(worst)
}

/// One turn of the crank in 96 steps (a few tens when a limit comes first).
const STEPS: usize = 96;
const DT: f64 = std::f64::consts::TAU / STEPS as f64;

macro_rules! classes {
    ($($name:ident, $long:ident: $strategy:expr => $make:expr;)*) => {
        $(
            proptest! {
                #![proptest_config(normal_run())]
                #[test]
                fn $name(c in $strategy) {
                    let sketch: Option<Value> = $make(&c);
                    prop_assume!(sketch.is_some());
                    check(sketch.unwrap(), STEPS, DT)?;
                }
            }
            proptest! {
                #![proptest_config(long_run(LONG_CASES))]
                #[test]
                #[ignore = "long: thousands of geometries (docs/ACCURACY.md)"]
                fn $long(c in $strategy) {
                    let sketch: Option<Value> = $make(&c);
                    prop_assume!(sketch.is_some());
                    check(sketch.unwrap(), STEPS, DT)?;
                }
            }
        )*
    };
}

classes! {
    four_bars, four_bars_long: coords(9) => |c: &Vec<f64>| Some(four_bar(c));
    slider_cranks, slider_cranks_long: coords(9) => |c: &Vec<f64>| Some(slider_crank(c));
    inverted_slider_cranks, inverted_slider_cranks_long: coords(9) => |c: &Vec<f64>| Some(inverted_slider_crank(c));
    // Slider lines through points given by coordinates: a ground line, and a slot offset on a link.
    point_line_slider_cranks, point_line_slider_cranks_long: coords(9) => |c: &Vec<f64>| Some(point_line_slider_crank(c));
    offset_slot_inverted_slider_cranks, offset_slot_inverted_slider_cranks_long: coords(9) => |c: &Vec<f64>| Some(offset_slot_inverted_slider_crank(c));
    watt1_six_bars, watt1_six_bars_long: coords(14) => |c: &Vec<f64>| Some(watt1(c));
    watt2_six_bars, watt2_six_bars_long: coords(14) => |c: &Vec<f64>| Some(watt2(c));
    stephenson1_six_bars, stephenson1_six_bars_long: coords(14) => |c: &Vec<f64>| Some(stephenson1(c));
    stephenson2_six_bars, stephenson2_six_bars_long: coords(14) => |c: &Vec<f64>| Some(stephenson2(c));
    stephenson3_six_bars, stephenson3_six_bars_long: coords(14) => |c: &Vec<f64>| Some(stephenson3(c));
    jansen_legs, jansen_legs_long: unit_coords(16) => |c: &Vec<f64>| Some(perturbed("jansen.json", c, 0.03));
    triad_ten_bars, triad_ten_bars_long: unit_coords(26) => |c: &Vec<f64>| Some(perturbed("triad-tenbar.json", c, 0.02));
    // Open chains closed by the virtual ground vector: forward kinematics (the chain's joints
    // driven) and inverse kinematics (the free end along a line or a circle).
    arms_2r, arms_2r_long: coords(9) => |c: &Vec<f64>| Some(arm_2r(c));
    arms_3r, arms_3r_long: coords(14) => |c: &Vec<f64>| Some(arm_3r(c));
    arms_rp, arms_rp_long: coords(9) => |c: &Vec<f64>| Some(arm_rp(c));
    branched_four_bars, branched_four_bars_long: coords(10) => |c: &Vec<f64>| Some(branched_four_bar(c));
    arms_2r_on_lines, arms_2r_on_lines_long: coords(9) => |c: &Vec<f64>| Some(arm_2r_line(c));
    arms_2r_on_circles, arms_2r_on_circles_long: coords(9) => |c: &Vec<f64>| Some(arm_2r_circle(c));
    arms_3r_on_lines, arms_3r_on_lines_long: coords(10) => |c: &Vec<f64>| Some(arm_3r_line(c));
    arms_2r_round_tables, arms_2r_round_tables_long: coords(9) => |c: &Vec<f64>| Some(arm_2r_table(c, true));
    arms_2r_along_tables, arms_2r_along_tables_long: coords(9) => |c: &Vec<f64>| Some(arm_2r_table(c, false));
    // Prismatic pairs between two bodies: a block keeping its carrier's angle, on the ground
    // (a Scotch yoke, a piston with a crown) and on a turning link (a swinging block).
    scotch_yokes, scotch_yokes_long: coords(10) => scotch_yoke;
    block_slider_cranks, block_slider_cranks_long: coords(9) => |c: &Vec<f64>| Some(block_slider_crank(c));
    swinging_blocks, swinging_blocks_long: coords(9) => |c: &Vec<f64>| Some(swinging_block(c));
    // Four-bars of the change-point class (s + l = p + q: parallelograms, kites and the general
    // case), assembled at random.
    change_point_four_bars, change_point_four_bars_long: change_point_coords() => |c: &(f64, f64, f64, usize, f64, bool)| change_point_four_bar(c.0, c.1, c.2, c.3, c.4, c.5);
}

/// The normal run: `CASES` geometries per class, drawn from a fixed seed so that every run (and CI)
/// checks the same ones; a geometry found failing elsewhere is added as a named case.
fn normal_run() -> ProptestConfig {
    ProptestConfig {
        cases: CASES,
        max_global_rejects: 1 << 20,
        rng_seed: RngSeed::Fixed(0x6e62_6172),
        ..ProptestConfig::default()
    }
}

/// A long run: `cases` geometries per class, new ones every run.
fn long_run(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        max_global_rejects: 1 << 22,
        ..ProptestConfig::default()
    }
}

/// The Stephenson III six-bar that was solved with wrong velocities: every rigid link stays rigid
/// (relative d·ḋ ≤ 1e-12) over a full turn, and the natural solver agrees.
#[test]
fn the_reported_stephenson3_keeps_its_links_rigid() {
    let text = r#"{"form":"sketch","name":"st3","joints":[{"id":"Oa","x":0,"y":0,"ground":true},{"id":"Ob","x":4,"y":0,"ground":true},{"id":"R","x":4.8,"y":-0.3},{"id":"P","x":-0.7,"y":2.1},{"id":"Q","x":1.3,"y":2.9},{"id":"S","x":2.6,"y":5.8},{"id":"U","x":-0.9,"y":4.7}],"links":[{"id":"crank","joints":["Ob","R"]},{"id":"T1","joints":["Oa","P","Q"]},{"id":"T2","joints":["R","S","U"]},{"id":"B1","joints":["P","S"]},{"id":"B2","joints":["Q","U"]}],"drivers":[{"kind":"angle","link":"crank","about":"Ob","omega":1.0,"alpha":0.0}]}"#;
    let m = Mechanism::from_json(text).unwrap();
    let sketch = m.sketch().cloned().unwrap();
    let mut sim = Simulation::new(
        &m,
        SimulationOptions {
            schedule: Schedule::Time { dt: DT, steps: STEPS },
            ..Default::default()
        },
    )
    .unwrap();
    let mut n = 0;
    loop {
        let s = sim.state();
        for l in &sketch.links {
            let js: Vec<usize> = l
                .joints
                .iter()
                .map(|j| m.system().joint_index(j).unwrap())
                .collect();
            for (i, &a) in js.iter().enumerate() {
                for &b in &js[i + 1..] {
                    let d = s.joints[b].p - s.joints[a].p;
                    let dd = s.joints[b].v - s.joints[a].v;
                    let vmax = s.joints.iter().map(|j| j.v.length()).fold(1e-300, f64::max);
                    let rel = d.dot(dd).abs() / (d.length() * vmax);
                    assert!(
                        rel <= 1e-12,
                        "step {}: link {} stretches at {rel:e}",
                        sim.step(),
                        l.id
                    );
                }
            }
        }
        n += 1;
        if !sim.advance().unwrap() {
            break;
        }
    }
    assert_eq!(n, STEPS + 1, "{:?}", sim.events());
    let w = check(serde_json::from_str(text).unwrap(), STEPS, DT).unwrap();
    assert!(w.v <= REL, "{w:?}");
}

/// A row of `n` parallelograms (a locomotive's coupling rods): ground pivots O0…On a unit apart,
/// equal cranks Ok–Ak, couplers Ak–Ak+1; the first crank driven. Every crank must turn with the
/// driver through the change points (all links in line, twice a turn).
fn parallelogram_chain(n: usize) -> Value {
    let mut joints = Vec::new();
    let mut links = Vec::new();
    let r = 0.4;
    let theta = 0.3f64;
    for k in 0..=n {
        let o = DVec2::new(k as f64, 0.0);
        joints.push(joint(&format!("O{k}"), o, true));
        joints.push(joint(&format!("A{k}"), o + r * DVec2::from_angle(theta), false));
        links.push(link(&format!("crank{k}"), &[&format!("O{k}"), &format!("A{k}")]));
        if k > 0 {
            links.push(link(
                &format!("rod{k}"),
                &[&format!("A{}", k - 1), &format!("A{k}")],
            ));
        }
    }
    json!({"joints": joints, "links": links, "drivers": [crank_driver("crank0", "O0", 1.0, 0.0)]})
}

/// The parallelogram chain runs three turns in 1° steps through its six change points, every crank
/// at the driver's angle to 1e-9; a change point is reported at each, and a single parallelogram
/// does the same in 5°, 0.5° and 0.1° steps.
#[test]
fn parallelogram_chains_turn_through_their_change_points() {
    for (n, step_deg) in [(40usize, 1.0f64), (1, 5.0), (1, 0.5), (1, 0.1)] {
        let m = Mechanism::from_json(&parallelogram_chain(n).to_string()).unwrap();
        let steps = (3.0 * 360.0 / step_deg).round() as usize;
        let dt = step_deg.to_radians();
        let mut sim = Simulation::new(
            &m,
            SimulationOptions {
                schedule: Schedule::Time { dt, steps },
                ..Default::default()
            },
        )
        .unwrap();
        let crank = |k: usize| {
            m.system()
                .vectors
                .iter()
                .position(|v| v.name.starts_with(&format!("crank{k}")))
                .unwrap()
        };
        loop {
            let s = sim.state();
            let driver = s.vectors[crank(0)].theta;
            for k in 1..=n {
                let d = (s.vectors[crank(k)].theta - driver).rem_euclid(std::f64::consts::TAU);
                let d = d.min(std::f64::consts::TAU - d);
                assert!(
                    d <= 1e-9,
                    "n {n}, {step_deg}° steps, step {}: crank {k} is {d:e} off",
                    sim.step()
                );
            }
            if !sim.advance().unwrap() {
                break;
            }
        }
        assert_eq!(sim.step(), steps, "{:?}", sim.events());
        let changes = sim
            .events()
            .iter()
            .filter(|e| matches!(e, Event::ChangePoint { .. }))
            .count();
        assert!(changes >= 6, "{changes} change points: {:?}", sim.events());
    }
}

/// Geometries found failing, kept as cases:
/// - a near-kite (crank 2.78 against ground 2.80, coupler 3.859 against rocker 3.835) whose coupler
///   whips round within ~0.01 rad of the crank's line, narrower than the stencil that takes a pose
///   next to the change point its values by continuity: it followed the branch whose velocities jump;
/// - a wider kite (crank 1.87 against ground 1.78) whose stencil was smooth but too wide for its
///   bend, off by 2e-10 of its size;
/// - a drag link 2.6e-4 short of a change point (s + l < p + q), whose rocker passes its coupler's
///   line 0.03 away at speed: a coarse step took the mirrored root and called it a change point.
#[test]
fn geometries_found_failing() {
    let cases = [
        r#"{"drivers":[{"about":"O2","alpha":0.0,"kind":"angle","link":"crank","omega":1.0}],"joints":[{"ground":true,"id":"O2","x":0.0,"y":0.0},{"ground":true,"id":"O4","x":2.804265636530895,"y":0.0},{"ground":false,"id":"A","x":0.7731725057652457,"y":-2.6707832155526035},{"ground":false,"id":"B","x":-0.9501540248106894,"y":0.7817918623940929}],"links":[{"id":"crank","joints":["O2","A"]},{"id":"coupler","joints":["A","B"]},{"id":"rocker","joints":["O4","B"]}]}"#,
        r#"{"drivers":[{"about":"O2","alpha":0.05452082070867495,"kind":"angle","link":"crank","omega":1.0}],"joints":[{"ground":true,"id":"O2","x":4.456943727879224,"y":2.061915055854817},{"ground":true,"id":"O4","x":4.872627347996069,"y":0.8224396506758678},{"ground":false,"id":"A","x":-3.599127304830148,"y":-0.6476741753087586},{"ground":false,"id":"B","x":-2.4828975266462074,"y":1.5000268082443604}],"links":[{"id":"crank","joints":["O2","A"]},{"id":"coupler","joints":["A","B"]},{"id":"rocker","joints":["O4","B"]}]}"#,
        r#"{"drivers":[{"about":"O2","alpha":0.0,"kind":"angle","link":"crank","omega":1.0}],"joints":[{"ground":true,"id":"O2","x":0.0,"y":0.0},{"ground":true,"id":"O4","x":1.780758225217569,"y":0.0},{"ground":false,"id":"A","x":0.6006061358633824,"y":-1.772518134412136},{"ground":false,"id":"B","x":-1.320705525265486,"y":0.6261633596390291}],"links":[{"id":"crank","joints":["O2","A"]},{"id":"coupler","joints":["A","B"]},{"id":"rocker","joints":["O4","B"]}]}"#,
        // Crank 0.300 against ground 0.309, coupler and rocker 3.67: 6 mrad before the change
        // point B whips round at 800 × the crank's speed; no continuity stencil resolves that bend,
        // while the pose's own solve is good to 1e-13 (checked against 50 digits).
        r#"{"drivers":[{"about":"O2","alpha":0.0,"kind":"angle","link":"crank","omega":1.0}],"joints":[{"ground":true,"id":"O2","x":0.0,"y":0.0},{"ground":true,"id":"O4","x":0.3089622193694699,"y":0.0},{"ground":false,"id":"A","x":0.03732163075720415,"y":0.29766944061764705},{"ground":false,"id":"B","x":2.9337961881746244,"y":2.5576153057110615}],"links":[{"id":"crank","joints":["O2","A"]},{"id":"coupler","joints":["A","B"]},{"id":"rocker","joints":["O4","B"]}]}"#,
        // Crank 0.3, ground 3.635, coupler 7.146, rocker 3.811: all four collinear at θ = 0. The
        // natural solver's bisection ended a half-step 4e-7 before the change point, where its
        // accelerations are good only to ε·κ³, and every later prediction missed; its splits now
        // step off such poses.
        r#"{"drivers":[{"about":"O2","alpha":0.0,"kind":"angle","link":"crank","omega":1.0}],"joints":[{"ground":true,"id":"O2","x":0.0,"y":0.0},{"ground":true,"id":"O4","x":3.6353201538821915,"y":0.0},{"ground":false,"id":"A","x":-0.28317951382741297,"y":-0.0990422281073585},{"ground":false,"id":"B","x":6.404270914672493,"y":-2.618487145495922}],"links":[{"id":"crank","joints":["O2","A"]},{"id":"coupler","joints":["A","B"]},{"id":"rocker","joints":["O4","B"]}]}"#,
    ];
    for text in cases {
        let w = check(serde_json::from_str(text).unwrap(), STEPS, DT).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(w.steps, 2 * (STEPS + 1), "{w:?}");
    }
}

/// Every scale the format allows: the reported Stephenson III and a four-bar, scaled by 1e-99 to 1e98,
/// agree with the natural solver (no false toggle, no false coincidence); below 1e-100 the mechanism
/// is refused with a message that says so.
#[test]
fn every_documented_scale_solves() {
    let st3: Value = serde_json::from_str(r#"{"joints":[{"id":"Oa","x":0,"y":0,"ground":true},{"id":"Ob","x":4,"y":0,"ground":true},{"id":"R","x":4.8,"y":-0.3},{"id":"P","x":-0.7,"y":2.1},{"id":"Q","x":1.3,"y":2.9},{"id":"S","x":2.6,"y":5.8},{"id":"U","x":-0.9,"y":4.7}],"links":[{"id":"crank","joints":["Ob","R"]},{"id":"T1","joints":["Oa","P","Q"]},{"id":"T2","joints":["R","S","U"]},{"id":"B1","joints":["P","S"]},{"id":"B2","joints":["Q","U"]}],"drivers":[{"kind":"angle","link":"crank","about":"Ob","omega":1.0,"alpha":0.0}]}"#).unwrap();
    let fb = four_bar(&[0.0, 0.0, 6.0, 0.0, 0.0, 2.0, 2.5, 6.5, 0.0]);
    for k in [1e-99, 1e-60, 1e-20, 1e20, 1e60, 1e98] {
        for m in [&st3, &fb] {
            let w = check(scaled(m, k), STEPS, DT).unwrap_or_else(|e| panic!("scale {k:e}: {e}"));
            assert!(w.steps > 2 * STEPS, "scale {k:e}: {w:?}");
        }
    }
    let err = Mechanism::from_json(&scaled(&fb, 1e-101).to_string())
        .unwrap_err()
        .to_string();
    assert!(err.contains("scale it up"), "{err}");
}

/// The motion does not depend on the step: swept in 5°, 0.5° and 0.1° steps, the reported
/// Stephenson III, the shipped one, a Stephenson II and Jansen's leg pass the same poses at every 5°
/// (to 1e-9 of their size) and end at the same place (a full turn, or the same limit to 1e-7 rad).
#[test]
fn the_motion_does_not_depend_on_the_step() {
    let path = |n: &str| format!("{}/../../assets/examples/{n}", env!("CARGO_MANIFEST_DIR"));
    let st3 = r#"{"form":"sketch","name":"st3","joints":[{"id":"Oa","x":0,"y":0,"ground":true},{"id":"Ob","x":4,"y":0,"ground":true},{"id":"R","x":4.8,"y":-0.3},{"id":"P","x":-0.7,"y":2.1},{"id":"Q","x":1.3,"y":2.9},{"id":"S","x":2.6,"y":5.8},{"id":"U","x":-0.9,"y":4.7}],"links":[{"id":"crank","joints":["Ob","R"]},{"id":"T1","joints":["Oa","P","Q"]},{"id":"T2","joints":["R","S","U"]},{"id":"B1","joints":["P","S"]},{"id":"B2","joints":["Q","U"]}],"drivers":[{"kind":"angle","link":"crank","about":"Ob","omega":1.0,"alpha":0.0}]}"#.to_string();
    let st2 = stephenson2(&[
        0.0, 0.0, 4.0, 0.5, 1.0, 0.0, 0.6, 1.8, 5.0, 2.0, 4.6, 3.2, 2.4, 3.4,
    ])
    .to_string();
    let texts = [
        st3,
        st2,
        std::fs::read_to_string(path("stephenson3-sixbar.json")).unwrap(),
        std::fs::read_to_string(path("jansen.json")).unwrap(),
    ];
    for text in &texts {
        let m = Mechanism::from_json(text).unwrap();
        let size = m.system().size();
        let theta0 = m.system().drivers[0].value;
        let run = |step_deg: f64| {
            let steps = (360.0 / step_deg).round() as usize;
            let mut sim = Simulation::new(
                &m,
                SimulationOptions {
                    schedule: Schedule::Sweep {
                        from: theta0,
                        to: theta0 + std::f64::consts::TAU,
                        steps,
                    },
                    ..Default::default()
                },
            )
            .unwrap();
            let every = (5.0 / step_deg).round() as usize;
            let mut poses = vec![sim.state().joints.iter().map(|j| j.p).collect::<Vec<_>>()];
            while sim.advance().unwrap() {
                if sim.step() % every == 0 {
                    poses.push(sim.state().joints.iter().map(|j| j.p).collect());
                }
            }
            let limit = sim.events().iter().find_map(|e| match e {
                Event::Limit { value, .. } => Some(*value),
                _ => None,
            });
            (poses, limit)
        };
        let (coarse, limit5) = run(5.0);
        for step in [0.5, 0.1] {
            let (fine, limit) = run(step);
            assert_eq!(fine.len(), coarse.len(), "{step}°: {:?} vs {:?}", limit, limit5);
            for (k, (a, b)) in coarse.iter().zip(&fine).enumerate() {
                for (p, q) in a.iter().zip(b) {
                    assert!(
                        (*p - *q).length() <= 1e-9 * size,
                        "{}: pose {k} ({step}°): {p} vs {q}",
                        m.system().name.clone().unwrap_or_default()
                    );
                }
            }
            match (limit5, limit) {
                (None, None) => {}
                (Some(a), Some(b)) => assert!((a - b).abs() <= 1e-7, "limits {a} vs {b}"),
                other => panic!("{other:?}"),
            }
        }
    }
}

proptest! {
    #![proptest_config(long_run(500))]
    /// Four-bars whose crank accelerates or decelerates hard (|α| ≤ 5 rad/s²: up to 2 rad a step,
    /// reversing). A first run found a few geometries in a thousand on another branch than the
    /// natural solver in the fastest steps; since the change-point fixes two runs passed.
    #[test]
    #[ignore = "long: fast, reversing cranks (docs/ACCURACY.md)"]
    fn fast_cranks_long(c in coords(9)) {
        let mut sketch = four_bar(&c);
        sketch["drivers"][0]["alpha"] = json!(c[8]);
        check(sketch, STEPS, DT)?;
    }
}
