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
