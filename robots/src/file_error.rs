//! What can go wrong with any robot file before its format's own rules apply: reading it, its XML,
//! its root element. URDF and MJCF errors carry it ([`crate::UrdfError::File`],
//! [`crate::mjcf::MjcfError::File`]).

/// A robot file that could not be read, is no well-formed XML or has another format's root.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FileError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file, or `<string>`.
        file: String,
        /// Why it could not be read.
        source: std::io::Error,
    },
    /// The text is not well-formed XML (or nests too deep).
    #[error("{file}: not well-formed XML at byte {offset}: {message}")]
    Xml {
        /// The file, or `<string>`.
        file: String,
        /// Byte offset of the problem from the start of the file, 0-based.
        offset: u64,
        /// The XML parser's message.
        message: String,
    },
    /// The root element is another format's (a Simox or MuJoCo file given as URDF, say).
    #[error("{file}: root element is <{root}>, expected <{expected}>")]
    WrongRoot {
        /// The file, or `<string>`.
        file: String,
        /// The root element's name (its first 60 characters).
        root: String,
        /// The format's root element.
        expected: &'static str,
    },
}

impl FileError {
    /// A [`FileError::WrongRoot`] naming at most the first 60 characters of `root`.
    pub fn wrong_root(file: &str, root: &str, expected: &'static str) -> FileError {
        FileError::WrongRoot {
            file: file.to_owned(),
            root: root.chars().take(60).collect(),
            expected,
        }
    }
}
