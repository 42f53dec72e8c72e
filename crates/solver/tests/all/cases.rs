//! Each of the twelve cases (four position, four velocity, four acceleration) exercised by its own
//! mechanism, identified by the plan, and checked against an independent closed form written here and
//! against central finite differences.
#![allow(clippy::unwrap_used)]

use crate::common;

use common::{assert_close, assert_closes, check_rates_by_finite_differences, example, sweep};
use glam::DVec2;
use nbar_solver::plan::PositionCase;
use nbar_solver::{Mechanism, State};

fn joint(m: &Mechanism, s: &State, name: &str) -> DVec2 {
    s.joints[m.system().joint_index(name).unwrap()].p
}

fn vector<'a>(m: &Mechanism, s: &'a State, name: &str) -> &'a nbar_solver::VectorState {
    &s.vectors[m.system().vector_index(name).unwrap()]
}

fn cases_of(m: &Mechanism) -> Vec<(&'static str, &'static str, &'static str)> {
    m.plan()
        .steps()
        .iter()
        .map(|s| {
            (
                s.case.position_name(),
                s.case.velocity_name(),
                s.case.acceleration_name(),
            )
        })
        .collect()
}

/// Wraps an angle difference to (−π, π].
fn wrap(x: f64) -> f64 {
    x.sin().atan2(x.cos())
}

const N: usize = 72;
const DT: f64 = std::f64::consts::TAU / N as f64;

#[test]
fn case_4_four_bar_matches_circle_intersection() {
    let m = Mechanism::default_four_bar();
    assert_eq!(
        cases_of(&m),
        [("case 4 (θ_p, θ_q)", "case 4 (ω_p, ω_q)", "case 4 (α_p, α_q)")]
    );
    assert_eq!(m.plan().steps()[0].case, PositionCase::Case4);
    let o4 = DVec2::new(6.0, 0.0);
    for (k, s) in sweep(&m, N, DT).iter().enumerate() {
        let th = k as f64 * DT;
        let a = 2.0 * DVec2::new(th.cos(), th.sin());
        // B: |B − A| = 7, |B − O4| = 9, to the left of A → O4 (the open branch).
        let d = o4 - a;
        let dl = d.length();
        let x = (dl * dl + 49.0 - 81.0) / (2.0 * dl);
        let h = (49.0 - x * x).sqrt();
        let e = d / dl;
        let b = a + e * x + e.perp() * h;
        assert!(
            (joint(&m, s, "B") - b).length() < 1e-13,
            "step {k}: {} vs {b}",
            joint(&m, s, "B")
        );
        assert_close(
            "θ3",
            wrap(vector(&m, s, "L3").theta - (b - a).to_angle()),
            0.0,
            1e-14,
        );
        assert_close(
            "θ4",
            wrap(vector(&m, s, "L4").theta - (b - o4).to_angle()),
            0.0,
            1e-14,
        );
        assert_closes(&m, s, 1e-12);
        if k % 6 == 0 {
            check_rates_by_finite_differences(&m, th, s, 1e-6);
        }
    }
}

#[test]
fn case_2_slider_crank_matches_line_intersection() {
    let m = example("slider-crank.json");
    assert_eq!(
        cases_of(&m),
        [("case 2 (r_p, θ_q)", "case 2 (v_p, ω_q)", "case 2 (a_p, α_q)")]
    );
    for (k, s) in sweep(&m, N, DT).iter().enumerate() {
        let th = k as f64 * DT;
        let a = 2.0 * DVec2::new(th.cos(), th.sin());
        // B on y = 1 at distance 7 from A, to the right.
        let bx = a.x + (49.0 - (1.0 - a.y).powi(2)).sqrt();
        assert_close("x_B", joint(&m, s, "B").x, bx, 1e-13);
        assert_close("y_B", joint(&m, s, "B").y, 1.0, 1e-13);
        assert_close("s", vector(&m, s, "slider_B").r, bx, 1e-13);
        assert_closes(&m, s, 1e-12);
        if k % 6 == 0 {
            check_rates_by_finite_differences(&m, th, s, 1e-6);
        }
    }
}

#[test]
fn case_3_elliptical_trammel_matches_projection() {
    let m = example("elliptical-trammel.json");
    assert_eq!(
        cases_of(&m),
        [("case 3 (r_p, r_q)", "case 3 (v_p, v_q)", "case 3 (a_p, a_q)")]
    );
    let th0 = 4f64.atan2(-3.0); // the angle of B − A = (−3, 4)
    for (k, s) in sweep(&m, N, DT).iter().enumerate() {
        let th = th0 + k as f64 * DT;
        // A = (−5 cos θ, 0), B = (0, 5 sin θ); ṡ_A = 5 sin θ · ω, ṡ_B = 5 cos θ · ω (ω = 1).
        assert_close("s_A", vector(&m, s, "sA").r, -5.0 * th.cos(), 1e-13);
        assert_close("s_B", vector(&m, s, "sB").r, 5.0 * th.sin(), 1e-13);
        assert_close("v_A", vector(&m, s, "sA").v, 5.0 * th.sin(), 1e-13);
        assert_close("v_B", vector(&m, s, "sB").v, 5.0 * th.cos(), 1e-13);
        assert_close("a_A", vector(&m, s, "sA").a, 5.0 * th.cos(), 1e-13);
        assert_close("a_B", vector(&m, s, "sB").a, -5.0 * th.sin(), 1e-13);
        assert_closes(&m, s, 1e-12);
        if k % 6 == 0 {
            check_rates_by_finite_differences(&m, k as f64 * DT, s, 1e-6);
        }
    }
}

#[test]
fn case_1_crank_and_cylinder_matches_distance_and_bearing() {
    let m = example("crank-cylinder.json");
    assert_eq!(
        cases_of(&m),
        [("case 1 (r_p, θ_p)", "case 1 (v_p, ω_p)", "case 1 (a_p, α_p)")]
    );
    let o3 = DVec2::new(5.0, 1.0);
    for (k, s) in sweep(&m, N, DT).iter().enumerate() {
        let th = k as f64 * DT;
        let a = 2.0 * DVec2::new(th.cos(), th.sin());
        let cyl = vector(&m, s, "cylinder");
        assert_close("r", cyl.r, (a - o3).length(), 1e-13);
        assert_close("θ", wrap(cyl.theta - (a - o3).to_angle()), 0.0, 1e-14);
        // ṙ = (A − O3)·Ȧ / r with Ȧ = i·A (ω = 1).
        assert_close("ṙ", cyl.v, (a - o3).dot(a.perp()) / cyl.r, 1e-13);
        assert_closes(&m, s, 1e-12);
        if k % 6 == 0 {
            check_rates_by_finite_differences(&m, th, s, 1e-6);
        }
    }
}

#[test]
fn case_1_and_2_quick_return() {
    let m = example("quick-return.json");
    assert_eq!(
        cases_of(&m),
        [
            ("case 1 (r_p, θ_p)", "case 1 (v_p, ω_p)", "case 1 (a_p, α_p)"),
            ("case 2 (r_p, θ_q)", "case 2 (v_p, ω_q)", "case 2 (a_p, α_q)")
        ]
    );
    let o4 = DVec2::new(0.0, -3.0);
    for (k, s) in sweep(&m, N, DT).iter().enumerate() {
        let th = k as f64 * DT;
        let a = 2.0 * DVec2::new(th.cos(), th.sin());
        assert_close("block", vector(&m, s, "block").r, (a - o4).length(), 1e-13);
        let q = o4 + 8.0 * (a - o4).normalize();
        assert!((joint(&m, s, "Q") - q).length() < 1e-13);
        let rx = q.x + (16.0 - (6.0 - q.y).powi(2)).sqrt();
        assert_close("ram", joint(&m, s, "R").x, rx, 1e-13);
        assert_closes(&m, s, 1e-12);
        if k % 6 == 0 {
            check_rates_by_finite_differences(&m, th, s, 1e-6);
        }
    }
}

#[test]
fn velocity_closed_form_of_the_four_bar() {
    // ω₃ = r₂ω₂ sin(θ₄ − θ₂) / (r₃ sin(θ₃ − θ₄)), ω₄ = r₂ω₂ sin(θ₃ − θ₂) / (r₄ sin(θ₃ − θ₄)), from the
    // real and imaginary parts of i r₂ω₂e^{iθ₂} + i r₃ω₃e^{iθ₃} − i r₄ω₄e^{iθ₄} = 0.
    let m = Mechanism::default_four_bar();
    for (k, s) in sweep(&m, N, DT).iter().enumerate() {
        let th2 = k as f64 * DT;
        let t3 = vector(&m, s, "L3").theta;
        let t4 = vector(&m, s, "L4").theta;
        let w3 = 2.0 * (t4 - th2).sin() / (7.0 * (t3 - t4).sin());
        let w4 = 2.0 * (t3 - th2).sin() / (9.0 * (t3 - t4).sin());
        assert_close("ω3", vector(&m, s, "L3").omega, w3, 1e-13);
        assert_close("ω4", vector(&m, s, "L4").omega, w4, 1e-13);
    }
}
