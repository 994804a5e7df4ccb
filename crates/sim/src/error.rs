//! The crate's one error type.

/// Everything that can go wrong setting up or running a simulation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// The apparatus or an initial condition is invalid.
    #[error(transparent)]
    Plant(#[from] piezogrip_plant::Error),
    /// A linear-model computation failed.
    #[error("linear model: {0}")]
    Lti(#[from] piezogrip_lti::Error),
    /// The firmware rejected its configuration (the error names the parameter).
    #[error("firmware configuration: {0}")]
    Firmware(#[from] piezogrip_firmware::Error),
    /// A run option is out of range.
    #[error("{parameter} = {value} is out of range: allowed {allowed}")]
    InvalidOption {
        /// Which option.
        parameter: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range.
        allowed: String,
    },
    /// An unknown scenario name.
    #[error("unknown scenario {0:?}: expected dc-response, open-loop-step, force-step or impact")]
    UnknownScenario(String),
    /// The run left the physically possible region (a state not finite, or beyond its bounds):
    /// it stopped at `time`, with the state as it was.
    #[error("the simulation diverged at t = {time} s: {state}")]
    Diverged {
        /// Time of the first bad step, s.
        time: f64,
        /// The plant state at that step.
        state: String,
    },
}

/// Result alias for this crate.
pub type Result<T, E = Error> = core::result::Result<T, E>;
