//! `piezogrip simulate`, `experiments` and `apparatus`: the simulated apparatus.

use crate::args::{
    ApparatusArgs, ControllerFlag, DigitalArgs, ExperimentsArgs, PowerStageFlag, SimulateArgs,
    finite,
};
use crate::cmd::reproduce::{claims_table, csv_claims};
use crate::error::{CliError, Result, failure, usage};
use crate::output::{Format, Sink, json};
use piezogrip_plant::reference::THESIS_STEP;
use piezogrip_plant::{Apparatus, PowerStageKind, Reference};
use piezogrip_plot::{Curve, LinePlot, Panel, RefLine};
use piezogrip_sim::{ControllerChoice, ScenarioOptions, run_scenario};
use std::path::Path;

/// Loads an apparatus file, or the default.
pub fn load_apparatus(path: Option<&Path>) -> Result<Apparatus> {
    match path {
        None => Ok(Apparatus::rhino_xr1()),
        Some(p) => load_apparatus_file("--apparatus", p),
    }
}

/// Loads the apparatus file `p` given with `flag`.
fn load_apparatus_file(flag: &str, p: &Path) -> Result<Apparatus> {
    let text = crate::input::read_text(flag, p, crate::input::MAX_SMALL_FILE)?;
    Apparatus::from_toml_str(&text).map_err(usage(format!("{flag} {}", p.display())))
}

/// A simulation error: bad options are usage errors; a divergence is a failure.
fn sim_error(e: piezogrip_sim::Error) -> CliError {
    match e {
        piezogrip_sim::Error::Diverged { .. } | piezogrip_sim::Error::Lti(_) => {
            CliError::Failure(anyhow::Error::new(e))
        }
        other => CliError::Usage(anyhow::Error::new(other)),
    }
}

/// `--sample-rate` checked in Hz against what the firmware accepts (its sample period between
/// `MIN_SAMPLE_PERIOD` and `MAX_SAMPLE_PERIOD`) and what the simulator can step (a period that
/// is a whole number of the apparatus's integration steps).
fn sample_rate(hz: f64, apparatus: &Apparatus) -> Result<f64> {
    use piezogrip_firmware::controller::{MAX_SAMPLE_PERIOD, MIN_SAMPLE_PERIOD};
    let hz = finite("--sample-rate", hz)?;
    let lo = 1.0 / f64::from(MAX_SAMPLE_PERIOD);
    let dt = apparatus.simulation.dt;
    let hi = (1.0 / f64::from(MIN_SAMPLE_PERIOD)).min(1.0 / dt);
    if !(lo..=hi).contains(&hz) {
        return Err(crate::error::usage_msg(format!(
            "--sample-rate {}: expected {} to {} Hz (the simulator steps every {} s)",
            crate::args::num(hz),
            crate::args::num(lo),
            crate::args::num(hi),
            crate::args::num(dt)
        )));
    }
    // The whole-number check is the apparatus's own (the simulator, the virtual gripper and
    // the PIL run use the same).
    if let Err(e) = apparatus.steps_per_sample(hz) {
        let why = match e {
            piezogrip_plant::Error::OutOfRange { allowed, .. } => allowed,
            other => other.to_string(),
        };
        return Err(crate::error::usage_msg(format!(
            "--sample-rate {}: expected {why}",
            crate::args::num(hz)
        )));
    }
    Ok(hz)
}

/// --sample-rate, else the gripper file's [controller] sample_rate, else 1 kHz.
fn default_sample_rate(a: &SimulateArgs) -> f64 {
    a.sample_rate
        .or(a.firmware.as_ref().map(|(hz, _)| *hz))
        .unwrap_or(1000.0)
}

fn grasp_cmd(a: SimulateArgs, apparatus: Apparatus) -> Result<()> {
    use piezogrip_firmware::units::Seconds;
    let hz = sample_rate(default_sample_rate(&a), &apparatus)?;
    let mut opts = piezogrip_sim::sil::GraspOptions {
        target: finite(
            "--target",
            a.target.unwrap_or(piezogrip_thesis::STEP_FORCE.1),
        )?,
        seed: a.noise.seed,
        ..Default::default()
    };
    opts.controller.law = a.loop_kind.kind();
    // The gripper file's firmware settings (filters, limits, the sequencer's tolerances,
    // integral action and timeouts) when one is given.
    if let Some((_, fw)) = &a.firmware {
        opts.controller = fw.controller;
        opts.approach_duty = fw.approach_duty;
        opts.sequencer = **fw;
    }
    opts.controller = opts.controller.at_sample_period(Seconds((1.0 / hz) as f32));
    let (k, l) = a.gains.resolve(a.loop_kind);
    opts.controller.gain = finite("--gain", k)? as f32;
    opts.controller.rate_gain = finite("--rate-gain", l)? as f32;
    if let Some(t) = a.t_end {
        opts.t_end = finite("--t-end", t)?;
    }
    if let Some(g) = a.gap {
        opts.gap = finite("--gap", g)?;
    }
    let g = piezogrip_sim::sil::grasp(&apparatus, &opts).map_err(sim_error)?;
    if let Some(path) = &a.plot.plot {
        let t = &g.trace.time;
        let mut fig = LinePlot::new("Grasp sequence on the simulated gripper", "Time (s)")
            .panel(
                Panel::new("Force (N)")
                    .trace(Curve::new("force", t.clone(), g.trace.force.clone()))
                    .setpoint(g.target, "target"),
            )
            .panel(Panel::new("Rate signal (V)").trace(Curve::new(
                "PVDF rate",
                t.clone(),
                g.trace.rate_signal.clone(),
            )));
        for tr in &g.transitions {
            fig = fig.x_marker(RefLine::new(tr.time, tr.state.clone()));
        }
        crate::cmd::show::plot_to(path, &fig.into(), a.output.force)?;
    }
    let text = match a.output.format {
        Format::Json => json(&g)?,
        Format::Csv => {
            let mut buf = Vec::new();
            g.trace
                .write_csv(&mut buf)
                .map_err(failure("cannot format the trace"))?;
            String::from_utf8(buf).map_err(failure("trace is not UTF-8"))?
        }
        Format::Text => {
            let mut s = format!("Grasp to {} N (firmware at {hz} Hz)\n", g.target);
            for tr in &g.transitions {
                s.push_str(&format!("  {:>9.4} s  {}\n", tr.time, tr.state));
            }
            let ms = |v: Option<f64>| v.map_or("—".into(), |x| format!("{:.3} ms", x * 1e3));
            s.push_str(&format!(
                "jaw touched the object at {}, contact declared at {} (latency {}), force then {}\n",
                g.contact_time.map_or("—".into(), |t| format!("{t:.5} s")),
                g.detected_time.map_or("—".into(), |t| format!("{t:.5} s")),
                ms(g.latency),
                g.force_at_detection.map_or("—".into(), |f| format!("{f:.4} N"))
            ));
            s.push_str(&format!(
                "reached_goal {}, stalled {}, fault {}, final state {}\n",
                g.reached_goal,
                g.stalled,
                g.fault.as_deref().unwrap_or("none"),
                g.final_state
            ));
            s
        }
    };
    Sink::new(a.output.out, a.output.force).emit(&text)
}

pub fn digital(a: DigitalArgs) -> Result<()> {
    let apparatus = a.apparatus.load()?;
    let rates: Vec<f64> = a
        .rates
        .split(',')
        .map(|r| {
            r.trim()
                .parse::<f64>()
                .map_err(|_| {
                    crate::error::usage_msg(format!("--rates '{}': '{r}' is not a number", a.rates))
                })
                .and_then(|v| finite("--rates", v))
        })
        .collect::<Result<_>>()?;
    let (gain, rate_gain) = a.gains.resolve(a.loop_kind);
    let gain = finite("--gain", gain)?;
    let rate_gain = finite("--rate-gain", rate_gain)?;
    let s = piezogrip_sim::sil::digital_sweep(
        &apparatus,
        &rates,
        a.loop_kind.into(),
        gain,
        rate_gain,
        a.noise.seed,
    )
    .map_err(sim_error)?;
    if let Some(path) = &a.plot.plot {
        let rs: Vec<f64> = s.rows.iter().map(|r| r.rate).collect();
        let rise: Vec<f64> = s
            .rows
            .iter()
            .map(|r| r.summary.rise_time.map_or(f64::NAN, |v| v * 1e3))
            .collect();
        let mut panel =
            Panel::new("Rise time (ms)").trace(Curve::new("digital PD (firmware)", rs, rise));
        if let Some(ra) = s.analog.rise_time {
            panel = panel.h_line(RefLine::new(ra * 1e3, "analog PD"));
        }
        let fig = LinePlot::new("Rise time against sample rate", "Sample rate (Hz)")
            .x_scale(piezogrip_plot::Scale::Log)
            .panel(panel);
        crate::cmd::show::plot_to(path, &fig.into(), a.output.force)?;
    }
    let text = match a.output.format {
        Format::Json => json(&s)?,
        Format::Csv => {
            let mut t = String::from("rate,rise_time,overshoot,peak_force,within\n");
            for r in &s.rows {
                t.push_str(&format!(
                    "{},{},{},{},{}\n",
                    r.rate,
                    r.summary.rise_time.map_or(String::new(), |v| v.to_string()),
                    r.summary.overshoot.map_or(String::new(), |v| v.to_string()),
                    r.summary.peak_force,
                    r.within
                ));
            }
            t
        }
        Format::Text => {
            let ms = |v: Option<f64>| v.map_or("—".into(), |x| format!("{:.2} ms", x * 1e3));
            let pc = |v: Option<f64>| v.map_or("—".into(), |x| format!("{x:.2} %"));
            let mut rows = vec![vec![
                "analog PD (continuous)".to_string(),
                ms(s.analog.rise_time),
                pc(s.analog.overshoot),
                format!("{:.3} N", s.analog.peak_force),
                String::new(),
            ]];
            for r in &s.rows {
                rows.push(vec![
                    format!("{} Hz", r.rate),
                    ms(r.summary.rise_time),
                    pc(r.summary.overshoot),
                    format!("{:.3} N", r.summary.peak_force),
                    if r.within {
                        "within 5 %".into()
                    } else {
                        String::new()
                    },
                ]);
            }
            let mut t = format!(
                "Force step {} → {} N on the simulated apparatus, {} law, K = {}, ℓ = {}\n",
                piezogrip_thesis::STEP_FORCE.0,
                piezogrip_thesis::STEP_FORCE.1,
                a.loop_kind.name(),
                gain,
                rate_gain
            );
            t.push_str(&crate::output::table(
                &["Controller", "Rise", "Overshoot", "Peak", ""],
                &rows,
            ));
            t.push_str(&match s.lowest_within {
                Some(r) => format!(
                    "lowest rate within 5 % of the analog PD (rise time and peak force): {r} Hz\n"
                ),
                None => "no rate is within 5 % of the analog PD\n".into(),
            });
            t
        }
    };
    Sink::new(a.output.out, a.output.force).emit(&text)
}

/// `simulate --scenario lift|pull`: the slip scenarios of §5.2.2 (see `piezogrip_sim::slip`).
fn slip_cmd(a: SimulateArgs, apparatus: Apparatus) -> Result<()> {
    use piezogrip_sim::slip::{SlipOptions, run_slip};
    let base = SlipOptions::default();
    let mass = finite("--mass", a.mass.unwrap_or(base.mass))?;
    let mu = finite("--friction", a.friction.unwrap_or(base.static_friction))?;
    let grip = finite("--target", a.target.unwrap_or(base.grip))?;
    let detection = a.slip_detection != Some(crate::args::OnOff::Off);
    let mut opts = if a.scenario == crate::args::ScenarioFlag::Pull {
        let rate = finite("--pull-rate", a.pull_rate.unwrap_or(2.0))?;
        if rate <= 0.0 {
            return Err(crate::error::usage_msg(format!(
                "--pull-rate {}: expected a rate > 0 N/s",
                crate::args::num(rate)
            )));
        }
        // The pull rises from 0.8 s to the end of the run (1.8 s).
        SlipOptions::pull(mass, mu, grip, rate, rate, detection, a.noise.seed)
    } else {
        SlipOptions::lift(mass, mu, grip, detection, a.noise.seed)
    };
    let (k, l) = a.gains.resolve(a.loop_kind);
    opts.controller.gain = finite("--gain", k)? as f32;
    opts.controller.rate_gain = finite("--rate-gain", l)? as f32;
    let run = run_slip(&apparatus, &opts, false).map_err(sim_error)?;
    let m = &run.summary;
    let text = match a.output.format {
        Format::Json | Format::Csv => json(m)?,
        Format::Text => {
            let ms = |v: Option<f64>| v.map_or("—".into(), |x| format!("{:.2} ms", x * 1e3));
            let at = |v: Option<f64>| v.map_or("never".into(), |x| format!("{x:.4} s"));
            let mut t = format!(
                "Scenario {} — object {} kg, μ_s {}, grip {} N, slip detection {}\n",
                a.scenario.name(),
                crate::args::num(m.mass),
                crate::args::num(m.static_friction),
                crate::args::num(m.grip),
                if m.detection { "on" } else { "off" }
            );
            t.push_str(&format!(
                "incipient slip        {}\n",
                at(m.incipient_onset)
            ));
            t.push_str(&format!("gross slip            {}\n", at(m.gross_onset)));
            t.push_str(&format!(
                "detected              {} (latency {} from gross onset, {} from incipient)\n",
                at(m.detector.and_then(|d| d.detected_at)),
                ms(m.latency_gross),
                ms(m.latency_incipient)
            ));
            t.push_str(&format!(
                "false alarms          {}\n",
                m.detector.map_or(0, |d| d.false_alarms)
            ));
            t.push_str(&format!(
                "slip distance         {}\n",
                m.slip_distance
                    .map_or("—".into(), |d| format!("{:.3} mm", d * 1e3))
            ));
            t.push_str(&format!(
                "least holding force   {}\n",
                m.least_holding_force
                    .map_or("—".into(), |f| format!("{f:.3} N"))
            ));
            t.push_str(&format!(
                "reflex                {} slip(s), {:.3} N extra\n",
                m.slip_count, m.extra_force
            ));
            t.push_str(&format!(
                "object                {}\n",
                if m.dropped { "DROPPED" } else { "held" }
            ));
            // The sequencer's last state: a reflex that raised the target to the supervisor's
            // force limit can end Faulted (motor off) with the object still held.
            t.push_str(&format!("sequencer ended       {}\n", m.final_state));
            t
        }
    };
    Sink::new(a.output.out, a.output.force).emit(&text)
}

/// Refuses a run whose trace or duration would be out of proportion (see [`crate::cost`]).
fn check_cost(a: &SimulateArgs, apparatus: &Apparatus) -> Result<()> {
    let Some(t) = a.t_end else {
        return Ok(()); // the scenarios' own durations are seconds long
    };
    let t = finite("--t-end", t)?;
    if t <= 0.0 {
        return Err(crate::error::usage_msg(format!(
            "--t-end {}: expected a duration > 0 s",
            crate::args::num(t)
        )));
    }
    // dc-response: --t-end is the dwell per level, both directions.
    let total = match a.scenario.scenario() {
        Some(piezogrip_sim::Scenario::DcResponse) => {
            t * 2.0 * piezogrip_sim::scenarios::dc_levels().len() as f64
        }
        _ => t,
    };
    let s = &apparatus.simulation;
    crate::cost::check(
        &format!(
            "simulate --t-end {} ({} s of apparatus time at dt = {} s)",
            crate::args::num(t),
            crate::args::num(total),
            crate::args::num(s.dt)
        ),
        crate::cost::simulation(total, s.dt, s.record_interval),
        a.allow_large,
    )
}

/// Refuses a flag the chosen scenario would silently ignore.
fn check_scenario_flags(a: &SimulateArgs) -> Result<()> {
    use crate::args::ScenarioFlag as S;
    let given: [(&str, bool, &[S]); 12] = [
        ("--volts", a.volts.is_some(), &[S::OpenLoopStep]),
        ("--gap", a.gap.is_some(), &[S::Impact, S::Grasp]),
        ("--setpoint", a.setpoint.is_some(), &[S::Impact]),
        ("--reference", a.reference.is_some(), &[S::ForceStep]),
        ("--ramp", a.ramp.is_some(), &[S::ForceStep]),
        (
            "--target",
            a.target.is_some(),
            &[S::Grasp, S::Lift, S::Pull],
        ),
        ("--mass", a.mass.is_some(), &[S::Lift, S::Pull]),
        ("--friction", a.friction.is_some(), &[S::Lift, S::Pull]),
        (
            "--slip-detection",
            a.slip_detection.is_some(),
            &[S::Lift, S::Pull],
        ),
        ("--pull-rate", a.pull_rate.is_some(), &[S::Pull]),
        (
            "--power-stage",
            a.power_stage.is_some(),
            &[S::DcResponse, S::OpenLoopStep, S::ForceStep, S::Impact],
        ),
        (
            "--controller",
            a.controller.is_some(),
            &[S::OpenLoopStep, S::ForceStep, S::Impact],
        ),
    ];
    for (flag, present, wants) in given {
        if present && !wants.contains(&a.scenario) {
            let names: Vec<&str> = wants.iter().map(|w| w.name()).collect();
            return Err(crate::error::usage_msg(format!(
                "{flag} applies to --scenario {} only, not {}",
                names.join(" or "),
                a.scenario.name()
            )));
        }
    }
    Ok(())
}

pub fn simulate(a: SimulateArgs) -> Result<()> {
    let apparatus = a.apparatus.load()?;
    check_scenario_flags(&a)?;
    check_cost(&a, &apparatus)?;
    let Some(scenario) = a.scenario.scenario() else {
        return match a.scenario {
            crate::args::ScenarioFlag::Lift | crate::args::ScenarioFlag::Pull => {
                slip_cmd(a, apparatus)
            }
            _ => grasp_cmd(a, apparatus),
        };
    };
    let opt = |flag: &str, v: Option<f64>| -> Result<Option<f64>> {
        v.map(|x| finite(flag, x)).transpose()
    };
    let controller = match a.controller.unwrap_or(ControllerFlag::Analog) {
        ControllerFlag::Analog => ControllerChoice::Analog {
            law: a.loop_kind.into(),
        },
        ControllerFlag::Digital => {
            let hz = sample_rate(default_sample_rate(&a), &apparatus)?;
            ControllerChoice::Firmware {
                law: a.loop_kind.into(),
                sample_period: 1.0 / hz,
            }
        }
    };
    let v = apparatus.adder_volts_per_newton();
    let reference = match (&a.reference, a.ramp) {
        (Some(path), _) => {
            let flag = format!("--reference {}", path.display());
            let text = crate::input::read_text("--reference", path, crate::input::MAX_RECORD_FILE)?;
            Some(Reference::from_csv_scaled(&text, v).map_err(usage(flag))?)
        }
        (None, Some(rate)) => {
            let rate = finite("--ramp", rate)?;
            if rate <= 0.0 {
                return Err(crate::error::usage_msg(format!(
                    "--ramp {rate}: expected a rate > 0 N/s"
                )));
            }
            Some(Reference::Ramp {
                time: piezogrip_sim::scenarios::FORCE_STEP_TIME,
                initial: THESIS_STEP.0,
                slope: rate * v,
                last: THESIS_STEP.1,
            })
        }
        (None, None) => None,
    };
    let options = ScenarioOptions {
        gain: opt("--gain", a.gains.or_gripper(a.loop_kind).0)?,
        rate_gain: opt("--rate-gain", a.gains.or_gripper(a.loop_kind).1)?,
        power_stage: a.power_stage.map(|p| match p {
            PowerStageFlag::Pwm => PowerStageKind::Pwm,
            PowerStageFlag::Linear => PowerStageKind::Linear,
        }),
        t_end: opt("--t-end", a.t_end)?,
        seed: a.noise.seed,
        voltage: opt("--volts", a.volts)?,
        gap: opt("--gap", a.gap)?,
        setpoint: opt("--setpoint", a.setpoint)?,
        reference,
        controller,
    };
    let out = run_scenario(&apparatus, scenario, &options).map_err(sim_error)?;
    if let Some(path) = &a.plot.plot {
        let t = &out.trace.time;
        let mut force =
            Panel::new("Force (N)").trace(Curve::new("force", t.clone(), out.trace.force.clone()));
        if out.summary.setpoint.is_some_and(|s| s > 0.0) {
            force = force.setpoint(out.summary.setpoint.unwrap_or(0.0), "setpoint");
        }
        let mut fig = LinePlot::new(format!("Simulated {}", out.scenario), "Time (s)")
            .panel(force)
            .panel(Panel::new("Drive u (V)").trace(Curve::new(
                "control",
                t.clone(),
                out.trace.control.clone(),
            )))
            .panel(Panel::new("Motor current (A)").trace(Curve::new(
                "current",
                t.clone(),
                out.trace.motor_current.clone(),
            )));
        if let Some(tc) = out.first_contact_time {
            fig = fig.x_marker(RefLine::new(tc, "first contact"));
        }
        crate::cmd::show::plot_to(path, &fig.into(), a.output.force)?;
    }
    let text = match a.output.format {
        Format::Json => json(&out)?,
        Format::Csv => {
            let mut buf = Vec::new();
            out.trace
                .write_csv(&mut buf)
                .map_err(failure("cannot format the trace"))?;
            String::from_utf8(buf).map_err(failure("trace is not UTF-8"))?
        }
        Format::Text => summary_text(
            &format!(
                "Scenario {} — power stage {}, controller {}\n",
                out.scenario, out.power_stage, out.controller
            ),
            &out.summary,
            out.dc_curve.as_ref().map(|dc| dc.dead_zone),
            out.trace.len(),
        ),
    };
    Sink::new(a.output.out, a.output.force).emit(&text)
}

/// The text summary of a run, shared by `simulate` and `pil`: `header` (its first line), the
/// summary's rows (a run that has not settled says so instead of a final force), the DC curve's
/// dead zone (V) when there is one, and the trace's row count.
pub(crate) fn summary_text(
    header: &str,
    s: &piezogrip_sim::Summary,
    dead_zone: Option<f64>,
    rows: usize,
) -> String {
    let f = |v: Option<f64>, scale: f64, unit: &str| {
        v.map_or("—".into(), |x| format!("{:.4} {unit}", x * scale))
    };
    let mut t = header.to_string();
    t.push_str(&format!("setpoint          {}\n", f(s.setpoint, 1.0, "N")));
    t.push_str(&format!(
        "peak force        {}\n",
        f(Some(s.peak_force), 1.0, "N")
    ));
    let status = |s: &piezogrip_sim::Summary| -> Option<String> {
        use piezogrip_sim::summary::Status;
        match s.status {
            Status::Settled => None,
            Status::NoContact => Some("no contact (the force never exceeded 20 mN)".into()),
            Status::NotApplicable => Some("not applicable (no force step)".into()),
            Status::NotSettled => Some(match s.oscillation {
                Some(o) => {
                    let kind = if o.growth > 1.1 {
                        "growing oscillation"
                    } else {
                        "limit cycle"
                    };
                    let at = o
                        .frequency
                        .map_or(String::new(), |hz| format!(" at {hz:.1} Hz"));
                    format!(
                        "not settled ({kind} {:.2} N p-p{at}, mean {:.4} N, over the last {:.2} s)",
                        o.peak_to_peak,
                        o.mean,
                        o.to - o.from
                    )
                }
                None => "not settled".into(),
            }),
        }
    };
    match status(s) {
        None => t.push_str(&format!(
            "final force       {}\n",
            f(Some(s.final_force), 1.0, "N")
        )),
        Some(why) => t.push_str(&format!("final force       {why}\n")),
    }
    t.push_str(&format!("overshoot         {}\n", f(s.overshoot, 1.0, "%")));
    t.push_str(&format!(
        "rise time         {}\n",
        f(s.rise_time, 1e3, "ms")
    ));
    t.push_str(&format!(
        "settling time     {}\n",
        f(s.settling_time, 1e3, "ms")
    ));
    t.push_str(&format!("impacts           {}\n", s.impacts));
    t.push_str(&format!("contact losses    {}\n", s.contact_losses));
    t.push_str(&format!(
        "max motor current {}\n",
        f(Some(s.max_motor_current), 1.0, "A")
    ));
    if let Some(dz) = dead_zone {
        t.push_str(&format!("dead zone         {dz:.3} V\n"));
    }
    t.push_str(&format!(
        "{} trace rows (--format csv for the trace)\n",
        rows
    ));
    t
}

pub fn experiments(a: ExperimentsArgs) -> Result<()> {
    let apparatus = a.apparatus.load()?;
    let groups = piezogrip_sim::EXPERIMENT_GROUPS;
    let pb = crate::cmd::show::progress(groups.len() as u64, "experiments");
    let claims = piezogrip_sim::experiments_with_progress(&apparatus, &|done| {
        pb.set_message(format!("experiments ({done} done)"));
        pb.inc(1);
    })
    .map_err(sim_error);
    pb.finish_and_clear();
    let claims = claims?;
    let text = match a.output.format {
        Format::Json => json(&claims)?,
        Format::Csv => csv_claims(&claims),
        Format::Text => {
            let mut s = String::from(
                "Thesis §4.2 (and §3.1's apparatus facts) beside the simulated apparatus\n\n",
            );
            s.push_str(&claims_table(&claims));
            s
        }
    };
    Sink::new(a.output.out, a.output.force).emit(&text)
}

pub fn apparatus(a: ApparatusArgs) -> Result<()> {
    match (&a.check, &a.gripper) {
        (Some(Some(path)), _) => {
            load_apparatus_file("--check", path)?;
            crate::output::stdout(&format!("{}: valid\n", path.display()))?;
            return Ok(());
        }
        // The file was read and checked whole (apparatus, model, controller) by --gripper.
        (Some(None), Some((path, _))) => {
            crate::output::stdout(&format!(
                "{}: valid ([apparatus], [model] and [controller])\n",
                path.display()
            ))?;
            return Ok(());
        }
        (Some(None), None) => {
            return Err(crate::error::usage_msg(
                "--check without a file checks the --gripper file: give --gripper FILE or \
                 --check FILE",
            ));
        }
        (None, _) => {}
    }
    let text = match &a.gripper {
        Some((_, apparatus)) => apparatus.to_toml_string(),
        None => Apparatus::rhino_xr1().to_toml_string(),
    };
    Sink::new(a.out, a.force).emit(&text)
}
