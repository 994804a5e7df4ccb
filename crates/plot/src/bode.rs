//! Bode plots: magnitude (dB) over phase (°) against log frequency (rad/s),
//! with the gain and phase margins drawn from values the caller computed.
//!
//! Margins are never computed here: `piezogrip-lti` finds them, this module
//! draws the classic construction — a vertical bar from 0 dB down to −GM at
//! the phase-crossover frequency, and one from −180° up to −180° + PM at the
//! gain-crossover frequency.

use crate::axis::{format_number, format_sig};
use crate::error::{Error, Result};
use crate::frame::{Frame, MarkerKind, Sample};
use crate::layout::{check_finite, check_range};
use crate::line::{Curve, LinePlot, Overlay, Panel, draw_line_plot};
use crate::scene::{Rgba, Scene};
use crate::style::{Color, LegendPosition, LineStyle, RefLine, Scale, palette};

/// A gain margin and where it is measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainMargin {
    /// Gain margin in dB (positive for a stable loop).
    pub margin_db: f64,
    /// Phase-crossover frequency in rad/s, where the phase is −180°.
    pub frequency: f64,
}

/// A phase margin and where it is measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseMargin {
    /// Phase margin in degrees (positive for a stable loop).
    pub margin_deg: f64,
    /// Gain-crossover frequency in rad/s, where the magnitude is 0 dB.
    pub frequency: f64,
}

/// Stability margins of one loop, as computed by the caller; either may be
/// absent (infinite gain margin, no gain crossover).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Margins {
    /// Gain margin, drawn on the magnitude panel.
    pub gain: Option<GainMargin>,
    /// Phase margin, drawn on the phase panel.
    pub phase: Option<PhaseMargin>,
}

/// One frequency response.
#[derive(Debug, Clone, PartialEq)]
pub struct BodeTrace {
    /// Legend text, e.g. "L(jω), K = 300, ℓ = 25".
    pub label: String,
    /// Frequencies in rad/s (positive; others are skipped).
    pub frequency: Vec<f64>,
    /// Magnitude in dB, one per frequency.
    pub magnitude_db: Vec<f64>,
    /// Phase in degrees, one per frequency (unwrapped as the caller likes).
    pub phase_deg: Vec<f64>,
    /// Line style.
    pub style: LineStyle,
    /// Colour; `None` takes the palette colour for the trace's index.
    pub color: Option<Color>,
    /// Margins to mark, in this trace's colour.
    pub margins: Option<Margins>,
}

impl BodeTrace {
    /// A response with no margins marked.
    pub fn new(
        label: impl Into<String>,
        frequency: Vec<f64>,
        magnitude_db: Vec<f64>,
        phase_deg: Vec<f64>,
    ) -> Self {
        Self {
            label: label.into(),
            frequency,
            magnitude_db,
            phase_deg,
            style: LineStyle::Solid,
            color: None,
            margins: None,
        }
    }

    /// Marks these margins.
    pub fn margins(mut self, margins: Margins) -> Self {
        self.margins = Some(margins);
        self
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
}

/// A Bode figure: magnitude panel above phase panel.
///
/// ```
/// use piezogrip_plot::{render_svg, BodePlot, BodeTrace, GainMargin, Margins, PhaseMargin, Size};
///
/// // Frequency response and margins come from piezogrip-lti.
/// let w: Vec<f64> = (0..=100).map(|i| 10f64.powf(i as f64 / 25.0)).collect();
/// let mag_db: Vec<f64> = w.iter().map(|w| 40.0 - 40.0 * w.log10()).collect();
/// let phase_deg: Vec<f64> = w.iter().map(|w| -90.0 - 2.0 * (w / 20.0).atan().to_degrees()).collect();
/// let margins = Margins {
///     gain: Some(GainMargin { margin_db: 12.0, frequency: 20.0 }),
///     phase: Some(PhaseMargin { margin_deg: 45.0, frequency: 10.0 }),
/// };
/// let bode = BodePlot::new("Loop gain, K = 300, ℓ = 25")
///     .trace(BodeTrace::new("L(jω)", w, mag_db, phase_deg).margins(margins));
/// let svg = render_svg(&bode.into(), Size::new(960, 760))?;
/// assert!(svg.contains("PM = 45.0° at 10.0 rad/s"));
/// # Ok::<(), piezogrip_plot::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct BodePlot {
    /// Figure title.
    pub title: String,
    /// Frequency-axis label; default "Frequency ω (rad/s)".
    pub frequency_label: String,
    /// Magnitude-axis label; default "Magnitude (dB)".
    pub magnitude_label: String,
    /// Phase-axis label; default "Phase (°)".
    pub phase_label: String,
    /// Visible frequency range in rad/s; `None` fits the data.
    pub frequency_range: Option<(f64, f64)>,
    /// The responses; at least one.
    pub traces: Vec<BodeTrace>,
}

impl BodePlot {
    /// A figure with no traces yet and default labels.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            frequency_label: "Frequency ω (rad/s)".into(),
            magnitude_label: "Magnitude (dB)".into(),
            phase_label: "Phase (°)".into(),
            frequency_range: None,
            traces: Vec::new(),
        }
    }

    /// Adds a response.
    pub fn trace(mut self, trace: BodeTrace) -> Self {
        self.traces.push(trace);
        self
    }

    /// Checks the figure can be drawn; [`crate::render`] calls this first.
    pub fn validate(&self) -> Result<()> {
        if self.traces.is_empty() {
            return Err(Error::Empty {
                field: "traces".into(),
            });
        }
        check_range("frequency_range", self.frequency_range, Scale::Log)?;
        for (i, tr) in self.traces.iter().enumerate() {
            let f = format!("traces[{i}]");
            if tr.frequency.is_empty() {
                return Err(Error::Empty {
                    field: format!("{f}.frequency"),
                });
            }
            for (name, v) in [
                ("magnitude_db", &tr.magnitude_db),
                ("phase_deg", &tr.phase_deg),
            ] {
                if v.len() != tr.frequency.len() {
                    return Err(Error::LengthMismatch {
                        field: format!("{f}.{name}"),
                        expected: tr.frequency.len(),
                        found: v.len(),
                    });
                }
            }
            let ok = |v: &[f64]| {
                tr.frequency
                    .iter()
                    .zip(v)
                    .any(|(w, m)| w.is_finite() && *w > 0.0 && m.is_finite())
            };
            if !ok(&tr.magnitude_db) {
                return Err(Error::NoFiniteData {
                    field: format!("{f}.magnitude_db"),
                });
            }
            if !ok(&tr.phase_deg) {
                return Err(Error::NoFiniteData {
                    field: format!("{f}.phase_deg"),
                });
            }
            if let Some(m) = &tr.margins {
                if let Some(g) = m.gain {
                    check_finite(format!("{f}.margins.gain.margin_db"), g.margin_db)?;
                    check_positive(format!("{f}.margins.gain.frequency"), g.frequency)?;
                }
                if let Some(p) = m.phase {
                    check_finite(format!("{f}.margins.phase.margin_deg"), p.margin_deg)?;
                    check_positive(format!("{f}.margins.phase.frequency"), p.frequency)?;
                }
            }
        }
        Ok(())
    }

    pub(crate) fn draw(&self, sc: &mut Scene) {
        let color = |i: usize| self.traces[i].color.unwrap_or_else(|| palette(i));
        let mut mag = Panel::new(self.magnitude_label.clone());
        let mut phase = Panel::new(self.phase_label.clone()).y_scale(Scale::Degrees);
        let mut extra: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        let mut any_margin = false;
        for (i, tr) in self.traces.iter().enumerate() {
            let c = color(i);
            mag = mag.trace(
                Curve::new(
                    tr.label.clone(),
                    tr.frequency.clone(),
                    tr.magnitude_db.clone(),
                )
                .style(tr.style)
                .color(c),
            );
            phase = phase.trace(
                Curve::new("", tr.frequency.clone(), tr.phase_deg.clone())
                    .style(tr.style)
                    .color(c),
            );
            if let Some(m) = &tr.margins {
                if let Some(g) = m.gain {
                    extra[0].extend([0.0, -g.margin_db]);
                    extra[1].push(-180.0);
                    any_margin = true;
                }
                if let Some(p) = m.phase {
                    extra[0].push(0.0);
                    extra[1].extend([-180.0, -180.0 + p.margin_deg]);
                    any_margin = true;
                }
            }
        }
        // Reference lines where they help read margins, not stretching axes otherwise.
        let spans = |vals: &mut dyn Iterator<Item = f64>, v: f64| {
            let (lo, hi) = vals
                .filter(|x| x.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(x), b.max(x))
                });
            lo <= v && v <= hi
        };
        if any_margin
            || spans(
                &mut self
                    .traces
                    .iter()
                    .flat_map(|t| t.magnitude_db.iter().copied()),
                0.0,
            )
        {
            mag = mag.h_line(RefLine::new(0.0, ""));
        }
        if any_margin
            || spans(
                &mut self.traces.iter().flat_map(|t| t.phase_deg.iter().copied()),
                -180.0,
            )
        {
            phase = phase.h_line(RefLine::new(-180.0, ""));
        }
        mag.legend = LegendPosition::Auto;
        let mut plot = LinePlot::new(self.title.clone(), self.frequency_label.clone())
            .x_scale(Scale::Log)
            .panel(mag)
            .panel(phase);
        plot.x_range = self.frequency_range;

        let overlay = |panel: usize, f: &mut Frame, sc: &mut Scene| {
            let t = f.theme;
            for (i, tr) in self.traces.iter().enumerate() {
                let Some(m) = &tr.margins else { continue };
                let c = color(i);
                let bar = t.line_width * 1.6;
                if let Some(g) = m.gain {
                    f.v_line(sc, g.frequency, c, LineStyle::Dotted, t.s);
                    if panel == 0 {
                        f.series(
                            sc,
                            &[(g.frequency, 0.0), (g.frequency, -g.margin_db)],
                            Rgba::solid(c),
                            LineStyle::Solid,
                            bar,
                        );
                        f.add_legend(
                            Sample::Line(c, LineStyle::Solid, bar),
                            format!(
                                "GM = {} dB at {} rad/s",
                                format_number(g.margin_db, 1),
                                format_sig(g.frequency, 3)
                            ),
                        );
                    } else {
                        f.marker(sc, (g.frequency, -180.0), MarkerKind::Dot, c, 0.9);
                    }
                }
                if let Some(p) = m.phase {
                    f.v_line(sc, p.frequency, c, LineStyle::Dotted, t.s);
                    if panel == 1 {
                        f.series(
                            sc,
                            &[(p.frequency, -180.0), (p.frequency, -180.0 + p.margin_deg)],
                            Rgba::solid(c),
                            LineStyle::Solid,
                            bar,
                        );
                        f.add_legend(
                            Sample::Line(c, LineStyle::Solid, bar),
                            format!(
                                "PM = {}° at {} rad/s",
                                format_number(p.margin_deg, 1),
                                format_sig(p.frequency, 3)
                            ),
                        );
                    } else {
                        f.marker(sc, (p.frequency, 0.0), MarkerKind::Dot, c, 0.9);
                    }
                }
            }
        };
        let overlays: [Overlay<'_>; 1] = [&overlay];
        draw_line_plot(&plot, sc, &overlays, &extra);
    }
}

fn check_positive(field: String, v: f64) -> Result<()> {
    check_finite(field.clone(), v)?;
    if v <= 0.0 {
        return Err(Error::NonPositive { field, value: v });
    }
    Ok(())
}
