//! Malformed figures are an `Error` naming the field, never a panic.
//! One line of data per case, in the spirit of rust-analyzer's `check`.

use piezogrip_plot::{
    Bins, BodePlot, BodeTrace, Curve, Error, Figure, Format, HeatMap, Histogram, HistogramSeries,
    LinePlot, Locus, Panel, RootLocusPlot, Scale, Size, render,
};
use std::path::Path;

fn line(panel: Panel) -> Figure {
    LinePlot::new("t", "Time (s)").panel(panel).into()
}

fn one(x: Vec<f64>, y: Vec<f64>) -> Figure {
    line(Panel::new("y").trace(Curve::new("a", x, y)))
}

#[track_caller]
fn check(fig: Figure, expected: Error) {
    for format in [Format::Svg, Format::Png] {
        assert_eq!(render(&fig, format, Size::default()), Err(expected.clone()));
    }
}

fn empty(field: &str) -> Error {
    Error::Empty {
        field: field.into(),
    }
}

#[test]
fn line_plot_errors_name_the_field() {
    check(LinePlot::new("t", "x").into(), empty("panels"));
    check(line(Panel::new("y")), empty("panels[0].traces"));
    check(one(vec![], vec![]), empty("panels[0].traces[0].x"));
    check(
        one(vec![1.0, 2.0], vec![1.0]),
        Error::LengthMismatch {
            field: "panels[0].traces[0].y".into(),
            expected: 2,
            found: 1,
        },
    );
    check(
        one(vec![1.0, 2.0], vec![f64::NAN, f64::NAN]),
        Error::NoFiniteData {
            field: "panels[0].traces[0]".into(),
        },
    );
    check(
        one(vec![f64::INFINITY], vec![1.0]),
        Error::NoFiniteData {
            field: "panels[0].traces[0]".into(),
        },
    );
    check(
        LinePlot::new("t", "x")
            .x_range(2.0, 1.0)
            .panel(Panel::new("y").trace(Curve::new("a", vec![0.0], vec![0.0])))
            .into(),
        Error::InvalidRange {
            field: "x_range".into(),
            lo: 2.0,
            hi: 1.0,
        },
    );
    check(
        line(
            Panel::new("y")
                .trace(Curve::new("a", vec![0.0, 1.0], vec![0.0, 1.0]))
                .setpoint(f64::INFINITY, "sp"),
        ),
        Error::NonFinite {
            field: "panels[0].setpoint.value".into(),
            value: f64::INFINITY,
        },
    );
    check(
        LinePlot::new("t", "x")
            .x_scale(Scale::Log)
            .panel(Panel::new("y").trace(Curve::new("a", vec![-1.0, 0.0], vec![0.0, 1.0])))
            .into(),
        Error::NonPositive {
            field: "panels[..].traces[..].x (log scale)".into(),
            value: 0.0,
        },
    );
}

#[test]
fn nan_comparisons_survive_error_equality() {
    // NaN != NaN, so a NonFinite-with-NaN error is matched by variant and field.
    let fig = line(
        Panel::new("y")
            .trace(Curve::new("a", vec![0.0, 1.0], vec![0.0, 1.0]))
            .y_range(0.0, f64::NAN),
    );
    assert!(
        matches!(render(&fig, Format::Svg, Size::default()), Err(Error::NonFinite { field, .. }) if field == "panels[0].y_range")
    );
}

#[test]
fn root_locus_errors_name_the_field() {
    check(RootLocusPlot::new("rl").into(), empty("loci"));
    check(
        RootLocusPlot::new("rl")
            .locus(Locus::new("a", vec![]))
            .into(),
        empty("loci[0].branches"),
    );
    check(
        RootLocusPlot::new("rl")
            .locus(Locus::new("a", vec![vec![]]))
            .into(),
        empty("loci[0].branches[0]"),
    );
    check(
        RootLocusPlot::new("rl")
            .locus(Locus::new("a", vec![vec![(f64::NAN, 0.0)]]))
            .into(),
        Error::NoFiniteData {
            field: "loci[0].branches".into(),
        },
    );
    check(
        RootLocusPlot::new("rl")
            .locus(Locus::new("a", vec![vec![(0.0, 0.0)]]))
            .damping_ratios(vec![1.5])
            .into(),
        Error::OutOfRange {
            field: "damping_ratios[0]".into(),
            value: 1.5,
            min: 0.0,
            max: 1.0,
        },
    );
    check(
        RootLocusPlot::new("rl")
            .locus(Locus::new("a", vec![vec![(0.0, 0.0)]]).poles(vec![(f64::INFINITY, 0.0)]))
            .into(),
        Error::NonFinite {
            field: "loci[0].poles[0].re".into(),
            value: f64::INFINITY,
        },
    );
}

#[test]
fn heat_map_errors_name_the_field() {
    let hm = |x: Vec<f64>, y: Vec<f64>, z: Vec<Vec<f64>>| -> Figure {
        HeatMap::new("h", x, y, z).into()
    };
    check(hm(vec![], vec![1.0], vec![]), empty("x"));
    check(
        hm(vec![1.0, 1.0], vec![1.0], vec![vec![1.0], vec![1.0]]),
        Error::NotIncreasing {
            field: "x".into(),
            index: 1,
        },
    );
    check(
        hm(vec![1.0, 2.0], vec![1.0], vec![vec![1.0]]),
        Error::LengthMismatch {
            field: "z".into(),
            expected: 2,
            found: 1,
        },
    );
    check(
        hm(vec![1.0], vec![1.0, 2.0], vec![vec![1.0]]),
        Error::LengthMismatch {
            field: "z[0]".into(),
            expected: 2,
            found: 1,
        },
    );
    check(
        hm(vec![1.0], vec![1.0], vec![vec![f64::NAN]]),
        Error::NoFiniteData { field: "z".into() },
    );
}

#[test]
fn bode_and_histogram_errors_name_the_field() {
    check(BodePlot::new("b").into(), empty("traces"));
    check(
        BodePlot::new("b")
            .trace(BodeTrace::new(
                "a",
                vec![1.0, 2.0],
                vec![0.0, 1.0],
                vec![0.0],
            ))
            .into(),
        Error::LengthMismatch {
            field: "traces[0].phase_deg".into(),
            expected: 2,
            found: 1,
        },
    );
    check(
        BodePlot::new("b")
            .trace(BodeTrace::new("a", vec![-1.0], vec![0.0], vec![0.0]))
            .into(),
        Error::NoFiniteData {
            field: "traces[0].magnitude_db".into(),
        },
    );
    check(Histogram::new("h", "x").into(), empty("series"));
    check(
        Histogram::new("h", "x")
            .series(HistogramSeries::new("a", vec![f64::NAN]))
            .into(),
        Error::NoFiniteData {
            field: "series[0].values".into(),
        },
    );
    check(
        Histogram::new("h", "x")
            .series(HistogramSeries::new("a", vec![1.0]))
            .bins(Bins::Count(0))
            .into(),
        Error::OutOfRange {
            field: "bins".into(),
            value: 0.0,
            min: 1.0,
            max: 10_000.0,
        },
    );
    check(
        Histogram::new("h", "x")
            .series(HistogramSeries::new("a", vec![1.0]))
            .bins(Bins::Width(-1.0))
            .into(),
        Error::NonPositive {
            field: "bins".into(),
            value: -1.0,
        },
    );
}

#[test]
fn sizes_and_formats() {
    let fig = one(vec![0.0, 1.0], vec![0.0, 1.0]);
    assert!(matches!(
        render(&fig, Format::Png, Size::new(10, 10)),
        Err(Error::InvalidSize {
            width: 10,
            height: 10,
            ..
        })
    ));
    assert_eq!(Format::from_path(Path::new("out/fig.SVG")), Ok(Format::Svg));
    assert_eq!(Format::from_path(Path::new("fig.png")), Ok(Format::Png));
    assert_eq!(
        Format::from_path(Path::new("fig.pdf")),
        Err(Error::UnsupportedFormat {
            extension: "pdf".into()
        })
    );
    assert_eq!(
        Format::from_path(Path::new("fig")),
        Err(Error::UnsupportedFormat {
            extension: "".into()
        })
    );
    let msg = Error::Empty {
        field: "panels[0].traces".into(),
    }
    .to_string();
    assert_eq!(msg, "panels[0].traces is empty");
}
