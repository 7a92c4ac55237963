//! MMM motion XML: legacy and 2.0, read by a streaming parser and written back losslessly.
//!
//! ```
//! let text = r#"<MMM version="2.0"><Motion name="m"><Model path="mmm.xml"/><Sensors>
//!   <Sensor type="Kinematic" version="1.0"><Configuration><Joint name="BPx_joint"/></Configuration>
//!   <Data><Measurement timestep="0"><JointPosition>0.25</JointPosition></Measurement></Data></Sensor>
//! </Sensors></Motion></MMM>"#;
//! let file = mmm::xml::from_bytes(text.as_bytes()).unwrap();
//! let k = file.motions[0].kinematic_sensors().next().unwrap();
//! assert_eq!(k.frame(0), &[0.25]);
//!
//! let mut out = Vec::new();
//! mmm::xml::write(&file, &mut out, mmm::Format::V2).unwrap();
//! assert_eq!(mmm::xml::from_bytes(&out).unwrap(), file);
//! ```

mod events;
mod reader;
mod writer;

use std::io::Write;
use std::path::Path;

pub use crate::element::{XmlElement, XmlNode};
pub use writer::{format_f64, write_legacy, write_v2};

use crate::error::{Error, Problem, Result};
use crate::motion::{Format, MotionFile};

/// Read an MMM document from bytes. Fails with the first problem (and the count of all).
pub fn from_bytes(bytes: &[u8]) -> Result<MotionFile> {
    read_impl(bytes, None)
}

/// Read an MMM document from a reader (a pipe, an archive member); [`from_bytes`] of all it gives.
pub fn from_reader(mut reader: impl std::io::Read) -> Result<MotionFile> {
    let mut bytes = Vec::new();
    reader.read_to_end(&mut bytes).map_err(|source| Error::Io {
        path: "<reader>".into(),
        source,
    })?;
    read_impl(&bytes, None)
}

/// Read an MMM file. Errors name the file, line, column and element path.
pub fn read(path: impl AsRef<Path>) -> Result<MotionFile> {
    let path = path.as_ref();
    let bytes = crate::file::read_all(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    read_impl(&bytes, Some(path))
}

fn read_impl(bytes: &[u8], path: Option<&Path>) -> Result<MotionFile> {
    let (file, mut problems, count) = parse(bytes, path);
    if problems.is_empty() {
        Ok(file)
    } else {
        let first = Box::new(problems.swap_remove(0));
        Err(Error::Invalid { first, count })
    }
}

/// Every problem of a document (empty when it is valid), with what could be read.
pub fn validate_bytes(bytes: &[u8], path: Option<&Path>) -> (MotionFile, Vec<Problem>) {
    let (file, problems, _) = parse(bytes, path);
    (file, problems)
}

/// [`validate_bytes`] with the root's children cut into at most `pieces` parts read on their
/// own threads whatever the document's size. For fuzzing and tests: it must equal the serial read.
#[doc(hidden)]
pub fn validate_bytes_in_pieces(
    bytes: &[u8],
    path: Option<&Path>,
    pieces: usize,
) -> (MotionFile, Vec<Problem>) {
    let parsed = parse_with(bytes, path, reader::Split::Forced(pieces));
    (parsed.file, parsed.problems)
}

fn parse(bytes: &[u8], path: Option<&Path>) -> (MotionFile, Vec<Problem>, usize) {
    let parsed = parse_with(bytes, path, reader::Split::Machine);
    (parsed.file, parsed.problems, parsed.count)
}

/// A read document: what could be read, the problems kept, the count of all, how it was read.
struct Parsed {
    file: MotionFile,
    problems: Vec<Problem>,
    count: usize,
    /// Read in pieces on several threads (false: serially, at once or after a failed split).
    #[cfg_attr(not(test), allow(dead_code))]
    in_pieces: bool,
}

fn parse_with(bytes: &[u8], path: Option<&Path>, split: reader::Split) -> Parsed {
    let mut events = events::Events::new(bytes, path);
    let (file, in_pieces) = match reader::parse(&mut events, split) {
        Ok(file) => (file, events.read_in_pieces()),
        Err(reader::Fallback) => {
            events = events::Events::new(bytes, path);
            // A serial read never falls back.
            let file = reader::parse(&mut events, reader::Split::Serial).unwrap_or_default();
            (file, false)
        }
    };
    if !events.seen_root() && events.problems.is_empty() {
        events.problem_at(0, crate::error::ProblemKind::MissingElement("MMM"));
    }
    Parsed {
        file,
        count: events.problem_count,
        problems: events.problems,
        in_pieces,
    }
}

/// Write a document in the given dialect.
///
/// Writing [`Format::Legacy`] expects legacy-shaped motions (see [`write_legacy`]); use
/// [`crate::convert::to_legacy`] to get there from any motion.
pub fn write(file: &MotionFile, sink: impl Write, format: Format) -> std::io::Result<()> {
    match format {
        Format::V2 => write_v2(file, sink),
        Format::Legacy => write_legacy(file, sink),
    }
}

#[cfg(test)]
mod tests;
