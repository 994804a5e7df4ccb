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
    PilOptions, PilScenario, QemuOptions, default_image, first_difference, run_pil, run_sil,
};
use piezogrip_plant::Apparatus;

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
    // Cycle estimate (method in `budget::cycle_bound`): the force path is one function; the
    // grasp path is `grasp_update` plus the controller's `step`. One pass through every
    // instruction of the path bounds one update's cycles while no loop iterates (the measured
    // dynamic count, ≈ 260, is below the static count, so none runs long).
    let force = &path["piezogrip_link::device::force_update"];
    let grasp: u64 = path
        .iter()
        .filter(|(k, _)| k.as_str() != "piezogrip_link::device::force_update")
        .map(|(_, f)| f.cycles)
        .sum();
    for (what, c) in [("force", force.cycles), ("grasp", grasp)] {
        let us = c as f64 / 168.0;
        eprintln!("{what} update: ≤ {c} cycles by the TRM timings, {us:.2} µs at 168 MHz");
        // 200 µs is the 5 kHz sample period: the update must fit far inside it.
        assert!(us < 20.0, "{what}: {us} µs");
    }
});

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
}
