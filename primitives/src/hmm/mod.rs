//! Continuous left-right hidden Markov models with diagonal Gaussian emissions.
//!
//! - [`GaussianHmm`] ([`model`]): start probabilities, a transition matrix, one mean and one
//!   diagonal covariance per state; the log-likelihood of a sequence by the forward recursion in
//!   log space (no underflow however long the sequence).
//! - [`train`]: Baum–Welch (EM) over several sequences at once, in log space; transitions that
//!   start at zero (a left-right mask) stay zero.
//! - [`viterbi`]: the most likely state path of a sequence.
//!
//! The estimates are those of PyPI `hmmlearn`'s `GaussianHMM(covariance_type="diag")` with its
//! default priors (a flat Dirichlet on start and transition probabilities, `covars_prior = 1e-2`,
//! `covars_weight = 1`, no mean prior), so the same observations and initial parameters give the
//! same log-likelihood after the same number of iterations and the same Viterbi paths
//! (`tools/hmm_peer.py` checks it). Where hmmlearn would divide by zero (a state no observation
//! reaches keeps its mean), this module keeps the previous value instead.
//!
//! A sequence is a slice of `frames × features` values, row-major.

pub mod model;
pub mod train;
pub mod viterbi;

pub use model::{GaussianHmm, MIN_COVARIANCE};
pub use train::{TrainOptions, Training};

/// Why a model or a sequence cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum HmmError {
    /// A model needs at least one state and one feature.
    #[error(
        "a model needs at least one state and one feature ({states} states, {features} features)"
    )]
    Empty { states: usize, features: usize },
    /// An array of the wrong length.
    #[error("{what}: {actual} values, expected {expected}")]
    Shape {
        what: &'static str,
        expected: usize,
        actual: usize,
    },
    /// A probability vector that is negative, not finite or does not sum to 1.
    #[error("{what}: not a probability distribution (row {row})")]
    NotADistribution { what: &'static str, row: usize },
    /// A covariance that is not finite and positive.
    #[error("covariance of state {state}, feature {feature}: {value} is not positive")]
    Covariance {
        state: usize,
        feature: usize,
        value: f64,
    },
    /// A sequence with no frame, or training without any sequence.
    #[error("sequence {sequence}: no frames")]
    NoFrames { sequence: usize },
    /// No sequences to train on.
    #[error("no sequences to train on")]
    NoSequences,
    /// A NaN or infinite observation.
    #[error("sequence {sequence}, frame {frame}, feature {feature}: {value} is not finite")]
    NotFinite {
        sequence: usize,
        frame: usize,
        feature: usize,
        value: f64,
    },
}

/// `ln Σ exp(xᵢ)` in one pass (a running maximum, the sum rescaled when it rises), exact for
/// all-`-∞` inputs (then `-∞`).
pub(crate) fn log_sum_exp(values: impl Iterator<Item = f64>) -> f64 {
    let (mut max, mut sum) = (f64::NEG_INFINITY, 0.0);
    for v in values {
        if v == f64::NEG_INFINITY {
            continue;
        }
        if v > max {
            sum = sum * (max - v).exp() + 1.0;
            max = v;
        } else {
            sum += (v - max).exp();
        }
    }
    if max == f64::NEG_INFINITY {
        max
    } else {
        max + sum.ln()
    }
}

/// The index of the first largest value (ties go to the lowest index, like numpy's `argmax`).
pub(crate) fn arg_max(values: impl Iterator<Item = f64>) -> usize {
    let mut best = (0, f64::NAN);
    for (i, v) in values.enumerate() {
        if i == 0 || v > best.1 {
            best = (i, v);
        }
    }
    best.0
}

#[cfg(test)]
mod tests;
