//! The report for a gripper that is not the thesis's (issue 11 item 6): the title and the
//! introduction name it, and what cannot be computed for it — a loop unstable at every gain of
//! the tuner's box, a tuning box with no gains that meet the constraints — is shown with its
//! reason while the rest of the report is produced.
//!
//! Unstable: G(s) = 10⁵ / (s (s + 1)(s + 2)) in the Figure 1 loop has the characteristic
//! polynomial s³ + 3 s² + 2 s + 10⁵ K (ℓ = 0; the rate term adds a zero far away): Routh's
//! condition 3·2 > 10⁵ K fails for every K > 6·10⁻⁵, so every gain of the box (K ≥ 50) is
//! unstable and no tune has a feasible point.

use piezogrip_lti::parse;
use piezogrip_report::{FigureOptions, document};

fn options(plant: &str, name: &str) -> FigureOptions {
    FigureOptions {
        plant: parse(plant).unwrap(),
        sweep_points: 6,
        robust_samples: 20,
        apparatus: None,
        gripper: Some(name.into()),
        ..FigureOptions::default()
    }
}

/// The rows of the tuning table, as the cells' text.
fn tuning_rows(html: &str) -> Vec<String> {
    let at = html.find("Tuned gains on the").expect("the tuning table");
    let table = &html[at..at + html[at..].find("</table>").unwrap()];
    table
        .split("<tr>")
        .skip(2)
        .map(|r| r.replace("</td>", " ").replace("<td>", ""))
        .collect()
}

#[test]
fn an_unstable_gripper_gets_its_report_with_the_reasons() {
    let name = "Unstable test gripper U-1";
    let html = document(&options("1e5/(s*(s+1)*(s+2))", name), &|_, _| {}).unwrap();
    assert!(html.contains(&format!("piezogrip — {name}")), "no title");
    assert!(!html.contains("the PVDF rate-feedback gripper thesis, recomputed"));
    let rows = tuning_rows(&html);
    assert_eq!(rows.len(), 4, "{rows:?}");
    for r in &rows {
        assert!(r.contains("not available: "), "{r}");
        // The reason is said, not only that there is none.
        let reason = &r[r.find("not available: ").unwrap() + 15..];
        assert!(reason.trim().len() > 20, "{r}");
    }
    // The models section is still produced, with this plant.
    assert!(
        html.contains("s*(s+1)*(s+2)") || html.contains("G(s) ="),
        "no models section"
    );
    // The comparison section says it is one (or why it is not available).
    assert!(
        html.contains("Comparison with the thesis, claim by claim"),
        "no comparison section"
    );
}

#[test]
fn the_issues_plant_gets_every_section_and_names_what_is_infeasible() {
    // Issue 11's user: `report --plant` used to abort with "no gains in the box meet the
    // constraints" and leave an empty folder.
    let name = "Bench gripper B-2";
    let html = document(
        &options("1200*(s+4)/(s*(s+80)*(s+40)*(s+12))", name),
        &|_, _| {},
    )
    .unwrap();
    assert!(html.contains(&format!("piezogrip — {name}")));
    for title in [
        "Models",
        "Comparison with the thesis, claim by claim",
        "Tuning",
    ] {
        assert!(html.contains(title), "no {title} section");
    }
    for r in tuning_rows(&html) {
        // Each row is either a tuned point with its numbers or says why there is none.
        assert!(
            r.contains("not available: ") || r.contains(" ms"),
            "a row neither tuned nor explained: {r}"
        );
    }
}

/// A gripper unlike the thesis's in apparatus and gains (stiffer object, more backlash, another
/// gauge amplifier, K = 150, ℓ = 10): the report's captions and notes carry its values, and none
/// of the thesis's fixed text about its own gripper. The expected values are computed here from
/// the inputs (the edited fields, the sim's grasp defaults), not read from the report.
#[test]
fn a_gripper_with_its_own_apparatus_gets_its_own_numbers() {
    use piezogrip_plant::Apparatus;
    let mut app = Apparatus::rhino_xr1();
    app.name = "Bench gripper B2 (stiff pad)".into();
    app.object.stiffness *= 3.0;
    app.object.relaxing_stiffness *= 3.0;
    app.gearbox.backlash = 0.4;
    app.electronics.offset_gain = 0.75;
    let name = "Bench gripper B2";
    let opts = FigureOptions {
        plant: parse("1200*(s+4)/(s*(s+80)*(s+40)*(s+12))").unwrap(),
        sweep_points: 6,
        robust_samples: 20,
        apparatus: Some(app.clone()),
        gripper: Some(name.into()),
        gains: piezogrip_thesis::Gains {
            gain: 150.0,
            rate_gain: 10.0,
        },
        ..FigureOptions::default()
    };
    let html = document(&opts, &|_, _| {}).unwrap();
    // The gripper's own values.
    let adder_mv = app.gauge.sensitivity * 0.75 * 1e3;
    let gap_mm = piezogrip_sim::sil::GraspOptions::default().gap * 1e3;
    for want in [
        format!("Loop signals are volts at the adder ({adder_mv:.1} mV/N on this apparatus)"),
        "The grasp sequencer (K = 150, ℓ = 10) ran".to_string(),
        format!("from {gap_mm} mm open"),
        "Force step against sample rate (K = 150, ℓ = 10)".to_string(),
        // The tuning box is the gripper's (tune --gripper's): the thesis's 50..1200, 0..80
        // scaled from K = 300, ℓ = 25 to K = 150, ℓ = 10 by the documented rule — 25..600, and ℓ
        // to 3.2 × max(10, 150/12 = 12.5) = 40.
        "K ∈ 25..600, ℓ ∈ 0..40".to_string(),
        // The impact test at the gripper's gains.
        "K = 150, ℓ = 10".to_string(),
        format!("on {}, one trace per object stiffness", app.name),
        // The accuracy runs on the virtual device's setup, and says these are not the file's.
        "These are not the [controller] gains of this gripper (K = 150, ℓ = 10)".to_string(),
    ] {
        assert!(html.contains(&want), "missing {want:?}");
    }
    // None of the thesis's fixed text about its own gripper in the captions and notes (the
    // claim tables' "(thesis: …)" cells stay: they are the labelled comparison).
    for literal in [
        "(thesis: ≈",
        "(thesis: 90 ms",
        "thesis plateau",
        "(22 mV/N)",
        "the thesis's K = 300, ℓ = 25 law",
        "eq. (4): 42,426",
        "eq. (4), the thesis's film model",
        "on the default gripper",
        "1 s settle",
    ] {
        assert!(
            !html.contains(literal),
            "thesis literal {literal:?} in the report"
        );
    }
}

/// The same captions on the thesis's own apparatus carry its comparison, computed from
/// crates/thesis's constants (§3.1's 2 V dead zone, Fig. 28's 90 ms and 2 s).
#[test]
fn the_thesis_gripper_keeps_its_comparison_notes() {
    let app = piezogrip_plant::Apparatus::rhino_xr1();
    let figs = piezogrip_report::apparatus::dc_response(&app).unwrap();
    assert!(
        figs[0]
            .caption
            .contains("(thesis: ≈ 2 V with the continuous amplifier"),
        "{}",
        figs[0].caption
    );
    let fig = piezogrip_report::apparatus::open_loop(&app).unwrap();
    assert!(fig.caption.contains("the thesis reads the plateau"));
    let mut other = app.clone();
    other.gearbox.backlash = 0.4;
    let figs = piezogrip_report::apparatus::dc_response(&other).unwrap();
    assert!(!figs[0].caption.contains("thesis"), "{}", figs[0].caption);
}
