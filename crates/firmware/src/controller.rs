//! [`ForceController`]: conditioning + law + output stage + supervisor, one `update` per sample.
//!
//! This is the thesis's whole analog loop of Fig. 4 — force-sensor offset (Fig. 13), rate-sensor
//! buffer (Fig. 14), adder (Fig. 6), feedforward gain (Fig. 7), full-wave bridge, comparator and
//! dispatcher (Figs. 8–10) — as one sampled, allocation-free state machine, with the supervisor
//! the analog circuit lacked.
//!
//! Besides the closed loop ([`ForceController::update`]) it offers
//! [`ForceController::update_open_loop`]: the same conditioning and supervision with a given motor
//! voltage instead of the law, for open-loop step tests (§3.1, Fig. 18) and for the grasp
//! sequencer's approach and release moves.

use num_traits::Float;
use piezogrip_units::{Duty, Hertz, Newtons, Seconds, Volts};

use crate::conditioning::{ADDER_VOLTS_PER_NEWTON, Conditioner, GaugeConfig, PvdfConfig};
use crate::error::{Error, at_least, at_most, finite, non_negative, positive};

/// Shortest accepted sample period, s (1 MHz: far past what a Cortex-M4F can run, see the
/// benchmark notes; shorter periods only make the numeric derivative's 1/T overflow sooner).
pub const MIN_SAMPLE_PERIOD: f32 = 1.0e-6;
/// Longest accepted sample period, s (1 Hz: already 100× slower than G(s)'s fastest pole).
pub const MAX_SAMPLE_PERIOD: f32 = 1.0;
use crate::law::{Law, RateSource, SetpointRamp};
use crate::output::{Direction, Dispatcher, MotorCommand, OutputConfig};
use crate::supervisor::{Fault, FaultSet, Supervisor, SupervisorConfig};

/// One sample of the sensors.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorReadings {
    /// Strain-gauge amplifier output at the ADC, V, including the 2.5 V bias (Fig. 13).
    pub strain_gauge: Volts<f32>,
    /// PVDF buffer output (Fig. 14), V ≈ R(s)·F_V of eq. (4); `None` when no film is fitted.
    pub pvdf: Option<Volts<f32>>,
    /// Time of the sample, µs, from any monotonic clock (the watchdog and the grasp timeouts use
    /// differences only).
    pub now_us: u64,
}

impl SensorReadings {
    /// A sample with both channels.
    pub const fn new(strain_gauge: Volts<f32>, pvdf: Option<Volts<f32>>, now_us: u64) -> Self {
        Self {
            strain_gauge,
            pvdf,
            now_us,
        }
    }
}

/// The result of one update: the motor command and the signals behind it.
///
/// Plain data, `Copy`: without the `hal` feature, drive the motor from `duty` and `direction`
/// directly (or [`Output::drive`]). When `fault` is `Some`, `duty` is 0. The signal fields are
/// what the loop computed this sample; after a non-finite reading they may be non-finite too.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output {
    /// PWM duty in [0, 1]; 0 whenever a fault is latched.
    pub duty: Duty<f32>,
    /// Dispatcher direction: `Close` for u > 0, `Open` for u < 0, unchanged at u = 0.
    pub direction: Direction,
    /// The law's output u, V (the motor-input voltage of G(s)), before saturation and dispatch.
    /// In open-loop updates, the commanded voltage.
    pub control: f32,
    /// Conditioned force, N.
    pub force: f32,
    /// Force signal at the adder, V (0.022 V/N × `force`).
    pub force_signal: f32,
    /// Rate signal Ḟ fed to the law, V (film or numeric derivative, per the `rate_source`).
    pub rate: f32,
    /// Active (ramped) setpoint, N.
    pub setpoint: f32,
    /// The latched fault, if any.
    pub fault: Option<Fault>,
}

impl Output {
    /// The motor command alone.
    pub fn drive(&self) -> MotorCommand {
        MotorCommand {
            duty: self.duty,
            direction: self.direction,
        }
    }
}

/// Everything a [`ForceController`] needs. Start from [`ControllerConfig::default`] (the thesis's
/// Test 1 settings at 1 kHz) and override fields.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerConfig {
    /// Controller sample period T, s, in [1 µs, 1 s]. Default 1 ms: 60× faster than the fastest
    /// rise time of Chapter IV (60 ms) and 10× past the 100 rad/s pole of G(s), eq. (3).
    pub sample_period: Seconds<f32>,
    /// Which block diagram. Default [`Law::Fig1`], the thesis's chosen design.
    pub law: Law,
    /// Feedforward gain K, V/V, finite and ≥ 0. Default 300 (§4.1, Test 1).
    pub gain: f32,
    /// Rate feedback gain ℓ, V/V (it multiplies the rate signal in volts), finite; ≥ 0 unless
    /// `allow_negative_rate_gain`. Default 25 (§4.1, Test 1).
    pub rate_gain: f32,
    /// Accept ℓ < 0. §4.1: the damping "can even be used to reduce the friction inherent in the
    /// gripper by changing the sign" — an expert setting that removes damping, so off by default.
    pub allow_negative_rate_gain: bool,
    /// Where Ḟ comes from. Default [`RateSource::Pvdf`].
    pub rate_source: RateSource,
    /// Low-pass corner ahead of the numeric derivative (used by [`RateSource::NumericDerivative`]
    /// and by the PVDF open-circuit test), below Nyquist. Default 100 Hz: 1.6 ms of lag, small
    /// beside a 60 ms rise, but 1/5 of the differentiated noise at Nyquist. `None` differentiates
    /// the raw force.
    pub derivative_lowpass: Option<Hertz<f32>>,
    /// Setpoint ramp limit, N/s, > 0. Default `None`: setpoint steps take effect at once, as in
    /// the thesis's step tests.
    pub setpoint_ramp: Option<f32>,
    /// Bumpless gain changes: after [`ForceController::set_gains`] the step in u decays with this
    /// time constant, s, ≥ 0 (0 = gains take effect abruptly). Default 50 ms.
    pub bumpless_time: Seconds<f32>,
    /// Strain-gauge channel.
    pub gauge: GaugeConfig,
    /// PVDF channel.
    pub pvdf: PvdfConfig,
    /// Output stage.
    pub output: OutputConfig,
    /// Supervisor thresholds.
    pub supervisor: SupervisorConfig,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self::thesis_test1()
    }
}

impl ControllerConfig {
    /// §4.1 Test 1: Fig. 1 law, K = 300, ℓ = 25, film rate, 1 kHz.
    pub fn thesis_test1() -> Self {
        Self {
            sample_period: Seconds(1e-3),
            law: Law::Fig1,
            gain: 300.0,
            rate_gain: 25.0,
            allow_negative_rate_gain: false,
            rate_source: RateSource::Pvdf,
            derivative_lowpass: Some(Hertz(100.0)),
            setpoint_ramp: None,
            bumpless_time: Seconds(0.05),
            gauge: GaugeConfig::default(),
            pvdf: PvdfConfig::default(),
            output: OutputConfig::default(),
            supervisor: SupervisorConfig::default(),
        }
    }

    /// §4.1 Test 2: Fig. 1 law, K = 500, ℓ = 30 (the 60 ms rise time).
    pub fn thesis_test2() -> Self {
        Self {
            gain: 500.0,
            rate_gain: 30.0,
            ..Self::thesis_test1()
        }
    }

    /// The same configuration sampled every `period`. The derivative low-pass corner keeps its
    /// value where the rate allows it; below 250 Hz the default 100 Hz corner would sit at or
    /// above 0.4·f_s (too close to Nyquist), so it is lowered to 0.4·f_s — every sample rate that
    /// [`ControllerConfig::validate`] accepts then has a valid configuration.
    pub fn at_sample_period(mut self, period: Seconds<f32>) -> Self {
        self.sample_period = period;
        if let Some(f) = self.derivative_lowpass {
            let limit = 0.4 / period.0;
            if period.0 > 0.0 && f.0 > limit {
                self.derivative_lowpass = Some(Hertz(limit));
            }
        }
        self
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), Error> {
        let t = positive("sample_period", self.sample_period.0)?;
        at_least("sample_period", t, MIN_SAMPLE_PERIOD)?;
        at_most("sample_period", t, MAX_SAMPLE_PERIOD)?;
        validate_gains(self.gain, self.rate_gain, self.allow_negative_rate_gain)?;
        if let Some(f) = self.derivative_lowpass {
            crate::conditioning::validate_corner("derivative_lowpass", f, self.sample_period)?;
        }
        if let Some(r) = self.setpoint_ramp {
            positive("setpoint_ramp", r)?;
        }
        non_negative("bumpless_time", self.bumpless_time.0)?;
        self.gauge.validate()?;
        self.pvdf.validate(Seconds(t))?;
        self.output.validate()?;
        self.supervisor.validate()
    }
}

fn validate_gains(gain: f32, rate_gain: f32, allow_negative_rate_gain: bool) -> Result<(), Error> {
    non_negative("gain", gain)?;
    if allow_negative_rate_gain {
        finite("rate_gain", rate_gain)?;
    } else {
        non_negative("rate_gain", rate_gain)?;
    }
    Ok(())
}

/// The sampled force controller. See the [crate docs](crate) for the signal conventions.
#[derive(Clone, Copy, Debug)]
pub struct ForceController {
    config: ControllerConfig,
    conditioner: Conditioner,
    ramp: SetpointRamp,
    dispatcher: Dispatcher,
    supervisor: Supervisor,
    /// Upper setpoint clamp, N (the supervisor's force limit).
    setpoint_max: f32,
    /// Bumpless offset added to u, V, and its per-sample decay.
    bump: f32,
    bump_decay: f32,
    /// Last adder signals (r, F, Ḟ), V: gain changes are made bumpless against them.
    last_reference: f32,
    last_force: f32,
    last_rate: f32,
    last_gauge: f32,
}

impl ForceController {
    /// Validates `config` and builds the controller at rest: setpoint 0 N, no fault, filters
    /// empty (they prime on the first reading).
    pub fn try_new(config: ControllerConfig) -> Result<Self, Error> {
        config.validate()?;
        let t = config.sample_period;
        let conditioner =
            Conditioner::try_new(&config.gauge, &config.pvdf, config.derivative_lowpass, t)?;
        let step = match config.setpoint_ramp {
            // N/s × V/N × s = V per sample.
            Some(rate) => rate * ADDER_VOLTS_PER_NEWTON * t.0,
            None => f32::INFINITY,
        };
        let bump_decay = if config.bumpless_time.0 > 0.0 {
            Float::exp(-t.0 / config.bumpless_time.0)
        } else {
            0.0
        };
        Ok(Self {
            config,
            conditioner,
            ramp: SetpointRamp::new(0.0, step),
            dispatcher: Dispatcher::try_new(&config.output)?,
            supervisor: Supervisor::try_new(&config.supervisor, t)?,
            setpoint_max: config.supervisor.force_limit.0,
            bump: 0.0,
            bump_decay,
            last_reference: 0.0,
            last_force: 0.0,
            last_rate: 0.0,
            last_gauge: f32::NAN,
        })
    }

    /// One closed-loop sample: condition, run the law, supervise, dispatch.
    #[inline]
    pub fn update(&mut self, readings: SensorReadings) -> Output {
        let reference = self.ramp.advance();
        self.step(readings, reference, None, 0.0)
    }

    /// One closed-loop sample as [`Self::update`], with `bias` (V; NaN gives 0) added to the
    /// law's output before saturation: an outer loop's term, e.g. the grasp sequencer's integral
    /// action. `Output::control` includes it.
    #[inline]
    pub fn update_with_bias(&mut self, readings: SensorReadings, bias: Volts<f32>) -> Output {
        let reference = self.ramp.advance();
        let b = if bias.0.is_nan() { 0.0 } else { bias.0 };
        self.step(readings, reference, None, b)
    }

    /// [`Self::update_with_bias`] for a `bias` (V) known to be finite — the grasp sequencer's
    /// integral — without its NaN test.
    #[inline]
    pub(crate) fn update_with_finite_bias(
        &mut self,
        readings: SensorReadings,
        bias: f32,
    ) -> Output {
        debug_assert!(bias.is_finite(), "bias {bias}");
        let reference = self.ramp.advance();
        self.step(readings, reference, None, bias)
    }

    /// One open-loop sample: condition and supervise as in [`Self::update`], but command the motor
    /// voltage `command` (V, positive closes; NaN gives 0) instead of the law. The setpoint ramp
    /// holds. The supervisor still stops the motor on any fault, the force limit included.
    pub fn update_open_loop(&mut self, readings: SensorReadings, command: Volts<f32>) -> Output {
        let reference = self.ramp.current();
        let u = if command.0.is_nan() { 0.0 } else { command.0 };
        self.step(readings, reference, Some(u), 0.0)
    }

    #[inline]
    fn step(
        &mut self,
        readings: SensorReadings,
        reference: f32,
        command: Option<f32>,
        bias: f32,
    ) -> Output {
        self.last_gauge = readings.strain_gauge.0;
        let c = self
            .conditioner
            .update(readings.strain_gauge, readings.pvdf);
        let uses_film = self.config.rate_source == RateSource::Pvdf;
        let rate = if uses_film {
            c.pvdf_rate.unwrap_or(0.0)
        } else {
            c.derivative_rate
        };
        let control = match command {
            Some(u) => u,
            None => {
                let u = self.config.law.control(
                    self.config.gain,
                    self.config.rate_gain,
                    reference,
                    c.force_signal,
                    rate,
                ) + self.bump
                    + bias;
                self.bump *= self.bump_decay;
                u
            }
        };
        self.last_reference = reference;
        self.last_force = c.force_signal;
        self.last_rate = rate;

        let fault = self.supervisor.check(readings.now_us, &c, uses_film);
        let drive = if fault.is_some() {
            self.dispatcher.off()
        } else {
            let u = self.dispatcher.saturate(control);
            self.dispatcher.dispatch(u)
        };
        Output {
            duty: drive.duty,
            direction: drive.direction,
            control,
            force: c.force,
            force_signal: c.force_signal,
            rate,
            setpoint: reference * (1.0 / ADDER_VOLTS_PER_NEWTON),
            fault,
        }
    }

    /// Sets the force setpoint, N. It is clamped to [0, force limit]; NaN is ignored. With a
    /// `setpoint_ramp` the active setpoint moves toward it at that rate, otherwise it takes effect
    /// at the next update.
    pub fn set_setpoint(&mut self, target: Newtons<f32>) {
        if let Some(v) = self.clamp_setpoint(target) {
            self.ramp.set_target(v);
        }
    }

    /// Sets the force setpoint, N, without a bump in u: the step K·Δr that the new reference
    /// would cause (both laws have ∂u/∂r = K) is cancelled and then decays with `bumpless_time`,
    /// like a gain change. With a `setpoint_ramp` the ramp already makes the change smooth and
    /// this is [`Self::set_setpoint`]; with `bumpless_time` = 0 it is too.
    pub fn set_setpoint_bumpless(&mut self, target: Newtons<f32>) {
        let Some(v) = self.clamp_setpoint(target) else {
            return;
        };
        if self.ramp.max_step().is_infinite() && self.bump_decay > 0.0 {
            let bump = self.bump - self.config.gain * (v - self.ramp.current());
            if bump.is_finite() {
                self.bump = bump;
            }
        }
        self.ramp.set_target(v);
    }

    /// Sets the active setpoint and its target at once, N, bypassing the ramp (clamped as in
    /// [`Self::set_setpoint`]). Use it to start a ramp from the present force.
    pub fn preset_setpoint(&mut self, value: Newtons<f32>) {
        if let Some(v) = self.clamp_setpoint(value) {
            self.ramp.preset(v);
        }
    }

    fn clamp_setpoint(&self, n: Newtons<f32>) -> Option<f32> {
        if n.0.is_nan() {
            None
        } else {
            Some(n.0.max(0.0).min(self.setpoint_max) * ADDER_VOLTS_PER_NEWTON)
        }
    }

    /// The active (ramped) setpoint, N.
    pub fn setpoint(&self) -> Newtons<f32> {
        // `min`: the round trip through volts must not report an ulp above the limit.
        Newtons((self.ramp.current() / ADDER_VOLTS_PER_NEWTON).min(self.setpoint_max))
    }

    /// The setpoint target, N.
    pub fn setpoint_target(&self) -> Newtons<f32> {
        Newtons((self.ramp.target() / ADDER_VOLTS_PER_NEWTON).min(self.setpoint_max))
    }

    /// Whether the active setpoint has reached its target.
    pub fn setpoint_settled(&self) -> bool {
        self.ramp.settled()
    }

    /// Changes the law and gains (validated as in [`ControllerConfig::validate`]) without a bump:
    /// the difference between the old and new law's output on the last sample's signals is added
    /// to u and decays with `bumpless_time`.
    pub fn set_gains(&mut self, law: Law, gain: f32, rate_gain: f32) -> Result<(), Error> {
        validate_gains(gain, rate_gain, self.config.allow_negative_rate_gain)?;
        let (r, f, d) = (self.last_reference, self.last_force, self.last_rate);
        let old = self
            .config
            .law
            .control(self.config.gain, self.config.rate_gain, r, f, d);
        let new = law.control(gain, rate_gain, r, f, d);
        let bump = self.bump + (old - new);
        self.bump = if self.bump_decay > 0.0 && bump.is_finite() {
            bump
        } else {
            0.0
        };
        self.config.law = law;
        self.config.gain = gain;
        self.config.rate_gain = rate_gain;
        Ok(())
    }

    /// Tares the gauge on the last reading: that reading becomes zero force.
    pub fn tare(&mut self) -> Result<(), Error> {
        self.tare_with(Volts(self.last_gauge))
    }

    /// Tares the gauge on `reading` (V at the ADC, e.g. an average of unloaded readings).
    pub fn tare_with(&mut self, reading: Volts<f32>) -> Result<(), Error> {
        self.config.gauge.tare = self.conditioner.tare(reading)?;
        Ok(())
    }

    /// Latches `fault` (motor off from the next update) — e.g. [`Fault::External`] for a host
    /// stop.
    pub fn trip(&mut self, fault: Fault) {
        self.supervisor.raise(fault);
    }

    /// The latched fault.
    pub fn fault(&self) -> Option<Fault> {
        self.supervisor.fault()
    }

    /// Every fault seen since the last reset.
    pub fn faults_seen(&self) -> FaultSet {
        self.supervisor.seen()
    }

    /// The explicit reset: clears the latched faults, restarts the filters (they re-prime on the
    /// next reading), the watchdog and the bumpless offset. Gains, tare and setpoint are kept. If
    /// the cause persists, the next update latches it again.
    pub fn reset(&mut self) {
        self.supervisor.reset();
        self.conditioner.reset();
        self.bump = 0.0;
    }

    /// The configuration in force (gains and tare as last set).
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// The direction the dispatcher last commanded.
    pub fn direction(&self) -> Direction {
        self.dispatcher.direction()
    }
}

/// Something that turns one sample of readings into an [`Output`]: [`ForceController`] and
/// [`Grasp`](crate::Grasp). The `hal` loop and a simulator can drive either.
pub trait Controller {
    /// One sample.
    fn update(&mut self, readings: SensorReadings) -> Output;
    /// Latches a fault raised outside the controller.
    fn trip(&mut self, fault: Fault);
}

impl Controller for ForceController {
    fn update(&mut self, readings: SensorReadings) -> Output {
        ForceController::update(self, readings)
    }
    fn trip(&mut self, fault: Fault) {
        ForceController::trip(self, fault);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gauge volts for `n` newtons with the default 2.5 V bias and 44 mV/N.
    fn gauge(n: f32) -> Volts<f32> {
        Volts(2.5 + 0.044 * n)
    }

    fn ctl(config: ControllerConfig) -> ForceController {
        ForceController::try_new(config).unwrap()
    }

    fn close(a: f32, b: f32, tol: f32) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn thesis_step_first_sample() {
        // Test 1 settings; force at 0.45 N, setpoint 2.7 N, film at rest:
        // u = 300·(2.7·0.022 − 0.45·0.022 − 25·0) = 300·0.0495 = 14.85 V, just inside the
        // 15 V rail: duty 14.85/15 = 0.99, closing.
        let mut c = ctl(ControllerConfig::default());
        c.set_setpoint(Newtons(2.7));
        let out = c.update(SensorReadings::new(gauge(0.45), Some(Volts(0.0)), 0));
        assert!(close(out.control, 14.85, 1e-3), "{}", out.control);
        assert!(close(out.duty.get(), 0.99, 1e-4));
        assert_eq!(out.direction, Direction::Close);
        assert!(close(out.force, 0.45, 1e-4));
        assert!(close(out.setpoint, 2.7, 1e-5));
        assert_eq!(out.fault, None);
    }

    #[test]
    fn film_rate_damps_the_law() {
        // Second sample: the film (HPF primed at 0 on sample 1) reads 2 mV:
        // rate = a·0.002 with a = e^(−2π·0.1·1e-3) = 0.999372 → 1.998744e-3 V.
        // F = 2.6 N → 0.0572 V; u = 300·(0.0594 − 0.0572 − 25·1.998744e-3)
        //   = 300·(0.0022 − 0.0499686) = −14.33058 V → duty 14.33058/15 = 0.955372, opening.
        let mut c = ctl(ControllerConfig::default());
        c.set_setpoint(Newtons(2.7));
        c.update(SensorReadings::new(gauge(2.6), Some(Volts(0.0)), 0));
        let out = c.update(SensorReadings::new(gauge(2.6), Some(Volts(0.002)), 1000));
        assert!(close(out.rate, 1.998_744e-3, 1e-8), "{}", out.rate);
        assert!(close(out.control, -14.330_58, 2e-3), "{}", out.control);
        assert!(close(out.duty.get(), 0.955_372, 2e-4));
        assert_eq!(out.direction, Direction::Open);
    }

    #[test]
    fn fig23_law_through_the_controller() {
        // K = 500, ℓ = 30 in Fig. 23 form at F = 2.0 N, film 1 mV on the second sample:
        // rate = 0.999372·0.001 = 9.99372e-4; u = 500·(0.0594 − 0.044) − 30·9.99372e-4
        //      = 7.7 − 0.0299812 = 7.67002 V.
        let mut c = ctl(ControllerConfig {
            law: Law::Fig23,
            ..ControllerConfig::thesis_test2()
        });
        c.set_setpoint(Newtons(2.7));
        c.update(SensorReadings::new(gauge(2.0), Some(Volts(0.0)), 0));
        let out = c.update(SensorReadings::new(gauge(2.0), Some(Volts(0.001)), 1000));
        assert!(close(out.control, 7.670_02, 2e-3), "{}", out.control);
    }

    #[test]
    fn numeric_derivative_fallback_has_the_film_scale() {
        // No film, no derivative low-pass. Force ramps 0.045 N per 1 ms sample (45 N/s):
        // dF_V/dt = 45·0.022 = 0.99 V/s → rate = 5.5556e-4·0.99 = 5.5e-4 V.
        let mut c = ctl(ControllerConfig {
            rate_source: RateSource::NumericDerivative,
            derivative_lowpass: None,
            ..ControllerConfig::default()
        });
        c.set_setpoint(Newtons(2.7));
        let first = c.update(SensorReadings::new(gauge(1.0), None, 0));
        assert_eq!(first.rate, 0.0);
        assert_eq!(first.fault, None, "no film needed with the fallback");
        let out = c.update(SensorReadings::new(gauge(1.045), None, 1000));
        assert!(close(out.rate, 5.5e-4, 1e-6), "{}", out.rate);
        // u = 300·(0.0594 − 1.045·0.022 − 25·5.5e-4) = 300·(0.0594 − 0.02299 − 0.01375)
        //   = 300·0.02266 = 6.798 V.
        assert!(close(out.control, 6.798, 0.01), "{}", out.control);
    }

    #[test]
    fn missing_film_is_a_fault_when_the_law_needs_it() {
        let mut c = ctl(ControllerConfig::default());
        c.set_setpoint(Newtons(2.7));
        let out = c.update(SensorReadings::new(gauge(1.0), None, 0));
        assert_eq!(out.fault, Some(Fault::PvdfMissing));
        assert_eq!(out.duty.get(), 0.0);
    }

    #[test]
    fn setpoint_is_clamped_and_nan_ignored() {
        let mut c = ctl(ControllerConfig {
            supervisor: SupervisorConfig {
                force_limit: Newtons(10.0),
                ..SupervisorConfig::default()
            },
            ..ControllerConfig::default()
        });
        c.set_setpoint(Newtons(30.0));
        assert!(close(c.setpoint_target().0, 10.0, 1e-5));
        c.set_setpoint(Newtons(-1.0));
        assert_eq!(c.setpoint_target().0, 0.0);
        c.set_setpoint(Newtons(2.7));
        c.set_setpoint(Newtons(f32::NAN));
        assert!(close(c.setpoint_target().0, 2.7, 1e-5));
    }

    #[test]
    fn setpoint_ramp_limits_the_reference() {
        // 100 N/s at 1 kHz: 0.1 N per sample. From 0.45 N toward 2.7 N: 0.55, 0.65, …
        let mut c = ctl(ControllerConfig {
            setpoint_ramp: Some(100.0),
            ..ControllerConfig::default()
        });
        c.preset_setpoint(Newtons(0.45));
        c.set_setpoint(Newtons(2.7));
        let r = |k: u64| SensorReadings::new(gauge(0.45), Some(Volts(0.0)), k * 1000);
        assert!(close(c.update(r(0)).setpoint, 0.55, 1e-4));
        assert!(close(c.update(r(1)).setpoint, 0.65, 1e-4));
        // 2.25 N at 0.1 N per sample: 22.5 → reached on the 23rd sample.
        for k in 2..22 {
            c.update(r(k));
        }
        assert!(!c.setpoint_settled());
        assert!(close(c.update(r(22)).setpoint, 2.7, 1e-5));
        assert!(c.setpoint_settled());
    }

    #[test]
    fn gain_change_is_bumpless() {
        // Steady at F = 2.0 N, r = 2.7 N, film at rest: u = 300·(0.0594 − 0.044) = 4.62 V.
        // Switch to K = 500: without the bump u would jump to 500·0.0154 = 7.7 V.
        let mut c = ctl(ControllerConfig::default());
        c.set_setpoint(Newtons(2.7));
        let r = |k: u64| SensorReadings::new(gauge(2.0), Some(Volts(0.0)), k * 1000);
        let before = c.update(r(0)).control;
        assert!(close(before, 4.62, 1e-3));
        c.set_gains(Law::Fig1, 500.0, 30.0).unwrap();
        let after = c.update(r(1)).control;
        assert!(close(after, 4.62, 1e-3), "{after}");
        // The bump −3.08 V decays by e^(−1 ms/50 ms) = 0.980199 per sample: after 100 more
        // samples u = 7.7 − 3.08·0.980199^100 = 7.7 − 3.08·0.135335 = 7.28317 V.
        let mut u = 0.0;
        for k in 2..102 {
            u = c.update(r(k)).control;
        }
        assert!(close(u, 7.283, 0.01), "{u}");
    }

    #[test]
    fn setpoint_change_can_be_bumpless() {
        // Steady at F = 2.0 N, r = 2.7 N: u = 300·(0.0594 − 0.044) = 4.62 V. A bumpless change
        // to 3.0 N (0.066 V) would step u to 300·(0.066 − 0.044) = 6.6 V; instead u stays at
        // 4.62 V and the −1.98 V offset decays by 0.980199 per sample: after 100 more samples
        // u = 6.6 − 1.98·0.135335 = 6.33204 V.
        let mut c = ctl(ControllerConfig::default());
        c.set_setpoint(Newtons(2.7));
        let r = |k: u64| SensorReadings::new(gauge(2.0), Some(Volts(0.0)), k * 1000);
        assert!(close(c.update(r(0)).control, 4.62, 1e-3));
        c.set_setpoint_bumpless(Newtons(3.0));
        assert!(close(c.update(r(1)).control, 4.62, 1e-3));
        let mut u = 0.0;
        for k in 2..102 {
            u = c.update(r(k)).control;
        }
        assert!(close(u, 6.332, 0.01), "{u}");
        // The plain setter steps: 300·(0.0594 − 0.044) = 4.62 V at once from 6.33 V.
        c.set_setpoint(Newtons(2.7));
        let u = c.update(r(102)).control;
        // Remaining offset after one more decay: −1.98·0.980199^101 = −0.26266 V.
        assert!(close(u, 4.62 - 0.2627, 0.01), "{u}");
    }

    #[test]
    fn abrupt_gain_change_without_bumpless_time() {
        let mut c = ctl(ControllerConfig {
            bumpless_time: Seconds(0.0),
            ..ControllerConfig::default()
        });
        c.set_setpoint(Newtons(2.7));
        let r = |k: u64| SensorReadings::new(gauge(2.0), Some(Volts(0.0)), k * 1000);
        c.update(r(0));
        c.set_gains(Law::Fig1, 500.0, 30.0).unwrap();
        assert!(close(c.update(r(1)).control, 7.7, 1e-3));
    }

    #[test]
    fn bad_gains_are_rejected_by_name() {
        let mut c = ctl(ControllerConfig::default());
        assert_eq!(
            c.set_gains(Law::Fig1, -1.0, 25.0),
            Err(Error::Negative("gain"))
        );
        assert_eq!(
            c.set_gains(Law::Fig1, 300.0, -5.0),
            Err(Error::Negative("rate_gain"))
        );
        assert_eq!(
            c.set_gains(Law::Fig1, f32::NAN, 5.0),
            Err(Error::NonFinite("gain"))
        );
        // The rejected call changed nothing.
        assert_eq!(c.config().gain, 300.0);
        // §4.1's negative ℓ on request.
        let mut c = ctl(ControllerConfig {
            allow_negative_rate_gain: true,
            ..ControllerConfig::default()
        });
        assert_eq!(c.set_gains(Law::Fig1, 300.0, -5.0), Ok(()));
    }

    #[test]
    fn config_errors_name_the_parameter() {
        let cases = [
            (
                ControllerConfig {
                    sample_period: Seconds(0.0),
                    ..ControllerConfig::default()
                },
                Error::NonPositive("sample_period"),
            ),
            (
                ControllerConfig {
                    sample_period: Seconds(f32::NAN),
                    ..ControllerConfig::default()
                },
                Error::NonFinite("sample_period"),
            ),
            (
                ControllerConfig {
                    sample_period: Seconds(-1e-3),
                    ..ControllerConfig::default()
                },
                Error::NonPositive("sample_period"),
            ),
            (
                ControllerConfig {
                    gain: -300.0,
                    ..ControllerConfig::default()
                },
                Error::Negative("gain"),
            ),
            (
                ControllerConfig {
                    rate_gain: -25.0,
                    ..ControllerConfig::default()
                },
                Error::Negative("rate_gain"),
            ),
            (
                ControllerConfig {
                    supervisor: SupervisorConfig {
                        force_limit: Newtons(26.0),
                        ..SupervisorConfig::default()
                    },
                    ..ControllerConfig::default()
                },
                Error::AboveMaximum {
                    name: "supervisor.force_limit",
                    value: 26.0,
                    max: 25.0,
                },
            ),
            (
                ControllerConfig {
                    setpoint_ramp: Some(0.0),
                    ..ControllerConfig::default()
                },
                Error::NonPositive("setpoint_ramp"),
            ),
            (
                ControllerConfig {
                    // Nyquist at 1 kHz is 500 Hz (0.5 / 1e-3 = 499.99997 in f32).
                    derivative_lowpass: Some(Hertz(1000.0)),
                    ..ControllerConfig::default()
                },
                Error::AboveMaximum {
                    name: "derivative_lowpass",
                    value: 1000.0,
                    max: 0.5 / 1e-3_f32,
                },
            ),
            (
                ControllerConfig {
                    sample_period: Seconds(f32::INFINITY),
                    ..ControllerConfig::default()
                },
                Error::NonFinite("sample_period"),
            ),
            (
                ControllerConfig {
                    sample_period: Seconds(1e-9),
                    ..ControllerConfig::default()
                },
                Error::BelowMinimum {
                    name: "sample_period",
                    value: 1e-9,
                    min: 1e-6,
                },
            ),
            (
                ControllerConfig {
                    sample_period: Seconds(2.0),
                    ..ControllerConfig::default()
                },
                Error::AboveMaximum {
                    name: "sample_period",
                    value: 2.0,
                    max: 1.0,
                },
            ),
        ];
        for (config, expected) in cases {
            assert_eq!(config.validate(), Err(expected));
            assert_eq!(ForceController::try_new(config).err(), Some(expected));
        }
        assert_eq!(ControllerConfig::default().validate(), Ok(()));
        assert_eq!(ControllerConfig::thesis_test2().validate(), Ok(()));
    }

    #[test]
    fn tare_uses_the_last_reading() {
        let mut c = ctl(ControllerConfig::default());
        // Unloaded reading 2.522 V → tare 0.022 V; then 2.566 V is 0.044/0.044 = 1 N.
        c.update(SensorReadings::new(Volts(2.522), Some(Volts(0.0)), 0));
        c.tare().unwrap();
        assert!(close(c.config().gauge.tare.0, 0.022, 1e-6));
        let out = c.update(SensorReadings::new(Volts(2.566), Some(Volts(0.0)), 1000));
        assert!(close(out.force, 1.0, 1e-4));
    }

    #[test]
    fn open_loop_update_obeys_the_supervisor() {
        let mut c = ctl(ControllerConfig::default());
        // 7 V open-loop step (Fig. 18a): 7/15 = 0.466667 duty, closing.
        let out = c.update_open_loop(
            SensorReadings::new(gauge(1.0), Some(Volts(0.0)), 0),
            Volts(7.0),
        );
        assert!(close(out.duty.get(), 0.466_667, 1e-6));
        assert_eq!(out.control, 7.0);
        // Past the force limit the motor stops at once, open-loop or not.
        let out = c.update_open_loop(
            SensorReadings::new(gauge(25.5), Some(Volts(0.0)), 1000),
            Volts(7.0),
        );
        assert_eq!(out.fault, Some(Fault::ForceLimit));
        assert_eq!(out.duty.get(), 0.0);
    }

    #[test]
    fn reset_clears_the_latch_and_trip_sets_it() {
        let mut c = ctl(ControllerConfig::default());
        c.set_setpoint(Newtons(2.7));
        let r = |k: u64| SensorReadings::new(gauge(1.0), Some(Volts(0.0)), k * 1000);
        c.trip(Fault::External);
        assert_eq!(c.update(r(0)).fault, Some(Fault::External));
        assert_eq!(c.update(r(1)).duty.get(), 0.0);
        c.reset();
        let out = c.update(r(2));
        assert_eq!(out.fault, None);
        assert!(out.duty.get() > 0.0);
    }
}
