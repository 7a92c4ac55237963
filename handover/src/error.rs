//! One error type for the crate; every variant names the motion, marker, file offset or parameter at fault.

use std::path::PathBuf;

/// Errors of building, loading, searching and evaluating a handover database.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A motion of this name is not in the file.
    #[error("motion `{name}` not found in clip `{clip}`")]
    MissingMotion {
        /// The clip (file) searched.
        clip: String,
        /// The motion name asked for.
        name: String,
    },
    /// The motion has no MoCapMarker sensor.
    #[error("motion `{motion}` has no MoCapMarker sensor")]
    NoMarkers {
        /// Name of the motion.
        motion: String,
    },
    /// A selected marker is not recorded by the motion.
    #[error("motion `{motion}` has no marker `{label}`")]
    MissingLabel {
        /// Name of the motion.
        motion: String,
        /// The marker label asked for.
        label: String,
    },
    /// The marker selection matched no marker.
    #[error("marker selection `{selection}` matches no marker of motion `{motion}`")]
    EmptySelection {
        /// Name of the motion.
        motion: String,
        /// The selection as given.
        selection: String,
    },
    /// A marker is never recorded in the clip, so it cannot be gap-filled.
    #[error("marker `{label}` of motion `{motion}` is never present")]
    NeverPresent {
        /// Name of the motion.
        motion: String,
        /// The marker label without a single sample.
        label: String,
    },
    /// Passer and receiver disagree on frame count or the motion is too short.
    #[error("clip `{clip}`: {reason}")]
    BadClip {
        /// Name of the clip.
        clip: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A parameter is out of range.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParam {
        /// Name of the parameter.
        name: &'static str,
        /// The allowed range or why the value is rejected.
        reason: String,
    },
    /// The database file is corrupt, truncated or of another version.
    #[error("database file: {kind} at byte offset {offset}")]
    Corrupt {
        /// Byte offset in the file where the problem was found.
        offset: u64,
        /// What was found there (bad magic, version, checksum, truncation, …).
        kind: String,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file read or written.
        path: PathBuf,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The `--group-by` pattern does not compile.
    #[error("invalid group-by pattern: {0}")]
    Regex(#[from] regex::Error),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub(crate) fn corrupt(offset: usize, kind: impl Into<String>) -> Self {
        Error::Corrupt {
            offset: offset as u64,
            kind: kind.into(),
        }
    }

    pub(crate) fn param(name: &'static str, reason: impl Into<String>) -> Self {
        Error::InvalidParam {
            name,
            reason: reason.into(),
        }
    }
}
