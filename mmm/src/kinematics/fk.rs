//! Forward kinematics into a reusable workspace.

use nalgebra::{Matrix3, Point3, Rotation3, Unit};

use super::tree::{Motion, Step, ValueSource};
use super::{KinematicTree, ModelPose, RigidTransform};

/// Results of one FK evaluation: the world transform of every node and the world position of
/// every attached point. Create it once per tree and reuse it: [`KinematicTree::forward`] does not
/// allocate.
#[derive(Debug, Clone, PartialEq)]
pub struct FkWorkspace {
    node_world: Vec<RigidTransform>,
    point_world_mm: Vec<Point3<f64>>,
}

impl FkWorkspace {
    /// A workspace sized for `tree`.
    pub fn new(tree: &KinematicTree) -> Self {
        FkWorkspace {
            node_world: vec![RigidTransform::identity(); tree.node_count()],
            point_world_mm: vec![Point3::origin(); tree.point_count()],
        }
    }

    /// World transform of node `index` (translation in mm): the joint frame after its motion.
    pub fn node_world(&self, index: usize) -> &RigidTransform {
        &self.node_world[index]
    }

    /// World transforms of all nodes, in node order.
    pub fn nodes_world(&self) -> &[RigidTransform] {
        &self.node_world
    }

    /// World position (mm) of node `index`'s origin: the joint centre for a joint node.
    pub fn node_origin_mm(&self, index: usize) -> Point3<f64> {
        Point3::from(self.node_world[index].translation.vector)
    }

    /// World position (mm) of attached point `index`.
    pub fn point_world_mm(&self, index: usize) -> Point3<f64> {
        self.point_world_mm[index]
    }

    /// World positions (mm) of all attached points, in point order.
    pub fn points_world_mm(&self) -> &[Point3<f64>] {
        &self.point_world_mm
    }

    fn fit(&mut self, tree: &KinematicTree) {
        // Only reallocates when the workspace was made for a different tree.
        self.node_world
            .resize(tree.node_count(), RigidTransform::identity());
        self.point_world_mm
            .resize(tree.point_count(), Point3::origin());
    }
}

impl KinematicTree {
    /// A workspace for this tree (same as [`FkWorkspace::new`]).
    pub fn workspace(&self) -> FkWorkspace {
        FkWorkspace::new(self)
    }

    /// Forward kinematics at root pose `root` and joint values `q` (DoF order, rad or mm).
    ///
    /// # Panics
    /// When `q.len() != self.dof_count()`.
    pub fn forward(&self, root: &ModelPose, q: &[f64], ws: &mut FkWorkspace) {
        self.forward_from(&root.transform(), q, ws);
    }

    /// Like [`KinematicTree::forward`], with the root's parent frame given as a rigid transform.
    ///
    /// # Panics
    /// When `q.len() != self.dof_count()`.
    pub fn forward_from(&self, root: &RigidTransform, q: &[f64], ws: &mut FkWorkspace) {
        assert_eq!(
            q.len(),
            self.dof_count(),
            "joint vector length must equal the DoF count"
        );
        ws.fit(self);
        for (i, step) in self.steps.iter().enumerate() {
            let value = joint_value(step.value, q);
            // Parents come first, so the parent is in the already computed part.
            let (done, rest) = ws.node_world.split_at_mut(i);
            let parent = step.parent.map_or(root, |p| &done[p]);
            compose(parent, step, value, &mut rest[0]);
        }
        for (out, point) in ws.point_world_mm.iter_mut().zip(self.points()) {
            let node = &ws.node_world[point.node];
            *out = Point3::from(node.translation.vector + node.rotation.matrix() * point.offset_mm);
        }
    }

    /// FK over a motion: `q_frames` holds `frames × dof_count` values (row per frame), `roots` one
    /// pose per frame; writes `frames × point_count` positions (mm) to `points_out_mm`.
    ///
    /// # Panics
    /// When the slice lengths do not match `roots.len()` frames.
    pub fn forward_batch(
        &self,
        roots: &[ModelPose],
        q_frames: &[f64],
        ws: &mut FkWorkspace,
        points_out_mm: &mut [[f64; 3]],
    ) {
        let (dofs, points) = (self.dof_count(), self.point_count());
        assert_eq!(
            q_frames.len(),
            roots.len() * dofs,
            "q_frames must hold frames × dof_count values"
        );
        assert_eq!(
            points_out_mm.len(),
            roots.len() * points,
            "output must hold frames × point_count"
        );
        for (frame, root) in roots.iter().enumerate() {
            self.forward(root, &q_frames[frame * dofs..(frame + 1) * dofs], ws);
            let out = &mut points_out_mm[frame * points..(frame + 1) * points];
            for (o, p) in out.iter_mut().zip(ws.points_world_mm()) {
                *o = [p.x, p.y, p.z];
            }
        }
    }
}

fn joint_value(source: ValueSource, q: &[f64]) -> f64 {
    match source {
        ValueSource::None => 0.0,
        ValueSource::Dof(d) => q[d],
        ValueSource::Mimic {
            dof,
            multiplier,
            offset,
        } => multiplier * q[dof] + offset,
    }
}

/// `out = parent · pre · joint(value)`, with cheap paths for translation-only pre-transforms and
/// coordinate-axis joints (every joint of the MMM model). Writes straight into the workspace.
#[inline(always)]
fn compose(parent: &RigidTransform, step: &Step, value: f64, out: &mut RigidTransform) {
    let parent_r = parent.rotation.matrix();
    let mut t = parent.translation.vector;
    if let Some(pre_t) = &step.pre_translation_mm {
        t += parent_r * pre_t;
    }
    let mut r = match &step.pre_rotation {
        Some(pre_r) => parent_r * pre_r,
        None => *parent_r,
    };
    match step.motion {
        Motion::None => {}
        Motion::RotX => rotate_columns::<1, 2>(&mut r, value),
        Motion::RotY => rotate_columns::<2, 0>(&mut r, value),
        Motion::RotZ => rotate_columns::<0, 1>(&mut r, value),
        Motion::Rot(axis) => {
            r *= Rotation3::from_axis_angle(&Unit::new_unchecked(axis), value).matrix();
        }
        Motion::Slide(axis) => t += r * (axis * value),
    }
    out.translation.vector = t;
    out.rotation = Rotation3::from_matrix_unchecked(r);
}

/// `R ← R · Rot(k, θ)` for a coordinate axis k, where (A, B) are the other two axes in cyclic order
/// (x: (y, z), y: (z, x), z: (x, y)): only columns A and B change. Constant indices let the
/// compiler drop bounds checks.
#[inline(always)]
fn rotate_columns<const A: usize, const B: usize>(r: &mut Matrix3<f64>, theta: f64) {
    let (s, c) = super::trig::sin_cos(theta);
    let columns = &mut r.data.0;
    let (ca, cb) = (columns[A], columns[B]);
    for k in 0..3 {
        columns[A][k] = ca[k] * c + cb[k] * s;
        columns[B][k] = cb[k] * c - ca[k] * s;
    }
}
