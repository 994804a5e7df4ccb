//! The controller as a pluggable block: the analog PD loops of Figures 1 and 23, an open-loop
//! voltage source, and the firmware's digital controller in the loop.
//!
//! Every plant step the engine calls [`LoopController::control`] with the time, the reference r (V at
//! the adder) and the plant's readings at that instant; the controller returns the [`Control`] to
//! apply during the next step. Analog controllers compute every step (their op-amps are far
//! faster than the 20 µs step); the digital one samples at its own period and holds.

use crate::error::{Error, Result};
use piezogrip_firmware::units::{Newtons, Volts};
use piezogrip_firmware::{ControllerConfig, Direction, ForceController, SensorReadings};
use piezogrip_plant::{Apparatus, Drive, Readings, Reference};
use piezogrip_thesis::LoopKind;

/// What a controller commands for the next step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Control {
    /// The drive applied to the power stage.
    pub drive: Drive,
    /// The control voltage u behind it (feedforward-gain output, or the firmware's law output), V.
    pub u: f64,
}

/// A controller block.
pub trait LoopController {
    /// A short name for tables ("fig1 K=300 ℓ=25").
    fn name(&self) -> String;
    /// The command for the step starting at `time` (s), with reference `reference` (V at the adder)
    /// and the plant's present `readings`.
    fn control(&mut self, time: f64, reference: f64, readings: &Readings) -> Control;
}

/// The analog PD of Figure 1 (`u = K·(r − F − ℓ·Ḟ)`) or Figure 23 (`u = K·(r − F) − ℓ·Ḟ`), with
/// the op-amp rails: the adder (Fig. 6) and each of the two non-inverting stages of gain √K whose
/// product is K (Fig. 7) saturate at ±rail; the Fig. 23 rate summer too.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalogPd {
    kind: LoopKind,
    gain: f64,
    rate_gain: f64,
    stage: f64,
    rail: f64,
}

impl AnalogPd {
    /// A PD loop with feedforward gain K = `gain` and rate gain ℓ = `rate_gain` (V/V), rails from
    /// the apparatus.
    pub fn try_new(
        kind: LoopKind,
        gain: f64,
        rate_gain: f64,
        apparatus: &Apparatus,
    ) -> Result<Self> {
        if !(gain.is_finite() && gain > 0.0 && gain <= 1e5) {
            return Err(Error::InvalidOption {
                parameter: "gain",
                value: gain,
                allowed: "in (0, 1e5] V/V".into(),
            });
        }
        if !(rate_gain.is_finite() && rate_gain.abs() <= 1e6) {
            return Err(Error::InvalidOption {
                parameter: "rate_gain",
                value: rate_gain,
                allowed: "in [-1e6, 1e6] V/V".into(),
            });
        }
        Ok(Self {
            kind,
            gain,
            rate_gain,
            stage: gain.sqrt(),
            rail: apparatus.electronics.op_amp_rail,
        })
    }

    /// u for the signals (all V at the adder).
    #[inline]
    pub fn law(&self, reference: f64, force: f64, rate: f64) -> f64 {
        let r = self.rail;
        match self.kind {
            LoopKind::Fig1 => {
                let e = (reference - force - self.rate_gain * rate).clamp(-r, r);
                ((e * self.stage).clamp(-r, r) * self.stage).clamp(-r, r)
            }
            LoopKind::Fig23 => {
                let e = (reference - force).clamp(-r, r);
                let k = ((e * self.stage).clamp(-r, r) * self.stage).clamp(-r, r);
                (k - self.rate_gain * rate).clamp(-r, r)
            }
        }
    }
}

impl LoopController for AnalogPd {
    fn name(&self) -> String {
        format!("{} K={} ℓ={}", self.kind.name(), self.gain, self.rate_gain)
    }
    #[inline]
    fn control(&mut self, _time: f64, reference: f64, r: &Readings) -> Control {
        let u = self.law(reference, r.force_signal, r.rate_signal);
        Control {
            drive: Drive::Voltage(u),
            u,
        }
    }
}

/// An open-loop voltage source: u(t) from a [`Reference`] profile in volts at the power stage's
/// input (the step tests of Fig. 18, the staircases of Figs. 16–17). The loop's reference is
/// ignored.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenLoop {
    /// The drive voltage u(t), V.
    pub voltage: Reference,
}

impl LoopController for OpenLoop {
    fn name(&self) -> String {
        "open loop".into()
    }
    #[inline]
    fn control(&mut self, time: f64, _reference: f64, _r: &Readings) -> Control {
        let u = self.voltage.value(time);
        Control {
            drive: Drive::Voltage(u),
            u,
        }
    }
}

/// The firmware's [`ForceController`] in the loop (software in the loop).
///
/// Every `sample_period` the adapter samples the gauge amplifier's raw output (with its 2.5 V
/// bias) and the PVDF buffer output, rounds them to `f32`, calls the firmware's `update`, and
/// holds its duty and direction — applied to the H-bridge, latched at each PWM period start —
/// until the next sample.
///
/// **Scale.** The firmware sums its loop in volts at the adder, at
/// [`ADDER_VOLTS_PER_NEWTON`](piezogrip_firmware::ADDER_VOLTS_PER_NEWTON) = 22 mV/N — the scale of
/// the simulated adder (gauge 44 mV/N × offset gain 0.5) — so K and ℓ pass through unchanged:
/// for the same signals the digital law commands the analog law's u. The firmware's gauge
/// channel is given the apparatus's gauge bias and sensitivity, so that it reads the newtons the
/// plant exerts. (The digital bridge command bypasses the power stage's analog input lag, so the
/// firmware loop lacks eq. (3)'s 100 rad/s pole and has its sample-and-hold delay instead.)
#[derive(Debug, Clone)]
pub struct Firmware {
    ctl: ForceController,
    every: u64,
    k: u64,
    held: Control,
    volts_per_newton: f64,
    full_scale: f64,
    last_setpoint: f64,
    fault: Option<piezogrip_firmware::Fault>,
    label: String,
}

/// The firmware's dispatcher output as the power stage's input: `±duty × full scale`.
///
/// The microcontroller takes the analog controller's place ahead of the thesis's power stage
/// (Fig. 4: full-wave bridge, comparator, PWM, dispatcher, H-bridge), as it would by driving the
/// 555's input from a DAC or replacing the 555 by its own PWM: the duty it computes,
/// `|u|/full scale`, and its direction are turned back into that stage's input voltage. The
/// whole power stage — its natural-sampling PWM and the drive-input lag that carries eq. (3)'s
/// 100 rad/s pole — is then the same for the analog and the digital controller, and a sweep over
/// sample rates measures the sampling alone.
pub fn firmware_drive(duty: f32, direction: Direction, full_scale: f64) -> Drive {
    let d = f64::from(duty).clamp(0.0, 1.0);
    let v = d * full_scale;
    Drive::Voltage(if direction == Direction::Close { v } else { -v })
}

impl Firmware {
    /// Wraps a firmware configuration given in the thesis's terms (`config.gain` = K and
    /// `config.rate_gain` = ℓ, both V/V at the 22 mV/N adder). The gauge channel's bias and
    /// sensitivity are taken from the apparatus. The sample period must be a whole number of
    /// plant steps.
    pub fn try_new(
        mut config: ControllerConfig,
        apparatus: &Apparatus,
        initial_reference: f64,
    ) -> Result<Self> {
        let v_per_n = apparatus.adder_volts_per_newton();
        let label = format!(
            "firmware {:?} K={} ℓ={} T={} s",
            config.law, config.gain, config.rate_gain, config.sample_period.0
        );
        config.gauge.bias = Volts(apparatus.gauge.bias as f32);
        config.gauge.sensitivity = apparatus.gauge.sensitivity as f32;
        let dt = apparatus.simulation.dt;
        let t = f64::from(config.sample_period.0);
        let every = (t / dt).round();
        if !(every >= 1.0 && (t / dt - every).abs() < 1e-3) {
            return Err(Error::InvalidOption {
                parameter: "sample_period",
                value: t,
                allowed: format!("a whole multiple of simulation.dt = {dt} s"),
            });
        }
        let mut ctl = ForceController::try_new(config)?;
        let setpoint = initial_reference / v_per_n;
        ctl.preset_setpoint(Newtons(setpoint as f32));
        Ok(Self {
            ctl,
            every: every as u64,
            k: 0,
            held: Control {
                drive: Drive::Voltage(0.0),
                u: 0.0,
            },
            volts_per_newton: v_per_n,
            full_scale: apparatus.power.full_scale,
            last_setpoint: setpoint,
            fault: None,
            label,
        })
    }

    /// The first fault the firmware latched, if any.
    pub fn fault(&self) -> Option<piezogrip_firmware::Fault> {
        self.fault
    }
}

impl LoopController for Firmware {
    fn name(&self) -> String {
        self.label.clone()
    }
    fn control(&mut self, time: f64, reference: f64, r: &Readings) -> Control {
        if self.k.is_multiple_of(self.every) {
            let setpoint = reference / self.volts_per_newton;
            if setpoint != self.last_setpoint {
                self.ctl.set_setpoint(Newtons(setpoint as f32));
                self.last_setpoint = setpoint;
            }
            let now_us = (time * 1e6).round() as u64;
            let out = self.ctl.update(SensorReadings::new(
                Volts(r.gauge_volts as f32),
                Some(Volts(r.rate_signal as f32)),
                now_us,
            ));
            if self.fault.is_none() {
                self.fault = out.fault;
            }
            self.held = Control {
                drive: firmware_drive(out.duty.get(), out.direction, self.full_scale),
                u: f64::from(out.control),
            };
        }
        self.k += 1;
        self.held
    }
}
