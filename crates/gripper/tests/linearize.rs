//! `linearize` on the simulator against models known independently of the fit.
//!
//! The default gripper's linear parts are built to give eq. (3) (`plant`'s module docs: the
//! input network's 100 rad/s lag, the motor's 50 rad/s pole, the integrator, the Zener object's
//! zero and pole, 22 mV/N at the adder), so its small-signal tests must give back the thesis's
//! printed G(s) — compared through the thesis crate's eq. (3), in the frequency response over
//! the band the linearisation claims — and R(s)'s slope must be eq. (4)'s 1e6/1.8e9 s.
//! A second apparatus changes two linear parts whose effect on G(s) and R(s) is known in
//! closed form from that factor table: the input lag (100 → 250 rad/s) and the gauge factor
//! (×1.5, which scales G by 1.5 and R by 1/1.5).

use piezogrip_gripper::linearize::{Linearization, Options, Parts, linearize};
use piezogrip_lti::TransferFunction;
use piezogrip_plant::Apparatus;

/// Magnitude (relative) and phase (degrees) tolerance of the frequency-response comparison over
/// the claimed band. Why not tighter: the apparatus's linear parts also hold fast poles that
/// eq. (3)'s form leaves out — the gauge's 1 kHz low-pass (6283 rad/s) and the armature
/// (≈ 5000 rad/s) — which alone put 2.5° + 2.0° of phase lag at 220 rad/s; a 4-pole fit can only
/// absorb them by moving its fastest pole.
const MAG_TOL: f64 = 0.05;
const PHASE_TOL_DEG: f64 = 4.0;

/// The largest relative magnitude error and phase error (degrees) of `got` against `want` on
/// 50 log-spaced frequencies across the linearisation's validity band.
fn response_error(l: &Linearization, want: &TransferFunction) -> (f64, f64) {
    let got = piezogrip_lti::parse(&l.plant).unwrap();
    let (mut mag, mut phase) = (0.0f64, 0.0f64);
    for i in 0..50 {
        let w = l.valid_from * (l.valid_to / l.valid_from).powf(i as f64 / 49.0);
        let (g, h) = (got.freq_response(w), want.freq_response(w));
        mag = mag.max((g.norm() / h.norm() - 1.0).abs());
        phase = phase.max((g / h).arg().to_degrees().abs());
    }
    (mag, phase)
}

fn linear(a: &Apparatus) -> Linearization {
    linearize(
        a,
        &Options {
            parts: Parts::Linear,
            ..Options::default()
        },
    )
    .unwrap()
}

#[test]
fn default_gripper_gives_back_eq3_and_eq4() {
    let l = linear(&Apparatus::rhino_xr1());
    assert!(l.valid_from < 25.0 && l.valid_to > 80.0, "{l:?}");
    let (mag, phase) = response_error(&l, &piezogrip_thesis::plant());
    assert!(
        mag < MAG_TOL && phase < PHASE_TOL_DEG,
        "|ΔG|/|G| {mag}, Δφ {phase}°: {l:?}"
    );
    // R(s): eq. (4)'s low-frequency slope 1e6/1.8e9 s, to 1 %.
    let kr = 1e6 / 1.8e9;
    assert!(
        (l.rate_slope[0] / kr - 1.0).abs() < 0.01,
        "{:?}",
        l.rate_slope
    );
    // The ramp slope of G (its gain times zeros over poles) is eq. (3)'s 830·5.2/(15·50·100),
    // to 0.5 %: the low-frequency end is what the long record pins down best.
    let ramp =
        |k: f64, z: &[f64], p: &[f64]| k * z.iter().product::<f64>() / p.iter().product::<f64>();
    let got = ramp(
        l.plant_gain[0],
        &l.plant_zeros.iter().map(|z| z[0]).collect::<Vec<_>>(),
        &l.plant_poles.iter().map(|p| p[0]).collect::<Vec<_>>(),
    );
    let want = ramp(830.0, &[5.2], &[15.0, 50.0, 100.0]);
    assert!((got / want - 1.0).abs() < 0.005, "{got} vs {want}");
    // Standard errors are reported for every parameter.
    assert!(l.plant_gain[1].is_finite() && l.plant_gain[1] > 0.0);
    assert!(l.plant_poles.iter().all(|p| p[1].is_finite()));
}

#[test]
fn second_apparatus_with_known_linear_parts() {
    let mut a = Apparatus::rhino_xr1();
    a.power.input_time_constant = 0.004;
    a.gauge.sensitivity *= 1.5;
    let l = linear(&a);
    // eq. (3) with 100/(s+100) replaced by 250/(s+250), times 1.5.
    let want = piezogrip_lti::parse("1.5*830*(s+5.2)/(s*(s+250)*(s+50)*(s+15))*2.5").unwrap();
    let (mag, phase) = response_error(&l, &want);
    assert!(
        mag < MAG_TOL && phase < PHASE_TOL_DEG,
        "|ΔG|/|G| {mag}, Δφ {phase}°: {l:?}"
    );
    let kr = 1e6 / 1.8e9 / 1.5;
    assert!(
        (l.rate_slope[0] / kr - 1.0).abs() < 0.01,
        "{:?}",
        l.rate_slope
    );
}

/// On the full apparatus at 2.7 N the stiffening contact (`object.stiffening`, 0.6 /N) makes the
/// local gain larger than eq. (3)'s, which is the small-force limit: the ramp slope must exceed
/// eq. (3)'s by at least the stiffening factor at the operating force, 1 + 0.6·2.7 = 2.62, and
/// the fit must say it is a fit of a nonlinear record (nrmse above the linear one's).
#[test]
fn full_apparatus_shows_the_nonlinearity() {
    let l = linearize(&Apparatus::rhino_xr1(), &Options::default()).unwrap();
    let ramp = l.plant_gain[0] * l.plant_zeros.iter().map(|z| z[0]).product::<f64>()
        / l.plant_poles.iter().map(|p| p[0]).product::<f64>();
    let eq3 = 830.0 * 5.2 / (15.0 * 50.0 * 100.0);
    assert!(ramp > 2.62 * eq3, "{ramp} vs eq. (3)'s {eq3}");
    assert!(l.amplitude > 3.0, "{}", l.amplitude);
    let lin = linear(&Apparatus::rhino_xr1());
    assert!(
        l.nrmse[0] > 10.0 * lin.nrmse[0],
        "{:?} vs {:?}",
        l.nrmse,
        lin.nrmse
    );
}

#[test]
fn bad_options_are_refused() {
    let a = Apparatus::rhino_xr1();
    for o in [
        Options {
            force: -1.0,
            ..Options::default()
        },
        Options {
            force: 30.0,
            ..Options::default()
        },
        Options {
            duration: 0.0,
            ..Options::default()
        },
        Options {
            amplitude: Some(f64::NAN),
            ..Options::default()
        },
    ] {
        assert!(linearize(&a, &o).is_err(), "{o:?}");
    }
    // A step inside the continuous amplifier's dead zone (brush film 1.9 V, §3.1's 2 V) does not
    // move the force: said so, not fitted.
    let a = a.with_power_stage(piezogrip_plant::PowerStageKind::Linear);
    let e = linearize(
        &a,
        &Options {
            amplitude: Some(0.5),
            ..Options::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("dead zone"), "{e}");
}
