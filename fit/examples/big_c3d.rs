//! Write a large, realistic C3D for memory and speed measurements (issue 19):
//! `cargo run --release -p mmm-fit --example big_c3d -- IN.c3d FRAMES OUT.c3d [POINTS]`.
//!
//! The frames of `IN.c3d` (e.g. `../shared/corpus/c3d/pig/PiG_Motion-FlatFoot-Full.c3d`, whose
//! Plug-in Gait labels `--marker-set plug-in-gait` fits) are repeated until the output holds
//! `FRAMES` frames; each repetition is shifted forward by the distance the first one walked, so
//! the subject keeps walking instead of jumping back. `POINTS` (default 53) markers are kept: the
//! surface markers of the built-in `plug-in-gait` set first, then the file's other markers
//! (modelled ones) in file order; model outputs (angles, forces…), analog channels and events
//! are dropped. Rate and units are kept. Written by our own C3D writer (Intel float).
//! 176,851 frames give ~150 MB, 1,768,510 frames ~1.5 GB: write them under `/tmp` or `target/`.

use std::path::PathBuf;

use mmm_converters::{c3d, MarkerMotion, Positions};
use mmm_fit::MarkerSet;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(input), Some(frames), Some(output)) = (args.get(1), args.get(2), args.get(3)) else {
        eprintln!("usage: big_c3d IN.c3d FRAMES OUT.c3d");
        std::process::exit(2);
    };
    let Ok(frames) = frames.parse::<usize>() else {
        eprintln!("FRAMES must be a number, not {frames}");
        std::process::exit(2);
    };
    let keep = match args.get(4).map(|p| p.parse::<usize>()) {
        None => 53,
        Some(Ok(n)) => n,
        Some(Err(_)) => {
            eprintln!("POINTS must be a number");
            std::process::exit(2);
        }
    };
    let src = match c3d::read(&PathBuf::from(input)) {
        Ok(c) => select_points(&c.markers, keep),
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let n = src.points();
    if src.frames == 0 || n == 0 {
        eprintln!("{input}: no point data to repeat");
        std::process::exit(1);
    }
    // How far the capture moves from its first to its last frame along its main direction (mean
    // of the points present in both), so that each repetition starts where the previous one ended.
    let (mut shift, mut count) = ([0.0f64; 3], 0usize);
    for p in 0..n {
        if let (Some(a), Some(b)) = (src.position(0, p), src.position(src.frames - 1, p)) {
            for k in 0..3 {
                shift[k] += b[k] - a[k];
            }
            count += 1;
        }
    }
    if count > 0 {
        shift = shift.map(|s| s / count as f64);
    }
    // Only the walking direction: the up axis (whichever it is) stays put.
    let main = (0..3)
        .max_by(|&a, &b| shift[a].abs().total_cmp(&shift[b].abs()))
        .unwrap_or(0);
    for (k, s) in shift.iter_mut().enumerate() {
        if k != main {
            *s = 0.0;
        }
    }
    let mut positions = Vec::with_capacity(frames * n);
    let mut present = Vec::with_capacity(frames * n);
    for f in 0..frames {
        let (rep, g) = (f / src.frames, f % src.frames);
        for p in 0..n {
            let k = g * n + p;
            let v = src.positions.get(k);
            let d = shift.map(|s| s * rep as f64);
            positions.push([
                (v[0] + d[0]) as f32,
                (v[1] + d[1]) as f32,
                (v[2] + d[2]) as f32,
            ]);
            present.push(src.present[k]);
        }
    }
    let mut m = src.clone();
    m.frames = frames;
    m.positions = Positions::F32(positions);
    m.present = present;
    m.residuals = None;
    m.times_s = None;
    m.analog = Default::default();
    m.events = Vec::new();
    if let Err(e) = c3d::write_path(&m, &PathBuf::from(output)) {
        eprintln!("{output}: {e}");
        std::process::exit(1);
    }
    println!("{output}: {frames} frames × {n} points");
}

/// The capture with `keep` of its markers: those of the built-in Plug-in Gait set first, then the
/// other markers in file order.
fn select_points(m: &MarkerMotion, keep: usize) -> MarkerMotion {
    let pig = MarkerSet::builtin("plug-in-gait").map_or_else(Vec::new, |s| {
        s.markers.into_iter().map(|d| d.label).collect::<Vec<_>>()
    });
    let markers = (0..m.points()).filter(|&p| m.kinds.get(p).is_some_and(|k| k.is_marker()));
    let (mut points, rest): (Vec<usize>, Vec<usize>) = markers.partition(|&p| {
        let label = MarkerMotion::strip_prefix(&m.labels[p]);
        pig.iter().any(|l| l == label)
    });
    points.extend(rest);
    points.truncate(keep);
    points.sort_unstable();
    let n = m.points();
    let mut positions = Vec::with_capacity(m.frames * points.len());
    let mut present = Vec::with_capacity(m.frames * points.len());
    for f in 0..m.frames {
        for &p in &points {
            positions.push(m.positions.get(f * n + p));
            present.push(m.present[f * n + p]);
        }
    }
    MarkerMotion {
        labels: points.iter().map(|&p| m.labels[p].clone()).collect(),
        kinds: points.iter().map(|&p| m.kinds[p]).collect(),
        positions: Positions::F64(positions),
        present,
        residuals: None,
        ..m.clone()
    }
}
