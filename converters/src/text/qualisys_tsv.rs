//! Qualisys QTM TSV export (3D data).
//!
//! `KEY<TAB>values` header lines (`NO_OF_FRAMES`, `FREQUENCY`, `MARKER_NAMES`, …) up to the
//! `Frame<TAB>Time<TAB><m> X…` column row or, in the old layout, the first numeric row (then rows
//! hold coordinates only). Coordinates are mm (QTM 3D exports; the file does not say).

use std::path::Path;

use crate::error::{CaptureError, ParseError, Place};
use crate::marker::{LengthUnit, MarkerMotion, PointKind, Positions};
use crate::text::{lines, number, push_triples, read_text};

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
    let (mut pos, mut present, mut times) = (Vec::new(), Vec::new(), Vec::new());
    for (_, line) in all.iter().skip(first) {
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split('\t').collect();
        let f = times.len();
        let fallback = if rate_hz > 0.0 {
            f as f64 / rate_hz
        } else {
            f64::NAN
        };
        let (t, from) = if has_columns {
            (cells.get(1).and_then(|c| number(c)), 2)
        } else {
            (None, 0)
        };
        times.push(t.unwrap_or(fallback));
        push_triples(&cells, from, n, &mut pos, &mut present);
    }
    Ok(MarkerMotion {
        kinds: vec![PointKind::Marker; n],
        labels,
        rate_hz,
        units: LengthUnit::Mm,
        units_stored: None,
        frames: times.len(),
        positions: Positions::F64(pos),
        present,
        times_s: Some(times),
        ..MarkerMotion::default()
    })
}
