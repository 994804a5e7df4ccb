//! Sensor conditioning: from ADC volts to the loop's signals at the adder.
//!
//! The thesis's analog loop (§2.4, Fig. 4) sums three voltages at its adder (Fig. 6): the
//! reference, the strain-gauge force signal and the PVDF rate-of-force signal. This module turns
//! raw ADC readings into those same voltages, so that the gains K and ℓ keep the thesis's meaning:
//!
//! * **Strain gauge** (§2.2, Fig. 13). The gauge amplifier's output carries a 2.5 V bias and a
//!   gauge factor of 44 mV/N. Conditioning removes the bias and a tare offset, giving the force in
//!   newtons, `force = (v − bias − tare) / sensitivity`, and the force signal at the adder,
//!   `F_V = ADDER_VOLTS_PER_NEWTON × force` (0.022 V/N, the thesis's loop scale: see the
//!   constant).
//! * **PVDF film** (§2.3, Fig. 14, eq. (4)). The buffer output is `R(s)·F_V`, a band-pass whose
//!   low-frequency slope is [`RATE_SENSOR_SLOPE`] = 10⁶/1.8·10⁹ s: the rate signal is
//!   ≈ 5.556·10⁻⁴ s × dF_V/dt. Conditioning subtracts an offset, applies the buffer stage's gain,
//!   an optional first-order low-pass, and a first-order high-pass that removes the film's drift,
//!   so the rate channel carries no DC whatever the film does.
//! * **Numeric derivative** (fallback when no film is fitted). A backward difference of the
//!   (optionally low-passed) force signal, scaled by the same [`RATE_SENSOR_SLOPE`], so that one
//!   ℓ means the same whether the rate comes from the film or from differentiation.
//!
//! Filter states are only advanced with readings inside the channel's electrical range, so a NaN,
//! an infinity or a rail reading can never poison them; the supervisor faults on such readings.

use num_traits::Float;
use piezogrip_units::{Hertz, Seconds, Volts};

use crate::error::{Error, at_most, finite, non_negative, positive};

/// The force signal's scale at the adder: 22 mV per newton.
///
/// The gauge gives 44 mV/N (§2.4), and §2.4 says the reference generator's −10 → −60 mV step
/// "corresponds to a step transition from 0.45 N to 2.7 N" — which holds only at 22 mV/N
/// (10/44 = 0.227 N). The project reads the force-sensor offset circuit of Fig. 13 as removing
/// the 2.5 V bias with a gain of 0.5, so the adder sees 22 mV/N and both of the thesis's
/// statements hold (the simulator's apparatus does the same). The reference and force signals of
/// both laws are in these volts, whatever the fitted gauge's own sensitivity, so the thesis's K
/// and ℓ apply as is: K = 300 turns the 50 mV reference step into exactly the 15 V rail.
pub const ADDER_VOLTS_PER_NEWTON: f32 = 0.022;

/// The low-frequency slope of the rate sensor R(s) = 10⁶·s / (s² + 1.4·10⁴·s + 1.8·10⁹) of
/// eq. (4), §3.2: for |s| ≪ 4.2·10⁴ rad/s, R(s) ≈ (10⁶ / 1.8·10⁹)·s = 5.556·10⁻⁴ s · s.
///
/// The numeric-derivative fallback multiplies dF_V/dt (V/s) by this constant (s) so that its
/// output has the film's scale (V).
pub const RATE_SENSOR_SLOPE: f32 = 1.0e6 / 1.8e9;

/// The strain-gauge channel's electrical and scale parameters (§2.2, §2.4, Fig. 13).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaugeConfig {
    /// The amplifier's output at zero force, V. Default 2.5 V: "the output of the force sensor has
    /// a 2.5-volt bias" (§2.4, Fig. 13).
    pub bias: Volts<f32>,
    /// Gauge factor, V per N, > 0. Default 0.044 V/N (§2.4).
    pub sensitivity: f32,
    /// Tare offset, V, subtracted after the bias: the reading at zero force minus `bias`.
    /// Default 0. Set by [`ForceController::tare`](crate::ForceController::tare).
    pub tare: Volts<f32>,
    /// Lower end of the amplifier's (or ADC's) electrical range, V. Default 0 V.
    pub rail_low: Volts<f32>,
    /// Upper end of the electrical range, V. Default 5 V (a 0–5 V gauge amplifier around its
    /// 2.5 V bias; ±57 N at 44 mV/N, past the mechanism's 25 N).
    pub rail_high: Volts<f32>,
    /// A reading within this distance of a rail is a rail fault, V, ≥ 0. Default 5 mV (0.11 N):
    /// a few ADC counts, far above any real force at the rails.
    pub rail_margin: Volts<f32>,
}

impl Default for GaugeConfig {
    fn default() -> Self {
        Self {
            bias: Volts(2.5),
            sensitivity: 0.044,
            tare: Volts(0.0),
            rail_low: Volts(0.0),
            rail_high: Volts(5.0),
            rail_margin: Volts(0.005),
        }
    }
}

impl GaugeConfig {
    /// Checks every field; the error names the first bad one (`"gauge.sensitivity"`, …).
    pub fn validate(&self) -> Result<(), Error> {
        finite("gauge.bias", self.bias.0)?;
        positive("gauge.sensitivity", self.sensitivity)?;
        finite("gauge.tare", self.tare.0)?;
        validate_rails(
            "gauge.rail_low",
            "gauge.rail_high",
            "gauge.rail_margin",
            "gauge.rails",
            self.rail_low.0,
            self.rail_high.0,
            self.rail_margin.0,
        )?;
        let (lo, hi) = (
            self.rail_low.0 + self.rail_margin.0,
            self.rail_high.0 - self.rail_margin.0,
        );
        if self.bias.0 <= lo || self.bias.0 >= hi {
            // A bias at a rail would make every zero-force reading a rail fault.
            return Err(Error::InvertedRange("gauge.bias"));
        }
        Ok(())
    }
}

/// The PVDF rate channel's parameters (§2.3, Fig. 14, eq. (4)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PvdfConfig {
    /// The buffer output at zero rate, V, subtracted first. Default 0 (the Fig. 14 buffer is
    /// bipolar). Set it to mid-scale for an ADC that reads a level-shifted signal.
    pub offset: Volts<f32>,
    /// The Fig. 14 "buffer and gain" stage in software, V/V, non-zero (negative for an inverting
    /// front end). The laws expect the conditioned rate to be R(s)·F_V of eq. (4), which the
    /// thesis's buffer output is; default 1.
    pub gain: f32,
    /// Optional first-order low-pass corner against noise. Default `None`: the film's bandwidth
    /// (§2.3) is its value, and every low-pass lags the damping term. A digital filter cannot
    /// undo aliasing that happened at the ADC; it helps when the ADC oversamples or the noise is
    /// broadband. Must be below the Nyquist rate 1/(2·sample_period).
    pub lowpass: Option<Hertz<f32>>,
    /// First-order high-pass corner that removes the film's drift (§1: "output drift and
    /// temperature sensitivity") and any offset: the rate channel has zero DC gain. Not optional.
    /// Default 0.1 Hz: its time constant (1.6 s) is 25× the 60 ms rise times of Chapter IV, so
    /// the rate signal of a step transition loses < 4 % to it, while drift slower than seconds goes.
    pub highpass: Hertz<f32>,
    /// Lower end of the channel's electrical range, V. Default −10 V.
    pub rail_low: Volts<f32>,
    /// Upper end of the electrical range, V. Default +10 V (a ±10 V analog input; the buffer
    /// runs from the thesis's ±15 V regulated supplies, §2.4).
    pub rail_high: Volts<f32>,
    /// A reading within this distance of a rail means the channel is shorted to a supply, V.
    /// Default 10 mV.
    pub rail_margin: Volts<f32>,
    /// The conditioned rate signal is limited to ±this, V, > 0, finite (a large value turns the
    /// limit off), inside the high-pass so that a spike leaves no tail ([`HighPass::update_limited`]).
    /// Default 0.05 V: 19× the peak of the Fig. 29 impact (2.6 mV; on the R(s) scale of eq. (4)
    /// about 4,000 N/s). A larger signal is not the normal force's rate: a slipping contact rings
    /// the film in shear at volts (§5.2.2), and fed to the law that ringing opened the jaws on the
    /// object. Drift slower than 30 mV/s (30 mV/s × the 1.6 s time constant) is not affected.
    pub rate_limit: Volts<f32>,
}

impl Default for PvdfConfig {
    fn default() -> Self {
        Self {
            offset: Volts(0.0),
            gain: 1.0,
            lowpass: None,
            highpass: Hertz(0.1),
            rail_low: Volts(-10.0),
            rail_high: Volts(10.0),
            rail_margin: Volts(0.01),
            rate_limit: Volts(0.05),
        }
    }
}

impl PvdfConfig {
    /// Checks every field against the controller's sample period.
    pub fn validate(&self, sample_period: Seconds<f32>) -> Result<(), Error> {
        finite("pvdf.offset", self.offset.0)?;
        if finite("pvdf.gain", self.gain)? == 0.0 {
            return Err(Error::Zero("pvdf.gain"));
        }
        if let Some(f) = self.lowpass {
            validate_corner("pvdf.lowpass", f, sample_period)?;
        }
        validate_corner("pvdf.highpass", self.highpass, sample_period)?;
        positive("pvdf.rate_limit", self.rate_limit.0)?;
        validate_rails(
            "pvdf.rail_low",
            "pvdf.rail_high",
            "pvdf.rail_margin",
            "pvdf.rails",
            self.rail_low.0,
            self.rail_high.0,
            self.rail_margin.0,
        )
    }
}

fn validate_rails(
    low_name: &'static str,
    high_name: &'static str,
    margin_name: &'static str,
    range_name: &'static str,
    low: f32,
    high: f32,
    margin: f32,
) -> Result<(), Error> {
    finite(low_name, low)?;
    finite(high_name, high)?;
    non_negative(margin_name, margin)?;
    if low + margin < high - margin {
        Ok(())
    } else {
        Err(Error::InvertedRange(range_name))
    }
}

/// A filter corner must be positive, finite and below Nyquist.
pub(crate) fn validate_corner(
    name: &'static str,
    corner: Hertz<f32>,
    sample_period: Seconds<f32>,
) -> Result<(), Error> {
    positive(name, corner.0)?;
    at_most(name, corner.0, 0.5 / sample_period.0)?;
    Ok(())
}

/// The electrical state of one reading.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// Inside the range and away from the rails.
    Ok,
    /// Within `rail_margin` of a rail (but inside the range).
    AtRail,
    /// Outside the electrical range: the ADC or its scaling is wrong.
    OutOfRange,
    /// NaN or infinite.
    NonFinite,
}

impl Channel {
    /// Classifies `v` against `[low, high]` with rail bands `[low, low_rail]`, `[high_rail, high]`.
    #[inline]
    fn classify(v: f32, low: f32, high: f32, low_rail: f32, high_rail: f32) -> Self {
        // The usual reading first, in two comparisons: strictly between the rail bands is Ok,
        // as below, because the bands lie inside the (finite) range — the conditioner's rails
        // are validated, margin ≥ 0 — and a NaN fails both comparisons.
        if v > low_rail && v < high_rail {
            Self::Ok
        } else {
            Self::classify_edge(v, low, high, low_rail, high_rail)
        }
    }

    /// [`Self::classify`] for a reading outside (low_rail, high_rail), or NaN: the full test,
    /// out of the sample path's straight line.
    #[cold]
    #[inline(never)]
    fn classify_edge(v: f32, low: f32, high: f32, low_rail: f32, high_rail: f32) -> Self {
        if !v.is_finite() {
            Self::NonFinite
        } else if v < low || v > high {
            Self::OutOfRange
        } else if v <= low_rail || v >= high_rail {
            Self::AtRail
        } else {
            Self::Ok
        }
    }

    /// Whether the reading may advance filter states (finite and inside the electrical range).
    #[inline]
    pub fn is_usable(self) -> bool {
        matches!(self, Self::Ok | Self::AtRail)
    }
}

/// First-order low-pass, `y += α·(x − y)` with α = 1 − e^(−2π·f_c·T) (the step-invariant
/// discretisation of 1/(1 + s/ω_c)). The first sample primes the state (y = x), so no start-up
/// transient.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LowPass {
    alpha: f32,
    y: f32,
    primed: bool,
}

impl LowPass {
    /// A low-pass with corner `corner` at sample period `sample_period`; `name` is used in errors.
    pub fn try_new(
        name: &'static str,
        corner: Hertz<f32>,
        sample_period: Seconds<f32>,
    ) -> Result<Self, Error> {
        positive("sample_period", sample_period.0)?;
        validate_corner(name, corner, sample_period)?;
        let alpha = 1.0 - Float::exp(-corner.to_rad_per_sec() * sample_period.0);
        Ok(Self {
            alpha,
            y: 0.0,
            primed: false,
        })
    }

    /// The smoothing factor α in (0, 1].
    pub fn alpha(&self) -> f32 {
        self.alpha
    }

    /// One sample in, one out.
    #[inline]
    pub fn update(&mut self, x: f32) -> f32 {
        if self.primed {
            self.y += self.alpha * (x - self.y);
        } else {
            self.y = x;
            self.primed = true;
        }
        self.y
    }

    /// The last output.
    pub fn output(&self) -> f32 {
        self.y
    }

    /// Forgets the state; the next sample primes it again.
    pub fn reset(&mut self) {
        self.primed = false;
        self.y = 0.0;
    }
}

/// First-order high-pass, `y = a·(y + x − x_prev)` with a = e^(−2π·f_c·T): zero DC gain, gain
/// 2a/(1 + a) ≈ 1 at Nyquist. The first sample primes `x_prev = x`, so a constant input gives
/// exactly 0 from the start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HighPass {
    a: f32,
    x_prev: f32,
    y: f32,
    primed: bool,
}

impl HighPass {
    /// A high-pass with corner `corner` at sample period `sample_period`; `name` is used in errors.
    pub fn try_new(
        name: &'static str,
        corner: Hertz<f32>,
        sample_period: Seconds<f32>,
    ) -> Result<Self, Error> {
        positive("sample_period", sample_period.0)?;
        validate_corner(name, corner, sample_period)?;
        let a = Float::exp(-corner.to_rad_per_sec() * sample_period.0);
        Ok(Self {
            a,
            x_prev: 0.0,
            y: 0.0,
            primed: false,
        })
    }

    /// The pole a in (0, 1).
    pub fn pole(&self) -> f32 {
        self.a
    }

    /// One sample in, one out.
    #[inline]
    pub fn update(&mut self, x: f32) -> f32 {
        if self.primed {
            self.y = self.a * (self.y + (x - self.x_prev));
        } else {
            self.y = 0.0;
            self.primed = true;
        }
        self.x_prev = x;
        self.y
    }

    /// [`Self::update`] with the output limited to ±`limit`, the state following the limited
    /// signal: the input is clamped to within `limit` of the baseline the filter has removed so
    /// far (x₋₁ − y₋₁), so a spike passes only `limit` of itself and leaves no tail, a ringing
    /// stays zero-mean, and a slow drift goes through as before. Below the limit the result is
    /// bit for bit [`Self::update`]'s.
    #[inline]
    pub fn update_limited(&mut self, x: f32, limit: f32) -> f32 {
        if self.primed {
            let baseline = self.x_prev - self.y;
            let x = if (x - baseline).abs() <= limit {
                x
            } else if x > baseline {
                baseline + limit
            } else {
                baseline - limit
            };
            self.y = self.a * (self.y + (x - self.x_prev));
            self.x_prev = x;
        } else {
            self.y = 0.0;
            self.primed = true;
            self.x_prev = x;
        }
        self.y
    }

    /// Forgets the state; the next sample primes it again.
    pub fn reset(&mut self) {
        self.primed = false;
        self.x_prev = 0.0;
        self.y = 0.0;
    }
}

/// Backward-difference estimate of the force signal's rate, on the film's scale:
/// `rate_V = RATE_SENSOR_SLOPE × (y[n] − y[n−1]) / T`, where y is the optionally low-passed
/// force signal F_V. The first sample gives 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Derivative {
    lowpass: Option<LowPass>,
    scale: f32,
    prev: f32,
    primed: bool,
}

impl Derivative {
    /// A differentiator at `sample_period`, with an optional low-pass ahead of it.
    pub fn try_new(
        lowpass: Option<Hertz<f32>>,
        sample_period: Seconds<f32>,
    ) -> Result<Self, Error> {
        positive("sample_period", sample_period.0)?;
        let lowpass = match lowpass {
            Some(f) => Some(LowPass::try_new("derivative_lowpass", f, sample_period)?),
            None => None,
        };
        Ok(Self {
            lowpass,
            // s / s: the rate scale, times 1/T so the hot path multiplies instead of divides.
            scale: RATE_SENSOR_SLOPE / sample_period.0,
            prev: 0.0,
            primed: false,
        })
    }

    /// The factor applied to each difference, RATE_SENSOR_SLOPE / T (dimensionless).
    pub fn scale(&self) -> f32 {
        self.scale
    }

    /// One force-signal sample (V) in, the rate signal (V) out.
    #[inline]
    pub fn update(&mut self, force_signal: f32) -> f32 {
        let y = match &mut self.lowpass {
            Some(lp) => lp.update(force_signal),
            None => force_signal,
        };
        let rate = if self.primed {
            (y - self.prev) * self.scale
        } else {
            self.primed = true;
            0.0
        };
        self.prev = y;
        rate
    }

    /// Forgets the state.
    pub fn reset(&mut self) {
        if let Some(lp) = &mut self.lowpass {
            lp.reset();
        }
        self.primed = false;
        self.prev = 0.0;
    }
}

/// One sample's conditioned signals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conditioned {
    /// Force, N (computed even from a bad reading; see `gauge`).
    pub force: f32,
    /// Force signal at the adder, V: `ADDER_VOLTS_PER_NEWTON × force` (22 mV/N).
    pub force_signal: f32,
    /// Electrical state of the strain-gauge reading.
    pub gauge: Channel,
    /// Conditioned PVDF rate signal, V, if a film reading was given. From an unusable reading this
    /// is the unfiltered scaled value and the filters are left as they were.
    pub pvdf_rate: Option<f32>,
    /// Electrical state of the PVDF reading, if one was given.
    pub pvdf: Option<Channel>,
    /// Numeric-derivative rate signal, V, on the film's scale. Held at its last value while the
    /// gauge reading is unusable.
    pub derivative_rate: f32,
}

/// Both channels' conditioning, with precomputed constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conditioner {
    // Strain gauge: force = (v − gauge_offset) · to_newtons; F_V = (v − gauge_offset) · to_signal.
    gauge_offset: f32,
    to_newtons: f32,
    to_signal: f32,
    gauge_low: f32,
    gauge_high: f32,
    gauge_low_rail: f32,
    gauge_high_rail: f32,
    gauge_bias: f32,
    derivative: Derivative,
    last_derivative: f32,
    // PVDF.
    pvdf_offset: f32,
    pvdf_gain: f32,
    pvdf_rate_limit: f32,
    pvdf_low: f32,
    pvdf_high: f32,
    pvdf_low_rail: f32,
    pvdf_high_rail: f32,
    pvdf_lowpass: Option<LowPass>,
    pvdf_highpass: HighPass,
}

impl Conditioner {
    /// Builds both channels; validates `gauge` and `pvdf`.
    pub fn try_new(
        gauge: &GaugeConfig,
        pvdf: &PvdfConfig,
        derivative_lowpass: Option<Hertz<f32>>,
        sample_period: Seconds<f32>,
    ) -> Result<Self, Error> {
        positive("sample_period", sample_period.0)?;
        gauge.validate()?;
        pvdf.validate(sample_period)?;
        let pvdf_lowpass = match pvdf.lowpass {
            Some(f) => Some(LowPass::try_new("pvdf.lowpass", f, sample_period)?),
            None => None,
        };
        Ok(Self {
            gauge_offset: gauge.bias.0 + gauge.tare.0,
            to_newtons: 1.0 / gauge.sensitivity,
            to_signal: ADDER_VOLTS_PER_NEWTON / gauge.sensitivity,
            gauge_low: gauge.rail_low.0,
            gauge_high: gauge.rail_high.0,
            gauge_low_rail: gauge.rail_low.0 + gauge.rail_margin.0,
            gauge_high_rail: gauge.rail_high.0 - gauge.rail_margin.0,
            gauge_bias: gauge.bias.0,
            derivative: Derivative::try_new(derivative_lowpass, sample_period)?,
            last_derivative: 0.0,
            pvdf_offset: pvdf.offset.0,
            pvdf_gain: pvdf.gain,
            pvdf_rate_limit: pvdf.rate_limit.0,
            pvdf_low: pvdf.rail_low.0,
            pvdf_high: pvdf.rail_high.0,
            pvdf_low_rail: pvdf.rail_low.0 + pvdf.rail_margin.0,
            pvdf_high_rail: pvdf.rail_high.0 - pvdf.rail_margin.0,
            pvdf_lowpass,
            pvdf_highpass: HighPass::try_new("pvdf.highpass", pvdf.highpass, sample_period)?,
        })
    }

    /// Conditions one pair of readings.
    #[inline]
    pub fn update(&mut self, strain_gauge: Volts<f32>, pvdf: Option<Volts<f32>>) -> Conditioned {
        let v = strain_gauge.0;
        let gauge = Channel::classify(
            v,
            self.gauge_low,
            self.gauge_high,
            self.gauge_low_rail,
            self.gauge_high_rail,
        );
        let above_zero = v - self.gauge_offset;
        let force = above_zero * self.to_newtons;
        let force_signal = above_zero * self.to_signal;
        if gauge.is_usable() {
            self.last_derivative = self.derivative.update(force_signal);
        }

        let (pvdf_rate, pvdf_state) = match pvdf {
            Some(Volts(p)) => {
                let state = Channel::classify(
                    p,
                    self.pvdf_low,
                    self.pvdf_high,
                    self.pvdf_low_rail,
                    self.pvdf_high_rail,
                );
                let scaled = (p - self.pvdf_offset) * self.pvdf_gain;
                let rate = if state.is_usable() {
                    let smoothed = match &mut self.pvdf_lowpass {
                        Some(lp) => lp.update(scaled),
                        None => scaled,
                    };
                    self.pvdf_highpass
                        .update_limited(smoothed, self.pvdf_rate_limit)
                } else {
                    scaled
                };
                (Some(rate), Some(state))
            }
            None => (None, None),
        };

        Conditioned {
            force,
            force_signal,
            gauge,
            pvdf_rate,
            pvdf: pvdf_state,
            derivative_rate: self.last_derivative,
        }
    }

    /// Sets the tare so that gauge reading `reading` counts as zero force; returns the new tare
    /// offset (V, relative to the bias). `reading` must be finite.
    pub fn tare(&mut self, reading: Volts<f32>) -> Result<Volts<f32>, Error> {
        let v = finite("tare", reading.0)?;
        self.gauge_offset = v;
        Ok(Volts(v - self.gauge_bias))
    }

    /// Forgets all filter states (they re-prime on the next reading).
    pub fn reset(&mut self) {
        self.derivative.reset();
        self.last_derivative = 0.0;
        if let Some(lp) = &mut self.pvdf_lowpass {
            lp.reset();
        }
        self.pvdf_highpass.reset();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: Seconds<f32> = Seconds(1e-3);

    fn close(a: f32, b: f32, tol: f32) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn rate_sensor_slope_is_eq4_low_frequency_gain() {
        // 1e6 / 1.8e9 = 5.5556e-4 s.
        assert!(close(RATE_SENSOR_SLOPE, 5.5556e-4, 1e-8));
    }

    #[test]
    fn gauge_bias_and_gain_give_newtons_and_adder_volts() {
        let mut c =
            Conditioner::try_new(&GaugeConfig::default(), &PvdfConfig::default(), None, T).unwrap();
        // 2.5 V bias + 2.7 N × 0.044 V/N = 2.5 + 0.1188 = 2.6188 V; at the adder
        // 2.7 N × 0.022 V/N = 0.0594 V.
        let s = c.update(Volts(2.6188), None);
        assert!(close(s.force, 2.7, 1e-4), "{}", s.force);
        assert!(close(s.force_signal, 0.0594, 1e-6));
        assert_eq!(s.gauge, Channel::Ok);
        assert_eq!(s.pvdf_rate, None);
    }

    #[test]
    fn other_gauge_sensitivity_keeps_adder_scale() {
        let gauge = GaugeConfig {
            sensitivity: 0.088,
            ..GaugeConfig::default()
        };
        let mut c = Conditioner::try_new(&gauge, &PvdfConfig::default(), None, T).unwrap();
        // (2.676 − 2.5) / 0.088 = 2.0 N; at the adder 2.0 × 0.022 = 0.044 V.
        let s = c.update(Volts(2.676), None);
        assert!(close(s.force, 2.0, 1e-4));
        assert!(close(s.force_signal, 0.044, 1e-5));
    }

    #[test]
    fn tare_zeroes_the_current_reading() {
        let mut c =
            Conditioner::try_new(&GaugeConfig::default(), &PvdfConfig::default(), None, T).unwrap();
        // Unloaded reading 2.511 V: tare = 0.011 V; then 2.555 V is (2.555 − 2.511)/0.044 = 1 N.
        let tare = c.tare(Volts(2.511)).unwrap();
        assert!(close(tare.0, 0.011, 1e-6));
        assert!(close(c.update(Volts(2.555), None).force, 1.0, 1e-4));
        assert_eq!(c.tare(Volts(f32::NAN)), Err(Error::NonFinite("tare")));
    }

    #[test]
    fn gauge_channel_classification() {
        let mut c =
            Conditioner::try_new(&GaugeConfig::default(), &PvdfConfig::default(), None, T).unwrap();
        // Rails 0 and 5 V with a 5 mV margin.
        assert_eq!(c.update(Volts(4.996), None).gauge, Channel::AtRail);
        assert_eq!(c.update(Volts(0.004), None).gauge, Channel::AtRail);
        assert_eq!(c.update(Volts(4.994), None).gauge, Channel::Ok);
        assert_eq!(c.update(Volts(5.2), None).gauge, Channel::OutOfRange);
        assert_eq!(c.update(Volts(-0.1), None).gauge, Channel::OutOfRange);
        assert_eq!(c.update(Volts(f32::NAN), None).gauge, Channel::NonFinite);
        assert_eq!(
            c.update(Volts(f32::NEG_INFINITY), None).gauge,
            Channel::NonFinite
        );
    }

    #[test]
    fn lowpass_matches_hand_computed_steps() {
        // f_c = 100 Hz, T = 1 ms: α = 1 − e^(−0.6283185) = 1 − 0.5335 = 0.4665.
        let mut lp = LowPass::try_new("lp", Hertz(100.0), T).unwrap();
        assert!(close(lp.alpha(), 0.46651, 1e-4));
        assert_eq!(lp.update(0.0), 0.0); // primes
        // Step to 1: y1 = 0.4665, y2 = 0.4665 + 0.4665·0.5335 = 0.7154.
        assert!(close(lp.update(1.0), 0.46651, 1e-4));
        assert!(close(lp.update(1.0), 0.71539, 1e-4));
    }

    #[test]
    fn highpass_has_no_dc() {
        // f_c = 0.1 Hz, T = 1 ms: a = e^(−6.283e-4) = 0.99937.
        let mut hp = HighPass::try_new("hp", Hertz(0.1), T).unwrap();
        assert!(close(hp.pole(), 0.999_372, 1e-6));
        // A constant offset (a drifting film at rest) is exactly zero from the first sample.
        for _ in 0..10 {
            assert_eq!(hp.update(0.3), 0.0);
        }
        // A step of 0.1 V gives a·0.1 = 0.099937 then decays by a per sample: after n samples
        // 0.1·a^(n+1). After 10 s (10 000 samples): 0.1·e^(−6.29) = 1.9e-4 V.
        assert!(close(hp.update(0.4), 0.099_937, 1e-6));
        let mut y = 0.0;
        for _ in 0..10_000 {
            y = hp.update(0.4);
        }
        assert!(close(y, 1.86e-4, 1e-5), "{y}");
    }

    #[test]
    fn corner_above_nyquist_is_rejected() {
        // T = 1 ms: Nyquist 500 Hz.
        // (0.5 / 1e-3 is 499.99997 in f32.)
        assert!(matches!(
            LowPass::try_new("pvdf.lowpass", Hertz(600.0), T),
            Err(Error::AboveMaximum { name: "pvdf.lowpass", value: 600.0, max })
                if (max - 500.0).abs() < 1e-3
        ));
        assert!(LowPass::try_new("pvdf.lowpass", Hertz(499.0), T).is_ok());
        assert_eq!(
            HighPass::try_new("pvdf.highpass", Hertz(0.0), T),
            Err(Error::NonPositive("pvdf.highpass"))
        );
    }

    #[test]
    fn numeric_derivative_has_film_scale() {
        let mut d = Derivative::try_new(None, T).unwrap();
        // A ramp of 1 V/s in F_V: steps of 1 mV per 1 ms sample. Film equivalent
        // 5.5556e-4 s × 1 V/s = 5.5556e-4 V.
        assert_eq!(d.update(0.0), 0.0);
        for k in 1..5 {
            let r = d.update(k as f32 * 1e-3);
            assert!(close(r, 5.5556e-4, 1e-7), "{r}");
        }
    }

    #[test]
    fn pvdf_gain_offset_and_no_dc() {
        let pvdf = PvdfConfig {
            offset: Volts(1.65),
            gain: 2.0,
            ..PvdfConfig::default()
        };
        let mut c = Conditioner::try_new(&GaugeConfig::default(), &pvdf, None, T).unwrap();
        // At rest the film reads its offset (plus a drift): the rate is 0.
        let s = c.update(Volts(2.5), Some(Volts(1.70)));
        assert_eq!(s.pvdf_rate, Some(0.0));
        // A 1 mV rise of the reading: (1.701 − 1.70)·2 = 2 mV, times a = 0.99937 → 1.99874 mV.
        let s = c.update(Volts(2.5), Some(Volts(1.701)));
        assert!(close(s.pvdf_rate.unwrap(), 1.99874e-3, 2e-6));
    }

    #[test]
    fn film_readings_beyond_the_rate_limit_are_clamped_before_the_high_pass() {
        let mut c =
            Conditioner::try_new(&GaugeConfig::default(), &PvdfConfig::default(), None, T).unwrap();
        c.update(Volts(2.5), Some(Volts(0.0)));
        // A 5 V shear ring: the high-pass y = a·(y₋₁ + Δx), a = exp(−2π·0.1·T) = 0.99937, passes
        // Δx = 0.05 V (the default limit), not 5 V.
        let a = (-2.0 * core::f32::consts::PI * 0.1 * 1e-3f32).exp();
        let s = c.update(Volts(2.5), Some(Volts(5.0)));
        assert!(
            close(s.pvdf_rate.unwrap(), a * 0.05, 1e-7),
            "{:?}",
            s.pvdf_rate
        );
        // Back to rest: Δx = −0.05 V, the tail a·(a·0.05 − 0.05) = −3·10⁻⁵ V, where the unclamped
        // spike would leave a·(a·5 − 5) = −3 mV decaying over 1.6 s.
        let s = c.update(Volts(2.5), Some(Volts(0.0)));
        assert!(close(s.pvdf_rate.unwrap(), a * (a * 0.05 - 0.05), 1e-8));
        // A drift of 10 mV/s (10 µV per sample) for 1 s goes through as the plain high-pass's ramp
        // response a·Δx·(1 − aⁿ)/(1 − a) = 8.4 mV.
        let mut y = 0.0;
        for k in 1..=1000 {
            y = c
                .update(Volts(2.5), Some(Volts(k as f32 * 1e-5)))
                .pvdf_rate
                .unwrap();
        }
        let steady = a * 1e-5 / (1.0 - a) * (1.0 - a.powi(1000));
        assert!(close(y, steady, 5e-3 * steady), "{y} vs {steady}");
        // A ±5 V ring stays within ±0.05 V and zero-mean (no rectified offset to drive the law).
        let mut sum = 0.0;
        for k in 0..1000 {
            let v = if k % 2 == 0 { 5.0 } else { -5.0 };
            let r = c.update(Volts(2.5), Some(Volts(v))).pvdf_rate.unwrap();
            assert!(r.abs() <= 0.0501, "{r}");
            sum += r;
        }
        assert!((sum / 1000.0).abs() < 1e-3, "mean {}", sum / 1000.0);
        let p = PvdfConfig {
            rate_limit: Volts(0.0),
            ..PvdfConfig::default()
        };
        assert_eq!(p.validate(T), Err(Error::NonPositive("pvdf.rate_limit")));
    }

    #[test]
    fn bad_readings_do_not_poison_filters() {
        let mut c = Conditioner::try_new(
            &GaugeConfig::default(),
            &PvdfConfig::default(),
            Some(Hertz(100.0)),
            T,
        )
        .unwrap();
        c.update(Volts(2.6), Some(Volts(0.0)));
        c.update(Volts(2.6), Some(Volts(0.0)));
        let s = c.update(Volts(f32::NAN), Some(Volts(f32::INFINITY)));
        assert!(s.force.is_nan());
        assert_eq!(s.pvdf, Some(Channel::NonFinite));
        let s = c.update(Volts(1e30), Some(Volts(-1e30)));
        assert_eq!(s.gauge, Channel::OutOfRange);
        // Back to the old steady readings: the states were held, so both rates are 0 again.
        let s = c.update(Volts(2.6), Some(Volts(0.0)));
        assert_eq!(s.derivative_rate, 0.0);
        assert_eq!(s.pvdf_rate, Some(0.0));
    }

    #[test]
    fn config_errors_name_the_field() {
        let g = GaugeConfig {
            sensitivity: -0.044,
            ..GaugeConfig::default()
        };
        assert_eq!(g.validate(), Err(Error::NonPositive("gauge.sensitivity")));
        let g = GaugeConfig {
            rail_low: Volts(5.0),
            rail_high: Volts(0.0),
            ..GaugeConfig::default()
        };
        assert_eq!(g.validate(), Err(Error::InvertedRange("gauge.rails")));
        let p = PvdfConfig {
            gain: 0.0,
            ..PvdfConfig::default()
        };
        assert_eq!(p.validate(T), Err(Error::Zero("pvdf.gain")));
    }
}
