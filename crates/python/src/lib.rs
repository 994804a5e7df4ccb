//! piezogrip for Python: `import piezogrip`, numpy in and out, python-control's names.
//!
//! This crate is the native half of the `piezogrip` Python package (built by maturin from
//! `crates/python/pyproject.toml`; the pure-Python half is `python/piezogrip/`). It is glue only:
//! every number comes from the library crates —
//!
//! - [`lti`]: `tf`, `feedback`, `poles`, `zeros`, `dc_gain`, `step_response`, `step_info`,
//!   `margins`, `root_locus`, `routh` on `piezogrip_lti`;
//! - [`gripper`]: the apparatus (`piezogrip_plant`), `simulate` (`piezogrip_sim`), `tune` and
//!   `sweep` (`piezogrip_tune`), `identify_plant` (`piezogrip_ident`);
//! - [`firmware`]: `ForceController`, the `no_std` controller as a Python object.
//!
//! Conventions at the boundary ([`args`]): arrays come in as numpy arrays (read-only views, no
//! copy when already contiguous `float64`) or anything `numpy.asarray` turns into real numbers;
//! NaN, infinities, wrong dtypes and wrong shapes are a `ValueError` naming the parameter; results
//! go out as numpy arrays that own the Rust buffers (no copy). Long calls release the GIL, and
//! sweeps check for Ctrl-C between chunks. No input panics: a panic would be a `PanicException`,
//! and the pytest suite feeds random garbage through every entry point to keep it that way.
#![forbid(unsafe_code)]

pub mod args;
pub mod firmware;
pub mod gripper;
pub mod lti;

use pyo3::prelude::*;

pyo3::create_exception!(
    _piezogrip,
    UnstableError,
    pyo3::exceptions::PyValueError,
    "The system (or closed loop) is unstable, so the requested step metric does not exist."
);

/// The native module `piezogrip._piezogrip` (re-exported by `piezogrip`).
#[pymodule]
fn _piezogrip(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("UnstableError", m.py().get_type::<UnstableError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    lti::register(m)?;
    gripper::register(m)?;
    firmware::register(m)?;
    Ok(())
}
