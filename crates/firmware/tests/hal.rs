//! The `hal` feature against fake hardware: a PWM channel and a pin that record what they are
//! told, and ADC channels that return scripted readings or errors.
#![cfg(feature = "hal")]

use std::cell::RefCell;
use std::rc::Rc;

use embedded_hal::digital::{self, OutputPin, PinState};
use embedded_hal::pwm::{self, SetDutyCycle};
use piezogrip_firmware::hal::{
    ControlLoop, DriveError, ErrorKind, ErrorType, ForceSensor, LoopError, MotorDriver,
    NoRateSensor, RateSensor, duty_counts,
};
use piezogrip_firmware::units::{Duty, Newtons, Volts};
use piezogrip_firmware::{
    ControllerConfig, Direction, Fault, ForceController, Grasp, GraspConfig, GraspState,
    MotorCommand, RateSource,
};

/// What the fake hardware saw, in order.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Event {
    Duty(u16),
    Pin(PinState),
}

type Log = Rc<RefCell<Vec<Event>>>;

struct FakePwm {
    log: Log,
    max: u16,
    fail: bool,
}

impl pwm::ErrorType for FakePwm {
    type Error = pwm::ErrorKind;
}

impl SetDutyCycle for FakePwm {
    fn max_duty_cycle(&self) -> u16 {
        self.max
    }
    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), Self::Error> {
        if self.fail {
            return Err(pwm::ErrorKind::Other);
        }
        assert!(duty <= self.max, "duty {duty} above max {}", self.max);
        self.log.borrow_mut().push(Event::Duty(duty));
        Ok(())
    }
}

struct FakePin {
    log: Log,
    fail: bool,
}

impl digital::ErrorType for FakePin {
    type Error = digital::ErrorKind;
}

impl OutputPin for FakePin {
    fn set_low(&mut self) -> Result<(), Self::Error> {
        self.set_state(PinState::Low)
    }
    fn set_high(&mut self) -> Result<(), Self::Error> {
        self.set_state(PinState::High)
    }
    fn set_state(&mut self, state: PinState) -> Result<(), Self::Error> {
        if self.fail {
            return Err(digital::ErrorKind::Other);
        }
        self.log.borrow_mut().push(Event::Pin(state));
        Ok(())
    }
}

/// An ADC channel returning scripted readings; `Err` entries are driver errors.
struct FakeAdc(std::collections::VecDeque<Result<f32, ErrorKind>>);

impl ErrorType for FakeAdc {
    type Error = ErrorKind;
}
impl ForceSensor for FakeAdc {
    fn read_strain_gauge(&mut self) -> Result<Volts<f32>, ErrorKind> {
        self.0.pop_front().unwrap_or(Ok(2.5)).map(Volts)
    }
}
impl RateSensor for FakeAdc {
    fn read_pvdf(&mut self) -> Result<Volts<f32>, ErrorKind> {
        self.0.pop_front().unwrap_or(Ok(0.0)).map(Volts)
    }
}

fn adc(v: &[Result<f32, ErrorKind>]) -> FakeAdc {
    FakeAdc(v.iter().copied().collect())
}

fn motor(max: u16) -> (MotorDriver<FakePwm, FakePin>, Log) {
    let log: Log = Rc::default();
    let pwm = FakePwm {
        log: log.clone(),
        max,
        fail: false,
    };
    let pin = FakePin {
        log: log.clone(),
        fail: false,
    };
    (MotorDriver::new(pwm, pin, PinState::High), log)
}

#[test]
fn duty_counts_round_to_nearest() {
    // 0.5 of 1000 = 500; 0.2004 of 1000 = 200.4 → 200; 0.2006 → 200.6 → 201.
    assert_eq!(duty_counts(Duty::clamped(0.5), 1000), 500);
    assert_eq!(duty_counts(Duty::clamped(0.2004), 1000), 200);
    assert_eq!(duty_counts(Duty::clamped(0.2006), 1000), 201);
    assert_eq!(duty_counts(Duty::full(), u16::MAX), u16::MAX);
    assert_eq!(duty_counts(Duty::zero(), 0), 0);
}

#[test]
fn direction_change_turns_the_pwm_off_first() {
    let (mut m, log) = motor(1000);
    let drive = |d: f32, dir| MotorCommand {
        duty: Duty::clamped(d),
        direction: dir,
    };
    m.apply(drive(0.5, Direction::Close)).unwrap();
    m.apply(drive(0.25, Direction::Close)).unwrap();
    m.apply(drive(0.1, Direction::Open)).unwrap();
    m.stop().unwrap();
    assert_eq!(
        *log.borrow(),
        [
            // First command: off, pin to the Close level (High), duty.
            Event::Duty(0),
            Event::Pin(PinState::High),
            Event::Duty(500),
            // Same direction: duty only.
            Event::Duty(250),
            // Reversal: off, pin Low, new duty.
            Event::Duty(0),
            Event::Pin(PinState::Low),
            Event::Duty(100),
            // Stop: off, pin untouched.
            Event::Duty(0),
        ]
    );
}

#[test]
fn driver_errors_say_which_part_failed() {
    let (m, _) = motor(100);
    let (mut pwm, mut pin) = m.release();
    pin.fail = true;
    let mut m = MotorDriver::new(pwm, pin, PinState::Low);
    assert_eq!(
        m.apply(MotorCommand::off(Direction::Close)),
        Err(DriveError::Direction(digital::ErrorKind::Other))
    );
    (pwm, pin) = m.release();
    pwm.fail = true;
    pin.fail = false;
    let mut m = MotorDriver::new(pwm, pin, PinState::Low);
    assert_eq!(
        m.apply(MotorCommand::off(Direction::Close)),
        Err(DriveError::Pwm(pwm::ErrorKind::Other))
    );
}

#[test]
fn loop_reads_updates_and_drives() {
    let (m, log) = motor(1000);
    let mut ctl = ForceController::try_new(ControllerConfig::default()).unwrap();
    ctl.set_setpoint(Newtons(2.7));
    // Gauge at 2.5 + 0.044·2.6 = 2.6144 V (2.6 N), film at rest; at the adder 22 mV/N:
    // u = 300·(0.0594 − 0.0572) = 0.66 V → duty 0.66/15 = 0.044 → 44 counts, closing.
    let mut l = ControlLoop::new(ctl, adc(&[Ok(2.6144)]), Some(adc(&[Ok(0.0)])), m);
    let out = l.step(0).unwrap();
    assert!((out.duty.get() - 0.044).abs() < 1e-4);
    assert_eq!(
        *log.borrow(),
        [Event::Duty(0), Event::Pin(PinState::High), Event::Duty(44)]
    );
}

#[test]
fn sensor_error_latches_a_fault_and_stops_the_motor() {
    let (m, log) = motor(1000);
    let mut ctl = ForceController::try_new(ControllerConfig::default()).unwrap();
    ctl.set_setpoint(Newtons(2.7));
    let mut l = ControlLoop::new(
        ctl,
        adc(&[Ok(2.6144), Ok(2.6144), Ok(2.6144)]),
        Some(adc(&[Ok(0.0), Err(ErrorKind::Overrun), Ok(0.0)])),
        m,
    );
    l.step(0).unwrap();
    assert_eq!(l.step(1000), Err(LoopError::RateSensor(ErrorKind::Overrun)));
    assert_eq!(log.borrow().last(), Some(&Event::Duty(0)));
    // The fault stays latched: the next good sample still drives nothing.
    let out = l.step(2000).unwrap();
    assert_eq!(out.fault, Some(Fault::SensorRead));
    assert_eq!(out.duty.get(), 0.0);
    assert_eq!(log.borrow().last(), Some(&Event::Duty(0)));
}

#[test]
fn loop_without_a_film_runs_a_grasp() {
    let (m, log) = motor(1000);
    let grasp = Grasp::try_new(GraspConfig {
        controller: ControllerConfig {
            rate_source: RateSource::NumericDerivative,
            ..ControllerConfig::default()
        },
        ..GraspConfig::default()
    })
    .unwrap();
    let mut l = ControlLoop::new(grasp, adc(&[Ok(2.5)]), None::<NoRateSensor>, m);
    l.controller_mut().start(Newtons(2.7)).unwrap();
    let out = l.step(0).unwrap();
    assert_eq!(l.controller().state(), GraspState::Approach);
    // Approach duty 0.3 of 1000 counts.
    assert!((out.duty.get() - 0.3).abs() < 1e-6);
    assert_eq!(log.borrow().last(), Some(&Event::Duty(300)));
}
