//! Line charts: several series with a legend, optional shaded bands (e.g. 95% confidence),
//! dashed series, labelled horizontal reference lines and an optional log y axis.
//!
//! Long series are thinned per pixel column before drawing (first, minimum, maximum and last
//! point of each column, in x order), so 10,000-point series draw the same envelope at a small
//! fraction of the SVG size. Non-finite points (and non-positive ones on a log axis) break the
//! line instead of being drawn.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::colormap::series_color;
use crate::font::FAMILY;
use crate::render::{
    Plot, Sizes, Target, bad, check_magnitudes, check_size, draw_err, finite_range, fmt_tick,
    fmt_tick_in, nice_ticks, pad_range, render,
};
use crate::{Figure, LineChart, ReportError};

const WHAT: &str = "line chart";

/// Where the legend goes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum LegendPlace {
    /// A plot corner with no data point under the legend; where every corner has some, the
    /// y axis grows headroom above the data for it (unless `y_range` is fixed). A legend
    /// never covers a curve.
    #[default]
    Auto,
    UpperLeft,
    UpperRight,
    LowerLeft,
    LowerRight,
    /// No legend.
    Hidden,
}

/// Extra line-chart settings (all off by default).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LineOptions {
    /// Vertical reference lines `(x, label)`, e.g. the episode where the ratio first fell
    /// below Delta.
    pub vlines: Vec<(f64, String)>,
    /// Fixed x range instead of the data's.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range (data units, also on a log axis) instead of the data's.
    pub y_range: Option<(f64, f64)>,
    pub legend: LegendPlace,
}

pub(crate) fn line_chart(
    chart: &LineChart<'_>,
    opts: &LineOptions,
    width_px: u32,
    height_px: u32,
) -> Result<Figure, ReportError> {
    check_size(WHAT, width_px, height_px)?;
    let p = Prepared::new(chart, opts)?;
    render(&p, width_px, height_px)
}

fn fixed_range(
    name: &str,
    r: Option<(f64, f64)>,
    log: bool,
) -> Result<Option<(f64, f64)>, ReportError> {
    match r {
        None => Ok(None),
        Some((a, b)) if a.is_finite() && b.is_finite() && b > a && (!log || a > 0.0) => {
            Ok(Some(if log { (a.log10(), b.log10()) } else { (a, b) }))
        }
        Some((a, b)) => Err(bad(
            WHAT,
            format!(
                "{name} ({a}, {b}) must be finite with low < high{}",
                if log {
                    " and low > 0 on a log axis"
                } else {
                    ""
                }
            ),
        )),
    }
}

struct Prepared<'c, 'a> {
    chart: &'c LineChart<'a>,
    opts: &'c LineOptions,
    x_range: (f64, f64),
    /// In log10 units when `log_y`.
    y_range: (f64, f64),
    /// The corner of an `Auto` legend.
    auto_legend: SeriesLabelPosition,
}

impl<'c, 'a> Prepared<'c, 'a> {
    fn new(chart: &'c LineChart<'a>, opts: &'c LineOptions) -> Result<Self, ReportError> {
        let fixed_x = fixed_range("x_range", opts.x_range, false)?;
        let fixed_y = fixed_range("y_range", opts.y_range, chart.log_y)?;
        if chart.series.is_empty() {
            return Err(bad(WHAT, "no series"));
        }
        for (i, s) in chart.series.iter().enumerate() {
            if s.xs.len() != s.ys.len() {
                return Err(bad(
                    WHAT,
                    format!(
                        "series[{i}] ({}) has {} xs and {} ys",
                        s.name,
                        s.xs.len(),
                        s.ys.len()
                    ),
                ));
            }
            let name = format!("series[{i}] ({})", s.name);
            check_magnitudes(WHAT, &name, s.xs.iter().chain(&s.ys).copied())?;
            if let Some((lo, hi)) = &s.band {
                check_magnitudes(WHAT, &format!("{name} band"), lo.iter().chain(hi).copied())?;
            }
            if let Some((lo, hi)) = &s.band
                && (lo.len() != s.xs.len() || hi.len() != s.xs.len())
            {
                return Err(bad(
                    WHAT,
                    format!(
                        "series[{i}] ({}) band has {} lower and {} upper values for {} xs",
                        s.name,
                        lo.len(),
                        hi.len(),
                        s.xs.len()
                    ),
                ));
            }
        }
        check_magnitudes(WHAT, "hlines", chart.hlines.iter().map(|h| h.0))?;
        check_magnitudes(WHAT, "vlines", opts.vlines.iter().map(|v| v.0))?;
        let log = chart.log_y;
        let ok = |y: f64| y.is_finite() && (!log || y > 0.0);
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        let mut pts: Vec<(f64, f64)> = Vec::new();
        let to_plot = |y: f64| if log { y.log10() } else { y };
        for s in &chart.series {
            for (k, (&x, &y)) in s.xs.iter().zip(&s.ys).enumerate() {
                if !x.is_finite() {
                    continue;
                }
                let mut any = false;
                if ok(y) {
                    ys.push(y);
                    pts.push((x, to_plot(y)));
                    any = true;
                }
                if let Some((lo, hi)) = &s.band {
                    for v in [lo[k], hi[k]] {
                        if ok(v) {
                            ys.push(v);
                            pts.push((x, to_plot(v)));
                            any = true;
                        }
                    }
                }
                if any {
                    xs.push(x);
                }
            }
        }
        let (x_lo, x_hi) = finite_range(xs.iter().copied()).ok_or_else(|| {
            bad(
                WHAT,
                if log {
                    "no finite positive point to draw on a log axis"
                } else {
                    "no finite point to draw"
                },
            )
        })?;
        for (y, _) in &chart.hlines {
            if ok(*y) {
                ys.push(*y);
            }
        }
        let (x_lo, x_hi) = opts
            .vlines
            .iter()
            .map(|v| v.0)
            .filter(|x| x.is_finite())
            .fold((x_lo, x_hi), |(a, b), x| (a.min(x), b.max(x)));
        let (y_lo, y_hi) = finite_range(ys.iter().map(|&y| if log { y.log10() } else { y }))
            .ok_or_else(|| bad(WHAT, "no finite point to draw"))?;
        let x_range = if x_hi > x_lo {
            (x_lo, x_hi)
        } else {
            pad_range(x_lo, x_hi, 0.0)
        };
        let y_range = if log {
            // Whole decades are easier to read; pad constant data by one decade.
            let (a, b) = (y_lo.floor(), y_hi.ceil());
            if b > a { (a, b) } else { (a - 1.0, b + 1.0) }
        } else {
            pad_range(y_lo, y_hi, 0.06)
        };
        let x_range = fixed_x.unwrap_or(x_range);
        let mut y_range = fixed_y.unwrap_or(y_range);
        let (auto_legend, grow) = legend_corner(chart, &pts, x_range, y_range);
        if let Some(frac) = grow
            && fixed_y.is_none()
        {
            let hi = y_range.0 + (y_range.1 - y_range.0) / (1.0 - frac);
            y_range.1 = if log { hi.ceil() } else { hi };
        }
        Ok(Self {
            chart,
            opts,
            x_range,
            y_range,
            auto_legend,
        })
    }

    fn y_of(&self, y: f64) -> Option<f64> {
        if !y.is_finite() {
            return None;
        }
        if self.chart.log_y {
            (y > 0.0).then(|| y.log10())
        } else {
            Some(y)
        }
    }
}

/// Splits a series into runs of drawable points, each thinned to at most about four points per
/// pixel column (`cols` columns over `x_range`).
fn runs(
    xs: &[f64],
    ys: &[f64],
    y_of: impl Fn(f64) -> Option<f64>,
    x_range: (f64, f64),
    cols: usize,
) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for (&x, &y) in xs.iter().zip(ys) {
        match (x.is_finite(), y_of(y)) {
            (true, Some(y)) => cur.push((x, y)),
            _ => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out.into_iter().map(|r| thin(r, x_range, cols)).collect()
}

/// Keeps first, min, max and last of each pixel column, in the original order.
fn thin(run: Vec<(f64, f64)>, x_range: (f64, f64), cols: usize) -> Vec<(f64, f64)> {
    if run.len() <= 4 * cols.max(1) {
        return run;
    }
    let span = (x_range.1 - x_range.0).max(f64::MIN_POSITIVE);
    let col = |x: f64| (((x - x_range.0) / span * cols as f64).floor().max(0.0) as usize).min(cols);
    let mut out = Vec::with_capacity(4 * cols + 4);
    let mut i = 0;
    while i < run.len() {
        let c = col(run[i].0);
        let mut j = i;
        let (mut imin, mut imax) = (i, i);
        while j < run.len() && col(run[j].0) == c {
            if run[j].1 < run[imin].1 {
                imin = j;
            }
            if run[j].1 > run[imax].1 {
                imax = j;
            }
            j += 1;
        }
        let mut keep = [i, imin, imax, j - 1];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for k in keep {
            if k != last {
                out.push(run[k]);
                last = k;
            }
        }
        i = j;
    }
    out
}

impl Plot for Prepared<'_, '_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        target: Target,
    ) -> Result<Option<String>, ReportError> {
        let c = self.chart;
        let (w, h) = root.dim_in_pixel();
        let sz = Sizes::for_image(w, h);
        let tick_font = TextStyle::from((FAMILY, sz.tick));
        let tick_texts: Vec<String> = if c.log_y {
            vec![
                fmt_tick(10f64.powf(self.y_range.0.round())),
                fmt_tick(10f64.powf(self.y_range.1.round())),
            ]
        } else {
            nice_ticks(self.y_range.0, self.y_range.1, 8)
                .into_iter()
                .map(fmt_tick)
                .collect()
        };
        let widest_tick = tick_texts
            .iter()
            .map(|s| {
                root.estimate_text_size(s, &tick_font)
                    .map(|s| s.0)
                    .unwrap_or(50)
            })
            .max()
            .unwrap_or(50);
        let body = crate::render::titled(root, c.title, &sz)?;
        let mut builder = ChartBuilder::on(&body);
        builder
            .margin(12)
            .margin_right(24)
            .x_label_area_size((sz.tick * 1.3 + sz.label * 1.4) as u32 + 14)
            .y_label_area_size(widest_tick + (sz.label * 1.3) as u32 + 16);
        let mut chart = builder
            .build_cartesian_2d(
                self.x_range.0..self.x_range.1,
                self.y_range.0..self.y_range.1,
            )
            .map_err(draw_err)?;
        let (x_span, y_span) = (
            self.x_range.1 - self.x_range.0,
            self.y_range.1 - self.y_range.0,
        );
        let fx = |v: &f64| fmt_tick_in(*v, x_span);
        let fy_log = |v: &f64| fmt_tick(10f64.powf(*v));
        let fy_lin = |v: &f64| fmt_tick_in(*v, y_span);
        {
            let mut mesh = chart.configure_mesh();
            mesh.x_desc(c.x_label)
                .y_desc(c.y_label)
                .x_labels(8)
                .label_style(tick_font.clone())
                .axis_desc_style((FAMILY, sz.label))
                .bold_line_style(BLACK.mix(0.12))
                .light_line_style(BLACK.mix(0.04))
                .max_light_lines(4)
                .x_label_formatter(&fx);
            if c.log_y {
                let decades = (self.y_range.1 - self.y_range.0).round() as usize;
                mesh.y_labels(decades.min(10) + 1)
                    .max_light_lines(0)
                    .y_label_formatter(&fy_log);
            } else {
                mesh.y_labels(8).y_label_formatter(&fy_lin);
            }
            mesh.draw().map_err(draw_err)?;
        }
        let cols = chart.plotting_area().dim_in_pixel().0 as usize;
        let plot_h = chart.plotting_area().dim_in_pixel().1 as usize;
        let lw = (f64::from(w.min(h)) / 300.0).round().max(1.0) as u32 + 1;

        // Bands first, under every line.
        for (i, s) in c.series.iter().enumerate() {
            let Some((lo, hi)) = &s.band else { continue };
            let color = series_color(i).mix(0.18);
            // A band is drawn over the runs where both edges are drawable.
            let mut pts_lo: Vec<(f64, f64)> = Vec::new();
            let mut pts_hi: Vec<(f64, f64)> = Vec::new();
            for (k, (&x, (&a, &b))) in s.xs.iter().zip(lo.iter().zip(hi)).enumerate() {
                let good = x.is_finite() && self.y_of(a).is_some() && self.y_of(b).is_some();
                if good {
                    pts_lo.push((x, self.y_of(a).unwrap_or(0.0)));
                    pts_hi.push((x, self.y_of(b).unwrap_or(0.0)));
                }
                if (!good || k + 1 == s.xs.len()) && !pts_lo.is_empty() {
                    let l = thin(std::mem::take(&mut pts_lo), self.x_range, cols);
                    let u = thin(std::mem::take(&mut pts_hi), self.x_range, cols);
                    let mut poly = u;
                    poly.extend(l.into_iter().rev());
                    chart
                        .draw_series(std::iter::once(Polygon::new(poly, color.filled())))
                        .map_err(draw_err)?;
                }
            }
        }

        // Reference lines.
        let (x0, x1) = self.x_range;
        let ref_color = BLACK.mix(0.75);
        let ref_font = TextStyle::from((FAMILY, sz.small))
            .color(&ref_color)
            .pos(Pos::new(HPos::Right, VPos::Bottom));
        for (y, _) in &c.hlines {
            let Some(yv) = self.y_of(*y) else { continue };
            if yv < self.y_range.0 || yv > self.y_range.1 {
                continue;
            }
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(x0, yv), (x1, yv)],
                    6,
                    4,
                    BLACK.mix(0.6).stroke_width((lw / 2).max(1)),
                ))
                .map_err(draw_err)?;
        }

        let vline_font = TextStyle::from((FAMILY, sz.small))
            .color(&ref_color)
            .pos(Pos::new(HPos::Left, VPos::Top));
        for (x, _) in &self.opts.vlines {
            if !(x.is_finite() && *x >= x0 && *x <= x1) {
                continue;
            }
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(*x, self.y_range.0), (*x, self.y_range.1)],
                    6,
                    4,
                    BLACK.mix(0.6).stroke_width((lw / 2).max(1)),
                ))
                .map_err(draw_err)?;
        }

        // Lines.
        let mut all_pts: Vec<(f64, f64)> = Vec::new();
        for (i, s) in c.series.iter().enumerate() {
            let color = series_color(i);
            let style = color.stroke_width(lw);
            let legend_style = style;
            let rs = runs(&s.xs, &s.ys, |y| self.y_of(y), self.x_range, cols);
            let has_band = s.band.is_some();
            let mut labelled = false;
            for r in rs {
                all_pts.extend(r.iter().step_by((r.len() / 200).max(1)));
                let single = r.len() == 1;
                // Jagged runs (raw noisy per-episode data) are drawn 1 px wide: thick, they
                // read as a solid ribbon. Smooth curves keep the full width.
                let style = if jagged(&r, self.y_range, plot_h, cols) {
                    color.stroke_width(1)
                } else {
                    style
                };
                let anno = if single {
                    chart
                        .draw_series(std::iter::once(Circle::new(
                            r[0],
                            lw as i32 + 2,
                            color.filled(),
                        )))
                        .map_err(draw_err)?
                } else if target == Target::Png {
                    // Two-point pieces: the bitmap backend joins thick polylines with unlimited
                    // miters, which grow spikes at sharp turns.
                    let area = chart.plotting_area();
                    let to_px = |p: &(f64, f64)| {
                        let c = area.map_coordinate(p);
                        (f64::from(c.0), f64::from(c.1))
                    };
                    let parts = pieces(&r, to_px, s.dashed.then_some((10.0, 6.0)));
                    chart
                        .draw_series(parts.into_iter().map(|p| PathElement::new(p, style)))
                        .map_err(draw_err)?
                } else if s.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(r, 10, 6, style))
                        .map_err(draw_err)?
                } else {
                    chart
                        .draw_series(LineSeries::new(r, style))
                        .map_err(draw_err)?
                };
                if !labelled && !s.name.is_empty() {
                    labelled = true;
                    let dashed = s.dashed;
                    anno.label(s.name.clone()).legend(move |(x, y)| {
                        let band = if has_band {
                            color.mix(0.18)
                        } else {
                            TRANSPARENT
                        };
                        let gap = if dashed { 6 } else { 0 };
                        EmptyElement::at((x, y))
                            + Rectangle::new([(0, -6), (24, 6)], band.filled())
                            + PathElement::new(vec![(0, 0), (9, 0)], legend_style)
                            + PathElement::new(vec![(9 + gap, 0), (24, 0)], legend_style)
                    });
                }
            }
        }
        // Reference-line labels last, on a light box, so no line hides them.
        for (y, label) in &c.hlines {
            let Some(yv) = self.y_of(*y) else { continue };
            if yv < self.y_range.0 || yv > self.y_range.1 || label.is_empty() {
                continue;
            }
            let (tw, th) = root
                .estimate_text_size(label, &ref_font)
                .map_err(draw_err)?;
            let (tw, th) = (tw as i32, th as i32);
            let e = EmptyElement::at((x1, yv))
                + Rectangle::new([(-tw - 10, -th - 6), (-2, -2)], WHITE.mix(0.85).filled())
                + Text::new(label.clone(), (-6, -4), ref_font.clone());
            chart.draw_series(std::iter::once(e)).map_err(draw_err)?;
        }
        let plot_w = chart.plotting_area().dim_in_pixel().0 as i32;
        for (x, label) in &self.opts.vlines {
            if !(x.is_finite() && *x >= x0 && *x <= x1) || label.is_empty() {
                continue;
            }
            let (tw, th) = root
                .estimate_text_size(label, &vline_font)
                .map_err(draw_err)?;
            let (tw, th) = (tw as i32, th as i32);
            // Right of the line, or left of it near the right edge.
            let px = chart
                .plotting_area()
                .map_coordinate(&(*x, self.y_range.1))
                .0
                - chart.plotting_area().get_base_pixel().0;
            let ox = if px + tw + 12 < plot_w { 5 } else { -tw - 5 };
            let e = EmptyElement::at((*x, self.y_range.1))
                + Rectangle::new(
                    [(ox - 2, 3), (ox + tw + 2, th + 7)],
                    WHITE.mix(0.85).filled(),
                )
                + Text::new(label.clone(), (ox, 5), vline_font.clone());
            chart.draw_series(std::iter::once(e)).map_err(draw_err)?;
        }
        let place = match self.opts.legend {
            LegendPlace::Auto => Some(self.auto_legend.clone()),
            LegendPlace::UpperLeft => Some(SeriesLabelPosition::UpperLeft),
            LegendPlace::UpperRight => Some(SeriesLabelPosition::UpperRight),
            LegendPlace::LowerLeft => Some(SeriesLabelPosition::LowerLeft),
            LegendPlace::LowerRight => Some(SeriesLabelPosition::LowerRight),
            LegendPlace::Hidden => None,
        };
        if let Some(pos) = place
            && c.series.iter().any(|s| !s.name.is_empty())
        {
            chart
                .configure_series_labels()
                .position(pos)
                .margin(10)
                .legend_area_size(30)
                .label_font((FAMILY, sz.small))
                .background_style(WHITE.mix(0.88))
                .border_style(BLACK.mix(0.35))
                .draw()
                .map_err(draw_err)?;
        }
        Ok(None)
    }
}

/// Splits a polyline into two-point pieces; with `dash = Some((on_px, off_px))`, only the
/// "on" parts of a dash pattern measured in pixels along the line (`to_px` maps to pixels).
fn pieces(
    run: &[(f64, f64)],
    to_px: impl Fn(&(f64, f64)) -> (f64, f64),
    dash: Option<(f64, f64)>,
) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::with_capacity(run.len());
    let Some((on, off)) = dash else {
        out.extend(run.windows(2).map(|w| vec![w[0], w[1]]));
        return out;
    };
    let period = on + off;
    let mut pos = 0.0;
    for w in run.windows(2) {
        let (a, b) = (to_px(&w[0]), to_px(&w[1]));
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        if !(len > 0.0 && len.is_finite()) {
            continue;
        }
        if len / period > 1e5 {
            // Longer than any canvas: solid (a dash pattern there would never be seen).
            out.push(vec![w[0], w[1]]);
            continue;
        }
        let at = |t: f64| {
            (
                w[0].0 + (w[1].0 - w[0].0) * t / len,
                w[0].1 + (w[1].1 - w[0].1) * t / len,
            )
        };
        let mut t = 0.0;
        while t < len {
            let drawing = pos < on;
            let left = if drawing { on - pos } else { period - pos };
            let step = left.min(len - t);
            if drawing {
                out.push(vec![at(t), at(t + step)]);
            }
            pos += step;
            if pos >= period {
                pos -= period;
            }
            t += step;
        }
    }
    out
}

/// Whether a (thinned) run travels up and down much more than a readable curve: its total
/// vertical travel in pixels exceeds twelve plot widths.
fn jagged(run: &[(f64, f64)], y_range: (f64, f64), plot_h: usize, plot_w: usize) -> bool {
    let span = (y_range.1 - y_range.0).max(f64::MIN_POSITIVE);
    let travel: f64 = run.windows(2).map(|w| (w[1].1 - w[0].1).abs()).sum::<f64>() / span;
    travel * plot_h as f64 > 12.0 * plot_w.max(1) as f64
}

/// The fraction of the plot's height and width a legend of `chart`'s named series takes
/// (estimated for the default sizes; generous, so that the estimate errs on the empty side).
fn legend_box(chart: &LineChart<'_>) -> (f64, f64) {
    let named: Vec<&str> = chart
        .series
        .iter()
        .filter(|s| !s.name.is_empty())
        .map(|s| s.name.as_str())
        .collect();
    let longest = named.iter().map(|n| n.chars().count()).max().unwrap_or(0);
    let h = (named.len() as f64 * 0.055 + 0.06).min(0.6);
    let w = (longest as f64 * 0.012 + 0.1).min(0.7);
    (h, w)
}

/// The corner for an `Auto` legend: one with no point under the legend's box if there is one
/// (upper right, upper left, lower right, lower left in that order); else the upper corner with
/// fewer points and `Some(fraction)` of the height to add above the data for it.
fn legend_corner(
    chart: &LineChart<'_>,
    pts: &[(f64, f64)],
    xr: (f64, f64),
    yr: (f64, f64),
) -> (SeriesLabelPosition, Option<f64>) {
    let (h, w) = legend_box(chart);
    let (xs, ys) = (
        (xr.1 - xr.0).max(f64::MIN_POSITIVE),
        (yr.1 - yr.0).max(f64::MIN_POSITIVE),
    );
    let under = |right: bool, top: bool| {
        pts.iter()
            .filter(|(x, y)| {
                let fx = (x - xr.0) / xs;
                let fy = (y - yr.0) / ys;
                let in_x = if right { fx > 1.0 - w } else { fx < w };
                let in_y = if top { fy > 1.0 - h } else { fy < h };
                in_x && in_y
            })
            .count()
    };
    let corners = [
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::UpperLeft, false, true),
        (SeriesLabelPosition::LowerRight, true, false),
        (SeriesLabelPosition::LowerLeft, false, false),
    ];
    for (pos, right, top) in corners {
        if under(right, top) == 0 {
            return (pos, None);
        }
    }
    let pos = if under(true, true) <= under(false, true) {
        SeriesLabelPosition::UpperRight
    } else {
        SeriesLabelPosition::UpperLeft
    };
    (pos, Some(h + 0.03))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_the_envelope_and_order() {
        let run: Vec<(f64, f64)> = (0..10_000)
            .map(|i| (f64::from(i), f64::from(i % 7)))
            .collect();
        let t = thin(run, (0.0, 9999.0), 100);
        assert!(t.len() <= 4 * 101, "{} points", t.len());
        assert!(t.windows(2).all(|w| w[0].0 < w[1].0));
        assert_eq!(t[0], (0.0, 0.0));
        assert_eq!(t[t.len() - 1], (9999.0, (9999 % 7) as f64));
        assert!(t.iter().any(|p| p.1 == 6.0) && t.iter().any(|p| p.1 == 0.0));
    }

    #[test]
    fn noise_is_jagged_and_smooth_curves_are_not() {
        let noisy: Vec<(f64, f64)> = (0..3000)
            .map(|i| (f64::from(i), if i % 2 == 0 { 0.0 } else { 1.0 }))
            .collect();
        assert!(jagged(&noisy, (0.0, 1.0), 400, 800));
        let smooth: Vec<(f64, f64)> = (0..3000)
            .map(|i| (f64::from(i), (f64::from(i) / 300.0).sin()))
            .collect();
        assert!(!jagged(&smooth, (-1.0, 1.0), 400, 800));
    }

    #[test]
    fn dashes_follow_the_pattern_across_segments() {
        let id = |p: &(f64, f64)| *p;
        let run = [(0.0, 0.0), (12.0, 0.0), (30.0, 0.0)];
        let d = pieces(&run, id, Some((10.0, 6.0)));
        // On 0-10, off 10-16, on 16-26, off 26-30.
        assert_eq!(
            d,
            vec![
                vec![(0.0, 0.0), (10.0, 0.0)],
                vec![(16.0, 0.0), (26.0, 0.0)]
            ]
        );
        let solid = pieces(&run, id, None);
        assert_eq!(solid.len(), 2);
    }

    #[test]
    fn runs_break_at_non_finite_points() {
        let xs = [0.0, 1.0, 2.0, 3.0, 4.0];
        let ys = [1.0, f64::NAN, 2.0, 3.0, f64::INFINITY];
        let r = runs(&xs, &ys, |y| y.is_finite().then_some(y), (0.0, 4.0), 100);
        assert_eq!(r, vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]);
    }
}
