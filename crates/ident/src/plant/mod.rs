//! Fitting eq. (1) to step records: the thesis's procedure (§3.1) and its least-squares
//! refinement with the sensitivity functions (§5.1).
//!
//! [`fit_plant`] fits `yᵣ(t) = Uᵣ·s_G(t − t₀ᵣ) + y₀ᵣ` to one or several records `r` sharing one
//! `G` of eq. (1) (several step amplitudes at once, as Fig. 18a and 18b), each with its own
//! offset `y₀ᵣ`:
//!
//! - [`Method::Thesis`]: the §3.1 procedure alone ([`crate::thesis`]), with the critical gain
//!   the last pole is placed for;
//! - [`Method::Lsq`]: Levenberg–Marquardt (the `levenberg-marquardt` crate) on all samples,
//!   started from the §3.1 procedure (given the critical gain if there is one, else with its last
//!   pole fitted to the data). The Jacobian is exact: the sensitivity functions of §5.1
//!   ([`crate::model`]). Parameters are `ln k`, `ln aᵢ`, `ln bⱼ` — so every zero and pole stays
//!   in the left half-plane whatever step the solver takes — and the offsets `y₀ᵣ`.
//!
//! **The critical gain as a measurement.** A step record says little about poles much faster
//! than the record's main features: for eq. (3) over 2 s the bound ([`plant_crb`]) on the poles
//! at −50 and −100 is tens of percent at 40 dB, because the two trade against each other at
//! almost constant sum of time constants. §3.1 pins the fast dynamics with a second measurement,
//! the gain at which the proportional loop goes unstable. Given `critical_gain`, the
//! least-squares fit therefore holds the model's critical gain at it exactly (by default;
//! `impose_critical_gain`): `k` is eliminated as `k = K_c(a, b; k = 1)/K`, with the closed-form
//! phase-crossover critical gain and its exact gradient in the Jacobian, which brings those
//! bounds to 8 % and 5 %.
//!
//! When two real poles are poorly separated by the data, the best fit can lie where they meet
//! (the edge of eq. (1)'s real-pole form): the solver stops there, their standard errors blow up,
//! and the report warns ([`WarningKind::PoorlyDetermined`]).
//!
//! With `until_saturation`, each record is fitted only up to its plateau
//! ([`crate::saturation_index`]), as §3.1 models only the rise of Fig. 18.
//!
//! **Standard errors** are the delta method at the optimum: with `J` the Jacobian in the
//! log-parameters, `N` samples and `p` parameters, `cov = SSR/(N − p) · (JᵀJ)⁻¹`, and
//! `σ(x) = x·σ(ln x)` for `k`, `aᵢ`, `bⱼ`. They assume white noise and a correct model, so they
//! are a lower bound on real data; they are `None` where `JᵀJ` is singular.

mod crb;
mod fit;
mod problem;
mod report;
mod start;

pub use crb::plant_crb;
pub use fit::fit_plant;
pub(crate) use fit::lsq;
use fit::natural;
use problem::Problem;
pub(crate) use problem::covariance;
use report::build_report;
pub use report::{PlantReport, PlantStdErrors, PlantSummary, RecordFit, SolverInfo};
use start::{adapt, fallback_start};

use crate::error::{Error, Result, check_option};
use crate::model::{Expansion, PlantModel, critical_gain_unit, exponentials, poles_separated};
use crate::prep::{StepRecord, saturation_index};
use crate::report::{FitQuality, Series, Warning, WarningKind, noise_sd, num, pm, poor_fit};
use crate::stack::Stack;
use crate::thesis::{ThesisSteps, procedure};
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::storage::Owned;
use nalgebra::{DMatrix, DVector, Dyn};
use serde::{Deserialize, Serialize};
use std::fmt;

/// How the plant is identified.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The §3.1 procedure: exponential + integral components, a curvature pole, the last pole
    /// from the critical gain.
    Thesis,
    /// Nonlinear least squares (Levenberg–Marquardt with the §5.1 sensitivity functions),
    /// started from the §3.1 procedure.
    #[default]
    Lsq,
}

impl std::str::FromStr for Method {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "thesis" => Ok(Method::Thesis),
            "lsq" => Ok(Method::Lsq),
            other => Err(Error::InvalidOption {
                name: "method",
                value: other.to_string(),
                expected: "thesis or lsq",
            }),
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Method::Thesis => "thesis",
            Method::Lsq => "lsq",
        })
    }
}

/// Options of [`fit_plant`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantFitOptions {
    /// Number of zeros `n` of eq. (1). Default 1 (eq. (3)).
    pub zeros: usize,
    /// Number of poles, counting the integrator. Default 4 (eq. (3)); relative degree
    /// `poles − zeros` must be at least 1, and is 3 in the thesis's form.
    pub poles: usize,
    /// The method. Default [`Method::Lsq`].
    pub method: Method,
    /// The measured critical gain of the proportional loop (V/V), for the §3.1 procedure's last
    /// pole. Required by [`Method::Thesis`]; optional for [`Method::Lsq`], whose start it shapes
    /// and whose result it constrains (see `impose_critical_gain`).
    pub critical_gain: Option<f64>,
    /// Fit each record only up to its saturation plateau (§3.1's 100 mV and 30 mV).
    pub until_saturation: bool,
    /// The plateau's slope threshold, as a fraction of the largest slope. Default 0.1.
    pub saturation_fraction: f64,
    /// Start the least-squares fit here instead of from the §3.1 procedure (its structure then
    /// overrides `zeros` and `poles`).
    pub start: Option<PlantModel>,
    /// With [`Method::Lsq`] and a `critical_gain`, hold the model's critical gain at it exactly
    /// (the gain `k` follows from the zeros and poles), as the §3.1 procedure treats the measured
    /// instability limit. Default true. Otherwise the critical gain only shapes the start.
    pub impose_critical_gain: bool,
    /// Solver budget: residual evaluations per parameter (the crate's "patience"). Default 100.
    pub patience: usize,
}

impl Default for PlantFitOptions {
    fn default() -> Self {
        Self {
            zeros: 1,
            poles: 4,
            method: Method::Lsq,
            critical_gain: None,
            until_saturation: false,
            saturation_fraction: 0.1,
            start: None,
            impose_critical_gain: true,
            patience: 100,
        }
    }
}
