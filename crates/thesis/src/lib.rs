//! The thesis's linear models as named presets, and its two loop architectures.
//!
//! The thesis (kept at `shared/seed/pvdf-gripper-thesis.md`) models the Rhino XR-1 gripper by
//! `G(s)` of eq. (3) and the PVDF rate sensor by `R(s)` of eq. (4), and closes a PD force loop
//! in two ways (Figures 1 and 23). This crate turns those into [`piezogrip_lti`] objects and is
//! the one home of the thesis's numbers ([`numbers`]: gains, stated results, each with its
//! section); the claim-by-claim comparison of Chapter IV lives in `piezogrip-reproduce`.
#![forbid(unsafe_code)]

pub mod claims;
pub mod loops;
pub mod models;
pub mod numbers;

pub use claims::{Claim, Value, Verdict};
pub use loops::{ForceLoop, LoopKind};
pub use models::{
    GAUGE_FACTOR, PLANT_EXPR, RATE_SENSOR_EXPR, STATED_SENSOR_MODE, STEP_FORCE, STEP_REFERENCE,
    plant, rate_sensor, scaled_plant,
};
pub use numbers::{CRITICAL_GAIN, Gains, TEST1, TEST2};
