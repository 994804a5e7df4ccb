//! Issue 15's evidence: detection latency, slip distance, drops with and without the reflex,
//! false alarms and the threshold's ROC. `cargo run --release -p piezogrip-sim --example
//! slip_evidence [n_slip] [n_quiet]` (defaults 200 and 60: 10 simulated minutes of no-slip).
use piezogrip_plant::Apparatus;
use piezogrip_sim::slip::{median, slip_evidence};

/// Index of the default threshold (40) in `ROC_THRESHOLDS`.
const DEFAULT: usize = 6;

fn main() {
    let a: Vec<usize> = std::env::args()
        .skip(1)
        .map(|x| x.parse().unwrap())
        .collect();
    let (n, q) = (
        a.first().copied().unwrap_or(200),
        a.get(1).copied().unwrap_or(60),
    );
    let e = slip_evidence(&Apparatus::rhino_xr1(), n, q, 15).unwrap();
    let stat = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (median(v), v.last().copied(), v.len())
    };
    let mut lat: Vec<f64> = e
        .without_reflex
        .iter()
        .filter_map(|s| Some(s.roc[DEFAULT].detected_at? - s.gross_onset?))
        .collect();
    let mut lat_i: Vec<f64> = e
        .without_reflex
        .iter()
        .filter_map(|s| Some(s.roc[DEFAULT].detected_at? - s.incipient_onset?))
        .collect();
    let gross_off = e
        .without_reflex
        .iter()
        .filter(|s| s.gross_onset.is_some())
        .count();
    println!(
        "slip runs: {n} ({} lift, {} pull)",
        e.with_reflex
            .iter()
            .filter(|s| s.scenario == piezogrip_sim::slip::SlipScenario::Lift)
            .count(),
        e.with_reflex
            .iter()
            .filter(|s| s.scenario == piezogrip_sim::slip::SlipScenario::Pull)
            .count()
    );
    println!(
        "reflex off: gross slip in {gross_off}, dropped {}",
        e.without_reflex.iter().filter(|s| s.dropped).count()
    );
    println!(
        "  detection latency from gross onset (threshold 40): median/worst/n {:?}",
        stat(&mut lat)
    );
    println!(
        "  detection latency from incipient onset: median/worst/n {:?}",
        stat(&mut lat_i)
    );
    let mut dist: Vec<f64> = e
        .with_reflex
        .iter()
        .map(|s| {
            if s.gross_onset.is_none() {
                0.0
            } else {
                s.slip_distance.unwrap_or(f64::INFINITY)
            }
        })
        .collect();
    let gross_on = e
        .with_reflex
        .iter()
        .filter(|s| s.gross_onset.is_some())
        .count();
    let mut lat_on: Vec<f64> = e
        .with_reflex
        .iter()
        .filter_map(|s| s.latency_gross)
        .collect();
    println!(
        "reflex on: gross slip in {gross_on}, dropped {}, detected {}",
        e.with_reflex.iter().filter(|s| s.dropped).count(),
        e.with_reflex
            .iter()
            .filter(|s| s.detector.is_some_and(|d| d.detected_at.is_some()))
            .count()
    );
    println!(
        "  slip distance before arrest (0 when gross slip was prevented): median/worst {:?}",
        stat(&mut dist)
    );
    println!(
        "  latency from gross onset (runs with gross slip): {:?}",
        stat(&mut lat_on)
    );
    let fa: u32 = e
        .no_slip
        .iter()
        .map(|s| s.detector.map_or(0, |d| d.false_alarms))
        .sum();
    let slid = e
        .no_slip
        .iter()
        .filter(|s| s.incipient_onset.is_some())
        .count();
    println!(
        "no-slip: {:.0} s simulated, {} runs with any sliding element, false alarms {fa}, dropped {}",
        e.no_slip_time,
        slid,
        e.no_slip.iter().filter(|s| s.dropped).count()
    );
    if std::env::var_os("SLIP_DEBUG").is_some() {
        for s in e.with_reflex.iter().filter(|s| s.dropped) {
            println!("DROPPED {s:?}");
        }
        for s in e.no_slip.iter().take(3) {
            println!("QUIET {s:?}");
        }
    }
    println!(
        "| threshold | detection rate (≤ 40 ms) | median latency (ms) | false alarms | per minute |"
    );
    println!("|---|---|---|---|---|");
    for r in &e.roc {
        println!(
            "| {} | {:.3} | {} | {} | {:.3} |",
            r.threshold,
            r.detection_rate,
            r.median_latency
                .map_or("—".into(), |l| format!("{:.2}", l * 1e3)),
            r.false_alarms,
            r.false_alarms_per_minute
        );
    }
}
