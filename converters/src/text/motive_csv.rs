//! OptiTrack Motive CSV export (format 1.2x), marker positions only.
//!
//! Line 1: `Format Version,1.23,…,Export Frame Rate,120,…,Length Units,Millimeters,…` (key, value
//! pairs); then rows `,Type,…` (Marker / Rigid Body / Rigid Body Marker / Bone / Bone Marker),
//! `,Name,…`, `,ID,…`, optionally `,Parent,…`, `,,Position|Rotation|…`, and `Frame,Time (Seconds),X,Y,Z…`.
//! Written from the exporter's documentation and parser code: no real export was available.

use std::path::Path;

use crate::error::{CaptureError, ParseError, Place};
use crate::marker::{LengthUnit, MarkerMotion};
use crate::text::{
    check_time_increases, coordinate, drop_cut_row, lines, number, read_text, usable_rate,
};

/// Read the marker positions of a Motive CSV export.
///
/// # Examples
/// ```
/// let csv = "Format Version,1.23,Export Frame Rate,120.0,Length Units,Meters\n\n\
/// ,Type,Marker,Marker,Marker\n,Name,Hand,Hand,Hand\n,ID,1,1,1\n,,Position,Position,Position\n\
/// Frame,Time (Seconds),X,Y,Z\n0,0.0,0.1,0.2,0.3\n1,0.00833,,,\n";
/// let m = mmm_converters::text::motive_csv::parse(csv).unwrap();
/// assert_eq!(m.labels, ["Hand"]);
/// assert_eq!(m.position_mm(0, 0), Some([100.0, 200.0, 300.0]));
/// assert_eq!(m.position(1, 0), None);
/// ```
pub fn read(path: &Path) -> Result<MarkerMotion, CaptureError> {
    parse(&read_text(path)?).map_err(|e| e.in_file(path))
}

/// True when line 1 is a Motive export header.
pub fn sniff(first_line: &str) -> bool {
    first_line
        .trim_start_matches('\u{feff}')
        .starts_with("Format Version,")
}

const MARKER_TYPES: [&str; 3] = ["Marker", "Rigid Body Marker", "Bone Marker"];

/// Parse Motive CSV text (see [`read`]).
pub fn parse(text: &str) -> Result<MarkerMotion, ParseError> {
    let all: Vec<(usize, &str)> = lines(text).collect();
    let Some((_, top)) = all.first().filter(|(_, l)| sniff(l)) else {
        return Err(ParseError::new(
            Place::Line(1),
            "not a Motive CSV: line 1 does not start with `Format Version,`",
        ));
    };
    let top: Vec<&str> = top.split(',').collect();
    let meta = |k: &str| {
        top.chunks(2)
            .find(|c| c[0].trim() == k)
            .and_then(|c| c.get(1))
            .map(|v| v.trim())
    };
    let rate_hz = meta("Export Frame Rate")
        .or(meta("Capture Frame Rate"))
        .and_then(number)
        .unwrap_or(0.0);
    let units_stored = meta("Length Units").map(str::to_string);
    let units = LengthUnit::from_stored(units_stored.as_deref())
        .map_err(|e| ParseError::new(Place::Line(1), e))?;
    let mut rows: Vec<(&str, Vec<&str>)> = Vec::new();
    let Some(k) = all.iter().position(|(_, l)| l.starts_with("Frame")) else {
        return Err(ParseError::new(Place::File, "no `Frame,Time…` column row"));
    };
    for (_, l) in &all[1..k] {
        let c: Vec<&str> = l.split(',').collect();
        match (c.get(1).copied(), c.get(2).copied()) {
            (Some(t @ ("Type" | "Name" | "ID" | "Parent")), _) => rows.push((t, c)),
            (Some(""), Some(_)) => rows.push(("Kind", c)),
            _ => {}
        }
    }
    let row = |name: &str, j: usize| {
        rows.iter()
            .find(|(n, _)| *n == name)
            .and_then(|(_, r)| r.get(j).copied())
            .unwrap_or("")
    };
    let axis: Vec<&str> = all[k].1.split(',').collect();
    let cols: Vec<(String, usize)> = (2..axis.len())
        .filter(|&j| {
            row("Kind", j) == "Position"
                && MARKER_TYPES.contains(&row("Type", j))
                && axis[j].trim() == "X"
        })
        .map(|j| (row("Name", j).trim().to_string(), j))
        .collect();
    let mut rows: Vec<(usize, &str)> = all[k + 1..]
        .iter()
        .copied()
        .filter(|(_, l)| !l.trim().is_empty())
        .collect();
    let mut warnings = Vec::new();
    let cells = |l: &str| l.split(',').count();
    drop_cut_row(text, &mut rows, axis.len(), cells, None, &mut warnings);
    let (mut pos, mut present, mut times) = (Vec::new(), Vec::new(), Vec::new());
    for (line, l) in rows {
        let c: Vec<&str> = l.split(',').collect();
        let time = match c.get(1).map_or(Ok(None), |t| coordinate(t, line, 2))? {
            Some(t) => t,
            None => times.len() as f64 / usable_rate(rate_hz, Place::Line(1))?,
        };
        times.push(time);
        check_time_increases(&times, line)?;
        for (_, j) in &cols {
            let mut v = [None; 3];
            for (a, v) in v.iter_mut().enumerate() {
                if let Some(cell) = c.get(j + a) {
                    *v = coordinate(cell, line, j + a + 1)?;
                }
            }
            super::push_sample(&mut pos, &mut present, v);
        }
    }
    let labels = cols.into_iter().map(|(l, _)| l).collect();
    let rows = super::Rows::new(times, pos, present);
    let units = (units, units_stored);
    Ok(super::marker_motion(labels, rate_hz, units, rows, warnings))
}
