//! Arguments in, errors out: the one place that turns Python values into checked Rust values.

use crate::UnstableError;
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A 1-D `float64` argument: a read-only view of the caller's array when it is already
/// contiguous `float64`, otherwise a converted copy.
pub enum Floats<'py> {
    /// Borrowed from a contiguous `float64` numpy array (no copy).
    View(PyReadonlyArray1<'py, f64>),
    /// Converted from a list, another dtype or a strided array.
    Owned(Vec<f64>),
}

impl Floats<'_> {
    /// The values.
    pub fn as_slice(&self) -> &[f64] {
        match self {
            // A `View` is only built after `as_slice` succeeded, so this cannot fail.
            Floats::View(a) => a.as_slice().unwrap_or(&[]),
            Floats::Owned(v) => v,
        }
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.as_slice().len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A `ValueError` naming `name`.
pub fn bad(name: &str, what: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{name}: {what}"))
}

/// Reads `obj` as a 1-D array of finite real numbers (a scalar too when `allow_scalar`).
pub fn floats<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    allow_scalar: bool,
) -> PyResult<Floats<'py>> {
    let out = if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        let r = a
            .try_readonly()
            .map_err(|e| bad(name, format!("the array is borrowed mutably ({e})")))?;
        if r.as_slice().is_ok() {
            Floats::View(r)
        } else {
            Floats::Owned(r.as_array().to_vec())
        }
    } else {
        let py = obj.py();
        let np = py.import("numpy")?;
        let arr = np
            .call_method1("asarray", (obj,))
            .map_err(|e| bad(name, format!("expected a 1-D array of real numbers ({e})")))?;
        let dtype = arr.getattr("dtype")?;
        let kind: String = dtype.getattr("kind")?.extract()?;
        if !matches!(kind.as_str(), "i" | "u" | "f") {
            return Err(bad(
                name,
                format!(
                    "expected real numbers (an integer or float dtype), got dtype {}",
                    dtype.str()?
                ),
            ));
        }
        let ndim: usize = arr.getattr("ndim")?.extract()?;
        let arr = match ndim {
            1 => arr,
            0 if allow_scalar => arr.call_method1("reshape", (1,))?,
            _ => {
                return Err(bad(
                    name,
                    format!("expected a 1-D array, got {ndim} dimensions"),
                ));
            }
        };
        let arr = arr.call_method1("astype", ("float64",))?;
        let arr = arr.cast::<PyArray1<f64>>()?;
        Floats::Owned(arr.readonly().as_array().to_vec())
    };
    if let Some((i, v)) = out
        .as_slice()
        .iter()
        .enumerate()
        .find(|(_, v)| !v.is_finite())
    {
        return Err(bad(
            name,
            format!("element {i} is {v}: expected finite numbers"),
        ));
    }
    Ok(out)
}

/// Reads a finite float.
pub fn finite(v: f64, name: &str) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(bad(name, format!("{v} is not a finite number")))
    }
}

/// Reads an optional finite float.
pub fn finite_opt(v: Option<f64>, name: &str) -> PyResult<Option<f64>> {
    v.map(|x| finite(x, name)).transpose()
}

/// Reads a pair of finite floats.
pub fn pair(v: (f64, f64), name: &str) -> PyResult<(f64, f64)> {
    Ok((
        finite(v.0, &format!("{name}[0]"))?,
        finite(v.1, &format!("{name}[1]"))?,
    ))
}

/// An lti error as a Python exception: `UnstableError` (a `ValueError`) for an unstable system,
/// `ValueError` otherwise, prefixed with what was being computed.
pub fn lti_err(context: &str, e: piezogrip_lti::Error) -> PyErr {
    match e {
        piezogrip_lti::Error::Unstable { .. } => UnstableError::new_err(format!("{context}: {e}")),
        _ => PyValueError::new_err(format!("{context}: {e}")),
    }
}

/// Any library error as a `ValueError` (or `UnstableError` when the message is about an
/// unstable loop), prefixed with the context.
pub fn err(context: &str, e: impl std::fmt::Display) -> PyErr {
    let msg = e.to_string();
    if msg.contains("unstable") {
        UnstableError::new_err(format!("{context}: {msg}"))
    } else {
        PyValueError::new_err(format!("{context}: {msg}"))
    }
}

/// A serde value (a library's report) as Python objects: maps become dicts, sequences lists.
pub fn to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use pyo3::IntoPyObjectExt;
    use pyo3::types::{PyDict, PyList};
    Ok(match v {
        serde_json::Value::Null => py.None().into_bound(py),
        serde_json::Value::Bool(b) => b.into_bound_py_any(py)?,
        serde_json::Value::Number(n) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) if !n.is_f64() => i.into_bound_py_any(py)?,
            (_, Some(f)) => f.into_bound_py_any(py)?,
            _ => py.None().into_bound(py),
        },
        serde_json::Value::String(s) => s.into_bound_py_any(py)?,
        serde_json::Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(to_py(py, x)?)?;
            }
            l.into_any()
        }
        serde_json::Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A serializable report as Python objects.
pub fn serde_to_py<'py, T: serde::Serialize>(
    py: Python<'py>,
    v: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let value = serde_json::to_value(v).map_err(|e| err("report", e))?;
    to_py(py, &value)
}

/// Runs `f` on a worker thread with the GIL released and answers Ctrl-C: every 50 ms the
/// interpreter's thread takes the GIL back just long enough to run pending signal handlers, and
/// an exception from one (`KeyboardInterrupt`) is returned at once. The abandoned computation
/// cannot be stopped from outside (the library crates have no cancel hook on these paths): it
/// runs to its end on its thread — every one is bounded by the caller's cost checks — and its
/// result is dropped. A panic on the worker becomes a `RuntimeError`.
pub fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    what: &str,
    f: impl FnOnce() -> T + Send + 'static,
) -> PyResult<T> {
    use std::sync::mpsc::{RecvTimeoutError, sync_channel};
    use std::time::Duration;
    let (tx, mut rx) = sync_channel(1);
    std::thread::Builder::new()
        .name(format!("piezogrip-{what}"))
        .spawn(move || {
            let _ = tx.send(f());
        })
        .map_err(|e| {
            pyo3::exceptions::PyRuntimeError::new_err(format!("{what}: no worker thread: {e}"))
        })?;
    loop {
        let (back, got) = py.detach(move || {
            let got = rx.recv_timeout(Duration::from_millis(50));
            (rx, got)
        });
        rx = back;
        match got {
            Ok(v) => return Ok(v),
            Err(RecvTimeoutError::Timeout) => py.check_signals()?,
            Err(RecvTimeoutError::Disconnected) => {
                return Err(pyo3::exceptions::PyRuntimeError::new_err(format!(
                    "{what}: the computation panicked (a bug: please report it)"
                )));
            }
        }
    }
}
