//! OpenSim TRC (`PathFileType 4 (X/Y/Z)`), tab-, comma- or whitespace-separated.
//!
//! Line 1 names the format; lines 2–3 are header keys and values (`DataRate`, `NumMarkers`,
//! `Units`, …); line 4 has one label per X/Y/Z column triple after `Frame#` and `Time`; line 5 the
//! `X1 Y1 Z1` row; data from line 6 on. An empty, `NaN` or non-numeric cell makes its sample missing;
//! short rows are padded with missing samples. `NumMarkers` wins over the number of labels (some
//! BTK files differ); a blank label becomes `M001`, `M002`, … by position.

use std::path::Path;

use crate::error::{CaptureError, ParseError, Place};
use crate::marker::{LengthUnit, MarkerMotion, PointKind, Positions};
use crate::text::{lines, number, push_triples, read_text};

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
    let units = units_stored
        .as_deref()
        .and_then(LengthUnit::parse)
        .unwrap_or_default();
    let mut m = MarkerMotion {
        kinds: vec![PointKind::Marker; n],
        labels,
        rate_hz,
        units,
        units_stored,
        ..MarkerMotion::default()
    };
    data_rows(&all[5.min(all.len())..], &mut m);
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

fn data_rows(rows: &[(usize, &str)], m: &mut MarkerMotion) {
    let n = m.points();
    let (mut pos, mut present, mut times) = (Vec::new(), Vec::new(), Vec::new());
    for (_, line) in rows {
        if line.trim().is_empty() {
            continue;
        }
        let cells = split(line);
        if cells.len() < 2 || number(cells[0]).is_none() {
            continue;
        }
        let f = times.len();
        times.push(number(cells[1]).unwrap_or(if m.rate_hz > 0.0 {
            f as f64 / m.rate_hz
        } else {
            f64::NAN
        }));
        push_triples(&cells, 2, n, &mut pos, &mut present);
    }
    m.frames = times.len();
    m.positions = Positions::F64(pos);
    m.present = present;
    m.times_s = Some(times);
}
