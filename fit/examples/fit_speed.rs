//! Marker-fitting speed: frames per second of [`mmm_fit::fit`] for full-body fitting
//! (53 KIT markers, 6 root + 48 body DoF), single thread and all cores, warm start.
//!
//! The input is made up: the reference model (1.75 m) walking and waving for `FRAMES` frames at
//! 100 Hz, every body joint swinging inside its limits, markers with σ = 2 mm noise. Or pass a
//! capture file and a marker set to time a real one:
//!
//! ```text
//! cargo run --release -p mmm-fit --example fit_speed
//! cargo run --release -p mmm-fit --example fit_speed -- WALK.trc MARKERSET.toml [HEIGHT_M] [--calibrate]
//! ```
//!
//! Short captures are fitted repeatedly for at least a second; the figures are medians of the runs.

use std::path::Path;

use mmm::kinematics::ModelPose;
use mmm::MarkerSensor;
use mmm_fit::{fit, FitOptions, MarkerSet};

const FRAMES: usize = 3000;

fn synthetic() -> MarkerSensor {
    let tree = mmm::model::scaled_reference_model(1.75, 70.0)
        .with_fixed_joints(|n| n.name.contains("Finger"), |_| 0.0)
        .expect("tree");
    let (lo, hi) = (tree.lower_limits().to_vec(), tree.upper_limits().to_vec());
    let mut ws = tree.workspace();
    let n = tree.point_count();
    let mut seed = 0x2545_F491_4F6C_DD1Du64;
    let mut noise = move || {
        // Sum of 12 uniforms − 6: close enough to a unit normal for a benchmark.
        (0..12)
            .map(|_| {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                (seed >> 11) as f64 / (1u64 << 53) as f64
            })
            .sum::<f64>()
            - 6.0
    };
    let mut positions = Vec::with_capacity(FRAMES * n);
    for f in 0..FRAMES {
        let t = f as f64 / 100.0;
        let q: Vec<f64> = (0..tree.dof_count())
            .map(|j| 0.5 * (lo[j] + hi[j]) + 0.3 * (hi[j] - lo[j]) * (2.0 * t + j as f64).sin())
            .collect();
        let pose = ModelPose::new([800.0 * t, 0.0, 900.0], [0.0, 0.0, 0.2 * t]);
        tree.forward(&pose, &q, &mut ws);
        for k in 0..n {
            let p = ws.point_world_mm(k);
            positions.push([
                p.x + 2.0 * noise(),
                p.y + 2.0 * noise(),
                p.z + 2.0 * noise(),
            ]);
        }
    }
    MarkerSensor {
        labels: tree.points().iter().map(|p| p.name.clone()).collect(),
        timesteps_s: (0..FRAMES).map(|f| f as f64 / 100.0).collect(),
        positions_mm: positions,
        present: vec![true; FRAMES * n],
        ..MarkerSensor::default()
    }
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let calibrate = take_flag(&mut args, "--calibrate");
    let (markers, set, height) = match args.as_slice() {
        [capture, set, rest @ ..] => (
            mmm_converters::capture::read(Path::new(capture))
                .expect("capture")
                .markers
                .to_marker_sensor(),
            MarkerSet::by_name_or_file(set).expect("marker set"),
            rest.first().map(|h| h.parse::<f64>().expect("height")),
        ),
        _ => (
            synthetic(),
            MarkerSet::builtin("kit").expect("kit"),
            Some(1.75),
        ),
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    for threads in [1, cores] {
        let options = FitOptions {
            marker_set: Some(set.clone()),
            height_m: height,
            calibrate,
            threads,
            ..FitOptions::default()
        };
        // Repeat short captures until a second has passed (3 runs at least): medians of the runs.
        let (mut runs, started) = (Vec::new(), std::time::Instant::now());
        let cpu_before = cpu_seconds();
        while runs.len() < 3 || started.elapsed().as_secs_f64() < 1.0 {
            runs.push(fit(&markers, &options).expect("fit"));
        }
        let cpu = (cpu_seconds() - cpu_before) / runs.len() as f64;
        let median = |f: &dyn Fn(&mmm_fit::FitReport) -> f64| {
            let mut v: Vec<f64> = runs.iter().map(|r| f(&r.report)).collect();
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let solve_s = median(&|r| r.seconds_solve);
        let total_s = median(&|r| r.seconds_total);
        let result = &runs[0];
        let r = &result.report;
        println!(
            "threads {threads}: {} frames, {} markers, {} free DoF{}, {} runs: {:.0} frames/s solving ({:.4} s), {:.0} frames/s overall ({:.4} s wall, {:.4} s CPU = {:.0} frames per CPU-second); {:.1} LM steps/frame; RMS mean {:.2} mm, median {:.2}, p95 {:.2}; height {:.3} m ({})",
            r.fitted_frames,
            r.markers_used.len(),
            6 + result.tree.dof_count() - r.locked_joints.len(),
            if calibrate { ", calibrated" } else { "" },
            runs.len(),
            r.fitted_frames as f64 / solve_s,
            solve_s,
            r.fitted_frames as f64 / total_s,
            total_s,
            cpu,
            r.fitted_frames as f64 / cpu,
            r.lm_iterations_mean,
            r.rms_mm_mean,
            r.rms_mm_median,
            r.rms_mm_p95,
            r.height_m,
            r.height_source,
        );
    }
}

/// Removes `flag` from `args`, saying whether it was there.
fn take_flag(args: &mut Vec<String>, flag: &str) -> bool {
    let before = args.len();
    args.retain(|a| a != flag);
    args.len() != before
}

/// User + system CPU time of this process, s (Linux `/proc/self/stat`, clock ticks of 10 ms).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    (ticks(11) + ticks(12)) / 100.0
}
