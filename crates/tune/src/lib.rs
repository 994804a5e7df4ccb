//! Tuning the PVDF PD force loop: the fastest force step under constraints.
//!
//! The thesis's design problem (Chapter I) is to make a force step as fast as possible without
//! overshoot; it found its gains by hand (§4.1). This crate finds them: [`Problem`] states the
//! objective, the composable [`Constraint`]s and the box of (K, ℓ); [`search`] finds the
//! constrained optimum on the edge of the feasible set (see [`search`](crate::search) for the
//! method); [`sweep`] evaluates a grid in parallel for maps, and [`sweep_linear`] does so on the
//! linear model at less cost per point (continued roots, no allocation per point; see [`fast`]). Evaluation is behind the
//! [`Evaluator`] trait, so the linear model ([`Linear`]) and the simulated apparatus share one
//! search.
#![forbid(unsafe_code)]

pub mod apparatus;
pub mod error;
pub mod eval;
pub mod fast;
pub mod problem;
pub mod robust;
pub mod search;
pub mod sweep;

pub use apparatus::{ApparatusEval, Test, sample_apparatus};
pub use error::{Error, Result};
pub use eval::{Metrics, evaluate};
pub use fast::sweep_linear;
pub use problem::{BoxEdge, Constraint, GainBox, Objective, Problem, describe_edges};
pub use robust::{
    Distribution, RobustOutcome, RobustProblem, Uncertainty, sample_plants, tune_robust,
    tune_robust_over,
};
pub use search::{
    Binding, BindingReport, ConstraintReport, Evaluator, Linear, NearestReport, Outcome, Settings,
    search, tune_linear,
};
pub use sweep::{Range, sweep};
