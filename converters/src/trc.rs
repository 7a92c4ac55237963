//! OpenSim TRC (`PathFileType 4 (X/Y/Z)`), tab-, comma- or whitespace-separated.
//!
//! Line 1 names the format; lines 2–3 are header keys and values (`DataRate`, `NumMarkers`,
//! `Units`, …); line 4 has one label per X/Y/Z column triple after `Frame#` and `Time`; line 5 the
//! `X1 Y1 Z1` row; data from line 6 on. An empty, `NaN` or non-numeric cell makes its sample missing;
//! short rows are padded with missing samples. `NumMarkers` wins over the number of labels (some
//! BTK files differ); a blank label becomes `M001`, `M002`, … by position.

use std::path::Path;

use crate::axes::Up;
use crate::error::{CaptureError, ParseError, Place};
use crate::marker::{LengthUnit, MarkerMotion, PointKind, Positions};
use crate::text::{
    check_time_increases, coordinate, drop_cut_row, lines, number, push_triples, read_text,
    usable_rate,
};

/// Read a TRC file.
///
/// # Examples
/// ```
/// let trc = "PathFileType\t4\t(X/Y/Z)\tdemo.trc\n\
/// DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n\
/// 100\t100\t2\t1\tm\n\
/// Frame#\tTime\tRHEE\t\t\n\
/// \t\tX1\tY1\tZ1\n\
/// 1\t0\t0.1\t0.2\t0.3\n\
/// 2\t0.01\t\t\t\n";
/// let m = mmm_converters::trc::parse(trc).unwrap();
/// assert_eq!((m.labels.as_slice(), m.frames, m.rate_hz), (&["RHEE".to_string()][..], 2, 100.0));
/// assert_eq!(m.position_mm(0, 0), Some([100.0, 200.0, 300.0]));
/// assert_eq!(m.position(1, 0), None);
/// ```
pub fn read(path: &Path) -> Result<MarkerMotion, CaptureError> {
    parse(&read_text(path)?).map_err(|e| e.in_file(path))
}

/// True when the first line names a TRC file.
pub fn sniff(first_line: &str) -> bool {
    first_line
        .trim_start_matches('\u{feff}')
        .starts_with("PathFileType")
}

/// Split a line as TRC writers do: tabs if any, else commas, else runs of whitespace.
fn split(line: &str) -> Vec<&str> {
    if line.contains('\t') {
        line.split('\t').collect()
    } else if line.contains(',') {
        line.split(',').collect()
    } else {
        line.split_whitespace().collect()
    }
}

/// Parse TRC text (see [`read`]).
pub fn parse(text: &str) -> Result<MarkerMotion, ParseError> {
    let all: Vec<(usize, &str)> = lines(text).collect();
    let count = all
        .iter()
        .rposition(|(_, l)| !l.trim().is_empty())
        .map_or(0, |i| i + 1);
    if !all.first().is_some_and(|(_, l)| sniff(l)) {
        return Err(ParseError::new(
            Place::Line(1),
            "not a TRC file: line 1 does not start with PathFileType",
        ));
    }
    if count < 5 {
        return Err(ParseError::new(
            Place::Line(count),
            format!("truncated TRC header ({count} lines, need 5)"),
        ));
    }
    let keys = split(all[1].1)
        .into_iter()
        .map(str::trim)
        .filter(|k| !k.is_empty());
    let vals = split(all[2].1)
        .into_iter()
        .map(str::trim)
        .filter(|v| !v.is_empty());
    let header: Vec<(&str, &str)> = keys.zip(vals).collect();
    let get = |k: &str| header.iter().find(|(key, _)| *key == k).map(|(_, v)| *v);
    let slots = label_slots(all[3].1);
    let n = marker_count(
        get("NumMarkers").and_then(number),
        slots.len(),
        &all[5.min(all.len())..],
    );
    let labels = (0..n)
        .map(|i| match slots.get(i) {
            Some(s) if !s.is_empty() => s.clone(),
            _ => format!("M{:03}", i + 1),
        })
        .collect::<Vec<_>>();
    let rate_hz = get("DataRate").and_then(number).unwrap_or(0.0);
    let units_stored = get("Units").map(str::to_string);
    let units = LengthUnit::from_stored(units_stored.as_deref())
        .map_err(|e| ParseError::new(Place::Line(3), e))?;
    let mut m = MarkerMotion {
        kinds: vec![PointKind::Marker; n],
        labels,
        rate_hz,
        units,
        units_stored,
        ..MarkerMotion::default()
    };
    let declared = get("NumFrames")
        .and_then(number)
        .filter(|n| *n >= 0.0)
        .map(|n| ("NumFrames", n as usize));
    data_rows(text, &all[5.min(all.len())..], declared, &mut m)?;
    Ok(m)
}

/// `NumMarkers` wins (BTK `Gait.trc` says 66 with 33 labels and 35 column triples), but never more
/// than twice what the labels or data columns show: a corrupt `NumMarkers` must not size buffers.
fn marker_count(declared: Option<f64>, slots: usize, rows: &[(usize, &str)]) -> usize {
    let widest = rows
        .iter()
        .map(|(_, l)| split(l).len().saturating_sub(2) / 3)
        .max()
        .unwrap_or(0);
    let seen = slots.max(widest);
    match declared {
        Some(v) if v >= 0.0 => (v as usize).min(2 * seen + 16),
        _ => slots,
    }
}

/// Labels of line 4: the first cell of each X/Y/Z triple after `Frame#` and `Time`, trimmed,
/// trailing blank slots dropped.
fn label_slots(line: &str) -> Vec<String> {
    let cells = split(line);
    let mut slots: Vec<String> = cells
        .iter()
        .skip(2)
        .step_by(3)
        .map(|c| c.trim().to_string())
        .collect();
    while slots.last().is_some_and(String::is_empty) {
        slots.pop();
    }
    slots
}

fn data_rows(
    text: &str,
    rows: &[(usize, &str)],
    declared: Option<(&str, usize)>,
    m: &mut MarkerMotion,
) -> Result<(), ParseError> {
    let n = m.points();
    let mut data: Vec<(usize, &str)> = rows
        .iter()
        .copied()
        .filter(|(_, line)| {
            !line.trim().is_empty() && split(line).first().is_some_and(|c| number(c).is_some())
        })
        .collect();
    drop_cut_row(
        text,
        &mut data,
        2 + 3 * n,
        |l| split(l).len(),
        declared,
        &mut m.warnings,
    );
    let (mut pos, mut present, mut times) = (Vec::new(), Vec::new(), Vec::new());
    for (line, text) in data {
        let cells = split(text);
        let time = match cells.get(1).map_or(Ok(None), |c| coordinate(c, line, 2))? {
            Some(t) => t,
            // No time cell: the frame's time from the rate, which must then be usable.
            None => times.len() as f64 / usable_rate(m.rate_hz, Place::Line(3))?,
        };
        times.push(time);
        check_time_increases(&times, line)?;
        push_triples(&cells, 2, n, line, &mut pos, &mut present)?;
    }
    check_rate(m.rate_hz, &times, &mut m.warnings);
    m.frames = times.len();
    m.positions = Positions::F64(pos);
    m.present = present;
    m.times_s = Some(times);
    Ok(())
}

/// `DataRate` against the `Time` column: frames keep the column's times, and a rate more than
/// 1 % off the column's (frames over its span, not a median step: times rounded to 3 decimals
/// step 0.002 and 0.003 at 400 Hz) is a `ScaleConflict` (one of the two is wrong; exporting by
/// rate would stretch the motion).
fn check_rate(rate_hz: f64, times: &[f64], warnings: &mut Vec<mmm::Warning>) {
    let column_hz = crate::marker::estimate_rate(times);
    if rate_hz <= 0.0 || times.len() < 3 || column_hz <= 0.0 {
        return;
    }
    if (column_hz - rate_hz).abs() > 0.01 * rate_hz {
        warnings.push(
            mmm::Warning::new(
                mmm::WarningKind::ScaleConflict,
                format!(
                    "DataRate is {rate_hz} Hz but the Time column steps at {} Hz: frames keep the column's times",
                    crate::text::tidy_rate((column_hz * 1000.0).round() / 1000.0)
                ),
            )
            .at("line 3"),
        );
    }
}

/// How [`write`](fn@write) lays out coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WriteOptions {
    /// The file's up axis. [`Up::Y`] (the default): OpenSim's frame, MMM `(x, y, z)` written as
    /// `(−x, z, y)`; [`Up::Z`]: MMM's own axes. [`crate::capture::read`] turns it back exactly.
    pub up: Up,
}

impl Default for WriteOptions {
    fn default() -> Self {
        WriteOptions { up: Up::Y }
    }
}

/// Write markers as TRC (`PathFileType 4`, tab-separated, mm), as OpenSim reads it: header lines
/// 2–3 (`DataRate … OrigNumFrames`), labels, `X1 Y1 Z1 …`, a blank line, then one row per frame
/// (`Frame#` 1-based, `Time` s). Missing samples are empty cells. `file_name` goes on line 1.
///
/// # Examples
/// ```
/// use mmm_converters::{trc, MarkerMotion, Positions};
/// let mut m = MarkerMotion::default();
/// m.labels = vec!["RHEE".into()];
/// m.rate_hz = 100.0;
/// m.frames = 2;
/// m.positions = Positions::F64(vec![[1.0, 2.0, 3.0], [0.0; 3]]);
/// m.present = vec![true, false];
/// let mut out = Vec::new();
/// let z_up = trc::WriteOptions { up: mmm_converters::axes::Up::Z };
/// trc::write(&m, "walk.trc", z_up, &mut out).unwrap();
/// let back = trc::parse(std::str::from_utf8(&out).unwrap()).unwrap();
/// assert_eq!((back.frames, back.labels.clone()), (2, m.labels.clone()));
/// assert_eq!(back.position_mm(0, 0), Some([1.0, 2.0, 3.0]));
/// assert_eq!(back.position_mm(1, 0), None);
/// ```
pub fn write(
    m: &MarkerMotion,
    file_name: &str,
    options: WriteOptions,
    w: &mut impl std::io::Write,
) -> std::io::Result<()> {
    let n = m.points();
    if m.positions.len() != m.frames * n || m.present.len() != m.frames * n {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "{} frames × {n} points but {} samples",
                m.frames,
                m.positions.len()
            ),
        ));
    }
    let rate = if m.rate_hz > 0.0 {
        m.rate_hz
    } else {
        crate::marker::estimate_rate(&(0..m.frames).map(|f| m.time_s(f)).collect::<Vec<_>>())
    };
    let clean = |s: &str| s.replace(['\t', '\n', '\r'], " ");
    let mut out = Vec::with_capacity(1 << 16);
    let mut text = format!(
        "PathFileType\t4\t(X/Y/Z)\t{}\n\
         DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n\
         {rate}\t{rate}\t{frames}\t{n}\tmm\t{rate}\t1\t{frames}\nFrame#\tTime",
        clean(file_name),
        frames = m.frames,
    );
    for l in &m.labels {
        text.push_str(&format!("\t{}\t\t", clean(l)));
    }
    text.push_str("\n\t");
    for k in 1..=n {
        text.push_str(&format!("\tX{k}\tY{k}\tZ{k}"));
    }
    text.push_str("\n\n");
    out.extend_from_slice(text.as_bytes());
    let c = options.up.from_mmm();
    for f in 0..m.frames {
        out.extend_from_slice(format!("{}\t", f + 1).as_bytes());
        mmm::xml::format_f64(&mut out, m.time_s(f));
        for p in 0..n {
            match m.position_mm(f, p) {
                Some(v) => {
                    let v = c * nalgebra::Vector3::from(v);
                    for x in v.iter() {
                        out.push(b'\t');
                        mmm::xml::format_f64(&mut out, *x);
                    }
                }
                None => out.extend_from_slice(b"\t\t\t"),
            }
        }
        out.push(b'\n');
        if out.len() > 1 << 16 {
            w.write_all(&out)?;
            out.clear();
        }
    }
    w.write_all(&out)
}
