//! The constrained search over (K, ℓ).
//!
//! The design problem has two features that defeat a grid and a naive local optimiser alike
//! (Chapter I, §4.1):
//! - the feasible set's edge is where the first local maximum of the response touches the
//!   overshoot limit; the optimum sits *on* that edge, between grid points;
//! - rise time jumps where the 90 % crossing moves from the fast transient onto the slow creep of
//!   the closed-loop pole beside the plant zero at −5.2, so the objective is discontinuous inside
//!   the feasible set (and smooth along the edge, where the transient peaks at the limit).
//!
//! The method:
//! 1. **scan** lines of constant K (in parallel), each sampled in ℓ;
//! 2. on every line, **bisect** each change between infeasible and feasible to the edge, so the
//!    line's candidates are its feasible samples, its edge points and the box edge; an interior
//!    best sample is refined by golden-section search between its neighbours;
//! 3. **follow the edge** in K: golden-section search over the bracket around the best line, each
//!    step re-solving a short ℓ-window around the previous edge point.
//!
//! With one gain fixed (e.g. ℓ = 0) it is steps 1–2 on a single line. The evaluator is a trait,
//! so the same search runs on the linear model and on the simulated apparatus.

use crate::error::{Error, Result};
use crate::eval::{Metrics, evaluate};
use crate::problem::{BoxEdge, Problem, describe_edges};
use piezogrip_lti::search::{self, Scale, Steps};
use rayon::prelude::*;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A box side is scanned on a logarithmic scale when it spans more than this ratio (and starts
/// above 0); narrower sides, and sides from 0, are scanned linearly.
pub const LOG_SCAN_RATIO: f64 = 10.0;

/// The 2-D scan zooms (re-scans between the best line's neighbours) until that bracket is at
/// most this wide relative to the best K (the thesis box's 32 lines over 50..1200 already are).
pub const ZOOM_RESOLUTION: f64 = 0.5;

/// Zoom levels at most; a box still unresolved after them is [`Error::Unresolved`] rather than
/// an answer.
pub const MAX_ZOOM_LEVELS: usize = 12;

fn scale_of(lo: f64, hi: f64) -> Scale {
    if lo > 0.0 && hi / lo > LOG_SCAN_RATIO {
        Scale::Log
    } else {
        Scale::Linear
    }
}

/// Something that scores a pair of gains.
pub trait Evaluator: Sync {
    /// Metrics at `(gain, rate_gain)`; never panics, failures are reported in the metrics.
    fn evaluate(&self, gain: f64, rate_gain: f64) -> Metrics;
}

/// The linear model of a [`Problem`].
pub struct Linear<'a>(pub &'a Problem);

/// A problem evaluates itself on its linear model (so an ensemble of drawn plants is a slice of
/// problems).
impl Evaluator for Problem {
    fn evaluate(&self, gain: f64, rate_gain: f64) -> Metrics {
        evaluate(self, gain, rate_gain)
    }
}

impl Evaluator for Linear<'_> {
    fn evaluate(&self, gain: f64, rate_gain: f64) -> Metrics {
        evaluate(self.0, gain, rate_gain)
    }
}

/// How much work the search does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Lines of constant K in the scan.
    pub gain_lines: usize,
    /// Samples along each line.
    pub line_points: usize,
    /// Bisection steps to locate an edge (each halves the bracket).
    pub bisection_steps: usize,
    /// Golden-section steps (each shrinks the bracket by 0.618).
    pub golden_steps: usize,
    /// Samples on a single line when one gain is fixed.
    pub single_line_points: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            gain_lines: 32,
            line_points: 20,
            bisection_steps: 26,
            golden_steps: 24,
            single_line_points: 64,
        }
    }
}

/// A constraint's state at the optimum.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ConstraintReport {
    /// Name (`"overshoot"`, …).
    pub name: String,
    /// Value at the optimum.
    pub value: f64,
    /// Its limit.
    pub limit: f64,
    /// Whether it is binding.
    pub active: bool,
}

/// The outcome of a search.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Outcome {
    /// The best feasible point.
    pub best: Metrics,
    /// Constraint states there.
    pub constraints: Vec<ConstraintReport>,
    /// The edges of the search box the best point lies on (empty: inside the box). An optimum
    /// on an edge is the box's, not the loop's: a wider box may give a better one.
    pub edges: Vec<BoxEdge>,
    /// Evaluations used.
    pub evaluations: usize,
}

/// A constraint that binds an infeasible problem: violated at the closest point, with the
/// searched point that came nearest to meeting it on its own.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Binding {
    /// The constraint's name (`"phase_margin"`, …).
    pub name: String,
    /// The constraint in words with its limit and unit (`"phase_margin ≥ 175°"`).
    pub constraint: String,
    /// Its value at the closest point (NaN: not computed there).
    pub value: f64,
    /// Its limit.
    pub limit: f64,
    /// Whether some searched point meets this constraint on its own (false: it alone makes the
    /// problem infeasible in the box).
    pub met_alone: bool,
    /// The searched point with the smallest violation of this constraint alone.
    pub nearest: Metrics,
    /// The constraint's value there.
    pub nearest_value: f64,
    /// The edges of the box that point lies on.
    pub nearest_edges: Vec<BoxEdge>,
}

/// A binding constraint as the CLI's `tune --format json` and the dashboard's `/api/tune` give
/// it (docs/json.md): [`Binding::report`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BindingReport {
    /// [`Binding::name`].
    pub name: String,
    /// [`Binding::constraint`].
    pub constraint: String,
    /// [`Binding::value`] (NaN serialises as null: not computed).
    pub value: f64,
    /// [`Binding::limit`].
    pub limit: f64,
    /// [`Binding::met_alone`].
    pub met_alone: bool,
    /// The searched point nearest to meeting the constraint alone.
    pub nearest: NearestReport,
}

/// [`BindingReport::nearest`]: the point's gains (V/V), the constraint's value there, and the
/// edges of the box it lies on ([`BoxEdge::name`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NearestReport {
    /// K, V/V.
    pub gain: f64,
    /// ℓ, V/V.
    pub rate_gain: f64,
    /// The constraint's value there.
    pub value: f64,
    /// The box edges the point lies on.
    pub edges: Vec<&'static str>,
}

impl Binding {
    /// The binding as the JSON outputs give it.
    pub fn report(&self) -> BindingReport {
        BindingReport {
            name: self.name.clone(),
            constraint: self.constraint.clone(),
            value: self.value,
            limit: self.limit,
            met_alone: self.met_alone,
            nearest: NearestReport {
                gain: self.nearest.gain,
                rate_gain: self.nearest.rate_gain,
                value: self.nearest_value,
                edges: self.nearest_edges.iter().map(|e| e.name()).collect(),
            },
        }
    }

    /// The binding constraint in words.
    pub fn describe(&self) -> String {
        let at = format!(
            "K = {:.4}, ℓ = {:.4}{}",
            self.nearest.gain,
            self.nearest.rate_gain,
            match describe_edges(&self.nearest_edges).as_str() {
                "" => String::new(),
                e => format!(", {e}"),
            }
        );
        if self.met_alone {
            format!("{} (met alone at {at})", self.constraint)
        } else if self.name == "monotonic" {
            // A flag has no nearer and farther: every point searched is simply not monotonic.
            format!("{} binds: no gains searched meet it", self.constraint)
        } else {
            format!(
                "{} binds: no gains searched meet it (nearest {} at {at})",
                self.constraint,
                self.format_nearest()
            )
        }
    }

    fn format_nearest(&self) -> String {
        if self.name == "monotonic" {
            (self.nearest_value == 1.0).to_string()
        } else if self.nearest_value.is_nan() {
            "not computed".into()
        } else {
            format!("{:.4}", self.nearest_value)
        }
    }
}

/// The bindings of an infeasible problem at `closest`, given each constraint's nearest point:
/// the constraints violated at `closest`, those no searched point meets first, then by their
/// violation at `closest`, largest first.
/// None when `closest` has no step response (no point has: nothing binds, the loop fails).
fn bindings(problem: &Problem, closest: &Metrics, nearest: &[Option<Metrics>]) -> Vec<Binding> {
    if closest.failure.is_some() {
        return Vec::new();
    }
    let mut out: Vec<(f64, Binding)> = problem
        .constraints
        .iter()
        .zip(nearest)
        .filter(|(c, _)| !c.satisfied(closest))
        .map(|(c, n)| {
            let n = n.clone().unwrap_or_else(|| closest.clone());
            (
                c.violation(closest),
                Binding {
                    name: c.name().to_string(),
                    constraint: c.describe(),
                    value: c.value(closest),
                    limit: c.limit(),
                    met_alone: c.satisfied(&n),
                    nearest_value: c.value(&n),
                    nearest_edges: problem.bounds.edges_at(n.gain, n.rate_gain),
                    nearest: n,
                },
            )
        })
        .collect();
    out.sort_by(|a, b| a.1.met_alone.cmp(&b.1.met_alone).then(b.0.total_cmp(&a.0)));
    out.into_iter().map(|(_, b)| b).collect()
}

struct Ctx<'a, E: Evaluator> {
    problem: &'a Problem,
    eval: &'a E,
    settings: Settings,
    count: AtomicUsize,
    progress: Option<&'a (dyn Fn(usize) + Sync)>,
    /// Per constraint, the evaluated point with its smallest violation (for [`Binding`]).
    nearest: Mutex<Vec<Option<Metrics>>>,
}

/// Which gain a line varies.
#[derive(Clone, Copy)]
enum Axis {
    /// ℓ varies at fixed K.
    Rate(f64),
    /// K varies at fixed ℓ.
    Gain(f64),
}

struct LineBest {
    best: Option<Metrics>,
    closest: Option<Metrics>,
}

impl<E: Evaluator> Ctx<'_, E> {
    fn at(&self, axis: Axis, x: f64) -> Metrics {
        let n = self.count.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(p) = self.progress {
            p(n);
        }
        let m = match axis {
            Axis::Rate(k) => self.eval.evaluate(k, x),
            Axis::Gain(l) => self.eval.evaluate(x, l),
        };
        if m.failure.is_none()
            && let Ok(mut nearest) = self.nearest.lock()
        {
            for (c, n) in self.problem.constraints.iter().zip(nearest.iter_mut()) {
                let v = c.violation(&m);
                if v.is_finite() && n.as_ref().is_none_or(|n| v < c.violation(n)) {
                    *n = Some(m.clone());
                }
            }
        }
        m
    }

    fn ok(&self, m: &Metrics) -> bool {
        m.feasible(self.problem)
    }

    fn score(&self, m: &Metrics) -> f64 {
        if self.ok(m) {
            m.objective(self.problem.objective)
        } else {
            f64::INFINITY
        }
    }

    fn better<'m>(&self, a: Option<&'m Metrics>, b: &'m Metrics) -> bool {
        match a {
            None => self.ok(b),
            Some(a) => self.score(b) < self.score(a),
        }
    }

    /// The feasible-side edge between `x_bad` (infeasible) and `x_good` (feasible): the shared
    /// bounded bisection ([`piezogrip_lti::search::bisect`]), on the line's scale.
    fn edge(&self, axis: Axis, x_bad: f64, x_good: f64, good: Metrics, scale: Scale) -> Metrics {
        let mut good = good;
        let steps = Steps::fixed(self.settings.bisection_steps.min(search::MAX_ITERATIONS));
        let _ = search::bisect(x_good, x_bad, scale, steps, |x| {
            let m = self.at(axis, x);
            let ok = self.ok(&m);
            if ok {
                good = m;
            }
            Ok::<_, Error>(ok)
        });
        good
    }

    /// Golden-section minimisation of the score over `[a, b]` on a line (the shared
    /// [`piezogrip_lti::search::golden`]), returning the best point seen (starting from `start`).
    fn golden(&self, axis: Axis, a: f64, b: f64, start: Metrics, scale: Scale) -> Metrics {
        let mut best = start;
        let steps = Steps::fixed(self.settings.golden_steps.min(search::MAX_ITERATIONS));
        let _ = search::golden(a, b, scale, steps, |x| {
            let m = self.at(axis, x);
            let s = self.score(&m);
            if self.better(Some(&best), &m) {
                best = m;
            }
            Ok::<_, Error>(s)
        });
        best
    }

    /// The best point on a line sampled at `n` points in `[lo, hi]`.
    fn line(&self, axis: Axis, lo: f64, hi: f64, n: usize) -> LineBest {
        let n = if hi > lo { n.max(2) } else { 1 };
        let scale = scale_of(lo, hi);
        let xs = search::grid(lo, hi, n, scale);
        let ms: Vec<Metrics> = xs.iter().map(|&x| self.at(axis, x)).collect();
        let mut best: Option<Metrics> = None;
        let mut best_idx = None;
        for (i, m) in ms.iter().enumerate() {
            if self.better(best.as_ref(), m) {
                best = Some(m.clone());
                best_idx = Some(i);
            }
        }
        // Edges between samples.
        for i in 1..n {
            let (a, b) = (self.ok(&ms[i - 1]), self.ok(&ms[i]));
            if a != b {
                let e = if b {
                    self.edge(axis, xs[i - 1], xs[i], ms[i].clone(), scale)
                } else {
                    self.edge(axis, xs[i], xs[i - 1], ms[i - 1].clone(), scale)
                };
                if self.better(best.as_ref(), &e) {
                    best = Some(e);
                    best_idx = None;
                }
            }
        }
        // An interior best sample: the objective has a minimum inside the feasible set.
        if let Some(i) = best_idx
            && i > 0
            && i + 1 < n
            && self.ok(&ms[i - 1])
            && self.ok(&ms[i + 1])
        {
            best = Some(self.golden(axis, xs[i - 1], xs[i + 1], ms[i].clone(), scale));
        }
        let closest = ms
            .iter()
            .filter(|m| m.failure.is_none())
            .min_by(|a, b| {
                a.violation(self.problem)
                    .total_cmp(&b.violation(self.problem))
            })
            .cloned();
        LineBest { best, closest }
    }
}

/// Runs the constrained search with `eval` for the problem's objective, constraints and box.
/// `progress` is called with the running count of evaluations.
pub fn search<E: Evaluator>(
    problem: &Problem,
    eval: &E,
    settings: Settings,
    progress: Option<&(dyn Fn(usize) + Sync)>,
) -> Result<Outcome> {
    problem.validate()?;
    let ctx = Ctx {
        problem,
        eval,
        settings,
        count: AtomicUsize::new(0),
        progress,
        nearest: Mutex::new(vec![None; problem.constraints.len()]),
    };
    let (k0, k1) = problem.bounds.gain;
    let (l0, l1) = problem.bounds.rate_gain;
    let mut closest: Option<Metrics> = None;
    let mut keep_closest = |c: Option<Metrics>| {
        if let Some(c) = c {
            let better = match &closest {
                None => true,
                Some(b) => c.violation(problem) < b.violation(problem),
            };
            if better {
                closest = Some(c);
            }
        }
    };

    let best = if l1 == l0 {
        let lb = ctx.line(Axis::Gain(l0), k0, k1, settings.single_line_points);
        keep_closest(lb.closest);
        lb.best
    } else if k1 == k0 {
        let lb = ctx.line(Axis::Rate(k0), l0, l1, settings.single_line_points);
        keep_closest(lb.closest);
        lb.best
    } else {
        let nk = settings.gain_lines.max(3);
        // Scan lines of constant K (log-spaced on a wide box), then zoom: re-scan between the
        // best line's neighbours until that bracket is narrow relative to K, so the answer does
        // not depend on how wide the box is (issue 16: 1..1e6 once missed K = 4,380).
        let (mut ka, mut kb) = (k0, k1);
        let mut found: Option<(Metrics, f64, f64)> = None;
        let mut resolved = false;
        for _level in 0..MAX_ZOOM_LEVELS {
            let ks = search::grid(ka, kb, nk, scale_of(ka, kb));
            let lines: Vec<LineBest> = ks
                .par_iter()
                .map(|&k| ctx.line(Axis::Rate(k), l0, l1, settings.line_points))
                .collect();
            let mut best_i = None;
            let mut best: Option<Metrics> = found.as_ref().map(|f| f.0.clone());
            for (i, lb) in lines.into_iter().enumerate() {
                keep_closest(lb.closest);
                if let Some(m) = lb.best
                    && ctx.better(best.as_ref(), &m)
                {
                    best = Some(m);
                    best_i = Some(i);
                }
            }
            let Some(i) = best_i else {
                // Nothing better inside the zoomed bracket: the previous level's answer stands.
                resolved = found.is_some();
                break;
            };
            let b = best.expect("a best line has a best point");
            let (na, nb) = (ks[i.saturating_sub(1)], ks[(i + 1).min(nk - 1)]);
            found = Some((b.clone(), na, nb));
            if nb - na <= ZOOM_RESOLUTION * b.gain {
                resolved = true;
                break;
            }
            (ka, kb) = (na, nb);
        }
        if found.is_some() && !resolved {
            return Err(Error::Unresolved {
                gain: (k0, k1),
                levels: MAX_ZOOM_LEVELS,
            });
        }
        if let Some((b, ka, kb)) = found {
            // Follow the edge in K around the best line.
            let dl = (l1 - l0) / (settings.line_points.max(2) - 1) as f64;
            let window = |m: &Metrics| {
                (
                    (m.rate_gain - 2.0 * dl).max(l0),
                    (m.rate_gain + 2.0 * dl).min(l1),
                )
            };
            let anchor = std::sync::Mutex::new(b.clone());
            let f = |k: f64| -> Metrics {
                let (wa, wb) = window(&anchor.lock().expect("anchor lock"));
                let lb = ctx.line(Axis::Rate(k), wa, wb, 5);
                let m = lb.best.unwrap_or_else(|| {
                    Metrics::failed(k, f64::NAN, true, "no feasible ℓ in the window".into())
                });
                if ctx.ok(&m) {
                    *anchor.lock().expect("anchor lock") = m.clone();
                }
                m
            };
            let mut top = b;
            let steps = Steps::fixed(settings.golden_steps.min(search::MAX_ITERATIONS));
            let _ = search::golden(ka, kb, scale_of(ka, kb), steps, |k| {
                let m = f(k);
                let s = ctx.score(&m);
                if ctx.better(Some(&top), &m) {
                    top = m;
                }
                Ok::<_, Error>(s)
            });
            Some(top)
        } else {
            None
        }
    };

    let evaluations = ctx.count.load(Ordering::Relaxed);
    match best {
        Some(best) => {
            let constraints = problem
                .constraints
                .iter()
                .map(|c| ConstraintReport {
                    name: c.name().to_string(),
                    value: c.value(&best),
                    limit: c.limit(),
                    active: c.active(&best),
                })
                .collect();
            Ok(Outcome {
                edges: problem.bounds.edges_at(best.gain, best.rate_gain),
                best,
                constraints,
                evaluations,
            })
        }
        None => {
            let closest = closest.unwrap_or_else(|| {
                Metrics::failed(
                    k0,
                    l0,
                    false,
                    "no point of the box has a step response".into(),
                )
            });
            let violated = problem
                .constraints
                .iter()
                .filter(|c| !c.satisfied(&closest))
                .map(|c| c.name().to_string())
                .collect();
            let nearest = ctx.nearest.lock().map(|n| n.clone()).unwrap_or_default();
            let binding = bindings(problem, &closest, &nearest);
            Err(Error::Infeasible {
                closest_edges: problem.bounds.edges_at(closest.gain, closest.rate_gain),
                closest: Box::new(closest),
                violated,
                binding,
            })
        }
    }
}

/// [`search`] on the linear model with default settings.
pub fn tune_linear(problem: &Problem) -> Result<Outcome> {
    problem.validate_linear()?;
    search(problem, &Linear(problem), Settings::default(), None)
}
