//! The tuner's error type.

use crate::eval::Metrics;

/// Everything that can go wrong while tuning.
#[derive(Debug, Clone, thiserror::Error)]
pub enum Error {
    /// A bound or limit is NaN or infinite.
    #[error("{0} is not a finite number")]
    NonFinite(&'static str),
    /// A search box or parameter is out of range.
    #[error("{name} = {value} is invalid: expected {expected}")]
    Invalid {
        /// Which parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// No point of the box meets every constraint; the closest one found is attached.
    #[error("no gains in the box meet the constraints; closest: K = {:.4}, ℓ = {:.4} ({})", closest.gain, closest.rate_gain, closest.describe_violation())]
    Infeasible {
        /// The point with the smallest total violation.
        closest: Box<Metrics>,
        /// The constraints that it violates, by name.
        violated: Vec<String>,
    },
    /// The search could not narrow the box down to a resolved optimum within its zoom levels:
    /// refused rather than answered.
    #[error("the search could not resolve the optimum in the gain box {}..{} after {levels} zoom levels; narrow the box", gain.0, gain.1)]
    Unresolved {
        /// The K box searched.
        gain: (f64, f64),
        /// Zoom levels used.
        levels: usize,
    },
    /// An analysis step failed.
    #[error(transparent)]
    Lti(#[from] piezogrip_lti::Error),
    /// Something outside the linear model failed (the apparatus file, the simulator).
    #[error("{0}")]
    Other(String),
}

/// Result alias.
pub type Result<T, E = Error> = core::result::Result<T, E>;
