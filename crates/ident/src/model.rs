//! The plant model of eq. (1) and its exact step response and sensitivity functions.
//!
//! §3.1 fixes the form of the open-loop model from two closed-loop facts — the loop tracks steps
//! without error (type 1) and a proportional loop goes unstable at a finite gain (relative degree
//! at least 3):
//!
//! ```text
//!            k (s + a₁)(s + a₂)…(s + a_n)
//!   G(s) = ─────────────────────────────────        (1)
//!             s (s + b₁)(s + b₂)…(s + b_m)
//! ```
//!
//! with real `aᵢ, bⱼ > 0` (eq. (3) is `k = 830`, `a = [5.2]`, `b = [15, 50, 100]`). Printed
//! eq. (1) runs the poles to `b_{n+3}`, which with the integrator would be relative degree 4;
//! eq. (3) and the text ("three orders higher") have relative degree 3, i.e. `m = n + 2`, and that
//! is the default here. Any `m ≥ n` is accepted.
//!
//! **Step response.** With distinct `bⱼ`, `G(s)/s = k N(s)/(s² D(s))` has the partial fractions
//! `P₁/s² + P₀/s + Σ Eⱼ/(s + bⱼ)`, so `y(τ) = P₀ + P₁ τ + Σ Eⱼ e^{−bⱼ τ}` exactly.
//!
//! **Sensitivity functions (§5.1).** The thesis proposes improving the model "using a sensitivity
//! analysis": the derivative of the step response with respect to each parameter, plotted in
//! time, tells how to move the parameters to reduce the misfit. For eq. (1)
//!
//! ```text
//!   ∂G/∂k = G/k,    ∂G/∂aᵢ = G/(s + aᵢ),    ∂G/∂bⱼ = −G/(s + bⱼ),
//! ```
//!
//! so the sensitivity of the step response to `aᵢ` is the step response of `G/(s + aᵢ)` (the same
//! poles) and to `bⱼ` that of `−G/(s + bⱼ)` (a double pole at `−bⱼ`, giving terms
//! `(E⁰ⱼ + E¹ⱼ τ) e^{−bⱼ τ}`). All of them are expanded here in closed form — residues of the
//! double poles by first-order Taylor jets, so no finite differences and no state-space
//! fallback — over one shared basis `{1, τ, e^{−bⱼ τ}, τ e^{−bⱼ τ}}`: an evaluation costs one
//! exponential per pole per sample, and the Jacobian columns for the least-squares fit are
//! multiply-adds on those. They are the Jacobian of [`crate::fit_plant`] (in log-parameters).

use crate::error::{Error, Result};
use piezogrip_lti::{C64, Poly, TransferFunction, stability_range};
use serde::{Deserialize, Serialize};

/// The model of eq. (1): `G(s) = k Π(s + aᵢ) / (s Π(s + bⱼ))`, force signal (V) per drive
/// voltage (V).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantModel {
    /// Gain `k` (V/V·s^(m−n)), the leading numerator coefficient.
    pub k: f64,
    /// Zero locations `aᵢ > 0` (rad/s): zeros at `s = −aᵢ`.
    pub a: Vec<f64>,
    /// Pole locations `bⱼ > 0` (rad/s): poles at `s = −bⱼ`, besides the integrator.
    pub b: Vec<f64>,
}

impl PlantModel {
    /// Checks that `k ≠ 0` and every `aᵢ`, `bⱼ` is finite and positive.
    pub fn new(k: f64, a: Vec<f64>, b: Vec<f64>) -> Result<Self> {
        let bad = |name: &'static str, v: f64| Error::InvalidOption {
            name,
            value: v.to_string(),
            expected: "a finite, positive number",
        };
        if !(k.is_finite() && k != 0.0) {
            return Err(Error::InvalidOption {
                name: "k",
                value: k.to_string(),
                expected: "a finite, non-zero gain",
            });
        }
        if let Some(&x) = a.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
            return Err(bad("zero location a", x));
        }
        if let Some(&x) = b.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
            return Err(bad("pole location b", x));
        }
        Ok(Self { k, a, b })
    }

    /// Eq. (3): `830 (s + 5.2) / (s (s + 100)(s + 50)(s + 15))`.
    pub fn thesis() -> Self {
        Self {
            k: 830.0,
            a: vec![5.2],
            b: vec![15.0, 50.0, 100.0],
        }
    }

    /// From a transfer function of the form of eq. (1): one pole at the origin, the other poles
    /// and the zeros real and negative.
    pub fn from_transfer_function(tf: &TransferFunction) -> Result<Self> {
        let poles = tf.poles()?;
        let zeros = tf.zeros()?;
        let bad = |reason: &'static str| Error::Structure {
            zeros: zeros.len(),
            poles: poles.len(),
            reason,
        };
        let scale = poles
            .iter()
            .chain(&zeros)
            .fold(1.0_f64, |m, p| m.max(p.norm()));
        let real = |p: &C64| p.im.abs() <= 1e-9 * scale;
        let integrators = poles.iter().filter(|p| p.norm() <= 1e-12 * scale).count();
        if integrators != 1 {
            return Err(bad("eq. (1) needs exactly one pole at the origin"));
        }
        let mut b = Vec::new();
        for p in poles.iter().filter(|p| p.norm() > 1e-12 * scale) {
            if !real(p) || p.re >= 0.0 {
                return Err(bad(
                    "eq. (1) needs real, negative poles besides the integrator",
                ));
            }
            b.push(-p.re);
        }
        let mut a = Vec::new();
        for z in &zeros {
            if !real(z) || z.re >= 0.0 {
                return Err(bad("eq. (1) needs real, negative zeros"));
            }
            a.push(-z.re);
        }
        a.sort_by(f64::total_cmp);
        b.sort_by(f64::total_cmp);
        Self::new(tf.num().leading() / tf.den().leading(), a, b)
    }

    /// The transfer function `k Π(s + aᵢ) / (s Π(s + bⱼ))`.
    pub fn transfer_function(&self) -> Result<TransferFunction> {
        let zeros: Vec<C64> = self.a.iter().map(|&a| C64::new(-a, 0.0)).collect();
        let mut poles = vec![C64::new(0.0, 0.0)];
        poles.extend(self.b.iter().map(|&b| C64::new(-b, 0.0)));
        Ok(TransferFunction::from_zpk(&zeros, &poles, self.k)?)
    }

    /// The velocity constant `k Πaᵢ / Πbⱼ` (V/s per V): the slope of the step response's ramp.
    pub fn velocity_constant(&self) -> f64 {
        self.k * self.a.iter().product::<f64>() / self.b.iter().product::<f64>()
    }

    /// The unit-step response at each `τ` (s after the step; 0 for `τ < 0`), exact. Errors if two
    /// poles nearly coincide (relative separation below 1e-7), where the closed form would lose
    /// its digits.
    pub fn step(&self, tau: &[f64]) -> Result<Vec<f64>> {
        if !poles_separated(&self.b, tau.iter().fold(0.0_f64, |m, &t| m.max(t))) {
            return Err(Error::InvalidOption {
                name: "pole locations b",
                value: format!("{:?}", self.b),
                expected: "distinct poles (relative separation ≥ 1e-7)",
            });
        }
        let e = Expansion::step(self.k, &self.a, &self.b);
        let exps = exponentials(&self.b, tau);
        let mut out = vec![0.0; tau.len()];
        e.accumulate(tau, &exps, 1.0, &mut out);
        Ok(out)
    }

    /// The critical gain of the proportional loop `K·G` in unity feedback (the feedforward gain
    /// at which §3.1's loop goes unstable), by Routh–Hurwitz; `None` when no gain up to 1e15
    /// destabilises it.
    pub fn critical_gain(&self) -> Result<Option<f64>> {
        critical_gain(&self.transfer_function()?)
    }
}

/// The critical gain of `K·G` in unity feedback by Routh–Hurwitz (`lti::stability_range` of
/// `den + K·num`), searched over 1e-12 … 1e15.
pub fn critical_gain(tf: &TransferFunction) -> Result<Option<f64>> {
    Ok(stability_range(tf.den(), tf.num(), 1e-12, 1e15)?.and_then(|r| r.upper))
}

/// The critical gain of the unit-gain model (`k = 1`) of eq. (1) in closed form, and the
/// gradient of its logarithm with respect to `(ln a₁ … ln a_n, ln b₁ … ln b_m)`.
///
/// With real zeros and poles the loop `K·G` has imaginary-axis poles at `±jω` exactly where
/// `∠G(jω) = −180°`, i.e. `f(ω) = Σ atan(ω/bⱼ) − Σ atan(ω/aᵢ) − π/2 = 0`, and there
/// `K = 1/|G(jω)|`. The smallest such `K` over every phase crossover is where instability begins
/// (the loop is stable for small `K`), which is what Routh–Hurwitz ([`critical_gain`]) finds;
/// the tests check one against the other. The gradient follows by implicit differentiation of
/// `f(ω*) = 0`. `None` when the phase never reaches −180° (relative degree below 3).
pub(crate) fn critical_gain_unit(a: &[f64], b: &[f64]) -> Option<(f64, Vec<f64>)> {
    use std::f64::consts::FRAC_PI_2;
    let f = |w: f64| {
        b.iter().map(|&x| (w / x).atan()).sum::<f64>()
            - a.iter().map(|&x| (w / x).atan()).sum::<f64>()
            - FRAC_PI_2
    };
    let df = |w: f64| {
        b.iter().map(|&x| x / (w * w + x * x)).sum::<f64>()
            - a.iter().map(|&x| x / (w * w + x * x)).sum::<f64>()
    };
    // ln Kc(ω) = ln ω + Σ ½ ln(ω² + b²) − Σ ½ ln(ω² + a²)
    let ln_k = |w: f64| {
        w.ln() + b.iter().map(|&x| 0.5 * (w * w + x * x).ln()).sum::<f64>()
            - a.iter().map(|&x| 0.5 * (w * w + x * x).ln()).sum::<f64>()
    };
    let (lo, hi) = a
        .iter()
        .chain(b)
        .fold((f64::INFINITY, 0.0_f64), |(l, h), &x| (l.min(x), h.max(x)));
    if !(lo > 0.0 && hi.is_finite()) {
        return None;
    }
    let (l0, l1) = ((1e-3 * lo).ln(), (1e3 * hi).ln());
    let steps = (((l1 - l0) / std::f64::consts::LN_10) * 24.0).ceil() as usize;
    let at = |i: usize| (l0 + (l1 - l0) * i as f64 / steps as f64).exp();
    let mut best: Option<(f64, f64)> = None;
    let mut prev = (at(0), f(at(0)));
    for i in 1..=steps {
        let w = at(i);
        let v = f(w);
        if v == 0.0 || (v > 0.0) != (prev.1 > 0.0) {
            // Bisection on ln ω, then the value there.
            // (The shared bounded bisection; `w` is on the side where the sign test holds.)
            use piezogrip_lti::search::{Scale, Steps, bisect};
            let up = v > prev.1;
            let Ok(br) = bisect(w, prev.0, Scale::Log, Steps::fixed(100), |x| {
                Ok::<_, piezogrip_lti::Error>((f(x) > 0.0) == up)
            }) else {
                prev = (w, v);
                continue;
            };
            let wc = br.mid(Scale::Log);
            let lk = ln_k(wc);
            if best.is_none_or(|b| lk < b.1) {
                best = Some((wc, lk));
            }
        }
        prev = (w, v);
    }
    let (w, lk) = best?;
    let dfdw = df(w);
    let dkdw = 1.0 / w + b.iter().map(|&x| w / (w * w + x * x)).sum::<f64>()
        - a.iter().map(|&x| w / (w * w + x * x)).sum::<f64>();
    let mut grad = Vec::with_capacity(a.len() + b.len());
    for &x in a {
        let dk = -x * x / (w * w + x * x);
        let dfx = w * x / (w * w + x * x);
        grad.push(dk - dkdw * dfx / dfdw);
    }
    for &x in b {
        let dk = x * x / (w * w + x * x);
        let dfx = -w * x / (w * w + x * x);
        grad.push(dk - dkdw * dfx / dfdw);
    }
    (lk.is_finite() && grad.iter().all(|g| g.is_finite())).then(|| (lk.exp(), grad))
}

/// Whether the loop `den + K·num` is stable at the gain `gain` (one Routh table).
pub(crate) fn stable_at(tf: &TransferFunction, gain: f64) -> bool {
    let p: Poly = tf.den() + &tf.num().scale(gain);
    piezogrip_lti::routh(&p)
        .map(|t| t.is_stable())
        .unwrap_or(false)
}

/// Whether the poles are distinct enough for the closed form, and none so slow it cannot be told
/// from a second integrator over the record (`b·τ_max ≥ 1e-4`).
pub(crate) fn poles_separated(b: &[f64], tau_max: f64) -> bool {
    for (i, &x) in b.iter().enumerate() {
        if !(x.is_finite() && x > 0.0) || x * tau_max.max(f64::MIN_POSITIVE) < 1e-4 {
            return false;
        }
        for &y in &b[i + 1..] {
            if (x - y).abs() <= 1e-7 * x.max(y) {
                return false;
            }
        }
    }
    true
}

/// `e^{−bⱼ τ_k}` for every pole and sample (pole-major), 0 for `τ < 0`.
pub(crate) fn exponentials(b: &[f64], tau: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(b.len() * tau.len());
    for &bj in b {
        out.extend(
            tau.iter()
                .map(|&t| if t >= 0.0 { (-bj * t).exp() } else { 0.0 }),
        );
    }
    out
}

/// A first-order Taylor jet `c0 + c1 ε`.
#[derive(Clone, Copy)]
struct Jet(f64, f64);

impl Jet {
    fn mul(self, o: Jet) -> Jet {
        Jet(self.0 * o.0, self.0 * o.1 + self.1 * o.0)
    }
    fn div(self, o: Jet) -> Jet {
        Jet(self.0 / o.0, (self.1 * o.0 - self.0 * o.1) / (o.0 * o.0))
    }
}

/// A time function `P₀ + P₁ τ + Σⱼ (E⁰ⱼ + E¹ⱼ τ) e^{−bⱼ τ}` for `τ ≥ 0` (0 before).
#[derive(Debug, Clone)]
pub(crate) struct Expansion {
    p0: f64,
    p1: f64,
    e0: Vec<f64>,
    e1: Vec<f64>,
}

impl Expansion {
    /// The unit-step response of eq. (1).
    pub(crate) fn step(k: f64, a: &[f64], b: &[f64]) -> Self {
        Self::build(k, a, None, b, None)
    }

    /// The step response of `G/(s + aᵢ) = ∂G/∂aᵢ`.
    pub(crate) fn d_zero(k: f64, a: &[f64], b: &[f64], i: usize) -> Self {
        Self::build(k, a, Some(i), b, None)
    }

    /// The step response of `G/(s + bⱼ) = −∂G/∂bⱼ`.
    pub(crate) fn d_pole(k: f64, a: &[f64], b: &[f64], j: usize) -> Self {
        Self::build(k, a, None, b, Some(j))
    }

    /// Partial fractions of `k Π_{i≠skip}(s + aᵢ) / (s² Πⱼ (s + bⱼ)^{1 + [j = double]})`.
    fn build(k: f64, a: &[f64], skip: Option<usize>, b: &[f64], double: Option<usize>) -> Self {
        // Poles as (rate, multiplicity): the double pole at the origin first.
        let mult = |j: usize| if Some(j) == double { 2 } else { 1 };
        // φ(s) = (s + r)^m F(s) expanded at s = −r.
        let phi = |r: f64, own: Option<usize>| -> Jet {
            let mut num = Jet(k, 0.0);
            for (i, &ai) in a.iter().enumerate() {
                if Some(i) != skip {
                    num = num.mul(Jet(ai - r, 1.0));
                }
            }
            let mut den = Jet(1.0, 0.0);
            if own.is_some() {
                // the origin's (s − 0)² = (−r + ε)²
                den = den.mul(Jet(-r, 1.0)).mul(Jet(-r, 1.0));
            }
            for (j, &bj) in b.iter().enumerate() {
                if Some(j) != own {
                    for _ in 0..mult(j) {
                        den = den.mul(Jet(bj - r, 1.0));
                    }
                }
            }
            num.div(den)
        };
        let at_origin = phi(0.0, None);
        let mut e0 = vec![0.0; b.len()];
        let mut e1 = vec![0.0; b.len()];
        for (j, &bj) in b.iter().enumerate() {
            let f = phi(bj, Some(j));
            if mult(j) == 2 {
                e1[j] = f.0;
                e0[j] = f.1;
            } else {
                e0[j] = f.0;
            }
        }
        Self {
            p1: at_origin.0,
            p0: at_origin.1,
            e0,
            e1,
        }
    }

    /// `out[k] += scale · f(τ_k)`, with `exps` from [`exponentials`] for the same poles.
    pub(crate) fn accumulate(&self, tau: &[f64], exps: &[f64], scale: f64, out: &mut [f64]) {
        let n = tau.len();
        for (o, &t) in out.iter_mut().zip(tau) {
            if t >= 0.0 {
                *o += scale * (self.p0 + self.p1 * t);
            }
        }
        for (j, (&c0, &c1)) in self.e0.iter().zip(&self.e1).enumerate() {
            let ex = &exps[j * n..(j + 1) * n];
            if c1 == 0.0 {
                let c = scale * c0;
                for (o, &e) in out.iter_mut().zip(ex) {
                    *o += c * e;
                }
            } else {
                let (c0, c1) = (scale * c0, scale * c1);
                for ((o, &e), &t) in out.iter_mut().zip(ex).zip(tau) {
                    *o += (c0 + c1 * t) * e;
                }
            }
        }
    }

    /// The value at one `τ`.
    #[cfg(test)]
    pub(crate) fn value(&self, b: &[f64], t: f64) -> f64 {
        if t < 0.0 {
            return 0.0;
        }
        let mut y = self.p0 + self.p1 * t;
        for (j, &bj) in b.iter().enumerate() {
            y += (self.e0[j] + self.e1[j] * t) * (-bj * t).exp();
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use piezogrip_lti::StepModel;

    fn tf(m: &PlantModel) -> TransferFunction {
        m.transfer_function().unwrap()
    }

    #[test]
    fn step_matches_lti() {
        let m = PlantModel::thesis();
        let reference = StepModel::new(&tf(&m)).unwrap();
        let tau: Vec<f64> = (0..400).map(|k| k as f64 * 5e-3).collect();
        let y = m.step(&tau).unwrap();
        for (t, v) in tau.iter().zip(&y) {
            let r = reference.value(*t);
            assert!(
                (v - r).abs() <= 1e-12 * (1.0 + r.abs()),
                "t={t}: {v} vs {r}"
            );
        }
        assert!((m.velocity_constant() - 830.0 * 5.2 / 75000.0).abs() < 1e-15);
    }

    #[test]
    fn sensitivities_match_lti_step_responses() {
        // ∂G/∂a = G/(s+a) and −∂G/∂b = G/(s+b), each against lti's StepModel (whose repeated
        // pole takes its state-space path: an independent computation).
        let m = PlantModel::thesis();
        let g = tf(&m);
        let one = |c: f64| TransferFunction::from_descending(&[1.0], &[1.0, c]).unwrap();
        let cases = [
            (Expansion::d_zero(m.k, &m.a, &m.b, 0), &g * &one(5.2)),
            (Expansion::d_pole(m.k, &m.a, &m.b, 0), &g * &one(15.0)),
            (Expansion::d_pole(m.k, &m.a, &m.b, 2), &g * &one(100.0)),
        ];
        for (e, t) in cases {
            let r = StepModel::new(&t).unwrap();
            for k in 0..200 {
                let t = k as f64 * 1e-2;
                let (v, w) = (e.value(&m.b, t), r.value(t));
                assert!((v - w).abs() <= 1e-9 * (1.0 + w.abs()), "t={t}: {v} vs {w}");
            }
        }
    }

    #[test]
    fn sensitivities_match_finite_differences() {
        let m = PlantModel::thesis();
        let tau: Vec<f64> = (0..100).map(|k| k as f64 * 2e-2).collect();
        let y = |m: &PlantModel| m.step(&tau).unwrap();
        for j in 0..3 {
            let h = 1e-6 * m.b[j];
            let mut up = m.clone();
            up.b[j] += h;
            let mut dn = m.clone();
            dn.b[j] -= h;
            let (yu, yd) = (y(&up), y(&dn));
            let e = Expansion::d_pole(m.k, &m.a, &m.b, j);
            for (k, &t) in tau.iter().enumerate() {
                let fd = (yu[k] - yd[k]) / (2.0 * h);
                let exact = -e.value(&m.b, t);
                assert!(
                    (fd - exact).abs() <= 1e-6 * (1e-3 + exact.abs()),
                    "b{j} t={t}"
                );
            }
        }
    }

    #[test]
    fn critical_gain_of_eq3_is_not_500() {
        // The printed model's own critical gain (§3.1 says 500 placed its last pole).
        let kc = PlantModel::thesis().critical_gain().unwrap().unwrap();
        assert!((kc - 1192.0).abs() < 1.0, "{kc}");
        // and Routh agrees with the closed-form crossing of the s⁴ + 165 s³ + 7250 s² +
        // (75000 + 830 K) s + 4316 K polynomial at K = Kc: marginally stable there.
        let g = tf(&PlantModel::thesis());
        assert!(stable_at(&g, kc * 0.999) && !stable_at(&g, kc * 1.001));
    }

    #[test]
    fn closed_form_critical_gain_matches_routh() {
        let cases = [
            PlantModel::thesis(),
            PlantModel::new(2.0, vec![], vec![1.0, 3.0]).unwrap(),
            PlantModel::new(50.0, vec![0.7, 40.0], vec![2.0, 5.0, 9.0, 300.0]).unwrap(),
            PlantModel::new(1e4, vec![3.0], vec![1.0, 20.0, 21.0]).unwrap(),
        ];
        for m in cases {
            let routh = m.critical_gain().unwrap().unwrap();
            let (unit, grad) = critical_gain_unit(&m.a, &m.b).unwrap();
            let closed = unit / m.k;
            assert!(
                (closed / routh - 1.0).abs() < 1e-9,
                "{m:?}: {closed} vs {routh}"
            );
            // gradient against central differences of the Routh value
            let n = m.a.len();
            for (i, g) in grad.iter().enumerate() {
                let h = 1e-5;
                let bump = |sgn: f64| {
                    let mut q = m.clone();
                    if i < n {
                        q.a[i] *= (sgn * h).exp();
                    } else {
                        q.b[i - n] *= (sgn * h).exp();
                    }
                    (q.critical_gain().unwrap().unwrap() * q.k).ln()
                };
                let fd = (bump(1.0) - bump(-1.0)) / (2.0 * h);
                assert!(
                    (fd - g).abs() < 1e-6 * (1.0 + g.abs()),
                    "{m:?} #{i}: {fd} vs {g}"
                );
            }
        }
        // relative degree 2: never unstable
        assert!(critical_gain_unit(&[1.0], &[2.0, 3.0]).is_none());
    }

    #[test]
    fn from_transfer_function_round_trip() {
        let m = PlantModel::from_transfer_function(&tf(&PlantModel::thesis())).unwrap();
        assert!((m.k - 830.0).abs() < 1e-9);
        assert!((m.a[0] - 5.2).abs() < 1e-9);
        for (x, y) in m.b.iter().zip([15.0, 50.0, 100.0]) {
            assert!((x - y).abs() < 1e-9);
        }
        let r = TransferFunction::from_descending(&[1.0], &[1.0, 2.0, 1.0]).unwrap();
        assert!(PlantModel::from_transfer_function(&r).is_err());
    }
}
