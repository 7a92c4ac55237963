//! Lawson–Hanson nonnegative least squares: min ½‖Ax − b‖² subject to x ≥ 0.
//!
//! The active-set method moves one variable at a time from the zero set Z to the passive set P
//! (the one whose dual wⱼ = [Aᵀ(b − Ax)]ⱼ is largest), solves the unconstrained problem on P, and
//! steps back towards the previous iterate whenever that solution leaves the orthant. It ends in
//! finitely many steps at the exact optimum (KKT: x ≥ 0, w ≤ 0, xⱼwⱼ = 0). It runs on the Gram
//! form G = AᵀA, c = Aᵀb, which suits the handover synthesis (few columns, many rows) and lets a
//! caller that already has G skip A entirely.

use nalgebra::{DMatrix, DVector};

use super::dense::{cholesky_in_place, cholesky_solve, ensure_len, norm_inf};
use super::SolveError;

/// A column whose pivot in the passive-set Cholesky falls below this fraction of its squared norm
/// is treated as linearly dependent on the passive columns (the sine of its angle to their span is
/// below 1e-6): including it would only amplify rounding.
const DEPENDENT_PIVOT: f64 = 1e-12;

/// Outcome of an NNLS solve; `x` holds the solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub struct NnlsReport {
    /// Passive-set solves performed.
    pub iterations: usize,
    /// Entries of x that are strictly positive.
    pub positive: usize,
}

/// Lawson–Hanson NNLS with a reusable workspace (no allocation after the first solve of a size).
///
/// ```
/// use mmm::solve::Nnls;
/// use nalgebra::{DMatrix, DVector};
///
/// // b = 2·a₀ − 1·a₁: the negative weight is not allowed, so x₁ = 0.
/// let a = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
/// let b = DVector::from_column_slice(&[2.0, -1.0, 1.0]);
/// let mut x = [0.0; 2];
/// let report = Nnls::default().solve(&a, &b, &mut x)?;
/// assert!((x[0] - 1.5).abs() < 1e-12 && x[1] == 0.0);
/// assert_eq!(report.positive, 1);
/// # Ok::<(), mmm::solve::SolveError>(())
/// ```
#[derive(Debug, Clone, Default)]
pub struct Nnls {
    gram: Vec<f64>,
    atb: Vec<f64>,
    dual: Vec<f64>,
    z: Vec<f64>,
    factor: Vec<f64>,
    passive: Vec<bool>,
    /// Set for a candidate that rounding refused (dependent column, or wrong-signed first solve)
    /// until x next changes, so that it is not picked again in a loop.
    refused: Vec<bool>,
    index: Vec<usize>,
}

/// Solves min ‖Ax − b‖ subject to x ≥ 0 (a convenience for one-off solves; use [`Nnls`] in loops).
///
/// ```
/// use nalgebra::{dmatrix, dvector};
/// let x = mmm::solve::nnls(&dmatrix![1.0, 0.0; 0.0, 1.0], &dvector![3.0, -2.0])?;
/// assert_eq!(x, dvector![3.0, 0.0]);
/// # Ok::<(), mmm::solve::SolveError>(())
/// ```
pub fn nnls(a: &DMatrix<f64>, b: &DVector<f64>) -> Result<DVector<f64>, SolveError> {
    let mut x = DVector::zeros(a.ncols());
    Nnls::default().solve(a, b, x.as_mut_slice())?;
    Ok(x)
}

impl Nnls {
    /// Solves min ‖Ax − b‖ subject to x ≥ 0 into `x` (length = columns of A).
    pub fn solve(
        &mut self,
        a: &DMatrix<f64>,
        b: &DVector<f64>,
        x: &mut [f64],
    ) -> Result<NnlsReport, SolveError> {
        let (m, n) = a.shape();
        check_len("b", m, b.len())?;
        check_len("x", n, x.len())?;
        check_finite("A", a.as_slice())?;
        check_finite("b", b.as_slice())?;
        self.prepare(n)?;
        // nalgebra is column-major: column j is a contiguous run of m values.
        let data = a.as_slice();
        let col = |j: usize| &data[j * m..(j + 1) * m];
        gram_of(n, col, b.as_slice(), &mut self.gram, &mut self.atb);
        self.run(x)
    }

    /// As [`solve`](Self::solve) with A given column by column (each column as long as `b`), the
    /// natural shape when the columns are stored states or poses.
    pub fn solve_columns(
        &mut self,
        columns: &[&[f64]],
        b: &[f64],
        x: &mut [f64],
    ) -> Result<NnlsReport, SolveError> {
        let n = columns.len();
        check_len("x", n, x.len())?;
        for c in columns {
            check_len("column", b.len(), c.len())?;
            check_finite("column", c)?;
        }
        check_finite("b", b)?;
        self.prepare(n)?;
        gram_of(n, |j| columns[j], b, &mut self.gram, &mut self.atb);
        self.run(x)
    }

    /// Solves the same problem given G = AᵀA (n × n, symmetric) and c = Aᵀb: the minimiser of
    /// ½xᵀGx − cᵀx over x ≥ 0. G must be positive semidefinite.
    pub fn solve_gram(
        &mut self,
        gram: &[f64],
        atb: &[f64],
        x: &mut [f64],
    ) -> Result<NnlsReport, SolveError> {
        let n = atb.len();
        let nn = n.checked_mul(n).ok_or(SolveError::TooLarge {
            residuals: n,
            params: n,
        })?;
        check_len("Gram matrix", nn, gram.len())?;
        check_len("x", n, x.len())?;
        check_finite("Gram matrix", gram)?;
        check_finite("Aᵀb", atb)?;
        self.prepare(n)?;
        self.gram.copy_from_slice(gram);
        self.atb.copy_from_slice(atb);
        self.run(x)
    }

    fn prepare(&mut self, n: usize) -> Result<(), SolveError> {
        let too_large = SolveError::TooLarge {
            residuals: n,
            params: n,
        };
        let nn = n.checked_mul(n).ok_or(too_large.clone())?;
        let ok = ensure_len(&mut self.gram, nn)
            && ensure_len(&mut self.factor, nn)
            && ensure_len(&mut self.atb, n)
            && ensure_len(&mut self.dual, n)
            && ensure_len(&mut self.z, n)
            && ensure_len(&mut self.passive, n)
            && ensure_len(&mut self.refused, n)
            && ensure_len(&mut self.index, n);
        if ok {
            Ok(())
        } else {
            Err(too_large)
        }
    }

    /// The Lawson–Hanson outer loop on the stored G and c.
    fn run(&mut self, x: &mut [f64]) -> Result<NnlsReport, SolveError> {
        let n = x.len();
        x.fill(0.0);
        self.passive.fill(false);
        self.refused.fill(false);
        // Lawson and Hanson's own cap is 3n; the margin covers refused candidates.
        let max_iterations = 5 * n + 20;
        let mut iterations = 0;
        loop {
            self.update_dual(x);
            let Some(j) = self.entering(x) else {
                break;
            };
            self.passive[j] = true;
            iterations += 1;
            if !self.solve_passive() || self.z[j] <= 0.0 {
                // Rounding, not the problem, refuses j: its column is dependent on P or its
                // multiplier is noise. Skip it until x changes.
                self.passive[j] = false;
                self.refused[j] = true;
                continue;
            }
            self.refused.fill(false);
            iterations += self.inner_loop(x, max_iterations.saturating_sub(iterations))?;
            if iterations >= max_iterations {
                return Err(SolveError::NnlsIterationLimit { iterations });
            }
        }
        let positive = x.iter().filter(|&&v| v > 0.0).count();
        Ok(NnlsReport {
            iterations,
            positive,
        })
    }

    /// Steps from x towards the passive-set solution z (already in `self.z`), dropping variables
    /// that reach zero, until z is strictly positive on P. Returns the extra solves used.
    fn inner_loop(&mut self, x: &mut [f64], budget: usize) -> Result<usize, SolveError> {
        let mut extra = 0;
        loop {
            let Some(alpha) = self.step_length(x) else {
                // z > 0 on P: take it.
                for (i, xi) in x.iter_mut().enumerate() {
                    *xi = if self.passive[i] { self.z[i] } else { 0.0 };
                }
                return Ok(extra);
            };
            for (i, xi) in x.iter_mut().enumerate() {
                if self.passive[i] {
                    *xi += alpha * (self.z[i] - *xi);
                }
            }
            self.drop_zeros(x);
            extra += 1;
            if extra > budget || !self.solve_passive() {
                return Err(SolveError::NnlsIterationLimit { iterations: extra });
            }
        }
    }

    /// w = c − G x.
    fn update_dual(&mut self, x: &[f64]) {
        let n = x.len();
        for i in 0..n {
            let row = &self.gram[i * n..(i + 1) * n];
            self.dual[i] = self.atb[i] - row.iter().zip(x).map(|(g, v)| g * v).sum::<f64>();
        }
    }

    /// The zero-set variable with the largest dual above the rounding level, if any.
    fn entering(&self, x: &[f64]) -> Option<usize> {
        let n = x.len();
        let max_diag = (0..n).fold(0.0f64, |m, i| m.max(self.gram[i * n + i]));
        let tol = 16.0 * n as f64 * f64::EPSILON * (norm_inf(&self.atb) + max_diag * norm_inf(x));
        (0..n)
            .filter(|&i| !self.passive[i] && !self.refused[i] && self.dual[i] > tol)
            .max_by(|&a, &b| self.dual[a].total_cmp(&self.dual[b]))
    }

    /// Solves G_PP z_P = c_P; z = 0 off P. False if G_PP is numerically singular.
    fn solve_passive(&mut self) -> bool {
        let n = self.passive.len();
        let mut k = 0;
        for i in 0..n {
            if self.passive[i] {
                self.index[k] = i;
                k += 1;
            }
        }
        for a in 0..k {
            for b in 0..=a {
                self.factor[a * k + b] = self.gram[self.index[a] * n + self.index[b]];
            }
        }
        if !cholesky_in_place(&mut self.factor[..k * k], k, DEPENDENT_PIVOT) {
            return false;
        }
        self.z.fill(0.0);
        for a in 0..k {
            self.z[a] = self.atb[self.index[a]];
        }
        cholesky_solve(&self.factor[..k * k], k, &mut self.z[..k]);
        // Scatter the compact solution back to full indices (backwards: index[a] ≥ a).
        for a in (0..k).rev() {
            let v = self.z[a];
            self.z[a] = 0.0;
            self.z[self.index[a]] = v;
        }
        true
    }

    /// Largest α ∈ (0, 1) keeping x + α(z − x) ≥ 0 on P, or `None` when z > 0 on P.
    fn step_length(&self, x: &[f64]) -> Option<f64> {
        (0..x.len())
            .filter(|&i| self.passive[i] && self.z[i] <= 0.0)
            // x = z = 0 gives 0/0: such a variable leaves P at once (α = 0).
            .map(|i| {
                let gap = x[i] - self.z[i];
                if gap > 0.0 {
                    x[i] / gap
                } else {
                    0.0
                }
            })
            .min_by(f64::total_cmp)
    }

    /// Moves passive variables that reached zero (to rounding) back to the zero set.
    fn drop_zeros(&mut self, x: &mut [f64]) {
        let scale = norm_inf(x);
        for (i, xi) in x.iter_mut().enumerate() {
            if self.passive[i] && *xi <= 16.0 * f64::EPSILON * scale {
                *xi = 0.0;
                self.passive[i] = false;
            }
        }
    }
}

/// G = AᵀA and c = Aᵀb from A's columns (each as long as b).
fn gram_of<'a>(
    n: usize,
    col: impl Fn(usize) -> &'a [f64],
    b: &[f64],
    gram: &mut [f64],
    atb: &mut [f64],
) {
    let dot = |u: &[f64], v: &[f64]| u.iter().zip(v).map(|(p, q)| p * q).sum::<f64>();
    for i in 0..n {
        atb[i] = dot(col(i), b);
        for j in 0..=i {
            let g = dot(col(i), col(j));
            gram[i * n + j] = g;
            gram[j * n + i] = g;
        }
    }
}

fn check_len(what: &'static str, expected: usize, found: usize) -> Result<(), SolveError> {
    if expected == found {
        Ok(())
    } else {
        Err(SolveError::DimensionMismatch {
            what,
            expected,
            found,
        })
    }
}

fn check_finite(what: &'static str, v: &[f64]) -> Result<(), SolveError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(SolveError::NonFiniteInput { what, index }),
        None => Ok(()),
    }
}
