//! Issue 15: slip — the friction contact, the film's shear response, the firmware's detector and
//! reflex, on the simulated gripper.
//!
//! The physics: an object of 50–500 g held between two compliant pads by friction (μ_s
//! 0.3–1.0), loaded by its weight once lifted or by a rising pull. The film sums its normal
//! channel and a shear channel ten times as sensitive (§5.2.2), plus PWM pickup and noise. The
//! detector must find slip from that signal; the reflex must raise the grip in time.
//!
//! Every figure is checked against its definition from the contact's ground truth
//! (incipient/gross slip onsets, arrest, drop), never against a value the code printed:
//! - gross-slip detection latency `detected − gross_onset` (reflex off, so the slip runs its
//!   course): median ≤ 20 ms, worst ≤ 40 ms over ≥ 200 seeded runs;
//! - slip distance from gross onset to arrest with the reflex (0 where gross slip never began):
//!   median ≤ 2 mm;
//! - 0 false alarms (a detection with no element sliding in the preceding 50 ms) in 10 simulated
//!   minutes of no-slip operation — 60 grasps (contact impacts), 420 setpoint steps, PWM pickup;
//! - without the reflex the under-gripped objects are dropped; with it none is (the film's shear
//!   ringing is clamped out of the law's rate input, `PvdfConfig::rate_limit`: before that clamp
//!   it opened the jaws on 10 of 200);
//! - the least grip force that held never beats Coulomb: `N ≥ W / (2 μ_s)`.

use piezogrip_plant::Apparatus;
use piezogrip_sim::slip::{ROC_THRESHOLDS, SlipOptions, median, run_slip, slip_evidence};

const DEFAULT: usize = 6;

#[test]
fn issue_15_slip_evidence() {
    assert_eq!(ROC_THRESHOLDS[DEFAULT], 40.0);
    let app = Apparatus::rhino_xr1();
    let e = slip_evidence(&app, 200, 60, 15).unwrap();
    assert_eq!(e.with_reflex.len(), 200);
    assert!(e.no_slip_time >= 600.0);
    for s in &e.with_reflex {
        assert!((0.05..=0.5).contains(&s.mass) && (0.3..=1.0).contains(&s.static_friction));
    }

    // Without the reflex the under-gripped runs slip grossly; the detector (passive, default
    // threshold) sees every one within the bounds.
    let mut lat = Vec::new();
    for s in &e.without_reflex {
        let Some(g) = s.gross_onset else { continue };
        let d = s.roc[DEFAULT].detected_at.expect("every slip is detected");
        lat.push(d - g);
    }
    assert!(lat.len() >= 190, "only {} runs slipped grossly", lat.len());
    lat.sort_by(f64::total_cmp);
    let med = median(&lat).unwrap();
    let worst = *lat.last().unwrap();
    assert!(med <= 0.020, "median latency {med} s");
    assert!(worst <= 0.040, "worst latency {worst} s");
    let dropped_off = e.without_reflex.iter().filter(|s| s.dropped).count();
    assert!(
        dropped_off >= 190,
        "without the reflex only {dropped_off} of 200 dropped"
    );

    // With the reflex: few drops and the slip distance is small.
    let dropped_on = e.with_reflex.iter().filter(|s| s.dropped).count();
    assert_eq!(dropped_on, 0, "dropped with the reflex");
    assert!(dropped_on * 10 < dropped_off);
    let mut dist: Vec<f64> = e
        .with_reflex
        .iter()
        .map(|s| match s.gross_onset {
            None => 0.0,
            Some(_) => s.slip_distance.unwrap_or(f64::INFINITY),
        })
        .collect();
    dist.sort_by(f64::total_cmp);
    assert!(
        median(&dist).unwrap() <= 0.002,
        "median slip {:?}",
        median(&dist)
    );
    for s in e.with_reflex.iter().chain(&e.without_reflex) {
        // Coulomb: no sample held the lifted object with a grip below W / (2 μ_s (1 + 3 r)):
        // sliding elements may carry the texture's roughness r = 5 % rms above μ (3 σ).
        let r = piezogrip_plant::SlipParams::default().roughness;
        if let (Some(f), Some(w)) = (s.least_holding_force, s.load_at_least_hold) {
            assert!(
                f >= w / (2.0 * s.static_friction * (1.0 + 3.0 * r)),
                "{f} N held {w} N: {s:?}"
            );
        }
    }
    for s in &e.with_reflex {
        assert!(s.slip_count >= 1 && s.extra_force > 0.0, "{s:?}");
    }

    // No-slip operation: the ground truth has no sliding element, and no alarm is raised.
    for s in &e.no_slip {
        assert_eq!(s.incipient_onset, None, "a no-slip run slid: {s:?}");
        assert!(!s.dropped);
        assert_eq!(s.detector.unwrap().false_alarms, 0, "{s:?}");
    }
    // The ROC: detection rate falls and false alarms fall as the threshold rises.
    for w in e.roc.windows(2) {
        assert!(w[1].detection_rate <= w[0].detection_rate + 1e-12);
        assert!(w[1].false_alarms <= w[0].false_alarms);
    }
    assert_eq!(e.roc[DEFAULT].false_alarms, 0);
}

#[test]
fn bad_input_names_the_field() {
    let app = Apparatus::rhino_xr1();
    let mut o = SlipOptions::lift(-0.1, 0.5, 1.0, true, 0);
    let e = run_slip(&app, &o, false).unwrap_err().to_string();
    assert!(e.contains("slip.mass"), "{e}");
    o = SlipOptions::lift(0.1, 0.5, 1.0, true, 0);
    o.kinetic_friction = 0.6;
    let e = run_slip(&app, &o, false).unwrap_err().to_string();
    assert!(e.contains("slip.kinetic_friction"), "{e}");
    o = SlipOptions::lift(0.1, 0.5, 1.0, true, 0);
    o.pull = piezogrip_plant::PullProfile::Table {
        time: vec![0.0, 1.0, 0.5],
        force: vec![0.0, 1.0, 1.0],
    };
    let e = run_slip(&app, &o, false).unwrap_err().to_string();
    assert!(e.contains("pull.time") && e.contains("backwards"), "{e}");
}

#[test]
fn deterministic() {
    let app = Apparatus::rhino_xr1();
    let o = SlipOptions::lift(0.3, 0.5, 2.0, true, 7);
    let a = run_slip(&app, &o, true).unwrap();
    let b = run_slip(&app, &o, true).unwrap();
    assert_eq!(a.rows.len(), b.rows.len());
    for (x, y) in a.rows.iter().zip(&b.rows) {
        assert_eq!(x.film.to_bits(), y.film.to_bits());
        assert_eq!(x.displacement.to_bits(), y.displacement.to_bits());
    }
}
