//! Helpers shared by the solver's integration tests: loading the shipped examples, stepping with
//! branch continuity, and central finite differences as an independent check of rates.
#![allow(dead_code, clippy::unwrap_used)]

pub mod chains;
pub mod lagrange;
pub mod natural;
pub mod shapes;

use nbar_solver::{Branching, Mechanism, State};

/// Loads `assets/examples/<name>` from the workspace.
pub fn example(name: &str) -> Mechanism {
    let path = format!("{}/../../assets/examples/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    Mechanism::from_json(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Solves at time t, continuing the branch of `from`.
pub fn state_at(m: &Mechanism, t: f64, from: &State) -> State {
    let mut s = from.clone();
    m.plan()
        .solve(&m.input_at(t), Branching::Nearest, &mut s)
        .unwrap_or_else(|e| panic!("t = {t}: {e}"));
    s
}

/// The states at t = k·dt, k = 0..n, stepping with branch continuity from the initial state.
pub fn sweep(m: &Mechanism, n: usize, dt: f64) -> Vec<State> {
    let mut s = m.initial_state().unwrap();
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        s = state_at(m, k as f64 * dt, &s);
        out.push(s.clone());
    }
    out
}

/// Asserts |a − b| ≤ tol, printing both.
pub fn assert_close(what: &str, a: f64, b: f64, tol: f64) {
    assert!(
        (a - b).abs() <= tol,
        "{what}: {a} vs {b} (diff {:e}, tol {tol:e})",
        (a - b).abs()
    );
}

/// Checks every vector's ṙ, ω, r̈, α and every joint's velocity and acceleration at time t against
/// central differences of positions, D₁(h) = (q(t+h) − q(t−h))/2h and D₂(h) = (q(t+h) − 2q(t) + q(t−h))/h²,
/// each Richardson-extrapolated, (4D(h/2) − D(h))/3, to cancel the h² term (h = 1e-4·T for
/// velocities, 1e-3·T for accelerations, T the shortest of 1/|ω| and 1/√|α|). Agreement is relative to the largest value of each kind, ≤ `rel` (1e-6 in
/// the tests: the remaining truncation is O(h⁴) and the rounding ~ε·|q|/h² ≈ 1e-9 relative).
pub fn check_rates_by_finite_differences(m: &Mechanism, t: f64, at: &State, rel: f64) {
    check_rates(m, t, at, rel, false)
}

/// As [`check_rates_by_finite_differences`], but the accelerations against central differences of the
/// velocities (one derivative instead of two: accurate enough for poses where the motion is violent,
/// |ω| or √|α| tens of times the driver's rate, where second differences of positions in doubles
/// lose the 1e-6 — checked against 60-digit differences on such a case).
pub fn check_rates_by_finite_differences_of_velocities(m: &Mechanism, t: f64, at: &State, rel: f64) {
    check_rates(m, t, at, rel, true)
}

fn check_rates(m: &Mechanism, t: f64, at: &State, rel: f64, accel_from_velocities: bool) {
    // Steps scale with the motion's shortest time scale, 1/|ω| or 1/√|α|, so that ω·h and α·h² stay
    // small whatever the link ratios.
    let fastest = at
        .vectors
        .iter()
        .map(|v| v.omega.abs().max(v.alpha.abs().sqrt()))
        .fold(1e-6, f64::max);
    let hv = 1e-4 / fastest;
    let ha = 1e-3 / fastest;
    let at_t = |dt: f64| state_at(m, t + dt, at);
    let (v1p, v1m, v2p, v2m) = (at_t(hv), at_t(-hv), at_t(hv / 2.0), at_t(-hv / 2.0));
    let (a1p, a1m, a2p, a2m) = (at_t(ha), at_t(-ha), at_t(ha / 2.0), at_t(-ha / 2.0));
    let d1 = |p: f64, m: f64, h: f64| (p - m) / (2.0 * h);
    let d2 = |p: f64, c: f64, m: f64, h: f64| (p - 2.0 * c + m) / (h * h);
    let rich = |coarse: f64, fine: f64| (4.0 * fine - coarse) / 3.0;
    let vel_scale = at
        .vectors
        .iter()
        .map(|v| v.v.abs().max(v.omega.abs() * v.r.abs()))
        .chain(at.joints.iter().map(|j| j.v.length()))
        .fold(1e-300, f64::max);
    let acc_scale = at
        .vectors
        .iter()
        .map(|v| v.a.abs().max(v.alpha.abs() * v.r.abs()))
        .chain(at.joints.iter().map(|j| j.a.length()))
        .fold(1e-300, f64::max);
    let omega_scale = at.vectors.iter().map(|v| v.omega.abs()).fold(1e-300, f64::max);
    // Angular accelerations compare with ω² (a crank at constant ω has α = 0 exactly, and the
    // differences then show rounding of order ε·θ/h²); linear ones with ω²·size.
    let alpha_scale = at
        .vectors
        .iter()
        .map(|v| v.alpha.abs())
        .fold(omega_scale * omega_scale, f64::max);
    let acc_scale = acc_scale.max(omega_scale * omega_scale * m.system().size());
    for (k, v) in at.vectors.iter().enumerate() {
        let name = &m.system().vectors[k].name;
        let r = |s: &State| s.vectors[k].r;
        let th = |s: &State| s.vectors[k].theta;
        let dr = rich(d1(r(&v1p), r(&v1m), hv), d1(r(&v2p), r(&v2m), hv / 2.0));
        let dth = rich(d1(th(&v1p), th(&v1m), hv), d1(th(&v2p), th(&v2m), hv / 2.0));
        let (ddr, ddth) = if accel_from_velocities {
            let rd = |s: &State| s.vectors[k].v;
            let w = |s: &State| s.vectors[k].omega;
            (
                rich(d1(rd(&v1p), rd(&v1m), hv), d1(rd(&v2p), rd(&v2m), hv / 2.0)),
                rich(d1(w(&v1p), w(&v1m), hv), d1(w(&v2p), w(&v2m), hv / 2.0)),
            )
        } else {
            (
                rich(d2(r(&a1p), v.r, r(&a1m), ha), d2(r(&a2p), v.r, r(&a2m), ha / 2.0)),
                rich(
                    d2(th(&a1p), v.theta, th(&a1m), ha),
                    d2(th(&a2p), v.theta, th(&a2m), ha / 2.0),
                ),
            )
        };
        assert_close(&format!("t={t} {name} ṙ"), v.v, dr, rel * vel_scale);
        assert_close(&format!("t={t} {name} ω"), v.omega, dth, rel * omega_scale);
        assert_close(&format!("t={t} {name} r̈"), v.a, ddr, rel * acc_scale);
        assert_close(&format!("t={t} {name} α"), v.alpha, ddth, rel * alpha_scale);
    }
    for (k, j) in at.joints.iter().enumerate() {
        let name = &m.system().joints[k].name;
        let p = |s: &State| s.joints[k].p;
        let dv = (4.0 * (p(&v2p) - p(&v2m)) / hv - (p(&v1p) - p(&v1m)) / (2.0 * hv)) / 3.0;
        let da = if accel_from_velocities {
            let q = |s: &State| s.joints[k].v;
            (4.0 * (q(&v2p) - q(&v2m)) / hv - (q(&v1p) - q(&v1m)) / (2.0 * hv)) / 3.0
        } else {
            (4.0 * (p(&a2p) - 2.0 * j.p + p(&a2m)) / (ha * ha / 4.0)
                - (p(&a1p) - 2.0 * j.p + p(&a1m)) / (ha * ha))
                / 3.0
        };
        assert!(
            (dv - j.v).length() <= rel * vel_scale,
            "t={t} joint {name} v {} vs {dv}",
            j.v
        );
        assert!(
            (da - j.a).length() <= rel * acc_scale,
            "t={t} joint {name} a {} vs {da}",
            j.a
        );
    }
}

/// Asserts the loop-closure residuals at all three levels are ≤ tol × size (velocity and acceleration
/// scaled by the largest |ω| and |ω|² + |α| of the state, at least 1).
pub fn assert_closes(m: &Mechanism, s: &State, tol: f64) {
    let size = m.system().size();
    let w = s.vectors.iter().map(|v| v.omega.abs()).fold(1.0, f64::max);
    let al = s.vectors.iter().map(|v| v.alpha.abs()).fold(1.0, f64::max);
    let [p, v, a] = m.plan().residuals(m.system(), s);
    assert!(p <= tol * size, "position residual {p:e} > {tol:e} × {size}");
    assert!(v <= tol * size * w, "velocity residual {v:e}");
    assert!(a <= tol * size * (w * w + al), "acceleration residual {a:e}");
}

/// A four-bar (the default) with a link hung from its coupler joint B: an open branch.
pub fn shapes_branched() -> serde_json::Value {
    let mut v = serde_json::to_value(nbar_solver::Sketch::default_four_bar()).unwrap();
    v["joints"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!({"id": "E", "x": 1.0, "y": 8.0}));
    v["links"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!({"id": "branch", "joints": ["B", "E"]}));
    v["drivers"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!({"kind": "angle", "link": "branch", "omega": 0.5}));
    v
}
