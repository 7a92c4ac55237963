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
    /// Output file; its extension chooses the format (.xml, .csv, .c3d, .bvh, .mcap, .trc).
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
    /// Which table to write to a CSV output.
    #[arg(long, value_enum)]
    pub csv: Option<CsvArg>,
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
}

impl From<CsvArg> for CsvKind {
    fn from(a: CsvArg) -> Self {
        match a {
            CsvArg::Angles => CsvKind::Angles,
            CsvArg::JointPositions => CsvKind::JointPositions,
            CsvArg::VirtualMarkers => CsvKind::VirtualMarkers,
            CsvArg::Markers => CsvKind::Markers,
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
}

impl Source {
    fn of(probed: Option<&Kind>) -> Source {
        match (probed, input::kind_of(probed)) {
            (Some(Kind::Bvh), _) => Source::Bvh,
            (_, InputKind::Capture) => Source::Capture,
            _ => Source::Motion,
        }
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
    // The input's head is read once; every route below goes by what it holds.
    let probed = input::probe(&args.input)?;
    use OutputFormat as F;
    match (Source::of(probed.as_ref()), format) {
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
        (Source::Motion, F::Xml | F::Csv) => from_motions(args, format),
    }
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
        (OutputFormat::Csv, kind) => {
            write_csv(args, &file, kind.map_or(CsvKind::Angles, CsvKind::from))
        }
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
    let h: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("{text:?} is no number"))?;
    if h.is_finite() && h > 0.0 && h <= 5.0 {
        Ok(h)
    } else {
        Err(format!(
            "{text} m is no body height: give metres, more than 0 and at most 5"
        ))
    }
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
