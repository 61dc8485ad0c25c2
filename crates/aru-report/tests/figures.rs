//! Figures: decoded PNG size and content, SVG content and size, the embedded font, bad input.

use aru_report::{
    BarChart, BarSeries, Figure, Heatmap, LineChart, Marker, Overlays, ReportError, Series,
    bar_chart, heatmap, heatmap_rgb, line_chart,
};
use proptest::prelude::*;

/// Decodes a PNG into (width, height, RGB bytes).
fn decode(png_bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::io::Cursor::new(png_bytes));
    let mut reader = dec.read_info().expect("valid PNG header");
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut buf).expect("valid PNG data");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// The text contents of every `<text>` element.
fn svg_texts(svg: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(i) = rest.find("<text") {
        rest = &rest[i..];
        let Some(open_end) = rest.find('>') else {
            break;
        };
        let Some(close) = rest.find("</text>") else {
            break;
        };
        let raw = rest[open_end + 1..close].trim();
        out.push(
            raw.replace("&lt;", "<")
                .replace("&gt;", ">")
                .replace("&quot;", "\"")
                .replace("&apos;", "'")
                .replace("&amp;", "&"),
        );
        rest = &rest[close..];
    }
    out
}

fn has_text(svg: &str, text: &str) -> bool {
    svg_texts(svg).iter().any(|t| t == text)
}

fn pixels(rgb: &[u8]) -> impl Iterator<Item = [u8; 3]> + '_ {
    rgb.chunks_exact(3).map(|p| [p[0], p[1], p[2]])
}

fn count_color(rgb: &[u8], c: [u8; 3]) -> usize {
    pixels(rgb).filter(|p| *p == c).count()
}

fn distinct_colors(rgb: &[u8]) -> usize {
    let mut v: Vec<[u8; 3]> = pixels(rgb).collect();
    v.sort_unstable();
    v.dedup();
    v.len()
}

/// Deterministic pseudo-noise in [0, 1).
fn noise(i: u64) -> f64 {
    let mut h = i.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    h ^= h >> 29;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 32;
    (h >> 11) as f64 / (1u64 << 53) as f64
}

fn grid(n: usize) -> Vec<f64> {
    (0..n).map(|i| (i as f64 + 0.5) * 10.0).collect()
}

fn full_overlays() -> Overlays {
    Overlays {
        grid_x_m: vec![100.0, 200.0],
        grid_y_m: vec![100.0, 200.0],
        clusters_m: vec![[50.0, 250.0], [250.0, 50.0]],
        towers_m: vec![[280.0, 20.0]],
        path_m: vec![[15.0, 15.0], [15.0, 150.0], [150.0, 150.0], [285.0, 285.0]],
        markers: vec![
            Marker {
                xy_m: [15.0, 15.0],
                label: "A".into(),
            },
            Marker {
                xy_m: [285.0, 285.0],
                label: "B".into(),
            },
        ],
        paths: vec![],
        zones: vec![
            aru_report::Zone {
                ring_m: vec![
                    [120.0, 120.0],
                    [180.0, 120.0],
                    [180.0, 180.0],
                    [120.0, 180.0],
                ],
                kind: aru_report::ZoneKind::Building { height_m: 30.0 },
            },
            aru_report::Zone {
                ring_m: vec![[200.0, 0.0], [240.0, 0.0], [240.0, 100.0], [200.0, 100.0]],
                kind: aru_report::ZoneKind::NoFly,
            },
            aru_report::Zone {
                ring_m: vec![[0.0, 0.0], [300.0, 0.0], [300.0, 300.0], [0.0, 300.0]],
                kind: aru_report::ZoneKind::Area,
            },
        ],
    }
}

fn sample_map<'a>(xs: &'a [f64], values: &'a [f64]) -> Heatmap<'a> {
    Heatmap {
        title: "Path loss map",
        x_label: "x (m)",
        y_label: "y (m)",
        colorbar_label: "access path loss (dB)",
        xs,
        ys: xs,
        values,
        overlays: full_overlays(),
    }
}

#[test]
fn heatmap_png_has_the_requested_size_and_the_colour_map_ends() {
    let xs = grid(30);
    let mut values: Vec<f64> = (0..900).map(|i| 80.0 + 40.0 * noise(i)).collect();
    values[0] = 80.0; // exact minimum
    values[1] = 120.0; // exact maximum
    values[2] = f64::NAN;
    let map = sample_map(&xs, &values);
    let fig = heatmap(&map, 800, 640).expect("draws");
    let (w, h, rgb) = decode(&fig.png);
    assert_eq!((w, h), (800, 640));
    // The minimum cell is viridis' first colour, the maximum its last, NaN the light grey; at
    // 800 px a 30-cell side is about 15 px, so each cell covers well over 50 pixels.
    assert!(
        count_color(&rgb, [0x44, 0x01, 0x54]) > 50,
        "no viridis(0) cell"
    );
    assert!(
        count_color(&rgb, [0xFD, 0xE7, 0x25]) > 50,
        "no viridis(1) cell"
    );
    assert!(count_color(&rgb, [0xD9, 0xD9, 0xD9]) > 50, "no NaN cell");
    assert!(distinct_colors(&rgb) > 200);
}

#[test]
fn heatmap_svg_holds_the_text_and_no_nan() {
    let xs = grid(30);
    let values: Vec<f64> = (0..900)
        .map(|i| if i % 17 == 0 { f64::NAN } else { noise(i) })
        .collect();
    let fig = heatmap(&sample_map(&xs, &values), 800, 640).expect("draws");
    for text in [
        "Path loss map",
        "x (m)",
        "y (m)",
        "access path loss (dB)",
        "A",
        "B",
    ] {
        assert!(has_text(&fig.svg, text), "SVG lacks {text}");
    }
    assert!(!fig.svg.contains("NaN"));
    assert!(
        !fig.svg.contains("#010203"),
        "raster placeholder left in the SVG"
    );
    assert!(fig.svg.contains("fill=\"#D9D9D9\""), "NaN cells not drawn");
    assert!(fig.svg.starts_with("<svg") && fig.svg.trim_end().ends_with("</svg>"));
}

#[test]
fn large_noisy_heatmap_svg_stays_small() {
    // 400 x 400 cells of noise: no two neighbours share a colour, the worst case for merging.
    let xs = grid(400);
    let values: Vec<f64> = (0..160_000).map(noise).collect();
    let fig = heatmap(&sample_map(&xs, &values), 900, 720).expect("draws");
    assert!(fig.svg.len() < 2_000_000, "SVG is {} bytes", fig.svg.len());
    let raster_paths = fig.svg.matches("<path fill=").count();
    assert!(
        raster_paths <= aru_report::SVG_LEVELS + 1,
        "{raster_paths} raster paths"
    );
    let (w, h, _) = decode(&fig.png);
    assert_eq!((w, h), (900, 720));
}

#[test]
fn figures_are_deterministic() {
    let xs = grid(12);
    let values: Vec<f64> = (0..144).map(noise).collect();
    let a = heatmap(&sample_map(&xs, &values), 640, 480).expect("draws");
    let b = heatmap(&sample_map(&xs, &values), 640, 480).expect("draws");
    assert_eq!(a, b);
    let c1 = line_chart(&chart(vec![series("s", 50, false)]), 640, 400).expect("draws");
    let c2 = line_chart(&chart(vec![series("s", 50, false)]), 640, 400).expect("draws");
    assert_eq!(c1, c2);
}

#[test]
fn heatmap_rgb_is_the_decoded_png_of_heatmap() {
    let xs = grid(30);
    // Noise with NaN cells, every overlay (zones too), and two sizes (one elongated).
    let values: Vec<f64> = (0..900)
        .map(|i| {
            if i % 97 == 0 {
                f64::NAN
            } else {
                noise(i) * 40.0 + 80.0
            }
        })
        .collect();
    for (w, h) in [(640, 560), (900, 300)] {
        let map = sample_map(&xs, &values);
        let fig = heatmap(&map, w, h).expect("draws");
        let rgb = heatmap_rgb(&map, w, h).expect("draws");
        let (dw, dh, decoded) = decode(&fig.png);
        assert_eq!((rgb.width, rgb.height), (dw, dh));
        assert_eq!(rgb.pixels.len(), (w * h * 3) as usize);
        assert!(rgb.pixels == decoded, "pixels differ at {w} x {h}");
    }
    // The same refusals.
    let map = sample_map(&xs, &values);
    assert!(matches!(
        heatmap_rgb(&map, 100, 560),
        Err(ReportError::BadInput { .. })
    ));
    let short = &values[..10];
    assert!(matches!(
        heatmap_rgb(&sample_map(&xs, short), 640, 560),
        Err(ReportError::BadInput { .. })
    ));
}

fn series(name: &str, n: usize, band: bool) -> Series {
    let xs: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let ys: Vec<f64> = xs
        .iter()
        .map(|x| (x * 0.01).sin() + 0.1 * noise(*x as u64))
        .collect();
    Series {
        name: name.into(),
        band: band.then(|| {
            (
                ys.iter().map(|y| y - 0.2).collect(),
                ys.iter().map(|y| y + 0.2).collect(),
            )
        }),
        xs,
        ys,
        dashed: false,
    }
}

fn chart(series: Vec<Series>) -> LineChart<'static> {
    LineChart {
        title: "Learning curve",
        x_label: "episode",
        y_label: "average reward",
        series,
        hlines: vec![(0.1, "Delta = 0.1".into())],
        log_y: false,
    }
}

#[test]
fn line_chart_png_and_svg() {
    let mut dashed = series("SARSA", 300, false);
    dashed.dashed = true;
    dashed.ys[10] = f64::NAN;
    dashed.ys[11] = f64::INFINITY;
    let c = chart(vec![series("Q-learning", 300, true), dashed]);
    let fig = line_chart(&c, 700, 450).expect("draws");
    let (w, h, rgb) = decode(&fig.png);
    assert_eq!((w, h), (700, 450));
    assert!(distinct_colors(&rgb) > 20);
    // The first series colour (Okabe-Ito blue) is drawn.
    assert!(count_color(&rgb, [0x00, 0x72, 0xB2]) > 100);
    for text in [
        "Learning curve",
        "episode",
        "average reward",
        "Q-learning",
        "SARSA",
        "Delta = 0.1",
    ] {
        assert!(has_text(&fig.svg, text), "SVG lacks {text}");
    }
    assert!(!fig.svg.contains("NaN") && !fig.svg.contains("inf"));
}

#[test]
fn ten_thousand_points_per_series_are_thinned() {
    let c = chart(
        (0..4)
            .map(|k| series(&format!("seed {k}"), 10_000, k == 0))
            .collect(),
    );
    let fig = line_chart(&c, 900, 560).expect("draws");
    // Unthinned, four 10,000-point polylines alone would be over 400 kB.
    assert!(fig.svg.len() < 400_000, "SVG is {} bytes", fig.svg.len());
}

#[test]
fn log_axis_skips_non_positive_points_and_constant_series_are_padded() {
    let xs: Vec<f64> = (0..20).map(f64::from).collect();
    let ys: Vec<f64> = xs
        .iter()
        .map(|x| if *x < 3.0 { 0.0 } else { 10f64.powf(-x / 4.0) })
        .collect();
    let mut c = chart(vec![Series {
        name: "BER".into(),
        xs: xs.clone(),
        ys,
        band: None,
        dashed: false,
    }]);
    c.log_y = true;
    let fig = line_chart(&c, 640, 400).expect("draws");
    assert!(has_text(&fig.svg, "BER") && !fig.svg.contains("NaN"));

    let flat = chart(vec![Series {
        name: "flat".into(),
        xs,
        ys: vec![2.5; 20],
        band: None,
        dashed: false,
    }]);
    let fig = line_chart(&flat, 640, 400).expect("a constant series draws");
    assert!(has_text(&fig.svg, "flat"));
    let one = chart(vec![Series {
        name: "one".into(),
        xs: vec![1.0],
        ys: vec![1.0],
        band: None,
        dashed: false,
    }]);
    assert!(line_chart(&one, 640, 400).is_ok());
}

#[test]
fn the_embedded_font_draws_text() {
    let mut c = chart(vec![series("s", 50, false)]);
    c.hlines.clear();
    let with_text = line_chart(&c, 640, 400).expect("draws");
    c.title = "";
    c.x_label = "";
    c.y_label = "";
    c.series[0].name = String::new();
    let without = line_chart(&c, 640, 400).expect("draws");
    let (_, _, a) = decode(&with_text.png);
    let (_, _, b) = decode(&without.png);
    // The title alone covers hundreds of dark anti-aliased pixels.
    let dark = |rgb: &[u8]| pixels(rgb).filter(|p| p.iter().all(|&v| v < 100)).count();
    assert!(dark(&a) > dark(&b) + 300, "{} vs {}", dark(&a), dark(&b));
}

#[test]
fn bar_chart_draws_groups() {
    let b = BarChart {
        title: "Return per method",
        x_label: "grid side (cells)",
        y_label: "return",
        categories: vec!["5 x 5".into(), "10 x 10".into(), "20 x 20".into()],
        series: vec![
            BarSeries {
                name: "MDP".into(),
                values: vec![1.0, 2.0, f64::NAN],
                errors: None,
            },
            BarSeries {
                name: "SARSA".into(),
                values: vec![0.5, -1.0, 3.0],
                errors: Some(vec![(0.1, 0.1), (0.05, 0.2), (0.3, 0.3)]),
            },
        ],
    };
    let fig = bar_chart(&b, 640, 400).expect("draws");
    let (w, h, rgb) = decode(&fig.png);
    assert_eq!((w, h), (640, 400));
    assert!(count_color(&rgb, [0x00, 0x72, 0xB2]) > 500);
    assert!(count_color(&rgb, [0xD5, 0x5E, 0x00]) > 500);
    for text in [
        "Return per method",
        "grid side (cells)",
        "MDP",
        "SARSA",
        "5 x 5",
        "10 x 10",
        "20 x 20",
        "n/a",
    ] {
        assert!(has_text(&fig.svg, text), "SVG lacks {text}");
    }
    assert!(!fig.svg.contains("NaN"));
}

fn is_bad(r: Result<Figure, ReportError>) -> bool {
    matches!(r, Err(ReportError::BadInput { .. }))
}

#[test]
fn bad_input_is_refused() {
    let xs = grid(3);
    let nine: Vec<f64> = (0..9).map(f64::from).collect();
    let ok = sample_map(&xs, &nine);
    assert!(heatmap(&ok, 400, 300).is_ok());
    assert!(
        is_bad(heatmap(&sample_map(&xs, &nine[..8]), 400, 300)),
        "short values"
    );
    assert!(is_bad(heatmap(&sample_map(&[], &[]), 400, 300)), "empty");
    assert!(
        is_bad(heatmap(&sample_map(&xs, &[f64::NAN; 9]), 400, 300)),
        "all NaN"
    );
    assert!(
        is_bad(heatmap(&sample_map(&[0.0, 0.0, 1.0], &nine), 400, 300)),
        "not increasing"
    );
    assert!(
        is_bad(heatmap(&sample_map(&[0.0, f64::NAN, 1.0], &nine), 400, 300)),
        "NaN axis"
    );
    let mut nan_path = sample_map(&xs, &nine);
    nan_path.overlays.path_m.push([f64::NAN, 1.0]);
    assert!(is_bad(heatmap(&nan_path, 400, 300)), "NaN path point");
    assert!(is_bad(heatmap(&ok, 0, 300)), "zero width");
    assert!(is_bad(heatmap(&ok, 400, 100_000)), "huge height");

    assert!(is_bad(line_chart(&chart(vec![]), 400, 300)), "no series");
    let mut short = series("s", 10, true);
    short.ys.pop();
    assert!(
        is_bad(line_chart(&chart(vec![short]), 400, 300)),
        "xs/ys mismatch"
    );
    let mut band = series("s", 10, true);
    if let Some((lo, _)) = band.band.as_mut() {
        lo.pop();
    }
    assert!(
        is_bad(line_chart(&chart(vec![band]), 400, 300)),
        "band mismatch"
    );
    let mut all_nan = series("s", 10, false);
    all_nan.ys = vec![f64::NAN; 10];
    let mut c = chart(vec![all_nan]);
    c.hlines.clear();
    assert!(is_bad(line_chart(&c, 400, 300)), "all NaN");
    let mut neg = series("s", 10, false);
    neg.ys = vec![-1.0; 10];
    let mut c = chart(vec![neg]);
    c.log_y = true;
    assert!(
        is_bad(line_chart(&c, 400, 300)),
        "nothing positive on a log axis"
    );
    let empty = Series {
        name: "e".into(),
        xs: vec![],
        ys: vec![],
        band: None,
        dashed: false,
    };
    assert!(
        is_bad(line_chart(&chart(vec![empty]), 400, 300)),
        "empty series"
    );

    let bars = |categories: Vec<String>, values: Vec<f64>| BarChart {
        title: "t",
        x_label: "x",
        y_label: "y",
        categories,
        series: vec![BarSeries {
            name: "s".into(),
            values,
            errors: None,
        }],
    };
    assert!(
        is_bad(bar_chart(&bars(vec!["a".into()], vec![1.0, 2.0]), 400, 300)),
        "bar mismatch"
    );
    assert!(
        is_bad(bar_chart(&bars(vec![], vec![]), 400, 300)),
        "no categories"
    );
    assert!(
        is_bad(bar_chart(&bars(vec!["a".into()], vec![f64::NAN]), 400, 300)),
        "all NaN bars"
    );
}

fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -1e6..1e6f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(0.0),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_line_charts_never_panic(
        ys in prop::collection::vec(value(), 0..40),
        extra in 0usize..2,
        log_y: bool,
        dashed: bool,
    ) {
        let xs: Vec<f64> = (0..ys.len() + extra).map(|i| i as f64).collect();
        let c = LineChart {
            title: "t", x_label: "x", y_label: "y",
            series: vec![Series { name: "s".into(), xs, ys, band: None, dashed }],
            hlines: vec![(0.5, "h".into())],
            log_y,
        };
        match line_chart(&c, 320, 240) {
            Ok(fig) => prop_assert!(!fig.svg.contains("NaN")),
            Err(e) => prop_assert!(matches!(e, ReportError::BadInput { .. }), "{e}"),
        }
    }

    #[test]
    fn arbitrary_heatmaps_never_panic(
        nx in 1usize..6,
        ny in 1usize..6,
        values in prop::collection::vec(value(), 0..40),
    ) {
        let xs: Vec<f64> = (0..nx).map(|i| i as f64 * 3.0).collect();
        let ys: Vec<f64> = (0..ny).map(|i| i as f64 * 2.0).collect();
        let map = Heatmap {
            title: "t", x_label: "x", y_label: "y", colorbar_label: "v",
            xs: &xs, ys: &ys, values: &values, overlays: Overlays::default(),
        };
        match heatmap(&map, 320, 240) {
            Ok(fig) => prop_assert!(!fig.svg.contains("NaN")),
            Err(e) => prop_assert!(matches!(e, ReportError::BadInput { .. }), "{e}"),
        }
    }
}

#[test]
fn options_reverse_colours_fix_ranges_and_draw_vertical_lines() {
    use aru_report::{HeatmapOptions, LegendPlace, LineOptions, heatmap_with, line_chart_with};
    let xs = grid(10);
    let values: Vec<f64> = (0..100).map(f64::from).collect();
    let map = sample_map(&xs, &values);
    let reversed = HeatmapOptions {
        value_range: None,
        reverse_colors: true,
    };
    let (_, _, rgb) = decode(&heatmap_with(&map, &reversed, 640, 480).expect("draws").png);
    // Reversed, the smallest value (cell 0) is yellow and the largest purple: both still
    // present, so check with a map whose values are all at the low end of a fixed range.
    assert!(count_color(&rgb, [0xFD, 0xE7, 0x25]) > 50);
    let low = vec![0.0; 100];
    let fixed = HeatmapOptions {
        value_range: Some((0.0, 10.0)),
        reverse_colors: true,
    };
    let mut plain = sample_map(&xs, &low);
    plain.overlays = Overlays::default();
    let fig = heatmap_with(&plain, &fixed, 640, 480).expect("draws");
    let (_, _, rgb) = decode(&fig.png);
    let yellow = count_color(&rgb, [0xFD, 0xE7, 0x25]);
    let purple = count_color(&rgb, [0x44, 0x01, 0x54]);
    assert!(
        yellow > 20_000,
        "the whole map is the low (reversed: yellow) end, {yellow} px"
    );
    assert!(
        purple < 2_000,
        "only the colour bar's top is purple, {purple} px"
    );
    let bad_range = HeatmapOptions {
        value_range: Some((5.0, 5.0)),
        reverse_colors: false,
    };
    assert!(is_bad(heatmap_with(&map, &bad_range, 640, 480)));

    let opts = LineOptions {
        vlines: vec![(25.0, "ratio <= Delta at 25".into())],
        x_range: Some((0.0, 100.0)),
        y_range: Some((-2.0, 2.0)),
        legend: LegendPlace::Hidden,
    };
    let fig = line_chart_with(
        &chart(vec![series("Q-learning", 50, false)]),
        &opts,
        640,
        400,
    )
    .expect("draws");
    assert!(has_text(&fig.svg, "ratio <= Delta at 25"));
    assert!(!has_text(&fig.svg, "Q-learning"), "legend hidden");
    let mut log = chart(vec![series("s", 50, false)]);
    log.log_y = true;
    let neg = LineOptions {
        y_range: Some((-1.0, 1.0)),
        ..LineOptions::default()
    };
    assert!(
        is_bad(line_chart_with(&log, &neg, 640, 400)),
        "negative range on a log axis"
    );
}

#[test]
fn the_smallest_and_an_elongated_size_still_draw() {
    let xs = grid(8);
    let values: Vec<f64> = (0..64).map(noise).collect();
    for (w, h) in [(160, 160), (1600, 160), (160, 1200)] {
        heatmap(&sample_map(&xs, &values), w, h)
            .unwrap_or_else(|e| panic!("heat map {w}x{h}: {e}"));
        line_chart(&chart(vec![series("s", 100, true)]), w, h)
            .unwrap_or_else(|e| panic!("line chart {w}x{h}: {e}"));
    }
}

/// Values a hostile table can hold: ordinary, tiny, huge (whose spans overflow), infinite, NaN.
fn hostile() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e3..1e3f64,
        Just(0.0),
        Just(1e-300),
        Just(1.7e308),
        Just(-1.7e308),
        Just(1e150),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(f64::NAN),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Every renderer returns (a figure or a named refusal) on any values: none panics, none
    /// loops (a dashed series over an overflowing range used to draw dashes forever).
    #[test]
    fn renderers_survive_hostile_values(
        ys in proptest::collection::vec(hostile(), 1..6),
        xs in proptest::collection::vec(hostile(), 1..6),
        dashed in any::<bool>(),
        log_y in any::<bool>(),
        h in hostile(),
    ) {
        let n = ys.len().min(xs.len());
        let series = vec![Series {
            name: "s".into(),
            xs: xs[..n].to_vec(),
            ys: ys[..n].to_vec(),
            band: Some((ys[..n].iter().map(|y| y - 1.0).collect(), ys[..n].to_vec())),
            dashed,
        }];
        let chart = LineChart {
            title: "t",
            x_label: "x",
            y_label: "y",
            series,
            hlines: vec![(h, "h".into())],
            log_y,
        };
        if let Err(e) = line_chart(&chart, 400, 300) {
            prop_assert!(matches!(e, ReportError::BadInput { .. }), "{e}");
        }
        let bars = BarChart {
            title: "t",
            x_label: "x",
            y_label: "y",
            categories: (0..n).map(|i| i.to_string()).collect(),
            series: vec![BarSeries {
                name: "s".into(),
                values: ys[..n].to_vec(),
                errors: Some(xs[..n].iter().map(|e| (e.abs(), e.abs())).collect()),
            }],
        };
        if let Err(e) = bar_chart(&bars, 400, 300) {
            prop_assert!(matches!(e, ReportError::BadInput { .. }), "{e}");
        }
        let grid_x: Vec<f64> = vec![0.0, 1.0];
        let values: Vec<f64> = ys.iter().cycle().take(4).copied().collect();
        let map = Heatmap {
            title: "t",
            x_label: "x",
            y_label: "y",
            colorbar_label: "c",
            xs: &grid_x,
            ys: &grid_x,
            values: &values,
            overlays: Overlays {
                path_m: vec![[xs[0], ys[0]], [0.5, 0.5]],
                ..Overlays::default()
            },
        };
        if let Err(e) = heatmap(&map, 300, 300) {
            prop_assert!(matches!(e, ReportError::BadInput { .. }), "{e}");
        }
    }
}

#[test]
fn a_dashed_series_over_an_overflowing_range_is_refused_by_name() {
    let chart = LineChart {
        title: "t",
        x_label: "x",
        y_label: "flight time (s)",
        series: vec![Series {
            name: "q-learning".into(),
            xs: vec![0.0, 1.0],
            ys: vec![1.7e308, -1.7e308],
            band: None,
            dashed: true,
        }],
        hlines: vec![],
        log_y: false,
    };
    let e = line_chart(&chart, 400, 300).unwrap_err().to_string();
    assert!(e.contains("series[0] (q-learning) holds 1.7e308"), "{e}");
}
