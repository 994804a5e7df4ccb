//! The crate's error.

use std::path::PathBuf;

/// What can go wrong around the emulated processor.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A tool is not installed.
    #[error("{tool} not found ({why}): install it with `{install}` (or run `bash .ci/cross.sh`)")]
    MissingTool {
        /// The program.
        tool: String,
        /// What the OS said.
        why: String,
        /// The install command.
        install: &'static str,
    },
    /// The firmware image has not been built.
    #[error(
        "firmware image not found at {0}: build it with `bash .ci/cross.sh` (Debian packages rustc-web cargo-web rust-web-src lld-22)"
    )]
    MissingImage(PathBuf),
    /// QEMU exited.
    #[error("QEMU exited ({status}) {context}; its stderr: {stderr}")]
    Crashed {
        /// Exit status.
        status: String,
        /// When.
        context: String,
        /// What it printed.
        stderr: String,
    },
    /// No answer in time.
    #[error("no answer from the firmware within {timeout_ms} ms {context} (QEMU hung?)")]
    Timeout {
        /// The timeout, ms.
        timeout_ms: u128,
        /// When.
        context: String,
    },
    /// The device answered something else than the protocol says.
    #[error("unexpected answer {got} to {to}")]
    Unexpected {
        /// What came.
        got: String,
        /// To what.
        to: String,
    },
    /// The device reported an error.
    #[error("device: {0}")]
    Device(piezogrip_link::LinkError),
    /// The device panicked (motor stopped).
    #[error("the firmware panicked and halted (motor stopped) {0}")]
    Halted(String),
    /// A bad option.
    #[error("invalid {parameter} = {value}: expected {expected}")]
    InvalidOption {
        /// Which.
        parameter: &'static str,
        /// The value.
        value: f64,
        /// What is accepted.
        expected: String,
    },
    /// The simulator failed.
    #[error(transparent)]
    Sim(#[from] piezogrip_sim::Error),
    /// Socket or process I/O.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The error.
        source: std::io::Error,
    },
}

/// The crate's result.
pub type Result<T> = std::result::Result<T, Error>;

pub(crate) fn io(context: impl Into<String>) -> impl FnOnce(std::io::Error) -> Error {
    let context = context.into();
    move |source| Error::Io { context, source }
}
