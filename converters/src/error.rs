//! One error type for every capture reader: which file, where in it, and what is wrong.

use std::fmt;
use std::path::PathBuf;

/// Where in a file a problem was found.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Place {
    /// The file as a whole (e.g. it is empty or too short).
    File,
    /// A byte offset from the start of the file.
    Byte(u64),
    /// A C3D parameter, `GROUP:NAME`.
    Parameter {
        /// The group's name.
        group: String,
        /// The parameter's name.
        name: String,
    },
    /// A 1-based line of a text file.
    Line(usize),
    /// A 1-based line and 1-based column (cell) of a text file.
    Cell {
        /// The line, 1-based.
        line: usize,
        /// The column, 1-based.
        column: usize,
    },
    /// A 0-based frame of the data section.
    Frame(usize),
    /// A named member of an archive (an array of an `.npz`).
    Member(String),
}

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Place::File => write!(f, "file"),
            Place::Byte(b) => write!(f, "byte {b}"),
            Place::Parameter { group, name } => write!(f, "parameter {group}:{name}"),
            Place::Line(l) => write!(f, "line {l}"),
            Place::Cell { line, column } => write!(f, "line {line}, column {column}"),
            Place::Frame(i) => write!(f, "frame {i}"),
            Place::Member(name) => write!(f, "array `{name}`"),
        }
    }
}

/// A problem found while parsing bytes, before it is tied to a file name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParseError {
    /// Where the problem is.
    pub at: Place,
    /// What is wrong, for the user.
    pub what: String,
}

impl ParseError {
    /// A problem at `at`, described by `what`.
    pub fn new(at: Place, what: impl Into<String>) -> Self {
        ParseError {
            at,
            what: what.into(),
        }
    }

    /// Attach the file name.
    pub fn in_file(self, path: impl Into<PathBuf>) -> CaptureError {
        CaptureError::Parse {
            path: path.into(),
            at: self.at,
            what: self.what,
        }
    }
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.at, self.what)
    }
}

impl std::error::Error for ParseError {}

/// Why a capture file could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CaptureError {
    /// The file could not be opened or read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file's content is malformed at `at`.
    #[error("{}: {at}: {what}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// Where in it.
        at: Place,
        /// What is wrong, for the user.
        what: String,
    },
    /// Neither the magic bytes, the extension nor the header names a supported format.
    #[error("{}: unknown capture format ({reason})", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
        /// What was looked at and not recognised.
        reason: String,
    },
}

impl CaptureError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        CaptureError::Io {
            path: path.into(),
            source,
        }
    }

    /// The place of a parse error, if this is one.
    pub fn place(&self) -> Option<&Place> {
        match self {
            CaptureError::Parse { at, .. } => Some(at),
            _ => None,
        }
    }
}
