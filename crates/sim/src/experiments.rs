//! The §4.2 experiments table: each experimental claim of the thesis (§3.1's facts about the
//! apparatus, Figs. 16–18, and Chapter IV's Figs. 27–29) beside what the simulated apparatus
//! gives, with a verdict computed from the two.
//!
//! The thesis does not give the gains of Figs. 27–29; we choose them as the experimenter
//! describes:
//! - **Test 1** (Fig. 27): K = 300, the gain of the theoretical Test 1 that "responds with a
//!   moderate amount of overshoot", P-only and with ℓ = 25 (§4.1's rate gain);
//! - **Test 2** (Fig. 28): the best monotonic P-only response is the one at the largest K whose
//!   step response is monotonic ([`MONOTONE_TOLERANCE`]), found by bisection on K; the PD
//!   response is the fastest monotonic one over a grid of (K, ℓ) "increased together". Both rise
//!   times are those of the commanded step ([`Summary::rise_time_to_setpoint`]): on the apparatus
//!   the slow proportional loops are still creeping at the end of any finite record;
//! - **stability limit** (§3.1): the smallest K whose proportional step response ends in a
//!   sustained oscillation ([`oscillates`]), found by bisection;
//! - **Impact** (Fig. 29): Test 1's K = 300 with ℓ = 0 and ℓ = 25, from 8 mm open.
//!
//! Verdicts follow [`Verdict::compare`] (10 % / 30 % bands) for numbers read off a plot, equality
//! for yes/no claims, and stated bands where the thesis gives a bound ("more than 300 percent",
//! "without steady-state error"). Every number in a note is computed here; the linear-model
//! values come from eq. (3) through `lti` or from the [`Apparatus::linearized`] rig.

use crate::error::Result;
use crate::scenarios::{self, ControllerChoice};
use crate::summary::Summary;
use piezogrip_lti::search::{self, Scale, Steps};
use piezogrip_lti::{StepInfoOptions, stability_range, step_info};
use piezogrip_plant::reference::THESIS_STEP;
use piezogrip_plant::{Apparatus, PowerStageKind};
use piezogrip_thesis::numbers::experiments;
use piezogrip_thesis::{
    CRITICAL_GAIN, Claim, ForceLoop, LoopKind, STEP_FORCE, TEST1, TEST2, Value, Verdict,
};
use rayon::prelude::*;

/// PD gains K searched for Test 2's fastest monotonic response.
pub const TEST2_PD_GAINS: [f64; 5] = [300.0, 500.0, 800.0, 1200.0, 2000.0];
/// Rate gains ℓ searched with [`TEST2_PD_GAINS`].
pub const TEST2_PD_RATE_GAINS: [f64; 7] = [10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 60.0];
/// A response is monotonic when it never falls below its running maximum by more than this
/// fraction of the step: 1 % of the 2.27 N step is 23 mN, three times the gauge's noise (7 mN
/// rms), the smallest fall one would see on the thesis's oscilloscope.
pub const MONOTONE_TOLERANCE: f64 = 0.01;
/// A step response oscillates when the force's peak-to-peak over its last second exceeds this
/// fraction of the setpoint.
pub const OSCILLATION_THRESHOLD: f64 = 0.1;
/// Setpoints (N) searched for the impact test's peak ratio besides Test 1's 2.7 N: Fig. 29's
/// setpoint is not stated.
const IMPACT_SETPOINTS: [f64; 4] = [0.5, 1.0, 1.5, 2.0];

const FIG1: ControllerChoice = ControllerChoice::Analog {
    law: LoopKind::Fig1,
};

/// The thesis's step in newtons on `app`'s adder scale: (initial, setpoint).
fn step_forces(app: &Apparatus) -> (f64, f64) {
    let v = app.adder_volts_per_newton();
    (THESIS_STEP.0 / v, THESIS_STEP.1 / v)
}

/// Whether the Fig. 1 force step at (K, ℓ) is monotonic on `app` ([`MONOTONE_TOLERANCE`]).
pub fn is_monotone(app: &Apparatus, summary: &Summary) -> bool {
    let (f0, f1) = step_forces(app);
    summary.max_dip <= MONOTONE_TOLERANCE * (f1 - f0)
}

/// Whether the Fig. 1 force step at (K, ℓ) ends in a sustained oscillation over `t_end` (s), and
/// the force's peak-to-peak over the last second, N.
pub fn oscillates(app: &Apparatus, gain: f64, rate_gain: f64, t_end: f64) -> Result<(bool, f64)> {
    let run = scenarios::force_step(app, FIG1, gain, rate_gain, t_end, 1)?;
    let tr = &run.trace;
    let a = tr.time.partition_point(|&t| t < t_end - 1.0);
    let (lo, hi) = tr.force[a..]
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &f| {
            (l.min(f), h.max(f))
        });
    let pp = hi - lo;
    Ok((pp > OSCILLATION_THRESHOLD * step_forces(app).1, pp))
}

/// The proportional loop's stability limit on the apparatus: bisects K between `lo` (settles)
/// and `hi` (oscillates) `iterations` times (at most [`search::MAX_ITERATIONS`]; the shared
/// [`search::bisect`]), and returns the final bracket.
pub fn critical_gain(app: &Apparatus, lo: f64, hi: f64, iterations: usize) -> Result<(f64, f64)> {
    let br = search::bisect(lo, hi, Scale::Linear, Steps::fixed(iterations), |k| {
        Ok::<_, crate::Error>(!oscillates(app, k, 0.0, 3.0)?.0)
    })?;
    Ok((br.inside, br.outside))
}

/// Test 2's best proportional response: bisects K between `lo` (monotonic) and `hi` (not)
/// `iterations` times and returns the largest monotonic K found with its run's summary.
pub fn largest_monotone_gain(
    app: &Apparatus,
    lo: f64,
    hi: f64,
    iterations: usize,
    t_end: f64,
) -> Result<(f64, Summary)> {
    let mut best = scenarios::force_step(app, FIG1, lo, 0.0, t_end, 1)?.summary;
    let br = search::bisect(lo, hi, Scale::Linear, Steps::fixed(iterations), |k| {
        let s = scenarios::force_step(app, FIG1, k, 0.0, t_end, 1)?.summary;
        let monotone = is_monotone(app, &s);
        if monotone {
            best = s;
        }
        Ok::<_, crate::Error>(monotone)
    })?;
    Ok((br.inside, best))
}

/// Test 2's PD search: (K, ℓ, rise time to the setpoint) of the fastest monotonic Fig. 1 step
/// among `gains`, each run for `t_end` (s).
pub fn fastest_monotonic(
    app: &Apparatus,
    gains: &[(f64, f64)],
    t_end: f64,
) -> Result<Option<(f64, f64, f64)>> {
    let runs: Vec<Result<(f64, f64, Summary)>> = gains
        .par_iter()
        .map(|&(k, l)| {
            Ok((
                k,
                l,
                scenarios::force_step(app, FIG1, k, l, t_end, 1)?.summary,
            ))
        })
        .collect();
    let mut best: Option<(f64, f64, f64)> = None;
    for r in runs {
        let (k, l, s) = r?;
        if let Some(rise) = s.rise_time_to_setpoint
            && is_monotone(app, &s)
            && best.is_none_or(|b| rise < b.2)
        {
            best = Some((k, l, rise));
        }
    }
    Ok(best)
}

/// Steady-state error of a force step as a percentage of the commanded step (positive: short).
pub fn step_error_percent(app: &Apparatus, summary: &Summary) -> f64 {
    let (f0, f1) = step_forces(app);
    (f1 - summary.final_force) / (f1 - f0) * 100.0
}

/// The jaw's unloaded closing speed at full drive, m/s: the motor's steady speed for the
/// bridge's output voltage, through the transmission.
fn free_speed(app: &Apparatus) -> f64 {
    let m = &app.motor;
    let r = m.armature_resistance + app.power.series_resistance;
    (app.power.supply_voltage - app.power.switch_drop) * m.torque_constant
        / (r * m.viscous_friction + m.torque_constant.powi(2))
        * app.transmission()
}

fn num_or(v: Option<f64>, unit: &'static str, why: &str) -> Value {
    match v {
        Some(x) if x.is_finite() => Value::number(x, unit),
        _ => Value::undefined(why),
    }
}

fn bounded(
    id: &str,
    source: &str,
    quantity: &str,
    thesis: Value,
    model: Value,
    verdict: Verdict,
    note: String,
) -> Claim {
    Claim {
        id: id.into(),
        source: source.into(),
        quantity: quantity.into(),
        thesis,
        model,
        verdict,
        note,
    }
}

/// Runs every experiment and returns the table.
pub fn experiments(apparatus: &Apparatus) -> Result<Vec<Claim>> {
    experiments_with_progress(apparatus, &|_| {})
}

/// The groups of [`experiments`], in the order they run (what `progress` is told).
pub const EXPERIMENT_GROUPS: [&str; 6] = [
    "§3.1 dead zone",
    "§3.1 open-loop steps",
    "§4.1 closed-loop steps",
    "§4.2 Test 1",
    "§4.2 Test 2",
    "§4.2 impact",
];

/// [`experiments`], calling `progress` with the name of each group of
/// [`EXPERIMENT_GROUPS`] as it finishes.
pub fn experiments_with_progress(
    apparatus: &Apparatus,
    progress: &dyn Fn(&str),
) -> Result<Vec<Claim>> {
    let rig = Rig::new(apparatus);
    let [dc, open, closed_name, t1, t2, impact] = EXPERIMENT_GROUPS;
    let mut rows = dc_claims(&rig)?;
    progress(dc);
    rows.extend(open_loop_claims(&rig)?);
    progress(open);
    let (closed, p1, pd1) = closed_loop_claims(&rig)?;
    rows.extend(closed);
    progress(closed_name);
    rows.extend(test1_claims(&p1, &pd1)?);
    progress(t1);
    rows.extend(test2_claims(&rig)?);
    progress(t2);
    rows.extend(impact_claims(&rig)?);
    progress(impact);
    Ok(rows)
}

/// What every group of experiments runs on: the apparatus with each power stage and the
/// thesis's step on its adder scale.
struct Rig<'a> {
    /// The apparatus as given.
    apparatus: &'a Apparatus,
    /// With the PWM stage the thesis built (§2.1).
    app: Apparatus,
    /// With the continuous amplifier of Fig. 15.
    lin_app: Apparatus,
    /// The adder's scale, V/N.
    v_per_n: f64,
    /// The step's initial force, N.
    f0: f64,
    /// The step's setpoint, N.
    setpoint: f64,
}

impl<'a> Rig<'a> {
    fn new(apparatus: &'a Apparatus) -> Self {
        let app = apparatus.with_power_stage(PowerStageKind::Pwm);
        let lin_app = apparatus.with_power_stage(PowerStageKind::Linear);
        let v_per_n = app.adder_volts_per_newton();
        let (f0, setpoint) = step_forces(&app);
        Self {
            apparatus,
            app,
            lin_app,
            v_per_n,
            f0,
            setpoint,
        }
    }
}

/// §3.1, Figs. 16–17: the dead zone of the continuous amplifier, and the PWM without it.
fn dc_claims(rig: &Rig<'_>) -> Result<Vec<Claim>> {
    let app = &rig.app;
    let (dc_lin, _) = scenarios::dc_response(&rig.lin_app, 0.4, 1)?;
    let (dc_pwm, _) = scenarios::dc_response(app, 0.4, 1)?;
    let levels = scenarios::dc_levels();
    let resolution = levels
        .get(1)
        .zip(levels.first())
        .map_or(f64::NAN, |(b, a)| b - a);
    Ok(vec![
        Claim::numeric(
            "dc.linear.dead_zone",
            "§3.1, Fig. 16",
            "dead zone of the continuous amplifier",
            experiments::DEAD_ZONE,
            Value::number(dc_lin.dead_zone, "V"),
            "V",
            format!(
                "brush film ({:.1} V) plus break-away friction ({:.2} V); staircase resolution {resolution:.2} V",
                app.motor.brush_drop,
                app.gearbox.static_torque
                    * (app.motor.armature_resistance + app.power.series_resistance)
                    / app.motor.torque_constant
            ),
        ),
        Claim::flag(
            "dc.pwm.no_dead_zone",
            "§3.1, Fig. 17",
            "the PWM removes the dead zone (start voltage below a quarter of the continuous amplifier's)",
            true,
            dc_pwm.dead_zone < 0.25 * dc_lin.dead_zone,
            format!(
                "PWM starts at {:.2} V: every pulse breaks the brush film and carries the full 1 A, which no static friction holds",
                dc_pwm.dead_zone
            ),
        ),
    ])
}

/// §3.1, Fig. 18: the open-loop steps at two drive voltages.
fn open_loop_claims(rig: &Rig<'_>) -> Result<Vec<Claim>> {
    let (app, v_per_n) = (&rig.app, rig.v_per_n);
    let (high, low) = (experiments::OPEN_LOOP_HIGH, experiments::OPEN_LOOP_LOW);
    let t_end = experiments::OPEN_LOOP_SATURATION_TIME;
    // "Saturated": moves < 3 % over the last 0.5 s of the record.
    let t_half = t_end - 0.5;
    let at = |run: &crate::Run, t: f64| {
        let tr = &run.trace;
        tr.force_signal[tr.time.partition_point(|&x| x < t).min(tr.len() - 1)]
    };
    let (ol7, ol2) = rayon::join(
        || scenarios::open_loop_step(app, high.drive, t_end, 1),
        || scenarios::open_loop_step(app, low.drive, t_end, 1),
    );
    let (ol7, ol2) = (ol7?, ol2?);
    let (v7, v7_half, v2) = (at(&ol7, t_end), at(&ol7, t_half), at(&ol2, t_end));
    let clutch = app.linkage.force_limit * v_per_n;
    let mut rows = vec![Claim::flag(
        "ol.7v.saturates",
        "§3.1, Fig. 18a",
        &format!(
            "the {} V response has saturated within {t_end} s (it moves < 3 % over the last 0.5 s)",
            high.drive
        ),
        true,
        (v7 - v7_half).abs() < 0.03 * v7.abs(),
        format!(
            "{:.0} mV at {t_half} s, {:.0} mV at {t_end} s: at the {:.0} N slip clutch ({:.0} mV), not at a motor stall",
            v7_half * 1e3,
            v7 * 1e3,
            app.linkage.force_limit,
            clutch * 1e3
        ),
    )];
    rows.push(Claim::flag(
        "ol.2v.lower",
        "§3.1, Fig. 18b",
        &format!(
            "the {} V response rises more slowly and stays below the {} V response",
            low.drive, high.drive
        ),
        true,
        v2 < v7 && at(&ol2, 0.5) < at(&ol7, 0.5),
        format!(
            "{:.0} mV at 0.5 s and {:.0} mV at {t_end} s, against {:.0} and {:.0} mV",
            at(&ol2, 0.5) * 1e3,
            v2 * 1e3,
            at(&ol7, 0.5) * 1e3,
            v7 * 1e3
        ),
    ));
    let v2_half = at(&ol2, t_half);
    let saturated2 = (v2 - v2_half).abs() < 0.03 * v2.abs();
    rows.push(Claim::flag(
        "ol.2v.saturates",
        "§3.1, Fig. 18b",
        &format!(
            "the {} V response saturates within {t_end} s (it moves < 3 % over the last 0.5 s)",
            low.drive
        ),
        true,
        saturated2,
        format!(
            "{:.0} mV at {t_half} s, {:.0} mV at {t_end} s: the ratcheting drive keeps closing toward the clutch",
            v2_half * 1e3,
            v2 * 1e3
        ),
    ));
    // What Fig. 18's plateaus would mean as motor stalls: c N per volt of drive, and a
    // proportional loop stopping where c·K·v_per_n·(r − F) = F.
    let k1 = TEST1.gain;
    let c = high.level / v_per_n / high.drive;
    let droop = 100.0 / (1.0 + c * v_per_n * k1);
    let ratchet = app.gearbox.static_efficiency
        * app.motor.torque_constant
        * (app.power.supply_voltage - app.power.switch_drop)
        / (app.motor.armature_resistance + app.power.series_resistance)
        / app.transmission();
    let stall_note = format!(
        "read as a motor stall, {:.0} mV for {} V is {c:.2} N/V, and a loop on such a drive stops at F/r = α/(1 + α), α = {:.4}·K: {droop:.0} % short at K = {k1}, against §3.1's tracking without steady-state error; here the PWM's full-current pulses ratchet the self-locking drive up to {:.0} N, past the {:.0} N clutch",
        high.level * 1e3,
        high.drive,
        c * v_per_n,
        ratchet,
        app.linkage.force_limit
    );
    rows.push(Claim::numeric(
        "ol.7v.level",
        "§3.1, Fig. 18a",
        &format!("force signal {t_end} s after a {} V step", high.drive),
        high.level,
        Value::number(v7, "V"),
        "V",
        stall_note,
    ));
    rows.push(Claim::numeric(
        "ol.2v.level",
        "§3.1, Fig. 18b",
        &format!("force signal {t_end} s after a {} V step", low.drive),
        low.level,
        Value::number(v2, "V"),
        "V",
        format!(
            "the {} V drive ratchets toward the same clutch limit, more slowly",
            low.drive
        ),
    ));
    rows.push(Claim::numeric(
        "ol.ratio",
        "§3.1, Fig. 18",
        &format!(
            "ratio of the {} V and {} V plateaus ({:.0} mV / {:.0} mV)",
            high.drive,
            low.drive,
            high.level * 1e3,
            low.level * 1e3
        ),
        high.level / low.level,
        if saturated2 {
            Value::number(v7 / v2, "")
        } else {
            Value::undefined(format!(
                "the {} V response has no plateau within {t_end} s",
                low.drive
            ))
        },
        "",
        format!(
            "a stall proportional to the drive would give {}/{}; this drive stalls only at the clutch",
            high.drive, low.drive
        ),
    ));
    Ok(rows)
}

/// §3.1's closed-loop facts: tracking without steady-state error, instability above K ≈ 500.
/// Also returns Test 1's two force steps, which [`test1_claims`] reads.
fn closed_loop_claims(rig: &Rig<'_>) -> Result<(Vec<Claim>, crate::Run, crate::Run)> {
    let (app, setpoint) = (&rig.app, rig.setpoint);
    let (k1, l1) = (TEST1.gain, TEST1.rate_gain);
    let (p1, pd1) = rayon::join(
        || scenarios::force_step(app, FIG1, k1, 0.0, 2.0, 1),
        || scenarios::force_step(app, FIG1, k1, l1, 2.0, 1),
    );
    let (p1, pd1) = (p1?, pd1?);
    let (e_p, e_pd) = (
        step_error_percent(app, &p1.summary),
        step_error_percent(app, &pd1.summary),
    );
    let e_max = if e_p.abs() > e_pd.abs() { e_p } else { e_pd };
    let (f0, f1) = STEP_FORCE;
    let mut rows = vec![bounded(
        "closed.steady_state_error",
        "§3.1",
        &format!(
            "steady-state error of the {f0} → {f1} N step, % of the step (\"can track step inputs without steady-state error\"; ≤ 3 % counts)"
        ),
        Value::number(experiments::STEADY_STATE_ERROR, "%"),
        Value::number(e_max, "%"),
        if e_max.abs() <= 3.0 {
            Verdict::Reproduced
        } else if e_max.abs() <= 6.0 {
            Verdict::Approximate
        } else {
            Verdict::NotReproduced
        },
        format!(
            "K = {k1}: {e_p:.1} % without and {e_pd:.1} % with ℓ = {l1} after 2 s; the full-current PWM pulses break the self-locking drive's friction at any duty, so the loop keeps closing until u = 0"
        ),
    )];
    let (lo, hi) = critical_gain(app, 300.0, 1000.0, 6)?;
    let k_crit = 0.5 * (lo + hi);
    let (a, b) = ForceLoop::thesis(LoopKind::Fig1, 1.0, 0.0).locus_polys();
    let linear_crit = stability_range(&a, &b, 1.0, 1e5)?.and_then(|r| r.upper);
    rows.push(Claim::numeric(
        "closed.critical_gain",
        "§3.1",
        "feedforward gain above which the proportional loop becomes unstable (sustained oscillation of the force step)",
        CRITICAL_GAIN,
        Value::number(k_crit, ""),
        "",
        format!(
            "onset between K = {lo:.0} and {hi:.0}; eq. (3) as printed goes unstable only at K = {}: the contact stiffens {:.1}-fold between first touch and {setpoint:.1} N",
            linear_crit.map_or("—".into(), |k| format!("{k:.0}")),
            1.0 + app.object.stiffening * setpoint
        ),
    ));
    Ok((rows, p1, pd1))
}

/// §4.2 Test 1, Fig. 27: overshoot suppression at Test 1's gains, from the runs `p1` (ℓ = 0)
/// and `pd1` (Test 1's ℓ).
fn test1_claims(p1: &crate::Run, pd1: &crate::Run) -> Result<Vec<Claim>> {
    let (k1, l1) = (TEST1.gain, TEST1.rate_gain);
    let opts = StepInfoOptions::default();
    let lin_p = step_info(
        &ForceLoop::thesis(LoopKind::Fig1, k1, 0.0).closed_loop()?,
        &opts,
    )?;
    let lin_pd = step_info(
        &ForceLoop::thesis(LoopKind::Fig1, k1, l1).closed_loop()?,
        &opts,
    )?;
    let sim_os = p1.summary.overshoot.unwrap_or(0.0);
    let mut rows = vec![Claim::flag(
        "test1.p.larger_oscillation",
        "§4.2 Test 1, Fig. 27a",
        &format!("P-only (K = {k1}) oscillates more than the linear model"),
        true,
        sim_os > lin_p.overshoot,
        format!(
            "overshoot {sim_os:.1} % (of the step to the final force) vs {:.1} % for eq. (3)",
            lin_p.overshoot
        ),
    )];
    let pd_os = pd1.summary.overshoot.unwrap_or(f64::NAN);
    rows.push(Claim::flag(
        "test1.pd.no_overshoot",
        "§4.2 Test 1, Fig. 27b",
        &format!("with ℓ = {l1} the overshoot is suppressed (< 2 %)"),
        true,
        pd_os < 2.0,
        format!("overshoot {pd_os:.2} %"),
    ));
    let ratio = match (pd1.summary.rise_time, p1.summary.rise_time) {
        (Some(a), Some(b)) => Some(a / b),
        _ => None,
    };
    rows.push(Claim::numeric(
        "test1.pd.rise_ratio",
        "§4.2 Test 1, Fig. 27",
        &format!(
            "rise time with ℓ = {l1} over rise time without (\"virtually unaffected\")"
        ),
        experiments::TEST1_RISE_RATIO,
        num_or(ratio, "", "a rise time is undefined"),
        "",
        {
            // The thesis does not define its rise time; give the other usual readings.
            let other = |lo: f64, hi: f64| {
                let rise = |r: &crate::Run| {
                    r.record
                        .rise_between(r.step_time, r.summary.final_force, lo, hi)
                };
                match (rise(pd1), rise(p1)) {
                    (Some(a), Some(b)) => format!("{:.2}", a / b),
                    _ => "undefined".into(),
                }
            };
            format!(
                "10–90 % of the final force; 0–90 %: {}, 5–95 %: {}. eq. (3) itself gives {:.2}: the rate feedback that removes the overshoot also slows the rise",
                other(0.0, 0.9),
                other(0.05, 0.95),
                lin_pd.rise_time / lin_p.rise_time
            )
        },
    ));
    Ok(rows)
}

/// §4.2 Test 2, Fig. 28: the best monotonic response without and with rate feedback.
fn test2_claims(rig: &Rig<'_>) -> Result<Vec<Claim>> {
    let (app, f0, setpoint) = (&rig.app, rig.f0, rig.setpoint);
    let pd_gains: Vec<(f64, f64)> = TEST2_PD_GAINS
        .iter()
        .flat_map(|&k| TEST2_PD_RATE_GAINS.iter().map(move |&l| (k, l)))
        .collect();
    let (best_p, best_pd) = rayon::join(
        || largest_monotone_gain(app, 10.0, 300.0, 7, 5.0),
        || fastest_monotonic(app, &pd_gains, 2.0),
    );
    let ((k_mono, s_mono), best_pd) = (best_p?, best_pd?);
    let p_rise = s_mono.rise_time_to_setpoint;
    let mut rows = vec![Claim::numeric(
        "test2.p.best_rise",
        "§4.2 Test 2, Fig. 28b",
        "rise time of the best monotonic P-only response",
        experiments::TEST2_P_RISE,
        num_or(
            p_rise,
            "s",
            "the best monotonic gain does not reach 90 % of the step",
        ),
        "s",
        format!(
            "largest monotonic K = {k_mono:.0} (dip {:.1} % of the step); near the setpoint the drive ratchets forward pulse by pulse, so the last part of the rise is a slow creep",
            s_mono.max_dip / (setpoint - f0) * 100.0
        ),
    )];
    rows.push(Claim::numeric(
        "test2.pd.best_rise",
        "§4.2 Test 2, Fig. 28a",
        "minimum rise time with K and ℓ increased together",
        experiments::TEST2_PD_RISE,
        num_or(best_pd.map(|b| b.2), "s", "no monotonic gain pair"),
        "s",
        match best_pd {
            Some((k, l, _)) => format!(
                "best at K = {k}, ℓ = {l}: with u at the {:.0} V rail the jaw closes at {:.0} mm/s, and the contact is stiffer at the setpoint than eq. (3)",
                app.power.supply_voltage,
                free_speed(app) * 1e3
            ),
            None => "no gain pair in the sweep is monotonic".into(),
        },
    ));
    let speedup = match (p_rise, best_pd) {
        (Some(p), Some(d)) => Some(p / d.2),
        _ => None,
    };
    rows.push(Claim::flag(
        "test2.speedup",
        "§4.2 Test 2",
        "rate feedback improves the response time by more than an order of magnitude",
        true,
        speedup.is_some_and(|s| s > experiments::SPEEDUP),
        match speedup {
            Some(s) => format!(
                "{s:.0}× (thesis: {} s / {:.0} ms = {:.0}×)",
                experiments::TEST2_P_RISE,
                experiments::TEST2_PD_RISE * 1e3,
                experiments::TEST2_P_RISE / experiments::TEST2_PD_RISE
            ),
            None => "a rise time is undefined".into(),
        },
    ));
    Ok(rows)
}

/// §4.2 Impact Test, Fig. 29: closing from open onto the object at Test 1's K.
fn impact_claims(rig: &Rig<'_>) -> Result<Vec<Claim>> {
    let (app, setpoint) = (&rig.app, rig.setpoint);
    let (k1, l1) = (TEST1.gain, TEST1.rate_gain);
    let gap = scenarios::DEFAULT_GAP;
    let lin = rig.apparatus.linearized();
    let (ip, (ipd, ilin)) = rayon::join(
        || scenarios::impact(app, FIG1, k1, 0.0, gap, 3.0, 1),
        || {
            rayon::join(
                || scenarios::impact(app, FIG1, k1, l1, gap, 3.0, 1),
                || scenarios::impact(&lin, FIG1, k1, 0.0, gap, 1.0, 1),
            )
        },
    );
    let (ip, ipd, ilin) = (ip?, ipd?, ilin?);
    let peak_ratio = ip.summary.peak_force / setpoint;
    // The thesis does not give Fig. 29's setpoint or gain: search both, so the verdict does not
    // hang on the 2.7 N and K = 300 read from Test 1.
    let k2 = TEST2.gain;
    let grid: Vec<(f64, f64)> = [k1, k2]
        .iter()
        .flat_map(|&k| IMPACT_SETPOINTS.iter().map(move |&f| (k, f)))
        .collect();
    let searched = grid
        .par_iter()
        .map(|&(k, f)| {
            scenarios::impact_to(app, FIG1, k, 0.0, f, gap, 3.0, 1)
                .map(|r| (r.summary.peak_force / f, k, f))
        })
        .collect::<Result<Vec<_>>>()?;
    let (best_ratio, best_k, best_f) = searched.iter().copied().fold(
        (peak_ratio, k1, setpoint),
        |a, b| if b.0 > a.0 { b } else { a },
    );
    let bound = experiments::IMPACT_P_PEAK_RATIO;
    let mut rows = vec![bounded(
        "impact.p.peak",
        "§4.2 Impact Test, Fig. 29a",
        &format!(
            "P-only peak force over the setpoint (\"more than {:.0} percent\")",
            100.0 * bound
        ),
        Value::number(bound, ""),
        Value::number(peak_ratio, ""),
        if peak_ratio > bound {
            Verdict::Reproduced
        } else if peak_ratio > 0.7 * bound {
            Verdict::Approximate
        } else {
            Verdict::NotReproduced
        },
        format!(
            "eq. (3)'s linear rig gives {:.2}: the force rises at eq. (3)'s gain × {:.0} V and the drive stops within its 100 and 50 rad/s lags once u falls; the stiffening contact adds the rest. Fig. 29's setpoint and K are not given: over {:.1}–{:.1} N and K = {k1}, {k2} the largest is {:.2} (K = {best_k}, {best_f:.2} N)",
            ilin.summary.peak_force / setpoint,
            app.power.supply_voltage,
            IMPACT_SETPOINTS[0],
            setpoint,
            best_ratio
        ),
    )];
    rows.push(Claim::flag(
        "impact.p.rebound",
        "§4.2 Impact Test, Fig. 29a",
        "P-only rebounds, loses contact and strikes again",
        true,
        ip.summary.contact_losses >= 1 && ip.summary.impacts >= 2,
        format!(
            "{} impact(s), {} contact loss(es): the retreat after a {:.0} % peak stops before the force reaches zero",
            ip.summary.impacts,
            ip.summary.contact_losses,
            peak_ratio * 100.0
        ),
    ));
    let settle_after = |r: &crate::Run| match (r.summary.settling_time, r.first_contact_time) {
        (Some(s), Some(c)) => Some(s - c),
        _ => None,
    };
    // The thesis does not define its settling time: give the 5 % and 10 % bands beside the 2 %
    // band the verdict uses (python-control's default, as in the §4.1 table).
    let wider = |r: &crate::Run| {
        let c = r.first_contact_time.unwrap_or(0.0);
        let at = |band: f64| match r.record.step_metrics(
            r.step_time,
            r.summary.setpoint,
            &StepInfoOptions {
                settling_band: band,
                ..StepInfoOptions::default()
            },
        ) {
            crate::summary::StepMetrics::Settled(info) => {
                format!("{:.0} ms", (info.settling_time - c) * 1e3)
            }
            _ => "not settled".into(),
        };
        format!("5 % band: {}, 10 %: {}", at(0.05), at(0.10))
    };
    rows.push(Claim::numeric(
        "impact.p.settling",
        "§4.2 Impact Test, Fig. 29a",
        "P-only: damped by friction after (s from impact)",
        experiments::IMPACT_P_SETTLING,
        num_or(settle_after(&ip), "s", "does not settle"),
        "s",
        format!(
            "2 % band around the final force, from first contact ({})",
            wider(&ip)
        ),
    ));
    let ipd_os = ipd.summary.overshoot.unwrap_or(f64::NAN);
    let few = experiments::IMPACT_PD_OVERSHOOT;
    rows.push(Claim::flag(
        "impact.pd.overshoot",
        "§4.2 Impact Test, Fig. 29b",
        &format!(
            "PD at the same K \"exhibits only a few percent overshoot\" (≤ {few:.0} %)"
        ),
        true,
        ipd_os <= few,
        format!(
            "overshoot {ipd_os:.1} % beyond the final force; peak {:.2} N = {:.0} % of the setpoint",
            ipd.summary.peak_force,
            ipd.summary.peak_force / setpoint * 100.0
        ),
    ));
    let lin_pd = step_info(
        &ForceLoop::thesis(LoopKind::Fig1, k1, l1).closed_loop()?,
        &StepInfoOptions::default(),
    )?;
    rows.push(Claim::numeric(
        "impact.pd.settling",
        "§4.2 Impact Test, Fig. 29b",
        "PD settling time after impact",
        experiments::IMPACT_PD_SETTLING,
        num_or(settle_after(&ipd), "s", "does not settle"),
        "s",
        format!(
            "2 % band around the final force, from first contact ({}); eq. (3)'s own PD step at K = {k1}, ℓ = {l1} needs {:.0} ms in the 2 % band (the slow closed-loop pole beside its zero at 5.2 rad/s)",
            wider(&ipd),
            lin_pd.settling_time * 1e3
        ),
    ));
    Ok(rows)
}
