//! Issues 10 (item 2) and 16 (item 5): the summary's step metrics are read at the simulator's
//! resolution, say "not settled" with the oscillation, "no contact", or "not applicable" instead
//! of numbers that mean nothing, and bad dwell times are refused, not a panic.
//!
//! Every check compares with a brute-force reading of the recorded trace (min/max, crossing
//! counts), never with a number the code printed before.

use piezogrip_plant::{Apparatus, Reference};
use piezogrip_sim::scenarios::{self, ControllerChoice, Scenario, ScenarioOptions};
use piezogrip_sim::summary::{IMPACT_THRESHOLD, Status};
use piezogrip_thesis::LoopKind;

const FIG1: ControllerChoice = ControllerChoice::Analog {
    law: LoopKind::Fig1,
};

/// Brute force over the recorded rows from `from` s: (min, max, upward mid-level crossings per
/// second).
fn swing(time: &[f64], force: &[f64], from: f64) -> (f64, f64, f64) {
    let w: Vec<(f64, f64)> = time
        .iter()
        .zip(force)
        .filter(|(t, _)| **t >= from)
        .map(|(t, f)| (*t, *f))
        .collect();
    let lo = w.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let hi = w.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    let mid = 0.5 * (lo + hi);
    let ups: Vec<f64> = w
        .windows(2)
        .filter(|p| p[0].1 < mid && p[1].1 >= mid)
        .map(|p| p[1].0)
        .collect();
    let hz = (ups.len() - 1) as f64 / (ups[ups.len() - 1] - ups[0]);
    (lo, hi, hz)
}

#[test]
fn a_limit_cycle_on_a_stiff_object_is_not_settled() {
    // The user's case: [object] stiffness = 3000, [gearbox] backlash = 0.4, impact, ℓ = 0.
    let mut app = Apparatus::rhino_xr1();
    app.object.stiffness = 3000.0;
    app.gearbox.backlash = 0.4;
    let run = scenarios::impact(&app, FIG1, 300.0, 0.0, 0.008, 3.0, 0).unwrap();
    let s = run.summary;
    assert_eq!(s.status, Status::NotSettled, "{s:?}");
    assert!(!s.settled);
    assert_eq!(
        (s.settling_time, s.rise_time, s.overshoot),
        (None, None, None)
    );
    let o = s.oscillation.unwrap();
    // The last quarter (2.25–3 s) of the trace, read by brute force.
    let (lo, hi, hz) = swing(&run.trace.time, &run.trace.force, o.from);
    assert!(
        (o.peak_to_peak - (hi - lo)).abs() < 0.01 * (hi - lo),
        "{o:?} vs {lo}–{hi}"
    );
    assert!(o.peak_to_peak > 5.0, "{o:?}");
    let f = o.frequency.unwrap();
    assert!((f - hz).abs() < 0.05 * hz, "{f} Hz vs {hz} Hz");
    assert!((o.growth - 1.0).abs() < 0.1, "a limit cycle: {o:?}");
}

#[test]
fn a_growing_oscillation_beyond_the_stability_limit_is_not_settled() {
    // Linear stage, P-only, K = 1250 just beyond the critical gain (~1192): the oscillation
    // grows until the drive saturates; over a 0.5 s run it is still growing.
    let app = Apparatus::rhino_xr1().with_power_stage(piezogrip_plant::PowerStageKind::Linear);
    let run = scenarios::force_step(&app, FIG1, 1250.0, 0.0, 0.5, 0).unwrap();
    let s = run.summary;
    assert_eq!(s.status, Status::NotSettled, "{s:?}");
    assert_eq!(s.settling_time, None);
    let o = s.oscillation.unwrap();
    let (lo, hi, hz) = swing(&run.trace.time, &run.trace.force, o.from);
    assert!(
        (o.peak_to_peak - (hi - lo)).abs() < 0.01 * (hi - lo),
        "{o:?}"
    );
    assert!(
        (o.frequency.unwrap() - hz).abs() < 0.05 * hz,
        "{o:?} vs {hz}"
    );
    assert!(o.growth > 1.0, "{o:?}");
}

#[test]
fn the_summary_does_not_depend_on_record_interval() {
    let a = Apparatus::rhino_xr1();
    let mut coarse = a.clone();
    coarse.simulation.record_interval = 0.05;
    let mut none = a.clone();
    none.simulation.record_interval = 10.0;
    for (name, f) in [
        ("force-step", Scenario::ForceStep),
        ("impact", Scenario::Impact),
    ] {
        let o = ScenarioOptions::default();
        let s0 = scenarios::run_scenario(&a, f, &o).unwrap();
        let s1 = scenarios::run_scenario(&coarse, f, &o).unwrap();
        let s2 = scenarios::run_scenario(&none, f, &o).unwrap();
        // The recorded rows differ (20,000 vs 40 vs 1)…
        assert!(s1.trace.len() < s0.trace.len() / 100, "{name}");
        // …the metrics, read from every integrator step, do not.
        assert_eq!(s0.summary, s1.summary, "{name}");
        assert_eq!(s0.summary, s2.summary, "{name}");
        assert_eq!(s0.summary.status, Status::Settled, "{name}");
        // And the peak is the largest recorded force, up to the rows between recordings.
        let peak = s0.trace.force.iter().fold(0.0_f64, |m, &x| m.max(x));
        assert!(s0.summary.peak_force >= peak && s0.summary.peak_force < peak * 1.001);
    }
}

#[test]
fn an_object_never_touched_is_no_contact() {
    // The user's case: object stiffness 8000 N/m in the impact scenario.
    let mut app = Apparatus::rhino_xr1();
    app.object.stiffness = 8000.0;
    let run = scenarios::impact(&app, FIG1, 300.0, 25.0, 0.008, 3.0, 0).unwrap();
    let max = run.trace.force.iter().fold(0.0_f64, |m, &x| m.max(x));
    assert!(max <= IMPACT_THRESHOLD, "{max}");
    let s = run.summary;
    assert_eq!(s.status, Status::NoContact);
    assert!(!s.settled);
    assert_eq!(
        (s.settling_time, s.rise_time, s.overshoot),
        (None, None, None)
    );
    assert_eq!(s.rise_time_to_setpoint, None);
}

#[test]
fn a_constant_reference_has_no_step_metrics() {
    let app = Apparatus::rhino_xr1();
    let r = 2.0 * app.adder_volts_per_newton();
    let run =
        scenarios::force_profile(&app, FIG1, 300.0, 25.0, Reference::constant(r), 1.5, 0).unwrap();
    let s = run.summary;
    assert_eq!(s.status, Status::NotApplicable, "{s:?}");
    assert_eq!(
        (s.settling_time, s.rise_time, s.overshoot),
        (None, None, None)
    );
    assert_eq!(s.rise_time_to_setpoint, None);
}

#[test]
fn a_dwell_too_short_is_an_error_naming_t_end() {
    let app = Apparatus::rhino_xr1();
    let o = ScenarioOptions {
        t_end: Some(1e-5),
        ..ScenarioOptions::default()
    };
    let e = scenarios::run_scenario(&app, Scenario::DcResponse, &o)
        .unwrap_err()
        .to_string();
    let min = scenarios::min_dwell(&app);
    assert!(e.contains("--t-end") && e.contains(&min.to_string()), "{e}");
    // The minimum itself works.
    let o = ScenarioOptions {
        t_end: Some(min),
        ..ScenarioOptions::default()
    };
    assert!(scenarios::run_scenario(&app, Scenario::DcResponse, &o).is_ok());
}
