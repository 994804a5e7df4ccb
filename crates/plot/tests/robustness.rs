//! Property tests: arbitrary data — NaN, infinities, huge and tiny values,
//! constant runs — never panic; they draw or return an `Error`.

use piezogrip_plot::{
    Curve, Figure, Format, HeatMap, Histogram, HistogramSeries, LinePlot, LineStyle, Locus, Panel,
    RootLocusPlot, Scale, Size, render,
};
use proptest::prelude::*;

fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -1e3f64..1e3,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => -1e300f64..1e300,
        1 => -1e-300f64..1e-300,
    ]
}

fn style() -> impl Strategy<Value = LineStyle> {
    prop_oneof![
        Just(LineStyle::Solid),
        Just(LineStyle::Dashed),
        Just(LineStyle::Dotted),
        Just(LineStyle::DashDot),
        Just(LineStyle::Points),
        Just(LineStyle::LinePoints),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn line_plots_never_panic(
        pts in prop::collection::vec((value(), value()), 0..60),
        st in style(),
        log_x in any::<bool>(),
        log_y in any::<bool>(),
    ) {
        let (x, y): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
        let mut plot = LinePlot::new("p", "x").panel(
            Panel::new("y").trace(Curve::new("a", x, y).style(st)).y_scale(if log_y { Scale::Log } else { Scale::Linear }),
        );
        if log_x {
            plot = plot.x_scale(Scale::Log);
        }
        let fig: Figure = plot.into();
        let _ = render(&fig, Format::Svg, Size::default());
        let _ = render(&fig, Format::Png, Size::new(320, 240));
    }

    #[test]
    fn root_loci_and_histograms_never_panic(
        pts in prop::collection::vec((value(), value()), 1..40),
        vals in prop::collection::vec(value(), 1..80),
    ) {
        let fig: Figure = RootLocusPlot::new("rl").locus(Locus::new("a", vec![pts])).damping_ratios(vec![0.0, 0.5, 1.0]).into();
        let _ = render(&fig, Format::Svg, Size::default());
        let fig: Figure = Histogram::new("h", "x").series(HistogramSeries::new("a", vals)).into();
        let _ = render(&fig, Format::Svg, Size::default());
    }

    #[test]
    fn heat_maps_never_panic(z in prop::collection::vec(value(), 12)) {
        let grid = z.chunks(3).map(|c| c.to_vec()).collect();
        let fig: Figure = HeatMap::new("h", vec![1.0, 2.0, 4.0, 8.0], vec![0.0, 0.5, 1.0], grid).into();
        let _ = render(&fig, Format::Svg, Size::default());
    }
}

#[test]
fn extreme_values_render_to_png_too() {
    let x = vec![0.0, 1e-300, 1.0, f64::NAN, 1e300];
    let y = vec![1e300, -1e300, f64::INFINITY, 0.0, 1.0];
    let fig: Figure = LinePlot::new("extreme", "x")
        .panel(Panel::new("y").trace(Curve::new("a", x, y)))
        .into();
    let _ = render(&fig, Format::Png, Size::new(320, 240));
}
