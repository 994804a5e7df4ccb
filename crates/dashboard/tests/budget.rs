//! The request budget and deadline (issue 16, item 7), through the real router.
//!
//! The estimates are checked against their documented formulas with numbers that do not come
//! from the code: the simulator's integrator step of the Rhino XR-1 apparatus is 20 µs, so 1 s
//! of simulated time is 50,000 steps, and a step costs `SIM_STEP_SECONDS`; the thesis's loop
//! (eq. (3) of order 4 with eq. (4) of order 2) has 6 closed-loop states.

use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use http_body_util::BodyExt;
use piezogrip_dashboard::budget::{
    DEFAULT_BUDGET_SECONDS, SAMPLE_STATE_SECONDS, SIM_OVERHEAD_SECONDS, SIM_STEP_SECONDS,
    STEP_OVERHEAD_SECONDS,
};
use piezogrip_dashboard::{Limits, app, app_with};
use serde_json::Value;
use std::time::Duration;
use tower::ServiceExt;

async fn get_on(router: &axum::Router, uri: &str) -> (StatusCode, Value) {
    let request = Request::get(uri)
        .header(header::HOST, "127.0.0.1")
        .body(Body::empty())
        .unwrap();
    // A hang detector, not a timing: every request here finishes in well under a second in a
    // release build.
    let response = tokio::time::timeout(Duration::from_secs(120), router.clone().oneshot(request))
        .await
        .unwrap_or_else(|_| panic!("{uri} hung"))
        .unwrap();
    let status = response.status();
    let body = response.into_body().collect().await.unwrap().to_bytes();
    let value = serde_json::from_slice(&body)
        .unwrap_or_else(|e| panic!("{uri}: not JSON ({e}): {}", String::from_utf8_lossy(&body)));
    (status, value)
}

fn budget(seconds: f64) -> Limits {
    Limits {
        budget_seconds: seconds,
        ..Limits::default()
    }
}

#[tokio::test]
async fn a_simulation_just_over_the_budget_is_422_with_its_estimate_and_one_under_runs() {
    // 1 s at 20 µs: 50,000 steps.
    let estimate = SIM_OVERHEAD_SECONDS + 50_000.0 * SIM_STEP_SECONDS;
    let uri = "/api/simulate?scenario=force-step&t_end=1";
    let (status, v) = get_on(&app_with(budget(0.99 * estimate)), uri).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["kind"], "over_budget");
    assert_eq!(v["field"], "t_end");
    let seen = v["estimate"]["seconds"].as_f64().unwrap();
    assert!((seen - estimate).abs() <= 1e-9 * estimate, "{v}");
    let limit = v["limit"]["seconds"].as_f64().unwrap();
    assert!((limit - 0.99 * estimate).abs() <= 1e-12, "{v}");
    let message = v["error"].as_str().unwrap();
    assert!(
        message.contains("t_end") && message.contains("budget"),
        "{message}"
    );

    let (status, v) = get_on(&app_with(budget(1.01 * estimate)), uri).await;
    assert_eq!(status, StatusCode::OK, "{v}");
    assert_eq!(v["summary"]["status"], "settled", "{v}");
}

#[tokio::test]
async fn dc_response_is_costed_over_its_54_levels() {
    // 54 levels of 0.1 s: 5.4 s simulated, 270,000 steps.
    let estimate = SIM_OVERHEAD_SECONDS + 270_000.0 * SIM_STEP_SECONDS;
    let uri = "/api/simulate?scenario=dc-response&t_end=0.1";
    let (status, v) = get_on(&app_with(budget(0.99 * estimate)), uri).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    let seen = v["estimate"]["seconds"].as_f64().unwrap();
    assert!((seen - estimate).abs() <= 1e-9 * estimate, "{v}");
}

#[tokio::test]
async fn a_step_is_costed_by_its_samples_and_states() {
    // Ask once with room to spare for the grid the response uses, then set the budget on
    // either side of (grid + drawn points) × 6 states.
    let uri = "/api/step?t_end=2&points=500";
    let (status, v) = get_on(&app(), uri).await;
    assert_eq!(status, StatusCode::OK, "{v}");
    assert_eq!(v["poles"].as_array().unwrap().len(), 6);
    let grid = v["grid"]["points"].as_f64().unwrap();
    let estimate = STEP_OVERHEAD_SECONDS + (grid + 500.0) * 6.0 * SAMPLE_STATE_SECONDS;
    let (status, v) = get_on(&app_with(budget(0.99 * estimate)), uri).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["field"], "t_end");
    let seen = v["estimate"]["seconds"].as_f64().unwrap();
    assert!((seen - estimate).abs() <= 1e-9 * estimate, "{v}");
    let (status, _) = get_on(&app_with(budget(1.01 * estimate)), uri).await;
    assert_eq!(status, StatusCode::OK);
}

#[tokio::test]
async fn a_high_order_tune_is_refused_under_the_default_budget() {
    // A plant of order 20 with the order-2 sensor: a loop of order 22, whose tune the default
    // budget refuses (its estimate grows with the cube of the order), naming the plant.
    let plant = "1/((s+1)*(s+2)*(s+3)*(s+4)*(s+5)*(s+6)*(s+7)*(s+8)*(s+9)*(s+10)*(s+11)*(s+12)*(s+13)*(s+14)*(s+15)*(s+16)*(s+17)*(s+18)*(s+19)*(s+20))";
    let uri = format!(
        "/api/tune?plant={}",
        form_urlencoded::byte_serialize(plant.as_bytes()).collect::<String>()
    );
    let (status, v) = get_on(&app(), &uri).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{v}");
    assert_eq!(v["kind"], "over_budget");
    assert_eq!(v["field"], "plant");
    assert!(v["estimate"]["seconds"].as_f64().unwrap() > DEFAULT_BUDGET_SECONDS);
    assert_eq!(v["limit"]["seconds"], DEFAULT_BUDGET_SECONDS);
}

#[tokio::test]
async fn work_past_the_deadline_is_504_and_the_next_request_is_answered() {
    let router = app_with(Limits {
        deadline: Duration::from_millis(1),
        ..Limits::default()
    });
    let (status, v) = get_on(&router, "/api/tune").await;
    assert_eq!(status, StatusCode::GATEWAY_TIMEOUT, "{v}");
    assert_eq!(v["kind"], "deadline");
    assert_eq!(v["deadline"], 0.001);
    // The cancelled tune has given back its worker: with a sane deadline on a fresh app, the
    // heavy queue is unaffected; on this one every request is still answered (504, not a hang).
    for _ in 0..3 {
        let (status, v) = get_on(&router, "/api/tune").await;
        assert!(
            status == StatusCode::GATEWAY_TIMEOUT || status == StatusCode::SERVICE_UNAVAILABLE,
            "{status} {v}"
        );
    }
}

#[tokio::test]
async fn the_pathological_requests_of_issue_16_never_hang_a_later_one() {
    let router = app();
    let subnormal_plant = form_urlencoded::byte_serialize(b"1e-320/(s+1)").collect::<String>();
    for uri in [
        "/api/step?gain=1e-320".to_string(),
        "/api/step.svg?gain=1e-320".to_string(),
        "/api/rlocus?gain=1e-320".to_string(),
        "/api/rlocus?gain_max=1e-320".to_string(),
        "/api/margins?gain=1e-320".to_string(),
        "/api/tune?gain_min=1e-320&gain_max=1e-310".to_string(),
        format!("/api/step?plant={subnormal_plant}"),
        format!("/api/tune?plant={subnormal_plant}"),
        "/api/simulate?scenario=dc-response&t_end=1e-5".to_string(),
        "/api/simulate?gain=1e-320".to_string(),
        "/api/step?t_end=1e-320".to_string(),
    ] {
        let (status, v) = get_on(&router, &uri).await;
        assert!(
            status == StatusCode::BAD_REQUEST || status == StatusCode::UNPROCESSABLE_ENTITY,
            "{uri}: {status} {v}"
        );
    }
    // The tuner still answers, with the thesis box's zero-overshoot optimum.
    let (status, v) = get_on(&router, "/api/tune").await;
    assert_eq!(status, StatusCode::OK, "{v}");
    assert!(v["best"]["overshoot"].as_f64().unwrap() <= 1e-6, "{v}");
}

#[tokio::test]
async fn the_tune_estimate_counts_at_least_the_evaluations_a_tune_makes() {
    // The estimate's evaluation count errs high: the tuner's own count on the thesis box and a
    // wide box, with and without the monotonic constraint, stays under it.
    let router = app();
    for uri in [
        "/api/tune",
        "/api/tune?monotonic=true",
        "/api/tune?gain_min=1&gain_max=100000&rate_gain_min=-100&rate_gain_max=1000",
        "/api/tune?loop=fig23&max_overshoot=5&objective=settling_time",
    ] {
        let (status, v) = get_on(&router, uri).await;
        if status == StatusCode::OK {
            let n = v["evaluations"].as_f64().unwrap();
            println!("{uri}: {n} evaluations");
            assert!(
                n <= piezogrip_dashboard::budget::TUNE_EVALUATIONS,
                "{uri}: {n} evaluations"
            );
        } else {
            assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{uri}: {v}");
        }
    }
}
