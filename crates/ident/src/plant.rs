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

/// Standard errors of the natural parameters (same order as the report's lists).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantStdErrors {
    /// Of the gain `k`.
    pub gain: Option<f64>,
    /// Of each zero (its real part), in the order of `zeros`.
    pub zeros: Vec<Option<f64>>,
    /// Of each pole, in the order of `poles`; the integrator's is 0 (fixed by eq. (1)).
    pub poles: Vec<Option<f64>>,
    /// Of each record's fitted offset (V).
    pub offsets: Vec<Option<f64>>,
    /// Of the model's critical gain `K_c` (V/V), by the delta method through the closed-form
    /// gradient of `ln K_c` in the fitted log-parameters (0 when `K_c` was imposed; `None` for
    /// [`Method::Thesis`], without a finite `K_c`, or without a covariance). `K_c ± 2σ` is the
    /// interval a caller should warn against when it needs `K_c` to a tolerance.
    pub critical_gain: Option<f64>,
}

/// What was fitted on one record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordFit {
    /// Step amplitude `U` (V).
    pub amplitude: f64,
    /// Step time `t₀` (s).
    pub trigger_time: f64,
    /// Offset removed before the fit (V): the pre-trigger mean.
    pub offset_removed: f64,
    /// Offset `y₀` fitted on top (V).
    pub offset_fitted: f64,
    /// Samples in the record.
    pub samples: usize,
    /// Samples fitted (`[0, fitted_samples)`).
    pub fitted_samples: usize,
    /// Time of the last sample fitted (s).
    pub fit_end_time: f64,
    /// Start of the saturation plateau, when one was found (s).
    pub saturation_time: Option<f64>,
    /// Quality over the samples fitted.
    pub fit: FitQuality,
}

/// How the solver ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolverInfo {
    /// Residual evaluations.
    pub evaluations: usize,
    /// The termination reason, as the solver names it.
    pub termination: String,
    /// Whether a convergence test passed.
    pub converged: bool,
}

/// A plant fit without its series: what `--format json` prints (see [`PlantReport`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantSummary {
    /// The method used.
    pub method: Method,
    /// The transfer function as an expression `piezogrip_lti::parse` reads back.
    pub expression: String,
    /// Numerator, descending coefficients (python-control / MATLAB order).
    pub num: Vec<f64>,
    /// Denominator, descending coefficients, monic.
    pub den: Vec<f64>,
    /// Zeros `[re, im]` (rad/s), slowest first.
    pub zeros: Vec<[f64; 2]>,
    /// Poles `[re, im]` (rad/s), the integrator first, then slowest first.
    pub poles: Vec<[f64; 2]>,
    /// Gain `k` of eq. (1) (the leading numerator coefficient).
    pub gain: f64,
    /// Critical gain of the proportional loop `K·G` (Routh–Hurwitz), `None` if it never goes
    /// unstable.
    pub critical_gain: Option<f64>,
    /// Quality over every sample fitted.
    pub fit: FitQuality,
    /// Standard errors (`None` entries for [`Method::Thesis`], which is not a least-squares
    /// estimate).
    pub std_errors: PlantStdErrors,
    /// The model in the parameters of eq. (1).
    pub model: PlantModel,
    /// One entry per record.
    pub records: Vec<RecordFit>,
    /// The §3.1 procedure's steps (the start of [`Method::Lsq`]), when it ran.
    pub thesis: Option<ThesisSteps>,
    /// The solver's ending, for [`Method::Lsq`].
    pub solver: Option<SolverInfo>,
    /// Where the data may not support the result.
    pub warnings: Vec<Warning>,
}

/// A plant fit: the summary and, per record, data against model for plots.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantReport {
    /// Everything but the series (flattened into the JSON object).
    #[serde(flatten)]
    pub summary: PlantSummary,
    /// Per record: time, data, model, residual over the whole record.
    pub series: Vec<Series>,
}

impl PlantReport {
    /// The summary alone (for JSON without the series).
    pub fn summary(&self) -> &PlantSummary {
        &self.summary
    }
}

impl PlantSummary {
    /// The fitted transfer function.
    pub fn transfer_function(&self) -> Result<piezogrip_lti::TransferFunction> {
        self.model.transfer_function()
    }
}

/// The LM problem: residuals `ŷ − y` over the stacked records, parameters
/// `[ln|k|, ln a…, ln b…, y₀…]` — or, with the critical gain `K` imposed, `[ln a…, ln b…, y₀…]`
/// with `k = K_c(a, b; k = 1)/K` (the gain that puts the loop's critical gain at `K`).
struct Problem<'a> {
    s: &'a Stack,
    nz: usize,
    nb: usize,
    sign: f64,
    target: Option<f64>,
    tau_max: f64,
    x: DVector<f64>,
    // cache for the current x
    k: f64,
    a: Vec<f64>,
    b: Vec<f64>,
    grad: Vec<f64>,
    exps: Vec<f64>,
    model: Vec<f64>,
    valid: bool,
}

impl<'a> Problem<'a> {
    fn new(
        s: &'a Stack,
        nz: usize,
        nb: usize,
        sign: f64,
        target: Option<f64>,
        x: DVector<f64>,
    ) -> Self {
        let mut p = Self {
            s,
            nz,
            nb,
            sign,
            target,
            tau_max: s.tau_max(),
            x: x.clone(),
            k: 0.0,
            a: Vec::new(),
            b: Vec::new(),
            grad: Vec::new(),
            exps: Vec::new(),
            model: Vec::new(),
            valid: false,
        };
        p.set_params(&x);
        p
    }

    /// Index of the first zero parameter.
    fn base(&self) -> usize {
        usize::from(self.target.is_none())
    }

    fn offset(&self, r: usize) -> f64 {
        self.x[self.base() + self.nz + self.nb + r]
    }

    /// Decodes `x` into the cache; false if the model is outside the valid region.
    fn decode(&mut self) -> bool {
        let base = self.base();
        self.a = (0..self.nz).map(|i| self.x[base + i].exp()).collect();
        self.b = (0..self.nb)
            .map(|j| self.x[base + self.nz + j].exp())
            .collect();
        match self.target {
            None => {
                self.k = self.sign * self.x[0].exp();
                self.grad.clear();
            }
            Some(kc) => match critical_gain_unit(&self.a, &self.b) {
                Some((unit, grad)) => {
                    self.k = self.sign * unit / kc;
                    self.grad = grad;
                }
                None => return false,
            },
        }
        self.x.iter().all(|v| v.is_finite())
            && self.k.is_finite()
            && self.k != 0.0
            && self.a.iter().all(|v| v.is_finite() && *v > 0.0)
            && poles_separated(&self.b, self.tau_max)
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.x.copy_from(x);
        self.valid = self.decode();
        if !self.valid {
            return;
        }
        self.exps = exponentials(&self.b, &self.s.tau);
        let mut unit = vec![0.0; self.s.len()];
        Expansion::step(self.k, &self.a, &self.b).accumulate(
            &self.s.tau,
            &self.exps,
            1.0,
            &mut unit,
        );
        self.model = unit
            .iter()
            .zip(&self.s.u)
            .zip(&self.s.rec)
            .map(|((v, u), &r)| u * v + self.offset(r))
            .collect();
        self.valid = self.model.iter().all(|v| v.is_finite());
    }

    fn params(&self) -> DVector<f64> {
        self.x.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let m = self.s.len();
        if !self.valid {
            // A step into an invalid region: an enormous residual makes the solver reject it.
            return Some(DVector::from_element(m, 1e30));
        }
        Some(DVector::from_iterator(
            m,
            self.model.iter().zip(&self.s.y).map(|(f, y)| f - y),
        ))
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        if !self.valid {
            return None;
        }
        let m = self.s.len();
        let p = self.x.len();
        let (k, a, b) = (self.k, &self.a, &self.b);
        let tau = &self.s.tau;
        let column = |e: Expansion, scale: f64, col: &mut [f64]| {
            e.accumulate(tau, &self.exps, scale, col);
            for (v, u) in col.iter_mut().zip(&self.s.u) {
                *v *= u;
            }
        };
        // ∂/∂ln k: the response itself; ∂/∂ln a = a·step(G/(s+a)); ∂/∂ln b = −b·step(G/(s+b)).
        let mut dk = vec![0.0; m];
        column(Expansion::step(k, a, b), 1.0, &mut dk);
        let mut jac = DMatrix::zeros(m, p);
        let base = self.base();
        {
            let data = jac.as_mut_slice();
            if base == 1 {
                data[..m].copy_from_slice(&dk);
            }
            for i in 0..self.nz {
                let c = base + i;
                column(
                    Expansion::d_zero(k, a, b, i),
                    a[i],
                    &mut data[c * m..(c + 1) * m],
                );
            }
            for j in 0..self.nb {
                let c = base + self.nz + j;
                column(
                    Expansion::d_pole(k, a, b, j),
                    -b[j],
                    &mut data[c * m..(c + 1) * m],
                );
            }
            // With the critical gain imposed, k moves with every zero and pole.
            for (q, g) in self.grad.iter().enumerate() {
                let col = &mut data[(base + q) * m..(base + q + 1) * m];
                for (v, d) in col.iter_mut().zip(&dk) {
                    *v += g * d;
                }
            }
            for r in 0..self.s.nrec {
                let c = base + self.nz + self.nb + r;
                let col = &mut data[c * m..(c + 1) * m];
                for (v, &q) in col.iter_mut().zip(&self.s.rec) {
                    *v = if q == r { 1.0 } else { 0.0 };
                }
            }
        }
        Some(jac)
    }
}

/// The parameter covariance `SSR/(N−p) · (JᵀJ)⁻¹`, or `None` when `JᵀJ` is singular.
pub(crate) fn covariance(jac: &DMatrix<f64>, ssr: f64) -> Option<DMatrix<f64>> {
    let (m, p) = jac.shape();
    if m <= p || !ssr.is_finite() {
        return None;
    }
    // Column scaling keeps the inverse well conditioned numerically.
    let norms: Vec<f64> = (0..p).map(|j| jac.column(j).norm()).collect();
    if norms.iter().any(|&n| !(n > 0.0 && n.is_finite())) {
        return None;
    }
    let mut js = jac.clone();
    for (j, &n) in norms.iter().enumerate() {
        js.column_mut(j).scale_mut(1.0 / n);
    }
    let inv = js.tr_mul(&js).cholesky()?.inverse();
    let s2 = ssr / (m - p) as f64;
    let mut cov = inv * s2;
    for i in 0..p {
        for j in 0..p {
            cov[(i, j)] /= norms[i] * norms[j];
        }
    }
    cov.iter().all(|v| v.is_finite()).then_some(cov)
}

/// Brings a start model to `nz` zeros and `nb` poles besides the integrator, keeping its
/// velocity constant: extra zeros and poles go beyond the fastest pole, surplus poles are the
/// fastest, a surplus zero is the slowest.
fn adapt(start: &PlantModel, nz: usize, nb: usize, t_max: f64) -> PlantModel {
    let kv = start.velocity_constant();
    let mut a = start.a.clone();
    let mut b = start.b.clone();
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    while a.len() > nz {
        a.remove(0);
    }
    while b.len() > nb {
        b.pop();
    }
    let fastest = |a: &[f64], b: &[f64]| {
        a.iter()
            .chain(b)
            .fold(10.0 / t_max.max(1e-300), |m, &x| m.max(x))
    };
    let mut i = 0;
    while a.len() < nz {
        a.push(2.0 * fastest(&a, &b) * (1.0 + 0.1 * i as f64));
        i += 1;
    }
    while b.len() < nb {
        b.push(3.0 * fastest(&a, &b));
    }
    b.sort_by(f64::total_cmp);
    for j in 1..b.len() {
        if b[j] <= b[j - 1] * (1.0 + 1e-4) {
            b[j] = b[j - 1] * 1.1;
        }
    }
    let k = kv * b.iter().product::<f64>() / a.iter().product::<f64>();
    PlantModel { k, a, b }
}

/// A start when the §3.1 procedure is not applicable: the ramp asymptote `U·K_v·(τ − L)` of
/// the last half of the rise gives `K_v` and the lag `L = Σ 1/bⱼ − Σ 1/aᵢ`; poles are placed
/// geometrically so that the lag matches.
fn fallback_start(stack: &Stack, nz: usize, nb: usize) -> Result<PlantModel> {
    let t_max = stack.tau_max();
    let idx: Vec<usize> = (0..stack.len())
        .filter(|&i| stack.tau[i] >= 0.5 * t_max)
        .collect();
    let m = idx.len();
    if m < 4 {
        return Err(Error::Solver(
            "too few samples to form a starting model".into(),
        ));
    }
    let mut cols: Vec<f64> = idx.iter().map(|&i| stack.u[i] * stack.tau[i]).collect();
    cols.extend(idx.iter().map(|&i| stack.u[i]));
    let y: Vec<f64> = idx.iter().map(|&i| stack.y[i]).collect();
    let (th, _) = crate::search::linear_lsq(&cols, m, &y)
        .ok_or_else(|| Error::Solver("the ramp asymptote could not be fitted".into()))?;
    let kv = th[0];
    if !(kv.is_finite() && kv != 0.0) {
        return Err(Error::Solver(
            "the record has no ramp to start from (type 1 expected)".into(),
        ));
    }
    let lag = -th[1] / kv;
    let lb = if lag > 0.0 { lag } else { t_max / 20.0 };
    let q: f64 = 3.0;
    let nbf = nb.max(1);
    let sum_inv: f64 = (0..nbf).map(|j| q.powi(-(j as i32))).sum();
    let beta = sum_inv / lb;
    let b: Vec<f64> = (0..nb).map(|j| beta * q.powi(j as i32)).collect();
    let mut a = Vec::new();
    if nz > 0 {
        a.push(if lag > 0.0 {
            20.0 * b.last().copied().unwrap_or(beta)
        } else {
            1.0 / (lb - lag)
        });
        while a.len() < nz {
            a.push(2.0 * a.iter().chain(&b).fold(0.0_f64, |m, &x| m.max(x)));
        }
    }
    let k = kv * b.iter().product::<f64>() / a.iter().product::<f64>();
    Ok(PlantModel { k, a, b })
}

/// Fits eq. (1) to one or several step records sharing one model (see the module
/// documentation).
pub fn fit_plant(records: &[StepRecord], opts: &PlantFitOptions) -> Result<PlantReport> {
    if records.is_empty() {
        return Err(Error::InvalidOption {
            name: "records",
            value: "none".into(),
            expected: "at least one step record",
        });
    }
    let (nz, np) = match &opts.start {
        Some(s) => (s.a.len(), s.b.len() + 1),
        None => (opts.zeros, opts.poles),
    };
    if np < 1 {
        return Err(Error::Structure {
            zeros: nz,
            poles: np,
            reason: "eq. (1) has at least the integrator",
        });
    }
    if np <= nz {
        return Err(Error::Structure {
            zeros: nz,
            poles: np,
            reason: "the model must be strictly proper (more poles than zeros)",
        });
    }
    let nb = np - 1;
    if let Some(kc) = opts.critical_gain {
        check_option("critical gain", kc, kc > 0.0, "a positive gain (V/V)")?;
    }
    check_option(
        "saturation fraction",
        opts.saturation_fraction,
        opts.saturation_fraction > 0.0 && opts.saturation_fraction < 1.0,
        "a fraction in (0, 1)",
    )?;
    if opts.method == Method::Thesis {
        if nz != 1 || np != 4 {
            return Err(Error::Structure {
                zeros: nz,
                poles: np,
                reason: "the thesis method builds eq. (3)'s form: 1 zero and 4 poles",
            });
        }
        if opts.critical_gain.is_none() {
            return Err(Error::InvalidOption {
                name: "critical gain",
                value: "none".into(),
                expected: "the measured critical gain K for the thesis method's last pole (§3.1)",
            });
        }
    }

    // Windows: up to the plateau when asked.
    let mut ends = Vec::with_capacity(records.len());
    let mut saturation = Vec::with_capacity(records.len());
    for r in records {
        let sat = saturation_index(r, opts.saturation_fraction);
        saturation.push(sat);
        let end = if opts.until_saturation {
            sat.unwrap_or(r.len())
        } else {
            r.len()
        };
        let post = end.saturating_sub(r.pre_trigger_samples);
        let needed = (nz + nb + 2 + records.len()).max(20);
        if post < needed {
            return Err(Error::TooFewSamples {
                what: if opts.until_saturation {
                    "the rise before saturation"
                } else {
                    "the record after the step"
                },
                got: post,
                needed,
                first_line: r.line(r.pre_trigger_samples),
                last_line: r.line(end.saturating_sub(1)),
            });
        }
        ends.push(end);
    }
    if opts.method == Method::Lsq
        && opts.impose_critical_gain
        && opts.critical_gain.is_some()
        && np < nz + 3
    {
        return Err(Error::Structure {
            zeros: nz,
            poles: np,
            reason: "a critical gain can only be imposed with relative degree 3 or more",
        });
    }

    // The §3.1 procedure, on at most 4000 samples.
    let coarse = Stack::new(records, &ends, false, Some(4000));
    let mut warnings = Vec::new();
    let thesis = if opts.start.is_some() {
        None
    } else {
        match procedure(&coarse, opts.critical_gain) {
            Ok(t) => Some(t),
            Err(e) if opts.method == Method::Lsq => {
                warnings.push(Warning::new(
                    WarningKind::NoThesisStart,
                    format!("the §3.1 procedure could not start the fit ({e}); a ramp-asymptote start was used"),
                ));
                None
            }
            Err(e) => return Err(e),
        }
    };

    let full = Stack::new(records, &ends, false, None);
    let mut start = None;
    let (model, offsets, std, solver) =
        match opts.method {
            Method::Thesis => {
                let model = thesis.as_ref().map(|t| t.model.clone()).ok_or_else(|| {
                    Error::ThesisMethod {
                        step: "result",
                        reason: "no model".into(),
                    }
                })?;
                let offsets = thesis
                    .as_ref()
                    .map(|t| t.offsets.clone())
                    .unwrap_or_default();
                let std = PlantStdErrors {
                    gain: None,
                    zeros: vec![None; nz],
                    poles: vec![None; np],
                    offsets: vec![None; records.len()],
                    critical_gain: None,
                };
                (model, offsets, std, None)
            }
            Method::Lsq => {
                let first = match (&opts.start, &thesis) {
                    (Some(s), _) => s.clone(),
                    (None, Some(t)) => adapt(&t.model, nz, nb, coarse.tau_max()),
                    (None, None) => fallback_start(&coarse, nz, nb)?,
                };
                start = Some(first.clone());
                let start = first;
                let target = opts.critical_gain.filter(|_| opts.impose_critical_gain);
                let initial: Vec<f64> = thesis
                    .as_ref()
                    .map(|t| t.offsets.clone())
                    .unwrap_or_else(|| vec![0.0; records.len()]);
                let out = lsq(&full, &start, &initial, opts.patience.max(1), target)?;
                (out.model, out.offsets, out.std, Some(out.solver))
            }
        };

    build_report(
        start,
        records,
        &ends,
        &saturation,
        opts,
        model,
        offsets,
        std,
        solver,
        thesis,
        warnings,
    )
}

/// The model in natural parameters (zeros and poles sorted) and their standard errors from the
/// covariance of the solver's parameters (delta method).
fn natural(problem: &Problem, cov: Option<DMatrix<f64>>) -> (PlantModel, PlantStdErrors) {
    let (nz, nb, nrec) = (problem.nz, problem.nb, problem.s.nrec);
    let base = problem.base();
    let sd = |i: usize| {
        cov.as_ref()
            .map(|c| c[(i, i)])
            .filter(|v| *v >= 0.0)
            .map(f64::sqrt)
    };
    let (k, a, b) = (problem.k, &problem.a, &problem.b);
    let gain_sd = match problem.target {
        None => sd(0).map(|s| s * k.abs()),
        Some(_) => cov.as_ref().and_then(|c| {
            // ln k = ln Kc(a, b) − ln K: delta method through the gradient.
            let g = &problem.grad;
            let mut v = 0.0;
            for (i, gi) in g.iter().enumerate() {
                for (j, gj) in g.iter().enumerate() {
                    v += gi * c[(i, j)] * gj;
                }
            }
            (v >= 0.0).then(|| v.sqrt() * k.abs())
        }),
    };
    let mut za: Vec<(f64, Option<f64>)> = (0..nz)
        .map(|i| (a[i], sd(base + i).map(|s| s * a[i])))
        .collect();
    let mut pb: Vec<(f64, Option<f64>)> = (0..nb)
        .map(|j| (b[j], sd(base + nz + j).map(|s| s * b[j])))
        .collect();
    // ln K_c = ln K_c,unit(a, b) − ln k (k free) or imposed (σ = 0).
    let critical_gain_sd = match problem.target {
        Some(_) => cov.as_ref().map(|_| 0.0),
        None => cov.as_ref().and_then(|c| {
            let (kc_unit, g) = critical_gain_unit(a, b)?;
            let kc = kc_unit / k;
            let mut grad = vec![0.0; c.nrows()];
            grad[0] = -1.0;
            for i in 0..nz + nb {
                *grad.get_mut(base + i)? = *g.get(i)?;
            }
            let mut v = 0.0;
            for (i, gi) in grad.iter().enumerate() {
                for (j, gj) in grad.iter().enumerate() {
                    v += gi * c[(i, j)] * gj;
                }
            }
            (v >= 0.0 && kc.is_finite()).then(|| v.sqrt() * kc.abs())
        }),
    };
    za.sort_by(|x, y| x.0.total_cmp(&y.0));
    pb.sort_by(|x, y| x.0.total_cmp(&y.0));
    let std = PlantStdErrors {
        critical_gain: critical_gain_sd,
        gain: gain_sd,
        zeros: za.iter().map(|z| z.1).collect(),
        poles: std::iter::once(Some(0.0))
            .chain(pb.iter().map(|p| p.1))
            .collect(),
        offsets: (0..nrec).map(|r| sd(base + nz + nb + r)).collect(),
    };
    let model = PlantModel {
        k,
        a: za.iter().map(|z| z.0).collect(),
        b: pb.iter().map(|p| p.0).collect(),
    };
    (model, std)
}

/// The Cramér–Rao bound for records like `records`: the standard errors no unbiased fit of
/// `model` can beat when the records (their times, triggers, amplitudes) carry white noise of
/// standard deviation `noise_sd` (V). With `impose_critical_gain`, the model's own critical gain
/// is held fixed, as [`fit_plant`] does when given one. For planning a test — how long, how fast,
/// how clean a record must be — and for judging a fit's accuracy against what the data allow.
pub fn plant_crb(
    model: &PlantModel,
    records: &[StepRecord],
    noise_sd: f64,
    impose_critical_gain: bool,
) -> Result<PlantStdErrors> {
    check_option(
        "noise_sd",
        noise_sd,
        noise_sd > 0.0,
        "a positive standard deviation (V)",
    )?;
    let ends: Vec<usize> = records.iter().map(StepRecord::len).collect();
    let stack = Stack::new(records, &ends, false, None);
    let (nz, nb) = (model.a.len(), model.b.len());
    let target = if impose_critical_gain {
        Some(model.critical_gain()?.ok_or(Error::Structure {
            zeros: nz,
            poles: nb + 1,
            reason: "a critical gain can only be imposed with relative degree 3 or more",
        })?)
    } else {
        None
    };
    let mut x = Vec::new();
    if target.is_none() {
        x.push(model.k.abs().ln());
    }
    x.extend(model.a.iter().map(|v| v.ln()));
    x.extend(model.b.iter().map(|v| v.ln()));
    x.extend(std::iter::repeat_n(0.0, records.len()));
    let problem = Problem::new(
        &stack,
        nz,
        nb,
        model.k.signum(),
        target,
        DVector::from_vec(x),
    );
    let jac = problem.jacobian().ok_or_else(|| {
        Error::Solver("the model cannot be evaluated (coincident or too slow poles)".into())
    })?;
    let (m, p) = jac.shape();
    let ssr = noise_sd * noise_sd * (m.saturating_sub(p)) as f64;
    Ok(natural(&problem, covariance(&jac, ssr)).1)
}

/// The result of [`lsq`].
pub(crate) struct LsqOutcome {
    pub model: PlantModel,
    pub offsets: Vec<f64>,
    pub std: PlantStdErrors,
    pub solver: SolverInfo,
}

/// Levenberg–Marquardt from `start` (and `offsets`), optionally with the critical gain imposed.
pub(crate) fn lsq(
    stack: &Stack,
    start: &PlantModel,
    offsets: &[f64],
    patience: usize,
    target: Option<f64>,
) -> Result<LsqOutcome> {
    let (nz, nb, nrec) = (start.a.len(), start.b.len(), stack.nrec);
    let sign = start.k.signum();
    let mut x0 = Vec::with_capacity(1 + nz + nb + nrec);
    if target.is_none() {
        x0.push(start.k.abs().ln());
    }
    x0.extend(start.a.iter().map(|a| a.ln()));
    x0.extend(start.b.iter().map(|b| b.ln()));
    x0.extend((0..nrec).map(|r| offsets.get(r).copied().unwrap_or(0.0)));
    let problem = Problem::new(stack, nz, nb, sign, target, DVector::from_vec(x0));
    if !problem.valid {
        return Err(Error::Solver(match target {
            Some(_) => format!(
                "the starting model {start:?} cannot be evaluated with a critical gain imposed (relative degree below 3, or coincident poles)"
            ),
            None => format!(
                "the starting model {start:?} cannot be evaluated (coincident or too slow poles)"
            ),
        }));
    }
    let (problem, report) = LevenbergMarquardt::new()
        .with_ftol(1e-12)
        .with_xtol(1e-12)
        .with_gtol(1e-12)
        .with_patience(patience)
        .minimize(problem);
    if !problem.valid {
        return Err(Error::Solver(format!(
            "the solver ended on an invalid model ({:?})",
            report.termination
        )));
    }
    use levenberg_marquardt::TerminationReason as T;
    let converged = report.termination.was_successful();
    if matches!(
        report.termination,
        T::User(_) | T::Numerical(_) | T::NoParameters | T::NoResiduals | T::WrongDimensions(_)
    ) {
        return Err(Error::Solver(format!("{:?}", report.termination)));
    }
    let offsets: Vec<f64> = (0..nrec).map(|r| problem.offset(r)).collect();
    let jac = problem
        .jacobian()
        .ok_or_else(|| Error::Solver("no Jacobian at the optimum".into()))?;
    let ssr: f64 = problem
        .residuals()
        .map(|r| r.norm_squared())
        .unwrap_or(f64::NAN);
    let (model, std) = natural(&problem, covariance(&jac, ssr));
    let solver = SolverInfo {
        evaluations: report.number_of_evaluations,
        termination: format!("{:?}", report.termination),
        converged,
    };
    Ok(LsqOutcome {
        model,
        offsets,
        std,
        solver,
    })
}

#[allow(clippy::too_many_arguments)]
fn build_report(
    start: Option<PlantModel>,
    records: &[StepRecord],
    ends: &[usize],
    saturation: &[Option<usize>],
    opts: &PlantFitOptions,
    model: PlantModel,
    offsets: Vec<f64>,
    std_errors: PlantStdErrors,
    solver: Option<SolverInfo>,
    thesis: Option<ThesisSteps>,
    mut warnings: Vec<Warning>,
) -> Result<PlantReport> {
    let tf = model.transfer_function()?;
    let critical_gain = model.critical_gain()?;
    let mut series = Vec::with_capacity(records.len());
    let mut fits = Vec::with_capacity(records.len());
    let (mut all_data, mut all_model) = (Vec::new(), Vec::new());
    for (r, rec) in records.iter().enumerate() {
        let tau = rec.tau();
        let s = model.step(&tau)?;
        let values: Vec<f64> = s.iter().map(|v| rec.amplitude * v + offsets[r]).collect();
        let end = ends[r];
        let q = FitQuality::new(&rec.output[..end], &values[..end]);
        all_data.extend_from_slice(&rec.output[..end]);
        all_model.extend_from_slice(&values[..end]);
        fits.push(RecordFit {
            amplitude: rec.amplitude,
            trigger_time: rec.trigger_time,
            offset_removed: rec.offset,
            offset_fitted: offsets[r],
            samples: rec.len(),
            fitted_samples: end,
            fit_end_time: rec.time[end - 1],
            saturation_time: saturation[r]
                .filter(|&k| k < rec.len())
                .map(|k| rec.time[k]),
            fit: q,
        });
        series.push(Series::new(
            rec.time.clone(),
            rec.output.clone(),
            values,
            end,
        ));
    }
    let fit = FitQuality::new(&all_data, &all_model);
    excitation_warnings(
        start.as_ref(),
        records,
        ends,
        saturation,
        opts,
        &model,
        &std_errors,
        &fits,
        &mut warnings,
    );
    if critical_gain.is_none() {
        warnings.push(Warning::new(
            WarningKind::NoCriticalGain,
            "the fitted model has no finite critical gain: a proportional loop around it never goes unstable, unlike §3.1's gripper",
        ));
    }
    if let Some(s) = &solver
        && !s.converged
    {
        warnings.push(Warning::new(
            WarningKind::NotConverged,
            format!(
                "the solver stopped after {} evaluations without passing its convergence test ({})",
                s.evaluations, s.termination
            ),
        ));
    }
    let mut zeros: Vec<[f64; 2]> = model.a.iter().map(|&a| [-a, 0.0]).collect();
    zeros.sort_by(|x, y| y[0].total_cmp(&x[0]));
    let mut poles: Vec<[f64; 2]> = std::iter::once([0.0, 0.0])
        .chain(model.b.iter().map(|&b| [-b, 0.0]))
        .collect();
    poles.sort_by(|x, y| y[0].total_cmp(&x[0]));
    Ok(PlantReport {
        summary: PlantSummary {
            method: opts.method,
            expression: tf.to_string(),
            num: tf.num().descending(),
            den: tf.den().descending(),
            zeros,
            poles,
            gain: model.k,
            critical_gain,
            fit,
            std_errors,
            model,
            records: fits,
            thesis,
            solver,
            warnings,
        },
        series,
    })
}

#[allow(clippy::too_many_arguments)]
fn excitation_warnings(
    start: Option<&PlantModel>,
    records: &[StepRecord],
    ends: &[usize],
    saturation: &[Option<usize>],
    opts: &PlantFitOptions,
    model: &PlantModel,
    std: &PlantStdErrors,
    fits: &[RecordFit],
    warnings: &mut Vec<Warning>,
) {
    // Zeros make no modes: the transient lasts as long as the slowest pole — of the fit, or of
    // the start when the fit's poles are poorly determined.
    let slowest = model
        .b
        .iter()
        .chain(start.map(|m| m.b.as_slice()).unwrap_or(&[]))
        .fold(f64::INFINITY, |m, &x| m.min(x));
    let fastest = model.b.iter().fold(0.0_f64, |m, &x| m.max(x));
    for (r, rec) in records.iter().enumerate() {
        let end = ends[r];
        let pre = rec.pre_trigger_samples;
        let duration = rec.time[end - 1] - rec.trigger_time;
        let label = if records.len() > 1 {
            format!(
                "record {} (lines {}–{})",
                r + 1,
                rec.line(0),
                rec.line(rec.len() - 1)
            )
        } else {
            format!(
                "the record (lines {}–{})",
                rec.line(0),
                rec.line(rec.len() - 1)
            )
        };
        let plateau_fitted = saturation[r].is_some_and(|k| k < end);
        if slowest.is_finite() && duration * slowest < 3.0 {
            warnings.push(Warning::new(
                WarningKind::TooShort,
                format!(
                    "{label} fits {} s after the step, less than 3 time constants of the slowest pole ({} s)",
                    num(duration),
                    num(1.0 / slowest)
                ),
            ));
        } else if !plateau_fitted && !settled_into_ramp(&rec.time[pre..end], &rec.output[pre..end])
        {
            warnings.push(Warning::new(
                WarningKind::TooShort,
                format!(
                    "{label} ends before the response settles into the ramp of a type-1 plant (its slope still changes over the last quarter)"
                ),
            ));
        }
        if let Some(k) = saturation[r] {
            let post = rec.len() - pre;
            let rising = k.saturating_sub(pre);
            if rising * 10 < post || rising < 30 {
                warnings.push(Warning::new(
                    WarningKind::SaturatedThroughout,
                    format!(
                        "{label} saturates {} s after the step: only {rising} of {post} samples show the rise",
                        num(rec.time[k.min(rec.len() - 1)] - rec.trigger_time)
                    ),
                ));
            } else if !opts.until_saturation && (rec.len() - k) * 10 > post {
                warnings.push(Warning::new(
                    WarningKind::SaturationIncluded,
                    format!(
                        "{label} has a plateau from t = {} s that the linear model cannot follow; fit until saturation",
                        num(rec.time[k])
                    ),
                ));
            }
        }
        let dt = (rec.time[end - 1] - rec.time[0]) / (end - 1).max(1) as f64;
        if fastest > 0.0 && dt * fastest > 0.5 {
            warnings.push(Warning::new(
                WarningKind::Undersampled,
                format!(
                    "{label} is sampled every {} s, more than half the fastest time constant ({} s)",
                    num(dt),
                    num(1.0 / fastest)
                ),
            ));
        }
        // Residual against noise: a model that does not explain the data.
        let f = &fits[r];
        if let Some(w) = poor_fit(
            &label,
            f.fit.rmse,
            noise_sd(&rec.output[..end]),
            "more zeros or poles, or a nonlinearity (saturation, backlash)?",
        ) {
            warnings.push(w);
        }
        // Signal against residual: a response within the noise.
        let signal = rms_dev(&rec.output[pre..end]);
        if signal.is_nan() || signal <= 3.0 * f.fit.rmse {
            warnings.push(Warning::new(
                WarningKind::NoStep,
                format!(
                    "{label}: the response (RMS {} V) hardly exceeds the residual (RMS {} V)",
                    num(signal),
                    num(f.fit.rmse)
                ),
            ));
        }
    }
    let rel = |v: f64, s: Option<f64>| s.map(|s| s / v.abs());
    let mut bad = Vec::new();
    if opts.method == Method::Lsq {
        if rel(model.k, std.gain).is_none_or(|r| r > 0.5) {
            bad.push("gain".to_string());
        }
        for (i, &a) in model.a.iter().enumerate() {
            if rel(a, std.zeros.get(i).copied().flatten()).is_none_or(|r| r > 0.5) {
                bad.push(format!("zero at −{}", num(a)));
            }
        }
        for (j, &b) in model.b.iter().enumerate() {
            if rel(b, std.poles.get(j + 1).copied().flatten()).is_none_or(|r| r > 0.5) {
                bad.push(format!("pole at −{}", num(b)));
            }
        }
    }
    if !bad.is_empty() {
        warnings.push(Warning::new(
            WarningKind::PoorlyDetermined,
            format!(
                "the data hardly determine the {} (standard error above 50 % or undefined): fewer zeros and poles may do",
                bad.join(", ")
            ),
        ));
    }
}

/// Whether the slope over the last eighth of the record matches the slope over the eighth
/// before it (within 20 %, or within four standard errors of the difference).
fn settled_into_ramp(t: &[f64], y: &[f64]) -> bool {
    let n = t.len();
    let w = n / 8;
    if w < 5 {
        return true;
    }
    let (s1, e1) = line_slope(&t[n - 2 * w..n - w], &y[n - 2 * w..n - w]);
    let (s2, e2) = line_slope(&t[n - w..], &y[n - w..]);
    let d = (s2 - s1).abs();
    d <= 0.2 * s1.abs().max(s2.abs()) || d <= 4.0 * e1.hypot(e2)
}

/// Least-squares slope and its standard error.
fn line_slope(t: &[f64], y: &[f64]) -> (f64, f64) {
    let n = t.len() as f64;
    let tm = t.iter().sum::<f64>() / n;
    let ym = y.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (a, b) in t.iter().zip(y) {
        sxy += (a - tm) * (b - ym);
        sxx += (a - tm) * (a - tm);
    }
    if sxx <= 0.0 {
        return (0.0, f64::INFINITY);
    }
    let slope = sxy / sxx;
    let ssr: f64 = t
        .iter()
        .zip(y)
        .map(|(a, b)| {
            let r = b - ym - slope * (a - tm);
            r * r
        })
        .sum();
    (slope, (ssr / (n - 2.0).max(1.0) / sxx).sqrt())
}

fn rms_dev(y: &[f64]) -> f64 {
    if y.is_empty() {
        return 0.0;
    }
    let y0 = y[0];
    (y.iter().map(|v| (v - y0) * (v - y0)).sum::<f64>() / y.len() as f64).sqrt()
}

impl fmt::Display for PlantSummary {
    /// The `--format text` report.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "G(s) = {}", self.expression)?;
        let zpk = |m: &PlantModel| {
            let z: String = m.a.iter().map(|a| format!("(s + {})", num(*a))).collect();
            let p: String = m.b.iter().map(|b| format!("(s + {})", num(*b))).collect();
            format!("{} {z} / (s {p})", num(m.k))
        };
        writeln!(
            f,
            "     = {}    [eq. (1) form, method {}]",
            zpk(&self.model),
            self.method
        )?;
        writeln!(f, "gain k: {} {}", num(self.gain), pm(self.std_errors.gain))?;
        for (i, z) in self.zeros.iter().enumerate() {
            writeln!(
                f,
                "zero:   {} {}",
                num(z[0]),
                pm(self.std_errors.zeros.get(i).copied().flatten())
            )?;
        }
        for (j, p) in self.poles.iter().enumerate() {
            writeln!(
                f,
                "pole:   {} {}",
                num(p[0]),
                pm(self.std_errors.poles.get(j).copied().flatten())
            )?;
        }
        match self.critical_gain {
            Some(k) => writeln!(f, "critical gain (Routh–Hurwitz): {}", num(k))?,
            None => writeln!(f, "critical gain: none (stable for every K)")?,
        }
        writeln!(
            f,
            "fit: NRMSE {}, R² {}, RMSE {} V over {} samples",
            num(self.fit.nrmse),
            num(self.fit.r2),
            num(self.fit.rmse),
            self.fit.samples
        )?;
        for (r, rec) in self.records.iter().enumerate() {
            writeln!(
                f,
                "record {}: U = {} V at t0 = {} s, offset {} V removed, {} of {} samples fitted{}, NRMSE {}",
                r + 1,
                num(rec.amplitude),
                num(rec.trigger_time),
                num(rec.offset_removed),
                rec.fitted_samples,
                rec.samples,
                rec.saturation_time
                    .map(|t| format!(" (plateau from {} s)", num(t)))
                    .unwrap_or_default(),
                num(rec.fit.nrmse)
            )?;
        }
        if let Some(s) = &self.solver {
            writeln!(
                f,
                "solver: {} evaluations, {}",
                s.evaluations, s.termination
            )?;
        }
        for w in &self.warnings {
            writeln!(f, "warning: {w}")?;
        }
        Ok(())
    }
}

impl fmt::Display for PlantReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.summary.fmt(f)
    }
}
