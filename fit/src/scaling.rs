//! Subject height from the markers.
//!
//! The height is the one at which the Winter-scaled model fits a few frames best: a coarse scan
//! over 1.2–2.3 m in 0.1 m steps, then a golden-section search in the best step's neighbourhood,
//! each candidate scored by the mean marker RMS of up to [`FRAMES`] frames spread over the first
//! [`EARLY_FRAMES`] usable frames. Because the long chains (ankle–knee–hip, shoulder–elbow–wrist,
//! pelvis–head) dominate that error, this is an estimate from segment distances in effect, but one
//! that needs no per-set list of landmark pairs and works for any marker set.
//!
//! Checked (`tests/fit_corpus.rs`) against the height a Plug-in Gait capture's markers imply: the
//! 95th percentile over frames of the mean height of the four head markers above the floor,
//! divided by 0.9497, the height of those markers in the model's zero pose as a fraction of body
//! height ((530 + 419.7) / 1000): 1.529 m estimated vs 1.525 m implied (Vicon's own
//! `PROCESSING:Height` says 1.505 m); and against KIT's recorded height (1.720 vs 1.68 m).

use mmm::kinematics::KinematicTree;
use nalgebra::Vector3;

use super::solver::FrameSolver;

/// Frames scored per candidate height.
pub const FRAMES: usize = 8;
/// The frames are taken from this many usable frames at the start of the capture.
pub const EARLY_FRAMES: usize = 200;

/// Height search range, m.
const RANGE_M: (f64, f64) = (1.2, 2.3);

/// Estimate the subject height (m) for the normalised fitting model `normalised` (its points'
/// weights and slide lines as in [`FrameSolver::with_lines`]).
pub fn estimate_height(
    normalised: &KinematicTree,
    weights: &[f64],
    lines: &[Option<Vector3<f64>>],
    observed: &[Option<[f64; 3]>],
    usable: &[usize],
) -> f64 {
    let n = normalised.point_count();
    estimate_height_of(
        normalised,
        weights,
        lines,
        &|f| observed[f * n..(f + 1) * n].to_vec(),
        usable,
    )
}

/// [`estimate_height`] with frame `f`'s observations made on demand by `frame` (no frames ×
/// markers copy of the capture).
pub(crate) fn estimate_height_of(
    normalised: &KinematicTree,
    weights: &[f64],
    lines: &[Option<Vector3<f64>>],
    frame: &dyn Fn(usize) -> Vec<Option<[f64; 3]>>,
    usable: &[usize],
) -> f64 {
    let early = &usable[..usable.len().min(EARLY_FRAMES)];
    let picked: Vec<usize> = (0..FRAMES.min(early.len()))
        .map(|i| early[i * early.len() / FRAMES.min(early.len())])
        .collect();
    // Each frame's fit at the last candidate height seeds its fit at the next: neighbouring
    // heights have neighbouring poses, so most candidates cost a few warm LM steps per frame.
    let seeds = std::cell::RefCell::new(vec![None; picked.len()]);
    let cost = |h: f64| {
        let tree = normalised.scaled(h, 1.0);
        let mut solver = FrameSolver::new(&tree, weights, 0.0).with_lines(lines);
        let mut seeds = seeds.borrow_mut();
        let mut rms = Vec::with_capacity(picked.len());
        for (&f, seed) in picked.iter().zip(seeds.iter_mut()) {
            let fit = solver.fit(&frame(f), seed.as_ref());
            if let Some(fit) = fit {
                rms.push(fit.rms_mm);
                *seed = Some(fit);
            }
        }
        if rms.is_empty() {
            f64::INFINITY
        } else {
            rms.iter().sum::<f64>() / rms.len() as f64
        }
    };
    let steps = ((RANGE_M.1 - RANGE_M.0) / 0.1).round() as usize;
    let (mut best_h, mut best_cost) = (RANGE_M.0, f64::INFINITY);
    for i in 0..=steps {
        let h = RANGE_M.0 + 0.1 * i as f64;
        let c = cost(h);
        if c < best_cost {
            (best_h, best_cost) = (h, c);
        }
    }
    golden_section(cost, best_h - 0.1, best_h + 0.1, 0.002)
}

/// Minimum of a unimodal `f` on `[a, b]` to within `tol`.
fn golden_section(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64, tol: f64) -> f64 {
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    while b - a > tol {
        if fc < fd {
            b = d;
            (d, fd) = (c, fc);
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            (c, fc) = (d, fd);
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    (a + b) / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn golden_section_finds_a_parabola_minimum() {
        let m = golden_section(|x| (x - 1.73).powi(2), 1.6, 1.8, 1e-4);
        assert!((m - 1.73).abs() < 1e-4);
    }
}
