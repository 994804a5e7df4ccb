//! The JSON and SVG endpoints under `/api` (listed in the crate documentation).
//!
//! Each handler decodes its query with [`Params`], then does all its work — parsing
//! expressions, calling the library crates, drawing — on tokio's blocking pool, so a slow
//! request never stalls the async workers. Simulations, tuning and the reproduction also take a
//! permit of [`HEAVY_JOBS`], so at most two of them run at once on the machine's two cores.
//! Nothing here computes control math: every number comes from `lti`, `thesis`, `sim`, `tune` or
//! `reproduce`.

use crate::budget::{Deadline, Limits};
use crate::error::{Error, Result};
use crate::gripper::Served;
use crate::params::{LOOP_PARAMS, Params};
use axum::Router;
use axum::body::Bytes;
use axum::extract::OriginalUri;
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use piezogrip_lti::{C64, PoleDamping};
use piezogrip_plot::{Figure, Size, render_svg};
use piezogrip_sim::Outcome;
use piezogrip_thesis::LoopKind;
use serde_json::{Value, json};
use std::collections::VecDeque;
use std::sync::{Arc, Mutex, OnceLock};
use tokio::sync::Semaphore;

mod gripper;
mod margins;
mod openapi;
mod reproduce;
mod rlocus;
mod simulate;
mod step;
mod tune;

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
    served: Arc<Served>,
    heavy: Arc<Semaphore>,
    light: Arc<Semaphore>,
    reproduction: OnceLock<Result<Bytes>>,
    simulations: Mutex<VecDeque<(String, Arc<Outcome>)>>,
}

impl AppState {
    fn new(limits: Limits, served: Arc<Served>) -> Self {
        Self(Arc::new(Inner {
            limits,
            served,
            heavy: Arc::new(Semaphore::new(HEAVY_JOBS)),
            light: Arc::new(Semaphore::new(LIGHT_JOBS)),
            reproduction: OnceLock::new(),
            simulations: Mutex::new(VecDeque::new()),
        }))
    }

    /// The gripper served: every parameter's default.
    fn served(&self) -> Arc<Served> {
        self.0.served.clone()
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

        pub(crate) fn router(limits: Limits, served: Arc<Served>) -> Router {
            Router::new()
                $(.route($path, get($handler)))*
                .fallback(not_found)
                .with_state(AppState::new(limits, served))
        }
    };
}

routes! {
    "/step" => step::step_json,
    "/step.svg" => step::step_svg,
    "/rlocus" => rlocus::rlocus_json,
    "/rlocus.svg" => rlocus::rlocus_svg,
    "/margins" => margins::margins_json,
    "/simulate" => simulate::simulate_json,
    "/simulate.svg" => simulate::simulate_svg,
    "/tune" => tune::tune_json,
    "/reproduce" => reproduce::reproduce_json,
    "/gripper" => gripper::gripper_json,
    "/openapi.json" => openapi::openapi_json,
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

/// A light job on the query: `job` gets the query's parameters (only `allowed` accepted, the
/// served gripper's defaults behind them) and the server's limits, on [`Pool::Light`] under the
/// request's deadline. The plumbing every analysis endpoint shares.
async fn light<T: Send + 'static>(
    state: &AppState,
    what: &'static str,
    query: Option<String>,
    allowed: Vec<&'static str>,
    job: impl FnOnce(&Params, &Limits) -> Result<T> + Send + 'static,
) -> Result<T> {
    let served = state.served();
    let limits = state.limits();
    run(state, Pool::Light, what, &state.deadline(), move |_| {
        job(&params(&served, &query, &allowed)?, &limits)
    })
    .await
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

/// The query, with the served gripper's defaults.
fn params(served: &Arc<Served>, query: &Option<String>, allowed: &[&str]) -> Result<Params> {
    Ok(Params::parse(query.as_deref(), allowed)?.with_served(served.clone()))
}

fn with_loop(extra: &[&'static str]) -> Vec<&'static str> {
    LOOP_PARAMS.iter().chain(extra).copied().collect()
}

fn figure_name(kind: LoopKind) -> &'static str {
    kind.figure()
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

#[cfg(test)]
mod tests {
    use super::*;
    use axum::extract::{RawQuery, State};
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::time::Duration;

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn work_past_its_deadline_is_cancelled_and_gives_its_worker_back() {
        let state = AppState::new(
            Limits {
                deadline: Duration::from_millis(50),
                ..Limits::default()
            },
            Arc::new(Served::rhino_xr1()),
        );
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
        let response = tune::tune_json(State(state.clone()), RawQuery(None)).await;
        assert!(
            [StatusCode::GATEWAY_TIMEOUT, StatusCode::OK].contains(&response.status()),
            "{}",
            response.status()
        );
    }
}
