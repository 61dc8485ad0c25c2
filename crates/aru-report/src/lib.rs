//! Figures (PNG and SVG, text drawn with an embedded font so they render on machines with no
//! system fonts) and the self-contained HTML report. Everything is returned as bytes or
//! strings: this crate never touches the file system or the terminal.
//!
//! - [`heatmap`] / [`heatmap_with`] (and [`heatmap_rgb`], the same figure as raw pixels): a
//!   viridis raster (NaN cells light grey) with a colour bar,
//!   equal axis scales, and the [`Overlays`]: sub-region grid, IoT clusters, towers, the
//!   trajectory (arrows, start ring, end square) and labelled [`Marker`]s.
//! - [`line_chart`] / [`line_chart_with`]: series with a legend, shaded bands, dashed series,
//!   labelled horizontal (and vertical) reference lines, optional log y axis.
//! - [`bar_chart`]: grouped bars with optional error bars.
//! - [`render_html`]: a [`Report`] of sections, paragraphs, figures, tables and claim blocks as
//!   one self-contained HTML page (one inline style, no script, no external resource).
//!
//! Every function returns [`ReportError::BadInput`] (never panics) on input it cannot draw.
//! Figures are deterministic: the same input gives the same bytes.

mod bar;
mod colormap;
mod font;
mod heatmap;
mod html;
mod line;
mod render;

pub use bar::{BarChart, BarSeries};
pub use heatmap::{HeatmapOptions, MAX_SVG_CELLS, SVG_LEVELS};
pub use html::{
    Block, Claim, FigureImage, Report, ReportFigure, Section, Table, Verdict, base64_encode,
    escape_html, render_html,
};
pub use line::{LegendPlace, LineOptions};

use thiserror::Error;

/// A rendered figure in both formats.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// PNG file bytes.
    pub png: Vec<u8>,
    /// SVG document.
    pub svg: String,
}

/// A figure drawn on the bitmap backend, not encoded: row-major, 3 bytes (R, G, B) per pixel,
/// top row first. The pixels of [`Figure::png`] before encoding.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rgb {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// `width * height * 3` bytes.
    pub pixels: Vec<u8>,
}

/// Errors while drawing.
#[derive(Debug, Error)]
pub enum ReportError {
    /// The plotting backend failed.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// PNG encoding failed.
    #[error("PNG encoding failed: {0}")]
    Png(String),
    /// The input cannot be drawn (empty, mismatched lengths, no finite values).
    #[error("cannot draw {what}: {why}")]
    BadInput {
        /// Which figure.
        what: String,
        /// Why.
        why: String,
    },
}

/// A labelled point drawn on a map (take-off A, landing B, argmax, witness points...).
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Position `[x_m, y_m]`.
    pub xy_m: [f64; 2],
    /// Short label drawn beside it.
    pub label: String,
}

/// What is drawn over a heat map.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overlays {
    /// x positions of vertical sub-region boundaries, m.
    pub grid_x_m: Vec<f64>,
    /// y positions of horizontal sub-region boundaries, m.
    pub grid_y_m: Vec<f64>,
    /// IoT node clusters `[x_m, y_m]`.
    pub clusters_m: Vec<[f64; 2]>,
    /// CU/DU towers `[x_m, y_m]`.
    pub towers_m: Vec<[f64; 2]>,
    /// A trajectory polyline `[x_m, y_m]`, drawn with arrows or dots along it.
    pub path_m: Vec<[f64; 2]>,
    /// Labelled markers.
    pub markers: Vec<Marker>,
    /// More trajectories (several UAVs), each in its own colour with its own legend entry,
    /// drawn like `path_m`.
    pub paths: Vec<ColouredPath>,
    /// Polygons of a scene file: buildings (grey, darker = taller), no-fly zones (red), the
    /// flyable area's outline; drawn under the other overlays.
    pub zones: Vec<Zone>,
}

/// A trajectory in a colour of its own, with its legend label.
#[derive(Debug, Clone, PartialEq)]
pub struct ColouredPath {
    /// The polyline `[x_m, y_m]`.
    pub points_m: Vec<[f64; 2]>,
    /// Its colour, RGB.
    pub rgb: [u8; 3],
    /// Its legend entry.
    pub label: String,
}

/// A polygon drawn over a heat map.
#[derive(Debug, Clone, PartialEq)]
pub struct Zone {
    /// The outer ring `[x_m, y_m]` (closed or not).
    pub ring_m: Vec<[f64; 2]>,
    /// What it is.
    pub kind: ZoneKind,
}

/// What a [`Zone`] is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ZoneKind {
    /// A building, shaded by its height relative to the tallest drawn.
    Building {
        /// Roof height, m.
        height_m: f64,
    },
    /// A no-fly zone.
    NoFly,
    /// The flyable area's outline.
    Area,
}

/// A heat map of `values[iy * xs.len() + ix]` at `(xs[ix], ys[iy])` (cell centres). NaN
/// values are drawn as blank (e.g. infeasible positions).
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    /// Colour-bar label with units, e.g. "access path loss (dB)".
    pub colorbar_label: &'a str,
    pub xs: &'a [f64],
    pub ys: &'a [f64],
    pub values: &'a [f64],
    pub overlays: Overlays,
}

/// One line of a line chart, with an optional band (e.g. a 95% confidence band).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    /// `(lower, upper)`, same length as `xs`.
    pub band: Option<(Vec<f64>, Vec<f64>)>,
    /// Drawn dashed (e.g. a second quantity of the same method).
    pub dashed: bool,
}

/// A line chart.
#[derive(Debug, Clone, PartialEq)]
pub struct LineChart<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: Vec<Series>,
    /// Horizontal reference lines `(y, label)`, e.g. the Delta threshold.
    pub hlines: Vec<(f64, String)>,
    /// Logarithmic y axis (for SER/BER curves); non-positive values are skipped.
    pub log_y: bool,
}

/// Renders a heat map with a colour bar, as PNG and SVG.
///
/// Cells are coloured with viridis between the smallest and largest finite value; NaN cells are
/// light grey. The overlays are drawn on top; the colour bar and a legend of the overlay symbols
/// sit on the right. Axes have equal scales unless the map is very elongated.
///
/// # Errors
/// [`ReportError::BadInput`] for empty or non-increasing `xs`/`ys`, a `values` length other
/// than `xs.len() * ys.len()`, no finite value, non-finite overlay coordinates, or an image
/// side outside 160..=8192 px.
pub fn heatmap(map: &Heatmap<'_>, width_px: u32, height_px: u32) -> Result<Figure, ReportError> {
    heatmap::heatmap(map, &HeatmapOptions::default(), width_px, height_px)
}

/// [`heatmap`] with extra settings (fixed colour range, reversed colours).
///
/// # Errors
/// As [`heatmap`], and [`ReportError::BadInput`] for a non-finite or empty `value_range`.
pub fn heatmap_with(
    map: &Heatmap<'_>,
    opts: &HeatmapOptions,
    width_px: u32,
    height_px: u32,
) -> Result<Figure, ReportError> {
    heatmap::heatmap(map, opts, width_px, height_px)
}

/// [`heatmap`] as raw RGB pixels, without PNG encoding (nor the SVG): the same drawing, so
/// the pixels are those of the PNG decoded (for a front end that hands an image to an array
/// library).
///
/// # Errors
/// As [`heatmap`].
pub fn heatmap_rgb(map: &Heatmap<'_>, width_px: u32, height_px: u32) -> Result<Rgb, ReportError> {
    heatmap::heatmap_rgb(map, &HeatmapOptions::default(), width_px, height_px)
}

/// Renders a line chart, as PNG and SVG.
///
/// # Errors
/// [`ReportError::BadInput`] for no series, mismatched `xs`/`ys`/band lengths, no drawable point
/// (finite, and positive on a log axis), or an image side outside 160..=8192 px.
pub fn line_chart(
    chart: &LineChart<'_>,
    width_px: u32,
    height_px: u32,
) -> Result<Figure, ReportError> {
    line::line_chart(chart, &LineOptions::default(), width_px, height_px)
}

/// [`line_chart`] with extra settings (vertical reference lines, fixed ranges, legend place).
///
/// # Errors
/// As [`line_chart`], and [`ReportError::BadInput`] for a fixed range that is not finite with
/// low < high (and positive on a log axis).
pub fn line_chart_with(
    chart: &LineChart<'_>,
    opts: &LineOptions,
    width_px: u32,
    height_px: u32,
) -> Result<Figure, ReportError> {
    line::line_chart(chart, opts, width_px, height_px)
}

/// Renders a grouped bar chart (one group per category, one bar per series), as PNG and SVG.
///
/// # Errors
/// [`ReportError::BadInput`] for no categories or series, a series whose `values` or `errors`
/// length differs from the number of categories, a negative error, no finite value, or an
/// image side outside 160..=8192 px.
pub fn bar_chart(
    chart: &BarChart<'_>,
    width_px: u32,
    height_px: u32,
) -> Result<Figure, ReportError> {
    bar::bar_chart(chart, width_px, height_px)
}
