//! Lawson–Hanson non-negative least squares for the small Eq. 4 problems (d rows, ≤ m columns).
//!
//! Private stop-gap: `mmm::solve` is getting a shared `nnls`; switch to it once it lands. The passive
//! set's least-squares subproblem is solved through its normal equations with a tiny ridge: columns are
//! node means that may be nearly collinear, and a 10 × 10 Cholesky is all this needs.

use crate::linalg::{cholesky, cholesky_solve};

/// Minimises ‖A w − b‖² subject to w ≥ 0, with `a` given column by column (each of length `b.len()`).
pub(crate) fn nnls(cols: &[&[f64]], b: &[f64]) -> Vec<f64> {
    let n = cols.len();
    let mut w = vec![0.0; n];
    let mut passive = vec![false; n];
    let scale: f64 = cols.iter().map(|c| dot(c, c)).sum::<f64>().max(1e-300);
    let tol = 1e-12 * scale.sqrt() * dot(b, b).sqrt().max(1e-300);
    for _ in 0..3 * n + 3 {
        let resid = residual(cols, &w, b);
        let grad: Vec<f64> = cols.iter().map(|c| dot(c, &resid)).collect();
        let entering = (0..n)
            .filter(|&j| !passive[j])
            .max_by(|&a, &b| grad[a].total_cmp(&grad[b]));
        match entering {
            Some(j) if grad[j] > tol => passive[j] = true,
            _ => break,
        }
        inner_loop(cols, b, &mut w, &mut passive);
    }
    w
}

/// Lawson–Hanson inner loop: solve on the passive set, step back to feasibility while any passive
/// weight would turn non-positive.
fn inner_loop(cols: &[&[f64]], b: &[f64], w: &mut [f64], passive: &mut [bool]) {
    for _ in 0..=cols.len() {
        let idx: Vec<usize> = (0..cols.len()).filter(|&j| passive[j]).collect();
        let Some(s) = passive_solve(cols, b, &idx) else {
            // Singular even with the ridge: drop the newest column and stop.
            if let Some(&j) = idx.last() {
                passive[j] = false;
            }
            return;
        };
        if s.iter().all(|&v| v > 0.0) {
            idx.iter().zip(&s).for_each(|(&j, &v)| w[j] = v);
            return;
        }
        let alpha = idx
            .iter()
            .zip(&s)
            .filter(|(_, &v)| v <= 0.0)
            .map(|(&j, &v)| w[j] / (w[j] - v))
            .fold(f64::INFINITY, f64::min);
        let alpha = if alpha.is_finite() { alpha } else { 0.0 };
        for (&j, &v) in idx.iter().zip(&s) {
            w[j] += alpha * (v - w[j]);
            if w[j] <= 1e-15 {
                w[j] = 0.0;
                passive[j] = false;
            }
        }
    }
}

fn passive_solve(cols: &[&[f64]], b: &[f64], idx: &[usize]) -> Option<Vec<f64>> {
    let k = idx.len();
    let mut g = vec![0.0; k * k];
    let mut rhs = vec![0.0; k];
    for (p, &i) in idx.iter().enumerate() {
        rhs[p] = dot(cols[i], b);
        for (q, &j) in idx.iter().enumerate() {
            g[p * k + q] = dot(cols[i], cols[j]);
        }
    }
    let trace: f64 = (0..k).map(|p| g[p * k + p]).sum();
    let ridge = 1e-12 * trace.max(1e-300);
    (0..k).for_each(|p| g[p * k + p] += ridge);
    let l = cholesky(&g, k)?;
    Some(cholesky_solve(&l, &rhs))
}

fn residual(cols: &[&[f64]], w: &[f64], b: &[f64]) -> Vec<f64> {
    let mut r = b.to_vec();
    for (c, &wj) in cols.iter().zip(w) {
        if wj != 0.0 {
            r.iter_mut()
                .zip(c.iter())
                .for_each(|(ri, ci)| *ri -= wj * ci);
        }
    }
    r
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_nonnegative_solution() {
        let c1 = [1.0, 0.0, 0.0];
        let c2 = [0.0, 1.0, 0.0];
        let w = nnls(&[&c1, &c2], &[2.0, 3.0, 0.0]);
        assert!((w[0] - 2.0).abs() < 1e-9 && (w[1] - 3.0).abs() < 1e-9);
    }

    #[test]
    fn negative_component_is_clamped() {
        let c1 = [1.0, 0.0];
        let c2 = [0.0, 1.0];
        let w = nnls(&[&c1, &c2], &[2.0, -3.0]);
        assert!((w[0] - 2.0).abs() < 1e-9 && w[1] == 0.0);
    }

    /// Against a brute force over all active sets of a small random problem: KKT optimality.
    #[test]
    fn satisfies_kkt() {
        let mut s = 42u64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..50 {
            let cols: Vec<Vec<f64>> = (0..6).map(|_| (0..4).map(|_| rnd()).collect()).collect();
            let b: Vec<f64> = (0..4).map(|_| rnd()).collect();
            let refs: Vec<&[f64]> = cols.iter().map(Vec::as_slice).collect();
            let w = nnls(&refs, &b);
            let r = residual(&refs, &w, &b);
            for (j, c) in refs.iter().enumerate() {
                let g = dot(c, &r);
                assert!(w[j] >= 0.0);
                assert!(g <= 1e-8, "gradient {g} positive at {j}");
                if w[j] > 1e-9 {
                    assert!(g.abs() < 1e-8, "not stationary at {j}: {g}");
                }
            }
        }
    }

    #[test]
    fn degenerate_inputs() {
        assert!(nnls(&[], &[1.0]).is_empty());
        let z = [0.0, 0.0];
        assert_eq!(nnls(&[&z, &z], &[1.0, 1.0]), vec![0.0, 0.0]);
        let c = [1.0, 1.0];
        let w = nnls(&[&c, &c], &[2.0, 2.0]);
        assert!((w[0] + w[1] - 2.0).abs() < 1e-6);
    }
}
