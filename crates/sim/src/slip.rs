//! Slip scenarios: grasp, lift, hold and put down an object of a given mass and friction
//! (`lift`), or hold it against a rising tangential pull (`pull`), with the firmware's slip
//! detector and reflex on or off.
//!
//! Read this first. Each plant step composes three components: the apparatus
//! ([`Plant::step_ref`], the normal force and the film's normal channel), the friction contact
//! ([`SlipContact::step`], driven by that normal force and the arm's motion) and the film's shear
//! channel ([`ShearFilm::step`], driven by the instrumented pad's tangential force and the
//! bridge's conduction). The film's output the firmware reads is the sum of the two channels
//! (clamped to the op-amp rails). The firmware runs as on the target: the grasp sequencer
//! ([`Grasp`]) at the controller's sample period, the [`SlipDetector`] at its own (10 kHz by
//! default), blanked for `blank_time` after every bridge edge (the firmware knows when it
//! switches), armed from the first force-control sample on; a detection is passed to the next
//! sequencer update ([`Grasp::update_with_slip`]), which applies the reflex in Lift.
//!
//! Ground truth comes from the contact: incipient slip (some element sliding), gross slip (all
//! sliding), the slip distance, arrest, drop. The summary ([`SlipSummary`]) gives the detection
//! latency from the onset of gross (and of incipient) slip, the slip distance from gross onset
//! to arrest, false alarms (detections with no element sliding in the preceding
//! [`FALSE_ALARM_WINDOW`]), the least grip force that held the lifted object and whether it was
//! dropped. Passive extra detectors at other thresholds ([`SlipOptions::roc_thresholds`]) see
//! the same signal without acting, for the threshold's ROC.
//!
//! The firmware is behind [`SlipFirmware`]: [`InProcess`] calls the firmware's [`SlipGrasp`] (the
//! per-sample glue the device link shares) directly; the PIL crate puts the Cortex-M4F image
//! behind it. The runner collects the detector's samples of each control period and hands them
//! over with the next control sample, as the link's `Burst` carries them; run in-process this
//! gives the same results as running the detector interleaved, since between two control
//! samples the sequencer's state the detector reads does not change.
//!
//! Entry points: [`run_slip`] (one run), [`run_batch`] (many, in parallel, in order),
//! [`run_slip_with`] (one run on another firmware).

use crate::controller::firmware_drive;
use crate::error::{Error, Result};
use piezogrip_firmware::units::{Newtons, Volts};
use piezogrip_firmware::{
    ControllerConfig, Grasp, GraspConfig, GraspState, ReflexConfig, SlipDetector,
    SlipDetectorConfig, SlipGrasp, SlipSample,
};
use piezogrip_plant::{Apparatus, Arm, Initial, Plant, PullProfile, ShearFilm, SlipContact};
use rayon::prelude::*;
use serde::Serialize;

/// A detection is false when no element slid within this long before it, s.
pub const FALSE_ALARM_WINDOW: f64 = 0.05;
/// Slip is arrested when gross slip has stopped and the object has moved less than 1 mm/s for
/// this long, s.
pub const ARREST_TIME: f64 = 0.02;

/// Which slip scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SlipScenario {
    /// Grasp, lift (load transfer and an upward acceleration), hold, put down, release.
    Lift,
    /// Grasp, lift, then a rising tangential pull (`SlipOptions::pull`) while held.
    Pull,
}

/// What a slip run needs. Timeline (s from the start): approach and grasp; `lift_at` the
/// sequencer lifts and the weight transfers over `load_time` while the arm accelerates at
/// `lift_acceleration` for `accel_time`; hold until `place_at`; the weight returns to the table
/// over `load_time`; release at `place_at + load_time + 0.1`.
#[derive(Debug, Clone, PartialEq)]
pub struct SlipOptions {
    /// Which scenario.
    pub scenario: SlipScenario,
    /// Object mass, kg (overrides the apparatus's `slip.mass`).
    pub mass: f64,
    /// Static friction μ_s (overrides `slip.static_friction`).
    pub static_friction: f64,
    /// Kinetic friction μ_k (overrides `slip.kinetic_friction`).
    pub kinetic_friction: f64,
    /// Grip force target, N.
    pub grip: f64,
    /// Whether the slip detector runs (off: no detection, no reflex).
    pub detection: bool,
    /// The detector.
    pub detector: SlipDetectorConfig,
    /// The reflex.
    pub reflex: ReflexConfig,
    /// The force controller (gains, sample period).
    pub controller: ControllerConfig,
    /// Initial opening at the jaw, m.
    pub gap: f64,
    /// When the sequencer lifts, s.
    pub lift_at: f64,
    /// Weight transfer time (table → gripper and back), s.
    pub load_time: f64,
    /// Arm acceleration while lifting, m/s², and its duration, s (starts after the transfer).
    pub lift_acceleration: f64,
    /// Duration of the lift acceleration, s.
    pub accel_time: f64,
    /// When the object is put down, s.
    pub place_at: f64,
    /// Extra tangential pull (the pull scenario's profile; usable in lift too).
    pub pull: PullProfile,
    /// Force setpoint changes while lifted: (time s, target N).
    pub setpoint_steps: Vec<(f64, f64)>,
    /// Samples after a bridge edge that the detector treats as blanked, s.
    pub blank_time: f64,
    /// Extra passive detectors: the default detector at each of these thresholds (ROC).
    pub roc_thresholds: Vec<f32>,
    /// Duration, s.
    pub t_end: f64,
    /// Noise and texture seed.
    pub seed: u64,
}

impl Default for SlipOptions {
    fn default() -> Self {
        Self {
            scenario: SlipScenario::Lift,
            mass: 0.2,
            static_friction: 0.8,
            kinetic_friction: 0.6,
            grip: 1.0,
            detection: true,
            detector: SlipDetectorConfig::default(),
            reflex: ReflexConfig::default(),
            controller: ControllerConfig::thesis_test1(),
            gap: 0.002,
            lift_at: 0.4,
            load_time: 0.3,
            lift_acceleration: 1.0,
            accel_time: 0.2,
            place_at: 1.4,
            pull: PullProfile::None,
            setpoint_steps: Vec::new(),
            blank_time: 3e-4,
            roc_thresholds: Vec::new(),
            t_end: 2.1,
            seed: 0,
        }
    }
}

impl SlipOptions {
    /// The lift scenario for `mass` (kg) and `mu` (μ_s; μ_k = 0.75 μ_s), gripped at `grip` N.
    pub fn lift(mass: f64, mu: f64, grip: f64, detection: bool, seed: u64) -> Self {
        Self {
            mass,
            static_friction: mu,
            kinetic_friction: 0.75 * mu,
            grip,
            detection,
            seed,
            ..Self::default()
        }
    }

    /// The pull scenario: lifted with grip `grip`, then a pull rising at `rate` N/s from 0.8 s to
    /// `peak` N, held; no put-down.
    pub fn pull(
        mass: f64,
        mu: f64,
        grip: f64,
        rate: f64,
        peak: f64,
        detection: bool,
        seed: u64,
    ) -> Self {
        Self {
            scenario: SlipScenario::Pull,
            pull: PullProfile::Ramp {
                start: 0.8,
                rate,
                peak,
            },
            place_at: f64::INFINITY,
            t_end: 1.8,
            ..Self::lift(mass, mu, grip, detection, seed)
        }
    }
}

/// What one detector saw.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DetectorOutcome {
    /// Its CUSUM threshold.
    pub threshold: f32,
    /// First true detection (not a false alarm), s.
    pub detected_at: Option<f64>,
    /// Detections with no element sliding in the preceding [`FALSE_ALARM_WINDOW`].
    pub false_alarms: u32,
}

/// A slip run's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SlipSummary {
    /// Which scenario.
    pub scenario: SlipScenario,
    /// Mass (kg), μ_s, grip target (N).
    pub mass: f64,
    /// Static friction.
    pub static_friction: f64,
    /// The grip target of the run, N.
    pub grip: f64,
    /// Whether detection (and the reflex) ran.
    pub detection: bool,
    /// First sample with an element sliding, s.
    pub incipient_onset: Option<f64>,
    /// First sample with every element of both pads sliding, s.
    pub gross_onset: Option<f64>,
    /// The acting detector's outcome (its first true detection, false alarms).
    pub detector: Option<DetectorOutcome>,
    /// `detected_at − gross_onset`, s (negative: detected during incipient slip).
    pub latency_gross: Option<f64>,
    /// `detected_at − incipient_onset`, s.
    pub latency_incipient: Option<f64>,
    /// When the gross slip was arrested, s.
    pub arrested_at: Option<f64>,
    /// Object displacement from gross onset to arrest, m.
    pub slip_distance: Option<f64>,
    /// The object left the pads.
    pub dropped: bool,
    /// The least normal force that held the fully lifted object (no gross slip and slower than
    /// 1 mm/s for at least [`ARREST_TIME`] up to that sample), N.
    pub least_holding_force: Option<f64>,
    /// The tangential load at that moment, N.
    pub load_at_least_hold: Option<f64>,
    /// Slips the sequencer counted, and the extra force the reflex added, N.
    pub slip_count: u32,
    /// The extra force, N.
    pub extra_force: f64,
    /// The sequencer's final state.
    pub final_state: String,
    /// Passive detectors at the ROC thresholds.
    pub roc: Vec<DetectorOutcome>,
}

/// A recorded row (every 0.1 ms of the plant's record interval) when asked for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SlipRow {
    /// Time, s.
    pub time: f64,
    /// Grip force, N.
    pub force: f64,
    /// Tangential load, N.
    pub load: f64,
    /// Slip displacement, m.
    pub displacement: f64,
    /// Slip velocity, m/s.
    pub velocity: f64,
    /// The film's output the firmware reads, V.
    pub film: f64,
    /// Detector energy, V², and CUSUM.
    pub energy: f32,
    /// CUSUM statistic.
    pub cusum: f32,
}

/// The run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SlipRun {
    /// The summary.
    pub summary: SlipSummary,
    /// The recorded rows (empty unless asked for).
    #[serde(skip)]
    pub rows: Vec<SlipRow>,
}

struct Passive {
    det: SlipDetector,
    out: DetectorOutcome,
}

fn bad(parameter: &'static str, value: f64, allowed: &str) -> Error {
    Error::InvalidOption {
        parameter,
        value,
        allowed: allowed.into(),
    }
}

/// The firmware side of a slip run: the grasp sequencer with its slip detector, in-process
/// ([`InProcess`]) or on another processor (the PIL crate's image behind the device link). The
/// runner calls it at the controller's sample instants: the host's commands first, then
/// [`SlipFirmware::control`] with that sample's readings and the film's samples since the last
/// control sample (the detector's rate, blanked where they follow a bridge edge).
pub trait SlipFirmware {
    /// What can go wrong on the way to it (the run's own errors convert into it).
    type Error: From<Error>;
    /// Lift (`Grasp::lift`): whether the sequencer entered Lift.
    fn lift(&mut self) -> core::result::Result<bool, Self::Error>;
    /// Put down (`Grasp::place`).
    fn place(&mut self) -> core::result::Result<(), Self::Error>;
    /// Release (`Grasp::release`); a refusal by the firmware is not an error here.
    fn release(&mut self) -> core::result::Result<(), Self::Error>;
    /// A new force target, N (`Grasp::start`); a refusal by the firmware is not an error here.
    fn start(&mut self, target: f32) -> core::result::Result<(), Self::Error>;
    /// One control sample: the detector over `film` (V, with `blank`), then the sequencer on
    /// `readings` with the verdict (`SlipGrasp`). `samples[j]` receives what detector sample `j`
    /// computed, as far as the firmware reports it (at least `onset`).
    fn control(
        &mut self,
        readings: piezogrip_firmware::SensorReadings,
        film: &[f32],
        blank: &[bool],
        samples: &mut [SlipSample],
    ) -> core::result::Result<SlipControl, Self::Error>;
}

/// What one control sample of a [`SlipFirmware`] returned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipControl {
    /// PWM duty in [0, 1].
    pub duty: f32,
    /// Bridge direction.
    pub direction: piezogrip_firmware::Direction,
    /// The setpoint target the detector watches until the next control sample, N.
    pub setpoint: f32,
    /// The sequencer holds the object (ForceControl, Hold, Lift, Place): the detector armed.
    pub holding: bool,
    /// Slips the sequencer counted in this grasp.
    pub slip_count: u32,
    /// Extra force the reflex added, N.
    pub extra_force: f32,
    /// The sequencer's state after this sample.
    pub state: GraspState,
}

/// The firmware in-process: [`SlipGrasp`] called directly (the simulator's own slip runs).
#[derive(Debug, Clone, Copy)]
pub struct InProcess {
    /// The sequencer and its detector.
    pub fw: SlipGrasp,
}

impl InProcess {
    /// The sequencer of `config` started at `opts.grip`, the detector of `opts.detector`.
    pub fn new(config: GraspConfig, opts: &SlipOptions) -> Result<Self> {
        let fw = |e: piezogrip_firmware::Error| Error::Firmware(e);
        let mut grasp = Grasp::try_new(config).map_err(fw)?;
        grasp.start(Newtons(opts.grip as f32)).map_err(fw)?;
        let detector = SlipDetector::try_new(opts.detector).map_err(fw)?;
        Ok(Self {
            fw: SlipGrasp::new(grasp, detector, opts.detection),
        })
    }
}

impl SlipFirmware for InProcess {
    type Error = Error;
    fn lift(&mut self) -> Result<bool> {
        Ok(self.fw.grasp.lift())
    }
    fn place(&mut self) -> Result<()> {
        self.fw.grasp.place();
        Ok(())
    }
    fn release(&mut self) -> Result<()> {
        let _ = self.fw.grasp.release();
        Ok(())
    }
    fn start(&mut self, target: f32) -> Result<()> {
        let _ = self.fw.grasp.start(Newtons(target));
        Ok(())
    }
    fn control(
        &mut self,
        readings: piezogrip_firmware::SensorReadings,
        film: &[f32],
        blank: &[bool],
        samples: &mut [SlipSample],
    ) -> Result<SlipControl> {
        for ((&x, &b), out) in film.iter().zip(blank).zip(samples.iter_mut()) {
            *out = self.fw.detector.detect(x, b);
        }
        let out = self.fw.update(readings);
        let status = self.fw.grasp.status();
        Ok(SlipControl {
            duty: out.duty.get(),
            direction: out.direction,
            setpoint: self.fw.detector.setpoint(),
            holding: self.fw.detector.holding(),
            slip_count: status.slip_count,
            extra_force: status.extra_force.0,
            state: status.state,
        })
    }
}

/// The sequencer's configuration of a slip run: the options' controller and reflex, the rest
/// [`GraspConfig::default`].
pub fn grasp_config(opts: &SlipOptions) -> GraspConfig {
    GraspConfig {
        controller: opts.controller,
        reflex: opts.reflex,
        ..GraspConfig::default()
    }
}

/// Runs one slip scenario (module docs) with the firmware in-process. `record` keeps a row per
/// record interval.
pub fn run_slip(apparatus: &Apparatus, opts: &SlipOptions, record: bool) -> Result<SlipRun> {
    run_slip_with(apparatus, opts, record, |config| {
        InProcess::new(config, opts)
    })
    .map(|r| r.0)
}

/// Runs one slip scenario with the firmware `build` makes from the sequencer's configuration
/// (called once the options are checked). The detector's samples of a control period are run at
/// the next control sample (as a burst, the way the device link carries them), before the
/// sequencer's update; the film's samples after the last control sample are not run (no control
/// sample follows them). Returns the run and the firmware (to read its costs, say).
pub fn run_slip_with<F: SlipFirmware>(
    apparatus: &Apparatus,
    opts: &SlipOptions,
    record: bool,
    build: impl FnOnce(GraspConfig) -> core::result::Result<F, F::Error>,
) -> core::result::Result<(SlipRun, F), F::Error> {
    fn up<E: From<Error>>(e: impl Into<Error>) -> E {
        E::from(e.into())
    }
    let mut app = apparatus.clone();
    app.slip.mass = opts.mass;
    app.slip.static_friction = opts.static_friction;
    app.slip.kinetic_friction = opts.kinetic_friction;
    app.validate().map_err(up)?;
    for (name, v) in [
        ("lift_at", opts.lift_at),
        ("load_time", opts.load_time),
        ("accel_time", opts.accel_time),
        ("blank_time", opts.blank_time),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(up(bad(name, v, ">= 0 s")));
        }
    }
    if !(opts.t_end.is_finite() && opts.t_end > 0.0 && opts.t_end <= 3600.0) {
        return Err(up(bad("t_end", opts.t_end, "in (0, 3600] s")));
    }
    if !(opts.lift_acceleration.is_finite() && opts.lift_acceleration.abs() <= 100.0) {
        return Err(up(bad(
            "lift_acceleration",
            opts.lift_acceleration,
            "in [-100, 100] m/s²",
        )));
    }
    if opts.place_at.is_nan() {
        return Err(up(bad("place_at", opts.place_at, "a time, s, or infinity")));
    }
    let dt = app.simulation.dt;
    let periods = |t: f64, name: &'static str| -> Result<u64> {
        let k = (t / dt).round();
        if k >= 1.0 && (t / dt - k).abs() < 1e-3 {
            Ok(k as u64)
        } else {
            Err(bad(name, t, "a whole multiple of simulation.dt"))
        }
    };
    let ctl_every =
        periods(f64::from(opts.controller.sample_period.0), "sample_period").map_err(up)?;
    let det_every = periods(
        f64::from(opts.detector.sample_period.0),
        "slip.sample_period",
    )
    .map_err(up)?;
    let config = grasp_config(opts);
    let fw = |e: piezogrip_firmware::Error| Error::Firmware(e);
    let mut passive = Vec::with_capacity(opts.roc_thresholds.len());
    for &th in &opts.roc_thresholds {
        let det = SlipDetector::try_new(SlipDetectorConfig {
            threshold: th,
            ..opts.detector
        })
        .map_err(fw)
        .map_err(up)?;
        passive.push(Passive {
            det,
            out: DetectorOutcome {
                threshold: th,
                detected_at: None,
                false_alarms: 0,
            },
        });
    }
    let mut firmware = build(config)?;
    let mut plant = Plant::new(&app, Initial::Open { gap: opts.gap }, opts.seed).map_err(up)?;
    let mut contact = SlipContact::new(&app.slip, opts.pull.clone(), opts.seed).map_err(up)?;
    let mut shear =
        ShearFilm::new(&app.pvdf, &app.shear, &app.simulation, opts.seed).map_err(up)?;
    let rail = app.electronics.op_amp_rail;
    let full_scale = app.power.full_scale;
    let steps = (opts.t_end / dt).round() as u64;
    let record_every = (app.simulation.record_interval / dt).round().max(1.0) as u64;
    let mut rows = Vec::with_capacity(if record {
        (steps / record_every + 1) as usize
    } else {
        0
    });
    let blank_steps = (opts.blank_time / dt).round() as u64;
    let mut since_edge = u64::MAX;
    let mut last_bridge = 0.0;
    let mut drive = firmware_drive(0.0, piezogrip_firmware::Direction::Close, full_scale);
    let mut lifted_once = false;
    let mut placed = false;
    let mut released = false;
    let mut steps_iter = opts.setpoint_steps.iter().peekable();
    let mut acting = DetectorOutcome {
        threshold: opts.detector.threshold,
        detected_at: None,
        false_alarms: 0,
    };
    let (mut incipient_onset, mut gross_onset) = (None, None);
    let mut gross_z = 0.0;
    let mut arrested_at: Option<f64> = None;
    let mut slip_distance = None;
    let mut quiet_since: Option<f64> = None;
    let mut last_sliding = f64::NEG_INFINITY;
    let mut least: Option<(f64, f64)> = None;
    let mut held_since: Option<f64> = None;
    let mut armed = false;
    let mut sample = SlipSample::default();
    let mut film_last = plant.last_readings().rate_signal;
    let (mut lift_time, mut place_time) = (None, None);
    // The burst of detector samples since the last control sample: the film (V), blanked or
    // not, the sample's time (s) and whether an element slid within the false-alarm window.
    let per_burst = (ctl_every / det_every + 1) as usize;
    let mut burst_film: Vec<f32> = Vec::with_capacity(per_burst);
    let mut burst_blank: Vec<bool> = Vec::with_capacity(per_burst);
    let mut burst_time: Vec<f64> = Vec::with_capacity(per_burst);
    let mut burst_truly: Vec<bool> = Vec::with_capacity(per_burst);
    let mut burst_out: Vec<SlipSample> = Vec::with_capacity(per_burst);
    // Rows recorded during the burst: (row, detector samples of the burst before it).
    let mut row_patch: Vec<(usize, usize)> = Vec::new();
    // What the detector watches until the next control sample (the firmware's view).
    let (mut watch_setpoint, mut watch_holding) = (0.0f32, false);
    let mut last = SlipControl {
        duty: 0.0,
        direction: piezogrip_firmware::Direction::Close,
        setpoint: 0.0,
        holding: false,
        slip_count: 0,
        extra_force: 0.0,
        state: GraspState::Approach,
    };
    // Phases of the three clocks (a step is due at phase 0): counters, not a division per step.
    let (mut ctl_phase, mut det_phase, mut record_phase) = (0u64, 0u64, 0u64);
    let tick = |phase: &mut u64, every: u64| {
        let due = *phase == 0;
        *phase += 1;
        if *phase == every {
            *phase = 0;
        }
        due
    };
    for k in 0..steps {
        let t = k as f64 * dt;
        if tick(&mut ctl_phase, ctl_every) {
            // Host commands at the controller's rate.
            if !lifted_once && t >= opts.lift_at && firmware.lift()? {
                lifted_once = true;
                lift_time = Some(t);
            }
            if lifted_once && !placed && t >= opts.place_at {
                firmware.place()?;
                placed = true;
                place_time = Some(t);
            }
            if placed && !released && t >= opts.place_at + opts.load_time + 0.1 {
                firmware.release()?;
                released = true;
            }
            while let Some(&&(ts, target)) = steps_iter.peek() {
                if t < ts {
                    break;
                }
                firmware.start(target as f32)?;
                if lifted_once && !placed {
                    firmware.lift()?;
                }
                steps_iter.next();
            }
            let r = plant.last_readings();
            burst_out.clear();
            burst_out.resize(burst_film.len(), SlipSample::default());
            let c = firmware.control(
                piezogrip_firmware::SensorReadings::new(
                    Volts(r.gauge_volts as f32),
                    Some(Volts(film_last as f32)),
                    (t * 1e6).round() as u64,
                ),
                &burst_film,
                &burst_blank,
                &mut burst_out,
            )?;
            // The burst's outcome, at the times its samples were taken.
            for (j, out) in burst_out.iter().enumerate() {
                let (time, truly) = (burst_time[j], burst_truly[j]);
                if out.onset {
                    if truly {
                        acting.detected_at.get_or_insert(time);
                    } else {
                        acting.false_alarms += 1;
                    }
                }
                for p in &mut passive {
                    let x = burst_film[j];
                    if p.det
                        .update(x, burst_blank[j], watch_setpoint, watch_holding)
                        .onset
                    {
                        if truly {
                            p.out.detected_at.get_or_insert(time);
                        } else {
                            p.out.false_alarms += 1;
                        }
                    }
                }
            }
            for &(row, m) in &row_patch {
                if m > 0 {
                    let s: &mut SlipRow = &mut rows[row];
                    s.energy = burst_out[m - 1].energy;
                    s.cusum = burst_out[m - 1].cusum;
                }
            }
            if let Some(s) = burst_out.last() {
                sample = *s;
            }
            row_patch.clear();
            burst_film.clear();
            burst_blank.clear();
            burst_time.clear();
            burst_truly.clear();
            watch_setpoint = c.setpoint;
            watch_holding = c.holding;
            drive = firmware_drive(c.duty, c.direction, full_scale);
            armed = c.holding;
            last = c;
        }
        plant.step_ref(drive);
        if !plant.is_sane() {
            return Err(up(Error::Diverged {
                time: plant.last_readings().time,
                state: plant.state_summary(),
            }));
        }
        let r = plant.last_readings();
        let time = r.time;
        // The arm: weight transfer after lift, acceleration, put down.
        let arm = arm_at(opts, lift_time, place_time, time);
        let s = *contact.step(r.force, dt, time, arm);
        let bridge = f64::from(r.direction) * r.duty;
        if (bridge - last_bridge).abs() > 1e-3 {
            since_edge = 0;
        } else {
            since_edge = since_edge.saturating_add(1);
        }
        last_bridge = bridge;
        let film = (r.rate_signal + shear.step(s.pad_force[0], bridge)).clamp(-rail, rail);
        film_last = film;
        // Ground truth, while the object is held (not while it is let go).
        if s.incipient && armed {
            last_sliding = time;
            incipient_onset.get_or_insert(time);
        }
        if s.gross && armed && gross_onset.is_none() {
            gross_onset = Some(time);
            gross_z = s.displacement;
        }
        if gross_onset.is_some() && arrested_at.is_none() && !s.dropped {
            if !s.gross && s.velocity.abs() < 1e-3 {
                let since = *quiet_since.get_or_insert(time);
                if time - since >= ARREST_TIME {
                    arrested_at = Some(since);
                    slip_distance = Some((s.displacement - gross_z).abs());
                }
            } else {
                quiet_since = None;
            }
        }
        let held = arm.lifted >= 1.0 && !s.gross && !s.dropped && s.velocity.abs() < 1e-3;
        if held {
            let since = *held_since.get_or_insert(time);
            if time - since >= ARREST_TIME && least.is_none_or(|(f, _)| r.force < f) {
                least = Some((r.force, s.load));
            }
        } else {
            held_since = None;
        }
        // The detector's sample, run with the burst at the next control sample.
        if tick(&mut det_phase, det_every) {
            burst_film.push(film as f32);
            burst_blank.push(since_edge < blank_steps);
            burst_time.push(time);
            burst_truly.push(time - last_sliding <= FALSE_ALARM_WINDOW);
        }
        // (The record clock only matters when recording.)
        if record && tick(&mut record_phase, record_every) {
            row_patch.push((rows.len(), burst_film.len()));
            rows.push(SlipRow {
                time,
                force: r.force,
                load: s.load,
                displacement: s.displacement,
                velocity: s.velocity,
                film,
                energy: sample.energy,
                cusum: sample.cusum,
            });
        }
    }
    let s = *contact.readings();
    let detected = acting.detected_at;
    let summary = SlipSummary {
        scenario: opts.scenario,
        mass: opts.mass,
        static_friction: opts.static_friction,
        grip: opts.grip,
        detection: opts.detection,
        incipient_onset,
        gross_onset,
        detector: opts.detection.then_some(acting),
        latency_gross: detected.zip(gross_onset).map(|(d, g)| d - g),
        latency_incipient: detected.zip(incipient_onset).map(|(d, i)| d - i),
        arrested_at,
        slip_distance,
        dropped: s.dropped,
        least_holding_force: least.map(|l| l.0),
        load_at_least_hold: least.map(|l| l.1),
        slip_count: last.slip_count,
        extra_force: f64::from(last.extra_force),
        final_state: format!("{:?}", last.state),
        roc: passive.into_iter().map(|p| p.out).collect(),
    };
    Ok((SlipRun { summary, rows }, firmware))
}

/// The arm's motion at `time`: the weight transfers to the gripper over `load_time` after the
/// lift (raised cosine), the arm accelerates upward (a half-sine pulse of `lift_acceleration`
/// over `accel_time`) once it is transferred, and the weight returns to the table over
/// `load_time` after the put-down.
pub fn arm_at(opts: &SlipOptions, lift: Option<f64>, place: Option<f64>, time: f64) -> Arm {
    let Some(t0) = lift else {
        return Arm::default();
    };
    let ramp = |tau: f64| {
        if opts.load_time <= 0.0 || tau >= opts.load_time {
            1.0
        } else if tau <= 0.0 {
            0.0
        } else {
            0.5 * (1.0 - (core::f64::consts::PI * tau / opts.load_time).cos())
        }
    };
    let tau = time - t0;
    let mut lifted = ramp(tau);
    let mut acceleration = 0.0;
    let ta = tau - opts.load_time;
    if ta > 0.0 && ta < opts.accel_time {
        acceleration =
            opts.lift_acceleration * (core::f64::consts::PI * ta / opts.accel_time).sin();
    }
    if let Some(tp) = place {
        lifted *= 1.0 - ramp(time - tp);
        acceleration = 0.0;
    }
    Arm {
        lifted,
        acceleration,
    }
}

/// Runs many slip scenarios in parallel; results in the order of `runs`.
pub fn run_batch(apparatus: &Apparatus, runs: &[SlipOptions]) -> Vec<Result<SlipSummary>> {
    runs.par_iter()
        .map(|o| run_slip(apparatus, o, false).map(|r| r.summary))
        .collect()
}

/// One row of the threshold's receiver-operating trade-off.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RocRow {
    /// CUSUM threshold.
    pub threshold: f32,
    /// Share of the slip runs (reflex off) detected no later than 40 ms after gross onset.
    pub detection_rate: f64,
    /// Median latency from gross onset over the detected runs, s.
    pub median_latency: Option<f64>,
    /// False alarms in the no-slip runs.
    pub false_alarms: u32,
    /// … per simulated minute.
    pub false_alarms_per_minute: f64,
}

/// The evidence of issue 15 (see [`slip_evidence`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SlipEvidence {
    /// The slip runs with the reflex on.
    pub with_reflex: Vec<SlipSummary>,
    /// The same runs with detection and reflex off (passive detectors at the ROC thresholds).
    pub without_reflex: Vec<SlipSummary>,
    /// The no-slip runs (ample grip, setpoint steps, contact impacts, PWM).
    pub no_slip: Vec<SlipSummary>,
    /// Simulated time of the no-slip runs, s.
    pub no_slip_time: f64,
    /// The ROC table.
    pub roc: Vec<RocRow>,
}

/// The thresholds of the ROC table.
pub const ROC_THRESHOLDS: [f32; 10] = [0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 40.0, 160.0, 640.0, 2560.0];

fn frac(x: f64) -> f64 {
    x - x.floor()
}

/// The seeded slip set: run `i` of `n` has mass in 50–500 g and μ_s in 0.3–1.0 on a
/// low-discrepancy grid; even runs lift (grip 70 % of the static need `m g / 2 μ_s`, at least
/// 0.5 N — a lift that cannot slip at that floor becomes a pull), odd runs pull (grip 150 % of
/// the need, the pull rising in 0.5 s to 1.5 × what the grip holds beyond the weight).
pub fn slip_set(n: usize, seed: u64) -> Vec<SlipOptions> {
    (0..n)
        .map(|i| {
            let x = i as f64 + 1.0;
            let mass = 0.05 + 0.45 * frac(x * 0.618_033_988_75);
            let mu = 0.3 + 0.7 * frac(x * 0.414_213_562_37 + 0.1);
            let need = mass * 9.81 / (2.0 * mu);
            let lift_grip = 0.7 * need;
            let s = seed.wrapping_add(i as u64);
            if i % 2 == 0 && lift_grip >= 0.5 {
                SlipOptions::lift(mass, mu, lift_grip, true, s)
            } else {
                let grip = (1.5 * need).max(0.5);
                let spare = 2.0 * mu * grip - mass * 9.81;
                let peak = 1.5 * spare;
                SlipOptions::pull(mass, mu, grip, peak / 0.5, peak, true, s)
            }
        })
        .collect()
}

/// The no-slip set: `n` runs of 10 s, each a grasp (one contact impact) at five times the
/// need (at least 1 N, at most 12 N — heavy, slippery pairs are lightened to fit; the rim of the pads starts sliding at 45 % of the holding capacity), lifted at 0.4 s, with a setpoint step every second between 5 and 6.7
/// times the need while lifted (a step of a third up and back), put down at 8.5 s and released.
pub fn no_slip_set(n: usize, seed: u64) -> Vec<SlipOptions> {
    (0..n)
        .map(|i| {
            let x = i as f64 + 1.0;
            let mass = 0.05 + 0.45 * frac(x * 0.618_033_988_75);
            let mu = 0.3 + 0.7 * frac(x * 0.414_213_562_37 + 0.1);
            // At most 12 N of grip (16 N after a step up): heavy, slippery pairs are lightened.
            let mass = mass.min(12.0 * 2.0 * mu / (5.0 * 9.81));
            let base = (5.0 * mass * 9.81 / (2.0 * mu)).max(1.0);
            let steps = (1..8)
                .map(|k| {
                    (
                        0.5 + k as f64,
                        if k % 2 == 1 { base * 4.0 / 3.0 } else { base },
                    )
                })
                .collect();
            SlipOptions {
                place_at: 8.5,
                t_end: 10.0,
                setpoint_steps: steps,
                ..SlipOptions::lift(mass, mu, base, true, seed.wrapping_add(1000 + i as u64))
            }
        })
        .collect()
}

/// Runs the evidence: `n_slip` slip runs with the reflex on and off, `n_quiet` no-slip runs of
/// 10 s, and the ROC over [`ROC_THRESHOLDS`] (passive detectors).
pub fn slip_evidence(
    apparatus: &Apparatus,
    n_slip: usize,
    n_quiet: usize,
    seed: u64,
) -> Result<SlipEvidence> {
    let with: Vec<SlipOptions> = slip_set(n_slip, seed);
    let without: Vec<SlipOptions> = with
        .iter()
        .map(|o| SlipOptions {
            detection: false,
            roc_thresholds: ROC_THRESHOLDS.to_vec(),
            ..o.clone()
        })
        .collect();
    let quiet: Vec<SlipOptions> = no_slip_set(n_quiet, seed)
        .into_iter()
        .map(|o| SlipOptions {
            roc_thresholds: ROC_THRESHOLDS.to_vec(),
            ..o
        })
        .collect();
    let with_reflex = run_batch(apparatus, &with)
        .into_iter()
        .collect::<Result<Vec<_>>>()?;
    let without_reflex = run_batch(apparatus, &without)
        .into_iter()
        .collect::<Result<Vec<_>>>()?;
    let no_slip = run_batch(apparatus, &quiet)
        .into_iter()
        .collect::<Result<Vec<_>>>()?;
    let no_slip_time: f64 = quiet.iter().map(|o| o.t_end).sum();
    let roc = ROC_THRESHOLDS
        .iter()
        .enumerate()
        .map(|(j, &threshold)| {
            let mut lat: Vec<f64> = without_reflex
                .iter()
                .filter_map(|s| {
                    let g = s.gross_onset?;
                    let d = s.roc[j].detected_at?;
                    (d - g <= 0.04).then_some(d - g)
                })
                .collect();
            let slipped = without_reflex
                .iter()
                .filter(|s| s.gross_onset.is_some())
                .count();
            lat.sort_by(f64::total_cmp);
            let fa: u32 = no_slip.iter().map(|s| s.roc[j].false_alarms).sum();
            RocRow {
                threshold,
                detection_rate: lat.len() as f64 / slipped.max(1) as f64,
                median_latency: median(&lat),
                false_alarms: fa,
                false_alarms_per_minute: f64::from(fa) / (no_slip_time / 60.0),
            }
        })
        .collect();
    Ok(SlipEvidence {
        with_reflex,
        without_reflex,
        no_slip,
        no_slip_time,
        roc,
    })
}

/// The median of sorted values (mean of the middle two for an even count).
pub fn median(sorted: &[f64]) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        None
    } else if n % 2 == 1 {
        Some(sorted[n / 2])
    } else {
        Some(0.5 * (sorted[n / 2 - 1] + sorted[n / 2]))
    }
}
