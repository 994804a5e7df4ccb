//! The PVDF rate sensor from a pencil-point-break record, §3.2.
//!
//! Breaking a 0.5 mm pencil lead on the film drops the force it exerts to zero "in less than a
//! microsecond" (Hsu's acoustic-emission source): a force step `ΔF < 0` at `t₀`. The film across
//! 1 MΩ and its buffer respond like a second-order band-pass,
//!
//! ```text
//!   R(s) = g s / (s² + 2ζωₙ s + ωₙ²)          (eq. (4): 10⁶ s / (s² + 1.4·10⁴ s + 1.8·10⁹))
//! ```
//!
//! whose step response is `ΔF·g·e^{−σt} sin(ω_d t)/ω_d`, `σ = ζωₙ`, `ω_d = ωₙ√(1 − ζ²)` —
//! negative for an unloading. Fig. 21 also shows a 2 kHz low-frequency mode, attributed to the
//! surface's oscillation after unloading and ignored in eq. (4); [`SensorFitOptions::second_mode`]
//! fits it as a second band-pass term in parallel, reported apart, so the main mode stays the
//! `R(s)` the loop uses (the one with the higher natural frequency).
//!
//! The fit: the trigger is found where the output leaves its baseline by more than six noise
//! standard deviations (noise from the second differences, which the smooth response hardly
//! touches) and extrapolated back along the initial slope; a grid over damped frequency and
//! damping ratio, with the amplitude and offset solved linearly at each point (variable
//! projection), finds the mode (and then the second mode with the first held); Levenberg–Marquardt
//! then refines `ln σ`, `ln ω_d`, the amplitudes, `t₀` and the offset together, with the exact
//! derivatives as Jacobian. Parametrising by `ln σ` and `ln ω_d` keeps the mode stable and
//! underdamped (`0 < ζ < 1`). The gain needs the force step: `g = A·ω_d/ΔF` (the thesis: the
//! exact force "will only have a scaling effect"); with the default `ΔF = −1` it is per volt of
//! force signal dropped.
//!
//! Note on the thesis's numbers: §3.2 states ωₙ = 42·10³ rad/s and ζ = 0.3, but eq. (4) has
//! ωₙ = √(1.8·10⁹) = 42 426 rad/s and ζ = 1.4·10⁴/(2·42 426) = 0.165; and 42·10³ rad/s is
//! 6.7 kHz, not the "25 kHz" of the text. Tests use eq. (4)'s coefficients as the truth.

use crate::data::Record;
use crate::error::{Error, Result, check_option};
use crate::plant::{SolverInfo, covariance};
use crate::prep::{Resample, median, prepare_grid};
use crate::report::{FitQuality, Series, Warning, WarningKind, noise_sd, num, pm, poor_fit};
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::storage::Owned;
use nalgebra::{DMatrix, DVector, Dyn, Matrix3, Vector3};
use piezogrip_lti::TransferFunction;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Options of [`fit_rate_sensor`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorFitOptions {
    /// Fit the second (surface) mode too.
    pub second_mode: bool,
    /// The force-signal step at the break (V at the adder); negative for the unloading. Only
    /// scales the gain. Default −1.
    pub step: f64,
    /// The break time `t₀` (s); detected from the output when `None`.
    pub trigger_time: Option<f64>,
    /// Refine `t₀` in the fit. Default true.
    pub fit_trigger: bool,
    /// Fit at most this long after the trigger (s); default the whole record.
    pub window: Option<f64>,
    /// Keep only samples with `from ≤ t ≤ to` (s).
    pub trim: Option<(f64, f64)>,
    /// Resampling.
    pub resample: Resample,
    /// Solver budget: evaluations per parameter. Default 100.
    pub patience: usize,
}

impl Default for SensorFitOptions {
    fn default() -> Self {
        Self {
            second_mode: false,
            step: -1.0,
            trigger_time: None,
            fit_trigger: true,
            window: None,
            trim: None,
            resample: Resample::Auto,
            patience: 100,
        }
    }
}

/// One band-pass mode `g s / (s² + 2ζωₙ s + ωₙ²)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Mode {
    /// Undamped natural frequency ωₙ (rad/s).
    pub natural_frequency: f64,
    /// Damping ratio ζ.
    pub damping_ratio: f64,
    /// Gain `g` (rad/s: V of rate signal per V of force signal, times rad/s).
    pub gain: f64,
    /// ωₙ in Hz, for reading against the thesis's "kHz".
    pub frequency_hz: f64,
}

impl Mode {
    fn new(sigma: f64, wd: f64, amplitude: f64, step: f64) -> Self {
        let wn = sigma.hypot(wd);
        Self {
            natural_frequency: wn,
            damping_ratio: sigma / wn,
            gain: amplitude * wd / step,
            frequency_hz: wn / (2.0 * std::f64::consts::PI),
        }
    }

    /// The transfer function `g s / (s² + 2ζωₙ s + ωₙ²)`.
    pub fn transfer_function(&self) -> Result<TransferFunction> {
        let wn = self.natural_frequency;
        Ok(TransferFunction::from_descending(
            &[self.gain, 0.0],
            &[1.0, 2.0 * self.damping_ratio * wn, wn * wn],
        )?)
    }
}

/// Standard errors of a mode's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ModeStdErrors {
    /// Of ωₙ (rad/s).
    pub natural_frequency: Option<f64>,
    /// Of ζ.
    pub damping_ratio: Option<f64>,
    /// Of `g`.
    pub gain: Option<f64>,
}

/// Standard errors of the sensor fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorStdErrors {
    /// Of ωₙ (rad/s).
    pub natural_frequency: Option<f64>,
    /// Of ζ.
    pub damping_ratio: Option<f64>,
    /// Of `g`.
    pub gain: Option<f64>,
    /// Of the trigger time (s), when fitted.
    pub trigger_time: Option<f64>,
    /// Of the second mode, when fitted.
    pub second_mode: Option<ModeStdErrors>,
}

/// A sensor fit without its series.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorSummary {
    /// ωₙ of the main mode (rad/s).
    pub natural_frequency: f64,
    /// ζ of the main mode.
    pub damping_ratio: f64,
    /// `g` of the main mode.
    pub gain: f64,
    /// ωₙ in Hz.
    pub frequency_hz: f64,
    /// `R(s)` of the main mode as an expression.
    pub expression: String,
    /// Numerator of `R(s)` (main mode), descending coefficients.
    pub num: Vec<f64>,
    /// Denominator of `R(s)` (main mode), descending coefficients.
    pub den: Vec<f64>,
    /// The second (surface) mode, when fitted.
    pub second_mode: Option<Mode>,
    /// Quality over the samples fitted.
    pub fit: FitQuality,
    /// Standard errors.
    pub std_errors: SensorStdErrors,
    /// The break time `t₀` (s).
    pub trigger_time: f64,
    /// The output's baseline (V): pre-trigger offset fitted.
    pub offset: f64,
    /// The force step assumed (V).
    pub step: f64,
    /// The solver's ending.
    pub solver: SolverInfo,
    /// Where the data may not support the result.
    pub warnings: Vec<Warning>,
}

/// A sensor fit and its series.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorReport {
    /// Everything but the series (flattened into the JSON object).
    #[serde(flatten)]
    pub summary: SensorSummary,
    /// Data against model over the samples fitted.
    pub series: Series,
}

impl SensorReport {
    /// The summary alone.
    pub fn summary(&self) -> &SensorSummary {
        &self.summary
    }
}

/// `(σ, ω_d)` of each mode plus linear amplitudes: the model `y₀ + Σ Aₘ e^{−σₘτ} sin(ω_{d,m} τ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Damped {
    sigma: f64,
    wd: f64,
}

/// `e^{−στ} sin(ω τ)` for every sample (0 before the trigger), with `τ` nearly uniform: by
/// complex recurrence, re-anchored exactly every 64 samples.
fn damped_basis(m: Damped, tau: &[f64], out: &mut Vec<f64>) {
    out.clear();
    out.reserve(tau.len());
    let first = tau.iter().position(|&t| t >= 0.0).unwrap_or(tau.len());
    out.extend(std::iter::repeat_n(0.0, first));
    if first == tau.len() {
        return;
    }
    let dt = if tau.len() > first + 1 {
        tau[first + 1] - tau[first]
    } else {
        0.0
    };
    let (wr, wi) = {
        let e = (-m.sigma * dt).exp();
        (e * (m.wd * dt).cos(), e * (m.wd * dt).sin())
    };
    let (mut zr, mut zi) = (0.0, 0.0);
    for (k, &t) in tau.iter().enumerate().skip(first) {
        if (k - first) % 64 == 0 {
            let e = (-m.sigma * t).exp();
            zr = e * (m.wd * t).cos();
            zi = e * (m.wd * t).sin();
        }
        out.push(zi);
        let nr = zr * wr - zi * wi;
        zi = zr * wi + zi * wr;
        zr = nr;
    }
}

/// Least squares of `y` on the given columns plus a constant, by normal equations (≤ 3
/// columns). Returns the SSR.
fn project(y: &[f64], yy: f64, cols: &[&[f64]]) -> f64 {
    let p = cols.len() + 1;
    let mut ata = Matrix3::<f64>::zeros();
    let mut aty = Vector3::<f64>::zeros();
    let col = |j: usize, k: usize| -> f64 { if j < cols.len() { cols[j][k] } else { 1.0 } };
    for (k, &yk) in y.iter().enumerate() {
        for i in 0..p {
            let ci = col(i, k);
            aty[i] += ci * yk;
            for j in i..p {
                ata[(i, j)] += ci * col(j, k);
            }
        }
    }
    for i in 0..p {
        for j in 0..i {
            ata[(i, j)] = ata[(j, i)];
        }
    }
    for i in p..3 {
        ata[(i, i)] = 1.0;
    }
    match ata.cholesky() {
        Some(ch) => {
            let th = ch.solve(&aty);
            let r = yy - th.dot(&aty);
            // A NaN is no fit (`max` would make it a perfect one).
            if r.is_nan() {
                f64::INFINITY
            } else {
                r.max(0.0)
            }
        }
        None => f64::INFINITY,
    }
}

/// Grid search over damped frequency and damping ratio for one mode, with `fixed` modes'
/// bases as further linear columns.
/// The frequencies the grid search visits, rad/s: from `lo` up to `hi` in steps of 4 %.
fn grid_frequencies(lo: f64, hi: f64) -> Vec<f64> {
    // Bounded: `lo > 0` and the ratio is finite (both come from the record's span and step),
    // so at most ln(hi/lo)/ln(1.04) + 1 steps.
    let mut ws = Vec::new();
    let mut w = lo;
    while w <= hi && ws.len() < MAX_GRID_FREQUENCIES {
        ws.push(w);
        w *= 1.04;
    }
    ws
}

/// Never more frequencies than this (a 1e-300 s step would ask for 17,000 — the record's caps
/// keep real ones far below).
const MAX_GRID_FREQUENCIES: usize = 20_000;

/// The best damped mode on the grid (least residual after projecting out `fixed` and a
/// constant). The frequencies are searched in parallel; the result is the one a sequential
/// scan would find (the lowest residual, the first frequency on ties). `tick` is called once
/// per frequency.
fn grid_mode(
    tau: &[f64],
    y: &[f64],
    fixed: &[Vec<f64>],
    ws: &[f64],
    avoid: Option<f64>,
    tick: &(dyn Fn() + Sync),
) -> Option<Damped> {
    use rayon::prelude::*;
    const ZETAS: [f64; 12] = [
        0.005, 0.01, 0.02, 0.035, 0.05, 0.08, 0.12, 0.17, 0.25, 0.35, 0.5, 0.7,
    ];
    let yy: f64 = y.iter().map(|v| v * v).sum();
    ws.par_iter()
        .enumerate()
        .inspect(|_| tick())
        .filter(|(_, w)| avoid.is_none_or(|a| (*w / a - 1.0).abs() > 0.2))
        .map_init(Vec::new, |basis, (i, &w)| {
            let mut best: Option<(f64, usize, Damped)> = None;
            for (j, &z) in ZETAS.iter().enumerate() {
                let m = Damped {
                    sigma: z * w / (1.0 - z * z).sqrt(),
                    wd: w,
                };
                damped_basis(m, tau, basis);
                let mut cols: Vec<&[f64]> = fixed.iter().map(|v| v.as_slice()).collect();
                cols.push(basis);
                let ssr = project(y, yy, &cols);
                if best.is_none_or(|b| ssr < b.0) {
                    best = Some((ssr, i * ZETAS.len() + j, m));
                }
            }
            best
        })
        .flatten()
        .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
        .map(|b| b.2)
}

/// The LM problem: `x = [ln σ₁, ln ω₁, A₁, (ln σ₂, ln ω₂, A₂), (t₀), y₀]`.
struct Problem<'a> {
    time: &'a [f64],
    y: &'a [f64],
    modes: usize,
    fit_trigger: bool,
    t0_fixed: f64,
    x: DVector<f64>,
    /// Called once per residual evaluation (progress).
    tick: &'a (dyn Fn() + Sync),
}

impl Problem<'_> {
    fn t0(&self) -> f64 {
        if self.fit_trigger {
            self.x[3 * self.modes]
        } else {
            self.t0_fixed
        }
    }
    fn y0(&self) -> f64 {
        self.x[self.x.len() - 1]
    }
    fn mode(&self, m: usize) -> (f64, f64, f64) {
        (
            self.x[3 * m].exp(),
            self.x[3 * m + 1].exp(),
            self.x[3 * m + 2],
        )
    }
    fn model(&self) -> Vec<f64> {
        let t0 = self.t0();
        let y0 = self.y0();
        self.time
            .iter()
            .map(|&t| {
                let tau = t - t0;
                let mut v = y0;
                if tau >= 0.0 {
                    for m in 0..self.modes {
                        let (s, w, a) = self.mode(m);
                        v += a * (-s * tau).exp() * (w * tau).sin();
                    }
                }
                v
            })
            .collect()
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.x.copy_from(x);
    }

    fn params(&self) -> DVector<f64> {
        self.x.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        (self.tick)();
        let m = self.model();
        if !self.x.iter().all(|v| v.is_finite()) || !m.iter().all(|v| v.is_finite()) {
            return Some(DVector::from_element(self.y.len(), 1e30));
        }
        Some(DVector::from_iterator(
            self.y.len(),
            m.iter().zip(self.y).map(|(f, y)| f - y),
        ))
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let n = self.y.len();
        let p = self.x.len();
        let t0 = self.t0();
        let mut jac = DMatrix::zeros(n, p);
        for (k, &t) in self.time.iter().enumerate() {
            let tau = t - t0;
            jac[(k, p - 1)] = 1.0;
            if tau < 0.0 {
                continue;
            }
            let mut dt0 = 0.0;
            for m in 0..self.modes {
                let (s, w, a) = self.mode(m);
                let e = (-s * tau).exp();
                let (sn, cs) = (w * tau).sin_cos();
                jac[(k, 3 * m)] = -s * tau * a * e * sn;
                jac[(k, 3 * m + 1)] = w * tau * a * e * cs;
                jac[(k, 3 * m + 2)] = e * sn;
                dt0 -= a * e * (w * cs - s * sn);
            }
            if self.fit_trigger {
                jac[(k, 3 * self.modes)] = dt0;
            }
        }
        jac.iter().all(|v| v.is_finite()).then_some(jac)
    }
}

/// The break time: where the output leaves its baseline, extrapolated back along the initial
/// slope. Returns `(t₀, baseline)`.
fn detect_trigger(time: &[f64], y: &[f64]) -> Result<(f64, f64)> {
    let n = y.len();
    let sd = noise_sd(y);
    let head = (n / 50).clamp(5, 200).min(n);
    let base = median(&mut y[..head].to_vec());
    let peak = y.iter().fold(0.0_f64, |m, v| m.max((v - base).abs()));
    let threshold = (6.0 * sd).max(0.02 * peak);
    let Some(ic) = y.iter().position(|v| (v - base).abs() > threshold) else {
        return Err(Error::NoStep(
            "the output never leaves its baseline: no pencil break in the record".into(),
        ));
    };
    if ic < 3 {
        return Ok((time[0], 0.0));
    }
    let dt = time[ic] - time[ic - 1];
    let slope = if ic + 2 < n {
        (y[ic + 2] - y[ic]) / (time[ic + 2] - time[ic])
    } else {
        0.0
    };
    let back = if slope != 0.0 && ((y[ic] - base) / slope) > 0.0 {
        ((y[ic] - base) / slope).min(3.0 * dt)
    } else {
        dt
    };
    let t0 = time[ic] - back;
    let pre: Vec<f64> = (0..n)
        .take_while(|&k| time[k] < t0 - 2.0 * dt)
        .map(|k| y[k])
        .collect();
    let baseline = if pre.len() >= 5 {
        pre.iter().sum::<f64>() / pre.len() as f64
    } else {
        base
    };
    Ok((t0, baseline))
}

/// Fits the rate sensor to a pencil-break record (see the module documentation). The input
/// column, if any, is ignored.
pub fn fit_rate_sensor(rec: &Record, opts: &SensorFitOptions) -> Result<SensorReport> {
    fit_rate_sensor_with_progress(rec, opts, &|_, _| {})
}

/// [`fit_rate_sensor`], calling `progress(done, total)` as the work advances: one unit per
/// frequency of each mode's grid search, then one per solver evaluation up to its budget
/// (`patience` × (parameters + 1)); `total` is known once the record is prepared and does not
/// change after. The solver usually stops well before its budget: the last call is then
/// `(total, total)`. Called from several threads at once during the grid search.
pub fn fit_rate_sensor_with_progress(
    rec: &Record,
    opts: &SensorFitOptions,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<SensorReport> {
    check_option(
        "step",
        opts.step,
        opts.step != 0.0,
        "a non-zero force step (V)",
    )?;
    let rec = prepare_grid(rec, opts.trim, opts.resample)?;
    let n_all = rec.len();
    let (t0, baseline) = match opts.trigger_time {
        Some(t0) => {
            check_option("trigger time", t0, true, "a finite time (s)")?;
            crate::error::check_within("trigger time", t0, &rec.time)?;
            let pre: Vec<f64> = (0..n_all)
                .take_while(|&k| rec.time[k] < t0)
                .map(|k| rec.output[k])
                .collect();
            let b = if pre.is_empty() {
                0.0
            } else {
                pre.iter().sum::<f64>() / pre.len() as f64
            };
            (t0, b)
        }
        None => detect_trigger(&rec.time, &rec.output)?,
    };
    let end = match opts.window {
        Some(w) => {
            check_option("window", w, w > 0.0, "a positive duration (s)")?;
            rec.time.iter().take_while(|&&t| t <= t0 + w).count()
        }
        None => n_all,
    };
    let time = &rec.time[..end];
    let y: Vec<f64> = rec.output[..end].iter().map(|v| v - baseline).collect();
    let post = time.iter().filter(|&&t| t >= t0).count();
    let modes = if opts.second_mode { 2 } else { 1 };
    let needed = 20 * modes + 10;
    if post < needed {
        return Err(Error::TooFewSamples {
            what: "the record after the break",
            got: post,
            needed,
            first_line: rec.line(end - post.min(end)),
            last_line: rec.line(end.saturating_sub(1)),
        });
    }
    let tau: Vec<f64> = time.iter().map(|t| t - t0).collect();
    let t_post = tau[end - 1];
    let dt = t_post / (post - 1).max(1) as f64;
    let (lo, hi) = (
        2.0 * std::f64::consts::PI * 1.5 / t_post,
        std::f64::consts::PI / (4.0 * dt),
    );
    let ws = grid_frequencies(lo, hi);
    let params = 3 * modes + usize::from(opts.fit_trigger) + 1;
    let budget = (opts.patience.max(1) * (params + 1)) as u64;
    let total = (ws.len() * modes) as u64 + budget;
    let done = std::sync::atomic::AtomicU64::new(0);
    let tick = || {
        let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        progress(d.min(total), total);
    };
    progress(0, total);
    let first = grid_mode(&tau, &y, &[], &ws, None, &tick).ok_or_else(|| {
        Error::Solver("the record is too short for any mode to be resolved".into())
    })?;
    let mut start = vec![first];
    if opts.second_mode {
        let mut b1 = Vec::new();
        damped_basis(first, &tau, &mut b1);
        let second = grid_mode(&tau, &y, &[b1], &ws, Some(first.wd), &tick)
            .ok_or_else(|| Error::Solver("no second mode could be placed".into()))?;
        start.push(second);
    }

    // Linear amplitudes at the start.
    let mut x0 = Vec::new();
    {
        let bases: Vec<Vec<f64>> = start
            .iter()
            .map(|&m| {
                let mut b = Vec::new();
                damped_basis(m, &tau, &mut b);
                b
            })
            .collect();
        let mut cols: Vec<f64> = bases.concat();
        cols.extend(std::iter::repeat_n(1.0, end));
        let (th, _) = crate::search::linear_lsq(&cols, end, &y)
            .ok_or_else(|| Error::Solver("the starting amplitudes could not be solved".into()))?;
        for (m, d) in start.iter().enumerate() {
            x0.extend([d.sigma.ln(), d.wd.ln(), th[m]]);
        }
        if opts.fit_trigger {
            x0.push(t0);
        }
        x0.push(th[modes]);
    }
    let problem = Problem {
        time,
        y: &y,
        modes,
        fit_trigger: opts.fit_trigger,
        t0_fixed: t0,
        x: DVector::from_vec(x0),
        tick: &tick,
    };
    let (problem, report) = LevenbergMarquardt::new()
        .with_ftol(1e-12)
        .with_xtol(1e-12)
        .with_gtol(1e-12)
        .with_patience(opts.patience.max(1))
        .minimize(problem);
    progress(total, total);
    let converged = report.termination.was_successful();
    let model = problem.model();
    if !model.iter().all(|v| v.is_finite()) {
        return Err(Error::Solver(crate::solver::termination_text(
            &report.termination,
        )));
    }
    let jac = problem
        .jacobian()
        .ok_or_else(|| Error::Solver("no Jacobian at the optimum".into()))?;
    let ssr: f64 = model.iter().zip(&y).map(|(f, v)| (f - v) * (f - v)).sum();
    let cov = covariance(&jac, ssr);

    // Natural parameters and their standard errors (delta method).
    let mut fitted: Vec<(Mode, ModeStdErrors)> = (0..modes)
        .map(|m| {
            let (s, w, a) = problem.mode(m);
            let mode = Mode::new(s, w, a, opts.step);
            let wn = mode.natural_frequency;
            let z = mode.damping_ratio;
            // rows: ωₙ, ζ, g; columns: ln σ, ln ω_d, A
            let t = nalgebra::Matrix3::new(
                s * s / wn,
                w * w / wn,
                0.0,
                z * (1.0 - z * z),
                -z * (1.0 - z * z),
                0.0,
                0.0,
                mode.gain,
                w / opts.step,
            );
            let se = cov.as_ref().map(|c| {
                let sub = c.fixed_view::<3, 3>(3 * m, 3 * m).into_owned();
                let v = t * sub * t.transpose();
                [v[(0, 0)], v[(1, 1)], v[(2, 2)]].map(|d| (d >= 0.0).then(|| d.sqrt()))
            });
            let se = se.unwrap_or([None; 3]);
            (
                mode,
                ModeStdErrors {
                    natural_frequency: se[0],
                    damping_ratio: se[1],
                    gain: se[2],
                },
            )
        })
        .collect();
    fitted.sort_by(|a, b| b.0.natural_frequency.total_cmp(&a.0.natural_frequency));
    let (main, main_se) = fitted[0];
    let second = fitted.get(1).copied();
    let t0_fit = problem.t0();
    let t0_se = if opts.fit_trigger {
        cov.as_ref()
            .map(|c| c[(3 * modes, 3 * modes)])
            .filter(|v| *v >= 0.0)
            .map(f64::sqrt)
    } else {
        None
    };
    let tf = main.transfer_function()?;
    let quality = FitQuality::new(&y, &model);

    let mut warnings = Vec::new();
    let all_modes: Vec<Mode> = fitted.iter().map(|f| f.0).collect();
    let slowest_period = all_modes
        .iter()
        .map(|m| {
            2.0 * std::f64::consts::PI
                / (m.natural_frequency * (1.0 - m.damping_ratio.powi(2)).sqrt())
        })
        .fold(0.0_f64, f64::max);
    let fastest_period = all_modes
        .iter()
        .map(|m| 2.0 * std::f64::consts::PI / m.natural_frequency)
        .fold(f64::INFINITY, f64::min);
    let duration = time[end - 1] - t0_fit;
    if duration < 2.0 * slowest_period {
        warnings.push(Warning::new(
            WarningKind::TooShort,
            format!(
                "the record runs {} s after the break, less than two periods of the slowest mode ({} s)",
                num(duration),
                num(slowest_period)
            ),
        ));
    }
    if dt * 10.0 > fastest_period {
        warnings.push(Warning::new(
            WarningKind::Undersampled,
            format!(
                "sampled every {} s: fewer than 10 samples per period of the fastest mode ({} s)",
                num(dt),
                num(fastest_period)
            ),
        ));
    }
    let signal = (model
        .iter()
        .map(|v| (v - problem.y0()).powi(2))
        .sum::<f64>()
        / end as f64)
        .sqrt();
    if signal.is_nan() || signal <= 3.0 * quality.rmse {
        warnings.push(Warning::new(
            WarningKind::NoStep,
            format!(
                "the response (RMS {} V) hardly exceeds the residual (RMS {} V)",
                num(signal),
                num(quality.rmse)
            ),
        ));
    }
    if let Some(w) = poor_fit(
        "the pencil-break record",
        quality.rmse,
        noise_sd(&y),
        if opts.second_mode {
            "more modes than two, or not a band-pass"
        } else {
            "a second mode (the 2 kHz surface mode of §3.2)? fit it, or fit a window of the initial rise"
        },
    ) {
        warnings.push(w);
    }
    let mut bad = Vec::new();
    for (i, (m, se)) in fitted.iter().enumerate() {
        let name = if i == 0 { "main mode" } else { "second mode" };
        for (what, v, s) in [
            (
                "natural frequency",
                m.natural_frequency,
                se.natural_frequency,
            ),
            ("damping ratio", m.damping_ratio, se.damping_ratio),
            ("gain", m.gain, se.gain),
        ] {
            if s.is_none_or(|s| s > 0.5 * v.abs()) {
                bad.push(format!("{name} {what}"));
            }
        }
    }
    if !bad.is_empty() {
        warnings.push(Warning::new(
            WarningKind::PoorlyDetermined,
            format!(
                "the data hardly determine the {} (standard error above 50 % or undefined)",
                bad.join(", ")
            ),
        ));
    }
    if !converged {
        warnings.push(Warning::new(
            WarningKind::NotConverged,
            format!(
                "the solver stopped after {} evaluations without passing its convergence test ({})",
                report.number_of_evaluations,
                crate::solver::termination_text(&report.termination)
            ),
        ));
    }
    let summary = SensorSummary {
        natural_frequency: main.natural_frequency,
        damping_ratio: main.damping_ratio,
        gain: main.gain,
        frequency_hz: main.frequency_hz,
        expression: tf.to_string(),
        num: tf.num().descending(),
        den: tf.den().descending(),
        second_mode: second.map(|s| s.0),
        fit: quality,
        std_errors: SensorStdErrors {
            natural_frequency: main_se.natural_frequency,
            damping_ratio: main_se.damping_ratio,
            gain: main_se.gain,
            trigger_time: t0_se,
            second_mode: second.map(|s| s.1),
        },
        trigger_time: t0_fit,
        offset: baseline + problem.y0(),
        step: opts.step,
        solver: SolverInfo {
            evaluations: report.number_of_evaluations,
            termination: crate::solver::termination_text(&report.termination),
            converged,
        },
        warnings,
    };
    let series = Series::new(time.to_vec(), y.clone(), model, end);
    Ok(SensorReport { summary, series })
}

impl fmt::Display for SensorSummary {
    /// The `--format text` report.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "R(s) = {}", self.expression)?;
        writeln!(
            f,
            "natural frequency: {} rad/s {} ({} Hz)",
            num(self.natural_frequency),
            pm(self.std_errors.natural_frequency),
            num(self.frequency_hz)
        )?;
        writeln!(
            f,
            "damping ratio:     {} {}",
            num(self.damping_ratio),
            pm(self.std_errors.damping_ratio)
        )?;
        writeln!(
            f,
            "gain:              {} {} (for a force step of {} V)",
            num(self.gain),
            pm(self.std_errors.gain),
            num(self.step)
        )?;
        if let Some(m) = &self.second_mode {
            let se = self.std_errors.second_mode;
            writeln!(
                f,
                "second mode:       ωn {} rad/s {} ({} Hz), ζ {} {}, gain {} {}",
                num(m.natural_frequency),
                pm(se.and_then(|s| s.natural_frequency)),
                num(m.frequency_hz),
                num(m.damping_ratio),
                pm(se.and_then(|s| s.damping_ratio)),
                num(m.gain),
                pm(se.and_then(|s| s.gain))
            )?;
        }
        writeln!(
            f,
            "break at t0 = {} s, baseline {} V",
            num(self.trigger_time),
            num(self.offset)
        )?;
        writeln!(
            f,
            "fit: NRMSE {}, R² {}, RMSE {} V over {} samples",
            num(self.fit.nrmse),
            num(self.fit.r2),
            num(self.fit.rmse),
            self.fit.samples
        )?;
        writeln!(
            f,
            "solver: {} evaluations, {}",
            self.solver.evaluations, self.solver.termination
        )?;
        for w in &self.warnings {
            writeln!(f, "warning: {w}")?;
        }
        Ok(())
    }
}

impl fmt::Display for SensorReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.summary.fmt(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The parallel grid search finds what a plain sequential scan of the same grid finds (the
    /// first strict minimum in frequency-then-damping order), on a noisy two-mode record.
    #[test]
    fn the_parallel_grid_is_the_sequential_scan() {
        let dt = 2e-6;
        let tau: Vec<f64> = (0..4000).map(|k| (k as f64 - 200.0) * dt).collect();
        let mut rng = 12345u64;
        let y: Vec<f64> = tau
            .iter()
            .map(|&t| {
                rng = rng
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let noise = ((rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.02;
                let s = if t >= 0.0 {
                    (-900.0 * t).exp() * (2.0 * std::f64::consts::PI * 7000.0 * t).sin()
                        + 0.3 * (-200.0 * t).exp() * (2.0 * std::f64::consts::PI * 1500.0 * t).sin()
                } else {
                    0.0
                };
                s + noise
            })
            .collect();
        let t_post = tau[tau.len() - 1];
        let ws = grid_frequencies(
            2.0 * std::f64::consts::PI * 1.5 / t_post,
            std::f64::consts::PI / (4.0 * dt),
        );
        let calls = std::sync::atomic::AtomicUsize::new(0);
        let tick = || {
            calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        };
        let yy: f64 = y.iter().map(|v| v * v).sum();
        let sequential = |fixed: &[Vec<f64>], avoid: Option<f64>| {
            let mut best: Option<(f64, Damped)> = None;
            let mut basis = Vec::new();
            for &w in &ws {
                if avoid.is_some_and(|a| (w / a - 1.0).abs() <= 0.2) {
                    continue;
                }
                for z in [
                    0.005, 0.01, 0.02, 0.035, 0.05, 0.08, 0.12, 0.17, 0.25, 0.35, 0.5, 0.7,
                ] {
                    let m = Damped {
                        sigma: z * w / (1.0 - z * z).sqrt(),
                        wd: w,
                    };
                    damped_basis(m, &tau, &mut basis);
                    let mut cols: Vec<&[f64]> = fixed.iter().map(|v| v.as_slice()).collect();
                    cols.push(&basis);
                    let ssr = project(&y, yy, &cols);
                    if best.is_none_or(|b| ssr < b.0) {
                        best = Some((ssr, m));
                    }
                }
            }
            best.map(|b| b.1)
        };
        let first = grid_mode(&tau, &y, &[], &ws, None, &tick).unwrap();
        assert_eq!(Some(first), sequential(&[], None));
        // The 7 kHz mode, within a grid step.
        let f = first.wd / (2.0 * std::f64::consts::PI);
        assert!((f / 7000.0 - 1.0).abs() < 0.04, "{f} Hz");
        let mut b1 = Vec::new();
        damped_basis(first, &tau, &mut b1);
        let second = grid_mode(
            &tau,
            &y,
            std::slice::from_ref(&b1),
            &ws,
            Some(first.wd),
            &tick,
        );
        assert_eq!(second, sequential(&[b1], Some(first.wd)));
        // One tick per frequency and search.
        assert_eq!(calls.into_inner(), 2 * ws.len());
    }

    #[test]
    fn progress_counts_up_to_a_fixed_total() {
        let r = piezogrip_lti::TransferFunction::from_descending(&[1e6, 0.0], &[1.0, 1.4e4, 1.8e9])
            .unwrap();
        let rec = crate::synth::pencil_break_record(
            &r,
            -0.01,
            &crate::synth::SynthOptions {
                trigger_time: 1e-4,
                duration: 2e-3,
                dt: 1e-6,
                snr_db: Some(40.0),
                seed: 4,
                ..crate::synth::SynthOptions::default()
            },
        )
        .unwrap();
        let seen = std::sync::Mutex::new(Vec::new());
        let opts = SensorFitOptions {
            step: -0.01,
            ..SensorFitOptions::default()
        };
        let fit = fit_rate_sensor_with_progress(&rec, &opts, &|d, n| {
            seen.lock().unwrap().push((d, n));
        })
        .unwrap();
        let seen = seen.into_inner().unwrap();
        let total = seen[0].1;
        assert_eq!(seen[0].0, 0);
        assert!(seen.iter().all(|&(d, n)| n == total && d <= n), "{seen:?}");
        assert_eq!(*seen.last().unwrap(), (total, total));
        // The solver's budget is 100 evaluations per (parameter + 1), for 5 parameters (σ, ω,
        // A, t₀, y₀); the rest is the grid, one unit per frequency, every one reported.
        let grid = total - 100 * 6;
        assert!(grid > 100, "{total}");
        assert!(seen.len() as u64 > grid, "{} calls", seen.len());
        assert!(fit.summary.solver.converged);
    }
}
