//! Heat maps over a gain grid, e.g. rise time over (K, ℓ) with the cells
//! that are unstable or violate a constraint given as NaN and drawn grey.

use crate::axis::Axis;
use crate::error::{Error, Result};
use crate::frame::{
    Frame, HALO, INK, LegendEntry, MarkerKind, Sample, Theme, draw_legend_rows, legend_rows,
};
use crate::geom::Rect;
use crate::layout::{check_finite, check_range, check_xy, data_range, fit_x};
use crate::line::Curve;
use crate::scene::{HAlign, Rgba, Scene, Shape, VAlign};
use crate::style::{Color, LineStyle, Scale};

/// A labelled point drawn over a heat map, e.g. the optimum.
#[derive(Debug, Clone, PartialEq)]
pub struct PointMarker {
    /// Legend text, e.g. "optimum (K = 480, ℓ = 28)".
    pub label: String,
    /// x in data units.
    pub x: f64,
    /// y in data units.
    pub y: f64,
}

impl PointMarker {
    /// A marker at (x, y).
    pub fn new(label: impl Into<String>, x: f64, y: f64) -> Self {
        Self {
            label: label.into(),
            x,
            y,
        }
    }
}

/// Values on a rectilinear grid, drawn as coloured cells with a colour bar.
///
/// `z[i][j]` is the value at `(x[i], y[j])`: the outer index runs along x.
/// Cells extend half-way to their neighbours. NaN and infinite values are
/// drawn grey and named `nan_label` in the legend.
///
/// ```
/// use piezogrip_plot::{render_png, HeatMap, PointMarker, Size, Curve};
///
/// let gains = vec![100.0, 200.0, 300.0, 400.0];
/// let rate_gains = vec![0.0, 10.0, 20.0, 30.0];
/// // z[i][j] at (gains[i], rate_gains[j]); NaN where the tuner found overshoot.
/// let rise_ms: Vec<Vec<f64>> = gains
///     .iter()
///     .map(|k| rate_gains.iter().map(|l| if l * 15.0 < *k { f64::NAN } else { 3e4 / k + l }).collect())
///     .collect();
/// let map = HeatMap::new("Rise time over the gain plane", gains, rate_gains, rise_ms)
///     .labels("Gain K", "Rate gain ℓ", "Rise time (ms)")
///     .overlay(Curve::new("zero-overshoot boundary", vec![100.0, 400.0], vec![6.7, 26.7]))
///     .point(PointMarker::new("optimum", 400.0, 30.0));
/// let png = render_png(&map.into(), Size::new(800, 560))?;
/// assert_eq!(&png[1..4], b"PNG");
/// # Ok::<(), piezogrip_plot::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    /// Figure title.
    pub title: String,
    /// x-axis label, e.g. "Gain K".
    pub x_label: String,
    /// y-axis label, e.g. "Rate gain ℓ".
    pub y_label: String,
    /// Colour-bar label with quantity and unit, e.g. "Rise time (ms)".
    pub z_label: String,
    /// Cell centres along x, strictly increasing.
    pub x: Vec<f64>,
    /// Cell centres along y, strictly increasing.
    pub y: Vec<f64>,
    /// Values, `z.len() == x.len()`, `z[i].len() == y.len()`.
    pub z: Vec<Vec<f64>>,
    /// x-axis scale (log spaces cells geometrically).
    pub x_scale: Scale,
    /// y-axis scale.
    pub y_scale: Scale,
    /// Colour range; `None` spans the finite values. Values outside clamp.
    pub z_range: Option<(f64, f64)>,
    /// Legend text for NaN cells.
    pub nan_label: String,
    /// Polylines over the cells, e.g. the zero-overshoot boundary.
    pub overlays: Vec<Curve>,
    /// Marked points, e.g. the optimum.
    pub points: Vec<PointMarker>,
}

impl HeatMap {
    /// A heat map of `z` over `x` × `y`.
    pub fn new(title: impl Into<String>, x: Vec<f64>, y: Vec<f64>, z: Vec<Vec<f64>>) -> Self {
        Self {
            title: title.into(),
            x_label: String::new(),
            y_label: String::new(),
            z_label: String::new(),
            x,
            y,
            z,
            x_scale: Scale::Linear,
            y_scale: Scale::Linear,
            z_range: None,
            nan_label: "infeasible / unstable".into(),
            overlays: Vec::new(),
            points: Vec::new(),
        }
    }

    /// Sets the three axis labels.
    pub fn labels(
        mut self,
        x: impl Into<String>,
        y: impl Into<String>,
        z: impl Into<String>,
    ) -> Self {
        self.x_label = x.into();
        self.y_label = y.into();
        self.z_label = z.into();
        self
    }

    /// Adds an overlay polyline.
    pub fn overlay(mut self, trace: Curve) -> Self {
        self.overlays.push(trace);
        self
    }

    /// Adds a marked point.
    pub fn point(mut self, point: PointMarker) -> Self {
        self.points.push(point);
        self
    }

    /// Fixes the colour range.
    pub fn z_range(mut self, lo: f64, hi: f64) -> Self {
        self.z_range = Some((lo, hi));
        self
    }

    /// Checks the figure can be drawn; [`crate::render`] calls this first.
    pub fn validate(&self) -> Result<()> {
        for (name, v, scale) in [("x", &self.x, self.x_scale), ("y", &self.y, self.y_scale)] {
            if v.is_empty() {
                return Err(Error::Empty { field: name.into() });
            }
            for (i, &c) in v.iter().enumerate() {
                check_finite(format!("{name}[{i}]"), c)?;
                if scale == Scale::Log && c <= 0.0 {
                    return Err(Error::NonPositive {
                        field: format!("{name}[{i}] (log scale)"),
                        value: c,
                    });
                }
                if i > 0 && c <= v[i - 1] {
                    return Err(Error::NotIncreasing {
                        field: name.into(),
                        index: i,
                    });
                }
            }
        }
        if self.z.len() != self.x.len() {
            return Err(Error::LengthMismatch {
                field: "z".into(),
                expected: self.x.len(),
                found: self.z.len(),
            });
        }
        for (i, col) in self.z.iter().enumerate() {
            if col.len() != self.y.len() {
                return Err(Error::LengthMismatch {
                    field: format!("z[{i}]"),
                    expected: self.y.len(),
                    found: col.len(),
                });
            }
        }
        if !self.z.iter().flatten().any(|v| v.is_finite()) {
            return Err(Error::NoFiniteData { field: "z".into() });
        }
        check_range("z_range", self.z_range, Scale::Linear)?;
        for (i, o) in self.overlays.iter().enumerate() {
            check_xy(&format!("overlays[{i}]"), &o.x, &o.y)?;
        }
        for (i, p) in self.points.iter().enumerate() {
            check_finite(format!("points[{i}].x"), p.x)?;
            check_finite(format!("points[{i}].y"), p.y)?;
        }
        Ok(())
    }

    pub(crate) fn draw(&self, sc: &mut Scene) {
        let t = Theme::new(sc.width, sc.height);
        let (w, h) = (sc.width as f64, sc.height as f64);
        let top = t.title(sc, &self.title) + 0.3 * t.tick_em;

        let xe = edges(&self.x, self.x_scale);
        let ye = edges(&self.y, self.y_scale);
        let (zlo, zhi) = match self.z_range {
            Some(r) => r,
            None => {
                let (lo, hi) = data_range(self.z.iter().flatten().copied(), Scale::Linear)
                    .unwrap_or((0.0, 1.0));
                crate::axis::padded_range(lo, hi, 0.0, Scale::Linear)
            }
        };
        let any_nan = self.z.iter().flatten().any(|v| !v.is_finite());

        let mut legend = Vec::new();
        if any_nan {
            legend.push(LegendEntry {
                sample: Sample::Swatch(Color::NAN_GREY, 1.0),
                label: self.nan_label.clone(),
            });
        }
        let overlay_colors = [
            Color::rgb(0xff, 0xff, 0xff),
            Color::rgb(0xd5, 0x5e, 0x00),
            Color::rgb(0x56, 0xb4, 0xe9),
        ];
        for (i, o) in self.overlays.iter().enumerate() {
            let c = o.color.unwrap_or(overlay_colors[i % overlay_colors.len()]);
            legend.push(LegendEntry {
                sample: Sample::Halo(c, o.style, t.line_width),
                label: o.label.clone(),
            });
        }
        for p in &self.points {
            legend.push(LegendEntry {
                sample: Sample::Marker(MarkerKind::Diamond, Color::rgb(0xd5, 0x5e, 0x00)),
                label: p.label.clone(),
            });
        }
        legend.retain(|e| !e.label.is_empty());
        let legend_w = w - 2.0 * t.margin;
        let legend_h = if legend.is_empty() {
            0.0
        } else {
            let rows = legend_rows(&legend, legend_w, &t).len() as f64;
            rows * t.line_height(t.legend_em) + 0.6 * t.tick_em
        };

        // Colour bar geometry (right of the plot).
        let z_axis_target = t.y_tick_target(h - top - t.margin - t.x_axis_room(true) - legend_h);
        let z_axis = Axis::new(zlo, zhi, Scale::Linear, z_axis_target);
        let bar_gap = 1.4 * t.tick_em;
        let bar_w = 1.3 * t.tick_em;
        let z_room = bar_gap
            + bar_w
            + t.tick_len
            + 0.4 * t.tick_em
            + t.tick_label_width(&z_axis)
            + 0.7 * t.label_em
            + t.label_em;

        let bottom = h - t.margin - t.x_axis_room(true) - legend_h;
        let y_axis = Axis::new(
            ye[0],
            ye[ye.len() - 1],
            self.y_scale,
            t.y_tick_target(bottom - top),
        );
        let left = t.y_axis_room(t.tick_label_width(&y_axis));
        let (x0, x1, x_axis) = fit_x(&t, w, left, z_room, (xe[0], xe[xe.len() - 1]), self.x_scale);
        let rect = Rect::new(x0, top, x1, bottom);
        let mut f = Frame::new(rect, x_axis, y_axis, t);

        // Cells, widened by half a pixel so anti-aliased viewers show no seams.
        for (i, col) in self.z.iter().enumerate() {
            let (ax, bx) = (f.x_px(xe[i]), f.x_px(xe[i + 1]));
            for (j, &v) in col.iter().enumerate() {
                let (ay, by) = (f.y_px(ye[j + 1]), f.y_px(ye[j]));
                let color = if v.is_finite() {
                    viridis(((v - zlo) / (zhi - zlo)).clamp(0.0, 1.0))
                } else {
                    Color::NAN_GREY
                };
                sc.push(Shape::FillRect {
                    a: (ax, ay),
                    b: ((bx + 0.5).min(rect.x1), (by + 0.5).min(rect.y1)),
                    color: Rgba::solid(color),
                });
            }
        }
        for (i, o) in self.overlays.iter().enumerate() {
            let c = o.color.unwrap_or(overlay_colors[i % overlay_colors.len()]);
            let pts = o.points();
            // A dark halo keeps a light line readable over yellow cells.
            f.series(
                sc,
                &pts,
                Rgba::solid(HALO),
                LineStyle::Solid,
                t.line_width * 2.2,
            );
            f.series(sc, &pts, Rgba::solid(c), o.style, t.line_width);
        }
        for p in &self.points {
            f.marker(
                sc,
                (p.x, p.y),
                MarkerKind::Diamond,
                Color::rgb(0xd5, 0x5e, 0x00),
                1.2,
            );
        }
        f.axes(sc, Some(&self.x_label), &self.y_label, true);

        // Colour bar.
        let bx0 = x1 + bar_gap;
        let bx1 = bx0 + bar_w;
        let steps = ((bottom - top) / 2.0).clamp(16.0, 160.0) as usize;
        for k in 0..steps {
            let (a, b) = (k as f64 / steps as f64, (k + 1) as f64 / steps as f64);
            let ya = bottom - b * (bottom - top);
            let yb = bottom - a * (bottom - top);
            sc.push(Shape::FillRect {
                a: (bx0, ya),
                b: (bx1, yb + 0.5),
                color: Rgba::solid(viridis((a + b) / 2.0)),
            });
        }
        let ink = Rgba::solid(INK);
        sc.push(Shape::StrokeRect {
            a: (bx0, top),
            b: (bx1, bottom),
            color: ink,
            width: t.s.max(0.5),
        });
        let mut widest = 0f64;
        for tick in &z_axis.ticks {
            let y = bottom - z_axis.fraction(tick.value) * (bottom - top);
            sc.line((bx1, y), (bx1 + t.tick_len, y), ink, t.s.max(0.5));
            widest = widest.max(crate::scene::text_width(&tick.label, t.tick_em));
            sc.text(
                tick.label.clone(),
                (bx1 + t.tick_len + 0.4 * t.tick_em, y),
                t.tick_em,
                HAlign::Left,
                VAlign::Center,
                false,
                INK,
            );
        }
        let zx = bx1 + t.tick_len + 0.4 * t.tick_em + widest + 0.7 * t.label_em;
        sc.text(
            self.z_label.clone(),
            (zx, (top + bottom) / 2.0),
            t.label_em,
            HAlign::Center,
            VAlign::Top,
            true,
            INK,
        );

        let ly = h - t.margin - legend_h + 0.6 * t.tick_em;
        draw_legend_rows(
            sc,
            &legend,
            (x0 + x1) / 2.0,
            ly,
            (t.margin, w - t.margin),
            &t,
        );
    }
}

/// Cell edges: midpoints between centres (geometric on log axes), the outer
/// edges half a spacing beyond the end centres.
fn edges(c: &[f64], scale: Scale) -> Vec<f64> {
    let fwd = |v: f64| if scale == Scale::Log { v.log10() } else { v };
    let inv = |v: f64| {
        if scale == Scale::Log {
            10f64.powf(v)
        } else {
            v
        }
    };
    let t: Vec<f64> = c.iter().map(|&v| fwd(v)).collect();
    if t.len() == 1 {
        // One centre: half a decade (log) or 10 % of the value (0.5 at zero).
        let half = if scale == Scale::Log || t[0] == 0.0 {
            0.5
        } else {
            0.1 * t[0].abs()
        };
        return vec![inv(t[0] - half), inv(t[0] + half)];
    }
    let mut e = Vec::with_capacity(t.len() + 1);
    e.push(t[0] - (t[1] - t[0]) / 2.0);
    for w in t.windows(2) {
        e.push((w[0] + w[1]) / 2.0);
    }
    let n = t.len();
    e.push(t[n - 1] + (t[n - 1] - t[n - 2]) / 2.0);
    e.into_iter().map(inv).collect()
}

/// The viridis colour map (matplotlib's, 11 stops, linear in between).
pub(crate) fn viridis(t: f64) -> Color {
    const STOPS: [(u8, u8, u8); 11] = [
        (0x44, 0x01, 0x54),
        (0x48, 0x24, 0x75),
        (0x41, 0x44, 0x87),
        (0x35, 0x5f, 0x8d),
        (0x2a, 0x78, 0x8e),
        (0x21, 0x91, 0x8c),
        (0x22, 0xa8, 0x84),
        (0x44, 0xbf, 0x70),
        (0x7a, 0xd1, 0x51),
        (0xbd, 0xdf, 0x26),
        (0xfd, 0xe7, 0x25),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let pos = t * 10.0;
    let i = (pos.floor() as usize).min(9);
    let f = pos - i as f64;
    let lerp = |a: u8, b: u8| (a as f64 + f * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    Color::rgb(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}
