//! Deterministic fixed-step simulation of the PVDF rate-feedback gripper.
//!
//! Read this first. [`piezogrip_plant::Plant`] is the apparatus; this crate closes the loop
//! around it and runs the thesis's experiments:
//!
//! - [`controller`]: the [`LoopController`] trait and its blocks — the analog PD of Figure 1 and of
//!   Figure 23 ([`AnalogPd`]), an open-loop voltage source ([`OpenLoop`]), and the firmware's
//!   digital controller at its own sample period ([`Firmware`], software in the loop);
//! - [`engine`]: [`simulate`] — plant at `dt` (20 µs), controller every step, trace recorded
//!   every 0.1 ms, divergence reported as [`Error::Diverged`] with the time and state;
//! - [`scenarios`]: `dc-response`, `open-loop-step`, `force-step`, `impact` ([`run_scenario`]);
//! - [`summary`] and [`trace`]: what a run gives ([`Summary`], [`Trace::write_csv`]);
//! - [`slip`](mod@slip): the `lift` and `pull` scenarios with the slip detector and reflex on or
//!   off ([`slip::run_slip`], [`slip::run_batch`]);
//! - [`experiments`](mod@experiments): the §4.2 table, each experimental claim beside the
//!   simulator's value with a computed verdict, and the searches behind it (the proportional
//!   loop's stability limit, Test 2's largest monotonic gain and fastest monotonic PD pair).
//!
//! Invariants: the same apparatus, options and seed give a bit-identical trace; the step does
//! not allocate; every quantity is SI (N, V, A, s, m, rad/s) and loop signals are volts at the
//! adder (22 mV/N).
#![forbid(unsafe_code)]

pub mod controller;
pub mod engine;
pub mod error;
pub mod experiments;
pub mod scenarios;
pub mod sil;
pub mod slip;
pub mod summary;
pub mod trace;

pub use controller::{AnalogPd, Control, Firmware, LoopController, OpenLoop};
pub use engine::{Run, RunSpec, simulate};
pub use error::{Error, Result};
pub use experiments::{EXPERIMENT_GROUPS, experiments, experiments_with_progress};
pub use scenarios::{
    ControllerChoice, DcCurve, DcPoint, Outcome, Scenario, ScenarioOptions, run_scenario,
};
pub use summary::Summary;
pub use trace::Trace;
