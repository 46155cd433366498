//! Figures as PNG and SVG (plotters, with DejaVu Sans embedded in the binary: no system font or
//! fontconfig is needed). A writer like the others: it draws a [`Figure`] it is given and
//! computes nothing; the data come from the report layer or from output files.
//!
//! A figure is one or more panels stacked vertically (the paper's two-panel figures), each a
//! [`Chart`] of line series with optional interval bands, horizontal and vertical reference lines,
//! linear or logarithmic axes, axis labels (with their units) and a legend. Sizes are chosen to be
//! readable at a paper's column width: 1000 px wide at the default 2 panels, 18-22 px text.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use std::path::Path;
use std::sync::Once;

/// Why a figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("{path}: cannot draw the figure: {message}")]
    Draw { path: String, message: String },
    #[error("{path}: cannot write the figure")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("figure {name:?}: {message}")]
    Data { name: String, message: String },
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    Line,
    Dashed,
    Points,
}

/// One curve: points (x, y), an optional band (x, lo, hi) drawn as a translucent area, a legend
/// label (empty: none) and a colour index into the palette.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub band: Vec<(f64, f64, f64)>,
    pub mark: Mark,
    pub colour: usize,
}

impl Series {
    pub fn line(label: &str, colour: usize, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            band: Vec::new(),
            mark: Mark::Line,
            colour,
        }
    }

    pub fn dashed(label: &str, colour: usize, points: Vec<(f64, f64)>) -> Self {
        Self {
            mark: Mark::Dashed,
            ..Self::line(label, colour, points)
        }
    }

    pub fn points(label: &str, colour: usize, points: Vec<(f64, f64)>) -> Self {
        Self {
            mark: Mark::Points,
            ..Self::line(label, colour, points)
        }
    }

    /// With an interval band (x, lo, hi).
    pub fn with_band(mut self, band: Vec<(f64, f64, f64)>) -> Self {
        self.band = band;
        self
    }
}

/// An axis: its label (quantity and unit), log or linear, and an optional fixed range.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub label: String,
    pub log: bool,
    pub range: Option<(f64, f64)>,
}

impl Axis {
    pub fn linear(label: &str) -> Self {
        Self {
            label: label.into(),
            log: false,
            range: None,
        }
    }

    pub fn log(label: &str) -> Self {
        Self {
            log: true,
            ..Self::linear(label)
        }
    }

    pub fn with_range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }
}

/// A reference line with a label (empty: none), dark grey or a palette colour.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    pub value: f64,
    pub label: String,
    pub colour: Option<usize>,
}

/// One panel.
#[derive(Clone, Debug, PartialEq)]
pub struct Chart {
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    pub series: Vec<Series>,
    pub horizontal: Vec<Reference>,
    pub vertical: Vec<Reference>,
    pub legend: Legend,
}

/// Where a panel's legend goes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Legend {
    #[default]
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
}

/// A tick label: "0", powers of ten and values outside [1e-3, 1e4) as "1e5" or "2.5e-4",
/// others with up to three decimals and no trailing zeros ("0.25", "18").
pub fn tick_label(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 { "0".into() } else { format!("{v}") };
    }
    let a = v.abs();
    if !(1e-3..1e4).contains(&a) {
        let s = format!("{v:.1e}");
        // 1.0e5 -> 1e5
        return s.replace(".0e", "e");
    }
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

impl Chart {
    pub fn new(title: &str, x: Axis, y: Axis) -> Self {
        Self {
            title: title.into(),
            x,
            y,
            series: Vec::new(),
            horizontal: Vec::new(),
            vertical: Vec::new(),
            legend: Legend::UpperRight,
        }
    }

    pub fn with_legend(mut self, legend: Legend) -> Self {
        self.legend = legend;
        self
    }

    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    pub fn with_horizontal(mut self, value: f64, label: &str) -> Self {
        self.horizontal.push(Reference {
            value,
            label: label.into(),
            colour: None,
        });
        self
    }

    /// A horizontal reference line in palette colour `colour`.
    pub fn with_horizontal_in(mut self, value: f64, label: &str, colour: usize) -> Self {
        self.horizontal.push(Reference {
            value,
            label: label.into(),
            colour: Some(colour),
        });
        self
    }

    pub fn with_vertical(mut self, value: f64, label: &str) -> Self {
        self.vertical.push(Reference {
            value,
            label: label.into(),
            colour: None,
        });
        self
    }
}

/// A figure: a name (the file stem, e.g. `fig_separatrix`), a caption-like note drawn at the
/// bottom (e.g. "quick: reduced runs"), and its panels, stacked vertically.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub name: String,
    pub note: String,
    pub panels: Vec<Chart>,
}

/// Colour-blind-safe palette (Okabe & Ito 2008), then black.
const PALETTE: [RGBColor; 8] = [
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(204, 121, 167),
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(0, 114, 178),
    RGBColor(120, 120, 120),
    RGBColor(0, 0, 0),
];

fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

static FONT: Once = Once::new();

/// Register DejaVu Sans as plotters' "sans-serif" (once per process): without a registered font
/// both backends fail with FontUnavailable, since the SVG backend needs metrics for layout too.
fn register() {
    FONT.call_once(|| {
        // The bytes are a valid TrueType font shipped by the `dejavu` crate; registration only
        // fails on an unparsable font, which would be a build defect.
        let _ = register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    });
}

/// Pixel size of a figure: 1000 px wide, 420 px per panel plus a strip for the note.
pub fn size(figure: &Figure) -> (u32, u32) {
    (1000, 420 * figure.panels.len().max(1) as u32 + 40)
}

/// The finite data range of a panel on one axis (log: positive values only), padded.
fn data_range(chart: &Chart, x_axis: bool) -> Option<(f64, f64)> {
    let axis = if x_axis { &chart.x } else { &chart.y };
    if let Some(r) = axis.range {
        return Some(r);
    }
    let mut values: Vec<f64> = Vec::new();
    for s in &chart.series {
        for &(x, y) in &s.points {
            values.push(if x_axis { x } else { y });
        }
        for &(x, lo, hi) in &s.band {
            if x_axis {
                values.push(x);
            } else {
                values.push(lo);
                values.push(hi);
            }
        }
    }
    let refs = if x_axis {
        &chart.vertical
    } else {
        &chart.horizontal
    };
    values.extend(refs.iter().map(|r| r.value));
    let ok = |v: &f64| v.is_finite() && (!axis.log || *v > 0.0);
    let (lo, hi) = values
        .iter()
        .filter(|v| ok(v))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    if axis.log {
        let (a, b) = if hi > lo {
            (lo, hi)
        } else {
            (lo / 2.0, lo * 2.0)
        };
        let pad = (b / a).powf(0.04);
        Some((a / pad, b * pad))
    } else {
        let (a, b) = if hi > lo {
            (lo, hi)
        } else {
            (lo - 0.5 * lo.abs().max(1.0), hi + 0.5 * hi.abs().max(1.0))
        };
        let pad = 0.04 * (b - a);
        Some((a - pad, b + pad))
    }
}

/// Draw one panel on `area`.
fn draw_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &Chart,
    name: &str,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let (x0, x1) = data_range(chart, true).ok_or_else(|| format!("{name}: no finite x data"))?;
    let (y0, y1) = data_range(chart, false).ok_or_else(|| format!("{name}: no finite y data"))?;
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(&chart.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(85);
    // The four axis combinations are four coordinate types in plotters.
    macro_rules! body {
        ($ctx:expr) => {{
            let mut ctx = $ctx;
            ctx.configure_mesh()
                .x_desc(&chart.x.label)
                .y_desc(&chart.y.label)
                .label_style(("sans-serif", 17))
                .axis_desc_style(("sans-serif", 19))
                .light_line_style(RGBColor(235, 235, 235))
                .x_label_formatter(&|v| tick_label(*v))
                .y_label_formatter(&|v| tick_label(*v))
                .draw()
                .map_err(|e| format!("{e:?}"))?;
            for s in &chart.series {
                let c = colour(s.colour);
                if !s.band.is_empty() {
                    let mut poly: Vec<(f64, f64)> =
                        s.band.iter().map(|&(x, _, hi)| (x, hi)).collect();
                    poly.extend(s.band.iter().rev().map(|&(x, lo, _)| (x, lo)));
                    ctx.draw_series(std::iter::once(Polygon::new(poly, c.mix(0.22).filled())))
                        .map_err(|e| format!("{e:?}"))?;
                }
                let pts: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .copied()
                    .filter(|&(x, y)| {
                        x.is_finite()
                            && y.is_finite()
                            && (!chart.x.log || x > 0.0)
                            && (!chart.y.log || y > 0.0)
                    })
                    .collect();
                let drawn = match s.mark {
                    Mark::Line => ctx
                        .draw_series(LineSeries::new(pts, c.stroke_width(3)))
                        .map_err(|e| format!("{e:?}"))?,
                    Mark::Dashed => ctx
                        .draw_series(DashedLineSeries::new(pts, 10, 6, c.stroke_width(3)))
                        .map_err(|e| format!("{e:?}"))?,
                    Mark::Points => ctx
                        .draw_series(pts.into_iter().map(|p| Circle::new(p, 4, c.filled())))
                        .map_err(|e| format!("{e:?}"))?,
                };
                if !s.label.is_empty() {
                    drawn.label(&s.label).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3))
                    });
                }
            }
            let grey = RGBColor(60, 60, 60);
            for r in &chart.horizontal {
                let grey = r.colour.map_or(grey, colour);
                let drawn = ctx
                    .draw_series(DashedLineSeries::new(
                        vec![(x0, r.value), (x1, r.value)],
                        6,
                        6,
                        grey.stroke_width(2),
                    ))
                    .map_err(|e| format!("{e:?}"))?;
                if !r.label.is_empty() {
                    drawn.label(&r.label).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 24, y)], grey.stroke_width(2))
                    });
                }
            }
            for r in &chart.vertical {
                let grey = r.colour.map_or(grey, colour);
                let drawn = ctx
                    .draw_series(DashedLineSeries::new(
                        vec![(r.value, y0), (r.value, y1)],
                        3,
                        5,
                        grey.stroke_width(2),
                    ))
                    .map_err(|e| format!("{e:?}"))?;
                if !r.label.is_empty() {
                    drawn.label(&r.label).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 24, y)], grey.stroke_width(2))
                    });
                }
            }
            let labelled = chart.series.iter().any(|s| !s.label.is_empty())
                || chart.horizontal.iter().any(|r| !r.label.is_empty())
                || chart.vertical.iter().any(|r| !r.label.is_empty());
            if labelled {
                ctx.configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(RGBColor(180, 180, 180))
                    .label_font(("sans-serif", 16))
                    .position(match chart.legend {
                        Legend::UpperRight => SeriesLabelPosition::UpperRight,
                        Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
                        Legend::LowerRight => SeriesLabelPosition::LowerRight,
                        Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
                    })
                    .draw()
                    .map_err(|e| format!("{e:?}"))?;
            }
            Ok::<(), String>(())
        }};
    }
    match (chart.x.log, chart.y.log) {
        (false, false) => body!(
            builder
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| format!("{e:?}"))?
        ),
        (true, false) => body!(
            builder
                .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
                .map_err(|e| format!("{e:?}"))?
        ),
        (false, true) => body!(
            builder
                .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                .map_err(|e| format!("{e:?}"))?
        ),
        (true, true) => body!(
            builder
                .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                .map_err(|e| format!("{e:?}"))?
        ),
    }
}

fn draw_figure<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    figure: &Figure,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| format!("{e:?}"))?;
    let (_, h) = root.dim_in_pixel();
    let (body, foot) = root.split_vertically(h - 40);
    let panels = body.split_evenly((figure.panels.len().max(1), 1));
    for (area, chart) in panels.iter().zip(&figure.panels) {
        draw_chart(area, chart, &figure.name)?;
    }
    if !figure.note.is_empty() {
        foot.draw(&Text::new(
            figure.note.clone(),
            (12, 8),
            ("sans-serif", 16).into_font().color(&RGBColor(90, 90, 90)),
        ))
        .map_err(|e| format!("{e:?}"))?;
    }
    root.present().map_err(|e| format!("{e:?}"))
}

/// Write `figure` as `DIR/NAME.png` and `DIR/NAME.svg`, each to a temporary file in `dir` renamed
/// into place when complete (a failure leaves neither a partial file nor the temporary one).
pub fn write(figure: &Figure, dir: &Path) -> Result<(), PlotError> {
    register();
    if figure.panels.is_empty() {
        return Err(PlotError::Data {
            name: figure.name.clone(),
            message: "no panels".into(),
        });
    }
    let size = size(figure);
    for ext in ["png", "svg"] {
        let target = dir.join(format!("{}.{ext}", figure.name));
        // the bitmap backend picks the encoder from the extension, so the temp name keeps it
        let tmp = dir.join(format!(
            ".{}.erasure-tmp-{}.{ext}",
            figure.name,
            std::process::id()
        ));
        let drawn = if ext == "png" {
            draw_figure(BitMapBackend::new(&tmp, size).into_drawing_area(), figure)
        } else {
            draw_figure(SVGBackend::new(&tmp, size).into_drawing_area(), figure)
        };
        if let Err(message) = drawn {
            let _ = std::fs::remove_file(&tmp);
            return Err(PlotError::Draw {
                path: target.display().to_string(),
                message,
            });
        }
        std::fs::rename(&tmp, &target).map_err(|source| {
            let _ = std::fs::remove_file(&tmp);
            PlotError::Io {
                path: target.display().to_string(),
                source,
            }
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::tick_label;

    #[test]
    fn tick_labels_are_compact() {
        assert_eq!(tick_label(1e5), "1e5");
        assert_eq!(tick_label(1e10), "1e10");
        assert_eq!(tick_label(2.5e-4), "2.5e-4");
        assert_eq!(tick_label(18.0), "18");
        assert_eq!(tick_label(0.25), "0.25");
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(tick_label(-0.0001), "-1e-4");
    }
}
