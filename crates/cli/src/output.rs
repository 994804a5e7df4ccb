//! Writing results: to standard output or, atomically, to a file.
//!
//! Every file the binary writes goes through [`write_atomic`] (or [`write_with`]):
//!
//! - the target is checked first ([`check_target`]): an existing symbolic link, folder, device,
//!   pipe or socket is refused — never replaced — and an existing regular file only with
//!   `--force`; a parent that is missing or not a folder is named as such;
//! - the bytes go to a temporary file created in the target's folder with a random name and
//!   `O_EXCL` (the `tempfile` crate), flushed and synced, then renamed over the target, so a
//!   reader never sees half a file and a planted symlink at a guessable name is never followed;
//! - the temporary file is removed on every failure, and by the signal handler
//!   ([`install_signal_cleanup`]) when the process is interrupted (SIGINT, SIGTERM, SIGHUP).
//!
//! Commands call [`check_target`] for every output before they compute, so a bad `--plot`
//! path is reported before a long run and nothing is written when any check fails.

use crate::error::{Result, failure, usage_msg};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Output format of a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Human-readable text.
    Text,
    /// JSON for machines.
    Json,
    /// CSV (the time series or table behind the command).
    Csv,
}

/// Temporary files being written right now, removed by the signal handler.
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Installs the handler that removes half-written temporary files when the process is
/// interrupted, then exits with 130 (as a shell reports SIGINT). Not for the dashboard, which
/// handles Ctrl-C itself to shut down gracefully.
pub fn install_signal_cleanup() {
    // Failing to install (a handler already set) only loses the clean-up, not correctness.
    let _ = ctrlc::set_handler(|| {
        remove_pending();
        std::process::exit(130);
    });
}

/// Removes every pending temporary file (the signal handler's work).
fn remove_pending() {
    let pending = match PENDING.lock() {
        Ok(g) => g.clone(),
        Err(poisoned) => poisoned.into_inner().clone(),
    };
    for p in pending {
        let _ = std::fs::remove_file(p);
    }
}

fn track(path: &Path, on: bool) {
    let mut g = match PENDING.lock() {
        Ok(g) => g,
        Err(poisoned) => poisoned.into_inner(),
    };
    if on {
        g.push(path.to_path_buf());
    } else {
        g.retain(|p| p != path);
    }
}

/// The folder a target lives in (`.` for a bare file name).
fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Checks that `path` can be written by this binary: its folder exists and is a folder, and the
/// path is either absent or an existing regular file with `overwrite`. A symbolic link, a
/// folder, a device, a pipe or a socket is refused whatever `overwrite` says. `flag` names the
/// flag the user gave (`--out`, `--plot`).
pub fn check_target(flag: &str, path: &Path, overwrite: bool) -> Result<()> {
    let shown = path.display();
    if path.as_os_str().is_empty() {
        return Err(usage_msg(format!("{flag}: expected a file path, got ''")));
    }
    if path.file_name().is_none() {
        return Err(usage_msg(format!(
            "{flag} {shown}: expected a file path, not a folder"
        )));
    }
    let dir = folder_of(path);
    match std::fs::metadata(&dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(usage_msg(format!(
                "{flag} {shown}: {} is not a folder",
                dir.display()
            )));
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(usage_msg(format!(
                "{flag} {shown}: the folder {} does not exist",
                dir.display()
            )));
        }
        Err(e) => {
            return Err(usage_msg(format!(
                "{flag} {shown}: cannot reach the folder {}: {e}",
                dir.display()
            )));
        }
    }
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(usage_msg(format!("{flag} {shown}: cannot inspect it: {e}"))),
        Ok(m) if m.file_type().is_symlink() => Err(usage_msg(format!(
            "{flag} {shown} is a symbolic link; piezogrip never replaces links or writes \
             through them: give the path of a regular file"
        ))),
        Ok(m) if !m.is_file() => Err(usage_msg(format!(
            "{flag} {shown} exists and is not a regular file (a folder, device, pipe or \
             socket); give the path of a regular file"
        ))),
        Ok(_) if !overwrite => Err(usage_msg(format!(
            "{flag} {shown} already exists (pass --force to replace it)"
        ))),
        Ok(_) => Ok(()),
    }
}

/// Writes `bytes` to `path` atomically (see the module doc). Refuses to replace an existing file
/// unless `overwrite`.
pub fn write_atomic(path: &Path, bytes: &[u8], overwrite: bool) -> Result<()> {
    write_with(path, overwrite, |w| w.write_all(bytes))
}

/// Writes what `fill` produces to `path` atomically, streaming through a buffered temporary
/// file, so large outputs need not be held in memory.
pub fn write_with(
    path: &Path,
    overwrite: bool,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    check_target("output", path, overwrite)?;
    let ctx = format!("cannot write {}", path.display());
    let dir = folder_of(path);
    let tmp = tempfile::Builder::new()
        .prefix(".piezogrip-")
        .suffix(".tmp")
        .tempfile_in(&dir)
        .map_err(failure(ctx.clone()))?;
    let tmp_path = tmp.path().to_path_buf();
    track(&tmp_path, true);
    let result = (|| -> std::io::Result<tempfile::NamedTempFile> {
        let mut tmp = tmp;
        {
            let mut w = std::io::BufWriter::with_capacity(1 << 16, tmp.as_file_mut());
            fill(&mut w)?;
            w.flush()?;
        }
        // Keep an existing file's permissions; a new file gets the usual 0644 (the temporary
        // file was created 0600).
        let mode = std::fs::metadata(path)
            .map(|m| m.permissions())
            .unwrap_or_else(|_| default_permissions());
        tmp.as_file().set_permissions(mode)?;
        tmp.as_file().sync_all()?;
        Ok(tmp)
    })();
    let outcome = match result {
        Ok(tmp) => {
            // The target may have changed while we computed: check again just before.
            check_target("output", path, overwrite)?;
            if overwrite {
                tmp.persist(path).map(|_| ()).map_err(|e| e.error)
            } else {
                tmp.persist_noclobber(path).map(|_| ()).map_err(|e| e.error)
            }
        }
        Err(e) => Err(e),
    };
    track(&tmp_path, false);
    outcome.map_err(failure(ctx))
}

fn default_permissions() -> std::fs::Permissions {
    use std::os::unix::fs::PermissionsExt;
    std::fs::Permissions::from_mode(0o644)
}

/// Where a command's main output goes.
pub struct Sink {
    path: Option<PathBuf>,
    overwrite: bool,
}

impl Sink {
    /// Standard output, or the file `path`.
    pub fn new(path: Option<PathBuf>, overwrite: bool) -> Self {
        Self { path, overwrite }
    }

    /// Emits the whole output.
    pub fn emit(&self, text: &str) -> Result<()> {
        match &self.path {
            Some(p) => write_atomic(p, text.as_bytes(), self.overwrite),
            None => stdout(text),
        }
    }
}

/// Writes `text` to standard output. A closed pipe (`| head`, `| true`) ends the output quietly,
/// as `grep` does; any other failure (a full disk, `> /dev/full`) is a failure with a message —
/// never a panic, which `print!` would give.
pub fn stdout(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r.map_err(failure("cannot write to standard output")),
    }
}

/// One line to standard error (progress notes, the final error). Standard error that cannot be
/// written to is ignored: there is nowhere left to report it.
pub fn note(line: impl std::fmt::Display) {
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "{line}");
}

/// JSON text of a serializable value, with a trailing newline.
pub fn json<T: serde::Serialize>(value: &T) -> Result<String> {
    let mut s = serde_json::to_string_pretty(value).map_err(failure("cannot encode JSON"))?;
    s.push('\n');
    Ok(s)
}

/// A plain-text table with aligned columns.
pub fn table(headers: &[&str], rows: &[Vec<String>]) -> String {
    let n = headers.len();
    let mut w: Vec<usize> = headers.iter().map(|h| h.chars().count()).collect();
    for r in rows {
        for (i, c) in r.iter().enumerate().take(n) {
            w[i] = w[i].max(c.chars().count());
        }
    }
    let line = |cells: Vec<String>| {
        let mut s = String::new();
        for (i, c) in cells.iter().enumerate() {
            let pad = w[i].saturating_sub(c.chars().count());
            s.push_str(c);
            if i + 1 < cells.len() {
                s.push_str(&" ".repeat(pad + 2));
            }
        }
        s.trim_end().to_string() + "\n"
    };
    let mut out = line(headers.iter().map(|h| h.to_string()).collect());
    out.push_str(&line(w.iter().map(|&k| "-".repeat(k)).collect()));
    for r in rows {
        out.push_str(&line(r.clone()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pending_files_are_removed_by_the_handler_routine() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join(".piezogrip-x.tmp");
        std::fs::write(&p, b"half").unwrap();
        track(&p, true);
        remove_pending();
        track(&p, false);
        assert!(!p.exists());
    }
}
