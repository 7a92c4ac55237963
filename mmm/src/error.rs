//! Errors of the MMM XML reader and of model loading, with the place they occurred.

use std::fmt;
use std::path::PathBuf;

/// Where in a document a problem is: file, line and column (1-based), byte offset and the element
/// path (`MMM/Motion[2]/Sensors/Sensor[1]/Data/Measurement[17]/JointPosition`, indices 1-based among
/// siblings of the same name).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Location {
    /// The file read, or `None` for a document read from memory.
    pub file: Option<PathBuf>,
    /// Line, 1-based.
    pub line: usize,
    /// Column in characters (not bytes), 1-based.
    pub column: usize,
    /// Byte offset from the start of the document, 0-based.
    pub byte_offset: usize,
    /// Path of the element the problem is in; empty when it is outside any element.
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
    /// The text is not well-formed XML (bad syntax, an unknown entity, a second root, text outside
    /// the root); holds what is wrong.
    #[error("malformed XML: {0}")]
    Syntax(String),
    /// The document ends inside an element.
    #[error("unexpected end of file")]
    UnexpectedEof,
    /// The root element is not `<MMM>`; holds the root's name.
    #[error("root element is <{0}>, expected <MMM>")]
    NotMmm(String),
    /// A required element is absent; holds its name.
    #[error("missing required element <{0}>")]
    MissingElement(&'static str),
    /// A required attribute is absent; holds its name.
    #[error("missing required attribute `{0}`")]
    MissingAttribute(&'static str),
    /// A value that must be a number does not parse as one, or is NaN or infinite.
    #[error("`{value}` is not a finite number")]
    NotANumber {
        /// The offending text, cut after 40 characters.
        value: String,
    },
    /// A value list has the wrong number of entries (e.g. a `JointPosition` with fewer values than
    /// the motion has joints).
    #[error("expected {expected} values, found {found}")]
    WrongCount {
        /// Entries required.
        expected: usize,
        /// Entries present.
        found: usize,
    },
    /// A measurement's timestep is not greater than the one before it.
    #[error("timestep {current} s does not increase after {previous} s")]
    TimeNotIncreasing {
        /// The timestep before, in seconds.
        previous: f64,
        /// The offending timestep, in seconds.
        current: f64,
    },
    /// A joint is named twice in a joint list; holds the name.
    #[error("duplicate joint `{0}`")]
    DuplicateJoint(String),
    /// The `<MMM version="…">` is neither absent (legacy) nor 2.0; holds the version given.
    #[error("MMM version `{0}` is not one this reader reads (legacy, written without a version attribute, and 2.0)")]
    UnknownVersion(String),
    /// Elements nest deeper than the reader allows; holds that limit.
    #[error("nesting deeper than {0} elements")]
    TooDeep(usize),
    /// Any other structural problem, described in words (a repeated element, `JointOrder` after
    /// `MotionFrames`, …).
    #[error("{0}")]
    Other(String),
}

/// One problem found in a document.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Where the problem is.
    pub location: Location,
    /// What the problem is.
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
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file that was being read.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The document was read but has problems.
    #[error("{first}{}", if *.count > 1 { format!(" (and {} more problems)", .count - 1) } else { String::new() })]
    Invalid {
        /// The first problem in document order.
        first: Box<Problem>,
        /// How many problems were found in all, `first` included.
        count: usize,
    },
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

/// A result whose error is, by default, this module's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// The error and its causes, `a: b: c`, as the CLI prints it after `error:` and the Python
/// package's exceptions carry it. Each cause is said once: an I/O error wrapped by a library error
/// that prints it too would otherwise read "Is a directory (os error 21): Is a directory (os error
/// 21)".
pub fn message(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = String::new();
    let mut cause = Some(e);
    while let Some(error) = cause {
        cause = error.source();
        let part = error.to_string();
        if part.is_empty() || text.contains(&part) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&part);
    }
    shorten_long_words(&text)
}

/// Words (paths, labels) longer than this are shortened in messages.
const LONG_WORD: usize = 120;

/// Every word longer than [`LONG_WORD`] characters as its start, `…` and its end, so that a
/// 4,000-character path or label cannot bury the message.
fn shorten_long_words(text: &str) -> String {
    if text
        .split_whitespace()
        .all(|w| w.chars().count() <= LONG_WORD)
    {
        return text.to_owned();
    }
    let mut out = String::with_capacity(text.len().min(4096));
    let mut word = String::new();
    let flush = |word: &mut String, out: &mut String| {
        let n = word.chars().count();
        if n > LONG_WORD {
            let head: String = word.chars().take(50).collect();
            let tail: String = word.chars().skip(n - 50).collect();
            out.push_str(&format!("{head}…{tail}"));
        } else {
            out.push_str(word);
        }
        word.clear();
    };
    for c in text.chars() {
        if c.is_whitespace() {
            flush(&mut word, &mut out);
            out.push(c);
        } else {
            word.push(c);
        }
    }
    flush(&mut word, &mut out);
    out
}

#[cfg(test)]
mod long_word_tests {
    #[test]
    fn long_words_are_shortened() {
        let long = "a".repeat(4000);
        let text = super::shorten_long_words(&format!("{long}.xml: not found"));
        assert!(text.chars().count() < 120, "{text}");
        assert!(text.ends_with("a.xml: not found") && text.contains('…'));
        assert_eq!(
            super::shorten_long_words("short words stay"),
            "short words stay"
        );
    }
}
