#![allow(clippy::unwrap_used, clippy::expect_used)]

use super::*;
use mmm::kinematics::ModelPose;

/// Small deterministic generator (xorshift64*), uniform in [0, 1).
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// A made-up whole-body motion of the fitting model (every body joint swinging inside its
/// limits, the root walking forward and turning) and its KIT markers at `height_m`.
pub(super) struct Synthetic {
    pub markers: MarkerSensor,
    pub truth: Vec<Vec<f64>>,
    pub tree: KinematicTree,
}

pub(super) fn synthetic(frames: usize, height_m: f64, noise_mm: f64, drop: f64) -> Synthetic {
    let set = MarkerSet::builtin("kit").unwrap();
    let defs: Vec<usize> = (0..set.markers.len()).collect();
    let tree = fitting_model(&set, &defs).unwrap().scaled(height_m, 70.0);
    let (lo, hi) = (tree.lower_limits().to_vec(), tree.upper_limits().to_vec());
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut ws = tree.workspace();
    let n = tree.point_count();
    let (mut positions, mut present, mut truth) = (Vec::new(), Vec::new(), Vec::new());
    for f in 0..frames {
        let t = f as f64 / 100.0;
        let q: Vec<f64> = (0..tree.dof_count())
            .map(|j| {
                let (a, b) = (lo[j], hi[j]);
                let mid = 0.5 * (a + b);
                mid + 0.35 * (b - a) * (2.0 * t + j as f64).sin()
            })
            .collect();
        let root = [
            1000.0 * t,
            100.0 * (t * 3.0).sin(),
            0.53 * height_m * 1000.0 - 30.0,
            0.05 * (t * 5.0).sin(),
            0.08 * (t * 4.0).cos(),
            0.6 * t,
        ];
        let pose = ModelPose::new([root[0], root[1], root[2]], [root[3], root[4], root[5]]);
        tree.forward(&pose, &q, &mut ws);
        for k in 0..n {
            let p = ws.point_world_mm(k);
            let noisy = [p.x, p.y, p.z].map(|c| c + noise_mm * rng.normal());
            positions.push(noisy);
            present.push(rng.uniform() >= drop);
        }
        truth.push(root.iter().chain(&q).copied().collect());
    }
    let markers = MarkerSensor {
        labels: tree
            .points()
            .iter()
            .map(|p| format!("Sub:{}", p.name))
            .collect(),
        timesteps_s: (0..frames).map(|f| f as f64 / 100.0).collect(),
        positions_mm: positions,
        present,
        ..MarkerSensor::default()
    };
    Synthetic {
        markers,
        truth,
        tree,
    }
}

/// Joints with markers on both neighbouring segments and a lever arm of at least a segment
/// length: hips, knees, ankle flexion and abduction, elbow flexion. The others are observed through
/// short lever arms (wrist, toe, shoulder twist, clavicle) or only as a sum (the twist of pelvis and
/// torso joints, or of the two neck joints, which have no marker between them).
const WELL_OBSERVED: [&str; 14] = [
    "LHx_joint",
    "LHy_joint",
    "LHz_joint",
    "RHx_joint",
    "RHy_joint",
    "RHz_joint",
    "LKx_joint",
    "RKx_joint",
    "LAx_joint",
    "LAz_joint",
    "RAx_joint",
    "RAz_joint",
    "LEx_joint",
    "REx_joint",
];

fn joint_rms_deg(fit: &Fit, truth: &[Vec<f64>], joint: &str) -> f64 {
    let j = ROOT_COLUMNS + fit.tree.joint_index(joint).unwrap();
    let sum: f64 = fit
        .x
        .iter()
        .zip(truth)
        .map(|(a, b)| (a[j] - b[j]).powi(2))
        .sum();
    (sum / truth.len() as f64).sqrt().to_degrees()
}

#[test]
fn synthetic_ground_truth_is_recovered_to_a_degree() {
    let s = synthetic(120, 1.75, 2.0, 0.10);
    let options = FitOptions {
        marker_set: Some(MarkerSet::builtin("kit").unwrap()),
        height_m: Some(1.75),
        ..FitOptions::default()
    };
    let fit = fit(&s.markers, &options).unwrap();
    assert_eq!(fit.report.fitted_frames, 120);
    assert_eq!(fit.report.limit_violations, 0);
    let mut worst = (0.0, "");
    for joint in s.tree.joint_names() {
        let e = joint_rms_deg(&fit, &s.truth, joint);
        eprintln!("{joint}: {e:.3}°");
        if WELL_OBSERVED.contains(&joint) && e > worst.0 {
            worst = (e, joint);
        }
    }
    eprintln!("rms {:.2} mm", fit.report.rms_mm_mean);
    assert!(worst.0 <= 1.0, "{} off by {:.2}° RMS", worst.1, worst.0);
    // Noise of σ = 2 mm per coordinate gives about √3·2 ≈ 3.5 mm per marker at best.
    assert!(fit.report.rms_mm_mean < 4.0, "{}", fit.report.rms_mm_mean);
}

#[test]
fn height_is_estimated_from_clean_markers() {
    let s = synthetic(40, 1.62, 1.0, 0.0);
    let fit = fit(&s.markers, &FitOptions::default()).unwrap();
    assert_eq!(fit.report.marker_set, "kit");
    assert_eq!(fit.height_source, HeightSource::Estimated);
    assert!((fit.height_m - 1.62).abs() < 0.02, "{}", fit.height_m);
}

#[test]
fn parallel_chunks_fit_as_well_as_one_thread() {
    let s = synthetic(60, 1.75, 2.0, 0.1);
    let mut options = FitOptions {
        height_m: Some(1.75),
        ..FitOptions::default()
    };
    let one = fit(&s.markers, &options).unwrap();
    options.threads = 3;
    let three = fit(&s.markers, &options).unwrap();
    assert_eq!(three.report.fitted_frames, 60);
    assert!((one.report.rms_mm_mean - three.report.rms_mm_mean).abs() < 0.2);
}

/// `synthetic` with the torso markers displaced by 40 mm in the data (as a real placement would).
fn displaced_torso(frames: usize, drop: f64) -> Synthetic {
    let mut s = synthetic(frames, 1.75, 0.5, drop);
    let torso = ["STRN", "T10", "CLAV", "C7", "RBAK", "LBAK"];
    let n = s.markers.labels.len();
    for (k, l) in s.tree.points().iter().enumerate() {
        if torso.contains(&l.name.as_str()) {
            for f in 0..frames {
                s.markers.positions_mm[f * n + k][1] += 40.0;
            }
        }
    }
    s
}

#[test]
fn static_trial_calibration_carries_over_to_another_trial() {
    let stat = displaced_torso(60, 0.0);
    let walk = displaced_torso(40, 0.1);
    let options = FitOptions::default();
    let calibration = calibrate_on(&stat.markers, &options).unwrap();
    assert_eq!(calibration.marker_set.name, "kit (calibrated)");
    assert!((calibration.height_m / 1.75 - 1.0).abs() < 0.03);
    let walk_options = calibration.options(&options);
    assert_eq!(walk_options.height_m, Some(calibration.height_m));
    assert!(!walk_options.calibrate);
    let nominal = fit(&walk.markers, &options).unwrap();
    let calibrated = fit(&walk.markers, &walk_options).unwrap();
    eprintln!(
        "other trial: nominal {:.2} mm, static-calibrated {:.2} mm",
        nominal.report.rms_mm_mean, calibrated.report.rms_mm_mean
    );
    assert!(calibrated.report.rms_mm_mean < 0.5 * nominal.report.rms_mm_mean);
    assert_eq!(calibrated.report.limit_violations, 0);
}

#[test]
fn calibration_recovers_displaced_markers() {
    let s = displaced_torso(80, 0.0);
    let mut options = FitOptions {
        height_m: Some(1.75),
        ..FitOptions::default()
    };
    let nominal = fit(&s.markers, &options).unwrap();
    options.calibrate = true;
    let calibrated = fit(&s.markers, &options).unwrap();
    eprintln!(
        "nominal {:.2} mm, calibrated {:.2} mm",
        nominal.report.rms_mm_mean, calibrated.report.rms_mm_mean
    );
    assert!(calibrated.report.rms_mm_mean < 0.5 * nominal.report.rms_mm_mean);
}

#[test]
fn missing_frames_are_interpolated_and_reported() {
    let mut s = synthetic(30, 1.75, 1.0, 0.0);
    let n = s.markers.labels.len();
    for k in 0..n {
        s.markers.present[10 * n + k] = false; // a frame with no markers
        s.markers.positions_mm[11 * n + k] = [f64::NAN; 3]; // a frame of NaN
    }
    // A marker that is never visible.
    for f in 0..30 {
        s.markers.present[f * n + 3] = false;
    }
    let options = FitOptions {
        height_m: Some(1.75),
        ..FitOptions::default()
    };
    let fit = fit(&s.markers, &options).unwrap();
    assert_eq!(fit.report.frames, 30);
    assert_eq!(fit.report.fitted_frames, 28);
    assert!(!fit.fitted[10] && !fit.fitted[11]);
    assert_eq!(fit.report.markers_used.len(), n - 1);
    assert!(
        fit.warnings
            .iter()
            .any(|w| w.kind == mmm::WarningKind::DataDropped),
        "{:?}",
        fit.warnings
    );
    assert!(
        fit.warnings
            .iter()
            .any(|w| w.kind == mmm::WarningKind::ValueClamped),
        "{:?}",
        fit.warnings
    );
    let motion = fit.to_motion("subject", None);
    assert_eq!(motion.height_m(), Some(1.75));
    let k = motion.kinematic_sensors().next().unwrap();
    assert!(k.positions.iter().all(|v| v.is_finite()));
    assert_eq!(k.frames(), 30);
    // KIT's 44 body joints first, in KIT's order, then the clavicles.
    assert_eq!(
        k.joints[..44],
        mmm::model::KIT_BODY_JOINTS.map(String::from)
    );
    assert_eq!(k.joints.len(), fit.tree.dof_count());
    let knee = fit.tree.joint_index("LKx_joint").unwrap();
    let column = k.joints.iter().position(|j| j == "LKx_joint").unwrap();
    assert_eq!(k.frame(3)[column], fit.x[3][ROOT_COLUMNS + knee]);
}

#[test]
fn unusable_inputs_are_errors_not_panics() {
    let s = synthetic(5, 1.75, 1.0, 0.0);
    // Wrong marker set: CMU names on KIT data share only a few labels.
    let mut wrong = s.markers.clone();
    wrong.labels = (0..wrong.labels.len()).map(|i| format!("M{i}")).collect();
    let e = fit(&wrong, &FitOptions::default()).unwrap_err();
    assert!(matches!(e, FitError::NoUsableMarkers { .. }), "{e}");
    // Everything missing.
    let mut empty = s.markers.clone();
    empty.present.fill(false);
    assert!(fit(&empty, &FitOptions::default()).is_err());
    // No frames.
    let none = MarkerSensor {
        labels: s.markers.labels.clone(),
        ..MarkerSensor::default()
    };
    assert_eq!(
        fit(&none, &FitOptions::default()).unwrap_err(),
        FitError::NoFrames
    );
    // Samples that do not fill frames × labels.
    let mut short = s.markers.clone();
    short.positions_mm.pop();
    assert!(matches!(
        fit(&short, &FitOptions::default()),
        Err(FitError::InconsistentSensor { .. })
    ));
    // Bad options.
    let bad = FitOptions {
        height_m: Some(-1.0),
        ..FitOptions::default()
    };
    assert!(matches!(
        fit(&s.markers, &bad),
        Err(FitError::InvalidOption { .. })
    ));
    // A set that matches only part of the labels warns.
    let cmu = FitOptions {
        marker_set: Some(MarkerSet::builtin("cmu").unwrap()),
        height_m: Some(1.75),
        ..FitOptions::default()
    };
    let partial = fit(&s.markers, &cmu).unwrap();
    assert!(!partial.report.unknown_labels.is_empty());
}

#[test]
fn joints_no_marker_observes_are_held_at_zero() {
    let s = synthetic(20, 1.75, 0.0, 0.0);
    let mut set = MarkerSet::builtin("kit").unwrap();
    // No forearm or hand markers (the elbow markers sit on the upper arm), one head marker.
    let dropped = [
        "LFRA", "LWPS", "LWTS", "LHPS", "LHTS", "LIFD", "RFRA", "RWPS", "RWTS", "RHPS", "RHTS",
        "RIFD", "LBHD", "LFHD", "RFHD",
    ];
    set.markers.retain(|m| !dropped.contains(&m.label.as_str()));
    let options = FitOptions {
        marker_set: Some(set),
        height_m: Some(1.75),
        ..FitOptions::default()
    };
    let fit = fit(&s.markers, &options).unwrap();
    let locked = &fit.report.locked_joints;
    eprintln!("locked: {locked:?}");
    for joint in ["LEx_joint", "LEz_joint", "LWx_joint", "RWy_joint"] {
        assert!(locked.iter().any(|j| j == joint), "{joint} not locked");
    }
    // One head marker fixes 3 of the neck's 6 DoF; the shoulders and the trunk stay free.
    assert_eq!(
        locked
            .iter()
            .filter(|j| j.starts_with("BUN") || j.starts_with("BLN"))
            .count(),
        3
    );
    assert!(!locked
        .iter()
        .any(|j| j.starts_with("LS") || j.starts_with("BT")));
    for joint in locked {
        let d = ROOT_COLUMNS + fit.tree.joint_index(joint).unwrap();
        assert!(fit.x.iter().all(|x| x[d] == 0.0), "{joint}");
    }
    // The motion still lists every body joint.
    let motion = fit.to_motion("subject", None);
    assert_eq!(
        motion.kinematic_sensors().next().unwrap().joints.len(),
        fit.tree.dof_count()
    );
    assert!(fit.report.rms_mm_mean < 1.0, "{}", fit.report.rms_mm_mean);
}

#[test]
fn smoothness_steadies_noisy_markers() {
    let s = synthetic(60, 1.75, 10.0, 0.0);
    let error = |smoothness: f64| {
        let options = FitOptions {
            marker_set: Some(MarkerSet::builtin("kit").unwrap()),
            height_m: Some(1.75),
            smoothness,
            ..FitOptions::default()
        };
        let fit = fit(&s.markers, &options).unwrap();
        let worst = WELL_OBSERVED
            .iter()
            .map(|j| joint_rms_deg(&fit, &s.truth, j))
            .fold(0.0, f64::max);
        eprintln!(
            "smoothness {smoothness}: worst well-observed joint {worst:.2}° RMS, markers {:.2} mm",
            fit.report.rms_mm_mean
        );
        worst
    };
    // σ = 10 mm (markerless-like): 5.2° → 3.2° on the worst well-observed joint; 1e5 over-smooths.
    let (rough, smooth) = (error(0.0), error(1e4));
    assert!(smooth < 0.75 * rough, "{smooth:.2}° vs {rough:.2}°");
}
