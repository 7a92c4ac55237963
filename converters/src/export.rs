//! Exports by output format: which format holds what (markers, a skeleton, joint states,
//! events), and one function per kind of source — markers, a capture, a BVH file, an MMM motion —
//! that writes it to any format able to hold it.
//!
//! Every function writes into a `Write` and returns an [`Exported`] (frames, typed warnings, and
//! notes for what the format has no place for), so a caller chooses how the bytes reach the disk
//! (the `mmm` command writes them atomically) and a batch can run files in parallel.
//!
//! ```
//! use mmm_converters::export::{self, OutputFormat};
//! use mmm_converters::{axes::Up, MarkerMotion, Positions};
//!
//! let mut markers = MarkerMotion::default();
//! markers.labels = vec!["LASI".into()];
//! markers.rate_hz = 100.0;
//! markers.frames = 1;
//! markers.positions = Positions::F64(vec![[10.0, 20.0, 900.0]]);
//! markers.present = vec![true];
//! let format = OutputFormat::of_path("walk.TRC".as_ref()).unwrap();
//! let mut trc = Vec::new();
//! export::markers(&markers, format, &export::MarkerOptions::new("walk.trc", Up::Y), &mut trc)
//!     .unwrap();
//! assert!(String::from_utf8(trc).unwrap().starts_with("PathFileType"));
//! ```

use std::io::{self, Write};
use std::path::Path;

use mmm::events::{Event, EventSensor};
use mmm::kinematics::KinematicTree;
use mmm::{MarkerSensor, Motion, Warning, WarningKind};

use crate::axes::Up;
use crate::bvh::{self, Bvh, UpAxis};
use crate::mcap::{self, McapExportError, Scene};
use crate::{c3d, trc, Capture, LengthUnit, MarkerMotion};

/// The formats an export writes, chosen by the output's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    /// MMM XML (`.xml`).
    Xml,
    /// A CSV table (`.csv`).
    Csv,
    /// C3D points (`.c3d`).
    C3d,
    /// A BVH skeleton (`.bvh`).
    Bvh,
    /// MCAP for Foxglove (`.mcap`).
    Mcap,
    /// TRC markers (`.trc`).
    Trc,
    /// The motion `.npz` of RL trainers ([`crate::npz`]): robot motions only.
    Npz,
}

impl OutputFormat {
    /// Every format, in the order the `mmm` command lists them.
    pub const ALL: [OutputFormat; 7] = [
        OutputFormat::Xml,
        OutputFormat::Csv,
        OutputFormat::C3d,
        OutputFormat::Bvh,
        OutputFormat::Mcap,
        OutputFormat::Trc,
        OutputFormat::Npz,
    ];

    /// The format of a file name's extension (case-insensitive), `None` for another one.
    pub fn of_path(path: &Path) -> Option<Self> {
        Self::from_extension(&mmm::io::extension(path)?)
    }

    /// The format of an extension without its dot (`"trc"`, `"MCAP"`).
    pub fn from_extension(ext: &str) -> Option<Self> {
        let ext = ext.to_ascii_lowercase();
        Self::ALL.into_iter().find(|f| f.extension() == ext)
    }

    /// The extension, lower case, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            OutputFormat::Xml => "xml",
            OutputFormat::Csv => "csv",
            OutputFormat::C3d => "c3d",
            OutputFormat::Bvh => "bvh",
            OutputFormat::Mcap => "mcap",
            OutputFormat::Trc => "trc",
            OutputFormat::Npz => "npz",
        }
    }

    /// Whether files of this format hold events (only C3D and MMM do).
    pub fn holds_events(self) -> bool {
        matches!(self, OutputFormat::C3d | OutputFormat::Xml)
    }

    fn name(self) -> &'static str {
        match self {
            OutputFormat::Xml => "MMM",
            OutputFormat::Csv => "CSV",
            OutputFormat::C3d => "C3D",
            OutputFormat::Bvh => "BVH",
            OutputFormat::Mcap => "MCAP",
            OutputFormat::Trc => "TRC",
            OutputFormat::Npz => "npz",
        }
    }
}

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// Markers alone cannot make a BVH file.
    #[error("BVH needs a skeleton: fit the markers to the model first")]
    NoSkeleton,
    /// BVH channels are named after the axes: only y or z up.
    #[error("BVH files are written y or z up, not {0}")]
    BvhUp(Up),
    /// The export needs the motion's kinematic model and was given none.
    #[error("motion '{0}' needs its kinematic model for this export")]
    NoModel(String),
    /// The source has no data this format holds (a capture to BVH, a motion to MMM XML here).
    #[error("cannot write {0} files from this source")]
    Unsupported(&'static str),
    /// Writing failed.
    #[error(transparent)]
    Io(#[from] io::Error),
    /// The MCAP writer failed.
    #[error(transparent)]
    Mcap(#[from] McapExportError),
}

/// What one export wrote.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Exported {
    /// Frames written.
    pub frames: usize,
    /// Things guessed, filled in or dropped ([`WarningKind`]); a caller counts them as warnings.
    pub warnings: Vec<Warning>,
    /// Information that is no warning (events a format has no place for, virtual markers written
    /// for want of recorded ones).
    pub notes: Vec<String>,
}

/// How markers are written.
#[derive(Clone, Copy, Debug)]
pub struct MarkerOptions<'a> {
    /// The output's file name, which a TRC header repeats.
    pub file_name: &'a str,
    /// The up axis of a TRC output (the markers are in the MMM world, z up).
    pub trc_up: Up,
}

impl<'a> MarkerOptions<'a> {
    /// Options for an output named `file_name` whose TRC up axis is `trc_up`.
    pub fn new(file_name: &'a str, trc_up: Up) -> Self {
        MarkerOptions { file_name, trc_up }
    }
}

/// Markers (mm, MMM world frame) to TRC, C3D, CSV, MMM XML (a `MoCapMarker` motion per subject)
/// or MCAP. BVH needs a skeleton: [`ExportError::NoSkeleton`].
pub fn markers(
    markers: &MarkerMotion,
    format: OutputFormat,
    options: &MarkerOptions,
    mut w: &mut dyn Write,
) -> Result<(), ExportError> {
    match format {
        OutputFormat::Trc => {
            let trc_options = trc::WriteOptions { up: options.trc_up };
            trc::write(markers, options.file_name, trc_options, &mut w)?
        }
        OutputFormat::C3d => c3d::write(markers, &mut w)?,
        OutputFormat::Csv => crate::capture::write_markers_csv(markers, &mut w)?,
        OutputFormat::Xml => mmm::xml::write(&markers.to_motion_file(), w, mmm::Format::V2)?,
        OutputFormat::Mcap => {
            let scene = Scene {
                markers: Some(Scene::markers_track(markers)),
                ..Scene::default()
            };
            mcap::write(&scene, w)?;
        }
        OutputFormat::Bvh => return Err(ExportError::NoSkeleton),
        OutputFormat::Npz => return Err(ExportError::Unsupported(format.name())),
    }
    Ok(())
}

/// A note for `events` events that `format` has no place for.
pub fn events_not_written(events: usize, format: OutputFormat) -> Option<String> {
    (events > 0 && !format.holds_events()).then(|| {
        format!(
            "{events} events not written: {} files hold no events",
            format.name()
        )
    })
}

/// A capture's markers to any marker format ([`markers`]). The capture's warnings come back, and
/// notes for what the format has no place for: events, and for MMM the analog channels (the
/// capture's own notes, from reading it, stay with it).
pub fn capture(
    mut capture: Capture,
    format: OutputFormat,
    options: &MarkerOptions,
    w: &mut dyn Write,
) -> Result<Exported, ExportError> {
    // No export writes C3D residuals: free them (4 bytes a sample) before any copy.
    capture.markers.residuals = None;
    markers(&capture.markers, format, options, w)?;
    let mut notes = Vec::new();
    if format == OutputFormat::Xml {
        notes.extend(analog_not_in_mmm(&capture));
    }
    notes.extend(events_not_written(capture.markers.events.len(), format));
    Ok(Exported {
        frames: capture.markers.frames,
        warnings: capture.warnings,
        notes,
    })
}

/// What of a capture an MMM file has no place for: its analog channels (force plates, EMG). A
/// note, not a warning: no MMM output could hold them.
pub fn analog_not_in_mmm(capture: &Capture) -> Option<String> {
    let analog = &capture.markers.analog;
    (analog.channels() > 0).then(|| {
        format!(
            "{} analog channels at {} Hz not written: MMM files hold no analog data (they stay in \
             the capture)",
            analog.channels(),
            analog.rate_hz
        )
    })
}

/// BVH files are written y or z up (the channel letters follow the axes).
pub fn bvh_up(up: Up) -> Result<UpAxis, ExportError> {
    match up {
        Up::Y => Ok(UpAxis::Y),
        Up::Z => Ok(UpAxis::Z),
        other => Err(ExportError::BvhUp(other)),
    }
}

/// A BVH file read with `import`: rewritten as BVH, its skeleton to MCAP (with `source_name`, the
/// BVH's file name, in the metadata), or its joint positions (mm, MMM world frame) to any marker
/// format.
pub fn bvh(
    b: &Bvh,
    import: bvh::ImportOptions,
    source_name: &str,
    format: OutputFormat,
    options: &MarkerOptions,
    mut w: &mut dyn Write,
) -> Result<Exported, ExportError> {
    let (joints, warnings) = b.to_marker_motion(import);
    match format {
        OutputFormat::Bvh => bvh::write(b, &mut w)?,
        OutputFormat::Mcap => {
            let unit = joints
                .units_stored
                .as_deref()
                .and_then(LengthUnit::parse)
                .unwrap_or_default();
            let mut scene = Scene::from_bvh(b, unit.to_mm() / 1000.0, import.up);
            scene
                .metadata
                .insert("source".into(), source_name.to_string());
            mcap::write(&scene, w)?;
        }
        _ => markers(&joints, format, options, w)?,
    }
    Ok(Exported {
        frames: b.frames,
        warnings,
        notes: Vec::new(),
    })
}

/// How an MMM motion is exported.
#[derive(Clone, Copy, Debug)]
pub struct MotionOptions<'a> {
    /// The output's file name (TRC headers repeat it).
    pub file_name: &'a str,
    /// The up axis of a BVH or TRC output.
    pub up: Up,
    /// Write the model's virtual markers even when the motion has recorded ones.
    pub virtual_markers: bool,
}

/// Whether [`motion`] needs the motion's kinematic model for `format`: it does unless recorded
/// markers alone are written (a markers-only motion has no model).
pub fn motion_needs_model(motion: &Motion, format: OutputFormat, virtual_markers: bool) -> bool {
    recorded_markers_only(motion, format, virtual_markers).is_none()
}

/// The recorded marker sensor when it alone is the export: a marker format (MCAP only for a
/// motion without joint data), markers recorded, and no virtual markers asked for.
fn recorded_markers_only(
    motion: &Motion,
    format: OutputFormat,
    virtual_markers: bool,
) -> Option<&MarkerSensor> {
    let joint_data = motion.kinematic_sensors().next().is_some();
    let markers_suffice =
        format != OutputFormat::Bvh && (format != OutputFormat::Mcap || !joint_data);
    recorded(motion, virtual_markers).filter(|_| markers_suffice)
}

fn recorded(motion: &Motion, virtual_markers: bool) -> Option<&MarkerSensor> {
    motion
        .markers()
        .filter(|m| m.frames() > 0 && !virtual_markers)
}

/// An MMM motion to BVH (skeleton), MCAP (skeleton, joint states, markers), TRC, C3D or CSV
/// (recorded markers, else — or with `virtual_markers` — the model's virtual markers). `tree` is
/// the motion's kinematic model, needed unless [`motion_needs_model`] says otherwise. A C3D
/// output keeps the motion's events and its place in the capture.
pub fn motion(
    motion: &Motion,
    tree: Option<&KinematicTree>,
    format: OutputFormat,
    options: &MotionOptions,
    mut w: &mut dyn Write,
) -> Result<Exported, ExportError> {
    let mut out = Exported::default();
    let events = motion.events();
    let event_count = events.as_ref().map_or(0, |e| e.events.len());
    out.notes.extend(events_not_written(event_count, format));
    if format == OutputFormat::C3d && event_count > c3d::MAX_EVENTS {
        out.warnings.push(Warning::new(
            WarningKind::DataDropped,
            format!(
                "{} of {event_count} events written: a C3D holds {}",
                c3d::MAX_EVENTS,
                c3d::MAX_EVENTS
            ),
        ));
    }
    let marker_options = MarkerOptions::new(options.file_name, options.up);
    let in_capture_time = |m: MarkerMotion| with_capture_events(m, events.as_ref());
    if let Some(sensor) = recorded_markers_only(motion, format, options.virtual_markers) {
        let marker_motion = in_capture_time(MarkerMotion::from_marker_sensor(sensor, None));
        markers(&marker_motion, format, &marker_options, w)?;
        out.frames = marker_motion.frames;
        return Ok(out);
    }
    let tree = tree.ok_or_else(|| ExportError::NoModel(motion.name.clone()))?;
    let recorded = recorded(motion, options.virtual_markers);
    let virtual_markers = |notes: &mut Vec<String>| {
        let sensor = mmm::kinematics::motion::virtual_markers(motion, tree);
        notes.push(format!(
            "motion '{}': writing the model's {} virtual markers",
            motion.name,
            sensor.labels.len()
        ));
        MarkerMotion::from_marker_sensor(&sensor, None)
    };
    match format {
        OutputFormat::Bvh => {
            let export_options = bvh::ExportOptions {
                up: bvh_up(options.up)?,
                unit: LengthUnit::M,
            };
            let export = bvh::from_motion(motion, tree, export_options);
            out.warnings.extend(export.warnings);
            out.frames = export.bvh.frames;
            bvh::write(&export.bvh, &mut w)?;
        }
        OutputFormat::Mcap => {
            let (mut scene, scene_warnings) = Scene::from_motion(motion, tree);
            out.warnings.extend(scene_warnings);
            if recorded.is_none() {
                scene.markers = Some(Scene::markers_track(&virtual_markers(&mut out.notes)));
            }
            out.frames = scene.skeleton.as_ref().map_or(0, |s| s.times_s.len());
            mcap::write(&scene, w)?;
        }
        OutputFormat::Xml | OutputFormat::Npz => {
            return Err(ExportError::Unsupported(format.name()))
        }
        _ => {
            let marker_motion = in_capture_time(match recorded {
                Some(sensor) => MarkerMotion::from_marker_sensor(sensor, None),
                None => virtual_markers(&mut out.notes),
            });
            out.frames = marker_motion.frames;
            markers(&marker_motion, format, &marker_options, w)?;
        }
    }
    Ok(out)
}

/// Markers with a motion's events and its trial's place in the capture, in the capture's time
/// base (C3D holds both).
fn with_capture_events(mut markers: MarkerMotion, events: Option<&EventSensor>) -> MarkerMotion {
    if let Some(e) = events {
        markers.first_frame = e.first_frame;
        let capture_time = |ev: &Event| Event {
            time_s: ev.time_s + e.time_offset_s,
            ..ev.clone()
        };
        markers.events = e.events.iter().map(capture_time).collect();
    }
    markers
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_by_extension_in_any_case() {
        for format in OutputFormat::ALL {
            let upper = format.extension().to_ascii_uppercase();
            assert_eq!(OutputFormat::from_extension(&upper), Some(format));
        }
        assert_eq!(
            OutputFormat::of_path(Path::new("a/b.Mcap")),
            Some(OutputFormat::Mcap)
        );
        assert_eq!(OutputFormat::of_path(Path::new("a/b")), None);
        assert_eq!(OutputFormat::of_path(Path::new("a/b.png")), None);
    }

    #[test]
    fn only_c3d_and_mmm_hold_events() {
        assert_eq!(events_not_written(3, OutputFormat::C3d), None);
        assert_eq!(events_not_written(0, OutputFormat::Trc), None);
        assert!(events_not_written(3, OutputFormat::Trc).is_some());
    }

    #[test]
    fn markers_make_no_bvh() {
        let m = MarkerMotion::default();
        let options = MarkerOptions::new("a.bvh", Up::Y);
        let result = markers(&m, OutputFormat::Bvh, &options, &mut Vec::new());
        assert!(matches!(result, Err(ExportError::NoSkeleton)));
    }
}
