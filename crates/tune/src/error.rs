//! The tuner's error type.

use crate::eval::Metrics;
use crate::problem::{BoxEdge, describe_edges};
use crate::search::Binding;

/// The message of [`Error::Infeasible`].
fn infeasible_text(
    closest: &Metrics,
    violated: &[String],
    binding: &[Binding],
    edges: &[BoxEdge],
) -> String {
    let alone: Vec<String> = binding
        .iter()
        .filter(|b| !b.met_alone)
        .map(Binding::describe)
        .collect();
    if let Some(f) = &closest.failure {
        // No point searched has a step response (every loop of the box unstable, say).
        return format!("no gains in the box meet the constraints: {f}");
    }
    let why = if !alone.is_empty() {
        alone.join("; ")
    } else if !binding.is_empty() {
        format!(
            "no one constraint is out of reach (each is met somewhere in the box), but not all at once: {} {} violated at the closest point",
            binding
                .iter()
                .map(|b| b.constraint.as_str())
                .collect::<Vec<_>>()
                .join(" and "),
            if binding.len() == 1 { "is" } else { "are" }
        )
    } else {
        violated.join(", ")
    };
    let at_closest = if binding.is_empty() {
        closest.describe_violation()
    } else {
        binding
            .iter()
            .map(|b| {
                if b.name == "monotonic" {
                    "not monotonic".to_string()
                } else {
                    format!("{} {:.4} against {}", b.name, b.value, b.constraint)
                }
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "no gains in the box meet the constraints: {why}; closest (least violation): K = {:.4}, ℓ = {:.4}{} ({at_closest})",
        closest.gain,
        closest.rate_gain,
        match describe_edges(edges).as_str() {
            "" => String::new(),
            e => format!(", {e}"),
        }
    )
}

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
    /// No point of the box meets every constraint; the constraints that bind and the closest
    /// point found (the least-violating one) are attached.
    #[error("{}", infeasible_text(closest, violated, binding, closest_edges))]
    Infeasible {
        /// The point with the smallest total violation.
        closest: Box<Metrics>,
        /// The constraints that it violates, by name.
        violated: Vec<String>,
        /// The constraints that bind, those no searched point meets on its own first.
        binding: Vec<Binding>,
        /// The edges of the box the closest point lies on.
        closest_edges: Vec<BoxEdge>,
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
