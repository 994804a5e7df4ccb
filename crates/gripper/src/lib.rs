//! The gripper file (`gripper.toml`): one description of one gripper, the centre of the tool.
//!
//! ```text
//! [apparatus]   the rig as physics: every table of an apparatus file (crates/plant), nested
//! [model]       the linear G(s) and R(s), with where they came from (and a fit's standard errors)
//! [controller]  the firmware's ControllerConfig and GraspConfig: law, K, ℓ, sample rate, filters,
//!               supervisor limits, grasp settings
//! ```
//!
//! [`TEMPLATE`] is the thesis's Rhino XR-1 with a comment on every field (unit, allowed range,
//! where the default comes from); it is embedded, so it is also the default gripper
//! ([`Gripper::rhino_xr1`]) of every command that is given no file.
//!
//! Reading ([`Gripper::parse`]) checks every field with the owning crate's own checks —
//! [`Apparatus::validate`] for `[apparatus]`, properness and pole locations for `[model]`, the
//! firmware's `ForceController::try_new` and `GraspConfig::validate` for `[controller]` — and
//! every error names the field path, its line and column in the file, the value as written and
//! what is allowed; an unknown key is refused with the valid ones listed:
//!
//! ```
//! use piezogrip_gripper::{Gripper, TEMPLATE};
//! let g = Gripper::parse(TEMPLATE).unwrap();
//! assert_eq!(g.controller.gain, 300.0);
//! let bad = TEMPLATE.replace("rate_gain = 25.0", "rate_gain = -25.0");
//! let e = Gripper::parse(&bad).unwrap_err().to_string();
//! assert!(e.contains("controller.rate_gain") && e.contains("-25.0") && e.contains("column"), "{e}");
//! ```
//!
//! Writing ([`write`]) goes through `toml_edit`, so a command that writes its result into the
//! file (`identify plant --write`, `tune --write`, `linearize --write`) changes only its own keys
//! and keeps every other byte; [`emit`] turns `[controller]` into the firmware's configuration
//! (a Rust `const`, JSON or TOML). The crate does no I/O: text in, text out.

pub mod controller;
pub mod emit;
pub mod error;
pub mod linearize;
pub mod model;
pub mod write;

pub use controller::ControllerSection;
pub use error::{Error, Result, line_column};
pub use model::{Model, ModelSection, StdError, TfText};

use piezogrip_firmware::GraspConfig;
use piezogrip_plant::Apparatus;
use serde::Deserialize;

/// The thesis's gripper, commented field by field: what `piezogrip init` writes and the default
/// of every command.
pub const TEMPLATE: &str = include_str!("rhino_xr1.toml");

/// The largest gripper file read, bytes (the template is about 20 kB).
pub const MAX_FILE_BYTES: usize = 1 << 20;

/// One gripper, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Gripper {
    /// The rig as physics.
    pub apparatus: Apparatus,
    /// G(s) and R(s) with their provenance.
    pub model: Model,
    /// The controller settings as written (SI, f64).
    pub controller: ControllerSection,
    /// The same settings as the firmware's configuration (f32), validated by its `try_new`.
    pub firmware: GraspConfig,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    apparatus: Apparatus,
    model: ModelSection,
    #[serde(default)]
    controller: ControllerSection,
}

impl Gripper {
    /// The embedded Rhino XR-1 ([`TEMPLATE`]).
    pub fn rhino_xr1() -> Self {
        Self::parse(TEMPLATE).expect("the embedded template is a valid gripper file")
    }

    /// Reads and checks a gripper file.
    pub fn parse(text: &str) -> Result<Self> {
        if text.len() > MAX_FILE_BYTES {
            return Err(Error::Syntax {
                line: 1,
                column: 1,
                message: format!(
                    "the file has {} bytes; at most {MAX_FILE_BYTES} are read",
                    text.len()
                ),
            });
        }
        let doc = toml_edit::Document::parse(text).map_err(|e| {
            let (line, column) = e.span().map_or((1, 1), |s| line_column(text, s.start));
            Error::Syntax {
                line,
                column,
                message: e.message().trim().to_string(),
            }
        })?;
        let raw: Raw = toml::from_str(text).map_err(|e| error::from_toml(text, &e))?;
        raw.apparatus
            .validate()
            .map_err(|e| apparatus_error(text, &doc, &e))?;
        let model = Model::from_section(raw.model, text, &doc)?;
        let firmware = raw.controller.check(text, &doc)?;
        Ok(Self {
            apparatus: raw.apparatus,
            model,
            controller: raw.controller,
            firmware,
        })
    }

    /// The gripper's name (its apparatus's `name`).
    pub fn name(&self) -> &str {
        &self.apparatus.name
    }

    /// The default gains of every command: (K, ℓ), V/V.
    pub fn gains(&self) -> (f64, f64) {
        (self.controller.gain, self.controller.rate_gain)
    }
}

/// The plant's error on its path under `[apparatus]`.
fn apparatus_error(
    text: &str,
    doc: &toml_edit::Document<&str>,
    e: &piezogrip_plant::Error,
) -> Error {
    use piezogrip_plant::Error as P;
    let (parameter, allowed) = match e {
        P::NonFinite { parameter } => (parameter.clone(), "a finite number".to_string()),
        P::OutOfRange {
            parameter, allowed, ..
        } => (parameter.clone(), allowed.clone()),
        P::StepTooCoarse { max, mode, .. } => (
            "simulation.dt".to_string(),
            format!("in (0, {max:e}] s to resolve the {mode}"),
        ),
        other => (String::new(), other.to_string()),
    };
    let path = if parameter.is_empty() {
        "apparatus".to_string()
    } else {
        format!("apparatus.{parameter}")
    };
    error::invalid(text, doc, &path, allowed)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The template is the thesis's gripper: its apparatus is the plant crate's preset, its model
    /// the thesis crate's printed eq. (3)/(4), its controller the firmware's Test 1 default.
    #[test]
    fn template_is_the_thesis_gripper() {
        let g = Gripper::rhino_xr1();
        assert_eq!(g.apparatus, Apparatus::rhino_xr1());
        assert_eq!(g.model.plant, piezogrip_thesis::plant());
        assert_eq!(g.model.rate_sensor, piezogrip_thesis::rate_sensor());
        assert_eq!(g.firmware, GraspConfig::default());
        assert_eq!(
            g.gains(),
            (
                piezogrip_thesis::TEST1.gain,
                piezogrip_thesis::TEST1.rate_gain
            )
        );
    }

    /// Every key of the template has a comment line right above it (unit, range, source).
    #[test]
    fn every_template_field_is_commented() {
        let lines: Vec<&str> = TEMPLATE.lines().collect();
        let mut keys = 0;
        for (i, l) in lines.iter().enumerate() {
            let l = l.trim();
            if l.is_empty() || l.starts_with('#') || l.starts_with('[') {
                continue;
            }
            keys += 1;
            assert!(
                i > 0 && lines[i - 1].trim_start().starts_with('#'),
                "line {}: `{l}` has no comment above it",
                i + 1
            );
        }
        assert!(keys > 100, "{keys} keys");
    }

    fn err(text: &str) -> Error {
        Gripper::parse(text).unwrap_err()
    }

    /// The bad-input cases of issue 11, each with its field, place and reason.
    #[test]
    fn bad_input_names_field_line_column() {
        // Wrong type.
        let t = TEMPLATE.replace("gain = 300.0", "gain = \"fast\"");
        match err(&t) {
            Error::Syntax {
                line,
                column,
                message,
            } => {
                let want = t.find("\"fast\"").unwrap();
                assert_eq!((line, column), line_column(&t, want));
                assert!(message.contains("expected"), "{message}");
            }
            e => panic!("{e:?}"),
        }
        // Unknown key, with the valid ones listed.
        let t = TEMPLATE.replace(
            "[apparatus.motor]\n",
            "[apparatus.motor]\nrotor_mass = 1.0\n",
        );
        let e = err(&t).to_string();
        assert!(
            e.contains("rotor_mass") && e.contains("armature_resistance") && e.contains("line"),
            "{e}"
        );
        // Out of range, in each section.
        for (from, to, path) in [
            (
                "backlash = 0.2",
                "backlash = -0.2",
                "apparatus.gearbox.backlash",
            ),
            (
                "force_limit = 25.0\n# Watchdog",
                "force_limit = 40.0\n# Watchdog",
                "controller.supervisor.force_limit",
            ),
            (
                "sample_rate = 1000.0",
                "sample_rate = 0.5",
                "controller.sample_rate",
            ),
            (
                "approach_duty = 0.3",
                "approach_duty = 1.5",
                "controller.grasp.approach_duty",
            ),
        ] {
            assert!(TEMPLATE.contains(from), "{from}");
            let t = TEMPLATE.replacen(from, to, 1);
            match err(&t) {
                Error::Invalid {
                    path: p,
                    line,
                    column,
                    value,
                    allowed,
                } => {
                    assert_eq!(p, path);
                    let value_at = t.find(to).unwrap() + to.find('=').unwrap() + 2;
                    assert_eq!((line, column), line_column(&t, value_at), "{path}");
                    assert!(to.contains(&value), "{value}");
                    assert!(!allowed.is_empty());
                }
                e => panic!("{path}: {e:?}"),
            }
        }
        // Improper plant; unstable rate sensor.
        let t = TEMPLATE.replace(
            "plant = \"830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))\"",
            "plant = \"s^2/(s+1)\"",
        );
        let e = err(&t).to_string();
        assert!(e.contains("model.plant") && e.contains("improper"), "{e}");
        let t = TEMPLATE.replace(
            "rate_sensor = \"1e6*s/(s^2+1.4e4*s+1.8e9)\"",
            "rate_sensor = \"1e6*s/(s^2-1.4e4*s+1.8e9)\"",
        );
        let e = err(&t).to_string();
        assert!(
            e.contains("model.rate_sensor") && e.contains("stable"),
            "{e}"
        );
        // Coefficient lists are accepted.
        let t = TEMPLATE.replace(
            "rate_sensor = \"1e6*s/(s^2+1.4e4*s+1.8e9)\"",
            "rate_sensor = { num = [1e6, 0.0], den = [1.0, 1.4e4, 1.8e9] }",
        );
        assert_eq!(
            Gripper::parse(&t).unwrap().model.rate_sensor,
            piezogrip_thesis::rate_sensor()
        );
    }
}
