//! Runs over time: driver laws, limit positions (stop and reverse), inversion, contours, traces and
//! four-bar facts, each against an independent computation.
#![allow(clippy::unwrap_used)]

use crate::common;

use common::{assert_closes, check_rates_by_finite_differences, example};
use glam::DVec2;
use nbar_solver::contour::{Quantity, Range, contour};
use nbar_solver::{Event, Grashof, Inversion, Mechanism, OnLimit, Schedule, Simulation, SimulationOptions};

const TRIPLE_ROCKER: &str = r#"{"joints":[{"id":"O2","x":0,"y":0,"ground":true},{"id":"O4","x":4,"y":0,"ground":true},
    {"id":"A","x":3,"y":0},{"id":"B","x":3.5,"y":1.9364916731037085}],
   "links":[{"id":"a","joints":["O2","A"]},{"id":"b","joints":["A","B"]},{"id":"c","joints":["O4","B"]}],
   "drivers":[{"kind":"angle","link":"a","about":"O2","omega":1}]}"#;

/// The triple-rocker's crank limit: |A − O4| = b + c = 4 with |A| = 3, |O4| = 4:
/// 9 + 16 − 24 cos θ = 16, θ = acos(3/8).
fn triple_rocker_limit() -> f64 {
    (3.0f64 / 8.0).acos()
}

#[test]
fn time_steps_follow_the_driver_law_exactly() {
    // θ = θ₀ + ωt + ½αt² with α ≠ 0, evaluated at t = k·dt: no drift over 10⁵ steps.
    let text = std::fs::read_to_string(format!(
        "{}/../../assets/examples/fourbar-crank-rocker.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
    .replace(r#""omega": 1.0, "alpha": 0.0"#, r#""omega": 1.0, "alpha": 0.01"#);
    let m = Mechanism::from_json(&text).unwrap();
    let dt = 1e-3;
    let mut sim = Simulation::new(
        &m,
        SimulationOptions {
            schedule: Schedule::Time { dt, steps: 100_000 },
            ..Default::default()
        },
    )
    .unwrap();
    while sim.advance().unwrap() {}
    assert_eq!(sim.step(), 100_000);
    let t = 100_000.0 * dt;
    let expected = 1.0 * t + 0.5 * 0.01 * t * t;
    let got = sim.input()[0].value;
    assert!((got - expected).abs() <= 1e-12 * expected, "{got} vs {expected}");
    assert!((sim.input()[0].rate - (1.0 + 0.01 * t)).abs() < 1e-12);
    assert_closes(&m, sim.state(), 1e-12);
    check_rates_by_finite_differences(&m, t, sim.state(), 1e-6);
    assert!(sim.events().is_empty(), "{:?}", sim.events());
    // After 10⁷ steps the law still holds to 1e-12 relative: the value is evaluated, not accumulated.
    let k = 10_000_000usize;
    let t = k as f64 * dt;
    let expected = t + 0.005 * t * t;
    let d = &sim.drivers_at_step(k)[0];
    assert!(
        (d.value - expected).abs() <= 1e-12 * expected,
        "{} vs {expected}",
        d.value
    );
    assert!((d.rate - (1.0 + 0.01 * t)).abs() <= 1e-12 * d.rate);
}

#[test]
fn triple_rocker_stops_at_its_limit_located_to_1e_9() {
    let m = Mechanism::from_json(TRIPLE_ROCKER).unwrap();
    let mut sim = Simulation::new(
        &m,
        SimulationOptions {
            schedule: Schedule::Time {
                dt: 0.01,
                steps: 1000,
            },
            ..Default::default()
        },
    )
    .unwrap();
    while sim.advance().unwrap() {}
    assert!(sim.step() < 1000);
    let Some(Event::Limit { value, reason, .. }) = sim.events().first() else {
        panic!("{:?}", sim.events())
    };
    assert!(
        (value - triple_rocker_limit()).abs() <= 1e-9,
        "{value} vs {}",
        triple_rocker_limit()
    );
    assert!(reason.to_string().contains("loop 1 cannot close"), "{reason}");
}

#[test]
fn triple_rocker_reverses_and_rocks_between_its_limits() {
    let m = Mechanism::from_json(TRIPLE_ROCKER).unwrap();
    let options = SimulationOptions {
        schedule: Schedule::Time {
            dt: 0.01,
            steps: 2000,
        },
        on_limit: OnLimit::Reverse,
        configuration: None,
        ..Default::default()
    };
    let mut sim = Simulation::new(&m, options).unwrap();
    let lim = triple_rocker_limit();
    let mut seen = (0.0f64, 0.0f64);
    while sim.advance().unwrap() {
        let th = sim.input()[0].value;
        assert!(th.abs() <= lim + 1e-9, "θ = {th} beyond ±{lim}");
        seen = (seen.0.min(th), seen.1.max(th));
        for v in &sim.state().vectors {
            assert!(v.theta.is_finite() && v.omega.is_finite() && v.alpha.is_finite());
        }
        assert_closes(&m, sim.state(), 1e-12);
    }
    assert_eq!(sim.step(), 2000);
    // It reached both limits (20 s at 1 rad/s covers 2·68° swings several times).
    assert!(seen.0 < -lim + 0.02 && seen.1 > lim - 0.02, "{seen:?}");
    let limits: Vec<f64> = sim
        .events()
        .iter()
        .filter_map(|e| match e {
            Event::Limit { value, .. } => Some(*value),
            _ => None,
        })
        .collect();
    assert!(limits.len() >= 4, "{limits:?}");
    for v in limits {
        assert!((v.abs() - lim).abs() <= 1e-9, "limit {v}");
    }
    assert!(
        !sim.events()
            .iter()
            .any(|e| matches!(e, Event::ChangePoint { .. })),
        "{:?}",
        sim.events()
    );
}

/// A time step longer than the whole swing between the limits: each step reverses at one limit and
/// then the other (several times for the longest), every limit located to 1e-9, and the driver at
/// every step where the triangle wave between ±acos(3/8) puts it (computed here). A step that would
/// reverse more than a thousand times is refused with its own error.
#[test]
fn reverse_runs_whose_steps_jump_over_both_limits() {
    let m = Mechanism::from_json(TRIPLE_ROCKER).unwrap();
    let lim = triple_rocker_limit();
    let swing = 2.0 * lim;
    // θ(t) from 0 at 1 rad/s, bouncing between −lim and lim.
    let wave = |t: f64| {
        let x = (t + lim).rem_euclid(2.0 * swing);
        if x <= swing {
            -lim + x
        } else {
            -lim + 2.0 * swing - x
        }
    };
    for dt in [2.0, 3.0, 10.0, 50.0] {
        let options = SimulationOptions {
            schedule: Schedule::Time { dt, steps: 8 },
            on_limit: OnLimit::Reverse,
            ..Default::default()
        };
        let mut sim = Simulation::new(&m, options).unwrap();
        while sim.advance().unwrap_or_else(|e| panic!("dt {dt}: {e}")) {
            let (t, th) = (sim.time(), sim.input()[0].value);
            assert!(th.abs() <= lim + 1e-9, "dt {dt}: θ = {th} beyond ±{lim}");
            // Each reversal is located to 1e-9 rad; the wave's phase carries their errors.
            let reversals = (t / swing).ceil();
            assert!(
                (th - wave(t)).abs() <= 1e-8 * reversals,
                "dt {dt}, t {t}: θ = {th}, wave {}",
                wave(t)
            );
            assert_closes(&m, sim.state(), 1e-12);
        }
        assert_eq!(sim.step(), 8, "dt {dt}");
        let limits = (sim.events().iter())
            .filter(|e| matches!(e, Event::Limit { .. }))
            .count();
        assert!(
            limits as f64 >= (8.0 * dt / swing).floor(),
            "dt {dt}: {limits} limits"
        );
    }
    // A step that would pass more than MAX_REVERSALS limits (its samples would skip whole strokes)
    // is refused at once, however long.
    for dt in [100.0, 720.0, 1e4] {
        let options = SimulationOptions {
            schedule: Schedule::Time { dt, steps: 2 },
            on_limit: OnLimit::Reverse,
            ..Default::default()
        };
        let mut sim = Simulation::new(&m, options).unwrap();
        let err = sim.advance().unwrap_err();
        assert!(
            matches!(err, nbar_solver::SolveError::TooManyReversals { reversals } if reversals <= nbar_solver::simulate::MAX_REVERSALS),
            "dt {dt}: {err}"
        );
        assert!(err.to_string().contains("take a shorter one"), "{err}");
        // At once: the step was refused before the run moved, with no event recorded.
        assert_eq!(sim.step(), 0, "dt {dt}");
    }
}

#[test]
fn sweep_covers_the_range_in_equal_steps() {
    let m = Mechanism::default_four_bar();
    let mut sim = Simulation::new(
        &m,
        SimulationOptions {
            schedule: Schedule::Sweep {
                from: 0.0,
                to: std::f64::consts::PI,
                steps: 180,
            },
            ..Default::default()
        },
    )
    .unwrap();
    let mut k = 0;
    while sim.advance().unwrap() {
        k += 1;
        assert!((sim.input()[0].value - k as f64 * std::f64::consts::PI / 180.0).abs() < 1e-15);
    }
    assert_eq!(k, 180);
}

#[test]
fn inversion_preserves_relative_motion_for_every_link() {
    for name in ["fourbar-crank-rocker.json", "watt2-sixbar.json"] {
        let m = example(name);
        let bodies = m.system().bodies();
        let inversions = m.system().inversions();
        assert_eq!(inversions.len(), bodies.len() - 1, "{name}");
        let mut sim = Simulation::new(
            &m,
            SimulationOptions {
                schedule: Schedule::Time { dt: 0.05, steps: 60 },
                ..Default::default()
            },
        )
        .unwrap();
        loop {
            let s = sim.state();
            for g in &inversions {
                let frame = Inversion::of(m.system(), g, s);
                let inv = frame.invert(s);
                let gref = g.reference.unwrap();
                // The new ground is still: its joints neither move nor accelerate, its edge lies along +x
                // from the origin.
                for &j in &g.joints {
                    assert!(
                        inv.joints[j].v.length() < 1e-12 && inv.joints[j].a.length() < 1e-12,
                        "{name}: {} joint {j}",
                        g.name
                    );
                }
                let tail = m.system().vectors[gref].from.unwrap();
                assert!(inv.joints[tail].p.length() < 1e-12);
                assert!(inv.vectors[gref].theta.abs() < 1e-12 && inv.vectors[gref].omega.abs() < 1e-12);
                // Relative angles and ω_k − ω_g, for every pair of vectors.
                for (a, b) in s.vectors.iter().zip(&inv.vectors) {
                    assert!((b.omega - (a.omega - s.vectors[gref].omega)).abs() < 1e-12);
                    assert!((b.alpha - (a.alpha - s.vectors[gref].alpha)).abs() < 1e-12);
                    assert_eq!(a.r, b.r);
                }
                for i in 0..s.vectors.len() {
                    for k in 0..s.vectors.len() {
                        let d0 = s.vectors[i].theta - s.vectors[k].theta;
                        let d1 = inv.vectors[i].theta - inv.vectors[k].theta;
                        assert!((d0 - d1).abs() < 1e-12);
                    }
                }
                // Distances between joints are frame-independent.
                for i in 0..s.joints.len() {
                    for k in 0..s.joints.len() {
                        let d0 = (s.joints[i].p - s.joints[k].p).length();
                        let d1 = (inv.joints[i].p - inv.joints[k].p).length();
                        assert!((d0 - d1).abs() < 1e-12);
                    }
                }
            }
            if !sim.advance().unwrap() {
                break;
            }
        }
    }
}

#[test]
fn inverted_velocities_agree_with_finite_differences_of_inverted_positions() {
    let m = example("watt2-sixbar.json");
    let g = m.system().body("L3").unwrap();
    let at = |t: f64, from: &nbar_solver::State| common::state_at(&m, t, from);
    let s0 = m.initial_state().unwrap();
    let t = 0.7;
    let s = at(t, &s0);
    let h = 1e-4;
    let inv = |st: &nbar_solver::State| Inversion::of(m.system(), &g, st).invert(st);
    let (p, c, q) = (inv(&at(t + h, &s)), inv(&s), inv(&at(t - h, &s)));
    for j in 0..c.joints.len() {
        let v = (p.joints[j].p - q.joints[j].p) / (2.0 * h);
        let a = (p.joints[j].p - 2.0 * c.joints[j].p + q.joints[j].p) / (h * h);
        assert!(
            (v - c.joints[j].v).length() < 1e-6,
            "joint {j}: {v} vs {}",
            c.joints[j].v
        );
        assert!(
            (a - c.joints[j].a).length() < 1e-4,
            "joint {j}: {a} vs {}",
            c.joints[j].a
        );
    }
}

#[test]
fn contour_values_of_the_four_bar() {
    let m = Mechanism::default_four_bar();
    let s = m.initial_state().unwrap();
    let bodies = m.system().bodies();
    let w = contour(&bodies, &s, Quantity::Omega, Range::Auto);
    // ω: ground 0, crank 1, coupler and rocker −0.5 at θ₂ = 0.
    let by = |c: &nbar_solver::contour::Contour, name: &str| {
        c.links.iter().find(|l| l.link == name).unwrap().clone()
    };
    assert!((w.min + 0.5).abs() < 1e-15 && w.max == 1.0, "{} {}", w.min, w.max);
    assert!((by(&w, "L2").level.t - 1.0).abs() < 1e-15);
    assert!((by(&w, "ground").level.t - 1.0 / 3.0).abs() < 1e-15);
    assert!(by(&w, "L3").level.t.abs() < 1e-12);
    assert!((by(&w, "L3").level.value + 0.5).abs() < 1e-14);
    // |v|: the crank's joints have speeds 0 (O2) and 2 (A); its centroid moves at 1.
    let v = contour(&bodies, &s, Quantity::Speed, Range::Fixed { min: 0.0, max: 10.0 });
    let crank = by(&v, "L2");
    assert!((crank.level.value - 1.0).abs() < 1e-15 && (crank.level.t - 0.1).abs() < 1e-15);
    assert_eq!(
        crank.joints.iter().map(|l| l.value).collect::<Vec<_>>(),
        [0.0, 2.0]
    );
    // B moves at |(3.354…, 3)| = √(11.25 + 9) = 4.5.
    let rocker = by(&v, "L4");
    assert!(
        (rocker.joints[1].value - 4.5).abs() < 1e-12,
        "{:?}",
        rocker.joints
    );
}

#[test]
fn a_coupler_point_trace_moves_rigidly_with_the_coupler() {
    let m = Mechanism::default_four_bar();
    let coupler = m.system().body("L3").unwrap();
    let mut sim = Simulation::new(
        &m,
        SimulationOptions {
            schedule: Schedule::Time { dt: 0.1, steps: 63 },
            ..Default::default()
        },
    )
    .unwrap();
    // A point 3 along the coupler and 2 to its left: its distances to A and B stay √13 and √(16+4).
    let local = DVec2::new(3.0, 2.0);
    loop {
        let s = sim.state();
        let [p, v, _] = coupler.point(m.system(), s, local);
        let (a, b) = (s.joints[2], s.joints[3]);
        assert!(((p - a.p).length() - 13f64.sqrt()).abs() < 1e-12);
        assert!(((p - b.p).length() - 20f64.sqrt()).abs() < 1e-12);
        // Rigid-body velocity: (v_P − v_A) ⟂ (P − A).
        assert!((v - a.v).dot(p - a.p).abs() < 1e-12);
        assert!((coupler.local(m.system(), s, p) - local).length() < 1e-12);
        if !sim.advance().unwrap() {
            break;
        }
    }
}

#[test]
fn grashof_classes_and_transmission_angle() {
    let m = Mechanism::default_four_bar();
    let fb = m.system().four_bars();
    assert_eq!(fb.len(), 1);
    assert_eq!(fb[0].class, Grashof::CrankRocker);
    // Lengths come from the sketched coordinates: |AB| = √(2² + 45) to rounding.
    for (got, want) in fb[0].lengths.iter().zip([6.0, 2.0, 7.0, 9.0]) {
        assert!((got - want).abs() < 1e-14, "{:?}", fb[0].lengths);
    }
    // μ at θ₂ = 0 by the law of cosines: |A O4| = 4, cos μ = (7² + 9² − 4²)/(2·7·9).
    let s = m.initial_state().unwrap();
    let mu = fb[0].transmission_angle(&s);
    assert!((mu - (114.0f64 / 126.0).acos()).abs() < 1e-14, "{mu}");
    let tr = Mechanism::from_json(TRIPLE_ROCKER).unwrap();
    assert_eq!(tr.system().four_bars()[0].class, Grashof::TripleRocker);
    let watt = example("watt2-sixbar.json");
    assert_eq!(
        watt.system().four_bars().len(),
        1,
        "the second loop has five vectors in nbar's loops"
    );
}

#[test]
fn coupler_curve_of_the_four_bar_is_closed_and_matches_the_joint_paths() {
    use nbar_solver::{TracePoint, trace};
    let m = Mechanism::default_four_bar();
    let coupler = m.system().body("L3").unwrap();
    let n = 360;
    let options = SimulationOptions {
        schedule: Schedule::Time {
            dt: std::f64::consts::TAU / n as f64,
            steps: n,
        },
        ..Default::default()
    };
    let b = m.system().joint_index("B").unwrap();
    let points = [
        TracePoint::Joint(b),
        TracePoint::OnBody(coupler.clone(), DVec2::new(3.0, 2.0)),
    ];
    let (paths, events) = trace(&m, options, &points).unwrap();
    assert!(events.is_empty());
    assert_eq!(paths[0].len(), n + 1);
    // A crank-rocker returns to its start after a full crank turn: the coupler curve closes.
    assert!((paths[1][0] - paths[1][n]).length() < 1e-12);
    assert!((paths[0][0] - paths[0][n]).length() < 1e-12);
    // The point on B's path is B itself, and the coupler point keeps its distance √20 from B.
    for (pb, pc) in paths[0].iter().zip(&paths[1]) {
        assert!(((*pb - *pc).length() - 20f64.sqrt()).abs() < 1e-12);
    }
}
