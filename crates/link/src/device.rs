//! The device side of the link: commands onto the firmware, a sample in and the drive out.
//!
//! [`Device`] owns the firmware's [`ForceController`] (force mode) or [`Grasp`] (grasp mode) and
//! is fed decoded frames ([`Device::handle`]); it never panics and every frame gets an answer.
//! [`Device::sample`] is the control loop's one entry: the Cortex-M4F image calls it for each
//! [`Command::Sample`] in processor-in-the-loop mode, a board with ADCs from its sample-timer
//! interrupt. A [`Meter`] brackets the firmware's `update` alone, so that its cost can be read
//! back ([`Command::Budget`]).
//!
//! **Link-loss watchdog.** Armed by [`Command::Watchdog`] (off by default): every command is a
//! heartbeat, stamped with the time of the last sample (the device's only clock); a sample more
//! than the timeout after the last heartbeat stops the motor before the firmware's update
//! (latching [`Fault::External`], so the output is off from that sample on) and sets
//! `link_lost` in the [`DeviceStatus`] until [`Command::ResetFault`]. A host that dies mid-grasp
//! thus leaves the jaws stopped within one timeout plus one sample period.

use crate::message::{
    Command, CommandKind, DeviceStatus, DriveOut, LinkError, Mode, Refusal, Reply, Sample, Setup,
    Telemetry,
};
use piezogrip_firmware::units::{Newtons, Volts};
use piezogrip_firmware::{
    Fault, ForceController, Grasp, GraspConfig, GraspState, Output, SensorReadings,
};

/// A stopwatch bracketing each `update` (the image's SysTick; on a host, nothing).
pub trait Meter {
    /// Starts a measurement.
    fn start(&mut self);
    /// Ticks (the meter's unit) since [`Meter::start`].
    fn stop(&mut self) -> u32;
}

/// A meter that measures nothing (always 0).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoMeter;

impl Meter for NoMeter {
    fn start(&mut self) {}
    fn stop(&mut self) -> u32 {
        0
    }
}

// No alloc to box a variant with, and one `Core` per device: the size difference (the grasp
// sequencer's integral and settle state) costs a few hundred bytes once.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug)]
enum Core {
    Unconfigured,
    Force(ForceController),
    Grasp(Grasp),
}

/// Up to two replies to one frame (the answer, then telemetry if due).
pub type Replies = (Reply, Option<Reply>);

/// The firmware behind the link. `Copy`, fixed size, allocation-free.
#[derive(Clone, Copy, Debug)]
pub struct Device {
    core: Core,
    telemetry_every: u16,
    samples: u32,
    last_reading: Option<f32>,
    updates: u32,
    ticks: u64,
    min: u32,
    max: u32,
    /// Time of the last sample, µs.
    now_us: u64,
    /// Sample time of the last command, µs.
    heard_us: u64,
    /// Watchdog timeout, µs; 0 disarmed.
    watchdog_us: u32,
    link_lost: bool,
    /// Conditioned force of the last sample, N.
    last_force: f32,
}

impl Default for Device {
    fn default() -> Self {
        Self::new()
    }
}

fn refused(command: CommandKind, reason: Refusal) -> Reply {
    Reply::Error(LinkError::Refused { command, reason })
}

impl Device {
    /// An unconfigured device: every command but `Configure`, `TelemetryRate` and `Budget` is
    /// refused with [`Refusal::NotConfigured`].
    pub const fn new() -> Self {
        Self {
            core: Core::Unconfigured,
            telemetry_every: 0,
            samples: 0,
            last_reading: None,
            updates: 0,
            ticks: 0,
            min: u32::MAX,
            max: 0,
            now_us: 0,
            heard_us: 0,
            watchdog_us: 0,
            link_lost: false,
            last_force: 0.0,
        }
    }

    /// Answers one decoded frame (or reports the decoding error back).
    pub fn handle<M: Meter>(
        &mut self,
        frame: Result<Command, LinkError>,
        meter: &mut M,
    ) -> Replies {
        match frame {
            Ok(cmd) => self.command(cmd, meter),
            Err(e) => (Reply::Error(e), None),
        }
    }

    /// Carries out one command.
    pub fn command<M: Meter>(&mut self, cmd: Command, meter: &mut M) -> Replies {
        let kind = cmd.kind();
        self.heard_us = self.now_us;
        let reply = match cmd {
            Command::Watchdog { timeout_us } => {
                self.watchdog_us = timeout_us;
                Ok(())
            }
            Command::Status => return (Reply::Status(self.status()), None),
            Command::Stop => {
                if matches!(self.core, Core::Unconfigured) {
                    Err(Refusal::NotConfigured)
                } else {
                    self.stop();
                    Ok(())
                }
            }
            Command::Configure(setup) => self.configure(&setup),
            Command::TelemetryRate { every } => {
                self.telemetry_every = every;
                Ok(())
            }
            Command::Budget => {
                return (
                    Reply::Budget {
                        updates: self.updates,
                        ticks: self.ticks,
                        min: if self.updates == 0 { 0 } else { self.min },
                        max: self.max,
                    },
                    None,
                );
            }
            Command::Sample(s) => return self.sample(s, meter),
            other => self.control(other),
        };
        match reply {
            Ok(()) => (Reply::Ack(kind), None),
            Err(reason) => (refused(kind, reason), None),
        }
    }

    fn configure(&mut self, setup: &Setup) -> Result<(), Refusal> {
        let config = setup.controller_config();
        self.core = match setup.mode {
            Mode::Force { setpoint } => {
                let mut c = ForceController::try_new(config).map_err(Refusal::from_error)?;
                if !(setpoint.is_finite() && setpoint >= 0.0) {
                    return Err(Refusal::Invalid(11));
                }
                c.preset_setpoint(Newtons(setpoint));
                Core::Force(c)
            }
            Mode::Grasp => Core::Grasp(
                Grasp::try_new(GraspConfig {
                    controller: config,
                    ..GraspConfig::default()
                })
                .map_err(Refusal::from_error)?,
            ),
        };
        self.samples = 0;
        self.last_reading = None;
        Ok(())
    }

    fn control(&mut self, cmd: Command) -> Result<(), Refusal> {
        use Command as C;
        let last = self.last_reading;
        match (&mut self.core, cmd) {
            (Core::Unconfigured, _) => Err(Refusal::NotConfigured),
            (Core::Force(c), C::SetSetpoint { force }) => {
                if !(force.is_finite() && force >= 0.0) {
                    return Err(Refusal::Invalid(11));
                }
                c.set_setpoint(Newtons(force));
                Ok(())
            }
            (
                Core::Grasp(g),
                C::Grasp {
                    force,
                    approach_duty,
                },
            ) => {
                if let Some(f) = g.controller().fault() {
                    return Err(Refusal::Faulted(f.code()));
                }
                let idle = matches!(g.state(), GraspState::Open | GraspState::Stopped);
                let mut config = GraspConfig {
                    controller: *g.controller().config(),
                    ..GraspConfig::default()
                };
                if idle {
                    config.approach_duty = approach_duty;
                    *g = Grasp::try_new(config).map_err(Refusal::from_error)?;
                }
                g.start(Newtons(force)).map_err(Refusal::from_error)
            }
            (Core::Grasp(g), C::Release) => g.release().map_err(Refusal::from_error),
            (Core::Force(_), C::Grasp { .. } | C::Release)
            | (Core::Grasp(_), C::SetSetpoint { .. }) => Err(Refusal::WrongMode),
            (
                core,
                C::SetGains {
                    law,
                    gain,
                    rate_gain,
                },
            ) => controller_mut(core)?
                .set_gains(law.into(), gain, rate_gain)
                .map_err(Refusal::from_error),
            (core, C::SetLimits { force_limit }) => {
                let idle = match core {
                    Core::Grasp(g) => !matches!(
                        g.state(),
                        GraspState::Approach
                            | GraspState::Contact
                            | GraspState::ForceControl
                            | GraspState::Release
                    ),
                    _ => false,
                };
                if !idle {
                    return Err(Refusal::Busy);
                }
                if let Core::Grasp(g) = core {
                    let mut config = GraspConfig {
                        controller: *g.controller().config(),
                        ..GraspConfig::default()
                    };
                    config.controller.supervisor.force_limit = Newtons(force_limit);
                    *g = Grasp::try_new(config).map_err(Refusal::from_error)?;
                }
                Ok(())
            }
            (core, C::Tare) => match last {
                Some(v) => controller_mut(core)?
                    .tare_with(Volts(v))
                    .map_err(Refusal::from_error),
                None => Err(Refusal::Invalid(10)),
            },
            (core, C::ResetFault) => {
                self.link_lost = false;
                match core {
                    Core::Grasp(g) => g.reset(),
                    Core::Force(c) => c.reset(),
                    Core::Unconfigured => {}
                }
                Ok(())
            }
            // Handled in `command`.
            (
                _,
                C::Configure(_)
                | C::TelemetryRate { .. }
                | C::Budget
                | C::Sample(_)
                | C::Watchdog { .. }
                | C::Status
                | C::Stop,
            ) => Ok(()),
        }
    }

    /// One control sample: the firmware's `update` on the readings, metered; the drive, and
    /// telemetry when due.
    pub fn sample<M: Meter>(&mut self, s: Sample, meter: &mut M) -> Replies {
        let readings = SensorReadings::new(Volts(s.strain_gauge), s.pvdf.map(Volts), s.now_us);
        self.now_us = s.now_us;
        if self.watchdog_us > 0
            && !self.link_lost
            && s.now_us.saturating_sub(self.heard_us) > u64::from(self.watchdog_us)
        {
            self.lose_link();
        }
        let (out, phase, reached_goal, stalled) = match &mut self.core {
            Core::Unconfigured => {
                return (refused(CommandKind::Sample, Refusal::NotConfigured), None);
            }
            Core::Force(c) => {
                meter.start();
                let out = force_update(c, readings);
                let d = meter.stop();
                self.account(d);
                (out, None, false, false)
            }
            Core::Grasp(g) => {
                meter.start();
                let out = grasp_update(g, readings);
                let d = meter.stop();
                let st = g.status();
                self.account(d);
                (out, Some(st.state.into()), st.reached_goal, st.stalled)
            }
        };
        self.last_reading = Some(s.strain_gauge);
        self.last_force = out.force;
        self.samples = self.samples.wrapping_add(1);
        let drive = drive_out(&out, phase, reached_goal, stalled);
        let telemetry = (self.telemetry_every > 0
            && self.samples.is_multiple_of(u32::from(self.telemetry_every)))
        .then(|| {
            Reply::Telemetry(Telemetry {
                now_us: s.now_us,
                force: out.force,
                rate: out.rate,
                duty: out.duty.get(),
                close: drive.close,
                phase,
                fault: drive.fault,
                faults_seen: self.faults_seen(),
            })
        });
        (Reply::Drive(drive), telemetry)
    }

    fn account(&mut self, d: u32) {
        self.updates = self.updates.wrapping_add(1);
        self.ticks += u64::from(d);
        self.min = self.min.min(d);
        self.max = self.max.max(d);
    }

    fn faults_seen(&self) -> u16 {
        match &self.core {
            Core::Force(c) => c.faults_seen().bits(),
            Core::Grasp(g) => g.controller().faults_seen().bits(),
            Core::Unconfigured => 0,
        }
    }

    /// The link is gone (the watchdog expired, or a server saw its client vanish): stops the
    /// motor ([`Device::stop`]) and reports `link_lost` until [`Command::ResetFault`].
    pub fn lose_link(&mut self) {
        if !matches!(self.core, Core::Unconfigured) {
            self.stop();
            self.link_lost = true;
        }
    }

    /// Whether the watchdog (or [`Device::lose_link`]) stopped the motor.
    pub fn link_lost(&self) -> bool {
        self.link_lost
    }

    /// The watchdog's timeout, µs (0: disarmed).
    pub fn watchdog_us(&self) -> u32 {
        self.watchdog_us
    }

    /// The device's status ([`Reply::Status`]); `gap` is `None` (no jaw encoder).
    pub fn status(&self) -> DeviceStatus {
        let mut st = DeviceStatus {
            now_us: self.now_us,
            phase: None,
            force: self.last_force,
            target: 0.0,
            contact_time_us: None,
            since_us: None,
            reached_goal: false,
            stalled: false,
            fault: None,
            link_lost: self.link_lost,
            transitions: 0,
            gap: None,
        };
        match &self.core {
            Core::Unconfigured => {}
            Core::Force(c) => {
                st.fault = c.fault().map(Fault::code);
                st.target = c.setpoint().0;
            }
            Core::Grasp(g) => {
                let s = g.status();
                st.phase = Some(s.state.into());
                st.target = s.target.0;
                st.contact_time_us = s.contact_time_us;
                st.since_us = s.since_us;
                st.reached_goal = s.reached_goal;
                st.stalled = s.stalled;
                st.fault = s.fault.or(g.controller().fault()).map(Fault::code);
                st.transitions = s.transitions;
            }
        }
        st
    }

    /// Stops the motor at once (a host stop): latches [`Fault::External`].
    pub fn stop(&mut self) {
        match &mut self.core {
            Core::Force(c) => c.trip(Fault::External),
            Core::Grasp(g) => g.controller_mut().trip(Fault::External),
            Core::Unconfigured => {}
        }
    }
}

/// The force controller's `update`, kept out of line so that the image's disassembly shows the
/// update path as one symbol (`force_update`) for the no-library-call check.
#[inline(never)]
pub fn force_update(c: &mut ForceController, readings: SensorReadings) -> Output {
    c.update(readings)
}

/// The grasp sequencer's `update`, out of line (`grasp_update`).
#[inline(never)]
pub fn grasp_update(g: &mut Grasp, readings: SensorReadings) -> Output {
    g.update(readings)
}

fn controller_mut(core: &mut Core) -> Result<&mut ForceController, Refusal> {
    match core {
        Core::Grasp(g) => Ok(g.controller_mut()),
        Core::Force(c) => Ok(c),
        Core::Unconfigured => Err(Refusal::NotConfigured),
    }
}

fn drive_out(
    out: &Output,
    phase: Option<crate::message::GraspPhase>,
    reached_goal: bool,
    stalled: bool,
) -> DriveOut {
    DriveOut {
        duty: out.duty.get(),
        close: out.direction == piezogrip_firmware::Direction::Close,
        control: out.control,
        force: out.force,
        rate: out.rate,
        setpoint: out.setpoint,
        fault: out.fault.map(Fault::code),
        phase,
        reached_goal,
        stalled,
    }
}
