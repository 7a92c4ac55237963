//! Bounded least squares: a box-constrained Levenberg–Marquardt ([`BoundedLm`]) shared by marker
//! fitting and robot retargeting, and an exact Lawson–Hanson nonnegative least squares ([`nnls`]).
//!
//! [`BoundedLm`] minimises ½‖r(x)‖² (+ an optional prior ½Σwᵢ(xᵢ − cᵢ)²) subject to lo ≤ x ≤ hi by
//! projected LM with active-set freezing: parameters sitting on a bound whose gradient pushes them
//! outward are removed from the damped normal equations for that step, and parameters that the
//! step would push out of the box are pinned at the bound they cross while the others are solved
//! again. Bounds therefore hold exactly at every iterate (no clamping after the fact, no
//! reparametrisation that slows convergence near the limits). A [`BoundedLm`] owns its workspace:
//! repeated solves of the same size, warm-started frame after frame, allocate nothing.
//!
//! Conventions: Jacobians are row-major m × n (`j[row * n + col]` = `∂r[row] / ∂x[col]`),
//! indices are 0-based parameter numbers (callers map them to joint names), and the reported cost
//! includes the factor ½.
//!
//! ```
//! use mmm::solve::{Bounds, BoundedLm, LeastSquares};
//!
//! /// r = (x₀ − 3, x₁ + 1): the unconstrained minimum (3, −1) lies outside [0, 2]².
//! struct Shift;
//! impl LeastSquares for Shift {
//!     fn dims(&self) -> (usize, usize) { (2, 2) }
//!     fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
//!         r[0] = x[0] - 3.0;
//!         r[1] = x[1] + 1.0;
//!     }
//!     fn jacobian(&mut self, _x: &[f64], j: &mut [f64]) {
//!         j.copy_from_slice(&[1.0, 0.0, 0.0, 1.0]);
//!     }
//! }
//!
//! let bounds = Bounds::new(vec![0.0, 0.0], vec![2.0, 2.0])?;
//! let mut lm = BoundedLm::default();
//! let mut x = [1.0, 1.0];
//! let report = lm.solve(&mut Shift, &bounds, &mut x)?;
//! assert_eq!(x, [2.0, 0.0]);
//! assert_eq!(report.active_bounds, 2);
//! assert!(report.termination.converged());
//! # Ok::<(), mmm::solve::SolveError>(())
//! ```

mod bounds;
mod dense;
mod lm;
mod nnls;
mod step;

pub use bounds::{Bounds, Prior, PriorWeights};
pub use lm::{BoundedLm, LmOptions, Report, Termination};
pub use nnls::{nnls, Nnls, NnlsReport};

/// A nonlinear least-squares problem: residuals r(x) ∈ ℝᵐ of parameters x ∈ ℝⁿ and their Jacobian.
///
/// The solver guarantees that [`jacobian`](Self::jacobian) is only ever called with the `x` of the
/// immediately preceding [`residuals`](Self::residuals) call (the point it just accepted), so an
/// implementation may cache forward kinematics from `residuals` and reuse it for the Jacobian. At the
/// start point the solver calls [`residuals_and_jacobian`](Self::residuals_and_jacobian) instead.
///
/// Non-finite residuals are allowed (e.g. a model undefined in some region): the solver treats such a
/// trial point as a rejected step, or returns an error if it happens at the start point.
pub trait LeastSquares {
    /// `(residuals m, parameters n)`. Read once per solve.
    fn dims(&self) -> (usize, usize);

    /// Writes r(x) into `r` (length m).
    fn residuals(&mut self, x: &[f64], r: &mut [f64]);

    /// Writes ∂r/∂x at `x` into `j`, row-major m × n. `j` is zeroed before the call, so sparse
    /// Jacobians only need to write their nonzeros.
    fn jacobian(&mut self, x: &[f64], j: &mut [f64]);

    /// Both at once; override when they share work (forward kinematics computes both).
    fn residuals_and_jacobian(&mut self, x: &[f64], r: &mut [f64], j: &mut [f64]) {
        self.residuals(x, r);
        self.jacobian(x, j);
    }
}

impl<P: LeastSquares + ?Sized> LeastSquares for &mut P {
    fn dims(&self) -> (usize, usize) {
        (**self).dims()
    }
    fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
        (**self).residuals(x, r);
    }
    fn jacobian(&mut self, x: &[f64], j: &mut [f64]) {
        (**self).jacobian(x, j);
    }
    fn residuals_and_jacobian(&mut self, x: &[f64], r: &mut [f64], j: &mut [f64]) {
        (**self).residuals_and_jacobian(x, r, j);
    }
}

/// Why a solve could not run. Numerical trouble *during* a solve is not an error: it ends the solve
/// with a [`Termination`] reason and the last accepted point.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SolveError {
    /// A slice does not match the problem's dimensions.
    #[error("{what} has {found} entries, expected {expected}")]
    DimensionMismatch {
        /// Which input (`x`, `bounds`, `upper bounds`, …).
        what: &'static str,
        /// The length the problem needs.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// The workspace for this many residuals × parameters cannot be allocated.
    #[error("a problem of {residuals} residuals × {params} parameters is too large")]
    TooLarge {
        /// Number of residuals.
        residuals: usize,
        /// Number of parameters.
        params: usize,
    },
    /// `lo > hi`, a NaN bound, or a bound that excludes every finite value.
    #[error("parameter {index}: invalid bounds [{lo}, {hi}]")]
    InvalidBounds {
        /// The parameter, 0-based.
        index: usize,
        /// Its lower bound.
        lo: f64,
        /// Its upper bound.
        hi: f64,
    },
    /// A start value is NaN or infinite.
    #[error("parameter {index}: start value {value} is not finite")]
    NonFiniteStart {
        /// The parameter, 0-based.
        index: usize,
        /// Its start value.
        value: f64,
    },
    /// The residuals at the start point are not all finite.
    #[error("residual {index} is {value} at the start point")]
    NonFiniteResiduals {
        /// The first non-finite residual, 0-based.
        index: usize,
        /// Its value (NaN or ±∞).
        value: f64,
    },
    /// The Jacobian at the start point is not all finite.
    #[error("Jacobian entry ({row}, {col}) is {value} at the start point")]
    NonFiniteJacobian {
        /// Residual index of the entry, 0-based.
        row: usize,
        /// Parameter index of the entry, 0-based.
        col: usize,
        /// Its value (NaN or ±∞).
        value: f64,
    },
    /// A prior centre or weight is unusable (weights must be finite and ≥ 0).
    #[error("prior {what} {index} is {value}")]
    InvalidPrior {
        /// `center` or `weight`.
        what: &'static str,
        /// The parameter, 0-based.
        index: usize,
        /// The unusable value.
        value: f64,
    },
    /// A solver option is out of range.
    #[error("option `{name}` = {value} is out of range")]
    InvalidOption {
        /// The option's field name.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// An input matrix or vector holds NaN or infinity.
    #[error("{what} entry {index} is not finite")]
    NonFiniteInput {
        /// Which input matrix or vector.
        what: &'static str,
        /// Index of the first non-finite entry in its storage order, 0-based.
        index: usize,
    },
    /// Lawson–Hanson hit its iteration cap or a singular passive set, both only possible through
    /// rounding on nearly dependent columns; `x` holds a feasible point.
    #[error("NNLS stopped after {iterations} iterations without meeting the optimality test")]
    NnlsIterationLimit {
        /// Iterations done when it stopped.
        iterations: usize,
    },
}
