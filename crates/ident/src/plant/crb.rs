//! The Cramér–Rao bound of a plant fit: the standard errors no unbiased fit can beat.

use super::*;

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
