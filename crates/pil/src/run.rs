//! The scenarios with the controller on the emulated processor, and the same on the host.
//!
//! The run specifications (initial state, reference, setpoints) are those of
//! `piezogrip_sim::scenarios::{force_step, impact}` and `piezogrip_sim::sil::grasp`; the host
//! adapters below do per sample what `piezogrip_sim::Firmware` and the SIL grasp block do, with the
//! firmware call replaced by a `Sample` frame. The bit-identity tests compare the two traces, so a
//! drift between these copies and the simulator's shows up there.

use crate::error::{Error, Result};
use crate::qemu::{Qemu, QemuOptions};
use piezogrip_firmware::units::Seconds;
use piezogrip_firmware::{ControllerConfig, Direction};
use piezogrip_link::{Command, ControllerSetup, DriveOut, GraspPhase, Mode, Reply, Sample, Setup};
use piezogrip_plant::reference::THESIS_STEP;
use piezogrip_plant::{Apparatus, Drive, Initial, Readings, Reference};
use piezogrip_sim::controller::firmware_drive;
use piezogrip_sim::scenarios::{DEFAULT_GAIN, DEFAULT_GAP, DEFAULT_RATE_GAIN, FORCE_STEP_TIME};
use piezogrip_sim::sil::{GraspOptions, Transition};
use piezogrip_sim::{
    Control, ControllerChoice, LoopController, Run, RunSpec, ScenarioOptions, Trace,
};
use piezogrip_thesis::LoopKind;
use std::time::{Duration, Instant};

/// The scenarios PIL runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PilScenario {
    /// The 0.45 → 2.7 N force step of Figs. 27–28 (`simulate --scenario force-step`).
    ForceStep,
    /// The impact test of Fig. 29 from 8 mm open (`simulate --scenario impact`).
    Impact,
    /// The grasp sequencer from wide open to release (`simulate --scenario grasp`).
    Grasp,
}

impl PilScenario {
    /// Parses `force-step`, `impact` or `grasp`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "force-step" => Some(Self::ForceStep),
            "impact" => Some(Self::Impact),
            "grasp" => Some(Self::Grasp),
            _ => None,
        }
    }

    /// The name.
    pub fn name(self) -> &'static str {
        match self {
            Self::ForceStep => "force-step",
            Self::Impact => "impact",
            Self::Grasp => "grasp",
        }
    }
}

/// What a PIL (or SIL) run needs.
#[derive(Debug, Clone, PartialEq)]
pub struct PilOptions {
    /// The scenario.
    pub scenario: PilScenario,
    /// Controller sample rate, Hz (its period a whole number of plant steps).
    pub sample_rate: f64,
    /// Which law.
    pub law: LoopKind,
    /// K, V/V (default 300).
    pub gain: Option<f64>,
    /// ℓ, V/V (default 25).
    pub rate_gain: Option<f64>,
    /// Duration, s (default the scenario's).
    pub t_end: Option<f64>,
    /// Grasp: the target force, N.
    pub target: f64,
    /// Noise seed.
    pub seed: u64,
}

impl Default for PilOptions {
    fn default() -> Self {
        Self {
            scenario: PilScenario::ForceStep,
            sample_rate: 1000.0,
            law: LoopKind::Fig1,
            gain: None,
            rate_gain: None,
            t_end: None,
            target: 2.7,
            seed: 0,
        }
    }
}

/// The firmware's measured cost, from the image's SysTick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    /// Updates measured.
    pub updates: u32,
    /// SysTick ticks (25 MHz) in them.
    pub ticks: u64,
    /// Fewest ticks in one update.
    pub min: u32,
    /// Most ticks in one update.
    pub max: u32,
    /// Whether QEMU counted instructions (`-icount shift=0`), so one tick is 40 instructions.
    pub icount: bool,
}

/// SysTick ticks per instruction under `-icount shift=0`: 1 ns per instruction against the
/// mps2-an386's 25 MHz SYSCLK, which clocks SysTick with CLKSOURCE = core.
pub const INSTRUCTIONS_PER_TICK: f64 = 40.0;

impl Budget {
    /// Mean instructions per `update` (SysTick-bracketed, bracket included), if counted.
    pub fn instructions_per_update(&self) -> Option<f64> {
        (self.icount && self.updates > 0)
            .then(|| self.ticks as f64 * INSTRUCTIONS_PER_TICK / f64::from(self.updates))
    }
}

/// A PIL run.
#[derive(Debug, Clone)]
pub struct PilRun {
    /// The run (trace, summary) as the simulator reports it.
    pub run: Run,
    /// The grasp's state changes (grasp only).
    pub transitions: Vec<Transition>,
    /// Samples exchanged with the emulated processor.
    pub samples: u64,
    /// The firmware's measured cost.
    pub budget: Budget,
    /// The image's controller state, bytes.
    pub state_bytes: u32,
    /// Wall time of the lock-step loop (boot excluded).
    pub wall: Duration,
}

/// Plant steps per controller sample (the apparatus's own check).
fn every(apparatus: &Apparatus, sample_rate: f64) -> Result<u64> {
    apparatus
        .steps_per_sample(sample_rate)
        .map_err(|e| match e {
            piezogrip_plant::Error::OutOfRange { allowed, .. } => Error::InvalidOption {
                parameter: "sample_rate",
                value: sample_rate,
                expected: allowed,
            },
            other => Error::Sim(other.into()),
        })
}

/// The force controller's configuration for force-step and impact, as
/// `piezogrip_sim::scenarios` builds it (with the gauge taken from the apparatus, as
/// `piezogrip_sim::Firmware::try_new` does).
fn force_config(apparatus: &Apparatus, o: &PilOptions) -> ControllerConfig {
    let rate_gain = o.rate_gain.unwrap_or(DEFAULT_RATE_GAIN);
    let mut c = ControllerConfig {
        sample_period: Seconds((1.0 / o.sample_rate) as f32),
        law: o.law,
        gain: o.gain.unwrap_or(DEFAULT_GAIN) as f32,
        rate_gain: rate_gain as f32,
        allow_negative_rate_gain: rate_gain < 0.0,
        ..ControllerConfig::default()
    };
    c.gauge.bias = piezogrip_firmware::units::Volts(apparatus.gauge.bias as f32);
    c.gauge.sensitivity = apparatus.gauge.sensitivity as f32;
    c
}

fn grasp_options(o: &PilOptions) -> GraspOptions {
    let mut g = GraspOptions {
        target: o.target,
        seed: o.seed,
        ..GraspOptions::default()
    };
    g.controller.sample_period = Seconds((1.0 / o.sample_rate) as f32);
    g.controller.law = o.law;
    if let Some(k) = o.gain {
        g.controller.gain = k as f32;
    }
    if let Some(l) = o.rate_gain {
        g.controller.rate_gain = l as f32;
        g.controller.allow_negative_rate_gain = l < 0.0;
    }
    if let Some(t) = o.t_end {
        g.t_end = t;
    }
    g
}

/// The same scenario with the firmware in-process (software in the loop): the reference PIL is
/// compared against.
pub fn run_sil(apparatus: &Apparatus, o: &PilOptions) -> Result<(Run, Vec<Transition>)> {
    every(apparatus, o.sample_rate)?;
    let choice = ControllerChoice::Firmware {
        law: o.law,
        sample_period: 1.0 / o.sample_rate,
    };
    let scen = match o.scenario {
        PilScenario::ForceStep => piezogrip_sim::Scenario::ForceStep,
        PilScenario::Impact => piezogrip_sim::Scenario::Impact,
        PilScenario::Grasp => {
            let g = piezogrip_sim::sil::grasp(apparatus, &grasp_options(o))?;
            let run = Run {
                controller: "firmware grasp sequencer".into(),
                step_time: 0.0,
                first_contact_time: g.contact_time,
                summary: g.summary,
                trace: g.trace,
                // The grasp's summary comes from the sequencer's run; its per-step force record
                // is not kept by `sil::grasp`.
                record: Default::default(),
            };
            return Ok((run, g.transitions));
        }
    };
    let out = piezogrip_sim::run_scenario(
        apparatus,
        scen,
        &ScenarioOptions {
            gain: o.gain,
            rate_gain: o.rate_gain,
            t_end: o.t_end,
            seed: o.seed,
            controller: choice,
            ..ScenarioOptions::default()
        },
    )?;
    Ok((
        Run {
            controller: out.controller,
            step_time: out.step_time,
            first_contact_time: out.first_contact_time,
            summary: out.summary,
            trace: out.trace,
            record: out.record,
        },
        Vec::new(),
    ))
}

/// The per-sample exchange shared by the force and grasp adapters.
struct Remote<'q> {
    qemu: &'q mut Qemu,
    every: u64,
    k: u64,
    held: Control,
    full_scale: f64,
    error: Option<Error>,
    samples: u64,
}

impl Remote<'_> {
    fn due(&self) -> bool {
        self.error.is_none() && self.k.is_multiple_of(self.every)
    }

    fn ack(&mut self, cmd: Command) {
        match self.qemu.request(&cmd) {
            Ok(Reply::Ack(_)) => {}
            Ok(Reply::Error(e)) => self.error = Some(Error::Device(e)),
            Ok(other) => {
                self.error = Some(Error::Unexpected {
                    got: format!("{other:?}"),
                    to: format!("{:?}", cmd.kind()),
                })
            }
            Err(e) => self.error = Some(e),
        }
    }

    fn sample(&mut self, time: f64, r: &Readings) -> Option<DriveOut> {
        let cmd = Command::Sample(Sample {
            strain_gauge: r.gauge_volts as f32,
            pvdf: Some(r.rate_signal as f32),
            now_us: (time * 1e6).round() as u64,
        });
        self.samples += 1;
        match self.qemu.request(&cmd) {
            Ok(Reply::Drive(d)) => {
                let dir = if d.close {
                    Direction::Close
                } else {
                    Direction::Open
                };
                self.held = Control {
                    drive: firmware_drive(d.duty, dir, self.full_scale),
                    u: f64::from(d.control),
                };
                Some(d)
            }
            Ok(Reply::Error(e)) => {
                self.error = Some(Error::Device(e));
                None
            }
            Ok(other) => {
                self.error = Some(Error::Unexpected {
                    got: format!("{other:?}"),
                    to: "Sample".into(),
                });
                None
            }
            Err(e) => {
                self.error = Some(e);
                None
            }
        }
    }

    /// On a failure the plant gets no drive (the motor stops).
    fn finish(&mut self) -> Control {
        if self.error.is_some() {
            self.held = Control {
                drive: Drive::Voltage(0.0),
                u: 0.0,
            };
        }
        self.k += 1;
        self.held
    }
}

struct ForceAdapter<'q> {
    remote: Remote<'q>,
    volts_per_newton: f64,
    last_setpoint: f64,
}

impl LoopController for ForceAdapter<'_> {
    fn name(&self) -> String {
        "firmware on the emulated Cortex-M4F".into()
    }
    fn control(&mut self, time: f64, reference: f64, r: &Readings) -> Control {
        if self.remote.due() {
            let setpoint = reference / self.volts_per_newton;
            if setpoint != self.last_setpoint {
                self.remote.ack(Command::SetSetpoint {
                    force: setpoint as f32,
                });
                self.last_setpoint = setpoint;
            }
            if self.remote.error.is_none() {
                self.remote.sample(time, r);
            }
        }
        self.remote.finish()
    }
}

struct GraspAdapter<'q> {
    remote: Remote<'q>,
    transitions: Vec<Transition>,
    last: Option<GraspPhase>,
    release_after: Option<f64>,
    hold_since: Option<f64>,
}

impl LoopController for GraspAdapter<'_> {
    fn name(&self) -> String {
        "firmware grasp sequencer on the emulated Cortex-M4F".into()
    }
    fn control(&mut self, time: f64, _reference: f64, r: &Readings) -> Control {
        if self.remote.due()
            && let Some(d) = self.remote.sample(time, r)
            && let Some(state) = d.phase
        {
            if self.last != Some(state) {
                let s: piezogrip_firmware::GraspState = state.into();
                self.transitions.push(Transition {
                    time,
                    state: format!("{s:?}"),
                });
                self.last = Some(state);
                if state == GraspPhase::Hold && self.hold_since.is_none() {
                    self.hold_since = Some(time);
                }
            }
            if let (Some(after), Some(since)) = (self.release_after, self.hold_since)
                && time - since >= after
                && matches!(state, GraspPhase::Hold | GraspPhase::ForceControl)
            {
                // As the SIL block: a refused release is ignored (the next sample shows why).
                let _ = self.remote.qemu.request(&Command::Release);
                self.release_after = None;
            }
        }
        self.remote.finish()
    }
}

/// The whole controller configuration on the device: `Configure` with the [`Setup`]'s fields,
/// then `ConfigureController` with the rest (filters, rails, output stage, supervisor).
fn configure(qemu: &mut Qemu, mode: Mode, config: &ControllerConfig) -> Result<()> {
    let commands = [
        Command::Configure(Setup::from_config(mode, config)),
        Command::ConfigureController(ControllerSetup::from_config(config)),
    ];
    for cmd in commands {
        match qemu.request(&cmd)? {
            Reply::Ack(_) => {}
            Reply::Error(e) => return Err(Error::Device(e)),
            other => {
                return Err(Error::Unexpected {
                    got: format!("{other:?}"),
                    to: format!("{:?}", cmd.kind()),
                });
            }
        }
    }
    Ok(())
}

/// Runs the scenario with the firmware image on QEMU in lock step with the host's plant.
pub fn run_pil(apparatus: &Apparatus, o: &PilOptions, q: &QemuOptions) -> Result<PilRun> {
    let every = every(apparatus, o.sample_rate)?;
    let mut qemu = Qemu::boot(q)?;
    let v = apparatus.adder_volts_per_newton();
    let full_scale = apparatus.power.full_scale;
    let remote = |qemu| Remote {
        qemu,
        every,
        k: 0,
        held: Control {
            drive: Drive::Voltage(0.0),
            u: 0.0,
        },
        full_scale,
        error: None,
        samples: 0,
    };
    let start = Instant::now();
    let (result, error, samples, transitions) = match o.scenario {
        PilScenario::ForceStep | PilScenario::Impact => {
            let config = force_config(apparatus, o);
            let (r0, spec) = if o.scenario == PilScenario::ForceStep {
                let spec = RunSpec {
                    initial: Initial::InContact {
                        force: THESIS_STEP.0 / v,
                    },
                    reference: Reference::thesis_step(FORCE_STEP_TIME),
                    t_end: o
                        .t_end
                        .unwrap_or(piezogrip_sim::Scenario::ForceStep.default_t_end()),
                    seed: o.seed,
                    step_time: FORCE_STEP_TIME,
                    closed_loop: true,
                };
                (THESIS_STEP.0, spec)
            } else {
                let r = (THESIS_STEP.1 / v) * v;
                let spec = RunSpec {
                    initial: Initial::Open { gap: DEFAULT_GAP },
                    reference: Reference::constant(r),
                    t_end: o
                        .t_end
                        .unwrap_or(piezogrip_sim::Scenario::Impact.default_t_end()),
                    seed: o.seed,
                    step_time: 0.0,
                    closed_loop: true,
                };
                (r, spec)
            };
            let setpoint = r0 / v;
            configure(
                &mut qemu,
                Mode::Force {
                    setpoint: setpoint as f32,
                },
                &config,
            )?;
            let mut a = ForceAdapter {
                remote: remote(&mut qemu),
                volts_per_newton: v,
                last_setpoint: setpoint,
            };
            let res = piezogrip_sim::simulate(apparatus, &spec, &mut a);
            (res, a.remote.error, a.remote.samples, Vec::new())
        }
        PilScenario::Grasp => {
            let g = grasp_options(o);
            configure(&mut qemu, Mode::Grasp, &g.controller)?;
            match qemu.request(&Command::Grasp {
                force: g.target as f32,
                approach_duty: g.approach_duty,
            })? {
                Reply::Ack(_) => {}
                Reply::Error(e) => return Err(Error::Device(e)),
                other => {
                    return Err(Error::Unexpected {
                        got: format!("{other:?}"),
                        to: "Grasp".into(),
                    });
                }
            }
            let level = g.target * apparatus.adder_volts_per_newton();
            let spec = RunSpec {
                initial: Initial::Open { gap: g.gap },
                reference: Reference::Step {
                    time: 0.0,
                    initial: level,
                    last: level,
                },
                t_end: g.t_end,
                seed: g.seed,
                step_time: 0.0,
                closed_loop: true,
            };
            let mut a = GraspAdapter {
                remote: remote(&mut qemu),
                transitions: Vec::new(),
                last: None,
                release_after: g.release_after,
                hold_since: None,
            };
            let res = piezogrip_sim::simulate(apparatus, &spec, &mut a);
            (res, a.remote.error, a.remote.samples, a.transitions)
        }
    };
    let wall = start.elapsed();
    if let Some(e) = error {
        return Err(e);
    }
    let mut run = result?;
    run.controller = match o.scenario {
        PilScenario::Grasp => "firmware grasp sequencer on QEMU mps2-an386 (Cortex-M4F)".into(),
        _ => format!(
            "firmware {:?} K={} ℓ={} at {} Hz on QEMU mps2-an386 (Cortex-M4F)",
            o.law,
            o.gain.unwrap_or(DEFAULT_GAIN),
            o.rate_gain.unwrap_or(DEFAULT_RATE_GAIN),
            o.sample_rate
        ),
    };
    let budget = read_budget(&mut qemu, q)?;
    Ok(PilRun {
        run,
        transitions,
        samples,
        budget,
        state_bytes: qemu.state_bytes,
        wall,
    })
}

/// The first row and column where two traces differ in any bit, if any (or a length mismatch,
/// reported at the shorter length with column "length").
pub fn first_difference(a: &Trace, b: &Trace) -> Option<(usize, &'static str)> {
    let f = |x: &[f64], y: &[f64]| {
        x.iter()
            .zip(y)
            .position(|(p, q)| p.to_bits() != q.to_bits())
    };
    let cols: [(&'static str, &[f64], &[f64]); 10] = [
        ("time", &a.time, &b.time),
        ("reference", &a.reference, &b.reference),
        ("force", &a.force, &b.force),
        ("force_signal", &a.force_signal, &b.force_signal),
        ("rate_signal", &a.rate_signal, &b.rate_signal),
        ("control", &a.control, &b.control),
        ("duty", &a.duty, &b.duty),
        ("motor_current", &a.motor_current, &b.motor_current),
        ("motor_speed", &a.motor_speed, &b.motor_speed),
        ("gap", &a.gap, &b.gap),
    ];
    let mut first: Option<(usize, &'static str)> = None;
    let mut keep = |i: usize, c: &'static str| {
        if first.is_none_or(|(j, _)| i < j) {
            first = Some((i, c));
        }
    };
    for (name, x, y) in cols {
        if let Some(i) = f(x, y) {
            keep(i, name);
        }
    }
    if let Some(i) = a
        .direction
        .iter()
        .zip(&b.direction)
        .position(|(p, q)| p != q)
    {
        keep(i, "direction");
    }
    if let Some(i) = a.contact.iter().zip(&b.contact).position(|(p, q)| p != q) {
        keep(i, "contact");
    }
    if first.is_none() && a.len() != b.len() {
        first = Some((a.len().min(b.len()), "length"));
    }
    first
}

/// The slip detector's measured cost on the image ([`run_pil_slip`]), from the image's SysTick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipCost {
    /// The device's figures (ticks).
    pub measured: piezogrip_link::SlipBudget,
    /// Whether QEMU counted instructions, so one tick is [`INSTRUCTIONS_PER_TICK`] instructions.
    pub icount: bool,
}

impl SlipCost {
    /// Mean instructions per detector sample: the detector's bracket (one per burst, the SysTick
    /// reads and the burst's loop included) over the samples it ran, if counted.
    pub fn instructions_per_detector_sample(&self) -> Option<f64> {
        let m = &self.measured;
        (self.icount && m.samples > 0)
            .then(|| m.detector_ticks as f64 * INSTRUCTIONS_PER_TICK / f64::from(m.samples))
    }

    /// Mean instructions per control period: the sequencer's update and its detector samples
    /// (both brackets), if counted.
    pub fn instructions_per_period(&self) -> Option<f64> {
        let m = &self.measured;
        (self.icount && m.bursts > 0).then(|| {
            (m.detector_ticks + m.update_ticks) as f64 * INSTRUCTIONS_PER_TICK / f64::from(m.bursts)
        })
    }

    /// Most instructions in one control period, if counted.
    pub fn max_instructions_per_period(&self) -> Option<f64> {
        (self.icount && self.measured.bursts > 0)
            .then(|| f64::from(self.measured.period_max) * INSTRUCTIONS_PER_TICK)
    }
}

/// A slip scenario on the image.
#[derive(Debug, Clone)]
pub struct PilSlipRun {
    /// The run as the simulator's slip runner reports it.
    pub run: piezogrip_sim::slip::SlipRun,
    /// Bursts (control samples) exchanged with the emulated processor.
    pub samples: u64,
    /// The sequencer's measured cost (its `update` alone).
    pub budget: Budget,
    /// The slip detector's measured cost.
    pub slip: SlipCost,
    /// The image's controller state, bytes.
    pub state_bytes: u32,
    /// Wall time of the run (boot included).
    pub wall: Duration,
}

/// The image behind the simulator's slip runner: each control sample a [`Command::Burst`] (the
/// readings and the film's samples since the last one), the host's commands as link commands.
struct RemoteSlip {
    qemu: Qemu,
    samples: u64,
}

impl RemoteSlip {
    /// A command the firmware may refuse (the sequencer's own `Result`/`bool`): `Ok(false)` on a
    /// refusal.
    fn try_command(&mut self, cmd: Command) -> Result<bool> {
        match self.qemu.request(&cmd)? {
            Reply::Ack(_) => Ok(true),
            Reply::Error(piezogrip_link::LinkError::Refused { .. }) => Ok(false),
            Reply::Error(e) => Err(Error::Device(e)),
            other => Err(Error::Unexpected {
                got: format!("{other:?}"),
                to: format!("{:?}", cmd.kind()),
            }),
        }
    }

    fn must(&mut self, cmd: Command) -> Result<()> {
        match self.qemu.request(&cmd)? {
            Reply::Ack(_) => Ok(()),
            Reply::Error(e) => Err(Error::Device(e)),
            other => Err(Error::Unexpected {
                got: format!("{other:?}"),
                to: format!("{:?}", cmd.kind()),
            }),
        }
    }
}

impl piezogrip_sim::slip::SlipFirmware for RemoteSlip {
    type Error = Error;
    fn lift(&mut self) -> Result<bool> {
        self.try_command(Command::Lift)
    }
    fn place(&mut self) -> Result<()> {
        self.try_command(Command::Place).map(|_| ())
    }
    fn release(&mut self) -> Result<()> {
        self.try_command(Command::Release).map(|_| ())
    }
    fn start(&mut self, target: f32) -> Result<()> {
        // Not idle (the runner's steps come while lifted): the device only retargets.
        self.try_command(Command::Grasp {
            force: target,
            approach_duty: piezogrip_firmware::GraspConfig::default().approach_duty,
        })
        .map(|_| ())
    }
    fn control(
        &mut self,
        r: piezogrip_firmware::SensorReadings,
        film: &[f32],
        blank: &[bool],
        samples: &mut [piezogrip_firmware::SlipSample],
    ) -> Result<piezogrip_sim::slip::SlipControl> {
        let sample = Sample {
            strain_gauge: r.strain_gauge.0,
            pvdf: r.pvdf.map(|v| v.0),
            now_us: r.now_us,
        };
        let burst = piezogrip_link::Burst::new(sample, film, blank).ok_or_else(|| {
            Error::InvalidOption {
                parameter: "slip.sample_period",
                value: film.len() as f64,
                expected: format!(
                    "at most {} detector samples per control sample",
                    piezogrip_link::MAX_BURST
                ),
            }
        })?;
        self.samples += 1;
        match self.qemu.request(&Command::Burst(burst))? {
            Reply::SlipDrive(o) => {
                for (j, s) in samples.iter_mut().enumerate() {
                    s.onset = (o.onsets >> j) & 1 != 0;
                }
                let phase = o.drive.phase.ok_or_else(|| Error::Unexpected {
                    got: "a drive without the grasp phase".into(),
                    to: "Burst".into(),
                })?;
                Ok(piezogrip_sim::slip::SlipControl {
                    duty: o.drive.duty,
                    direction: if o.drive.close {
                        Direction::Close
                    } else {
                        Direction::Open
                    },
                    setpoint: o.setpoint,
                    holding: o.holding,
                    slip_count: o.slip_count,
                    extra_force: o.extra_force,
                    state: phase.into(),
                })
            }
            Reply::Error(e) => Err(Error::Device(e)),
            other => Err(Error::Unexpected {
                got: format!("{other:?}"),
                to: "Burst".into(),
            }),
        }
    }
}

/// Runs a slip scenario (`lift` or `pull`, [`piezogrip_sim::slip::SlipOptions`]) through the
/// simulator's slip runner with the grasp sequencer and slip detector on the emulated processor:
/// the plant, the friction contact and the film's shear model on the host at the plant's step,
/// the film's samples at the detector's rate (10 kHz by default) sent with each control sample
/// as a `Burst`. Recorded rows are not available (the image reports each sample's onset, not
/// its energy). [`piezogrip_sim::slip::run_slip`] is the reference.
pub fn run_pil_slip(
    apparatus: &Apparatus,
    opts: &piezogrip_sim::slip::SlipOptions,
    q: &QemuOptions,
) -> Result<PilSlipRun> {
    let start = Instant::now();
    let (run, mut fw) = piezogrip_sim::slip::run_slip_with(apparatus, opts, false, |config| {
        let mut qemu = Qemu::boot(q)?;
        configure(&mut qemu, Mode::Grasp, &config.controller)?;
        let mut fw = RemoteSlip { qemu, samples: 0 };
        fw.must(Command::ConfigureSlip(
            piezogrip_link::SlipSetup::from_configs(opts.detection, &opts.detector, &config.reflex),
        ))?;
        fw.must(Command::Grasp {
            force: opts.grip as f32,
            approach_duty: config.approach_duty,
        })?;
        Ok(fw)
    })?;
    let budget = read_budget(&mut fw.qemu, q)?;
    let measured = match fw.qemu.request(&Command::SlipBudget)? {
        Reply::SlipBudget(b) => b,
        other => {
            return Err(Error::Unexpected {
                got: format!("{other:?}"),
                to: "SlipBudget".into(),
            });
        }
    };
    Ok(PilSlipRun {
        run,
        samples: fw.samples,
        budget,
        slip: SlipCost {
            measured,
            icount: q.icount,
        },
        state_bytes: fw.qemu.state_bytes,
        wall: start.elapsed(),
    })
}

/// The image's `update` budget so far ([`Command::Budget`]).
fn read_budget(qemu: &mut Qemu, q: &QemuOptions) -> Result<Budget> {
    match qemu.request(&Command::Budget)? {
        Reply::Budget {
            updates,
            ticks,
            min,
            max,
        } => Ok(Budget {
            updates,
            ticks,
            min,
            max,
            icount: q.icount,
        }),
        other => Err(Error::Unexpected {
            got: format!("{other:?}"),
            to: "Budget".into(),
        }),
    }
}
