//! The gripper the dashboard serves: its name, its linear model G(s) and R(s), its apparatus
//! and its controller's defaults (law, K, ℓ, sample rate).
//!
//! Every endpoint takes its defaults from here: a parameter the request leaves out is the
//! served gripper's, not the thesis's. The binary builds a [`Served`] from a gripper file
//! (`piezogrip --gripper FILE dashboard`); without one the dashboard serves the thesis's Rhino
//! XR-1 ([`Served::rhino_xr1`]). `GET /api/gripper` answers what is served.

use crate::error::{Error, Result};
use piezogrip_lti::TransferFunction;
use piezogrip_plant::Apparatus;
use piezogrip_thesis::LoopKind;
use std::sync::OnceLock;

/// One gripper as the dashboard serves it.
#[derive(Debug, Clone)]
pub struct Served {
    /// Its name (the apparatus's `name`).
    pub name: String,
    /// The gripper file it was read from, as given on the command line; `None` for the
    /// embedded Rhino XR-1.
    pub file: Option<String>,
    /// Where G(s) and R(s) come from (the file's `[model] source`).
    pub model_source: String,
    /// Plant G(s), force signal (V) per drive voltage (V), as an expression in `s` (the
    /// `plant` parameter's default; checked by [`Served::validate`] as a `plant` parameter is).
    pub plant: String,
    /// Rate sensor R(s), rate signal (V) per force signal (V), as an expression in `s`.
    pub rate_sensor: String,
    /// The loop architecture by default.
    pub law: LoopKind,
    /// Feedforward gain K by default, V/V, in (0, 100000].
    pub gain: f64,
    /// Rate gain ℓ by default, V/V, in [−10000, 10000].
    pub rate_gain: f64,
    /// The firmware controller's sample rate by default, Hz, in [100, 50000].
    pub sample_rate: f64,
    /// The simulated apparatus (`/api/simulate`).
    pub apparatus: Apparatus,
}

impl Served {
    /// The thesis's gripper: eq. (3) and (4), Test 1's gains (K = 300, ℓ = 25, Figure 1),
    /// 1 kHz, the Rhino XR-1 apparatus.
    pub fn rhino_xr1() -> Self {
        Self {
            name: "Rhino XR-1 (the thesis's gripper)".into(),
            file: None,
            model_source: "thesis eq. (3) and eq. (4)".into(),
            plant: piezogrip_thesis::PLANT_EXPR.into(),
            rate_sensor: piezogrip_thesis::RATE_SENSOR_EXPR.into(),
            law: LoopKind::Fig1,
            gain: crate::params::DEFAULT_GAIN,
            rate_gain: crate::params::DEFAULT_RATE_GAIN,
            sample_rate: 1000.0,
            apparatus: Apparatus::rhino_xr1(),
        }
    }

    /// The shared thesis instance (the default of [`crate::params::Params`]).
    pub(crate) fn thesis() -> &'static Served {
        static THESIS: OnceLock<Served> = OnceLock::new();
        THESIS.get_or_init(Served::rhino_xr1)
    }

    /// Whether this is the thesis's gripper (its eq. (3) and (4) and the Rhino XR-1
    /// apparatus, from a file or not): only then does the page offer the thesis's §4.1 gain
    /// presets.
    pub fn is_thesis(&self) -> bool {
        self.plant == piezogrip_thesis::PLANT_EXPR
            && self.rate_sensor == piezogrip_thesis::RATE_SENSOR_EXPR
            && self.apparatus == Apparatus::rhino_xr1()
    }

    /// The tuner's default box: the one `piezogrip tune --gripper FILE` searches
    /// ([`piezogrip_tune::GainBox::default_for`] of this gripper's K and ℓ).
    pub fn tune_box(&self) -> piezogrip_tune::GainBox {
        piezogrip_tune::GainBox::default_for(self.gain, self.rate_gain)
    }

    /// Checks what the endpoints' own parameter checks would refuse: the defaults are in their
    /// ranges, the models are proper and small enough, the apparatus is valid. The error names
    /// the field.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &str, value: String, problem: &str, expected: &str| {
            Err(Error::bad(field, value, problem, expected))
        };
        if !(self.gain.is_finite() && self.gain > 0.0 && self.gain <= 1e5) {
            return bad(
                "gain",
                self.gain.to_string(),
                "out of range",
                crate::params::GAIN.expected,
            );
        }
        if !(self.rate_gain.is_finite() && self.rate_gain.abs() <= 1e4) {
            return bad(
                "rate_gain",
                self.rate_gain.to_string(),
                "out of range",
                crate::params::RATE_GAIN.expected,
            );
        }
        if !(100.0..=50_000.0).contains(&self.sample_rate) {
            return bad(
                "sample_rate",
                self.sample_rate.to_string(),
                "out of range for the dashboard's simulations",
                "a sample rate in [100, 50000] Hz",
            );
        }
        self.models()?;
        self.apparatus.validate().map_err(|e| {
            Error::bad(
                "apparatus",
                self.apparatus.name.clone(),
                e.to_string(),
                "a valid apparatus",
            )
        })
    }

    /// G(s) and R(s), parsed and checked as the `plant` and `rate_sensor` parameters are.
    pub fn models(&self) -> Result<(TransferFunction, TransferFunction)> {
        Ok((
            crate::params::expression("plant", &self.plant)?,
            crate::params::expression("rate_sensor", &self.rate_sensor)?,
        ))
    }

    /// The page's description of the gripper, as HTML (escaped).
    pub(crate) fn header_html(&self) -> String {
        let e = crate::escape;
        match &self.file {
            None => format!(
                "The gripper force loop of <em>Robot Gripper Control System Using PVDF Piezoelectric \
                 Sensors</em>: <strong class=\"gripper-name\">{}</strong>, plant G(s) of eq. (3), \
                 PVDF rate sensor R(s) of eq. (4), closed as in Figure 1 or Figure 23.",
                e(&self.name)
            ),
            Some(file) => format!(
                "Gripper <strong class=\"gripper-name\">{}</strong> from <code>{}</code>: plant \
                 G(s) and rate sensor R(s) from {}, closed as in Figure 1 or Figure 23.",
                e(&self.name),
                e(file),
                e(&self.model_source)
            ),
        }
    }
}
