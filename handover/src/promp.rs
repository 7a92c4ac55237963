//! Interaction ProMP (Maeda et al., IJRR 2017), the peer the database is measured against: one
//! Gaussian over the stacked basis weights of the passer and receiver channels, conditioned online on
//! the passer frames seen so far, with the trial's duration (the phase rate) estimated by the exact
//! marginal likelihood of those frames over a grid of candidate durations.
//!
//! - Bases: `K` Gaussians over phase z ∈ \[0, 1\], centres evenly spaced, normalised to sum to 1 at
//!   every z. Frame i of a trial of T frames has phase i / (T − 1).
//! - Training: per demonstration and channel (one coordinate of one marker), ridge-regressed weights
//!   w = (ΦᵀΦ + λI)⁻¹ Φᵀ y; one Gaussian N(μ_w, Σ_w) over the stacked weights of all demonstrations.
//! - Conditioning: a Kalman update per observed passer frame, y_t = H_t w + ε, ε ~ N(0, σ²I), H_t the
//!   passer rows of Φ at the frame's phase. Covariances, gains and innovation covariances do not depend
//!   on the observed values, so they are precomputed per candidate duration and frame
//!   ([`Ipromp::new`]); a streaming update ([`Stream::push`]) only updates the means and the
//!   log-likelihoods, O(candidates · K · D · d_passer).
//! - Phase: candidates are every duration between the shortest and the longest training trial, with a
//!   prior from the training durations (Gaussian kernel density, Silverman's bandwidth). A candidate
//!   shorter than the frames seen so far is ruled out. The estimate is the most probable candidate
//!   (Maeda's choice) or the posterior mixture ([`PhaseEstimate`]).
//!
//! Coordinates are whatever the caller passes (the evaluation uses the clips' frame, m).

use crate::error::{Error, Result};
use crate::linalg::spd_inverse;
use serde::{Deserialize, Serialize};

/// How the trial's duration is taken from the candidates' posterior.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PhaseEstimate {
    /// The most probable duration (Maeda et al. 2017).
    Map,
    /// The posterior-weighted mean of the candidates' predictions.
    Mixture,
}

/// Hyper-parameters of the Interaction ProMP.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrompParams {
    /// Basis functions per channel.
    pub bases: usize,
    /// Standard deviation of each basis, in units of the spacing of the centres.
    pub width: f64,
    /// Ridge λ of the per-demonstration weight regression.
    pub ridge: f64,
    /// Standard deviation of the observation noise of each passer coordinate, m.
    pub obs_noise_m: f64,
    /// How the duration is estimated.
    pub phase: PhaseEstimate,
}

impl Default for PrompParams {
    /// Chosen on leave-one-pair-out folds of the KTH `learning_data` (BENCHMARKS.md): the basis
    /// count (6–20) and width (0.6–2) hardly matter on these 20–80-frame trials; the ridge (0.1 of
    /// 1e-9–1) and the noise (0.04 m of 0.005–0.08) gain 2 mm over K = 10, λ = 1e-6, σ = 0.02 m.
    fn default() -> Self {
        PrompParams {
            bases: 6,
            width: 1.0,
            ridge: 0.1,
            obs_noise_m: 0.04,
            phase: PhaseEstimate::Map,
        }
    }
}

/// One demonstration: passer and receiver rows (frames × channels, row-major) of equal frame count.
#[derive(Debug, Clone, PartialEq)]
pub struct Demo {
    /// Passer coordinates, `frames × passer_dim`.
    pub passer: Vec<f64>,
    /// Receiver coordinates, `frames × receiver_dim`.
    pub receiver: Vec<f64>,
}

/// The weight distribution: channels are the passer's then the receiver's coordinates, weights
/// channel-major (`w[c · K + k]`).
#[derive(Debug, Clone, PartialEq)]
pub struct Promp {
    params: PrompParams,
    passer_dim: usize,
    receiver_dim: usize,
    mean: Vec<f64>,
    cov: Vec<f64>,
    durations: Vec<usize>,
}

/// Normalised Gaussian bases at phase `z`.
pub fn bases(z: f64, k: usize, width: f64) -> Vec<f64> {
    let spacing = 1.0 / (k.max(2) - 1) as f64;
    let h = width * spacing;
    let raw: Vec<f64> = (0..k)
        .map(|j| (-0.5 * ((z - j as f64 * spacing) / h).powi(2)).exp())
        .collect();
    let sum: f64 = raw.iter().sum();
    raw.into_iter().map(|b| b / sum).collect()
}

/// Phase of frame `i` of a trial of `frames` frames.
fn phase(i: usize, frames: usize) -> f64 {
    (i as f64 / (frames.max(2) - 1) as f64).min(1.0)
}

impl Promp {
    /// Fits the weight distribution to `demos` (at least two, each at least two frames).
    pub fn fit(
        demos: &[Demo],
        passer_dim: usize,
        receiver_dim: usize,
        params: &PrompParams,
    ) -> Result<Promp> {
        check_params(params)?;
        if demos.len() < 2 {
            return Err(Error::param("demos", "need at least two demonstrations"));
        }
        let k = params.bases;
        let channels = passer_dim + receiver_dim;
        let mut weights = Vec::with_capacity(demos.len());
        let mut durations = Vec::with_capacity(demos.len());
        for d in demos {
            let frames = d.passer.len() / passer_dim.max(1);
            if frames < 2 || d.receiver.len() != frames * receiver_dim {
                return Err(Error::param(
                    "demos",
                    "a demonstration with < 2 frames or unequal rows",
                ));
            }
            weights.push(demo_weights(d, frames, (passer_dim, receiver_dim), params)?);
            durations.push(frames);
        }
        let n = channels * k;
        let mut mean = vec![0.0; n];
        for w in &weights {
            mean.iter_mut().zip(w).for_each(|(m, x)| *m += x);
        }
        mean.iter_mut().for_each(|m| *m /= weights.len() as f64);
        let mut cov = vec![0.0; n * n];
        for w in &weights {
            for i in 0..n {
                let di = w[i] - mean[i];
                for j in 0..n {
                    cov[i * n + j] += di * (w[j] - mean[j]);
                }
            }
        }
        let norm = (weights.len() - 1) as f64;
        cov.iter_mut().for_each(|c| *c /= norm);
        Ok(Promp {
            params: params.clone(),
            passer_dim,
            receiver_dim,
            mean,
            cov,
            durations,
        })
    }

    /// The training durations, frames.
    pub fn durations(&self) -> &[usize] {
        &self.durations
    }

    /// Mean weights, channel-major.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }
}

fn check_params(p: &PrompParams) -> Result<()> {
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if p.bases < 2 || p.bases > 100 {
        return Err(Error::param("bases", "between 2 and 100"));
    }
    let ridge_ok = p.ridge.is_finite() && p.ridge >= 0.0;
    if !(positive(p.width) && positive(p.obs_noise_m) && ridge_ok) {
        return Err(Error::param("promp", "width and noise > 0, ridge ≥ 0"));
    }
    Ok(())
}

/// Ridge weights of every channel of one demonstration, passer channels first.
fn demo_weights(
    d: &Demo,
    frames: usize,
    (passer_dim, receiver_dim): (usize, usize),
    p: &PrompParams,
) -> Result<Vec<f64>> {
    let k = p.bases;
    let phi: Vec<Vec<f64>> = (0..frames)
        .map(|i| bases(phase(i, frames), k, p.width))
        .collect();
    let mut gram = vec![0.0; k * k];
    for row in &phi {
        for a in 0..k {
            for b in 0..k {
                gram[a * k + b] += row[a] * row[b];
            }
        }
    }
    (0..k).for_each(|a| gram[a * k + a] += p.ridge);
    let (inv, _) = spd_inverse(&gram, k)
        .ok_or_else(|| Error::param("ridge", "basis Gram matrix singular: raise the ridge"))?;
    let channel = |c: usize| -> Vec<f64> {
        let value = |i: usize| match c < passer_dim {
            true => d.passer[i * passer_dim + c],
            false => d.receiver[i * receiver_dim + c - passer_dim],
        };
        let rhs: Vec<f64> = (0..k)
            .map(|a| (0..frames).map(|i| phi[i][a] * value(i)).sum())
            .collect();
        (0..k)
            .map(|a| (0..k).map(|b| inv[a * k + b] * rhs[b]).sum())
            .collect()
    };
    Ok((0..passer_dim + receiver_dim).flat_map(channel).collect())
}

/// The precomputed Kalman quantities of one frame under one candidate duration.
#[derive(Debug, Clone, PartialEq)]
struct Step {
    /// Bases at the frame's phase.
    phi: Vec<f64>,
    /// Kalman gain, `(channels · K) × passer_dim`.
    gain: Vec<f64>,
    /// Inverse innovation covariance, `passer_dim × passer_dim`.
    s_inv: Vec<f64>,
    /// −½ (d ln 2π + ln |S|).
    log_norm: f64,
}

/// One candidate duration with its prior and per-frame steps.
#[derive(Debug, Clone, PartialEq)]
struct Candidate {
    frames: usize,
    log_prior: f64,
    steps: Vec<Step>,
}

/// A fitted Interaction ProMP with the gains of every candidate duration precomputed.
#[derive(Debug, Clone, PartialEq)]
pub struct Ipromp {
    model: Promp,
    candidates: Vec<Candidate>,
}

impl Ipromp {
    /// Phase estimation over every duration from the shortest to the longest training trial.
    pub fn new(model: Promp) -> Result<Ipromp> {
        let lo = model.durations.iter().copied().min().unwrap_or(2);
        let hi = model.durations.iter().copied().max().unwrap_or(2);
        let frames: Vec<usize> = (lo.max(2)..=hi.max(2)).collect();
        let log_prior = duration_log_prior(&model.durations, &frames);
        Ipromp::with_candidates(model, &frames, &log_prior)
    }

    /// The oracle variant: the trial's duration (`frames`) is given.
    pub fn oracle(model: Promp, frames: usize) -> Result<Ipromp> {
        Ipromp::with_candidates(model, &[frames.max(2)], &[0.0])
    }

    fn with_candidates(model: Promp, frames: &[usize], log_prior: &[f64]) -> Result<Ipromp> {
        let candidates = frames
            .iter()
            .zip(log_prior)
            .map(|(&t, &lp)| {
                Ok(Candidate {
                    frames: t,
                    log_prior: lp,
                    steps: steps(&model, t)?,
                })
            })
            .collect::<Result<_>>()?;
        Ok(Ipromp { model, candidates })
    }

    /// The weight distribution.
    pub fn model(&self) -> &Promp {
        &self.model
    }

    /// Candidate durations, frames, with their log prior.
    pub fn candidates(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.candidates.iter().map(|c| (c.frames, c.log_prior))
    }

    /// A stream at the start of a trial.
    pub fn stream(&self) -> Stream<'_> {
        Stream {
            ipromp: self,
            means: self
                .candidates
                .iter()
                .map(|_| self.model.mean.clone())
                .collect(),
            log_lik: vec![0.0; self.candidates.len()],
            frame: 0,
            innovation: vec![0.0; self.model.passer_dim],
            scaled: vec![0.0; self.model.passer_dim],
        }
    }
}

/// Normalised log prior of each of `frames`: Gaussian kernel density of the training durations,
/// Silverman's bandwidth (at least one frame).
fn duration_log_prior(durations: &[usize], frames: &[usize]) -> Vec<f64> {
    let n = durations.len().max(1) as f64;
    let mean = durations.iter().sum::<usize>() as f64 / n;
    let var = durations
        .iter()
        .map(|&d| (d as f64 - mean).powi(2))
        .sum::<f64>()
        / (n - 1.0).max(1.0);
    let h = (1.06 * var.sqrt() * n.powf(-0.2)).max(1.0);
    let density: Vec<f64> = frames
        .iter()
        .map(|&t| {
            durations
                .iter()
                .map(|&d| (-0.5 * ((t as f64 - d as f64) / h).powi(2)).exp())
                .sum::<f64>()
        })
        .collect();
    let total: f64 = density.iter().sum();
    density.iter().map(|d| (d / total).ln()).collect()
}

/// Kalman steps of every frame of a trial of `frames` frames, from the prior covariance.
fn steps(model: &Promp, frames: usize) -> Result<Vec<Step>> {
    let k = model.params.bases;
    let dp = model.passer_dim;
    let n = model.mean.len();
    let noise = model.params.obs_noise_m.powi(2);
    let mut cov = model.cov.clone();
    let mut out = Vec::with_capacity(frames);
    let mut h_cov = vec![0.0; dp * n];
    for i in 0..frames {
        let phi = bases(phase(i, frames), k, model.params.width);
        // H Σ: row a = Σ_k φ_k Σ[a·K + k, :].
        for a in 0..dp {
            let row = &mut h_cov[a * n..(a + 1) * n];
            row.fill(0.0);
            for (j, &f) in phi.iter().enumerate() {
                let src = &cov[(a * k + j) * n..(a * k + j + 1) * n];
                row.iter_mut().zip(src).for_each(|(r, s)| *r += f * s);
            }
        }
        let mut s = vec![0.0; dp * dp];
        for a in 0..dp {
            for b in 0..dp {
                s[a * dp + b] = (0..k).map(|j| phi[j] * h_cov[a * n + b * k + j]).sum();
            }
            s[a * dp + a] += noise;
        }
        let (s_inv, log_det) = spd_inverse(&s, dp)
            .ok_or_else(|| Error::param("obs_noise_m", "innovation covariance not positive"))?;
        // K = (HΣ)ᵀ S⁻¹, n × dp.
        let mut gain = vec![0.0; n * dp];
        for r in 0..n {
            for b in 0..dp {
                gain[r * dp + b] = (0..dp).map(|a| h_cov[a * n + r] * s_inv[a * dp + b]).sum();
            }
        }
        // Σ ← Σ − K (HΣ).
        for r in 0..n {
            for c in 0..n {
                let update: f64 = (0..dp).map(|a| gain[r * dp + a] * h_cov[a * n + c]).sum();
                cov[r * n + c] -= update;
            }
        }
        let log_norm = -0.5 * (dp as f64 * (2.0 * std::f64::consts::PI).ln() + log_det);
        out.push(Step {
            phi,
            gain,
            s_inv,
            log_norm,
        });
    }
    Ok(out)
}

/// Online conditioning on one trial's passer frames.
#[derive(Debug, Clone)]
pub struct Stream<'a> {
    ipromp: &'a Ipromp,
    means: Vec<Vec<f64>>,
    log_lik: Vec<f64>,
    frame: usize,
    innovation: Vec<f64>,
    scaled: Vec<f64>,
}

impl Stream<'_> {
    /// Conditions on the passer's next frame (`passer_dim` coordinates) and predicts the receiver at
    /// that frame, into `receiver` (`receiver_dim` coordinates).
    pub fn push(&mut self, passer: &[f64], receiver: &mut [f64]) {
        let t = self.frame;
        let (k, dp) = (self.ipromp.model.params.bases, self.ipromp.model.passer_dim);
        for (c, cand) in self.ipromp.candidates.iter().enumerate() {
            let Some(step) = cand.steps.get(t) else {
                continue;
            };
            let mean = &mut self.means[c];
            for ((e, m), &y) in self
                .innovation
                .iter_mut()
                .zip(mean.chunks_exact(k))
                .zip(passer)
            {
                *e = y - dot(&step.phi, m);
            }
            for (s, row) in self.scaled.iter_mut().zip(step.s_inv.chunks_exact(dp)) {
                *s = dot(row, &self.innovation);
            }
            self.log_lik[c] += step.log_norm - 0.5 * dot(&self.innovation, &self.scaled);
            for (m, g) in mean.iter_mut().zip(step.gain.chunks_exact(dp)) {
                *m += dot(g, &self.innovation);
            }
        }
        self.frame += 1;
        self.predict(t, receiver);
    }

    /// Log posterior (unnormalised) of each candidate still possible after the frames seen, in
    /// candidate order; `None` for ruled-out ones.
    pub fn log_posterior(&self) -> Vec<Option<f64>> {
        (0..self.ipromp.candidates.len())
            .map(|c| self.alive_log_posterior(c))
            .collect()
    }

    /// Log posterior of candidate `c` if it is still possible.
    fn alive_log_posterior(&self, c: usize) -> Option<f64> {
        let cand = &self.ipromp.candidates[c];
        (cand.frames >= self.frame).then(|| cand.log_prior + self.log_lik[c])
    }

    /// The receiver at frame `t` from the candidates alive after it.
    fn predict(&self, t: usize, receiver: &mut [f64]) {
        receiver.fill(0.0);
        let count = self.ipromp.candidates.len();
        let best = (0..count)
            .filter_map(|c| self.alive_log_posterior(c).map(|l| (c, l)))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        let Some((best, best_l)) = best else {
            // Longer than every candidate: the longest one, held at its end.
            let last = count - 1;
            let steps = &self.ipromp.candidates[last].steps;
            self.add_receiver(last, steps.len() - 1, 1.0, receiver);
            return;
        };
        match self.ipromp.model.params.phase {
            PhaseEstimate::Map => self.add_receiver(best, t, 1.0, receiver),
            PhaseEstimate::Mixture => {
                let weights: Vec<(usize, f64)> = (0..count)
                    .filter_map(|c| self.alive_log_posterior(c).map(|l| (c, (l - best_l).exp())))
                    .collect();
                let total: f64 = weights.iter().map(|w| w.1).sum();
                for (c, w) in weights {
                    self.add_receiver(c, t, w / total, receiver);
                }
            }
        }
    }

    fn add_receiver(&self, c: usize, t: usize, weight: f64, receiver: &mut [f64]) {
        let model = &self.ipromp.model;
        let k = model.params.bases;
        let phi = &self.ipromp.candidates[c].steps[t].phi;
        let mean = &self.means[c];
        for (r, out) in receiver.iter_mut().enumerate() {
            let ch = model.passer_dim + r;
            *out += weight * dot(phi, &mean[ch * k..(ch + 1) * k]);
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Demonstrations of a passer ramp to `goal` and a receiver mirroring it, of varied durations.
    fn demos() -> Vec<Demo> {
        (0..12)
            .map(|n| {
                let frames = 20 + 2 * n;
                let goal = 0.3 + 0.01 * n as f64;
                let ramp = |i: usize| goal * phase(i, frames);
                Demo {
                    passer: (0..frames).flat_map(|i| [ramp(i), 0.1]).collect(),
                    receiver: (0..frames).map(|i| -ramp(i)).collect(),
                }
            })
            .collect()
    }

    #[test]
    fn bases_sum_to_one() {
        for z in [0.0, 0.37, 1.0] {
            assert!((bases(z, 7, 1.3).iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn conditioning_follows_the_observed_passer() {
        let p = PrompParams {
            obs_noise_m: 0.005,
            ridge: 1e-6,
            ..PrompParams::default()
        };
        let model = Promp::fit(&demos(), 2, 1, &p).expect("fit");
        let ip = Ipromp::new(model).expect("gains");
        assert_eq!(ip.candidates().count(), 23);
        let test = &demos()[5];
        let frames = test.receiver.len();
        let mut s = ip.stream();
        let mut out = [0.0];
        let mut last_err = 0.0;
        for i in 0..frames {
            s.push(&test.passer[2 * i..2 * i + 2], &mut out);
            last_err = (out[0] - test.receiver[i]).abs();
        }
        assert!(last_err < 0.01, "receiver mirrors the passer: {last_err}");
        let post = s.log_posterior();
        let best = (0..post.len())
            .filter_map(|c| post[c].map(|l| (c, l)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .expect("a candidate survives")
            .0;
        let found = ip.candidates[best].frames;
        assert!(found.abs_diff(frames) <= 2, "duration {found} for {frames}");
    }

    #[test]
    fn bad_parameters_are_errors() {
        let p = PrompParams {
            bases: 1,
            ..PrompParams::default()
        };
        assert!(Promp::fit(&demos(), 2, 1, &p).is_err());
        let noiseless = PrompParams {
            obs_noise_m: 0.0,
            ..PrompParams::default()
        };
        assert!(Promp::fit(&demos(), 2, 1, &noiseless).is_err());
        assert!(Promp::fit(&demos()[..1], 2, 1, &PrompParams::default()).is_err());
    }
}
