//! Where the answer lies in the box, and what binds when there is none (issue 11 item 7): an
//! optimum on an edge of the search box says which edge; an infeasible problem names the
//! constraint that binds and where the least-violating point is. Each claim is checked against
//! a brute-force grid over the same box that shares only the point evaluation with the search.

use piezogrip_tune::*;
use rayon::prelude::*;

/// Every point of an `nk` × `nl` grid over the box (endpoints included), evaluated.
fn grid(p: &Problem, nk: usize, nl: usize) -> Vec<Metrics> {
    let (k0, k1) = p.bounds.gain;
    let (l0, l1) = p.bounds.rate_gain;
    let pts: Vec<(f64, f64)> = (0..nk)
        .flat_map(|i| {
            (0..nl).map(move |j| {
                (
                    k0 + (k1 - k0) * i as f64 / (nk - 1) as f64,
                    l0 + (l1 - l0) * j as f64 / (nl - 1) as f64,
                )
            })
        })
        .collect();
    pts.par_iter().map(|&(k, l)| evaluate(p, k, l)).collect()
}

/// The thesis's problem (fastest rise, zero overshoot) in a box whose upper K, 600, is below
/// the optimum of the thesis's box (K = 1200 there): the brute-force grid's best feasible point
/// has K = max and an ℓ inside the box (at K = 600 the proportional loop overshoots, so the
/// optimum is on the overshoot edge in ℓ), and so must the search's, which says "on the edge
/// K = max".
#[test]
fn an_optimum_on_the_k_max_edge_says_so() {
    let p = Problem {
        bounds: GainBox {
            gain: (50.0, 600.0),
            rate_gain: (0.0, 80.0),
        },
        ..Problem::thesis()
    };
    let pts = grid(&p, 23, 161);
    let best = pts
        .iter()
        .filter(|m| m.feasible(&p))
        .min_by(|a, b| a.rise_time.total_cmp(&b.rise_time))
        .expect("a feasible grid point");
    assert_eq!(
        best.gain, 600.0,
        "the grid's optimum is not on K = max: {best:?}"
    );
    assert!(best.rate_gain > 0.0 && best.rate_gain < 80.0, "{best:?}");
    // And the optimum of a wider box is beyond it: the thesis box's answer has K > 600 (there,
    // too, on K = max = 1200: the rise time keeps falling with K along the overshoot edge).
    let wide = tune_linear(&Problem::thesis()).unwrap();
    assert!(wide.best.gain > 600.0, "{:?}", wide.best);
    assert_eq!(
        wide.edges.contains(&BoxEdge::GainMax),
        wide.best.gain == 1200.0
    );

    let o = tune_linear(&p).unwrap();
    assert_eq!(o.edges, vec![BoxEdge::GainMax], "{:?}", o.best);
    assert_eq!(describe_edges(&o.edges), "on the edge K = max");
    // No worse than the grid's best (the search refines between grid points).
    assert!(
        o.best.rise_time <= best.rise_time * 1.0001,
        "{} vs {}",
        o.best.rise_time,
        best.rise_time
    );
}

/// A phase margin of 175° is out of reach in the thesis's box while zero overshoot is met at
/// many points (both seen on the grid): phase_margin binds alone, and its nearest point lies
/// where the grid's largest phase margin is.
#[test]
fn an_infeasible_problem_names_the_binding_constraint() {
    let p = Problem {
        constraints: vec![
            Constraint::MaxOvershoot(0.0),
            Constraint::MinPhaseMargin(175.0),
        ],
        ..Problem::thesis()
    };
    let pts = grid(&p, 24, 41);
    let pm = |m: &Metrics| m.phase_margin.unwrap_or(f64::NAN);
    let grid_best_pm = pts
        .iter()
        .filter(|m| pm(m).is_finite())
        .max_by(|a, b| pm(a).total_cmp(&pm(b)))
        .unwrap();
    assert!(pm(grid_best_pm) < 175.0, "{grid_best_pm:?}");
    let overshoot_met = pts
        .iter()
        .filter(|m| Constraint::MaxOvershoot(0.0).satisfied(m))
        .count();
    assert!(overshoot_met > 0);

    let Err(e) = tune_linear(&p) else {
        panic!("expected infeasible");
    };
    let text = e.to_string();
    let Error::Infeasible {
        binding,
        closest,
        closest_edges,
        ..
    } = e
    else {
        panic!("expected Infeasible, got {e:?}");
    };
    assert_eq!(binding[0].name, "phase_margin", "{binding:?}");
    assert!(!binding[0].met_alone);
    assert!(binding[0].nearest_value < 175.0);
    // Overshoot, met alone on the grid, is never reported as binding alone.
    assert!(
        binding.iter().all(|b| b.name != "overshoot" || b.met_alone),
        "{binding:?}"
    );
    // The search's nearest point for the phase margin is as good as the grid's to 1 %.
    assert!(
        binding[0].nearest_value >= pm(grid_best_pm) - 0.01 * pm(grid_best_pm).abs(),
        "{} vs grid {}",
        binding[0].nearest_value,
        pm(grid_best_pm)
    );
    // Where the grid's largest phase margin lies on an edge, the nearest point is on it too.
    let grid_edges = p.bounds.edges_at(grid_best_pm.gain, grid_best_pm.rate_gain);
    for edge in &grid_edges {
        assert!(
            binding[0].nearest_edges.contains(edge),
            "grid best on {grid_edges:?}, search's nearest on {:?}",
            binding[0].nearest_edges
        );
    }
    // The closest point is the least violating of those searched, and its edges are reported.
    let total = |m: &Metrics| m.violation(&p);
    let grid_least = pts.iter().map(total).fold(f64::INFINITY, f64::min);
    assert!(
        total(&closest) <= grid_least * 1.01 + 1e-12,
        "{} vs {grid_least}",
        total(&closest)
    );
    assert_eq!(
        closest_edges,
        p.bounds.edges_at(closest.gain, closest.rate_gain)
    );
    assert!(text.contains("phase_margin ≥ 175° binds"), "{text}");
    assert!(text.contains("closest (least violation)"), "{text}");
}

#[test]
fn edges_of_a_point() {
    let b = GainBox {
        gain: (50.0, 1200.0),
        rate_gain: (0.0, 80.0),
    };
    assert!(b.edges_at(300.0, 25.0).is_empty());
    assert_eq!(
        b.edges_at(1200.0, 0.0),
        vec![BoxEdge::GainMax, BoxEdge::RateGainMin]
    );
    assert_eq!(
        describe_edges(&b.edges_at(50.0, 80.0)),
        "on the corner K = min, ℓ = max"
    );
    // A fixed axis has no edges.
    let fixed = GainBox {
        gain: (50.0, 1200.0),
        rate_gain: (0.0, 0.0),
    };
    assert!(fixed.edges_at(300.0, 0.0).is_empty());
}

/// The default box of a gripper: the thesis's for the Rhino XR-1's gains, and the documented
/// scaling of another gripper's (the numbers worked by hand: K 150 → 25..600; ℓ's reference
/// max(10, 150 × 25/300 = 12.5) × 80/25 = 40).
#[test]
fn the_default_box_scales_the_thesis_box_to_the_grippers_gains() {
    assert_eq!(GainBox::default_for(300.0, 25.0), GainBox::thesis());
    let b = GainBox::default_for(150.0, 10.0);
    assert_eq!(b.gain, (25.0, 600.0));
    assert_eq!(b.rate_gain, (0.0, 40.0));
    // A negative ℓ is searched below 0; a bad K gets the thesis's box.
    assert_eq!(GainBox::default_for(300.0, -5.0).rate_gain, (-16.0, 80.0));
    assert_eq!(GainBox::default_for(f64::NAN, 1.0), GainBox::thesis());
}
