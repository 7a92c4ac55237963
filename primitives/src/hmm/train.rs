//! Baum–Welch (EM) over several sequences, in log space.
//!
//! One iteration: the E-step runs forward–backward over every sequence with the current
//! parameters and sums the expected counts (state occupancies γ, transitions ξ, and the
//! γ-weighted sums of the observations and of their squares); the M-step sets
//! - start and transition probabilities to the normalised expected counts, masked: a probability
//!   that is zero stays zero (the left-right structure);
//! - means to `Σγx / Σγ`;
//! - variances to `(COVARIANCE_PRIOR + Σγx² − 2μΣγx + μ²Σγ) / max(Σγ, 1e-5)`, hmmlearn's
//!   estimate with its default prior (`covars_prior = 1e-2`, `covars_weight = 1`), which also
//!   keeps a variance from collapsing to zero on a state with one observation.
//!
//! Training stops after `max_iterations`, or when the log-likelihood (of the parameters before
//! the iteration's M-step) gained less than `tolerance` over the previous iteration — the rule of
//! hmmlearn's `ConvergenceMonitor`, so `iterations` M-steps there give the same model.

use super::model::check_sequences;
use super::{log_sum_exp, GaussianHmm, HmmError};

/// The numerator prior of the variance estimate (hmmlearn's `covars_prior`).
pub const COVARIANCE_PRIOR: f64 = 1e-2;
/// The smallest denominator of the variance estimate (hmmlearn's guard).
const MIN_OCCUPANCY: f64 = 1e-5;

/// When Baum–Welch stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainOptions {
    /// At most this many EM iterations (M-steps).
    pub max_iterations: usize,
    /// Stop when an iteration gains less log-likelihood than this (nats; hmmlearn's `tol`).
    pub tolerance: f64,
}

impl Default for TrainOptions {
    /// 100 iterations, tolerance 1e-4.
    fn default() -> TrainOptions {
        TrainOptions {
            max_iterations: 100,
            tolerance: 1e-4,
        }
    }
}

/// What a training run did.
#[derive(Debug, Clone, PartialEq)]
pub struct Training {
    /// M-steps done.
    pub iterations: usize,
    /// The total log-likelihood of the sequences before each M-step.
    pub log_likelihoods: Vec<f64>,
    /// Whether it stopped on the tolerance (false: on `max_iterations`).
    pub converged: bool,
}

/// Expected counts over all sequences.
struct Counts {
    start: Vec<f64>,
    transitions: Vec<f64>,
    occupancy: Vec<f64>,
    sum_x: Vec<f64>,
    sum_x2: Vec<f64>,
}

impl Counts {
    fn new(model: &GaussianHmm) -> Counts {
        let (n, f) = (model.states, model.features);
        Counts {
            start: vec![0.0; n],
            transitions: vec![0.0; n * n],
            occupancy: vec![0.0; n],
            sum_x: vec![0.0; n * f],
            sum_x2: vec![0.0; n * f],
        }
    }
}

impl GaussianHmm {
    /// Fit the model to `sequences` (each `frames × features`) by Baum–Welch, starting from the
    /// current parameters.
    pub fn train(
        &mut self,
        sequences: &[&[f64]],
        options: TrainOptions,
    ) -> Result<Training, HmmError> {
        self.check()?;
        check_sequences(self.features, sequences)?;
        let mut log_likelihoods = Vec::new();
        let mut converged = false;
        while log_likelihoods.len() < options.max_iterations {
            let (counts, log_likelihood) = self.expect(sequences);
            self.maximise(&counts);
            log_likelihoods.push(log_likelihood);
            if let [.., before, last] = log_likelihoods.as_slice() {
                if last - before < options.tolerance {
                    converged = true;
                    break;
                }
            }
        }
        Ok(Training {
            iterations: log_likelihoods.len(),
            log_likelihoods,
            converged,
        })
    }

    /// The E-step: expected counts over all sequences and their total log-likelihood.
    fn expect(&self, sequences: &[&[f64]]) -> (Counts, f64) {
        let mut counts = Counts::new(self);
        let mut total = 0.0;
        for seq in sequences {
            total += self.accumulate(seq, &mut counts);
        }
        (counts, total)
    }

    /// Add one sequence's expected counts; returns its log-likelihood.
    fn accumulate(&self, seq: &[f64], counts: &mut Counts) -> f64 {
        let (n, f) = (self.states, self.features);
        let log_b = self.log_emissions(seq);
        let (log_prob, alpha) = self.forward(&log_b);
        let beta = self.backward(&log_b);
        let frames = seq.len() / f;
        for t in 0..frames {
            let gamma = posteriors(&alpha[t * n..(t + 1) * n], &beta[t * n..(t + 1) * n]);
            if t == 0 {
                add(&mut counts.start, &gamma);
            }
            add(&mut counts.occupancy, &gamma);
            let x = &seq[t * f..(t + 1) * f];
            for (s, g) in gamma.iter().enumerate() {
                for (k, xk) in x.iter().enumerate() {
                    counts.sum_x[s * f + k] += g * xk;
                    counts.sum_x2[s * f + k] += g * xk * xk;
                }
            }
        }
        if frames > 1 {
            let xi = self.transition_counts(&log_b, &alpha, &beta, log_prob);
            add(&mut counts.transitions, &xi);
        }
        log_prob
    }

    /// `Σₜ ξₜ(i, j)`: the expected number of transitions `i → j` in one sequence. Each term is a
    /// probability (at most 1), so it is summed directly; zero transitions are skipped.
    fn transition_counts(
        &self,
        log_b: &[f64],
        alpha: &[f64],
        beta: &[f64],
        log_prob: f64,
    ) -> Vec<f64> {
        let n = self.states;
        let (_, log_a) = self.log_parameters();
        let frames = log_b.len() / n;
        let mut out = vec![0.0; n * n];
        for (i, successors) in self.successors().iter().enumerate() {
            for &j in successors {
                let a = log_a[i * n + j] - log_prob;
                out[i * n + j] = (0..frames - 1)
                    .map(|t| {
                        let next = (t + 1) * n + j;
                        (alpha[t * n + i] + a + log_b[next] + beta[next]).exp()
                    })
                    .sum();
            }
        }
        out
    }

    /// The M-step.
    fn maximise(&mut self, counts: &Counts) {
        let (n, f) = (self.states, self.features);
        renormalise_masked(&mut self.start_prob, &counts.start);
        for i in 0..n {
            let row = i * n..(i + 1) * n;
            renormalise_masked(&mut self.transitions[row.clone()], &counts.transitions[row]);
        }
        for s in 0..n {
            let occupancy = counts.occupancy[s];
            for k in 0..f {
                let i = s * f + k;
                if occupancy > 0.0 {
                    self.means[i] = counts.sum_x[i] / occupancy;
                }
                let mean = self.means[i];
                let spread =
                    counts.sum_x2[i] - 2.0 * mean * counts.sum_x[i] + mean * mean * occupancy;
                self.variances[i] = (COVARIANCE_PRIOR + spread) / occupancy.max(MIN_OCCUPANCY);
            }
        }
    }
}

/// One frame's state posteriors `γ` from `ln α + ln β`, normalised explicitly.
fn posteriors(alpha: &[f64], beta: &[f64]) -> Vec<f64> {
    let log_gamma: Vec<f64> = alpha.iter().zip(beta).map(|(a, b)| a + b).collect();
    let norm = log_sum_exp(log_gamma.iter().copied());
    log_gamma.iter().map(|g| (g - norm).exp()).collect()
}

fn add(into: &mut [f64], values: &[f64]) {
    for (a, v) in into.iter_mut().zip(values) {
        *a += v;
    }
}

/// `probs` ← `counts` normalised, where `probs` is not zero (zeros stay zero). A row whose counts
/// are all zero keeps its probabilities (hmmlearn would leave it all zero and warn).
fn renormalise_masked(probs: &mut [f64], counts: &[f64]) {
    let masked: Vec<f64> = probs
        .iter()
        .zip(counts)
        .map(|(p, c)| if *p == 0.0 { 0.0 } else { c.max(0.0) })
        .collect();
    let sum: f64 = masked.iter().sum();
    if sum > 0.0 {
        for (p, m) in probs.iter_mut().zip(masked) {
            *p = m / sum;
        }
    }
}
