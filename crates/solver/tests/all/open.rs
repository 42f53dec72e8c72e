//! Open chains closed by the virtual ground vector, against closed forms derived separately here:
//! the forward kinematics of 2R and 3R arms (the end E = Σ lₖe^{iθₖ} and its polar rates, from
//! |E| and E × Ė rather than the solver's projection), the inverse kinematics of a 2R arm (the law
//! of cosines, both elbows), the joint rates through the arm's Jacobian J(θ)·θ̇ = v_E, the edge of
//! the workspace (|E| = l₁ + l₂), central differences, the loop form and the bad inputs. The random
//! classes against the independent natural-coordinate solver are in `differential.rs`.
#![allow(clippy::unwrap_used)]

use crate::common;

use common::{check_rates_by_finite_differences, sweep};
use glam::DVec2;
use nbar_solver::{
    Configuration, Event, Mechanism, OnLimit, Schedule, Simulation, SimulationOptions, SolveError,
    system::Role,
};
use serde_json::json;

/// A small deterministic generator (xorshift), so that every run checks the same arms.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

fn vector(m: &Mechanism, name: &str) -> usize {
    m.system()
        .vector_index(name)
        .unwrap_or_else(|| panic!("vector {name}"))
}

fn joint(m: &Mechanism, name: &str) -> usize {
    m.system().joint_index(name).unwrap()
}

/// The polar form of a point moving as (p, ṗ, p̈) about the origin: r = |p|, ṙ = p·ṗ/r,
/// ω = (p × ṗ)/r², r̈ = (|ṗ|² + p·p̈ − ṙ²)/r, α = (p × p̈)/r² − 2ṙω/r (differentiating r² = p·p and
/// r²ω = p × ṗ).
fn polar(p: DVec2, v: DVec2, a: DVec2) -> [f64; 5] {
    let r = p.length();
    let rd = p.dot(v) / r;
    let w = p.perp_dot(v) / (r * r);
    let rdd = (v.length_squared() + p.dot(a) - rd * rd) / r;
    let al = p.perp_dot(a) / (r * r) - 2.0 * rd * w / r;
    [r, rd, w, rdd, al]
}

fn close(what: &str, a: f64, b: f64, scale: f64) {
    assert!((a - b).abs() <= 1e-11 * scale.max(1.0), "{what}: {a} vs {b}");
}

fn arm(lengths: &[f64], angles: &[f64], omegas: &[f64], alphas: &[f64]) -> serde_json::Value {
    let mut joints = vec![json!({"id": "J0", "x": 0.0, "y": 0.0, "ground": true})];
    let mut p = DVec2::ZERO;
    let mut links = Vec::new();
    let mut drivers = Vec::new();
    for (k, (&l, &th)) in lengths.iter().zip(angles).enumerate() {
        p += l * DVec2::from_angle(th);
        joints.push(json!({"id": format!("J{}", k + 1), "x": p.x, "y": p.y}));
        links.push(json!({"id": format!("L{}", k + 1), "joints": [format!("J{k}"), format!("J{}", k + 1)]}));
        drivers.push(json!({"kind": "angle", "link": format!("L{}", k + 1), "about": format!("J{k}"), "omega": omegas[k], "alpha": alphas[k]}));
    }
    json!({"joints": joints, "links": links, "drivers": drivers})
}

/// 2R and 3R arms of random lengths and rates: at every step the end is Σ lₖe^{iθₖ(t)} with
/// θₖ = θₖ₀ + ωₖt + ½αₖt², its velocity Σ i lₖωₖe^{iθₖ} and acceleration
/// Σ (i lₖαₖ − lₖωₖ²)e^{iθₖ}, and the virtual vector is that point's polar form.
#[test]
fn serial_arms_follow_their_forward_kinematics() {
    let mut rng = Rng(0x6e62_6172_6f70);
    for case in 0..60 {
        let n = 2 + case % 2;
        let lengths: Vec<f64> = (0..n).map(|_| rng.range(0.2, 3.0)).collect();
        let angles: Vec<f64> = (0..n).map(|_| rng.range(-3.0, 3.0)).collect();
        let omegas: Vec<f64> = (0..n).map(|_| rng.range(-2.0, 2.0)).collect();
        let alphas: Vec<f64> = (0..n).map(|_| rng.range(-0.5, 0.5)).collect();
        let text = arm(&lengths, &angles, &omegas, &alphas).to_string();
        let m = Mechanism::from_json(&text).unwrap();
        let end = format!("J{n}");
        let virt = vector(&m, &format!("virtual:{end}"));
        assert!(matches!(&m.system().vectors[virt].role, Role::Virtual { end: e } if *e == end));
        assert_eq!(m.system().loops.len(), 1, "{text}");
        let dt = 0.05;
        for (k, s) in sweep(&m, 80, dt).iter().enumerate() {
            let t = k as f64 * dt;
            let (mut p, mut v, mut a) = (DVec2::ZERO, DVec2::ZERO, DVec2::ZERO);
            for i in 0..n {
                let th = angles[i] + omegas[i] * t + 0.5 * alphas[i] * t * t;
                let w = omegas[i] + alphas[i] * t;
                let e = DVec2::from_angle(th);
                p += lengths[i] * e;
                v += lengths[i] * w * e.perp();
                a += lengths[i] * (alphas[i] * e.perp() - w * w * e);
            }
            let j = s.joints[joint(&m, &end)];
            let scale = lengths.iter().sum::<f64>() * 10.0;
            for (what, got, want) in [("p", j.p, p), ("v", j.v, v), ("a", j.a, a)] {
                assert!(
                    (got - want).length() <= 1e-11 * scale,
                    "{text} t={t} {what}: {got} vs {want}"
                );
            }
            let [r, rd, w, rdd, al] = polar(p, v, a);
            let vs = s.vectors[virt];
            let what = |q: &str| format!("{text} t={t} virtual {q}");
            close(&what("r"), vs.r, r, scale);
            close(&what("θ"), vs.theta.sin_cos().0, p.y / r, 1.0);
            close(&what("θ"), vs.theta.sin_cos().1, p.x / r, 1.0);
            close(&what("ṙ"), vs.v, rd, scale);
            close(&what("ω"), vs.omega, w, scale / r.max(1e-3));
            close(&what("r̈"), vs.a, rdd, scale * scale / r.max(1e-3));
            close(&what("α"), vs.alpha, al, scale * scale / (r * r).max(1e-6));
        }
    }
}

/// A 2R arm (O at the origin, links a and b) whose end is driven along a line: at every step both
/// configurations match the law of cosines, cos q = (|E|² − a² − b²)/2ab with q = θ₂ − θ₁ = ±acos,
/// θ₁ = arg E − atan2(b sin q, a + b cos q); the joint rates satisfy J(θ)θ̇ = Ė and
/// J(θ)θ̈ = Ë + Σ lₖωₖ²e^{iθₖ}; and central differences agree.
#[test]
fn a_2r_arm_follows_its_inverse_kinematics_in_both_elbows() {
    let mut rng = Rng(0x1234_5678_9abc);
    let mut checked = 0;
    for _ in 0..40 {
        let (a, b) = (rng.range(0.5, 3.0), rng.range(0.5, 3.0));
        let (t1, q) = (
            rng.range(-3.0, 3.0),
            rng.range(0.3, 2.8) * if rng.next() < 0.5 { 1.0 } else { -1.0 },
        );
        let pa = a * DVec2::from_angle(t1);
        let pe = pa + b * DVec2::from_angle(t1 + q);
        let dir = rng.range(-3.0, 3.0);
        let (v, acc) = (rng.range(-0.5, 0.5), rng.range(-0.1, 0.1));
        let text = json!({
            "joints": [{"id": "O", "x": 0, "y": 0, "ground": true}, {"id": "A", "x": pa.x, "y": pa.y}, {"id": "E", "x": pe.x, "y": pe.y}],
            "links": [{"id": "upper", "joints": ["O", "A"]}, {"id": "fore", "joints": ["A", "E"]}],
            "drivers": [{"kind": "line", "end": "E", "angle_deg": dir.to_degrees(), "v": v, "a": acc}],
        })
        .to_string();
        let m = Mechanism::from_json(&text).unwrap();
        assert_eq!(m.plan().branch_count(), 1, "one two-root step: elbow up and down");
        let u = DVec2::from_angle(dir);
        let (ia, ib) = (
            m.system().vector_index("upper").unwrap(),
            m.system().vector_index("fore").unwrap(),
        );
        for root in [0u8, 1] {
            let mut state = None;
            for k in 0..30 {
                let t = 0.1 * k as f64;
                let input = m.input_at(t);
                let s = match state.take() {
                    None => match m.solve_configuration(&input, &Configuration(vec![root])) {
                        Ok(s) => s,
                        Err(_) => break,
                    },
                    Some(prev) => {
                        let mut s: nbar_solver::State = prev;
                        if m.plan()
                            .solve(&input, nbar_solver::Branching::Keep, &mut s)
                            .is_err()
                        {
                            break;
                        }
                        s
                    }
                };
                let e = pe + (v * t + 0.5 * acc * t * t) * u;
                let (ev, ea) = ((v + acc * t) * u, acc * u);
                let cq = (e.length_squared() - a * a - b * b) / (2.0 * a * b);
                let (th1, th2) = (s.vectors[ia].theta, s.vectors[ib].theta);
                let rel = th2 - th1;
                // This root's elbow: the sign of sin q.
                let qq = rel.sin().signum() * cq.clamp(-1.0, 1.0).acos();
                let want1 = e.y.atan2(e.x) - (b * qq.sin()).atan2(a + b * qq.cos());
                let d1 = (th1 - want1).sin().abs() + (1.0 - (th1 - want1).cos()).abs();
                assert!(d1 <= 1e-9, "{text} t={t} root {root}: θ₁ {th1} vs {want1}");
                assert!(
                    (rel.cos() - cq).abs() <= 1e-9,
                    "{text} t={t}: cos q {} vs {cq}",
                    rel.cos()
                );
                // J θ̇ = Ė, J θ̈ = Ë + Σ lω²e^{iθ}.
                let (w1, w2) = (s.vectors[ia].omega, s.vectors[ib].omega);
                let (al1, al2) = (s.vectors[ia].alpha, s.vectors[ib].alpha);
                let (e1, e2) = (DVec2::from_angle(th1), DVec2::from_angle(th2));
                let jv = a * w1 * e1.perp() + b * w2 * e2.perp();
                let ja = a * al1 * e1.perp() + b * al2 * e2.perp();
                let centripetal = a * w1 * w1 * e1 + b * w2 * w2 * e2;
                let speed = 1.0 + w1.abs().max(w2.abs());
                assert!(
                    (jv - ev).length() <= 1e-9 * speed,
                    "{text} t={t}: J θ̇ {jv} vs {ev}"
                );
                assert!(
                    (ja - ea - centripetal).length() <= 1e-9 * speed * speed,
                    "{text} t={t}: J θ̈ {ja} vs {}",
                    ea + centripetal
                );
                if k % 10 == 5 && qq.sin().abs() > 0.2 {
                    check_rates_by_finite_differences(&m, t, &s, 1e-6);
                }
                checked += 1;
                state = Some(s);
            }
        }
    }
    assert!(checked > 1000, "only {checked} poses checked");
}

/// Driven along a line out of its reach, the end stops at the edge of the workspace, |E| = a + b
/// (the closed form: the line's parameter where |P₀ + s·u| = a + b), with an error that names the
/// end; a reversing run rocks back along the line.
#[test]
fn the_end_stops_at_the_edge_of_its_workspace() {
    let text = json!({
        "joints": [{"id": "O", "x": 0, "y": 0, "ground": true}, {"id": "A", "x": 2, "y": 0}, {"id": "E", "x": 3, "y": 1}],
        "links": [{"id": "upper", "joints": ["O", "A"]}, {"id": "fore", "joints": ["A", "E"]}],
        "drivers": [{"kind": "line", "end": "E", "angle_deg": 90.0, "v": 0.5}],
    })
    .to_string();
    let m = Mechanism::from_json(&text).unwrap();
    let reach: f64 = 2.0 + 2f64.sqrt();
    let s_edge = (reach * reach - 9.0).sqrt() - 1.0;
    let options = SimulationOptions {
        schedule: Schedule::Time { dt: 0.01, steps: 400 },
        ..Default::default()
    };
    let mut sim = Simulation::new(&m, options).unwrap();
    while sim.advance().unwrap() {}
    let Some(Event::Limit { value, reason, .. }) = sim.events().first() else {
        panic!("no limit: {:?}", sim.events())
    };
    assert!(
        (value - s_edge).abs() <= 1e-8,
        "limit at s = {value}, the edge at {s_edge}"
    );
    assert!(
        matches!(reason, SolveError::OutOfReach { end, .. } if end == "E"),
        "{reason}"
    );
    assert!(reason.to_string().contains("`E` is out of reach"), "{reason}");
    let options = SimulationOptions {
        schedule: Schedule::Time { dt: 0.01, steps: 400 },
        on_limit: OnLimit::Reverse,
        ..Default::default()
    };
    let mut sim = Simulation::new(&m, options).unwrap();
    while sim.advance().unwrap() {}
    assert_eq!(sim.step(), 400);
    let e = sim.state().joints[joint(&m, "E")].p;
    assert!((e.x - 3.0).abs() <= 1e-9 && e.y < 1.0, "back down the line: {e}");
}

/// The end around a circle: at every step it is on the circle at ψ(t) = ψ₀ + ωt, moving at ρω.
#[test]
fn the_end_goes_round_a_circle() {
    let text = json!({
        "joints": [{"id": "O", "x": 0, "y": 0, "ground": true}, {"id": "A", "x": 1.5, "y": 1.2}, {"id": "E", "x": 3, "y": 0.5}],
        "links": [{"id": "upper", "joints": ["O", "A"]}, {"id": "fore", "joints": ["A", "E"]}],
        "drivers": [{"kind": "circle", "end": "E", "centre": [2.5, 0.5], "omega": 2.0}],
    })
    .to_string();
    let m = Mechanism::from_json(&text).unwrap();
    assert!(
        m.system().drivers[0].is_angle(),
        "a circle's parameter is an angle"
    );
    let dt = m.turn_dt();
    for (k, s) in sweep(&m, 360, dt).iter().enumerate() {
        let t = k as f64 * dt;
        let psi = 2.0 * t;
        let want = DVec2::new(2.5, 0.5) + 0.5 * DVec2::from_angle(psi);
        let j = s.joints[joint(&m, "E")];
        assert!((j.p - want).length() <= 1e-12, "t={t}: {} vs {want}", j.p);
        assert!((j.v - 1.0 * DVec2::from_angle(psi).perp()).length() <= 1e-11);
        assert!((j.a + 2.0 * DVec2::from_angle(psi)).length() <= 1e-10);
    }
}

/// The same arm in loop form (the paper's own input, the virtual vector written out) solves as
/// the sketch does, and a sketch written back from either keeps its ends and its path.
#[test]
fn the_loop_form_writes_and_reads_open_chains() {
    let sketch = json!({
        "joints": [{"id": "O", "x": 0, "y": 0, "ground": true}, {"id": "A", "x": 2, "y": 0}, {"id": "E", "x": 3, "y": 1}],
        "links": [{"id": "upper", "joints": ["O", "A"]}, {"id": "fore", "joints": ["A", "E"]}],
        "drivers": [{"kind": "line", "end": "E", "angle_deg": 90.0, "v": 0.5, "a": 0.1}],
    })
    .to_string();
    let loops = json!({
        "form": "loops",
        "vectors": [
            {"id": "upper", "from": "O", "to": "A", "body": "upper", "r": 2, "theta_deg": {"unknown": 0}},
            {"id": "fore", "from": "A", "to": "E", "body": "fore", "r": 2f64.sqrt(), "theta_deg": {"unknown": 45}},
            {"id": "reach", "from": "O", "to": "E", "r": "driven", "theta_deg": "driven", "virtual": true}
        ],
        "loops": [{"id": "1", "terms": ["upper", "fore", "-reach"]}],
        "drivers": [{"kind": "line", "vector": "reach", "start": [3, 1], "angle_deg": 90.0, "s0": 0.0, "v": 0.5, "a": 0.1}],
    })
    .to_string();
    let a = Mechanism::from_json(&sketch).unwrap();
    let b = Mechanism::from_json(&loops).unwrap();
    let c = Mechanism::from_json(&serde_json::to_string(&a.to_loop_file()).unwrap()).unwrap();
    let d = Mechanism::from_sketch(&b.to_sketch().unwrap()).unwrap();
    assert_eq!(d.to_sketch().unwrap().ends.len(), 1);
    let sa = sweep(&a, 100, 0.01);
    for m in [&b, &c, &d] {
        for (k, s) in sweep(m, 100, 0.01).iter().enumerate() {
            for name in ["O", "A", "E"] {
                let (p, q) = (sa[k].joints[joint(&a, name)], s.joints[joint(m, name)]);
                assert!(
                    (p.p - q.p).length() <= 1e-12,
                    "step {k} {name}: {} vs {}",
                    p.p,
                    q.p
                );
                assert!((p.v - q.v).length() <= 1e-12);
                assert!((p.a - q.a).length() <= 1e-12);
            }
        }
    }
}

/// With no drivers, an open arm is driven at its joints (the paper's default, a link per degree
/// of freedom), never at its virtual vector; a branch hung on a four-bar gets one of its own.
#[test]
fn default_drivers_drive_the_chain_not_its_virtual_vector() {
    let text = json!({
        "joints": [{"id": "O", "x": 0, "y": 0, "ground": true}, {"id": "A", "x": 2, "y": 0}, {"id": "B", "x": 3, "y": 1}, {"id": "E", "x": 4, "y": 1}],
        "links": [{"id": "l1", "joints": ["O", "A"]}, {"id": "l2", "joints": ["A", "B"]}, {"id": "l3", "joints": ["B", "E"]}],
    })
    .to_string();
    let m = Mechanism::from_json(&text).unwrap();
    let driven: Vec<&str> = m
        .sketch()
        .as_ref()
        .unwrap()
        .drivers
        .iter()
        .map(|d| d.link().unwrap())
        .collect();
    assert_eq!(driven, ["l1", "l2", "l3"]);
    let mut four = Mechanism::default_four_bar().sketch().cloned().unwrap();
    four.drivers.clear();
    four.joints.push(nbar_solver::format::SketchJoint {
        id: "E".into(),
        x: 1.0,
        y: 8.0,
        ground: false,
    });
    four.links.push(nbar_solver::format::SketchLink {
        id: "branch".into(),
        joints: vec!["B".into(), "E".into()],
        ground: false,
        extensible: false,
    });
    let m = Mechanism::from_sketch(&four).unwrap();
    let driven: Vec<&str> = m
        .sketch()
        .as_ref()
        .unwrap()
        .drivers
        .iter()
        .map(|d| d.link().unwrap())
        .collect();
    assert_eq!(driven.len(), 2);
    assert!(driven.contains(&"branch"), "{driven:?}");
    assert!(m.system().vector_index("virtual:E").is_some());
    // A coupler point of a closed loop needs no virtual vector.
    let m = common::example("coupler-point.json");
    assert!(
        !m.system()
            .vectors
            .iter()
            .any(|v| matches!(v.role, Role::Virtual { .. }))
    );
}

/// Listed ends: a base of the user's choosing (a ground joint or a point), an end where nothing
/// needs one (the polar coordinates of a coupler point), each reported as a vector.
#[test]
fn listed_ends_take_their_base() {
    let text = json!({
        "joints": [{"id": "O", "x": 0, "y": 0, "ground": true}, {"id": "A", "x": 2, "y": 0}, {"id": "E", "x": 3, "y": 1}],
        "links": [{"id": "upper", "joints": ["O", "A"]}, {"id": "fore", "joints": ["A", "E"]}],
        "ends": [{"joint": "E", "from": [5, 0]}],
    })
    .to_string();
    let m = Mechanism::from_json(&text).unwrap();
    let k = vector(&m, "virtual:E");
    let s = m.initial_state().unwrap();
    let base = s.joints[joint(&m, "E.base")].p;
    assert_eq!(base, DVec2::new(5.0, 0.0));
    assert!((s.vectors[k].r - 5f64.sqrt()).abs() <= 1e-14);
    let m = common::example("fourbar-crank-rocker.json");
    let mut sketch = m.sketch().cloned().unwrap();
    sketch.ends.push(nbar_solver::format::SketchEnd {
        joint: "B".into(),
        from: Some("O4".into()),
    });
    let m2 = Mechanism::from_sketch(&sketch).unwrap();
    let s = m2.initial_state().unwrap();
    let k = vector(&m2, "virtual:B");
    let (b, o4) = (s.joints[joint(&m2, "B")].p, s.joints[joint(&m2, "O4")].p);
    assert!((s.vectors[k].r - (b - o4).length()).abs() <= 1e-12);
}

/// Bad ends and path drivers are refused with a message naming them.
#[test]
fn bad_ends_and_paths_are_refused_by_name() {
    let base = |ends: serde_json::Value, drivers: serde_json::Value| {
        json!({
            "joints": [{"id": "O", "x": 0, "y": 0, "ground": true}, {"id": "A", "x": 2, "y": 0}, {"id": "E", "x": 3, "y": 1}],
            "links": [{"id": "upper", "joints": ["O", "A"]}, {"id": "fore", "joints": ["A", "E"]}],
            "ends": ends,
            "drivers": drivers,
        })
        .to_string()
    };
    let line = |extra: serde_json::Value| {
        let mut d = json!({"kind": "line", "end": "E", "angle_deg": 90, "v": 1});
        for (k, v) in extra.as_object().unwrap() {
            d[k] = v.clone();
        }
        json!([d])
    };
    let cases = [
        (base(json!([{"joint": "O"}]), json!([])), "end `O`"),
        (base(json!([{"joint": "Q"}]), json!([])), "`Q`"),
        (
            base(json!([{"joint": "E", "from": "A"}]), json!([])),
            "not a ground joint",
        ),
        (
            base(json!([{"joint": "E", "from": [3, 1]}]), json!([])),
            "free end `E`",
        ),
        (
            base(json!([]), json!([{"kind": "line", "end": "E", "v": 1}])),
            "needs `angle_deg`",
        ),
        (
            base(
                json!([]),
                json!([{"kind": "circle", "end": "E", "centre": [3, 1], "omega": 1}]),
            ),
            "no radius",
        ),
        (
            base(json!([]), json!([{"kind": "circle", "end": "E", "omega": 1}])),
            "needs `centre`",
        ),
        (
            base(json!([]), line(json!({"centre": [1, 1]}))),
            "belongs to a circle",
        ),
        (
            base(
                json!([]),
                json!([{"kind": "line", "link": "upper", "angle_deg": 0, "v": 1}]),
            ),
            "name its `end`",
        ),
        (
            base(json!([]), line(json!({"link": "upper"}))),
            "names only the `end`",
        ),
        (base(json!([]), line(json!({"omega": 1}))), "`omega`"),
        (
            base(
                json!([]),
                json!([{"kind": "line", "end": "O", "angle_deg": 0, "v": 1}]),
            ),
            "ground joint",
        ),
        (
            base(
                json!([]),
                json!([{"kind": "angle", "end": "E", "omega": 1}, {"kind": "circle", "end": "E", "centre": [2, 1], "omega": 1}]),
            ),
            "two drivers",
        ),
        (base(json!([]), line(json!({"start": [1e300, 0]}))), "start"),
    ];
    for (text, want) in cases {
        let e = Mechanism::from_json(&text).expect_err(&text).to_string();
        assert!(e.contains(want), "{text}\n→ {e}\n(wanted `{want}`)");
    }
    // The loop form: a path needs a virtual vector, and the loop form's start or radius.
    let loops = |virt: bool, driver: serde_json::Value| {
        json!({
            "form": "loops",
            "vectors": [
                {"id": "upper", "from": "O", "to": "A", "r": 2, "theta_deg": "unknown"},
                {"id": "fore", "from": "A", "to": "E", "r": 1.5, "theta_deg": "unknown"},
                {"id": "reach", "from": "O", "to": "E", "r": "driven", "theta_deg": "driven", "virtual": virt}
            ],
            "loops": [{"id": "1", "terms": ["upper", "fore", "-reach"]}],
            "drivers": [driver],
        })
        .to_string()
    };
    for (text, want) in [
        (
            loops(
                false,
                json!({"kind": "line", "vector": "reach", "start": [3, 0], "angle_deg": 90, "s0": 0}),
            ),
            "`\"virtual\": true`",
        ),
        (
            loops(
                true,
                json!({"kind": "line", "vector": "reach", "angle_deg": 90, "s0": 0}),
            ),
            "needs `start`",
        ),
        (
            loops(
                true,
                json!({"kind": "circle", "vector": "reach", "centre": [3, 0], "theta0_deg": 0}),
            ),
            "needs `radius`",
        ),
        (
            loops(
                true,
                json!({"kind": "circle", "vector": "reach", "centre": [3, 0], "radius": -1, "theta0_deg": 0}),
            ),
            "positive",
        ),
        (
            loops(
                true,
                json!({"kind": "line", "vector": "reach", "start": [0, 0], "angle_deg": 90, "s0": 0}),
            ),
            "tail",
        ),
    ] {
        let e = Mechanism::from_json(&text).expect_err(&text).to_string();
        assert!(e.contains(want), "{text}\n→ {e}\n(wanted `{want}`)");
    }
}

/// The workspace annulus of serial revolute arms: outer Σl, inner max(0, 2·max l − Σl) about the
/// pivot, checked against the farthest and nearest the end comes over a sweep of every joint; no
/// annulus for a chain hung on a closed loop (its links are not free) or one with a slider.
#[test]
fn workspaces_are_the_annuli_of_serial_arms() {
    let mut rng = Rng(0xfeed_5eed);
    for case in 0..30 {
        let n = 2 + case % 3;
        let lengths: Vec<f64> = (0..n).map(|_| rng.range(0.2, 3.0)).collect();
        let angles: Vec<f64> = (0..n).map(|_| rng.range(-3.0, 3.0)).collect();
        let text = arm(&lengths, &angles, &vec![0.0; n], &vec![0.0; n]).to_string();
        let m = Mechanism::from_json(&text).unwrap();
        let w = nbar_solver::open::workspaces(m.system());
        assert_eq!(w.len(), 1, "{text}");
        let total: f64 = lengths.iter().sum();
        let longest = lengths.iter().copied().fold(0.0, f64::max);
        assert!((w[0].outer - total).abs() <= 1e-12 * total);
        assert!((w[0].inner - (2.0 * longest - total).max(0.0)).abs() <= 1e-12 * total);
        assert_eq!(w[0].centre, DVec2::ZERO);
        // The end's distance from the pivot over a grid of joint angles stays within the annulus
        // and comes near both radii.
        let (mut near, mut far) = (f64::INFINITY, 0.0f64);
        let grid = 24usize;
        for k in 0..grid.pow(n as u32 - 1) {
            let mut p = lengths[0] * DVec2::X;
            let mut rest = k;
            for l in &lengths[1..] {
                let th = std::f64::consts::TAU * (rest % grid) as f64 / grid as f64;
                rest /= grid;
                p += *l * DVec2::from_angle(th);
            }
            near = near.min(p.length());
            far = far.max(p.length());
        }
        assert!(near >= w[0].inner - 1e-12 && far <= w[0].outer + 1e-12);
        assert!(
            far >= 0.97 * w[0].outer && near <= w[0].inner + 0.1 * total,
            "{near} {far} {w:?}"
        );
    }
    let m = Mechanism::from_json(&json!(common::shapes_branched()).to_string()).unwrap();
    assert!(nbar_solver::open::workspaces(m.system()).is_empty());
    let rp = json!({
        "joints": [{"id": "O", "x": 0, "y": 0, "ground": true}, {"id": "A", "x": 2, "y": 0}, {"id": "E", "x": 1, "y": 0}],
        "links": [{"id": "arm", "joints": ["O", "A"]}],
        "sliders": [{"id": "s", "joint": "E", "on": "arm", "through": "O", "toward": "A"}],
        "drivers": [{"kind": "angle", "link": "arm", "omega": 1}, {"kind": "length", "slider": "s", "v": 0.1}],
    });
    let m = Mechanism::from_json(&rp.to_string()).unwrap();
    let w = nbar_solver::open::workspaces(m.system());
    assert!(
        w.iter()
            .all(|w| m.system().vectors[w.vector].to.map(|j| j.0) != m.system().joint_index("E")),
        "{w:?}"
    );
}

/// The spline through a table: it passes through every point, its value, slope and curvature are
/// continuous at every knot (C², checked from both sides), a closed one joins up at its first point,
/// points on a line give that line at unit speed in s, and central differences of the value give its
/// derivatives.
#[test]
fn the_table_spline_interpolates_smoothly() {
    use nbar_solver::spline::Spline;
    let mut rng = Rng(0x5e11_ab1e);
    for case in 0..40 {
        let closed = case % 2 == 0;
        let n = 3 + case % 7;
        let pts: Vec<DVec2> = (0..n)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                DVec2::from_angle(a) * rng.range(0.5, 2.0)
                    + DVec2::new(rng.range(-0.2, 0.2), rng.range(-0.2, 0.2))
            })
            .collect();
        let sp = Spline::new(pts.clone(), closed).unwrap();
        // The knots: cumulative chords.
        let mut s = 0.0;
        let segments = if closed { n } else { n - 1 };
        for k in 0..=segments {
            let [p, ..] = sp.eval(s).unwrap();
            assert!((p - pts[k % n]).length() <= 1e-12, "case {case}: knot {k}");
            if k > 0 && k < segments || closed {
                let (a, b) = (sp.eval(s - 1e-9).unwrap(), sp.eval(s + 1e-9).unwrap());
                assert!(
                    (a[1] - b[1]).length() <= 1e-6,
                    "case {case}: slope jumps at knot {k}"
                );
                assert!(
                    (a[2] - b[2]).length() <= 1e-5,
                    "case {case}: curvature jumps at knot {k}"
                );
            }
            if k < segments {
                s += (pts[(k + 1) % n] - pts[k]).length();
            }
        }
        assert!((sp.length() - s).abs() <= 1e-12);
        // Central differences inside a segment.
        let t = 0.37 * sp.length();
        let h = 1e-5;
        let [_, d1, d2] = sp.eval(t).unwrap();
        let (p, m) = (sp.eval(t + h).unwrap()[0], sp.eval(t - h).unwrap()[0]);
        assert!(((p - m) / (2.0 * h) - d1).length() <= 1e-7);
        assert!(
            ((sp.eval(t + h).unwrap()[1] - sp.eval(t - h).unwrap()[1]) / (2.0 * h) - d2).length() <= 1e-6
        );
        if closed {
            assert!((sp.eval(t + sp.length()).unwrap()[0] - sp.eval(t).unwrap()[0]).length() <= 1e-12);
        } else {
            assert!(sp.eval(-1e-9).is_none() && sp.eval(sp.length() + 1e-9).is_none());
        }
    }
    // On a line: the line itself, at unit speed, no curvature.
    let line: Vec<DVec2> = [0.0, 0.7, 1.1, 2.6]
        .iter()
        .map(|&x| DVec2::new(1.0, 2.0) + x * DVec2::new(0.6, 0.8))
        .collect();
    let sp = Spline::new(line, false).unwrap();
    for k in 0..=26 {
        let [p, d1, d2] = sp.eval(0.1 * k as f64).unwrap();
        assert!((p - DVec2::new(1.0, 2.0) - 0.1 * k as f64 * DVec2::new(0.6, 0.8)).length() <= 1e-12);
        assert!((d1 - DVec2::new(0.6, 0.8)).length() <= 1e-12 && d2.length() <= 1e-12);
    }
    assert!(Spline::new(vec![DVec2::ZERO, DVec2::ZERO, DVec2::X], false).is_err());
    assert!(Spline::new(vec![DVec2::ZERO, DVec2::X], true).is_err());
}

/// A 2R arm driven through a table of points: the end passes through each point (at s = the
/// chords before it), round and round when closed; an open table's end is a limit that names the
/// path; the loop form and conversions keep the table.
#[test]
fn the_end_follows_a_table_of_points() {
    let pts = [[3.0, 1.0], [2.8, 1.6], [2.3, 1.9], [2.1, 1.2]];
    let arm = |closed: bool| {
        json!({
            "joints": [{"id": "O", "x": 0, "y": 0, "ground": true}, {"id": "A", "x": 2, "y": 0}, {"id": "E", "x": 3, "y": 1}],
            "links": [{"id": "upper", "joints": ["O", "A"]}, {"id": "fore", "joints": ["A", "E"]}],
            "drivers": [{"kind": "points", "end": "E", "points": pts, "closed": closed, "v": 0.5}],
        })
        .to_string()
    };
    let m = Mechanism::from_json(&arm(true)).unwrap();
    let e = joint(&m, "E");
    let chords: Vec<f64> = (0..4)
        .map(|k| (DVec2::from(pts[(k + 1) % 4]) - DVec2::from(pts[k])).length())
        .collect();
    let total: f64 = chords.iter().sum();
    let mut s_at = 0.0;
    let mut state = m.initial_state().unwrap();
    for lap in 0..2 {
        for k in 0..4 {
            let t = (lap as f64 * total + s_at) / 0.5;
            state = common::state_at(&m, t, &state);
            assert!(
                (state.joints[e].p - DVec2::from(pts[k])).length() <= 1e-12,
                "lap {lap} point {k}"
            );
            s_at += chords[k];
        }
        s_at = 0.0;
    }
    check_rates_by_finite_differences(&m, 1.3, &common::state_at(&m, 1.3, &state), 1e-6);
    let options = SimulationOptions {
        schedule: Schedule::Time { dt: 0.05, steps: 200 },
        ..Default::default()
    };
    let m = Mechanism::from_json(&arm(false)).unwrap();
    let mut sim = Simulation::new(&m, options).unwrap();
    while sim.advance().unwrap() {}
    let Some(Event::Limit { value, reason, .. }) = sim.events().first() else {
        panic!("{:?}", sim.events())
    };
    let open_length: f64 = chords[..3].iter().sum();
    assert!((value - open_length).abs() <= 1e-8, "{value} vs {open_length}");
    assert!(
        matches!(reason, SolveError::PastPathEnd { end, .. } if end == "E"),
        "{reason}"
    );
    let c = Mechanism::from_json(&serde_json::to_string(&m.to_loop_file()).unwrap()).unwrap();
    let d = Mechanism::from_sketch(&c.to_sketch().unwrap()).unwrap();
    for (p, q) in sweep(&m, 40, 0.05).iter().zip(&sweep(&d, 40, 0.05)) {
        assert!((p.joints[e].p - q.joints[joint(&d, "E")].p).length() <= 1e-12);
    }
    for (text, want) in [
        (
            arm(false).replace("\"closed\":false", "\"closed\":false,\"angle_deg\":3"),
            "`angle_deg` belongs to a line",
        ),
        (
            arm(false).replace("[2.8,1.6]", "[3.0,1.0]"),
            "repeats the one before it",
        ),
    ] {
        let e = Mechanism::from_json(&text).expect_err(&text).to_string();
        assert!(e.contains(want), "{text}\n→ {e}");
    }
}
