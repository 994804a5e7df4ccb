//! A gripper's firmware configuration reaches the virtual gripper's device
//! (`ServerOptions::with_firmware_config`, `Rig::configured`: `virtual --gripper FILE`).
//!
//! Independent check: the approach timeout's documented meaning alone. With the jaws 50 mm
//! from the object, an approach at duty 0.3 takes seconds (8 mm takes about 0.68 s), so a
//! 0.1 s approach timeout must stop the grasp (Stopped) within a few hundred milliseconds,
//! while the firmware's default 5 s leaves it approaching. And the output stage's documented
//! saturation alone: with a 3 V output limit over the 15 V full scale no commanded duty exceeds
//! 3/15 = 0.2, where the approach's duty 0.3 would otherwise be commanded.

use piezogrip_firmware::GraspConfig;
use piezogrip_firmware::units::{Seconds, Volts};
use piezogrip_link::{Command, ControllerSetup, GraspPhase, Mode, Reply, SequencerSetup, Setup};
use piezogrip_plant::Apparatus;
use piezogrip_virtual::{Rig, ServerOptions, host_firmware};

/// The rig `options` configure (as `virtual --gripper` does), 50 mm open, seed 0.
fn rig(options: &ServerOptions) -> Rig {
    Rig::configured(
        &options.apparatus,
        options.sample_rate,
        0.05,
        0,
        host_firmware(),
        options.setup,
        options.controller,
        options.sequencer,
    )
    .unwrap()
}

fn phase_after(options: &ServerOptions, samples: usize) -> Option<GraspPhase> {
    let mut rig = rig(options);
    let r = rig
        .command(Command::Grasp {
            force: 2.0,
            approach_duty: 0.3,
        })
        .unwrap();
    assert!(matches!(r, Reply::Ack(_)), "{r:?}");
    for _ in 0..samples {
        rig.sample().unwrap();
    }
    rig.status().phase
}

#[test]
fn the_files_sequencer_settings_and_sample_rate_reach_the_device() {
    let mut config = GraspConfig {
        approach_timeout: Seconds(0.1),
        ..GraspConfig::default()
    };
    config.controller.gain = 150.0;
    let options = ServerOptions::default().with_firmware_config(2000.0, &config);
    assert_eq!(options.sample_rate, 2000.0);
    assert_eq!(
        options.setup,
        Some(Setup::from_config(Mode::Grasp, &config.controller))
    );
    assert_eq!(
        options.sequencer,
        Some(SequencerSetup::from_config(&config))
    );
    // 300 samples at 2 kHz = 0.15 s, past the 0.1 s timeout.
    assert_eq!(phase_after(&options, 300), Some(GraspPhase::Stopped));
    // The firmware's defaults (5 s): still approaching at the same instant.
    let defaults = ServerOptions {
        sample_rate: 2000.0,
        ..ServerOptions::default()
    };
    assert_eq!(phase_after(&defaults, 300), Some(GraspPhase::Approach));
}

#[test]
fn a_setting_the_firmware_refuses_is_a_configuration_error_naming_it() {
    let config = GraspConfig {
        hold_fraction: 2.0,
        ..GraspConfig::default()
    };
    let o = ServerOptions::default().with_firmware_config(1000.0, &config);
    let e = Rig::configured(
        &Apparatus::rhino_xr1(),
        1000.0,
        0.008,
        0,
        host_firmware(),
        o.setup,
        o.controller,
        o.sequencer,
    )
    .err()
    .expect("refused");
    assert!(e.to_string().contains("hold_fraction"), "{e}");
}

/// The largest commanded duty and the jaw travel (m) over `samples` samples of a 2 N grasp at
/// approach duty 0.3, from 50 mm open.
fn duty_and_travel(options: &ServerOptions, samples: usize) -> (f64, f64) {
    let mut rig = rig(options);
    let gap0 = rig.view().gap;
    let r = rig
        .command(Command::Grasp {
            force: 2.0,
            approach_duty: 0.3,
        })
        .unwrap();
    assert!(matches!(r, Reply::Ack(_)), "{r:?}");
    let mut max: f64 = 0.0;
    for _ in 0..samples {
        rig.sample().unwrap();
        max = max.max(rig.view().command_duty);
    }
    (max, gap0 - rig.view().gap)
}

#[test]
fn the_files_output_limit_reaches_the_device() {
    // [controller] output limit 3 V over the 15 V full scale: the approach's 0.3·15 = 4.5 V
    // saturates at 3 V, so no commanded duty exceeds 3/15 = 0.2.
    let mut config = GraspConfig::default();
    config.controller.output.limit = Volts(3.0);
    let options = ServerOptions::default().with_firmware_config(1000.0, &config);
    assert_eq!(
        options.controller,
        Some(ControllerSetup::from_config(&config.controller))
    );
    let (limited, limited_travel) = duty_and_travel(&options, 300);
    assert!((limited - 0.2).abs() < 1e-6, "duty {limited}");
    // Without the ConfigureController (what the device ran before it existed): 0.3.
    let setup_only = ServerOptions {
        controller: None,
        ..options.clone()
    };
    let (full, full_travel) = duty_and_travel(&setup_only, 300);
    assert!((full - 0.3).abs() < 1e-6, "duty {full}");
    // The approach is measurably slower: less travel in the same 0.3 s.
    assert!(
        limited_travel < 0.85 * full_travel,
        "{limited_travel} m against {full_travel} m"
    );
}
