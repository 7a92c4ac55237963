//! Capture files (C3D, TRC, CSV exports) in `info` and `convert`.

use std::path::Path;

use anyhow::bail;

use mmm_converters::axes::Up;
use mmm_converters::capture::ReadOptions;

use super::Converted;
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
    read_with(path, mapping, ReadOptions { up, bvh_unit: None })
}

/// [`read`] with every reading option.
pub fn read_with(
    path: &Path,
    mapping: Option<&Path>,
    options: ReadOptions,
) -> anyhow::Result<mmm_converters::Capture> {
    let capture = match mapping {
        Some(map) => mmm_converters::capture::read_with_mapping(path, map, options)?,
        None => mmm_converters::capture::read_with(path, options)?,
    };
    for note in &capture.notes {
        crate::log::note(note);
    }
    Ok(capture)
}

/// `mmm convert CAPTURE -o OUT.csv --csv markers` and `-o OUT.xml --markers-only`: the
/// capture's markers as they are (a fit is `fit::from_capture`).
pub fn convert(capture: mmm_converters::Capture, output: &Path) -> anyhow::Result<Converted> {
    let extension = output
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match extension.as_str() {
        "csv" => write_atomically(output, |mut w| Ok(capture.write_markers_csv(&mut w)?))?,
        "xml" => {
            for note in not_in_mmm(&capture) {
                crate::log::note(note);
            }
            let file = capture.to_motion_file();
            write_atomically(output, |w| Ok(mmm::xml::write(&file, w, mmm::Format::V2)?))?;
        }
        other => bail!("cannot write .{other} from a capture file (known: .csv, .xml)"),
    }
    Ok(Converted {
        outcome: Outcome::Warnings(capture.warnings),
        frames: Some(capture.markers.frames),
        rms_mm_mean: None,
    })
}

/// What of a capture an MMM file has no place for: its analog channels (force plates, EMG). A
/// note, not a warning: no MMM output could hold them (see the README's rule).
pub fn not_in_mmm(capture: &mmm_converters::Capture) -> Vec<String> {
    let analog = &capture.markers.analog;
    if analog.channels() == 0 {
        return Vec::new();
    }
    vec![format!(
        "{} analog channels at {} Hz not written: MMM files hold no analog data (they stay in \
         the capture)",
        analog.channels(),
        analog.rate_hz
    )]
}
