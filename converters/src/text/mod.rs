//! Text capture formats: OpenSim TRC, Vicon Nexus CSV, Qualisys TSV, OptiTrack Motive CSV, a
//! generic wide CSV with a column map, and the KTH handover CSV preset.
//!
//! All of them are read whole into memory (text exports are small) and parsed line by line; a cell
//! that is empty, `NaN` or not a number makes its marker sample missing.

pub mod generic_csv;
pub mod kth;
pub mod motive_csv;
pub mod qualisys_tsv;
pub mod vicon_csv;

use std::path::Path;

use crate::error::{CaptureError, ParseError, Place};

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

/// A cell that must be a number, else an error at its line and column (both 1-based).
pub(crate) fn required_number(cell: &str, line: usize, column: usize) -> Result<f64, ParseError> {
    cell.trim().parse::<f64>().map_err(|_| {
        ParseError::new(
            Place::Cell { line, column },
            format!("expected a number, found {:?}", cell.trim()),
        )
    })
}

/// Collect one data row of marker triples starting at column `first` (0-based): each triple is a
/// sample, missing when any of its cells is not a finite number. Short rows pad with missing samples.
pub(crate) fn push_triples(
    cells: &[&str],
    first: usize,
    points: usize,
    positions: &mut Vec<[f64; 3]>,
    present: &mut Vec<bool>,
) {
    for p in 0..points {
        let c = first + 3 * p;
        let xyz = [c, c + 1, c + 2].map(|i| cells.get(i).and_then(|s| number(s)));
        push_sample(positions, present, xyz);
    }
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

/// A rate that is an integer up to rounding noise (`23.99999999` from a time column) is that integer.
pub(crate) fn tidy_rate(r: f64) -> f64 {
    if (r - r.round()).abs() < 1e-6 * r.max(1.0) {
        r.round()
    } else {
        r
    }
}
