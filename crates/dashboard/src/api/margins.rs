//! `GET /api/margins`: gain and phase margins, the critical gain and the stability range.

use super::{AppState, json_response, light};
use crate::budget::{self};
use crate::error::Error;
use crate::params::LOOP_PARAMS;
use axum::extract::{RawQuery, State};
use axum::response::Response;
use piezogrip_lti::{margins, routh, stability_range};
use serde_json::json;

pub(super) async fn margins_json(State(state): State<AppState>, RawQuery(q): RawQuery) -> Response {
    json_response(
        light(&state, "margins", q, LOOP_PARAMS.to_vec(), |p, limits| {
            let fl = p.force_loop()?;
            budget::margins(fl.characteristic().degree()).check(limits)?;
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
        })
        .await,
    )
}
