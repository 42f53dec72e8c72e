//! Forces on the loop solution, against identities and closed forms derived separately: the power
//! balance at every step of random mechanisms with masses, gravity, loads, springs and dampers (the
//! drivers' power equals d(KE)/dt minus the power of gravity, loads, springs and dampers: ideal
//! joints do no work);
//! the static slider-crank torque T = F·r·sin(θ + φ)/cos φ; the four-bar's static torque ratio from
//! its instant centres (T_in/T_out = ω_out/ω_in, positions only); and every body's Newton–Euler
//! equations rebuilt from the reported pin forces.
#![allow(clippy::unwrap_used)]

use crate::common;

use common::lagrange::Lagrange;
use common::natural::Natural;
use common::shapes::*;
use glam::DVec2;
use nbar_solver::forces::{
    Attachment, DamperSpec, Dynamics, ForcePlan, Forces, LoadFrame, LoadSpec, MassSpec, SpringSpec,
};
use nbar_solver::{Mechanism, OnLimit, Schedule, Simulation, SimulationOptions};
use proptest::prelude::*;
use proptest::test_runner::{RngSeed, TestCaseError};
use serde_json::Value;

/// Masses on every link (random, 0.5–2; every other link with its centre of mass off its joints'
/// centroid and its inertia given), gravity; a force at the last joint scaled by a time table; a
/// force at a point of the first link, turning with it; a torque on the last link; a spring from a
/// fixed point to a point of the last link and one from the first ground joint to the last moving
/// joint; a force at the first moving joint turning with the first link; a linear damper between two moving joints and a rotational one between the first link
/// and the ground; a force along every slider against its travel.
fn loaded(m: &Mechanism, c: &[f64]) -> Dynamics {
    let bodies: Vec<_> = (m.system().bodies().into_iter())
        .filter(|b| b.name != "ground" && b.joints.len() >= 2)
        .filter(|b| {
            !b.reference.is_some_and(|r| {
                matches!(
                    m.system().vectors[r].role,
                    nbar_solver::system::Role::Extensible { .. }
                )
            })
        })
        .collect();
    let links: Vec<String> = bodies.iter().map(|b| b.name.clone()).collect();
    let seed = |j: usize| m.system().joints[j].seed;
    // A point of a body: off its first joint toward its second, and to the side.
    let point_of = |b: &nbar_solver::Body, k: f64| {
        let (p, q) = (seed(b.joints[0]), seed(b.joints[1]));
        let d = q - p;
        (p + 0.4 * d + DVec2::new(-d.y, d.x) * (0.2 * k)).to_array()
    };
    let moving: Vec<usize> = (0..m.system().joints.len())
        .filter(|&j| !m.system().joints[j].ground)
        .collect();
    let ground = (0..m.system().joints.len())
        .find(|&j| m.system().joints[j].ground)
        .unwrap();
    let last = *moving.last().unwrap();
    let name = |j: usize| m.system().joints[j].name.clone();
    let (first, final_body) = (&bodies[0], bodies.last().unwrap());
    let mut loads = vec![
        LoadSpec {
            joint: Some(name(last)),
            force: Some([c[1], 2.0 * c[2]]),
            time_table: Some(vec![[0.0, 1.0], [1.0, 0.5 + c[5].abs()], [3.0, -0.5], [9.0, 2.0]]),
            ..LoadSpec::default()
        },
        LoadSpec {
            link: Some(first.name.clone()),
            point: Some(point_of(first, c[6])),
            force: Some([c[7], c[8]]),
            frame: Some(LoadFrame::Link),
            ..LoadSpec::default()
        },
        LoadSpec {
            link: links.last().cloned(),
            torque: Some(0.5 * c[3]),
            ..LoadSpec::default()
        },
        // At a joint, turning with a link.
        LoadSpec {
            joint: Some(name(moving[0])),
            link: Some(first.name.clone()),
            force: Some([0.5 * c[0], -c[4]]),
            frame: Some(LoadFrame::Link),
            ..LoadSpec::default()
        },
    ];
    for v in &m.system().vectors {
        if let nbar_solver::system::Role::Slider { slider, .. } = &v.role {
            let r = v.seed_r.abs().max(1.0);
            loads.push(LoadSpec {
                slider: Some(slider.clone()),
                along_table: Some(vec![
                    [-r, 3.0],
                    [0.0, -c[2]],
                    [0.5 * r, 1.0 + c[4]],
                    [2.0 * r, -2.0],
                ]),
                ..LoadSpec::default()
            });
        }
    }
    let mut dampers = vec![DamperSpec {
        id: "rot".into(),
        from: None,
        to: None,
        links: Some([first.name.clone(), "ground".into()]),
        coefficient: 0.3 + 0.1 * c[4].abs(),
    }];
    if moving.len() >= 2 {
        dampers.push(DamperSpec {
            id: "lin".into(),
            from: Some(name(moving[0]).as_str().into()),
            to: Some(name(last).as_str().into()),
            links: None,
            coefficient: 0.2 + 0.1 * c[3].abs(),
        });
    }
    Dynamics {
        gravity: Some([0.3 * c[0], -9.81]),
        masses: (bodies.iter().enumerate())
            .map(|(k, b)| MassSpec {
                link: b.name.clone(),
                mass: 0.5 + 0.15 * (c[k % c.len()].abs()),
                com: (k % 2 == 1).then(|| point_of(b, -c[(k + 1) % c.len()])),
                // Plates' defaults are tested on their own (`a_triangle_plate_has_its_polar_moment`).
                inertia: (k % 2 == 1 || b.joints.len() > 2).then(|| 0.1 + 0.05 * c[(k + 2) % c.len()].abs()),
            })
            .collect(),
        loads,
        springs: vec![
            SpringSpec {
                id: "k".into(),
                from: name(ground).as_str().into(),
                to: name(last).as_str().into(),
                stiffness: 3.0 + c[4].abs(),
                free_length: None,
            },
            SpringSpec {
                id: "k2".into(),
                from: Attachment::Point {
                    link: "ground".into(),
                    at: [c[0], c[1] + 5.0],
                },
                to: Attachment::Point {
                    link: final_body.name.clone(),
                    at: point_of(final_body, 0.5),
                },
                stiffness: 1.0 + c[6].abs(),
                free_length: Some(0.5),
            },
        ],
        dampers,
        output: None,
    }
}

/// A simulation of one turn of the crank in `steps` steps, turning back at a limit (a rocking
/// input then runs the whole schedule too) or stopping there; a mechanism with no assembly is
/// rejected.
fn one_turn(m: &Mechanism, steps: usize, on_limit: OnLimit) -> Result<Simulation<'_>, TestCaseError> {
    let options = SimulationOptions {
        schedule: Schedule::Time {
            dt: std::f64::consts::TAU / steps as f64,
            steps,
        },
        on_limit,
        ..Default::default()
    };
    Simulation::new(m, options).map_err(|_| TestCaseError::reject("no assembly"))
}

/// The power balance over a turn, turning back at limits: |P_in − P_needed| ≤ 1e-9 of the largest
/// power term.
fn power_balance(sketch: Value, c: &[f64]) -> Result<(), TestCaseError> {
    power_balance_on(sketch, c, OnLimit::Reverse)
}

/// [`power_balance`], doing `on_limit` at a limit.
fn power_balance_on(sketch: Value, c: &[f64], on_limit: OnLimit) -> Result<(), TestCaseError> {
    let Ok(m) = Mechanism::from_json(&sketch.to_string()) else {
        return Err(TestCaseError::reject("not a mechanism"));
    };
    let dynamics = loaded(&m, c);
    let plan = ForcePlan::new(m.system(), &dynamics, true)
        .map_err(|e| TestCaseError::fail(format!("{e}\n{sketch}")))?;
    let mut sim = one_turn(&m, 96, on_limit)?;
    let mut f = Forces::default();
    let (mut solved, mut steps) = (0, 0);
    loop {
        let s = sim.state();
        steps += 1;
        if plan.solve(m.system(), s, sim.time(), &mut f).is_ok() {
            solved += 1;
            let need = plan.power_needed(s, m.system(), sim.time());
            let scale = f.input_power.abs().max(need.abs()).max(1e-6);
            prop_assert!(
                (f.input_power - need).abs() <= 1e-9 * scale,
                "step {}: driver power {} vs {} needed\n{sketch}",
                sim.step(),
                f.input_power,
                need
            );
        }
        match sim.advance() {
            Ok(true) => {}
            _ => break,
        }
    }
    // Singular only at dead centres: nearly every step solves.
    prop_assert!(
        solved * 10 >= steps * 9,
        "{solved} of {steps} steps solved\n{sketch}"
    );
    Ok(())
}

/// The forces against the independent solver (body coordinates and Lagrange multipliers, its
/// kinematics from the natural-coordinate solver) over a turn, turning back at limits: every
/// driver's torque, every pin's
/// force on every body, every slider's normal force and moment agree to 1e-9 of the largest force
/// (moments over the mechanism's size), at every step both solve.
fn agrees_with_lagrange(sketch: Value, c: &[f64]) -> Result<(), TestCaseError> {
    agrees_with_lagrange_on(sketch, c, OnLimit::Reverse)
}

/// [`agrees_with_lagrange`], doing `on_limit` at a limit.
fn agrees_with_lagrange_on(sketch: Value, c: &[f64], on_limit: OnLimit) -> Result<(), TestCaseError> {
    let Ok(m) = Mechanism::from_json(&sketch.to_string()) else {
        return Err(TestCaseError::reject("not a mechanism"));
    };
    let dynamics = loaded(&m, c);
    let plan = ForcePlan::new(m.system(), &dynamics, true)
        .map_err(|e| TestCaseError::fail(format!("{e}\n{sketch}")))?;
    let sk = m.to_sketch().unwrap().with_default_drivers().unwrap();
    let natural = Natural::new(&sk);
    let lagrange = Lagrange::new(&sk, &dynamics);
    let order: Vec<usize> = (natural.ids.iter())
        .map(|id| m.system().joint_index(id).unwrap())
        .collect();
    let mut sim = one_turn(&m, 48, on_limit)?;
    let size = m.system().size();
    let mut f = Forces::default();
    let (mut compared, mut steps) = (0, 0);
    let mut missed = [0; 4];
    loop {
        let (s, t) = (sim.state(), sim.time());
        steps += 1;
        let guess: Vec<DVec2> = order.iter().map(|&j| s.joints[j].p).collect();
        let sol = natural.solve(sim.input(), &guess);
        let ours = plan.solve(m.system(), s, t, &mut f);
        let want = sol.as_ref().and_then(|sol| lagrange.solve(sol, t, true));
        missed[0] += usize::from(sol.is_none());
        missed[1] += usize::from(ours.is_err());
        missed[2] += usize::from(sol.as_ref().is_some_and(|s| s.cond() >= 1e6));
        missed[3] += usize::from(want.is_none());
        if let (Some(sol), Ok(()), Some(want)) = (&sol, ours, want)
            && sol.cond() < 1e6
        {
            let big = (f.reactions.iter().map(|r| r.force.length()))
                .chain(f.efforts.iter().map(|e| e.abs() / size))
                .fold(1e-300, f64::max);
            let tol = 1e-9 * big;
            let natural_index = |j: usize| order.iter().position(|&k| k == j).unwrap();
            for &nbar_solver::forces::Reaction {
                joint: j,
                body,
                force,
            } in &f.reactions
            {
                let name = plan.body_name(body);
                let Some(w) = (want.pins.iter()).find(|(k, b, _)| *k == natural_index(j) && b == name) else {
                    return Err(TestCaseError::fail(format!(
                        "no pin {} on {name} in {:?}",
                        m.system().joints[j].name,
                        want.pins
                    )));
                };
                prop_assert!(
                    (force - w.2).length() <= tol,
                    "step {}: pin {} on {name}: {force} vs {} (of {big})\n{sketch}",
                    sim.step(),
                    m.system().joints[j].name,
                    w.2
                );
            }
            for (k, (mine, theirs)) in f.efforts.iter().zip(&want.efforts).enumerate() {
                prop_assert!(
                    (mine - theirs).abs() <= tol * size,
                    "step {}: driver {k}: {mine} vs {theirs}\n{sketch}",
                    sim.step()
                );
            }
            for &nbar_solver::forces::SliderForce {
                vector: k,
                normal: n,
                moment,
            } in &f.sliders
            {
                let nbar_solver::system::Role::Slider { slider, .. } = &m.system().vectors[k].role else {
                    unreachable!()
                };
                let w = want.sliders.iter().find(|(id, _, _)| id == slider).unwrap();
                let normal = n * DVec2::from_angle(s.vectors[k].theta).perp();
                prop_assert!(
                    (normal - w.1).length() <= tol,
                    "step {}: slider {slider}: N {normal} vs {}\n{sketch}",
                    sim.step(),
                    w.1
                );
                prop_assert!(
                    (moment - w.2).abs() <= tol * size,
                    "step {}: slider {slider}: M {moment} vs {}\n{sketch}",
                    sim.step(),
                    w.2
                );
            }
            compared += 1;
        }
        match sim.advance() {
            Ok(true) => {}
            _ => break,
        }
    }
    // Both singular only next to dead centres: nearly every step compares.
    prop_assert!(
        compared * 10 >= steps * 9,
        "{compared} of {steps} steps compared (missed: natural {}, nbar {}, ill-conditioned {}, Lagrange {})\n{sketch}",
        missed[0],
        missed[1],
        missed[2],
        missed[3]
    );
    Ok(())
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 32,
        max_global_rejects: 1 << 16,
        rng_seed: RngSeed::Fixed(0x666f_7263),
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]
    #[test]
    fn four_bars_balance_power(c in coords(9)) { power_balance(four_bar(&c), &c)?; }
    #[test]
    fn slider_cranks_balance_power(c in coords(9)) { power_balance(slider_crank(&c), &c)?; }
    #[test]
    fn inverted_slider_cranks_balance_power(c in coords(9)) { power_balance(inverted_slider_crank(&c), &c)?; }
    #[test]
    fn six_bars_balance_power(c in coords(14)) {
        power_balance_on(watt2(&c), &c, OnLimit::Reverse)?;
        // Turning back at its limits too: its coupled loops' Newton solves past a fold give up as
        // soon as no step lowers the residual.
        power_balance_on(stephenson3(&c), &c, OnLimit::Reverse)?;
    }
    #[test]
    fn jansen_legs_balance_power(c in unit_coords(16)) { power_balance(perturbed("jansen.json", &c, 0.02), &c)?; }
    #[test]
    fn scotch_yokes_balance_power(c in coords(10)) { if let Some(y) = scotch_yoke(&c) { power_balance(y, &c)?; } }
    #[test]
    fn open_arms_balance_power(c in coords(9)) { power_balance(arm_2r(&c), &c)?; }
    #[test]
    fn four_bars_agree_with_lagrange(c in coords(9)) { agrees_with_lagrange(four_bar(&c), &c)?; }
    #[test]
    fn slider_cranks_agree_with_lagrange(c in coords(9)) { agrees_with_lagrange(slider_crank(&c), &c)?; }
    #[test]
    fn inverted_slider_cranks_agree_with_lagrange(c in coords(9)) { agrees_with_lagrange(inverted_slider_crank(&c), &c)?; }
    #[test]
    fn block_sliders_agree_with_lagrange(c in coords(9)) { agrees_with_lagrange(block_slider_crank(&c), &c)?; agrees_with_lagrange(swinging_block(&c), &c)?; }
    #[test]
    fn six_bars_agree_with_lagrange(c in coords(14)) {
        agrees_with_lagrange_on(watt2(&c), &c, OnLimit::Reverse)?;
        // Turning back at its limits, as in `six_bars_balance_power`.
        agrees_with_lagrange_on(stephenson3(&c), &c, OnLimit::Reverse)?;
    }
    /// At the documented extreme scales (lengths 1e-6 and 1e6; the loads, masses and gravity as they
    /// are), the forces still agree with the independent solver and balance the power.
    #[test]
    fn four_bars_at_extreme_scales_agree_with_lagrange(c in coords(9), big in proptest::bool::ANY) {
        let scale = if big { 1e6 } else { 1e-6 };
        agrees_with_lagrange(scaled(&four_bar(&c), scale), &c)?;
        power_balance(scaled(&slider_crank(&c), scale), &c)?;
    }
    #[test]
    fn jansen_legs_agree_with_lagrange(c in unit_coords(16)) { agrees_with_lagrange(perturbed("jansen.json", &c, 0.02), &c)?; }
}

/// A static slider-crank (no masses): crank r at θ, rod l, slider on the x axis through the crank's
/// pivot, a force F pushing the slider back (−x). The crank torque holding it is
/// T = F·r·sin(θ + φ)/cos φ, with φ the rod's angle below the line (sin φ = r sin θ / l).
#[test]
fn the_static_slider_crank_torque_is_the_textbook_one() {
    let (r, l, f) = (1.0, 3.0, 10.0);
    for k in 1..36 {
        let th = (10.0 * k as f64).to_radians();
        let a = r * DVec2::from_angle(th);
        let xb = a.x + (l * l - a.y * a.y).sqrt();
        let text = serde_json::json!({
            "joints": [{"id": "O", "x": 0, "y": 0, "ground": true}, {"id": "A", "x": a.x, "y": a.y}, {"id": "B", "x": xb, "y": 0}],
            "links": [{"id": "crank", "joints": ["O", "A"]}, {"id": "rod", "joints": ["A", "B"]}],
            "sliders": [{"id": "s", "joint": "B", "on": "ground", "through": "O", "angle_deg": 0}],
            "drivers": [{"kind": "angle", "link": "crank", "about": "O", "omega": 1.0}],
        })
        .to_string();
        let m = Mechanism::from_json(&text).unwrap();
        let dynamics = Dynamics {
            loads: vec![LoadSpec {
                id: None,
                joint: Some("B".into()),
                force: Some([-f, 0.0]),
                ..LoadSpec::default()
            }],
            ..Dynamics::default()
        };
        let plan = ForcePlan::new(m.system(), &dynamics, false).unwrap();
        let mut out = Forces::default();
        plan.solve(m.system(), &m.initial_state().unwrap(), 0.0, &mut out)
            .unwrap();
        // The load turns the crank with F·r·sin(θ + φ)/cos φ counter-clockwise: the driver holds it
        // with the opposite.
        let phi = (r * th.sin() / l).asin();
        let want = -f * r * (th + phi).sin() / phi.cos();
        assert!(
            (out.efforts[0] - want).abs() <= 1e-10 * want.abs().max(1.0),
            "θ = {}°: {} vs {want}",
            10 * k,
            out.efforts[0]
        );
        // The slider's normal force balances the rod's vertical push: |N| = F tan φ.
        assert!(
            (out.sliders[0].normal.abs() - (f * phi.tan()).abs()).abs() <= 1e-10 * f,
            "N {:?} vs {} {:?}",
            out.sliders,
            f * phi.tan(),
            out.reactions
        );
    }
}

/// The four-bar's static torque ratio from its instant centres: with a torque T_out resisting the
/// rocker, the crank needs T_in = T_out·ω_out/ω_in, ω_out/ω_in = (I₁₂I₂₄)/(I₁₄I₂₄) from the centres
/// alone (`FourBar::velocity_ratio`), at every step of random four-bars.
#[test]
fn the_four_bar_torque_ratio_follows_its_instant_centres() {
    let mut checked = 0;
    for seed in 0..40u64 {
        let c: Vec<f64> = (0..9)
            .map(|k| (((seed * 97 + k * 31) % 101) as f64 / 10.1) - 5.0)
            .collect();
        let Ok(m) = Mechanism::from_json(&four_bar(&c).to_string()) else {
            continue;
        };
        let Some(fb) = m.system().four_bars().into_iter().next() else {
            continue;
        };
        let dynamics = Dynamics {
            loads: vec![LoadSpec {
                id: None,
                joint: None,
                link: Some("rocker".into()),
                torque: Some(-2.0),
                ..LoadSpec::default()
            }],
            ..Dynamics::default()
        };
        let plan = ForcePlan::new(m.system(), &dynamics, false).unwrap();
        let mut out = Forces::default();
        let options = SimulationOptions {
            schedule: Schedule::Time { dt: 0.1, steps: 60 },
            ..Default::default()
        };
        let Ok(mut sim) = Simulation::new(&m, options) else {
            continue;
        };
        let mut states = vec![sim.state().clone()];
        while let Ok(true) = sim.advance() {
            states.push(sim.state().clone());
        }
        for s in states {
            let Some(ratio) = fb.velocity_ratio(m.system(), &s) else {
                continue;
            };
            if plan.solve(m.system(), &s, 0.0, &mut out).is_err() || ratio.abs() > 50.0 {
                continue;
            }
            let want = 2.0 * ratio;
            assert!(
                (out.efforts[0] - want).abs() <= 1e-9 * want.abs().max(1.0),
                "{} vs {want}",
                out.efforts[0]
            );
            checked += 1;
        }
    }
    assert!(checked > 300, "{checked}");
}

/// Bad dynamics are refused with a message naming the item: an unknown link or joint, a negative
/// mass or free length, a link given two masses, a load that is neither a force nor a torque, a
/// driver at an open chain's end.
#[test]
fn bad_dynamics_are_refused_by_name() {
    let m = Mechanism::default_four_bar();
    let mass = |link: &str, mass: f64| MassSpec {
        link: link.into(),
        mass,
        com: None,
        inertia: None,
    };
    let spring = |to: &str, free: Option<f64>| SpringSpec {
        id: "k".into(),
        from: "O2".into(),
        to: to.into(),
        stiffness: 1.0,
        free_length: free,
    };
    let cases = [
        (
            Dynamics {
                masses: vec![mass("L9", 1.0)],
                ..Dynamics::default()
            },
            "`L9`",
        ),
        (
            Dynamics {
                masses: vec![mass("L3", -1.0)],
                ..Dynamics::default()
            },
            "must not be negative",
        ),
        (
            Dynamics {
                masses: vec![mass("L3", 1.0), mass("L3", 2.0)],
                ..Dynamics::default()
            },
            "`L3`",
        ),
        (
            Dynamics {
                masses: vec![mass("L3", f64::NAN)],
                ..Dynamics::default()
            },
            "mass",
        ),
        (
            Dynamics {
                springs: vec![spring("Q", None)],
                ..Dynamics::default()
            },
            "`Q`",
        ),
        (
            Dynamics {
                springs: vec![spring("B", Some(-1.0))],
                ..Dynamics::default()
            },
            "free_length",
        ),
        (
            Dynamics {
                loads: vec![LoadSpec {
                    id: Some("w".into()),
                    joint: Some("B".into()),
                    torque: Some(1.0),
                    ..LoadSpec::default()
                }],
                ..Dynamics::default()
            },
            "`w`",
        ),
    ];
    let load = |l: LoadSpec| Dynamics {
        loads: vec![LoadSpec {
            id: Some("w".into()),
            ..l
        }],
        ..Dynamics::default()
    };
    let more = [
        (
            load(LoadSpec {
                joint: Some("B".into()),
                force: Some([1.0, 0.0]),
                time_table: Some(vec![[0.0, 1.0], [0.0, 2.0]]),
                ..LoadSpec::default()
            }),
            "time_table",
        ),
        (
            load(LoadSpec {
                slider: Some("s9".into()),
                along: Some(1.0),
                ..LoadSpec::default()
            }),
            "`s9`",
        ),
        (
            load(LoadSpec {
                joint: Some("B".into()),
                force: Some([1.0, 0.0]),
                frame: Some(LoadFrame::Link),
                ..LoadSpec::default()
            }),
            "frame",
        ),
        (
            load(LoadSpec {
                link: Some("L3".into()),
                point: Some([0.0, f64::INFINITY]),
                force: Some([1.0, 0.0]),
                ..LoadSpec::default()
            }),
            "point",
        ),
        (
            Dynamics {
                dampers: vec![DamperSpec {
                    id: "c".into(),
                    from: Some("A".into()),
                    to: None,
                    links: Some(["L3".into(), "ground".into()]),
                    coefficient: 1.0,
                }],
                ..Dynamics::default()
            },
            "damper `c`",
        ),
        (
            Dynamics {
                dampers: vec![DamperSpec {
                    id: "c".into(),
                    from: None,
                    to: None,
                    links: Some(["L3".into(), "ground".into()]),
                    coefficient: -1.0,
                }],
                ..Dynamics::default()
            },
            "coefficient",
        ),
    ];
    let cases = cases.into_iter().chain(more);
    for (d, want) in cases {
        let e = ForcePlan::new(m.system(), &d, true).expect_err(want).to_string();
        assert!(e.contains(want), "{e} (wanted {want})");
    }
    let arm = Mechanism::from_json(&arm_2r_line(&[0.0, 0.0, 2.0, 0.0, 3.0, 1.0, 0.0, 1.0, 0.0]).to_string())
        .unwrap();
    let e = ForcePlan::new(arm.system(), &Dynamics::default(), true)
        .expect_err("end driver")
        .to_string();
    assert!(e.contains("open chain's end"), "{e}");
}

/// A mechanism too large for the dense force system is refused at once, not solved into an
/// out-of-memory: a ladder of 600 parallelogram cells (1 200 moving links, over 3 000 unknowns).
#[test]
fn a_force_system_beyond_the_limit_is_refused() {
    let cells = 600;
    let mut joints = vec![serde_json::json!({"id": "G0", "x": 0.0, "y": 0.0, "ground": true})];
    let mut links = Vec::new();
    joints.push(serde_json::json!({"id": "G1", "x": 1.0, "y": 0.0, "ground": true}));
    for k in 1..=cells {
        for (side, x) in [("a", 0.0), ("b", 1.0)] {
            joints.push(
                serde_json::json!({"id": format!("{side}{k}"), "x": x + 0.3 * k as f64, "y": k as f64}),
            );
        }
        let below = |side: &str| {
            if k == 1 {
                format!("G{}", if side == "a" { 0 } else { 1 })
            } else {
                format!("{side}{}", k - 1)
            }
        };
        links.push(serde_json::json!({"id": format!("la{k}"), "joints": [below("a"), format!("a{k}")]}));
        links.push(serde_json::json!({"id": format!("lb{k}"), "joints": [below("b"), format!("b{k}")]}));
        links.push(serde_json::json!({"id": format!("c{k}"), "joints": [format!("a{k}"), format!("b{k}")]}));
    }
    let text = serde_json::json!({"joints": joints, "links": links}).to_string();
    let Ok(m) = Mechanism::from_json(&text) else {
        return;
    };
    // Refused by the count of unknowns, before any equation is assembled.
    let e = ForcePlan::new(m.system(), &Dynamics::default(), true).expect_err("too large");
    assert!(
        matches!(e, nbar_solver::forces::ForceError::TooLarge(n) if n > nbar_solver::forces::MAX_UNKNOWNS),
        "{e}"
    );
    assert!(e.to_string().contains("unknowns"));
}

/// A plate's default inertia is a uniform plate's: a triangular crank of mass m turning about a
/// ground pivot O at ω has kinetic energy ½(I_G + m|G − O|²)ω², I_G = m(a² + b² + c²)/36 with a, b,
/// c its sides and G the centroid of its corners; a binary link's is a slender bar's, m L²/12.
#[test]
fn a_triangle_plate_has_its_polar_moment() {
    let (p, q, r) = (DVec2::ZERO, DVec2::new(3.0, 0.4), DVec2::new(1.1, 2.2));
    for (joints, want_i) in [
        (
            vec![p, q, r],
            ((q - p).length_squared() + (r - q).length_squared() + (p - r).length_squared()) / 36.0,
        ),
        (vec![p, q], (q - p).length_squared() / 12.0),
    ] {
        let ids = ["O", "A", "C"];
        let js: Vec<Value> = (joints.iter().zip(ids))
            .map(|(x, id)| serde_json::json!({"id": id, "x": x.x, "y": x.y, "ground": id == "O"}))
            .collect();
        let text = serde_json::json!({
            "joints": js,
            "links": [{"id": "plate", "joints": &ids[..joints.len()]}],
            "drivers": [{"kind": "angle", "link": "plate", "about": "O", "omega": 2.0}],
        })
        .to_string();
        let m = Mechanism::from_json(&text).unwrap();
        let mass = 3.0;
        let dynamics = Dynamics {
            masses: vec![MassSpec {
                link: "plate".into(),
                mass,
                com: None,
                inertia: None,
            }],
            ..Dynamics::default()
        };
        let plan = ForcePlan::new(m.system(), &dynamics, true).unwrap();
        let mut out = Forces::default();
        plan.solve(m.system(), &m.initial_state().unwrap(), 0.0, &mut out)
            .unwrap();
        let g = joints.iter().copied().sum::<DVec2>() / joints.len() as f64;
        let want = 0.5 * (mass * want_i + mass * g.length_squared()) * 4.0;
        assert!(
            (out.kinetic_energy - want).abs() <= 1e-12 * want,
            "{} vs {want}",
            out.kinetic_energy
        );
    }
}

/// The mechanical advantage of a static four-bar with an output torque on its rocker is the
/// inverse of its velocity ratio, |T_out/T_in| = |ω_in/ω_out|, from the instant centres.
#[test]
fn the_mechanical_advantage_is_the_inverse_velocity_ratio() {
    let m = Mechanism::default_four_bar();
    let fb = m.system().four_bars().into_iter().next().unwrap();
    let dynamics = Dynamics {
        loads: vec![LoadSpec {
            id: Some("out".into()),
            link: Some("L4".into()),
            torque: Some(-5.0),
            ..LoadSpec::default()
        }],
        output: Some("out".into()),
        ..Dynamics::default()
    };
    let plan = ForcePlan::new(m.system(), &dynamics, false).unwrap();
    let mut out = Forces::default();
    let options = SimulationOptions {
        schedule: Schedule::Time { dt: 0.1, steps: 60 },
        ..Default::default()
    };
    let mut sim = Simulation::new(&m, options).unwrap();
    let mut checked = 0;
    loop {
        let s = sim.state();
        if let Some(ratio) = fb.velocity_ratio(m.system(), s)
            && plan.solve(m.system(), s, sim.time(), &mut out).is_ok()
            && ratio.abs() > 1e-3
        {
            let ma = out.mechanical_advantage.unwrap();
            assert!((ma * ratio.abs() - 1.0).abs() <= 1e-9, "{ma} × {ratio}");
            checked += 1;
        }
        if !matches!(sim.advance(), Ok(true)) {
            break;
        }
    }
    assert!(checked > 50, "{checked}");
    let bad = Dynamics {
        output: Some("nothing".into()),
        ..dynamics
    };
    let e = ForcePlan::new(m.system(), &bad, false).unwrap_err().to_string();
    assert!(e.contains("`nothing`"), "{e}");
}

/// The force contour of a static slider-crank pushed back by F: its rod is a two-force member, so
/// both its pins, and the crank's, carry F/cos φ; the colour bar runs over the links' largest pin
/// forces. Without forces (a plain contour) the values are unknown, not zero.
#[test]
fn the_force_contour_colours_links_by_their_largest_pin_force() {
    use nbar_solver::contour::{Quantity, Range, contour, contour_of};
    let (r, l, f) = (1.0, 3.0, 10.0);
    let th: f64 = 50f64.to_radians();
    let a = r * DVec2::from_angle(th);
    let xb = a.x + (l * l - a.y * a.y).sqrt();
    let text = serde_json::json!({
        "joints": [{"id": "O", "x": 0, "y": 0, "ground": true}, {"id": "A", "x": a.x, "y": a.y}, {"id": "B", "x": xb, "y": 0}],
        "links": [{"id": "crank", "joints": ["O", "A"]}, {"id": "rod", "joints": ["A", "B"]}],
        "sliders": [{"id": "s", "joint": "B", "on": "ground", "through": "O", "angle_deg": 0}],
    })
    .to_string();
    let m = Mechanism::from_json(&text).unwrap();
    let dynamics = Dynamics {
        loads: vec![LoadSpec {
            joint: Some("B".into()),
            force: Some([-f, 0.0]),
            ..LoadSpec::default()
        }],
        ..Dynamics::default()
    };
    let plan = ForcePlan::new(m.system(), &dynamics, false).unwrap();
    let state = m.initial_state().unwrap();
    let mut out = Forces::default();
    plan.solve_checked(m.system(), &state, 0.0, &mut out).unwrap();
    let bodies = m.system().bodies();
    let c = contour_of(&bodies, &state, Quantity::Force, Range::Auto, Some((&plan, &out)));
    let phi = (r * th.sin() / l).asin();
    let want = f / phi.cos();
    for link in ["crank", "rod"] {
        let lc = c.links.iter().find(|x| x.link == link).unwrap();
        assert!(
            (lc.level.value - want).abs() <= 1e-12 * want,
            "{link}: {} vs {want}",
            lc.level.value
        );
        assert!(
            lc.joints.iter().all(|j| (j.value - want).abs() <= 1e-12 * want),
            "{link}: {:?}",
            lc.joints
        );
    }
    assert!((c.max - want).abs() <= 1e-12 * want);
    let none = contour(&bodies, &state, Quantity::Force, Range::Auto);
    assert!(none.links.iter().all(|l| l.level.value.is_nan()) && (none.min, none.max) == (0.0, 0.0));
}

/// At a dead centre the force system is singular, and the error names an unknown it leaves
/// undetermined: a slider-crank driven by its piston, at top dead centre (crank and rod in line),
/// where no piston force turns the crank against a torque on it.
#[test]
fn a_dead_centre_is_singular_and_says_which_force() {
    let sketch = |driver: Value| {
        serde_json::json!({
            "joints": [{"id": "O", "x": 0, "y": 0, "ground": true}, {"id": "A", "x": 1.0, "y": 0}, {"id": "B", "x": 4.0, "y": 0}],
            "links": [{"id": "crank", "joints": ["O", "A"]}, {"id": "rod", "joints": ["A", "B"]}],
            "sliders": [{"id": "s", "joint": "B", "on": "ground", "through": "O", "angle_deg": 0}],
            "drivers": [driver],
        })
        .to_string()
    };
    // The state at top dead centre, from the crank-driven twin (whose kinematics are regular there).
    let crank = Mechanism::from_json(&sketch(
        serde_json::json!({"kind": "angle", "link": "crank", "about": "O", "omega": 1.0}),
    ))
    .unwrap();
    let state = crank.initial_state().unwrap();
    let piston = Mechanism::from_json(&sketch(
        serde_json::json!({"kind": "length", "slider": "s", "v": 0.0}),
    ))
    .unwrap();
    let dynamics = Dynamics {
        loads: vec![LoadSpec {
            link: Some("crank".into()),
            torque: Some(1.0),
            ..LoadSpec::default()
        }],
        ..Dynamics::default()
    };
    let plan = ForcePlan::new(piston.system(), &dynamics, false).unwrap();
    let e = plan
        .solve(piston.system(), &state, 0.0, &mut Forces::default())
        .unwrap_err();
    let text = e.to_string();
    assert!(
        matches!(e, nbar_solver::forces::ForceError::Singular(_))
            && text.contains("is not determined")
            && text.contains('`'),
        "{text}"
    );
}
