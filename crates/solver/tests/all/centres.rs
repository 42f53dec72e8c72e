//! Instant centres on random mechanisms of every class (the differential test's generators, plus
//! perturbed copies of Jansen's leg, the triad ten-bar and the crank-driven cylinder, and elliptical
//! trammels: two blocks on the ground), at
//! every step of a turn, against what is derived independently of `Centres`:
//!
//! * **velocities**: every joint's velocity relative to the other body of a pair is
//!   Δω J (P − I) for the pair's centre I (≤ 1e-10 of the step's fastest motion), and a pair whose
//!   centre is at infinity has no relative turn and its relative velocity across the direction;
//! * **central differences**: the centres from velocities that are central differences of the solved
//!   positions at t ± h, not the solver's velocities, agree in homogeneous coordinates to 1e-6;
//! * **Kennedy's theorem**: the centres of every three bodies are collinear (normalised determinant
//!   ≤ 1e-9);
//! * **closed forms**: a four-bar's I₁₃ is where its crank and rocker lines cross, I₂₄ where its
//!   coupler line crosses the ground line; a slider-crank's rod centre is where the crank line crosses
//!   the normal to the slide at the slider; the four-bar's ω_out/ω_in from its centres (positions only)
//!   equals the solved ratio (1e-9).
#![allow(clippy::unwrap_used)]

use crate::common;

use common::shapes::*;
use glam::DVec2;
use nbar_solver::{
    Branching, Centres, InstantCentre, Mechanism, State, centres::Primary, centres::collinearity,
    centres::intersect,
};
use proptest::prelude::*;
use proptest::test_runner::{RngSeed, TestCaseError};
use serde_json::Value;

/// Steps of one turn.
const STEPS: usize = 48;
const DT: f64 = std::f64::consts::TAU / STEPS as f64;

fn j(z: DVec2) -> DVec2 {
    DVec2::new(-z.y, z.x)
}

/// The homogeneous coordinates of a centre with their sign fixed (largest component positive), so
/// two may be compared.
fn homogeneous(k: InstantCentre, c: DVec2, s: f64) -> Option<[f64; 3]> {
    k.homogeneous(c, s).map(normalise)
}

fn normalise(h: [f64; 3]) -> [f64; 3] {
    let n = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
    let big = h
        .iter()
        .copied()
        .fold(0.0f64, |m, x| if x.abs() > m.abs() { x } else { m });
    h.map(|x| x / n * big.signum())
}

/// The state's fastest motion, |v| of a joint or |ω| × size.
fn speed(m: &Mechanism, s: &State) -> f64 {
    let v = s.joints.iter().map(|j| j.v.length()).fold(0.0, f64::max);
    let w = s.vectors.iter().map(|v| v.omega.abs()).fold(0.0, f64::max);
    v.max(w * m.system().size())
}

/// Body `b`'s velocity field at `p`: v(anchor) + ω J (p − anchor), from the state's joints.
fn field(c: &Centres, b: usize, s: &State, p: DVec2) -> DVec2 {
    let body = &c.bodies[b];
    let Some(angle) = body.angle else {
        return DVec2::ZERO;
    };
    let a = s.joints[body.joints[0]];
    a.v + s.vectors[angle].omega * j(p - a.p)
}

/// The checks of the module's doc at one state; `before`/`after` are the solves at t ∓ h.
fn check_state(m: &Mechanism, c: &Centres, s: &State, fd: Option<&Differences>) -> Result<(), String> {
    let size = m.system().size();
    let centre = s.joints.iter().map(|j| j.p).sum::<DVec2>() / s.joints.len().max(1) as f64;
    let fast = speed(m, s);
    let mut out = Vec::new();
    c.compute(s, &mut out);
    let omega = |b: usize, s: &State| c.bodies[b].angle.map_or(0.0, |v| s.vectors[v].omega);
    for (k, pair) in c.pairs.iter().enumerate() {
        let (a, b) = (pair.a, pair.b);
        let dw = omega(a, s) - omega(b, s);
        // Joints of both bodies, each moving with the first body relative to the second.
        for &jt in c.bodies[a].joints.iter().chain(&c.bodies[b].joints) {
            let p = s.joints[jt].p;
            let rel = field(c, a, s, p) - field(c, b, s, p);
            let err = match out[k] {
                InstantCentre::At(i) => (rel - dw * j(p - i)).length(),
                InstantCentre::Infinity(d) => rel.dot(d).abs() + (dw * size).abs(),
                InstantCentre::Undefined => rel.length() + (dw * size).abs(),
            };
            if err > 1e-10 * fast {
                return Err(format!(
                    "{}: joint {jt}: relative velocity off by {err:e} (speed {fast:e}): {:?}",
                    c.label(k),
                    out[k]
                ));
            }
        }
        if let Some(Primary::Pin(jt)) = pair.primary {
            // The formula from velocities alone puts a pin's centre on the pin.
            if let InstantCentre::At(i) = c.between(a, b, s) {
                let off = (i - s.joints[jt].p).length();
                if dw.abs() * size > 1e-6 * fast && off > 1e-9 * size {
                    return Err(format!(
                        "{}: the pin's centre is {off:e} from the pin",
                        c.label(k)
                    ));
                }
            }
        }
        if let Some(d) = fd {
            // Velocities as central differences of the solved positions.
            let (va, wa) = d.body(c, a);
            let (vb, wb) = d.body(c, b);
            let anchor = |bd: usize, s: &State| s.joints[c.bodies[bd].joints[0]].p;
            let (pa, pb) = (anchor(a, s), anchor(b, s));
            let w = va - (vb + wb * j(pa - pb));
            let dwf = wa - wb;
            // Only where the relative motion is well above the differences' error.
            if w.length().max((dwf * size).abs()) > 1e-3 * fast {
                let q = j(w) + dwf * (pa - centre);
                let fd_h = normalise([q.x / size, q.y / size, dwf]);
                if let Some(got) = homogeneous(out[k], centre, size) {
                    let diff = fd_h
                        .iter()
                        .zip(&got)
                        .map(|(x, y)| (x - y).abs())
                        .fold(0.0, f64::max);
                    let diff_neg = fd_h
                        .iter()
                        .zip(&got)
                        .map(|(x, y)| (x + y).abs())
                        .fold(0.0, f64::max);
                    if diff.min(diff_neg) > 1e-6 {
                        return Err(format!(
                            "{} ({} – {}, {:?}): {:?} but central differences give {fd_h:?} (off {diff:e})",
                            c.label(k),
                            c.bodies[a].name,
                            c.bodies[b].name,
                            pair.primary,
                            out[k]
                        ));
                    }
                }
            }
        }
    }
    // Kennedy: every three bodies.
    let n = c.bodies.len();
    for a in 0..n {
        for b in a + 1..n {
            for d in b + 1..n {
                let ks = [
                    c.pair_index(a, b).unwrap(),
                    c.pair_index(a, d).unwrap(),
                    c.pair_index(b, d).unwrap(),
                ];
                if let Some(det) = collinearity(ks.map(|k| out[k]), centre, size)
                    && det > 1e-9
                {
                    return Err(format!(
                        "Kennedy: {} {} {} not collinear (det {det:e}): {:?}",
                        c.label(ks[0]),
                        c.label(ks[1]),
                        c.label(ks[2]),
                        ks.map(|k| out[k])
                    ));
                }
            }
        }
    }
    // Four-bar loops: ω_out/ω_in from the centres (positions only).
    for fb in m.system().four_bars() {
        let (wi, wo) = (s.vectors[fb.input].omega, s.vectors[fb.output].omega);
        if wi.abs() < 1e-6 * fast / size {
            continue;
        }
        if let Some(r) = fb.velocity_ratio(m.system(), s) {
            let want = wo / wi;
            if (r - want).abs() > 1e-9 * want.abs().max(1.0) {
                return Err(format!(
                    "loop {}: ω_out/ω_in {r} from the centres, {want} solved",
                    fb.loop_index
                ));
            }
        }
    }
    Ok(())
}

/// The velocities of every joint and the angular velocities of every vector at t, by central
/// differences of solved positions, Richardson-extrapolated: D(h) = (q(t+h) − q(t−h))/2h,
/// (4D(h/2) − D(h))/3, with h = 1e-4 × the state's shortest time scale (1/|ω|, 1/√|α|).
struct Differences {
    joints: Vec<DVec2>,
    omegas: Vec<f64>,
}

impl Differences {
    /// Body `b`'s anchor velocity and ω (zero for the ground).
    fn body(&self, c: &Centres, b: usize) -> (DVec2, f64) {
        let body = &c.bodies[b];
        match body.angle {
            None => (DVec2::ZERO, 0.0),
            Some(v) => (self.joints[body.joints[0]], self.omegas[v]),
        }
    }
}

fn differences(m: &Mechanism, t: f64, s: &State) -> Option<Differences> {
    let w = s.vectors.iter().map(|v| v.omega.abs()).fold(1e-3, f64::max);
    let al = s.vectors.iter().map(|v| v.alpha.abs()).fold(1e-6, f64::max);
    let h = 1e-4 * (1.0 / w).min(1.0 / al.sqrt());
    let at = |dt: f64| -> Option<State> {
        let mut x = s.clone();
        m.plan()
            .solve(&m.input_at(t + dt), Branching::Keep, &mut x)
            .ok()
            .map(|()| x)
    };
    let d = |h: f64| -> Option<(Vec<DVec2>, Vec<f64>)> {
        let (b, a) = (at(-h)?, at(h)?);
        Some((
            b.joints
                .iter()
                .zip(&a.joints)
                .map(|(b, a)| (a.p - b.p) / (2.0 * h))
                .collect(),
            b.vectors
                .iter()
                .zip(&a.vectors)
                .map(|(b, a)| (a.theta - b.theta) / (2.0 * h))
                .collect(),
        ))
    };
    let (j1, w1) = d(h)?;
    let (j2, w2) = d(h / 2.0)?;
    Some(Differences {
        joints: j1.iter().zip(&j2).map(|(x, y)| (4.0 * *y - *x) / 3.0).collect(),
        omegas: w1.iter().zip(&w2).map(|(x, y)| (4.0 * y - x) / 3.0).collect(),
    })
}

/// Runs one turn (or up to a limit) of `sketch`, checking every state; finite differences at every
/// fourth step.
fn run(
    sketch: &Value,
    extra: impl Fn(&Mechanism, &Centres, &State) -> Result<(), String>,
) -> Result<usize, TestCaseError> {
    let Ok(m) = Mechanism::from_json(&sketch.to_string()) else {
        return Err(TestCaseError::reject("not a mechanism"));
    };
    let c = Centres::new(m.system());
    let Ok(mut s) = m.initial_state() else {
        return Err(TestCaseError::reject("does not assemble"));
    };
    let mut steps = 0;
    for k in 0..STEPS {
        let t = k as f64 * DT;
        let mut next = s.clone();
        if m.plan()
            .solve(&m.input_at(t), Branching::Nearest, &mut next)
            .is_err()
        {
            break;
        }
        s = next;
        let fd = if k % 4 == 0 { differences(&m, t, &s) } else { None };
        check_state(&m, &c, &s, fd.as_ref())
            .and_then(|()| extra(&m, &c, &s))
            .map_err(|e| TestCaseError::fail(format!("t = {t}: {e}\n{sketch}")))?;
        steps += 1;
    }
    Ok(steps)
}

fn none(_: &Mechanism, _: &Centres, _: &State) -> Result<(), String> {
    Ok(())
}

fn point(c: &Centres, s: &State, a: &str, b: &str) -> Result<DVec2, String> {
    let (a, b) = (c.body_index(a).unwrap(), c.body_index(b).unwrap());
    match c.centre(c.pair_index(a, b).unwrap(), s) {
        InstantCentre::At(p) => Ok(p),
        other => Err(format!("{a}–{b}: {other:?}")),
    }
}

/// The four-bar's secondary centres by construction.
fn four_bar_closed_form(m: &Mechanism, c: &Centres, s: &State) -> Result<(), String> {
    let p = |name: &str| s.joints[m.system().joints.iter().position(|j| j.name == name).unwrap()].p;
    let (o2, o4, a, b) = (p("O2"), p("O4"), p("A"), p("B"));
    let size = m.system().size();
    for (pair, want) in [
        (("ground", "coupler"), intersect(o2, a - o2, o4, b - o4)),
        (("crank", "rocker"), intersect(o2, o4 - o2, a, b - a)),
    ] {
        let Some(want) = want else { continue };
        if want.length() > 1e4 * size {
            continue;
        }
        let got = point(c, s, pair.0, pair.1)?;
        if (got - want).length() > 1e-9 * size.max(want.length()) {
            return Err(format!("{pair:?}: {got} but the lines cross at {want}"));
        }
    }
    Ok(())
}

/// The slider-crank's rod centre: the crank line and the slide's normal at the slider.
fn slider_crank_closed_form(m: &Mechanism, c: &Centres, s: &State) -> Result<(), String> {
    let p = |name: &str| s.joints[m.system().joints.iter().position(|j| j.name == name).unwrap()].p;
    let (o, a, b) = (p("O"), p("A"), p("B"));
    let slide = m
        .system()
        .vectors
        .iter()
        .position(|v| matches!(v.role, nbar_solver::system::Role::Slider { .. }))
        .unwrap();
    let dir = DVec2::from_angle(s.vectors[slide].theta);
    let size = m.system().size();
    if let Some(want) = intersect(o, a - o, b, j(dir))
        && want.length() < 1e4 * size
    {
        let got = point(c, s, "ground", "rod")?;
        if (got - want).length() > 1e-9 * size.max(want.length()) {
            return Err(format!("rod: {got} but the lines cross at {want}"));
        }
    }
    Ok(())
}

/// A bar whose ends slide on two ground lines through one point, at random angles (two blocks on
/// the ground: their centre with each other is where the lines' normals at the ends cross).
fn trammel(c: &[f64]) -> Value {
    let o = pt(c, 0);
    let (a1, a2) = (c[2], c[2] + 0.3 + (c[3] + 5.0) / 10.0 * 2.5);
    let a = o + (1.0 + c[4].abs()) * DVec2::from_angle(a1);
    let b = o + (1.0 + c[5].abs()) * DVec2::from_angle(a2);
    serde_json::json!({
        "joints": [joint("O", o, true), joint("A", a, false), joint("B", b, false)],
        "links": [link("bar", &["A", "B"])],
        "sliders": [
            {"id": "sA", "joint": "A", "on": "ground", "through": "O", "angle_deg": a1.to_degrees()},
            {"id": "sB", "joint": "B", "on": "ground", "through": "O", "angle_deg": a2.to_degrees()},
        ],
        "drivers": [{"kind": "angle", "link": "bar", "about": "A", "toward": "B", "omega": 1.0, "alpha": 0.0}],
    })
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 24,
        max_global_rejects: 1 << 20,
        rng_seed: RngSeed::Fixed(0x6963_6e74),
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]
    #[test]
    fn four_bars(c in coords(9)) { run(&four_bar(&c), four_bar_closed_form)?; }
    #[test]
    fn change_point_four_bars(c in change_point_coords()) {
        let sketch = change_point_four_bar(c.0, c.1, c.2, c.3, c.4, c.5);
        prop_assume!(sketch.is_some());
        run(&sketch.unwrap(), four_bar_closed_form)?;
    }
    #[test]
    fn slider_cranks(c in coords(9)) { run(&slider_crank(&c), slider_crank_closed_form)?; }
    #[test]
    fn inverted_slider_cranks(c in coords(9)) { run(&inverted_slider_crank(&c), none)?; }
    #[test]
    fn watt_six_bars(c in coords(14)) { run(&watt1(&c), none)?; run(&watt2(&c), none)?; }
    #[test]
    fn stephenson_six_bars(c in coords(14)) {
        run(&stephenson1(&c), none)?;
        run(&stephenson2(&c), none)?;
        run(&stephenson3(&c), none)?;
    }
    #[test]
    fn jansen_legs(c in unit_coords(16)) { run(&perturbed("jansen.json", &c, 0.02), none)?; }
    #[test]
    fn triad_ten_bars(c in unit_coords(26)) { run(&perturbed("triad-tenbar.json", &c, 0.02), none)?; }
    #[test]
    fn elliptical_trammels(c in coords(6)) { run(&trammel(&c), none)?; }
    #[test]
    fn crank_cylinders(c in unit_coords(16)) { run(&perturbed("crank-cylinder.json", &c, 0.02), none)?; }
    #[test]
    fn open_arms(c in coords(14)) { run(&arm_2r(&c), none)?; run(&arm_3r(&c), none)?; run(&arm_2r_line(&c), none)?; }
    #[test]
    fn prismatic_blocks(c in coords(10)) {
        run(&block_slider_crank(&c), none)?;
        run(&swinging_block(&c), none)?;
        if let Some(y) = scotch_yoke(&c) { run(&y, none)?; }
    }
}

/// Every shipped example, unperturbed, over a turn.
#[test]
fn every_example() {
    let dir = format!("{}/../../assets/examples", env!("CARGO_MANIFEST_DIR"));
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let sketch: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let steps = run(&sketch, none).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(steps > 0, "{}", path.display());
    }
}

/// The default four-bar's bodies and pairs: four bodies, six centres, the four pins primary, and the
/// textbook numbering in the labels.
#[test]
fn the_four_bar_has_six_centres_four_of_them_pins() {
    let m = Mechanism::default_four_bar();
    let c = Centres::new(m.system());
    assert_eq!(c.bodies.len(), 4);
    assert_eq!(c.pairs.len(), 6);
    assert_eq!(
        c.pairs
            .iter()
            .filter(|p| matches!(p.primary, Some(Primary::Pin(_))))
            .count(),
        4
    );
    assert_eq!(c.label(0), "I₁₂");
    let s = m.initial_state().unwrap();
    for k in 0..6 {
        assert!(matches!(c.centre(k, &s), InstantCentre::At(_)), "{}", c.label(k));
    }
}

/// A slider-crank's block is a body: its centre with the ground is at infinity across the slide,
/// and a parallelogram's coupler translates, so its centre with the ground is at infinity too.
#[test]
fn translations_put_centres_at_infinity() {
    let m = common::example("slider-crank.json");
    let c = Centres::new(m.system());
    let block = c
        .bodies
        .iter()
        .position(|b| b.kind == nbar_solver::centres::BodyKind::Block)
        .unwrap();
    let s = m.initial_state().unwrap();
    let k = c.pair_index(0, block).unwrap();
    assert!(matches!(c.pairs[k].primary, Some(Primary::Slide(_))));
    let InstantCentre::Infinity(d) = c.centre(k, &s) else {
        panic!("{:?}", c.centre(k, &s))
    };
    let slide = c.bodies[block].angle.unwrap();
    assert!(d.dot(DVec2::from_angle(s.vectors[slide].theta)).abs() < 1e-12);
    // By the formula too.
    assert!(matches!(c.between(0, block, &s), InstantCentre::Infinity(_)));

    let chain = change_point_four_bar(2.0, 1.0, 2.0, 0, 1.0, true).unwrap();
    let text = chain.to_string();
    let m = Mechanism::from_json(&text).unwrap();
    let c = Centres::new(m.system());
    let s = m.initial_state().unwrap();
    let (g, coupler) = (c.body_index("ground").unwrap(), c.body_index("coupler").unwrap());
    let centre = c.centre(c.pair_index(g, coupler).unwrap(), &s);
    assert!(matches!(centre, InstantCentre::Infinity(_)), "{text}: {centre:?}");
}

/// Seen from another body (a kinematic inversion), every centre is the same point of the plane
/// carried into that body's frame (relative motion does not depend on the observer): on Jansen's leg
/// and the slider-crank, every inversion, over a turn.
#[test]
fn centres_do_not_depend_on_the_frame() {
    for name in ["jansen.json", "slider-crank.json", "crank-cylinder.json"] {
        let m = common::example(name);
        let c = Centres::new(m.system());
        let size = m.system().size();
        let (mut here, mut there) = (Vec::new(), Vec::new());
        for s in common::sweep(&m, 24, 0.25) {
            c.compute(&s, &mut here);
            for body in m.system().inversions() {
                let frame = nbar_solver::Inversion::of(m.system(), &body, &s);
                let seen = frame.invert(&s);
                c.compute(&seen, &mut there);
                for (k, (a, b)) in here.iter().zip(&there).enumerate() {
                    let ok = match (a, b) {
                        (InstantCentre::At(p), InstantCentre::At(q)) => {
                            (frame.point(*p, DVec2::ZERO, DVec2::ZERO)[0] - *q).length()
                                <= 1e-9 * size.max(q.length())
                        }
                        (InstantCentre::Infinity(d), InstantCentre::Infinity(e)) => {
                            let turned = DVec2::from_angle(-frame.angle[0]).rotate(*d);
                            turned.perp_dot(*e).abs() <= 1e-9
                        }
                        (InstantCentre::Undefined, InstantCentre::Undefined) => true,
                        _ => false,
                    };
                    assert!(
                        ok,
                        "{name}, seen from {}: {} {a:?} → {b:?}",
                        body.name,
                        c.label(k)
                    );
                }
            }
        }
    }
}

/// `--centres` lists: by number or name, in order, each once; errors name the item.
#[test]
fn pair_lists() {
    let m = common::example("slider-crank.json");
    let c = Centres::new(m.system());
    assert_eq!(c.parse_pairs("all").unwrap().len(), 6);
    assert_eq!(c.parse_pairs("").unwrap().len(), 6);
    let two = c.parse_pairs("3:1, ground:crank, 1:3").unwrap();
    assert_eq!(
        two,
        vec![c.pair_index(0, 2).unwrap(), c.pair_index(0, 1).unwrap()]
    );
    for (spec, says) in [
        ("1:5", "no body `5`"),
        ("1-3", "`1-3` is not a pair"),
        ("rod:rod", "`rod:rod` is not a pair"),
    ] {
        let e = c.parse_pairs(spec).unwrap_err().to_string();
        assert!(e.contains(says), "{spec}: {e}");
    }
}

/// The centrodes roll on each other without slipping: over any stretch of the run, the fixed and
/// the moving centrode of a pair have the same length (to the discretisation's 1e-4 over 3 600 steps),
/// and they touch at the centre of the state they are drawn at. The four-bar's coupler against the
/// ground, and Jansen's leg's coupler-like links.
#[test]
fn centrodes_roll_without_slipping() {
    for (name, a, b) in [
        ("fourbar-crank-rocker.json", "ground", "L3"),
        ("jansen.json", "ground", "j"),
        ("jansen.json", "ground", "ghi"),
    ] {
        let m = common::example(name);
        let c = Centres::new(m.system());
        let (ia, ib) = (
            c.body_index(a).unwrap_or_else(|| panic!("{name}: {a}")),
            c.body_index(b).unwrap_or_else(|| panic!("{name}: {b}")),
        );
        let pair = c.pair_index(ia, ib).unwrap();
        let run = common::sweep(&m, 3600, m.turn_dt() / 10.0);
        let now = &run[1234];
        let here = c.centre(pair, now).point().unwrap();
        let size = m.system().size();
        let [fixed, moving] = c.centrodes(pair, &run, now, here, 1e3 * size);
        let length = |lines: &Vec<Vec<DVec2>>| -> f64 {
            lines
                .iter()
                .flat_map(|l| l.windows(2))
                .map(|w| (w[1] - w[0]).length())
                .sum()
        };
        let (lf, lm) = (length(&fixed), length(&moving));
        assert!(lf > 0.1 * size, "{name}: {lf}");
        assert!(
            (lf - lm).abs() <= 1e-4 * lf,
            "{name} {a}–{b}: fixed {lf}, moving {lm}"
        );
        let touches = |lines: &Vec<Vec<DVec2>>| {
            lines
                .iter()
                .flatten()
                .any(|p| (*p - here).length() <= 1e-9 * size)
        };
        assert!(
            touches(&fixed) && touches(&moving),
            "{name}: both pass through the centre"
        );
    }
}

/// Kennedy's lines through a centre: for Jansen's leg, every pair at a few states, each third body's
/// two centres are points on one line with the pair's own centre.
#[test]
fn kennedy_lines_pass_through_their_centre() {
    let m = common::example("jansen.json");
    let c = Centres::new(m.system());
    let size = m.system().size();
    for s in common::sweep(&m, 6, 1.0) {
        let centre = s.joints.iter().map(|j| j.p).sum::<DVec2>() / s.joints.len() as f64;
        for k in 0..c.pairs.len() {
            let lines = c.kennedy_lines(k, &s);
            let own = c.centre(k, &s);
            for (third, p, q) in lines {
                let det =
                    collinearity([own, InstantCentre::At(p), InstantCentre::At(q)], centre, size).unwrap();
                assert!(det < 1e-9, "{} with body {}: {det:e}", c.label(k), third + 1);
            }
        }
    }
}
