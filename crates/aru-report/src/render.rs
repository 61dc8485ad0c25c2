//! Drawing the same figure on the bitmap and the SVG backends, PNG encoding, and small helpers
//! shared by the chart kinds (ranges, tick labels, font sizes).

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::{Figure, ReportError, Rgb, font};

/// Smallest and largest accepted image side, px.
pub(crate) const MIN_SIDE_PX: u32 = 160;
pub(crate) const MAX_SIDE_PX: u32 = 8192;

/// Which backend a figure is being drawn on (the heat map draws its raster differently).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Target {
    Png,
    Svg,
}

/// Converts any backend error to [`ReportError::Draw`].
pub(crate) fn draw_err<E: std::fmt::Display>(e: E) -> ReportError {
    ReportError::Draw(e.to_string())
}

pub(crate) fn bad(what: &str, why: impl Into<String>) -> ReportError {
    ReportError::BadInput {
        what: what.to_string(),
        why: why.into(),
    }
}

/// Checks the requested image size.
pub(crate) fn check_size(what: &str, width_px: u32, height_px: u32) -> Result<(), ReportError> {
    for (name, v) in [("width_px", width_px), ("height_px", height_px)] {
        if !(MIN_SIDE_PX..=MAX_SIDE_PX).contains(&v) {
            return Err(bad(
                what,
                format!("{name} = {v} is outside {MIN_SIDE_PX}..={MAX_SIDE_PX}"),
            ));
        }
    }
    Ok(())
}

/// A figure that can be drawn on any plotters backend.
pub(crate) trait Plot {
    /// Draws on `root` (already filled white). May return markup that replaces the SVG
    /// placeholder (see [`finish_svg`]).
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        target: Target,
    ) -> Result<Option<String>, ReportError>;
}

/// Fill colour of the placeholder rectangle the heat map draws in SVG mode; the rectangle is
/// replaced by compact path markup afterwards. No other element uses this colour.
pub(crate) const PLACEHOLDER: RGBColor = RGBColor(1, 2, 3);

/// Draws `plot` as PNG and SVG.
pub(crate) fn render<P: Plot>(
    plot: &P,
    width_px: u32,
    height_px: u32,
) -> Result<Figure, ReportError> {
    let rgb = render_rgb(plot, width_px, height_px)?;
    let png = encode_png(&rgb.pixels, width_px, height_px)?;
    let mut svg = String::new();
    let replacement = {
        let root = SVGBackend::with_string(&mut svg, (width_px, height_px)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let r = plot.draw(&root, Target::Svg)?;
        root.present().map_err(draw_err)?;
        r
    };
    if let Some(markup) = replacement {
        svg = finish_svg(&svg, &markup)?;
    }
    Ok(Figure { png, svg })
}

/// Draws `plot` on the bitmap backend: the pixels [`render`] encodes as PNG.
pub(crate) fn render_rgb<P: Plot>(
    plot: &P,
    width_px: u32,
    height_px: u32,
) -> Result<Rgb, ReportError> {
    font::ensure_font()?;
    let mut pixels = vec![0u8; width_px as usize * height_px as usize * 3];
    {
        let root = BitMapBackend::<plotters::backend::RGBPixel>::with_buffer_and_format(
            &mut pixels,
            (width_px, height_px),
        )
        .map_err(draw_err)?
        .into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        plot.draw(&root, Target::Png)?;
        root.present().map_err(draw_err)?;
    }
    Ok(Rgb {
        width: width_px,
        height: height_px,
        pixels,
    })
}

/// Replaces the placeholder `<rect .. fill="#010203" ../>` by `markup`.
fn finish_svg(svg: &str, markup: &str) -> Result<String, ReportError> {
    let key = "fill=\"#010203\"";
    let at = svg
        .find(key)
        .ok_or_else(|| ReportError::Draw("SVG raster placeholder missing".into()))?;
    let start = svg[..at]
        .rfind("<rect")
        .ok_or_else(|| ReportError::Draw("SVG raster placeholder malformed".into()))?;
    let end = svg[at..]
        .find("/>")
        .map(|e| at + e + 2)
        .ok_or_else(|| ReportError::Draw("SVG raster placeholder malformed".into()))?;
    let mut out = String::with_capacity(svg.len() + markup.len());
    out.push_str(&svg[..start]);
    out.push_str(markup);
    out.push_str(&svg[end..]);
    Ok(out)
}

/// Encodes an RGB8 buffer as PNG.
pub(crate) fn encode_png(
    rgb: &[u8],
    width_px: u32,
    height_px: u32,
) -> Result<Vec<u8>, ReportError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width_px, height_px);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Balanced);
        let mut w = enc
            .write_header()
            .map_err(|e| ReportError::Png(e.to_string()))?;
        w.write_image_data(rgb)
            .map_err(|e| ReportError::Png(e.to_string()))?;
        w.finish().map_err(|e| ReportError::Png(e.to_string()))?;
    }
    Ok(out)
}

/// Font sizes (px) scaled with the image.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sizes {
    pub title: f64,
    pub label: f64,
    pub tick: f64,
    pub small: f64,
    /// The factor the sizes were scaled by (1 at 600 px).
    pub scale: f64,
}

impl Sizes {
    pub(crate) fn for_image(width_px: u32, height_px: u32) -> Self {
        let s = f64::from(width_px.min(height_px)) / 600.0;
        let s = s.clamp(0.6, 3.0);
        Self {
            title: 24.0 * s,
            label: 19.0 * s,
            tick: 16.0 * s,
            small: 15.0 * s,
            scale: s,
        }
    }
}

/// Draws a centred title at the top of `root` and returns the area below it (`root` itself
/// for an empty title). plotters' own `titled` places ab_glyph text too high at large sizes,
/// clipping it; this leaves room for the ascenders.
pub(crate) fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    sz: &Sizes,
) -> Result<DrawingArea<DB, Shift>, ReportError> {
    if title.is_empty() {
        return Ok(root.clone());
    }
    let band = (sz.title * 1.7) as u32 + 4;
    let (w, _) = root.dim_in_pixel();
    let style = TextStyle::from((crate::font::FAMILY, sz.title)).pos(
        plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Top,
        ),
    );
    root.draw(&Text::new(
        title.to_string(),
        ((w / 2) as i32, (sz.title * 0.4) as i32 + 4),
        style,
    ))
    .map_err(draw_err)?;
    Ok(root.margin(band, 0, 0, 0))
}

/// Range `[lo, hi]` of the finite values, or None.
/// The largest magnitude a figure draws: beyond it, spans, paddings and pixel positions can
/// overflow to infinity (and a dash pattern along an infinite line never ends), so a value
/// that large is refused by name rather than drawn wrong.
pub const MAX_DRAWN_MAGNITUDE: f64 = 1e100;

/// Refuses a finite value beyond [`MAX_DRAWN_MAGNITUDE`] (non-finite values are skipped by
/// the renderers, as missing data).
pub(crate) fn check_magnitudes<I: IntoIterator<Item = f64>>(
    what: &str,
    field: &str,
    values: I,
) -> Result<(), ReportError> {
    match values
        .into_iter()
        .find(|v| v.is_finite() && v.abs() > MAX_DRAWN_MAGNITUDE)
    {
        Some(v) => Err(bad(
            what,
            format!(
                "{field} holds {v:e}, beyond the largest magnitude a figure draws ({MAX_DRAWN_MAGNITUDE:e})"
            ),
        )),
        None => Ok(()),
    }
}

pub(crate) fn finite_range<I: IntoIterator<Item = f64>>(values: I) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// Widens a degenerate range (constant data) and pads a proper one by `frac` on each side.
pub(crate) fn pad_range(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    if span <= scale * 1e-12 || span <= f64::MIN_POSITIVE {
        let d = if scale > 0.0 { scale * 0.1 } else { 1.0 };
        return (lo - d, hi + d);
    }
    (lo - span * frac, hi + span * frac)
}

/// "Nice" tick values (steps of 1, 2, 2.5 or 5 times a power of ten) inside `[lo, hi]`, at
/// most about `max_n` of them.
pub(crate) fn nice_ticks(lo: f64, hi: f64, max_n: usize) -> Vec<f64> {
    let span = hi - lo;
    if !(span > 0.0 && span.is_finite()) {
        return vec![lo];
    }
    let raw = span / max_n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil();
    (0..=max_n + 1)
        .map(|k| (first + k as f64) * step)
        .take_while(|v| *v <= hi + step * 1e-9)
        .collect()
}

/// A tick label on an axis spanning `span`: a value within a billionth of the span of zero is
/// zero (a tick stepped to -1.1e-16 prints as 0, not in exponent form).
pub(crate) fn fmt_tick_in(v: f64, span: f64) -> String {
    fmt_tick(if v.abs() <= span.abs() * 1e-9 { 0.0 } else { v })
}

/// A tick label: few digits, no float noise (0.30000000000000004 prints as 0.3).
pub(crate) fn fmt_tick(v: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e6).contains(&a) {
        let s = format!("{v:.2e}");
        // 1.00e-5 -> 1e-5, 2.50e3 -> 2.5e3
        if let Some((m, e)) = s.split_once('e') {
            let m = m.trim_end_matches('0').trim_end_matches('.');
            return format!("{m}e{e}");
        }
        return s;
    }
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_print_without_float_noise() {
        assert_eq!(fmt_tick(0.1 + 0.2), "0.3");
        assert_eq!(fmt_tick(-40.0), "-40");
        assert_eq!(fmt_tick(1e-5), "1e-5");
        assert_eq!(fmt_tick(2500000.0), "2.5e6");
        assert_eq!(fmt_tick(0.0), "0");
        assert_eq!(fmt_tick(125.5), "125.5");
        // A tick stepped near zero on a wide axis is zero; a small value on a small axis is not.
        assert_eq!(fmt_tick_in(-1.1102230246251565e-16, 1.4), "0");
        assert_eq!(fmt_tick_in(1e-5, 4e-5), "1e-5");
    }

    #[test]
    fn nice_ticks_are_round_and_inside() {
        assert_eq!(
            nice_ticks(0.0, 10.0, 5),
            vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]
        );
        assert_eq!(nice_ticks(97.3, 136.1, 6), vec![100.0, 110.0, 120.0, 130.0]);
        assert_eq!(nice_ticks(-1.0, 1.0, 4), vec![-1.0, -0.5, 0.0, 0.5, 1.0]);
        assert_eq!(nice_ticks(3.0, 3.0, 4), vec![3.0]);
    }

    #[test]
    fn constant_ranges_are_padded() {
        assert_eq!(pad_range(5.0, 5.0, 0.05), (4.5, 5.5));
        assert_eq!(pad_range(0.0, 0.0, 0.05), (-1.0, 1.0));
        assert_eq!(pad_range(0.0, 10.0, 0.05), (-0.5, 10.5));
        assert_eq!(
            finite_range([f64::NAN, 3.0, f64::INFINITY, -1.0]),
            Some((-1.0, 3.0))
        );
        assert_eq!(finite_range([f64::NAN]), None);
    }
}
