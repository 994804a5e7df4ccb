//! Transfer functions and the classical analysis tools, with python-control's names.

use crate::args::{bad, finite, floats, lti_err, pair, serde_to_py};
use numpy::ndarray::Array2;
use numpy::{Complex64, IntoPyArray, PyArray1, PyArray2};
use piezogrip_lti::{
    Poly, Sign, StepInfo, StepInfoOptions, StepModel, TimeGrid, TransferFunction, default_grid,
};
use pyo3::exceptions::{PyImportError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};

/// Longest expression `tf("...")` accepts (characters): the parser is linear, but a bound keeps
/// a pasted file from becoming a polynomial of degree 10⁶.
const MAX_EXPRESSION: usize = 10_000;
/// Highest polynomial degree accepted from Python (roots of larger ones are meaningless in f64).
const MAX_DEGREE: usize = 200;

/// A continuous-time SISO transfer function `num(s)/den(s)`, coefficients in descending powers
/// of `s` (python-control's and MATLAB's order).
///
/// Build one with `tf(num, den)` or `tf("830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))")`. It supports
/// `+ - * /` with other transfer functions and numbers, `sys(s)` evaluation at a complex `s`,
/// and `poles()`, `zeros()`, `dc_gain()`, `feedback()`, `to_control()`.
#[pyclass(module = "piezogrip", name = "TransferFunction", frozen)]
#[derive(Clone)]
pub struct PyTf {
    /// The Rust transfer function.
    pub inner: TransferFunction,
}

fn check_degree(tf: TransferFunction, name: &str) -> PyResult<TransferFunction> {
    let d = tf.num().degree().max(tf.den().degree());
    if d > MAX_DEGREE {
        return Err(bad(
            name,
            format!("degree {d} is above the supported {MAX_DEGREE}"),
        ));
    }
    Ok(tf)
}

fn from_coeffs(num: &Bound<'_, PyAny>, den: &Bound<'_, PyAny>) -> PyResult<TransferFunction> {
    let n = floats(num, "num", true)?;
    let d = floats(den, "den", true)?;
    if n.is_empty() {
        return Err(bad("num", "expected at least one coefficient"));
    }
    if d.is_empty() {
        return Err(bad("den", "expected at least one coefficient"));
    }
    if n.len() > MAX_DEGREE + 1 || d.len() > MAX_DEGREE + 1 {
        return Err(bad(
            if n.len() > d.len() { "num" } else { "den" },
            format!("more than {} coefficients", MAX_DEGREE + 1),
        ));
    }
    TransferFunction::from_descending(n.as_slice(), d.as_slice()).map_err(|e| lti_err("tf", e))
}

fn parse_expr(expr: &str, name: &str) -> PyResult<TransferFunction> {
    if expr.chars().count() > MAX_EXPRESSION {
        return Err(bad(
            name,
            format!("the expression is longer than {MAX_EXPRESSION} characters"),
        ));
    }
    let tf = piezogrip_lti::parse(expr).map_err(|e| bad(name, format!("{expr:?}: {e}")))?;
    check_degree(tf, name)
}

/// Reads a python-control system (TransferFunction or StateSpace, SISO, continuous time).
fn from_control_obj(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<TransferFunction> {
    let py = obj.py();
    let control = py.import("control").map_err(|_| {
        bad(
            name,
            "expected a piezogrip TransferFunction, a number or an expression",
        )
    })?;
    let lti_type = control.getattr("LTI")?;
    if !obj.is_instance(&lti_type)? {
        return Err(PyTypeError::new_err(format!(
            "{name}: expected a piezogrip TransferFunction, a python-control system, a number or \
             an expression string, got {}",
            obj.get_type().name()?
        )));
    }
    let dt = obj.getattr("dt")?;
    let continuous = dt.is_none() || dt.extract::<f64>().map(|v| v == 0.0).unwrap_or(false);
    if !continuous {
        return Err(bad(
            name,
            format!(
                "dt = {}: only continuous-time systems are supported",
                dt.str()?
            ),
        ));
    }
    let (ni, no): (usize, usize) = (
        obj.getattr("ninputs")?.extract()?,
        obj.getattr("noutputs")?.extract()?,
    );
    if (ni, no) != (1, 1) {
        return Err(bad(
            name,
            format!("{no}×{ni} system: only SISO systems are supported"),
        ));
    }
    let data = control.call_method1("tfdata", (obj,))?;
    let num = data.get_item(0)?.get_item(0)?.get_item(0)?;
    let den = data.get_item(1)?.get_item(0)?.get_item(0)?;
    check_degree(from_coeffs(&num, &den)?, name)
}

/// Reads a system argument: a `TransferFunction`, a real number (a static gain), an expression
/// string, or a python-control system.
pub fn as_tf(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<TransferFunction> {
    if let Ok(t) = obj.cast::<PyTf>() {
        return Ok(t.get().inner.clone());
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return parse_expr(&s.to_cow()?, name);
    }
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "{name}: expected a system or a number, got a bool"
        )));
    }
    if let Ok(k) = obj.extract::<f64>() {
        finite(k, name)?;
        return TransferFunction::constant(k).map_err(|e| lti_err(name, e));
    }
    from_control_obj(obj, name)
}

fn tf_out(py: Python<'_>, inner: TransferFunction) -> PyResult<Bound<'_, PyTf>> {
    Bound::new(py, PyTf { inner })
}

fn complex_array(py: Python<'_>, v: Vec<piezogrip_lti::C64>) -> Bound<'_, PyArray1<Complex64>> {
    v.into_iter()
        .map(|z| Complex64::new(z.re, z.im))
        .collect::<Vec<_>>()
        .into_pyarray(py)
}

fn binary(
    a: &TransferFunction,
    other: &Bound<'_, PyAny>,
    op: fn(&TransferFunction, &TransferFunction) -> PyResult<TransferFunction>,
    reflected: bool,
) -> PyResult<Option<PyTf>> {
    let b = match as_tf(other, "other") {
        Ok(b) => b,
        Err(e) if e.is_instance_of::<PyTypeError>(other.py()) => return Ok(None),
        Err(e) => return Err(e),
    };
    let r = if reflected { op(&b, a) } else { op(a, &b) }?;
    Ok(Some(PyTf {
        inner: check_degree(r, "result")?,
    }))
}

#[pymethods]
impl PyTf {
    /// `TransferFunction(num, den)` from descending coefficients, or `TransferFunction("expr")`.
    #[new]
    #[pyo3(signature = (num, den = None))]
    fn py_new(num: &Bound<'_, PyAny>, den: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        Ok(Self {
            inner: build_tf(num, den)?,
        })
    }

    /// Numerator coefficients, descending powers of s.
    #[getter]
    fn num<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.num().descending().into_pyarray(py)
    }

    /// Denominator coefficients, descending powers of s.
    #[getter]
    fn den<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.den().descending().into_pyarray(py)
    }

    /// Order of the system (degree of the denominator).
    #[getter]
    fn order(&self) -> usize {
        self.inner.order()
    }

    /// Poles (complex array), roots of the denominator.
    fn poles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
        let p = self.inner.poles().map_err(|e| lti_err("poles", e))?;
        Ok(complex_array(py, p))
    }

    /// Zeros (complex array), roots of the numerator.
    fn zeros<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
        let z = self.inner.zeros().map_err(|e| lti_err("zeros", e))?;
        Ok(complex_array(py, z))
    }

    /// Steady-state gain `G(0)` (exact when a pole and a zero at the origin cancel; ±inf for an
    /// integrator).
    fn dc_gain(&self) -> f64 {
        self.inner.dc_gain()
    }

    /// Closed loop with `other` in the feedback path; `sign=-1` is negative feedback
    /// (python-control's convention).
    #[pyo3(signature = (other = None, sign = -1))]
    fn feedback(&self, other: Option<&Bound<'_, PyAny>>, sign: i32) -> PyResult<Self> {
        Ok(Self {
            inner: feedback_tf(&self.inner, other, sign)?,
        })
    }

    /// The same system as a `control.TransferFunction` (needs python-control installed).
    fn to_control<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_control_tf(py, &self.inner)
    }

    /// `G(s)` at a complex `s`.
    fn __call__(&self, s: Complex64) -> Complex64 {
        let v = self.inner.eval(piezogrip_lti::C64::new(s.re, s.im));
        Complex64::new(v.re, v.im)
    }

    fn __add__(&self, other: &Bound<'_, PyAny>) -> PyResult<Option<Self>> {
        binary(&self.inner, other, |a, b| Ok(a.parallel(b)), false)
    }
    fn __radd__(&self, other: &Bound<'_, PyAny>) -> PyResult<Option<Self>> {
        binary(&self.inner, other, |a, b| Ok(a.parallel(b)), true)
    }
    fn __sub__(&self, other: &Bound<'_, PyAny>) -> PyResult<Option<Self>> {
        binary(&self.inner, other, sub, false)
    }
    fn __rsub__(&self, other: &Bound<'_, PyAny>) -> PyResult<Option<Self>> {
        binary(&self.inner, other, sub, true)
    }
    fn __mul__(&self, other: &Bound<'_, PyAny>) -> PyResult<Option<Self>> {
        binary(&self.inner, other, |a, b| Ok(a.series(b)), false)
    }
    fn __rmul__(&self, other: &Bound<'_, PyAny>) -> PyResult<Option<Self>> {
        binary(&self.inner, other, |a, b| Ok(a.series(b)), true)
    }
    fn __truediv__(&self, other: &Bound<'_, PyAny>) -> PyResult<Option<Self>> {
        binary(&self.inner, other, div, false)
    }
    fn __rtruediv__(&self, other: &Bound<'_, PyAny>) -> PyResult<Option<Self>> {
        binary(&self.inner, other, div, true)
    }
    fn __neg__(&self) -> PyResult<Self> {
        Ok(Self {
            inner: self.inner.scale(-1.0).map_err(|e| lti_err("-sys", e))?,
        })
    }
    fn __pow__(&self, n: i32, modulo: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        if modulo.is_some() {
            return Err(PyTypeError::new_err("pow() with a modulus is not defined"));
        }
        if n.unsigned_abs() as usize * self.inner.order().max(1) > MAX_DEGREE {
            return Err(bad(
                "n",
                format!("{n}: the result would exceed degree {MAX_DEGREE}"),
            ));
        }
        Ok(Self {
            inner: self.inner.powi(n).map_err(|e| lti_err("sys**n", e))?,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "TransferFunction({:?}, {:?})",
            self.inner.num().descending(),
            self.inner.den().descending()
        )
    }

    fn __str__(&self) -> String {
        format!(
            "({}) / ({})",
            piezogrip_lti::tf::poly_expr(self.inner.num()),
            piezogrip_lti::tf::poly_expr(self.inner.den())
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let me = slf.get();
        let args = (me.num(py), me.den(py));
        PyTuple::new(
            py,
            [
                py.get_type::<PyTf>().into_any(),
                args.into_pyobject(py)?.into_any(),
            ],
        )
    }
}

fn sub(a: &TransferFunction, b: &TransferFunction) -> PyResult<TransferFunction> {
    let nb = b.scale(-1.0).map_err(|e| lti_err("a - b", e))?;
    Ok(a.parallel(&nb))
}

fn div(a: &TransferFunction, b: &TransferFunction) -> PyResult<TransferFunction> {
    let ib = b.inv().map_err(|e| lti_err("a / b", e))?;
    Ok(a.series(&ib))
}

fn build_tf(num: &Bound<'_, PyAny>, den: Option<&Bound<'_, PyAny>>) -> PyResult<TransferFunction> {
    match den {
        None => {
            if let Ok(s) = num.cast::<PyString>() {
                parse_expr(&s.to_cow()?, "expr")
            } else if num.cast::<PyTf>().is_ok() {
                as_tf(num, "num")
            } else {
                from_control_obj(num, "num").map_err(|_| {
                    PyTypeError::new_err(
                        "tf: expected tf(num, den), tf(\"expression in s\") or tf(control_sys)",
                    )
                })
            }
        }
        Some(den) => check_degree(from_coeffs(num, den)?, "tf"),
    }
}

fn feedback_tf(
    sys: &TransferFunction,
    other: Option<&Bound<'_, PyAny>>,
    sign: i32,
) -> PyResult<TransferFunction> {
    let h = match other {
        Some(o) => as_tf(o, "sys2")?,
        None => TransferFunction::constant(1.0).map_err(|e| lti_err("sys2", e))?,
    };
    let sign = match sign {
        -1 => Sign::Negative,
        1 => Sign::Positive,
        _ => {
            return Err(bad(
                "sign",
                format!("{sign}: expected -1 (negative feedback) or 1 (positive)"),
            ));
        }
    };
    let r = sys.feedback(&h, sign).map_err(|e| lti_err("feedback", e))?;
    check_degree(r, "feedback")
}

fn to_control_tf<'py>(py: Python<'py>, t: &TransferFunction) -> PyResult<Bound<'py, PyAny>> {
    let control = py.import("control").map_err(|_| {
        PyImportError::new_err("to_control needs python-control: pip install control")
    })?;
    control.call_method1(
        "tf",
        (
            t.num().descending().into_pyarray(py),
            t.den().descending().into_pyarray(py),
        ),
    )
}

/// Creates a transfer function: `tf(num, den)` from coefficient lists (descending powers of s),
/// `tf("830*(s+5.2)/(s*(s+100)*(s+50)*(s+15))")` from an expression in `s`, or `tf(sys)` from a
/// python-control system.
#[pyfunction]
#[pyo3(signature = (num, den = None))]
fn tf(num: &Bound<'_, PyAny>, den: Option<&Bound<'_, PyAny>>) -> PyResult<PyTf> {
    Ok(PyTf {
        inner: build_tf(num, den)?,
    })
}

/// Converts a python-control `TransferFunction` or `StateSpace` (SISO, continuous) to a piezogrip
/// `TransferFunction`.
#[pyfunction]
fn from_control(sys: &Bound<'_, PyAny>) -> PyResult<PyTf> {
    Ok(PyTf {
        inner: from_control_obj(sys, "sys")?,
    })
}

/// Converts a system to a python-control `TransferFunction` (needs python-control installed).
#[pyfunction]
fn to_control<'py>(sys: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    to_control_tf(sys.py(), &as_tf(sys, "sys")?)
}

/// Closed loop `sys1/(1 + sys1·sys2)` (`sign=-1`, negative feedback, python-control's default)
/// or `sys1/(1 − sys1·sys2)` (`sign=1`), formed without cancellation.
#[pyfunction]
#[pyo3(signature = (sys1, sys2 = None, sign = -1))]
fn feedback<'py>(
    sys1: &Bound<'py, PyAny>,
    sys2: Option<&Bound<'py, PyAny>>,
    sign: i32,
) -> PyResult<Bound<'py, PyTf>> {
    let g = as_tf(sys1, "sys1")?;
    tf_out(sys1.py(), feedback_tf(&g, sys2, sign)?)
}

/// Poles of a system (complex array).
#[pyfunction]
fn poles<'py>(sys: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
    let t = as_tf(sys, "sys")?;
    let p = t.poles().map_err(|e| lti_err("poles", e))?;
    Ok(complex_array(sys.py(), p))
}

/// Zeros of a system (complex array).
#[pyfunction]
fn zeros<'py>(sys: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
    let t = as_tf(sys, "sys")?;
    let z = t.zeros().map_err(|e| lti_err("zeros", e))?;
    Ok(complex_array(sys.py(), z))
}

/// Steady-state gain `G(0)`.
#[pyfunction]
fn dc_gain(sys: &Bound<'_, PyAny>) -> PyResult<f64> {
    Ok(as_tf(sys, "sys")?.dc_gain())
}

/// `(times, outputs)` as numpy arrays.
type Series<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);
/// `(roots, gains)` of a root locus as numpy arrays.
type Locus<'py> = (Bound<'py, PyArray2<Complex64>>, Bound<'py, PyArray1<f64>>);

/// Strictly increasing finite times, named `name`.
fn check_times(t: &[f64], name: &str) -> PyResult<()> {
    if let Some(i) = (1..t.len()).find(|&i| t[i] <= t[i - 1]) {
        return Err(bad(
            name,
            format!(
                "not strictly increasing: element {i} is {} after {}",
                t[i],
                t[i - 1]
            ),
        ));
    }
    Ok(())
}

fn model_of(t: &TransferFunction) -> PyResult<StepModel> {
    StepModel::new(t).map_err(|e| lti_err("sys", e))
}

fn default_times(model: &StepModel, t_num: Option<usize>) -> PyResult<TimeGrid> {
    let g = default_grid(model).map_err(|e| lti_err("the default time grid", e))?;
    match t_num {
        None => Ok(g),
        Some(n) if (2..=10_000_000).contains(&n) => {
            TimeGrid::with_points(g.t_end(), n).map_err(|e| lti_err("T_num", e))
        }
        Some(n) => Err(bad("T_num", format!("{n}: expected 2 ≤ T_num ≤ 10⁷"))),
    }
}

/// Unit-step response `(T, y)` of a system, exact at every instant (closed form, no
/// integration error). `T` (python-control's name; `t` is accepted too) is any strictly
/// increasing array of instants in seconds; by default a grid long enough for the response to
/// settle, with `T_num` points if given.
#[pyfunction]
#[pyo3(signature = (sys, T = None, *, t = None, T_num = None))]
#[allow(non_snake_case)]
fn step_response<'py>(
    sys: &Bound<'py, PyAny>,
    T: Option<&Bound<'py, PyAny>>,
    t: Option<&Bound<'py, PyAny>>,
    T_num: Option<usize>,
) -> PyResult<Series<'py>> {
    let py = sys.py();
    let g = as_tf(sys, "sys")?;
    let model = model_of(&g)?;
    let times = match (T, t) {
        (Some(_), Some(_)) => return Err(bad("t", "give T or t, not both")),
        (Some(x), None) | (None, Some(x)) => Some(x),
        (None, None) => None,
    };
    match times {
        None => {
            let grid = default_times(&model, T_num)?;
            let y = model.sample(grid.dt(), grid.len());
            Ok((grid.times().into_pyarray(py), y.into_pyarray(py)))
        }
        Some(x) => {
            let name = if T.is_some() { "T" } else { "t" };
            let ts = floats(x, name, false)?;
            check_times(ts.as_slice(), name)?;
            let y: Vec<f64> = ts.as_slice().iter().map(|&t| model.value(t)).collect();
            if y.iter().any(|v| !v.is_finite()) {
                return Err(bad(
                    "sys",
                    "the response overflows on the given times (unstable)",
                ));
            }
            Ok((ts.as_slice().to_vec().into_pyarray(py), y.into_pyarray(py)))
        }
    }
}

fn info_dict<'py>(py: Python<'py>, i: &StepInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("RiseTime", i.rise_time)?;
    d.set_item("SettlingTime", i.settling_time)?;
    d.set_item("SettlingMin", i.settling_min)?;
    d.set_item("SettlingMax", i.settling_max)?;
    d.set_item("Overshoot", i.overshoot)?;
    d.set_item("Undershoot", i.undershoot)?;
    d.set_item("Peak", i.peak)?;
    d.set_item("PeakTime", i.peak_time)?;
    d.set_item("SteadyStateValue", i.steady_state_value)?;
    Ok(d)
}

fn is_system(obj: &Bound<'_, PyAny>) -> bool {
    obj.cast::<PyTf>().is_ok()
        || obj.cast::<PyString>().is_ok()
        || obj.hasattr("ninputs").unwrap_or(false)
}

/// Step-response characteristics, as python-control's `step_info`: a dict with `RiseTime`,
/// `SettlingTime`, `SettlingMin`, `SettlingMax`, `Overshoot`, `Undershoot`, `Peak`, `PeakTime`,
/// `SteadyStateValue`, and python-control's definitions.
///
/// `sysdata` is a system (then the metrics are exact: crossings and extrema are refined on the
/// closed-form response, whatever the grid; `T` only sets the record's end, for `PeakTime` of a
/// monotone response) or an array of samples with their times `T` (then crossings are
/// interpolated linearly and extrema parabolically). `yfinal` defaults to the DC gain for a
/// system and to the last sample for data. An unstable system raises `UnstableError`; a response
/// that has not settled, or never reaches the upper rise limit, raises `ValueError`.
#[pyfunction]
#[pyo3(signature = (sysdata, T = None, T_num = None, yfinal = None, SettlingTimeThreshold = 0.02, RiseTimeLimits = (0.1, 0.9)))]
#[allow(non_snake_case)]
fn step_info<'py>(
    sysdata: &Bound<'py, PyAny>,
    T: Option<&Bound<'py, PyAny>>,
    T_num: Option<usize>,
    yfinal: Option<f64>,
    SettlingTimeThreshold: f64,
    RiseTimeLimits: (f64, f64),
) -> PyResult<Bound<'py, PyDict>> {
    let py = sysdata.py();
    let opts = StepInfoOptions {
        rise_limits: pair(RiseTimeLimits, "RiseTimeLimits")?,
        settling_band: finite(SettlingTimeThreshold, "SettlingTimeThreshold")?,
        ..StepInfoOptions::default()
    };
    opts.validate().map_err(|e| lti_err("step_info", e))?;
    let yfinal = crate::args::finite_opt(yfinal, "yfinal")?;
    if is_system(sysdata) || sysdata.extract::<f64>().is_ok() && !sysdata.hasattr("__len__")? {
        let g = as_tf(sysdata, "sysdata")?;
        let model = model_of(&g)?;
        let dc = piezogrip_lti::check_settles(&model).map_err(|e| lti_err("step_info", e))?;
        let yf = yfinal.unwrap_or(dc);
        let info = match (T, T_num) {
            (None, None) if yfinal.is_none() => {
                piezogrip_lti::step_info(&g, &opts).map_err(|e| lti_err("step_info", e))?
            }
            (None, _) => {
                let grid = default_times(&model, T_num)?;
                let y = model.sample(grid.dt(), grid.len());
                piezogrip_lti::Sampled::on_grid(&grid, &y, &model)
                    .and_then(|tr| tr.step_info(yf, &opts))
                    .map_err(|e| lti_err("step_info", e))?
            }
            (Some(x), _) => {
                let ts = floats(x, "T", false)?;
                check_times(ts.as_slice(), "T")?;
                let y: Vec<f64> = ts.as_slice().iter().map(|&t| model.value(t)).collect();
                piezogrip_lti::Sampled::with_model(ts.as_slice(), &y, &model)
                    .and_then(|tr| tr.step_info(yf, &opts))
                    .map_err(|e| lti_err("step_info", e))?
            }
        };
        return info_dict(py, &info);
    }
    let y = floats(sysdata, "sysdata", false)?;
    let Some(tx) = T else {
        return Err(bad(
            "T",
            "the sample times are required when sysdata is an array of samples",
        ));
    };
    let ts = floats(tx, "T", false)?;
    if ts.len() != y.len() {
        return Err(bad(
            "T",
            format!(
                "{} times for {} samples: expected equal lengths",
                ts.len(),
                y.len()
            ),
        ));
    }
    check_times(ts.as_slice(), "T")?;
    if y.len() < 3 {
        return Err(bad(
            "sysdata",
            format!("{} samples: need at least 3", y.len()),
        ));
    }
    let yf = yfinal.unwrap_or(y.as_slice()[y.len() - 1]);
    let info = piezogrip_lti::step_info_from_samples(ts.as_slice(), y.as_slice(), yf, &opts)
        .map_err(|e| lti_err("step_info", e))?;
    info_dict(py, &info)
}

/// Gain and phase margins of a loop transfer function, as a dict: `gain_margin` (absolute),
/// `gain_margin_db`, `phase_margin` (degrees), `phase_crossover` and `gain_crossover` (rad/s,
/// `None` when there is none), and every crossover found.
#[pyfunction]
fn margins<'py>(sys: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let l = as_tf(sys, "sys")?;
    let m = piezogrip_lti::margins(&l).map_err(|e| lti_err("margins", e))?;
    serde_to_py(sys.py(), &MarginsOut::from(&m))
}

#[derive(serde::Serialize)]
struct MarginsOut {
    gain_margin: f64,
    gain_margin_db: f64,
    phase_margin: f64,
    phase_crossover: Option<f64>,
    gain_crossover: Option<f64>,
    phase_crossovers: Vec<(f64, f64)>,
    gain_crossovers: Vec<(f64, f64)>,
}

impl From<&piezogrip_lti::Margins> for MarginsOut {
    fn from(m: &piezogrip_lti::Margins) -> Self {
        Self {
            gain_margin: m.gain_margin,
            gain_margin_db: m.gain_margin_db,
            phase_margin: m.phase_margin,
            phase_crossover: m.phase_crossover,
            gain_crossover: m.gain_crossover,
            phase_crossovers: m.phase_crossovers.clone(),
            gain_crossovers: m.gain_crossovers.clone(),
        }
    }
}

/// python-control's `margin(sys)`: the tuple `(gm, pm, wcg, wcp)` — gain margin (absolute, inf
/// when the phase never crosses −180°), phase margin (degrees, inf when the gain never crosses
/// 1), and the phase- and gain-crossover frequencies (rad/s, nan when absent).
#[pyfunction]
fn margin(sys: &Bound<'_, PyAny>) -> PyResult<(f64, f64, f64, f64)> {
    let l = as_tf(sys, "sys")?;
    let m = piezogrip_lti::margins(&l).map_err(|e| lti_err("margin", e))?;
    Ok((
        m.gain_margin,
        m.phase_margin,
        m.phase_crossover.unwrap_or(f64::NAN),
        m.gain_crossover.unwrap_or(f64::NAN),
    ))
}

/// Root locus of the loop `k·L(s)`: `(roots, gains)` as python-control's `rlocus(plot=False)`,
/// `roots[i, j]` the j-th closed-loop pole at `gains[i]` (branches continuous in k). Default
/// gains: 0 and 200 log-spaced values over six decades around the loop's coefficient scale.
#[pyfunction]
#[pyo3(signature = (sys, gains = None))]
fn root_locus<'py>(
    sys: &Bound<'py, PyAny>,
    gains: Option<&Bound<'py, PyAny>>,
) -> PyResult<Locus<'py>> {
    let py = sys.py();
    let l = as_tf(sys, "sys")?;
    let ks: Vec<f64> = match gains {
        Some(g) => {
            let g = floats(g, "gains", false)?;
            if g.len() > 1_000_000 {
                return Err(bad("gains", format!("{} gains: at most 10⁶", g.len())));
            }
            g.as_slice().to_vec()
        }
        None => {
            let scale = (l.den().max_abs_coeff() / l.num().max_abs_coeff()).max(f64::MIN_POSITIVE);
            let mut v = vec![0.0];
            v.extend((0..200).map(|i| scale * 10f64.powf(-3.0 + 6.0 * i as f64 / 199.0)));
            v
        }
    };
    let ks_for_locus = ks.clone();
    let locus = py
        .detach(move || piezogrip_lti::root_locus_map(&l, &ks_for_locus))
        .map_err(|e| lti_err("root_locus", e))?;
    let nb = locus.branches.len();
    let mut a = Array2::<Complex64>::zeros((ks.len(), nb));
    for (j, br) in locus.branches.iter().enumerate() {
        for (i, z) in br.iter().enumerate() {
            a[(i, j)] = Complex64::new(z.re, z.im);
        }
    }
    Ok((a.into_pyarray(py), ks.into_pyarray(py)))
}

/// Routh–Hurwitz table of a polynomial (descending coefficients) or of a system's denominator,
/// as a dict: `rows` (row i is s^(n−i)), `first_column`, `sign_changes` (roots in the open right
/// half-plane), `stable`, and the special cases met (`events`).
#[pyfunction]
fn routh<'py>(p: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let py = p.py();
    let poly = if is_system(p) {
        as_tf(p, "p")?.den().clone()
    } else {
        let c = floats(p, "p", true)?;
        if c.len() > MAX_DEGREE + 1 {
            return Err(bad(
                "p",
                format!("more than {} coefficients", MAX_DEGREE + 1),
            ));
        }
        Poly::from_descending(c.as_slice())
    };
    let t = piezogrip_lti::routh(&poly).map_err(|e| lti_err("routh", e))?;
    let d = PyDict::new(py);
    let rows: Vec<Bound<'py, PyArray1<f64>>> =
        t.rows.iter().map(|r| r.clone().into_pyarray(py)).collect();
    d.set_item("rows", rows)?;
    d.set_item("first_column", t.first_column().into_pyarray(py))?;
    d.set_item("sign_changes", t.sign_changes)?;
    d.set_item("stable", t.is_stable())?;
    d.set_item("events", serde_to_py(py, &t.events)?)?;
    Ok(d)
}

/// Registers this module's classes and functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTf>()?;
    m.add_function(wrap_pyfunction!(tf, m)?)?;
    m.add_function(wrap_pyfunction!(from_control, m)?)?;
    m.add_function(wrap_pyfunction!(to_control, m)?)?;
    m.add_function(wrap_pyfunction!(feedback, m)?)?;
    m.add_function(wrap_pyfunction!(poles, m)?)?;
    m.add_function(wrap_pyfunction!(zeros, m)?)?;
    m.add_function(wrap_pyfunction!(dc_gain, m)?)?;
    m.add_function(wrap_pyfunction!(step_response, m)?)?;
    m.add_function(wrap_pyfunction!(step_info, m)?)?;
    m.add_function(wrap_pyfunction!(margins, m)?)?;
    m.add_function(wrap_pyfunction!(margin, m)?)?;
    m.add_function(wrap_pyfunction!(root_locus, m)?)?;
    m.add_function(wrap_pyfunction!(routh, m)?)?;
    Ok(())
}
