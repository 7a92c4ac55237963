//! Calibration of the marker offsets on their segments (`--calibrate`).
//!
//! Real markers do not sit where the model's nominal offsets put them (on the KIT data torso
//! markers are 30–110 mm off). Calibration alternates two exact minimisations of the same weighted
//! marker error over up to [`FRAMES`] frames spread over the trial: fit the poses with the current
//! offsets, then set each marker's offset to the mean of its observed positions expressed in its
//! segment's frame. A weak pull towards the nominal offset ([`NOMINAL_WEIGHT`] frames' worth) keeps
//! rarely seen markers in place. [`ROUNDS`] rounds.
//!
//! A marker that slides along a line on its segment (`slide`) is fitted by its distance from the
//! line; its offset update is the same mean, which moves the line perpendicular to itself and puts
//! the point on it at the mean foot of the perpendicular (where the marker sits on average).

use mmm::kinematics::{AttachedPoint, KinematicTree};
use nalgebra::Vector3;

use super::solver::{FrameFit, FrameSolver};

/// Frames used for calibration.
pub const FRAMES: usize = 120;
/// Alternations of pose fit and offset update.
pub const ROUNDS: usize = 4;
/// The nominal offset counts as this many observations.
pub const NOMINAL_WEIGHT: f64 = 2.0;

/// A copy of `tree` (scaled, points = the used markers) with calibrated point offsets.
pub fn calibrate(
    tree: &KinematicTree,
    weights: &[f64],
    lines: &[Option<Vector3<f64>>],
    observed: &[Option<[f64; 3]>],
    usable: &[usize],
) -> KinematicTree {
    let n = tree.point_count();
    calibrate_of(
        tree,
        weights,
        lines,
        &|f| observed[f * n..(f + 1) * n].to_vec(),
        usable,
    )
}

/// [`calibrate`] with frame `f`'s observations made on demand by `frame`.
pub(crate) fn calibrate_of(
    tree: &KinematicTree,
    weights: &[f64],
    lines: &[Option<Vector3<f64>>],
    frame: &dyn Fn(usize) -> Vec<Option<[f64; 3]>>,
    usable: &[usize],
) -> KinematicTree {
    let picked: Vec<usize> = (0..FRAMES.min(usable.len()))
        .map(|i| usable[i * usable.len() / FRAMES.min(usable.len())])
        .collect();
    let nominal: Vec<Vector3<f64>> = tree.points().iter().map(|p| p.offset_mm).collect();
    let mut current = tree.clone();
    // Each frame's pose of the last round starts its fit in the next (offsets move little).
    let mut seeds: Vec<Option<FrameFit>> = vec![None; picked.len()];
    for _ in 0..ROUNDS {
        let (sums, counts) = local_sums(&current, weights, lines, frame, &picked, &mut seeds);
        let points: Vec<AttachedPoint> = current
            .points()
            .iter()
            .enumerate()
            .map(|(k, p)| AttachedPoint {
                offset_mm: (sums[k] + nominal[k] * NOMINAL_WEIGHT) / (counts[k] + NOMINAL_WEIGHT),
                ..p.clone()
            })
            .collect();
        match KinematicTree::new(current.nodes().to_vec(), points) {
            Ok(t) => current = t,
            Err(_) => break, // same nodes and point names: cannot happen
        }
    }
    current
}

/// Fit `frames` (starting from `seeds`, else the previous frame's fit; the fits are left in
/// `seeds`) and sum each marker's observed position in its node's frame.
fn local_sums(
    tree: &KinematicTree,
    weights: &[f64],
    lines: &[Option<Vector3<f64>>],
    frame: &dyn Fn(usize) -> Vec<Option<[f64; 3]>>,
    frames: &[usize],
    seeds: &mut [Option<FrameFit>],
) -> (Vec<Vector3<f64>>, Vec<f64>) {
    let n = tree.point_count();
    let mut sums = vec![Vector3::zeros(); n];
    let mut counts = vec![0.0; n];
    let mut solver = FrameSolver::new(tree, weights, 0.0).with_lines(lines);
    let mut previous: Option<FrameFit> = None;
    for (&f, seed) in frames.iter().zip(seeds.iter_mut()) {
        let obs = frame(f);
        let Some(fit) = solver.fit(&obs, seed.as_ref().or(previous.as_ref())) else {
            continue;
        };
        *seed = Some(fit.clone());
        solver.errors_mm(&fit); // leaves FK of the fit in the workspace
        let ws = solver.workspace();
        for (k, o) in obs.iter().enumerate() {
            let Some(v) = o else { continue };
            let tf = ws.node_world(tree.point(k).node);
            let local =
                tf.rotation.matrix().transpose() * (Vector3::from(*v) - tf.translation.vector);
            sums[k] += local;
            counts[k] += 1.0;
        }
        previous = Some(fit);
    }
    (sums, counts)
}
