//! Figures of the thesis's experiments (§3.1, §3.2, §4.2), computed by the simulated apparatus,
//! the digital controller in the loop (§5.1, §5.2.1), and the identifier's fits (Chapter III).

use crate::NamedFigure;
use crate::error::{Error, Result};
use piezogrip_ident::{
    PlantFitOptions, Record, SensorFitOptions, Series, StepOptions, StepRecord, fit_plant,
    fit_rate_sensor,
};
use piezogrip_lti::StepModel;
use piezogrip_plant::{Apparatus, PowerStageKind};
use piezogrip_plot::{Curve, LinePlot, LineStyle, Panel, RefLine, Scale};
use piezogrip_sim::sil::{DigitalSweep, GraspOptions, GraspRun, digital_sweep, grasp};
use piezogrip_sim::{ControllerChoice, Outcome, Scenario, ScenarioOptions, run_scenario};
use piezogrip_thesis::{Claim, Gains, LoopKind};

/// Whether `app` is the thesis's Rhino XR-1: only then are the thesis's own figures set beside
/// a caption's numbers as "(thesis: …)" (for another apparatus they are no claim about it).
pub fn is_thesis(app: &Apparatus) -> bool {
    *app == Apparatus::rhino_xr1()
}

fn sim(e: piezogrip_sim::Error) -> Error {
    Error::Other(format!("simulator: {e}"))
}

fn ident(e: piezogrip_ident::Error) -> Error {
    Error::Other(format!("identification: {e}"))
}

fn run(app: &Apparatus, s: Scenario, o: ScenarioOptions) -> Result<Outcome> {
    run_scenario(app, s, &o).map_err(sim)
}

fn analog(gain: f64, rate_gain: f64) -> ScenarioOptions {
    ScenarioOptions {
        gain: Some(gain),
        rate_gain: Some(rate_gain),
        controller: ControllerChoice::Analog {
            law: LoopKind::Fig1,
        },
        ..ScenarioOptions::default()
    }
}

fn force_panel(o: &Outcome, title: &str, label: &str) -> Panel {
    let mut p = Panel::new("Force (N)").title(title).trace(Curve::new(
        label,
        o.trace.time.clone(),
        o.trace.force.clone(),
    ));
    if let Some(sp) = o.summary.setpoint {
        p = p.setpoint(sp, "setpoint");
    }
    p
}

/// Figs. 16 and 17: steady jaw speed against drive voltage, continuous amplifier and PWM.
pub fn dc_response(app: &Apparatus) -> Result<Vec<NamedFigure>> {
    use piezogrip_thesis::numbers::experiments::DEAD_ZONE;
    let mut out = Vec::new();
    for (name, kind, title) in [
        (
            "fig16",
            PowerStageKind::Linear,
            "Fig. 16 — DC response using the continuous amplifier",
        ),
        (
            "fig17",
            PowerStageKind::Pwm,
            "Fig. 17 — DC response using the PWM bridge amplifier",
        ),
    ] {
        let o = run(
            app,
            Scenario::DcResponse,
            ScenarioOptions {
                power_stage: Some(kind),
                ..ScenarioOptions::default()
            },
        )?;
        let dc = o
            .dc_curve
            .ok_or_else(|| Error::Other("no DC curve".into()))?;
        let u: Vec<f64> = dc.points.iter().map(|p| p.input).collect();
        let v: Vec<f64> = dc.points.iter().map(|p| p.jaw_speed * 1e3).collect();
        let fig = LinePlot::new(title, "Drive input u (V)").panel(
            Panel::new("Steady jaw speed (mm/s)")
                .trace(Curve::new("simulated apparatus", u, v).style(LineStyle::LinePoints))
                .h_line(RefLine::new(0.0, "")),
        );
        out.push(NamedFigure::new(
            name,
            "§3.1",
            &format!(
                "Staircase of drive voltage in free air; dead zone {:.2} V{}.",
                dc.dead_zone,
                if is_thesis(app) {
                    format!(
                        " (thesis: ≈ {DEAD_ZONE} V with the continuous amplifier, none with PWM)"
                    )
                } else {
                    String::new()
                }
            ),
            fig.into(),
        ));
    }
    Ok(out)
}

/// Fig. 18: open-loop drive-voltage steps of 7 V and 2 V.
pub fn open_loop(app: &Apparatus) -> Result<NamedFigure> {
    use piezogrip_thesis::numbers::experiments::{OPEN_LOOP_HIGH, OPEN_LOOP_LOW};
    let mut fig = LinePlot::new(
        "Fig. 18 — Experimental open-loop step responses (simulated)",
        "Time (s)",
    );
    for (part, step) in [("a", OPEN_LOOP_HIGH), ("b", OPEN_LOOP_LOW)] {
        let v = step.drive;
        let title = format!("{part}) {v} V step");
        let o = run(
            app,
            Scenario::OpenLoopStep,
            ScenarioOptions {
                voltage: Some(v),
                ..ScenarioOptions::default()
            },
        )?;
        let mv: Vec<f64> = o.trace.force_signal.iter().map(|x| x * 1e3).collect();
        let mut panel = Panel::new("Force signal (mV)")
            .title(title)
            .trace(Curve::new(format!("{v} V"), o.trace.time.clone(), mv));
        // The thesis's plateau is a line to compare with on its own apparatus only.
        if is_thesis(app) {
            let plateau = step.level * 1e3;
            panel = panel.h_line(RefLine::new(
                plateau,
                format!("thesis plateau {plateau:.0} mV"),
            ));
        }
        fig = fig.panel(panel);
    }
    Ok(NamedFigure::new(
        "fig18",
        "§3.1",
        if is_thesis(app) {
            "The force signal's response to drive-voltage steps with the jaws on the object; the thesis reads the plateau as the motor stalling."
        } else {
            "The force signal's response to drive-voltage steps with the jaws on the object (a plateau is the motor stalling against the object)."
        },
        fig.into(),
    ))
}

/// A simulated pencil-point-break record of the film (the apparatus's PVDF model: eq. (4), the
/// 1 MΩ / 10 pF network, the 2 kHz surface mode of an unloaded film), sampled at 1 MHz.
pub fn pencil_break(app: &Apparatus) -> Result<(Vec<f64>, Vec<f64>)> {
    let sensor = &app.pvdf;
    let main = sensor
        .transfer_function()
        .map_err(|e| Error::Other(e.to_string()))?;
    let surface = sensor
        .surface_transfer_function()
        .map_err(|e| Error::Other(e.to_string()))?;
    let dt = 1e-6;
    let n = 5001;
    let t0 = 2e-4;
    let step = -0.022; // 1 N unloading at 22 mV/N
    let a = StepModel::new(&main)?;
    let b = StepModel::new(&surface)?;
    let time: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
    let y: Vec<f64> = time
        .iter()
        .map(|&t| {
            let tau = t - t0;
            if tau < 0.0 {
                0.0
            } else {
                step * (a.value(tau) + b.value(tau))
            }
        })
        .collect();
    Ok((time, y))
}

/// Fig. 21: the simulated pencil-break record with the band-pass fitted to it.
pub fn sensor_record(app: &Apparatus) -> Result<NamedFigure> {
    let (t, y) = pencil_break(app)?;
    let rec = Record::from_samples(t.clone(), None, y.clone()).map_err(ident)?;
    let fit = fit_rate_sensor(
        &rec,
        &SensorFitOptions {
            second_mode: true,
            step: -0.022,
            ..SensorFitOptions::default()
        },
    )
    .map_err(ident)?;
    let s = fit.summary();
    let us: Vec<f64> = fit.series.time.iter().map(|v| v * 1e6).collect();
    let fig = LinePlot::new(
        "Fig. 21 — Step response of the PVDF sensor (simulated pencil break)",
        "Time (µs)",
    )
    .panel(
        Panel::new("Rate signal (V)")
            .trace(
                Curve::new("simulated record", us.clone(), fit.series.data.clone())
                    .style(LineStyle::Points),
            )
            .trace(Curve::new(
                "fitted band-pass (two modes)",
                us.clone(),
                fit.series.model.clone(),
            )),
    )
    .panel(Panel::residuals(
        "Residual (V)",
        us,
        fit.series.residual.clone(),
    ));
    // What the fit is checked against: this apparatus's own film model (eq. (4) on the
    // thesis's), its dominant pair.
    let own = app
        .pvdf
        .transfer_function()
        .ok()
        .and_then(|tf| tf.poles().ok())
        .and_then(|p| piezogrip_lti::dominant_pair(&p));
    Ok(NamedFigure::new(
        "fig21",
        "§3.2",
        &format!(
            "A 1 N unloading of the film through its buffer: the fast mode fitted at ωn = {:.0} rad/s, ζ = {:.3}{}, with the surface mode of the unloaded film.",
            s.natural_frequency,
            s.damping_ratio,
            match own {
                Some(d) => format!(
                    " ({} film model: {:.0} rad/s, ζ = {:.3})",
                    if is_thesis(app) {
                        "eq. (4), the thesis's"
                    } else {
                        "this apparatus's"
                    },
                    d.natural_frequency,
                    d.damping_ratio
                ),
                None => String::new(),
            }
        ),
        fig.into(),
    ))
}

/// Fig. 27: the thesis's Test 1 on the apparatus, K = 300 without and with ℓ = 25
/// ([`piezogrip_thesis::TEST1`]): an experiment of the thesis, run at its gains on any apparatus.
pub fn test1(app: &Apparatus) -> Result<NamedFigure> {
    let t = piezogrip_thesis::TEST1;
    let a = run(app, Scenario::ForceStep, analog(t.gain, 0.0))?;
    let b = run(app, Scenario::ForceStep, analog(t.gain, t.rate_gain))?;
    let fig = LinePlot::new(
        "Fig. 27 — Experimental overshoot prevention test (simulated)",
        "Time (s)",
    )
    .panel(force_panel(
        &a,
        "a) without rate feedback",
        &format!("K = {}, ℓ = 0", t.gain),
    ))
    .panel(force_panel(
        &b,
        "b) with rate feedback",
        &format!("K = {}, ℓ = {}", t.gain, t.rate_gain),
    ));
    Ok(NamedFigure::new(
        "fig27",
        "§4.2 Test 1",
        &format!(
            "Overshoot {:.1} % without and {:.1} % with rate feedback (ℓ = {}) at K = {}, the thesis's Test 1 gains.",
            a.summary.overshoot.unwrap_or(f64::NAN),
            b.summary.overshoot.unwrap_or(f64::NAN),
            t.rate_gain,
            t.gain
        ),
        fig.into(),
    ))
}

/// Fig. 28: Test 2 on the apparatus — gains raised together, and the best without rate feedback.
pub fn test2(app: &Apparatus, pd: (f64, f64), p_only: f64) -> Result<NamedFigure> {
    let a = run(app, Scenario::ForceStep, analog(pd.0, pd.1))?;
    let b = run(
        app,
        Scenario::ForceStep,
        ScenarioOptions {
            t_end: Some(6.0),
            ..analog(p_only, 0.0)
        },
    )?;
    let fig = LinePlot::new(
        "Fig. 28 — Experimental test of speed enhancement (simulated)",
        "Time (s)",
    )
    .panel(force_panel(
        &a,
        "a) feedforward and rate gains raised together",
        &format!("K = {:.0}, ℓ = {:.1}", pd.0, pd.1),
    ))
    .panel(force_panel(
        &b,
        "b) best response without rate feedback",
        &format!("K = {p_only:.0}, ℓ = 0"),
    ));
    Ok(NamedFigure::new(
        "fig28",
        "§4.2 Test 2",
        &format!(
            "Rise {:.0} ms with rate feedback against {:.0} ms for the fastest monotone response without{}.",
            a.summary.rise_time.unwrap_or(f64::NAN) * 1e3,
            b.summary.rise_time.unwrap_or(f64::NAN) * 1e3,
            if is_thesis(app) {
                use piezogrip_thesis::numbers::experiments::{TEST2_P_RISE, TEST2_PD_RISE};
                format!(
                    " (thesis: {:.0} ms and {} s)",
                    TEST2_PD_RISE * 1e3,
                    TEST2_P_RISE
                )
            } else {
                String::new()
            }
        ),
        fig.into(),
    ))
}

/// Fig. 29: the impact test without and with rate feedback at the same K.
pub fn impact(app: &Apparatus, gain: f64, rate_gain: f64) -> Result<NamedFigure> {
    let a = run(app, Scenario::Impact, analog(gain, 0.0))?;
    let b = run(app, Scenario::Impact, analog(gain, rate_gain))?;
    let mut fig = LinePlot::new("Fig. 29 — Experimental impact test (simulated)", "Time (s)")
        .panel(force_panel(
            &a,
            "a) without rate feedback",
            &format!("K = {gain:.0}, ℓ = 0"),
        ))
        .panel(force_panel(
            &b,
            "b) with rate feedback",
            &format!("K = {gain:.0}, ℓ = {rate_gain}"),
        ));
    if let Some(t) = a.first_contact_time {
        fig = fig.x_marker(RefLine::new(t, "first contact"));
    }
    let sp = a.summary.setpoint.unwrap_or(f64::NAN);
    Ok(NamedFigure::new(
        "fig29",
        "§4.2 Impact Test",
        &format!(
            "From wide open onto the object: peak {:.0} % of the setpoint with {} impact(s) and {} contact loss(es) without rate feedback; {:.0} % with it.",
            100.0 * a.summary.peak_force / sp,
            a.summary.impacts,
            a.summary.contact_losses,
            100.0 * b.summary.peak_force / sp
        ),
        fig.into(),
    ))
}

/// Rise time and overshoot against the digital controller's sample rate.
pub fn digital(sweep: &DigitalSweep) -> NamedFigure {
    let rates: Vec<f64> = sweep.rows.iter().map(|r| r.rate).collect();
    let rise: Vec<f64> = sweep
        .rows
        .iter()
        .map(|r| r.summary.rise_time.map_or(f64::NAN, |v| v * 1e3))
        .collect();
    let os: Vec<f64> = sweep
        .rows
        .iter()
        .map(|r| r.summary.overshoot.unwrap_or(f64::NAN))
        .collect();
    let mut rise_panel = Panel::new("Rise time (ms)").trace(
        Curve::new("digital PD (firmware)", rates.clone(), rise).style(LineStyle::LinePoints),
    );
    if let Some(a) = sweep.analog.rise_time {
        rise_panel = rise_panel.h_line(RefLine::new(a * 1e3, "analog PD of Fig. 1"));
    }
    let mut os_panel = Panel::new("Overshoot (%)")
        .trace(Curve::new("digital PD (firmware)", rates, os).style(LineStyle::LinePoints));
    if let Some(a) = sweep.analog.overshoot {
        os_panel = os_panel.h_line(RefLine::new(a, "analog PD of Fig. 1"));
    }
    let fig = LinePlot::new(
        format!(
            "Digital controller against sample rate (K = {}, ℓ = {})",
            sweep.gain, sweep.rate_gain
        ),
        "Sample rate (Hz)",
    )
    .x_scale(Scale::Log)
    .panel(rise_panel)
    .panel(os_panel);
    NamedFigure::new(
        "digital",
        "§5.1",
        &match sweep.lowest_within {
            Some(r) => format!(
                "The firmware matches the analog PD within 5 % (rise time and peak force) from {r:.0} Hz up."
            ),
            None => "No sampled rate comes within 5 % of the analog PD.".into(),
        },
        fig.into(),
    )
}

/// The grasp sequence on the apparatus.
pub fn grasp_figure(g: &GraspRun) -> NamedFigure {
    let mut fig = LinePlot::new(
        "Grasp sequence on the simulated gripper (§5.2.1)",
        "Time (s)",
    )
    .panel(
        Panel::new("Force (N)")
            .trace(Curve::new(
                "force",
                g.trace.time.clone(),
                g.trace.force.clone(),
            ))
            .setpoint(g.target, "target"),
    )
    .panel(Panel::new("Rate signal (V)").trace(Curve::new(
        "PVDF rate",
        g.trace.time.clone(),
        g.trace.rate_signal.clone(),
    )));
    for tr in &g.transitions {
        fig = fig.x_marker(RefLine::new(tr.time, tr.state.clone()));
    }
    NamedFigure::new(
        "grasp",
        "§5.2.1",
        &format!(
            "Approach, contact from the rate spike ({}, at {:.2} N), force control, hold with the motor off, release.",
            match g.latency {
                Some(l) if l < 0.0 => format!("{:.2} ms before the jaw touched", -l * 1e3),
                Some(l) => format!("{:.2} ms after the jaw touched", l * 1e3),
                None => "no touch recorded".into(),
            },
            g.force_at_detection.unwrap_or(f64::NAN)
        ),
        fig.into(),
    )
}

/// The plant fitted to the simulated open-loop 7 V step (before its plateau).
pub fn plant_fit(app: &Apparatus) -> Result<NamedFigure> {
    let o = run(
        app,
        Scenario::OpenLoopStep,
        ScenarioOptions {
            voltage: Some(7.0),
            ..ScenarioOptions::default()
        },
    )?;
    let rec = Record::from_samples(
        o.trace.time.clone(),
        Some(o.trace.control.clone()),
        o.trace.force_signal.clone(),
    )
    .map_err(ident)?;
    let step = StepRecord::from_record(&rec, &StepOptions::default()).map_err(ident)?;
    let fit = fit_plant(
        &[step],
        &PlantFitOptions {
            until_saturation: true,
            ..PlantFitOptions::default()
        },
    )
    .map_err(ident)?;
    let s: &Series = &fit.series[0];
    let mv = |v: &[f64]| v.iter().map(|x| x * 1e3).collect::<Vec<_>>();
    let fig = LinePlot::new(
        "Plant identified from the simulated 7 V step (§3.1, §5.1)",
        "Time (s)",
    )
    .panel(
        Panel::new("Force signal (mV)")
            .trace(
                Curve::new("simulated record", s.time.clone(), mv(&s.data))
                    .style(LineStyle::Points),
            )
            .trace(Curve::new(
                "fitted eq. (1) model",
                s.time.clone(),
                mv(&s.model),
            )),
    )
    .panel(Panel::residuals(
        "Residual (mV)",
        s.time.clone(),
        mv(&s.residual),
    ));
    Ok(NamedFigure::new(
        "fit_plant",
        "§3.1, §5.1",
        &format!(
            "Least-squares fit with the sensitivity functions as Jacobian: G(s) = {} (NRMSE {:.4}).",
            fit.summary().expression,
            fit.summary().fit.nrmse
        ),
        fig.into(),
    ))
}

/// Test 2's gains on the apparatus: the largest monotone proportional K, and the fastest
/// monotone (K, ℓ) of the simulator's search grid (the same searches as the experiments table).
pub fn test2_gains(app: &Apparatus) -> Result<((f64, f64), f64)> {
    use piezogrip_sim::experiments::{
        TEST2_PD_GAINS, TEST2_PD_RATE_GAINS, fastest_monotonic, largest_monotone_gain,
    };
    let pd_gains: Vec<(f64, f64)> = TEST2_PD_GAINS
        .iter()
        .flat_map(|&k| TEST2_PD_RATE_GAINS.iter().map(move |&l| (k, l)))
        .collect();
    let (p, pd) = rayon::join(
        || largest_monotone_gain(app, 10.0, 300.0, 7, 5.0),
        || fastest_monotonic(app, &pd_gains, 2.0),
    );
    let (k_p, _) = p.map_err(sim)?;
    let pd = pd
        .map_err(sim)?
        .ok_or_else(|| Error::Other("no monotone PD gains".into()))?;
    Ok(((pd.0, pd.1), k_p))
}

/// Every apparatus figure, in the thesis's order; the impact test at the gains of `data`
/// (the gripper's).
pub fn figures(app: &Apparatus, data: &ApparatusData) -> Result<Vec<NamedFigure>> {
    let (pd, p) = test2_gains(app)?;
    let mut out = dc_response(app)?;
    out.push(open_loop(app)?);
    out.push(sensor_record(app)?);
    out.push(test1(app)?);
    out.push(test2(app, pd, p)?);
    out.push(impact(app, data.gains.gain, data.gains.rate_gain)?);
    out.push(digital(&data.sweep));
    out.push(grasp_figure(&data.grasp));
    out.push(plant_fit(app)?);
    Ok(out)
}

/// The §4.2 table and the digital/grasp runs, for the report.
pub struct ApparatusData {
    /// The experiments table.
    pub claims: Vec<Claim>,
    /// The gains of the sample-rate sweep, the grasp and the impact test (the gripper's
    /// `[controller]` K and ℓ).
    pub gains: Gains,
    /// The sample-rate sweep.
    pub sweep: DigitalSweep,
    /// What the grasp ran with (its start gap, m, and its controller).
    pub grasp_options: GraspOptions,
    /// The grasp run.
    pub grasp: GraspRun,
}

/// Runs the experiments table, the digital sweep and a grasp, the last two at `gains` (the
/// gripper's K and ℓ).
pub fn data(app: &Apparatus, gains: Gains) -> Result<ApparatusData> {
    let claims = piezogrip_sim::experiments(app).map_err(sim)?;
    let sweep = digital_sweep(
        app,
        &[250.0, 500.0, 1000.0, 2000.0, 5000.0, 10000.0],
        LoopKind::Fig1,
        gains.gain,
        gains.rate_gain,
        0,
    )
    .map_err(sim)?;
    let mut grasp_options = GraspOptions::default();
    grasp_options.controller.gain = gains.gain as f32;
    grasp_options.controller.rate_gain = gains.rate_gain as f32;
    grasp_options.controller.allow_negative_rate_gain = gains.rate_gain < 0.0;
    let g = grasp(app, &grasp_options).map_err(sim)?;
    Ok(ApparatusData {
        claims,
        gains,
        sweep,
        grasp_options,
        grasp: g,
    })
}
