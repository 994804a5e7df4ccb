//! `[controller]`: the firmware's settings — the force controller's
//! [`ControllerConfig`](piezogrip_firmware::ControllerConfig) and the grasp sequencer's
//! [`GraspConfig`](piezogrip_firmware::GraspConfig) — in SI units and f64, checked with the
//! firmware's own `validate`/`try_new`.
//!
//! The file's layout follows the firmware's structs field for field, with two changes that make
//! it writable in TOML (which has no "none"): the sample *rate* in Hz instead of the period, and
//! 0 for an absent optional corner, ramp or dead zone. Absent keys take the firmware's defaults
//! (the thesis's Test 1 at 1 kHz); unknown keys are refused.

use crate::error::{Result, invalid};
use piezogrip_firmware::units::{Hertz, Newtons, Seconds, Volts};
use piezogrip_firmware::{
    ControllerConfig, DeadZone, ForceController, GaugeConfig, GraspConfig, OutputConfig,
    PvdfConfig, RateSource, ReflexConfig, SupervisorConfig,
};
use serde::{Deserialize, Serialize};

/// The `[controller]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerSection {
    /// `"fig1"` or `"fig23"`.
    #[serde(with = "piezogrip_thesis::loops::serde_law")]
    pub law: LawName,
    /// Feedforward gain K, V/V.
    pub gain: f64,
    /// Rate feedback gain ℓ, V/V.
    pub rate_gain: f64,
    /// Accept ℓ < 0.
    pub allow_negative_rate_gain: bool,
    /// Sample rate, Hz.
    pub sample_rate: f64,
    /// `"pvdf"` or `"numeric-derivative"`.
    pub rate_source: RateSourceName,
    /// Derivative low-pass corner, Hz; 0 = none.
    pub derivative_lowpass: f64,
    /// Setpoint ramp limit, N/s; 0 = none.
    pub setpoint_ramp: f64,
    /// Bumpless time constant, s.
    pub bumpless_time: f64,
    /// `[controller.gauge]`.
    pub gauge: GaugeSection,
    /// `[controller.pvdf]`.
    pub pvdf: PvdfSection,
    /// `[controller.output]`.
    pub output: OutputSection,
    /// `[controller.supervisor]`.
    pub supervisor: SupervisorSection,
    /// `[controller.grasp]`.
    pub grasp: GraspSection,
    /// Hash of the section's values when a command last wrote it (see [`crate::write`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub written_hash: Option<String>,
}

/// The law's name in the file: the firmware's [`Law`](piezogrip_firmware::Law) (`"fig1"`,
/// `"fig23"`).
pub use piezogrip_firmware::Law as LawName;

/// The rate source's name in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum RateSourceName {
    /// The PVDF film.
    #[default]
    Pvdf,
    /// Differentiated force.
    NumericDerivative,
}

/// `[controller.gauge]` (V, V/N).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[allow(missing_docs)]
pub struct GaugeSection {
    pub bias: f64,
    pub sensitivity: f64,
    pub tare: f64,
    pub rail_low: f64,
    pub rail_high: f64,
    pub rail_margin: f64,
}

/// `[controller.pvdf]` (V, V/V, Hz; lowpass 0 = none).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[allow(missing_docs)]
pub struct PvdfSection {
    pub offset: f64,
    pub gain: f64,
    pub lowpass: f64,
    pub highpass: f64,
    pub rail_low: f64,
    pub rail_high: f64,
    pub rail_margin: f64,
    pub rate_limit: f64,
}

/// `[controller.output]` (V; dead_zone_width 0 = none).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[allow(missing_docs)]
pub struct OutputSection {
    pub limit: f64,
    pub full_scale: f64,
    pub dead_zone_width: f64,
    pub dead_zone_band: f64,
}

/// `[controller.supervisor]` (N, periods, N/s, fraction, samples).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[allow(missing_docs)]
pub struct SupervisorSection {
    pub force_limit: f64,
    pub watchdog_periods: u32,
    pub open_force_rate: f64,
    pub open_ratio: f64,
    pub open_samples: u32,
}

/// `[controller.grasp]` (duties, s, N/s, N, fractions, V per N·s, V).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[allow(missing_docs)]
pub struct GraspSection {
    pub approach_duty: f64,
    pub approach_timeout: f64,
    pub contact_force_rate: f64,
    pub contact_force: f64,
    pub contact_blanking: f64,
    pub tolerance: f64,
    /// Settle when the window's mean force is within this fraction of the target, in (0, 1).
    pub tolerance_fraction: f64,
    pub settle_time: f64,
    /// Integral action of ForceControl, V per N·s, >= 0 (0 = none).
    pub integral_gain: f64,
    /// The integral integrates within this of the target, N, > 0.
    pub integral_zone: f64,
    /// Bound on the integral term, V, in [0, output.limit].
    pub integral_limit: f64,
    pub force_timeout: f64,
    pub hold_band: f64,
    /// Hold resumes regulation when the filtered force leaves this fraction of the target, in
    /// [tolerance_fraction, 1).
    pub hold_fraction: f64,
    pub release_duty: f64,
    pub release_time: f64,
    pub reflex: ReflexSection,
}

/// `[controller.grasp.reflex]` (factor, N, s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[allow(missing_docs)]
pub struct ReflexSection {
    pub enabled: bool,
    pub factor: f64,
    pub step: f64,
    pub refractory: f64,
}

fn some_if_positive(x: f64) -> Option<f64> {
    if x == 0.0 { None } else { Some(x) }
}

impl Default for ControllerSection {
    fn default() -> Self {
        Self::from_firmware(&GraspConfig::default())
    }
}
impl Default for GaugeSection {
    fn default() -> Self {
        ControllerSection::default().gauge
    }
}
impl Default for PvdfSection {
    fn default() -> Self {
        ControllerSection::default().pvdf
    }
}
impl Default for OutputSection {
    fn default() -> Self {
        ControllerSection::default().output
    }
}
impl Default for SupervisorSection {
    fn default() -> Self {
        ControllerSection::default().supervisor
    }
}
impl Default for GraspSection {
    fn default() -> Self {
        ControllerSection::default().grasp
    }
}
impl Default for ReflexSection {
    fn default() -> Self {
        ControllerSection::default().grasp.reflex
    }
}

impl ControllerSection {
    /// The section that describes `g` (and its controller).
    pub fn from_firmware(g: &GraspConfig) -> Self {
        let c = &g.controller;
        let f = |x: f32| x as f64;
        Self {
            law: c.law,
            gain: f(c.gain),
            rate_gain: f(c.rate_gain),
            allow_negative_rate_gain: c.allow_negative_rate_gain,
            // 1/T to f32's 7 significant digits, so that the f32 1 ms reads 1000 Hz.
            sample_rate: format!("{:.6e}", 1.0 / f(c.sample_period.0))
                .parse()
                .unwrap_or(f64::NAN),
            rate_source: match c.rate_source {
                RateSource::Pvdf => RateSourceName::Pvdf,
                RateSource::NumericDerivative => RateSourceName::NumericDerivative,
            },
            derivative_lowpass: c.derivative_lowpass.map_or(0.0, |h| f(h.0)),
            setpoint_ramp: c.setpoint_ramp.map_or(0.0, f),
            bumpless_time: f(c.bumpless_time.0),
            gauge: GaugeSection {
                bias: f(c.gauge.bias.0),
                sensitivity: f(c.gauge.sensitivity),
                tare: f(c.gauge.tare.0),
                rail_low: f(c.gauge.rail_low.0),
                rail_high: f(c.gauge.rail_high.0),
                rail_margin: f(c.gauge.rail_margin.0),
            },
            pvdf: PvdfSection {
                offset: f(c.pvdf.offset.0),
                gain: f(c.pvdf.gain),
                lowpass: c.pvdf.lowpass.map_or(0.0, |h| f(h.0)),
                highpass: f(c.pvdf.highpass.0),
                rail_low: f(c.pvdf.rail_low.0),
                rail_high: f(c.pvdf.rail_high.0),
                rail_margin: f(c.pvdf.rail_margin.0),
                rate_limit: f(c.pvdf.rate_limit.0),
            },
            output: OutputSection {
                limit: f(c.output.limit.0),
                full_scale: f(c.output.full_scale.0),
                dead_zone_width: c.output.dead_zone.map_or(0.0, |d| f(d.width.0)),
                dead_zone_band: c
                    .output
                    .dead_zone
                    .map_or(f(DeadZone::fig16().band.0), |d| f(d.band.0)),
            },
            supervisor: SupervisorSection {
                force_limit: f(c.supervisor.force_limit.0),
                watchdog_periods: c.supervisor.watchdog_periods,
                open_force_rate: f(c.supervisor.open_force_rate),
                open_ratio: f(c.supervisor.open_ratio),
                open_samples: c.supervisor.open_samples,
            },
            grasp: GraspSection {
                approach_duty: f(g.approach_duty),
                approach_timeout: f(g.approach_timeout.0),
                contact_force_rate: f(g.contact_force_rate),
                contact_force: f(g.contact_force.0),
                contact_blanking: f(g.contact_blanking.0),
                tolerance: f(g.tolerance.0),
                tolerance_fraction: f(g.tolerance_fraction),
                settle_time: f(g.settle_time.0),
                integral_gain: f(g.integral_gain),
                integral_zone: f(g.integral_zone.0),
                integral_limit: f(g.integral_limit.0),
                force_timeout: f(g.force_timeout.0),
                hold_band: f(g.hold_band.0),
                hold_fraction: f(g.hold_fraction),
                release_duty: f(g.release_duty),
                release_time: f(g.release_time.0),
                reflex: ReflexSection {
                    enabled: g.reflex.enabled,
                    factor: f(g.reflex.factor),
                    step: f(g.reflex.step.0),
                    refractory: f(g.reflex.refractory.0),
                },
            },
            written_hash: None,
        }
    }

    /// The firmware's configuration, unchecked (f64 → f32 rounds to nearest).
    pub fn to_firmware(&self) -> GraspConfig {
        let f = |x: f64| x as f32;
        let controller = ControllerConfig {
            sample_period: Seconds(f(1.0 / self.sample_rate)),
            law: self.law,
            gain: f(self.gain),
            rate_gain: f(self.rate_gain),
            allow_negative_rate_gain: self.allow_negative_rate_gain,
            rate_source: match self.rate_source {
                RateSourceName::Pvdf => RateSource::Pvdf,
                RateSourceName::NumericDerivative => RateSource::NumericDerivative,
            },
            derivative_lowpass: some_if_positive(self.derivative_lowpass).map(|x| Hertz(f(x))),
            setpoint_ramp: some_if_positive(self.setpoint_ramp).map(f),
            bumpless_time: Seconds(f(self.bumpless_time)),
            gauge: GaugeConfig {
                bias: Volts(f(self.gauge.bias)),
                sensitivity: f(self.gauge.sensitivity),
                tare: Volts(f(self.gauge.tare)),
                rail_low: Volts(f(self.gauge.rail_low)),
                rail_high: Volts(f(self.gauge.rail_high)),
                rail_margin: Volts(f(self.gauge.rail_margin)),
            },
            pvdf: PvdfConfig {
                offset: Volts(f(self.pvdf.offset)),
                gain: f(self.pvdf.gain),
                lowpass: some_if_positive(self.pvdf.lowpass).map(|x| Hertz(f(x))),
                highpass: Hertz(f(self.pvdf.highpass)),
                rail_low: Volts(f(self.pvdf.rail_low)),
                rail_high: Volts(f(self.pvdf.rail_high)),
                rail_margin: Volts(f(self.pvdf.rail_margin)),
                rate_limit: Volts(f(self.pvdf.rate_limit)),
            },
            output: OutputConfig {
                limit: Volts(f(self.output.limit)),
                full_scale: Volts(f(self.output.full_scale)),
                dead_zone: some_if_positive(self.output.dead_zone_width).map(|w| DeadZone {
                    width: Volts(f(w)),
                    band: Volts(f(self.output.dead_zone_band)),
                }),
            },
            supervisor: SupervisorConfig {
                force_limit: Newtons(f(self.supervisor.force_limit)),
                watchdog_periods: self.supervisor.watchdog_periods,
                open_force_rate: f(self.supervisor.open_force_rate),
                open_ratio: f(self.supervisor.open_ratio),
                open_samples: self.supervisor.open_samples,
            },
        };
        let g = &self.grasp;
        GraspConfig {
            controller,
            approach_duty: f(g.approach_duty),
            approach_timeout: Seconds(f(g.approach_timeout)),
            contact_force_rate: f(g.contact_force_rate),
            contact_force: Newtons(f(g.contact_force)),
            contact_blanking: Seconds(f(g.contact_blanking)),
            tolerance: Newtons(f(g.tolerance)),
            tolerance_fraction: f(g.tolerance_fraction),
            settle_time: Seconds(f(g.settle_time)),
            integral_gain: f(g.integral_gain),
            integral_zone: Newtons(f(g.integral_zone)),
            integral_limit: Volts(f(g.integral_limit)),
            force_timeout: Seconds(f(g.force_timeout)),
            hold_band: Newtons(f(g.hold_band)),
            hold_fraction: f(g.hold_fraction),
            release_duty: f(g.release_duty),
            release_time: Seconds(f(g.release_time)),
            reflex: ReflexConfig {
                enabled: g.reflex.enabled,
                factor: f(g.reflex.factor),
                step: Newtons(f(g.reflex.step)),
                refractory: Seconds(f(g.reflex.refractory)),
            },
        }
    }

    /// Checks the section with the firmware's own checks: [`ForceController::try_new`] on the
    /// controller, [`GraspConfig::validate`] on the sequencer. An error names the field's path
    /// in the file, its place and the firmware's reason.
    pub(crate) fn check(&self, text: &str, doc: &toml_edit::Document<&str>) -> Result<GraspConfig> {
        // Negative or zero optional settings would silently mean "none": refuse them here.
        for (path, v) in [
            ("controller.derivative_lowpass", self.derivative_lowpass),
            ("controller.setpoint_ramp", self.setpoint_ramp),
            ("controller.pvdf.lowpass", self.pvdf.lowpass),
            (
                "controller.output.dead_zone_width",
                self.output.dead_zone_width,
            ),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(text, doc, path, "a finite value >= 0 (0 = none)"));
            }
        }
        let sr = self.sample_rate;
        if !(sr.is_finite() && (1.0..=1.0e6).contains(&sr)) {
            return Err(invalid(
                text,
                doc,
                "controller.sample_rate",
                "in [1, 1e6] Hz (a sample period from 1 µs to 1 s)",
            ));
        }
        let g = self.to_firmware();
        ForceController::try_new(g.controller)
            .map_err(|e| firmware_error(text, doc, "controller", &e))?;
        g.validate()
            .map_err(|e| firmware_error(text, doc, "controller.grasp", &e))?;
        Ok(g)
    }
}

/// The firmware's error on the field's path in the file (`prefix` for the sequencer's fields).
fn firmware_error(
    text: &str,
    doc: &toml_edit::Document<&str>,
    prefix: &str,
    e: &piezogrip_firmware::Error,
) -> crate::error::Error {
    use piezogrip_firmware::Error as F;
    let name = match e {
        F::NonFinite(n) | F::NonPositive(n) | F::Negative(n) | F::Zero(n) | F::InvertedRange(n) => {
            *n
        }
        F::AboveMaximum { name, .. } | F::BelowMinimum { name, .. } => *name,
        F::Faulted(_) => "",
    };
    let field = match name {
        "sample_period" => "sample_rate".to_string(),
        "gauge.rails" => "gauge.rail_low".into(),
        "pvdf.rails" => "pvdf.rail_low".into(),
        "output.dead_zone.width" => "output.dead_zone_width".into(),
        "output.dead_zone.band" => "output.dead_zone_band".into(),
        n => n.to_string(),
    };
    // The sequencer's own fields sit under [controller.grasp]; its controller's under
    // [controller].
    let is_grasp = prefix.ends_with("grasp")
        && (field.starts_with("reflex.")
            || [
                "approach_duty",
                "approach_timeout",
                "contact_force_rate",
                "contact_force",
                "contact_blanking",
                "tolerance",
                "tolerance_fraction",
                "settle_time",
                "integral_gain",
                "integral_zone",
                "integral_limit",
                "force_timeout",
                "hold_band",
                "hold_fraction",
                "release_duty",
                "release_time",
            ]
            .contains(&field.as_str()));
    let path = if is_grasp {
        format!("controller.grasp.{field}")
    } else {
        format!("controller.{field}")
    };
    let reason = match e {
        F::NonFinite(_) => "a finite number".to_string(),
        F::NonPositive(_) => "a number > 0".into(),
        F::Negative(_) => "a number >= 0".into(),
        F::Zero(_) => "a non-zero number".into(),
        F::InvertedRange(_) => "rail_low below rail_high, with the margins inside".into(),
        F::AboveMaximum { max, .. } => format!("at most {max}"),
        F::BelowMinimum { min, .. } => format!("at least {min}"),
        F::Faulted(_) => e.to_string(),
    };
    invalid(
        text,
        doc,
        &path,
        format!("{reason} (firmware: {e}; see the comment above the field for its unit and range)"),
    )
}
