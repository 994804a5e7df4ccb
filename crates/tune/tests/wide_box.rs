//! Issue 16: the tuner got worse as the box widened (`--gain 1:1e6` returned K = 15,428 with a
//! 21.9 ms rise although K = 4,380 with 15.0 ms lies inside; `1:1e308` returned K = 1 with a 38 s
//! rise). The search must not depend on the box's width: checked against a brute-force search
//! (every point of a log-spaced grid, sharing only the point evaluation with the search).

use piezogrip_tune::*;
use rayon::prelude::*;

fn brute_force(p: &Problem, nk: usize, nl: usize) -> Metrics {
    let (k0, k1) = p.bounds.gain;
    let (l0, l1) = p.bounds.rate_gain;
    let pts: Vec<(f64, f64)> = (0..nk)
        .flat_map(|i| {
            (0..nl).map(move |j| {
                let k = (k0.ln() + (k1.ln() - k0.ln()) * i as f64 / (nk - 1) as f64).exp();
                let l = l0 + (l1 - l0) * j as f64 / (nl - 1) as f64;
                (k, l)
            })
        })
        .collect();
    pts.par_iter()
        .map(|&(k, l)| evaluate(p, k, l))
        .filter(|m| m.feasible(p))
        .min_by(|a, b| a.rise_time.total_cmp(&b.rise_time))
        .expect("some grid point is feasible")
}

fn with_box(gain: (f64, f64)) -> Problem {
    let mut p = Problem::thesis();
    p.bounds.gain = gain;
    p
}

#[test]
fn wide_box_finds_what_brute_force_finds() {
    let p = with_box((1.0, 1e6));
    let oracle = brute_force(&p, 240, 17);
    let got = tune_linear(&p).unwrap().best;
    assert!(got.feasible(&p));
    assert!(
        got.rise_time <= oracle.rise_time * 1.005,
        "search: K = {} ℓ = {} rise {} s; brute force: K = {} ℓ = {} rise {} s",
        got.gain,
        got.rate_gain,
        got.rise_time,
        oracle.gain,
        oracle.rate_gain,
        oracle.rise_time
    );
}

#[test]
fn extreme_box_is_answered_as_well_or_refused() {
    let narrow = tune_linear(&with_box((1.0, 1e6))).unwrap().best;
    // 1e308 itself is beyond the accepted magnitude: refused with the range.
    let e = tune_linear(&with_box((1.0, 1e308)))
        .unwrap_err()
        .to_string();
    assert!(e.contains("1e300"), "{e}");
    match tune_linear(&with_box((1.0, 1e300))) {
        Ok(o) => assert!(
            o.best.rise_time <= narrow.rise_time * 1.005,
            "1..1e300: K = {} rise {} s vs 1..1e6: K = {} rise {} s",
            o.best.gain,
            o.best.rise_time,
            narrow.gain,
            narrow.rise_time
        ),
        Err(Error::Unresolved { .. }) => {}
        Err(e) => panic!("unexpected error {e}"),
    }
}

#[test]
fn subnormal_box_is_an_error_not_a_hang() {
    // `tune --gain 1e-320:1e-310` hung in the balancing loop.
    assert!(tune_linear(&with_box((1e-320, 1e-310))).is_err());
}
