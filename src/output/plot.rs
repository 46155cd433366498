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
    /// Small dots (radius 2 px) for scatter plots of many points.
    Dots,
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

    pub fn dots(label: &str, colour: usize, points: Vec<(f64, f64)>) -> Self {
        Self {
            mark: Mark::Dots,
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
    /// A colour map of cells drawn under everything else, with its colour bar at the right.
    pub heatmap: Option<Heatmap>,
    /// Contour lines of fields sampled on grids (marching squares, [`contour_segments`]).
    pub contours: Vec<Contours>,
}

/// The colour map of a [`Heatmap`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColourScale {
    /// Sequential, dark purple to yellow (viridis).
    Viridis,
    /// Diverging, blue (low) through white (the middle of the range) to red (high).
    Diverging,
}

/// Cells [x_edges[i], x_edges[i+1]] x [y_edges[j], y_edges[j+1]] coloured by `values[j][i]`
/// (non-finite values, and non-positive ones on a log scale, are left blank), with a colour bar
/// labelled `label` (quantity and unit). `range` fixes the colour range (default: the finite
/// data range); values outside it take the end colours.
#[derive(Clone, Debug, PartialEq)]
pub struct Heatmap {
    pub x_edges: Vec<f64>,
    pub y_edges: Vec<f64>,
    pub values: Vec<Vec<f64>>,
    pub scale: ColourScale,
    pub log: bool,
    pub range: Option<(f64, f64)>,
    pub label: String,
}

/// Contour lines z(x_i, y_j) = level of a field sampled at grid nodes, `z[j][i]`, in palette
/// colour `colour` ([`COLOUR_WHITE`] for white), solid or dashed, with a legend label (empty:
/// none).
#[derive(Clone, Debug, PartialEq)]
pub struct Contours {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<Vec<f64>>,
    pub levels: Vec<f64>,
    pub label: String,
    pub colour: usize,
    pub dashed: bool,
}

/// The palette index of white (for lines over a dark colour map); in legends it is drawn light
/// grey.
pub const COLOUR_WHITE: usize = 1000;

/// The height of one row of panels, px.
pub const ROW_HEIGHT: u32 = 420;

/// Where a panel's legend goes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Legend {
    #[default]
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
    LowerMiddle,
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
            heatmap: None,
            contours: Vec::new(),
        }
    }

    pub fn with_heatmap(mut self, h: Heatmap) -> Self {
        self.heatmap = Some(h);
        self
    }

    pub fn with_contours(mut self, c: Contours) -> Self {
        self.contours.push(c);
        self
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
/// bottom (e.g. "quick: reduced runs"), and its panels, filled row by row into `columns`
/// columns (1: stacked vertically), each row `row_height` px high ([`ROW_HEIGHT`] by default).
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub name: String,
    pub note: String,
    pub columns: usize,
    pub row_height: u32,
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
    if i == COLOUR_WHITE {
        return WHITE;
    }
    PALETTE[i % PALETTE.len()]
}

/// The colour of a line in a legend: white drawn light grey, so that it shows on the legend's
/// white box.
fn legend_colour(i: usize) -> RGBColor {
    if i == COLOUR_WHITE {
        RGBColor(190, 190, 190)
    } else {
        colour(i)
    }
}

/// Viridis (matplotlib's default map; van der Walt & Smith 2015), 8 control points, and a
/// blue-white-red diverging map (after ColorBrewer's RdBu), interpolated linearly in RGB.
const VIRIDIS: [(u8, u8, u8); 8] = [
    (68, 1, 84),
    (70, 50, 127),
    (54, 92, 141),
    (39, 127, 143),
    (31, 162, 136),
    (74, 194, 110),
    (160, 219, 57),
    (254, 232, 37),
];
const DIVERGING: [(u8, u8, u8); 5] = [
    (33, 102, 172),
    (146, 197, 222),
    (247, 247, 247),
    (244, 165, 130),
    (178, 24, 43),
];

/// The colour at f in [0, 1] (clamped) of a colour scale.
pub fn scale_colour(scale: ColourScale, f: f64) -> RGBColor {
    let stops: &[(u8, u8, u8)] = match scale {
        ColourScale::Viridis => &VIRIDIS,
        ColourScale::Diverging => &DIVERGING,
    };
    let f = if f.is_finite() {
        f.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let pos = f * (stops.len() - 1) as f64;
    let i = (pos.floor() as usize).min(stops.len() - 2);
    let t = pos - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + t * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (stops[i], stops[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

impl Heatmap {
    /// The colour range: `range`, or the finite (log: positive) data range.
    pub fn colour_range(&self) -> Option<(f64, f64)> {
        if let Some(r) = self.range {
            return Some(r);
        }
        let (lo, hi) = self
            .values
            .iter()
            .flatten()
            .filter(|v| v.is_finite() && (!self.log || **v > 0.0))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        (lo.is_finite() && hi.is_finite()).then(|| {
            if hi > lo {
                (lo, hi)
            } else if self.log {
                (lo / 2.0, lo * 2.0)
            } else {
                (lo - 0.5, hi + 0.5)
            }
        })
    }

    /// Where v falls in the colour range, 0..1 (log: in log v); None for a blank cell.
    fn fraction(&self, v: f64, (lo, hi): (f64, f64)) -> Option<f64> {
        if !v.is_finite() || (self.log && v <= 0.0) {
            return None;
        }
        Some(if self.log {
            (v.ln() - lo.ln()) / (hi.ln() - lo.ln())
        } else {
            (v - lo) / (hi - lo)
        })
    }
}

/// The cell edges around grid nodes for a [`Heatmap`]: midpoints between neighbours (geometric
/// where `log`), the ends half a spacing beyond the first and last nodes.
pub fn cell_edges(nodes: &[f64], log: bool) -> Vec<f64> {
    let n = nodes.len();
    if n == 0 {
        return Vec::new();
    }
    if n == 1 {
        let v = nodes[0];
        return if log {
            vec![v / 1.5, v * 1.5]
        } else {
            vec![v - 0.5, v + 0.5]
        };
    }
    let mid = |a: f64, b: f64| if log { (a * b).sqrt() } else { 0.5 * (a + b) };
    let mut e = Vec::with_capacity(n + 1);
    let first = if log {
        nodes[0] * (nodes[0] / nodes[1]).sqrt()
    } else {
        nodes[0] - 0.5 * (nodes[1] - nodes[0])
    };
    e.push(first);
    e.extend(nodes.windows(2).map(|w| mid(w[0], w[1])));
    e.push(if log {
        nodes[n - 1] * (nodes[n - 1] / nodes[n - 2]).sqrt()
    } else {
        nodes[n - 1] + 0.5 * (nodes[n - 1] - nodes[n - 2])
    });
    e
}

/// Marching squares: the segments of the contour z = `level` of a field sampled at the nodes
/// (x[i], y[j]), `z[j][i]`. On each cell the crossing points on its edges are found by linear
/// interpolation of z (geometric in x or y where `log_x`/`log_y`: the axis is drawn in log
/// coordinates); a saddle cell (opposite corners on the same side) is resolved by the mean of
/// its corners. Cells with a non-finite corner are skipped.
pub fn contour_segments(
    x: &[f64],
    y: &[f64],
    z: &[Vec<f64>],
    level: f64,
    log_x: bool,
    log_y: bool,
) -> Vec<[(f64, f64); 2]> {
    let lerp = |a: f64, b: f64, t: f64, log: bool| {
        if log {
            a * (b / a).powf(t)
        } else {
            a + t * (b - a)
        }
    };
    let mut out = Vec::new();
    for j in 0..y.len().saturating_sub(1) {
        for i in 0..x.len().saturating_sub(1) {
            let (Some(r0), Some(r1)) = (z.get(j), z.get(j + 1)) else {
                continue;
            };
            // corners counter-clockwise from (i, j)
            let c = [
                (x[i], y[j], r0.get(i).copied().unwrap_or(f64::NAN)),
                (x[i + 1], y[j], r0.get(i + 1).copied().unwrap_or(f64::NAN)),
                (
                    x[i + 1],
                    y[j + 1],
                    r1.get(i + 1).copied().unwrap_or(f64::NAN),
                ),
                (x[i], y[j + 1], r1.get(i).copied().unwrap_or(f64::NAN)),
            ];
            if c.iter().any(|p| !p.2.is_finite()) {
                continue;
            }
            let above: Vec<bool> = c.iter().map(|p| p.2 >= level).collect();
            // the crossing on edge k (corner k to corner k+1), if its ends differ
            let cross = |k: usize| -> Option<(f64, f64)> {
                let (a, b) = (c[k], c[(k + 1) % 4]);
                if above[k] == above[(k + 1) % 4] {
                    return None;
                }
                let t = (level - a.2) / (b.2 - a.2);
                Some((lerp(a.0, b.0, t, log_x), lerp(a.1, b.1, t, log_y)))
            };
            let pts: Vec<(usize, (f64, f64))> =
                (0..4).filter_map(|k| cross(k).map(|p| (k, p))).collect();
            match pts.len() {
                2 => out.push([pts[0].1, pts[1].1]),
                4 => {
                    let centre = c.iter().map(|p| p.2).sum::<f64>() / 4.0 >= level;
                    // centre on corner 0's side: corners 0 and 2 join through the centre and
                    // corners 1 and 3 are cut off; else corners 0 and 2 are.
                    if centre == above[0] {
                        out.push([pts[0].1, pts[1].1]);
                        out.push([pts[2].1, pts[3].1]);
                    } else {
                        out.push([pts[3].1, pts[0].1]);
                        out.push([pts[1].1, pts[2].1]);
                    }
                }
                _ => {}
            }
        }
    }
    out
}

/// The points of a polyline with every point dropped whose device pixel (`pixel(p)`) is the
/// pixel of the last point kept; the first and the last point are always kept. The drawn line
/// differs from the full one by less than a pixel.
pub fn thin_to_pixels(
    points: &[(f64, f64)],
    pixel: impl Fn(&(f64, f64)) -> (i32, i32),
) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(points.len());
    let mut last: Option<(i32, i32)> = None;
    for (i, p) in points.iter().enumerate() {
        let px = pixel(p);
        if last != Some(px) || i + 1 == points.len() {
            out.push(*p);
            last = Some(px);
        }
    }
    out
}

/// The points with every point dropped whose device pixel (`pixel(p)`) an earlier point already
/// has: marks of one series centred on the same pixel draw the same pixels in the same colour.
pub fn one_per_pixel(
    points: &[(f64, f64)],
    pixel: impl Fn(&(f64, f64)) -> (i32, i32),
) -> Vec<(f64, f64)> {
    let mut seen = std::collections::HashSet::new();
    points
        .iter()
        .copied()
        .filter(|p| seen.insert(pixel(p)))
        .collect()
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

/// Pixel width of a figure: 1000 px for one column, 650 px per column for more.
fn width(figure: &Figure) -> u32 {
    let columns = figure.columns.max(1);
    if columns == 1 {
        1000
    } else {
        650 * columns as u32
    }
}

/// The note broken into lines at spaces so that each fits the figure's width (16 px DejaVu Sans
/// averages under 9 px a character).
fn note_lines(figure: &Figure) -> Vec<String> {
    let max = (width(figure) as usize).saturating_sub(24) / 9;
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in figure.note.split_whitespace() {
        if !line.is_empty() && line.len() + 1 + word.len() > max {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

/// The height of the strip for the note under the panels.
fn foot_height(figure: &Figure) -> u32 {
    20 + 20 * note_lines(figure).len().max(1) as u32
}

/// Pixel size of a figure: [`width`], `row_height` per row of panels plus a strip for the note.
pub fn size(figure: &Figure) -> (u32, u32) {
    let columns = figure.columns.max(1);
    let rows = figure.panels.len().max(1).div_ceil(columns);
    (
        width(figure),
        figure.row_height.max(100) * rows as u32 + foot_height(figure),
    )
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
    if let Some(h) = &chart.heatmap {
        values.extend(if x_axis { &h.x_edges } else { &h.y_edges });
    }
    for c in &chart.contours {
        values.extend(if x_axis { &c.x } else { &c.y });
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
    let area = match &chart.heatmap {
        Some(h) => {
            let (w, _) = area.dim_in_pixel();
            let (main, bar) = area.split_horizontally(w.saturating_sub(170));
            draw_colour_bar(&bar, h, name)?;
            main
        }
        None => area.clone(),
    };
    let mut builder = ChartBuilder::on(&area);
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
            if let Some(h) = &chart.heatmap {
                if let Some(range) = h.colour_range() {
                    let ok = |v: f64, log: bool| v.is_finite() && (!log || v > 0.0);
                    let mut cells = Vec::new();
                    for (j, row) in h.values.iter().enumerate() {
                        for (i, &v) in row.iter().enumerate() {
                            let (Some(&xa), Some(&xb), Some(&ya), Some(&yb)) = (
                                h.x_edges.get(i),
                                h.x_edges.get(i + 1),
                                h.y_edges.get(j),
                                h.y_edges.get(j + 1),
                            ) else {
                                continue;
                            };
                            if ![xa, xb].iter().all(|&x| ok(x, chart.x.log))
                                || ![ya, yb].iter().all(|&y| ok(y, chart.y.log))
                            {
                                continue;
                            }
                            if let Some(f) = h.fraction(v, range) {
                                cells.push(Rectangle::new(
                                    [(xa, ya), (xb, yb)],
                                    scale_colour(h.scale, f).filled(),
                                ));
                            }
                        }
                    }
                    ctx.draw_series(cells).map_err(|e| format!("{e:?}"))?;
                }
            }
            for s in &chart.series {
                let c = colour(s.colour);
                let lc = legend_colour(s.colour);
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
                // one vertex per device pixel: points that fall on the last kept point's pixel
                // draw nothing new (the last point is always kept); one mark per pixel, since a
                // mark on a pixel already marked in the same colour draws nothing new either
                let pts = match s.mark {
                    Mark::Line | Mark::Dashed => thin_to_pixels(&pts, |p| ctx.backend_coord(p)),
                    Mark::Points | Mark::Dots => one_per_pixel(&pts, |p| ctx.backend_coord(p)),
                };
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
                    Mark::Dots => ctx
                        .draw_series(pts.into_iter().map(|p| Circle::new(p, 2, c.filled())))
                        .map_err(|e| format!("{e:?}"))?,
                };
                if !s.label.is_empty() {
                    drawn.label(&s.label).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 24, y)], lc.stroke_width(3))
                    });
                }
            }
            for con in &chart.contours {
                let c = colour(con.colour);
                let lc = legend_colour(con.colour);
                let mut labelled = con.label.is_empty();
                for &level in &con.levels {
                    let segments =
                        contour_segments(&con.x, &con.y, &con.z, level, chart.x.log, chart.y.log);
                    if segments.is_empty() {
                        continue;
                    }
                    let drawn = if con.dashed {
                        ctx.draw_series(segments.into_iter().flat_map(|seg| {
                            DashedLineSeries::new(seg.to_vec(), 6, 4, c.stroke_width(2))
                        }))
                        .map_err(|e| format!("{e:?}"))?
                    } else {
                        ctx.draw_series(
                            segments
                                .into_iter()
                                .map(|seg| PathElement::new(seg.to_vec(), c.stroke_width(2))),
                        )
                        .map_err(|e| format!("{e:?}"))?
                    };
                    if !labelled {
                        labelled = true;
                        drawn.label(&con.label).legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 24, y)], lc.stroke_width(2))
                        });
                    }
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
                || chart.contours.iter().any(|c| !c.label.is_empty())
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
                        Legend::LowerMiddle => SeriesLabelPosition::LowerMiddle,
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

/// The colour bar of a heatmap: a column of 100 cells over the colour range, tick labels and the
/// heatmap's label on its left (plotters has no colour bar of its own).
fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    h: &Heatmap,
    name: &str,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let (lo, hi) = h
        .colour_range()
        .ok_or_else(|| format!("{name}: a heatmap without finite values"))?;
    let n = 100;
    let mut builder = ChartBuilder::on(area);
    builder
        .margin_top(46)
        .margin_bottom(62)
        .margin_right(30)
        .y_label_area_size(95);
    macro_rules! bar {
        ($ctx:expr, $edge:expr) => {{
            let mut ctx = $ctx;
            // the cells first: tick labels may reach into the plotting area and must stay on top
            ctx.draw_series((0..n).map(|k| {
                let (a, b) = ($edge(k), $edge(k + 1));
                let f = (k as f64 + 0.5) / n as f64;
                Rectangle::new([(0.0, a), (1.0, b)], scale_colour(h.scale, f).filled())
            }))
            .map_err(|e| format!("{e:?}"))?;
            ctx.configure_mesh()
                .disable_x_mesh()
                .disable_y_mesh()
                .x_labels(0)
                .y_labels(6)
                .y_desc(&h.label)
                .label_style(("sans-serif", 15))
                .axis_desc_style(("sans-serif", 16))
                .y_label_formatter(&|v| tick_label(*v))
                .draw()
                .map_err(|e| format!("{e:?}"))?;
            Ok::<(), String>(())
        }};
    }
    if h.log {
        let edge = |k: usize| lo * (hi / lo).powf(k as f64 / n as f64);
        bar!(
            builder
                .build_cartesian_2d(0.0..1.0, (lo..hi).log_scale())
                .map_err(|e| format!("{e:?}"))?,
            edge
        )
    } else {
        let edge = |k: usize| lo + (hi - lo) * k as f64 / n as f64;
        bar!(
            builder
                .build_cartesian_2d(0.0..1.0, lo..hi)
                .map_err(|e| format!("{e:?}"))?,
            edge
        )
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
    let (body, foot) = root.split_vertically(h - foot_height(figure));
    let columns = figure.columns.max(1);
    let rows = figure.panels.len().max(1).div_ceil(columns);
    let panels = body.split_evenly((rows, columns));
    for (area, chart) in panels.iter().zip(&figure.panels) {
        draw_chart(area, chart, &figure.name)?;
    }
    for (i, line) in note_lines(figure).into_iter().enumerate() {
        foot.draw(&Text::new(
            line,
            (12, 8 + 20 * i as i32),
            ("sans-serif", 16).into_font().color(&RGBColor(90, 90, 90)),
        ))
        .map_err(|e| format!("{e:?}"))?;
    }
    root.present().map_err(|e| format!("{e:?}"))
}

/// The largest change of any channel of any pixel [`encode_png`] allows itself to fit an image
/// into 256 colours, tried in this order (0: exact).
pub const PNG_TOLERANCES: [u8; 4] = [0, 4, 8, 12];

/// A palette of at most 256 colours for an RGB image (8 bits per channel) such that every
/// pixel's colour lies within `tolerance` of its palette colour in each channel, and each pixel's
/// palette index; None if no such palette is found. The colours are taken by decreasing pixel
/// count, each one joining the palette unless a colour already in it lies within the tolerance:
/// the colours of lines, marks, fills and text are the most frequent and stay exact, and what
/// moves are the blends at anti-aliased edges and under translucent bands. Each colour maps to
/// the palette colour nearest in its largest channel difference, then in squared distance.
pub fn palette_within(rgb: &[u8], tolerance: u8) -> Option<(Vec<[u8; 3]>, Vec<u8>)> {
    let mut counts: std::collections::HashMap<[u8; 3], u64> = std::collections::HashMap::new();
    for c in rgb.chunks_exact(3) {
        *counts.entry([c[0], c[1], c[2]]).or_default() += 1;
    }
    let mut colours: Vec<([u8; 3], u64)> = counts.into_iter().collect();
    // by count, then by colour: the same image gives the same palette
    colours.sort_unstable_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let near = |a: &[u8; 3], b: &[u8; 3]| (0..3).all(|k| a[k].abs_diff(b[k]) <= tolerance);
    let mut palette: Vec<[u8; 3]> = Vec::new();
    for (c, _) in &colours {
        if !palette.iter().any(|p| near(c, p)) {
            if palette.len() == 256 {
                return None;
            }
            palette.push(*c);
        }
    }
    // the largest channel difference first (so that it stays within the tolerance), then the
    // squared distance
    let distance = |a: &[u8; 3], b: &[u8; 3]| -> (u8, u32) {
        (
            (0..3).map(|k| a[k].abs_diff(b[k])).max().unwrap_or(0),
            (0..3).map(|k| (a[k].abs_diff(b[k]) as u32).pow(2)).sum(),
        )
    };
    let index: std::collections::HashMap<[u8; 3], u8> = colours
        .iter()
        .map(|(c, _)| {
            let i = (0..palette.len())
                .min_by_key(|&i| distance(c, &palette[i]))
                .unwrap_or(0);
            (*c, i as u8)
        })
        .collect();
    let indices = rgb
        .chunks_exact(3)
        .map(|c| index[&[c[0], c[1], c[2]]])
        .collect();
    Some((palette, indices))
}

/// Encode an RGB image (8 bits per channel, rows top to bottom) as PNG with best zlib
/// compression: indexed (8 bits per pixel) with the palette of [`palette_within`] at the first
/// of [`PNG_TOLERANCES`] that fits 256 colours (exact when the image has at most 256; at most
/// 12/255 off in a channel otherwise, on blended pixels only), else RGB with the filter
/// chosen per row. The bitmap backend's own encoder (RGB, fast compression) wrote the figures
/// of `validation/figures` 3 to 8 times larger.
pub fn encode_png<W: std::io::Write>(
    out: W,
    (width, height): (u32, u32),
    rgb: &[u8],
) -> Result<(), String> {
    let indexed = PNG_TOLERANCES.iter().find_map(|&t| palette_within(rgb, t));
    let mut encoder = png::Encoder::new(out, width, height);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Best);
    match &indexed {
        Some((palette, _)) => {
            encoder.set_color(png::ColorType::Indexed);
            encoder.set_palette(palette.concat());
            encoder.set_filter(png::FilterType::NoFilter);
        }
        None => {
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_filter(png::FilterType::Paeth);
            encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        }
    }
    let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
    writer
        .write_image_data(indexed.as_ref().map_or(rgb, |(_, i)| i))
        .map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())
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
        // the temporary name keeps the extension (hidden, and never taken for a figure)
        let tmp = dir.join(format!(
            ".{}.erasure-tmp-{}.{ext}",
            figure.name,
            std::process::id()
        ));
        let drawn = if ext == "png" {
            let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
            draw_figure(
                BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area(),
                figure,
            )
            .and_then(|()| {
                let file = std::fs::File::create(&tmp).map_err(|e| e.to_string())?;
                encode_png(std::io::BufWriter::new(file), size, &rgb)
            })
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
    use super::{
        ColourScale, PNG_TOLERANCES, contour_segments, encode_png, one_per_pixel, palette_within,
        scale_colour, thin_to_pixels, tick_label,
    };

    /// An image of `n` colours: 240 frequent ones 20 apart in red and blue (1000 pixels each),
    /// and the rest rare (one pixel each), each 3 above a frequent one in green.
    fn image(n: usize) -> Vec<u8> {
        let frequent = |i: usize| [(i % 12 * 20) as u8, 100, (i / 12 * 12) as u8];
        let mut rgb = Vec::new();
        for i in 0..n.min(240) {
            for _ in 0..1000 {
                rgb.extend(frequent(i));
            }
        }
        for i in 240..n {
            let [r, g, b] = frequent(i - 240);
            rgb.extend([r, g + 3, b]);
        }
        rgb
    }

    fn decode(png_bytes: &[u8]) -> (png::ColorType, Vec<u8>) {
        let mut decoder = png::Decoder::new(png_bytes);
        decoder.set_transformations(png::Transformations::EXPAND);
        let mut reader = decoder.read_info().unwrap();
        let indexed = reader.info().color_type;
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        buf.truncate(info.buffer_size());
        (indexed, buf)
    }

    /// At most 256 colours: an exact indexed PNG. More: the frequent colours exact, every pixel
    /// within the tolerance used; an image no tolerance fits (4096 colours, 16 apart in each
    /// channel) is written as RGB, exactly.
    #[test]
    fn png_is_indexed_exact_or_within_the_tolerance() {
        let small = image(250);
        let (palette, indices) = palette_within(&small, 0).unwrap();
        assert_eq!(palette.len(), 250);
        let back: Vec<u8> = indices.iter().flat_map(|&i| palette[i as usize]).collect();
        assert_eq!(back, small);
        let mut out = Vec::new();
        encode_png(&mut out, (small.len() as u32 / 3, 1), &small).unwrap();
        assert_eq!(decode(&out), (png::ColorType::Indexed, small));

        let many = image(300);
        assert!(palette_within(&many, 0).is_none());
        let (palette, _) = palette_within(&many, PNG_TOLERANCES[1]).unwrap();
        assert_eq!(palette.len(), 240);
        let mut out = Vec::new();
        encode_png(&mut out, (many.len() as u32 / 3, 1), &many).unwrap();
        let (kind, back) = decode(&out);
        assert_eq!(kind, png::ColorType::Indexed);
        assert_eq!(back[..240_000 * 3], many[..240_000 * 3]);
        let worst = back.iter().zip(&many).map(|(a, b)| a.abs_diff(*b)).max();
        assert_eq!(worst, Some(3));

        let cube: Vec<u8> = (0..4096u32)
            .flat_map(|i| {
                [
                    (i % 16 * 16) as u8,
                    (i / 16 % 16 * 16) as u8,
                    (i / 256 * 16) as u8,
                ]
            })
            .collect();
        assert!(
            PNG_TOLERANCES
                .iter()
                .all(|&t| palette_within(&cube, t).is_none())
        );
        let mut out = Vec::new();
        encode_png(&mut out, (64, 64), &cube).unwrap();
        assert_eq!(decode(&out), (png::ColorType::Rgb, cube));
    }

    /// Thinning keeps the first and last point and one point per run of points on one pixel;
    /// marks keep one point per pixel wherever the repeats are.
    #[test]
    fn thinning_drops_only_points_on_a_pixel_already_drawn() {
        let pixel = |p: &(f64, f64)| (p.0.floor() as i32, p.1.floor() as i32);
        let line = [
            (0.1, 0.1),
            (0.5, 0.9),
            (1.2, 0.3),
            (1.4, 0.6),
            (0.2, 0.2),
            (0.3, 0.3),
        ];
        assert_eq!(
            thin_to_pixels(&line, pixel),
            vec![(0.1, 0.1), (1.2, 0.3), (0.2, 0.2), (0.3, 0.3)]
        );
        assert_eq!(one_per_pixel(&line, pixel), vec![(0.1, 0.1), (1.2, 0.3)]);
    }

    /// The contour r = 1 of z = x^2 + y^2 on a 41 x 41 grid over [-2, 2]^2: every segment end
    /// lies within the interpolation error (h^2/8 times the curvature, h = 0.1: < 0.02) of the
    /// circle, the segments add up to its length 2 pi within 1%, and a level outside the data
    /// gives none.
    #[test]
    fn contour_of_a_paraboloid_is_the_circle() {
        let nodes: Vec<f64> = (0..41).map(|i| -2.0 + 0.1 * i as f64).collect();
        let z: Vec<Vec<f64>> = nodes
            .iter()
            .map(|&y| nodes.iter().map(|&x| x * x + y * y).collect())
            .collect();
        let segs = contour_segments(&nodes, &nodes, &z, 1.0, false, false);
        assert!(segs.len() > 40);
        let mut length = 0.0;
        for [a, b] in &segs {
            for p in [a, b] {
                let r = (p.0 * p.0 + p.1 * p.1).sqrt();
                assert!((r - 1.0).abs() < 0.02, "{p:?} at r = {r}");
            }
            length += ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
        }
        assert!(
            (length / (2.0 * std::f64::consts::PI) - 1.0).abs() < 0.01,
            "{length}"
        );
        assert!(contour_segments(&nodes, &nodes, &z, 100.0, false, false).is_empty());
    }

    #[test]
    fn colour_scales_run_from_end_to_end() {
        let v = |f| scale_colour(ColourScale::Viridis, f);
        assert_eq!((v(0.0).0, v(0.0).1, v(0.0).2), (68, 1, 84));
        assert_eq!((v(1.0).0, v(1.0).1, v(1.0).2), (254, 232, 37));
        assert_eq!(v(2.0), v(1.0));
        let d = scale_colour(ColourScale::Diverging, 0.5);
        assert_eq!((d.0, d.1, d.2), (247, 247, 247));
    }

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
