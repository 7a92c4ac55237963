//! The Interaction ProMP against a plain numpy implementation (`tools/ipromp_reference.py`: batch
//! Gaussian conditioning on all passer frames seen so far, instead of the precomputed per-frame
//! Kalman gains): the log posterior of every candidate duration and the receiver predicted under the
//! MAP duration and the posterior mixture, at every frame of a test trial, within 1e-9.

use mmm_handover::promp::{Demo, Ipromp, PhaseEstimate, Promp, PrompParams};
use serde_json::{json, Value};

/// A reach of `frames` frames: passer (3 coordinates) towards a goal, receiver (3) meeting it late.
fn demo(n: usize, frames: usize) -> Demo {
    let goal = [0.4 + 0.01 * n as f64, -0.1 + 0.02 * (n % 3) as f64, 0.2];
    let s = |i: usize| {
        let z = i as f64 / (frames - 1) as f64;
        z * z * (3.0 - 2.0 * z)
    };
    Demo {
        passer: (0..frames)
            .flat_map(|i| goal.map(|g| g * s(i) + 0.003 * ((i * 7 + n) % 5) as f64))
            .collect(),
        receiver: (0..frames)
            .flat_map(|i| goal.map(|g| 0.8 - (0.8 - g) * s(i).powi(2)))
            .collect(),
    }
}

#[test]
fn kalman_streaming_matches_numpy_batch_conditioning() {
    let Some(python) = mmm_testdata::numpy_python() else {
        return;
    };
    let demos: Vec<Demo> = (0..14).map(|n| demo(n, 18 + 2 * (n % 7) + n / 7)).collect();
    let test = demo(20, 25);
    let params = PrompParams {
        bases: 7,
        width: 1.2,
        ridge: 1e-3,
        obs_noise_m: 0.01,
        phase: PhaseEstimate::Map,
    };
    let dir = tempfile::tempdir().expect("temp dir");
    let (input, output) = (dir.path().join("in.json"), dir.path().join("out.json"));
    let demo_json: Vec<Value> = demos
        .iter()
        .map(|d| json!({"passer": d.passer, "receiver": d.receiver}))
        .collect();
    let doc = json!({"params": params, "passer_dim": 3, "receiver_dim": 3,
        "demos": demo_json, "test_passer": test.passer});
    std::fs::write(&input, doc.to_string()).expect("write input");
    let script = mmm_testdata::workspace_root().join("tools/ipromp_reference.py");
    let status = std::process::Command::new(python)
        .arg(&script)
        .args([&input, &output])
        .status()
        .expect("run python");
    assert!(status.success(), "{} failed", script.display());
    let reference: Value =
        serde_json::from_str(&std::fs::read_to_string(&output).expect("output")).expect("json");

    for (phase, key) in [
        (PhaseEstimate::Map, "map"),
        (PhaseEstimate::Mixture, "mixture"),
    ] {
        let p = PrompParams {
            phase,
            ..params.clone()
        };
        let ip = Ipromp::new(Promp::fit(&demos, 3, 3, &p).expect("fit")).expect("gains");
        let mut stream = ip.stream();
        let mut receiver = [0.0; 3];
        for t in 0..test.passer.len() / 3 {
            stream.push(&test.passer[3 * t..3 * t + 3], &mut receiver);
            let expected = reference[key][t].as_array().expect("row");
            for (r, e) in receiver.iter().zip(expected) {
                let e = e.as_f64().expect("number");
                assert!((r - e).abs() < 1e-9, "{key} frame {t}: {r} vs numpy {e}");
            }
            let posts = reference["log_posterior"][t].as_array().expect("row");
            for (c, (ours, theirs)) in stream.log_posterior().iter().zip(posts).enumerate() {
                match (ours, theirs.as_f64()) {
                    (Some(a), Some(b)) => assert!(
                        (a - b).abs() < 1e-9 * b.abs().max(1.0),
                        "frame {t} candidate {c}: log posterior {a} vs numpy {b}"
                    ),
                    (None, None) => {}
                    other => panic!("frame {t} candidate {c}: ruled out in one only: {other:?}"),
                }
            }
        }
    }
}
