//! The search against an exhaustive fine search over the same box (issue 5: the optimum's rise
//! time within 0.5 % of the oracle's, the ℓ = 0 case included), and its error handling.
//!
//! The oracle evaluates every point of a grid over the box, keeps the fastest feasible one, then
//! evaluates every point of a second grid of the same size over the 4 × 4 cells around it (the
//! fine search, at 1/60 of the first grid's spacing). It shares only the point evaluation with
//! the search, not the search itself.

use piezogrip_tune::*;
use rayon::prelude::*;

fn oracle(p: &Problem, nk: usize, nl: usize) -> Metrics {
    let coarse = grid_best(p, p.bounds, nk, nl);
    let (k0, k1) = p.bounds.gain;
    let (l0, l1) = p.bounds.rate_gain;
    let dk = (k1 - k0) / (nk - 1).max(1) as f64;
    let dl = if nl > 1 {
        (l1 - l0) / (nl - 1) as f64
    } else {
        0.0
    };
    let zoom = GainBox {
        gain: (
            (coarse.gain - 2.0 * dk).max(k0),
            (coarse.gain + 2.0 * dk).min(k1),
        ),
        rate_gain: (
            (coarse.rate_gain - 2.0 * dl).max(l0),
            (coarse.rate_gain + 2.0 * dl).min(l1),
        ),
    };
    let fine = grid_best(p, zoom, nk, nl);
    if fine.rise_time < coarse.rise_time {
        fine
    } else {
        coarse
    }
}

fn grid_best(p: &Problem, b: GainBox, nk: usize, nl: usize) -> Metrics {
    let (k0, k1) = b.gain;
    let (l0, l1) = b.rate_gain;
    let pts: Vec<(f64, f64)> = (0..nk)
        .flat_map(|i| {
            (0..nl).map(move |j| {
                let k = k0 + (k1 - k0) * i as f64 / (nk - 1).max(1) as f64;
                let l = if nl == 1 {
                    l0
                } else {
                    l0 + (l1 - l0) * j as f64 / (nl - 1) as f64
                };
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

fn check(p: &Problem, nk: usize, nl: usize) {
    let ours = tune_linear(p).unwrap();
    let grid = oracle(p, nk, nl);
    let rel = (ours.best.rise_time - grid.rise_time) / grid.rise_time;
    assert!(
        rel.abs() <= 0.005,
        "search {} ms at K={} ℓ={} vs oracle {} ms at K={} ℓ={}",
        ours.best.rise_time * 1e3,
        ours.best.gain,
        ours.best.rate_gain,
        grid.rise_time * 1e3,
        grid.gain,
        grid.rate_gain
    );
    assert!(ours.best.feasible(p));
}

#[test]
fn zero_overshoot_pd_matches_the_oracle() {
    check(&Problem::thesis(), 100, 100);
}

#[test]
fn zero_overshoot_proportional_matches_the_oracle() {
    check(&Problem::thesis().proportional_only(), 400, 1);
}

#[test]
fn monotonic_pd_and_proportional_match_the_oracle() {
    let p = Problem {
        constraints: vec![Constraint::MaxOvershoot(0.0), Constraint::Monotonic],
        ..Problem::thesis()
    };
    check(&p, 100, 100);
    check(&p.proportional_only(), 400, 1);
}

#[test]
fn overshoot_allowance_and_figure_23() {
    let p = Problem {
        constraints: vec![Constraint::MaxOvershoot(5.0)],
        kind: piezogrip_thesis::LoopKind::Fig23,
        bounds: GainBox {
            gain: (50.0, 800.0),
            rate_gain: (0.0, 20_000.0),
        },
        ..Problem::thesis()
    };
    check(&p, 100, 100);
}

#[test]
fn bad_boxes_are_rejected_by_name() {
    let mut p = Problem::thesis();
    p.bounds.gain = (1200.0, 50.0);
    assert!(matches!(
        tune_linear(&p),
        Err(Error::Invalid {
            name: "gain.max",
            ..
        })
    ));
    p.bounds.gain = (f64::NAN, 50.0);
    assert!(matches!(tune_linear(&p), Err(Error::NonFinite("gain.min"))));
    p.bounds.gain = (0.0, 50.0);
    assert!(matches!(
        tune_linear(&p),
        Err(Error::Invalid {
            name: "gain.min",
            ..
        })
    ));
    let mut p = Problem::thesis();
    p.constraints = vec![Constraint::MaxOvershoot(-1.0)];
    assert!(matches!(
        tune_linear(&p),
        Err(Error::Invalid {
            name: "max_overshoot",
            ..
        })
    ));
}

#[test]
fn an_impossible_constraint_reports_the_closest_point() {
    // A phase margin of 175° is out of reach for any gain of this loop.
    let p = Problem {
        constraints: vec![
            Constraint::MaxOvershoot(0.0),
            Constraint::MinPhaseMargin(175.0),
        ],
        ..Problem::thesis()
    };
    match tune_linear(&p) {
        Err(Error::Infeasible {
            closest, violated, ..
        }) => {
            assert!(violated.contains(&"phase_margin".to_string()));
            assert!(closest.phase_margin.unwrap() < 175.0);
        }
        other => panic!("expected Infeasible, got {other:?}"),
    }
}

#[test]
fn robust_gains_meet_the_confidence_on_fresh_draws() {
    // Tune for 95 % of ±10 % plants on one seed, then check on another seed's plants: the
    // success rate on fresh draws estimates the true probability (binomial: 200 draws, so a
    // true 95 % shows as ≥ 89 % with probability > 0.999).
    let p = RobustProblem {
        nominal: Problem {
            bounds: GainBox {
                gain: (100.0, 600.0),
                rate_gain: (0.0, 60.0),
            },
            ..Problem::thesis()
        },
        uncertainty: Uncertainty {
            spread: 0.1,
            samples: 200,
            seed: 11,
        },
        confidence: 0.95,
    };
    let o = tune_robust(&p).unwrap();
    assert!(o.success_rate >= 0.95);
    let fresh = sample_plants(
        &p.nominal.plant,
        &Uncertainty {
            seed: 12345,
            ..p.uncertainty
        },
    )
    .unwrap();
    let ok = fresh
        .iter()
        .filter(|g| {
            let q = Problem {
                plant: (*g).clone(),
                ..p.nominal.clone()
            };
            evaluate(&q, o.gain, o.rate_gain).feasible(&q)
        })
        .count();
    assert!(
        ok as f64 / fresh.len() as f64 >= 0.89,
        "{ok}/200 fresh draws"
    );
    // Robustness costs damping: the robust ℓ at that K is above the nominal edge.
    let nominal_edge = tune_linear(&Problem {
        bounds: GainBox {
            gain: (o.gain, o.gain),
            rate_gain: (0.0, 60.0),
        },
        ..p.nominal.clone()
    })
    .unwrap();
    assert!(o.rate_gain >= nominal_edge.best.rate_gain - 1e-6);
}
