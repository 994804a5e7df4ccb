//! The fixed-step engine: plant at `dt`, controller called every step, trace recorded every
//! `record_interval`, divergence caught at the step it happens; the summary read from the force
//! at every step ([`ForceRecord`]), whatever is recorded.
//!
//! Determinism: the plant's arithmetic is a fixed sequence of IEEE operations on its state, the
//! controller's too, and the only randomness is the plant's ChaCha8 generator seeded by `seed`;
//! nothing depends on wall time, threads or allocation addresses. The same apparatus, initial
//! condition, reference, controller and seed give a bit-identical trace.
//!
//! Allocation: the trace and the force record are reserved up front for the whole run; the loop
//! only pushes into them.

use crate::controller::{Control, LoopController};
use crate::error::{Error, Result};
use crate::summary::{ForceRecord, IMPACT_THRESHOLD, Summary};
use crate::trace::Trace;
use piezogrip_plant::{Apparatus, Drive, Initial, Plant, Reference};
use serde::Serialize;

/// A finished run.
#[derive(Debug, Clone, Serialize)]
pub struct Run {
    /// The controller's name.
    pub controller: String,
    /// When the reference stepped (the summary's time origin), s.
    pub step_time: f64,
    /// When the jaw first touched the object (impact tests), s.
    pub first_contact_time: Option<f64>,
    /// The summary.
    pub summary: Summary,
    /// The recorded trace.
    pub trace: Trace,
    /// The force at every integrator step (what the summary is read from). Not serialized.
    #[serde(skip)]
    pub record: ForceRecord,
}

/// What a run needs besides the apparatus.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Initial state.
    pub initial: Initial,
    /// Reference r(t) at the adder, V.
    pub reference: Reference,
    /// Duration, s.
    pub t_end: f64,
    /// Noise seed.
    pub seed: u64,
    /// Time origin of the summary (the reference step), s.
    pub step_time: f64,
    /// Whether to compute a closed-loop summary (setpoint from the reference).
    pub closed_loop: bool,
}

/// Runs `controller` on the apparatus.
pub fn simulate<C: LoopController + ?Sized>(
    apparatus: &Apparatus,
    spec: &RunSpec,
    controller: &mut C,
) -> Result<Run> {
    if !(spec.t_end.is_finite() && spec.t_end > 0.0 && spec.t_end <= 1e4) {
        return Err(Error::InvalidOption {
            parameter: "t_end",
            value: spec.t_end,
            allowed: "in (0, 1e4] s".into(),
        });
    }
    spec.reference.validate("reference")?;
    let mut plant = Plant::new(apparatus, spec.initial, spec.seed)?;
    let dt = plant.dt();
    let steps = (spec.t_end / dt).round() as u64;
    let every = (apparatus.simulation.record_interval / dt).round().max(1.0) as u64;
    let mut trace = Trace::with_capacity((steps / every + 2) as usize);
    let mut full = ForceRecord::with_capacity(dt, steps as usize);
    let full_scale = apparatus.power.full_scale;
    let readings = plant.readings();
    let mut touching = readings.force > IMPACT_THRESHOLD;
    let (mut impacts, mut losses) = (0u32, 0u32);
    let mut first_contact = None;
    let mut max_i: f64 = 0.0;
    let record = |tr: &mut Trace, r: &piezogrip_plant::Readings, reference: f64, c: &Control| {
        let (duty, dir) = match c.drive {
            Drive::Voltage(u) => (
                (u.abs() / full_scale).min(1.0),
                if u > 0.0 {
                    1
                } else if u < 0.0 {
                    -1
                } else {
                    0
                },
            ),
            Drive::Bridge { duty, closing } => (
                duty,
                if duty > 0.0 {
                    if closing { 1 } else { -1 }
                } else {
                    0
                },
            ),
        };
        tr.time.push(r.time);
        tr.reference.push(reference);
        tr.force.push(r.force);
        tr.force_signal.push(r.force_signal);
        tr.rate_signal.push(r.rate_signal);
        tr.control.push(c.u);
        tr.duty.push(if duty.is_nan() { 0.0 } else { duty });
        tr.direction.push(dir);
        tr.motor_current.push(r.motor_current);
        tr.motor_speed.push(r.motor_speed);
        tr.gap.push(r.gap);
        tr.contact.push(r.contact);
    };
    let r0 = spec.reference.value(0.0);
    let c0 = controller.control(0.0, r0, &readings);
    record(&mut trace, &readings, r0, &c0);
    full.force.push(readings.force);
    let mut control = c0;
    let mut until_record = every;
    for k in 0..steps {
        let t = k as f64 * dt;
        let r = spec.reference.value(t);
        if k > 0 {
            control = controller.control(t, r, plant.last_readings());
        }
        plant.step_ref(control.drive);
        if !plant.is_sane() {
            return Err(Error::Diverged {
                time: plant.last_readings().time,
                state: plant.state_summary(),
            });
        }
        let readings = plant.last_readings();
        full.force.push(readings.force);
        max_i = max_i.max(readings.motor_current.abs());
        if !touching && readings.force > IMPACT_THRESHOLD {
            touching = true;
            impacts += 1;
            first_contact.get_or_insert(readings.time);
        } else if touching && !readings.contact {
            touching = false;
            losses += 1;
        }
        until_record -= 1;
        if until_record == 0 {
            until_record = every;
            record(&mut trace, readings, r, &control);
        }
    }
    let setpoint = if spec.closed_loop {
        Some(spec.reference.value(spec.t_end) / apparatus.adder_volts_per_newton())
    } else {
        None
    };
    let summary = Summary::from_record(&full, spec.step_time, setpoint, impacts, losses, max_i);
    Ok(Run {
        controller: controller.name(),
        step_time: spec.step_time,
        first_contact_time: first_contact,
        summary,
        trace,
        record: full,
    })
}
