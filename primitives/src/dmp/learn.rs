//! Learning weights from demonstrations: resampling, target forcing terms, the regression and
//! the average over demonstrations.

use mmm::{Warning, WarningKind};
use nalgebra::{DMatrix, DVector};

use super::canonical::{phase, phase_constant};
use super::{
    Basis, BasisCount, ChannelPrimitive, Demonstration, DmpError, Formulation, Learned, Parameters,
    Primitive,
};

/// Below this goal offset (channel unit) the 2002 formulation cannot scale a channel's shape.
const AMPLITUDE_EPS: f64 = 1e-9;

/// A demonstration counts as sampled at `resample_hz` when its mean rate is within this fraction
/// of it (time stamps of a 100 Hz recording are rounded).
const RATE_TOLERANCE: f64 = 0.01;

/// Learn one primitive from one or several demonstrations of the same channels (see the
/// [module docs](super) for the method).
///
/// ```
/// use mmm_primitives::dmp::{learn, Channel, Demonstration, Parameters, Reproduction};
/// let times_s: Vec<f64> = (0..=100).map(|i| i as f64 * 0.01).collect();
/// let values = times_s.iter().map(|t| (std::f64::consts::PI * t).sin()).collect();
/// let demo = Demonstration { channels: vec![Channel::joint("j")], times_s, values };
/// let learned = learn(&[demo], &Parameters::default()).unwrap();
/// let out = learned.primitive.reproduce(&Reproduction::default()).unwrap();
/// assert!((out.values[50] - 1.0).abs() < 0.01);
/// ```
pub fn learn(demos: &[Demonstration], parameters: &Parameters) -> Result<Learned, DmpError> {
    parameters.check()?;
    let first = demos.first().ok_or(DmpError::Empty)?;
    if first.channels.is_empty() {
        return Err(DmpError::Empty);
    }
    let mut warnings = Vec::new();
    let mut cleaned = Vec::with_capacity(demos.len());
    for (d, demo) in demos.iter().enumerate() {
        check_demo(d, demo, first)?;
        let (demo, warning) = without_leading_jump(d, demo);
        warnings.extend(warning);
        cleaned.push(match parameters.resample_hz {
            Some(hz) if rate_hz(&demo) < hz * (1.0 - RATE_TOLERANCE) => resample_demo(&demo, hz),
            _ => demo,
        });
    }
    let duration = |d: &Demonstration| d.times_s[d.frames() - 1] - d.times_s[0];
    let duration_s = cleaned.iter().map(duration).sum::<f64>() / cleaned.len() as f64;
    let basis_count = parameters.basis_count.resolve(duration_s);
    let parameters = Parameters {
        basis_count: BasisCount::Fixed(basis_count),
        ..*parameters
    };
    parameters.check()?;
    let basis = Basis::new(
        basis_count,
        phase_constant(parameters.final_phase),
        parameters.overlap,
    );
    let fits: Vec<DemoFit> = cleaned
        .iter()
        .map(|demo| fit_demo(demo, &basis, &parameters))
        .collect();
    let channels = first
        .channels
        .iter()
        .enumerate()
        .map(|(c, channel)| {
            let per_demo: Vec<&ChannelFit> = fits.iter().map(|f| &f.channels[c]).collect();
            if per_demo.iter().any(|f| f.unscalable) {
                warnings.push(unscalable_warning(&channel.name));
            }
            average(channel.clone(), &per_demo)
        })
        .collect();
    Ok(Learned {
        primitive: Primitive {
            parameters,
            duration_s,
            demonstrations: demos.len(),
            channels,
        },
        warnings,
    })
}

/// A first step this many times larger than every later one nearby is a glitch of the first
/// frame, not motion.
const JUMP_RATIO: f64 = 10.0;
/// The later steps a first step is compared with.
const JUMP_WINDOW: usize = 10;

/// The demonstration without its first frame when that frame jumps: some channel's first step is
/// more than [`JUMP_RATIO`] times its largest step over the next [`JUMP_WINDOW`] frames and its
/// median step (the KIT legacy motion starts with the neck 15° off). No second-order system
/// starting at rest can follow such a step; it would ruin the whole fit. Dropped with a
/// `DataDropped` warning naming the channels.
fn without_leading_jump(d: usize, demo: &Demonstration) -> (Demonstration, Option<Warning>) {
    let (n, width) = (demo.frames(), demo.channels.len());
    if n < JUMP_WINDOW + 3 {
        return (demo.clone(), None);
    }
    let jumping: Vec<&str> = (0..width)
        .filter(|&c| {
            let y = demo.column(c);
            let mut steps: Vec<f64> = y.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
            let first = steps[0];
            let nearby = steps[1..=JUMP_WINDOW]
                .iter()
                .fold(0.0_f64, |a, b| a.max(*b));
            steps.sort_by(f64::total_cmp);
            let median = steps[steps.len() / 2];
            first > 0.0 && first > JUMP_RATIO * nearby && first > JUMP_RATIO * median
        })
        .map(|c| demo.channels[c].name.as_str())
        .collect();
    if jumping.is_empty() {
        return (demo.clone(), None);
    }
    let warning = Warning::new(
        WarningKind::DataDropped,
        format!(
            "demonstration {d} jumps away from the rest of its motion in {}; learned from frame 1",
            jumping.join(", ")
        ),
    )
    .at("frame 0");
    let trimmed = Demonstration {
        channels: demo.channels.clone(),
        times_s: demo.times_s[1..].to_vec(),
        values: demo.values[width..].to_vec(),
    };
    (trimmed, Some(warning))
}

fn unscalable_warning(channel: &str) -> Warning {
    Warning::new(
        WarningKind::DataDropped,
        format!(
            "channel {channel} ends where it starts: the 2002 formulation scales its shape by the \
             goal offset and keeps none of it (--formulation 2013 keeps it)"
        ),
    )
    .at(channel.to_owned())
}

/// The mean sampling rate of a demonstration, Hz.
fn rate_hz(demo: &Demonstration) -> f64 {
    let n = demo.frames();
    (n - 1) as f64 / (demo.times_s[n - 1] - demo.times_s[0])
}

/// The demonstration's frames, times and values checked against the first demonstration.
fn check_demo(d: usize, demo: &Demonstration, first: &Demonstration) -> Result<(), DmpError> {
    if demo.channels != first.channels {
        let names = |x: &Demonstration| x.channels.iter().map(|c| c.name.clone()).collect();
        return Err(DmpError::ChannelMismatch {
            demo: d,
            expected: names(first),
            found: names(demo),
        });
    }
    let (frames, width) = (demo.frames(), demo.channels.len());
    if frames < 2 {
        return Err(DmpError::TooFewFrames { demo: d, frames });
    }
    if demo.values.len() != frames * width {
        return Err(DmpError::Shape {
            demo: d,
            values: demo.values.len(),
            frames,
            channels: width,
        });
    }
    let times = &demo.times_s;
    if let Some(frame) =
        (0..frames).find(|&i| !times[i].is_finite() || (i > 0 && times[i] <= times[i - 1]))
    {
        return Err(DmpError::Times { demo: d, frame });
    }
    if let Some(k) = demo.values.iter().position(|v| !v.is_finite()) {
        return Err(DmpError::NotFinite {
            demo: d,
            channel: demo.channels[k % width].name.clone(),
            frame: k / width,
        });
    }
    Ok(())
}

/// The demonstration resampled onto `rate_hz` from its first to its last time stamp (a natural
/// cubic spline per channel; the last sample is the last frame).
fn resample_demo(demo: &Demonstration, rate_hz: f64) -> Demonstration {
    let (t0, t1) = (demo.times_s[0], demo.times_s[demo.frames() - 1]);
    let steps = ((t1 - t0) * rate_hz).ceil() as usize;
    let times_s: Vec<f64> = (0..=steps)
        .map(|k| (t0 + k as f64 / rate_hz).min(t1))
        .collect();
    let width = demo.channels.len();
    let mut values = vec![0.0; times_s.len() * width];
    for c in 0..width {
        let column = resample_cubic(&demo.times_s, &demo.column(c), &times_s);
        for (k, v) in column.into_iter().enumerate() {
            values[k * width + c] = v;
        }
    }
    Demonstration {
        channels: demo.channels.clone(),
        times_s,
        values,
    }
}

/// Values of the natural cubic spline through (`times_s`, `values`) at `at_s` (inside the
/// range; two samples give the straight line).
pub fn resample_cubic(times_s: &[f64], values: &[f64], at_s: &[f64]) -> Vec<f64> {
    let moments = spline_moments(times_s, values);
    let mut i = 0;
    at_s.iter()
        .map(|&t| {
            while i + 2 < times_s.len() && t > times_s[i + 1] {
                i += 1;
            }
            let h = times_s[i + 1] - times_s[i];
            let (a, b) = ((times_s[i + 1] - t) / h, (t - times_s[i]) / h);
            a * values[i]
                + b * values[i + 1]
                + ((a.powi(3) - a) * moments[i] + (b.powi(3) - b) * moments[i + 1]) * h * h / 6.0
        })
        .collect()
}

/// Second derivatives of the natural cubic spline at the knots (tridiagonal solve).
fn spline_moments(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    let (mut diag, mut rhs) = (vec![0.0; n], vec![0.0; n]);
    for i in 1..n - 1 {
        let (h0, h1) = (t[i] - t[i - 1], t[i + 1] - t[i]);
        diag[i] = 2.0 * (h0 + h1);
        rhs[i] = 6.0 * ((y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0);
        if i > 1 {
            let w = h0 / diag[i - 1];
            diag[i] -= w * h0;
            rhs[i] -= w * rhs[i - 1];
        }
    }
    for i in (1..n - 1).rev() {
        let h1 = t[i + 1] - t[i];
        m[i] = (rhs[i] - h1 * m[i + 1]) / diag[i];
    }
    m
}

/// The fit of one channel of one demonstration.
struct ChannelFit {
    start: f64,
    goal: f64,
    start_velocity: f64,
    weights: Vec<f64>,
    /// 2002 formulation and no goal offset: the weights were set to zero.
    unscalable: bool,
}

/// The fit of one demonstration.
struct DemoFit {
    channels: Vec<ChannelFit>,
}

fn fit_demo(demo: &Demonstration, basis: &Basis, parameters: &Parameters) -> DemoFit {
    let times = &demo.times_s;
    let duration_s = times[times.len() - 1] - times[0];
    let alpha_z = phase_constant(parameters.final_phase);
    let phases: Vec<f64> = times
        .iter()
        .map(|t| phase(t - times[0], alpha_z, duration_s))
        .collect();
    let solver = Regression::new(basis, &phases);
    let channels = (0..demo.channels.len())
        .map(|c| {
            let y = demo.column(c);
            let forces = target_forces(times, &y, &phases, parameters);
            let (start, goal) = (y[0], y[y.len() - 1]);
            let start_velocity = (y[1] - y[0]) / (times[1] - times[0]);
            let mut weights = solver.solve(&forces);
            let mut unscalable = false;
            if parameters.formulation == Formulation::Ijspeert2002 {
                let amplitude = goal - start;
                if amplitude.abs() < AMPLITUDE_EPS {
                    unscalable = weights.iter().any(|w| w.abs() > AMPLITUDE_EPS);
                    weights.iter_mut().for_each(|w| *w = 0.0);
                } else {
                    weights.iter_mut().for_each(|w| *w /= amplitude);
                }
            }
            ChannelFit {
                start,
                goal,
                start_velocity,
                weights,
                unscalable,
            }
        })
        .collect();
    DemoFit { channels }
}

/// Finite-difference derivative in the manner of a second-order central gradient: central in
/// the interior, one-sided at both ends.
fn gradient(times: &[f64], y: &[f64]) -> Vec<f64> {
    let n = y.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            let spacing = if i == 0 || i == n - 1 {
                times[b] - times[a]
            } else {
                (times[b] - times[a]) / 2.0
            };
            let rise = if i == 0 || i == n - 1 {
                y[b] - y[a]
            } else {
                (y[b] - y[a]) / 2.0
            };
            rise / spacing
        })
        .collect()
}

/// The forcing term that makes the transformation system follow the demonstration at each
/// sample (final velocity and acceleration taken as zero).
fn target_forces(times: &[f64], y: &[f64], phases: &[f64], p: &Parameters) -> Vec<f64> {
    let n = y.len();
    let mut velocity = gradient(times, y);
    velocity[n - 1] = 0.0;
    let mut acceleration = gradient(times, &velocity);
    acceleration[n - 1] = 0.0;
    let tau = times[n - 1] - times[0];
    let (start, goal) = (y[0], y[n - 1]);
    (0..n)
        .map(|i| {
            let moving_attractor = match p.formulation {
                Formulation::Ijspeert2013 => p.beta_y * (goal - start) * phases[i],
                Formulation::Ijspeert2002 => 0.0,
            };
            tau * tau * acceleration[i]
                - p.alpha_y * (p.beta_y * (goal - y[i]) - tau * velocity[i] - moving_attractor)
        })
        .collect()
}

/// Least squares over the design matrix of one demonstration's phases, shared by its channels:
/// w = (XᵀX)⁺Xᵀf.
struct Regression {
    /// (XᵀX)⁺Xᵀ, basis × samples.
    projector: DMatrix<f64>,
}

impl Regression {
    fn new(basis: &Basis, phases: &[f64]) -> Regression {
        let (n, samples) = (basis.len(), phases.len());
        let mut design = DMatrix::zeros(samples, n);
        let mut row = vec![0.0; n];
        for (s, &z) in phases.iter().enumerate() {
            basis.regressors(z, &mut row);
            for (i, r) in row.iter().enumerate() {
                design[(s, i)] = *r;
            }
        }
        let gram = design.transpose() * &design;
        Regression {
            projector: pseudo_inverse_symmetric(gram) * design.transpose(),
        }
    }

    fn solve(&self, forces: &[f64]) -> Vec<f64> {
        (&self.projector * DVector::from_column_slice(forces))
            .iter()
            .copied()
            .collect()
    }
}

/// Pseudo-inverse of a symmetric positive semi-definite matrix: eigenvalues below n·ε of the
/// largest are dropped.
fn pseudo_inverse_symmetric(m: DMatrix<f64>) -> DMatrix<f64> {
    let n = m.nrows();
    let eigen = m.symmetric_eigen();
    let largest = eigen
        .eigenvalues
        .iter()
        .fold(0.0_f64, |a, v| a.max(v.abs()));
    let cutoff = largest * n as f64 * f64::EPSILON;
    let inverted = eigen
        .eigenvalues
        .map(|v| if v.abs() > cutoff { 1.0 / v } else { 0.0 });
    &eigen.eigenvectors * DMatrix::from_diagonal(&inverted) * eigen.eigenvectors.transpose()
}

/// The mean of the channel's fits over the demonstrations, with the spread of each weight.
fn average(channel: super::Channel, fits: &[&ChannelFit]) -> ChannelPrimitive {
    let n = fits.len() as f64;
    let mean = |f: &dyn Fn(&ChannelFit) -> f64| fits.iter().map(|x| f(x)).sum::<f64>() / n;
    let count = fits[0].weights.len();
    let weights: Vec<f64> = (0..count).map(|i| mean(&|f| f.weights[i])).collect();
    let spread = (0..count)
        .map(|i| {
            if fits.len() < 2 {
                return 0.0;
            }
            let var = fits
                .iter()
                .map(|f| (f.weights[i] - weights[i]).powi(2))
                .sum::<f64>()
                / (n - 1.0);
            var.sqrt()
        })
        .collect();
    ChannelPrimitive {
        channel,
        start: mean(&|f| f.start),
        goal: mean(&|f| f.goal),
        start_velocity: mean(&|f| f.start_velocity),
        weights,
        spread,
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    use crate::dmp::sampled_joint as demo;

    #[test]
    fn a_spline_through_a_cubic_is_close_and_passes_through_the_knots() {
        let t: Vec<f64> = (0..11).map(|i| i as f64 * 0.1).collect();
        let y: Vec<f64> = t.iter().map(|x| (3.0 * x).sin()).collect();
        let at: Vec<f64> = (0..=100).map(|i| i as f64 * 0.01).collect();
        let out = resample_cubic(&t, &y, &at);
        for (k, v) in out.iter().enumerate() {
            assert!((v - (3.0 * at[k]).sin()).abs() < 2e-3, "{k}");
        }
        assert!((out[50] - y[5]).abs() < 1e-12);
    }

    #[test]
    fn bad_demonstrations_are_typed_errors() {
        let p = Parameters::default();
        let one = demo(1, |_| 0.0);
        assert!(matches!(
            learn(&[one], &p),
            Err(DmpError::TooFewFrames { frames: 1, .. })
        ));
        let mut nan = demo(50, |t| t);
        nan.values[7] = f64::NAN;
        assert!(matches!(
            learn(&[nan], &p),
            Err(DmpError::NotFinite { frame: 7, .. })
        ));
        let mut other = demo(50, |t| t);
        other.channels[0].name = "k".into();
        assert!(matches!(
            learn(&[demo(50, |t| t), other], &p),
            Err(DmpError::ChannelMismatch { demo: 1, .. })
        ));
        assert!(matches!(learn(&[], &p), Err(DmpError::Empty)));
    }

    #[test]
    fn a_constant_channel_is_a_flat_primitive() {
        for formulation in [Formulation::Ijspeert2002, Formulation::Ijspeert2013] {
            let p = Parameters {
                formulation,
                ..Parameters::default()
            };
            let learned = learn(&[demo(80, |_| 0.4)], &p).unwrap();
            assert!(learned.warnings.is_empty());
            assert!(learned.primitive.channels[0]
                .weights
                .iter()
                .all(|w| w.abs() < 1e-9));
        }
    }

    #[test]
    fn a_2002_channel_that_returns_to_its_start_warns() {
        let p = Parameters {
            formulation: Formulation::Ijspeert2002,
            ..Parameters::default()
        };
        let learned = learn(&[demo(101, |t| (std::f64::consts::PI * t).sin())], &p).unwrap();
        assert_eq!(learned.warnings[0].kind, WarningKind::DataDropped);
    }

    #[test]
    fn two_demonstrations_average_with_spread() {
        let p = Parameters::default();
        let a = demo(101, |t| t * t);
        let b = demo(101, |t| 2.0 * t * t);
        let learned = learn(&[a, b], &p).unwrap().primitive;
        let c = &learned.channels[0];
        assert!((c.goal - 1.5).abs() < 1e-12);
        assert!(c.spread.iter().any(|s| *s > 0.0));
        assert_eq!(learned.demonstrations, 2);
    }
}
