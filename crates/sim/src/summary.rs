//! The summary of a run: the numbers the thesis reads off its oscilloscope plots.
//!
//! Computed from the force at every integrator step ([`ForceRecord`]), whatever
//! `record_interval` the trace is recorded at, by `piezogrip-lti`'s step metrics (python-control's
//! `step_info` definitions, [`Sampled::record_step_info`]) on the force in newtons, with the force
//! just before the step as the initial value (MATLAB's `yinit`):
//! - `final_force`: mean force over the last 5 % of the run (a level, not a final value, when the
//!   run has not settled);
//! - `settled`: every sample of those last 5 % lies inside `final ± 2 %·|final|`; otherwise
//!   `oscillation` gives the last quarter's peak-to-peak amplitude and frequency, and the rise,
//!   overshoot and settling time are `None`;
//! - `overshoot`: `(peak − final)/|final − initial| · 100` (%), 0 if the peak does not exceed
//!   the final value; `initial` is the force at the step;
//! - `rise_time`: from the first crossing of `initial + 10 %·Δ` to the first crossing of
//!   `initial + 90 %·Δ` (Δ = final − initial), interpolated between steps;
//! - `settling_time`: from the step to the last time the force is outside `final ± 2 %·|final|`;
//! - `rise_time_to_setpoint`: the same 10–90 % rise, but of the commanded step `initial →
//!   setpoint` rather than of the step to the final sample (closed loop only). The two agree for
//!   a loop without steady-state error; they differ while the self-locking drive is still
//!   creeping toward the setpoint at the end of the record, where the final sample depends on
//!   the record's length and the commanded step does not;
//! - `status`: [`Status::NoContact`] when the force never exceeds [`IMPACT_THRESHOLD`] (no step
//!   metric then), [`Status::NotApplicable`] when there is no step: the commanded step (or, in
//!   open loop, the final force) is within [`MIN_STEP`] of the initial force (a constant
//!   reference, a grasp that ends released);
//! - `max_dip`: the largest fall of the force below its running maximum after the step, N — 0
//!   for a monotonically increasing response (§4.1, Test 2's "monotonically increasing");
//! - `impacts` / `contact_losses`: transitions into contact (force above 20 mN) and out of it;
//! - `max_motor_current`: the largest |armature current| (A) at any step.

use piezogrip_lti::{RecordStep, Sampled, StepInfo, StepInfoOptions, Tail};
use serde::Serialize;

/// Contact force above which a touch counts as an impact, N.
pub const IMPACT_THRESHOLD: f64 = 0.02;

/// Smallest step (commanded, or in open loop achieved) the step metrics are read on, N: the
/// contact threshold, the summary's force resolution.
pub const MIN_STEP: f64 = IMPACT_THRESHOLD;

/// Part of the run whose mean is the final force, and which must lie in the band.
pub const FINAL_FRACTION: f64 = 0.05;

/// Part of the run (after the step) whose oscillation an unsettled summary reports.
pub const TAIL_FRACTION: f64 = 0.25;

/// The summary's step-metric definitions: 10–90 % rise, 2 % band (python-control's defaults).
pub fn default_options() -> StepInfoOptions {
    StepInfoOptions::default()
}

/// What the step metrics of a run could say.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The force settled: the metrics are those of python-control's `step_info`.
    Settled,
    /// The force is still moving at the end (a limit cycle, a growing oscillation, a drift).
    NotSettled,
    /// The jaw never touched the object (force never above [`IMPACT_THRESHOLD`]).
    NoContact,
    /// There is no step to measure (constant reference, or the force ends where it started).
    NotApplicable,
}

/// The contact force at every integrator step: sample `k` at `k·dt`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ForceRecord {
    /// Integrator step, s.
    pub dt: f64,
    /// Contact force, N.
    pub force: Vec<f64>,
}

/// The step metrics of a run, as every consumer (summary, tuner, experiments) reads them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepMetrics {
    /// Settled: python-control's metrics (settling time from the step).
    Settled(StepInfo),
    /// Not settled: the mean of the final part and the last quarter's oscillation.
    NotSettled {
        /// Mean of the final 5 %, N.
        mean: f64,
        /// The oscillation.
        tail: Tail,
    },
    /// The force never exceeded the contact threshold.
    NoContact,
    /// No step to measure; why.
    NotApplicable(&'static str),
}

impl ForceRecord {
    /// With room for `steps + 1` samples.
    pub fn with_capacity(dt: f64, steps: usize) -> Self {
        Self {
            dt,
            force: Vec::with_capacity(steps + 1),
        }
    }

    /// Index of the last sample before `step_time` (the initial force), or 0.
    fn pre_step(&self, step_time: f64) -> usize {
        let n = self.force.len();
        // First k with k·dt ≥ step_time, as a search over the instants.
        let mut lo = 0usize;
        let mut hi = n;
        while lo < hi {
            let mid = (lo + hi) / 2;
            if (mid as f64 * self.dt) < step_time {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        lo.min(n.saturating_sub(1)).saturating_sub(1)
    }

    /// The record from the sample before the step on, as a uniform lti trace.
    fn after(&self, step_time: f64) -> Option<(Sampled<'_>, f64)> {
        let k0 = self.pre_step(step_time);
        let t = Sampled::uniform(k0 as f64 * self.dt, self.dt, &self.force[k0..]).ok()?;
        Some((t, self.force[k0]))
    }

    /// The force just before `step_time`, N.
    pub fn initial(&self, step_time: f64) -> f64 {
        self.force
            .get(self.pre_step(step_time))
            .copied()
            .unwrap_or(0.0)
    }

    /// Mean of the last 5 % of the run, N.
    pub fn final_force(&self) -> f64 {
        let n = self.force.len();
        if n == 0 {
            return 0.0;
        }
        let m = ((n as f64 * FINAL_FRACTION) as usize).max(1);
        self.force[n - m..].iter().sum::<f64>() / m as f64
    }

    /// Step metrics of the force after `step_time` under `opts`'s rise limits and settling band
    /// (its `initial` is replaced by the force at the step), toward `setpoint` (N, closed loop)
    /// or, in open loop, toward wherever the force ends.
    pub fn step_metrics(
        &self,
        step_time: f64,
        setpoint: Option<f64>,
        opts: &StepInfoOptions,
    ) -> StepMetrics {
        let peak = self.force.iter().fold(f64::NEG_INFINITY, |m, &x| m.max(x));
        if peak <= IMPACT_THRESHOLD {
            return StepMetrics::NoContact;
        }
        let Some((trace, initial)) = self.after(step_time) else {
            return StepMetrics::NotApplicable("fewer than 3 steps after the step");
        };
        if setpoint.is_some_and(|sp| (sp - initial).abs() <= MIN_STEP) {
            return StepMetrics::NotApplicable("the commanded step is zero");
        }
        if (self.final_force() - initial).abs() <= MIN_STEP {
            return StepMetrics::NotApplicable("the force ends where it started");
        }
        let o = StepInfoOptions { initial, ..*opts };
        let n = self.force.len() as f64;
        let (fin, tail) = (
            ((n * FINAL_FRACTION) as usize).max(1),
            (n * TAIL_FRACTION) as usize,
        );
        match trace.record_step_info_in(&o, fin, tail) {
            Ok(RecordStep::Settled { mut info, .. }) => {
                info.settling_time += trace_t0(self, step_time) - step_time;
                StepMetrics::Settled(info)
            }
            Ok(RecordStep::NotSettled { mean, tail }) => StepMetrics::NotSettled { mean, tail },
            Err(_) => StepMetrics::NotApplicable("the force never crosses the rise limits"),
        }
    }

    /// Rise time between the fractions `lo` and `hi` of the way from the force at `step_time`
    /// to `target` (N), s; `None` when a level is never reached.
    pub fn rise_between(&self, step_time: f64, target: f64, lo: f64, hi: f64) -> Option<f64> {
        StepInfoOptions {
            rise_limits: (lo, hi),
            ..default_options()
        }
        .validate()
        .ok()?;
        let (trace, initial) = self.after(step_time)?;
        trace.rise_time(initial, target, (lo, hi))
    }
}

/// The instant of the record's first sample used for a step at `step_time`, s.
fn trace_t0(r: &ForceRecord, step_time: f64) -> f64 {
    r.pre_step(step_time) as f64 * r.dt
}

/// What a run achieved.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// The force asked for, N (reference at the end / 22 mV/N); `None` in open loop.
    pub setpoint: Option<f64>,
    /// Largest force after the step, N.
    pub peak_force: f64,
    /// Overshoot beyond the final force, % of the step; `None` unless settled.
    pub overshoot: Option<f64>,
    /// 10–90 % rise time, s; `None` unless settled.
    pub rise_time: Option<f64>,
    /// 10–90 % rise time of the commanded step (initial force → setpoint), s.
    pub rise_time_to_setpoint: Option<f64>,
    /// Largest fall of the force below its running maximum after the step, N.
    pub max_dip: f64,
    /// 2 % settling time from the step, s; `None` unless settled.
    pub settling_time: Option<f64>,
    /// Final force: mean over the last 5 % of the run, N (a level only, when not settled).
    pub final_force: f64,
    /// Number of impacts (entries into contact).
    pub impacts: u32,
    /// Number of contact losses.
    pub contact_losses: u32,
    /// Largest |motor current|, A.
    pub max_motor_current: f64,
    /// What the step metrics say.
    pub status: Status,
    /// Whether the force settled (`status == settled`).
    pub settled: bool,
    /// When not settled: the last quarter's level, peak-to-peak amplitude (N) and frequency (Hz).
    pub oscillation: Option<Tail>,
}

impl Summary {
    /// Computes the summary of `record` for a step at `step_time` (s) toward `setpoint` (N),
    /// with the event counts and peak current gathered at every step.
    pub fn from_record(
        record: &ForceRecord,
        step_time: f64,
        setpoint: Option<f64>,
        impacts: u32,
        contact_losses: u32,
        max_motor_current: f64,
    ) -> Self {
        let f = &record.force;
        let mut s = Self {
            setpoint,
            peak_force: 0.0,
            overshoot: None,
            rise_time: None,
            rise_time_to_setpoint: None,
            max_dip: 0.0,
            settling_time: None,
            final_force: 0.0,
            impacts,
            contact_losses,
            max_motor_current,
            status: Status::NotApplicable,
            settled: false,
            oscillation: None,
        };
        if f.len() < 3 {
            return s;
        }
        let start = (record.pre_step(step_time) + usize::from(step_time > 0.0)).min(f.len() - 1);
        s.final_force = record.final_force();
        s.peak_force = f[start..].iter().fold(f64::NEG_INFINITY, |m, &x| m.max(x));
        let mut running = f64::NEG_INFINITY;
        for &x in &f[start..] {
            running = running.max(x);
            s.max_dip = s.max_dip.max(running - x);
        }
        let opts = default_options();
        s.status = match record.step_metrics(step_time, setpoint, &opts) {
            StepMetrics::Settled(info) => {
                s.rise_time = Some(info.rise_time);
                s.overshoot = Some(info.overshoot);
                s.settling_time = Some(info.settling_time);
                s.settled = true;
                Status::Settled
            }
            StepMetrics::NotSettled { tail, .. } => {
                s.oscillation = Some(tail);
                Status::NotSettled
            }
            StepMetrics::NoContact => return s.with_status(Status::NoContact),
            StepMetrics::NotApplicable(_) => Status::NotApplicable,
        };
        s.rise_time_to_setpoint = setpoint.and_then(|sp| {
            let initial = record.initial(step_time);
            if (sp - initial).abs() <= MIN_STEP {
                return None;
            }
            record.rise_between(step_time, sp, opts.rise_limits.0, opts.rise_limits.1)
        });
        s
    }

    fn with_status(mut self, status: Status) -> Self {
        self.status = status;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    const DT: f64 = 1e-3;

    fn record(f: impl Fn(f64) -> f64) -> ForceRecord {
        ForceRecord {
            dt: DT,
            force: (0..=10_000).map(|k| f(k as f64 * DT)).collect(),
        }
    }

    fn summary(r: &ForceRecord, setpoint: Option<f64>) -> Summary {
        Summary::from_record(r, 0.0, setpoint, 0, 0, 0.0)
    }

    #[test]
    fn rise_between_fractions_of_a_first_order_step() {
        // 1 − e^{−t/τ} crosses the fraction p at −τ ln(1 − p).
        let tau = 0.5;
        let r = record(|t| 1.0 - (-t / tau).exp());
        let at = |p: f64| -tau * (1.0 - p).ln();
        for (lo, hi) in [(0.1, 0.9), (0.05, 0.95), (0.0, 0.9)] {
            let rise = r.rise_between(0.0, 1.0, lo, hi).unwrap();
            let want = at(hi) - if lo == 0.0 { 0.0 } else { at(lo) };
            assert!((rise - want).abs() < 2e-3, "{lo}–{hi}: {rise} vs {want}");
        }
        assert_eq!(r.rise_between(0.0, 2.0, 0.1, 0.9), None);
        assert_eq!(r.rise_between(0.0, 1.0, 0.9, 0.1), None);
    }

    #[test]
    fn settling_band_of_a_first_order_step() {
        // 1 − e^{−t/τ} leaves the band ±b around 1 for the last time at τ ln(1/b).
        let tau = 0.5;
        let r = record(|t| 1.0 - (-t / tau).exp());
        for b in [0.02, 0.05, 0.10] {
            let opts = StepInfoOptions {
                settling_band: b,
                ..StepInfoOptions::default()
            };
            let StepMetrics::Settled(info) = r.step_metrics(0.0, None, &opts) else {
                panic!("not settled")
            };
            let want = tau * (1.0 / b).ln();
            assert!((info.settling_time - want).abs() < 2e-3, "{b}: {info:?}");
        }
        // Measured from a later step time.
        let opts = StepInfoOptions {
            settling_band: 0.05,
            ..StepInfoOptions::default()
        };
        let StepMetrics::Settled(info) = r.step_metrics(0.5, None, &opts) else {
            panic!("not settled")
        };
        assert!((info.settling_time - (tau * 20f64.ln() - 0.5)).abs() < 2e-3);
    }

    #[test]
    fn first_order_metrics() {
        // 1 − e^{−t/τ}: rise τ ln 9, settling τ ln 50 (python-control's definitions).
        let tau = 0.5;
        let s = summary(&record(|t| 1.0 - (-t / tau).exp()), Some(1.0));
        assert_eq!(s.status, Status::Settled);
        assert!(s.settled && s.oscillation.is_none());
        assert!((s.rise_time.unwrap() - tau * 9f64.ln()).abs() < 2e-3);
        assert!((s.settling_time.unwrap() - tau * 50f64.ln()).abs() < 2e-3);
        assert!(s.overshoot.unwrap() < 1e-3);
        assert_eq!(s.max_dip, 0.0);
        // Setpoint 1 is the final value (to e^{−20}): the two rise times agree.
        assert!((s.rise_time_to_setpoint.unwrap() - tau * 9f64.ln()).abs() < 2e-3);
    }

    #[test]
    fn step_from_an_initial_force() {
        // 0.45 + 2.25·(1 − e^{−(t−0.1)/τ}) after a step at 0.1 s: the rise and settling of the
        // step relative to its initial value (MATLAB's yinit); the band is 2 % of the final
        // force, left for the last time when 2.25·e^{−(t−0.1)/τ} = 0.02·2.7.
        let tau = 0.2;
        let r = record(|t| {
            if t < 0.1 {
                0.45
            } else {
                0.45 + 2.25 * (1.0 - (-(t - 0.1) / tau).exp())
            }
        });
        let s = Summary::from_record(&r, 0.1, Some(2.7), 0, 0, 0.0);
        assert!(
            (s.rise_time.unwrap() - tau * 9f64.ln()).abs() < 2e-3,
            "{s:?}"
        );
        let want = tau * (2.25 / (0.02 * 2.7f64)).ln();
        assert!((s.settling_time.unwrap() - want).abs() < 2e-3, "{s:?}");
    }

    #[test]
    fn dip_and_rise_to_setpoint() {
        // A rise to 0.8 that falls back to 0.7, toward a setpoint of 1: a dip of 0.1, and the
        // commanded step's 90 % is never reached.
        let s = summary(
            &record(|t| {
                if t < 5.0 {
                    0.8 * t / 5.0
                } else {
                    0.8 - 0.02 * (t - 5.0)
                }
            }),
            Some(1.0),
        );
        assert!((s.max_dip - 0.1).abs() < 1e-9, "{}", s.max_dip);
        assert_eq!(s.rise_time_to_setpoint, None);
    }

    #[test]
    fn second_order_overshoot() {
        // ζ = 0.3: overshoot e^{−πζ/√(1−ζ²)} = 37.23 %.
        let (z, w): (f64, f64) = (0.3, 10.0);
        let wd = w * (1.0 - z * z).sqrt();
        let y = |t: f64| {
            1.0 - (-z * w * t).exp() * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin())
        };
        let s = summary(&record(y), Some(1.0));
        let want = 100.0 * (-core::f64::consts::PI * z / (1.0 - z * z).sqrt()).exp();
        assert!(
            (s.overshoot.unwrap() - want).abs() < 0.05,
            "{:?}",
            s.overshoot
        );
    }

    #[test]
    fn a_limit_cycle_is_not_settled() {
        // 3 + 3 sin(2π·8 t) after a rise: mean 3 N, 6 N peak-to-peak at 8 Hz, and no rise,
        // overshoot or settling time.
        let r = record(|t| 3.0 * (1.0 - (-t / 0.05).exp()) + 3.0 * (16.0 * PI * t).sin());
        let s = summary(&r, Some(2.7));
        assert_eq!(s.status, Status::NotSettled);
        assert!(!s.settled);
        assert_eq!(
            (s.rise_time, s.overshoot, s.settling_time),
            (None, None, None)
        );
        let o = s.oscillation.unwrap();
        assert!((o.peak_to_peak - 6.0).abs() < 1e-3, "{o:?}");
        assert!((o.frequency.unwrap() - 8.0).abs() < 1e-3, "{o:?}");
        assert!((o.growth - 1.0).abs() < 1e-3, "{o:?}");
    }

    #[test]
    fn no_contact_and_no_step() {
        // Never above the contact threshold: no contact, no metric.
        let s = summary(&record(|t| 0.01 * t / 10.0), Some(2.7));
        assert_eq!(s.status, Status::NoContact);
        assert!(!s.settled);
        assert_eq!(
            (s.rise_time, s.settling_time, s.overshoot),
            (None, None, None)
        );
        assert_eq!(s.rise_time_to_setpoint, None);
        // A constant reference held from contact: nothing to measure.
        let s = summary(&record(|t| 2.0 + 1e-4 * (40.0 * t).sin()), Some(2.0));
        assert_eq!(s.status, Status::NotApplicable);
        assert_eq!(
            (s.rise_time, s.settling_time, s.overshoot),
            (None, None, None)
        );
        assert_eq!(s.rise_time_to_setpoint, None);
    }
}
