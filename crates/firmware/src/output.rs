//! The output stage: the thesis's full-wave bridge, comparator and dispatcher in software.
//!
//! The analog PWM of §2.4 (Fig. 11) can only modulate a unipolar signal, so the thesis rectifies
//! the control voltage (full-wave bridge, Fig. 8), detects its polarity (comparator, Fig. 9) and
//! routes the pulses to one side of the bridge amplifier (dispatcher, Fig. 10). Here that is:
//!
//! 1. saturate u to ±`limit` (the ±15 V rails of §2.4 by default);
//! 2. duty = |u| / `full_scale`, clamped to [0, 1] ("a full scale input signal will yield pulses
//!    of nearly 100 % duration", §2.4);
//! 3. direction: [`Direction::Close`] for u > 0 (force increases), [`Direction::Open`] for u < 0.
//!    **At u = 0 (or NaN) the duty is 0 and the direction is the last one commanded**
//!    ([`Direction::Close`] before any), so an H-bridge's direction line does not toggle around
//!    zero.
//!
//! For a continuous (linear) amplifier, Fig. 15, the optional [`DeadZone`] pre-compensates the
//! 2 V dead zone of Fig. 16; the "duty" then reads as the fraction of full-scale voltage. The PWM
//! amplifier needs none (Fig. 17: "the PWM has removed the dead zone").

use piezogrip_units::{Duty, Volts};

use crate::error::{Error, at_most, non_negative, positive};

/// Which way the motor turns.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Direction {
    /// Close the jaws: the force increases (u > 0).
    #[default]
    Close,
    /// Open the jaws: the force decreases (u < 0).
    Open,
}

/// A motor command: the PWM duty in [0, 1] and the dispatcher's direction.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MotorCommand {
    /// Fraction of each PWM period the bridge conducts, in [0, 1].
    pub duty: Duty<f32>,
    /// Which half of the bridge the pulses go to.
    pub direction: Direction,
}

impl MotorCommand {
    /// Motor off (duty 0) with the given direction line.
    pub fn off(direction: Direction) -> Self {
        Self {
            duty: Duty::zero(),
            direction,
        }
    }

    /// The signed duty: +duty closing, −duty opening, in [−1, 1].
    pub fn signed(&self) -> f32 {
        match self.direction {
            Direction::Close => self.duty.get(),
            Direction::Open => -self.duty.get(),
        }
    }
}

/// Dead-zone pre-compensation for a continuous amplifier (§3.1, Figs. 15–16).
///
/// A magnitude m ≥ `band` is mapped to `width + m·(1 − width/full_scale)`, so full scale still
/// maps to full scale; below `band` the map is a straight line through zero, so the output is
/// continuous and does not chatter between ±`width` around u = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeadZone {
    /// The amplifier's dead zone, V, in [0, full_scale). Fig. 16 shows 2 V.
    pub width: Volts<f32>,
    /// Half-width of the linear region around zero, V, in (0, full_scale).
    pub band: Volts<f32>,
}

impl DeadZone {
    /// The continuous amplifier of Fig. 15: a 2 V dead zone (Fig. 16), a 0.1 V linear band.
    pub const fn fig16() -> Self {
        Self {
            width: Volts(2.0),
            band: Volts(0.1),
        }
    }
}

/// The output stage's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputConfig {
    /// Saturation of u, V, > 0. Default 15 V: the motor supply is 0–15 V (§2.4).
    pub limit: Volts<f32>,
    /// The |u| that gives 100 % duty, V, > 0. Default 15 V (§2.4).
    pub full_scale: Volts<f32>,
    /// Dead-zone compensation for a continuous amplifier. Default `None` (PWM, Fig. 17).
    pub dead_zone: Option<DeadZone>,
}

impl Default for OutputConfig {
    fn default() -> Self {
        Self {
            limit: Volts(15.0),
            full_scale: Volts(15.0),
            dead_zone: None,
        }
    }
}

impl OutputConfig {
    /// Checks every field; errors name `output.limit`, `output.full_scale`, `output.dead_zone.*`.
    pub fn validate(&self) -> Result<(), Error> {
        positive("output.limit", self.limit.0)?;
        let fs = positive("output.full_scale", self.full_scale.0)?;
        if let Some(dz) = self.dead_zone {
            let w = non_negative("output.dead_zone.width", dz.width.0)?;
            if w >= fs {
                return Err(Error::AboveMaximum {
                    name: "output.dead_zone.width",
                    value: w,
                    max: fs,
                });
            }
            let b = positive("output.dead_zone.band", dz.band.0)?;
            at_most("output.dead_zone.band", b, fs)?;
        }
        Ok(())
    }
}

/// Saturation, dead-zone compensation and dispatch, with precomputed constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dispatcher {
    limit: f32,
    inv_full_scale: f32,
    // Dead zone: m' = m·slope_in below `band`, offset + m·slope_out above. Without one,
    // band = ∞ and slope_in = 1, so the first branch is the identity.
    band: f32,
    slope_in: f32,
    offset: f32,
    slope_out: f32,
    last: Direction,
}

impl Dispatcher {
    /// Validates `config` and builds the stage; the initial direction is [`Direction::Close`].
    pub fn try_new(config: &OutputConfig) -> Result<Self, Error> {
        config.validate()?;
        let fs = config.full_scale.0;
        let (band, slope_in, offset, slope_out) = match config.dead_zone {
            Some(DeadZone { width, band }) => {
                let slope_out = 1.0 - width.0 / fs;
                let at_band = width.0 + band.0 * slope_out;
                (band.0, at_band / band.0, width.0, slope_out)
            }
            None => (f32::INFINITY, 1.0, 0.0, 1.0),
        };
        Ok(Self {
            limit: config.limit.0,
            inv_full_scale: 1.0 / fs,
            band,
            slope_in,
            offset,
            slope_out,
            last: Direction::Close,
        })
    }

    /// u clamped to ±limit; NaN gives 0.
    #[inline]
    pub fn saturate(&self, u: f32) -> f32 {
        // Plain comparisons, not `f32::max`/`min`: those handle a NaN in either operand, about
        // 30 instructions a sample on the Cortex-M4F (issue 12's budget), and here neither can
        // be NaN (u is tested, the limit is validated finite). The result is the same for
        // every u, ±0 and ±∞ included.
        let limit = self.limit;
        if u > limit {
            limit
        } else if u < -limit {
            -limit
        } else if u.is_nan() {
            0.0
        } else {
            u
        }
    }

    /// The drive for a (saturated) control voltage `u`, V; remembers the direction.
    #[inline]
    pub fn dispatch(&mut self, u: f32) -> MotorCommand {
        if u > 0.0 {
            self.last = Direction::Close;
        } else if u < 0.0 {
            self.last = Direction::Open;
        } else {
            // u == 0 (either sign of zero) or NaN: motor off, direction unchanged.
            return MotorCommand::off(self.last);
        }
        let m = u.abs();
        let m = if m < self.band {
            m * self.slope_in
        } else {
            self.offset + m * self.slope_out
        };
        MotorCommand {
            duty: Duty::clamped(m * self.inv_full_scale),
            direction: self.last,
        }
    }

    /// Motor off, direction line unchanged (the supervisor's safe state).
    #[inline]
    pub fn off(&self) -> MotorCommand {
        MotorCommand::off(self.last)
    }

    /// The last direction commanded.
    pub fn direction(&self) -> Direction {
        self.last
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pwm() -> Dispatcher {
        Dispatcher::try_new(&OutputConfig::default()).unwrap()
    }

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() <= 1e-6
    }

    #[test]
    fn duty_is_magnitude_over_full_scale() {
        let mut d = pwm();
        // 7.5 V of 15 V full scale: 50 %, closing.
        let drive = d.dispatch(7.5);
        assert!(close(drive.duty.get(), 0.5));
        assert_eq!(drive.direction, Direction::Close);
        // −3 V: 20 %, opening.
        let drive = d.dispatch(-3.0);
        assert!(close(drive.duty.get(), 0.2));
        assert_eq!(drive.direction, Direction::Open);
        assert!(close(drive.signed(), -0.2));
    }

    #[test]
    fn zero_and_nan_keep_the_last_direction() {
        let mut d = pwm();
        // Before anything: Close.
        assert_eq!(d.dispatch(0.0), MotorCommand::off(Direction::Close));
        d.dispatch(-1.0);
        assert_eq!(d.dispatch(0.0), MotorCommand::off(Direction::Open));
        assert_eq!(d.dispatch(-0.0), MotorCommand::off(Direction::Open));
        assert_eq!(d.dispatch(f32::NAN), MotorCommand::off(Direction::Open));
        d.dispatch(1.0);
        assert_eq!(d.dispatch(0.0), MotorCommand::off(Direction::Close));
    }

    #[test]
    fn saturation_to_the_rails() {
        let d = pwm();
        assert_eq!(d.saturate(35.6), 15.0);
        assert_eq!(d.saturate(-1e30), -15.0);
        assert_eq!(d.saturate(f32::INFINITY), 15.0);
        assert_eq!(d.saturate(f32::NAN), 0.0);
        assert_eq!(d.saturate(4.0), 4.0);
    }

    #[test]
    fn limit_below_full_scale_caps_the_duty() {
        // A 12 V limit on a 15 V full scale: at most 12/15 = 80 %.
        let mut d = Dispatcher::try_new(&OutputConfig {
            limit: Volts(12.0),
            ..OutputConfig::default()
        })
        .unwrap();
        let u = d.saturate(100.0);
        assert!(close(d.dispatch(u).duty.get(), 0.8));
    }

    #[test]
    fn dead_zone_compensation() {
        let mut d = Dispatcher::try_new(&OutputConfig {
            dead_zone: Some(DeadZone::fig16()),
            ..OutputConfig::default()
        })
        .unwrap();
        // width 2, band 0.1, fs 15: slope_out = 1 − 2/15 = 0.866667.
        // u = 5 V: 2 + 5·0.866667 = 6.333333 V → duty 0.422222.
        assert!(close(d.dispatch(5.0).duty.get(), 0.422_222));
        // Full scale stays full scale: 2 + 15·0.866667 = 15.
        assert!(close(d.dispatch(-15.0).duty.get(), 1.0));
        // Inside the band, linear through zero: at_band = 2 + 0.1·0.866667 = 2.086667,
        // slope_in = 20.86667; u = 0.05 V → 1.043333 V → duty 0.069556.
        assert!(close(d.dispatch(0.05).duty.get(), 0.069_556));
        // Continuous at the band edge: both branches give 2.086667/15 = 0.139111.
        assert!(close(d.dispatch(0.1).duty.get(), 0.139_111));
        assert!((d.dispatch(0.099_999).duty.get() - 0.139_111).abs() < 1e-4);
    }

    #[test]
    fn config_errors() {
        let bad = OutputConfig {
            full_scale: Volts(0.0),
            ..OutputConfig::default()
        };
        assert_eq!(bad.validate(), Err(Error::NonPositive("output.full_scale")));
        let bad = OutputConfig {
            dead_zone: Some(DeadZone {
                width: Volts(16.0),
                band: Volts(0.1),
            }),
            ..OutputConfig::default()
        };
        assert_eq!(
            bad.validate(),
            Err(Error::AboveMaximum {
                name: "output.dead_zone.width",
                value: 16.0,
                max: 15.0
            })
        );
    }
}
