//! `[model]`: the linear plant G(s) and rate sensor R(s), with where they came from.
//!
//! Each transfer function is an expression in `s` (`"830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))"`)
//! or a table `{ num = [...], den = [...] }` of descending coefficients. The plant must be proper
//! with no pole in the open right half-plane (an integrator is the thesis's G(s), eq. (3)); the
//! rate sensor must be proper and stable (a film's band-pass, eq. (4)).

use crate::error::{Result, invalid};
use piezogrip_lti::TransferFunction;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The `[model]` section as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    /// Where the model comes from, free text.
    pub source: String,
    /// G(s), force signal (V) per drive voltage (V).
    pub plant: TfText,
    /// R(s), rate signal (V) per force signal (V).
    pub rate_sensor: TfText,
    /// Standard errors of a fit, by parameter name (`plant_gain`, `plant_zeros`, `plant_poles`,
    /// …; rad/s for zeros and poles, the gain's own unit for gains); `nan` where a parameter
    /// was not identifiable. Absent unless identified or linearised.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub standard_errors: Option<BTreeMap<String, StdError>>,
    /// Lowest frequency at which the model was checked, rad/s. Absent unless measured.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub valid_from: Option<f64>,
    /// Highest frequency at which the model was checked, rad/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub valid_to: Option<f64>,
    /// Hash of the section's values when a command last wrote it (see [`crate::write`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub written_hash: Option<String>,
}

/// A transfer function in the file: an expression, or descending coefficients.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum TfText {
    /// An expression in `s`.
    Expr(String),
    /// Descending coefficients.
    Coefficients {
        /// Numerator, highest power first.
        num: Vec<f64>,
        /// Denominator, highest power first.
        den: Vec<f64>,
    },
}

/// One standard error or a list of them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum StdError {
    /// One parameter's.
    One(f64),
    /// Several (zeros, poles), in the order of the model's.
    Many(Vec<f64>),
}

/// The checked model.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// G(s): force signal (V) per drive voltage (V).
    pub plant: TransferFunction,
    /// R(s): rate signal (V) per force signal (V).
    pub rate_sensor: TransferFunction,
    /// The section as written (source, standard errors, validity band).
    pub section: ModelSection,
}

impl TfText {
    fn to_tf(&self) -> std::result::Result<TransferFunction, String> {
        match self {
            TfText::Expr(e) => piezogrip_lti::parse(e).map_err(|e| e.to_string()),
            TfText::Coefficients { num, den } => {
                TransferFunction::from_descending(num, den).map_err(|e| e.to_string())
            }
        }
    }
}

/// Which stability a transfer function must have.
#[derive(Clone, Copy)]
enum Need {
    /// No pole with a positive real part (integrators allowed).
    NoRhpPole,
    /// Every pole with a negative real part.
    Stable,
}

fn check(
    text: &str,
    doc: &toml_edit::Document<&str>,
    path: &str,
    tf: &TfText,
    need: Need,
) -> Result<TransferFunction> {
    let what = match need {
        Need::NoRhpPole => "a proper transfer function with no pole in the open right half-plane",
        Need::Stable => {
            "a proper, stable transfer function (every pole in the open left half-plane)"
        }
    };
    let g = tf
        .to_tf()
        .map_err(|e| invalid(text, doc, path, format!("expected {what}: {e}")))?;
    if !g.is_proper() {
        return Err(invalid(
            text,
            doc,
            path,
            format!(
                "expected {what}; it is improper (numerator degree {} > denominator degree {})",
                g.num().degree(),
                g.den().degree()
            ),
        ));
    }
    let poles = g
        .poles()
        .map_err(|e| invalid(text, doc, path, format!("its poles: {e}")))?;
    // A pole counts as on the axis within a relative 1e-9 of its size (the integrator of eq. (3)
    // comes back from the root finder as ±1e-15 or so).
    for p in &poles {
        let tol = 1e-9 * p.norm().max(1.0);
        let bad = match need {
            Need::NoRhpPole => p.re > tol,
            Need::Stable => p.re >= -tol,
        };
        if bad {
            return Err(invalid(
                text,
                doc,
                path,
                format!(
                    "expected {what}; it has a pole at {:.6e}{:+.6e}i",
                    p.re, p.im
                ),
            ));
        }
    }
    Ok(g)
}

impl Model {
    /// Checks the section read from `text` (parsed as `doc`).
    pub(crate) fn from_section(
        section: ModelSection,
        text: &str,
        doc: &toml_edit::Document<&str>,
    ) -> Result<Self> {
        let plant = check(text, doc, "model.plant", &section.plant, Need::NoRhpPole)?;
        let rate_sensor = check(
            text,
            doc,
            "model.rate_sensor",
            &section.rate_sensor,
            Need::Stable,
        )?;
        for (key, v) in [
            ("model.valid_from", section.valid_from),
            ("model.valid_to", section.valid_to),
        ] {
            if let Some(v) = v
                && !(v.is_finite() && v > 0.0)
            {
                return Err(invalid(text, doc, key, "a positive frequency, rad/s"));
            }
        }
        if let (Some(a), Some(b)) = (section.valid_from, section.valid_to)
            && b <= a
        {
            return Err(invalid(
                text,
                doc,
                "model.valid_to",
                format!("above model.valid_from = {a} rad/s"),
            ));
        }
        if let Some(se) = &section.standard_errors {
            for (k, v) in se {
                let ok = match v {
                    StdError::One(x) => x.is_nan() || *x >= 0.0,
                    StdError::Many(xs) => xs.iter().all(|x| x.is_nan() || *x >= 0.0),
                };
                if !ok {
                    return Err(invalid(
                        text,
                        doc,
                        &format!("model.standard_errors.{k}"),
                        "standard errors >= 0 (nan where not identifiable)",
                    ));
                }
            }
        }
        Ok(Self {
            plant,
            rate_sensor,
            section,
        })
    }
}

/// `tf` as the expression [`piezogrip_lti::parse`] reads back to the same coefficients (for
/// commands that write a model).
pub fn expr(tf: &TransferFunction) -> TfText {
    TfText::Expr(tf.to_string())
}
