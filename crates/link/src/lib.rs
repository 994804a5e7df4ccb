//! The device link: what the gripper firmware and a host say to each other over a UART.
//!
//! Read this first. Every message is one **frame**: `[VERSION][postcard message][CRC-32 LE]`,
//! COBS-encoded (so the frame contains no zero byte) and terminated by a `0x00` delimiter. The
//! encoding is `postcard` (serde, varints, no allocation), the framing the `cobs` crate's and the
//! check the `crc` crate's CRC-32/ISO-HDLC over the version byte and the message: it detects every
//! error burst of up to 32 bits and any 1–3 flipped bits in a frame of this size, and lets a
//! random corruption through with probability 2⁻³². A decoded frame is checked in that order —
//! framing, CRC, version, message — and each failure is a [`LinkError`] the device answers with
//! [`Reply::Error`], never a crash of its loop.
//!
//! The host sends [`Command`]s; the device answers each with one [`Reply`] (and, at the telemetry
//! rate, a [`Reply::Telemetry`] after a sample). In processor-in-the-loop mode the host sends a
//! [`Command::Sample`] every sample period — the sensor readings — and the device answers with
//! [`Reply::Drive`], the duty and direction for the plant; with the slip detector, a
//! [`Command::Burst`] instead — the control sample and the film's samples since the last one at
//! the detector's rate — answered by [`Reply::SlipDrive`]. [`Device`] is the device side: it owns
//! the firmware's [`ForceController`](piezogrip_firmware::ForceController) or
//! [`Grasp`](piezogrip_firmware::Grasp) and dispatches commands onto it; the Cortex-M4F image
//! feeds it bytes from its UART, a host-side virtual gripper can do the same.
//!
//! `no_std`, allocation-free; decoding never panics on any input (a property test on arbitrary
//! bytes checks it).
#![no_std]
#![forbid(unsafe_code)]

#[cfg(test)]
extern crate std;

pub mod device;
pub mod frame;
pub mod message;

pub use device::{Device, Meter, NoMeter};
pub use frame::{Decoder, MAX_ENCODED, MAX_FRAME, encode};
pub use message::{
    Burst, Command, CommandKind, ControllerSetup, DeadZoneSetup, DeviceStatus, DriveOut,
    GraspPhase, LawCode, LinkError, MAX_BURST, Mode, RateSourceCode, Refusal, Reply, Sample,
    SequencerSetup, Setup, SlipBudget, SlipDriveOut, SlipSetup, Telemetry,
};

/// The protocol version carried in every frame's first byte. A frame with another version is
/// answered with [`LinkError::UnknownVersion`]. Appending a variant (a command, reply, refusal
/// or command kind) keeps every earlier frame decoding the same, so it leaves the version as it
/// is (the watchdog, status and stop commands, and the slip detector's burst, configuration,
/// lift, place and budget messages, the sequencer's and the rest of the controller's configurations
/// were appended); changing or reordering one bumps it.
pub const VERSION: u8 = 1;
