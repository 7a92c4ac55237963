//! Key points of one demonstration: local extrema of its speed and maxima of its curvature in
//! channel space.
//!
//! The channels (joint angles in rad, or marker coordinates in mm) are smoothed by a centred
//! moving average over ±[`DetectOptions::smoothing_s`]; velocity and acceleration are central
//! differences of the smoothed channels (one-sided at the ends), the speed is the norm of the
//! velocity over all channels, the curvature `κ = √(|v|²|a|² − (v·a)²) / |v|³`. A frame is a key
//! point when, within ±[`DetectOptions::window_s`],
//! - its speed is the largest and at least [`DetectOptions::min_speed_share`] of the motion's
//!   peak speed (a fast phase), or
//! - its speed is the smallest and below [`DetectOptions::pause_speed_share`] of the peak (a
//!   pause or reversal), or
//! - its curvature is the largest and its speed at least `min_speed_share` of the peak (a
//!   turn; curvature at rest is noise).
//!
//! The thresholds are shares of the peak speed, so they hold for any unit. The first and the last
//! frames are always key points; of key points closer than [`DetectOptions::min_spacing_s`] the
//! earlier is kept (the last frame wins over one close before it).

/// Thresholds of the key-point detector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectOptions {
    /// Half width of the moving average before differentiating (s).
    pub smoothing_s: f64,
    /// Half width of the window an extremum must dominate (s).
    pub window_s: f64,
    /// Speed maxima and curvature maxima count from this share of the peak speed.
    pub min_speed_share: f64,
    /// Speed minima count below this share of the peak speed.
    pub pause_speed_share: f64,
    /// Key points closer than this are merged (s).
    pub min_spacing_s: f64,
}

impl Default for DetectOptions {
    /// Smoothing ±0.05 s, window ±0.1 s, 10 % and 50 % of the peak speed, 0.1 s spacing.
    fn default() -> DetectOptions {
        DetectOptions {
            smoothing_s: 0.05,
            window_s: 0.1,
            min_speed_share: 0.1,
            pause_speed_share: 0.5,
            min_spacing_s: 0.1,
        }
    }
}

/// The key frames of a demonstration (`frames × channels`, at `times_s`), sorted, first and last
/// frame included.
pub fn key_frames(times_s: &[f64], values: &[f64], options: &DetectOptions) -> Vec<usize> {
    let frames = times_s.len();
    if frames < 3 {
        return (0..frames).collect();
    }
    let channels = values.len() / frames;
    let dt = median_step(times_s);
    let frames_of = |s: f64| ((s / dt).round() as usize).max(1);
    let velocity = smoothed_velocity(times_s, values, options);
    let acceleration = derivative(&velocity, channels, times_s);
    let speed: Vec<f64> = velocity.chunks(channels).map(norm).collect();
    let peak = speed.iter().copied().fold(0.0, f64::max);
    let moving = |t: usize| speed[t] >= options.min_speed_share * peak && peak > 0.0;
    let curvature: Vec<f64> = (0..frames)
        .map(|t| {
            if !moving(t) {
                return 0.0;
            }
            let v = &velocity[t * channels..(t + 1) * channels];
            let a = &acceleration[t * channels..(t + 1) * channels];
            let (vv, aa, va) = (dot(v, v), dot(a, a), dot(v, a));
            (vv * aa - va * va).max(0.0).sqrt() / vv.powf(1.5)
        })
        .collect();
    let w = frames_of(options.window_s);
    let mut keys = vec![0, frames - 1];
    for t in 1..frames - 1 {
        let fast = moving(t) && is_peak(&speed, t, w, |a, b| a > b);
        let pause =
            speed[t] < options.pause_speed_share * peak && is_peak(&speed, t, w, |a, b| a < b);
        let turn = curvature[t] > 0.0 && is_peak(&curvature, t, w, |a, b| a > b);
        if fast || pause || turn {
            keys.push(t);
        }
    }
    keys.sort_unstable();
    thin(&keys, times_s, options.min_spacing_s)
}

/// `frames × channels`: the velocity (channel unit per s) of the channels smoothed over
/// ±[`DetectOptions::smoothing_s`], by central differences (one-sided at the ends).
pub fn smoothed_velocity(times_s: &[f64], values: &[f64], options: &DetectOptions) -> Vec<f64> {
    let frames = times_s.len();
    if frames < 2 {
        return vec![0.0; values.len()];
    }
    let channels = values.len() / frames;
    let half = ((options.smoothing_s / median_step(times_s)).round() as usize).max(1);
    let smooth = moving_average(values, channels, half);
    derivative(&smooth, channels, times_s)
}

/// `values[t]` beats its predecessor and no value within ±`w` beats it (`better(a, b)`: a beats
/// b), so a plateau counts once, at its start.
fn is_peak(values: &[f64], t: usize, w: usize, better: impl Fn(f64, f64) -> bool) -> bool {
    let from = t.saturating_sub(w);
    let to = (t + w).min(values.len() - 1);
    better(values[t], values[t - 1]) && (from..=to).all(|u| !better(values[u], values[t]))
}

/// Drop key frames closer than `spacing_s` to the previous kept one; the last frame is kept and
/// replaces a kept frame too close before it.
fn thin(keys: &[usize], times_s: &[f64], spacing_s: f64) -> Vec<usize> {
    let last = times_s.len() - 1;
    let mut kept: Vec<usize> = Vec::new();
    for &k in keys {
        match kept.last() {
            Some(&p) if times_s[k] - times_s[p] < spacing_s => {
                if k == last && p != 0 {
                    kept.pop();
                    kept.push(k);
                }
            }
            _ => kept.push(k),
        }
    }
    if kept.last() != Some(&last) {
        kept.push(last);
    }
    kept
}

/// The median time between frames (s).
fn median_step(times_s: &[f64]) -> f64 {
    let mut steps: Vec<f64> = times_s.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    steps[steps.len() / 2].max(f64::MIN_POSITIVE)
}

/// Centred moving average over ±`half` frames (shorter at the ends).
fn moving_average(values: &[f64], channels: usize, half: usize) -> Vec<f64> {
    let frames = values.len() / channels;
    let mut out = vec![0.0; values.len()];
    for t in 0..frames {
        let (from, to) = (t.saturating_sub(half), (t + half).min(frames - 1));
        let count = (to - from + 1) as f64;
        for c in 0..channels {
            let sum: f64 = (from..=to).map(|u| values[u * channels + c]).sum();
            out[t * channels + c] = sum / count;
        }
    }
    out
}

/// Central differences over `times_s` (one-sided at the ends).
fn derivative(values: &[f64], channels: usize, times_s: &[f64]) -> Vec<f64> {
    let frames = times_s.len();
    let mut out = vec![0.0; values.len()];
    for t in 0..frames {
        let (a, b) = (t.saturating_sub(1), (t + 1).min(frames - 1));
        let dt = times_s[b] - times_s[a];
        for c in 0..channels {
            out[t * channels + c] = (values[b * channels + c] - values[a * channels + c]) / dt;
        }
    }
    out
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reaching_motion_has_its_start_peak_and_end() {
        // Minimum-jerk-like 0 → 1 over 1 s at 100 Hz: one speed peak in the middle.
        let times: Vec<f64> = (0..=100).map(|i| i as f64 / 100.0).collect();
        let values: Vec<f64> = times
            .iter()
            .map(|t| 10.0 * t.powi(3) - 15.0 * t.powi(4) + 6.0 * t.powi(5))
            .collect();
        let keys = key_frames(&times, &values, &DetectOptions::default());
        assert_eq!(keys.first(), Some(&0));
        assert_eq!(keys.last(), Some(&100));
        assert!(keys.iter().any(|&k| (45..=55).contains(&k)), "{keys:?}");
    }

    #[test]
    fn a_circle_turns_and_a_pause_is_found() {
        // Two channels: a quarter circle, a pause of 0.5 s, another quarter circle.
        let mut times = Vec::new();
        let mut values = Vec::new();
        for i in 0..=300 {
            let t = i as f64 / 100.0;
            let phase = if t < 1.0 {
                t
            } else if t < 1.5 {
                1.0
            } else {
                (t - 0.5).min(2.0)
            };
            let angle = phase * std::f64::consts::FRAC_PI_2;
            times.push(t);
            values.extend([angle.cos(), angle.sin()]);
        }
        let keys = key_frames(&times, &values, &DetectOptions::default());
        assert!(keys.iter().any(|&k| (95..=160).contains(&k)), "{keys:?}");
        assert!(keys
            .windows(2)
            .all(|w| times[w[1]] - times[w[0]] >= 0.1 - 1e-9));
    }
}
