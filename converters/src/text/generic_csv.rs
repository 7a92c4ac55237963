//! A generic wide CSV (one row per frame, x/y/z columns per marker) read through a column map in
//! TOML, for exports no preset knows.
//!
//! ```toml
//! header_line = 1        # 1-based line holding the column names (0: no names, use numbers)
//! skip_lines = 1         # lines between the header and the data (e.g. a units row)
//! delimiter = ","        # default: tab if the header line has one, else ","
//! units = "m"            # mm (default), cm, m, in
//! time_column = "time"   # seconds; or give rate_hz instead
//! # rate_hz = 100
//!
//! [[marker]]
//! label = "RHand"
//! x = "x_RHand"          # a column name, or its 1-based number
//! y = "y_RHand"
//! z = "z_RHand"
//! ```

use std::path::Path;

use serde::Deserialize;

use crate::error::{CaptureError, ParseError, Place};
use crate::marker::{estimate_rate, LengthUnit, MarkerMotion, PointKind, Positions};
use crate::text::{coordinate, drop_cut_row, lines, number, read_text, tidy_rate};

/// A column given by name or by 1-based number.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum Column {
    /// The column's 1-based number (`z = 4`).
    Number(usize),
    /// The column's name in the header line, matched exactly after trimming (`x = "x_RHand"`).
    Name(String),
}

/// One marker of the map. Unknown keys are errors: a misspelt `lable` or `xx` must not be dropped.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerColumns {
    /// The marker's label in the motion; unique within the map.
    pub label: String,
    /// The column of its x coordinate.
    pub x: Column,
    /// The column of its y coordinate.
    pub y: Column,
    /// The column of its z coordinate.
    pub z: Column,
}

/// The column map (see the module docs).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mapping {
    /// The 1-based line holding the column names; 0: no header, columns only by number
    /// (default 1).
    #[serde(default = "one")]
    pub header_line: usize,
    /// Lines between the header and the data, e.g. a units row (default 0).
    #[serde(default)]
    pub skip_lines: usize,
    /// The cell separator (`tab` or `\t` for a tab); `None`: tab if the header line has one,
    /// else `,`.
    pub delimiter: Option<String>,
    /// Length unit of the coordinates (`mm`, `cm`, `m`, `in`); `None`: mm.
    pub units: Option<String>,
    /// The column of the frame times, seconds.
    pub time_column: Option<Column>,
    /// Frame rate, Hz (> 0); takes precedence over a rate estimated from `time_column`. With
    /// neither, the rate is 0 (unknown).
    pub rate_hz: Option<f64>,
    /// The `[[marker]]` entries, at least one.
    #[serde(rename = "marker", default)]
    pub markers: Vec<MarkerColumns>,
}

fn one() -> usize {
    1
}

impl Mapping {
    /// Parse a TOML column map.
    pub fn from_toml(text: &str) -> Result<Mapping, ParseError> {
        let m: Mapping = toml::from_str(text).map_err(|e| {
            let line = e.span().map_or(1, |s| {
                text[..s.start.min(text.len())].lines().count().max(1)
            });
            ParseError::new(Place::Line(line), format!("column map: {}", e.message()))
        })?;
        if m.markers.is_empty() {
            return Err(ParseError::new(
                Place::File,
                "column map has no [[marker]] entries",
            ));
        }
        if let Some(r) = m.rate_hz.filter(|r| !(r.is_finite() && *r > 0.0)) {
            return Err(ParseError::new(
                Place::File,
                format!("column map: rate_hz = {r} is not a positive number"),
            ));
        }
        let mut labels = std::collections::HashSet::new();
        if let Some(twice) = m.markers.iter().find(|c| !labels.insert(c.label.as_str())) {
            return Err(ParseError::new(
                Place::File,
                format!("column map: marker `{}` is given twice", twice.label),
            ));
        }
        Ok(m)
    }
}

/// Read `csv` with the column map in `mapping` (TOML).
///
/// # Examples
/// ```
/// use mmm_converters::text::generic_csv::{parse, Mapping};
/// let map = Mapping::from_toml("units = \"m\"\ntime_column = \"t\"\n\
/// [[marker]]\nlabel = \"Tip\"\nx = \"tx\"\ny = \"ty\"\nz = 4\n").unwrap();
/// let m = parse("t,tx,ty,tz\n0,0.1,0.2,0.3\n0.5,,0.2,0.3\n", &map).unwrap();
/// assert_eq!(m.position_mm(0, 0), Some([100.0, 200.0, 300.0]));
/// assert_eq!(m.position(1, 0), None);
/// assert_eq!(m.rate_hz, 2.0);
/// ```
pub fn read(csv: &Path, mapping: &Path) -> Result<MarkerMotion, CaptureError> {
    let map = Mapping::from_toml(&read_text(mapping)?).map_err(|e| e.in_file(mapping))?;
    parse(&read_text(csv)?, &map).map_err(|e| e.in_file(csv))
}

/// Parse CSV text with a column map (see [`read`]).
pub fn parse(text: &str, map: &Mapping) -> Result<MarkerMotion, ParseError> {
    let all: Vec<(usize, &str)> = lines(text).collect();
    let header = match map.header_line {
        0 => "",
        n => all
            .get(n - 1)
            .map(|(_, l)| *l)
            .ok_or_else(|| ParseError::new(Place::Line(n), "no such header line"))?,
    };
    let delim = match &map.delimiter {
        Some(d) if d == "\\t" || d == "tab" => "\t".to_string(),
        Some(d) if !d.is_empty() => d.clone(),
        _ if header.contains('\t') => "\t".to_string(),
        _ => ",".to_string(),
    };
    let names: Vec<&str> = header.split(delim.as_str()).map(str::trim).collect();
    let mut rows: Vec<(usize, &str)> = all
        .iter()
        .skip(map.header_line + map.skip_lines)
        .copied()
        .filter(|(_, l)| !l.trim().is_empty())
        .collect();
    // Without a header the first data row says how many columns there are.
    let width = match map.header_line {
        0 => rows
            .first()
            .map_or(0, |(_, l)| l.split(delim.as_str()).count()),
        _ => names.len(),
    };
    let col = |c: &Column, what: &str| resolve(c, &names, map.header_line, width, what);
    let xyz = map
        .markers
        .iter()
        .map(|m| {
            let what = |axis: &str| format!("marker `{}` {axis}", m.label);
            Ok([
                col(&m.x, &what("x"))?,
                col(&m.y, &what("y"))?,
                col(&m.z, &what("z"))?,
            ])
        })
        .collect::<Result<Vec<_>, ParseError>>()?;
    let time = map
        .time_column
        .as_ref()
        .map(|c| col(c, "time_column"))
        .transpose()?;
    let mut warnings = Vec::new();
    let cells = |l: &str| l.split(delim.as_str()).count();
    drop_cut_row(text, &mut rows, width, cells, None, &mut warnings);
    let (mut pos, mut present, mut times) = (Vec::new(), Vec::new(), Vec::new());
    for (n, line) in rows {
        let cells: Vec<&str> = line.split(delim.as_str()).collect();
        let t = match time {
            Some(c) => Some(cells.get(c).and_then(|s| number(s)).ok_or_else(|| {
                ParseError::new(
                    Place::Cell {
                        line: n,
                        column: c + 1,
                    },
                    "time cell is not a number",
                )
            })?),
            None => None,
        };
        times.push(t);
        for c in &xyz {
            let mut v = [None; 3];
            for (a, v) in v.iter_mut().enumerate() {
                if let Some(cell) = cells.get(c[a]) {
                    *v = coordinate(cell, n, c[a] + 1)?;
                }
            }
            super::push_sample(&mut pos, &mut present, v);
        }
    }
    let mut m = finish(map, pos, present, times)?;
    m.warnings = warnings;
    Ok(m)
}

/// A 0-based column index of one of `width` columns; `what` names the map entry in errors.
fn resolve(
    c: &Column,
    names: &[&str],
    header_line: usize,
    width: usize,
    what: &str,
) -> Result<usize, ParseError> {
    match c {
        Column::Number(0) => Err(ParseError::new(
            Place::File,
            format!("column map: {what}: column numbers start at 1"),
        )),
        Column::Number(n) if *n > width => Err(ParseError::new(
            Place::Line(header_line.max(1)),
            format!("column map: {what}: column {n} is past the {width} columns of the file"),
        )),
        Column::Number(n) => Ok(n - 1),
        Column::Name(s) => names.iter().position(|n| n == s).ok_or_else(|| {
            ParseError::new(
                Place::Line(header_line.max(1)),
                format!("column map: {what}: column {s:?} is not in the header"),
            )
        }),
    }
}

fn finish(
    map: &Mapping,
    pos: Vec<[f64; 3]>,
    present: Vec<bool>,
    times: Vec<Option<f64>>,
) -> Result<MarkerMotion, ParseError> {
    let units = match &map.units {
        Some(u) => LengthUnit::parse(u)
            .ok_or_else(|| ParseError::new(Place::File, format!("unknown unit {u:?}")))?,
        None => LengthUnit::Mm,
    };
    let frames = times.len();
    let times: Option<Vec<f64>> = times.into_iter().collect();
    let rate_hz = match (map.rate_hz, &times) {
        (Some(r), _) => r,
        (None, Some(t)) => tidy_rate(estimate_rate(t)),
        (None, None) => 0.0,
    };
    let n = map.markers.len();
    Ok(MarkerMotion {
        labels: map.markers.iter().map(|m| m.label.clone()).collect(),
        kinds: vec![PointKind::Marker; n],
        rate_hz,
        units,
        units_stored: map.units.clone(),
        frames,
        positions: Positions::F64(pos),
        present,
        times_s: times.filter(|t| !t.is_empty()),
        ..MarkerMotion::default()
    })
}
