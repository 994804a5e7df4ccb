//! The firmware's force controller as a Python object, for co-simulation with a user's plant.

use crate::args::{bad, finite};
use piezogrip_firmware::units::{Hertz, Newtons, Seconds, Volts};
use piezogrip_firmware::{
    ControllerConfig, Direction, Fault, ForceController, Output, RateSource, SensorReadings,
};
use pyo3::prelude::*;

/// What one controller update commands.
#[pyclass(module = "piezogrip", name = "ControllerOutput", frozen, get_all)]
#[derive(Clone)]
pub struct PyOutput {
    /// PWM duty in [0, 1].
    duty: f32,
    /// +1 close (force rises), −1 open.
    direction: i8,
    /// Law output u, V (before the dispatcher).
    control: f32,
    /// Conditioned force, N.
    force: f32,
    /// Force signal at the adder, V (22 mV/N).
    force_signal: f32,
    /// Rate signal used, V.
    rate: f32,
    /// Active setpoint at the adder, V.
    setpoint: f32,
    /// The latched fault's description, or None.
    fault: Option<String>,
    /// The latched fault's code, or None.
    fault_code: Option<u8>,
}

#[pymethods]
impl PyOutput {
    fn __repr__(&self) -> String {
        format!(
            "ControllerOutput(duty={}, direction={}, control={}, force={}, fault={:?})",
            self.duty, self.direction, self.control, self.force, self.fault
        )
    }
}

fn fault_text(f: Option<Fault>) -> (Option<String>, Option<u8>) {
    match f {
        None => (None, None),
        Some(f) => (Some(f.to_string()), Some(f.code())),
    }
}

impl From<Output> for PyOutput {
    fn from(o: Output) -> Self {
        let (fault, fault_code) = fault_text(o.fault);
        Self {
            duty: o.duty.get(),
            direction: match o.direction {
                Direction::Close => 1,
                Direction::Open => -1,
            },
            control: o.control,
            force: o.force,
            force_signal: o.force_signal,
            rate: o.rate,
            setpoint: o.setpoint,
            fault,
            fault_code,
        }
    }
}

/// The firmware's digital PD force controller (`piezogrip_firmware::ForceController`): sensor
/// conditioning, the Fig. 1 or Fig. 23 law, the PWM dispatcher and the safety supervisor with
/// latched faults — the code that would run on the microcontroller, sample by sample.
///
/// Call `update(strain_gauge, pvdf, now_us)` once per `sample_period` with the raw gauge voltage
/// at the ADC (V, 2.5 V bias, 44 mV/N), the raw PVDF buffer voltage (V) and a monotonic timestamp
/// (µs); it returns a `ControllerOutput` (duty, direction, u, …). Bad readings (NaN, rails, time
/// going backwards) latch a fault and stop the motor; `reset()` clears it. Units: `gain` and
/// `rate_gain` are V/V (K and ℓ of the thesis), `sample_period` s, setpoints N.
#[pyclass(module = "piezogrip", name = "ForceController")]
pub struct PyForceController {
    inner: ForceController,
}

#[pymethods]
impl PyForceController {
    /// A controller; defaults are the thesis's Test 1 at 1 kHz (Fig. 1, K = 300, ℓ = 25, film
    /// rate). `rate_source` is `"pvdf"` or `"derivative"`; `derivative_lowpass` (Hz) keeps the
    /// firmware's default (100 Hz) when None, 0 disables it; `force_limit` (N) keeps the default
    /// when None; `setpoint` (N) is the initial setpoint.
    #[new]
    #[pyo3(signature = (*, sample_period = 1e-3, law = "fig1", gain = 300.0, rate_gain = 25.0, rate_source = "pvdf", derivative_lowpass = None, setpoint_ramp = None, force_limit = None, allow_negative_rate_gain = false, setpoint = None))]
    #[allow(clippy::too_many_arguments)]
    fn py_new(
        sample_period: f64,
        law: &str,
        gain: f64,
        rate_gain: f64,
        rate_source: &str,
        derivative_lowpass: Option<f64>,
        setpoint_ramp: Option<f64>,
        force_limit: Option<f64>,
        allow_negative_rate_gain: bool,
        setpoint: Option<f64>,
    ) -> PyResult<Self> {
        let mut cfg = ControllerConfig {
            sample_period: Seconds(finite(sample_period, "sample_period")? as f32),
            law: crate::gripper::loop_kind(law, "law")?,
            gain: finite(gain, "gain")? as f32,
            rate_gain: finite(rate_gain, "rate_gain")? as f32,
            allow_negative_rate_gain,
            rate_source: match rate_source {
                "pvdf" => RateSource::Pvdf,
                "derivative" => RateSource::NumericDerivative,
                _ => {
                    return Err(bad(
                        "rate_source",
                        format!("{rate_source:?}: expected \"pvdf\" or \"derivative\""),
                    ));
                }
            },
            ..ControllerConfig::thesis_test1()
        };
        if let Some(hz) = derivative_lowpass {
            let hz = finite(hz, "derivative_lowpass")?;
            cfg.derivative_lowpass = if hz == 0.0 {
                None
            } else {
                Some(Hertz(hz as f32))
            };
        }
        if let Some(r) = setpoint_ramp {
            cfg.setpoint_ramp = Some(finite(r, "setpoint_ramp")? as f32);
        }
        if let Some(f) = force_limit {
            cfg.supervisor.force_limit = Newtons(finite(f, "force_limit")? as f32);
        }
        let mut inner = ForceController::try_new(cfg).map_err(|e| bad("ForceController", e))?;
        if let Some(sp) = setpoint {
            inner.set_setpoint(Newtons(finite(sp, "setpoint")? as f32));
        }
        Ok(Self { inner })
    }

    /// One sample: raw gauge volts, raw PVDF volts (None when the film is not read), timestamp
    /// in µs (monotonic).
    #[pyo3(signature = (strain_gauge, pvdf = None, now_us = 0))]
    fn update(&mut self, strain_gauge: f64, pvdf: Option<f64>, now_us: i64) -> PyResult<PyOutput> {
        let now_us = u64::try_from(now_us)
            .map_err(|_| bad("now_us", format!("{now_us}: expected a timestamp ≥ 0 µs")))?;
        // Non-finite readings are the supervisor's to judge (it latches a fault), not an error.
        Ok(self
            .inner
            .update(SensorReadings {
                strain_gauge: Volts(strain_gauge as f32),
                pvdf: pvdf.map(|v| Volts(v as f32)),
                now_us,
            })
            .into())
    }

    /// Sets the force setpoint, N (a step unless `setpoint_ramp` is set).
    fn set_setpoint(&mut self, newtons: f64) -> PyResult<()> {
        self.inner
            .set_setpoint(Newtons(finite(newtons, "newtons")? as f32));
        Ok(())
    }

    /// Changes the law and gains (bumpless over the configured time).
    #[pyo3(signature = (gain, rate_gain, law = "fig1"))]
    fn set_gains(&mut self, gain: f64, rate_gain: f64, law: &str) -> PyResult<()> {
        let law = crate::gripper::loop_kind(law, "law")?;
        self.inner
            .set_gains(
                law,
                finite(gain, "gain")? as f32,
                finite(rate_gain, "rate_gain")? as f32,
            )
            .map_err(|e| bad("set_gains", e))
    }

    /// Tares the gauge with a reading taken at zero force, V.
    fn tare(&mut self, reading: f64) -> PyResult<()> {
        self.inner
            .tare_with(Volts(finite(reading, "reading")? as f32))
            .map_err(|e| bad("reading", e))
    }

    /// Clears a latched fault.
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// The active setpoint, N.
    #[getter]
    fn setpoint(&self) -> f32 {
        self.inner.setpoint().0
    }

    /// The latched fault's description, or None.
    #[getter]
    fn fault(&self) -> Option<String> {
        fault_text(self.inner.fault()).0
    }

    /// Sample period, s.
    #[getter]
    fn sample_period(&self) -> f32 {
        self.inner.config().sample_period.0
    }

    fn __repr__(&self) -> String {
        let c = self.inner.config();
        format!(
            "ForceController(sample_period={}, law={:?}, gain={}, rate_gain={})",
            c.sample_period.0, c.law, c.gain, c.rate_gain
        )
    }
}

/// Registers this module's classes.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyForceController>()?;
    m.add_class::<PyOutput>()?;
    Ok(())
}
