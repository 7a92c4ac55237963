//! The model: parameters, emission densities and the forward–backward recursions in log space.

use super::{log_sum_exp, HmmError};

/// The floor added to every feature's variance when covariances are initialised from the data
/// (hmmlearn's `min_covar` default); it keeps a constant feature from giving a zero variance.
pub const MIN_COVARIANCE: f64 = 1e-3;

/// A hidden Markov model with one diagonal Gaussian per state.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianHmm {
    /// Number of states.
    pub states: usize,
    /// Number of features (values per observation).
    pub features: usize,
    /// Probability of starting in each state (`states`).
    pub start_prob: Vec<f64>,
    /// `states × states`, row-major: row `i` is the distribution of the state after `i`.
    pub transitions: Vec<f64>,
    /// `states × features`: the mean observation of each state.
    pub means: Vec<f64>,
    /// `states × features`: the variance of each feature in each state (the diagonal of its
    /// covariance), in the features' unit squared.
    pub variances: Vec<f64>,
}

impl GaussianHmm {
    /// A left-right model over `sequences` (each `frames × features`): it starts in state 0, and
    /// from state `i` moves to `i`, `i + 1` or `i + 2` (`skip`: so a sequence may pass a state
    /// by), with equal probabilities; all other transitions are zero and stay zero in training.
    /// Each state's mean is the average of the frames of its share of every sequence (the first
    /// `1 / states` of the frames to state 0, and so on); every state's variance is the variance
    /// of each feature over all frames plus [`MIN_COVARIANCE`].
    pub fn left_right(
        states: usize,
        features: usize,
        sequences: &[&[f64]],
    ) -> Result<GaussianHmm, HmmError> {
        if states == 0 || features == 0 {
            return Err(HmmError::Empty { states, features });
        }
        check_sequences(features, sequences)?;
        let mut start_prob = vec![0.0; states];
        start_prob[0] = 1.0;
        let mut transitions = vec![0.0; states * states];
        for i in 0..states {
            let reachable = (i..states.min(i + 3)).count() as f64;
            for j in i..states.min(i + 3) {
                transitions[i * states + j] = 1.0 / reachable;
            }
        }
        let means = segment_means(states, features, sequences);
        let variances = pooled_variances(features, sequences).repeat(states);
        let model = GaussianHmm {
            states,
            features,
            start_prob,
            transitions,
            means,
            variances,
        };
        model.check()?;
        Ok(model)
    }

    /// Check the shapes and that the probabilities and variances are valid.
    pub fn check(&self) -> Result<(), HmmError> {
        let (n, f) = (self.states, self.features);
        if n == 0 || f == 0 {
            return Err(HmmError::Empty {
                states: n,
                features: f,
            });
        }
        shape("start_prob", n, self.start_prob.len())?;
        shape("transitions", n * n, self.transitions.len())?;
        shape("means", n * f, self.means.len())?;
        shape("variances", n * f, self.variances.len())?;
        check_distribution("start_prob", 0, &self.start_prob)?;
        for (row, probs) in self.transitions.chunks(n).enumerate() {
            check_distribution("transitions", row, probs)?;
        }
        for (i, &v) in self.variances.iter().enumerate() {
            if !(v.is_finite() && v > 0.0) {
                return Err(HmmError::Covariance {
                    state: i / f,
                    feature: i % f,
                    value: v,
                });
            }
        }
        if let Some(i) = self.means.iter().position(|m| !m.is_finite()) {
            return Err(HmmError::NotFinite {
                sequence: 0,
                frame: i / f,
                feature: i % f,
                value: self.means[i],
            });
        }
        Ok(())
    }

    /// `frames × states`: the log density of each frame of `sequence` under each state's
    /// Gaussian.
    pub fn log_emissions(&self, sequence: &[f64]) -> Vec<f64> {
        let f = self.features;
        let log_norms: Vec<f64> = self
            .variances
            .chunks(f)
            .map(|v| {
                let log_det: f64 = v.iter().map(|&x| x.max(f64::MIN_POSITIVE).ln()).sum();
                -0.5 * (f as f64 * (2.0 * std::f64::consts::PI).ln() + log_det)
            })
            .collect();
        let mut out = Vec::with_capacity(sequence.len() / f * self.states);
        for frame in sequence.chunks(f) {
            for (s, log_norm) in log_norms.iter().enumerate() {
                let mean = &self.means[s * f..(s + 1) * f];
                let var = &self.variances[s * f..(s + 1) * f];
                let mahalanobis: f64 = frame
                    .iter()
                    .zip(mean)
                    .zip(var)
                    .map(|((x, m), v)| (x - m).powi(2) / v.max(f64::MIN_POSITIVE))
                    .sum();
                out.push(log_norm - 0.5 * mahalanobis);
            }
        }
        out
    }

    /// The natural logarithms of the start and transition probabilities (`ln 0 = -∞`).
    pub(crate) fn log_parameters(&self) -> (Vec<f64>, Vec<f64>) {
        let ln = |p: &f64| p.ln();
        (
            self.start_prob.iter().map(ln).collect(),
            self.transitions.iter().map(ln).collect(),
        )
    }

    /// The log-likelihood of one sequence (`frames × features`), summed over all state paths.
    pub fn score(&self, sequence: &[f64]) -> Result<f64, HmmError> {
        self.check()?;
        check_sequences(self.features, &[sequence])?;
        let log_b = self.log_emissions(sequence);
        Ok(self.forward(&log_b).0)
    }

    /// For each state, the states it can be reached from (a nonzero transition into it), in
    /// increasing order; a left-right model has at most three, so the recursions skip the zeros.
    pub(crate) fn predecessors(&self) -> Vec<Vec<usize>> {
        let n = self.states;
        (0..n)
            .map(|j| {
                (0..n)
                    .filter(|&i| self.transitions[i * n + j] > 0.0)
                    .collect()
            })
            .collect()
    }

    /// For each state, the states it can move to (a nonzero transition), in increasing order.
    pub(crate) fn successors(&self) -> Vec<Vec<usize>> {
        let n = self.states;
        (0..n)
            .map(|i| {
                (0..n)
                    .filter(|&j| self.transitions[i * n + j] > 0.0)
                    .collect()
            })
            .collect()
    }

    /// The forward lattice `ln α` (`frames × states`) of the log emissions `log_b`, and the
    /// sequence's log-likelihood.
    pub(crate) fn forward(&self, log_b: &[f64]) -> (f64, Vec<f64>) {
        let n = self.states;
        let (log_pi, log_a) = self.log_parameters();
        let from = self.predecessors();
        let frames = log_b.len() / n;
        let mut alpha = vec![0.0; log_b.len()];
        for s in 0..n {
            alpha[s] = log_pi[s] + log_b[s];
        }
        for t in 1..frames {
            let (done, rest) = alpha.split_at_mut(t * n);
            let prev = &done[(t - 1) * n..];
            for j in 0..n {
                let into = log_sum_exp(from[j].iter().map(|&i| prev[i] + log_a[i * n + j]));
                rest[j] = into + log_b[t * n + j];
            }
        }
        let log_prob = log_sum_exp(alpha[(frames - 1) * n..].iter().copied());
        (log_prob, alpha)
    }

    /// The backward lattice `ln β` (`frames × states`) of the log emissions `log_b`.
    pub(crate) fn backward(&self, log_b: &[f64]) -> Vec<f64> {
        let n = self.states;
        let (_, log_a) = self.log_parameters();
        let to = self.successors();
        let frames = log_b.len() / n;
        let mut beta = vec![0.0; log_b.len()];
        for t in (0..frames.saturating_sub(1)).rev() {
            let (head, tail) = beta.split_at_mut((t + 1) * n);
            let next = &tail[..n];
            let b_next = &log_b[(t + 1) * n..(t + 2) * n];
            for i in 0..n {
                head[t * n + i] = log_sum_exp(
                    to[i]
                        .iter()
                        .map(|&j| log_a[i * n + j] + b_next[j] + next[j]),
                );
            }
        }
        beta
    }
}

fn shape(what: &'static str, expected: usize, actual: usize) -> Result<(), HmmError> {
    if expected == actual {
        Ok(())
    } else {
        Err(HmmError::Shape {
            what,
            expected,
            actual,
        })
    }
}

/// Non-negative, finite and summing to 1 (within 1e-8, as numpy's `allclose` would accept).
fn check_distribution(what: &'static str, row: usize, probs: &[f64]) -> Result<(), HmmError> {
    let valid = probs.iter().all(|p| p.is_finite() && *p >= 0.0);
    if valid && (probs.iter().sum::<f64>() - 1.0).abs() <= 1e-8 {
        Ok(())
    } else {
        Err(HmmError::NotADistribution { what, row })
    }
}

/// Every sequence non-empty, a whole number of frames, all values finite.
pub(crate) fn check_sequences(features: usize, sequences: &[&[f64]]) -> Result<(), HmmError> {
    if sequences.is_empty() {
        return Err(HmmError::NoSequences);
    }
    for (k, seq) in sequences.iter().enumerate() {
        if seq.is_empty() {
            return Err(HmmError::NoFrames { sequence: k });
        }
        if seq.len() % features != 0 {
            return Err(HmmError::Shape {
                what: "sequence",
                expected: seq.len() / features * features + features,
                actual: seq.len(),
            });
        }
        if let Some(i) = seq.iter().position(|v| !v.is_finite()) {
            return Err(HmmError::NotFinite {
                sequence: k,
                frame: i / features,
                feature: i % features,
                value: seq[i],
            });
        }
    }
    Ok(())
}

/// Each state's mean over its equal share of the frames of every sequence; a state no frame falls
/// in (a sequence shorter than the model) takes the nearest earlier state's share.
fn segment_means(states: usize, features: usize, sequences: &[&[f64]]) -> Vec<f64> {
    let mut sums = vec![0.0; states * features];
    let mut counts = vec![0usize; states];
    for seq in sequences {
        let frames = seq.len() / features;
        for (t, frame) in seq.chunks(features).enumerate() {
            let s = (t * states / frames).min(states - 1);
            counts[s] += 1;
            for (sum, x) in sums[s * features..(s + 1) * features].iter_mut().zip(frame) {
                *sum += x;
            }
        }
    }
    let mut means = vec![0.0; states * features];
    let mut last = 0;
    for s in 0..states {
        let from = if counts[s] > 0 { s } else { last };
        last = from;
        let count = counts[from].max(1) as f64;
        for k in 0..features {
            means[s * features + k] = sums[from * features + k] / count;
        }
    }
    means
}

/// The variance of each feature over all frames (divided by frames − 1, as `numpy.cov`; 0 for a
/// single frame) plus [`MIN_COVARIANCE`].
fn pooled_variances(features: usize, sequences: &[&[f64]]) -> Vec<f64> {
    let frames: usize = sequences.iter().map(|s| s.len() / features).sum();
    let mut mean = vec![0.0; features];
    for frame in sequences.iter().flat_map(|s| s.chunks(features)) {
        for (m, x) in mean.iter_mut().zip(frame) {
            *m += x / frames as f64;
        }
    }
    let mut var = vec![0.0; features];
    for frame in sequences.iter().flat_map(|s| s.chunks(features)) {
        for ((v, x), m) in var.iter_mut().zip(frame).zip(&mean) {
            *v += (x - m).powi(2);
        }
    }
    let dof = frames.saturating_sub(1).max(1) as f64;
    var.iter().map(|v| v / dof + MIN_COVARIANCE).collect()
}
