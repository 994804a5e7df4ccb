//! The notes of `reproduce` state numbers of the model in use, not of eq. (3).
//!
//! For a plant other than the printed one (`--plant`), every number a note states about the
//! plant — its critical gain, K/Kc at the tests' gains, the zero beside the slow pole — must be
//! that plant's. The critical gain is computed here independently of `lti`, by the Routh–Hurwitz
//! conditions of the quartic characteristic polynomial `d(s) + K n(s)`, and found by bisection.

use piezogrip_lti::parse;
use piezogrip_reproduce::{Options, reproduce};

/// Whether `c4 s⁴ + c3 s³ + c2 s² + c1 s + c0` is Hurwitz (all roots in the open left half-plane):
/// all coefficients positive, `c3 c2 − c4 c1 > 0` and `(c3 c2 − c4 c1) c1 − c3² c0 > 0`.
fn hurwitz4([c4, c3, c2, c1, c0]: [f64; 5]) -> bool {
    let b1 = c3 * c2 - c4 * c1;
    [c4, c3, c2, c1, c0].iter().all(|&c| c > 0.0) && b1 > 0.0 && b1 * c1 - c3 * c3 * c0 > 0.0
}

/// The critical gain of `d + K n` (coefficients highest first, both of length 5), by bisection
/// between a stable `lo` and an unstable `hi`.
fn routh_critical_gain(d: [f64; 5], n: [f64; 5], mut lo: f64, mut hi: f64) -> f64 {
    let at = |k: f64| {
        let mut c = [0.0; 5];
        for i in 0..5 {
            c[i] = d[i] + k * n[i];
        }
        hurwitz4(c)
    };
    assert!(at(lo) && !at(hi), "bracket");
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if at(m) { lo = m } else { hi = m }
    }
    0.5 * (lo + hi)
}

/// `1200 (s + 4) / (s (s + 80)(s + 40)(s + 12))`: d = s⁴ + 132 s³ + 4640 s² + 38400 s,
/// n = 1200 s + 4800.
const OTHER: &str = "1200*(s+4)/(s*(s+80)*(s+40)*(s+12))";
const OTHER_D: [f64; 5] = [1.0, 132.0, 4640.0, 38400.0, 0.0];
const OTHER_N: [f64; 5] = [0.0, 0.0, 0.0, 1200.0, 4800.0];

/// Eq. (3): d = s⁴ + 165 s³ + 7250 s² + 75000 s, n = 830 s + 4316.
const EQ3_D: [f64; 5] = [1.0, 165.0, 7250.0, 75000.0, 0.0];
const EQ3_N: [f64; 5] = [0.0, 0.0, 0.0, 830.0, 4316.0];

fn note(r: &piezogrip_reproduce::Reproduction, id: &str) -> String {
    r.claims
        .iter()
        .find(|c| c.id == id)
        .unwrap_or_else(|| panic!("no claim {id}"))
        .note
        .clone()
}

#[test]
fn another_plant_gets_its_own_numbers() {
    let kc = routh_critical_gain(OTHER_D, OTHER_N, 1.0, 1e5);
    let kc_eq3 = routh_critical_gain(EQ3_D, EQ3_N, 1.0, 1e5);
    let r = reproduce(&Options {
        plant: parse(OTHER).unwrap(),
        ..Options::default()
    })
    .unwrap();
    assert!(
        (r.critical_gain - kc).abs() < 1e-3 * kc,
        "{} vs {kc}",
        r.critical_gain
    );

    let critical = note(&r, "critical_gain");
    assert!(critical.contains(&format!("K = {kc:.1}")), "{critical}");
    assert!(
        critical.contains(&format!("{:.3}×", kc / 500.0)),
        "{critical}"
    );
    assert!(critical.contains("the given 1200"), "{critical}");
    let t1 = note(&r, "test1.p.overshoot");
    assert!(
        t1.contains(&format!("300/{kc:.0} = {:.2}", 300.0 / kc)),
        "{t1}"
    );
    let t2 = note(&r, "test2.p.overshoot");
    assert!(
        t2.contains(&format!("500/{kc:.0} = {:.2}", 500.0 / kc)),
        "{t2}"
    );
    let settling = note(&r, "test1.p.settling");
    assert!(
        settling.is_empty() || settling.contains("plant zero at −4,"),
        "{settling}"
    );

    let all = format!(
        "{}\n{}",
        r.notes.join("\n"),
        r.claims
            .iter()
            .map(|c| c.note.as_str())
            .collect::<Vec<_>>()
            .join("\n")
    );
    assert!(all.contains(&format!("critical gain of {kc:.1}")), "{all}");
    for eq3 in [
        format!("{kc_eq3:.1}"),
        format!("{kc_eq3:.0}"),
        "830".into(),
        "−5.2".into(),
        "printed eq. (3)".into(),
    ] {
        assert!(
            !all.contains(&eq3),
            "eq. (3)'s {eq3} in the notes of another plant:\n{all}"
        );
    }
}

#[test]
fn the_printed_plant_keeps_its_numbers() {
    let kc = routh_critical_gain(EQ3_D, EQ3_N, 1.0, 1e5);
    let r = reproduce(&Options::default()).unwrap();
    assert!((r.critical_gain - kc).abs() < 1e-3 * kc);
    let critical = note(&r, "critical_gain");
    assert!(critical.contains(&format!("K = {kc:.1}")), "{critical}");
    assert!(critical.contains("the printed 830"), "{critical}");
    assert!(note(&r, "test1.p.settling").contains("plant zero at −5.2,"));
    assert!(
        r.notes
            .iter()
            .any(|n| n.contains(&format!("eq. (3) has a critical gain of {kc:.1}")))
    );
}
