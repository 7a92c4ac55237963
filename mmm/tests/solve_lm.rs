//! Bounded Levenberg–Marquardt against problems with known constrained solutions.
//!
//! Tests live in `mod solve` so that `cargo test -p mmm solve` selects them.

use mmm::solve::{
    BoundedLm, Bounds, LeastSquares, LmOptions, Prior, Report, SolveError, Termination,
};
use nalgebra::{DMatrix, DVector};

/// Deterministic generator (SplitMix64) so that failures reproduce.
struct Rng(u64);

impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// r = (1 − x₀, 10 (x₁ − x₀²)).
struct Rosenbrock;

impl LeastSquares for Rosenbrock {
    fn dims(&self) -> (usize, usize) {
        (2, 2)
    }
    fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
        r[0] = 1.0 - x[0];
        r[1] = 10.0 * (x[1] - x[0] * x[0]);
    }
    fn jacobian(&mut self, x: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&[-1.0, 0.0, -20.0 * x[0], 10.0]);
    }
}

/// r = A x − b, A row-major m × n.
struct Linear {
    m: usize,
    n: usize,
    a: Vec<f64>,
    b: Vec<f64>,
}

impl Linear {
    fn random(rng: &mut Rng, m: usize, n: usize) -> Self {
        let a = (0..m * n).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let b = (0..m).map(|_| rng.uniform(-3.0, 3.0)).collect();
        Self { m, n, a, b }
    }

    fn matrix(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(self.m, self.n, &self.a)
    }

    fn cost(&self, x: &[f64]) -> f64 {
        let r = self.matrix() * DVector::from_column_slice(x) - DVector::from_column_slice(&self.b);
        0.5 * r.norm_squared()
    }
}

impl LeastSquares for Linear {
    fn dims(&self) -> (usize, usize) {
        (self.m, self.n)
    }
    fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
        for (i, ri) in r.iter_mut().enumerate() {
            let row = &self.a[i * self.n..(i + 1) * self.n];
            *ri = row.iter().zip(x).map(|(a, v)| a * v).sum::<f64>() - self.b[i];
        }
    }
    fn jacobian(&mut self, _x: &[f64], j: &mut [f64]) {
        j.copy_from_slice(&self.a);
    }
}

/// Planar chain of `n` unit-total-length links; residuals are every joint tip minus its target
/// (2n × n). Caches the tip positions from `residuals` for `jacobian`, as the trait allows.
struct Chain {
    targets: Vec<[f64; 2]>,
    tips: Vec<[f64; 2]>,
}

impl Chain {
    fn new(targets: Vec<[f64; 2]>) -> Self {
        let n = targets.len();
        Self {
            targets,
            tips: vec![[0.0; 2]; n],
        }
    }

    fn forward(q: &[f64], tips: &mut [[f64; 2]]) {
        let l = 1.0 / q.len() as f64;
        let (mut phi, mut p) = (0.0, [0.0, 0.0]);
        for (qi, tip) in q.iter().zip(tips.iter_mut()) {
            phi += qi;
            p = [p[0] + l * phi.cos(), p[1] + l * phi.sin()];
            *tip = p;
        }
    }

    fn with_pose(q: &[f64]) -> Self {
        let mut tips = vec![[0.0; 2]; q.len()];
        Self::forward(q, &mut tips);
        Self::new(tips)
    }
}

impl LeastSquares for Chain {
    fn dims(&self) -> (usize, usize) {
        (2 * self.targets.len(), self.targets.len())
    }
    fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
        Self::forward(x, &mut self.tips);
        for (k, (tip, t)) in self.tips.iter().zip(&self.targets).enumerate() {
            r[2 * k] = tip[0] - t[0];
            r[2 * k + 1] = tip[1] - t[1];
        }
    }
    fn jacobian(&mut self, x: &[f64], j: &mut [f64]) {
        let n = x.len();
        for k in 0..n {
            for jj in 0..=k {
                let base = if jj == 0 {
                    [0.0, 0.0]
                } else {
                    self.tips[jj - 1]
                };
                j[2 * k * n + jj] = -(self.tips[k][1] - base[1]);
                j[(2 * k + 1) * n + jj] = self.tips[k][0] - base[0];
            }
        }
    }
}

/// Gradient Jᵀr (+ prior) by evaluating the problem at x.
fn gradient<P: LeastSquares>(p: &mut P, x: &[f64], prior: Option<&Prior<'_>>) -> Vec<f64> {
    let (m, n) = p.dims();
    let (mut r, mut j) = (vec![0.0; m], vec![0.0; m * n]);
    p.residuals_and_jacobian(x, &mut r, &mut j);
    let mut g: Vec<f64> = (0..n)
        .map(|c| (0..m).map(|k| j[k * n + c] * r[k]).sum())
        .collect();
    if let Some(pr) = prior {
        for (i, gi) in g.iter_mut().enumerate() {
            let w = match pr.weights {
                mmm::solve::PriorWeights::Uniform(w) => w,
                mmm::solve::PriorWeights::PerParameter(w) => w[i],
            };
            *gi += w * (x[i] - pr.center[i]);
        }
    }
    g
}

/// ‖x − P(x − g)‖∞ computed independently of the solver.
fn kkt_residual(x: &[f64], g: &[f64], bounds: &Bounds) -> f64 {
    (0..x.len())
        .map(|i| (x[i] - (x[i] - g[i]).clamp(bounds.lo()[i], bounds.hi()[i])).abs())
        .fold(0.0, f64::max)
}

fn in_box(x: &[f64], bounds: &Bounds) -> bool {
    (0..x.len()).all(|i| bounds.lo()[i] <= x[i] && x[i] <= bounds.hi()[i])
}

/// Exact bounded linear least squares by trying every active set: each variable at its lower bound,
/// its upper bound or free (3ⁿ cases); the best feasible stationary point is the optimum because the
/// problem is strictly convex.
fn enumerate_active_sets(p: &Linear, bounds: &Bounds) -> (Vec<f64>, f64) {
    let n = p.n;
    let a = p.matrix();
    let b = DVector::from_column_slice(&p.b);
    let mut best = (vec![], f64::INFINITY);
    for code in 0..3usize.pow(n as u32) {
        let mut x = vec![0.0; n];
        let mut free = vec![];
        let mut c = code;
        for (i, xi) in x.iter_mut().enumerate() {
            match c % 3 {
                0 => *xi = bounds.lo()[i],
                1 => *xi = bounds.hi()[i],
                _ => free.push(i),
            }
            c /= 3;
        }
        let fixed = &a * DVector::from_column_slice(&x);
        let af = a.select_columns(&free);
        let rhs = &b - fixed;
        let z = (af.transpose() * &af)
            .cholesky()
            .expect("full column rank")
            .solve(&(af.transpose() * rhs));
        for (k, &i) in free.iter().enumerate() {
            x[i] = z[k];
        }
        if in_box(&x, bounds) {
            let cost = p.cost(&x);
            if cost < best.1 {
                best = (x, cost);
            }
        }
    }
    best
}

fn solve(p: &mut impl LeastSquares, bounds: &Bounds, x: &mut [f64]) -> Report {
    BoundedLm::default()
        .solve(p, bounds, x)
        .expect("valid problem")
}

/// Options that stop only on the projected-gradient (KKT) test, to check that it is reachable.
fn kkt_only() -> BoundedLm {
    BoundedLm::new(LmOptions {
        gtol: 1e-9,
        ftol: 0.0,
        xtol: 0.0,
        max_iterations: 500,
        ..LmOptions::default()
    })
    .expect("valid options")
}

mod solve {
    use super::*;

    #[test]
    fn rosenbrock_unbounded_reaches_the_minimum() {
        let mut x = [-1.2, 1.0];
        let report = solve(&mut Rosenbrock, &Bounds::unbounded(2), &mut x);
        assert!(report.termination.converged(), "{report:?}");
        assert!(
            (x[0] - 1.0).abs() < 1e-9 && (x[1] - 1.0).abs() < 1e-9,
            "{x:?}"
        );
        assert!(report.cost < 1e-18, "{report:?}");
        assert_eq!(report.active_bounds, 0);
    }

    #[test]
    fn rosenbrock_bounded_ends_on_the_bound() {
        let bounds = Bounds::new(vec![-2.0, -2.0], vec![0.5, 2.0]).expect("bounds");
        let mut x = [-1.2, 1.0];
        let report = solve(&mut Rosenbrock, &bounds, &mut x);
        assert!(report.termination.converged(), "{report:?}");
        assert_eq!(x[0], 0.5, "exactly on the bound");
        assert!((x[1] - 0.25).abs() < 1e-9, "{x:?}");
        assert!((report.cost - 0.125).abs() < 1e-12);
        assert_eq!(report.active_bounds, 1);
        let g = gradient(&mut Rosenbrock, &x, None);
        assert!(kkt_residual(&x, &g, &bounds) < 1e-6, "{g:?}");
        assert!(
            g[0] < 0.0,
            "the gradient pushes x₀ outward through its upper bound"
        );
        let report = kkt_only()
            .solve(&mut Rosenbrock, &bounds, &mut x)
            .expect("solves");
        assert_eq!(
            report.termination,
            Termination::ProjectedGradient,
            "{report:?}"
        );
        let g = gradient(&mut Rosenbrock, &x, None);
        assert!(kkt_residual(&x, &g, &bounds) <= 1e-9, "{g:?}");
    }

    #[test]
    fn linear_bounded_matches_active_set_enumeration() {
        let mut rng = Rng(7);
        let mut total_active = 0;
        for case in 0..30 {
            let (m, n) = (8, 5);
            let mut p = Linear::random(&mut rng, m, n);
            let lo: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 0.0)).collect();
            let hi: Vec<f64> = lo.iter().map(|l| l + rng.uniform(0.2, 1.5)).collect();
            let bounds = Bounds::new(lo, hi).expect("bounds");
            let (x_best, cost_best) = enumerate_active_sets(&p, &bounds);
            let mut x = vec![0.0; n];
            let report = solve(&mut p, &bounds, &mut x);
            assert!(report.termination.converged(), "case {case}: {report:?}");
            assert!(in_box(&x, &bounds));
            assert!(
                (report.cost - cost_best).abs() <= 1e-10 * (1.0 + cost_best),
                "case {case}: {} vs {cost_best}",
                report.cost
            );
            for i in 0..n {
                assert!(
                    (x[i] - x_best[i]).abs() < 1e-7,
                    "case {case}: {x:?} vs {x_best:?}"
                );
            }
            total_active += report.active_bounds;
        }
        assert!(total_active > 30, "the cases should exercise active bounds");
    }

    #[test]
    fn locked_parameter_stays_exactly_put() {
        let mut bounds = Bounds::unbounded(2);
        bounds.lock(1, 0.5).expect("in range");
        let mut x = [-1.2, 3.0];
        let report = solve(&mut Rosenbrock, &bounds, &mut x);
        assert_eq!(x[1], 0.5);
        assert_eq!(report.locked, 1);
        assert_eq!(report.active_bounds, 0);
        assert!(report.termination.converged(), "{report:?}");
        let g = gradient(&mut Rosenbrock, &x, None);
        assert!(g[0].abs() < 1e-6, "free parameter at its minimum: {g:?}");
        let report = kkt_only()
            .solve(&mut Rosenbrock, &bounds, &mut x)
            .expect("solves");
        assert_eq!(
            report.termination,
            Termination::ProjectedGradient,
            "{report:?}"
        );
        assert_eq!(x[1], 0.5);
    }

    /// Unconstrained minimum near (10, −10, 105), far outside [−1, 1]³.
    struct FarAway;

    impl LeastSquares for FarAway {
        fn dims(&self) -> (usize, usize) {
            (4, 3)
        }
        fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
            r[0] = x[0] - 10.0;
            r[1] = x[1] + 10.0;
            r[2] = x[2] - 5.0 + x[0] * x[1];
            r[3] = 0.3 * (x[0] * x[2]).sin();
        }
        fn jacobian(&mut self, x: &[f64], j: &mut [f64]) {
            let c = 0.3 * (x[0] * x[2]).cos();
            j.copy_from_slice(&[
                1.0,
                0.0,
                0.0,
                0.0,
                1.0,
                0.0,
                x[1],
                x[0],
                1.0,
                c * x[2],
                0.0,
                c * x[0],
            ]);
        }
    }

    #[test]
    fn far_outside_minimum_ends_on_the_box_at_a_kkt_point() {
        let bounds = Bounds::new(vec![-1.0; 3], vec![1.0; 3]).expect("bounds");
        let mut x = [0.0, 0.0, 0.0];
        let report = solve(&mut FarAway, &bounds, &mut x);
        assert!(report.termination.converged(), "{report:?}");
        assert!(in_box(&x, &bounds));
        assert!(report.active_bounds >= 2, "{x:?} {report:?}");
        let g = gradient(&mut FarAway, &x, None);
        assert!(kkt_residual(&x, &g, &bounds) < 1e-6, "{x:?} {g:?}");
        let mut y = [0.0, 0.0, 0.0];
        let tight = kkt_only()
            .solve(&mut FarAway, &bounds, &mut y)
            .expect("solves");
        assert_eq!(
            tight.termination,
            Termination::ProjectedGradient,
            "{tight:?}"
        );
        let g = gradient(&mut FarAway, &y, None);
        assert!(kkt_residual(&y, &g, &bounds) <= 1e-9, "{y:?} {g:?}");
        // Nothing on a grid over the box is better.
        let mut r = [0.0; 4];
        for i in 0..=20 {
            for j in 0..=20 {
                for k in 0..=20 {
                    let y = [
                        -1.0 + 0.1 * i as f64,
                        -1.0 + 0.1 * j as f64,
                        -1.0 + 0.1 * k as f64,
                    ];
                    FarAway.residuals(&y, &mut r);
                    let c = 0.5 * r.iter().map(|v| v * v).sum::<f64>();
                    assert!(
                        report.cost <= c + 1e-12,
                        "{y:?} is better: {c} < {}",
                        report.cost
                    );
                }
            }
        }
    }

    #[test]
    fn warm_start_converges_in_few_iterations() {
        let n = 12;
        let bounds = Bounds::new(vec![-0.4; n], vec![0.4; n]).expect("bounds");
        let pose =
            |t: f64| -> Vec<f64> { (0..n).map(|i| 0.5 * (0.3 * i as f64 + t).sin()).collect() };
        let mut lm = BoundedLm::default();
        let mut x = vec![0.0; n];
        let cold = lm
            .solve(&mut Chain::with_pose(&pose(0.0)), &bounds, &mut x)
            .expect("solves");
        assert!(cold.termination.converged(), "{cold:?}");
        let mut worst_warm = 0;
        for frame in 1..=10 {
            let mut chain = Chain::with_pose(&pose(0.01 * frame as f64));
            let warm = lm.solve(&mut chain, &bounds, &mut x).expect("solves");
            assert!(warm.termination.converged(), "{warm:?}");
            let mut from_zero = vec![0.0; n];
            let reference = lm
                .solve(&mut chain, &bounds, &mut from_zero)
                .expect("solves");
            assert!(warm.cost <= reference.cost * (1.0 + 1e-9) + 1e-15);
            assert!(
                2 * warm.iterations <= reference.iterations,
                "frame {frame}: warm {} vs cold {}",
                warm.iterations,
                reference.iterations
            );
            worst_warm = worst_warm.max(warm.iterations);
        }
        // The tail converges linearly (Gauss–Newton on nonzero residuals), so "few" is a handful
        // against the cold start's fifteen-odd.
        assert!(
            worst_warm <= 8,
            "warm starts took up to {worst_warm} iterations"
        );
        assert!(worst_warm < cold.iterations, "cold {}", cold.iterations);
    }

    /// r = (x₀ − 1, x₁ − 2), undefined (NaN) where x₀ > `edge`, Jacobian NaN where x₀ > `jac_edge`.
    struct Holey {
        edge: f64,
        jac_edge: f64,
    }

    impl LeastSquares for Holey {
        fn dims(&self) -> (usize, usize) {
            (2, 2)
        }
        fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
            let nan = if x[0] > self.edge { f64::NAN } else { 0.0 };
            r[0] = x[0] - 1.0 + nan;
            r[1] = x[1] - 2.0;
        }
        fn jacobian(&mut self, x: &[f64], j: &mut [f64]) {
            let v = if x[0] > self.jac_edge { f64::NAN } else { 1.0 };
            j.copy_from_slice(&[v, 0.0, 0.0, 1.0]);
        }
    }

    #[test]
    fn nan_at_the_start_is_an_error() {
        let mut p = Holey {
            edge: -1.0,
            jac_edge: 10.0,
        };
        let err = BoundedLm::default()
            .solve(&mut p, &Bounds::unbounded(2), &mut [0.0, 0.0])
            .expect_err("NaN residual at the start");
        assert!(
            matches!(err, SolveError::NonFiniteResiduals { index: 0, .. }),
            "{err}"
        );
        let mut p = Holey {
            edge: 10.0,
            jac_edge: -1.0,
        };
        let err = BoundedLm::default()
            .solve(&mut p, &Bounds::unbounded(2), &mut [0.0, 0.0])
            .expect_err("NaN Jacobian at the start");
        assert!(
            matches!(err, SolveError::NonFiniteJacobian { row: 0, col: 0, .. }),
            "{err}"
        );
    }

    #[test]
    fn nan_region_is_rejected_without_panicking() {
        let mut p = Holey {
            edge: 0.5,
            jac_edge: 10.0,
        };
        let mut x = [0.0, 0.0];
        let report = BoundedLm::default()
            .solve(&mut p, &Bounds::unbounded(2), &mut x)
            .expect("finite start");
        // The solver cannot see the edge coming; it ends just inside it, having reduced the cost.
        assert!(x[0] <= 0.5 && x[0] > 0.49, "{x:?}");
        assert!(report.cost.is_finite() && report.cost < 0.5 * report.initial_cost);
        assert_eq!(
            report.termination,
            Termination::NonFiniteResiduals,
            "{report:?}"
        );
        assert!(!report.termination.converged());
    }

    #[test]
    fn nan_jacobian_later_stops_with_a_reason() {
        let mut p = Holey {
            edge: 10.0,
            jac_edge: 0.3,
        };
        let mut x = [0.0, 0.0];
        let report = BoundedLm::default()
            .solve(&mut p, &Bounds::unbounded(2), &mut x)
            .expect("finite start");
        assert_eq!(report.termination, Termination::NonFiniteJacobian);
        assert!(!report.termination.converged());
        assert_eq!(
            report.projected_gradient,
            f64::INFINITY,
            "unknown, not small"
        );
        assert!(x.iter().all(|v| v.is_finite()) && report.cost < report.initial_cost);
    }

    /// Claims absurd dimensions.
    struct Huge;

    impl LeastSquares for Huge {
        fn dims(&self) -> (usize, usize) {
            (usize::MAX / 2, 2)
        }
        fn residuals(&mut self, _x: &[f64], _r: &mut [f64]) {}
        fn jacobian(&mut self, _x: &[f64], _j: &mut [f64]) {}
    }

    #[test]
    fn bad_inputs_are_errors_not_panics() {
        let mut lm = BoundedLm::default();
        let two = Bounds::unbounded(2);
        let dim = |e: SolveError| matches!(e, SolveError::DimensionMismatch { .. });
        assert!(dim(lm
            .solve(&mut Rosenbrock, &two, &mut [0.0; 3])
            .expect_err("x")));
        assert!(dim(lm
            .solve(&mut Rosenbrock, &Bounds::unbounded(3), &mut [0.0; 2])
            .expect_err("b")));
        let c3 = [0.0; 3];
        let prior = Prior::uniform(&c3, 1.0);
        let e = lm.solve_with_prior(&mut Rosenbrock, &two, &prior, &mut [0.0; 2]);
        assert!(dim(e.expect_err("prior center")));
        let (c2, w1) = ([0.0; 2], [1.0]);
        let prior = Prior::per_parameter(&c2, &w1);
        let e = lm.solve_with_prior(&mut Rosenbrock, &two, &prior, &mut [0.0; 2]);
        assert!(dim(e.expect_err("prior weights")));
        let prior = Prior::uniform(&c2, f64::NAN);
        let e = lm.solve_with_prior(&mut Rosenbrock, &two, &prior, &mut [0.0; 2]);
        assert!(matches!(e, Err(SolveError::InvalidPrior { .. })));
        let prior = Prior::uniform(&c2, -1.0);
        let e = lm.solve_with_prior(&mut Rosenbrock, &two, &prior, &mut [0.0; 2]);
        assert!(matches!(e, Err(SolveError::InvalidPrior { .. })));
        let e = lm.solve(&mut Rosenbrock, &two, &mut [f64::NAN, 0.0]);
        assert!(matches!(
            e,
            Err(SolveError::NonFiniteStart { index: 0, .. })
        ));
        let e = lm.solve(&mut Huge, &two, &mut [0.0; 2]);
        assert!(matches!(e, Err(SolveError::TooLarge { .. })), "{e:?}");
        // The solver is still usable afterwards.
        assert!(lm.solve(&mut Rosenbrock, &two, &mut [0.0; 2]).is_ok());
    }

    #[test]
    fn invalid_bounds_and_options_are_rejected() {
        let bad = |lo: f64, hi: f64| Bounds::new(vec![lo], vec![hi]).is_err();
        assert!(bad(1.0, 0.0));
        assert!(bad(f64::NAN, 1.0));
        assert!(bad(0.0, f64::NAN));
        assert!(bad(f64::INFINITY, f64::INFINITY));
        assert!(bad(f64::NEG_INFINITY, f64::NEG_INFINITY));
        assert!(!bad(f64::NEG_INFINITY, f64::INFINITY));
        assert!(Bounds::new(vec![0.0], vec![]).is_err());
        let mut b = Bounds::unbounded(1);
        assert!(b.set(1, 0.0, 1.0).is_err());
        assert!(b.set(0, 2.0, 1.0).is_err());
        for options in [
            LmOptions {
                gtol: -1.0,
                ..LmOptions::default()
            },
            LmOptions {
                xtol: f64::NAN,
                ..LmOptions::default()
            },
            LmOptions {
                initial_damping: 0.0,
                ..LmOptions::default()
            },
        ] {
            assert!(matches!(
                BoundedLm::new(options),
                Err(SolveError::InvalidOption { .. })
            ));
        }
    }

    #[test]
    fn prior_matches_the_closed_form() {
        let mut rng = Rng(11);
        let mut p = Linear::random(&mut rng, 6, 4);
        let center = [0.3, -0.2, 0.1, 0.7];
        let weights = [0.5, 2.0, 0.0, 1.0];
        let a = p.matrix();
        let w = DMatrix::from_diagonal(&DVector::from_column_slice(&weights));
        let lhs = a.transpose() * &a + &w;
        let rhs = a.transpose() * DVector::from_column_slice(&p.b)
            + &w * DVector::from_column_slice(&center);
        let exact = lhs.cholesky().expect("SPD").solve(&rhs);
        let prior = Prior::per_parameter(&center, &weights);
        let mut x = [0.0; 4];
        let report = BoundedLm::default()
            .solve_with_prior(&mut p, &Bounds::unbounded(4), &prior, &mut x)
            .expect("solves");
        for i in 0..4 {
            assert!((x[i] - exact[i]).abs() < 1e-9, "{x:?} vs {exact}");
        }
        let prior_cost: f64 = (0..4)
            .map(|i| 0.5 * weights[i] * (x[i] - center[i]).powi(2))
            .sum();
        assert!((report.cost - report.residual_cost - prior_cost).abs() < 1e-12);
    }

    #[test]
    fn prior_makes_unobserved_parameters_well_defined() {
        // Residuals ignore x₁ entirely: without a prior it stays where it started, with one it goes
        // to the prior's centre.
        let mut p = Linear {
            m: 1,
            n: 2,
            a: vec![1.0, 0.0],
            b: vec![2.0],
        };
        let mut x = [0.0, 5.0];
        let report = solve(&mut p, &Bounds::unbounded(2), &mut x);
        assert!(report.termination.converged() && x[1] == 5.0, "{x:?}");
        let center = [0.0, -1.0];
        let mut lm = BoundedLm::default();
        lm.solve_with_prior(
            &mut p,
            &Bounds::unbounded(2),
            &Prior::uniform(&center, 1e-3),
            &mut x,
        )
        .expect("solves");
        assert!(
            (x[1] + 1.0).abs() < 1e-8 && (x[0] - 2.0 / 1.001).abs() < 1e-9,
            "{x:?}"
        );
        let g = gradient(&mut p, &x, Some(&Prior::uniform(&center, 1e-3)));
        assert!(g.iter().all(|v| v.abs() < 1e-10), "{g:?}");
    }

    #[test]
    fn clamping_after_an_unbounded_solve_is_worse() {
        // Strongly coupled columns: the unconstrained optimum violates a bound, and clamping it
        // leaves the other parameter where it only made sense with the violation.
        let mut p = Linear {
            m: 3,
            n: 2,
            a: vec![1.0, 0.9, 0.9, 1.0, 0.2, -0.1],
            b: vec![2.0, 0.5, 1.0],
        };
        let bounds = Bounds::new(vec![-0.5, -0.5], vec![1.0, 1.0]).expect("bounds");
        let mut clamped = [0.0; 2];
        solve(&mut p, &Bounds::unbounded(2), &mut clamped);
        let unconstrained = clamped;
        bounds.project(&mut clamped);
        assert_ne!(clamped, unconstrained, "the test needs a violated bound");
        let mut x = [0.0; 2];
        let report = solve(&mut p, &bounds, &mut x);
        let clamped_cost = p.cost(&clamped);
        assert!(
            report.cost < 0.9 * clamped_cost,
            "bounded {} vs clamped {clamped_cost}",
            report.cost
        );
        let (_, best) = enumerate_active_sets(&p, &bounds);
        assert!((report.cost - best).abs() < 1e-12);
    }

    #[test]
    fn identity_damping_finds_the_same_solutions() {
        let options = LmOptions {
            marquardt_scaling: false,
            max_iterations: 500,
            ..LmOptions::default()
        };
        let mut lm = BoundedLm::new(options).expect("options");
        let bounds = Bounds::new(vec![-2.0, -2.0], vec![0.5, 2.0]).expect("bounds");
        let mut x = [-1.2, 1.0];
        let report = lm.solve(&mut Rosenbrock, &bounds, &mut x).expect("solves");
        assert!(report.termination.converged(), "{report:?}");
        assert!(x[0] == 0.5 && (x[1] - 0.25).abs() < 1e-7, "{x:?}");
        let mut rng = Rng(3);
        let mut p = Linear::random(&mut rng, 7, 4);
        let bounds = Bounds::new(vec![-0.3; 4], vec![0.3; 4]).expect("bounds");
        let (_, best) = enumerate_active_sets(&p, &bounds);
        let mut x = [0.0; 4];
        let report = lm.solve(&mut p, &bounds, &mut x).expect("solves");
        assert!(
            (report.cost - best).abs() < 1e-10,
            "{} vs {best}",
            report.cost
        );
    }

    #[test]
    fn one_sided_bounds() {
        // Minimum (1, 1); x₀ ≥ 1.5 with no upper limit, x₁ ≤ 0 with no lower limit.
        let bounds =
            Bounds::new(vec![1.5, f64::NEG_INFINITY], vec![f64::INFINITY, 0.0]).expect("b");
        let mut x = [3.0, -1.0];
        let report = solve(&mut Rosenbrock, &bounds, &mut x);
        assert!(report.termination.converged(), "{report:?}");
        assert!(in_box(&x, &bounds));
        let g = gradient(&mut Rosenbrock, &x, None);
        assert!(kkt_residual(&x, &g, &bounds) < 1e-8, "{x:?} {g:?}");
        assert_eq!(x, [1.5, 0.0], "both bounds active");
    }

    #[test]
    fn start_outside_the_box_is_projected() {
        let bounds = Bounds::new(vec![-2.0, -2.0], vec![0.5, 2.0]).expect("bounds");
        let mut x = [40.0, -40.0];
        let report = solve(&mut Rosenbrock, &bounds, &mut x);
        assert!(report.termination.converged(), "{report:?}");
        assert!(x[0] == 0.5 && (x[1] - 0.25).abs() < 1e-9, "{x:?}");
    }

    #[test]
    fn degenerate_sizes() {
        let mut none = Linear {
            m: 0,
            n: 0,
            a: vec![],
            b: vec![],
        };
        let report = solve(&mut none, &Bounds::unbounded(0), &mut []);
        assert_eq!(report.termination, Termination::ProjectedGradient);
        let mut all_locked = Bounds::unbounded(2);
        all_locked.lock(0, 0.2).expect("in range");
        all_locked.lock(1, -0.3).expect("in range");
        let mut x = [9.0, 9.0];
        let report = solve(&mut Rosenbrock, &all_locked, &mut x);
        assert_eq!((x, report.iterations, report.locked), ([0.2, -0.3], 0, 2));
        // No residuals, only a prior.
        let mut empty = Linear {
            m: 0,
            n: 2,
            a: vec![],
            b: vec![],
        };
        let center = [1.0, 2.0];
        let mut x = [0.0, 0.0];
        BoundedLm::default()
            .solve_with_prior(
                &mut empty,
                &Bounds::unbounded(2),
                &Prior::uniform(&center, 1.0),
                &mut x,
            )
            .expect("solves");
        assert!(
            (x[0] - 1.0).abs() < 1e-9 && (x[1] - 2.0).abs() < 1e-9,
            "{x:?}"
        );
    }

    #[test]
    fn iteration_cap_is_reported() {
        let options = LmOptions {
            max_iterations: 2,
            ..LmOptions::default()
        };
        let mut x = [-1.2, 1.0];
        let report = BoundedLm::new(options)
            .expect("options")
            .solve(&mut Rosenbrock, &Bounds::unbounded(2), &mut x)
            .expect("solves");
        assert_eq!(report.termination, Termination::MaxIterations);
        assert_eq!(report.iterations, 2);
    }

    #[test]
    fn one_solver_serves_problems_of_different_sizes() {
        let mut lm = BoundedLm::default();
        let mut rng = Rng(5);
        for &(m, n) in &[(3, 2), (9, 6), (3, 2), (1, 1)] {
            let mut p = Linear::random(&mut rng, m, n);
            let bounds = Bounds::new(vec![-0.5; n], vec![0.5; n]).expect("bounds");
            let mut x = vec![0.0; n];
            let report = lm.solve(&mut p, &bounds, &mut x).expect("solves");
            let (_, best) = enumerate_active_sets(&p, &bounds);
            assert!((report.cost - best).abs() < 1e-10, "{m}×{n}");
        }
    }

    /// Records the calls, asserting the documented evaluation contract.
    struct Recorder {
        last_residual_x: Vec<f64>,
        combined_calls: usize,
        jacobian_calls: usize,
    }

    impl LeastSquares for Recorder {
        fn dims(&self) -> (usize, usize) {
            Rosenbrock.dims()
        }
        fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
            self.last_residual_x = x.to_vec();
            Rosenbrock.residuals(x, r);
        }
        fn jacobian(&mut self, x: &[f64], j: &mut [f64]) {
            assert_eq!(
                x,
                &self.last_residual_x[..],
                "Jacobian requested away from the last residuals"
            );
            assert!(j.iter().all(|&v| v == 0.0), "J is zeroed before the call");
            self.jacobian_calls += 1;
            Rosenbrock.jacobian(x, j);
        }
        fn residuals_and_jacobian(&mut self, x: &[f64], r: &mut [f64], j: &mut [f64]) {
            self.combined_calls += 1;
            self.last_residual_x = x.to_vec();
            Rosenbrock.residuals(x, r);
            Rosenbrock.jacobian(x, j);
        }
    }

    #[test]
    fn jacobian_is_requested_only_at_the_last_residual_point() {
        let mut p = Recorder {
            last_residual_x: vec![],
            combined_calls: 0,
            jacobian_calls: 0,
        };
        let bounds = Bounds::new(vec![-2.0, -2.0], vec![0.5, 2.0]).expect("bounds");
        let mut x = [-1.2, 1.0];
        let report = BoundedLm::default()
            .solve(&mut p, &bounds, &mut x)
            .expect("solves");
        assert_eq!(p.combined_calls, 1);
        assert_eq!(p.jacobian_calls + 1, report.jacobian_evaluations);
        assert_eq!(report.jacobian_evaluations, report.accepted_steps + 1);
    }

    #[test]
    fn chain_with_active_limits_satisfies_kkt() {
        let n = 20;
        let bounds = Bounds::new(vec![-0.3; n], vec![0.3; n]).expect("bounds");
        // The target pose bends twice as far as the limits allow.
        let target: Vec<f64> = (0..n).map(|i| 0.6 * (0.5 * i as f64).cos()).collect();
        let mut chain = Chain::with_pose(&target);
        let mut x = vec![0.0; n];
        let report = solve(&mut chain, &bounds, &mut x);
        assert!(report.termination.converged(), "{report:?}");
        assert!(report.active_bounds > 0 && in_box(&x, &bounds));
        let g = gradient(&mut chain, &x, None);
        assert!(kkt_residual(&x, &g, &bounds) < 1e-5, "{report:?}");
        let tight = kkt_only()
            .solve(&mut chain, &bounds, &mut x)
            .expect("solves");
        assert_eq!(
            tight.termination,
            Termination::ProjectedGradient,
            "{tight:?}"
        );
        assert!((tight.cost - report.cost).abs() <= 1e-10 * report.cost);
    }
}
