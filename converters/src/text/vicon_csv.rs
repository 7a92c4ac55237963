//! Vicon Nexus CSV export: the `Trajectories` section.
//!
//! Sections start with a title line (`Trajectories`, `Devices`, `Model Outputs`, …), then the
//! rate, the names line (`Subject:Marker` every third column from column 3), `Frame,Sub Frame,X,Y,Z…`,
//! the units line (`mm`), the data rows and a blank line. Missing samples are empty cells.

use std::path::Path;

use crate::error::{CaptureError, ParseError, Place};
use crate::marker::{LengthUnit, MarkerMotion};
use crate::text::{drop_cut_row, lines, push_triples, read_text, usable_rate};

const SECTIONS: [&str; 5] = [
    "Trajectories",
    "Devices",
    "Model Outputs",
    "Segments",
    "Joints",
];

/// Read the trajectories of a Vicon Nexus CSV export.
///
/// # Examples
/// ```
/// let csv = "Trajectories\n100\n,,Bob:LASI,,,Bob:RASI,,\nFrame,Sub Frame,X,Y,Z,X,Y,Z\n,,mm,mm,mm,mm,mm,mm\n\
/// 1,0,1,2,3,4,5,6\n2,0,1,2,3,,,\n\n";
/// let m = mmm_converters::text::vicon_csv::parse(csv).unwrap();
/// assert_eq!(m.labels, ["Bob:LASI", "Bob:RASI"]);
/// assert_eq!((m.frames, m.rate_hz), (2, 100.0));
/// assert_eq!(m.position(1, 1), None);
/// ```
pub fn read(path: &Path) -> Result<MarkerMotion, CaptureError> {
    parse(&read_text(path)?).map_err(|e| e.in_file(path))
}

/// True when the first line is a Nexus section title.
pub fn sniff(first_line: &str) -> bool {
    let first = first_line
        .trim_start_matches('\u{feff}')
        .split(',')
        .next()
        .unwrap_or("")
        .trim();
    SECTIONS.contains(&first)
}

/// Parse Nexus CSV text (see [`read`]).
pub fn parse(text: &str) -> Result<MarkerMotion, ParseError> {
    let all: Vec<(usize, &str)> = lines(text).collect();
    let Some(i) = all.iter().position(|(_, l)| {
        l.split(',')
            .next()
            .is_some_and(|c| c.trim() == "Trajectories")
    }) else {
        return Err(ParseError::new(Place::File, "no Trajectories section"));
    };
    let line = |k: usize| all.get(i + k).map_or("", |(_, l)| *l);
    if all.len() < i + 5 {
        return Err(ParseError::new(
            Place::Line(all.len()),
            "Trajectories section ends before its data",
        ));
    }
    let line_no = |k: usize| all.get(i + k).map_or(0, |(n, _)| *n);
    let rate_cell = line(1).split(',').next().unwrap_or("").trim();
    // Frames have no time column: every time comes from this rate, so it must be usable.
    let rate_hz = usable_rate(
        rate_cell.parse::<f64>().unwrap_or(f64::NAN),
        Place::Line(line_no(1)),
    )
    .map_err(|e| {
        ParseError::new(
            e.at,
            format!("{} (the rate line reads {rate_cell:?})", e.what),
        )
    })?;
    let names: Vec<&str> = line(2).split(',').collect();
    let labels: Vec<String> = names
        .iter()
        .skip(2)
        .step_by(3)
        .map(|s| s.trim())
        .filter(|s| !s.is_empty())
        .map(str::to_string)
        .collect();
    let units_stored = line(4)
        .split(',')
        .nth(2)
        .map(|u| u.trim().to_string())
        .filter(|u| !u.is_empty());
    let units = LengthUnit::from_stored(units_stored.as_deref())
        .map_err(|e| ParseError::new(Place::Line(line_no(4)), e))?;
    let n = labels.len();
    let mut rows: Vec<(usize, &str)> = all[i + 5..]
        .iter()
        .copied()
        .take_while(|(_, l)| l.starts_with(|c: char| c.is_ascii_digit()))
        .collect();
    let mut warnings = Vec::new();
    let cells = |l: &str| l.split(',').count();
    drop_cut_row(text, &mut rows, 2 + 3 * n, cells, None, &mut warnings);
    let (mut pos, mut present, mut times) = (Vec::new(), Vec::new(), Vec::new());
    for (line, l) in rows {
        let cells: Vec<&str> = l.split(',').collect();
        times.push(times.len() as f64 / rate_hz);
        push_triples(&cells, 2, n, line, &mut pos, &mut present)?;
    }
    let rows = super::Rows::new(times, pos, present);
    let units = (units, units_stored);
    Ok(super::marker_motion(labels, rate_hz, units, rows, warnings))
}
