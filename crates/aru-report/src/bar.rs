//! Grouped bar charts: one group per category, one bar per series (e.g. return per method per
//! grid size), with optional symmetric error bars and the value printed over each bar when
//! there is room.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::colormap::series_color;
use crate::font::FAMILY;
use crate::render::{
    Plot, Sizes, Target, bad, check_magnitudes, check_size, draw_err, finite_range, fmt_tick,
    fmt_tick_in, nice_ticks, pad_range, render,
};
use crate::{Figure, ReportError};

const WHAT: &str = "bar chart";

/// One series of a bar chart: a value per category.
#[derive(Debug, Clone, PartialEq)]
pub struct BarSeries {
    /// Legend entry.
    pub name: String,
    /// One value per category; NaN draws no bar (marked "n/a").
    pub values: Vec<f64>,
    /// Optional whiskers `(below, above)` the value, both non-negative, one per category:
    /// e.g. a 95% interval's half-width twice, or the distances to the quartiles around a
    /// median (which, for a quantity that cannot be negative, never reach below zero).
    pub errors: Option<Vec<(f64, f64)>>,
}

/// A grouped bar chart: `categories[i]` is a group with one bar per series.
#[derive(Debug, Clone, PartialEq)]
pub struct BarChart<'a> {
    pub title: &'a str,
    /// Name of the category axis (e.g. "grid side (cells)").
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub categories: Vec<String>,
    pub series: Vec<BarSeries>,
}

pub(crate) fn bar_chart(
    chart: &BarChart<'_>,
    width_px: u32,
    height_px: u32,
) -> Result<Figure, ReportError> {
    check_size(WHAT, width_px, height_px)?;
    let p = Prepared::new(chart)?;
    render(&p, width_px, height_px)
}

struct Prepared<'c, 'a> {
    chart: &'c BarChart<'a>,
    y_range: (f64, f64),
}

impl<'c, 'a> Prepared<'c, 'a> {
    fn new(chart: &'c BarChart<'a>) -> Result<Self, ReportError> {
        let n = chart.categories.len();
        if n == 0 {
            return Err(bad(WHAT, "no categories"));
        }
        if chart.series.is_empty() {
            return Err(bad(WHAT, "no series"));
        }
        let mut ys = vec![0.0];
        for (i, s) in chart.series.iter().enumerate() {
            if s.values.len() != n {
                return Err(bad(
                    WHAT,
                    format!(
                        "series[{i}] ({}) has {} values for {n} categories",
                        s.name,
                        s.values.len()
                    ),
                ));
            }
            let name = format!("series[{i}] ({})", s.name);
            check_magnitudes(WHAT, &name, s.values.iter().copied())?;
            if let Some(e) = &s.errors {
                check_magnitudes(
                    WHAT,
                    &format!("{name} errors"),
                    e.iter().flat_map(|v| [v.0, v.1]),
                )?;
                if e.len() != n {
                    return Err(bad(
                        WHAT,
                        format!(
                            "series[{i}] ({}) has {} errors for {n} categories",
                            s.name,
                            e.len()
                        ),
                    ));
                }
                if let Some(k) = e.iter().position(|v| v.0 < 0.0 || v.1 < 0.0) {
                    return Err(bad(
                        WHAT,
                        format!("series[{i}] ({}) errors[{k}] is negative", s.name),
                    ));
                }
            }
            for (k, &v) in s.values.iter().enumerate() {
                if !v.is_finite() {
                    continue;
                }
                ys.push(v);
                if let Some((b, a)) = s
                    .errors
                    .as_ref()
                    .map(|e| e[k])
                    .filter(|e| e.0.is_finite() && e.1.is_finite())
                {
                    ys.push(v - b);
                    ys.push(v + a);
                }
            }
        }
        if ys.len() == 1 {
            return Err(bad(WHAT, "no finite value"));
        }
        let (lo, hi) = finite_range(ys).ok_or_else(|| bad(WHAT, "no finite value"))?;
        let (plo, phi) = pad_range(lo, hi, 0.08);
        // Bars start at zero: do not pad past it.
        let y_range = (
            if lo >= 0.0 { 0.0 } else { plo },
            if hi <= 0.0 { 0.0 } else { phi },
        );
        Ok(Self { chart, y_range })
    }
}

impl Plot for Prepared<'_, '_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        _target: Target,
    ) -> Result<Option<String>, ReportError> {
        let c = self.chart;
        let (w, h) = root.dim_in_pixel();
        let sz = Sizes::for_image(w, h);
        let n = c.categories.len();
        let m = c.series.len();
        let tick_font = TextStyle::from((FAMILY, sz.tick));
        let widest_tick = nice_ticks(self.y_range.0, self.y_range.1, 8)
            .into_iter()
            .map(|v| {
                root.estimate_text_size(&fmt_tick(v), &tick_font)
                    .map(|s| s.0)
                    .unwrap_or(50)
            })
            .max()
            .unwrap_or(50);
        let body = crate::render::titled(root, c.title, &sz)?;
        // A one-row legend above the plot, so it never covers a bar.
        let legend_font =
            TextStyle::from((FAMILY, sz.small)).pos(Pos::new(HPos::Left, VPos::Center));
        let row_h = (sz.small * 1.8) as i32;
        let entries: Vec<(i32, &str)> = c
            .series
            .iter()
            .map(|s| {
                let tw = body
                    .estimate_text_size(&s.name, &legend_font)
                    .map(|t| t.0)
                    .unwrap_or(60);
                (tw as i32 + 16 + 8 + 18, s.name.as_str())
            })
            .collect();
        let total: i32 = entries.iter().map(|e| e.0).sum();
        let mut x = ((body.dim_in_pixel().0 as i32 - total) / 2).max(8);
        let y = row_h / 2 + 2;
        for (j, (wd, name)) in entries.iter().enumerate() {
            let color = series_color(j);
            body.draw(&Rectangle::new(
                [(x, y - 6), (x + 16, y + 6)],
                color.filled(),
            ))
            .map_err(draw_err)?;
            body.draw(&Text::new(
                name.to_string(),
                (x + 22, y),
                legend_font.clone(),
            ))
            .map_err(draw_err)?;
            x += wd;
        }
        let plot_area = body.margin(row_h as u32 + 4, 0, 0, 0);
        let mut builder = ChartBuilder::on(&plot_area);
        builder
            .margin(12)
            .margin_right(24)
            .x_label_area_size((sz.tick * 1.3 + sz.label * 1.4) as u32 + 16)
            .y_label_area_size(widest_tick + (sz.label * 1.3) as u32 + 16);
        let mut chart = builder
            .build_cartesian_2d(0.0..n as f64, self.y_range.0..self.y_range.1)
            .map_err(draw_err)?;
        let y_span = self.y_range.1 - self.y_range.0;
        let fy = |v: &f64| fmt_tick_in(*v, y_span);
        chart
            .configure_mesh()
            .disable_x_mesh()
            .disable_x_axis()
            .x_desc(c.x_label)
            .y_desc(c.y_label)
            .y_labels(8)
            .max_light_lines(0)
            .bold_line_style(BLACK.mix(0.12))
            .label_style(tick_font.clone())
            .axis_desc_style((FAMILY, sz.label))
            .y_label_formatter(&fy)
            .draw()
            .map_err(draw_err)?;

        let group = 0.8;
        let bw = group / m as f64;
        let plot_w = chart.plotting_area().dim_in_pixel().0 as f64;
        let bar_px = plot_w / n as f64 * bw;
        let value_font =
            TextStyle::from((FAMILY, sz.small * 0.85)).pos(Pos::new(HPos::Center, VPos::Bottom));
        let show_values = bar_px >= sz.small * 2.6;
        let na_font = TextStyle::from((FAMILY, sz.small * 0.85))
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Bottom));
        let base = 0f64.clamp(self.y_range.0, self.y_range.1);
        for (j, s) in c.series.iter().enumerate() {
            let color = series_color(j);
            let mut rects = Vec::new();
            for (i, &v) in s.values.iter().enumerate() {
                if v.is_finite() {
                    let x0 = i as f64 + (1.0 - group) / 2.0 + bw * j as f64;
                    rects.push(Rectangle::new(
                        [(x0, base), (x0 + bw * 0.92, v)],
                        color.filled(),
                    ));
                }
            }
            chart.draw_series(rects).map_err(draw_err)?;
            for (i, &v) in s.values.iter().enumerate() {
                let xc = i as f64 + (1.0 - group) / 2.0 + bw * (j as f64 + 0.46);
                if !v.is_finite() {
                    chart
                        .draw_series(std::iter::once(
                            EmptyElement::at((xc, base))
                                + Text::new("n/a", (0, -3), na_font.clone()),
                        ))
                        .map_err(draw_err)?;
                    continue;
                }
                let err = s
                    .errors
                    .as_ref()
                    .map(|e| e[i])
                    .filter(|e| e.0.is_finite() && e.1.is_finite());
                let top = match err {
                    Some((_, a)) if v >= 0.0 => v + a,
                    Some((b, _)) => v - b,
                    None => v,
                };
                if let Some((b, a)) = err {
                    let cap = (bar_px * 0.25).clamp(2.0, 8.0) as i32;
                    let style = BLACK.stroke_width(1);
                    chart
                        .draw_series([PathElement::new(vec![(xc, v - b), (xc, v + a)], style)])
                        .map_err(draw_err)?;
                    for yb in [v - b, v + a] {
                        chart
                            .draw_series(std::iter::once(
                                EmptyElement::at((xc, yb))
                                    + PathElement::new(vec![(-cap, 0), (cap, 0)], style),
                            ))
                            .map_err(draw_err)?;
                    }
                }
                if show_values {
                    let dy = if top >= 0.0 {
                        -3
                    } else {
                        3 + (sz.small * 0.85) as i32
                    };
                    chart
                        .draw_series(std::iter::once(
                            EmptyElement::at((xc, top))
                                + Text::new(fmt_value(v), (0, dy), value_font.clone()),
                        ))
                        .map_err(draw_err)?;
                }
            }
        }
        // Zero line, category axis and category labels.
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, base), (n as f64, base)],
                BLACK.stroke_width(1),
            )))
            .map_err(draw_err)?;
        let label_font = TextStyle::from((FAMILY, sz.tick)).pos(Pos::new(HPos::Center, VPos::Top));
        let area = chart.plotting_area();
        for (i, name) in c.categories.iter().enumerate() {
            let (px, py) = area.map_coordinate(&(i as f64 + 0.5, self.y_range.0));
            root.draw(&Text::new(name.clone(), (px, py + 6), label_font.clone()))
                .map_err(draw_err)?;
        }
        Ok(None)
    }
}

/// A bar's value: three significant digits.
fn fmt_value(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.2e}")
    } else {
        let digits = (2 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    }
}

#[cfg(test)]
mod tests {
    use super::fmt_value;

    #[test]
    fn values_have_three_significant_digits() {
        assert_eq!(fmt_value(12.345), "12.3");
        assert_eq!(fmt_value(0.012345), "0.0123");
        assert_eq!(fmt_value(-1234.6), "-1235");
        assert_eq!(fmt_value(0.0), "0");
    }
}
