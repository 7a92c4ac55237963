//! The generalised motion: monotone cubic Hermite interpolation through the common key points.

use super::CommonKeyPoints;

impl CommonKeyPoints {
    /// The anchors of the generalised motion: `(time_s, values)` of the averaged first frame, the
    /// common key points strictly inside the motion, and the averaged last frame; times strictly
    /// increasing (a key point within 1 µs of the previous anchor is left out).
    pub fn anchors(&self) -> Vec<(f64, Vec<f64>)> {
        let mut anchors = vec![(0.0, self.start_values.clone())];
        for point in &self.common {
            let previous = anchors.last().map_or(0.0, |a| a.0);
            if point.time_s > previous + 1e-6 && point.time_s < self.duration_s - 1e-6 {
                anchors.push((point.time_s, point.values.clone()));
            }
        }
        anchors.push((self.duration_s.max(1e-6), self.end_values.clone()));
        anchors
    }

    /// The generalised motion at the demonstrations' mean frame interval, from 0 to the mean
    /// duration: its times (s) and `frames × channels` values.
    pub fn reproduce(&self) -> (Vec<f64>, Vec<f64>) {
        let step = self.frame_interval_s.max(1e-6);
        let frames = (self.duration_s / step).round() as usize + 1;
        let times: Vec<f64> = (0..frames)
            .map(|i| (i as f64 * step).min(self.duration_s))
            .collect();
        let values = self.reproduce_at(&times);
        (times, values)
    }

    /// The generalised motion at `times_s` (clamped to the motion's span): `frames × channels`.
    pub fn reproduce_at(&self, times_s: &[f64]) -> Vec<f64> {
        let anchors = self.anchors();
        let knots: Vec<f64> = anchors.iter().map(|a| a.0).collect();
        let mut out = vec![0.0; times_s.len() * self.channels];
        for c in 0..self.channels {
            let ys: Vec<f64> = anchors.iter().map(|a| a.1[c]).collect();
            let slopes = monotone_slopes(&knots, &ys);
            for (i, &t) in times_s.iter().enumerate() {
                out[i * self.channels + c] = hermite(&knots, &ys, &slopes, t);
            }
        }
        out
    }
}

/// Fritsch–Carlson slopes: zero at a local extremum of the data, the weighted harmonic mean of
/// the neighbouring secants elsewhere; one-sided secants at the ends.
fn monotone_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let secants: Vec<f64> = (0..n - 1)
        .map(|i| (y[i + 1] - y[i]) / (x[i + 1] - x[i]))
        .collect();
    let mut m = vec![0.0; n];
    m[0] = secants[0];
    m[n - 1] = secants[n - 2];
    for i in 1..n - 1 {
        let (a, b) = (secants[i - 1], secants[i]);
        if a * b > 0.0 {
            let (h0, h1) = (x[i] - x[i - 1], x[i + 1] - x[i]);
            let (w0, w1) = (2.0 * h1 + h0, h1 + 2.0 * h0);
            m[i] = (w0 + w1) / (w0 / a + w1 / b);
        }
    }
    for (i, s) in secants.iter().enumerate() {
        if *s == 0.0 {
            m[i] = 0.0;
            m[i + 1] = 0.0;
        }
    }
    m
}

/// The cubic Hermite curve through `(x, y)` with slopes `m`, at `t` (clamped to the knots).
fn hermite(x: &[f64], y: &[f64], m: &[f64], t: f64) -> f64 {
    let n = x.len();
    let t = t.clamp(x[0], x[n - 1]);
    let i = x.partition_point(|&k| k <= t).clamp(1, n - 1) - 1;
    let h = x[i + 1] - x[i];
    let s = (t - x[i]) / h;
    let (s2, s3) = (s * s, s * s * s);
    (2.0 * s3 - 3.0 * s2 + 1.0) * y[i]
        + (s3 - 2.0 * s2 + s) * h * m[i]
        + (-2.0 * s3 + 3.0 * s2) * y[i + 1]
        + (s3 - s2) * h * m[i + 1]
}

/// The RMS difference of two motions (`frames × channels` at their times) after normalising
/// both to their own duration and sampling `samples` equally spaced instants by linear
/// interpolation: the distance of two executions of one action, whatever their speed.
pub fn time_normalised_rms(
    a: (&[f64], &[f64]),
    b: (&[f64], &[f64]),
    channels: usize,
    samples: usize,
) -> f64 {
    let (ra, rb) = (
        resample(a, channels, samples),
        resample(b, channels, samples),
    );
    let sum: f64 = ra.iter().zip(&rb).map(|(x, y)| (x - y).powi(2)).sum();
    (sum / ra.len().max(1) as f64).sqrt()
}

/// `samples × channels`: linear interpolation at `samples` instants from the first to the last
/// time.
fn resample((times, values): (&[f64], &[f64]), channels: usize, samples: usize) -> Vec<f64> {
    let n = times.len();
    let (t0, t1) = (times[0], times[n - 1]);
    let mut out = Vec::with_capacity(samples * channels);
    for k in 0..samples {
        let t = t0 + (t1 - t0) * k as f64 / (samples.max(2) - 1) as f64;
        let i = times.partition_point(|&x| x <= t).clamp(1, n.max(2) - 1) - 1;
        let j = (i + 1).min(n - 1);
        let span = times[j] - times[i];
        let w = if span > 0.0 {
            (t - times[i]) / span
        } else {
            0.0
        };
        for c in 0..channels {
            out.push(values[i * channels + c] * (1.0 - w) + values[j * channels + c] * w);
        }
    }
    out
}
