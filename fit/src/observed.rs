//! Which joints the used markers can observe. A joint that moves no marker, or that moves fewer
//! than three markers only in ways earlier joints already do, has a flat direction in the fit that
//! only the regulariser fixes; the solver crept along those for many steps at no gain.

use mmm::kinematics::{KinematicTree, ModelPose, TreeError, ROOT_COLUMNS};
use nalgebra::{DMatrix, DVector};

/// The fitting model without the joints the used markers cannot observe: those that move no
/// marker (an arm without markers), and those that move fewer than three markers, all of them
/// already moved the same way by earlier joints (the upper neck when the only head marker is on
/// top of the head: with one point the neck chain has rank 3, not 6). Their directions would only
/// be fixed by the regulariser, along which the solver crept for many steps at no gain. They are
/// held at 0 and written as 0. A redundant joint carrying three or more markers (the thorax twist
/// with no marker between pelvis and thorax) stays free: with its partner it has a larger range
/// of motion than either alone.
pub(crate) struct ObservedJoints {
    /// The tree with those joints fixed at 0 (same nodes and points).
    pub tree: KinematicTree,
    /// Per DoF of `tree`, its DoF index in the full tree.
    full_dof: Vec<usize>,
    /// Names of the fixed joints.
    pub locked: Vec<String>,
}

/// A joint column counts as independent when its part orthogonal to the columns kept before it is
/// above this fraction of its norm. Structural dependence leaves rounding noise (~1e-15).
const INDEPENDENT_COLUMN: f64 = 1e-6;

impl ObservedJoints {
    pub fn of(full: &KinematicTree) -> Result<Self, TreeError> {
        let observable = Self::observable_dofs(full);
        let locked: Vec<String> = full
            .joint_names()
            .zip(&observable)
            .filter(|(_, seen)| !**seen)
            .map(|(name, _)| name.to_owned())
            .collect();
        let tree = full.with_fixed_joints(|n| locked.contains(&n.name), |_| 0.0)?;
        let full_dof = (0..tree.node_count())
            .filter_map(|i| tree.node_dof(i).and(full.node_dof(i)))
            .collect();
        Ok(ObservedJoints {
            tree,
            full_dof,
            locked,
        })
    }

    /// Per DoF, whether its marker-Jacobian column is independent of the root's and those of the
    /// DoFs before it (parents come first, so the proximal joint of a redundant chain is kept),
    /// tested in a generic pose inside the limits, where only structural dependence remains.
    fn observable_dofs(tree: &KinematicTree) -> Vec<bool> {
        let (lo, hi) = (tree.lower_limits(), tree.upper_limits());
        let q: Vec<f64> = (0..tree.dof_count())
            .map(|j| {
                // Spread over 0.3–0.7 of each range (golden-ratio sequence): no two joints alike.
                let t = 0.3 + 0.4 * (j as f64 * 0.618_033_988_75).fract();
                if lo[j].is_finite() && hi[j].is_finite() {
                    lo[j] + t * (hi[j] - lo[j])
                } else {
                    t
                }
            })
            .collect();
        let pose = ModelPose::new([0.0; 3], [0.1, -0.2, 0.3]);
        let mut ws = tree.workspace();
        tree.forward(&pose, &q, &mut ws);
        let all: Vec<usize> = (0..tree.point_count()).collect();
        let mut jacobian = DMatrix::zeros(3 * all.len(), ROOT_COLUMNS + tree.dof_count());
        tree.points_jacobian(&pose, &ws, &all, &mut jacobian);
        let mut basis: Vec<DVector<f64>> = Vec::new();
        let mut independent = |column: DVector<f64>| {
            let norm = column.norm();
            let mut rest = column;
            for b in &basis {
                rest -= b * b.dot(&rest);
            }
            let kept = norm > 0.0 && rest.norm() > INDEPENDENT_COLUMN * norm;
            if kept {
                basis.push(rest.normalize());
            }
            kept
        };
        for c in 0..ROOT_COLUMNS {
            independent(jacobian.column(c).into_owned());
        }
        let carried = tree.subtree_point_counts();
        let dof_nodes = tree.dof_nodes();
        (0..tree.dof_count())
            .map(|d| {
                independent(jacobian.column(ROOT_COLUMNS + d).into_owned())
                    || carried[dof_nodes[d]] >= 3
            })
            .collect()
    }

    /// Parameters of the reduced tree → parameters of the full tree (`dofs` joints), locked ones 0.
    pub fn expand(&self, x: &[f64], dofs: usize) -> Vec<f64> {
        let mut out = vec![0.0; ROOT_COLUMNS + dofs];
        out[..ROOT_COLUMNS].copy_from_slice(&x[..ROOT_COLUMNS]);
        for (&q, &d) in x[ROOT_COLUMNS..].iter().zip(&self.full_dof) {
            out[ROOT_COLUMNS + d] = q;
        }
        out
    }
}
