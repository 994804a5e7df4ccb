//! Issue 3, requirement 3: the firmware's digital controller in the loop at its own sample
//! period (1 ms), driving the H-bridge with its duty and direction.
//!
//! Physics: at 1 kHz the sample-and-hold adds ≈ 0.5 ms of delay, and the digital bridge command
//! skips the power stage's 10 ms analog input lag; both are small beside the 30–60 ms rise, so
//! the digital Fig. 1 loop with the same K and ℓ (both loops sum at 22 mV/N) must land where the
//! analog one does.

use piezogrip_plant::Apparatus;
use piezogrip_sim::scenarios::{self, ControllerChoice};
use piezogrip_thesis::LoopKind;

#[test]
fn firmware_force_step_matches_the_analog_loop() {
    let app = Apparatus::rhino_xr1();
    let analog = scenarios::force_step(
        &app,
        ControllerChoice::Analog {
            law: LoopKind::Fig1,
        },
        300.0,
        25.0,
        1.5,
        0,
    )
    .unwrap()
    .summary;
    let fw = ControllerChoice::Firmware {
        law: LoopKind::Fig1,
        sample_period: 1e-3,
    };
    let run = scenarios::force_step(&app, fw, 300.0, 25.0, 1.5, 0).unwrap();
    let s = run.summary;
    assert!(
        (s.final_force - analog.final_force).abs() < 0.05 * analog.final_force,
        "{s:?} vs {analog:?}"
    );
    assert!(s.overshoot.unwrap() < 5.0, "{s:?}");
    assert!(run.trace.duty.iter().all(|d| (0.0..=1.0).contains(d)));
    // The duty is held between samples: at most one change per 1 ms (50 steps of 20 µs, 10 rows).
    let changes = run.trace.duty.windows(2).filter(|w| w[0] != w[1]).count();
    assert!(
        changes <= run.trace.len() / 10 + 1,
        "{changes} changes in {} rows",
        run.trace.len()
    );
}

#[test]
fn firmware_impact_runs_without_fault() {
    use piezogrip_firmware::ControllerConfig;
    use piezogrip_firmware::units::Seconds;
    use piezogrip_plant::{Initial, Reference};
    use piezogrip_sim::{Firmware, RunSpec, simulate};
    let app = Apparatus::rhino_xr1();
    let cfg = ControllerConfig {
        sample_period: Seconds(1e-3),
        gain: 300.0,
        rate_gain: 25.0,
        ..ControllerConfig::default()
    };
    let mut fw = Firmware::try_new(cfg, &app, 0.060).unwrap();
    let spec = RunSpec {
        initial: Initial::Open { gap: 0.008 },
        reference: Reference::constant(0.060),
        t_end: 1.0,
        seed: 0,
        step_time: 0.0,
        closed_loop: true,
    };
    let run = simulate(&app, &spec, &mut fw).unwrap();
    assert_eq!(fw.fault(), None, "the supervisor tripped");
    assert!(run.summary.impacts >= 1);
    assert!(run.summary.final_force > 1.5, "{:?}", run.summary);
}

#[test]
fn adapter_maps_the_firmware_onto_the_analog_law() {
    // Same K, ℓ and signals: the firmware and the analog law of Fig. 1 and of Fig. 23, both at
    // 22 mV/N, must command the same u — no rescaling in the adapter. The film's software
    // high-pass primes on the first sample (rate 0 there) and passes a·rate on the second,
    // a = e^{−2π·0.1 Hz·1 ms}.
    use piezogrip_firmware::units::Seconds;
    use piezogrip_firmware::{ControllerConfig, Law};
    use piezogrip_plant::Readings;
    use piezogrip_sim::{AnalogPd, Firmware, LoopController};
    let app = Apparatus::rhino_xr1();
    for (law, kind) in [(Law::Fig1, LoopKind::Fig1), (Law::Fig23, LoopKind::Fig23)] {
        let cfg = ControllerConfig {
            sample_period: Seconds(1e-3),
            law,
            gain: 300.0,
            rate_gain: 25.0,
            ..ControllerConfig::default()
        };
        let mut fw = Firmware::try_new(cfg, &app, 0.060).unwrap();
        let pd = AnalogPd::try_new(kind, 300.0, 25.0, &app).unwrap();
        let force = 2.0;
        let reading = |rate: f64| Readings {
            force,
            gauge_volts: 2.5 + 0.044 * force,
            force_signal: 0.022 * force,
            rate_signal: rate,
            ..Readings::default()
        };
        let u0 = fw.control(0.0, 0.060, &reading(0.0)).u;
        let want0 = pd.law(0.060, 0.022 * force, 0.0);
        assert!(
            (u0 - want0).abs() < 1e-3 * want0.abs(),
            "{kind:?}: {u0} vs {want0}"
        );
        for k in 1..50 {
            fw.control(k as f64 * 2e-5, 0.060, &reading(0.0));
        }
        let u1 = fw.control(1e-3, 0.060, &reading(1e-4)).u;
        let a = (-core::f64::consts::TAU * 0.1 * 1e-3).exp();
        let want1 = pd.law(0.060, 0.022 * force, a * 1e-4);
        assert!(
            (u1 - want1).abs() < 1e-3 * want1.abs(),
            "{kind:?}: {u1} vs {want1}"
        );
    }
}
