//! The finger–object friction contact in the tangential direction: the object's mass, the load
//! that pulls it out of the grip, and the two finger pads that hold it by friction.
//!
//! Read this first. The thesis's fingers only squeeze (normal force, Chapter II); §5.2.2 asks for
//! the tangential side ("a PVDF sensor which can sense shear forces could be used to control the
//! rate at which an object slips in the grip"). This module is the physics such a sensor sees:
//!
//! * **Load.** The object (mass m) is loaded along the pads by `W(t) = m (g + a_arm) λ(t) + P(t)`:
//!   gravity and the arm's acceleration once lifted (`λ` is the share of the weight the gripper
//!   carries; the table carries the rest), plus an external pull or shake profile `P(t)`
//!   ([`PullProfile`]: none, a ramp, a sinusoidal shake, or a CSV table).
//! * **Pads.** Each of the two pads presses with the full grip force N (a parallel-jaw gripper:
//!   action and reaction) and is a brush of `elements` tangential springs, stiffness
//!   `pad_stiffness / elements` each, carrying a Hertz-like share `w_i ∝ √(1 − r_i²)` of N (rings
//!   of equal width, r_i the ring's mid-radius). Every element sticks while its spring force is
//!   below `μ_s n_i` and slides with the Stribeck friction
//!   `μ(v) = μ_k + (μ_s − μ_k) exp(−(v/v_s)²)` (Armstrong-Hélouvry, *Control of Machines with
//!   Friction*, 1991) modulated by the surface texture: a relative roughness drawn afresh every
//!   `asperity_spacing` of sliding and interpolated across it (the asperity micro-events of Howe & Cutkosky, ICRA 1989).
//!   Equal stiffness and unequal pressure make the rim slip first: **incipient slip** (some
//!   elements sliding, the object held by the rest — the partial slip of Cattaneo–Mindlin) comes
//!   before **gross slip** (every element of both pads sliding).
//! * **Object.** `m z̈ = W − Σ f_i`, z the object's displacement along the pads relative to the
//!   fingers (positive in the direction of the load), integrated by semi-implicit Euler at the
//!   plant's step. An element re-sticks when the sliding velocity falls below
//!   `restick_velocity` or reverses. When z exceeds `pad_length` the object has left the pads:
//!   it is **dropped** (latched).
//!
//! The grip force is an input (the plant's contact force); slip does not act back on it (the
//! jaws' travel is normal to the load). Ground truth — slip distance and velocity, the number of
//! sliding elements, the incipient/gross flags — is in [`SlipReadings`].
//!
//! Parameters are the apparatus file's optional `[slip]` section ([`SlipParams`], every field
//! with unit, range and source); a file without it loads with the defaults.

use crate::error::{Error, Result, check};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Most brush elements per pad (fixed arrays: the step does not allocate).
pub const MAX_ELEMENTS: usize = 16;

/// The friction contact's parameters: the apparatus file's `[slip]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SlipParams {
    /// Object mass, kg. Range (0, 10]. Default 0.1 kg (the 50–500 g objects of a small
    /// parallel-jaw gripper; the Rhino XR-1's payload is about 1 kg).
    pub mass: f64,
    /// Static friction coefficient μ_s between pad and object. Range (0, 3]. Default 0.8
    /// (rubber on dry plastic or metal: 0.5–1.2, e.g. Cutkosky & Wright, *Friction, stability
    /// and the design of robotic fingers*, IJRR 1986).
    pub static_friction: f64,
    /// Kinetic (Coulomb) friction coefficient μ_k. Range (0, static_friction]. Default 0.6
    /// (typically 70–90 % of μ_s for elastomers).
    pub kinetic_friction: f64,
    /// Stribeck velocity v_s, m/s. Range (0, 1]. Default 2 mm/s (0.1–10 mm/s, Armstrong-Hélouvry
    /// 1991).
    pub stribeck_velocity: f64,
    /// Tangential stiffness of one pad, N/m. Range (0, 1e7]. Default 4000 N/m (a few mm of
    /// elastomer on a 1.5 cm pad; human fingertip pads are ~1000 N/m).
    pub pad_stiffness: f64,
    /// Tangential damping of one pad, N·s/m. Range [0, 1e4]. Default 5 N·s/m (damping ratio
    /// ≈ 0.1–0.4 over the 50–500 g objects).
    pub pad_damping: f64,
    /// Brush elements per pad (rings of the contact patch). Range [1, 16]. Default 8. One element
    /// gives no incipient slip (the pad sticks or slides as a whole).
    pub elements: u32,
    /// Relative friction fluctuation of the surface texture, rms. Range [0, 0.5]. Default 0.05.
    pub roughness: f64,
    /// Sliding distance between texture draws (asperity spacing), m. Range (0, 0.01]. Default
    /// 50 µm (machined or moulded surfaces: 10–200 µm).
    pub asperity_spacing: f64,
    /// Sliding velocity below which a sliding element re-sticks, m/s. Range (0, 0.1]. Default
    /// 0.05 mm/s (well below v_s, so the Stribeck curve is resolved).
    pub restick_velocity: f64,
    /// Slip distance at which the object leaves the pads (dropped), m. Range (0, 0.1]. Default
    /// 15 mm (the 1.5 cm film of the thesis's appendix).
    pub pad_length: f64,
    /// Gravitational acceleration, m/s². Range [0, 100]. Default 9.81.
    pub gravity: f64,
}

impl Default for SlipParams {
    fn default() -> Self {
        Self {
            mass: 0.1,
            static_friction: 0.8,
            kinetic_friction: 0.6,
            stribeck_velocity: 2e-3,
            pad_stiffness: 4000.0,
            pad_damping: 5.0,
            elements: 8,
            roughness: 0.05,
            asperity_spacing: 50e-6,
            restick_velocity: 5e-5,
            pad_length: 0.015,
            gravity: 9.81,
        }
    }
}

impl SlipParams {
    /// Checks every field; the error names the field path (`slip.mass`).
    pub fn validate(&self, p: &str) -> Result<()> {
        check::positive(p, "mass", self.mass, 10.0, "kg")?;
        check::positive(p, "static_friction", self.static_friction, 3.0, "")?;
        check::range(
            p,
            "kinetic_friction",
            self.kinetic_friction,
            0.0,
            self.static_friction,
            true,
            &format!(
                "in (0, static_friction = {}] (kinetic friction cannot exceed static)",
                self.static_friction
            ),
        )?;
        check::positive(p, "stribeck_velocity", self.stribeck_velocity, 1.0, "m/s")?;
        check::positive(p, "pad_stiffness", self.pad_stiffness, 1e7, "N/m")?;
        check::non_negative(p, "pad_damping", self.pad_damping, 1e4, "N·s/m")?;
        if !(1..=MAX_ELEMENTS as u32).contains(&self.elements) {
            return Err(Error::OutOfRange {
                parameter: format!("{p}.elements"),
                value: f64::from(self.elements),
                allowed: format!("in [1, {MAX_ELEMENTS}]"),
            });
        }
        check::non_negative(p, "roughness", self.roughness, 0.5, "")?;
        check::positive(p, "asperity_spacing", self.asperity_spacing, 0.01, "m")?;
        check::positive(p, "restick_velocity", self.restick_velocity, 0.1, "m/s")?;
        check::positive(p, "pad_length", self.pad_length, 0.1, "m")?;
        check::non_negative(p, "gravity", self.gravity, 100.0, "m/s²")?;
        Ok(())
    }

    /// The largest load the grip force `normal` (N) holds without gross slip: `2 μ_s N`, N.
    pub fn holding_capacity(&self, normal: f64) -> f64 {
        2.0 * self.static_friction * normal
    }

    /// The load at which the rim element starts to slide (incipient slip) under grip `normal`:
    /// each stuck element carries `W / (2 n)`, the rim's limit is `μ_s w_rim N`, N.
    pub fn incipient_capacity(&self, normal: f64) -> f64 {
        let (w, n) = weights(self.elements as usize);
        let rim = w[n - 1];
        2.0 * n as f64 * self.static_friction * rim * normal
    }

    /// The Stribeck friction coefficient at sliding speed `v`, m/s.
    pub fn stribeck(&self, v: f64) -> f64 {
        let r = v / self.stribeck_velocity;
        self.kinetic_friction + (self.static_friction - self.kinetic_friction) * (-r * r).exp()
    }
}

/// The pressure shares of the rings, summing to 1: `w_i ∝ √(1 − r_i²)`, `r_i = (i + ½)/n`.
fn weights(n: usize) -> ([f64; MAX_ELEMENTS], usize) {
    let n = n.clamp(1, MAX_ELEMENTS);
    let mut w = [0.0; MAX_ELEMENTS];
    let mut sum = 0.0;
    for (i, wi) in w.iter_mut().enumerate().take(n) {
        let r = (i as f64 + 0.5) / n as f64;
        *wi = (1.0 - r * r).sqrt();
        sum += *wi;
    }
    for wi in w.iter_mut().take(n) {
        *wi /= sum;
    }
    (w, n)
}

/// An external tangential pull on the object, N, positive along the load (out of the grip).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PullProfile {
    /// No pull.
    None,
    /// 0 until `start`, then rising at `rate` up to `peak`, then held.
    Ramp {
        /// Start, s, ≥ 0.
        start: f64,
        /// Slope, N/s, > 0.
        rate: f64,
        /// Final value, N, ≥ 0.
        peak: f64,
    },
    /// `amplitude · sin(2π f (t − start))` from `start` on (a shake).
    Shake {
        /// Start, s, ≥ 0.
        start: f64,
        /// Amplitude, N, ≥ 0.
        amplitude: f64,
        /// Frequency, Hz, > 0.
        frequency: f64,
    },
    /// Piecewise linear through `(time, force)` points, held after the last, 0 before the first.
    Table {
        /// Times, s, strictly increasing.
        time: Vec<f64>,
        /// Forces, N, finite.
        force: Vec<f64>,
    },
}

impl PullProfile {
    /// A named profile: `none`, `ramp` (from 0.5 s at 2 N/s to 10 N) or `shake` (from 0.5 s,
    /// 0.5 N at 5 Hz).
    pub fn named(name: &str) -> Result<Self> {
        match name {
            "none" => Ok(Self::None),
            "ramp" => Ok(Self::Ramp {
                start: 0.5,
                rate: 2.0,
                peak: 10.0,
            }),
            "shake" => Ok(Self::Shake {
                start: 0.5,
                amplitude: 0.5,
                frequency: 5.0,
            }),
            other => Err(Error::OutOfRange {
                parameter: format!("pull profile {other:?}"),
                value: f64::NAN,
                allowed: "none, ramp, shake, or a CSV table".into(),
            }),
        }
    }

    /// Reads a CSV table: one `time,force` pair per line (s, N); a first line that does not parse
    /// as numbers is a header; blank lines and `#` comments are skipped. Errors name the line and
    /// the field (`pull.time`, `pull.force`).
    pub fn from_csv_str(text: &str) -> Result<Self> {
        let mut time = Vec::new();
        let mut force = Vec::new();
        for (k, raw) in text.lines().enumerate() {
            let line = k + 1;
            let l = raw.trim();
            if l.is_empty() || l.starts_with('#') {
                continue;
            }
            let mut parts = l.split(',').map(str::trim);
            let (a, b) = match (parts.next(), parts.next(), parts.next()) {
                (Some(a), Some(b), None) => (a, b),
                _ => {
                    return Err(Error::Profile {
                        line,
                        message: format!("expected `time,force`, found {l:?}"),
                    });
                }
            };
            let (t, f) = match (a.parse::<f64>(), b.parse::<f64>()) {
                (Ok(t), Ok(f)) => (t, f),
                _ if time.is_empty() && a.parse::<f64>().is_err() && b.parse::<f64>().is_err() => {
                    continue; // header
                }
                (Err(_), _) => {
                    return Err(Error::Profile {
                        line,
                        message: format!("pull.time: {a:?} is not a number"),
                    });
                }
                (_, Err(_)) => {
                    return Err(Error::Profile {
                        line,
                        message: format!("pull.force: {b:?} is not a number"),
                    });
                }
            };
            time.push(t);
            force.push(f);
            if let Err(message) = check_point(&time, &force) {
                return Err(Error::Profile { line, message });
            }
        }
        if time.is_empty() {
            return Err(Error::Profile {
                line: 1,
                message: "pull profile: no (time, force) rows".into(),
            });
        }
        Ok(Self::Table { time, force })
    }

    /// Checks the profile; the error names the field.
    pub fn validate(&self) -> Result<()> {
        match self {
            Self::None => Ok(()),
            Self::Ramp { start, rate, peak } => {
                check::non_negative("pull", "start", *start, 1e4, "s")?;
                check::positive("pull", "rate", *rate, 1e4, "N/s")?;
                check::non_negative("pull", "peak", *peak, 1e3, "N")?;
                Ok(())
            }
            Self::Shake {
                start,
                amplitude,
                frequency,
            } => {
                check::non_negative("pull", "start", *start, 1e4, "s")?;
                check::non_negative("pull", "amplitude", *amplitude, 1e3, "N")?;
                check::positive("pull", "frequency", *frequency, 1e4, "Hz")?;
                Ok(())
            }
            Self::Table { time, force } => {
                if time.len() != force.len() || time.is_empty() {
                    return Err(Error::OutOfRange {
                        parameter: "pull.force".into(),
                        value: force.len() as f64,
                        allowed: format!("one force per time ({} times), at least one", time.len()),
                    });
                }
                for k in 1..=time.len() {
                    if let Err(message) = check_point(&time[..k], &force[..k]) {
                        return Err(Error::Profile { line: k, message });
                    }
                }
                Ok(())
            }
        }
    }

    /// The pull at time `t`, N.
    pub fn value(&self, t: f64) -> f64 {
        match self {
            Self::None => 0.0,
            Self::Ramp { start, rate, peak } => {
                if t <= *start {
                    0.0
                } else {
                    (rate * (t - start)).min(*peak)
                }
            }
            Self::Shake {
                start,
                amplitude,
                frequency,
            } => {
                if t <= *start {
                    0.0
                } else {
                    amplitude * (core::f64::consts::TAU * frequency * (t - start)).sin()
                }
            }
            Self::Table { time, force } => {
                if time.is_empty() || t < time[0] {
                    return 0.0;
                }
                let k = time.partition_point(|&x| x <= t);
                if k >= time.len() {
                    return force[time.len() - 1];
                }
                let (t0, t1) = (time[k - 1], time[k]);
                force[k - 1] + (force[k] - force[k - 1]) * (t - t0) / (t1 - t0)
            }
        }
    }
}

/// The last point of a table: finite and later than the one before.
fn check_point(time: &[f64], force: &[f64]) -> core::result::Result<(), String> {
    let k = time.len() - 1;
    let (t, f) = (time[k], force[k]);
    if !t.is_finite() {
        return Err(format!("pull.time = {t} is not a finite number"));
    }
    if !f.is_finite() {
        return Err(format!("pull.force = {f} is not a finite number"));
    }
    if k > 0 && t <= time[k - 1] {
        return Err(format!(
            "pull.time = {t} s goes backwards (or repeats): the previous row is at {} s; times must increase",
            time[k - 1]
        ));
    }
    Ok(())
}

/// What the arm does to the object this step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Arm {
    /// Share of the object's weight carried by the gripper, in [0, 1] (0 on the table, 1 lifted).
    pub lifted: f64,
    /// The arm's acceleration along the load (upward while lifting), m/s².
    pub acceleration: f64,
}

/// Ground truth of the tangential contact at the end of a step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct SlipReadings {
    /// Tangential load on the object W, N.
    pub load: f64,
    /// Tangential force each pad exerts on the object, N (pad 0 carries the film).
    pub pad_force: [f64; 2],
    /// Object displacement along the pads relative to the fingers, m (the slip distance since
    /// the start, elastic deflection included).
    pub displacement: f64,
    /// Its velocity, m/s.
    pub velocity: f64,
    /// Sliding elements per pad.
    pub sliding: [u8; 2],
    /// Some element slides (incipient slip or worse).
    pub incipient: bool,
    /// Every element of both pads slides (gross slip).
    pub gross: bool,
    /// The object has left the pads (latched).
    pub dropped: bool,
}

/// The friction contact in motion. Build with [`SlipContact::new`], advance with
/// [`SlipContact::step`].
///
/// Each element's spring is kept as its offset `k_e a_i` (N, `a_i` the displacement at which the
/// spring is relaxed): a stuck element pulls with `k_e z + c_e v − k_e a_i`. A pad whose elements
/// all stick sums to `n (k_e z + c_e v) − Σ k_e a_i`, and the sum of its offsets changes only when
/// an element slides, so a held object costs the pad one break test per element and no sum.
#[derive(Debug, Clone)]
pub struct SlipContact {
    p: SlipParams,
    pull: PullProfile,
    n: usize,
    w: [f64; MAX_ELEMENTS],
    k_e: f64,
    c_e: f64,
    inv_m: f64,
    inv_asperity: f64,
    // state
    z: f64,
    v: f64,
    /// Per pad and element, the spring's offset `k_e a_i`, N.
    offset: [[f64; MAX_ELEMENTS]; 2],
    /// Per pad, the sum of its elements' offsets, N (updated with them).
    offset_sum: [f64; 2],
    stuck: [[bool; MAX_ELEMENTS]; 2],
    dir: [[f64; MAX_ELEMENTS]; 2],
    texture: [f64; 2],
    texture_from: [f64; 2],
    texture_now: [f64; 2],
    /// The distance slid (`slid`) for which `texture_now` was computed, m.
    texture_at: [f64; 2],
    asperity: [i64; 2],
    slid: [f64; 2],
    dropped: bool,
    /// Whether the object has moved or been loaded since the start (until then every force,
    /// offset and reading is zero and a step under no load leaves them so).
    disturbed: bool,
    rng: ChaCha8Rng,
    last: SlipReadings,
}

impl SlipContact {
    /// Validates the parameters and the pull profile and places the object at rest, stuck, with
    /// no load. `seed` seeds the texture.
    pub fn new(params: &SlipParams, pull: PullProfile, seed: u64) -> Result<Self> {
        params.validate("slip")?;
        pull.validate()?;
        let (w, n) = weights(params.elements as usize);
        Ok(Self {
            p: params.clone(),
            pull,
            n,
            w,
            k_e: params.pad_stiffness / n as f64,
            c_e: params.pad_damping / n as f64,
            inv_m: 1.0 / params.mass,
            inv_asperity: 1.0 / params.asperity_spacing,
            z: 0.0,
            v: 0.0,
            offset: [[0.0; MAX_ELEMENTS]; 2],
            offset_sum: [0.0; 2],
            stuck: [[true; MAX_ELEMENTS]; 2],
            dir: [[0.0; MAX_ELEMENTS]; 2],
            texture: [0.0; 2],
            texture_from: [0.0; 2],
            texture_now: [0.0; 2],
            texture_at: [0.0; 2],
            asperity: [0; 2],
            slid: [0.0; 2],
            dropped: false,
            disturbed: false,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5_11b),
            last: SlipReadings::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &SlipParams {
        &self.p
    }

    /// The readings of the last step.
    pub fn readings(&self) -> &SlipReadings {
        &self.last
    }

    /// The sliding friction coefficient of `pad` at `speed` (m/s): the Stribeck curve (computed
    /// into `mu_slide` on first use in a step) times the pad's texture.
    #[inline]
    fn kinetic(&self, mu_slide: &mut f64, speed: f64, pad: usize) -> f64 {
        if mu_slide.is_nan() {
            *mu_slide = self.p.stribeck(speed);
        }
        *mu_slide * (1.0 + self.texture_now[pad])
    }

    /// Whether an element of `pad`, every one stuck, breaks loose: `|spring − k_e a_i| > limit w_i`
    /// for some element (`spring = k_e z + c_e v`, N; `limit = μ_s N`, N).
    #[inline(always)]
    fn breaks_loose(&self, pad: usize, spring: f64, limit: f64) -> bool {
        let (offset, w) = (&self.offset[pad], &self.w);
        // A fixed element count (the default 8, or 4 or 16) unrolls and vectorizes the test.
        match self.n {
            4 => breaks_loose::<4>(offset, w, spring, limit),
            8 => breaks_loose::<8>(offset, w, spring, limit),
            16 => breaks_loose::<16>(offset, w, spring, limit),
            n => offset
                .iter()
                .zip(w)
                .take(n)
                .any(|(o, w)| (spring - o).abs() > limit * w),
        }
    }

    /// Advances by `dt` (s) at time `time` (s, the end of the step) with grip force
    /// `normal_force` (N, each pad) and the arm's motion; returns the ground truth.
    #[inline]
    pub fn step(&mut self, normal_force: f64, dt: f64, time: f64, arm: Arm) -> &SlipReadings {
        let p = &self.p;
        let lifted = if arm.lifted.is_nan() {
            0.0
        } else {
            arm.lifted.clamp(0.0, 1.0)
        };
        // (No call for the common case of no pull: `value` would return 0.)
        let pull = match self.pull {
            PullProfile::None => 0.0,
            _ => self.pull.value(time),
        };
        let load = p.mass * (p.gravity + arm.acceleration) * lifted + pull;
        if !self.disturbed {
            if load == 0.0 {
                // At rest on the table, never loaded: zero spring forces break nothing loose,
                // the object does not move and the readings (all zero) stay as they are.
                return &self.last;
            }
            self.disturbed = true;
        }
        let normal = if normal_force.is_finite() {
            normal_force.max(0.0)
        } else {
            0.0
        };
        let (z, v) = (self.z, self.v);
        let (k_z, spring) = (self.k_e * z, self.k_e * z + self.c_e * v);
        let limit = p.static_friction * normal;
        // A firmly held object (every element of both pads stuck, none breaking loose, the
        // textures up to date): the pads' closed-form sums (type docs) and the object's step.
        if !self.dropped
            && self.last.sliding == [0, 0]
            && self.slid == self.texture_at
            && !self.breaks_loose(0, spring, limit)
            && !self.breaks_loose(1, spring, limit)
        {
            let n = self.n as f64;
            let pad_force = [
                n * spring - self.offset_sum[0],
                n * spring - self.offset_sum[1],
            ];
            return self.advance(load, pad_force, [0, 0], dt);
        }
        let restick = p.restick_velocity;
        let mut pad_force = [0.0; 2];
        let mut sliding = [0u8; 2];
        let speed = v.abs();
        // The Stribeck friction (an `exp`) is only needed when an element slides or breaks
        // loose: computed on first use, so a stuck grip does not pay for it.
        let mut mu_slide = f64::NAN;
        for pad in 0..2 {
            // The texture depends only on the distance slid: recomputed when it has changed.
            if !self.dropped && self.slid[pad] != self.texture_at[pad] {
                self.texture_at[pad] = self.slid[pad];
                // Texture: a fresh relative roughness per asperity slid over, interpolated
                // linearly across the asperity (the friction changes at the rate v/λ, without
                // jumps).
                let pos = self.slid[pad] * self.inv_asperity;
                let a = pos.floor() as i64;
                if a != self.asperity[pad] {
                    self.asperity[pad] = a;
                    self.texture_from[pad] = self.texture[pad];
                    let x: f64 = StandardNormal.sample(&mut self.rng);
                    self.texture[pad] = (p.roughness * x).clamp(-0.9, 0.9);
                }
                let w = pos - pos.floor();
                self.texture_now[pad] =
                    self.texture_from[pad] + (self.texture[pad] - self.texture_from[pad]) * w;
            }
            if self.dropped {
                // Let go: every element's force is 0 and the stuck flags are frozen; only the
                // sliding elements are counted.
                let k = self.stuck[pad][..self.n].iter().filter(|&&s| !s).count();
                sliding[pad] = k as u8;
                if k > 0 {
                    self.slid[pad] += speed * dt;
                }
                continue;
            }
            // Every element of the pad stuck at the start of the step (a firmly held object) and
            // none breaking loose now: the pad's force is the closed-form sum (type docs).
            if self.last.sliding[pad] == 0 && !self.breaks_loose(pad, spring, limit) {
                pad_force[pad] = self.n as f64 * spring - self.offset_sum[pad];
                continue;
            }
            let mut mu_k = f64::NAN;
            let mut any_slid = false;
            for i in 0..self.n {
                let ni = normal * self.w[i];
                let f = if self.stuck[pad][i] {
                    let f = spring - self.offset[pad][i];
                    if f.abs() > limit * self.w[i] {
                        self.stuck[pad][i] = false;
                        let d = if v != 0.0 { v.signum() } else { f.signum() };
                        self.dir[pad][i] = d;
                        if mu_k.is_nan() {
                            mu_k = self.kinetic(&mut mu_slide, speed, pad);
                        }
                        let f = mu_k * ni * d;
                        self.offset[pad][i] = k_z - f;
                        f
                    } else {
                        f
                    }
                } else {
                    let d = self.dir[pad][i];
                    if v * d < restick {
                        // Re-stick with the spring force it has (continuous).
                        self.stuck[pad][i] = true;
                        k_z - self.offset[pad][i]
                    } else {
                        if mu_k.is_nan() {
                            mu_k = self.kinetic(&mut mu_slide, speed, pad);
                        }
                        let f = mu_k * ni * d;
                        self.offset[pad][i] = k_z - f;
                        f
                    }
                };
                if !self.stuck[pad][i] {
                    sliding[pad] += 1;
                    any_slid = true;
                }
                pad_force[pad] += f;
            }
            self.offset_sum[pad] = self.offset[pad][..self.n].iter().sum();
            if any_slid {
                self.slid[pad] += speed * dt;
            }
        }
        self.advance(load, pad_force, sliding, dt)
    }

    /// The object's step under `load` and the pads' forces (N), and the readings.
    #[inline]
    fn advance(
        &mut self,
        load: f64,
        pad_force: [f64; 2],
        sliding: [u8; 2],
        dt: f64,
    ) -> &SlipReadings {
        let total = pad_force[0] + pad_force[1];
        self.v += dt * self.inv_m * (load - total);
        self.z += self.v * dt;
        if !self.dropped && self.z.abs() > self.p.pad_length {
            self.dropped = true;
        }
        let n = self.n as u8;
        self.last = SlipReadings {
            load,
            pad_force,
            displacement: self.z,
            velocity: self.v,
            sliding,
            incipient: sliding[0] > 0 || sliding[1] > 0,
            gross: self.dropped || (sliding[0] == n && sliding[1] == n),
            dropped: self.dropped,
        };
        &self.last
    }
}

/// Whether `|spring − offset_i| > limit w_i` for one of the first `N` elements (the break test
/// of a stuck pad, [`SlipContact::breaks_loose`]).
#[inline(always)]
fn breaks_loose<const N: usize>(
    offset: &[f64; MAX_ELEMENTS],
    w: &[f64; MAX_ELEMENTS],
    spring: f64,
    limit: f64,
) -> bool {
    let mut breaks = false;
    if let (Some(o), Some(w)) = (offset.first_chunk::<N>(), w.first_chunk::<N>()) {
        for i in 0..N {
            breaks |= (spring - o[i]).abs() > limit * w[i];
        }
    }
    breaks
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_sum_to_one_and_fall_to_the_rim() {
        for n in 1..=MAX_ELEMENTS {
            let (w, n) = weights(n);
            let s: f64 = w[..n].iter().sum();
            assert!((s - 1.0).abs() < 1e-12);
            for i in 1..n {
                assert!(w[i] < w[i - 1]);
            }
        }
    }

    #[test]
    fn stuck_object_sits_at_the_static_deflection() {
        // Lifted and held with ample grip: z → W / (2 k_pad) (two pads in parallel).
        let p = SlipParams::default();
        let mut c = SlipContact::new(&p, PullProfile::None, 1).unwrap();
        let arm = Arm {
            lifted: 1.0,
            acceleration: 0.0,
        };
        for k in 0..100_000 {
            c.step(10.0, 2e-5, k as f64 * 2e-5, arm);
        }
        let r = *c.readings();
        let want = p.mass * p.gravity / (2.0 * p.pad_stiffness);
        assert!((r.displacement - want).abs() < 1e-3 * want, "{r:?}");
        assert!(!r.incipient && !r.gross);
    }

    #[test]
    fn free_fall_without_grip() {
        // No grip: the object falls freely, z = g t²/2 (semi-implicit Euler: + g dt t/2).
        let p = SlipParams::default();
        let mut c = SlipContact::new(&p, PullProfile::None, 1).unwrap();
        let arm = Arm {
            lifted: 1.0,
            acceleration: 0.0,
        };
        let dt = 2e-5;
        for k in 0..2000 {
            c.step(0.0, dt, k as f64 * dt, arm);
        }
        let t = 2000.0 * dt;
        let want = 0.5 * p.gravity * t * t + 0.5 * p.gravity * dt * t;
        let r = c.readings();
        assert!((r.displacement - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(r.gross);
    }

    #[test]
    fn slides_at_kinetic_friction_when_overloaded() {
        // Grip N, load far above 2 μ_s N, no texture: after the Stribeck transient the
        // acceleration is (W − 2 μ_k N)/m.
        let p = SlipParams {
            roughness: 0.0,
            ..SlipParams::default()
        };
        let pull = PullProfile::Ramp {
            start: 0.0,
            rate: 1e4,
            peak: 5.0,
        };
        let mut c = SlipContact::new(&p, pull, 1).unwrap();
        let dt = 2e-5;
        let normal = 2.0;
        let mut v_prev = 0.0;
        let mut acc = 0.0;
        for k in 0..1000 {
            let r = c.step(normal, dt, k as f64 * dt, Arm::default());
            acc = (r.velocity - v_prev) / dt;
            v_prev = r.velocity;
        }
        let want = (5.0 - 2.0 * p.kinetic_friction * normal) / p.mass;
        assert!((acc - want).abs() < 1e-3 * want, "{acc} vs {want}");
        assert!(c.readings().gross);
    }

    #[test]
    fn incipient_slip_precedes_gross_slip_at_the_predicted_loads() {
        // A slow pull: the rim starts sliding near the incipient capacity, everything slides at
        // the holding capacity 2 μ_s N. (A high Stribeck velocity keeps the friction of the
        // sliding rim at μ_s: with the default 2 mm/s the creeping rim weakens and gross slip
        // comes earlier, a rate effect.)
        let p = SlipParams {
            roughness: 0.0,
            stribeck_velocity: 0.5,
            ..SlipParams::default()
        };
        let normal = 3.0;
        let pull = PullProfile::Ramp {
            start: 0.0,
            rate: 2.0,
            peak: 100.0,
        };
        let mut c = SlipContact::new(&p, pull, 1).unwrap();
        let dt = 2e-5;
        let (mut first, mut gross) = (None, None);
        for k in 0..200_000 {
            let r = *c.step(normal, dt, k as f64 * dt, Arm::default());
            if r.incipient && first.is_none() {
                first = Some(r.load);
            }
            if r.gross && gross.is_none() {
                gross = Some(r.load);
                break;
            }
        }
        let (first, gross) = (first.unwrap(), gross.unwrap());
        let want_first = p.incipient_capacity(normal);
        let want_gross = p.holding_capacity(normal);
        assert!(
            (first - want_first).abs() < 0.01 * want_first,
            "{first} vs {want_first}"
        );
        assert!(
            (gross - want_gross).abs() < 0.02 * want_gross,
            "{gross} vs {want_gross}"
        );
        assert!(first < gross);
    }

    #[test]
    fn bad_parameters_name_the_field() {
        let e = SlipParams {
            mass: -0.1,
            ..SlipParams::default()
        }
        .validate("slip")
        .unwrap_err()
        .to_string();
        assert!(e.contains("slip.mass") && e.contains("-0.1"), "{e}");
        let e = SlipParams {
            kinetic_friction: 0.9,
            static_friction: 0.5,
            ..SlipParams::default()
        }
        .validate("slip")
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("slip.kinetic_friction") && e.contains("static"),
            "{e}"
        );
    }

    #[test]
    fn apparatus_files_without_the_section_still_load_and_unknown_keys_are_refused() {
        use crate::Apparatus;
        let full = Apparatus::rhino_xr1().to_toml_string();
        let cut = full.find("[slip]").unwrap();
        let old = &full[..cut];
        assert!(!old.contains("[shear]"));
        assert_eq!(
            Apparatus::from_toml_str(old).unwrap(),
            Apparatus::rhino_xr1()
        );
        let bad = full.replace("[slip]\n", "[slip]\nfriction = 0.5\n");
        let e = Apparatus::from_toml_str(&bad).unwrap_err().to_string();
        assert!(e.contains("friction"), "{e}");
        let neg = full.replace("mass = 0.1\n", "mass = -0.1\n");
        let e = Apparatus::from_toml_str(&neg).unwrap_err().to_string();
        assert!(e.contains("slip.mass"), "{e}");
    }

    #[test]
    fn csv_pull_profiles() {
        let p = PullProfile::from_csv_str("time,force\n0,0\n1,2\n# c\n2,2\n").unwrap();
        assert_eq!(p.value(0.5), 1.0);
        assert_eq!(p.value(5.0), 2.0);
        let e = PullProfile::from_csv_str("0,0\n1,NaN\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && e.contains("pull.force"), "{e}");
        let e = PullProfile::from_csv_str("0,0\n1,1\n0.5,1\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 3") && e.contains("pull.time") && e.contains("backwards"),
            "{e}"
        );
        let e = PullProfile::from_csv_str("0,0\nx,1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("pull.time"), "{e}");
        let t = PullProfile::Table {
            time: vec![0.0, 1.0],
            force: vec![0.0, f64::NAN],
        };
        assert!(t.validate().unwrap_err().to_string().contains("pull.force"));
        assert!(PullProfile::named("wobble").is_err());
    }
}
