//! The force-accuracy contract: requested against achieved force over forces and object
//! stiffnesses, on in-process virtual grippers, through the host driver.
//!
//! For each stiffness factor (the apparatus's object with its equilibrium stiffness, Maxwell arm
//! and dashpot scaled together, so its relaxation time is kept) a [`Server`] is started on
//! 127.0.0.1 port 0 with [`Pace::Fast`]; for each force a [`Gripper`] grasps from open, waits for
//! the result, lets the hold settle for [`HOLD`] and reads the **plant's own contact force** (the
//! physics, not the link) as the achieved force, the link's measured force beside it; the plant's
//! peak force since the goal was accepted gives the overshoot; the plant's first contact against
//! the firmware's contact detection gives the detection latency. Then it releases.

use crate::{Pace, Rig, Server, ServerOptions};
use piezogrip_driver::{Endpoint, Gripper, Options};
use piezogrip_firmware::GraspConfig;
use piezogrip_link::{Command, ControllerSetup, GraspPhase, Mode, Reply, SequencerSetup, Setup};
use piezogrip_plant::Apparatus;
use rayon::prelude::*;
use serde::Serialize;
use std::time::Duration;

/// How long the hold settles before the achieved force is read (wall time; the fast-paced
/// server runs in real time while the motor is off).
pub const HOLD: Duration = Duration::from_millis(200);

/// Every grasp starts with the jaws at least this far from the object, m.
pub const MIN_OPEN: f64 = 0.003;

/// One grasp of the table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Row {
    /// Object stiffness factor against the apparatus's object.
    pub stiffness_factor: f64,
    /// The object's equilibrium stiffness, N/m.
    pub stiffness: f64,
    /// Requested force, N.
    pub requested: f64,
    /// The plant's contact force after the hold settled, N.
    pub achieved: f64,
    /// `(achieved − requested) / requested`, %; NaN when the grasp did not reach its goal (an
    /// error against a request the device gave up on means nothing).
    pub error_percent: f64,
    /// The firmware's measured force in the result, N.
    pub measured: f64,
    /// The plant's peak contact force during the goal, N.
    pub peak: f64,
    /// `(peak − requested) / requested`, % (0 if the peak stays below the request); NaN when
    /// the grasp did not reach its goal.
    pub overshoot_percent: f64,
    /// Goal start to contact detection (device clock), s.
    pub time_to_contact: Option<f64>,
    /// Goal start to `reached_goal` (device clock), s.
    pub time_to_force: Option<f64>,
    /// Firmware's contact detection minus the plant's first touch, s (simulated time).
    pub detection_latency: Option<f64>,
    /// The result's `reached_goal`.
    pub reached_goal: bool,
    /// The result's `stalled`.
    pub stalled: bool,
    /// Times the firmware left Hold to regulate again during the settle ([`simulate`] only).
    pub hold_reentries: Option<u32>,
    /// Mean commanded duty over the last [`STEADY_WINDOW`] of the settle, [0, 1] ([`simulate`]
    /// only; 0: the motor is off and the self-locking gear holds the force).
    pub steady_duty: Option<f64>,
}

/// Errors of a run.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The server.
    #[error("virtual gripper: {0}")]
    Server(#[from] crate::Error),
    /// The driver.
    #[error("driver: {0}")]
    Driver(#[from] piezogrip_driver::Error),
    /// A bad factor or force.
    #[error("invalid {name} = {value}: expected {expected}")]
    Invalid {
        /// Which.
        name: &'static str,
        /// Value.
        value: f64,
        /// Expected.
        expected: &'static str,
    },
    /// The device refused the goal.
    #[error("the device refused the grasp: {0}")]
    Refused(String),
    /// The apparatus draw was refused (a spread or count out of range).
    #[error("Monte Carlo: {0}")]
    Draw(String),
    /// A simulated grasp had no result within the bound.
    #[error("the grasp at {force} N had no result within {limit} s of simulated time")]
    Unsettled {
        /// Requested force, N.
        force: f64,
        /// The bound, s.
        limit: f64,
    },
}

fn check_forces(forces: &[f64]) -> Result<(), Error> {
    for &f in forces {
        if !(f.is_finite() && f > 0.0 && f <= 25.0) {
            return Err(Error::Invalid {
                name: "force",
                value: f,
                expected: "in (0, 25] N",
            });
        }
    }
    Ok(())
}

fn scaled(apparatus: &Apparatus, k: f64) -> Result<Apparatus, Error> {
    if !(k.is_finite() && k > 0.0 && k <= 1e3) {
        return Err(Error::Invalid {
            name: "stiffness factor",
            value: k,
            expected: "in (0, 1000]",
        });
    }
    let mut app = apparatus.clone();
    app.object.stiffness *= k;
    app.object.relaxing_stiffness *= k;
    app.object.damping *= k;
    Ok(app)
}

/// Simulated time the hold is left to settle after the result before the achieved force is
/// read, s: 30 of the object's relaxation times (1/15 s, the Zener pole of the plant's
/// `(s + 5.2)/(s + 15)`), so the force read is the steady one.
pub const SETTLE: f64 = 2.0;

/// The last part of the settle whose commanded duty is reported as the steady duty, s.
pub const STEADY_WINDOW: f64 = 0.2;

/// The jaws' opening at the start of each grasp of [`simulate`], m.
pub const START_GAP: f64 = 0.008;

/// The in-process device's sample rate in [`simulate`], Hz (its setup: [`crate::setup_for`]).
pub const SAMPLE_RATE: f64 = 1000.0;

/// Longest simulated time to a grasp's result, s: past the firmware's own 5 s approach and 2 s
/// force timeouts, which end every grasp sooner (a bound, never reached by a working device).
pub const RESULT_LIMIT: f64 = 20.0;

/// The in-process device of [`simulate`]: its sample rate and, as a gripper file gives them,
/// its controller and grasp sequencer settings ([`Rig::configured`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviceConfig {
    /// Sample rate, Hz (its period a whole number of plant steps).
    pub sample_rate: f64,
    /// The controller (`None`: [`crate::setup_for`] the apparatus).
    pub setup: Option<Setup>,
    /// The rest of the controller: filters, rails, output stage, supervisor (`None`: the
    /// thesis's).
    pub controller: Option<ControllerSetup>,
    /// The grasp sequencer's settings (`None`: the firmware's defaults); its approach duty is
    /// the grasps' approach duty.
    pub sequencer: Option<SequencerSetup>,
}

impl Default for DeviceConfig {
    fn default() -> Self {
        Self {
            sample_rate: SAMPLE_RATE,
            setup: None,
            controller: None,
            sequencer: None,
        }
    }
}

impl DeviceConfig {
    /// A gripper's firmware configuration (a gripper file's `[controller]`) at `sample_rate` Hz.
    pub fn from_firmware_config(sample_rate: f64, config: &GraspConfig) -> Self {
        Self {
            sample_rate,
            setup: Some(Setup::from_config(Mode::Grasp, &config.controller)),
            controller: Some(ControllerSetup::from_config(&config.controller)),
            sequencer: Some(SequencerSetup::from_config(config)),
        }
    }

    /// The grasps' approach duty, in (0, 1].
    pub fn approach_duty(&self) -> f32 {
        self.sequencer.unwrap_or_default().approach_duty
    }
}

/// One grasp from open on a fresh in-process device and plant, in simulated time with no
/// transport (deterministic for the same inputs): grasp `force` N at the device's approach
/// duty, run to the result, let the hold settle for [`SETTLE`], and read the **plant's** contact
/// force. Times are on the device clock from the sample that accepted the goal.
pub fn simulate(apparatus: &Apparatus, force: f64, seed: u64) -> Result<Row, Error> {
    simulate_on(apparatus, force, seed, &DeviceConfig::default())
}

/// [`simulate`] on the device `device`.
pub fn simulate_on(
    apparatus: &Apparatus,
    force: f64,
    seed: u64,
    device: &DeviceConfig,
) -> Result<Row, Error> {
    check_forces(&[force])?;
    let rate = device.sample_rate;
    let mut rig = Rig::configured(
        apparatus,
        rate,
        START_GAP,
        seed,
        crate::host_firmware(),
        device.setup,
        device.controller,
        device.sequencer,
    )?;
    // The device's clock starts with its first sample.
    rig.sample()?;
    let t0 = rig.view().time;
    match rig.command(Command::Grasp {
        force: force as f32,
        approach_duty: device.approach_duty(),
    })? {
        Reply::Ack(_) => {}
        other => {
            return Err(Error::Refused(format!("{other:?}")));
        }
    }
    let samples = |s: f64| (s * rate).round() as u64;
    let mut time_to_force = None;
    let mut finished = false;
    for _ in 0..samples(RESULT_LIMIT) {
        rig.sample()?;
        let st = rig.status();
        if st.reached_goal && time_to_force.is_none() {
            time_to_force = Some(rig.view().time - t0);
        }
        if !st.phase.is_some_and(GraspPhase::is_active) {
            finished = true;
            break;
        }
    }
    if !finished {
        return Err(Error::Unsettled {
            force,
            limit: RESULT_LIMIT,
        });
    }
    let result = rig.status();
    let mut reentries = 0u32;
    let mut duty = 0.0;
    let mut phase = result.phase;
    let (n, window) = (samples(SETTLE), samples(STEADY_WINDOW));
    for k in 0..n {
        rig.sample()?;
        let st = rig.status();
        if phase == Some(GraspPhase::Hold) && st.phase == Some(GraspPhase::ForceControl) {
            reentries += 1;
        }
        phase = st.phase;
        if k >= n - window {
            duty += rig.view().command_duty;
        }
    }
    let p = rig.view();
    let st = rig.status();
    let contact = st.contact_time_us.map(|t| t as f64 * 1e-6);
    Ok(Row {
        stiffness_factor: f64::NAN,
        stiffness: apparatus.object.stiffness,
        requested: force,
        achieved: p.force,
        error_percent: if result.reached_goal {
            100.0 * (p.force - force) / force
        } else {
            f64::NAN
        },
        measured: f64::from(result.force),
        peak: p.peak_force,
        overshoot_percent: if result.reached_goal {
            (100.0 * (p.peak_force - force) / force).max(0.0)
        } else {
            f64::NAN
        },
        time_to_contact: contact.map(|c| c - t0),
        time_to_force,
        detection_latency: match (contact, p.contact_time) {
            (Some(d), Some(c)) => Some(d - c),
            _ => None,
        },
        reached_goal: result.reached_goal,
        stalled: result.stalled,
        hold_reentries: Some(reentries),
        steady_duty: Some(duty / window as f64),
    })
}

/// [`simulate`] over every force on an object of every stiffness factor (the factors as in
/// [`run`]), in parallel, in the order `factors × forces`.
pub fn simulate_table(
    apparatus: &Apparatus,
    forces: &[f64],
    factors: &[f64],
    seed: u64,
    device: &DeviceConfig,
) -> Result<Vec<Row>, Error> {
    check_forces(forces)?;
    let mut jobs = Vec::new();
    for &k in factors {
        let app = scaled(apparatus, k)?;
        for &f in forces {
            jobs.push((k, app.clone(), f));
        }
    }
    jobs.into_par_iter()
        .map(|(k, app, f)| {
            simulate_on(&app, f, seed, device).map(|r| Row {
                stiffness_factor: k,
                ..r
            })
        })
        .collect()
}

/// Runs the table: every force on an object of every stiffness factor.
pub fn run(apparatus: &Apparatus, forces: &[f64], factors: &[f64]) -> Result<Vec<Row>, Error> {
    check_forces(forces)?;
    let mut rows = Vec::new();
    for &k in factors {
        let app = scaled(apparatus, k)?;
        let server = Server::start(
            "127.0.0.1:0".parse().map_err(|_| Error::Invalid {
                name: "address",
                value: 0.0,
                expected: "127.0.0.1:0",
            })?,
            ServerOptions {
                apparatus: app.clone(),
                pace: Pace::Fast,
                ..ServerOptions::default()
            },
        )?;
        let g = Gripper::connect(
            &Endpoint::Tcp(server.local_addr().to_string()),
            Options {
                timeout: Duration::from_secs(10),
                ..Options::default()
            },
        )?;
        for &f in forces {
            let mut h = g.grasp(0.0, f, 0.3)?;
            let r = h.wait(Duration::from_secs(120))?;
            std::thread::sleep(HOLD);
            let p = server.plant();
            let st = g.status()?;
            let detection_latency = match (st.contact_time_us, p.contact_time) {
                (Some(d), Some(c)) => Some(d as f64 * 1e-6 - c),
                _ => None,
            };
            rows.push(Row {
                stiffness_factor: k,
                stiffness: app.object.stiffness,
                requested: f,
                achieved: p.force,
                error_percent: if r.reached_goal {
                    100.0 * (p.force - f) / f
                } else {
                    f64::NAN
                },
                measured: r.force,
                peak: p.peak_force,
                overshoot_percent: if r.reached_goal {
                    (100.0 * (p.peak_force - f) / f).max(0.0)
                } else {
                    f64::NAN
                },
                time_to_contact: r.time_to_contact,
                time_to_force: r.time_to_force,
                detection_latency,
                reached_goal: r.reached_goal,
                stalled: r.stalled,
                hold_reentries: None,
                steady_duty: None,
            });
            // The firmware opens for a set time (no position sensor): open again until the jaws
            // are clear of the object, so that every grasp starts from open (bounded).
            for _ in 0..20 {
                let mut h = g.release()?;
                h.wait(Duration::from_secs(120))?;
                if server.plant().gap >= MIN_OPEN {
                    break;
                }
            }
            // Let the jaws come to rest: a grasp started while they still coast open reverses
            // the gear through its backlash, and the film's spike can be taken for contact
            // (seen as a negative detection latency when this pause is left out).
            std::thread::sleep(HOLD);
        }
        drop(g);
        server.shutdown();
    }
    Ok(rows)
}

/// The apparatus's uncertain parameters drawn by [`monte_carlo`]: those of
/// `piezogrip_tune::apparatus::sample_apparatus` (the robust tuner's): the backlash, the gear's
/// Coulomb and break-away friction (together) and the object's three contact parameters, each
/// scaled by its own `1 + spread·u`, `u` uniform in [−1, 1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MonteCarlo {
    /// Relative spread, in [0, 0.9].
    pub spread: f64,
    /// Apparatus drawn, 1 to 10,000.
    pub draws: usize,
    /// Seed of the draws (draw `i`'s plant noise is seeded `seed + i`).
    pub seed: u64,
}

/// One force over a Monte Carlo ensemble: the median and the worst of each measure. Draws
/// whose grasp did not reach its goal are counted in `failed` and left out of the statistics
/// (a failure is never averaged into a number).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// Requested force, N.
    pub requested: f64,
    /// Draws run.
    pub draws: usize,
    /// Draws that did not reach the goal (stalled, timed out or faulted).
    pub failed: usize,
    /// Draws whose steady force is within 2 % of the request.
    pub within_2_percent: usize,
    /// Median of |steady error|, % of the request.
    pub median_error_percent: f64,
    /// The steady error of largest magnitude, % (signed).
    pub worst_error_percent: f64,
    /// Median overshoot, %.
    pub median_overshoot_percent: f64,
    /// Largest overshoot, %.
    pub worst_overshoot_percent: f64,
    /// Median time to contact, s.
    pub median_time_to_contact: f64,
    /// Longest time to contact, s.
    pub worst_time_to_contact: f64,
    /// Median time to force, s.
    pub median_time_to_force: f64,
    /// Longest time to force, s.
    pub worst_time_to_force: f64,
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Summarises the rows of one requested force.
pub fn summarize(requested: f64, rows: &[Row]) -> Summary {
    let ok: Vec<&Row> = rows
        .iter()
        .filter(|r| r.reached_goal && r.achieved.is_finite())
        .collect();
    let pick = |f: &dyn Fn(&Row) -> Option<f64>| -> Vec<f64> {
        ok.iter()
            .filter_map(|r| f(r))
            .filter(|v| v.is_finite())
            .collect()
    };
    let mut err = pick(&|r| Some(r.error_percent.abs()));
    let worst_error_percent = ok
        .iter()
        .map(|r| r.error_percent)
        .max_by(|a, b| a.abs().total_cmp(&b.abs()))
        .unwrap_or(f64::NAN);
    let mut os = pick(&|r| Some(r.overshoot_percent));
    let mut tc = pick(&|r| r.time_to_contact);
    let mut tf = pick(&|r| r.time_to_force);
    let max = |v: &[f64]| v.iter().copied().fold(f64::NAN, f64::max);
    Summary {
        requested,
        draws: rows.len(),
        failed: rows.len() - ok.len(),
        within_2_percent: ok.iter().filter(|r| r.error_percent.abs() <= 2.0).count(),
        median_error_percent: median(&mut err),
        worst_error_percent,
        median_overshoot_percent: median(&mut os),
        worst_overshoot_percent: max(&os),
        median_time_to_contact: median(&mut tc),
        worst_time_to_contact: max(&tc),
        median_time_to_force: median(&mut tf),
        worst_time_to_force: max(&tf),
    }
}

/// Every force on every drawn apparatus ([`simulate`], in parallel): the rows (draw-major) and
/// one [`Summary`] per force, in the order of `forces`.
pub fn monte_carlo(
    apparatus: &Apparatus,
    forces: &[f64],
    mc: MonteCarlo,
    device: &DeviceConfig,
) -> Result<(Vec<Row>, Vec<Summary>), Error> {
    check_forces(forces)?;
    let apps = piezogrip_tune::apparatus::sample_apparatus(apparatus, mc.spread, mc.draws, mc.seed)
        .map_err(|e| Error::Draw(e.to_string()))?;
    let jobs: Vec<(u64, &Apparatus, f64)> = apps
        .iter()
        .enumerate()
        .flat_map(|(i, a)| forces.iter().map(move |&f| (i as u64, a, f)))
        .collect();
    let rows: Vec<Row> = jobs
        .into_par_iter()
        .map(|(i, a, f)| {
            simulate_on(a, f, mc.seed.wrapping_add(i), device).map(|r| Row {
                stiffness_factor: a.object.stiffness / apparatus.object.stiffness,
                ..r
            })
        })
        .collect::<Result<_, _>>()?;
    let summaries = forces
        .iter()
        .map(|&f| {
            let mine: Vec<Row> = rows.iter().filter(|r| r.requested == f).copied().collect();
            summarize(f, &mine)
        })
        .collect();
    Ok((rows, summaries))
}
