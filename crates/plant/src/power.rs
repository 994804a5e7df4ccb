//! Power stages: (a) the continuous amplifier of Fig. 15, (b) the PWM stage of §2.4.
//!
//! **PWM stage (§2.4, Figs. 8–12).** A 555 clock at 200 Hz starts every pulse; a second 555
//! charges its timing capacitor at constant current (transistor Q1) and ends the pulse when the
//! ramp passes the full-wave-rectified input (Fig. 8), so the duty is |u| / 15 V (a full-scale
//! input gives "pulses of nearly 100% duration"). The comparator (Fig. 9) detects the sign of u
//! and the dispatcher (Fig. 10) routes the pulses to one diagonal of the saturating bridge
//! (Fig. 12), which switches the 0–15 V supply across the motor through the manufacturer's 10 Ω
//! series resistor. This is natural sampling with a trailing edge: a pulse ends at the first
//! instant the ramp `15 V · (t − t_k)/T` exceeds |u(t)|.
//!
//! Between pulses the bridge's diagonal is off and the dispatcher's idle line holds both lower
//! transistors saturated: the armature is shorted through them (a drop of
//! [`PowerStage::freewheel_drop`]) and its current may flow either way — one of the two
//! transistors then conducts inverted, or through its flyback diode. So when the motor runs
//! faster than the duty asks, its back-EMF drives a braking current through the short, as it
//! would through an average-voltage (linear) amplifier: the bridge brakes as well as drives, which
//! is what makes eq. (3) a linear model of the PWM drive in both directions. (A freewheel that
//! blocks reverse current lets the motor coast between pulses; with it the simulated
//! proportional loop already limit-cycles at Test 1's K = 300, which Fig. 27a rules out.)
//!
//! **Input lag.** A first-order network of time constant [`PowerStage::input_time_constant`]
//! (10 ms) sits at the power section's input, ahead of either stage. It is eq. (3)'s 100 rad/s
//! pole: the armature's own electrical pole is at ≈ 5000 rad/s ([`crate::motor`]), and eq. (3)
//! was fitted to a loop that needs this lag (§3.1: the last pole from the stability limit
//! K ≈ 500). The thesis does not draw it; 10 kΩ with 1 µF at the full-wave bridge's input would
//! be one such network.
//!
//! **Continuous amplifier (Fig. 15).** A unity-gain power follower from the same supply: the
//! motor sees `clamp(u, ±(15 V − headroom))`. It drives the commutator at the low voltage u
//! itself, which is why the brush film and static friction give it the ≈2 V dead zone of Fig. 16;
//! the PWM's full-voltage pulses break the film and jerk the motor loose (§3.1, Fig. 17).

use crate::apparatus::steps_per;
use crate::error::{Result, check};
use crate::motor::Armature;
use crate::plant::Drive;
use serde::{Deserialize, Serialize};

/// Which power stage drives the motor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PowerStageKind {
    /// The PWM + saturating bridge of §2.4 (the thesis's G(s)).
    Pwm,
    /// The continuous amplifier of Fig. 15 (the one with the dead zone of Fig. 16).
    Linear,
}

impl PowerStageKind {
    /// `"pwm"` or `"linear"`.
    pub fn name(self) -> &'static str {
        match self {
            PowerStageKind::Pwm => "pwm",
            PowerStageKind::Linear => "linear",
        }
    }

    /// Parses `"pwm"` or `"linear"`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "pwm" => Some(PowerStageKind::Pwm),
            "linear" => Some(PowerStageKind::Linear),
            _ => None,
        }
    }
}

/// The power stage's parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PowerStage {
    /// Which stage is fitted. Default [`PowerStageKind::Pwm`] (the G(s) of eq. (3) is measured
    /// with it, §2).
    pub kind: PowerStageKind,
    /// Motor supply, V. Range (0, 30]. Default 15 V: "a regulated 0–15 volt line capable of
    /// supplying 1.5 amps" (§2.4).
    pub supply_voltage: f64,
    /// Resistor in series with the motor, Ω. Range [0, 1000]. Default 10 Ω "supplied by the robot
    /// manufacturer" (§2.4).
    pub series_resistance: f64,
    /// PWM clock, Hz. Range (0, 1e5]. Default 200 Hz (§2.4).
    pub pwm_frequency: f64,
    /// |u| giving 100 % duty, V. Range (0, 30]. Default 15 V: a full-scale input yields "pulses of
    /// nearly 100 % duration" (§2.4).
    pub full_scale: f64,
    /// Voltage lost across the two conducting bridge transistors during a pulse, V. Range [0, 5].
    /// Default 0.4 V (two saturated power BJTs, Fig. 12, ≈0.2 V each).
    pub switch_drop: f64,
    /// Voltage across the freewheeling path between pulses, V, opposing the current whichever
    /// way it flows. Range [0, 5]. Default 0.2 V: the dispatcher's idle line keeps both lower
    /// transistors of the bridge saturated, so the current circulates through two V_ce(sat)
    /// (≈ 0.1 V each at the tens of milliamperes of a held grip).
    pub freewheel_drop: f64,
    /// Voltage the continuous amplifier loses to its supply rail, V. Range [0, 10]. Default 1.0 V
    /// (an emitter-follower output stage, Fig. 15).
    pub linear_headroom: f64,
    /// Time constant of a first-order input network ahead of either stage (an RC at the power
    /// section's input), s. Range [0, 1]. Default 10 ms: eq. (3)'s 100 rad/s pole (module docs).
    /// A digital bridge command ([`crate::Drive::Bridge`]) bypasses it: the firmware drives the
    /// bridge directly.
    pub input_time_constant: f64,
}

impl Default for PowerStage {
    fn default() -> Self {
        Self {
            kind: PowerStageKind::Pwm,
            supply_voltage: 15.0,
            series_resistance: 10.0,
            pwm_frequency: 200.0,
            full_scale: 15.0,
            switch_drop: 0.4,
            freewheel_drop: 0.2,
            linear_headroom: 1.0,
            input_time_constant: 0.01,
        }
    }
}

impl PowerStage {
    /// Checks every field.
    pub fn validate(&self, p: &str) -> Result<()> {
        check::positive(p, "supply_voltage", self.supply_voltage, 30.0, "V")?;
        check::non_negative(p, "series_resistance", self.series_resistance, 1000.0, "Ω")?;
        check::positive(p, "pwm_frequency", self.pwm_frequency, 1e5, "Hz")?;
        check::positive(p, "full_scale", self.full_scale, 30.0, "V")?;
        check::non_negative(p, "switch_drop", self.switch_drop, 5.0, "V")?;
        check::non_negative(p, "freewheel_drop", self.freewheel_drop, 5.0, "V")?;
        check::range(
            p,
            "linear_headroom",
            self.linear_headroom,
            0.0,
            self.supply_voltage,
            false,
            "in [0, supply_voltage) V",
        )?;
        check::non_negative(p, "input_time_constant", self.input_time_constant, 1.0, "s")?;
        check::range(
            p,
            "switch_drop",
            self.switch_drop,
            0.0,
            self.supply_voltage,
            false,
            "in [0, supply_voltage) V",
        )?;
        Ok(())
    }
}

/// What the power stage delivered over one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Conduction {
    /// Armature charge `∫ i dt` over the step, C.
    pub(crate) charge: f64,
    /// `∫ v dt` of the voltage the stage applied across motor + series resistor, V·s.
    pub(crate) volt_time: f64,
    /// How long the bridge conducted (PWM), or `dt·|v|/supply` (continuous amplifier), s.
    pub(crate) on_time: f64,
    /// +1 closing, −1 opening, 0 off.
    pub(crate) direction: i8,
}

/// The power stage in motion: the input network, the modulator (natural sampling with a
/// trailing edge, or the digital duty latched at the start of each period) and the bridge or
/// the follower, driving an [`Armature`].
#[derive(Debug, Clone)]
pub(crate) struct Stage {
    /// Which stage is fitted.
    kind: PowerStageKind,
    /// Voltage across motor + resistor during a pulse (supply − switch drop), V.
    v_on: f64,
    /// Largest output of the continuous amplifier (supply − headroom), V.
    v_linear_max: f64,
    /// Supply voltage, V.
    v_supply: f64,
    /// Drop of the freewheeling path between pulses, V.
    freewheel_drop: f64,
    /// 1 / full-scale input, 1/V.
    inv_full_scale: f64,
    /// `e^{−dt/τ_in}` of the input network, dimensionless (0 without one).
    input_decay: f64,
    /// Steps per PWM period.
    steps_per_pwm: u64,
    /// The PWM period, s (`steps_per_pwm · dt`).
    period: f64,
    /// The integrator step, s.
    dt: f64,
    /// Output of the input network, V.
    u_f: f64,
    /// Step within the PWM period, 0 at a period start.
    pwm_count: u64,
    /// Whether this period's pulse has ended (the trailing edge has passed).
    pulse_ended: bool,
    /// Duty latched at the period start from a [`Drive::Bridge`] command, in [0, 1].
    latched_duty: f64,
    /// Direction latched with it: `true` closes.
    latched_closing: bool,
}

impl Stage {
    /// At rest at the start of a PWM period, for `power` at step `dt` (s).
    pub(crate) fn new(power: &PowerStage, dt: f64) -> Result<Self> {
        let steps_per_pwm = steps_per(
            1.0 / power.pwm_frequency,
            dt,
            "power",
            "pwm_frequency (as its period)",
        )?;
        Ok(Self {
            kind: power.kind,
            v_on: power.supply_voltage - power.switch_drop,
            v_linear_max: power.supply_voltage - power.linear_headroom,
            v_supply: power.supply_voltage,
            freewheel_drop: power.freewheel_drop,
            inv_full_scale: 1.0 / power.full_scale,
            input_decay: if power.input_time_constant > 0.0 {
                (-dt / power.input_time_constant).exp()
            } else {
                0.0
            },
            steps_per_pwm,
            period: steps_per_pwm as f64 * dt,
            dt,
            u_f: 0.0,
            pwm_count: 0,
            pulse_ended: false,
            latched_duty: 0.0,
            latched_closing: true,
        })
    }

    /// Advances one step under `drive`, conducting through `armature` against the back-EMF `e`
    /// (V).
    #[inline]
    pub(crate) fn step(&mut self, drive: Drive, armature: &mut Armature, e: f64) -> Conduction {
        let dt = self.dt;
        let drive = match drive {
            Drive::Voltage(u) => {
                let u = if u.is_nan() { 0.0 } else { u };
                self.u_f = u + (self.u_f - u) * self.input_decay;
                Drive::Voltage(self.u_f)
            }
            d => d,
        };
        let j = self.pwm_count;
        self.pwm_count = if j + 1 == self.steps_per_pwm {
            0
        } else {
            j + 1
        };
        if j == 0 {
            self.pulse_ended = false;
            if let Drive::Bridge { duty, closing } = drive {
                self.latched_duty = if duty.is_nan() {
                    0.0
                } else {
                    duty.clamp(0.0, 1.0)
                };
                self.latched_closing = closing;
            }
        }
        if let (PowerStageKind::Linear, Drive::Voltage(u)) = (self.kind, drive) {
            let v = if u.is_nan() {
                0.0
            } else {
                u.clamp(-self.v_linear_max, self.v_linear_max)
            };
            let charge = armature.conduct(Some(v), dt, e, self.freewheel_drop);
            let direction = if v > 0.0 {
                1
            } else if v < 0.0 {
                -1
            } else {
                0
            };
            return Conduction {
                charge,
                volt_time: v * dt,
                on_time: dt * v.abs() / self.v_supply,
                direction,
            };
        }
        // The modulator: duty |u| / full scale (natural sampling), or the latched command.
        let (duty, closing) = match drive {
            Drive::Voltage(u) => {
                let d = u.abs() * self.inv_full_scale;
                (if d.is_nan() { 0.0 } else { d.min(1.0) }, u > 0.0)
            }
            Drive::Bridge { .. } => (self.latched_duty, self.latched_closing),
        };
        // The trailing edge at duty · period, placed exactly inside the step.
        let local0 = j as f64 * dt;
        let end = duty * self.period;
        let on = if self.pulse_ended || duty == 0.0 {
            0.0
        } else {
            (end - local0).clamp(0.0, dt)
        };
        if on < dt {
            self.pulse_ended = true;
        }
        let v = if closing { self.v_on } else { -self.v_on };
        let mut charge = 0.0;
        if on > 0.0 {
            charge += armature.conduct(Some(v), on, e, self.freewheel_drop);
        }
        if on < dt {
            charge += armature.conduct(None, dt - on, e, self.freewheel_drop);
        }
        let direction = if on > 0.0 {
            if closing { 1 } else { -1 }
        } else {
            0
        };
        Conduction {
            charge,
            volt_time: v * on,
            on_time: on,
            direction,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motor::Motor;
    use proptest::prelude::*;

    /// The bridge's on-time over one PWM period under a constant drive, as a fraction of the
    /// period (no input network, so the modulator sees `drive` itself).
    fn on_fraction(drive: Drive) -> f64 {
        let dt = 2e-5;
        let power = PowerStage {
            input_time_constant: 0.0,
            ..PowerStage::default()
        };
        let mut stage = Stage::new(&power, dt).unwrap();
        let mut armature = Armature::new(&Motor::default(), power.series_resistance, dt);
        let mut on = 0.0;
        for _ in 0..stage.steps_per_pwm {
            let step_on = stage.step(drive, &mut armature, 0.0).on_time;
            assert!(
                (0.0..=dt).contains(&step_on),
                "{step_on} s in a {dt} s step"
            );
            on += step_on;
        }
        on / stage.period
    }

    proptest! {
        #[test]
        fn duty_is_in_unit_interval(u in proptest::num::f64::ANY) {
            // Per step the on-time lies in [0, dt] (checked inside); over the period its sum
            // is at most the period, up to the rounding of adding 250 steps.
            let d = on_fraction(Drive::Voltage(u));
            prop_assert!((0.0..=1.0 + 1e-12).contains(&d), "{u} → {d}");
        }
    }

    #[test]
    fn duty_is_input_over_full_scale() {
        // §2.4: the pulse ends when the ramp 15 V·t/T passes |u|, so the duty is |u| / 15 V.
        for (u, want) in [
            (15.0, 1.0),
            (-7.5, 0.5),
            (3.0, 0.2),
            (40.0, 1.0),
            (0.0, 0.0),
        ] {
            let d = on_fraction(Drive::Voltage(u));
            assert!((d - want).abs() < 1e-12, "u = {u}: {d}");
        }
        assert_eq!(on_fraction(Drive::Voltage(f64::NAN)), 0.0);
        let d = on_fraction(Drive::Bridge {
            duty: 0.3,
            closing: false,
        });
        assert!((d - 0.3).abs() < 1e-12, "{d}");
    }
}
