//! `piezogrip step`, `margins` and `rlocus`: the linear analysis of a force loop.

use crate::args::{MarginsArgs, RlocusArgs, StepArgs, finite, range2, range3};
use crate::error::{CliError, Result, failure, usage, usage_msg};
use crate::output::{Format, Sink, json, table};
use piezogrip_lti::{
    C64, Error as LtiError, StepInfoOptions, StepModel, TimeGrid, check_settles, default_grid,
    dominant_pair, locus_features, margins as lti_margins, root_locus, routh, stability_range,
    step_info_on,
};
use piezogrip_thesis::ForceLoop;
use serde_json::json;

fn pair(z: &C64) -> [f64; 2] {
    [z.re, z.im]
}

/// A settling failure is the computation's fault (exit 1); say what to do about it.
fn settle_error(e: LtiError) -> CliError {
    match e {
        LtiError::Unstable { re, im } => CliError::Failure(anyhow::anyhow!(
            "the closed loop is unstable: pole at {re:.4} {} {:.4}j",
            if im < 0.0 { '-' } else { '+' },
            im.abs()
        )),
        LtiError::NotSettled { t_end } => CliError::Failure(anyhow::anyhow!(
            "the response has not settled by t_end = {t_end} s; pass a longer --t-end"
        )),
        other => CliError::Failure(anyhow::Error::new(other).context("no step metrics")),
    }
}

fn grid_for(model: &StepModel, t_end: Option<f64>, dt: Option<f64>) -> Result<TimeGrid> {
    let default = default_grid(model).map_err(failure("cannot choose a time grid"))?;
    let t_end = match t_end {
        Some(t) if finite("--t-end", t)? > 0.0 => t,
        Some(t) => {
            return Err(usage_msg(format!(
                "--t-end {}: expected a duration > 0 s",
                crate::args::num(t)
            )));
        }
        None => default.t_end(),
    };
    let dt = match dt {
        Some(d) if finite("--dt", d)? > 0.0 && d <= t_end => d,
        Some(d) => {
            return Err(usage_msg(format!(
                "--dt {}: expected a step > 0 s and at most --t-end ({} s)",
                crate::args::num(d),
                crate::args::num(t_end)
            )));
        }
        None => default.dt().min(t_end / 10.0),
    };
    TimeGrid::try_new(t_end, dt).map_err(usage("--t-end/--dt"))
}

pub fn step(a: StepArgs) -> Result<()> {
    let fl = a.system.force_loop()?;
    let t = fl
        .closed_loop()
        .map_err(failure("cannot form the closed loop"))?;
    let model = StepModel::new(&t).map_err(failure("cannot analyse the closed loop"))?;
    let yf = check_settles(&model).map_err(settle_error)?;
    let grid = grid_for(&model, a.t_end, a.dt)?;
    let info = step_info_on(&model, &grid, &StepInfoOptions::default()).map_err(settle_error)?;
    let poles = model.poles();
    let dom = dominant_pair(poles);
    if let Some(path) = &a.plot.plot {
        let y = model.sample(grid.dt(), grid.len());
        let fig = piezogrip_plot::presets::step(
            &format!("Closed-loop step response ({})", fl.kind.name()),
            &format!("K = {}, ℓ = {}", fl.gain, fl.rate_gain),
            grid.times(),
            y,
            yf,
        );
        crate::cmd::show::plot_to(path, &fig, a.output.force)?;
    }
    let text = match a.output.format {
        Format::Json => json(&json!({
            "stable": true,
            "closed_loop": t.to_string(),
            "poles": poles.iter().map(pair).collect::<Vec<_>>(),
            "dominant": dom.map(|d| json!({
                "damping_ratio": d.damping_ratio,
                "natural_frequency": d.natural_frequency,
                "pole": pair(&d.pole),
            })),
            "step_info": info,
            "grid": {"t_end": grid.t_end(), "dt": grid.dt(), "points": grid.len()},
        }))?,
        Format::Csv => {
            let y = model.sample(grid.dt(), grid.len());
            let mut s = String::with_capacity(y.len() * 32);
            s.push_str("time,output\n");
            for (k, v) in y.iter().enumerate() {
                s.push_str(&format!("{},{}\n", k as f64 * grid.dt(), v));
            }
            s
        }
        Format::Text => {
            let mut s = describe_loop(&fl);
            s.push_str(&format!("Closed loop F/r = {t}\n\nPoles\n"));
            let rows: Vec<Vec<String>> = piezogrip_lti::damp(poles)
                .iter()
                .map(|d| {
                    vec![
                        format!("{:.6}", d.pole.re),
                        format!("{:+.6}j", d.pole.im),
                        format!("{:.4}", d.damping_ratio),
                        format!("{:.4}", d.natural_frequency),
                    ]
                })
                .collect();
            s.push_str(&table(
                &["Re (1/s)", "Im (rad/s)", "ζ", "ωn (rad/s)"],
                &rows,
            ));
            if let Some(d) = dom {
                s.push_str(&format!(
                    "Dominant pair: ζ = {:.4}, ωn = {:.3} rad/s\n",
                    d.damping_ratio, d.natural_frequency
                ));
            }
            s.push_str(&format!(
                "\nStep metrics (rise 10–90 %, settling 2 %, exact between samples)\n\
                 rise time        {:.3} ms\nsettling time    {:.3} ms\novershoot        {:.4} %\n\
                 undershoot       {:.4} %\npeak             {:.6} at {:.3} ms\n\
                 settling min/max {:.6} / {:.6}\nsteady state     {:.6}\n",
                info.rise_time * 1e3,
                info.settling_time * 1e3,
                info.overshoot,
                info.undershoot,
                info.peak,
                info.peak_time * 1e3,
                info.settling_min,
                info.settling_max,
                yf
            ));
            s.push_str(&format!(
                "grid: 0 … {} s, dt = {:.3e} s, {} points\n",
                grid.t_end(),
                grid.dt(),
                grid.len()
            ));
            s
        }
    };
    Sink::new(a.output.out, a.output.force).emit(&text)
}

fn describe_loop(fl: &ForceLoop) -> String {
    format!(
        "Loop {} with K = {}, ℓ = {}\nG(s) = {}\nR(s) = {}\n",
        fl.kind.description(),
        fl.gain,
        fl.rate_gain,
        fl.plant,
        fl.rate_sensor
    )
}

fn routh_json(t: &piezogrip_lti::RouthTable) -> serde_json::Value {
    json!({
        "rows": t.rows.iter().enumerate().map(|(i, r)| json!({"power": t.power(i), "entries": r})).collect::<Vec<_>>(),
        "first_column": t.first_column(),
        "sign_changes": t.sign_changes,
        "events": t.events,
    })
}

fn routh_text(t: &piezogrip_lti::RouthTable) -> String {
    let rows: Vec<Vec<String>> = t
        .rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let mut row = vec![format!("s^{}", t.power(i))];
            row.extend(r.iter().map(|v| format!("{v:.6e}")));
            row
        })
        .collect();
    let width = t.rows.first().map_or(0, |r| r.len());
    let mut headers = vec!["row".to_string()];
    headers.extend((1..=width).map(|j| format!("col {j}")));
    let h: Vec<&str> = headers.iter().map(|s| s.as_str()).collect();
    let mut s = table(&h, &rows);
    s.push_str(&format!(
        "sign changes in the first column: {}\n",
        t.sign_changes
    ));
    for e in &t.events {
        let line = match e {
            piezogrip_lti::RouthEvent::EpsilonSubstituted { power } => format!(
                "special case: the first element of row s^{power} was zero and was replaced by ε"
            ),
            piezogrip_lti::RouthEvent::ZeroRow { power, auxiliary } => format!(
                "special case: row s^{power} vanished (roots symmetric about the origin); it was \
                 replaced by the derivative of the auxiliary polynomial {}",
                auxiliary
                    .iter()
                    .enumerate()
                    .rev()
                    .filter(|(_, c)| **c != 0.0)
                    .map(|(i, c)| match i {
                        0 => crate::args::num(*c),
                        1 => format!("{}·s", crate::args::num(*c)),
                        _ => format!("{}·s^{i}", crate::args::num(*c)),
                    })
                    .collect::<Vec<_>>()
                    .join(" + ")
            ),
        };
        s.push_str(&line);
        s.push('\n');
    }
    s
}

pub fn margins(a: MarginsArgs) -> Result<()> {
    let fl = a.system.force_loop()?;
    let l = fl
        .loop_transfer()
        .map_err(failure("cannot form the loop"))?;
    let m = lti_margins(&l).map_err(failure("cannot compute the margins"))?;
    let (pa, pb) = fl.locus_polys();
    let range = stability_range(
        &pa,
        &pb,
        1e-6 * fl.gain.abs().max(1.0),
        1e6 * fl.gain.abs().max(1.0),
    )
    .map_err(failure("Routh–Hurwitz scan failed"))?;
    let critical = range.and_then(|r| r.upper);
    let table_now = routh(&fl.characteristic()).map_err(failure("Routh table"))?;
    let table_crit = match critical {
        Some(kc) => Some(routh(&(&pa + &pb.scale(kc))).map_err(failure("Routh table"))?),
        None => None,
    };
    // At the critical gain the vanishing row's auxiliary polynomial gives the oscillation.
    let omega_crit = table_crit.as_ref().and_then(|t| {
        t.events.iter().find_map(|e| match e {
            piezogrip_lti::RouthEvent::ZeroRow { auxiliary, .. } => {
                let p = piezogrip_lti::Poly::new(auxiliary.clone());
                p.roots()
                    .ok()?
                    .iter()
                    .map(|z| z.im.abs())
                    .fold(None, |m: Option<f64>, w| Some(m.map_or(w, |m| m.max(w))))
            }
            _ => None,
        })
    });
    let stable = table_now.is_stable();
    let text = match a.output.format {
        Format::Json | Format::Csv => json(&json!({
            "stable": stable,
            "critical_gain": critical,
            "stability_range": range,
            "gain_margin": m.gain_margin,
            "gain_margin_db": m.gain_margin_db,
            "phase_margin": m.phase_margin,
            "crossover_frequencies": {"phase": m.phase_crossover, "gain": m.gain_crossover},
            "phase_crossovers": m.phase_crossovers,
            "gain_crossovers": m.gain_crossovers,
            "critical_frequency": omega_crit,
            "routh": routh_json(&table_now),
            "routh_at_critical_gain": table_crit.as_ref().map(routh_json),
        }))?,
        Format::Text => {
            let mut s = describe_loop(&fl);
            s.push_str(&format!("Loop transfer L(s) = {l}\n\n"));
            s.push_str(&format!(
                "closed loop      {}\ngain margin      {:.4} ({:.3} dB) at {} rad/s\nphase margin     {:.3}° at {} rad/s\n",
                if stable { "stable" } else { "UNSTABLE" },
                m.gain_margin,
                m.gain_margin_db,
                m.phase_crossover.map_or("—".into(), |w| format!("{w:.4}")),
                m.phase_margin,
                m.gain_crossover.map_or("—".into(), |w| format!("{w:.4}")),
            ));
            match critical {
                Some(kc) => s.push_str(&format!(
                    "critical gain    K = {kc:.4} (Routh–Hurwitz){}\n",
                    omega_crit.map_or(String::new(), |w| format!(", oscillating at {w:.4} rad/s"))
                )),
                None => {
                    s.push_str("critical gain    none: stable for every K in the scanned range\n")
                }
            }
            s.push_str(&format!("\nRouth table at K = {}\n", fl.gain));
            s.push_str(&routh_text(&table_now));
            if let (Some(kc), Some(t)) = (critical, &table_crit) {
                s.push_str(&format!("\nRouth table at the critical gain K = {kc:.4}\n"));
                s.push_str(&routh_text(t));
            }
            s
        }
    };
    Sink::new(a.output.out, a.output.force).emit(&text)
}

pub fn rlocus(a: RlocusArgs) -> Result<()> {
    let (plant, rate_sensor) = a.models.models()?;
    let rate_gain = a.loop_kind.gains(None, a.rate_gain).1;
    finite("--rate-gain", rate_gain)?;
    let range = range3("--gains", &a.gains)?;
    let gains = range.values("--gains").map_err(usage("--gains"))?;
    let fl = ForceLoop {
        plant,
        rate_sensor,
        kind: a.loop_kind.into(),
        gain: 1.0,
        rate_gain,
    };
    let (pa, pb) = fl.locus_polys();
    let rl = root_locus(&pa, &pb, &gains).map_err(failure("root locus"))?;
    let mut features = locus_features(&pa, &pb).map_err(failure("root-locus features"))?;
    // Only the breakaway points the asked gains reach (a point at K = 1e20 is not on this locus).
    let (k_lo, k_hi) = (range.from.min(range.to), range.from.max(range.to));
    features
        .breakaway
        .retain(|b| (k_lo..=k_hi).contains(&b.gain));
    features
        .axis_crossings
        .retain(|c| (k_lo..=k_hi).contains(&c.gain));
    let xlim = a.xlim.as_deref().map(|s| range2("--xlim", s)).transpose()?;
    let ylim = a.ylim.as_deref().map(|s| range2("--ylim", s)).transpose()?;
    if let Some(path) = &a.plot.plot {
        let p2 = |z: &C64| (z.re, z.im);
        let branches = rl
            .branches
            .iter()
            .map(|b| b.iter().filter(|z| z.re.is_finite()).map(p2).collect())
            .collect();
        // Gain markers: the closed-loop poles at four gains spread over the range.
        let n = rl.gains.len();
        let markers = (1..=4)
            .map(|i| (i * (n - 1)) / 4)
            .filter(|&j| rl.gains[j] != 0.0)
            .map(|j| {
                (
                    format!("K = {}", crate::args::num(rl.gains[j])),
                    rl.branches
                        .iter()
                        .map(|b| b[j])
                        .filter(|z| z.re.is_finite())
                        .map(|z| p2(&z))
                        .collect(),
                )
            })
            .collect();
        let fig = piezogrip_plot::presets::locus(
            &format!(
                "Root locus against K, ℓ = {} ({})",
                rate_gain,
                fl.kind.name()
            ),
            &format!("K ∈ [{}, {}]", range.from, range.to),
            branches,
            features.poles.iter().map(p2).collect(),
            features.zeros.iter().map(p2).collect(),
            markers,
            None,
        );
        // The default window frames the plant's own poles and zeros and the dominant pair at
        // the top of the range, as the dashboard does.
        let mut reach: f64 = fl
            .plant
            .poles()
            .map_err(failure("plant poles"))?
            .iter()
            .chain(fl.plant.zeros().map_err(failure("plant zeros"))?.iter())
            .map(|z| z.norm())
            .fold(0.0, f64::max);
        let top: Vec<C64> = rl.branches.iter().map(|b| b[n - 1]).collect();
        if let Some(dom) = dominant_pair(&top) {
            reach = reach.max(1.15 * dom.natural_frequency);
        }
        let window = piezogrip_plot::presets::locus_window(reach);
        let fig = match fig {
            piezogrip_plot::Figure::RootLocus(plot) => {
                let (x, y) = match window {
                    Some((x, y)) => (xlim.unwrap_or(x), ylim.unwrap_or(y)),
                    None => (xlim.unwrap_or((-1.7, 0.25)), ylim.unwrap_or((-1.3, 1.3))),
                };
                plot.x_range(x.0, x.1).y_range(y.0, y.1).into()
            }
            other => other,
        };
        crate::cmd::show::plot_to(path, &fig, a.output.force)?;
    } else if a.xlim.is_some() || a.ylim.is_some() {
        return Err(usage_msg(
            "--xlim and --ylim shape the --plot figure: give --plot too",
        ));
    }
    let text = match a.output.format {
        Format::Json => json(&json!({
            "gains": rl.gains,
            "branches": rl.branches.iter().map(|b| b.iter().map(pair).collect::<Vec<_>>()).collect::<Vec<_>>(),
            "features": features,
        }))?,
        Format::Csv => {
            let mut s = String::from("gain,branch,re,im\n");
            for (j, k) in rl.gains.iter().enumerate() {
                for (i, b) in rl.branches.iter().enumerate() {
                    s.push_str(&format!("{k},{i},{},{}\n", b[j].re, b[j].im));
                }
            }
            s
        }
        Format::Text => {
            let mut s = format!(
                "Root locus against K, ℓ = {} ({})\nopen-loop poles: {}\nzeros: {}\n",
                rate_gain,
                fl.kind.name(),
                features
                    .poles
                    .iter()
                    .map(|p| format!("{p:.4}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                features
                    .zeros
                    .iter()
                    .map(|p| format!("{p:.4}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            if let Some(asy) = &features.asymptotes {
                s.push_str(&format!(
                    "asymptotes: centroid {:.4}, angles {:?}°\n",
                    asy.centroid, asy.angles_deg
                ));
            }
            for b in &features.breakaway {
                s.push_str(&format!(
                    "breakaway: s = {:.4} at K = {:.4}\n",
                    b.point, b.gain
                ));
            }
            for c in &features.axis_crossings {
                s.push_str(&format!(
                    "jω crossing: ω = {:.4} rad/s at K = {:.4}\n",
                    c.omega, c.gain
                ));
            }
            s.push_str(&format!(
                "{} gains from {} to {}; --format json|csv for the branches\n",
                gains.len(),
                range.from,
                range.to
            ));
            s
        }
    };
    Sink::new(a.output.out, a.output.force).emit(&text)
}
