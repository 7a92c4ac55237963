//! What kind of file an input is, and loading MMM motions with errors that name the file.

use std::path::Path;

use anyhow::{bail, Context};
use mmm::{Motion, MotionFile};
use mmm_converters::probe::{Kind, Unrecognised};

/// What an input file holds, judged from its first bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputKind {
    /// An MMM motion document (`<MMM>`).
    Motion,
    /// A Simox model or robot (`<Robot>`).
    Model,
    /// A handover motion database (`mmm handover build`).
    HandoverDb,
    /// Anything else: a capture file (C3D, TRC, CSV, …).
    Capture,
}

/// What kind of input a file is, by the one format probe ([`mmm_converters::probe`]). Only
/// regular files are opened (a FIFO would block); an empty file and UTF-16 XML are errors that
/// say so. XML of another root goes to the MMM reader, and unknown text to the capture readers,
/// whose errors name what they expected.
pub fn kind(path: &Path) -> anyhow::Result<InputKind> {
    Ok(kind_of(probe(path)?.as_ref()))
}

/// The input kind of a probed file ([`probe`]).
pub fn kind_of(probed: Option<&Kind>) -> InputKind {
    match probed {
        Some(Kind::HandoverDb) => InputKind::HandoverDb,
        Some(Kind::SimoxModel) => InputKind::Model,
        Some(Kind::Mmm | Kind::Urdf | Kind::Mjcf | Kind::OtherXml(_)) => InputKind::Motion,
        Some(Kind::Bvh | Kind::Capture(_)) | None => InputKind::Capture,
    }
}

/// The probed kind of a regular file, `None` for content no probe knows; an empty file and
/// UTF-16 XML are errors naming the file.
pub fn probe(path: &Path) -> anyhow::Result<Option<Kind>> {
    mmm::io::require_regular(path)?;
    match mmm_converters::probe::probe(path)? {
        Ok(kind) => Ok(Some(kind)),
        Err(Unrecognised::Unknown(_)) => Ok(None),
        Err(why) => bail!("{}: {why}", path.display()),
    }
}

/// Read an MMM motion file; a capture file (C3D, TRC, CSV) is refused with an error that says it
/// is one.
pub fn read_motions(path: &Path) -> anyhow::Result<MotionFile> {
    if kind(path)? == InputKind::Capture {
        bail!(
            "{}: a capture file (C3D, TRC, CSV…), not an MMM motion; make one with mmm convert {} -o motion.xml",
            path.display(),
            path.display()
        );
    }
    Ok(mmm::xml::read(path)?)
}

/// The motion named `name`, or the only motion, or the first human motion of a file.
pub fn select<'f>(
    file: &'f MotionFile,
    name: Option<&str>,
    path: &Path,
) -> anyhow::Result<&'f Motion> {
    if let Some(name) = name {
        return file.motion(name).with_context(|| {
            let names: Vec<&str> = file.motions.iter().map(|m| m.name.as_str()).collect();
            format!(
                "{}: no motion named '{name}' (motions: {})",
                path.display(),
                names.join(", ")
            )
        });
    }
    match file.motions.as_slice() {
        [] => bail!("{}: the file holds no motion", path.display()),
        [only] => Ok(only),
        many => Ok(many
            .iter()
            .find(|m| m.kind() == mmm::MotionKind::Human)
            .unwrap_or(&many[0])),
    }
}
