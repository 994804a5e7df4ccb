//! The one error type of the crate.

/// Everything that can go wrong in LTI analysis. Variants name the condition and, where there is
/// one, the parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A parameter or coefficient is NaN or infinite.
    #[error("{0} is not a finite number")]
    NonFinite(&'static str),
    /// A parameter is outside its allowed range.
    #[error("{name} = {value} is out of range: expected {expected}")]
    OutOfRange {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What was expected, in words ("> 0", "in (0, 1)").
        expected: &'static str,
    },
    /// The denominator polynomial is identically zero.
    #[error("the denominator is zero")]
    ZeroDenominator,
    /// The numerator has a higher degree than the denominator: the system is not causal.
    #[error(
        "the system is not proper: numerator degree {num_degree} > denominator degree {den_degree}"
    )]
    NotProper {
        /// Degree of the numerator.
        num_degree: usize,
        /// Degree of the denominator.
        den_degree: usize,
    },
    /// A transfer-function expression could not be parsed.
    #[error("at position {position}: expected {expected}, found {found}")]
    Parse {
        /// Zero-based character position in the expression.
        position: usize,
        /// What the parser expected there.
        expected: String,
        /// What it found.
        found: String,
    },
    /// The system has a pole in the closed right half-plane, so its step response grows without
    /// bound (or oscillates forever on the imaginary axis).
    #[error("the system is unstable: pole at {re} {sign} {im_abs}j", sign = if *im < 0.0 { '-' } else { '+' }, im_abs = im.abs())]
    Unstable {
        /// Real part of the offending pole (1/s).
        re: f64,
        /// Imaginary part of the offending pole (rad/s).
        im: f64,
    },
    /// The response has no finite steady-state value (an integrator, or a zero DC gain where a
    /// step metric needs a non-zero final value).
    #[error("the response has no usable steady-state value ({0})")]
    NoSteadyState(&'static str),
    /// The response is still outside the settling band at the end of the time grid.
    #[error("the response has not settled within the time grid (t_end = {t_end} s)")]
    NotSettled {
        /// End of the grid (s).
        t_end: f64,
    },
    /// An iterative method did not converge.
    #[error("{method} did not converge in {iterations} iterations")]
    DidNotConverge {
        /// The method.
        method: &'static str,
        /// Iterations used.
        iterations: usize,
    },
    /// A polynomial's degree exceeds [`crate::tf::MAX_DEGREE`].
    #[error("degree {degree} is too high: at most {max} is accepted")]
    DegreeTooHigh {
        /// The degree given.
        degree: usize,
        /// The limit.
        max: usize,
    },
    /// A number is finite but outside the magnitudes the analysis can carry through (a
    /// subnormal such as 1e-320, or beyond 1e300, where the next product overflows).
    #[error(
        "{name} = {value:e} is out of range: expected 0 or a magnitude in [{min:e}, {max:e}]",
        min = MIN_MAGNITUDE,
        max = MAX_MAGNITUDE
    )]
    Magnitude {
        /// The number's role.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// An input (file, reader, string) is larger than its documented limit.
    #[error("{what} is larger than the limit of {limit} bytes")]
    InputTooLarge {
        /// What was read.
        what: &'static str,
        /// The limit, bytes.
        limit: u64,
    },
    /// An input could not be read or decoded.
    #[error("{what}: {message}")]
    Input {
        /// What was read.
        what: &'static str,
        /// The reader's or decoder's message.
        message: String,
    },
    /// Two inputs that must have the same length do not.
    #[error("{what}: lengths {left} and {right} differ")]
    LengthMismatch {
        /// What was compared.
        what: &'static str,
        /// First length.
        left: usize,
        /// Second length.
        right: usize,
    },
    /// Too few points for the requested operation.
    #[error("{what}: need at least {needed} points, got {got}")]
    TooFewPoints {
        /// What needed them.
        what: &'static str,
        /// Minimum.
        needed: usize,
        /// Given.
        got: usize,
    },
}

/// Result alias for this crate.
pub type Result<T, E = Error> = core::result::Result<T, E>;

/// Smallest non-zero magnitude accepted at the crate's boundary (coefficients, gains): far
/// above the subnormal range (below 2.2e-308), so squares and products of two such numbers are
/// still representable in practice.
pub const MIN_MAGNITUDE: f64 = 1e-300;

/// Largest magnitude accepted at the crate's boundary.
pub const MAX_MAGNITUDE: f64 = 1e300;

/// Checks that `value` is finite and either 0 or of a magnitude in
/// [[`MIN_MAGNITUDE`], [`MAX_MAGNITUDE`]].
pub fn representable(value: f64, name: &'static str) -> Result<f64> {
    finite(value, name)?;
    let a = value.abs();
    if a != 0.0 && !(MIN_MAGNITUDE..=MAX_MAGNITUDE).contains(&a) {
        return Err(Error::Magnitude { name, value });
    }
    Ok(value)
}

pub(crate) fn finite(value: f64, name: &'static str) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::NonFinite(name))
    }
}
