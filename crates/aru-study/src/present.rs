//! The study presented: its results into the report (`report.html`, self-contained), every
//! figure as PNG and SVG, `results.json` with every number the report shows, and per part the
//! sweep's files (`sweeps/PART/`: its resolved spec, its table and its sweep report). Pure:
//! everything comes back as [`OutFile`]s, which the front end writes as one output set.

use crate::analyse::{MethodStats, Objective, PartOut, PathOut, Results, VariantOut};
use crate::claims::Verdict;
use crate::error::StudyError;
use crate::figures::{chart, metric_label, scene_overlays, series, trajectory_map};
use crate::parts::builtin_name;
use crate::render::{OutFile, claim_block, f3, json_bytes, kn, mq, sp};
use crate::run::{PartRun, Study};
use aru_config::MethodKind;
use aru_experiment::stats::{median_band_points, smoothing};
use aru_experiment::sweep::merge_csv;
use aru_experiment::{RunOutput, Trajectory};
use aru_report::{Block, Figure, Heatmap, Marker, Report, ReportFigure, Section, Series, Table};
use aru_rl::EpisodeRecord;
use aru_uav::scenario::{OptimumKind, Scenario};

fn png_fig(caption: String, f: &Figure) -> Block {
    Block::Figure(ReportFigure::png(caption, f))
}

fn svg_fig(caption: String, f: &Figure) -> Block {
    Block::Figure(ReportFigure::svg(caption, f))
}

/// The greedy evaluation curves of `runs`: the exact expected return of the greedy policy at
/// each evaluation, median and interquartile band over seeds (policies that land and policies
/// that crash are two modes a mean would describe neither of), named with how many of the
/// final greedy flights land.
fn greedy_series(name: &str, runs: &[&RunOutput]) -> Series {
    let curves: Vec<Vec<(f64, f64)>> = runs
        .iter()
        .map(|r| {
            r.eval_curve
                .iter()
                .map(|p| (p.episode as f64, p.expected_return))
                .collect()
        })
        .collect();
    let (xs, ys, band) = median_band_points(&curves);
    let landed = runs.iter().filter(|r| r.trajectory.reached_goal).count();
    Series {
        name: format!("{name} ({landed}/{} land)", runs.len()),
        xs,
        ys,
        band,
        dashed: false,
    }
}

/// The optimum's label for a figure's reference line.
fn optimum_label(v: &VariantOut) -> String {
    match v.optimum_kind {
        OptimumKind::Exact => format!("exact optimum {}", f3(v.best_expected_return)),
        _ => format!("lower bound {}", f3(v.best_expected_return)),
    }
}

/// Greedy curves of every method of a part's variant.
fn greedy_figure(
    part: &PartRun,
    v: usize,
    out: &VariantOut,
    title: &str,
) -> Result<Figure, StudyError> {
    let s: Vec<Series> = part
        .def
        .methods
        .iter()
        .map(|&m| greedy_series(m.name(), &part.runs(v, m)))
        .collect();
    chart(
        title,
        "episode",
        "expected return of the greedy policy (median, IQR band)",
        s,
        vec![(out.best_expected_return, optimum_label(out))],
        false,
    )
}

/// "PREFIX METHOD greedy trajectory, N steps", marked when the flight did not reach B.
fn greedy_title(prefix: &str, m: MethodKind, t: &Trajectory) -> String {
    format!(
        "{prefix} {} greedy trajectory, {} steps{}",
        m.name(),
        t.steps,
        if t.reached_goal {
            ""
        } else {
            " (did not reach B)"
        }
    )
}

/// The study's output set: every file `aru reproduce` writes, from the study (its runs, for
/// the curves), its objective and its results; `extra` sections (the published scenarios)
/// go into the report before the parameters.
pub fn present(
    study: &Study,
    results: &Results,
    obj: &Objective,
    extra: Vec<Section>,
) -> Result<Vec<OutFile>, StudyError> {
    let base_spec = study.base.spec().clone();
    let delta = base_spec.rl.delta;
    let mut ov = scene_overlays(&obj.scene);
    if let Some(w) = &obj.nonconvexity.witness {
        for (xy_m, label) in [
            (w.p, "p"),
            (w.q, "q"),
            ([(w.p[0] + w.q[0]) / 2.0, (w.p[1] + w.q[1]) / 2.0], "mid"),
        ] {
            ov.markers.push(Marker {
                xy_m,
                label: label.into(),
            });
        }
    }
    let mut files: Vec<OutFile> = Vec::new();
    let mut figs: Vec<(String, Figure)> = Vec::new();
    let mut save = |name: &str, f: Figure| -> Result<usize, StudyError> {
        files.push(OutFile::new(format!("{name}.png"), f.png.clone()));
        files.push(OutFile::new(
            format!("{name}.svg"),
            f.svg.clone().into_bytes(),
        ));
        figs.push((name.to_string(), f));
        Ok(figs.len() - 1)
    };
    let part_out = |name: &str| results.parts.iter().find(|p| p.name == name);
    let main = study.part("main").ok_or(StudyError::MissingPart("main"))?;
    let main_out = part_out("main").ok_or(StudyError::MissingPart("main"))?;
    let sm = smoothing(study.episodes);
    let records = |v: usize, m: MethodKind| -> Vec<&[EpisodeRecord]> {
        main.runs(v, m)
            .into_iter()
            .map(|r| r.episodes.as_slice())
            .collect()
    };

    // Fig. 5: the behaviour curves (exploring) and the greedy curves, both reward forms.
    let mut fig5 = Vec::new();
    for (v, vo) in main_out.variants.iter().enumerate() {
        let s: Vec<_> = main
            .def
            .methods
            .iter()
            .map(|&m| series(m.name(), &records(v, m), |e| e.avg_reward, sm, false))
            .collect();
        // Named by the form alone (linear, sigmoid, inverse-sigmoid): the label is a phrase.
        let form = crate::parts::MAIN_FORMS
            .get(v)
            .map_or_else(|| vo.label.replace(' ', "_"), |(f, _)| f.to_string());
        let title = format!(
            "Fig. 5: average reward per episode (behaviour policy), {}",
            vo.label
        );
        let b = save(
            &format!("fig5_{}", form.trim_end_matches("_reward")),
            chart(
                &title,
                "episode",
                "average reward G / steps",
                s,
                vec![],
                false,
            )?,
        )?;
        let title = format!(
            "Fig. 5, like with like: greedy policy during learning, {}",
            vo.label
        );
        let g = save(
            &format!("fig5_greedy_{}", form.trim_end_matches("_reward")),
            greedy_figure(main, v, vo, &title)?,
        )?;
        fig5.push((vo.label.clone(), b, g));
    }

    // Fig. 6: Q0 against AR per method (sigmoid), and the ratio in both forms.
    let mut fig6 = Vec::new();
    let mut ratio_p = Vec::new();
    let mut ratio_c = Vec::new();
    for &m in &main.def.methods {
        let recs = records(0, m);
        let s6 = vec![
            series("Q0 = max_a Q(A, a)", &recs, |e| e.q0, 1, false),
            series("AR, undiscounted returns", &recs, |e| e.running_ar, 1, true),
            series(
                "AR, discounted returns",
                &recs,
                |e| e.running_ar_discounted,
                1,
                true,
            ),
        ];
        let f = chart(
            &format!("Fig. 6: Q0 and AR per episode, {}", m.name()),
            "episode",
            "return",
            s6,
            vec![],
            false,
        )?;
        fig6.push((m, save(&format!("fig6_q0_ar_{}", m.name()), f)?));
        ratio_p.push(series(m.name(), &recs, |e| e.ratio, sm, false));
        ratio_c.push(series(m.name(), &recs, |e| e.ratio_consistent, sm, false));
    }
    let dl = vec![(delta, format!("Delta = {delta}"))];
    let f6p = save(
        "fig6_ratio",
        chart(
            "Fig. 6: ratio |Q0 - AR| / |Q0 + AR| as printed (AR of undiscounted returns)",
            "episode",
            "ratio (log scale)",
            ratio_p,
            dl.clone(),
            true,
        )?,
    )?;
    let f6c = save(
        "fig6_ratio_consistent",
        chart(
            "Fig. 6, consistent form: |Q0 - AR| / |Q0 + AR| with AR of discounted returns",
            "episode",
            "ratio (log scale)",
            ratio_c,
            dl,
            true,
        )?,
    )?;

    // Fig. 7: trajectories (sigmoid reward, first seed).
    let setup0 = main.setup(0);
    let g = setup0.world.goal_centre_m();
    let goal = [g[0], g[1]];
    let metric = base_spec.grid.metric;
    let mut fig7 = Vec::new();
    for &m in &main.def.methods {
        let runs = main.runs(0, m);
        let r = runs.first().ok_or(StudyError::MissingPart("main"))?;
        let title = greedy_title("Fig. 7:", m, &r.trajectory);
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
        fig7.push((m, save(&name, f)?));
    }

    // The city scene: each method's greedy trajectory (first seed) over the access path
    // loss at the flight altitude, with the no-fly zone, the buildings and the tower drawn.
    let mut city_figs = Vec::new();
    if let Some(city) = study.part("city") {
        for (v, label) in city.def.labels.iter().enumerate() {
            let setup = city.setup(v);
            let g = setup.world.goal_centre_m();
            for &m in &city.def.methods {
                let runs = city.runs(v, m);
                let Some(r) = runs.first() else { continue };
                let title = greedy_title(&format!("City, {label}:"), m, &r.trajectory);
                // The flight level of the part (its first point: the start cell's centre).
                let altitude = setup.world.centre_m(setup.world.start_state())[2];
                // The map of the metric the flight is rewarded on.
                let metric = setup
                    .world
                    .metric()
                    .unwrap_or(aru_uav::scene::Metric::AccessPl);
                let f = trajectory_map(
                    setup.world.scene(),
                    metric,
                    altitude,
                    &title,
                    &r.trajectory,
                    [g[0], g[1]],
                )?;
                // Named by the variant's LoS model, not by its position on the axis.
                let geometric = setup.world.scene().geometric_los();
                let los = if geometric {
                    "geometric"
                } else {
                    "probabilistic"
                };
                city_figs.push(save(&format!("city_{los}_{}", m.name()), f)?);
            }
        }
    }

    // Size studies: median relative gap with quartile whiskers (never below zero).
    let mut size_figs = Vec::new();
    for name in ["size-tuned", "size-table-i"] {
        let (Some(p), Some(po)) = (study.part(name), part_out(name)) else {
            continue;
        };
        let bars: Vec<aru_report::BarSeries> = p
            .def
            .methods
            .iter()
            .map(|m| {
                let of = |v: &VariantOut| v.methods.iter().find(|s| s.method == m.name()).cloned();
                let vals: Vec<Option<MethodStats>> = po.variants.iter().map(of).collect();
                aru_report::BarSeries {
                    name: m.name().into(),
                    values: vals
                        .iter()
                        .map(|s| s.as_ref().map_or(f64::NAN, |s| s.relative_gap.median))
                        .collect(),
                    errors: Some(
                        vals.iter()
                            .map(|s| {
                                s.as_ref().map_or((0.0, 0.0), |s| {
                                    let r = &s.relative_gap;
                                    ((r.median - r.q1).max(0.0), (r.q3 - r.median).max(0.0))
                                })
                            })
                            .collect(),
                    ),
                }
            })
            .collect();
        let title = format!(
            "Relative optimality gap per grid size, {} settings (median, quartiles)",
            p.def.settings.name()
        );
        let f = aru_report::bar_chart(
            &aru_report::BarChart {
                title: &title,
                x_label: "grid (cells per side)",
                y_label: "(optimum - policy's expected return) / |optimum|",
                categories: p.def.labels.clone(),
                series: bars,
            },
            1000,
            600,
        )
        .map_err(StudyError::figure("grid-size figure"))?;
        let bar = save(&format!("{}_gap", name.replace('-', "_")), f)?;
        // Greedy curves on the largest grid.
        let last = p.variants() - 1;
        let vo = &po.variants[last];
        let title = format!(
            "Greedy policy during learning, {} settings, {}",
            p.def.settings.name(),
            vo.label
        );
        let curves = save(
            &format!("{}_curves", name.replace('-', "_")),
            greedy_figure(p, last, vo, &title)?,
        )?;
        // The same as relative gaps on a log axis, where the last percent is visible: the
        // median over seeds at each evaluation, floored at 1e-4 (0 has no place on a log axis).
        let opt = vo.best_expected_return;
        let rel: Vec<Series> = p
            .def
            .methods
            .iter()
            .filter(|&&m| m != MethodKind::Mdp)
            .map(|&m| {
                let runs = p.runs(last, m);
                let n = runs.iter().map(|r| r.eval_curve.len()).min().unwrap_or(0);
                let xs: Vec<f64> = (0..n)
                    .map(|i| runs[0].eval_curve[i].episode as f64)
                    .collect();
                let ys: Vec<f64> = (0..n)
                    .map(|i| {
                        let gaps: Vec<f64> = runs
                            .iter()
                            .map(|r| (opt - r.eval_curve[i].expected_return) / opt.abs().max(1e-12))
                            .collect();
                        aru_experiment::stats::spread(&gaps).median.max(1e-4)
                    })
                    .collect();
                Series {
                    name: m.name().into(),
                    xs,
                    ys,
                    band: None,
                    dashed: false,
                }
            })
            .collect();
        let title = format!(
            "Relative gap of the greedy policy, {} settings, {} (median over seeds)",
            p.def.settings.name(),
            vo.label
        );
        let gaps = save(
            &format!("{}_relative_gap", name.replace('-', "_")),
            chart(
                &title,
                "episode",
                "(optimum - expected return) / |optimum|, floored at 1e-4 (log scale)",
                rel,
                vec![(0.01, "1%".into())],
                true,
            )?,
        )?;
        size_figs.push((name, bar, curves, gaps));
    }

    // The radio decides the path.
    let mut radio_figs = Vec::new();
    if let (Some(c), Some((t_opt, t_short))) = (&study.radio, &results.radio_trajectories) {
        let w = &c.setup.world;
        let g = w.goal_centre_m();
        for (name, t, title) in [
            ("radio_optimal", &t_opt, "DP trajectory: the radio decides"),
            (
                "radio_shortest",
                &t_short,
                "An arbitrary shortest path: east, then north",
            ),
        ] {
            let _ = g;
            let f = crate::figures::trajectory_figure(
                w,
                c.setup.world.centre_m(0)[2],
                &format!("{title} ({} steps)", t.steps),
                t,
            )?;
            radio_figs.push(save(name, f)?);
        }
    }

    // The relay that binds.
    let mut relay_fig = None;
    if let (Some(c), Some(m), Some(r)) = (study.relay.first(), &results.relay_map, &results.relay) {
        let g = c.setup.world.goal_centre_m();
        let f = crate::figures::relay_figure(
            c.setup.world.scene(),
            &format!(
                "Relay: DP paths, fronthaul at {} and {} dBm",
                r.limited_tx_dbm, r.free_tx_dbm
            ),
            &m.margin,
            &[
                (
                    &format!("DP, {} dBm", r.limited_tx_dbm),
                    &m.optimal,
                    [220, 30, 30],
                ),
                (
                    &format!("DP, {} dBm", r.free_tx_dbm),
                    &m.unconstrained,
                    [30, 30, 220],
                ),
            ],
            [g[0], g[1]],
        )?;
        relay_fig = Some(save("relay_binds", f)?);
    }

    // The energy-link trade-off.
    let pareto_fig = if results.pareto.is_empty() {
        None
    } else {
        // One dot per distinct trajectory, named by the weights that chose it.
        let mut groups: Vec<(Vec<f64>, &PathOut)> = Vec::new();
        for p in &results.pareto {
            match groups.iter_mut().find(|g| g.1.cells == p.path.cells) {
                Some(g) => g.0.push(p.energy_weight),
                None => groups.push((vec![p.energy_weight], &p.path)),
            }
        }
        let s: Vec<Series> = groups
            .iter()
            .map(|(ws, p)| Series {
                name: format!(
                    "energy weight {}: {} steps",
                    ws.iter()
                        .map(|w| w.to_string())
                        .collect::<Vec<_>>()
                        .join(", "),
                    p.steps
                ),
                xs: vec![p.flight_energy_j / 1e3],
                ys: vec![p.link_reward],
                band: None,
                dashed: false,
            })
            .collect();
        let pad = |v: Vec<f64>| {
            let (lo, hi) = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
            let m = ((hi - lo) * 0.15).max(0.05 * hi.abs().max(1e-9));
            (lo - m, hi + m)
        };
        let xr = pad(s.iter().flat_map(|x| x.xs.clone()).collect());
        let yr = pad(s.iter().flat_map(|x| x.ys.clone()).collect());
        let f = aru_report::line_chart_with(
            &aru_report::LineChart {
                title: "Energy-link trade-off: DP trajectories as the energy weight varies",
                x_label: "flight energy (kJ)",
                y_label: "link reward collected (sum of R over the cells entered)",
                series: s,
                hlines: vec![],
                log_y: false,
            },
            &aru_report::LineOptions {
                x_range: Some(xr),
                y_range: Some(yr),
                ..Default::default()
            },
            1000,
            600,
        )
        .map_err(StudyError::figure("energy-link trade-off"))?;
        Some(save("energy_link_front", f)?)
    };

    // The objective.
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
    .map_err(StudyError::figure("objective map"))?;
    let fobj = save("objective_map", fobj)?;

    let f = |i: usize| &figs[i].1;
    let mut rep = Report::new("aru: reproduction of the aerial radio unit trajectory study");
    rep.subtitle = Some(format!(
        "aru {} reproduce{}: Table I settings {} episodes per run, tuned settings {}, seeds {:?}; every number below is in results.json",
        env!("CARGO_PKG_VERSION"),
        if results.quick { " --quick" } else { "" },
        results.episodes,
        results.tuned_episodes,
        results.seeds
    ));
    rep.push(Block::paragraph(format!(
        "A UAV carrying an O-RAN radio unit flies from take-off A to landing B over IoT sub-regions. Reward rule: {} (docs/model.md §6). Under the markov rule a step earns the link reward R of its new position (by default grid.link_weight times the min-max-normalised end-to-end rate, 0 for the worst link; the paper's sigmoid forms of the access path loss where a part says so) minus its energy over one cell move's, and a flight still in the air at the step limit pays the crash penalty, so the cell-state known model is the environment in expectation (its expected rewards a midpoint quadrature per cell): dynamic programming on it gives the exact optimum, and every gap below against an 'exact optimum' is exact. Where an optimum is only a lower bound (the paper's rule beyond 25 cells), it says so, and its gaps are gaps against the best found. Returns are undiscounted and the default gamma is 1; a method run at Table I's gamma = 0.8 optimises the discounted return, so its gap is also given against the discounted optimum at its gamma ('gap, own objective'). A policy's expected return is computed exactly, not sampled. Statistics over seeds: medians with quartiles [q1, q3], means with Student-t 95% intervals, and success counts k/n; outcomes that either reach B or never do are split, never averaged.",
        results.reward_rule
    )));

    let mut s = Section::new("Claims of the paper, tested by stated rules");
    for c in &results.claims {
        s.push(claim_block(c));
    }
    rep.push(Block::Section(s));

    let mut s = Section::new("Fig. 5: average reward per episode, and the greedy policy");
    for (label, b, g) in &fig5 {
        s.push(svg_fig(format!("Behaviour policy (epsilon-greedy, it explores), {label}: average reward G/steps per episode, mean over {} seeds, moving average over {sm} episodes, band: Student-t 95% over seeds. MDP flies its fixed greedy policy.", results.seeds.len()), f(*b)));
        s.push(svg_fig(format!("Like with like, {label}: the exact expected return of each method's greedy policy every {} episodes (median over seeds, band: quartiles; policies that land and policies that crash are two modes, so no mean), against the optimum; the legend counts the final greedy flights that land.", base_spec.rl.eval_every), f(*g)));
    }
    for v in &main_out.variants {
        s.push(stats_table(main_out, v));
    }
    rep.push(Block::Section(s));

    let mut s = Section::new("Fig. 6: Q0 against AR, and the discount-factor ratio");
    for (m, i) in &fig6 {
        s.push(svg_fig(format!("{}: Q0 = max_a Q(A, a) at the start of each episode (solid), the running average over the last W episodes of the undiscounted return (as the paper prints it) and of the discounted return (the consistent form), dashed; bands: Student-t 95% over seeds.", m.name()), f(*i)));
    }
    s.push(svg_fig(format!("The ratio as printed (Q0, a discounted value, against AR of undiscounted returns: it cannot reach 0 even for an exact method), with Delta = {delta}."), f(f6p)));
    s.push(svg_fig(
        format!(
            "The ratio in the consistent form (AR of discounted returns), with Delta = {delta}."
        ),
        f(f6c),
    ));
    rep.push(Block::Section(s));

    let mut s = Section::new("Fig. 7: learned trajectories");
    for (m, i) in &fig7 {
        s.push(png_fig(format!("Greedy trajectory of {} from A to B over the map of the reward's metric at the flight altitude (first seed, cell centres).", m.name()), f(*i)));
    }
    rep.push(Block::Section(s));

    rep.push(Block::Section(gamma_section(results)));

    let mut s = Section::new("Grid-size studies and targets");
    s.push(Block::paragraph(format!(
        "Tuned settings (configs/tuned.toml, applied over the configuration): {}.",
        results.tuned
    )));
    let mut rows = Vec::new();
    for t in &results.targets {
        rows.push(vec![
            format!("{0} x {0}", t.cells_per_side),
            t.method.to_string(),
            f3(t.median_relative_gap),
            kn(&t.within_1pct),
            if t.met { "met" } else { "not met" }.to_string(),
        ]);
    }
    s.push(Block::Table(Table {
        caption: Some("Target: Q-learning with the tuned settings within 1% of the exact optimum, median over seeds.".into()),
        header: ["grid", "method", "median relative gap", "seeds within 1%", "target"].iter().map(|x| x.to_string()).collect(),
        rows,
    }));
    for (name, bar, curves, gaps) in &size_figs {
        let p = part_out(name).ok_or(StudyError::MissingPart("size"))?;
        s.push(png_fig(format!("{}: relative optimality gap of each method's greedy policy per grid size (bar: median over seeds; whiskers: quartiles).", p.what), f(*bar)));
        s.push(svg_fig(format!("{}: the greedy policy's exact expected return during learning on the largest grid (median over seeds, band: quartiles; the legend counts the final greedy flights that land).", p.what), f(*curves)));
        s.push(svg_fig(format!("{}: the same as the median relative gap over seeds on a log axis (MDP, exact, is 0 throughout and not drawn; values below 1e-4, including 0, are drawn at 1e-4).", p.what), f(*gaps)));
        for v in &p.variants {
            s.push(stats_table(p, v));
        }
    }
    rep.push(Block::Section(s));

    for name in ["paper-rule", "literal", "updown"] {
        let Some(p) = part_out(name) else { continue };
        let title = match name {
            "paper-rule" => "The paper's reward rule",
            "literal" => "Paper-literal reward (normalisation none)",
            _ => "Scenario 2: the up/down MDP",
        };
        let mut s = Section::new(title);
        s.push(Block::paragraph(p.what));
        if name == "paper-rule" {
            s.push(Block::paragraph("The paper's rule pays the link reward on a move to a cell not visited in the episode or closer to B, else -1, and nothing for landing: it depends on the visited set, so the cell-state model is a different problem. Up to 16 cells the exact optimum is the dynamic programme over (cell, visited set); beyond, the report calls no number the optimum: the best return found by any method or by the boustrophedon sweep is a lower bound, and gaps are against it."));
        }
        for v in &p.variants {
            s.push(stats_table(p, v));
        }
        rep.push(Block::Section(s));
    }

    if let Some(p) = part_out("city") {
        let mut s = Section::new("Bring your own city: the block city scene");
        s.push(Block::paragraph(p.what));
        for v in &p.variants {
            s.push(stats_table(p, v));
        }
        for i in &city_figs {
            s.push(png_fig(
                format!(
                    "{}: the reward's link metric at the flight altitude. Under geometric LoS the buildings shadow the links (a link is NLoS where a building's prism cuts it); under the probabilistic model they do not shadow anything, they only block cells. No-fly zone in red, buildings shaded by height, the tower and the clusters from the file.",
                    figs[*i].0
                ),
                f(*i),
            ));
        }
        rep.push(Block::Section(s));
    }

    let mut s = Section::new("A scene where the radio decides the path");
    if let Some(r) = &results.radio {
        s.push(Block::paragraph(r.description.clone()));
        for i in &radio_figs {
            s.push(png_fig(
                format!(
                    "{}: the map is the reward's metric; sub-region lines and clusters drawn.",
                    figs[*i].0
                ),
                f(*i),
            ));
        }
        s.push(Block::Table(path_table(&[&r.optimal, &r.shortest])));
    }
    rep.push(Block::Section(s));

    let mut s = Section::new("The relay that binds");
    if let Some(r) = &results.relay {
        s.push(Block::paragraph(r.description.clone()));
        s.push(Block::paragraph(format!(
            "At {} m the fronthaul is the bottleneck at {:.1} % of {} map points with {} dBm and at {:.1} % with {} dBm. The optimal path under the limited fronthaul differs from the never-binding one in {} cells; its cells lie {:.0} m from the tower on average against {:.0} m, and the fronthaul binds at {} of its {} cells against {} of {}. Flown with the limited fronthaul, the never-binding optimum returns {} against the optimum's {}: ignoring the fronthaul costs {}.",
            r.altitude_m,
            100.0 * r.binding_fraction,
            r.map_points,
            r.limited_tx_dbm,
            100.0 * r.free_binding_fraction,
            r.free_tx_dbm,
            r.cells_differing,
            r.mean_tower_distance_m.0,
            r.mean_tower_distance_m.1,
            r.binding_cells.0,
            r.optimal.steps,
            r.binding_cells.1,
            r.unconstrained.steps,
            f3(r.unconstrained.expected_return),
            f3(r.optimal.expected_return),
            f3(r.optimal.expected_return - r.unconstrained.expected_return),
        )));
        if let Some(i) = relay_fig {
            s.push(png_fig(
                format!("{}: the map is the fronthaul rate minus the access rate at the flight altitude with the limited fronthaul (below 0 the fronthaul binds); red: the optimal path with it, blue: the optimal path if the fronthaul never bound; the tower is marked.", figs[i].0),
                f(i),
            ));
        }
        s.push(Block::Table(path_table(&[&r.optimal, &r.unconstrained])));
    }
    rep.push(Block::Section(s));

    let mut s = Section::new("The energy-link trade-off");
    s.push(Block::paragraph(format!("The same scene with A = (0, 0) and B = (9, 0) along the highrise row: the dynamic programme's trajectory for each energy weight. Range: {}. A lower weight makes a detour through the suburban row pay.", results.pareto_range)));
    if let Some(i) = pareto_fig {
        s.push(svg_fig("Flight energy against link reward collected along the DP trajectory; each point is one or more energy weights (table below).".into(), f(i)));
    }
    let pts: Vec<&PathOut> = results.pareto.iter().map(|p| &p.path).collect();
    s.push(Block::Table(path_table(&pts)));
    rep.push(Block::Section(s));

    let mut s = Section::new("The reward's metric over cells");
    let mut rows = Vec::new();
    for p in &results.parts {
        for v in &p.variants {
            let m = &v.metric_spread;
            rows.push(vec![
                format!("{} / {}", p.name, v.label),
                m.metric.to_string(),
                format!("{} to {} {}", f3(m.metric_min), f3(m.metric_max), m.unit),
                format!("{} {}", f3(m.metric_span), m.unit),
                format!("{} to {}", f3(m.reward_min), f3(m.reward_max)),
                f3(m.reward_span),
            ]);
        }
    }
    if let Some(r) = &results.radio {
        let m = &r.metric_spread;
        rows.push(vec![
            "radio scene".into(),
            m.metric.to_string(),
            format!("{} to {} {}", f3(m.metric_min), f3(m.metric_max), m.unit),
            format!("{} {}", f3(m.metric_span), m.unit),
            format!("{} to {}", f3(m.reward_min), f3(m.reward_max)),
            f3(m.reward_span),
        ]);
    }
    s.push(Block::Table(Table {
        caption: Some("Spread over cells of the expected metric (its own unit) and of the expected link reward R (reward units). Min-max scaling stretches any metric span to the full sigmoid range, however small the span: read the metric column to see how much the radio differs across the area.".into()),
        header: ["study", "metric", "metric range", "metric span", "reward range", "reward span"].iter().map(|x| x.to_string()).collect(),
        rows,
    }));
    rep.push(Block::Section(s));

    let mut s = Section::new("Non-convexity of the objective");
    let nc = &results.nonconvexity;
    s.push(png_fig(
        "The objective over the area; p, q and their midpoint form the witness.".into(),
        f(fobj),
    ));
    s.push(Block::paragraph(match &nc.witness {
        Some(w) => format!(
            "Witness at h = {} m: p = ({:.1}, {:.1}) m, q = ({:.1}, {:.1}) m, f(p) = {:.4}, f(q) = {:.4}, f(mid) = {:.4} < (f(p) + f(q)) / 2 = {:.4}: the maximised objective is not concave, so the problem is not convex.",
            nc.altitude_m, w.p[0], w.p[1], w.q[0], w.q[1], w.f_p, w.f_q, w.f_mid, 0.5 * (w.f_p + w.f_q)
        ),
        None => "No witness found on this grid.".into(),
    }));
    rep.push(Block::Section(s));

    // The learning parts as the sweeps they are: each part is the built-in specification
    // `reproduce:PART` (`reproduce-quick:PART` with --quick), expanded, run and recorded as
    // `aru sweep` does; sweeps/PART holds its resolved spec, its table (as `aru sweep merge
    // --no-times`) and its `aru sweep report`.
    let mut sweep_rows = Vec::new();
    for p in &study.parts {
        let ex = &p.plan.expanded;
        let prefix = format!("sweeps/{}/", p.def.name);
        files.push(OutFile::new(
            format!("{prefix}sweep.toml"),
            ex.resolved.clone().into_bytes(),
        ));
        files.push(OutFile::new(
            format!("{prefix}runs.csv"),
            merge_csv(&ex.columns, &p.records, false).into_bytes(),
        ));
        let (report, _) = crate::sweep_report::present(
            &ex.hash,
            &ex.axes,
            &p.records,
            ex.runs.len(),
            results.delta,
            &prefix,
        )?;
        files.extend(report);
        sweep_rows.push(vec![
            p.def.name.to_string(),
            builtin_name(p.def.name, study.quick),
            ex.hash.clone(),
            p.records.len().to_string(),
            format!("sweeps/{}/report.html", p.def.name),
        ]);
    }
    let verdict_word = |v: Verdict| match v {
        Verdict::Held => "held",
        Verdict::DidNotHold => "did not hold",
        Verdict::NotTestable => "-",
    };
    let per_part_rows: Vec<Vec<String>> = results
        .claims
        .iter()
        .map(|c| {
            let mut row = vec![c.id.to_string(), verdict_word(c.verdict).to_string()];
            row.extend(results.claims_by_part.iter().map(|(_, vs)| {
                vs.iter()
                    .find(|(id, _)| *id == c.id)
                    .map_or("-", |(_, v)| verdict_word(*v))
                    .to_string()
            }));
            row
        })
        .collect();
    let mut s = Section::new("The study as sweeps");
    s.push(Block::paragraph(format!(
        "Each learning part above is a built-in sweep specification, expanded, run and recorded by the engine of aru sweep: the same run ids, seeds (rl.seed plus the seed index, common to every point) and records. sweeps/PART/ holds the resolved specification (sweep.toml), the table of its runs (runs.csv, as aru sweep merge --no-times writes it) and its aru sweep report (report.html, figures of each metric against the part's axis per method with Student-t 95% bands, and the claims decided by the same rules on the part alone; the claims above are decided on the parts each claim names). To run a part alone, larger or on a cluster: aru sweep run {0} --out DIR (add --shard K/N), or aru sweep slurm {0} --shards N --out DIR; aru sweep spec {0} prints it to edit as your own sweep. With the embedded defaults the records equal these tables; a --config or --set given to aru reproduce changes the base, so the hash differs.",
        builtin_name("PART", study.quick)
    )));
    s.push(Block::Table(Table {
        caption: Some("The parts as sweeps.".into()),
        header: [
            "part",
            "built-in specification",
            "sweep hash",
            "runs",
            "sweep report",
        ]
        .iter()
        .map(|x| x.to_string())
        .collect(),
        rows: sweep_rows,
    }));
    let mut header = vec!["claim".to_string(), "on its parts".to_string()];
    header.extend(results.claims_by_part.iter().map(|(p, _)| p.to_string()));
    s.push(Block::Table(Table {
        caption: Some("Each claim's verdict on the parts it names (the claims above) and, by the same rule, on each part alone (- where the part cannot test it; each sweep report gives the numbers). The parts differ in settings (Table I or tuned), grid and reward, so a claim can hold on one part and not on another: the verdict depends on the experiment, and these are its experiments.".into()),
        header,
        rows: per_part_rows,
    }));
    rep.push(Block::Section(s));

    for s in extra {
        rep.push(Block::Section(s));
    }

    let mut s = Section::new("Table I as used");
    s.push(Block::Table(Table {
        caption: Some("Parameters of this run and the configuration key that sets each.".into()),
        header: vec!["parameter".into(), "value".into(), "key".into()],
        rows: results
            .table_i
            .iter()
            .map(|t| vec![t.parameter.to_string(), t.value.clone(), t.key.to_string()])
            .collect(),
    }));
    s.push(Block::paragraph(format!(
        "{} runs in {:.1} s on {} threads.",
        results.timing.runs, results.timing.total_s, results.timing.threads
    )));
    rep.push(Block::Section(s));

    files.push(OutFile::new(
        "report.html",
        aru_report::render_html(&rep).into_bytes(),
    ));
    files.push(OutFile::new("results.json", json_bytes(results)));
    Ok(files)
}

fn path_table(paths: &[&PathOut]) -> Table {
    Table {
        caption: Some("Exact expected return, link reward (sum of the expected R over the cells entered) and flight energy of each trajectory.".into()),
        header: ["trajectory", "steps", "reached B", "expected return", "link reward", "flight energy (kJ)"]
            .iter()
            .map(|x| x.to_string())
            .collect(),
        rows: paths
            .iter()
            .map(|p| {
                vec![
                    p.name.clone(),
                    p.steps.to_string(),
                    if p.reached_goal { "yes" } else { "no" }.to_string(),
                    f3(p.expected_return),
                    f3(p.link_reward),
                    f3(p.flight_energy_j / 1e3),
                ]
            })
            .collect(),
    }
}

fn stats_table(p: &PartOut, v: &VariantOut) -> Block {
    let kind = match v.optimum_kind {
        OptimumKind::Exact => format!(
            "exact optimum {} ({})",
            f3(v.best_expected_return),
            v.optimum_method
        ),
        _ => format!(
            "no exact optimum: lower bound {} ({}); gaps are against this lower bound",
            f3(v.best_expected_return),
            v.optimum_method
        ),
    };
    let baseline = v
        .baseline
        .as_ref()
        .map(|(n, x)| format!(" Baseline: {n}, exact return {}.", f3(*x)))
        .unwrap_or_default();
    let gap = if v.optimum_kind == OptimumKind::Exact {
        "gap"
    } else {
        "gap to lower bound"
    };
    Block::Table(Table {
        caption: Some(format!(
            "{} settings, {}, rule {}: {}.{} Medians [quartiles] over seeds; k/n counts seeds. \"gap\" is against the undiscounted optimum; \"gap, own objective\" against the optimum of the objective the method optimises (the discounted one where gamma < 1). Expected returns are quadrature expectations (docs/model.md §6).",
            p.settings.name(),
            v.label,
            v.reward_rule,
            kind,
            baseline
        )),
        header: [
            "method",
            "expected return",
            gap,
            "relative gap",
            "gap, own objective",
            "within 1%",
            "reached B",
            "shortest path",
            "steps (reached)",
            "energy kJ (reached)",
            "converged: episode",
            "time to policy (ms)",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows: v
            .methods
            .iter()
            .map(|s| {
                vec![
                    s.method.to_string(),
                    mq(&s.policy_expected_return),
                    mq(&s.optimality_gap),
                    f3(s.relative_gap.median),
                    if s.objective_gamma >= 1.0 {
                        "= gap (gamma 1)".to_string()
                    } else {
                        format!(
                            "{} (discounted, gamma {})",
                            mq(&s.objective_gap),
                            s.objective_gamma
                        )
                    },
                    kn(&s.within_1pct),
                    kn(&s.reached_goal),
                    kn(&s.shortest_path),
                    sp(&s.trajectory_steps),
                    if s.flight_energy_j.when_reached.n > 0 {
                        f3(s.flight_energy_j.when_reached.median / 1e3)
                    } else {
                        "n/a".into()
                    },
                    sp(&s.convergence_episode),
                    f3(1e3 * s.policy_time_s.median),
                ]
            })
            .collect(),
    })
}

fn gamma_section(r: &Results) -> Section {
    let mut s = Section::new("Discount-factor selection (paper eq. 9)");
    let g = &r.gamma_selection;
    let mut header = vec!["gamma".to_string()];
    header.extend(g.methods.iter().map(|m| format!("{m} as printed")));
    header.extend(g.methods.iter().map(|m| format!("{m} consistent")));
    let rows = g
        .rows
        .iter()
        .map(|row| {
            let mut v = vec![format!("{}", row.gamma)];
            let cell = |x: &f64, q: &bool| format!("{}{}", f3(*x), if *q { " ✓" } else { "" });
            v.extend(
                row.final_ratio
                    .iter()
                    .zip(&row.qualifies)
                    .map(|(x, q)| cell(x, q)),
            );
            v.extend(
                row.final_ratio_consistent
                    .iter()
                    .zip(&row.qualifies_consistent)
                    .map(|(x, q)| cell(x, q)),
            );
            v
        })
        .collect();
    s.push(Block::Table(Table {
        caption: Some(format!("Final ratio = mean of |Q0 - AR| / |Q0 + AR| over the last W = {} episodes, averaged over seeds, in both forms (as printed: AR of undiscounted returns; consistent: AR of discounted returns); ✓ marks ratio <= Delta = {}.", r.window, g.delta)),
        header,
        rows,
    }));
    let sel = |v: &[Option<f64>]| -> Vec<String> {
        g.methods
            .iter()
            .zip(v)
            .map(|(m, x)| match x {
                Some(x) => format!("{m}: gamma = {x}"),
                None => format!("{m}: no candidate qualifies"),
            })
            .collect()
    };
    let mut items: Vec<String> = sel(&g.selected)
        .into_iter()
        .map(|x| format!("as printed, {x}"))
        .collect();
    items.extend(
        sel(&g.selected_consistent)
            .into_iter()
            .map(|x| format!("consistent, {x}")),
    );
    s.push(Block::List(items));
    let rows: Vec<Vec<String>> = r
        .gamma_and_optimum
        .iter()
        .map(|x| {
            vec![
                format!("{0} x {0}", x.cells_per_side),
                format!("{}", x.gamma),
                f3(x.optimum),
                f3(x.dp_policy_return),
                f3(x.relative_gap),
                if x.lands { "yes" } else { "no (hovers)" }.to_string(),
            ]
        })
        .collect();
    if !rows.is_empty() {
        s.push(Block::Table(Table {
            caption: Some("The discount factor and the optimum: the undiscounted expected return of the DP policy solved at each gamma, against the exact undiscounted optimum. Under the markov rule every step costs, so a small gamma makes hovering near A (its discounted cost) look cheaper than the long way to B: the discounted optimum is not the optimum.".into()),
            header: ["grid", "gamma", "exact optimum", "DP policy's return", "relative gap", "lands"].iter().map(|x| x.to_string()).collect(),
            rows,
        }));
    }
    s
}
