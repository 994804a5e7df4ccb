//! The device's link-loss watchdog: a host that falls silent mid-grasp leaves the motor stopped.
//!
//! Independent check: the stop time follows from the configured timeout alone — the first
//! sample more than `timeout_us` after the last command must carry zero duty and every later one
//! too, while every sample before it still carries the approach duty the grasp was started with
//! (the jaws are in free air: the gauge reads its bias, the film 0 V, so nothing else stops them).

use piezogrip_firmware::ControllerConfig;
use piezogrip_link::{Command, Device, Mode, NoMeter, Reply, Sample, Setup};

const PERIOD_US: u64 = 1000;
const TIMEOUT_US: u32 = 100_000;
const APPROACH: f32 = 0.3;

fn grasping_device() -> (Device, Setup) {
    let setup = Setup::from_config(Mode::Grasp, &ControllerConfig::thesis_test1());
    let mut d = Device::new();
    let m = &mut NoMeter;
    assert!(matches!(
        d.command(Command::Configure(setup), m).0,
        Reply::Ack(_)
    ));
    assert!(matches!(
        d.command(
            Command::Watchdog {
                timeout_us: TIMEOUT_US
            },
            m
        )
        .0,
        Reply::Ack(_)
    ));
    assert!(matches!(
        d.command(
            Command::Grasp {
                force: 2.0,
                approach_duty: APPROACH
            },
            m
        )
        .0,
        Reply::Ack(_)
    ));
    (d, setup)
}

fn sample(d: &mut Device, setup: &Setup, now_us: u64) -> f32 {
    let s = Sample {
        strain_gauge: setup.gauge_bias,
        pvdf: Some(0.0),
        now_us,
    };
    match d.sample(s, &mut NoMeter).0 {
        Reply::Drive(out) => out.duty,
        other => panic!("expected a drive, got {other:?}"),
    }
}

#[test]
fn a_silent_host_stops_the_motor_one_timeout_after_its_last_command() {
    let (mut d, setup) = grasping_device();
    // The last command was stamped at sample time 0 (no sample yet).
    let mut stopped_at = None;
    for k in 1..=300u64 {
        let t = k * PERIOD_US;
        let duty = sample(&mut d, &setup, t);
        if t <= u64::from(TIMEOUT_US) {
            assert!(
                (duty - APPROACH).abs() < 1e-6,
                "approach duty expected at {t} µs, got {duty}"
            );
            assert!(!d.link_lost());
        } else {
            assert_eq!(duty, 0.0, "motor must be off at {t} µs");
            stopped_at.get_or_insert(t);
        }
    }
    assert_eq!(stopped_at, Some(u64::from(TIMEOUT_US) + PERIOD_US));
    let st = match d.command(Command::Status, &mut NoMeter).0 {
        Reply::Status(st) => st,
        other => panic!("{other:?}"),
    };
    assert!(st.link_lost);
    assert_eq!(st.fault, Some(piezogrip_firmware::Fault::External.code()));
    // ResetFault clears it; the sequencer is then stopped, motor off.
    d.command(Command::ResetFault, &mut NoMeter);
    assert!(!d.link_lost());
    assert_eq!(sample(&mut d, &setup, 301 * PERIOD_US), 0.0);
}

#[test]
fn a_heartbeating_host_keeps_the_grasp_running_and_a_disarmed_watchdog_never_trips() {
    let (mut d, setup) = grasping_device();
    for k in 1..=400u64 {
        let duty = sample(&mut d, &setup, k * PERIOD_US);
        assert!((duty - APPROACH).abs() < 1e-6, "at sample {k}: {duty}");
        if k % 50 == 0 {
            assert!(matches!(
                d.command(Command::Status, &mut NoMeter).0,
                Reply::Status(_)
            ));
        }
    }
    let (mut d, setup) = grasping_device();
    d.command(Command::Watchdog { timeout_us: 0 }, &mut NoMeter);
    for k in 1..=400u64 {
        let duty = sample(&mut d, &setup, k * PERIOD_US);
        assert!((duty - APPROACH).abs() < 1e-6, "at sample {k}: {duty}");
    }
    assert!(!d.link_lost());
}

#[test]
fn the_watchdog_keeps_the_device_within_the_images_state_budget() {
    // crates/firmware-m4 checks size_of::<Device>() <= 1 KiB at compile time; the host's layout
    // has the same field sizes and alignments (u64 aligned to 8 on both).
    assert!(
        core::mem::size_of::<Device>() <= 1024,
        "{}",
        core::mem::size_of::<Device>()
    );
}
