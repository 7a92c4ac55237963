//! Where a fit's marker error lies: fit a capture, then express every marker's error (observed −
//! model) in its segment's frame and print, per marker, the mean error vector (a bias: the offset
//! is wrong for this subject) and the RMS of each local axis component (x, y, z; z is the long axis
//! of the limb segments), plus the RMS perpendicular to z.
//!
//! ```text
//! cargo run --release -p mmm-fit --example fit_residuals -- CAPTURE.c3d [SET]
//! ```

use mmm::kinematics::{ModelPose, ROOT_COLUMNS};
use mmm_fit::marker_set::label_column;
use mmm_fit::{fit, FitOptions, MarkerSet};
use nalgebra::Vector3;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(path) = args.get(1) else {
        eprintln!("usage: fit_residuals CAPTURE [SET]");
        std::process::exit(2);
    };
    let set_name = args.get(2).map_or("plug-in-gait", String::as_str);
    let markers = mmm_converters::capture::read(path.as_ref())
        .expect("read")
        .markers
        .to_marker_sensor();
    let set = MarkerSet::by_name_or_file(set_name).expect("marker set");
    let options = FitOptions {
        marker_set: Some(set.clone()),
        ..FitOptions::default()
    };
    let result = fit(&markers, &options).expect("fit");
    let tree = &result.tree;
    println!(
        "height {:.3} m, RMS mean {:.2} mm",
        result.height_m, result.report.rms_mm_mean
    );
    let columns: Vec<usize> = tree
        .points()
        .iter()
        .map(|p| label_column(&markers.labels, &p.name).expect("label"))
        .collect();
    let mut ws = tree.workspace();
    let n = tree.point_count();
    let mut sum = vec![Vector3::zeros(); n];
    let mut sum_sq = vec![Vector3::zeros(); n];
    let mut count = vec![0.0; n];
    for (f, x) in result.x.iter().enumerate() {
        if !result.fitted[f] {
            continue;
        }
        let pose = ModelPose::new([x[0], x[1], x[2]], [x[3], x[4], x[5]]);
        tree.forward_points(&pose, &x[ROOT_COLUMNS..], &mut ws);
        for (k, p) in tree.points().iter().enumerate() {
            let Some(o) = markers.position_mm(f, columns[k]) else {
                continue;
            };
            let tf = ws.node_world(p.node);
            let local =
                tf.rotation.matrix().transpose() * (Vector3::from(o) - tf.translation.vector);
            let e = local - p.offset_mm;
            sum[k] += e;
            sum_sq[k] += e.component_mul(&e);
            count[k] += 1.0;
        }
    }
    println!(
        "marker     node               bias x,y,z (mm)        rms x,y,z (mm)      rms ⊥z  rms"
    );
    let mut rows: Vec<usize> = (0..n).collect();
    rows.sort_by(|&a, &b| {
        let t = |k: usize| sum_sq[k].sum() / count[k];
        t(b).total_cmp(&t(a))
    });
    for k in rows {
        let p = tree.point(k);
        let c = count[k].max(1.0);
        let bias = sum[k] / c;
        let rms = (sum_sq[k] / c).map(f64::sqrt);
        println!(
            "{:<6} {:<20} {:7.1} {:7.1} {:7.1}   {:6.1} {:6.1} {:6.1}   {:6.1} {:6.1}",
            p.name,
            tree.nodes()[p.node].name,
            bias.x,
            bias.y,
            bias.z,
            rms.x,
            rms.y,
            rms.z,
            (rms.x * rms.x + rms.y * rms.y).sqrt(),
            rms.norm()
        );
    }
}
