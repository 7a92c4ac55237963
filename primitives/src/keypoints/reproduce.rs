//! The generalised motion: cubic Hermite interpolation through the common key points, with their
//! averaged velocities as slopes, limited so that the curve does not overshoot.

use super::CommonKeyPoints;

impl CommonKeyPoints {
    /// The anchors of the generalised motion: the averaged first frame, the common key points
    /// strictly inside the motion, and the averaged last frame; times strictly increasing (a key
    /// point within 1 µs of the previous anchor is left out).
    pub fn anchors(&self) -> Vec<Anchor> {
        let mut anchors = vec![Anchor {
            time_s: 0.0,
            values: self.start_values.clone(),
            velocities: self.start_velocities.clone(),
        }];
        for point in &self.common {
            let previous = anchors.last().map_or(0.0, |a| a.time_s);
            if point.time_s > previous + 1e-6 && point.time_s < self.duration_s - 1e-6 {
                anchors.push(Anchor {
                    time_s: point.time_s,
                    values: point.values.clone(),
                    velocities: point.velocities.clone(),
                });
            }
        }
        anchors.push(Anchor {
            time_s: self.duration_s.max(1e-6),
            values: self.end_values.clone(),
            velocities: self.end_velocities.clone(),
        });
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
        let knots: Vec<f64> = anchors.iter().map(|a| a.time_s).collect();
        let mut out = vec![0.0; times_s.len() * self.channels];
        for c in 0..self.channels {
            let ys: Vec<f64> = anchors.iter().map(|a| a.values[c]).collect();
            let velocities: Vec<f64> = anchors.iter().map(|a| a.velocities[c]).collect();
            let slopes = limit_slopes(&knots, &ys, velocities);
            for (i, &t) in times_s.iter().enumerate() {
                out[i * self.channels + c] = hermite(&knots, &ys, &slopes, t);
            }
        }
        out
    }
}

/// A point the generalised motion passes through.
#[derive(Debug, Clone, PartialEq)]
pub struct Anchor {
    /// Time from the start (s).
    pub time_s: f64,
    /// Channel values.
    pub values: Vec<f64>,
    /// Channel velocities (unit per s).
    pub velocities: Vec<f64>,
}

/// The averaged velocities as slopes, limited as Fritsch and Carlson limit theirs so that the
/// curve does not overshoot the key points: zero where the data has an extremum or a flat
/// interval, zero where a slope points against its interval's secant, and scaled down where
/// the two slopes of an interval exceed three times its secant (in the α² + β² ≤ 9 sense).
fn limit_slopes(x: &[f64], y: &[f64], mut m: Vec<f64>) -> Vec<f64> {
    let n = x.len();
    let secants: Vec<f64> = (0..n - 1)
        .map(|i| (y[i + 1] - y[i]) / (x[i + 1] - x[i]))
        .collect();
    for i in 1..n - 1 {
        if secants[i - 1] * secants[i] <= 0.0 {
            m[i] = 0.0;
        }
    }
    for (i, &d) in secants.iter().enumerate() {
        if d == 0.0 {
            m[i] = 0.0;
            m[i + 1] = 0.0;
            continue;
        }
        let (a, b) = (m[i] / d, m[i + 1] / d);
        if a < 0.0 {
            m[i] = 0.0;
        }
        if b < 0.0 {
            m[i + 1] = 0.0;
        }
        let (a, b) = (m[i] / d, m[i + 1] / d);
        let r = a.hypot(b);
        if r > 3.0 {
            m[i] *= 3.0 / r;
            m[i + 1] *= 3.0 / r;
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
