//! What a fit returns: the summary and report types, their warnings and their text form.

use super::*;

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
    /// Why the solver stopped, in words.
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

#[allow(clippy::too_many_arguments)]
pub(super) fn build_report(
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
pub(super) fn excitation_warnings(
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
pub(super) fn settled_into_ramp(t: &[f64], y: &[f64]) -> bool {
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
pub(super) fn line_slope(t: &[f64], y: &[f64]) -> (f64, f64) {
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

pub(super) fn rms_dev(y: &[f64]) -> f64 {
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
