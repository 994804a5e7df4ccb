//! Linkage, finger compliance, the jaw, and the object: the contact that opens and closes.
//!
//! Coordinates are jaw-tip travel in metres, positive closing, zero at the object's undeformed
//! surface. The drive's closing flank sits at `x_g = n·θ − slip` (n = output lever / gear
//! ratio); the jaw tip `x_j` is free between the closing flank and the opening flank `backlash`
//! ahead of it, and is pushed by whichever it touches through the linkage-and-finger compliance
//! (`stiffness`, `damping`). The jaw has mass, pivot friction, and the object pushes back with
//! a standard linear solid (Zener): an equilibrium spring `k_e` in parallel with a Maxwell arm
//! (`k_v` in series with the dashpot `c_v`). The contact is unilateral: the object pushes,
//! never pulls; when the jaw retreats faster than the object recovers, contact is lost.
//!
//! **Where the numbers come from (eq. (3)).** In contact the jaw tip is the series connection of
//! the linkage spring and the object, and for G(s) that series connection must be
//! `k∞ (s + 5.2)/(s + 15)`. With `n = 25 mm / 320 = 78.1 µm/rad`, the motor's 35.96 rad/s per
//! volt ([`crate::motor`]) and the two lags (100 and 50 rad/s), the gain 830 of eq. (3) needs
//! `k∞ = 830 / (0.022 V/N · 100 · 50 s⁻² · 35.96 rad/(V·s) · n) = 2685.5 N/m`; with the linkage
//! at 2·10⁵ N/m, the object alone is `k∞_o = k∞ k_l/(k_l − k∞) = 2722.1 N/m`, relaxation rate
//! `p_o = ((k_l + k∞_o)·15 − 5.2 k∞_o)/k_l = 15.13 s⁻¹`, so `k_e = 5.2 k∞_o / p_o = 935.3 N/m`,
//! `k_v = 1786.7 N/m`, `c_v = k_v / p_o = 118.1 N·s/m`: a rubber-padded finger on a firm object.
//!
//! **Stiffening (quasi-linear viscoelasticity).** A rubber pad pressed by an object stiffens as
//! it is loaded: its contact area grows (a Hertzian contact's stiffness goes as F^{1/3}) and the
//! pad thins. Following Fung's quasi-linear viscoelasticity, the Zener solid acts on an elastic
//! coordinate `y = φ(x) = (e^{σ k_e x} − 1)/(σ k_e)` instead of the indentation x itself: the
//! relaxation is eq. (3)'s, and the relaxed stiffness grows linearly with the force,
//! `dF/dx = k_e (1 + σ F)`. eq. (3) is the small-signal model at first touch (`φ'(0) = 1`,
//! which is where §3.1 identified it, on the rise of Fig. 18a from zero); around the 2.7 N
//! setpoint the contact is `1 + 0.6 · 2.7` = 2.6 times stiffer, and over the 0.45 → 2.7 N step it
//! stiffens 2.1-fold (a Hertzian contact: 1.8-fold). That raises the loop gain at the setpoint by
//! the same factor, which is why the apparatus oscillates more than eq. (3) at K = 300 (§4.2,
//! Test 1) and why its proportional loop limit-cycles above K ≈ 530 while eq. (3) only goes
//! unstable at K ≈ 1190 (§3.1 says 500: its last pole was chosen from that measured limit). At
//! 2.7 N the relaxed pad is indented 1.7 mm.
//!
//! **Force limit.** "The maximum force exertable by the gripper is 25 N" (§2.4): the linkage
//! slips (a friction clutch in the finger drive) rather than carry more than `force_limit`.

use crate::error::{Result, check};
use crate::gearbox::Flanks;
use serde::{Deserialize, Serialize};

/// Linkage, finger and jaw parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Linkage {
    /// Jaw-tip travel per radian of the gearbox output, m/rad (the finger lever). Range (0, 1].
    /// Default 0.025 m: Rhino XR-1 fingers are a few centimetres long.
    pub output_lever: f64,
    /// Linkage and finger compliance between the drive flank and the jaw tip, N/m. Range
    /// (0, 1e9]. Default 2·10⁵ N/m (0.125 mm at the 25 N limit): stiff beside the contact, so the
    /// jaw mode (≈ 3 kHz) is far above the loop.
    pub stiffness: f64,
    /// Damping in parallel with the compliance, N·s/m. Range [0, 1e6]. Default 60 N·s/m (jaw mode
    /// damping ratio ≈ 0.5).
    pub damping: f64,
    /// Jaw (finger + linkage) mass referred to the tip, kg. Range (0, 10]. Default 0.02 kg.
    pub jaw_mass: f64,
    /// Viscous friction of the jaw pivot, N·s/m. Range [0, 1e4]. Default 0.2 N·s/m.
    pub jaw_viscous: f64,
    /// Coulomb friction of the jaw pivot, N. Range [0, 25]. Default 0.05 N.
    pub jaw_coulomb: f64,
    /// Largest force the linkage transmits before it slips, N. Range (0, 1000]. Default 25 N
    /// (§2.4).
    pub force_limit: f64,
}

impl Default for Linkage {
    fn default() -> Self {
        Self {
            output_lever: 0.025,
            stiffness: 2.0e5,
            damping: 60.0,
            jaw_mass: 0.02,
            jaw_viscous: 0.2,
            jaw_coulomb: 0.05,
            force_limit: 25.0,
        }
    }
}

impl Linkage {
    /// Checks every field.
    pub fn validate(&self, p: &str) -> Result<()> {
        check::positive(p, "output_lever", self.output_lever, 1.0, "m/rad")?;
        check::positive(p, "stiffness", self.stiffness, 1e9, "N/m")?;
        check::non_negative(p, "damping", self.damping, 1e6, "N·s/m")?;
        check::positive(p, "jaw_mass", self.jaw_mass, 10.0, "kg")?;
        check::non_negative(p, "jaw_viscous", self.jaw_viscous, 1e4, "N·s/m")?;
        check::non_negative(p, "jaw_coulomb", self.jaw_coulomb, 25.0, "N")?;
        check::positive(p, "force_limit", self.force_limit, 1000.0, "N")?;
        Ok(())
    }
}

/// The grasped object: a standard linear solid (Zener) surface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Object {
    /// Equilibrium (long-term) stiffness k_e at first touch, N/m. Typical 10²–10⁵ for a padded
    /// finger; range (0, 1e8]. Default 935.3 N/m (eq. (3), module docs).
    pub stiffness: f64,
    /// Stiffness of the Maxwell arm k_v at first touch, N/m. Range [0, 1e8]. Default 1786.7 N/m
    /// (eq. (3): `k_v/(k_e + k_v)` = 1 − 5.2/15 of the object's own pole and zero).
    pub relaxing_stiffness: f64,
    /// Dashpot of the Maxwell arm c_v, N·s/m. Range (0, 1e8]. Default 118.1 N·s/m (eq. (3): a
    /// relaxation time `c_v/k_v` of 66 ms).
    pub damping: f64,
    /// Stiffening σ of the contact, 1/N: the relative growth of the relaxed stiffness per newton
    /// of force, `dF/dx = k_e (1 + σ F)` (quasi-linear viscoelasticity, module docs). Range
    /// [0, 10]; 0 is the linear Zener solid of eq. (3). Default 0.6 /N: a pad that stiffens a
    /// little more than a Hertzian contact over the thesis's step (2.1-fold against 1.8-fold),
    /// the one parameter set from a closed-loop claim — it puts the onset of the proportional
    /// loop's limit cycle near §3.1's K ≈ 500.
    pub stiffening: f64,
}

impl Default for Object {
    fn default() -> Self {
        Self {
            stiffness: 935.34,
            relaxing_stiffness: 1786.75,
            damping: 118.067,
            stiffening: 0.6,
        }
    }
}

impl Object {
    /// Checks every field.
    pub fn validate(&self, p: &str) -> Result<()> {
        check::positive(p, "stiffness", self.stiffness, 1e8, "N/m")?;
        check::non_negative(p, "relaxing_stiffness", self.relaxing_stiffness, 1e8, "N/m")?;
        check::positive(p, "damping", self.damping, 1e8, "N·s/m")?;
        check::non_negative(p, "stiffening", self.stiffening, 10.0, "1/N")?;
        Ok(())
    }

    /// `σ k_e`, 1/m: the inverse of the indentation over which the stiffness grows e-fold.
    #[inline]
    pub(crate) fn rate(&self) -> f64 {
        self.stiffening * self.stiffness
    }

    /// The elastic coordinate `y = φ(x)` for the indentation `x`, m: `x` itself for a linear
    /// object, `(e^{σ k_e x} − 1)/(σ k_e)` for a stiffening one (so that `φ'(0) = 1`).
    #[inline]
    pub fn elastic(&self, x: f64) -> f64 {
        let a = self.rate();
        if a == 0.0 {
            x
        } else {
            (a * x).min(50.0).exp_m1() / a
        }
    }

    /// The inverse of [`Object::elastic`]: the indentation for the elastic coordinate `y`, m.
    #[inline]
    pub fn indentation(&self, y: f64) -> f64 {
        let a = self.rate();
        if a == 0.0 {
            y
        } else {
            (a * y).max(-1.0 + 1e-15).ln_1p() / a
        }
    }

    /// Force on the jaw for the elastic coordinate `y` and dashpot position `y_d` (both m, in the
    /// elastic coordinate), N, and whether the surface touches the jaw. The object only pushes.
    #[inline]
    pub fn force(&self, y: f64, y_d: f64) -> (f64, bool) {
        let f = self.stiffness * y + self.relaxing_stiffness * (y - y_d);
        if f > 0.0 { (f, true) } else { (0.0, false) }
    }

    /// Where the free surface is for dashpot position `y_d`, as an elastic coordinate, m (the
    /// zero-force position; [`Object::indentation`] turns it into metres of travel).
    #[inline]
    pub fn free_surface(&self, y_d: f64) -> f64 {
        self.relaxing_stiffness * y_d / (self.stiffness + self.relaxing_stiffness)
    }

    /// The indentation at which the relaxed object carries `force`, m.
    pub fn relaxed_indentation(&self, force: f64) -> f64 {
        self.indentation(force / self.stiffness)
    }
}

/// The linkage and the jaw in motion: the compliance that carries the drive's force to the
/// jaw, the clutch that slips at the force limit, and the jaw's mass and pivot friction
/// (symplectic Euler).
#[derive(Debug, Clone)]
pub(crate) struct Jaw {
    /// Linkage compliance k_l, N/m.
    k_l: f64,
    /// Damping in parallel with it, N·s/m.
    c_l: f64,
    /// Clutch limit, N.
    f_max: f64,
    /// Compression of the compliance at the clutch limit, `f_max / k_l`, m.
    slip_travel: f64,
    /// `dt / jaw mass`, s/kg.
    dt_inv_m: f64,
    /// Viscous pivot friction, N·s/m.
    c_j: f64,
    /// Coulomb pivot friction, N.
    f_jc: f64,
    /// How far the clutch has slipped, m of jaw-tip travel (positive: the drive ran ahead).
    pub(crate) slip: f64,
    /// Jaw-tip position x_j, m (0 at the undeformed object surface, positive closing).
    pub(crate) x: f64,
    /// Jaw-tip speed, m/s.
    pub(crate) v: f64,
}

impl Jaw {
    /// At rest at `x` (m), the clutch not slipped, for the step `dt` (s).
    pub(crate) fn new(linkage: &Linkage, x: f64, dt: f64) -> Self {
        Self {
            k_l: linkage.stiffness,
            c_l: linkage.damping,
            f_max: linkage.force_limit,
            slip_travel: linkage.force_limit / linkage.stiffness,
            dt_inv_m: dt * (1.0 / linkage.jaw_mass),
            c_j: linkage.jaw_viscous,
            f_jc: linkage.jaw_coulomb,
            slip: 0.0,
            x,
            v: 0.0,
        }
    }

    /// The linkage force on the jaw for the drive's `flanks`, N (positive closes): the
    /// compliance of whichever flank touches, none inside the backlash, and the clutch slipping
    /// rather than carry more than the force limit.
    #[inline]
    pub(crate) fn link_force(&mut self, flanks: Flanks) -> f64 {
        let (dc, dopen, v_g) = (flanks.closing, flanks.opening, flanks.speed);
        let mut f_link = 0.0;
        if dc > 0.0 {
            if self.k_l * dc > self.f_max {
                self.slip += dc - self.slip_travel;
                f_link = self.f_max;
            } else {
                f_link = (self.k_l * dc + self.c_l * (v_g - self.v)).max(0.0);
            }
        } else if dopen > 0.0 {
            if self.k_l * dopen > self.f_max {
                self.slip -= dopen - self.slip_travel;
                f_link = -self.f_max;
            } else {
                f_link = -(self.k_l * dopen + self.c_l * (self.v - v_g)).max(0.0);
            }
        }
        f_link
    }

    /// Advances the jaw one step `dt` (s, the one it was built for) under the linkage force
    /// `f_link` and the object's push `f_obj` (N); returns its displacement, m.
    #[inline]
    pub(crate) fn step(&mut self, f_link: f64, f_obj: f64, dt: f64) -> f64 {
        // Coulomb friction regularized over ±1 mm/s.
        let f_fric = self.c_j * self.v + self.f_jc * (self.v * 1e3).clamp(-1.0, 1.0);
        self.v += self.dt_inv_m * (f_link - f_obj - f_fric);
        let dx = self.v * dt;
        self.x += dx;
        dx
    }
}

/// The object in motion: the stiffening Zener solid in its elastic coordinate, its dashpot
/// (advanced exactly) and whether it touches the jaw. `None` object: free air.
#[derive(Debug, Clone)]
pub(crate) struct Contact {
    /// The object, or `None` in free air.
    object: Option<Object>,
    /// `e^{−(k_v/c_v) dt}` of the dashpot, dimensionless.
    obj_decay: f64,
    /// σ k_e, 1/m (0 for a linear object).
    stiffen_rate: f64,
    /// Elastic coordinate y = φ(x_j), m.
    pub(crate) y: f64,
    /// Dashpot position, m (elastic coordinate).
    pub(crate) y_d: f64,
    /// Contact force at the end of the last step, N.
    pub(crate) force: f64,
    /// Whether the object touched the jaw at the end of the last step.
    pub(crate) touching: bool,
}

impl Contact {
    /// No force yet, nothing displaced; `object` `None` for free air. `dt` is the step, s.
    pub(crate) fn new(object: Option<Object>, dt: f64) -> Self {
        let (obj_decay, stiffen_rate) = match &object {
            Some(o) => ((-(o.relaxing_stiffness / o.damping) * dt).exp(), o.rate()),
            None => (0.0, 0.0),
        };
        Self {
            object,
            obj_decay,
            stiffen_rate,
            y: 0.0,
            y_d: 0.0,
            force: 0.0,
            touching: false,
        }
    }

    /// The object's push on the jaw in the present state, N.
    #[inline]
    pub(crate) fn push(&self) -> f64 {
        match &self.object {
            Some(o) => o.force(self.y, self.y_d).0,
            None => 0.0,
        }
    }

    /// Advances the object one step after the jaw moved `dx` to `x_jaw` (m): the new force
    /// and contact.
    #[inline]
    pub(crate) fn step(&mut self, x_jaw: f64, dx: f64) {
        let (force, touching) = match &self.object {
            Some(o) => {
                // The elastic coordinate y = (e^{a x} − 1)/a advanced exactly without a
                // transcendental call: 1 + a y is multiplied by e^{a dx}, and
                // (e^{h} − 1)/a = dx (1 + h/2 + h²/6 + h³/24) to 4·10⁻¹⁴ for |h| < 10⁻³.
                let a = self.stiffen_rate;
                if a == 0.0 {
                    self.y = x_jaw;
                } else {
                    let h = a * dx;
                    let g = if h.abs() < 1e-3 {
                        dx * (1.0 + 0.5 * h * (1.0 + h * (1.0 / 3.0) * (1.0 + 0.25 * h)))
                    } else {
                        h.exp_m1() / a
                    };
                    self.y += (1.0 + a * self.y) * g;
                }
                let (f, c) = o.force(self.y, self.y_d);
                let y_eff = if c { self.y } else { o.free_surface(self.y_d) };
                self.y_d = y_eff + (self.y_d - y_eff) * self.obj_decay;
                (f, c)
            }
            None => (0.0, false),
        };
        self.force = force;
        self.touching = touching;
    }

    /// The distance from the jaw tip at `x_jaw` (m) to the object's surface, m: positive open,
    /// negative an indentation, infinite in free air.
    #[inline]
    pub(crate) fn gap(&self, x_jaw: f64) -> f64 {
        match &self.object {
            Some(o) => {
                if self.touching {
                    -x_jaw
                } else {
                    o.indentation(o.free_surface(self.y_d)) - x_jaw
                }
            }
            None => f64::INFINITY,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elastic_coordinate_inverts_and_starts_at_unit_slope() {
        let o = Object::default();
        for x in [-3e-3, -1e-4, 0.0, 1e-4, 1e-3, 4e-3] {
            let y = o.elastic(x);
            assert!((o.indentation(y) - x).abs() < 1e-15, "{x} → {y}");
        }
        let h = 1e-9;
        assert!(((o.elastic(h) - o.elastic(-h)) / (2.0 * h) - 1.0).abs() < 1e-6);
        let lin = Object {
            stiffening: 0.0,
            ..Object::default()
        };
        assert_eq!(lin.elastic(2e-3), 2e-3);
    }

    #[test]
    fn relaxed_stiffness_grows_linearly_with_force() {
        // dF/dx = k_e (1 + σ F) for the relaxed object (y_d = y).
        let o = Object::default();
        for f in [0.45, 2.7, 10.0] {
            let x = o.relaxed_indentation(f);
            let force = |x: f64| {
                let y = o.elastic(x);
                o.force(y, y).0
            };
            assert!((force(x) - f).abs() < 1e-12 * f.max(1.0));
            let h = 1e-8;
            let k = (force(x + h) - force(x - h)) / (2.0 * h);
            let want = o.stiffness * (1.0 + o.stiffening * f);
            assert!((k - want).abs() < 1e-5 * want, "{f} N: {k} vs {want}");
        }
    }
}
