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
