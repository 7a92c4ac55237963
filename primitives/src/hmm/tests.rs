#![allow(clippy::unwrap_used)]
use super::*;

/// A sequence of `frames` one-feature frames: a ramp from 0 to 3 with a deterministic wobble.
fn ramp(frames: usize) -> Vec<f64> {
    (0..frames)
        .map(|t| 3.0 * t as f64 / frames as f64 + 0.05 * ((t * 7919) % 13) as f64 / 13.0)
        .collect()
}

fn two_state() -> GaussianHmm {
    GaussianHmm {
        states: 2,
        features: 1,
        start_prob: vec![0.6, 0.4],
        transitions: vec![0.7, 0.3, 0.2, 0.8],
        means: vec![0.0, 1.0],
        variances: vec![0.5, 2.0],
    }
}

/// The likelihood by enumerating every state path of a short sequence.
fn brute_force_likelihood(model: &GaussianHmm, seq: &[f64]) -> f64 {
    let n = model.states;
    let log_b = model.log_emissions(seq);
    let frames = seq.len();
    let mut total = 0.0;
    for code in 0..n.pow(frames as u32) {
        let path: Vec<usize> = (0..frames).map(|t| code / n.pow(t as u32) % n).collect();
        let mut p = model.start_prob[path[0]] * log_b[path[0]].exp();
        for t in 1..frames {
            p *= model.transitions[path[t - 1] * n + path[t]] * log_b[t * n + path[t]].exp();
        }
        total += p;
    }
    total.ln()
}

#[test]
fn the_forward_recursion_sums_every_path() {
    let model = two_state();
    let seq = [0.1, 0.9, -0.3, 1.7, 0.4];
    let expected = brute_force_likelihood(&model, &seq);
    let score = model.score(&seq).unwrap();
    assert!((score - expected).abs() < 1e-12, "{score} vs {expected}");
}

#[test]
fn backward_and_forward_give_the_same_likelihood() {
    let model = two_state();
    let seq = [0.1, 0.9, -0.3, 1.7, 0.4];
    let log_b = model.log_emissions(&seq);
    let (log_prob, _) = model.forward(&log_b);
    let beta = model.backward(&log_b);
    let from_beta = log_sum_exp((0..2).map(|s| model.start_prob[s].ln() + log_b[s] + beta[s]));
    assert!((log_prob - from_beta).abs() < 1e-12);
}

/// 10,000 frames: a plain product of probabilities would underflow after a few hundred frames;
/// the log-space recursions stay finite and training still improves the fit.
#[test]
fn ten_thousand_frames_do_not_underflow() {
    let seq = ramp(10_000);
    let mut model = GaussianHmm::left_right(5, 1, &[&seq]).unwrap();
    let before = model.score(&seq).unwrap();
    assert!(before.is_finite() && before < -1000.0, "{before}");
    let training = model
        .train(
            &[&seq],
            TrainOptions {
                max_iterations: 5,
                tolerance: 0.0,
            },
        )
        .unwrap();
    let after = model.score(&seq).unwrap();
    assert!(after.is_finite() && after > before, "{before} → {after}");
    assert!(training.log_likelihoods.iter().all(|l| l.is_finite()));
    assert!(model
        .variances
        .iter()
        .chain(&model.means)
        .all(|v| v.is_finite()));
    let (_, path) = model.viterbi(&seq).unwrap();
    assert_eq!(path[0], 0);
    assert!(
        path.windows(2).all(|w| w[1] >= w[0]),
        "a left-right path never goes back"
    );
}

#[test]
fn the_left_right_mask_stays_zero_and_likelihood_rises() {
    let a = ramp(300);
    let b: Vec<f64> = ramp(240).iter().map(|x| x * 1.1).collect();
    let mut model = GaussianHmm::left_right(4, 1, &[&a, &b]).unwrap();
    let zeros: Vec<usize> = (0..16).filter(|&i| model.transitions[i] == 0.0).collect();
    assert_eq!(zeros.len(), 7, "{:?}", model.transitions);
    let training = model
        .train(
            &[&a, &b],
            TrainOptions {
                max_iterations: 30,
                tolerance: 0.0,
            },
        )
        .unwrap();
    assert_eq!(training.iterations, 30);
    for &i in &zeros {
        assert_eq!(model.transitions[i], 0.0, "transition {i} left zero");
    }
    assert_eq!(model.start_prob[1..], [0.0, 0.0, 0.0]);
    for w in training.log_likelihoods.windows(2) {
        assert!(w[1] >= w[0] - 1e-8, "EM never lowers the likelihood: {w:?}");
    }
    model.check().unwrap();
}

#[test]
fn training_stops_on_the_tolerance() {
    let a = ramp(200);
    let mut model = GaussianHmm::left_right(3, 1, &[&a]).unwrap();
    let training = model
        .train(
            &[&a],
            TrainOptions {
                max_iterations: 500,
                tolerance: 1e-3,
            },
        )
        .unwrap();
    assert!(training.converged && training.iterations < 500);
}

#[test]
fn viterbi_follows_clear_states() {
    let model = GaussianHmm {
        states: 3,
        features: 2,
        start_prob: vec![1.0, 0.0, 0.0],
        transitions: vec![0.5, 0.5, 0.0, 0.0, 0.5, 0.5, 0.0, 0.0, 1.0],
        means: vec![0.0, 0.0, 5.0, 5.0, 10.0, 0.0],
        variances: vec![1.0; 6],
    };
    let seq = [0.1, -0.2, 0.3, 0.1, 5.2, 4.9, 9.8, 0.2, 10.1, -0.1];
    let (log_prob, path) = model.viterbi(&seq).unwrap();
    assert_eq!(path, [0, 0, 1, 2, 2]);
    assert!(log_prob < model.score(&seq).unwrap());
}

#[test]
fn bad_observations_and_parameters_are_errors() {
    let model = two_state();
    assert!(matches!(
        model.score(&[0.0, f64::NAN]),
        Err(HmmError::NotFinite { frame: 1, .. })
    ));
    assert!(matches!(model.score(&[]), Err(HmmError::NoFrames { .. })));
    let mut broken = two_state();
    broken.transitions[0] = 0.9;
    assert!(matches!(
        broken.score(&[0.0]),
        Err(HmmError::NotADistribution { row: 0, .. })
    ));
    broken = two_state();
    broken.variances[1] = 0.0;
    assert!(matches!(
        broken.check(),
        Err(HmmError::Covariance { state: 1, .. })
    ));
    assert!(matches!(
        GaussianHmm::left_right(0, 1, &[&[1.0]]),
        Err(HmmError::Empty { .. })
    ));
    let mut one = GaussianHmm::left_right(2, 1, &[&[1.0]]).unwrap();
    one.train(&[&[1.0]], TrainOptions::default()).unwrap();
    one.check().unwrap();
}
