//! The messages: host → device [`Command`]s, device → host [`Reply`]s. Plain `Copy` data with
//! SI units in `f32`, the firmware's own number type, so that nothing is rounded on the way.

use piezogrip_firmware::units::{Hertz, Seconds, Volts};
use piezogrip_firmware::{ControllerConfig, Fault, GraspState, Law};
use serde::{Deserialize, Serialize};

/// Which PD law (the firmware's [`Law`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LawCode {
    /// Figure 1: u = K·(r − F − ℓ·Ḟ).
    Fig1,
    /// Figure 23: u = K·(r − F) − ℓ·Ḟ.
    Fig23,
}

impl From<LawCode> for Law {
    fn from(l: LawCode) -> Self {
        match l {
            LawCode::Fig1 => Law::Fig1,
            LawCode::Fig23 => Law::Fig23,
        }
    }
}

impl From<Law> for LawCode {
    fn from(l: Law) -> Self {
        match l {
            Law::Fig1 => LawCode::Fig1,
            Law::Fig23 => LawCode::Fig23,
        }
    }
}

/// What the device runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Mode {
    /// The bare force controller, regulating to `setpoint` (N) from the first sample (the
    /// simulator's force-step and impact scenarios).
    Force {
        /// Initial setpoint, N, preset without a ramp.
        setpoint: f32,
    },
    /// The grasp sequencer around the controller, jaws open until [`Command::Grasp`].
    Grasp,
}

/// The device's configuration: the firmware's [`ControllerConfig::thesis_test1`] with these
/// fields replaced (what a host sets per gripper and experiment).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Setup {
    /// What the device runs.
    pub mode: Mode,
    /// Sample period T, s.
    pub sample_period: f32,
    /// The law.
    pub law: LawCode,
    /// K, V/V.
    pub gain: f32,
    /// ℓ, V/V.
    pub rate_gain: f32,
    /// Accept ℓ < 0.
    pub allow_negative_rate_gain: bool,
    /// Strain-gauge amplifier bias at the ADC, V.
    pub gauge_bias: f32,
    /// Strain-gauge sensitivity at the ADC, V/N.
    pub gauge_sensitivity: f32,
    /// Force limit of the supervisor, N.
    pub force_limit: f32,
}

impl Setup {
    /// The firmware configuration this setup stands for.
    pub fn controller_config(&self) -> ControllerConfig {
        let mut c = ControllerConfig {
            sample_period: Seconds(self.sample_period),
            law: self.law.into(),
            gain: self.gain,
            rate_gain: self.rate_gain,
            allow_negative_rate_gain: self.allow_negative_rate_gain,
            ..ControllerConfig::thesis_test1()
        };
        c.gauge.bias = Volts(self.gauge_bias);
        c.gauge.sensitivity = self.gauge_sensitivity;
        c.supervisor.force_limit = piezogrip_firmware::units::Newtons(self.force_limit);
        c
    }

    /// The setup of `config` (the fields this message carries) in `mode`.
    pub fn from_config(mode: Mode, config: &ControllerConfig) -> Self {
        Self {
            mode,
            sample_period: config.sample_period.0,
            law: config.law.into(),
            gain: config.gain,
            rate_gain: config.rate_gain,
            allow_negative_rate_gain: config.allow_negative_rate_gain,
            gauge_bias: config.gauge.bias.0,
            gauge_sensitivity: config.gauge.sensitivity,
            force_limit: config.supervisor.force_limit.0,
        }
    }

    /// The sample rate, Hz.
    pub fn sample_rate(&self) -> Hertz<f32> {
        Hertz(1.0 / self.sample_period)
    }
}

/// One sample of the sensors (the firmware's `SensorReadings`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Strain-gauge amplifier output at the ADC, V, with its bias.
    pub strain_gauge: f32,
    /// PVDF buffer output, V; `None` without a film.
    pub pvdf: Option<f32>,
    /// Sample time, µs.
    pub now_us: u64,
}

/// Host → device.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Command {
    /// (Re)build the controller; refused (with the parameter) if the firmware rejects it.
    Configure(Setup),
    /// Grasp mode: close at `approach_duty` (the approach speed as a PWM duty in (0, 1]) until
    /// contact, then regulate to `force`, N.
    Grasp {
        /// Target force, N.
        force: f32,
        /// Approach duty in (0, 1].
        approach_duty: f32,
    },
    /// Grasp mode: open the jaws.
    Release,
    /// New law and gains (bumpless).
    SetGains {
        /// The law.
        law: LawCode,
        /// K, V/V.
        gain: f32,
        /// ℓ, V/V.
        rate_gain: f32,
    },
    /// New supervisor force limit, N: grasp mode, while the sequencer is idle (Open, Hold,
    /// Stopped, Faulted; it rebuilds the sequencer). Refused as `Busy` otherwise and in force
    /// mode, whose loop never idles: reconfigure it with [`Command::Configure`].
    SetLimits {
        /// Force limit, N, in (0, 25].
        force_limit: f32,
    },
    /// Tare the gauge on the last reading.
    Tare,
    /// Clear a latched fault.
    ResetFault,
    /// Telemetry after every `every`-th sample; 0 stops it.
    TelemetryRate {
        /// Samples between telemetry frames.
        every: u16,
    },
    /// Force mode: a new setpoint, N (a step, or ramped per the configuration).
    SetSetpoint {
        /// Setpoint, N.
        force: f32,
    },
    /// Processor in the loop: the readings of this sample; answered by [`Reply::Drive`].
    Sample(Sample),
    /// Ask for the measured cost of `update` so far ([`Reply::Budget`]).
    Budget,
    /// Link-loss watchdog (appended: earlier indices unchanged): when no command has arrived for
    /// more than `timeout_us` of sample time, the device stops the motor (latching
    /// [`Fault::External`]) and reports `link_lost` in its [`DeviceStatus`]. 0 disarms it (the
    /// default, so processor-in-the-loop runs are unchanged). Any command, [`Command::Status`]
    /// included, is a heartbeat.
    Watchdog {
        /// Silence allowed, µs of sample time; 0 disarms.
        timeout_us: u32,
    },
    /// Ask for the [`DeviceStatus`] ([`Reply::Status`]); also the natural heartbeat.
    Status,
    /// Stop the motor at once where it is (latches [`Fault::External`]; the action's cancel).
    /// Follow with [`Command::ResetFault`] to leave the jaws stopped and the device usable.
    Stop,
}

/// A command's name, for acknowledgements and refusals.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum CommandKind {
    /// [`Command::Configure`].
    Configure,
    /// [`Command::Grasp`].
    Grasp,
    /// [`Command::Release`].
    Release,
    /// [`Command::SetGains`].
    SetGains,
    /// [`Command::SetLimits`].
    SetLimits,
    /// [`Command::Tare`].
    Tare,
    /// [`Command::ResetFault`].
    ResetFault,
    /// [`Command::TelemetryRate`].
    TelemetryRate,
    /// [`Command::SetSetpoint`].
    SetSetpoint,
    /// [`Command::Sample`].
    Sample,
    /// [`Command::Budget`].
    Budget,
    /// [`Command::Watchdog`].
    Watchdog,
    /// [`Command::Status`].
    Status,
    /// [`Command::Stop`].
    Stop,
}

impl Command {
    /// The command's name.
    pub fn kind(&self) -> CommandKind {
        match self {
            Command::Configure(_) => CommandKind::Configure,
            Command::Grasp { .. } => CommandKind::Grasp,
            Command::Release => CommandKind::Release,
            Command::SetGains { .. } => CommandKind::SetGains,
            Command::SetLimits { .. } => CommandKind::SetLimits,
            Command::Tare => CommandKind::Tare,
            Command::ResetFault => CommandKind::ResetFault,
            Command::TelemetryRate { .. } => CommandKind::TelemetryRate,
            Command::SetSetpoint { .. } => CommandKind::SetSetpoint,
            Command::Sample(_) => CommandKind::Sample,
            Command::Budget => CommandKind::Budget,
            Command::Watchdog { .. } => CommandKind::Watchdog,
            Command::Status => CommandKind::Status,
            Command::Stop => CommandKind::Stop,
        }
    }
}

/// The grasp sequencer's state (the firmware's [`GraspState`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum GraspPhase {
    /// Open, idle.
    Open,
    /// Closing toward the object.
    Approach,
    /// Contact detected this sample.
    Contact,
    /// Regulating the force.
    ForceControl,
    /// Holding, motor off.
    Hold,
    /// Opening.
    Release,
    /// Stopped after a timeout or reset.
    Stopped,
    /// A fault is latched.
    Faulted,
    /// Holding the object lifted, the slip reflex armed (appended: earlier indices unchanged).
    Lift,
    /// Putting the object down before opening.
    Place,
}

impl GraspPhase {
    /// Whether a goal is in progress: the jaws are moving or the force is being brought to the
    /// target (Approach, Contact, ForceControl, Release, Lift, Place). Open, Hold, Stopped and
    /// Faulted are at rest.
    pub fn is_active(self) -> bool {
        matches!(
            self,
            Self::Approach
                | Self::Contact
                | Self::ForceControl
                | Self::Release
                | Self::Lift
                | Self::Place
        )
    }
}

impl From<GraspState> for GraspPhase {
    fn from(s: GraspState) -> Self {
        match s {
            GraspState::Open => Self::Open,
            GraspState::Approach => Self::Approach,
            GraspState::Contact => Self::Contact,
            GraspState::ForceControl => Self::ForceControl,
            GraspState::Hold => Self::Hold,
            GraspState::Release => Self::Release,
            GraspState::Stopped => Self::Stopped,
            GraspState::Faulted => Self::Faulted,
            GraspState::Lift => Self::Lift,
            GraspState::Place => Self::Place,
        }
    }
}

impl From<GraspPhase> for GraspState {
    fn from(s: GraspPhase) -> Self {
        match s {
            GraspPhase::Open => Self::Open,
            GraspPhase::Approach => Self::Approach,
            GraspPhase::Contact => Self::Contact,
            GraspPhase::ForceControl => Self::ForceControl,
            GraspPhase::Hold => Self::Hold,
            GraspPhase::Release => Self::Release,
            GraspPhase::Stopped => Self::Stopped,
            GraspPhase::Faulted => Self::Faulted,
            GraspPhase::Lift => Self::Lift,
            GraspPhase::Place => Self::Place,
        }
    }
}

/// The firmware's output of one sample, bit for bit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DriveOut {
    /// PWM duty in [0, 1].
    pub duty: f32,
    /// Direction: `true` closes.
    pub close: bool,
    /// Law output u, V.
    pub control: f32,
    /// Conditioned force, N.
    pub force: f32,
    /// Rate signal, V at the adder.
    pub rate: f32,
    /// Active setpoint, N.
    pub setpoint: f32,
    /// Latched fault code ([`Fault::code`]).
    pub fault: Option<u8>,
    /// Grasp mode: the sequencer's state after this sample.
    pub phase: Option<GraspPhase>,
    /// Grasp mode: the force settled at the target (ROS 2 `reached_goal`).
    pub reached_goal: bool,
    /// Grasp mode: the force could not reach the target (ROS 2 `stalled`).
    pub stalled: bool,
}

impl DriveOut {
    /// The latched fault.
    pub fn fault(&self) -> Option<Fault> {
        self.fault.and_then(Fault::from_code)
    }
}

/// Telemetry, every `TelemetryRate` samples.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Telemetry {
    /// Sample time, µs.
    pub now_us: u64,
    /// Force, N.
    pub force: f32,
    /// Rate signal, V at the adder.
    pub rate: f32,
    /// Duty in [0, 1].
    pub duty: f32,
    /// Direction: `true` closes.
    pub close: bool,
    /// Grasp state (grasp mode).
    pub phase: Option<GraspPhase>,
    /// Latched fault code.
    pub fault: Option<u8>,
    /// Every fault seen since the last reset ([`piezogrip_firmware::FaultSet::bits`]).
    pub faults_seen: u16,
}

/// Why a well-formed command was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Refusal {
    /// No [`Command::Configure`] yet.
    NotConfigured,
    /// The command belongs to the other [`Mode`].
    WrongMode,
    /// A fault is latched (its code); send [`Command::ResetFault`].
    Faulted(u8),
    /// The motor is running; only allowed while idle.
    Busy,
    /// The firmware rejected a value; the parameter is named by its index in
    /// [`Refusal::PARAMETERS`] (255: not in the table).
    Invalid(u8),
}

impl Refusal {
    /// Parameter names the firmware may reject, indexed by [`Refusal::Invalid`].
    pub const PARAMETERS: [&'static str; 12] = [
        "sample_period",
        "gain",
        "rate_gain",
        "target",
        "approach_duty",
        "supervisor.force_limit",
        "gauge.bias",
        "gauge.sensitivity",
        "derivative_lowpass",
        "pvdf.highpass",
        "tare",
        "setpoint",
    ];

    /// The refusal for a firmware [`piezogrip_firmware::Error`].
    pub fn from_error(e: piezogrip_firmware::Error) -> Self {
        use piezogrip_firmware::Error as E;
        let name = match e {
            E::Faulted(f) => return Refusal::Faulted(f.code()),
            E::NonFinite(n) | E::NonPositive(n) | E::Negative(n) | E::Zero(n) => n,
            E::InvertedRange(n) => n,
            E::AboveMaximum { name, .. } | E::BelowMinimum { name, .. } => name,
        };
        let i = Self::PARAMETERS.iter().position(|p| *p == name);
        Refusal::Invalid(i.map_or(255, |i| i as u8))
    }
}

/// A frame the device (or host) could not take.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LinkError {
    /// Not a frame: bad COBS, too short, too long, or a message that does not parse.
    BadFrame,
    /// The CRC does not match.
    BadCrc,
    /// A well-checked frame of another protocol version.
    UnknownVersion(u8),
    /// A valid command the device cannot carry out now.
    Refused {
        /// Which command.
        command: CommandKind,
        /// Why.
        reason: Refusal,
    },
}

impl core::fmt::Display for LinkError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            LinkError::BadFrame => write!(f, "bad frame (framing, length or message)"),
            LinkError::BadCrc => write!(f, "bad CRC"),
            LinkError::UnknownVersion(v) => write!(
                f,
                "unknown protocol version {v} (this side speaks {})",
                crate::VERSION
            ),
            LinkError::Refused { command, reason } => match reason {
                Refusal::Invalid(i) => write!(
                    f,
                    "{command:?} refused: invalid `{}`",
                    Refusal::PARAMETERS
                        .get(*i as usize)
                        .copied()
                        .unwrap_or("parameter")
                ),
                Refusal::Faulted(c) => write!(
                    f,
                    "{command:?} refused: fault {c} latched ({})",
                    Fault::from_code(*c).map_or("unknown", |f| f.description())
                ),
                other => write!(f, "{command:?} refused: {other:?}"),
            },
        }
    }
}

/// Device → host.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Reply {
    /// Sent once at boot: the device is listening.
    Ready {
        /// The protocol version it speaks.
        version: u8,
        /// Size of the device's whole controller state ([`crate::Device`]) on this target,
        /// bytes.
        state_bytes: u32,
    },
    /// The command was carried out.
    Ack(CommandKind),
    /// The answer to a [`Command::Sample`].
    Drive(DriveOut),
    /// Telemetry.
    Telemetry(Telemetry),
    /// A frame or command was not taken.
    Error(LinkError),
    /// The device panicked: motor stopped, loop halted (sent by the panic handler).
    Halted,
    /// The measured cost of `update` ([`Command::Budget`]).
    Budget {
        /// Updates measured.
        updates: u32,
        /// Meter ticks spent in them (see the image for the meter's unit).
        ticks: u64,
        /// Fewest ticks in one update.
        min: u32,
        /// Most ticks in one update.
        max: u32,
    },
    /// The answer to [`Command::Status`] (appended: earlier indices unchanged); a virtual gripper
    /// also pushes it whenever the phase, the goal flags, the fault or `link_lost` change.
    Status(DeviceStatus),
}

/// What the device reports about itself: enough for a GripperCommand result.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DeviceStatus {
    /// Time of the last sample, µs.
    pub now_us: u64,
    /// Grasp state (grasp mode; `None` in force mode or unconfigured).
    pub phase: Option<GraspPhase>,
    /// Last conditioned (measured) force, N.
    pub force: f32,
    /// Force target of the last grasp (or the force-mode setpoint), N.
    pub target: f32,
    /// When contact was detected in the present grasp, µs.
    pub contact_time_us: Option<u64>,
    /// When the present phase was entered, µs.
    pub since_us: Option<u64>,
    /// The force settled at the target (ROS 2 `reached_goal`).
    pub reached_goal: bool,
    /// The force could not reach the target (ROS 2 `stalled`).
    pub stalled: bool,
    /// Latched fault code ([`Fault::code`]).
    pub fault: Option<u8>,
    /// The link-loss watchdog stopped the motor (cleared by [`Command::ResetFault`]).
    pub link_lost: bool,
    /// Grasp state changes since configuration (wrapping).
    pub transitions: u32,
    /// Jaw-to-object gap, m, where the device can measure it (the firmware has no jaw encoder:
    /// `None`; a virtual gripper reports its simulated plant's).
    pub gap: Option<f32>,
}
