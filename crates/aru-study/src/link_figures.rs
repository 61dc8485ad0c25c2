//! The figures of `aru link ber` (docs/model.md §5): the SER of every receiver against SNR,
//! one curve per receiver and amplifier drive (Rapp back-off or beta) with its Wilson band,
//! and the rates (constellation-limited and Gaussian-input) under the `N_t log2 M` ceiling.
//! Pure: figures come back as bytes, and a figure that cannot be drawn (no positive SER on
//! the log axis of an error-free study) as a warning, not an error.

use aru_experiment::link::{BerSummary, PointOut, ReceiverKind, ReceiverMetrics};
use aru_report::{Figure, LineChart, Series};

/// Width and height of the link figures, pixels.
const SIZE_PX: (u32, u32) = (900, 600);

/// The figures of a receiver study: `ber` (SER) and `rates`, each drawn or warned about.
#[derive(Debug)]
pub struct BerFigures {
    /// The figures drawn, by file stem (`ber`, `rates`): write `STEM.png` and `STEM.svg`.
    pub drawn: Vec<(&'static str, Figure)>,
    /// One line per figure not drawn, naming its files and why.
    pub warnings: Vec<String>,
}

impl BerFigures {
    /// The files of the figures drawn, in order: `ber.png`, `ber.svg`, `rates.png`, ...
    pub fn files(&self) -> Vec<String> {
        self.drawn
            .iter()
            .flat_map(|(stem, _)| [format!("{stem}.png"), format!("{stem}.svg")])
            .collect()
    }
}

/// The figures of a receiver study over `receivers` (in legend order).
pub fn ber_figures(s: &BerSummary, receivers: &[ReceiverKind]) -> BerFigures {
    let mut out = BerFigures {
        drawn: Vec::new(),
        warnings: Vec::new(),
    };
    for (stem, chart) in [
        ("ber", ser_chart(s, receivers)),
        ("rates", rate_chart(s, receivers)),
    ] {
        let chart = LineChart {
            title: &chart.title,
            x_label: "SNR per receive antenna (dB)",
            y_label: chart.y_label,
            series: chart.series,
            hlines: chart.hlines,
            log_y: chart.log_y,
        };
        match aru_report::line_chart(&chart, SIZE_PX.0, SIZE_PX.1) {
            Ok(fig) => out.drawn.push((stem, fig)),
            // E.g. no positive SER to draw on a log axis (no errors at all).
            Err(e) => out
                .warnings
                .push(format!("{stem}.png/{stem}.svg not drawn: {e}")),
        }
    }
    out
}

/// A chart before drawing.
struct Chart {
    title: String,
    series: Vec<Series>,
    hlines: Vec<(f64, String)>,
    log_y: bool,
    y_label: &'static str,
}

/// A point's drive as a legend suffix: `, back-off 3 dB`, `, beta = -0.1` or nothing.
fn drive_label(p: &PointOut) -> String {
    match (p.beta, p.input_backoff_db) {
        (_, Some(b)) => format!(", back-off {b} dB"),
        (Some(b), _) => format!(", beta = {b}"),
        _ => String::new(),
    }
}

/// The points of each drive value, in order (all SNRs of one back-off or beta together).
fn by_drive(s: &BerSummary) -> Vec<Vec<&PointOut>> {
    let mut groups: Vec<Vec<&PointOut>> = Vec::new();
    for p in &s.points {
        match groups.last_mut() {
            Some(g) if g[0].beta == p.beta && g[0].input_backoff_db == p.input_backoff_db => {
                g.push(p)
            }
            _ => groups.push(vec![p]),
        }
    }
    groups
}

/// One receiver's value at each point of a group (NaN where it did not run).
fn values(pts: &[&PointOut], k: ReceiverKind, f: &dyn Fn(&ReceiverMetrics) -> f64) -> Vec<f64> {
    pts.iter()
        .map(|p| {
            p.receivers
                .iter()
                .find(|x| x.receiver == k)
                .map(f)
                .unwrap_or(f64::NAN)
        })
        .collect()
}

/// The amplifier in a figure title: `rapp p = 2`, `third-order (held at its peak)`,
/// `paper-literal (a constant offset: see the note)`, `none`.
fn amplifier_title(s: &BerSummary) -> String {
    match (s.nonlinearity.as_str(), s.rapp_smoothness) {
        ("rapp", Some(p)) => format!("rapp p = {p}"),
        ("third-order", _) => "third-order (held at its peak)".into(),
        ("paper-literal", _) => "paper-literal (a constant offset: see the note)".into(),
        (other, _) => other.to_string(),
    }
}

/// SER against SNR, one curve per receiver and drive value, with the Wilson bands.
fn ser_chart(s: &BerSummary, receivers: &[ReceiverKind]) -> Chart {
    let mut series = Vec::new();
    for (gi, pts) in by_drive(s).iter().enumerate() {
        for k in receivers {
            series.push(Series {
                name: format!("{}{}", k.name(), drive_label(pts[0])),
                xs: pts.iter().map(|p| p.snr_db).collect(),
                ys: values(pts, *k, &|x| x.ser),
                band: Some((
                    values(pts, *k, &|x| x.ser_ci95[0]),
                    values(pts, *k, &|x| x.ser_ci95[1]),
                )),
                dashed: gi % 2 == 1,
            });
        }
    }
    Chart {
        title: format!(
            "SER of the {} x {} x {} relay, {}, {}, {}",
            s.nt,
            s.nu,
            s.ncu,
            s.modulation,
            s.channel,
            amplifier_title(s)
        ),
        series,
        hlines: Vec::new(),
        log_y: true,
        y_label: "symbol error rate",
    }
}

/// The constellation-limited rate (solid) and the Gaussian-input rate log2(1 + SINR) (dashed)
/// against SNR, summed over streams, with the ceiling `N_t log2 M` drawn.
fn rate_chart(s: &BerSummary, receivers: &[ReceiverKind]) -> Chart {
    let mut series = Vec::new();
    for pts in by_drive(s) {
        for k in receivers {
            let xs: Vec<f64> = pts.iter().map(|p| p.snr_db).collect();
            let d = drive_label(pts[0]);
            series.push(Series {
                name: format!("{}{d}, constellation", k.name()),
                xs: xs.clone(),
                ys: values(&pts, *k, &|x| x.rate_constellation_bps_hz),
                band: None,
                dashed: false,
            });
            series.push(Series {
                name: format!("{}{d}, Gaussian input", k.name()),
                xs,
                ys: values(&pts, *k, &|x| x.rate_gaussian_bps_hz),
                band: None,
                dashed: true,
            });
        }
    }
    Chart {
        title: format!(
            "Rates of the {} x {} x {} relay, {}, {}",
            s.nt,
            s.nu,
            s.ncu,
            s.modulation,
            amplifier_title(s)
        ),
        series,
        hlines: vec![(
            s.rate_ceiling_bps_hz,
            format!(
                "N_t log2 M = {} bit/s/Hz ({} carries no more)",
                s.rate_ceiling_bps_hz, s.modulation
            ),
        )],
        log_y: false,
        y_label: "rate, sum over streams (bit/s/Hz)",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use aru_experiment::link::{BerParams, ber};

    const RECEIVERS: [ReceiverKind; 2] = [ReceiverKind::Zf, ReceiverKind::Lmmse];

    /// A small receiver study (no MLP: this crate builds aru-mimo without it).
    fn study(sets: &[&str]) -> BerSummary {
        let mut all = vec![
            "mimo.snr_db=[5.0, 15.0]".to_string(),
            "mimo.frames=2".into(),
            "mimo.symbols=400".into(),
        ];
        all.extend(sets.iter().map(|s| s.to_string()));
        let v = aru_config::load(&[], &all).expect("config");
        ber(
            &v,
            BerParams {
                receivers: Some(RECEIVERS.to_vec()),
                ..BerParams::default()
            },
        )
        .expect("study")
        .summary
    }

    #[test]
    fn the_figure_set_names_the_files_the_command_writes() {
        let s = study(&["mimo.input_backoff_db=[0.0, 6.0]"]);
        let f = ber_figures(&s, &RECEIVERS);
        assert!(f.warnings.is_empty(), "{:?}", f.warnings);
        let stems: Vec<&str> = f.drawn.iter().map(|(n, _)| *n).collect();
        assert_eq!(stems, ["ber", "rates"]);
        assert_eq!(f.files(), ["ber.png", "ber.svg", "rates.png", "rates.svg"]);
        for (stem, fig) in &f.drawn {
            assert!(fig.png.starts_with(b"\x89PNG"), "{stem}");
            assert!(fig.svg.contains("<svg"), "{stem}");
        }
        let ber_svg = &f.drawn[0].1.svg;
        assert!(ber_svg.contains("lmmse, back-off 6 dB"), "legend per drive");
        assert!(ber_svg.contains("rapp p = "), "the amplifier in the title");
        assert!(f.drawn[1].1.svg.contains("N_t log2 M = "), "the ceiling");
    }

    #[test]
    fn an_error_free_study_warns_instead_of_drawing_the_ser() {
        let mut s = study(&[]);
        for p in &mut s.points {
            for r in &mut p.receivers {
                r.ser = 0.0;
                r.ser_ci95 = [0.0, 0.0];
            }
        }
        let f = ber_figures(&s, &RECEIVERS);
        assert_eq!(f.files(), ["rates.png", "rates.svg"]);
        assert_eq!(f.warnings.len(), 1);
        assert!(
            f.warnings[0].starts_with("ber.png/ber.svg not drawn: "),
            "{:?}",
            f.warnings
        );
    }

    #[test]
    fn curves_are_grouped_by_drive_and_labelled() {
        let s = study(&["mimo.nonlinearity=\"third-order\"", "mimo.beta=[0.0, -0.1]"]);
        let groups = by_drive(&s);
        assert_eq!(groups.len(), 2);
        assert!(groups.iter().all(|g| g.len() == 2));
        assert_eq!(drive_label(groups[1][0]), ", beta = -0.1");
        assert_eq!(amplifier_title(&s), "third-order (held at its peak)");
        let c = ser_chart(&s, &RECEIVERS);
        assert_eq!(c.series.len(), 4);
        assert_eq!(c.series[3].name, "lmmse, beta = -0.1");
        assert!(c.series[3].dashed && !c.series[0].dashed);
        assert!(c.log_y);
        let r = rate_chart(&s, &RECEIVERS);
        assert_eq!(r.series.len(), 8);
        assert_eq!(r.hlines[0].0, s.rate_ceiling_bps_hz);
        // A receiver that did not run has no values.
        assert!(
            values(&groups[0], ReceiverKind::Mlp, &|x| x.ser)
                .iter()
                .all(|v| v.is_nan())
        );
    }
}
