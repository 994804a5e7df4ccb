//! Figures and the report for plants other than eq. (3) (`--plant`).
//!
//! Captions state that plant's numbers — checked against values computed here without `lti`:
//! the critical gain by the Routh–Hurwitz conditions of the quartic characteristic polynomial,
//! the gain margin at Test 1's K as `20 log10(Kc / K)`, and eq. (2)'s exponential component by
//! hand — and a figure that cannot be computed for a plant (eq. (2) needs an integrator and a
//! real pole) comes back as not available with its reason while the others are produced.

use piezogrip_lti::parse;
use piezogrip_report::{FigureOptions, document, figure_set};

fn options(plant: &str) -> FigureOptions {
    FigureOptions {
        plant: parse(plant).unwrap(),
        sweep_points: 6,
        robust_samples: 20,
        apparatus: None,
        ..FigureOptions::default()
    }
}

/// Whether `c4 s⁴ + … + c0` is Hurwitz: all coefficients positive, `c3 c2 − c4 c1 > 0` and
/// `(c3 c2 − c4 c1) c1 − c3² c0 > 0`.
fn hurwitz4([c4, c3, c2, c1, c0]: [f64; 5]) -> bool {
    let b1 = c3 * c2 - c4 * c1;
    [c4, c3, c2, c1, c0].iter().all(|&c| c > 0.0) && b1 > 0.0 && b1 * c1 - c3 * c3 * c0 > 0.0
}

/// The critical gain of `d + K n` by bisection.
fn routh_critical_gain(d: [f64; 5], n: [f64; 5]) -> f64 {
    let at = |k: f64| hurwitz4(core::array::from_fn(|i| d[i] + k * n[i]));
    let (mut lo, mut hi) = (1.0, 1e5);
    assert!(at(lo) && !at(hi));
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if at(m) { lo = m } else { hi = m }
    }
    0.5 * (lo + hi)
}

fn caption(set: &piezogrip_report::FigureSet, name: &str) -> String {
    set.figures
        .iter()
        .find(|f| f.name == name)
        .unwrap_or_else(|| panic!("no {name}"))
        .caption
        .clone()
}

#[test]
fn captions_carry_the_plant_in_use() {
    // 1200 (s + 4) / (s (s + 80)(s + 40)(s + 12)): d = s⁴ + 132 s³ + 4640 s² + 38400 s,
    // n = 1200 s + 4800.
    let kc = routh_critical_gain(
        [1.0, 132.0, 4640.0, 38400.0, 0.0],
        [0.0, 0.0, 0.0, 1200.0, 4800.0],
    );
    let set = figure_set(&options("1200*(s+4)/(s*(s+80)*(s+40)*(s+12))"), &|_, _| {}).unwrap();
    let bode = caption(&set, "bode");
    assert!(
        bode.contains(&format!("{:.1} dB", 20.0 * (kc / 300.0).log10())),
        "{bode}"
    );
    assert!(bode.contains(&format!("K = {kc:.0} is critical")), "{bode}");
    let locus = caption(&set, "fig26");
    assert!(
        locus.contains(&format!("right half-plane at K = {kc:.0}")),
        "{locus}"
    );
    // Eq. (2) by hand: the integrator and the pole at −12 with the velocity gain
    // 1200·4/(80·40·12) = 0.125 held: G₂ = 0.375 (s + 4)/(s (s + 12)); its exponential term
    // B/(s + 12) has B = 0.375·(−8)/(−12) = 0.25, and carries 7 V·B/12 = 146 mV.
    let fig19 = caption(&set, "fig19");
    assert!(fig19.contains("first 146 mV"), "{fig19}");
    for c in [bode, locus] {
        assert!(
            !c.contains("1192") && !c.contains("12.0 dB"),
            "eq. (3)'s numbers: {c}"
        );
    }
    assert!(set.unavailable.is_empty(), "{:?}", set.unavailable);
}

#[test]
fn the_printed_plant_keeps_its_numbers() {
    let kc = routh_critical_gain(
        [1.0, 165.0, 7250.0, 75000.0, 0.0],
        [0.0, 0.0, 0.0, 830.0, 4316.0],
    );
    let set = figure_set(&options(piezogrip_thesis::PLANT_EXPR), &|_, _| {}).unwrap();
    let bode = caption(&set, "bode");
    assert!(bode.contains(&format!("K = {kc:.0} is critical")), "{bode}");
    assert!(
        bode.contains(&format!("{:.1} dB", 20.0 * (kc / 300.0).log10())),
        "{bode}"
    );
}

#[test]
fn a_figure_that_cannot_be_computed_is_not_available_and_the_rest_are_drawn() {
    for plant in ["1/(s-1)", "1e-300/(s+1)"] {
        let set = figure_set(&options(plant), &|_, _| {}).unwrap();
        let fig19 = set
            .unavailable
            .iter()
            .find(|u| u.name == "fig19")
            .unwrap_or_else(|| {
                panic!(
                    "{plant}: fig19 should be unavailable: {:?}",
                    set.unavailable
                )
            });
        assert!(
            fig19.reason.contains("1 pole(s)"),
            "{plant}: {}",
            fig19.reason
        );
        assert!(fig19.to_string().contains("not available"));
        let names: Vec<&str> = set.figures.iter().map(|f| f.name.as_str()).collect();
        for want in ["fig20", "fig22"] {
            assert!(
                names.contains(&want),
                "{plant}: {want} missing from {names:?}"
            );
        }
        // Each figure is either drawn or reported, never both or neither.
        for u in &set.unavailable {
            assert!(!names.contains(&u.name.as_str()), "{plant}: {u}");
        }
        assert_eq!(
            names.len() + set.unavailable.len(),
            10,
            "{plant}: {names:?} {:?}",
            set.unavailable
        );
    }
}

#[test]
fn the_report_says_what_is_not_available() {
    let html = document(&options("1e-300/(s+1)"), &|_, _| {}).unwrap();
    assert!(
        html.contains("fig19 (§3.1): not available"),
        "report lacks the reason"
    );
    assert!(html.contains("<figure id=\"fig22\">"));
}
