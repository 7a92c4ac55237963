//! HMM common key points: what several demonstrations of one action share.
//!
//! 1. Key points of each demonstration ([`detect`]): extrema of its speed and curvature in
//!    channel space, first and last frame included.
//! 2. Each key point becomes an observation: its channel values followed by its normalised time
//!    (`(t − t₀) / duration`) times [`CommonKeyPoints::time_weight`], the mean of the channels'
//!    ranges over all demonstrations, so that time weighs like one typical channel whatever the
//!    unit (rad or mm).
//! 3. A left-right [`GaussianHmm`] ([`GaussianHmm::left_right`]: self, next and skip-one
//!    transitions) with [`LearnOptions::states`] states is trained by Baum–Welch on the key-point
//!    sequences of all demonstrations, and each sequence aligned to the states by Viterbi.
//! 4. The common key points are the states every demonstration visits: for each, every
//!    demonstration gives the key point aligned to it that the state's Gaussian explains best
//!    (several key points of one demonstration may share a state: averaging them would mix
//!    different moments); their channel values and normalised times are averaged over the
//!    demonstrations, the time is the mean normalised time times the mean duration.
//!    Its velocity is averaged the same way, in normalised time (the demonstrations' smoothed
//!    velocity times their duration), and divided by the mean duration.
//! 5. [`CommonKeyPoints::reproduce`] interpolates through the averaged first frame, the common
//!    key points and the averaged last frame with a cubic Hermite curve per channel whose slopes
//!    are those averaged velocities (key points include the speed extrema, so position and
//!    velocity there carry the shape of the motion), limited as Fritsch–Carlson limit theirs:
//!    zero at an extremum of the key points, never against an interval's secant, at most three
//!    times it, so the curve does not overshoot between key points.

pub mod detect;
mod reproduce;

pub use detect::{key_frames, smoothed_velocity, DetectOptions};
pub use reproduce::{time_normalised_rms, Anchor};

use crate::hmm::{GaussianHmm, HmmError, TrainOptions, Training};

/// Fewest frames a demonstration needs (a velocity and an acceleration).
pub const MIN_FRAMES: usize = 3;

/// Why common key points cannot be learnt.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum KeyPointError {
    /// No demonstration given.
    #[error("no demonstrations")]
    NoDemonstrations,
    /// No channel to work on.
    #[error("no channels")]
    NoChannels,
    /// Too few frames for velocities and curvature.
    #[error("demonstration {demo}: {frames} frame(s), at least {MIN_FRAMES} are needed")]
    TooFewFrames { demo: usize, frames: usize },
    /// Values not `frames × channels`.
    #[error("demonstration {demo}: {values} values are not {frames} frames × {channels} channels")]
    Shape {
        demo: usize,
        frames: usize,
        channels: usize,
        values: usize,
    },
    /// A NaN or infinite value.
    #[error("demonstration {demo}, frame {frame}, channel {channel}: not a finite value")]
    NotFinite {
        demo: usize,
        frame: usize,
        channel: usize,
    },
    /// Times that do not increase.
    #[error("demonstration {demo}, frame {frame}: the time does not increase")]
    Times { demo: usize, frame: usize },
    /// The model could not be trained.
    #[error(transparent)]
    Hmm(#[from] HmmError),
}

/// One demonstration: `frames × channels` values (row-major) at increasing times.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration {
    /// Time of each frame (s).
    pub times_s: Vec<f64>,
    /// `frames × channels`, in the channels' unit (rad for joints, mm for marker coordinates).
    pub values: Vec<f64>,
}

impl Demonstration {
    fn frames(&self) -> usize {
        self.times_s.len()
    }

    fn duration_s(&self) -> f64 {
        self.times_s[self.frames() - 1] - self.times_s[0]
    }

    fn check(&self, demo: usize, channels: usize) -> Result<(), KeyPointError> {
        let frames = self.frames();
        if self.values.len() != frames * channels {
            return Err(KeyPointError::Shape {
                demo,
                frames,
                channels,
                values: self.values.len(),
            });
        }
        if frames < MIN_FRAMES {
            return Err(KeyPointError::TooFewFrames { demo, frames });
        }
        if let Some(i) = self.values.iter().position(|v| !v.is_finite()) {
            return Err(KeyPointError::NotFinite {
                demo,
                frame: i / channels,
                channel: i % channels,
            });
        }
        match self
            .times_s
            .windows(2)
            .position(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            Some(i) => Err(KeyPointError::Times { demo, frame: i + 1 }),
            None => Ok(()),
        }
    }
}

/// How to learn common key points (default: states from the key points, default thresholds and
/// training).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LearnOptions {
    /// Number of HMM states; `None`: half the fewest key points of any demonstration (at least
    /// 2). With as many states as key points, demonstrations whose key points differ in number
    /// spread over alternate states and share few; with half, each state gathers one or two key
    /// points of every demonstration (on the KIT cut pair: 10 common key points of 12 states,
    /// against 3 of 25).
    pub states: Option<usize>,
    /// The key-point detector's thresholds.
    pub detect: DetectOptions,
    /// When Baum–Welch stops.
    pub train: TrainOptions,
}

/// One demonstration as the model saw it.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignedDemonstration {
    /// Its key frames (indices into its frames).
    pub key_frames: Vec<usize>,
    /// `key points × features`: the observations the HMM was trained on (channels, then the
    /// weighted normalised time).
    pub observations: Vec<f64>,
    /// Log-likelihood of the observations under the trained model.
    pub log_likelihood: f64,
    /// The Viterbi state of each key point.
    pub states: Vec<usize>,
    /// `key points × channels`: the velocity at each key point in normalised time (channel unit
    /// per duration).
    pub key_velocities: Vec<f64>,
}

/// A key point every demonstration shares.
#[derive(Debug, Clone, PartialEq)]
pub struct CommonKeyPoint {
    /// The HMM state.
    pub state: usize,
    /// Its time in the generalised motion (s from its start).
    pub time_s: f64,
    /// Its channel values.
    pub values: Vec<f64>,
    /// Its velocity (channel unit per s).
    pub velocities: Vec<f64>,
}

/// The trained model, the alignment of every demonstration and the common key points.
#[derive(Debug, Clone, PartialEq)]
pub struct CommonKeyPoints {
    /// Number of channels (the features are these and the weighted time).
    pub channels: usize,
    /// The factor of the normalised-time feature (channel unit).
    pub time_weight: f64,
    /// The model before training.
    pub initial: GaussianHmm,
    /// The trained model.
    pub model: GaussianHmm,
    /// What training did.
    pub training: Training,
    /// Per demonstration, in the order given.
    pub demonstrations: Vec<AlignedDemonstration>,
    /// Sorted by time.
    pub common: Vec<CommonKeyPoint>,
    /// Mean first frame of the demonstrations.
    pub start_values: Vec<f64>,
    /// Mean velocity at the first frame (channel unit per s).
    pub start_velocities: Vec<f64>,
    /// Mean last frame of the demonstrations.
    pub end_values: Vec<f64>,
    /// Mean velocity at the last frame (channel unit per s).
    pub end_velocities: Vec<f64>,
    /// Mean duration of the demonstrations (s).
    pub duration_s: f64,
    /// Mean frame interval of the demonstrations (s).
    pub frame_interval_s: f64,
}

/// Learn the common key points of `demos` (all with `channels` channels).
pub fn learn(
    demos: &[Demonstration],
    channels: usize,
    options: &LearnOptions,
) -> Result<CommonKeyPoints, KeyPointError> {
    if demos.is_empty() {
        return Err(KeyPointError::NoDemonstrations);
    }
    if channels == 0 {
        return Err(KeyPointError::NoChannels);
    }
    for (k, demo) in demos.iter().enumerate() {
        demo.check(k, channels)?;
    }
    let time_weight = time_weight(demos, channels);
    let keys: Vec<Vec<usize>> = demos
        .iter()
        .map(|d| key_frames(&d.times_s, &d.values, &options.detect))
        .collect();
    let observations: Vec<Vec<f64>> = demos
        .iter()
        .zip(&keys)
        .map(|(d, k)| observations(d, k, channels, time_weight))
        .collect();
    let sequences: Vec<&[f64]> = observations.iter().map(Vec::as_slice).collect();
    let fewest = keys.iter().map(Vec::len).min().unwrap_or(2);
    let states = options.states.unwrap_or((fewest / 2).max(2)).max(1);
    let features = channels + 1;
    let initial = GaussianHmm::left_right(states, features, &sequences)?;
    let mut model = initial.clone();
    let training = model.train(&sequences, options.train)?;
    let mut aligned = Vec::with_capacity(demos.len());
    for ((demo, key_frames), observations) in demos.iter().zip(keys).zip(observations) {
        let log_likelihood = model.score(&observations)?;
        let (_, states) = model.viterbi(&observations)?;
        let key_velocities = normalised_velocities(demo, &key_frames, channels, &options.detect);
        aligned.push(AlignedDemonstration {
            key_frames,
            observations,
            log_likelihood,
            states,
            key_velocities,
        });
    }
    let duration_s = mean(demos.iter().map(Demonstration::duration_s));
    let common = common_points(&model, &aligned, channels, time_weight, duration_s);
    let mean_velocity = |last: bool| {
        let rows: Vec<&[f64]> = aligned
            .iter()
            .map(|a| end_velocity(a, channels, last))
            .collect();
        per_second(column_means(&rows, channels), duration_s)
    };
    Ok(CommonKeyPoints {
        channels,
        time_weight,
        initial,
        model,
        training,
        start_values: mean_frame(demos, channels, |_| 0),
        start_velocities: mean_velocity(false),
        end_values: mean_frame(demos, channels, |d| d.frames() - 1),
        end_velocities: mean_velocity(true),
        duration_s,
        frame_interval_s: mean(
            demos
                .iter()
                .map(|d| d.duration_s() / (d.frames() - 1) as f64),
        ),
        demonstrations: aligned,
        common,
    })
}

/// `key frames × channels`: the demonstration's smoothed velocity at its key frames, in
/// normalised time (times its duration).
fn normalised_velocities(
    demo: &Demonstration,
    keys: &[usize],
    channels: usize,
    detect: &DetectOptions,
) -> Vec<f64> {
    let velocity = smoothed_velocity(&demo.times_s, &demo.values, detect);
    let duration = demo.duration_s();
    keys.iter()
        .flat_map(|&k| velocity[k * channels..(k + 1) * channels].iter())
        .map(|v| v * duration)
        .collect()
}

/// The velocity (normalised time) at the first or the `last` key point of a demonstration.
fn end_velocity(a: &AlignedDemonstration, channels: usize, last: bool) -> &[f64] {
    let k = if last { a.key_frames.len() - 1 } else { 0 };
    &a.key_velocities[k * channels..(k + 1) * channels]
}

/// Velocities in normalised time as channel unit per s of a motion lasting `duration_s`.
fn per_second(mut velocities: Vec<f64>, duration_s: f64) -> Vec<f64> {
    let duration = duration_s.max(f64::MIN_POSITIVE);
    velocities.iter_mut().for_each(|v| *v /= duration);
    velocities
}

/// The mean over the channels of each channel's range over all demonstrations; 1 when every
/// channel is constant.
fn time_weight(demos: &[Demonstration], channels: usize) -> f64 {
    let ranges = (0..channels).map(|c| {
        let column = demos
            .iter()
            .flat_map(|d| d.values.iter().skip(c).step_by(channels));
        let (lo, hi) = column.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
        hi - lo
    });
    let weight = mean(ranges);
    if weight > 0.0 {
        weight
    } else {
        1.0
    }
}

/// `key points × (channels + 1)`: the channel values of each key frame, then its weighted
/// normalised time.
fn observations(demo: &Demonstration, keys: &[usize], channels: usize, weight: f64) -> Vec<f64> {
    let (t0, duration) = (demo.times_s[0], demo.duration_s());
    let mut out = Vec::with_capacity(keys.len() * (channels + 1));
    for &k in keys {
        out.extend_from_slice(&demo.values[k * channels..(k + 1) * channels]);
        out.push((demo.times_s[k] - t0) / duration * weight);
    }
    out
}

/// The states every demonstration visits, each with its key points averaged per demonstration
/// and then over the demonstrations; sorted by time.
fn common_points(
    model: &GaussianHmm,
    aligned: &[AlignedDemonstration],
    channels: usize,
    time_weight: f64,
    duration_s: f64,
) -> Vec<CommonKeyPoint> {
    let features = channels + 1;
    let mut common = Vec::new();
    for state in 0..model.states {
        // Per demonstration: its key point of this state that the state's Gaussian explains
        // best (observation, then velocity).
        let per_demo: Option<Vec<Vec<f64>>> = aligned
            .iter()
            .map(|a| {
                let best = representative(model, a, state)?;
                let mut row = a.observations[best * features..(best + 1) * features].to_vec();
                row.extend_from_slice(&a.key_velocities[best * channels..(best + 1) * channels]);
                Some(row)
            })
            .collect();
        let Some(per_demo) = per_demo else { continue };
        let rows: Vec<&[f64]> = per_demo.iter().map(Vec::as_slice).collect();
        let mut values = column_means(&rows, features + channels);
        let velocities = per_second(values.split_off(features), duration_s);
        let time = values.pop().unwrap_or(0.0) / time_weight;
        common.push(CommonKeyPoint {
            state,
            time_s: time * duration_s,
            values,
            velocities,
        });
    }
    common.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    common
}

/// The key point of `a` aligned to `state` with the highest emission density under it; `None`
/// when Viterbi aligned none.
fn representative(model: &GaussianHmm, a: &AlignedDemonstration, state: usize) -> Option<usize> {
    let log_b = model.log_emissions(&a.observations);
    (0..a.states.len())
        .filter(|&k| a.states[k] == state)
        .max_by(|&i, &j| {
            log_b[i * model.states + state].total_cmp(&log_b[j * model.states + state])
        })
}

fn column_means(rows: &[&[f64]], width: usize) -> Vec<f64> {
    (0..width)
        .map(|c| mean(rows.iter().map(|r| r[c])))
        .collect()
}

fn mean_frame(
    demos: &[Demonstration],
    channels: usize,
    frame: impl Fn(&Demonstration) -> usize,
) -> Vec<f64> {
    let rows: Vec<&[f64]> = demos
        .iter()
        .map(|d| {
            let f = frame(d);
            &d.values[f * channels..(f + 1) * channels]
        })
        .collect();
    column_means(&rows, channels)
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 {
        0.0
    } else {
        sum / n as f64
    }
}

#[cfg(test)]
mod tests;
