//! Exports chosen by output extension — `.bvh`, `.mcap`, `.trc` (and `.c3d` of virtual markers) —
//! and BVH input, for `mmm convert` and batch runners.
//!
//! [`export_file`] converts one file and returns an [`ExportSummary`] (format, frames, warnings);
//! it never prints, so a batch runner can call it per file in parallel. [`handles`] is the check
//! `mmm convert` makes first: it claims the cases this module handles and leaves the rest.

use std::path::Path;

use anyhow::{bail, Context};
use mmm::MotionFile;
use mmm_converters::axes::Up;
use mmm_converters::bvh::{self, UpAxis};
use mmm_converters::mcap::{self as mcap_export, Scene};
use mmm_converters::{c3d, trc, LengthUnit, MarkerMotion};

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
    /// format's convention, y for TRC, Motive and BVH, z for Vicon and Qualisys; C3D: found in
    /// the markers), else of a BVH or TRC output (default y). x, y or z, optionally signed (-y).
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
}

impl From<UnitArg> for LengthUnit {
    fn from(u: UnitArg) -> Self {
        match u {
            UnitArg::M => LengthUnit::M,
            UnitArg::Cm => LengthUnit::Cm,
            UnitArg::Mm => LengthUnit::Mm,
            UnitArg::In => LengthUnit::Inch,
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
    /// `--markers-only` (BVH → MMM XML of joint positions).
    pub markers_only: bool,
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

/// BVH files are written y or z up (the channel letters follow the axes).
fn bvh_up(up: Up) -> anyhow::Result<UpAxis> {
    match up {
        Up::Y => Ok(UpAxis::Y),
        Up::Z => Ok(UpAxis::Z),
        other => bail!("BVH files are written y or z up, not {other}"),
    }
}

/// What one export did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ExportSummary {
    /// The output format (`bvh`, `mcap`, `trc`, `c3d`, `csv`, `xml`).
    pub format: &'static str,
    pub frames: usize,
    /// Things guessed, filled in or substituted; a batch counts them as warnings (exit 3).
    pub warnings: Vec<mmm::Warning>,
    /// Information that is no warning (which motion of several was used, virtual markers
    /// written for want of recorded ones); `mmm convert` prints them as `note:` lines.
    pub notes: Vec<String>,
}

/// Output formats by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Out {
    Bvh,
    Mcap,
    Trc,
    C3d,
    Csv,
    Xml,
}

fn out_format(path: &Path) -> Option<Out> {
    let ext = path.extension()?.to_string_lossy().to_ascii_lowercase();
    Some(match ext.as_str() {
        "bvh" => Out::Bvh,
        "mcap" => Out::Mcap,
        "trc" => Out::Trc,
        "c3d" => Out::C3d,
        "csv" => Out::Csv,
        "xml" => Out::Xml,
        _ => return None,
    })
}

/// Whether [`export_probed`] handles an input of the `probed` kind → `output` (the rest is
/// `mmm convert`'s own).
pub fn handles(probed: Option<&Kind>, output: &Path, options: &ExportOptions) -> bool {
    let Some(out) = out_format(output) else {
        return false;
    };
    match input::kind_of(probed) {
        _ if probed == Some(&Kind::Bvh) => out != Out::Xml || options.markers_only,
        InputKind::Motion => matches!(out, Out::Bvh | Out::Mcap | Out::Trc | Out::C3d),
        InputKind::Capture => matches!(out, Out::Mcap | Out::Trc | Out::Bvh),
        _ => false,
    }
}

/// Convert `input` to `output` (format by extension), atomically.
pub fn export_file(
    input: &Path,
    output: &Path,
    options: &ExportOptions,
) -> anyhow::Result<ExportSummary> {
    export_probed(input, input::probe(input)?.as_ref(), output, options)
}

/// [`export_file`] of an input already probed (its head read once).
pub fn export_probed(
    input: &Path,
    probed: Option<&Kind>,
    output: &Path,
    options: &ExportOptions,
) -> anyhow::Result<ExportSummary> {
    let out = out_format(output)
        .with_context(|| format!("{}: unknown output extension", output.display()))?;
    if probed == Some(&Kind::Bvh) {
        return from_bvh(input, output, out, options);
    }
    match input::kind_of(probed) {
        InputKind::Motion => from_motion(&input::read_motions(input)?, input, output, out, options),
        InputKind::Capture => from_capture(input, output, out, options),
        _ => bail!("{}: not a motion or capture file", input.display()),
    }
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Markers (mm, MMM frame) to TRC (with `trc_up` as its up axis), C3D, CSV, MMM XML or MCAP.
fn write_markers(
    markers: &MarkerMotion,
    output: &Path,
    out: Out,
    trc_up: Up,
) -> anyhow::Result<&'static str> {
    Ok(match out {
        Out::Trc => {
            let trc_options = trc::WriteOptions { up: trc_up };
            write_atomically(output, |mut w| {
                Ok(trc::write(
                    markers,
                    &file_name(output),
                    trc_options,
                    &mut w,
                )?)
            })?;
            "trc"
        }
        Out::C3d => {
            write_atomically(output, |mut w| {
                Ok(mmm_converters::c3d::write(markers, &mut w)?)
            })?;
            "c3d"
        }
        Out::Csv => {
            write_atomically(output, |mut w| {
                Ok(mmm_converters::capture::write_markers_csv(markers, &mut w)?)
            })?;
            "csv"
        }
        Out::Xml => {
            let file = markers.to_motion_file();
            write_atomically(output, |w| Ok(mmm::xml::write(&file, w, mmm::Format::V2)?))?;
            "xml"
        }
        Out::Mcap => {
            let scene = Scene {
                markers: Some(Scene::markers_track(markers)),
                ..Scene::default()
            };
            write_mcap(&scene, output)?;
            "mcap"
        }
        Out::Bvh => bail!("BVH needs a skeleton: fit the markers to the model first"),
    })
}

fn write_mcap(scene: &Scene, output: &Path) -> anyhow::Result<()> {
    write_atomically(output, |w| Ok(mcap_export::write(scene, w).map(|_| ())?))
}

/// BVH in: joint positions (mm, MMM frame) to any marker output, the skeleton to MCAP, or the BVH
/// rewritten.
fn from_bvh(
    input: &Path,
    output: &Path,
    out: Out,
    options: &ExportOptions,
) -> anyhow::Result<ExportSummary> {
    let b = bvh::read(input)?;
    let import = bvh::ImportOptions {
        unit: options.export.bvh_unit.map(LengthUnit::from),
        up: bvh_up(options.export.up.unwrap_or(Up::Y))?,
    };
    let (markers, warnings) = b.to_marker_motion(import);
    let format = match out {
        Out::Bvh => {
            write_atomically(output, |mut w| Ok(bvh::write(&b, &mut w)?))?;
            "bvh"
        }
        Out::Mcap => {
            let unit = markers
                .units_stored
                .as_deref()
                .and_then(LengthUnit::parse)
                .unwrap_or_default();
            let mut scene = Scene::from_bvh(&b, unit.to_mm() / 1000.0, import.up);
            scene.metadata.insert("source".into(), file_name(input));
            write_mcap(&scene, output)?;
            "mcap"
        }
        // Joint positions are in the MMM frame (`--up` was the input's axis).
        _ => write_markers(&markers, output, out, options.capture_output_up())?,
    };
    Ok(ExportSummary {
        format,
        frames: b.frames,
        warnings,
        notes: Vec::new(),
    })
}

/// A note for events an output has no place for (only C3D and MMM hold them).
fn events_not_written(events: usize, out: Out) -> Option<String> {
    let name = match out {
        Out::C3d | Out::Xml => return None,
        Out::Bvh => "BVH",
        Out::Mcap => "MCAP",
        Out::Trc => "TRC",
        Out::Csv => "CSV",
    };
    (events > 0).then(|| format!("{events} events not written: {name} files hold no events"))
}

/// A capture file (C3D, TRC, CSV…) to TRC or MCAP markers.
fn from_capture(
    input: &Path,
    output: &Path,
    out: Out,
    options: &ExportOptions,
) -> anyhow::Result<ExportSummary> {
    let mut capture = super::capture::read(input, None, options.export.up)?;
    // No export writes C3D residuals: free them (4 bytes a sample) before the output's copy.
    capture.markers.residuals = None;
    let format = write_markers(&capture.markers, output, out, options.capture_output_up())?;
    capture
        .notes
        .extend(events_not_written(capture.markers.events.len(), out));
    Ok(ExportSummary {
        format,
        frames: capture.markers.frames,
        warnings: capture.warnings,
        notes: capture.notes,
    })
}

/// An MMM motion to BVH (skeleton), MCAP (skeleton, joint states, markers), TRC or C3D (recorded
/// markers, else — or with `--virtual-markers` — the model's virtual markers).
fn from_motion(
    file: &MotionFile,
    input: &Path,
    output: &Path,
    out: Out,
    options: &ExportOptions,
) -> anyhow::Result<ExportSummary> {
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
    if out == Out::Mcap {
        if let Some(robot) = super::robot_motion::robot_model(motion, input)? {
            return robot_to_mcap(&robot, motion, output, warnings, notes);
        }
    }
    let events = motion.events();
    let event_count = events.as_ref().map_or(0, |e| e.events.len());
    notes.extend(events_not_written(event_count, out));
    if out == Out::C3d && event_count > c3d::MAX_EVENTS {
        warnings.push(mmm::Warning::new(
            mmm::WarningKind::DataDropped,
            format!(
                "{} of {event_count} events written: a C3D holds {}",
                c3d::MAX_EVENTS,
                c3d::MAX_EVENTS
            ),
        ));
    }
    // C3D holds the events and the trial's place in its capture, in the capture's time base.
    let in_capture_time = |mut markers: MarkerMotion| {
        if let Some(e) = &events {
            markers.first_frame = e.first_frame;
            let capture_time = |ev: &mmm::events::Event| mmm::events::Event {
                time_s: ev.time_s + e.time_offset_s,
                ..ev.clone()
            };
            markers.events = e.events.iter().map(capture_time).collect();
        }
        markers
    };
    let recorded = motion
        .markers()
        .filter(|m| m.frames() > 0 && !options.export.virtual_markers);
    // Recorded markers alone need no model (a markers-only motion has none).
    let joint_data = motion.kinematic_sensors().next().is_some();
    if let Some(sensor) = recorded.filter(|_| out != Out::Bvh && (out != Out::Mcap || !joint_data))
    {
        let markers = in_capture_time(MarkerMotion::from_marker_sensor(sensor, None));
        return Ok(ExportSummary {
            format: write_markers(&markers, output, out, options.motion_output_up())?,
            frames: markers.frames,
            warnings,
            notes,
        });
    }
    let tree = super::model::model_for(motion, input, options.height_m, &mut warnings)?;
    let mut virtual_markers = || {
        let sensor = mmm::kinematics::motion::virtual_markers(motion, &tree);
        notes.push(format!(
            "motion '{}': writing the model's {} virtual markers",
            motion.name,
            sensor.labels.len()
        ));
        MarkerMotion::from_marker_sensor(&sensor, None)
    };
    let frames;
    let format = match out {
        Out::Bvh => {
            let export_options = bvh::ExportOptions {
                up: bvh_up(options.motion_output_up())?,
                unit: LengthUnit::M,
            };
            let export = bvh::from_motion(motion, &tree, export_options);
            warnings.extend(export.warnings);
            frames = export.bvh.frames;
            write_atomically(output, |mut w| Ok(bvh::write(&export.bvh, &mut w)?))?;
            "bvh"
        }
        Out::Mcap => {
            let (mut scene, scene_warnings) = Scene::from_motion(motion, &tree);
            warnings.extend(scene_warnings);
            if recorded.is_none() {
                scene.markers = Some(Scene::markers_track(&virtual_markers()));
            }
            frames = scene.skeleton.as_ref().map_or(0, |s| s.times_s.len());
            write_mcap(&scene, output)?;
            "mcap"
        }
        _ => {
            let markers = in_capture_time(match recorded {
                Some(sensor) => MarkerMotion::from_marker_sensor(sensor, None),
                None => virtual_markers(),
            });
            frames = markers.frames;
            write_markers(&markers, output, out, options.motion_output_up())?
        }
    };
    Ok(ExportSummary {
        format,
        frames,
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
) -> anyhow::Result<ExportSummary> {
    let (links, link_warnings) = mmm_robots::LinkTrajectories::of(&robot.robot, motion);
    warnings.extend(link_warnings);
    let mut scene = mmm_view::robot::mcap_scene(robot, motion, &links);
    if robot.urdf.is_none() {
        notes.push(format!(
            "robot {} is a Simox model: no URDF for /robot_description",
            robot.robot.name()
        ));
    }
    if let Some(sensor) = motion.markers().filter(|m| m.frames() > 0) {
        let markers = MarkerMotion::from_marker_sensor(sensor, None);
        scene.markers = Some(Scene::markers_track(&markers));
    }
    write_mcap(&scene, output)?;
    Ok(ExportSummary {
        format: "mcap",
        frames: links.frames(),
        warnings,
        notes,
    })
}
