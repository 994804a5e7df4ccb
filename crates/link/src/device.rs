//! The device side of the link: commands onto the firmware, a sample in and the drive out.
//!
//! [`Device`] owns the firmware's [`ForceController`] (force mode) or [`Grasp`] (grasp mode) and
//! is fed decoded frames ([`Device::handle`]); it never panics and every frame gets an answer.
//! [`Device::sample`] is the control loop's one entry: the Cortex-M4F image calls it for each
//! [`Command::Sample`] in processor-in-the-loop mode, a board with ADCs from its sample-timer
//! interrupt. A [`Meter`] brackets the firmware's `update` alone, so that its cost can be read
//! back ([`Command::Budget`]).
//!
//! **Slip detection.** In grasp mode the sequencer has the firmware's slip detector beside it
//! ([`SlipGrasp`], the glue the simulator's slip runner calls too). A [`Command::Burst`] carries
//! one control sample and the film's samples since the last one at the detector's rate (10 at a
//! 1 kHz controller and the 10 kHz detector; [`Command::ConfigureSlip`] sets the detector and
//! reflex): [`detect_burst`] runs them through the detector, then [`grasp_update_with_slip`] the
//! sequencer with the verdict. The meter brackets the two separately: `update`'s figure
//! ([`Command::Budget`]) stays the sequencer's alone, the detector's is read back with
//! [`Command::SlipBudget`].
//!
//! **Link-loss watchdog.** Armed by [`Command::Watchdog`] (off by default): every command is a
//! heartbeat, stamped with the time of the last sample (the device's only clock); a sample more
//! than the timeout after the last heartbeat stops the motor before the firmware's update
//! (latching [`Fault::External`], so the output is off from that sample on) and sets
//! `link_lost` in the [`DeviceStatus`] until [`Command::ResetFault`]. A host that dies mid-grasp
//! thus leaves the jaws stopped within one timeout plus one sample period.

use crate::message::{
    Burst, Command, CommandKind, ControllerSetup, DeviceStatus, DriveOut, LinkError, MAX_BURST,
    Mode, Refusal, Reply, Sample, SequencerSetup, Setup, SlipBudget, SlipDriveOut, SlipSetup,
    Telemetry,
};
use piezogrip_firmware::units::{Newtons, Volts};
use piezogrip_firmware::{
    ControllerConfig, Fault, ForceController, Grasp, GraspConfig, GraspState, Output, ReflexConfig,
    SensorReadings, SlipDetector, SlipDetectorConfig, SlipGrasp, SlipGraspDetector,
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
    Grasp(SlipGrasp),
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
    /// Film samples per control period a [`Command::Burst`] must carry (0: none can).
    burst_len: u8,
    /// A burst has arrived since the last configuration.
    film_started: bool,
    slip_budget: SlipBudget,
    /// The grasp sequencer's settings ([`Command::ConfigureSequencer`]; `None`: the firmware's
    /// defaults), kept across configurations.
    sequencer: Option<SequencerSetup>,
    /// The gauge tare the last [`Command::ConfigureController`] set, V (0 before one). The rest
    /// of that command's settings is kept across configurations in the running controller's
    /// own config (no copy here: the state stays within its 1 KiB); the tare alone is kept
    /// here, because [`Command::Tare`] changes the running one and a `Configure` restores the
    /// configured one, as it always has.
    tare: f32,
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
            burst_len: 0,
            film_started: false,
            slip_budget: SlipBudget {
                bursts: 0,
                samples: 0,
                detector_ticks: 0,
                detector_max: 0,
                update_ticks: 0,
                period_max: 0,
            },
            sequencer: None,
            tare: 0.0,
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
            Command::Burst(b) => return self.burst(&b, meter),
            Command::SlipBudget => return (Reply::SlipBudget(self.slip_budget), None),
            Command::ConfigureSlip(setup) => self.configure_slip(&setup),
            Command::ConfigureSequencer(setup) => self.configure_sequencer(&setup),
            Command::ConfigureController(setup) => self.configure_controller(&setup),
            other => self.control(other),
        };
        match reply {
            Ok(()) => (Reply::Ack(kind), None),
            Err(reason) => (refused(kind, reason), None),
        }
    }

    fn configure(&mut self, setup: &Setup) -> Result<(), Refusal> {
        // The settings beyond the setup's are the running controller's (those of the last
        // ConfigureController, or the thesis's), its tare the configured one.
        let config = match self.controller_config() {
            Some(running) => ControllerSetup {
                gauge_tare: self.tare,
                ..ControllerSetup::from_config(running)
            }
            .controller_config(setup),
            None => setup.controller_config(),
        };
        self.core = match setup.mode {
            Mode::Force { setpoint } => {
                let mut c = ForceController::try_new(config).map_err(Refusal::from_error)?;
                if !(setpoint.is_finite() && setpoint >= 0.0) {
                    return Err(Refusal::Invalid(11));
                }
                c.preset_setpoint(Newtons(setpoint));
                Core::Force(c)
            }
            Mode::Grasp => {
                let grasp = Grasp::try_new(
                    self.sequencer
                        .unwrap_or_default()
                        .grasp_config(config, ReflexConfig::default()),
                )
                .map_err(Refusal::from_error)?;
                let detector = SlipDetector::try_new(SlipDetectorConfig::default())
                    .map_err(Refusal::from_error)?;
                Core::Grasp(SlipGrasp::new(grasp, detector, true))
            }
        };
        self.burst_len = match &self.core {
            Core::Grasp(g) => burst_len(
                g.grasp.controller().config().sample_period.0,
                g.detector.detector().config(),
            )
            .unwrap_or(0),
            _ => 0,
        };
        self.samples = 0;
        self.last_reading = None;
        self.film_started = false;
        self.slip_budget = SlipBudget::default();
        Ok(())
    }

    /// The grasp mode's sequencer while it is idle (Open or Stopped): what a reconfiguration
    /// of its settings needs.
    fn idle_grasp(&mut self) -> Result<&mut SlipGrasp, Refusal> {
        match &mut self.core {
            Core::Unconfigured => Err(Refusal::NotConfigured),
            Core::Force(_) => Err(Refusal::WrongMode),
            Core::Grasp(g) if matches!(g.grasp.state(), GraspState::Open | GraspState::Stopped) => {
                Ok(g)
            }
            Core::Grasp(_) => Err(Refusal::Busy),
        }
    }

    fn configure_slip(&mut self, setup: &SlipSetup) -> Result<(), Refusal> {
        let sequencer = self.sequencer.unwrap_or_default();
        let g = self.idle_grasp()?;
        let dc = setup.detector_config();
        let detector = SlipDetector::try_new(dc).map_err(Refusal::from_error)?;
        let reflex = setup.reflex_config();
        reflex.validate().map_err(Refusal::from_error)?;
        let controller = *g.grasp.controller().config();
        let n = burst_len(controller.sample_period.0, &dc)
            .ok_or(Refusal::Invalid(Refusal::parameter("slip.sample_period")))?;
        let grasp = Grasp::try_new(sequencer.grasp_config(controller, reflex))
            .map_err(Refusal::from_error)?;
        *g = SlipGrasp::new(grasp, detector, setup.detection);
        self.burst_len = n;
        self.film_started = false;
        Ok(())
    }

    fn configure_sequencer(&mut self, setup: &SequencerSetup) -> Result<(), Refusal> {
        let g = self.idle_grasp()?;
        let controller = *g.grasp.controller().config();
        let grasp = Grasp::try_new(setup.grasp_config(controller, *g.grasp.reflex()))
            .map_err(Refusal::from_error)?;
        let detector = *g.detector.detector();
        *g = SlipGrasp::new(grasp, detector, g.detector.detection());
        self.sequencer = Some(*setup);
        self.film_started = false;
        Ok(())
    }

    fn configure_controller(&mut self, setup: &ControllerSetup) -> Result<(), Refusal> {
        if let Core::Force(c) = &mut self.core {
            if let Some(f) = c.fault() {
                return Err(Refusal::Faulted(f.code()));
            }
            let mut rebuilt =
                ForceController::try_new(setup.apply(*c.config())).map_err(Refusal::from_error)?;
            rebuilt.preset_setpoint(c.setpoint_target());
            *c = rebuilt;
        } else {
            let sequencer = self.sequencer.unwrap_or_default();
            let g = self.idle_grasp()?;
            let controller = setup.apply(*g.grasp.controller().config());
            let grasp = Grasp::try_new(sequencer.grasp_config(controller, *g.grasp.reflex()))
                .map_err(Refusal::from_error)?;
            let detector = *g.detector.detector();
            *g = SlipGrasp::new(grasp, detector, g.detector.detection());
            self.film_started = false;
        }
        self.tare = setup.gauge_tare;
        Ok(())
    }

    /// The running controller's whole configuration (`None`: unconfigured): what
    /// [`Command::Configure`], [`Command::ConfigureController`] and the commands since made it.
    pub fn controller_config(&self) -> Option<&ControllerConfig> {
        match &self.core {
            Core::Unconfigured => None,
            Core::Force(c) => Some(c.config()),
            Core::Grasp(g) => Some(g.grasp.controller().config()),
        }
    }

    fn control(&mut self, cmd: Command) -> Result<(), Refusal> {
        use Command as C;
        let last = self.last_reading;
        let sequencer = self.sequencer.unwrap_or_default();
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
                let g = &mut g.grasp;
                if let Some(f) = g.controller().fault() {
                    return Err(Refusal::Faulted(f.code()));
                }
                let idle = matches!(g.state(), GraspState::Open | GraspState::Stopped);
                let mut config = grasp_config(&sequencer, g);
                if idle {
                    config.approach_duty = approach_duty;
                    *g = Grasp::try_new(config).map_err(Refusal::from_error)?;
                }
                g.start(Newtons(force)).map_err(Refusal::from_error)
            }
            (Core::Grasp(g), C::Release) => g.grasp.release().map_err(Refusal::from_error),
            (Core::Grasp(g), C::Lift) => {
                if g.grasp.lift() {
                    Ok(())
                } else {
                    Err(Refusal::WrongPhase(g.grasp.state().into()))
                }
            }
            (Core::Grasp(g), C::Place) => {
                if g.grasp.place() {
                    Ok(())
                } else {
                    Err(Refusal::WrongPhase(g.grasp.state().into()))
                }
            }
            (Core::Force(_), C::Grasp { .. } | C::Release | C::Lift | C::Place)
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
                        g.grasp.state(),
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
                    let mut config = grasp_config(&sequencer, &g.grasp);
                    config.controller.supervisor.force_limit = Newtons(force_limit);
                    g.grasp = Grasp::try_new(config).map_err(Refusal::from_error)?;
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
                    Core::Grasp(g) => g.grasp.reset(),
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
                | C::Stop
                | C::ConfigureSlip(_)
                | C::Burst(_)
                | C::SlipBudget
                | C::ConfigureSequencer(_)
                | C::ConfigureController(_),
            ) => Ok(()),
        }
    }

    /// One control sample: the firmware's `update` on the readings, metered; the drive, and
    /// telemetry when due.
    pub fn sample<M: Meter>(&mut self, s: Sample, meter: &mut M) -> Replies {
        let readings = self.arrive(&s);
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
                // A slip latched by a burst waits for the next burst's update.
                meter.start();
                let out = grasp_update(&mut g.grasp, readings);
                let d = meter.stop();
                g.refresh();
                let st = g.grasp.status();
                self.account(d);
                (out, Some(st.state.into()), st.reached_goal, st.stalled)
            }
        };
        let drive = drive_out(&out, phase, reached_goal, stalled);
        (Reply::Drive(drive), self.after_sample(&s, &out, &drive))
    }

    /// One control sample with the film's samples since the last one ([`Command::Burst`]): the
    /// detector over the film (one meter bracket), then the sequencer with its verdict (another),
    /// then the drive, and telemetry when due.
    pub fn burst<M: Meter>(&mut self, b: &Burst, meter: &mut M) -> Replies {
        let s = b.sample;
        let n = b.count;
        let first = !self.film_started;
        let reason = match self.core {
            Core::Grasp(_) => None,
            Core::Unconfigured => Some(Refusal::NotConfigured),
            Core::Force(_) => Some(Refusal::WrongMode),
        };
        if let Some(reason) = reason {
            return (refused(CommandKind::Burst, reason), None);
        }
        if !(n == self.burst_len && n > 0 || n == 0 && first) {
            return (
                refused(
                    CommandKind::Burst,
                    Refusal::BurstCount {
                        got: n,
                        expected: self.burst_len,
                    },
                ),
                None,
            );
        }
        self.film_started = true;
        let readings = self.arrive(&s);
        let Core::Grasp(g) = &mut self.core else {
            return (refused(CommandKind::Burst, Refusal::WrongMode), None);
        };
        meter.start();
        let onsets = detect_burst(&mut g.detector, &b.film, n, b.blank);
        let dd = meter.stop();
        let slip = g.detector.take_slip();
        meter.start();
        let out = grasp_update_with_slip(&mut g.grasp, readings, slip);
        let d = meter.stop();
        g.refresh();
        let st = g.grasp.status();
        let (setpoint, holding) = (g.detector.setpoint(), g.detector.holding());
        self.account(d);
        if n > 0 {
            let b = &mut self.slip_budget;
            b.bursts = b.bursts.wrapping_add(1);
            b.samples = b.samples.wrapping_add(u32::from(n));
            b.detector_ticks += u64::from(dd);
            b.detector_max = b.detector_max.max(dd);
            b.update_ticks += u64::from(d);
            b.period_max = b.period_max.max(dd.saturating_add(d));
        }
        let drive = drive_out(&out, Some(st.state.into()), st.reached_goal, st.stalled);
        let reply = Reply::SlipDrive(SlipDriveOut {
            drive,
            onsets,
            setpoint,
            holding,
            slip_count: st.slip_count,
            extra_force: st.extra_force.0,
        });
        (reply, self.after_sample(&s, &out, &drive))
    }

    /// A sample arrives (plain or with a burst): its readings, the device's clock, and the
    /// watchdog's verdict on the host's silence up to it.
    #[inline]
    fn arrive(&mut self, s: &Sample) -> SensorReadings {
        self.now_us = s.now_us;
        if self.watchdog_us > 0
            && !self.link_lost
            && s.now_us.saturating_sub(self.heard_us) > u64::from(self.watchdog_us)
        {
            self.lose_link();
        }
        SensorReadings::new(Volts(s.strain_gauge), s.pvdf.map(Volts), s.now_us)
    }

    fn after_sample(&mut self, s: &Sample, out: &Output, drive: &DriveOut) -> Option<Reply> {
        let phase = drive.phase;
        self.last_reading = Some(s.strain_gauge);
        self.last_force = out.force;
        self.samples = self.samples.wrapping_add(1);
        (self.telemetry_every > 0 && self.samples.is_multiple_of(u32::from(self.telemetry_every)))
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
            })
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
            Core::Grasp(g) => g.grasp.controller().faults_seen().bits(),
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
                let g = &g.grasp;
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
            Core::Grasp(g) => g.grasp.controller_mut().trip(Fault::External),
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

/// The sequencer's `update` with the slip detector's verdict, out of line
/// (`grasp_update_with_slip`, the burst's update path).
#[inline(never)]
pub fn grasp_update_with_slip(g: &mut Grasp, readings: SensorReadings, slip: bool) -> Output {
    g.update_with_slip(readings, slip)
}

/// The slip detector over one burst's film samples (`film[..count]`, `count` ≤ [`MAX_BURST`],
/// bit `j` of `blank` blanking sample `j`): the onsets as bits. Out of line (`detect_burst`),
/// the detector's path for the no-library-call check.
#[inline(never)]
pub fn detect_burst(
    d: &mut SlipGraspDetector,
    film: &[f32; MAX_BURST],
    count: u8,
    blank: u16,
) -> u16 {
    let mut onsets = 0u16;
    for (j, &x) in film.iter().enumerate().take(usize::from(count)) {
        if d.detect(x, (blank >> j) & 1 != 0).onset {
            onsets |= 1 << j;
        }
    }
    onsets
}

/// Film samples per control period for the controller's period `t` (s) and the detector's: a
/// whole number in [1, MAX_BURST] (to 0.1 %), or `None`.
fn burst_len(t: f32, d: &SlipDetectorConfig) -> Option<u8> {
    let q = t / d.sample_period.0;
    let n = (q + 0.5) as u32;
    let whole = n >= 1 && (q - n as f32).abs() <= 1e-3 * q;
    (whole && n as usize <= MAX_BURST).then_some(n as u8)
}

/// The sequencer's configuration to rebuild it with (its controller and reflex kept).
fn grasp_config(sequencer: &SequencerSetup, g: &Grasp) -> GraspConfig {
    sequencer.grasp_config(*g.controller().config(), *g.reflex())
}

fn controller_mut(core: &mut Core) -> Result<&mut ForceController, Refusal> {
    match core {
        Core::Grasp(g) => Ok(g.grasp.controller_mut()),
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
