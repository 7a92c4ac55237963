//! End-to-end checks on the synthetic fixture (no corpus needed).

use mmm_handover::recognize::{estimate_state, passer_states, predict, recognize};
use mmm_handover::search::{DenseViterbi, SearchParams, Searcher};
use mmm_handover::{
    build, evaluate, evaluate_held_out, synthesize, synthetic, BuildParams, Database, Error,
    EvalParams, MarkerSelection, Method, SynthParams, Synthesizer,
};

fn fixture() -> (Vec<(String, mmm::MotionFile)>, Database) {
    let clips = synthetic::clips(30, 40, 9);
    let db = build(&clips[2..], "passer", "receiver", &BuildParams::default()).expect("build");
    (clips, db)
}

#[test]
fn batch_equals_streaming_and_beats_doing_nothing() {
    let (clips, db) = fixture();
    let params = SynthParams::default();
    let (out, report) = synthesize(&db, &clips[0].1, &params).expect("synthesize");
    let m = out
        .motion("receiver")
        .and_then(|m| m.markers())
        .expect("receiver markers");
    assert_eq!(m.frames(), report.frames);
    let mut s = Synthesizer::new(&db, params);
    let passer = clips[0]
        .1
        .motion("passer")
        .and_then(|m| m.markers())
        .expect("passer");
    for i in 0..passer.frames() {
        let pose = s.push(passer.timesteps_s[i], &[passer.positions_mm[i]]);
        let (a, b) = (pose.positions_mm[0], m.positions_mm[i]);
        assert!(
            (0..3).all(|k| (a[k] - b[k]).abs() < 1e-6),
            "frame {i}: {a:?} vs {b:?}"
        );
    }
    let rmse = report.rmse_mm.expect("truth present");
    assert!(rmse < 250.0, "rmse {rmse} mm"); // sanity only; accuracy is checked by the evaluations
    assert!(report.mean_sq_error_m2_last_0_5s.expect("tail") < 0.1);
}

/// `passer_offset` = 1 moves the synthesised receiver by the passer's residual: the observed hand
/// minus the weighted passer means of the same nodes (the search is unchanged).
#[test]
fn passer_offset_adds_the_passer_residual() {
    let (clips, db) = fixture();
    let relative = SynthParams {
        passer_offset: 1.0,
        ..SynthParams::default()
    };
    let mut plain = Synthesizer::new(&db, SynthParams::default());
    let mut shifted = Synthesizer::new(&db, relative);
    let passer = clips[1]
        .1
        .motion("passer")
        .and_then(|m| m.markers())
        .expect("passer");
    let layer = db.bottom();
    for i in 0..passer.frames() {
        let (t, p) = (passer.timesteps_s[i], [passer.positions_mm[i]]);
        let (a, b) = (plain.push(t, &p), shifted.push(t, &p));
        assert_eq!((&a.nodes, &a.weights), (&b.nodes, &b.weights));
        for (k, observed_mm) in p[0].iter().enumerate() {
            let fitted: f64 = a
                .nodes
                .iter()
                .zip(&a.weights)
                .map(|(&n, w)| w * db.cluster(layer, n).passer.mean[k])
                .sum();
            let residual_mm = observed_mm - 1e3 * fitted;
            let moved = b.positions_mm[0][k] - a.positions_mm[0][k];
            assert!(
                (moved - residual_mm).abs() < 1e-6,
                "frame {i}: {moved} vs {residual_mm}"
            );
        }
    }
}

#[test]
fn save_load_round_trip_and_corruption() {
    let (_, db) = fixture();
    let dir = std::env::temp_dir().join(format!("mmm-handover-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    let path = dir.join("db.mmmdb");
    db.save(&path).expect("save");
    assert_eq!(Database::load(&path).expect("load"), db);
    let mut bytes = std::fs::read(&path).expect("read");
    bytes.truncate(bytes.len() / 2);
    assert!(matches!(
        Database::from_bytes(&bytes),
        Err(Error::Corrupt { .. })
    ));
    assert!(matches!(
        Database::load(&dir.join("missing.mmmdb")),
        Err(Error::Io { .. })
    ));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn top_down_search_finds_the_dense_optimum_on_training_data() {
    let (clips, db) = fixture();
    let states = passer_states(&db, &clips[5].1).expect("states");
    let d = db.passer_dim();
    let dense = DenseViterbi::new(&db, db.bottom());
    let mut searcher = Searcher::new();
    let (mut equal, mut total) = (0, 0);
    for t in 3..states.len() / d {
        let window = &states[(t - 3) * d..t * d];
        let (_, best) = dense.search(&db, window);
        let found = searcher.search(&db, window, &SearchParams::default());
        let cost = found.first().map(|c| c.cost).expect("a candidate");
        assert!(cost >= best - 1e-9, "top-down beat the exact optimum");
        equal += usize::from((cost - best).abs() < 1e-6);
        total += 1;
    }
    assert!(
        equal * 10 >= total * 8,
        "top-down optimal in only {equal}/{total} windows"
    );
}

#[test]
fn recognition_estimation_prediction() {
    let (clips, db) = fixture();
    let states = passer_states(&db, &clips[7].1).expect("states");
    let layer = db.bottom();
    let ranked = recognize(&db, &states, layer);
    assert_eq!(ranked.len(), db.clips.len());
    let rank = ranked
        .iter()
        .position(|r| r.name == "clip_7")
        .expect("ranked");
    assert!(rank < 5, "clip_7 ranked {rank}: {:?}", &ranked[..4]);
    let (node, _) = estimate_state(&db, &states[..4 * db.passer_dim()], layer).expect("state");
    let next = predict(&db, layer, node, 1);
    let total: f64 = next.iter().map(|e| e.1).sum();
    assert!((total - 1.0).abs() < 1e-9 || next.is_empty());
}

#[test]
fn leave_one_out_evaluation_runs_and_prints() {
    let clips = synthetic::clips(10, 30, 4);
    let p = EvalParams {
        timing_widths: vec![1, 3],
        timing_clips: 2,
        ..EvalParams::default()
    };
    let e = evaluate(&clips, "passer", "receiver", &p).expect("evaluate");
    assert_eq!(e.folds, 10);
    assert_eq!(e.methods.len(), 6);
    for m in &e.methods {
        let i = m.figures.trial_rmse;
        assert!(i.lo_mm <= i.mm && i.mm <= i.hi_mm, "{}: {i:?}", m.method);
        assert_eq!(
            m.told_duration,
            matches!(m.id, Method::Mean | Method::IprompOracle)
        );
        assert!(m.figures.last_half_pooled_rmse.mm.is_finite());
    }
    assert_eq!(e.differences.len(), 5);
    let ip = e.score(Method::Ipromp).expect("IProMP scored");
    assert!(ip.clip_rmse_mm < 200.0, "IProMP {:.1} mm", ip.clip_rmse_mm);
    let text = e.to_string();
    assert!(text.contains("kNN-5") && text.contains("IProMP") && text.contains("oracle"));
    let json = serde_json::to_value(&e).expect("json");
    assert!(json["methods"][0]["rmse_mm"].as_f64().is_some());
}

/// Held-out protocol: each group of the test set against a database of the other groups of the
/// training set, never its own.
#[test]
fn held_out_evaluation_excludes_the_test_group() {
    let train = synthetic::clips(12, 30, 5);
    let test = synthetic::clips(6, 30, 6);
    // Groups by the last digit of the clip name: clip_0 … clip_5 in test, 0 … 9 (and 10, 11) in train.
    let p = EvalParams {
        group_by: Some(r"(\d)$".into()),
        timing_widths: vec![2],
        timing_clips: 1,
        ..EvalParams::default()
    };
    let e = evaluate_held_out(&train, &test, "passer", "receiver", &p).expect("evaluate");
    assert_eq!((e.folds, e.clips), (6, 6));
    // Every fold leaves out one or two of the 12 training clips (digits 0 and 1 occur twice).
    assert!(e.db_frames < 12.0 * 30.0 * 1.2 && e.db_frames > 10.0 * 30.0 * 0.8);
    // Per-group figures: one row per test group, every test trial counted once.
    let groups = &e.methods[0].groups;
    assert_eq!(groups.len(), 6);
    assert_eq!(groups.iter().map(|g| g.trials).sum::<usize>(), 6);
    let no_groups = EvalParams {
        group_by: None,
        ..p
    };
    assert!(evaluate_held_out(&train, &test, "passer", "receiver", &no_groups).is_err());
}

#[test]
fn bad_inputs_are_errors() {
    let clips = synthetic::clips(3, 20, 1);
    assert!(matches!(
        build(&clips, "nobody", "receiver", &BuildParams::default()),
        Err(Error::MissingMotion { .. })
    ));
    assert!(matches!(
        build(&[], "passer", "receiver", &BuildParams::default()),
        Err(Error::InvalidParam { .. })
    ));
    let bad = BuildParams {
        markers: "LKNE".parse().expect("list"),
        ..BuildParams::default()
    };
    assert!(matches!(
        build(&clips, "passer", "receiver", &bad),
        Err(Error::MissingLabel { .. })
    ));
    let p = EvalParams {
        group_by: Some("(".into()),
        ..EvalParams::default()
    };
    assert!(matches!(
        evaluate(&clips, "passer", "receiver", &p),
        Err(Error::Regex(_))
    ));
}

/// Passer and receiver given only as joint angles: both get the reference model's virtual markers
/// by FK, the database stores the receiver's mean joint angles per node, and the synthesised
/// receiver comes out with markers and joint angles (and the observed receiver root), as MMM.
#[test]
fn joint_angle_motions_in_and_out() {
    let clips = synthetic::joint_clips(31, 40, 4);
    let arm = MarkerSelection::List(vec!["RWPS".into(), "RFRA".into(), "RUPA".into()]);
    let mut params = BuildParams {
        markers: arm.clone(),
        receiver_markers: arm,
        ..BuildParams::default()
    };
    params.tree.min_frames = 16;
    let db = build(&clips[1..], "passer", "receiver", &params).expect("build");
    assert_eq!(db.meta.receiver_joints, synthetic::ARM_JOINTS);
    assert_eq!(db.meta.receiver_labels, ["RWPS", "RFRA", "RUPA"]);
    let db = Database::from_bytes(&db.to_bytes()).expect("round trip");
    let (out, report) = synthesize(&db, &clips[0].1, &SynthParams::default()).expect("synth");
    let mut xml = Vec::new();
    mmm::xml::write(&out, &mut xml, mmm::Format::V2).expect("write");
    let out = mmm::xml::from_bytes(&xml).expect("read back");
    let motion = &out.motions[0];
    let kinematic = motion.kinematic_sensors().next().expect("joint angles");
    assert_eq!(kinematic.joints, synthetic::ARM_JOINTS);
    let truth = clips[0].1.motion("receiver").expect("receiver");
    let truth = truth.kinematic_sensors().next().expect("truth joints");
    assert_eq!(kinematic.frames(), truth.frames());
    assert!(motion.model_pose().is_some(), "receiver root pose");
    // At the handover the synthesised arm posture is close to the true one.
    let last = truth.frames() - 1;
    for (q, t) in kinematic.frame(last).iter().zip(truth.frame(last)) {
        assert!((q - t).abs() < 0.2, "joint {q:.3} vs {t:.3} rad");
    }
    assert!(report.rmse_mm.expect("truth given") < 150.0, "{report:?}");
}
