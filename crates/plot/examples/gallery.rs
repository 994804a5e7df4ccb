//! Renders one of each figure kind to SVG and PNG, for eyeballing.
//!
//! `cargo run -p piezogrip-plot --example gallery -- /tmp/plot-check`
//!
//! The data are made up here (closed-form second-order responses and
//! hand-placed loci) — only to exercise the drawing; the library itself is
//! handed such data by `lti`, `sim` and `tune`.

use std::f64::consts::PI;
use std::path::Path;
use std::time::Instant;

use piezogrip_plot::{
    Band, Bins, BodePlot, BodeTrace, Curve, Figure, Format, GainMargin, HeatMap, Histogram,
    HistogramSeries, LinePlot, LineStyle, Locus, Margins, Panel, PhaseMargin, PointMarker, RefLine,
    RootLocusPlot, Scale, Size, render,
};

/// Unit-step response of ωn² / (s² + 2ζωn s + ωn²), scaled by `gain`.
fn second_order(t: &[f64], zeta: f64, wn: f64, gain: f64) -> Vec<f64> {
    t.iter()
        .map(|&t| {
            let y = if zeta < 1.0 {
                let wd = wn * (1.0 - zeta * zeta).sqrt();
                let phi = (1.0 - zeta * zeta).sqrt().atan2(zeta);
                1.0 - (-zeta * wn * t).exp() * (wd * t + phi).sin() / (1.0 - zeta * zeta).sqrt()
            } else {
                let a = wn * (zeta - (zeta * zeta - 1.0).sqrt());
                let b = wn * (zeta + (zeta * zeta - 1.0).sqrt());
                1.0 - (b * (-a * t).exp() - a * (-b * t).exp()) / (b - a)
            };
            gain * y
        })
        .collect()
}

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect()
}

/// A deterministic pseudo-random sequence in [-1, 1].
fn noise(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s % 20001) as f64 / 10000.0 - 1.0
        })
        .collect()
}

fn figures() -> Vec<(&'static str, Figure, Size)> {
    let mut out: Vec<(&'static str, Figure, Size)> = Vec::new();
    let t = linspace(0.0, 1.0, 1001);
    let sp = 2.7;

    // Fig. 24: overshoot test, one panel, setpoint, ±2 % band, contact marker.
    out.push((
        "time_response",
        LinePlot::new("Theoretical test of overshoot (thesis Fig. 24)", "Time (s)")
            .panel(
                Panel::new("Force (N)")
                    .trace(Curve::new(
                        "K = 300, ℓ = 0",
                        t.clone(),
                        second_order(&t, 0.4, 18.0, sp),
                    ))
                    .trace(
                        Curve::new(
                            "K = 300, ℓ = 25",
                            t.clone(),
                            second_order(&t, 1.05, 30.0, sp),
                        )
                        .style(LineStyle::Dashed),
                    )
                    .setpoint(sp, "setpoint 2.7 N")
                    .band(Band::new(sp, 0.02 * sp, "±2 % settling band")),
            )
            .x_marker(RefLine::new(0.05, "contact (t = 0.05 s)"))
            .into(),
        Size::default(),
    ));

    // Fig. 25 a/b/c: three stacked panels with captions.
    let t2 = linspace(0.0, 1.5, 1501);
    out.push((
        "stacked_panels",
        LinePlot::new("Theoretical speed enhancement (thesis Fig. 25)", "Time (s)")
            .panel(
                Panel::new("Force signal (V)")
                    .title("a) undamped response, K = 500, ℓ = 0")
                    .trace(Curve::new(
                        "K = 500, ℓ = 0",
                        t2.clone(),
                        second_order(&t2, 0.16, 14.0, 0.12),
                    ))
                    .setpoint(0.12, ""),
            )
            .panel(
                Panel::new("Force signal (V)")
                    .title("b) damped by rate feedback, K = 500, ℓ = 30")
                    .trace(Curve::new(
                        "K = 500, ℓ = 30",
                        t2.clone(),
                        second_order(&t2, 1.02, 55.0, 0.12),
                    ))
                    .setpoint(0.12, ""),
            )
            .panel(
                Panel::new("Force signal (V)")
                    .title("c) damped by friction, K = 80, ℓ = 0")
                    .trace(Curve::new(
                        "K = 80, ℓ = 0",
                        t2.clone(),
                        second_order(&t2, 1.02, 8.0, 0.12),
                    ))
                    .setpoint(0.12, ""),
            )
            .into(),
        Size::new(960, 900),
    ));

    // Simulator trace: force / control / duty, 20 001 points, a NaN gap.
    let ts = linspace(0.0, 2.0, 20_001);
    let nz = noise(ts.len(), 7);
    let mut force = second_order(&ts, 0.7, 25.0, 2.7);
    for (f, n) in force.iter_mut().zip(&nz) {
        *f += 0.02 * n;
    }
    for f in force.iter_mut().skip(9_000).take(300) {
        *f = f64::NAN;
    }
    let control: Vec<f64> = force.iter().map(|f| (2.7 - f) * 4.0).collect();
    let duty: Vec<f64> = control
        .iter()
        .map(|u| (u / 12.0).clamp(-1.0, 1.0))
        .collect();
    out.push((
        "simulator",
        LinePlot::new(
            "Simulated grasp, K = 300, ℓ = 25, sample period 1 ms",
            "Time (s)",
        )
        .panel(
            Panel::new("Force (N)")
                .trace(Curve::new("measured force", ts.clone(), force))
                .setpoint(2.7, "setpoint"),
        )
        .panel(Panel::new("Control (V)").trace(Curve::new("u", ts.clone(), control)))
        .panel(
            Panel::new("PWM duty (−1…1)")
                .trace(Curve::new("duty", ts.clone(), duty))
                .y_range(-1.05, 1.05),
        )
        .x_marker(RefLine::new(0.35, "contact"))
        .into(),
        Size::new(1000, 800),
    ));

    // Root loci: proportional vs PD, with far PVDF poles.
    let branch = |f: &dyn Fn(f64) -> (f64, f64)| -> Vec<(f64, f64)> {
        linspace(0.0, 1.0, 200).into_iter().map(f).collect()
    };
    let p_loci = Locus::new(
        "proportional (ℓ = 0)",
        vec![
            branch(&|k| (-50.0 + 60.0 * k, 50.0 + 180.0 * k)),
            branch(&|k| (-50.0 + 60.0 * k, -50.0 - 180.0 * k)),
            branch(&|k| (-200.0 - 400.0 * k, 0.0)),
            branch(&|k| (-7000.0 - 1500.0 * k, 41845.0 + 3000.0 * k)),
            branch(&|k| (-7000.0 - 1500.0 * k, -41845.0 - 3000.0 * k)),
        ],
    )
    .poles(vec![
        (-50.0, 50.0),
        (-50.0, -50.0),
        (-200.0, 0.0),
        (-7000.0, 41845.0),
        (-7000.0, -41845.0),
    ])
    .highlight("K = 300 (ℓ = 0)", vec![(-26.0, 122.0), (-26.0, -122.0)])
    .highlight("K = 500 (ℓ = 0)", vec![(-8.0, 176.0), (-8.0, -176.0)]);
    let pd_loci = Locus::new(
        "PD (ℓ = 25)",
        vec![
            branch(&|k| {
                (
                    -50.0 - 120.0 * k,
                    50.0 + 40.0 * k * (1.0 - k) * 4.0 - 50.0 * k,
                )
            }),
            branch(&|k| {
                (
                    -50.0 - 120.0 * k,
                    -(50.0 + 40.0 * k * (1.0 - k) * 4.0 - 50.0 * k),
                )
            }),
            branch(&|k| (-200.0 + 80.0 * k, 0.0)),
        ],
    )
    .poles(vec![(-50.0, 50.0), (-50.0, -50.0), (-200.0, 0.0)])
    .zeros(vec![(-120.0, 0.0)])
    .style(LineStyle::Dashed)
    .highlight("K = 300, ℓ = 25", vec![(-110.0, 20.0), (-110.0, -20.0)]);
    let rl = RootLocusPlot::new("Root loci, proportional vs PD (thesis Fig. 26)")
        .locus(p_loci.clone())
        .locus(pd_loci.clone())
        .damping_ratios(vec![0.3, 0.5, 0.707, 0.9]);
    out.push(("root_locus_full", rl.clone().into(), Size::default()));
    out.push((
        "root_locus_zoom",
        rl.x_range(-320.0, 60.0).y_range(-250.0, 250.0).into(),
        Size::default(),
    ));

    // Heat map of rise time over K × ℓ, NaN where overshoot > 0 or unstable.
    let ks = linspace(100.0, 1000.0, 46);
    let ls = linspace(0.0, 60.0, 31);
    let z: Vec<Vec<f64>> = ks
        .iter()
        .map(|&k| {
            ls.iter()
                .map(|&l| {
                    let boundary = k / 22.0;
                    if l < boundary || k * (1.0 + 0.02 * l) > 1800.0 {
                        f64::NAN
                    } else {
                        20.0 + 30000.0 / k + 2.0 * (l - boundary)
                    }
                })
                .collect()
        })
        .collect();
    let boundary_k = linspace(100.0, 1000.0, 50);
    let boundary_l: Vec<f64> = boundary_k.iter().map(|k| k / 22.0).collect();
    out.push((
        "heatmap",
        HeatMap::new("Rise time over the gain plane", ks, ls, z)
            .labels("Feedforward gain K", "Rate gain ℓ", "Rise time (ms)")
            .overlay(Curve::new(
                "zero-overshoot boundary",
                boundary_k,
                boundary_l,
            ))
            .point(PointMarker::new("optimum (K = 720, ℓ = 33)", 720.0, 33.0))
            .into(),
        Size::default(),
    ));

    // Bode of L(s) = K / (s (s/20 + 1) (s/300 + 1)) — computed here, not in the library.
    let w: Vec<f64> = (0..=400)
        .map(|i| 10f64.powf(-1.0 + 5.0 * i as f64 / 400.0))
        .collect();
    let bode = |k: f64| -> (Vec<f64>, Vec<f64>) {
        w.iter()
            .map(|&w| {
                let mag = k
                    / (w * (1.0 + (w / 20.0).powi(2)).sqrt() * (1.0 + (w / 300.0).powi(2)).sqrt());
                let ph = -90.0 - (w / 20.0).atan() * 180.0 / PI - (w / 300.0).atan() * 180.0 / PI;
                (20.0 * mag.log10(), ph)
            })
            .unzip()
    };
    let (m1, p1) = bode(30.0);
    let (m2, p2) = bode(150.0);
    out.push((
        "bode",
        BodePlot::new("Loop gain L(jω), proportional control")
            .trace(
                BodeTrace::new("K = 30", w.clone(), m1, p1).margins(Margins {
                    gain: Some(GainMargin {
                        margin_db: 20.6,
                        frequency: 77.5,
                    }),
                    phase: Some(PhaseMargin {
                        margin_deg: 40.0,
                        frequency: 20.8,
                    }),
                }),
            )
            .trace(
                BodeTrace::new("K = 150", w.clone(), m2, p2)
                    .style(LineStyle::Dashed)
                    .margins(Margins {
                        gain: Some(GainMargin {
                            margin_db: 6.6,
                            frequency: 77.5,
                        }),
                        phase: None,
                    }),
            )
            .into(),
        Size::new(960, 760),
    ));

    // Fit check: data vs model, then residuals.
    let tf = linspace(0.0, 0.6, 301);
    let model = second_order(&tf, 0.55, 25.0, 2.7);
    let nz = noise(tf.len(), 99);
    let data: Vec<f64> = model.iter().zip(&nz).map(|(m, n)| m + 0.05 * n).collect();
    let resid: Vec<f64> = data.iter().zip(&model).map(|(d, m)| d - m).collect();
    out.push((
        "residuals",
        LinePlot::new(
            "Identified model vs measured step (thesis Fig. 18a)",
            "Time (s)",
        )
        .panel(
            Panel::new("Force signal (V)")
                .trace(Curve::new("measured", tf.clone(), data).style(LineStyle::Points))
                .trace(Curve::new("model G(s), eq. (3)", tf.clone(), model)),
        )
        .panel(Panel::residuals("Residual (V)", tf, resid))
        .into(),
        Size::new(960, 760),
    ));

    // XY with log x: rise time vs sample rate and the analog benchmark.
    let rates: Vec<f64> = vec![50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0, 5000.0, 10000.0];
    let rise: Vec<f64> = rates.iter().map(|r| 60.0 + 4000.0 / r).collect();
    out.push((
        "xy_logx",
        LinePlot::new(
            "Rise time against controller sample rate",
            "Sample rate (Hz)",
        )
        .x_scale(Scale::Log)
        .panel(
            Panel::new("Rise time (ms)")
                .trace(
                    Curve::new("digital PD, K = 500, ℓ = 30", rates, rise)
                        .style(LineStyle::LinePoints),
                )
                .h_line(RefLine::new(60.0, "analog controller (60 ms)")),
        )
        .into(),
        Size::default(),
    ));

    // Histograms: robustness.
    let n1 = noise(1000, 3);
    let n2 = noise(1000, 5);
    let mut a: Vec<f64> = n1
        .iter()
        .zip(&n2)
        .map(|(a, b)| 62.0 + 6.0 * (a + b))
        .collect();
    let b: Vec<f64> = n1
        .iter()
        .zip(&n2)
        .map(|(a, b)| 75.0 + 9.0 * (a - b))
        .collect();
    a[3] = f64::NAN;
    out.push((
        "histogram",
        Histogram::new(
            "Rise time under ±20 % plant variation (1000 draws)",
            "Rise time (ms)",
        )
        .series(HistogramSeries::new("robust tuning", a))
        .series(HistogramSeries::new("nominal tuning", b))
        .bins(Bins::Auto)
        .marker(RefLine::new(60.0, "nominal design (60 ms)"))
        .into(),
        Size::default(),
    ));
    // The same figures at other sizes: text and lines scale with the figure.
    let small = out[0].1.clone();
    out.push(("time_response_small", small, Size::new(480, 320)));
    let large = out[1].1.clone();
    out.push(("stacked_panels_large", large, Size::new(1920, 1800)));
    let hm = out[5].1.clone();
    out.push(("heatmap_small", hm, Size::new(440, 340)));
    out
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "/tmp/plot-check".into());
    std::fs::create_dir_all(&dir)?;
    for (name, fig, size) in figures() {
        for format in [Format::Svg, Format::Png] {
            let start = Instant::now();
            let bytes = render(&fig, format, size)?;
            let path = Path::new(&dir).join(format!("{name}.{}", format.extension()));
            std::fs::write(&path, &bytes)?;
            println!(
                "{:>9.1} ms  {:>8} B  {}",
                start.elapsed().as_secs_f64() * 1e3,
                bytes.len(),
                path.display()
            );
        }
    }
    Ok(())
}
