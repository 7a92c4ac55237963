//! The linear algebra of one [`super::BoundedLm`] iteration on a reusable [`Workspace`]: gradient,
//! Gauss–Newton Hessian on the free set, the bounded damped step and its predicted decrease.
//!
//! Only the block of H = JᵀJ + W that belongs to the free set F is ever formed (m·|F|²/2
//! multiply-adds instead of m·n²/2): retargeting pins many joints at their limits, and the pinned
//! rows and columns are never needed. The gradient and diag(H) still cover all n parameters.

use super::dense::{cholesky_in_place, cholesky_solve, ensure_len};
use super::{Bounds, Prior, SolveError};

/// Reusable buffers: sized on the first solve of a given size, then reused without allocation.
#[derive(Debug, Clone, Default)]
pub(super) struct Workspace {
    pub(super) m: usize,
    pub(super) n: usize,
    /// Residuals at x (m).
    pub(super) r: Vec<f64>,
    /// Residuals at the trial point (m).
    pub(super) r_trial: Vec<f64>,
    /// Jacobian at x, row-major m × n.
    pub(super) jac: Vec<f64>,
    /// Jᵀr + W(x − c) (n).
    pub(super) grad: Vec<f64>,
    /// diag(JᵀJ + W) (n).
    hdiag: Vec<f64>,
    /// Damping diagonal D (n).
    diag: Vec<f64>,
    /// Parameters free at the current point (first `nb` entries): the block H is formed for.
    block: Vec<usize>,
    nb: usize,
    /// H restricted to the block, nb × nb row-major.
    hess: Vec<f64>,
    /// One Jacobian row gathered at the block's columns (nb).
    row: Vec<f64>,
    /// Positions in that row holding a non-zero (first entries).
    nonzero: Vec<usize>,
    /// The damped system of the current trial and its Cholesky factor (≤ nb × nb).
    factor: Vec<f64>,
    /// Positions in the block that are still free in the current trial (first nf entries).
    free: Vec<usize>,
    /// δ on those positions.
    delta: Vec<f64>,
    /// The full trial step s = x_trial − x (n).
    pub(super) step: Vec<f64>,
    /// Trial point (n).
    pub(super) x_trial: Vec<f64>,
}

impl Workspace {
    /// Sizes every buffer for m residuals × n parameters, allocating only when they grow.
    pub(super) fn prepare(&mut self, m: usize, n: usize) -> Result<(), SolveError> {
        let too_large = SolveError::TooLarge {
            residuals: m,
            params: n,
        };
        let (Some(mn), Some(nn)) = (m.checked_mul(n), n.checked_mul(n)) else {
            return Err(too_large);
        };
        let ok = ensure_len(&mut self.r, m)
            && ensure_len(&mut self.r_trial, m)
            && ensure_len(&mut self.jac, mn)
            && ensure_len(&mut self.hess, nn)
            && ensure_len(&mut self.factor, nn)
            && ensure_len(&mut self.grad, n)
            && ensure_len(&mut self.hdiag, n)
            && ensure_len(&mut self.diag, n)
            && ensure_len(&mut self.block, n)
            && ensure_len(&mut self.row, n)
            && ensure_len(&mut self.nonzero, n)
            && ensure_len(&mut self.free, n)
            && ensure_len(&mut self.delta, n)
            && ensure_len(&mut self.step, n)
            && ensure_len(&mut self.x_trial, n);
        if !ok {
            return Err(too_large);
        }
        self.m = m;
        self.n = n;
        self.nb = 0;
        Ok(())
    }

    /// Everything that depends on the accepted point x: g, diag(H), the free block and H on it.
    pub(super) fn linearise(&mut self, x: &[f64], bounds: &Bounds, prior: Option<&Prior<'_>>) {
        self.gradient_and_diagonal(x, prior);
        self.nb = 0;
        for (i, (&xi, &gi)) in x.iter().zip(&self.grad).enumerate() {
            if !is_frozen(xi, gi, bounds.lo()[i], bounds.hi()[i]) {
                self.block[self.nb] = i;
                self.nb += 1;
            }
        }
        self.block_hessian(prior);
    }

    /// g = Jᵀr + W(x − c) and diag(JᵀJ + W), row by row of J so memory is read in order.
    fn gradient_and_diagonal(&mut self, x: &[f64], prior: Option<&Prior<'_>>) {
        let n = self.n;
        self.grad.fill(0.0);
        self.hdiag.fill(0.0);
        for (row, &ri) in self.jac.chunks_exact(n.max(1)).zip(&self.r) {
            for ((g, h), &a) in self.grad.iter_mut().zip(&mut self.hdiag).zip(row) {
                *g += a * ri;
                *h += a * a;
            }
        }
        if let Some(p) = prior {
            for (i, (&xi, &ci)) in x.iter().zip(p.center).enumerate() {
                let w = p.weight(i);
                self.grad[i] += w * (xi - ci);
                self.hdiag[i] += w;
            }
        }
    }

    /// H_BB = (JᵀJ + W) on the block, as rank-1 updates by gathered Jacobian rows. Zero entries
    /// (most of a kinematic tree's: a marker moves with the joints of one chain only) are skipped,
    /// and a sparse row only touches the products of its non-zeros.
    fn block_hessian(&mut self, prior: Option<&Prior<'_>>) {
        let (n, nb) = (self.n, self.nb);
        let hess = &mut self.hess[..nb * nb];
        hess.fill(0.0);
        for jrow in self.jac.chunks_exact(n.max(1)) {
            let mut nnz = 0;
            for (a, (g, &i)) in self.row.iter_mut().zip(&self.block[..nb]).enumerate() {
                *g = jrow[i];
                if *g != 0.0 {
                    self.nonzero[nnz] = a;
                    nnz += 1;
                }
            }
            let row = &self.row[..nb];
            let nonzero = &self.nonzero[..nnz];
            if 2 * nnz < nb {
                for (i, &a) in nonzero.iter().enumerate() {
                    let (va, h) = (row[a], &mut hess[a * nb..(a + 1) * nb]);
                    for &b in &nonzero[i..] {
                        h[b] += va * row[b];
                    }
                }
            } else {
                for &a in nonzero {
                    let va = row[a];
                    for (h, &vb) in hess[a * nb + a..(a + 1) * nb].iter_mut().zip(&row[a..]) {
                        *h += va * vb;
                    }
                }
            }
        }
        for a in 0..nb {
            for b in 0..a {
                hess[a * nb + b] = hess[b * nb + a];
            }
        }
        if let Some(p) = prior {
            for (a, &i) in self.block[..nb].iter().enumerate() {
                hess[a * nb + a] += p.weight(i);
            }
        }
    }

    /// Starts D for a solve and returns the scale λ is measured in: 1 with Marquardt scaling (λ is
    /// then relative to each parameter's curvature), max diag(H) with the identity.
    pub(super) fn init_damping(&mut self, marquardt: bool) -> f64 {
        if marquardt {
            self.diag.fill(0.0);
            self.update_damping();
            1.0
        } else {
            self.diag.fill(1.0);
            let max = self.hdiag.iter().fold(0.0f64, |m, &h| m.max(h));
            if max > 0.0 {
                max
            } else {
                1.0
            }
        }
    }

    /// D ← max(D, diag H) (Moré's running maximum, so the scaling never collapses where a
    /// parameter's influence passes through zero), floored so that a parameter the residuals do
    /// not see still gets a positive-definite system (its gradient is then 0 and its step 0).
    pub(super) fn update_damping(&mut self) {
        let max = self.hdiag.iter().fold(0.0f64, |m, &h| m.max(h));
        let floor = if max > 0.0 { 1e-12 * max } else { 1.0 };
        for (d, &h) in self.diag.iter_mut().zip(&self.hdiag) {
            *d = d.max(h).max(floor);
        }
    }

    /// Computes the trial step s and point x + s, or returns false when the damped matrix is
    /// numerically not positive definite (the caller raises λ).
    ///
    /// Minimises the damped model gᵀs + ½sᵀ(H + λD)s over the free set, then, while that step
    /// leaves the box, pins the parameters it pushes out at the bound they cross and minimises
    /// again over the rest. Plain projection of the first solve would keep the other parameters'
    /// step, which was computed assuming the pinned ones could move on: near a change of active
    /// set that step is poor and gets rejected.
    pub(super) fn bounded_step(&mut self, x: &[f64], bounds: &Bounds, lambda: f64) -> bool {
        let mut nf = self.nb;
        for (a, f) in self.free[..nf].iter_mut().enumerate() {
            *f = a;
        }
        self.step.fill(0.0);
        loop {
            if !self.damped_solve(nf, lambda) {
                return false;
            }
            let kept = self.pin_violators(nf, x, bounds);
            if kept == nf {
                break;
            }
            nf = kept;
        }
        for (&p, &d) in self.free[..nf].iter().zip(&self.delta[..nf]) {
            self.step[self.block[p]] = d;
        }
        for (i, (xt, &xi)) in self.x_trial.iter_mut().zip(x).enumerate() {
            // Clamp again: x + (bound − x) can round to just outside the bound.
            *xt = (xi + self.step[i]).clamp(bounds.lo()[i], bounds.hi()[i]);
            self.step[i] = *xt - xi;
        }
        true
    }

    /// Solves (H_FF + λD_FF) δ = −g_F − H_FP s_P into `delta[..nf]` for the free positions F, where
    /// s_P is the step already fixed for pinned parameters (`step`, zero on free ones).
    fn damped_solve(&mut self, nf: usize, lambda: f64) -> bool {
        let nb = self.nb;
        for a in 0..nf {
            let pa = self.free[a];
            let i = self.block[pa];
            let hrow = &self.hess[pa * nb..(pa + 1) * nb];
            for b in 0..=a {
                self.factor[a * nf + b] = hrow[self.free[b]];
            }
            self.factor[a * nf + a] += lambda * self.diag[i];
            let coupling: f64 = hrow
                .iter()
                .zip(&self.block[..nb])
                .map(|(h, &j)| h * self.step[j])
                .sum();
            self.delta[a] = -self.grad[i] - coupling;
        }
        let factor = &mut self.factor[..nf * nf];
        if !cholesky_in_place(factor, nf, 1e-15) {
            return false;
        }
        cholesky_solve(factor, nf, &mut self.delta[..nf]);
        self.delta[..nf].iter().all(|v| v.is_finite())
    }

    /// Moves free positions whose step leaves the box to the pinned set, with their step ending on
    /// the bound; compacts the rest (and their δ) to the front and returns how many remain free.
    fn pin_violators(&mut self, nf: usize, x: &[f64], bounds: &Bounds) -> usize {
        let mut kept = 0;
        for a in 0..nf {
            let p = self.free[a];
            let i = self.block[p];
            let t = x[i] + self.delta[a];
            let (lo, hi) = (bounds.lo()[i], bounds.hi()[i]);
            if t < lo || t > hi {
                self.step[i] = t.clamp(lo, hi) - x[i];
            } else {
                self.free[kept] = p;
                self.delta[kept] = self.delta[a];
                kept += 1;
            }
        }
        kept
    }

    /// Decrease predicted by the undamped quadratic model for the step: −gᵀs − ½sᵀHs. The step
    /// is zero outside the block, so the block of H suffices.
    pub(super) fn predicted_decrease(&self) -> f64 {
        let nb = self.nb;
        let mut gs = 0.0;
        let mut shs = 0.0;
        for (a, &i) in self.block[..nb].iter().enumerate() {
            let si = self.step[i];
            if si == 0.0 {
                continue;
            }
            gs += self.grad[i] * si;
            let hrow = &self.hess[a * nb..(a + 1) * nb];
            let hs: f64 = hrow
                .iter()
                .zip(&self.block[..nb])
                .map(|(h, &j)| h * self.step[j])
                .sum();
            shs += si * hs;
        }
        -gs - 0.5 * shs
    }

    /// Capacity of every buffer, to check that repeated solves do not grow them.
    #[cfg(test)]
    pub(super) fn capacities(&self) -> Vec<usize> {
        vec![
            self.r.capacity(),
            self.r_trial.capacity(),
            self.jac.capacity(),
            self.grad.capacity(),
            self.hdiag.capacity(),
            self.diag.capacity(),
            self.block.capacity(),
            self.hess.capacity(),
            self.row.capacity(),
            self.factor.capacity(),
            self.free.capacity(),
            self.delta.capacity(),
            self.step.capacity(),
            self.x_trial.capacity(),
        ]
    }
}

/// Parameter i is frozen when locked, or on a bound with the descent direction −gᵢ pointing out of
/// the box.
pub(super) fn is_frozen(x: f64, g: f64, lo: f64, hi: f64) -> bool {
    lo == hi || (x <= lo && g > 0.0) || (x >= hi && g < 0.0)
}
