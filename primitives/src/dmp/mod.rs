//! Dynamic movement primitives (DMPs): one discrete DMP per channel (a joint angle in rad or a
//! marker coordinate in mm), all channels driven by one shared phase.
//!
//! # The equations
//!
//! Time runs from 0 to the duration τ (s). The **canonical system** τ·ż = −α_z·z, z(0) = 1, is
//! evaluated in closed form, z(t) = exp(−α_z·t/τ), with α_z = −ln(z_end) so that the phase has
//! fallen to `final_phase` (0.01) at t = τ.
//!
//! The **forcing term** is f(z) = z·Σψᵢ(z)wᵢ / Σψᵢ(z) with Gaussian bases
//! ψᵢ(z) = exp(−hᵢ(z − cᵢ)²). The N centres are the phase at N instants equally spaced over the
//! duration, cᵢ = z(i·τ/(N−1)); each width makes a basis fall to `overlap` (0.8) at the next
//! centre, hᵢ = −ln(overlap)/(cᵢ₊₁ − cᵢ)², and the last basis takes the width of the one before.
//!
//! The **transformation system**, written as an acceleration with K = α_y·β_y and D = α_y
//! (α_y = 25, β_y = α_y/4: critically damped):
//!
//! - [`Formulation::Ijspeert2002`] (Ijspeert, Nakanishi & Schaal 2002):
//!   τ²ẍ = α_y(β_y(g − x) − τẋ) + (g − x₀)·f(z). The forcing term is scaled by the goal
//!   offset: a new goal on the other side of the start mirrors the motion, and a demonstration
//!   that ends where it starts cannot be scaled at all.
//! - [`Formulation::Ijspeert2013`] (Ijspeert et al. 2013 after Pastor et al. 2009; the default):
//!   τ²ẍ = α_y(β_y(g − x) − τẋ − β_y(g − x₀)·z) + f(z). The forcing term is not scaled; the
//!   term β_y(g − x₀)·z moves the attractor smoothly from the start to the goal, so a new goal
//!   neither mirrors the shape nor makes the acceleration jump at the start.
//!
//! These are the equations of PyPI `movement_primitives` 0.9 (`movement_primitives.dmp.DMP`,
//! `smooth_scaling=True` for the 2013 variant) with the same constants, basis placement and
//! regression, so the same demonstration gives the same trajectory (the peer test checks it to
//! 1e-6). Its 2002 case omits the (g − x₀) factor; with the demonstration's own start and goal
//! the two are the same trajectory, since the learned weights absorb the factor.
//!
//! # Learning
//!
//! Per demonstration and channel ([`learn`]): a demonstration sampled below `resample_hz`
//! (100 Hz) is first resampled onto that rate through a natural cubic spline (at 10 Hz the
//! finite differences below are too coarse: a direct fit plateaus near 2°). Velocity and
//! acceleration are central differences (one-sided at the ends), the final velocity and
//! acceleration are set to zero, and the target forcing term at each sample is the
//! transformation system solved for f. The weights are the least-squares fit of f over the
//! design matrix zψᵢ/Σψ (normal equations solved through a pseudo-inverse, singular values below
//! N·ε of the largest dropped). In the 2002 formulation the weights are divided by the
//! demonstration's goal offset.
//!
//! Several demonstrations are time-normalised by the phase (each phase runs over its own
//! duration, so weights of demonstrations of different length are comparable): their weights,
//! starts, goals and durations are averaged, and the standard deviation of each weight over the
//! demonstrations is kept as its spread.
//!
//! # Reproduction
//!
//! [`Primitive::reproduce`] integrates from the start, with the demonstrations' start velocity
//! (zero for a demonstration that starts at rest, scaled by the duration ratio), with **semi-implicit Euler at a
//! fixed step** of `integration_step_s` (1 ms; stored in the primitive file): v += Δt·a,
//! x += Δt·v, with the phase and forcing term taken at the end of each step. Output samples are
//! at k/rate for k = 0, 1, … up to the duration; the last step before a sample is shortened to
//! land on it. [`Reproduction::settle_s`] integrates on past the duration with the phase taken
//! as 0 (no forcing term, attractor at the goal), so that a new goal is reached.

mod basis;
mod canonical;
mod file;
mod learn;
mod reproduce;
mod segment;
mod source;

pub use basis::Basis;
pub use canonical::{phase, phase_constant};
pub use file::{
    fuzz_target, read_primitive, read_segments, PrimitiveFileError, FORMAT, SEGMENTS_FORMAT,
    VERSION,
};
pub use learn::{learn, resample_cubic};
pub use reproduce::{shape_correlation, Reproduction, Trajectory, DEFAULT_RATE_HZ};
pub use segment::{segment, Segment, SegmentOptions, Segmentation};
pub use source::{joint_demonstration, marker_demonstration, SourceError};

use mmm::Warning;

/// Which transformation system (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Formulation {
    /// Ijspeert, Nakanishi & Schaal 2002: the forcing term scaled by (g − x₀).
    Ijspeert2002,
    /// Ijspeert et al. 2013 / Pastor et al. 2009: an unscaled forcing term and a smoothly moving
    /// attractor.
    #[default]
    Ijspeert2013,
}

impl Formulation {
    /// The name in primitive files and on the command line: `2002` or `2013`.
    pub fn as_str(self) -> &'static str {
        match self {
            Formulation::Ijspeert2002 => "2002",
            Formulation::Ijspeert2013 => "2013",
        }
    }

    /// The formulation called `name` (`2002`, `2013`).
    pub fn from_name(name: &str) -> Option<Formulation> {
        match name {
            "2002" => Some(Formulation::Ijspeert2002),
            "2013" => Some(Formulation::Ijspeert2013),
            _ => None,
        }
    }
}

/// The unit of a channel's values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// A joint angle, radians.
    Rad,
    /// A position coordinate (marker, TCP, prismatic joint), millimetres.
    Mm,
}

impl Unit {
    /// `rad` or `mm`.
    pub fn as_str(self) -> &'static str {
        match self {
            Unit::Rad => "rad",
            Unit::Mm => "mm",
        }
    }

    /// The unit called `name` (`rad`, `mm`).
    pub fn from_name(name: &str) -> Option<Unit> {
        match name {
            "rad" => Some(Unit::Rad),
            "mm" => Some(Unit::Mm),
            _ => None,
        }
    }
}

/// One channel: a joint (`BLNx_joint`, rad) or a marker coordinate (`RHand_x`, mm).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Channel {
    /// The name, as in the motion (joint name, or marker label + `_x`/`_y`/`_z`).
    pub name: String,
    /// The unit of its values.
    pub unit: Unit,
}

impl Channel {
    /// A joint angle channel (rad).
    pub fn joint(name: impl Into<String>) -> Channel {
        Channel {
            name: name.into(),
            unit: Unit::Rad,
        }
    }

    /// A position coordinate channel (mm).
    pub fn position(name: impl Into<String>) -> Channel {
        Channel {
            name: name.into(),
            unit: Unit::Mm,
        }
    }
}

/// One demonstration: sampled channels on increasing time stamps.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Demonstration {
    /// The channels, in column order.
    pub channels: Vec<Channel>,
    /// Time of each frame, s, strictly increasing.
    pub times_s: Vec<f64>,
    /// Values, frames × channels, row-major, in each channel's unit.
    pub values: Vec<f64>,
}

impl Demonstration {
    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.times_s.len()
    }

    /// The values of channel `c`, one per frame.
    pub fn column(&self, c: usize) -> Vec<f64> {
        let n = self.channels.len();
        self.values
            .iter()
            .skip(c)
            .step_by(n.max(1))
            .copied()
            .collect()
    }
}

/// The constants of a DMP and how it is learned; the defaults are those of the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parameters {
    /// Which transformation system.
    pub formulation: Formulation,
    /// Number of Gaussian bases per channel; a learned primitive holds a [`BasisCount::Fixed`].
    pub basis_count: BasisCount,
    /// α_y = D of the transformation system.
    pub alpha_y: f64,
    /// β_y = K/D of the transformation system.
    pub beta_y: f64,
    /// The phase at the end of the duration (sets α_z = −ln of it).
    pub final_phase: f64,
    /// The value a basis has at its neighbour's centre (sets the widths).
    pub overlap: f64,
    /// Demonstrations sampled below this rate are resampled to it before the regression; `None`:
    /// never.
    pub resample_hz: Option<f64>,
    /// The fixed Euler step of reproduction, s.
    pub integration_step_s: f64,
}

/// How many bases a primitive gets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BasisCount {
    /// This many (2 to [`MAX_BASIS_COUNT`]).
    Fixed(usize),
    /// This many per second of the (mean) demonstration duration, rounded up, at least
    /// [`MIN_BASIS_COUNT`].
    PerSecond(f64),
}

/// The default: 20 bases per second (one every 50 ms). The KIT motions of the corpus need it:
/// a fixed 50 leaves 1.5° RMS on a 10.6 s bimanual motion, 20 per second 0.06° (see
/// `primitives/tests/corpus.rs`).
pub const DEFAULT_BASES_PER_S: f64 = 20.0;
/// The fewest bases [`BasisCount::PerSecond`] gives.
pub const MIN_BASIS_COUNT: usize = 10;
/// The most bases a primitive may have.
pub const MAX_BASIS_COUNT: usize = 10_000;

impl BasisCount {
    /// The count for a primitive of `duration_s`.
    pub fn resolve(self, duration_s: f64) -> usize {
        match self {
            BasisCount::Fixed(n) => n,
            BasisCount::PerSecond(rate) => {
                let n = (rate * duration_s).ceil();
                (n.min(MAX_BASIS_COUNT as f64) as usize).max(MIN_BASIS_COUNT)
            }
        }
    }
}

impl Default for Parameters {
    fn default() -> Parameters {
        Parameters {
            formulation: Formulation::Ijspeert2013,
            basis_count: BasisCount::PerSecond(DEFAULT_BASES_PER_S),
            alpha_y: 25.0,
            beta_y: 25.0 / 4.0,
            final_phase: 0.01,
            overlap: 0.8,
            resample_hz: Some(100.0),
            integration_step_s: 0.001,
        }
    }
}

/// The learned primitive of one channel.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelPrimitive {
    /// Which channel.
    pub channel: Channel,
    /// The (mean) start value of the demonstrations, channel unit.
    pub start: f64,
    /// The (mean) goal (final) value of the demonstrations, channel unit.
    pub goal: f64,
    /// The (mean) velocity at the start of the demonstrations, channel unit per second (the
    /// first finite difference): a demonstration cut from a longer motion starts moving, and
    /// reproduction starts with this velocity (scaled by the duration ratio), not at rest.
    pub start_velocity: f64,
    /// The (mean) weights, one per basis.
    pub weights: Vec<f64>,
    /// Standard deviation of each weight over the demonstrations (zeros for one).
    pub spread: Vec<f64>,
}

/// A learned multi-channel DMP: channels sharing one phase.
#[derive(Debug, Clone, PartialEq)]
pub struct Primitive {
    /// Constants and learning options it was made with.
    pub parameters: Parameters,
    /// The (mean) duration of the demonstrations, s.
    pub duration_s: f64,
    /// How many demonstrations it was learned from.
    pub demonstrations: usize,
    /// One primitive per channel, in the demonstrations' channel order.
    pub channels: Vec<ChannelPrimitive>,
}

impl Primitive {
    /// The channel called `name`, if any.
    pub fn channel_index(&self, name: &str) -> Option<usize> {
        self.channels.iter().position(|c| c.channel.name == name)
    }

    /// The bases of this primitive (their placement depends only on count and constants).
    pub fn basis(&self) -> Basis {
        Basis::new(
            self.parameters.basis_count.resolve(self.duration_s),
            phase_constant(self.parameters.final_phase),
            self.parameters.overlap,
        )
    }
}

/// Why a demonstration or parameter set cannot give a DMP.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DmpError {
    /// No demonstration was given, or one without channels.
    #[error("no demonstration with channels to learn from")]
    Empty,
    /// A demonstration with fewer than two frames has no velocity.
    #[error("demonstration {demo}: {frames} frame(s); a primitive needs at least 2")]
    TooFewFrames {
        /// Index of the demonstration.
        demo: usize,
        /// Its frame count.
        frames: usize,
    },
    /// The values do not fill frames × channels.
    #[error("demonstration {demo}: {values} values for {frames} frames × {channels} channels")]
    Shape {
        /// Index of the demonstration.
        demo: usize,
        /// Number of values.
        values: usize,
        /// Number of frames.
        frames: usize,
        /// Number of channels.
        channels: usize,
    },
    /// Time stamps must increase strictly and be finite.
    #[error("demonstration {demo}, frame {frame}: time stamps must be finite and increase")]
    Times {
        /// Index of the demonstration.
        demo: usize,
        /// The frame whose time stamp does not follow.
        frame: usize,
    },
    /// A value is NaN or infinite.
    #[error("demonstration {demo}, channel {channel}, frame {frame}: value is not finite")]
    NotFinite {
        /// Index of the demonstration.
        demo: usize,
        /// Name of the channel.
        channel: String,
        /// The frame.
        frame: usize,
    },
    /// The demonstrations do not name the same channels (with the same units) in the same order.
    #[error("demonstration {demo} has channels {found:?}, the first has {expected:?}")]
    ChannelMismatch {
        /// Index of the differing demonstration.
        demo: usize,
        /// The first demonstration's channels.
        expected: Vec<String>,
        /// This demonstration's channels.
        found: Vec<String>,
    },
    /// A constant is out of its range.
    #[error("parameter {name} = {value}: {why}")]
    Parameter {
        /// Which parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The range it must be in.
        why: &'static str,
    },
    /// A start or goal override names a channel count other than the primitive's.
    #[error("{what}: {found} values for {expected} channels")]
    Override {
        /// `start` or `goal`.
        what: &'static str,
        /// The primitive's channel count.
        expected: usize,
        /// The number of values given.
        found: usize,
    },
}

/// A learned primitive and the warnings of learning it.
#[derive(Debug, Clone)]
pub struct Learned {
    /// The primitive.
    pub primitive: Primitive,
    /// Data that could not be represented (e.g. a 2002 channel that ends where it starts).
    pub warnings: Vec<Warning>,
}

impl Parameters {
    /// Check the constants; the error names the first one out of range.
    pub fn check(&self) -> Result<(), DmpError> {
        let bad = |name, value, why| Err(DmpError::Parameter { name, value, why });
        match self.basis_count {
            BasisCount::Fixed(n) if !(2..=MAX_BASIS_COUNT).contains(&n) => {
                return bad("basis_count", n as f64, "must be 2 to 10000");
            }
            BasisCount::PerSecond(rate) if !(rate.is_finite() && rate > 0.0) => {
                return bad("basis_count", rate, "bases per second must be above 0");
            }
            _ => {}
        }
        let positive = [
            ("alpha_y", self.alpha_y),
            ("beta_y", self.beta_y),
            ("integration_step_s", self.integration_step_s),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return bad(name, value, "must be finite and above 0");
            }
        }
        if !(self.final_phase > 0.0 && self.final_phase < 1.0) {
            return bad("final_phase", self.final_phase, "must be in (0, 1)");
        }
        if !(self.overlap > 0.0 && self.overlap < 1.0) {
            return bad("overlap", self.overlap, "must be in (0, 1)");
        }
        if let Some(hz) = self.resample_hz {
            if !(hz.is_finite() && hz > 0.0 && hz <= 100_000.0) {
                return bad("resample_hz", hz, "must be above 0 and at most 100000");
            }
        }
        Ok(())
    }
}

/// One joint `j` sampled at 100 Hz: `f` of time at `frames` frames from 0 (unit tests).
#[cfg(test)]
pub(crate) fn sampled_joint(frames: usize, f: impl Fn(f64) -> f64) -> Demonstration {
    let times_s: Vec<f64> = (0..frames).map(|i| i as f64 / 100.0).collect();
    let values = times_s.iter().map(|&t| f(t)).collect();
    Demonstration {
        channels: vec![Channel::joint("j")],
        times_s,
        values,
    }
}
