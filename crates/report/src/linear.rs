//! Figures of the thesis computed from its printed linear models (Chapters III and IV), and the
//! tuner's maps.

use crate::NamedFigure;
use crate::error::{Error, Result};
use piezogrip_lti::{
    C64, StepInfoOptions, StepModel, TransferFunction, bode, dominant_pair, locus_features,
    margins, root_locus, step_info,
};
use piezogrip_plot::{
    Band, BodePlot, BodeTrace, Curve, GainMargin, HeatMap, Histogram, HistogramSeries, LinePlot,
    LineStyle, Locus, Margins, Panel, PhaseMargin, PointMarker, RefLine, RootLocusPlot,
};
use piezogrip_thesis::numbers::experiments::{OPEN_LOOP_HIGH, OPEN_LOOP_SATURATION_TIME};
use piezogrip_thesis::{ForceLoop, LoopKind, STEP_FORCE, TEST1, TEST2};
use piezogrip_tune::{
    Constraint, GainBox, Linear, Problem, RobustProblem, Uncertainty, sweep, tune_linear,
    tune_robust,
};

/// Samples of a step response of `tf` scaled by `amplitude`, on `n` points over `[0, t_end]`.
pub fn step_series(
    tf: &TransferFunction,
    amplitude: f64,
    t_end: f64,
    n: usize,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let m = StepModel::new(tf)?;
    let dt = t_end / (n - 1) as f64;
    let y = m.sample(dt, n).into_iter().map(|v| v * amplitude).collect();
    Ok(((0..n).map(|k| k as f64 * dt).collect(), y))
}

/// The thesis's force step 0.45 → 2.7 N from a unit closed-loop step response.
fn newtons(y: Vec<f64>) -> Vec<f64> {
    let (f0, f1) = STEP_FORCE;
    y.into_iter().map(|v| f0 + (f1 - f0) * v).collect()
}

fn closed_loop_panel(fl: &ForceLoop, t_end: f64, title: &str) -> Result<Panel> {
    let (t, y) = step_series(&fl.closed_loop()?, 1.0, t_end, 2001)?;
    let (f0, f1) = STEP_FORCE;
    Ok(Panel::new("Force (N)")
        .title(title)
        .trace(Curve::new(
            format!("K = {}, ℓ = {}", fl.gain, fl.rate_gain),
            t,
            newtons(y),
        ))
        .setpoint(f1, format!("setpoint {f1} N"))
        .band(Band::new(f1, 0.02 * (f1 - f0), "±2 % band")))
}

/// `k (s + a)… / (s (s + b)…)` with short numbers, for titles (real roots only; others are
/// written as quadratic factors).
pub fn zpk_label(tf: &TransferFunction) -> String {
    let short = |x: f64| {
        let t = format!("{x:.4}");
        let t = t.trim_end_matches('0').trim_end_matches('.').to_string();
        if t == "-0" { "0".into() } else { t }
    };
    let factors = |roots: Vec<C64>| -> String {
        let mut out = Vec::new();
        for r in &roots {
            if r.im > 0.0 {
                out.push(format!(
                    "(s² + {}s + {})",
                    short(-2.0 * r.re),
                    short(r.norm_sqr())
                ));
            } else if r.im == 0.0 {
                out.push(if r.re == 0.0 {
                    "s".into()
                } else {
                    format!("(s + {})", short(-r.re))
                });
            }
        }
        if out.is_empty() {
            "1".into()
        } else {
            out.join(" ")
        }
    };
    let k = tf.num().leading() / tf.den().leading();
    let z = tf.zeros().unwrap_or_default();
    let p = tf.poles().unwrap_or_default();
    let num = if z.is_empty() {
        short(k)
    } else {
        format!("{} {}", short(k), factors(z))
    };
    format!("{num} / ({})", factors(p))
}

fn pair(z: &C64) -> (f64, f64) {
    (z.re, z.im)
}

/// Fig. 19 (model components of eq. (2)) and Fig. 20 (the calculated open-loop step of eq. (3)),
/// both for the 7 V step of Fig. 18a.
pub fn open_loop(plant: &TransferFunction) -> Result<Vec<NamedFigure>> {
    Ok(vec![fig19(plant)?, fig20(plant)?])
}

/// Eq. (2) for `plant`: its two slowest poles (one at the origin) and its zeros, with the
/// low-frequency (velocity) gain `lim s·G(s)` held: `G₂ = k(s + a₁)/(s(s + b₁))`, and its partial
/// fractions `A/s + B/(s + b₁)` as `(G₂, A, B, b₁)`. Not available unless `plant` has one pole at
/// the origin and a real pole besides.
fn components(plant: &TransferFunction) -> Result<(TransferFunction, f64, f64, f64)> {
    let not =
        |why: String| Error::NotAvailable(format!("eq. (2)'s components of G(s) = {plant}: {why}"));
    let mut poles = plant.poles()?;
    if poles.len() < 2 {
        return Err(not(format!(
            "it has {} pole(s); eq. (2) needs an integrator and a real pole",
            poles.len()
        )));
    }
    if plant.den().zero_root_multiplicity() != 1 {
        return Err(not(
            "eq. (2) needs exactly one pole at the origin (a type-1 plant)".into(),
        ));
    }
    poles.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    let kept: Vec<C64> = poles.iter().copied().take(2).collect();
    if kept[1].im != 0.0 || kept[1].re >= 0.0 {
        return Err(not(format!(
            "its slowest pole after the integrator, {:.4}{:+.4}j, is not real and stable",
            kept[1].re, kept[1].im
        )));
    }
    let zeros = plant.zeros()?;
    let velocity = plant.num().coeff(0) / plant.den().shift_down(1).coeff(0);
    let g2 = TransferFunction::from_zpk(&zeros, &kept, 1.0)?;
    let v2 = g2.num().coeff(0) / g2.den().shift_down(1).coeff(0);
    let g2 = g2.scale(velocity / v2)?;
    let b1 = -kept[1].re;
    // B = lim_{s→−b₁} (s + b₁) G₂(s) = N₂(−b₁)/(−b₁), the denominator being s(s + b₁).
    let b_exp = g2.num().eval(-b1) / (-b1);
    if !(velocity.is_finite() && b_exp.is_finite()) {
        return Err(not("its velocity gain is not finite".into()));
    }
    Ok((g2, velocity, b_exp, b1))
}

fn open_loop_time(n: usize) -> Vec<f64> {
    let t_end = OPEN_LOOP_SATURATION_TIME;
    (0..n).map(|k| k as f64 * t_end / (n - 1) as f64).collect()
}

/// Fig. 19: the exponential and integral components of eq. (2) for Fig. 18a's step.
pub fn fig19(plant: &TransferFunction) -> Result<NamedFigure> {
    let (g2, a_int, b_exp, b1) = components(plant)?;
    let volts = OPEN_LOOP_HIGH.drive;
    let n = 801;
    let t = open_loop_time(n);
    let exp: Vec<f64> = t
        .iter()
        .map(|&t| 1e3 * volts * b_exp / b1 * (1.0 - (-b1 * t).exp()))
        .collect();
    let int: Vec<f64> = t.iter().map(|&t| 1e3 * volts * a_int * t).collect();
    let (_, sum) = step_series(&g2, 1e3 * volts, OPEN_LOOP_SATURATION_TIME, n)?;
    let fig19 = LinePlot::new(
        format!("Fig. 19 — Components of the model, eq. (2), for a {volts} V step"),
        "Time (s)",
    )
    .panel(
        Panel::new("Force signal (mV)")
            .title(format!(
                "a) exponential component {:.4}/(s + {b1:.0})",
                b_exp
            ))
            .trace(Curve::new("exponential", t.clone(), exp)),
    )
    .panel(
        Panel::new("Force signal (mV)")
            .title(format!("b) integral component {a_int:.5}/s"))
            .trace(Curve::new("integral", t.clone(), int)),
    )
    .panel(
        Panel::new("Force signal (mV)")
            .title(format!("c) sum, G₂(s) = {}", zpk_label(&g2)))
            .trace(Curve::new("exponential + integral", t, sum)),
    );
    Ok(NamedFigure::new(
        "fig19",
        "§3.1",
        &format!(
            "The exponential and integral components of eq. (2) and their sum, for the {volts} V step of Fig. 18a: the exponential part carries the first {:.0} mV, the integral the rise beyond.",
            1e3 * volts * b_exp / b1
        ),
        fig19.into(),
    ))
}

/// Fig. 20: the calculated open-loop step of `plant` for Fig. 18a's step, beside eq. (2) where
/// that exists.
pub fn fig20(plant: &TransferFunction) -> Result<NamedFigure> {
    let volts = OPEN_LOOP_HIGH.drive;
    let n = 801;
    let t = open_loop_time(n);
    let (_, full) = step_series(plant, 1e3 * volts, OPEN_LOOP_SATURATION_TIME, n)?;
    let mut panel =
        Panel::new("Force signal (mV)").trace(Curve::new("G(s), eq. (3)", t.clone(), full));
    let precursor = components(plant).ok();
    if let Some((g2, ..)) = &precursor {
        let (_, sum) = step_series(g2, 1e3 * volts, OPEN_LOOP_SATURATION_TIME, n)?;
        panel = panel.trace(Curve::new("G₂(s), eq. (2)", t, sum).style(LineStyle::Dashed));
    }
    let level = 1e3 * OPEN_LOOP_HIGH.level;
    let panel = panel.h_line(RefLine::new(
        level,
        format!("Fig. 18a plateau, {level:.0} mV"),
    ));
    let fig20 = LinePlot::new(
        format!("Fig. 20 — Calculated open-loop step response, {volts} V"),
        "Time (s)",
    )
    .panel(panel);
    let type1 = plant.den().zero_root_multiplicity() == 1;
    Ok(NamedFigure::new(
        "fig20",
        "§3.1",
        &format!(
            "Step response of G(s) for {volts} V{}.{}",
            if precursor.is_some() {
                " against its two-pole precursor eq. (2)"
            } else {
                " (eq. (2)'s components are not available for this plant)"
            },
            if type1 {
                " The linear model has no plateau: §3.1 replaces the saturation by a straight line."
            } else {
                ""
            }
        ),
        fig20.into(),
    ))
}

/// Fig. 22: the calculated step response of the PVDF sensor, eq. (4).
pub fn sensor(rate: &TransferFunction) -> Result<NamedFigure> {
    let (t, y) = step_series(rate, 1.0, 1e-3, 2001)?;
    let t_us: Vec<f64> = t.iter().map(|v| v * 1e6).collect();
    let fig = LinePlot::new(
        "Fig. 22 — Calculated step response of the PVDF sensor, eq. (4)",
        "Time (µs)",
    )
    .panel(
        Panel::new("Rate signal (V per V of force signal)").trace(Curve::new(
            "R(s), unit step",
            t_us,
            y,
        )),
    );
    let (wn, zeta) = piezogrip_thesis::STATED_SENSOR_MODE;
    let caption = match dominant_pair(&rate.poles()?) {
        Some(d) => format!(
            "The band-pass model of the film and its buffer: a {:.0} rad/s mode, damped to ζ = {:.3} by the printed coefficients (the text says {wn:.0} rad/s, ζ = {zeta}).",
            d.natural_frequency, d.damping_ratio
        ),
        None => format!(
            "The model of the film and its buffer: R(s) = {rate} has no complex mode (the text says {wn:.0} rad/s, ζ = {zeta})."
        ),
    };
    Ok(NamedFigure::new("fig22", "§3.2", &caption, fig.into()))
}

/// Figs. 24 and 25: the theoretical Tests 1 and 2 of §4.1.
pub fn tests(plant: &TransferFunction, rate: &TransferFunction) -> Result<Vec<NamedFigure>> {
    Ok(vec![fig24(plant, rate)?, fig25(plant, rate)?])
}

fn fig1_loop(plant: &TransferFunction, rate: &TransferFunction, k: f64, l: f64) -> ForceLoop {
    ForceLoop {
        plant: plant.clone(),
        rate_sensor: rate.clone(),
        kind: LoopKind::Fig1,
        gain: k,
        rate_gain: l,
    }
}

/// Fig. 24: Test 1 of §4.1, Test 1's K without and with its ℓ.
pub fn fig24(plant: &TransferFunction, rate: &TransferFunction) -> Result<NamedFigure> {
    let (k, l) = (TEST1.gain, TEST1.rate_gain);
    let (p, pd) = (fig1_loop(plant, rate, k, 0.0), fig1_loop(plant, rate, k, l));
    let fig24 = LinePlot::new(
        "Fig. 24 — Theoretical test of overshoot suppression",
        "Time (s)",
    )
    .panel(closed_loop_panel(&p, 1.0, "a) without rate feedback")?)
    .panel(closed_loop_panel(&pd, 1.0, "b) with rate feedback")?);
    // What the figure shows, in numbers: overshoot and 2 % settling of each.
    let describe = |fl: &ForceLoop| -> String {
        match fl
            .closed_loop()
            .and_then(|tf| step_info(&tf, &StepInfoOptions::default()))
        {
            Ok(i) => format!(
                "overshoot {:.1} %, 2 % settling {:.0} ms",
                i.overshoot,
                i.settling_time * 1e3
            ),
            Err(e) => format!("no step metrics ({e})"),
        }
    };
    Ok(NamedFigure::new(
        "fig24",
        "§4.1 Test 1",
        &format!(
            "K = {k} without rate feedback ({}) and with ℓ = {l} ({}).",
            describe(&p),
            describe(&pd)
        ),
        fig24.into(),
    ))
}

/// Fig. 25: Test 2 of §4.1, Test 2's K without and with its ℓ, and the fastest monotonic
/// proportional response.
pub fn fig25(plant: &TransferFunction, rate: &TransferFunction) -> Result<NamedFigure> {
    let (k, l) = (TEST2.gain, TEST2.rate_gain);
    let best = tune_linear(
        &Problem {
            plant: plant.clone(),
            rate_sensor: rate.clone(),
            constraints: vec![Constraint::MaxOvershoot(0.0), Constraint::Monotonic],
            ..Problem::thesis()
        }
        .proportional_only(),
    );
    let mut fig25 = LinePlot::new("Fig. 25 — Theoretical speed enhancement", "Time (s)")
        .panel(closed_loop_panel(
            &fig1_loop(plant, rate, k, 0.0),
            1.5,
            "a) undamped response",
        )?)
        .panel(closed_loop_panel(
            &fig1_loop(plant, rate, k, l),
            1.5,
            "b) damped response using rate feedback",
        )?);
    let best_text = match best {
        Ok(best) => {
            let k_best = (best.best.gain * 10.0).round() / 10.0;
            fig25 = fig25.panel(closed_loop_panel(
                &fig1_loop(plant, rate, k_best, 0.0),
                1.5,
                "c) fastest monotonic response without rate feedback",
            )?);
            format!("the fastest response with dy/dt ≥ 0 and ℓ = 0 (K = {k_best}, from the tuner)")
        }
        Err(e) => {
            format!("no fastest response with dy/dt ≥ 0 and ℓ = 0 (panel c not available: {e})")
        }
    };
    Ok(NamedFigure::new(
        "fig25",
        "§4.1 Test 2",
        &format!("K = {k} without and with ℓ = {l}, and {best_text}."),
        fig25.into(),
    ))
}

/// Fig. 26: root loci against K, proportional and PD, with the Test 1/2 gains marked.
pub fn root_loci(plant: &TransferFunction, rate: &TransferFunction) -> Result<NamedFigure> {
    let k_max = 1500.0;
    let gains: Vec<f64> = (0..=800)
        .map(|i| k_max * (i as f64 / 800.0).powi(2))
        .collect();
    let l_pd = TEST2.rate_gain;
    let mut plot = RootLocusPlot::new(format!(
        "Fig. 26 — Root loci: a) proportional, b) PD (ℓ = {l_pd})"
    ))
    .damping_ratios(vec![0.2, 0.4, 0.6, 0.8])
    .x_range(-250.0, 30.0)
    .y_range(-90.0, 90.0)
    .equal_aspect(true);
    // The first K > 0 at which each locus reaches the jω axis, if it does within the plot.
    let mut crossings = Vec::new();
    for (l, label, style) in [
        (0.0, "a) ℓ = 0".to_string(), LineStyle::Solid),
        (l_pd, format!("b) ℓ = {l_pd}"), LineStyle::Dashed),
    ] {
        let fl = fig1_loop(plant, rate, 1.0, l);
        let (a, b) = fl.locus_polys();
        let rl = root_locus(&a, &b, &gains)?;
        let f = locus_features(&a, &b)?;
        crossings.push(
            f.axis_crossings
                .iter()
                .map(|c| c.gain)
                .filter(|&k| k > 0.0 && k <= k_max)
                .min_by(f64::total_cmp),
        );
        let branches: Vec<Vec<(f64, f64)>> = rl
            .branches
            .iter()
            .map(|br| br.iter().filter(|z| z.re.is_finite()).map(pair).collect())
            .collect();
        let mut locus = Locus::new(label.clone(), branches)
            .poles(f.poles.iter().map(pair).collect())
            .zeros(f.zeros.iter().map(pair).collect())
            .style(style);
        for k in [TEST1.gain, TEST2.gain] {
            let roots = (&a + &b.scale(k)).roots()?;
            locus = locus.highlight(
                format!("{label}, K = {k}"),
                roots.iter().map(pair).collect(),
            );
        }
        plot = plot.locus(locus);
    }
    let p_text = match crossings[0] {
        Some(k) => format!(
            "Without rate feedback the dominant pair crosses into the right half-plane at K = {k:.0}"
        ),
        None => format!(
            "Without rate feedback the locus stays in the left half-plane up to K = {k_max}"
        ),
    };
    let pd_text = match crossings[1] {
        Some(k) => format!("with ℓ = {l_pd} it crosses at K = {k:.0}"),
        None => format!("with ℓ = {l_pd} it bends away and stays stable up to K = {k_max}"),
    };
    Ok(NamedFigure::new(
        "fig26",
        "§4.1, Fig. 26",
        &format!(
            "Dominant region of the loci against K ∈ [0, {k_max}]. {p_text}; {pd_text}. Dots: K = {} and {}.",
            TEST1.gain, TEST2.gain
        ),
        plot.into(),
    ))
}

/// Bode plots of the loop with their margins (not a thesis figure; the margins it implies).
pub fn bode_figure(plant: &TransferFunction, rate: &TransferFunction) -> Result<NamedFigure> {
    let w: Vec<f64> = (0..=600)
        .map(|i| 10f64.powf(-1.0 + 6.0 * i as f64 / 600.0))
        .collect();
    let (k, l1) = (TEST1.gain, TEST1.rate_gain);
    let mut plot = BodePlot::new(format!("Loop transfer L(jω) at K = {k}, with margins"));
    let mut found = Vec::new();
    for l in [0.0, l1] {
        let lt = fig1_loop(plant, rate, k, l).loop_transfer()?;
        let (mag, ph) = bode(&lt, &w);
        let m = margins(&lt)?;
        plot = plot.trace(
            BodeTrace::new(format!("K = {k}, ℓ = {l}"), w.clone(), mag, ph).margins(Margins {
                gain: m.phase_crossover.map(|f| GainMargin {
                    margin_db: m.gain_margin_db,
                    frequency: f,
                }),
                phase: m.gain_crossover.map(|f| PhaseMargin {
                    margin_deg: m.phase_margin,
                    frequency: f,
                }),
            }),
        );
        found.push(m);
    }
    let (p, pd) = (&found[0], &found[1]);
    let gain_text = if p.phase_crossover.is_some() && p.gain_margin.is_finite() {
        format!(
            "Gain margin {:.1} dB without rate feedback at K = {k} (so K = {:.0} is critical)",
            p.gain_margin_db,
            k * p.gain_margin
        )
    } else {
        format!("No phase crossover without rate feedback at K = {k} (no finite gain margin)")
    };
    let phase = |m: &piezogrip_lti::Margins| {
        if m.gain_crossover.is_some() {
            format!("{:.1}°", m.phase_margin)
        } else {
            "none".into()
        }
    };
    let verb = if pd.gain_crossover.is_some()
        && p.gain_crossover.is_some()
        && pd.phase_margin > p.phase_margin
    {
        "raises"
    } else {
        "does not raise"
    };
    Ok(NamedFigure::new(
        "bode",
        "§4.1",
        &format!(
            "{gain_text}; the rate feedback (ℓ = {l1}) {verb} the phase margin ({} → {}).",
            phase(p),
            phase(pd)
        ),
        plot.into(),
    ))
}

/// The sweep heat map: rise time over (K, ℓ) where there is no overshoot, with the edge of the
/// feasible set and the tuned optimum.
pub fn sweep_map(
    plant: &TransferFunction,
    rate: &TransferFunction,
    n: usize,
) -> Result<NamedFigure> {
    let p = Problem {
        plant: plant.clone(),
        rate_sensor: rate.clone(),
        ..Problem::thesis()
    };
    let (k0, k1) = p.bounds.gain;
    let (l0, l1) = p.bounds.rate_gain;
    let ks: Vec<f64> = (0..n)
        .map(|i| k0 + (k1 - k0) * i as f64 / (n - 1) as f64)
        .collect();
    let ls: Vec<f64> = (0..n)
        .map(|i| l0 + (l1 - l0) * i as f64 / (n - 1) as f64)
        .collect();
    let rows = sweep(&Linear(&p), &ks, &ls, None);
    let z: Vec<Vec<f64>> = ks
        .iter()
        .enumerate()
        .map(|(i, _)| {
            (0..n)
                .map(|j| {
                    let m = &rows[i * n + j];
                    if m.feasible(&p) {
                        m.rise_time * 1e3
                    } else {
                        f64::NAN
                    }
                })
                .collect()
        })
        .collect();
    // The edge: the smallest zero-overshoot ℓ on 24 lines of constant K.
    let mut ek = Vec::new();
    let mut el = Vec::new();
    for i in 0..24 {
        let k = k0 + (k1 - k0) * i as f64 / 23.0;
        let line = Problem {
            bounds: GainBox {
                gain: (k, k),
                rate_gain: (l0, l1),
            },
            ..p.clone()
        };
        if let Ok(o) = tune_linear(&line) {
            ek.push(k);
            el.push(o.best.rate_gain);
        }
    }
    let opt = tune_linear(&p)?;
    let map = HeatMap::new(
        "Rise time with zero overshoot over (K, ℓ), Figure 1 loop",
        ks,
        ls,
        z,
    )
    .labels(
        "Feedforward gain K",
        "Rate gain ℓ",
        "Rise time 10–90 % (ms)",
    )
    .overlay(Curve::new("zero-overshoot edge", ek, el))
    .point(PointMarker::new(
        format!(
            "optimum K = {:.0}, ℓ = {:.1}",
            opt.best.gain, opt.best.rate_gain
        ),
        opt.best.gain,
        opt.best.rate_gain,
    ))
    .point(PointMarker::new(
        format!("thesis K = {}, ℓ = {}", TEST2.gain, TEST2.rate_gain),
        TEST2.gain,
        TEST2.rate_gain,
    ));
    Ok(NamedFigure::new(
        "sweep",
        "§4.1 Test 2",
        &format!(
            "{n} × {n} sweep. Grey cells overshoot or are unstable. The fastest step sits on the edge of the feasible set (rise {:.1} ms); the rise time jumps inside the set where the 90 % crossing moves onto the slow creep.",
            opt.best.rise_time * 1e3
        ),
        map.into(),
    ))
}

/// Histograms of the robust tune's rise times and overshoots.
pub fn robust_figures(
    plant: &TransferFunction,
    rate: &TransferFunction,
    samples: usize,
) -> Result<Vec<NamedFigure>> {
    let rp = RobustProblem {
        nominal: Problem {
            plant: plant.clone(),
            rate_sensor: rate.clone(),
            ..Problem::thesis()
        },
        uncertainty: Uncertainty {
            spread: 0.1,
            samples,
            seed: 1,
        },
        confidence: 0.95,
    };
    let o = tune_robust(&rp)?;
    let rise = o
        .rise_time
        .as_ref()
        .ok_or_else(|| Error::Other("no rise times".into()))?;
    let os = o
        .overshoot
        .as_ref()
        .ok_or_else(|| Error::Other("no overshoots".into()))?;
    let title = format!(
        "{samples} plants, poles/zero/gain ±{:.0} %: K = {:.0}, ℓ = {:.1} meets zero overshoot in {:.0} %",
        100.0 * rp.uncertainty.spread,
        o.gain,
        o.rate_gain,
        100.0 * o.success_rate
    );
    let h1 = Histogram::new(
        format!("Robust tuning — rise time ({title})"),
        "Rise time (ms)",
    )
    .series(HistogramSeries::new(
        "rise time",
        rise.values.iter().map(|v| v * 1e3).collect(),
    ))
    .marker(RefLine::new(o.nominal.rise_time * 1e3, "nominal plant"));
    let h2 = Histogram::new("Robust tuning — overshoot", "Overshoot (%)")
        .series(HistogramSeries::new("overshoot", os.values.clone()));
    Ok(vec![
        NamedFigure::new(
            "robust_rise",
            "§5.1",
            &format!(
                "Distribution of the rise time over the drawn plants; median {:.1} ms, 95th percentile {:.1} ms.",
                rise.median * 1e3,
                rise.p95 * 1e3
            ),
            h1.into(),
        ),
        NamedFigure::new(
            "robust_overshoot",
            "§5.1",
            &format!(
                "Distribution of the overshoot; {:.0} % of plants have none, the largest is {:.2} %.",
                100.0 * o.success_rate,
                os.max
            ),
            h2.into(),
        ),
    ])
}
