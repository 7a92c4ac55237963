//! Lawson–Hanson NNLS against brute force over every passive set on small problems.
//!
//! Tests live in `mod solve` so that `cargo test -p mmm solve` selects them.

use mmm::solve::{nnls, Nnls, SolveError};
use nalgebra::{DMatrix, DVector};

/// Deterministic generator (SplitMix64) so that failures reproduce.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }

    fn matrix(&mut self, m: usize, n: usize) -> DMatrix<f64> {
        DMatrix::from_fn(m, n, |_, _| self.uniform(-1.0, 1.0))
    }

    fn vector(&mut self, m: usize) -> DVector<f64> {
        DVector::from_fn(m, |_, _| self.uniform(-2.0, 2.0))
    }
}

fn objective(a: &DMatrix<f64>, b: &DVector<f64>, x: &DVector<f64>) -> f64 {
    0.5 * (a * x - b).norm_squared()
}

/// The optimum over x ≥ 0 by trying every support set S: least squares on the columns in S (SVD, so
/// rank-deficient subsets are fine), kept when nonnegative. The best such point is optimal because
/// the optimum is the least-squares solution on its own support.
fn brute_force(a: &DMatrix<f64>, b: &DVector<f64>) -> (DVector<f64>, f64) {
    let n = a.ncols();
    let mut best = (DVector::zeros(n), objective(a, b, &DVector::zeros(n)));
    for mask in 1..(1usize << n) {
        let cols: Vec<usize> = (0..n).filter(|i| mask & (1 << i) != 0).collect();
        let z = a
            .select_columns(&cols)
            .svd(true, true)
            .solve(b, 1e-12)
            .expect("SVD with U and V");
        if z.iter().any(|&v| v < -1e-12) {
            continue;
        }
        let mut x = DVector::zeros(n);
        for (k, &i) in cols.iter().enumerate() {
            x[i] = z[k].max(0.0);
        }
        let f = objective(a, b, &x);
        if f < best.1 {
            best = (x, f);
        }
    }
    best
}

/// KKT of NNLS: x ≥ 0, w = Aᵀ(b − Ax) ≤ 0 up to rounding, and wᵢ = 0 where xᵢ > 0.
fn assert_kkt(a: &DMatrix<f64>, b: &DVector<f64>, x: &DVector<f64>) {
    let w = a.transpose() * (b - a * x);
    let scale = 1e-10 * (1.0 + a.norm() * (b.norm() + a.norm() * x.norm()));
    for i in 0..x.len() {
        assert!(x[i] >= 0.0, "x = {x}");
        assert!(w[i] <= scale, "dual {i} = {} > 0", w[i]);
        if x[i] > 0.0 {
            assert!(w[i].abs() <= scale, "dual {i} = {} on the support", w[i]);
        }
    }
}

mod solve {
    use super::*;

    #[test]
    fn nnls_matches_brute_force_on_random_problems() {
        let mut rng = Rng(1);
        let mut zeros = 0;
        for case in 0..300 {
            let n = 1 + case % 6;
            let m = 1 + (case / 6) % 9;
            let a = rng.matrix(m, n);
            let b = rng.vector(m);
            let x = nnls(&a, &b).expect("finite input");
            let (x_best, f_best) = brute_force(&a, &b);
            let f = objective(&a, &b, &x);
            assert!(
                (f - f_best).abs() <= 1e-10 * (1.0 + f_best),
                "case {case} ({m}×{n}): {f} vs {f_best}"
            );
            assert_kkt(&a, &b, &x);
            if m >= n {
                // Full column rank (almost surely): the minimiser is unique.
                assert!((&x - &x_best).amax() < 1e-8, "case {case}: {x} vs {x_best}");
            }
            zeros += x.iter().filter(|&&v| v == 0.0).count();
        }
        assert!(zeros > 100, "the cases should exercise the bound x ≥ 0");
    }

    #[test]
    fn nnls_on_blends_of_correlated_columns() {
        // The handover case: columns are a base pose plus 30 % perturbations, the target a sparse
        // nonnegative blend plus noise.
        let mut rng = Rng(2);
        for _ in 0..50 {
            let (m, n) = (12, 6);
            let base = rng.vector(m);
            let a = DMatrix::from_fn(m, n, |i, _| base[i] + 0.3 * rng.uniform(-1.0, 1.0));
            let w = DVector::from_fn(n, |_, _| rng.uniform(-0.5, 1.0).max(0.0));
            let b = &a * &w + 0.01 * rng.vector(m);
            let x = nnls(&a, &b).expect("finite input");
            let (x_best, f_best) = brute_force(&a, &b);
            assert!((objective(&a, &b, &x) - f_best).abs() <= 1e-10 * (1.0 + f_best));
            assert!((&x - &x_best).amax() < 1e-7, "{x} vs {x_best}");
            assert_kkt(&a, &b, &x);
        }
    }

    #[test]
    fn nnls_rank_deficient_columns() {
        // Duplicated and zero columns: the minimiser is not unique, the optimum value is.
        let mut rng = Rng(3);
        for _ in 0..50 {
            let mut a = rng.matrix(6, 4);
            let c0 = a.column(0).clone_owned();
            a.set_column(2, &c0);
            a.set_column(3, &DVector::zeros(6));
            let b = rng.vector(6);
            let x = nnls(&a, &b).expect("finite input");
            let (_, f_best) = brute_force(&a, &b);
            assert!((objective(&a, &b, &x) - f_best).abs() <= 1e-10 * (1.0 + f_best));
            assert_kkt(&a, &b, &x);
            assert_eq!(x[3], 0.0, "a zero column never enters");
        }
    }

    #[test]
    fn nnls_trivial_answers() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.5, 1.0]);
        // Every column is anti-correlated with b: x = 0.
        let x = nnls(&a, &DVector::from_column_slice(&[-1.0, -1.0])).expect("ok");
        assert_eq!(x, DVector::zeros(2));
        let x = nnls(&a, &DVector::zeros(2)).expect("ok");
        assert_eq!(x, DVector::zeros(2));
        // b in the open cone of the columns: the unconstrained solution, exactly representable.
        let x = nnls(
            &DMatrix::identity(3, 3),
            &DVector::from_column_slice(&[1.0, 2.0, 3.0]),
        )
        .expect("ok");
        assert_eq!(x.as_slice(), &[1.0, 2.0, 3.0]);
        // Empty shapes.
        assert_eq!(
            nnls(&DMatrix::zeros(0, 3), &DVector::zeros(0))
                .expect("ok")
                .len(),
            3
        );
        assert_eq!(
            nnls(&DMatrix::zeros(3, 0), &DVector::zeros(3))
                .expect("ok")
                .len(),
            0
        );
    }

    #[test]
    fn nnls_gram_and_column_forms_agree_and_reuse_the_workspace() {
        let mut rng = Rng(4);
        let mut solver = Nnls::default();
        for &(m, n) in &[(8, 5), (3, 7), (8, 5), (1, 1), (20, 10)] {
            let a = rng.matrix(m, n);
            let b = rng.vector(m);
            let mut x1 = vec![0.0; n];
            solver.solve(&a, &b, &mut x1).expect("ok");
            let g = a.transpose() * &a;
            let c = a.transpose() * &b;
            let mut x2 = vec![0.0; n];
            let report = solver
                .solve_gram(g.as_slice(), c.as_slice(), &mut x2)
                .expect("ok");
            let columns: Vec<&[f64]> = (0..n).map(|j| &a.as_slice()[j * m..(j + 1) * m]).collect();
            let mut x3 = vec![0.0; n];
            solver
                .solve_columns(&columns, b.as_slice(), &mut x3)
                .expect("ok");
            assert_eq!(x1, x3, "same Gram computation, same bits");
            // Same algorithm; G and c differ from ours only by summation order.
            for (u, v) in x1.iter().zip(&x2) {
                assert!((u - v).abs() < 1e-9, "{x1:?} vs {x2:?}");
            }
            assert_eq!(report.positive, x2.iter().filter(|&&v| v > 0.0).count());
            assert!(report.iterations >= report.positive);
        }
    }

    #[test]
    fn nnls_bad_input_is_an_error() {
        let mut solver = Nnls::default();
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]);
        let b = DVector::from_column_slice(&[1.0, 1.0]);
        let e = solver.solve(&a, &DVector::zeros(3), &mut [0.0; 2]);
        assert!(matches!(
            e,
            Err(SolveError::DimensionMismatch { what: "b", .. })
        ));
        let e = solver.solve(&a, &b, &mut [0.0; 3]);
        assert!(matches!(
            e,
            Err(SolveError::DimensionMismatch { what: "x", .. })
        ));
        let mut bad = a.clone();
        bad[(1, 0)] = f64::NAN;
        let e = solver.solve(&bad, &b, &mut [0.0; 2]);
        assert!(matches!(
            e,
            Err(SolveError::NonFiniteInput {
                what: "A",
                index: 1
            })
        ));
        let e = solver.solve(
            &a,
            &DVector::from_column_slice(&[1.0, f64::INFINITY]),
            &mut [0.0; 2],
        );
        assert!(matches!(
            e,
            Err(SolveError::NonFiniteInput { what: "b", .. })
        ));
        let e = solver.solve_columns(&[&[1.0, 0.0], &[1.0]], &[1.0, 1.0], &mut [0.0; 2]);
        assert!(matches!(
            e,
            Err(SolveError::DimensionMismatch { what: "column", .. })
        ));
        let e = solver.solve_gram(&[1.0, 0.0, 0.0], &[1.0, 1.0], &mut [0.0; 2]);
        assert!(matches!(e, Err(SolveError::DimensionMismatch { .. })));
        // An indefinite "Gram" matrix is not a valid input but must not panic or loop.
        let mut x = [0.0; 2];
        let _ = solver.solve_gram(&[1.0, 2.0, 2.0, 1.0], &[1.0, 1.0], &mut x);
        assert!(x.iter().all(|v| v.is_finite() && *v >= 0.0));
    }
}
