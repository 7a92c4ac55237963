//! The most likely state path of a sequence (Viterbi, in log space).

use super::model::check_sequences;
use super::{arg_max, GaussianHmm, HmmError};

impl GaussianHmm {
    /// The most likely state of each frame of `sequence` (`frames × features`) and the log
    /// probability of that path. Ties go to the lowest state, as in hmmlearn.
    pub fn viterbi(&self, sequence: &[f64]) -> Result<(f64, Vec<usize>), HmmError> {
        self.check()?;
        check_sequences(self.features, &[sequence])?;
        let n = self.states;
        let (log_pi, log_a) = self.log_parameters();
        let log_b = self.log_emissions(sequence);
        let frames = log_b.len() / n;
        let mut delta = vec![0.0; log_b.len()];
        for s in 0..n {
            delta[s] = log_pi[s] + log_b[s];
        }
        let from = self.predecessors();
        for t in 1..frames {
            for j in 0..n {
                let best = from[j]
                    .iter()
                    .map(|&i| delta[(t - 1) * n + i] + log_a[i * n + j])
                    .fold(f64::NEG_INFINITY, f64::max);
                delta[t * n + j] = best + log_b[t * n + j];
            }
        }
        let mut path = vec![0; frames];
        let last = &delta[(frames - 1) * n..];
        path[frames - 1] = arg_max(last.iter().copied());
        let log_prob = last[path[frames - 1]];
        for t in (0..frames - 1).rev() {
            let to = path[t + 1];
            path[t] = arg_max((0..n).map(|i| delta[t * n + i] + log_a[i * n + to]));
        }
        Ok((log_prob, path))
    }
}
