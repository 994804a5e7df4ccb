//! Each request's time and work budget (issue 16, item 7).
//!
//! Before a request does its work it estimates what the work would cost — in seconds of one
//! core of a release build, from the per-unit costs below, which the crate's criterion bench
//! (`cargo bench -p piezogrip-dashboard --bench budget`) measures — and a request whose estimate
//! is above [`Limits::budget_seconds`] is refused with HTTP 422 `over_budget`, naming the
//! estimate, the limit and the parameter that sets the cost. The estimate errs high; it is a
//! refusal in advance, not a measurement.
//!
//! What is admitted then runs on tokio's blocking pool under a [`Deadline`]: waiting for a
//! worker longer than the deadline is HTTP 503 `busy`, computing past it HTTP 504 `deadline`.
//! The work sees the deadline as a cancel flag: the tuner's evaluations stop at once (every
//! further evaluation returns "cancelled" without computing, so the search's bounded loops run
//! out in microseconds). The other computations (one step response, one locus, one simulation)
//! are single library calls without a cancel hook; they are bounded by the budget, and the
//! worker's permit is held until they return, so a timed-out request never leaves more work
//! running than the permits allow.

use crate::error::{Error, Result};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How much one request may cost, and how long it may take.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Largest estimated computation a request may plan, s of one core (release build).
    pub budget_seconds: f64,
    /// Longest a request may wait for a worker and compute, from its arrival.
    pub deadline: Duration,
}

impl Default for Limits {
    /// A 2 s budget — the page's requests estimate at most a few tens of milliseconds, a tune of
    /// the thesis's loop about 0.1 s — and a 30 s deadline, which a debug build under load meets.
    fn default() -> Self {
        Self {
            budget_seconds: DEFAULT_BUDGET_SECONDS,
            deadline: Duration::from_secs(30),
        }
    }
}

/// [`Limits::budget_seconds`] by default, s.
pub const DEFAULT_BUDGET_SECONDS: f64 = 2.0;

/// One step-response sample of one state, s: 150 µs for 20,001 samples of the order-6 thesis
/// loop with its metrics (`cargo bench -p piezogrip-lti --bench step`), 1.25 ns, doubled.
pub const SAMPLE_STATE_SECONDS: f64 = 2.5e-9;

/// What a step request costs besides its samples (model, grid, metrics' refinement, JSON), s:
/// this crate's bench `step/thesis` measured 430 µs (median) for the default request, whose
/// 3,060 samples × 6 states account for 46 µs of it; doubled.
pub const STEP_OVERHEAD_SECONDS: f64 = 8.0e-4;

/// One gain of a root locus of degree 6 (the thesis loop's characteristic polynomial), s, with
/// its share of matching the branches and writing them: this crate's bench `locus/thesis`
/// measured 22.0 ms (median) for 601 gains, 36.6 µs each; doubled. Scaled by `(degree / 6)³`
/// for other degrees (the companion matrix's Schur form).
pub const ROOTS6_SECONDS: f64 = 7.3e-5;

/// One linear evaluation of the tuner at order 6, s: 8.7 µs measured by `cargo bench -p
/// piezogrip-tune --bench tune` (100 × 100 points in 87 ms), doubled; scaled by `(order / 6)³`.
/// With the grid term and [`TUNE_EVALUATIONS`] the thesis's tune is estimated at 0.33 s; this
/// crate's bench `tune/thesis` measured 128 ms (median) for the whole request.
pub const EVALUATION6_SECONDS: f64 = 2.0e-5;

/// Evaluations a tune of a two-dimensional box makes, erring high: the tuner reports 1,888 on
/// the thesis box, 2,044 with `monotonic`, 3,490 on K ∈ [1, 1e5] × ℓ ∈ [−100, 1000]
/// (`tests/budget.rs` keeps the estimate above them).
pub const TUNE_EVALUATIONS: f64 = 9_000.0;

/// One simulator integration step, s: 52 ns measured by `cargo bench -p piezogrip-sim --bench
/// impact`, doubled (the same figure as the CLI's `cost::SIM_STEP_SECONDS`).
pub const SIM_STEP_SECONDS: f64 = 1.0e-7;

/// What a simulation request costs besides its steps (building the plant, the summary, JSON),
/// s: this crate's bench `simulate/force-step-0.5s` measured 6.2 ms (median) for 25,000 steps
/// (1.3 ms of stepping at 52 ns); the rest, doubled.
pub const SIM_OVERHEAD_SECONDS: f64 = 1.0e-2;

/// What a request's work would cost, and which parameter sets it.
#[derive(Debug, Clone, PartialEq)]
pub struct Cost {
    /// What is estimated ("step response", "tuning", …).
    pub what: &'static str,
    /// The estimate, s of one core.
    pub seconds: f64,
    /// The query parameter to change to lower it.
    pub field: &'static str,
    /// How the estimate was made, in words ("1,000,001 samples × 40 states").
    pub detail: String,
}

impl Cost {
    /// `Ok` when within `limits`, else [`Error::OverBudget`].
    pub fn check(self, limits: &Limits) -> Result<()> {
        if self.seconds.is_finite() && self.seconds <= limits.budget_seconds {
            return Ok(());
        }
        Err(Error::OverBudget {
            what: self.what,
            estimate: self.seconds,
            limit: limits.budget_seconds,
            field: self.field,
            detail: self.detail,
        })
    }
}

fn cubed(order: usize) -> f64 {
    (order.max(1) as f64 / 6.0).powi(3)
}

/// A step response: `samples` exact samples (grid and drawing) of a model with `states` states.
pub fn step(samples: usize, states: usize, field: &'static str) -> Cost {
    Cost {
        what: "step response",
        seconds: STEP_OVERHEAD_SECONDS
            + samples as f64 * states.max(1) as f64 * SAMPLE_STATE_SECONDS,
        field,
        detail: format!("{samples} samples × {states} states"),
    }
}

/// A root locus: `gains` root findings of a degree-`degree` polynomial.
pub fn locus(gains: usize, degree: usize) -> Cost {
    Cost {
        what: "root locus",
        seconds: gains as f64 * ROOTS6_SECONDS * cubed(degree),
        field: "plant",
        detail: format!("{gains} gains × roots of degree {degree}"),
    }
}

/// Margins and the stability range: a frequency search and a bisection, counted as root
/// findings of degree `degree`. This crate's bench measured `margins/thesis` (a loop of degree
/// 6) at 711 µs and `margins/order-12` at 360 µs (medians, a loaded machine): the whole request
/// costs about ten degree-6 root findings ([`ROOTS6_SECONDS`]); twenty are counted, and the
/// cubic scaling in the degree keeps the estimate above the measured cost of the larger loop.
pub fn margins(degree: usize) -> Cost {
    const ROOT_FINDINGS: f64 = 20.0;
    Cost {
        what: "margins",
        seconds: ROOT_FINDINGS * ROOTS6_SECONDS * cubed(degree),
        field: "plant",
        detail: format!("{ROOT_FINDINGS} root findings of degree {degree}"),
    }
}

/// A linear tune: [`TUNE_EVALUATIONS`] evaluations of a closed loop of order `order`, each on a
/// step grid of `grid` samples.
pub fn tune(order: usize, grid: usize) -> Cost {
    let per =
        EVALUATION6_SECONDS * cubed(order) + grid as f64 * order as f64 * SAMPLE_STATE_SECONDS;
    Cost {
        what: "tuning",
        seconds: TUNE_EVALUATIONS * per,
        field: "plant",
        detail: format!(
            "{TUNE_EVALUATIONS} evaluations of a loop of order {order} on {grid} samples"
        ),
    }
}

/// A simulation of `simulated` seconds at the integrator step `dt`.
pub fn simulation(simulated: f64, dt: f64) -> Cost {
    let steps = simulated / dt;
    Cost {
        what: "simulation",
        seconds: SIM_OVERHEAD_SECONDS + steps * SIM_STEP_SECONDS,
        field: "t_end",
        detail: format!("{steps:.0} integration steps of {dt} s"),
    }
}

/// A request's deadline, which its work reads as a cancel flag.
#[derive(Debug, Clone)]
pub struct Deadline {
    at: Instant,
    cancelled: Arc<AtomicBool>,
}

impl Deadline {
    /// A deadline `after` from now.
    pub fn after(after: Duration) -> Self {
        Self {
            at: Instant::now() + after,
            cancelled: Arc::new(AtomicBool::new(false)),
        }
    }

    /// Time left (zero once passed).
    pub fn remaining(&self) -> Duration {
        self.at.saturating_duration_since(Instant::now())
    }

    /// Tells the work to stop.
    pub fn cancel(&self) {
        self.cancelled.store(true, Ordering::Relaxed);
    }

    /// Whether [`Deadline::cancel`] was called (by the request's side, at the deadline).
    pub fn cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed)
    }

    /// Whether the work should stop: cancelled, or past the deadline.
    pub fn expired(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed) || Instant::now() >= self.at
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_scale_with_their_parameters_and_name_them() {
        let limits = Limits::default();
        // The thesis's default step: ~2,000 samples of 6 states is under a millisecond.
        assert!(step(2_000, 6, "t_end").check(&limits).is_ok());
        // 2,000,001 samples of 40 states: 0.2 s — still admitted; a budget of 0.1 s refuses.
        let big = step(2_000_001, 40, "t_end");
        assert!((big.seconds - (8e-4 + 2_000_001.0 * 40.0 * 2.5e-9)).abs() < 1e-9);
        let tight = Limits {
            budget_seconds: 0.1,
            ..limits
        };
        match big.check(&tight) {
            Err(Error::OverBudget {
                estimate,
                limit,
                field,
                ..
            }) => {
                assert!(estimate > limit);
                assert_eq!(field, "t_end");
            }
            other => panic!("{other:?}"),
        }
        // Roots cost the cube of the degree: degree 12 is 8× degree 6.
        assert!((locus(601, 12).seconds / locus(601, 6).seconds - 8.0).abs() < 1e-12);
        // The simulator: 10 s at 20 µs is 5e5 steps, 0.05 s, after its 10 ms of set-up.
        assert!((simulation(10.0, 2e-5).seconds - 0.06).abs() < 1e-12);
    }

    #[test]
    fn a_deadline_expires_and_cancels() {
        let d = Deadline::after(Duration::from_secs(3600));
        assert!(!d.expired());
        let seen_by_work = d.clone();
        d.cancel();
        assert!(seen_by_work.expired());
        assert!(Deadline::after(Duration::ZERO).expired());
    }
}
