//! Summary statistics every report uses (fit, retarget, handover timings), defined once.
//!
//! Quantiles interpolate linearly between the two nearest ranks (Hyndman & Fan type 7, the default
//! of numpy's `quantile` and R's `quantile`): for sorted `x` of length `n`, position
//! `q · (n − 1)`.
//!
//! ```
//! let v = [4.0, 1.0, 3.0, 2.0];
//! assert_eq!(mmm::stats::quantile(&v, 0.5), 2.5);
//! assert_eq!(mmm::stats::quantile(&v, 0.75), 3.25);
//! assert_eq!(mmm::stats::mean(&v), 2.5);
//! ```

/// The arithmetic mean; NaN for no values.
pub fn mean(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.iter().sum::<f64>() / values.len() as f64
}

/// The `q` quantile (0 ≤ q ≤ 1, clamped) of `values` in any order; NaN for no values.
pub fn quantile(values: &[f64], q: f64) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    quantile_sorted(&sorted, q)
}

/// [`quantile`] of values already sorted ascending (no copy).
pub fn quantile_sorted(sorted: &[f64], q: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        n => {
            let position = q.clamp(0.0, 1.0) * (n - 1) as f64;
            let (i, t) = (position.floor() as usize, position.fract());
            let j = (i + 1).min(n - 1);
            sorted[i] * (1.0 - t) + sorted[j] * t
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_between_ranks() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile_sorted(&v, 0.0), 1.0);
        assert_eq!(quantile_sorted(&v, 0.5), 2.5);
        assert_eq!(quantile_sorted(&v, 1.0), 4.0);
        assert_eq!(quantile(&[3.0], 0.95), 3.0);
        assert!(quantile(&[], 0.5).is_nan());
        assert!(mean(&[]).is_nan());
    }
}
