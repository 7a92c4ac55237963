//! The files RL motion-tracking trainers load, for `mmm retarget` and `mmm convert`: a robot
//! motion to the BeyondMimic / mjlab `.npz` (`mmm_converters::npz`, body poses by
//! `mmm_robots::tracking`) or to the Unitree LAFAN1 CSV (`mmm_converters::unitree_csv`), and
//! both back to an MMM robot motion.

use std::io::Cursor;
use std::path::Path;

use anyhow::{bail, Context};
use mmm::{Motion, MotionFile, Warning, WarningKind};
use mmm_converters::npz::{self, MotionNpz};
use mmm_converters::unitree_csv::{self, UnitreeCsv};
use mmm_robots::tracking::{self, RobotFrames, TrackingMotion};
use mmm_robots::Robot;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

use crate::output::write_atomically;

/// The rate of a Unitree CSV when none is given: the dataset's and the loaders' default.
pub const UNITREE_FPS: f64 = 30.0;

/// Which trainer file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackingFormat {
    /// The BeyondMimic / mjlab motion `.npz`.
    Npz,
    /// The Unitree LAFAN1 retargeting CSV.
    UnitreeCsv,
}

/// A `--fps` value: frames per second, finite, above 0 and at most 10,000.
pub fn fps(text: &str) -> Result<f64, String> {
    super::positive_number(text, 10_000.0, "is no frame rate: give frames per second")
}

/// Write the robot motion `motion` of `robot` to `path` as `format`, at `fps` (default: the
/// motion's rate for npz, 30 for the Unitree CSV); returns the warnings.
pub fn write(
    path: &Path,
    format: TrackingFormat,
    robot: &Robot,
    motion: &Motion,
    fps: Option<f64>,
) -> anyhow::Result<Vec<Warning>> {
    if let Some(events) = motion.events().filter(|e| !e.events.is_empty()) {
        let n = events.events.len();
        crate::log::note(format!(
            "{n} events not written: {} files hold no events",
            match format {
                TrackingFormat::Npz => "npz",
                TrackingFormat::UnitreeCsv => "Unitree CSV",
            }
        ));
    }
    match format {
        TrackingFormat::Npz => {
            let (arrays, warnings) = TrackingMotion::of_motion(robot, motion, fps)?;
            let file = arrays.to_npz();
            write_atomically(path, |w| Ok(npz::write(&file, w)?))?;
            Ok(warnings)
        }
        TrackingFormat::UnitreeCsv => {
            let (frames, warnings) = RobotFrames::of_motion(robot, motion);
            if frames.frames() == 0 {
                bail!("motion '{}' has no frames", motion.name);
            }
            let csv = unitree_of(robot, &frames.resample(fps.unwrap_or(UNITREE_FPS)));
            write_atomically(path, |w| Ok(unitree_csv::write(&csv, w)?))?;
            Ok(warnings)
        }
    }
}

/// Base and joints (m for prismatic joints) as Unitree CSV rows; the base quaternions on one
/// hemisphere (the loaders slerp between rows).
fn unitree_of(robot: &Robot, frames: &RobotFrames) -> UnitreeCsv {
    let prismatic = robot.prismatic_dofs();
    let dofs = prismatic.len();
    let mut base_quats: Vec<UnitQuaternion<f64>> = frames.base.iter().map(|b| b.rotation).collect();
    tracking::keep_hemisphere(&mut base_quats, 1);
    UnitreeCsv {
        joints: dofs,
        root_pos_m: frames
            .base
            .iter()
            .map(|b| b.translation.vector.into())
            .collect(),
        root_quat_xyzw: base_quats.iter().map(|q| [q.i, q.j, q.k, q.w]).collect(),
        joint_pos: frames
            .q
            .iter()
            .enumerate()
            .map(|(i, v)| if prismatic[i % dofs] { v / 1000.0 } else { *v })
            .collect(),
    }
}

/// Read `path` (`format`) as a robot motion of `robot`: an MMM file with one robot motion.
/// `fps` is the Unitree CSV's rate (30 with a `Guessed` warning when not given); an npz has its
/// own.
pub fn read(
    path: &Path,
    format: TrackingFormat,
    robot: &Robot,
    fps: Option<f64>,
) -> anyhow::Result<(MotionFile, Vec<Warning>)> {
    let bytes = mmm::file::read_regular(path, npz::MAX_MEMBER_BYTES)
        .with_context(|| format!("reading {}", path.display()))?;
    let mut warnings = Vec::new();
    let mut npz_bodies = None;
    let (fps, base, joint_pos) = match format {
        TrackingFormat::Npz => {
            if fps.is_some() {
                bail!(
                    "{}: an npz holds its own rate; --fps is for its output",
                    path.display()
                );
            }
            let file = npz::read(Cursor::new(bytes)).map_err(|e| e.in_file(path))?;
            crate::log::note(
                "joint and body velocities and the other bodies' poses are not kept: the MMM \
                 motion holds the base and the joints (FK gives the bodies again)",
            );
            let frames = npz_frames(path, &file, robot, &mut warnings)?;
            npz_bodies = Some(file);
            frames
        }
        TrackingFormat::UnitreeCsv => {
            let text = String::from_utf8_lossy(&bytes);
            let csv = unitree_csv::parse(&text).map_err(|e| e.in_file(path))?;
            if csv.joints != robot.dof_count() {
                bail!(
                    "{}: {} joint columns, robot {} has {} joints",
                    path.display(),
                    csv.joints,
                    robot.name(),
                    robot.dof_count()
                );
            }
            let fps = fps.unwrap_or_else(|| {
                warnings.push(Warning::new(
                    WarningKind::Guessed,
                    format!(
                        "{}: a Unitree CSV gives no rate; assuming {UNITREE_FPS} fps (--fps)",
                        path.display()
                    ),
                ));
                UNITREE_FPS
            });
            let base = csv
                .root_pos_m
                .iter()
                .zip(&csv.root_quat_xyzw)
                .enumerate()
                .map(|(f, (p, [x, y, z, w]))| {
                    pose(p, [*w, *x, *y, *z])
                        .with_context(|| format!("{}: line {}", path.display(), f + 1))
                })
                .collect::<anyhow::Result<_>>()?;
            (fps, base, csv.joint_pos)
        }
    };
    let file = tracking::robot_motion_file(robot, fps, &base, &joint_pos)?;
    if let Some(npz) = &npz_bodies {
        warnings.extend(check_bodies(path, npz, robot, &file.motions[0])?);
    }
    Ok((file, warnings))
}

/// How far (m) an npz body may be from where our FK puts it: float32 holds a few metres to
/// about 1e-7 m, so anything beyond this is another robot or model, not rounding.
const BODY_TOLERANCE_M: f64 = 1e-3;

/// The npz's body poses against our FK of its base and joints: a `Contradicted` warning when a
/// body of the robot is off by more than [`BODY_TOLERANCE_M`] (the npz was made for another
/// robot, or another version of its model, than `--robot`) or when the npz has none of them.
fn check_bodies(
    path: &Path,
    npz: &MotionNpz,
    robot: &Robot,
    motion: &Motion,
) -> anyhow::Result<Option<Warning>> {
    let (ours, _) = TrackingMotion::of_motion(robot, motion, Some(npz.fps))?;
    let mut worst: Option<(f64, &str, usize)> = None;
    let mut compared = 0;
    for (b, name) in ours.bodies.iter().enumerate() {
        let Some(column) = npz.body_names.iter().position(|n| n == name) else {
            continue;
        };
        compared += 1;
        for f in 0..npz.frames.min(ours.frames()) {
            let at = (f * npz.bodies + column) * 3;
            let theirs =
                Vector3::from_iterator(npz.body_pos_w[at..at + 3].iter().map(|&v| f64::from(v)));
            let off = (ours.body_pos_m[f * ours.bodies.len() + b] - theirs).norm();
            if worst.is_none_or(|(w, _, _)| off > w) {
                worst = Some((off, name, f));
            }
        }
    }
    let message = match worst {
        _ if compared == 0 && !npz.body_names.is_empty() => format!(
            "{}: none of its bodies is a body of robot {}: made for another robot?",
            path.display(),
            robot.name()
        ),
        Some((off, name, f)) if off > BODY_TOLERANCE_M => format!(
            "{}: body '{name}' at frame {f} is {:.1} mm from where robot {}'s FK puts it \
             (joint_pos and the base): made for another robot or model?",
            path.display(),
            off * 1000.0,
            robot.name()
        ),
        _ => return Ok(None),
    };
    Ok(Some(Warning::new(WarningKind::Contradicted, message)))
}

/// An npz's rate, base (its root body) and joints in the robot's DoF order.
fn npz_frames(
    path: &Path,
    file: &MotionNpz,
    robot: &Robot,
    warnings: &mut Vec<Warning>,
) -> anyhow::Result<(f64, Vec<Isometry3<f64>>, Vec<f64>)> {
    let columns = joint_columns(path, file, robot, warnings)?;
    let root_name = robot.body_links().first().map(|(n, _)| n.as_str());
    let root = file
        .body_names
        .iter()
        .position(|n| Some(n.as_str()) == root_name)
        .unwrap_or(0);
    if file.bodies == 0 {
        bail!("{}: no bodies, so no base pose", path.display());
    }
    let base = (0..file.frames)
        .map(|f| {
            let at = f * file.bodies + root;
            let p = &file.body_pos_w[at * 3..at * 3 + 3];
            let q = &file.body_quat_w[at * 4..at * 4 + 4];
            pose(
                &[p[0], p[1], p[2]].map(f64::from),
                [q[0], q[1], q[2], q[3]].map(f64::from),
            )
            .with_context(|| format!("{}: frame {f} of body_quat_w", path.display()))
        })
        .collect::<anyhow::Result<_>>()?;
    let joint_pos = (0..file.frames)
        .flat_map(|f| columns.iter().map(move |&c| (f, c)))
        .map(|(f, c)| f64::from(file.joint_pos[f * file.joints + c]))
        .collect();
    Ok((file.fps, base, joint_pos))
}

/// For each DoF of the robot, its column in the npz: by name, or in order when the file names
/// no joints (a `Guessed` warning).
fn joint_columns(
    path: &Path,
    file: &MotionNpz,
    robot: &Robot,
    warnings: &mut Vec<Warning>,
) -> anyhow::Result<Vec<usize>> {
    if file.joint_names.is_empty() {
        if file.joints != robot.dof_count() {
            bail!(
                "{}: {} joints and no joint_names; robot {} has {} joints",
                path.display(),
                file.joints,
                robot.name(),
                robot.dof_count()
            );
        }
        warnings.push(Warning::new(
            WarningKind::Guessed,
            format!(
                "{}: no joint_names; assuming robot {}'s joint order",
                path.display(),
                robot.name()
            ),
        ));
        return Ok((0..file.joints).collect());
    }
    let column = |j: &str| file.joint_names.iter().position(|n| n == j);
    let missing: Vec<&str> = robot
        .joint_names()
        .filter(|j| column(j).is_none())
        .collect();
    if !missing.is_empty() {
        bail!(
            "{}: joints of robot {} missing: {}",
            path.display(),
            robot.name(),
            missing.join(", ")
        );
    }
    let extra: Vec<&str> = file
        .joint_names
        .iter()
        .map(String::as_str)
        .filter(|n| !robot.joint_names().any(|j| j == *n))
        .collect();
    if !extra.is_empty() {
        warnings.push(Warning::new(
            WarningKind::DataDropped,
            format!(
                "{}: joints not in robot {}, left out: {}",
                path.display(),
                robot.name(),
                extra.join(", ")
            ),
        ));
    }
    Ok(robot.joint_names().filter_map(column).collect())
}

/// A base pose from a position (m) and a quaternion w x y z (normalised here: files hold float32);
/// a quaternion of norm near 0 or a value that is not finite is an error.
fn pose(p: &[f64; 3], [w, x, y, z]: [f64; 4]) -> anyhow::Result<Isometry3<f64>> {
    let q = Quaternion::new(w, x, y, z);
    if !(q.norm() > 1e-6 && q.coords.iter().chain(p).all(|v| v.is_finite())) {
        bail!("the base pose ({p:?}, quaternion {w} {x} {y} {z}) is no pose");
    }
    Ok(Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_quaternion(q),
    ))
}
