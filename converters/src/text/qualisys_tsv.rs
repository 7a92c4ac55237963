//! Qualisys QTM TSV export (3D data).
//!
//! `KEY<TAB>values` header lines (`NO_OF_FRAMES`, `FREQUENCY`, `MARKER_NAMES`, …) up to the
//! `Frame<TAB>Time<TAB><m> X…` column row or, in the old layout, the first numeric row (then rows
//! hold coordinates only). Coordinates are mm (QTM 3D exports; the file does not say).

use std::path::Path;

use crate::error::{CaptureError, ParseError, Place};
use crate::marker::{LengthUnit, MarkerMotion};
use crate::text::{
    check_time_increases, coordinate, drop_cut_row, lines, number, push_triples, read_text,
    usable_rate,
};

/// Read a QTM TSV file.
///
/// # Examples
/// ```
/// let tsv = "NO_OF_FRAMES\t2\nFREQUENCY\t100\nMARKER_NAMES\tHead\tToe\n\
/// Frame\tTime\tHead X\tHead Y\tHead Z\tToe X\tToe Y\tToe Z\n\
/// 1\t0.000\t1\t2\t3\t4\t5\t6\n2\t0.010\t1\t2\t3\t\t\t\n";
/// let m = mmm_converters::text::qualisys_tsv::parse(tsv).unwrap();
/// assert_eq!(m.labels, ["Head", "Toe"]);
/// assert_eq!(m.position(0, 1), Some([4.0, 5.0, 6.0]));
/// assert_eq!(m.position(1, 1), None);
/// ```
pub fn read(path: &Path) -> Result<MarkerMotion, CaptureError> {
    parse(&read_text(path)?).map_err(|e| e.in_file(path))
}

/// True when the first line starts a QTM TSV export.
pub fn sniff(first_line: &str) -> bool {
    let l = first_line.trim_start_matches('\u{feff}');
    l.starts_with("NO_OF_FRAMES") || l.starts_with("FILE_VERSION")
}

/// Parse QTM TSV text (see [`read`]).
pub fn parse(text: &str) -> Result<MarkerMotion, ParseError> {
    let all: Vec<(usize, &str)> = lines(text).collect();
    if !all.first().is_some_and(|(_, l)| sniff(l)) {
        return Err(ParseError::new(
            Place::Line(1),
            "not a QTM TSV file: line 1 is not NO_OF_FRAMES or FILE_VERSION",
        ));
    }
    let mut meta: Vec<(&str, Vec<&str>)> = Vec::new();
    let mut k = 0;
    while k < all.len() {
        let cells: Vec<&str> = all[k].1.split('\t').collect();
        let key = cells[0].trim();
        if key.is_empty() || key == "Frame" || number(key).is_some() {
            break;
        }
        meta.push((key, cells[1..].to_vec()));
        k += 1;
    }
    let get = |key: &str| {
        meta.iter()
            .find(|(k, _)| *k == key)
            .map(|(_, v)| v.as_slice())
    };
    let labels: Vec<String> = get("MARKER_NAMES")
        .unwrap_or(&[])
        .iter()
        .map(|s| s.trim())
        .filter(|s| !s.is_empty())
        .map(str::to_string)
        .collect();
    let rate_hz = get("FREQUENCY")
        .and_then(|v| v.first().copied())
        .and_then(number)
        .unwrap_or(0.0);
    let has_columns = all.get(k).is_some_and(|(_, l)| l.starts_with("Frame"));
    let first = if has_columns { k + 1 } else { k };
    let n = labels.len();
    let declared = get("NO_OF_FRAMES")
        .and_then(|v| v.first().copied())
        .and_then(number)
        .filter(|n| *n >= 0.0)
        .map(|n| ("NO_OF_FRAMES", n as usize));
    let mut rows: Vec<(usize, &str)> = all
        .iter()
        .skip(first)
        .copied()
        .filter(|(_, l)| !l.trim().is_empty())
        .collect();
    let mut warnings = Vec::new();
    let from = if has_columns { 2 } else { 0 };
    let cells = |l: &str| l.split('\t').count();
    drop_cut_row(
        text,
        &mut rows,
        from + 3 * n,
        cells,
        declared,
        &mut warnings,
    );
    let (mut pos, mut present, mut times) = (Vec::new(), Vec::new(), Vec::new());
    for (line, l) in rows {
        let cells: Vec<&str> = l.split('\t').collect();
        let stated = match cells.get(1).filter(|_| has_columns) {
            Some(c) => coordinate(c, line, 2)?,
            None => None,
        };
        let time = match stated {
            Some(t) => t,
            None => times.len() as f64 / usable_rate(rate_hz, frequency_place(&all))?,
        };
        times.push(time);
        check_time_increases(&times, line)?;
        push_triples(&cells, from, n, line, &mut pos, &mut present)?;
    }
    let rows = super::Rows::new(times, pos, present);
    let units = (LengthUnit::Mm, None);
    Ok(super::marker_motion(labels, rate_hz, units, rows, warnings))
}

/// The line of `FREQUENCY` (for an error about the rate), else the file.
fn frequency_place(all: &[(usize, &str)]) -> Place {
    all.iter()
        .find(|(_, l)| l.starts_with("FREQUENCY"))
        .map_or(Place::File, |(n, _)| Place::Line(*n))
}
