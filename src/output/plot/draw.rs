//! Drawing a [`Figure`] with plotters on any backend (bitmap or SVG): each panel's axes,
//! series, bands, reference lines, heatmap with its colour bar, contours and legend, then the
//! note under the panels.

use super::colour::{colour, legend_colour, scale_colour};
use super::contour::contour_segments;
use super::model::{Chart, Figure, Heatmap, Legend, Mark, tick_label};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use std::sync::Once;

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
pub(super) fn register() {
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

pub(super) fn draw_figure<DB: DrawingBackend>(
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

#[cfg(test)]
mod tests {
    use super::{one_per_pixel, thin_to_pixels};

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
}
