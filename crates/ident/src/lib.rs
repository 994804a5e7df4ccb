//! System identification for piezogrip: the thesis's models fitted to measured step responses.
//!
//! Chapter III of the thesis identifies both of its models from step responses, because the
//! gripper's backlash and motor saturation rule out frequency tests and no actuator is fast
//! enough to sweep the PVDF film:
//!
//! - **the plant** `G(s)` (§3.1), of the form of eq. (1) — type 1, relative degree 3 —
//!   `k Π(s + aᵢ) / (s Π(s + bⱼ))`, from the force signal's response to a drive-voltage step
//!   (Fig. 18), by a procedure of exponential plus integral components (eq. (2)), a pole for the
//!   initial curvature, and a last pole placed by Routh–Hurwitz for the measured critical gain;
//!   the result is eq. (3), `830 (s + 5.2) / (s (s + 100)(s + 50)(s + 15))`;
//! - **the rate sensor** `R(s)` (§3.2), a second-order band-pass `g s / (s² + 2ζωₙ s + ωₙ²)`,
//!   from its response to a pencil-point break (Fig. 21), ignoring a 2 kHz surface mode; the
//!   result is eq. (4), `10⁶ s / (s² + 1.4·10⁴ s + 1.8·10⁹)`.
//!
//! §5.1 proposes the refinement: compute the **sensitivity functions** of the step response to
//! each parameter and minimise the misfit "in a structured manner" — which is Gauss–Newton /
//! Levenberg–Marquardt with the sensitivity functions as the Jacobian. This crate does both.
//!
//! The pipeline, and where each part lives:
//!
//! 1. [`parse_csv`] / [`read_csv`] ([`data`]): oscilloscope CSV text → [`Record`] (SI units,
//!    errors naming the 1-based line and column);
//! 2. [`StepRecord::from_record`] ([`prep`]): trim, resample, trigger and amplitude from the input
//!    column, offset removal from the pre-trigger samples; [`saturation_index`] finds §3.1's
//!    plateau;
//! 3. [`fit_plant`] ([`plant`]): [`Method::Thesis`] ([`thesis`], §3.1) or [`Method::Lsq`]
//!    (Levenberg–Marquardt, exact sensitivity functions from [`model`], §5.1), one or several
//!    records at once, → [`PlantReport`];
//! 4. [`fit_rate_sensor`] ([`sensor`], §3.2) → [`SensorReport`];
//! 5. [`synth`]: noisy records from known transfer functions, for tests and demos.
//!
//! [`plant_crb`] gives the Cramér–Rao bound for a record — how well any fit could do — which is
//! how the tests judge accuracy, and how a test should be planned: for eq. (3) over 0–2 s at
//! 20 000 samples and 40 dB, the poles at −50 and −100 are bounded at 26 % and 40 % (8 % and 5 %
//! when the critical gain is known); the time constants of a plant must sit well inside the
//! record, and the record must be sampled fast, for them to be recovered to a few percent.
//!
//! ```
//! use piezogrip_ident::synth::{SynthOptions, step_record, to_csv};
//! use piezogrip_ident::*;
//!
//! // A CSV record of eq. (3)'s step response (the CLI would read the user's file).
//! let g = piezogrip_lti::parse("830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))").unwrap();
//! let text = to_csv(&step_record(&g, &SynthOptions { dt: 1e-3, ..SynthOptions::default() }).unwrap());
//!
//! let csv = CsvOptions {
//!     input: Some(Column::parse("input")?),
//!     output: Column::parse("output")?,
//!     ..CsvOptions::default()
//! };
//! let record = parse_csv(&text, &csv)?;
//! let step = StepRecord::from_record(&record, &StepOptions::default())?;
//! let report = fit_plant(&[step], &PlantFitOptions::default())?;
//! let s = report.summary();
//! assert!((s.model.b[0] - 15.0).abs() < 1e-3);
//! assert_eq!(s.den[0], 1.0); // descending coefficients, as `--plant @fit.json` reads them
//! println!("{s}"); // the text report; serde_json::to_string(s) for JSON without the series
//! # Ok::<(), piezogrip_ident::Error>(())
//! ```
//!
//! Reports are serde-serialisable; their `num`/`den` are descending coefficients, so a report's
//! JSON is read by the CLI's `--plant @fit.json`. They carry standard errors, NRMSE and R²,
//! the critical gain, the series for residual plots, and warnings where the data do not excite
//! the model. The crate does no I/O: it takes text or a reader, and returns values.
//!
//! Units: SI throughout — seconds, volts (signals at the adder, as `ARCHITECTURE.md` states),
//! rad/s for zero, pole and natural-frequency locations.
#![forbid(unsafe_code)]

pub mod data;
pub mod error;
pub mod model;
pub mod plant;
pub mod prep;
pub mod report;
mod search;
pub mod sensor;
mod solver;
mod stack;
pub mod synth;
pub mod thesis;

pub use data::{
    Column, ColumnNames, CsvOptions, DecimalSeparator, Delimiter, KNOWN_UNITS, MAX_RECORD_BYTES,
    Record, Scales, parse_csv, read_csv, read_csv_limited, unit_scale,
};
pub use error::{Error, Result};
pub use model::{PlantModel, critical_gain};
pub use plant::{
    Method, PlantFitOptions, PlantReport, PlantStdErrors, PlantSummary, RecordFit, SolverInfo,
    fit_plant, plant_crb,
};
pub use prep::{Resample, StepOptions, StepRecord, prepare_grid, saturation_index};
pub use report::{FitQuality, Series, Warning, WarningKind};
pub use sensor::{
    Mode, ModeStdErrors, SensorFitOptions, SensorReport, SensorStdErrors, SensorSummary,
    fit_rate_sensor, fit_rate_sensor_with_progress,
};
pub use thesis::ThesisSteps;
