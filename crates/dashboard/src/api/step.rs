//! `GET /api/step` and `/api/step.svg`: the closed loop's step response, its metrics and poles.

use super::{
    AppState, FIGURE, PLOT_POINTS, draw, figure_name, json_response, light, pole_json,
    svg_response, with_loop,
};
use crate::budget::{self, Limits};
use crate::error::{Error, Result};
use crate::params::{Bounds, Params};
use axum::extract::{RawQuery, State};
use axum::response::Response;
use piezogrip_lti::{
    StepInfo, StepInfoOptions, StepModel, TimeGrid, TransferFunction, check_settles, damp,
    default_grid, dominant_pair, step_info_on,
};
use piezogrip_plot::{Figure, RefLine};
use piezogrip_thesis::ForceLoop;
use serde_json::json;

const T_END: Bounds = Bounds {
    lo: 0.0,
    lo_closed: false,
    hi: 60.0,
    expected: "a finite number of seconds in (0, 60]",
};
const POINTS: Bounds = Bounds {
    lo: 2.0,
    lo_closed: true,
    hi: 20_000.0,
    expected: "a whole number of points in [2, 20000]",
};

/// The linear analysis of one loop's step response.
struct StepAnalysis {
    fl: ForceLoop,
    closed_loop: TransferFunction,
    model: StepModel,
    steady_state: f64,
    grid: TimeGrid,
    info: StepInfo,
}

/// The analysis, after checking its cost: the grid's samples and the `drawn` samples of the
/// answer, for every state of the closed loop.
fn step_analysis(p: &Params, limits: &Limits, drawn: usize) -> Result<StepAnalysis> {
    let fl = p.force_loop()?;
    let t_end = p.optional_number("t_end", &T_END)?;
    let lti = Error::from_lti("step response", fl.gain, fl.rate_gain);
    let closed_loop = fl.closed_loop().map_err(&lti)?;
    let model = StepModel::new(&closed_loop).map_err(&lti)?;
    let steady_state = check_settles(&model).map_err(&lti)?;
    let default = default_grid(&model).map_err(&lti)?;
    let grid = match t_end {
        None => default,
        // The default step, unless that would exceed the grid's point limit.
        Some(t) => TimeGrid::try_new(t, default.dt().min(t / 10.0).max(t / 1e6)).map_err(&lti)?,
    };
    budget::step(
        grid.len() + drawn,
        model.poles().len(),
        if t_end.is_some() { "t_end" } else { "plant" },
    )
    .check(limits)?;
    let info = step_info_on(&model, &grid, &StepInfoOptions::default()).map_err(&lti)?;
    Ok(StepAnalysis {
        fl,
        closed_loop,
        model,
        steady_state,
        grid,
        info,
    })
}

/// `n` exact samples of the step response over the analysis grid's span.
fn samples(s: &StepAnalysis, n: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    let g = TimeGrid::with_points(s.grid.t_end(), n).map_err(Error::from_lti(
        "time grid",
        s.fl.gain,
        s.fl.rate_gain,
    ))?;
    Ok((g.times(), s.model.sample(g.dt(), g.len())))
}

const STEP_EXTRA: [&str; 2] = ["t_end", "points"];

pub(super) async fn step_json(State(state): State<AppState>, RawQuery(q): RawQuery) -> Response {
    json_response(
        light(
            &state,
            "step response",
            q,
            with_loop(&STEP_EXTRA),
            |p, limits| {
                let points = p.number("points", Some(1000.0), &POINTS)?;
                if points.fract() != 0.0 {
                    return Err(Error::bad(
                        "points",
                        p.raw("points").unwrap_or(""),
                        "not a whole number",
                        POINTS.expected,
                    ));
                }
                let s = step_analysis(p, limits, points as usize)?;
                let (time, output) = samples(&s, points as usize)?;
                let poles = damp(s.model.poles());
                Ok(json!({
                    "stable": true,
                    "loop": s.fl.kind.name(),
                    "gain": s.fl.gain,
                    "rate_gain": s.fl.rate_gain,
                    "closed_loop": s.closed_loop.to_string(),
                    "poles": poles.iter().map(pole_json).collect::<Vec<_>>(),
                    "dominant": dominant_pair(s.model.poles()).as_ref().map(pole_json),
                    "step_info": s.info,
                    "grid": {"t_end": s.grid.t_end(), "dt": s.grid.dt(), "points": s.grid.len()},
                    "series": {"time": time, "output": output},
                }))
            },
        )
        .await,
    )
}

pub(super) async fn step_svg(State(state): State<AppState>, RawQuery(q): RawQuery) -> Response {
    svg_response(
        light(
            &state,
            "step response",
            q,
            with_loop(&["t_end"]),
            |p, limits| {
                let s = step_analysis(p, limits, PLOT_POINTS)?;
                let (t, y) = samples(&s, PLOT_POINTS)?;
                let figure = piezogrip_plot::presets::step(
                    &format!("Closed-loop step response ({})", figure_name(s.fl.kind)),
                    &format!("K = {}, ℓ = {}", s.fl.gain, s.fl.rate_gain),
                    t,
                    y,
                    s.steady_state,
                );
                let figure = match figure {
                    Figure::Line(plot) => plot
                        .x_marker(RefLine::new(s.info.settling_time, "settling time (2 %)"))
                        .into(),
                    other => other,
                };
                draw(&figure, FIGURE)
            },
        )
        .await,
    )
}
