//! Velocities and accelerations of a step: linear in the step's unknown rates with the position's
//! Jacobian columns, solved by Cramer's rule (see the module above).

use super::*;

impl SolvePlan {
    /// Velocity and acceleration of one step in a single pass over its terms.
    ///
    /// Each term sₖ(ṙ + i r ω)e^{iθ} (velocity) and sₖ((r̈ − rω²) + i(2ṙω + rα))e^{iθ} (acceleration) is
    /// split into what is known now and what depends on the step's unknowns. The unknown α and r̈ enter
    /// through the columns, as ω and ṙ do for the velocity. The acceleration terms that depend on the
    /// still-unknown ω_g and ṙ_l are gathered as P_g = Σ r sₖe^{iθ} and Q_g = Σ ṙ i sₖe^{iθ} (unknown angle),
    /// W_l = Σ ω i sₖe^{iθ} (unknown length) and Y = i sₖe^{iθ} (both unknown), and added once the velocity
    /// is solved: R_a += Σ_g (2ω_g Q_g − ω_g² P_g) + Σ_l 2ṙ_l W_l + 2ṙ_l ω_g Y.
    #[inline]
    pub(super) fn rate_steps(&self, step: &Step, state: &mut State) -> Result<(), SolveError> {
        let na = step.n_angles as usize;
        let n = na + step.n_lengths as usize;
        let mut col = [DVec2::ZERO; 2];
        let (mut rv, mut ra) = (DVec2::ZERO, DVec2::ZERO);
        let (mut p, mut q, mut w) = ([DVec2::ZERO; 2], [DVec2::ZERO; 2], [DVec2::ZERO; 2]);
        let mut y = DVec2::ZERO;
        let (mut mag_v, mut mag_a) = (0.0, 0.0);
        for t in self.terms[step.terms.0 as usize..step.terms.1 as usize]
            .iter()
            .filter(|t| !t.constant)
        {
            let s = &self.sources[t.vector as usize];
            let (r, rdot, rddot) = self.r_of(s, state);
            let (u, omega, alpha) = self.theta_of(s, state);
            let su = t.sign * u;
            let isu = i_times(su);
            match t.class {
                Class::Known => {
                    rv += mul(su, DVec2::new(rdot, r * omega));
                    ra += mul(
                        su,
                        DVec2::new(rddot - r * omega * omega, 2.0 * rdot * omega + r * alpha),
                    );
                }
                Class::Angle(g) => {
                    let g = g as usize;
                    col[g] += r * isu;
                    rv += rdot * su;
                    ra += rddot * su;
                    p[g] += r * su;
                    q[g] += rdot * isu;
                }
                Class::Length(l) => {
                    col[na + l as usize] += su;
                    rv += (r * omega) * isu;
                    ra += mul(su, DVec2::new(-r * omega * omega, r * alpha));
                    w[l as usize] += omega * isu;
                }
                Class::Both(g, l) => {
                    col[g as usize] += r * isu;
                    col[na + l as usize] += su;
                    p[g as usize] += r * su;
                    y = isu;
                }
            }
            if n < 2 {
                // Only a closure check needs the size of the terms.
                mag_v += rdot.abs() + (r * omega).abs();
                mag_a += rddot.abs() + (r * omega * omega).abs() + (rdot * omega).abs() + (r * alpha).abs();
            }
        }
        let x = self.solve_linear(step, n, &col, rv, mag_v, &mut state.conditioning)?;
        self.assign(step, &x, true, state);
        for g in 0..na {
            ra += 2.0 * x[g] * q[g] - x[g] * x[g] * p[g];
        }
        for l in 0..step.n_lengths as usize {
            ra += 2.0 * x[na + l] * w[l];
        }
        if step.case == PositionCase::Case1 {
            ra += 2.0 * x[1] * x[0] * y;
        }
        let x = self.solve_linear(step, n, &col, ra, mag_a, &mut state.conditioning)?;
        self.assign(step, &x, false, state);
        Ok(())
    }

    /// Solves x₀c₀ + x₁c₁ = −R (or the one- and no-unknown checks).
    #[inline]
    pub(super) fn solve_linear(
        &self,
        step: &Step,
        n: usize,
        col: &[DVec2; 2],
        rhs: DVec2,
        magnitude: f64,
        conditioning: &mut f64,
    ) -> Result<[f64; 2], SolveError> {
        let tol = self.options.closure * magnitude;
        match n {
            2 => {
                let det = cross(col[0], col[1]);
                // Relative to the columns' lengths (not their squares' product, which overflows for
                // a mechanism of size 1e77 and underflows for one of 1e-77): scale-free.
                let rel = det / (col[0].length() * col[1].length());
                *conditioning = conditioning.min(rel * rel);
                if !(rel.abs() > self.options.singular) {
                    return Err(SolveError::Singular {
                        loop_name: self.loop_names[step.loop_index].clone(),
                    });
                }
                let inv = 1.0 / det;
                Ok([cross(col[1], rhs) * inv, cross(rhs, col[0]) * inv])
            }
            1 => {
                let c2 = col[0].length_squared();
                if !(c2 > 0.0) {
                    return Err(SolveError::Singular {
                        loop_name: self.loop_names[step.loop_index].clone(),
                    });
                }
                let x = -rhs.dot(col[0]) / c2;
                self.check_closure(step, (rhs + x * col[0]).length(), tol)?;
                Ok([x, 0.0])
            }
            _ => {
                self.check_closure(step, rhs.length(), tol)?;
                Ok([0.0; 2])
            }
        }
    }

    #[inline]
    pub(super) fn assign(&self, step: &Step, x: &[f64; 2], velocity: bool, state: &mut State) {
        let (na, nl) = (step.n_angles as usize, step.n_lengths as usize);
        for (&var, &value) in step.angles[..na].iter().zip(&x[..na]) {
            let v = &mut state.angles[var + 1];
            *(if velocity { &mut v.rate } else { &mut v.accel }) = value;
        }
        for (&var, &value) in step.lengths[..nl].iter().zip(&x[na..na + nl]) {
            let v = &mut state.lengths[var + 1];
            *(if velocity { &mut v.rate } else { &mut v.accel }) = value;
        }
    }
}
