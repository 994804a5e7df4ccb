//! `GET /api/reproduce`: the thesis-comparison claims table (computed once per app).

use super::{AppState, Pool, params, run};
use crate::error::{Error, Result};
use axum::body::Bytes;
use axum::extract::{RawQuery, State};
use axum::http::header;
use axum::response::{IntoResponse, Response};
use serde_json::{Value, json};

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

pub(super) async fn reproduce_json(
    State(state): State<AppState>,
    RawQuery(q): RawQuery,
) -> Response {
    let served = state.served();
    if let Err(e) = params(&served, &q, &[]) {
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
