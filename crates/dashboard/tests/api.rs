//! Every endpoint through `tower::ServiceExt::oneshot`, no socket (axum's `examples/testing`).
//!
//! Reference numbers are independent of piezogrip: python-control 0.10's `step_info` on
//! `feedback(300·G, 1)` with G of eq. (3) gives a rise time of 0.0370 s and an overshoot of
//! 12.1655 %; scipy's `brentq` on the largest real part of `numpy.roots(d_G + K n_G)` gives the
//! proportional loop's critical gain 1192.3530.

use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use http_body_util::BodyExt;
use piezogrip_dashboard::app;
use serde_json::Value;
use tower::ServiceExt;

struct Reply {
    status: StatusCode,
    content_type: String,
    body: Vec<u8>,
}

impl Reply {
    fn json(&self) -> Value {
        serde_json::from_slice(&self.body).unwrap_or_else(|e| {
            panic!(
                "not JSON ({e}): {}",
                String::from_utf8_lossy(&self.body[..self.body.len().min(300)])
            )
        })
    }

    fn text(&self) -> &str {
        std::str::from_utf8(&self.body).expect("UTF-8 body")
    }
}

async fn get_with(uri: &str, host: Option<&str>) -> Reply {
    let mut request = Request::get(uri);
    if let Some(h) = host {
        request = request.header(header::HOST, h);
    }
    let response = app()
        .oneshot(request.body(Body::empty()).unwrap())
        .await
        .unwrap();
    let status = response.status();
    let content_type = response
        .headers()
        .get(header::CONTENT_TYPE)
        .map(|v| v.to_str().unwrap().to_string())
        .unwrap_or_default();
    let body = response
        .into_body()
        .collect()
        .await
        .unwrap()
        .to_bytes()
        .to_vec();
    Reply {
        status,
        content_type,
        body,
    }
}

async fn get(uri: &str) -> Reply {
    get_with(uri, Some("127.0.0.1")).await
}

/// Parses an SVG and returns the text of its `<text>` elements.
fn svg_texts(reply: &Reply) -> Vec<String> {
    assert_eq!(reply.status, StatusCode::OK, "{}", reply.text());
    assert_eq!(reply.content_type, "image/svg+xml");
    let doc = roxmltree::Document::parse(reply.text()).expect("SVG parses as XML");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| {
            n.descendants()
                .filter(|t| t.is_text())
                .filter_map(|t| t.text())
                .collect::<String>()
                .trim()
                .to_string()
        })
        .collect()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn close(actual: f64, expected: f64, tol: f64, what: &str) {
    assert!(
        (actual - expected).abs() <= tol,
        "{what}: {actual} vs the reference {expected} (± {tol})"
    );
}

/// The documented error body: `error` and `kind` always, `field`/`value`/`expected` on 400.
fn check_error(reply: &Reply, status: StatusCode, kind: &str, field: Option<&str>) -> Value {
    assert_eq!(
        reply.status,
        status,
        "{}",
        String::from_utf8_lossy(&reply.body)
    );
    assert!(reply.content_type.starts_with("application/json"));
    let v = reply.json();
    assert!(v["error"].as_str().is_some_and(|s| !s.is_empty()), "{v}");
    assert_eq!(v["kind"], kind, "{v}");
    if let Some(field) = field {
        assert_eq!(v["field"], field, "{v}");
        assert!(v["expected"].as_str().is_some_and(|s| !s.is_empty()), "{v}");
        assert!(v["value"].is_string(), "{v}");
    }
    v
}

// ------------------------------------------------------------------------------------ page

#[tokio::test]
async fn page_and_assets() {
    let page = get("/").await;
    assert_eq!(page.status, StatusCode::OK);
    assert_eq!(page.content_type, "text/html; charset=utf-8");
    let html = page.text();
    assert!(html.contains(piezogrip_thesis::PLANT_EXPR));
    assert!(html.contains(piezogrip_thesis::RATE_SENSOR_EXPR));
    assert!(!html.contains("{{"), "a template placeholder is left");
    assert!(html.contains(r#"src="/app.js""#) && html.contains(r#"href="/style.css""#));
    // Self-contained: nothing from another origin.
    for needle in ["http://", "https://", "//cdn"] {
        assert!(!html.contains(needle), "the page refers to {needle}");
    }
    let js = get("/app.js").await;
    assert_eq!(js.status, StatusCode::OK);
    assert_eq!(js.content_type, "text/javascript; charset=utf-8");
    assert!(js.text().contains("/api/step"));
    let css = get("/style.css").await;
    assert_eq!(css.content_type, "text/css; charset=utf-8");
}

#[tokio::test]
async fn page_has_a_strict_content_security_policy() {
    let response = app()
        .oneshot(
            Request::get("/")
                .header(header::HOST, "127.0.0.1")
                .body(Body::empty())
                .unwrap(),
        )
        .await
        .unwrap();
    let csp = response.headers()[header::CONTENT_SECURITY_POLICY]
        .to_str()
        .unwrap();
    assert!(csp.contains("default-src 'none'") && csp.contains("script-src 'self'"));
}

#[tokio::test]
async fn other_host_names_are_refused() {
    let r = get_with("/api/margins", Some("attacker.example:8080")).await;
    check_error(&r, StatusCode::FORBIDDEN, "forbidden_host", None);
    let r = get_with("/api/margins", Some("127.0.0.1:8080")).await;
    assert_eq!(r.status, StatusCode::OK);
    let r = get_with("/", Some("localhost:3000")).await;
    assert_eq!(r.status, StatusCode::OK);
}

/// Issue 16: `Host: LOCALHOST` was refused; a second `Host` was never checked; a request with
/// no `Host` (HTTP/1.0) was answered.
#[tokio::test]
async fn host_checks_are_case_insensitive_complete_and_required() {
    let r = get_with("/api/margins", Some("LOCALHOST:8080")).await;
    assert_eq!(r.status, StatusCode::OK);
    let r = get_with("/api/margins", None).await;
    check_error(&r, StatusCode::BAD_REQUEST, "forbidden_host", None);
    let request = Request::get("/api/margins")
        .version(axum::http::Version::HTTP_10)
        .body(Body::empty())
        .unwrap();
    let response = app().oneshot(request).await.unwrap();
    assert_eq!(response.status(), StatusCode::BAD_REQUEST);
    for (a, b) in [
        ("127.0.0.1", "attacker.example"),
        ("127.0.0.1", "127.0.0.1"),
    ] {
        let request = Request::get("/api/margins")
            .header(header::HOST, a)
            .header(header::HOST, b)
            .body(Body::empty())
            .unwrap();
        let response = app().oneshot(request).await.unwrap();
        assert_eq!(response.status(), StatusCode::BAD_REQUEST, "{a} + {b}");
    }
}

#[tokio::test]
async fn unknown_api_path_is_a_json_404() {
    let r = get("/api/nope").await;
    let v = check_error(&r, StatusCode::NOT_FOUND, "not_found", None);
    // Ten endpoints and `/api/gripper` (issue 11: the gripper served).
    assert!(v["endpoints"].as_array().is_some_and(|e| e.len() == 11));
}

// ------------------------------------------------------------------------------------ step

#[tokio::test]
async fn step_metrics_match_python_control() {
    let r = get("/api/step?gain=300&rate_gain=0&loop=fig1").await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text());
    assert_eq!(r.content_type, "application/json");
    let v = r.json();
    assert_eq!(v["stable"], true);
    assert_eq!(v["loop"], "fig1");
    let info = &v["step_info"];
    close(f(&info["rise_time"]), 0.0370, 5e-5, "rise time (s)");
    // python-control takes the peak on its grid; ours is refined on the closed form.
    close(f(&info["overshoot"]), 12.1655, 2e-4, "overshoot (%)");
    close(f(&info["steady_state_value"]), 1.0, 1e-12, "final value");
    // ℓ = 0: the sensor's poles cancel, leaving the plant's four.
    let poles = v["poles"].as_array().unwrap();
    assert_eq!(poles.len(), 4);
    for p in poles {
        assert!(f(&p["re"]) < 0.0);
        for key in ["im", "damping_ratio", "natural_frequency"] {
            assert!(p[key].is_number(), "{p}");
        }
    }
    let dom = &v["dominant"];
    assert!(f(&dom["im"]) > 0.0);
    // README: ζ = 0.345 for the proportional loop at K = 300.
    close(f(&dom["damping_ratio"]), 0.345, 5e-4, "dominant ζ");
    let series = &v["series"];
    let (t, y) = (
        series["time"].as_array().unwrap(),
        series["output"].as_array().unwrap(),
    );
    assert_eq!(t.len(), 1000);
    assert_eq!(y.len(), 1000);
    assert_eq!(f(&t[0]), 0.0);
    close(f(&y[0]), 0.0, 1e-12, "y(0)");
    close(f(&t[999]), f(&v["grid"]["t_end"]), 1e-9, "series end");
}

#[tokio::test]
async fn step_with_rate_feedback_is_monotonic_and_defaults_apply() {
    // Defaults: K = 300, ℓ = 25, Figure 1 (§4.1 Test 1b).
    let v = get("/api/step").await.json();
    assert_eq!(v["gain"], 300.0);
    assert_eq!(v["rate_gain"], 25.0);
    assert!(f(&v["step_info"]["overshoot"]) < 1e-6, "{}", v["step_info"]);
    assert_eq!(v["poles"].as_array().unwrap().len(), 6);
    let v = get("/api/step?gain=500&rate_gain=30&loop=fig23&points=50&t_end=2").await;
    assert_eq!(v.status, StatusCode::OK, "{}", v.text());
    let v = v.json();
    assert_eq!(v["loop"], "fig23");
    assert_eq!(v["series"]["time"].as_array().unwrap().len(), 50);
    // The grid ends on a whole number of its steps.
    close(f(&v["grid"]["t_end"]), 2.0, f(&v["grid"]["dt"]), "t_end");
}

#[tokio::test]
async fn step_svg_is_the_step_figure() {
    let texts = svg_texts(&get("/api/step.svg?gain=300&rate_gain=0").await);
    assert!(
        texts
            .iter()
            .any(|t| t == "Closed-loop step response (Figure 1)"),
        "{texts:?}"
    );
    assert!(
        texts.iter().any(|t| t.contains("K = 300, ℓ = 0")),
        "{texts:?}"
    );
    let texts = svg_texts(&get("/api/step.svg?loop=fig23").await);
    assert!(texts.iter().any(|t| t.contains("(Figure 23)")), "{texts:?}");
}

#[tokio::test]
async fn unstable_loop_is_422_for_json_and_svg() {
    // Above the critical gain 1192.353 the proportional loop is unstable.
    for path in ["/api/step", "/api/step.svg"] {
        let r = get(&format!("{path}?gain=1500&rate_gain=0")).await;
        let v = check_error(&r, StatusCode::UNPROCESSABLE_ENTITY, "unstable", None);
        assert!(v["error"].as_str().unwrap().contains("unstable"), "{v}");
        let pole = v["pole"].as_array().unwrap();
        assert!(f(&pole[0]) >= 0.0, "{v}");
    }
}

#[tokio::test]
async fn too_short_a_record_is_422_not_settled() {
    let r = get("/api/step?gain=300&rate_gain=0&t_end=0.01").await;
    let v = check_error(&r, StatusCode::UNPROCESSABLE_ENTITY, "not_settled", None);
    assert_eq!(v["field"], "t_end");
}

// ------------------------------------------------------------------------------------ locus

#[tokio::test]
async fn root_locus_svg_and_json() {
    let texts = svg_texts(&get("/api/rlocus.svg?gain=300&rate_gain=25").await);
    assert!(
        texts
            .iter()
            .any(|t| t == "Root locus against K — ℓ = 25 (Figure 1)"),
        "{texts:?}"
    );
    assert!(texts.iter().any(|t| t == "K = 300"), "{texts:?}");
    let texts = svg_texts(&get("/api/rlocus.svg?rate_gain=0&view=all&gain_max=2000").await);
    assert!(
        texts.iter().any(|t| t.contains("K ∈ [0, 2000]")),
        "{texts:?}"
    );

    let v = get("/api/rlocus?gain=300&rate_gain=0").await.json();
    let branches = v["branches"].as_array().unwrap();
    assert_eq!(branches.len(), 4);
    assert_eq!(v["gains"].as_array().unwrap().len(), 601);
    assert_eq!(v["current"].as_array().unwrap().len(), 4);
    // The jω crossing of the proportional locus is the critical gain.
    let crossing = &v["features"]["axis_crossings"][0];
    close(f(&crossing["gain"]), 1192.3530, 1e-3, "jω crossing gain");
}

// ------------------------------------------------------------------------------------ margins

#[tokio::test]
async fn margins_and_critical_gain_match_scipy() {
    let r = get("/api/margins?gain=300&rate_gain=0").await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text());
    let v = r.json();
    assert_eq!(v["stable"], true);
    close(f(&v["critical_gain"]), 1192.3530, 1e-3, "critical gain");
    // With ℓ = 0 the loop is K·G, so the gain margin is K_c / K.
    close(f(&v["gain_margin"]), 1192.3530 / 300.0, 1e-5, "gain margin");
    assert!(f(&v["phase_margin"]) > 0.0);
    assert!(f(&v["phase_crossover"]) > 0.0 && f(&v["gain_crossover"]) > 0.0);

    // An unstable loop still has margins: it says how far past the edge it is.
    let v = get("/api/margins?gain=1500&rate_gain=0").await.json();
    assert_eq!(v["stable"], false);
    assert!(f(&v["gain_margin"]) < 1.0);
    close(f(&v["critical_gain"]), 1192.3530, 1e-3, "critical gain");
}

// ------------------------------------------------------------------------------------ simulate

#[tokio::test]
async fn simulate_json_and_svg() {
    let q = "scenario=force-step&gain=300&rate_gain=25&t_end=0.6";
    let r = get(&format!("/api/simulate?{q}")).await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text());
    let v = r.json();
    assert_eq!(v["scenario"], "force-step");
    assert_eq!(v["options"]["loop"], "fig1");
    assert_eq!(v["options"]["t_end"], 0.6);
    let s = &v["summary"];
    // The thesis's −10 → −60 mV reference step (§2.4) read at 22 mV/N: 2.73 N.
    close(f(&s["setpoint"]), 0.060 / 0.022, 1e-9, "setpoint (N)");
    for key in ["peak_force", "final_force", "max_motor_current"] {
        assert!(s[key].is_number(), "{key}: {s}");
    }
    assert!(v["trace_rows"].as_u64().unwrap() > 1000);

    let texts = svg_texts(&get(&format!("/api/simulate.svg?{q}")).await);
    assert!(
        texts
            .iter()
            .any(|t| t.starts_with("Simulated force-step — K = 300, ℓ = 25")),
        "{texts:?}"
    );
    for axis in ["Force (N)", "Drive u (V)"] {
        assert!(texts.iter().any(|t| t == axis), "{axis}: {texts:?}");
    }
}

#[tokio::test]
async fn simulate_impact_with_the_firmware() {
    let r =
        get("/api/simulate?scenario=impact&controller=firmware&sample_rate=2000&t_end=0.4").await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text());
    let v = r.json();
    assert_eq!(v["scenario"], "impact");
    assert_eq!(v["options"]["sample_rate"], 2000.0);
    assert_eq!(v["options"]["controller"]["kind"], "firmware");
}

// ------------------------------------------------------------------------------------ tune

#[tokio::test]
async fn tune_finds_zero_overshoot_gains_in_the_box() {
    let r = get("/api/tune?gain_min=100&gain_max=600&rate_gain_min=0&rate_gain_max=60").await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text());
    let v = r.json();
    let best = &v["best"];
    let (k, l) = (f(&best["gain"]), f(&best["rate_gain"]));
    assert!(
        (100.0..=600.0).contains(&k) && (0.0..=60.0).contains(&l),
        "{best}"
    );
    assert!(f(&best["overshoot"]) <= 1e-6, "{best}");
    assert!(f(&best["rise_time"]) > 0.0);
    assert!(v["evaluations"].as_u64().unwrap() > 10);
    // The tuned gains really are what /api/step reports.
    let step = get(&format!("/api/step?gain={k}&rate_gain={l}"))
        .await
        .json();
    close(
        f(&step["step_info"]["rise_time"]),
        f(&best["rise_time"]),
        1e-9,
        "rise time at the tuned gains",
    );
}

#[tokio::test]
async fn tune_with_no_feasible_point_is_422_with_the_closest() {
    // Proportional only (ℓ = 0), K ≥ 1000: every response overshoots.
    let r = get("/api/tune?gain_min=1000&gain_max=1100&rate_gain_min=0&rate_gain_max=0").await;
    let v = check_error(&r, StatusCode::UNPROCESSABLE_ENTITY, "infeasible", None);
    assert!(v["closest"]["gain"].is_number(), "{v}");
}

// ------------------------------------------------------------------------------------ reproduce

#[tokio::test]
async fn reproduce_table() {
    let r = get("/api/reproduce").await;
    assert_eq!(r.status, StatusCode::OK);
    assert_eq!(r.content_type, "application/json");
    let v = r.json();
    close(
        f(&v["reproduction"]["critical_gain"]),
        1192.3530,
        1e-3,
        "critical gain",
    );
    let rows = v["rows"].as_array().unwrap();
    assert!(rows.len() >= 5);
    for row in rows {
        for key in [
            "id", "source", "quantity", "thesis", "model", "verdict", "note",
        ] {
            assert!(row[key].is_string(), "{key}: {row}");
        }
    }
}

// ------------------------------------------------------------------------------------ bad input

/// `(endpoint?query, field)`: each must be a 400 naming `field`.
const BAD_INPUT: &[(&str, &str)] = &[
    ("/api/step?gain=NaN", "gain"),
    ("/api/step?gain=nan", "gain"),
    ("/api/step?gain=", "gain"),
    ("/api/step?gain=%20", "gain"),
    ("/api/step?gain=abc", "gain"),
    ("/api/step?gain=0", "gain"),
    ("/api/step?gain=-300", "gain"),
    ("/api/step?gain=1e9", "gain"),
    ("/api/step?gain=inf", "gain"),
    ("/api/step?rate_gain=-inf", "rate_gain"),
    ("/api/step?rate_gain=1e5", "rate_gain"),
    ("/api/step?loop=fig2", "loop"),
    ("/api/step?plant=830*(s%2B5.2", "plant"),
    ("/api/step?plant=s%5E2%2F(s%2B1)", "plant"),
    ("/api/step?plant=((s%2B1)%5E2)%5E3", "plant"),
    ("/api/step?plant=1%2F(s%2B1)%5E30", "plant"),
    ("/api/step?plant=0", "plant"),
    ("/api/step?plant=1%2F0", "plant"),
    ("/api/step?plant=x%2B1", "plant"),
    ("/api/step?rate_sensor=s%5E3", "rate_sensor"),
    ("/api/step?rate_sensor=", "rate_sensor"),
    ("/api/step?gian=300", "gian"),
    ("/api/step?gain=1&gain=2", "gain"),
    ("/api/step?t_end=0", "t_end"),
    ("/api/step?t_end=1e3", "t_end"),
    ("/api/step?points=1.5", "points"),
    ("/api/step?points=1", "points"),
    ("/api/step.svg?gain=NaN", "gain"),
    ("/api/step.svg?points=10", "points"),
    ("/api/rlocus.svg?view=sideways", "view"),
    ("/api/rlocus.svg?gain_max=-1", "gain_max"),
    ("/api/rlocus?plant=s", "plant"),
    ("/api/margins?rate_gain=NaN", "rate_gain"),
    ("/api/margins?t_end=1", "t_end"),
    ("/api/simulate?scenario=bogus", "scenario"),
    ("/api/simulate?scenario=", "scenario"),
    ("/api/simulate?t_end=100", "t_end"),
    ("/api/simulate?scenario=dc-response&t_end=2", "t_end"),
    ("/api/simulate?gain=0", "gain"),
    ("/api/simulate?controller=fpga", "controller"),
    (
        "/api/simulate?controller=firmware&sample_rate=333",
        "sample_rate",
    ),
    ("/api/simulate?volts=100", "volts"),
    ("/api/simulate?gap=-1", "gap"),
    ("/api/simulate?seed=-1", "seed"),
    ("/api/simulate.svg?scenario=bogus", "scenario"),
    ("/api/tune?gain_min=600&gain_max=100", "gain_max"),
    (
        "/api/tune?rate_gain_min=10&rate_gain_max=0",
        "rate_gain_max",
    ),
    ("/api/tune?max_overshoot=-1", "max_overshoot"),
    ("/api/tune?monotonic=maybe", "monotonic"),
    ("/api/tune?objective=speed", "objective"),
    ("/api/tune?plant=s%5E2", "plant"),
];

#[tokio::test]
async fn bad_input_is_400_naming_the_field() {
    for (uri, field) in BAD_INPUT {
        let r = get(uri).await;
        assert_eq!(r.status, StatusCode::BAD_REQUEST, "{uri}: {}", r.text());
        let v = check_error(&r, StatusCode::BAD_REQUEST, "bad_parameter", Some(field));
        let message = v["error"].as_str().unwrap();
        assert!(message.starts_with(field), "{uri}: {message}");
    }
}

#[tokio::test]
async fn error_messages_say_what_is_wrong() {
    let cases = [
        ("/api/step?gain=NaN", "not a finite number"),
        ("/api/step?gain=0", "K = 0 leaves no loop"),
        ("/api/step?gain=1e9", "out of range"),
        ("/api/step?gain=", "empty"),
        ("/api/step?plant=830*(s%2B5.2", "does not parse"),
        ("/api/step?plant=s%5E2%2F(s%2B1)", "not proper"),
        ("/api/step?plant=1%2F(s%2B1)%5E30", "order 30 is above 20"),
        ("/api/step?plant=((s%2B1)%5E2)%5E3", "a power of a group"),
        ("/api/step?gian=300", "unknown parameter"),
        ("/api/simulate?scenario=bogus", "unknown scenario"),
    ];
    for (uri, words) in cases {
        let v = get(uri).await.json();
        let message = v["error"].as_str().unwrap();
        assert!(message.contains(words), "{uri}: {message}");
    }
    let v = get("/api/step?gain=abc").await.json();
    assert_eq!(v["value"], "abc");
    assert!(v["expected"].as_str().unwrap().contains("(0, 100000]"));
}

#[tokio::test]
async fn long_expressions_are_refused_before_parsing() {
    let long = format!("1/({}1)", "s+".repeat(250));
    let r = get(&format!(
        "/api/margins?plant={}",
        long.replace('+', "%2B").replace('/', "%2F")
    ))
    .await;
    let v = check_error(&r, StatusCode::BAD_REQUEST, "bad_parameter", Some("plant"));
    assert!(v["error"].as_str().unwrap().contains("too long"), "{v}");
    // A nested power that would take minutes to multiply out is refused at once.
    let r = get("/api/step?plant=(((s%2B1)%5E64)%5E64)%5E64").await;
    check_error(&r, StatusCode::BAD_REQUEST, "bad_parameter", Some("plant"));
}

/// Odd values in every parameter of the cheap endpoints: the answer is always a documented 200,
/// 400 or 422, never a 500.
#[tokio::test]
async fn odd_values_never_give_a_500() {
    let values = [
        "",
        " ",
        "NaN",
        "-inf",
        "1e400",
        "-0",
        "0x10",
        "%25",
        "s",
        "((",
        ")",
        "1/0",
        "s/0",
        "1e308*1e308*s",
        "1e-320",
        "1/(s-s)",
        "s^-3",
        "1/s^64",
        "1/(s^2+1)",
        "1/(s-1)",
        "(s)",
        "\u{00e9}",
        "%FF",
        "999999999999999999999",
        "3",
        "-3",
    ];
    let endpoints = [
        "/api/step",
        "/api/step.svg",
        "/api/rlocus.svg",
        "/api/margins",
    ];
    for endpoint in endpoints {
        for name in ["gain", "rate_gain", "loop", "plant", "rate_sensor"] {
            for value in values {
                let encoded: String =
                    form_urlencoded::byte_serialize(value.as_bytes()).collect::<String>();
                // "%FF" and "%25" are sent raw too: invalid UTF-8 and a literal '%'.
                for q in [format!("{name}={encoded}"), format!("{name}={value}")] {
                    if q.contains(' ') {
                        continue;
                    }
                    let r = get(&format!("{endpoint}?{q}")).await;
                    assert!(
                        matches!(r.status.as_u16(), 200 | 400 | 422),
                        "{endpoint}?{q}: {} {}",
                        r.status,
                        String::from_utf8_lossy(&r.body)
                    );
                    if r.status != StatusCode::OK {
                        let v = r.json();
                        assert!(v["error"].is_string() && v["kind"].is_string());
                    }
                }
            }
        }
    }
}

// ------------------------------------------------------------------------------------ serve

#[tokio::test]
async fn serve_binds_loopback_and_reports_a_taken_port() {
    let taken = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let port = taken.local_addr().unwrap().port();
    match piezogrip_dashboard::serve(port).await {
        Err(piezogrip_dashboard::Error::Bind { addr, .. }) => {
            assert_eq!(addr.to_string(), format!("127.0.0.1:{port}"));
        }
        other => panic!("expected a bind error, got {other:?}"),
    }
}

/// Issue 16: `/api/step?gain=1e-320` hung a worker (and every later `/api/tune` behind it); a
/// documented range's end (`gap=0`) must work.
#[tokio::test]
async fn subnormal_gain_is_refused_and_the_server_keeps_answering() {
    for uri in [
        "/api/step?gain=1e-320",
        "/api/margins?gain=5e-324",
        "/api/rlocus?gain_max=1e-320",
    ] {
        let r = get(uri).await;
        check_error(&r, StatusCode::BAD_REQUEST, "bad_parameter", None);
    }
    let r = get("/api/margins").await;
    assert_eq!(r.status, StatusCode::OK);
}

/// `gap=0` was documented ([0, 0.05] m) but failed inside the simulator (422): the documented
/// range is now the simulator's, its ends work and 0 is a 400 naming the range.
#[tokio::test]
async fn documented_gap_range_works_at_its_ends() {
    for gap in ["0.05", "1e-6"] {
        let r = get(&format!(
            "/api/simulate?scenario=impact&gap={gap}&t_end=0.2"
        ))
        .await;
        assert_eq!(r.status, StatusCode::OK, "gap {gap}: {}", r.text());
    }
    let r = get("/api/simulate?scenario=impact&gap=0&t_end=0.2").await;
    let v = check_error(&r, StatusCode::BAD_REQUEST, "bad_parameter", Some("gap"));
    assert!(v["expected"].as_str().unwrap().contains("(0, 0.05]"), "{v}");
}
