//! Derive Plug-in Gait marker offsets from a calibration: fit the built-in `plug-in-gait` set to a
//! capture with `--calibrate`, then print every used marker's calibrated offset on its model node,
//! normalised to a 1 m body (the form of the built-in tables in `fit/src/marker_set.rs`), with the
//! nominal and calibrated RMS.
//!
//! ```text
//! cargo run --release -p mmm-fit --example pig_offsets -- CAPTURE.c3d [SET]
//! cargo run --release -p mmm-fit --example pig_offsets -- KIT_MOTION.xml kit
//! ```
//!
//! An MMM file's first human motion with markers is used, at its recorded height.

use std::path::Path;

use mmm::MarkerSensor;
use mmm_fit::{fit, FitOptions, MarkerSet};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(path) = args.get(1) else {
        eprintln!("usage: pig_offsets CAPTURE|MOTION.xml [SET]");
        std::process::exit(2);
    };
    let set_name = args.get(2).map_or("plug-in-gait", String::as_str);
    let (markers, height_m) = read(Path::new(path));
    let labels: Vec<&str> = markers.labels.iter().map(String::as_str).collect();
    println!("labels: {labels:?}");
    let mut options = FitOptions {
        marker_set: Some(MarkerSet::by_name_or_file(set_name).expect("marker set")),
        height_m,
        ..FitOptions::default()
    };
    let nominal = fit(&markers, &options).expect("fit");
    options.height_m = Some(nominal.height_m);
    options.calibrate = true;
    let calibrated = fit(&markers, &options).expect("fit");
    println!(
        "height {:.3} m; RMS nominal {:.1} mm, calibrated {:.1} mm",
        nominal.height_m, nominal.report.rms_mm_mean, calibrated.report.rms_mm_mean
    );
    for (name, rms) in &nominal.report.per_marker_rms_mm {
        println!("nominal {name}: {rms:.1} mm");
    }
    let tree = &calibrated.tree;
    for p in tree.points() {
        let o = p.offset_mm / calibrated.height_m;
        let node = &tree.nodes()[p.node].name;
        println!(
            "(\"{}\", \"@{node}:{:.0},{:.0},{:.0}\"),",
            p.name, o.x, o.y, o.z
        );
    }
}

/// The markers of a capture, or of the first human motion with markers in an MMM file (with its
/// height).
fn read(path: &Path) -> (MarkerSensor, Option<f64>) {
    if path.extension().is_some_and(|e| e == "xml") {
        let file = mmm::xml::read(path).expect("read MMM");
        let motion = file
            .motions
            .iter()
            .find(|m| m.kind() == mmm::MotionKind::Human && m.markers().is_some())
            .expect("a human motion with markers");
        let sensor = motion.markers().expect("markers");
        return (sensor.clone(), motion.height_m());
    }
    let capture = mmm_converters::capture::read(path).expect("read capture");
    (capture.markers.to_marker_sensor(), None)
}
