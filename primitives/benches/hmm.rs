//! Baum–Welch training of a left-right HMM ([`GaussianHmm::train`]) side by side with PyPI
//! hmmlearn on the same observations, initial parameters and iteration count:
//! `cargo bench -p mmm-primitives --bench hmm`.
//!
//! - `hmm_train/keypoints`: the size `mmm keypoints` trains on — 10 sequences of 30 key points,
//!   5 features, 8 states, 50 iterations;
//! - `hmm_train/long`: 4 sequences of 2,500 frames, 3 features, 10 states, 20 iterations.
//!
//! After criterion's figure for ours, each case runs `benches/peers/hmmlearn_train.py` (through
//! `$MMM_PYTHON`, else `.ci/venv/bin/python`, else `python3`) on the same data and prints its
//! median time, the ratio and both final log-likelihoods. Without a Python with hmmlearn the
//! peer is skipped with a message.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use mmm_primitives::hmm::{GaussianHmm, TrainOptions};
use serde_json::json;

/// One benchmark case: the sequences and the initial model.
struct Case {
    name: &'static str,
    sequences: Vec<Vec<f64>>,
    initial: GaussianHmm,
    iterations: usize,
}

/// `count` sequences of `frames` frames: smooth curves through `features` channels with a
/// deterministic wobble, each a little faster or slower.
fn sequences(count: usize, frames: usize, features: usize) -> Vec<Vec<f64>> {
    (0..count)
        .map(|k| {
            let speed = 1.0 + 0.05 * k as f64;
            (0..frames)
                .flat_map(|t| {
                    let u = (t as f64 / frames as f64 * speed).min(1.0);
                    (0..features).map(move |c| {
                        let wobble = ((t * 7919 + c * 104_729 + k * 31) % 97) as f64 / 97.0;
                        (u * (2.0 + c as f64)).sin() * (1.0 + c as f64) + 0.05 * wobble
                    })
                })
                .collect()
        })
        .collect()
}

fn case(
    name: &'static str,
    count: usize,
    frames: usize,
    features: usize,
    states: usize,
    iterations: usize,
) -> Case {
    let sequences = sequences(count, frames, features);
    let slices: Vec<&[f64]> = sequences.iter().map(Vec::as_slice).collect();
    let initial = GaussianHmm::left_right(states, features, &slices).unwrap();
    Case {
        name,
        sequences,
        initial,
        iterations,
    }
}

fn options(iterations: usize) -> TrainOptions {
    TrainOptions {
        max_iterations: iterations,
        tolerance: f64::NEG_INFINITY,
    }
}

/// Train a copy of the initial model; returns the total log-likelihood after training.
fn train(case: &Case) -> f64 {
    let slices: Vec<&[f64]> = case.sequences.iter().map(Vec::as_slice).collect();
    let mut model = case.initial.clone();
    model.train(&slices, options(case.iterations)).unwrap();
    slices.iter().map(|s| model.score(s).unwrap()).sum()
}

/// The data set as `benches/peers/hmmlearn_train.py` reads it.
fn write_data(case: &Case, path: &Path) {
    let m = &case.initial;
    let rows = |v: &[f64], w: usize| v.chunks(w).map(<[f64]>::to_vec).collect::<Vec<_>>();
    let doc = json!({
        "states": m.states,
        "iterations": case.iterations,
        "initial": {
            "start_prob": m.start_prob,
            "transitions": rows(&m.transitions, m.states),
            "means": rows(&m.means, m.features),
            "covariances": rows(&m.variances, m.features),
        },
        "observations": case.sequences.iter().map(|s| rows(s, m.features)).collect::<Vec<_>>(),
    });
    std::fs::write(path, serde_json::to_vec(&doc).unwrap()).unwrap();
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn python() -> Option<PathBuf> {
    let candidates = [
        std::env::var_os("MMM_PYTHON").map(PathBuf::from),
        Some(workspace_root().join(".ci/venv/bin/python")),
        Some(PathBuf::from("python3")),
    ];
    candidates.into_iter().flatten().find(|p| {
        std::process::Command::new(p)
            .args(["-c", "import hmmlearn"])
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

/// hmmlearn's median time on the case, and its final log-likelihood.
fn peer(case: &Case) -> Option<(f64, f64)> {
    let Some(python) = python() else {
        eprintln!("no Python with hmmlearn ($MMM_PYTHON, .ci/venv): peer skipped");
        return None;
    };
    let dir = workspace_root().join("target/bench-data");
    std::fs::create_dir_all(&dir).unwrap();
    let data = dir.join(format!("hmm_{}.json", case.name));
    write_data(case, &data);
    let out = std::process::Command::new(python)
        .arg(workspace_root().join("benches/peers/hmmlearn_train.py"))
        .arg(&data)
        .arg("5")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let value = |key: &str| -> Option<f64> {
        text.lines()
            .find_map(|l| l.strip_prefix(key))
            .and_then(|v| v.trim().parse().ok())
    };
    Some((value("seconds_median")?, value("log_likelihood")?))
}

fn hmm_train(c: &mut Criterion) {
    let cases = [
        case("keypoints", 10, 30, 5, 8, 50),
        case("long", 4, 2500, 3, 10, 20),
    ];
    let mut group = c.benchmark_group("hmm_train");
    group.sample_size(10);
    for case in &cases {
        group.bench_function(case.name, |b| b.iter(|| train(case)));
        let start = Instant::now();
        let ours_ll = train(case);
        let ours_s = start.elapsed().as_secs_f64();
        if let Some((theirs_s, theirs_ll)) = peer(case) {
            println!(
                "hmm_train/{}: ours {:.3} ms (one run), hmmlearn {:.3} ms (median of 5), ratio {:.1}×; \
                 log-likelihood ours {ours_ll} hmmlearn {theirs_ll}",
                case.name,
                ours_s * 1e3,
                theirs_s * 1e3,
                theirs_s / ours_s
            );
        }
    }
    group.finish();
}

criterion_group!(benches, hmm_train);
criterion_main!(benches);
