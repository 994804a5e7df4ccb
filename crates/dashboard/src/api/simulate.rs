//! `GET /api/simulate` and `/api/simulate.svg`: a scenario of the simulated apparatus.

use super::{
    AppState, Pool, SIMULATION_CACHE, TRACE_BUCKETS, draw, figure_name, json_response, params, run,
    svg_response,
};
use crate::budget::{self, Deadline};
use crate::error::{Error, Result};
use crate::params::{Bounds, Params, RATE_GAIN};
use axum::extract::{RawQuery, State};
use axum::response::{IntoResponse, Response};
use piezogrip_plot::{Curve, LinePlot, Panel, RefLine, Size};
use piezogrip_sim::{ControllerChoice, Outcome, Scenario, ScenarioOptions, run_scenario};
use piezogrip_thesis::LoopKind;
use serde_json::json;
use std::sync::Arc;

const SIM_PARAMS: [&str; 10] = [
    "scenario",
    "gain",
    "rate_gain",
    "loop",
    "controller",
    "sample_rate",
    "t_end",
    "seed",
    "volts",
    "gap",
];
const SAMPLE_RATE: Bounds = Bounds {
    lo: 100.0,
    lo_closed: true,
    hi: 50_000.0,
    expected: "a sample rate in [100, 50000] Hz whose period is a whole number of 20 µs plant steps, such as 1000",
};
const SIM_T_END: Bounds = Bounds {
    lo: 0.0,
    lo_closed: false,
    hi: 10.0,
    expected: "a simulated duration in (0, 10] s",
};
const DWELL: Bounds = Bounds {
    lo: 0.0,
    lo_closed: false,
    hi: 0.5,
    expected: "a dwell per voltage level in (0, 0.5] s (dc-response runs 54 levels)",
};
const VOLTAGE: Bounds = Bounds {
    lo: -15.0,
    lo_closed: true,
    hi: 15.0,
    expected: "a drive voltage in [-15, 15] V",
};
// The simulator's impact scenario starts open (gap > 0): the documented range is what it accepts.
const GAP: Bounds = Bounds {
    lo: 0.0,
    lo_closed: false,
    hi: 0.05,
    expected: "an initial gap in (0, 0.05] m (the impact starts open)",
};
const SCENARIO_EXPECTED: &str = "one of: force-step, impact, open-loop-step, dc-response";

struct SimRequest {
    scenario: Scenario,
    options: ScenarioOptions,
    law: LoopKind,
    sample_rate: Option<f64>,
}

impl SimRequest {
    fn parse(p: &Params) -> Result<Self> {
        let scenario = match p.raw("scenario") {
            None => Scenario::ForceStep,
            Some(v) => Scenario::parse(v.trim())
                .map_err(|_| Error::bad("scenario", v, "unknown scenario", SCENARIO_EXPECTED))?,
        };
        let gain = p.gain("gain", Some(p.served().gain))?;
        let rate_gain = p.number("rate_gain", Some(p.served().rate_gain), &RATE_GAIN)?;
        let law = p.loop_kind()?;
        let firmware = p.choice(
            "controller",
            false,
            &[("analog", false), ("firmware", true)],
        )?;
        let hz = p.number("sample_rate", Some(p.served().sample_rate), &SAMPLE_RATE)?;
        let t_end = p.optional_number(
            "t_end",
            if scenario == Scenario::DcResponse {
                &DWELL
            } else {
                &SIM_T_END
            },
        )?;
        let seed = p.unsigned("seed", 0, "a non-negative integer (noise seed)")?;
        let voltage = p.optional_number("volts", &VOLTAGE)?;
        let gap = p.optional_number("gap", &GAP)?;
        let controller = if firmware {
            ControllerChoice::Firmware {
                law,
                sample_period: 1.0 / hz,
            }
        } else {
            ControllerChoice::Analog { law }
        };
        Ok(Self {
            scenario,
            options: ScenarioOptions {
                gain: Some(gain),
                rate_gain: Some(rate_gain),
                t_end,
                seed,
                voltage,
                gap,
                controller,
                ..ScenarioOptions::default()
            },
            law,
            sample_rate: firmware.then_some(hz),
        })
    }

    /// What the run would cost: its simulated duration at the apparatus's integrator step
    /// (`dc-response` runs its dwell at each of the 54 levels of its two sweeps).
    fn cost(&self, apparatus: &piezogrip_plant::Apparatus) -> budget::Cost {
        let t_end = self.options.t_end.unwrap_or(self.scenario.default_t_end());
        let simulated = match self.scenario {
            Scenario::DcResponse => {
                2.0 * piezogrip_sim::scenarios::dc_levels().len() as f64 * t_end
            }
            _ => t_end,
        };
        budget::simulation(simulated, apparatus.simulation.dt)
    }

    /// The cache key: everything that determines the (deterministic) run.
    fn key(&self) -> String {
        format!("{:?} {:?}", self.scenario, self.options)
    }
}

fn sim_error(r: &SimRequest) -> impl Fn(piezogrip_sim::Error) -> Error + '_ {
    move |e| match e {
        piezogrip_sim::Error::InvalidOption {
            parameter,
            value,
            allowed,
        } => {
            let field = match parameter {
                "sample_period" => "sample_rate",
                other => other,
            };
            let shown = match (field, r.sample_rate) {
                ("sample_rate", Some(hz)) => hz.to_string(),
                _ => value.to_string(),
            };
            Error::bad(
                field,
                shown,
                format!("rejected by the simulator ({parameter} = {value})"),
                allowed,
            )
        }
        piezogrip_sim::Error::Firmware(e) => Error::bad(
            "controller",
            "firmware",
            e.to_string(),
            "gains and a sample rate the firmware's controller accepts",
        ),
        piezogrip_sim::Error::UnknownScenario(name) => {
            Error::bad("scenario", name, "unknown scenario", SCENARIO_EXPECTED)
        }
        piezogrip_sim::Error::Diverged { time, state } => Error::Diverged { time, state },
        other => Error::Computation {
            what: "simulation",
            reason: other.to_string(),
        },
    }
}

async fn simulation(
    state: &AppState,
    q: Option<String>,
    deadline: &Deadline,
) -> Result<(SimRequest, Arc<Outcome>)> {
    let served = state.served();
    let p = params(&served, &q, &SIM_PARAMS)?;
    let request = SimRequest::parse(&p)?;
    let apparatus = served.apparatus.clone();
    request.cost(&apparatus).check(&state.limits())?;
    let key = request.key();
    let cached = {
        let cache = state
            .0
            .simulations
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        cache
            .iter()
            .find(|(k, _)| *k == key)
            .map(|(_, o)| o.clone())
    };
    if let Some(outcome) = cached {
        return Ok((request, outcome));
    }
    let (request, outcome) = run(state, Pool::Heavy, "simulation", deadline, move |_| {
        let outcome = run_scenario(&apparatus, request.scenario, &request.options)
            .map_err(sim_error(&request))?;
        Ok((request, Arc::new(outcome)))
    })
    .await?;
    let mut cache = state
        .0
        .simulations
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    if !cache.iter().any(|(k, _)| *k == key) {
        if cache.len() == SIMULATION_CACHE {
            cache.pop_front();
        }
        cache.push_back((key, outcome.clone()));
    }
    Ok((request, outcome))
}

pub(super) async fn simulate_json(
    State(state): State<AppState>,
    RawQuery(q): RawQuery,
) -> Response {
    json_response(
        simulation(&state, q, &state.deadline())
            .await
            .map(|(r, o)| {
                json!({
                    "scenario": o.scenario,
                    "power_stage": o.power_stage,
                    "controller": o.controller,
                    "step_time": o.step_time,
                    "first_contact_time": o.first_contact_time,
                    "summary": o.summary,
                    "dc_curve": o.dc_curve,
                    "trace_rows": o.trace.len(),
                    "options": {
                        "scenario": r.scenario.name(),
                        "gain": r.options.gain,
                        "rate_gain": r.options.rate_gain,
                        "loop": r.law.name(),
                        "controller": r.options.controller,
                        "sample_rate": r.sample_rate,
                        "t_end": r.options.t_end.unwrap_or(r.scenario.default_t_end()),
                        "seed": r.options.seed,
                        "volts": r.options.voltage,
                        "gap": r.options.gap,
                    },
                })
            }),
    )
}

/// Thins `(t, y)` to at most `2·buckets` points, keeping each bucket's smallest and largest
/// finite sample in time order (so an impact spike survives) and a NaN where the bucket has one
/// (so a gap stays a gap). Drawing only: the summary is computed on the full trace.
fn thin(t: &[f64], y: &[f64], buckets: usize) -> (Vec<f64>, Vec<f64>) {
    let n = t.len().min(y.len());
    if n <= 2 * buckets.max(1) {
        return (t[..n].to_vec(), y[..n].to_vec());
    }
    let per = n.div_ceil(buckets);
    let (mut tt, mut yy) = (
        Vec::with_capacity(2 * buckets + 2),
        Vec::with_capacity(2 * buckets + 2),
    );
    for start in (0..n).step_by(per) {
        let end = (start + per).min(n);
        let (mut lo, mut hi, mut nan) = (None::<usize>, None::<usize>, None::<usize>);
        for i in start..end {
            if y[i].is_nan() {
                nan.get_or_insert(i);
                continue;
            }
            if lo.is_none_or(|j| y[i] < y[j]) {
                lo = Some(i);
            }
            if hi.is_none_or(|j| y[i] > y[j]) {
                hi = Some(i);
            }
        }
        let mut keep: Vec<usize> = [nan, lo, hi].into_iter().flatten().collect();
        keep.sort_unstable();
        keep.dedup();
        for i in keep {
            tt.push(t[i]);
            yy.push(y[i]);
        }
    }
    (tt, yy)
}

fn thinned(label: &str, t: &[f64], y: &[f64]) -> Curve {
    let (t, y) = thin(t, y, TRACE_BUCKETS);
    Curve::new(label, t, y)
}

pub(super) async fn simulate_svg(State(state): State<AppState>, RawQuery(q): RawQuery) -> Response {
    let deadline = state.deadline();
    let done = match simulation(&state, q, &deadline).await {
        Ok(done) => done,
        Err(e) => return e.into_response(),
    };
    svg_response(
        run(&state, Pool::Light, "drawing", &deadline, move |_| {
            let (r, o) = done;
            let tr = &o.trace;
            let controller = match r.sample_rate {
                Some(hz) => format!("firmware at {hz} Hz"),
                None => "analog PD".to_string(),
            };
            let title = match r.scenario {
                Scenario::ForceStep | Scenario::Impact => format!(
                    "Simulated {} — K = {}, ℓ = {} ({}, {controller})",
                    o.scenario,
                    r.options.gain.unwrap_or_default(),
                    r.options.rate_gain.unwrap_or_default(),
                    figure_name(r.law),
                ),
                _ => format!("Simulated {} — open loop", o.scenario),
            };
            let mut force = Panel::new("Force (N)").trace(thinned("force", &tr.time, &tr.force));
            if let Some(sp) = o.summary.setpoint.filter(|s| *s > 0.0) {
                force = force.setpoint(sp, "setpoint");
            }
            let mut plot = LinePlot::new(title, "Time (s)")
                .panel(force)
                .panel(Panel::new("Drive u (V)").trace(thinned("drive u", &tr.time, &tr.control)))
                .panel(Panel::new("Motor current (A)").trace(thinned(
                    "motor current",
                    &tr.time,
                    &tr.motor_current,
                )));
            if let Some(tc) = o.first_contact_time {
                plot = plot.x_marker(RefLine::new(tc, "first contact"));
            }
            draw(&plot.into(), Size::new(760, 620))
        })
        .await,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_extremes_and_gaps() {
        let t: Vec<f64> = (0..10_000).map(|i| i as f64).collect();
        let mut y = vec![0.0; 10_000];
        y[5_001] = 9.0; // a spike
        y[7_000] = f64::NAN;
        let (tt, yy) = thin(&t, &y, 100);
        assert!(tt.len() <= 300);
        assert!(yy.contains(&9.0));
        assert!(yy.iter().any(|v| v.is_nan()));
        assert!(tt.windows(2).all(|w| w[0] < w[1]));
        let (tt, _) = thin(&t[..50], &y[..50], 100);
        assert_eq!(tt.len(), 50);
    }
}
