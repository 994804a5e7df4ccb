//! The messages: host → device [`Command`]s, device → host [`Reply`]s. Plain `Copy` data with
//! SI units in `f32`, the firmware's own number type, so that nothing is rounded on the way.

use piezogrip_firmware::units::{Hertz, Newtons, Seconds, Volts};
use piezogrip_firmware::{
    ControllerConfig, DeadZone, Fault, GaugeConfig, GraspConfig, GraspState, Law, OutputConfig,
    PvdfConfig, RateSource, ReflexConfig, SlipDetectorConfig, SupervisorConfig,
};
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
/// fields replaced (what a host sets per gripper and experiment). The rest of a gripper's
/// [`ControllerConfig`] follows in a [`ControllerSetup`] ([`Command::ConfigureController`]).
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

/// Where the rate signal comes from (the firmware's [`RateSource`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum RateSourceCode {
    /// The PVDF film.
    Pvdf,
    /// The backward difference of the (optionally low-passed) force signal.
    NumericDerivative,
}

impl From<RateSourceCode> for RateSource {
    fn from(r: RateSourceCode) -> Self {
        match r {
            RateSourceCode::Pvdf => RateSource::Pvdf,
            RateSourceCode::NumericDerivative => RateSource::NumericDerivative,
        }
    }
}

impl From<RateSource> for RateSourceCode {
    fn from(r: RateSource) -> Self {
        match r {
            RateSource::Pvdf => RateSourceCode::Pvdf,
            RateSource::NumericDerivative => RateSourceCode::NumericDerivative,
        }
    }
}

/// Dead-zone compensation of a continuous amplifier (the firmware's [`DeadZone`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DeadZoneSetup {
    /// The amplifier's dead zone, V, in [0, `output_full_scale`).
    pub width: f32,
    /// Half-width of the linear region around zero, V, in (0, `output_full_scale`].
    pub band: f32,
}

/// The rest of the controller ([`Command::ConfigureController`]): every field of the firmware's
/// [`ControllerConfig`] that [`Setup`] does not carry, field by field (units and ranges as the
/// firmware's configs document them). [`Setup`] and this together are the whole
/// [`ControllerConfig`] ([`ControllerSetup::controller_config`]).
///
/// On the wire (postcard, in field order): an `Option` is a flag byte (0 none, 1 some) and then
/// the value, an enum its variant's index as a varint, an `f32` four bytes little-endian, a `u32`
/// a varint; at most 99 bytes (every option set, both counts ≥ 2²⁸).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerSetup {
    /// Where Ḟ comes from.
    pub rate_source: RateSourceCode,
    /// Low-pass corner ahead of the numeric derivative, Hz, below Nyquist; `None`: the raw force.
    pub derivative_lowpass: Option<f32>,
    /// Setpoint ramp limit, N/s, > 0; `None`: steps.
    pub setpoint_ramp: Option<f32>,
    /// Time constant of a bumpless gain change, s, ≥ 0.
    pub bumpless_time: f32,
    /// Gauge tare offset, V (after the bias).
    pub gauge_tare: f32,
    /// Lower end of the gauge's electrical range, V.
    pub gauge_rail_low: f32,
    /// Upper end of the gauge's electrical range, V.
    pub gauge_rail_high: f32,
    /// A gauge reading within this of a rail is a rail fault, V, ≥ 0.
    pub gauge_rail_margin: f32,
    /// PVDF buffer output at zero rate, V.
    pub pvdf_offset: f32,
    /// PVDF buffer-and-gain stage, V/V, non-zero.
    pub pvdf_gain: f32,
    /// PVDF low-pass corner, Hz, below Nyquist; `None`: none.
    pub pvdf_lowpass: Option<f32>,
    /// PVDF high-pass corner, Hz, below Nyquist.
    pub pvdf_highpass: f32,
    /// Lower end of the film channel's electrical range, V.
    pub pvdf_rail_low: f32,
    /// Upper end of the film channel's electrical range, V.
    pub pvdf_rail_high: f32,
    /// A film reading within this of a rail is a rail fault, V, ≥ 0.
    pub pvdf_rail_margin: f32,
    /// The conditioned rate signal's limit, ±V, > 0.
    pub pvdf_rate_limit: f32,
    /// Saturation of u, V, > 0.
    pub output_limit: f32,
    /// The |u| that gives 100 % duty, V, > 0.
    pub output_full_scale: f32,
    /// Dead-zone compensation; `None`: PWM (none).
    pub output_dead_zone: Option<DeadZoneSetup>,
    /// Watchdog, sample periods between updates; 0 off, otherwise ≥ 2.
    pub watchdog_periods: u32,
    /// PVDF open-circuit test: force rate above which the film must answer, N/s, > 0.
    pub open_force_rate: f32,
    /// … the film is flat below this fraction of the implied rate, in [0, 1) …
    pub open_ratio: f32,
    /// … for this many consecutive samples, ≥ 1.
    pub open_samples: u32,
}

impl Default for ControllerSetup {
    /// The fields of [`ControllerConfig::thesis_test1`] (what a device without a
    /// [`Command::ConfigureController`] runs).
    fn default() -> Self {
        Self::from_config(&ControllerConfig::thesis_test1())
    }
}

impl ControllerSetup {
    /// The fields of `c` this message carries.
    pub fn from_config(c: &ControllerConfig) -> Self {
        Self {
            rate_source: c.rate_source.into(),
            derivative_lowpass: c.derivative_lowpass.map(|f| f.0),
            setpoint_ramp: c.setpoint_ramp,
            bumpless_time: c.bumpless_time.0,
            gauge_tare: c.gauge.tare.0,
            gauge_rail_low: c.gauge.rail_low.0,
            gauge_rail_high: c.gauge.rail_high.0,
            gauge_rail_margin: c.gauge.rail_margin.0,
            pvdf_offset: c.pvdf.offset.0,
            pvdf_gain: c.pvdf.gain,
            pvdf_lowpass: c.pvdf.lowpass.map(|f| f.0),
            pvdf_highpass: c.pvdf.highpass.0,
            pvdf_rail_low: c.pvdf.rail_low.0,
            pvdf_rail_high: c.pvdf.rail_high.0,
            pvdf_rail_margin: c.pvdf.rail_margin.0,
            pvdf_rate_limit: c.pvdf.rate_limit.0,
            output_limit: c.output.limit.0,
            output_full_scale: c.output.full_scale.0,
            output_dead_zone: c.output.dead_zone.map(|d| DeadZoneSetup {
                width: d.width.0,
                band: d.band.0,
            }),
            watchdog_periods: c.supervisor.watchdog_periods,
            open_force_rate: c.supervisor.open_force_rate,
            open_ratio: c.supervisor.open_ratio,
            open_samples: c.supervisor.open_samples,
        }
    }

    /// `base` with this message's fields replaced (the [`Setup`]'s fields kept).
    pub fn apply(&self, base: ControllerConfig) -> ControllerConfig {
        ControllerConfig {
            rate_source: self.rate_source.into(),
            derivative_lowpass: self.derivative_lowpass.map(Hertz),
            setpoint_ramp: self.setpoint_ramp,
            bumpless_time: Seconds(self.bumpless_time),
            gauge: GaugeConfig {
                tare: Volts(self.gauge_tare),
                rail_low: Volts(self.gauge_rail_low),
                rail_high: Volts(self.gauge_rail_high),
                rail_margin: Volts(self.gauge_rail_margin),
                ..base.gauge
            },
            pvdf: PvdfConfig {
                offset: Volts(self.pvdf_offset),
                gain: self.pvdf_gain,
                lowpass: self.pvdf_lowpass.map(Hertz),
                highpass: Hertz(self.pvdf_highpass),
                rail_low: Volts(self.pvdf_rail_low),
                rail_high: Volts(self.pvdf_rail_high),
                rail_margin: Volts(self.pvdf_rail_margin),
                rate_limit: Volts(self.pvdf_rate_limit),
            },
            output: OutputConfig {
                limit: Volts(self.output_limit),
                full_scale: Volts(self.output_full_scale),
                dead_zone: self.output_dead_zone.map(|d| DeadZone {
                    width: Volts(d.width),
                    band: Volts(d.band),
                }),
            },
            supervisor: SupervisorConfig {
                watchdog_periods: self.watchdog_periods,
                open_force_rate: self.open_force_rate,
                open_ratio: self.open_ratio,
                open_samples: self.open_samples,
                ..base.supervisor
            },
            ..base
        }
    }

    /// The whole firmware configuration of `setup` and this message.
    pub fn controller_config(&self, setup: &Setup) -> ControllerConfig {
        self.apply(setup.controller_config())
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

/// Film samples a [`Burst`] can carry: one control period's at the detector's rate (10 at the
/// defaults: a 1 kHz controller, a 10 kHz detector).
pub const MAX_BURST: usize = 10;

/// One control sample with the film's samples since the last one, at the slip detector's rate
/// ([`Command::Burst`]): what the image's slip detector and grasp sequencer run on.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Burst {
    /// The control sample (the sequencer's readings).
    pub sample: Sample,
    /// Film samples in `film`: the device's samples per control period ([`SlipSetup`]), or 0 in
    /// the first burst after a configuration (no film precedes the first control sample).
    pub count: u8,
    /// PVDF buffer output (normal + shear channel), V, oldest first; `film[count..]` unused.
    pub film: [f32; MAX_BURST],
    /// Bit `j`: film sample `j` follows a bridge edge (the PWM timer's edge flag), so the
    /// detector blanks it.
    pub blank: u16,
}

impl Burst {
    /// A burst of `film` (at most [`MAX_BURST`] samples; more are refused as `None`) with the
    /// blank flags `blank`, beside the control sample `sample`.
    pub fn new(sample: Sample, film: &[f32], blank: &[bool]) -> Option<Self> {
        if film.len() > MAX_BURST || blank.len() != film.len() {
            return None;
        }
        let mut b = Self {
            sample,
            count: film.len() as u8,
            film: [0.0; MAX_BURST],
            blank: 0,
        };
        b.film[..film.len()].copy_from_slice(film);
        for (j, &x) in blank.iter().enumerate() {
            if x {
                b.blank |= 1 << j;
            }
        }
        Some(b)
    }
}

/// The slip detector and reflex of the grasp mode ([`Command::ConfigureSlip`]): the firmware's
/// [`SlipDetectorConfig`] and [`ReflexConfig`] field by field.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlipSetup {
    /// Whether the detector reports slips (off: it runs unarmed, and the reflex never acts).
    pub detection: bool,
    /// Detector sample period, s; the controller's period must be a whole multiple of it, at
    /// most [`MAX_BURST`] times.
    pub sample_period: f32,
    /// Lower band edge, Hz.
    pub band_low: f32,
    /// Upper band edge, Hz.
    pub band_high: f32,
    /// Energy smoothing, s.
    pub energy_time: f32,
    /// Baseline time constant, s.
    pub baseline_time: f32,
    /// Least baseline energy, V².
    pub floor: f32,
    /// CUSUM allowance.
    pub drift: f32,
    /// CUSUM threshold.
    pub threshold: f32,
    /// Quiet time after arming, setpoint changes and detections, s.
    pub suppress_time: f32,
    /// The reflex raises the target on slip.
    pub reflex: bool,
    /// Reflex multiplier of the target.
    pub reflex_factor: f32,
    /// Reflex step, N.
    pub reflex_step: f32,
    /// Reflex refractory time, s.
    pub reflex_refractory: f32,
}

impl Default for SlipSetup {
    fn default() -> Self {
        Self::from_configs(
            true,
            &SlipDetectorConfig::default(),
            &ReflexConfig::default(),
        )
    }
}

impl SlipSetup {
    /// The setup of these configurations.
    pub fn from_configs(detection: bool, d: &SlipDetectorConfig, r: &ReflexConfig) -> Self {
        Self {
            detection,
            sample_period: d.sample_period.0,
            band_low: d.band_low.0,
            band_high: d.band_high.0,
            energy_time: d.energy_time.0,
            baseline_time: d.baseline_time.0,
            floor: d.floor,
            drift: d.drift,
            threshold: d.threshold,
            suppress_time: d.suppress_time.0,
            reflex: r.enabled,
            reflex_factor: r.factor,
            reflex_step: r.step.0,
            reflex_refractory: r.refractory.0,
        }
    }

    /// The detector's configuration.
    pub fn detector_config(&self) -> SlipDetectorConfig {
        SlipDetectorConfig {
            sample_period: Seconds(self.sample_period),
            band_low: Hertz(self.band_low),
            band_high: Hertz(self.band_high),
            energy_time: Seconds(self.energy_time),
            baseline_time: Seconds(self.baseline_time),
            floor: self.floor,
            drift: self.drift,
            threshold: self.threshold,
            suppress_time: Seconds(self.suppress_time),
        }
    }

    /// The reflex's configuration.
    pub fn reflex_config(&self) -> ReflexConfig {
        ReflexConfig {
            enabled: self.reflex,
            factor: self.reflex_factor,
            step: Newtons(self.reflex_step),
            refractory: Seconds(self.reflex_refractory),
        }
    }
}

/// The grasp sequencer's settings ([`Command::ConfigureSequencer`]): the firmware's
/// [`GraspConfig`] apart from its controller (set by [`Setup`]) and its reflex (by
/// [`SlipSetup`]). Units and ranges as [`GraspConfig`] documents them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SequencerSetup {
    /// Closing duty during Approach, in (0, 1] (a [`Command::Grasp`]'s own duty overrides it).
    pub approach_duty: f32,
    /// Approach gives up after this long without contact, s.
    pub approach_timeout: f32,
    /// Contact at this force rate, N/s.
    pub contact_force_rate: f32,
    /// Backstop contact force, N.
    pub contact_force: f32,
    /// Rate spikes ignored at the start of Approach, s.
    pub contact_blanking: f32,
    /// Every sample within this of the target, N …
    pub tolerance: f32,
    /// … and the window's mean within this fraction of it …
    pub tolerance_fraction: f32,
    /// … for this long, s, before Hold.
    pub settle_time: f32,
    /// Integral action of ForceControl, V per N·s.
    pub integral_gain: f32,
    /// The integral integrates within this of the target, N.
    pub integral_zone: f32,
    /// Bound on the integral term, V.
    pub integral_limit: f32,
    /// ForceControl gives up after this long without settling, s.
    pub force_timeout: f32,
    /// Hold resumes regulation outside target ± this, N …
    pub hold_band: f32,
    /// … or when its filtered force leaves target ± this fraction of it.
    pub hold_fraction: f32,
    /// Opening duty during Release, in (0, 1].
    pub release_duty: f32,
    /// Release lasts this long, s.
    pub release_time: f32,
}

impl Default for SequencerSetup {
    fn default() -> Self {
        Self::from_config(&GraspConfig::default())
    }
}

impl SequencerSetup {
    /// The sequencer's settings of `c`.
    pub fn from_config(c: &GraspConfig) -> Self {
        Self {
            approach_duty: c.approach_duty,
            approach_timeout: c.approach_timeout.0,
            contact_force_rate: c.contact_force_rate,
            contact_force: c.contact_force.0,
            contact_blanking: c.contact_blanking.0,
            tolerance: c.tolerance.0,
            tolerance_fraction: c.tolerance_fraction,
            settle_time: c.settle_time.0,
            integral_gain: c.integral_gain,
            integral_zone: c.integral_zone.0,
            integral_limit: c.integral_limit.0,
            force_timeout: c.force_timeout.0,
            hold_band: c.hold_band.0,
            hold_fraction: c.hold_fraction,
            release_duty: c.release_duty,
            release_time: c.release_time.0,
        }
    }

    /// The sequencer's configuration: these settings around `controller` and `reflex`.
    pub fn grasp_config(&self, controller: ControllerConfig, reflex: ReflexConfig) -> GraspConfig {
        GraspConfig {
            controller,
            approach_duty: self.approach_duty,
            approach_timeout: Seconds(self.approach_timeout),
            contact_force_rate: self.contact_force_rate,
            contact_force: Newtons(self.contact_force),
            contact_blanking: Seconds(self.contact_blanking),
            tolerance: Newtons(self.tolerance),
            tolerance_fraction: self.tolerance_fraction,
            settle_time: Seconds(self.settle_time),
            integral_gain: self.integral_gain,
            integral_zone: Newtons(self.integral_zone),
            integral_limit: Volts(self.integral_limit),
            force_timeout: Seconds(self.force_timeout),
            hold_band: Newtons(self.hold_band),
            hold_fraction: self.hold_fraction,
            release_duty: self.release_duty,
            release_time: Seconds(self.release_time),
            reflex,
        }
    }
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
    /// Grasp mode, while the sequencer is idle (Open or Stopped): the slip detector and the
    /// reflex (appended, as every command below: earlier indices unchanged). Refused with the
    /// parameter the firmware rejects, `slip.sample_period` when the controller's period is not
    /// a whole multiple of the detector's (at most [`MAX_BURST`] times).
    ConfigureSlip(SlipSetup),
    /// Grasp mode: lift (Romano's LiftAndHold, the reflex armed); from ForceControl or Hold,
    /// refused as [`Refusal::WrongPhase`] otherwise.
    Lift,
    /// Grasp mode: put the object down (from Lift; [`Refusal::WrongPhase`] otherwise).
    Place,
    /// Grasp mode, processor in the loop: the film's samples since the last control sample run
    /// through the slip detector, then the sequencer on the control sample with its verdict;
    /// answered by [`Reply::SlipDrive`]. A wrong count is refused as [`Refusal::BurstCount`].
    Burst(Burst),
    /// Ask for the measured cost of the slip detector ([`Reply::SlipBudget`]).
    SlipBudget,
    /// The grasp sequencer's own settings (the gripper file's `[controller.grasp]`), kept
    /// across later [`Command::Configure`]s. Grasp mode, while the sequencer is idle (Open or
    /// Stopped); refused with the parameter the firmware rejects.
    ConfigureSequencer(SequencerSetup),
    /// The rest of the controller's configuration (the gripper file's `[controller]` beyond
    /// [`Setup`]: filters, rails, output stage, supervisor), validated by the firmware's
    /// [`ControllerConfig::validate`] together with the present [`Setup`]'s fields and refused
    /// with the parameter it rejects. Kept across later [`Command::Configure`]s, like
    /// [`Command::ConfigureSequencer`] (a `Configure` the kept settings do not fit, e.g. a sample
    /// period whose Nyquist rate is below a kept corner, is refused naming the corner); its
    /// gauge tare is the one a `Configure` restores (a [`Command::Tare`]'s lasts until the next
    /// `Configure`, as before). Either mode: in grasp mode only while the sequencer is idle
    /// (Open or Stopped), refused as [`Refusal::Busy`] otherwise; in force mode refused while a
    /// fault is latched ([`Refusal::Faulted`]). It rebuilds the controller (filters empty; a
    /// force-mode setpoint is kept, preset without a ramp).
    ConfigureController(ControllerSetup),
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
    /// [`Command::ConfigureSlip`].
    ConfigureSlip,
    /// [`Command::Lift`].
    Lift,
    /// [`Command::Place`].
    Place,
    /// [`Command::Burst`].
    Burst,
    /// [`Command::SlipBudget`].
    SlipBudget,
    /// [`Command::ConfigureSequencer`].
    ConfigureSequencer,
    /// [`Command::ConfigureController`].
    ConfigureController,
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
            Command::ConfigureSlip(_) => CommandKind::ConfigureSlip,
            Command::Lift => CommandKind::Lift,
            Command::Place => CommandKind::Place,
            Command::Burst(_) => CommandKind::Burst,
            Command::SlipBudget => CommandKind::SlipBudget,
            Command::ConfigureSequencer(_) => CommandKind::ConfigureSequencer,
            Command::ConfigureController(_) => CommandKind::ConfigureController,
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
    /// A [`Command::Burst`] with another number of film samples than the device's per control
    /// period (appended: earlier indices unchanged).
    BurstCount {
        /// Film samples the burst carried.
        got: u8,
        /// Film samples per control period the device expects (0: the controller's period is
        /// no whole multiple of the detector's).
        expected: u8,
    },
    /// The grasp sequencer is in another phase than the command needs (its present phase).
    WrongPhase(GraspPhase),
}

impl Refusal {
    /// Parameter names the firmware may reject, indexed by [`Refusal::Invalid`].
    pub const PARAMETERS: [&'static str; 63] = [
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
        // Appended: the slip detector and reflex ([`Command::ConfigureSlip`]).
        "slip.sample_period",
        "slip.band_low",
        "slip.band_high",
        "slip.band_low..slip.band_high",
        "slip.energy_time",
        "slip.baseline_time",
        "slip.floor",
        "slip.drift",
        "slip.threshold",
        "slip.suppress_time",
        "reflex.factor",
        "reflex.step",
        "reflex.refractory",
        // Appended: the sequencer ([`Command::ConfigureSequencer`]).
        "approach_timeout",
        "contact_force_rate",
        "contact_force",
        "contact_blanking",
        "tolerance",
        "tolerance_fraction",
        "settle_time",
        "integral_gain",
        "integral_zone",
        "integral_limit",
        "force_timeout",
        "hold_band",
        "hold_fraction",
        "release_duty",
        "release_time",
        // Appended: the rest of the controller ([`Command::ConfigureController`]).
        "setpoint_ramp",
        "bumpless_time",
        "gauge.tare",
        "gauge.rail_low",
        "gauge.rail_high",
        "gauge.rail_margin",
        "gauge.rails",
        "pvdf.offset",
        "pvdf.gain",
        "pvdf.lowpass",
        "pvdf.rail_low",
        "pvdf.rail_high",
        "pvdf.rail_margin",
        "pvdf.rails",
        "pvdf.rate_limit",
        "output.limit",
        "output.full_scale",
        "output.dead_zone.width",
        "output.dead_zone.band",
        "supervisor.watchdog_periods",
        "supervisor.open_force_rate",
        "supervisor.open_ratio",
        "supervisor.open_samples",
    ];

    /// The index of `name` in [`Refusal::PARAMETERS`] (255: not in it).
    pub fn parameter(name: &str) -> u8 {
        Self::PARAMETERS
            .iter()
            .position(|p| *p == name)
            .map_or(255, |i| i as u8)
    }

    /// The refusal for a firmware [`piezogrip_firmware::Error`].
    pub fn from_error(e: piezogrip_firmware::Error) -> Self {
        use piezogrip_firmware::Error as E;
        let name = match e {
            E::Faulted(f) => return Refusal::Faulted(f.code()),
            E::NonFinite(n) | E::NonPositive(n) | E::Negative(n) | E::Zero(n) => n,
            E::InvertedRange(n) => n,
            E::AboveMaximum { name, .. } | E::BelowMinimum { name, .. } => name,
        };
        Refusal::Invalid(Self::parameter(name))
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
                Refusal::BurstCount { got, expected } => write!(
                    f,
                    "{command:?} refused: `count` {got} film samples, expected {expected} per control sample (the controller's period over the detector's; 0 only in the first burst after a configuration)"
                ),
                Refusal::WrongPhase(p) => write!(
                    f,
                    "{command:?} refused: the grasp sequencer is in {p:?} (Lift from ForceControl or Hold, Place from Lift)"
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
    /// The answer to a [`Command::Burst`] (appended: earlier indices unchanged).
    SlipDrive(SlipDriveOut),
    /// The measured cost of the slip detector and of the control periods that ran it
    /// ([`Command::SlipBudget`]); the meter's unit as in [`Reply::Budget`].
    SlipBudget(SlipBudget),
}

/// The answer to a [`Command::Burst`]: the drive, and what the slip detector did.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlipDriveOut {
    /// The sequencer's output, as for a [`Command::Sample`].
    pub drive: DriveOut,
    /// Bit `j`: film sample `j` of the burst was a slip onset.
    pub onsets: u16,
    /// The setpoint target the detector watches until the next burst, N.
    pub setpoint: f32,
    /// The sequencer holds the object (ForceControl, Hold, Lift, Place): the detector armed if
    /// detection is on.
    pub holding: bool,
    /// Slips the sequencer counted in this grasp.
    pub slip_count: u32,
    /// Extra force the reflex added, N.
    pub extra_force: f32,
}

/// The slip detector's measured cost ([`Reply::SlipBudget`]), in meter ticks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SlipBudget {
    /// Bursts with film samples measured.
    pub bursts: u32,
    /// Film samples run through the detector in them.
    pub samples: u32,
    /// Ticks in the detector, over all bursts (one bracket per burst).
    pub detector_ticks: u64,
    /// Most ticks in one burst's detector.
    pub detector_max: u32,
    /// Ticks in the sequencer's update of those control periods.
    pub update_ticks: u64,
    /// Most ticks in one control period (its detector samples + its update).
    pub period_max: u32,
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
