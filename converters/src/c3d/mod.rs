//! C3D: reader (Intel, DEC, MIPS; integer and float) and writer (Intel float).
//!
//! - [`header`]: the 512-byte header block, header events.
//! - [`parameters`]: the group/parameter walk (any order, locked flags, all types and dimensions).
//! - [`data`]: frame layout and decoding; stride from header word 3, >65535 frames, every
//!   invalid-sample encoding seen in real files.
//! - [`write`](fn@write): an Intel float writer whose output reads back identically.
//!
//! The data section is streamed in 1 MiB chunks: a 1 GB file needs its decoded size in memory, not
//! the file plus the decoded data.

pub mod data;
pub mod header;
pub mod parameters;
pub mod processor;
pub mod write;

use std::fs::File;
use std::io::{BufReader, Cursor, Read, Seek, SeekFrom};
use std::path::Path;

use crate::error::{CaptureError, ParseError, Place};
use crate::marker::{Analog, Event, LengthUnit, MarkerMotion, PointKind, Positions};
pub use data::Layout;
pub use header::Header;
pub use parameters::{DataType, Group, Parameter, Parameters};
pub use processor::Processor;
pub use write::{write, write_path, MAX_EVENTS};

/// How point coordinates are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Storage {
    /// 16-bit integers times `POINT:SCALE`.
    Int,
    /// 32-bit floats (`POINT:SCALE` negative).
    Float,
}

impl Storage {
    /// `int` or `float`.
    pub fn as_str(self) -> &'static str {
        match self {
            Storage::Int => "int",
            Storage::Float => "float",
        }
    }
}

/// A whole C3D file: the raw header and parameters plus the decoded motion.
#[derive(Debug, Clone, PartialEq)]
pub struct C3d {
    /// The processor type: byte order and float format.
    pub processor: Processor,
    /// How point coordinates are stored.
    pub storage: Storage,
    /// The header block as stored.
    pub header: Header,
    /// Every group and parameter.
    pub parameters: Parameters,
    /// The data section's layout as worked out from header, parameters and file size.
    pub layout: Layout,
    /// Points (file units), analog channels and events.
    pub markers: MarkerMotion,
    /// Number of zero bytes before the header (some Vicon files have them).
    pub leading_zeros: u64,
}

/// Why a read stopped: a real I/O failure, or malformed content.
#[derive(Debug)]
pub(crate) enum Failure {
    Io(std::io::Error),
    Parse(ParseError),
}

impl From<ParseError> for Failure {
    fn from(e: ParseError) -> Self {
        Failure::Parse(e)
    }
}

/// Read a C3D file.
///
/// # Examples
/// ```
/// use mmm_converters::c3d;
/// // Write a one-marker, two-frame file and read it back.
/// let mut m = mmm_converters::MarkerMotion::default();
/// m.labels = vec!["LASI".into()];
/// m.kinds = vec![mmm_converters::PointKind::Marker];
/// m.rate_hz = 100.0;
/// m.frames = 2;
/// m.positions = mmm_converters::Positions::F32(vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
/// m.present = vec![true, false];
/// let dir = std::env::temp_dir().join(format!("mmm-c3d-doctest-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let path = dir.join("two.c3d");
/// c3d::write_path(&m, &path).unwrap();
/// let back = c3d::read(&path).unwrap();
/// assert_eq!(back.markers.labels, ["LASI"]);
/// assert_eq!(back.markers.position(0, 0), Some([1.0, 2.0, 3.0]));
/// assert_eq!(back.markers.position(1, 0), None);
/// # std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn read(path: &Path) -> Result<C3d, CaptureError> {
    let file = File::open(path).map_err(|e| CaptureError::io(path, e))?;
    let len = file
        .metadata()
        .map_err(|e| CaptureError::io(path, e))?
        .len();
    from_reader(BufReader::with_capacity(1 << 16, file), len).map_err(|f| match f {
        Failure::Io(e) => CaptureError::io(path, e),
        Failure::Parse(e) => e.in_file(path),
    })
}

/// Parse C3D bytes held in memory.
pub fn from_bytes(bytes: &[u8]) -> Result<C3d, ParseError> {
    from_reader(Cursor::new(bytes), bytes.len() as u64).map_err(|f| match f {
        Failure::Io(e) => ParseError::new(Place::File, e.to_string()),
        Failure::Parse(e) => e,
    })
}

/// Read `len` bytes worth of C3D from `r`: header and parameters into memory, then the data
/// section streamed.
pub(crate) fn from_reader<R: Read + Seek>(mut r: R, len: u64) -> Result<C3d, Failure> {
    let base = skip_leading_zeros(&mut r, len)?;
    let head = read_at(&mut r, base, 512, len, "header")?;
    if head[1] != 0x50 {
        let what = format!("not a C3D file: byte 2 is 0x{:02x}, expected 0x50", head[1]);
        return Err(ParseError::new(Place::Byte(base + 1), what).into());
    }
    if head[0] == 0 {
        return Err(
            ParseError::new(Place::Byte(base), "parameter section block number is 0").into(),
        );
    }
    let pstart = base + (u64::from(head[0]) - 1) * 512;
    let phead = read_at(&mut r, pstart, 4, len, "parameter section header")?;
    let processor = Processor::from_byte(phead[3]).ok_or_else(|| {
        ParseError::new(
            Place::Byte(pstart + 3),
            format!(
                "unknown processor type {} (expected 84, 85 or 86)",
                phead[3]
            ),
        )
    })?;
    let header = Header::parse(&head, processor)?;
    let section = parameter_section_len(&header, phead[2], base, pstart, len);
    let pbytes = read_at(&mut r, pstart, section, len, "parameter section")?;
    let parameters = Parameters::parse(&pbytes, pstart, processor)?;
    let mut layout = Layout::new(&header, &parameters, base, len)?;
    let tail = layout.padding_frames();
    if tail > 0 {
        let at = layout.data_offset + ((layout.frames - tail) * layout.stride) as u64;
        let bytes = read_at(&mut r, at, tail * layout.stride, len, "data section")?;
        layout.trim_padding(&bytes, len);
    }
    r.seek(SeekFrom::Start(layout.data_offset))
        .map_err(Failure::Io)?;
    let decoded = data::decode(&mut r, &layout, processor)?;
    let mut markers = motion(&header, &parameters, &layout, decoded)?;
    // One list of what the reader noticed: how the layout was read first.
    markers
        .warnings
        .splice(0..0, std::mem::take(&mut layout.warnings));
    let storage = if header.is_float() {
        Storage::Float
    } else {
        Storage::Int
    };
    Ok(C3d {
        processor,
        storage,
        header,
        parameters,
        layout,
        markers,
        leading_zeros: base,
    })
}

/// Bytes of the parameter section to read: its declared block count, or up to the data start
/// when that is larger (some writers under-declare), at most the 255 blocks the format allows.
fn parameter_section_len(h: &Header, blocks: u8, base: u64, pstart: u64, len: u64) -> usize {
    let declared = u64::from(blocks.max(1)) * 512;
    let data =
        (base + u64::from(h.data_start_block).saturating_sub(1) * 512).saturating_sub(pstart);
    let want = declared.max(data).min(255 * 512);
    want.min(len.saturating_sub(pstart)) as usize
}

fn read_at<R: Read + Seek>(
    r: &mut R,
    at: u64,
    n: usize,
    len: u64,
    what: &str,
) -> Result<Vec<u8>, Failure> {
    if at.saturating_add(n as u64) > len {
        let msg = format!("file ends at byte {len}, inside the {what} ({n} bytes from byte {at})");
        return Err(ParseError::new(Place::Byte(at), msg).into());
    }
    r.seek(SeekFrom::Start(at)).map_err(Failure::Io)?;
    let mut buf = vec![0; n];
    r.read_exact(&mut buf).map_err(Failure::Io)?;
    Ok(buf)
}

/// Offset of the first non-zero byte within the first 64 KiB.
fn skip_leading_zeros<R: Read + Seek>(r: &mut R, len: u64) -> Result<u64, Failure> {
    if len < 512 {
        return Err(ParseError::new(
            Place::File,
            format!("{len} bytes: too short for a C3D header"),
        )
        .into());
    }
    let probe = read_at(r, 0, len.min(1 << 16) as usize, len, "header")?;
    match probe.iter().position(|&b| b != 0) {
        Some(i) => Ok(i as u64),
        None => Err(ParseError::new(Place::File, "the first 64 KiB are all zero bytes").into()),
    }
}

/// Assemble the marker motion from the decoded samples and the parameters.
fn motion(
    h: &Header,
    p: &Parameters,
    lay: &Layout,
    d: data::Decoded,
) -> Result<MarkerMotion, ParseError> {
    let mut warnings = Vec::new();
    let mut labels = p.strings_continued("POINT", "LABELS");
    labels.resize(lay.points, String::new());
    name_unlabelled(&mut labels, &mut warnings);
    let kinds = point_kinds(p, &labels);
    let units_stored = p.get("POINT", "UNITS").map(Parameter::string);
    let units = LengthUnit::from_stored(units_stored.as_deref())
        .map_err(|what| ParseError::new(parameter("POINT", "UNITS"), what))?;
    let rate_hz = point_rate(h, p, &mut warnings)?;
    Ok(MarkerMotion {
        labels,
        kinds,
        rate_hz,
        units,
        units_stored,
        frames: lay.frames,
        positions: Positions::F32(d.positions),
        present: d.present,
        residuals: Some(d.residuals),
        times_s: None,
        analog: analog(p, lay, rate_hz, d.analog),
        events: events(h, p, rate_hz),
        first_frame: Some(data::trial_start_frame(p).unwrap_or(h.first_frame.max(1) as u64)),
        warnings,
        subject_height_m: subject_height_m(p),
        subject_mass_kg: subject_mass_kg(p),
    })
}

fn parameter(group: &str, name: &str) -> Place {
    Place::Parameter {
        group: group.into(),
        name: name.into(),
    }
}

/// The point rate: every frame's time is `index / rate`, so 0, negative or NaN would make them
/// all 0, infinite or NaN. POINT:RATE wins; the header's rate stands in for a bad one.
fn point_rate(
    h: &Header,
    p: &Parameters,
    warnings: &mut Vec<mmm::Warning>,
) -> Result<f64, ParseError> {
    let usable = |r: f64| r.is_finite() && r > 0.0;
    let header = f64::from(h.frame_rate);
    let Some(stated) = p.get("POINT", "RATE").and_then(|r| r.number()) else {
        return if usable(header) {
            Ok(header)
        } else {
            Err(ParseError::new(
                parameter("POINT", "RATE"),
                format!("missing, and the header frame rate {header} is not a positive number"),
            ))
        };
    };
    if usable(stated) {
        return Ok(stated);
    }
    if usable(header) {
        warnings.push(mmm::Warning::new(
            mmm::WarningKind::Guessed,
            format!(
            "POINT:RATE {stated} is not a positive number: using the header frame rate {header} Hz"
        ),
        ));
        return Ok(header);
    }
    Err(ParseError::new(
        parameter("POINT", "RATE"),
        format!("{stated} is not a positive frame rate (and the header's {header} is no better)"),
    ))
}

/// Points without a label (POINT:LABELS missing, short or blank) get `M001`-style names by
/// position, made unique against the stored labels, and a warning: a motion needs a name per
/// marker. Repeated labels are kept as stored (real files repeat them; the oracle readers too).
fn name_unlabelled(labels: &mut [String], warnings: &mut Vec<mmm::Warning>) {
    let mut taken: std::collections::HashSet<String> = labels.iter().cloned().collect();
    let mut unnamed = 0;
    for (i, label) in labels.iter_mut().enumerate() {
        if !label.is_empty() {
            continue;
        }
        unnamed += 1;
        let base = format!("M{:03}", i + 1);
        let mut candidate = base.clone();
        let mut k = 1;
        while taken.contains(&candidate) {
            k += 1;
            candidate = format!("{base}#{k}");
        }
        taken.insert(candidate.clone());
        *label = candidate;
    }
    if unnamed > 0 {
        warnings.push(mmm::Warning::new(
            mmm::WarningKind::Guessed,
            format!("{unnamed} points have no label in POINT:LABELS: named M001-style by position"),
        ));
    }
}

fn analog(p: &Parameters, lay: &Layout, point_rate: f64, values: Vec<f32>) -> Analog {
    if lay.channels == 0 {
        return Analog::default();
    }
    let mut labels = p.strings_continued("ANALOG", "LABELS");
    labels.resize(lay.channels, String::new());
    let mut units = p.strings_continued("ANALOG", "UNITS");
    units.resize(lay.channels, String::new());
    let rate_hz = p
        .get("ANALOG", "RATE")
        .and_then(|r| r.number())
        .filter(|r| *r > 0.0)
        .unwrap_or(point_rate * lay.samples_per_frame as f64);
    Analog {
        labels,
        units,
        rate_hz,
        samples_per_frame: lay.samples_per_frame,
        values,
    }
}

/// Model outputs are listed by label in `POINT:ANGLES`, `FORCES`, … (with or without the
/// subject prefix); everything else is a marker.
fn point_kinds(p: &Parameters, labels: &[String]) -> Vec<PointKind> {
    let lists = [
        ("ANGLES", PointKind::Angle),
        ("FORCES", PointKind::Force),
        ("MOMENTS", PointKind::Moment),
        ("POWERS", PointKind::Power),
        ("SCALARS", PointKind::Scalar),
        ("REACTIONS", PointKind::Reaction),
        ("MODELED_MARKERS", PointKind::ModeledMarker),
    ]
    .map(|(name, kind)| (p.strings_continued("POINT", name), kind));
    labels
        .iter()
        .map(|l| {
            let bare = MarkerMotion::strip_prefix(l);
            lists
                .iter()
                .find(|(list, _)| list.iter().any(|e| !e.is_empty() && (e == l || e == bare)))
                .map_or(PointKind::Marker, |(_, k)| *k)
        })
        .collect()
}

/// The events of the header, the `EVENT` group (times stored as `[minutes, seconds]`) or, when
/// there is no `EVENT` group, the non-standard `EVENTS` group (BKIN Dexterit-E; BTK reads it
/// too, with a warning), each listed once: an event of the same label within half a frame of one
/// already listed is the same event (Vicon writes them to the header and the group), the group's
/// copy kept for its context, subject and icon. Sorted by time (stable).
fn events(h: &Header, p: &Parameters, rate_hz: f64) -> Vec<Event> {
    let group = if p.has_group("EVENT") || !p.has_group("EVENTS") {
        "EVENT"
    } else {
        "EVENTS"
    };
    let used = p
        .get(group, "USED")
        .and_then(|u| u.count_value())
        .filter(|u| u.is_finite() && *u >= 0.0)
        .unwrap_or(0.0) as usize;
    let labels = p.strings_continued(group, "LABELS");
    let contexts = p.strings_continued(group, "CONTEXTS");
    let subjects = p.strings_continued(group, "SUBJECTS");
    let icons = p
        .get(group, "ICON_IDS")
        .map(Parameter::numbers)
        .unwrap_or_default();
    let times = p
        .get(group, "TIMES")
        .map(Parameter::numbers)
        .unwrap_or_default();
    let mut out: Vec<Event> = (0..used.min(times.len() / 2))
        .map(|i| Event {
            label: labels.get(i).cloned().unwrap_or_default(),
            context: contexts.get(i).cloned().unwrap_or_default(),
            time_s: 60.0 * times[2 * i] + as_written(times[2 * i + 1]),
            subject: subjects.get(i).cloned().unwrap_or_default(),
            icon_id: icons
                .get(i)
                .filter(|v| v.is_finite() && v.fract() == 0.0 && v.abs() < 1e9)
                .map(|&v| v as i32),
        })
        .collect();
    let half_frame = 0.5 / rate_hz;
    for e in &h.events {
        let known = out
            .iter()
            .any(|o| same_label(&o.label, &e.label) && (o.time_s - e.time_s).abs() <= half_frame);
        if !known {
            out.push(Event {
                time_s: as_written(e.time_s),
                ..e.clone()
            });
        }
    }
    out.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    out
}

/// The decimal a 32-bit time was written as (1.53, not 1.5299999713897705): the shortest text
/// that reads back to the same `f32`.
fn as_written(seconds_f32: f64) -> f64 {
    let stored = seconds_f32 as f32;
    stored.to_string().parse().unwrap_or(seconds_f32)
}

/// A header label (at most 4 characters) names the group's event when equal, or when it is the
/// group label cut to 4 characters (`Foot` for `Foot Strike`).
fn same_label(group: &str, header: &str) -> bool {
    group == header || (header.chars().count() == 4 && group.starts_with(header))
}

/// The first of `names` in `group` that holds a finite number.
fn subject_number(p: &Parameters, group: &str, names: &[&str]) -> Option<f64> {
    names
        .iter()
        .find_map(|n| p.get(group, n).and_then(|v| v.number()))
        .filter(|v| v.is_finite() && *v > 0.0)
}

/// Body height in m: Vicon stores `PROCESSING:Height` in mm; `SUBJECTS:HEIGHT` is taken as m
/// when below 3, else mm. Heights outside 0.3–3 m are not a body height (a blank 0 is common).
fn subject_height_m(p: &Parameters) -> Option<f64> {
    let height = subject_number(p, "PROCESSING", &["HEIGHT"])
        .map(|mm| mm / 1000.0)
        .or_else(|| {
            subject_number(p, "SUBJECTS", &["HEIGHT"]).map(|h| if h < 3.0 { h } else { h / 1000.0 })
        })?;
    (0.3..=3.0).contains(&height).then_some(height)
}

/// Body mass in kg (`PROCESSING:Bodymass`, else `SUBJECTS:MASS` / `WEIGHT` / `BODYMASS`),
/// within 1–500 kg.
fn subject_mass_kg(p: &Parameters) -> Option<f64> {
    let mass = subject_number(p, "PROCESSING", &["BODYMASS"])
        .or_else(|| subject_number(p, "SUBJECTS", &["MASS", "WEIGHT", "BODYMASS"]))?;
    (1.0..=500.0).contains(&mass).then_some(mass)
}

#[cfg(test)]
mod tests;
