//! The exports of `mmm convert` (`mmm_converters::export`) from a file: a BVH file, a capture or
//! an MMM motion to the format of the output's extension, written atomically.
//!
//! The functions never print, so a batch runner can call them per file in parallel; they return
//! the library's [`Exported`] (frames, warnings, notes).

use std::path::Path;

use anyhow::{bail, Context};
use mmm::MotionFile;
use mmm_converters::axes::Up;
use mmm_converters::export::{self, Exported, MarkerOptions, MotionOptions, OutputFormat};
use mmm_converters::mcap::{self as mcap_export, Scene};
use mmm_converters::{bvh, LengthUnit, MarkerMotion};

use super::input::{self, InputKind};
use crate::output::write_atomically;
use mmm_converters::probe::Kind;

/// Export options of `mmm convert` (flattened into its arguments).
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ExportArgs {
    /// BVH input: its length unit (default: guessed from the skeleton's height, with a warning).
    #[arg(long, value_enum, value_name = "UNIT")]
    pub bvh_unit: Option<UnitArg>,
    /// The up axis of the file that is not MMM: of a capture or BVH input (default: the
    /// format's convention, y for TRC and Motive, z for Vicon and Qualisys; C3D: found in
    /// the markers; BVH: y, or z when its rest pose stands along z), else of a BVH or TRC output (default y). x, y or z, optionally signed (-y).
    #[arg(long, value_name = "AXIS", allow_hyphen_values = true)]
    pub up: Option<Up>,
    /// The up axis of a TRC or BVH output when the input is a capture or BVH too (default y,
    /// OpenSim's and Blender's).
    #[arg(long, value_name = "AXIS", allow_hyphen_values = true)]
    pub output_up: Option<Up>,
    /// .trc/.c3d/.mcap from an MMM motion: the model's virtual markers even when the motion has
    /// recorded markers.
    #[arg(long)]
    pub virtual_markers: bool,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum UnitArg {
    M,
    Cm,
    Mm,
    In,
    /// The CMU database's 1/0.45 inch (its cgspeed BVH files).
    Cmu,
}

impl From<UnitArg> for LengthUnit {
    fn from(u: UnitArg) -> Self {
        match u {
            UnitArg::M => LengthUnit::M,
            UnitArg::Cm => LengthUnit::Cm,
            UnitArg::Mm => LengthUnit::Mm,
            UnitArg::In => LengthUnit::Inch,
            UnitArg::Cmu => LengthUnit::Cmu,
        }
    }
}

/// Everything an export of one file needs.
#[derive(Clone, Debug, Default)]
pub struct ExportOptions {
    /// The motion to use in a file with several (default: the only one, else the first human).
    pub motion: Option<String>,
    /// Subject height (m) overriding the file's.
    pub height_m: Option<f64>,
    pub export: ExportArgs,
}

impl ExportOptions {
    /// The up axis of a BVH or TRC output written from an MMM motion (`--up`, default y).
    fn motion_output_up(&self) -> Up {
        self.export.output_up.or(self.export.up).unwrap_or(Up::Y)
    }

    /// The up axis of a TRC or BVH output written from a capture or BVH (`--output-up`).
    fn capture_output_up(&self) -> Up {
        self.export.output_up.unwrap_or(Up::Y)
    }
}

/// Convert `input` to `output` (format by extension), atomically.
pub fn export_file(
    input: &Path,
    output: &Path,
    options: &ExportOptions,
) -> anyhow::Result<Exported> {
    let format = OutputFormat::of_path(output)
        .with_context(|| format!("{}: unknown output extension", output.display()))?;
    let probed = input::probe(input)?;
    if probed == Some(Kind::Bvh) {
        return from_bvh(input, output, format, options);
    }
    match input::kind_of(probed.as_ref()) {
        InputKind::Motion => from_motion_file(input, output, format, options),
        InputKind::Capture => {
            let capture = super::capture::read(input, None, options.export.up)?;
            from_capture(capture, output, format, options)
        }
        _ => bail!("{}: not a motion or capture file", input.display()),
    }
}

pub fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

fn write_mcap(scene: &Scene, output: &Path) -> anyhow::Result<()> {
    write_atomically(output, |w| Ok(mcap_export::write(scene, w).map(|_| ())?))
}

/// BVH in: rewritten, its skeleton to MCAP, or its joint positions to any marker format.
pub fn from_bvh(
    input: &Path,
    output: &Path,
    format: OutputFormat,
    options: &ExportOptions,
) -> anyhow::Result<Exported> {
    let b = bvh::read(input)?;
    let import = bvh::ImportOptions {
        unit: options.export.bvh_unit.map(LengthUnit::from),
        // Not given: the rest pose tells, as for a BVH that is fitted.
        up: match options.export.up {
            Some(up) => export::bvh_up(up)?,
            None => bvh::UpAxis::of_rest_pose(&b),
        },
    };
    // Joint positions are in the MMM frame (`--up` was the input's axis).
    let output_name = file_name(output);
    let marker_options = MarkerOptions::new(&output_name, options.capture_output_up());
    let source = file_name(input);
    let exported = write_atomically(output, |w| {
        Ok(export::bvh(
            &b,
            import,
            &source,
            format,
            &marker_options,
            w,
        )?)
    })?;
    if import.unit.is_none() {
        super::capture::bvh_unit_hint(&exported.warnings);
    }
    Ok(exported)
}

/// A capture file (C3D, TRC, CSV…) to any marker format.
pub fn from_capture(
    capture: mmm_converters::Capture,
    output: &Path,
    format: OutputFormat,
    options: &ExportOptions,
) -> anyhow::Result<Exported> {
    let output_name = file_name(output);
    let marker_options = MarkerOptions::new(&output_name, options.capture_output_up());
    write_atomically(output, |w| {
        Ok(export::capture(capture, format, &marker_options, w)?)
    })
}

/// The motions of `input` to BVH, MCAP, TRC or C3D ([`from_motion`]).
pub fn from_motion_file(
    input: &Path,
    output: &Path,
    format: OutputFormat,
    options: &ExportOptions,
) -> anyhow::Result<Exported> {
    from_motion(&input::read_motions(input)?, input, output, format, options)
}

/// An MMM motion to BVH, MCAP, TRC or C3D (`mmm_converters::export::motion`); a robot motion to
/// MCAP with its robot.
fn from_motion(
    file: &MotionFile,
    input: &Path,
    output: &Path,
    format: OutputFormat,
    options: &ExportOptions,
) -> anyhow::Result<Exported> {
    let motion = input::select(file, options.motion.as_deref(), input)?;
    let mut warnings = Vec::new();
    let mut notes = Vec::new();
    if options.motion.is_none() && file.motions.len() > 1 {
        notes.push(format!(
            "using motion '{}' of {} (choose with --motion)",
            motion.name,
            file.motions.len()
        ));
    }
    if format == OutputFormat::Mcap {
        if let Some(robot) = super::robot_motion::robot_model(motion, input)? {
            return robot_to_mcap(&robot, motion, output, warnings, notes);
        }
    }
    let virtual_markers = options.export.virtual_markers;
    let tree = if export::motion_needs_model(motion, format, virtual_markers) {
        Some(super::model::model_for(
            motion,
            input,
            options.height_m,
            &mut warnings,
        )?)
    } else {
        None
    };
    let output_name = file_name(output);
    let motion_options = MotionOptions {
        file_name: &output_name,
        up: options.motion_output_up(),
        virtual_markers,
    };
    let mut exported = write_atomically(output, |w| {
        Ok(export::motion(
            motion,
            tree.as_ref(),
            format,
            &motion_options,
            w,
        )?)
    })?;
    warnings.append(&mut exported.warnings);
    notes.append(&mut exported.notes);
    Ok(Exported {
        frames: exported.frames,
        warnings,
        notes,
    })
}

/// A robot motion to MCAP: the robot's URDF, link transforms and joint states.
fn robot_to_mcap(
    robot: &mmm_robots::MotionRobot,
    motion: &mmm::Motion,
    output: &Path,
    mut warnings: Vec<mmm::Warning>,
    mut notes: Vec<String>,
) -> anyhow::Result<Exported> {
    let (links, link_warnings) = mmm_robots::LinkTrajectories::of(&robot.robot, motion);
    warnings.extend(link_warnings);
    let mut scene = mmm_view::robot::mcap_scene(robot, motion, &links);
    if robot.urdf.is_none() {
        notes.push(format!(
            "robot {} is no URDF robot (a Simox or MJCF model): no /robot_description",
            robot.robot.name()
        ));
    }
    if let Some(sensor) = motion.markers().filter(|m| m.frames() > 0) {
        let markers = MarkerMotion::from_marker_sensor(sensor, None);
        scene.markers = Some(Scene::markers_track(&markers));
    }
    write_mcap(&scene, output)?;
    Ok(Exported {
        frames: links.frames(),
        warnings,
        notes,
    })
}
