//! The linear sweep's fast path: the metrics a sweep returns (rise time, settling time,
//! overshoot, IAE), computed the way [`crate::evaluate`] computes them, at less cost per point.
//!
//! What it shares and skips, point by point along a row of constant K:
//! - the characteristic polynomial is affine in ℓ at fixed K (`d_G d_R + K n_G d_R + ℓ·c·n_G n_R`
//!   with `c = K` for Figure 1 and `c = 1` for Figure 23; numerator `K n_G d_R`): its products
//!   are formed once per sweep and each point is a handful of multiply-adds;
//! - its roots are found by Aberth–Ehrlich iteration started from the previous point's roots
//!   (a few iterations to full precision), instead of a balanced companion matrix's Schur
//!   decomposition; the first point of a run, or one whose iteration does not converge, takes
//!   [`Poly::roots`];
//! - the modal residues, the time grid ([`piezogrip_lti::default_grid`]'s rule) and the samples
//!   are computed as [`StepModel`](piezogrip_lti::StepModel) does, into a buffer reused along
//!   the row (no allocation per point);
//! - one pass over the samples finds the rise crossings, the IAE and their finiteness, one the
//!   last sample outside the band, one the extremes; only the crossings and the one extremum
//!   the overshoot needs are refined on the closed form, by safeguarded Newton steps (value and
//!   derivative share the exponentials), not the bracketing iteration of [`Sampled`](piezogrip_lti::Sampled).
//!
//! Anything outside the common case — ℓ = 0 (the sensor's denominator cancels), a pole at the
//! origin, repeated or nearly repeated poles, ill-conditioned residues, an unstable loop, a
//! response that does not settle on its grid, constraints that need more than the step metrics
//! — is handed to [`crate::evaluate`], so failures carry exactly the full evaluation's reasons.
//! The fast path agrees with [`crate::evaluate`] to rounding (see the tests: times within
//! 1e-9 s, overshoot within 1e-7 percentage points, IAE within 1e-9 relative).

use crate::eval::{Metrics, evaluate};
use crate::problem::{Constraint, Problem};
use piezogrip_lti::{C64, Poly, TimeGrid};
use piezogrip_thesis::LoopKind;
use rayon::prelude::*;

/// Points per unit of work (a run of one row whose roots are continued point to point).
const RUN: usize = 50;
/// Aberth iterations before falling back to the companion matrix.
const ABERTH_MAX_ITER: usize = 40;
/// Newton iterations in a refinement (each bracketed; bisection when a step leaves the bracket).
const REFINE_MAX_ITER: usize = 60;

// The rules of `piezogrip_lti`'s `default_grid` and modal decomposition (kept equal by the tests
// against the full evaluation).
const NEGLIGIBLE_MODE: f64 = 1e-9;
const POINTS_PER_PERIOD: f64 = 40.0;
const POINTS_PER_TIME_CONSTANT: f64 = 8.0;
const END_FRACTION: f64 = 2e-4;
const BLOCK: usize = 128;
/// A decaying mode whose term (and derivative terms, per second and per second squared) has
/// fallen below this fraction of the final value is left out of the rest of the sum: it is below
/// the rounding of every sum it would enter.
const TINY: f64 = 1e-18;
const ANCHOR: usize = 16;

/// Evaluates every `(K, ℓ)` of the grid on the problem's linear model, K-major, as
/// [`crate::sweep`] with [`crate::Linear`] does (same metrics, same failures) at less cost per
/// point (module docs). `progress` is called once per finished point.
pub fn sweep_linear(
    problem: &Problem,
    gains: &[f64],
    rate_gains: &[f64],
    progress: Option<&(dyn Fn() + Sync)>,
) -> Vec<Metrics> {
    let shared = Shared::new(problem);
    let runs: Vec<(f64, &[f64])> = gains
        .iter()
        .flat_map(|&k| rate_gains.chunks(RUN).map(move |c| (k, c)))
        .collect();
    let parts: Vec<Vec<Metrics>> = runs
        .par_iter()
        .map(|&(k, ls)| {
            let mut s = Scratch::default();
            ls.iter()
                .map(|&l| {
                    let m = match &shared {
                        Some(sh) => sh.point(k, l, &mut s),
                        None => None,
                    }
                    .unwrap_or_else(|| {
                        s.seeded = false;
                        evaluate(problem, k, l)
                    });
                    if let Some(p) = progress {
                        p();
                    }
                    m
                })
                .collect()
        })
        .collect();
    parts.into_iter().flatten().collect()
}

/// What every point of a sweep shares: the loop's polynomial products (ascending coefficients).
struct Shared {
    /// `d_G d_R`.
    dgdr: Vec<f64>,
    /// `n_G d_R`.
    ngdr: Vec<f64>,
    /// `n_G n_R`.
    ngnr: Vec<f64>,
    fig1: bool,
    lo: f64,
    hi: f64,
    band: f64,
    y0: f64,
}

/// Per-run buffers: the roots of the previous point (the next one's starting points) and the
/// samples.
#[derive(Default)]
struct Scratch {
    roots: Vec<C64>,
    seeded: bool,
    den: Vec<f64>,
    y: Vec<f64>,
    real: Vec<(f64, f64)>,
    pairs: Vec<(C64, C64)>,
    real_lim: Vec<f64>,
    pair_lim: Vec<f64>,
}

/// The closed-form response `y(t) = dc + Σ c e^{pt}` (pairs as `2 Re(c e^{pt})`).
struct Modes<'a> {
    dc: f64,
    real: &'a [(f64, f64)],
    pairs: &'a [(C64, C64)],
    /// Per mode: `Re(p)·t` below which the term is negligible ([`TINY`]).
    real_lim: &'a [f64],
    pair_lim: &'a [f64],
}

impl Modes<'_> {
    /// `(y, y', y'')` at `t ≥ 0`.
    fn eval(&self, t: f64) -> (f64, f64, f64) {
        let (mut y, mut d, mut d2) = (self.dc, 0.0, 0.0);
        for (&(p, c), &lim) in self.real.iter().zip(self.real_lim) {
            if p * t < lim {
                continue;
            }
            let e = c * (p * t).exp();
            y += e;
            d += p * e;
            d2 += p * p * e;
        }
        for (&(p, c), &lim) in self.pairs.iter().zip(self.pair_lim) {
            if p.re * t < lim {
                continue;
            }
            let e = 2.0 * c * (p * t).exp();
            let de = p * e;
            y += e.re;
            d += de.re;
            d2 += (p * de).re;
        }
        (y, d, d2)
    }
}

impl Shared {
    fn new(problem: &Problem) -> Option<Self> {
        if problem.step_info.validate().is_err()
            || problem.constraints.iter().any(|c| {
                matches!(
                    c,
                    Constraint::Monotonic
                        | Constraint::MaxEffort { .. }
                        | Constraint::MinGainMargin(_)
                        | Constraint::MinPhaseMargin(_)
                )
            })
            || problem.plant.ensure_proper().is_err()
            || problem.rate_sensor.ensure_proper().is_err()
        {
            return None;
        }
        let (ng, dg) = (problem.plant.num(), problem.plant.den());
        let (nr, dr) = (problem.rate_sensor.num(), problem.rate_sensor.den());
        Some(Self {
            dgdr: (dg * dr).coeffs().to_vec(),
            ngdr: (ng * dr).coeffs().to_vec(),
            ngnr: (ng * nr).coeffs().to_vec(),
            // Exhaustive: a new loop needs its own affine form here.
            fig1: match problem.kind {
                LoopKind::Fig1 => true,
                LoopKind::Fig23 => false,
            },
            lo: problem.step_info.rise_limits.0,
            hi: problem.step_info.rise_limits.1,
            band: problem.step_info.settling_band,
            y0: problem.step_info.initial,
        })
    }

    /// The metrics at `(k, l)`, or `None` when the point is not the common case.
    fn point(&self, k: f64, l: f64, s: &mut Scratch) -> Option<Metrics> {
        if !(k.is_finite() && l.is_finite()) || k == 0.0 || l == 0.0 {
            return None;
        }
        // Characteristic polynomial and numerator.
        let c = if self.fig1 { k * l } else { l };
        let len = self.dgdr.len().max(self.ngdr.len()).max(self.ngnr.len());
        s.den.clear();
        s.den.extend((0..len).map(|i| {
            let at = |v: &[f64]| v.get(i).copied().unwrap_or(0.0);
            at(&self.dgdr) + k * at(&self.ngdr) + c * at(&self.ngnr)
        }));
        while s.den.last() == Some(&0.0) {
            s.den.pop();
        }
        let den = &s.den;
        let n = den.len().checked_sub(1)?;
        if n < 1 || den[0] == 0.0 || den.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let num_at = |z: C64| -> C64 {
            self.ngdr
                .iter()
                .rev()
                .fold(C64::new(0.0, 0.0), |a, &v| a * z + C64::new(v, 0.0))
                * k
        };
        let num0 = k * self.ngdr.first().copied().unwrap_or(0.0);
        if self.ngdr.len() > den.len() {
            return None;
        }
        // Poles: continued from the previous point, or from the companion matrix.
        let converged = s.seeded && s.roots.len() == n && aberth(den, &mut s.roots);
        if !converged {
            s.roots = Poly::new(den.clone()).roots().ok()?;
            if s.roots.len() != n {
                return None;
            }
        }
        conjugate_pairs(den, &mut s.roots);
        s.seeded = true;
        let poles = &s.roots;
        // Stable, distinct, non-zero poles only (otherwise the full evaluation says why).
        // (Squared moduli: the same tests as `check_settles` and the modal decomposition's,
        // without a square root each.)
        for (i, a) in poles.iter().enumerate() {
            let a2 = a.norm_sqr();
            if a2 == 0.0 || a.re >= 0.0 || a.re * a.re < 1e-24 * a2 {
                return None;
            }
            for b in &poles[i + 1..] {
                if (a - b).norm_sqr() <= 1e-12 * a2.max(b.norm_sqr()) {
                    return None;
                }
            }
        }
        let dc = num0 / den[0];
        if !dc.is_finite() || dc == 0.0 {
            return None;
        }
        // Residues of T(s)/s.
        let lead = den[n];
        s.real.clear();
        s.pairs.clear();
        let mut scale2 = dc * dc;
        for (i, &p) in poles.iter().enumerate() {
            let mut dprime = C64::new(lead, 0.0);
            for (j, &pj) in poles.iter().enumerate() {
                if j != i {
                    dprime *= p - pj;
                }
            }
            let r = num_at(p) / (p * dprime);
            if !(r.re.is_finite() && r.im.is_finite()) {
                return None;
            }
            scale2 = scale2.max(r.norm_sqr());
            if p.im == 0.0 {
                s.real.push((p.re, r.re));
            } else if p.im > 0.0 {
                s.pairs.push((p, r));
            }
        }
        let feedthrough = if self.ngdr.len() == den.len() {
            (k * self.ngdr[n]).abs()
        } else {
            0.0
        };
        let reference = dc.abs().max(feedthrough);
        if reference > 0.0 && scale2 > 1e14 * reference * reference {
            return None;
        }
        // |c|·max(1, |p|)²·e^{Re(p) t} < TINY·|dc| beyond Re(p)·t = lim.
        let lim = |p: C64, c: f64| (TINY * dc.abs() / (c * p.norm_sqr().max(1.0))).ln();
        s.real_lim.clear();
        s.real_lim
            .extend(s.real.iter().map(|&(p, c)| lim(C64::new(p, 0.0), c.abs())));
        s.pair_lim.clear();
        s.pair_lim
            .extend(s.pairs.iter().map(|&(p, c)| lim(p, 2.0 * c.norm())));
        let modes = Modes {
            dc,
            real: &s.real,
            pairs: &s.pairs,
            real_lim: &s.real_lim,
            pair_lim: &s.pair_lim,
        };
        let grid = grid(&modes)?;
        let (dt, len) = (grid.dt(), grid.len());
        sample(&modes, dt, len, &mut s.y);
        let y = &s.y;
        let info = self.metrics(&modes, y, dt)?;
        Some(Metrics {
            gain: k,
            rate_gain: l,
            stable: true,
            failure: None,
            rise_time: info.0,
            settling_time: info.1,
            overshoot: info.2,
            iae: info.3,
            monotonic: None,
            peak_effort: None,
            gain_margin_db: None,
            phase_margin: None,
            peak_force: None,
        })
    }

    /// `(rise, settling, overshoot, iae)` from the samples, refined on the closed form, or `None`
    /// where [`Sampled::step_info`](piezogrip_lti::Sampled::step_info) would fail.
    fn metrics(&self, m: &Modes, y: &[f64], dt: f64) -> Option<(f64, f64, f64, f64)> {
        let yf = m.dc;
        let y0 = self.y0;
        let step = yf - y0;
        if step == 0.0 || !step.is_finite() {
            return None;
        }
        let sgn = step.signum();
        let (lo_level, hi_level) = (y0 + self.lo * step, y0 + self.hi * step);
        let n = y.len();
        // The rise's first samples at the levels (reaching the upper implies the lower).
        let i_lo = y.iter().position(|&v| sgn * (v - lo_level) >= 0.0)?;
        let i_hi = i_lo
            + y[i_lo..]
                .iter()
                .position(|&v| sgn * (v - hi_level) >= 0.0)?;
        // The IAE, trapezoidal on the grid as the full evaluation's (`e₀ = 1`), summed in four
        // lanes; a NaN or infinite sample makes it non-finite.
        let inv = 1.0 / yf;
        let e = |v: f64| (1.0 - v * inv).abs();
        let mut lanes = [0.0_f64; 4];
        let mut quads = y[1..].chunks_exact(4);
        for q in &mut quads {
            for (a, &v) in lanes.iter_mut().zip(q) {
                *a += e(v);
            }
        }
        let rest: f64 = quads.remainder().iter().map(|&v| e(v)).sum();
        let sum = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]) + rest;
        let iae = dt * (0.5 + sum - 0.5 * e(y[n - 1]));
        if !iae.is_finite() {
            return None;
        }
        let t = |k: usize| k as f64 * dt;
        let reach = |i: usize, level: f64| {
            if i == 0 {
                0.0
            } else {
                crossing(m, t(i - 1), t(i), level)
            }
        };
        let rise = reach(i_hi, hi_level) - reach(i_lo, lo_level);
        // Pass 2: the last sample outside the band.
        let band = self.band * yf.abs();
        let outside = |v: f64| (v - yf).abs() >= band;
        let mut last = None;
        let mut end = n;
        while end > 0 {
            // Blocks from the end, each tested without a branch per sample.
            let start = end.saturating_sub(32);
            let block = &y[start..end];
            if block.iter().fold(false, |a, &v| a | outside(v)) {
                last = block.iter().rposition(|&v| outside(v)).map(|j| start + j);
                break;
            }
            end = start;
        }
        let settling = match last {
            None => 0.0,
            Some(k) if k + 1 == n => return None,
            Some(k) => {
                let side = (y[k] - yf).signum();
                crossing(m, t(k), t(k + 1), yf + side * band)
            }
        };
        // Pass 3: the extreme in the step's direction, as `Sampled::step_info` picks it (after
        // the rise, then before it if strictly beyond).
        let pick = |from: usize, to: usize| {
            let part = &y[from..to];
            let bv = part.iter().fold(
                f64::NEG_INFINITY,
                |a, &v| if sgn * v > a { sgn * v } else { a },
            );
            let best = from + part.iter().position(|&v| sgn * v == bv).unwrap_or(0);
            (best, bv)
        };
        let (mut g, gv) = pick(i_hi, n);
        if i_hi > 0 {
            let (b, bv) = pick(0, i_hi);
            if bv > gv {
                g = b;
            }
        }
        let y_os = if g > 0 && g + 1 < n {
            extremum(m, t(g - 1), t(g), t(g + 1), y[g], sgn)
        } else {
            m.eval(t(g)).0
        };
        let overshoot = if sgn * (y_os - yf) > 0.0 {
            100.0 * (sgn * (y_os - yf)) / step.abs()
        } else {
            0.0
        };
        Some((rise, settling, overshoot, iae))
    }
}

/// Polishes `z` (the previous point's roots) into the roots of `den` by Aberth–Ehrlich
/// iteration; `false` when it does not converge.
fn aberth(den: &[f64], z: &mut [C64]) -> bool {
    let n = z.len();
    let eval = |x: C64| {
        let (mut p, mut d) = (C64::new(den[n], 0.0), C64::new(0.0, 0.0));
        for &c in den[..n].iter().rev() {
            d = d * x + p;
            p = p * x + C64::new(c, 0.0);
        }
        (p, d)
    };
    for _ in 0..ABERTH_MAX_ITER {
        let mut moved = 0.0_f64;
        for i in 0..n {
            let (v, dv) = eval(z[i]);
            if v.norm_sqr() == 0.0 {
                continue;
            }
            let ratio = v / dv;
            let mut sum = C64::new(0.0, 0.0);
            for (j, zj) in z.iter().enumerate() {
                if j != i {
                    sum += (z[i] - zj).inv();
                }
            }
            let step = ratio / (C64::new(1.0, 0.0) - ratio * sum);
            if !(step.re.is_finite() && step.im.is_finite()) {
                return false;
            }
            z[i] -= step;
            moved = moved.max(step.norm_sqr() / z[i].norm_sqr().max(1e-300));
        }
        if moved < 1e-30 {
            return true;
        }
    }
    false
}

/// As the root finder leaves them: negligible imaginary parts dropped (and the real root
/// polished by Newton), the rest made exact conjugates of their nearest partner.
fn conjugate_pairs(den: &[f64], r: &mut [C64]) {
    for z in r.iter_mut() {
        if z.im != 0.0 && z.im * z.im <= 1e-20 * z.norm_sqr() {
            *z = C64::new(newton_real(den, z.re), 0.0);
        }
    }
    let n = r.len();
    for i in 0..n {
        if r[i].im <= 0.0 {
            continue;
        }
        let target = r[i].conj();
        let best = (0..n).filter(|&j| r[j].im < 0.0).min_by(|&a, &b| {
            (r[a] - target)
                .norm_sqr()
                .total_cmp(&(r[b] - target).norm_sqr())
        });
        if let Some(j) = best {
            let re = 0.5 * (r[i].re + r[j].re);
            let im = 0.5 * (r[i].im - r[j].im);
            r[i] = C64::new(re, im);
            r[j] = C64::new(re, -im);
        }
    }
}

/// Newton steps on a real root, each kept only if it reduces `|p|`.
fn newton_real(den: &[f64], mut x: f64) -> f64 {
    let eval = |x: f64| {
        let (mut p, mut d) = (0.0, 0.0);
        for &c in den.iter().rev() {
            d = d * x + p;
            p = p * x + c;
        }
        (p, d)
    };
    let (mut p, mut d) = eval(x);
    for _ in 0..10 {
        if p == 0.0 || d == 0.0 {
            break;
        }
        let cand = x - p / d;
        let (pc, dc) = eval(cand);
        if pc.abs() < p.abs() {
            let done = (cand - x).abs() <= 1e-17 * cand.abs();
            (x, p, d) = (cand, pc, dc);
            if done {
                break;
            }
        } else {
            break;
        }
    }
    x
}

/// The grid [`piezogrip_lti::default_grid`] chooses for these modes.
fn grid(m: &Modes) -> Option<TimeGrid> {
    let amps = m
        .real
        .iter()
        .map(|&(p, c)| (C64::new(p, 0.0), c.abs()))
        .chain(m.pairs.iter().map(|&(p, c)| (p, 2.0 * c.norm())));
    let largest = amps.clone().fold(0.0_f64, |a, v| a.max(v.1));
    let reference = m.dc.abs();
    let (mut dt, mut t_end) = (f64::INFINITY, 0.0_f64);
    let mut any = false;
    for (p, amp) in amps.filter(|a| a.1 >= NEGLIGIBLE_MODE * largest && a.1 > 0.0) {
        any = true;
        let w = p.norm();
        if p.im.abs() > 0.0 {
            dt = dt.min(2.0 * core::f64::consts::PI / p.im.abs() / POINTS_PER_PERIOD);
        }
        dt = dt.min(1.0 / w / POINTS_PER_TIME_CONSTANT);
        let sigma = -p.re;
        // Stable poles only reach here.
        let t = (amp / (END_FRACTION * reference)).max(1.0).ln() / sigma;
        t_end = t_end.max(t).max(5.0 / sigma);
    }
    if !any {
        return None;
    }
    let t_end = t_end.max(10.0 * dt);
    let steps = (t_end / dt).ceil();
    let max = piezogrip_lti::response::MAX_POINTS;
    let dt = if steps + 1.0 > max as f64 {
        t_end / (max - 1) as f64
    } else {
        dt
    };
    TimeGrid::try_new(t_end, dt).ok()
}

/// `y(k·dt)` for `k = 0..n` into `out`, as [`StepModel::sample`](piezogrip_lti::StepModel::sample)
/// sums it: per mode, a table of `e^{p·j·dt}` for a block and the block-start factor advanced by
/// recurrence, recomputed exactly every [`ANCHOR`] blocks.
fn sample(m: &Modes, dt: f64, n: usize, out: &mut Vec<f64>) {
    out.clear();
    out.resize(n, m.dc);
    let mut wr = [0.0; BLOCK];
    let mut wi = [0.0; BLOCK];
    let floor = (TINY * m.dc).powi(2);
    let modes = m
        .real
        .iter()
        .map(|&(p, c)| (C64::new(p, 0.0), C64::new(c, 0.0), true))
        .chain(m.pairs.iter().map(|&(p, c)| (p, 2.0 * c, false)));
    for (p, c, real) in modes {
        let w = (p * dt).exp();
        let mut acc = C64::new(1.0, 0.0);
        for (r, i) in wr.iter_mut().zip(wi.iter_mut()) {
            *r = acc.re;
            *i = acc.im;
            acc *= w;
        }
        let step = (p * (dt * BLOCK as f64)).exp();
        let mut start = c;
        for (blk, chunk) in out.chunks_mut(BLOCK).enumerate() {
            if blk.is_multiple_of(ANCHOR) {
                start = c * (p * (dt * (blk * BLOCK) as f64)).exp();
            }
            let (ar, ai) = (start.re, start.im);
            if start.norm_sqr() < floor {
                // Negligible from here on (the poles here are stable: it only decays).
                break;
            }
            if real {
                for (y, w) in chunk.iter_mut().zip(wr.iter()) {
                    *y += ar * w;
                }
            } else {
                for ((y, r), i) in chunk.iter_mut().zip(wr.iter()).zip(wi.iter()) {
                    *y += ar * r - ai * i;
                }
            }
            start *= step;
        }
    }
}

/// The instant in `[ta, tb]` where the closed form equals `level` (the samples bracket it), by
/// Newton steps kept inside the bracket (bisection otherwise).
fn crossing(m: &Modes, ta: f64, tb: f64, level: f64) -> f64 {
    let fa = m.eval(ta).0 - level;
    let fb = m.eval(tb).0 - level;
    if fa == 0.0 {
        return ta;
    }
    if fb == 0.0 || fa.signum() == fb.signum() {
        return if fa.abs() < fb.abs() { ta } else { tb };
    }
    let t0 = ta + (tb - ta) * fa / (fa - fb);
    bracketed_newton(ta, tb, fa, t0, |t| {
        let (y, d, _) = m.eval(t);
        (y - level, d)
    })
}

/// The extremum of `dir·y` near the sample at `t1` (a local maximum of `dir·y`), refined on the
/// closed form: its value.
fn extremum(m: &Modes, t0: f64, t1: f64, t2: f64, y1: f64, dir: f64) -> f64 {
    let da = m.eval(t0).1;
    let db = m.eval(t2).1;
    if da.signum() != db.signum() && da != 0.0 && db != 0.0 {
        let t = bracketed_newton(t0, t2, da, t1, |t| {
            let (_, d, d2) = m.eval(t);
            (d, d2)
        });
        let v = m.eval(t).0;
        if dir * v >= dir * y1 {
            return v;
        }
    }
    m.eval(t1).0
}

/// A root of `f` in `[a, b]` (`f(a) = fa` and `f(b)` of opposite signs) from `t`: Newton steps
/// with `f` and its derivative, the bracket shrunk at every step, bisection when a step leaves
/// it; stops when a step is below 4 ulp or the bracket is that narrow.
fn bracketed_newton(
    mut a: f64,
    mut b: f64,
    fa: f64,
    mut t: f64,
    f: impl Fn(f64) -> (f64, f64),
) -> f64 {
    let sa = fa.signum();
    if !(t > a && t < b) {
        t = 0.5 * (a + b);
    }
    for _ in 0..REFINE_MAX_ITER {
        let (v, d) = f(t);
        if v == 0.0 {
            return t;
        }
        if v.signum() == sa {
            a = t;
        } else {
            b = t;
        }
        let mut next = t - v / d;
        if !(next > a && next < b) {
            next = 0.5 * (a + b);
        }
        let tol = 4.0 * f64::EPSILON * next.abs().max(a.abs());
        if (next - t).abs() <= tol || (b - a) <= tol {
            return next;
        }
        t = next;
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::Range;

    fn close(a: f64, b: f64, abs: f64, rel: f64) -> bool {
        (a - b).abs() <= abs + rel * a.abs().max(b.abs())
    }

    /// The fast path against the full evaluation (closed loop, `StepModel`, `default_grid`,
    /// `Sampled::step_info` with Illinois refinement, IAE) at every point of a grid that
    /// includes ℓ = 0, unstable points (high K, low ℓ) and both loops; and most points must
    /// actually take the fast path.
    #[test]
    fn fast_path_equals_the_full_evaluation() {
        for kind in [LoopKind::Fig1, LoopKind::Fig23] {
            let p = Problem {
                kind,
                ..Problem::thesis()
            };
            let ks = Range {
                from: 50.0,
                to: 1500.0,
                n: 24,
            }
            .values("gain")
            .unwrap();
            let ls = Range {
                from: 0.0,
                to: 80.0,
                n: 41,
            }
            .values("rate_gain")
            .unwrap();
            let fast = sweep_linear(&p, &ks, &ls, None);
            assert_eq!(fast.len(), ks.len() * ls.len());
            let shared = Shared::new(&p).unwrap();
            let (mut took, mut unstable) = (0, 0);
            for (i, &k) in ks.iter().enumerate() {
                let mut s = Scratch::default();
                for (j, &l) in ls.iter().enumerate() {
                    let f = &fast[i * ls.len() + j];
                    let e = evaluate(&p, k, l);
                    assert_eq!((f.gain, f.rate_gain), (k, l));
                    assert_eq!(f.stable, e.stable, "{kind:?} K={k} l={l}");
                    assert_eq!(f.failure, e.failure, "{kind:?} K={k} l={l}");
                    if !e.stable {
                        unstable += 1;
                    }
                    if shared.point(k, l, &mut s).is_some() {
                        took += 1;
                    }
                    if e.failure.is_some() {
                        assert!(f.rise_time.is_nan() && f.iae.is_nan());
                        continue;
                    }
                    let what = format!("{kind:?} K={k} l={l}: {f:?} vs {e:?}");
                    assert!(close(f.rise_time, e.rise_time, 1e-9, 0.0), "{what}");
                    assert!(close(f.settling_time, e.settling_time, 1e-9, 0.0), "{what}");
                    assert!(close(f.overshoot, e.overshoot, 1e-7, 0.0), "{what}");
                    assert!(close(f.iae, e.iae, 0.0, 1e-9), "{what}");
                }
            }
            let total = ks.len() * ls.len();
            assert!(unstable > 0, "{kind:?}: the grid has unstable points");
            // ℓ = 0 (one column) and the unstable points go to the full evaluation.
            assert!(
                took + unstable + ks.len() >= total && took > total / 2,
                "{kind:?}: {took} of {total} points took the fast path ({unstable} unstable)"
            );
        }
    }

    /// The fast roots are the polynomial's roots: the same as the companion matrix's.
    #[test]
    fn continued_roots_equal_the_companion_matrix() {
        let p = Problem::thesis();
        let sh = Shared::new(&p).unwrap();
        let mut s = Scratch::default();
        for j in 1..=80 {
            let l = j as f64;
            if sh.point(700.0, l, &mut s).is_none() {
                s.seeded = false;
                continue;
            }
            let mut want = Poly::new(s.den.clone()).roots().unwrap();
            let mut got = s.roots.clone();
            piezogrip_lti::roots::sort_roots(&mut want);
            piezogrip_lti::roots::sort_roots(&mut got);
            for (a, b) in got.iter().zip(&want) {
                assert!(
                    (a - b).norm() <= 1e-10 * b.norm(),
                    "l={l}: {got:?} vs {want:?}"
                );
            }
        }
    }

    /// A first-order closed form the fast refinement must reproduce: `1/(τs+1)` rises 10→90 %
    /// in `τ ln 9` and settles (2 %) at `τ ln 50`.
    #[test]
    fn refinement_on_a_first_order_closed_form() {
        let tau = 0.2;
        let real = [(-1.0 / tau, -1.0)];
        let m = Modes {
            dc: 1.0,
            real: &real,
            pairs: &[],
            real_lim: &[f64::NEG_INFINITY],
            pair_lim: &[],
        };
        let t9 = crossing(&m, 0.0, 1.0, 0.9);
        let t1 = crossing(&m, 0.0, 1.0, 0.1);
        assert!((t9 - t1 - tau * 9f64.ln()).abs() < 1e-14);
        assert!((crossing(&m, 0.5, 1.0, 0.98) - tau * 50f64.ln()).abs() < 1e-14);
    }
}
