//! The robot motion CSV of the Unitree LAFAN1 retargeting dataset, the input of BeyondMimic's
//! `csv_to_npz.py` (HybridRobotics `whole_body_tracking`, `scripts/csv_to_npz.py`; mjlab
//! `src/mjlab/scripts/csv_to_npz.py`). Those loaders read it with `np.loadtxt(file,
//! delimiter=",")` and take per line:
//!
//! | columns | holds |
//! |---|---|
//! | 0–2 | the floating base's position, world frame, m |
//! | 3–6 | its orientation, unit quaternion **x y z w** (the loaders reorder it to w x y z) |
//! | 7… | the joints in the robot's model order (rad, m) |
//!
//! No header, no time column: the rate is not in the file (the loaders' `--input_fps` defaults to
//! 30). This module is the format only.
//!
//! ```
//! use mmm_converters::unitree_csv::{self, UnitreeCsv};
//! let csv = UnitreeCsv {
//!     joints: 1,
//!     root_pos_m: vec![[0.0, 0.0, 0.79]],
//!     root_quat_xyzw: vec![[0.0, 0.0, 0.0, 1.0]],
//!     joint_pos: vec![0.25],
//! };
//! let mut text = Vec::new();
//! unitree_csv::write(&csv, &mut text).unwrap();
//! assert_eq!(String::from_utf8(text.clone()).unwrap(), "0,0,0.79,0,0,0,1,0.25\n");
//! assert_eq!(unitree_csv::parse(std::str::from_utf8(&text).unwrap()).unwrap(), csv);
//! ```

use std::io::{self, Write};

use mmm::xml::format_f64;

use crate::error::{ParseError, Place};

/// Columns before the joints: position (3) and quaternion (4).
pub const BASE_COLUMNS: usize = 7;

/// The rows of a Unitree CSV.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UnitreeCsv {
    /// Joint columns per row.
    pub joints: usize,
    /// Per frame: base position, m.
    pub root_pos_m: Vec<[f64; 3]>,
    /// Per frame: base orientation, x y z w.
    pub root_quat_xyzw: Vec<[f64; 4]>,
    /// frames × joints: joint values, rad (m for slide joints).
    pub joint_pos: Vec<f64>,
}

impl UnitreeCsv {
    /// Number of rows.
    pub fn frames(&self) -> usize {
        self.root_pos_m.len()
    }
}

/// One line per frame, values in the shortest form that reads back to the same `f64`.
///
/// # Errors
/// When the arrays disagree in length (`InvalidInput`) or `out` fails.
pub fn write(csv: &UnitreeCsv, out: &mut dyn Write) -> io::Result<()> {
    let frames = csv.frames();
    if csv.root_quat_xyzw.len() != frames || csv.joint_pos.len() != frames * csv.joints {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "Unitree CSV: base and joint arrays of different lengths",
        ));
    }
    let mut line = Vec::new();
    for f in 0..frames {
        line.clear();
        let base = csv.root_pos_m[f].iter().chain(&csv.root_quat_xyzw[f]);
        let joints = &csv.joint_pos[f * csv.joints..(f + 1) * csv.joints];
        for (i, &v) in base.chain(joints).enumerate() {
            if i > 0 {
                line.push(b',');
            }
            format_f64(&mut line, v);
        }
        line.push(b'\n');
        out.write_all(&line)?;
    }
    Ok(())
}

/// Parses the text: every non-empty line one frame of the same number of columns, at least
/// [`BASE_COLUMNS`]; numbers as `np.loadtxt` reads them (surrounding spaces allowed).
///
/// # Errors
/// A [`ParseError`] at the cell (`Place::Cell`) that is no finite number, or the line whose
/// column count differs from the first's; `Place::File` when there is no line.
pub fn parse(text: &str) -> Result<UnitreeCsv, ParseError> {
    let mut csv = UnitreeCsv::default();
    let mut columns = None;
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let values = parse_line(line, line_no)?;
        let expected = *columns.get_or_insert(values.len());
        if values.len() != expected {
            return Err(ParseError::new(
                Place::Line(line_no),
                format!("{} columns, the first line has {expected}", values.len()),
            ));
        }
        if expected < BASE_COLUMNS {
            return Err(ParseError::new(
                Place::Line(line_no),
                format!("{expected} columns: a Unitree CSV line has at least {BASE_COLUMNS} (position, quaternion x y z w, joints)"),
            ));
        }
        csv.root_pos_m.push([values[0], values[1], values[2]]);
        csv.root_quat_xyzw
            .push([values[3], values[4], values[5], values[6]]);
        csv.joint_pos.extend_from_slice(&values[BASE_COLUMNS..]);
        csv.joints = expected - BASE_COLUMNS;
    }
    if columns.is_none() {
        return Err(ParseError::new(Place::File, "no rows"));
    }
    Ok(csv)
}

fn parse_line(line: &str, line_no: usize) -> Result<Vec<f64>, ParseError> {
    line.split(',')
        .enumerate()
        .map(|(c, field)| {
            let at = || Place::Cell {
                line: line_no,
                column: c + 1,
            };
            let v: f64 = field
                .trim()
                .parse()
                .map_err(|_| ParseError::new(at(), format!("{:?} is no number", field.trim())))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(ParseError::new(at(), format!("{v} is no finite number")))
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn rows_read_back_bit_exact() {
        let csv = UnitreeCsv {
            joints: 2,
            root_pos_m: vec![[0.1, -0.2, 0.793], [1.0 / 3.0, 0.0, 0.8]],
            root_quat_xyzw: vec![[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.6, 0.8]],
            joint_pos: vec![0.5, -1e-9, 2.0, std::f64::consts::PI],
        };
        let mut out = Vec::new();
        write(&csv, &mut out).unwrap();
        assert_eq!(parse(std::str::from_utf8(&out).unwrap()).unwrap(), csv);
    }

    #[test]
    fn bad_cells_and_ragged_lines_are_placed() {
        let e = parse("0,0,0.8,0,0,0,1,0.1\n0,0,x,0,0,0,1,0.1\n").unwrap_err();
        assert_eq!(e.at, Place::Cell { line: 2, column: 3 });
        let e = parse("0,0,0.8,0,0,0,1,0.1\r\n0,0,0.8,0,0,0,1\r\n").unwrap_err();
        assert_eq!(e.at, Place::Line(2));
        let e = parse("1,2,3\n").unwrap_err();
        assert_eq!(e.at, Place::Line(1));
        assert_eq!(parse("\n\n").unwrap_err().at, Place::File);
        let e = parse("0,0,0.8,0,0,0,1,inf\n").unwrap_err();
        assert_eq!(e.at, Place::Cell { line: 1, column: 8 });
    }
}
