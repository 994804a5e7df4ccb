//! The force-accuracy section (issue 13): requested against achieved force on the default
//! gripper's firmware and simulated apparatus, over forces and object stiffnesses, with the
//! 2 % contract as a band, and a small Monte Carlo over the apparatus's uncertain parameters.
//!
//! The numbers come from `piezogrip_virtual::accuracy` (in-process device and plant, simulated
//! time, deterministic); this module only lays them out. The achieved force is the plant's own
//! contact force after the hold settled, never the firmware's reading.

use crate::NamedFigure;
use crate::error::{Error, Result};
use crate::html::{RenderedFigure, Section, Table};
use piezogrip_plant::Apparatus;
use piezogrip_plot::{Band, Curve, Figure, LinePlot, LineStyle, Panel, Scale};
use piezogrip_virtual::accuracy::{
    DeviceConfig, MonteCarlo, Row, SETTLE, START_GAP, Summary, monte_carlo, simulate_table,
};

/// The forces of the section, N (the contract's 0.5–20 N).
pub const FORCES: [f64; 6] = [0.5, 1.0, 2.0, 5.0, 10.0, 20.0];

/// The object stiffness factors of the section (the accuracy table's).
pub const FACTORS: [f64; 3] = [0.5, 1.0, 2.0];

/// The section's Monte Carlo: ±20 % on the robust tuner's apparatus parameters, 8 draws.
pub const MONTE_CARLO: MonteCarlo = MonteCarlo {
    spread: 0.2,
    draws: 8,
    seed: 1,
};

/// Requested against achieved force (log force axis) and the steady error with the ±2 % band,
/// one trace per stiffness factor; the rows of one factor in order of force.
pub fn figure(rows: &[Row]) -> Figure {
    let mut factors: Vec<f64> = rows.iter().map(|r| r.stiffness_factor).collect();
    factors.sort_by(f64::total_cmp);
    factors.dedup();
    let mut top = Panel::new("Achieved force (N)").y_scale(Scale::Log);
    let mut bottom = Panel::new("Steady error (%)").band(Band::new(0.0, 2.0, "±2 % contract"));
    let all: Vec<f64> = {
        let mut v: Vec<f64> = rows.iter().map(|r| r.requested).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    top = top.trace(
        Curve::new("requested", all.clone(), all)
            .style(LineStyle::Dashed)
            .color(piezogrip_plot::Color::rgb(120, 120, 120)),
    );
    for k in factors {
        let mine: Vec<&Row> = rows.iter().filter(|r| r.stiffness_factor == k).collect();
        let x: Vec<f64> = mine.iter().map(|r| r.requested).collect();
        let label = format!("object stiffness ×{k}");
        top = top.trace(
            Curve::new(
                label.clone(),
                x.clone(),
                mine.iter().map(|r| r.achieved).collect(),
            )
            .style(LineStyle::LinePoints),
        );
        bottom = bottom.trace(
            Curve::new(label, x, mine.iter().map(|r| r.error_percent).collect())
                .style(LineStyle::LinePoints),
        );
    }
    LinePlot::new(
        "Force accuracy: the plant's steady force against the request",
        "Requested force (N)",
    )
    .x_scale(Scale::Log)
    .panel(top)
    .panel(bottom)
    .into()
}

fn fmt(v: f64, scale: f64, p: usize) -> String {
    if v.is_finite() {
        format!("{:.p$}", v * scale)
    } else {
        "—".into()
    }
}

/// The Monte Carlo summaries as a table.
pub fn summary_table(mc: &MonteCarlo, sums: &[Summary]) -> Table {
    Table {
        caption: format!(
            "Monte Carlo: {} apparatus drawn at ±{:.0} % (backlash, gear friction, object stiffness, relaxing stiffness, damping), seed {}",
            mc.draws,
            mc.spread * 100.0,
            mc.seed
        ),
        headers: [
            "Requested",
            "Failed",
            "Within 2 %",
            "Median |error|",
            "Worst error",
            "Median overshoot",
            "Worst overshoot",
            "Median / worst t contact",
            "Median / worst t force",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows: sums
            .iter()
            .map(|s| {
                vec![
                    format!("{} N", s.requested),
                    format!("{} of {}", s.failed, s.draws),
                    format!("{} of {}", s.within_2_percent, s.draws),
                    format!("{} %", fmt(s.median_error_percent, 1.0, 2)),
                    format!("{} %", fmt(s.worst_error_percent, 1.0, 2)),
                    format!("{} %", fmt(s.median_overshoot_percent, 1.0, 1)),
                    format!("{} %", fmt(s.worst_overshoot_percent, 1.0, 1)),
                    format!(
                        "{} / {} ms",
                        fmt(s.median_time_to_contact, 1e3, 0),
                        fmt(s.worst_time_to_contact, 1e3, 0)
                    ),
                    format!(
                        "{} / {} ms",
                        fmt(s.median_time_to_force, 1e3, 0),
                        fmt(s.worst_time_to_force, 1e3, 0)
                    ),
                ]
            })
            .collect(),
    }
}

/// The section: the table over forces × stiffnesses, its figure, the Monte Carlo summary.
/// `render` draws the figure (the document's renderer).
///
/// `gains` are the gripper's `[controller]` K and ℓ: the virtual device runs its own setup
/// ([`piezogrip_virtual::setup_for`]), and the paragraph says so when the two differ.
pub fn section(
    apparatus: &Apparatus,
    gains: piezogrip_thesis::Gains,
    device: &DeviceConfig,
    render: &dyn Fn(&NamedFigure) -> Result<RenderedFigure>,
) -> Result<Section> {
    let other = |e: piezogrip_virtual::accuracy::Error| Error::Other(format!("accuracy: {e}"));
    // What the device runs (not fixed text): the gripper's setup, or the default for this
    // apparatus.
    let setup = device
        .setup
        .unwrap_or_else(|| piezogrip_virtual::setup_for(apparatus, device.sample_rate));
    let rows = simulate_table(apparatus, &FORCES, &FACTORS, 0, device).map_err(other)?;
    let (_, sums) = monte_carlo(apparatus, &FORCES, MONTE_CARLO, device).map_err(other)?;
    let reached: Vec<&Row> = rows.iter().filter(|r| r.reached_goal).collect();
    let worst = reached
        .iter()
        .map(|r| r.error_percent)
        .fold(0.0_f64, |m, e| if e.abs() > m.abs() { e } else { m });
    let still = reached
        .iter()
        .filter(|r| r.steady_duty == Some(0.0))
        .count();
    let table = Table {
        caption: format!(
            "Requested against achieved force (the plant's contact force after a {} s settle)",
            SETTLE
        ),
        headers: [
            "Object stiffness",
            "Requested",
            "Achieved",
            "Error",
            "Overshoot",
            "t contact",
            "t force",
            "Hold re-entries",
            "Steady duty",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows: rows
            .iter()
            .map(|r| {
                vec![
                    format!("{:.0} N/m (×{})", r.stiffness, r.stiffness_factor),
                    format!("{} N", r.requested),
                    if r.reached_goal {
                        format!("{:.4} N", r.achieved)
                    } else {
                        "not reached".into()
                    },
                    format!("{} %", fmt(r.error_percent, 1.0, 2)),
                    format!("{} %", fmt(r.overshoot_percent, 1.0, 1)),
                    format!("{} ms", fmt(r.time_to_contact.unwrap_or(f64::NAN), 1e3, 0)),
                    format!("{} ms", fmt(r.time_to_force.unwrap_or(f64::NAN), 1e3, 0)),
                    r.hold_reentries.map_or("—".into(), |n| n.to_string()),
                    r.steady_duty.map_or("—".into(), |d| format!("{d:.3}")),
                ]
            })
            .collect(),
    };
    let fig = render(&NamedFigure::new(
        "accuracy",
        "issue 13",
        &format!(
            "The plant's steady contact force against the request on {}, one trace per object stiffness; below, the error with the ±2 % contract.",
            apparatus.name
        ),
        figure(&rows),
    ))?;
    Ok(Section {
        title: "Force accuracy of the gripper as a device".into(),
        cites: "§5.2.1 (the supervisor) and issue 13's contract (within 2 % for 0.5–20 N)".into(),
        paragraphs: vec![format!(
            "Each grasp starts {} mm open on a fresh simulated apparatus, is driven by the firmware's grasp sequencer (the virtual device's setup at {} Hz: the Figure {} law at K = {}, ℓ = {}, with a bounded integral action and a hold band relative to the request) and read as the plant's own contact force {} s after reached_goal. {} of {} grasps reached their goal; the largest steady error is {:+.2} %; in {} of them the motor is off in the steady hold (the self-locking gear holds the force).{}",
            START_GAP * 1e3,
            device.sample_rate,
            match setup.law {
                piezogrip_link::LawCode::Fig1 => 1,
                piezogrip_link::LawCode::Fig23 => 23,
            },
            setup.gain,
            setup.rate_gain,
            SETTLE,
            reached.len(),
            rows.len(),
            worst,
            still,
            if f64::from(setup.gain) != gains.gain || f64::from(setup.rate_gain) != gains.rate_gain
            {
                format!(
                    " These are not the [controller] gains of this gripper (K = {}, ℓ = {}): the virtual device ran the firmware's default setup.",
                    gains.gain, gains.rate_gain
                )
            } else {
                String::new()
            }
        )],
        tables: vec![table, summary_table(&MONTE_CARLO, &sums)],
        figures: vec![fig],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use piezogrip_plot::{Size, render_svg};

    #[test]
    fn the_section_states_the_contract_it_measures() {
        let render = |f: &NamedFigure| -> Result<RenderedFigure> {
            let svg = render_svg(&f.figure, Size::default()).map_err(|source| Error::Plot {
                name: f.name.clone(),
                source,
            })?;
            Ok(RenderedFigure {
                name: f.name.clone(),
                section: f.section.to_string(),
                caption: f.caption.clone(),
                svg,
            })
        };
        let s = section(
            &Apparatus::rhino_xr1(),
            piezogrip_thesis::TEST1,
            &DeviceConfig::default(),
            &render,
        )
        .unwrap();
        // One row per force × stiffness, one summary row per force.
        assert_eq!(s.tables[0].rows.len(), FORCES.len() * FACTORS.len());
        assert_eq!(s.tables[1].rows.len(), FORCES.len());
        assert!(s.figures[0].svg.contains("±2 % contract"));
        // The paragraph's count is every grasp (the contract holds: tests/accuracy.rs in
        // piezogrip-virtual measures it against the plant).
        let n = FORCES.len() * FACTORS.len();
        assert!(
            s.paragraphs[0].contains(&format!("{n} of {n} grasps reached")),
            "{}",
            s.paragraphs[0]
        );
    }
}
