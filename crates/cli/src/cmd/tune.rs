//! `piezogrip tune` and `piezogrip sweep`.

use crate::args::{
    ApparatusModelArgs, ModelFlag, ObjectiveFlag, SweepArgs, TestFlag, TuneArgs, finite, range2,
    range3,
};
use crate::error::{CliError, Result, usage, usage_msg};
use crate::output::{Format, Sink, json, write_atomic};
use piezogrip_tune::{
    ApparatusEval, Constraint, Distribution, Error as TuneError, GainBox, Linear, Metrics,
    Objective, Outcome, Problem, RobustOutcome, RobustProblem, Settings, Test, Uncertainty,
    sample_apparatus, sample_plants, search, sweep as run_sweep, tune_robust_over,
};
use serde_json::json;

/// The thesis's reference step at the adder: −10 → −60 mV (§2.4), 0.45 → 2.7 N at 22 mV/N.
const THESIS_STEP: f64 = 0.050;

fn problem(a: &TuneArgs) -> Result<Problem> {
    let (plant, rate_sensor) = a.models.models()?;
    let default_overshoot = match a.model {
        ModelFlag::Linear => 0.0,
        ModelFlag::Apparatus => 1.0,
    };
    let max_overshoot = match a.max_overshoot {
        Some(v) => finite("--max-overshoot", v)?,
        None => default_overshoot,
    };
    let mut constraints = vec![Constraint::MaxOvershoot(max_overshoot)];
    if a.monotonic {
        constraints.push(Constraint::Monotonic);
    }
    if let Some(g) = a.min_gain_margin {
        constraints.push(Constraint::MinGainMargin(finite("--min-gain-margin", g)?));
    }
    if let Some(p) = a.min_phase_margin {
        constraints.push(Constraint::MinPhaseMargin(finite("--min-phase-margin", p)?));
    }
    if let Some(v) = a.max_effort {
        constraints.push(Constraint::MaxEffort {
            volts: finite("--max-effort", v)?,
            step: THESIS_STEP,
        });
    }
    if let Some(f) = a.max_peak_force {
        constraints.push(Constraint::MaxPeakForce(finite("--max-peak-force", f)?));
    }
    let p = Problem {
        plant,
        rate_sensor,
        kind: a.loop_kind.into(),
        objective: match a.objective {
            ObjectiveFlag::Rise => Objective::RiseTime,
            ObjectiveFlag::Settling => Objective::SettlingTime,
            ObjectiveFlag::Iae => Objective::Iae,
        },
        constraints,
        bounds: {
            // The gripper's default box (shared with the dashboard's tuner); a flag replaces
            // its side.
            let (k, l) = a.loop_kind.gains(None, None);
            let default = GainBox::default_for(k, l);
            GainBox {
                gain: match &a.gain {
                    Some(s) => range2("--gain", s)?,
                    None => default.gain,
                },
                rate_gain: match &a.rate_gain {
                    Some(s) => range2("--rate-gain", s)?,
                    None => default.rate_gain,
                },
            }
        },
        step_info: Default::default(),
    };
    match a.model {
        ModelFlag::Linear => p.validate_linear(),
        ModelFlag::Apparatus => p.validate(),
    }
    .map_err(usage("invalid tuning problem"))?;
    Ok(p)
}

/// The apparatus evaluator the flags describe.
fn rig(p: &Problem, r: &ApparatusModelArgs, seed: u64) -> Result<ApparatusEval> {
    let app = r.apparatus.load()?;
    let (test, default_t) = match r.test {
        TestFlag::ForceStep => (Test::ForceStep, 2.0),
        TestFlag::Impact => (Test::Impact, 1.0),
    };
    let t_end = match r.run_time {
        Some(t) => finite("--run-time", t)?,
        None => default_t,
    };
    ApparatusEval::try_new(p, app, test, t_end, seed).map_err(usage("--model apparatus"))
}

/// A spinner counting evaluations on a terminal; nothing when piped.
fn counter(what: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    let pb = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new_spinner()
    } else {
        indicatif::ProgressBar::hidden()
    };
    pb.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {msg}: {pos} evaluations, {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
    );
    pb.set_message(what.to_string());
    pb
}

fn outcome_json(o: &Outcome) -> serde_json::Value {
    let constraints: serde_json::Map<String, serde_json::Value> = o
        .constraints
        .iter()
        .map(|c| {
            (
                c.name.clone(),
                json!({"value": c.value, "limit": c.limit, "active": c.active}),
            )
        })
        .collect();
    json!({
        "gain": o.best.gain,
        "rate_gain": o.best.rate_gain,
        "rise_time": o.best.rise_time,
        "settling_time": o.best.settling_time,
        "overshoot": o.best.overshoot,
        "iae": o.best.iae,
        "edges": edge_names(&o.edges),
        "constraints": constraints,
        "evaluations": o.evaluations,
    })
}

fn edge_names(edges: &[piezogrip_tune::BoxEdge]) -> Vec<&'static str> {
    edges.iter().map(|e| e.name()).collect()
}

/// A tune that found nothing, as JSON (docs/json.md): the message, the binding constraints and
/// the closest point with its edges.
fn error_json(e: &TuneError) -> serde_json::Value {
    match e {
        TuneError::Infeasible {
            closest,
            violated,
            binding,
            closest_edges,
        } => json!({
            "error": e.to_string(),
            "violated": violated,
            "binding": binding.iter().map(piezogrip_tune::Binding::report).collect::<Vec<_>>(),
            "closest": {
                "gain": closest.gain,
                "rate_gain": closest.rate_gain,
                "edges": edge_names(closest_edges),
            },
        }),
        other => json!({"error": other.to_string()}),
    }
}

fn infeasible(e: TuneError) -> CliError {
    match e {
        TuneError::Infeasible { .. } => CliError::Failure(anyhow::Error::new(e)),
        other => CliError::Usage(anyhow::Error::new(other)),
    }
}

fn dist_json(d: &Option<Distribution>) -> serde_json::Value {
    match d {
        Some(d) => json!({
            "min": d.min, "p05": d.p05, "median": d.median, "p95": d.p95, "max": d.max,
            "mean": d.mean, "count": d.count, "values": d.values,
        }),
        None => serde_json::Value::Null,
    }
}

fn robust_json(o: &RobustOutcome, u: &Uncertainty, confidence: f64) -> serde_json::Value {
    json!({
        "gain": o.gain,
        "rate_gain": o.rate_gain,
        "rise_time": o.nominal.rise_time,
        "settling_time": o.nominal.settling_time,
        "overshoot": o.nominal.overshoot,
        "success_rate": o.success_rate,
        "samples": u.samples,
        "spread": u.spread,
        "confidence": confidence,
        "seed": u.seed,
        "rise_time_distribution": dist_json(&o.rise_time),
        "overshoot_distribution": dist_json(&o.overshoot),
        "evaluations": o.evaluations,
    })
}

/// An ensemble member that counts its evaluations on a progress bar.
struct Ticking<'a, E> {
    member: E,
    bar: &'a indicatif::ProgressBar,
}

impl<E: piezogrip_tune::Evaluator> piezogrip_tune::Evaluator for Ticking<'_, E> {
    fn evaluate(&self, gain: f64, rate_gain: f64) -> Metrics {
        self.bar.inc(1);
        self.member.evaluate(gain, rate_gain)
    }
}

/// Ensemble evaluations a robust search makes, about: 10 lines bisected 11 times and 7 golden
/// steps of two 8-step bisections, each over every member (`piezogrip_tune::robust`).
const ROBUST_DRAWS: u64 = 10 * 13 + 14 * 10;

/// `piezogrip_tune::tune_robust`, its drawn plants ticking `bar`.
fn linear_robust(
    rp: &RobustProblem,
    bar: &indicatif::ProgressBar,
) -> std::result::Result<RobustOutcome, TuneError> {
    rp.nominal.validate_linear()?;
    let members: Vec<Ticking<Problem>> = sample_plants(&rp.nominal.plant, &rp.uncertainty)?
        .into_iter()
        .map(|plant| Ticking {
            member: Problem {
                plant,
                ..rp.nominal.clone()
            },
            bar,
        })
        .collect();
    tune_robust_over(&rp.nominal, &members, &Linear(&rp.nominal), rp.confidence)
}

fn robust(a: &TuneArgs, p: Problem, samples: usize) -> Result<()> {
    // Checked here in the user's units (%), before the library sees fractions.
    let spread = finite("--spread", a.spread)?;
    if !(0.0..=90.0).contains(&spread) {
        return Err(usage_msg(format!(
            "--spread {}: expected a spread in [0, 90] %",
            crate::args::num(spread)
        )));
    }
    if !(1..=100_000).contains(&samples) {
        return Err(usage_msg(format!(
            "--robust {samples}: expected 1 to 100,000 samples"
        )));
    }
    let confidence = finite("--confidence", a.confidence)?;
    if !(confidence > 0.0 && confidence <= 100.0) {
        return Err(usage_msg(format!(
            "--confidence {}: expected a share in (0, 100] %",
            crate::args::num(confidence)
        )));
    }
    let confidence = confidence / 100.0;
    let uncertainty = Uncertainty {
        spread: spread / 100.0,
        samples,
        seed: a.seed,
    };
    uncertainty.validate().map_err(usage("--robust/--spread"))?;
    let rp = RobustProblem {
        nominal: p,
        uncertainty,
        confidence,
    };
    // Two searches (PD and proportional-only) over every drawn member.
    let bar = crate::cmd::show::progress(2 * ROBUST_DRAWS * samples as u64, "robust tuning");
    let (o, o0) = match a.model {
        ModelFlag::Linear => {
            let o = linear_robust(&rp, &bar).map_err(infeasible)?;
            let p0 = RobustProblem {
                nominal: rp.nominal.proportional_only(),
                ..rp.clone()
            };
            (o, linear_robust(&p0, &bar))
        }
        ModelFlag::Apparatus => {
            let nominal = rig(&rp.nominal, &a.rig, a.seed)?;
            let members: Vec<Ticking<ApparatusEval>> =
                sample_apparatus(&nominal.apparatus, uncertainty.spread, samples, a.seed)
                    .map_err(usage("--robust/--spread"))?
                    .into_iter()
                    .map(|app| Ticking {
                        member: ApparatusEval {
                            apparatus: app,
                            ..nominal.clone()
                        },
                        bar: &bar,
                    })
                    .collect();
            let o = tune_robust_over(&rp.nominal, &members, &nominal, confidence)
                .map_err(infeasible)?;
            let o0 = tune_robust_over(
                &rp.nominal.proportional_only(),
                &members,
                &nominal,
                confidence,
            );
            (o, o0)
        }
    };
    bar.finish_and_clear();
    let text = match a.output.format {
        Format::Json | Format::Csv => {
            let mut v = robust_json(&o, &uncertainty, confidence);
            match &o0 {
                Ok(x) => {
                    v["proportional_only"] = robust_json(x, &uncertainty, confidence);
                    if let (Some(a), Some(b)) = (&x.rise_time, &o.rise_time) {
                        v["ratio"] = json!(a.median / b.median);
                    }
                }
                Err(e) => v["proportional_only"] = json!({"error": e.to_string()}),
            }
            json(&v)?
        }
        Format::Text => {
            let d = |name: &str, x: &Option<Distribution>, scale: f64, unit: &str| match x {
                Some(x) => format!(
                    "  {name:<10} min {:.3}  p5 {:.3}  median {:.3}  p95 {:.3}  max {:.3} {unit}\n",
                    x.min * scale,
                    x.p05 * scale,
                    x.median * scale,
                    x.p95 * scale,
                    x.max * scale
                ),
                None => format!("  {name:<10} —\n"),
            };
            let block = |title: &str, o: &RobustOutcome| {
                let mut s = format!(
                    "{title}: K = {:.3}, ℓ = {:.3}; constraints met by {:.1} % of {} plants (±{:.0} %)\n",
                    o.gain,
                    o.rate_gain,
                    100.0 * o.success_rate,
                    uncertainty.samples,
                    100.0 * uncertainty.spread
                );
                s.push_str(&d("rise time", &o.rise_time, 1e3, "ms"));
                s.push_str(&d("overshoot", &o.overshoot, 1.0, "%"));
                s
            };
            let mut s = block("Robust optimum", &o);
            match &o0 {
                Ok(x) => {
                    s.push_str(&block("Robust ℓ = 0", x));
                    if let (Some(a), Some(b)) = (&x.rise_time, &o.rise_time) {
                        s.push_str(&format!(
                            "median rise ratio (ℓ = 0 / optimum): {:.3}\n",
                            a.median / b.median
                        ));
                    }
                }
                Err(e) => s.push_str(&format!("Robust ℓ = 0: {e}\n")),
            }
            s.push_str(&format!("{} plant evaluations\n", o.evaluations));
            s
        }
    };
    Sink::new(a.output.out.clone(), a.output.force).emit(&text)
}

pub fn tune(a: TuneArgs) -> Result<()> {
    let p = problem(&a)?;
    let target = a.write.target()?;
    if let Some(samples) = a.robust {
        if target.is_some() {
            return Err(crate::error::usage_msg(
                "--write with --robust: write the robust gains with `tune` without --robust, or \
                 edit [controller] by hand",
            ));
        }
        return robust(&a, p, samples);
    }
    let rig = match a.model {
        ModelFlag::Linear => None,
        ModelFlag::Apparatus => Some(rig(&p, &a.rig, a.seed)?),
    };
    let pb = counter("tuning");
    let tick = |n: usize| pb.set_position(n as u64);
    let run = |p: &Problem| match &rig {
        None => search(p, &Linear(p), Settings::default(), Some(&tick)),
        Some(e) => search(p, e, Settings::default(), Some(&tick)),
    };
    let best = match run(&p) {
        Ok(b) => b,
        Err(e) => {
            pb.finish_and_clear();
            // JSON output gets the same account as the message (what binds, where the closest
            // point is) on stdout before the exit status says it failed.
            if matches!(a.output.format, Format::Json | Format::Csv)
                && matches!(e, TuneError::Infeasible { .. })
            {
                Sink::new(a.output.out.clone(), a.output.force).emit(&json(&error_json(&e))?)?;
            }
            return Err(infeasible(e));
        }
    };
    // The thesis's headline comparison: the best with ℓ = 0 under the same constraints.
    let p0 = p.proportional_only();
    let prop = run(&p0);
    pb.finish_and_clear();
    let objective = |m: &Metrics| m.objective(p.objective);
    let text = match a.output.format {
        Format::Json | Format::Csv => {
            let mut v = outcome_json(&best);
            match &prop {
                Ok(o) => {
                    v["proportional_only"] = outcome_json(o);
                    v["ratio"] = json!(objective(&o.best) / objective(&best.best));
                }
                Err(e) => v["proportional_only"] = error_json(e),
            }
            json(&v)?
        }
        Format::Text => {
            let line = |name: &str, m: &Metrics| {
                format!(
                    "{name:<22} K = {:>9.3}  ℓ = {:>7.3}  rise {:>8.3} ms  settling {:>8.3} ms  overshoot {:.4} %\n",
                    m.gain,
                    m.rate_gain,
                    m.rise_time * 1e3,
                    m.settling_time * 1e3,
                    m.overshoot
                )
            };
            let mut s = format!(
                "Fastest {} step, {} loop, K ∈ [{}, {}], ℓ ∈ [{}, {}], {} constraint(s)\n",
                match p.objective {
                    Objective::RiseTime => "rise-time",
                    Objective::SettlingTime => "settling-time",
                    Objective::Iae => "IAE",
                },
                p.kind.name(),
                p.bounds.gain.0,
                p.bounds.gain.1,
                p.bounds.rate_gain.0,
                p.bounds.rate_gain.1,
                p.constraints.len()
            );
            s.push_str(&line("with rate feedback", &best.best));
            let edge = |o: &Outcome| match piezogrip_tune::describe_edges(&o.edges).as_str() {
                "" => String::new(),
                e => format!(
                    "  {e} of the search box: the box's optimum, a wider box may give a better one\n"
                ),
            };
            s.push_str(&edge(&best));
            match &prop {
                Ok(o) => {
                    s.push_str(&line("ℓ = 0 (proportional)", &o.best));
                    s.push_str(&edge(o));
                    s.push_str(&format!(
                        "ratio (ℓ = 0 / optimum): {:.3} — the thesis's §4.1 Test 2 comparison, recomputed\n",
                        objective(&o.best) / objective(&best.best)
                    ));
                }
                Err(e) => s.push_str(&format!("ℓ = 0 (proportional)   {e}\n")),
            }
            for c in &best.constraints {
                s.push_str(&format!(
                    "constraint {:<12} value {:.6}  limit {}  {}\n",
                    c.name,
                    c.value,
                    c.limit,
                    if c.active { "active" } else { "inactive" }
                ));
            }
            s.push_str(&format!("{} evaluations\n", best.evaluations));
            s
        }
    };
    Sink::new(a.output.out.clone(), a.output.force).emit(&text)?;
    if let Some(path) = target {
        let (k, l) = (best.best.gain, best.best.rate_gain);
        let law = p.kind;
        crate::cmd::gripper::write_into(&path, "the tuned law and gains into [controller]", |t| {
            piezogrip_gripper::write::set_gains(t, law, k, l, a.output.force)
        })?;
    }
    Ok(())
}

/// Threads the sweep runs on (rayon's pool).
fn rayon_threads() -> f64 {
    std::thread::available_parallelism().map_or(1.0, |n| n.get() as f64)
}

pub fn sweep(a: SweepArgs) -> Result<()> {
    let (plant, rate_sensor) = a.models.models()?;
    let ks = range3("--gain", &a.gain)?
        .values("--gain")
        .map_err(usage("--gain"))?;
    let ls = range3("--rate-gain", &a.rate_gain)?
        .values("--rate-gain")
        .map_err(usage("--rate-gain"))?;
    if ks.iter().any(|&k| k <= 0.0) {
        return Err(crate::error::usage_msg("--gain: every K must be > 0"));
    }
    let points = ks.len() as f64 * ls.len() as f64;
    let per_point = match a.model {
        ModelFlag::Linear => crate::cost::LINEAR_POINT_SECONDS,
        ModelFlag::Apparatus => {
            let run = a.rig.run_time.unwrap_or(2.0).max(0.0);
            run / 2e-5 * crate::cost::SIM_STEP_SECONDS
        }
    };
    crate::cost::check(
        &format!(
            "sweep --gain {} --rate-gain {} ({} points)",
            a.gain,
            a.rate_gain,
            crate::args::num(points)
        ),
        crate::cost::Cost {
            bytes: points * crate::cost::SWEEP_ROW_BYTES,
            seconds: points * per_point / rayon_threads(),
        },
        a.allow_large,
    )?;
    let p = Problem {
        plant,
        rate_sensor,
        kind: a.loop_kind.into(),
        objective: Objective::RiseTime,
        constraints: vec![Constraint::MaxOvershoot(0.0), Constraint::Monotonic],
        bounds: GainBox::thesis(),
        step_info: Default::default(),
    };
    let total = (ks.len() * ls.len()) as u64;
    let pb = crate::cmd::show::progress(total, "sweeping");
    let tick = || pb.inc(1);
    let rows = match a.model {
        ModelFlag::Linear => run_sweep(&Linear(&p), &ks, &ls, Some(&tick)),
        ModelFlag::Apparatus => {
            let e = rig(&p, &a.rig, 0)?;
            run_sweep(&e, &ks, &ls, Some(&tick))
        }
    };
    pb.finish_and_clear();
    let mut s = String::from(
        "gain,rate_gain,stable,rise_time,settling_time,overshoot,iae,monotonic,zero_overshoot,peak_force,peak_effort\n",
    );
    let num = |v: f64| {
        if v.is_finite() {
            format!("{v}")
        } else {
            String::new()
        }
    };
    for m in &rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            m.gain,
            m.rate_gain,
            m.stable,
            num(m.rise_time),
            num(m.settling_time),
            num(m.overshoot),
            num(m.iae),
            m.monotonic.map_or(String::new(), |b| b.to_string()),
            if m.failure.is_none() {
                (m.overshoot <= 1e-7).to_string()
            } else {
                String::new()
            },
            m.peak_force.map_or(String::new(), |v| v.to_string()),
            m.peak_effort.map_or(String::new(), |v| v.to_string())
        ));
    }
    write_atomic(&a.out, s.as_bytes(), a.force)?;
    if let Some(path) = &a.plot.plot {
        let n = ls.len();
        let z = (0..ks.len())
            .map(|i| {
                (0..n)
                    .map(|j| {
                        let m = &rows[i * n + j];
                        if m.failure.is_none() && m.overshoot <= 1e-7 {
                            m.rise_time * 1e3
                        } else {
                            f64::NAN
                        }
                    })
                    .collect()
            })
            .collect();
        let fig = piezogrip_plot::presets::sweep(
            "Rise time where the step has no overshoot",
            "Rise time 10–90 % (ms)",
            ks.clone(),
            ls.clone(),
            z,
        );
        crate::cmd::show::plot_to(path, &fig, a.force)?;
    }
    crate::output::note(format_args!(
        "{} points written to {}",
        rows.len(),
        a.out.display()
    ));
    Ok(())
}
