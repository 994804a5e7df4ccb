//! The thesis's numbers, each defined once with the place the thesis states it.
//!
//! Everything a table, a figure or a default sets beside the thesis (its gains, its measured and
//! computed results) is named here, so that a reader checks a value against one line of the
//! thesis and a change reaches every command. The printed models themselves (eq. (3), eq. (4)),
//! the gauge factor and the §2.4 step are in [`crate::models`]. Criteria of our own (tolerance
//! bands, search brackets) are not thesis numbers and stay beside the code that uses them.
//!
//! - top level: the gains of the tests and §3.1's critical gain, shared by §4.1 and §4.2;
//! - [`linear`]: the theoretical results of §4.1 (Figs. 24–26), the abstract and the sensor
//!   constants of §2.3 and §3.2, which `reproduce` recomputes from the printed models;
//! - [`experiments`]: the apparatus facts of §3.1 (Figs. 16–18) and the experimental results of
//!   §4.2 (Figs. 27–29), which `experiments` recomputes on the simulated apparatus.

/// A pair of loop gains: feedforward gain K (V/V) and rate feedback gain ℓ (V/V), both
/// dimensionless because the loop is closed in volts at the adder (Fig. 1).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Gains {
    /// Feedforward gain K (V/V).
    pub gain: f64,
    /// Rate feedback gain ℓ (V/V).
    pub rate_gain: f64,
}

impl Gains {
    /// The same K without rate feedback (ℓ = 0).
    pub const fn proportional(self) -> Self {
        Self {
            gain: self.gain,
            rate_gain: 0.0,
        }
    }
}

/// Test 1, "overshoot suppression" (§4.1, Fig. 24; again in §4.2, Fig. 27 and the impact test,
/// Fig. 29): K = 300 "responds with a moderate amount of overshoot", ℓ = 25 removes it.
pub const TEST1: Gains = Gains {
    gain: 300.0,
    rate_gain: 25.0,
};

/// Test 2, "speed enhancement" (§4.1, Fig. 25): K = 500, "nearly unstable" without rate
/// feedback, with ℓ = 30 "approximately" the fastest response without overshoot.
pub const TEST2: Gains = Gains {
    gain: 500.0,
    rate_gain: 30.0,
};

/// The proportional loop's stated instability limit, §3.1: the last pole of eq. (3) was placed by
/// Routh–Hurwitz so that K = 500 is critical, and the experiments found the loop unstable above
/// it.
pub const CRITICAL_GAIN: f64 = 500.0;

// Test 2's K is the stated critical gain ("nearly unstable"); Test 1's is below it.
const _: () = assert!(TEST2.gain == CRITICAL_GAIN && TEST1.gain < CRITICAL_GAIN);

/// The theoretical results of §4.1 (from eq. (3) and eq. (4)), the abstract, and the sensor
/// constants of §2.3 and §3.2.
pub mod linear {
    /// Overshoot at Test 1's K without rate feedback, %: §4.1 Test 1, Fig. 24a.
    pub const TEST1_P_OVERSHOOT: f64 = 25.0;
    /// Settling time at Test 1's K without rate feedback, s: §4.1 Test 1, Fig. 24a.
    pub const TEST1_P_SETTLING: f64 = 0.200;
    /// Settling time at Test 1's gains with rate feedback, s: §4.1 Test 1, Fig. 24b.
    pub const TEST1_PD_SETTLING: f64 = 0.150;
    /// Rise time with ℓ over rise time without at Test 1's K: "the same", §4.1 Test 1.
    pub const TEST1_RISE_RATIO: f64 = 1.0;
    /// Overshoot at Test 2's K without rate feedback, %: §4.1 Test 2, Fig. 25a.
    pub const TEST2_P_OVERSHOOT: f64 = 60.0;
    /// Settling time at Test 2's K without rate feedback, s: §4.1 Test 2, Fig. 25a.
    pub const TEST2_P_SETTLING: f64 = 0.700;
    /// Rise time at Test 2's gains with rate feedback, s: §4.1 Test 2, Fig. 25b.
    pub const TEST2_PD_RISE: f64 = 0.060;
    /// Rise time of the fastest monotonic response without rate feedback, s: §4.1 Test 2,
    /// Fig. 25c.
    pub const BEST_P_RISE: f64 = 0.500;
    /// Dominant damping ratio at Test 1's K, ℓ = 0: §4.1, Fig. 26.
    pub const ZETA_P_TEST1: f64 = 0.322;
    /// Dominant damping ratio at Test 2's K, ℓ = 0: §4.1, Fig. 26.
    pub const ZETA_P_TEST2: f64 = 0.213;
    /// Dominant damping ratio at Test 1's gains: §4.1, Fig. 26.
    pub const ZETA_PD_TEST1: f64 = 0.625;
    /// Dominant damping ratio at Test 2's gains: §4.1, Fig. 26.
    pub const ZETA_PD_TEST2: f64 = 0.608;
    /// Change of the proportional damping ratio from Test 1's K to Test 2's, %: §4.1.
    pub const ZETA_P_CHANGE: f64 = 40.0;
    /// Change of the PD damping ratio from Test 1's gains to Test 2's, %: §4.1.
    pub const ZETA_PD_CHANGE: f64 = 3.0;
    /// How many times more sensitive the proportional damping is than the PD: §4.1.
    pub const SENSITIVITY_RATIO: f64 = 13.0;
    /// Improvement in rise time by the PVDF sensor, %: the abstract.
    pub const ABSTRACT_RISE_IMPROVEMENT: f64 = 900.0;
    /// Reduction in overshoot by the PVDF sensor, %: the abstract.
    pub const ABSTRACT_OVERSHOOT_REDUCTION: f64 = 300.0;
    /// The PVDF sensor's "25 kHz high-frequency mode", Hz: §3.2.
    pub const SENSOR_MODE_FREQUENCY: f64 = 25e3;
    /// The buffer's input resistor, Ω: "a 1 megohm input resistor", §2.3.
    pub const INPUT_RESISTANCE: f64 = 1e6;
    /// The film's capacitance, F: "approximately 10 pF", §2.3.
    pub const FILM_CAPACITANCE: f64 = 10e-12;
    /// The input network's stated corner, Hz: "approximately 20 kHz", §2.3.
    pub const INPUT_CORNER: f64 = 20e3;
}

/// The apparatus facts of §3.1 (Figs. 16–18) and the experimental results of §4.2 (Figs. 27–29).
pub mod experiments {
    /// The continuous amplifier's dead zone, V of drive: "the 2-volt dead zone", §3.1, Fig. 16.
    pub const DEAD_ZONE: f64 = 2.0;
    /// An open-loop step of Fig. 18: the drive and the force-signal level reached.
    #[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
    pub struct OpenLoopStep {
        /// Drive voltage of the step, V.
        pub drive: f64,
        /// Force signal it levels off at, V.
        pub level: f64,
    }
    /// Fig. 18a, §3.1: a 7 V step "saturates at 100mV in less than 2 seconds".
    pub const OPEN_LOOP_HIGH: OpenLoopStep = OpenLoopStep {
        drive: 7.0,
        level: 0.100,
    };
    /// Fig. 18b, §3.1: a 2 V step "rises almost linearly until it saturates at 30mV".
    pub const OPEN_LOOP_LOW: OpenLoopStep = OpenLoopStep {
        drive: 2.0,
        level: 0.030,
    };
    /// The time within which Fig. 18a saturates, s: "in less than 2 seconds", §3.1.
    pub const OPEN_LOOP_SATURATION_TIME: f64 = 2.0;
    /// Steady-state error of the closed loop's step, % of the step: "can track step inputs
    /// without steady-state error", §3.1.
    pub const STEADY_STATE_ERROR: f64 = 0.0;
    /// Rise time with ℓ over rise time without at Test 1's K: "virtually unaffected", §4.2
    /// Test 1, Fig. 27.
    pub const TEST1_RISE_RATIO: f64 = 1.0;
    /// Rise time of the best monotonic response without rate feedback, s: §4.2 Test 2,
    /// Fig. 28b.
    pub const TEST2_P_RISE: f64 = 2.0;
    /// Minimum rise time with K and ℓ "increased together", s: §4.2 Test 2, Fig. 28a.
    pub const TEST2_PD_RISE: f64 = 0.090;
    /// The speed-up by rate feedback: "more than an order of magnitude", §4.2 Test 2.
    pub const SPEEDUP: f64 = 10.0;
    /// Peak force over the setpoint without rate feedback on impact: "more than 300 percent of
    /// desired value", §4.2 Impact Test, Fig. 29a.
    pub const IMPACT_P_PEAK_RATIO: f64 = 3.0;
    /// Time after impact after which the proportional response "is damped by friction", s: §4.2
    /// Impact Test, Fig. 29a.
    pub const IMPACT_P_SETTLING: f64 = 2.0;
    /// The largest overshoot read as "only a few percent", %: §4.2 Impact Test, Fig. 29b.
    pub const IMPACT_PD_OVERSHOOT: f64 = 5.0;
    /// Settling time after impact with rate feedback, s: "300 ms (after impact)", §4.2 Impact
    /// Test, Fig. 29b.
    pub const IMPACT_PD_SETTLING: f64 = 0.300;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The thesis's own figures for the changes of ζ (§4.1) follow from its own ζ of Fig. 26
    /// under |Δζ| / mean ζ, and its 13 is their ratio to within the rounding of "40" and "3".
    #[test]
    fn damping_changes_follow_from_the_stated_ratios() {
        let change = |a: f64, b: f64| 100.0 * (a - b).abs() / (0.5 * (a + b));
        let p = change(linear::ZETA_P_TEST1, linear::ZETA_P_TEST2);
        let pd = change(linear::ZETA_PD_TEST1, linear::ZETA_PD_TEST2);
        assert!((p - linear::ZETA_P_CHANGE).abs() < 1.0, "{p}");
        assert!((pd - linear::ZETA_PD_CHANGE).abs() < 0.5, "{pd}");
        assert!(
            (linear::ZETA_P_CHANGE / linear::ZETA_PD_CHANGE - linear::SENSITIVITY_RATIO).abs()
                < 0.5
        );
    }
}
