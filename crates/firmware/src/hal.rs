//! embedded-hal 1.0 glue (feature `hal`): a motor driver over `SetDutyCycle` + `OutputPin`,
//! sensor traits in embedded-hal's style, and a loop that ties them to a [`Controller`].
//!
//! embedded-hal has no ADC trait, so the sensors are this crate's own [`ForceSensor`] and
//! [`RateSensor`], built exactly like embedded-hal's traits: an [`ErrorType`] with an associated
//! [`Error`] whose [`Error::kind`] maps any driver error to a portable [`ErrorKind`].
//!
//! The [`MotorDriver`] is the dispatcher's last stage (Fig. 10): the duty goes to one PWM
//! channel and the direction to one pin that selects the bridge half (Fig. 12). When the
//! direction changes it turns the PWM off first, so the bridge never sees the old duty in the new
//! direction.

use embedded_hal::digital::{self, OutputPin, PinState};
use embedded_hal::pwm::{self, SetDutyCycle};
use piezogrip_units::{Duty, Volts};

use crate::controller::{Controller, Output, SensorReadings};
use crate::output::{Direction, MotorCommand};
use crate::supervisor::Fault;

/// Sensor error kinds, portable across drivers (after embedded-hal's per-module `ErrorKind`s).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The conversion was not ready in time.
    NotReady,
    /// A conversion result was lost (overrun).
    Overrun,
    /// The bus or the converter did not answer.
    Bus,
    /// Something else; the driver's own error may say more.
    Other,
}

impl core::fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::NotReady => "conversion not ready",
            Self::Overrun => "conversion overrun",
            Self::Bus => "bus or converter did not answer",
            Self::Other => "a different error occurred; the driver's error may say more",
        })
    }
}

/// A sensor driver's error.
pub trait Error: core::fmt::Debug {
    /// The portable kind of this error.
    fn kind(&self) -> ErrorKind;
}

impl Error for core::convert::Infallible {
    fn kind(&self) -> ErrorKind {
        match *self {}
    }
}

impl Error for ErrorKind {
    fn kind(&self) -> ErrorKind {
        *self
    }
}

/// The error type of a sensor driver.
pub trait ErrorType {
    /// The driver's error.
    type Error: Error;
}

impl<T: ErrorType + ?Sized> ErrorType for &mut T {
    type Error = T::Error;
}

/// The strain-gauge channel: the amplifier output at the ADC, V, bias included (Fig. 13).
pub trait ForceSensor: ErrorType {
    /// One reading, V.
    fn read_strain_gauge(&mut self) -> Result<Volts<f32>, Self::Error>;
}

impl<T: ForceSensor + ?Sized> ForceSensor for &mut T {
    fn read_strain_gauge(&mut self) -> Result<Volts<f32>, Self::Error> {
        T::read_strain_gauge(self)
    }
}

/// The PVDF channel: the Fig. 14 buffer output, V.
pub trait RateSensor: ErrorType {
    /// One reading, V.
    fn read_pvdf(&mut self) -> Result<Volts<f32>, Self::Error>;
}

impl<T: RateSensor + ?Sized> RateSensor for &mut T {
    fn read_pvdf(&mut self) -> Result<Volts<f32>, Self::Error> {
        T::read_pvdf(self)
    }
}

/// A [`RateSensor`] for grippers without a film: use `None::<NoRateSensor>` in [`ControlLoop`].
#[derive(Clone, Copy, Debug, Default)]
pub struct NoRateSensor;

impl ErrorType for NoRateSensor {
    type Error = core::convert::Infallible;
}

impl RateSensor for NoRateSensor {
    fn read_pvdf(&mut self) -> Result<Volts<f32>, Self::Error> {
        Ok(Volts(0.0))
    }
}

/// PWM counts for `duty` on a channel whose full duty is `max` counts, rounded to nearest.
pub fn duty_counts(duty: Duty<f32>, max: u16) -> u16 {
    // duty ∈ [0, 1], so the product is in [0, max]; `as` saturates anyway.
    (duty.get() * max as f32 + 0.5) as u16
}

/// Which part of the motor driver failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DriveError<P, D> {
    /// The PWM channel.
    Pwm(P),
    /// The direction pin.
    Direction(D),
}

/// The dispatcher's hardware end: one PWM channel and one direction pin.
#[derive(Debug)]
pub struct MotorDriver<P, D> {
    pwm: P,
    direction: D,
    close_level: PinState,
    applied: Option<Direction>,
}

impl<P: SetDutyCycle, D: OutputPin> MotorDriver<P, D> {
    /// A driver whose direction pin is at `close_level` for [`Direction::Close`]. Nothing is
    /// written until the first [`Self::apply`] or [`Self::stop`].
    pub fn new(pwm: P, direction: D, close_level: PinState) -> Self {
        Self {
            pwm,
            direction,
            close_level,
            applied: None,
        }
    }

    /// Applies a drive: on a change of direction the PWM goes off, then the pin, then the duty.
    pub fn apply(&mut self, drive: MotorCommand) -> Result<(), DriveError<P::Error, D::Error>> {
        if self.applied != Some(drive.direction) {
            self.pwm
                .set_duty_cycle_fully_off()
                .map_err(DriveError::Pwm)?;
            let level = match drive.direction {
                Direction::Close => self.close_level,
                Direction::Open => !self.close_level,
            };
            self.direction
                .set_state(level)
                .map_err(DriveError::Direction)?;
            self.applied = Some(drive.direction);
        }
        let counts = duty_counts(drive.duty, self.pwm.max_duty_cycle());
        self.pwm.set_duty_cycle(counts).map_err(DriveError::Pwm)
    }

    /// Motor off (the safe state), direction pin unchanged.
    pub fn stop(&mut self) -> Result<(), P::Error> {
        self.pwm.set_duty_cycle_fully_off()
    }

    /// Gives the PWM channel and the pin back.
    pub fn release(self) -> (P, D) {
        (self.pwm, self.direction)
    }
}

/// What went wrong in one [`ControlLoop::step`]. Each case has already stopped the motor
/// (where the PWM still answers) and, for sensors, latched [`Fault::SensorRead`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoopError {
    /// The strain-gauge driver failed.
    ForceSensor(ErrorKind),
    /// The PVDF driver failed.
    RateSensor(ErrorKind),
    /// The PWM channel failed: the motor may still be driven, so the caller must cut its power
    /// by other means (an enable line, a relay).
    Pwm(pwm::ErrorKind),
    /// The direction pin failed.
    Direction(digital::ErrorKind),
}

impl core::fmt::Display for LoopError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::ForceSensor(k) => write!(f, "strain gauge: {k}"),
            Self::RateSensor(k) => write!(f, "PVDF: {k}"),
            Self::Pwm(k) => write!(f, "PWM: {k:?}"),
            Self::Direction(k) => write!(f, "direction pin: {k:?}"),
        }
    }
}

/// Sensors → controller → motor, once per call.
#[derive(Debug)]
pub struct ControlLoop<C, F, R, P, D> {
    controller: C,
    force: F,
    rate: Option<R>,
    motor: MotorDriver<P, D>,
}

impl<C, F, R, P, D> ControlLoop<C, F, R, P, D>
where
    C: Controller,
    F: ForceSensor,
    R: RateSensor,
    P: SetDutyCycle,
    D: OutputPin,
{
    /// Ties a controller (a `ForceController` or a `Grasp`) to its hardware; `rate` is `None`
    /// without a film.
    pub fn new(controller: C, force: F, rate: Option<R>, motor: MotorDriver<P, D>) -> Self {
        Self {
            controller,
            force,
            rate,
            motor,
        }
    }

    /// One sample at time `now_us`: read both sensors, update, drive the motor. A sensor error
    /// latches [`Fault::SensorRead`] in the controller and stops the motor.
    pub fn step(&mut self, now_us: u64) -> Result<Output, LoopError> {
        let gauge = match self.force.read_strain_gauge() {
            Ok(v) => v,
            Err(e) => return Err(self.sensor_failed(LoopError::ForceSensor(e.kind()))),
        };
        let pvdf = match self.rate.as_mut().map(|r| r.read_pvdf()) {
            None => None,
            Some(Ok(v)) => Some(v),
            Some(Err(e)) => return Err(self.sensor_failed(LoopError::RateSensor(e.kind()))),
        };
        let out = self
            .controller
            .update(SensorReadings::new(gauge, pvdf, now_us));
        match self.motor.apply(out.drive()) {
            Ok(()) => Ok(out),
            Err(DriveError::Pwm(e)) => Err(LoopError::Pwm(pwm::Error::kind(&e))),
            Err(DriveError::Direction(e)) => {
                // The pin failed, the PWM may still work: stop rather than drive a wrong way.
                let _ = self.motor.stop();
                Err(LoopError::Direction(digital::Error::kind(&e)))
            }
        }
    }

    fn sensor_failed(&mut self, error: LoopError) -> LoopError {
        self.controller.trip(Fault::SensorRead);
        let _ = self.motor.stop();
        error
    }

    /// The controller.
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// The controller, e.g. to set a setpoint or reset.
    pub fn controller_mut(&mut self) -> &mut C {
        &mut self.controller
    }

    /// Takes the loop apart.
    pub fn release(self) -> (C, F, Option<R>, MotorDriver<P, D>) {
        (self.controller, self.force, self.rate, self.motor)
    }
}
