//! Heat maps over the UAV's service area: a viridis raster with a colour bar and the overlays
//! (sub-region grid, clusters, towers, trajectory, labelled markers).
//!
//! PNG draws every cell. SVG would need one `<rect>` per cell (about 90 bytes each, 14 MB for
//! 400 x 400 cells), so the SVG raster is instead (1) block-averaged down to at most
//! [`MAX_SVG_CELLS`] cells per side, (2) quantised to [`SVG_LEVELS`] colour levels and (3)
//! written as one `<path>` per colour level, with horizontal runs of equal level merged into one
//! sub-rectangle. The result stays well under 1 MB for any input size.

use std::fmt::Write as _;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::colormap::{NAN_COLOR, viridis};
use crate::font::FAMILY;
use crate::render::{
    PLACEHOLDER, Plot, Sizes, Target, bad, check_size, draw_err, fmt_tick, fmt_tick_in, pad_range,
    render, render_rgb,
};
use crate::{Figure, Heatmap, ReportError, Rgb};

/// The plotting area of the map, in metres on both axes.
type PlotArea<DB> = DrawingArea<
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// Largest number of SVG raster cells per side (see the module docs).
pub const MAX_SVG_CELLS: usize = 150;
/// Number of colour levels in the SVG raster.
pub const SVG_LEVELS: usize = 128;

/// Trajectory colour: red, away from every viridis hue.
const PATH_COLOR: RGBColor = RGBColor(0xE4, 0x1A, 0x1C);
/// Tower colour.
const TOWER_COLOR: RGBColor = RGBColor(0xFF, 0x7F, 0x00);

const WHAT: &str = "heat map";

/// Overlay symbol sizes (px) for a base line width, shared by the map and its legend.
struct Symbols {
    lw: u32,
    thick: u32,
    cluster_r: i32,
    tower_s: i32,
    start_r: i32,
    end_q: i32,
}

impl Symbols {
    fn new(sz: &Sizes) -> Self {
        let s = sz.scale;
        let px = |v: f64| (v * s).round().max(2.0) as i32;
        let lw = (1.5 * s).round().max(1.0) as u32;
        Self {
            lw,
            thick: 2 * lw + 1,
            cluster_r: px(4.5),
            tower_s: px(10.0),
            start_r: px(8.0),
            end_q: px(6.0),
        }
    }

    /// IoT cluster: white dot with a black ring.
    fn cluster<DB: DrawingBackend, CT: CoordTranslate>(
        &self,
        area: &DrawingArea<DB, CT>,
        at: CT::From,
    ) -> Result<(), ReportError> {
        let r = self.cluster_r;
        area.draw(
            &(EmptyElement::at(at)
                + Circle::new((0, 0), r, WHITE.filled())
                + Circle::new((0, 0), r, BLACK.stroke_width(1))),
        )
        .map_err(draw_err)
    }

    /// Tower: orange triangle with a black edge.
    fn tower<DB: DrawingBackend, CT: CoordTranslate>(
        &self,
        area: &DrawingArea<DB, CT>,
        at: CT::From,
    ) -> Result<(), ReportError> {
        let s = self.tower_s;
        let tri = vec![(0, -s), (s, s * 2 / 3), (-s, s * 2 / 3)];
        let mut outline = tri.clone();
        outline.push(tri[0]);
        area.draw(
            &(EmptyElement::at(at)
                + Polygon::new(tri, TOWER_COLOR.filled())
                + PathElement::new(outline, BLACK.stroke_width(self.lw))),
        )
        .map_err(draw_err)
    }

    /// Trajectory start: white disc with a thick path-coloured ring.
    fn start<DB: DrawingBackend, CT: CoordTranslate>(
        &self,
        area: &DrawingArea<DB, CT>,
        at: CT::From,
        color: RGBColor,
    ) -> Result<(), ReportError> {
        let r = self.start_r;
        area.draw(
            &(EmptyElement::at(at)
                + Circle::new((0, 0), r, WHITE.filled())
                + Circle::new((0, 0), r, color.stroke_width(self.thick))),
        )
        .map_err(draw_err)
    }

    /// Trajectory end: path-coloured square with a white edge.
    fn end<DB: DrawingBackend, CT: CoordTranslate>(
        &self,
        area: &DrawingArea<DB, CT>,
        at: CT::From,
        color: RGBColor,
    ) -> Result<(), ReportError> {
        let q = self.end_q;
        area.draw(
            &(EmptyElement::at(at)
                + Rectangle::new([(-q, -q), (q, q)], color.filled())
                + Rectangle::new([(-q, -q), (q, q)], WHITE.stroke_width(self.lw))),
        )
        .map_err(draw_err)
    }
}

/// Extra heat-map settings (all off by default).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HeatmapOptions {
    /// Fixed colour range `(low, high)` instead of the data's finite range, e.g. to compare
    /// several maps; values outside take the end colours.
    pub value_range: Option<(f64, f64)>,
    /// Reverse the colour map (bright = low), e.g. when low path loss is the good end.
    pub reverse_colors: bool,
}

pub(crate) fn heatmap(
    map: &Heatmap<'_>,
    opts: &HeatmapOptions,
    width_px: u32,
    height_px: u32,
) -> Result<Figure, ReportError> {
    check_size(WHAT, width_px, height_px)?;
    let prepared = Prepared::new(map, opts)?;
    render(&prepared, width_px, height_px)
}

pub(crate) fn heatmap_rgb(
    map: &Heatmap<'_>,
    opts: &HeatmapOptions,
    width_px: u32,
    height_px: u32,
) -> Result<Rgb, ReportError> {
    check_size(WHAT, width_px, height_px)?;
    let prepared = Prepared::new(map, opts)?;
    render_rgb(&prepared, width_px, height_px)
}

/// Validated input with the derived cell edges and ranges.
struct Prepared<'m, 'a> {
    map: &'m Heatmap<'a>,
    ex: Vec<f64>,
    ey: Vec<f64>,
    vmin: f64,
    vmax: f64,
    has_nan: bool,
    reverse: bool,
    x_range: (f64, f64),
    y_range: (f64, f64),
}

fn check_axis(name: &str, c: &[f64]) -> Result<(), ReportError> {
    if c.is_empty() {
        return Err(bad(WHAT, format!("{name} is empty")));
    }
    if let Some(i) = c.iter().position(|v| !v.is_finite()) {
        return Err(bad(WHAT, format!("{name}[{i}] = {} is not finite", c[i])));
    }
    if let Some(i) = c.windows(2).position(|w| w[1] <= w[0]) {
        return Err(bad(
            WHAT,
            format!("{name} is not strictly increasing at index {}", i + 1),
        ));
    }
    Ok(())
}

/// Cell edges from cell centres (midpoints; the outer cells are symmetric about their centre).
fn edges(c: &[f64]) -> Vec<f64> {
    let n = c.len();
    if n == 1 {
        return vec![c[0] - 0.5, c[0] + 0.5];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(c[0] - (c[1] - c[0]) / 2.0);
    e.extend(c.windows(2).map(|w| (w[0] + w[1]) / 2.0));
    e.push(c[n - 1] + (c[n - 1] - c[n - 2]) / 2.0);
    e
}

fn check_points(name: &str, pts: &[[f64; 2]]) -> Result<(), ReportError> {
    match pts
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        Some(i) => Err(bad(WHAT, format!("overlays.{name}[{i}] is not finite"))),
        None => Ok(()),
    }
}

impl<'m, 'a> Prepared<'m, 'a> {
    fn new(map: &'m Heatmap<'a>, opts: &HeatmapOptions) -> Result<Self, ReportError> {
        check_axis("xs", map.xs)?;
        check_axis("ys", map.ys)?;
        let n = map
            .xs
            .len()
            .checked_mul(map.ys.len())
            .ok_or_else(|| bad(WHAT, "too many cells"))?;
        if map.values.len() != n {
            return Err(bad(
                WHAT,
                format!(
                    "values has {} entries, xs.len() * ys.len() = {} * {} = {n}",
                    map.values.len(),
                    map.xs.len(),
                    map.ys.len()
                ),
            ));
        }
        use crate::render::check_magnitudes;
        check_magnitudes(WHAT, "values", map.values.iter().copied())?;
        check_magnitudes(WHAT, "xs", map.xs.iter().copied())?;
        check_magnitudes(WHAT, "ys", map.ys.iter().copied())?;
        let o = &map.overlays;
        for (field, pts) in [
            ("path_m", &o.path_m),
            ("clusters_m", &o.clusters_m),
            ("towers_m", &o.towers_m),
        ] {
            check_magnitudes(WHAT, field, pts.iter().flat_map(|p| [p[0], p[1]]))?;
        }
        check_magnitudes(
            WHAT,
            "grid lines",
            o.grid_x_m.iter().chain(&o.grid_y_m).copied(),
        )?;
        check_magnitudes(WHAT, "markers", o.markers.iter().flat_map(|m| m.xy_m))?;
        check_magnitudes(
            WHAT,
            "zones",
            o.zones
                .iter()
                .flat_map(|z| z.ring_m.iter().flat_map(|p| [p[0], p[1]])),
        )?;
        let (lo, hi) = crate::render::finite_range(map.values.iter().copied())
            .ok_or_else(|| bad(WHAT, "values has no finite entry"))?;
        let (vmin, vmax) = match opts.value_range {
            Some((a, b)) if a.is_finite() && b.is_finite() && b > a => (a, b),
            Some((a, b)) => {
                return Err(bad(
                    WHAT,
                    format!("value_range ({a}, {b}) must be finite with low < high"),
                ));
            }
            None if hi > lo => (lo, hi),
            None => pad_range(lo, hi, 0.0),
        };
        let has_nan = map.values.iter().any(|v| !v.is_finite());
        let o = &map.overlays;
        check_points("clusters_m", &o.clusters_m)?;
        check_points("towers_m", &o.towers_m)?;
        check_points("path_m", &o.path_m)?;
        for p in &o.paths {
            check_points("paths", &p.points_m)?;
        }
        for (i, z) in o.zones.iter().enumerate() {
            if z.ring_m
                .iter()
                .any(|p| !(p[0].is_finite() && p[1].is_finite()))
            {
                return Err(bad(WHAT, format!("overlays.zones[{i}] is not finite")));
            }
        }
        if let Some(i) = o
            .markers
            .iter()
            .position(|m| !(m.xy_m[0].is_finite() && m.xy_m[1].is_finite()))
        {
            return Err(bad(WHAT, format!("overlays.markers[{i}] is not finite")));
        }
        if let Some(i) = o.grid_x_m.iter().position(|v| !v.is_finite()) {
            return Err(bad(WHAT, format!("overlays.grid_x_m[{i}] is not finite")));
        }
        if let Some(i) = o.grid_y_m.iter().position(|v| !v.is_finite()) {
            return Err(bad(WHAT, format!("overlays.grid_y_m[{i}] is not finite")));
        }
        let ex = edges(map.xs);
        let ey = edges(map.ys);
        // The view holds the map and every overlay point (a tower may stand outside the map).
        let pts = o
            .clusters_m
            .iter()
            .chain(&o.towers_m)
            .chain(&o.path_m)
            .chain(o.paths.iter().flat_map(|p| &p.points_m))
            .copied()
            .chain(o.markers.iter().map(|m| m.xy_m));
        let (mut x0, mut x1) = (ex[0], ex[ex.len() - 1]);
        let (mut y0, mut y1) = (ey[0], ey[ey.len() - 1]);
        let (mut grow_x, mut grow_y) = (false, false);
        // Towers and markers are big symbols: on (or very near) the border they would be cut
        // in half, so they also widen the view.
        let (mx, my) = (0.02 * (x1 - x0), 0.02 * (y1 - y0));
        for p in o
            .towers_m
            .iter()
            .copied()
            .chain(o.markers.iter().map(|m| m.xy_m))
        {
            grow_x |= p[0] < x0 + mx || p[0] > x1 - mx;
            grow_y |= p[1] < y0 + my || p[1] > y1 - my;
        }
        for p in pts {
            if p[0] < x0 || p[0] > x1 {
                grow_x = true;
            }
            if p[1] < y0 || p[1] > y1 {
                grow_y = true;
            }
            x0 = x0.min(p[0]);
            x1 = x1.max(p[0]);
            y0 = y0.min(p[1]);
            y1 = y1.max(p[1]);
        }
        let x_range = if grow_x {
            pad_range(x0, x1, 0.04)
        } else {
            (x0, x1)
        };
        let y_range = if grow_y {
            pad_range(y0, y1, 0.04)
        } else {
            (y0, y1)
        };
        Ok(Self {
            map,
            ex,
            ey,
            vmin,
            vmax,
            has_nan,
            reverse: opts.reverse_colors,
            x_range,
            y_range,
        })
    }

    /// The colour at position `t` in `[0, 1]` of the colour bar.
    fn color(&self, t: f64) -> RGBColor {
        if self.reverse {
            viridis(1.0 - t)
        } else {
            viridis(t)
        }
    }

    fn t(&self, v: f64) -> f64 {
        if v.is_finite() {
            (v - self.vmin) / (self.vmax - self.vmin)
        } else {
            f64::NAN
        }
    }
}

impl Plot for Prepared<'_, '_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        target: Target,
    ) -> Result<Option<String>, ReportError> {
        let map = self.map;
        let (w, h) = root.dim_in_pixel();
        let sz = Sizes::for_image(w, h);
        let body = crate::render::titled(root, map.title, &sz)?;
        let (bw, _) = body.dim_in_pixel();
        let side_w = (f64::from(w) * 0.2).clamp(120.0, 300.0) as u32;
        let (main, side) = body.split_horizontally(bw.saturating_sub(side_w));
        let (mw, mh) = main.dim_in_pixel();

        // Label areas sized from the text they hold.
        let tick_font = TextStyle::from((FAMILY, sz.tick));
        let label_font = TextStyle::from((FAMILY, sz.label));
        let widest_tick = [
            self.y_range.0,
            self.y_range.1,
            (self.y_range.0 + self.y_range.1) / 2.0,
        ]
        .iter()
        .map(|v| {
            main.estimate_text_size(&fmt_tick(*v), &tick_font)
                .map(|s| s.0)
                .unwrap_or(40)
        })
        .max()
        .unwrap_or(40);
        let y_area = widest_tick + (sz.label * 1.4) as u32 + 14;
        let x_area = (sz.tick * 1.3 + sz.label * 1.4) as u32 + 14;
        let m = 12u32;
        // Equal scales on both axes (metres are metres), unless the map is very elongated.
        let (mut ml, mut mr, mut mt, mut mb) = (m, m + 6, m, m);
        let pw = f64::from(mw.saturating_sub(2 * m + 6 + y_area));
        let ph = f64::from(mh.saturating_sub(2 * m + x_area));
        let aspect = (self.x_range.1 - self.x_range.0) / (self.y_range.1 - self.y_range.0);
        if pw > 10.0 && ph > 10.0 && (0.2..=5.0).contains(&aspect) {
            if pw / ph > aspect {
                let extra = (pw - ph * aspect) as u32;
                ml += extra / 2;
                mr += extra - extra / 2;
            } else {
                let extra = (ph - pw / aspect) as u32;
                mt += extra / 2;
                mb += extra - extra / 2;
            }
        }
        let mut chart = ChartBuilder::on(&main)
            .margin_left(ml)
            .margin_right(mr)
            .margin_top(mt)
            .margin_bottom(mb)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(
                self.x_range.0..self.x_range.1,
                self.y_range.0..self.y_range.1,
            )
            .map_err(draw_err)?;
        let spans = (
            self.x_range.1 - self.x_range.0,
            self.y_range.1 - self.y_range.0,
        );
        let fmt_x = |v: &f64| fmt_tick_in(*v, spans.0);
        let fmt = |v: &f64| fmt_tick_in(*v, spans.1);
        chart
            .configure_mesh()
            .disable_x_mesh()
            .disable_y_mesh()
            .x_desc(map.x_label)
            .y_desc(map.y_label)
            .x_labels(7)
            .y_labels(7)
            .label_style(tick_font.clone())
            .axis_desc_style(label_font.clone())
            .x_label_formatter(&fmt_x)
            .y_label_formatter(&fmt)
            .draw()
            .map_err(draw_err)?;
        let area = chart.plotting_area();

        // Raster.
        let markup = match target {
            Target::Png => {
                self.draw_cells(area)?;
                None
            }
            Target::Svg => {
                let (a, b) = (self.ex[0], self.ex[self.ex.len() - 1]);
                let (c, d) = (self.ey[0], self.ey[self.ey.len() - 1]);
                area.draw(&Rectangle::new([(a, c), (b, d)], PLACEHOLDER.filled()))
                    .map_err(draw_err)?;
                Some(self.svg_cells(area))
            }
        };
        // Frame around the map cells.
        let frame = [
            (self.ex[0], self.ey[0]),
            (self.ex[self.ex.len() - 1], self.ey[0]),
            (self.ex[self.ex.len() - 1], self.ey[self.ey.len() - 1]),
            (self.ex[0], self.ey[self.ey.len() - 1]),
            (self.ex[0], self.ey[0]),
        ];
        area.draw(&PathElement::new(
            frame.to_vec(),
            BLACK.mix(0.6).stroke_width(1),
        ))
        .map_err(draw_err)?;

        let lw = Symbols::new(&sz).lw;
        self.draw_overlays(area, lw, &sz)?;
        let plot_top = mt as i32;
        let plot_bottom = (mh - mb - x_area) as i32;
        self.draw_side(&side, plot_top, plot_bottom, lw, &sz)?;
        Ok(markup)
    }
}

impl Prepared<'_, '_> {
    fn draw_cells<DB: DrawingBackend>(&self, area: &PlotArea<DB>) -> Result<(), ReportError> {
        let nx = self.map.xs.len();
        for (iy, row) in self.map.values.chunks_exact(nx).enumerate() {
            for (ix, &v) in row.iter().enumerate() {
                let c = self.color(self.t(v));
                let r = Rectangle::new(
                    [
                        (self.ex[ix], self.ey[iy]),
                        (self.ex[ix + 1], self.ey[iy + 1]),
                    ],
                    c.filled(),
                );
                area.draw(&r).map_err(draw_err)?;
            }
        }
        Ok(())
    }

    /// The compact SVG raster (see the module docs).
    fn svg_cells<DB: DrawingBackend>(&self, area: &PlotArea<DB>) -> String {
        let (nx, ny) = (self.map.xs.len(), self.map.ys.len());
        let bx = nx.div_ceil(MAX_SVG_CELLS);
        let by = ny.div_ceil(MAX_SVG_CELLS);
        let (mx, my) = (nx.div_ceil(bx), ny.div_ceil(by));
        let px: Vec<i32> = (0..=mx)
            .map(|i| {
                area.map_coordinate(&(self.ex[(i * bx).min(nx)], self.ey[0]))
                    .0
            })
            .collect();
        let py: Vec<i32> = (0..=my)
            .map(|j| {
                area.map_coordinate(&(self.ex[0], self.ey[(j * by).min(ny)]))
                    .1
            })
            .collect();
        // Level per block; SVG_LEVELS means "no value".
        let mut paths = vec![String::new(); SVG_LEVELS + 1];
        let mut row = vec![SVG_LEVELS; mx];
        for j in 0..my {
            for (i, level) in row.iter_mut().enumerate() {
                let (mut sum, mut cnt) = (0.0, 0u32);
                for iy in j * by..((j + 1) * by).min(ny) {
                    for ix in i * bx..((i + 1) * bx).min(nx) {
                        let v = self.map.values[iy * nx + ix];
                        if v.is_finite() {
                            sum += v;
                            cnt += 1;
                        }
                    }
                }
                *level = if cnt == 0 {
                    SVG_LEVELS
                } else {
                    let t = self.t(sum / f64::from(cnt)).clamp(0.0, 1.0);
                    ((t * SVG_LEVELS as f64) as usize).min(SVG_LEVELS - 1)
                };
            }
            let (ya, yb) = (py[j].min(py[j + 1]), py[j].max(py[j + 1]));
            let mut i = 0;
            while i < mx {
                let mut k = i + 1;
                while k < mx && row[k] == row[i] {
                    k += 1;
                }
                let (xa, xb) = (px[i], px[k]);
                let _ = write!(
                    paths[row[i]],
                    "M{xa} {ya}h{}v{}h-{}z",
                    xb - xa,
                    yb - ya,
                    xb - xa
                );
                i = k;
            }
        }
        let mut out = String::from("<g shape-rendering=\"crispEdges\">\n");
        for (level, d) in paths.iter().enumerate() {
            if d.is_empty() {
                continue;
            }
            let c = if level == SVG_LEVELS {
                NAN_COLOR
            } else {
                self.color((level as f64 + 0.5) / SVG_LEVELS as f64)
            };
            let _ = writeln!(
                out,
                "<path fill=\"#{:02X}{:02X}{:02X}\" d=\"{d}\"/>",
                c.0, c.1, c.2
            );
        }
        out.push_str("</g>\n");
        out
    }

    /// Buildings (grey, from light for the lowest to near-black for the tallest), no-fly zones
    /// (translucent red, hatched outline), then the area's outline.
    fn draw_zones<DB: DrawingBackend>(
        &self,
        area: &PlotArea<DB>,
        lw: u32,
    ) -> Result<(), ReportError> {
        let o = &self.map.overlays;
        let tallest = o
            .zones
            .iter()
            .filter_map(|z| match z.kind {
                crate::ZoneKind::Building { height_m } => Some(height_m),
                _ => None,
            })
            .fold(0.0f64, f64::max);
        let ring = |z: &crate::Zone| -> Vec<(f64, f64)> {
            z.ring_m.iter().map(|p| (p[0], p[1])).collect()
        };
        for z in &o.zones {
            if let crate::ZoneKind::Building { height_m } = z.kind {
                let f = if tallest > 0.0 {
                    (height_m / tallest).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                let g = (215.0 - 175.0 * f).round() as u8;
                let pts = ring(z);
                area.draw(&Polygon::new(
                    pts.clone(),
                    RGBColor(g, g, g).mix(0.4).filled(),
                ))
                .map_err(draw_err)?;
                let mut outline = pts;
                if let Some(&p) = outline.first() {
                    outline.push(p);
                }
                area.draw(&PathElement::new(outline, BLACK.mix(0.6).stroke_width(1)))
                    .map_err(draw_err)?;
            }
        }
        for z in o.zones.iter().filter(|z| z.kind == crate::ZoneKind::NoFly) {
            let pts = ring(z);
            area.draw(&Polygon::new(
                pts.clone(),
                RGBColor(0xE0, 0x20, 0x20).mix(0.45).filled(),
            ))
            .map_err(draw_err)?;
            let mut outline = pts;
            if let Some(&p) = outline.first() {
                outline.push(p);
            }
            area.draw(&PathElement::new(
                outline,
                RGBColor(0xB0, 0x00, 0x00).stroke_width(2 * lw),
            ))
            .map_err(draw_err)?;
        }
        for z in o.zones.iter().filter(|z| z.kind == crate::ZoneKind::Area) {
            let mut outline = ring(z);
            if let Some(&p) = outline.first() {
                outline.push(p);
            }
            area.draw(&PathElement::new(outline, BLACK.stroke_width(3 * lw)))
                .map_err(draw_err)?;
        }
        Ok(())
    }

    fn draw_overlays<DB: DrawingBackend>(
        &self,
        area: &PlotArea<DB>,
        lw: u32,
        sz: &Sizes,
    ) -> Result<(), ReportError> {
        let o = &self.map.overlays;
        let (ex0, ex1) = (self.ex[0], self.ex[self.ex.len() - 1]);
        let (ey0, ey1) = (self.ey[0], self.ey[self.ey.len() - 1]);
        self.draw_zones(area, lw)?;
        let grid = WHITE.mix(0.85).stroke_width(lw);
        for &gx in &o.grid_x_m {
            area.draw(&PathElement::new(vec![(gx, ey0), (gx, ey1)], grid))
                .map_err(draw_err)?;
        }
        for &gy in &o.grid_y_m {
            area.draw(&PathElement::new(vec![(ex0, gy), (ex1, gy)], grid))
                .map_err(draw_err)?;
        }
        let sym = Symbols::new(sz);
        for p in &o.clusters_m {
            sym.cluster(area, (p[0], p[1]))?;
        }
        for p in &o.towers_m {
            sym.tower(area, (p[0], p[1]))?;
        }
        self.draw_path(area, sz)?;
        let font = TextStyle::from((FAMILY, sz.small));
        let (plot_w, _) = area.dim_in_pixel();
        let plot_x0 = area.get_base_pixel().0;
        for mk in &o.markers {
            let (mx, my) = (mk.xy_m[0], mk.xy_m[1]);
            let d = (7.0 * sz.scale).round().max(4.0) as i32;
            let dia = vec![(0, -d), (d, 0), (0, d), (-d, 0)];
            let mut outline = dia.clone();
            outline.push(dia[0]);
            let e = EmptyElement::at((mx, my))
                + Polygon::new(dia, BLACK.filled())
                + PathElement::new(outline, WHITE.stroke_width(lw));
            area.draw(&e).map_err(draw_err)?;
            if mk.label.is_empty() {
                continue;
            }
            let (tw, th) = area
                .estimate_text_size(&mk.label, &font)
                .map_err(draw_err)?;
            let (tw, th) = (tw as i32, th as i32);
            let at = area.map_coordinate(&(mx, my));
            let right_room = plot_x0 + plot_w as i32 - at.0;
            let ox = if right_room > tw + d + 12 {
                d + 4
            } else {
                -(d + 4) - tw
            };
            let oy = if at.1 - area.get_base_pixel().1 > th + d + 8 {
                -d - th
            } else {
                d
            };
            let e = EmptyElement::at((mx, my))
                + Rectangle::new(
                    [(ox - 3, oy - 2), (ox + tw + 3, oy + th + 2)],
                    WHITE.mix(0.85).filled(),
                )
                + Text::new(mk.label.clone(), (ox, oy), font.clone());
            area.draw(&e).map_err(draw_err)?;
        }
        Ok(())
    }

    fn draw_path<DB: DrawingBackend>(
        &self,
        area: &PlotArea<DB>,
        sz: &Sizes,
    ) -> Result<(), ReportError> {
        let o = &self.map.overlays;
        self.draw_one_path(area, sz, &o.path_m, PATH_COLOR, false)?;
        for p in &o.paths {
            let [r, g, b] = p.rgb;
            self.draw_one_path(area, sz, &p.points_m, RGBColor(r, g, b), true)?;
        }
        Ok(())
    }

    fn draw_one_path<DB: DrawingBackend>(
        &self,
        area: &PlotArea<DB>,
        sz: &Sizes,
        path: &[[f64; 2]],
        path_color: RGBColor,
        segments: bool,
    ) -> Result<(), ReportError> {
        let lw = Symbols::new(sz).lw;
        if path.is_empty() {
            return Ok(());
        }
        let pts: Vec<(f64, f64)> = path.iter().map(|p| (p[0], p[1])).collect();
        let thick = 2 * lw + 1;
        // A path that turns back on itself (out and back along the same cells) loses
        // segments when stroked wide as one polyline: it is stroked segment by segment.
        let pieces: Vec<Vec<(f64, f64)>> = if segments {
            pts.windows(2).map(|w| w.to_vec()).collect()
        } else {
            vec![pts.clone()]
        };
        for piece in &pieces {
            area.draw(&PathElement::new(
                piece.clone(),
                WHITE.mix(0.9).stroke_width(thick + 2 * lw),
            ))
            .map_err(draw_err)?;
        }
        for piece in &pieces {
            area.draw(&PathElement::new(
                piece.clone(),
                path_color.stroke_width(thick),
            ))
            .map_err(draw_err)?;
        }
        // Dots at the visited cells (when they are not too dense to read).
        if pts.len() <= 400 {
            for &p in &pts {
                let e =
                    EmptyElement::at(p) + Circle::new((0, 0), (lw + 2) as i32, path_color.filled());
                area.draw(&e).map_err(draw_err)?;
            }
        }
        // Arrows spaced evenly along the path in pixels.
        let px: Vec<(f64, f64)> = pts
            .iter()
            .map(|p| {
                let c = area.map_coordinate(p);
                (f64::from(c.0), f64::from(c.1))
            })
            .collect();
        let seg_len: Vec<f64> = px
            .windows(2)
            .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
            .collect();
        let total: f64 = seg_len.iter().sum();
        let a = (7.0 * sz.scale).max(4.0);
        if total > 4.0 * a {
            let spacing = (total / 8.0).max(6.0 * a);
            let mut next = spacing / 2.0;
            let mut run = 0.0;
            for (k, &l) in seg_len.iter().enumerate() {
                while l > 0.0 && next <= run + l {
                    let f = (next - run) / l;
                    let (dx, dy) = ((px[k + 1].0 - px[k].0) / l, (px[k + 1].1 - px[k].1) / l);
                    let at = (
                        pts[k].0 + f * (pts[k + 1].0 - pts[k].0),
                        pts[k].1 + f * (pts[k + 1].1 - pts[k].1),
                    );
                    let tip = ((dx * a * 1.2) as i32, (dy * a * 1.2) as i32);
                    let l1 = (
                        (-dx * a - dy * a * 0.8) as i32,
                        (-dy * a + dx * a * 0.8) as i32,
                    );
                    let l2 = (
                        (-dx * a + dy * a * 0.8) as i32,
                        (-dy * a - dx * a * 0.8) as i32,
                    );
                    let e = EmptyElement::at(at)
                        + Polygon::new(vec![tip, l1, l2], path_color.filled())
                        + PathElement::new(vec![tip, l1, l2, tip], WHITE.stroke_width(1));
                    area.draw(&e).map_err(draw_err)?;
                    next += spacing;
                }
                run += l;
            }
        }
        // Start: ring; end: square.
        let sym = Symbols::new(sz);
        sym.start(area, pts[0], path_color)?;
        sym.end(area, pts[pts.len() - 1], path_color)?;
        Ok(())
    }

    /// The colour bar (aligned with the top of the map) and the symbol legend under it.
    fn draw_side<DB: DrawingBackend>(
        &self,
        side: &DrawingArea<DB, Shift>,
        plot_top: i32,
        plot_bottom: i32,
        lw: u32,
        sz: &Sizes,
    ) -> Result<(), ReportError> {
        let o = &self.map.overlays;
        let mut legend: Vec<(&str, u8)> = Vec::new();
        if !o.grid_x_m.is_empty() || !o.grid_y_m.is_empty() {
            legend.push(("sub-regions", 0));
        }
        if !o.clusters_m.is_empty() {
            legend.push(("IoT clusters", 1));
        }
        if !o.towers_m.is_empty() {
            legend.push(("towers", 2));
        }
        if !o.path_m.is_empty() {
            legend.push(("trajectory", 3));
        }
        for (i, p) in o.paths.iter().enumerate().take(100) {
            legend.push((p.label.as_str(), 100 + i as u8));
        }
        if !o.path_m.is_empty() || !o.paths.is_empty() {
            legend.push(("start", 4));
            legend.push(("end", 5));
        }
        if self.has_nan {
            legend.push(("no value", 6));
        }
        use crate::ZoneKind as Z;
        if o.zones.iter().any(|z| matches!(z.kind, Z::Building { .. })) {
            legend.push(("buildings", 7));
        }
        if o.zones.iter().any(|z| z.kind == Z::NoFly) {
            legend.push(("no-fly zones", 8));
        }
        if o.zones.iter().any(|z| z.kind == Z::Area) {
            legend.push(("flyable area", 9));
        }
        let row_h = ((sz.small * 1.5) as i32).max(2 * Symbols::new(sz).tower_s + 6);
        let legend_h = if legend.is_empty() {
            0
        } else {
            row_h * legend.len() as i32 + row_h
        };
        let full = (plot_bottom - plot_top).max(40);
        let bar_h = (full - legend_h).max(full / 2);
        let tick_font = TextStyle::from((FAMILY, sz.tick)).pos(Pos::new(HPos::Left, VPos::Center));
        let label_font = TextStyle::from((FAMILY, sz.label));
        let bar_x0 = 8;
        let bar_w = (sz.tick * 1.4) as i32;
        let bar_x1 = bar_x0 + bar_w;
        let tick_len = (5.0 * sz.scale).round() as i32;
        let gap = (4.0 * sz.scale).round() as i32 + 2;
        let (top, bottom) = (plot_top, plot_top + bar_h);
        let strips = 128;
        let span = self.vmax - self.vmin;
        for k in 0..strips {
            let ya = bottom - (f64::from(bar_h) * f64::from(k) / f64::from(strips)).round() as i32;
            let yb =
                bottom - (f64::from(bar_h) * f64::from(k + 1) / f64::from(strips)).round() as i32;
            let c = self.color((f64::from(k) + 0.5) / f64::from(strips));
            side.draw(&Rectangle::new([(bar_x0, yb), (bar_x1, ya)], c.filled()))
                .map_err(draw_err)?;
        }
        side.draw(&Rectangle::new(
            [(bar_x0, top), (bar_x1, bottom)],
            BLACK.stroke_width(1),
        ))
        .map_err(draw_err)?;
        let ticks = crate::render::nice_ticks(
            self.vmin,
            self.vmax,
            ((bar_h as f64) / (sz.tick * 2.5)).clamp(2.0, 8.0) as usize,
        );
        let mut widest = 0;
        for v in ticks {
            let y = bottom - ((v - self.vmin) / span * f64::from(bar_h)).round() as i32;
            side.draw(&PathElement::new(
                vec![(bar_x1, y), (bar_x1 + tick_len, y)],
                BLACK.stroke_width(1),
            ))
            .map_err(draw_err)?;
            let t = fmt_tick(v);
            widest = widest.max(
                side.estimate_text_size(&t, &tick_font)
                    .map(|s| s.0)
                    .unwrap_or(30) as i32,
            );
            side.draw(&Text::new(
                t,
                (bar_x1 + tick_len + gap, y),
                tick_font.clone(),
            ))
            .map_err(draw_err)?;
        }
        // Colour-bar label, reading bottom to top, right of the ticks.
        let lx = bar_x1 + tick_len + gap + widest + gap + (sz.label * 0.6) as i32;
        let ly = (top + bottom) / 2;
        side.draw(&Text::new(
            self.map.colorbar_label.to_string(),
            (lx, ly),
            label_font
                .transform(FontTransform::Rotate270)
                .pos(Pos::new(HPos::Center, VPos::Center)),
        ))
        .map_err(draw_err)?;

        // Symbol legend, with the same symbol sizes as on the map.
        let font = TextStyle::from((FAMILY, sz.small)).pos(Pos::new(HPos::Left, VPos::Center));
        let sym = Symbols::new(sz);
        let half = sym.tower_s + 2;
        let x0 = 10;
        let mut y = plot_top + bar_h + row_h + row_h / 2;
        for (text, kind) in legend {
            let c = (x0 + half, y);
            let e = EmptyElement::at(c);
            let (hw, hh) = (half, sym.tower_s * 2 / 3 + 1);
            match kind {
                0 => side
                    .draw(
                        &(e + Rectangle::new(
                            [(-hw, -hh), (hw, hh)],
                            RGBColor(0x31, 0x68, 0x8E).filled(),
                        ) + PathElement::new(vec![(-hw, 0), (hw, 0)], WHITE.stroke_width(lw))
                            + PathElement::new(vec![(0, -hh), (0, hh)], WHITE.stroke_width(lw))),
                    )
                    .map_err(draw_err),
                1 => sym.cluster(side, c),
                2 => sym.tower(side, c),
                3 => side
                    .draw(
                        &(e + PathElement::new(
                            vec![(-hw, 0), (hw, 0)],
                            WHITE.stroke_width(sym.thick + 2 * lw),
                        ) + PathElement::new(
                            vec![(-hw, 0), (hw, 0)],
                            PATH_COLOR.stroke_width(sym.thick),
                        )),
                    )
                    .map_err(draw_err),
                4 => sym.start(side, c, PATH_COLOR),
                5 => sym.end(side, c, PATH_COLOR),
                k if k >= 100 => {
                    let [r, g, b] = o.paths[usize::from(k - 100)].rgb;
                    side.draw(
                        &(e + PathElement::new(
                            vec![(-hw, 0), (hw, 0)],
                            WHITE.stroke_width(sym.thick + 2 * lw),
                        ) + PathElement::new(
                            vec![(-hw, 0), (hw, 0)],
                            RGBColor(r, g, b).stroke_width(sym.thick),
                        )),
                    )
                    .map_err(draw_err)
                }
                7 => side
                    .draw(
                        &(e + Rectangle::new(
                            [(-hw, -hh), (hw, hh)],
                            RGBColor(110, 110, 110).filled(),
                        ) + Rectangle::new([(-hw, -hh), (hw, hh)], BLACK.stroke_width(1))),
                    )
                    .map_err(draw_err),
                8 => side
                    .draw(
                        &(e + Rectangle::new(
                            [(-hw, -hh), (hw, hh)],
                            RGBColor(0xE0, 0x20, 0x20).mix(0.45).filled(),
                        ) + Rectangle::new(
                            [(-hw, -hh), (hw, hh)],
                            RGBColor(0xB0, 0, 0).stroke_width(2 * lw),
                        )),
                    )
                    .map_err(draw_err),
                9 => side
                    .draw(
                        &(e + PathElement::new(
                            vec![(-hw, 0), (hw, 0)],
                            BLACK.stroke_width(3 * lw),
                        )),
                    )
                    .map_err(draw_err),
                _ => side
                    .draw(
                        &(e + Rectangle::new([(-hw, -hh), (hw, hh)], NAN_COLOR.filled())
                            + Rectangle::new([(-hw, -hh), (hw, hh)], BLACK.stroke_width(1))),
                    )
                    .map_err(draw_err),
            }?;
            side.draw(&Text::new(
                text.to_string(),
                (x0 + 2 * half + 8, y),
                font.clone(),
            ))
            .map_err(draw_err)?;
            y += row_h;
        }
        Ok(())
    }
}
