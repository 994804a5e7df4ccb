//! The Transensory Devices TP 4010 silicon strain gauge (§2.2) with its amplifier.
//!
//! Output: `v = bias + sensitivity · F_f + noise`, with `F_f` the force through a first-order
//! low-pass of the gauge's bandwidth. The offset circuit of Fig. 13 ([`crate::Electronics`])
//! then makes the force signal at the adder, `offset_gain · (v − 2.5 V)` = 22 mV/N.

use crate::error::{Result, check};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Strain-gauge parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrainGauge {
    /// Gauge factor, V/N. Range (0, 10]. Default 0.044 V/N (§2.4).
    pub sensitivity: f64,
    /// Output at zero force, V. Range [0, 5]. Default 2.5 V (§2.4).
    pub bias: f64,
    /// −3 dB bandwidth of gauge and amplifier, Hz. Range (0, 1e6]. Default 1 kHz: the TP 4010 was
    /// chosen for its "fast response time" (§2.2); 1 kHz is 60× the loop's fastest pole.
    pub bandwidth: f64,
    /// White noise at the output, V rms per sample of the noise clock
    /// ([`crate::SimulationParams::noise_rate`]). Range [0, 0.1]. Default 0.3 mV (7 mN).
    pub noise_rms: f64,
}

impl Default for StrainGauge {
    fn default() -> Self {
        Self {
            sensitivity: 0.044,
            bias: 2.5,
            bandwidth: 1000.0,
            noise_rms: 3.0e-4,
        }
    }
}

impl StrainGauge {
    /// Checks every field.
    pub fn validate(&self, p: &str) -> Result<()> {
        check::positive(p, "sensitivity", self.sensitivity, 10.0, "V/N")?;
        check::non_negative(p, "bias", self.bias, 5.0, "V")?;
        check::positive(p, "bandwidth", self.bandwidth, 1e6, "Hz")?;
        check::non_negative(p, "noise_rms", self.noise_rms, 0.1, "V")?;
        Ok(())
    }
}

/// The gauge in motion: its low-pass (advanced exactly) and the noise sample held on the noise
/// clock.
#[derive(Debug, Clone)]
pub(crate) struct Gauge {
    /// `e^{−2π·bandwidth·dt}` of the low-pass, dimensionless.
    decay: f64,
    /// Output at zero force, V.
    bias: f64,
    /// Gauge factor, V/N.
    sensitivity: f64,
    /// Output noise, V rms per noise sample.
    noise_rms: f64,
    /// The force through the low-pass, N.
    pub(crate) filtered: f64,
    /// The present noise sample, V.
    noise: f64,
}

impl Gauge {
    /// Settled at `force` (N), for the step `dt` (s).
    pub(crate) fn new(gauge: &StrainGauge, dt: f64, force: f64) -> Self {
        Self {
            decay: (-gauge.bandwidth * core::f64::consts::TAU * dt).exp(),
            bias: gauge.bias,
            sensitivity: gauge.sensitivity,
            noise_rms: gauge.noise_rms,
            filtered: force,
            noise: 0.0,
        }
    }

    /// The noiseless output for the present filtered force, V.
    pub(crate) fn settled_volts(&self) -> f64 {
        self.bias + self.sensitivity * self.filtered
    }

    /// Draws the next noise sample (a tick of the noise clock).
    #[inline]
    pub(crate) fn draw_noise(&mut self, rng: &mut ChaCha8Rng) {
        if self.noise_rms > 0.0 {
            let z: f64 = StandardNormal.sample(rng);
            self.noise = self.noise_rms * z;
        }
    }

    /// Advances the low-pass one step to the contact force `force` (N); returns the output, V.
    #[inline]
    pub(crate) fn step(&mut self, force: f64) -> f64 {
        self.filtered = force + (self.filtered - force) * self.decay;
        self.bias + self.sensitivity * self.filtered + self.noise
    }
}
