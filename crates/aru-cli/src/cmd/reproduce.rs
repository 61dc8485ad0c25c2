//! `aru reproduce`: the paper's study end to end with the embedded defaults: Fig. 5, 6 and 7,
//! the discount-factor selection, Table I as used, a grid-size study that tests the paper's
//! claims (docs/model.md §10), the paper-literal reward finding, optimality gaps, the
//! non-convexity of the objective, and a self-contained HTML report whose every number is in
//! results.json. The study itself (its sweeps, runs, tables and verdicts) is
//! `aru_experiment::study`; this module draws and writes it.

use crate::cmd::train::progress;
use crate::figures::{chart, metric_label, scene_overlays, series, trajectory_map};
use crate::output::{ensure_dir, write_atomic, write_json};
use anyhow::{Context, Result};
use aru_experiment::stats::smoothing;
use aru_experiment::study::{
    ClaimVerdict, FORMS, METHODS, MethodStats, Results, Verdict as StudyVerdict, f3, plan_study, pm,
};
use aru_experiment::{Builder, MethodKind};
use aru_report::{Block, Claim, Report, ReportFigure, Section, Table, Verdict};
use aru_report::{Figure, Heatmap, Marker};
use aru_rl::EpisodeRecord;
use aru_uav::scenario::Scenario;
use std::path::PathBuf;

/// Arguments of `aru reproduce`.
#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR", default_value = "out/reproduce")]
    pub out: PathBuf,
    /// A smaller study (reproduce.quick_* episodes, seeds and grid sizes) for a fast check.
    #[arg(long)]
    pub quick: bool,
}

fn verdict(v: StudyVerdict) -> Verdict {
    match v {
        StudyVerdict::Held => Verdict::Held,
        StudyVerdict::DidNotHold => Verdict::DidNotHold,
        StudyVerdict::Mixed => Verdict::Mixed,
    }
}

fn png_fig(caption: String, f: &Figure) -> Block {
    Block::Figure(ReportFigure::png(caption, f))
}

fn svg_fig(caption: String, f: &Figure) -> Block {
    Block::Figure(ReportFigure::svg(caption, f))
}

fn line(
    title: &str,
    y_label: &str,
    series: Vec<aru_report::Series>,
    hlines: Vec<(f64, String)>,
    log_y: bool,
) -> Result<Figure> {
    chart(title, "episode", y_label, series, hlines, log_y)
}

/// Runs `aru reproduce`.
pub fn run(args: &ReproduceArgs, base: Builder) -> Result<()> {
    let mut study = plan_study(&base, args.quick)?;
    let pb = progress(study.total_episodes(), "reproduce");
    study.run(&|| pb.inc(1))?;
    pb.finish_and_clear();
    let episodes = study.episodes;
    let delta = study.base.spec().rl.delta;
    let base_spec = study.base.spec().clone();

    ensure_dir(&args.out)?;
    let out = |name: &str| args.out.join(name);
    let save = |name: &str, f: &Figure| -> Result<()> {
        write_atomic(&out(&format!("{name}.png")), &f.png)?;
        write_atomic(&out(&format!("{name}.svg")), f.svg.as_bytes())
    };
    let sm = smoothing(episodes);
    let main = study.part("main").context("the study has no main part")?;
    let records = |v: usize, m: MethodKind| -> Vec<&[EpisodeRecord]> {
        main.runs(v, m)
            .into_iter()
            .map(|r| r.episodes.as_slice())
            .collect()
    };

    // Fig. 5: average reward per episode, both reward forms.
    let mut fig5 = Vec::new();
    for (v, form) in FORMS.iter().enumerate() {
        let s: Vec<_> = METHODS
            .iter()
            .map(|&m| series(m.name(), &records(v, m), |e| e.avg_reward, sm, false))
            .collect();
        let title = format!("Fig. 5: average reward per episode, {form} reward");
        let f = line(&title, "average reward G / steps", s, vec![], false)?;
        save(&format!("fig5_{form}"), &f)?;
        fig5.push((*form, f));
    }

    // Fig. 6: Q0 against AR per episode (one panel per method), and the ratio with the Delta
    // line (sigmoid reward).
    let mut fig6 = Vec::new();
    let mut s6r = Vec::new();
    for &m in &METHODS {
        let recs = records(0, m);
        let s6 = vec![
            series("Q0 = max_a Q(A, a)", &recs, |e| e.q0, 1, false),
            series("AR (running mean return)", &recs, |e| e.running_ar, 1, true),
        ];
        let f = line(
            &format!("Fig. 6: Q0 and AR per episode, {}", m.name()),
            "return",
            s6,
            vec![],
            false,
        )?;
        save(&format!("fig6_q0_ar_{}", m.name()), &f)?;
        fig6.push((m, f));
        s6r.push(series(m.name(), &recs, |e| e.ratio, sm, false));
    }
    let f6r = line(
        "Fig. 6: ratio |Q0 - AR| / |Q0 + AR| per episode",
        "ratio (log scale)",
        s6r,
        vec![(delta, format!("Delta = {delta}"))],
        true,
    )?;
    save("fig6_ratio", &f6r)?;

    // Fig. 7: the learned trajectories from A to B (sigmoid reward, first seed).
    let setup0 = main.setup(0);
    let g = setup0.world.goal_centre_m();
    let goal = [g[0], g[1]];
    let metric = base_spec.grid.metric;
    let mut fig7 = Vec::new();
    for m in [MethodKind::Sarsa, MethodKind::QLearning, MethodKind::Mdp] {
        let runs = main.runs(0, m);
        let r = runs.first().context("no run of the main part")?;
        let title = format!(
            "Fig. 7: {} trajectory, A to B in {} steps",
            m.name(),
            r.trajectory.steps
        );
        let f = trajectory_map(
            setup0.world.scene(),
            metric,
            base_spec.uav.altitude_m,
            &title,
            &r.trajectory,
            goal,
        )?;
        let name = if m == MethodKind::Sarsa {
            "fig7_trajectory".to_string()
        } else {
            format!("fig7_trajectory_{}", m.name())
        };
        save(&name, &f)?;
        fig7.push((m, f));
    }

    // Non-convexity of the objective.
    let obj = study.objective()?;
    let mut ov = scene_overlays(&obj.scene);
    if let Some(w) = &obj.nonconvexity.witness {
        ov.markers.push(Marker {
            xy_m: w.p,
            label: "p".into(),
        });
        ov.markers.push(Marker {
            xy_m: w.q,
            label: "q".into(),
        });
        ov.markers.push(Marker {
            xy_m: [(w.p[0] + w.q[0]) / 2.0, (w.p[1] + w.q[1]) / 2.0],
            label: "mid".into(),
        });
    }
    let fobj = aru_report::heatmap(
        &Heatmap {
            title: &format!("Objective at h = {} m", base_spec.uav.altitude_m),
            x_label: "x (m)",
            y_label: "y (m)",
            colorbar_label: metric_label(aru_uav::scene::Metric::Objective),
            xs: &obj.sampled.xs,
            ys: &obj.sampled.ys,
            values: &obj.sampled.values,
            overlays: ov,
        },
        900,
        800,
    )
    .context("cannot draw the objective map")?;
    save("objective_map", &fobj)?;

    let (results, claims) = study.analyse(obj.nonconvexity);

    // Grid-size figures.
    let size_rows = &results.grid_size_study;
    let cats: Vec<String> = size_rows
        .iter()
        .map(|r| format!("{0} x {0}", r.cells_per_side))
        .collect();
    let bars =
        |f: &dyn Fn(&MethodStats) -> &aru_experiment::stats::Spread| -> Vec<aru_report::BarSeries> {
            METHODS
            .iter()
            .map(|m| {
                let of = |r: &aru_experiment::study::SizeRow| -> Option<aru_experiment::stats::Spread> {
                    r.methods.iter().find(|s| s.method == m.name()).map(|s| *f(s))
                };
                aru_report::BarSeries {
                    name: m.name().into(),
                    values: size_rows.iter().map(|r| of(r).map_or(f64::NAN, |s| s.mean)).collect(),
                    errors: Some(size_rows.iter().map(|r| of(r).map_or(0.0, |s| s.ci95)).collect()),
                }
            })
            .collect()
        };
    let fsize = aru_report::bar_chart(
        &aru_report::BarChart {
            title: "Optimality gap of the greedy policy per grid size",
            x_label: "grid (cells per side)",
            y_label: "best expected return - policy's expected return",
            categories: cats.clone(),
            series: bars(&|s| &s.optimality_gap),
        },
        1000,
        600,
    )
    .context("cannot draw the grid-size figure")?;
    save("grid_size_gap", &fsize)?;
    let fflight = aru_report::bar_chart(
        &aru_report::BarChart {
            title: "Flight time of the greedy trajectory per grid size",
            x_label: "grid (cells per side)",
            y_label: "flight time (s)",
            categories: cats,
            series: bars(&|s| &s.flight_time_s),
        },
        1000,
        600,
    )
    .context("cannot draw the flight-time figure")?;
    save("grid_size_flight", &fflight)?;

    let html = build_report(
        &results, &fig5, &fig6, &f6r, &fig7, &fobj, &fsize, &fflight, &claims,
    );
    write_atomic(&out("report.html"), html.as_bytes())?;
    write_json(&out("results.json"), &results)?;
    eprintln!(
        "aru reproduce: {} runs in {:.1} s; report: {}",
        results.timing.runs,
        results.timing.total_s,
        out("report.html").display()
    );
    Ok(())
}

fn stats_table(caption: String, stats: &[MethodStats]) -> Block {
    let best = stats
        .first()
        .map(|s| s.best_expected_return)
        .unwrap_or(f64::NAN);
    Block::Table(Table {
        caption: Some(format!(
            "{caption} Best achievable expected return from A on the known model: {}.",
            f3(best)
        )),
        header: [
            "method",
            "final avg reward",
            "final ratio",
            "trajectory steps",
            "reached B",
            "flight time (s)",
            "policy expected return",
            "optimality gap",
            "wall time (ms)",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows: stats
            .iter()
            .map(|s| {
                vec![
                    s.method.to_string(),
                    pm(&s.final_avg_reward),
                    pm(&s.final_ratio),
                    pm(&s.trajectory_steps),
                    format!("{:.0}%", 100.0 * s.reached_goal_fraction),
                    pm(&s.flight_time_s),
                    pm(&s.policy_expected_return),
                    pm(&s.optimality_gap),
                    f3(1e3 * s.wall_time_s.mean),
                ]
            })
            .collect(),
    })
}

#[allow(clippy::too_many_arguments)]
fn build_report(
    r: &Results,
    fig5: &[(&str, Figure)],
    fig6: &[(MethodKind, Figure)],
    f6r: &Figure,
    fig7: &[(MethodKind, Figure)],
    fobj: &Figure,
    fsize: &Figure,
    fflight: &Figure,
    claims: &[ClaimVerdict],
) -> String {
    let mut rep = Report::new("aru: reproduction of the aerial radio unit trajectory study");
    rep.subtitle = Some(format!(
        "aru {} reproduce{}: {} episodes per run, seeds {:?}; every number below is in results.json",
        env!("CARGO_PKG_VERSION"),
        if r.quick { " --quick" } else { "" },
        r.episodes,
        r.seeds
    ));
    rep.push(Block::paragraph(
        "A UAV carrying an O-RAN radio unit flies from take-off A to landing B over IoT sub-regions; its reward at each step is a sigmoid of the normalised air-to-ground path loss at a random position in its cell, with a -1 penalty for steps that neither reach a new cell nor get closer to B. Q-learning and SARSA learn from episodes; MDP solves the cell-state model by value iteration and flies the policy. Returns are undiscounted; the known model gives the best achievable expected return and each policy's optimality gap.",
    ));

    let mut s = Section::new("Claims of the paper, tested");
    for (_, c, v, e) in claims {
        s.push(Block::Claim(Claim {
            claim: c.clone(),
            verdict: verdict(*v),
            evidence: e.clone(),
        }));
    }
    rep.push(Block::Section(s));

    let mut s = Section::new("Fig. 5: average reward per episode");
    for (form, f) in fig5 {
        s.push(svg_fig(format!("Average reward G/steps per episode, {form} reward: mean over {} seeds, moving average over {} episodes, band: 95% over seeds.", r.seeds.len(), smoothing(r.episodes)), f));
    }
    for (form, stats) in &r.main {
        s.push(stats_table(format!("Scenario 1, 5 x 5 gridworld, {form} reward: final values are means over the last W episodes; ± is a 95% interval over seeds."), stats));
    }
    rep.push(Block::Section(s));

    let mut s = Section::new("Fig. 6: Q0 against AR, and the discount-factor ratio");
    for (m, f) in fig6 {
        s.push(svg_fig(format!("{}: Q0 = max_a Q(A, a) at the start of each episode (solid) and the running average return AR over the last W episodes (dashed); band: 95% over seeds.", m.name()), f));
    }
    s.push(svg_fig(
        format!(
            "|Q0 - AR| / |Q0 + AR| per episode with the threshold Delta = {}.",
            r.delta
        ),
        f6r,
    ));
    rep.push(Block::Section(s));

    let mut s = Section::new("Fig. 7: learned trajectories");
    for (m, f) in fig7 {
        s.push(png_fig(format!("Greedy trajectory of {} from A to B over the map of the reward's metric at the flight altitude (first seed, cell centres; the shortest path has {} steps).", m.name(), r.main.first().map(|x| x.1[0].shortest_steps).unwrap_or(0)), f));
    }
    rep.push(Block::Section(s));

    let mut s = Section::new("Discount-factor selection (paper eq. 9)");
    let g = &r.gamma_selection;
    let mut header = vec!["gamma".to_string()];
    header.extend(g.methods.iter().map(|m| format!("{m} final ratio")));
    let rows = g
        .rows
        .iter()
        .map(|row| {
            let mut v = vec![format!("{}", row.gamma)];
            v.extend(
                row.final_ratio
                    .iter()
                    .zip(&row.qualifies)
                    .map(|(x, q)| format!("{}{}", f3(*x), if *q { " ✓" } else { "" })),
            );
            v
        })
        .collect();
    s.push(Block::Table(Table {
        caption: Some(format!("Final ratio = mean of |Q0 - AR| / |Q0 + AR| over the last W = {} episodes, averaged over seeds; ✓ marks ratio <= Delta = {}.", g.window, g.delta)),
        header,
        rows,
    }));
    s.push(Block::List(
        g.methods
            .iter()
            .zip(&g.selected)
            .map(|(m, sel)| match sel {
                Some(x) => format!("{m}: selected gamma = {x}"),
                None => format!("{m}: no candidate qualifies"),
            })
            .collect(),
    ));
    rep.push(Block::Section(s));

    let mut s = Section::new("Grid-size study");
    s.push(png_fig(
        "Optimality gap of each method's greedy policy per grid size (mean and 95% over seeds)."
            .into(),
        fsize,
    ));
    s.push(png_fig(
        "Flight time of the greedy trajectory per grid size.".into(),
        fflight,
    ));
    let mut rows = Vec::new();
    for row in &r.grid_size_study {
        for m in &row.methods {
            rows.push(vec![
                format!("{0} x {0}", row.cells_per_side),
                m.method.to_string(),
                pm(&m.policy_expected_return),
                pm(&m.trajectory_return),
                pm(&m.flight_time_s),
                pm(&m.episodes_to_converge),
                pm(&m.steps_to_converge),
                f3(1e3 * m.wall_time_s.mean),
                format!("{:.0}%", 100.0 * m.shortest_path_fraction),
            ]);
        }
    }
    s.push(Block::Table(Table {
        caption: Some("Return: expected return of the greedy policy on the known model, and the empirical return of one greedy flight; convergence: the first episode (and steps) from which the running AR stays within 5% of its range of its final value; wall time per run.".into()),
        header: ["grid", "method", "expected return", "flight return", "flight time (s)", "episodes to converge", "steps to converge", "wall time (ms)", "shortest path"]
            .iter()
            .map(|x| x.to_string())
            .collect(),
        rows,
    }));
    rep.push(Block::Section(s));

    let mut s = Section::new("Paper-literal reward (normalisation none)");
    for l in &r.paper_literal {
        s.push(Block::paragraph(format!(
            "{} reward of the path loss in dB: expected reward per cell in [{:.17}, {:.17}], spread {:e}.",
            l.reward, l.min_expected_reward, l.max_expected_reward, l.spread
        )));
        s.push(stats_table(
            format!("{} reward with normalisation none.", l.reward),
            &l.methods,
        ));
    }
    rep.push(Block::Section(s));

    let mut s = Section::new("Scenario 2: the up/down MDP");
    s.push(Block::paragraph("The UAV advances one column per step; up and down move it one row, with the opposite move under wind (p_slip); ending in B's row earns the landing bonus. The known model is exact, so MDP's policy is optimal in expectation."));
    s.push(stats_table(
        "Up/down MDP, sigmoid reward.".into(),
        &r.updown,
    ));
    rep.push(Block::Section(s));

    let mut s = Section::new("Non-convexity of the objective");
    let nc = &r.nonconvexity;
    s.push(png_fig(
        "Objective R_access + R_fronthaul over the area; p, q and their midpoint form the witness."
            .into(),
        fobj,
    ));
    s.push(Block::paragraph(match &nc.witness {
        Some(w) => format!(
            "Witness at h = {} m: p = ({:.1}, {:.1}) m, q = ({:.1}, {:.1}) m, f(p) = {:.4}, f(q) = {:.4}, f(mid) = {:.4} < (f(p) + f(q)) / 2 = {:.4}: the maximised objective is not concave, so the problem is not convex.",
            nc.altitude_m, w.p[0], w.p[1], w.q[0], w.q[1], w.f_p, w.f_q, w.f_mid, 0.5 * (w.f_p + w.f_q)
        ),
        None => "No witness found on this grid.".into(),
    }));
    rep.push(Block::Section(s));

    let mut s = Section::new("Table I as used");
    s.push(Block::Table(Table {
        caption: Some("Parameters of this run and the configuration key that sets each.".into()),
        header: vec!["parameter".into(), "value".into(), "key".into()],
        rows: r
            .table_i
            .iter()
            .map(|t| vec![t.parameter.to_string(), t.value.clone(), t.key.to_string()])
            .collect(),
    }));
    s.push(Block::paragraph(format!(
        "{} runs in {:.1} s on {} threads.",
        r.timing.runs, r.timing.total_s, r.timing.threads
    )));
    rep.push(Block::Section(s));
    aru_report::render_html(&rep)
}
