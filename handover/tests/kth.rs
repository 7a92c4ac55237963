//! The KTH handover corpus (shared data; skipped when absent): train on some pairs, test on others.

use mmm_handover::{evaluate, EvalParams, Method};
use std::path::Path;

/// Trials of the given pairs in `dir`, read through the converters' KTH preset (giver =
/// passer, taker = receiver), every `step`-th trial to keep the run short on two cores.
fn load(dir: &Path, pairs: &[&str], step: usize) -> Vec<(String, mmm::MotionFile)> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("corpus folder")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".csv") && pairs.iter().any(|p| n.starts_with(&format!("{p}_"))))
        .collect();
    names.sort();
    names
        .into_iter()
        .step_by(step)
        .map(|n| {
            let file = mmm_converters::text::kth::read(&dir.join(&n)).expect("KTH CSV");
            (n.trim_end_matches(".csv").to_string(), file)
        })
        .collect()
}

#[test]
fn database_beats_both_baselines_across_pairs() {
    let Some(dir) = mmm_testdata::corpus("handover/kth_stl_handovers/learning_data") else {
        return;
    };
    let clips = load(&dir, &["P1", "P2", "P3", "P4", "P5", "P6"], 3);
    let p = EvalParams {
        group_by: Some(r"^(P\d+)_".into()),
        timing_widths: vec![2, 6],
        timing_clips: 5,
        ..EvalParams::default()
    };
    let e = evaluate(&clips, "giver", "taker", &p).expect("evaluate");
    println!("{e}");
    let [db, mean, knn] =
        [Method::Database, Method::Mean, Method::Knn].map(|m| e.score(m).expect("scored").rmse_mm);
    assert!(
        db < mean,
        "database {db:.1} mm vs mean trajectory {mean:.1} mm"
    );
    assert!(db < knn, "database {db:.1} mm vs kNN {knn:.1} mm");
    assert!(
        e.lead_time.median_s > 0.0,
        "receiver starts after the passer arrives: {:?}",
        e.lead_time
    );
}

/// The reported held-out figure: `validation_data`, leave one pair out, with the defaults (chosen on
/// `learning_data` folds only). The database must beat both baselines and lead the passer.
#[test]
fn validation_pairs_held_out_beat_both_baselines() {
    let Some(dir) = mmm_testdata::corpus("handover/kth_stl_handovers/validation_data") else {
        return;
    };
    let pairs = ["P1", "P2", "P3", "P4", "P5", "P6", "P7", "P8"];
    let clips = load(&dir, &pairs, 1);
    let p = EvalParams {
        group_by: Some(r"^(P\d+)_".into()),
        timing_widths: vec![6],
        timing_clips: 5,
        ..EvalParams::default()
    };
    let e = evaluate(&clips, "giver", "taker", &p).expect("evaluate");
    println!("{e}");
    let [db, mean, knn] =
        [Method::Database, Method::Mean, Method::Knn].map(|m| e.score(m).expect("scored").rmse_mm);
    assert!(
        db < mean && db < knn,
        "database {db:.1} mm, mean {mean:.1} mm, kNN {knn:.1} mm"
    );
    assert!(e.lead_time.median_s > 0.0, "{:?}", e.lead_time);
}
