//! The dashboard serving a gripper unlike the thesis's (`piezogrip --gripper FILE dashboard`):
//! plant `1200 (s + 4) / (s (s + 80)(s + 40)(s + 12))` (issue 11's user), Figure 23, K = 150,
//! ℓ = 10, 2 kHz.
//!
//! Checked against numbers computed here without `lti`: the plant's poles and zero are its
//! factors; the closed loop's poles are checked as roots of the characteristic polynomial
//! `d_G d_R + K n_G d_R + ℓ n_G n_R` (Figure 23), multiplied out by hand below and evaluated by
//! Horner's rule; its DC gain is 1 (type 1 plant, R(0) = 0).

use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use http_body_util::BodyExt;
use piezogrip_dashboard::{Limits, Served, app_for};
use serde_json::Value;
use tower::ServiceExt;

const PLANT: &str = "1200*(s+4)/(s*(s+80)*(s+40)*(s+12))";
const NAME: &str = "Bench gripper B-2 (stiff jaws)";
const FILE: &str = "grippers/b2.toml";

fn served() -> Served {
    let mut apparatus = piezogrip_plant::Apparatus::rhino_xr1();
    apparatus.name = NAME.into();
    Served {
        name: NAME.into(),
        file: Some(FILE.into()),
        model_source: "identified from b2-steps.csv".into(),
        plant: PLANT.into(),
        rate_sensor: piezogrip_thesis::RATE_SENSOR_EXPR.into(),
        law: piezogrip_thesis::LoopKind::Fig23,
        gain: 150.0,
        rate_gain: 10.0,
        sample_rate: 2000.0,
        apparatus,
    }
}

async fn get(uri: &str) -> (StatusCode, String) {
    let request = Request::get(uri)
        .header(header::HOST, "127.0.0.1")
        .body(Body::empty())
        .unwrap();
    let response = app_for(served(), Limits::default())
        .oneshot(request)
        .await
        .unwrap();
    let status = response.status();
    let body = response.into_body().collect().await.unwrap().to_bytes();
    (status, String::from_utf8(body.to_vec()).unwrap())
}

async fn json(uri: &str) -> Value {
    let (status, body) = get(uri).await;
    assert_eq!(status, StatusCode::OK, "{uri}: {body}");
    serde_json::from_str(&body).unwrap()
}

fn roots(v: &Value) -> Vec<(f64, f64)> {
    let mut r: Vec<(f64, f64)> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
        .collect();
    r.sort_by(|a, b| b.0.total_cmp(&a.0));
    r
}

/// Product of two polynomials, descending coefficients.
fn mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut c = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            c[i + j] += x * y;
        }
    }
    c
}

fn add(a: &[f64], b: &[f64]) -> Vec<f64> {
    let n = a.len().max(b.len());
    let pad = |p: &[f64]| {
        let mut v = vec![0.0; n - p.len()];
        v.extend_from_slice(p);
        v
    };
    pad(a).iter().zip(pad(b)).map(|(x, y)| x + y).collect()
}

fn scale(a: &[f64], k: f64) -> Vec<f64> {
    a.iter().map(|x| k * x).collect()
}

/// |p(z)| by Horner's rule, with the magnitude of its terms (for a relative residual).
fn horner(p: &[f64], (re, im): (f64, f64)) -> (f64, f64) {
    let (mut a, mut b, mut size) = (0.0f64, 0.0f64, 0.0f64);
    let r = re.hypot(im);
    for (i, c) in p.iter().enumerate() {
        let (na, nb) = (a * re - b * im + c, a * im + b * re);
        a = na;
        b = nb;
        size += c.abs() * r.powi((p.len() - 1 - i) as i32);
    }
    (a.hypot(b), size)
}

#[tokio::test]
async fn api_gripper_answers_the_served_gripper_with_its_own_poles() {
    let g = json("/api/gripper").await;
    assert_eq!(g["name"], NAME);
    assert_eq!(g["file"], FILE);
    assert_eq!(g["model_source"], "identified from b2-steps.csv");
    assert_eq!(g["loop"], "fig23");
    assert_eq!(g["gain"], 150.0);
    assert_eq!(g["rate_gain"], 10.0);
    assert_eq!(g["sample_rate"], 2000.0);
    assert_eq!(g["apparatus"], NAME);
    // The factors of the plant.
    let poles = roots(&g["plant_poles"]);
    for (got, want) in poles.iter().zip([0.0, -12.0, -40.0, -80.0]) {
        assert!(
            (got.0 - want).abs() < 1e-6 * want.abs().max(1.0),
            "{poles:?}"
        );
        assert!(got.1.abs() < 1e-6, "{poles:?}");
    }
    assert_eq!(poles.len(), 4);
    let zeros = roots(&g["plant_zeros"]);
    assert_eq!(zeros.len(), 1);
    assert!((zeros[0].0 + 4.0).abs() < 1e-9, "{zeros:?}");
    // R(s) = 1e6 s / (s² + 1.4e4 s + 1.8e9): poles −7000 ± j·sqrt(1.8e9 − 7000²).
    let rp = roots(&g["rate_sensor_poles"]);
    let wd = (1.8e9f64 - 7000.0 * 7000.0).sqrt();
    for p in &rp {
        assert!((p.0 + 7000.0).abs() < 1e-6 * 7000.0, "{rp:?}");
        assert!((p.1.abs() - wd).abs() < 1e-6 * wd, "{rp:?}");
    }
    // No parameter is accepted.
    let (status, body) = get("/api/gripper?gain=3").await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "{body}");
}

#[tokio::test]
async fn the_step_response_is_the_served_grippers_closed_loop() {
    let s = json("/api/step").await;
    assert_eq!(s["loop"], "fig23");
    assert_eq!(s["gain"], 150.0);
    assert_eq!(s["rate_gain"], 10.0);
    // Figure 23: 1 + G (K + ℓ R) = 0, i.e. d_G d_R + K n_G d_R + ℓ n_G n_R = 0.
    let d_g = mul(
        &mul(&[1.0, 0.0], &[1.0, 80.0]),
        &mul(&[1.0, 40.0], &[1.0, 12.0]),
    );
    let n_g = [1200.0, 4800.0];
    let (n_r, d_r) = ([1e6, 0.0], [1.0, 1.4e4, 1.8e9]);
    let ch = add(
        &add(&mul(&d_g, &d_r), &scale(&mul(&n_g, &d_r), 150.0)),
        &scale(&mul(&n_g, &n_r), 10.0),
    );
    let poles = s["poles"].as_array().unwrap();
    assert_eq!(poles.len(), ch.len() - 1);
    for p in poles {
        let z = (p["re"].as_f64().unwrap(), p["im"].as_f64().unwrap());
        let (residual, size) = horner(&ch, z);
        assert!(
            residual <= 1e-8 * size,
            "pole {z:?}: |p(z)| = {residual:e} of {size:e}"
        );
        assert!(z.0 < 0.0, "{z:?}");
    }
    // Type 1 plant and R(0) = 0: the closed loop's DC gain is 1.
    let ss = s["step_info"]["steady_state_value"].as_f64().unwrap();
    assert!((ss - 1.0).abs() < 1e-9, "{ss}");
    // An explicit parameter still wins over the gripper's default.
    let s = json("/api/step?loop=fig1&gain=100").await;
    assert_eq!(
        (s["loop"].as_str(), s["gain"].as_f64()),
        (Some("fig1"), Some(100.0))
    );
}

#[tokio::test]
async fn the_page_names_the_gripper_and_starts_from_its_settings() {
    let (status, html) = get("/").await;
    assert_eq!(status, StatusCode::OK);
    let header = &html[html.find("<header>").unwrap()..html.find("</header>").unwrap()];
    assert!(header.contains(NAME), "{header}");
    assert!(header.contains(FILE), "{header}");
    assert!(header.contains("identified from b2-steps.csv"), "{header}");
    assert!(
        !header.contains("eq. (3)"),
        "the thesis's plant named: {header}"
    );
    assert!(html.contains(&format!("<title>piezogrip dashboard — {NAME}</title>")));
    assert!(html.contains(r#"name="gain" min="0" max="100000" step="any" value="150""#));
    assert!(html.contains(r#"name="rate_gain" min="-10000" max="10000" step="any" value="10""#));
    assert!(html.contains(r#"value="fig23" checked"#));
    assert!(html.contains("firmware (digital, 2000 Hz)"));
    // The plant's input holds this plant (its reset default too).
    assert!(html.contains(&format!(
        r#"name="plant" value="{PLANT}" data-default="{PLANT}""#
    )));
}

#[tokio::test]
async fn the_simulation_runs_the_served_apparatus_at_its_sample_rate() {
    let s = json("/api/simulate?controller=firmware&t_end=0.3").await;
    let o = &s["options"];
    assert_eq!(o["sample_rate"], 2000.0, "{o}");
    assert_eq!(o["controller"]["kind"], "firmware", "{o}");
    assert_eq!(o["controller"]["sample_period"], 0.0005, "{o}");
    assert_eq!(
        (o["gain"].as_f64(), o["loop"].as_str()),
        (Some(150.0), Some("fig23"))
    );
    // The served apparatus runs, not the thesis's: a softer object (a tenth of the stiffness)
    // reaches the same force later.
    let mut soft = served();
    soft.apparatus.object.stiffness /= 10.0;
    let q = "/api/simulate?scenario=impact&gain=150&rate_gain=10&loop=fig23&t_end=0.5";
    let answer = |g: Served| async move {
        let request = Request::get(q)
            .header(header::HOST, "127.0.0.1")
            .body(Body::empty())
            .unwrap();
        let r = app_for(g, Limits::default())
            .oneshot(request)
            .await
            .unwrap();
        let b = r.into_body().collect().await.unwrap().to_bytes();
        serde_json::from_slice::<Value>(&b).unwrap()
    };
    let (stiff, soft) = (answer(served()).await, answer(soft).await);
    assert_ne!(stiff["summary"], soft["summary"], "{stiff}");
}

#[test]
fn a_gripper_the_dashboard_cannot_serve_is_refused_naming_the_field() {
    let mut s = served();
    s.sample_rate = 20.0;
    let e = s.validate().unwrap_err().to_string();
    assert!(e.contains("sample_rate") && e.contains("20"), "{e}");
    let mut s = served();
    s.gain = 0.0;
    assert!(s.validate().unwrap_err().to_string().contains("gain"));
    assert!(served().validate().is_ok());
}

/// The tuner's box and the gain presets are the served gripper's: the page's tune form and
/// `/api/tune` without a box use `GainBox::default_for` of its K = 150, ℓ = 10 — worked by hand
/// from the rule (the thesis's 50..1200, 0..80 is its K = 300, ℓ = 25 scaled by 1/6..4 and
/// 0..3.2): K 25..600, ℓ 0..40 — and the thesis's §4.1 presets are not offered.
#[tokio::test]
async fn the_tuner_box_and_presets_are_the_served_grippers() {
    assert_eq!(
        piezogrip_tune::GainBox::default_for(150.0, 10.0),
        piezogrip_tune::GainBox {
            gain: (25.0, 600.0),
            rate_gain: (0.0, 40.0)
        }
    );
    let (status, html) = get("/").await;
    assert_eq!(status, StatusCode::OK);
    for (name, v) in [
        ("gain_min", "25"),
        ("gain_max", "600"),
        ("rate_gain_min", "0"),
        ("rate_gain_max", "40"),
    ] {
        assert!(
            html.contains(&format!(r#"name="{name}" value="{v}""#)),
            "{name} is not {v}"
        );
    }
    assert!(
        !html.contains("Thesis §4.1"),
        "the thesis's presets offered"
    );
    assert!(!html.contains(r#"data-gain="500""#));
    assert!(html.contains(
        r#"<button type="button" data-gain="150" data-rate-gain="10">K 150, ℓ 10</button>"#
    ));
    let g = json("/api/gripper").await;
    assert_eq!(g["thesis"], false);
    assert_eq!(g["tune_box"]["gain"], serde_json::json!([25.0, 600.0]));
    assert_eq!(g["tune_box"]["rate_gain"], serde_json::json!([0.0, 40.0]));
    let t = json("/api/tune").await;
    assert_eq!(t["bounds"]["gain"], serde_json::json!([25.0, 600.0]), "{t}");
    assert_eq!(
        t["bounds"]["rate_gain"],
        serde_json::json!([0.0, 40.0]),
        "{t}"
    );
    // The optimum lies in that box, and its edges (if any) are reported.
    let k = t["best"]["gain"].as_f64().unwrap();
    assert!((25.0..=600.0).contains(&k), "{t}");
    assert!(t["edges"].is_array(), "{t}");
}
