//! The decoder against arbitrary and corrupted input (proptest), and the device's answers.
//!
//! Independent checks: a CRC-32 detects every error burst of ≤ 32 bits (a property of any
//! degree-32 CRC polynomial with a non-zero constant term), so a frame with such a burst in its
//! content must be refused, whatever the burst; random bytes must never panic the decoder, and
//! every frame the device is sent gets exactly one answer.

use piezogrip_link::{
    Burst, Command, ControllerSetup, DeadZoneSetup, Decoder, Device, LawCode, LinkError,
    MAX_ENCODED, MAX_FRAME, Mode, NoMeter, RateSourceCode, Refusal, Reply, Sample, Setup,
    SlipSetup, VERSION, encode,
};
use proptest::prelude::*;

fn command() -> impl Strategy<Value = Command> {
    prop_oneof![
        (
            any::<u32>(),
            proptest::option::of(any::<u32>()),
            any::<u64>()
        )
            .prop_map(|(g, p, t)| {
                Command::Sample(Sample {
                    strain_gauge: f32::from_bits(g),
                    pvdf: p.map(f32::from_bits),
                    now_us: t,
                })
            }),
        any::<u32>().prop_map(|f| Command::SetSetpoint {
            force: f32::from_bits(f)
        }),
        (any::<u32>(), any::<u32>()).prop_map(|(f, d)| Command::Grasp {
            force: f32::from_bits(f),
            approach_duty: f32::from_bits(d)
        }),
        (any::<bool>(), any::<u32>(), any::<u32>()).prop_map(|(l, k, r)| Command::SetGains {
            law: if l { LawCode::Fig1 } else { LawCode::Fig23 },
            gain: f32::from_bits(k),
            rate_gain: f32::from_bits(r)
        }),
        Just(Command::Release),
        Just(Command::Tare),
        Just(Command::ResetFault),
        Just(Command::Budget),
        any::<u16>().prop_map(|every| Command::TelemetryRate { every }),
        any::<u32>().prop_map(|timeout_us| Command::Watchdog { timeout_us }),
        Just(Command::Status),
        Just(Command::Stop),
        (
            any::<u32>(),
            proptest::option::of(any::<u32>()),
            any::<u64>(),
            any::<u8>(),
            proptest::array::uniform10(any::<u32>()),
            any::<u16>(),
        )
            .prop_map(|(g, p, t, count, film, blank)| {
                Command::Burst(Burst {
                    sample: Sample {
                        strain_gauge: f32::from_bits(g),
                        pvdf: p.map(f32::from_bits),
                        now_us: t,
                    },
                    count,
                    film: film.map(f32::from_bits),
                    blank,
                })
            }),
        (
            any::<bool>(),
            proptest::array::uniform12(any::<u32>()),
            any::<bool>()
        )
            .prop_map(|(detection, f, reflex)| {
                let f = f.map(f32::from_bits);
                Command::ConfigureSlip(SlipSetup {
                    detection,
                    sample_period: f[0],
                    band_low: f[1],
                    band_high: f[2],
                    energy_time: f[3],
                    baseline_time: f[4],
                    floor: f[5],
                    drift: f[6],
                    threshold: f[7],
                    suppress_time: f[8],
                    reflex,
                    reflex_factor: f[9],
                    reflex_step: f[10],
                    reflex_refractory: f[11],
                })
            }),
        Just(Command::Lift),
        Just(Command::Place),
        Just(Command::SlipBudget),
        (
            any::<bool>(),
            proptest::array::uniform16(any::<u32>()),
            proptest::array::uniform5(proptest::option::of(any::<u32>())),
            (any::<u32>(), any::<u32>()),
        )
            .prop_map(|(numeric, f, o, (w, n))| {
                let f = f.map(f32::from_bits);
                let o = o.map(|x| x.map(f32::from_bits));
                Command::ConfigureController(ControllerSetup {
                    rate_source: if numeric {
                        RateSourceCode::NumericDerivative
                    } else {
                        RateSourceCode::Pvdf
                    },
                    derivative_lowpass: o[0],
                    setpoint_ramp: o[1],
                    bumpless_time: f[0],
                    gauge_tare: f[1],
                    gauge_rail_low: f[2],
                    gauge_rail_high: f[3],
                    gauge_rail_margin: f[4],
                    pvdf_offset: f[5],
                    pvdf_gain: f[6],
                    pvdf_lowpass: o[2],
                    pvdf_highpass: f[7],
                    pvdf_rail_low: f[8],
                    pvdf_rail_high: f[9],
                    pvdf_rail_margin: f[10],
                    pvdf_rate_limit: f[11],
                    output_limit: f[12],
                    output_full_scale: f[13],
                    output_dead_zone: o[3]
                        .zip(o[4])
                        .map(|(width, band)| DeadZoneSetup { width, band }),
                    watchdog_periods: w,
                    open_force_rate: f[14],
                    open_ratio: f[15],
                    open_samples: n,
                })
            }),
    ]
}

fn wire(cmd: &Command) -> Vec<u8> {
    let mut out = [0u8; MAX_ENCODED];
    let n = encode(cmd, &mut out).unwrap();
    out[..n].to_vec()
}

fn decode_all(bytes: &[u8]) -> Vec<Result<Command, LinkError>> {
    let mut d = Decoder::new();
    bytes.iter().filter_map(|&b| d.push::<Command>(b)).collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn arbitrary_bytes_never_panic_and_each_frame_is_answered(
        bytes in proptest::collection::vec(any::<u8>(), 0..600)
    ) {
        let frames = decode_all(&bytes);
        // A frame ends at each zero byte that follows at least one non-zero byte.
        let mut ends = 0;
        let mut open = false;
        for &b in &bytes {
            if b == 0 { if open { ends += 1; } open = false; } else { open = true; }
        }
        prop_assert_eq!(frames.len(), ends);
        let mut dev = Device::new();
        for f in frames {
            let (reply, _) = dev.handle(f, &mut NoMeter);
            // Unconfigured: nothing but an error, an ack or a budget can come back.
            prop_assert!(!matches!(reply, Reply::Drive(_) | Reply::Telemetry(_)));
        }
    }

    #[test]
    fn every_command_round_trips(cmd in command()) {
        let got = decode_all(&wire(&cmd));
        prop_assert_eq!(got.len(), 1);
        // Compare by bits: NaN payloads must survive too.
        let again = wire(got[0].as_ref().unwrap());
        prop_assert_eq!(again, wire(&cmd));
    }

    #[test]
    fn a_burst_of_up_to_32_bits_in_the_content_is_refused(
        cmd in command(),
        start in any::<prop::sample::Index>(),
        pattern in 1u32..,
        width in 1usize..=32,
    ) {
        let w = wire(&cmd);
        let mut raw = cobs::decode_vec(&w[..w.len() - 1]).unwrap();
        let bits = raw.len() * 8;
        let first = start.index(bits - width + 1);
        // Flip bit `first` and the last bit of the burst, and any pattern in between.
        let mask = (u64::from(pattern) | 1 | (1u64 << (width - 1))) & ((1u64 << width) - 1);
        for k in 0..width {
            if mask >> k & 1 == 1 {
                let b = first + k;
                raw[b / 8] ^= 1 << (b % 8);
            }
        }
        let mut corrupted = cobs::encode_vec(&raw);
        corrupted.push(0);
        let got = decode_all(&corrupted);
        prop_assert_eq!(got.len(), 1);
        prop_assert!(got[0].is_err(), "accepted a corrupted frame: {:?}", got[0]);
    }

    #[test]
    fn flipped_bits_on_the_wire_are_never_accepted(
        cmd in command(),
        flips in proptest::collection::vec(any::<prop::sample::Index>(), 1..4),
    ) {
        let mut w = wire(&cmd);
        let n = w.len() - 1; // keep the final delimiter
        let mut changed = false;
        for f in &flips {
            let b = f.index(n * 8);
            w[b / 8] ^= 1 << (b % 8);
            changed = true;
        }
        prop_assume!(changed && w != wire(&cmd));
        for r in decode_all(&w) {
            prop_assert!(r.is_err(), "accepted {:?} from a corrupted frame of {:?}", r, cmd);
        }
    }
}

/// A frame around `body` (the postcard message) with a correct CRC: what a sender with a
/// broken encoder would put on the wire, so that only the message's own checks can refuse it.
fn frame_around(body: &[u8]) -> Vec<u8> {
    let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);
    let mut raw = vec![VERSION];
    raw.extend_from_slice(body);
    let sum = crc.checksum(&raw);
    raw.extend_from_slice(&sum.to_le_bytes());
    let mut w = cobs::encode_vec(&raw);
    w.push(0);
    w
}

/// The largest `ConfigureController`: every option set, both counts needing 5 varint bytes.
fn largest_controller_setup() -> Command {
    Command::ConfigureController(ControllerSetup {
        derivative_lowpass: Some(100.0),
        setpoint_ramp: Some(50.0),
        pvdf_lowpass: Some(200.0),
        output_dead_zone: Some(DeadZoneSetup {
            width: 2.0,
            band: 0.1,
        }),
        watchdog_periods: u32::MAX,
        open_samples: u32::MAX,
        ..ControllerSetup::default()
    })
}

#[test]
fn the_largest_controller_setup_fits_a_frame_and_round_trips() {
    let cmd = largest_controller_setup();
    let mut body = [0u8; 128];
    let n = postcard::to_slice(&cmd, &mut body).unwrap().len();
    // The command's index (1 byte), then the setup: the rate source (1), three optional f32s
    // (3·5), the optional dead zone (1 + 8), sixteen f32s (16·4), two u32 varints (2·5): 99.
    assert_eq!(n, 1 + 99);
    assert!(1 + n + 4 <= MAX_FRAME);
    assert_eq!(decode_all(&wire(&cmd)), vec![Ok(cmd)]);
}

#[test]
fn a_truncated_or_malformed_controller_setup_is_a_bad_frame_not_a_panic() {
    for cmd in [
        largest_controller_setup(),
        Command::ConfigureController(ControllerSetup::default()),
    ] {
        let mut buf = [0u8; 128];
        let body = postcard::to_slice(&cmd, &mut buf).unwrap().to_vec();
        assert_eq!(decode_all(&frame_around(&body)), vec![Ok(cmd)]);
        // Every truncation, with its CRC right: the message's bounds checks refuse it.
        for k in 0..body.len() {
            assert_eq!(
                decode_all(&frame_around(&body[..k])),
                vec![Err(LinkError::BadFrame)],
                "{k} of {} bytes",
                body.len()
            );
        }
        // A trailing byte.
        let mut long = body.clone();
        long.push(7);
        assert_eq!(
            decode_all(&frame_around(&long)),
            vec![Err(LinkError::BadFrame)]
        );
        // Byte 1 is the rate source's code (0 film, 1 derivative), byte 2 the derivative
        // low-pass's option flag (0 none, 1 some): other values are no message.
        for (at, bad) in [(1, 2u8), (1, 0x80), (2, 2), (2, 0xFF)] {
            let mut m = body.clone();
            m[at] = bad;
            assert_eq!(
                decode_all(&frame_around(&m)),
                vec![Err(LinkError::BadFrame)],
                "byte {at} = {bad}"
            );
        }
    }
}

fn setup(mode: Mode) -> Setup {
    Setup::from_config(mode, &piezogrip_firmware::ControllerConfig::thesis_test1())
}

#[test]
fn commands_are_refused_by_state_and_each_answered() {
    let mut d = Device::new();
    let s = Command::Sample(Sample {
        strain_gauge: 2.5,
        pvdf: Some(0.0),
        now_us: 0,
    });
    let refused = |r: Reply| match r {
        Reply::Error(LinkError::Refused { reason, .. }) => Some(reason),
        _ => None,
    };
    assert_eq!(
        refused(d.command(s, &mut NoMeter).0),
        Some(Refusal::NotConfigured)
    );
    assert_eq!(
        refused(
            d.command(
                Command::Configure(setup(Mode::Force { setpoint: 0.45 })),
                &mut NoMeter
            )
            .0
        ),
        None
    );
    assert_eq!(
        refused(d.command(Command::Release, &mut NoMeter).0),
        Some(Refusal::WrongMode)
    );
    // A sample gives a drive; 2.5 V is 0 N against a 0.45 N setpoint: closing.
    match d.command(s, &mut NoMeter).0 {
        Reply::Drive(o) => {
            assert!(o.close && o.duty > 0.0 && o.fault.is_none());
        }
        other => panic!("{other:?}"),
    }
    // A NaN gauge reading latches a fault: motor off, and grasping is refused by fault code.
    let bad = Command::Sample(Sample {
        strain_gauge: f32::NAN,
        pvdf: Some(0.0),
        now_us: 1000,
    });
    match d.command(bad, &mut NoMeter).0 {
        Reply::Drive(o) => assert_eq!((o.duty, o.fault), (0.0, Some(4))),
        other => panic!("{other:?}"),
    }
    // Bad gains name the parameter.
    let r = d
        .command(
            Command::SetGains {
                law: LawCode::Fig1,
                gain: -1.0,
                rate_gain: 0.0,
            },
            &mut NoMeter,
        )
        .0;
    assert_eq!(refused(r), Some(Refusal::Invalid(1)));
    let msg = match r {
        Reply::Error(e) => e.to_string(),
        _ => String::new(),
    };
    assert!(msg.contains("`gain`"), "{msg}");
    // Grasp mode refuses force-mode setpoints and grasps while faulted.
    let mut g = Device::new();
    g.command(Command::Configure(setup(Mode::Grasp)), &mut NoMeter);
    assert_eq!(
        refused(
            g.command(Command::SetSetpoint { force: 1.0 }, &mut NoMeter)
                .0
        ),
        Some(Refusal::WrongMode)
    );
    g.command(bad, &mut NoMeter);
    assert_eq!(
        refused(
            g.command(
                Command::Grasp {
                    force: 2.0,
                    approach_duty: 0.3
                },
                &mut NoMeter
            )
            .0
        ),
        Some(Refusal::Faulted(4))
    );
    assert!(matches!(
        g.command(Command::ResetFault, &mut NoMeter).0,
        Reply::Ack(_)
    ));
    assert!(matches!(
        g.command(
            Command::Grasp {
                force: 2.0,
                approach_duty: 0.3
            },
            &mut NoMeter
        )
        .0,
        Reply::Ack(_)
    ));
}

#[test]
fn telemetry_comes_at_its_rate() {
    let mut d = Device::new();
    d.command(
        Command::Configure(setup(Mode::Force { setpoint: 1.0 })),
        &mut NoMeter,
    );
    d.command(Command::TelemetryRate { every: 4 }, &mut NoMeter);
    let n = (0..40u64)
        .filter(|k| {
            let s = Sample {
                strain_gauge: 2.5,
                pvdf: Some(0.0),
                now_us: k * 1000,
            };
            d.command(Command::Sample(s), &mut NoMeter).1.is_some()
        })
        .count();
    assert_eq!(n, 10);
}
