//! `GET /api/openapi.json`: the API's OpenAPI 3.1 document.

use crate::params::Params;
use axum::extract::RawQuery;
use axum::http::header;
use axum::response::{IntoResponse, Response};
use std::sync::OnceLock;

/// The OpenAPI 3.1 document of this API, written by hand (`assets/openapi.json`) and checked
/// against the router by `tests/openapi.rs`.
const OPENAPI: &str = include_str!("../../assets/openapi.json");

pub(super) async fn openapi_json(RawQuery(q): RawQuery) -> Response {
    if let Err(e) = Params::parse(q.as_deref(), &[]) {
        return e.into_response();
    }
    static DOC: OnceLock<String> = OnceLock::new();
    let doc = DOC.get_or_init(|| OPENAPI.replace("{{VERSION}}", env!("CARGO_PKG_VERSION")));
    ([(header::CONTENT_TYPE, "application/json")], doc.as_str()).into_response()
}
