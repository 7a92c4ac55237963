//! Marker fitting on real captures: KIT's bimanual MMM 2.0 files (53 KIT markers, with KIT's own
//! fit to compare) and a Vicon Plug-in Gait walk.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use mmm_converters::fit::{calibrate_on, fit, Fit, FitOptions, MarkerSet};
use mmm_converters::MarkerMotion;

const KIT_FILES: [&str; 2] = [
    "mmm/mmm2_bimanual/Cut_files_motions_3021_Cut1_c_0_05cm_03__0000000000.xml",
    "mmm/mmm2_bimanual/Pour_files_motions_2967_Pour1_cs_ms_0_20l_04__0000000000.xml",
];

/// The `true_*` human of a KIT file: its markers, height and mass.
fn kit_subject(rel: &str) -> Option<(MarkerMotion, f64, f64)> {
    let path = mmm_testdata::corpus(rel)?;
    let file = mmm::xml::read_file(&path).expect("read");
    let motion = file
        .motions
        .iter()
        .find(|m| m.name.starts_with("true_") && m.kind() == mmm::MotionKind::Human)
        .expect("true_ human");
    let sensor = motion.markers().expect("MoCapMarker");
    Some((
        MarkerMotion::from_marker_sensor(sensor, None),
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

/// With the model's nominal marker offsets the least-squares floor on these files is about 37 mm
/// (36.8 mm on the Cut file even with every joint limit removed), the level of KIT's own fit
/// (37–39 mm): torso, head and elbow markers sit 30–75 mm from where the reference model puts
/// them. The 20 mm target is not reachable without calibration; this guards the floor.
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
fn implied_height_m(markers: &MarkerMotion) -> f64 {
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
    let mut z: Vec<f64> = (0..markers.frames)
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
fn plug_in_gait_walk_fits_within_20_mm_and_estimates_the_height() {
    let Some(path) = mmm_testdata::corpus("c3d/pig/PiG_Motion-FlatFoot-Full.c3d") else {
        return;
    };
    let c3d = mmm_converters::c3d::read(&path).expect("read");
    let markers = &c3d.markers;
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
    assert_eq!(r.markers_used.len(), 35);
    assert_eq!(r.limit_violations, 0);
    // Nominal offsets (lower body calibrated on another lab's subject, upper body the KIT model's
    // markers) give 36.3 mm: the 20 mm is not reached. The worst markers are the thigh and
    // tibia wands (56–83 mm; wand length and height are not standardised), RSHO, RBAK and T10
    // (40–54 mm); calibration on the subject's static trial or the trial brings it under 20 mm.
    assert!(r.rms_mm_mean <= 38.0, "{}", r.rms_mm_mean);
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
    let read = |p: &std::path::Path| mmm_converters::c3d::read(p).expect("read").markers;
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
    assert_eq!(r.markers_used.len(), 35);
    assert_eq!(r.limit_violations, 0);
    assert_eq!(walk.height_m, calibration.height_m);
    assert!(r.rms_mm_mean <= 20.0, "{}", r.rms_mm_mean);
}
