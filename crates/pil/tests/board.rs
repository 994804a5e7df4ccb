//! The STM32F407 board image's static budgets (`crates/firmware-stm32f4`), which CI builds but
//! cannot run: flash ≤ 64 KiB, and the same update-path check as the QEMU image's — no
//! soft-float, integer-helper or libm routine and no indirect branch reachable from the update
//! entry points — with the cycle bound from the Cortex-M4 timings (`budget::cycle_bound`) at the
//! board's 168 MHz.
//!
//! Like `tests/pil.rs`, these need the Arm binutils and the image built by `bash .ci/cross.sh`:
//! with PIEZOGRIP_PIL_TESTS=1 (CI) they run and fail if either is missing, elsewhere they are
//! ignored.

use std::path::PathBuf;

use piezogrip_pil::budget::{is_library_routine, sizes, update_path};

/// The board image as `.ci/cross.sh` builds it (in firmware-m4's target directory, which the
/// board crate shares).
fn board_image() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../firmware-m4/target/thumbv7em-none-eabihf/release/piezogrip-firmware-stm32f4")
}

/// The board's core clock, Hz (`SYSCLK_HZ` in the image).
const SYSCLK_HZ: f64 = 168.0e6;

#[test]
#[cfg_attr(
    not(pil_tests),
    ignore = "needs the Arm binutils and the board image: run bash .ci/cross.sh"
)]
fn board_image_flash_within_64kib() {
    let s = sizes(&board_image()).unwrap();
    eprintln!(
        "STM32F407 image: flash {} B, static RAM {} B ({s:?})",
        s.flash(),
        s.ram()
    );
    // A real image has a vector table and the firmware: far above a few KiB.
    assert!(s.text > 4096, "{s:?}");
    assert!(s.flash() <= 64 * 1024, "flash {} B above 64 KiB", s.flash());
    // The board's RAM is 128 KiB (memory.x); the statics must leave room for the stack.
    assert!(s.ram() <= 64 * 1024, "static RAM {} B", s.ram());
}

#[test]
#[cfg_attr(
    not(pil_tests),
    ignore = "needs the Arm binutils and the board image: run bash .ci/cross.sh"
)]
fn board_update_path_calls_no_soft_float_or_libm_routine() {
    let path = update_path(&board_image()).unwrap();
    for (name, f) in &path {
        eprintln!(
            "{name}: {} instructions, {} backward branches, calls {:?}",
            f.instructions, f.backward, f.calls
        );
        assert!(!is_library_routine(name), "the update path reaches {name}");
        assert_eq!(f.indirect, 0, "{name} has an indirect branch");
    }
    let force = &path["piezogrip_link::device::force_update"];
    // The burst's entries (`detect_burst`, `grasp_update_with_slip`) are linked but refused on
    // the board (its film comes from its own ADC, not a host's burst): checked above for
    // library calls, left out of the grasp update's cycle bound.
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
        let us = c as f64 / SYSCLK_HZ * 1e6;
        eprintln!("board {what} update: ≤ {c} cycles by the TRM timings, {us:.2} µs at 168 MHz");
        // The board's shortest sample period is 100 µs (MIN_PERIOD_US): the update, two
        // conversions (≈ 12 µs) and the telemetry must fit in it.
        assert!(us < 20.0, "{what}: {us} µs");
    }
}
