//! One format probe: what kind of file a path holds, from one read of its first bytes.
//!
//! Each kind declares how it is recognised ([`PROBES`], tried in order, the first match wins):
//! the handover database by its magic, XML by its root element (`<MMM>` motion, Simox `<Robot>`,
//! URDF `<robot>`, MuJoCo `<mujoco>`), BVH by `HIERARCHY`, captures by [`capture::detect`] (C3D by
//! its parameter-section signature, text formats by their first line). Content decides, not the
//! extension, except where a format has no signature of its own (a `.c3d` with leading zeros).
//!
//! ```
//! use mmm_converters::probe::{probe_bytes, Kind};
//! use std::path::Path;
//! let mmm = b"<?xml version='1.0'?>\n<MMM version='2.0'><Motion name='m'/></MMM>";
//! assert_eq!(probe_bytes(mmm, Path::new("walk.xml")), Ok(Kind::Mmm));
//! assert_eq!(probe_bytes(b"HIERARCHY\nROOT Hips\n", Path::new("a.bvh")), Ok(Kind::Bvh));
//! ```

use std::io::Read;
use std::path::Path;

use crate::capture::{self, Format};
use crate::error::CaptureError;

/// How many bytes of a file the probe reads.
pub const HEAD_LEN: usize = 4096;

/// The magic of a handover motion database file (`mmm handover build`).
pub const HANDOVER_DB_MAGIC: &[u8; 8] = b"MMMHODB\0";

/// What a file holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Kind {
    /// An MMM motion document (`<MMM>`, legacy or 2.0).
    Mmm,
    /// A Simox model or robot (`<Robot>`): the MMM reference model, objects, ARMAR.
    SimoxModel,
    /// A URDF robot (`<robot>`).
    Urdf,
    /// A MuJoCo MJCF model (`<mujoco>`).
    Mjcf,
    /// A handover motion database.
    HandoverDb,
    /// A BVH animation (`HIERARCHY`).
    Bvh,
    /// A capture file of this format (never [`Format::Bvh`], which is [`Kind::Bvh`]).
    Capture(Format),
    /// XML with another root element, named.
    OtherXml(String),
}

/// Why the probe could not tell.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Unrecognised {
    /// The file is empty or white space.
    Empty,
    /// UTF-16 text that starts with `<`: our XML readers read UTF-8.
    Utf16Xml,
    /// None of the probes matched; the first line, shortened.
    Unknown(String),
}

impl std::fmt::Display for Unrecognised {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Unrecognised::Empty => write!(f, "the file is empty"),
            Unrecognised::Utf16Xml => write!(
                f,
                "UTF-16 text; MMM, Simox and URDF files are read as UTF-8 (convert it, e.g. \
                 iconv -f UTF-16 -t UTF-8)"
            ),
            Unrecognised::Unknown(line) => write!(
                f,
                "no format this suite reads: line 1 is {line:?}; expected MMM, Simox, URDF or \
                 MJCF XML, a handover database, BVH, C3D, TRC, Vicon/Motive/KTH CSV or QTM TSV"
            ),
        }
    }
}

/// The first bytes of a file and its name: what every probe looks at.
pub struct Head<'a> {
    /// Up to [`HEAD_LEN`] bytes.
    pub bytes: &'a [u8],
    /// The file's path (for the extension of formats without a signature).
    pub path: &'a Path,
}

/// A probe: the kind of file it recognises, or `None`.
pub type ProbeFn = fn(&Head) -> Option<Kind>;

/// The probes in the order they are tried.
pub const PROBES: &[(&str, ProbeFn)] = &[
    ("handover database", handover_db),
    ("XML", xml),
    ("BVH", bvh),
    ("capture", capture_format),
];

/// The kind of the file at `path` (one read of its first [`HEAD_LEN`] bytes); `Ok(Err(_))` when
/// no probe recognises it.
pub fn probe(path: &Path) -> Result<Result<Kind, Unrecognised>, CaptureError> {
    let mut head = Vec::with_capacity(HEAD_LEN);
    std::fs::File::open(path)
        .and_then(|f| f.take(HEAD_LEN as u64).read_to_end(&mut head))
        .map_err(|e| CaptureError::io(path, e))?;
    Ok(probe_bytes(&head, path))
}

/// The kind of a file from its first bytes and its name.
pub fn probe_bytes(bytes: &[u8], path: &Path) -> Result<Kind, Unrecognised> {
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Err(Unrecognised::Empty);
    }
    if is_utf16_xml(bytes) {
        return Err(Unrecognised::Utf16Xml);
    }
    let head = Head { bytes, path };
    PROBES
        .iter()
        .find_map(|(_, probe)| probe(&head))
        .ok_or_else(|| {
            let text = String::from_utf8_lossy(bytes);
            Unrecognised::Unknown(text.lines().next().unwrap_or("").chars().take(60).collect())
        })
}

fn handover_db(head: &Head) -> Option<Kind> {
    head.bytes
        .starts_with(HANDOVER_DB_MAGIC)
        .then_some(Kind::HandoverDb)
}

fn xml(head: &Head) -> Option<Kind> {
    let text = String::from_utf8_lossy(head.bytes);
    let text = text.trim_start_matches('\u{feff}').trim_start();
    if !text.starts_with('<') {
        return None;
    }
    Some(match first_element(text) {
        Some("MMM") => Kind::Mmm,
        Some("Robot") => Kind::SimoxModel,
        Some("robot") => Kind::Urdf,
        Some("mujoco") => Kind::Mjcf,
        Some(other) => Kind::OtherXml(other.to_string()),
        // A declaration or comment that does not end within the head: an MMM reader will say
        // what is wrong.
        None => Kind::OtherXml(String::new()),
    })
}

fn bvh(head: &Head) -> Option<Kind> {
    let text = String::from_utf8_lossy(head.bytes);
    crate::bvh::sniff(text.lines().next().unwrap_or("")).then_some(Kind::Bvh)
}

fn capture_format(head: &Head) -> Option<Kind> {
    capture::detect(head.bytes, head.path).map(|format| match format {
        Format::Bvh => Kind::Bvh,
        other => Kind::Capture(other),
    })
}

/// Name of the first element, skipping the declaration, comments, doctype and processing
/// instructions.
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

/// UTF-16 (with or without a byte-order mark) whose first character is `<`.
fn is_utf16_xml(head: &[u8]) -> bool {
    let body = match head {
        [0xFF, 0xFE, rest @ ..] | [0xFE, 0xFF, rest @ ..] => rest,
        _ => head,
    };
    let first = |le: bool| {
        body.chunks_exact(2)
            .map(|c| {
                if le {
                    u16::from_le_bytes([c[0], c[1]])
                } else {
                    u16::from_be_bytes([c[0], c[1]])
                }
            })
            .find(|&u| !matches!(u, 0x20 | 0x09 | 0x0A | 0x0D | 0xFEFF))
    };
    let bom = body.len() != head.len();
    let zeros = body.iter().filter(|&&b| b == 0).count();
    (bom || zeros * 3 > body.len()) && (first(true) == Some(0x3C) || first(false) == Some(0x3C))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kind(bytes: &[u8], name: &str) -> Result<Kind, Unrecognised> {
        probe_bytes(bytes, Path::new(name))
    }

    #[test]
    fn each_kind_is_told_by_its_content() {
        assert_eq!(kind(b"MMMHODB\0rest", "x.db"), Ok(Kind::HandoverDb));
        assert_eq!(
            kind(b"<!-- c -->\n<Robot Type='x'/>", "m.xml"),
            Ok(Kind::SimoxModel)
        );
        assert_eq!(kind(b"<robot name='g1'/>", "g1.urdf"), Ok(Kind::Urdf));
        assert_eq!(kind(b"<mujoco model='g1'/>", "g1.xml"), Ok(Kind::Mjcf));
        assert_eq!(
            kind(b"<Other/>", "o.xml"),
            Ok(Kind::OtherXml("Other".into()))
        );
        assert_eq!(
            kind(b"PathFileType\t4\t(X/Y/Z)\tx.trc\n", "x.txt"),
            Ok(Kind::Capture(Format::Trc))
        );
        assert_eq!(kind(b"HIERARCHY\n", "x.txt"), Ok(Kind::Bvh));
    }

    #[test]
    fn what_no_probe_knows_says_why() {
        assert_eq!(kind(b" \n\t", "x.xml"), Err(Unrecognised::Empty));
        assert_eq!(
            kind(b"\xFF\xFE<\0M\0", "x.xml"),
            Err(Unrecognised::Utf16Xml)
        );
        assert!(matches!(kind(b"hello\n", "x.csv"), Err(Unrecognised::Unknown(l)) if l == "hello"));
    }
}
