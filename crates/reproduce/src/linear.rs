//! §4.1 and the abstract, recomputed from the printed models (`piezogrip reproduce`).
//!
//! Every quantitative claim of the theoretical results is evaluated on eq. (3) and eq. (4) under
//! the standard (python-control / MATLAB) definitions and set beside the thesis's number. Where
//! they differ the table says so; the definition matrix then asks whether another reading of
//! "rise time", "settling time" or "monotonic" explains the thesis's numbers, and the notes give
//! the gain scale each claim would need — if one printed model had produced them all, those
//! scales would agree.

use crate::error::Result;
use piezogrip_lti::{
    Poly, StepInfoOptions, StepModel, Trace, TransferFunction, check_settles, default_grid,
    dominant_pair, locus_features, margins, stability_range,
};
use piezogrip_thesis::{Claim, ForceLoop, LoopKind, Value, Verdict};
use piezogrip_tune::{Constraint, GainBox, Objective, Problem, tune_linear};

/// Inputs of the reproduction.
#[derive(Debug, Clone)]
pub struct Options {
    /// `G(s)`; the thesis's eq. (3) by default.
    pub plant: TransferFunction,
    /// `R(s)`; the thesis's eq. (4) by default.
    pub rate_sensor: TransferFunction,
    /// Scale the plant gain so that the proportional loop's critical gain is the thesis's 500.
    pub calibrate: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            plant: piezogrip_thesis::plant(),
            rate_sensor: piezogrip_thesis::rate_sensor(),
            calibrate: false,
        }
    }
}

/// A rise-time definition of the matrix.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RiseDefinition {
    /// Label, e.g. `"10–90 %"`.
    pub label: &'static str,
    /// Lower and upper fractions of the final value.
    pub limits: (f64, f64),
}

/// The rise-time definitions compared.
pub const RISE_DEFINITIONS: [RiseDefinition; 4] = [
    RiseDefinition {
        label: "10–90 %",
        limits: (0.1, 0.9),
    },
    RiseDefinition {
        label: "5–95 %",
        limits: (0.05, 0.95),
    },
    RiseDefinition {
        label: "0–90 %",
        limits: (0.0, 0.9),
    },
    RiseDefinition {
        label: "0–100 %",
        limits: (0.0, 1.0),
    },
];

/// The settling bands compared (fractions of the final value).
pub const SETTLING_BANDS: [f64; 3] = [0.02, 0.05, 0.10];

/// What "monotonic" is taken to mean.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Monotonic {
    /// No overshoot: `y ≤ y∞` throughout.
    ZeroOvershoot,
    /// `dy/dt ≥ 0` throughout — the literal "monotonically increasing" of §4.1 Test 2.
    NonDecreasing,
}

impl Monotonic {
    fn label(self) -> &'static str {
        match self {
            Monotonic::ZeroOvershoot => "zero overshoot",
            Monotonic::NonDecreasing => "dy/dt ≥ 0",
        }
    }
    fn constraint(self) -> Constraint {
        match self {
            Monotonic::ZeroOvershoot => Constraint::MaxOvershoot(0.0),
            Monotonic::NonDecreasing => Constraint::Monotonic,
        }
    }
}

/// One cell of the definition matrix.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Cell {
    /// Which configuration (`"Test 1, K=300, ℓ=0"`).
    pub case: String,
    /// Which definition (`"10–90 %"`, `"2 %"`).
    pub definition: String,
    /// The thesis's value, where it states one for this case.
    pub thesis: Option<f64>,
    /// The model's value (s), or why there is none.
    pub model: Value,
}

/// A reading of the thesis's words and how well it explains its numbers.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Reading {
    /// What is being read (`"rise time"`, `"settling time"`).
    pub quantity: String,
    /// The definition.
    pub definition: String,
    /// Mean `|ln(model/thesis)|` over the claims it affects, as a percentage (`100·(e^x − 1)`).
    pub mean_error_pct: f64,
    /// Whether this is the best reading for the quantity.
    pub best: bool,
}

/// The definition matrix.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DefinitionMatrix {
    /// Rise times under each rise definition (and, for the best proportional response, each
    /// reading of "monotonic").
    pub rise: Vec<Cell>,
    /// Settling times under each band.
    pub settling: Vec<Cell>,
    /// Readings ranked.
    pub readings: Vec<Reading>,
}

impl DefinitionMatrix {
    /// The readings sorted by quantity, then by how well they explain the thesis's numbers, as
    /// table rows: quantity, reading, mean error, and "best" on the best of each quantity.
    pub fn ranked_rows(&self) -> Vec<Vec<String>> {
        let mut readings = self.readings.clone();
        readings.sort_by(|a, b| {
            a.quantity
                .cmp(&b.quantity)
                .then(a.mean_error_pct.total_cmp(&b.mean_error_pct))
        });
        readings
            .iter()
            .map(|x| {
                vec![
                    x.quantity.clone(),
                    x.definition.clone(),
                    if x.mean_error_pct.is_finite() {
                        format!("{:.0} %", x.mean_error_pct)
                    } else {
                        "undefined".into()
                    },
                    if x.best { "best".into() } else { String::new() },
                ]
            })
            .collect()
    }
}

/// The whole reproduction.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Reproduction {
    /// The plant used, as an expression.
    pub plant: String,
    /// The rate sensor used.
    pub rate_sensor: String,
    /// Factor applied to the plant gain (1 unless calibrated).
    pub plant_gain_scale: f64,
    /// The proportional loop's critical gain of the model used (Routh–Hurwitz).
    pub critical_gain: f64,
    /// The claims, in the thesis's order.
    pub claims: Vec<Claim>,
    /// Alternative definitions.
    pub definitions: DefinitionMatrix,
    /// The gain scale each proportional-loop claim would need (explains the disagreements).
    pub scales: Vec<ScaleNeeded>,
    /// The critical gain as each real pole of the plant moves (explains §3.1's 500).
    pub last_pole: Vec<LastPole>,
    /// Conclusions in words.
    pub notes: Vec<String>,
}

/// What the critical gain becomes when one pole of `G` moves, the others, the zeros and the
/// low-frequency (velocity) gain held: the thesis placed "the last pole" by Routh–Hurwitz so that
/// K = 500 is critical (§3.1), "then scaled".
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LastPole {
    /// The printed pole that is moved (rad/s, as a positive number).
    pub printed: f64,
    /// Where it must be for a critical gain of 500 with the velocity gain held, if anywhere.
    pub for_critical_500: Option<f64>,
    /// The smallest critical gain any position of this pole gives, and where (rad/s).
    pub lowest_critical_gain: (f64, f64),
}

/// The plant-gain scale that would make one claim come out exactly.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ScaleNeeded {
    /// The claim.
    pub claim: String,
    /// The scale factor on the printed `G`, or `None` if no scale in (0.05, 20) achieves it.
    pub scale: Option<f64>,
}

/// The thesis's values (§4.1, §3.1, the abstract) with their sources.
mod thesis {
    pub const CRITICAL_GAIN: f64 = 500.0; // §3.1
    pub const T1_P_OVERSHOOT: f64 = 25.0; // §4.1 Test 1, Fig. 24a
    pub const T1_P_SETTLING: f64 = 0.200;
    pub const T1_PD_SETTLING: f64 = 0.150; // Fig. 24b
    pub const T2_P_OVERSHOOT: f64 = 60.0; // §4.1 Test 2, Fig. 25a
    pub const T2_P_SETTLING: f64 = 0.700;
    pub const T2_PD_RISE: f64 = 0.060; // Fig. 25b
    pub const BEST_P_RISE: f64 = 0.500; // Fig. 25c
    pub const ZETA_P_300: f64 = 0.322; // §4.1, Fig. 26
    pub const ZETA_P_500: f64 = 0.213;
    pub const ZETA_PD_300: f64 = 0.625;
    pub const ZETA_PD_500: f64 = 0.608;
    pub const ZETA_P_CHANGE: f64 = 40.0;
    pub const ZETA_PD_CHANGE: f64 = 3.0;
    pub const SENSITIVITY_RATIO: f64 = 13.0;
    pub const ABSTRACT_RISE_IMPROVEMENT: f64 = 900.0; // abstract
    pub const ABSTRACT_OVERSHOOT_REDUCTION: f64 = 300.0;
}

/// A configuration's metrics under one set of definitions.
struct Case {
    model: StepModel,
    steady: Option<f64>,
    failure: Option<String>,
}

impl Case {
    fn new(fl: &ForceLoop) -> Result<Self> {
        let tf = fl.closed_loop()?;
        let model = StepModel::new(&tf)?;
        let (steady, failure) = match check_settles(&model) {
            Ok(y) => (Some(y), None),
            Err(e) => (None, Some(short(&e))),
        };
        Ok(Self {
            model,
            steady,
            failure,
        })
    }

    fn info(&self, opts: &StepInfoOptions) -> std::result::Result<piezogrip_lti::StepInfo, String> {
        let yf = self
            .steady
            .ok_or_else(|| self.failure.clone().unwrap_or_default())?;
        let grid = default_grid(&self.model).map_err(|e| short(&e))?;
        let y = self.model.sample(grid.dt(), grid.len());
        Trace::on_grid(&grid, &y, &self.model)
            .and_then(|t| t.step_info(yf, opts))
            .map_err(|e| short(&e))
    }

    fn value<F: Fn(&piezogrip_lti::StepInfo) -> f64>(
        &self,
        opts: &StepInfoOptions,
        f: F,
        unit: &'static str,
    ) -> Value {
        match self.info(opts) {
            Ok(i) => Value::number(f(&i), unit),
            Err(e) => Value::undefined(e),
        }
    }

    fn non_decreasing(&self) -> Option<bool> {
        self.steady?;
        let grid = default_grid(&self.model).ok()?;
        let d = self.model.sample_derivative(grid.dt(), grid.len());
        let scale = d.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        Some(d.iter().all(|&v| v >= -1e-9 * scale))
    }

    /// The largest fall of the response after any earlier value, as a fraction of `y∞` (0 for
    /// a non-decreasing response).
    fn largest_dip(&self) -> Option<f64> {
        let yf = self.steady?;
        let grid = default_grid(&self.model).ok()?;
        let y = self.model.sample(grid.dt(), grid.len());
        let mut top = f64::NEG_INFINITY;
        let mut dip = 0.0_f64;
        for v in y {
            top = top.max(v);
            dip = dip.max(top - v);
        }
        Some(dip / yf.abs())
    }

    /// The slowest real mode `(pole, amplitude)` and the time its term alone needs to fall
    /// inside the band `band·|y∞|`.
    fn creep(&self, band: f64) -> Option<(f64, f64, f64)> {
        let yf = self.steady?;
        let (p, a) = self
            .model
            .mode_amplitudes()?
            .into_iter()
            .filter(|(p, _)| p.im == 0.0 && p.re < 0.0)
            .max_by(|x, y| x.0.re.total_cmp(&y.0.re))?;
        let t = (a / (band * yf.abs())).max(1.0).ln() / -p.re;
        Some((p.re, a / yf.abs(), t))
    }

    fn dominant_zeta(&self) -> Option<f64> {
        dominant_pair(self.model.poles()).map(|d| d.damping_ratio)
    }

    fn dominant_re(&self) -> Option<f64> {
        dominant_pair(self.model.poles()).map(|d| d.pole.re)
    }
}

/// Explains a 2 % settling time by the slow real pole beside the plant zero at −5.2.
fn creep_note(c: &Case) -> String {
    match c.creep(0.02) {
        Some((p, a, t)) => format!(
            "The slowest real pole, at {p:.2} beside the plant zero at −5.2, carries {:.1} % of the step and alone takes {:.0} ms to fall inside the 2 % band.",
            100.0 * a,
            1e3 * t
        ),
        None => String::new(),
    }
}

fn short(e: &piezogrip_lti::Error) -> String {
    match e {
        piezogrip_lti::Error::Unstable { .. } => "unstable".into(),
        piezogrip_lti::Error::NotSettled { .. } => "never reaches the level".into(),
        other => other.to_string(),
    }
}

fn opts(rise: (f64, f64), band: f64) -> StepInfoOptions {
    StepInfoOptions {
        rise_limits: rise,
        settling_band: band,
        ..StepInfoOptions::default()
    }
}

/// Relative change between two values, normalised by their mean — the reading under which the
/// thesis's own damping ratios give its "40 %" and "3 %" (0.109/0.2675 = 40.7 %,
/// 0.017/0.6165 = 2.8 %).
fn mean_relative_change(a: f64, b: f64) -> f64 {
    100.0 * (a - b).abs() / (0.5 * (a + b))
}

/// Runs the reproduction.
pub fn reproduce(options: &Options) -> Result<Reproduction> {
    let base = ForceLoop {
        plant: options.plant.clone(),
        rate_sensor: options.rate_sensor.clone(),
        kind: LoopKind::Fig1,
        gain: 1.0,
        rate_gain: 0.0,
    };
    let (a, b) = base.locus_polys();
    let printed_kc = critical_gain(&a, &b)?;
    let scale = if options.calibrate {
        printed_kc / thesis::CRITICAL_GAIN
    } else {
        1.0
    };
    let plant = options.plant.scale(scale)?;
    let base = ForceLoop {
        plant: plant.clone(),
        ..base
    };
    let (a, b) = base.locus_polys();
    let kc = critical_gain(&a, &b)?;
    let features = locus_features(&a, &b)?;
    let crossing = features.axis_crossings.first().copied();

    let at = |k: f64, l: f64| base.with_gains(k, l);
    let t1p = Case::new(&at(300.0, 0.0))?;
    let t1pd = Case::new(&at(300.0, 25.0))?;
    let t2p = Case::new(&at(500.0, 0.0))?;
    let t2pd = Case::new(&at(500.0, 30.0))?;
    let std = StepInfoOptions::default();

    let problem = Problem {
        plant: plant.clone(),
        rate_sensor: options.rate_sensor.clone(),
        kind: LoopKind::Fig1,
        objective: Objective::RiseTime,
        constraints: vec![Constraint::MaxOvershoot(0.0)],
        bounds: GainBox::thesis(),
        step_info: std,
    };
    let best_p = |mono: Monotonic, rise: (f64, f64)| {
        let p = Problem {
            constraints: vec![mono.constraint()],
            step_info: opts(rise, 0.02),
            ..problem.clone()
        }
        .proportional_only();
        tune_linear(&p)
    };

    let mut claims = Vec::new();
    let src31 = "§3.1";
    claims.push(Claim::numeric(
        "critical_gain",
        src31,
        "Critical gain K of the proportional loop (Routh–Hurwitz)",
        thesis::CRITICAL_GAIN,
        Value::number(kc, ""),
        "",
        match crossing {
            Some(c) if !options.calibrate => format!(
                "The printed G oscillates at ω = {:.1} rad/s when K = {:.1} (root-locus jω crossing at K = {:.1}); \
                 500 would need a plant gain {:.3}× the printed 830. Every other claim below inherits this.",
                c.omega, kc, c.gain, printed_kc / 500.0
            ),
            Some(c) => format!(
                "Calibrated: the plant gain is scaled by {scale:.4} so that K = 500 is critical (ω = {:.1} rad/s); agreement is by construction.",
                c.omega
            ),
            None => "The locus has no jω crossing for K > 0.".into(),
        },
    ));

    // Test 1.
    let s1 = "§4.1 Test 1, Fig. 24";
    claims.push(Claim::numeric(
        "test1.p.overshoot",
        s1,
        "Overshoot, K = 300, ℓ = 0",
        thesis::T1_P_OVERSHOOT,
        t1p.value(&std, |i| i.overshoot, "%"),
        "%",
        format!(
            "Overshoot is set by K relative to the critical gain: here K/Kc = 300/{kc:.0} = {:.2}.",
            300.0 / kc
        ),
    ));
    claims.push(Claim::numeric(
        "test1.p.settling",
        s1,
        "Settling time (2 %), K = 300, ℓ = 0",
        thesis::T1_P_SETTLING,
        t1p.value(&std, |i| i.settling_time, "s"),
        "s",
        creep_note(&t1p),
    ));
    let t1pd_os = t1pd.info(&std).map(|i| i.overshoot);
    claims.push(Claim::flag(
        "test1.pd.no_overshoot",
        s1,
        "No overshoot with rate feedback, K = 300, ℓ = 25",
        true,
        matches!(t1pd_os, Ok(o) if o <= 1e-9),
        match &t1pd_os {
            Ok(o) => format!("Overshoot {o:.3} %."),
            Err(e) => e.clone(),
        },
    ));
    let t1pd_mono = t1pd.non_decreasing().unwrap_or(false);
    claims.push(Claim::flag(
        "test1.pd.monotonic",
        s1,
        "Smooth monotonic response (dy/dt ≥ 0), K = 300, ℓ = 25",
        true,
        t1pd_mono,
        match t1pd.largest_dip() {
            Some(d) if d > 0.0 => format!(
                "The response falls back by {:.2} % of the final value after its first peak, then creeps up.",
                100.0 * d
            ),
            Some(_) => "The response never decreases.".into(),
            None => "No steady state.".into(),
        },
    ));
    claims.push(Claim::numeric(
        "test1.pd.settling",
        s1,
        "Settling time (2 %), K = 300, ℓ = 25",
        thesis::T1_PD_SETTLING,
        t1pd.value(&std, |i| i.settling_time, "s"),
        "s",
        creep_note(&t1pd),
    ));
    let r1 = t1p.info(&std).map(|i| i.rise_time);
    let r1d = t1pd.info(&std).map(|i| i.rise_time);
    let same_rise = match (&r1, &r1d) {
        (Ok(a), Ok(b)) => Value::number(b / a, ""),
        _ => Value::undefined("no rise time"),
    };
    claims.push(Claim::numeric(
        "test1.same_rise",
        s1,
        "Rise time with ℓ = 25 relative to ℓ = 0 (thesis: \"the same\")",
        1.0,
        same_rise,
        "",
        {
            let o = opts((0.0, 0.9), 0.02);
            match (t1p.info(&o), t1pd.info(&o)) {
                (Ok(a), Ok(b)) => format!(
                    "Under 0–90 % the ratio is {:.3} (see the definition matrix).",
                    b.rise_time / a.rise_time
                ),
                _ => String::new(),
            }
        },
    ));
    let settle = |c: &Case| c.info(&std).map(|i| i.settling_time).ok();
    claims.push(Claim::flag(
        "test1.pd.settles_faster",
        s1,
        "Rate feedback shortens the settling time at K = 300",
        true,
        matches!((settle(&t1p), settle(&t1pd)), (Some(a), Some(b)) if b < a),
        "Compares the two 2 % settling times above.",
    ));
    let os = |k: f64| {
        Case::new(&at(k, 0.0))
            .ok()
            .and_then(|c| c.info(&std).ok())
            .map(|i| i.overshoot)
    };
    let grows =
        matches!((os(300.0), os(400.0), os(500.0)), (Some(a), Some(b), Some(c)) if a < b && b < c);
    claims.push(Claim::flag(
        "test1.p.overshoot_grows",
        s1,
        "Overshoot grows as K is raised beyond 300 (ℓ = 0)",
        true,
        grows,
        "Overshoot at K = 300, 400, 500.",
    ));

    // Test 2.
    let s2 = "§4.1 Test 2, Fig. 25";
    claims.push(Claim::numeric(
        "test2.p.overshoot",
        s2,
        "Overshoot, K = 500, ℓ = 0",
        thesis::T2_P_OVERSHOOT,
        t2p.value(&std, |i| i.overshoot, "%"),
        "%",
        format!("K/Kc = 500/{kc:.0} = {:.2}.", 500.0 / kc),
    ));
    claims.push(Claim::numeric(
        "test2.p.settling",
        s2,
        "Settling time (2 %), K = 500, ℓ = 0",
        thesis::T2_P_SETTLING,
        t2p.value(&std, |i| i.settling_time, "s"),
        "s",
        creep_note(&t2p),
    ));
    let gm = margins(&at(500.0, 0.0).loop_transfer()?)?;
    claims.push(Claim::numeric(
        "test2.p.nearly_unstable",
        s2,
        "K = 500 relative to the critical gain (\"nearly unstable\" ⇒ ≈ 1)",
        1.0,
        Value::number(500.0 / kc, ""),
        "",
        format!(
            "Gain margin at K = 500: {:.2} dB ({:.2}×); \"nearly unstable\" fits §3.1's critical gain of 500{}.",
            gm.gain_margin_db,
            gm.gain_margin,
            if options.calibrate { " (used here by calibration)" } else { ", not the printed G" }
        ),
    ));
    let t2pd_os = t2pd.info(&std).map(|i| i.overshoot);
    claims.push(Claim::flag(
        "test2.pd.no_overshoot",
        s2,
        "No overshoot, K = 500, ℓ = 30",
        true,
        matches!(t2pd_os, Ok(o) if o <= 1e-9),
        "",
    ));
    claims.push(Claim::numeric(
        "test2.pd.rise",
        s2,
        "Rise time (10–90 %), K = 500, ℓ = 30",
        thesis::T2_PD_RISE,
        t2pd.value(&std, |i| i.rise_time, "s"),
        "s",
        "",
    ));
    let fastest = tune_linear(&problem);
    let (fast_value, fast_note) = match &fastest {
        Ok(o) => (
            Value::number(o.best.rise_time, "s"),
            format!(
                "Constrained optimum over K ∈ 50..1200, ℓ ∈ 0..80 (zero overshoot): K = {:.1}, ℓ = {:.2}. \
                 Higher K needs more ℓ, as §4.1 says, but in the printed model the rise keeps shortening up to the box edge.",
                o.best.gain, o.best.rate_gain
            ),
        ),
        Err(e) => (Value::undefined(e.to_string()), String::new()),
    };
    claims.push(Claim::numeric(
        "test2.fastest_rise",
        s2,
        "Fastest zero-overshoot rise the model allows (thesis: K = 500, ℓ = 30 is \"approximately\" it)",
        thesis::T2_PD_RISE,
        fast_value,
        "s",
        fast_note,
    ));
    let best_mono = best_p(Monotonic::NonDecreasing, (0.1, 0.9));
    let best_zero = best_p(Monotonic::ZeroOvershoot, (0.1, 0.9));
    let (bp_value, bp_note) = match (&best_mono, &best_zero) {
        (Ok(m), Ok(z)) => (
            Value::number(m.best.rise_time, "s"),
            format!(
                "Largest K with dy/dt ≥ 0: K = {:.1}. Read as mere zero overshoot, K can rise to {:.1} and the rise drops to {:.1} ms, \
                 because the first peak then reaches 90 % (the rise-time jump).",
                m.best.gain,
                z.best.gain,
                z.best.rise_time * 1e3
            ),
        ),
        _ => (
            Value::undefined("no feasible proportional gain"),
            String::new(),
        ),
    };
    claims.push(Claim::numeric(
        "test2.best_p.rise",
        "§4.1 Test 2, Fig. 25c",
        "Fastest monotonic (dy/dt ≥ 0) rise with ℓ = 0",
        thesis::BEST_P_RISE,
        bp_value,
        "s",
        bp_note,
    ));
    let speedup = match (&best_mono, t2pd.info(&std)) {
        (Ok(m), Ok(i)) => Value::number(m.best.rise_time / i.rise_time, ""),
        _ => Value::undefined("a rise time is missing"),
    };
    claims.push(Claim::numeric(
        "test2.speedup",
        "§4.1 Test 2, Figs. 25b/c",
        "Speed-up of rate feedback: best monotonic P rise / rise at K = 500, ℓ = 30 (\"order of magnitude\"; thesis 500/60)",
        thesis::BEST_P_RISE / thesis::T2_PD_RISE,
        speedup.clone(),
        "",
        "",
    ));

    // Damping ratios (Fig. 26).
    let s26 = "§4.1, Fig. 26";
    let zeta = |c: &Case| match c.dominant_zeta() {
        Some(z) => Value::number(z, ""),
        None => Value::undefined("no complex pair"),
    };
    let zs = [
        (
            "zeta.p.300",
            "Dominant ζ, K = 300, ℓ = 0",
            thesis::ZETA_P_300,
            &t1p,
        ),
        (
            "zeta.p.500",
            "Dominant ζ, K = 500, ℓ = 0",
            thesis::ZETA_P_500,
            &t2p,
        ),
        (
            "zeta.pd.300",
            "Dominant ζ, K = 300, ℓ = 25",
            thesis::ZETA_PD_300,
            &t1pd,
        ),
        (
            "zeta.pd.500",
            "Dominant ζ, K = 500, ℓ = 30",
            thesis::ZETA_PD_500,
            &t2pd,
        ),
    ];
    for (id, what, v, c) in zs {
        claims.push(Claim::numeric(id, s26, what, v, zeta(c), "", ""));
    }
    let (zp3, zp5, zd3, zd5) = (
        t1p.dominant_zeta(),
        t2p.dominant_zeta(),
        t1pd.dominant_zeta(),
        t2pd.dominant_zeta(),
    );
    let change_p = zp3.zip(zp5).map(|(a, b)| mean_relative_change(a, b));
    let change_pd = zd3.zip(zd5).map(|(a, b)| mean_relative_change(a, b));
    let num_or = |v: Option<f64>, unit| {
        v.map_or(Value::undefined("no complex pair"), |x| {
            Value::number(x, unit)
        })
    };
    claims.push(Claim::numeric(
        "zeta.p.change",
        s26,
        "Change of ζ from K = 300 to 500, proportional (|Δζ| / mean ζ)",
        thesis::ZETA_P_CHANGE,
        num_or(change_p, "%"),
        "%",
        "The thesis's own ζ give 40.7 % and 2.8 % under |Δζ|/mean; relative to the first value they would be 33.9 % and 2.7 %.",
    ));
    claims.push(Claim::numeric(
        "zeta.pd.change",
        s26,
        "Change of ζ from (300, 25) to (500, 30), PD (|Δζ| / mean ζ)",
        thesis::ZETA_PD_CHANGE,
        num_or(change_pd, "%"),
        "%",
        "The PD pair goes from (300, ℓ = 25) to (500, ℓ = 30): ℓ changes too, so this is not a pure sensitivity to K.",
    ));
    claims.push(Claim::numeric(
        "zeta.sensitivity_ratio",
        s26,
        "How many times more sensitive the proportional damping is (ratio of the two changes)",
        thesis::SENSITIVITY_RATIO,
        num_or(change_p.zip(change_pd).map(|(a, b)| a / b), ""),
        "",
        "",
    ));
    let toward = matches!((t1p.dominant_re(), t2p.dominant_re()), (Some(a), Some(b)) if b > a);
    let away = matches!((t1pd.dominant_re(), t2pd.dominant_re()), (Some(a), Some(b)) if b < a);
    claims.push(Claim::flag(
        "locus.p.toward_rhp",
        s26,
        "Proportional: dominant poles move toward the right half-plane as K goes 300 → 500",
        true,
        toward,
        format!(
            "Re of the dominant pole: {:.2} → {:.2} (proportional), {:.2} → {:.2} (PD).",
            t1p.dominant_re().unwrap_or(f64::NAN),
            t2p.dominant_re().unwrap_or(f64::NAN),
            t1pd.dominant_re().unwrap_or(f64::NAN),
            t2pd.dominant_re().unwrap_or(f64::NAN)
        ),
    ));
    claims.push(Claim::flag(
        "locus.pd.away_from_rhp",
        s26,
        "PD: dominant poles move away from the right half-plane as (K, ℓ) goes (300, 25) → (500, 30)",
        true,
        away,
        "",
    ));

    // Figure 1 against Figure 23 (Chapter IV introduction).
    let fig23 = |k: f64, l: f64| ForceLoop {
        kind: LoopKind::Fig23,
        ..base.with_gains(k, l)
    };
    let os_of = |fl: &ForceLoop| {
        Case::new(fl)
            .ok()
            .and_then(|c| c.info(&std).ok())
            .map(|i| i.overshoot)
    };
    // Equivalent at K = 300: Figure 23's rate gain is K·ℓ of Figure 1's.
    let o1 = os_of(&at(500.0, 25.0));
    let o23 = os_of(&fig23(500.0, 300.0 * 25.0));
    claims.push(Claim::flag(
        "fig1.overshoot_insensitive",
        "Chapter IV, Figs. 1 and 23",
        "With ℓ set for no overshoot at K = 300, raising K to 500 overshoots less in Figure 1 than in Figure 23",
        true,
        matches!((o1, o23), (Some(a), Some(b)) if a <= b),
        format!(
            "Overshoot at K = 500: Figure 1 (ℓ = 25) {}, Figure 23 (ℓ = 7500, equal at K = 300) {}.",
            o1.map_or("—".into(), |v| format!("{v:.2} %")),
            o23.map_or("—".into(), |v| format!("{v:.2} %"))
        ),
    ));

    // The abstract.
    let improvement = speedup.as_number().map(|r| 100.0 * (r - 1.0));
    claims.push(Claim::numeric(
        "abstract.rise_improvement",
        "Abstract",
        "Improvement in rise time by the PVDF sensor, 100·(t_P/t_PD − 1)",
        thesis::ABSTRACT_RISE_IMPROVEMENT,
        num_or(improvement, "%"),
        "%",
        "Under this reading the thesis's own numbers give 733 % (500/60 ms, §4.1) and 2122 % (2 s/90 ms, §4.2); \"900 %\" matches neither exactly.",
    ));
    let t2_reduction = match t2p.info(&std) {
        Ok(i) => Value::number(i.overshoot, "%"),
        Err(e) => Value::undefined(e),
    };
    claims.push(Claim {
        id: "abstract.overshoot_reduction".into(),
        source: "Abstract".into(),
        quantity: "Reduction in overshoot by the PVDF sensor (percentage points, Test 2)".into(),
        thesis: Value::number(thesis::ABSTRACT_OVERSHOOT_REDUCTION, "%"),
        model: t2_reduction,
        verdict: Verdict::NotApplicable,
        note: "The linear model's largest reduction is Test 2's (shown, to 0 %); 300 % matches only the impact test of §4.2, \
               where the proportional loop peaks above 300 % of the setpoint — see `piezogrip experiments`."
            .into(),
    });

    // The printed constants' own consistency.
    let sensor = sensor_claims(&options.rate_sensor)?;
    claims.extend(sensor);

    let definitions = definition_matrix(
        &[
            (
                "Test 1, K=300, ℓ=0",
                &t1p,
                None,
                Some(thesis::T1_P_SETTLING),
            ),
            (
                "Test 1, K=300, ℓ=25",
                &t1pd,
                None,
                Some(thesis::T1_PD_SETTLING),
            ),
            (
                "Test 2, K=500, ℓ=0",
                &t2p,
                None,
                Some(thesis::T2_P_SETTLING),
            ),
            ("Test 2, K=500, ℓ=30", &t2pd, Some(thesis::T2_PD_RISE), None),
        ],
        &best_p,
    );

    let scales = scales_needed(&options.plant, &options.rate_sensor, printed_kc);
    let last_pole = last_pole(&options.plant)?;
    let mut notes = notes(&claims, &definitions, &scales, kc, options.calibrate);
    if !last_pole.is_empty() {
        let parts: Vec<String> = last_pole
            .iter()
            .map(|lp| match lp.for_critical_500 {
                Some(b) => format!("the {:.0} rad/s pole gives 500 at {b:.2} rad/s", lp.printed),
                None => format!(
                    "the {:.0} rad/s pole gives at best {:.0} (at {:.1} rad/s)",
                    lp.printed, lp.lowest_critical_gain.0, lp.lowest_critical_gain.1
                ),
            })
            .collect();
        let none = last_pole.iter().all(|lp| lp.for_critical_500.is_none());
        notes.push(format!(
            "Moving one pole of G with the others, the zero and the low-frequency gain held (the \"scaling\" of §3.1): {}.{}",
            parts.join("; "),
            if none {
                " No placement of any one pole makes K = 500 critical once the gain is scaled, which suggests the Routh step of §3.1 was done before the final scaling."
            } else {
                ""
            }
        ));
    }
    Ok(Reproduction {
        plant: plant.to_string(),
        rate_sensor: options.rate_sensor.to_string(),
        plant_gain_scale: scale,
        critical_gain: kc,
        claims,
        definitions,
        scales,
        last_pole,
        notes,
    })
}

/// For each non-zero real pole of `plant`, the critical gain of the proportional loop as that
/// pole moves over 0.5–1000 rad/s with the velocity gain `lim s·G(s)` held.
fn last_pole(plant: &TransferFunction) -> Result<Vec<LastPole>> {
    let poles = plant.poles()?;
    let zeros = plant.zeros()?;
    let velocity_gain = {
        // lim_{s→0} s G(s): drop one pole at the origin.
        let g = plant.num().coeff(0);
        let d = plant.den().shift_down(1).coeff(0);
        if plant.den().zero_root_multiplicity() == 1 && d != 0.0 {
            g / d
        } else {
            return Ok(Vec::new());
        }
    };
    let mut out = Vec::new();
    for (i, p) in poles.iter().enumerate() {
        if p.im != 0.0 || p.re >= 0.0 {
            continue;
        }
        let kc_at = |b: f64| -> Option<f64> {
            let mut ps = poles.clone();
            ps[i] = piezogrip_lti::C64::new(-b, 0.0);
            let g = TransferFunction::from_zpk(&zeros, &ps, 1.0).ok()?;
            // Rescale to the held velocity gain.
            let v = g.num().coeff(0) / g.den().shift_down(1).coeff(0);
            let g = g.scale(velocity_gain / v).ok()?;
            let k = critical_gain(g.den(), g.num()).ok()?;
            k.is_finite().then_some(k)
        };
        let grid: Vec<f64> = (0..=120)
            .map(|j| 0.5 * 2000f64.powf(j as f64 / 120.0))
            .collect();
        let vals: Vec<(f64, f64)> = grid
            .iter()
            .filter_map(|&b| kc_at(b).map(|k| (b, k)))
            .collect();
        let Some(&(bmin, kmin)) = vals.iter().min_by(|a, b| a.1.total_cmp(&b.1)) else {
            continue;
        };
        // Where Kc = 500, if the curve crosses it: bisect the first bracketing pair.
        let mut hit = None;
        for w in vals.windows(2) {
            if (w[0].1 - 500.0).signum() != (w[1].1 - 500.0).signum() {
                let (mut a, mut b) = (w[0].0, w[1].0);
                let fa = w[0].1 - 500.0;
                for _ in 0..60 {
                    let m = 0.5 * (a + b);
                    match kc_at(m) {
                        Some(k) if (k - 500.0).signum() == fa.signum() => a = m,
                        _ => b = m,
                    }
                }
                hit = Some(0.5 * (a + b));
                break;
            }
        }
        out.push(LastPole {
            printed: -p.re,
            for_critical_500: hit,
            lowest_critical_gain: (kmin, bmin),
        });
    }
    Ok(out)
}

/// The proportional loop's critical gain by Routh–Hurwitz.
fn critical_gain(a: &Poly, b: &Poly) -> Result<f64> {
    let r = stability_range(a, b, 1e-3, 1e9)?;
    Ok(r.and_then(|r| r.upper).unwrap_or(f64::INFINITY))
}

type BestP<'a> =
    dyn Fn(Monotonic, (f64, f64)) -> piezogrip_tune::Result<piezogrip_tune::Outcome> + 'a;

fn definition_matrix(
    cases: &[(&str, &Case, Option<f64>, Option<f64>)],
    best_p: &BestP<'_>,
) -> DefinitionMatrix {
    let mut rise = Vec::new();
    let mut settling = Vec::new();
    let mut readings = Vec::new();
    // Test 1's "same rise time" enters the rise readings as the ratio PD/P against 1.
    for def in RISE_DEFINITIONS {
        let o = opts(def.limits, 0.02);
        let mut errs = Vec::new();
        let mut rises = Vec::new();
        for (name, case, thesis_rise, _) in cases {
            let v = match case.info(&o) {
                Ok(i) => Value::number(i.rise_time, "s"),
                Err(e) => Value::undefined(e),
            };
            if let (Some(t), Some(m)) = (thesis_rise, v.as_number()) {
                errs.push((m / t).ln().abs());
            }
            rises.push(v.as_number());
            rise.push(Cell {
                case: name.to_string(),
                definition: def.label.into(),
                thesis: *thesis_rise,
                model: v,
            });
        }
        if let (Some(Some(p)), Some(Some(d))) = (rises.first(), rises.get(1)) {
            errs.push((d / p).ln().abs());
        }
        for mono in [Monotonic::NonDecreasing, Monotonic::ZeroOvershoot] {
            let v = if def.limits.1 >= 1.0 {
                // Without overshoot the response reaches 100 % only as t → ∞.
                Value::undefined("a response without overshoot never reaches 100 %")
            } else {
                match best_p(mono, def.limits) {
                    Ok(o) => Value::number(o.best.rise_time, "s"),
                    Err(e) => Value::undefined(e.to_string()),
                }
            };
            let mut e = errs.clone();
            if let Some(m) = v.as_number() {
                e.push((m / thesis::BEST_P_RISE).ln().abs());
            } else {
                e.push(f64::INFINITY);
            }
            rise.push(Cell {
                case: format!("Best ℓ = 0 response ({})", mono.label()),
                definition: def.label.into(),
                thesis: Some(thesis::BEST_P_RISE),
                model: v,
            });
            let mean = e.iter().sum::<f64>() / e.len().max(1) as f64;
            readings.push(Reading {
                quantity: "rise time".into(),
                definition: format!("{}, monotonic = {}", def.label, mono.label()),
                mean_error_pct: 100.0 * (mean.exp() - 1.0),
                best: false,
            });
        }
    }
    for band in SETTLING_BANDS {
        let o = opts((0.1, 0.9), band);
        let mut errs = Vec::new();
        for (name, case, _, thesis_settle) in cases {
            let v = match case.info(&o) {
                Ok(i) => Value::number(i.settling_time, "s"),
                Err(e) => Value::undefined(e),
            };
            if let (Some(t), Some(m)) = (thesis_settle, v.as_number()) {
                errs.push((m / t).ln().abs());
            }
            settling.push(Cell {
                case: name.to_string(),
                definition: format!("{:.0} %", band * 100.0),
                thesis: *thesis_settle,
                model: v,
            });
        }
        let mean = errs.iter().sum::<f64>() / errs.len().max(1) as f64;
        readings.push(Reading {
            quantity: "settling time".into(),
            definition: format!("{:.0} % band", band * 100.0),
            mean_error_pct: 100.0 * (mean.exp() - 1.0),
            best: false,
        });
    }
    for q in ["rise time", "settling time"] {
        let best = readings
            .iter()
            .enumerate()
            .filter(|(_, r)| r.quantity == q)
            .min_by(|a, b| a.1.mean_error_pct.total_cmp(&b.1.mean_error_pct))
            .map(|(i, _)| i);
        if let Some(i) = best {
            readings[i].best = true;
        }
    }
    DefinitionMatrix {
        rise,
        settling,
        readings,
    }
}

/// The plant-gain scale at which a proportional-loop claim would hold exactly.
fn scales_needed(
    plant: &TransferFunction,
    rate: &TransferFunction,
    printed_kc: f64,
) -> Vec<ScaleNeeded> {
    let overshoot_at = |c: f64, k: f64| -> Option<f64> {
        let fl = ForceLoop {
            plant: plant.scale(c).ok()?,
            rate_sensor: rate.clone(),
            kind: LoopKind::Fig1,
            gain: k,
            rate_gain: 0.0,
        };
        Case::new(&fl)
            .ok()?
            .info(&StepInfoOptions::default())
            .ok()
            .map(|i| i.overshoot)
    };
    let solve = |k: f64, target: f64| -> Option<f64> {
        // Overshoot grows with the loop gain up to the critical gain: bisect on the scale.
        let mut lo = 0.05;
        let mut hi = (printed_kc / k) * 0.999_999;
        let f = |c: f64| overshoot_at(c, k).map(|o| o - target);
        if !(f(lo)? < 0.0 && f(hi)? > 0.0) {
            return None;
        }
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            match f(mid) {
                Some(v) if v < 0.0 => lo = mid,
                Some(_) => hi = mid,
                None => hi = mid,
            }
        }
        Some(0.5 * (lo + hi))
    };
    vec![
        ScaleNeeded {
            claim: "critical gain 500 (§3.1)".into(),
            scale: Some(printed_kc / thesis::CRITICAL_GAIN),
        },
        ScaleNeeded {
            claim: "25 % overshoot at K = 300 (Test 1)".into(),
            scale: solve(300.0, thesis::T1_P_OVERSHOOT),
        },
        ScaleNeeded {
            claim: "60 % overshoot at K = 500 (Test 2)".into(),
            scale: solve(500.0, thesis::T2_P_OVERSHOOT),
        },
    ]
}

/// The printed constants checked against the words around them (§2.3, §2.4, §3.2).
fn sensor_claims(rate: &TransferFunction) -> Result<Vec<Claim>> {
    let mut out = Vec::new();
    let poles = rate.poles()?;
    if let Some(d) = dominant_pair(&poles) {
        let (wn, zeta) = piezogrip_thesis::STATED_SENSOR_MODE;
        out.push(Claim::numeric(
            "sensor.natural_frequency",
            "§3.2, eq. (4)",
            "PVDF sensor natural frequency (rad/s): stated vs printed R(s)",
            wn,
            Value::number(d.natural_frequency, "rad/s"),
            "rad/s",
            "√1.8e9 = 42,426 rad/s; with ζ = 0.3 the denominator would be s² + 2.52e4 s + 1.76e9.",
        ));
        out.push(Claim::numeric(
            "sensor.damping",
            "§3.2, eq. (4)",
            "PVDF sensor damping ratio: stated vs printed R(s)",
            zeta,
            Value::number(d.damping_ratio, ""),
            "",
            "1.4e4 / (2·42,426) = 0.165: the printed R(s) is about half as damped as stated. It hardly matters to the loop, whose dominant poles are 500× slower.",
        ));
        out.push(Claim::numeric(
            "sensor.mode_frequency",
            "§3.2",
            "The \"25 kHz\" high-frequency mode vs the printed R(s)'s damped frequency (Hz)",
            25e3,
            Value::number(d.pole.im / core::f64::consts::TAU, "Hz"),
            "Hz",
            "42,000 rad/s is 6.7 kHz; 25 kHz would be 157,000 rad/s.",
        ));
    }
    let rc_hz = 1.0 / (core::f64::consts::TAU * 1e6 * 10e-12);
    out.push(Claim::numeric(
        "sensor.rc_corner",
        "§2.3",
        "Corner of the 1 MΩ / 10 pF input network (Hz), \"approximately 20 kHz\"",
        20e3,
        Value::number(rc_hz, "Hz"),
        "Hz",
        "1/(2π·1 MΩ·10 pF) = 15.9 kHz.",
    ));
    let (v0, v1) = piezogrip_thesis::STEP_REFERENCE;
    let g = piezogrip_thesis::GAUGE_FACTOR;
    out.push(Claim::numeric(
        "reference.step_force",
        "§2.4",
        "Final force of the −10 → −60 mV reference at 44 mV/N (thesis: 2.7 N)",
        piezogrip_thesis::STEP_FORCE.1,
        Value::number(v1.abs() / g, "N"),
        "N",
        format!(
            "60/44 = {:.3} N and 10/44 = {:.3} N: half the stated 0.45 → 2.7 N. The simulator resolves it with a gain of 0.5 in the offset circuit of Fig. 13 (22 mV/N at the adder).",
            v1.abs() / g,
            v0.abs() / g
        ),
    ));
    Ok(out)
}

fn notes(
    claims: &[Claim],
    defs: &DefinitionMatrix,
    scales: &[ScaleNeeded],
    kc: f64,
    calibrated: bool,
) -> Vec<String> {
    let count = |v: Verdict| claims.iter().filter(|c| c.verdict == v).count();
    let mut notes = vec![format!(
        "{} claims: {} reproduced, {} approximate, {} not reproduced, {} not applicable to the linear model.",
        claims.len(),
        count(Verdict::Reproduced),
        count(Verdict::Approximate),
        count(Verdict::NotReproduced),
        count(Verdict::NotApplicable)
    )];
    if !calibrated {
        notes.push(format!(
            "The printed G(s) of eq. (3) has a critical gain of {kc:.1}, not the 500 that §3.1 says was used to place its last pole. \
             The qualitative results hold — rate feedback removes overshoot, damps the loop, and makes its damping far less sensitive to K — \
             but the printed model is better damped than the thesis's figures at the same K."
        ));
    }
    let fmt = |s: &ScaleNeeded| match s.scale {
        Some(c) => format!("{c:.2}× for {}", s.claim),
        None => format!("no scale for {}", s.claim),
    };
    notes.push(format!(
        "No single gain error explains all three proportional-loop claims: the plant gain would have to be {}. \
         The figures of Chapter IV were evidently computed with a model other than the printed eq. (3); `--calibrate` reruns the table with the first of these scales.",
        scales.iter().map(fmt).collect::<Vec<_>>().join(", ")
    ));
    for q in ["rise time", "settling time"] {
        if let Some(r) = defs.readings.iter().find(|r| r.quantity == q && r.best) {
            notes.push(format!(
                "Of the {q} readings, \"{}\" best explains the thesis's numbers (mean error {:.0} %).",
                r.definition, r.mean_error_pct
            ));
        }
    }
    notes
}
