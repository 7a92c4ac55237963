//! `mmm retarget IN --robot NAME|FILE -o OUT.xml|OUT.csv|OUT.npz`: an MMM human motion onto a
//! robot; a capture (C3D, TRC, CSV/TSV exports) or BVH input is fitted first, as `mmm convert`
//! fits it.

use std::path::{Path, PathBuf};

use anyhow::bail;
use mmm_converters::axes::Up;
use mmm_converters::capture::ReadOptions;

use super::export::UnitArg;
use super::input::{self, InputKind};
use super::tracking::{self, TrackingFormat};
use crate::exit::{self, Outcome};
use crate::output::{check_distinct, write_atomically};
use mmm_robots::contact::GroundMode;
use mmm_robots::profile::Profile;
use mmm_robots::report::RetargetReport;
use mmm_robots::retarget::{retarget_motion, RobotMotion};
use mmm_robots::{load_robot, MimicMode};

#[derive(clap::Args)]
pub struct Args {
    /// The MMM motion file (legacy or 2.0), or a capture (C3D, TRC, CSV/TSV exports) or BVH file,
    /// which is fitted first (the reference model to its markers or joints, as `mmm convert`).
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
    /// A shipped robot (`mmm robots` lists them), a .urdf file, a MuJoCo MJCF .xml or a Simox
    /// .xml file (told apart by their root element).
    #[arg(long)]
    pub robot: String,
    /// The robot profile (TOML); shipped robots have one built in.
    #[arg(long)]
    pub profile: Option<PathBuf>,
    /// Which motion of the file to retarget (default: the human motion); of a capture, the
    /// subject (`Subject:` prefix) to fit.
    #[arg(long)]
    pub motion: Option<String>,
    /// Post-process with the trajectory QP: velocity limits from the robot file, less jitter.
    #[arg(long)]
    pub smooth: bool,
    /// How the robot is placed on the floor (z = 0): `per-contact` (default) puts a foot in
    /// contact on the floor in every frame, `lowest` shifts the whole motion once so that its
    /// lowest standing foot is on the floor, `keep` keeps the human's heights (scaled). In every
    /// mode, feet in contact (detected on the human: sole below 15 mm and 100 mm/s to start,
    /// above 25 mm or 200 mm/s to end, at least 0.1 s) are pinned where they touched down.
    #[arg(long, default_value = "per-contact", value_parser = parse_ground)]
    pub ground: GroundMode,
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
    #[command(flatten)]
    pub capture: CaptureArgs,
}

/// The CSV layouts of a robot motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum RobotCsv {
    /// `time`, the floating base (m, quaternion w x y z), the joints in DoF order.
    Joints,
    /// The Unitree LAFAN1 retargeting CSV that BeyondMimic's csv_to_npz reads.
    Unitree,
}

/// How to read and fit a capture or BVH input (ignored for an MMM motion).
#[derive(clap::Args, Clone, Default)]
pub struct CaptureArgs {
    /// Capture input: the subject's height in metres (default: the capture's, else estimated).
    #[arg(long, allow_negative_numbers = true, value_parser = super::convert::height_m)]
    pub height: Option<f64>,
    /// Capture input: the file's up axis (default: the format's; C3D: found in the markers; BVH:
    /// from its rest pose). x, y or z, optionally signed (-y).
    #[arg(long, value_name = "AXIS", allow_hyphen_values = true)]
    pub up: Option<Up>,
    /// BVH input: its length unit (default: guessed from the skeleton's height, with a warning).
    #[arg(long, value_enum, value_name = "UNIT")]
    pub bvh_unit: Option<UnitArg>,
    #[command(flatten)]
    pub fit: super::fit::FitFlags,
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
    let HumanInput {
        file,
        fit_report,
        mut warnings,
    } = human_input(input, output, args)?;
    // A fitted capture holds the one subject `--motion` chose.
    let name = fit_report
        .is_none()
        .then_some(args.motion.as_deref())
        .flatten();
    let motion = input::select(&file, name, input)?;
    let retargeted = retarget_motion(&robot, &profile, motion, input, args.ground, args.smooth)?;
    warnings.extend(retargeted.warnings);
    let (retargeter, result) = (retargeted.retargeter, retargeted.result);
    let robot = retargeter.robot();
    warnings.extend(write_output(output, &result, robot, motion, args)?);
    if let Some(path) = &args.tcp_errors {
        write_atomically(path, |w| Ok(result.write_tcp_csv(w)?))?;
    }
    if let Some(path) = &args.report {
        let mut report = serde_json::to_value(RetargetReport::of(robot, &result))?;
        if let Some(fit) = fit_report {
            report["fit"] = fit;
        }
        write_atomically(path, |w| {
            serde_json::to_writer_pretty(&mut *w, &report)?;
            Ok(writeln!(w)?)
        })?;
    }
    Ok((Outcome::Warnings(warnings), result.frames()))
}

/// The human motions to retarget, and what fitting them said.
struct HumanInput {
    file: mmm::MotionFile,
    /// For a fitted capture: the fit's report as `mmm convert --report` writes it.
    fit_report: Option<serde_json::Value>,
    /// The capture reader's and the fit's warnings.
    warnings: Vec<mmm::Warning>,
}

/// An MMM motion file as it is, or a capture or BVH file fitted first (`mmm convert`'s fit, on
/// the same code path).
fn human_input(input: &Path, output: &Path, args: &Options) -> anyhow::Result<HumanInput> {
    if input::kind(input)? != InputKind::Capture {
        return Ok(HumanInput {
            file: input::read_motions(input)?,
            fit_report: None,
            warnings: Vec::new(),
        });
    }
    let c = &args.capture;
    let options = ReadOptions {
        up: c.up,
        bvh_unit: c.bvh_unit.map(Into::into),
    };
    let capture = super::capture::read_with(input, None, options)?;
    let job = super::fit::Job {
        input,
        output,
        motion: args.motion.as_deref(),
        height_m: c.height,
        args: &c.fit,
        report: None,
    };
    let fitted = super::fit::fit_capture(capture, &job)?;
    Ok(HumanInput {
        fit_report: Some(fitted.report_json()?),
        file: fitted.file,
        warnings: fitted.warnings,
    })
}

fn parse_ground(text: &str) -> Result<GroundMode, String> {
    text.parse()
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

/// Retarget an in-memory human motion (`mmm primitives reproduce --robot`, made from `source`)
/// onto a shipped robot with its built-in profile, grounded per contact, and write it as MMM XML;
/// returns the retargeter's warnings.
pub(crate) fn retarget_to_xml(
    motion: &mmm::Motion,
    source: &Path,
    output: &Path,
    robot_name: &str,
) -> anyhow::Result<Vec<mmm::Warning>> {
    let robot = load_robot(robot_name, MimicMode::Enforce)?;
    let profile = match mmm_robots::models::shipped(robot_name) {
        Some(model) => model.load_profile()?,
        None => bail!(
            "robot {} has no built-in profile: reproduce to .xml and run mmm retarget --profile",
            robot.name()
        ),
    };
    let retargeted = retarget_motion(
        &robot,
        &profile,
        motion,
        source,
        GroundMode::default(),
        false,
    )?;
    let file = retargeted
        .result
        .to_robot_motion_file(retargeted.retargeter.robot(), motion);
    write_atomically(output, |w| Ok(mmm::xml::write(&file, w, mmm::Format::V2)?))?;
    Ok(retargeted.warnings)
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
