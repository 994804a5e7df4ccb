//! Every figure kind, checked through its SVG (parsed as XML) and its PNG
//! (decoded): title, axis labels, tick labels, legend entries, and how many
//! data polylines each trace produced.
//!
//! Traces without an explicit colour take `palette(i)`; each solid trace
//! without NaN gaps is exactly one `<polyline>` of that colour, which is how
//! traces are counted here.

mod common;

use common::*;
use piezogrip_plot::{
    Band, Bins, BodePlot, BodeTrace, Curve, Figure, Format, GainMargin, HeatMap, Histogram,
    HistogramSeries, LinePlot, LineStyle, Locus, Margins, Panel, PhaseMargin, PointMarker, RefLine,
    RootLocusPlot, Scale, Size, palette, render,
};

fn step(t: &[f64], tau: f64, gain: f64) -> Vec<f64> {
    t.iter().map(|t| gain * (1.0 - (-t / tau).exp())).collect()
}

fn time_response() -> LinePlot {
    let t = linspace(0.0, 1.0, 501);
    LinePlot::new("Step responses", "Time (s)")
        .panel(
            Panel::new("Force signal (V)")
                .trace(Curve::new(
                    "K = 300, ℓ = 0",
                    t.clone(),
                    step(&t, 0.05, 0.12),
                ))
                .trace(Curve::new(
                    "K = 300, ℓ = 25",
                    t.clone(),
                    step(&t, 0.1, 0.12),
                ))
                .trace(Curve::new(
                    "K = 500, ℓ = 30",
                    t.clone(),
                    step(&t, 0.03, 0.12),
                ))
                .setpoint(0.12, "setpoint")
                .band(Band::new(0.12, 0.0024, "±2 % band")),
        )
        .x_marker(RefLine::new(0.2, "contact"))
}

#[test]
fn time_response_has_title_axes_legend_and_one_polyline_per_trace() {
    let s = svg(&time_response().into());
    assert_texts(
        &s,
        &[
            "Step responses",
            "Time (s)",
            "Force signal (V)",
            "K = 300, ℓ = 0",
            "K = 300, ℓ = 25",
            "K = 500, ℓ = 30",
            "setpoint",
            "±2 % band",
            "contact",
            "0",
            "0.4",
            "1.0",
            "0.12",
        ],
    );
    for i in 0..3 {
        assert_eq!(polylines(&s, &palette(i).to_hex()), 1, "trace {i}");
    }
    assert_eq!(frames(&s).len(), 1);
}

#[test]
fn stacked_panels_share_x_and_label_it_once() {
    let t = linspace(0.0, 2.0, 201);
    let fig: Figure = LinePlot::new("Simulated grasp", "Time (s)")
        .panel(Panel::new("Force (N)").title("a) force").trace(Curve::new(
            "force",
            t.clone(),
            step(&t, 0.1, 2.7),
        )))
        .panel(
            Panel::new("Control (V)")
                .title("b) control")
                .trace(Curve::new("u", t.clone(), step(&t, 0.2, -5.0))),
        )
        .panel(Panel::new("Duty").title("c) duty").trace(Curve::new(
            "duty",
            t.clone(),
            step(&t, 0.3, 0.5),
        )))
        .x_marker(RefLine::new(0.5, "contact"))
        .into();
    let s = svg(&fig);
    assert_texts(
        &s,
        &[
            "Force (N)",
            "Control (V)",
            "Duty",
            "a) force",
            "b) control",
            "c) duty",
            "contact",
        ],
    );
    let all = texts(&s);
    assert_eq!(all.iter().filter(|t| *t == "Time (s)").count(), 1);
    // x tick labels only under the bottom panel.
    assert_eq!(all.iter().filter(|t| *t == "1.5").count(), 1);
    let f = frames(&s);
    assert_eq!(f.len(), 3);
    assert!(
        f.iter().all(|r| r.0 == f[0].0 && r.2 == f[0].2),
        "panels share x extent: {f:?}"
    );
    // One trace per panel, each the first palette colour.
    assert_eq!(polylines(&s, &palette(0).to_hex()), 3);
}

#[test]
fn nan_points_break_a_trace_into_pieces() {
    let t = linspace(0.0, 1.0, 101);
    let mut y = step(&t, 0.1, 1.0);
    y[40] = f64::NAN;
    y[70] = f64::NAN;
    let fig: Figure = LinePlot::new("gaps", "Time (s)")
        .panel(Panel::new("y (V)").trace(Curve::new("y", t, y)))
        .into();
    assert_eq!(polylines(&svg(&fig), &palette(0).to_hex()), 3);
}

#[test]
fn constant_data_get_a_padded_range_with_ticks() {
    let t = linspace(0.0, 1.0, 11);
    let fig: Figure = LinePlot::new("flat", "Time (s)")
        .panel(Panel::new("Force (N)").trace(Curve::new("flat", t, vec![2.0; 11])))
        .into();
    let s = svg(&fig);
    assert_texts(&s, &["2.0"]);
    assert_eq!(polylines(&s, &palette(0).to_hex()), 1);
}

#[test]
fn residual_plot_has_points_and_a_zero_line() {
    let t = linspace(0.0, 1.0, 50);
    let r: Vec<f64> = t.iter().map(|t| 0.01 * (40.0 * t).sin()).collect();
    let fig: Figure = LinePlot::residuals("Fit residuals", "Time (s)", "Residual (V)", t, r).into();
    let s = svg(&fig);
    assert_texts(
        &s,
        &["Fit residuals", "Time (s)", "Residual (V)", "residual", "0"],
    );
    let doc = roxmltree::Document::parse(&s).unwrap();
    let dots = doc
        .descendants()
        .filter(|n| {
            n.has_tag_name("circle") && n.attribute("fill") == Some(palette(0).to_hex().as_str())
        })
        .count();
    assert!(dots >= 50, "{dots} residual markers (50 + legend)");
}

#[test]
fn xy_plot_with_log_x_has_decade_ticks_and_a_reference_line() {
    let rates = vec![50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0, 5000.0];
    let rise: Vec<f64> = rates.iter().map(|r| 60.0 + 4000.0 / r).collect();
    let fig: Figure = LinePlot::new("Rise time vs sample rate", "Sample rate (Hz)")
        .x_scale(Scale::Log)
        .panel(
            Panel::new("Rise time (ms)")
                .trace(Curve::new("digital PD", rates, rise).style(LineStyle::LinePoints))
                .h_line(RefLine::new(60.0, "analog controller")),
        )
        .into();
    let s = svg(&fig);
    assert_texts(
        &s,
        &[
            "Sample rate (Hz)",
            "Rise time (ms)",
            "digital PD",
            "analog controller",
            "100",
            "1000",
        ],
    );
    assert_eq!(polylines(&s, &palette(0).to_hex()), 1);
}

fn locus_plot() -> RootLocusPlot {
    let br = |f: &dyn Fn(f64) -> (f64, f64)| {
        linspace(0.0, 1.0, 50)
            .into_iter()
            .map(f)
            .collect::<Vec<_>>()
    };
    RootLocusPlot::new("Root loci: proportional vs PD")
        .locus(
            Locus::new(
                "proportional",
                vec![
                    br(&|k| (-50.0 + 60.0 * k, 50.0 + 150.0 * k)),
                    br(&|k| (-50.0 + 60.0 * k, -50.0 - 150.0 * k)),
                    br(&|k| (-7000.0 - 500.0 * k, 41845.0 + 1000.0 * k)),
                    br(&|k| (-7000.0 - 500.0 * k, -41845.0 - 1000.0 * k)),
                ],
            )
            .poles(vec![
                (-50.0, 50.0),
                (-50.0, -50.0),
                (-7000.0, 41845.0),
                (-7000.0, -41845.0),
            ])
            .highlight("K = 300", vec![(-20.0, 120.0), (-20.0, -120.0)]),
        )
        .locus(
            Locus::new(
                "PD (ℓ = 25)",
                vec![
                    br(&|k| (-50.0 - 100.0 * k, 50.0 - 50.0 * k)),
                    br(&|k| (-50.0 - 100.0 * k, -50.0 + 50.0 * k)),
                ],
            )
            .zeros(vec![(-120.0, 0.0)])
            .style(LineStyle::Dashed),
        )
        .damping_ratios(vec![0.5, 0.707])
}

#[test]
fn root_locus_has_markers_legend_and_damping_labels() {
    let s = svg(&locus_plot().into());
    assert_texts(
        &s,
        &[
            "Root loci: proportional vs PD",
            "Real part (1/s)",
            "Imaginary part (rad/s)",
            "proportional",
            "PD (ℓ = 25)",
            "K = 300",
            "open-loop pole",
            "open-loop zero",
            "ζ = 0.5",
            "ζ = 0.707",
        ],
    );
    assert_eq!(
        polylines(&s, &palette(0).to_hex()),
        4,
        "four solid branches"
    );
    // The PD locus is dashed: at this scale each small branch is a dash or two.
    assert!(polylines(&s, &palette(1).to_hex()) >= 2);
}

/// Angles (degrees, from the negative real axis on the page) of the upper ζ ray's dashes.
fn ray_angles(s: &str) -> Vec<f64> {
    let pts = polyline_points(s, "#999999");
    let origin = pts.iter().copied().fold(
        (f64::NEG_INFINITY, 0.0),
        |m, p| if p.0 > m.0 { p } else { m },
    );
    pts.iter()
        .filter(|p| origin.1 - p.1 > 20.0)
        .map(|p| (origin.1 - p.1).atan2(origin.0 - p.0).to_degrees())
        .collect()
}

#[test]
fn equal_aspect_locus_draws_zeta_rays_at_their_true_angle() {
    // ζ = 0.5 is the ray at acos 0.5 = 60° from the negative real axis. With equal units per
    // pixel the dashes lie on it on the page; with each axis fitted to its data they do not.
    let zoom = |p: RootLocusPlot| {
        p.damping_ratios(vec![0.5])
            .x_range(-200.0, 50.0)
            .y_range(-200.0, 200.0)
    };
    let equal = svg(&zoom(locus_plot()).equal_aspect(true).into());
    let angles = ray_angles(&equal);
    assert!(angles.len() >= 4, "{angles:?}");
    for a in &angles {
        assert!((a - 60.0).abs() < 0.5, "{a}° against 60°: {angles:?}");
    }
    let fitted = ray_angles(&svg(&zoom(locus_plot()).into()));
    assert!(fitted.iter().all(|a| (a - 60.0).abs() > 5.0), "{fitted:?}");
    // Widening never hides data: every branch point stays inside the plot area.
    let (x0, y0, x1, y1) = frames(&equal)[0];
    for (x, y) in polyline_points(&equal, &palette(0).to_hex()) {
        assert!(x >= x0 - 1.0 && x <= x1 + 1.0 && y >= y0 - 1.0 && y <= y1 + 1.0);
    }
}

#[test]
fn zoomed_root_locus_stays_inside_its_plot_area() {
    let s = svg(&locus_plot()
        .x_range(-200.0, 50.0)
        .y_range(-200.0, 200.0)
        .into());
    let (x0, y0, x1, y1) = frames(&s)[0];
    let pts = polyline_points(&s, &palette(0).to_hex());
    assert!(!pts.is_empty());
    for (x, y) in pts {
        assert!(
            x >= x0 - 1.0 && x <= x1 + 1.0 && y >= y0 - 1.0 && y <= y1 + 1.0,
            "({x}, {y}) outside {:?}",
            (x0, y0, x1, y1)
        );
    }
    // The far PVDF branches are off-screen and produce nothing.
    assert_eq!(polylines(&s, &palette(0).to_hex()), 2);
    // Zoomed in, the dashed PD branches are many dashes.
    assert!(polylines(&s, &palette(1).to_hex()) > 10);
}

fn heat_map() -> HeatMap {
    let ks = linspace(100.0, 1000.0, 10);
    let ls = linspace(0.0, 60.0, 7);
    let z: Vec<Vec<f64>> = ks
        .iter()
        .map(|k| {
            ls.iter()
                .map(|l| {
                    if *l < k / 25.0 {
                        f64::NAN
                    } else {
                        30000.0 / k + l
                    }
                })
                .collect()
        })
        .collect();
    HeatMap::new("Rise time over (K, ℓ)", ks, ls, z)
        .labels("Gain K", "Rate gain ℓ", "Rise time (ms)")
        .overlay(Curve::new(
            "zero-overshoot boundary",
            vec![100.0, 1000.0],
            vec![4.0, 40.0],
        ))
        .point(PointMarker::new("optimum", 700.0, 30.0))
}

#[test]
fn heat_map_has_cells_colour_bar_and_legend_row() {
    let s = svg(&heat_map().into());
    assert_texts(
        &s,
        &[
            "Rise time over (K, ℓ)",
            "Gain K",
            "Rate gain ℓ",
            "Rise time (ms)",
            "infeasible / unstable",
            "zero-overshoot boundary",
            "optimum",
        ],
    );
    let doc = roxmltree::Document::parse(&s).unwrap();
    let grey = piezogrip_plot::Color::NAN_GREY.to_hex();
    let grey_cells = doc
        .descendants()
        .filter(|n| n.has_tag_name("rect") && n.attribute("fill") == Some(grey.as_str()))
        .count();
    let expected_nan = (0..10)
        .map(|i| 100.0 + 100.0 * i as f64)
        .map(|k: f64| (0..7).filter(|j| (*j as f64) * 10.0 < k / 25.0).count())
        .sum::<usize>();
    assert_eq!(
        grey_cells,
        expected_nan + 1,
        "NaN cells plus the legend swatch"
    );
    // The overlay is drawn twice (halo + line) as polylines.
    assert_eq!(polylines(&s, "#FFFFFF"), 1);
}

#[test]
fn bode_has_both_panels_margins_and_log_ticks() {
    let w: Vec<f64> = (0..=200)
        .map(|i| 10f64.powf(-1.0 + 4.0 * i as f64 / 200.0))
        .collect();
    let mag: Vec<f64> = w.iter().map(|w| 40.0 - 40.0 * w.log10()).collect();
    let ph: Vec<f64> = w
        .iter()
        .map(|w| -90.0 - 2.0 * (w / 20.0).atan().to_degrees())
        .collect();
    let fig: Figure = BodePlot::new("Loop gain")
        .trace(
            BodeTrace::new("L(jω), K = 300", w, mag, ph).margins(Margins {
                gain: Some(GainMargin {
                    margin_db: 12.5,
                    frequency: 20.0,
                }),
                phase: Some(PhaseMargin {
                    margin_deg: 45.0,
                    frequency: 10.0,
                }),
            }),
        )
        .into();
    let s = svg(&fig);
    assert_texts(
        &s,
        &[
            "Loop gain",
            "Frequency ω (rad/s)",
            "Magnitude (dB)",
            "Phase (°)",
            "L(jω), K = 300",
            "GM = 12.5 dB at 20.0 rad/s",
            "PM = 45.0° at 10.0 rad/s",
            "0.1",
            "1",
            "10",
            "100",
            "1000",
            "−180",
        ],
    );
    assert_eq!(frames(&s).len(), 2);
}

#[test]
fn histogram_has_one_outline_per_series_and_notes_omitted_values() {
    let a: Vec<f64> = (0..200)
        .map(|i| 60.0 + (i % 20) as f64)
        .chain([f64::NAN, f64::INFINITY])
        .collect();
    let b: Vec<f64> = (0..200).map(|i| 70.0 + (i % 15) as f64).collect();
    let fig: Figure = Histogram::new("Rise-time distribution", "Rise time (ms)")
        .series(HistogramSeries::new("robust", a))
        .series(HistogramSeries::new("nominal", b))
        .bins(Bins::Width(2.0))
        .marker(RefLine::new(65.0, "design"))
        .into();
    let s = svg(&fig);
    assert_texts(
        &s,
        &[
            "Rise-time distribution",
            "Rise time (ms)",
            "Count",
            "robust (2 non-finite omitted)",
            "nominal",
            "design",
        ],
    );
    assert_eq!(polylines(&s, &palette(0).to_hex()), 1);
    assert_eq!(polylines(&s, &palette(1).to_hex()), 1);
    // Integer count ticks only.
    assert!(texts(&s).iter().all(|t| !t.contains(".5")));
}

#[test]
fn every_kind_renders_a_png_of_the_requested_size() {
    let figs: Vec<Figure> = vec![
        time_response().into(),
        locus_plot().into(),
        heat_map().into(),
    ];
    for (fig, size) in figs.iter().zip([
        Size::new(800, 500),
        Size::new(640, 480),
        Size::new(1200, 700),
    ]) {
        let bytes = render(fig, Format::Png, size).unwrap();
        let (w, h, rgb) = decode_png(&bytes);
        assert_eq!((w, h), (size.width, size.height));
        // The title is drawn: dark pixels in the top band.
        assert!(
            dark_pixels(&rgb, w, w / 4, 0, 3 * w / 4, h / 14) > 50,
            "{}",
            fig.title()
        );
    }
}

#[test]
fn greek_and_symbol_glyphs_render_in_png() {
    let t = linspace(0.0, 1.0, 11);
    let title = "ζ = 0.7, ℓ = 25, ω = 40 rad/s, ±2 %, 90°, −3 dB, 1 MΩ";
    let fig: Figure = LinePlot::new(title, "Time (s)")
        .panel(Panel::new("ℓ·ω (Ω)").trace(Curve::new("ζ ω ℓ ± ° − Ω", t.clone(), t)))
        .into();
    let (w, h, rgb) = decode_png(&render(&fig, Format::Png, Size::default()).unwrap());
    assert_eq!((w, h), (960, 640));
    assert!(
        dark_pixels(&rgb, w, 0, 0, w, 45) > 400,
        "title glyphs drawn"
    );
    // Each of these glyphs exists in the embedded font (no .notdef boxes).
    use ab_glyph::Font;
    let font =
        ab_glyph::FontRef::try_from_slice(include_bytes!("../assets/DejaVuSans.ttf")).unwrap();
    for c in "ℓζωΩ±°−×⁰¹²³⁴⁵⁶⁷⁸⁹⁻…".chars() {
        assert_ne!(font.glyph_id(c).0, 0, "glyph {c:?} missing");
    }
}

#[test]
fn svg_declares_the_requested_size() {
    let fig: Figure = time_response().into();
    let s = String::from_utf8(render(&fig, Format::Svg, Size::new(800, 500)).unwrap()).unwrap();
    let doc = roxmltree::Document::parse(&s).unwrap();
    let root = doc.root_element();
    assert_eq!(root.attribute("width"), Some("800"));
    assert_eq!(root.attribute("height"), Some("500"));
    assert_eq!(root.attribute("viewBox"), Some("0 0 3200 2000"));
}

#[test]
fn rendering_is_deterministic() {
    let fig: Figure = locus_plot().into();
    assert_eq!(
        render(&fig, Format::Svg, Size::default()).unwrap(),
        render(&fig, Format::Svg, Size::default()).unwrap()
    );
    assert_eq!(
        render(&fig, Format::Png, Size::default()).unwrap(),
        render(&fig, Format::Png, Size::default()).unwrap()
    );
}
