//! `/api/openapi.json` against the real router: every route it serves is documented and every
//! documented path is served; every parameter a route accepts is documented and every
//! documented parameter is accepted, with its example value, by its route.
//!
//! The router's own lists are read through HTTP, not from the document: a parameter a route
//! does not know is refused with 400 and `expected: "one of: …"`, the route's accepted names;
//! an unknown path is a 404 listing the endpoints the router serves.

use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use http_body_util::BodyExt;
use piezogrip_dashboard::{app, routes};
use serde_json::Value;
use std::collections::BTreeSet;
use tower::ServiceExt;

async fn get(router: &axum::Router, uri: &str) -> (StatusCode, Vec<u8>) {
    let request = Request::get(uri)
        .header(header::HOST, "127.0.0.1")
        .body(Body::empty())
        .unwrap();
    let response = router.clone().oneshot(request).await.unwrap();
    let status = response.status();
    let body = response.into_body().collect().await.unwrap().to_bytes();
    (status, body.to_vec())
}

async fn document(router: &axum::Router) -> Value {
    let (status, body) = get(router, "/api/openapi.json").await;
    assert_eq!(status, StatusCode::OK);
    serde_json::from_slice(&body).expect("the document is JSON")
}

fn params_of(doc: &Value, path: &str) -> Vec<Value> {
    doc["paths"][path]["get"]["parameters"]
        .as_array()
        .unwrap_or_else(|| panic!("{path}: no parameter list"))
        .clone()
}

fn encode(v: &Value) -> String {
    let text = match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    form_urlencoded::byte_serialize(text.as_bytes()).collect()
}

#[tokio::test]
async fn every_route_is_documented_and_every_documented_path_is_served() {
    let router = app();
    let doc = document(&router).await;
    assert_eq!(doc["openapi"], "3.1.0");
    assert_eq!(doc["info"]["version"], env!("CARGO_PKG_VERSION"));
    let documented: BTreeSet<String> = doc["paths"].as_object().unwrap().keys().cloned().collect();
    let served: BTreeSet<String> = routes().iter().map(|s| s.to_string()).collect();
    assert_eq!(documented, served);
    // The router's 404 names what it serves under /api: the same list.
    let (status, body) = get(&router, "/api/no-such-route").await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    let listed: BTreeSet<String> = serde_json::from_slice::<Value>(&body).unwrap()["endpoints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    let api: BTreeSet<String> = documented
        .iter()
        .filter(|p| p.starts_with("/api/"))
        .cloned()
        .collect();
    assert_eq!(listed, api);
    // Each documented path answers (not 404) with a content type the document names for 200.
    for path in &documented {
        if path == "/api/tune" || path == "/api/reproduce" {
            continue; // answered by the parameter test below / the api tests (slow in debug)
        }
        let (status, _) = get(&router, path).await;
        assert_eq!(status, StatusCode::OK, "{path}");
        let op = &doc["paths"][path]["get"];
        assert!(op["responses"]["200"]["content"].is_object(), "{path}");
        if path.starts_with("/api/") && path != "/api/openapi.json" {
            for code in ["400", "422", "503", "504"] {
                assert!(op["responses"][code].is_object(), "{path}: {code}");
            }
        }
    }
}

#[tokio::test]
async fn every_parameter_is_documented_with_type_unit_and_range_and_accepted() {
    let router = app();
    let doc = document(&router).await;
    for path in routes().iter().filter(|p| p.starts_with("/api/")) {
        let params = params_of(&doc, path);
        let documented: BTreeSet<String> = params
            .iter()
            .map(|p| p["name"].as_str().unwrap().to_string())
            .collect();
        // What the route accepts, from its own refusal of an unknown name.
        let (status, body) = get(&router, &format!("{path}?zz_unknown=1")).await;
        assert_eq!(status, StatusCode::BAD_REQUEST, "{path}");
        let v: Value = serde_json::from_slice(&body).unwrap();
        assert_eq!(v["field"], "zz_unknown");
        let expected = v["expected"].as_str().unwrap();
        let accepted: BTreeSet<String> = match expected.strip_prefix("one of: ") {
            Some(list) => list.split(", ").map(str::to_string).collect(),
            None => {
                assert!(expected.starts_with("no parameters"), "{expected}");
                BTreeSet::new()
            }
        };
        assert_eq!(documented, accepted, "{path}");
        for p in &params {
            let name = p["name"].as_str().unwrap();
            assert_eq!(p["in"], "query", "{path} {name}");
            let schema = &p["schema"];
            let ty = schema["type"].as_str().unwrap();
            assert!(p["x-unit"].is_string(), "{path} {name}: no unit");
            assert!(p["description"].as_str().is_some_and(|d| d.len() > 10));
            if ty == "number" || ty == "integer" {
                assert!(
                    schema.get("minimum").is_some() || schema.get("exclusiveMinimum").is_some(),
                    "{path} {name}: no lower end"
                );
                if name != "seed" {
                    assert!(schema["maximum"].is_number(), "{path} {name}: no upper end");
                }
            }
            if let Some(options) = schema["enum"].as_array() {
                assert!(options.contains(&p["example"]), "{path} {name}");
            }
            // The example is accepted: the parameter alone (a simulation kept short).
            let mut query = format!("{name}={}", encode(&p["example"]));
            if path.starts_with("/api/simulate") && name != "t_end" {
                query.push_str("&t_end=0.2");
            }
            let (status, body) = get(&router, &format!("{path}?{query}")).await;
            assert_eq!(
                status,
                StatusCode::OK,
                "{path}?{query}: {}",
                String::from_utf8_lossy(&body[..body.len().min(400)])
            );
            // A value past a documented end is refused, naming the parameter.
            if let Some(hi) = schema["maximum"].as_f64() {
                let over = if hi == 0.0 { 1.0 } else { hi * 2.0 };
                let (status, body) = get(&router, &format!("{path}?{name}={over}")).await;
                assert_eq!(status, StatusCode::BAD_REQUEST, "{path}?{name}={over}");
                let v: Value = serde_json::from_slice(&body).unwrap();
                assert_eq!(v["field"], name);
            }
        }
    }
}
