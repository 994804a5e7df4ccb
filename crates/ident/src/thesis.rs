//! The thesis's own identification procedure, §3.1, step by step.
//!
//! §3.1 builds eq. (3) "in a step-wise iterative process":
//!
//! 1. **Exponential plus integral components (Fig. 19, eq. (2)).** The rise is modelled as
//!    `y(τ) ≈ U·(c·(1 − e^{−b₁τ}) + k₁·τ)`, whose Laplace transform times `s` is
//!    `G₂(s) = c·b₁/(s + b₁) + k₁/s = k(s + a₁)/(s(s + b₁))` with `k = c·b₁ + k₁`,
//!    `a₁ = k₁b₁/k`. Here `c` and `k₁` are linear, so for each `b₁` they come from linear least
//!    squares and `b₁` from a 1-D search (variable projection): a closed-form fit.
//! 2. **A pole for the initial curvature.** `G₂` rises with a non-zero slope at `τ = 0`; the
//!    record (Fig. 18a) starts with "slight initial curvature". A pole `p₂/(s + p₂)` (unit DC
//!    gain, so the ramp is kept) is first chosen by a 1-D search to match the early samples
//!    `τ ≤ 1/b₁` with `G₂` held; then, since the pole also delays the rest of the response, the
//!    three-pole model `k(s + a₁)/(s(s + b₁)(s + p₂))` is re-fitted to the whole record by
//!    least squares (the thesis's "iteratively matching"; the same solver as [`crate::fit_plant`]).
//! 3. **The last pole from the critical gain (Routh–Hurwitz).** "The last pole is found using the
//!    Routh-Hurwitz stability criterion and the fact that the closed loop response becomes
//!    unstable when the feedforward gain K rises above 500": `p₃` is bisected until the Routh
//!    table of `den + K·num` is marginal at the given `K`. "After scaling": for every candidate
//!    `p₃` the gain is re-fitted to the record by least squares, so the model both fits the data's
//!    level and has the stated critical gain.
//!
//! Step 3 scans `p₃` down from 10⁴ times the curvature pole and takes the fastest `p₃` at which
//! the loop at `K` turns unstable: the critical gain grows with `p₃` while `p₃` is fast, but with
//! the gain re-fitted, very slow candidates can raise it again. Without a critical gain, step 3
//! picks `p₃` by least squares over the record instead, which is how [`crate::fit_plant`] starts
//! its refinement when none is given.
//!
//! The procedure is crude by construction — each pole answers one feature of the record — and its
//! result is a starting point that the least-squares fit of §5.1 refines. Run on eq. (3)'s own
//! noise-free step response with eq. (3)'s true critical gain (≈ 1192, not the printed 500; see
//! `piezogrip reproduce`), it returns the zero within 1 % and the poles within 50 %
//! (`17.97, 27.0, 117.2` for `15, 50, 100`: the split between the curvature pole and the last
//! pole is what a single critical gain cannot pin down), with the critical gain exact; the
//! refinement from there recovers eq. (3) to 1e-6.

use crate::error::{Error, Result};
use crate::model::{PlantModel, poles_separated, stable_at};
use crate::plant::lsq;
use crate::search::{linear_lsq, minimize_log};
use crate::stack::Stack;
use serde::{Deserialize, Serialize};

/// The intermediate results of the §3.1 procedure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ThesisSteps {
    /// Step 1: amplitude `c` of the exponential component (V per V of step).
    pub exponential_amplitude: f64,
    /// Step 1: its rate `b₁` (1/s).
    pub exponential_rate: f64,
    /// Step 1: slope `k₁` of the integral component (V/s per V of step).
    pub ramp_slope: f64,
    /// Step 1: eq. (2), `G₂(s) = k(s + a₁)/(s(s + b₁))`.
    pub preliminary: PlantModel,
    /// Step 2: `G₂` with the curvature pole, re-fitted: `k(s + a₁)/(s(s + b₁)(s + p₂))`.
    pub curvature_model: PlantModel,
    /// Step 2: the pole matching the initial curvature (rad/s), the faster of the two.
    pub curvature_pole: f64,
    /// Step 3: the last pole (rad/s).
    pub last_pole: f64,
    /// Step 3: the critical gain it was placed for, when one was given.
    pub critical_gain: Option<f64>,
    /// Step 3: the gain scale fitted to the record ("after scaling").
    pub scale: f64,
    /// The resulting model, of eq. (3)'s form.
    pub model: PlantModel,
    /// The offsets `y₀ᵣ` fitted with it (V), one per record.
    pub offsets: Vec<f64>,
}

/// Least squares of `y − U·scale·s(τ) − y₀ᵣ`, scale and offsets linear. Returns
/// `(scale, offsets, SSR)`.
fn fit_scale(stack: &Stack, s: &[f64]) -> Option<(f64, Vec<f64>, f64)> {
    let m = stack.len();
    let mut cols: Vec<f64> = stack.u.iter().zip(s).map(|(u, v)| u * v).collect();
    offset_columns(stack, &mut cols);
    let (th, ssr) = linear_lsq(&cols, m, &stack.y)?;
    Some((th[0], th[1..].to_vec(), ssr))
}

/// Appends one indicator column per record (its offset).
fn offset_columns(stack: &Stack, cols: &mut Vec<f64>) {
    for r in 0..stack.nrec {
        cols.extend(stack.rec.iter().map(|&q| if q == r { 1.0 } else { 0.0 }));
    }
}

/// Makes `p` differ from every pole in `others` by at least 1e-6 relative.
fn separate(mut p: f64, others: &[f64]) -> f64 {
    while others.iter().any(|&q| (p - q).abs() <= 1e-6 * p.max(q)) {
        p *= 1.0 + 3e-6;
    }
    p
}

fn fail(step: &'static str, reason: impl Into<String>) -> Error {
    Error::ThesisMethod {
        step,
        reason: reason.into(),
    }
}

const STEP1: &str = "eq. (2) exponential + integral fit";
const STEP2: &str = "curvature pole";
const STEP3: &str = "last pole from the critical gain";

/// Runs the procedure on the stacked samples (pre-trigger samples pin the offsets).
pub(crate) fn procedure(stack: &Stack, critical_gain: Option<f64>) -> Result<ThesisSteps> {
    let m = stack.len();
    let t_max = stack.tau_max();
    let post = stack.tau.iter().filter(|&&t| t >= 0.0).count();
    if post < 12 || t_max <= 0.0 {
        return Err(fail(
            STEP1,
            format!("{post} samples after the step are too few"),
        ));
    }
    // Step 1: c (1 − e^{−bτ}) + k₁ τ, variable projection in b.
    let step1 = |b: f64| -> Option<(Vec<f64>, f64)> {
        let mut cols: Vec<f64> = Vec::with_capacity(m * (2 + stack.nrec));
        cols.extend(stack.tau.iter().zip(&stack.u).map(|(&t, &u)| {
            if t >= 0.0 {
                u * (1.0 - (-b * t).exp())
            } else {
                0.0
            }
        }));
        cols.extend(
            stack
                .tau
                .iter()
                .zip(&stack.u)
                .map(|(&t, &u)| if t >= 0.0 { u * t } else { 0.0 }),
        );
        offset_columns(stack, &mut cols);
        linear_lsq(&cols, m, &stack.y)
    };
    let (b1, _) = minimize_log(
        |b| step1(b).map_or(f64::INFINITY, |r| r.1),
        // The exponential component must decay within the record to be told from the ramp.
        3.0 / t_max,
        3000.0 / t_max,
        61,
    );
    let (th, _) = step1(b1).ok_or_else(|| fail(STEP1, "the linear least-squares solve failed"))?;
    let (c, k1) = (th[0], th[1]);
    let offsets1 = th[2..].to_vec();
    if !(k1.is_finite() && k1 != 0.0) {
        return Err(fail(
            STEP1,
            format!(
                "the integral component's slope is {k1}: the record shows no ramp (is it saturated throughout?)"
            ),
        ));
    }
    let k = c * b1 + k1;
    let a1 = k1 * b1 / k;
    if !(a1.is_finite() && a1 > 0.0) {
        return Err(fail(
            STEP1,
            format!(
                "the components c = {c:.4e}, k₁ = {k1:.4e}, b₁ = {b1:.4e} give a₁ = k₁b₁/(c·b₁ + k₁) = {a1:.4e}, so eq. (2) has no zero in the left half-plane (§3.1 expects the fast rise of Fig. 19 above the ramp)"
            ),
        ));
    }
    let preliminary = PlantModel::new(k, vec![a1], vec![b1])?;

    // Step 2: a first guess on the early samples, G₂·p/(s+p) with G₂ held, then the whole
    // three-pole model re-fitted by least squares (the thesis's "iteratively matching").
    let early: Vec<usize> = {
        let w: Vec<usize> = (0..m)
            .filter(|&i| stack.tau[i] >= 0.0 && stack.tau[i] <= 1.0 / b1)
            .collect();
        if w.len() >= 20 {
            w
        } else {
            (0..m).filter(|&i| stack.tau[i] >= 0.0).take(20).collect()
        }
    };
    let with_pole = |q: f64| PlantModel {
        k: k * q,
        a: vec![a1],
        b: vec![b1, separate(q, &[b1])],
    };
    let early_ssr = |q: f64| -> f64 {
        let Ok(s) = with_pole(q).step(&stack.tau) else {
            return f64::INFINITY;
        };
        early
            .iter()
            .map(|&i| {
                let r = stack.y[i] - offsets1[stack.rec[i]] - stack.u[i] * s[i];
                r * r
            })
            .sum()
    };
    let guess = minimize_log(early_ssr, 1.01 * b1, 1000.0 * b1, 41).0;
    let g3 = lsq(stack, &with_pole(guess), &offsets1, 60, None)
        .map_err(|e| fail(STEP2, format!("the three-pole refit failed: {e}")))?;
    let g3m = g3.model;
    let (slow, curvature_pole) = (g3m.b[0], g3m.b[g3m.b.len() - 1]);

    // Step 3: the last pole, with the gain re-fitted ("after scaling").
    let fitted = |q: f64| -> Option<(PlantModel, f64, Vec<f64>, f64)> {
        let q = separate(q, &g3m.b);
        let mut b = g3m.b.clone();
        b.push(q);
        b.sort_by(f64::total_cmp);
        if !poles_separated(&b, t_max) {
            return None;
        }
        let model = PlantModel {
            k: g3m.k * q,
            a: g3m.a.clone(),
            b,
        };
        let s = model.step(&stack.tau).ok()?;
        let (sc, offs, ssr) = fit_scale(stack, &s)?;
        let model = PlantModel {
            k: model.k * sc,
            ..model
        };
        Some((model, sc, offs, ssr))
    };
    let (lo, hi) = (slow, 1e4 * curvature_pole);
    let last_pole = match critical_gain {
        None => minimize_log(|q| fitted(q).map_or(f64::INFINITY, |f| f.3), lo, hi, 41).0,
        Some(kc) => {
            let stable = |q: f64| -> Result<bool> {
                let (model, ..) = fitted(q).ok_or_else(|| {
                    fail(
                        STEP3,
                        format!("the model with p₃ = {q:.4e} could not be evaluated"),
                    )
                })?;
                Ok(stable_at(&model.transfer_function()?, kc))
            };
            let range = |q: f64| -> String {
                fitted(q)
                    .and_then(|f| f.0.critical_gain().ok().flatten())
                    .map_or("∞".into(), |g| format!("{g:.4e}"))
            };
            // Kc grows with p₃ while p₃ is fast; with the gain re-fitted, slow candidates can
            // raise it again, so scan down from the fast end and take the fastest p₃ at which
            // the loop at K turns unstable.
            if !stable(hi)? {
                return Err(fail(
                    STEP3,
                    format!(
                        "K = {kc} is above every critical gain reachable (at most {} with p₃ = {hi:.3e} rad/s)",
                        range(hi)
                    ),
                ));
            }
            let n = 60;
            let at = |i: usize| (hi.ln() + (lo.ln() - hi.ln()) * i as f64 / n as f64).exp();
            let mut bracket = None;
            for i in 1..=n {
                if !stable(at(i))? {
                    bracket = Some((at(i), at(i - 1)));
                    break;
                }
            }
            let Some((l, h)) = bracket else {
                return Err(fail(
                    STEP3,
                    format!(
                        "K = {kc} is below every critical gain reachable with p₃ ≥ {lo:.3e} rad/s (there {})",
                        range(lo)
                    ),
                ));
            };
            // The shared bounded bisection, on ln p₃ (stable side at h).
            use piezogrip_lti::search::{Scale, Steps, bisect};
            bisect(h, l, Scale::Log, Steps::to_tolerance(1e-12, 200), &stable)?.mid(Scale::Log)
        }
    };
    let last_pole = separate(last_pole, &g3m.b);
    let (model, scale, offsets, _) =
        fitted(last_pole).ok_or_else(|| fail(STEP3, "the final model could not be evaluated"))?;
    Ok(ThesisSteps {
        exponential_amplitude: c,
        exponential_rate: b1,
        ramp_slope: k1,
        preliminary,
        curvature_model: g3m,
        curvature_pole,
        last_pole,
        critical_gain,
        scale,
        model,
        offsets,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prep::StepRecord;

    #[test]
    fn step1_recovers_eq2_from_its_own_step_response() {
        // G₂ = 0.2 (s + 5)/(s (s + 12)) = c·b₁/(s + b₁) + k₁/s with k₁ = k·a₁/b₁ and
        // c = (k − k₁)/b₁: its step response is exactly Fig. 19's two components.
        let (k, a1, b1) = (0.2, 5.0, 12.0);
        let g2 = PlantModel::new(k, vec![a1], vec![b1]).unwrap();
        let time: Vec<f64> = (0..4000).map(|i| i as f64 * 5e-4).collect();
        let y = g2.step(&time).unwrap();
        let rec = StepRecord::new(time, y, 1.0, 0.0).unwrap();
        let stack = Stack::new(std::slice::from_ref(&rec), &[rec.len()], false, None);
        let t = procedure(&stack, None).unwrap();
        let k1 = k * a1 / b1;
        let c = (k - k1) / b1;
        assert!((t.exponential_rate / b1 - 1.0).abs() < 1e-5, "{t:?}");
        assert!((t.ramp_slope / k1 - 1.0).abs() < 1e-5);
        assert!((t.exponential_amplitude / c - 1.0).abs() < 1e-5);
        assert!((t.preliminary.a[0] / a1 - 1.0).abs() < 1e-5);
        assert!((t.preliminary.k / k - 1.0).abs() < 1e-5);
    }
}
