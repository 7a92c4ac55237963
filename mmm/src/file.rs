//! Reading model and description files defensively: only regular files, and only up to a size
//! that no real model reaches, so that a path to a device (`/dev/zero`), a FIFO or a runaway file
//! fails at once with an error instead of reading until memory runs out or blocking forever. And
//! [`read_all`]: a large file (an MMM motion database) read on all cores.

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

/// Files at least this large are read on all cores ([`read_all`]).
const PARALLEL_READ_MIN_BYTES: u64 = 2 << 20;

/// The whole of `path`, as [`std::fs::read`] gives it; a large regular file is read in one piece
/// per core at once. Copying a file into fresh memory is bound by the page faults of that memory
/// (a quarter of reading a 50 MB MMM file), and those are taken in parallel this way.
pub fn read_all(path: &Path) -> io::Result<Vec<u8>> {
    let file = std::fs::File::open(path)?;
    let meta = file.metadata()?;
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let parallel = cfg!(unix) && cores > 1 && meta.is_file();
    let len = match usize::try_from(meta.len()) {
        Ok(len) if parallel && meta.len() >= PARALLEL_READ_MIN_BYTES => len,
        // Small files, pipes and devices: one read to the end.
        _ => return std::fs::read(path),
    };
    let mut bytes = vec![0u8; len];
    let piece = len.div_ceil(cores);
    let read = std::thread::scope(|scope| {
        let reads: Vec<_> = bytes
            .chunks_mut(piece)
            .enumerate()
            .map(|(k, chunk)| {
                let file = &file;
                scope.spawn(move || read_exact_at(file, chunk, (k * piece) as u64))
            })
            .collect();
        reads.into_iter().try_for_each(|r| {
            r.join()
                .unwrap_or_else(|_| Err(io::Error::other("reader thread")))
        })
    });
    match read {
        // The file grew or shrank since its length was taken: read it as it is now.
        Ok(()) if read_exact_at(&file, &mut [0], len as u64).is_err() => Ok(bytes),
        Ok(()) => std::fs::read(path),
        Err(e) if e.kind() == io::ErrorKind::UnexpectedEof => std::fs::read(path),
        Err(e) => Err(e),
    }
}

#[cfg(unix)]
fn read_exact_at(file: &std::fs::File, buf: &mut [u8], offset: u64) -> io::Result<()> {
    std::os::unix::fs::FileExt::read_exact_at(file, buf, offset)
}

#[cfg(not(unix))]
fn read_exact_at(_: &std::fs::File, _: &mut [u8], _: u64) -> io::Result<()> {
    Err(io::Error::from(io::ErrorKind::Unsupported))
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
    fn read_all_gives_the_bytes_of_small_and_large_files() {
        let dir = tempfile::tempdir().expect("temp dir");
        // Above the parallel threshold, with an odd length so the pieces differ in size.
        let large: Vec<u8> = (0..(PARALLEL_READ_MIN_BYTES + 12_345))
            .map(|i| (i * 7919 % 251) as u8)
            .collect();
        for (name, bytes) in [
            ("small", &b"<MMM/>"[..]),
            ("large", &large[..]),
            ("empty", &[]),
        ] {
            let file = dir.path().join(name);
            std::fs::write(&file, bytes).expect("write");
            assert!(read_all(&file).expect("reads") == bytes, "{name}");
        }
        let missing = read_all(&dir.path().join("missing")).expect_err("no file");
        assert_eq!(missing.kind(), io::ErrorKind::NotFound);
    }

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
