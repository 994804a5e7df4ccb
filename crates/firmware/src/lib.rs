//! Firmware core for robot-gripper force control with PVDF rate-of-force feedback.
//!
//! This crate is the thesis's analog controller (Chapter II, Figs. 1, 4–14) as a sampled,
//! `no_std`, allocation-free and panic-free Rust state machine: sensor conditioning, the two PD
//! laws of Chapter IV, the PWM dispatcher, a safety supervisor the analog circuit never had, and
//! the grasp sequence of §5.2.1. It runs the same on a Cortex-M4F and inside the simulator.
//!
//! # Signal conventions (the simulator depends on them)
//!
//! * **Volts at the adder.** Loop signals are the voltages the thesis's adder (Fig. 6) sums. The
//!   force signal is F_V = 0.022 V/N × force ([`ADDER_VOLTS_PER_NEWTON`]: the gauge's 44 mV/N
//!   through the offset circuit of Fig. 13, read with a gain of 0.5 so that the thesis's
//!   −10 → −60 mV reference is its 0.45 → 2.7 N, §2.4); the reference r is a setpoint in newtons
//!   times the same 0.022 V/N; the rate signal Ḟ is the PVDF buffer
//!   output R(s)·F_V of eq. (4); the law output u is the motor-input voltage of G(s) (eq. (3)),
//!   ±15 V rails. Gains K and ℓ are therefore dimensionless (V/V) and mean what they mean in the
//!   thesis: K = 300, ℓ = 25 (Test 1) and K = 500, ℓ = 30 (Test 2), §4.1.
//! * **Sign.** u > 0 closes the jaws (the force rises): [`Direction::Close`]; u < 0 opens
//!   ([`Direction::Open`]). u = 0 gives duty 0 and keeps the last direction (`Close` before any).
//! * **Raw strain gauge** ([`SensorReadings::strain_gauge`]): volts at the ADC including the 2.5 V bias
//!   of Fig. 13: force = (v − 2.5 − tare) / 0.044 N. A reading within 5 mV of the 0 V or 5 V
//!   rail, or outside them, is a fault ([`GaugeConfig`]).
//! * **Raw PVDF** ([`SensorReadings::pvdf`]): volts at the buffer output of Fig. 14, ≈ R(s)·F_V with
//!   R(s) = 10⁶·s/(s² + 1.4·10⁴·s + 1.8·10⁹); at low frequency
//!   rate_V ≈ [`RATE_SENSOR_SLOPE`] × dF_V/dt = 5.556·10⁻⁴ s × dF_V/dt. A software gain
//!   ([`PvdfConfig::gain`], default 1), an optional low-pass and a drift high-pass follow.
//! * **Numeric-derivative fallback** ([`RateSource::NumericDerivative`]): 5.556·10⁻⁴ s × the
//!   backward difference of the (low-passed) force signal per sample period — the film's scale,
//!   so one ℓ means the same with film or fallback.
//! * **PWM**: duty = |u| / 15 V (the full-scale input gives ~100 % duty, §2.4), in [0, 1].
//! * **Time**: the sample period is configuration ([`ControllerConfig::sample_period`]); the
//!   readings carry a monotonic timestamp in µs for the watchdog and the grasp timeouts.
//!
//! # Use
//!
//! ```
//! use piezogrip_firmware::{
//!     ControllerConfig, Direction, ForceController, Law, RateSource, SensorReadings,
//! };
//! use piezogrip_firmware::units::{Newtons, Seconds, Volts};
//!
//! let cfg = ControllerConfig {
//!     sample_period: Seconds(1e-3),
//!     law: Law::Fig1,
//!     gain: 300.0,     // K, V/V
//!     rate_gain: 25.0, // ℓ, V/V
//!     rate_source: RateSource::Pvdf,
//!     ..ControllerConfig::default()
//! };
//! let mut ctl = ForceController::try_new(cfg)?;
//! ctl.set_setpoint(Newtons(2.7));
//! // 2.62 V at the gauge is (2.62 − 2.5)/0.044 = 2.727 N: slightly above the setpoint.
//! let out = ctl.update(SensorReadings { strain_gauge: Volts(2.62), pvdf: Some(Volts(0.001)), now_us: 1000 });
//! // At the adder's 22 mV/N: r = 2.7·0.022 = 0.0594 V, F = 2.727·0.022 = 0.06 V, so
//! // u = 300·(0.0594 − 0.06 − 25·0) = −0.18 V (the film's high-pass starts at 0): open at 1.2 %.
//! assert!((out.control + 0.18).abs() < 1e-3);
//! assert_eq!(out.direction, Direction::Open);
//! assert!((out.duty.get() - 0.012).abs() < 1e-4);
//! assert_eq!(out.fault, None);
//! # Ok::<(), piezogrip_firmware::Error>(())
//! ```
//!
//! The grasp sequence wraps a controller:
//!
//! ```
//! use piezogrip_firmware::{Grasp, GraspConfig, GraspState, SensorReadings};
//! use piezogrip_firmware::units::{Newtons, Volts};
//!
//! let mut grasp = Grasp::try_new(GraspConfig::default())?;
//! grasp.start(Newtons(2.7))?;
//! let cmd = grasp.update(SensorReadings::new(Volts(2.5), Some(Volts(0.0)), 0));
//! assert_eq!(grasp.status().state, GraspState::Approach);
//! assert!((cmd.duty.get() - 0.3).abs() < 1e-6); // closing at the approach duty
//! # Ok::<(), piezogrip_firmware::Error>(())
//! ```
//!
//! # API at a glance (what a simulator calls)
//!
//! * [`ForceController::try_new`]`(ControllerConfig) -> Result<ForceController, Error>`;
//!   [`ControllerConfig::thesis_test1`] / [`ControllerConfig::thesis_test2`] are §4.1's settings.
//! * [`ForceController::update`]`(&mut self, SensorReadings) -> Output`: one closed-loop sample;
//!   [`ForceController::update_open_loop`]`(&mut self, SensorReadings, Volts<f32>) -> Output` commands a
//!   motor voltage instead of the law (open-loop step tests, §3.1), still supervised.
//! * [`ForceController::set_setpoint`] (a step, or ramped with `setpoint_ramp`),
//!   [`ForceController::set_setpoint_bumpless`], [`ForceController::preset_setpoint`],
//!   [`ForceController::set_gains`] (bumpless), [`ForceController::tare`],
//!   [`ForceController::trip`], [`ForceController::reset`].
//! * [`Output`] carries `duty`, `direction`, `control` (u before saturation, V), `force` (N),
//!   `force_signal` and `rate` (V at the adder), `setpoint` (N) and the latched `fault`.
//! * [`Grasp::try_new`]`(GraspConfig)`, [`Grasp::start`]`(Newtons)`, [`Grasp::release`],
//!   [`Grasp::reset`], [`Grasp::update`]`(SensorReadings) -> Output`, [`Grasp::status`]` -> GraspStatus`.
//! * The [`Controller`] trait is implemented by both, for code that drives either.
//!
//! All of these are `Copy`, fixed-size and allocation-free; `update` never panics.
//!
//! Without the `hal` feature, drive the motor from [`Output::duty`] and [`Output::direction`]
//! directly. With it, `hal::MotorDriver` drives an embedded-hal 1.0 `SetDutyCycle` and a
//! direction `OutputPin`, and `hal::ControlLoop` reads `hal::ForceSensor` / `hal::RateSensor`
//! drivers (sensor traits in embedded-hal's `ErrorType` + `Error::kind()` style, since
//! embedded-hal has no ADC trait).
//!
//! # Map
//!
//! | module | thesis | what |
//! |---|---|---|
//! | [`conditioning`] | §2.2–2.4, Figs. 13–14, eq. (4) | bias, gain, tare; PVDF gain, low-pass, high-pass; numeric derivative |
//! | [`law`] | Ch. IV, Figs. 1 and 23 | u = K·(r − F − ℓ·Ḟ), u = K·(r − F) − ℓ·Ḟ; setpoint ramp |
//! | [`output`] | §2.4, Figs. 8–12; §3.1, Figs. 15–17 | saturation, duty + direction, dead-zone compensation |
//! | [`supervisor`] | §2.1, §2.4 | latched faults with codes, force limit 25 N |
//! | [`controller`] | Fig. 4 | [`ForceController`]: all of the above, one `update` per sample |
//! | [`grasp`] | §4.2 Impact Test, §5.2.1 | Open → Approach → Contact → ForceControl → Hold → Release |
//! | [`slip`] | §5.2.2 | slip detector (band energy, adaptive baseline, CUSUM) and the reflex; the sequencer's Lift/Place |
//! | `hal` (feature) | Figs. 10, 12 | embedded-hal 1.0 motor driver and sensor traits |
//!
//! # Guarantees
//!
//! `#![no_std]`, no allocation, `#![forbid(unsafe_code)]`. Every input — NaN and infinities
//! included — gives a duty in [0, 1] and a defined direction; a bad reading latches a fault and
//! stops the motor in the same sample. Configuration errors are caught by `validate()` /
//! `try_new` and name the parameter ([`Error`]).
#![no_std]
#![forbid(unsafe_code)]

pub mod conditioning;
pub mod controller;
pub mod error;
pub mod grasp;
#[cfg(feature = "hal")]
pub mod hal;
pub mod law;
pub mod output;
pub mod slip;
pub mod supervisor;

/// The unit newtypes used in this crate's API, re-exported.
pub use piezogrip_units as units;

pub use conditioning::{
    ADDER_VOLTS_PER_NEWTON, Channel, Conditioned, Conditioner, GaugeConfig, PvdfConfig,
    RATE_SENSOR_SLOPE,
};
pub use controller::{
    Controller, ControllerConfig, ForceController, MAX_SAMPLE_PERIOD, MIN_SAMPLE_PERIOD, Output,
    SensorReadings,
};
pub use error::Error;
pub use grasp::{Grasp, GraspConfig, GraspState, GraspStatus, Timeout};
pub use law::{Law, ParseLawError, RateSource, SetpointRamp};
pub use output::{DeadZone, Direction, Dispatcher, MotorCommand, OutputConfig};
pub use slip::{
    ReflexConfig, SlipDetector, SlipDetectorConfig, SlipGrasp, SlipGraspDetector, SlipSample,
};
pub use supervisor::{Fault, FaultSet, MAX_FORCE, Supervisor, SupervisorConfig};
