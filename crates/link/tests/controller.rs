//! The rest of the controller behind the link ([`Command::ConfigureController`]): with
//! `Configure` it carries the whole firmware `ControllerConfig`, the output stage it sets
//! changes what the device commands, it survives a later `Configure`, is refused while a grasp
//! runs, and a value the firmware rejects is refused naming it.
//!
//! Independent checks: the configs compared are written out here field by field (not read
//! back from the code under test), and the duty of a saturated law is the output stage's
//! documented `limit / full_scale` (the law's u = K·(r − F − ℓ·Ḟ) computed by hand is far past
//! any limit used).

mod common;

use common::{ack, refusal};
use piezogrip_firmware::units::{Hertz, Newtons, Seconds, Volts};
use piezogrip_firmware::{
    ControllerConfig, DeadZone, GaugeConfig, Law, OutputConfig, PvdfConfig, RateSource,
    SupervisorConfig,
};
use piezogrip_link::{
    Command, ControllerSetup, Decoder, Device, GraspPhase, LinkError, MAX_ENCODED, Mode, NoMeter,
    Refusal, Reply, Sample, Setup, encode,
};

/// A configuration with every field of the thesis's changed (and still valid).
fn everything_changed() -> ControllerConfig {
    ControllerConfig {
        sample_period: Seconds(0.5e-3),
        law: Law::Fig23,
        gain: 120.0,
        rate_gain: -3.0,
        allow_negative_rate_gain: true,
        rate_source: RateSource::NumericDerivative,
        derivative_lowpass: Some(Hertz(150.0)),
        setpoint_ramp: Some(40.0),
        bumpless_time: Seconds(0.02),
        gauge: GaugeConfig {
            bias: Volts(1.65),
            sensitivity: 0.03,
            tare: Volts(0.01),
            rail_low: Volts(0.1),
            rail_high: Volts(3.2),
            rail_margin: Volts(0.01),
        },
        pvdf: PvdfConfig {
            offset: Volts(1.5),
            gain: -2.0,
            lowpass: Some(Hertz(400.0)),
            highpass: Hertz(0.2),
            rail_low: Volts(-5.0),
            rail_high: Volts(5.0),
            rail_margin: Volts(0.02),
            rate_limit: Volts(0.1),
        },
        output: OutputConfig {
            limit: Volts(12.0),
            full_scale: Volts(24.0),
            dead_zone: Some(DeadZone {
                width: Volts(2.0),
                band: Volts(0.1),
            }),
        },
        supervisor: SupervisorConfig {
            force_limit: Newtons(20.0),
            watchdog_periods: 5,
            open_force_rate: 30.0,
            open_ratio: 0.2,
            open_samples: 20,
        },
    }
}

/// One frame of `cmd` through the encoder and a fresh decoder.
fn over_the_wire(cmd: &Command) -> Command {
    let mut out = [0u8; MAX_ENCODED];
    let n = encode(cmd, &mut out).expect("fits a frame");
    let mut d = Decoder::new();
    let got: Vec<_> = out[..n]
        .iter()
        .filter_map(|&b| d.push::<Command>(b))
        .collect();
    assert_eq!(got.len(), 1);
    got[0].expect("decodes")
}

#[test]
fn every_field_is_non_default_in_the_changed_config() {
    let (a, b) = (ControllerConfig::thesis_test1(), everything_changed());
    assert!(b.validate().is_ok(), "{:?}", b.validate());
    let differ = [
        a.sample_period != b.sample_period,
        a.law != b.law,
        a.gain != b.gain,
        a.rate_gain != b.rate_gain,
        a.allow_negative_rate_gain != b.allow_negative_rate_gain,
        a.rate_source != b.rate_source,
        a.derivative_lowpass != b.derivative_lowpass,
        a.setpoint_ramp != b.setpoint_ramp,
        a.bumpless_time != b.bumpless_time,
        a.gauge.bias != b.gauge.bias,
        a.gauge.sensitivity != b.gauge.sensitivity,
        a.gauge.tare != b.gauge.tare,
        a.gauge.rail_low != b.gauge.rail_low,
        a.gauge.rail_high != b.gauge.rail_high,
        a.gauge.rail_margin != b.gauge.rail_margin,
        a.pvdf.offset != b.pvdf.offset,
        a.pvdf.gain != b.pvdf.gain,
        a.pvdf.lowpass != b.pvdf.lowpass,
        a.pvdf.highpass != b.pvdf.highpass,
        a.pvdf.rail_low != b.pvdf.rail_low,
        a.pvdf.rail_high != b.pvdf.rail_high,
        a.pvdf.rail_margin != b.pvdf.rail_margin,
        a.pvdf.rate_limit != b.pvdf.rate_limit,
        a.output.limit != b.output.limit,
        a.output.full_scale != b.output.full_scale,
        a.output.dead_zone != b.output.dead_zone,
        a.supervisor.force_limit != b.supervisor.force_limit,
        a.supervisor.watchdog_periods != b.supervisor.watchdog_periods,
        a.supervisor.open_force_rate != b.supervisor.open_force_rate,
        a.supervisor.open_ratio != b.supervisor.open_ratio,
        a.supervisor.open_samples != b.supervisor.open_samples,
    ];
    assert!(differ.iter().all(|&d| d), "{differ:?}");
}

#[test]
fn setup_and_controller_setup_carry_the_whole_config_over_the_wire() {
    for original in [ControllerConfig::thesis_test1(), everything_changed()] {
        for mode in [Mode::Force { setpoint: 1.0 }, Mode::Grasp] {
            let setup = Command::Configure(Setup::from_config(mode, &original));
            let rest = Command::ConfigureController(ControllerSetup::from_config(&original));
            let (Command::Configure(s), Command::ConfigureController(c)) =
                (over_the_wire(&setup), over_the_wire(&rest))
            else {
                panic!("decoded to other commands");
            };
            assert_eq!(c.controller_config(&s), original);
            // And the device runs exactly that configuration.
            let mut d = Device::new();
            ack(&mut d, Command::Configure(s));
            ack(&mut d, Command::ConfigureController(c));
            assert_eq!(d.controller_config(), Some(&original), "{mode:?}");
        }
    }
}

/// Force mode at 10 N with the gauge at 0 N: u = 300·(10·0.022 − 0 − 25·0) = 66 V, saturated.
fn saturated_duty(d: &mut Device, k: u64) -> f32 {
    match d
        .command(
            Command::Sample(Sample {
                strain_gauge: 2.5,
                pvdf: Some(0.0),
                now_us: k * 1000,
            }),
            &mut NoMeter,
        )
        .0
    {
        Reply::Drive(o) => {
            assert!(o.close && o.fault.is_none(), "{o:?}");
            assert!((o.control - 66.0).abs() < 1e-3, "u = {}", o.control);
            o.duty
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_output_limit_set_over_the_link_bounds_the_duty() {
    let thesis = ControllerConfig::thesis_test1();
    let setup = Setup::from_config(Mode::Force { setpoint: 10.0 }, &thesis);
    // Defaults: 15 V limit over 15 V full scale, duty 1.
    let mut d = Device::new();
    ack(&mut d, Command::Configure(setup));
    assert_eq!(saturated_duty(&mut d, 0), 1.0);

    // A 6 V limit: duty 6/15 = 0.4, and with a 30 V full scale 6/30 = 0.2.
    let mut limited = thesis;
    limited.output.limit = Volts(6.0);
    ack(
        &mut d,
        Command::ConfigureController(ControllerSetup::from_config(&limited)),
    );
    assert!((saturated_duty(&mut d, 1) - 0.4).abs() < 1e-6);
    limited.output.full_scale = Volts(30.0);
    ack(
        &mut d,
        Command::ConfigureController(ControllerSetup::from_config(&limited)),
    );
    assert!((saturated_duty(&mut d, 2) - 0.2).abs() < 1e-6);
    // The force-mode setpoint survived both rebuilds.
    match d.command(Command::Status, &mut NoMeter).0 {
        Reply::Status(st) => assert_eq!(st.target, 10.0),
        other => panic!("{other:?}"),
    }

    // Kept across a later Configure.
    ack(&mut d, Command::Configure(setup));
    assert!((saturated_duty(&mut d, 3) - 0.2).abs() < 1e-6);
    assert_eq!(d.controller_config().unwrap().output.limit, Volts(6.0));
}

#[test]
fn a_configure_restores_the_configured_tare_not_a_tare_commands() {
    let thesis = ControllerConfig::thesis_test1();
    let setup = Setup::from_config(Mode::Grasp, &thesis);
    let mut tared = thesis;
    tared.gauge.tare = Volts(0.01);
    let mut d = Device::new();
    ack(&mut d, Command::Configure(setup));
    ack(
        &mut d,
        Command::ConfigureController(ControllerSetup::from_config(&tared)),
    );
    ack(&mut d, Command::Configure(setup));
    assert_eq!(d.controller_config(), Some(&tared));
    // A Tare on a 2.522 V reading sets the running tare to 2.522 − 2.5 = 0.022 V …
    d.command(
        Command::Sample(Sample {
            strain_gauge: 2.522,
            pvdf: Some(0.0),
            now_us: 0,
        }),
        &mut NoMeter,
    );
    ack(&mut d, Command::Tare);
    let t = d.controller_config().unwrap().gauge.tare.0;
    assert!((t - 0.022).abs() < 1e-6, "{t}");
    // … and a Configure goes back to the configured 0.01 V, the rest kept.
    ack(&mut d, Command::Configure(setup));
    assert_eq!(d.controller_config(), Some(&tared));
}

#[test]
fn a_dead_zone_set_over_the_link_lifts_a_small_command() {
    // Force mode, setpoint 0.5 N, gauge at 0.4 N, film at rest: u = 300·(0.5 − 0.4)·0.022 =
    // 0.66 V. Without compensation duty 0.66/15 = 0.044; with Fig. 16's 2 V dead zone and
    // 0.1 V band, above the band m' = width + u·(1 − width/fs) = 2 + 0.66·(13/15) = 2.572 V,
    // duty 2.572/15 = 0.171467.
    let thesis = ControllerConfig::thesis_test1();
    let setup = Setup::from_config(Mode::Force { setpoint: 0.5 }, &thesis);
    let duty = |d: &mut Device| match d
        .command(
            Command::Sample(Sample {
                strain_gauge: 2.5 + 0.044 * 0.4,
                pvdf: Some(0.0),
                now_us: 0,
            }),
            &mut NoMeter,
        )
        .0
    {
        Reply::Drive(o) => o.duty,
        other => panic!("{other:?}"),
    };
    let mut d = Device::new();
    ack(&mut d, Command::Configure(setup));
    assert!((duty(&mut d) - 0.044).abs() < 1e-4);
    let mut dz = thesis;
    dz.output.dead_zone = Some(DeadZone::fig16());
    let mut d = Device::new();
    ack(&mut d, Command::Configure(setup));
    ack(
        &mut d,
        Command::ConfigureController(ControllerSetup::from_config(&dz)),
    );
    assert!((duty(&mut d) - 0.171_467).abs() < 1e-4);
}

#[test]
fn rejected_values_are_refused_by_name_and_change_nothing() {
    let thesis = ControllerConfig::thesis_test1();
    let mut d = Device::new();
    assert_eq!(
        refusal(
            &mut d,
            Command::ConfigureController(ControllerSetup::default())
        ),
        Some(Refusal::NotConfigured)
    );
    ack(
        &mut d,
        Command::Configure(Setup::from_config(Mode::Grasp, &thesis)),
    );
    let with = |f: &dyn Fn(&mut ControllerConfig)| {
        let mut c = thesis;
        f(&mut c);
        ControllerSetup::from_config(&c)
    };
    let cases: [(&str, ControllerSetup); 8] = [
        // 600 Hz at 1 kHz: above Nyquist (500 Hz).
        (
            "derivative_lowpass",
            with(&|c| c.derivative_lowpass = Some(Hertz(600.0))),
        ),
        ("pvdf.highpass", with(&|c| c.pvdf.highpass = Hertz(0.0))),
        (
            "pvdf.lowpass",
            with(&|c| c.pvdf.lowpass = Some(Hertz(700.0))),
        ),
        ("pvdf.gain", with(&|c| c.pvdf.gain = 0.0)),
        ("output.limit", with(&|c| c.output.limit = Volts(-1.0))),
        (
            "output.dead_zone.width",
            with(&|c| {
                c.output.dead_zone = Some(DeadZone {
                    width: Volts(15.0),
                    band: Volts(0.1),
                })
            }),
        ),
        (
            "supervisor.watchdog_periods",
            with(&|c| c.supervisor.watchdog_periods = 1),
        ),
        ("setpoint_ramp", with(&|c| c.setpoint_ramp = Some(f32::NAN))),
    ];
    for (name, bad) in cases {
        assert_ne!(Refusal::parameter(name), 255, "{name} is in the table");
        let r = d.command(Command::ConfigureController(bad), &mut NoMeter).0;
        match r {
            Reply::Error(e @ LinkError::Refused { reason, .. }) => {
                assert_eq!(reason, Refusal::Invalid(Refusal::parameter(name)), "{name}");
                assert!(e.to_string().contains(&format!("`{name}`")), "{e}");
            }
            other => panic!("{name}: {other:?}"),
        }
        assert_eq!(d.controller_config(), Some(&thesis), "{name}");
    }

    // A later Configure the kept settings do not fit is refused naming the kept field: a
    // 400 Hz corner is fine at 1 kHz, above Nyquist (250 Hz) at 500 Hz.
    let corner = with(&|c| c.derivative_lowpass = Some(Hertz(400.0)));
    ack(&mut d, Command::ConfigureController(corner));
    let slow = thesis.at_sample_period(Seconds(2e-3));
    assert_eq!(
        refusal(
            &mut d,
            Command::Configure(Setup::from_config(Mode::Grasp, &slow))
        ),
        Some(Refusal::Invalid(Refusal::parameter("derivative_lowpass")))
    );
}

#[test]
fn refused_while_grasping_or_with_a_latched_fault() {
    let thesis = ControllerConfig::thesis_test1();
    let s = Setup::from_config(Mode::Grasp, &thesis);
    let mut d = Device::new();
    ack(&mut d, Command::Configure(s));
    ack(
        &mut d,
        Command::Grasp {
            force: 2.0,
            approach_duty: 0.3,
        },
    );
    for k in 0..5 {
        d.command(
            Command::Sample(Sample {
                strain_gauge: 2.5,
                pvdf: Some(0.0),
                now_us: k * 1000,
            }),
            &mut NoMeter,
        );
    }
    match d.command(Command::Status, &mut NoMeter).0 {
        Reply::Status(st) => assert_eq!(st.phase, Some(GraspPhase::Approach)),
        other => panic!("{other:?}"),
    }
    assert_eq!(
        refusal(
            &mut d,
            Command::ConfigureController(ControllerSetup::default())
        ),
        Some(Refusal::Busy)
    );

    // Force mode with a latched fault (a NaN gauge reading, code 4): refused by its code.
    let mut f = Device::new();
    ack(
        &mut f,
        Command::Configure(Setup::from_config(Mode::Force { setpoint: 1.0 }, &thesis)),
    );
    f.command(
        Command::Sample(Sample {
            strain_gauge: f32::NAN,
            pvdf: Some(0.0),
            now_us: 0,
        }),
        &mut NoMeter,
    );
    assert_eq!(
        refusal(
            &mut f,
            Command::ConfigureController(ControllerSetup::default())
        ),
        Some(Refusal::Faulted(4))
    );
    ack(&mut f, Command::ResetFault);
    ack(
        &mut f,
        Command::ConfigureController(ControllerSetup::default()),
    );
}
