//! `piezogrip device`: command a gripper over its device link (`piezogrip-driver`) — grasp,
//! release, status, monitor, the JSON-lines GripperCommand interface (docs/gripper-command.md)
//! and the force-accuracy table.

use crate::args::{
    DeviceAccuracyArgs, DeviceArgs, DeviceCommand, DeviceGraspArgs, DeviceMonitorArgs,
    DeviceWaitArgs, finite,
};
use crate::cmd::simulate::load_apparatus;
use crate::error::{CliError, Result, failure, usage_msg};
use crate::output::{note, stdout, table};
use piezogrip_driver::{
    Endpoint, Error as DriverError, Feedback, GraspHandle, GraspResult, Gripper, Options,
};
use serde::{Deserialize, Serialize};
use std::io::{BufRead, IsTerminal, Write};
use std::sync::mpsc;
use std::time::{Duration, Instant};

fn driver_error(context: &'static str) -> impl FnOnce(DriverError) -> CliError {
    move |e| match e {
        DriverError::Endpoint { .. } | DriverError::InvalidArgument { .. } => {
            CliError::Usage(anyhow::Error::new(e))
        }
        other => CliError::Failure(anyhow::Error::new(other).context(context)),
    }
}

fn seconds(flag: &str, v: f64, max: f64) -> Result<Duration> {
    let v = finite(flag, v)?;
    if !(v > 0.0 && v <= max) {
        return Err(usage_msg(format!(
            "{flag} {v}: expected a time in (0, {max}] s"
        )));
    }
    Ok(Duration::from_secs_f64(v))
}

fn connect(a: &DeviceArgs) -> Result<Gripper> {
    let c = a.connect.as_deref().ok_or_else(|| {
        usage_msg("--connect: expected tcp:HOST:PORT or serial:PATH[@BAUD] for this command")
    })?;
    let endpoint = Endpoint::parse(c).map_err(|e| usage_msg(format!("--connect {c}: {e}")))?;
    let options = Options {
        timeout: seconds("--timeout", a.timeout, 3600.0)?,
        watchdog: a
            .watchdog
            .map(|w| seconds("--watchdog", w, 60.0))
            .transpose()?,
        ..Options::default()
    };
    Gripper::connect(&endpoint, options).map_err(driver_error("cannot reach the gripper"))
}

pub fn run(a: DeviceArgs) -> Result<()> {
    match &a.command {
        DeviceCommand::Accuracy(acc) => accuracy(&a, acc),
        DeviceCommand::Grasp(g) => grasp(&connect(&a)?, g),
        DeviceCommand::Release(w) => release(&connect(&a)?, w),
        DeviceCommand::Status => status(&connect(&a)?),
        DeviceCommand::Monitor(m) => monitor(&connect(&a)?, m),
        DeviceCommand::ServeJson => serve_json(&connect(&a)?),
    }
}

fn phase_name(f: &Feedback) -> String {
    f.phase.map_or("-".into(), |p| format!("{p:?}"))
}

/// Waits for the result with a progress line on stderr when it is a terminal.
fn wait(h: &mut GraspHandle, timeout: Duration) -> Result<GraspResult> {
    let tty = std::io::stderr().is_terminal();
    let mut last = Instant::now() - Duration::from_secs(1);
    let r = h.wait_with(timeout, |f| {
        if tty && last.elapsed() >= Duration::from_millis(50) {
            last = Instant::now();
            let gap = f.gap.map_or("-".into(), |g| format!("{:.2} mm", g * 1e3));
            eprint!(
                "\r{:<13} force {:>6.3} N  rate {:>8.2} N/s  gap {:>9}   ",
                phase_name(f),
                f.force,
                f.rate,
                gap
            );
            let _ = std::io::stderr().flush();
        }
    });
    if tty {
        eprintln!();
    }
    r.map_err(driver_error("waiting for the result"))
}

fn result_text(r: &GraspResult) -> String {
    let opt = |v: Option<f64>, scale: f64, unit: &str| {
        v.map_or("-".into(), |v| format!("{:.1} {unit}", v * scale))
    };
    format!(
        "reached_goal: {}\nstalled: {}\nrequested: {:.3} N\nforce: {:.3} N (measured)\ngap: {}\ntime to contact: {}\ntime to force: {}\nphase: {}\n",
        r.reached_goal,
        r.stalled,
        r.target,
        r.force,
        r.gap
            .map_or("- (not measured)".into(), |g| format!("{:.3} mm", g * 1e3)),
        opt(r.time_to_contact, 1e3, "ms"),
        opt(r.time_to_force, 1e3, "ms"),
        r.phase.map_or("-".into(), |p| format!("{p:?}"))
    )
}

fn grasp(g: &Gripper, a: &DeviceGraspArgs) -> Result<()> {
    let force = finite("--force", a.force)?;
    let width = finite("--width", a.width)?;
    let speed = finite("--speed", a.speed)?;
    let timeout = seconds("--result-timeout", a.wait.result_timeout, 3600.0)?;
    if a.reset {
        g.reset_fault().map_err(driver_error("reset"))?;
    }
    let mut h = g
        .grasp(width, force, speed)
        .map_err(driver_error("grasp"))?;
    let r = wait(&mut h, timeout)?;
    stdout(&result_text(&r))?;
    if r.reached_goal {
        Ok(())
    } else {
        Err(CliError::Failure(anyhow::anyhow!(
            "the grasp did not reach {force} N (stalled: {}, force {:.3} N)",
            r.stalled,
            r.force
        )))
    }
}

fn release(g: &Gripper, a: &DeviceWaitArgs) -> Result<()> {
    let timeout = seconds("--result-timeout", a.result_timeout, 3600.0)?;
    let mut h = g.release().map_err(driver_error("release"))?;
    let r = wait(&mut h, timeout)?;
    stdout(&format!(
        "phase: {}\n",
        r.phase.map_or("-".into(), |p| format!("{p:?}"))
    ))
}

fn status(g: &Gripper) -> Result<()> {
    let s = g.status().map_err(driver_error("status"))?;
    let fault = s.fault.map_or("none".into(), |c| {
        format!(
            "{c} ({})",
            piezogrip_firmware::Fault::from_code(c).map_or("unknown", |f| f.description())
        )
    });
    stdout(&format!(
        "phase: {}\nforce: {:.3} N\ntarget: {:.3} N\nreached_goal: {}\nstalled: {}\nfault: {fault}\nlink_lost: {}\ngap: {}\ndevice time: {:.3} s\ntransitions: {}\n",
        s.phase.map_or("-".into(), |p| format!("{p:?}")),
        s.force,
        s.target,
        s.reached_goal,
        s.stalled,
        s.link_lost,
        s.gap
            .map_or("- (not measured)".into(), |g| format!("{:.3} mm", g * 1e3)),
        s.now_us as f64 * 1e-6,
        s.transitions
    ))
}

fn monitor(g: &Gripper, a: &DeviceMonitorArgs) -> Result<()> {
    if a.every == 0 {
        return Err(usage_msg("--every 0: expected at least 1 sample"));
    }
    let duration = a
        .duration
        .map(|d| seconds("--duration", d, 1e6))
        .transpose()?;
    let rx = g.telemetry(a.every).map_err(driver_error("telemetry"))?;
    let out = std::io::stdout();
    let mut out = std::io::BufWriter::new(out.lock());
    let io = |e: std::io::Error| failure("standard output")(e);
    if a.csv {
        writeln!(out, "time_s,force_n,rate_n_per_s,duty,close,phase,fault").map_err(io)?;
    }
    let start = Instant::now();
    loop {
        if duration.is_some_and(|d| start.elapsed() >= d) {
            break;
        }
        let t = match rx.recv_timeout(Duration::from_secs(1)) {
            Ok(t) => t,
            Err(mpsc::RecvTimeoutError::Timeout) => {
                // No telemetry for a second: ask, so that a dead link is an error.
                g.status().map_err(driver_error("monitor"))?;
                continue;
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(CliError::Failure(anyhow::anyhow!(
                    "monitor: the link closed"
                )));
            }
        };
        let phase = t.phase.map_or("-".into(), |p| format!("{p:?}"));
        let fault = t.fault.map_or(String::new(), |c| c.to_string());
        let rate = piezogrip_driver::rate_newtons_per_second(t.rate);
        if a.csv {
            writeln!(
                out,
                "{:.6},{:.5},{:.3},{:.4},{},{phase},{fault}",
                t.now_us as f64 * 1e-6,
                t.force,
                rate,
                t.duty,
                t.close
            )
        } else {
            writeln!(
                out,
                "t {:>10.4} s  force {:>7.4} N  rate {:>9.3} N/s  duty {:.3} {}  {phase} {fault}",
                t.now_us as f64 * 1e-6,
                t.force,
                rate,
                t.duty,
                if t.close { "close" } else { "open" }
            )
        }
        .map_err(io)?;
    }
    out.flush().map_err(io)?;
    Ok(())
}

// ---- JSON lines: GripperCommand ----------------------------------------------------------

/// `control_msgs/msg/GripperCommand`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CommandMsg {
    /// Gap, m.
    #[serde(default)]
    position: f64,
    /// N; > 0 grasps with this force, 0 opens.
    max_effort: f64,
}

/// `GripperCommand.Goal`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GoalMsg {
    command: CommandMsg,
}

/// One input line.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Input {
    /// The goal's id (echoed on every line about it).
    #[serde(default)]
    id: Option<String>,
    #[serde(default)]
    goal: Option<GoalMsg>,
    /// Cancel the goal with this id.
    #[serde(default)]
    cancel: Option<String>,
    /// Approach duty in (0, 1] (not in the ROS message; ParallelGripperCommand's velocity).
    #[serde(default)]
    speed: Option<f64>,
}

/// `GripperCommand.Feedback` / `.Result` (the same four fields).
#[derive(Debug, Serialize)]
struct StateMsg {
    /// Gap, m (null: not measured).
    position: Option<f64>,
    /// MEASURED force, N.
    effort: f64,
    stalled: bool,
    reached_goal: bool,
}

#[derive(Debug, Default, Serialize)]
struct Output<'a> {
    #[serde(skip_serializing_if = "Option::is_none")]
    id: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    accepted: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    feedback: Option<StateMsg>,
    #[serde(skip_serializing_if = "Option::is_none")]
    result: Option<StateMsg>,
    /// succeeded | aborted | canceled (the action's terminal status).
    #[serde(skip_serializing_if = "Option::is_none")]
    status: Option<&'static str>,
    /// Force rate from the film, N/s (feedback).
    #[serde(skip_serializing_if = "Option::is_none")]
    rate: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    phase: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    time_to_contact: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    time_to_force: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    error: Option<String>,
}

fn emit(out: &mut impl Write, o: &Output<'_>) -> Result<()> {
    let line = serde_json::to_string(o).map_err(failure("json"))?;
    writeln!(out, "{line}")
        .and_then(|()| out.flush())
        .map_err(failure("standard output"))
}

fn result_msg(r: &GraspResult) -> StateMsg {
    StateMsg {
        position: r.gap,
        effort: r.force,
        stalled: r.stalled,
        reached_goal: r.reached_goal,
    }
}

/// Feedback lines while a goal runs, at most this often.
const FEEDBACK_PERIOD: Duration = Duration::from_millis(20);

fn serve_json(g: &Gripper) -> Result<()> {
    let (tx, rx) = mpsc::channel::<std::io::Result<String>>();
    std::thread::spawn(move || {
        let stdin = std::io::stdin();
        for line in stdin.lock().lines() {
            let end = line.is_err();
            if tx.send(line).is_err() || end {
                break;
            }
        }
    });
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let mut goal: Option<(String, GraspHandle, Instant)> = None;
    let mut n = 0usize;
    let mut input_open = true;
    loop {
        if !input_open && goal.is_none() {
            return Ok(());
        }
        let msg = match rx.recv_timeout(FEEDBACK_PERIOD) {
            Ok(Ok(line)) => Some(line),
            Ok(Err(e)) => return Err(failure("standard input")(e)),
            Err(mpsc::RecvTimeoutError::Timeout) => None,
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                input_open = false;
                None
            }
        };
        if let Some(line) = msg {
            n += 1;
            if line.trim().is_empty() {
                continue;
            }
            match serde_json::from_str::<Input>(&line) {
                Err(e) => emit(
                    &mut out,
                    &Output {
                        error: Some(format!("line {n}: {e}")),
                        ..Output::default()
                    },
                )?,
                Ok(inp) => handle_input(g, &mut out, &mut goal, inp, n)?,
            }
        }
        // Progress of the active goal.
        let mut finished = None;
        if let Some((id, h, last)) = goal.as_mut() {
            match h.poll() {
                Ok(Some(r)) => finished = Some(Ok(r)),
                Ok(None) => {
                    if last.elapsed() >= FEEDBACK_PERIOD {
                        *last = Instant::now();
                        // The poll is also the heartbeat.
                        let st = g.status();
                        let f = h.feedback();
                        match st {
                            Ok(st) => emit(
                                &mut out,
                                &Output {
                                    id: Some(id),
                                    feedback: Some(StateMsg {
                                        position: f.gap,
                                        effort: f.force,
                                        stalled: st.stalled,
                                        reached_goal: st.reached_goal,
                                    }),
                                    rate: f.rate.is_finite().then_some(f.rate),
                                    phase: Some(phase_name(&f)),
                                    ..Output::default()
                                },
                            )?,
                            Err(e) => finished = Some(Err(e)),
                        }
                    }
                }
                Err(e) => finished = Some(Err(e)),
            }
        }
        if let Some(r) = finished
            && let Some((id, _, _)) = goal.take()
        {
            match r {
                Ok(r) => emit(
                    &mut out,
                    &Output {
                        id: Some(&id),
                        result: Some(result_msg(&r)),
                        status: Some(if r.reached_goal || r.target == 0.0 {
                            "succeeded"
                        } else {
                            "aborted"
                        }),
                        phase: r.phase.map(|p| format!("{p:?}")),
                        time_to_contact: r.time_to_contact,
                        time_to_force: r.time_to_force,
                        ..Output::default()
                    },
                )?,
                Err(e) => {
                    emit(
                        &mut out,
                        &Output {
                            id: Some(&id),
                            status: Some("aborted"),
                            error: Some(e.to_string()),
                            ..Output::default()
                        },
                    )?;
                    if matches!(e, DriverError::Closed(_)) {
                        return Err(driver_error("serve-json")(e));
                    }
                }
            }
        }
    }
}

fn handle_input(
    g: &Gripper,
    out: &mut impl Write,
    goal: &mut Option<(String, GraspHandle, Instant)>,
    inp: Input,
    n: usize,
) -> Result<()> {
    let id = inp.id.clone().unwrap_or_else(|| format!("line-{n}"));
    if let Some(c) = inp.cancel {
        return match goal.take() {
            Some((gid, h, _)) if gid == c => {
                let r = h.cancel(g);
                match r {
                    Ok(r) => emit(
                        out,
                        &Output {
                            id: Some(&gid),
                            result: Some(result_msg(&r)),
                            status: Some("canceled"),
                            phase: r.phase.map(|p| format!("{p:?}")),
                            ..Output::default()
                        },
                    ),
                    Err(e) => emit(
                        out,
                        &Output {
                            id: Some(&gid),
                            error: Some(e.to_string()),
                            ..Output::default()
                        },
                    ),
                }
            }
            other => {
                *goal = other;
                emit(
                    out,
                    &Output {
                        id: Some(&c),
                        error: Some(format!("line {n}: no active goal {c:?} to cancel")),
                        ..Output::default()
                    },
                )
            }
        };
    }
    let Some(gm) = inp.goal else {
        return emit(
            out,
            &Output {
                id: Some(&id),
                error: Some(format!("line {n}: expected a \"goal\" or a \"cancel\"")),
                ..Output::default()
            },
        );
    };
    let reject = |out: &mut _, why: String| {
        emit(
            out,
            &Output {
                id: Some(&id),
                accepted: Some(false),
                error: Some(why),
                ..Output::default()
            },
        )
    };
    if goal.is_some() {
        return reject(
            out,
            format!("line {n}: a goal is active; cancel it or wait for its result"),
        );
    }
    let effort = gm.command.max_effort;
    let started = if !effort.is_finite() || effort < 0.0 {
        Err(DriverError::InvalidArgument {
            name: "max_effort",
            value: effort,
            expected: "0 (open) or a force in (0, 25] N",
        })
    } else if effort == 0.0 {
        g.release()
    } else {
        g.grasp(gm.command.position, effort, inp.speed.unwrap_or(0.3))
    };
    match started {
        Ok(h) => {
            emit(
                out,
                &Output {
                    id: Some(&id),
                    accepted: Some(true),
                    ..Output::default()
                },
            )?;
            *goal = Some((id, h, Instant::now()));
            Ok(())
        }
        Err(e) => reject(out, e.to_string()),
    }
}

// ---- accuracy ---------------------------------------------------------------------------

fn list(flag: &str, s: &str) -> Result<Vec<f64>> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| {
            x.trim()
                .parse::<f64>()
                .map_err(|_| usage_msg(format!("{flag} {s}: {x:?} is not a number")))
                .and_then(|v| finite(flag, v))
        })
        .collect::<Result<_>>()?;
    if v.is_empty() || v.len() > 100 {
        return Err(usage_msg(format!("{flag} {s}: expected 1 to 100 values")));
    }
    Ok(v)
}

fn accuracy(d: &DeviceArgs, a: &DeviceAccuracyArgs) -> Result<()> {
    let forces = list("--forces", &a.forces)?;
    for &f in &forces {
        if !(f > 0.0 && f <= 25.0) {
            return Err(usage_msg(format!("--forces: {f} N is not in (0, 25] N")));
        }
    }
    if let Some(n) = a.monte_carlo {
        if d.connect.is_some() {
            return Err(usage_msg(
                "--monte-carlo draws simulated apparatus in-process; it cannot run on --connect's device",
            ));
        }
        return monte_carlo(a, &forces, n);
    }
    let rows = if d.connect.is_some() {
        if a.stiffness != "0.5,1,2" {
            note(
                "note: --stiffness applies to in-process virtual grippers only; the device's object is what it grasps",
            );
        }
        device_accuracy(&connect(d)?, &forces)?
    } else {
        let factors = list("--stiffness", &a.stiffness)?;
        let apparatus = load_apparatus(a.apparatus.path.as_deref())?;
        // In simulated time, device and plant in lock step (the virtual gripper without its
        // socket): the hold settles for `SETTLE` of the plant's clock before the plant's force
        // is read, whatever the host's load.
        piezogrip_virtual::accuracy::simulate_table(
            &apparatus,
            &forces,
            &factors,
            a.seed,
            &device_config(a),
        )
        .map_err(failure("accuracy"))?
    };
    let opt = |v: Option<f64>, s: f64, p: usize| v.map_or("-".into(), |v| format!("{:.p$}", v * s));
    let headers = [
        "stiffness N/m",
        "requested N",
        "achieved N",
        "error %",
        "measured N",
        "peak N",
        "overshoot %",
        "t contact ms",
        "t force ms",
        "detect ms",
        "reached",
        "stalled",
    ];
    let cells: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                if r.stiffness.is_finite() {
                    format!("{:.0}", r.stiffness)
                } else {
                    "-".into()
                },
                format!("{:.3}", r.requested),
                if r.achieved.is_finite() {
                    format!("{:.4}", r.achieved)
                } else {
                    "-".into()
                },
                if r.error_percent.is_finite() {
                    format!("{:+.2}", r.error_percent)
                } else {
                    "-".into()
                },
                format!("{:.4}", r.measured),
                if r.peak.is_finite() {
                    format!("{:.4}", r.peak)
                } else {
                    "-".into()
                },
                if r.overshoot_percent.is_finite() {
                    format!("{:.2}", r.overshoot_percent)
                } else {
                    "-".into()
                },
                opt(r.time_to_contact, 1e3, 1),
                opt(r.time_to_force, 1e3, 1),
                opt(r.detection_latency, 1e3, 2),
                r.reached_goal.to_string(),
                r.stalled.to_string(),
            ]
        })
        .collect();
    stdout(&table(&headers, &cells))?;
    if let Some(path) = &a.csv {
        let mut w = String::from(
            "stiffness_n_per_m,requested_n,achieved_n,error_percent,measured_n,peak_n,overshoot_percent,time_to_contact_s,time_to_force_s,detection_latency_s,reached_goal,stalled\n",
        );
        // A value that is not available (not measured, or a goal not reached) is an empty field.
        let o = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v}"));
        let n = |v: f64| o(v.is_finite().then_some(v));
        for r in &rows {
            w.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{},{}\n",
                n(r.stiffness),
                r.requested,
                n(r.achieved),
                n(r.error_percent),
                n(r.measured),
                n(r.peak),
                n(r.overshoot_percent),
                o(r.time_to_contact),
                o(r.time_to_force),
                o(r.detection_latency),
                r.reached_goal,
                r.stalled
            ));
        }
        crate::output::write_atomic(path, w.as_bytes(), a.force)?;
    }
    if let Some(path) = &a.plot {
        crate::cmd::show::plot_to(path, &piezogrip_report::accuracy::figure(&rows), a.force)?;
    }
    Ok(())
}

/// Simulated seconds of one grasp of the Monte Carlo, an upper estimate: the approach from
/// 8 mm at duty 0.3 (0.7 s on the default gripper, 1.4 s on the slowest drawn), the force
/// (≤ 2 s, the firmware's force timeout) and the settle ([`SETTLE`]).
///
/// [`SETTLE`]: piezogrip_virtual::accuracy::SETTLE
const MONTE_CARLO_GRASP_SECONDS: f64 = 1.5 + 2.0 + piezogrip_virtual::accuracy::SETTLE;

/// Plant steps per simulated second (dt = 20 µs), doubled for the firmware's sample, the
/// device's dispatch and the bookkeeping: the estimate's unit. Measured: 20 draws × 8 forces
/// in 3.1 s on 2 loaded cores (0.039 s of CPU per grasp of ~3.7 simulated s), against the
/// estimate's 0.06 s.
const MONTE_CARLO_STEPS_PER_SECOND: f64 = 2.0 * 50_000.0;

/// The in-process virtual device: the --gripper file's firmware configuration, or the defaults.
fn device_config(a: &DeviceAccuracyArgs) -> piezogrip_virtual::accuracy::DeviceConfig {
    a.firmware
        .as_ref()
        .map_or_else(Default::default, |(hz, config)| {
            piezogrip_virtual::accuracy::DeviceConfig::from_firmware_config(*hz, config)
        })
}

fn monte_carlo(a: &DeviceAccuracyArgs, forces: &[f64], draws: usize) -> Result<()> {
    if !(1..=10_000).contains(&draws) {
        return Err(usage_msg(format!(
            "--monte-carlo {draws}: expected 1 to 10,000 draws"
        )));
    }
    if !(a.spread.is_finite() && (0.0..=90.0).contains(&a.spread)) {
        return Err(usage_msg(format!(
            "--spread {}: expected a percentage in [0, 90]",
            a.spread
        )));
    }
    let grasps = (draws * forces.len()) as f64;
    let threads = std::thread::available_parallelism().map_or(1.0, |n| n.get() as f64);
    crate::cost::check(
        &format!(
            "device accuracy --monte-carlo {draws} with {} forces ({} simulated grasps)",
            forces.len(),
            crate::args::num(grasps)
        ),
        crate::cost::Cost {
            bytes: grasps * 400.0,
            seconds: grasps
                * MONTE_CARLO_GRASP_SECONDS
                * MONTE_CARLO_STEPS_PER_SECOND
                * crate::cost::SIM_STEP_SECONDS
                / threads,
        },
        a.allow_large,
    )?;
    let apparatus = load_apparatus(a.apparatus.path.as_deref())?;
    let mc = piezogrip_virtual::accuracy::MonteCarlo {
        spread: a.spread / 100.0,
        draws,
        seed: a.seed,
    };
    let (rows, sums) =
        piezogrip_virtual::accuracy::monte_carlo(&apparatus, forces, mc, &device_config(a))
            .map_err(failure("accuracy"))?;
    let t = piezogrip_report::accuracy::summary_table(&mc, &sums);
    stdout(&format!(
        "{}\n{}",
        t.caption,
        table(
            &t.headers.iter().map(String::as_str).collect::<Vec<_>>(),
            &t.rows,
        )
    ))?;
    if let Some(path) = &a.csv {
        let mut w = String::from(
            "requested_n,draws,failed,within_2_percent,median_error_percent,worst_error_percent,median_overshoot_percent,worst_overshoot_percent,median_time_to_contact_s,worst_time_to_contact_s,median_time_to_force_s,worst_time_to_force_s\n",
        );
        for s in &sums {
            w.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{},{}\n",
                s.requested,
                s.draws,
                s.failed,
                s.within_2_percent,
                s.median_error_percent,
                s.worst_error_percent,
                s.median_overshoot_percent,
                s.worst_overshoot_percent,
                s.median_time_to_contact,
                s.worst_time_to_contact,
                s.median_time_to_force,
                s.worst_time_to_force
            ));
        }
        crate::output::write_atomic(path, w.as_bytes(), a.force)?;
    }
    if let Some(path) = &a.plot {
        crate::cmd::show::plot_to(path, &piezogrip_report::accuracy::figure(&rows), a.force)?;
    }
    Ok(())
}

/// The table on a connected device: the achieved force is the device's own measurement after
/// the hold settles (no independent plant to read), the stiffness unknown.
fn device_accuracy(g: &Gripper, forces: &[f64]) -> Result<Vec<piezogrip_virtual::accuracy::Row>> {
    let mut rows = Vec::new();
    for &f in forces {
        let mut h = g.grasp(0.0, f, 0.3).map_err(driver_error("grasp"))?;
        let r = h
            .wait(Duration::from_secs(120))
            .map_err(driver_error("grasp"))?;
        std::thread::sleep(piezogrip_virtual::accuracy::HOLD);
        let st = g.status().map_err(driver_error("status"))?;
        let achieved = f64::from(st.force);
        rows.push(piezogrip_virtual::accuracy::Row {
            stiffness_factor: f64::NAN,
            stiffness: f64::NAN,
            requested: f,
            achieved,
            error_percent: if r.reached_goal {
                100.0 * (achieved - f) / f
            } else {
                f64::NAN
            },
            measured: r.force,
            peak: f64::NAN,
            overshoot_percent: f64::NAN,
            time_to_contact: r.time_to_contact,
            time_to_force: r.time_to_force,
            detection_latency: None,
            reached_goal: r.reached_goal,
            stalled: r.stalled,
            hold_reentries: None,
            steady_duty: None,
        });
        let mut h = g.release().map_err(driver_error("release"))?;
        h.wait(Duration::from_secs(120))
            .map_err(driver_error("release"))?;
    }
    Ok(rows)
}
