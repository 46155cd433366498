//! The plot model: a [`Figure`] of [`Chart`] panels, each of [`Series`] (lines, dashes,
//! points, dots, with interval bands), reference lines, an optional [`Heatmap`] and
//! [`Contours`], on linear or logarithmic [`Axis`]es, with a [`Legend`]. Plain data: nothing here
//! draws.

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
