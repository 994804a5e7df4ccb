//! # piezogrip-plot: figures from data
//!
//! This crate turns plain numbers (`Vec<f64>`, `(re, im)` pairs) into SVG or
//! PNG figures for the PVDF rate-feedback gripper work: the step responses,
//! root loci, gain maps, Bode plots, fit residuals and robustness histograms
//! that the thesis draws in Chapters III–IV. It is the `plot` room of the
//! workspace: `cli` and `dashboard` call it, and it calls no other piezogrip crate.
//!
//! **It computes no control math and does no I/O.** It never simulates a
//! response, finds a pole or a margin: those arrive as data from `lti`, `sim`,
//! `tune` and `ident`. It only computes drawing things — axis ranges, ticks,
//! histogram bins, cell edges, colours, where the legend goes. It returns bytes
//! (`String` for SVG, `Vec<u8>` for PNG); writing files is the caller's job.
//!
//! ## Figure kinds
//!
//! | figure | type | thesis example |
//! |---|---|---|
//! | time responses, stacked panels, XY and log-x plots, residuals | [`LinePlot`] of [`Panel`]s of [`Curve`]s | Figs. 18, 20, 24, 25 |
//! | root loci, superimposed, zoomable, constant-ζ rays | [`RootLocusPlot`] of [`Locus`]es | Fig. 26 |
//! | gain maps with infeasible (NaN) cells | [`HeatMap`] | — (the tuner's K × ℓ sweeps) |
//! | Bode magnitude / phase with margins | [`BodePlot`] of [`BodeTrace`]s | — |
//! | distributions | [`Histogram`] of [`HistogramSeries`] | — (robust tuning) |
//!
//! Wrap any of them in a [`Figure`] (every type converts with `.into()`) and
//! call [`render`], or [`render_svg`] / [`render_png`]:
//!
//! ```
//! use piezogrip_plot::{render, Band, Figure, Format, LinePlot, Panel, RefLine, Size, Curve};
//!
//! let t: Vec<f64> = (0..=500).map(|i| i as f64 * 1e-3).collect();
//! let y: Vec<f64> = t.iter().map(|t| 2.7 * (1.0 - (-t / 0.03_f64).exp())).collect();
//! let fig: Figure = LinePlot::new("Step response, K = 300, ℓ = 25", "Time (s)")
//!     .panel(
//!         Panel::new("Force (N)")
//!             .trace(Curve::new("K = 300, ℓ = 25", t, y))
//!             .setpoint(2.7, "setpoint")
//!             .band(Band::new(2.7, 0.02 * 2.7, "±2 % band")),
//!     )
//!     .x_marker(RefLine::new(0.1, "contact"))
//!     .into();
//! let svg = render(&fig, Format::Svg, Size::default())?;
//! assert!(std::str::from_utf8(&svg).unwrap().contains("±2 % band"));
//! # Ok::<(), piezogrip_plot::Error>(())
//! ```
//!
//! ## Invariants
//!
//! * No control math: inputs are data; outputs are pictures of those data.
//! * No I/O: no file, network, environment or font lookups. Text is set in
//!   DejaVu Sans compiled into the crate (`assets/`), so PNGs render the same
//!   on a bare machine. SVG text is real `<text>` naming "DejaVu Sans, sans-serif".
//! * Never panics on data: empty or mismatched lists, all-NaN data and
//!   non-finite limits are an [`Error`] naming the field; NaN points inside a
//!   trace leave gaps; constant data get a padded range.
//! * Deterministic: the same figure gives the same bytes.
//! * Everything drawn is clipped to its plot area (plotters itself does not clip).
//!
//! ## Reading SVG output in tests
//!
//! Data are `<polyline>` elements stroked in the trace colour (see
//! [`PALETTE`] and [`Color::to_hex`]); a solid trace without NaN gaps is
//! exactly one polyline. Axes, ticks, grid and legend samples are
//! `<line>`/`<rect>` elements, so counting polylines of a colour counts trace
//! pieces. Plot areas are the unfilled `<rect>`s stroked `#222222`. All text is
//! `<text>`. Coordinates are in quarter pixels (`viewBox` is 4 × the size).

mod axis;
mod bode;
mod error;
mod frame;
mod geom;
mod heatmap;
mod histogram;
mod layout;
mod line;
mod locus;
pub mod presets;
mod scene;
mod style;

use std::path::Path;

pub use bode::{BodePlot, BodeTrace, GainMargin, Margins, PhaseMargin};
pub use error::{Error, Result};
pub use heatmap::{HeatMap, PointMarker};
pub use histogram::{Bins, Histogram, HistogramSeries};
pub use line::{Curve, LinePlot, Panel};
pub use locus::{GainPoints, Locus, RootLocusPlot};
pub use style::{Band, Color, LegendPosition, LineStyle, PALETTE, RefLine, Scale, palette};

/// Output file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// Scalable vector graphics; the bytes are UTF-8.
    Svg,
    /// 8-bit RGB PNG.
    Png,
}

impl Format {
    /// The format named by a path's extension (`.svg` or `.png`, any case).
    pub fn from_path(path: &Path) -> Result<Format> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "svg" => Ok(Format::Svg),
            "png" => Ok(Format::Png),
            _ => Err(Error::UnsupportedFormat { extension: ext }),
        }
    }

    /// The usual file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Svg => "svg",
            Format::Png => "png",
        }
    }
}

/// Figure size in pixels: the PNG's size, and the SVG's `width`/`height`
/// (its `viewBox` is in quarter pixels, so coordinates read 4× larger).
/// Text and line widths scale with the size, relative to the default 960 × 640.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Size {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl Size {
    /// Smallest width drawn.
    pub const MIN_WIDTH: u32 = 240;
    /// Smallest height drawn.
    pub const MIN_HEIGHT: u32 = 160;
    /// Largest width or height drawn.
    pub const MAX_SIDE: u32 = 10_000;

    /// A size of `width × height` pixels.
    pub const fn new(width: u32, height: u32) -> Self {
        Self { width, height }
    }

    /// Checks the size is within [`Size::MIN_WIDTH`]…[`Size::MAX_SIDE`].
    pub fn validate(self) -> Result<()> {
        if self.width < Self::MIN_WIDTH
            || self.height < Self::MIN_HEIGHT
            || self.width > Self::MAX_SIDE
            || self.height > Self::MAX_SIDE
        {
            return Err(Error::InvalidSize {
                width: self.width,
                height: self.height,
                min_width: Self::MIN_WIDTH,
                min_height: Self::MIN_HEIGHT,
                max_side: Self::MAX_SIDE,
            });
        }
        Ok(())
    }
}

impl Default for Size {
    /// 960 × 640.
    fn default() -> Self {
        Self::new(960, 640)
    }
}

/// Any figure this crate draws.
#[derive(Debug, Clone, PartialEq)]
pub enum Figure {
    /// Time responses, stacked panels, XY plots, residuals.
    Line(LinePlot),
    /// Root loci.
    RootLocus(RootLocusPlot),
    /// Heat maps.
    HeatMap(HeatMap),
    /// Bode plots.
    Bode(BodePlot),
    /// Histograms.
    Histogram(Histogram),
}

impl Figure {
    /// The figure's title.
    pub fn title(&self) -> &str {
        match self {
            Figure::Line(p) => &p.title,
            Figure::RootLocus(p) => &p.title,
            Figure::HeatMap(p) => &p.title,
            Figure::Bode(p) => &p.title,
            Figure::Histogram(p) => &p.title,
        }
    }

    /// Checks the figure can be drawn, without drawing it.
    pub fn validate(&self) -> Result<()> {
        match self {
            Figure::Line(p) => p.validate(),
            Figure::RootLocus(p) => p.validate(),
            Figure::HeatMap(p) => p.validate(),
            Figure::Bode(p) => p.validate(),
            Figure::Histogram(p) => p.validate(),
        }
    }

    fn scene(&self, size: Size) -> Result<scene::Scene> {
        size.validate()?;
        self.validate()?;
        let mut sc = scene::Scene::new(size.width, size.height);
        match self {
            Figure::Line(p) => p.draw(&mut sc),
            Figure::RootLocus(p) => p.draw(&mut sc),
            Figure::HeatMap(p) => p.draw(&mut sc),
            Figure::Bode(p) => p.draw(&mut sc),
            Figure::Histogram(p) => p.draw(&mut sc),
        }
        Ok(sc)
    }
}

macro_rules! into_figure {
    ($($t:ident => $v:ident),*) => {$(
        impl From<$t> for Figure {
            fn from(p: $t) -> Figure {
                Figure::$v(p)
            }
        }
    )*};
}
into_figure!(LinePlot => Line, RootLocusPlot => RootLocus, HeatMap => HeatMap, BodePlot => Bode, Histogram => Histogram);

/// Draws `figure` at `size` in `format`. SVG bytes are UTF-8.
pub fn render(figure: &Figure, format: Format, size: Size) -> Result<Vec<u8>> {
    match format {
        Format::Svg => render_svg(figure, size).map(String::into_bytes),
        Format::Png => render_png(figure, size),
    }
}

/// Draws `figure` as an SVG document.
pub fn render_svg(figure: &Figure, size: Size) -> Result<String> {
    figure.scene(size)?.to_svg()
}

/// Draws `figure` as a PNG image of exactly `size`.
pub fn render_png(figure: &Figure, size: Size) -> Result<Vec<u8>> {
    figure.scene(size)?.to_png()
}
