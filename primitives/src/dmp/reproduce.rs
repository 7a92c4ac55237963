//! Reproducing a primitive: fixed-step semi-implicit Euler integration of the transformation
//! system.

use super::canonical::{phase, phase_constant};
use super::{Channel, DmpError, Formulation, Primitive};

/// How to reproduce a primitive; `None` fields keep the demonstrations' values.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Reproduction {
    /// Start value per channel (channel unit), in the primitive's channel order.
    pub start: Option<Vec<f64>>,
    /// Goal value per channel (channel unit).
    pub goal: Option<Vec<f64>>,
    /// Duration τ, s.
    pub duration_s: Option<f64>,
    /// Output samples per second (default 100).
    pub rate_hz: Option<f64>,
    /// How long to keep integrating after the duration, s (default 0). The phase has fallen to
    /// `final_phase` at the duration, but with a new goal the system still lags it by a few per
    /// cent of the goal change. After the duration the phase is taken as 0 (the forcing term
    /// off, the attractor at the goal) and the critically damped system relaxes onto the goal:
    /// half the duration more brings a lag of 1e-2 within 1e-4.
    pub settle_s: Option<f64>,
}

/// Times closer than this are the same instant, s.
const SAME_TIME_S: f64 = 1e-9;

/// Output rate when none is asked for, Hz.
pub const DEFAULT_RATE_HZ: f64 = 100.0;

/// A reproduced trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// The channels, in column order.
    pub channels: Vec<Channel>,
    /// Time of each sample, s, from 0.
    pub times_s: Vec<f64>,
    /// Values, samples × channels, row-major, in each channel's unit.
    pub values: Vec<f64>,
}

impl Trajectory {
    /// Number of samples.
    pub fn frames(&self) -> usize {
        self.times_s.len()
    }

    /// The values of sample `i`.
    pub fn frame(&self, i: usize) -> &[f64] {
        let n = self.channels.len();
        &self.values[i * n..(i + 1) * n]
    }
}

/// Start, goal, weights of one channel during integration, with its state.
struct ChannelState<'a> {
    start: f64,
    goal: f64,
    weights: &'a [f64],
    /// 2002: (g − x₀) multiplies the forcing term; 2013: 1.
    force_scale: f64,
    /// 2013: β_y(g − x₀), the moving attractor's offset (times the phase); 2002: 0.
    attractor_offset: f64,
    position: f64,
    velocity: f64,
}

impl Primitive {
    /// Integrate the primitive (see the [module docs](super) for the scheme). Starts and goals
    /// are taken as given: limits are the caller's.
    pub fn reproduce(&self, how: &Reproduction) -> Result<Trajectory, DmpError> {
        let p = &self.parameters;
        p.check()?;
        let starts = self.overrides("start", &how.start, |c| c.start)?;
        let goals = self.overrides("goal", &how.goal, |c| c.goal)?;
        let tau = how.duration_s.unwrap_or(self.duration_s);
        let rate = how.rate_hz.unwrap_or(DEFAULT_RATE_HZ);
        let settle = how.settle_s.unwrap_or(0.0);
        let checks = [
            ("duration_s", tau),
            ("rate_hz", rate),
            ("settle_s", settle + 1.0),
        ];
        for (name, value) in checks {
            if !(value.is_finite() && value > 0.0) || value > 1e6 {
                return Err(DmpError::Parameter {
                    name,
                    value,
                    why: "must be above 0 and at most 1e6",
                });
            }
        }
        let mut states: Vec<ChannelState> = self
            .channels
            .iter()
            .zip(starts.iter().zip(&goals))
            .map(|(c, (&start, &goal))| {
                // The same motion over another duration moves proportionally slower or faster.
                let velocity = c.start_velocity * self.duration_s / tau;
                let (force_scale, attractor_offset) = match p.formulation {
                    Formulation::Ijspeert2002 => (goal - start, 0.0),
                    Formulation::Ijspeert2013 => (1.0, p.beta_y * (goal - start)),
                };
                ChannelState {
                    start,
                    goal,
                    weights: &c.weights,
                    force_scale,
                    attractor_offset,
                    position: start,
                    velocity,
                }
            })
            .collect();
        let output_step_s = 1.0 / rate;
        let samples = ((tau + settle) * rate + 1e-9).floor() as usize + 1;
        let width = states.len();
        let mut times_s = Vec::with_capacity(samples);
        let mut values = Vec::with_capacity(samples * width);
        times_s.push(0.0);
        values.extend(states.iter().map(|s| s.start));
        let integrator = Integrator::new(self, tau);
        for k in 1..samples {
            let (from, to) = ((k - 1) as f64 * output_step_s, k as f64 * output_step_s);
            integrator.advance(&mut states, from, to);
            times_s.push(to);
            values.extend(states.iter().map(|s| s.position));
        }
        Ok(Trajectory {
            channels: self.channels.iter().map(|c| c.channel.clone()).collect(),
            times_s,
            values,
        })
    }

    /// The per-channel values of an override, or the primitive's own.
    fn overrides(
        &self,
        what: &'static str,
        given: &Option<Vec<f64>>,
        own: impl Fn(&super::ChannelPrimitive) -> f64,
    ) -> Result<Vec<f64>, DmpError> {
        match given {
            Some(v) if v.len() != self.channels.len() => Err(DmpError::Override {
                what,
                expected: self.channels.len(),
                found: v.len(),
            }),
            Some(v) => Ok(v.clone()),
            None => Ok(self.channels.iter().map(own).collect()),
        }
    }
}

/// The constants of one integration.
struct Integrator {
    basis: super::Basis,
    alpha_y: f64,
    beta_y: f64,
    alpha_z: f64,
    tau: f64,
    step_s: f64,
}

impl Integrator {
    fn new(primitive: &Primitive, tau: f64) -> Integrator {
        let p = &primitive.parameters;
        Integrator {
            basis: primitive.basis(),
            alpha_y: p.alpha_y,
            beta_y: p.beta_y,
            alpha_z: phase_constant(p.final_phase),
            tau,
            step_s: p.integration_step_s,
        }
    }

    /// Euler steps of `step_s` from `from` to `to` (the last one shortened to land on `to`).
    fn advance(&self, states: &mut [ChannelState], from: f64, to: f64) {
        let mut scratch = vec![0.0; self.basis.len()];
        let mut t = from;
        while t < to {
            let dt = if to - t < self.step_s {
                to - t
            } else {
                self.step_s
            };
            t += dt;
            // Past the duration the phase is taken as 0: no forcing term, the attractor at the
            // goal (see `Reproduction::settle_s`).
            let z = if t > self.tau + SAME_TIME_S {
                0.0
            } else {
                phase(t, self.alpha_z, self.tau)
            };
            let active = self.basis.active_regressors(z, &mut scratch);
            let regressors = &scratch[active.clone()];
            for s in states.iter_mut() {
                let weights = &s.weights[active.clone()];
                let f: f64 = regressors.iter().zip(weights).map(|(r, w)| r * w).sum();
                let spring = self.beta_y * (s.goal - s.position)
                    - self.tau * s.velocity
                    - s.attractor_offset * z;
                let acceleration =
                    (self.alpha_y * spring + s.force_scale * f) / (self.tau * self.tau);
                s.velocity += dt * acceleration;
                s.position += dt * s.velocity;
            }
        }
    }
}

/// Pearson correlation of two equally long series after removing from each its straight line
/// from first to last sample: how alike their shapes are whatever their start and goal (1: the
/// same shape, −1: mirrored). `NaN` when either is a straight line.
pub fn shape_correlation(a: &[f64], b: &[f64]) -> f64 {
    let detrend = |y: &[f64]| -> Vec<f64> {
        let n = y.len();
        let last = (n - 1).max(1) as f64;
        (0..n)
            .map(|i| y[i] - (y[0] + (y[n - 1] - y[0]) * i as f64 / last))
            .collect()
    };
    let (a, b) = (detrend(a), detrend(b));
    let mean = |y: &[f64]| y.iter().sum::<f64>() / y.len() as f64;
    let (ma, mb) = (mean(&a), mean(&b));
    let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(&b) {
        ab += (x - ma) * (y - mb);
        aa += (x - ma).powi(2);
        bb += (y - mb).powi(2);
    }
    ab / (aa * bb).sqrt()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::dmp::{learn, Demonstration, Parameters};

    fn bump_demo() -> Demonstration {
        offset_bump_demo(1.0)
    }

    /// 0 → `goal` with a bump of 0.5 on the way, at rest at both ends, 2 s at 100 Hz.
    fn offset_bump_demo(goal: f64) -> Demonstration {
        crate::dmp::sampled_joint(201, |t| {
            let s = t / 2.0;
            goal * s * s * (3.0 - 2.0 * s) + 0.5 * (std::f64::consts::PI * s).sin().powi(2)
        })
    }

    #[test]
    fn the_demonstration_is_reproduced() {
        let demo = bump_demo();
        let prim = learn(std::slice::from_ref(&demo), &Parameters::default())
            .unwrap()
            .primitive;
        let out = prim.reproduce(&Reproduction::default()).unwrap();
        assert_eq!(out.frames(), 201);
        let rms = (out
            .values
            .iter()
            .zip(&demo.values)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            / 201.0)
            .sqrt();
        assert!(rms < 5e-3, "rms {rms}");
    }

    #[test]
    fn a_mirrored_goal_mirrors_only_in_2002() {
        for (formulation, mirrors) in [
            (crate::dmp::Formulation::Ijspeert2002, true),
            (crate::dmp::Formulation::Ijspeert2013, false),
        ] {
            let p = Parameters {
                formulation,
                basis_count: crate::dmp::BasisCount::Fixed(10),
                ..Parameters::default()
            };
            let prim = learn(&[offset_bump_demo(0.2)], &p).unwrap().primitive;
            let how = Reproduction {
                goal: Some(vec![-0.2]),
                settle_s: Some(1.0),
                ..Reproduction::default()
            };
            let out = prim.reproduce(&how).unwrap();
            // Against the straight line from start to goal the demonstration bulges upwards;
            // a mirrored copy bulges downwards.
            let demo = offset_bump_demo(0.2).values;
            let r = shape_correlation(&demo, &out.values);
            assert_eq!(r < 0.0, mirrors, "{formulation:?}: correlation {r}");
            let end = out.values[out.frames() - 1];
            assert!((end + 0.2).abs() < 0.01, "{formulation:?}: ends at {end}");
        }
    }

    #[test]
    fn bad_overrides_are_errors() {
        let prim = learn(&[bump_demo()], &Parameters::default())
            .unwrap()
            .primitive;
        let two = Reproduction {
            goal: Some(vec![1.0, 2.0]),
            ..Reproduction::default()
        };
        assert!(matches!(
            prim.reproduce(&two),
            Err(DmpError::Override { .. })
        ));
        let zero = Reproduction {
            duration_s: Some(0.0),
            ..Reproduction::default()
        };
        assert!(prim.reproduce(&zero).is_err());
    }
}
