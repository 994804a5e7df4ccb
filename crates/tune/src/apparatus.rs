//! Tuning on the simulated apparatus: the same objectives and search, with each point evaluated
//! by the nonlinear simulator (PWM, backlash, friction, self-locking, contact and impact).
//!
//! [`ApparatusEval`] runs one scenario of `piezogrip-sim` at the gains and turns its force, at
//! every integrator step, into [`Metrics`]: rise and settling time and overshoot of the force
//! step (the simulator's step metrics under the problem's [`Problem::step_info`] rise limits and
//! settling band; a run that has not settled, never touched the object or has no step fails with
//! the reason), the integral of absolute
//! error, "monotonic" by the simulator's criterion (§4.2 Test 2: the force never falls back by
//! more than 1 % of the step), the largest drive voltage, and the peak force (the impact test's
//! constraint). Margins are a property of the linear model and are refused here.
//! [`sample_apparatus`] draws apparatus variants for the robust search — backlash, gear
//! friction, and the object's stiffness and damping spread by ±X %.

use crate::error::{Error, Result};
use crate::eval::Metrics;
use crate::problem::{Constraint, Problem};
use crate::search::Evaluator;
use piezogrip_lti::StepInfoOptions;
use piezogrip_plant::Apparatus;
use piezogrip_sim::summary::StepMetrics;
use piezogrip_sim::{ControllerChoice, Scenario, ScenarioOptions, run_scenario};
use piezogrip_thesis::LoopKind;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Which experiment scores a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Test {
    /// The 0.45 → 2.7 N step in contact (Figs. 27–28).
    ForceStep,
    /// Closing from wide open onto the object (Fig. 29).
    Impact,
}

impl Test {
    fn scenario(self) -> Scenario {
        match self {
            Test::ForceStep => Scenario::ForceStep,
            Test::Impact => Scenario::Impact,
        }
    }
}

/// Evaluates gains on the simulated apparatus.
#[derive(Debug, Clone)]
pub struct ApparatusEval {
    /// The apparatus.
    pub apparatus: Apparatus,
    /// The experiment.
    pub test: Test,
    /// The loop architecture.
    pub kind: LoopKind,
    /// Duration of each run (s).
    pub t_end: f64,
    /// Noise seed (the same for every point: common random numbers).
    pub seed: u64,
    /// Rise limits and settling band (the problem's; the initial value is the force at the
    /// step).
    pub step_info: StepInfoOptions,
}

impl ApparatusEval {
    /// An evaluator for `problem`'s loop on `apparatus`; refuses constraints the apparatus cannot
    /// evaluate (gain and phase margins belong to the linear model).
    pub fn try_new(
        problem: &Problem,
        apparatus: Apparatus,
        test: Test,
        t_end: f64,
        seed: u64,
    ) -> Result<Self> {
        for c in &problem.constraints {
            if matches!(
                c,
                Constraint::MinGainMargin(_) | Constraint::MinPhaseMargin(_)
            ) {
                return Err(Error::Invalid {
                    name: c.name(),
                    value: c.limit(),
                    expected: "a linear-model tune (margins are not defined for the nonlinear apparatus)",
                });
            }
        }
        if !(t_end.is_finite() && t_end > 0.0 && t_end <= 60.0) {
            return Err(Error::Invalid {
                name: "t_end",
                value: t_end,
                expected: "in (0, 60] s",
            });
        }
        apparatus
            .validate()
            .map_err(|e| Error::Other(format!("apparatus: {e}")))?;
        Ok(Self {
            apparatus,
            test,
            kind: problem.kind,
            t_end,
            seed,
            step_info: problem.step_info,
        })
    }
}

impl Evaluator for ApparatusEval {
    fn evaluate(&self, gain: f64, rate_gain: f64) -> Metrics {
        let opts = ScenarioOptions {
            gain: Some(gain),
            rate_gain: Some(rate_gain),
            t_end: Some(self.t_end),
            seed: self.seed,
            controller: ControllerChoice::Analog { law: self.kind },
            ..ScenarioOptions::default()
        };
        let out = match run_scenario(&self.apparatus, self.test.scenario(), &opts) {
            Ok(o) => o,
            Err(e) => {
                let stable = !matches!(e, piezogrip_sim::Error::Diverged { .. });
                return Metrics::failed(gain, rate_gain, stable, e.to_string());
            }
        };
        let s = &out.summary;
        let tr = &out.trace;
        let fail = |why: String| Metrics::failed(gain, rate_gain, true, why);
        let info = match out.step_metrics(&self.step_info) {
            StepMetrics::Settled(info) => info,
            StepMetrics::NotSettled { tail, .. } => {
                return fail(format!(
                    "the force did not settle: {:.3} N peak-to-peak{} over the last {:.2} s",
                    tail.peak_to_peak,
                    tail.frequency
                        .map_or(String::new(), |hz| format!(" at {hz:.2} Hz")),
                    tail.to - tail.from
                ));
            }
            StepMetrics::NoContact => return fail("the jaw never touched the object".into()),
            StepMetrics::NotApplicable(why) => return fail(format!("no step metrics: {why}")),
        };
        let (rise, settle, os) = (info.rise_time, info.settling_time, info.overshoot);
        let Some(sp) = s.setpoint else {
            return fail("the scenario has no setpoint".into());
        };
        // ∫|F_sp − F| / |F_sp − F₀| dt after the step, at every integrator step.
        let (f, dt) = (&out.record.force, out.record.dt);
        let f0 = f.first().copied().unwrap_or(0.0);
        let span = (sp - f0).abs().max(1e-12);
        let mut iae = 0.0;
        for (k, w) in f.windows(2).enumerate() {
            if k as f64 * dt >= out.step_time {
                iae += 0.5 * ((sp - w[0]).abs() + (sp - w[1]).abs()) / span * dt;
            }
        }
        let peak_effort = tr.control.iter().fold(0.0_f64, |m, u| m.max(u.abs()));
        Metrics {
            gain,
            rate_gain,
            stable: true,
            failure: None,
            rise_time: rise,
            settling_time: settle,
            overshoot: os,
            iae,
            monotonic: Some(piezogrip_sim::experiments::is_monotone(&self.apparatus, s)),
            peak_effort: Some(peak_effort),
            gain_margin_db: None,
            phase_margin: None,
            peak_force: Some(s.peak_force),
        }
    }
}

/// Draws `samples` apparatus variants: the backlash, the gear's Coulomb and break-away
/// friction, and the object's three contact parameters each multiplied by its own
/// `1 + spread·u`, `u` uniform in [−1, 1], seeded.
pub fn sample_apparatus(
    app: &Apparatus,
    spread: f64,
    samples: usize,
    seed: u64,
) -> Result<Vec<Apparatus>> {
    if !(spread.is_finite() && (0.0..=0.9).contains(&spread)) {
        return Err(Error::Invalid {
            name: "spread",
            value: spread,
            expected: "in [0, 90] %",
        });
    }
    if !(1..=10_000).contains(&samples) {
        return Err(Error::Invalid {
            name: "samples",
            value: samples as f64,
            expected: "1 to 10,000 for the apparatus",
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut f = || 1.0 + spread * (2.0 * rng.random::<f64>() - 1.0);
    (0..samples)
        .map(|_| {
            let mut a = app.clone();
            a.gearbox.backlash *= f();
            let friction = f();
            a.gearbox.coulomb_torque *= friction;
            a.gearbox.static_torque *= friction;
            a.object.stiffness *= f();
            a.object.relaxing_stiffness *= f();
            a.object.damping *= f();
            a.validate()
                .map_err(|e| Error::Other(format!("apparatus sample: {e}")))?;
            Ok(a)
        })
        .collect()
}
