//! The Gaussian bases of the forcing term, placed in phase.

use super::canonical::phase;

/// Exponents above this are negligible bases (see [`Basis::active_regressors`]).
pub const NEGLIGIBLE: f64 = 50.0;

/// N Gaussian bases ψᵢ(z) = exp(−hᵢ(z − cᵢ)²) over the phase.
#[derive(Debug, Clone, PartialEq)]
pub struct Basis {
    /// Centres cᵢ: the phase at N instants equally spaced over the duration (1 down to z_end).
    pub centres: Vec<f64>,
    /// Widths hᵢ: each basis falls to the overlap at the next centre; the last repeats the one
    /// before.
    pub widths: Vec<f64>,
}

impl Basis {
    /// `count` (≥ 2) bases for a canonical system with constant `alpha_z`, overlapping at
    /// `overlap`. The placement does not depend on the duration: the centres sit at the phase
    /// of times i/(N−1) of a unit duration.
    pub fn new(count: usize, alpha_z: f64, overlap: f64) -> Basis {
        let centres: Vec<f64> = (0..count)
            .map(|i| phase(i as f64 / (count - 1) as f64, alpha_z, 1.0))
            .collect();
        let log_overlap = -overlap.ln();
        let mut widths: Vec<f64> = centres
            .windows(2)
            .map(|pair| log_overlap / (pair[1] - pair[0]).powi(2))
            .collect();
        widths.push(widths[widths.len() - 1]);
        Basis { centres, widths }
    }

    /// Number of bases.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// Always false: a basis has at least two functions.
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// The regressors of phase `z` into `row`: z·ψᵢ(z)/Σψ.
    pub fn regressors(&self, z: f64, row: &mut [f64]) {
        let mut sum = 0.0;
        for ((r, c), h) in row.iter_mut().zip(&self.centres).zip(&self.widths) {
            *r = (-h * (z - c).powi(2)).exp();
            sum += *r;
        }
        for r in row.iter_mut() {
            *r *= z / sum;
        }
    }

    /// [`Self::regressors`] for reproduction: bases whose exponent is below −50
    /// (ψ < 2e-22, a relative 1e-21 of the nearest basis, which overlaps its neighbours at the
    /// overlap value) are set to zero without evaluating them. Returns the range of the others
    /// (contiguous: the centres fall monotonically), the only ones a weighted sum needs.
    pub fn active_regressors(&self, z: f64, row: &mut [f64]) -> std::ops::Range<usize> {
        let (mut first, mut last, mut sum) = (usize::MAX, 0, 0.0);
        for (i, (c, h)) in self.centres.iter().zip(&self.widths).enumerate() {
            let exponent = h * (z - c).powi(2);
            if exponent > NEGLIGIBLE {
                row[i] = 0.0;
                continue;
            }
            row[i] = (-exponent).exp();
            sum += row[i];
            first = first.min(i);
            last = i;
        }
        if first == usize::MAX {
            // Far outside every basis (cannot happen for a phase in (0, 1]): the full formula.
            self.regressors(z, row);
            return 0..row.len();
        }
        for r in &mut row[first..=last] {
            *r *= z / sum;
        }
        first..last + 1
    }

    /// The forcing term f(z) = z·Σψᵢwᵢ/Σψᵢ of `weights`, using `scratch` (one per basis).
    pub fn forcing(&self, z: f64, weights: &[f64], scratch: &mut [f64]) -> f64 {
        self.regressors(z, scratch);
        scratch.iter().zip(weights).map(|(r, w)| r * w).sum()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::dmp::phase_constant;

    #[test]
    fn neighbours_overlap_at_the_given_value() {
        let basis = Basis::new(10, phase_constant(0.01), 0.8);
        assert_eq!(basis.centres[0], 1.0);
        assert!((basis.centres[9] - 0.01).abs() < 1e-15);
        for i in 0..9 {
            let d = basis.centres[i + 1] - basis.centres[i];
            let at_next = (-basis.widths[i] * d * d).exp();
            assert!((at_next - 0.8).abs() < 1e-12);
        }
        assert_eq!(basis.widths[9], basis.widths[8]);
    }

    #[test]
    fn active_regressors_are_the_regressors() {
        let basis = Basis::new(40, phase_constant(0.01), 0.8);
        let (mut all, mut active) = (vec![0.0; 40], vec![0.0; 40]);
        for k in 0..=100 {
            let z = 0.005 + k as f64 * 0.01;
            basis.regressors(z, &mut all);
            let range = basis.active_regressors(z, &mut active);
            assert!(active[..range.start].iter().all(|r| *r == 0.0));
            for i in 0..40 {
                assert!((all[i] - active[i]).abs() < 1e-20, "{z} {i}");
            }
        }
    }

    #[test]
    fn regressors_sum_to_the_phase() {
        let basis = Basis::new(7, phase_constant(0.01), 0.8);
        let mut row = vec![0.0; 7];
        basis.regressors(0.3, &mut row);
        assert!((row.iter().sum::<f64>() - 0.3).abs() < 1e-12);
    }
}
