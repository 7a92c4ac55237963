//! The KTH handover CSV preset (STLHandovers learning/validation data).
//!
//! Header `time,x_taker_RHand,y_taker_RHand,z_taker_RHand,dx_taker_RHand,…,ddz_giver_RHand`:
//! positions in **metres**, their first and second derivatives, two subjects in one file, 24 Hz.
//! The recordings are padded to a common length by repeating the final position with zero velocity
//! and acceleration; those rows are trimmed so that a motion ends when the person stops.

use std::path::Path;

use mmm::MotionFile;

use crate::error::{CaptureError, ParseError, Place};
use crate::marker::{estimate_rate, LengthUnit, MarkerMotion, PointKind, Positions};
use crate::text::{
    check_time_increases, drop_cut_row, lines, read_text, required_number, tidy_rate,
};

/// Read a KTH handover CSV as MMM: two motions named `giver` and `taker` (in file order), each with
/// a `MoCapMarker` sensor holding its marker(s) (`RHand`) in mm, padded tail trimmed.
///
/// # Examples
/// ```
/// let csv = "time,x_taker_RHand,y_taker_RHand,z_taker_RHand,dx_taker_RHand,dy_taker_RHand,dz_taker_RHand,\
/// x_giver_RHand,y_giver_RHand,z_giver_RHand,dx_giver_RHand,dy_giver_RHand,dz_giver_RHand\n\
/// 0,0.1,0.2,0.3,1,0,0,-0.1,0,0,1,0,0\n\
/// 0.0416666666666667,0.2,0.2,0.3,1,0,0,-0.2,0,0,1,0,0\n\
/// 0.0833333333333333,0.2,0.2,0.3,0,0,0,-0.2,0,0,0,0,0\n";
/// let markers = mmm_converters::text::kth::parse(csv).unwrap();
/// assert_eq!(markers.frames, 2); // the padded last row is trimmed
/// let mmm = markers.to_motion_file();
/// let giver = mmm.motion("giver").unwrap().markers().unwrap();
/// assert_eq!(giver.labels, ["RHand"]);
/// assert_eq!(giver.position_mm(1, 0), Some([-200.0, 0.0, 0.0]));
/// ```
pub fn read(path: &Path) -> Result<MotionFile, CaptureError> {
    Ok(read_markers(path)?.to_motion_file())
}

/// Read a KTH handover CSV as a [`MarkerMotion`] with labels `taker:RHand`, `giver:RHand` (metres).
pub fn read_markers(path: &Path) -> Result<MarkerMotion, CaptureError> {
    Ok(read_markers_with_notes(path)?.0)
}

/// [`read_markers`], with a note saying how many padded rows were trimmed (none: no note).
pub fn read_markers_with_notes(path: &Path) -> Result<(MarkerMotion, Vec<String>), CaptureError> {
    parse_with_notes(&read_text(path)?).map_err(|e| e.in_file(path))
}

/// True when a header line looks like the KTH layout (`time,x_<subject>_<marker>,…`).
pub fn is_kth_header(line: &str) -> bool {
    // The sniffer sees the raw first line: a UTF-8 BOM is not part of the `time` cell.
    let line = line.strip_prefix('\u{feff}').unwrap_or(line);
    let mut cells = line.split(',').map(str::trim);
    cells.next() == Some("time")
        && cells
            .next()
            .is_some_and(|c| parse_column(c).is_some_and(|c| c.0 == Axis::X(0)))
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Axis {
    /// Position axis 0–2.
    X(usize),
    /// A derivative (velocity or acceleration) of some axis.
    Derivative,
}

/// `x_taker_RHand` → (X(0), "taker", "RHand"); `ddz_giver_RHand` → (Derivative, …).
fn parse_column(c: &str) -> Option<(Axis, &str, &str)> {
    let (axis, rest) = c.split_once('_')?;
    let (subject, marker) = rest.split_once('_')?;
    let kind = match axis {
        "x" => Axis::X(0),
        "y" => Axis::X(1),
        "z" => Axis::X(2),
        "dx" | "dy" | "dz" | "ddx" | "ddy" | "ddz" => Axis::Derivative,
        _ => return None,
    };
    Some((kind, subject, marker))
}

/// The column layout: per point, the columns of x, y, z; plus all derivative columns.
struct Layout {
    labels: Vec<String>,
    xyz: Vec<[usize; 3]>,
    derivatives: Vec<usize>,
}

fn layout(header: &str) -> Result<Layout, ParseError> {
    let mut out = Layout {
        labels: Vec::new(),
        xyz: Vec::new(),
        derivatives: Vec::new(),
    };
    let mut seen = Vec::new();
    for (col, cell) in header.split(',').map(str::trim).enumerate().skip(1) {
        let Some((axis, subject, marker)) = parse_column(cell) else {
            return Err(ParseError::new(
                Place::Cell {
                    line: 1,
                    column: col + 1,
                },
                format!(
                    "unexpected KTH column {cell:?} (want x_/y_/z_/dx_/ddx_<subject>_<marker>)"
                ),
            ));
        };
        let Axis::X(a) = axis else {
            out.derivatives.push(col);
            continue;
        };
        let label = format!("{subject}:{marker}");
        let p = match out.labels.iter().position(|l| *l == label) {
            Some(p) => p,
            None => {
                out.labels.push(label);
                out.xyz.push([usize::MAX; 3]);
                seen.push([false; 3]);
                out.labels.len() - 1
            }
        };
        out.xyz[p][a] = col;
        seen[p][a] = true;
    }
    if let Some(p) = seen.iter().position(|s| !s.iter().all(|&b| b)) {
        let what = format!("point {} lacks one of its x/y/z columns", out.labels[p]);
        return Err(ParseError::new(Place::Line(1), what));
    }
    if out.labels.is_empty() {
        return Err(ParseError::new(
            Place::Line(1),
            "no x_<subject>_<marker> columns",
        ));
    }
    Ok(out)
}

/// One numeric data row.
struct Row {
    time: f64,
    cells: Vec<f64>,
}

/// Parse KTH CSV text (see [`read`]).
pub fn parse(text: &str) -> Result<MarkerMotion, ParseError> {
    Ok(parse_with_notes(text)?.0)
}

/// [`parse`], with a note saying how many padded rows were trimmed.
pub fn parse_with_notes(text: &str) -> Result<(MarkerMotion, Vec<String>), ParseError> {
    let mut it = lines(text);
    let header = it.next().map(|(_, l)| l).unwrap_or("");
    if !is_kth_header(header) {
        return Err(ParseError::new(
            Place::Line(1),
            "not a KTH handover CSV (want `time,x_<subject>_<marker>,…`)",
        ));
    }
    let lay = layout(header)?;
    let width = header.split(',').count();
    let mut lines: Vec<(usize, &str)> = it.filter(|(_, l)| !l.trim().is_empty()).collect();
    let mut warnings = Vec::new();
    drop_cut_row(
        text,
        &mut lines,
        width,
        |l| l.split(',').count(),
        None,
        &mut warnings,
    );
    let mut rows = Vec::new();
    let mut times = Vec::new();
    for (n, line) in lines {
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() < width {
            return Err(ParseError::new(
                Place::Line(n),
                format!("{} cells, header has {width}", cells.len()),
            ));
        }
        // Every cell must be a finite number: a clip has no missing samples, and one NaN would
        // make every error measured on it NaN.
        let cells = cells
            .iter()
            .enumerate()
            .map(|(c, s)| required_number(s, n, c + 1))
            .collect::<Result<Vec<_>, _>>()?;
        times.push(cells[0]);
        check_time_increases(&times, n)?;
        rows.push(Row {
            time: cells[0],
            cells,
        });
    }
    let kept = untrimmed_len(&rows, &lay);
    let mut notes = Vec::new();
    if kept < rows.len() {
        notes.push(format!(
            "{} of {} rows trimmed at the end: the recording's padding (the final position repeated at rest)",
            rows.len() - kept,
            rows.len()
        ));
    }
    rows.truncate(kept);
    let mut m = to_markers(&rows, lay);
    m.warnings = warnings;
    Ok((m, notes))
}

/// Rows up to and including the first of the trailing run that repeats the final position with
/// all derivatives zero.
fn untrimmed_len(rows: &[Row], lay: &Layout) -> usize {
    let Some(last) = rows.last() else { return 0 };
    let same_pos = |r: &Row| {
        lay.xyz
            .iter()
            .flatten()
            .all(|&c| r.cells[c] == last.cells[c])
    };
    let at_rest = |r: &Row| lay.derivatives.iter().all(|&c| r.cells[c] == 0.0);
    let mut n = rows.len();
    while n > 1 && same_pos(&rows[n - 1]) && at_rest(&rows[n - 1]) {
        n -= 1;
    }
    n
}

fn to_markers(rows: &[Row], lay: Layout) -> MarkerMotion {
    let points = lay.labels.len();
    let mut positions = Vec::with_capacity(rows.len() * points);
    for r in rows {
        positions.extend(lay.xyz.iter().map(|c| c.map(|c| r.cells[c])));
    }
    let times: Vec<f64> = rows.iter().map(|r| r.time).collect();
    MarkerMotion {
        kinds: vec![PointKind::Marker; points],
        labels: lay.labels,
        rate_hz: tidy_rate(estimate_rate(&times)),
        units: LengthUnit::M,
        units_stored: None,
        frames: rows.len(),
        present: vec![true; positions.len()],
        positions: Positions::F64(positions),
        times_s: Some(times),
        ..MarkerMotion::default()
    }
}
