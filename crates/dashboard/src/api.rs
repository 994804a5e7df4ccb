//! The JSON and SVG endpoints under `/api` (listed in the crate documentation).
//!
//! Each handler decodes its query with [`Params`], then does all its work — parsing
//! expressions, calling the library crates, drawing — on tokio's blocking pool, so a slow
//! request never stalls the async workers. Simulations, tuning and the reproduction also take a
//! permit of [`HEAVY_JOBS`], so at most two of them run at once on the machine's two cores.
//! Nothing here computes control math: every number comes from `lti`, `thesis`, `sim`, `tune` or
//! `reproduce`.

use crate::budget::{self, Deadline, Limits};
use crate::error::{Error, Result};
use crate::params::{Bounds, LOOP_PARAMS, Params, RATE_GAIN};
use axum::Router;
use axum::body::Bytes;
use axum::extract::{OriginalUri, RawQuery, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use piezogrip_lti::{
    C64, PoleDamping, StepInfo, StepInfoOptions, StepModel, TimeGrid, TransferFunction,
    check_settles, damp, default_grid, dominant_pair, locus_features, margins, root_locus, routh,
    stability_range, step_info_on,
};
use piezogrip_plot::{Figure, LinePlot, Panel, RefLine, Size, Trace, render_svg};
use piezogrip_sim::{ControllerChoice, Outcome, Scenario, ScenarioOptions, run_scenario};
use piezogrip_thesis::{ForceLoop, LoopKind};
use piezogrip_tune::{
    Constraint, Evaluator, GainBox, Metrics, Objective, Outcome as TuneOutcome, Problem, Settings,
    search,
};
use serde_json::{Value, json};
use std::collections::VecDeque;
use std::sync::{Arc, Mutex, OnceLock};
use tokio::sync::Semaphore;

/// Heavy jobs (simulate, tune, reproduce) allowed to run at once.
pub const HEAVY_JOBS: usize = 2;
/// Light jobs (step, locus, margins, drawing) allowed to run at once; more wait (asynchronously)
/// for a permit, so 200 clients do not become 200 worker threads.
pub const LIGHT_JOBS: usize = 8;
/// Simulations kept by their options, so the page's JSON and SVG requests run one simulation.
const SIMULATION_CACHE: usize = 4;
/// Points of a step response drawn in an SVG (the metrics use the full default grid).
const PLOT_POINTS: usize = 1500;
/// Gains along a root locus.
const LOCUS_GAINS: usize = 600;
/// Buckets when thinning a simulated trace for drawing (two points each: min and max).
const TRACE_BUCKETS: usize = 1200;
/// Size of the step and locus figures, px.
const FIGURE: Size = Size::new(760, 460);

#[derive(Clone)]
pub(crate) struct AppState(Arc<Inner>);

struct Inner {
    limits: Limits,
    heavy: Arc<Semaphore>,
    light: Arc<Semaphore>,
    reproduction: OnceLock<Result<Bytes>>,
    simulations: Mutex<VecDeque<(String, Arc<Outcome>)>>,
}

impl AppState {
    fn new(limits: Limits) -> Self {
        Self(Arc::new(Inner {
            limits,
            heavy: Arc::new(Semaphore::new(HEAVY_JOBS)),
            light: Arc::new(Semaphore::new(LIGHT_JOBS)),
            reproduction: OnceLock::new(),
            simulations: Mutex::new(VecDeque::new()),
        }))
    }

    fn limits(&self) -> Limits {
        self.0.limits
    }

    /// A deadline for a request arriving now.
    fn deadline(&self) -> Deadline {
        Deadline::after(self.0.limits.deadline)
    }
}

/// Declares the routes once: the router is built from the same list that the 404 answer, the
/// OpenAPI test and [`crate::routes`] read, so none of them can miss a route.
macro_rules! routes {
    ($($path:literal => $handler:expr,)*) => {
        /// Every route under `/api`, as served.
        pub(crate) const ENDPOINTS: &[&str] = &[$(concat!("/api", $path)),*];

        pub(crate) fn router(limits: Limits) -> Router {
            Router::new()
                $(.route($path, get($handler)))*
                .fallback(not_found)
                .with_state(AppState::new(limits))
        }
    };
}

routes! {
    "/step" => step_json,
    "/step.svg" => step_svg,
    "/rlocus" => rlocus_json,
    "/rlocus.svg" => rlocus_svg,
    "/margins" => margins_json,
    "/simulate" => simulate_json,
    "/simulate.svg" => simulate_svg,
    "/tune" => tune_json,
    "/reproduce" => reproduce_json,
    "/openapi.json" => openapi_json,
}

/// The OpenAPI 3.1 document of this API, written by hand (`assets/openapi.json`) and checked
/// against the router by `tests/openapi.rs`.
const OPENAPI: &str = include_str!("../assets/openapi.json");

async fn openapi_json(RawQuery(q): RawQuery) -> Response {
    if let Err(e) = params(&q, &[]) {
        return e.into_response();
    }
    static DOC: OnceLock<String> = OnceLock::new();
    let doc = DOC.get_or_init(|| OPENAPI.replace("{{VERSION}}", env!("CARGO_PKG_VERSION")));
    ([(header::CONTENT_TYPE, "application/json")], doc.as_str()).into_response()
}

async fn not_found(uri: OriginalUri) -> Response {
    (
        StatusCode::NOT_FOUND,
        axum::Json(json!({
            "error": format!("no such endpoint: {}", uri.path()),
            "kind": "not_found",
            "endpoints": ENDPOINTS,
        })),
    )
        .into_response()
}

// ---------------------------------------------------------------------------------------------
// Plumbing

/// Which workers a job runs on.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Pool {
    /// Step responses, loci, margins, drawing: [`LIGHT_JOBS`] at once.
    Light,
    /// Simulations, tuning, the reproduction: [`HEAVY_JOBS`] at once.
    Heavy,
}

/// Runs `f` on the blocking pool with one of `pool`'s permits, under `deadline`: no free permit
/// before the deadline is [`Error::Busy`] (503), work still running at the deadline is cancelled
/// through the deadline's flag and answered [`Error::DeadlineExceeded`] (504). The permit moves
/// into the worker and is released only when `f` returns, so a request that timed out never
/// frees its place while its work still runs. A panic inside is this crate's bug (500).
async fn run<T: Send + 'static>(
    state: &AppState,
    pool: Pool,
    what: &'static str,
    deadline: &Deadline,
    f: impl FnOnce(&Deadline) -> Result<T> + Send + 'static,
) -> Result<T> {
    let seconds = state.limits().deadline.as_secs_f64();
    let semaphore = match pool {
        Pool::Light => state.0.light.clone(),
        Pool::Heavy => state.0.heavy.clone(),
    };
    let permit = match tokio::time::timeout(deadline.remaining(), semaphore.acquire_owned()).await {
        Ok(Ok(permit)) => permit,
        Ok(Err(_)) => return Err(Error::Internal("the job queue is closed".into())),
        Err(_) => return Err(Error::Busy { deadline: seconds }),
    };
    let work = deadline.clone();
    let handle = tokio::task::spawn_blocking(move || {
        let _permit = permit;
        f(&work)
    });
    match tokio::time::timeout(deadline.remaining(), handle).await {
        Ok(joined) => joined.map_err(|e| Error::Internal(format!("worker failed: {e}")))?,
        Err(_) => {
            deadline.cancel();
            Err(Error::DeadlineExceeded {
                what,
                deadline: seconds,
            })
        }
    }
}

fn json_response(result: Result<Value>) -> Response {
    match result {
        Ok(v) => axum::Json(v).into_response(),
        Err(e) => e.into_response(),
    }
}

fn svg_response(result: Result<String>) -> Response {
    match result {
        Ok(svg) => ([(header::CONTENT_TYPE, "image/svg+xml")], svg).into_response(),
        Err(e) => e.into_response(),
    }
}

fn params(query: &Option<String>, allowed: &[&str]) -> Result<Params> {
    Params::parse(query.as_deref(), allowed)
}

fn with_loop(extra: &[&'static str]) -> Vec<&'static str> {
    LOOP_PARAMS.iter().chain(extra).copied().collect()
}

fn figure_name(kind: LoopKind) -> &'static str {
    match kind {
        LoopKind::Fig1 => "Figure 1",
        LoopKind::Fig23 => "Figure 23",
    }
}

fn pair(z: &C64) -> (f64, f64) {
    (z.re, z.im)
}

fn pole_json(d: &PoleDamping) -> Value {
    json!({
        "re": d.pole.re,
        "im": d.pole.im,
        "damping_ratio": d.damping_ratio,
        "natural_frequency": d.natural_frequency,
    })
}

fn draw(figure: &Figure, size: Size) -> Result<String> {
    render_svg(figure, size).map_err(Error::from_plot)
}

// ---------------------------------------------------------------------------------------------
// Step response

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

async fn step_json(State(state): State<AppState>, RawQuery(q): RawQuery) -> Response {
    let limits = state.limits();
    json_response(
        run(
            &state,
            Pool::Light,
            "step response",
            &state.deadline(),
            move |_| {
                let p = params(&q, &with_loop(&STEP_EXTRA))?;
                let points = p.number("points", Some(1000.0), &POINTS)?;
                if points.fract() != 0.0 {
                    return Err(Error::bad(
                        "points",
                        p.raw("points").unwrap_or(""),
                        "not a whole number",
                        POINTS.expected,
                    ));
                }
                let s = step_analysis(&p, &limits, points as usize)?;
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

async fn step_svg(State(state): State<AppState>, RawQuery(q): RawQuery) -> Response {
    let limits = state.limits();
    svg_response(
        run(
            &state,
            Pool::Light,
            "step response",
            &state.deadline(),
            move |_| {
                let p = params(&q, &with_loop(&["t_end"]))?;
                let s = step_analysis(&p, &limits, PLOT_POINTS)?;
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

// ---------------------------------------------------------------------------------------------
// Root locus

const GAIN_MAX: Bounds = Bounds {
    lo: 0.0,
    lo_closed: false,
    hi: 1e6,
    expected: "a finite number in (0, 1000000] (largest K of the locus)",
};

struct LocusData {
    fl: ForceLoop,
    gain_max: f64,
    branches: Vec<Vec<C64>>,
    gains: Vec<f64>,
    features: piezogrip_lti::LocusFeatures,
    current: Vec<C64>,
}

fn locus_data(p: &Params, limits: &Limits) -> Result<LocusData> {
    let fl = p.force_loop()?;
    let gain_max = p.number("gain_max", Some((1.5 * fl.gain).max(1500.0)), &GAIN_MAX)?;
    let lti = Error::from_lti("root locus", fl.gain, fl.rate_gain);
    // Quadratic spacing: the dominant branches move fastest at small K.
    let gains: Vec<f64> = (0..=LOCUS_GAINS)
        .map(|i| gain_max * (i as f64 / LOCUS_GAINS as f64).powi(2))
        .collect();
    let (a, b) = fl.locus_polys();
    budget::locus(gains.len(), a.degree().max(b.degree())).check(limits)?;
    let rl = root_locus(&a, &b, &gains).map_err(&lti)?;
    let features = locus_features(&a, &b).map_err(&lti)?;
    let current = fl.characteristic().roots().map_err(&lti)?;
    Ok(LocusData {
        fl,
        gain_max,
        branches: rl.branches,
        gains: rl.gains,
        features,
        current,
    })
}

async fn rlocus_json(State(state): State<AppState>, RawQuery(q): RawQuery) -> Response {
    let limits = state.limits();
    json_response(
        run(
            &state,
            Pool::Light,
            "root locus",
            &state.deadline(),
            move |_| {
                let p = params(&q, &with_loop(&["gain_max"]))?;
                let d = locus_data(&p, &limits)?;
                let pairs = |v: &[C64]| v.iter().map(pair).collect::<Vec<_>>();
                Ok(json!({
                    "loop": d.fl.kind.name(),
                    "rate_gain": d.fl.rate_gain,
                    "gains": d.gains,
                    "branches": d.branches.iter().map(|b| pairs(b)).collect::<Vec<_>>(),
                    "features": d.features,
                    "gain": d.fl.gain,
                    "current": pairs(&d.current),
                }))
            },
        )
        .await,
    )
}

/// The view of the locus: `dominant` frames the plant's own poles and zeros and the current
/// dominant pair (the PVDF sensor's poles near −7000 ± 41800j would otherwise squash the
/// picture); `all` fits everything.
#[derive(Debug, Clone, Copy, PartialEq)]
enum View {
    Dominant,
    All,
}

async fn rlocus_svg(State(state): State<AppState>, RawQuery(q): RawQuery) -> Response {
    let limits = state.limits();
    svg_response(
        run(
            &state,
            Pool::Light,
            "root locus",
            &state.deadline(),
            move |_| {
                let p = params(&q, &with_loop(&["gain_max", "view"]))?;
                let view = p.choice(
                    "view",
                    View::Dominant,
                    &[("dominant", View::Dominant), ("all", View::All)],
                )?;
                let d = locus_data(&p, &limits)?;
                let branches = d
                    .branches
                    .iter()
                    .map(|b| b.iter().filter(|z| z.re.is_finite()).map(pair).collect())
                    .collect();
                let mut figure = piezogrip_plot::presets::locus(
                    &format!(
                        "Root locus against K — ℓ = {} ({})",
                        d.fl.rate_gain,
                        figure_name(d.fl.kind)
                    ),
                    &format!("K ∈ [0, {}]", d.gain_max),
                    branches,
                    d.features.poles.iter().map(pair).collect(),
                    d.features.zeros.iter().map(pair).collect(),
                    vec![(
                        format!("K = {}", d.fl.gain),
                        d.current.iter().map(pair).collect(),
                    )],
                    None,
                );
                if view == View::Dominant
                    && let Figure::RootLocus(plot) = figure
                {
                    let lti = Error::from_lti("root locus", d.fl.gain, d.fl.rate_gain);
                    let mut reach = d.fl.plant.poles().map_err(&lti)?;
                    reach.extend(d.fl.plant.zeros().map_err(&lti)?);
                    let mut r = reach.iter().map(|z| z.norm()).fold(0.0_f64, f64::max);
                    if let Some(dom) = dominant_pair(&d.current) {
                        r = r.max(1.15 * dom.natural_frequency);
                    }
                    if !(r.is_finite() && r > 0.0) {
                        r = 1.0;
                    }
                    // For eq. (3) this is the window of the report's Fig. 26: −170…25 × ±130.
                    let ((x0, x1), (y0, y1)) = piezogrip_plot::presets::locus_window(r)
                        .unwrap_or(((-1.7, 0.25), (-1.3, 1.3)));
                    figure = plot.x_range(x0, x1).y_range(y0, y1).into();
                }
                draw(&figure, Size::new(760, 500))
            },
        )
        .await,
    )
}

// ---------------------------------------------------------------------------------------------
// Margins

async fn margins_json(State(state): State<AppState>, RawQuery(q): RawQuery) -> Response {
    let limits = state.limits();
    json_response(
        run(
            &state,
            Pool::Light,
            "margins",
            &state.deadline(),
            move |_| {
                let p = params(&q, &LOOP_PARAMS)?;
                let fl = p.force_loop()?;
                budget::margins(fl.characteristic().degree()).check(&limits)?;
                let lti = Error::from_lti("margins", fl.gain, fl.rate_gain);
                let l = fl.loop_transfer().map_err(&lti)?;
                let m = margins(&l).map_err(&lti)?;
                let (a, b) = fl.locus_polys();
                let scale = fl.gain.max(1.0);
                let range = stability_range(&a, &b, 1e-6 * scale, 1e6 * scale).map_err(&lti)?;
                let stable = routh(&fl.characteristic()).map_err(&lti)?.is_stable();
                Ok(json!({
                    "loop": fl.kind.name(),
                    "gain": fl.gain,
                    "rate_gain": fl.rate_gain,
                    "stable": stable,
                    "loop_transfer": l.to_string(),
                    "gain_margin": m.gain_margin,
                    "gain_margin_db": m.gain_margin_db,
                    "phase_margin": m.phase_margin,
                    "phase_crossover": m.phase_crossover,
                    "gain_crossover": m.gain_crossover,
                    "phase_crossovers": m.phase_crossovers,
                    "gain_crossovers": m.gain_crossovers,
                    "critical_gain": range.and_then(|r| r.upper),
                    "stability_range": range,
                }))
            },
        )
        .await,
    )
}

// ---------------------------------------------------------------------------------------------
// Simulated apparatus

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
        let gain = p.gain("gain", Some(crate::params::DEFAULT_GAIN))?;
        let rate_gain = p.number(
            "rate_gain",
            Some(crate::params::DEFAULT_RATE_GAIN),
            &RATE_GAIN,
        )?;
        let law = p.loop_kind()?;
        let firmware = p.choice(
            "controller",
            false,
            &[("analog", false), ("firmware", true)],
        )?;
        let hz = p.number("sample_rate", Some(1000.0), &SAMPLE_RATE)?;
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
    let p = params(&q, &SIM_PARAMS)?;
    let request = SimRequest::parse(&p)?;
    let apparatus = piezogrip_plant::Apparatus::rhino_xr1();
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

async fn simulate_json(State(state): State<AppState>, RawQuery(q): RawQuery) -> Response {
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

fn thinned(label: &str, t: &[f64], y: &[f64]) -> Trace {
    let (t, y) = thin(t, y, TRACE_BUCKETS);
    Trace::new(label, t, y)
}

async fn simulate_svg(State(state): State<AppState>, RawQuery(q): RawQuery) -> Response {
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

// ---------------------------------------------------------------------------------------------
// Tuner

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
    let k0 = p.gain("gain_min", Some(50.0))?;
    let k1 = p.gain("gain_max", Some(1200.0))?;
    if k1 < k0 {
        return Err(Error::bad(
            "gain_max",
            p.raw("gain_max").unwrap_or("1200"),
            format!("below gain_min = {k0}"),
            "gain_max ≥ gain_min",
        ));
    }
    let l0 = p.number("rate_gain_min", Some(0.0), &RATE_GAIN)?;
    let l1 = p.number("rate_gain_max", Some(80.0), &RATE_GAIN)?;
    if l1 < l0 {
        return Err(Error::bad(
            "rate_gain_max",
            p.raw("rate_gain_max").unwrap_or("80"),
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
        piezogrip_tune::Error::Infeasible { closest, violated } => Error::Infeasible {
            gain: closest.gain,
            rate_gain: closest.rate_gain,
            violated: violated.join(", "),
            why: closest.describe_violation(),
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

async fn tune_json(State(state): State<AppState>, RawQuery(q): RawQuery) -> Response {
    let deadline = state.deadline();
    let limits = state.limits();
    // Validated (expressions parsed) and costed before queueing for a heavy-job permit.
    let problem = match run(&state, Pool::Light, "tuning", &deadline, move |_| {
        let problem = params(&q, &TUNE_PARAMS).and_then(|p| tune_problem(&p))?;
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
                "constraints": outcome.constraints,
                "evaluations": outcome.evaluations,
            }))
        })
        .await,
    )
}

// ---------------------------------------------------------------------------------------------
// Reproduce

fn reproduction() -> Result<Bytes> {
    let r =
        piezogrip_reproduce::reproduce(&piezogrip_reproduce::Options::default()).map_err(|e| {
            Error::Computation {
                what: "reproduce",
                reason: e.to_string(),
            }
        })?;
    let rows: Vec<Value> = r
        .claims
        .iter()
        .map(|c| {
            json!({
                "id": c.id,
                "source": c.source,
                "quantity": c.quantity,
                "thesis": c.thesis.display(),
                "model": c.model.display(),
                "verdict": c.verdict.label(),
                "verdict_kind": c.verdict,
                "note": c.note,
            })
        })
        .collect();
    let body = serde_json::to_vec(&json!({"reproduction": r, "rows": rows}))
        .map_err(|e| Error::Internal(format!("cannot serialise the reproduction: {e}")))?;
    Ok(Bytes::from(body))
}

async fn reproduce_json(State(state): State<AppState>, RawQuery(q): RawQuery) -> Response {
    if let Err(e) = params(&q, &[]) {
        return e.into_response();
    }
    let result = match state.0.reproduction.get() {
        Some(done) => done.clone(),
        None => {
            let cached = state.clone();
            // Concurrent first requests wait inside `get_or_init`; one computes.
            run(
                &state,
                Pool::Heavy,
                "reproduce",
                &state.deadline(),
                move |_| Ok(cached.0.reproduction.get_or_init(reproduction).clone()),
            )
            .await
            .and_then(|r| r)
        }
    };
    match result {
        Ok(body) => ([(header::CONTENT_TYPE, "application/json")], body).into_response(),
        Err(e) => e.into_response(),
    }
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

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn work_past_its_deadline_is_cancelled_and_gives_its_worker_back() {
        let state = AppState::new(Limits {
            deadline: Duration::from_millis(50),
            ..Limits::default()
        });
        let stopped = Arc::new(AtomicUsize::new(0));
        let seen = stopped.clone();
        // Work that runs until its cancel flag is raised (bounded at a minute of 1 ms naps).
        let result = run(&state, Pool::Heavy, "test", &state.deadline(), move |d| {
            for _ in 0..60_000 {
                if d.cancelled() {
                    seen.fetch_add(1, Ordering::Relaxed);
                    return Ok(());
                }
                std::thread::sleep(Duration::from_millis(1));
            }
            Ok(())
        })
        .await;
        assert!(matches!(
            result,
            Err(Error::DeadlineExceeded { what: "test", .. })
        ));
        tokio::time::timeout(Duration::from_secs(60), async {
            while state.0.heavy.available_permits() < HEAVY_JOBS {
                tokio::time::sleep(Duration::from_millis(5)).await;
            }
        })
        .await
        .expect("the worker returned its permit");
        assert_eq!(
            stopped.load(Ordering::Relaxed),
            1,
            "the worker saw the cancel flag"
        );
        // The tune endpoint on the same state: a 504 (or 200 if it beat 50 ms), never a hang.
        let response = tune_json(State(state.clone()), RawQuery(None)).await;
        assert!(
            [StatusCode::GATEWAY_TIMEOUT, StatusCode::OK].contains(&response.status()),
            "{}",
            response.status()
        );
    }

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
