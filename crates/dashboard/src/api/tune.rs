//! `GET /api/tune`: the tuner's fastest gains in a box under step-response constraints.

use super::{AppState, Pool, json_response, params, run};
use crate::budget::{self, Deadline};
use crate::error::{Error, Result};
use crate::params::{Bounds, Params, RATE_GAIN};
use axum::extract::{RawQuery, State};
use axum::response::{IntoResponse, Response};
use piezogrip_lti::{StepInfoOptions, StepModel, default_grid};
use piezogrip_thesis::ForceLoop;
use piezogrip_tune::{
    Constraint, Evaluator, GainBox, Metrics, Objective, Outcome as TuneOutcome, Problem, Settings,
    search,
};
use serde_json::json;

const TUNE_PARAMS: [&str; 10] = [
    "loop",
    "plant",
    "rate_sensor",
    "gain_min",
    "gain_max",
    "rate_gain_min",
    "rate_gain_max",
    "max_overshoot",
    "monotonic",
    "objective",
];
const OVERSHOOT: Bounds = Bounds {
    lo: 0.0,
    lo_closed: true,
    hi: 100.0,
    expected: "an overshoot limit in [0, 100] %",
};

fn tune_problem(p: &Params) -> Result<Problem> {
    let kind = p.loop_kind()?;
    let (plant, rate_sensor) = p.models()?;
    // The served gripper's default box (the CLI's `tune --gripper FILE` box).
    let d = p.served().tune_box();
    let k0 = p.gain("gain_min", Some(d.gain.0))?;
    let k1 = p.gain("gain_max", Some(d.gain.1))?;
    if k1 < k0 {
        return Err(Error::bad(
            "gain_max",
            p.raw("gain_max").unwrap_or_default(),
            format!("below gain_min = {k0}"),
            "gain_max ≥ gain_min",
        ));
    }
    let l0 = p.number("rate_gain_min", Some(d.rate_gain.0), &RATE_GAIN)?;
    let l1 = p.number("rate_gain_max", Some(d.rate_gain.1), &RATE_GAIN)?;
    if l1 < l0 {
        return Err(Error::bad(
            "rate_gain_max",
            p.raw("rate_gain_max").unwrap_or_default(),
            format!("below rate_gain_min = {l0}"),
            "rate_gain_max ≥ rate_gain_min",
        ));
    }
    let mut constraints = vec![Constraint::MaxOvershoot(p.number(
        "max_overshoot",
        Some(0.0),
        &OVERSHOOT,
    )?)];
    if p.boolean("monotonic", false)? {
        constraints.push(Constraint::Monotonic);
    }
    let objective = p.choice(
        "objective",
        Objective::RiseTime,
        &[
            ("rise_time", Objective::RiseTime),
            ("settling_time", Objective::SettlingTime),
            ("iae", Objective::Iae),
        ],
    )?;
    Ok(Problem {
        plant,
        rate_sensor,
        kind,
        objective,
        constraints,
        bounds: GainBox {
            gain: (k0, k1),
            rate_gain: (l0, l1),
        },
        step_info: StepInfoOptions::default(),
    })
}

fn tune_error(e: piezogrip_tune::Error) -> Error {
    match e {
        piezogrip_tune::Error::Infeasible {
            ref closest,
            ref violated,
            ref binding,
            ref closest_edges,
        } => Error::Infeasible {
            gain: closest.gain,
            rate_gain: closest.rate_gain,
            violated: violated.join(", "),
            // The CLI's `tune --format json` shape (docs/json.md).
            binding: binding.iter().map(|b| json!(b.report())).collect(),
            closest_edges: closest_edges.iter().map(|e| e.name()).collect(),
            message: e.to_string(),
        },
        piezogrip_tune::Error::Invalid {
            name,
            value,
            expected,
        } => Error::bad(
            name.replace('.', "_"),
            value.to_string(),
            "rejected by the tuner",
            expected,
        ),
        piezogrip_tune::Error::NonFinite(name) => Error::bad(
            name.replace('.', "_"),
            "",
            "not a finite number",
            "a finite number",
        ),
        other => Error::Computation {
            what: "tuning",
            reason: other.to_string(),
        },
    }
}

/// What a tune of `problem` would cost: the loop's order and the step grid of the box's middle
/// point (the grid every evaluation builds is set by the loop's poles; 2,000 samples where the
/// middle is unstable).
fn tune_cost(problem: &Problem) -> budget::Cost {
    let (k0, k1) = problem.bounds.gain;
    let (l0, l1) = problem.bounds.rate_gain;
    let fl = ForceLoop {
        plant: problem.plant.clone(),
        rate_sensor: problem.rate_sensor.clone(),
        kind: problem.kind,
        gain: (k0 * k1).sqrt(),
        rate_gain: 0.5 * (l0 + l1),
    };
    let order = fl.characteristic().degree();
    let grid = fl
        .closed_loop()
        .ok()
        .and_then(|cl| StepModel::new(&cl).ok())
        .and_then(|m| default_grid(&m).ok())
        .map_or(2_000, |g| g.len());
    budget::tune(order, grid)
}

/// The tuner's linear model, answering "cancelled" without computing once the deadline has
/// passed: the search's loops are all bounded, so they then run out at once.
struct Cancellable<'a> {
    problem: &'a Problem,
    deadline: &'a Deadline,
}

impl Evaluator for Cancellable<'_> {
    fn evaluate(&self, gain: f64, rate_gain: f64) -> Metrics {
        if self.deadline.expired() {
            return Metrics::failed(
                gain,
                rate_gain,
                false,
                "cancelled: past the deadline".into(),
            );
        }
        piezogrip_tune::evaluate(self.problem, gain, rate_gain)
    }
}

/// `piezogrip_tune::tune_linear`, stopped by `deadline`.
fn tune_until(problem: &Problem, deadline: &Deadline, seconds: f64) -> Result<TuneOutcome> {
    problem.validate_linear().map_err(tune_error)?;
    let eval = Cancellable { problem, deadline };
    let outcome = search(problem, &eval, Settings::default(), None);
    if deadline.expired() {
        return Err(Error::DeadlineExceeded {
            what: "tuning",
            deadline: seconds,
        });
    }
    outcome.map_err(tune_error)
}

pub(super) async fn tune_json(State(state): State<AppState>, RawQuery(q): RawQuery) -> Response {
    let served = state.served();
    let deadline = state.deadline();
    let limits = state.limits();
    // Validated (expressions parsed) and costed before queueing for a heavy-job permit.
    let problem = match run(&state, Pool::Light, "tuning", &deadline, move |_| {
        let problem = params(&served, &q, &TUNE_PARAMS).and_then(|p| tune_problem(&p))?;
        tune_cost(&problem).check(&limits)?;
        Ok(problem)
    })
    .await
    {
        Ok(problem) => problem,
        Err(e) => return e.into_response(),
    };
    let seconds = limits.deadline.as_secs_f64();
    json_response(
        run(&state, Pool::Heavy, "tuning", &deadline, move |d| {
            let outcome = tune_until(&problem, d, seconds)?;
            Ok(json!({
                "loop": problem.kind.name(),
                "objective": problem.objective,
                "bounds": problem.bounds,
                "constraints_asked": problem.constraints,
                "best": outcome.best,
                "edges": outcome.edges,
                "constraints": outcome.constraints,
                "evaluations": outcome.evaluations,
            }))
        })
        .await,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::time::Duration;

    /// Counts the evaluations that computed something.
    struct Counting<'a>(Cancellable<'a>, AtomicUsize);

    impl Evaluator for Counting<'_> {
        fn evaluate(&self, gain: f64, rate_gain: f64) -> Metrics {
            let m = self.0.evaluate(gain, rate_gain);
            if m.failure.as_deref() != Some("cancelled: past the deadline") {
                self.1.fetch_add(1, Ordering::Relaxed);
            }
            m
        }
    }

    #[test]
    fn a_cancelled_tune_computes_nothing_more_and_ends() {
        let problem = tune_problem(&Params::parse(None, &TUNE_PARAMS).unwrap()).unwrap();
        let deadline = Deadline::after(Duration::from_secs(3600));
        deadline.cancel();
        let eval = Counting(
            Cancellable {
                problem: &problem,
                deadline: &deadline,
            },
            AtomicUsize::new(0),
        );
        // The search's loops are bounded: with every evaluation cancelled it still returns (as
        // infeasible: no point has a step response), having computed none.
        let outcome = search(&problem, &eval, Settings::default(), None);
        assert!(outcome.is_err());
        assert_eq!(eval.1.load(Ordering::Relaxed), 0);
        assert!(matches!(
            tune_until(&problem, &deadline, 1.0),
            Err(Error::DeadlineExceeded { .. })
        ));
        // Not cancelled: the same search computes, and finds the thesis box's optimum.
        let open = Deadline::after(Duration::from_secs(3600));
        assert!(tune_until(&problem, &open, 1.0).is_ok());
    }
}
