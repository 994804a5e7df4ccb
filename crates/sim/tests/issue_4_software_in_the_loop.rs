//! Issue 4, software in the loop: the firmware's `ForceController` and `Grasp` sequencer run on
//! the simulated apparatus.
//!
//! Physics: the firmware samples the gauge amplifier and the PVDF buffer every sample period and
//! its dispatcher output feeds the thesis's power stage, exactly where the analog PD's output
//! does. The continuous analog PD of Figure 1 (`AnalogPd`, f64, every 20 µs step) is an
//! independent implementation of the same law, so as the sample rate rises the digital step must
//! converge onto the analog one; at low rates the zero-order hold adds lag and overshoot.
//!
//! The grasp starts with the jaws 8 mm open. Contact must be declared from the rate spike within
//! one sample period (1 ms) of the jaw touching the object, while the force is still a small
//! fraction of the target.

use piezogrip_plant::Apparatus;
use piezogrip_sim::sil::{GraspOptions, digital_sweep, grasp};
use piezogrip_thesis::LoopKind;

#[test]
fn digital_controller_converges_onto_the_analog_pd() {
    let app = Apparatus::rhino_xr1();
    let s = digital_sweep(
        &app,
        &[250.0, 1000.0, 10_000.0],
        LoopKind::Fig1,
        300.0,
        25.0,
        0,
    )
    .unwrap();
    let fast = s.rows.iter().find(|r| r.rate == 10_000.0).unwrap();
    let slow = s.rows.iter().find(|r| r.rate == 250.0).unwrap();
    assert!(
        fast.within,
        "10 kHz: rise ratio {:?}, peak ratio {}",
        fast.rise_ratio, fast.peak_ratio
    );
    assert!((fast.rise_ratio.unwrap() - 1.0).abs() < 0.02);
    // The hold at 250 Hz (4 ms) is a lag the analog loop does not have: more overshoot.
    assert!(slow.summary.overshoot.unwrap() > fast.summary.overshoot.unwrap() + 1.0);
    let lowest = s.lowest_within.expect("some rate is within 5 %");
    assert!(lowest <= 1000.0, "lowest rate within 5 %: {lowest}");
}

#[test]
fn grasp_runs_the_whole_sequence_and_sees_contact_at_once() {
    let app = Apparatus::rhino_xr1();
    let opts = GraspOptions::default();
    let g = grasp(&app, &opts).unwrap();
    let states: Vec<&str> = g.transitions.iter().map(|t| t.state.as_str()).collect();
    // Since issue 13 Hold resumes regulation when the relaxing object takes the force more than
    // 1.5 % off the target: Hold ⇄ ForceControl may repeat before the release.
    let n = states.len();
    assert!(n >= 6, "{:?}", g.transitions);
    assert_eq!(
        states[..4],
        ["Approach", "Contact", "ForceControl", "Hold"],
        "{:?}",
        g.transitions
    );
    assert_eq!(
        states[n - 3..],
        ["Hold", "Release", "Open"],
        "{:?}",
        g.transitions
    );
    for (i, s) in states[4..n - 3].iter().enumerate() {
        let expected = if i % 2 == 0 { "ForceControl" } else { "Hold" };
        assert_eq!(*s, expected, "{:?}", g.transitions);
    }
    let contact = g.contact_time.expect("the jaw reaches the object");
    let detected = g.detected_time.expect("the firmware declares contact");
    let period = f64::from(opts.controller.sample_period.0);
    assert!(
        detected >= contact - 1e-12,
        "detected {detected} before contact {contact}"
    );
    assert!(
        g.latency.unwrap() <= period + 1e-9,
        "latency {:?} > one sample ({period} s)",
        g.latency
    );
    assert!(
        g.force_at_detection.unwrap() < 0.1 * opts.target,
        "force at detection {:?}",
        g.force_at_detection
    );
    assert!(g.reached_goal && !g.stalled && g.fault.is_none());
    // The force was regulated to the target before the release.
    assert!(
        (g.summary.peak_force - opts.target).abs() < 0.1 * opts.target,
        "peak {}",
        g.summary.peak_force
    );
}
