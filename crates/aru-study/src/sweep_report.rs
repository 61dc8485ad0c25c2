//! The report of one sweep (`aru sweep report`, and each part of `aru reproduce` in
//! `sweeps/PART/`): every metric against every axis per method, as the mean over the runs at
//! each axis value (pooled over the other axes and the seeds) with its Student-t 95% interval,
//! and the paper's claims decided by the study's one rule set on the sweep as one group.

use crate::claims::{Claim, Context, Verdict, decide, sweep_group};
use crate::error::StudyError;
use crate::render::{OutFile, claim_block, json_bytes, render_evidence};
use aru_experiment::stats::spread;
use aru_experiment::sweep::record::value_text;
use aru_experiment::sweep::{RunRecord, SweepAxis};
use aru_report::{
    BarChart, BarSeries, Block, FigureImage, LineChart, Report, ReportFigure, Section, Series,
    render_html,
};
use toml::Value;

/// A metric of the records.
pub struct Metric {
    /// Short name (file names).
    pub key: &'static str,
    /// Axis label with units.
    pub label: &'static str,
    /// The value of a record (`None`: the run does not count, e.g. never converged).
    pub get: fn(&RunRecord) -> Option<f64>,
}

/// The metrics drawn against every axis.
pub const METRICS: [Metric; 6] = [
    Metric {
        key: "greedy_return",
        label: "return of the greedy flight",
        get: |r| Some(r.summary.trajectory_return),
    },
    Metric {
        key: "expected_return",
        label: "exact expected return of the policy",
        get: |r| Some(r.summary.policy_expected_return),
    },
    Metric {
        key: "relative_gap",
        label: "relative gap to the optimum",
        get: |r| Some(r.summary.relative_gap),
    },
    Metric {
        key: "success",
        label: "success rate (greedy flight lands in B)",
        get: |r| Some(r.summary.reached_goal as u8 as f64),
    },
    Metric {
        key: "flight_time_s",
        label: "flight time of the greedy flight (s), landed runs",
        get: |r| r.summary.reached_goal.then_some(r.summary.flight_time_s),
    },
    Metric {
        key: "convergence_episode",
        label: "episode of convergence (converged runs)",
        get: |r| r.summary.convergence_episode.map(|e| e as f64),
    },
];

/// One method's curve against an axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// The method.
    pub method: String,
    /// x per axis step (steps with no counted run are left out).
    pub xs: Vec<f64>,
    /// Mean per step.
    pub mean: Vec<f64>,
    /// Half-width of the Student-t 95% interval (0 for fewer than two runs).
    pub ci95: Vec<f64>,
    /// Runs counted per step.
    pub n: Vec<usize>,
}

/// A metric against an axis.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisFigure {
    /// Index of the axis.
    pub axis: usize,
    /// The metric's key and label.
    pub metric: &'static str,
    /// Its label.
    pub metric_label: &'static str,
    /// The axis key that names its steps (file names and titles).
    pub key: String,
    /// The x label: the axis key that names its steps (the first whose value changes along
    /// the axis), with the other keys of a zipped axis.
    pub x_label: String,
    /// For an axis whose values are not all numbers (e.g. `grid.reward`): the values' names,
    /// which the curves' `xs` index (draw them as categories, not as a continuous x).
    pub categories: Option<Vec<String>>,
    /// One curve per method.
    pub curves: Vec<Curve>,
}

fn as_f64(v: &Value) -> Option<f64> {
    match v {
        Value::Integer(i) => Some(*i as f64),
        Value::Float(f) => Some(*f),
        _ => None,
    }
}

/// The figures: every metric against every axis except `rl.algo` (the methods are the
/// curves). `values[i]` of a record is the value of the `i`-th axis key.
pub fn axis_figures(axes: &[SweepAxis], records: &[RunRecord]) -> Vec<AxisFigure> {
    let mut out = Vec::new();
    let mut col = 0usize;
    let methods: Vec<String> = {
        let mut m: Vec<String> = records.iter().map(|r| r.method.clone()).collect();
        m.sort();
        m.dedup();
        m
    };
    for (ai, axis) in axes.iter().enumerate() {
        let first_col = col;
        col += axis.keys.len();
        if axis.keys.iter().any(|k| k == "rl.algo") {
            continue;
        }
        // The key that names the steps: the first whose value changes along the axis (a
        // zipped axis may hold a key that stays the same, e.g. grid.reward_rule = "paper"
        // beside the grid sizes). A step is matched by all of its values.
        let lk = (0..axis.keys.len())
            .find(|&k| axis.values.iter().any(|r| r[k] != axis.values[0][k]))
            .unwrap_or(0);
        let numeric = axis.values.iter().all(|r| as_f64(&r[lk]).is_some());
        let steps: &[Vec<Value>] = &axis.values;
        let xs_of: Vec<f64> = axis
            .values
            .iter()
            .enumerate()
            .map(|(i, r)| {
                if numeric {
                    as_f64(&r[lk]).unwrap_or(i as f64)
                } else {
                    i as f64
                }
            })
            .collect();
        let mut x_label = axis.keys[lk].clone();
        if axis.keys.len() > 1 {
            x_label = format!("{} (zipped: {})", axis.keys[lk], axis.keys.join(", "));
        }
        let categories: Option<Vec<String>> =
            (!numeric).then(|| steps.iter().map(|s| value_text(&s[lk])).collect());
        for m in &METRICS {
            let mut curves = Vec::new();
            for method in &methods {
                let mut c = Curve {
                    method: method.clone(),
                    xs: Vec::new(),
                    mean: Vec::new(),
                    ci95: Vec::new(),
                    n: Vec::new(),
                };
                for (si, step) in steps.iter().enumerate() {
                    let ys: Vec<f64> = records
                        .iter()
                        .filter(|r| {
                            &r.method == method
                                && r.values.get(first_col..first_col + step.len())
                                    == Some(step.as_slice())
                        })
                        .filter_map(m.get)
                        .collect();
                    if ys.is_empty() {
                        continue;
                    }
                    let s = spread(&ys);
                    c.xs.push(xs_of[si]);
                    c.mean.push(s.mean);
                    c.ci95.push(s.half_width());
                    c.n.push(s.n);
                }
                if !c.xs.is_empty() {
                    curves.push(c);
                }
            }
            if !curves.is_empty() {
                out.push(AxisFigure {
                    axis: ai,
                    metric: m.key,
                    metric_label: m.label,
                    key: axis.keys[lk].clone(),
                    x_label: x_label.clone(),
                    categories: categories.clone(),
                    curves,
                });
            }
        }
    }
    out
}

/// The sweep report as files under `prefix` (`""`, or `sweeps/PART/`): the figures (PNG and
/// SVG), `claims.json` and `report.html`; and a one-line summary. `total_runs` is the sweep's
/// run count (the records may be fewer), `delta` its `rl.delta`.
pub fn present(
    hash: &str,
    axes: &[SweepAxis],
    records: &[RunRecord],
    total_runs: usize,
    delta: f64,
    prefix: &str,
) -> Result<(Vec<OutFile>, String), StudyError> {
    let mut files = Vec::new();
    let figs = axis_figures(axes, records);
    let mut blocks = vec![Block::Paragraph(format!(
        "Sweep {}: {} of {} runs. Each point is the mean over the runs at that axis value \
         (pooled over the other axes and the seeds); bands are Student-t 95% intervals of the mean.",
        hash,
        records.len(),
        total_runs
    ))];
    let mut names = Vec::new();
    let mut fig_blocks = Vec::new();
    for f in &figs {
        let title = if axes[f.axis].keys.len() > 1 {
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
        .map_err(StudyError::figure(&title))?;
        // Named by the axis's naming key (a key is on one axis only).
        let stem = format!("{}_vs_{}", f.metric, f.key.replace('.', "_"));
        files.push(OutFile::new(format!("{prefix}{stem}.png"), fig.png.clone()));
        files.push(OutFile::new(
            format!("{prefix}{stem}.svg"),
            fig.svg.clone().into_bytes(),
        ));
        names.push(stem.clone());
        fig_blocks.push(Block::Figure(ReportFigure {
            caption: title,
            image: FigureImage::Svg(fig.svg),
        }));
    }
    let group = sweep_group(hash, axes, records);
    let cx = Context {
        delta,
        ..Context::default()
    };
    let cs: Vec<Claim> = decide(|_| vec![group.clone()], &cx);
    let claim_json: Vec<serde_json::Value> = cs
        .iter()
        .map(|c| {
            serde_json::json!({
                "id": c.id,
                "claim": c.claim,
                "rule": c.rule,
                "verdict": c.verdict,
                "evidence": c.evidence,
                "evidence_text": render_evidence(&c.evidence),
                "confounds": c.confounds,
            })
        })
        .collect();
    blocks.push(Block::Section(Section {
        title: "The paper's claims (docs/model.md §10)".into(),
        blocks: cs.iter().map(claim_block).collect(),
    }));
    blocks.push(Block::Section(Section {
        title: "Metrics against the axes".into(),
        blocks: fig_blocks,
    }));
    let mut report = Report::new(format!("aru sweep {hash}"));
    report.subtitle = Some(format!("aru {}", env!("CARGO_PKG_VERSION")));
    for b in blocks {
        report.push(b);
    }
    files.push(OutFile::new(
        format!("{prefix}report.html"),
        render_html(&report).into_bytes(),
    ));
    files.push(OutFile::new(
        format!("{prefix}claims.json"),
        json_bytes(&serde_json::json!({ "spec_hash": hash, "runs": records.len(), "claims": claim_json, "figures": names })),
    ));
    let held = cs.iter().filter(|c| c.verdict == Verdict::Held).count();
    let tested = cs
        .iter()
        .filter(|c| c.verdict != Verdict::NotTestable)
        .count();
    Ok((
        files,
        format!(
            "sweep {hash}: {} figures, {tested} of {} claims testable ({held} held)",
            names.len(),
            cs.len(),
        ),
    ))
}
