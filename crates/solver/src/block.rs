//! Blocks of loops that close only together (non-dyadic mechanisms: triads and other class-III or
//! higher Assur groups), solved simultaneously.
//!
//! A block of m loops has exactly 2m unknown scalars u (angles φ and lengths ρ). Its equations are the
//! real and imaginary parts of every loop, F(u) = [Σ sₖ rₖ e^{iθₖ}]_loops = 0, and its Jacobian is exact:
//! ∂/∂φ_g = Σ_{θₖ = φ_g + cₖ} i sₖ rₖ e^{iθₖ}, ∂/∂ρ_l = Σ_{rₖ = ρ_l} sₖ e^{iθₖ}. Positions come from
//! damped Newton–Raphson, J Δ = −F with the step halved until |F| decreases, seeded from the state's
//! current values (the previous step, or the sketch). Velocities and accelerations are linear in the
//! unknown rates with the same Jacobian: J u̇ = −R_v and J ü = −R_a, where R_v and R_a are the velocity
//! and acceleration loop sums with the unknowns' rates (or accelerations) left out.

use glam::DVec2;

use crate::complex::{i_times, mul, unit};
use crate::error::SolveError;
use crate::plan::{SolvePlan, State, Unknown};
use crate::system::{Angle, Length, LoopSystem};

/// Iterations of Newton–Raphson before giving up.
pub const MAX_ITERATIONS: usize = 60;
/// Convergence: |F| ≤ this × the mechanism's size.
pub const BLOCK_TOLERANCE: f64 = 1e-13;
/// The most loops a block may have (the search over loop subsets stops there).
pub const MAX_BLOCK_LOOPS: usize = 8;

#[derive(Debug, Clone, Copy)]
pub(crate) struct BlockTerm {
    row: usize,
    sign: f64,
    vector: usize,
    angle_col: Option<usize>,
    length_col: Option<usize>,
}

/// One block: its loops, its unknowns (the columns) and its terms.
#[derive(Debug, Clone)]
pub(crate) struct Block {
    pub(crate) names: String,
    pub(crate) unknowns: Vec<Unknown>,
    terms: Vec<BlockTerm>,
}

impl Block {
    pub(crate) fn new(system: &LoopSystem, loops: Vec<usize>, unknowns: Vec<Unknown>) -> Block {
        let mut terms = Vec::new();
        for (row, &l) in loops.iter().enumerate() {
            for t in &system.loops[l].terms {
                let v = &system.vectors[t.vector];
                let angle_col = match v.theta {
                    Angle::Var { var, .. } => unknowns.iter().position(|u| *u == Unknown::Angle(var)),
                    Angle::Fixed(_) => None,
                };
                let length_col = match v.r {
                    Length::Var(var) => unknowns.iter().position(|u| *u == Unknown::Length(var)),
                    Length::Fixed(_) => None,
                };
                terms.push(BlockTerm {
                    row,
                    sign: t.sign,
                    vector: t.vector,
                    angle_col,
                    length_col,
                });
            }
        }
        Block {
            names: loops
                .iter()
                .map(|&l| system.loops[l].name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            unknowns,
            terms,
        }
    }

    /// Scratch doubles a solve of this block needs.
    pub(crate) fn scratch_len(&self) -> usize {
        let n = self.unknowns.len();
        n * n + 4 * n
    }
}

/// The unknowns of loop set `loops` not yet known, in order of first appearance.
pub(crate) fn unknowns_of_loops(
    system: &LoopSystem,
    loops: &[usize],
    known_angle: &[bool],
    known_length: &[bool],
) -> Vec<Unknown> {
    let mut u = Vec::new();
    // Long loops (the fundamental cycles of a large graph) are deduplicated by a set, short ones by
    // a scan.
    let terms: usize = loops.iter().map(|&l| system.loops[l].terms.len()).sum();
    let mut seen = (terms > 32).then(std::collections::HashSet::new);
    let mut add = |x: Unknown, u: &mut Vec<Unknown>| {
        let new = match &mut seen {
            Some(set) => set.insert(x),
            None => !u.contains(&x),
        };
        if new {
            u.push(x);
        }
    };
    for &l in loops {
        for t in &system.loops[l].terms {
            let v = &system.vectors[t.vector];
            if let Angle::Var { var, .. } = v.theta
                && !known_angle[var]
            {
                add(Unknown::Angle(var), &mut u);
            }
            if let Length::Var(var) = v.r
                && !known_length[var]
            {
                add(Unknown::Length(var), &mut u);
            }
        }
    }
    u
}

/// The smallest set of the remaining loops (2 to [`MAX_BLOCK_LOOPS`]) whose unknowns number exactly
/// twice its loops, searched in order of size and, within a size, from the lowest loop index.
///
/// Only sets that hang together are tried — each loop shares an unknown with another of the set — since
/// a smallest block is always connected (a part that shared nothing with the rest would be a smaller
/// block itself, or leave the rest over- or under-determined). The sets are enumerated without
/// repeats by extending from their lowest loop only to higher ones that border the set (Wernicke's
/// ESU), so a chain or ladder of loops costs a few sets per loop, not every pair and triple of them;
/// at most 200 000 sets are tried in all.
pub(crate) fn find_block(
    system: &LoopSystem,
    remaining: &[usize],
    known_angle: &[bool],
    known_length: &[bool],
) -> Option<(Vec<usize>, Vec<Unknown>)> {
    let n = remaining.len();
    // The remaining loops by position 0..n, and their neighbours: loops sharing an unknown.
    let unknowns: Vec<Vec<Unknown>> = remaining
        .iter()
        .map(|&l| unknowns_of_loops(system, &[l], known_angle, known_length))
        .collect();
    let mut by_unknown: std::collections::HashMap<Unknown, Vec<usize>> = std::collections::HashMap::new();
    for (i, us) in unknowns.iter().enumerate() {
        for u in us {
            by_unknown.entry(*u).or_default().push(i);
        }
    }
    let neighbours: Vec<Vec<usize>> = unknowns
        .iter()
        .enumerate()
        .map(|(i, us)| {
            let mut v: Vec<usize> = us
                .iter()
                .flat_map(|u| by_unknown[u].iter().copied())
                .filter(|&j| j != i)
                .collect();
            v.sort_unstable();
            v.dedup();
            v
        })
        .collect();
    let mut search = Esu {
        neighbours: &neighbours,
        budget: 200_000,
        in_set: vec![false; n],
        bordering: vec![0; n],
    };
    for k in 2..=n.min(MAX_BLOCK_LOOPS) {
        for (v, around) in neighbours.iter().enumerate() {
            let mut found = None;
            let mut check = |set: &[usize]| {
                let loops: Vec<usize> = set.iter().map(|&i| remaining[i]).collect();
                let u = unknowns_of_loops(system, &loops, known_angle, known_length);
                if u.len() == 2 * k {
                    found = Some((loops, u));
                    true
                } else {
                    false
                }
            };
            let extension: Vec<usize> = around.iter().copied().filter(|&w| w > v).collect();
            search.enter(v);
            let stop = search.extend(&mut vec![v], extension, v, k, &mut check);
            search.leave(v);
            if found.is_some() {
                return found;
            }
            if stop {
                return None;
            }
        }
    }
    None
}

/// The enumeration of connected sets of loops behind [`find_block`].
struct Esu<'a> {
    neighbours: &'a [Vec<usize>],
    /// Sets still to try.
    budget: usize,
    /// Whether each loop is in the current set.
    in_set: Vec<bool>,
    /// How many members of the current set each loop is in or borders.
    bordering: Vec<usize>,
}

impl Esu<'_> {
    fn enter(&mut self, w: usize) {
        self.in_set[w] = true;
        self.bordering[w] += 1;
        for &u in &self.neighbours[w] {
            self.bordering[u] += 1;
        }
    }

    fn leave(&mut self, w: usize) {
        self.in_set[w] = false;
        self.bordering[w] -= 1;
        for &u in &self.neighbours[w] {
            self.bordering[u] -= 1;
        }
    }

    /// Extends `set` (lowest member `v`) by the loops of `extension` to size `k`, calling `check` on
    /// each set of that size; true when `check` accepted one or the budget ran out.
    fn extend(
        &mut self,
        set: &mut Vec<usize>,
        mut extension: Vec<usize>,
        v: usize,
        k: usize,
        check: &mut dyn FnMut(&[usize]) -> bool,
    ) -> bool {
        if set.len() == k {
            if self.budget == 0 {
                return true;
            }
            self.budget -= 1;
            return check(set);
        }
        while let Some(w) = extension.pop() {
            // Loops beyond v that border w but neither the set nor its border so far.
            let mut next = extension.clone();
            for &u in &self.neighbours[w] {
                if u > v && self.bordering[u] == 0 && !next.contains(&u) {
                    next.push(u);
                }
            }
            set.push(w);
            self.enter(w);
            let stop = self.extend(set, next, v, k, check);
            self.leave(w);
            set.pop();
            if stop {
                return true;
            }
        }
        false
    }
}

/// LU factorisation with partial pivoting of the n×n row-major `a`, in place: P·A = L·U with L unit
/// lower triangular (its multipliers stored below the diagonal) and U on and above it. Row swaps
/// exchange whole rows, stored multipliers included (the LAPACK `getrf` convention), and `piv[k]` is the
/// row swapped with row k at column k. Returns false if singular (a pivot below 1e-12 × the largest
/// entry of A, so the test is independent of the system's scale).
pub fn lu_factor(n: usize, a: &mut [f64], piv: &mut [usize]) -> bool {
    let scale = a[..n * n].iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return false;
    }
    for k in 0..n {
        let (mut p, mut best) = (k, a[k * n + k].abs());
        for i in k + 1..n {
            if a[i * n + k].abs() > best {
                (p, best) = (i, a[i * n + k].abs());
            }
        }
        if !(best > 1e-12 * scale) {
            return false;
        }
        piv[k] = p;
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
        }
        for i in k + 1..n {
            let f = a[i * n + k] / a[k * n + k];
            a[i * n + k] = f;
            for j in k + 1..n {
                a[i * n + j] -= f * a[k * n + j];
            }
        }
    }
    true
}

/// Solves A·x = b with the factors of [`lu_factor`]; `b` becomes x. Since the factorisation swapped
/// whole rows, P is applied to b first (all swaps, in order), then L·y = P·b forward and U·x = y back.
pub fn lu_solve(n: usize, a: &[f64], piv: &[usize], b: &mut [f64]) {
    for (k, &p) in piv.iter().enumerate().take(n) {
        b.swap(k, p);
    }
    for k in 0..n {
        let bk = b[k];
        for i in k + 1..n {
            b[i] -= a[i * n + k] * bk;
        }
    }
    for k in (0..n).rev() {
        let mut s = b[k];
        for j in k + 1..n {
            s -= a[k * n + j] * b[j];
        }
        b[k] = s / a[k * n + k];
    }
}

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
    fn block_eval(&self, block: &Block, state: &State, f: &mut [f64], jac: Option<&mut [f64]>) {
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

    fn block_get(&self, block: &Block, state: &State, u: &mut [f64]) {
        for (k, x) in block.unknowns.iter().enumerate() {
            u[k] = match *x {
                Unknown::Angle(a) => state.angle_var(a).0,
                Unknown::Length(l) => state.length_var(l).0,
            };
        }
    }

    fn block_set(&self, block: &Block, state: &mut State, u: &[f64]) {
        for (k, x) in block.unknowns.iter().enumerate() {
            match *x {
                Unknown::Angle(a) => state.set_angle(a, u[k], unit(u[k])),
                Unknown::Length(l) => state.set_length(l, u[k]),
            }
        }
    }

    /// Solves a block's positions by damped Newton–Raphson from the state's current values, then (with
    /// `rates`) its velocities and accelerations.
    pub(crate) fn block_step(&self, block: &Block, state: &mut State, rates: bool) -> Result<(), SolveError> {
        let n = block.unknowns.len();
        let mut scratch = std::mem::take(&mut state.scratch);
        if scratch.len() < block.scratch_len() {
            scratch.resize(block.scratch_len(), 0.0);
        }
        let result = self.block_solve(block, state, &mut scratch, n, rates);
        state.scratch = scratch;
        result
    }

    fn block_solve(
        &self,
        block: &Block,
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
        let tol = BLOCK_TOLERANCE * self.size();
        let norm = |f: &[f64]| f.iter().map(|x| x * x).sum::<f64>().sqrt();
        let singular = || SolveError::Singular {
            loop_name: block.names.clone(),
        };
        // Predict the pose from the previous one and its rates; keep the prediction only if it closes
        // the loops better than the previous pose.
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
            if iterations == MAX_ITERATIONS || !residual.is_finite() {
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
            // Backtracking: halve the step until |F| decreases. The full step evaluates F and J
            // together, since it is almost always taken and the next iteration needs J there.
            let mut lambda = 1.0;
            let before = residual;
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
        // Velocities and accelerations: J u̇ = −R_v, J ü = −R_a at the converged pose.
        if !jac_current {
            self.block_eval(block, state, f, Some(&mut *jac));
        }
        if !lu_factor(n, jac, &mut piv) {
            return Err(singular());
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
            lu_solve(n, jac, &piv, delta);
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
