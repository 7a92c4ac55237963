//! `mmm retarget MOTION.xml --robot NAME|FILE -o OUT.xml|OUT.csv|OUT.npz`: an MMM human motion
//! onto a robot.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};

use super::input;
use super::tracking::{self, TrackingFormat};
use crate::exit::{self, Outcome};
use crate::output::{check_distinct, write_atomically};
use mmm_robots::profile::Profile;
use mmm_robots::report::RetargetReport;
use mmm_robots::retarget::{Human, Retargeter, RobotMotion};
use mmm_robots::{load_robot, MimicMode};

#[derive(clap::Args)]
pub struct Args {
    /// The MMM motion file (legacy or 2.0).
    pub input: PathBuf,
    /// The robot motion: .xml (MMM 2.0), .csv (joint angles; --csv unitree: the Unitree LAFAN1
    /// layout) or .npz (the BeyondMimic / mjlab motion file of RL trainers).
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    #[command(flatten)]
    pub options: Options,
}

/// The options of a retargeting besides input and output, shared with `mmm batch retarget`.
#[derive(clap::Args, Clone)]
pub struct Options {
    /// A shipped robot (`mmm robots` lists them), a .urdf file or a Simox .xml file.
    #[arg(long)]
    pub robot: String,
    /// The robot profile (TOML); shipped robots have one built in.
    #[arg(long)]
    pub profile: Option<PathBuf>,
    /// Which motion of the file to retarget (default: the human motion).
    #[arg(long)]
    pub motion: Option<String>,
    /// Post-process with the trajectory QP: velocity limits from the robot file, less jitter.
    #[arg(long)]
    pub smooth: bool,
    /// A JSON report: limit violations, TCP errors, speed.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// A CSV of the TCP errors per frame (mm).
    #[arg(long)]
    pub tcp_errors: Option<PathBuf>,
    /// The layout of a .csv output: `joints` (time, base, joints, with a header) or `unitree`
    /// (the Unitree LAFAN1 retargeting dataset: no header, base position, quaternion x y z w,
    /// joints; at 30 fps unless --fps).
    #[arg(long, value_enum, default_value = "joints")]
    pub csv: RobotCsv,
    /// Frames per second of a .npz or --csv unitree output, resampled (linear; slerp for
    /// orientations). Default: the motion's rate (npz), 30 (Unitree CSV).
    #[arg(long, value_parser = super::tracking::fps)]
    pub fps: Option<f64>,
}

/// The CSV layouts of a robot motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum RobotCsv {
    /// `time`, the floating base (m, quaternion w x y z), the joints in DoF order.
    Joints,
    /// The Unitree LAFAN1 retargeting CSV that BeyondMimic's csv_to_npz reads.
    Unitree,
}

pub fn run(args: Args) -> exit::Result {
    Ok(retarget_file(&args)?.0)
}

/// Retarget `args.input` to `args.output`: the work of `mmm retarget`, callable per file; also
/// returns the frame count (for `mmm batch`).
pub fn retarget_file(args: &Args) -> anyhow::Result<(Outcome, usize)> {
    let (input, output, args) = (&args.input, &args.output, &args.options);
    check_distinct(input, output)?;
    trainer_format(output, args)?;
    let robot = load_robot(&args.robot, MimicMode::Enforce)?;
    let profile = profile_for(args)?;
    let file = input::read_motions(input)?;
    let motion = input::select(&file, args.motion.as_deref(), input)?;
    let mut warnings = Vec::new();
    let (human, height_given) = Human::for_motion(motion);
    if !height_given {
        warnings.push(mmm::Warning::new(
            mmm::WarningKind::Guessed,
            format!(
                "{}: motion `{}` gives no subject height; assuming {} m",
                input.display(),
                motion.name,
                human.height_m
            ),
        ));
    }
    // A profile written for another robot works when the joints and links it names exist (a
    // user's copy of a shipped URDF); otherwise the retargeter refuses it below.
    if let Err(mismatch) = profile.check_robot(&robot) {
        warnings.push(mmm::Warning::new(
            mmm::WarningKind::Contradicted,
            format!("{mismatch}: retargeting with it, its joints and links exist"),
        ));
    }
    let retargeter = Retargeter::new(&robot, &human, &profile)
        .with_context(|| format!("robot {} with its profile", robot.name()))?;
    let trajectory = motion.joint_trajectory();
    let result = retargeter.retarget(&trajectory, args.smooth)?;
    let robot = retargeter.robot();
    warnings.extend(write_output(output, &result, robot, motion, args)?);
    if let Some(path) = &args.tcp_errors {
        write_atomically(path, |w| Ok(result.write_tcp_csv(w)?))?;
    }
    if let Some(path) = &args.report {
        let report = RetargetReport::of(robot, &result);
        write_atomically(path, |w| {
            serde_json::to_writer_pretty(&mut *w, &report)?;
            Ok(writeln!(w)?)
        })?;
    }
    Ok((Outcome::Warnings(warnings), result.frames()))
}

fn profile_for(args: &Options) -> anyhow::Result<Profile> {
    if let Some(path) = &args.profile {
        return Ok(Profile::from_file(path)?);
    }
    match mmm_robots::models::shipped(&args.robot) {
        Some(model) => Ok(model.load_profile()?),
        None => bail!(
            "robot file {} has no built-in profile: give --profile FILE.toml",
            args.robot
        ),
    }
}

/// The robot motion as MMM (with the human motion's events, on the same timesteps), CSV or npz;
/// returns the warnings of the trainer files.
fn write_output(
    path: &Path,
    result: &RobotMotion,
    robot: &mmm_robots::Robot,
    human: &mmm::Motion,
    options: &Options,
) -> anyhow::Result<Vec<mmm::Warning>> {
    if let Some(format) = trainer_format(path, options)? {
        let file = result.to_robot_motion_file(robot, human);
        return tracking::write(path, format, robot, &file.motions[0], options.fps);
    }
    match output_extension(path)?.as_str() {
        "xml" => {
            let file = result.to_robot_motion_file(robot, human);
            write_atomically(path, |w| Ok(mmm::xml::write(&file, w, mmm::Format::V2)?))?;
        }
        _ => {
            if let Some(events) = human.events().filter(|e| !e.events.is_empty()) {
                let n = events.events.len();
                crate::log::note(format!("{n} events not written: CSV files hold no events"));
            }
            write_atomically(path, |w| Ok(result.write_joint_csv(robot, w)?))?;
        }
    }
    Ok(Vec::new())
}

/// The trainer file an output is (`.npz`, `.csv` with `--csv unitree`), `None` for MMM and the
/// joint CSV; `--fps` or `--csv unitree` with an output they do not apply to is a usage error.
fn trainer_format(path: &Path, options: &Options) -> anyhow::Result<Option<TrackingFormat>> {
    let format = match (output_extension(path)?.as_str(), options.csv) {
        ("npz", _) => Some(TrackingFormat::Npz),
        ("csv", RobotCsv::Unitree) => Some(TrackingFormat::UnitreeCsv),
        ("xml", RobotCsv::Unitree) => {
            return Err(crate::exit::usage(format!(
                "{}: --csv unitree needs a .csv output",
                path.display()
            )))
        }
        _ => None,
    };
    if format.is_none() && options.fps.is_some() {
        return Err(crate::exit::usage(
            "--fps is for .npz and --csv unitree outputs (MMM and joint CSV outputs keep the \
             motion's timesteps)"
                .into(),
        ));
    }
    Ok(format)
}

/// The output's extension, `xml`, `csv` or `npz`; anything else is a usage error, found before
/// any work.
fn output_extension(path: &Path) -> anyhow::Result<String> {
    let extension = mmm::io::extension(path).unwrap_or_default();
    match extension.as_str() {
        "xml" | "csv" | "npz" => Ok(extension),
        _ => Err(crate::exit::usage(format!(
            "{}: retarget writes .xml (an MMM robot motion), .csv (joint angles) or .npz (RL \
             trainers' motion file), not {}",
            path.display(),
            if extension.is_empty() {
                "a file without extension".to_string()
            } else {
                format!(".{extension}")
            }
        ))),
    }
}
