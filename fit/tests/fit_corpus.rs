//! Marker fitting on real captures: KIT's bimanual MMM 2.0 files (53 KIT markers, with KIT's own
//! fit to compare), a Vicon Plug-in Gait walk, and OpenSim's Gait10dof18musc walk.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use mmm::kinematics::{KinematicTree, Limits, ROOT_COLUMNS};
use mmm::MarkerSensor;
use mmm_fit::marker_set::label_column;
use mmm_fit::solver::{FrameFit, FrameSolver};
use mmm_fit::{calibrate_on, fit, Fit, FitOptions, MarkerSet};

const KIT_FILES: [&str; 2] = [
    "mmm/mmm2_bimanual/Cut_files_motions_3021_Cut1_c_0_05cm_03__0000000000.xml",
    "mmm/mmm2_bimanual/Pour_files_motions_2967_Pour1_cs_ms_0_20l_04__0000000000.xml",
];

/// The `true_*` human motion of a KIT file.
fn kit_human(rel: &str) -> Option<mmm::Motion> {
    let path = mmm_testdata::corpus(rel)?;
    let file = mmm::xml::read(&path).expect("read");
    let human = file
        .motions
        .into_iter()
        .find(|m| m.name.starts_with("true_") && m.kind() == mmm::MotionKind::Human);
    Some(human.expect("true_ human"))
}

/// The `true_*` human of a KIT file: its markers, height and mass.
fn kit_subject(rel: &str) -> Option<(MarkerSensor, f64, f64)> {
    let motion = kit_human(rel)?;
    let sensor = motion.markers().expect("MoCapMarker");
    Some((
        sensor.clone(),
        motion.height_m().expect("height"),
        motion.mass_kg().expect("mass"),
    ))
}

fn kit_fit(rel: &str, calibrate: bool) -> Option<Fit> {
    let (markers, height_m, mass_kg) = kit_subject(rel)?;
    let options = FitOptions {
        marker_set: Some(MarkerSet::builtin("kit").unwrap()),
        height_m: Some(height_m),
        mass_kg: Some(mass_kg),
        calibrate,
        ..FitOptions::default()
    };
    let fit = fit(&markers, &options).expect("fit");
    let r = &fit.report;
    eprintln!(
        "{rel} calibrate={calibrate}: {} of {} frames, RMS mean {:.2} median {:.2} p95 {:.2} mm, {:.0} frames/s",
        r.fitted_frames, r.frames, r.rms_mm_mean, r.rms_mm_median, r.rms_mm_p95, r.frames_per_second
    );
    eprintln!("{:?}", r.per_marker_rms_mm);
    assert_eq!(r.markers_used.len(), 53);
    assert_eq!(r.limit_violations, 0);
    assert_eq!(r.fitted_frames, r.frames);
    Some(fit)
}

/// With the model's nominal marker offsets the least-squares floor on these files is 34–36 mm RMS
/// even with every joint limit removed and the height free
/// ([`kit_nominal_offset_floor_is_the_model_not_the_solver`]); KIT's own fit is 44 mm RMS (37–39 mm
/// mean marker distance): torso, head and elbow markers sit 50–75 mm from where the reference model
/// puts them. The 20 mm target is not reachable without calibration; this guards the floor.
#[test]
fn kit_markers_fit_at_the_nominal_offset_floor() {
    for rel in KIT_FILES {
        let Some(fit) = kit_fit(rel, false) else {
            return;
        };
        assert!(
            fit.report.rms_mm_mean <= 40.0,
            "{rel}: {}",
            fit.report.rms_mm_mean
        );
    }
}

#[test]
fn kit_markers_fit_within_12_mm_calibrated() {
    for rel in KIT_FILES {
        let Some(fit) = kit_fit(rel, true) else {
            return;
        };
        assert!(
            fit.report.rms_mm_mean <= 12.0,
            "{rel}: {}",
            fit.report.rms_mm_mean
        );
    }
}

#[test]
fn kit_height_estimate_is_close_to_the_recorded_height() {
    let Some((markers, height_m, _)) = kit_subject(KIT_FILES[0]) else {
        return;
    };
    let fit = fit(&markers, &FitOptions::default()).expect("fit");
    eprintln!("estimated {:.3} m, recorded {height_m} m", fit.height_m);
    assert!((fit.height_m / height_m - 1.0).abs() <= 0.05);
}

/// The standing height the markers of a Plug-in Gait capture imply: the 95th percentile over frames
/// of the mean height of the four head markers above the floor (z = 0), divided by the height of
/// those markers in the reference model's zero pose as a fraction of body height (0.9497 =
/// (530 + 419.7) / 1000, `reference-model.md` §7).
fn implied_height_m(markers: &MarkerSensor) -> f64 {
    let head: Vec<usize> = ["LFHD", "RFHD", "LBHD", "RBHD"]
        .iter()
        .map(|l| {
            markers
                .labels
                .iter()
                .position(|x| x == l)
                .expect("head marker")
        })
        .collect();
    let mut z: Vec<f64> = (0..markers.frames())
        .filter_map(|f| {
            let v: Vec<f64> = head
                .iter()
                .filter_map(|&p| markers.position_mm(f, p))
                .map(|p| p[2])
                .collect();
            (v.len() == 4).then(|| v.iter().sum::<f64>() / 4.0)
        })
        .collect();
    z.sort_by(f64::total_cmp);
    z[(z.len() - 1) * 95 / 100] / 1000.0 / 0.9497
}

#[test]
fn plug_in_gait_walk_fits_nominal_and_calibrated_and_estimates_the_height() {
    let Some(path) = mmm_testdata::corpus("c3d/pig/PiG_Motion-FlatFoot-Full.c3d") else {
        return;
    };
    let c3d = mmm_converters::c3d::read(&path).expect("read");
    let markers = &c3d.markers.to_marker_sensor();
    let mut options = FitOptions {
        marker_set: Some(MarkerSet::builtin("plug-in-gait").unwrap()),
        ..FitOptions::default()
    };
    let nominal = fit(markers, &options).expect("fit");
    let r = &nominal.report;
    let implied = implied_height_m(markers);
    let vicon = c3d
        .parameters
        .get("PROCESSING", "Height")
        .and_then(|p| p.number());
    eprintln!(
        "PiG: {} of {} frames, {} markers, RMS mean {:.2} median {:.2} p95 {:.2} mm; height estimated {:.3} m, implied by the head markers {:.3} m, Vicon PROCESSING:Height {:?}",
        r.fitted_frames, r.frames, r.markers_used.len(), r.rms_mm_mean, r.rms_mm_median, r.rms_mm_p95, nominal.height_m, implied, vicon
    );
    eprintln!("{:?}", r.per_marker_rms_mm);
    // 35 markers in the capture; RBAK, weight 0 in the set (an asymmetry marker), is not fitted.
    assert_eq!(r.markers_used.len(), 34);
    assert_eq!(r.markers_not_fitted, ["RBAK"]);
    assert_eq!(r.limit_violations, 0);
    // Nominal offsets give 17.8 mm (the bar: 20 mm). It was 34.1 mm with the thigh and
    // tibia wands as fixed points (55–81 mm on them, almost all along the segment: their height is
    // not standardised), RBAK fitted, the pelvis markers 35 mm too low on their segment (the HJC
    // 39 instead of Davis's 60 below the ASIS of a 1 m body) and the heels above the toe markers'
    // height. Now the worst are the head, C7, T10 and STRN (24–32 mm: this subject's head band and
    // chest differ from the KIT subjects the torso offsets come from).
    // 19 mm: the figure with a margin, under the 20.
    assert!(r.rms_mm_mean <= 19.0, "{}", r.rms_mm_mean);
    assert!((nominal.height_m / implied - 1.0).abs() <= 0.05);
    options.calibrate = true;
    let calibrated = fit(markers, &options).expect("fit");
    eprintln!(
        "PiG calibrated: RMS mean {:.2} mm",
        calibrated.report.rms_mm_mean
    );
    assert_eq!(calibrated.report.limit_violations, 0);
    assert!(calibrated.report.rms_mm_mean <= 20.0);
}

/// The walk fitted with offsets calibrated on the same subject's static trial (`--calibrate
/// STATIC`): the usual lab workflow, and the honest way under the 20 mm.
#[test]
fn plug_in_gait_walk_calibrated_on_its_static_trial_fits_within_20_mm() {
    let (Some(walk), Some(stat)) = (
        mmm_testdata::corpus("c3d/pig/PiG_Motion-FlatFoot-Full.c3d"),
        mmm_testdata::corpus("c3d/pig/PiG_Calibration-FlatFoot-Full.c3d"),
    ) else {
        return;
    };
    let read = |p: &std::path::Path| {
        let capture = mmm_converters::c3d::read(p).expect("read");
        capture.markers.to_marker_sensor()
    };
    let options = FitOptions {
        marker_set: Some(MarkerSet::builtin("plug-in-gait").unwrap()),
        ..FitOptions::default()
    };
    let calibration = calibrate_on(&read(&stat), &options).expect("calibrate");
    let walk = fit(&read(&walk), &calibration.options(&options)).expect("fit");
    let r = &walk.report;
    eprintln!(
        "PiG walk calibrated on its static trial ({} frames, {:.2} mm, height {:.3} m): RMS mean {:.2} median {:.2} p95 {:.2} mm",
        calibration.report.fitted_frames, calibration.report.rms_mm_mean, calibration.height_m, r.rms_mm_mean, r.rms_mm_median, r.rms_mm_p95
    );
    eprintln!("{:?}", r.per_marker_rms_mm);
    assert_eq!(r.markers_used.len(), 34);
    assert_eq!(r.limit_violations, 0);
    assert_eq!(walk.height_m, calibration.height_m);
    assert!(r.rms_mm_mean <= 20.0, "{}", r.rms_mm_mean);
}

/// The reference model at `height_m` with its 53 KIT markers at their nominal offsets, the fingers
/// held at 0 and every other joint (the locked ones too) free of limits.
fn unbounded_model(height_m: f64, mass_kg: f64) -> KinematicTree {
    let tree = mmm::model::scaled_reference_model(height_m, mass_kg)
        .with_fixed_joints(|n| n.name.contains("Finger"), |_| 0.0)
        .unwrap();
    let mut nodes = tree.nodes().to_vec();
    for n in nodes.iter_mut().filter(|n| n.joint.is_movable()) {
        n.limits = Limits {
            lo: f64::NEG_INFINITY,
            hi: f64::INFINITY,
        };
    }
    KinematicTree::new(nodes, tree.points().to_vec()).unwrap()
}

/// Parameters `x` of `from` as parameters of `to`, joint by joint name (others 0).
fn same_joints(x: &[f64], from: &KinematicTree, to: &KinematicTree) -> Vec<f64> {
    let mut out = vec![0.0; ROOT_COLUMNS + to.dof_count()];
    out[..ROOT_COLUMNS].copy_from_slice(&x[..ROOT_COLUMNS]);
    for (d, name) in from.joint_names().enumerate() {
        if let Some(i) = to.joint_index(name) {
            out[ROOT_COLUMNS + i] = x[ROOT_COLUMNS + d];
        }
    }
    out
}

/// KIT's own fit of a frame (ModelPose + Kinematic sensors of the file) as parameters of `tree`.
fn kit_parameters(motion: &mmm::Motion, tree: &KinematicTree, f: usize) -> Vec<f64> {
    let pose = motion.model_pose().expect("ModelPose");
    let mut x = vec![0.0; ROOT_COLUMNS + tree.dof_count()];
    x[..3].copy_from_slice(&pose.root_position_mm[f]);
    x[3..6].copy_from_slice(&pose.root_rotation_rpy_rad[f]);
    for k in motion.kinematic_sensors() {
        for (j, name) in k.joints.iter().enumerate() {
            if let Some(i) = tree.joint_index(name) {
                x[ROOT_COLUMNS + i] = k.positions[f * k.joints.len() + j];
            }
        }
    }
    x
}

/// Per-frame observations of the 53 model markers of `tree`, in its point order.
fn kit_observations(markers: &MarkerSensor, tree: &KinematicTree) -> Vec<Vec<Option<[f64; 3]>>> {
    let columns: Vec<Option<usize>> = tree
        .points()
        .iter()
        .map(|p| label_column(&markers.labels, &p.name))
        .collect();
    (0..markers.frames())
        .map(|f| {
            columns
                .iter()
                .map(|c| c.and_then(|c| markers.position_mm(f, c)))
                .collect()
        })
        .collect()
}

/// Evidence that the "≤ 20 mm with nominal offsets" on the KIT files is a property of the
/// model's nominal marker offsets against this 2021 data, not of our solver: (a) with every joint
/// limit removed, the height free (a scan of 0.9–1.1 × the recorded height) and several starts per
/// frame (KIT's own joint angles, our bounded fit, a cold start), the best pose stays above 30 mm;
/// (b) our bounded fit is tighter than KIT's own fit through the same model. Every 8th frame.
#[test]
fn kit_nominal_offset_floor_is_the_model_not_the_solver() {
    for rel in KIT_FILES {
        let Some(motion) = kit_human(rel) else {
            return;
        };
        let motion = &motion;
        let (markers, height_m, mass_kg) = kit_subject(rel).expect("subject");
        let bounded = kit_fit(rel, false).expect("fit");
        let frames: Vec<usize> = (0..markers.frames()).step_by(8).collect();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;

        // KIT's own fit through the same model at the recorded height.
        let kit_tree = unbounded_model(height_m, mass_kg);
        let observed = kit_observations(&markers, &kit_tree);
        let weights = vec![1.0; kit_tree.point_count()];
        let mut solver = FrameSolver::new(&kit_tree, &weights, 0.0);
        let mut kit_distance = (0.0, 0.0);
        let kit_rms: Vec<f64> = (0..markers.frames())
            .map(|f| {
                let x = kit_parameters(motion, &kit_tree, f);
                solver.fit(&observed[f], None).expect("frame"); // sets the targets
                let errors = solver.errors_mm(&FrameFit {
                    x,
                    rms_mm: 0.0,
                    iterations: 0,
                });
                let seen: Vec<f64> = errors.into_iter().flatten().collect();
                kit_distance.0 += seen.iter().sum::<f64>();
                kit_distance.1 += seen.len() as f64;
                (seen.iter().map(|e| e * e).sum::<f64>() / seen.len() as f64).sqrt()
            })
            .collect();

        // The unbounded, height-free best over starts.
        let mut best: Vec<(f64, f64, Vec<Option<f64>>)> =
            vec![(f64::INFINITY, 0.0, Vec::new()); frames.len()];
        for factor in [0.9, 0.95, 1.0, 1.05, 1.1] {
            let h = height_m * factor;
            let tree = unbounded_model(h, mass_kg);
            let mut solver = FrameSolver::new(&tree, &weights, 0.0);
            for (i, &f) in frames.iter().enumerate() {
                let starts = [
                    kit_parameters(motion, &tree, f),
                    same_joints(&bounded.x[f], &bounded.tree, &tree),
                ];
                let mut fits = vec![solver.fit(&observed[f], None).expect("cold")];
                for x in starts {
                    // Warm solves of up to 30 LM steps each, continued until they stop improving.
                    let mut fit = FrameFit {
                        x,
                        rms_mm: f64::INFINITY,
                        iterations: 0,
                    };
                    for _ in 0..8 {
                        let next = solver.fit(&observed[f], Some(&fit)).expect("warm");
                        let done = next.rms_mm > fit.rms_mm - 0.01;
                        fit = next;
                        if done {
                            break;
                        }
                    }
                    fits.push(fit);
                }
                for fit in fits {
                    if fit.rms_mm < best[i].0 {
                        best[i] = (fit.rms_mm, h, solver.errors_mm(&fit));
                    }
                }
            }
        }
        let floor = mean(&best.iter().map(|b| b.0).collect::<Vec<_>>());
        let kit_mean = mean(&kit_rms);
        let ours = bounded.report.rms_mm_mean;
        let mut per_marker: Vec<(f64, &str)> = kit_tree
            .points()
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let e: Vec<f64> = best.iter().filter_map(|b| b.2[k]).collect();
                (
                    (e.iter().map(|e| e * e).sum::<f64>() / e.len() as f64).sqrt(),
                    p.name.as_str(),
                )
            })
            .collect();
        per_marker.sort_by(|a, b| b.0.total_cmp(&a.0));
        let heights: Vec<f64> = best.iter().map(|b| b.1).collect();
        eprintln!(
            "{rel}: unbounded height-free floor {floor:.2} mm over {} frames (heights {:.3}–{:.3} m, recorded {height_m}); KIT's own fit RMS {kit_mean:.2} mm (mean marker distance {:.2} mm, reference-model.md §10: 37–39); ours bounded RMS {ours:.2} mm",
            frames.len(),
            heights.iter().copied().fold(f64::INFINITY, f64::min),
            heights.iter().copied().fold(0.0, f64::max),
            kit_distance.0 / kit_distance.1,
        );
        eprintln!(
            "worst markers at the floor (RMS mm): {:?}",
            &per_marker[..10]
        );
        assert!(floor > 30.0, "{rel}: {floor}");
        assert!(ours <= kit_mean, "{rel}: ours {ours} vs KIT {kit_mean}");
    }
}

/// OpenSim's Gait10dof18musc walk with the cluster markers where OpenSim's scaled model has them
/// registered: below OpenSim's own IK RMS on the same markers (35.8 mm mean, ../shared/peers/opensim).
#[test]
fn opensim_gait_walk_fits_below_opensims_own_rms() {
    let Some(path) = mmm_testdata::corpus(
        "text/opensim-models/Pipelines/Gait10dof18musc/ExperimentalData/subject01_walk.trc",
    ) else {
        return;
    };
    let markers = mmm_converters::capture::read(&path)
        .unwrap()
        .markers
        .to_marker_sensor();
    let set = MarkerSet::from_toml(
        include_str!("../marker_sets/opensim-gait10dof18musc.toml"),
        "opensim-gait10dof18musc",
    )
    .unwrap();
    let options = FitOptions {
        marker_set: Some(set),
        height_m: Some(1.794),
        ..FitOptions::default()
    };
    let r = fit(&markers, &options).unwrap().report;
    eprintln!(
        "Gait10dof18musc walk: {} frames, RMS mean {:.2} mm, {:.1} LM steps/frame, locked {:?}",
        r.fitted_frames, r.rms_mm_mean, r.lm_iterations_mean, r.locked_joints
    );
    assert_eq!((r.fitted_frames, r.markers_used.len()), (151, 31));
    assert_eq!(r.limit_violations, 0);
    assert!(r.rms_mm_mean < 25.0, "{}", r.rms_mm_mean);
    // No arm markers: the arms are held, not fitted.
    assert!(r.locked_joints.iter().any(|j| j == "LEx_joint"));
}

/// The lower-body set on the Plug-in Gait walk and on c3d.org's sample_03 subject (whose THI, KNE,
/// TIB, ANK and TOE offsets the set's were calibrated on): nominal offsets, height estimated.
/// Before the wands slid along their segments and the pelvis followed Davis's hip centre: 40.2,
/// 21.7 and 22.8 mm.
#[test]
fn plug_in_gait_lower_body_set_fits_nominal() {
    for (rel, bound_mm) in [
        ("c3d/pig/PiG_Motion-FlatFoot-Full.c3d", 15.0),
        ("c3d/c3d.org/sample_03/gait-pig.c3d", 17.5),
        ("c3d/c3d.org/sample_03/gait-pig-nz.c3d", 17.5),
    ] {
        let Some(path) = mmm_testdata::corpus(rel) else {
            return;
        };
        let capture = mmm_converters::c3d::read(&path).expect("read");
        let markers = capture.markers.to_marker_sensor();
        let options = FitOptions {
            marker_set: Some(MarkerSet::builtin("plug-in-gait-lower").unwrap()),
            ..FitOptions::default()
        };
        let r = fit(&markers, &options).expect("fit").report;
        eprintln!(
            "{rel} plug-in-gait-lower: {} markers, RMS mean {:.2} median {:.2} p95 {:.2} mm, height {:.3} m",
            r.markers_used.len(), r.rms_mm_mean, r.rms_mm_median, r.rms_mm_p95, r.height_m
        );
        assert_eq!(r.limit_violations, 0);
        assert!(r.rms_mm_mean <= bound_mm, "{rel}: {}", r.rms_mm_mean);
    }
}
