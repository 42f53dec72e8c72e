//! The block solver's LU factorisation with partial pivoting, against an independent method: random
//! systems of 2 to 16 unknowns (the block sizes a plan can have) built so that partial pivoting must
//! swap rows after the first column, solved by `lu_factor`/`lu_solve` and compared with the known
//! solution within the bound that the condition number allows, and with the residual that backward
//! stability promises. The condition number comes from an inverse by Gauss–Jordan elimination with
//! full pivoting, written here and sharing nothing with the solver.
#![allow(clippy::unwrap_used)]

use nbar_solver::{lu_factor, lu_solve};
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
