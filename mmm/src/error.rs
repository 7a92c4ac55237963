//! Errors of the MMM XML reader and of model loading, with the place they occurred.

use std::fmt;
use std::path::PathBuf;

/// Where in a document a problem is: file, line and column (1-based), byte offset and the element
/// path (`MMM/Motion[2]/Sensors/Sensor[1]/Data/Measurement[17]/JointPosition`, indices 1-based among
/// siblings of the same name).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Location {
    pub file: Option<PathBuf>,
    pub line: usize,
    pub column: usize,
    pub byte_offset: usize,
    pub element_path: String,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.file {
            Some(p) => write!(f, "{}:{}:{}", p.display(), self.line, self.column)?,
            None => write!(f, "{}:{}", self.line, self.column)?,
        }
        if !self.element_path.is_empty() {
            write!(f, " ({})", self.element_path)?;
        }
        Ok(())
    }
}

/// What is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ProblemKind {
    #[error("malformed XML: {0}")]
    Syntax(String),
    #[error("unexpected end of file")]
    UnexpectedEof,
    #[error("root element is <{0}>, expected <MMM>")]
    NotMmm(String),
    #[error("missing required element <{0}>")]
    MissingElement(&'static str),
    #[error("missing required attribute `{0}`")]
    MissingAttribute(&'static str),
    #[error("`{value}` is not a finite number")]
    NotANumber { value: String },
    #[error("expected {expected} values, found {found}")]
    WrongCount { expected: usize, found: usize },
    #[error("timestep {current} s does not increase after {previous} s")]
    TimeNotIncreasing { previous: f64, current: f64 },
    #[error("duplicate joint `{0}`")]
    DuplicateJoint(String),
    #[error("MMM version `{0}` is not one this reader reads (legacy, written without a version attribute, and 2.0)")]
    UnknownVersion(String),
    #[error("nesting deeper than {0} elements")]
    TooDeep(usize),
    #[error("{0}")]
    Other(String),
}

/// One problem found in a document.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub location: Location,
    pub kind: ProblemKind,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.location, self.kind)
    }
}

/// Error of reading an MMM document: the first problem, and how many there were in all
/// ([`crate::xml::validate_bytes`] lists every one).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{first}{}", if *.count > 1 { format!(" (and {} more problems)", .count - 1) } else { String::new() })]
    Invalid { first: Box<Problem>, count: usize },
}

impl Error {
    /// The first problem, for [`Error::Invalid`].
    pub fn problem(&self) -> Option<&Problem> {
        match self {
            Error::Invalid { first, .. } => Some(first),
            Error::Io { .. } => None,
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
