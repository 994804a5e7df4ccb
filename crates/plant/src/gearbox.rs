//! The gearbox: ratio, self-locking friction, static and Coulomb friction, and backlash.
//!
//! The gearbox "isolates forces exerted on the gripping surfaces from the motor. As a result,
//! deactivating the motor causes the gripper jaws to lock in position" (§2.1). We model it as a
//! lossy gear whose friction grows with the load it carries, referred to the motor shaft: with
//! the load torque `τ_L = n·F_link` (n the jaw-tip travel per motor radian), moving costs
//! `τ_c + (1/η(ω) − 1)|τ_L|` of friction against the motion and sticking holds up to
//! `τ_s + (1/η_s − 1)|τ_L|`. Driving the load then takes `τ_L/η + τ_c`, and because `η < 1/2`
//! the load alone can never turn the motor (back-driving efficiency `2 − 1/η < 0`): the jaws hold
//! when the motor is off, and opening against the grip still needs `(1/η − 2)|τ_L|` of motor
//! torque.
//!
//! **Efficiency: a self-locking worm, not a brake.** A single-start worm of lead angle λ ≈ 3°
//! in a bronze wheel (μ ≈ 0.12, friction angle φ ≈ 6.8°) drives with `tan λ / tan(λ + φ)` ≈ 0.30
//! and, since φ > λ, cannot be driven back (`tan(λ − φ) < 0`); with the gearmotor's spur stages
//! and the linkage pins (≈ 0.7 together) the drive's forward efficiency is η ≈ 0.2, and at
//! break-away (μ_s ≈ 0.14) η_s ≈ 0.18. Typical small worm gearmotors run at 0.15–0.45.
//!
//! Why not the η ≈ 3 % that Fig. 18's plateaus suggest? Read as motor stalls, 100 mV for 7 V and
//! 30 mV for 2 V are 0.65 N per volt of drive, and a proportional loop on such a drive stops
//! where `0.65 N/V · K · 22 mV/N · (r − F) = F`: 19 % short at K = 300. §3.1's closed-loop facts
//! ("the system can track step inputs without steady-state error", instability near K = 500) and
//! §4.2's tests need a drive whose stall force per volt is several times larger — and the PWM's
//! full-voltage pulses ([`crate::power`], [`crate::motor`]) make the static stall irrelevant in
//! closed loop anyway: every pulse carries the full 1 A, and the drive ratchets forward for any
//! duty as long as `η_s K_t · 1 A / n` (≈ 55 N here) exceeds the load. The simulator therefore
//! does not reproduce Fig. 18's levels; `piezogrip_sim::experiments` says so with the numbers.
//!
//! Simulated, not only argued: with `efficiency = creep_efficiency = 0.03` and
//! `static_efficiency = 0.027` (an apparatus file, `piezogrip experiments --apparatus FILE`) the
//! Fig. 18 responses reach 153 mV and 43 mV at 2 s — still rising, ratcheting toward the ≈ 8 N
//! the full-current pulses can push through such a gear — while the 0.45 → 2.7 N step stops
//! 7.2 % short after 2 s, the proportional loop's stability limit moves from K ≈ 535 to 994 and
//! Test 1's PD rise becomes 22 times the P-only rise. At η = 0.05: 247 mV / 64 mV, 4.5 % short,
//! K ≈ 940. No efficiency brings all four of §3.1's facts together.
//!
//! **Backlash.** "About 0.2 radians of backlash due to the gear box and linkages" (§2.1), taken at
//! the gearbox output shaft; at the jaw tip it is `0.2 rad × output lever` (5 mm). It lets the jaw
//! leave the drive's closing flank (rebound, contact loss) without the self-locking drive moving.

use crate::error::{Result, check};
use crate::motor::Motor;
use serde::{Deserialize, Serialize};

/// Gearbox parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gearbox {
    /// Motor revolutions per output revolution. Typical 50–1000 for a gripper gearmotor; range
    /// [1, 1e5]. Default 320: with the 25 mm output lever the jaw closes at ≈ 41 mm/s unloaded at
    /// 15 V, which with eq. (3)'s gain sets the contact stiffness (see [`crate::linkage`]).
    pub ratio: f64,
    /// Backlash at the output shaft, rad. Range [0, 1]. Default 0.2 rad (§2.1).
    pub backlash: f64,
    /// Forward efficiency while sliding fast (|ω| ≫ `stribeck_speed`), in (0, 0.5) for a
    /// self-locking gear (back-driving efficiency `2 − 1/η < 0`). Typical 0.15–0.45 for a small
    /// worm gearmotor. Default 0.2: worm (≈ 0.30) × spur stages and linkage (≈ 0.7), module docs.
    pub efficiency: f64,
    /// Efficiency while creeping (|ω| → 0), in (0, efficiency]. Default 0.2, the same: the
    /// ratcheting PWM drive never creeps slowly enough for a Stribeck rise of friction to matter,
    /// and a lower value only adds droop to the continuous amplifier.
    pub creep_efficiency: f64,
    /// Motor speed at which the efficiency is halfway from creep to running, rad/s. Range
    /// (0, 1e5]. Default 100 rad/s (a fifth of the unloaded speed at 15 V); unused while
    /// `creep_efficiency == efficiency`.
    pub stribeck_speed: f64,
    /// Efficiency at break-away (static friction), in (0, creep_efficiency]. Default 0.18: a
    /// static friction coefficient ≈ 15 % above the sliding one (μ_s ≈ 0.14 against 0.12).
    pub static_efficiency: f64,
    /// Load-independent sliding friction at the motor shaft (seals, bearings, worm preload), N·m.
    /// Range [0, 1]. Default 1.2·10⁻⁴ N·m (0.07 V of drive at 15 Ω and 0.025 N·m/A; typical
    /// 0.5–5 % of a small motor's stall torque).
    pub coulomb_torque: f64,
    /// Load-independent break-away friction at the motor shaft, N·m, ≥ coulomb_torque. Range
    /// [0, 1]. Default 1.5·10⁻⁴ N·m (0.09 V of drive): with the brush film's 1.9 V it makes the
    /// continuous amplifier's ≈ 2 V dead zone in free air (Fig. 16); the PWM's 1 A pulses break
    /// it away at any duty (Fig. 17).
    pub static_torque: f64,
    /// Whether the load torque reaches the motor through the gear (true in the real apparatus).
    /// `false` is the thesis's idealization behind eq. (3) (§3.1: "small steady-state forces
    /// require no motor torque"): the gear carries the whole load and the jaw travel is
    /// kinematic in the motor angle — used by [`crate::Apparatus::linearized`].
    pub load_on_motor: bool,
}

impl Default for Gearbox {
    fn default() -> Self {
        Self {
            ratio: 320.0,
            backlash: 0.2,
            efficiency: 0.2,
            creep_efficiency: 0.2,
            stribeck_speed: 100.0,
            static_efficiency: 0.18,
            coulomb_torque: 1.2e-4,
            static_torque: 1.5e-4,
            load_on_motor: true,
        }
    }
}

impl Gearbox {
    /// Checks every field.
    pub fn validate(&self, p: &str) -> Result<()> {
        check::range(p, "ratio", self.ratio, 1.0, 1e5, false, "in [1, 1e5]")?;
        check::non_negative(p, "backlash", self.backlash, 1.0, "rad")?;
        check::range(
            p,
            "efficiency",
            self.efficiency,
            0.0,
            0.4999,
            true,
            "in (0, 0.5) (self-locking, §2.1)",
        )?;
        check::range(
            p,
            "creep_efficiency",
            self.creep_efficiency,
            0.0,
            self.efficiency,
            true,
            "in (0, efficiency]",
        )?;
        check::positive(p, "stribeck_speed", self.stribeck_speed, 1e5, "rad/s")?;
        check::range(
            p,
            "static_efficiency",
            self.static_efficiency,
            0.0,
            self.creep_efficiency,
            true,
            "in (0, creep_efficiency]",
        )?;
        check::non_negative(p, "coulomb_torque", self.coulomb_torque, 1.0, "N·m")?;
        check::range(
            p,
            "static_torque",
            self.static_torque,
            self.coulomb_torque,
            1.0,
            false,
            "in [coulomb_torque, 1] N·m",
        )?;
        Ok(())
    }
}

/// Where the jaw tip sits against the drive's two flanks, jaw-tip metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Flanks {
    /// How far the closing flank has advanced past the jaw tip, m (> 0: pushing it closed).
    pub(crate) closing: f64,
    /// How far the jaw tip is past the opening flank, m (> 0: pulled open).
    pub(crate) opening: f64,
    /// Speed of the drive's output at the jaw tip, m/s.
    pub(crate) speed: f64,
}

/// The motor rotor and the self-locking gear in motion: the stick–slip (Karnopp) friction law
/// whose thresholds grow with the load, and the backlash between the drive's flanks.
#[derive(Debug, Clone)]
pub(crate) struct GearTrain {
    /// Jaw-tip travel per motor radian n (output lever / ratio), m/rad.
    n: f64,
    /// Backlash at the jaw tip (output backlash × lever), m.
    backlash: f64,
    /// `dt / rotor inertia`, s/(kg·m²).
    dt_inv_j: f64,
    /// Viscous loss at the motor shaft, N·m·s/rad.
    b: f64,
    /// Forward efficiency running, dimensionless.
    eta_run: f64,
    /// Forward efficiency creeping, dimensionless.
    eta_creep: f64,
    /// Speed halfway from creep to running efficiency, rad/s.
    stribeck: f64,
    /// `1/η − 1` when the efficiency does not depend on speed, dimensionless.
    kappa_const: Option<f64>,
    /// `1/η_s − 1` at break-away, dimensionless.
    kappa_s: f64,
    /// Load-independent sliding friction, N·m.
    tau_c: f64,
    /// Load-independent break-away friction, N·m.
    tau_s: f64,
    /// Whether the load torque reaches the motor.
    load_on_motor: bool,
    /// Motor angle, rad (positive closes).
    pub(crate) theta: f64,
    /// Motor speed, rad/s.
    pub(crate) omega: f64,
    /// Whether the gear is stuck (static friction holds).
    stuck: bool,
}

impl GearTrain {
    /// At rest and stuck at motor angle `theta` (rad), for the step `dt` (s).
    pub(crate) fn new(
        gearbox: &Gearbox,
        motor: &Motor,
        output_lever: f64,
        theta: f64,
        dt: f64,
    ) -> Self {
        Self {
            n: output_lever / gearbox.ratio,
            backlash: gearbox.backlash * output_lever,
            dt_inv_j: dt * (1.0 / motor.rotor_inertia),
            b: motor.viscous_friction,
            eta_run: gearbox.efficiency,
            eta_creep: gearbox.creep_efficiency,
            stribeck: gearbox.stribeck_speed,
            kappa_const: if gearbox.efficiency == gearbox.creep_efficiency {
                Some(1.0 / gearbox.efficiency - 1.0)
            } else {
                None
            },
            kappa_s: 1.0 / gearbox.static_efficiency - 1.0,
            tau_c: gearbox.coulomb_torque,
            tau_s: gearbox.static_torque,
            load_on_motor: gearbox.load_on_motor,
            theta,
            omega: 0.0,
            stuck: true,
        }
    }

    /// The flanks against the jaw tip at `x_jaw` (m), with the clutch having slipped `slip` (m).
    #[inline]
    pub(crate) fn flanks(&self, slip: f64, x_jaw: f64) -> Flanks {
        let x_g = self.n * self.theta - slip;
        Flanks {
            closing: x_g - x_jaw,
            opening: x_jaw - x_g - self.backlash,
            speed: self.n * self.omega,
        }
    }

    /// Advances the rotor one step `dt` (s, the one it was built for) under the motor torque `tau_m` (N·m) and the linkage
    /// force `f_link` (N) on the output.
    #[inline]
    pub(crate) fn step(&mut self, tau_m: f64, f_link: f64, dt: f64) {
        let tau_l = if self.load_on_motor {
            self.n * f_link
        } else {
            0.0
        };
        let applied = tau_m - tau_l;
        let kappa = match self.kappa_const {
            Some(k) => k,
            None => {
                let w_abs = self.omega.abs();
                let eta = self.eta_creep
                    + (self.eta_run - self.eta_creep) * w_abs / (w_abs + self.stribeck);
                1.0 / eta - 1.0
            }
        };
        let kinetic = self.tau_c + kappa * tau_l.abs();
        let holding = self.tau_s + self.kappa_s * tau_l.abs();
        if self.stuck || self.omega == 0.0 {
            if applied.abs() <= holding {
                self.omega = 0.0;
                self.stuck = true;
            } else {
                self.stuck = false;
                self.omega = self.dt_inv_j * (applied - kinetic.copysign(applied));
            }
        } else {
            let w = self.omega
                + self.dt_inv_j * (applied - self.b * self.omega - kinetic.copysign(self.omega));
            if w * self.omega <= 0.0 && applied.abs() <= holding {
                self.omega = 0.0;
                self.stuck = true;
            } else {
                self.omega = w;
            }
        }
        self.theta += self.omega * dt;
    }
}
