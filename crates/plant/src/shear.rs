//! The PVDF film in shear (§5.2.2): its response to the pad's tangential force, the motor's PWM
//! interference and the sensor's noise — what a slip detector reads besides the normal channel.
//!
//! §5.2.2: the film "can be polarized so that it is sensitive to shear forces as well as normal
//! forces", and "the shear response is generally much greater than the normal response" — "if
//! normal forces are converted to shear stresses, the signal-to-noise ratio could be improved
//! tenfold". We take that at its word: the shear channel is the film's own linear dynamics of
//! §3.2 (eq. (4) with the RC network, [`PvdfSensor::transfer_function`]) driven by
//! `shear_ratio × F_t`, F_t the tangential force on the instrumented pad; by linearity a second
//! instance of the exact discretization ([`FohBlock`]) whose output the simulator adds to the
//! normal channel's. Stick–slip micro-events (elements breaking loose, asperities, the
//! stick–slip oscillation of a sliding object) are steps and ripples in F_t, so they ring the
//! film's 6.8 kHz thickness mode.
//!
//! **PWM interference.** The 200 Hz bridge of §2.4 switches the full supply in microseconds; the
//! film's high-impedance input (1 MΩ, §2.3) picks up each edge capacitively. Each edge of the
//! bridge voltage adds `pwm_pickup × Δ(signed duty)` to a pickup state that decays with
//! `pwm_pickup_time_constant`: a train of spikes whose spectrum is the 200 Hz fundamental and
//! its harmonics, at the edges the firmware itself commands.
//!
//! **Noise.** White at the buffer output, drawn on the plant's noise clock and held, from a
//! seeded ChaCha8 generator of its own.

use crate::apparatus::{SimulationParams, steps_per};
use crate::error::{Result, check};
use crate::pvdf::{FohBlock, PvdfSensor};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// The shear channel's parameters: the apparatus file's optional `[shear]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ShearParams {
    /// Shear sensitivity relative to the normal one (the film's charge per newton of tangential
    /// force over its charge per newton of normal force). Range [0, 100]. Default 10 (§5.2.2:
    /// "much greater", "tenfold").
    pub shear_ratio: f64,
    /// PWM pickup: the spike at the film's output for a full off→on edge of the bridge, V.
    /// Range [0, 1]. Default 2 mV (a few pF of coupling from 15 V edges into 1 MΩ).
    pub pwm_pickup: f64,
    /// Decay time constant of each pickup spike, s. Range (0, 0.01]. Default 50 µs.
    pub pwm_pickup_time_constant: f64,
    /// Additional white noise of the shear electrode, V rms per noise-clock sample. Range
    /// [0, 0.1]. Default 50 µV (the normal channel's, [`PvdfSensor::noise_rms`]).
    pub noise_rms: f64,
}

impl Default for ShearParams {
    fn default() -> Self {
        Self {
            shear_ratio: 10.0,
            pwm_pickup: 2e-3,
            pwm_pickup_time_constant: 50e-6,
            noise_rms: 5e-5,
        }
    }
}

impl ShearParams {
    /// Checks every field; the error names the field path (`shear.shear_ratio`).
    pub fn validate(&self, p: &str) -> Result<()> {
        check::non_negative(p, "shear_ratio", self.shear_ratio, 100.0, "")?;
        check::non_negative(p, "pwm_pickup", self.pwm_pickup, 1.0, "V")?;
        check::positive(
            p,
            "pwm_pickup_time_constant",
            self.pwm_pickup_time_constant,
            0.01,
            "s",
        )?;
        check::non_negative(p, "noise_rms", self.noise_rms, 0.1, "V")?;
        Ok(())
    }
}

/// The shear channel in motion.
#[derive(Debug, Clone)]
pub struct ShearFilm {
    block: FohBlock<3>,
    ratio: f64,
    pickup: f64,
    pickup_decay: f64,
    noise_rms: f64,
    steps_per_noise: u64,
    noise_count: u64,
    noise: f64,
    emi: f64,
    last_bridge: f64,
    rng: ChaCha8Rng,
}

impl ShearFilm {
    /// Discretizes the film's dynamics at the simulation step. `seed` seeds the noise.
    pub fn new(
        film: &PvdfSensor,
        params: &ShearParams,
        sim: &SimulationParams,
        seed: u64,
    ) -> Result<Self> {
        film.validate("pvdf")?;
        params.validate("shear")?;
        let dt = sim.dt;
        Ok(Self {
            block: FohBlock::new(&film.transfer_function()?, dt)?,
            ratio: params.shear_ratio,
            pickup: params.pwm_pickup,
            pickup_decay: (-dt / params.pwm_pickup_time_constant).exp(),
            noise_rms: params.noise_rms,
            steps_per_noise: steps_per(
                1.0 / sim.noise_rate,
                dt,
                "simulation",
                "noise_rate (as its period)",
            )?,
            noise_count: 0,
            noise: 0.0,
            emi: 0.0,
            last_bridge: 0.0,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5_4ea),
        })
    }

    /// One step: the instrumented pad's tangential force `shear_force` (N, at the end of the
    /// step) and the bridge's signed conduction this step (`direction × duty`, in [−1, 1]);
    /// returns the shear channel's contribution to the film's output, V.
    #[inline]
    pub fn step(&mut self, shear_force: f64, bridge: f64) -> f64 {
        let film = self.block.step(self.ratio * shear_force);
        let b = if bridge.is_finite() {
            bridge.clamp(-1.0, 1.0)
        } else {
            0.0
        };
        self.emi = self.emi * self.pickup_decay + self.pickup * (b - self.last_bridge);
        self.last_bridge = b;
        if self.noise_count == 0 && self.noise_rms > 0.0 {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            self.noise = self.noise_rms * z;
        }
        self.noise_count += 1;
        if self.noise_count == self.steps_per_noise {
            self.noise_count = 0;
        }
        film + self.emi + self.noise
    }

    /// The film's part alone of the last output (no pickup, no noise), V.
    pub fn film_output(&self) -> f64 {
        self.block.output()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::apparatus::Apparatus;

    #[test]
    fn shear_channel_is_ratio_times_the_normal_channel() {
        // Same film dynamics, input scaled: the response to a tangential force ramp is
        // shear_ratio × the normal channel's response to the same ramp (linearity).
        let a = Apparatus::rhino_xr1();
        let quiet = ShearParams {
            pwm_pickup: 0.0,
            noise_rms: 0.0,
            ..ShearParams::default()
        };
        let mut s = ShearFilm::new(&a.pvdf, &quiet, &a.simulation, 0).unwrap();
        let mut n: FohBlock<3> =
            FohBlock::new(&a.pvdf.transfer_function().unwrap(), a.simulation.dt).unwrap();
        for k in 0..500 {
            let f = 30.0 * k as f64 * a.simulation.dt;
            let ys = s.step(f, 0.0);
            let yn = n.step(f);
            assert!((ys - quiet.shear_ratio * yn).abs() < 1e-12, "{ys} vs {yn}");
        }
        // Low-frequency slope: a force ramp of a N/s gives R d a (module docs of pvdf).
        let slope = a.pvdf.input_resistance * a.pvdf.charge_sensitivity * 30.0;
        assert!((s.film_output() - quiet.shear_ratio * slope).abs() < 1e-3 * slope * 10.0);
    }

    #[test]
    fn pwm_edges_spike_and_decay() {
        let a = Apparatus::rhino_xr1();
        let p = ShearParams {
            noise_rms: 0.0,
            shear_ratio: 0.0,
            ..ShearParams::default()
        };
        let mut s = ShearFilm::new(&a.pvdf, &p, &a.simulation, 0).unwrap();
        let y0 = s.step(0.0, 1.0);
        assert!((y0 - p.pwm_pickup).abs() < 1e-15);
        let tau = p.pwm_pickup_time_constant;
        let dt = a.simulation.dt;
        let mut y = 0.0;
        for _ in 0..10 {
            y = s.step(0.0, 1.0);
        }
        let want = p.pwm_pickup * (-10.0 * dt / tau).exp();
        assert!((y - want).abs() < 1e-12, "{y} vs {want}");
        let off = s.step(0.0, 0.0);
        assert!(off < 0.0, "the off edge spikes the other way");
    }

    #[test]
    fn bad_parameters_name_the_field() {
        let p = ShearParams {
            shear_ratio: -1.0,
            ..ShearParams::default()
        };
        assert!(
            p.validate("shear")
                .unwrap_err()
                .to_string()
                .contains("shear.shear_ratio")
        );
    }
}
