//! The apparatus of the thesis as physics: the instrumented Rhino XR-1 gripper of Chapter II,
//! with the nonlinearities that Chapter III's linear models leave out.
//!
//! Read this first. The rig (Fig. 4) is a loop of volts at an adder: a reference (Fig. 5), the
//! adder and feedforward gain K (Figs. 6–7), a power stage (PWM, Figs. 8–12, or the continuous
//! amplifier of Fig. 15), a DC motor with a self-locking gearbox and 0.2 rad of backlash (§2.1), a
//! linkage and finger pressing a viscoelastic object, a strain gauge (§2.2, Fig. 13) and a PVDF
//! rate sensor (§2.3, §3.2, Fig. 14). Each component is a module with its documented parameters
//! (unit, typical range, source) and the component in motion — its state and its step, in the
//! same file, so a change to one model touches one file; [`Apparatus`] gathers the parameters
//! and is the TOML apparatus file; [`Plant`] holds the components and wires their steps in the
//! order of the signal path.
//!
//! | module | thesis | what |
//! |---|---|---|
//! | [`reference`](mod@reference) | §2.4, Fig. 5 | debounced step, ramp, staircase, CSV profile |
//! | [`electronics`] | Figs. 6, 7, 13 | op-amp rails, the offset circuit's 0.5 gain (22 mV/N at the adder) |
//! | [`power`] | §2.4, Figs. 8–12, 15 | PWM + braking bridge, continuous amplifier, eq. (3)'s input lag |
//! | [`motor`] | §3.1, eq. (3) | R, L, Kt, J, b; full-current PWM pulses; commutator film |
//! | [`gearbox`] | §2.1 | ratio, self-locking worm friction, stiction, backlash |
//! | [`linkage`] | §2.1, §2.4, eq. (3) | compliance, jaw, stiffening Zener object, contact, 25 N limit |
//! | [`gauge`] | §2.2, §2.4 | TP 4010: 44 mV/N on 2.5 V, bandwidth, noise |
//! | [`pvdf`] | §2.3, §3.2, eq. (4) | film + 1 MΩ/10 pF network + buffer, surface mode, drift |
//! | [`slip`] | §5.2.2 | object mass, tangential load, pads with Coulomb–Stribeck stick–slip, incipient/gross slip |
//! | [`shear`] | §5.2.2, §3.2 | the film's shear channel, PWM pickup, noise |
//! | [`apparatus`] | — | the apparatus file, validation, the linearized rig |
//! | [`plant`] | Fig. 4 | the fixed-step state machine: the components' steps in signal order, the noise clock |
//!
//! **Units** are SI everywhere inside (V, A, Ω, H, N, m, rad, s, kg); loop signals are volts at
//! the adder (22 mV/N force, eq. (4) rate), as in the thesis. **Sign**: positive closes the jaws
//! and increases the force.
#![forbid(unsafe_code)]

pub mod apparatus;
pub mod electronics;
pub mod error;
pub mod gauge;
pub mod gearbox;
pub mod linkage;
pub mod motor;
pub mod plant;
pub mod power;
pub mod pvdf;
pub mod reference;
pub mod shear;
pub mod slip;

pub use apparatus::{Apparatus, SimulationParams};
pub use electronics::Electronics;
pub use error::{Error, Result};
pub use gauge::StrainGauge;
pub use gearbox::Gearbox;
pub use linkage::{Linkage, Object};
pub use motor::Motor;
pub use plant::{Drive, Initial, Plant, Readings};
pub use power::{PowerStage, PowerStageKind};
pub use pvdf::PvdfSensor;
pub use reference::Reference;
pub use shear::{ShearFilm, ShearParams};
pub use slip::{Arm, PullProfile, SlipContact, SlipParams, SlipReadings};
