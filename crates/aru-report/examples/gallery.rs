//! Renders sample figures into a directory (default /tmp/aru-gallery) to look at them:
//! `cargo run -p aru-report --example gallery --release [-- DIR]`.

use aru_report::{
    BarChart, BarSeries, Block, Heatmap, LineChart, LineOptions, Marker, Overlays, Report,
    ReportFigure, Section, Series, Table, Verdict, bar_chart, heatmap, line_chart, line_chart_with,
    render_html,
};

fn write(dir: &std::path::Path, name: &str, fig: &aru_report::Figure) -> std::io::Result<()> {
    let took = LAST.with(|t| t.get().elapsed());
    std::fs::write(dir.join(format!("{name}.png")), &fig.png)?;
    std::fs::write(dir.join(format!("{name}.svg")), &fig.svg)?;
    println!(
        "{name}: png {} bytes, svg {} bytes, drawn in {:.1} ms (both formats)",
        fig.png.len(),
        fig.svg.len(),
        took.as_secs_f64() * 1e3
    );
    restart();
    Ok(())
}

thread_local! {
    static LAST: std::cell::Cell<std::time::Instant> = std::cell::Cell::new(std::time::Instant::now());
}

/// Restarts the figure timer (the time printed covers the drawing since the last figure).
fn restart() {
    LAST.with(|t| t.set(std::time::Instant::now()));
}

/// Deterministic pseudo-noise in [-1, 1] (no RNG needed for a picture).
fn hash_noise(x: f64) -> f64 {
    let mut h = x.to_bits().wrapping_mul(0x9E37_79B9_7F4A_7C15);
    h ^= h >> 29;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 32;
    (h >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::path::PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "/tmp/aru-gallery".into()),
    );
    std::fs::create_dir_all(&dir)?;

    // A path-loss-like map: 1000 m x 1000 m, tower at (850, 150).
    for (name, n) in [("heatmap_40", 40usize), ("heatmap_400", 400)] {
        let step = 1000.0 / n as f64;
        let xs: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) * step).collect();
        let ys = xs.clone();
        let tower = [850.0, 150.0];
        let mut values = Vec::with_capacity(n * n);
        for &y in &ys {
            for &x in &xs {
                let d = ((x - tower[0]).powi(2) + (y - tower[1]).powi(2) + 100.0f64.powi(2)).sqrt();
                let v = 32.4
                    + 20.0 * 2.4f64.log10()
                    + 30.0 * d.log10()
                    + 6.0 * ((x / 90.0).sin() * (y / 130.0).cos());
                // A no-fly zone.
                let nofly = (x - 300.0).abs() < 60.0 && (y - 650.0).abs() < 60.0;
                values.push(if nofly { f64::NAN } else { v });
            }
        }
        let path: Vec<[f64; 2]> = [
            [100.0, 100.0],
            [100.0, 300.0],
            [300.0, 300.0],
            [500.0, 300.0],
            [500.0, 500.0],
            [700.0, 500.0],
            [700.0, 700.0],
            [900.0, 700.0],
            [900.0, 900.0],
        ]
        .to_vec();
        let map = Heatmap {
            title: "Access path loss and the learned trajectory",
            x_label: "x (m)",
            y_label: "y (m)",
            colorbar_label: "access path loss (dB)",
            xs: &xs,
            ys: &ys,
            values: &values,
            overlays: Overlays {
                grid_x_m: vec![200.0, 400.0, 600.0, 800.0],
                grid_y_m: vec![200.0, 400.0, 600.0, 800.0],
                clusters_m: vec![
                    [150.0, 720.0],
                    [420.0, 180.0],
                    [610.0, 830.0],
                    [780.0, 390.0],
                    [260.0, 460.0],
                ],
                towers_m: vec![tower],
                path_m: path,
                markers: vec![
                    Marker {
                        xy_m: [100.0, 100.0],
                        label: "A (take-off)".into(),
                    },
                    Marker {
                        xy_m: [900.0, 900.0],
                        label: "B (landing)".into(),
                    },
                ],
                paths: vec![],
                zones: vec![],
            },
        };
        restart();
        write(&dir, name, &heatmap(&map, 900, 720)?)?;
        if n == 40 {
            restart();
            write(&dir, "heatmap_small", &heatmap(&map, 420, 340)?)?;
            write(&dir, "heatmap_large", &heatmap(&map, 1800, 1440)?)?;
        }
    }

    // Learning curves: 10,000 episodes, three methods, with 95% bands.
    let n = 10_000;
    let xs: Vec<f64> = (1..=n).map(f64::from).collect();
    let mk = |name: &str, rate: f64, top: f64, noise: f64, dashed: bool, band: bool| {
        let ys: Vec<f64> = xs
            .iter()
            .map(|&e| top * (1.0 - (-e / rate).exp()) - 0.6 + noise * hash_noise(e))
            .collect();
        let half: Vec<f64> = xs
            .iter()
            .map(|&e| 0.05 + 0.3 * (-e / (2.0 * rate)).exp())
            .collect();
        Series {
            name: name.into(),
            band: band.then(|| {
                (
                    ys.iter().zip(&half).map(|(y, h)| y - h).collect(),
                    ys.iter().zip(&half).map(|(y, h)| y + h).collect(),
                )
            }),
            xs: xs.clone(),
            ys,
            dashed,
        }
    };
    let chart = LineChart {
        title: "Average reward per episode (sigmoid reward)",
        x_label: "episode",
        y_label: "average reward",
        series: vec![
            mk("Q-learning", 1500.0, 1.4, 0.05, false, true),
            mk("SARSA", 2500.0, 1.35, 0.05, false, true),
            mk("MDP", 200.0, 1.45, 0.01, true, false),
        ],
        hlines: vec![(0.8, "target 0.8".into())],
        log_y: false,
    };
    restart();
    let curve = line_chart(&chart, 900, 560)?;
    write(&dir, "learning_curve", &curve)?;

    // Fig. 6 style: the ratio |Q0 - AR| / |Q0 + AR| on a log axis with the Delta line and the
    // episode where it first falls below Delta; a fixed y range clips the first episodes.
    let eps: Vec<f64> = (1..=3000).map(f64::from).collect();
    let ratio_of = |rate: f64| -> Vec<f64> {
        eps.iter()
            .map(|e| 0.9 * (-e / rate).exp() + 0.004 * (1.0 + hash_noise(e * rate)))
            .collect()
    };
    let (q, s_) = (ratio_of(300.0), ratio_of(700.0));
    let first_below = |r: &[f64]| eps.iter().zip(r).find(|(_, v)| **v <= 0.1).map(|(e, _)| *e);
    let mut opts = LineOptions::default();
    for (name, r) in [("Q-learning", &q), ("SARSA", &s_)] {
        if let Some(e) = first_below(r) {
            opts.vlines.push((e, format!("{name} <= Delta at {e}")));
        }
    }
    opts.y_range = Some((1e-3, 1.5));
    let ratio = LineChart {
        title: "Ratio |Q0 - AR| / |Q0 + AR| per episode",
        x_label: "episode",
        y_label: "ratio",
        series: vec![
            Series {
                name: "Q-learning".into(),
                xs: eps.clone(),
                ys: q,
                band: None,
                dashed: false,
            },
            Series {
                name: "SARSA".into(),
                xs: eps.clone(),
                ys: s_,
                band: None,
                dashed: true,
            },
        ],
        hlines: vec![(0.1, "Delta = 0.1".into())],
        log_y: true,
    };
    restart();
    write(
        &dir,
        "ratio_log",
        &line_chart_with(&ratio, &opts, 900, 560)?,
    )?;

    let bars = BarChart {
        title: "Return from A per method and grid size",
        x_label: "grid side (cells)",
        y_label: "return",
        categories: ["5", "10", "20", "40"].map(String::from).to_vec(),
        series: vec![
            BarSeries {
                name: "Q-learning".into(),
                values: vec![3.2, 6.1, 11.8, 20.5],
                errors: Some(vec![(0.2, 0.2), (0.4, 0.4), (0.9, 0.9), (1.8, 1.8)]),
            },
            BarSeries {
                name: "SARSA".into(),
                values: vec![3.0, 6.3, 12.4, 22.0],
                errors: Some(vec![(0.3, 0.3), (0.5, 0.5), (0.8, 0.8), (1.5, 1.5)]),
            },
            BarSeries {
                name: "MDP".into(),
                values: vec![3.4, 6.4, 12.6, f64::NAN],
                errors: None,
            },
        ],
    };
    restart();
    let bar_fig = bar_chart(&bars, 900, 520)?;
    write(&dir, "bars", &bar_fig)?;

    let mut report = Report::new("aru gallery <test>");
    report.subtitle = Some("cargo run -p aru-report --example gallery".into());
    let mut s1 = Section::new("Learning curves");
    s1.push(Block::paragraph(
        "Average reward per episode; shaded: 95% band over seeds. <script>alert(1)</script>",
    ));
    s1.push(Block::Figure(ReportFigure::svg(
        "Average reward per episode.",
        &curve,
    )));
    s1.push(Block::Figure(ReportFigure::png(
        "The same figure as PNG.",
        &curve,
    )));
    let mut s2 = Section::new("Grid-size study");
    s2.push(Block::Figure(ReportFigure::svg(
        "Return per method and grid size.",
        &bar_fig,
    )));
    s2.push(Block::Table(Table {
        caption: Some("Return and flight time per method".into()),
        header: vec![
            "grid".into(),
            "method".into(),
            "return".into(),
            "flight time (s)".into(),
        ],
        rows: vec![
            vec!["5 x 5".into(), "MDP".into(), "3.40".into(), "41.2".into()],
            vec![
                "5 x 5".into(),
                "SARSA".into(),
                "3.00 ± 0.30".into(),
                "44.0".into(),
            ],
        ],
    }));
    s2.push(Block::claim(
        "MDP does better on small grids and in less time",
        Verdict::Held,
        "5 x 5: MDP 3.40 vs SARSA 3.00.",
    ));
    s2.push(Block::claim(
        "SARSA does better on larger grids",
        Verdict::NotTestable,
        "40 x 40: SARSA 22.0 vs Q-learning 20.5; MDP not run.",
    ));
    s2.push(Block::claim(
        "The trajectory is the shortest path",
        Verdict::DidNotHold,
        "18 steps flown, 16 in the shortest path.",
    ));
    report.push(Block::Section(s1)).push(Block::Section(s2));
    let html = render_html(&report);
    std::fs::write(dir.join("report.html"), &html)?;
    println!("report.html: {} bytes", html.len());
    Ok(())
}
