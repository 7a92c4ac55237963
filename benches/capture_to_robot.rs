//! The whole chain of `mmm retarget CAPTURE --robot g1`, on one core: read the capture, fit the
//! reference model (height estimated, marker set chosen by label match) and retarget the fitted
//! motion onto the shipped G1 (no smoothing, as the command's default):
//! `cargo bench --bench capture_to_robot`.
//!
//! - `capture_to_robot/bvh-g1`: the CMU walk of `../shared/corpus/bvh` (524 frames, 120 Hz, read
//!   in CMU units), its joint centres fitted with the `cmu-bvh` set;
//! - `capture_to_robot/c3d-g1`: the Plug-in Gait walk of `../shared/corpus/c3d/pig` (315 frames,
//!   100 Hz), fitted with the `plug-in-gait` set.
//!
//! frames/s = frames ÷ the time of one chain; each chain also prints its stages' own frames/s.
//! Without `../shared` there is nothing to measure and the benchmark says so.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use mmm_converters::capture::ReadOptions;
use mmm_converters::LengthUnit;
use mmm_fit::{FitOptions, Subject};
use mmm_robots::retarget::{Human, Retargeter};

/// Frames, and the fit's and the retargeting's own frames/s, of one chain.
fn chain(path: &Path, options: ReadOptions) -> (usize, f64, f64) {
    let capture = mmm_converters::capture::read_with(path, options).unwrap();
    let captured = capture.markers.subject(None, path).unwrap();
    let subject = Subject::new(captured.name, captured.sensor)
        .with_events(captured.events)
        .with_body(captured.height_m, captured.mass_kg);
    let one_core = FitOptions {
        threads: 1,
        ..FitOptions::default()
    };
    let fitted = subject.fit(&one_core, None).unwrap();
    let fit_fps = fitted.report.frames_per_second;
    let human = fitted.into_motion_file();
    let motion = &human.motions[0];
    let g1 = mmm_robots::models::shipped("g1").unwrap();
    let robot = g1.load(mmm_robots::MimicMode::Enforce).unwrap();
    let (subject_model, _) = Human::for_motion(motion);
    let retargeter = Retargeter::new(&robot, &subject_model, &g1.load_profile().unwrap()).unwrap();
    let result = retargeter
        .retarget(&motion.joint_trajectory(), false)
        .unwrap();
    let frames = result.frames();
    (frames, fit_fps, frames as f64 / result.solve_time_s)
}

fn capture_to_robot(c: &mut Criterion) {
    let inputs = [
        (
            "bvh-g1",
            "bvh/pybvh__cmu_12_01_walk.bvh",
            Some(LengthUnit::Cmu),
        ),
        ("c3d-g1", "c3d/pig/PiG_Motion-FlatFoot-Full.c3d", None),
    ];
    let mut group = c.benchmark_group("capture_to_robot");
    group.sample_size(10);
    for (name, rel, bvh_unit) in inputs {
        let Some(path) = mmm_testdata::corpus(rel) else {
            eprintln!("capture_to_robot/{name}: ../shared/corpus/{rel} absent, not measured");
            continue;
        };
        let options = ReadOptions { up: None, bvh_unit };
        let start = std::time::Instant::now();
        let (frames, fit_fps, retarget_fps) = chain(&path, options);
        eprintln!(
            "capture_to_robot/{name}: {frames} frames, {:.0} frames/s in one run (fit {fit_fps:.0}, retarget {retarget_fps:.0} frames/s)",
            frames as f64 / start.elapsed().as_secs_f64()
        );
        group.bench_function(name, |b| b.iter(|| chain(&path, options).0));
    }
    group.finish();
}

criterion_group!(benches, capture_to_robot);
criterion_main!(benches);
