//! `aru sweep report`: draws the library's aggregation ([`aru_experiment::sweep_report`]) as
//! PNG + SVG figures, writes the claims as JSON and everything as one HTML page.

use crate::output::{OutputSet, write_atomic, write_json};
use anyhow::{Context, Result};
use aru_experiment::sweep_report::{Verdict, axis_figures, claims};
use aru_experiment::sweep_spec::{Expanded, RunRecord};
use aru_report::{
    BarChart, BarSeries, Block, Claim, FigureImage, LineChart, Report, ReportFigure, Section,
    Series, render_html,
};
use std::path::Path;

/// Writes the report of `records` of sweep `ex` into `out`, as one output set (replaced whole;
/// `force` replaces a directory that is not an aru output).
pub fn write(ex: &Expanded, records: &[RunRecord], out_dir: &Path, force: bool) -> Result<()> {
    if records.is_empty() {
        return Err(crate::error::user_error(
            format!("sweep {}: no run records yet", ex.hash),
            Some("run `aru sweep run SPEC --out DIR` first".into()),
        ));
    }
    let set = OutputSet::begin(out_dir, "--out", "sweep report", force)?;
    let summary = write_into(ex, records, set.dir())?;
    set.commit()?;
    println!("{summary}: {}", out_dir.join("report.html").display());
    Ok(())
}

/// Writes the report of `records` into the directory `out` (which exists): the figures, the
/// claims and `report.html`. Returns a one-line summary.
pub fn write_into(ex: &Expanded, records: &[RunRecord], out: &Path) -> Result<String> {
    let figs = axis_figures(&ex.axes, records);
    let mut blocks = vec![Block::Paragraph(format!(
        "Sweep {}: {} of {} runs. Each point is the mean over the runs at that axis value \
         (pooled over the other axes and the seeds); bands are Student-t 95% intervals of the mean.",
        ex.hash,
        records.len(),
        ex.runs.len()
    ))];
    let mut files = Vec::new();
    let mut fig_blocks = Vec::new();
    for f in &figs {
        let title = if ex.axes[f.axis].keys.len() > 1 {
            format!("{} against {} (zipped)", f.metric_label, f.key)
        } else {
            format!("{} against {}", f.metric_label, f.key)
        };
        let fig = match &f.categories {
            // Named values (e.g. the reward form): grouped bars with 95% whiskers, since a
            // line between two categories would mean nothing.
            Some(cats) => aru_report::bar_chart(
                &BarChart {
                    title: &title,
                    x_label: &f.x_label,
                    y_label: f.metric_label,
                    categories: cats.clone(),
                    series: f
                        .curves
                        .iter()
                        .map(|c| {
                            let mut values = vec![f64::NAN; cats.len()];
                            let mut errors = vec![(0.0, 0.0); cats.len()];
                            for ((x, m), h) in c.xs.iter().zip(&c.mean).zip(&c.ci95) {
                                let i = *x as usize;
                                if i < cats.len() {
                                    values[i] = *m;
                                    errors[i] = (*h, *h);
                                }
                            }
                            BarSeries {
                                name: c.method.clone(),
                                values,
                                errors: Some(errors),
                            }
                        })
                        .collect(),
                },
                1000,
                600,
            ),
            None => aru_report::line_chart(
                &LineChart {
                    title: &title,
                    x_label: &f.x_label,
                    y_label: f.metric_label,
                    series: f
                        .curves
                        .iter()
                        .map(|c| Series {
                            name: c.method.clone(),
                            xs: c.xs.clone(),
                            ys: c.mean.clone(),
                            band: Some((
                                c.mean.iter().zip(&c.ci95).map(|(m, h)| m - h).collect(),
                                c.mean.iter().zip(&c.ci95).map(|(m, h)| m + h).collect(),
                            )),
                            dashed: false,
                        })
                        .collect(),
                    hlines: Vec::new(),
                    log_y: false,
                },
                1000,
                600,
            ),
        }
        .with_context(|| format!("cannot draw `{title}`"))?;
        // Named by the axis's naming key (a key is on one axis only).
        let stem = format!("{}_vs_{}", f.metric, f.key.replace('.', "_"));
        write_atomic(&out.join(format!("{stem}.png")), &fig.png)?;
        write_atomic(&out.join(format!("{stem}.svg")), fig.svg.as_bytes())?;
        files.push(stem.clone());
        fig_blocks.push(Block::Figure(ReportFigure {
            caption: title,
            image: FigureImage::Svg(fig.svg),
        }));
    }
    let cs = claims(&ex.axes, records);
    let claim_json: Vec<serde_json::Value> = cs
        .iter()
        .map(|c| {
            serde_json::json!({
                "id": c.id,
                "claim": c.claim,
                "rule": c.rule,
                "verdict": match c.verdict {
                    Verdict::Held => "held",
                    Verdict::DidNotHold => "did not hold",
                    Verdict::NotTestable => "not testable with this sweep",
                },
                "evidence": c.evidence,
            })
        })
        .collect();
    blocks.push(Block::Section(Section {
        title: "The paper's claims (docs/model.md §10)".into(),
        blocks: cs
            .iter()
            .map(|c| {
                Block::Claim(Claim {
                    claim: c.claim.into(),
                    rule: c.rule.into(),
                    verdict: match c.verdict {
                        Verdict::Held => aru_report::Verdict::Held,
                        Verdict::DidNotHold => aru_report::Verdict::DidNotHold,
                        Verdict::NotTestable => aru_report::Verdict::NotTestable,
                    },
                    evidence: c.evidence.clone(),
                })
            })
            .collect(),
    }));
    blocks.push(Block::Section(Section {
        title: "Metrics against the axes".into(),
        blocks: fig_blocks,
    }));
    let mut report = Report::new(format!("aru sweep {}", ex.hash));
    report.subtitle = Some(format!("aru {}", env!("CARGO_PKG_VERSION")));
    for b in blocks {
        report.push(b);
    }
    write_atomic(&out.join("report.html"), render_html(&report).as_bytes())?;
    write_json(
        &out.join("claims.json"),
        &serde_json::json!({ "spec_hash": ex.hash, "runs": records.len(), "claims": claim_json, "figures": files }),
    )?;
    let held = cs.iter().filter(|c| c.verdict == Verdict::Held).count();
    let tested = cs
        .iter()
        .filter(|c| c.verdict != Verdict::NotTestable)
        .count();
    Ok(format!(
        "sweep {}: {} figures, {tested} of {} claims testable ({held} held)",
        ex.hash,
        files.len(),
        cs.len(),
    ))
}
