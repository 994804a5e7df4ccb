//! `piezogrip reproduce`.

use crate::args::ReproduceArgs;
use crate::error::{Result, failure, usage_msg};
use crate::output::{Format, Sink, json, table};
use piezogrip_reproduce::{Options, Reproduction, reproduce};
use piezogrip_thesis::Claim;

pub fn run(a: ReproduceArgs) -> Result<()> {
    let (plant, rate_sensor) = a.models.models()?;
    let r = reproduce(&Options {
        plant,
        rate_sensor,
        calibrate: a.calibrate,
    })
    .map_err(failure("reproduction failed"))?;
    let text = match a.output.format {
        Format::Json => json(&r)?,
        Format::Text => render(&r),
        Format::Csv => csv_claims(&r.claims),
    };
    if a.output.format == Format::Csv && a.output.out.is_none() && text.is_empty() {
        return Err(usage_msg("nothing to write"));
    }
    Sink::new(a.output.out, a.output.force).emit(&text)
}

/// The claims as CSV.
pub fn csv_claims(claims: &[Claim]) -> String {
    let esc = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
    let mut out = String::from("id,source,quantity,thesis,model,verdict,note\n");
    for c in claims {
        out.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            c.id,
            esc(&c.source),
            esc(&c.quantity),
            esc(&c.thesis.display()),
            esc(&c.model.display()),
            c.verdict.label(),
            esc(&c.note)
        ));
    }
    out
}

/// The claims as an aligned text table with numbered notes.
pub fn claims_table(claims: &[Claim]) -> String {
    let rows: Vec<Vec<String>> = claims
        .iter()
        .enumerate()
        .map(|(i, c)| {
            vec![
                format!("{}", i + 1),
                c.source.clone(),
                c.quantity.clone(),
                c.thesis.display(),
                c.model.display(),
                c.verdict.label().to_string(),
            ]
        })
        .collect();
    let mut out = table(
        &["#", "Source", "Claim", "Thesis", "Model", "Verdict"],
        &rows,
    );
    out.push_str("\nNotes\n");
    for (i, c) in claims.iter().enumerate() {
        if !c.note.is_empty() {
            out.push_str(&wrap(&format!("{:>3}. {}", i + 1, c.note), 100, 5));
        }
    }
    out
}

fn render(r: &Reproduction) -> String {
    let mut out = String::new();
    out.push_str("Thesis §4.1 (and §3.1, the abstract) recomputed from the printed models\n");
    out.push_str(&format!(
        "  G(s) = {}\n  R(s) = {}\n",
        r.plant, r.rate_sensor
    ));
    if r.plant_gain_scale != 1.0 {
        out.push_str(&format!(
            "  CALIBRATED: plant gain × {:.4}, so the proportional loop's critical gain is {}\n",
            r.plant_gain_scale,
            piezogrip_thesis::CRITICAL_GAIN
        ));
    }
    out.push_str(&format!(
        "  Definitions: rise 10–90 %, settling 2 %, overshoot in % of the final value (python-control's step_info); critical gain K = {:.1}\n\n",
        r.critical_gain
    ));
    out.push_str(&claims_table(&r.claims));

    out.push_str("\nDefinition matrix: rise times (thesis value in brackets)\n");
    let mut cases: Vec<String> = Vec::new();
    for c in &r.definitions.rise {
        if !cases.contains(&c.case) {
            cases.push(c.case.clone());
        }
    }
    let defs: Vec<String> = piezogrip_reproduce::linear::RISE_DEFINITIONS
        .iter()
        .map(|d| d.label.to_string())
        .collect();
    let mut headers = vec!["Case".to_string()];
    headers.extend(defs.iter().cloned());
    let rows: Vec<Vec<String>> = cases
        .iter()
        .map(|case| {
            let mut row = vec![match r
                .definitions
                .rise
                .iter()
                .find(|c| &c.case == case)
                .and_then(|c| c.thesis)
            {
                Some(t) => format!("{case} [{:.0} ms]", t * 1e3),
                None => case.clone(),
            }];
            for d in &defs {
                let cell = r
                    .definitions
                    .rise
                    .iter()
                    .find(|c| &c.case == case && &c.definition == d);
                row.push(cell.map(|c| short_value(&c.model)).unwrap_or_default());
            }
            row
        })
        .collect();
    let h: Vec<&str> = headers.iter().map(|s| s.as_str()).collect();
    out.push_str(&table(&h, &rows));

    out.push_str("\nDefinition matrix: settling times\n");
    let mut scases: Vec<String> = Vec::new();
    for c in &r.definitions.settling {
        if !scases.contains(&c.case) {
            scases.push(c.case.clone());
        }
    }
    let bands: Vec<String> = piezogrip_reproduce::linear::SETTLING_BANDS
        .iter()
        .map(|b| format!("{:.0} %", b * 100.0))
        .collect();
    let mut headers = vec!["Case".to_string()];
    headers.extend(bands.iter().cloned());
    let rows: Vec<Vec<String>> = scases
        .iter()
        .map(|case| {
            let mut row = vec![match r
                .definitions
                .settling
                .iter()
                .find(|c| &c.case == case)
                .and_then(|c| c.thesis)
            {
                Some(t) => format!("{case} [{:.0} ms]", t * 1e3),
                None => case.clone(),
            }];
            for b in &bands {
                let cell = r
                    .definitions
                    .settling
                    .iter()
                    .find(|c| &c.case == case && &c.definition == b);
                row.push(cell.map(|c| short_value(&c.model)).unwrap_or_default());
            }
            row
        })
        .collect();
    let h: Vec<&str> = headers.iter().map(|s| s.as_str()).collect();
    out.push_str(&table(&h, &rows));

    out.push_str(
        "\nReadings ranked by how well they explain the thesis's numbers (mean |log error|)\n",
    );
    let rows = r.definitions.ranked_rows();
    out.push_str(&table(&["Quantity", "Reading", "Mean error", ""], &rows));

    out.push_str("\nConclusions\n");
    for n in &r.notes {
        out.push_str(&wrap(&format!("- {n}"), 100, 2));
    }
    out
}

fn short_value(v: &piezogrip_thesis::Value) -> String {
    match v {
        piezogrip_thesis::Value::Undefined { reason } => format!("— ({reason})"),
        other => other.display(),
    }
}

/// Wraps `text` at `width` columns, indenting continuation lines by `indent`.
pub fn wrap(text: &str, width: usize, indent: usize) -> String {
    let mut out = String::new();
    let lead = text.len() - text.trim_start().len();
    let mut line = text[..lead].to_string();
    for word in text.split_whitespace() {
        if !line.trim().is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            out.push_str(line.trim_end());
            out.push('\n');
            line = " ".repeat(indent);
        } else if !line.trim().is_empty() && !line.ends_with(' ') {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.trim().is_empty() {
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}
