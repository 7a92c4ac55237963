//! `mmm convert IN -o OUT`: MMM legacy ⇄ 2.0, MMM → CSV tables, and markers → a fitted MMM
//! motion (`super::fit`).

use std::path::PathBuf;

use anyhow::{bail, Context};
use mmm::{Format, Motion};
use mmm_converters::export::{Exported, OutputFormat};
use mmm_converters::motion_csv::{self, CsvKind};
use mmm_converters::probe::Kind;

use super::export::{self, ExportOptions};
use super::input::{self, InputKind};
use super::tracking::{self, TrackingFormat};
use super::{capture, fit, Converted};
use crate::exit::{self, Outcome};
use crate::output::{check_distinct, write_atomically};

#[derive(clap::Args)]
pub struct Args {
    /// Input: an MMM motion file (legacy or 2.0), or a capture file (C3D, TRC, CSV/TSV exports).
    ///
    /// A capture converted to .xml is fitted: the reference model (root pose + joint angles per
    /// frame) is fitted to its markers and written as MMM 2.0 with the markers kept alongside
    /// (--markers-only writes the markers alone). An MMM file with a MoCapMarker sensor is fitted
    /// when one of --marker-set, --mass, --calibrate or --report is given.
    pub input: PathBuf,
    /// Output file; its extension chooses the format (.xml, .csv, .c3d, .bvh, .mcap, .trc, .npz).
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub options: Options,
}

/// The options of a conversion besides input and output, shared with `mmm batch convert|export`.
#[derive(clap::Args, Clone, Default)]
pub struct Options {
    /// Write the legacy MMM dialect instead of 2.0.
    #[arg(long)]
    pub legacy: bool,
    /// Which table to write to a CSV output; `unitree` also names the layout of a CSV input (a
    /// robot motion in the Unitree LAFAN1 layout, read with --robot).
    #[arg(long, value_enum)]
    pub csv: Option<CsvArg>,
    /// The robot of an .npz or Unitree CSV, in or out: a shipped name or a model file (default
    /// for a robot motion input: the robot its Model names).
    #[arg(long)]
    pub robot: Option<String>,
    /// Frames per second of an .npz or Unitree CSV output, resampled (linear; slerp for
    /// orientations; default: the motion's rate, 30 for Unitree CSV), or the rate of a Unitree
    /// CSV input (default 30).
    #[arg(long, value_parser = super::tracking::fps)]
    pub fps: Option<f64>,
    /// The motion to use in a file with several motions (default: the only one, else the first
    /// human); for a capture with `Subject:` prefixes, the subject to fit.
    #[arg(long)]
    pub motion: Option<String>,
    /// Subject height in metres for FK or fitting, overriding the file's ModelProcessorConfig
    /// (fitting without any: estimated from the markers).
    #[arg(long, allow_negative_numbers = true, value_parser = height_m)]
    pub height: Option<f64>,
    /// From a capture file: write the markers as an MMM MoCapMarker motion, without fitting.
    #[arg(long)]
    pub markers_only: bool,
    /// For a CSV export no preset recognises: a TOML column map (see the README).
    #[arg(long, value_name = "MAP.toml")]
    pub mapping: Option<PathBuf>,
    #[command(flatten)]
    pub export: super::export::ExportArgs,
    #[command(flatten)]
    pub fit: super::fit::FitArgs,
}

/// `args.legacy` etc. read the options directly, so the conversion code needs no `options.` prefix.
impl std::ops::Deref for Args {
    type Target = Options;
    fn deref(&self) -> &Options {
        &self.options
    }
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum CsvArg {
    /// time, root pose (mm, rad) and joint angles (rad).
    Angles,
    /// Every joint centre after forward kinematics (mm, world frame).
    JointPositions,
    /// The 53 virtual markers of the model after forward kinematics (mm, world frame).
    VirtualMarkers,
    /// The recorded MoCapMarker data (mm, world frame).
    Markers,
    /// A robot motion in the Unitree LAFAN1 retargeting layout (no header; base position m,
    /// quaternion x y z w, joints), at 30 fps unless --fps.
    Unitree,
}

impl CsvArg {
    /// The table of an MMM motion, `None` for the Unitree robot layout.
    fn table(self) -> Option<CsvKind> {
        match self {
            CsvArg::Angles => Some(CsvKind::Angles),
            CsvArg::JointPositions => Some(CsvKind::JointPositions),
            CsvArg::VirtualMarkers => Some(CsvKind::VirtualMarkers),
            CsvArg::Markers => Some(CsvKind::Markers),
            CsvArg::Unitree => None,
        }
    }
}

pub fn run(args: Args) -> exit::Result {
    Ok(convert_file(&args)?.outcome)
}

/// What `mmm convert` routes on: the probed input as the converters read it.
#[derive(Clone, Copy)]
enum Source {
    Bvh,
    /// C3D, TRC and the text exports.
    Capture,
    /// MMM motions; any other XML goes to the MMM reader, whose error names what it found.
    Motion,
    /// A robot motion in a trainer's file: `.npz`, or `.csv` with `--csv unitree`.
    Tracking(TrackingFormat),
}

impl Source {
    fn of(probed: Option<&Kind>) -> Source {
        match (probed, input::kind_of(probed)) {
            (Some(Kind::Bvh), _) => Source::Bvh,
            (_, InputKind::Capture) => Source::Capture,
            _ => Source::Motion,
        }
    }

    /// A trainer file by the input's extension (npz is a zip, which the probe leaves unknown).
    fn tracking(args: &Args) -> Option<Source> {
        match mmm::io::extension(&args.input).as_deref() {
            Some("npz") => Some(Source::Tracking(TrackingFormat::Npz)),
            Some("csv") if matches!(args.csv, Some(CsvArg::Unitree)) => {
                Some(Source::Tracking(TrackingFormat::UnitreeCsv))
            }
            _ => None,
        }
    }
}

/// The trainer file an output of `format` is, if any.
fn tracking_output(args: &Args, format: OutputFormat) -> Option<TrackingFormat> {
    match (format, args.csv) {
        (OutputFormat::Npz, _) => Some(TrackingFormat::Npz),
        (OutputFormat::Csv, Some(CsvArg::Unitree)) => Some(TrackingFormat::UnitreeCsv),
        _ => None,
    }
}

/// Convert `args.input` to `args.output`: the work of `mmm convert`, callable per file. The one
/// route table of the command: (what the input is, the output's format) → the conversion.
pub fn convert_file(args: &Args) -> anyhow::Result<Converted> {
    check_distinct(&args.input, &args.output)?;
    let format = OutputFormat::of_path(&args.output).with_context(|| {
        let known: Vec<&str> = OutputFormat::ALL.iter().map(|f| f.extension()).collect();
        format!(
            "{}: cannot write this format (known: .{})",
            args.output.display(),
            known.join(", .")
        )
    })?;
    let source = match Source::tracking(args) {
        Some(tracking) => tracking,
        // The input's head is read once; every route below goes by what it holds.
        None => Source::of(input::probe(&args.input)?.as_ref()),
    };
    let trainer_output = tracking_output(args, format);
    if args.fps.is_some() && trainer_output.is_none() && !matches!(source, Source::Tracking(_)) {
        return Err(exit::usage(
            "--fps is for .npz and Unitree CSV files (an output, or a Unitree CSV input)".into(),
        ));
    }
    use OutputFormat as F;
    match (source, format) {
        (Source::Tracking(from), _) => from_tracking(args, from, trainer_output),
        (Source::Bvh | Source::Capture, F::Npz) => bail!(
            "an .npz holds a robot motion: fit and retarget first (mmm convert {} -o human.xml; \
             mmm retarget human.xml --robot g1 -o {})",
            args.input.display(),
            args.output.display()
        ),
        // A BVH file to MMM is fitted like a capture, unless its joints are wanted as markers.
        (Source::Bvh, F::Xml) if !args.markers_only => from_capture(args, format),
        (Source::Bvh, _) => exported(export::from_bvh(
            &args.input,
            &args.output,
            format,
            &export_options(args),
        )?),
        (Source::Capture, _) => from_capture(args, format),
        (Source::Motion, F::Bvh | F::Mcap | F::Trc | F::C3d) => exported(export::from_motion_file(
            &args.input,
            &args.output,
            format,
            &export_options(args),
        )?),
        (Source::Motion, F::Csv) if trainer_output.is_some() => {
            to_tracking(args, TrackingFormat::UnitreeCsv)
        }
        (Source::Motion, F::Xml | F::Csv) => from_motions(args, format),
        (Source::Motion, F::Npz) => to_tracking(args, TrackingFormat::Npz),
    }
}

/// The robot of a trainer file: `--robot`, else the robot `motion` names (a robot motion).
fn tracking_robot(args: &Args, motion: Option<&Motion>) -> anyhow::Result<mmm_robots::Robot> {
    if let Some(spec) = &args.robot {
        return Ok(mmm_robots::load_robot(
            spec,
            mmm_robots::MimicMode::Enforce,
        )?);
    }
    let named = match motion {
        Some(m) => super::robot_motion::robot_model(m, &args.input)?,
        None => None,
    };
    match (named, motion) {
        (Some(found), _) => Ok(found.robot),
        (None, Some(m)) if m.kind() == mmm::MotionKind::Human => bail!(
            "{}: motion '{}' is a human motion; an .npz or Unitree CSV holds a robot motion: \
             retarget it (mmm retarget {} --robot g1 -o {})",
            args.input.display(),
            m.name,
            args.input.display(),
            args.output.display()
        ),
        (None, _) => Err(exit::usage(format!(
            "{}: an .npz or Unitree CSV needs the robot: give --robot NAME|FILE",
            args.input.display()
        ))),
    }
}

/// A robot motion (as `mmm retarget` writes it) to an npz or Unitree CSV.
fn to_tracking(args: &Args, to: TrackingFormat) -> anyhow::Result<Converted> {
    let file = input::read_motions(&args.input)?;
    let motion = select_motion(args, &file)?;
    let robot = tracking_robot(args, Some(motion))?;
    let warnings = tracking::write(&args.output, to, &robot, motion, args.fps)?;
    Ok(Converted {
        outcome: Outcome::Warnings(warnings),
        frames: Some(motion_frames(motion)),
        rms_mm_mean: None,
    })
}

/// An npz or Unitree CSV to an MMM robot motion, or to the other trainer file.
fn from_tracking(
    args: &Args,
    from: TrackingFormat,
    to: Option<TrackingFormat>,
) -> anyhow::Result<Converted> {
    let to_xml = mmm::io::extension(&args.output).as_deref() == Some("xml");
    if to.is_none() && !to_xml {
        bail!(
            "{}: an .npz or Unitree CSV converts to .xml (an MMM robot motion), .npz or .csv \
             --csv unitree; convert the .xml further",
            args.output.display()
        );
    }
    if from == TrackingFormat::Npz && to.is_none() && args.fps.is_some() {
        return Err(exit::usage(format!(
            "{}: an npz holds its own rate; --fps resamples an .npz or Unitree CSV output",
            args.input.display()
        )));
    }
    let robot = tracking_robot(args, None)?;
    let input_fps = (from == TrackingFormat::UnitreeCsv)
        .then_some(args.fps)
        .flatten();
    let (file, mut warnings) = tracking::read(&args.input, from, &robot, input_fps)?;
    let motion = &file.motions[0];
    match to {
        Some(to) => {
            let output_fps = (from == TrackingFormat::Npz).then_some(args.fps).flatten();
            warnings.extend(tracking::write(
                &args.output,
                to,
                &robot,
                motion,
                output_fps,
            )?);
        }
        None => write_atomically(&args.output, |w| Ok(mmm::xml::write(&file, w, Format::V2)?))?,
    }
    Ok(Converted {
        outcome: Outcome::Warnings(warnings),
        frames: Some(motion_frames(motion)),
        rms_mm_mean: None,
    })
}

fn export_options(args: &Args) -> ExportOptions {
    ExportOptions {
        motion: args.motion.clone(),
        height_m: args.height,
        export: args.export.clone(),
    }
}

/// An export's outcome; its notes are printed.
fn exported(exported: Exported) -> anyhow::Result<Converted> {
    for note in &exported.notes {
        crate::log::note(note);
    }
    Ok(Converted {
        outcome: Outcome::Warnings(exported.warnings),
        frames: Some(exported.frames),
        rms_mm_mean: None,
    })
}

/// MMM motions to MMM (legacy ⇄ 2.0, or fitted to their markers) or to a CSV table.
fn from_motions(args: &Args, format: OutputFormat) -> anyhow::Result<Converted> {
    let file = input::read_motions(&args.input)?;
    let frames = file.motions.iter().map(motion_frames).max();
    if args.fit.requested() && format == OutputFormat::Xml {
        let fitted = fit::from_motion_file(&file, &fit_job(args))?;
        return Ok(converted(fitted, frames));
    }
    let outcome = match (format, args.csv) {
        (OutputFormat::Csv, kind) => write_csv(
            args,
            &file,
            kind.and_then(CsvArg::table).unwrap_or(CsvKind::Angles),
        ),
        (_, Some(_)) => bail!("--csv needs a .csv output, not {}", args.output.display()),
        _ => write_mmm(args, &file),
    }?;
    Ok(Converted {
        outcome,
        frames,
        rms_mm_mean: None,
    })
}

/// A capture to markers (CSV, TRC, MCAP, or MMM with `--markers-only`) or to a fitted MMM motion.
fn from_capture(args: &Args, format: OutputFormat) -> anyhow::Result<Converted> {
    if !matches!(args.csv, None | Some(CsvArg::Markers)) {
        bail!("a capture file has only markers: use --csv markers");
    }
    let capture = capture::read_with(&args.input, args.mapping.as_deref(), read_options(args))?;
    match format {
        OutputFormat::Xml if !args.markers_only => {
            let frames = capture.markers.frames;
            let fitted = fit::from_capture(capture, &fit_job(args))?;
            Ok(converted(fitted, Some(frames)))
        }
        OutputFormat::C3d => bail!(
            "cannot write .c3d from a capture file (known: .csv, .xml, .trc, .mcap): convert \
             the capture to MMM first"
        ),
        _ => exported(export::from_capture(
            capture,
            &args.output,
            format,
            &export_options(args),
        )?),
    }
}

/// How to read a capture: the file's up axis and a BVH file's length unit, as given.
fn read_options(args: &Args) -> mmm_converters::capture::ReadOptions {
    mmm_converters::capture::ReadOptions {
        up: args.export.up,
        bvh_unit: args.export.bvh_unit.map(Into::into),
    }
}

/// The fit `convert` was asked for.
fn fit_job(args: &Args) -> fit::Job<'_> {
    fit::Job {
        input: &args.input,
        output: &args.output,
        motion: args.motion.as_deref(),
        height_m: args.height,
        args: &args.fit.fitting,
        report: args.fit.report.as_deref(),
    }
}

fn converted(fitted: fit::Fitted, frames: Option<usize>) -> Converted {
    Converted {
        outcome: fitted.outcome,
        frames,
        rms_mm_mean: Some(fitted.rms_mm_mean),
    }
}

/// A `--height` value: a body height in metres, finite, above 0 and at most 5 (no FK output or
/// fit makes sense for NaN, infinite, zero or 1e308 m subjects).
pub fn height_m(text: &str) -> Result<f64, String> {
    super::positive_number(text, 5.0, "m is no body height: give metres")
}

/// The frames of a motion: those of its longest sensor.
fn motion_frames(motion: &Motion) -> usize {
    motion
        .sensors
        .iter()
        .map(|s| s.frame_count())
        .max()
        .unwrap_or(0)
}

fn write_mmm(args: &Args, file: &mmm::MotionFile) -> exit::Result {
    let (file, warnings) = if args.legacy {
        let converted = mmm::convert::to_legacy(file);
        (converted.file, converted.warnings)
    } else {
        (mmm::convert::to_v2(file), Vec::new())
    };
    let format = if args.legacy {
        Format::Legacy
    } else {
        Format::V2
    };
    write_atomically(&args.output, |w| Ok(mmm::xml::write(&file, w, format)?))?;
    Ok(Outcome::Warnings(warnings))
}

/// `--motion`, or the default motion with a note when the file has several.
fn select_motion<'f>(args: &Args, file: &'f mmm::MotionFile) -> anyhow::Result<&'f Motion> {
    let motion = input::select(file, args.motion.as_deref(), &args.input)?;
    if args.motion.is_none() && file.motions.len() > 1 {
        crate::log::note(format!(
            "using motion '{}' of {} (choose with --motion)",
            motion.name,
            file.motions.len()
        ));
    }
    Ok(motion)
}

fn write_csv(args: &Args, file: &mmm::MotionFile, kind: CsvKind) -> exit::Result {
    let motion = select_motion(args, file)?;
    let mut warnings = Vec::new();
    let tree = match kind.needs_model() {
        true => Some(super::model::model_for(
            motion,
            &args.input,
            args.height,
            &mut warnings,
        )?),
        false => None,
    };
    let written = write_atomically(&args.output, |w| {
        Ok(motion_csv::write(motion, tree.as_ref(), kind, w)?)
    })
    .with_context(|| args.input.display().to_string())?;
    warnings.extend(written);
    Ok(Outcome::Warnings(warnings))
}
