//! The grasp sequencer's own settings behind the link ([`Command::ConfigureSequencer`]): they
//! take effect, survive a later `Configure`, are refused while a grasp runs, and a value the
//! firmware rejects is refused naming it.
//!
//! Independent check: the approach timeout's documented meaning alone — a grasp that sees no
//! contact stops (Stopped, not stalled by force) once the approach has lasted longer than the
//! configured timeout, counted in samples of the configured period.

mod common;

use common::{ack, refusal};
use piezogrip_firmware::{ControllerConfig, GraspConfig};
use piezogrip_link::{
    Command, Device, GraspPhase, Mode, NoMeter, Refusal, Reply, Sample, SequencerSetup, Setup,
};

fn setup() -> Setup {
    Setup::from_config(Mode::Grasp, &ControllerConfig::thesis_test1())
}

/// Samples with no force on the gauge (no object) from `from_ms` for `n` ms; the phase after.
fn run_free(d: &mut Device, s: &Setup, from_ms: u64, n: u64) -> Option<GraspPhase> {
    for k in from_ms..from_ms + n {
        d.command(
            Command::Sample(Sample {
                strain_gauge: s.gauge_bias,
                pvdf: Some(0.0),
                now_us: k * 1000,
            }),
            &mut NoMeter,
        );
    }
    match d.command(Command::Status, &mut NoMeter).0 {
        Reply::Status(st) => st.phase,
        other => panic!("status: {other:?}"),
    }
}

fn with_timeout(seconds: f32) -> SequencerSetup {
    SequencerSetup {
        approach_timeout: seconds,
        ..SequencerSetup::default()
    }
}

#[test]
fn the_approach_timeout_set_over_the_link_stops_a_grasp_without_an_object() {
    let s = setup();
    let grasp = Command::Grasp {
        force: 2.0,
        approach_duty: 0.3,
    };
    // Default (5 s): still approaching after 200 ms.
    let mut d = Device::new();
    ack(&mut d, Command::Configure(s));
    ack(&mut d, grasp);
    assert_eq!(run_free(&mut d, &s, 0, 200), Some(GraspPhase::Approach));

    // 50 ms: stopped within the 200 ms, and not before the 50 ms have passed.
    let mut d = Device::new();
    ack(&mut d, Command::Configure(s));
    ack(&mut d, Command::ConfigureSequencer(with_timeout(0.05)));
    ack(&mut d, grasp);
    assert_eq!(run_free(&mut d, &s, 0, 40), Some(GraspPhase::Approach));
    assert_eq!(run_free(&mut d, &s, 40, 160), Some(GraspPhase::Stopped));

    // Kept across a later Configure (the gripper's settings are the device's, not the setup's).
    let mut d = Device::new();
    ack(&mut d, Command::Configure(s));
    ack(&mut d, Command::ConfigureSequencer(with_timeout(0.05)));
    ack(&mut d, Command::Configure(s));
    ack(&mut d, grasp);
    assert_eq!(run_free(&mut d, &s, 0, 200), Some(GraspPhase::Stopped));
}

#[test]
fn sequencer_settings_are_refused_while_grasping_in_force_mode_or_out_of_range() {
    let s = setup();
    let mut d = Device::new();
    assert_eq!(
        refusal(
            &mut d,
            Command::ConfigureSequencer(SequencerSetup::default())
        ),
        Some(Refusal::NotConfigured)
    );
    ack(
        &mut d,
        Command::Configure(Setup::from_config(
            Mode::Force { setpoint: 1.0 },
            &ControllerConfig::thesis_test1(),
        )),
    );
    assert_eq!(
        refusal(
            &mut d,
            Command::ConfigureSequencer(SequencerSetup::default())
        ),
        Some(Refusal::WrongMode)
    );

    ack(&mut d, Command::Configure(s));
    for (name, bad) in [
        (
            "tolerance_fraction",
            SequencerSetup {
                tolerance_fraction: 1.5,
                ..SequencerSetup::default()
            },
        ),
        (
            "integral_gain",
            SequencerSetup {
                integral_gain: -1.0,
                ..SequencerSetup::default()
            },
        ),
        ("approach_timeout", with_timeout(f32::NAN)),
    ] {
        let r = refusal(&mut d, Command::ConfigureSequencer(bad));
        assert_eq!(
            r,
            Some(Refusal::Invalid(Refusal::parameter(name))),
            "{name}"
        );
        assert_ne!(Refusal::parameter(name), 255, "{name} is in the table");
    }

    ack(
        &mut d,
        Command::Grasp {
            force: 2.0,
            approach_duty: 0.3,
        },
    );
    run_free(&mut d, &s, 0, 5);
    assert_eq!(
        refusal(
            &mut d,
            Command::ConfigureSequencer(SequencerSetup::default())
        ),
        Some(Refusal::Busy)
    );
}

#[test]
fn the_setup_round_trips_the_firmware_config() {
    let g = GraspConfig {
        tolerance_fraction: 0.02,
        integral_gain: 55.0,
        hold_fraction: 0.03,
        release_time: piezogrip_firmware::units::Seconds(0.7),
        ..GraspConfig::default()
    };
    let back = SequencerSetup::from_config(&g).grasp_config(g.controller, g.reflex);
    assert_eq!(back, g);
}
