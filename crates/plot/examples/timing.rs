//! Rough render timings for a 20 001-point time response.
//!
//! `cargo run --release -p piezogrip-plot --example timing`

use std::time::Instant;

use piezogrip_plot::{Curve, Figure, Format, LinePlot, Panel, Size, render};

fn main() -> Result<(), piezogrip_plot::Error> {
    let n = 20_001;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-4).collect();
    // A lightly damped step with deterministic "noise", so the trace is dense.
    let y: Vec<f64> = t
        .iter()
        .enumerate()
        .map(|(i, t)| {
            2.7 * (1.0 - (-t / 0.05).exp() * (60.0 * t).cos())
                + 0.01 * ((i * 7919) % 101) as f64 / 101.0
        })
        .collect();
    let one: Figure = LinePlot::new("20 001-point step response", "Time (s)")
        .panel(
            Panel::new("Force (N)")
                .trace(Curve::new("force", t.clone(), y.clone()))
                .setpoint(2.7, "setpoint"),
        )
        .into();
    let three: Figure = LinePlot::new("Simulator trace, three panels × 20 001 points", "Time (s)")
        .panel(Panel::new("Force (N)").trace(Curve::new("force", t.clone(), y.clone())))
        .panel(Panel::new("Control (V)").trace(Curve::new(
            "u",
            t.clone(),
            y.iter().map(|v| 2.7 - v).collect(),
        )))
        .panel(Panel::new("Duty").trace(Curve::new(
            "duty",
            t.clone(),
            y.iter().map(|v| v / 3.0).collect(),
        )))
        .into();
    for (name, fig) in [("1 panel", &one), ("3 panels", &three)] {
        for format in [Format::Svg, Format::Png] {
            for size in [Size::default(), Size::new(1920, 1280)] {
                let reps = 10;
                let mut bytes = 0;
                let start = Instant::now();
                for _ in 0..reps {
                    bytes = render(fig, format, size)?.len();
                }
                let ms = start.elapsed().as_secs_f64() * 1e3 / reps as f64;
                println!(
                    "{name:>8} {:>3} {:>4}×{:<4} {ms:>7.1} ms/render  {bytes:>7} B",
                    format.extension(),
                    size.width,
                    size.height
                );
            }
        }
    }
    Ok(())
}
