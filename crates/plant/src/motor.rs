//! The permanent-magnet DC motor of the Rhino XR-1 gripper, with its commutator voltage drop.
//!
//! `L di/dt = v − (R_a + R_s) i − K_e ω − V_b·sgn(i)`, `J ω' = K_t i − b ω − τ_gear` (SI units, so
//! `K_e = K_t`). `R_s` is the 10 Ω series resistor of the power stage (§2.4).
//!
//! **Where the numbers come from (eq. (3)).** We read `G(s) = 830 (s+5.2) / (s (s+100)(s+50)(s+15))`
//! as (power-stage input lag, 100 rad/s) × (motor, 50 rad/s) × (integrator: jaw travel from motor
//! speed through the gear) × (viscoelastic contact, `k (s+5.2)/(s+15)`) × gains. With the load
//! carried by the self-locking gearbox (the thesis's own idealization, §3.1: "small steady-state
//! forces require no motor torque"), the motor's speed per volt is
//! `K_t / ((L s + R)(J s + b) + K_t²)` with `R = R_a + R_s = 15 Ω`. Choosing
//! - `R_a = 5 Ω`: with the 10 Ω resistor the 15 V stall current is 1 A, inside the supply's
//!   1.5 A — the reason the thesis gives for the resistor (§2.4);
//! - `K_t = 0.025 N·m/A`: a small 12 V motor running ≈ 4700 rpm unloaded at 12 V;
//! - `L = 3 mH`: a 5 Ω armature of that size has 1–5 mH (`L/R_a` ≈ 0.6 ms);
//! - `b/J = 5 s⁻¹`: the bearing and brush viscous loss is small beside the back-EMF damping;
//! - the slow root at −50 rad/s: `J = K_t² / (50 R − R b/J + 50 L b/J − 2500 L)`,
//!
//! gives `J = 9.353·10⁻⁷ kg·m²`, `b = 4.676·10⁻⁶ N·m·s/rad` and the electrical root at
//! −4955 rad/s, far above the loop. Eq. (3)'s 100 rad/s pole cannot be the armature's — it would
//! take `L = 150 mH`, thirty times what a motor of this size has — so it is the power stage's
//! input lag ([`crate::PowerStage::input_time_constant`], 10 ms).
//!
//! **Why the small inductance matters (§3.1, Fig. 17).** With `L/R` = 0.2 ms ≪ the 5 ms PWM
//! period, each pulse carries the full `(15 V − E)/15 Ω` ≈ 1 A for its duration and the current
//! dies out between pulses at small duty: the mean torque still follows the duty (so G(s) is
//! linear), but the *peak* torque of every pulse is the full 0.024 N·m. "The bursts of power jerk
//! the motor into action, removing the problem of static friction" (§3.1): no static friction of
//! the gear up to ≈ 55 N of load can hold against a pulse, so the PWM drive has no dead zone, and
//! in closed loop the self-locking drive ratchets forward for any positive duty — the loop is
//! type 1 in fact, not only in eq. (3). The continuous amplifier has no such pulses and keeps the
//! full static friction and brush drop (Fig. 16).
//!
//! **Commutator drop (§3.1).** "Oxide build-up on the copper" forms a film at the brushes that
//! drops [`Motor::brush_drop`] while intact. A film fritts (breaks down) when the open-circuit
//! voltage across it exceeds [`Motor::film_breakdown`]; it then conducts with no drop until the
//! current has stayed at zero for [`Motor::film_reform_time`], when it re-forms. The continuous
//! amplifier creeps up through the film at low voltage and never breaks it (the dead zone of
//! Fig. 16); every PWM pulse that starts from zero current puts the full 15 V across it, and the
//! pulses come faster than the film re-forms ("the PWM pulses the motor at full rated voltage,
//! causing the commutator voltage drop to become insignificant", §3.1).

use crate::error::{Result, check};
use serde::{Deserialize, Serialize};

/// Motor parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Motor {
    /// Armature resistance, Ω. Typical 2–20 Ω for a small 12 V motor; range (0, 1000]. Default 5 Ω
    /// (see the module docs: 1 A stall current at 15 V with the 10 Ω resistor, §2.4).
    pub armature_resistance: f64,
    /// Armature inductance, H. Typical 1–20 mH for a small motor; range (0, 10]. Default 3 mH
    /// (module docs: small against the PWM period, so each pulse is a full-current pulse).
    pub inductance: f64,
    /// Torque constant = back-EMF constant, N·m/A = V·s/rad. Typical 0.005–0.05; range (0, 1].
    /// Default 0.025 (≈ 4700 rpm unloaded at 12 V; the split of eq. (3)'s gain between the motor
    /// and the contact is set by this choice, see [`crate::linkage`]).
    pub torque_constant: f64,
    /// Rotor inertia plus the gear train's inertia referred to the motor shaft, kg·m². Typical
    /// 5·10⁻⁷–10⁻⁵; range (0, 1]. Default 9.353·10⁻⁷, from eq. (3)'s 50 rad/s pole (module docs).
    pub rotor_inertia: f64,
    /// Viscous loss at the motor shaft, N·m·s/rad. Range [0, 1]. Default 4.676·10⁻⁶ (b/J = 5 s⁻¹,
    /// a tenth of the back-EMF damping `K_t²/R`).
    pub viscous_friction: f64,
    /// Commutator (brush film) drop while the film is intact, V. Typical 0.5–2 V; range [0, 10].
    /// Default 1.9 V: with the static friction it gives the ≈2 V dead zone of Fig. 16.
    pub brush_drop: f64,
    /// Open-circuit voltage that breaks the brush film down, V. Range [0, 30]. Default 3 V (a
    /// few volts fritt a thin copper-oxide film; the continuous amplifier's slow ramp never
    /// exceeds it with current flowing, the PWM's 15 V pulses always do).
    pub film_breakdown: f64,
    /// How long the current must stay at zero for a fritted film to re-form, s. Range [0, 10].
    /// Default 20 ms: four periods of the 200 Hz PWM, so a pulsed motor keeps its film broken
    /// ("the PWM pulses the motor at full rated voltage, causing the commutator voltage drop to
    /// become insignificant", §3.1), while a motor left unpowered re-forms it.
    pub film_reform_time: f64,
}

impl Default for Motor {
    fn default() -> Self {
        Self {
            armature_resistance: 5.0,
            inductance: 3.0e-3,
            torque_constant: 0.025,
            rotor_inertia: 9.352_787e-7,
            viscous_friction: 4.676_394e-6,
            brush_drop: 1.9,
            film_breakdown: 3.0,
            film_reform_time: 0.02,
        }
    }
}

impl Motor {
    /// Checks every field.
    pub fn validate(&self, p: &str) -> Result<()> {
        check::positive(
            p,
            "armature_resistance",
            self.armature_resistance,
            1000.0,
            "Ω",
        )?;
        check::positive(p, "inductance", self.inductance, 10.0, "H")?;
        check::positive(p, "torque_constant", self.torque_constant, 1.0, "N·m/A")?;
        check::positive(p, "rotor_inertia", self.rotor_inertia, 1.0, "kg·m²")?;
        check::non_negative(
            p,
            "viscous_friction",
            self.viscous_friction,
            1.0,
            "N·m·s/rad",
        )?;
        check::non_negative(p, "brush_drop", self.brush_drop, 10.0, "V")?;
        check::non_negative(p, "film_breakdown", self.film_breakdown, 30.0, "V")?;
        check::non_negative(p, "film_reform_time", self.film_reform_time, 10.0, "s")?;
        Ok(())
    }
}

/// The armature circuit in motion: its current and the state of the brush film, advanced by the
/// exact exponential solution of each piece of constant applied voltage ([`advance`]).
#[derive(Debug, Clone)]
pub(crate) struct Armature {
    /// Torque constant = back-EMF constant K_t, N·m/A = V·s/rad.
    kt: f64,
    /// Armature plus series resistance R_a + R_s, Ω.
    r_total: f64,
    /// Electrical time constant L/(R_a + R_s), s.
    tau_e: f64,
    /// The integrator step, s.
    dt: f64,
    /// `e^{−dt/τ_e}`, dimensionless: the decay over a whole step, precomputed.
    decay_dt: f64,
    /// Drop of the intact brush film, V.
    brush_drop: f64,
    /// Open-circuit voltage that fritts the film, V.
    film_breakdown: f64,
    /// Time at zero current after which a fritted film re-forms, s.
    film_reform: f64,
    /// Armature current, A (positive closes).
    pub(crate) i: f64,
    /// Whether the brush film is intact (drops `brush_drop`), or fritted (conducts freely).
    film_intact: bool,
    /// How long the current has been zero, s.
    zero_time: f64,
}

impl Armature {
    /// At rest (no current, film intact) for `motor` behind `series_resistance` (Ω), step `dt` (s).
    pub(crate) fn new(motor: &Motor, series_resistance: f64, dt: f64) -> Self {
        let r_total = motor.armature_resistance + series_resistance;
        let tau_e = motor.inductance / r_total;
        Self {
            kt: motor.torque_constant,
            r_total,
            tau_e,
            dt,
            decay_dt: (-dt / tau_e).exp(),
            brush_drop: motor.brush_drop,
            film_breakdown: motor.film_breakdown,
            film_reform: motor.film_reform_time,
            i: 0.0,
            film_intact: true,
            zero_time: 0.0,
        }
    }

    /// The back-EMF at motor speed `omega` (rad/s), V.
    #[inline]
    pub(crate) fn back_emf(&self, omega: f64) -> f64 {
        self.kt * omega
    }

    /// The motor torque for the mean current `mean_i` (A), N·m.
    #[inline]
    pub(crate) fn torque(&self, mean_i: f64) -> f64 {
        self.kt * mean_i
    }

    /// Advances the current over `h` seconds (≤ dt) with `v` volts applied, or (`None`) shorted
    /// through a freewheeling path that drops `freewheel_drop` volts, against the back-EMF `e`
    /// (V). Zero crossings end a piece and the rest of `h` restarts against the drop's new sign
    /// (at most four pieces). Returns the charge `∫ i dt`, C.
    #[inline]
    pub(crate) fn conduct(
        &mut self,
        v: Option<f64>,
        mut h: f64,
        e: f64,
        freewheel_drop: f64,
    ) -> f64 {
        let mut charge = 0.0;
        for _ in 0..4 {
            if h <= 0.0 {
                break;
            }
            let (net, mut drop) = match v {
                Some(v) => (v - e, 0.0),
                None => (-e, freewheel_drop),
            };
            if self.film_intact {
                if v.is_some()
                    && self.i == 0.0
                    && (v.unwrap_or(0.0) - e).abs() > self.film_breakdown
                {
                    self.film_intact = false;
                } else {
                    drop += self.brush_drop;
                }
            }
            let decay = if h == self.dt {
                self.decay_dt
            } else {
                (-h / self.tau_e).exp()
            };
            let piece = advance(self.i, net, drop, self.r_total, self.tau_e, h, decay);
            charge += piece.charge;
            self.i = piece.i_end;
            if piece.hit_zero {
                h -= piece.used;
            } else {
                break;
            }
        }
        charge
    }

    /// Ends a step: a fritted film re-forms once the current has stayed at zero for
    /// `film_reform` seconds.
    #[inline]
    pub(crate) fn end_step(&mut self) {
        if self.i == 0.0 {
            self.zero_time += self.dt;
            if self.zero_time >= self.film_reform {
                self.film_intact = true;
            }
        } else {
            self.zero_time = 0.0;
        }
    }
}

/// One piece of the exact solution of `L di/dt = net − R i − drop·sgn(i)` with `net` constant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Piece {
    /// Current at the end of the piece, A.
    pub i_end: f64,
    /// ∫ i dt over the piece, C.
    pub charge: f64,
    /// Duration actually covered, s (shorter than asked when the current reached zero).
    pub used: f64,
    /// The current reached zero at the end of the piece (and was flowing before).
    pub hit_zero: bool,
}

/// Advances the armature current exactly over `h` seconds with the loop voltage `net` (applied
/// voltage minus back-EMF) held constant, a drop `drop ≥ 0` opposing the current (brushes,
/// saturated transistors), resistance `r`, time constant `tau`, and `decay = e^{−h/τ}`
/// precomputed. A current that would reverse stops at zero and the piece ends there
/// (`hit_zero`), so that the caller can restart it against the drop's new sign; from zero it
/// starts only when `|net|` exceeds the drop.
#[inline]
pub(crate) fn advance(i0: f64, net: f64, drop: f64, r: f64, tau: f64, h: f64, decay: f64) -> Piece {
    if i0 == 0.0 {
        if net.abs() <= drop {
            return Piece {
                i_end: 0.0,
                charge: 0.0,
                used: h,
                hit_zero: false,
            };
        }
        let i_inf = (net - drop * net.signum()) / r;
        return Piece {
            i_end: i_inf * (1.0 - decay),
            charge: i_inf * (h - tau * (1.0 - decay)),
            used: h,
            hit_zero: false,
        };
    }
    let s = i0.signum();
    let i_inf = (net - s * drop) / r;
    if s * i_inf < 0.0 {
        // Decaying through zero: e^{−t_z/τ} = −i_inf / (i0 − i_inf).
        let ratio = -i_inf / (i0 - i_inf);
        if ratio > decay {
            let tz = -tau * ratio.ln();
            return Piece {
                i_end: 0.0,
                charge: i_inf * tz + tau * i0,
                used: tz.min(h),
                hit_zero: true,
            };
        }
    }
    Piece {
        i_end: i_inf + (i0 - i_inf) * decay,
        charge: i_inf * h + (i0 - i_inf) * tau * (1.0 - decay),
        used: h,
        hit_zero: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rl_charge_matches_closed_form() {
        // i(t) = (V/R)(1 − e^{−t/τ}); ∫ = (V/R)(t − τ(1 − e^{−t/τ})).
        let (v, r, tau, h): (f64, f64, f64, f64) = (10.0, 15.0, 0.0069, 0.003);
        let d = (-h / tau).exp();
        let p = advance(0.0, v, 0.0, r, tau, h, d);
        assert!((p.i_end - v / r * (1.0 - d)).abs() < 1e-15);
        assert!((p.charge - v / r * (h - tau * (1.0 - d))).abs() < 1e-15);
    }

    #[test]
    fn decay_stops_at_zero() {
        // From 0.1 A with −1 V across 15 Ω and τ = 7 ms: i∞ = −1/15, zero at τ ln(2.5).
        let (r, tau): (f64, f64) = (15.0, 0.007);
        let h: f64 = 0.01;
        let p = advance(0.1, -1.0, 0.0, r, tau, h, (-h / tau).exp());
        assert!(p.hit_zero);
        assert!((p.used - tau * 2.5_f64.ln()).abs() < 1e-15);
        assert_eq!(p.i_end, 0.0);
        // Charge = ∫ (i∞ + (i0 − i∞) e^{−t/τ}) dt over [0, t_z].
        let iinf = -1.0 / 15.0;
        let tz = tau * 2.5_f64.ln();
        let q = iinf * tz + (0.1 - iinf) * tau * (1.0 - (-tz / tau).exp());
        assert!((p.charge - q).abs() < 1e-15);
    }

    #[test]
    fn drop_blocks_small_voltages() {
        let p = advance(0.0, 1.5, 1.8, 15.0, 0.007, 1e-3, 0.9);
        assert_eq!(p.i_end, 0.0);
        assert_eq!(p.charge, 0.0);
    }
}
