//! Small dense kernels on caller-owned row-major buffers, so that the solvers allocate nothing per
//! call. Sizes here are tens to a few hundred; plain loops beat a general linear-algebra call that
//! would need owned matrices.

/// Factors the symmetric `k × k` matrix in `a` (row-major, lower triangle read) in place into its
/// Cholesky factor L (lower triangle written; the strict upper triangle is left as garbage).
///
/// Returns `false` when a pivot is not finite or not above `rel_pivot` times the original diagonal
/// entry: the matrix is then (numerically) not positive definite and the caller must regularise or
/// drop a column. A relative test rather than `> 0` catches columns that are linear combinations of
/// earlier ones, whose pivot is rounding noise of either sign.
pub(crate) fn cholesky_in_place(a: &mut [f64], k: usize, rel_pivot: f64) -> bool {
    for j in 0..k {
        let (done, rest) = a.split_at_mut((j + 1) * k);
        let row_j = &mut done[j * k..];
        let original = row_j[j];
        let d = original - dot(&row_j[..j], &row_j[..j]);
        if !(d.is_finite() && d > rel_pivot * original.abs() && d > 0.0) {
            return false;
        }
        let ljj = d.sqrt();
        row_j[j] = ljj;
        let row_j = &row_j[..j];
        for row_i in rest.chunks_exact_mut(k) {
            row_i[j] = (row_i[j] - dot(&row_i[..j], row_j)) / ljj;
        }
    }
    true
}

/// Σ aᵢbᵢ with four running sums: the factorisations' inner loop, which a single sum would hold
/// to one add per floating-point latency.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = a4
        .remainder()
        .iter()
        .zip(b4.remainder())
        .map(|(x, y)| x * y)
        .sum();
    let mut s = [0.0; 4];
    for (x, y) in a4.zip(b4) {
        for l in 0..4 {
            s[l] += x[l] * y[l];
        }
    }
    (s[0] + s[1]) + (s[2] + s[3]) + tail
}

/// Solves L Lᵀ y = b in place (`b` becomes y) with the factor from [`cholesky_in_place`].
pub(crate) fn cholesky_solve(l: &[f64], k: usize, b: &mut [f64]) {
    for i in 0..k {
        b[i] = (b[i] - dot(&l[i * k..i * k + i], &b[..i])) / l[i * k + i];
    }
    for i in (0..k).rev() {
        let mut s = b[i];
        for p in i + 1..k {
            s -= l[p * k + i] * b[p];
        }
        b[i] = s / l[i * k + i];
    }
}

/// ∞-norm of a slice (0 for an empty one).
pub(crate) fn norm_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Euclidean norm of a slice.
pub(crate) fn norm2(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Grows `v` to exactly `len` entries (default-filled), reporting allocation failure instead of
/// aborting, so absurd problem sizes come back as an error.
pub(crate) fn ensure_len<T: Clone + Default>(v: &mut Vec<T>, len: usize) -> bool {
    if v.len() < len && v.try_reserve_exact(len - v.len()).is_err() {
        return false;
    }
    v.resize(len, T::default());
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_spd_system() {
        // A = [[4, 2, 0], [2, 5, 1], [0, 1, 3]], x = [1, -2, 3] → b = A x.
        let a0 = [4.0, 2.0, 0.0, 2.0, 5.0, 1.0, 0.0, 1.0, 3.0];
        let x = [1.0, -2.0, 3.0];
        let mut b = [0.0; 3];
        for i in 0..3 {
            b[i] = (0..3).map(|j| a0[i * 3 + j] * x[j]).sum();
        }
        let mut a = a0;
        assert!(cholesky_in_place(&mut a, 3, 1e-14));
        cholesky_solve(&a, 3, &mut b);
        for i in 0..3 {
            assert!((b[i] - x[i]).abs() < 1e-14, "{b:?}");
        }
    }

    #[test]
    fn cholesky_rejects_singular_and_indefinite() {
        let mut singular = [1.0, 1.0, 1.0, 1.0];
        assert!(!cholesky_in_place(&mut singular, 2, 1e-12));
        let mut indefinite = [1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_in_place(&mut indefinite, 2, 0.0));
        let mut nan = [f64::NAN];
        assert!(!cholesky_in_place(&mut nan, 1, 0.0));
    }

    #[test]
    fn ensure_len_reports_impossible_sizes() {
        let mut v: Vec<f64> = Vec::new();
        assert!(!ensure_len(&mut v, usize::MAX / 4));
        assert!(ensure_len(&mut v, 3));
        assert_eq!(v, [0.0; 3]);
    }
}
