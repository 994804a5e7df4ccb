//! Ready-made figures for the commands' `--plot FILE` flags and the dashboard, from data the caller
//! already computed (this module, like the crate, computes no control math).

use crate::{Band, Curve, Figure, HeatMap, LinePlot, LineStyle, Locus, Panel, RootLocusPlot};

/// A unit-step response with its final value and ±2 % band.
pub fn step(title: &str, label: &str, t: Vec<f64>, y: Vec<f64>, final_value: f64) -> Figure {
    LinePlot::new(title, "Time (s)")
        .panel(
            Panel::new("Force signal / reference (V/V)")
                .trace(Curve::new(label, t, y))
                .setpoint(final_value, "final value")
                .band(Band::new(
                    final_value,
                    0.02 * final_value.abs(),
                    "±2 % band",
                )),
        )
        .into()
}

/// A root locus with open-loop poles and zeros and highlighted closed-loop poles.
pub fn locus(
    title: &str,
    label: &str,
    branches: Vec<Vec<(f64, f64)>>,
    poles: Vec<(f64, f64)>,
    zeros: Vec<(f64, f64)>,
    highlights: Vec<(String, Vec<(f64, f64)>)>,
    x_range: Option<(f64, f64)>,
) -> Figure {
    let mut l = Locus::new(label, branches)
        .poles(poles)
        .zeros(zeros)
        .style(LineStyle::Solid);
    for (name, roots) in highlights {
        l = l.highlight(name, roots);
    }
    let mut p = RootLocusPlot::new(title)
        .locus(l)
        .damping_ratios(vec![0.2, 0.4, 0.6, 0.8])
        .equal_aspect(true);
    if let Some((a, b)) = x_range {
        p = p.x_range(a, b);
    }
    p.into()
}

/// The window of a root-locus figure that frames what matters: a disc of radius `reach`
/// (1/s) — the largest magnitude among the plant's own poles and zeros and the dominant closed-loop
/// pair, chosen by the caller — drawn from −1.7·reach to 0.25·reach on the real axis and ±1.3·reach
/// on the imaginary one. Far-away sensor poles and zeros (the PVDF's near −7000 ± 41800j, the
/// rate-feedback zero near −10⁷) fall outside instead of squashing the picture. For eq. (3) this is
/// the window of the report's Fig. 26. `None` for a reach that is not finite and positive.
pub fn locus_window(reach: f64) -> Option<((f64, f64), (f64, f64))> {
    (reach.is_finite() && reach > 0.0)
        .then(|| ((-1.7 * reach, 0.25 * reach), (-1.3 * reach, 1.3 * reach)))
}

/// A heat map of a metric over (K, ℓ); NaN cells are infeasible.
pub fn sweep(title: &str, z_label: &str, ks: Vec<f64>, ls: Vec<f64>, z: Vec<Vec<f64>>) -> Figure {
    HeatMap::new(title, ks, ls, z)
        .labels("Feedforward gain K", "Rate gain ℓ", z_label)
        .into()
}
