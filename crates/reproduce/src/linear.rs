//! §4.1 and the abstract, recomputed from the printed models (`piezogrip reproduce`).
//!
//! Every quantitative claim of the theoretical results is evaluated on eq. (3) and eq. (4) under
//! the standard (python-control / MATLAB) definitions and set beside the thesis's number. Where
//! they differ the table says so; the definition matrix then asks whether another reading of
//! "rise time", "settling time" or "monotonic" explains the thesis's numbers, and the notes give
//! the gain scale each claim would need — if one printed model had produced them all, those
//! scales would agree.

use crate::error::Result;
use piezogrip_lti::search::{self, Scale, Steps};
use piezogrip_lti::{
    Poly, Sampled, StepInfoOptions, StepModel, TransferFunction, check_settles, default_grid,
    dominant_pair, locus_features, margins, stability_range,
};
use piezogrip_thesis::numbers::{experiments, linear};
use piezogrip_thesis::{
    CRITICAL_GAIN, Claim, ForceLoop, Gains, LoopKind, TEST1, TEST2, Value, Verdict,
};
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

/// A configuration's metrics under one set of definitions.
struct Case {
    model: StepModel,
    steady: Option<f64>,
    failure: Option<String>,
    /// The plant's zeros, which the slow closed-loop poles sit beside.
    plant_zeros: Vec<piezogrip_lti::C64>,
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
            plant_zeros: fl.plant.zeros()?,
        })
    }

    fn info(&self, opts: &StepInfoOptions) -> std::result::Result<piezogrip_lti::StepInfo, String> {
        let yf = self
            .steady
            .ok_or_else(|| self.failure.clone().unwrap_or_default())?;
        let grid = default_grid(&self.model).map_err(|e| short(&e))?;
        let y = self.model.sample(grid.dt(), grid.len());
        Sampled::on_grid(&grid, &y, &self.model)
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

    fn dominant_natural_frequency(&self) -> Option<f64> {
        dominant_pair(self.model.poles()).map(|d| d.natural_frequency)
    }
}

/// Explains a 2 % settling time by the slow real pole beside the plant's real zero.
fn creep_note(c: &Case) -> String {
    match c.creep(0.02) {
        Some((p, a, t)) => {
            let beside = c
                .plant_zeros
                .iter()
                .filter(|z| z.im == 0.0)
                .min_by(|x, y| (x.re - p).abs().total_cmp(&(y.re - p).abs()))
                .map_or(String::new(), |z| {
                    let sign = if z.re < 0.0 { "−" } else { "" };
                    format!(
                        " beside the plant zero at {sign}{}",
                        short_number(z.re.abs())
                    )
                });
            format!(
                "The slowest real pole, at {p:.2}{beside}, carries {:.1} % of the step and alone takes {:.0} ms to fall inside the 2 % band.",
                100.0 * a,
                1e3 * t
            )
        }
        None => String::new(),
    }
}

/// `x` with at most four decimals, trailing zeros dropped (`5.2`, `4`).
fn short_number(x: f64) -> String {
    let t = format!("{x:.4}");
    t.trim_end_matches('0').trim_end_matches('.').to_string()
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
    let setup = Setup::new(options)?;
    let mut claims = vec![critical_gain_claim(&setup)];
    claims.extend(test1_claims(&setup));
    let (test2, speedup) = test2_claims(&setup)?;
    claims.extend(test2);
    claims.extend(damping_claims(&setup));
    claims.push(architecture_claim(&setup));
    claims.extend(abstract_claims(&setup, &speedup));
    // The printed constants' own consistency.
    claims.extend(sensor_claims(&options.rate_sensor, &setup.t1p)?);

    let best_p = |mono: Monotonic, rise: (f64, f64)| setup.best_p(mono, rise);
    let case = |g: Gains| format!("K={}, ℓ={}", g.gain, g.rate_gain);
    let (t1p, t1pd) = (TEST1.proportional(), TEST1);
    let (t2p, t2pd) = (TEST2.proportional(), TEST2);
    let definitions = definition_matrix(
        &[
            (
                &format!("Test 1, {}", case(t1p)),
                &setup.t1p,
                None,
                Some(linear::TEST1_P_SETTLING),
            ),
            (
                &format!("Test 1, {}", case(t1pd)),
                &setup.t1pd,
                None,
                Some(linear::TEST1_PD_SETTLING),
            ),
            (
                &format!("Test 2, {}", case(t2p)),
                &setup.t2p,
                None,
                Some(linear::TEST2_P_SETTLING),
            ),
            (
                &format!("Test 2, {}", case(t2pd)),
                &setup.t2pd,
                Some(linear::TEST2_PD_RISE),
                None,
            ),
        ],
        &best_p,
    );

    let scales = scales_needed(&options.plant, &options.rate_sensor, setup.printed_kc);
    let last_pole = last_pole(&options.plant)?;
    let mut notes = notes(&claims, &definitions, &scales, &setup);
    if let Some(n) = last_pole_note(&last_pole) {
        notes.push(n);
    }
    Ok(Reproduction {
        plant: setup.plant.to_string(),
        rate_sensor: options.rate_sensor.to_string(),
        plant_gain_scale: setup.scale,
        critical_gain: setup.kc,
        claims,
        definitions,
        scales,
        last_pole,
        notes,
    })
}

/// What every group of claims starts from: the (possibly calibrated) loop, its critical gain and
/// the four test configurations of §4.1.
struct Setup<'a> {
    options: &'a Options,
    /// The proportional Figure 1 loop on the plant in use, K = 1.
    base: ForceLoop,
    /// The plant in use (scaled when calibrated).
    plant: TransferFunction,
    /// Critical gain of the plant as given, before any calibration.
    printed_kc: f64,
    /// Factor applied to the plant gain.
    scale: f64,
    /// Critical gain of the plant in use.
    kc: f64,
    /// The locus's first jω crossing, if any.
    crossing: Option<piezogrip_lti::AxisCrossing>,
    t1p: Case,
    t1pd: Case,
    t2p: Case,
    t2pd: Case,
    std: StepInfoOptions,
    /// The tuner's problem: fastest zero-overshoot rise over the benchmark box.
    problem: Problem,
}

impl<'a> Setup<'a> {
    fn new(options: &'a Options) -> Result<Self> {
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
            printed_kc / CRITICAL_GAIN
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
        let at = |g: Gains| base.with_gains(g.gain, g.rate_gain);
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
        Ok(Self {
            options,
            t1p: Case::new(&at(TEST1.proportional()))?,
            t1pd: Case::new(&at(TEST1))?,
            t2p: Case::new(&at(TEST2.proportional()))?,
            t2pd: Case::new(&at(TEST2))?,
            base,
            plant,
            printed_kc,
            scale,
            kc,
            crossing,
            std,
            problem,
        })
    }

    /// The Figure 1 loop at gains `g`.
    fn at(&self, g: Gains) -> ForceLoop {
        self.base.with_gains(g.gain, g.rate_gain)
    }

    /// The fastest proportional response under a reading of "monotonic" and a rise definition.
    fn best_p(
        &self,
        mono: Monotonic,
        rise: (f64, f64),
    ) -> piezogrip_tune::Result<piezogrip_tune::Outcome> {
        let p = Problem {
            constraints: vec![mono.constraint()],
            step_info: opts(rise, 0.02),
            ..self.problem.clone()
        }
        .proportional_only();
        tune_linear(&p)
    }

    /// "the printed G" for eq. (3) as printed, else "this G".
    fn which_plant(&self) -> &'static str {
        if self.options.plant == piezogrip_thesis::plant() {
            "the printed G"
        } else {
            "this G"
        }
    }
}

/// §3.1: the critical gain of the proportional loop.
fn critical_gain_claim(s: &Setup<'_>) -> Claim {
    let plant_gain = s.options.plant.num().leading() / s.options.plant.den().leading();
    Claim::numeric(
        "critical_gain",
        "§3.1",
        "Critical gain K of the proportional loop (Routh–Hurwitz)",
        CRITICAL_GAIN,
        Value::number(s.kc, ""),
        "",
        match s.crossing {
            Some(c) if !s.options.calibrate => format!(
                "{} oscillates at ω = {:.1} rad/s when K = {:.1} (root-locus jω crossing at K = {:.1}); \
                 {CRITICAL_GAIN} would need a plant gain {:.3}× the {} {plant_gain}. Every other claim below inherits this.",
                capitalise(s.which_plant()),
                c.omega,
                s.kc,
                c.gain,
                s.printed_kc / CRITICAL_GAIN,
                if s.which_plant() == "the printed G" {
                    "printed"
                } else {
                    "given"
                },
            ),
            Some(c) => format!(
                "Calibrated: the plant gain is scaled by {:.4} so that K = {CRITICAL_GAIN} is critical (ω = {:.1} rad/s); agreement is by construction.",
                s.scale, c.omega
            ),
            None => "The locus has no jω crossing for K > 0.".into(),
        },
    )
}

/// §4.1 Test 1 (Fig. 24): overshoot suppression at Test 1's K.
fn test1_claims(s: &Setup<'_>) -> Vec<Claim> {
    let (k, l) = (TEST1.gain, TEST1.rate_gain);
    let (t1p, t1pd, std) = (&s.t1p, &s.t1pd, &s.std);
    let s1 = "§4.1 Test 1, Fig. 24";
    let mut claims = vec![
        Claim::numeric(
            "test1.p.overshoot",
            s1,
            &format!("Overshoot, K = {k}, ℓ = 0"),
            linear::TEST1_P_OVERSHOOT,
            t1p.value(std, |i| i.overshoot, "%"),
            "%",
            format!(
                "Overshoot is set by K relative to the critical gain: here K/Kc = {k}/{:.0} = {:.2}.",
                s.kc,
                k / s.kc
            ),
        ),
        Claim::numeric(
            "test1.p.settling",
            s1,
            &format!("Settling time (2 %), K = {k}, ℓ = 0"),
            linear::TEST1_P_SETTLING,
            t1p.value(std, |i| i.settling_time, "s"),
            "s",
            creep_note(t1p),
        ),
    ];
    let t1pd_os = t1pd.info(std).map(|i| i.overshoot);
    claims.push(Claim::flag(
        "test1.pd.no_overshoot",
        s1,
        &format!("No overshoot with rate feedback, K = {k}, ℓ = {l}"),
        true,
        matches!(t1pd_os, Ok(o) if o <= 1e-9),
        match &t1pd_os {
            Ok(o) => format!("Overshoot {o:.3} %."),
            Err(e) => e.clone(),
        },
    ));
    claims.push(Claim::flag(
        "test1.pd.monotonic",
        s1,
        &format!("Smooth monotonic response (dy/dt ≥ 0), K = {k}, ℓ = {l}"),
        true,
        t1pd.non_decreasing().unwrap_or(false),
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
        &format!("Settling time (2 %), K = {k}, ℓ = {l}"),
        linear::TEST1_PD_SETTLING,
        t1pd.value(std, |i| i.settling_time, "s"),
        "s",
        creep_note(t1pd),
    ));
    let r1 = t1p.info(std).map(|i| i.rise_time);
    let r1d = t1pd.info(std).map(|i| i.rise_time);
    let same_rise = match (&r1, &r1d) {
        (Ok(a), Ok(b)) => Value::number(b / a, ""),
        _ => Value::undefined("no rise time"),
    };
    claims.push(Claim::numeric(
        "test1.same_rise",
        s1,
        &format!("Rise time with ℓ = {l} relative to ℓ = 0 (thesis: \"the same\")"),
        linear::TEST1_RISE_RATIO,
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
    let settle = |c: &Case| c.info(std).map(|i| i.settling_time).ok();
    claims.push(Claim::flag(
        "test1.pd.settles_faster",
        s1,
        &format!("Rate feedback shortens the settling time at K = {k}"),
        true,
        matches!((settle(t1p), settle(t1pd)), (Some(a), Some(b)) if b < a),
        "Compares the two 2 % settling times above.",
    ));
    // Test 1's K, halfway to Test 2's, and Test 2's.
    let ks = [TEST1.gain, 0.5 * (TEST1.gain + TEST2.gain), TEST2.gain];
    let os = |k: f64| {
        Case::new(&s.base.with_gains(k, 0.0))
            .ok()
            .and_then(|c| c.info(std).ok())
            .map(|i| i.overshoot)
    };
    let grows =
        matches!((os(ks[0]), os(ks[1]), os(ks[2])), (Some(a), Some(b), Some(c)) if a < b && b < c);
    claims.push(Claim::flag(
        "test1.p.overshoot_grows",
        s1,
        &format!("Overshoot grows as K is raised beyond {k} (ℓ = 0)"),
        true,
        grows,
        format!("Overshoot at K = {}, {}, {}.", ks[0], ks[1], ks[2]),
    ));
    claims
}

/// §4.1 Test 2 (Fig. 25): speed enhancement; also returns the speed-up the abstract reuses.
fn test2_claims(s: &Setup<'_>) -> Result<(Vec<Claim>, Value)> {
    let (k, l) = (TEST2.gain, TEST2.rate_gain);
    let (t2p, t2pd, std) = (&s.t2p, &s.t2pd, &s.std);
    let s2 = "§4.1 Test 2, Fig. 25";
    let mut claims = vec![
        Claim::numeric(
            "test2.p.overshoot",
            s2,
            &format!("Overshoot, K = {k}, ℓ = 0"),
            linear::TEST2_P_OVERSHOOT,
            t2p.value(std, |i| i.overshoot, "%"),
            "%",
            format!("K/Kc = {k}/{:.0} = {:.2}.", s.kc, k / s.kc),
        ),
        Claim::numeric(
            "test2.p.settling",
            s2,
            &format!("Settling time (2 %), K = {k}, ℓ = 0"),
            linear::TEST2_P_SETTLING,
            t2p.value(std, |i| i.settling_time, "s"),
            "s",
            creep_note(t2p),
        ),
    ];
    let gm = margins(&s.at(TEST2.proportional()).loop_transfer()?)?;
    claims.push(Claim::numeric(
        "test2.p.nearly_unstable",
        s2,
        &format!("K = {k} relative to the critical gain (\"nearly unstable\" ⇒ ≈ 1)"),
        TEST2.gain / CRITICAL_GAIN,
        Value::number(k / s.kc, ""),
        "",
        format!(
            "Gain margin at K = {k}: {:.2} dB ({:.2}×); \"nearly unstable\" fits §3.1's critical gain of {CRITICAL_GAIN}{}.",
            gm.gain_margin_db,
            gm.gain_margin,
            if s.options.calibrate {
                " (used here by calibration)".to_string()
            } else {
                format!(", not {}", s.which_plant())
            }
        ),
    ));
    let t2pd_os = t2pd.info(std).map(|i| i.overshoot);
    claims.push(Claim::flag(
        "test2.pd.no_overshoot",
        s2,
        &format!("No overshoot, K = {k}, ℓ = {l}"),
        true,
        matches!(t2pd_os, Ok(o) if o <= 1e-9),
        "",
    ));
    let (r0, r1) = std.rise_limits;
    claims.push(Claim::numeric(
        "test2.pd.rise",
        s2,
        &format!(
            "Rise time ({:.0}–{:.0} %), K = {k}, ℓ = {l}",
            100.0 * r0,
            100.0 * r1
        ),
        linear::TEST2_PD_RISE,
        t2pd.value(std, |i| i.rise_time, "s"),
        "s",
        "",
    ));
    let fastest = tune_linear(&s.problem);
    let b = &s.problem.bounds;
    let (fast_value, fast_note) = match &fastest {
        Ok(o) => {
            let at_edge = o.best.gain >= b.gain.1 * (1.0 - 1e-3);
            (
                Value::number(o.best.rise_time, "s"),
                format!(
                    "Constrained optimum over K ∈ {}..{}, ℓ ∈ {}..{} (zero overshoot): K = {:.1}, ℓ = {:.2}. \
                     Higher K needs more ℓ, as §4.1 says, but in {} the rise {}.",
                    b.gain.0,
                    b.gain.1,
                    b.rate_gain.0,
                    b.rate_gain.1,
                    o.best.gain,
                    o.best.rate_gain,
                    if s.which_plant() == "the printed G" {
                        "the printed model"
                    } else {
                        "this model"
                    },
                    if at_edge {
                        "keeps shortening up to the box edge"
                    } else {
                        "is fastest inside the box"
                    }
                ),
            )
        }
        Err(e) => (Value::undefined(e.to_string()), String::new()),
    };
    claims.push(Claim::numeric(
        "test2.fastest_rise",
        s2,
        &format!(
            "Fastest zero-overshoot rise the model allows (thesis: K = {k}, ℓ = {l} is \"approximately\" it)"
        ),
        linear::TEST2_PD_RISE,
        fast_value,
        "s",
        fast_note,
    ));
    let best_mono = s.best_p(Monotonic::NonDecreasing, (0.1, 0.9));
    let best_zero = s.best_p(Monotonic::ZeroOvershoot, (0.1, 0.9));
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
        linear::BEST_P_RISE,
        bp_value,
        "s",
        bp_note,
    ));
    let speedup = match (&best_mono, t2pd.info(std)) {
        (Ok(m), Ok(i)) => Value::number(m.best.rise_time / i.rise_time, ""),
        _ => Value::undefined("a rise time is missing"),
    };
    claims.push(Claim::numeric(
        "test2.speedup",
        "§4.1 Test 2, Figs. 25b/c",
        &format!(
            "Speed-up of rate feedback: best monotonic P rise / rise at K = {k}, ℓ = {l} (\"order of magnitude\"; thesis {:.0}/{:.0})",
            linear::BEST_P_RISE * 1e3,
            linear::TEST2_PD_RISE * 1e3
        ),
        linear::BEST_P_RISE / linear::TEST2_PD_RISE,
        speedup.clone(),
        "",
        "",
    ));
    Ok((claims, speedup))
}

/// §4.1, Fig. 26: the dominant damping ratios, their sensitivity to K and where the poles move.
fn damping_claims(s: &Setup<'_>) -> Vec<Claim> {
    let s26 = "§4.1, Fig. 26";
    let zeta = |c: &Case| match c.dominant_zeta() {
        Some(z) => Value::number(z, ""),
        None => Value::undefined("no complex pair"),
    };
    let what = |g: Gains| format!("Dominant ζ, K = {}, ℓ = {}", g.gain, g.rate_gain);
    let zs = [
        (
            "zeta.p.300",
            TEST1.proportional(),
            linear::ZETA_P_TEST1,
            &s.t1p,
        ),
        (
            "zeta.p.500",
            TEST2.proportional(),
            linear::ZETA_P_TEST2,
            &s.t2p,
        ),
        ("zeta.pd.300", TEST1, linear::ZETA_PD_TEST1, &s.t1pd),
        ("zeta.pd.500", TEST2, linear::ZETA_PD_TEST2, &s.t2pd),
    ];
    let mut claims: Vec<Claim> = zs
        .into_iter()
        .map(|(id, g, v, c)| Claim::numeric(id, s26, &what(g), v, zeta(c), "", ""))
        .collect();
    let (zp3, zp5, zd3, zd5) = (
        s.t1p.dominant_zeta(),
        s.t2p.dominant_zeta(),
        s.t1pd.dominant_zeta(),
        s.t2pd.dominant_zeta(),
    );
    let change_p = zp3.zip(zp5).map(|(a, b)| mean_relative_change(a, b));
    let change_pd = zd3.zip(zd5).map(|(a, b)| mean_relative_change(a, b));
    // The thesis's own ζ under the two readings of "change".
    let (tp, tpd) = (
        (linear::ZETA_P_TEST1, linear::ZETA_P_TEST2),
        (linear::ZETA_PD_TEST1, linear::ZETA_PD_TEST2),
    );
    let first = |(a, b): (f64, f64)| 100.0 * (a - b).abs() / a;
    claims.push(Claim::numeric(
        "zeta.p.change",
        s26,
        &format!(
            "Change of ζ from K = {} to {}, proportional (|Δζ| / mean ζ)",
            TEST1.gain, TEST2.gain
        ),
        linear::ZETA_P_CHANGE,
        num_or(change_p, "%"),
        "%",
        format!(
            "The thesis's own ζ give {:.1} % and {:.1} % under |Δζ|/mean; relative to the first value they would be {:.1} % and {:.1} %.",
            mean_relative_change(tp.0, tp.1),
            mean_relative_change(tpd.0, tpd.1),
            first(tp),
            first(tpd)
        ),
    ));
    let pair = |g: Gains| format!("({}, {})", g.gain, g.rate_gain);
    claims.push(Claim::numeric(
        "zeta.pd.change",
        s26,
        &format!(
            "Change of ζ from {} to {}, PD (|Δζ| / mean ζ)",
            pair(TEST1),
            pair(TEST2)
        ),
        linear::ZETA_PD_CHANGE,
        num_or(change_pd, "%"),
        "%",
        format!(
            "The PD pair goes from ({}, ℓ = {}) to ({}, ℓ = {}): ℓ changes too, so this is not a pure sensitivity to K.",
            TEST1.gain, TEST1.rate_gain, TEST2.gain, TEST2.rate_gain
        ),
    ));
    claims.push(Claim::numeric(
        "zeta.sensitivity_ratio",
        s26,
        "How many times more sensitive the proportional damping is (ratio of the two changes)",
        linear::SENSITIVITY_RATIO,
        num_or(change_p.zip(change_pd).map(|(a, b)| a / b), ""),
        "",
        "",
    ));
    let toward = matches!((s.t1p.dominant_re(), s.t2p.dominant_re()), (Some(a), Some(b)) if b > a);
    let away = matches!((s.t1pd.dominant_re(), s.t2pd.dominant_re()), (Some(a), Some(b)) if b < a);
    claims.push(Claim::flag(
        "locus.p.toward_rhp",
        s26,
        &format!(
            "Proportional: dominant poles move toward the right half-plane as K goes {} → {}",
            TEST1.gain, TEST2.gain
        ),
        true,
        toward,
        format!(
            "Re of the dominant pole: {:.2} → {:.2} (proportional), {:.2} → {:.2} (PD).",
            s.t1p.dominant_re().unwrap_or(f64::NAN),
            s.t2p.dominant_re().unwrap_or(f64::NAN),
            s.t1pd.dominant_re().unwrap_or(f64::NAN),
            s.t2pd.dominant_re().unwrap_or(f64::NAN)
        ),
    ));
    claims.push(Claim::flag(
        "locus.pd.away_from_rhp",
        s26,
        &format!(
            "PD: dominant poles move away from the right half-plane as (K, ℓ) goes {} → {}",
            pair(TEST1),
            pair(TEST2)
        ),
        true,
        away,
        "",
    ));
    claims
}

/// Chapter IV's introduction: Figure 1 against Figure 23 with ℓ set at Test 1's K.
fn architecture_claim(s: &Setup<'_>) -> Claim {
    let fig23 = |k: f64, l: f64| ForceLoop {
        kind: LoopKind::Fig23,
        ..s.base.with_gains(k, l)
    };
    let os_of = |fl: &ForceLoop| {
        Case::new(fl)
            .ok()
            .and_then(|c| c.info(&s.std).ok())
            .map(|i| i.overshoot)
    };
    // Equivalent at Test 1's K: Figure 23's rate gain is K·ℓ of Figure 1's.
    let (k0, k1, l) = (TEST1.gain, TEST2.gain, TEST1.rate_gain);
    let l23 = k0 * l;
    let o1 = os_of(&s.base.with_gains(k1, l));
    let o23 = os_of(&fig23(k1, l23));
    Claim::flag(
        "fig1.overshoot_insensitive",
        "Chapter IV, Figs. 1 and 23",
        &format!(
            "With ℓ set for no overshoot at K = {k0}, raising K to {k1} overshoots less in Figure 1 than in Figure 23"
        ),
        true,
        matches!((o1, o23), (Some(a), Some(b)) if a <= b),
        format!(
            "Overshoot at K = {k1}: Figure 1 (ℓ = {l}) {}, Figure 23 (ℓ = {l23}, equal at K = {k0}) {}.",
            o1.map_or("—".into(), |v| format!("{v:.2} %")),
            o23.map_or("—".into(), |v| format!("{v:.2} %"))
        ),
    )
}

/// The abstract's two percentages.
fn abstract_claims(s: &Setup<'_>, speedup: &Value) -> Vec<Claim> {
    let improvement = speedup.as_number().map(|r| 100.0 * (r - 1.0));
    let gain_pct = |slow: f64, fast: f64| 100.0 * (slow / fast - 1.0);
    let t2_reduction = match s.t2p.info(&s.std) {
        Ok(i) => Value::number(i.overshoot, "%"),
        Err(e) => Value::undefined(e),
    };
    vec![
        Claim::numeric(
            "abstract.rise_improvement",
            "Abstract",
            "Improvement in rise time by the PVDF sensor, 100·(t_P/t_PD − 1)",
            linear::ABSTRACT_RISE_IMPROVEMENT,
            num_or(improvement, "%"),
            "%",
            format!(
                "Under this reading the thesis's own numbers give {:.0} % ({:.0}/{:.0} ms, §4.1) and {:.0} % ({} s/{:.0} ms, §4.2); \"{:.0} %\" matches neither exactly.",
                gain_pct(linear::BEST_P_RISE, linear::TEST2_PD_RISE),
                linear::BEST_P_RISE * 1e3,
                linear::TEST2_PD_RISE * 1e3,
                gain_pct(experiments::TEST2_P_RISE, experiments::TEST2_PD_RISE),
                experiments::TEST2_P_RISE,
                experiments::TEST2_PD_RISE * 1e3,
                linear::ABSTRACT_RISE_IMPROVEMENT
            ),
        ),
        Claim {
            id: "abstract.overshoot_reduction".into(),
            source: "Abstract".into(),
            quantity: "Reduction in overshoot by the PVDF sensor (percentage points, Test 2)"
                .into(),
            thesis: Value::number(linear::ABSTRACT_OVERSHOOT_REDUCTION, "%"),
            model: t2_reduction,
            verdict: Verdict::NotApplicable,
            note: format!(
                "The linear model's largest reduction is Test 2's (shown, to 0 %); {:.0} % matches only the impact test of §4.2, \
                 where the proportional loop peaks above {:.0} % of the setpoint — see `piezogrip experiments`.",
                linear::ABSTRACT_OVERSHOOT_REDUCTION,
                100.0 * experiments::IMPACT_P_PEAK_RATIO
            ),
        },
    ]
}

/// The last-pole finding of [`last_pole`] in words.
fn last_pole_note(last_pole: &[LastPole]) -> Option<String> {
    if last_pole.is_empty() {
        return None;
    }
    let parts: Vec<String> = last_pole
        .iter()
        .map(|lp| match lp.for_critical_500 {
            Some(b) => format!(
                "the {:.0} rad/s pole gives {CRITICAL_GAIN} at {b:.2} rad/s",
                lp.printed
            ),
            None => format!(
                "the {:.0} rad/s pole gives at best {:.0} (at {:.1} rad/s)",
                lp.printed, lp.lowest_critical_gain.0, lp.lowest_critical_gain.1
            ),
        })
        .collect();
    let none = last_pole.iter().all(|lp| lp.for_critical_500.is_none());
    Some(format!(
        "Moving one pole of G with the others, the zero and the low-frequency gain held (the \"scaling\" of §3.1): {}.{}",
        parts.join("; "),
        if none {
            format!(
                " No placement of any one pole makes K = {CRITICAL_GAIN} critical once the gain is scaled, which suggests the Routh step of §3.1 was done before the final scaling."
            )
        } else {
            String::new()
        }
    ))
}

/// A number, or undefined because a dominant complex pair is missing (the reason the ζ-based
/// claims and the abstract's ratio share).
fn num_or(v: Option<f64>, unit: &'static str) -> Value {
    v.map_or(Value::undefined("no complex pair"), |x| {
        Value::number(x, unit)
    })
}

/// `"the printed G"` → `"The printed G"`.
fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().chain(c).collect(),
        None => String::new(),
    }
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
        // Where Kc = 500 (§3.1), if the curve crosses it: bisect the first bracketing pair.
        let kc = CRITICAL_GAIN;
        let mut hit = None;
        for w in vals.windows(2) {
            if (w[0].1 - kc).signum() != (w[1].1 - kc).signum() {
                let fa = w[0].1 - kc;
                hit = search::bisect(w[0].0, w[1].0, Scale::Linear, Steps::fixed(60), |m| {
                    Ok::<_, piezogrip_lti::Error>(
                        matches!(kc_at(m), Some(k) if (k - kc).signum() == fa.signum()),
                    )
                })
                .ok()
                .map(|br| br.mid(Scale::Linear));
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
                e.push((m / linear::BEST_P_RISE).ln().abs());
            } else {
                e.push(f64::INFINITY);
            }
            rise.push(Cell {
                case: format!("Best ℓ = 0 response ({})", mono.label()),
                definition: def.label.into(),
                thesis: Some(linear::BEST_P_RISE),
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
        let (lo, hi) = (0.05, (printed_kc / k) * 0.999_999);
        let f = |c: f64| overshoot_at(c, k).map(|o| o - target);
        if !(f(lo)? < 0.0 && f(hi)? > 0.0) {
            return None;
        }
        let br = search::bisect(lo, hi, Scale::Linear, Steps::fixed(80), |c| {
            Ok::<_, piezogrip_lti::Error>(matches!(f(c), Some(v) if v < 0.0))
        })
        .ok()?;
        Some(br.mid(Scale::Linear))
    };
    vec![
        ScaleNeeded {
            claim: format!("critical gain {CRITICAL_GAIN} (§3.1)"),
            scale: Some(printed_kc / CRITICAL_GAIN),
        },
        ScaleNeeded {
            claim: format!(
                "{} % overshoot at K = {} (Test 1)",
                linear::TEST1_P_OVERSHOOT,
                TEST1.gain
            ),
            scale: solve(TEST1.gain, linear::TEST1_P_OVERSHOOT),
        },
        ScaleNeeded {
            claim: format!(
                "{} % overshoot at K = {} (Test 2)",
                linear::TEST2_P_OVERSHOOT,
                TEST2.gain
            ),
            scale: solve(TEST2.gain, linear::TEST2_P_OVERSHOOT),
        },
    ]
}

/// The printed constants checked against the words around them (§2.3, §2.4, §3.2); `loop_case`
/// gives the closed loop the sensor's mode is compared with.
fn sensor_claims(rate: &TransferFunction, loop_case: &Case) -> Result<Vec<Claim>> {
    let mut out = Vec::new();
    let poles = rate.poles()?;
    let (wn, zeta) = piezogrip_thesis::STATED_SENSOR_MODE;
    if let Some(d) = dominant_pair(&poles) {
        // The sensor's denominator, monic: s² + c₁ s + c₀.
        let den = rate.den();
        let (c1, c0) = (den.coeff(1) / den.leading(), den.coeff(0) / den.leading());
        out.push(Claim::numeric(
            "sensor.natural_frequency",
            "§3.2, eq. (4)",
            "PVDF sensor natural frequency (rad/s): stated vs printed R(s)",
            wn,
            Value::number(d.natural_frequency, "rad/s"),
            "rad/s",
            format!(
                "√{} = {} rad/s; with ζ = {zeta} the denominator would be s² + {} s + {}.",
                sci(c0),
                thousands(d.natural_frequency),
                sci(2.0 * zeta * wn),
                sci(wn * wn)
            ),
        ));
        let slower = loop_case
            .dominant_natural_frequency()
            .map(|w| d.natural_frequency / w);
        out.push(Claim::numeric(
            "sensor.damping",
            "§3.2, eq. (4)",
            "PVDF sensor damping ratio: stated vs printed R(s)",
            zeta,
            Value::number(d.damping_ratio, ""),
            "",
            format!(
                "{} / (2·{}) = {:.3}: the printed R(s) is {:.2}× as damped as stated.{}",
                sci(c1),
                thousands(d.natural_frequency),
                d.damping_ratio,
                d.damping_ratio / zeta,
                match slower {
                    Some(r) => format!(
                        " It hardly matters to the loop, whose dominant poles at Test 1's gain are {r:.0}× slower."
                    ),
                    None => String::new(),
                }
            ),
        ));
        let stated_hz = linear::SENSOR_MODE_FREQUENCY;
        out.push(Claim::numeric(
            "sensor.mode_frequency",
            "§3.2",
            &format!(
                "The \"{:.0} kHz\" high-frequency mode vs the printed R(s)'s damped frequency (Hz)",
                stated_hz / 1e3
            ),
            stated_hz,
            Value::number(d.pole.im / core::f64::consts::TAU, "Hz"),
            "Hz",
            format!(
                "{} rad/s is {:.1} kHz; {:.0} kHz would be {} rad/s.",
                thousands(wn),
                wn / core::f64::consts::TAU / 1e3,
                stated_hz / 1e3,
                thousands((core::f64::consts::TAU * stated_hz / 1e3).round() * 1e3)
            ),
        ));
    }
    let (r_in, c_film) = (linear::INPUT_RESISTANCE, linear::FILM_CAPACITANCE);
    let rc_hz = 1.0 / (core::f64::consts::TAU * r_in * c_film);
    out.push(Claim::numeric(
        "sensor.rc_corner",
        "§2.3",
        &format!(
            "Corner of the {:.0} MΩ / {:.0} pF input network (Hz), \"approximately {:.0} kHz\"",
            r_in / 1e6,
            c_film / 1e-12,
            linear::INPUT_CORNER / 1e3
        ),
        linear::INPUT_CORNER,
        Value::number(rc_hz, "Hz"),
        "Hz",
        format!(
            "1/(2π·{:.0} MΩ·{:.0} pF) = {:.1} kHz.",
            r_in / 1e6,
            c_film / 1e-12,
            rc_hz / 1e3
        ),
    ));
    let (v0, v1) = piezogrip_thesis::STEP_REFERENCE;
    let g = piezogrip_thesis::GAUGE_FACTOR;
    let (f0, f1) = piezogrip_thesis::STEP_FORCE;
    let mv = |v: f64| 1e3 * v.abs();
    out.push(Claim::numeric(
        "reference.step_force",
        "§2.4",
        &format!(
            "Final force of the −{:.0} → −{:.0} mV reference at {:.0} mV/N (thesis: {f1} N)",
            mv(v0),
            mv(v1),
            mv(g)
        ),
        f1,
        Value::number(v1.abs() / g, "N"),
        "N",
        format!(
            "{:.0}/{:.0} = {:.3} N and {:.0}/{:.0} = {:.3} N: half the stated {f0} → {f1} N. The simulator resolves it with a gain of 0.5 in the offset circuit of Fig. 13 ({:.0} mV/N at the adder).",
            mv(v1),
            mv(g),
            v1.abs() / g,
            mv(v0),
            mv(g),
            v0.abs() / g,
            0.5 * mv(g)
        ),
    ));
    Ok(out)
}

/// `x` in the short scientific form the thesis prints (`1.8e9`, `2.52e4`): three significant
/// digits, trailing zeros dropped.
fn sci(x: f64) -> String {
    let t = format!("{x:.2e}");
    match t.split_once('e') {
        Some((m, e)) => {
            let m = m.trim_end_matches('0').trim_end_matches('.');
            format!("{m}e{e}")
        }
        None => t,
    }
}

/// `x` rounded to an integer with thousands separators (`42,426`).
fn thousands(x: f64) -> String {
    let s = format!("{:.0}", x.abs());
    let mut out = String::new();
    for (i, ch) in s.chars().enumerate() {
        if i > 0 && (s.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(ch);
    }
    if x < 0.0 { format!("-{out}") } else { out }
}

fn notes(
    claims: &[Claim],
    defs: &DefinitionMatrix,
    scales: &[ScaleNeeded],
    s: &Setup<'_>,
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
    if !s.options.calibrate {
        let printed = s.which_plant() == "the printed G";
        // Better or less damped than the thesis's figures: Test 1's proportional overshoot.
        let model_os = claims
            .iter()
            .find(|c| c.id == "test1.p.overshoot")
            .and_then(|c| c.model.as_number());
        let damping = match model_os {
            Some(o) if o < linear::TEST1_P_OVERSHOOT => "better damped than",
            Some(_) => "no better damped than",
            None => "not comparable with",
        };
        // The qualitative results, each from its row: no overshoot at Test 1's gains, a larger
        // ζ with rate feedback, and a damping less sensitive to K.
        let flag = |id: &str| {
            claims
                .iter()
                .find(|c| c.id == id)
                .is_some_and(|c| c.model == Value::flag(true))
        };
        let number = |id: &str| {
            claims
                .iter()
                .find(|c| c.id == id)
                .and_then(|c| c.model.as_number())
        };
        let removes = flag("test1.pd.no_overshoot");
        let damps = matches!(
            (number("zeta.pd.300"), number("zeta.p.300")),
            (Some(d), Some(p)) if d > p
        );
        let desensitises = number("zeta.sensitivity_ratio").is_some_and(|r| r > 1.0);
        let qualitative = if removes && damps && desensitises {
            "The qualitative results hold — rate feedback removes overshoot, damps the loop, and makes its damping far less sensitive to K — \
             but"
                .to_string()
        } else {
            let does = |b: bool| if b { "does" } else { "does not" };
            format!(
                "Of the qualitative results, rate feedback {} remove the overshoot at Test 1's gains, {} damp the loop and {} make its damping less sensitive to K; and",
                does(removes),
                does(damps),
                does(desensitises)
            )
        };
        notes.push(format!(
            "{} has a critical gain of {:.1}, not the {CRITICAL_GAIN} that §3.1 says was used to place its last pole. \
             {qualitative} {} is {damping} the thesis's figures at the same K.",
            if printed { "The printed G(s) of eq. (3)".to_string() } else { format!("G(s) = {}", s.plant) },
            s.kc,
            if printed { "the printed model" } else { "this model" },
        ));
    }
    let fmt = |s: &ScaleNeeded| match s.scale {
        Some(c) => format!("{c:.2}× for {}", s.claim),
        None => format!("no scale for {}", s.claim),
    };
    let found: Vec<f64> = scales.iter().filter_map(|s| s.scale).collect();
    let spread = found.iter().fold(0.0_f64, |a, &c| a.max(c))
        / found.iter().fold(f64::INFINITY, |a, &c| a.min(c));
    let agree = found.len() == scales.len() && spread <= 1.1;
    notes.push(if agree {
        format!(
            "One gain error explains all three proportional-loop claims: the plant gain would have to be {}; `--calibrate` reruns the table with the first of these scales.",
            scales.iter().map(fmt).collect::<Vec<_>>().join(", ")
        )
    } else {
        format!(
            "No single gain error explains all three proportional-loop claims: the plant gain would have to be {}. \
             The figures of Chapter IV were evidently computed with a model other than {}; `--calibrate` reruns the table with the first of these scales.",
            scales.iter().map(fmt).collect::<Vec<_>>().join(", "),
            if s.which_plant() == "the printed G" { "the printed eq. (3)" } else { "this one" }
        )
    });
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
