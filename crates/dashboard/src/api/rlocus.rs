//! `GET /api/rlocus` and `/api/rlocus.svg`: the root locus against K at the current ℓ.

use super::{
    AppState, LOCUS_GAINS, draw, figure_name, json_response, light, pair, svg_response, with_loop,
};
use crate::budget::{self, Limits};
use crate::error::{Error, Result};
use crate::params::{Bounds, Params};
use axum::extract::{RawQuery, State};
use axum::response::Response;
use piezogrip_lti::{C64, dominant_pair, locus_features, root_locus};
use piezogrip_plot::{Figure, Size};
use piezogrip_thesis::ForceLoop;
use serde_json::json;

const GAIN_MAX: Bounds = Bounds {
    lo: 0.0,
    lo_closed: false,
    hi: 1e6,
    expected: "a finite number in (0, 1000000] (largest K of the locus)",
};

struct LocusData {
    fl: ForceLoop,
    gain_max: f64,
    branches: Vec<Vec<C64>>,
    gains: Vec<f64>,
    features: piezogrip_lti::LocusFeatures,
    current: Vec<C64>,
}

fn locus_data(p: &Params, limits: &Limits) -> Result<LocusData> {
    let fl = p.force_loop()?;
    let gain_max = p.number("gain_max", Some((1.5 * fl.gain).max(1500.0)), &GAIN_MAX)?;
    let lti = Error::from_lti("root locus", fl.gain, fl.rate_gain);
    // Quadratic spacing: the dominant branches move fastest at small K.
    let gains: Vec<f64> = (0..=LOCUS_GAINS)
        .map(|i| gain_max * (i as f64 / LOCUS_GAINS as f64).powi(2))
        .collect();
    let (a, b) = fl.locus_polys();
    budget::locus(gains.len(), a.degree().max(b.degree())).check(limits)?;
    let rl = root_locus(&a, &b, &gains).map_err(&lti)?;
    let features = locus_features(&a, &b).map_err(&lti)?;
    let current = fl.characteristic().roots().map_err(&lti)?;
    Ok(LocusData {
        fl,
        gain_max,
        branches: rl.branches,
        gains: rl.gains,
        features,
        current,
    })
}

pub(super) async fn rlocus_json(State(state): State<AppState>, RawQuery(q): RawQuery) -> Response {
    json_response(
        light(
            &state,
            "root locus",
            q,
            with_loop(&["gain_max"]),
            |p, limits| {
                let d = locus_data(p, limits)?;
                let pairs = |v: &[C64]| v.iter().map(pair).collect::<Vec<_>>();
                Ok(json!({
                    "loop": d.fl.kind.name(),
                    "rate_gain": d.fl.rate_gain,
                    "gains": d.gains,
                    "branches": d.branches.iter().map(|b| pairs(b)).collect::<Vec<_>>(),
                    "features": d.features,
                    "gain": d.fl.gain,
                    "current": pairs(&d.current),
                }))
            },
        )
        .await,
    )
}

/// The view of the locus: `dominant` frames the plant's own poles and zeros and the current
/// dominant pair (the PVDF sensor's poles near −7000 ± 41800j would otherwise squash the
/// picture); `all` fits everything.
#[derive(Debug, Clone, Copy, PartialEq)]
enum View {
    Dominant,
    All,
}

pub(super) async fn rlocus_svg(State(state): State<AppState>, RawQuery(q): RawQuery) -> Response {
    svg_response(
        light(
            &state,
            "root locus",
            q,
            with_loop(&["gain_max", "view"]),
            |p, limits| {
                let view = p.choice(
                    "view",
                    View::Dominant,
                    &[("dominant", View::Dominant), ("all", View::All)],
                )?;
                let d = locus_data(p, limits)?;
                let branches = d
                    .branches
                    .iter()
                    .map(|b| b.iter().filter(|z| z.re.is_finite()).map(pair).collect())
                    .collect();
                let mut figure = piezogrip_plot::presets::locus(
                    &format!(
                        "Root locus against K — ℓ = {} ({})",
                        d.fl.rate_gain,
                        figure_name(d.fl.kind)
                    ),
                    &format!("K ∈ [0, {}]", d.gain_max),
                    branches,
                    d.features.poles.iter().map(pair).collect(),
                    d.features.zeros.iter().map(pair).collect(),
                    vec![(
                        format!("K = {}", d.fl.gain),
                        d.current.iter().map(pair).collect(),
                    )],
                    None,
                );
                if view == View::Dominant
                    && let Figure::RootLocus(plot) = figure
                {
                    let lti = Error::from_lti("root locus", d.fl.gain, d.fl.rate_gain);
                    let mut reach = d.fl.plant.poles().map_err(&lti)?;
                    reach.extend(d.fl.plant.zeros().map_err(&lti)?);
                    let mut r = reach.iter().map(|z| z.norm()).fold(0.0_f64, f64::max);
                    if let Some(dom) = dominant_pair(&d.current) {
                        r = r.max(1.15 * dom.natural_frequency);
                    }
                    if !(r.is_finite() && r > 0.0) {
                        r = 1.0;
                    }
                    // For eq. (3) this is the window of the report's Fig. 26: −170…25 × ±130.
                    let ((x0, x1), (y0, y1)) = piezogrip_plot::presets::locus_window(r)
                        .unwrap_or(((-1.7, 0.25), (-1.3, 1.3)));
                    figure = plot.x_range(x0, x1).y_range(y0, y1).into();
                }
                draw(&figure, Size::new(760, 500))
            },
        )
        .await,
    )
}
