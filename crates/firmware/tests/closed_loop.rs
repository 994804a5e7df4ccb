//! The firmware in a loop with the thesis's plant model: a software-in-the-loop sanity check of
//! the signal conventions (volts at the adder, the sign of u, the film's scale).
//!
//! Physics: G(s) = 830(s + 5.2) / (s(s + 100)(s + 50)(s + 15)) of eq. (3) maps the motor-input
//! voltage to the force signal F_V at the adder (0.022 V/N); the gauge itself reads 0.044 V/N on
//! its 2.5 V bias. The PWM's average voltage is
//! signed duty × 15 V. The film is modelled by the low-frequency slope of eq. (4),
//! rate_V = 5.556e-4 s × dF_V/dt, exact here because G has relative degree 3 (dF_V/dt = C·A·x).
//! The plant is integrated with RK4 at 0.1 ms under a 1 ms zero-order hold.
//!
//! Expected numbers come from an independent analysis of the same model, not from this code:
//! the continuous closed loop K·G/(1 + K·G·(1 + ℓ·R)) has dominant ζ = 0.34 at K = 300, ℓ = 0
//! (thesis: 0.322) and ζ = 0.64 at K = 300, ℓ = 25 (thesis: 0.625); simulated with the ±15 V
//! saturation of the drive, the 0.45 N → 2.7 N step (0.0495 V at the adder) overshoots ~20 % at
//! K = 500, ℓ = 0 (36 % without the saturation) and not at all with ℓ = 30.

use piezogrip_firmware::units::{Newtons, Volts};
use piezogrip_firmware::{ControllerConfig, ForceController, Law, RateSource, SensorReadings};

const B0: f64 = 830.0 * 5.2;
const B1: f64 = 830.0;
// s(s + 100)(s + 50)(s + 15) = s⁴ + 165 s³ + 7250 s² + 75000 s.
const A: [f64; 4] = [0.0, 75_000.0, 7_250.0, 165.0];
const R0: f64 = 1.0e6 / 1.8e9;

fn deriv(x: [f64; 4], u: f64) -> [f64; 4] {
    [
        x[1],
        x[2],
        x[3],
        -A[0] * x[0] - A[1] * x[1] - A[2] * x[2] - A[3] * x[3] + u,
    ]
}

fn rk4(x: [f64; 4], u: f64, h: f64) -> [f64; 4] {
    let add = |a: [f64; 4], b: [f64; 4], s: f64| core::array::from_fn(|i| a[i] + s * b[i]);
    let k1 = deriv(x, u);
    let k2 = deriv(add(x, k1, h / 2.0), u);
    let k3 = deriv(add(x, k2, h / 2.0), u);
    let k4 = deriv(add(x, k3, h), u);
    core::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// Step 0.45 N → 2.7 N for 1.5 s; returns (overshoot in % of the step, final force N).
fn step_response(config: ControllerConfig) -> (f64, f64) {
    let mut ctl = ForceController::try_new(config).unwrap();
    ctl.set_setpoint(Newtons(2.7));
    // At rest at 0.45 N: F_V = 0.45 × 0.022 = 0.0099 V = B0·x1.
    let mut x = [0.0099 / B0, 0.0, 0.0, 0.0];
    let mut peak = 0.0_f64;
    let mut force = 0.0;
    for k in 0..1500u64 {
        let f_v = B0 * x[0] + B1 * x[1];
        let df_v = B0 * x[1] + B1 * x[2];
        // The gauge reads 44 mV/N: twice the adder's 22 mV/N.
        let out = ctl.update(SensorReadings::new(
            Volts(2.5 + (2.0 * f_v) as f32),
            Some(Volts((R0 * df_v) as f32)),
            k * 1000,
        ));
        assert_eq!(out.fault, None, "sample {k}");
        let u = f64::from(out.drive().signed()) * 15.0;
        for _ in 0..10 {
            x = rk4(x, u, 1e-4);
        }
        force = f_v / 0.022;
        peak = peak.max(force);
    }
    ((peak - 2.7) / 2.25 * 100.0, force)
}

fn test2(rate_gain: f32, rate_source: RateSource) -> ControllerConfig {
    ControllerConfig {
        law: Law::Fig1,
        gain: 500.0,
        rate_gain,
        rate_source,
        ..ControllerConfig::default()
    }
}

#[test]
fn proportional_only_overshoots() {
    let (overshoot, final_force) = step_response(test2(0.0, RateSource::Pvdf));
    assert!(overshoot > 7.0, "overshoot {overshoot} %");
    assert!((final_force - 2.7).abs() < 0.02, "final {final_force} N");
}

#[test]
fn film_rate_feedback_removes_the_overshoot() {
    let (overshoot, final_force) = step_response(test2(30.0, RateSource::Pvdf));
    assert!(overshoot < 0.5, "overshoot {overshoot} %");
    assert!((final_force - 2.7).abs() < 0.02, "final {final_force} N");
}

#[test]
fn numeric_derivative_fallback_damps_with_the_same_rate_gain() {
    // Same ℓ = 30 on the fallback: the 100 Hz low-pass and the backward difference add ~2 ms of
    // lag, so allow a little overshoot, but far below the 11 % of ℓ = 0.
    let (overshoot, final_force) = step_response(test2(30.0, RateSource::NumericDerivative));
    assert!(overshoot < 2.0, "overshoot {overshoot} %");
    assert!((final_force - 2.7).abs() < 0.02, "final {final_force} N");
}
