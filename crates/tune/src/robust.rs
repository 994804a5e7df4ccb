//! Robust tuning: gains that meet the constraints for most plants near the model.
//!
//! A real gripper is not eq. (3). The Monte Carlo here draws plants whose every non-zero pole,
//! every zero and the gain of `G` are spread uniformly by ±`spread` (the integrator stays at the
//! origin: the type of the plant is structural, §3.1), seeded, and asks for gains at which the
//! problem's constraints hold in at least `confidence` of the draws. The same draws are used at
//! every point of the search (common random numbers), so the success rate is a smooth function of
//! the gains and can be bisected.
//!
//! The search follows the robust edge: on lines of constant K, the smallest ℓ whose success rate
//! reaches the confidence (bisection, as more damping helps every draw), then golden-section
//! search in K along that edge for the smallest median rise time.

use crate::error::{Error, Result};
use crate::eval::Metrics;
use crate::problem::Problem;
use crate::search::Evaluator;
use piezogrip_lti::search::{self, Scale, Steps};
use piezogrip_lti::{C64, TransferFunction};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The plant uncertainty of the Monte Carlo.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Uncertainty {
    /// Relative spread of each pole, zero and the gain: each is multiplied by `1 + spread·u`,
    /// `u` uniform in [−1, 1]. In [0, 0.9].
    pub spread: f64,
    /// Number of plants drawn (1 ..= 100,000).
    pub samples: usize,
    /// Seed of the ChaCha8 generator: the same seed gives the same plants.
    pub seed: u64,
}

impl Uncertainty {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<()> {
        if !self.spread.is_finite() {
            return Err(Error::NonFinite("spread"));
        }
        if !(0.0..=0.9).contains(&self.spread) {
            return Err(Error::Invalid {
                name: "spread",
                value: self.spread,
                expected: "a fraction in [0, 0.9] (0 to 90 %)",
            });
        }
        if !(1..=100_000).contains(&self.samples) {
            return Err(Error::Invalid {
                name: "samples",
                value: self.samples as f64,
                expected: "1 to 100,000",
            });
        }
        Ok(())
    }
}

/// Draws the plants: each real pole/zero scaled by its own factor, each conjugate pair by one
/// factor (so it stays a pair), the gain by another.
pub fn sample_plants(plant: &TransferFunction, u: &Uncertainty) -> Result<Vec<TransferFunction>> {
    u.validate()?;
    let poles = plant.poles()?;
    let zeros = plant.zeros()?;
    let gain = plant.num().leading() / plant.den().leading();
    let mut rng = ChaCha8Rng::seed_from_u64(u.seed);
    let draw = |rng: &mut ChaCha8Rng| 1.0 + u.spread * (2.0 * rng.random::<f64>() - 1.0);
    let perturb = |roots: &[C64], rng: &mut ChaCha8Rng| -> Vec<C64> {
        let mut out = Vec::with_capacity(roots.len());
        let mut i = 0;
        while i < roots.len() {
            let r = roots[i];
            let f = if r.norm() == 0.0 { 1.0 } else { draw(rng) };
            out.push(r * f);
            if r.im != 0.0 && i + 1 < roots.len() && roots[i + 1] == r.conj() {
                out.push(roots[i + 1] * f);
                i += 1;
            }
            i += 1;
        }
        out
    };
    (0..u.samples)
        .map(|_| {
            let p = perturb(&poles, &mut rng);
            let z = perturb(&zeros, &mut rng);
            let k = gain * draw(&mut rng);
            TransferFunction::from_zpk(&z, &p, k).map_err(Error::from)
        })
        .collect()
}

/// Order statistics of a sample.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Distribution {
    /// Smallest.
    pub min: f64,
    /// 5th percentile.
    pub p05: f64,
    /// Median.
    pub median: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest.
    pub max: f64,
    /// Mean.
    pub mean: f64,
    /// How many values (non-finite ones are left out).
    pub count: usize,
    /// The values, sorted.
    pub values: Vec<f64>,
}

impl Distribution {
    /// From raw values; non-finite values are dropped. `None` if none is finite.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Option<Self> {
        let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let q = |p: f64| {
            // Linear interpolation between order statistics (numpy's default).
            let pos = p * (v.len() - 1) as f64;
            let lo = pos.floor() as usize;
            let hi = pos.ceil() as usize;
            v[lo] + (v[hi] - v[lo]) * (pos - lo as f64)
        };
        Some(Self {
            min: v[0],
            p05: q(0.05),
            median: q(0.5),
            p95: q(0.95),
            max: v[v.len() - 1],
            mean: v.iter().sum::<f64>() / v.len() as f64,
            count: v.len(),
            values: v,
        })
    }
}

/// A robust tuning problem.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustProblem {
    /// The nominal problem (objective, constraints, box, loop).
    pub nominal: Problem,
    /// The plant spread.
    pub uncertainty: Uncertainty,
    /// Fraction of draws that must meet the constraints, in (0, 1].
    pub confidence: f64,
}

/// The robust optimum and its distributions.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RobustOutcome {
    /// K (V/V).
    pub gain: f64,
    /// ℓ (V/V).
    pub rate_gain: f64,
    /// Fraction of draws meeting every constraint.
    pub success_rate: f64,
    /// Rise times over the draws (s).
    pub rise_time: Option<Distribution>,
    /// Overshoots over the draws (%).
    pub overshoot: Option<Distribution>,
    /// The nominal plant at these gains.
    pub nominal: Metrics,
    /// Plant evaluations used.
    pub evaluations: usize,
}

struct Ctx<'a, E: Evaluator> {
    problem: &'a Problem,
    confidence: f64,
    plants: &'a [E],
    count: AtomicUsize,
}

impl<E: Evaluator> Ctx<'_, E> {
    fn draws(&self, k: f64, l: f64) -> Vec<Metrics> {
        self.count.fetch_add(self.plants.len(), Ordering::Relaxed);
        self.plants.par_iter().map(|p| p.evaluate(k, l)).collect()
    }

    fn success(&self, ms: &[Metrics]) -> f64 {
        let ok = ms.iter().filter(|m| m.feasible(self.problem)).count();
        ok as f64 / ms.len() as f64
    }

    /// Whether the confidence is met at `(k, l)`, with the draws when it is. The draws are
    /// evaluated in chunks and the test stops as soon as more have failed than the confidence
    /// allows, so an infeasible point usually costs one chunk.
    fn ok(&self, k: f64, l: f64) -> (bool, Vec<Metrics>) {
        const CHUNK: usize = 128;
        let n = self.plants.len();
        let allowed = ((1.0 - self.confidence) * n as f64 + 1e-9).floor() as usize;
        let mut ms = Vec::with_capacity(n);
        let mut failed = 0;
        for chunk in self.plants.chunks(CHUNK) {
            self.count.fetch_add(chunk.len(), Ordering::Relaxed);
            let part: Vec<Metrics> = chunk.par_iter().map(|p| p.evaluate(k, l)).collect();
            failed += part.iter().filter(|m| !m.feasible(self.problem)).count();
            ms.extend(part);
            if failed > allowed {
                return (false, ms);
            }
        }
        (true, ms)
    }

    fn score(&self, ms: &[Metrics]) -> f64 {
        let obj = self.problem.objective;
        Distribution::of(
            ms.iter()
                .map(|m| m.objective(obj))
                .filter(|v| v.is_finite()),
        )
        .map_or(f64::INFINITY, |d| d.median)
    }

    /// The smallest ℓ in `[lo, hi]` meeting the confidence at this K, with its draws.
    fn edge(&self, k: f64, lo: f64, hi: f64, steps: usize) -> Option<(f64, Vec<Metrics>)> {
        let (ok_lo, ms_lo) = self.ok(k, lo);
        if ok_lo {
            return Some((lo, ms_lo));
        }
        let (ok_hi, mut ms_hi) = self.ok(k, hi);
        if !ok_hi {
            return None;
        }
        // The shared bisection, from `hi` (meets it) toward `lo` (does not).
        let steps = Steps::fixed(steps.min(search::MAX_ITERATIONS));
        let br = search::bisect(hi, lo, Scale::Linear, steps, |l| {
            let (ok, ms) = self.ok(k, l);
            if ok {
                ms_hi = ms;
            }
            Ok::<_, piezogrip_lti::Error>(ok)
        })
        .ok()?;
        Some((br.inside, ms_hi))
    }
}

/// Finds robust gains (see the module documentation).
pub fn tune_robust(problem: &RobustProblem) -> Result<RobustOutcome> {
    problem.nominal.validate_linear()?;
    let plants: Vec<Problem> = sample_plants(&problem.nominal.plant, &problem.uncertainty)?
        .into_iter()
        .map(|plant| Problem {
            plant,
            ..problem.nominal.clone()
        })
        .collect();
    tune_robust_over(
        &problem.nominal,
        &plants,
        &crate::search::Linear(&problem.nominal),
        problem.confidence,
    )
}

/// The robust search over any ensemble of evaluators (drawn linear plants, drawn apparatus):
/// gains at which the problem's constraints hold for at least `confidence` of `members`, with
/// `nominal` evaluated at the result for reference.
pub fn tune_robust_over<E: Evaluator, N: Evaluator>(
    problem: &Problem,
    members: &[E],
    nominal: &N,
    confidence: f64,
) -> Result<RobustOutcome> {
    problem.validate()?;
    if !(confidence > 0.0 && confidence <= 1.0) {
        return Err(Error::Invalid {
            name: "confidence",
            value: confidence,
            expected: "in (0, 100] %",
        });
    }
    if members.is_empty() {
        return Err(Error::Invalid {
            name: "samples",
            value: 0.0,
            expected: "at least one drawn plant",
        });
    }
    let ctx = Ctx {
        problem,
        confidence,
        plants: members,
        count: AtomicUsize::new(0),
    };
    let (k0, k1) = problem.bounds.gain;
    let (l0, l1) = problem.bounds.rate_gain;
    const LINES: usize = 10;
    const BISECT: usize = 11;
    let ks: Vec<f64> = if k1 > k0 {
        (0..LINES)
            .map(|i| k0 + (k1 - k0) * i as f64 / (LINES - 1) as f64)
            .collect()
    } else {
        vec![k0]
    };
    let mut best: Option<(f64, f64, Vec<Metrics>, f64)> = None;
    let mut best_i = 0;
    for (i, &k) in ks.iter().enumerate() {
        if let Some((l, ms)) = ctx.edge(k, l0, l1, BISECT) {
            let s = ctx.score(&ms);
            if best.as_ref().is_none_or(|b| s < b.3) {
                best = Some((k, l, ms, s));
                best_i = i;
            }
        }
    }
    let Some(mut top) = best else {
        let ms = ctx.draws(k1, l1);
        return Err(Error::Infeasible {
            closest_edges: problem.bounds.edges_at(k1, l1),
            binding: Vec::new(),
            closest: Box::new(nominal.evaluate(k1, l1)),
            violated: vec![format!(
                "success rate {:.1} % < {:.1} % at the box corner K = {k1}, ℓ = {l1}",
                100.0 * ctx.success(&ms),
                100.0 * confidence
            )],
        });
    };
    if ks.len() > 1 {
        // Golden section along the robust edge (the shared search), each evaluation re-bisecting
        // a window around the last edge point.
        let window = 0.15 * (l1 - l0).max(1e-9);
        let (a, b) = (
            ks[best_i.saturating_sub(1)],
            ks[(best_i + 1).min(ks.len() - 1)],
        );
        let mut anchor = top.1;
        let _ = search::golden(a, b, Scale::Linear, Steps::fixed(7), |k| {
            let lo = (anchor - window).max(l0);
            let hi = (anchor + window).min(l1);
            let Some(e) = ctx
                .edge(k, lo, hi, 8)
                .or_else(|| ctx.edge(k, l0, l1, BISECT))
            else {
                return Ok::<_, piezogrip_lti::Error>(f64::INFINITY);
            };
            anchor = e.0;
            let s = ctx.score(&e.1);
            if s < top.3 {
                top = (k, e.0, e.1, s);
            }
            Ok(s)
        });
    }
    let (k, l, ms, _) = top;
    Ok(RobustOutcome {
        gain: k,
        rate_gain: l,
        success_rate: ctx.success(&ms),
        rise_time: Distribution::of(ms.iter().map(|m| m.rise_time)),
        overshoot: Distribution::of(ms.iter().map(|m| m.overshoot)),
        nominal: nominal.evaluate(k, l),
        evaluations: ctx.count.load(Ordering::Relaxed),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distribution_quantiles_match_numpy() {
        // numpy.percentile([1..=10], [5, 50, 95]) = 1.45, 5.5, 9.55
        let d = Distribution::of((1..=10).map(f64::from)).unwrap();
        assert!((d.p05 - 1.45).abs() < 1e-12);
        assert!((d.median - 5.5).abs() < 1e-12);
        assert!((d.p95 - 9.55).abs() < 1e-12);
        assert_eq!(d.mean, 5.5);
        assert!(Distribution::of([f64::NAN]).is_none());
    }

    #[test]
    fn draws_are_seeded_and_within_the_spread() {
        let g = piezogrip_thesis::plant();
        let u = Uncertainty {
            spread: 0.1,
            samples: 50,
            seed: 7,
        };
        let a = sample_plants(&g, &u).unwrap();
        let b = sample_plants(&g, &u).unwrap();
        assert_eq!(a, b);
        for p in &a {
            // The integrator stays at the origin; the other poles move by at most 10 %.
            let poles = p.poles().unwrap();
            assert!(poles.iter().any(|z| z.norm() == 0.0));
            assert!(
                poles
                    .iter()
                    .filter(|z| z.norm() > 0.0)
                    .all(|z| z.im == 0.0 && z.re < 0.0)
            );
            let mut mags: Vec<f64> = poles
                .iter()
                .map(|z| z.norm())
                .filter(|&m| m > 0.0)
                .collect();
            mags.sort_by(f64::total_cmp);
            for (m, nominal) in mags.iter().zip([15.0, 50.0, 100.0]) {
                assert!((m / nominal - 1.0).abs() <= 0.1 + 1e-12, "{m} vs {nominal}");
            }
        }
        assert!(sample_plants(&g, &Uncertainty { spread: 2.0, ..u }).is_err());
    }
}
