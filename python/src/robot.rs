//! `mmm.Robot` (forward kinematics, one configuration or a batch) and `mmm.retarget`.

use std::path::PathBuf;
use std::sync::Arc;

use mmm::kinematics::RigidTransform;
use mmm_robots::profile::Profile;
use mmm_robots::report::RetargetReport;
use mmm_robots::retarget::{retarget_motion, RobotMotion as Retargeted};
use mmm_robots::tracking::TrackingMotion;
use mmm_robots::{load_robot, MimicMode};
use nalgebra::Vector3;
use numpy::ndarray::Array3;
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArray4, PyArrayLike1, PyArrayLike2,
    PyArrayMethods, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays;
use crate::errors::{raise_message, warn_all, Kind, OrRaise};
use crate::json;
use crate::motion::{Motion, MotionFile};

/// A robot: a shipped one by name (`g1`, `h1`, `armar3`, … as `mmm robots` lists), or a URDF,
/// MuJoCo MJCF or Simox XML file. Joint values are rad (mm for prismatic joints, as MMM robot
/// motions store them); link positions are m.
#[pyclass(module = "mmm", frozen)]
pub struct Robot {
    pub inner: Arc<mmm_robots::Robot>,
    /// The name or path it was loaded by (its shipped profile is looked up by it).
    pub spec: String,
}

#[pymethods]
impl Robot {
    #[new]
    fn py_new(py: Python<'_>, name_or_path: String) -> PyResult<Robot> {
        let robot = py
            .detach(|| load_robot(&name_or_path, MimicMode::Enforce))
            .or_raise(Kind::Robot)?;
        Ok(Robot {
            inner: Arc::new(robot),
            spec: name_or_path,
        })
    }

    /// The robot's name (URDF `<robot name>`, Simox `Type`).
    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_owned()
    }

    /// Degrees of freedom (movable joints that are not mimics).
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof_count()
    }

    /// The joint names in DoF order: the columns of `q` and `Q`.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joint_names().map(str::to_owned).collect()
    }

    /// The link names in file order: the keys of `fk` and the second axis of `fk_batch`.
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.inner.links().iter().map(|(n, _)| n.clone()).collect()
    }

    /// (dof, 2): lower and upper joint limits in DoF order, rad (mm for prismatic joints); ±inf
    /// where the file gives none.
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let tree = self.inner.tree();
        let pairs: Vec<f64> = tree
            .lower_limits()
            .iter()
            .zip(tree.upper_limits())
            .flat_map(|(&lo, &hi)| [lo, hi])
            .collect();
        arrays::matrix(py, pairs, 2)
    }

    /// (dof,): velocity limits, rad/s (mm/s for prismatic joints); inf where not given.
    #[getter]
    fn velocity_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::vector(py, self.inner.velocity_limits().to_vec())
    }

    /// Forward kinematics of one configuration `q` (dof,) rad with the base at the world origin:
    /// `{link: (position (3,) m, rotation (3, 3))}` in the world frame (z up).
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike1<'_, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let q = q.as_array().to_vec();
        self.check_dof(q.len())?;
        let mut ws = self.inner.tree().workspace();
        let poses = self
            .inner
            .link_poses_from(&RigidTransform::identity(), &q, &mut ws);
        let out = PyDict::new(py);
        for (name, pose) in poses {
            let p = arrays::vector(py, pose.position_m.iter().copied().collect());
            let r: Vec<f64> = (0..3)
                .flat_map(|i| (0..3).map(move |j| (i, j)))
                .map(|(i, j)| pose.rotation[(i, j)])
                .collect();
            out.set_item(name, (p, arrays::matrix(py, r, 3)))?;
        }
        Ok(out)
    }

    /// Forward kinematics of every row of `Q` (T, dof) rad, base at the world origin: (T, L, 4, 4)
    /// homogeneous link poses in the world frame, translation in m, links as `link_names` or, with
    /// `links`, those links in that order (the end effectors only, say: less to write). `out`: a
    /// C-contiguous float64 (T, L, 4, 4) array to fill and return instead of a new one (reusing it
    /// saves the allocation in loops). Frames are split over the cores.
    #[pyo3(signature = (q, links=None, out=None))]
    fn fk_batch<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike2<'_, f64, AllowTypeChange>,
        links: Option<Vec<String>>,
        out: Option<Bound<'py, PyArray4<f64>>>,
    ) -> PyResult<Bound<'py, PyArray4<f64>>> {
        let q = q.as_array();
        let (frames, dof) = q.dim();
        self.check_dof(dof)?;
        let nodes = self.link_nodes(links.as_deref())?;
        // Read in place when C-contiguous (the usual case), else copied once.
        let rows: std::borrow::Cow<[f64]> = match q.as_slice() {
            Some(rows) => rows.into(),
            None => q.iter().copied().collect::<Vec<_>>().into(),
        };
        let shape = [frames, nodes.len(), 4, 4];
        let out = match out {
            Some(out) => out,
            // numpy's allocator: it asks for huge pages, which spares most page faults of the
            // 16 doubles per link and frame.
            None => PyArray4::<f64>::zeros(py, shape, false),
        };
        {
            let mut view = out.try_readwrite()?;
            let slice = view
                .as_slice_mut()
                .ok()
                .filter(|_| out.shape() == shape)
                .ok_or_else(|| {
                    let message =
                        format!("out: expected a C-contiguous float64 array of shape {shape:?}");
                    raise_message(Kind::Usage, message)
                })?;
            py.detach(|| link_matrices(&self.inner, &nodes, &rows, slice));
        }
        Ok(out)
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot({:?}, dof={})",
            self.inner.name(),
            self.inner.dof_count()
        )
    }
}

impl Robot {
    /// The tree nodes of `links` (every link when None), or an error naming the unknown one.
    fn link_nodes(&self, links: Option<&[String]>) -> PyResult<Vec<usize>> {
        let all = self.inner.links();
        let Some(names) = links else {
            return Ok(all.iter().map(|(_, node)| *node).collect());
        };
        names
            .iter()
            .map(|name| {
                let found = all.iter().find(|(link, _)| link == name);
                found.map(|(_, node)| *node).ok_or_else(|| {
                    let message = format!("robot {} has no link '{name}'", self.inner.name());
                    raise_message(Kind::Usage, message)
                })
            })
            .collect()
    }

    fn check_dof(&self, given: usize) -> PyResult<()> {
        let dof = self.inner.dof_count();
        if given == dof {
            return Ok(());
        }
        let message = format!("robot {} has {dof} DoF, not {given}", self.inner.name());
        Err(raise_message(Kind::Usage, message))
    }
}

/// Fills `out` (frames × nodes × 4 × 4, row-major) with the poses (m) of the tree `nodes` in the
/// configurations `rows` (frames × dof), the frames split over the available cores.
fn link_matrices(robot: &mmm_robots::Robot, nodes: &[usize], rows: &[f64], out: &mut [f64]) {
    let (dof, per_frame) = (robot.dof_count(), nodes.len() * 16);
    if per_frame == 0 {
        return; // no link asked for: nothing to write
    }
    let frames = out.len() / per_frame;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    // Blocks of frames handed out one at a time: a core that is late (another process, the
    // hypervisor) does fewer of them instead of holding up the whole call. Below a few hundred
    // frames a thread costs more than it saves.
    const BLOCK_FRAMES: usize = 256;
    let blocks = std::sync::Mutex::new(out.chunks_mut(BLOCK_FRAMES * per_frame).enumerate());
    let work = || loop {
        let next = blocks.lock().map(|mut blocks| blocks.next());
        let Ok(Some((k, block))) = next else {
            return;
        };
        let rows = &rows[k * BLOCK_FRAMES * dof..];
        link_matrices_serial(robot, nodes, rows, block);
    };
    std::thread::scope(|scope| {
        for _ in 1..threads.min(frames / BLOCK_FRAMES) {
            scope.spawn(work);
        }
        work();
    });
}

/// [`link_matrices`] on one thread: `out` holds the frames of the first configurations of `rows`.
fn link_matrices_serial(robot: &mmm_robots::Robot, nodes: &[usize], rows: &[f64], out: &mut [f64]) {
    let tree = robot.tree();
    let dof = robot.dof_count();
    let mut ws = tree.workspace();
    let base = RigidTransform::identity();
    for (f, frame) in out.chunks_exact_mut(nodes.len() * 16).enumerate() {
        tree.forward_from(&base, &rows[f * dof..(f + 1) * dof], &mut ws);
        for (&node, m) in nodes.iter().zip(frame.chunks_exact_mut(16)) {
            let tf = ws.node_world(node);
            let (r, t) = (tf.rotation.matrix(), tf.translation.vector / 1000.0);
            for i in 0..3 {
                m[4 * i..4 * i + 4].copy_from_slice(&[r[(i, 0)], r[(i, 1)], r[(i, 2)], t[i]]);
            }
            m[12..].copy_from_slice(&[0.0, 0.0, 0.0, 1.0]);
        }
    }
}

/// A human motion retargeted onto a robot: joint values per frame, the floating base, the TCP
/// errors. `to_motion_file()` gives the MMM robot motion `mmm retarget -o OUT.xml` writes.
#[pyclass(module = "mmm", frozen)]
pub struct RobotMotion {
    result: Retargeted,
    /// The robot with the profile's TCP points (the retargeter's).
    robot: mmm_robots::Robot,
    human: Arc<mmm::Motion>,
}

#[pymethods]
impl RobotMotion {
    /// The robot's joint names in DoF order, the columns of `joint_positions`.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.result.joints.clone()
    }

    /// (T,) s: the human motion's timesteps.
    #[getter]
    fn timesteps<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::vector(py, self.result.timesteps_s.clone())
    }

    /// (T, dof) rad (mm for prismatic joints).
    #[getter]
    fn joint_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        arrays::matrix(py, self.result.positions.clone(), self.result.joints.len())
    }

    /// (T, 3) mm, MMM world: the floating base position; None for a fixed base.
    #[getter]
    fn base_position<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        let base = self.result.base.as_ref()?;
        let xyz = base.iter().flat_map(|p| p.root_position_mm).collect();
        Some(arrays::matrix(py, xyz, 3))
    }

    /// (T, 3) rad: the floating base orientation as roll, pitch, yaw (R = Rz·Ry·Rx); None for a
    /// fixed base.
    #[getter]
    fn base_rotation<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        let base = self.result.base.as_ref()?;
        let rpy = base.iter().flat_map(|p| p.root_rotation_rpy_rad).collect();
        Some(arrays::matrix(py, rpy, 3))
    }

    /// The TCP pairs, the columns of `tcp_errors`.
    #[getter]
    fn tcp_names(&self) -> Vec<String> {
        self.result.tcp_names.clone()
    }

    /// (T, K) mm: the distance between each robot TCP and its scaled human target.
    #[getter]
    fn tcp_errors<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        arrays::matrix(
            py,
            self.result.tcp_error_mm.clone(),
            self.result.tcp_names.len(),
        )
    }

    /// The MMM robot motion (with the human motion's events, on its timesteps), as
    /// `mmm retarget -o OUT.xml` writes it.
    fn to_motion_file(&self, py: Python<'_>) -> PyResult<MotionFile> {
        let file = self.result.to_robot_motion_file(&self.robot, &self.human);
        MotionFile::from_file(py, file)
    }

    /// The arrays of the RL trainers' motion file (BeyondMimic / mjlab npz, `mmm retarget -o
    /// OUT.npz`) as float64, at `fps` (default: the motion's rate): `fps`, `joint_names`,
    /// `body_names`, `joint_pos` (T, J) rad (m for prismatic joints), `joint_vel` (T, J) rad/s,
    /// `body_pos_w` (T, B, 3) m, `body_quat_w` (T, B, 4) w x y z, `body_lin_vel_w` (T, B, 3) m/s,
    /// `body_ang_vel_w` (T, B, 3) rad/s; world frame, z up. `to_npz` writes them.
    #[pyo3(signature = (fps=None))]
    fn tracking<'py>(&self, py: Python<'py>, fps: Option<f64>) -> PyResult<Bound<'py, PyDict>> {
        let file = self.result.to_robot_motion_file(&self.robot, &self.human);
        let (t, warnings) = py
            .detach(|| TrackingMotion::of_motion(&self.robot, &file.motions[0], fps))
            .or_raise(Kind::Robot)?;
        warn_all(py, &warnings)?;
        let (frames, bodies) = (t.frames(), t.bodies.len());
        let xyz = |v: &[Vector3<f64>]| v.iter().flat_map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>();
        let quat: Vec<f64> = t
            .body_quat
            .iter()
            .flat_map(|q| [q.w, q.i, q.j, q.k])
            .collect();
        let out = PyDict::new(py);
        out.set_item("fps", t.fps)?;
        out.set_item("joint_names", &t.joints)?;
        out.set_item("body_names", &t.bodies)?;
        out.set_item(
            "joint_pos",
            arrays::matrix(py, t.joint_pos.clone(), t.joints.len()),
        )?;
        out.set_item(
            "joint_vel",
            arrays::matrix(py, t.joint_vel.clone(), t.joints.len()),
        )?;
        let per_frame = |values: Vec<f64>, width: usize| {
            let array = Array3::from_shape_vec((frames, bodies, width), values)
                .map_err(|e| raise_message(Kind::Usage, e.to_string()))?;
            Ok::<_, PyErr>(array.into_pyarray(py))
        };
        out.set_item("body_pos_w", per_frame(xyz(&t.body_pos_m), 3)?)?;
        out.set_item("body_quat_w", per_frame(quat, 4)?)?;
        out.set_item("body_lin_vel_w", per_frame(xyz(&t.body_lin_vel_m_s), 3)?)?;
        out.set_item("body_ang_vel_w", per_frame(xyz(&t.body_ang_vel_rad_s), 3)?)?;
        Ok(out)
    }

    /// Writes the RL trainers' motion file (BeyondMimic / mjlab `.npz`) of the arrays of
    /// `tracking(fps)`, byte for byte what `mmm retarget -o OUT.npz` writes (float32 arrays, `fps`
    /// float64, names as unicode arrays). Written beside its target and renamed into place: a
    /// failed write leaves no partial file.
    #[pyo3(signature = (path, fps=None))]
    fn to_npz(&self, py: Python<'_>, path: PathBuf, fps: Option<f64>) -> PyResult<()> {
        let file = self.result.to_robot_motion_file(&self.robot, &self.human);
        let (arrays, warnings) = py
            .detach(|| TrackingMotion::of_motion(&self.robot, &file.motions[0], fps))
            .or_raise(Kind::Robot)?;
        warn_all(py, &warnings)?;
        let npz = arrays.to_npz();
        py.detach(|| crate::motion::write_file(&path, |w| mmm_converters::npz::write(&npz, w)))
    }

    /// Writes the joint CSV of `mmm retarget -o OUT.csv` (time, base, joints) atomically.
    fn write_csv(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| {
            crate::motion::write_file(&path, |w| self.result.write_joint_csv(&self.robot, w))
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "RobotMotion({}: {} frames, {} joints)",
            self.robot.name(),
            self.result.frames(),
            self.result.joints.len()
        )
    }
}

/// Retargets a human motion onto `robot` as `mmm retarget` does: similarity + ground contact,
/// `smooth` runs the trajectory QP (velocity limits, less jitter); `profile` a TOML file (shipped
/// robots have one built in); `ground` `per-contact` (default), `lowest` or `keep`. Returns the
/// RobotMotion and the report dict of `mmm retarget --report`; warnings as `mmm.MmmWarning`s.
#[pyfunction]
#[pyo3(signature = (motion, robot, smooth=false, profile=None, ground="per-contact"))]
pub fn retarget(
    py: Python<'_>,
    motion: &Motion,
    robot: &Robot,
    smooth: bool,
    profile: Option<PathBuf>,
    ground: &str,
) -> PyResult<(RobotMotion, Py<PyAny>)> {
    let ground = ground
        .parse()
        .map_err(|e: String| raise_message(Kind::Usage, e))?;
    let profile = profile_for(robot, profile)?;
    let human = Arc::clone(&motion.inner);
    let source = PathBuf::from(&human.name);
    let retargeted = py
        .detach(|| retarget_motion(&robot.inner, &profile, &human, &source, ground, smooth))
        .or_raise(Kind::Robot)?;
    warn_all(py, &retargeted.warnings)?;
    let robot = retargeted.retargeter.robot().clone();
    let report = json::to_py(py, &RetargetReport::of(&robot, &retargeted.result))?;
    let motion = RobotMotion {
        result: retargeted.result,
        robot,
        human,
    };
    Ok((motion, report))
}

/// The profile file given, else the shipped robot's built-in one.
fn profile_for(robot: &Robot, path: Option<PathBuf>) -> PyResult<Profile> {
    if let Some(path) = path {
        return Profile::from_file(&path).or_raise(Kind::Robot);
    }
    match mmm_robots::models::shipped(&robot.spec) {
        Some(model) => model.load_profile().or_raise(Kind::Robot),
        None => Err(raise_message(
            Kind::Robot,
            format!(
                "robot file {} has no built-in profile: give profile=FILE.toml",
                robot.spec
            ),
        )),
    }
}
