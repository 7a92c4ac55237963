//! Analytic position Jacobians with respect to the root pose and the joints.
//!
//! Column layout (`6 + dof_count` columns): root x, y, z (mm/mm), root roll, pitch, yaw (mm/rad,
//! the derivative of the `Rz·Ry·Rx` parametrisation), then one column per DoF (mm/rad or mm/mm).

use nalgebra::{DMatrixViewMut, Point3, Vector3};

use super::{FkWorkspace, KinematicTree, ModelPose};

/// Number of root-pose columns before the joint columns.
pub const ROOT_COLUMNS: usize = 6;

impl KinematicTree {
    /// Writes the Jacobian of the world positions of `points` (indices into
    /// [`KinematicTree::points`]) into `jacobian`: rows `3k..3k+3` for `points[k]`, columns as in the
    /// module docs. `ws` must hold [`KinematicTree::forward`] at the same `root` and joint values.
    ///
    /// # Panics
    /// When `jacobian` is not `3·points.len() × (6 + dof_count)` or an index is out of range.
    pub fn points_jacobian<'a>(
        &self,
        root: &ModelPose,
        ws: &FkWorkspace,
        points: &[usize],
        jacobian: impl Into<DMatrixViewMut<'a, f64>>,
    ) {
        let mut jac = jacobian.into();
        assert_eq!(
            jac.shape(),
            (3 * points.len(), ROOT_COLUMNS + self.dof_count()),
            "Jacobian shape"
        );
        // One contiguous pass: zeroing 3-row blocks of a column-major matrix would stride.
        jac.fill(0.0);
        for (k, &p) in points.iter().enumerate() {
            let point = self.point(p);
            let mut rows = jac.rows_mut(3 * k, 3);
            self.fill_position_jacobian(root, ws, point.node, ws.point_world_mm(p), &mut rows);
        }
    }

    /// Writes the 3 × (6 + dof_count) Jacobian of the world position of a point fixed in node
    /// `node` at `offset_mm` (node frame), e.g. a joint centre (zero offset) or a TCP.
    ///
    /// # Panics
    /// When `jacobian` has the wrong shape or `node` is out of range.
    pub fn node_point_jacobian<'a>(
        &self,
        root: &ModelPose,
        ws: &FkWorkspace,
        node: usize,
        offset_mm: &Vector3<f64>,
        jacobian: impl Into<DMatrixViewMut<'a, f64>>,
    ) {
        let mut jac = jacobian.into();
        assert_eq!(
            jac.shape(),
            (3, ROOT_COLUMNS + self.dof_count()),
            "Jacobian shape"
        );
        let tf = ws.node_world(node);
        let p = Point3::from(tf.translation.vector + tf.rotation.matrix() * offset_mm);
        jac.fill(0.0);
        self.fill_position_jacobian(root, ws, node, p, &mut jac);
    }

    /// Writes one point's 3 rows, which must be zero on entry (joint columns accumulate).
    fn fill_position_jacobian(
        &self,
        root: &ModelPose,
        ws: &FkWorkspace,
        node: usize,
        p: Point3<f64>,
        rows: &mut DMatrixViewMut<'_, f64>,
    ) {
        let root_t = Vector3::from(root.root_position_mm);
        for axis in 0..3 {
            rows[(axis, axis)] = 1.0;
        }
        for (k, w) in root.rpy_derivative_axes().iter().enumerate() {
            rows.set_column(3 + k, &w.cross(&(p.coords - root_t)));
        }
        let mut current = Some(node);
        while let Some(i) = current {
            self.add_joint_column(ws, i, &p, rows);
            current = self.node(i).parent;
        }
    }

    /// Adds node `i`'s joint contribution to the point `p` into its DoF column.
    fn add_joint_column(
        &self,
        ws: &FkWorkspace,
        i: usize,
        p: &Point3<f64>,
        rows: &mut DMatrixViewMut<'_, f64>,
    ) {
        let node = self.node(i);
        let (dof, factor) = match (self.node_dof(i), node.mimic) {
            (Some(d), _) => (d, 1.0),
            (None, Some(m)) => match self.node_dof(m.source) {
                Some(d) => (d, m.multiplier),
                None => return,
            },
            (None, None) => return,
        };
        let Some(axis) = self.node(i).joint.axis() else {
            return;
        };
        let tf = ws.node_world(i);
        // The joint axis is invariant under its own rotation, so the node's world rotation maps it.
        let world_axis = tf.rotation.matrix() * axis.into_inner();
        let column = if matches!(self.node(i).joint, super::JointKind::Prismatic { .. }) {
            world_axis
        } else {
            world_axis.cross(&(p.coords - tf.translation.vector))
        };
        let mut col = rows.column_mut(ROOT_COLUMNS + dof);
        col += column * factor;
    }
}
