//! The gripper: the apparatus, the simulator's scenarios, the tuner, sweeps and identification.

use crate::args::{bad, err, finite, finite_opt, floats, interruptible, pair, serde_to_py};
use crate::lti::{PyTf, as_tf};
use numpy::IntoPyArray;
use numpy::ndarray::Array2;
use piezogrip_ident::{PlantFitOptions, Record, StepOptions, StepRecord};
use piezogrip_lti::{StepInfoOptions, TransferFunction};
use piezogrip_plant::{Apparatus, PowerStageKind};
use piezogrip_sim::{ControllerChoice, Scenario, ScenarioOptions};
use piezogrip_thesis::LoopKind;
use piezogrip_tune::{Constraint, GainBox, Metrics, Objective, Problem};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// Largest simulated duration accepted from Python, s (the trace holds one row per 0.1 ms).
const MAX_T_END: f64 = 600.0;
/// Largest sweep accepted from Python, points.
const MAX_SWEEP: usize = 4_000_000;

/// The simulated apparatus (Chapters II–III): every physical parameter of the gripper, its power
/// stage and its sensors. `Apparatus()` is the Rhino XR-1 of the thesis; `Apparatus.load(path)`
/// reads a TOML file (as written by `piezogrip apparatus --out FILE`), `to_toml()` writes one.
#[pyclass(module = "piezogrip", name = "Apparatus", frozen)]
#[derive(Clone)]
pub struct PyApparatus {
    inner: Apparatus,
}

#[pymethods]
impl PyApparatus {
    /// The thesis's apparatus (Rhino XR-1).
    #[new]
    fn py_new() -> Self {
        Self {
            inner: Apparatus::rhino_xr1(),
        }
    }

    /// The thesis's apparatus (Rhino XR-1).
    #[staticmethod]
    fn rhino_xr1() -> Self {
        Self::py_new()
    }

    /// Reads and validates an apparatus TOML file (unknown keys are rejected, every field is
    /// range-checked).
    #[staticmethod]
    fn load(path: std::path::PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!("path: {}: {e}", path.display()))
        })?;
        Self::from_toml(&text).map_err(|e| bad("path", format!("{}: {e}", path.display())))
    }

    /// Parses and validates an apparatus from TOML text.
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        Apparatus::from_toml_str(text)
            .map(|inner| Self { inner })
            .map_err(|e| bad("text", e))
    }

    /// The apparatus as TOML text.
    fn to_toml(&self) -> String {
        self.inner.to_toml_string()
    }

    /// The same apparatus made linear (no backlash, friction, dead zone or saturation): its open
    /// loop reproduces eq. (3).
    fn linearized(&self) -> Self {
        Self {
            inner: self.inner.linearized(),
        }
    }

    /// Every parameter, as nested dicts (SI units; see the TOML file's comments).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serde_to_py(py, &self.inner)
    }

    fn __repr__(&self) -> String {
        format!("Apparatus(power_stage={:?})", self.inner.power.kind.name())
    }
}

/// Reads an apparatus TOML file: `Apparatus.load(path)`.
#[pyfunction]
fn load_apparatus(path: std::path::PathBuf) -> PyResult<PyApparatus> {
    PyApparatus::load(path)
}

/// `"fig1"` or `"fig23"` (the firmware's spelling table) for the argument `name`.
pub(crate) fn loop_kind(s: &str, name: &str) -> PyResult<LoopKind> {
    s.parse().map_err(|e| bad(name, format!("{s:?}: {e}")))
}

fn apparatus_of(a: Option<&Bound<'_, PyAny>>) -> PyResult<Apparatus> {
    match a {
        None => Ok(Apparatus::rhino_xr1()),
        Some(o) => {
            if let Ok(p) = o.cast::<PyApparatus>() {
                Ok(p.get().inner.clone())
            } else if let Ok(path) = o.extract::<std::path::PathBuf>() {
                Ok(PyApparatus::load(path)?.inner)
            } else {
                Err(pyo3::exceptions::PyTypeError::new_err(format!(
                    "apparatus: expected an Apparatus or a path to a TOML file, got {}",
                    o.get_type().name()?
                )))
            }
        }
    }
}

/// Runs one of the thesis's experiments on the simulated apparatus and returns a dict:
/// `trace` (a dict of numpy arrays, one row per 0.1 ms: `time` s, `reference` V, `force` N,
/// `force_signal` V, `rate_signal` V, `control` V, `duty`, `direction` (+1 close, −1 open),
/// `motor_current` A, `motor_speed` rad/s, `gap` m, `contact`), `summary` (setpoint, peak force,
/// overshoot, rise and settling times, … in N and s), `step_time`, `first_contact_time`,
/// `controller`, `power_stage` and, for `dc-response`, `dc_curve`.
///
/// `scenario` is `"dc-response"`, `"open-loop-step"`, `"force-step"` or `"impact"`. `controller`
/// is `"analog"` (the PD of Fig. 1/23) or `"digital"` (the firmware at `sample_rate` Hz, software
/// in the loop). The GIL is released while the simulator runs. A diverging run raises
/// `ValueError` with the time and state.
#[pyfunction]
#[pyo3(signature = (scenario, apparatus = None, *, gain = None, rate_gain = None, power_stage = None, t_end = None, seed = 0, voltage = None, gap = None, setpoint = None, controller = "analog", law = "fig1", sample_rate = None))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    scenario: &str,
    apparatus: Option<&Bound<'py, PyAny>>,
    gain: Option<f64>,
    rate_gain: Option<f64>,
    power_stage: Option<&str>,
    t_end: Option<f64>,
    seed: u64,
    voltage: Option<f64>,
    gap: Option<f64>,
    setpoint: Option<f64>,
    controller: &str,
    law: &str,
    sample_rate: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let sc = Scenario::parse(scenario).map_err(|e| bad("scenario", e))?;
    let app = apparatus_of(apparatus)?;
    let t_end = finite_opt(t_end, "t_end")?;
    if let Some(t) = t_end
        && !(t > 0.0 && t <= MAX_T_END)
    {
        return Err(bad(
            "t_end",
            format!("{t} s: expected 0 < t_end ≤ {MAX_T_END} s"),
        ));
    }
    let power_stage = power_stage
        .map(|s| {
            PowerStageKind::parse(s).ok_or_else(|| {
                bad(
                    "power_stage",
                    format!("{s:?}: expected \"pwm\" or \"linear\""),
                )
            })
        })
        .transpose()?;
    let law = loop_kind(law, "law")?;
    let controller = match controller {
        "analog" => {
            if sample_rate.is_some() {
                return Err(bad("sample_rate", "only with controller=\"digital\""));
            }
            ControllerChoice::Analog { law }
        }
        "digital" => {
            let hz = finite(sample_rate.unwrap_or(1000.0), "sample_rate")?;
            if !(hz > 0.0 && hz <= 50_000.0) {
                return Err(bad(
                    "sample_rate",
                    format!("{hz} Hz: expected 0 < sample_rate ≤ 50 kHz"),
                ));
            }
            ControllerChoice::Firmware {
                law,
                sample_period: 1.0 / hz,
            }
        }
        other => {
            return Err(bad(
                "controller",
                format!("{other:?}: expected \"analog\" or \"digital\""),
            ));
        }
    };
    let opts = ScenarioOptions {
        gain: finite_opt(gain, "gain")?,
        rate_gain: finite_opt(rate_gain, "rate_gain")?,
        power_stage,
        t_end,
        seed,
        voltage: finite_opt(voltage, "voltage")?,
        gap: finite_opt(gap, "gap")?,
        reference: None,
        setpoint: finite_opt(setpoint, "setpoint")?,
        controller,
    };
    let out = interruptible(py, "simulate", move || {
        piezogrip_sim::run_scenario(&app, sc, &opts)
    })?
    .map_err(|e| err("simulate", e))?;
    let d = PyDict::new(py);
    let tr = &out.trace;
    let td = PyDict::new(py);
    td.set_item("time", tr.time.clone().into_pyarray(py))?;
    td.set_item("reference", tr.reference.clone().into_pyarray(py))?;
    td.set_item("force", tr.force.clone().into_pyarray(py))?;
    td.set_item("force_signal", tr.force_signal.clone().into_pyarray(py))?;
    td.set_item("rate_signal", tr.rate_signal.clone().into_pyarray(py))?;
    td.set_item("control", tr.control.clone().into_pyarray(py))?;
    td.set_item("duty", tr.duty.clone().into_pyarray(py))?;
    td.set_item("direction", tr.direction.clone().into_pyarray(py))?;
    td.set_item("motor_current", tr.motor_current.clone().into_pyarray(py))?;
    td.set_item("motor_speed", tr.motor_speed.clone().into_pyarray(py))?;
    td.set_item("gap", tr.gap.clone().into_pyarray(py))?;
    td.set_item("contact", tr.contact.clone().into_pyarray(py))?;
    d.set_item("trace", td)?;
    d.set_item("summary", serde_to_py(py, &out.summary)?)?;
    d.set_item("scenario", out.scenario)?;
    d.set_item("power_stage", out.power_stage)?;
    d.set_item("controller", &out.controller)?;
    d.set_item("step_time", out.step_time)?;
    d.set_item("first_contact_time", out.first_contact_time)?;
    d.set_item("dc_curve", serde_to_py(py, &out.dc_curve)?)?;
    Ok(d)
}

fn objective_of(s: &str) -> PyResult<Objective> {
    match s {
        "rise_time" => Ok(Objective::RiseTime),
        "settling_time" => Ok(Objective::SettlingTime),
        "iae" => Ok(Objective::Iae),
        _ => Err(bad(
            "objective",
            format!("{s:?}: expected \"rise_time\", \"settling_time\" or \"iae\""),
        )),
    }
}

fn model_arg(
    obj: Option<&Bound<'_, PyAny>>,
    name: &str,
    default: TransferFunction,
) -> PyResult<TransferFunction> {
    let t = match obj {
        None => default,
        Some(o) => as_tf(o, name)?,
    };
    t.ensure_proper()
        .map_err(|e| crate::args::lti_err(name, e))?;
    Ok(t)
}

#[allow(clippy::too_many_arguments)]
fn problem(
    plant: Option<&Bound<'_, PyAny>>,
    rate_sensor: Option<&Bound<'_, PyAny>>,
    r#loop: &str,
    objective: &str,
    constraints: Vec<Constraint>,
    bounds: GainBox,
    rise_limits: (f64, f64),
    settling_band: f64,
) -> PyResult<Problem> {
    let p = Problem {
        plant: model_arg(plant, "plant", piezogrip_thesis::plant())?,
        rate_sensor: model_arg(rate_sensor, "rate_sensor", piezogrip_thesis::rate_sensor())?,
        kind: loop_kind(r#loop, "loop")?,
        objective: objective_of(objective)?,
        constraints,
        bounds,
        step_info: StepInfoOptions {
            rise_limits: pair(rise_limits, "RiseTimeLimits")?,
            settling_band: finite(settling_band, "SettlingTimeThreshold")?,
            ..StepInfoOptions::default()
        },
    };
    p.validate_linear().map_err(|e| err("tune", e))?;
    Ok(p)
}

fn metrics_dict<'py>(py: Python<'py>, m: &Metrics) -> PyResult<Bound<'py, PyAny>> {
    serde_to_py(py, m)
}

/// The fastest step under constraints on the linear model (`piezogrip_tune::search`: a scan of
/// constant-K lines, bisection to the edge of the feasible set, golden-section search along it).
///
/// Constraints compose: `max_overshoot` (%, default 0, `None` for none), `monotonic`,
/// `max_effort` (V, for a reference step of `effort_step` V at the adder), `min_gain_margin`
/// (dB), `min_phase_margin` (degrees). `gain` and `rate_gain` are the (min, max) box; `objective`
/// is `"rise_time"`, `"settling_time"` or `"iae"`. Returns a dict: `gain`, `rate_gain`, the
/// metrics at the optimum (`rise_time` s, `settling_time` s, `overshoot` %, `iae` s, …), the
/// `constraints` with their values and whether each is active, and `evaluations`. An empty
/// feasible set raises `ValueError` naming the closest point. The GIL is released.
#[pyfunction]
#[pyo3(signature = (plant = None, rate_sensor = None, *, r#loop = "fig1", objective = "rise_time", max_overshoot = Some(0.0), monotonic = false, gain = (50.0, 1200.0), rate_gain = (0.0, 80.0), max_effort = None, effort_step = 0.0495, min_gain_margin = None, min_phase_margin = None, RiseTimeLimits = (0.1, 0.9), SettlingTimeThreshold = 0.02))]
#[allow(clippy::too_many_arguments, non_snake_case)]
fn tune<'py>(
    py: Python<'py>,
    plant: Option<&Bound<'py, PyAny>>,
    rate_sensor: Option<&Bound<'py, PyAny>>,
    r#loop: &str,
    objective: &str,
    max_overshoot: Option<f64>,
    monotonic: bool,
    gain: (f64, f64),
    rate_gain: (f64, f64),
    max_effort: Option<f64>,
    effort_step: f64,
    min_gain_margin: Option<f64>,
    min_phase_margin: Option<f64>,
    RiseTimeLimits: (f64, f64),
    SettlingTimeThreshold: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let mut cs = Vec::new();
    if let Some(v) = finite_opt(max_overshoot, "max_overshoot")? {
        cs.push(Constraint::MaxOvershoot(v));
    }
    if monotonic {
        cs.push(Constraint::Monotonic);
    }
    if let Some(v) = finite_opt(max_effort, "max_effort")? {
        cs.push(Constraint::MaxEffort {
            volts: v,
            step: finite(effort_step, "effort_step")?,
        });
    }
    if let Some(v) = finite_opt(min_gain_margin, "min_gain_margin")? {
        cs.push(Constraint::MinGainMargin(v));
    }
    if let Some(v) = finite_opt(min_phase_margin, "min_phase_margin")? {
        cs.push(Constraint::MinPhaseMargin(v));
    }
    let bounds = GainBox {
        gain: pair(gain, "gain")?,
        rate_gain: pair(rate_gain, "rate_gain")?,
    };
    let p = problem(
        plant,
        rate_sensor,
        r#loop,
        objective,
        cs,
        bounds,
        RiseTimeLimits,
        SettlingTimeThreshold,
    )?;
    let out = interruptible(py, "tune", move || piezogrip_tune::tune_linear(&p))?
        .map_err(|e| err("tune", e))?;
    let d = PyDict::new(py);
    d.set_item("gain", out.best.gain)?;
    d.set_item("rate_gain", out.best.rate_gain)?;
    d.set_item("metrics", metrics_dict(py, &out.best)?)?;
    d.set_item("constraints", serde_to_py(py, &out.constraints)?)?;
    d.set_item("evaluations", out.evaluations)?;
    Ok(d)
}

/// Step metrics of the closed loop at every (K, ℓ) of a grid, evaluated in parallel on the linear
/// model. Returns a dict of 2-D arrays of shape `(len(gains), len(rate_gains))`: `gain`,
/// `rate_gain`, `rise_time` (s), `settling_time` (s), `overshoot` (%), `iae` (s) — NaN where the
/// loop has no step metrics —, `stable` (bool), and `failure` (a list of lists: the reason, or
/// `None`). With `as_frame=True`, a long-format pandas DataFrame instead (polars when pandas is
/// missing). The GIL is released and Ctrl-C is checked between chunks of rows.
#[pyfunction]
#[pyo3(signature = (gains, rate_gains, plant = None, rate_sensor = None, *, r#loop = "fig1", as_frame = false, RiseTimeLimits = (0.1, 0.9), SettlingTimeThreshold = 0.02))]
#[allow(clippy::too_many_arguments, non_snake_case)]
fn sweep<'py>(
    py: Python<'py>,
    gains: &Bound<'py, PyAny>,
    rate_gains: &Bound<'py, PyAny>,
    plant: Option<&Bound<'py, PyAny>>,
    rate_sensor: Option<&Bound<'py, PyAny>>,
    r#loop: &str,
    as_frame: bool,
    RiseTimeLimits: (f64, f64),
    SettlingTimeThreshold: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let ks = floats(gains, "gains", true)?.as_slice().to_vec();
    let ls = floats(rate_gains, "rate_gains", true)?.as_slice().to_vec();
    if ks.is_empty() || ls.is_empty() {
        return Err(bad(
            if ks.is_empty() { "gains" } else { "rate_gains" },
            "expected at least one value",
        ));
    }
    if ks.len().saturating_mul(ls.len()) > MAX_SWEEP {
        return Err(bad(
            "gains",
            format!("{}×{} points: at most {MAX_SWEEP}", ks.len(), ls.len()),
        ));
    }
    if let Some(k) = ks.iter().find(|&&k| k <= 0.0) {
        return Err(bad("gains", format!("{k}: expected K > 0")));
    }
    let bounds = GainBox {
        gain: (
            ks.iter().copied().fold(f64::INFINITY, f64::min),
            ks.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ),
        rate_gain: (
            ls.iter().copied().fold(f64::INFINITY, f64::min),
            ls.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ),
    };
    let p = problem(
        plant,
        rate_sensor,
        r#loop,
        "rise_time",
        Vec::new(),
        bounds,
        RiseTimeLimits,
        SettlingTimeThreshold,
    )?;
    // Rows of K in chunks of ~2000 points: the GIL is released for each, and Ctrl-C is checked
    // between them (a 100 × 100 sweep is a few chunks of a few milliseconds).
    let rows_per_chunk = (2000 / ls.len()).max(1);
    let mut all: Vec<Metrics> = Vec::with_capacity(ks.len() * ls.len());
    for chunk in ks.chunks(rows_per_chunk) {
        let (p, ls) = (&p, &ls);
        let part = py.detach(move || piezogrip_tune::sweep_linear(p, chunk, ls, None));
        all.extend(part);
        py.check_signals()?;
    }
    let shape = (ks.len(), ls.len());
    let grid = |f: &dyn Fn(&Metrics) -> f64| {
        Array2::from_shape_vec(shape, all.iter().map(f).collect()).map_err(|e| err("sweep", e))
    };
    let ok = |m: &Metrics, v: f64| if m.failure.is_none() { v } else { f64::NAN };
    let k2 = grid(&|m| m.gain)?;
    let l2 = grid(&|m| m.rate_gain)?;
    let rise = grid(&|m| ok(m, m.rise_time))?;
    let settle = grid(&|m| ok(m, m.settling_time))?;
    let over = grid(&|m| ok(m, m.overshoot))?;
    let iae = grid(&|m| ok(m, m.iae))?;
    let stable = Array2::from_shape_vec(shape, all.iter().map(|m| m.stable).collect())
        .map_err(|e| err("sweep", e))?;
    if as_frame {
        let cols = PyDict::new(py);
        cols.set_item("gain", k2.into_raw_vec_and_offset().0.into_pyarray(py))?;
        cols.set_item("rate_gain", l2.into_raw_vec_and_offset().0.into_pyarray(py))?;
        cols.set_item(
            "rise_time",
            rise.into_raw_vec_and_offset().0.into_pyarray(py),
        )?;
        cols.set_item(
            "settling_time",
            settle.into_raw_vec_and_offset().0.into_pyarray(py),
        )?;
        cols.set_item(
            "overshoot",
            over.into_raw_vec_and_offset().0.into_pyarray(py),
        )?;
        cols.set_item("iae", iae.into_raw_vec_and_offset().0.into_pyarray(py))?;
        cols.set_item(
            "stable",
            stable.into_raw_vec_and_offset().0.into_pyarray(py),
        )?;
        let failure: Vec<Option<String>> = all.iter().map(|m| m.failure.clone()).collect();
        cols.set_item("failure", failure)?;
        return match py.import("pandas") {
            Ok(pd) => pd.call_method1("DataFrame", (cols,)),
            Err(_) => match py.import("polars") {
                Ok(pl) => pl.call_method1("DataFrame", (cols,)),
                Err(_) => Err(pyo3::exceptions::PyImportError::new_err(
                    "sweep(as_frame=True) needs pandas or polars: pip install pandas",
                )),
            },
        };
    }
    let d = PyDict::new(py);
    d.set_item("gain", k2.into_pyarray(py))?;
    d.set_item("rate_gain", l2.into_pyarray(py))?;
    d.set_item("rise_time", rise.into_pyarray(py))?;
    d.set_item("settling_time", settle.into_pyarray(py))?;
    d.set_item("overshoot", over.into_pyarray(py))?;
    d.set_item("iae", iae.into_pyarray(py))?;
    d.set_item("stable", stable.into_pyarray(py))?;
    let failure = PyList::empty(py);
    for row in all.chunks(ls.len()) {
        let r: Vec<Option<String>> = row.iter().map(|m| m.failure.clone()).collect();
        failure.append(r)?;
    }
    d.set_item("failure", failure)?;
    Ok(d.into_any())
}

/// Fits eq. (1), `k Π(s + aᵢ) / (s Π(s + bⱼ))`, to a measured step response: times `t` (s,
/// strictly increasing), drive input `u` (V; the step's instant and amplitude are detected from
/// it — or pass `u=None` with `amplitude` and `trigger_time`) and output `y` (V).
///
/// `method` is `"lsq"` (Levenberg–Marquardt with exact sensitivity functions, started from the
/// thesis's procedure) or `"thesis"` (§3.1, needs `critical_gain`). Returns a dict: `tf` (a
/// `TransferFunction`), `num`/`den` (descending), `zeros`/`poles` (rad/s), `gain`,
/// `critical_gain`, `fit` (NRMSE, RMSE, R², …), `std_errors` (standard errors of the gain, zeros
/// and poles from the Cramér–Rao bound at the optimum; `None` where not identifiable),
/// `warnings`, `solver`, `records`. The GIL is released while fitting.
#[pyfunction]
#[pyo3(signature = (t, u, y, *, zeros = 1, poles = 4, method = "lsq", critical_gain = None, until_saturation = false, amplitude = None, trigger_time = None, remove_offset = true))]
#[allow(clippy::too_many_arguments)]
fn identify_plant<'py>(
    py: Python<'py>,
    t: &Bound<'py, PyAny>,
    u: Option<&Bound<'py, PyAny>>,
    y: &Bound<'py, PyAny>,
    zeros: usize,
    poles: usize,
    method: &str,
    critical_gain: Option<f64>,
    until_saturation: bool,
    amplitude: Option<f64>,
    trigger_time: Option<f64>,
    remove_offset: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let tv = floats(t, "t", false)?.as_slice().to_vec();
    let yv = floats(y, "y", false)?.as_slice().to_vec();
    if yv.len() != tv.len() {
        return Err(bad(
            "y",
            format!(
                "{} samples for {} times: expected equal lengths",
                yv.len(),
                tv.len()
            ),
        ));
    }
    let uv = match u {
        None => None,
        Some(u) if u.is_none() => None,
        Some(u) => {
            let v = floats(u, "u", false)?.as_slice().to_vec();
            if v.len() != tv.len() {
                return Err(bad(
                    "u",
                    format!(
                        "{} samples for {} times: expected equal lengths",
                        v.len(),
                        tv.len()
                    ),
                ));
            }
            Some(v)
        }
    };
    if let Some(i) = (1..tv.len()).find(|&i| tv[i] <= tv[i - 1]) {
        return Err(bad(
            "t",
            format!(
                "not strictly increasing: element {i} is {} after {}",
                tv[i],
                tv[i - 1]
            ),
        ));
    }
    if zeros > 8 || poles > 12 {
        return Err(bad(
            if zeros > 8 { "zeros" } else { "poles" },
            "at most 8 zeros and 12 poles",
        ));
    }
    let method = method.parse().map_err(|e| bad("method", e))?;
    let opts = PlantFitOptions {
        zeros,
        poles,
        method,
        critical_gain: finite_opt(critical_gain, "critical_gain")?,
        until_saturation,
        ..PlantFitOptions::default()
    };
    let step_opts = StepOptions {
        amplitude: finite_opt(amplitude, "amplitude")?,
        trigger_time: finite_opt(trigger_time, "trigger_time")?,
        remove_offset,
        ..StepOptions::default()
    };
    let report = interruptible(py, "identify_plant", move || {
        let rec = Record::from_samples(tv, uv, yv)?;
        let step = StepRecord::from_record(&rec, &step_opts)?;
        piezogrip_ident::fit_plant(&[step], &opts)
    })?
    .map_err(|e| err("identify_plant", e))?;
    let s = report.summary();
    let d = serde_to_py(py, s)?.cast_into::<PyDict>()?;
    let g = s
        .transfer_function()
        .map_err(|e| err("identify_plant", e))?;
    d.set_item("tf", Bound::new(py, PyTf { inner: g })?)?;
    d.set_item("num", s.num.clone().into_pyarray(py))?;
    d.set_item("den", s.den.clone().into_pyarray(py))?;
    Ok(d)
}

/// The thesis's plant G(s), eq. (3): drive voltage (V) to force signal (V at 22 mV/N),
/// `830 (s + 5.2) / (s (s + 100)(s + 50)(s + 15))`.
#[pyfunction]
fn thesis_plant() -> PyTf {
    PyTf {
        inner: piezogrip_thesis::plant(),
    }
}

/// The thesis's PVDF rate sensor R(s), eq. (4): force signal (V) to rate signal (V),
/// `10⁶ s / (s² + 1.4·10⁴ s + 1.8·10⁹)`.
#[pyfunction]
fn thesis_rate_sensor() -> PyTf {
    PyTf {
        inner: piezogrip_thesis::rate_sensor(),
    }
}

fn force_loop(
    gain: f64,
    rate_gain: f64,
    plant: Option<&Bound<'_, PyAny>>,
    rate_sensor: Option<&Bound<'_, PyAny>>,
    r#loop: &str,
) -> PyResult<piezogrip_thesis::ForceLoop> {
    Ok(piezogrip_thesis::ForceLoop {
        plant: model_arg(plant, "plant", piezogrip_thesis::plant())?,
        rate_sensor: model_arg(rate_sensor, "rate_sensor", piezogrip_thesis::rate_sensor())?,
        kind: loop_kind(r#loop, "loop")?,
        gain: finite(gain, "gain")?,
        rate_gain: finite(rate_gain, "rate_gain")?,
    })
}

/// The closed loop F/r of Figure 1 (`loop="fig1"`: u = K(r − F − ℓḞ)) or Figure 23
/// (`"fig23"`: u = K(r − F) − ℓḞ) at gains K = `gain`, ℓ = `rate_gain` (V/V), with the thesis's
/// G and R unless given; formed from the polynomials without cancellation.
#[pyfunction]
#[pyo3(signature = (gain, rate_gain = 0.0, plant = None, rate_sensor = None, *, r#loop = "fig1"))]
fn closed_loop(
    gain: f64,
    rate_gain: f64,
    plant: Option<&Bound<'_, PyAny>>,
    rate_sensor: Option<&Bound<'_, PyAny>>,
    r#loop: &str,
) -> PyResult<PyTf> {
    let fl = force_loop(gain, rate_gain, plant, rate_sensor, r#loop)?;
    Ok(PyTf {
        inner: fl
            .closed_loop()
            .map_err(|e| crate::args::lti_err("closed_loop", e))?,
    })
}

/// The loop transfer function broken at the plant input (for margins): Figure 1
/// `K G (1 + ℓ R)`, Figure 23 `(K + ℓ R) G`.
#[pyfunction]
#[pyo3(signature = (gain, rate_gain = 0.0, plant = None, rate_sensor = None, *, r#loop = "fig1"))]
fn loop_transfer(
    gain: f64,
    rate_gain: f64,
    plant: Option<&Bound<'_, PyAny>>,
    rate_sensor: Option<&Bound<'_, PyAny>>,
    r#loop: &str,
) -> PyResult<PyTf> {
    let fl = force_loop(gain, rate_gain, plant, rate_sensor, r#loop)?;
    Ok(PyTf {
        inner: fl
            .loop_transfer()
            .map_err(|e| crate::args::lti_err("loop_transfer", e))?,
    })
}

/// Registers this module's classes and functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(thesis_plant, m)?)?;
    m.add_function(wrap_pyfunction!(thesis_rate_sensor, m)?)?;
    m.add_function(wrap_pyfunction!(closed_loop, m)?)?;
    m.add_function(wrap_pyfunction!(loop_transfer, m)?)?;
    m.add_class::<PyApparatus>()?;
    m.add_function(wrap_pyfunction!(load_apparatus, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(tune, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(identify_plant, m)?)?;
    Ok(())
}
