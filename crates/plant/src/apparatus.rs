//! The apparatus file: every physical parameter of the rig, with the Rhino XR-1 as default.
//!
//! An apparatus is TOML, one table per component, unknown keys rejected:
//!
//! ```
//! use piezogrip_plant::Apparatus;
//! let text = Apparatus::rhino_xr1().to_toml_string();
//! let back = Apparatus::from_toml_str(&text).unwrap();
//! assert_eq!(back, Apparatus::rhino_xr1());
//! let bad = text.replace("jaw_mass = 0.02", "jaw_mass = -0.02");
//! let err = Apparatus::from_toml_str(&bad).unwrap_err().to_string();
//! assert!(err.contains("linkage.jaw_mass"), "{err}");
//! ```
//!
//! Loading validates every field: an error names the field path, the value and the allowed
//! range. The integrator step lives here too ([`SimulationParams`]) because whether it is fine
//! enough depends on the sensor it must resolve.
//!
//! # The Rhino XR-1 defaults, and where they come from
//!
//! Each field documents its unit, typical range and source; this is the map. The linear parts
//! are fixed by eq. (3), `G(s) = 830 (s+5.2) / (s (s+100)(s+50)(s+15))`, read as
//!
//! | factor of G(s) | component | parameters it fixes |
//! |---|---|---|
//! | `100/(s+100)` | power stage's input lag ([`crate::power`]) | `power.input_time_constant` = 10 ms |
//! | `50/(s+50)` | motor with the 10 Ω resistor ([`crate::motor`]) | `motor.rotor_inertia`, `viscous_friction` (given R, L, K_t) |
//! | `1/s` | motor speed → jaw travel through the gear | `gearbox.ratio`, `linkage.output_lever` (chosen) |
//! | `k∞ (s+5.2)/(s+15)` | linkage spring in series with the Zener object ([`crate::linkage`]) | `object.stiffness`, `relaxing_stiffness`, `damping` |
//! | gain | 22 mV/N at the adder ([`crate::electronics`]) | the split above |
//!
//! so that [`Apparatus::linearized`] reproduces eq. (3) to well under 1 % (the simulator's
//! `issue_3_linear_model_matches_g` test). The nonlinear parts come from Chapter II and §3.1:
//! the 2 V dead zone of the continuous amplifier (brush film 1.9 V, break-away friction), the
//! self-locking worm (forward efficiency 0.2, back-driving impossible), 0.2 rad of backlash, the
//! 25 N limit, a 3 mH armature that makes each PWM pulse a full-current pulse (§3.1: the bursts
//! "jerk the motor into action"), and a bridge that brakes as well as drives. One parameter is
//! set from a closed-loop claim: the contact's stiffening (`object.stiffening`, 0.6 /N, a pad a
//! little stiffer-growing than a Hertzian contact), which puts the proportional loop's
//! stability limit near §3.1's K ≈ 500.
//!
//! Not reproduced, by choice: Fig. 18's plateaus (100 mV for 7 V, 30 mV for 2 V). Read as motor
//! stalls they are 0.65 N per volt of drive, which would make the proportional loop stop 19 %
//! short of the setpoint at K = 300 — against §3.1's "the system can track step inputs without
//! steady-state error" and Chapter IV's tests. With the full-current PWM pulses the self-locking
//! drive has no stall below the 25 N clutch ([`crate::gearbox`]).

use crate::electronics::Electronics;
use crate::error::{Error, Result, check};
use crate::gauge::StrainGauge;
use crate::gearbox::Gearbox;
use crate::linkage::{Linkage, Object};
use crate::motor::Motor;
use crate::power::{PowerStage, PowerStageKind};
use crate::pvdf::PvdfSensor;
use crate::shear::ShearParams;
use crate::slip::SlipParams;
use serde::{Deserialize, Serialize};

/// Integration settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationParams {
    /// Fixed integrator step, s. Must give six samples per period of the PVDF's fastest mode
    /// (eq. (4): 150 µs period → ≤ 25 µs). Default 20 µs.
    pub dt: f64,
    /// Rate of the noise clock, Hz: sensor noise is drawn at this rate and held, so that halving
    /// `dt` keeps the noise record (a whole number of steps per sample is required). Default
    /// 10 kHz.
    pub noise_rate: f64,
    /// Interval between recorded trace rows, s (a whole number of steps). Default 0.1 ms.
    pub record_interval: f64,
}

impl Default for SimulationParams {
    fn default() -> Self {
        Self {
            dt: 2.0e-5,
            noise_rate: 1.0e4,
            record_interval: 1.0e-4,
        }
    }
}

/// The finest integrator step accepted, s.
pub const MIN_DT: f64 = 1e-7;
/// The smallest force signal at the adder accepted, V/N.
pub const MIN_ADDER_VOLTS_PER_NEWTON: f64 = 1e-6;
/// The smallest clutch limit accepted, N.
pub const MIN_FORCE_LIMIT: f64 = 1e-3;
/// The smallest PVDF rate sensitivity accepted, V·s/N.
pub const MIN_RATE_VOLT_SECONDS_PER_NEWTON: f64 = 1e-12;
/// The shortest PVDF network time constant accepted (when there is a capacitance), s.
pub const MIN_RC: f64 = 1e-12;

/// `period / dt` when it is a whole number (within 1e-6), else an error for `name`.
pub(crate) fn steps_per(period: f64, dt: f64, p: &str, name: &str) -> Result<u64> {
    let k = period / dt;
    let r = k.round();
    if r >= 1.0 && (k - r).abs() <= 1e-6 * r {
        Ok(r as u64)
    } else {
        Err(Error::OutOfRange {
            parameter: format!("{p}.{name}"),
            value: period,
            allowed: format!("a whole multiple of simulation.dt = {dt} s"),
        })
    }
}

/// The whole rig.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Apparatus {
    /// Free text: where this apparatus comes from.
    pub name: String,
    /// Adder, gain stages, offset circuit (Figs. 6, 7, 13).
    pub electronics: Electronics,
    /// Power stage (Figs. 8–12, 15).
    pub power: PowerStage,
    /// DC motor.
    pub motor: Motor,
    /// Gearbox.
    pub gearbox: Gearbox,
    /// Linkage, finger compliance, jaw.
    pub linkage: Linkage,
    /// The object between the fingers.
    pub object: Object,
    /// Strain gauge.
    pub gauge: StrainGauge,
    /// PVDF sensor.
    pub pvdf: PvdfSensor,
    /// Integration settings.
    pub simulation: SimulationParams,
    /// The held object's friction contact (optional section; defaults when absent).
    #[serde(default)]
    pub slip: SlipParams,
    /// The film's shear channel (optional section; defaults when absent).
    #[serde(default)]
    pub shear: ShearParams,
}

impl Default for Apparatus {
    fn default() -> Self {
        Self::rhino_xr1()
    }
}

impl Apparatus {
    /// The thesis's rig: the instrumented Rhino XR-1 hand with the PWM stage of §2.4. Every
    /// default is documented at its field with its source.
    pub fn rhino_xr1() -> Self {
        Self {
            name: "Rhino XR-1 gripper with TP 4010 gauge and PVDF film (thesis, Ch. II-III)".into(),
            electronics: Electronics::default(),
            power: PowerStage::default(),
            motor: Motor::default(),
            gearbox: Gearbox::default(),
            linkage: Linkage::default(),
            object: Object::default(),
            gauge: StrainGauge::default(),
            pvdf: PvdfSensor::default(),
            simulation: SimulationParams::default(),
            slip: SlipParams::default(),
            shear: ShearParams::default(),
        }
    }

    /// The same rig with every nonlinearity switched off, as eq. (3) assumes (§3.1): continuous
    /// amplifier with no headroom, no brush film, no friction, no backlash, the load carried by
    /// the gear (not reflected to the motor), a linear (non-stiffening) contact, no force limit,
    /// no noise or drift. The power stage's input lag stays: it is linear, and eq. (3)'s 100 rad/s
    /// pole. Its response is G(s) up to the far-away poles of the armature (≈ 5000 rad/s), the
    /// jaw (≈ 3 kHz), the gauge (1 kHz) and the film.
    pub fn linearized(&self) -> Self {
        let mut a = self.clone();
        a.name = format!("{} — linearized (eq. (3) assumptions)", self.name);
        a.power.kind = PowerStageKind::Linear;
        a.power.linear_headroom = 0.0;
        a.power.switch_drop = 0.0;
        a.power.freewheel_drop = 0.0;
        a.motor.brush_drop = 0.0;
        a.gearbox.coulomb_torque = 0.0;
        a.gearbox.static_torque = 0.0;
        a.gearbox.backlash = 0.0;
        a.gearbox.load_on_motor = false;
        a.linkage.jaw_coulomb = 0.0;
        a.linkage.force_limit = 1000.0;
        a.object.stiffening = 0.0;
        a.gauge.noise_rms = 0.0;
        a.pvdf.noise_rms = 0.0;
        a.pvdf.surface_mode_gain = 0.0;
        a.pvdf.temperature_rate = 0.0;
        a.pvdf.charge_drift = 0.0;
        a
    }

    /// The same rig with the given power stage.
    pub fn with_power_stage(&self, kind: PowerStageKind) -> Self {
        let mut a = self.clone();
        a.power.kind = kind;
        a
    }

    /// Jaw-tip travel per motor radian, m/rad: output lever / gear ratio.
    pub fn transmission(&self) -> f64 {
        self.linkage.output_lever / self.gearbox.ratio
    }

    /// The force signal at the adder per newton, V/N: gauge factor × offset gain (22 mV/N).
    pub fn adder_volts_per_newton(&self) -> f64 {
        self.gauge.sensitivity * self.electronics.offset_gain
    }

    /// Plant steps per controller sample at `rate` Hz: the sample period must be a whole number
    /// (≥ 1) of `simulation.dt` (a controller that samples between plant steps would see
    /// stale readings). The error names the rate, the step and the two nearest rates that fit.
    pub fn steps_per_sample(&self, rate: f64) -> Result<u64> {
        let dt = self.simulation.dt;
        let steps = 1.0 / (rate * dt);
        if rate.is_finite() && rate > 0.0 && steps >= 1.0 && (steps - steps.round()).abs() < 1e-6 {
            return Ok(steps.round() as u64);
        }
        // Rates to the millihertz, not to the last bit.
        let hz = |r: f64| (r * 1e3).round() / 1e3;
        let nearest = if steps.is_finite() && steps >= 1.0 {
            let (a, b) = (steps.floor().max(1.0), steps.ceil());
            format!(
                "; the nearest are {} and {} Hz",
                hz(1.0 / (b * dt)),
                hz(1.0 / (a * dt))
            )
        } else {
            String::new()
        };
        Err(Error::OutOfRange {
            parameter: "sample rate (Hz)".into(),
            value: rate,
            allowed: format!(
                "a rate whose period is a whole number of the simulator's {dt} s steps, at most \
                 {} Hz{nearest}",
                hz(1.0 / dt)
            ),
        })
    }

    /// Checks every field and the step against the fastest modes.
    pub fn validate(&self) -> Result<()> {
        self.electronics.validate("electronics")?;
        self.power.validate("power")?;
        self.motor.validate("motor")?;
        self.gearbox.validate("gearbox")?;
        self.linkage.validate("linkage")?;
        self.object.validate("object")?;
        self.gauge.validate("gauge")?;
        self.pvdf.validate("pvdf")?;
        self.validate_derived()?;
        self.slip.validate("slip")?;
        self.shear.validate("shear")?;
        let s = &self.simulation;
        check::positive("simulation", "noise_rate", s.noise_rate, 1e7, "Hz")?;
        check::positive(
            "simulation",
            "record_interval",
            s.record_interval,
            10.0,
            "s",
        )?;
        let (max, mode) = self.pvdf.max_step();
        if s.dt > max {
            return Err(Error::StepTooCoarse {
                dt: s.dt,
                max,
                mode,
            });
        }
        // The jaw on the linkage spring is integrated explicitly (symplectic Euler); the contact
        // is stiffest at the force limit.
        let o = &self.object;
        let contact =
            (o.stiffness + o.relaxing_stiffness) * (1.0 + o.stiffening * self.linkage.force_limit);
        let w_jaw = ((self.linkage.stiffness + contact) / self.linkage.jaw_mass).sqrt();
        let max_jaw = 0.5 / w_jaw;
        if s.dt > max_jaw {
            return Err(Error::StepTooCoarse {
                dt: s.dt,
                max: max_jaw,
                mode: "jaw on the linkage compliance",
            });
        }
        steps_per(
            1.0 / s.noise_rate,
            s.dt,
            "simulation",
            "noise_rate (as its period)",
        )?;
        steps_per(s.record_interval, s.dt, "simulation", "record_interval")?;
        let pwm_period = 1.0 / self.power.pwm_frequency;
        if pwm_period < 20.0 * s.dt {
            return Err(Error::OutOfRange {
                parameter: "power.pwm_frequency".into(),
                value: self.power.pwm_frequency,
                allowed: format!("at most 1/(20·dt) = {} Hz", 1.0 / (20.0 * s.dt)),
            });
        }
        Ok(())
    }

    /// The derived quantities a simulation needs, each reported on the field that sets it: a
    /// step that a run can afford, and gains that do not vanish into rounding (issue 16).
    fn validate_derived(&self) -> Result<()> {
        // The step: below 0.1 µs a simulated second costs more than 10⁷ steps (≈ 1 s of CPU
        // per simulated second at the 50 ns a step takes); the default is 20 µs.
        check::range(
            "simulation",
            "dt",
            self.simulation.dt,
            MIN_DT,
            1e-3,
            false,
            &format!(
                "in [{MIN_DT}, 1e-3] s (a finer step needs over 10⁷ steps per simulated second)"
            ),
        )?;
        // The force signal at the adder: below 1 µV/N a newton is lost under any op-amp's input
        // offset, and the force loop is open in effect.
        let per_newton = self.adder_volts_per_newton();
        if per_newton < MIN_ADDER_VOLTS_PER_NEWTON {
            return Err(Error::OutOfRange {
                parameter: "gauge.sensitivity".into(),
                value: self.gauge.sensitivity,
                allowed: format!(
                    "at least {} V/N (the force signal at the adder, gauge.sensitivity × \
                     electronics.offset_gain = {per_newton:e} V/N, must be ≥ {MIN_ADDER_VOLTS_PER_NEWTON} V/N)",
                    MIN_ADDER_VOLTS_PER_NEWTON / self.electronics.offset_gain
                ),
            });
        }
        // The clutch must carry more than the jaw's own pivot friction, or the drive can never
        // move the jaw; and at least a millinewton.
        let l = &self.linkage;
        let min_limit = MIN_FORCE_LIMIT.max(l.jaw_coulomb);
        if l.force_limit <= min_limit {
            return Err(Error::OutOfRange {
                parameter: "linkage.force_limit".into(),
                value: l.force_limit,
                allowed: format!(
                    "in ({min_limit}, 1000] N (above {MIN_FORCE_LIMIT} N and above linkage.jaw_coulomb = {} N, \
                     or the drive cannot move the jaw)",
                    l.jaw_coulomb
                ),
            });
        }
        // The PVDF's rate sensitivity G_b·R·d (volts per N/s) and its network's time constant
        // R·C: below 10⁻¹² V·s/N the rate signal rounds away beside the force signal; an RC pole
        // above 10¹² rad/s cannot be discretized at any step (its coefficients leave the
        // normal range of f64).
        let p = &self.pvdf;
        let rate_gain = (p.buffer_gain * p.input_resistance * p.charge_sensitivity).abs();
        if rate_gain < MIN_RATE_VOLT_SECONDS_PER_NEWTON {
            return Err(Error::OutOfRange {
                parameter: "pvdf.input_resistance".into(),
                value: p.input_resistance,
                allowed: format!(
                    "at least {:e} Ω (the rate sensitivity |buffer_gain × input_resistance × \
                     charge_sensitivity| = {rate_gain:e} V·s/N must be ≥ {MIN_RATE_VOLT_SECONDS_PER_NEWTON} V·s/N)",
                    MIN_RATE_VOLT_SECONDS_PER_NEWTON / (p.buffer_gain * p.charge_sensitivity).abs()
                ),
            });
        }
        let rc = p.input_resistance * p.input_capacitance;
        if p.input_capacitance > 0.0 && rc < MIN_RC {
            return Err(Error::OutOfRange {
                parameter: "pvdf.input_capacitance".into(),
                value: p.input_capacitance,
                allowed: format!(
                    "0 or at least {:e} F (the network's time constant input_resistance × \
                     input_capacitance = {rc:e} s must be 0 or ≥ {MIN_RC} s)",
                    MIN_RC / p.input_resistance
                ),
            });
        }
        Ok(())
    }

    /// The apparatus as TOML, for editing.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("an apparatus always serializes")
    }

    /// Parses and validates an apparatus file.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        let a: Apparatus = toml::from_str(text).map_err(|e| Error::Toml(e.to_string()))?;
        a.validate()?;
        Ok(a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_per_sample_divides_the_period_by_the_step() {
        let a = Apparatus::rhino_xr1();
        let dt = a.simulation.dt;
        // 1 kHz at 20 µs: 50 steps; the fastest rate is one step per sample.
        assert_eq!(
            a.steps_per_sample(1000.0).unwrap(),
            (1e-3 / dt).round() as u64
        );
        assert_eq!(a.steps_per_sample(1.0 / dt).unwrap(), 1);
        // Between two whole numbers: refused, naming the two rates that fit.
        let e = a.steps_per_sample(1234.0).unwrap_err().to_string();
        assert!(
            e.contains("1234") && e.contains("1250") && e.contains("1219.512"),
            "{e}"
        );
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 2.0 / dt] {
            assert!(a.steps_per_sample(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn default_is_valid_and_round_trips() {
        let a = Apparatus::rhino_xr1();
        a.validate().unwrap();
        assert_eq!(Apparatus::from_toml_str(&a.to_toml_string()).unwrap(), a);
        a.linearized().validate().unwrap();
    }

    #[test]
    fn unknown_key_is_rejected() {
        let text = Apparatus::rhino_xr1()
            .to_toml_string()
            .replace("[motor]\n", "[motor]\nrotor_mass = 1.0\n");
        let e = Apparatus::from_toml_str(&text).unwrap_err().to_string();
        assert!(e.contains("rotor_mass"), "{e}");
    }

    #[test]
    fn errors_name_path_value_and_range() {
        let mut a = Apparatus::rhino_xr1();
        a.gearbox.backlash = -0.1;
        assert_eq!(
            a.validate(),
            Err(Error::OutOfRange {
                parameter: "gearbox.backlash".into(),
                value: -0.1,
                allowed: "in [0, 1] rad".into()
            })
        );
        let mut a = Apparatus::rhino_xr1();
        a.object.stiffness = f64::NAN;
        assert_eq!(
            a.validate(),
            Err(Error::NonFinite {
                parameter: "object.stiffness".into()
            })
        );
        let mut a = Apparatus::rhino_xr1();
        a.simulation.dt = 1e-4;
        assert!(matches!(a.validate(), Err(Error::StepTooCoarse { .. })));
        let mut a = Apparatus::rhino_xr1();
        a.gearbox.efficiency = 0.6;
        let e = a.validate().unwrap_err().to_string();
        assert!(
            e.contains("gearbox.efficiency") && e.contains("self-locking"),
            "{e}"
        );
    }

    /// Each bad value is refused on the field that sets it, with its value and range; each value
    /// just inside its bound still simulates (finite, sane state after 0.2 s at full drive).
    #[test]
    fn derived_quantities_are_validated() {
        type Edit = fn(&mut Apparatus);
        let cases: [(&str, Edit, Edit); 5] = [
            (
                "simulation.dt",
                |a| a.simulation.dt = 1e-12,
                |a| {
                    a.simulation.dt = 1e-6;
                    a.simulation.record_interval = 1e-4;
                },
            ),
            (
                "gauge.sensitivity",
                |a| a.gauge.sensitivity = 1e-300,
                |a| a.gauge.sensitivity = 2.1e-6,
            ),
            (
                "linkage.force_limit",
                |a| a.linkage.force_limit = 1e-300,
                |a| a.linkage.force_limit = 0.06,
            ),
            (
                "pvdf.input_resistance",
                |a| a.pvdf.input_resistance = 1e-300,
                |a| a.pvdf.input_resistance = 0.1,
            ),
            (
                "pvdf.input_capacitance",
                |a| {
                    a.pvdf.input_resistance = 1.0;
                    a.pvdf.charge_sensitivity = 1e-6;
                    a.pvdf.input_capacitance = 1e-13;
                },
                |a| {
                    a.pvdf.input_resistance = 1.0;
                    a.pvdf.charge_sensitivity = 1e-6;
                    a.pvdf.input_capacitance = 1e-12;
                },
            ),
        ];
        for (field, bad, ok) in cases {
            let mut a = Apparatus::rhino_xr1();
            bad(&mut a);
            match a.validate() {
                Err(Error::OutOfRange {
                    parameter, allowed, ..
                }) => {
                    assert_eq!(parameter, field);
                    assert!(!allowed.is_empty());
                }
                other => panic!("{field}: {other:?}"),
            }
            let mut a = Apparatus::rhino_xr1();
            ok(&mut a);
            a.validate()
                .unwrap_or_else(|e| panic!("{field} just inside: {e}"));
            let mut p = crate::Plant::new(&a, crate::Initial::Open { gap: 0.002 }, 1).unwrap();
            let steps = (0.2 / a.simulation.dt).round() as usize;
            for _ in 0..steps {
                let r = p.step(crate::Drive::Voltage(15.0));
                assert!(r.rate_signal.is_finite() && r.force_signal.is_finite());
            }
            assert!(p.is_sane(), "{field}: {}", p.state_summary());
        }
    }
}
