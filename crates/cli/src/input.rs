//! Reading input files: bounded in size, regular files only.
//!
//! A path given where a file is expected is opened once, checked to be a regular file (so
//! `/dev/zero`, `/dev/urandom`, a FIFO or a folder is refused at once instead of read without
//! end), and read through a limit: past it the command stops with an error naming the flag, the
//! size and the limit. The limits are generous for what each file holds and documented in the
//! README.

use crate::error::{Result, usage_msg};
use std::io::Read;
use std::path::Path;

/// Largest model file (`--plant @FILE.json`), apparatus file or setpoint profile, bytes (1 MiB:
/// a degree-200 polynomial in JSON is under 10 kB).
pub const MAX_SMALL_FILE: u64 = 1 << 20;

/// Largest measured record (`identify --data`, a reference profile), bytes (256 MiB: ten
/// million oscilloscope rows).
pub const MAX_RECORD_FILE: u64 = 256 << 20;

fn size_text(bytes: u64) -> String {
    if bytes >= 1 << 20 {
        format!("{} MiB", bytes >> 20)
    } else {
        format!("{} KiB", bytes >> 10)
    }
}

/// Opens `path` for `flag`, refusing anything but a regular file.
pub fn open(flag: &str, path: &Path) -> Result<std::fs::File> {
    let shown = path.display();
    let f = std::fs::File::open(path)
        .map_err(|e| usage_msg(format!("{flag} {shown}: cannot open it: {e}")))?;
    let meta = f
        .metadata()
        .map_err(|e| usage_msg(format!("{flag} {shown}: cannot inspect it: {e}")))?;
    if !meta.is_file() {
        return Err(usage_msg(format!(
            "{flag} {shown}: expected a regular file (not a folder, device or pipe)"
        )));
    }
    Ok(f)
}

/// A reader over `path` that fails once more than `limit` bytes have been read.
pub fn reader(flag: &str, path: &Path, limit: u64) -> Result<LimitedReader> {
    let f = open(flag, path)?;
    let len = f.metadata().map(|m| m.len()).unwrap_or(0);
    if len > limit {
        return Err(too_big(flag, path, len, limit));
    }
    Ok(LimitedReader {
        inner: f.take(limit + 1),
        limit,
        read: 0,
        what: format!("{flag} {}", path.display()),
    })
}

fn too_big(flag: &str, path: &Path, len: u64, limit: u64) -> crate::error::CliError {
    usage_msg(format!(
        "{flag} {}: the file is {} and the limit for this input is {}",
        path.display(),
        size_text(len),
        size_text(limit)
    ))
}

/// The whole text of `path` for `flag`, at most `limit` bytes, as UTF-8.
pub fn read_text(flag: &str, path: &Path, limit: u64) -> Result<String> {
    let mut r = reader(flag, path, limit)?;
    let mut bytes = Vec::new();
    r.read_to_end(&mut bytes)
        .map_err(|e| usage_msg(format!("{flag} {}: {e}", path.display())))?;
    String::from_utf8(bytes).map_err(|e| {
        usage_msg(format!(
            "{flag} {}: not UTF-8 text (invalid byte at offset {})",
            path.display(),
            e.utf8_error().valid_up_to()
        ))
    })
}

/// A reader with a byte limit: reading past it is an `InvalidData` error naming the input.
pub struct LimitedReader {
    inner: std::io::Take<std::fs::File>,
    limit: u64,
    read: u64,
    what: String,
}

impl Read for LimitedReader {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.read += n as u64;
        if self.read > self.limit {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "{}: grew past the {} limit for this input while being read",
                    self.what,
                    size_text(self.limit)
                ),
            ));
        }
        Ok(n)
    }
}
