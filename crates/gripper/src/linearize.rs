//! G(s) and R(s) of the simulated apparatus around an operating force, from small-signal tests
//! on the simulator — what a user would do on the bench, done on the physics of `plant`.
//!
//! The test (§3.1's open-loop step, both ways): the jaws at rest on the object at the operating
//! force F₀ (the self-locking worm holds it with no drive), then a drive step of `+U`, and in a
//! second run `−U`. `U` is chosen above the drive's dead zone (the brush drop and the bridge's
//! switch drop, 1.5× their sum: 3.45 V on the Rhino XR-1) — outside the continuous amplifier's
//! dead zone, and large beside the PWM stage's stiction and brush-film effects; a step that
//! does not move the force beyond the gauge noise is reported as such, not fitted. The record ends when the force has moved by half of F₀ (or after
//! `duration`), so the contact neither opens nor leaves the neighbourhood of F₀.
//!
//! **G(s)**: both records are fitted together by `ident`'s least squares (eq. (1)'s form: type
//! 1, one zero, four poles), with its Cramér–Rao standard errors. The two directions' own
//! residuals are reported: they differ where the dead zone, backlash and friction matter.
//!
//! **R(s)**: the film's mode (6.75 kHz on the Rhino XR-1) lies far above what a drive step
//! excites, so only R(s)'s low-frequency slope k_r (rate-signal volts per force-signal volt per
//! second) is identifiable from these tests. It is fitted by least squares on the *integrated*
//! rate signal against the force signal's change (no differentiation of gauge noise); the
//! mode's natural frequency and damping are taken from `[apparatus.pvdf]` and stated as such:
//! `R(s) = k_r ω² s / (s² + 2ζω s + ω²)`, the form of eq. (4).
//!
//! **Standard errors** are the fit's Cramér–Rao bounds: they measure what the noise leaves
//! uncertain, not a model-structure error — which the fit's residual warning reports (on the
//! linear parts, noise-free, the bounds are tiny while the fitted 100 rad/s pole sits near 89).
//!
//! **Validity**: from 2π/T (T the record's length: slower dynamics are not seen) to the fastest
//! fitted pole or zero (and at most a third of the record's Nyquist rate): above it the
//! apparatus's unmodelled fast poles (armature, jaw, gauge, ≥ 5000 rad/s) bend the fit — on the
//! Rhino XR-1's linear parts the fitted 100 rad/s pole comes out near 89 rad/s to absorb them.

use piezogrip_ident::{PlantFitOptions, StepRecord, fit_plant};
use piezogrip_lti::TransferFunction;
use piezogrip_plant::{Apparatus, Drive, Initial, Plant};
use serde::Serialize;

/// What the tests run on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Parts {
    /// The apparatus as it is (PWM, dead zone, friction, backlash, stiffening contact, noise).
    Full,
    /// Its linear parts only ([`Apparatus::linearized`]: what eq. (3) assumes, §3.1).
    Linear,
}

/// Options of [`linearize`].
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Operating force F₀, N, > 0. Default 2.7 N (the thesis's step target, §2.4).
    pub force: f64,
    /// Step amplitude U, V, > 0; `None` picks 1.5× the drive's dead zone (see module docs).
    pub amplitude: Option<f64>,
    /// Longest record after the step, s, in [0.02, 5]. Default 0.3 s (4.5 time constants of
    /// eq. (3)'s slowest pole).
    pub duration: f64,
    /// Full apparatus or its linear parts.
    pub parts: Parts,
    /// Noise seed.
    pub seed: u64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            force: 2.7,
            amplitude: None,
            duration: 0.3,
            parts: Parts::Full,
            seed: 0,
        }
    }
}

/// Pre-trigger time, s.
const PRE: f64 = 0.02;
/// Recorded sample interval, s.
const RECORD: f64 = 5e-4;

/// The result.
#[derive(Debug, Clone, Serialize)]
pub struct Linearization {
    /// Operating force, N.
    pub force: f64,
    /// Step amplitude used, V.
    pub amplitude: f64,
    /// What the tests ran on.
    pub parts: Parts,
    /// Length of each record after the step, s.
    pub duration: f64,
    /// G(s), force signal (V) per drive voltage (V), as an expression.
    pub plant: String,
    /// G(s)'s gain k (leading numerator coefficient) and its standard error.
    pub plant_gain: [f64; 2],
    /// G(s)'s zeros (rad/s, at s = −a) and their standard errors (NaN where not available).
    pub plant_zeros: Vec<[f64; 2]>,
    /// G(s)'s poles besides the integrator (rad/s, at s = −b) and their standard errors.
    pub plant_poles: Vec<[f64; 2]>,
    /// Normalised RMS error of the fit on the closing (+U) and opening (−U) records.
    pub nrmse: [f64; 2],
    /// R(s), rate signal (V) per force signal (V), as an expression.
    pub rate_sensor: String,
    /// R(s)'s low-frequency slope k_r, s, and its standard error.
    pub rate_slope: [f64; 2],
    /// The film mode's natural frequency ω (rad/s) and damping ζ, from `[apparatus.pvdf]`.
    pub film_mode: [f64; 2],
    /// The band over which the model holds, rad/s (module docs).
    pub valid_from: f64,
    /// Upper end of that band, rad/s.
    pub valid_to: f64,
    /// The fit's warnings, in words.
    pub warnings: Vec<String>,
}

/// Why a linearisation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A bad option.
    #[error("{name} = {value}: expected {expected}")]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        expected: &'static str,
    },
    /// The apparatus could not be built or run.
    #[error("apparatus: {0}")]
    Plant(String),
    /// The force did not move (the step stayed in the dead zone) or the contact opened.
    #[error("{0}")]
    NoResponse(String),
    /// The fit failed.
    #[error("fit: {0}")]
    Fit(String),
}

/// One step test: (times from the run's start, force signal with the offset removed, the
/// integrated rate signal, the force signal's change).
struct Test {
    time: Vec<f64>,
    force: Vec<f64>,
    rate_integral: Vec<f64>,
}

fn run_test(a: &Apparatus, o: &Options, u: f64, t_end: f64) -> Result<Test, Error> {
    let mut p = Plant::new(a, Initial::InContact { force: o.force }, o.seed)
        .map_err(|e| Error::Plant(e.to_string()))?;
    let dt = a.simulation.dt;
    let every = (RECORD / dt).round().max(1.0) as usize;
    let steps = ((PRE + t_end) / dt).round() as usize;
    let mut t = Test {
        time: Vec::with_capacity(steps / every + 1),
        force: Vec::with_capacity(steps / every + 1),
        rate_integral: Vec::with_capacity(steps / every + 1),
    };
    let (mut integral, mut last_rate) = (0.0, None::<f64>);
    let mut offset = None;
    for i in 0..steps {
        let time = (i + 1) as f64 * dt;
        let r = p.step(Drive::Voltage(if time > PRE { u } else { 0.0 }));
        if let Some(l) = last_rate {
            integral += 0.5 * (l + r.rate_signal) * dt;
        }
        last_rate = Some(r.rate_signal);
        if (i + 1) % every == 0 {
            if !r.contact {
                return Err(Error::NoResponse(format!(
                    "the contact opened {:.3} s after a {u} V step at {} N; lower the amplitude \
                     or raise the operating force",
                    time - PRE,
                    o.force
                )));
            }
            t.time.push(time);
            t.force.push(r.force_signal);
            t.rate_integral.push(integral);
        }
        if i + 1 == (PRE / dt).round() as usize {
            offset = Some(r.force_signal);
        }
    }
    if !p.is_sane() {
        return Err(Error::Plant(format!("diverged: {}", p.state_summary())));
    }
    let off = offset.unwrap_or(0.0);
    for f in &mut t.force {
        *f -= off;
    }
    Ok(t)
}

/// Linearises `apparatus` around `o.force` (module docs).
pub fn linearize(apparatus: &Apparatus, o: &Options) -> Result<Linearization, Error> {
    if !(o.force.is_finite() && o.force > 0.0 && o.force < apparatus.linkage.force_limit) {
        return Err(Error::InvalidOption {
            name: "operating force",
            value: o.force,
            expected: "a force in (0, linkage.force_limit) N",
        });
    }
    if !(o.duration.is_finite() && (0.02..=5.0).contains(&o.duration)) {
        return Err(Error::InvalidOption {
            name: "duration",
            value: o.duration,
            expected: "a time in [0.02, 5] s",
        });
    }
    let a = match o.parts {
        Parts::Full => apparatus.clone(),
        Parts::Linear => apparatus.linearized(),
    };
    let dead_zone = a.motor.brush_drop + a.power.switch_drop;
    let u = match o.amplitude {
        Some(u) if u.is_finite() && u > 0.0 && u <= a.power.full_scale => u,
        Some(u) => {
            return Err(Error::InvalidOption {
                name: "amplitude",
                value: u,
                expected: "a voltage in (0, power.full_scale] V",
            });
        }
        None => (1.5 * dead_zone).max(0.5).min(a.power.full_scale),
    };
    // The record's length: until the force moved by F₀/2 on the closing test, at most
    // `duration`. The opening test runs as long, so it loses at most about F₀/2 too.
    let half = 0.5 * o.force * a.adder_volts_per_newton();
    let probe = run_test(&a, o, u, o.duration)?;
    let t_end = probe
        .time
        .iter()
        .zip(&probe.force)
        .find(|(_, f)| f.abs() >= half)
        .map_or(o.duration, |(t, _)| (t - PRE).max(0.02));
    let up = if t_end < o.duration {
        run_test(&a, o, u, t_end)?
    } else {
        probe
    };
    let down = run_test(&a, o, -u, t_end)?;
    let moved = up.force.last().copied().unwrap_or(0.0).abs();
    let noise = 3.0 * a.gauge.noise_rms * a.electronics.offset_gain;
    if moved <= noise.max(1e-6) {
        return Err(Error::NoResponse(format!(
            "a {u} V step moved the force signal by {moved:.3e} V in {t_end:.3} s: inside the \
             dead zone or the noise; raise the amplitude"
        )));
    }
    let rec = |t: &Test, amp: f64| {
        StepRecord::new(t.time.clone(), t.force.clone(), amp, PRE)
            .map_err(|e| Error::Fit(e.to_string()))
    };
    let records = [rec(&up, u)?, rec(&down, -u)?];
    let report =
        fit_plant(&records, &PlantFitOptions::default()).map_err(|e| Error::Fit(e.to_string()))?;
    let s = report.summary();
    let g: TransferFunction = s
        .transfer_function()
        .map_err(|e| Error::Fit(e.to_string()))?;
    let se = &s.std_errors;
    let nan = |x: Option<f64>| x.unwrap_or(f64::NAN);
    let plant_zeros: Vec<[f64; 2]> = s
        .model
        .a
        .iter()
        .enumerate()
        .map(|(i, z)| [*z, nan(se.zeros.get(i).copied().flatten())])
        .collect();
    // The report's pole list counts the integrator first (its standard error 0).
    let offset = se.poles.len().saturating_sub(s.model.b.len());
    let plant_poles: Vec<[f64; 2]> = s
        .model
        .b
        .iter()
        .enumerate()
        .map(|(i, p)| [*p, nan(se.poles.get(i + offset).copied().flatten())])
        .collect();
    let nrmse = [
        s.records.first().map_or(f64::NAN, |r| r.fit.nrmse),
        s.records.get(1).map_or(f64::NAN, |r| r.fit.nrmse),
    ];
    // R(s): least squares of the integrated rate signal on the force signal's change, both
    // records, after the step.
    let (mut sxy, mut sxx, mut n) = (0.0, 0.0, 0usize);
    let mut pairs = Vec::new();
    for t in [&up, &down] {
        let k0 = t.time.iter().position(|&x| x > PRE).unwrap_or(0);
        let (i0, f0) = (t.rate_integral[k0], t.force[k0]);
        for k in k0..t.time.len() {
            let (x, y) = (t.force[k] - f0, t.rate_integral[k] - i0);
            sxy += x * y;
            sxx += x * x;
            n += 1;
            pairs.push((x, y));
        }
    }
    if sxx <= 0.0 || n < 3 {
        return Err(Error::NoResponse("the force signal did not change".into()));
    }
    let kr = sxy / sxx;
    let rss: f64 = pairs.iter().map(|(x, y)| (y - kr * x).powi(2)).sum();
    let kr_se = (rss / (n - 1) as f64 / sxx).sqrt();
    let (w, z) = (a.pvdf.natural_frequency, a.pvdf.damping_ratio);
    let r = TransferFunction::from_descending(&[kr * w * w, 0.0], &[1.0, 2.0 * z * w, w * w])
        .map_err(|e| Error::Fit(format!("rate sensor: {e}")))?;
    let fastest = plant_poles
        .iter()
        .map(|p| p[0])
        .chain(plant_zeros.iter().map(|z| z[0]))
        .fold(0.0f64, f64::max);
    let valid_from = std::f64::consts::TAU / t_end;
    let valid_to = (std::f64::consts::PI / RECORD / 3.0).min(fastest);
    Ok(Linearization {
        force: o.force,
        amplitude: u,
        parts: o.parts,
        duration: t_end,
        plant: g.to_string(),
        plant_gain: [s.model.k, nan(se.gain)],
        plant_zeros,
        plant_poles,
        nrmse,
        rate_sensor: r.to_string(),
        rate_slope: [kr, kr_se],
        film_mode: [w, z],
        valid_from,
        valid_to,
        warnings: s.warnings.iter().map(|w| w.message.clone()).collect(),
    })
}

impl Linearization {
    /// The `[model]` section this linearisation gives, with its provenance, standard errors and
    /// validity band (`rate_slope` in s; zeros and poles in rad/s).
    pub fn model_section(&self) -> crate::ModelSection {
        use crate::model::{StdError, TfText};
        let parts = match self.parts {
            Parts::Full => "the full apparatus",
            Parts::Linear => "the apparatus's linear parts",
        };
        let se = [
            ("plant_gain".to_string(), StdError::One(self.plant_gain[1])),
            (
                "plant_zeros".to_string(),
                StdError::Many(self.plant_zeros.iter().map(|z| z[1]).collect()),
            ),
            (
                "plant_poles".to_string(),
                StdError::Many(self.plant_poles.iter().map(|p| p[1]).collect()),
            ),
            ("rate_slope".to_string(), StdError::One(self.rate_slope[1])),
        ];
        crate::ModelSection {
            source: format!(
                "linearised from {parts} at {} N (±{:.3} V drive steps, {:.3} s records; R(s)'s \
                 film mode from [apparatus.pvdf])",
                self.force, self.amplitude, self.duration
            ),
            plant: TfText::Expr(self.plant.clone()),
            rate_sensor: TfText::Expr(self.rate_sensor.clone()),
            standard_errors: Some(se.into_iter().collect()),
            valid_from: Some(self.valid_from),
            valid_to: (self.valid_to > self.valid_from).then_some(self.valid_to),
            written_hash: None,
        }
    }
}
