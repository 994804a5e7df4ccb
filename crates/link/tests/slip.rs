//! The slip detector behind the link: bursts of film samples, their count checked, the detector's
//! and reflex's configuration, lift and place, and the detector's budget read back.
//!
//! Independent checks: the raised target follows from the reflex's documented defaults alone
//! (`target × 1.8 + 0.5 N`, [`ReflexConfig::default`]); the expected burst length is the
//! controller's period over the detector's (1 ms / 100 µs = 10); a counting meter's ticks are
//! summed as its calls dictate.

mod common;

use common::{ack, refused};
use piezogrip_firmware::{ControllerConfig, ReflexConfig};
use piezogrip_link::{
    Burst, Command, CommandKind, Device, GraspPhase, LinkError, MAX_BURST, Meter, Mode, NoMeter,
    Refusal, Reply, Sample, Setup, SlipSetup,
};

fn setup(mode: Mode) -> Setup {
    Setup::from_config(mode, &ControllerConfig::thesis_test1())
}

fn burst(s: &Setup, force: f32, now_us: u64, film: &[f32]) -> Command {
    let blank = vec![false; film.len()];
    Command::Burst(
        Burst::new(
            Sample {
                strain_gauge: s.gauge_bias + s.gauge_sensitivity * force,
                pvdf: Some(0.0),
                now_us,
            },
            film,
            &blank,
        )
        .unwrap(),
    )
}

#[test]
fn a_burst_of_another_length_is_refused_naming_its_count() {
    let s = setup(Mode::Grasp);
    let mut d = Device::new();
    // Unconfigured, then force mode: refused for that.
    assert_eq!(
        refused(d.command(burst(&s, 0.0, 0, &[]), &mut NoMeter).0),
        Some(Refusal::NotConfigured)
    );
    ack(
        &mut d,
        Command::Configure(setup(Mode::Force { setpoint: 1.0 })),
    );
    assert_eq!(
        refused(d.command(burst(&s, 0.0, 0, &[]), &mut NoMeter).0),
        Some(Refusal::WrongMode)
    );
    ack(&mut d, Command::Configure(s));
    // The first burst may be empty (no film before the first control sample) …
    assert!(matches!(
        d.command(burst(&s, 0.0, 0, &[]), &mut NoMeter).0,
        Reply::SlipDrive(_)
    ));
    // … later ones carry 1 ms / 100 µs = 10 samples, and nothing else.
    for n in [0usize, 7, 9] {
        let r = d
            .command(burst(&s, 0.0, 1000, &vec![0.0; n]), &mut NoMeter)
            .0;
        assert_eq!(
            refused(r),
            Some(Refusal::BurstCount {
                got: n as u8,
                expected: 10
            })
        );
        let text = match r {
            Reply::Error(e) => e.to_string(),
            _ => unreachable!(),
        };
        assert!(
            text.contains("`count`")
                && text.contains(&format!("{n} film"))
                && text.contains("expected 10"),
            "{text}"
        );
    }
    assert!(matches!(
        d.command(burst(&s, 0.0, 1000, &[0.0; 10]), &mut NoMeter).0,
        Reply::SlipDrive(_)
    ));
    // More than the array holds cannot be built.
    assert!(
        Burst::new(
            Sample {
                strain_gauge: 0.0,
                pvdf: None,
                now_us: 0
            },
            &[0.0; MAX_BURST + 1],
            &[false; MAX_BURST + 1]
        )
        .is_none()
    );
}

#[test]
fn the_detector_configuration_is_checked_and_named() {
    let s = setup(Mode::Grasp);
    let mut d = Device::new();
    ack(
        &mut d,
        Command::Configure(setup(Mode::Force { setpoint: 1.0 })),
    );
    let r = d.command(Command::ConfigureSlip(SlipSetup::default()), &mut NoMeter);
    assert_eq!(refused(r.0), Some(Refusal::WrongMode));
    ack(&mut d, Command::Configure(s));
    let name = |r: Reply| match r {
        Reply::Error(e @ LinkError::Refused { .. }) => e.to_string(),
        other => panic!("{other:?}"),
    };
    // Above Nyquist of the 10 kHz detector.
    let bad = SlipSetup {
        band_high: 6000.0,
        ..SlipSetup::default()
    };
    let t = name(d.command(Command::ConfigureSlip(bad), &mut NoMeter).0);
    assert!(t.contains("`slip.band_high`"), "{t}");
    // 1 ms is no whole multiple of 300 µs.
    let bad = SlipSetup {
        sample_period: 3e-4,
        band_low: 500.0,
        band_high: 1500.0,
        ..SlipSetup::default()
    };
    let t = name(d.command(Command::ConfigureSlip(bad), &mut NoMeter).0);
    assert!(t.contains("`slip.sample_period`"), "{t}");
    // 1 ms over 50 µs = 20 samples: more than a burst holds.
    let bad = SlipSetup {
        sample_period: 5e-5,
        band_high: 4000.0,
        ..SlipSetup::default()
    };
    let t = name(d.command(Command::ConfigureSlip(bad), &mut NoMeter).0);
    assert!(t.contains("`slip.sample_period`"), "{t}");
    let bad = SlipSetup {
        reflex_factor: 0.5,
        ..SlipSetup::default()
    };
    let t = name(d.command(Command::ConfigureSlip(bad), &mut NoMeter).0);
    assert!(t.contains("`reflex.factor`"), "{t}");
    // 200 µs: 5 samples per burst from then on.
    ack(
        &mut d,
        Command::ConfigureSlip(SlipSetup {
            sample_period: 2e-4,
            band_high: 2000.0,
            band_low: 800.0,
            ..SlipSetup::default()
        }),
    );
    assert!(matches!(
        d.command(burst(&s, 0.0, 0, &[]), &mut NoMeter).0,
        Reply::SlipDrive(_)
    ));
    assert_eq!(
        refused(d.command(burst(&s, 0.0, 1000, &[0.0; 10]), &mut NoMeter).0),
        Some(Refusal::BurstCount {
            got: 10,
            expected: 5
        })
    );
    // Not while a grasp runs.
    ack(
        &mut d,
        Command::Grasp {
            force: 1.0,
            approach_duty: 0.3,
        },
    );
    let r = d.command(Command::ConfigureSlip(SlipSetup::default()), &mut NoMeter);
    assert_eq!(refused(r.0), Some(Refusal::Busy));
    assert_eq!(
        r.0,
        Reply::Error(LinkError::Refused {
            command: CommandKind::ConfigureSlip,
            reason: Refusal::Busy
        })
    );
}

/// Counts its brackets: every measurement is `ticks` long.
struct Counting {
    ticks: u32,
    stops: u32,
}

impl Meter for Counting {
    fn start(&mut self) {}
    fn stop(&mut self) -> u32 {
        self.stops += 1;
        self.ticks
    }
}

#[test]
fn a_slip_in_lift_raises_the_target_by_the_reflex_and_the_costs_are_read_back() {
    let s = setup(Mode::Grasp);
    let mut d = Device::new();
    ack(&mut d, Command::Configure(s));
    ack(&mut d, Command::ConfigureSlip(SlipSetup::default()));
    // Lift is refused before the sequencer holds anything.
    assert_eq!(
        refused(d.command(Command::Lift, &mut NoMeter).0),
        Some(Refusal::WrongPhase(GraspPhase::Open))
    );
    let target = 1.0f32;
    ack(
        &mut d,
        Command::Grasp {
            force: target,
            approach_duty: 0.3,
        },
    );
    let mut m = Counting { ticks: 3, stops: 0 };
    let mut now = 0u64;
    let mut noise = 1u32;
    let mut quiet = || {
        noise = noise.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        5e-5 * ((noise >> 8) as f32 / 16_777_216.0 - 0.5)
    };
    let step = |d: &mut Device, m: &mut Counting, film: &[f32], now: &mut u64| {
        let r = d.command(burst(&s, target, *now, film), m).0;
        *now += 1000;
        match r {
            Reply::SlipDrive(o) => o,
            other => panic!("{other:?}"),
        }
    };
    let first = step(&mut d, &mut m, &[], &mut now);
    assert_eq!(first.onsets, 0);
    // The gauge reads the target: contact, then force control.
    let mut phase = first.drive.phase;
    for _ in 0..50 {
        if phase == Some(GraspPhase::ForceControl) {
            break;
        }
        let film: Vec<f32> = (0..10).map(|_| quiet()).collect();
        phase = step(&mut d, &mut m, &film, &mut now).drive.phase;
    }
    assert_eq!(phase, Some(GraspPhase::ForceControl));
    ack(&mut d, Command::Lift);
    assert_eq!(
        refused(d.command(Command::Lift, &mut NoMeter).0),
        Some(Refusal::WrongPhase(GraspPhase::Lift))
    );
    // 100 ms of quiet film (the detector's 30 ms quiet period after arming passes), then a
    // 2 mV, 2 kHz ring: one onset, and the next update raises the target.
    for _ in 0..100 {
        let film: Vec<f32> = (0..10).map(|_| quiet()).collect();
        let o = step(&mut d, &mut m, &film, &mut now);
        assert_eq!(o.onsets, 0, "a false alarm in quiet film");
        assert!(o.holding);
    }
    let mut onset_at = None;
    let mut raised = None;
    for b in 0..20u32 {
        let film: Vec<f32> = (0..10u32)
            .map(|j| {
                let k = (b * 10 + j) as f32;
                2e-3 * (core::f32::consts::TAU * 2000.0 * k * 1e-4).sin() + quiet()
            })
            .collect();
        let o = step(&mut d, &mut m, &film, &mut now);
        if o.onsets != 0 && onset_at.is_none() {
            onset_at = Some(b);
        }
        if o.slip_count > 0 && raised.is_none() {
            raised = Some((b, o));
        }
    }
    let at = onset_at.expect("the ring was not detected");
    let (b, o) = raised.expect("no slip counted");
    // The burst's film runs before its control sample's update: the verdict acts at once.
    assert_eq!(b, at);
    assert_eq!(o.drive.phase, Some(GraspPhase::Lift));
    let r = ReflexConfig::default();
    assert_eq!((r.factor, r.step.0), (1.8, 0.5));
    assert_eq!(o.extra_force, target * 1.8 + 0.5 - target);
    // The meter: two brackets per burst (detector, update), each 3 ticks; the detector's figures
    // count the bursts with film only.
    let (budget, slip) = match (
        d.command(Command::Budget, &mut NoMeter).0,
        d.command(Command::SlipBudget, &mut NoMeter).0,
    ) {
        (Reply::Budget { updates, ticks, .. }, Reply::SlipBudget(s)) => ((updates, ticks), s),
        other => panic!("{other:?}"),
    };
    assert_eq!(m.stops, 2 * budget.0);
    assert_eq!(budget.1, 3 * u64::from(budget.0));
    assert_eq!(
        slip.bursts,
        budget.0 - 1,
        "every burst but the first had film"
    );
    assert_eq!(slip.samples, 10 * slip.bursts);
    assert_eq!(slip.detector_ticks, 3 * u64::from(slip.bursts));
    assert_eq!(slip.update_ticks, 3 * u64::from(slip.bursts));
    assert_eq!((slip.detector_max, slip.period_max), (3, 6));
    // Place, then Place again is refused.
    ack(&mut d, Command::Place);
    assert_eq!(
        refused(d.command(Command::Place, &mut NoMeter).0),
        Some(Refusal::WrongPhase(GraspPhase::Place))
    );
}

#[test]
fn the_device_with_the_detector_keeps_within_the_images_state_budget() {
    // crates/firmware-m4 asserts size_of::<Device>() <= 1 KiB when the image is built; the
    // host's layout has the same field sizes and alignments.
    let n = core::mem::size_of::<Device>();
    assert!(n <= 1024, "{n} bytes");
}

#[test]
fn the_appended_variants_leave_the_earlier_indices_as_they_were() {
    // postcard writes an enum's variant index first (a varint; one byte below 128). The indices
    // before the slip messages were appended: Command 0–13 (Configure … Stop), Reply 0–7
    // (Ready … Status), Refusal 0–4 (NotConfigured … Invalid).
    let index = |bytes: &[u8]| bytes[0];
    let mut buf = [0u8; 96];
    let cmd = |c: &Command, buf: &mut [u8; 96]| index(postcard::to_slice(c, buf).unwrap());
    assert_eq!(cmd(&Command::Release, &mut buf), 2);
    assert_eq!(cmd(&Command::Budget, &mut buf), 10);
    assert_eq!(cmd(&Command::Stop, &mut buf), 13);
    assert_eq!(
        cmd(&Command::ConfigureSlip(SlipSetup::default()), &mut buf),
        14
    );
    assert_eq!(cmd(&Command::Lift, &mut buf), 15);
    assert_eq!(cmd(&Command::Place, &mut buf), 16);
    assert_eq!(cmd(&burst(&setup(Mode::Grasp), 0.0, 0, &[]), &mut buf), 17);
    assert_eq!(cmd(&Command::SlipBudget, &mut buf), 18);
    let reply = |r: &Reply, buf: &mut [u8; 96]| index(postcard::to_slice(r, buf).unwrap());
    assert_eq!(reply(&Reply::Halted, &mut buf), 5);
    assert_eq!(reply(&Reply::SlipBudget(Default::default()), &mut buf), 9);
    let refusal = |r: &Refusal, buf: &mut [u8; 96]| index(postcard::to_slice(r, buf).unwrap());
    assert_eq!(refusal(&Refusal::Invalid(3), &mut buf), 4);
    assert_eq!(
        refusal(
            &Refusal::BurstCount {
                got: 1,
                expected: 10
            },
            &mut buf
        ),
        5
    );
    // The largest burst and the slip setup fit one frame.
    let worst = Command::Burst(Burst {
        sample: Sample {
            strain_gauge: f32::NAN,
            pvdf: Some(f32::NAN),
            now_us: u64::MAX,
        },
        count: u8::MAX,
        film: [f32::NAN; MAX_BURST],
        blank: u16::MAX,
    });
    let mut out = [0u8; piezogrip_link::MAX_ENCODED];
    assert!(piezogrip_link::encode(&worst, &mut out).is_ok());
}
