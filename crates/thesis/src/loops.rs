//! The two loop architectures of the thesis.
//!
//! - **Figure 1** (the one built): `u = K·(r − F − ℓ·R(s)F)`, so the rate feedback is scaled by
//!   the feedforward gain: `F/r = K G / (1 + K G (1 + ℓ R))`.
//! - **Figure 23** (the decoupled alternative, Chapter IV): `u = K·(r − F) − ℓ·R(s)F`:
//!   `F/r = K G / (1 + K G + ℓ R G)`.
//!
//! All signals are volts at the adder. With `G = n_G/d_G` and `R = n_R/d_R` the closed loops are
//! formed directly from the polynomials (no cancellation, no rounding beyond the products):
//! Figure 1 has characteristic polynomial `d_G d_R + K n_G (d_R + ℓ n_R)`, Figure 23
//! `d_G d_R + K n_G d_R + ℓ n_G n_R`; both have the numerator `K n_G d_R` — the closed loop keeps
//! the sensor's poles as zeros, which nearly cancel the closed-loop poles beside them. With
//! ℓ = 0, `d_R` divides everything and is left out.

use piezogrip_lti::{Error, Poly, Result, TransferFunction};

/// Which loop of the thesis: the firmware's [`Law`](piezogrip_firmware::Law), the workspace's
/// one loop enum, under the name the host crates have always used.
pub use piezogrip_firmware::Law as LoopKind;

/// Serde for a [`LoopKind`] field, as its name (`"fig1"`, `"fig23"`): `#[serde(with =
/// "piezogrip_thesis::loops::serde_law")]` (the firmware crate is `no_std` and serde-free). An
/// unknown name is serde's "unknown variant …, expected `fig1` or `fig23`".
pub mod serde_law {
    use super::LoopKind;

    /// Writes the law's name.
    pub fn serialize<S: serde::Serializer>(law: &LoopKind, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(law.name())
    }

    /// Reads a law's name.
    pub fn deserialize<'de, D: serde::Deserializer<'de>>(d: D) -> Result<LoopKind, D::Error> {
        let name = <String as serde::Deserialize>::deserialize(d)?;
        name.parse()
            .map_err(|_| serde::de::Error::unknown_variant(&name, &LoopKind::NAMES))
    }
}

/// A PD force loop: plant, rate sensor, architecture and gains.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceLoop {
    /// `G(s)`: force signal (V) per drive voltage (V).
    pub plant: TransferFunction,
    /// `R(s)`: rate signal (V) per force signal (V).
    pub rate_sensor: TransferFunction,
    /// Architecture.
    pub kind: LoopKind,
    /// Feedforward gain K (V/V).
    pub gain: f64,
    /// Rate feedback gain ℓ (V/V).
    pub rate_gain: f64,
}

impl ForceLoop {
    /// The thesis's loop with its printed `G` and `R`.
    pub fn thesis(kind: LoopKind, gain: f64, rate_gain: f64) -> Self {
        Self {
            plant: crate::models::plant(),
            rate_sensor: crate::models::rate_sensor(),
            kind,
            gain,
            rate_gain,
        }
    }

    /// Checks the gains are finite (negative ℓ is allowed: §4.1 notes that changing its sign
    /// reduces damping) and K is non-zero.
    pub fn validate(&self) -> Result<()> {
        if !self.gain.is_finite() {
            return Err(Error::NonFinite("gain"));
        }
        if !self.rate_gain.is_finite() {
            return Err(Error::NonFinite("rate_gain"));
        }
        if self.gain == 0.0 {
            return Err(Error::OutOfRange {
                name: "gain",
                value: 0.0,
                expected: "non-zero (with K = 0 there is no loop)",
            });
        }
        self.plant.ensure_proper()?;
        self.rate_sensor.ensure_proper()?;
        Ok(())
    }

    /// The same loop at other gains.
    pub fn with_gains(&self, gain: f64, rate_gain: f64) -> Self {
        Self {
            gain,
            rate_gain,
            ..self.clone()
        }
    }

    /// The sensor's denominator, or 1 when ℓ = 0: without rate feedback `d_R` is a common
    /// factor of every polynomial below and cancels exactly.
    fn sensor_den(&self) -> Poly {
        if self.rate_gain == 0.0 {
            Poly::constant(1.0)
        } else {
            self.rate_sensor.den().clone()
        }
    }

    /// `(A, B)` with characteristic polynomial `A + K·B` at this ℓ, for root loci against K.
    pub fn locus_polys(&self) -> (Poly, Poly) {
        let (ng, dg) = (self.plant.num(), self.plant.den());
        let nr = self.rate_sensor.num();
        let dr = &self.sensor_den();
        let dgdr = dg * dr;
        match self.kind {
            LoopKind::Fig1 => (dgdr, ng * &(dr + &nr.scale(self.rate_gain))),
            LoopKind::Fig23 => (&dgdr + &(ng * nr).scale(self.rate_gain), ng * dr),
        }
    }

    /// The characteristic polynomial of the closed loop.
    pub fn characteristic(&self) -> Poly {
        let (a, b) = self.locus_polys();
        &a + &b.scale(self.gain)
    }

    /// The closed loop `F/r` (force signal per reference, V/V).
    pub fn closed_loop(&self) -> Result<TransferFunction> {
        self.validate()?;
        let num = (self.plant.num() * &self.sensor_den()).scale(self.gain);
        TransferFunction::new(num, self.characteristic())
    }

    /// The control effort `u/r` (drive voltage per reference, V/V): `K d_G d_R / char`.
    pub fn effort(&self) -> Result<TransferFunction> {
        self.validate()?;
        let num = (self.plant.den() * &self.sensor_den()).scale(self.gain);
        TransferFunction::new(num, self.characteristic())
    }

    /// The loop transfer function broken at the plant input (negative feedback):
    /// Figure 1 `K G (1 + ℓ R)`, Figure 23 `(K + ℓ R) G`.
    pub fn loop_transfer(&self) -> Result<TransferFunction> {
        self.validate()?;
        let (a, b) = self.locus_polys();
        // char = A + K B = d_L + n_L with d_L = d_G d_R
        let dl = self.plant.den() * &self.sensor_den();
        let nl = &(&a + &b.scale(self.gain)) - &dl;
        TransferFunction::new(nl, dl)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use piezogrip_lti::Sign;

    #[test]
    fn polynomial_forms_equal_block_algebra() {
        let g = crate::models::plant();
        let r = crate::models::rate_sensor();
        let (k, l) = (300.0, 25.0);
        let one = TransferFunction::constant(1.0).unwrap();
        // Figure 1: feedback(K G, 1 + ℓ R)
        let h = &one + &(&r * l);
        let fig1 = (&g * k).feedback(&h, Sign::Negative).unwrap();
        let ours = ForceLoop::thesis(LoopKind::Fig1, k, l)
            .closed_loop()
            .unwrap();
        let s = piezogrip_lti::C64::new(3.0, 40.0);
        assert!((fig1.eval(s) - ours.eval(s)).norm() < 1e-12 * ours.eval(s).norm());
        // Figure 23: K · feedback(G, K + ℓ R)
        let c = &TransferFunction::constant(k).unwrap() + &(&r * l);
        let fig23 = &g.feedback(&c, Sign::Negative).unwrap() * k;
        let ours = ForceLoop::thesis(LoopKind::Fig23, k, l)
            .closed_loop()
            .unwrap();
        assert!((fig23.eval(s) - ours.eval(s)).norm() < 1e-12 * ours.eval(s).norm());
    }

    #[test]
    fn loop_transfer_closes_to_characteristic() {
        for kind in [LoopKind::Fig1, LoopKind::Fig23] {
            let fl = ForceLoop::thesis(kind, 500.0, 30.0);
            let l = fl.loop_transfer().unwrap();
            let char = fl.characteristic();
            let s = piezogrip_lti::C64::new(-2.0, 7.0);
            // 1 + L = char / (d_G d_R)
            let lhs = l.eval(s) + 1.0;
            let rhs = char.eval_complex(s) / l.den().eval_complex(s);
            assert!((lhs - rhs).norm() < 1e-12 * rhs.norm());
        }
    }
}
