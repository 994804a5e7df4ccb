//! Line figures: time responses, stacked panels sharing an x axis, XY plots
//! with log axes, and residual plots.
//!
//! One type, [`LinePlot`], covers them all: a time response is a `LinePlot`
//! whose x is time; thesis Fig. 25 a/b/c is three [`Panel`]s; a simulator
//! trace is force / control / duty panels; "rise time against sample rate" is
//! one panel with `x_scale = Scale::Log` and a horizontal [`RefLine`] for the
//! analog controller.

use crate::error::{Error, Result};
use crate::frame::{Frame, INK, REF_GREY, Sample, Theme};
use crate::geom::Rect;
use crate::layout::{
    check_finite, check_log_data, check_range, check_xy, data_range, fit_x, resolve_range,
};
use crate::scene::{Rgba, Scene};
use crate::style::{Band, Color, LegendPosition, LineStyle, RefLine, Scale, palette};

/// One named data series.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// Legend text, e.g. "K = 300, ℓ = 25"; empty keeps it out of the legend.
    pub label: String,
    /// Abscissae (e.g. time in s). NaN entries make gaps.
    pub x: Vec<f64>,
    /// Ordinates, as long as `x`. NaN entries make gaps.
    pub y: Vec<f64>,
    /// Line or point style.
    pub style: LineStyle,
    /// Colour; `None` takes the palette colour for the trace's index.
    pub color: Option<Color>,
}

impl Curve {
    /// A solid trace in the default colour.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            label: label.into(),
            x,
            y,
            style: LineStyle::Solid,
            color: None,
        }
    }

    /// Sets the line style.
    pub fn style(mut self, style: LineStyle) -> Self {
        self.style = style;
        self
    }

    /// Sets an explicit colour.
    pub fn color(mut self, color: Color) -> Self {
        self.color = Some(color);
        self
    }

    pub(crate) fn validate(&self, field: &str) -> Result<()> {
        check_xy(field, &self.x, &self.y)
    }

    pub(crate) fn points(&self) -> Vec<(f64, f64)> {
        self.x.iter().copied().zip(self.y.iter().copied()).collect()
    }
}

/// One plot area of a [`LinePlot`], with its own y axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// A caption above the panel, e.g. "a) undamped response"; may be empty.
    pub title: String,
    /// y-axis label with quantity and unit, e.g. "Force signal (V)".
    pub y_label: String,
    /// y-axis scale.
    pub y_scale: Scale,
    /// Visible y range; `None` fits the data (and any setpoint, band and lines).
    pub y_range: Option<(f64, f64)>,
    /// The data series; at least one.
    pub traces: Vec<Curve>,
    /// A dashed horizontal setpoint line.
    pub setpoint: Option<RefLine>,
    /// A shaded band, e.g. the ±2 % settling band around the final value.
    pub band: Option<Band>,
    /// Further horizontal reference lines (dotted grey), e.g. a zero line or
    /// an analog controller's rise time.
    pub h_lines: Vec<RefLine>,
    /// Legend placement.
    pub legend: LegendPosition,
}

impl Panel {
    /// An empty panel with the given y-axis label.
    pub fn new(y_label: impl Into<String>) -> Self {
        Self {
            title: String::new(),
            y_label: y_label.into(),
            y_scale: Scale::Linear,
            y_range: None,
            traces: Vec::new(),
            setpoint: None,
            band: None,
            h_lines: Vec::new(),
            legend: LegendPosition::Auto,
        }
    }

    /// Adds a trace.
    pub fn trace(mut self, trace: Curve) -> Self {
        self.traces.push(trace);
        self
    }

    /// Sets the caption shown above the panel.
    pub fn title(mut self, title: impl Into<String>) -> Self {
        self.title = title.into();
        self
    }

    /// Sets the setpoint line.
    pub fn setpoint(mut self, value: f64, label: impl Into<String>) -> Self {
        self.setpoint = Some(RefLine::new(value, label));
        self
    }

    /// Sets the shaded band.
    pub fn band(mut self, band: Band) -> Self {
        self.band = Some(band);
        self
    }

    /// Adds a horizontal reference line.
    pub fn h_line(mut self, line: RefLine) -> Self {
        self.h_lines.push(line);
        self
    }

    /// Fixes the visible y range.
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// Sets the y-axis scale.
    pub fn y_scale(mut self, scale: Scale) -> Self {
        self.y_scale = scale;
        self
    }

    /// Sets the legend placement.
    pub fn legend(mut self, legend: LegendPosition) -> Self {
        self.legend = legend;
        self
    }
}

/// Stacked panels sharing one x axis (a single panel for an ordinary plot).
///
/// Thesis Fig. 25 a/b/c as three panels, an XY plot on a log axis, and a
/// fit check with residuals:
///
/// ```
/// use piezogrip_plot::{render_svg, LinePlot, LineStyle, Panel, RefLine, Scale, Size, Curve};
///
/// let t: Vec<f64> = (0..=300).map(|i| i as f64 * 5e-3).collect();
/// let resp = |tau: f64| t.iter().map(|t| 0.12 * (1.0 - (-t / tau).exp())).collect::<Vec<_>>();
/// let fig25 = LinePlot::new("Theoretical speed enhancement", "Time (s)")
///     .panel(Panel::new("Force signal (V)").title("a) K = 500, ℓ = 0").trace(Curve::new("K = 500, ℓ = 0", t.clone(), resp(0.2))))
///     .panel(Panel::new("Force signal (V)").title("b) K = 500, ℓ = 30").trace(Curve::new("K = 500, ℓ = 30", t.clone(), resp(0.02))))
///     .panel(Panel::new("Force signal (V)").title("c) K = 80, ℓ = 0").trace(Curve::new("K = 80, ℓ = 0", t.clone(), resp(0.15))));
/// render_svg(&fig25.into(), Size::new(960, 900))?;
///
/// let rates = vec![100.0, 1000.0, 10000.0];
/// let sweep = LinePlot::new("Rise time against sample rate", "Sample rate (Hz)")
///     .x_scale(Scale::Log)
///     .panel(
///         Panel::new("Rise time (ms)")
///             .trace(Curve::new("digital PD", rates, vec![100.0, 64.0, 60.4]).style(LineStyle::LinePoints))
///             .h_line(RefLine::new(60.0, "analog controller")),
///     );
/// render_svg(&sweep.into(), Size::default())?;
///
/// let fit = LinePlot::new("Model fit", "Time (s)")
///     .panel(Panel::new("Force signal (V)").trace(Curve::new("measured", t.clone(), resp(0.05)).style(LineStyle::Points)))
///     .panel(Panel::residuals("Residual (V)", t.clone(), vec![0.001; t.len()]));
/// render_svg(&fit.into(), Size::default())?;
/// # Ok::<(), piezogrip_plot::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlot {
    /// Figure title.
    pub title: String,
    /// x-axis label with quantity and unit, e.g. "Time (s)".
    pub x_label: String,
    /// x-axis scale (shared by all panels).
    pub x_scale: Scale,
    /// Visible x range; `None` fits all panels' data.
    pub x_range: Option<(f64, f64)>,
    /// Vertical marker lines drawn through every panel (e.g. contact time);
    /// labelled in the first panel's legend.
    pub x_markers: Vec<RefLine>,
    /// The panels, top to bottom; at least one.
    pub panels: Vec<Panel>,
}

impl LinePlot {
    /// A figure with no panels yet.
    pub fn new(title: impl Into<String>, x_label: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            x_scale: Scale::Linear,
            x_range: None,
            x_markers: Vec::new(),
            panels: Vec::new(),
        }
    }

    /// Residuals against x as points, with a zero line: the lower half of a
    /// fit check (the upper half, data vs model, is an ordinary panel).
    pub fn residuals(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        x: Vec<f64>,
        residuals: Vec<f64>,
    ) -> Self {
        Self::new(title, x_label).panel(Panel::residuals(y_label, x, residuals))
    }

    /// Adds a panel below the existing ones.
    pub fn panel(mut self, panel: Panel) -> Self {
        self.panels.push(panel);
        self
    }

    /// Sets the x-axis scale.
    pub fn x_scale(mut self, scale: Scale) -> Self {
        self.x_scale = scale;
        self
    }

    /// Fixes the visible x range.
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// Adds a vertical marker line through every panel.
    pub fn x_marker(mut self, marker: RefLine) -> Self {
        self.x_markers.push(marker);
        self
    }

    /// Checks the figure can be drawn; [`crate::render`] calls this first.
    pub fn validate(&self) -> Result<()> {
        if self.panels.is_empty() {
            return Err(Error::Empty {
                field: "panels".into(),
            });
        }
        check_range("x_range", self.x_range, self.x_scale)?;
        for (i, m) in self.x_markers.iter().enumerate() {
            check_finite(format!("x_markers[{i}].value"), m.value)?;
        }
        for (p, panel) in self.panels.iter().enumerate() {
            let pf = format!("panels[{p}]");
            if panel.traces.is_empty() {
                return Err(Error::Empty {
                    field: format!("{pf}.traces"),
                });
            }
            check_range(&format!("{pf}.y_range"), panel.y_range, panel.y_scale)?;
            for (t, tr) in panel.traces.iter().enumerate() {
                tr.validate(&format!("{pf}.traces[{t}]"))?;
            }
            if let Some(sp) = &panel.setpoint {
                check_finite(format!("{pf}.setpoint.value"), sp.value)?;
            }
            if let Some(b) = &panel.band {
                check_finite(format!("{pf}.band.centre"), b.centre)?;
                check_finite(format!("{pf}.band.half_width"), b.half_width)?;
                if b.half_width < 0.0 {
                    return Err(Error::OutOfRange {
                        field: format!("{pf}.band.half_width"),
                        value: b.half_width,
                        min: 0.0,
                        max: f64::INFINITY,
                    });
                }
            }
            for (i, l) in panel.h_lines.iter().enumerate() {
                check_finite(format!("{pf}.h_lines[{i}].value"), l.value)?;
            }
            let ys = panel.traces.iter().flat_map(|t| t.y.iter().copied());
            check_log_data(&format!("{pf}.traces[..].y"), ys, panel.y_scale)?;
        }
        let xs = self
            .panels
            .iter()
            .flat_map(|p| p.traces.iter())
            .flat_map(|t| t.x.iter().copied());
        check_log_data("panels[..].traces[..].x", xs, self.x_scale)?;
        Ok(())
    }

    pub(crate) fn draw(&self, sc: &mut Scene) {
        draw_line_plot(self, sc, &[], &[]);
    }
}

impl Panel {
    /// A panel of residuals drawn as points around a zero line.
    pub fn residuals(y_label: impl Into<String>, x: Vec<f64>, residuals: Vec<f64>) -> Self {
        Panel::new(y_label)
            .trace(Curve::new("residual", x, residuals).style(LineStyle::Points))
            .h_line(RefLine::new(0.0, ""))
    }
}

/// Extra per-panel drawing for figure kinds built on `LinePlot` (Bode margins).
pub(crate) type Overlay<'a> = &'a dyn Fn(usize, &mut Frame, &mut Scene);

/// Draws `plot`; `overlays` add per-panel drawing and `extra_y[i]` values
/// panel `i`'s automatic y range must include.
pub(crate) fn draw_line_plot(
    plot: &LinePlot,
    sc: &mut Scene,
    overlays: &[Overlay<'_>],
    extra_y: &[Vec<f64>],
) {
    let t = Theme::new(sc.width, sc.height);
    let (w, h) = (sc.width as f64, sc.height as f64);
    let top = t.title(sc, &plot.title);

    // Shared x range.
    let any_points = plot
        .panels
        .iter()
        .flat_map(|p| &p.traces)
        .any(|tr| matches!(tr.style, LineStyle::Points | LineStyle::LinePoints));
    let xs = plot.panels.iter().flat_map(|p| &p.traces).flat_map(|tr| {
        tr.x.iter()
            .zip(&tr.y)
            .filter(|(_, y)| y.is_finite())
            .map(|(x, _)| *x)
    });
    let x_pad = if any_points { 0.03 } else { 0.0 };
    let x_range = resolve_range(
        plot.x_range,
        data_range(xs, plot.x_scale),
        x_pad,
        plot.x_scale,
    );

    // Vertical layout.
    let n = plot.panels.len() as f64;
    let caption_h = 1.35 * t.label_em;
    let gap = 0.9 * t.tick_em;
    let bottom = h - t.margin - t.x_axis_room(true);
    let captions: f64 = plot
        .panels
        .iter()
        .map(|p| if p.title.is_empty() { 0.0 } else { caption_h })
        .sum();
    let first_top = top
        + if plot.panels[0].title.is_empty() {
            0.3 * t.tick_em
        } else {
            0.0
        };
    let panel_h = ((bottom - first_top - captions - gap * (n - 1.0)) / n).max(20.0);

    // y axes first: their tick labels set the left margin.
    let mut rows = Vec::new();
    let mut y = first_top;
    for (i, p) in plot.panels.iter().enumerate() {
        if !p.title.is_empty() {
            y += caption_h;
        }
        let in_x = |x: f64| x >= x_range.0 && x <= x_range.1;
        let mut ys: Vec<f64> = p
            .traces
            .iter()
            .flat_map(|tr| {
                tr.x.iter()
                    .zip(&tr.y)
                    .filter(|(x, _)| in_x(**x))
                    .map(|(_, y)| *y)
            })
            .collect();
        if let Some(sp) = &p.setpoint {
            ys.push(sp.value);
        }
        if let Some(b) = &p.band {
            ys.push(b.centre - b.half_width);
            ys.push(b.centre + b.half_width);
        }
        ys.extend(p.h_lines.iter().map(|l| l.value));
        ys.extend(extra_y.get(i).into_iter().flatten().copied());
        let y_range = resolve_range(p.y_range, data_range(ys, p.y_scale), 0.06, p.y_scale);
        let axis =
            crate::axis::Axis::new(y_range.0, y_range.1, p.y_scale, t.y_tick_target(panel_h));
        rows.push((y, axis));
        y += panel_h + gap;
    }
    let tick_w = rows
        .iter()
        .map(|(_, a)| t.tick_label_width(a))
        .fold(0.0, f64::max);
    let (x0, x1, x_axis) = fit_x(&t, w, t.y_axis_room(tick_w), 0.0, x_range, plot.x_scale);

    let last = plot.panels.len() - 1;
    for (i, (p, (y0, y_axis))) in plot.panels.iter().zip(rows).enumerate() {
        let rect = Rect::new(x0, y0, x1, y0 + panel_h);
        let mut f = Frame::new(rect, x_axis.clone(), y_axis, t);
        f.y_tick_width = tick_w;
        f.grid(sc);
        let grey = Color::rgb(0x80, 0x80, 0x80);
        let ref_w = 1.4 * t.s;
        if let Some(b) = &p.band {
            f.h_band(
                sc,
                b.centre - b.half_width,
                b.centre + b.half_width,
                Rgba::alpha(grey, 0.18),
            );
        }
        for l in &p.h_lines {
            f.h_line(sc, l.value, REF_GREY, LineStyle::Dotted, ref_w);
        }
        for m in &plot.x_markers {
            f.v_line(sc, m.value, REF_GREY, LineStyle::DashDot, ref_w);
        }
        if let Some(sp) = &p.setpoint {
            f.h_line(sc, sp.value, INK, LineStyle::Dashed, ref_w);
        }
        for (k, tr) in p.traces.iter().enumerate() {
            let c = tr.color.unwrap_or_else(|| palette(k));
            f.series(sc, &tr.points(), Rgba::solid(c), tr.style, t.line_width);
            f.add_legend(Sample::Line(c, tr.style, t.line_width), tr.label.clone());
        }
        if let Some(sp) = &p.setpoint {
            f.add_legend(
                Sample::Line(INK, LineStyle::Dashed, ref_w),
                sp.label.clone(),
            );
        }
        if let Some(b) = &p.band {
            f.add_legend(Sample::Swatch(grey, 0.18), b.label.clone());
        }
        for l in &p.h_lines {
            f.add_legend(
                Sample::Line(REF_GREY, LineStyle::Dotted, ref_w),
                l.label.clone(),
            );
        }
        if i == 0 {
            for m in &plot.x_markers {
                f.add_legend(
                    Sample::Line(REF_GREY, LineStyle::DashDot, ref_w),
                    m.label.clone(),
                );
            }
        }
        for o in overlays {
            o(i, &mut f, sc);
        }
        let x_label = (i == last).then_some(plot.x_label.as_str());
        f.axes(sc, x_label, &p.y_label, i == last);
        if !p.title.is_empty() {
            f.caption(sc, &p.title);
        }
        f.draw_legend(sc, p.legend);
    }
}
