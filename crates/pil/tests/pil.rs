//! Processor in the loop against software in the loop, and the image's budgets.
//!
//! These tests need QEMU, the Arm binutils and the image built by `bash .ci/cross.sh`. CI sets
//! PIEZOGRIP_PIL_TESTS=1 after running that script, so there they run and fail if anything is
//! missing; elsewhere they are reported as ignored, never as passed.
//!
//! The reference is independent of the emulated processor: the same firmware source compiled for
//! x86-64 and called in-process by the simulator (`run_sil`). IEEE-754 single precision is exact
//! and Rust does not contract `a*b + c` into a fused multiply-add on either target, so the traces
//! must agree in every bit — except through `expf`, the one transcendental function the firmware
//! calls (at construction: filter and bumpless coefficients). The image uses the `libm` crate's
//! (num-traits without `std`), the host build the system's (the workspace enables num-traits'
//! `std`); `expf_agrees_on_the_firmware_coefficients` isolates that difference and shows it is
//! none at the arguments used.

use piezogrip_pil::budget::{is_library_routine, sizes, update_path};
use piezogrip_pil::{
    PilOptions, PilScenario, QemuOptions, default_image, first_difference, run_pil, run_pil_slip,
    run_sil,
};
use piezogrip_plant::Apparatus;
use piezogrip_sim::slip::{SlipOptions, run_slip};

fn check_identity(scenario: PilScenario, rate: f64, t_end: Option<f64>) {
    let app = Apparatus::rhino_xr1();
    let o = PilOptions {
        scenario,
        sample_rate: rate,
        t_end,
        ..PilOptions::default()
    };
    let pil = run_pil(&app, &o, &QemuOptions::default()).unwrap();
    let (sil, sil_transitions) = run_sil(&app, &o).unwrap();
    assert!(pil.run.trace.len() > 100);
    assert_eq!(
        first_difference(&pil.run.trace, &sil.trace),
        None,
        "{scenario:?} at {rate} Hz: PIL and SIL traces differ"
    );
    assert_eq!(pil.transitions, sil_transitions);
    assert_eq!(
        pil.run.summary.peak_force.to_bits(),
        sil.summary.peak_force.to_bits()
    );
    // Every sample went to the processor: t_end × rate of them (plus the one at t = 0).
    let expected = (pil.run.trace.time.last().unwrap() * rate).round() as u64;
    assert!(
        pil.samples.abs_diff(expected) <= 2,
        "{} samples for {expected}",
        pil.samples
    );
}

macro_rules! pil_test {
    ($name:ident, $body:expr) => {
        #[test]
        #[cfg_attr(
            not(pil_tests),
            ignore = "needs qemu-system-arm and the image: run bash .ci/cross.sh"
        )]
        fn $name() {
            $body
        }
    };
}

pil_test!(
    force_step_is_bit_identical_at_1khz,
    check_identity(PilScenario::ForceStep, 1000.0, Some(1.0))
);
pil_test!(
    force_step_is_bit_identical_at_5khz,
    check_identity(PilScenario::ForceStep, 5000.0, Some(0.5))
);
pil_test!(
    impact_is_bit_identical_at_1khz,
    check_identity(PilScenario::Impact, 1000.0, Some(1.0))
);
pil_test!(
    impact_is_bit_identical_at_5khz,
    check_identity(PilScenario::Impact, 5000.0, Some(1.0))
);
pil_test!(
    grasp_is_bit_identical_at_1khz,
    check_identity(PilScenario::Grasp, 1000.0, None)
);
pil_test!(
    grasp_is_bit_identical_at_5khz,
    check_identity(PilScenario::Grasp, 5000.0, Some(1.5))
);

/// The budget of §"How good it must be": ≤ 320 instructions per update with the film, measured
/// under QEMU `-icount shift=0` by SysTick (40 instructions a tick), the SysTick reads included.
fn instructions(scenario: PilScenario) -> f64 {
    let o = PilOptions {
        scenario,
        t_end: Some(0.5),
        ..PilOptions::default()
    };
    let q = QemuOptions {
        icount: true,
        ..QemuOptions::default()
    };
    let run = run_pil(&Apparatus::rhino_xr1(), &o, &q).unwrap();
    assert!(run.budget.updates >= 490, "{:?}", run.budget);
    let n = run.budget.instructions_per_update().unwrap();
    eprintln!(
        "{scenario:?}: {n:.1} instructions per update ({:?})",
        run.budget
    );
    n
}

pil_test!(force_update_within_320_instructions, {
    let n = instructions(PilScenario::ForceStep);
    // Below ~100 the meter would be measuring nothing: the update has ~440 static instructions.
    assert!((100.0..=320.0).contains(&n), "{n} instructions per update");
});

pil_test!(impact_update_within_320_instructions, {
    let n = instructions(PilScenario::Impact);
    assert!((100.0..=320.0).contains(&n), "{n} instructions per update");
});

pil_test!(grasp_update_within_320_instructions, {
    let n = instructions(PilScenario::Grasp);
    assert!((100.0..=320.0).contains(&n), "{n} instructions per update");
});

pil_test!(controller_state_fits_1kib_and_image_sizes_are_reported, {
    let run = run_pil(
        &Apparatus::rhino_xr1(),
        &PilOptions {
            t_end: Some(0.01),
            ..PilOptions::default()
        },
        &QemuOptions::default(),
    )
    .unwrap();
    eprintln!("controller state on the target: {} bytes", run.state_bytes);
    assert!(run.state_bytes > 0 && run.state_bytes <= 1024);
    let s = sizes(&default_image()).unwrap();
    eprintln!(
        "QEMU image: flash {} B, static RAM {} B ({s:?})",
        s.flash(),
        s.ram()
    );
    assert!(s.text > 0);
});

pil_test!(update_path_calls_no_soft_float_or_libm_routine, {
    let path = update_path(&default_image()).unwrap();
    for (name, f) in &path {
        eprintln!(
            "{name}: {} instructions, {} backward branches, calls {:?}",
            f.instructions, f.backward, f.calls
        );
        assert!(!is_library_routine(name), "the update path reaches {name}");
        assert_eq!(f.indirect, 0, "{name} has an indirect branch");
    }
    assert!(path.contains_key("piezogrip_link::device::force_update"));
    // The slip detector's path (issue 15) and the burst's update are on it too.
    assert!(path.contains_key("piezogrip_link::device::detect_burst"));
    assert!(path.contains_key("piezogrip_link::device::grasp_update_with_slip"));
    // Cycle estimate (method in `budget::cycle_bound`): the force path is one function; the
    // grasp path is `grasp_update` plus the controller's `step`. One pass through every
    // instruction of the path bounds one update's cycles while no loop iterates (the measured
    // dynamic count, ≈ 260, is below the static count, so none runs long).
    let force = &path["piezogrip_link::device::force_update"];
    let grasp: u64 = path
        .iter()
        .filter(|(k, _)| {
            !matches!(
                k.as_str(),
                "piezogrip_link::device::force_update"
                    | "piezogrip_link::device::detect_burst"
                    | "piezogrip_link::device::grasp_update_with_slip"
            )
        })
        .map(|(_, f)| f.cycles)
        .sum();
    for (what, c) in [("force", force.cycles), ("grasp", grasp)] {
        let us = c as f64 / 168.0;
        eprintln!("{what} update: ≤ {c} cycles by the TRM timings, {us:.2} µs at 168 MHz");
        // 200 µs is the 5 kHz sample period: the update must fit far inside it.
        assert!(us < 20.0, "{what}: {us} µs");
    }
});

/// The lift of issue 15 on the image: 300 g at μ_s 0.88 gripped at 1.2 N (below the 1.67 N the
/// weight needs at that friction: it slips as the weight transfers), the shear model producing
/// the film at the plant's step, the detector at 10 kHz (band 1–4 kHz), the controller at
/// 1 kHz.
fn slip_lift(detection: bool) -> SlipOptions {
    SlipOptions::lift(0.3, 0.88, 1.2, detection, 7)
}

pil_test!(
    lift_with_the_slip_detector_on_the_image_is_identical_and_keeps_the_object,
    {
        let app = Apparatus::rhino_xr1();
        let o = slip_lift(true);
        let pil = run_pil_slip(&app, &o, &QemuOptions::default()).unwrap();
        let sil = run_slip(&app, &o, false).unwrap();
        // The same firmware source on both sides, f32 on both, the detector's coefficients from
        // the same expf bits (`expf_agrees_on_the_firmware_coefficients`): every field must agree,
        // the f64 times and forces of the ground truth included.
        assert_eq!(
            format!("{:?}", pil.run.summary),
            format!("{:?}", sil.summary),
            "the image and the host disagree"
        );
        assert_eq!(pil.run.summary, sil.summary);
        let s = &pil.run.summary;
        eprintln!(
            "lift on the image: {s:?} ({} bursts, {:?} wall)",
            pil.samples, pil.wall
        );
        // The slip is detected (a true detection, no false alarm) and the reflex keeps the object
        // ...
        let det = s.detector.unwrap();
        assert!(
            det.detected_at.is_some() && det.false_alarms == 0,
            "{det:?}"
        );
        assert!(s.incipient_onset.is_some(), "the scenario must slip");
        assert!(s.slip_count >= 1 && s.extra_force > 0.0, "{s:?}");
        assert!(!s.dropped, "the object was dropped");
        // ... which without the detector is dropped (so the reflex is what kept it).
        let off = run_slip(&app, &slip_lift(false), false).unwrap().summary;
        assert!(
            off.dropped,
            "without detection the lift must drop the object: {off:?}"
        );
        // One burst per control sample: t_end × 1 kHz of them.
        assert_eq!(pil.samples, (o.t_end * 1000.0).round() as u64);
    }
);

/// The detector's budget on the image, counted under QEMU `-icount shift=0` as the update's is
/// (SysTick, 40 instructions a tick; the bracket's SysTick reads included, one bracket per
/// burst of 10 samples).
///
/// The band (1–4 kHz: above the force loop and the PWM's first harmonics, below the film's
/// 6.8 kHz mode) needs the 10 kHz rate (Nyquist 5 kHz above the band's top). At 10 kHz a
/// 168 MHz Cortex-M4F has 16 800 cycles per detector sample; as the update must fit in a tenth
/// of the 5 kHz period, the detector's cycle bound by `budget::cycle_bound` (the TRM timings,
/// one pass through every instruction of its path: a bound on one sample while no loop in it
/// runs beyond the burst's) may take [`DETECTOR_SHARE`] of them. Measured, the detector may
/// take [`DETECTOR_INSTRUCTIONS`] instructions per sample (≈ 106 measured; the headroom issue
/// 12 gave the update, 320 over the study's ≈ 256). A control period (the sequencer's update +
/// its 10 detector samples) is held to 320 + 10 × [`DETECTOR_INSTRUCTIONS`].
const DETECTOR_INSTRUCTIONS: f64 = 128.0;
/// Share of the core at 10 kHz the detector's cycle bound may take.
const DETECTOR_SHARE: f64 = 0.1;

pil_test!(
    slip_detector_within_its_budget_per_sample_and_per_control_period,
    {
        let app = Apparatus::rhino_xr1();
        let o = SlipOptions {
            t_end: 0.8,
            ..slip_lift(true)
        };
        let q = QemuOptions {
            icount: true,
            ..QemuOptions::default()
        };
        let run = run_pil_slip(&app, &o, &q).unwrap();
        // The run reached the slip and the reflex (so the onset path ran too).
        assert!(run.run.summary.slip_count >= 1, "{:?}", run.run.summary);
        let m = run.slip.measured;
        assert_eq!(m.samples, 10 * m.bursts, "{m:?}");
        assert!(m.bursts >= 790, "{m:?}");
        let per_sample = run.slip.instructions_per_detector_sample().unwrap();
        let per_period = run.slip.instructions_per_period().unwrap();
        let worst = run.slip.max_instructions_per_period().unwrap();
        let update = run.budget.instructions_per_update().unwrap();
        eprintln!(
            "slip detector: {per_sample:.1} instructions per detector sample, {per_period:.1} per \
         control period (update + 10 detector samples; worst {worst:.0}), update alone \
         {update:.1} ({m:?}, {:?})",
            run.budget
        );
        // Below ~20 the meter would be measuring nothing: the detector's update is ~80 static
        // instructions of floating point.
        assert!(
            (20.0..=DETECTOR_INSTRUCTIONS).contains(&per_sample),
            "{per_sample}"
        );
        // The update alone is held to issue 12's 320 too. In a lift the sequencer regulates
        // (ForceControl, Lift: the law with the integral) on almost every sample, so this mean
        // has none of the grasp scenario's cheaper Approach and Hold samples: ≈ 281 measured
        // (≈ 332 before the saturation, the channel tests and the sequencer's Lift arm were made
        // straight-line).
        assert!(
            (100.0..=320.0).contains(&update),
            "{update} instructions per update"
        );
        assert!(
            per_period <= 320.0 + 10.0 * DETECTOR_INSTRUCTIONS,
            "{per_period} per control period"
        );
        // The cycle estimate of the detector's path (its out-of-line entry, `detect_burst`: the
        // detector inlined) per sample, against its share of the core at 10 kHz.
        let path = update_path(&default_image()).unwrap();
        let det = &path["piezogrip_link::device::detect_burst"];
        let cycles_at_10khz = 168e6 / 10e3;
        eprintln!(
            "detect_burst: {} instructions, ≤ {} cycles per pass, {:.2} % of 168 MHz at 10 kHz",
            det.instructions,
            det.cycles,
            100.0 * det.cycles as f64 / cycles_at_10khz
        );
        assert!(
            (det.cycles as f64) <= DETECTOR_SHARE * cycles_at_10khz,
            "{} cycles",
            det.cycles
        );
    }
);

#[test]
fn a_missing_image_or_qemu_is_named_with_what_to_install() {
    let e = run_pil(
        &Apparatus::rhino_xr1(),
        &PilOptions::default(),
        &QemuOptions {
            image: "/nonexistent/image.elf".into(),
            ..QemuOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("bash .ci/cross.sh") && e.contains("/nonexistent/image.elf"),
        "{e}"
    );
    let me = std::env::current_exe().unwrap();
    let e = run_pil(
        &Apparatus::rhino_xr1(),
        &PilOptions::default(),
        &QemuOptions {
            image: me,
            qemu: "/nonexistent/qemu-system-arm".into(),
            ..QemuOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("apt-get install qemu-system-arm"), "{e}");
}

#[test]
fn a_rate_off_the_plant_grid_is_refused_before_booting() {
    let e = run_sil(
        &Apparatus::rhino_xr1(),
        &PilOptions {
            sample_rate: 3000.0,
            ..PilOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("sample_rate") && e.contains("3000"), "{e}");
}

/// A stand-in emulator, so that the failure paths run on any machine: `body` is a shell script
/// that gets QEMU's arguments.
fn fake_qemu(dir: &tempfile::TempDir, body: &str) -> std::path::PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let p = dir.path().join("qemu");
    std::fs::write(&p, format!("#!/bin/bash\n{body}\n")).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    p
}

fn boot_with(qemu: std::path::PathBuf) -> (String, std::time::Duration) {
    let start = std::time::Instant::now();
    let e = run_pil(
        &Apparatus::rhino_xr1(),
        &PilOptions::default(),
        &QemuOptions {
            // Any existing file passes the image check; the fake never reads it.
            image: std::env::current_exe().unwrap(),
            qemu,
            timeout: std::time::Duration::from_millis(500),
            ..QemuOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    (e, start.elapsed())
}

#[test]
fn a_crashed_or_hung_emulator_is_reported_within_the_timeout() {
    let dir = tempfile::tempdir().unwrap();
    let (e, t) = boot_with(fake_qemu(&dir, "echo 'bad machine' >&2; exit 3"));
    assert!(
        e.contains("QEMU exited") && e.contains("bad machine"),
        "{e}"
    );
    assert!(t.as_secs_f64() < 5.0, "{t:?}");
    // Never connects its UART.
    let (e, t) = boot_with(fake_qemu(&dir, "exec sleep 30"));
    assert!(e.contains("within 500 ms") && e.contains("connect"), "{e}");
    assert!(t.as_secs_f64() < 5.0, "{t:?}");
    // Connects, then says nothing: hung after boot.
    let (e, t) = boot_with(fake_qemu(
        &dir,
        "port=$(echo \"$@\" | sed -n 's/.*port=\\([0-9]*\\).*/\\1/p'); exec 3<>/dev/tcp/127.0.0.1/$port; exec sleep 30",
    ));
    assert!(e.contains("within 500 ms") && e.contains("at boot"), "{e}");
    assert!(t.as_secs_f64() < 5.0, "{t:?}");
}

/// The firmware's `expf` arguments at 1 and 5 kHz: the derivative low-pass (100 Hz) and the PVDF
/// drift high-pass (0.1 Hz), −2π·f·T in f32, and the bumpless decay −T/0.05 s. On both the
/// host's `f32::exp` and the image's `libm::expf` must give the same bits, or the PIL and SIL
/// traces could differ for this reason alone.
#[test]
fn expf_agrees_on_the_firmware_coefficients() {
    for t in [1e-3f32, 2e-4] {
        for x in [
            -(100.0f32 * core::f32::consts::TAU) * t,
            -(0.1f32 * core::f32::consts::TAU) * t,
            -t / 0.05,
        ] {
            assert_eq!(x.exp().to_bits(), libm::expf(x).to_bits(), "expf({x})");
        }
    }
    // The slip detector's (`SlipDetector::try_new`, default configuration at 10 kHz): the
    // band's two first-order sections, −2π·f·T, the energy and baseline smoothing, −T/τ; and
    // the quiet period's sample count, ⌈0.03 s / T⌉.
    let t = 1e-4f32;
    let tau = core::f32::consts::TAU;
    for x in [-tau * 1000.0 * t, -tau * 4000.0 * t, -t / 2e-3, -t / 0.2] {
        assert_eq!(x.exp().to_bits(), libm::expf(x).to_bits(), "expf({x})");
    }
    let q = 0.03f32 / t;
    assert_eq!(q.ceil().to_bits(), libm::ceilf(q).to_bits());
}
