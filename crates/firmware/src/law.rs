//! The control laws of Chapter IV and the setpoint ramp.
//!
//! All signals are volts at the adder (§2.4): the reference r and the force signal F are
//! 0.022 V/N × force ([`ADDER_VOLTS_PER_NEWTON`](crate::conditioning::ADDER_VOLTS_PER_NEWTON):
//! the gauge's 44 mV/N halved by the offset circuit of Fig. 13), the rate signal Ḟ is the PVDF
//! buffer output R(s)·F (eq. (4)) or its numeric equivalent, and the output u is the motor-input
//! voltage of G(s) (eq. (3)). Both gains are therefore dimensionless (V/V):
//!
//! * [`Law::Fig1`], the thesis's chosen design (Figure 1): u = K·(r − F − ℓ·Ḟ). The rate gain sits
//!   inside the feedforward gain, so the damping scales with K: "if the rate feedback is set to
//!   prevent overshoot at a particular feedforward gain, only small changes in the rate feedback
//!   gain will be required" (Chapter IV). Thesis settings: K = 300, ℓ = 25 (Test 1) and K = 500,
//!   ℓ = 30 (Test 2).
//! * [`Law::Fig23`], the alternative of Figure 23 that decouples the gains: u = K·(r − F) − ℓ·Ḟ.
//!   The same damping as Fig. 1 needs ℓ₂₃ = K·ℓ₁ (7 500 for Test 1).
//!
//! The laws are pure functions; the sample period enters only through the conditioning (the
//! numeric derivative and the filters) and the setpoint ramp, never hidden in a gain.

/// Which block diagram the controller implements: the workspace's one loop enum (the thesis
/// crate re-exports it as `LoopKind`, the gripper file reads it as its `law`, the command line
/// as `--loop`). Its spellings are [`Law::name`] (`"fig1"`, `"fig23"`: [`FromStr`] and
/// [`Display`] use it), [`Law::figure`] and [`Law::description`].
///
/// [`FromStr`]: core::str::FromStr
/// [`Display`]: core::fmt::Display
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Law {
    /// Figure 1: u = K·(r − F − ℓ·Ḟ).
    #[default]
    Fig1,
    /// Figure 23: u = K·(r − F) − ℓ·Ḟ.
    Fig23,
}

/// The one spelling table of [`Law`]: (law, name, figure, description).
const SPELLINGS: [(Law, &str, &str, &str); 2] = [
    (
        Law::Fig1,
        "fig1",
        "Figure 1",
        "Figure 1: u = K·(r − F − ℓ·R F)",
    ),
    (
        Law::Fig23,
        "fig23",
        "Figure 23",
        "Figure 23: u = K·(r − F) − ℓ·R F",
    ),
];

/// A law's name that is neither `"fig1"` nor `"fig23"` (the caller names the value).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParseLawError;

impl core::fmt::Display for ParseLawError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("expected \"fig1\" or \"fig23\"")
    }
}

impl core::error::Error for ParseLawError {}

impl Law {
    /// Both laws, Figure 1 first.
    pub const ALL: [Law; 2] = [Law::Fig1, Law::Fig23];
    /// Their names, in the order of [`Law::ALL`].
    pub const NAMES: [&'static str; 2] = [SPELLINGS[0].1, SPELLINGS[1].1];

    const fn spelling(self) -> (Law, &'static str, &'static str, &'static str) {
        // The discriminants are the table's indices (Fig1 = 0, Fig23 = 1).
        SPELLINGS[self as usize]
    }

    /// `"fig1"` or `"fig23"`: the name in files, flags and query strings.
    pub const fn name(self) -> &'static str {
        self.spelling().1
    }

    /// `"Figure 1"` or `"Figure 23"`.
    pub const fn figure(self) -> &'static str {
        self.spelling().2
    }

    /// The figure and its law, `"Figure 1: u = K·(r − F − ℓ·R F)"`.
    pub const fn description(self) -> &'static str {
        self.spelling().3
    }

    /// The law's output u (V) for gains `gain` = K and `rate_gain` = ℓ (both V/V), reference
    /// `reference` = r, force signal `force` = F and rate signal `rate` = Ḟ (all V at the adder).
    #[inline]
    pub fn control(self, gain: f32, rate_gain: f32, reference: f32, force: f32, rate: f32) -> f32 {
        match self {
            Self::Fig1 => gain * (reference - force - rate_gain * rate),
            Self::Fig23 => gain * (reference - force) - rate_gain * rate,
        }
    }
}

impl core::fmt::Display for Law {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

impl core::str::FromStr for Law {
    type Err = ParseLawError;

    /// `"fig1"` or `"fig23"`, exactly.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        SPELLINGS
            .iter()
            .find(|sp| sp.1 == s)
            .map(|sp| sp.0)
            .ok_or(ParseLawError)
    }
}

/// Where the rate-of-force signal Ḟ comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RateSource {
    /// The PVDF film (§2.3): each reading must carry a `pvdf` value, or the supervisor faults.
    #[default]
    Pvdf,
    /// Backward difference of the (optionally low-passed) force signal, scaled to the film's
    /// R(s) slope, for grippers without a film or to compare film against differentiation.
    NumericDerivative,
}

/// Moves the active reference toward its target by at most `step` volts per sample.
///
/// With no limit (`step` = ∞) a new target takes effect at the next sample: the thesis's step
/// tests (§2.4, Fig. 5: a step from 0.45 N to 2.7 N) need exactly that.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetpointRamp {
    current: f32,
    target: f32,
    step: f32,
}

impl SetpointRamp {
    /// A ramp at rest at `value` V, limited to `step` V per sample (> 0; ∞ for no limit).
    pub const fn new(value: f32, step: f32) -> Self {
        Self {
            current: value,
            target: value,
            step,
        }
    }

    /// Sets a new target, V; the active value moves toward it from the next [`Self::advance`].
    pub fn set_target(&mut self, target: f32) {
        self.target = target;
    }

    /// Jumps to `value` at once (target and active value both).
    pub fn preset(&mut self, value: f32) {
        self.current = value;
        self.target = value;
    }

    /// One sample: moves the active value toward the target and returns it.
    #[inline]
    pub fn advance(&mut self) -> f32 {
        let diff = self.target - self.current;
        // Within one step: land exactly on the target (sums of `step` never quite reach it).
        if diff.abs() <= self.step {
            self.current = self.target;
        } else if diff > 0.0 {
            self.current += self.step;
        } else {
            self.current -= self.step;
        }
        self.current
    }

    /// The active reference, V.
    pub fn current(&self) -> f32 {
        self.current
    }

    /// The largest change per sample, V (∞ without a limit).
    pub fn max_step(&self) -> f32 {
        self.step
    }

    /// The target, V.
    pub fn target(&self) -> f32 {
        self.target
    }

    /// Whether the active value has reached the target.
    pub fn settled(&self) -> bool {
        self.current == self.target
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn names_round_trip_and_nothing_else_parses() {
        for law in Law::ALL {
            assert_eq!(law.name().parse::<Law>(), Ok(law));
            assert!(law.description().starts_with(law.figure()));
        }
        assert_eq!(Law::Fig1.name(), "fig1");
        assert_eq!(Law::Fig23.name(), "fig23");
        assert_eq!(SPELLINGS[Law::Fig23 as usize].0, Law::Fig23);
        for bad in ["", "Fig1", "fig 1", "fig2", "figure1"] {
            assert_eq!(bad.parse::<Law>(), Err(ParseLawError));
        }
    }

    use super::*;

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() <= 1e-5 * b.abs().max(1.0)
    }

    #[test]
    fn fig1_law_test1_operating_point() {
        // K = 300, ℓ = 25, r = 2.7 N·0.044 = 0.1188 V, F = 0.45 N·0.044 = 0.0198 V,
        // Ḟ = 1 mV: u = 300·(0.1188 − 0.0198 − 25·0.001) = 300·0.074 = 22.2 V.
        let u = Law::Fig1.control(300.0, 25.0, 0.1188, 0.0198, 0.001);
        assert!(close(u, 22.2), "{u}");
    }

    #[test]
    fn fig1_law_test2_operating_point() {
        // K = 500, ℓ = 30, r = 0.1188, F = 0.1 V, Ḟ = 0.5 mV:
        // u = 500·(0.1188 − 0.1 − 0.015) = 500·0.0038 = 1.9 V.
        let u = Law::Fig1.control(500.0, 30.0, 0.1188, 0.1, 0.0005);
        assert!(close(u, 1.9), "{u}");
    }

    #[test]
    fn fig23_law_decouples_the_rate_gain() {
        // K = 300, ℓ = 25: u = 300·(0.1188 − 0.0198) − 25·0.001 = 29.7 − 0.025 = 29.675 V.
        let u = Law::Fig23.control(300.0, 25.0, 0.1188, 0.0198, 0.001);
        assert!(close(u, 29.675), "{u}");
        // ℓ₂₃ = K·ℓ₁ = 7500 reproduces Fig. 1's 22.2 V.
        let u = Law::Fig23.control(300.0, 7500.0, 0.1188, 0.0198, 0.001);
        assert!(close(u, 22.2), "{u}");
    }

    #[test]
    fn rate_feedback_opposes_rising_force() {
        // At zero error a rising force (Ḟ > 0) must command opening (u < 0) in both laws.
        assert!(Law::Fig1.control(300.0, 25.0, 0.1, 0.1, 0.001) < 0.0);
        assert!(Law::Fig23.control(300.0, 25.0, 0.1, 0.1, 0.001) < 0.0);
    }

    #[test]
    fn ramp_limits_the_step() {
        // 0.01 V per sample from 0.0198 V toward 0.1188 V: 0.0298, 0.0398, … reaches the
        // target after ceil(0.099 / 0.01) = 10 samples and stays.
        let mut r = SetpointRamp::new(0.0198, 0.01);
        r.set_target(0.1188);
        assert!(close(r.advance(), 0.0298));
        assert!(close(r.advance(), 0.0398));
        for _ in 0..7 {
            r.advance();
        }
        assert!(!r.settled());
        assert_eq!(r.advance(), 0.1188);
        assert!(r.settled());
        assert_eq!(r.advance(), 0.1188);
        // Downward too: 0.1188 − 0.01 = 0.1088, then within one step of 0.1: lands on it.
        r.set_target(0.1);
        assert!(close(r.advance(), 0.1088));
        assert_eq!(r.advance(), 0.1);
    }

    #[test]
    fn unlimited_ramp_steps_at_once() {
        let mut r = SetpointRamp::new(0.0198, f32::INFINITY);
        r.set_target(0.1188);
        assert_eq!(r.advance(), 0.1188);
    }
}
