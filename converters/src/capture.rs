//! [`read`] any supported capture file, detecting its format; what `mmm info` and `mmm convert`
//! print and write for it.

use std::io::{self, Read, Write};
use std::path::Path;

use crate::axes::{self, Up, UpChoice, UpSource};
use crate::c3d::{self, Processor, Storage};
use crate::error::CaptureError;
use crate::marker::MarkerMotion;
use crate::text::{kth, motive_csv, qualisys_tsv, vicon_csv};
use crate::trc;

/// The format a capture was read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Format {
    /// C3D (see [`crate::c3d`]).
    C3d,
    /// OpenSim / Motion Analysis TRC (see [`crate::trc`]).
    Trc,
    /// Vicon Nexus CSV export.
    ViconCsv,
    /// Qualisys Track Manager TSV export.
    QualisysTsv,
    /// OptiTrack Motive CSV export.
    MotiveCsv,
    /// The KTH handover recordings' CSV.
    KthCsv,
    /// Any wide CSV, read through a TOML column map (see [`crate::text::generic_csv`]).
    GenericCsv,
    /// BVH: joint positions after forward kinematics (see [`crate::bvh`]).
    Bvh,
}

impl Format {
    /// The `format` of `mmm info --json`.
    pub fn as_str(self) -> &'static str {
        match self {
            Format::C3d => "c3d",
            Format::Trc => "trc",
            Format::ViconCsv => "vicon_csv",
            Format::QualisysTsv => "qualisys_tsv",
            Format::MotiveCsv => "motive_csv",
            Format::KthCsv => "kth_csv",
            Format::GenericCsv => "csv",
            Format::Bvh => "bvh",
        }
    }
}

impl Format {
    /// The up axis the format's convention gives, `None` for C3D (no standard: detected from the
    /// markers). OpenSim TRC and OptiTrack Motive are y up; Vicon, Qualisys and the KTH handover
    /// recordings z up; BVH is turned into MMM axes by its own reader ([`crate::bvh`]).
    pub fn conventional_up(self) -> Option<Up> {
        match self {
            Format::C3d => None,
            Format::Trc | Format::MotiveCsv => Some(Up::Y),
            Format::ViconCsv
            | Format::QualisysTsv
            | Format::KthCsv
            | Format::GenericCsv
            | Format::Bvh => Some(Up::Z),
        }
    }
}

/// A capture file read into memory, its points in the MMM world frame (z up).
#[derive(Debug, Clone, PartialEq)]
pub struct Capture {
    /// The format the file was read as.
    pub format: Format,
    /// The points, turned from the file's axes into MMM's (see [`Capture::up`]).
    pub markers: MarkerMotion,
    /// C3D only: processor type and point storage.
    pub c3d: Option<(Processor, Storage)>,
    /// The file's up axis and how it was chosen.
    pub up: UpChoice,
    /// What the reader chose or changed that the user should know (the up axis, renamed
    /// labels); no data was lost.
    pub notes: Vec<String>,
    /// Things the data contradicts (a given up axis the markers do not show).
    pub warnings: Vec<mmm::Warning>,
}

/// How to read a capture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReadOptions {
    /// The file's up axis; `None`: the format's convention, or for C3D detected from the markers.
    pub up: Option<Up>,
    /// A BVH file's length unit; `None`: guessed from its rest height, with a warning.
    pub bvh_unit: Option<crate::LengthUnit>,
}

/// Read a capture file: C3D, TRC, Vicon Nexus CSV, Qualisys TSV, Motive CSV or KTH handover CSV,
/// detected from the magic bytes and the first line (the extension only breaks ties). The points
/// are turned into the MMM world (z up) by the format's up axis (TRC: OpenSim's y up) or, for
/// C3D, the vertical found in the markers; [`read_with`] takes the axis as given.
///
/// # Examples
/// ```
/// # let dir = std::env::temp_dir().join(format!("mmm-capture-doctest-{}", std::process::id()));
/// # std::fs::create_dir_all(&dir).unwrap();
/// let path = dir.join("walk.trc");
/// std::fs::write(&path, "PathFileType\t4\t(X/Y/Z)\twalk.trc\nDataRate\tNumMarkers\tUnits\n\
/// 50\t1\tmm\nFrame#\tTime\tLHEE\t\t\n\t\tX1\tY1\tZ1\n1\t0\t1\t2\t3\n").unwrap();
/// let cap = mmm_converters::capture::read(&path).unwrap();
/// assert_eq!(cap.format, mmm_converters::capture::Format::Trc);
/// let mut csv = Vec::new();
/// cap.write_markers_csv(&mut csv).unwrap();
/// // TRC is y up: (x, y, z) = (1, 2, 3) is MMM's (−1, 3, 2).
/// assert_eq!(cap.up.up, mmm_converters::axes::Up::Y);
/// assert_eq!(String::from_utf8(csv).unwrap(), "frame,time,LHEE_x,LHEE_y,LHEE_z\n0,0,-1,3,2\n");
/// # std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn read(path: &Path) -> Result<Capture, CaptureError> {
    read_with(path, ReadOptions::default())
}

/// [`read`] with options: the file's up axis.
pub fn read_with(path: &Path, options: ReadOptions) -> Result<Capture, CaptureError> {
    let head = head(path)?;
    let Some(format) = detect(&head, path) else {
        return Err(CaptureError::UnknownFormat {
            path: path.to_path_buf(),
            reason: unknown_reason(&head),
        });
    };
    let mut c3d_kind = None;
    let mut reader_warnings = Vec::new();
    let mut reader_notes = Vec::new();
    let markers = match format {
        Format::C3d => {
            let c = c3d::read(path)?;
            c3d_kind = Some((c.processor, c.storage));
            c.markers
        }
        Format::Trc => trc::read(path)?,
        Format::ViconCsv => vicon_csv::read(path)?,
        Format::QualisysTsv => qualisys_tsv::read(path)?,
        Format::MotiveCsv => motive_csv::read(path)?,
        Format::Bvh => {
            let bvh = crate::bvh::read(path)?;
            let import = crate::bvh::ImportOptions {
                up: bvh_up(options.up, &bvh),
                unit: options.bvh_unit,
            };
            let (markers, warnings) = bvh.to_marker_motion(import);
            reader_warnings = warnings;
            reader_notes.push(bvh_axes_note(import, options.up.is_some(), &markers));
            markers
        }
        _ => {
            let (markers, notes) = kth::read_markers_with_notes(path)?;
            reader_notes = notes;
            markers
        }
    };
    let mut capture = Capture::new(format, markers, c3d_kind, options);
    capture.notes.splice(0..0, reader_notes);
    capture.warnings.splice(0..0, reader_warnings);
    Ok(capture)
}

/// BVH files are turned into MMM axes by their own reader, which knows y and z up; without a
/// given axis the rest pose tells ([`crate::bvh::UpAxis::of_rest_pose`]).
fn bvh_up(up: Option<Up>, bvh: &crate::bvh::Bvh) -> crate::bvh::UpAxis {
    match up {
        Some(Up::Z) => crate::bvh::UpAxis::Z,
        Some(_) => crate::bvh::UpAxis::Y,
        None => crate::bvh::UpAxis::of_rest_pose(bvh),
    }
}

/// What the BVH reader did to the file's axes and lengths: the MMM world is z up, +y forward, +x
/// to the subject's right, in mm (metres in the fitted motion's root).
fn bvh_axes_note(
    import: crate::bvh::ImportOptions,
    up_given: bool,
    markers: &MarkerMotion,
) -> String {
    let unit = markers.units_stored.as_deref().unwrap_or("mm");
    format!(
        "BVH axes {} ({}) turned into MMM's z up, +y forward; lengths in {unit} ({}) into mm",
        import.up.describe(),
        if up_given {
            "given"
        } else {
            "from the rest pose"
        },
        if import.unit.is_some() {
            "given"
        } else {
            "guessed"
        },
    )
}

/// Read a generic wide CSV through a TOML column map (see [`crate::text::generic_csv`]).
pub fn read_with_mapping(
    csv: &Path,
    mapping: &Path,
    options: ReadOptions,
) -> Result<Capture, CaptureError> {
    let markers = crate::text::generic_csv::read(csv, mapping)?;
    Ok(Capture::new(Format::GenericCsv, markers, None, options))
}

/// Detect and parse a capture held in memory (C3D or any text format except the generic CSV);
/// `name` only serves format detection by extension. This is what the fuzz targets call.
pub fn from_bytes(bytes: &[u8], name: &Path) -> Result<Capture, crate::error::ParseError> {
    use crate::error::{ParseError, Place};
    let head = &bytes[..bytes.len().min(4096)];
    let Some(format) = detect(head, name) else {
        return Err(ParseError::new(Place::Line(1), unknown_reason(head)));
    };
    if format == Format::C3d {
        let c = c3d::from_bytes(bytes)?;
        let kind = Some((c.processor, c.storage));
        return Ok(Capture::new(
            format,
            c.markers,
            kind,
            ReadOptions::default(),
        ));
    }
    let text = String::from_utf8_lossy(bytes);
    let markers = match format {
        Format::Trc => trc::parse(&text)?,
        Format::ViconCsv => vicon_csv::parse(&text)?,
        Format::QualisysTsv => qualisys_tsv::parse(&text)?,
        Format::MotiveCsv => motive_csv::parse(&text)?,
        Format::Bvh => {
            crate::bvh::parse(&text)?
                .to_marker_motion(Default::default())
                .0
        }
        _ => kth::parse(&text)?,
    };
    Ok(Capture::new(format, markers, None, ReadOptions::default()))
}

impl Capture {
    /// A capture of `markers` as the reader of `format` left them: turned into the MMM world by
    /// the up axis the options, the format or the data give, labels made unique.
    fn new(
        format: Format,
        mut markers: MarkerMotion,
        c3d: Option<(Processor, Storage)>,
        options: ReadOptions,
    ) -> Capture {
        let mut notes = Vec::new();
        // What the format's reader found missing, guessed or cut comes first.
        let mut warnings = std::mem::take(&mut markers.warnings);
        check_unit(format, &markers, &mut notes, &mut warnings);
        let up = choose_up(format, &markers, options.up, &mut notes, &mut warnings);
        if format != Format::Bvh {
            axes::orient(&mut markers, up.up);
        }
        notes.extend(unique_labels(&mut markers.labels));
        Capture {
            format,
            markers,
            c3d,
            up,
            notes,
            warnings,
        }
    }
}

/// A C3D or TRC that states no unit is read as mm (both formats' default). The markers' size
/// says whether that holds: a body some 300–5000 units tall confirms it (a note), anything else
/// makes mm a guess (`Guessed`: a body 1.7 units tall is in metres).
fn check_unit(
    format: Format,
    markers: &MarkerMotion,
    notes: &mut Vec<String>,
    warnings: &mut Vec<mmm::Warning>,
) {
    let stated = markers
        .units_stored
        .as_deref()
        .is_some_and(|u| !u.trim().trim_end_matches('\0').trim().is_empty());
    let has_markers = markers.kinds.iter().any(|k| k.is_marker());
    if stated || !has_markers || !matches!(format, Format::C3d | Format::Trc) {
        return;
    }
    let place = if format == Format::C3d {
        "POINT:UNITS"
    } else {
        "Units"
    };
    match axes::body_extent(markers) {
        Some(size) if (300.0..=5000.0).contains(&size) => notes.push(format!(
            "no unit stated ({place}): mm, as the markers' size ({size:.0}) confirms"
        )),
        size => warnings.push(
            mmm::Warning::new(
                mmm::WarningKind::Guessed,
                match size {
                    Some(size) if size < 300.0 => format!(
                        "no unit stated: read as mm, but the markers span only {size:.3} units \
                         (metres?); the motion may be 1000 times too small"
                    ),
                    Some(size) => format!(
                        "no unit stated: read as mm, but the markers span {size:.0} units, no \
                         body's size in mm"
                    ),
                    None => "no unit stated: read as mm, which the data cannot confirm".into(),
                },
            )
            .at(place),
        ),
    }
}

/// The up axis: given, else the format's, else detected, else z; a note says which, and a
/// warning when the markers clearly show another vertical than the one given or conventional.
fn choose_up(
    format: Format,
    markers: &MarkerMotion,
    given: Option<Up>,
    notes: &mut Vec<String>,
    warnings: &mut Vec<mmm::Warning>,
) -> UpChoice {
    // BVH positions come out of the reader in MMM axes already.
    let seen = if format == Format::Bvh {
        None
    } else {
        axes::detect(markers)
    };
    let choice = match (given, format.conventional_up(), seen) {
        (Some(up), _, _) => UpChoice {
            up,
            source: UpSource::Given,
        },
        (None, Some(up), _) => UpChoice {
            up,
            source: UpSource::Format,
        },
        (None, None, Some(up)) => UpChoice {
            up,
            source: UpSource::Detected,
        },
        (None, None, None) => UpChoice {
            up: Up::Z,
            source: UpSource::Assumed,
        },
    };
    match (choice.source, seen) {
        (UpSource::Given | UpSource::Format, Some(seen)) if seen != choice.up => {
            warnings.push(mmm::Warning::new(mmm::WarningKind::Contradicted, format!(
                "the markers stand along {seen}, not along the {} up axis {} ({}): the subject will \
                 not be upright; give {seen} as the file's up axis if the data is right",
                choice.source.as_str(),
                choice.up,
                format.as_str()
            )));
        }
        // A detected or assumed axis is no note here: `Capture::up` says how it was chosen.
        _ => {}
    }
    if !choice.up.is_mmm() && format != Format::Bvh && choice.source != UpSource::Detected {
        notes.push(format!(
            "coordinates turned from {} up ({}) into MMM's z up",
            choice.up,
            choice.source.as_str()
        ));
    }
    choice
}

/// Labels made unique: an empty label becomes `M001`, `M002`, … by position, and the second
/// and later points of the same label `LASI#2`, `LASI#3`, … Returns a note when any changed.
pub fn unique_labels(labels: &mut [String]) -> Vec<String> {
    use std::collections::{HashMap, HashSet};
    let mut taken: HashSet<String> = labels.iter().cloned().collect();
    let mut seen: HashMap<String, usize> = HashMap::new();
    let mut renamed = Vec::new();
    for (p, label) in labels.iter_mut().enumerate() {
        let wanted = if label.trim().is_empty() {
            format!("M{:03}", p + 1)
        } else {
            let n = seen.entry(label.clone()).or_insert(0);
            *n += 1;
            if *n == 1 {
                continue;
            }
            format!("{label}#{n}")
        };
        let name = (1..)
            .map(|k| match k {
                1 => wanted.clone(),
                k => format!("{wanted}#{k}"),
            })
            .find(|n| !taken.contains(n))
            .unwrap_or(wanted);
        let was = if label.trim().is_empty() {
            "(no label)"
        } else {
            label.as_str()
        };
        renamed.push(format!("point {} {was} -> {name}", p + 1));
        taken.insert(name.clone());
        *label = name;
    }
    if renamed.is_empty() {
        return Vec::new();
    }
    vec![format!(
        "{} point(s) renamed to keep labels unique: {}",
        renamed.len(),
        renamed.join(", ")
    )]
}

/// The first 4 KiB of the file.
fn head(path: &Path) -> Result<Vec<u8>, CaptureError> {
    let f = std::fs::File::open(path).map_err(|e| CaptureError::io(path, e))?;
    let mut head = Vec::with_capacity(4096);
    f.take(4096)
        .read_to_end(&mut head)
        .map_err(|e| CaptureError::io(path, e))?;
    Ok(head)
}

/// Which reader a file needs. C3D: byte 2 is 0x50 after optional leading zeros (and the file is
/// not text); text formats by their first line; a `.c3d` extension sends anything else to the C3D
/// reader so that its error says what is wrong.
pub fn detect(head: &[u8], path: &Path) -> Option<Format> {
    let start = head.iter().position(|&b| b != 0).unwrap_or(head.len());
    let c3d_magic = head.get(start + 1) == Some(&0x50) && !head[start].is_ascii_graphic();
    let c3d_ext = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("c3d"));
    if c3d_magic || (c3d_ext && start > 0) {
        return Some(Format::C3d);
    }
    let text = String::from_utf8_lossy(head);
    let first = text.lines().next().unwrap_or("").trim_end_matches('\r');
    let format = if trc::sniff(first) {
        Format::Trc
    } else if motive_csv::sniff(first) {
        Format::MotiveCsv
    } else if vicon_csv::sniff(first) {
        Format::ViconCsv
    } else if qualisys_tsv::sniff(first) {
        Format::QualisysTsv
    } else if crate::bvh::sniff(first) {
        Format::Bvh
    } else if kth::is_kth_header(first) {
        Format::KthCsv
    } else if c3d_ext {
        Format::C3d
    } else {
        return None;
    };
    Some(format)
}

fn unknown_reason(head: &[u8]) -> String {
    if head.is_empty() {
        return "the file is empty".into();
    }
    let text = String::from_utf8_lossy(head);
    let first: String = text.lines().next().unwrap_or("").chars().take(60).collect();
    format!("unknown text mocap format: line 1 is {first:?}; expected C3D, TRC, BVH, Vicon/Motive/KTH CSV or QTM TSV")
}

impl Capture {
    /// `frame,time,<label>_x,<label>_y,<label>_z,…` for every point in file order; mm, frame
    /// 0-based, time in s, empty fields for missing samples.
    pub fn write_markers_csv(&self, w: &mut impl Write) -> io::Result<()> {
        write_markers_csv(&self.markers, w)
    }

    /// MMM 2.0 with a `MoCapMarker` sensor (mm), one motion per subject prefix.
    pub fn to_motion_file(&self) -> mmm::MotionFile {
        self.markers.to_motion_file()
    }
}

/// See [`Capture::write_markers_csv`].
pub fn write_markers_csv(m: &MarkerMotion, w: &mut impl Write) -> io::Result<()> {
    let mut line = String::from("frame,time");
    for l in &m.labels {
        let l = csv_field(l);
        line.push_str(&format!(",{l}_x,{l}_y,{l}_z"));
    }
    writeln!(w, "{line}")?;
    for f in 0..m.frames {
        line.clear();
        line.push_str(&format!("{f},{}", m.time_s(f)));
        for p in 0..m.points() {
            push_sample(&mut line, m, f, p);
        }
        writeln!(w, "{line}")?;
    }
    Ok(())
}

/// One `,x,y,z` in mm. C3D floats already in mm print as the shortest `f32` text (`248.58334`,
/// not the `f64` widening `248.58334350585938`).
fn push_sample(line: &mut String, m: &MarkerMotion, f: usize, p: usize) {
    let k = f * m.points() + p;
    match (&m.positions, m.present[k], m.units) {
        (_, false, _) => line.push_str(",,,"),
        (crate::marker::Positions::F32(v), true, crate::marker::LengthUnit::Mm) => {
            let [x, y, z] = v[k];
            line.push_str(&format!(",{x},{y},{z}"));
        }
        _ => {
            let [x, y, z] = m.position_mm(f, p).unwrap_or_default();
            line.push_str(&format!(",{x},{y},{z}"));
        }
    }
}

/// A label safe inside a CSV header: commas, quotes and line breaks become `_`.
fn csv_field(s: &str) -> String {
    s.chars()
        .map(|c| {
            if matches!(c, ',' | '"' | '\n' | '\r') {
                '_'
            } else {
                c
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use mmm::WarningKind;

    /// A TRC of four markers of a body `size` units tall at `rate` Hz (DataRate `declared`),
    /// `unit` in its header.
    fn trc(size: f64, rate: f64, declared: f64, unit: &str) -> Vec<u8> {
        let mut t = format!(
            "PathFileType\t4\t(X/Y/Z)\tt.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n\
             {declared}\t{declared}\t5\t4\t{unit}\nFrame#\tTime\tA\t\t\tB\t\t\tC\t\t\tD\n\
             \t\tX1\tY1\tZ1\tX2\tY2\tZ2\tX3\tY3\tZ3\tX4\tY4\tZ4\n\n"
        );
        for f in 0..5 {
            let time = f as f64 / rate;
            t += &format!("{}\t{time}", f + 1);
            for (x, up) in [(0.0, 0.0), (0.1, 0.2), (0.2, 0.7), (0.1, 1.0)] {
                t += &format!("\t{}\t{}\t{}", x * size, up * size, 0.05 * size);
            }
            t += "\n";
        }
        t.into_bytes()
    }

    fn kinds(bytes: &[u8]) -> Vec<WarningKind> {
        let c = from_bytes(bytes, Path::new("t.trc")).expect("reads");
        c.warnings.iter().map(|w| w.kind).collect()
    }

    #[test]
    fn a_data_rate_the_time_column_contradicts_is_a_scale_conflict() {
        assert_eq!(kinds(&trc(1700.0, 100.0, 100.0, "mm")), []);
        assert_eq!(
            kinds(&trc(1700.0, 100.0, 60.0, "mm")),
            [WarningKind::ScaleConflict]
        );
    }

    #[test]
    fn a_missing_unit_is_a_guess_unless_the_body_size_confirms_mm() {
        assert_eq!(kinds(&trc(1700.0, 100.0, 100.0, "")), []);
        assert_eq!(kinds(&trc(1.7, 100.0, 100.0, "")), [WarningKind::Guessed]);
        assert_eq!(kinds(&trc(1.7, 100.0, 100.0, "m")), []);
    }

    #[test]
    fn repeated_and_empty_labels_get_unique_names() {
        let mut labels: Vec<String> = ["LASI", "", "LASI", "LASI#2", "LASI", "RASI"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let notes = unique_labels(&mut labels);
        assert_eq!(
            labels,
            ["LASI", "M002", "LASI#2#2", "LASI#2", "LASI#3", "RASI"]
        );
        assert_eq!(notes.len(), 1);
        let mut clean = vec!["A".to_string(), "B".to_string()];
        assert!(unique_labels(&mut clean).is_empty());
    }
}
