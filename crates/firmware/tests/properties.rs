//! Properties that must hold for every input: the duty stays in [0, 1], the direction matches
//! the sign of u, the force limit holds, every fault stops the motor, and bad readings fault
//! within one sample.

use piezogrip_firmware::units::{Newtons, Volts};
use piezogrip_firmware::{
    ControllerConfig, Direction, Fault, ForceController, Grasp, GraspConfig, Law, Output,
    RateSource, SensorReadings,
};
use proptest::prelude::*;

/// Any f32 at all (NaN, ±∞, subnormals), or a plausible ADC voltage, or one near a rail.
fn volts() -> impl Strategy<Value = f32> {
    prop_oneof![
        any::<f32>(),
        -1.0f32..6.0,
        2.4f32..3.7,
        Just(f32::NAN),
        Just(f32::INFINITY),
        Just(f32::NEG_INFINITY),
        0.0f32..0.005,
        4.995f32..5.0,
    ]
}

fn pvdf() -> impl Strategy<Value = Option<f32>> {
    prop_oneof![
        Just(None),
        any::<f32>().prop_map(Some),
        (-0.01f32..0.01).prop_map(Some),
    ]
}

/// A sequence of readings; time usually advances by 1 ms, sometimes jumps or goes back.
fn readings(len: usize) -> impl Strategy<Value = Vec<SensorReadings>> {
    prop::collection::vec(
        (
            volts(),
            pvdf(),
            prop_oneof![8 => Just(1000i64), 1 => 0i64..10_000, 1 => -5000i64..0],
        ),
        1..len,
    )
    .prop_map(|v| {
        let mut t: u64 = 1_000_000;
        v.into_iter()
            .map(|(g, p, dt)| {
                t = t.saturating_add_signed(dt);
                SensorReadings::new(Volts(g), p.map(Volts), t)
            })
            .collect()
    })
}

fn config() -> impl Strategy<Value = ControllerConfig> {
    (
        prop_oneof![Just(Law::Fig1), Just(Law::Fig23)],
        0.0f32..2000.0,
        0.0f32..10_000.0,
        prop_oneof![Just(RateSource::Pvdf), Just(RateSource::NumericDerivative)],
        prop_oneof![Just(None), (1.0f32..200.0).prop_map(Some)],
        1.0f32..25.0,
    )
        .prop_map(|(law, gain, rate_gain, rate_source, ramp, limit)| {
            let mut c = ControllerConfig {
                law,
                gain,
                rate_gain,
                rate_source,
                setpoint_ramp: ramp,
                ..ControllerConfig::default()
            };
            c.supervisor.force_limit = Newtons(limit);
            c
        })
}

/// The invariants of one output.
fn check(out: &Output, limit: f32) -> Result<(), TestCaseError> {
    let d = out.duty.get();
    prop_assert!((0.0..=1.0).contains(&d), "duty {d}");
    if out.fault.is_some() {
        prop_assert_eq!(d, 0.0, "faulted but driving");
    }
    if d > 0.0 {
        // Driving: the direction follows the sign of u, and u was finite.
        prop_assert!(out.control.is_finite());
        let expected = if out.control > 0.0 {
            Direction::Close
        } else {
            Direction::Open
        };
        prop_assert_eq!(out.direction, expected);
    }
    // The force limit: above it (or on a reading that is not a force), never drive.
    let within_limit = out.force <= limit; // false for NaN too
    if !within_limit {
        prop_assert_eq!(
            d,
            0.0,
            "force {} above limit {} but duty {}",
            out.force,
            limit,
            d
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn controller_output_is_always_safe(
        cfg in config(),
        setpoint in any::<f32>(),
        seq in readings(64),
    ) {
        let limit = cfg.supervisor.force_limit.0;
        let mut ctl = ForceController::try_new(cfg).unwrap();
        ctl.set_setpoint(Newtons(setpoint));
        prop_assert!(ctl.setpoint_target().0 <= limit);
        let mut latched = None;
        for r in seq {
            let out = ctl.update(r);
            check(&out, limit)?;
            // Once latched, a fault stays latched (no reset here).
            if latched.is_some() {
                prop_assert_eq!(out.fault, latched);
            }
            latched = out.fault;
        }
    }

    #[test]
    fn controller_in_range_inputs_with_resets(
        cfg in config(),
        setpoint in 0.0f32..30.0,
        seq in prop::collection::vec((2.45f32..3.7, -0.005f32..0.005, any::<bool>()), 1..200),
        reset_every in 1usize..50,
    ) {
        // Mostly unfaulted data: the law's path, not only the safe state, is exercised.
        let limit = cfg.supervisor.force_limit.0;
        let mut ctl = ForceController::try_new(cfg).unwrap();
        ctl.set_setpoint(Newtons(setpoint));
        for (k, (g, p, film)) in seq.into_iter().enumerate() {
            if k % reset_every == 0 {
                ctl.reset();
            }
            let pvdf = if film { Some(Volts(p)) } else { None };
            let out = ctl.update(SensorReadings::new(Volts(g), pvdf, k as u64 * 1000));
            check(&out, limit)?;
        }
    }

    #[test]
    fn open_loop_commands_are_supervised(
        seq in readings(64),
        commands in prop::collection::vec(any::<f32>(), 64),
    ) {
        let mut ctl = ForceController::try_new(ControllerConfig::default()).unwrap();
        for (r, u) in seq.into_iter().zip(commands) {
            let out = ctl.update_open_loop(r, Volts(u));
            check(&out, 25.0)?;
        }
    }

    #[test]
    fn grasp_output_is_always_safe(
        seq in readings(128),
        target in 0.1f32..25.0,
        release_at in 0usize..128,
    ) {
        let mut g = Grasp::try_new(GraspConfig::default()).unwrap();
        g.start(Newtons(target)).unwrap();
        for (i, r) in seq.into_iter().enumerate() {
            if i == release_at {
                let _ = g.release();
            }
            let out = g.update(r);
            check(&out, 25.0)?;
            if out.fault.is_some() {
                prop_assert_eq!(g.status().fault, out.fault);
            }
        }
    }

    #[test]
    fn non_finite_gauge_faults_in_the_same_sample(
        bad in prop_oneof![Just(f32::NAN), Just(f32::INFINITY), Just(f32::NEG_INFINITY)],
        good in 2.3f32..2.7,
        n in 0usize..20,
    ) {
        let mut ctl = ForceController::try_new(ControllerConfig {
            rate_source: RateSource::NumericDerivative,
            ..ControllerConfig::default()
        }).unwrap();
        ctl.set_setpoint(Newtons(2.7));
        for k in 0..n {
            let out = ctl.update(SensorReadings::new(Volts(good), None, k as u64 * 1000));
            prop_assert_eq!(out.fault, None);
        }
        let out = ctl.update(SensorReadings::new(Volts(bad), None, n as u64 * 1000));
        prop_assert_eq!(out.fault, Some(Fault::GaugeNonFinite));
        prop_assert_eq!(out.duty.get(), 0.0);
    }

    #[test]
    fn rail_gauge_faults_in_the_same_sample(
        rail in prop_oneof![0.0f32..=0.005, 4.995f32..=5.0],
        n in 0usize..20,
    ) {
        let mut ctl = ForceController::try_new(ControllerConfig::default()).unwrap();
        ctl.set_setpoint(Newtons(2.7));
        for k in 0..n {
            let out = ctl.update(SensorReadings::new(Volts(2.55), Some(Volts(0.0)), k as u64 * 1000));
            prop_assert_eq!(out.fault, None);
        }
        let out = ctl.update(SensorReadings::new(Volts(rail), Some(Volts(0.0)), n as u64 * 1000));
        prop_assert_eq!(out.fault, Some(Fault::GaugeRail));
        prop_assert_eq!(out.duty.get(), 0.0);
    }

    #[test]
    fn bad_pvdf_faults_in_the_same_sample(
        bad in prop_oneof![
            Just(f32::NAN).prop_map(|v| (v, Fault::PvdfNonFinite)),
            Just(f32::INFINITY).prop_map(|v| (v, Fault::PvdfNonFinite)),
            (9.99f32..1e30).prop_map(|v| (v, Fault::PvdfShort)),
            (-1e30f32..-9.99).prop_map(|v| (v, Fault::PvdfShort)),
        ],
        n in 0usize..20,
    ) {
        let (value, fault) = bad;
        let mut ctl = ForceController::try_new(ControllerConfig::default()).unwrap();
        for k in 0..n {
            ctl.update(SensorReadings::new(Volts(2.55), Some(Volts(0.0)), k as u64 * 1000));
        }
        let out = ctl.update(SensorReadings::new(Volts(2.55), Some(Volts(value)), n as u64 * 1000));
        prop_assert_eq!(out.fault, Some(fault));
        prop_assert_eq!(out.duty.get(), 0.0);
    }

    #[test]
    fn force_above_limit_stops_closing_at_once(
        limit in 1.0f32..25.0,
        excess in 0.01f32..20.0,
        n in 0usize..20,
    ) {
        let mut cfg = ControllerConfig::default();
        cfg.supervisor.force_limit = Newtons(limit);
        let mut ctl = ForceController::try_new(cfg).unwrap();
        ctl.set_setpoint(Newtons(limit));
        for k in 0..n {
            ctl.update(SensorReadings::new(Volts(2.5 + 0.044 * 0.5), Some(Volts(0.0)), k as u64 * 1000));
        }
        let force = limit + excess;
        let v = 2.5 + 0.044 * force;
        prop_assume!(v < 4.995); // stays below the gauge rail, so the limit is what trips
        let out = ctl.update(SensorReadings::new(Volts(v), Some(Volts(0.0)), n as u64 * 1000));
        prop_assert_eq!(out.fault, Some(Fault::ForceLimit));
        prop_assert_eq!(out.duty.get(), 0.0);
    }
}
