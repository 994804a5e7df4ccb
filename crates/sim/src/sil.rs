//! Software in the loop: the firmware's digital controller against the analog PD it replaces
//! (§5.1's advice), and its grasp sequencer (§5.2.1) on the simulated gripper.
//!
//! - [`digital_sweep`]: the 0.45 → 2.7 N force step with the firmware sampled at each rate,
//!   beside the continuous analog PD of Figure 1 at the same gains, and the lowest rate whose
//!   response is within 5 % of the analog one;
//! - [`grasp`]: the jaws start open, the sequencer approaches at a set duty, detects contact from
//!   the PVDF rate spike, regulates the force, holds with the motor off and releases; the run
//!   reports the state transitions and the contact-detection latency (firmware detection time
//!   minus the plant's first contact).

use crate::controller::{Control, LoopController, firmware_drive};
use crate::engine::{RunSpec, simulate};
use crate::error::{Error, Result};
use crate::scenarios::{ControllerChoice, Scenario, ScenarioOptions, run_scenario};
use crate::summary::Summary;
use crate::trace::Trace;
use piezogrip_firmware::units::{Newtons, Volts};
use piezogrip_firmware::{ControllerConfig, Grasp, GraspConfig, GraspState, Law, SensorReadings};
use piezogrip_plant::{Apparatus, Drive, Initial, Readings, Reference};
use piezogrip_thesis::LoopKind;
use rayon::prelude::*;
use serde::Serialize;

/// How close a digital response must be to the analog one: rise time and peak force each within
/// this fraction of the analog value.
pub const WITHIN: f64 = 0.05;

/// One sample rate of the sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RateRow {
    /// Sample rate (Hz).
    pub rate: f64,
    /// The force step's summary with the firmware at this rate.
    pub summary: Summary,
    /// Rise time relative to the analog PD's.
    pub rise_ratio: Option<f64>,
    /// Peak force relative to the analog PD's.
    pub peak_ratio: f64,
    /// Whether both are within [`WITHIN`].
    pub within: bool,
}

/// The sweep's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DigitalSweep {
    /// K (V/V).
    pub gain: f64,
    /// ℓ (V/V).
    pub rate_gain: f64,
    /// The continuous analog PD at the same gains.
    pub analog: Summary,
    /// One row per rate, ascending.
    pub rows: Vec<RateRow>,
    /// The lowest rate from which on every higher rate is within 5 % too.
    pub lowest_within: Option<f64>,
}

/// Runs the force step with the analog PD and with the firmware at each of `rates` (Hz).
pub fn digital_sweep(
    apparatus: &Apparatus,
    rates: &[f64],
    law: LoopKind,
    gain: f64,
    rate_gain: f64,
    seed: u64,
) -> Result<DigitalSweep> {
    if rates.is_empty() {
        return Err(Error::InvalidOption {
            parameter: "rates",
            value: 0.0,
            allowed: "at least one sample rate".into(),
        });
    }
    let dt = apparatus.simulation.dt;
    for &r in rates {
        let steps = 1.0 / (r * dt);
        if !(r.is_finite() && r > 0.0 && steps >= 1.0 && (steps - steps.round()).abs() < 1e-6) {
            return Err(Error::InvalidOption {
                parameter: "rate",
                value: r,
                allowed: format!(
                    "a rate whose period is a whole number of plant steps (dt = {dt} s), at most {:.0} Hz",
                    1.0 / dt
                ),
            });
        }
    }
    let options = |controller| ScenarioOptions {
        gain: Some(gain),
        rate_gain: Some(rate_gain),
        seed,
        controller,
        ..ScenarioOptions::default()
    };
    let analog = run_scenario(
        apparatus,
        Scenario::ForceStep,
        &options(ControllerChoice::Analog { law }),
    )?
    .summary;
    let mut sorted = rates.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted.dedup();
    let rows: Vec<RateRow> = sorted
        .par_iter()
        .map(|&rate| -> Result<RateRow> {
            let s = run_scenario(
                apparatus,
                Scenario::ForceStep,
                &options(ControllerChoice::Firmware {
                    law,
                    sample_period: 1.0 / rate,
                }),
            )?
            .summary;
            let rise_ratio = match (s.rise_time, analog.rise_time) {
                (Some(d), Some(a)) if a > 0.0 => Some(d / a),
                _ => None,
            };
            let peak_ratio = s.peak_force / analog.peak_force;
            let within = rise_ratio.is_some_and(|r| (r - 1.0).abs() <= WITHIN)
                && (peak_ratio - 1.0).abs() <= WITHIN;
            Ok(RateRow {
                rate,
                summary: s,
                rise_ratio,
                peak_ratio,
                within,
            })
        })
        .collect::<Result<_>>()?;
    let mut lowest_within = None;
    for r in rows.iter().rev() {
        if r.within {
            lowest_within = Some(r.rate);
        } else {
            break;
        }
    }
    Ok(DigitalSweep {
        gain,
        rate_gain,
        analog,
        rows,
        lowest_within,
    })
}

/// A state change of the sequencer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Transition {
    /// When (s).
    pub time: f64,
    /// The new state.
    pub state: String,
}

/// The grasp run.
#[derive(Debug, Clone, Serialize)]
pub struct GraspRun {
    /// The target force (N).
    pub target: f64,
    /// When the jaw first touched the object in the plant (s).
    pub contact_time: Option<f64>,
    /// When the firmware declared contact (s).
    pub detected_time: Option<f64>,
    /// `detected_time − contact_time` (s).
    pub latency: Option<f64>,
    /// The force when contact was declared (N): small, since the rate spike comes first.
    pub force_at_detection: Option<f64>,
    /// The sequencer's state changes.
    pub transitions: Vec<Transition>,
    /// The final state.
    pub final_state: String,
    /// ROS 2 gripper-action flags, as raised during the run: the force was reached…
    pub reached_goal: bool,
    /// … or the jaws stalled short of it.
    pub stalled: bool,
    /// A latched fault, if any.
    pub fault: Option<String>,
    /// The summary of the force (against the target).
    pub summary: Summary,
    /// The trace. Not serialized.
    #[serde(skip)]
    pub trace: Trace,
}

/// What the grasp run needs.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspOptions {
    /// Target force (N).
    pub target: f64,
    /// Initial opening at the jaw (m).
    pub gap: f64,
    /// Controller configuration (gains in the thesis's terms, sample period).
    pub controller: ControllerConfig,
    /// Approach duty, (0, 1].
    pub approach_duty: f32,
    /// The sequencer's other settings (tolerances, integral action, timeouts, reflex); its
    /// `controller` and `approach_duty` are replaced by the two fields above.
    pub sequencer: GraspConfig,
    /// Hold this long before releasing (s); `None` never releases.
    pub release_after: Option<f64>,
    /// Duration (s).
    pub t_end: f64,
    /// Noise seed.
    pub seed: u64,
}

impl Default for GraspOptions {
    fn default() -> Self {
        Self {
            target: 2.7,
            gap: 0.008,
            controller: ControllerConfig {
                law: Law::Fig1,
                ..ControllerConfig::thesis_test1()
            },
            approach_duty: GraspConfig::default().approach_duty,
            sequencer: GraspConfig::default(),
            release_after: Some(0.5),
            t_end: 3.0,
            seed: 0,
        }
    }
}

struct GraspBlock {
    grasp: Grasp,
    every: u64,
    k: u64,
    held: Control,
    transitions: Vec<Transition>,
    last: Option<GraspState>,
    detected: Option<f64>,
    force_at_detection: Option<f64>,
    release_after: Option<f64>,
    hold_since: Option<f64>,
    reached_goal: bool,
    stalled: bool,
    full_scale: f64,
}

impl LoopController for GraspBlock {
    fn name(&self) -> String {
        "firmware grasp sequencer".into()
    }

    fn control(&mut self, time: f64, _reference: f64, r: &Readings) -> Control {
        if self.k.is_multiple_of(self.every) {
            let now_us = (time * 1e6).round() as u64;
            let out = self.grasp.update(SensorReadings::new(
                Volts(r.gauge_volts as f32),
                Some(Volts(r.rate_signal as f32)),
                now_us,
            ));
            let state = self.grasp.state();
            let st = self.grasp.status();
            self.reached_goal |= st.reached_goal;
            self.stalled |= st.stalled;
            if self.last != Some(state) {
                self.transitions.push(Transition {
                    time,
                    state: format!("{state:?}"),
                });
                self.last = Some(state);
                if state == GraspState::Contact && self.detected.is_none() {
                    self.detected = Some(time);
                    self.force_at_detection = Some(f64::from(out.force));
                }
                if state == GraspState::Hold && self.hold_since.is_none() {
                    self.hold_since = Some(time);
                }
            }
            if let (Some(after), Some(since)) = (self.release_after, self.hold_since)
                && time - since >= after
                && matches!(state, GraspState::Hold | GraspState::ForceControl)
            {
                let _ = self.grasp.release();
                self.release_after = None;
            }
            self.held = Control {
                drive: firmware_drive(out.duty.get(), out.direction, self.full_scale),
                u: f64::from(out.control),
            };
        }
        self.k += 1;
        self.held
    }
}

/// Runs a whole grasp on the apparatus (see the module documentation).
pub fn grasp(apparatus: &Apparatus, opts: &GraspOptions) -> Result<GraspRun> {
    let dt = apparatus.simulation.dt;
    let t = f64::from(opts.controller.sample_period.0);
    let every = (t / dt).round();
    if !(every >= 1.0 && (t / dt - every).abs() < 1e-3) {
        return Err(Error::InvalidOption {
            parameter: "sample_period",
            value: t,
            allowed: format!("a whole multiple of simulation.dt = {dt} s"),
        });
    }
    if !(opts.target.is_finite() && opts.target > 0.0) {
        return Err(Error::InvalidOption {
            parameter: "target",
            value: opts.target,
            allowed: "> 0 N".into(),
        });
    }
    let config = GraspConfig {
        controller: opts.controller,
        approach_duty: opts.approach_duty,
        ..opts.sequencer
    };
    let mut g = Grasp::try_new(config)?;
    g.start(Newtons(opts.target as f32))?;
    let mut block = GraspBlock {
        grasp: g,
        every: every as u64,
        k: 0,
        held: Control {
            drive: Drive::Voltage(0.0),
            u: 0.0,
        },
        full_scale: apparatus.power.full_scale,
        transitions: Vec::new(),
        last: None,
        detected: None,
        force_at_detection: None,
        release_after: opts.release_after,
        hold_since: None,
        reached_goal: false,
        stalled: false,
    };
    let level = opts.target * apparatus.adder_volts_per_newton();
    let reference = Reference::Step {
        time: 0.0,
        initial: level,
        last: level,
    };
    let spec = RunSpec {
        initial: Initial::Open { gap: opts.gap },
        reference,
        t_end: opts.t_end,
        seed: opts.seed,
        step_time: 0.0,
        closed_loop: true,
    };
    let run = simulate(apparatus, &spec, &mut block)?;
    let status = block.grasp.status();
    let latency = match (block.detected, run.first_contact_time) {
        (Some(d), Some(c)) => Some(d - c),
        _ => None,
    };
    Ok(GraspRun {
        target: opts.target,
        contact_time: run.first_contact_time,
        detected_time: block.detected,
        latency,
        force_at_detection: block.force_at_detection,
        transitions: block.transitions,
        final_state: format!("{:?}", status.state),
        reached_goal: block.reached_goal,
        stalled: block.stalled,
        fault: status.fault.map(|f| format!("{f:?}")),
        summary: run.summary,
        trace: run.trace,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use piezogrip_firmware::units::Seconds;

    #[test]
    fn sweep_rejects_rates_off_the_plant_grid() {
        let app = Apparatus::rhino_xr1();
        // 3000 Hz is 16.67 steps of 20 µs.
        assert!(digital_sweep(&app, &[3000.0], LoopKind::Fig1, 300.0, 25.0, 0).is_err());
        assert!(digital_sweep(&app, &[], LoopKind::Fig1, 300.0, 25.0, 0).is_err());
        assert!(digital_sweep(&app, &[f64::NAN], LoopKind::Fig1, 300.0, 25.0, 0).is_err());
    }

    #[test]
    fn grasp_rejects_bad_options() {
        let app = Apparatus::rhino_xr1();
        let o = GraspOptions {
            target: -1.0,
            ..GraspOptions::default()
        };
        assert!(grasp(&app, &o).is_err());
        let mut o = GraspOptions::default();
        o.controller.sample_period = Seconds(3.3e-5);
        assert!(grasp(&app, &o).is_err());
    }
}
