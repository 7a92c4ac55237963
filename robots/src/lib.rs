#![warn(missing_docs)]
//! # mmm-robots — robots for the Master Motor Map suite
//!
//! - [`urdf`]: tolerant URDF loading (urdf-rs behind a pre-pass that drops visuals, materials,
//!   `<gazebo>`, `<transmission>`, `<mujoco>`); revolute, continuous, prismatic, fixed and mimic
//!   joints; other joint types are an error naming the joint.
//! - [`simox`]: Simox robot XML (ARMAR-III) through `mmm::model::simox`, with velocity limits.
//! - [`mjcf`]: MuJoCo MJCF models (defaults and classes, every orientation form, frames, includes,
//!   hinge and slide joints, a free joint as the [`FloatingBase`], joint equalities as mimics,
//!   sites); `ball` joints are an error naming the joint.
//! - [`configuration`]: joint values by name (a floating base as `[x, y, z, qw, qx, qy, qz]`) →
//!   the base transform and `q` for FK.
//! - [`Robot`]: a kinematic tree (the `mmm` type, lengths in mm) with link names, joint and
//!   velocity limits; FK of every link in metres ([`Robot::link_poses`]).
//! - [`models`]: the shipped robots (G1, H1, Atlas v4, JVRC-1, ARMAR-III), embedded in the binary,
//!   each with its licence notice and a [`profile::Profile`].
//! - [`retarget`]: MMM motion → robot joint trajectory by maximising the MMM similarity (joint
//!   angles and TCP positions) within the joint limits, frame by frame, with `mmm::solve::BoundedLm`.
//! - [`links`]: a robot's links over a robot motion ([`LinkTrajectories`]: each link's world
//!   pose per frame after FK, missing samples held), for viewers and exports.
//! - [`smooth`]: an optional trajectory QP (clarabel) enforcing velocity limits and removing jitter.
//! - [`tracking`]: robot motions as the arrays RL motion-tracking trainers load (base, joints,
//!   every body's world pose and velocity by FK, resampled to a rate) and back.
//! - [`contact`]: foot contacts detected on the human's soles, the `--ground` modes, and the
//!   contact quality figures (foot skate, penetration, float; computed by [`report`]).
//! - [`robot_motion`]: the retargeted motion, its limit checks, and its MMM and CSV files;
//!   [`robot_of_motion`] finds the robot a robot motion names (the inverse of
//!   [`RobotSource::model_path`]).
//!
//! ```
//! use mmm_robots::{load_robot, MimicMode};
//! use mmm::ModelPose;
//!
//! let g1 = load_robot("g1", MimicMode::Enforce)?;
//! assert_eq!(g1.dof_count(), 29);
//! let mut ws = g1.tree().workspace();
//! let q = vec![0.0; g1.dof_count()];
//! let poses = g1.link_poses(&ModelPose::IDENTITY, &q, &mut ws);
//! let (_, hand) = poses.iter().find(|(name, _)| name == "left_wrist_yaw_link").expect("link");
//! assert!(hand.position_m.y > 0.1); // the left hand is on the robot's left (+y)
//! # Ok::<(), mmm_robots::LoadError>(())
//! ```

pub mod configuration;
pub mod contact;
mod file_error;
pub mod fuzz;
mod ground;
pub mod links;
mod mimic;
pub mod mjcf;
pub mod models;
mod motion_model;
pub mod profile;
pub mod report;
pub mod retarget;
mod robot;
pub mod robot_motion;
#[cfg(test)]
mod scratch;
pub mod simox;
pub mod smooth;
pub mod tracking;
pub mod urdf;

use std::path::Path;

pub use configuration::{ConfigError, Configuration, JointValue};
pub use file_error::FileError;
pub use links::LinkTrajectories;
pub use motion_model::{motion_model, MotionModelError};
pub use robot::{FloatingBase, LinkPose, Robot, RobotSource};
pub use urdf::{MimicMode, UrdfError};

/// Why a robot (or its profile) could not be loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LoadError {
    /// A URDF robot could not be loaded.
    #[error(transparent)]
    Urdf(#[from] UrdfError),
    /// A Simox robot could not be loaded.
    #[error(transparent)]
    Simox(#[from] simox::SimoxRobotError),
    /// A MuJoCo MJCF model could not be loaded.
    #[error(transparent)]
    Mjcf(#[from] mjcf::MjcfError),
    /// The retargeting profile could not be read or parsed.
    #[error(transparent)]
    Profile(#[from] profile::ProfileError),
    /// The profile does not fit the robot or the MMM model (names, signs).
    #[error(transparent)]
    Retarget(#[from] retarget::RetargetError),
    /// A file of a shipped model, or the URDF a robot motion names, could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file: a shipped model's path inside `robots/models/`, or a robot file a motion
        /// names.
        file: String,
        /// Why it could not be read.
        source: std::io::Error,
    },
    /// The robot given is no shipped name, and no existing file with a `.urdf` or `.xml` name;
    /// holds it as given.
    #[error("`{0}` is neither a shipped robot ({names}) nor a .urdf, Simox .xml or MuJoCo .xml file", names = shipped_names())]
    Unknown(String),
}

fn shipped_names() -> String {
    models::SHIPPED
        .iter()
        .map(|m| m.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// A robot by shipped name (`g1`), or from a `.urdf`, Simox `.xml` or MuJoCo MJCF file (any
/// file whose root element is `<mujoco>`).
pub fn load_robot(spec: &str, mimic: MimicMode) -> Result<Robot, LoadError> {
    if let Some(model) = models::shipped(spec) {
        return model.load(mimic);
    }
    let path = Path::new(spec);
    let ext = mmm::io::extension(path);
    if ext.as_deref() != Some("urdf") && mjcf::is_mjcf_file(path) {
        return Ok(mjcf::load_file(path, mimic)?);
    }
    match ext.as_deref() {
        Some("urdf") => Ok(urdf::load_file(path, mimic)?),
        Some("xml") => Ok(simox::load_file(path)?),
        _ if path.exists() => Ok(urdf::load_file(path, mimic)?),
        _ => Err(LoadError::Unknown(spec.to_owned())),
    }
}

/// The robot a robot motion names, with its URDF text (`None` for Simox robots, which have none).
#[derive(Debug, Clone)]
pub struct MotionRobot {
    /// The robot, loaded with mimic joints enforced.
    pub robot: Robot,
    /// The URDF document (for `/robot_description` in MCAP), `None` for a Simox or MJCF robot.
    pub urdf: Option<String>,
}

/// The robot of a robot motion: the inverse of [`RobotSource::model_path`], which `mmm retarget`
/// writes as the motion's `Model`. A shipped robot by the model's file name, else a `.urdf` or
/// `.xml` (Simox or MuJoCo MJCF) file found by [`mmm::model::find_model_file`] (as written, or beside the motion
/// in `base_dir`). `Ok(None)` for a human motion, a motion naming no model or no robot file, and
/// a Simox `.xml` that is no robot this crate reads (a plain Simox model, shown as a skeleton).
pub fn robot_of_motion(
    motion: &mmm::Motion,
    base_dir: Option<&Path>,
) -> Result<Option<MotionRobot>, LoadError> {
    if motion.kind() == mmm::MotionKind::Human {
        return Ok(None);
    }
    let Some(model) = &motion.model else {
        return Ok(None);
    };
    if let Some(shipped) = models::shipped_by_file_name(&model.path) {
        let robot = shipped.load(MimicMode::Enforce)?;
        let urdf = shipped.urdf_text().map(str::to_owned);
        return Ok(Some(MotionRobot { robot, urdf }));
    }
    let Some(found) = mmm::model::find_model_file(model, base_dir) else {
        return Ok(None);
    };
    let ext = mmm::io::extension(&found);
    let spec = found.to_string_lossy();
    match ext.as_deref() {
        Some("urdf") => {
            let robot = load_robot(&spec, MimicMode::Enforce)?;
            let urdf = std::fs::read_to_string(&found).map_err(|source| LoadError::Io {
                file: found.display().to_string(),
                source,
            })?;
            Ok(Some(MotionRobot {
                robot,
                urdf: Some(urdf),
            }))
        }
        Some("xml") => Ok(load_robot(&spec, MimicMode::Enforce)
            .ok()
            .map(|robot| MotionRobot { robot, urdf: None })),
        _ => Ok(None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What `mmm retarget` writes as the `Model` of a G1 motion names the shipped G1 again; a
    /// human motion names no robot.
    #[test]
    fn a_robot_motion_names_its_robot() {
        let g1 = load_robot("g1", MimicMode::Enforce).expect("g1");
        let mut motion = mmm::Motion {
            model: Some(mmm::ModelRef {
                path: g1.source().model_path(),
                ..mmm::ModelRef::default()
            }),
            ..mmm::Motion::default()
        };
        let found = robot_of_motion(&motion, None)
            .expect("loads")
            .expect("a robot");
        assert_eq!(found.robot.dof_count(), g1.dof_count());
        assert!(found.urdf.is_some_and(|u| u.contains("<robot")));
        motion.model = Some(mmm::ModelRef {
            path: "mmm.xml".into(),
            ..mmm::ModelRef::default()
        });
        assert!(robot_of_motion(&motion, None).expect("no error").is_none());
    }

    use crate::scratch::Scratch;

    /// Issue 19.3 and 19.5 through the path a robot motion's `<Model path>` takes: hostile robot
    /// files fail at once with an error naming them, never overflow the stack or read forever.
    #[test]
    fn hostile_robot_files_fail_fast() {
        let dir = Scratch::new("hostile");
        let deep = dir.0.join("deep.urdf");
        let n = 100_000;
        let text = format!(
            "<robot name='x'><link name='a'>{}{}</link></robot>",
            "<u>".repeat(n),
            "</u>".repeat(n)
        );
        std::fs::write(&deep, text).expect("write");
        let started = std::time::Instant::now();
        let err = load_robot(&deep.to_string_lossy(), MimicMode::Enforce).expect_err("deep");
        assert!(
            matches!(err, LoadError::Urdf(urdf::UrdfError::TooDeep { .. })),
            "{err}"
        );
        let zero = dir.0.join("zero.xml");
        std::fs::write(
            &zero,
            "<Robot RootNode='R'><RobotNode name='R'><ChildFromRobot><File>/dev/zero</File></ChildFromRobot></RobotNode></Robot>",
        )
        .expect("write");
        if Path::new("/dev/zero").exists() {
            let err = load_robot(&zero.to_string_lossy(), MimicMode::Enforce).expect_err("zero");
            assert!(err.to_string().contains("/dev/zero"), "{err}");
            let err = load_robot("/dev/zero", MimicMode::Enforce).expect_err("a device");
            assert!(err.to_string().contains("regular file"), "{err}");
        }
        // A hang guard, not a speed test: quadratic or worse takes minutes.
        assert!(started.elapsed().as_secs_f64() < 30.0);
    }
}
