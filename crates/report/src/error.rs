//! The report's error type.

/// What can stop a figure or the report.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An analysis step failed.
    #[error(transparent)]
    Lti(#[from] piezogrip_lti::Error),
    /// A tuning step failed.
    #[error(transparent)]
    Tune(#[from] piezogrip_tune::Error),
    /// The reproduction failed.
    #[error(transparent)]
    Reproduce(#[from] piezogrip_reproduce::Error),
    /// A figure could not be drawn.
    #[error("figure {name}: {source}")]
    Plot {
        /// The figure.
        name: String,
        /// Why.
        source: piezogrip_plot::Error,
    },
    /// A figure cannot be computed for these models.
    #[error("{0}")]
    NotAvailable(String),
    /// Another part failed (the simulator, the identifier).
    #[error("{0}")]
    Other(String),
}

/// Result alias.
pub type Result<T, E = Error> = core::result::Result<T, E>;
