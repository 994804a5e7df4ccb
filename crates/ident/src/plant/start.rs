//! Starting points: the §3.1 procedure's model brought to the fitted structure, and a start
//! from the ramp asymptote when the procedure does not apply.

use super::*;

/// Brings a start model to `nz` zeros and `nb` poles besides the integrator, keeping its
/// velocity constant: extra zeros and poles go beyond the fastest pole, surplus poles are the
/// fastest, a surplus zero is the slowest.
pub(super) fn adapt(start: &PlantModel, nz: usize, nb: usize, t_max: f64) -> PlantModel {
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
pub(super) fn fallback_start(stack: &Stack, nz: usize, nb: usize) -> Result<PlantModel> {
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
