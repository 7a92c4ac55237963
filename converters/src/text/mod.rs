//! Text capture formats: OpenSim TRC, Vicon Nexus CSV, Qualisys TSV, OptiTrack Motive CSV, a
//! generic wide CSV with a column map, and the KTH handover CSV preset.
//!
//! All of them are read whole into memory (text exports are small) and parsed line by line; a cell
//! that is empty or `NaN` makes its marker sample missing; any other cell that is not a number
//! is an error naming its line and column.

pub mod generic_csv;
pub mod kth;
pub mod motive_csv;
pub mod qualisys_tsv;
pub mod vicon_csv;

use std::path::Path;

use crate::error::{CaptureError, ParseError, Place};
use crate::marker::{LengthUnit, MarkerMotion, PointKind, Positions};

/// Read a text file, naming it in the error. Invalid UTF-8 is replaced rather than refused:
/// labels in old exports are Latin-1 and the numbers are ASCII either way.
pub(crate) fn read_text(path: &Path) -> Result<String, CaptureError> {
    let bytes = std::fs::read(path).map_err(|e| CaptureError::io(path, e))?;
    Ok(match String::from_utf8(bytes) {
        Ok(s) => s,
        Err(e) => String::from_utf8_lossy(e.as_bytes()).into_owned(),
    })
}

/// Lines without their `\n` / `\r\n`, numbered from 1.
pub(crate) fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    text.split('\n')
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .enumerate()
        .map(|(i, l)| (i + 1, l))
}

/// A cell as a finite number; `None` for empty, `NaN`, infinite or non-numeric cells.
pub(crate) fn number(cell: &str) -> Option<f64> {
    let v: f64 = cell.trim().parse().ok()?;
    v.is_finite().then_some(v)
}

/// A cell that must be a finite number, else an error at its line and column (both 1-based).
pub(crate) fn required_number(cell: &str, line: usize, column: usize) -> Result<f64, ParseError> {
    match cell.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(ParseError::new(
            Place::Cell { line, column },
            format!("expected a finite number, found {:?}", shorten(cell.trim())),
        )),
    }
}

/// A coordinate cell: `None` for a missing sample (an empty cell, or `NaN` as exporters write
/// one), the number when finite; anything else (`abc`, `inf`, `1e999`) is an error at its line
/// and column, not a silently missing sample.
pub(crate) fn coordinate(
    cell: &str,
    line: usize,
    column: usize,
) -> Result<Option<f64>, ParseError> {
    let t = cell.trim();
    if t.is_empty() || t.eq_ignore_ascii_case("nan") || t.eq_ignore_ascii_case("-nan") {
        return Ok(None);
    }
    required_number(t, line, column).map(Some)
}

fn shorten(s: &str) -> String {
    s.chars().take(40).collect()
}

/// Collect one data row (text line `line`) of marker triples starting at column `first`
/// (0-based): a sample is missing when any of its cells is empty or `NaN`; other non-numbers are
/// errors. Short rows pad with missing samples.
pub(crate) fn push_triples(
    cells: &[&str],
    first: usize,
    points: usize,
    line: usize,
    positions: &mut Vec<[f64; 3]>,
    present: &mut Vec<bool>,
) -> Result<(), ParseError> {
    for p in 0..points {
        let c = first + 3 * p;
        let mut xyz = [None; 3];
        for (a, v) in xyz.iter_mut().enumerate() {
            if let Some(cell) = cells.get(c + a) {
                *v = coordinate(cell, line, c + a + 1)?;
            }
        }
        push_sample(positions, present, xyz);
    }
    Ok(())
}

/// Append one sample: its position when all three coordinates were read, else a missing mark.
pub(crate) fn push_sample(
    positions: &mut Vec<[f64; 3]>,
    present: &mut Vec<bool>,
    xyz: [Option<f64>; 3],
) {
    match xyz {
        [Some(x), Some(y), Some(z)] => {
            positions.push([x, y, z]);
            present.push(true);
        }
        _ => {
            positions.push([0.0; 3]);
            present.push(false);
        }
    }
}

/// Samples read row by row: one time per frame (s); positions (file units) and presence,
/// frames × markers.
pub(crate) struct Rows {
    pub(crate) times: Vec<f64>,
    pub(crate) pos: Vec<[f64; 3]>,
    pub(crate) present: Vec<bool>,
}

impl Rows {
    pub(crate) fn new(times: Vec<f64>, pos: Vec<[f64; 3]>, present: Vec<bool>) -> Rows {
        Rows {
            times,
            pos,
            present,
        }
    }
}

/// The marker motion of a text format: every point a marker, times from the file.
pub(crate) fn marker_motion(
    labels: Vec<String>,
    rate_hz: f64,
    (units, units_stored): (LengthUnit, Option<String>),
    rows: Rows,
    warnings: Vec<mmm::Warning>,
) -> MarkerMotion {
    MarkerMotion {
        kinds: vec![PointKind::Marker; labels.len()],
        labels,
        rate_hz,
        units,
        units_stored,
        frames: rows.times.len(),
        positions: Positions::F64(rows.pos),
        present: rows.present,
        times_s: Some(rows.times),
        warnings,
        ..MarkerMotion::default()
    }
}

/// Drop the last data row when the file was cut inside it, so that a cut-off number (`-8` of
/// `-87.5`) is never read as data; and warn when the file holds fewer frames than it declares.
///
/// The last row is cut when the text ends inside it (no line break after it) and it has fewer cells
/// than the row before it (or than `full` when it is the only one), or when `declared` frames
/// (TRC `NumFrames`, QTM `NO_OF_FRAMES`) are more than the rows present. `rows` are the data rows
/// as (line number, text); `cells` counts a row's cells.
pub(crate) fn drop_cut_row(
    text: &str,
    rows: &mut Vec<(usize, &str)>,
    full: usize,
    cells: impl Fn(&str) -> usize,
    declared: Option<(&str, usize)>,
    warnings: &mut Vec<mmm::Warning>,
) {
    let short_of_declared = declared.is_some_and(|(_, n)| n > rows.len());
    if let Some(&(line, last)) = rows.last() {
        let before = rows.len().checked_sub(2).map_or(full, |i| cells(rows[i].1));
        // The row runs to the very end of the text: no line break after it.
        let end = last.as_ptr() as usize + last.len();
        let unterminated = end == text.as_ptr() as usize + text.len();
        if unterminated && (cells(last) < before || short_of_declared) {
            rows.pop();
            warnings.push(mmm::Warning::new(
                mmm::WarningKind::Truncated,
                format!("line {line}: the last row is cut off (the file ends inside it): dropped"),
            ));
        }
    }
    if let Some((name, n)) = declared.filter(|&(_, n)| n > rows.len()) {
        warnings.push(mmm::Warning::new(
            mmm::WarningKind::Truncated,
            format!(
                "{name} declares {n} frames but the file holds {}: it is truncated",
                rows.len()
            ),
        ));
    }
}

/// Times must increase: a time column going backwards (or standing still) is an error at its
/// line. `times` are the times read so far, the last one being that of `line`.
pub(crate) fn check_time_increases(times: &[f64], line: usize) -> Result<(), ParseError> {
    if let [.., before, now] = times {
        if now <= before {
            return Err(ParseError::new(
                Place::Line(line),
                format!("time {now} s does not increase after {before} s"),
            ));
        }
    }
    Ok(())
}

/// The time of frame `f` from a frame rate, for formats without a time column; a rate that is not
/// a positive number is an error at `place` (its times would all be 0, infinite or NaN).
pub(crate) fn usable_rate(rate_hz: f64, place: Place) -> Result<f64, ParseError> {
    if rate_hz.is_finite() && rate_hz > 0.0 {
        Ok(rate_hz)
    } else {
        Err(ParseError::new(
            place,
            format!("frame rate {rate_hz} is not a positive number of frames per second"),
        ))
    }
}

/// A rate that is an integer up to rounding noise (`23.99999999` from a time column) is that integer.
pub(crate) fn tidy_rate(r: f64) -> f64 {
    if (r - r.round()).abs() < 1e-6 * r.max(1.0) {
        r.round()
    } else {
        r
    }
}

#[cfg(test)]
mod tests;
