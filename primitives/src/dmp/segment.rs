//! Segmentation of a motion into point-to-point primitives at its velocity minima (see
//! [`segment`]).

use mmm::Warning;
use serde_json::Value;

use super::{learn, Demonstration, DmpError, Parameters, Primitive};

/// The thresholds of [`segment`] (see there).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentOptions {
    /// A cut's smoothed speed is below this fraction of the peak.
    pub speed_fraction: f64,
    /// The shortest segment, s.
    pub min_duration_s: f64,
    /// Width of the moving average over the speed, s.
    pub smoothing_s: f64,
}

impl Default for SegmentOptions {
    fn default() -> SegmentOptions {
        SegmentOptions {
            speed_fraction: 0.2,
            min_duration_s: 0.25,
            smoothing_s: 0.1,
        }
    }
}

/// One point-to-point segment and its primitive.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// First frame of the demonstration in the segment.
    pub start_frame: usize,
    /// Last frame (inclusive; the next segment's first).
    pub end_frame: usize,
    /// Time of the first frame, s.
    pub start_s: f64,
    /// Time of the last frame, s.
    pub end_s: f64,
    /// The segment's primitive (its time runs from 0).
    pub primitive: Primitive,
}

/// A motion split into segments (the content of a segments file).
#[derive(Debug, Clone, PartialEq)]
pub struct Segmentation {
    /// The thresholds used.
    pub options: SegmentOptions,
    /// The segments in time order.
    pub segments: Vec<Segment>,
    /// Where the motion came from (free JSON object), written as `source`.
    pub source: Option<Value>,
}

/// Split `demo` at its velocity minima and learn one primitive per segment.
///
/// Each channel's velocity (central differences) is divided by that channel's peak absolute
/// velocity, so joints in rad/s and markers in mm/s weigh the same and a still channel weighs
/// nothing; the speed of a frame is the Euclidean norm over the channels, smoothed by a centred
/// moving average of `smoothing_s` (0.1 s). A frame is a cut when its smoothed speed is a local
/// minimum below `speed_fraction` (0.2) of the peak smoothed speed: the channels stop or turn
/// there together (for a single channel, a velocity zero crossing is exactly such a minimum).
/// Cuts closer than `min_duration_s` (0.25 s) to the previous cut or to the end are dropped, the
/// slower of two kept. Every segment, from one cut to the next (the cut frame belongs to both),
/// is learned as a primitive of its own.
pub fn segment(
    demo: &Demonstration,
    parameters: &Parameters,
    options: &SegmentOptions,
) -> Result<(Segmentation, Vec<Warning>), DmpError> {
    // Checks the demonstration (frames, NaN) before anything is cut.
    learn(std::slice::from_ref(demo), parameters)?;
    let cuts = cut_frames(demo, options);
    let mut segments = Vec::new();
    let mut warnings = Vec::new();
    for pair in cuts.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let part = slice(demo, a, b);
        let learned = learn(&[part], parameters)?;
        warnings.extend(learned.warnings.into_iter().map(|w| {
            let place = format!("segment {}", segments.len());
            w.at(place)
        }));
        segments.push(Segment {
            start_frame: a,
            end_frame: b,
            start_s: demo.times_s[a],
            end_s: demo.times_s[b],
            primitive: learned.primitive,
        });
    }
    Ok((
        Segmentation {
            options: *options,
            segments,
            source: None,
        },
        warnings,
    ))
}

/// Frames a..=b of the demonstration, times shifted to start at 0.
fn slice(demo: &Demonstration, a: usize, b: usize) -> Demonstration {
    let width = demo.channels.len();
    let t0 = demo.times_s[a];
    Demonstration {
        channels: demo.channels.clone(),
        times_s: demo.times_s[a..=b].iter().map(|t| t - t0).collect(),
        values: demo.values[a * width..(b + 1) * width].to_vec(),
    }
}

/// The segment boundaries: frame 0, the cuts, the last frame.
fn cut_frames(demo: &Demonstration, options: &SegmentOptions) -> Vec<usize> {
    let n = demo.frames();
    let speed = smoothed_speed(demo, options.smoothing_s);
    let peak = speed.iter().copied().fold(0.0, f64::max);
    let threshold = options.speed_fraction * peak;
    let times = &demo.times_s;
    let mut cuts = vec![0];
    for i in 1..n - 1 {
        let minimum = speed[i] <= speed[i - 1] && speed[i] < speed[i + 1];
        if !minimum || speed[i] >= threshold || times[n - 1] - times[i] < options.min_duration_s {
            continue;
        }
        let last = cuts[cuts.len() - 1];
        if times[i] - times[last] >= options.min_duration_s {
            cuts.push(i);
        } else if last != 0 && speed[i] < speed[last] {
            let k = cuts.len() - 1;
            cuts[k] = i;
        }
    }
    cuts.push(n - 1);
    cuts
}

/// The normalised speed of each frame, smoothed (see [`segment`]).
fn smoothed_speed(demo: &Demonstration, smoothing_s: f64) -> Vec<f64> {
    let n = demo.frames();
    let mut squared = vec![0.0; n];
    for c in 0..demo.channels.len() {
        let y = demo.column(c);
        let velocity: Vec<f64> = (0..n)
            .map(|i| {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
                (y[b] - y[a]) / (demo.times_s[b] - demo.times_s[a])
            })
            .collect();
        let peak = velocity.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        if peak > 0.0 {
            for (s, v) in squared.iter_mut().zip(&velocity) {
                *s += (v / peak).powi(2);
            }
        }
    }
    let speed: Vec<f64> = squared.iter().map(|s| s.sqrt()).collect();
    let rate = (n - 1) as f64 / (demo.times_s[n - 1] - demo.times_s[0]);
    let half = ((smoothing_s * rate) / 2.0).round() as usize;
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(half), (i + half).min(n - 1));
            speed[a..=b].iter().sum::<f64>() / (b - a + 1) as f64
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::dmp::read_segments;

    /// There and back twice: 0 → 1 → 0 → 1 over 3 s, stopping at each turn.
    fn back_and_forth() -> Demonstration {
        crate::dmp::sampled_joint(301, |t| (1.0 - (std::f64::consts::PI * t).cos()) / 2.0)
    }

    #[test]
    fn a_motion_is_cut_where_it_turns() {
        let (seg, warnings) = segment(
            &back_and_forth(),
            &Parameters::default(),
            &SegmentOptions::default(),
        )
        .unwrap();
        assert!(warnings.is_empty());
        let bounds: Vec<(usize, usize)> = seg
            .segments
            .iter()
            .map(|s| (s.start_frame, s.end_frame))
            .collect();
        assert_eq!(bounds, vec![(0, 100), (100, 200), (200, 300)]);
        let back = read_segments(&serde_json::to_vec(&seg.to_json()).unwrap()).unwrap();
        assert_eq!(back, seg);
    }
}
