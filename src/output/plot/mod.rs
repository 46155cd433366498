//! Figures as PNG and SVG (plotters, with DejaVu Sans embedded in the binary: no system font or
//! fontconfig is needed). A writer like the others: it draws a [`Figure`] it is given and
//! computes nothing; the data come from the report layer or from output files.
//!
//! A figure is one or more panels stacked vertically (the paper's two-panel figures), each a
//! [`Chart`] of line series with optional interval bands, horizontal and vertical reference lines,
//! linear or logarithmic axes, axis labels (with their units) and a legend. Sizes are chosen to be
//! readable at a paper's column width: 1000 px wide at the default 2 panels, 18-22 px text.
//!
//! One file per concern: [`model`] (what a figure is: series, axes, charts, heatmaps, contours,
//! legends), [`contour`] (cell edges and marching squares), [`colour`] (the line palette and the
//! colour scales), [`draw`] (the plotters drawing of a figure on any backend), [`encode`] (PNG
//! encoding and the writing of both files). The model's types and [`write`] are re-exported:
//! they are what a figure's author uses, the rest serves them.

pub mod colour;
pub mod contour;
pub mod draw;
pub mod encode;
pub mod model;

pub use contour::cell_edges;
pub use draw::size;
pub use encode::write;
pub use model::{
    Axis, COLOUR_WHITE, Chart, ColourScale, Contours, Figure, Heatmap, Legend, Mark, ROW_HEIGHT,
    Reference, Series, tick_label,
};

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
