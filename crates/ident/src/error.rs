//! The one error type of the crate.
//!
//! Every variant names the condition and, where the data came from a CSV file, the **1-based line
//! number as a text editor shows it** (counting the header, units rows, comment and blank lines)
//! and the column, so that the CLI can print one line a user can act on.

/// Everything that can go wrong while reading records and fitting models to them.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// The byte stream could not be read.
    #[error("could not read the data: {0}")]
    Read(String),
    /// The text holds no header or data line at all.
    #[error("no data: the file has no header or data lines")]
    Empty,
    /// A column named by the options is not in the header.
    #[error("line {line}: no column {column} in the header (columns: {available})")]
    MissingColumn {
        /// Line of the header (or of the first data line of a headerless file).
        line: usize,
        /// The column asked for, as given (`'CH2'` or `#3`).
        column: String,
        /// The columns the header does have, comma-separated.
        available: String,
    },
    /// A data row is shorter than the column asked for.
    #[error("line {line}: the row has {fields} fields, so column {column} is missing")]
    MissingField {
        /// Line of the row.
        line: usize,
        /// The column.
        column: String,
        /// How many fields the row has.
        fields: usize,
    },
    /// A value is not a number.
    #[error("line {line}, column {column}: '{value}' is not a number")]
    BadNumber {
        /// Line of the row.
        line: usize,
        /// The column.
        column: String,
        /// The text found.
        value: String,
    },
    /// A value is NaN or infinite.
    #[error("line {line}, column {column}: '{value}' is not a finite number")]
    NonFinite {
        /// Line of the row.
        line: usize,
        /// The column.
        column: String,
        /// The text found.
        value: String,
    },
    /// Time does not increase from one row to the next.
    #[error("line {line}: time {time} s goes backwards (the previous row has {previous} s)")]
    NonMonotonicTime {
        /// Line of the row.
        line: usize,
        /// Its time (s).
        time: f64,
        /// The previous row's time (s).
        previous: f64,
    },
    /// Two consecutive rows have the same time.
    #[error("line {line}: time {time} s repeats the previous row's")]
    RepeatedTime {
        /// Line of the row.
        line: usize,
        /// The time (s).
        time: f64,
    },
    /// Too few samples for what was asked.
    #[error("lines {first_line}–{last_line}: {what} has {got} samples, need at least {needed}")]
    TooFewSamples {
        /// What was short ("the record", "the rising part before saturation").
        what: &'static str,
        /// Samples available.
        got: usize,
        /// Minimum.
        needed: usize,
        /// First line of the samples counted.
        first_line: usize,
        /// Last line of the samples counted.
        last_line: usize,
    },
    /// The output column has one value throughout.
    #[error(
        "lines {first_line}–{last_line}: the output column {column} is flat (every value is {value})"
    )]
    FlatOutput {
        /// The column.
        column: String,
        /// The value.
        value: f64,
        /// First data line.
        first_line: usize,
        /// Last data line.
        last_line: usize,
    },
    /// A unit string is not one this crate knows.
    #[error(
        "unknown unit '{unit}' for {what}: expected one of {known} (or give the unit explicitly)",
        known = crate::data::KNOWN_UNITS
    )]
    UnknownUnit {
        /// What the unit was for ("time column").
        what: &'static str,
        /// The unit given.
        unit: String,
    },
    /// An option is out of range or inconsistent.
    #[error("{name} = {value}: expected {expected}")]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// Its value, printed.
        value: String,
        /// What was expected.
        expected: &'static str,
    },
    /// The input is larger than the reader's limit.
    #[error("the record is larger than the limit of {limit} bytes")]
    InputTooLarge {
        /// The limit (bytes).
        limit: u64,
    },
    /// A time option lies outside the record it refers to.
    #[error("{name} = {value} s lies outside the record, which runs from {first} s to {last} s")]
    OutsideRecord {
        /// The option.
        name: &'static str,
        /// Its value (s).
        value: f64,
        /// First sample time (s).
        first: f64,
        /// Last sample time (s).
        last: f64,
    },
    /// Two roles were given the same column (the output fitted against time itself).
    #[error(
        "the {what} is the time column ({column}): a quantity cannot be identified against its own time axis; choose another column"
    )]
    SameColumn {
        /// Which role ("output column").
        what: &'static str,
        /// The column, as the file names it.
        column: String,
    },
    /// The record has no step to identify from.
    #[error("no step: {0}")]
    NoStep(String),
    /// The requested model structure is not of the form of eq. (1).
    #[error("model with {zeros} zeros and {poles} poles: {reason}")]
    Structure {
        /// Zeros asked for.
        zeros: usize,
        /// Poles asked for (counting the integrator).
        poles: usize,
        /// Why it is refused.
        reason: &'static str,
    },
    /// A step of the thesis's §3.1 procedure could not be carried out on this data.
    #[error("thesis method, {step}: {reason}")]
    ThesisMethod {
        /// The step ("eq. (2) exponential + integral fit", …).
        step: &'static str,
        /// Why.
        reason: String,
    },
    /// The least-squares solver stopped without a usable result.
    #[error("least-squares fit failed: {0}")]
    Solver(String),
    /// An error from the LTI core.
    #[error(transparent)]
    Lti(#[from] piezogrip_lti::Error),
}

/// Result alias for this crate.
pub type Result<T, E = Error> = core::result::Result<T, E>;

/// Rejects a non-finite or out-of-range option value.
/// Refuses a time option outside `[first, last)` of the record's time axis.
pub(crate) fn check_within(name: &'static str, t: f64, time: &[f64]) -> Result<f64> {
    let (first, last) = match (time.first(), time.last()) {
        (Some(&a), Some(&b)) => (a, b),
        _ => return Ok(t),
    };
    if !(t >= first && t < last) {
        return Err(Error::OutsideRecord {
            name,
            value: t,
            first,
            last,
        });
    }
    Ok(t)
}

pub(crate) fn check_option(
    name: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<f64> {
    if value.is_finite() && ok {
        Ok(value)
    } else {
        Err(Error::InvalidOption {
            name,
            value: value.to_string(),
            expected,
        })
    }
}
