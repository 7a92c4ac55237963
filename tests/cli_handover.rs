//! End-to-end tests of `mmm handover` on the KTH handover CSVs.

use std::path::{Path, PathBuf};

mod common;
use common::{mmm, s};

fn csvs(dir: &Path, count: usize) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("dir")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    files.sort();
    files.truncate(count);
    files
}

#[test]
fn build_info_and_synthesize() {
    let Some(kth) = mmm_testdata::corpus("handover/kth_stl_handovers") else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let db = dir.path().join("kth.mmmdb");
    let train = csvs(&kth.join("learning_data"), 60);
    let mut args = vec![
        "handover",
        "build",
        "-o",
        s(&db),
        "--passer",
        "giver",
        "--receiver",
        "taker",
    ];
    args.extend(train.iter().map(|p| s(p)));
    let out = mmm(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let info = mmm(&["info", s(&db), "--json"]);
    let info: serde_json::Value = serde_json::from_slice(&info.stdout).expect("JSON");
    assert_eq!(info["clips"], 60);
    let observed = &csvs(&kth.join("validation_data"), 1)[0];
    let receiver = dir.path().join("taker.xml");
    let report = dir.path().join("report.json");
    let out = mmm(&[
        "handover",
        "synthesize",
        s(&db),
        s(observed),
        "-o",
        s(&receiver),
        "--report",
        s(&report),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).expect("report")).expect("JSON");
    for key in [
        "frames",
        "rmse_mm",
        "mean_sq_error_m2_last_0_5s",
        "search_us_median",
        "search_us_p95",
    ] {
        assert!(report.get(key).is_some(), "{key} missing from {report}");
    }
    let synthesised = mmm::xml::read(&receiver).expect("MMM");
    assert_eq!(
        synthesised.motions[0].markers().expect("markers").labels,
        ["RHand"]
    );
}

/// `mmm handover evaluate --methods … --json`: every method on the same pair folds, with intervals,
/// the methods told the duration flagged, per-pair rows; an unknown method is a usage error.
#[test]
fn evaluate_compares_methods_on_pair_folds() {
    let Some(kth) = mmm_testdata::corpus("handover/kth_stl_handovers/validation_data") else {
        return;
    };
    // Every 6th trial: about 24 trials of the 8 pairs, to keep a debug build quick.
    let trials: Vec<PathBuf> = csvs(&kth, usize::MAX).into_iter().step_by(6).collect();
    let mut args = vec![
        "handover",
        "evaluate",
        "--passer",
        "giver",
        "--receiver",
        "taker",
        "--group-by",
        r"^(P\d+)_",
        "--methods",
        "database,ipromp,mean,knn",
        "--json",
    ];
    args.extend(trials.iter().map(|p| s(p)));
    let out = mmm(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let e: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let methods = e["methods"].as_array().expect("methods");
    let ids: Vec<&str> = methods.iter().filter_map(|m| m["id"].as_str()).collect();
    assert_eq!(ids, ["database", "ipromp", "mean", "knn"]);
    for m in methods {
        let i = &m["figures"]["trial_rmse"];
        let [lo, mm, hi] = ["lo_mm", "mm", "hi_mm"].map(|k| i[k].as_f64().expect("figure"));
        assert!(lo <= mm && mm <= hi && mm > 10.0 && mm < 300.0, "{m}");
        assert_eq!(m["told_duration"], m["id"] == "mean", "{m}");
        assert_eq!(m["groups"].as_array().map(Vec::len), Some(8));
    }
    assert_eq!(e["differences"].as_array().map(Vec::len), Some(3));
    let bad = mmm(&[
        "handover",
        "evaluate",
        s(&trials[0]),
        s(&trials[1]),
        "--passer",
        "giver",
        "--receiver",
        "taker",
        "--methods",
        "database,promp",
    ]);
    assert_eq!(
        bad.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
}
