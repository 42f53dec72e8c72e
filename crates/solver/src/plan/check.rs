//! The check every solved state passes before it leaves the solver: every loop closes at position,
//! velocity and acceleration level to the plan's tolerance, and every value is finite.

use super::*;

impl SolvePlan {
    /// The check every solved state passes before it leaves the solver: for each loop the position
    /// sum Σ sₖ rₖ e^{iθₖ}, and with `rates` the velocity sum Σ sₖ(ṙₖ + i rₖωₖ)e^{iθₖ} and the
    /// acceleration sum Σ sₖ((r̈ₖ − rₖωₖ²) + i(2ṙₖωₖ + rₖαₖ))e^{iθₖ}, evaluated from the solved variables
    /// over every term of the loop (the closed forms and the blocks only ever see their own unknowns'
    /// equations, so this also checks the plan's bookkeeping). Each must be at most [`RESIDUAL_TOL`] ×
    /// the sum of its terms' magnitudes — a scale-free bound, since the sums' rounding error is
    /// proportional to those magnitudes — else the state is a [`SolveError::Residual`]. (`tol` is
    /// [`RESIDUAL_TOL`] but for rates obtained by continuity, see [`SolvePlan::blend_rates`].)
    pub(super) fn verify(&self, state: &State, rates: bool, tol: f64) -> Result<(), SolveError> {
        self.verify_with(|a| state.angles[a], |l| state.lengths[l], rates, tol)
    }

    /// [`SolvePlan::verify`] of the variables `angle(slot)` and `length(slot)` give (a state's, or
    /// a sweep's columns at one sample).
    #[inline]
    pub(super) fn verify_with(
        &self,
        angle_of: impl Fn(usize) -> VarState,
        length_of: impl Fn(usize) -> VarState,
        rates: bool,
        tol: f64,
    ) -> Result<(), SolveError> {
        for (l, check) in self.check_loops.iter().enumerate() {
            let (from, split, to) = (
                check.terms.0 as usize,
                check.terms.1 as usize,
                check.terms.2 as usize,
            );
            let (mut p, mut v, mut a) = (check.sum, DVec2::ZERO, DVec2::ZERO);
            let (mut mp, mut mv, mut ma) = (check.magnitude, 0.0f64, 0.0f64);
            // Terms of fixed length r that turn: z = r e^{iθ}, ż = iωz, z̈ = (iα − ω²)z, so that
            // Σż = iΣωz and Σz̈ = iΣαz − Σω²z, the factors i applied once per loop; their position
            // magnitudes are folded into the loop's.
            let (mut zw, mut za, mut zww) = (DVec2::ZERO, DVec2::ZERO, DVec2::ZERO);
            for t in &self.check_terms[from..split] {
                let angle = &angle_of(t.aslot as usize);
                let z = mul(angle.unit, t.w);
                p += z;
                if rates {
                    let (omega, alpha) = (angle.rate, angle.accel);
                    let ww = omega * omega;
                    zw += omega * z;
                    za += alpha * z;
                    zww += ww * z;
                    mv += t.scale * omega.abs();
                    ma += t.scale * (ww + alpha.abs());
                }
            }
            v += i_times(zw);
            a += i_times(za) - zww;
            // Terms of variable length: the full expressions, with e = w e^{iθ}.
            for t in &self.check_terms[split..to] {
                let angle = &angle_of(t.aslot as usize);
                let length = &length_of(t.lslot as usize);
                let e = mul(angle.unit, t.w);
                let (r, rdot, rddot) = (length.value, length.rate, length.accel);
                p += r * e;
                mp += t.scale * r.abs();
                if rates {
                    let (omega, alpha) = (angle.rate, angle.accel);
                    let ie = i_times(e);
                    let rw = r * omega;
                    v += rdot * e + rw * ie;
                    mv += t.scale * (rdot.abs() + rw.abs());
                    let tangential = 2.0 * rdot * omega + r * alpha;
                    a += (rddot - rw * omega) * e + tangential * ie;
                    ma += t.scale
                        * (rddot.abs() + (rw * omega).abs() + (2.0 * rdot * omega).abs() + (r * alpha).abs());
                }
            }
            let check_level = |level: &'static str, sum: DVec2, magnitude: f64| {
                let tolerance = tol * magnitude;
                // Squares first (no square root on the way of a state that passes); where they
                // overflow, the lengths themselves.
                let (residual2, tolerance2) = (sum.length_squared(), tolerance * tolerance);
                if residual2 <= tolerance2 && tolerance2.is_finite() {
                    return Ok(());
                }
                let residual = sum.length();
                if residual <= tolerance {
                    Ok(())
                } else {
                    Err(SolveError::Residual {
                        loop_name: self.loop_names[l].clone(),
                        level,
                        residual,
                        tolerance,
                    })
                }
            };
            check_level("position", p, mp)?;
            if rates {
                check_level("velocity", v, mv)?;
                check_level("acceleration", a, ma)?;
            }
        }
        Ok(())
    }
}
