//! Slip detection from the film's vibration, and the reflex that answers it.
//!
//! A slipping contact rings: elements of the pad break loose, asperities catch and release, the
//! sliding object stick–slips, and a shear-sensitive film (§5.2.2) turns each event into a burst
//! of its 6.8 kHz thickness mode (§3.2, eq. (4)) — the high-frequency signature Howe and
//! Cutkosky (ICRA 1989) detected slip by. The grip's own force changes live below ~100 Hz; the
//! 200 Hz PWM's edges are spikes the firmware itself commands; contact is an impact whose
//! ringing the grasp sequencer knows the time of. So [`SlipDetector`]:
//!
//! 1. **Band-limits** the film's signal: a second-order high-pass at `band_low` (two first-order
//!    sections) and a first-order low-pass at `band_high`, at the detector's own sample rate
//!    (default 10 kHz, band 1–4 kHz: above the force loop and the PWM fundamental's first
//!    harmonics, below Nyquist).
//! 2. **Blanks** the samples the caller marks as following a bridge edge (the firmware knows
//!    when it switches): they neither add energy nor adapt the threshold.
//! 3. Takes the **energy** — the squared band signal smoothed over `energy_time`.
//! 4. Keeps an **adaptive baseline** B of that energy (time constant `baseline_time`, fed with
//!    the energy clipped to 2 B so a burst barely moves it, and never below `floor`).
//! 5. Runs a one-sided **CUSUM** on the energy relative to the baseline:
//!    `S ← max(0, S + E/B − 1 − drift)`; slip is declared when `S ≥ threshold`. `threshold`
//!    trades detection delay against false alarms (the ROC of the simulator's slip tests).
//! 6. Is **suppressed** for `suppress_time` after it is armed (contact, lift) and after every
//!    setpoint change (the motor's move shakes the film), and for the same time after each
//!    detection (one slip, one event).
//!
//! [`Reflex`] is the answer (Romano et al., IEEE T-RO 27(6), 2011, raise the grip on slip): the
//! new force target is `target × factor + step`, capped at the supervisor's force limit; then
//! the sequencer holds it. Nothing here allocates, divides or calls libm in `update`.

use num_traits::Float;
use piezogrip_units::{Hertz, Newtons, Seconds};

use crate::error::{Error, at_least, at_most, non_negative, positive};
use crate::grasp::{Grasp, GraspState};
use crate::{Output, SensorReadings};

/// The detector's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlipDetectorConfig {
    /// Detector sample period, s, in [10 µs, 1 ms]. Default 100 µs (10 kHz): the band's upper
    /// edge must sit below Nyquist.
    pub sample_period: Seconds<f32>,
    /// Lower band edge (second-order high-pass), Hz, > 0, below `band_high`. Default 1 kHz: five
    /// times the PWM fundamental, ten times the force loop's bandwidth.
    pub band_low: Hertz<f32>,
    /// Upper band edge (first-order low-pass), Hz, below Nyquist. Default 4 kHz.
    pub band_high: Hertz<f32>,
    /// Smoothing of the squared band signal, s, ≥ one sample. Default 2 ms.
    pub energy_time: Seconds<f32>,
    /// Time constant of the adaptive baseline, s, > `energy_time`. Default 0.2 s.
    pub baseline_time: Seconds<f32>,
    /// Least baseline energy, V², > 0. Default 1e-9 V² (a 32 µV rms band signal: below the
    /// film's 50 µV noise, so the noise sets the baseline).
    pub floor: f32,
    /// CUSUM allowance: the energy must exceed (1 + drift) × baseline to accumulate, ≥ 0.
    /// Default 3.
    pub drift: f32,
    /// CUSUM threshold, > 0 (in baseline-relative energy × samples). Default 40.
    pub threshold: f32,
    /// Quiet time after arming, after a setpoint change and after a detection, s, ≥ 0.
    /// Default 30 ms.
    pub suppress_time: Seconds<f32>,
}

impl Default for SlipDetectorConfig {
    fn default() -> Self {
        Self {
            sample_period: Seconds(1e-4),
            band_low: Hertz(1000.0),
            band_high: Hertz(4000.0),
            energy_time: Seconds(2e-3),
            baseline_time: Seconds(0.2),
            floor: 1e-9,
            drift: 3.0,
            threshold: 40.0,
            suppress_time: Seconds(0.03),
        }
    }
}

impl SlipDetectorConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), Error> {
        let t = positive("slip.sample_period", self.sample_period.0)?;
        at_least("slip.sample_period", t, 1e-5)?;
        at_most("slip.sample_period", t, 1e-3)?;
        let lo = positive("slip.band_low", self.band_low.0)?;
        let hi = positive("slip.band_high", self.band_high.0)?;
        at_most("slip.band_high", hi, 0.5 / t)?;
        if lo >= hi {
            return Err(Error::InvertedRange("slip.band_low..slip.band_high"));
        }
        let e = positive("slip.energy_time", self.energy_time.0)?;
        at_least("slip.energy_time", e, t)?;
        let b = positive("slip.baseline_time", self.baseline_time.0)?;
        at_least("slip.baseline_time", b, e)?;
        positive("slip.floor", self.floor)?;
        non_negative("slip.drift", self.drift)?;
        positive("slip.threshold", self.threshold)?;
        non_negative("slip.suppress_time", self.suppress_time.0)?;
        Ok(())
    }
}

/// What one detector sample computed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SlipSample {
    /// Smoothed band energy, V².
    pub energy: f32,
    /// Adaptive baseline, V².
    pub baseline: f32,
    /// CUSUM statistic.
    pub cusum: f32,
    /// Slip declared at this sample (one event per slip; the detector is quiet for
    /// `suppress_time` after it).
    pub onset: bool,
    /// The detector is suppressed or unarmed at this sample.
    pub suppressed: bool,
}

/// The slip detector (module docs). `Copy`, fixed-size, allocation-free.
#[derive(Clone, Copy, Debug)]
pub struct SlipDetector {
    config: SlipDetectorConfig,
    hp_a: f32,
    lp_a: f32,
    e_a: f32,
    b_a: f32,
    suppress_samples: u32,
    // state
    hp1_x: f32,
    hp1_y: f32,
    hp2_y: f32,
    lp_y: f32,
    energy: f32,
    baseline: f32,
    cusum: f32,
    quiet: u32,
    armed: bool,
    setpoint: f32,
    primed: bool,
    detections: u32,
}

impl SlipDetector {
    /// Validates `config` and builds the detector unarmed.
    pub fn try_new(config: SlipDetectorConfig) -> Result<Self, Error> {
        config.validate()?;
        let t = config.sample_period.0;
        let tau = core::f32::consts::TAU;
        // First-order sections by the matched pole: a = e^{−ωT}.
        let hp_a = Float::exp(-tau * config.band_low.0 * t);
        let lp_a = Float::exp(-tau * config.band_high.0 * t);
        let e_a = Float::exp(-t / config.energy_time.0);
        let b_a = Float::exp(-t / config.baseline_time.0);
        let q = config.suppress_time.0 / t;
        let suppress_samples = if q >= u32::MAX as f32 {
            u32::MAX
        } else {
            Float::ceil(q) as u32
        };
        Ok(Self {
            config,
            hp_a,
            lp_a,
            e_a,
            b_a,
            suppress_samples,
            hp1_x: 0.0,
            hp1_y: 0.0,
            hp2_y: 0.0,
            lp_y: 0.0,
            energy: 0.0,
            baseline: config.floor,
            cusum: 0.0,
            quiet: 0,
            armed: false,
            setpoint: 0.0,
            primed: false,
            detections: 0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SlipDetectorConfig {
        &self.config
    }

    /// Detections since construction (wrapping).
    pub fn detections(&self) -> u32 {
        self.detections
    }

    /// Starts a quiet period now (the caller knows of a disturbance the detector cannot see).
    pub fn suppress(&mut self) {
        self.quiet = self.suppress_samples;
        self.cusum = 0.0;
    }

    /// One sample of the film's signal `rate` (V, the raw buffer output). `blank`: this sample
    /// follows a bridge edge (PWM pickup); `setpoint`: the force setpoint now (N; a change starts
    /// a quiet period); `armed`: whether slip is to be reported (a rising edge starts a quiet
    /// period). Non-finite input is treated as a blanked sample.
    #[inline]
    pub fn update(&mut self, rate: f32, blank: bool, setpoint: f32, armed: bool) -> SlipSample {
        if !self.primed {
            self.primed = true;
            self.hp1_x = if rate.is_finite() { rate } else { 0.0 };
            self.setpoint = setpoint;
        }
        if armed && !self.armed {
            self.suppress();
        }
        self.armed = armed;
        if setpoint != self.setpoint && !(setpoint.is_nan() && self.setpoint.is_nan()) {
            self.setpoint = setpoint;
            self.suppress();
        }
        let usable = !blank && rate.is_finite();
        if usable {
            // y[n] = a (y[n−1] + x[n] − x[n−1]), twice; then the low-pass.
            let y1 = self.hp_a * (self.hp1_y + rate - self.hp1_x);
            self.hp1_x = rate;
            let y2 = self.hp_a * (self.hp2_y + y1 - self.hp1_y);
            self.hp1_y = y1;
            self.hp2_y = y2;
            self.lp_y = y2 + self.lp_a * (self.lp_y - y2);
            let e = self.lp_y * self.lp_y;
            self.energy = e + self.e_a * (self.energy - e);
        }
        let suppressed = !armed || self.quiet > 0;
        if self.quiet > 0 {
            self.quiet -= 1;
        }
        let mut onset = false;
        if usable {
            let b = self.baseline;
            let ratio = self.energy * self.inv(b);
            if !suppressed {
                let s = self.cusum + ratio - 1.0 - self.config.drift;
                self.cusum = if s > 0.0 { s.min(1e9) } else { 0.0 };
                if self.cusum >= self.config.threshold {
                    onset = true;
                    self.detections = self.detections.wrapping_add(1);
                    self.suppress();
                }
            } else {
                self.cusum = 0.0;
            }
            if !onset && self.cusum == 0.0 {
                // Robust baseline: a burst is clipped to twice the baseline.
                let e = self.energy.min(2.0 * b);
                let nb = e + self.b_a * (b - e);
                self.baseline = if nb > self.config.floor {
                    nb
                } else {
                    self.config.floor
                };
            }
        }
        SlipSample {
            energy: self.energy,
            baseline: self.baseline,
            cusum: self.cusum,
            onset,
            suppressed,
        }
    }

    /// 1/b by two Newton steps from the float's exponent (no division in the update path;
    /// b ≥ floor > 0 is guaranteed). Relative error below 1e-4.
    #[inline]
    fn inv(&self, b: f32) -> f32 {
        // Seed 1/b from the bit pattern (the classic 0x7EF311C7 − i).
        let i = 0x7EF3_11C7u32.wrapping_sub(b.to_bits());
        let mut x = f32::from_bits(i);
        for _ in 0..3 {
            x = x * (2.0 - b * x);
        }
        x
    }
}

/// The grasp sequencer with its slip detector beside it: the per-sample glue that the simulator's
/// slip runner (`piezogrip_sim::slip`) and the device link (`piezogrip_link::Device`) both call,
/// so that the two run the detector the same way.
///
/// The detector runs at its own rate ([`SlipGraspDetector::detect`], 10 kHz by default), the
/// sequencer at the controller's ([`SlipGrasp::update`]). Between two sequencer updates the
/// detector sees the sequencer as the last update left it: the force setpoint's target (a change
/// starts a quiet period) and whether the sequencer holds the object (ForceControl, Hold, Lift or
/// Place: the detector is armed, if detection is on). Those two are taken after every update
/// ([`SlipGrasp::refresh`]), not read live, so that a host command arriving between the film's
/// samples and the next update (as on the link, where a burst of film samples comes with the
/// control sample) does not act on samples taken before it. A detection is latched and passed to
/// the next update ([`Grasp::update_with_slip`]), which applies the reflex in Lift.
#[derive(Clone, Copy, Debug)]
pub struct SlipGrasp {
    /// The sequencer.
    pub grasp: Grasp,
    /// The detector with its latched verdict and its view of the sequencer.
    pub detector: SlipGraspDetector,
}

/// The detector half of [`SlipGrasp`]: what a detector sample needs, apart from the sequencer.
#[derive(Clone, Copy, Debug)]
pub struct SlipGraspDetector {
    detector: SlipDetector,
    detection: bool,
    pending: bool,
    setpoint: f32,
    holding: bool,
}

impl SlipGraspDetector {
    /// One detector sample of the film's signal `film` (V); `blank`: it follows a bridge edge.
    /// A slip onset is latched for the next update.
    #[inline]
    pub fn detect(&mut self, film: f32, blank: bool) -> SlipSample {
        let s = self
            .detector
            .update(film, blank, self.setpoint, self.holding && self.detection);
        if s.onset {
            self.pending = true;
        }
        s
    }

    /// The latched verdict, cleared (what the next update gets).
    #[inline]
    pub fn take_slip(&mut self) -> bool {
        core::mem::replace(&mut self.pending, false)
    }

    /// The setpoint target the detector watches, N (as of the last update).
    pub fn setpoint(&self) -> f32 {
        self.setpoint
    }

    /// Whether the sequencer held the object at the last update (the detector armed when
    /// detection is on).
    pub fn holding(&self) -> bool {
        self.holding
    }

    /// Whether detection is on (off: the detector runs unarmed and never reports).
    pub fn detection(&self) -> bool {
        self.detection
    }

    /// The detector.
    pub fn detector(&self) -> &SlipDetector {
        &self.detector
    }
}

impl SlipGrasp {
    /// The sequencer with `detector` beside it; `detection` off leaves the detector unarmed.
    pub fn new(grasp: Grasp, detector: SlipDetector, detection: bool) -> Self {
        let mut s = Self {
            grasp,
            detector: SlipGraspDetector {
                detector,
                detection,
                pending: false,
                setpoint: 0.0,
                holding: false,
            },
        };
        s.refresh();
        s
    }

    /// Takes the sequencer's setpoint target and holding state for the detector samples up to
    /// the next update (after every update; [`SlipGrasp::update`] does it).
    #[inline]
    pub fn refresh(&mut self) {
        self.detector.setpoint = self.grasp.controller().setpoint_target().0;
        self.detector.holding = matches!(
            self.grasp.state(),
            GraspState::ForceControl | GraspState::Hold | GraspState::Lift | GraspState::Place
        );
    }

    /// One control sample: the sequencer with the latched verdict, then [`SlipGrasp::refresh`].
    pub fn update(&mut self, readings: SensorReadings) -> Output {
        let slip = self.detector.take_slip();
        let out = self.grasp.update_with_slip(readings, slip);
        self.refresh();
        out
    }
}

/// The reflex's parameters: how much the grip rises on a slip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReflexConfig {
    /// Raise the target on slip (in the sequencer's Lift state). Default true.
    pub enabled: bool,
    /// Multiplier of the present target, in [1, 10]. Default 1.8.
    pub factor: f32,
    /// Added after the factor, N, ≥ 0. Default 0.5 N.
    pub step: Newtons<f32>,
    /// After a raise, slips reported within this time are counted but do not raise again, s,
    /// ≥ 0: the creeping rim of the pad keeps ringing while the force loop delivers the raise
    /// (§4.1: 60–100 ms rise), and each ring must not compound the raise. Default 60 ms.
    pub refractory: Seconds<f32>,
}

impl Default for ReflexConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            factor: 1.8,
            step: Newtons(0.5),
            refractory: Seconds(0.06),
        }
    }
}

impl ReflexConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), Error> {
        let f = positive("reflex.factor", self.factor)?;
        at_least("reflex.factor", f, 1.0)?;
        at_most("reflex.factor", f, 10.0)?;
        non_negative("reflex.step", self.step.0)?;
        non_negative("reflex.refractory", self.refractory.0)?;
        Ok(())
    }

    /// The raised target for the present `target`, capped at `limit`, N.
    #[inline]
    pub fn raise(&self, target: f32, limit: f32) -> f32 {
        let t = target * self.factor + self.step.0;
        if t < limit { t } else { limit }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn det() -> SlipDetector {
        SlipDetector::try_new(SlipDetectorConfig::default()).unwrap()
    }

    #[test]
    fn reciprocal_is_accurate_over_the_range() {
        let d = det();
        let mut b = 1e-12f32;
        while b < 1e6 {
            let r = d.inv(b) * b;
            assert!((r - 1.0).abs() < 1e-4, "b = {b}: {r}");
            b *= 1.37;
        }
    }

    #[test]
    fn band_pass_gain_at_its_centre_and_outside() {
        // A 2 kHz sine passes at the product of the sections' gains |a(1 − z⁻¹)/(1 − a z⁻¹)|² ×
        // |(1 − b)/(1 − b z⁻¹)|; 50 Hz is stopped by the second-order high-pass (≈ (f/f_lo)²).
        let cfg = SlipDetectorConfig::default();
        let t = cfg.sample_period.0 as f64;
        let a = (-core::f64::consts::TAU * cfg.band_low.0 as f64 * t).exp();
        let b = (-core::f64::consts::TAU * cfg.band_high.0 as f64 * t).exp();
        let gain = |f: f64| {
            let w = core::f64::consts::TAU * f * t;
            let z1 = num(w);
            let hp = a * (1.0 - z1.0).hypot(-z1.1) / (1.0 - a * z1.0).hypot(-a * z1.1);
            let lp = (1.0 - b) / (1.0 - b * z1.0).hypot(-b * z1.1);
            hp * hp * lp
        };
        fn num(w: f64) -> (f64, f64) {
            // z⁻¹ = e^{−jw} = (cos w, −sin w)
            (w.cos(), -w.sin())
        }
        for (f, want) in [(2000.0, gain(2000.0)), (50.0, gain(50.0))] {
            let mut d = det();
            // The amplitude from the mean square over whole periods (samples miss the crest).
            let mut sq = 0.0;
            for k in 0..40_000 {
                let x = (core::f64::consts::TAU * f * k as f64 * t).sin() as f32;
                d.update(x, false, 0.0, false);
                if k >= 20_000 {
                    sq += (d.lp_y as f64).powi(2);
                }
            }
            let peak = (2.0 * sq / 20_000.0).sqrt();
            assert!(
                (peak - want).abs() < 0.02 * want + 1e-4,
                "{f} Hz: {peak} vs {want}"
            );
        }
        assert!(gain(50.0) < 0.01 && gain(2000.0) > 0.3);
    }

    #[test]
    fn a_burst_is_detected_and_steady_noise_is_not() {
        // Deterministic pseudo-noise (an LCG) of 50 µV, then a 2 kHz burst of 2 mV.
        let mut d = det();
        let mut s = 12345u32;
        let mut noise = || {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (s >> 8) as f32 / 16_777_216.0 - 0.5
        };
        let mut alarms = 0;
        for _ in 0..50_000 {
            if d.update(1.7e-4 * noise(), false, 2.0, true).onset {
                alarms += 1;
            }
        }
        assert_eq!(alarms, 0, "steady noise raised an alarm");
        let mut at = None;
        for k in 0..200 {
            let x = 2e-3 * (core::f32::consts::TAU * 2000.0 * k as f32 * 1e-4).sin();
            if d.update(x + 1.7e-4 * noise(), false, 2.0, true).onset {
                at = Some(k);
                break;
            }
        }
        let k = at.expect("the burst was not detected");
        assert!(k < 50, "detected after {k} samples");
    }

    #[test]
    fn suppressed_after_arming_and_setpoint_changes_and_blanked_samples_ignored() {
        let mut d = det();
        let burst = |k: u32| 5e-3 * (core::f32::consts::TAU * 2000.0 * k as f32 * 1e-4).sin();
        for k in 0..1000 {
            d.update(0.0, false, 1.0, false);
            let _ = k;
        }
        // Arming starts 30 ms (300 samples) of quiet: a burst inside it is not reported.
        for k in 0..290 {
            assert!(!d.update(burst(k), false, 1.0, true).onset, "k = {k}");
        }
        let mut d = det();
        for _ in 0..5000 {
            d.update(0.0, false, 1.0, true);
        }
        // Blanked samples carry no energy.
        for k in 0..2000 {
            assert!(!d.update(burst(k), true, 1.0, true).onset);
        }
        // A setpoint change: quiet again.
        for k in 0..290 {
            assert!(!d.update(burst(k), false, 2.0, true).onset, "k = {k}");
        }
    }

    #[test]
    fn config_errors_and_reflex() {
        let c = SlipDetectorConfig {
            band_high: Hertz(6000.0),
            ..SlipDetectorConfig::default()
        };
        assert!(matches!(
            c.validate(),
            Err(Error::AboveMaximum {
                name: "slip.band_high",
                ..
            })
        ));
        let c = SlipDetectorConfig {
            band_low: Hertz(5000.0),
            ..SlipDetectorConfig::default()
        };
        assert!(c.validate().is_err());
        let r = ReflexConfig::default();
        assert_eq!(r.raise(2.0, 25.0), 4.1);
        assert_eq!(r.raise(20.0, 25.0), 25.0);
        assert!(ReflexConfig { factor: 0.5, ..r }.validate().is_err());
    }

    #[test]
    fn the_glue_watches_the_last_updates_state_and_passes_the_verdict_on() {
        use crate::{ControllerConfig, GraspConfig, SensorReadings};
        use piezogrip_units::Volts;
        let config = GraspConfig {
            controller: ControllerConfig::thesis_test1(),
            ..GraspConfig::default()
        };
        let gauge = config.controller.gauge;
        let mut g = Grasp::try_new(config).unwrap();
        g.start(Newtons(1.0)).unwrap();
        let mut sg = SlipGrasp::new(g, det(), true);
        // Open/approach: the detector is not armed.
        assert!(!sg.detector.holding());
        let reading = |f: f32, k: u64| {
            SensorReadings::new(
                Volts(gauge.bias.0 + gauge.sensitivity * f),
                Some(Volts(0.0)),
                k * 1000,
            )
        };
        let mut k = 0;
        while sg.grasp.state() != GraspState::ForceControl && k < 50 {
            sg.update(reading(1.0, k));
            k += 1;
        }
        assert_eq!(sg.grasp.state(), GraspState::ForceControl);
        assert!(sg.detector.holding());
        assert_eq!(
            sg.detector.setpoint(),
            sg.grasp.controller().setpoint_target().0
        );
        // A host command between two updates changes the sequencer at once, but the detector
        // keeps watching what the last update left until the next one.
        let before = sg.detector.setpoint();
        sg.grasp.start(Newtons(2.0)).unwrap();
        assert_eq!(sg.detector.setpoint(), before);
        assert!(sg.grasp.lift());
        sg.update(reading(2.0, k));
        k += 1;
        assert_eq!(
            sg.detector.setpoint(),
            sg.grasp.controller().setpoint_target().0
        );
        // 50 ms of quiet film passes the quiet period; then a loud 2 kHz ring: one onset,
        // latched until the next update, which counts it in Lift and raises the target by the
        // reflex's defaults: 2 N × 1.8 + 0.5 N.
        for j in 0..500u32 {
            let x = 1e-5 * ((j * 7919 % 101) as f32 / 101.0 - 0.5);
            assert!(!sg.detector.detect(x, false).onset);
        }
        let mut onset = false;
        for j in 0..200u32 {
            let x = 2e-3 * (core::f32::consts::TAU * 2000.0 * j as f32 * 1e-4).sin();
            onset |= sg.detector.detect(x, false).onset;
        }
        assert!(onset, "the ring was not detected");
        assert_eq!(sg.grasp.status().slip_count, 0);
        sg.update(reading(2.0, k));
        let st = sg.grasp.status();
        assert_eq!(st.slip_count, 1);
        assert_eq!(st.extra_force.0, 2.0 * 1.8 + 0.5 - 2.0);
        // The verdict was consumed.
        assert!(!sg.detector.take_slip());
    }
}
