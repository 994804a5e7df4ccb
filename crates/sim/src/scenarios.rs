//! The thesis's experiments as named scenarios (the CLI's `simulate --scenario NAME`).
//!
//! | name | thesis | what |
//! |---|---|---|
//! | `dc-response` | §3.1, Figs. 16–17 | staircases of drive voltage in free air; steady motor speed vs input; the dead zone |
//! | `open-loop-step` | §3.1, Fig. 18 | a drive-voltage step (default 7 V) with the jaws touching the object |
//! | `force-step` | §4.2, Figs. 27–28 | the 0.45 N → 2.7 N closed-loop step, starting in contact at 0.45 N |
//! | `impact` | §4.2, Fig. 29 | the wide-open gripper closes onto the object under the same loop |

use crate::controller::{AnalogPd, Firmware, LoopController, OpenLoop};
use crate::engine::{Run, RunSpec, simulate};
use crate::error::{Error, Result};
use crate::summary::{ForceRecord, StepMetrics, Summary};
use crate::trace::Trace;
use piezogrip_firmware::ControllerConfig;
use piezogrip_firmware::units::Seconds;
use piezogrip_plant::reference::THESIS_STEP;
use piezogrip_plant::{Apparatus, Initial, PowerStageKind, Reference};
use piezogrip_thesis::LoopKind;
use rayon::prelude::*;
use serde::Serialize;

/// A named scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scenario {
    /// Figs. 16–17.
    DcResponse,
    /// Fig. 18.
    OpenLoopStep,
    /// Figs. 27–28.
    ForceStep,
    /// Fig. 29.
    Impact,
}

impl Scenario {
    /// Every scenario, in CLI order.
    pub const ALL: [Scenario; 4] = [
        Scenario::DcResponse,
        Scenario::OpenLoopStep,
        Scenario::ForceStep,
        Scenario::Impact,
    ];

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            Scenario::DcResponse => "dc-response",
            Scenario::OpenLoopStep => "open-loop-step",
            Scenario::ForceStep => "force-step",
            Scenario::Impact => "impact",
        }
    }

    /// Parses a CLI name.
    pub fn parse(name: &str) -> Result<Self> {
        Scenario::ALL
            .into_iter()
            .find(|s| s.name() == name)
            .ok_or_else(|| Error::UnknownScenario(name.into()))
    }

    /// The default duration, s.
    pub fn default_t_end(self) -> f64 {
        match self {
            Scenario::DcResponse => 0.4,
            Scenario::OpenLoopStep => 2.0,
            Scenario::ForceStep => 2.0,
            Scenario::Impact => 3.0,
        }
    }
}

/// Which controller closes the loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ControllerChoice {
    /// The analog PD of Fig. 1 or Fig. 23.
    Analog {
        /// Which figure.
        #[serde(with = "piezogrip_thesis::loops::serde_law")]
        law: LoopKind,
    },
    /// The firmware's digital controller at `sample_period` (software in the loop).
    Firmware {
        /// Which figure's law.
        #[serde(with = "piezogrip_thesis::loops::serde_law")]
        law: LoopKind,
        /// Sample period, s (a whole number of plant steps).
        sample_period: f64,
    },
}

impl Default for ControllerChoice {
    fn default() -> Self {
        ControllerChoice::Analog {
            law: LoopKind::Fig1,
        }
    }
}

/// Options of a scenario run; `None` takes the scenario's default.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct ScenarioOptions {
    /// Feedforward gain K (V/V). Default [`DEFAULT_GAIN`].
    pub gain: Option<f64>,
    /// Rate gain ℓ (V/V). Default [`DEFAULT_RATE_GAIN`].
    pub rate_gain: Option<f64>,
    /// Power stage; default the apparatus's.
    pub power_stage: Option<PowerStageKind>,
    /// Duration, s (for `dc-response`: the dwell per level).
    pub t_end: Option<f64>,
    /// Noise seed.
    pub seed: u64,
    /// Open-loop step voltage, V (default 7 V, Fig. 18a).
    pub voltage: Option<f64>,
    /// Impact test: initial gap, m (default 8 mm).
    pub gap: Option<f64>,
    /// Force step: the reference r(t) at the adder, V, instead of the thesis's 10 → 60 mV step
    /// at 0.1 s (a ramp or a CSV profile); the jaw starts in contact at r(0)'s force.
    pub reference: Option<Reference>,
    /// Impact test: the force setpoint, N (default Test 1's 2.7 N, 60 mV at the adder; the
    /// thesis does not state Fig. 29's). In (0, the linkage's force limit].
    pub setpoint: Option<f64>,
    /// The controller.
    pub controller: ControllerChoice,
}

/// Default feedforward gain: K = 300, the thesis's Test 1 gain (§4.1); on the apparatus it
/// overshoots more than eq. (3) does, as Fig. 27a's "larger oscillations" (§4.2).
pub const DEFAULT_GAIN: f64 = piezogrip_thesis::TEST1.gain;
/// Default rate gain: ℓ = 25 (§4.1, Test 1).
pub const DEFAULT_RATE_GAIN: f64 = piezogrip_thesis::TEST1.rate_gain;
/// Default gap before the impact test, m.
pub const DEFAULT_GAP: f64 = 0.008;
/// When the force-step's reference switches, s.
pub const FORCE_STEP_TIME: f64 = 0.1;

/// One point of a DC response.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DcPoint {
    /// Drive voltage u, V.
    pub input: f64,
    /// Steady motor speed, rad/s.
    pub motor_speed: f64,
    /// Steady jaw speed, m/s.
    pub jaw_speed: f64,
}

/// The DC response of Figs. 16–17.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DcCurve {
    /// Points, ordered by input.
    pub points: Vec<DcPoint>,
    /// Width of the dead zone: the mean over both directions of the input at which steady motion
    /// starts (midway between the last level at rest and the first moving one), V.
    pub dead_zone: f64,
}

/// A scenario's result.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    /// Scenario name.
    pub scenario: &'static str,
    /// Power stage used.
    pub power_stage: &'static str,
    /// Controller used.
    pub controller: String,
    /// Time of the reference (or voltage) step, s.
    pub step_time: f64,
    /// First contact (impact), s.
    pub first_contact_time: Option<f64>,
    /// The summary.
    pub summary: Summary,
    /// The DC curve (`dc-response` only).
    pub dc_curve: Option<DcCurve>,
    /// The trace (for `dc-response`, the positive sweep). Not serialized: write it with
    /// [`Trace::write_csv`].
    #[serde(skip)]
    pub trace: Trace,
    /// The force at every integrator step (for `dc-response`, the positive sweep). Not
    /// serialized.
    #[serde(skip)]
    pub record: ForceRecord,
}

impl Outcome {
    /// The step metrics of the run under `opts` (rise limits and settling band), at the
    /// simulator's resolution: what the summary reports for the default options.
    pub fn step_metrics(&self, opts: &piezogrip_lti::StepInfoOptions) -> StepMetrics {
        self.record
            .step_metrics(self.step_time, self.summary.setpoint, opts)
    }
}

/// The staircase levels of the DC response, V (one direction).
pub fn dc_levels() -> Vec<f64> {
    let mut v: Vec<f64> = (1..=16).map(|k| 0.25 * k as f64).collect();
    v.extend((5..=15).map(f64::from));
    v
}

/// The controller a [`ControllerChoice`] builds, dispatched statically so that the analog law
/// inlines into the engine's loop.
enum Chosen {
    Analog(AnalogPd),
    Firmware(Box<Firmware>),
}

impl LoopController for Chosen {
    fn name(&self) -> String {
        match self {
            Chosen::Analog(c) => c.name(),
            Chosen::Firmware(c) => c.name(),
        }
    }
    #[inline(always)]
    fn control(
        &mut self,
        time: f64,
        reference: f64,
        readings: &piezogrip_plant::Readings,
    ) -> crate::controller::Control {
        match self {
            Chosen::Analog(c) => c.control(time, reference, readings),
            Chosen::Firmware(c) => c.control(time, reference, readings),
        }
    }
}

fn make_controller(
    apparatus: &Apparatus,
    choice: ControllerChoice,
    gain: f64,
    rate_gain: f64,
    initial_reference: f64,
) -> Result<Chosen> {
    Ok(match choice {
        ControllerChoice::Analog { law } => {
            Chosen::Analog(AnalogPd::try_new(law, gain, rate_gain, apparatus)?)
        }
        ControllerChoice::Firmware { law, sample_period } => {
            let cfg = ControllerConfig {
                sample_period: Seconds(sample_period as f32),
                law,
                gain: gain as f32,
                rate_gain: rate_gain as f32,
                allow_negative_rate_gain: rate_gain < 0.0,
                ..ControllerConfig::default()
            };
            Chosen::Firmware(Box::new(Firmware::try_new(
                cfg,
                apparatus,
                initial_reference,
            )?))
        }
    })
}

/// A closed-loop run that follows `reference` (V at the adder) from contact at r(0)'s force:
/// ramps and arbitrary profiles. The summary's step time is 0 and its setpoint r(`t_end`).
#[allow(clippy::too_many_arguments)]
pub fn force_profile(
    apparatus: &Apparatus,
    choice: ControllerChoice,
    gain: f64,
    rate_gain: f64,
    reference: Reference,
    t_end: f64,
    seed: u64,
) -> Result<Run> {
    reference.validate("reference")?;
    let v = apparatus.adder_volts_per_newton();
    let limit = apparatus.linkage.force_limit;
    let (lo, hi) = reference.bounds();
    for (value, parameter) in [
        (lo, "reference (smallest force)"),
        (hi, "reference (largest force)"),
    ] {
        // Rounded to 1 nN so that a force given in newtons reads back as written.
        let f = (value / v * 1e9).round() / 1e9;
        if !(0.0..=limit).contains(&f) {
            return Err(Error::InvalidOption {
                parameter,
                value: f,
                allowed: format!("[0, {limit}] N (the linkage's force limit)"),
            });
        }
    }
    let r0 = reference.initial();
    let mut c = make_controller(apparatus, choice, gain, rate_gain, r0)?;
    let spec = RunSpec {
        initial: Initial::InContact { force: r0 / v },
        reference,
        t_end,
        seed,
        step_time: 0.0,
        closed_loop: true,
    };
    simulate(apparatus, &spec, &mut c)
}

/// The closed-loop force step of Figs. 27–28 at gains (K, ℓ).
pub fn force_step(
    apparatus: &Apparatus,
    choice: ControllerChoice,
    gain: f64,
    rate_gain: f64,
    t_end: f64,
    seed: u64,
) -> Result<Run> {
    let reference = Reference::thesis_step(FORCE_STEP_TIME);
    let f0 = THESIS_STEP.0 / apparatus.adder_volts_per_newton();
    let mut c = make_controller(apparatus, choice, gain, rate_gain, THESIS_STEP.0)?;
    let spec = RunSpec {
        initial: Initial::InContact { force: f0 },
        reference,
        t_end,
        seed,
        step_time: FORCE_STEP_TIME,
        closed_loop: true,
    };
    simulate(apparatus, &spec, &mut c)
}

/// The impact test of Fig. 29: from `gap` open, reference at 2.7 N (60 mV) from t = 0.
pub fn impact(
    apparatus: &Apparatus,
    choice: ControllerChoice,
    gain: f64,
    rate_gain: f64,
    gap: f64,
    t_end: f64,
    seed: u64,
) -> Result<Run> {
    impact_to(
        apparatus,
        choice,
        gain,
        rate_gain,
        THESIS_STEP.1 / apparatus.adder_volts_per_newton(),
        gap,
        t_end,
        seed,
    )
}

/// The impact test toward `setpoint`, N, in (0, the linkage's force limit] (the thesis does not
/// state the setpoint of Fig. 29; [`impact`] uses Test 1's 60 mV, 2.7 N).
#[allow(clippy::too_many_arguments)]
pub fn impact_to(
    apparatus: &Apparatus,
    choice: ControllerChoice,
    gain: f64,
    rate_gain: f64,
    setpoint: f64,
    gap: f64,
    t_end: f64,
    seed: u64,
) -> Result<Run> {
    let limit = apparatus.linkage.force_limit;
    if !(setpoint.is_finite() && setpoint > 0.0 && setpoint <= limit) {
        return Err(Error::InvalidOption {
            parameter: "setpoint",
            value: setpoint,
            allowed: format!("(0, {limit}] N (the linkage's force limit)"),
        });
    }
    let r = setpoint * apparatus.adder_volts_per_newton();
    let reference = Reference::constant(r);
    let mut c = make_controller(apparatus, choice, gain, rate_gain, r)?;
    let spec = RunSpec {
        initial: Initial::Open { gap },
        reference,
        t_end,
        seed,
        step_time: 0.0,
        closed_loop: true,
    };
    simulate(apparatus, &spec, &mut c)
}

/// The open-loop voltage step of Fig. 18 from touching the object at zero force.
pub fn open_loop_step(apparatus: &Apparatus, voltage: f64, t_end: f64, seed: u64) -> Result<Run> {
    let mut c = OpenLoop {
        voltage: Reference::constant(voltage),
    };
    let spec = RunSpec {
        initial: Initial::InContact { force: 0.0 },
        reference: Reference::constant(0.0),
        t_end,
        seed,
        step_time: 0.0,
        closed_loop: false,
    };
    simulate(apparatus, &spec, &mut c)
}

/// The DC response in free air: staircases 0 → ±15 V, `dwell` per level.
pub fn dc_response(apparatus: &Apparatus, dwell: f64, seed: u64) -> Result<(DcCurve, Trace)> {
    dc_response_run(apparatus, dwell, seed).map(|(c, r)| (c, r.trace))
}

/// Shortest dwell per level, s: the last 40 % of each level, where the steady speed is read,
/// must span two recorded rows.
pub fn min_dwell(apparatus: &Apparatus) -> f64 {
    let dt = apparatus.simulation.dt;
    let every = (apparatus.simulation.record_interval / dt).round().max(1.0);
    2.0 * every * dt / 0.4
}

/// [`dc_response`] with the positive sweep's whole run.
fn dc_response_run(apparatus: &Apparatus, dwell: f64, seed: u64) -> Result<(DcCurve, Run)> {
    let min = min_dwell(apparatus);
    if !(dwell.is_finite() && dwell >= min) {
        return Err(Error::InvalidOption {
            parameter: "t_end (--t-end, the dwell per level)",
            value: dwell,
            allowed: format!("at least {min} s (5 rows of simulation.record_interval)"),
        });
    }
    let levels = dc_levels();
    let sweeps: Vec<Result<(Vec<DcPoint>, Run)>> = [1.0, -1.0]
        .par_iter()
        .map(|&sign| {
            let mut c = OpenLoop {
                voltage: Reference::Staircase {
                    dwell,
                    levels: levels.iter().map(|v| sign * v).collect(),
                },
            };
            let spec = RunSpec {
                initial: Initial::FreeAir,
                reference: Reference::constant(0.0),
                t_end: dwell * levels.len() as f64,
                seed,
                step_time: 0.0,
                closed_loop: false,
            };
            let run = simulate(apparatus, &spec, &mut c)?;
            let tr = &run.trace;
            let pts = levels
                .iter()
                .enumerate()
                .map(|(k, v)| {
                    let (t0, t1) = ((k as f64 + 0.6) * dwell, (k as f64 + 1.0) * dwell);
                    let (a, b) = (
                        tr.time.partition_point(|&t| t < t0),
                        tr.time.partition_point(|&t| t < t1),
                    );
                    let w = tr.motor_speed[a..b.max(a + 1)].iter().sum::<f64>()
                        / (b.max(a + 1) - a) as f64;
                    DcPoint {
                        input: sign * v,
                        motor_speed: w,
                        jaw_speed: w * apparatus.transmission(),
                    }
                })
                .collect();
            Ok((pts, run))
        })
        .collect();
    let mut points = Vec::new();
    let mut positive = None;
    let mut starts = Vec::new();
    for (k, s) in sweeps.into_iter().enumerate() {
        let (pts, tr) = s?;
        let top = pts.last().map_or(0.0, |p| p.motor_speed.abs());
        let first = pts.iter().position(|p| p.motor_speed.abs() > 0.01 * top);
        let start = match first {
            Some(0) => pts[0].input.abs() / 2.0,
            Some(i) => (pts[i - 1].input.abs() + pts[i].input.abs()) / 2.0,
            None => f64::INFINITY,
        };
        starts.push(start);
        if k == 0 {
            positive = Some(tr);
        }
        points.extend(pts);
    }
    points.push(DcPoint {
        input: 0.0,
        motor_speed: 0.0,
        jaw_speed: 0.0,
    });
    points.sort_by(|a, b| a.input.total_cmp(&b.input));
    let dead_zone = starts.iter().sum::<f64>() / starts.len() as f64;
    let run = positive.ok_or(Error::InvalidOption {
        parameter: "dc-response sweeps",
        value: 0.0,
        allowed: "two".into(),
    })?;
    Ok((DcCurve { points, dead_zone }, run))
}

/// Runs a named scenario.
pub fn run_scenario(
    apparatus: &Apparatus,
    scenario: Scenario,
    options: &ScenarioOptions,
) -> Result<Outcome> {
    let app = match options.power_stage {
        Some(k) => apparatus.with_power_stage(k),
        None => apparatus.clone(),
    };
    let t_end = options.t_end.unwrap_or(scenario.default_t_end());
    let gain = options.gain.unwrap_or(DEFAULT_GAIN);
    let rate_gain = options.rate_gain.unwrap_or(DEFAULT_RATE_GAIN);
    let power_stage = app.power.kind.name();
    let (run, curve) = match scenario {
        Scenario::DcResponse => {
            let (curve, run) = dc_response_run(&app, t_end, options.seed)?;
            (run, Some(curve))
        }
        Scenario::OpenLoopStep => (
            open_loop_step(&app, options.voltage.unwrap_or(7.0), t_end, options.seed)?,
            None,
        ),
        Scenario::ForceStep => (
            match &options.reference {
                Some(r) => force_profile(
                    &app,
                    options.controller,
                    gain,
                    rate_gain,
                    r.clone(),
                    t_end,
                    options.seed,
                )?,
                None => force_step(
                    &app,
                    options.controller,
                    gain,
                    rate_gain,
                    t_end,
                    options.seed,
                )?,
            },
            None,
        ),
        Scenario::Impact => (
            impact_to(
                &app,
                options.controller,
                gain,
                rate_gain,
                options
                    .setpoint
                    .unwrap_or(THESIS_STEP.1 / app.adder_volts_per_newton()),
                options.gap.unwrap_or(DEFAULT_GAP),
                t_end,
                options.seed,
            )?,
            None,
        ),
    };
    Ok(Outcome {
        scenario: scenario.name(),
        power_stage,
        controller: run.controller,
        step_time: run.step_time,
        first_contact_time: run.first_contact_time,
        summary: run.summary,
        dc_curve: curve,
        trace: run.trace,
        record: run.record,
    })
}
