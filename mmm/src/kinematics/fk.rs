//! Forward kinematics into a reusable workspace.

use nalgebra::{Matrix3, Point3, Rotation3, Translation3, Unit, Vector3};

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
        let base = Frame {
            r: *root.rotation.matrix(),
            t: root.translation.vector,
        };
        for (i, step) in self.steps.iter().enumerate() {
            let parent = match step.parent {
                Some(p) => Frame::of(&ws.node_world[p]),
                None => base,
            };
            let frame = parent.then_step(step, joint_value(step.value, q));
            ws.node_world[i] = frame.into_transform();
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

/// Rotation matrix + translation, the FK working representation.
#[derive(Clone, Copy)]
struct Frame {
    r: Matrix3<f64>,
    t: Vector3<f64>,
}

impl Frame {
    fn of(tf: &RigidTransform) -> Self {
        Frame {
            r: *tf.rotation.matrix(),
            t: tf.translation.vector,
        }
    }

    fn into_transform(self) -> RigidTransform {
        RigidTransform::from_parts(
            Translation3::from(self.t),
            Rotation3::from_matrix_unchecked(self.r),
        )
    }

    /// `self · pre · joint(value)`, with the cheap paths for translation-only pre-transforms and
    /// coordinate-axis joints (every joint of the MMM model).
    fn then_step(mut self, step: &Step, value: f64) -> Frame {
        self.t += self.r * step.pre_translation_mm;
        if let Some(pre) = &step.pre_rotation {
            self.r *= pre;
        }
        match step.motion {
            Motion::None => {}
            Motion::RotX => rotate_columns(&mut self.r, 1, 2, value),
            Motion::RotY => rotate_columns(&mut self.r, 2, 0, value),
            Motion::RotZ => rotate_columns(&mut self.r, 0, 1, value),
            Motion::Rot(axis) => {
                self.r *= Rotation3::from_axis_angle(&Unit::new_unchecked(axis), value).matrix();
            }
            Motion::Slide(axis) => self.t += self.r * (axis * value),
        }
        self
    }
}

/// `R ← R · Rot(k, θ)` for a coordinate axis k, where (a, b) are the other two axes in cyclic order
/// (x: (y, z), y: (z, x), z: (x, y)): only columns a and b change.
#[inline]
fn rotate_columns(r: &mut Matrix3<f64>, a: usize, b: usize, theta: f64) {
    let (s, c) = theta.sin_cos();
    let ca = r.column(a).into_owned();
    let cb = r.column(b).into_owned();
    r.set_column(a, &(ca * c + cb * s));
    r.set_column(b, &(cb * c - ca * s));
}
