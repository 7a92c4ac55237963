//! Page generation of `mmm view` (scene: FK of the skeleton, robot link poses and shapes, marker
//! tracks; then the compact JSON into the page), in memory, one core:
//! `cargo bench --bench view_page`.
//!
//! - `view_page/demo-wave`: the demo's `wave.html` (101 frames at 50 Hz, 53 markers, joint plot);
//! - `view_page/demo-wave-g1`: the demo's `wave_g1.html` (the wave and its G1 motion);
//! - `view_page/pig-walk`: the fitted Plug-in Gait walk of `../shared/corpus/c3d/pig` (315
//!   frames at 100 Hz, 112 points, skeleton);
//! - `view_page/pig-walk-30s`: that walk repeated to 31.5 s (3,150 frames);
//! - `view_page/pig-walk-10min`: that walk repeated to 10 minutes (60,165 frames; the page keeps
//!   every 4th frame: 20,000 frames);
//! - `view_page/wave-30s`: the wave repeated to 30 s (1,515 frames, 53 markers + skeleton).
//!
//! The inputs are made by the `mmm` binary (`mmm demo`, `mmm convert … --marker-set
//! plug-in-gait`) before timing; each case prints its page size. Without `../shared` the PiG
//! cases are left out, with a note.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::Command;

use criterion::{criterion_group, criterion_main, Criterion};
use mmm::{MotionFile, Sensor};
use mmm_view::page::{self, Made, PagePlot};

fn mmm(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_mmm"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        matches!(out.status.code(), Some(0 | 3)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The page of `files`, with the joint-angle plot of the first motion when `plot`.
fn page_of(files: &[&MotionFile], dir: &Path, plot: bool) -> Vec<u8> {
    let mut made = Made::titled("bench");
    for file in files {
        let motions: Vec<&mmm::Motion> = file.motions.iter().collect();
        page::motions(&mut made, &motions, Some(dir), None).unwrap();
    }
    if plot {
        let chart = mmm_view::chart::joint_angles(&files[0].motions[0], &[]).unwrap();
        made.scene.plots.push(PagePlot::of(chart));
    }
    let mut html = Vec::new();
    made.scene.write_html(&mut html).unwrap();
    html
}

/// Every sensor of every motion repeated `times` times, one after the other in time.
fn repeated(file: &MotionFile, times: usize) -> MotionFile {
    let mut file = file.clone();
    for motion in &mut file.motions {
        for sensor in &mut motion.sensors {
            match sensor {
                Sensor::Kinematic(k) => {
                    k.timesteps_s = repeat_times(&k.timesteps_s, times);
                    k.positions = k.positions.repeat(times);
                    (k.velocities, k.accelerations) = (None, None);
                    k.measurement_extra = Default::default();
                }
                Sensor::ModelPose(p) => {
                    p.timesteps_s = repeat_times(&p.timesteps_s, times);
                    p.root_position_mm = p.root_position_mm.repeat(times);
                    p.root_rotation_rpy_rad = p.root_rotation_rpy_rad.repeat(times);
                    p.measurement_extra = Default::default();
                }
                Sensor::MoCapMarker(m) => {
                    m.timesteps_s = repeat_times(&m.timesteps_s, times);
                    m.positions_mm = m.positions_mm.repeat(times);
                    m.present = m.present.repeat(times);
                    m.unlabelled.clear();
                    m.measurement_extra = Default::default();
                }
                Sensor::Other(_) => {}
            }
        }
    }
    file
}

fn repeat_times(t: &[f64], times: usize) -> Vec<f64> {
    let dt = if t.len() > 1 { t[1] - t[0] } else { 0.01 };
    let span = t.last().copied().unwrap_or(0.0) - t[0] + dt;
    (0..times)
        .flat_map(|k| t.iter().map(move |v| v + k as f64 * span))
        .collect()
}

fn view_page(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    mmm(&["demo", "-o", d.to_str().unwrap()]);
    let wave = mmm::xml::read(d.join("wave.xml")).unwrap();
    let g1 = mmm::xml::read(d.join("wave_g1.xml")).unwrap();
    let wave_30s = repeated(&wave, 15);
    let mut cases: Vec<(&str, Vec<&MotionFile>, bool)> = vec![
        ("demo-wave", vec![&wave], true),
        ("demo-wave-g1", vec![&wave, &g1], false),
        ("wave-30s", vec![&wave_30s], false),
    ];
    let walk_files;
    if let Some(c3d) = mmm_testdata::corpus("c3d/pig/PiG_Motion-FlatFoot-Full.c3d") {
        let walk = d.join("walk.xml");
        mmm(&[
            "convert",
            c3d.to_str().unwrap(),
            "-o",
            walk.to_str().unwrap(),
            "--marker-set",
            "plug-in-gait",
        ]);
        let walk = mmm::xml::read(&walk).unwrap();
        let (half_minute, long) = (repeated(&walk, 10), repeated(&walk, 191));
        walk_files = [walk, half_minute, long];
        cases.push(("pig-walk", vec![&walk_files[0]], false));
        cases.push(("pig-walk-30s", vec![&walk_files[1]], false));
        cases.push(("pig-walk-10min", vec![&walk_files[2]], false));
    } else {
        eprintln!("no ../shared: the PiG walk cases are left out");
    }
    let mut group = c.benchmark_group("view_page");
    group.sample_size(10);
    for (name, files, plot) in &cases {
        let size = page_of(files, d, *plot).len();
        eprintln!("view_page/{name}: page {size} bytes");
        group.bench_function(*name, |b| b.iter(|| page_of(files, d, *plot)));
    }
    group.finish();
}

criterion_group!(benches, view_page);
criterion_main!(benches);
