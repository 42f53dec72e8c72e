//! The paper's closed-form position cases (§2.2, eqs. 6–15), written robustly, and the names of all
//! twelve cases.
//!
//! A loop Σ sₖ rₖ e^{iθₖ} = 0 with at most two unknown scalars is first reduced: the known vectors sum
//! to K; the vectors whose angle is the unknown φ sum to e^{iφ}·A (their lengths known) or
//! e^{iφ}·(A + ρB) when one of them has the unknown length ρ; a vector of known angle and unknown
//! length ρ contributes ρ·B. Angles are counter-clockwise from +x; every complex number is a `DVec2`.
//! Two-root cases return both roots, root 0 first; the plan picks one per configuration.

use glam::DVec2;

use crate::complex::{cross, mul_conj};

/// Below this relative amount a negative discriminant is rounding at an exact toggle position, and
/// counts as zero.
pub const TOGGLE_EPS: f64 = 64.0 * f64::EPSILON;

/// The position case of one loop solve, by its unknowns (p and q are two different vectors).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PositionCase {
    /// Case 1: r_p and θ_p, the length and angle of one vector.
    Case1,
    /// Case 2: r_p and θ_q.
    Case2,
    /// Case 3: r_p and r_q.
    Case3,
    /// Case 4: θ_p and θ_q.
    Case4,
    /// One unknown angle; the loop's second equation checks closure.
    OneAngle,
    /// One unknown length; the loop's second equation checks closure.
    OneLength,
    /// No unknown left: the loop only checks closure.
    Closure,
    /// Several loops that close only together, solved simultaneously (Newton–Raphson for positions, a
    /// linear system for velocities and accelerations).
    LoopBlock,
}

impl PositionCase {
    /// The paper's case number (1–4), or `None` for the one- and no-unknown checks.
    pub fn number(self) -> Option<u8> {
        match self {
            PositionCase::Case1 => Some(1),
            PositionCase::Case2 => Some(2),
            PositionCase::Case3 => Some(3),
            PositionCase::Case4 => Some(4),
            _ => None,
        }
    }

    /// The position case by name: `case 4 (θ_p, θ_q)`.
    pub fn position_name(self) -> &'static str {
        match self {
            PositionCase::Case1 => "case 1 (r_p, θ_p)",
            PositionCase::Case2 => "case 2 (r_p, θ_q)",
            PositionCase::Case3 => "case 3 (r_p, r_q)",
            PositionCase::Case4 => "case 4 (θ_p, θ_q)",
            PositionCase::OneAngle => "one unknown (θ_p)",
            PositionCase::OneLength => "one unknown (r_p)",
            PositionCase::Closure => "closure check",
            PositionCase::LoopBlock => "block of loops (Newton–Raphson)",
        }
    }

    /// The matching velocity case (paper §2.3, eqs. 17–24): `case 4 (ω_p, ω_q)`.
    pub fn velocity_name(self) -> &'static str {
        match self {
            PositionCase::Case1 => "case 1 (v_p, ω_p)",
            PositionCase::Case2 => "case 2 (v_p, ω_q)",
            PositionCase::Case3 => "case 3 (v_p, v_q)",
            PositionCase::Case4 => "case 4 (ω_p, ω_q)",
            PositionCase::OneAngle => "one unknown (ω_p)",
            PositionCase::OneLength => "one unknown (v_p)",
            PositionCase::Closure => "closure check",
            PositionCase::LoopBlock => "block of loops (linear system)",
        }
    }

    /// The matching acceleration case (paper §2.4, eqs. 26–33): `case 4 (α_p, α_q)`.
    pub fn acceleration_name(self) -> &'static str {
        match self {
            PositionCase::Case1 => "case 1 (a_p, α_p)",
            PositionCase::Case2 => "case 2 (a_p, α_q)",
            PositionCase::Case3 => "case 3 (a_p, a_q)",
            PositionCase::Case4 => "case 4 (α_p, α_q)",
            PositionCase::OneAngle => "one unknown (α_p)",
            PositionCase::OneLength => "one unknown (a_p)",
            PositionCase::Closure => "closure check",
            PositionCase::LoopBlock => "block of loops (linear system)",
        }
    }
}

/// Why a closed form has no solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CaseFailure {
    /// The loop misses closing by this distance.
    Gap(f64),
    /// The unknowns are not determined.
    Degenerate(&'static str),
}

/// One root: lengths ρ and unit vectors e^{iφ} of the unknowns, by slot.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Root {
    /// Unknown lengths, slot 0 then 1.
    pub len: [f64; 2],
    /// Unknown angles as unit vectors e^{iφ}, slot 0 then 1.
    pub unit: [DVec2; 2],
}

/// Normalises z to a unit vector, or reports a degenerate direction.
#[inline]
fn direction(z: DVec2, what: &'static str) -> Result<DVec2, CaseFailure> {
    let n = z.length();
    if n > 0.0 && n.is_finite() {
        Ok(z / n)
    } else {
        Err(CaseFailure::Degenerate(what))
    }
}

/// Clamps a discriminant that is negative only by rounding; `scale2` is the size of its terms.
#[inline]
fn root_of_discriminant(disc: f64, scale2: f64) -> Option<f64> {
    if disc >= 0.0 {
        Some(disc.sqrt())
    } else if disc >= -TOGGLE_EPS * scale2 {
        Some(0.0)
    } else {
        None
    }
}

/// Case 1, r_p and θ_p (paper eqs. 7–8): K + e^{iφ}(A + ρB) = 0.
///
/// With A = 0 (the usual single vector) this is the paper's r_p e^{iθ_p} = −K: ρ|B| = ±|K| and
/// e^{iφ} = −K/(ρB). Otherwise |A + ρB| = |K| is a quadratic in ρ,
/// |B|²ρ² + 2 Re(A B̄) ρ + |A|² − |K|² = 0, whose roots are ρ = (−Re(A B̄) ± √(Re(A B̄)² − |B|²(|A|² − |K|²)))/|B|²,
/// and then e^{iφ} = −K / (A + ρB). With `nonnegative` (an extensible link) and A = 0 only ρ ≥ 0 is kept.
/// Degenerate when K = 0 and A = 0 (the direction is undefined).
///
/// # Errors
/// [`CaseFailure::Gap`] when no length reaches |K| (the gap is the miss), [`CaseFailure::Degenerate`]
/// when the direction is undefined (K = 0 and A = 0, or B = 0).
pub fn case1(k: DVec2, a: DVec2, b: DVec2, nonnegative: bool) -> Result<([Root; 2], usize), CaseFailure> {
    let b2 = b.length_squared();
    if !(b2 > 0.0) {
        return Err(CaseFailure::Degenerate(
            "the unknown-length vector has no direction",
        ));
    }
    let solve = |rho: f64| -> Result<Root, CaseFailure> {
        let w = a + rho * b;
        // e^{iφ} = −K / w = −K w̄ / |w|².
        let u = direction(-mul_conj(k, w), "the loop closes with a zero-length vector")?;
        Ok(Root {
            len: [rho, 0.0],
            unit: [u, DVec2::ZERO],
        })
    };
    if a == DVec2::ZERO {
        let rho = k.length() / b2.sqrt();
        if !(rho > 0.0) {
            return Err(CaseFailure::Degenerate(
                "the loop closes with a zero-length vector",
            ));
        }
        let plus = solve(rho)?;
        if nonnegative {
            return Ok(([plus, plus], 1));
        }
        return Ok(([plus, solve(-rho)?], 2));
    }
    let p = a.dot(b); // Re(A B̄)
    let c = a.length_squared() - k.length_squared();
    let disc = p * p - b2 * c;
    let scale2 = p * p + (b2 * c).abs();
    let Some(h) = root_of_discriminant(disc, scale2) else {
        // The nearest |A + ρB| to |K| is the distance from the origin to the line A + ρB.
        let nearest = cross(b, a).abs() / b2.sqrt();
        return Err(CaseFailure::Gap(nearest - k.length()));
    };
    Ok(([solve((-p + h) / b2)?, solve((-p - h) / b2)?], 2))
}

/// Case 2, r_p and θ_q (paper eq. 9): K + ρB + e^{iφ}A = 0, a circle (radius |A| about −K... the tip of
/// K + ρB must lie at distance |A| from the origin) cut by a line.
///
/// |K + ρB|² = |A|² gives |B|²ρ² + 2 Re(K B̄) ρ + |K|² − |A|² = 0, so with b̂ = B/|B|,
/// ρ|B| = −K·b̂ ± √(|A|² − (b̂ × K)²), and e^{iφ} = −(K + ρB)/A. No root when the line passes farther
/// than |A| from the origin: the gap is |b̂ × K| − |A|. This replaces the paper's θ_q = θ_p − sin⁻¹(…),
/// which loses the second root and accuracy near ±90°.
///
/// # Errors
/// [`CaseFailure::Gap`] when the line passes farther than |A| from the origin,
/// [`CaseFailure::Degenerate`] when A or B has zero length.
pub fn case2(k: DVec2, a: DVec2, b: DVec2) -> Result<[Root; 2], CaseFailure> {
    let bn = b.length();
    let an = a.length();
    if !(bn > 0.0) {
        return Err(CaseFailure::Degenerate(
            "the unknown-length vector has no direction",
        ));
    }
    if !(an > 0.0) {
        return Err(CaseFailure::Degenerate(
            "the unknown-angle vectors sum to zero length",
        ));
    }
    let bh = b / bn;
    let along = k.dot(bh);
    let off = cross(bh, k);
    let disc = an * an - off * off;
    let Some(h) = root_of_discriminant(disc, an * an + off * off) else {
        return Err(CaseFailure::Gap(off.abs() - an));
    };
    let solve = |t: f64| -> Result<Root, CaseFailure> {
        let rho = t / bn;
        let u = direction(
            -mul_conj(k + rho * b, a),
            "the unknown-angle vectors sum to zero length",
        )?;
        Ok(Root {
            len: [rho, 0.0],
            unit: [u, DVec2::ZERO],
        })
    };
    Ok([solve(-along + h)?, solve(-along - h)?])
}

/// Case 3, r_p and r_q (paper eqs. 10–11): K + ρ₀B₀ + ρ₁B₁ = 0, two lines.
///
/// Crossing with B₁ and B₀: ρ₀ = −(K × B₁)/(B₀ × B₁), ρ₁ = −(B₀ × K)/(B₀ × B₁) — the paper's
/// r = −r_k sin(θ_k − θ)/sin(θ_p − θ_q). Degenerate when the two directions are parallel.
///
/// # Errors
/// [`CaseFailure::Degenerate`] when the two directions are parallel (the lengths are then not
/// determined).
pub fn case3(k: DVec2, b0: DVec2, b1: DVec2) -> Result<Root, CaseFailure> {
    let det = cross(b0, b1);
    if !(det.abs() > 1e-12 * b0.length() * b1.length()) {
        return Err(CaseFailure::Degenerate(
            "the two unknown-length vectors are parallel",
        ));
    }
    Ok(Root {
        len: [-cross(k, b1) / det, -cross(b0, k) / det],
        unit: [DVec2::ZERO; 2],
    })
}

/// Case 4, θ_p and θ_q (paper eqs. 12–15): K + e^{iφ₀}A₀ + e^{iφ₁}A₁ = 0, two circles.
///
/// With D = −K, d = |D|, a = |A₀|, b = |A₁|, the tip X = e^{iφ₀}A₀ of the first vector lies where the
/// circle |X| = a meets |D − X| = b: along D at x = (d² + a² − b²)/(2d), off it by σh with
/// h = √((a − x)(a + x)), σ = ±1: X = (D/d)(x + iσh). Then e^{iφ₀} = X/A₀, e^{iφ₁} = (D − X)/A₁.
/// This is the paper's cos⁻¹/sin⁻¹ pair without their quadrant losses. No root when d > a + b or
/// d < |a − b| (the gap is reported); degenerate when d = 0.
///
/// # Errors
/// [`CaseFailure::Gap`] when d > a + b or d < |a − b|, [`CaseFailure::Degenerate`] when d = 0 or a
/// length is zero.
pub fn case4(k: DVec2, a0: DVec2, a1: DVec2) -> Result<[Root; 2], CaseFailure> {
    case4_prepared(k, &Prepared4::new(a0, a1)?)
}

/// The parts of case 4 that depend only on A₀ and A₁: constant over a run when the two unknown-angle
/// bodies have fixed lengths, so the plan computes them once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prepared4 {
    pub(crate) a0: DVec2,
    pub(crate) a1: DVec2,
    a: f64,
    a2: f64,
    b2: f64,
    pub(crate) inv_a2: f64,
    pub(crate) inv_b2: f64,
    /// 1/(|A₀||A₁|): the scale of the rate equations' determinant, whose columns are i·e^{iφg}·Ag.
    pub(crate) inv_ab: f64,
}

impl Prepared4 {
    /// Prepares A₀ and A₁; degenerate if either has zero length.
    ///
    /// # Errors
    /// [`CaseFailure::Degenerate`] when A₀ or A₁ has zero length.
    pub fn new(a0: DVec2, a1: DVec2) -> Result<Prepared4, CaseFailure> {
        let (a2, b2) = (a0.length_squared(), a1.length_squared());
        if !(a2 > 0.0 && b2 > 0.0 && a2.is_finite() && b2.is_finite()) {
            return Err(CaseFailure::Degenerate("an unknown-angle vector has zero length"));
        }
        Ok(Prepared4 {
            a0,
            a1,
            a: a2.sqrt(),
            a2,
            b2,
            inv_a2: 1.0 / a2,
            inv_b2: 1.0 / b2,
            inv_ab: 1.0 / (a2.sqrt() * b2.sqrt()),
        })
    }
}

/// Where case 4's two roots lie, before either is taken: D = −K, its direction e = D/d, and the
/// distances x along e and h ≥ 0 off it of the first vector's tip (see [`case4`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame4 {
    /// D = −K.
    pub d: DVec2,
    /// D/|D|.
    pub e: DVec2,
    /// The tip's distance along e.
    pub x: f64,
    /// The tip's distance off e (≥ 0).
    pub h: f64,
}

impl Frame4 {
    /// The first vector's tip X = e(x + iσh) of root σ = ±1: e^{iφ₀}A₀ = X and e^{iφ₁}A₁ = D − X.
    #[inline]
    pub fn tip(&self, sigma: f64) -> DVec2 {
        let (e, x, h) = (self.e, self.x, sigma * self.h);
        DVec2::new(e.x * x - e.y * h, e.y * x + e.x * h)
    }

    /// The unit vectors e^{iφ₀} = X/A₀ and e^{iφ₁} = (D − X)/A₁ of the root with tip X: |X| = a and
    /// |D − X| = b, so dividing by |A|² leaves unit vectors (to rounding).
    #[inline]
    pub fn units(&self, tip: DVec2, p: &Prepared4) -> [DVec2; 2] {
        [
            mul_conj(tip, p.a0) * p.inv_a2,
            mul_conj(self.d - tip, p.a1) * p.inv_b2,
        ]
    }
}

/// Case 4 with A₀, A₁ prepared, up to the choice of root: two square roots and one division.
///
/// # Errors
/// [`CaseFailure::Gap`] when d > a + b or d < |a − b|, [`CaseFailure::Degenerate`] when d = 0.
#[inline]
pub fn case4_frame(k: DVec2, p: &Prepared4) -> Result<Frame4, CaseFailure> {
    let d_vec = -k;
    let d2 = d_vec.length_squared();
    let d = d2.sqrt();
    if !(d > 0.0) {
        return Err(CaseFailure::Degenerate(
            "the known vectors close by themselves, so the angles are free",
        ));
    }
    let inv_d = 1.0 / d;
    let x = (d2 + p.a2 - p.b2) * 0.5 * inv_d;
    let h2 = (p.a - x) * (p.a + x);
    let Some(h) = root_of_discriminant(h2, p.a2) else {
        let b = p.b2.sqrt();
        let gap = (d - (p.a + b)).max((p.a - b).abs() - d);
        return Err(CaseFailure::Gap(gap));
    };
    Ok(Frame4 {
        d: d_vec,
        e: d_vec * inv_d,
        x,
        h,
    })
}

/// Case 4 with A₀, A₁ prepared: both roots (σ = +1, then −1).
///
/// # Errors
/// As [`case4_frame`].
pub fn case4_prepared(k: DVec2, p: &Prepared4) -> Result<[Root; 2], CaseFailure> {
    let f = case4_frame(k, p)?;
    let root = |sigma: f64| Root {
        len: [0.0; 2],
        unit: f.units(f.tip(sigma), p),
    };
    Ok([root(1.0), root(-1.0)])
}

/// One unknown angle: K + e^{iφ}A = 0 gives e^{iφ} = −K/A; the loop closes only if |K| = |A|, and the
/// miss ||K| − |A|| is returned for the caller to check.
///
/// # Errors
/// [`CaseFailure::Degenerate`] when K or A has zero length (the angle is undefined); a loop that
/// does not close is not an error here: the miss is returned.
pub fn one_angle(k: DVec2, a: DVec2) -> Result<(DVec2, f64), CaseFailure> {
    let u = direction(-mul_conj(k, a), "the loop's vectors have zero length")?;
    Ok((u, (k.length() - a.length()).abs()))
}

/// One unknown length: K + ρB = 0 gives ρ = −(K·B)/|B|² (least squares); the miss |B̂ × K| is returned.
///
/// # Errors
/// [`CaseFailure::Degenerate`] when B has zero length; the miss is returned, not an error.
pub fn one_length(k: DVec2, b: DVec2) -> Result<(f64, f64), CaseFailure> {
    let b2 = b.length_squared();
    if !(b2 > 0.0) {
        return Err(CaseFailure::Degenerate(
            "the unknown-length vector has no direction",
        ));
    }
    Ok((-k.dot(b) / b2, cross(b, k).abs() / b2.sqrt()))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::complex::unit;

    fn close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol, "{a} vs {b} (tol {tol})");
    }

    #[test]
    fn case4_triangle_3_4_5() {
        // D = (5, 0); |X| = 3, |D − X| = 4: X = (9/5, ±12/5).
        let r = case4(DVec2::new(-5.0, 0.0), DVec2::new(3.0, 0.0), DVec2::new(4.0, 0.0)).unwrap();
        close(r[0].unit[0].x * 3.0, 1.8, 1e-15);
        close(r[0].unit[0].y * 3.0, 2.4, 1e-15);
        close(r[1].unit[0].y * 3.0, -2.4, 1e-15);
        let tip = r[0].unit[0] * 3.0 + r[0].unit[1] * 4.0;
        close(tip.x, 5.0, 1e-14);
        close(tip.y, 0.0, 1e-14);
    }

    #[test]
    fn case4_reports_the_gap() {
        let e = case4(DVec2::new(-10.0, 0.0), DVec2::new(3.0, 0.0), DVec2::new(4.0, 0.0)).unwrap_err();
        assert_eq!(e, CaseFailure::Gap(3.0));
    }

    #[test]
    fn case2_line_meets_circle() {
        // K = (0, −1), B = (1, 0), |A| = 2: (ρ, −1) at distance 2 → ρ = ±√3.
        let r = case2(DVec2::new(0.0, -1.0), DVec2::new(2.0, 0.0), DVec2::X).unwrap();
        close(r[0].len[0], 3f64.sqrt(), 1e-15);
        close(r[1].len[0], -(3f64.sqrt()), 1e-15);
        let res = DVec2::new(0.0, -1.0) + r[0].len[0] * DVec2::X + r[0].unit[0] * 2.0;
        assert!(res.length() < 1e-15);
    }

    #[test]
    fn case3_two_lines() {
        // ρ₀(1,0) + ρ₁(0,1) = (2, 3).
        let r = case3(DVec2::new(-2.0, -3.0), DVec2::X, DVec2::Y).unwrap();
        assert_eq!(r.len, [2.0, 3.0]);
    }

    #[test]
    fn case1_general_form_closes() {
        let k = DVec2::new(-3.0, 1.0);
        let a = DVec2::new(1.0, 0.5);
        let b = unit(0.3);
        let (roots, n) = case1(k, a, b, false).unwrap();
        assert_eq!(n, 2);
        for r in &roots {
            let res = k + crate::complex::mul(r.unit[0], a + r.len[0] * b);
            assert!(res.length() < 1e-14, "{res}");
        }
    }
}
