//! The grasp sequencer of §5.2.1: a supervisory state machine around a [`ForceController`].
//!
//! The thesis's tests start with the jaws already on the object; a real grasp starts wide open
//! and "would usually close unimpeded until it made contact with the object" (§4.2, Impact
//! Test, Fig. 29). §5.2.1 places the PD loop under a supervising computer that sets "force inputs
//! and control gains". This module is that supervisor's firmware half:
//!
//! ```text
//!        start(target)                 rate spike or force ≥ contact_force
//!  Open ──────────────▶ Approach ─────────────────────────────────────▶ Contact (one sample)
//!   ▲                     │ approach_timeout                                  │
//!   │                     ▼                                                   ▼
//!   │                  Stopped ◀──────── force_timeout ─────────────── ForceControl ◀─┐
//!   │                  (motor off)                                            │ |F − target| ≤ tolerance
//!   │                                                  (and mean within 1 %)  ▼ for settle_time
//!   │              |F − target| > hold_band or filtered F off by > 1.5 % ── Hold (motor off, gearbox holds)
//!   └──── release_time ──── Release ◀──── release() from any state but Faulted
//!
//!  any supervisor fault ──▶ Faulted (motor off) ── reset() ──▶ Stopped
//! ```
//!
//! * **Approach** closes open-loop at `approach_duty` (a voltage step is a velocity input for the
//!   motor, §3.1, so the duty sets the closing speed).
//! * **Contact** is detected in the same update as the first rate sample above
//!   `contact_force_rate` — the film answers to the impact's force *rate*, so contact is seen
//!   before the force itself has built — or, as a backstop (and for a numeric rate), when the
//!   force reaches `contact_force`. The contact time is recorded; from the next sample the force
//!   law runs, its setpoint preset to the force at contact and then set to the target (so a
//!   `setpoint_ramp` starts from the contact force).
//! * **ForceControl** runs the law with a bounded **integral action** added
//!   ([`GraspConfig::integral_gain`]): the self-locking gear and the motor's friction need a few
//!   tenths of a volt before the jaws move, which the proportional law alone gives only with a
//!   steady error of ~0.1 N — 20 % of a 0.5 N request. It is **at the target** when every
//!   sample of a `settle_time` window is within `tolerance` and the window's mean within
//!   `tolerance_fraction` (1 %) of the target: a relative criterion, so small forces are held
//!   as accurately as large ones, and a mean, so the gauge's noise does not decide.
//! * **Hold** turns the motor off: the self-locking gearbox holds the force (§2.1) and spends no
//!   energy; the law resumes on a knock (a sample past `hold_band`) or when the force, filtered
//!   with time constant `settle_time`, leaves `hold_fraction` (1.5 %) of the target — the object
//!   relaxing under the stopped jaws. The integral is kept through Hold (it holds the friction
//!   compensation), so a resumed regulation starts where the last one ended; once the object has
//!   relaxed the hold stays, motor off (no chatter).
//! * Host-visible events are in [`GraspStatus`]: the state, the contact time, the fault, the
//!   timeout, and the `stalled` / `reached_goal` flags of a ROS 2 gripper command result.
//!
//! The supervisor runs in every state, so the force limit, rails and watchdog hold throughout.
//!
//! **Lift, hold and put down (after Romano et al., IEEE T-RO 27(6), 2011).** Once the force is
//! on target, [`Grasp::lift`] enters [`GraspState::Lift`] — Romano's *LiftAndHold*: the law
//! regulates the target while the arm lifts and carries the object, and the slip reflex is
//! armed: a slip reported through [`Grasp::update_with_slip`] (from a
//! [`SlipDetector`](crate::slip::SlipDetector)) raises the target by the [`ReflexConfig`]
//! (`target × factor + step`, capped at the force limit) and the new target is then held.
//! [`Grasp::place`] enters [`GraspState::Place`] — Romano's *Replace*: the law still regulates,
//! the reflex is disarmed (the table taking the load is not a slip); `release()` opens. The
//! status reports `slipped`, `slip_count` and the `extra_force` the reflex added.

use num_traits::Float;
use piezogrip_units::{Newtons, Seconds, Volts};

use crate::conditioning::{ADDER_VOLTS_PER_NEWTON, RATE_SENSOR_SLOPE};
use crate::controller::{Controller, ControllerConfig, ForceController, Output, SensorReadings};
use crate::error::{Error, at_least, at_most, non_negative, positive};
use crate::slip::ReflexConfig;
use crate::supervisor::Fault;

/// The sequencer's state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum GraspState {
    /// Jaws open, motor off, waiting for [`Grasp::start`].
    #[default]
    Open,
    /// Closing open-loop at `approach_duty`, looking for contact.
    Approach,
    /// Contact detected this sample (lasts exactly one update).
    Contact,
    /// Regulating the force to the target with the configured law.
    ForceControl,
    /// Target reached; motor off, the gearbox holds the force.
    Hold,
    /// Opening at `release_duty` for `release_time`.
    Release,
    /// Motor off after a timeout or a reset, waiting for the host.
    Stopped,
    /// Lifted and carried (Romano's LiftAndHold): the law regulates the target, the slip reflex
    /// is armed.
    Lift,
    /// Being put down (Romano's Replace): the law regulates, the reflex is disarmed.
    Place,
    /// A fault is latched; motor off until [`Grasp::reset`].
    Faulted,
}

/// Why the sequencer stopped on its own.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Timeout {
    /// No contact within `approach_timeout`: no object between the jaws.
    NoObject,
    /// The force did not settle at the target within `force_timeout`.
    SetpointNotReached,
}

/// What a host reads (e.g. to fill a ROS 2 `GripperCommand` result: `effort` = `force`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraspStatus {
    /// The present state.
    pub state: GraspState,
    /// When the present state was entered, µs (`None` until the first update in it).
    pub since_us: Option<u64>,
    /// The force target of the last [`Grasp::start`], N.
    pub target: Newtons<f32>,
    /// The last conditioned force, N.
    pub force: Newtons<f32>,
    /// When contact was detected, µs (cleared by [`Grasp::start`] from `Open`/`Stopped`).
    pub contact_time_us: Option<u64>,
    /// The latched fault, if any.
    pub fault: Option<Fault>,
    /// The timeout that stopped the sequencer, if any.
    pub timeout: Option<Timeout>,
    /// The force could not reach the target in time (ROS 2 `stalled`).
    pub stalled: bool,
    /// The force settled at the target (ROS 2 `reached_goal`); stays set while holding.
    pub reached_goal: bool,
    /// Number of state changes since construction (wrapping), so a polling host sees missed ones.
    pub transitions: u32,
    /// A slip was reported while lifted since the last [`Grasp::start`].
    pub slipped: bool,
    /// Slips reported while lifted since the last [`Grasp::start`] (wrapping).
    pub slip_count: u32,
    /// How far the reflex has raised the force target above the one [`Grasp::start`] set, N.
    pub extra_force: Newtons<f32>,
}

/// The sequencer's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraspConfig {
    /// The force controller it drives.
    pub controller: ControllerConfig,
    /// Closing duty during Approach, in (0, 1]. Default 0.3: a third of full speed, so the impact
    /// is gentle enough for the rate loop to catch (Fig. 29b).
    pub approach_duty: f32,
    /// Approach gives up after this long without contact, s, > 0. Default 5 s.
    pub approach_timeout: Seconds<f32>,
    /// Contact when the rate signal exceeds the film's output at this force rate, N/s, > 0.
    /// Default 20 N/s (2.4·10⁻⁴ V on the R(s) scale: 20 × 0.022 × 5.556·10⁻⁴).
    pub contact_force_rate: f32,
    /// Backstop: contact when the force reaches this, N, in (0, force limit). Default 0.3 N.
    pub contact_force: Newtons<f32>,
    /// Rate spikes in the first part of Approach are ignored for this long, s, ≥ 0 (the motor's
    /// start-up jerk shakes the film). Default 10 ms.
    pub contact_blanking: Seconds<f32>,
    /// The force is "at the target" while every sample is within this, N, > 0, … Default 0.1 N
    /// (4.4 mV at the adder; 14 σ of the gauge's 7 mN noise, so a noisy sample never restarts
    /// the settle window).
    pub tolerance: Newtons<f32>,
    /// … and the mean force over the settle window is within this fraction of the target, in
    /// (0, 1). Default 0.01: half the 2 % force-accuracy contract (issue 13), and for a 0.5 N
    /// target (5 mN) still 5 σ of the 50-sample mean of the gauge's noise (7 mN / √50).
    pub tolerance_fraction: f32,
    /// … for this long, s, ≥ 0, before Hold. Default 50 ms. Also the time constant of the
    /// force filter that watches the hold band.
    pub settle_time: Seconds<f32>,
    /// Integral action of ForceControl, V per N·s, finite, ≥ 0 (0: the thesis's P + rate law
    /// alone). The self-locking gear and the motor's friction need a few tenths of a volt before
    /// the jaws move, which the proportional term gives only with an error of ~0.1 N
    /// (0.3 V / 6.6 V per N at K = 300): the integral supplies that voltage with the error
    /// driven to zero. It integrates only within `tolerance` of the target and while the output
    /// is not saturated in the same direction (no windup on the approach), is bounded by
    /// `integral_limit`, is frozen (kept, still applied in Lift and Place) in Hold, Lift and
    /// Place, and reset by every new goal. Default 100 V per N·s: the 0.3 V the friction
    /// needs within 0.1 s at a 30 mN error.
    pub integral_gain: f32,
    /// The integral integrates only while the force is within this of the target, N, > 0
    /// (not during the rise from contact, so it does not wind up there). Default 0.3 N.
    pub integral_zone: Newtons<f32>,
    /// Bound on the integral term, V, in [0, output limit]. Default 3 V: an order above the
    /// friction it compensates, a fifth of the ±15 V rails.
    pub integral_limit: Volts<f32>,
    /// ForceControl gives up (`stalled`) after this long without settling, s, > 0. Default 2 s.
    pub force_timeout: Seconds<f32>,
    /// Hold resumes regulation when a force sample leaves target ± this, N, ≥ `tolerance`
    /// (a knock). Default 0.3 N.
    pub hold_band: Newtons<f32>,
    /// … or when the filtered force (time constant `settle_time`) leaves target ± this fraction
    /// of it, in [`tolerance_fraction`](Self::tolerance_fraction), 1): the object's relaxation
    /// under a motor that is off. Default 0.015 (inside the 2 % contract).
    pub hold_fraction: f32,
    /// Opening duty during Release, in (0, 1]. Default 0.5.
    pub release_duty: f32,
    /// Release lasts this long, s, > 0 (no position sensor: the jaws open for a set time).
    /// Default 0.5 s.
    pub release_time: Seconds<f32>,
    /// The slip reflex of the Lift state.
    pub reflex: ReflexConfig,
}

impl Default for GraspConfig {
    fn default() -> Self {
        Self {
            controller: ControllerConfig::default(),
            approach_duty: 0.3,
            approach_timeout: Seconds(5.0),
            contact_force_rate: 20.0,
            contact_force: Newtons(0.3),
            contact_blanking: Seconds(0.01),
            tolerance: Newtons(0.1),
            tolerance_fraction: 0.01,
            settle_time: Seconds(0.05),
            integral_gain: 100.0,
            integral_zone: Newtons(0.3),
            integral_limit: Volts(3.0),
            force_timeout: Seconds(2.0),
            hold_band: Newtons(0.3),
            hold_fraction: 0.015,
            release_duty: 0.5,
            release_time: Seconds(0.5),
            reflex: ReflexConfig::default(),
        }
    }
}

impl GraspConfig {
    /// Checks every field (and the controller's).
    pub fn validate(&self) -> Result<(), Error> {
        self.controller.validate()?;
        let duty = positive("approach_duty", self.approach_duty)?;
        at_most("approach_duty", duty, 1.0)?;
        positive("approach_timeout", self.approach_timeout.0)?;
        positive("contact_force_rate", self.contact_force_rate)?;
        let cf = positive("contact_force", self.contact_force.0)?;
        let limit = self.controller.supervisor.force_limit.0;
        if cf >= limit {
            return Err(Error::AboveMaximum {
                name: "contact_force",
                value: cf,
                max: limit,
            });
        }
        non_negative("contact_blanking", self.contact_blanking.0)?;
        let tol = positive("tolerance", self.tolerance.0)?;
        non_negative("settle_time", self.settle_time.0)?;
        positive("force_timeout", self.force_timeout.0)?;
        let band = positive("hold_band", self.hold_band.0)?;
        at_least("hold_band", band, tol)?;
        let tf = positive("tolerance_fraction", self.tolerance_fraction)?;
        if tf >= 1.0 {
            return Err(Error::AboveMaximum {
                name: "tolerance_fraction",
                value: tf,
                max: 1.0,
            });
        }
        let hf = positive("hold_fraction", self.hold_fraction)?;
        at_least("hold_fraction", hf, tf)?;
        if hf >= 1.0 {
            return Err(Error::AboveMaximum {
                name: "hold_fraction",
                value: hf,
                max: 1.0,
            });
        }
        non_negative("integral_gain", self.integral_gain)?;
        positive("integral_zone", self.integral_zone.0)?;
        let il = non_negative("integral_limit", self.integral_limit.0)?;
        at_most("integral_limit", il, self.controller.output.limit.0)?;
        let duty = positive("release_duty", self.release_duty)?;
        at_most("release_duty", duty, 1.0)?;
        positive("release_time", self.release_time.0)?;
        self.reflex.validate()?;
        Ok(())
    }
}

/// Whole microseconds of a validated (finite, ≥ 0) duration; `as` saturates, never panics.
fn micros(s: Seconds<f32>) -> u64 {
    Float::round(s.0 * 1.0e6) as u64
}

/// The grasp sequencer. Owns its [`ForceController`].
#[derive(Clone, Copy, Debug)]
pub struct Grasp {
    controller: ForceController,
    approach_u: f32,
    release_u: f32,
    contact_rate: f32,
    contact_force: f32,
    tolerance: f32,
    tolerance_fraction: f32,
    hold_band: f32,
    hold_fraction: f32,
    /// Integral gain × sample period, V per N.
    integral_step: f32,
    integral_limit: f32,
    integral_zone: f32,
    /// The integral term, V.
    integral: f32,
    /// Sum of the force errors over the present settle window, N.
    settle_sum: f32,
    /// Samples in the present settle window.
    settle_count: u32,
    /// The force filter watching the hold band, N, and its per-sample weight.
    hold_force: f32,
    hold_alpha: f32,
    approach_timeout_us: u64,
    blanking_us: u64,
    settle_us: u64,
    force_timeout_us: u64,
    release_us: u64,
    settle_since: Option<u64>,
    reflex: ReflexConfig,
    /// The present force target, raised by the reflex, N.
    lift_target: f32,
    /// When the reflex last raised the target, µs.
    raised_at: Option<u64>,
    refractory_us: u64,
    status: GraspStatus,
}

impl Grasp {
    /// Validates `config` and builds the sequencer in [`GraspState::Open`].
    pub fn try_new(config: GraspConfig) -> Result<Self, Error> {
        config.validate()?;
        let controller = ForceController::try_new(config.controller)?;
        let full_scale = config.controller.output.full_scale.0;
        Ok(Self {
            controller,
            approach_u: config.approach_duty * full_scale,
            release_u: -config.release_duty * full_scale,
            // N/s × V/N × s = V on the rate signal's scale.
            contact_rate: config.contact_force_rate * ADDER_VOLTS_PER_NEWTON * RATE_SENSOR_SLOPE,
            contact_force: config.contact_force.0,
            tolerance: config.tolerance.0,
            tolerance_fraction: config.tolerance_fraction,
            hold_band: config.hold_band.0,
            hold_fraction: config.hold_fraction,
            integral_step: config.integral_gain * config.controller.sample_period.0,
            integral_limit: config.integral_limit.0,
            integral_zone: config.integral_zone.0,
            integral: 0.0,
            settle_sum: 0.0,
            settle_count: 0,
            hold_force: 0.0,
            hold_alpha: if config.settle_time.0 > 0.0 {
                1.0 - Float::exp(-config.controller.sample_period.0 / config.settle_time.0)
            } else {
                1.0
            },
            approach_timeout_us: micros(config.approach_timeout),
            blanking_us: micros(config.contact_blanking),
            settle_us: micros(config.settle_time),
            force_timeout_us: micros(config.force_timeout),
            release_us: micros(config.release_time),
            settle_since: None,
            reflex: config.reflex,
            lift_target: 0.0,
            raised_at: None,
            refractory_us: micros(config.reflex.refractory),
            status: GraspStatus {
                state: GraspState::Open,
                since_us: None,
                target: Newtons(0.0),
                force: Newtons(0.0),
                contact_time_us: None,
                fault: None,
                timeout: None,
                stalled: false,
                reached_goal: false,
                transitions: 0,
                slipped: false,
                slip_count: 0,
                extra_force: Newtons(0.0),
            },
        })
    }

    /// Starts a grasp at force `target`, N, in (0, force limit]. From Open, Stopped or Release it
    /// approaches; while already in contact (Contact, ForceControl, Hold) it changes the target
    /// and regulates to it. Refused while a fault is latched.
    pub fn start(&mut self, target: Newtons<f32>) -> Result<(), Error> {
        if let Some(f) = self.controller.fault() {
            return Err(Error::Faulted(f));
        }
        let t = positive("target", target.0)?;
        at_most(
            "target",
            t,
            self.controller.config().supervisor.force_limit.0,
        )?;
        self.status.target = Newtons(t);
        self.lift_target = t;
        self.raised_at = None;
        self.status.slipped = false;
        self.status.slip_count = 0;
        self.status.extra_force = Newtons(0.0);
        self.status.timeout = None;
        self.status.stalled = false;
        self.status.reached_goal = false;
        self.settle_since = None;
        self.integral = 0.0;
        match self.status.state {
            GraspState::Contact
            | GraspState::ForceControl
            | GraspState::Hold
            | GraspState::Lift
            | GraspState::Place => {
                self.controller.set_setpoint(Newtons(t));
                self.enter(GraspState::ForceControl, None);
            }
            _ => {
                self.status.contact_time_us = None;
                self.enter(GraspState::Approach, None);
            }
        }
        Ok(())
    }

    /// Opens the jaws for `release_time`, then Open. Refused while a fault is latched.
    pub fn release(&mut self) -> Result<(), Error> {
        if let Some(f) = self.controller.fault() {
            return Err(Error::Faulted(f));
        }
        self.status.timeout = None;
        self.status.stalled = false;
        self.status.reached_goal = false;
        self.integral = 0.0;
        self.enter(GraspState::Release, None);
        Ok(())
    }

    /// The explicit reset: clears the controller's latched faults; from Faulted, goes to Stopped
    /// (motor off — the jaws may still be on an object; the host decides to release or grasp).
    pub fn reset(&mut self) {
        self.controller.reset();
        self.status.fault = None;
        if self.status.state == GraspState::Faulted {
            self.enter(GraspState::Stopped, None);
        }
    }

    /// Lift (Romano's LiftAndHold): from ForceControl or Hold, regulate the target with the slip
    /// reflex armed. Returns whether the state changed (false in any other state).
    pub fn lift(&mut self) -> bool {
        if matches!(
            self.status.state,
            GraspState::ForceControl | GraspState::Hold
        ) {
            self.lift_target = self.status.target.0 + self.status.extra_force.0;
            self.enter(GraspState::Lift, None);
            true
        } else {
            false
        }
    }

    /// Put down (Romano's Replace): from Lift, keep regulating with the reflex disarmed. Returns
    /// whether the state changed.
    pub fn place(&mut self) -> bool {
        if self.status.state == GraspState::Lift {
            self.enter(GraspState::Place, None);
            true
        } else {
            false
        }
    }

    /// [`Grasp::update`] with the slip detector's verdict for this control sample: `slip` true
    /// when a slip onset was detected since the last update. In Lift it is counted and, with the
    /// reflex enabled, raises the target (capped at the force limit), which is then held.
    pub fn update_with_slip(&mut self, readings: SensorReadings, slip: bool) -> Output {
        if slip && self.status.state == GraspState::Lift {
            self.status.slipped = true;
            self.status.slip_count = self.status.slip_count.wrapping_add(1);
            let now = readings.now_us;
            let ready = self
                .raised_at
                .is_none_or(|t| now.saturating_sub(t) >= self.refractory_us);
            if self.reflex.enabled && ready {
                self.raised_at = Some(now);
                let limit = self.controller.config().supervisor.force_limit.0;
                self.lift_target = self.reflex.raise(self.lift_target, limit);
                self.controller.set_setpoint(Newtons(self.lift_target));
                self.status.extra_force = Newtons(self.lift_target - self.status.target.0);
            }
        }
        self.update(readings)
    }

    /// One sample: runs the state's motor command through the controller (supervised), then the
    /// transitions. Contact is recorded in the same update as the rate spike that shows it.
    pub fn update(&mut self, readings: SensorReadings) -> Output {
        let now = readings.now_us;
        let since = *self.status.since_us.get_or_insert(now);
        // The time in the state, the error and its magnitude are computed in the arms that use
        // them: Lift and Place, the states a carried object spends most samples in, use none
        // (issue 12's instruction budget).
        let elapsed = || now.saturating_sub(since);
        let out = match self.status.state {
            GraspState::Approach => self
                .controller
                .update_open_loop(readings, Volts(self.approach_u)),
            // The integral is always finite (bounded by `max`/`min` of a finite limit, fed finite
            // errors only), so the bias's NaN test of `update_with_bias` is not needed.
            GraspState::ForceControl | GraspState::Lift | GraspState::Place => self
                .controller
                .update_with_finite_bias(readings, self.integral),
            GraspState::Contact => self.controller.update(readings),
            GraspState::Release => self
                .controller
                .update_open_loop(readings, Volts(self.release_u)),
            GraspState::Open | GraspState::Hold | GraspState::Stopped | GraspState::Faulted => {
                self.controller.update_open_loop(readings, Volts(0.0))
            }
        };
        self.status.force = Newtons(out.force);
        if let Some(fault) = out.fault {
            self.status.fault = Some(fault);
            if self.status.state != GraspState::Faulted {
                self.enter(GraspState::Faulted, Some(now));
            }
            return out;
        }

        let signed = || self.status.target.0 - out.force;
        match self.status.state {
            GraspState::Approach => {
                let elapsed = elapsed();
                let spike = elapsed >= self.blanking_us && out.rate >= self.contact_rate;
                if spike || out.force >= self.contact_force {
                    self.status.contact_time_us = Some(now);
                    self.controller.preset_setpoint(Newtons(out.force));
                    self.controller.set_setpoint(self.status.target);
                    self.enter(GraspState::Contact, Some(now));
                } else if elapsed > self.approach_timeout_us {
                    self.status.timeout = Some(Timeout::NoObject);
                    self.enter(GraspState::Stopped, Some(now));
                }
            }
            GraspState::Contact => {
                self.settle_since = None;
                self.enter(GraspState::ForceControl, Some(now));
            }
            GraspState::ForceControl => {
                let signed = signed();
                let error = signed.abs();
                self.integrate(signed, out.control);
                if error <= self.tolerance && self.controller.setpoint_settled() {
                    if self.settle_since.is_none() {
                        self.settle_sum = 0.0;
                        self.settle_count = 0;
                    }
                    let settled_from = *self.settle_since.get_or_insert(now);
                    self.settle_sum += signed;
                    self.settle_count = self.settle_count.saturating_add(1);
                    if now.saturating_sub(settled_from) >= self.settle_us {
                        // |mean| ≤ fraction × target, without a division in the update path.
                        let n = self.settle_count as f32;
                        if self.settle_sum.abs()
                            <= self.tolerance_fraction * self.status.target.0 * n
                        {
                            self.status.reached_goal = true;
                            // The filter starts at the target: the window's mean is within 1 %.
                            self.hold_force = self.status.target.0;
                            self.enter(GraspState::Hold, Some(now));
                        } else {
                            // On average still off: a fresh window (the integral works on).
                            self.settle_since = None;
                        }
                    }
                } else {
                    self.settle_since = None;
                    if elapsed() > self.force_timeout_us {
                        self.status.stalled = true;
                        self.status.timeout = Some(Timeout::SetpointNotReached);
                        self.enter(GraspState::Stopped, Some(now));
                    }
                }
            }
            GraspState::Hold => {
                let error = signed().abs();
                self.hold_force += self.hold_alpha * (out.force - self.hold_force);
                let drift = (self.hold_force - self.status.target.0).abs();
                if error > self.hold_band || drift > self.hold_fraction * self.status.target.0 {
                    self.settle_since = None;
                    self.enter(GraspState::ForceControl, Some(now));
                }
            }
            GraspState::Release => {
                if elapsed() >= self.release_us {
                    self.enter(GraspState::Open, Some(now));
                }
            }
            // Lift and Place keep ForceControl's friction compensation but do not integrate:
            // the reflex's steps of the target are for the law and the reflex, not a windup.
            GraspState::Lift
            | GraspState::Place
            | GraspState::Open
            | GraspState::Stopped
            | GraspState::Faulted => {}
        }
        out
    }

    /// One step of the integral action (see [`GraspConfig::integral_gain`]): within
    /// `tolerance` of the target only, not further into a saturated output, bounded.
    fn integrate(&mut self, error: f32, control: f32) {
        if !error.is_finite() || error.abs() > self.integral_zone {
            return;
        }
        let limit = self.controller.config().output.limit.0;
        let pushing_on = (control >= limit && error > 0.0) || (control <= -limit && error < 0.0);
        if !pushing_on {
            // `max`/`min`, not `clamp`: `clamp` asserts its bounds, a panic branch on the update
            // path (the bound is validated ≥ 0 at configuration).
            self.integral = (self.integral + self.integral_step * error)
                .max(-self.integral_limit)
                .min(self.integral_limit);
        }
    }

    /// The integral term of ForceControl, V.
    pub fn integral(&self) -> f32 {
        self.integral
    }

    fn enter(&mut self, state: GraspState, now: Option<u64>) {
        self.status.state = state;
        self.status.since_us = now;
        self.status.transitions = self.status.transitions.wrapping_add(1);
    }

    /// The host-visible status.
    pub fn status(&self) -> GraspStatus {
        self.status
    }

    /// The reflex's configuration.
    pub fn reflex(&self) -> &ReflexConfig {
        &self.reflex
    }

    /// The present state.
    pub fn state(&self) -> GraspState {
        self.status.state
    }

    /// The force controller (read access: faults, setpoint, configuration).
    pub fn controller(&self) -> &ForceController {
        &self.controller
    }

    /// The force controller, e.g. to [`ForceController::set_gains`] or tare between grasps.
    /// Changing its setpoint directly bypasses the sequencer's target.
    pub fn controller_mut(&mut self) -> &mut ForceController {
        &mut self.controller
    }
}

impl Controller for Grasp {
    fn update(&mut self, readings: SensorReadings) -> Output {
        Grasp::update(self, readings)
    }
    fn trip(&mut self, fault: Fault) {
        self.controller.trip(fault);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::Direction;

    fn gauge(n: f32) -> Volts<f32> {
        Volts(2.5 + 0.044 * n)
    }

    /// One sample at `k` ms with force `n` N and film `p` V.
    fn at(k: u64, n: f32, p: f32) -> SensorReadings {
        SensorReadings::new(gauge(n), Some(Volts(p)), k * 1000)
    }

    fn grasp() -> Grasp {
        Grasp::try_new(GraspConfig::default()).unwrap()
    }

    #[test]
    fn contact_from_the_rate_spike_in_the_same_sample() {
        let mut g = grasp();
        assert_eq!(g.state(), GraspState::Open);
        g.start(Newtons(2.7)).unwrap();
        // Approaching: 0.3 duty (4.5 V of 15 V), closing, no force yet.
        for k in 0..50 {
            let out = g.update(at(k, 0.0, 0.0));
            assert_eq!(g.state(), GraspState::Approach, "k = {k}");
            assert!((out.duty.get() - 0.3).abs() < 1e-6);
            assert_eq!(out.direction, Direction::Close);
        }
        // k = 50: the film spikes to 2 mV while the gauge still reads 0.05 N (below the 0.3 N
        // backstop). After the high-pass: 0.999372·0.002 = 1.9987e-3 V > 4.889e-4 V threshold.
        g.update(at(50, 0.05, 0.002));
        let s = g.status();
        assert_eq!(s.state, GraspState::Contact);
        assert_eq!(s.contact_time_us, Some(50_000));
        // Next sample the law runs: u = 300·(0.0594 − 0.2·0.022 − 25·rate) > 0 for the small rate.
        let out = g.update(at(51, 0.2, 0.002));
        assert_eq!(g.state(), GraspState::ForceControl);
        assert!(out.duty.get() > 0.0);
    }

    #[test]
    fn rate_spike_during_blanking_is_ignored_but_force_is_not() {
        let mut g = grasp();
        g.start(Newtons(2.7)).unwrap();
        for k in 0..5 {
            g.update(at(k, 0.0, 0.0));
        }
        // 5 ms into the approach (< 10 ms blanking): a spike is ignored.
        g.update(at(5, 0.0, 0.002));
        assert_eq!(g.state(), GraspState::Approach);
        // The force backstop works at any time: 0.35 N ≥ 0.3 N.
        g.update(at(6, 0.35, 0.002));
        assert_eq!(g.state(), GraspState::Contact);
    }

    #[test]
    fn settle_hold_and_release() {
        let mut g = grasp();
        g.start(Newtons(2.7)).unwrap();
        g.update(at(0, 0.0, 0.0));
        // A 20 ms gap between updates is more than the watchdog's 3 periods of 1 ms.
        g.update(at(20, 0.4, 0.0));
        assert_eq!(g.state(), GraspState::Faulted);
        assert_eq!(g.status().fault, Some(Fault::Watchdog));
        assert_eq!(g.start(Newtons(2.7)), Err(Error::Faulted(Fault::Watchdog)));
        g.reset();
        assert_eq!(g.state(), GraspState::Stopped);

        g.start(Newtons(2.7)).unwrap();
        g.update(at(100, 0.4, 0.0));
        assert_eq!(g.state(), GraspState::Contact);
        g.update(at(101, 2.65, 0.0));
        assert_eq!(g.state(), GraspState::ForceControl);
        // Within 0.1 N of 2.7 N from k = 102; settle_time 50 ms: Hold at k = 152.
        for k in 102..152 {
            g.update(at(k, 2.68, 0.0));
            assert_eq!(g.state(), GraspState::ForceControl, "k = {k}");
        }
        g.update(at(152, 2.68, 0.0));
        assert_eq!(g.state(), GraspState::Hold);
        assert!(g.status().reached_goal);
        assert!(!g.status().stalled);
        // Holding: motor off although the law would still push (u = 300·0.02·0.022 = 0.132 V).
        assert_eq!(g.update(at(153, 2.68, 0.0)).duty.get(), 0.0);
        // Force creeps down 0.35 N (> 0.3 N band): regulation resumes.
        g.update(at(154, 2.35, 0.0));
        assert_eq!(g.state(), GraspState::ForceControl);

        g.release().unwrap();
        let out = g.update(at(155, 2.3, 0.0));
        assert_eq!(g.state(), GraspState::Release);
        assert_eq!(out.direction, Direction::Open);
        assert!((out.duty.get() - 0.5).abs() < 1e-6);
        // Release lasts 500 ms from its first sample (155 ms): Open at 655 ms. (The gauge is
        // kept still: a film reading 0 while the force falls fast would be an open circuit.)
        for k in 156..655 {
            g.update(at(k, 2.3, 0.0));
            assert_eq!(g.state(), GraspState::Release, "k = {k}");
        }
        g.update(at(655, 2.3, 0.0));
        assert_eq!(g.state(), GraspState::Open);
    }

    #[test]
    fn no_object_timeout() {
        let mut g = grasp();
        g.start(Newtons(2.7)).unwrap();
        // 5 s approach timeout from the first sample at 0: still approaching at 5000 ms,
        // stopped at 5001 ms.
        for k in 0..=5000 {
            g.update(at(k, 0.0, 0.0));
        }
        assert_eq!(g.state(), GraspState::Approach);
        let out = g.update(at(5001, 0.0, 0.0));
        let s = g.status();
        assert_eq!(s.state, GraspState::Stopped);
        assert_eq!(s.timeout, Some(Timeout::NoObject));
        assert!(!s.stalled && !s.reached_goal);
        assert!(
            (out.duty.get() - 0.3).abs() < 1e-6,
            "the timeout sample still carried the approach duty"
        );
        assert_eq!(g.update(at(5002, 0.0, 0.0)).duty.get(), 0.0);
    }

    #[test]
    fn setpoint_not_reached_reports_stalled() {
        let mut g = grasp();
        g.start(Newtons(2.7)).unwrap();
        g.update(at(0, 0.5, 0.0)); // contact (backstop) at once
        g.update(at(1, 0.5, 0.0)); // ForceControl from here, t0 = 1 ms
        assert_eq!(g.state(), GraspState::ForceControl);
        // Stuck at 1.5 N (soft object, motor saturated): 2 s force timeout → Stopped at 2002 ms.
        for k in 2..=2001 {
            g.update(at(k, 1.5, 0.0));
        }
        assert_eq!(g.state(), GraspState::ForceControl);
        g.update(at(2002, 1.5, 0.0));
        let s = g.status();
        assert_eq!(s.state, GraspState::Stopped);
        assert_eq!(s.timeout, Some(Timeout::SetpointNotReached));
        assert!(s.stalled);
        assert!(!s.reached_goal);
    }

    #[test]
    fn force_limit_faults_the_sequence() {
        let mut g = grasp();
        g.start(Newtons(2.7)).unwrap();
        g.update(at(0, 0.0, 0.0));
        let out = g.update(at(1, 26.0, 0.0));
        assert_eq!(out.duty.get(), 0.0);
        assert_eq!(g.state(), GraspState::Faulted);
        assert_eq!(g.status().fault, Some(Fault::ForceLimit));
    }

    #[test]
    fn new_target_while_holding() {
        let mut g = grasp();
        g.start(Newtons(2.7)).unwrap();
        g.update(at(0, 0.5, 0.0));
        g.update(at(1, 2.7, 0.0));
        for k in 2..60 {
            g.update(at(k, 2.7, 0.0));
        }
        assert_eq!(g.state(), GraspState::Hold);
        g.start(Newtons(4.0)).unwrap();
        assert_eq!(g.state(), GraspState::ForceControl);
        assert!(!g.status().reached_goal);
        assert_eq!(
            g.status().contact_time_us,
            Some(0),
            "still the same contact"
        );
        assert!((g.controller().setpoint_target().0 - 4.0).abs() < 1e-5);
        assert_eq!(
            g.start(Newtons(30.0)),
            Err(Error::AboveMaximum {
                name: "target",
                value: 30.0,
                max: 25.0
            })
        );
    }

    #[test]
    fn lift_reflex_raises_the_target_once_per_refractory_time_and_caps_it() {
        let mut g = grasp();
        g.start(Newtons(2.0)).unwrap();
        g.update(at(0, 0.5, 0.0));
        g.update(at(1, 2.0, 0.0));
        assert_eq!(g.state(), GraspState::ForceControl);
        // A slip outside Lift is neither counted nor acted on.
        g.update_with_slip(at(2, 2.0, 0.0), true);
        assert_eq!(g.status().slip_count, 0);
        assert!(g.lift());
        g.update(at(3, 2.0, 0.0));
        assert_eq!(g.state(), GraspState::Lift);
        // Slip: 2.0 × 1.8 + 0.5 = 4.1 N.
        g.update_with_slip(at(4, 2.0, 0.0), true);
        let s = g.status();
        assert!(s.slipped && s.slip_count == 1);
        assert!((g.controller().setpoint_target().0 - 4.1).abs() < 1e-5);
        assert!((s.extra_force.0 - 2.1).abs() < 1e-5);
        // Every millisecond (the watchdog), slips at 30, 64, 130, 200, … ms.
        let slips = [30u64, 64, 130, 200, 270, 340, 410];
        for k in 5..600 {
            g.update_with_slip(at(k, 2.0, 0.0), slips.contains(&k));
            if k == 30 {
                // Within the 60 ms refractory time: counted, not raised.
                assert_eq!(g.status().slip_count, 2);
                assert!((g.controller().setpoint_target().0 - 4.1).abs() < 1e-5);
            }
            if k == 64 {
                // After it: 4.1 × 1.8 + 0.5 = 7.88 N.
                assert!((g.controller().setpoint_target().0 - 7.88).abs() < 1e-4);
            }
        }
        // Capped at the 25 N limit.
        assert_eq!(g.controller().setpoint_target().0, 25.0);
        assert_eq!(g.status().fault, None);
        // Place: the reflex is disarmed.
        assert!(g.place());
        g.update_with_slip(at(600, 2.0, 0.0), true);
        assert_eq!(g.state(), GraspState::Place);
        assert_eq!(g.status().slip_count, 8);
    }

    /// Contact at 0 ms, ForceControl from 1 ms (as `new_target_while_holding`).
    fn regulating(target: f32, force: f32) -> Grasp {
        let mut g = grasp();
        g.start(Newtons(target)).unwrap();
        g.update(at(0, 0.5, 0.0));
        g.update(at(1, force, 0.0));
        assert_eq!(g.state(), GraspState::ForceControl);
        g
    }

    #[test]
    fn integral_action_builds_within_its_zone_is_bounded_and_reset_by_a_new_goal() {
        // 0.2 N short of 2.7 N (inside the 0.3 N zone, outside the 0.1 N tolerance): the
        // integral grows 100 V/(N·s) × 1 ms × 0.2 N = 0.02 V per sample.
        let mut g = regulating(2.7, 2.5);
        for k in 2..102 {
            g.update(at(k, 2.5, 0.0));
        }
        assert!((g.integral() - 2.0).abs() < 2e-3, "{}", g.integral());
        // It enters the next output: u = 300·0.022·0.2 + integral (film still, rate 0).
        let out = g.update(at(102, 2.5, 0.0));
        assert!(
            (out.control - (1.32 + 2.0)).abs() < 5e-3,
            "u = {}",
            out.control
        );
        // Bounded at the 3 V limit.
        for k in 103..400 {
            g.update(at(k, 2.5, 0.0));
        }
        assert_eq!(g.integral(), 3.0);
        assert_eq!(g.state(), GraspState::ForceControl);
        // A new goal starts it from zero.
        g.start(Newtons(2.0)).unwrap();
        assert_eq!(g.integral(), 0.0);
        // 0.5 N off (outside the zone, the rise from contact): nothing integrates.
        let mut g = regulating(2.7, 2.2);
        for k in 2..200 {
            g.update(at(k, 2.2, 0.0));
        }
        assert_eq!(g.integral(), 0.0);
    }

    #[test]
    fn hold_needs_the_window_mean_within_one_percent_of_the_target() {
        // 2.65 N: every sample within the 0.1 N tolerance, but 1.9 % off on average (> 1 %).
        let mut g = regulating(2.7, 2.65);
        for k in 2..300 {
            g.update(at(k, 2.65, 0.0));
            assert_eq!(g.state(), GraspState::ForceControl, "k = {k}");
        }
        // 2.69 N: 0.37 % off. The settle window restarts at most once: Hold within 2 × 50 ms.
        let mut held_at = None;
        for k in 300..402 {
            g.update(at(k, 2.69, 0.0));
            if g.state() == GraspState::Hold {
                held_at = Some(k);
                break;
            }
        }
        let k = held_at.expect("Hold within two settle windows");
        assert!((350..=401).contains(&k), "Hold at {k} ms");
        assert!(g.status().reached_goal);
    }

    #[test]
    fn hold_resumes_when_the_filtered_force_drifts_past_its_fraction_of_the_target() {
        let mut g = regulating(2.7, 2.7);
        for k in 2..60 {
            g.update(at(k, 2.7, 0.0));
        }
        assert_eq!(g.state(), GraspState::Hold);
        // 1 % low, inside the 1.5 % hold fraction: held for a second, motor off.
        for k in 60..1060 {
            let out = g.update(at(k, 2.673, 0.0));
            assert_eq!(g.state(), GraspState::Hold, "k = {k}");
            assert_eq!(out.duty.get(), 0.0);
        }
        // 2.2 % low (0.06 N, well inside the 0.3 N knock band): the 50 ms filter, settled at
        // 2.673 N, crosses 2.7 × 0.985 = 2.6595 N after 50 ms × ln(0.033/0.0195) = 26 ms.
        let mut resumed = None;
        for k in 1060..1200 {
            g.update(at(k, 2.64, 0.0));
            if g.state() == GraspState::ForceControl {
                resumed = Some(k - 1060);
                break;
            }
        }
        let n = resumed.expect("regulation resumes");
        assert!((24..=29).contains(&n), "after {n} ms");
    }

    #[test]
    fn config_errors() {
        let c = GraspConfig {
            approach_duty: 1.5,
            ..GraspConfig::default()
        };
        assert_eq!(
            c.validate(),
            Err(Error::AboveMaximum {
                name: "approach_duty",
                value: 1.5,
                max: 1.0
            })
        );
        let c = GraspConfig {
            hold_band: Newtons(0.05),
            ..GraspConfig::default()
        };
        assert!(matches!(
            c.validate(),
            Err(Error::BelowMinimum {
                name: "hold_band",
                ..
            })
        ));
        let c = GraspConfig {
            hold_fraction: 0.005,
            ..GraspConfig::default()
        };
        assert!(matches!(
            c.validate(),
            Err(Error::BelowMinimum {
                name: "hold_fraction",
                ..
            })
        ));
        let c = GraspConfig {
            integral_limit: Volts(20.0),
            ..GraspConfig::default()
        };
        assert!(matches!(
            c.validate(),
            Err(Error::AboveMaximum {
                name: "integral_limit",
                ..
            })
        ));
        let c = GraspConfig {
            integral_gain: f32::NAN,
            ..GraspConfig::default()
        };
        assert!(c.validate().is_err());
        let c = GraspConfig {
            controller: ControllerConfig {
                sample_period: Seconds(0.0),
                ..ControllerConfig::default()
            },
            ..GraspConfig::default()
        };
        assert_eq!(
            Grasp::try_new(c).err(),
            Some(Error::NonPositive("sample_period"))
        );
    }
}
