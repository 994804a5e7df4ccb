//! [`Plant`]: the apparatus as a fixed-step state machine.
//!
//! One [`Plant::step`] advances every component by the step `dt` of the apparatus file and returns
//! the sensor [`Readings`] at the end of the step. Each component owns its state and its step;
//! `Plant` holds them and wires them in the order of the signal path of Fig. 4:
//!
//! 1. **Power stage and armature** ([`crate::power`], [`crate::motor`]). The applied voltage is
//!    piecewise constant inside the step (PWM edges fall inside steps and are placed exactly);
//!    the armature current is advanced by the exact exponential solution of each piece, with the
//!    back-EMF held at its start-of-step value (the mechanical time constant, 22 ms, is 1100
//!    steps). Current zero crossings (the freewheel reversing, the brush film blocking) are
//!    located exactly, so discontinuous conduction does not chatter.
//! 2. **Mechanics** ([`crate::gearbox`], [`crate::linkage`]). Motor torque is Kt × the step's
//!    mean current. The motor with the self-locking gear is integrated with a stick–slip
//!    (Karnopp) friction law whose thresholds grow with the load; the backlash sits between the
//!    drive's two flanks; the jaw and linkage by symplectic Euler; the object's dashpot exactly,
//!    in the stiffening contact's elastic coordinate.
//! 3. **Sensors** ([`crate::gauge`], [`crate::electronics`], [`crate::pvdf`]). The gauge's
//!    low-pass exactly; the PVDF's linear dynamics (eq. (4) with the RC network, and the surface
//!    mode) by lti's exact first-order-hold discretization, the contact force taken linear across
//!    the step. Noise is drawn from a seeded ChaCha8 generator on a fixed noise clock.
//!
//! Nothing in `step` allocates. The same apparatus, initial condition, drive sequence and seed
//! give bit-identical readings.

use crate::apparatus::{Apparatus, steps_per};
use crate::electronics::Signals;
use crate::error::Result;
use crate::gauge::Gauge;
use crate::gearbox::GearTrain;
use crate::linkage::{Contact, Jaw};
use crate::motor::Armature;
use crate::power::Stage;
use crate::pvdf::Film;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use serde::Serialize;

/// What drives the power stage during one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    /// An analog control voltage u at the power stage's input (the feedforward-gain output), V:
    /// positive closes. The PWM stage modulates it (natural sampling); the continuous amplifier
    /// follows it.
    Voltage(f64),
    /// A digital bridge command (the firmware's dispatcher output): duty in [0, 1] latched at the
    /// start of each PWM period, and the direction.
    Bridge {
        /// Duty in [0, 1] (NaN or out of range is clamped; NaN is 0).
        duty: f64,
        /// `true` closes the jaws.
        closing: bool,
    },
}

/// How a run starts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Initial {
    /// At rest in contact with the object relaxed at `force`, N (the thesis's step tests start at
    /// 0.45 N).
    InContact {
        /// Initial contact force, N, ≥ 0.
        force: f64,
    },
    /// At rest, the jaw `gap` metres short of the object (the impact test of Fig. 29).
    Open {
        /// Distance to the object's surface, m, > 0.
        gap: f64,
    },
    /// No object at all (free running, Figs. 16–17).
    FreeAir,
}

/// The sensor readings and the physical state at the end of a step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Readings {
    /// Time at the end of the step, s.
    pub time: f64,
    /// Contact force on the finger, N.
    pub force: f64,
    /// Strain-gauge amplifier output, V, including its 2.5 V bias.
    pub gauge_volts: f64,
    /// Force signal at the adder (offset circuit output, Fig. 13), V (22 mV/N).
    pub force_signal: f64,
    /// PVDF buffer output (Fig. 14) = the rate signal at the adder, V.
    pub rate_signal: f64,
    /// The film's absolute (DC) output a charge amplifier would read, V — drifts (Ch. I).
    pub pvdf_absolute: f64,
    /// Armature current at the end of the step, A.
    pub motor_current: f64,
    /// Mean armature current over the step, A.
    pub mean_current: f64,
    /// Mean voltage across motor + series resistor over the step, V.
    pub mean_voltage: f64,
    /// Motor speed, rad/s (positive closes).
    pub motor_speed: f64,
    /// Jaw-tip position, m (0 at the undeformed object surface, positive closing).
    pub jaw_position: f64,
    /// Distance from the jaw tip to the object's surface, m: positive open, negative an
    /// indentation. Infinite in free air.
    pub gap: f64,
    /// Whether the object touches the jaw.
    pub contact: bool,
    /// Fraction of the step the bridge conducted (PWM), or |v|/supply (continuous amplifier).
    pub duty: f64,
    /// +1 closing, −1 opening, 0 off.
    pub direction: i8,
}

/// The apparatus in motion. Build with [`Plant::new`]; advance with [`Plant::step`].
#[derive(Debug, Clone)]
pub struct Plant {
    /// The integrator step, s.
    dt: f64,
    /// 1 / dt, 1/s.
    inv_dt: f64,
    /// Steps taken.
    step_index: u64,
    /// Power stage: input network, modulator, bridge or follower.
    power: Stage,
    /// Armature current and brush film.
    armature: Armature,
    /// Rotor and self-locking gear with its backlash.
    gear: GearTrain,
    /// Linkage compliance, clutch and jaw.
    jaw: Jaw,
    /// The object and the contact.
    contact: Contact,
    /// Strain gauge and its amplifier.
    gauge: Gauge,
    /// Offset circuit and op-amp rails.
    signals: Signals,
    /// PVDF film, network and buffer.
    film: Film,
    /// Steps per sample of the noise clock.
    steps_per_noise: u64,
    /// Step within the noise clock's period, 0 when a fresh sample is due.
    noise_count: u64,
    /// The seeded noise generator (gauge, then film, at each tick).
    rng: ChaCha8Rng,
    /// The readings at the end of the last step.
    last: Readings,
}

impl Plant {
    /// Validates `apparatus`, discretizes the linear sensor dynamics at its step and places the
    /// rig in the `initial` state. `seed` seeds the sensor noise.
    pub fn new(apparatus: &Apparatus, initial: Initial, seed: u64) -> Result<Self> {
        apparatus.validate()?;
        let a = apparatus;
        let dt = a.simulation.dt;
        if let Initial::InContact { force } = initial {
            crate::error::check::non_negative(
                "initial",
                "force",
                force,
                a.linkage.force_limit,
                "N",
            )?;
        }
        if let Initial::Open { gap } = initial {
            crate::error::check::positive("initial", "gap", gap, 1.0, "m")?;
        }
        let n = a.transmission();
        let o = &a.object;
        let object = (initial != Initial::FreeAir).then(|| o.clone());
        let mut contact = Contact::new(object, dt);
        // Motor angle and jaw position at rest in the initial state.
        let (theta, x_j) = match initial {
            Initial::InContact { force } => {
                let x_j = o.relaxed_indentation(force);
                contact.y = force / o.stiffness;
                contact.y_d = contact.y;
                contact.force = force;
                contact.touching = force > 0.0;
                ((x_j + force / a.linkage.stiffness) / n, x_j)
            }
            Initial::Open { gap } => {
                let x_j = -gap;
                contact.y = o.elastic(x_j);
                (x_j / n, x_j)
            }
            Initial::FreeAir => (0.0, 0.0),
        };
        let force = contact.force;
        let mut p = Self {
            dt,
            inv_dt: 1.0 / dt,
            step_index: 0,
            power: Stage::new(&a.power, dt)?,
            armature: Armature::new(&a.motor, a.power.series_resistance, dt),
            gear: GearTrain::new(&a.gearbox, &a.motor, a.linkage.output_lever, theta, dt),
            jaw: Jaw::new(&a.linkage, x_j, dt),
            contact,
            gauge: Gauge::new(&a.gauge, dt, force),
            signals: Signals::new(&a.electronics),
            film: Film::new(&a.pvdf, dt, force)?,
            steps_per_noise: steps_per(
                1.0 / a.simulation.noise_rate,
                dt,
                "simulation",
                "noise_rate (as its period)",
            )?,
            noise_count: 0,
            rng: ChaCha8Rng::seed_from_u64(seed),
            last: Readings::default(),
        };
        let gauge_volts = p.gauge.settled_volts();
        p.last = Readings {
            time: 0.0,
            force,
            gauge_volts,
            force_signal: p.signals.force_signal(gauge_volts),
            rate_signal: p.film.settled_rate(),
            pvdf_absolute: p.film.settled_absolute(force),
            jaw_position: x_j,
            gap: if initial == Initial::FreeAir {
                f64::INFINITY
            } else {
                -x_j
            },
            contact: p.contact.touching,
            ..Readings::default()
        };
        Ok(p)
    }

    /// The readings at the present instant (those the last step returned, or the initial ones).
    pub fn readings(&self) -> Readings {
        self.last
    }

    /// The readings at the present instant, lent.
    #[inline]
    pub fn last_readings(&self) -> &Readings {
        &self.last
    }

    /// The integrator step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Time, s.
    pub fn time(&self) -> f64 {
        self.step_index as f64 * self.dt
    }

    /// Whether every state is finite and physically bounded (speed below 10⁵ rad/s, current
    /// below 100 A, jaw within a metre).
    #[inline]
    pub fn is_sane(&self) -> bool {
        // One test instead of seven: a NaN or an infinity makes the sum non-finite (only finite
        // terms near 1e308, insane in any case, could overflow it).
        let sum = self.armature.i
            + self.gear.theta
            + self.gear.omega
            + self.jaw.x
            + self.jaw.v
            + self.contact.y_d
            + self.contact.force;
        sum.is_finite()
            && self.gear.omega.abs() < 1e5
            && self.armature.i.abs() < 100.0
            && self.jaw.x.abs() < 1.0
    }

    /// A one-line description of the state, for divergence reports.
    pub fn state_summary(&self) -> String {
        format!(
            "i = {} A, ω = {} rad/s, θ = {} rad, x_jaw = {} m, v_jaw = {} m/s, y_dashpot = {} m, F = {} N",
            self.armature.i,
            self.gear.omega,
            self.gear.theta,
            self.jaw.x,
            self.jaw.v,
            self.contact.y_d,
            self.contact.force
        )
    }

    /// Advances the plant by one step under `drive` and returns the readings.
    #[inline]
    pub fn step(&mut self, drive: Drive) -> Readings {
        *self.step_ref(drive)
    }

    /// [`Plant::step`] without the copy: advances one step and lends the readings, which stay
    /// available as [`Plant::last_readings`] until the next step. The engine's loop uses this.
    #[inline]
    pub fn step_ref(&mut self, drive: Drive) -> &Readings {
        let dt = self.dt;
        // Power stage → armature: the step's charge at the start-of-step back-EMF.
        let e = self.armature.back_emf(self.gear.omega);
        let c = self.power.step(drive, &mut self.armature, e);
        let mean_i = c.charge * self.inv_dt;
        self.armature.end_step();
        // Gear flanks → linkage force → rotor through the self-locking gear.
        let flanks = self.gear.flanks(self.jaw.slip, self.jaw.x);
        let f_link = self.jaw.link_force(flanks);
        self.gear.step(self.armature.torque(mean_i), f_link, dt);
        // Jaw against the object → contact force.
        let f_obj = self.contact.push();
        let dx = self.jaw.step(f_link, f_obj, dt);
        let previous_force = self.contact.force;
        self.contact.step(self.jaw.x, dx);
        let (force, touching) = (self.contact.force, self.contact.touching);
        // Sensors on the noise clock: gauge → offset circuit; film → network → buffer.
        self.step_index += 1;
        if self.noise_count == 0 {
            self.gauge.draw_noise(&mut self.rng);
            self.film.draw_noise(&mut self.rng);
        }
        self.noise_count += 1;
        if self.noise_count == self.steps_per_noise {
            self.noise_count = 0;
        }
        let gauge_volts = self.gauge.step(force);
        let t = self.step_index as f64 * dt;
        let (rate, pvdf_absolute) = self.film.step(force, previous_force, t);
        // Written field by field into `last`: building a temporary and copying it costs a
        // store-forwarding stall on every step.
        let out = &mut self.last;
        out.time = t;
        out.force = force;
        out.gauge_volts = gauge_volts;
        out.force_signal = self.signals.force_signal(gauge_volts);
        out.rate_signal = self.signals.rail(rate);
        out.pvdf_absolute = pvdf_absolute;
        out.motor_current = self.armature.i;
        out.mean_current = mean_i;
        out.mean_voltage = c.volt_time * self.inv_dt;
        out.motor_speed = self.gear.omega;
        out.jaw_position = self.jaw.x;
        out.gap = self.contact.gap(self.jaw.x);
        out.contact = touching;
        out.duty = c.on_time * self.inv_dt;
        out.direction = c.direction;
        &self.last
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_non_finite_state_is_not_sane() {
        let app = Apparatus::rhino_xr1();
        let fresh = Plant::new(&app, Initial::Open { gap: 0.008 }, 0).unwrap();
        assert!(fresh.is_sane());
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for field in 0..7 {
                let mut p = fresh.clone();
                match field {
                    0 => p.armature.i = bad,
                    1 => p.gear.theta = bad,
                    2 => p.gear.omega = bad,
                    3 => p.jaw.x = bad,
                    4 => p.jaw.v = bad,
                    5 => p.contact.y_d = bad,
                    _ => p.contact.force = bad,
                }
                assert!(!p.is_sane(), "state {field} = {bad}");
            }
        }
    }

    #[test]
    fn incremental_elastic_coordinate_tracks_the_closed_form() {
        // 1 s at full drive from 8 mm open: the jaw hits the object and squeezes it to the clutch.
        let app = Apparatus::rhino_xr1();
        let mut p = Plant::new(&app, Initial::Open { gap: 0.008 }, 0).unwrap();
        let mut worst: f64 = 0.0;
        for k in 0..50_000 {
            p.step(Drive::Voltage(if k < 40_000 { 15.0 } else { -15.0 }));
            let exact = app.object.elastic(p.jaw.x);
            worst = worst.max((p.contact.y - exact).abs() / exact.abs().max(1e-4));
        }
        assert!(worst < 1e-9, "relative drift {worst:e}");
    }
}
