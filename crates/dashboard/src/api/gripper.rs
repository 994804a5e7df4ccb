//! `GET /api/gripper`: the gripper served — its name, file, model with its poles and zeros,
//! and the controller defaults every other endpoint uses.

use super::{AppState, json_response, light, pair};
use crate::error::Error;
use axum::extract::{RawQuery, State};
use axum::response::Response;
use serde_json::json;

pub(super) async fn gripper_json(State(state): State<AppState>, RawQuery(q): RawQuery) -> Response {
    json_response(
        light(&state, "gripper", q, Vec::new(), |p, _| {
            let g = p.served();
            let (plant, rate_sensor) = g.models()?;
            let roots = |what: &'static str, r: piezogrip_lti::Result<Vec<piezogrip_lti::C64>>| {
                r.map(|v| v.iter().map(pair).collect::<Vec<_>>())
                    .map_err(|e| Error::Computation {
                        what,
                        reason: e.to_string(),
                    })
            };
            Ok(json!({
                "name": g.name,
                "file": g.file,
                "model_source": g.model_source,
                "plant": g.plant,
                "plant_poles": roots("the plant's poles", plant.poles())?,
                "plant_zeros": roots("the plant's zeros", plant.zeros())?,
                "rate_sensor": g.rate_sensor,
                "rate_sensor_poles": roots("the rate sensor's poles", rate_sensor.poles())?,
                "rate_sensor_zeros": roots("the rate sensor's zeros", rate_sensor.zeros())?,
                "loop": g.law.name(),
                "gain": g.gain,
                "rate_gain": g.rate_gain,
                "sample_rate": g.sample_rate,
                "tune_box": g.tune_box(),
                "thesis": g.is_thesis(),
                "apparatus": g.apparatus.name,
            }))
        })
        .await,
    )
}
