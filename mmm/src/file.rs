//! Reading model and description files defensively: only regular files, and only up to a size
//! that no real model reaches, so that a path to a device (`/dev/zero`), a FIFO or a runaway file
//! fails at once with an error instead of reading until memory runs out or blocking forever.

use std::io::{self, Read};
use std::path::Path;

/// Largest model file read (Simox, URDF): real ones are well under 10 MiB.
pub const MAX_MODEL_BYTES: u64 = 64 << 20;

/// The bytes of `path` if it is a regular file (symbolic links followed) of at most `max_bytes`.
///
/// The size is checked both before reading and while reading (a file may grow in between). Errors
/// are [`io::ErrorKind::InvalidInput`] for a path that is not a regular file and
/// [`io::ErrorKind::FileTooLarge`] for a file above the limit; callers add the path.
pub fn read_regular(path: &Path, max_bytes: u64) -> io::Result<Vec<u8>> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "not a regular file (a directory, device or pipe)",
        ));
    }
    let too_large = || {
        io::Error::new(
            io::ErrorKind::FileTooLarge,
            format!("larger than the {} MiB read at most", max_bytes >> 20),
        )
    };
    if meta.len() > max_bytes {
        return Err(too_large());
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)?
        .take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_large());
    }
    Ok(bytes)
}

/// [`read_regular`] as UTF-8 text ([`io::ErrorKind::InvalidData`] when it is not).
pub fn read_regular_text(path: &Path, max_bytes: u64) -> io::Result<String> {
    String::from_utf8(read_regular(path, max_bytes)?)
        .map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_regular_files_only_and_up_to_the_limit() {
        let dir = tempfile::tempdir().expect("temp dir");
        let file = dir.path().join("m.xml");
        std::fs::write(&file, b"0123456789").expect("write");
        assert_eq!(read_regular(&file, 10).expect("fits"), b"0123456789");
        let err = read_regular(&file, 9).expect_err("too large");
        assert_eq!(err.kind(), io::ErrorKind::FileTooLarge);
        let err = read_regular(dir.path(), 10).expect_err("a directory");
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
        let zero = Path::new("/dev/zero");
        if zero.exists() {
            let err = read_regular(zero, MAX_MODEL_BYTES).expect_err("a device");
            assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
        }
        std::fs::write(&file, b"\xff").expect("write");
        let err = read_regular_text(&file, 10).expect_err("not UTF-8");
        assert_eq!(err.kind(), io::ErrorKind::InvalidData);
    }
}
