//! The few dense kernels the database needs on small row-major matrices (d ≤ a few hundred).

/// Lower Cholesky factor of a symmetric positive definite `d × d` matrix, row-major; `None` if a
/// pivot is not positive.
pub(crate) fn cholesky(a: &[f64], d: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; d * d];
    for i in 0..d {
        for j in 0..=i {
            let mut s = a[i * d + j];
            for k in 0..j {
                s -= l[i * d + k] * l[j * d + k];
            }
            if i == j {
                if s <= 0.0 || !s.is_finite() {
                    return None;
                }
                l[i * d + i] = s.sqrt();
            } else {
                l[i * d + j] = s / l[j * d + j];
            }
        }
    }
    Some(l)
}

/// Inverse and log-determinant of a symmetric positive definite `d × d` matrix (row-major), by its
/// Cholesky factor; `None` if it is not positive definite.
pub(crate) fn spd_inverse(a: &[f64], d: usize) -> Option<(Vec<f64>, f64)> {
    let l = cholesky(a, d)?;
    let log_det = 2.0 * (0..d).map(|i| l[i * d + i].ln()).sum::<f64>();
    // Columns of L⁻¹ by forward substitution, then A⁻¹ = L⁻ᵀ L⁻¹.
    let mut linv = vec![0.0; d * d];
    for c in 0..d {
        for i in c..d {
            let mut s = if i == c { 1.0 } else { 0.0 };
            for k in c..i {
                s -= l[i * d + k] * linv[k * d + c];
            }
            linv[i * d + c] = s / l[i * d + i];
        }
    }
    let mut inv = vec![0.0; d * d];
    for i in 0..d {
        for j in 0..=i {
            let s: f64 = (i..d).map(|k| linv[k * d + i] * linv[k * d + j]).sum();
            inv[i * d + j] = s;
            inv[j * d + i] = s;
        }
    }
    Some((inv, log_det))
}

/// ‖L⁻¹ r‖² by forward substitution, using `tmp` (length d) as scratch.
pub(crate) fn mahalanobis_sq(l: &[f64], r: &[f64], tmp: &mut [f64]) -> f64 {
    let d = r.len();
    let mut sum = 0.0;
    for i in 0..d {
        let row = &l[i * d..i * d + i];
        let mut s = r[i];
        for (lk, yk) in row.iter().zip(tmp.iter()) {
            s -= lk * yk;
        }
        let y = s / l[i * d + i];
        tmp[i] = y;
        sum += y * y;
    }
    sum
}

/// Leading eigenvector of a symmetric PSD `d × d` matrix by power iteration, with its eigenvalue.
/// Starts from the column of the largest diagonal entry, which is never orthogonal to the leading
/// eigenvector unless that column is zero (then the matrix is zero, and the caller makes a leaf).
pub(crate) fn leading_eigen(c: &[f64], d: usize) -> (Vec<f64>, f64) {
    let start = (0..d)
        .max_by(|&a, &b| c[a * d + a].total_cmp(&c[b * d + b]))
        .unwrap_or(0);
    let mut v: Vec<f64> = (0..d).map(|i| c[i * d + start]).collect();
    let mut lambda = normalise(&mut v);
    if lambda == 0.0 {
        return (v, 0.0);
    }
    let mut w = vec![0.0; d];
    for _ in 0..200 {
        for (i, wi) in w.iter_mut().enumerate() {
            *wi = c[i * d..(i + 1) * d]
                .iter()
                .zip(&v)
                .map(|(a, b)| a * b)
                .sum();
        }
        let next = normalise(&mut w);
        let change: f64 = w.iter().zip(&v).map(|(a, b)| (a - b).abs()).sum();
        std::mem::swap(&mut v, &mut w);
        lambda = next;
        if change < 1e-10 || next == 0.0 {
            break;
        }
    }
    (v, lambda)
}

fn normalise(v: &mut [f64]) -> f64 {
    let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if n > 0.0 && n.is_finite() {
        v.iter_mut().for_each(|x| *x /= n);
        n
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_and_mahalanobis() {
        let a = [4.0, 2.0, 2.0, 3.0];
        let l = cholesky(&a, 2).expect("spd");
        // L Lᵀ = A.
        assert!((l[0] * l[0] - 4.0).abs() < 1e-12 && (l[2] * l[0] - 2.0).abs() < 1e-12);
        assert!((l[2] * l[2] + l[3] * l[3] - 3.0).abs() < 1e-12);
        // A⁻¹ (2, 1) by hand: det 8, A⁻¹ = [3 −2; −2 4] / 8.
        let x = [(3.0 * 2.0 - 2.0) / 8.0, (-2.0 * 2.0 + 4.0) / 8.0];
        let mut tmp = [0.0; 2];
        // rᵀA⁻¹r for r = (2, 1): x = A⁻¹ r, so r·x.
        let m = mahalanobis_sq(&l, &[2.0, 1.0], &mut tmp);
        assert!((m - (2.0 * x[0] + x[1])).abs() < 1e-12);
    }

    #[test]
    fn spd_inverse_by_hand() {
        let (inv, log_det) = spd_inverse(&[4.0, 2.0, 2.0, 3.0], 2).expect("spd");
        let expected = [3.0 / 8.0, -2.0 / 8.0, -2.0 / 8.0, 4.0 / 8.0];
        assert!(inv.iter().zip(expected).all(|(a, b)| (a - b).abs() < 1e-12));
        assert!((log_det - 8f64.ln()).abs() < 1e-12);
    }

    #[test]
    fn power_iteration_finds_major_axis() {
        let c = [1.0, 0.9, 0.9, 1.0];
        let (v, l) = leading_eigen(&c, 2);
        assert!((l - 1.9).abs() < 1e-8);
        assert!((v[0].abs() - v[1].abs()).abs() < 1e-6);
    }
}
