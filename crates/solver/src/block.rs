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

use crate::state::Unknown;
use crate::system::{Angle, Length, LoopSystem};

/// Iterations of Newton–Raphson before giving up (the default of `SolveOptions::block_iterations`).
pub const MAX_ITERATIONS: usize = 60;
/// Convergence: |F| ≤ this × the mechanism's size (the default of `SolveOptions::block_tolerance`).
pub const BLOCK_TOLERANCE: f64 = 1e-13;
/// The most loops a block may have (the search over loop subsets stops there).
pub const MAX_BLOCK_LOOPS: usize = 8;

#[derive(Debug, Clone, Copy)]
pub(crate) struct BlockTerm {
    pub(crate) row: usize,
    pub(crate) sign: f64,
    pub(crate) vector: usize,
    pub(crate) angle_col: Option<usize>,
    pub(crate) length_col: Option<usize>,
}

/// One block: its loops, its unknowns (the columns) and its terms.
#[derive(Debug, Clone)]
pub(crate) struct LoopBlock {
    pub(crate) names: String,
    pub(crate) unknowns: Vec<Unknown>,
    pub(crate) terms: Vec<BlockTerm>,
}

impl LoopBlock {
    pub(crate) fn new(system: &LoopSystem, loops: Vec<usize>, unknowns: Vec<Unknown>) -> LoopBlock {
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
                    vector: t.vector.0,
                    angle_col,
                    length_col,
                });
            }
        }
        LoopBlock {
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
    lu_factor_at(n, a, piv).is_ok()
}

/// [`lu_factor`], saying where it stops: the column whose pivot is too small (0 for a matrix with
/// no entry, or one not finite).
///
/// # Errors
/// The first column with no pivot: the unknown the system does not determine.
pub fn lu_factor_at(n: usize, a: &mut [f64], piv: &mut [usize]) -> Result<(), usize> {
    let scale = a[..n * n].iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return Err(0);
    }
    for k in 0..n {
        let (mut p, mut best) = (k, a[k * n + k].abs());
        for i in k + 1..n {
            if a[i * n + k].abs() > best {
                (p, best) = (i, a[i * n + k].abs());
            }
        }
        if !(best > 1e-12 * scale) {
            return Err(k);
        }
        piv[k] = p;
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
        }
        // Rows with nothing under the pivot are left as they are: the force systems are sparse
        // (a column touches at most two bodies), and most rows skip most steps.
        let (top, rest) = a.split_at_mut((k + 1) * n);
        let pivot_row = &top[k * n..k * n + n];
        for row in rest.chunks_exact_mut(n).take(n - k - 1) {
            if row[k] == 0.0 {
                continue;
            }
            let f = row[k] / pivot_row[k];
            row[k] = f;
            for (x, &p) in row[k + 1..].iter_mut().zip(&pivot_row[k + 1..]) {
                *x -= f * p;
            }
        }
    }
    Ok(())
}

/// Solves A·x = b with the factors of [`lu_factor`]; `b` becomes x. Since the factorisation swapped
/// whole rows, P is applied to b first (all swaps, in order), then L·y = P·b forward and U·x = y back.
pub fn lu_solve(n: usize, a: &[f64], piv: &[usize], b: &mut [f64]) {
    for (k, &p) in piv.iter().enumerate().take(n) {
        b.swap(k, p);
    }
    for k in 0..n {
        let bk = b[k];
        if bk == 0.0 {
            continue;
        }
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

/// The block solver's LU factorisation with partial pivoting, against an independent method: random
/// systems of 2 to 16 unknowns (the block sizes a plan can have) built so that partial pivoting must
/// swap rows after the first column, solved by `lu_factor`/`lu_solve` and compared with the known
/// solution within the bound that the condition number allows, and with the residual that backward
/// stability promises. The condition number comes from an inverse by Gauss–Jordan elimination with
/// full pivoting, written here and sharing nothing with the solver.
#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::{lu_factor, lu_solve};
    use proptest::prelude::*;
    use proptest::test_runner::RngSeed;

    /// A⁻¹ by Gauss–Jordan with full pivoting (row-major n×n), or `None` if singular.
    fn inverse(n: usize, a: &[f64]) -> Option<Vec<f64>> {
        let mut m = a.to_vec();
        let mut inv = vec![0.0; n * n];
        for i in 0..n {
            inv[i * n + i] = 1.0;
        }
        let mut col_of_row = vec![0usize; n];
        let mut used_row = vec![false; n];
        let mut used_col = vec![false; n];
        for _ in 0..n {
            let (mut br, mut bc, mut best) = (0, 0, -1.0f64);
            for r in (0..n).filter(|&r| !used_row[r]) {
                for c in (0..n).filter(|&c| !used_col[c]) {
                    if m[r * n + c].abs() > best {
                        (br, bc, best) = (r, c, m[r * n + c].abs());
                    }
                }
            }
            if best <= 0.0 {
                return None;
            }
            used_row[br] = true;
            used_col[bc] = true;
            col_of_row[br] = bc;
            let p = m[br * n + bc];
            for j in 0..n {
                m[br * n + j] /= p;
                inv[br * n + j] /= p;
            }
            for r in 0..n {
                if r != br {
                    let f = m[r * n + bc];
                    if f != 0.0 {
                        for j in 0..n {
                            m[r * n + j] -= f * m[br * n + j];
                            inv[r * n + j] -= f * inv[br * n + j];
                        }
                    }
                }
            }
        }
        // Row r of the reduced system is unknown col_of_row[r]: x[col_of_row[r]] = Σ inv[r][·] b.
        let mut out = vec![0.0; n * n];
        for r in 0..n {
            out[col_of_row[r] * n..col_of_row[r] * n + n].copy_from_slice(&inv[r * n..r * n + n]);
        }
        Some(out)
    }

    fn norm_inf(n: usize, a: &[f64]) -> f64 {
        (0..n)
            .map(|i| a[i * n..i * n + n].iter().map(|x| x.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    }

    fn max_abs(x: &[f64]) -> f64 {
        x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 10_000, max_global_rejects: 1 << 20, rng_seed: RngSeed::Fixed(0x6e62_6172), ..ProptestConfig::default() })]

        /// 10⁴ random systems of 3 to 16 unknowns that need pivoting beyond the first column: the solution agrees with the
        /// known one to 1e-12·cond(A) and the residual is at rounding level (≤ 1e-12·‖A‖·‖x‖).
        #[test]
        fn lu_solves_systems_that_need_pivoting(
            n in 3usize..=16,
            entries in proptest::collection::vec(-1.0..1.0f64, 16 * 16),
            x_true in proptest::collection::vec(-1.0..1.0f64, 16),
            small in proptest::collection::vec(-1e-3..1e-3f64, 16),
            exponent in -150i32..150,
        ) {
            let scale = 2f64.powi(exponent);
            // A random matrix whose diagonal is tiny: every column's pivot lies off the diagonal, so the
            // rows are swapped at nearly every column (the first included).
            let mut a: Vec<f64> = (0..n * n).map(|k| entries[k] * scale).collect();
            for i in 0..n {
                a[i * n + i] = small[i] * scale;
            }
            let inv = inverse(n, &a);
            prop_assume!(inv.is_some());
            let cond = norm_inf(n, &a) * norm_inf(n, &inv.unwrap());
            prop_assume!(cond.is_finite() && cond < 1e10);
            let x_true = &x_true[..n];
            let mut b: Vec<f64> = (0..n).map(|i| (0..n).map(|j| a[i * n + j] * x_true[j]).sum()).collect();
            let b0 = b.clone();
            let mut lu = a.clone();
            let mut piv = vec![0usize; n];
            prop_assert!(lu_factor(n, &mut lu, &mut piv));
            // Only systems that swap rows after the first column count.
            prop_assume!(piv.iter().enumerate().skip(1).any(|(k, &p)| p != k));
            lu_solve(n, &lu, &piv, &mut b);
            let err = x_true.iter().zip(&b).map(|(t, x)| (t - x).abs()).fold(0.0, f64::max);
            prop_assert!(err <= 1e-12 * cond * max_abs(x_true), "n = {n}: error {err:e}, cond {cond:e}");
            let residual = (0..n)
                .map(|i| ((0..n).map(|j| a[i * n + j] * b[j]).sum::<f64>() - b0[i]).abs())
                .fold(0.0, f64::max);
            prop_assert!(residual <= 1e-12 * norm_inf(n, &a) * max_abs(&b), "residual {residual:e}");
        }
    }

    /// The case that was solved wrongly before the fix: a 3×3 system whose second column pivots.
    #[test]
    fn second_column_pivot() {
        let a = [1.0, 2.0, 3.0, 2.0, 4.0 + 1e-3, 1.0, 0.5, 7.0, 2.0];
        let x = [1.0, -2.0, 0.5];
        let mut b: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|j| a[i * 3 + j] * x[j]).sum())
            .collect();
        let mut lu = a.to_vec();
        let mut piv = [0usize; 3];
        assert!(lu_factor(3, &mut lu, &mut piv));
        assert_eq!(piv[1], 2, "column 1 pivots on row 2");
        lu_solve(3, &lu, &piv, &mut b);
        for (got, want) in b.iter().zip(x) {
            assert!((got - want).abs() < 1e-12, "{b:?}");
        }
    }

    /// A singular system is reported, whatever its scale.
    #[test]
    fn singular_is_refused_at_any_scale() {
        for scale in [1e-200, 1.0, 1e200] {
            let mut a = [1.0 * scale, 2.0 * scale, 2.0 * scale, 4.0 * scale];
            let mut piv = [0usize; 2];
            assert!(!lu_factor(2, &mut a, &mut piv), "scale {scale:e}");
        }
    }
}
