//! The firmware image under QEMU as the virtual gripper's device (`piezogrip virtual --pil`).
//!
//! [`QemuFirmware`] is a [`piezogrip_virtual::Firmware`]: every command a client sends and every
//! sample of the simulated apparatus goes down the emulated UART as a frame, and the image's
//! `Device::handle` answers it (the drive for the plant, telemetry, acknowledgements). The
//! server reads the device's status several times a sample; on the image a status read is a
//! `Status` command, which the device counts as a heartbeat for its watchdog. So that the
//! server's reads do not feed the watchdog every sample, the status is kept here and asked for
//! only after a command (itself a heartbeat at the same sample time, so nothing changes) and
//! after a sample whose drive shows a change (phase, `reached_goal`, `stalled`, fault); between
//! those it is updated from the drive (time, force), which carries the same values. Two
//! consequences, both small and stated: an armed device watchdog gets one extra heartbeat at
//! each such change, and a watchdog expiry while a fault is already latched (no change in the
//! drive) shows as `link_lost` at the next command or change rather than at once.
//!
//! A link loss the server declares ([`piezogrip_virtual::Firmware::lose_link`], a client gone
//! mid-goal) has no frame of its own in the protocol: it is a `Stop` (the motor stops at once,
//! latching `External`, as `Device::lose_link` does) and a 1 µs watchdog, so that the image's
//! own watchdog sets `link_lost` at the next sample; the client's watchdog setting is then put
//! back.

use crate::error::{Error, Result};
use crate::qemu::{Qemu, QemuOptions};
use piezogrip_link::{Command, DeviceStatus, GraspPhase, Reply, Sample};
use piezogrip_virtual::{Error as ServerError, Firmware};
use std::path::PathBuf;

/// The Cortex-M4F image on QEMU `mps2-an386`, serving as the virtual gripper's device. Dropping
/// it kills the emulator.
#[derive(Debug)]
pub struct QemuFirmware {
    qemu: Qemu,
    image: PathBuf,
    status: DeviceStatus,
    /// The drive's (phase, reached_goal, stalled, fault) of the last sample.
    last_drive: Option<(Option<GraspPhase>, bool, bool, Option<u8>)>,
    /// The device's telemetry rate (samples per frame; 0 off), as last acknowledged.
    telemetry_every: u16,
    /// Samples since the last configuration, as the device counts them (wrapping).
    samples: u32,
    /// The watchdog timeout a client set, µs (0: disarmed); put back after a link loss.
    watchdog_us: u32,
    /// A link loss waiting for the next sample to latch `link_lost`.
    losing: bool,
}

fn gone(e: Error) -> ServerError {
    ServerError::Firmware(e.to_string())
}

impl QemuFirmware {
    /// Boots the image ([`Qemu::boot`]: a missing image or emulator is an error naming what to
    /// build or install) and reads its status.
    pub fn boot(opts: &QemuOptions) -> Result<Self> {
        let mut qemu = Qemu::boot(opts)?;
        let status = match qemu.request(&Command::Status)? {
            Reply::Status(s) => s,
            other => {
                return Err(Error::Unexpected {
                    got: format!("{other:?}"),
                    to: "Status after boot".into(),
                });
            }
        };
        Ok(Self {
            qemu,
            image: opts.image.clone(),
            status,
            last_drive: None,
            telemetry_every: 0,
            samples: 0,
            watchdog_us: 0,
            losing: false,
        })
    }

    /// The emulator's process id.
    pub fn pid(&self) -> u32 {
        self.qemu.pid()
    }

    fn poll(&mut self) -> Result<()> {
        match self.qemu.request(&Command::Status)? {
            Reply::Status(s) => {
                self.status = s;
                self.status.link_lost |= self.losing;
                Ok(())
            }
            other => Err(Error::Unexpected {
                got: format!("{other:?}"),
                to: "Status".into(),
            }),
        }
    }

    fn ack(&mut self, cmd: Command) -> Result<()> {
        match self.qemu.exchange(&cmd, false)?.0 {
            Reply::Ack(_) => Ok(()),
            other => Err(Error::Unexpected {
                got: format!("{other:?}"),
                to: format!("{:?}", cmd.kind()),
            }),
        }
    }

    fn command_inner(&mut self, cmd: Command) -> Result<Reply> {
        let sent = match cmd {
            // A pending link loss keeps its 1 µs watchdog; the client's setting is kept for later.
            Command::Watchdog { timeout_us } if self.losing => {
                self.watchdog_us = timeout_us;
                Command::Watchdog { timeout_us: 1 }
            }
            c => c,
        };
        let (reply, _) = self.qemu.exchange(&sent, false)?;
        if matches!(reply, Reply::Ack(_)) {
            match cmd {
                Command::TelemetryRate { every } => self.telemetry_every = every,
                Command::Configure(_) => self.samples = 0,
                Command::Watchdog { timeout_us } => self.watchdog_us = timeout_us,
                _ => {}
            }
            // A reset (or a new configuration) before the loss latched: the loss is over (a
            // reset clears `link_lost`; a new core has nothing to stop).
            if self.losing && matches!(cmd, Command::ResetFault | Command::Configure(_)) {
                self.losing = false;
                self.ack(Command::Watchdog {
                    timeout_us: self.watchdog_us,
                })?;
            }
        }
        match reply {
            Reply::Status(s) => {
                self.status = s;
                self.status.link_lost |= self.losing;
            }
            _ => self.poll()?,
        }
        Ok(reply)
    }

    fn sample_inner(&mut self, s: Sample) -> Result<(Reply, Option<Reply>)> {
        let next = self.samples.wrapping_add(1);
        let due = self.telemetry_every > 0 && next.is_multiple_of(u32::from(self.telemetry_every));
        let (reply, telemetry) = self.qemu.exchange(&Command::Sample(s), due)?;
        self.status.now_us = s.now_us;
        if let Reply::Drive(d) = &reply {
            self.samples = next;
            let key = (d.phase, d.reached_goal, d.stalled, d.fault);
            let changed = self.last_drive != Some(key);
            self.last_drive = Some(key);
            if self.losing {
                // This sample's watchdog latched `link_lost`: the client's setting back.
                self.losing = false;
                self.ack(Command::Watchdog {
                    timeout_us: self.watchdog_us,
                })?;
                self.poll()?;
            } else if changed {
                self.poll()?;
            } else {
                self.status.force = d.force;
            }
        }
        Ok((reply, telemetry))
    }
}

impl Firmware for QemuFirmware {
    fn command(
        &mut self,
        cmd: Command,
    ) -> std::result::Result<(Reply, Option<Reply>), ServerError> {
        if let Command::Sample(s) = cmd {
            return self.sample(s);
        }
        self.command_inner(cmd).map(|r| (r, None)).map_err(gone)
    }

    fn sample(&mut self, s: Sample) -> std::result::Result<(Reply, Option<Reply>), ServerError> {
        self.sample_inner(s).map_err(gone)
    }

    fn status(&self) -> DeviceStatus {
        self.status
    }

    fn lose_link(&mut self) -> std::result::Result<(), ServerError> {
        (|| {
            // Unconfigured: `Stop` is refused and, as `Device::lose_link`, nothing happens.
            if matches!(self.qemu.exchange(&Command::Stop, false)?.0, Reply::Ack(_)) {
                self.losing = true;
                self.ack(Command::Watchdog { timeout_us: 1 })?;
            }
            self.poll()
        })()
        .map_err(gone)
    }

    fn describe(&self) -> String {
        format!(
            "the firmware image {} on QEMU mps2-an386 (Cortex-M4F, pid {})",
            self.image.display(),
            self.qemu.pid()
        )
    }
}
