//! Projected LM (`mmm::solve::BoundedLm`, the retargeting solver) reaches the true bounded
//! optimum: random box-constrained problems against slow reference solvers.
//!
//! - Linear least squares in a box (convex, one optimum): the reference enumerates every active
//!   set (each variable at its lower bound, upper bound or free: 3ⁿ systems) and keeps the best
//!   feasible KKT point; exact.
//! - Mildly nonlinear residuals (aᵢ·x + 0.3 sin(cᵢ·x) − bᵢ): the reference is projected gradient
//!   descent with backtracking, 4 000 iterations from 4 starts, keeping the lowest cost.
//!
//! Pass: at least 99 % of the problems end within 1e-6 relative cost of the reference (or below).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mmm::solve::{BoundedLm, Bounds, LeastSquares, LmOptions};
use nalgebra::{DMatrix, DVector};

/// xorshift64*: deterministic and dependency-free.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

struct Problem {
    a: DMatrix<f64>,
    b: DVector<f64>,
    c: DMatrix<f64>,
    nonlinear: f64,
}

impl LeastSquares for Problem {
    fn dims(&self) -> (usize, usize) {
        (self.a.nrows(), self.a.ncols())
    }
    fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
        let x = DVector::from_column_slice(x);
        let lin = &self.a * &x - &self.b;
        let arg = &self.c * &x;
        for i in 0..r.len() {
            r[i] = lin[i] + self.nonlinear * arg[i].sin();
        }
    }
    fn jacobian(&mut self, x: &[f64], j: &mut [f64]) {
        let xv = DVector::from_column_slice(x);
        let arg = &self.c * &xv;
        let (m, n) = self.dims();
        for i in 0..m {
            for k in 0..n {
                j[i * n + k] = self.a[(i, k)] + self.nonlinear * arg[i].cos() * self.c[(i, k)];
            }
        }
    }
}

fn random_problem(rng: &mut Rng, m: usize, n: usize, nonlinear: f64) -> (Problem, Bounds) {
    let a = DMatrix::from_fn(m, n, |_, _| rng.range(-1.0, 1.0));
    let c = DMatrix::from_fn(m, n, |_, _| rng.range(-1.0, 1.0));
    // Targets from a point partly outside the box, so that several bounds are active.
    let x_true = DVector::from_fn(n, |_, _| rng.range(-1.6, 1.6));
    let b = &a * &x_true + DVector::from_fn(m, |_, _| rng.range(-0.1, 0.1));
    let lo: Vec<f64> = (0..n).map(|_| rng.range(-1.0, -0.2)).collect();
    let hi: Vec<f64> = (0..n).map(|_| rng.range(0.2, 1.0)).collect();
    (Problem { a, b, c, nonlinear }, Bounds::new(lo, hi).unwrap())
}

fn cost(p: &mut Problem, x: &[f64]) -> f64 {
    let mut r = vec![0.0; p.dims().0];
    p.residuals(x, &mut r);
    0.5 * r.iter().map(|v| v * v).sum::<f64>()
}

/// Exact optimum of ½‖Ax − b‖² over the box by enumerating active sets.
fn enumerate_linear(p: &mut Problem, bounds: &Bounds) -> f64 {
    let n = p.dims().1;
    let mut best = f64::INFINITY;
    for code in 0..3usize.pow(n as u32) {
        let mut state = vec![0u8; n];
        let mut c = code;
        for s in state.iter_mut() {
            *s = (c % 3) as u8;
            c /= 3;
        }
        let mut x = vec![0.0; n];
        let free: Vec<usize> = (0..n).filter(|&i| state[i] == 2).collect();
        for i in 0..n {
            x[i] = match state[i] {
                0 => bounds.lo()[i],
                1 => bounds.hi()[i],
                _ => 0.0,
            };
        }
        if !free.is_empty() {
            let fixed = DVector::from_column_slice(&x);
            let rhs = &p.b - &p.a * &fixed;
            let af = p.a.select_columns(free.iter());
            let Some(sol) = (af.transpose() * &af)
                .cholesky()
                .map(|ch| ch.solve(&(af.transpose() * rhs)))
            else {
                continue;
            };
            for (k, &i) in free.iter().enumerate() {
                x[i] = sol[k];
            }
            if free
                .iter()
                .any(|&i| x[i] < bounds.lo()[i] || x[i] > bounds.hi()[i])
            {
                continue;
            }
        }
        best = best.min(cost(p, &x));
    }
    best
}

/// Projected gradient with backtracking, from several starts.
fn projected_gradient(p: &mut Problem, bounds: &Bounds, rng: &mut Rng) -> f64 {
    let (m, n) = p.dims();
    let mut best = f64::INFINITY;
    let mut j = vec![0.0; m * n];
    let mut r = vec![0.0; m];
    for _ in 0..4 {
        let mut x: Vec<f64> = (0..n)
            .map(|i| rng.range(bounds.lo()[i], bounds.hi()[i]))
            .collect();
        let mut step = 1.0;
        let mut fx = cost(p, &x);
        for _ in 0..4_000 {
            p.residuals(&x, &mut r);
            j.iter_mut().for_each(|v| *v = 0.0);
            p.jacobian(&x, &mut j);
            let g: Vec<f64> = (0..n)
                .map(|k| (0..m).map(|i| j[i * n + k] * r[i]).sum())
                .collect();
            step *= 2.0;
            loop {
                let mut y: Vec<f64> = x.iter().zip(&g).map(|(xi, gi)| xi - step * gi).collect();
                bounds.project(&mut y);
                let fy = cost(p, &y);
                let decrease: f64 = x
                    .iter()
                    .zip(&y)
                    .zip(&g)
                    .map(|((xi, yi), gi)| gi * (xi - yi))
                    .sum();
                if fy <= fx - 1e-4 * decrease || step < 1e-14 {
                    x = y;
                    fx = fy;
                    break;
                }
                step *= 0.5;
            }
        }
        best = best.min(fx);
    }
    best
}

fn run_family(nonlinear: f64, problems: usize, seed: u64) -> (usize, usize) {
    let mut rng = Rng(seed);
    let mut lm = BoundedLm::new(LmOptions::default()).unwrap();
    let mut ok = 0;
    for _ in 0..problems {
        let (m, n) = (12, 6);
        let (mut p, bounds) = random_problem(&mut rng, m, n, nonlinear);
        let mut x = vec![0.0; n];
        lm.solve(&mut p, &bounds, &mut x).unwrap();
        let lm_cost = cost(&mut p, &x);
        let reference = if nonlinear == 0.0 {
            enumerate_linear(&mut p, &bounds)
        } else {
            projected_gradient(&mut p, &bounds, &mut rng)
        };
        if lm_cost <= reference * (1.0 + 1e-6) + 1e-12 {
            ok += 1;
        }
    }
    (ok, problems)
}

#[test]
fn projected_lm_matches_active_set_enumeration_on_linear_box_problems() {
    let (ok, total) = run_family(0.0, 500, 0x9E37_79B9_7F4A_7C15);
    eprintln!("linear: {ok}/{total} within 1e-6 relative cost of the exact optimum");
    assert!(ok * 100 >= total * 99, "{ok}/{total}");
}

#[test]
fn projected_lm_matches_projected_gradient_on_nonlinear_box_problems() {
    let (ok, total) = run_family(0.3, 100, 0xD1B5_4A32_D192_ED03);
    eprintln!("nonlinear: {ok}/{total} within 1e-6 relative cost of the reference");
    assert!(ok * 100 >= total * 99, "{ok}/{total}");
}
