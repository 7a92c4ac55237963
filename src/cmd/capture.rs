//! Capture files (C3D, TRC, CSV exports) in `info` and `convert`.

use std::path::Path;

use mmm_converters::axes::{Up, UpSource};
use mmm_converters::capture::ReadOptions;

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
    // How the reader chose the up axis is in `capture.up`; the flag that overrides it is the CLI's.
    match capture.up.source {
        UpSource::Detected => crate::log::note(format!(
            "up axis {} found in the markers (C3D has no standard; --up overrides)",
            capture.up.up
        )),
        UpSource::Assumed => crate::log::note(
            "up axis z assumed: the markers show no clear vertical (--up overrides)",
        ),
        _ if has(&capture.warnings, mmm::WarningKind::Contradicted) => {
            crate::log::note("give the file's up axis with --up if the data is right")
        }
        _ => {}
    }
    if options.bvh_unit.is_none() {
        bvh_unit_hint(&capture.warnings);
    }
    Ok(capture)
}

/// The library names no flags: the flag that overrides a guessed BVH unit is said here.
pub fn bvh_unit_hint(warnings: &[mmm::Warning]) {
    if has(warnings, mmm::WarningKind::Guessed) {
        crate::log::note("choose the BVH file's length unit with --bvh-unit");
    }
}

fn has(warnings: &[mmm::Warning], kind: mmm::WarningKind) -> bool {
    warnings.iter().any(|w| w.kind == kind)
}
