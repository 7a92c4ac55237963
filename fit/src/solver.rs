//! The per-frame fit: weighted marker least squares over the root pose and the joints, bounded by
//! the joint limits, solved by [`BoundedLm`] with analytic Jacobians.
//!
//! Parameters `x = [root x, y, z (mm), roll, pitch, yaw (rad), q (DoF order of the tree)]`;
//! residuals `√wₖ·(FK(x)ₖ − observedₖ)` in mm, three per marker, zero for markers missing in the
//! frame. A marker with a slide line ([`FrameSolver::with_lines`]: somewhere on the line through
//! its point along an axis of its node, e.g. a Plug-in Gait thigh wand at an unknown height on the
//! thigh) has as residual the perpendicular from its observation to that line, `√wₖ·(I − a aᵀ)
//! (FK(x)ₖ − observedₖ)` with `a` the line's world direction, and as Jacobian the point Jacobian of
//! the foot of that perpendicular, projected the same way: the slide position is eliminated
//! (variable projection), and by the envelope theorem the gradient is exact.
//!
//! A frame starts from the previous frame's solution (warm start); without one, or when the error
//! jumps, it also starts from a cold candidate (the zero pose rigidly aligned to the visible
//! markers by Kabsch) and keeps the better of the two.

use mmm::kinematics::{JointKind, KinematicTree, ModelPose, ROOT_COLUMNS};
use mmm::solve::{BoundedLm, Bounds, LeastSquares, LmOptions, Prior};
use mmm::FkWorkspace;
use nalgebra::{Matrix3, Point3, Vector3};

/// Observed positions of the tree's points in one frame, mm (`None` = not seen).
pub type Observation = [Option<[f64; 3]>];

/// The least-squares problem of one frame.
struct FrameProblem<'t> {
    tree: &'t KinematicTree,
    ws: FkWorkspace,
    /// √weight per point.
    sqrt_weight: Vec<f64>,
    target_mm: Vec<[f64; 3]>,
    /// Points seen in this frame.
    seen: Vec<usize>,
    /// Per point: the joints that move it, leaf to root.
    chains: Vec<Vec<Link>>,
    /// Per point: the unit direction, in its node's frame, of the line it may slide along.
    line_axis: Vec<Option<Vector3<f64>>>,
}

/// A joint on a point's chain: its node, its parameter column and how the column is formed.
#[derive(Debug, Clone, Copy)]
struct Link {
    node: usize,
    column: usize,
    /// The mimic multiplier (1 for a DoF of its own).
    factor: f64,
    axis: Vector3<f64>,
    prismatic: bool,
}

/// The chains of every point of `tree` (same columns as [`KinematicTree::points_jacobian`]).
fn point_chains(tree: &KinematicTree) -> Vec<Vec<Link>> {
    tree.points()
        .iter()
        .map(|p| {
            let mut links = Vec::new();
            let mut node = Some(p.node);
            while let Some(i) = node {
                let n = tree.node(i);
                let dof = match (tree.node_dof(i), n.mimic) {
                    (Some(d), _) => Some((d, 1.0)),
                    (None, Some(m)) => tree.node_dof(m.source).map(|d| (d, m.multiplier)),
                    (None, None) => None,
                };
                if let (Some((d, factor)), Some(axis)) = (dof, n.joint.axis()) {
                    links.push(Link {
                        node: i,
                        column: ROOT_COLUMNS + d,
                        factor,
                        axis: axis.into_inner(),
                        prismatic: matches!(n.joint, JointKind::Prismatic { .. }),
                    });
                }
                node = n.parent;
            }
            links
        })
        .collect()
}

impl FrameProblem<'_> {
    fn params(&self) -> usize {
        ROOT_COLUMNS + self.tree.dof_count()
    }

    fn pose(x: &[f64]) -> ModelPose {
        ModelPose::new([x[0], x[1], x[2]], [x[3], x[4], x[5]])
    }

    /// For seen point `k` at the FK in the workspace: the model point closest to the observation
    /// (the point itself, or for a slide marker the foot of the perpendicular from the observation
    /// onto its line), the error vector model − observed from there (mm, world) and the line's
    /// world direction.
    fn closest(&self, k: usize) -> (Vector3<f64>, Vector3<f64>, Option<Vector3<f64>>) {
        let p = self.ws.point_world_mm(k).coords;
        let e = p - Vector3::from(self.target_mm[k]);
        match self.line_axis[k] {
            None => (p, e, None),
            Some(local) => {
                let a = self
                    .ws
                    .node_world(self.tree.point(k).node)
                    .rotation
                    .matrix()
                    * local;
                let along = a.dot(&e);
                (p - a * along, e - a * along, Some(a))
            }
        }
    }
}

impl LeastSquares for FrameProblem<'_> {
    fn dims(&self) -> (usize, usize) {
        (3 * self.tree.point_count(), self.params())
    }

    fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
        self.tree
            .forward_points(&Self::pose(x), &x[ROOT_COLUMNS..], &mut self.ws);
        r.fill(0.0);
        for &k in &self.seen {
            let (_, e, _) = self.closest(k);
            let w = self.sqrt_weight[k];
            for axis in 0..3 {
                r[3 * k + axis] = w * e[axis];
            }
        }
    }

    /// The analytic position Jacobian of [`KinematicTree::points_jacobian`], written straight
    /// into the solver's row-major rows of the seen points (same columns; a test checks the two
    /// agree): the copy out of a column-major matrix cost a fifth of the solve. For a slide
    /// marker, the Jacobian of the foot point on its line with each column projected
    /// perpendicular to the line (see the module docs; a test checks it by finite differences).
    fn jacobian(&mut self, x: &[f64], j: &mut [f64]) {
        let n = self.params();
        let pose = Self::pose(x);
        let root = Vector3::from(pose.root_position_mm);
        let rpy_axes = pose.rpy_derivative_axes();
        for &k in &self.seen {
            let w = self.sqrt_weight[k];
            let (p, _, line) = self.closest(k);
            let rows = &mut j[3 * k * n..(3 * k + 3) * n];
            let mut add = |column: usize, v: Vector3<f64>| {
                let v = line.map_or(v, |a| v - a * a.dot(&v));
                for axis in 0..3 {
                    rows[axis * n + column] += w * v[axis];
                }
            };
            for axis in 0..3 {
                add(axis, Vector3::ith(axis, 1.0));
            }
            for (c, a) in rpy_axes.iter().enumerate() {
                add(3 + c, a.cross(&(p - root)));
            }
            for link in &self.chains[k] {
                let tf = self.ws.node_world(link.node);
                let world_axis = tf.rotation.matrix() * link.axis;
                let v = if link.prismatic {
                    world_axis
                } else {
                    world_axis.cross(&(p - tf.translation.vector))
                };
                add(link.column, v * link.factor);
            }
        }
    }
}

/// The fitted state of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameFit {
    /// `[root position mm, root rpy rad, q]`.
    pub x: Vec<f64>,
    /// RMS over the seen markers of the distance model − observed, mm (unweighted).
    pub rms_mm: f64,
    /// LM trial steps spent on this frame (all starts).
    pub iterations: usize,
}

/// Fits frames one after another, warm-starting each from the last.
pub struct FrameSolver<'t> {
    problem: FrameProblem<'t>,
    bounds: Bounds,
    warm: BoundedLm,
    cold: BoundedLm,
    /// Zero-pose point positions (root at the origin), mm: the rigid template of the cold start.
    template_mm: Vec<Point3<f64>>,
    prior_weights: Vec<f64>,
    center: Vec<f64>,
    /// Points carried by each node's subtree.
    subtree_points: Vec<usize>,
}

/// Weight (mm² per rad²) of the pull of every joint towards its start value.
pub const REGULARISATION: f64 = 0.01;
/// A cold start restarts a limb when its worst marker is off by more than this (and 3× the median).
const RESTART_ERROR_MM: f64 = 15.0;
/// Limb restarts per cold start.
const RESTART_ROUNDS: usize = 3;

/// Fewest markers with which a frame is fitted.
pub const MIN_MARKERS: usize = 4;

impl<'t> FrameSolver<'t> {
    /// A solver for `tree` (its points are the markers), point weights `weights` (≥ 0), joint
    /// velocity penalty `smoothness` (0 = none).
    pub fn new(tree: &'t KinematicTree, weights: &[f64], smoothness: f64) -> Self {
        let n = ROOT_COLUMNS + tree.dof_count();
        let mut lo = vec![f64::NEG_INFINITY; ROOT_COLUMNS];
        let mut hi = vec![f64::INFINITY; ROOT_COLUMNS];
        lo.extend_from_slice(tree.lower_limits());
        hi.extend_from_slice(tree.upper_limits());
        // The tree's limits are valid (lo ≤ hi, checked when it was built); fall back to no bounds
        // rather than fail if a caller hands in a tree with a NaN limit.
        let bounds = Bounds::new(lo, hi).unwrap_or_else(|_| Bounds::unbounded(n));
        let mut ws = tree.workspace();
        let zero = vec![0.0; tree.dof_count()];
        tree.forward_points(&ModelPose::new([0.0; 3], [0.0; 3]), &zero, &mut ws);
        let template_mm = ws.points_world_mm().to_vec();
        let options = |max_iterations| LmOptions {
            max_iterations,
            // Costs are in mm². A step lowering the cost by 1e-4 of itself moves the RMS by 5e-5 of
            // itself (0.003 mm at 55 mm): far below marker noise. Tighter, large-residual fits
            // (nominal offsets on cluster markers) crept on for 20–30 steps at no visible gain.
            gtol: 1e-3,
            xtol: 1e-7,
            ftol: 1e-4,
            ..LmOptions::default()
        };
        let mut prior_weights = vec![0.0; n];
        prior_weights[ROOT_COLUMNS..].fill(smoothness.max(0.0) + REGULARISATION);
        FrameSolver {
            problem: FrameProblem {
                tree,
                ws,
                sqrt_weight: weights.iter().map(|w| w.max(0.0).sqrt()).collect(),
                target_mm: vec![[0.0; 3]; tree.point_count()],
                seen: Vec::with_capacity(tree.point_count()),
                chains: point_chains(tree),
                line_axis: vec![None; tree.point_count()],
            },
            bounds,
            warm: BoundedLm::new(options(30)).unwrap_or_default(),
            cold: BoundedLm::new(options(200)).unwrap_or_default(),
            template_mm,
            prior_weights,
            center: vec![0.0; n],
            subtree_points: tree.subtree_point_counts(),
        }
    }

    /// Let the points with an axis in `lines` (a direction in their node's frame, normalised
    /// here; same order as the tree's points) slide along the line through them in that direction:
    /// their error is their observation's distance from that line.
    pub fn with_lines(mut self, lines: &[Option<Vector3<f64>>]) -> Self {
        for (slot, axis) in self.problem.line_axis.iter_mut().zip(lines) {
            *slot = axis.and_then(|a| a.try_normalize(1e-12));
        }
        self
    }

    /// Fit one frame. `previous` is the last frame's fit (warm start); `None` after a gap.
    /// Returns `None` when fewer than [`MIN_MARKERS`] markers are seen.
    pub fn fit(&mut self, observed: &Observation, previous: Option<&FrameFit>) -> Option<FrameFit> {
        self.fit_tracking(observed, previous, None)
    }

    /// [`fit`](Self::fit) of the next frame of a sequence, the warm start moved on from `previous`
    /// by `velocity` (parameter change per frame, e.g. between the two last fits): on a smooth
    /// motion this lands closer and saves LM steps. The prior still pulls towards `previous`, so
    /// `smoothness` stays a velocity penalty.
    pub fn fit_tracking(
        &mut self,
        observed: &Observation,
        previous: Option<&FrameFit>,
        velocity: Option<&[f64]>,
    ) -> Option<FrameFit> {
        self.set_targets(observed)?;
        let warm = previous.map(|p| {
            let mut start = p.x.clone();
            if let Some(v) = velocity {
                start.iter_mut().zip(v).for_each(|(x, v)| *x += v);
            }
            self.solve(start, &p.x, true)
        });
        let jumped = match (&warm, previous) {
            (Some(w), Some(p)) => w.rms_mm > (1.5 * p.rms_mm).max(p.rms_mm + 10.0),
            _ => true,
        };
        if !jumped {
            return warm;
        }
        let cold = self.cold_solve();
        match warm {
            Some(w) if w.rms_mm <= cold.rms_mm => Some(w),
            _ => Some(cold),
        }
    }

    /// Solve from the aligned zero pose; while one marker is far worse than the rest (a limb in the
    /// wrong basin, e.g. the arm twisted the other way), restart that marker's limb from a few
    /// spread joint values and keep the best.
    fn cold_solve(&mut self) -> FrameFit {
        let start = self.cold_start();
        let center = start.clone();
        let mut best = self.solve(start, &center, false);
        for _ in 0..RESTART_ROUNDS {
            let errors = self.errors_mm(&best);
            let mut seen: Vec<(f64, usize)> = errors
                .iter()
                .enumerate()
                .filter_map(|(k, e)| e.map(|e| (e, k)))
                .collect();
            seen.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (Some(&(worst, point)), Some(&(median, _))) =
                (seen.last(), seen.get(seen.len() / 2))
            else {
                break;
            };
            if worst <= (3.0 * median).max(RESTART_ERROR_MM) {
                break;
            }
            let chain = self.limb_dofs(point);
            let mut improved = false;
            for fraction in [0.2, 0.5, 0.8] {
                let mut x = best.x.clone();
                for &d in &chain {
                    let (lo, hi) = (self.bounds.lo()[d], self.bounds.hi()[d]);
                    if lo.is_finite() && hi.is_finite() {
                        x[d] = lo + fraction * (hi - lo);
                    }
                }
                let trial = self.solve(x, &center, false);
                if trial.rms_mm < best.rms_mm - 1e-6 {
                    best = trial;
                    improved = true;
                }
            }
            if !improved {
                break;
            }
        }
        best
    }

    /// Parameter indices of the joints between point `k` and the trunk: its movable ancestors
    /// whose subtree carries at most a third of the points.
    fn limb_dofs(&self, k: usize) -> Vec<usize> {
        let tree = self.problem.tree;
        let limit = tree.point_count() / 3;
        tree.ancestors(tree.point(k).node)
            .take_while(|&i| self.subtree_points[i] <= limit)
            .filter_map(|i| tree.node_dof(i).map(|d| ROOT_COLUMNS + d))
            .collect()
    }

    /// Load the frame's observations; `None` when too few markers are seen.
    fn set_targets(&mut self, observed: &Observation) -> Option<()> {
        let p = &mut self.problem;
        p.seen.clear();
        for (k, o) in observed.iter().enumerate().take(p.tree.point_count()) {
            if let Some(v) = o {
                if v.iter().all(|c| c.is_finite()) && p.sqrt_weight[k] > 0.0 {
                    p.target_mm[k] = *v;
                    p.seen.push(k);
                }
            }
        }
        (p.seen.len() >= MIN_MARKERS).then_some(())
    }

    /// Solve from `x`. The prior pulls the joints towards `center` (the previous frame when
    /// warm): with weight `smoothness` as a velocity penalty, and always with [`REGULARISATION`],
    /// which fixes the directions no marker sees (a twist split between pelvis and torso joints
    /// with no marker between them) without measurably moving the others.
    fn solve(&mut self, mut x: Vec<f64>, center: &[f64], warm: bool) -> FrameFit {
        let lm = if warm { &mut self.warm } else { &mut self.cold };
        self.bounds.project(&mut x);
        // Lengths are the caller's to get right; a wrong one comes back from the solver as an
        // unusable fit, not a panic.
        self.center.clear();
        self.center.extend_from_slice(center);
        let prior = Prior::per_parameter(&self.center, &self.prior_weights);
        let Ok(report) = lm.solve_with_prior(&mut self.problem, &self.bounds, &prior, &mut x)
        else {
            // Only a non-finite start can fail here; report it as an unusable fit.
            return FrameFit {
                x,
                rms_mm: f64::INFINITY,
                iterations: 0,
            };
        };
        let rms_mm = self.rms_at(&x);
        FrameFit {
            x,
            rms_mm,
            iterations: report.iterations,
        }
    }

    /// RMS (mm, unweighted) of the seen markers at `x`; leaves FK of `x` in the workspace.
    fn rms_at(&mut self, x: &[f64]) -> f64 {
        let p = &mut self.problem;
        p.tree
            .forward_points(&FrameProblem::pose(x), &x[ROOT_COLUMNS..], &mut p.ws);
        let sum: f64 = p.seen.iter().map(|&k| p.closest(k).1.norm_squared()).sum();
        (sum / p.seen.len().max(1) as f64).sqrt()
    }

    /// The zero pose, rigidly aligned to the seen markers (weighted Kabsch).
    fn cold_start(&self) -> Vec<f64> {
        let p = &self.problem;
        let mut x = vec![0.0; ROOT_COLUMNS + p.tree.dof_count()];
        let pairs: Vec<(Point3<f64>, Point3<f64>, f64)> = p
            .seen
            .iter()
            .map(|&k| {
                let w = p.sqrt_weight[k] * p.sqrt_weight[k];
                (self.template_mm[k], Point3::from(p.target_mm[k]), w)
            })
            .collect();
        let (rotation, translation) = kabsch(&pairs);
        x[..3].copy_from_slice(translation.as_slice());
        x[3..6].copy_from_slice(&rpy_from_matrix(&rotation));
        // Start inside the box: the zero pose is within every body joint's limits, but be safe.
        self.bounds.project(&mut x);
        x
    }

    /// Per-point errors (model − observed distance, mm; for a slide marker the distance from its
    /// line) at `fit`, `None` for unseen points.
    pub fn errors_mm(&mut self, fit: &FrameFit) -> Vec<Option<f64>> {
        self.rms_at(&fit.x);
        let p = &self.problem;
        let mut out = vec![None; p.tree.point_count()];
        for &k in &p.seen {
            out[k] = Some(p.closest(k).1.norm());
        }
        out
    }

    /// The workspace after [`errors_mm`](Self::errors_mm) or a fit: FK of the last solution.
    pub fn workspace(&self) -> &FkWorkspace {
        &self.problem.ws
    }
}

/// Weighted Kabsch: the rotation R and translation t minimising Σ w‖R·a + t − b‖².
pub fn kabsch(pairs: &[(Point3<f64>, Point3<f64>, f64)]) -> (Matrix3<f64>, Vector3<f64>) {
    let total: f64 = pairs.iter().map(|p| p.2).sum();
    if pairs.is_empty() || total <= 0.0 {
        return (Matrix3::identity(), Vector3::zeros());
    }
    let ca = pairs.iter().map(|p| p.0.coords * p.2).sum::<Vector3<f64>>() / total;
    let cb = pairs.iter().map(|p| p.1.coords * p.2).sum::<Vector3<f64>>() / total;
    let mut h = Matrix3::zeros();
    for (a, b, w) in pairs {
        h += (a.coords - ca) * (b.coords - cb).transpose() * *w;
    }
    let svd = h.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return (Matrix3::identity(), cb - ca);
    };
    let v = v_t.transpose();
    let d = (v * u.transpose()).determinant().signum();
    let fix = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d));
    let r = v * fix * u.transpose();
    (r, cb - r * ca)
}

/// Roll, pitch, yaw (rad) with `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.
pub fn rpy_from_matrix(r: &Matrix3<f64>) -> [f64; 3] {
    let roll = r[(2, 1)].atan2(r[(2, 2)]);
    let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    [roll, pitch, yaw]
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn jacobian_equals_the_kinematics_one() {
        let tree = mmm::model::scaled_reference_model(1.7, 70.0);
        let weights = vec![1.0; tree.point_count()];
        let mut solver = FrameSolver::new(&tree, &weights, 0.0);
        let observed: Vec<Option<[f64; 3]>> = vec![Some([0.0; 3]); tree.point_count()];
        solver.set_targets(&observed).unwrap();
        let n = ROOT_COLUMNS + tree.dof_count();
        let mut x: Vec<f64> = (0..n).map(|i| 0.1 * ((i * 7) % 11) as f64 - 0.5).collect();
        x[..3].copy_from_slice(&[100.0, -50.0, 900.0]);
        solver.bounds.project(&mut x);
        let m = 3 * tree.point_count();
        let (mut r, mut j) = (vec![0.0; m], vec![0.0; m * n]);
        solver.problem.residuals(&x, &mut r);
        solver.problem.jacobian(&x, &mut j);
        let mut reference = nalgebra::DMatrix::zeros(m, n);
        let all: Vec<usize> = (0..tree.point_count()).collect();
        let pose = FrameProblem::pose(&x);
        tree.forward(&pose, &x[ROOT_COLUMNS..], &mut solver.problem.ws);
        tree.points_jacobian(&pose, &solver.problem.ws, &all, &mut reference);
        for row in 0..m {
            for col in 0..n {
                let d = (j[row * n + col] - reference[(row, col)]).abs();
                assert!(d < 1e-9, "({row}, {col}): {d}");
            }
        }
    }

    /// Slide markers: the residual is perpendicular to the line, the Jacobian is the finite-
    /// difference one projected perpendicular to the line, and Jᵀr is the exact gradient of ½‖r‖².
    #[test]
    fn line_residual_and_jacobian_match_finite_differences() {
        let tree = mmm::model::scaled_reference_model(1.7, 70.0);
        let count = tree.point_count();
        let lines: Vec<Option<Vector3<f64>>> = (0..count)
            .map(|k| (k % 2 == 0).then(|| Vector3::new(0.3, -0.2, 1.0)))
            .collect();
        let weights: Vec<f64> = (0..count).map(|k| 1.0 + (k % 3) as f64).collect();
        let mut solver = FrameSolver::new(&tree, &weights, 0.0).with_lines(&lines);
        let n = ROOT_COLUMNS + tree.dof_count();
        let mut x: Vec<f64> = (0..n).map(|i| 0.1 * ((i * 7) % 11) as f64 - 0.5).collect();
        x[..3].copy_from_slice(&[100.0, -50.0, 900.0]);
        solver.bounds.project(&mut x);
        // Observations 20–60 mm off the model points, in varying directions.
        let offset = |k: usize| Vector3::new((k as f64).sin(), (2.0 * k as f64).cos(), 0.5) * 40.0;
        tree.forward_points(
            &FrameProblem::pose(&x),
            &x[ROOT_COLUMNS..],
            &mut solver.problem.ws,
        );
        let observed: Vec<Option<[f64; 3]>> = (0..count)
            .map(|k| {
                let p = solver.problem.ws.point_world_mm(k);
                Some((p.coords + offset(k)).into())
            })
            .collect();
        solver.set_targets(&observed).unwrap();
        let problem = &mut solver.problem;
        let m = 3 * count;
        let (mut r, mut j) = (vec![0.0; m], vec![0.0; m * n]);
        problem.residuals(&x, &mut r);
        problem.jacobian(&x, &mut j);
        let directions: Vec<Option<Vector3<f64>>> =
            (0..count).map(|k| problem.closest(k).2).collect();
        let h = 1e-6;
        let (mut rp, mut rm) = (vec![0.0; m], vec![0.0; m]);
        let cost = |r: &[f64]| 0.5 * r.iter().map(|v| v * v).sum::<f64>();
        for col in 0..n {
            let mut xp = x.clone();
            xp[col] += h;
            let mut xm = x.clone();
            xm[col] -= h;
            problem.residuals(&xp, &mut rp);
            problem.residuals(&xm, &mut rm);
            let gradient_fd = (cost(&rp) - cost(&rm)) / (2.0 * h);
            let gradient: f64 = (0..m).map(|row| j[row * n + col] * r[row]).sum();
            assert!(
                (gradient - gradient_fd).abs() <= 1e-5 * gradient_fd.abs().max(1.0),
                "column {col}: gradient {gradient} vs {gradient_fd}"
            );
            for k in 0..count {
                let fd = Vector3::from_fn(|a, _| (rp[3 * k + a] - rm[3 * k + a]) / (2.0 * h));
                let analytic = Vector3::from_fn(|a, _| j[(3 * k + a) * n + col]);
                let expected = directions[k].map_or(fd, |a| fd - a * a.dot(&fd));
                assert!(
                    (analytic - expected).norm() <= 1e-5 * expected.norm().max(1.0),
                    "point {k}, column {col}: {analytic:?} vs {expected:?}"
                );
            }
        }
        for k in 0..count {
            let residual = Vector3::new(r[3 * k], r[3 * k + 1], r[3 * k + 2]);
            let full = weights[k].sqrt() * offset(k).norm();
            match directions[k] {
                Some(a) => assert!(residual.dot(&a).abs() < 1e-9 && residual.norm() < full),
                None => assert!((residual.norm() - full).abs() < 1e-9),
            }
        }
    }

    #[test]
    fn rpy_round_trip() {
        let rpy = [0.3, -0.4, 2.5];
        let back = rpy_from_matrix(&mmm::kinematics::rpy_matrix(rpy));
        for (a, b) in rpy.iter().zip(back) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn kabsch_recovers_a_rigid_motion() {
        let r = mmm::kinematics::rpy_matrix([0.1, 0.2, -1.3]);
        let t = Vector3::new(10.0, -20.0, 900.0);
        let pts = [
            [0.0, 0.0, 0.0],
            [100.0, 0.0, 0.0],
            [0.0, 50.0, 0.0],
            [0.0, 0.0, 70.0],
        ];
        let pairs: Vec<_> = pts
            .iter()
            .map(|p| {
                let a = Point3::from(*p);
                (a, Point3::from(r * a.coords + t), 1.0)
            })
            .collect();
        let (r2, t2) = kabsch(&pairs);
        assert!((r2 - r).norm() < 1e-9 && (t2 - t).norm() < 1e-9);
    }
}
