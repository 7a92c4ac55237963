//! Per-trial error records and their summaries: mean of per-trial RMSEs and pooled RMSE, over all
//! frames and over the last half of each trial, bootstrap 95 % intervals over trials (the same
//! resamples for every method, so differences between methods are paired), per-group figures.

use serde::{Deserialize, Serialize};

/// One trial's squared errors under one method.
#[derive(Debug, Clone, Default)]
pub(super) struct TrialErrors {
    /// Σ squared error over all frames, m², and the frame count.
    pub all: (f64, usize),
    /// The same over the last 50 % of the frames.
    pub last_half: (f64, usize),
    /// Mean squared error over the last 0.5 s, m².
    pub last_0_5s_m2: f64,
}

impl TrialErrors {
    /// Errors of a trial from its per-frame squared errors (m²) and frame times (s).
    pub fn of(sq: &[f64], times_s: &[f64]) -> TrialErrors {
        let n = sq.len();
        let end = times_s.last().copied().unwrap_or(0.0);
        let tail: Vec<f64> = (0..n)
            .filter(|&i| times_s[i] >= end - 0.5 - 1e-9)
            .map(|i| sq[i])
            .collect();
        let half = &sq[n / 2..];
        TrialErrors {
            all: (sq.iter().sum(), n),
            last_half: (half.iter().sum(), half.len()),
            last_0_5s_m2: tail.iter().sum::<f64>() / tail.len().max(1) as f64,
        }
    }
}

/// A figure with its bootstrap 95 % interval, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// The figure on all trials, mm.
    pub mm: f64,
    /// 2.5th percentile over the bootstrap resamples of trials, mm.
    pub lo_mm: f64,
    /// 97.5th percentile, mm.
    pub hi_mm: f64,
}

impl Interval {
    /// Half the interval's width, mm.
    pub fn half_width_mm(&self) -> f64 {
        0.5 * (self.hi_mm - self.lo_mm)
    }
}

/// The four error figures of a set of trials, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Figures {
    /// Mean over trials of each trial's RMSE.
    pub trial_rmse: Interval,
    /// RMS over all frames of all trials (pooled).
    pub pooled_rmse: Interval,
    /// Mean over trials of the RMSE over each trial's last 50 % of frames.
    pub last_half_trial_rmse: Interval,
    /// Pooled RMSE over the last 50 % of each trial.
    pub last_half_pooled_rmse: Interval,
}

/// How the intervals were drawn.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Bootstrap {
    /// Resamples of the trials (with replacement).
    pub resamples: usize,
    /// Seed of the resampling (splitmix64).
    pub seed: u64,
}

/// Trial indices of each resample, drawn once and shared by every method.
pub(super) fn resamples(trials: usize, b: &Bootstrap) -> Vec<Vec<usize>> {
    let mut state = b.seed;
    let mut next = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    (0..b.resamples)
        .map(|_| {
            (0..trials)
                .map(|_| (next() % trials.max(1) as u64) as usize)
                .collect()
        })
        .collect()
}

/// The four statistics (mm) of the trials `idx` of `errors`.
fn statistics(errors: &[TrialErrors], idx: &[usize]) -> [f64; 4] {
    let per_trial = |part: fn(&TrialErrors) -> (f64, usize)| {
        let (mut mean, mut sum, mut n) = (0.0, 0.0, 0usize);
        for &i in idx {
            let (s, k) = part(&errors[i]);
            mean += (s / k.max(1) as f64).sqrt();
            sum += s;
            n += k;
        }
        let trials = idx.len().max(1) as f64;
        [mean / trials * 1e3, (sum / n.max(1) as f64).sqrt() * 1e3]
    };
    let [a, b] = per_trial(|e| e.all);
    let [c, d] = per_trial(|e| e.last_half);
    [a, b, c, d]
}

/// Figures of `errors` with intervals over `draws` (resamples of indices into `errors`).
pub(super) fn figures(errors: &[TrialErrors], draws: &[Vec<usize>]) -> Figures {
    let all: Vec<usize> = (0..errors.len()).collect();
    let point = statistics(errors, &all);
    let samples: Vec<[f64; 4]> = draws.iter().map(|d| statistics(errors, d)).collect();
    let interval = |s: usize| {
        let mut v: Vec<f64> = samples.iter().map(|x| x[s]).collect();
        v.sort_by(f64::total_cmp);
        Interval {
            mm: point[s],
            lo_mm: quantile(&v, 0.025).unwrap_or(point[s]),
            hi_mm: quantile(&v, 0.975).unwrap_or(point[s]),
        }
    };
    Figures {
        trial_rmse: interval(0),
        pooled_rmse: interval(1),
        last_half_trial_rmse: interval(2),
        last_half_pooled_rmse: interval(3),
    }
}

/// Mean per-trial RMSE of `a` minus that of `b` (same trials), mm, with its paired interval.
pub(super) fn difference(a: &[TrialErrors], b: &[TrialErrors], draws: &[Vec<usize>]) -> Interval {
    let all: Vec<usize> = (0..a.len()).collect();
    let diff = |idx: &[usize]| statistics(a, idx)[0] - statistics(b, idx)[0];
    let mut v: Vec<f64> = draws.iter().map(|d| diff(d)).collect();
    v.sort_by(f64::total_cmp);
    let mm = diff(&all);
    Interval {
        mm,
        lo_mm: quantile(&v, 0.025).unwrap_or(mm),
        hi_mm: quantile(&v, 0.975).unwrap_or(mm),
    }
}

/// Linear-interpolated quantile of sorted `v`.
fn quantile(v: &[f64], q: f64) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let x = q * (v.len() - 1) as f64;
    let i = x.floor() as usize;
    let j = (i + 1).min(v.len() - 1);
    Some(v[i] + (x - i as f64) * (v[j] - v[i]))
}

/// Mean per-trial RMSE (mm) of the trials `idx`.
pub(super) fn trial_rmse_mm(errors: &[TrialErrors], idx: &[usize]) -> f64 {
    statistics(errors, idx)[0]
}

/// Pooled RMSE (mm) of the trials `idx`.
pub(super) fn pooled_rmse_mm(errors: &[TrialErrors], idx: &[usize]) -> f64 {
    statistics(errors, idx)[1]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_trial_and_pooled_differ_as_defined() {
        // Trial 1: 2 frames of 1 mm error; trial 2: 2 frames of 3 mm.
        let t = |e: f64| TrialErrors::of(&[e * e, e * e], &[0.0, 0.1]);
        let errors = [t(1e-3), t(3e-3)];
        let [mean, pooled, half, _] = statistics(&errors, &[0, 1]);
        assert!((mean - 2.0).abs() < 1e-9 && (half - 2.0).abs() < 1e-9);
        assert!((pooled - 5f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn resamples_are_reproducible_and_in_range() {
        let b = Bootstrap {
            resamples: 5,
            seed: 7,
        };
        let r = resamples(10, &b);
        assert_eq!(r, resamples(10, &b));
        assert!(r.iter().flatten().all(|&i| i < 10));
        assert_ne!(r[0], r[1]);
    }
}
