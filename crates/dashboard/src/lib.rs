//! # piezogrip-dashboard: the thesis's force loop, interactively
//!
//! Read this first. This crate is a small local web app (axum) for a control engineer exploring
//! the PD force loop of the thesis (`shared/seed/pvdf-gripper-thesis.md`): the gripper `G(s)` of
//! eq. (3), the PVDF rate sensor `R(s)` of eq. (4), closed as in Figure 1 or Figure 23 with a
//! feedforward gain K and a rate gain ℓ. One page (`/`) has sliders for K and ℓ, the loop
//! architecture and optional `G`/`R` expressions; as they change it shows the closed-loop step
//! response with its metrics and poles, the root locus against K with the current poles marked,
//! the margins and critical gain; a panel runs a scenario of the simulated apparatus; a button
//! runs the tuner for the fastest zero-overshoot gains and offers to apply them; and the
//! `reproduce` claims table sits at the bottom.
//!
//! [`app`] builds the [`axum::Router`] (tested with `tower::ServiceExt::oneshot`, no socket);
//! [`serve`] binds it to `127.0.0.1` and runs it until Ctrl-C. The page's HTML, CSS and
//! JavaScript are embedded with `include_str!`: no CDN, no network, no build step.
//!
//! ## Invariants
//!
//! - **Binds 127.0.0.1 only**, and answers only requests with exactly one `Host` header naming
//!   `127.0.0.1`, `localhost` or `[::1]` (any letter case, any port; HTTP 403 otherwise), so a
//!   web page elsewhere cannot reach it by DNS rebinding. A request without `Host` (HTTP/1.0
//!   included) or with several is HTTP 400: every `Host` is checked, not only the first.
//! - **Computes no control math.** Closed loops, poles, step metrics, loci, margins, critical
//!   gains, simulations, tuning and the claims all come from `piezogrip-thesis`, `-lti`, `-sim`,
//!   `-tune` and `-reproduce`; figures are drawn by `piezogrip-plot` (through
//!   `piezogrip_plot::presets` where it fits). The crate only validates, chooses what to show
//!   (time grids for plots, the zoom of the locus, thinning a long trace for drawing) and
//!   serialises.
//! - **Every input is validated** ([`params`]): each parameter is finite and in range,
//!   expressions parse, are proper, at most [`params::MAX_ORDER`] in order and
//!   [`params::MAX_EXPRESSION_CHARS`] long; unknown or repeated parameters are rejected. Bad input
//!   is HTTP 400 with `{"error", "kind": "bad_parameter", "field", "value", "expected"}`; a valid
//!   request without an answer (an unstable loop, an unsettled response, an infeasible tuning box,
//!   a diverged simulation) is HTTP 422 with `{"error", "kind", ...}`. Nothing a user sends causes
//!   a panic or a 500.
//! - **Bounded work per request** ([`budget`]). Simulated durations are capped (`t_end` ≤ 10 s,
//!   `dc-response` dwell ≤ 0.5 s); before its work every request estimates its cost (samples ×
//!   states, gains × roots, evaluations × order, integration steps) and is refused with 422
//!   `over_budget` — `{estimate: {seconds}, limit: {seconds}, field}` — past
//!   [`Limits::budget_seconds`]. The work runs on tokio's blocking pool, the heavy endpoints
//!   (simulate, tune, reproduce) behind a semaphore of two permits, the others behind one of
//!   eight, under a deadline ([`Limits::deadline`], 30 s): no free worker by then is 503 `busy`,
//!   work still running then is cancelled (the tuner stops at its next evaluation) and answered
//!   504 `deadline`.
//! - Deterministic: the same query gives the same bytes (the simulator is seeded; `reproduce` is
//!   computed once per [`app`] and cached; the last few simulations are cached by their options).
//!
//! ## Endpoints
//!
//! Every loop endpoint takes `gain` (K, (0, 100000]), `rate_gain` (ℓ, [−10000, 10000]), `loop`
//! (`fig1` | `fig23`), `plant` and `rate_sensor` (expressions in `s`); each defaults to the
//! served gripper's ([`Served`]: a gripper file's `[model]` and `[controller]`, or the thesis's
//! K = 300, ℓ = 25, `fig1`, [`piezogrip_thesis::PLANT_EXPR`] and
//! [`piezogrip_thesis::RATE_SENSOR_EXPR`]). Times are in s, frequencies in rad/s, poles as
//! `re` (1/s) and `im` (rad/s). JSON numbers that are infinite (a margin without a crossover) are
//! written `null`.
//!
//! | endpoint | extra parameters | answer |
//! |---|---|---|
//! | `GET /` | | the page (`/app.js`, `/style.css` beside it) |
//! | `GET /api/step` | `t_end` (0, 60] s, `points` 2…20000 (default 1000) | `{stable: true, loop, gain, rate_gain, closed_loop, poles: [{re, im, damping_ratio, natural_frequency}], dominant, step_info: {rise_time, settling_time, settling_min, settling_max, overshoot, undershoot, peak, peak_time, steady_state_value}, grid: {t_end, dt, points}, series: {time, output}}`; 422 `unstable` / `not_settled` |
//! | `GET /api/step.svg` | `t_end` | the step response with its final value, ±2 % band and settling time (`image/svg+xml`); 422 as above |
//! | `GET /api/rlocus.svg` | `gain_max` (0, 1000000] (default max(1500, 1.5 K)), `view` (`dominant` \| `all`) | the root locus against K ∈ [0, gain_max] at this ℓ, the current poles highlighted |
//! | `GET /api/rlocus` | `gain_max` | `{gains, branches: [[[re, im], …], …], features: {poles, zeros, asymptotes, breakaway, axis_crossings}, current: [[re, im], …]}` |
//! | `GET /api/margins` | | `{stable, loop_transfer, gain_margin, gain_margin_db, phase_margin, phase_crossover, gain_crossover, phase_crossovers, gain_crossovers, critical_gain, stability_range: {lower, upper}}` — answered for unstable loops too (`stable: false`, margins below 1 / 0°) |
//! | `GET /api/simulate` | `scenario` (`force-step` \| `impact` \| `open-loop-step` \| `dc-response`, default `force-step`), `gain`, `rate_gain`, `loop`, `controller` (`analog` \| `firmware`), `sample_rate` Hz [100, 50000] (firmware; default 1000), `t_end` (0, 10] s (`dc-response`: dwell per level, (0, 0.5]), `seed`, `volts` [−15, 15] V (open-loop-step; the CLI's `--volts`), `gap` (0, 0.05] m (impact) | `{scenario, power_stage, controller, step_time, first_contact_time, summary: {setpoint, peak_force, overshoot, rise_time, rise_time_to_setpoint, max_dip, settling_time, final_force, impacts, contact_losses, max_motor_current, status (`settled` | `not_settled` | `no_contact` | `not_applicable`), settled, oscillation: {from, to, mean, min, max, peak_to_peak, frequency, growth} | null}, dc_curve, trace_rows, options}`; 422 `diverged` |
//! | `GET /api/simulate.svg` | as `/api/simulate` | force, drive voltage and motor current against time |
//! | `GET /api/tune` | `loop`, `plant`, `rate_sensor`, `gain_min`, `gain_max` (default 50, 1200), `rate_gain_min`, `rate_gain_max` (default 0, 80), `max_overshoot` % [0, 100] (default 0), `monotonic` bool, `objective` (`rise_time` \| `settling_time` \| `iae`) | `{best: {gain, rate_gain, rise_time, settling_time, overshoot, iae, monotonic, …}, constraints: [{name, value, limit, active}], evaluations, bounds}`; 422 `infeasible` with the closest point |
//! | `GET /api/gripper` | | the gripper served (`piezogrip --gripper FILE dashboard`, default the thesis's): `{name, file, model_source, plant, plant_poles, plant_zeros, rate_sensor, rate_sensor_poles, rate_sensor_zeros, loop, gain, rate_gain, sample_rate, apparatus}`, roots as `[re, im]`; its values are every other endpoint's defaults |
//! | `GET /api/openapi.json` | | this table as an OpenAPI 3.1 document: every route, parameter (type, unit, range, default, the CLI's flag) and response |
//! | `GET /api/reproduce` | | `{reproduction: <piezogrip_reproduce::Reproduction>, rows: [{id, source, quantity, thesis, model, verdict, note}]}` with display strings in `rows` |
//!
//! Errors: 400 `{"error", "kind": "bad_parameter", "field", "value", "expected"}`; 422
//! `{"error", "kind": "unstable" | "not_settled" | "infeasible" | "diverged" | "computation" |
//! "over_budget", …}`; 503 `{"error", "kind": "busy", "deadline"}`; 504 `{"error", "kind":
//! "deadline", "deadline"}`; an unknown path under `/api` is a JSON 404.
#![forbid(unsafe_code)]

mod api;
pub mod budget;
pub mod error;
pub mod gripper;
pub mod params;

pub use budget::Limits;
pub use error::{Error, Result};
pub use gripper::Served;

use axum::Router;
use axum::extract::Request;
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use std::net::{Ipv4Addr, SocketAddr};

const INDEX_HTML: &str = include_str!("../assets/index.html");
const APP_JS: &str = include_str!("../assets/app.js");
const STYLE_CSS: &str = include_str!("../assets/style.css");

/// The page's only sources are itself: no CDN, no inline script, nothing from the network.
const CSP: &str = "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'";

/// The dashboard's routes, with fresh caches. Serve it with [`serve`], or drive it in tests with
/// `tower::ServiceExt::oneshot`.
pub fn app() -> Router {
    app_with(Limits::default())
}

/// [`app`] with another request budget and deadline (tests, and a user on a slow machine).
pub fn app_with(limits: Limits) -> Router {
    app_for(Served::rhino_xr1(), limits)
}

/// The dashboard of `served` (a gripper file's, built by the binary): its name in the page's
/// header and `/api/gripper`, its model, gains, sample rate and apparatus as every parameter's
/// default. The caller checks it with [`Served::validate`] first.
pub fn app_for(served: Served, limits: Limits) -> Router {
    let html = std::sync::Arc::new(index_html(&served));
    // The page's routes are `PAGES`, in this order.
    Router::new()
        .route(
            PAGES[0],
            get(move || {
                let html = html.clone();
                async move { page_owned("text/html; charset=utf-8", html.as_str().to_owned()) }
            }),
        )
        .route(PAGES[1], get(app_js))
        .route(PAGES[2], get(style_css))
        .nest("/api", api::router(limits, std::sync::Arc::new(served)))
        .layer(middleware::from_fn(local_only))
}

/// The page's routes.
const PAGES: [&str; 3] = ["/", "/app.js", "/style.css"];

/// Every route [`app`] serves: the page's and the API's (`/api/openapi.json` documents them).
pub fn routes() -> Vec<&'static str> {
    PAGES.iter().chain(api::ENDPOINTS).copied().collect()
}

/// Serves [`app`] on `127.0.0.1:port` (port 0 picks a free one) until Ctrl-C, printing the URL
/// first.
pub async fn serve(port: u16) -> Result<()> {
    serve_gripper(port, Served::rhino_xr1()).await
}

/// [`serve`] for `served` (checked with [`Served::validate`] first).
pub async fn serve_gripper(port: u16, served: Served) -> Result<()> {
    served.validate()?;
    let addr = SocketAddr::from((Ipv4Addr::LOCALHOST, port));
    let listener = tokio::net::TcpListener::bind(addr)
        .await
        .map_err(|e| Error::Bind {
            addr,
            reason: e.to_string(),
        })?;
    let bound = listener.local_addr().map_err(|e| Error::Bind {
        addr,
        reason: e.to_string(),
    })?;
    // Not `println!`, which panics when standard output is a closed pipe (`dashboard | true`):
    // the address is a courtesy, the server runs either way.
    {
        use std::io::Write;
        let mut out = std::io::stdout().lock();
        let _ = writeln!(
            out,
            "piezogrip dashboard for {}: http://{bound}/ (Ctrl-C to stop)",
            served.name
        );
        let _ = out.flush();
    }
    serve_on(
        listener,
        app_for(served, Limits::default()),
        Connections::default(),
        async {
            // If the signal handler cannot be installed, serve until killed.
            if tokio::signal::ctrl_c().await.is_err() {
                std::future::pending::<()>().await;
            }
        },
    )
    .await
}

/// How connections are held: at most `max` at once (the rest wait in the kernel's backlog), and
/// a client gets `header_timeout` to send each request's headers — from the moment the server
/// starts reading them, idle keep-alive time included — or its connection is closed. Request
/// bodies are never read (every route is a `GET`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Connections {
    /// Connections served at once.
    pub max: usize,
    /// Time allowed for a request's headers.
    pub header_timeout: std::time::Duration,
}

impl Default for Connections {
    /// 512 connections (the page opens a handful), 10 s for headers.
    fn default() -> Self {
        Self {
            max: 512,
            header_timeout: std::time::Duration::from_secs(10),
        }
    }
}

/// Serves `router` on `listener` over HTTP/1.1 until `shutdown` completes, then lets the open
/// connections finish. `axum::serve` is not used because it sets no header-read timeout: a
/// client sending its headers a byte at a time, or never, would hold a connection forever.
pub async fn serve_on(
    listener: tokio::net::TcpListener,
    router: Router,
    connections: Connections,
    shutdown: impl std::future::Future<Output = ()> + Send,
) -> Result<()> {
    use hyper_util::rt::{TokioIo, TokioTimer};
    let slots = std::sync::Arc::new(tokio::sync::Semaphore::new(connections.max.max(1)));
    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    let mut shutdown = std::pin::pin!(shutdown);
    loop {
        let slot = tokio::select! {
            slot = slots.clone().acquire_owned() => slot
                .map_err(|_| Error::Serve("the connection limit is closed".into()))?,
            () = &mut shutdown => break,
        };
        let stream = tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok((stream, _)) => stream,
                // A connection reset before it was accepted, or out of descriptors: wait a
                // moment (so a full descriptor table does not spin the loop) and go on.
                Err(_) => {
                    tokio::time::sleep(std::time::Duration::from_millis(10)).await;
                    continue;
                }
            },
            () = &mut shutdown => break,
        };
        let service = hyper_util::service::TowerToHyperService::new(router.clone());
        let mut stop = stop_rx.clone();
        tokio::spawn(async move {
            let _slot = slot;
            let mut builder = hyper::server::conn::http1::Builder::new();
            builder
                .timer(TokioTimer::new())
                .header_read_timeout(connections.header_timeout)
                .keep_alive(true);
            let conn = builder.serve_connection(TokioIo::new(stream), service);
            let mut conn = std::pin::pin!(conn);
            tokio::select! {
                // A client that goes away or times out is its own business.
                _ = conn.as_mut() => {}
                () = async { let _ = stop.wait_for(|s| *s).await; } => {
                    conn.as_mut().graceful_shutdown();
                    let _ = conn.await;
                }
            }
        });
    }
    let _ = stop_tx.send(true);
    // Wait (boundedly) for the open connections to finish their requests.
    let _ = tokio::time::timeout(
        std::time::Duration::from_secs(5),
        slots.acquire_many(connections.max.max(1) as u32),
    )
    .await;
    Ok(())
}

/// Rejects requests addressed to another host name (DNS rebinding), and adds the headers that
/// keep the page self-contained.
async fn local_only(request: Request, next: Next) -> Response {
    let hosts: Vec<&HeaderValue> = request.headers().get_all(header::HOST).iter().collect();
    let refuse = |status: StatusCode, error: &str| {
        (
            status,
            axum::Json(serde_json::json!({
                "error": error,
                "kind": "forbidden_host",
            })),
        )
            .into_response()
    };
    match hosts.as_slice() {
        [] => {
            return refuse(
                StatusCode::BAD_REQUEST,
                "a Host header naming 127.0.0.1, localhost or [::1] is required (HTTP/1.0 too)",
            );
        }
        [one] if is_local_host(one) => {}
        [_] => {
            return refuse(
                StatusCode::FORBIDDEN,
                "this dashboard answers only requests to 127.0.0.1, localhost or [::1]",
            );
        }
        _ => {
            return refuse(
                StatusCode::BAD_REQUEST,
                "exactly one Host header is accepted; this request has several",
            );
        }
    }
    let mut response = next.run(request).await;
    let h = response.headers_mut();
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    response
}

fn is_local_host(host: &HeaderValue) -> bool {
    let Ok(host) = host.to_str() else {
        return false;
    };
    // Host names are case-insensitive (RFC 3986 §3.2.2): `LOCALHOST` is `localhost`.
    let host = host.trim().to_ascii_lowercase();
    let (name, port) = if let Some(rest) = host.strip_prefix('[') {
        match rest.split_once(']') {
            Some((h, after)) => (format!("[{h}]"), after),
            None => return false,
        }
    } else {
        match host.split_once(':') {
            Some((h, p)) => (h.to_string(), p),
            None => (host.clone(), ""),
        }
    };
    let port = port.strip_prefix(':').unwrap_or(port);
    let port_ok = port.is_empty() || (port.len() <= 5 && port.bytes().all(|b| b.is_ascii_digit()));
    // `[::1]` is also spelled `[0:0:0:0:0:0:0:1]`; the parsed address decides.
    let ipv6_loopback = name
        .strip_prefix('[')
        .and_then(|n| n.strip_suffix(']'))
        .and_then(|n| n.parse::<std::net::Ipv6Addr>().ok())
        .is_some_and(|a| a.is_loopback());
    port_ok && (matches!(name.as_str(), "127.0.0.1" | "localhost") || ipv6_loopback)
}

fn page(content_type: &'static str, body: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, content_type),
            (header::CONTENT_SECURITY_POLICY, CSP),
        ],
        body,
    )
        .into_response()
}

/// The page, with the served gripper's name, model and defaults filled in.
fn index_html(served: &Served) -> String {
    let fig1 = served.law == piezogrip_thesis::LoopKind::Fig1;
    let tune = served.tune_box();
    INDEX_HTML
        .replace("{{GRIPPER_HEADER}}", &served.header_html())
        .replace("{{GRIPPER_NAME}}", &escape(&served.name))
        .replace("{{PLANT_EXPR}}", &escape(&served.plant))
        .replace("{{RATE_SENSOR_EXPR}}", &escape(&served.rate_sensor))
        .replace("{{GAIN}}", &served.gain.to_string())
        .replace("{{RATE_GAIN}}", &served.rate_gain.to_string())
        .replace("{{FIG1_CHECKED}}", if fig1 { " checked" } else { "" })
        .replace("{{FIG23_CHECKED}}", if fig1 { "" } else { " checked" })
        .replace(
            "{{MODELS_RESET}}",
            if served.file.is_none() {
                "Reset to eq. (3) and (4)"
            } else {
                "Reset to the gripper's G(s) and R(s)"
            },
        )
        .replace("{{SAMPLE_RATE}}", &served.sample_rate.to_string())
        .replace("{{PRESETS}}", &presets_html(served))
        .replace("{{TUNE_GAIN_MIN}}", &tune.gain.0.to_string())
        .replace("{{TUNE_GAIN_MAX}}", &tune.gain.1.to_string())
        .replace("{{TUNE_RATE_GAIN_MIN}}", &tune.rate_gain.0.to_string())
        .replace("{{TUNE_RATE_GAIN_MAX}}", &tune.rate_gain.1.to_string())
        .replace("{{VERSION}}", env!("CARGO_PKG_VERSION"))
}

/// The gain presets: the thesis's §4.1 tests (Test 1 and Test 2, each without and with rate
/// feedback) on the thesis's gripper; on another, its own `[controller]` gains and the same with
/// ℓ = 0 (the thesis's tests are about its gripper, not this one).
fn presets_html(served: &Served) -> String {
    let button = |k: f64, l: f64| {
        format!(
            "<button type=\"button\" data-gain=\"{k}\" data-rate-gain=\"{l}\">K {k}, ℓ {l}</button>"
        )
    };
    if served.is_thesis() {
        let (t1, t2) = (piezogrip_thesis::TEST1, piezogrip_thesis::TEST2);
        format!(
            "<span>Thesis §4.1:</span>\n        {}\n        {}\n        {}\n        {}",
            button(t1.gain, 0.0),
            button(t1.gain, t1.rate_gain),
            button(t2.gain, 0.0),
            button(t2.gain, t2.rate_gain)
        )
    } else {
        format!(
            "<span>This gripper's [controller]:</span>\n        {}\n        {}",
            button(served.gain, served.rate_gain),
            button(served.gain, 0.0)
        )
    }
}

/// Escapes text for an HTML attribute or element.
pub(crate) fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn page_owned(content_type: &'static str, body: String) -> Response {
    (
        [
            (header::CONTENT_TYPE, content_type),
            (header::CONTENT_SECURITY_POLICY, CSP),
        ],
        body,
    )
        .into_response()
}

async fn app_js() -> Response {
    page("text/javascript; charset=utf-8", APP_JS)
}

async fn style_css() -> Response {
    page("text/css; charset=utf-8", STYLE_CSS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn local_host_names() {
        for ok in [
            "127.0.0.1",
            "127.0.0.1:8080",
            "localhost:1",
            "[::1]:3000",
            "[::1]",
            "LOCALHOST",
            "LocalHost:8080",
            "[0:0:0:0:0:0:0:1]:80",
        ] {
            assert!(is_local_host(&HeaderValue::from_static(ok)), "{ok}");
        }
        for bad in [
            "evil.example:8080",
            "127.0.0.1.evil.example",
            "[::2]:80",
            "",
            "localhost:80:80",
            "localhost:abc",
            "[::1",
        ] {
            assert!(!is_local_host(&HeaderValue::from_static(bad)), "{bad}");
        }
    }
}
