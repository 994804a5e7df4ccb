//! The report: the reproduction, the tuned gains and every figure, in one HTML file.

use crate::error::{Error, Result};
use crate::html::{RenderedFigure, Section, Table, claims_table, report};
use crate::{FigureOptions, NamedFigure, Unavailable};
use piezogrip_plot::{Size, render_svg};
use piezogrip_reproduce::{Options, Reproduction, reproduce};
use piezogrip_tune::{Outcome, Problem, tune_linear};

fn render(f: &NamedFigure) -> Result<RenderedFigure> {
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
}

fn take(figs: &[RenderedFigure], names: &[&str]) -> Vec<RenderedFigure> {
    names
        .iter()
        .filter_map(|n| figs.iter().find(|f| f.name == *n).cloned())
        .collect()
}

/// The figures of `names` that could not be computed, as paragraphs.
fn missing(unavailable: &[Unavailable], names: &[&str]) -> Vec<String> {
    unavailable
        .iter()
        .filter(|u| names.contains(&u.name.as_str()))
        .map(|u| u.to_string())
        .collect()
}

/// The models in words: the plant's type and relative degree, the sensor's form.
fn models_paragraphs(opts: &FigureOptions) -> Vec<String> {
    let (g, rs) = (&opts.plant, &opts.rate_sensor);
    let label = |printed: bool, eq: &str| {
        if printed {
            format!("eq. ({eq})")
        } else {
            format!("given in place of eq. ({eq})")
        }
    };
    let plant_type = g.den().zero_root_multiplicity();
    let relative_degree = g.den().degree() as i64 - g.num().degree() as i64;
    let eq2 = if plant_type == 1 && g.den().degree() >= 2 {
        format!(
            ", built from an exponential and an integral component (eq. (2)) and {} more pole(s)",
            g.den().degree() - 2
        )
    } else {
        String::new()
    };
    let band_pass =
        rs.den().degree() == 2 && rs.num().degree() == 1 && rs.num().zero_root_multiplicity() == 1;
    let sensor = if band_pass {
        "the sensor is a second-order band-pass".to_string()
    } else {
        format!(
            "the sensor has {} pole(s) and {} zero(s)",
            rs.den().degree(),
            rs.num().degree()
        )
    };
    vec![
        format!(
            "G(s) = {} ({}); R(s) = {} ({}).",
            g,
            label(*g == piezogrip_thesis::plant(), "3"),
            rs,
            label(*rs == piezogrip_thesis::rate_sensor(), "4")
        ),
        format!(
            "The plant is type {plant_type} with relative degree {relative_degree}{eq2}; {sensor}. Loop signals are volts at the adder{}.",
            match &opts.apparatus {
                Some(a) => format!(
                    " ({:.1} mV/N on this apparatus)",
                    a.adder_volts_per_newton() * 1e3
                ),
                None => String::new(),
            }
        ),
    ]
}

/// The tuning section's paragraph and table; a tune that fails says so instead of a row.
fn tuning(opts: &FigureOptions) -> (Vec<String>, Table) {
    // The gripper's default box, as `piezogrip tune --gripper FILE` searches (the thesis's for
    // the Rhino XR-1's K = 300, ℓ = 25).
    let p = Problem {
        plant: opts.plant.clone(),
        rate_sensor: opts.rate_sensor.clone(),
        bounds: piezogrip_tune::GainBox::default_for(opts.gains.gain, opts.gains.rate_gain),
        ..Problem::thesis()
    };
    let mono = Problem {
        constraints: vec![
            piezogrip_tune::Constraint::MaxOvershoot(0.0),
            piezogrip_tune::Constraint::Monotonic,
        ],
        ..p.clone()
    };
    let runs: Vec<(&str, piezogrip_tune::Result<Outcome>)> = vec![
        ("zero overshoot, with rate feedback", tune_linear(&p)),
        ("zero overshoot, ℓ = 0", tune_linear(&p.proportional_only())),
        ("dy/dt ≥ 0, with rate feedback", tune_linear(&mono)),
        ("dy/dt ≥ 0, ℓ = 0", tune_linear(&mono.proportional_only())),
    ];
    let row = |name: &str, o: &piezogrip_tune::Result<Outcome>| match o {
        Ok(o) => vec![
            match piezogrip_tune::describe_edges(&o.edges).as_str() {
                "" => name.to_string(),
                e => format!("{name} (optimum {e} of the box)"),
            },
            format!("{:.2}", o.best.gain),
            format!("{:.3}", o.best.rate_gain),
            format!("{:.2} ms", o.best.rise_time * 1e3),
            format!("{:.1} ms", o.best.settling_time * 1e3),
            format!("{:.4} %", o.best.overshoot),
        ],
        Err(e) => vec![
            name.to_string(),
            format!("not available: {e}"),
            String::new(),
            String::new(),
            String::new(),
            String::new(),
        ],
    };
    let b = &p.bounds;
    let printed = opts.plant == piezogrip_thesis::plant();
    let table = Table {
        caption: format!(
            "Tuned gains on the {} model (K ∈ {}..{}, ℓ ∈ {}..{}, Figure 1 loop)",
            if printed { "printed" } else { "given" },
            b.gain.0,
            b.gain.1,
            b.rate_gain.0,
            b.rate_gain.1
        ),
        headers: [
            "Constraint",
            "K",
            "ℓ",
            "Rise",
            "Settling (2 %)",
            "Overshoot",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows: runs.iter().map(|(n, o)| row(n, o)).collect(),
    };
    let paragraph = match (&runs[0].1, &runs[1].1, &runs[2].1, &runs[3].1) {
        (Ok(best), Ok(best_p), Ok(best_m), Ok(best_mp)) => format!(
            "The fastest zero-overshoot step the {} model allows is {:.1} ms at K = {:.0}, ℓ = {:.1}; without rate feedback {:.1} ms (ratio {:.2}). Under dy/dt ≥ 0 the ratio is {:.1}{}.",
            if printed { "printed" } else { "given" },
            best.best.rise_time * 1e3,
            best.best.gain,
            best.best.rate_gain,
            best_p.best.rise_time * 1e3,
            best_p.best.rise_time / best.best.rise_time,
            best_mp.best.rise_time / best_m.best.rise_time,
            if best_mp.best.rise_time / best_m.best.rise_time >= 10.0 {
                ": the thesis's order of magnitude"
            } else {
                ", short of the thesis's order of magnitude"
            }
        ),
        _ => "Some of the tunes found no feasible gains for this model: see the table.".into(),
    };
    (vec![paragraph], table)
}

fn definition_tables(r: &Reproduction) -> Vec<Table> {
    let cell_table = |caption: &str, cells: &[piezogrip_reproduce::linear::Cell]| {
        let mut defs: Vec<String> = Vec::new();
        let mut cases: Vec<String> = Vec::new();
        for c in cells {
            if !defs.contains(&c.definition) {
                defs.push(c.definition.clone());
            }
            if !cases.contains(&c.case) {
                cases.push(c.case.clone());
            }
        }
        let mut headers = vec!["Case".to_string(), "Thesis".to_string()];
        headers.extend(defs.iter().cloned());
        let rows = cases
            .iter()
            .map(|case| {
                let thesis = cells
                    .iter()
                    .find(|c| &c.case == case)
                    .and_then(|c| c.thesis)
                    .map_or(String::new(), |t| format!("{:.0} ms", t * 1e3));
                let mut row = vec![case.clone(), thesis];
                for d in &defs {
                    row.push(
                        cells
                            .iter()
                            .find(|c| &c.case == case && &c.definition == d)
                            .map_or(String::new(), |c| c.model.display()),
                    );
                }
                row
            })
            .collect();
        Table {
            caption: caption.into(),
            headers,
            rows,
        }
    };
    vec![
        cell_table("Rise times under each definition", &r.definitions.rise),
        cell_table("Settling times under each band", &r.definitions.settling),
        Table {
            caption: "Readings ranked by how well they explain the thesis's numbers".into(),
            headers: vec![
                "Quantity".into(),
                "Reading".into(),
                "Mean error".into(),
                String::new(),
            ],
            rows: r.definitions.ranked_rows(),
        },
    ]
}

/// Builds the whole HTML document. `progress(done, total)` reports the figure jobs.
pub fn document(opts: &FigureOptions, progress: &(dyn Fn(usize, usize) + Sync)) -> Result<String> {
    let (r, figs) = rayon::join(
        || {
            reproduce(&Options {
                plant: opts.plant.clone(),
                rate_sensor: opts.rate_sensor.clone(),
                calibrate: false,
            })
        },
        || crate::figure_set(opts, progress),
    );
    // The thesis comparison is one section: a gripper it cannot be computed for (no stable
    // loop at the thesis's test gains, say) gets the reason there, and the rest of the report.
    let r = r.map_err(|e| e.to_string());
    let figs = figs?;
    let sim = &figs.apparatus;
    // A figure that cannot be drawn (no finite data for this model) is not available, as one
    // that cannot be computed.
    let mut unavailable = figs.unavailable.clone();
    let mut rendered: Vec<RenderedFigure> = Vec::new();
    for f in &figs.figures {
        match render(f) {
            Ok(r) => rendered.push(r),
            Err(e) => unavailable.push(Unavailable {
                name: f.name.clone(),
                section: f.section,
                reason: e.to_string(),
            }),
        }
    }
    let unavailable = &unavailable;
    let (tuning_paragraphs, tuned) = tuning(opts);
    let mut sections = vec![
        Section {
            title: "Models".into(),
            cites: "§3.1 (eq. (1)–(3), Figs. 19–20) and §3.2 (eq. (4), Fig. 22)".into(),
            paragraphs: {
                let mut p = models_paragraphs(opts);
                p.extend(missing(unavailable, &["fig19", "fig20", "fig22"]));
                p
            },
            tables: vec![],
            figures: take(&rendered, &["fig19", "fig20", "fig22"]),
        },
        Section {
            title: if opts.gripper.is_some() {
                "Comparison with the thesis, claim by claim".into()
            } else {
                "Theoretical results, claim by claim".into()
            },
            cites: "§3.1, §4.1 and the abstract".into(),
            paragraphs: {
                let mut p = match &r {
                    Ok(r) => {
                        let mut p = Vec::new();
                        if let Some(name) = &opts.gripper {
                            p.push(format!("The thesis's claims, computed on {name}'s model at the thesis's test gains: a comparison with the thesis, not a statement about this gripper's own settings."));
                        }
                        p.extend(r.notes.iter().cloned());
                        p
                    }
                    Err(e) => vec![format!(
                        "The comparison with the thesis's claims is not available for this model: {e}"
                    )],
                };
                p.extend(missing(unavailable, &["fig24", "fig25", "fig26", "bode"]));
                p
            },
            tables: match &r {
                Ok(r) => {
                    let mut t = vec![claims_table(
                        &format!(
                            "Every quantitative claim beside the {} model (rise 10–90 %, settling 2 %, python-control definitions)",
                            if opts.plant == piezogrip_thesis::plant() {
                                "printed"
                            } else {
                                "given"
                            }
                        ),
                        &r.claims,
                    )];
                    t.extend(definition_tables(r));
                    t
                }
                Err(_) => vec![],
            },
            figures: take(&rendered, &["fig24", "fig25", "fig26", "bode"]),
        },
        Section {
            title: "Tuning".into(),
            cites: "Chapter I's design problem and §4.1 Test 2".into(),
            paragraphs: {
                let mut p = tuning_paragraphs;
                p.extend(missing(
                    unavailable,
                    &["sweep", "robust_rise", "robust_overshoot"],
                ));
                p
            },
            tables: vec![tuned],
            figures: take(&rendered, &["sweep", "robust_rise", "robust_overshoot"]),
        },
    ];
    if let Some(d) = sim {
        sections.push(Section {
            title: "Experiments on the simulated apparatus".into(),
            cites: "§3.1 (Figs. 16–18), §3.2 (Fig. 21) and §4.2 (Figs. 27–29)".into(),
            paragraphs: vec![match (&opts.gripper, &opts.apparatus) {
                (Some(name), Some(a)) => format!(
                    "{name}'s apparatus ({}) as physics — PWM and H-bridge, DC motor with brush drop, gearbox with backlash, friction and self-locking, a viscoelastic contact that opens and closes, the gauge and the PVDF film — run through the thesis's experiments; each experimental claim of the thesis is set beside what this apparatus gives, as a comparison.",
                    a.name
                ),
                _ => "The apparatus of Chapters II–III as physics — PWM and H-bridge, DC motor with brush drop, gearbox with backlash, friction and self-locking, a viscoelastic contact that opens and closes, the gauge and the PVDF film — with its linear parts chosen so that the linearised rig reproduces eq. (3). Each experimental claim is set beside what it gives; where they differ the note says why.".into(),
            }],
            tables: vec![claims_table("§4.2 and §3.1's apparatus facts, claim by claim", &d.claims)],
            figures: take(&rendered, &["fig16", "fig17", "fig18", "fig21", "fig27", "fig28", "fig29"]),
        });
        let sweep_rows = std::iter::once(vec![
            "analog PD (continuous)".to_string(),
            d.sweep
                .analog
                .rise_time
                .map_or("—".into(), |v| format!("{:.2} ms", v * 1e3)),
            d.sweep
                .analog
                .overshoot
                .map_or("—".into(), |v| format!("{v:.2} %")),
            format!("{:.3} N", d.sweep.analog.peak_force),
            String::new(),
        ])
        .chain(d.sweep.rows.iter().map(|r| {
            vec![
                format!("{} Hz", r.rate),
                r.summary
                    .rise_time
                    .map_or("—".into(), |v| format!("{:.2} ms", v * 1e3)),
                r.summary
                    .overshoot
                    .map_or("—".into(), |v| format!("{v:.2} %")),
                format!("{:.3} N", r.summary.peak_force),
                if r.within {
                    "within 5 %".into()
                } else {
                    String::new()
                },
            ]
        }))
        .collect();
        let g = &d.grasp;
        sections.push(Section {
            title: "The digital controller in the loop".into(),
            cites: "§5.1 (a flexible digital controller) and §5.2.1 (a supervisor integrating the sensors)".into(),
            paragraphs: vec![
                format!(
                    "The firmware crate's no_std controller, sampled on the simulated apparatus and feeding its power stage where the analog PD did. {}",
                    match d.sweep.lowest_within {
                        Some(r) => format!("From {r:.0} Hz up its force step is within 5 % of the analog PD's (rise time and peak force)."),
                        None => "No sampled rate comes within 5 % of the analog PD.".into(),
                    }
                ),
                format!(
                    "The grasp sequencer (K = {}, ℓ = {}) ran {} from {} mm open; it declared contact {}, at {} — before the force built — and raised reached_goal = {}.",
                    d.gains.gain,
                    d.gains.rate_gain,
                    g.transitions.iter().map(|t| t.state.as_str()).collect::<Vec<_>>().join(" → "),
                    d.grasp_options.gap * 1e3,
                    match g.latency {
                        Some(l) if l < 0.0 => format!("{:.2} ms before the jaw touched (on the rate signal of the approach)", -l * 1e3),
                        Some(l) => format!("{:.2} ms after the jaw touched", l * 1e3),
                        None => "— (no touch recorded)".into(),
                    },
                    g.force_at_detection.map_or("—".into(), |f| format!("{f:.3} N")),
                    g.reached_goal
                ),
            ],
            tables: vec![Table {
                caption: format!("Force step against sample rate (K = {}, ℓ = {})", d.sweep.gain, d.sweep.rate_gain),
                headers: ["Controller", "Rise", "Overshoot", "Peak force", ""].iter().map(|s| s.to_string()).collect(),
                rows: sweep_rows,
            }],
            figures: take(&rendered, &["digital", "grasp"]),
        });
        sections.push(Section {
            title: "Identification".into(),
            cites: "§3.1 (the plant from step responses), §3.2 (the sensor from a pencil break) and §5.1 (sensitivity functions)".into(),
            paragraphs: vec!["The identifier fitted to records the simulator produced: the plant's eq. (1) form by Levenberg–Marquardt with the sensitivity functions as the Jacobian, started from the thesis's own procedure, and the film's band-pass with its surface mode.".into()],
            tables: vec![],
            figures: take(&rendered, &["fit_plant"]),
        });
        sections.push(crate::accuracy::section(
            opts.apparatus
                .as_ref()
                .unwrap_or(&piezogrip_plant::Apparatus::rhino_xr1()),
            opts.gains,
            &opts.device,
            &render,
        )?);
    }
    if let Some(app) = &opts.apparatus {
        sections.push(crate::slip::section(app)?);
    }
    let (title, intro) = match &opts.gripper {
        Some(name) => (
            format!("piezogrip — {name}: its force loop, computed"),
            format!("Every number below is computed by piezogrip from {name}'s model G(s) = {}, R(s) = {} (and, where a section says so, from its simulated apparatus). The thesis's values appear only in the sections that compare with the thesis, which say so.", opts.plant, opts.rate_sensor),
        ),
        None => (
            "piezogrip — the PVDF rate-feedback gripper thesis, recomputed".to_string(),
            "Every number below is computed by piezogrip from the thesis's printed models (and, where a section says so, from the simulated apparatus); the thesis's own values are quoted beside them with their section.".to_string(),
        ),
    };
    Ok(report(&title, &[intro], &sections))
}
