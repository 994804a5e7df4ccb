//! Step-response metrics with python-control's definitions, independent of the time grid.
//!
//! The definitions are those of python-control's `step_info` (and MATLAB's `stepinfo`):
//! - **initial value** `y₀` ([`StepInfoOptions::initial`], MATLAB's `yinit`): the value before
//!   the step, 0 by default (python-control's only case);
//! - **rise time**: from the first time `y` reaches `y₀ + rise_limits.0 · (y∞ − y₀)` to the first
//!   time it reaches `y₀ + rise_limits.1 · (y∞ − y₀)` (default 10 % → 90 %);
//! - **settling time**: the last time `|y − y∞|` equals `settling_band · |y∞|` (default 2 %; the
//!   band is a fraction of `|y∞|` whatever `y₀`, as python-control's), measured from the first
//!   sample's instant (`t = 0` for a response);
//! - **settling min / max**: the extremes of `y` from the end of the rise on, together with `y∞`;
//! - **overshoot / undershoot**: the excess of the extreme beyond `y∞` (or back beyond `y₀`) in
//!   percent of `|y∞ − y₀|`; **peak** / **peak time**: the largest `|y|` and when it occurs;
//! - **steady-state value** `y∞`: the DC gain for a system, given for measured data.
//!
//! A sampled record whose final value is not known in advance (a simulation, a measurement) is
//! read by [`Sampled::record_step_info`]: `y∞` is the mean of its last part, and the record has
//! settled only when every sample of that part lies in the band; otherwise the answer is the
//! [`Tail`] — level, peak-to-peak amplitude and frequency of what it is still doing.
//!
//! python-control takes every instant at a sample, so its numbers move with the grid step.
//! Here crossings are interpolated between samples, and when an exact evaluator of `y(t)` is at
//! hand ([`StepModel`]) they are refined on it by a bracketing root-finder (Illinois), extrema by
//! a root of `y'(t)`: the metrics then hold to ~1e-12 whatever the grid, provided the grid
//! resolves the oscillations (every crossing must be bracketed by samples). On sampled data
//! crossings are linear and extrema parabolic interpolations.
//!
//! A response that is unstable, has no finite non-zero final value, never reaches the upper
//! rise limit, or has not settled by the end of the record is an error, never a number.

use crate::error::{Error, Result, finite};
use crate::modal::StepModel;
use crate::response::{TimeGrid, default_grid};

/// Step-response characteristics, named as python-control's `step_info` keys.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepInfo {
    /// Rise time between the two rise limits (s).
    pub rise_time: f64,
    /// Settling time into the band, from t = 0 (s).
    pub settling_time: f64,
    /// Minimum of `y` after the rise, and at most `y∞`.
    pub settling_min: f64,
    /// Maximum of `y` after the rise, and at least `y∞`.
    pub settling_max: f64,
    /// Overshoot (% of `|y∞|`).
    pub overshoot: f64,
    /// Undershoot below zero (% of `|y∞|`).
    pub undershoot: f64,
    /// Largest `|y|`.
    pub peak: f64,
    /// When the peak occurs (s). For a monotone response this is the end of the record.
    pub peak_time: f64,
    /// Final value `y∞`.
    pub steady_state_value: f64,
}

/// Definitions used by [`StepInfo`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfoOptions {
    /// Lower and upper rise limits as fractions of `y∞`, `0 ≤ lo < hi ≤ 1`.
    pub rise_limits: (f64, f64),
    /// Half-width of the settling band as a fraction of `|y∞|`, in (0, 1).
    pub settling_band: f64,
    /// The value before the step (MATLAB's `yinit`), in the output's unit; 0 for a response
    /// from rest.
    pub initial: f64,
}

impl Default for StepInfoOptions {
    fn default() -> Self {
        Self {
            rise_limits: (0.1, 0.9),
            settling_band: 0.02,
            initial: 0.0,
        }
    }
}

impl StepInfoOptions {
    /// Checks the limits.
    pub fn validate(&self) -> Result<()> {
        let (lo, hi) = self.rise_limits;
        finite(lo, "rise_limits.0")?;
        finite(hi, "rise_limits.1")?;
        finite(self.settling_band, "settling_band")?;
        finite(self.initial, "initial")?;
        if !(0.0..1.0).contains(&lo) {
            return Err(Error::OutOfRange {
                name: "rise_limits.0",
                value: lo,
                expected: "in [0, 1)",
            });
        }
        if !(hi > lo && hi <= 1.0) {
            return Err(Error::OutOfRange {
                name: "rise_limits.1",
                value: hi,
                expected: "in (rise_limits.0, 1]",
            });
        }
        if !(self.settling_band > 0.0 && self.settling_band < 1.0) {
            return Err(Error::OutOfRange {
                name: "settling_band",
                value: self.settling_band,
                expected: "in (0, 1)",
            });
        }
        Ok(())
    }
}

/// A sampled step response (a simulated or measured trace), optionally with the exact curve it
/// samples.
#[derive(Clone, Copy)]
pub struct Sampled<'a> {
    time: Times<'a>,
    y: &'a [f64],
    exact: Option<&'a StepModel>,
}

/// Sample instants: given, or `t0 + k·dt` on a uniform grid (no allocation, no validation
/// pass).
#[derive(Clone, Copy)]
enum Times<'a> {
    Given(&'a [f64]),
    Uniform { t0: f64, dt: f64 },
}

/// The last part of a sampled record: its level and what it is still doing.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Tail {
    /// Start of the part, s.
    pub from: f64,
    /// End of the part (the record's last instant), s.
    pub to: f64,
    /// Mean value over the part (trapezoid-free sample mean), in the output's unit.
    pub mean: f64,
    /// Smallest value (interpolated extremum), in the output's unit.
    pub min: f64,
    /// Largest value (interpolated extremum), in the output's unit.
    pub max: f64,
    /// `max − min`, in the output's unit.
    pub peak_to_peak: f64,
    /// Frequency of the oscillation, Hz: upward crossings of the mid-level `(max + min)/2`
    /// (each counted only after the record has been below `mid − 25 % of the peak-to-peak`), as
    /// (crossings − 1)/(time from the first to the last). `None` with fewer than two crossings.
    pub frequency: Option<f64>,
    /// Peak-to-peak amplitude of the part's second half over that of its first half: about 1
    /// for a limit cycle, above 1 for a growing oscillation.
    pub growth: f64,
}

/// A trace's values: at least 3, all finite.
fn check_values(y: &[f64]) -> Result<()> {
    if y.len() < 3 {
        return Err(Error::TooFewPoints {
            what: "step metrics",
            needed: 3,
            got: y.len(),
        });
    }
    if y.iter().any(|v| !v.is_finite()) {
        return Err(Error::NonFinite("response sample"));
    }
    Ok(())
}

impl<'a> Sampled<'a> {
    /// A sampled trace (instants strictly increasing, values finite).
    pub fn new(time: &'a [f64], y: &'a [f64]) -> Result<Self> {
        if time.len() != y.len() {
            return Err(Error::LengthMismatch {
                what: "time and output",
                left: time.len(),
                right: y.len(),
            });
        }
        check_values(y)?;
        if time.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite("response sample"));
        }
        if time.windows(2).any(|w| w[1] <= w[0]) {
            return Err(Error::OutOfRange {
                name: "time",
                value: f64::NAN,
                expected: "strictly increasing instants",
            });
        }
        Ok(Self {
            time: Times::Given(time),
            y,
            exact: None,
        })
    }

    /// A trace sampled by `model` at `k·grid.dt()`, as [`StepModel::sample`] returns it.
    pub fn on_grid(grid: &TimeGrid, y: &'a [f64], model: &'a StepModel) -> Result<Self> {
        if y.len() != grid.len() {
            return Err(Error::LengthMismatch {
                what: "grid and output",
                left: grid.len(),
                right: y.len(),
            });
        }
        check_values(y)?;
        Ok(Self {
            time: Times::Uniform {
                t0: 0.0,
                dt: grid.dt(),
            },
            y,
            exact: Some(model),
        })
    }

    /// Samples `y[k]` at `t0 + k·dt` (values finite, at least 3, `dt > 0`).
    pub fn uniform(t0: f64, dt: f64, y: &'a [f64]) -> Result<Self> {
        finite(t0, "t0")?;
        finite(dt, "dt")?;
        if dt <= 0.0 {
            return Err(Error::OutOfRange {
                name: "dt",
                value: dt,
                expected: "> 0 s",
            });
        }
        check_values(y)?;
        Ok(Self {
            time: Times::Uniform { t0, dt },
            y,
            exact: None,
        })
    }

    #[inline]
    fn t(&self, k: usize) -> f64 {
        match self.time {
            Times::Given(t) => t[k],
            Times::Uniform { t0, dt } => t0 + k as f64 * dt,
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.y.len()
    }

    /// Whether there are no samples (never, for a constructed trace).
    pub fn is_empty(&self) -> bool {
        self.y.is_empty()
    }

    /// A trace whose samples come from `model`, which refines every crossing and extremum.
    pub fn with_model(time: &'a [f64], y: &'a [f64], model: &'a StepModel) -> Result<Self> {
        let mut t = Self::new(time, y)?;
        t.exact = Some(model);
        Ok(t)
    }

    /// The first instant at which `sign·(y − level) ≥ 0`, interpolated (and refined), or `None`.
    pub fn first_reach(&self, level: f64, sign: f64) -> Option<f64> {
        let i = self.y.iter().position(|&v| sign * (v - level) >= 0.0)?;
        if i == 0 {
            return Some(self.t(0));
        }
        Some(self.crossing(i - 1, i, level))
    }

    /// The instant in `[t[i], t[j]]` where the curve equals `level`; the samples bracket it.
    fn crossing(&self, i: usize, j: usize, level: f64) -> f64 {
        let (ta, tb) = (self.t(i), self.t(j));
        let (ya, yb) = (self.y[i] - level, self.y[j] - level);
        let linear = if yb == ya {
            tb
        } else {
            ta + (tb - ta) * ya / (ya - yb)
        };
        match self.exact {
            Some(m) => {
                let f = |t: f64| m.value(t) - level;
                let (fa, fb) = (f(ta), f(tb));
                if fa == 0.0 {
                    ta
                } else if fb == 0.0 || fa.signum() == fb.signum() {
                    // Rounding at the samples: the exact curve touches the level at an end.
                    if fa.abs() < fb.abs() { ta } else { tb }
                } else {
                    illinois(f, ta, tb, fa, fb)
                }
            }
            None => linear,
        }
    }

    /// The extremum near interior sample `k` (a local maximum of `dir·y`), refined: `(t, y)`.
    fn extremum(&self, k: usize, dir: f64) -> (f64, f64) {
        let (t0, t1, t2) = (self.t(k - 1), self.t(k), self.t(k + 1));
        let (y0, y1, y2) = (self.y[k - 1], self.y[k], self.y[k + 1]);
        match self.exact {
            Some(m) => {
                let d = |t: f64| m.derivative(t);
                let (da, db) = (d(t0), d(t2));
                if da.signum() != db.signum() && da != 0.0 && db != 0.0 {
                    let t = illinois(d, t0, t2, da, db);
                    let v = m.value(t);
                    if dir * v >= dir * y1 {
                        return (t, v);
                    }
                }
                (t1, m.value(t1))
            }
            None => {
                // Vertex of the parabola through the three samples.
                let denom = (t0 - t1) * (t0 - t2) * (t1 - t2);
                let a = (t2 * (y1 - y0) + t1 * (y0 - y2) + t0 * (y2 - y1)) / denom;
                let b = (t2 * t2 * (y0 - y1) + t1 * t1 * (y2 - y0) + t0 * t0 * (y1 - y2)) / denom;
                if a == 0.0 || !a.is_finite() {
                    return (t1, y1);
                }
                let tv = -b / (2.0 * a);
                if !(t0..=t2).contains(&tv) {
                    return (t1, y1);
                }
                let c = y1 - a * t1 * t1 - b * t1;
                let yv = a * tv * tv + b * tv + c;
                if dir * yv >= dir * y1 {
                    (tv, yv)
                } else {
                    (t1, y1)
                }
            }
        }
    }

    /// Indices of the largest and smallest samples in `from..`.
    fn arg_extremes(&self, from: usize) -> (usize, usize) {
        self.arg_extremes_in(from, self.y.len())
    }

    /// Indices of the largest and smallest samples in `from..to` (non-empty).
    fn arg_extremes_in(&self, from: usize, to: usize) -> (usize, usize) {
        let (mut imax, mut imin) = (from, from);
        let (mut vmax, mut vmin) = (self.y[from], self.y[from]);
        for (k, &v) in self.y[..to].iter().enumerate().skip(from + 1) {
            if v > vmax {
                vmax = v;
                imax = k;
            } else if v < vmin {
                vmin = v;
                imin = k;
            }
        }
        (imax, imin)
    }

    /// The extremum of `dir·y` at sample `k`, refined when `k` is interior: `(t, y)`.
    fn refined(&self, k: usize, dir: f64) -> (f64, f64) {
        if k > 0 && k + 1 < self.y.len() {
            self.extremum(k, dir)
        } else if let Some(m) = self.exact {
            (self.t(k), m.value(self.t(k)))
        } else {
            (self.t(k), self.y[k])
        }
    }

    /// The rise between the fractions `limits` of the way from `y0` to `y_final`:
    /// `(t_lo, t_hi, i_hi)`, the two crossing instants and the first sample at or beyond the
    /// upper level; `None` when a level is never reached (or `y_final = y0`).
    pub fn rise(&self, y0: f64, y_final: f64, limits: (f64, f64)) -> Option<(f64, f64, usize)> {
        let d = y_final - y0;
        if d == 0.0 || !d.is_finite() {
            return None;
        }
        let sgn = d.signum();
        let (lo, hi) = limits;
        let t_lo = self.first_reach(y0 + lo * d, sgn)?;
        let level = y0 + hi * d;
        let i_hi = self.y.iter().position(|&v| sgn * (v - level) >= 0.0)?;
        let t_hi = if i_hi == 0 {
            self.t(0)
        } else {
            self.crossing(i_hi - 1, i_hi, level)
        };
        Some((t_lo, t_hi, i_hi))
    }

    /// Rise time between the fractions `limits` of the way from `y0` to `y_final`, s; `None`
    /// when a level is never reached.
    pub fn rise_time(&self, y0: f64, y_final: f64, limits: (f64, f64)) -> Option<f64> {
        self.rise(y0, y_final, limits).map(|(a, b, _)| b - a)
    }

    /// Step metrics against the final value `y_final`.
    pub fn step_info(&self, y_final: f64, opts: &StepInfoOptions) -> Result<StepInfo> {
        opts.validate()?;
        if !y_final.is_finite() {
            return Err(Error::NoSteadyState("the final value is infinite"));
        }
        if y_final == 0.0 {
            return Err(Error::NoSteadyState("the final value is zero"));
        }
        let y0 = opts.initial;
        if y_final == y0 {
            return Err(Error::NoSteadyState("the final value is the initial value"));
        }
        let step = y_final - y0;
        let sgn = step.signum();
        let n = self.y.len();
        let t_end = self.t(n - 1);
        let (t_lo, t_hi, i_hi) = self
            .rise(y0, y_final, opts.rise_limits)
            .ok_or(Error::NotSettled { t_end })?;

        let band = opts.settling_band * y_final.abs();
        let outside = self.y.iter().rposition(|&v| (v - y_final).abs() >= band);
        let settling_time = match outside {
            None => self.t(0),
            Some(k) if k + 1 == n => return Err(Error::NotSettled { t_end }),
            Some(k) => {
                let side = (self.y[k] - y_final).signum();
                self.crossing(k, k + 1, y_final + side * band)
            }
        } - self.t(0);

        // After the rise: the extremes of the samples from i_hi on, and the value at t_hi.
        let (amax, amin) = self.arg_extremes(i_hi);
        let at_hi = y0 + opts.rise_limits.1 * step;
        let after_max = self.refined(amax, 1.0).1.max(at_hi);
        let after_min = self.refined(amin, -1.0).1.min(at_hi);
        let settling_max = after_max.max(y_final);
        let settling_min = after_min.min(y_final);

        // Over the whole record: the samples before the rise, then those after.
        let (mut gmax, mut gmin) = (amax, amin);
        if i_hi > 0 {
            let (bmax, bmin) = self.arg_extremes_in(0, i_hi);
            if self.y[bmax] > self.y[gmax] {
                gmax = bmax;
            }
            if self.y[bmin] < self.y[gmin] {
                gmin = bmin;
            }
        }
        let (t_max, y_max) = self.refined(gmax, 1.0);
        let (t_min, y_min) = self.refined(gmin, -1.0);
        let (y_os, y_us) = if sgn > 0.0 {
            (y_max, y_min)
        } else {
            (y_min, y_max)
        };
        let overshoot = if sgn * (y_os - y_final) > 0.0 {
            100.0 * (sgn * (y_os - y_final)) / step.abs()
        } else {
            0.0
        };
        let undershoot = if sgn * (y_us - y0) < 0.0 {
            100.0 * (sgn * (y_us - y0)).abs() / step.abs()
        } else {
            0.0
        };
        let (peak_time, peak) = if y_max.abs() >= y_min.abs() {
            (t_max, y_max.abs())
        } else {
            (t_min, y_min.abs())
        };

        Ok(StepInfo {
            rise_time: t_hi - t_lo,
            settling_time,
            settling_min,
            settling_max,
            overshoot,
            undershoot,
            peak,
            peak_time,
            steady_state_value: y_final,
        })
    }
}

/// What a record's step metrics are: settled (python-control's metrics) or still moving.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum RecordStep {
    /// Every sample of the final part lies in the band around its mean.
    Settled {
        /// The metrics against that mean.
        info: StepInfo,
        /// The last part of the record.
        tail: Tail,
    },
    /// Some sample of the final part lies outside the band: no final value, no settling time.
    NotSettled {
        /// Mean of the final part, in the output's unit (a level, not a final value).
        mean: f64,
        /// The last part of the record: its oscillation.
        tail: Tail,
    },
}

impl Sampled<'_> {
    /// The last `fraction` (in (0, 1]) of the record, at least 3 samples: see [`Tail`].
    pub fn tail(&self, fraction: f64) -> Tail {
        let n = self.y.len();
        let m = ((n as f64 * fraction) as usize).clamp(3.min(n), n);
        self.tail_from(n - m)
    }

    fn tail_from(&self, from: usize) -> Tail {
        let n = self.y.len();
        let ys = &self.y[from..];
        let mean = ys.iter().sum::<f64>() / ys.len() as f64;
        let (imax, imin) = self.arg_extremes(from);
        let max = self.refined(imax, 1.0).1.max(self.y[imax]);
        let min = self.refined(imin, -1.0).1.min(self.y[imin]);
        let pp = max - min;
        let (mid, h) = (0.5 * (max + min), 0.25 * pp);
        let (mut armed, mut count) = (false, 0usize);
        let (mut first, mut last) = (0.0, 0.0);
        for k in from..n {
            let v = self.y[k];
            if v < mid - h {
                armed = true;
            } else if armed && v >= mid {
                // y[k − 1] < mid: below mid − h, or armed and not yet at mid.
                let tc = self.crossing(k - 1, k, mid);
                if count == 0 {
                    first = tc;
                }
                last = tc;
                count += 1;
                armed = false;
            }
        }
        let frequency = (count >= 2 && last > first).then(|| (count - 1) as f64 / (last - first));
        let half = from + (n - from) / 2;
        let spread = |a: usize, b: usize| {
            let (lo, hi) = self.y[a..b]
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                    (l.min(v), h.max(v))
                });
            hi - lo
        };
        let (p1, p2) = (spread(from, half.max(from + 1)), spread(half, n));
        Tail {
            from: self.t(from),
            to: self.t(n - 1),
            mean,
            min,
            max,
            peak_to_peak: pp,
            frequency,
            growth: if p1 > 0.0 {
                p2 / p1
            } else if p2 > 0.0 {
                f64::MAX
            } else {
                1.0
            },
        }
    }

    /// Step metrics of a record whose final value is not known beforehand: `y∞` is the mean
    /// of its last `final_fraction` (in (0, 1]; at least one sample), and the record has settled
    /// when every sample of that part lies strictly inside the band `± settling_band · |y∞|`.
    /// python-control asks that only of the last sample, so that a limit cycle which happens
    /// to end near its mean reads as settled; here it reads as
    /// [`RecordStep::NotSettled`], with the [`Tail`] over the last `tail_fraction` (in (0, 1]).
    pub fn record_step_info(
        &self,
        opts: &StepInfoOptions,
        final_fraction: f64,
        tail_fraction: f64,
    ) -> Result<RecordStep> {
        for (v, name) in [
            (final_fraction, "final_fraction"),
            (tail_fraction, "tail_fraction"),
        ] {
            if !(v > 0.0 && v <= 1.0) {
                return Err(Error::OutOfRange {
                    name,
                    value: v,
                    expected: "in (0, 1]",
                });
            }
        }
        let n = self.y.len() as f64;
        self.record_step_info_in(
            opts,
            (n * final_fraction) as usize,
            (n * tail_fraction) as usize,
        )
    }

    /// [`Sampled::record_step_info`] with the final part and the tail given as sample counts
    /// (each at least 1 and at most the record; the tail at least 3).
    pub fn record_step_info_in(
        &self,
        opts: &StepInfoOptions,
        final_samples: usize,
        tail_samples: usize,
    ) -> Result<RecordStep> {
        opts.validate()?;
        let n = self.y.len();
        let m = final_samples.clamp(1, n);
        let fin = &self.y[n - m..];
        let y_final = fin.iter().sum::<f64>() / m as f64;
        let band = opts.settling_band * y_final.abs();
        let tail = self.tail_from(n - tail_samples.clamp(3, n));
        if fin.iter().any(|&v| (v - y_final).abs() >= band) {
            return Ok(RecordStep::NotSettled {
                mean: y_final,
                tail,
            });
        }
        Ok(RecordStep::Settled {
            info: self.step_info(y_final, opts)?,
            tail,
        })
    }
}

/// Root of `f` in `[a, b]` with `f(a)`, `f(b)` of opposite signs, by the Illinois variant of
/// regula falsi (superlinear, never leaves the bracket).
fn illinois(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64, mut fa: f64, mut fb: f64) -> f64 {
    let mut side = 0i8;
    let mut c = b;
    for _ in 0..200 {
        c = (a * fb - b * fa) / (fb - fa);
        if !(c > a.min(b) && c < a.max(b)) {
            c = 0.5 * (a + b);
        }
        let fc = f(c);
        if fc == 0.0 {
            return c;
        }
        if fc.signum() == fb.signum() {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
        if (b - a).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs()) {
            break;
        }
    }
    c
}

/// Checks that a model has a usable step response: stable, with a finite non-zero final value.
pub fn check_settles(model: &StepModel) -> Result<f64> {
    for p in model.poles() {
        if p.norm() == 0.0 {
            if model.dc_gain().is_infinite() {
                return Err(Error::NoSteadyState("the system has a pole at the origin"));
            }
            // A pole at the origin cancelled by a zero there leaves the response bounded.
            continue;
        }
        // Poles on (or within rounding of) the imaginary axis are not stable.
        if p.re > -1e-12 * p.norm() {
            return Err(Error::Unstable { re: p.re, im: p.im });
        }
    }
    let dc = model.dc_gain();
    if dc == 0.0 {
        return Err(Error::NoSteadyState("the DC gain is zero"));
    }
    Ok(dc)
}

/// Exact step metrics of `model` on `grid` (see the module documentation).
pub fn step_info_on(
    model: &StepModel,
    grid: &TimeGrid,
    opts: &StepInfoOptions,
) -> Result<StepInfo> {
    let yf = check_settles(model)?;
    let y = model.sample(grid.dt(), grid.len());
    Sampled::on_grid(grid, &y, model)?.step_info(yf, opts)
}

/// Exact step metrics of a proper transfer function on its [`default_grid`].
pub fn step_info(tf: &crate::TransferFunction, opts: &StepInfoOptions) -> Result<StepInfo> {
    let model = StepModel::new(tf)?;
    check_settles(&model)?;
    let grid = default_grid(&model)?;
    step_info_on(&model, &grid, opts)
}

/// Step metrics of sampled data (e.g. a measured or simulated record) against `y_final`.
pub fn step_info_from_samples(
    time: &[f64],
    y: &[f64],
    y_final: f64,
    opts: &StepInfoOptions,
) -> Result<StepInfo> {
    Sampled::new(time, y)?.step_info(y_final, opts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TransferFunction;

    #[test]
    fn illinois_finds_root() {
        let r = illinois(|x| x * x - 2.0, 0.0, 2.0, -2.0, 2.0);
        assert!((r - 2.0_f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn first_order_rise_and_settling() {
        // 1/(τs+1): rise 10-90 % = τ ln 9, settling (2 %) = τ ln 50
        let tau = 0.2;
        let tf = TransferFunction::from_descending(&[1.0], &[tau, 1.0]).unwrap();
        let info = step_info(&tf, &StepInfoOptions::default()).unwrap();
        assert!((info.rise_time - tau * 9.0_f64.ln()).abs() < 1e-12);
        assert!((info.settling_time - tau * 50.0_f64.ln()).abs() < 1e-12);
        assert_eq!(info.overshoot, 0.0);
        assert_eq!(info.undershoot, 0.0);
    }

    #[test]
    fn initial_value_as_matlab_yinit() {
        // y0 + (y∞ − y0)(1 − e^{−t/τ}) sampled from t0: the rise between fractions of the step
        // is τ ln 9 whatever y0; the band (2 % of |y∞|) is left when
        // |y∞ − y0|·e^{−t/τ} = 0.02·|y∞|, measured from t0.
        let (tau, y0, yf, t0, dt) = (0.2, 0.45, 2.7, 0.1, 1e-4);
        let y: Vec<f64> = (0..20_000)
            .map(|k| y0 + (yf - y0) * (1.0 - (-(k as f64 * dt) / tau).exp()))
            .collect();
        let opts = StepInfoOptions {
            initial: y0,
            ..StepInfoOptions::default()
        };
        let info = Sampled::uniform(t0, dt, &y)
            .unwrap()
            .step_info(yf, &opts)
            .unwrap();
        assert!((info.rise_time - tau * 9f64.ln()).abs() < 1e-6, "{info:?}");
        let want = tau * ((yf - y0) / (0.02 * yf)).ln();
        assert!((info.settling_time - want).abs() < 1e-6, "{info:?}");
        assert_eq!(info.overshoot, 0.0);
        // Overshoot in % of the step (not of y∞): a peak 0.225 above y∞ is 10 % of 2.25.
        let mut y2 = y.clone();
        y2[5_000] = yf + 0.225;
        let info = Sampled::uniform(t0, dt, &y2)
            .unwrap()
            .step_info(yf, &opts)
            .unwrap();
        // (The peak is the vertex of the parabola through the spike and its neighbours, a
        // hair above the sample.)
        assert!((info.overshoot - 10.0).abs() < 1e-5, "{info:?}");
    }

    #[test]
    fn record_of_a_growing_oscillation() {
        // y = 1 + A e^{σt} sin(ωt) on [0, T], T a whole number of periods: not settled; over the
        // last quarter the largest value is at the last maximum (ωt = π − atan(ω/σ) + 2πm), the
        // smallest at the last minimum (one half-period later, −), the mid-level crossings one
        // period apart, and the second half's swing e^{σT/8}-ish larger than the first's.
        let (a, sigma, f) = (0.1, 0.3, 5.0);
        let w = 2.0 * core::f64::consts::PI * f;
        let (periods, dt) = (40.0, 1e-4);
        let t_end = periods / f;
        let n = (t_end / dt).round() as usize + 1;
        let y: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                1.0 + a * (sigma * t).exp() * (w * t).sin()
            })
            .collect();
        let tr = Sampled::uniform(0.0, dt, &y).unwrap();
        let RecordStep::NotSettled { tail, mean } = tr
            .record_step_info(&StepInfoOptions::default(), 0.05, 0.25)
            .unwrap()
        else {
            panic!("a growing oscillation read as settled")
        };
        assert!((mean - 1.0).abs() < 0.05, "{mean}");
        let phi = core::f64::consts::PI - (w / sigma).atan();
        let t_max = (phi + 2.0 * core::f64::consts::PI * (periods - 1.0)) / w;
        let t_min = t_max + core::f64::consts::PI / w;
        let g = |t: f64| 1.0 + a * (sigma * t).exp() * (w * t).sin();
        let want_pp = g(t_max) - g(t_min);
        assert!(
            (tail.peak_to_peak - want_pp).abs() < 1e-6 * want_pp,
            "{} vs {want_pp}",
            tail.peak_to_peak
        );
        let fr = tail.frequency.unwrap();
        assert!((fr - f).abs() < 0.01 * f, "{fr}");
        assert!(tail.growth > 1.05, "{tail:?}");
        // The same sinusoid without growth is a limit cycle: 2A peak-to-peak, growth 1.
        let y: Vec<f64> = (0..n)
            .map(|k| 1.0 + a * (w * k as f64 * dt).sin())
            .collect();
        let tail = Sampled::uniform(0.0, dt, &y).unwrap().tail(0.25);
        assert!((tail.peak_to_peak - 2.0 * a).abs() < 1e-9, "{tail:?}");
        assert!((tail.frequency.unwrap() - f).abs() < 1e-6 * f, "{tail:?}");
        assert!((tail.growth - 1.0).abs() < 1e-6, "{tail:?}");
    }

    #[test]
    fn record_that_settles_matches_step_info() {
        // A first-order record: the final part's mean is y∞ to e^{−19}, so the metrics are
        // python-control's against 1 (rise τ ln 9, settling τ ln 50).
        let (tau, dt) = (0.5, 1e-4);
        let y: Vec<f64> = (0..100_001)
            .map(|k| 1.0 - (-(k as f64 * dt) / tau).exp())
            .collect();
        let RecordStep::Settled { info, .. } = Sampled::uniform(0.0, dt, &y)
            .unwrap()
            .record_step_info(&StepInfoOptions::default(), 0.05, 0.25)
            .unwrap()
        else {
            panic!("not settled")
        };
        assert!((info.rise_time - tau * 9f64.ln()).abs() < 1e-6);
        assert!((info.settling_time - tau * 50f64.ln()).abs() < 1e-6);
        assert!(Sampled::uniform(0.0, 0.0, &y).is_err());
        assert!(
            Sampled::uniform(0.0, dt, &y)
                .unwrap()
                .record_step_info(&StepInfoOptions::default(), 0.0, 0.25)
                .is_err()
        );
    }

    #[test]
    fn errors() {
        let unstable = TransferFunction::from_descending(&[1.0], &[1.0, -1.0]).unwrap();
        assert!(matches!(
            step_info(&unstable, &StepInfoOptions::default()),
            Err(Error::Unstable { .. })
        ));
        let integ = TransferFunction::from_descending(&[1.0], &[1.0, 1.0, 0.0]).unwrap();
        assert!(matches!(
            step_info(&integ, &StepInfoOptions::default()),
            Err(Error::NoSteadyState(_))
        ));
        let marginal = TransferFunction::from_descending(&[1.0], &[1.0, 0.0, 1.0]).unwrap();
        assert!(matches!(
            step_info(&marginal, &StepInfoOptions::default()),
            Err(Error::Unstable { .. })
        ));
        let bad = StepInfoOptions {
            rise_limits: (0.9, 0.1),
            ..Default::default()
        };
        assert!(bad.validate().is_err());
        // Not settled at the end of the record.
        let t: Vec<f64> = (0..10).map(|k| k as f64).collect();
        let y: Vec<f64> = t.iter().map(|&t| t / 10.0).collect();
        assert!(matches!(
            step_info_from_samples(&t, &y, 1.0, &StepInfoOptions::default()),
            Err(Error::NotSettled { .. })
        ));
    }
}
