//! Processor in the loop: the firmware image on QEMU's Cortex-M4F (`mps2-an386`), in lock step
//! with the simulated apparatus.
//!
//! Read this first. [`Qemu::boot`] starts `qemu-system-arm` with the image
//! (`crates/firmware-m4`, built by `bash .ci/cross.sh`), its UART0 connected to a TCP socket on
//! 127.0.0.1 that this process listens on; [`Qemu::link`] speaks the device link
//! (`piezogrip-link`) on it with a timeout on every answer, so a crashed or hung QEMU is an
//! [`Error`], never a wait forever, and dropping the [`Qemu`] kills it. [`run_pil`] runs a scenario
//! — `force-step`, `impact` or `grasp` — on the host's plant (`piezogrip-sim`'s engine) with the
//! controller on the emulated processor: each sample the plant's readings go down as a
//! `Sample` frame, the firmware's duty and direction come back and drive the plant until the next
//! sample, exactly where the software-in-the-loop adapter (`piezogrip_sim::Firmware`, the grasp
//! block of `piezogrip_sim::sil`) calls the firmware in-process. [`run_sil`] is that host run, for
//! comparison bit for bit ([`first_difference`]).
//!
//! [`QemuFirmware`] is the image as the virtual gripper's device (`piezogrip_virtual::Firmware`,
//! `piezogrip virtual --pil`): every client command and every plant sample through the UART.
//!
//! With `icount` the emulated core advances its clock by 1 ns per instruction; the image's SysTick
//! (25 MHz) brackets each `update`, so [`Budget::instructions_per_update`] is 40 × the ticks per
//! update. [`budget`] holds the size and disassembly checks on the ELF.
#![forbid(unsafe_code)]

pub mod budget;
mod error;
mod qemu;
mod run;
mod serve;

pub use error::{Error, Result};
pub use qemu::{Link, Qemu, QemuOptions, default_image};
pub use run::{
    Budget, INSTRUCTIONS_PER_TICK, PilOptions, PilRun, PilScenario, PilSlipRun, SlipCost,
    first_difference, run_pil, run_pil_slip, run_sil,
};
pub use serve::QemuFirmware;
