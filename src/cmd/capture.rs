//! Capture files (C3D, TRC, CSV exports) in `info` and `convert`.

use std::path::Path;

use anyhow::bail;
use serde_json::Value;

use mmm_converters::axes::Up;
use mmm_converters::capture::ReadOptions;

use crate::exit::Outcome;
use crate::output::write_atomically;

/// Read a capture file into the MMM world (`up`: the file's up axis, default the format's or the
/// data's); a CSV no preset knows is read through a TOML column map (`--mapping`). The reader's
/// notes (up axis chosen, labels renamed) are printed; its warnings stay in the capture for the
/// caller's outcome.
pub fn read(
    path: &Path,
    mapping: Option<&Path>,
    up: Option<Up>,
) -> anyhow::Result<mmm_converters::Capture> {
    let options = ReadOptions { up };
    let capture = match mapping {
        Some(map) => mmm_converters::capture::read_with_mapping(path, map, options)?,
        None => mmm_converters::capture::read_with(path, options)?,
    };
    for note in &capture.notes {
        crate::log::note(note);
    }
    Ok(capture)
}

/// The `mmm info --json` document of a capture file.
pub fn info_json(path: &Path, mapping: Option<&Path>) -> anyhow::Result<Value> {
    Ok(read(path, mapping, None)?.info_json())
}

/// `mmm convert CAPTURE -o OUT.csv --csv markers`, `-o OUT.xml --markers-only`, and `-o OUT.xml`
/// (fitted; `fit` = the motion/subject, height and fitting flags); also returns the capture's frame
/// count (for `mmm batch`).
pub fn convert(
    input: &Path,
    output: &Path,
    mapping: Option<&Path>,
    markers_only: bool,
    up: Option<Up>,
    fit: (Option<&str>, Option<f64>, &super::fit::FitArgs),
) -> anyhow::Result<(Outcome, usize)> {
    let mut capture = read(input, mapping, up)?;
    let extension = output
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match extension.as_str() {
        "csv" => write_atomically(output, |mut w| Ok(capture.write_markers_csv(&mut w)?))?,
        "xml" if markers_only => {
            let file = capture.to_motion_file();
            write_atomically(output, |w| Ok(mmm::xml::write(&file, w, mmm::Format::V2)?))?;
        }
        "xml" => {
            let (motion, height, args) = fit;
            let (frames, warnings) = (
                capture.markers.frames,
                std::mem::take(&mut capture.warnings),
            );
            let outcome = super::fit::from_capture(capture, input, output, motion, height, args)?;
            return Ok((with_warnings(outcome, warnings), frames));
        }
        other => bail!("cannot write .{other} from a capture file (known: .csv, .xml)"),
    }
    Ok((Outcome::Warnings(capture.warnings), capture.markers.frames))
}

/// `outcome` with the reader's warnings before its own.
fn with_warnings(outcome: Outcome, mut warnings: Vec<String>) -> Outcome {
    match outcome {
        Outcome::Warnings(more) => {
            warnings.extend(more);
            Outcome::Warnings(warnings)
        }
        Outcome::Ok => Outcome::Warnings(warnings),
        failed => failed,
    }
}
