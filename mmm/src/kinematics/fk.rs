//! Forward kinematics into a reusable workspace.

use nalgebra::{Matrix3, Point3, Rotation3, Vector3};

use super::program::{Motion, Step, StepKind, ValueSource};
use super::{KinematicTree, ModelPose, RigidTransform};

/// Results of one FK evaluation: the world transform of every node and the world position of
/// every attached point. Create it once per tree and reuse it: [`KinematicTree::forward`] does not
/// allocate.
#[derive(Debug, Clone, PartialEq)]
pub struct FkWorkspace {
    node_world: Vec<RigidTransform>,
    point_world_mm: Vec<Point3<f64>>,
    /// The revolute joints' angles (rad) and their sines and cosines. Computing all of them in one
    /// pass lets the CPU overlap them; inside the dependent FK chain each one would stall.
    angles: Vec<f64>,
    sin: Vec<f64>,
    cos: Vec<f64>,
}

impl FkWorkspace {
    /// A workspace sized for `tree`.
    pub fn new(tree: &KinematicTree) -> Self {
        FkWorkspace {
            node_world: vec![RigidTransform::identity(); tree.node_count()],
            point_world_mm: vec![Point3::origin(); tree.point_count()],
            angles: vec![0.0; tree.program.angles.len()],
            sin: vec![0.0; tree.program.angles.len()],
            cos: vec![1.0; tree.program.angles.len()],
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

    /// World position (mm) of the centre of joint `dof` (a DoF index of `tree`).
    pub fn joint_centre_mm(&self, tree: &KinematicTree, dof: usize) -> Point3<f64> {
        self.node_origin_mm(tree.dof_nodes()[dof])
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
        let angles = tree.program.angles.len();
        self.angles.resize(angles, 0.0);
        self.sin.resize(angles, 0.0);
        self.cos.resize(angles, 1.0);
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
        let program = &self.program;
        self.run(root, q, ws, program.angles.len(), 0..program.steps.len());
    }

    /// Forward kinematics of the attached points only (the virtual markers): evaluates just the
    /// nodes that carry points and their ancestors, which for the MMM reference model skips the 44
    /// finger joints and the eyes. Afterwards `ws` holds every point's world position; transforms
    /// of the skipped nodes are left as they were.
    ///
    /// # Panics
    /// When `q.len() != self.dof_count()`.
    pub fn forward_points(&self, root: &ModelPose, q: &[f64], ws: &mut FkWorkspace) {
        let program = &self.program;
        let steps = program.point_steps.iter().copied();
        self.run(&root.transform(), q, ws, program.point_angles, steps);
    }

    /// Evaluate `steps` (ascending node indices, closed under parents) whose angles are in the
    /// slots `0..angles`, then place the points.
    fn run(
        &self,
        root: &RigidTransform,
        q: &[f64],
        ws: &mut FkWorkspace,
        angles: usize,
        steps: impl Iterator<Item = usize>,
    ) {
        assert_eq!(
            q.len(),
            self.dof_count(),
            "joint vector length must equal the DoF count"
        );
        ws.fit(self);
        let program = &self.program;
        for (angle, source) in ws.angles[..angles]
            .iter_mut()
            .zip(&program.angles[..angles])
        {
            *angle = joint_value(*source, q);
        }
        super::trig::sin_cos_slice(
            &ws.angles[..angles],
            &mut ws.sin[..angles],
            &mut ws.cos[..angles],
        );
        let trig = Trig {
            sin: &ws.sin,
            cos: &ws.cos,
        };
        for i in steps {
            let step = &program.steps[i];
            // Parents come first, so the parent is in the already computed part.
            let (done, rest) = ws.node_world.split_at_mut(i);
            let parent = step.parent.map_or(root, |p| &done[p]);
            compose(parent, step, q, &trig, &mut rest[0]);
        }
        self.place_points(ws);
    }

    fn place_points(&self, ws: &mut FkWorkspace) {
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
            self.forward_points(root, &q_frames[frame * dofs..(frame + 1) * dofs], ws);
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

/// Sines and cosines of the program's angles, by slot.
struct Trig<'a> {
    sin: &'a [f64],
    cos: &'a [f64],
}

impl Trig<'_> {
    #[inline(always)]
    fn get(&self, slot: usize) -> (f64, f64) {
        (self.sin[slot], self.cos[slot])
    }
}

/// `out = parent · pre · joint`, writing straight into the workspace.
#[inline(always)]
fn compose(
    parent: &RigidTransform,
    step: &Step,
    q: &[f64],
    trig: &Trig<'_>,
    out: &mut RigidTransform,
) {
    let pr = parent.rotation.matrix();
    let pt = &parent.translation.vector;
    match &step.kind {
        StepKind::Translate(t) => set(out, *pr, pt + pr * t),
        StepKind::RotX(k) => set(out, rotated::<1, 2>(pr, trig.get(*k)), *pt),
        StepKind::RotY(k) => set(out, rotated::<2, 0>(pr, trig.get(*k)), *pt),
        StepKind::RotZ(k) => set(out, rotated::<0, 1>(pr, trig.get(*k)), *pt),
        StepKind::TranslateRotX(t, k) => set(out, rotated::<1, 2>(pr, trig.get(*k)), pt + pr * t),
        StepKind::TranslateRotY(t, k) => set(out, rotated::<2, 0>(pr, trig.get(*k)), pt + pr * t),
        StepKind::TranslateRotZ(t, k) => set(out, rotated::<0, 1>(pr, trig.get(*k)), pt + pr * t),
        StepKind::General(g) => {
            let r = pr * g.pre_rotation;
            let t = pt + pr * g.pre_translation_mm;
            match g.motion {
                Motion::None => set(out, r, t),
                Motion::RotX(k) => set(out, rotated::<1, 2>(&r, trig.get(k)), t),
                Motion::RotY(k) => set(out, rotated::<2, 0>(&r, trig.get(k)), t),
                Motion::RotZ(k) => set(out, rotated::<0, 1>(&r, trig.get(k)), t),
                Motion::Rot(axis, k) => set(out, r * axis_rotation(&axis, trig.get(k)), t),
                Motion::Slide(axis) => set(out, r, t + r * (axis * joint_value(step.value, q))),
            }
        }
    }
}

/// Rodrigues: the rotation by θ about the unit `axis`, from sin θ and cos θ.
fn axis_rotation(axis: &Vector3<f64>, (s, c): (f64, f64)) -> Matrix3<f64> {
    let k = axis.cross_matrix();
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

#[inline(always)]
fn set(out: &mut RigidTransform, r: Matrix3<f64>, t: Vector3<f64>) {
    out.rotation = Rotation3::from_matrix_unchecked(r);
    out.translation.vector = t;
}

/// `R · Rot(k, θ)` (given sin θ and cos θ) for a coordinate axis k, where (A, B) are the other
/// two axes in cyclic order (x: (y, z), y: (z, x), z: (x, y)): only columns A and B change.
/// Constant indices let the compiler drop bounds checks.
#[inline(always)]
fn rotated<const A: usize, const B: usize>(r: &Matrix3<f64>, (s, c): (f64, f64)) -> Matrix3<f64> {
    let mut out = *r;
    let (ca, cb) = (r.data.0[A], r.data.0[B]);
    for k in 0..3 {
        out.data.0[A][k] = ca[k] * c + cb[k] * s;
        out.data.0[B][k] = cb[k] * c - ca[k] * s;
    }
    out
}
