//! The PVDF rate-of-force sensor (§2.3, §3.2) and its input network and buffer (Fig. 14).
//!
//! The film is a charge generator `q = d·F_film` behind the film's thickness-mode resonance
//! (eq. (4)'s denominator: ω_n = √1.8·10⁹ = 42 426 rad/s, ζ = 1.4·10⁴/(2 ω_n) = 0.165 — the text's
//! "damping ratio of 0.3" does not match the printed coefficient, and its "25 kHz" mode is not
//! 42·10³ rad/s = 6.8 kHz; we use eq. (4) as printed). The buffer reads the voltage across the
//! 1 MΩ input resistor in parallel with the film's 10 pF, so
//! `v = G_b R d s F_film / (1 + s R C)`, and in all
//!
//! `H(s) = G_b R d ω_n² s / ((s² + 2ζω_n s + ω_n²)(1 + s R C))`  (V per N).
//!
//! `d = 1.222·10⁻¹¹ C/N` makes the low-frequency slope eq. (4)'s 10⁶/1.8·10⁹ s per volt of the
//! 22 mV/N force signal (an effective 12 pC/N for a small spot of 52 µm film, the right order
//! for PVDF's d33 ≈ 30 pC/N). With `input_capacitance = 0` the network is a pure current-to-voltage
//! conversion and H is exactly eq. (4); with the film's 10 pF it adds the first-order pole at
//! 1/RC = 10⁵ rad/s (16 kHz) that §2.3 describes ("a first-order bandpass network").
//!
//! **Surface mode (§3.2).** Unloaded, the film also rings at 2 kHz ("oscillations of the surface
//! after the unloading process"); preload suppresses it. We add a band-pass at
//! `surface_mode_frequency` whose output is weighted by `exp(−F/surface_mode_preload)`: it shows
//! at first touch and when contact is lost, and vanishes in a grip.
//!
//! **Drift (Chapter I).** The film's absolute (DC) output — what a charge amplifier would read —
//! is `(d F + p A ΔT)/C + drift·t`: pyroelectric charge from the temperature change and a slow
//! charge drift. A 0.01 K/s warm-up moves it by 54 V per kelvin against 1.2 V per newton, which is
//! why "the PVDF transducer was found to be troublesome for absolute force feedback" and is used
//! for rate only. The rate output carries the pyroelectric *current* `p A dT/dt` through R, a few
//! microvolts.

use crate::error::{Result, check};
use piezogrip_lti::{Poly, StateSpace, TransferFunction};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// PVDF sensor parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PvdfSensor {
    /// Buffer input resistor, Ω. Range (0, 1e12]. Default 1 MΩ (§2.3).
    pub input_resistance: f64,
    /// Film capacitance across the input, F. Range [0, 1e-6]. Default 10 pF (§2.3). 0 gives
    /// eq. (4) exactly.
    pub input_capacitance: f64,
    /// Effective charge sensitivity d, C/N. Range (0, 1e-6]. Default 1.2222·10⁻¹¹ (eq. (4)'s
    /// slope, module docs).
    pub charge_sensitivity: f64,
    /// Thickness-mode natural frequency, rad/s. Range (0, 1e8]. Default 42 426.4 (eq. (4)).
    pub natural_frequency: f64,
    /// Thickness-mode damping ratio. Range (0, 10]. Default 0.16499 (eq. (4)).
    pub damping_ratio: f64,
    /// Gain of the buffer of Fig. 14, V/V. Range [-1e4, 1e4], non-zero. Default 1 (eq. (4)
    /// "includes the buffer amplifier", §3).
    pub buffer_gain: f64,
    /// Unloaded surface mode, Hz. Range (0, 1e7]. Default 2 kHz (§3.2).
    pub surface_mode_frequency: f64,
    /// Its damping ratio. Range (0, 10]. Default 0.05 (it rings for many cycles in Fig. 21).
    pub surface_mode_damping: f64,
    /// Its low-frequency slope relative to the thickness mode's. Range [0, 100]. Default 0.5.
    pub surface_mode_gain: f64,
    /// Contact force that suppresses it by 1/e, N. Range (0, 100]. Default 0.2 N.
    pub surface_mode_preload: f64,
    /// White noise at the buffer output, V rms per noise-clock sample. Range [0, 0.1]. Default
    /// 50 µV.
    pub noise_rms: f64,
    /// Pyroelectric coefficient, C/(m²·K). Range [0, 1e-3]. Default 27·10⁻⁶ (PVDF).
    pub pyroelectric_coefficient: f64,
    /// Electrode (sensitive spot) area, m². Range (0, 1]. Default 2·10⁻⁵ m² (a 5 mm spot on the
    /// 1.5 cm film of the appendix).
    pub electrode_area: f64,
    /// Rate of change of the film temperature, K/s. Range [-10, 10]. Default 0.01 K/s (the
    /// finger warming in the hand-built rig).
    pub temperature_rate: f64,
    /// Slow drift of the absolute output, V/s. Range [-100, 100]. Default 0.5 V/s.
    pub charge_drift: f64,
}

impl Default for PvdfSensor {
    fn default() -> Self {
        Self {
            input_resistance: 1.0e6,
            input_capacitance: 10.0e-12,
            charge_sensitivity: 1.0e6 / 1.8e9 * 0.022 / 1.0e6,
            natural_frequency: 42_426.406_871_192_85,
            damping_ratio: 0.164_991_582_276_861,
            buffer_gain: 1.0,
            surface_mode_frequency: 2000.0,
            surface_mode_damping: 0.05,
            surface_mode_gain: 0.5,
            surface_mode_preload: 0.2,
            noise_rms: 5.0e-5,
            pyroelectric_coefficient: 27.0e-6,
            electrode_area: 2.0e-5,
            temperature_rate: 0.01,
            charge_drift: 0.5,
        }
    }
}

impl PvdfSensor {
    /// Checks every field.
    pub fn validate(&self, p: &str) -> Result<()> {
        check::positive(p, "input_resistance", self.input_resistance, 1e12, "Ω")?;
        check::non_negative(p, "input_capacitance", self.input_capacitance, 1e-6, "F")?;
        check::positive(
            p,
            "charge_sensitivity",
            self.charge_sensitivity,
            1e-6,
            "C/N",
        )?;
        check::positive(p, "natural_frequency", self.natural_frequency, 1e8, "rad/s")?;
        check::positive(p, "damping_ratio", self.damping_ratio, 10.0, "")?;
        check::range(
            p,
            "buffer_gain",
            self.buffer_gain,
            -1e4,
            1e4,
            false,
            "in [-1e4, 1e4], non-zero",
        )?;
        if self.buffer_gain == 0.0 {
            return Err(crate::Error::OutOfRange {
                parameter: format!("{p}.buffer_gain"),
                value: 0.0,
                allowed: "in [-1e4, 1e4], non-zero".into(),
            });
        }
        check::positive(
            p,
            "surface_mode_frequency",
            self.surface_mode_frequency,
            1e7,
            "Hz",
        )?;
        check::positive(
            p,
            "surface_mode_damping",
            self.surface_mode_damping,
            10.0,
            "",
        )?;
        check::non_negative(p, "surface_mode_gain", self.surface_mode_gain, 100.0, "")?;
        check::positive(
            p,
            "surface_mode_preload",
            self.surface_mode_preload,
            100.0,
            "N",
        )?;
        check::non_negative(p, "noise_rms", self.noise_rms, 0.1, "V")?;
        check::non_negative(
            p,
            "pyroelectric_coefficient",
            self.pyroelectric_coefficient,
            1e-3,
            "C/(m²·K)",
        )?;
        check::positive(p, "electrode_area", self.electrode_area, 1.0, "m²")?;
        check::range(
            p,
            "temperature_rate",
            self.temperature_rate,
            -10.0,
            10.0,
            false,
            "in [-10, 10] K/s",
        )?;
        check::range(
            p,
            "charge_drift",
            self.charge_drift,
            -100.0,
            100.0,
            false,
            "in [-100, 100] V/s",
        )?;
        Ok(())
    }

    /// `H(s)`, buffer volts per newton of contact force (module docs).
    pub fn transfer_function(&self) -> Result<TransferFunction> {
        let wn = self.natural_frequency;
        let g = self.buffer_gain * self.input_resistance * self.charge_sensitivity * wn * wn;
        let mode = Poly::from_descending(&[1.0, 2.0 * self.damping_ratio * wn, wn * wn]);
        let rc = self.input_resistance * self.input_capacitance;
        let den = &mode * &Poly::from_descending(&[rc, 1.0]);
        Ok(TransferFunction::new(
            Poly::from_descending(&[g, 0.0]),
            den,
        )?)
    }

    /// The surface mode's transfer function before its preload weighting, V per N.
    pub fn surface_transfer_function(&self) -> Result<TransferFunction> {
        let w = self.surface_mode_frequency * core::f64::consts::TAU;
        let g = self.surface_mode_gain
            * self.buffer_gain
            * self.input_resistance
            * self.charge_sensitivity
            * w
            * w;
        let den = Poly::from_descending(&[1.0, 2.0 * self.surface_mode_damping * w, w * w]);
        Ok(TransferFunction::new(
            Poly::from_descending(&[g, 0.0]),
            den,
        )?)
    }

    /// The largest integrator step that gives six samples per period of the faster of the two
    /// oscillatory modes, s, and the mode's name.
    pub fn max_step(&self) -> (f64, &'static str) {
        let damped = |w: f64, z: f64| if z < 1.0 { w * (1.0 - z * z).sqrt() } else { w };
        let thick = damped(self.natural_frequency, self.damping_ratio);
        let surf = damped(
            self.surface_mode_frequency * core::f64::consts::TAU,
            self.surface_mode_damping,
        );
        let (w, name) = if thick >= surf {
            (thick, "PVDF thickness mode of eq. (4)")
        } else {
            (surf, "PVDF surface mode of §3.2")
        };
        (core::f64::consts::TAU / w / 6.0, name)
    }
}

/// The film, its RC network and buffer in motion: the thickness mode (eq. (4) with the RC pole)
/// and the surface mode, both by exact first-order-hold discretization with the force linear
/// across the step; the pyroelectric current, the drifting absolute output and the noise sample
/// held on the noise clock.
#[derive(Debug, Clone)]
pub(crate) struct Film {
    /// H(s) of eq. (4) with the network, V per N.
    thickness: FohBlock<3>,
    /// The surface mode before its preload weighting, V per N.
    surface: FohBlock<2>,
    /// Whether there is a surface mode (gain > 0).
    surface_on: bool,
    /// Whether the surface mode was advanced last step (it rests above `surface_cutoff`).
    surface_active: bool,
    /// 1 / surface-mode preload, 1/N.
    inv_preload: f64,
    /// Force above which the surface mode's weight `e^{−F/preload}` is below e^{−10}, N.
    surface_cutoff: f64,
    /// Pyroelectric current through the input resistor times the buffer gain, V.
    pyro_rate_volts: f64,
    /// Absolute output per newton, d / C, V/N.
    abs_per_newton: f64,
    /// Absolute output per kelvin, p A / C, V/K.
    abs_per_kelvin: f64,
    /// Film temperature rate, K/s.
    temp_rate: f64,
    /// Charge drift of the absolute output, V/s.
    drift: f64,
    /// Buffer noise, V rms per noise sample.
    noise_rms: f64,
    /// The present noise sample, V.
    noise: f64,
}

impl Film {
    /// Discretized at `dt` (s) and settled at `force` (N).
    pub(crate) fn new(p: &PvdfSensor, dt: f64, force: f64) -> Result<Self> {
        let c_abs = p.input_capacitance.max(1e-12);
        let mut film = Self {
            thickness: FohBlock::new(&p.transfer_function()?, dt)?,
            surface: FohBlock::new(&p.surface_transfer_function()?, dt)?,
            surface_on: p.surface_mode_gain > 0.0,
            surface_active: true,
            inv_preload: 1.0 / p.surface_mode_preload,
            surface_cutoff: 10.0 * p.surface_mode_preload,
            pyro_rate_volts: p.pyroelectric_coefficient
                * p.electrode_area
                * p.temperature_rate
                * p.input_resistance
                * p.buffer_gain,
            abs_per_newton: p.charge_sensitivity / c_abs,
            abs_per_kelvin: p.pyroelectric_coefficient * p.electrode_area / c_abs,
            temp_rate: p.temperature_rate,
            drift: p.charge_drift,
            noise_rms: p.noise_rms,
            noise: 0.0,
        };
        film.thickness.settle(force);
        film.surface.settle(force);
        Ok(film)
    }

    /// The buffer output at rest (only the pyroelectric current), V.
    pub(crate) fn settled_rate(&self) -> f64 {
        self.pyro_rate_volts
    }

    /// The absolute output at time 0 for the force `force` (N), V.
    pub(crate) fn settled_absolute(&self, force: f64) -> f64 {
        self.abs_per_newton * force
    }

    /// Draws the next noise sample (a tick of the noise clock).
    #[inline]
    pub(crate) fn draw_noise(&mut self, rng: &mut ChaCha8Rng) {
        if self.noise_rms > 0.0 {
            let z: f64 = StandardNormal.sample(rng);
            self.noise = self.noise_rms * z;
        }
    }

    /// Advances one step to the contact force `force` from `previous_force` (N), ending at time
    /// `t` (s). Returns the buffer output (before the rails) and the absolute output, V.
    #[inline]
    pub(crate) fn step(&mut self, force: f64, previous_force: f64, t: f64) -> (f64, f64) {
        let mut rate = self.thickness.step(force);
        // The surface mode is weighted by e^{−F/preload}: above `surface_cutoff` (e^{−10}) it is
        // not advanced, and it restarts at rest when the force falls back below.
        if self.surface_on {
            if force < self.surface_cutoff {
                if !self.surface_active {
                    self.surface.settle(previous_force);
                    self.surface_active = true;
                }
                let s = self.surface.step(force);
                rate += if force == 0.0 {
                    s
                } else {
                    s * (-force * self.inv_preload).exp()
                };
            } else {
                self.surface_active = false;
            }
        }
        rate += self.pyro_rate_volts + self.noise;
        let absolute =
            self.abs_per_newton * force + self.abs_per_kelvin * self.temp_rate * t + self.drift * t;
        (rate, absolute)
    }
}

/// An exactly discretized (first-order hold) SISO block with at most `N` states, on fixed arrays
/// so the simulator's step does not allocate.
#[derive(Debug, Clone, PartialEq)]
pub struct FohBlock<const N: usize> {
    n: usize,
    phi: [[f64; N]; N],
    g1: [f64; N],
    g2: [f64; N],
    c: [f64; N],
    d: f64,
    a_inv_b: [f64; N],
    x: [f64; N],
    u_prev: f64,
}

impl<const N: usize> FohBlock<N> {
    /// Discretizes `tf` (order ≤ N) with step `dt` using lti's exact first-order-hold blocks.
    pub fn new(tf: &TransferFunction, dt: f64) -> Result<Self> {
        let ss = StateSpace::from_tf(tf)?;
        let n = ss.order();
        assert!(n <= N, "block order {n} exceeds {N}");
        let (phi, g1, g2) = ss.foh_blocks(dt);
        let mut b = Self {
            n,
            phi: [[0.0; N]; N],
            g1: [0.0; N],
            g2: [0.0; N],
            c: [0.0; N],
            d: ss.d,
            a_inv_b: [0.0; N],
            x: [0.0; N],
            u_prev: 0.0,
        };
        for i in 0..n {
            for j in 0..n {
                b.phi[i][j] = phi[(i, j)];
            }
            b.g1[i] = g1[i];
            b.g2[i] = g2[i];
            b.c[i] = ss.c[i];
        }
        // Steady state for a constant input u: x = −A⁻¹ B u.
        if let Some(ainv) = ss.a.clone().try_inverse() {
            let v = ainv * &ss.b;
            for i in 0..n {
                b.a_inv_b[i] = -v[i];
            }
        }
        Ok(b)
    }

    /// Puts the block at rest with the constant input `u`.
    pub fn settle(&mut self, u: f64) {
        for i in 0..self.n {
            self.x[i] = self.a_inv_b[i] * u;
        }
        self.u_prev = u;
    }

    /// Advances one step with the input moving linearly from the last input to `u`; returns the
    /// output at the end of the step.
    #[inline]
    pub fn step(&mut self, u: f64) -> f64 {
        // Loops run over the full N (unused entries are zero) so they unroll.
        let du = u - self.u_prev;
        let mut next = [0.0; N];
        for (i, out) in next.iter_mut().enumerate() {
            let mut acc = self.g1[i] * self.u_prev + self.g2[i] * du;
            for j in 0..N {
                acc += self.phi[i][j] * self.x[j];
            }
            *out = acc;
        }
        self.x = next;
        self.u_prev = u;
        self.output()
    }

    /// The present output.
    #[inline]
    pub fn output(&self) -> f64 {
        let mut y = self.d * self.u_prev;
        for i in 0..N {
            y += self.c[i] * self.x[i];
        }
        y
    }

    /// The state vector (first `order()` entries meaningful).
    pub fn state(&self) -> &[f64; N] {
        &self.x
    }

    /// Number of states.
    pub fn order(&self) -> usize {
        self.n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use piezogrip_lti::C64;

    #[test]
    fn without_capacitance_h_is_eq4_on_the_adder_scale() {
        let s = PvdfSensor {
            input_capacitance: 0.0,
            ..PvdfSensor::default()
        };
        // H is per newton; eq. (4) per volt of the 22 mV/N force signal.
        let h = s.transfer_function().unwrap();
        let r = piezogrip_thesis::rate_sensor();
        for w in [10.0, 1e3, 4.2e4, 1e6] {
            let z = C64::new(0.0, w);
            let a = h.eval(z) / 0.022;
            let b = r.eval(z);
            assert!((a - b).norm() < 1e-9 * b.norm(), "w = {w}: {a} vs {b}");
        }
    }

    #[test]
    fn ramp_response_is_exact_second_order_step() {
        // A force ramp a·t through H = g s ω²/(s² + 2ζω s + ω²) (no RC) gives g·a times the
        // standard second-order step response 1 − e^{−ζωt}(cos ω_d t + ζ/√(1−ζ²) sin ω_d t).
        let s = PvdfSensor {
            input_capacitance: 0.0,
            ..PvdfSensor::default()
        };
        let (w, z) = (s.natural_frequency, s.damping_ratio);
        let g = s.buffer_gain * s.input_resistance * s.charge_sensitivity;
        let dt = 2e-5;
        let mut b: FohBlock<3> = FohBlock::new(&s.transfer_function().unwrap(), dt).unwrap();
        let a = 50.0; // N/s
        let wd = w * (1.0 - z * z).sqrt();
        for k in 1..200 {
            let t = k as f64 * dt;
            let y = b.step(a * t);
            let want = g
                * a
                * (1.0
                    - (-z * w * t).exp()
                        * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin()));
            assert!((y - want).abs() < 1e-9 * g * a, "t = {t}: {y} vs {want}");
        }
    }

    #[test]
    fn rc_network_first_order_response() {
        // The network alone, v = R d s F/(1 + sRC): a force ramp a·t gives R d a (1 − e^{−t/RC}).
        let r = 1e6;
        let c = 10e-12;
        let d = 1.2e-11;
        let tf = TransferFunction::new(
            Poly::from_descending(&[r * d, 0.0]),
            Poly::from_descending(&[r * c, 1.0]),
        )
        .unwrap();
        let dt = 2e-6;
        let mut b: FohBlock<3> = FohBlock::new(&tf, dt).unwrap();
        for k in 1..100 {
            let t = k as f64 * dt;
            let y = b.step(7.0 * t);
            let want = r * d * 7.0 * (1.0 - (-t / (r * c)).exp());
            assert!((y - want).abs() < 1e-12, "{y} vs {want}");
        }
    }
}
