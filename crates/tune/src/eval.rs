//! Evaluating one pair of gains on the linear model.

use crate::problem::{Constraint, Objective, Problem};
use piezogrip_lti::{Sampled, StepModel, check_settles, default_grid, margins};
use piezogrip_thesis::ForceLoop;

/// Step metrics and constraint quantities of the loop at one `(K, ℓ)`.
///
/// Metrics that a problem does not need are left `None`, so a sweep does not pay for margins
/// or effort it will not use. An unstable loop has `stable = false` and NaN metrics.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Metrics {
    /// Feedforward gain K (V/V).
    pub gain: f64,
    /// Rate gain ℓ (V/V).
    pub rate_gain: f64,
    /// Whether every closed-loop pole is in the open left half-plane.
    pub stable: bool,
    /// Why the metrics are missing, when they are.
    pub failure: Option<String>,
    /// Rise time (s), with the problem's rise limits.
    pub rise_time: f64,
    /// Settling time (s), with the problem's band.
    pub settling_time: f64,
    /// Overshoot (%).
    pub overshoot: f64,
    /// Integral of absolute error of the unit step, `∫|1 − y/y∞| dt` (s).
    pub iae: f64,
    /// Whether `dy/dt ≥ 0` throughout (computed only when a constraint needs it).
    pub monotonic: Option<bool>,
    /// Largest `|u|` for the problem's reference step (V), when needed.
    pub peak_effort: Option<f64>,
    /// Gain margin (dB), when needed.
    pub gain_margin_db: Option<f64>,
    /// Phase margin (degrees), when needed.
    pub phase_margin: Option<f64>,
    /// Peak force (N), apparatus evaluations only.
    pub peak_force: Option<f64>,
}

impl Metrics {
    /// A point with no usable step response.
    pub fn failed(gain: f64, rate_gain: f64, stable: bool, why: String) -> Self {
        Self {
            gain,
            rate_gain,
            stable,
            failure: Some(why),
            rise_time: f64::NAN,
            settling_time: f64::NAN,
            overshoot: f64::NAN,
            iae: f64::NAN,
            monotonic: None,
            peak_effort: None,
            gain_margin_db: None,
            phase_margin: None,
            peak_force: None,
        }
    }

    /// The objective's value (∞ when undefined).
    pub fn objective(&self, objective: Objective) -> f64 {
        let v = match objective {
            Objective::RiseTime => self.rise_time,
            Objective::SettlingTime => self.settling_time,
            Objective::Iae => self.iae,
        };
        if v.is_finite() { v } else { f64::INFINITY }
    }

    /// Whether the point is usable and meets every constraint.
    pub fn feasible(&self, problem: &Problem) -> bool {
        self.failure.is_none()
            && self.objective(problem.objective).is_finite()
            && problem.constraints.iter().all(|c| c.satisfied(self))
    }

    /// Sum of normalised constraint violations (∞ if the point has no response).
    pub fn violation(&self, problem: &Problem) -> f64 {
        if self.failure.is_some() {
            return f64::INFINITY;
        }
        problem.constraints.iter().map(|c| c.violation(self)).sum()
    }

    /// A short description of what is wrong with the point, for error messages.
    pub fn describe_violation(&self) -> String {
        match &self.failure {
            Some(f) => f.clone(),
            None => format!(
                "overshoot {:.3} %, rise time {:.4} s",
                self.overshoot, self.rise_time
            ),
        }
    }
}

/// Evaluates the problem's loop at `(gain, rate_gain)`. Never fails: a loop without a usable
/// step response comes back with `failure` set.
pub fn evaluate(problem: &Problem, gain: f64, rate_gain: f64) -> Metrics {
    match try_evaluate(problem, gain, rate_gain) {
        Ok(m) => m,
        Err((stable, why)) => Metrics::failed(gain, rate_gain, stable, why),
    }
}

fn try_evaluate(problem: &Problem, gain: f64, rate_gain: f64) -> Result<Metrics, (bool, String)> {
    let fl = ForceLoop {
        plant: problem.plant.clone(),
        rate_sensor: problem.rate_sensor.clone(),
        kind: problem.kind,
        gain,
        rate_gain,
    };
    let fail = |stable: bool| move |e: piezogrip_lti::Error| (stable, e.to_string());
    let t = fl.closed_loop().map_err(fail(false))?;
    let model = StepModel::new(&t).map_err(fail(false))?;
    let yf = check_settles(&model).map_err(|e| {
        let stable = !matches!(e, piezogrip_lti::Error::Unstable { .. });
        (stable, e.to_string())
    })?;
    let grid = default_grid(&model).map_err(fail(true))?;
    let (dt, n) = (grid.dt(), grid.len());
    let y = model.sample(dt, n);
    let info = Sampled::on_grid(&grid, &y, &model)
        .and_then(|tr| tr.step_info(yf, &problem.step_info))
        .map_err(fail(true))?;
    // ∫|1 − y/y∞| dt, trapezoidal on the grid; the grid ends when the error is ~1e-4, so the
    // tail is negligible.
    let mut iae = 0.0;
    let mut prev = 1.0;
    for &v in &y[1..] {
        let e = (1.0 - v / yf).abs();
        iae += 0.5 * (prev + e) * dt;
        prev = e;
    }
    let mut m = Metrics {
        gain,
        rate_gain,
        stable: true,
        failure: None,
        rise_time: info.rise_time,
        settling_time: info.settling_time,
        overshoot: info.overshoot,
        iae,
        monotonic: None,
        peak_effort: None,
        gain_margin_db: None,
        phase_margin: None,
        peak_force: None,
    };
    for c in &problem.constraints {
        match c {
            Constraint::Monotonic if m.monotonic.is_none() => {
                let d = model.sample_derivative(dt, n);
                let scale = d.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
                m.monotonic = Some(d.iter().all(|&v| v >= -1e-9 * scale));
            }
            Constraint::MaxEffort { step, .. } if m.peak_effort.is_none() => {
                let e = fl.effort().map_err(fail(true))?;
                let em = StepModel::new(&e).map_err(fail(true))?;
                let eg = default_grid(&em).map_err(fail(true))?;
                let u = em.sample(eg.dt(), eg.len());
                let peak = u.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
                m.peak_effort = Some(peak * step.abs());
            }
            Constraint::MinGainMargin(_) | Constraint::MinPhaseMargin(_)
                if m.gain_margin_db.is_none() =>
            {
                let l = fl.loop_transfer().map_err(fail(true))?;
                let mg = margins(&l).map_err(fail(true))?;
                m.gain_margin_db = Some(mg.gain_margin_db);
                m.phase_margin = Some(mg.phase_margin);
            }
            _ => {}
        }
    }
    Ok(m)
}
