//! The force-accuracy contract: requested against achieved force over forces and object
//! stiffnesses, on in-process virtual grippers, through the host driver.
//!
//! For each stiffness factor (the apparatus's object with its equilibrium stiffness, Maxwell arm
//! and dashpot scaled together, so its relaxation time is kept) a [`Server`] is started on
//! 127.0.0.1 port 0 with [`Pace::Fast`]; for each force a [`Gripper`] grasps from open, waits for
//! the result, lets the hold settle for [`HOLD`] and reads the **plant's own contact force** (the
//! physics, not the link) as the achieved force, the link's measured force beside it; the plant's
//! peak force since the goal was accepted gives the overshoot; the plant's first contact against
//! the firmware's contact detection gives the detection latency. Then it releases.

use crate::{Pace, Server, ServerOptions};
use piezogrip_driver::{Endpoint, Gripper, Options};
use piezogrip_plant::Apparatus;
use serde::Serialize;
use std::time::Duration;

/// How long the hold settles before the achieved force is read (wall time; the fast-paced
/// server runs in real time while the motor is off).
pub const HOLD: Duration = Duration::from_millis(200);

/// Every grasp starts with the jaws at least this far from the object, m.
pub const MIN_OPEN: f64 = 0.003;

/// One grasp of the table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Row {
    /// Object stiffness factor against the apparatus's object.
    pub stiffness_factor: f64,
    /// The object's equilibrium stiffness, N/m.
    pub stiffness: f64,
    /// Requested force, N.
    pub requested: f64,
    /// The plant's contact force after the hold settled, N.
    pub achieved: f64,
    /// `(achieved − requested) / requested`, %.
    pub error_percent: f64,
    /// The firmware's measured force in the result, N.
    pub measured: f64,
    /// The plant's peak contact force during the goal, N.
    pub peak: f64,
    /// `(peak − requested) / requested`, % (0 if the peak stays below the request).
    pub overshoot_percent: f64,
    /// Goal start to contact detection (device clock), s.
    pub time_to_contact: Option<f64>,
    /// Goal start to `reached_goal` (device clock), s.
    pub time_to_force: Option<f64>,
    /// Firmware's contact detection minus the plant's first touch, s (simulated time).
    pub detection_latency: Option<f64>,
    /// The result's `reached_goal`.
    pub reached_goal: bool,
    /// The result's `stalled`.
    pub stalled: bool,
}

/// Errors of a run.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The server.
    #[error("virtual gripper: {0}")]
    Server(#[from] crate::Error),
    /// The driver.
    #[error("driver: {0}")]
    Driver(#[from] piezogrip_driver::Error),
    /// A bad factor or force.
    #[error("invalid {name} = {value}: expected {expected}")]
    Invalid {
        /// Which.
        name: &'static str,
        /// Value.
        value: f64,
        /// Expected.
        expected: &'static str,
    },
}

/// Runs the table: every force on an object of every stiffness factor.
pub fn run(apparatus: &Apparatus, forces: &[f64], factors: &[f64]) -> Result<Vec<Row>, Error> {
    for &f in forces {
        if !(f.is_finite() && f > 0.0 && f <= 25.0) {
            return Err(Error::Invalid {
                name: "force",
                value: f,
                expected: "in (0, 25] N",
            });
        }
    }
    let mut rows = Vec::new();
    for &k in factors {
        if !(k.is_finite() && k > 0.0 && k <= 1e3) {
            return Err(Error::Invalid {
                name: "stiffness factor",
                value: k,
                expected: "in (0, 1000]",
            });
        }
        let mut app = apparatus.clone();
        app.object.stiffness *= k;
        app.object.relaxing_stiffness *= k;
        app.object.damping *= k;
        let server = Server::start(
            "127.0.0.1:0".parse().map_err(|_| Error::Invalid {
                name: "address",
                value: 0.0,
                expected: "127.0.0.1:0",
            })?,
            ServerOptions {
                apparatus: app.clone(),
                pace: Pace::Fast,
                ..ServerOptions::default()
            },
        )?;
        let g = Gripper::connect(
            &Endpoint::Tcp(server.local_addr().to_string()),
            Options {
                timeout: Duration::from_secs(10),
                ..Options::default()
            },
        )?;
        for &f in forces {
            let mut h = g.grasp(0.0, f, 0.3)?;
            let r = h.wait(Duration::from_secs(120))?;
            std::thread::sleep(HOLD);
            let p = server.plant();
            let st = g.status()?;
            let detection_latency = match (st.contact_time_us, p.contact_time) {
                (Some(d), Some(c)) => Some(d as f64 * 1e-6 - c),
                _ => None,
            };
            rows.push(Row {
                stiffness_factor: k,
                stiffness: app.object.stiffness,
                requested: f,
                achieved: p.force,
                error_percent: 100.0 * (p.force - f) / f,
                measured: r.force,
                peak: p.peak_force,
                overshoot_percent: (100.0 * (p.peak_force - f) / f).max(0.0),
                time_to_contact: r.time_to_contact,
                time_to_force: r.time_to_force,
                detection_latency,
                reached_goal: r.reached_goal,
                stalled: r.stalled,
            });
            // The firmware opens for a set time (no position sensor): open again until the jaws
            // are clear of the object, so that every grasp starts from open (bounded).
            for _ in 0..20 {
                let mut h = g.release()?;
                h.wait(Duration::from_secs(120))?;
                if server.plant().gap >= MIN_OPEN {
                    break;
                }
            }
            // Let the jaws come to rest: a grasp started while they still coast open reverses
            // the gear through its backlash, and the film's spike can be taken for contact
            // (seen as a negative detection latency when this pause is left out).
            std::thread::sleep(HOLD);
        }
        drop(g);
        server.shutdown();
    }
    Ok(rows)
}
