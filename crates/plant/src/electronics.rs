//! The signal electronics around the loop: the adder (Fig. 6), the feedforward gain stages
//! (Fig. 7), the force-sensor offset circuit (Fig. 13) and the op-amp rails they share.
//!
//! **Signal scale at the adder.** The strain gauge gives 44 mV/N on a 2.5 V bias (§2.4). The
//! thesis says the reference generator's −10 mV → −60 mV step "corresponds to a step transition
//! from 0.45 N to 2.7 N" at 44 mV/N — arithmetically a factor 2 off (10 mV / 44 mV/N = 0.227 N).
//! Both statements hold if the offset circuit of Fig. 13, which removes the 2.5 V bias, also has a
//! gain of 0.5: the force signal at the adder is then 22 mV/N and 10 mV ↔ 0.4545 N, 60 mV ↔
//! 2.727 N. [`Electronics::offset_gain`] is that factor; G(s) of eq. (3) maps the drive voltage to
//! this 22 mV/N signal.
//!
//! **Reference sign.** The reference generator (Fig. 5) outputs −10 mV → −60 mV and the adder is
//! an inverting summer, so its output is `−(v_ref + F + ℓ·Ḟ)`. We write `r = −v_ref`, so that
//! positive r means more force and the adder output is `r − F − ℓ·Ḟ` (Fig. 1): the thesis's step
//! is r = +10 mV → +60 mV.

use crate::error::{Result, check};
use serde::{Deserialize, Serialize};

/// Adder, gain stages and offset circuit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Electronics {
    /// Saturation of every op-amp output (adder, gain stages, buffer), V. Typical 13–15 V; range
    /// (0, 20]. Default 15 V: the boards regulate the ±20 V unregulated lines to ±15 V (§2.4);
    /// rail-to-rail swing is assumed, as G(s)'s ±15 V input range needs.
    pub op_amp_rail: f64,
    /// Gain of the force-sensor offset circuit (Fig. 13), V/V. Range (0, 10]. Default 0.5: the
    /// only gain that makes the thesis's −10/−60 mV reference and its 0.45/2.7 N forces agree at
    /// 44 mV/N (see the module docs); the force signal at the adder is then 22 mV/N.
    pub offset_gain: f64,
    /// Voltage the offset circuit subtracts before its gain, V. Range [0, 5]. Default 2.5 V: the
    /// strain gauge's bias (§2.4, "the output of the force sensor has a 2.5-volt bias").
    pub offset_reference: f64,
}

impl Default for Electronics {
    fn default() -> Self {
        Self {
            op_amp_rail: 15.0,
            offset_gain: 0.5,
            offset_reference: 2.5,
        }
    }
}

impl Electronics {
    /// Checks every field.
    pub fn validate(&self, p: &str) -> Result<()> {
        check::positive(p, "op_amp_rail", self.op_amp_rail, 20.0, "V")?;
        check::positive(p, "offset_gain", self.offset_gain, 10.0, "V/V")?;
        check::non_negative(p, "offset_reference", self.offset_reference, 5.0, "V")?;
        Ok(())
    }
}

/// The signal electronics in motion (memoryless): the offset circuit and the op-amp rails.
#[derive(Debug, Clone)]
pub(crate) struct Signals {
    /// Offset-circuit gain, V/V.
    offset_gain: f64,
    /// Voltage it subtracts first, V.
    offset_reference: f64,
    /// Op-amp saturation, V.
    rail: f64,
}

impl Signals {
    /// For `electronics`.
    pub(crate) fn new(electronics: &Electronics) -> Self {
        Self {
            offset_gain: electronics.offset_gain,
            offset_reference: electronics.offset_reference,
            rail: electronics.op_amp_rail,
        }
    }

    /// The force signal at the adder for the gauge output `gauge_volts` (Fig. 13), V.
    #[inline]
    pub(crate) fn force_signal(&self, gauge_volts: f64) -> f64 {
        (self.offset_gain * (gauge_volts - self.offset_reference)).clamp(-self.rail, self.rail)
    }

    /// An op-amp output `v` (V) clamped to the rails, V.
    #[inline]
    pub(crate) fn rail(&self, v: f64) -> f64 {
        v.clamp(-self.rail, self.rail)
    }
}
