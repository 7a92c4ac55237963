//! The Gaussian emission terms of the search (−log P_N(x) of \[Y13\] Eq. 1): per cluster, the
//! Cholesky factor of the regularised passer covariance and the log-normaliser.
//!
//! A leaf module (tree and linear algebra only): the database computes these when it is built or
//! loaded and the search reads them. They live apart from the search proper, which imports `db`, so
//! that `db` importing them closes no import circle.

use crate::linalg::cholesky;
use crate::tree::Tree;

/// Per-cluster likelihood model: Cholesky factor of the regularised covariance and log-normaliser.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct Emission {
    pub chol: Vec<Vec<f64>>,
    /// ½ d ln 2π + ½ ln |Σ_reg| minus the database minimum, so Eq. 1 costs are ≥ 0.
    pub log_norm: Vec<f64>,
}

/// The emission model of every cluster of `tree`; `d` is the passer state dimension and `cov_reg`
/// the regularisation of [`crate::BuildParams::cov_reg`].
pub(crate) fn emission(tree: &Tree, d: usize, cov_reg: f64) -> Emission {
    let root = &tree.clusters[0].passer.cov;
    let trace: f64 = (0..d).map(|i| root[i * d + i]).sum();
    let base = (cov_reg * trace / d.max(1) as f64).max(1e-12);
    let mut out = Emission::default();
    for c in &tree.clusters {
        let (l, logdet) = regularised_cholesky(&c.passer.cov, d, base);
        out.log_norm
            .push(0.5 * d as f64 * std::f64::consts::TAU.ln() + 0.5 * logdet);
        out.chol.push(l);
    }
    let min = out.log_norm.iter().copied().fold(f64::INFINITY, f64::min);
    out.log_norm.iter_mut().for_each(|v| *v -= min);
    out
}

/// Cholesky of Σ + λI, raising λ tenfold until it succeeds (always does for λ > 0 and finite Σ).
fn regularised_cholesky(cov: &[f64], d: usize, mut lambda: f64) -> (Vec<f64>, f64) {
    for _ in 0..40 {
        let mut a = cov.to_vec();
        (0..d).for_each(|i| a[i * d + i] += lambda);
        if let Some(l) = cholesky(&a, d) {
            let logdet = (0..d).map(|i| 2.0 * l[i * d + i].ln()).sum();
            return (l, logdet);
        }
        lambda *= 10.0;
    }
    // Non-finite covariance: fall back to an isotropic unit model so search stays defined.
    let mut l = vec![0.0; d * d];
    (0..d).for_each(|i| l[i * d + i] = 1.0);
    (l, 0.0)
}
