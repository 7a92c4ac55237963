//! What kind of file an input is, and loading MMM motions with errors that name the file.

use std::io::Read;
use std::path::Path;

use anyhow::{bail, Context};
use mmm::{Motion, MotionFile};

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

/// Sniff the root element of an XML file; non-XML files are captures. Only regular files are
/// opened (a FIFO would block); an empty file and UTF-16 XML are errors that say so.
pub fn kind(path: &Path) -> anyhow::Result<InputKind> {
    crate::paths::require_regular(path)?;
    let mut head = vec![0u8; 4096];
    let mut f =
        std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let n = f
        .read(&mut head)
        .with_context(|| format!("cannot read {}", path.display()))?;
    head.truncate(n);
    if head.starts_with(b"MMMHODB\0") {
        return Ok(InputKind::HandoverDb);
    }
    if n < 4096 && head.iter().all(u8::is_ascii_whitespace) {
        bail!("{}: the file is empty", path.display());
    }
    if is_utf16_xml(&head) {
        bail!(
            "{}: UTF-16 text; MMM, Simox and URDF files are read as UTF-8 (convert it, e.g. iconv -f UTF-16 -t UTF-8)",
            path.display()
        );
    }
    let text = String::from_utf8_lossy(&head);
    let text = text.trim_start_matches('\u{feff}').trim_start();
    if !text.starts_with('<') {
        return Ok(InputKind::Capture);
    }
    Ok(match first_element(text) {
        Some("Robot") => InputKind::Model,
        _ => InputKind::Motion,
    })
}

/// UTF-16 (with or without a byte-order mark) whose first character is `<`.
fn is_utf16_xml(head: &[u8]) -> bool {
    let body = match head {
        [0xFF, 0xFE, rest @ ..] | [0xFE, 0xFF, rest @ ..] => rest,
        _ => head,
    };
    let units: Vec<[u8; 2]> = body.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
    let first = |le: bool| {
        units
            .iter()
            .map(|&[a, b]| {
                if le {
                    u16::from_le_bytes([a, b])
                } else {
                    u16::from_be_bytes([a, b])
                }
            })
            .find(|&u| !matches!(u, 0x20 | 0x09 | 0x0A | 0x0D | 0xFEFF))
    };
    let bom = body.len() != head.len();
    let zeros = body.iter().filter(|&&b| b == 0).count();
    (bom || zeros * 3 > body.len()) && (first(true) == Some(0x3C) || first(false) == Some(0x3C))
}

/// Name of the first element, skipping the declaration, comments and processing instructions.
pub fn first_element(mut text: &str) -> Option<&str> {
    loop {
        text = text.trim_start();
        if let Some(rest) = text.strip_prefix("<?") {
            text = &rest[rest.find("?>")? + 2..];
        } else if let Some(rest) = text.strip_prefix("<!--") {
            text = &rest[rest.find("-->")? + 3..];
        } else if let Some(rest) = text.strip_prefix("<!") {
            text = &rest[rest.find('>')? + 1..];
        } else {
            let rest = text.strip_prefix('<')?;
            let end = rest
                .find(|c: char| c.is_whitespace() || c == '>' || c == '/')
                .unwrap_or(rest.len());
            return Some(&rest[..end]);
        }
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
    Ok(mmm::xml::read_file(path)?)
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
