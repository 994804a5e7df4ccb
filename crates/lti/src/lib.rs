//! Linear time-invariant analysis for piezogrip, in `f64`.
//!
//! This crate knows nothing about grippers: it is the numerical core that the thesis's models
//! (crate `piezogrip-thesis`), the tuner and the identifier stand on. It is pure — no I/O, no
//! global state — and every fallible function returns [`Error`] naming the problem.
//!
//! - [`Poly`], [`roots`](roots::roots): real polynomials, roots by the balanced companion matrix
//!   polished with Newton steps;
//! - [`TransferFunction`]: `+ − × ÷`, [`series`](TransferFunction::series),
//!   [`feedback`](TransferFunction::feedback), [`minreal`](TransferFunction::minreal),
//!   [`dc_gain`](TransferFunction::dc_gain) (exact when an integrator cancels), and
//!   [`parse`] for expressions such as `830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))`;
//! - [`search`]: the one bounded bisection and golden-section search of the workspace;
//! - [`StateSpace`]: balanced realization, exact ZOH/FOH and Tustin discretization;
//! - [`StepModel`], [`step_response`], [`impulse_response`], [`forced_response`],
//!   [`default_grid`]: time responses, in closed form where the poles are distinct;
//! - [`StepInfo`]: python-control's step metrics, grid-independent;
//! - [`damp`], [`dominant_pair`], [`root_locus`], [`locus_features`], [`routh`],
//!   [`stability_range`], [`margins`]: the classical analysis tools.
//!
//! Units: time in seconds, frequencies in rad/s, phases in degrees where named `_deg`.
#![forbid(unsafe_code)]

pub mod damping;
pub mod error;
pub mod margins;
pub mod modal;
pub mod parse;
pub mod poly;
pub mod response;
pub mod rlocus;
pub mod roots;
pub mod routh;
pub mod search;
pub mod ss;
pub mod stepinfo;
pub mod tf;

/// Complex numbers (nalgebra's re-export of num-complex).
pub type C64 = nalgebra::Complex<f64>;

pub use damping::{PoleDamping, damp, dominant_pair};
pub use error::{Error, Result, representable};
pub use margins::{Margins, bode, margins};
pub use modal::StepModel;
pub use parse::{from_json, parse};
pub use poly::Poly;
pub use response::{
    Hold, TimeGrid, TimeResponse, default_grid, forced_response, impulse_response, step_response,
};
pub use rlocus::{
    AxisCrossing, Breakaway, LocusFeatures, RootLocus, locus_features, root_locus, root_locus_map,
};
pub use routh::{RouthEvent, RouthTable, StabilityRange, routh, stability_range};
pub use ss::{DiscreteStateSpace, Discretization, StateSpace};
pub use stepinfo::{
    RecordStep, Sampled, StepInfo, StepInfoOptions, Tail, check_settles, step_info,
    step_info_from_samples, step_info_on,
};
pub use tf::{MAX_DEGREE, Sign, TransferFunction};
