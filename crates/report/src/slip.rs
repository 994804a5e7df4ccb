//! The report's slip section (issue 15's evidence): detection latency and slip distance over
//! object masses and friction coefficients, drops with and without the reflex, false alarms in
//! no-slip operation, and the detector threshold's receiver-operating trade-off.
//!
//! The numbers come from [`piezogrip_sim::slip::slip_evidence`] on a reduced seeded set, so
//! that the report stays quick: [`REPORT_SLIP_RUNS`] slip runs (each run with the reflex on and
//! again with it off) and [`REPORT_QUIET_RUNS`] no-slip runs of 10 s. The full set (200
//! slip runs, 60 × 10 s of no-slip operation) is
//! `cargo run --release -p piezogrip-sim --example slip_evidence`. Every sentence states the
//! figures it computes; none is fixed text about a result.

use crate::error::{Error, Result};
use crate::html::{Section, Table};
use piezogrip_plant::Apparatus;
use piezogrip_sim::slip::{SlipEvidence, SlipSummary, median, slip_evidence};

/// Slip runs in the report's reduced set (lift and pull alternate; masses 50–500 g, μ_s
/// 0.3–1.0 on the set's low-discrepancy grid).
pub const REPORT_SLIP_RUNS: usize = 24;
/// No-slip runs of 10 s in the report's reduced set.
pub const REPORT_QUIET_RUNS: usize = 2;
/// The evidence's seed (the example's).
pub const SEED: u64 = 15;
/// The index of the firmware's default threshold (40) in the ROC thresholds.
const DEFAULT_THRESHOLD: usize = 6;

/// The figures the section states, computed from the evidence.
#[derive(Debug, Clone, PartialEq)]
pub struct SlipFigures {
    /// Slip runs (each with and without the reflex).
    pub runs: usize,
    /// Runs with gross slip, reflex off.
    pub gross_without: usize,
    /// Runs dropped, reflex off.
    pub dropped_without: usize,
    /// Runs dropped, reflex on.
    pub dropped_with: usize,
    /// Detection latency from gross onset at the default threshold, reflex off: median and
    /// worst, s, over the detected runs, and how many were detected.
    pub latency: (Option<f64>, Option<f64>, usize),
    /// Slip distance from gross onset to arrest with the reflex on (0 when gross slip was
    /// prevented, infinite when it was not arrested): median and worst, m.
    pub distance: (Option<f64>, Option<f64>),
    /// Simulated no-slip time, s, and the acting detector's false alarms in it.
    pub quiet: (f64, u32),
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

/// The section's figures from `e`.
pub fn figures(e: &SlipEvidence) -> SlipFigures {
    let lat = sorted(
        e.without_reflex
            .iter()
            .filter_map(|s| Some(s.roc.get(DEFAULT_THRESHOLD)?.detected_at? - s.gross_onset?))
            .collect(),
    );
    let dist = sorted(
        e.with_reflex
            .iter()
            .map(|s: &SlipSummary| {
                if s.gross_onset.is_none() {
                    0.0
                } else {
                    s.slip_distance.unwrap_or(f64::INFINITY)
                }
            })
            .collect(),
    );
    SlipFigures {
        runs: e.with_reflex.len(),
        gross_without: e
            .without_reflex
            .iter()
            .filter(|s| s.gross_onset.is_some())
            .count(),
        dropped_without: e.without_reflex.iter().filter(|s| s.dropped).count(),
        dropped_with: e.with_reflex.iter().filter(|s| s.dropped).count(),
        latency: (median(&lat), lat.last().copied(), lat.len()),
        distance: (median(&dist), dist.last().copied()),
        quiet: (
            e.no_slip_time,
            e.no_slip
                .iter()
                .map(|s| s.detector.map_or(0, |d| d.false_alarms))
                .sum(),
        ),
    }
}

fn ms(x: Option<f64>) -> String {
    x.map_or("—".into(), |v| format!("{:.1} ms", v * 1e3))
}

fn mm(x: Option<f64>) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{:.2} mm", v * 1e3),
        Some(_) => "not arrested".into(),
        None => "—".into(),
    }
}

/// The section for `app`, from the reduced set.
pub fn section(app: &Apparatus) -> Result<Section> {
    let e = slip_evidence(app, REPORT_SLIP_RUNS, REPORT_QUIET_RUNS, SEED)
        .map_err(|e| Error::Other(format!("slip evidence: {e}")))?;
    Ok(section_from(&e))
}

/// The section from evidence already computed.
pub fn section_from(e: &SlipEvidence) -> Section {
    let f = figures(e);
    let per_run = |s: &SlipSummary| {
        vec![
            format!("{:?}", s.scenario).to_lowercase(),
            format!("{:.0} g", s.mass * 1e3),
            format!("{:.2}", s.static_friction),
            format!("{:.2} N", s.grip),
            ms(s.latency_gross),
            mm(if s.gross_onset.is_none() {
                Some(0.0)
            } else {
                Some(s.slip_distance.unwrap_or(f64::INFINITY))
            }),
            if s.dropped { "dropped" } else { "held" }.into(),
        ]
    };
    let runs_table = Table {
        caption: "Each slip run with the reflex on: detection latency from gross onset and slip distance to arrest".into(),
        headers: ["Scenario", "Mass", "μ_s", "Grip", "Latency", "Slip distance", "Object"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        rows: e.with_reflex.iter().map(per_run).collect(),
    };
    let roc_table = Table {
        caption:
            "The CUSUM threshold's receiver-operating trade-off (reflex off, passive detectors)"
                .into(),
        headers: [
            "Threshold",
            "Detected ≤ 40 ms",
            "Median latency",
            "False alarms",
            "Per minute",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows: e
            .roc
            .iter()
            .map(|r| {
                vec![
                    format!("{}", r.threshold),
                    format!("{:.0} %", r.detection_rate * 100.0),
                    ms(r.median_latency),
                    r.false_alarms.to_string(),
                    format!("{:.2}", r.false_alarms_per_minute),
                ]
            })
            .collect(),
    };
    let paragraphs = vec![
        format!(
            "A reduced seeded set for the report: {} slip runs (lift and pull, 50–500 g, μ_s 0.3–1.0), each with the reflex on and again off, and {:.0} s of no-slip operation (grasp impacts, setpoint steps, PWM). The issue's full set (200 runs, 10 minutes) is the slip_evidence example.",
            f.runs, f.quiet.0
        ),
        format!(
            "Reflex off: {} of {} runs slipped grossly and {} were dropped. The detector (threshold 40) detected slip a median {} from the onset of gross slip (worst {}, {} runs detected; negative: during incipient slip, before gross slip began); the issue asks ≤ 20 ms median and ≤ 40 ms worst.",
            f.gross_without,
            f.runs,
            f.dropped_without,
            ms(f.latency.0),
            ms(f.latency.1),
            f.latency.2
        ),
        format!(
            "Reflex on: {} dropped; slip distance before arrest median {} (worst {}; the issue asks ≤ 2 mm median). No-slip operation: {} false alarms in {:.0} s (the issue asks 0).",
            f.dropped_with,
            mm(f.distance.0),
            mm(f.distance.1),
            f.quiet.1,
            f.quiet.0
        ),
    ];
    Section {
        title: "Slip: detection and the reflex".into(),
        cites: "§5.2.2 (the film in shear) and §5.2.1 (a hierarchical controller); issue 15".into(),
        paragraphs,
        tables: vec![runs_table, roc_table],
        figures: vec![],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use piezogrip_sim::slip::{run_slip, slip_set};

    #[test]
    fn the_figures_are_those_of_the_runs_themselves() {
        // The section's statistics against the runs repeated one by one (an independent path:
        // run_slip per option of the same seeded set, not the batch).
        let app = Apparatus::rhino_xr1();
        let e = slip_evidence(&app, 4, 0, SEED).unwrap();
        let f = figures(&e);
        let set = slip_set(4, SEED);
        let dropped = set
            .iter()
            .filter(|o| run_slip(&app, o, false).unwrap().summary.dropped)
            .count();
        assert_eq!(f.dropped_with, dropped);
        assert_eq!(f.runs, 4);
        assert_eq!(f.quiet, (0.0, 0));
        let s = section_from(&e);
        assert_eq!(s.tables[0].rows.len(), 4);
        assert_eq!(s.tables[1].rows.len(), e.roc.len());
        assert!(s.paragraphs[1].contains(&format!("{} of 4 runs", f.gross_without)));
    }

    #[test]
    fn distances_that_never_arrest_say_so() {
        assert_eq!(mm(Some(f64::INFINITY)), "not arrested");
        assert_eq!(mm(Some(1.5e-3)), "1.50 mm");
        assert_eq!(ms(None), "—");
    }
}
