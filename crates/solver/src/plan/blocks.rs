//! Solving a plan's blocks (loops that close only together) by damped Newton–Raphson with the
//! exact Jacobian, their conditioning, and the search for a mechanism's other assemblies from seeds
//! (see [`crate::block`] for the equations).

use super::*;
use crate::block::{MAX_BLOCK_LOOPS, lu_factor, lu_solve};

impl SolvePlan {
    /// Looks for the assemblies of the mechanism at `input` by solving from `tries` seeds: the sketch,
    /// then the sketch with every unknown angle of each block turned by a different amount (a
    /// low-discrepancy sequence over the full turn) and every unknown length scaled. Two-root loops
    /// take the root nearest the seed. Returns the distinct poses found (positions only), the
    /// sketch's first.
    pub fn assemblies(
        &self,
        system: &LoopSystem,
        input: &[crate::plan::DriverValue],
        tries: usize,
    ) -> Vec<State> {
        const GOLDEN: f64 = 0.618_033_988_749_894_8;
        let mut found: Vec<State> = Vec::new();
        for i in 0..tries.max(1) {
            let mut state = self.seed_state(system);
            if i > 0 {
                let mut k = 0usize;
                for step in self.steps() {
                    for u in &step.unknowns {
                        k += 1;
                        let f = ((i * k) as f64 * GOLDEN).fract();
                        match *u {
                            Unknown::Angle(a) => {
                                let v = state.angle_var(a).0 + f * std::f64::consts::TAU;
                                state.set_angle(a, v, unit(v));
                            }
                            Unknown::Length(l) => {
                                let v = state.length_var(l).0 * (0.5 + f);
                                state.set_length(l, v);
                            }
                        }
                    }
                }
            }
            if self
                .solve_position(input, crate::plan::Branching::Nearest, &mut state)
                .is_err()
            {
                continue;
            }
            let tol = 1e-9 * self.size();
            let same = |a: &State, b: &State| {
                a.joints
                    .iter()
                    .zip(&b.joints)
                    .all(|(p, q)| (p.p - q.p).length() <= tol)
            };
            if !found.iter().any(|f| same(f, &state)) {
                found.push(state);
            }
        }
        found
    }

    /// The worst conditioning of the blocks' Jacobians at `state`: the smallest ratio of the
    /// factorisation's smallest to largest pivot (1 for a plan without blocks, 0 where a Jacobian is
    /// singular). A block whose Newton fails where this is tiny is at a fold of its solution — a limit
    /// of the drivers — rather than failing to converge.
    pub fn block_conditioning(&self, state: &State) -> f64 {
        let mut worst = 1.0f64;
        for block in &self.blocks {
            let n = block.unknowns.len();
            let mut jac = vec![0.0; n * n];
            let mut f = vec![0.0; n];
            let mut piv = vec![0usize; n];
            self.block_eval(block, state, &mut f, Some(&mut jac));
            if !lu_factor(n, &mut jac, &mut piv) {
                return 0.0;
            }
            let pivots = (0..n).map(|k| jac[k * n + k].abs());
            let (lo, hi) = pivots.fold((f64::INFINITY, 0.0f64), |(lo, hi), p| (lo.min(p), hi.max(p)));
            worst = worst.min(lo / hi);
        }
        worst
    }

    /// F and, if `jac`, J at the state's current values (row-major, 2m × 2m).
    pub(super) fn block_eval(
        &self,
        block: &LoopBlock,
        state: &State,
        f: &mut [f64],
        jac: Option<&mut [f64]>,
    ) {
        let n = block.unknowns.len();
        f[..n].fill(0.0);
        let mut jac = jac;
        if let Some(j) = jac.as_deref_mut() {
            j[..n * n].fill(0.0);
        }
        for t in &block.terms {
            let s = self.source(t.vector);
            let (r, _, _) = self.r_of(s, state);
            let (u, _, _) = self.theta_of(s, state);
            let su = t.sign * u;
            let z = su * r;
            f[2 * t.row] += z.x;
            f[2 * t.row + 1] += z.y;
            if let Some(j) = jac.as_deref_mut() {
                if let Some(c) = t.angle_col {
                    let d = i_times(z);
                    j[2 * t.row * n + c] += d.x;
                    j[(2 * t.row + 1) * n + c] += d.y;
                }
                if let Some(c) = t.length_col {
                    j[2 * t.row * n + c] += su.x;
                    j[(2 * t.row + 1) * n + c] += su.y;
                }
            }
        }
    }

    pub(super) fn block_get(&self, block: &LoopBlock, state: &State, u: &mut [f64]) {
        for (k, x) in block.unknowns.iter().enumerate() {
            u[k] = match *x {
                Unknown::Angle(a) => state.angle_var(a).0,
                Unknown::Length(l) => state.length_var(l).0,
            };
        }
    }

    pub(super) fn block_set(&self, block: &LoopBlock, state: &mut State, u: &[f64]) {
        for (k, x) in block.unknowns.iter().enumerate() {
            match *x {
                Unknown::Angle(a) => state.set_angle(a, u[k], unit(u[k])),
                Unknown::Length(l) => state.set_length(l, u[k]),
            }
        }
    }

    /// Solves a block's positions by damped Newton–Raphson from the state's current values, then (with
    /// `rates`) its velocities and accelerations. Each iteration takes the Newton step, halved until
    /// |F| decreases (down to a millionth of it); the solve fails ([`SolveError::NoConvergence`])
    /// after [`SolveOptions::block_iterations`], or at once when no such step lowers |F| from above
    /// the tolerance while it stays above a hundred times it: u is then at a stationary point of |F|² that is no
    /// solution (past a fold, where the loops do not close), which further iterations only revisit.
    pub(crate) fn block_step(
        &self,
        block: &LoopBlock,
        state: &mut State,
        rates: bool,
    ) -> Result<(), SolveError> {
        let n = block.unknowns.len();
        let mut scratch = std::mem::take(&mut state.scratch);
        if scratch.len() < block.scratch_len() {
            scratch.resize(block.scratch_len(), 0.0);
        }
        let result = self.block_solve(block, state, &mut scratch, n, rates);
        state.scratch = scratch;
        result
    }

    pub(super) fn block_solve(
        &self,
        block: &LoopBlock,
        state: &mut State,
        scratch: &mut [f64],
        n: usize,
        rates: bool,
    ) -> Result<(), SolveError> {
        let (jac, rest) = scratch.split_at_mut(n * n);
        let (f, rest) = rest.split_at_mut(n);
        let (delta, rest) = rest.split_at_mut(n);
        let (u0, rest) = rest.split_at_mut(n);
        let u1 = &mut rest[..n];
        let mut piv = [0usize; 2 * MAX_BLOCK_LOOPS];
        let tol = self.options.block_tolerance * self.size();
        let singular = || SolveError::Singular {
            loop_name: block.names.clone(),
        };
        let mut residual = self.block_predict(block, state, f, u0, u1);
        self.block_eval(block, state, f, Some(&mut *jac));
        let mut jac_current = true;
        let mut iterations = 0;
        // Past the tolerance, Newton is polished (twice at most) until at rounding level, so that
        // positions are as exact as the closed forms' and the rates built on them too.
        let rounding = 2.0 * f64::EPSILON * self.size();
        let mut polish = 0;
        while residual > tol || (polish < 2 && residual > rounding) {
            if residual <= tol {
                polish += 1;
            }
            if iterations == self.options.block_iterations || !residual.is_finite() {
                if residual <= tol {
                    break;
                }
                return Err(SolveError::NoConvergence {
                    loop_names: block.names.clone(),
                    iterations,
                    residual,
                });
            }
            iterations += 1;
            if !lu_factor(n, jac, &mut piv) {
                if residual <= tol {
                    // The factorisation overwrote J: the rates must rebuild it.
                    jac_current = false;
                    break;
                }
                return Err(singular());
            }
            for k in 0..n {
                delta[k] = -f[k];
            }
            lu_solve(n, jac, &piv, delta);
            self.block_get(block, state, u0);
            let step_size = delta.iter().fold(0.0f64, |m, d| m.max(d.abs()));
            let before = residual;
            (residual, jac_current) = self.block_line_search(block, state, (u0, u1, delta), f, jac, residual);
            if before > tol && !(residual < before) && residual > 100.0 * tol {
                // Not even a millionth of the Newton step lowers |F|: u is at a stationary point of
                // |F|² away from a solution — past a fold, where the loops do not close — and
                // further iterations would only repeat this search.
                return Err(SolveError::NoConvergence {
                    loop_names: block.names.clone(),
                    iterations,
                    residual,
                });
            }
            if before <= tol && !(residual < 0.5 * before) {
                // Polishing gained nothing: keep the better pose and stop.
                if residual > before {
                    self.block_set(block, state, u0);
                    jac_current = false;
                }
                break;
            }
            // At the limit of double precision a step no longer changes u: accept a residual that is
            // already at rounding level.
            let scale = u0.iter().fold(1.0f64, |m, x| m.max(x.abs()));
            if step_size <= 8.0 * f64::EPSILON * scale && residual <= 100.0 * tol {
                break;
            }
            if !jac_current {
                self.block_eval(block, state, f, Some(&mut *jac));
                jac_current = true;
            }
        }
        if !rates {
            return Ok(());
        }
        self.block_rates(block, state, (jac, f, delta), &mut piv, jac_current)
    }

    /// Backtracking along the Newton step `delta` from `u0`: halved until |F| decreases (or below a
    /// millionth). The full step evaluates F and J together, since it is almost always taken and
    /// the next iteration needs J there. Returns |F| at the pose taken and whether J is of it.
    fn block_line_search(
        &self,
        block: &LoopBlock,
        state: &mut State,
        (u0, u1, delta): (&[f64], &mut [f64], &[f64]),
        f: &mut [f64],
        jac: &mut [f64],
        mut residual: f64,
    ) -> (f64, bool) {
        let n = f.len();
        let norm = |f: &[f64]| f.iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut jac_current;
        let mut lambda = 1.0;
        loop {
            for k in 0..n {
                u1[k] = u0[k] + lambda * delta[k];
            }
            self.block_set(block, state, u1);
            let with_jac = lambda == 1.0;
            self.block_eval(block, state, f, if with_jac { Some(&mut *jac) } else { None });
            jac_current = with_jac;
            let r = norm(f);
            if r < residual || lambda < 1e-6 {
                residual = r;
                break;
            }
            lambda *= 0.5;
        }
        (residual, jac_current)
    }

    /// Predicts a block's pose from the previous one and its rates over the step's `state.step_hint`,
    /// keeping the prediction only if it closes the loops better; returns |F| at the pose kept.
    fn block_predict(
        &self,
        block: &LoopBlock,
        state: &mut State,
        f: &mut [f64],
        u0: &mut [f64],
        u1: &mut [f64],
    ) -> f64 {
        let norm = |f: &[f64]| f.iter().map(|x| x * x).sum::<f64>().sqrt();
        let tau = state.step_hint;
        self.block_eval(block, state, f, None);
        let mut residual = norm(f);
        if tau != 0.0 && tau.is_finite() {
            self.block_get(block, state, u0);
            for (k, x) in block.unknowns.iter().enumerate() {
                let (_, rate, accel) = match *x {
                    Unknown::Angle(a) => state.angle_var(a),
                    Unknown::Length(l) => state.length_var(l),
                };
                u1[k] = u0[k] + tau * (rate + 0.5 * tau * accel);
            }
            self.block_set(block, state, u1);
            self.block_eval(block, state, f, None);
            let predicted = norm(f);
            if predicted < residual {
                residual = predicted;
            } else {
                self.block_set(block, state, u0);
            }
        }
        residual
    }

    /// A converged block's velocities and accelerations: J u̇ = −R_v, J ü = −R_a at its pose (J
    /// rebuilt unless `jac_current`; `f` is the residual's buffer, of the block's size), and the
    /// state's conditioning from J's pivots.
    fn block_rates(
        &self,
        block: &LoopBlock,
        state: &mut State,
        (jac, f, delta): (&mut [f64], &mut [f64], &mut [f64]),
        piv: &mut [usize],
        jac_current: bool,
    ) -> Result<(), SolveError> {
        let n = f.len();
        if !jac_current {
            self.block_eval(block, state, f, Some(&mut *jac));
        }
        if !lu_factor(n, jac, piv) {
            return Err(SolveError::Singular {
                loop_name: block.names.clone(),
            });
        }
        let (lo, hi) = (0..n)
            .map(|k| jac[k * n + k].abs())
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), p| (lo.min(p), hi.max(p)));
        state.conditioning = state.conditioning.min((lo / hi) * (lo / hi));
        for pass in 0..2 {
            delta[..n].fill(0.0);
            for t in &block.terms {
                let s = self.source(t.vector);
                let (r, rdot, rddot) = self.r_of(s, state);
                let (u, omega, alpha) = self.theta_of(s, state);
                let su = t.sign * u;
                let z = if pass == 0 {
                    let rd = if t.length_col.is_some() { 0.0 } else { rdot };
                    let w = if t.angle_col.is_some() { 0.0 } else { omega };
                    mul(su, DVec2::new(rd, r * w))
                } else {
                    let rdd = if t.length_col.is_some() { 0.0 } else { rddot };
                    let al = if t.angle_col.is_some() { 0.0 } else { alpha };
                    mul(
                        su,
                        DVec2::new(rdd - r * omega * omega, 2.0 * rdot * omega + r * al),
                    )
                };
                delta[2 * t.row] -= z.x;
                delta[2 * t.row + 1] -= z.y;
            }
            lu_solve(n, jac, piv, delta);
            for (k, x) in block.unknowns.iter().enumerate() {
                match (*x, pass) {
                    (Unknown::Angle(a), 0) => state.set_angle_rate(a, delta[k]),
                    (Unknown::Angle(a), _) => state.set_angle_accel(a, delta[k]),
                    (Unknown::Length(l), 0) => state.set_length_rate(l, delta[k]),
                    (Unknown::Length(l), _) => state.set_length_accel(l, delta[k]),
                }
            }
        }
        Ok(())
    }
}
