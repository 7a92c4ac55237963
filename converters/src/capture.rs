//! [`read`] any supported capture file, detecting its format; what `mmm info` and `mmm convert`
//! print and write for it.

use std::io::{self, Read, Write};
use std::path::Path;

use serde_json::{json, Map, Value};

use crate::c3d::{self, Processor, Storage};
use crate::error::CaptureError;
use crate::marker::MarkerMotion;
use crate::text::{kth, motive_csv, qualisys_tsv, vicon_csv};
use crate::trc;

/// The format a capture was read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Format {
    C3d,
    Trc,
    ViconCsv,
    QualisysTsv,
    MotiveCsv,
    KthCsv,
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

/// A capture file read into memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Capture {
    pub format: Format,
    pub markers: MarkerMotion,
    /// C3D only: processor type and point storage.
    pub c3d: Option<(Processor, Storage)>,
}

/// Read a capture file: C3D, TRC, Vicon Nexus CSV, Qualisys TSV, Motive CSV or KTH handover CSV,
/// detected from the magic bytes and the first line (the extension only breaks ties).
///
/// # Examples
/// ```
/// # let dir = std::env::temp_dir().join(format!("mmm-capture-doctest-{}", std::process::id()));
/// # std::fs::create_dir_all(&dir).unwrap();
/// let path = dir.join("walk.trc");
/// std::fs::write(&path, "PathFileType\t4\t(X/Y/Z)\twalk.trc\nDataRate\tNumMarkers\tUnits\n\
/// 50\t1\tmm\nFrame#\tTime\tLHEE\t\t\n\t\tX1\tY1\tZ1\n1\t0\t1\t2\t3\n").unwrap();
/// let cap = mmm_converters::capture::read(&path).unwrap();
/// assert_eq!(cap.info_json()["format"], "trc");
/// let mut csv = Vec::new();
/// cap.write_markers_csv(&mut csv).unwrap();
/// assert_eq!(String::from_utf8(csv).unwrap(), "frame,time,LHEE_x,LHEE_y,LHEE_z\n0,0,1,2,3\n");
/// # std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn read(path: &Path) -> Result<Capture, CaptureError> {
    let head = head(path)?;
    match detect(&head, path) {
        Some(Format::C3d) => {
            let c = c3d::read(path)?;
            Ok(Capture {
                format: Format::C3d,
                c3d: Some((c.processor, c.storage)),
                markers: c.markers,
            })
        }
        Some(format) => {
            let markers = match format {
                Format::Trc => trc::read(path)?,
                Format::ViconCsv => vicon_csv::read(path)?,
                Format::QualisysTsv => qualisys_tsv::read(path)?,
                Format::MotiveCsv => motive_csv::read(path)?,
                Format::Bvh => crate::bvh::read_markers(path, Default::default())?.0,
                _ => kth::read_markers(path)?,
            };
            Ok(Capture {
                format,
                markers,
                c3d: None,
            })
        }
        None => Err(CaptureError::UnknownFormat {
            path: path.to_path_buf(),
            reason: unknown_reason(&head),
        }),
    }
}

/// Read a generic wide CSV through a TOML column map (see [`crate::text::generic_csv`]).
pub fn read_with_mapping(csv: &Path, mapping: &Path) -> Result<Capture, CaptureError> {
    let markers = crate::text::generic_csv::read(csv, mapping)?;
    Ok(Capture {
        format: Format::GenericCsv,
        markers,
        c3d: None,
    })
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
        return Ok(Capture {
            format,
            c3d: Some((c.processor, c.storage)),
            markers: c.markers,
        });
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
    Ok(Capture {
        format,
        markers,
        c3d: None,
    })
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
    /// The `mmm info CAPTURE --json` object: format, points, frames, rates, units, labels, point
    /// kinds, analog channels, C3D processor/storage, events. Fields that do not apply are omitted.
    pub fn info_json(&self) -> Value {
        let m = &self.markers;
        let mut o = Map::new();
        o.insert("format".into(), json!(self.format.as_str()));
        o.insert("points".into(), json!(m.points()));
        o.insert("frames".into(), json!(m.frames));
        o.insert("rate_hz".into(), json!(m.rate_hz));
        o.insert("units".into(), json!(m.units.as_str()));
        o.insert("labels".into(), json!(m.labels));
        o.insert(
            "point_kinds".into(),
            json!(m.kinds.iter().map(|k| k.as_str()).collect::<Vec<_>>()),
        );
        if self.format == Format::C3d || m.analog.channels() > 0 {
            o.insert("analog_channels".into(), json!(m.analog.channels()));
        }
        if m.analog.channels() > 0 {
            o.insert("analog_rate_hz".into(), json!(m.analog.rate_hz));
            o.insert("analog_labels".into(), json!(m.analog.labels));
        }
        if let Some((p, s)) = self.c3d {
            o.insert("processor".into(), json!(p.as_str()));
            o.insert("storage".into(), json!(s.as_str()));
        }
        if !m.events.is_empty() {
            let ev: Vec<Value> = m
                .events
                .iter()
                .map(|e| json!({"label": e.label, "time_s": e.time_s}))
                .collect();
            o.insert("events".into(), Value::Array(ev));
        }
        Value::Object(o)
    }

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
