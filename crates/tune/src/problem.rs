//! What to optimise, subject to what, over which box.

use crate::error::{Error, Result};
use crate::eval::Metrics;
use piezogrip_lti::{StepInfoOptions, TransferFunction};
use piezogrip_thesis::LoopKind;

/// What the search minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// Rise time between the rise limits (s) — the thesis's objective (Chapter I).
    RiseTime,
    /// Settling time into the band (s).
    SettlingTime,
    /// Integral of absolute error of the normalised step (s).
    Iae,
}

/// A constraint on a point. All compose: a point is feasible when it meets every one.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Constraint {
    /// Overshoot ≤ this many percent (the thesis: 0).
    MaxOvershoot(f64),
    /// `dy/dt ≥ 0` throughout (the thesis's "monotonically increasing", §4.1 Test 2).
    Monotonic,
    /// Gain margin ≥ this many dB.
    MinGainMargin(f64),
    /// Phase margin ≥ this many degrees.
    MinPhaseMargin(f64),
    /// Largest `|u|` ≤ `volts` for a reference step of `step` volts at the adder (the thesis's
    /// 0.45 N → 2.7 N step is 0.0495 V at 22 mV/N; the drive saturates at 15 V).
    MaxEffort {
        /// Limit (V).
        volts: f64,
        /// Reference step (V at the adder).
        step: f64,
    },
    /// Peak contact force ≤ this many newtons (apparatus impact scenario only).
    MaxPeakForce(f64),
}

/// Tolerance on the overshoot limit: responses whose first peak touches the limit to within
/// rounding of the closed-form evaluation count as meeting it.
const OVERSHOOT_TOL: f64 = 1e-7;

impl Constraint {
    /// A name for reports (`"overshoot"`, `"monotonic"`, …).
    pub fn name(&self) -> &'static str {
        match self {
            Constraint::MaxOvershoot(_) => "overshoot",
            Constraint::Monotonic => "monotonic",
            Constraint::MinGainMargin(_) => "gain_margin",
            Constraint::MinPhaseMargin(_) => "phase_margin",
            Constraint::MaxEffort { .. } => "effort",
            Constraint::MaxPeakForce(_) => "peak_force",
        }
    }

    /// The constraint in words with its limit and unit: `overshoot ≤ 0 %`, `phase_margin ≥ 60°`.
    pub fn describe(&self) -> String {
        match *self {
            Constraint::MaxOvershoot(x) => format!("overshoot ≤ {x} %"),
            Constraint::Monotonic => "monotonic (dy/dt ≥ 0)".into(),
            Constraint::MinGainMargin(x) => format!("gain_margin ≥ {x} dB"),
            Constraint::MinPhaseMargin(x) => format!("phase_margin ≥ {x}°"),
            Constraint::MaxEffort { volts, .. } => format!("effort ≤ {volts} V"),
            Constraint::MaxPeakForce(x) => format!("peak_force ≤ {x} N"),
        }
    }

    /// A value of the constrained quantity with its unit (`12.3 %`, `true`/`false` for
    /// `Monotonic`, "not computed" for NaN).
    pub fn format_value(&self, v: f64) -> String {
        if v.is_nan() {
            return "not computed".into();
        }
        match self {
            Constraint::MaxOvershoot(_) => format!("{v:.4} %"),
            Constraint::Monotonic => (v == 1.0).to_string(),
            Constraint::MinGainMargin(_) => format!("{v:.3} dB"),
            Constraint::MinPhaseMargin(_) => format!("{v:.3}°"),
            Constraint::MaxEffort { .. } => format!("{v:.4} V"),
            Constraint::MaxPeakForce(_) => format!("{v:.4} N"),
        }
    }

    /// The limit (1 for `Monotonic`: the required value of the flag).
    pub fn limit(&self) -> f64 {
        match *self {
            Constraint::MaxOvershoot(x) => x,
            Constraint::Monotonic => 1.0,
            Constraint::MinGainMargin(x) | Constraint::MinPhaseMargin(x) => x,
            Constraint::MaxEffort { volts, .. } => volts,
            Constraint::MaxPeakForce(x) => x,
        }
    }

    /// The constrained quantity at a point (NaN when not computed).
    pub fn value(&self, m: &Metrics) -> f64 {
        match self {
            Constraint::MaxOvershoot(_) => m.overshoot,
            Constraint::Monotonic => match m.monotonic {
                Some(true) => 1.0,
                Some(false) => 0.0,
                None => f64::NAN,
            },
            Constraint::MinGainMargin(_) => m.gain_margin_db.unwrap_or(f64::NAN),
            Constraint::MinPhaseMargin(_) => m.phase_margin.unwrap_or(f64::NAN),
            Constraint::MaxEffort { .. } => m.peak_effort.unwrap_or(f64::NAN),
            Constraint::MaxPeakForce(_) => m.peak_force.unwrap_or(f64::NAN),
        }
    }

    /// Normalised violation: 0 when met, growing with the distance from the limit.
    pub fn violation(&self, m: &Metrics) -> f64 {
        let v = self.value(m);
        if v.is_nan() {
            return f64::INFINITY;
        }
        let limit = self.limit();
        let scale = limit.abs().max(1.0);
        match self {
            Constraint::MaxOvershoot(_) => ((v - limit - OVERSHOOT_TOL) / scale).max(0.0),
            Constraint::Monotonic => 1.0 - v,
            Constraint::MinGainMargin(_) | Constraint::MinPhaseMargin(_) => {
                ((limit - v) / scale).max(0.0)
            }
            Constraint::MaxEffort { .. } | Constraint::MaxPeakForce(_) => {
                ((v - limit) / scale).max(0.0)
            }
        }
    }

    /// Whether the point meets this constraint.
    pub fn satisfied(&self, m: &Metrics) -> bool {
        self.violation(m) == 0.0
    }

    /// Whether the constraint is binding at the point (within 1 % of its limit).
    pub fn active(&self, m: &Metrics) -> bool {
        let v = self.value(m);
        match self {
            Constraint::Monotonic => false,
            Constraint::MaxOvershoot(x) => (v - x).abs() <= 0.01 * x.abs().max(0.01),
            _ => (v - self.limit()).abs() <= 0.01 * self.limit().abs().max(1e-9),
        }
    }

    fn validate(&self) -> Result<()> {
        let check = |v: f64, name: &'static str| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(Error::NonFinite(name))
            }
        };
        match *self {
            Constraint::MaxOvershoot(x) => {
                check(x, "max_overshoot")?;
                if x < 0.0 {
                    return Err(Error::Invalid {
                        name: "max_overshoot",
                        value: x,
                        expected: "≥ 0 %",
                    });
                }
            }
            Constraint::MinGainMargin(x) => check(x, "min_gain_margin")?,
            Constraint::MinPhaseMargin(x) => check(x, "min_phase_margin")?,
            Constraint::MaxEffort { volts, step } => {
                check(volts, "max_effort")?;
                check(step, "effort_step")?;
                if volts <= 0.0 {
                    return Err(Error::Invalid {
                        name: "max_effort",
                        value: volts,
                        expected: "> 0 V",
                    });
                }
            }
            Constraint::MaxPeakForce(x) => {
                check(x, "max_peak_force")?;
                if x <= 0.0 {
                    return Err(Error::Invalid {
                        name: "max_peak_force",
                        value: x,
                        expected: "> 0 N",
                    });
                }
            }
            Constraint::Monotonic => {}
        }
        Ok(())
    }
}

/// The box of gains searched: `gain = (K_min, K_max)`, `rate_gain = (ℓ_min, ℓ_max)`. A degenerate
/// interval (`min == max`) fixes that gain.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct GainBox {
    /// K range (V/V).
    pub gain: (f64, f64),
    /// ℓ range (V/V).
    pub rate_gain: (f64, f64),
}

/// An edge of the search box, where an optimum or a closest point can lie.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BoxEdge {
    /// K at its minimum.
    GainMin,
    /// K at its maximum.
    GainMax,
    /// ℓ at its minimum.
    RateGainMin,
    /// ℓ at its maximum.
    RateGainMax,
}

impl BoxEdge {
    /// The edge's name in JSON (`gain_max`, …).
    pub fn name(self) -> &'static str {
        match self {
            BoxEdge::GainMin => "gain_min",
            BoxEdge::GainMax => "gain_max",
            BoxEdge::RateGainMin => "rate_gain_min",
            BoxEdge::RateGainMax => "rate_gain_max",
        }
    }
}

impl std::fmt::Display for BoxEdge {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            BoxEdge::GainMin => "K = min",
            BoxEdge::GainMax => "K = max",
            BoxEdge::RateGainMin => "ℓ = min",
            BoxEdge::RateGainMax => "ℓ = max",
        })
    }
}

/// "on the edge K = max" / "on the corner K = max, ℓ = min" / "" for an interior point.
pub fn describe_edges(edges: &[BoxEdge]) -> String {
    let names: Vec<String> = edges.iter().map(|e| e.to_string()).collect();
    match names.len() {
        0 => String::new(),
        1 => format!("on the edge {}", names[0]),
        _ => format!("on the corner {}", names.join(", ")),
    }
}

/// Relative tolerance (of the axis's width) within which a point is on an edge of the box.
pub const EDGE_TOLERANCE: f64 = 1e-6;

impl GainBox {
    /// The edges of the box that `(gain, rate_gain)` lies on (within [`EDGE_TOLERANCE`] of the
    /// axis's width), K's first; none for an interior point. A fixed axis (`min == max`) has no
    /// edges: its gain is not searched.
    pub fn edges_at(&self, gain: f64, rate_gain: f64) -> Vec<BoxEdge> {
        let mut out = Vec::new();
        for ((lo, hi), x, (e_lo, e_hi)) in [
            (self.gain, gain, (BoxEdge::GainMin, BoxEdge::GainMax)),
            (
                self.rate_gain,
                rate_gain,
                (BoxEdge::RateGainMin, BoxEdge::RateGainMax),
            ),
        ] {
            if hi <= lo || !x.is_finite() {
                continue;
            }
            let tol = EDGE_TOLERANCE * (hi - lo);
            if (x - lo).abs() <= tol {
                out.push(e_lo);
            } else if (x - hi).abs() <= tol {
                out.push(e_hi);
            }
        }
        out
    }

    /// The default box for a gripper whose `[controller]` gains are `gain`, `rate_gain` — what
    /// `piezogrip tune` searches without `--gain`/`--rate-gain` and the dashboard's tuner
    /// starts from. The thesis's box ([`GainBox::thesis`], K 50..1200, ℓ 0..80) is its Test 1
    /// gains ([`piezogrip_thesis::TEST1`], K = 300, ℓ = 25) scaled by 1/6..4 in K and 0..3.2 in
    /// ℓ; another gripper's box is the same scaling of its own gains, with ℓ's reference at
    /// least Test 1's ℓ/K ratio times its K (so a gripper set to ℓ = 0 still searches rate
    /// feedback) and a negative ℓ's scaled below 0. The Rhino XR-1 gets the thesis's box
    /// exactly. A K that is not finite and > 0 gets the thesis's box.
    pub fn default_for(gain: f64, rate_gain: f64) -> Self {
        let thesis = Self::thesis();
        let t = piezogrip_thesis::TEST1;
        if !(gain.is_finite() && gain > 0.0 && rate_gain.is_finite()) {
            return thesis;
        }
        let rate_ref = rate_gain.max(gain * t.rate_gain / t.gain);
        // Multiplied before divided, so that round numbers stay round (12.5 → 40, not 40.000…01).
        let rate = |x: f64| x * thesis.rate_gain.1 / t.rate_gain;
        Self {
            gain: (gain * thesis.gain.0 / t.gain, gain * thesis.gain.1 / t.gain),
            rate_gain: (rate(rate_gain).min(0.0), rate(rate_ref)),
        }
    }

    /// The box of the tune issue's benchmark: K in 50..1200, ℓ in 0..80.
    pub fn thesis() -> Self {
        Self {
            gain: (50.0, 1200.0),
            rate_gain: (0.0, 80.0),
        }
    }

    /// Checks the bounds: finite, `min ≤ max`, K > 0.
    pub fn validate(&self) -> Result<()> {
        let (k0, k1) = self.gain;
        let (l0, l1) = self.rate_gain;
        for (v, name) in [
            (k0, "gain.min"),
            (k1, "gain.max"),
            (l0, "rate_gain.min"),
            (l1, "rate_gain.max"),
        ] {
            if !v.is_finite() {
                return Err(Error::NonFinite(name));
            }
            piezogrip_lti::representable(v, name)?;
        }
        if k0 <= 0.0 {
            return Err(Error::Invalid {
                name: "gain.min",
                value: k0,
                expected: "> 0",
            });
        }
        if k1 < k0 {
            return Err(Error::Invalid {
                name: "gain.max",
                value: k1,
                expected: "≥ gain.min (the box is inverted)",
            });
        }
        if l1 < l0 {
            return Err(Error::Invalid {
                name: "rate_gain.max",
                value: l1,
                expected: "≥ rate_gain.min (the box is inverted)",
            });
        }
        Ok(())
    }
}

/// A tuning problem on the linear model.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Plant `G(s)` (force signal V per drive V).
    pub plant: TransferFunction,
    /// Rate sensor `R(s)`.
    pub rate_sensor: TransferFunction,
    /// Loop architecture.
    pub kind: LoopKind,
    /// What to minimise.
    pub objective: Objective,
    /// What must hold.
    pub constraints: Vec<Constraint>,
    /// Where to look.
    pub bounds: GainBox,
    /// Rise limits and settling band.
    pub step_info: StepInfoOptions,
}

impl Problem {
    /// The thesis's design problem: fastest rise with zero overshoot, Figure 1 loop, printed
    /// models, K in 50..1200, ℓ in 0..80.
    pub fn thesis() -> Self {
        Self {
            plant: piezogrip_thesis::plant(),
            rate_sensor: piezogrip_thesis::rate_sensor(),
            kind: LoopKind::Fig1,
            objective: Objective::RiseTime,
            constraints: vec![Constraint::MaxOvershoot(0.0)],
            bounds: GainBox::thesis(),
            step_info: StepInfoOptions::default(),
        }
    }

    /// The same problem with ℓ fixed at 0 (proportional control only).
    pub fn proportional_only(&self) -> Self {
        Self {
            bounds: GainBox {
                gain: self.bounds.gain,
                rate_gain: (0.0, 0.0),
            },
            ..self.clone()
        }
    }

    /// Checks the box, the constraints and the models.
    pub fn validate(&self) -> Result<()> {
        self.bounds.validate()?;
        for c in &self.constraints {
            c.validate()?;
        }
        self.step_info.validate()?;
        self.plant.ensure_proper()?;
        self.rate_sensor.ensure_proper()?;
        Ok(())
    }

    /// [`Problem::validate`], and refuses constraints the linear model cannot evaluate (the peak
    /// force of an impact).
    pub fn validate_linear(&self) -> Result<()> {
        self.validate()?;
        if let Some(c) = self
            .constraints
            .iter()
            .find(|c| matches!(c, Constraint::MaxPeakForce(_)))
        {
            return Err(Error::Invalid {
                name: "max_peak_force",
                value: c.limit(),
                expected: "an apparatus tune (the linear model has no impact)",
            });
        }
        Ok(())
    }
}
