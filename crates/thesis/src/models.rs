//! The thesis's printed models, as named presets.
//!
//! Signals follow the thesis: the loop is closed in **volts at the adder** (Fig. 1). `G(s)` maps
//! the motor-drive input voltage `u` (V) to the force signal at the adder (V, 22 mV/N: the
//! gauge's 44 mV/N of §2.4 halved by the offset circuit of Fig. 13, the reading under which
//! §2.4's −10 → −60 mV reference is the stated 0.45 → 2.7 N); `R(s)` maps that force signal
//! to the rate-sensor buffer output (V), so the rate gain ℓ is dimensionless (V/V), as is the
//! feedforward gain K.

use piezogrip_lti::{Result, TransferFunction, parse};

/// Eq. (3), §3.1: `G(s) = 830 (s + 5.2) / (s (s + 100)(s + 50)(s + 15))`, force signal (V) per
/// drive voltage (V).
pub const PLANT_EXPR: &str = "830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))";

/// Eq. (4), §3.2: `R(s) = 10⁶ s / (s² + 1.4·10⁴ s + 1.8·10⁹)`, rate signal (V) per force signal
/// (V).
pub const RATE_SENSOR_EXPR: &str = "1e6*s/(s^2+1.4e4*s+1.8e9)";

/// Force-sensor gauge factor (V/N), §2.4.
pub const GAUGE_FACTOR: f64 = 0.044;

/// The thesis's test step in force (N), §2.4 and Chapter I: 0.45 N → 2.7 N.
pub const STEP_FORCE: (f64, f64) = (0.45, 2.7);

/// The reference generator's output (V at the adder), §2.4: −10 mV → −60 mV (the adder inverts).
pub const STEP_REFERENCE: (f64, f64) = (-0.010, -0.060);

/// The stated parameters of the PVDF sensor's second-order band-pass, §3.2: natural frequency
/// (rad/s) and damping ratio.
pub const STATED_SENSOR_MODE: (f64, f64) = (42e3, 0.3);

/// `G(s)` of eq. (3).
pub fn plant() -> TransferFunction {
    parse(PLANT_EXPR).expect("the eq. (3) preset parses")
}

/// `R(s)` of eq. (4).
pub fn rate_sensor() -> TransferFunction {
    parse(RATE_SENSOR_EXPR).expect("the eq. (4) preset parses")
}

/// `G(s)` of eq. (3) with its gain multiplied by `scale` (used by `reproduce --calibrate`).
pub fn scaled_plant(scale: f64) -> Result<TransferFunction> {
    plant().scale(scale)
}
