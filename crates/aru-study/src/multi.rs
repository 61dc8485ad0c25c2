//! `aru multi`: two UAVs (or more) on a shipped scene where splitting the users between them
//! matters (`examples/scenes/twosites.{toml,geojson}`, embedded), held against their exact
//! joint optimum: the optimum and its joint path, each learner's gap, each UAV alone (what the
//! second UAV buys), and how the independent learners' gap grows with the number of UAVs on a
//! smaller grid of the same scene. The figures: the joint trajectories over the rate map (one
//! colour per UAV) and the learners' greedy curves against the optimum. Beyond the memory or
//! time limit the reference is a labelled lower bound (`aru_experiment::multi::Reference`).
//! [`reproduce_section`] is `aru reproduce`'s section on the same two UAVs.

use crate::error::StudyError;
use crate::figures::scene_overlays;
use crate::render::{OutFile, json_bytes};
use aru_config::Builder;
use aru_experiment::World;
use aru_experiment::map::scenario_map;
use aru_experiment::multi::{Learner, Reference, TeamStudy, small_team, study_team, team};
use aru_report::{ColouredPath, Figure, Series};
use aru_uav::mission::Mission;
use aru_uav::multi::{MultiMission, MultiParams};
use serde::Serialize;

/// `examples/scenes/twosites.toml`, embedded.
pub const TWOSITES_TOML: &str = include_str!("../../../examples/scenes/twosites.toml");
/// `examples/scenes/twosites.geojson`, embedded.
pub const TWOSITES_GEOJSON: &str = include_str!("../../../examples/scenes/twosites.geojson");

/// UAV colours (Okabe-Ito blue, orange, bluish green, reddish purple).
pub const UAV_RGB: [[u8; 3]; 4] = [[0, 114, 178], [230, 159, 0], [0, 158, 115], [204, 121, 167]];

/// The shipped scene's layers with `sets` over them.
pub fn shipped_builder(sets: &[String]) -> Builder {
    let mut b = Builder::new();
    b.file("twosites (built in)", TWOSITES_TOML);
    for s in sets {
        b.set_arg(s);
    }
    b.scene_file_bytes("twosites.geojson", TWOSITES_GEOJSON.as_bytes().to_vec());
    b
}

/// One row of the gap-against-N study.
#[derive(Debug, Clone, Serialize)]
pub struct GapRow {
    /// UAVs.
    pub uavs: usize,
    /// Cells per side.
    pub cells: usize,
    /// Budget in moves.
    pub budget_moves: usize,
    /// What the gap is to: the exact joint optimum where it fits the limit, else a
    /// labelled lower bound.
    pub reference: Reference,
    /// Its return.
    pub reference_value: f64,
    /// Independent Q-learning's mean final greedy return over the seeds.
    pub independent_q: f64,
    /// Its gap to the reference.
    pub gap: f64,
    /// The gap as a percentage of |reference|.
    pub gap_percent: f64,
    /// Joint-action Q-learning's mean, where it ran.
    pub joint_q: Option<f64>,
}

/// What `aru multi` computed.
#[derive(Debug, Clone, Serialize)]
pub struct MultiRun {
    /// The configuration's name.
    pub name: String,
    /// `[multi]` as run.
    pub params: MultiParams,
    /// The team on the configured scene.
    pub main: TeamStudy,
    /// The gap against the number of UAVs on a smaller grid.
    pub gap_by_uavs: Vec<GapRow>,
    /// The independent learners' seeds are `seed..seed + seeds`.
    pub seed: u64,
    /// The team flown (for the figures).
    #[serde(skip)]
    pub team: Option<MultiMission>,
    #[serde(skip)]
    world: Option<World>,
    #[serde(skip)]
    altitude_m: f64,
}

/// The gap study's grid: cells per side and budget, and its UAV counts.
pub const GAP_GRID: (usize, usize) = (5, 12);
/// UAV counts of the gap study.
pub const GAP_UAVS: [usize; 2] = [2, 3];

/// Runs `aru multi` on `builder`'s configuration: `quick` runs a quarter of the episodes with
/// two seeds. `limit_bytes` bounds the joint optimum and the joint Q table (a learner beyond
/// it is skipped with the reason; the optimum beyond it is refused, as a note, and a
/// labelled lower bound takes its place).
pub fn run(
    name: &str,
    builder: &Builder,
    quick: bool,
    limit_bytes: u64,
) -> Result<MultiRun, StudyError> {
    run_with(name, builder, quick, limit_bytes, true)
}

/// [`run`], the gap-against-N study only with `gap_study`.
pub fn run_with(
    name: &str,
    builder: &Builder,
    quick: bool,
    limit_bytes: u64,
    gap_study: bool,
) -> Result<MultiRun, StudyError> {
    let valid = builder.build()?;
    let mut params = builder.section::<MultiParams>("multi")?;
    if quick {
        params.episodes = (params.episodes / 4).max(1);
        params.seeds = params.seeds.min(2);
        params.eval_every = params.eval_every.min(params.episodes);
    }
    let seed = valid.spec().rl.seed;
    let t = team(&valid, &params)?;
    let main = study_team(
        &t,
        &params,
        &[Learner::IndependentQ, Learner::JointQ],
        seed,
        limit_bytes,
    )?;
    let mut gap_by_uavs = Vec::new();
    for &n in GAP_UAVS.iter().filter(|_| gap_study) {
        let (small, p) = small_team(&valid, &params, GAP_GRID.0, GAP_GRID.1, n)?;
        let learners: &[Learner] = if n == 2 {
            &[Learner::IndependentQ, Learner::JointQ]
        } else {
            &[Learner::IndependentQ]
        };
        let s = study_team(&small, &p, learners, seed, limit_bytes)?;
        let (iq, gap) = s
            .learner_mean(Learner::IndependentQ)
            .unwrap_or((f64::NAN, f64::NAN));
        gap_by_uavs.push(GapRow {
            uavs: n,
            cells: GAP_GRID.0,
            budget_moves: GAP_GRID.1,
            reference: s.reference,
            reference_value: s.reference_value,
            independent_q: iq,
            gap,
            gap_percent: 100.0 * gap / s.reference_value.abs(),
            joint_q: s.learner_mean(Learner::JointQ).map(|m| m.0),
        });
    }
    let world = World::Mission(Box::new(t.mission().clone()));
    Ok(MultiRun {
        name: name.to_string(),
        params,
        main,
        gap_by_uavs,
        seed,
        team: Some(t),
        world: Some(world),
        altitude_m: valid.mission_spec().altitude_m,
    })
}

/// The joint trajectories (cells `[ix, iy]` per UAV) over the single-UAV rate map of
/// `mission`, one colour per UAV, the users and the zones: as a PNG/SVG figure.
pub fn joint_trajectory_figure(
    world: &World,
    mission: &Mission,
    altitude_m: f64,
    title: &str,
    cells: &[Vec<[usize; 2]>],
) -> Result<Figure, StudyError> {
    let (s, overlays, label) = joint_map(world, mission, altitude_m, cells);
    aru_report::heatmap(
        &crate::figures::heatmap_of(title, &s, overlays, &label),
        900,
        800,
    )
    .map_err(StudyError::figure(title))
}

/// The same as pixels (Python's `render()`), `width_px x height_px`.
pub fn joint_trajectory_rgb(
    world: &World,
    mission: &Mission,
    title: &str,
    cells: &[Vec<[usize; 2]>],
    width_px: u32,
    height_px: u32,
) -> Result<aru_report::Rgb, StudyError> {
    let altitude_m = mission.spec().altitude_m;
    let (s, overlays, label) = joint_map(world, mission, altitude_m, cells);
    aru_report::heatmap_rgb(
        &crate::figures::heatmap_of(title, &s, overlays, &label),
        width_px,
        height_px,
    )
    .map_err(StudyError::figure(title))
}

fn joint_map(
    world: &World,
    mission: &Mission,
    altitude_m: f64,
    cells: &[Vec<[usize; 2]>],
) -> (aru_experiment::map::Sampled, aru_report::Overlays, String) {
    use aru_uav::scenario::Scenario;
    let scene = world.scene();
    let res = (scene.layout.x_m.min(scene.layout.y_m) / 160.0).max(0.5);
    let s = scenario_map(world, altitude_m, res);
    let mut overlays = scene_overlays(scene);
    let (nx, _) = mission.shape();
    let centre = |c: [usize; 2]| {
        let p = mission.cell_centre_m(c[1] * nx + c[0]);
        [p[0], p[1]]
    };
    // A small offset per UAV so that paths along the same cells stay visible.
    let (ex, ey) = world.cell_edges_m();
    let cell_m = (ex[1] - ex[0]).min(ey[1] - ey[0]);
    for (i, path) in cells.iter().enumerate() {
        let off = (i as f64 - (cells.len() as f64 - 1.0) / 2.0) * 0.08 * cell_m;
        // A hover repeats a cell: drawn once (a polyline with zero-length segments loses
        // its turns when stroked wide).
        let mut points_m: Vec<[f64; 2]> = Vec::with_capacity(path.len());
        for &c in path {
            let p = centre(c);
            let q = [p[0] + off, p[1] + off];
            if points_m.last() != Some(&q) {
                points_m.push(q);
            }
        }
        overlays.paths.push(ColouredPath {
            points_m,
            rgb: UAV_RGB[i % UAV_RGB.len()],
            label: format!("UAV {i}"),
        });
    }
    overlays.grid_x_m = ex;
    overlays.grid_y_m = ey;
    overlays.towers_m.clear();
    let label = format!(
        "one UAV's {} ({})",
        world.metric_name(),
        world.metric_unit()
    );
    (s, overlays, label)
}

fn cells_of(
    team: &MultiMission,
    actions: &[[usize; aru_uav::multi::MAX_UAVS]],
) -> Vec<Vec<[usize; 2]>> {
    let (_, path) = team.fly_actions(actions);
    let nx = team.shape().0;
    team.cells_along(&path)
        .into_iter()
        .map(|cs| cs.into_iter().map(|c| [c % nx, c / nx]).collect())
        .collect()
}

/// The files of a run: `multi.json`, the joint trajectories of the optimum and of each
/// learner's first seed, the greedy curves, and every episode's return (`episodes.csv`).
pub fn present(run: &MultiRun) -> Result<Vec<OutFile>, StudyError> {
    let team = run
        .team
        .as_ref()
        .ok_or_else(|| StudyError::Other("no team".into()))?;
    let mut files = vec![OutFile {
        path: "multi.json".into(),
        bytes: json_bytes(run),
    }];
    let world = run
        .world
        .as_ref()
        .ok_or_else(|| StudyError::Other("no scene".into()))?;
    let m = &run.main;
    let fig = joint_trajectory_figure(
        world,
        team.mission(),
        run.altitude_m,
        &format!(
            "{}: the {} of {} UAVs, {:.2}",
            run.name,
            m.reference.label(),
            m.uavs,
            m.reference_value
        ),
        &m.reference_cells,
    )?;
    files.push(OutFile {
        path: if m.reference.is_exact() {
            "trajectories_optimum.png"
        } else {
            "trajectories_lower_bound.png"
        }
        .into(),
        bytes: fig.png,
    });
    for l in [Learner::IndependentQ, Learner::JointQ] {
        if let Some(r) = m.runs.iter().find(|r| r.learner == l) {
            let fig = joint_trajectory_figure(
                world,
                team.mission(),
                run.altitude_m,
                &format!(
                    "{}: {} (seed {}) flown greedily, {:.2}",
                    run.name,
                    l.name(),
                    r.seed,
                    r.greedy_return
                ),
                &cells_of(team, &r.greedy_actions),
            )?;
            files.push(OutFile {
                path: format!("trajectories_{}.png", l.name()),
                bytes: fig.png,
            });
        }
    }
    let fig = greedy_curves_figure(run)?;
    files.push(OutFile {
        path: "greedy_curves.png".into(),
        bytes: fig.png,
    });
    let mut csv = String::from("learner,seed,episode,return\n");
    for r in &m.runs {
        for (e, g) in r.episode_returns.iter().enumerate() {
            csv.push_str(&format!("{},{},{},{g}\n", r.learner.name(), r.seed, e + 1));
        }
    }
    files.push(OutFile {
        path: "episodes.csv".into(),
        bytes: csv.into_bytes(),
    });
    Ok(files)
}

/// The learners' mean greedy return while learning against the reference (and UAV 0 alone).
pub fn greedy_curves_figure(run: &MultiRun) -> Result<Figure, StudyError> {
    let m = &run.main;
    let mut series = Vec::new();
    for l in [Learner::IndependentQ, Learner::JointQ] {
        let runs: Vec<_> = m.runs.iter().filter(|r| r.learner == l).collect();
        if runs.is_empty() {
            continue;
        }
        let xs: Vec<f64> = runs[0].greedy_curve.iter().map(|p| p.0 as f64).collect();
        let ys: Vec<f64> = (0..xs.len())
            .map(|k| runs.iter().map(|r| r.greedy_curve[k].1).sum::<f64>() / runs.len() as f64)
            .collect();
        series.push(Series {
            name: format!("{} (mean of {} seeds)", l.name(), runs.len()),
            xs,
            ys,
            band: None,
            dashed: false,
        });
    }
    let mut hlines = vec![(m.reference_value, m.reference.label().to_string())];
    if let Some(a) = m.alone.first() {
        hlines.push((*a, "UAV 0 alone (optimum)".to_string()));
    }
    // Room under the curves for the legend, so that it covers neither a curve nor the
    // optimum's label.
    let lo = series
        .iter()
        .flat_map(|s| s.ys.iter().copied())
        .chain(hlines.iter().map(|h| h.0))
        .fold(f64::INFINITY, f64::min);
    let hi = m.reference_value.max(lo + 1.0);
    let title = format!("{}: greedy return while learning", run.name);
    aru_report::line_chart_with(
        &aru_report::LineChart {
            title: &title,
            x_label: "episodes",
            y_label: "greedy return",
            series,
            hlines,
            log_y: false,
        },
        &aru_report::LineOptions {
            y_range: Some((lo - 0.45 * (hi - lo), hi + 0.06 * (hi - lo))),
            legend: aru_report::LegendPlace::LowerRight,
            ..aru_report::LineOptions::default()
        },
        1000,
        600,
    )
    .map_err(StudyError::figure("greedy curves"))
}

/// `aru reproduce`'s section on several UAVs: two UAVs on the shipped two-site scene (as
/// `aru multi` flies it, without the gap-against-N study: `aru multi` has it), the exact joint
/// optimum, each learner's gap, each UAV alone (what the second UAV buys) and the sequential
/// plan; its files under `multi/` (`twosites.json` with every number, the figures) and one
/// report section. `quick` as `aru multi --quick`.
pub fn reproduce_section(
    quick: bool,
    limit_bytes: u64,
) -> Result<(Vec<OutFile>, aru_report::Section), StudyError> {
    use aru_report::{Block, ReportFigure, Table};
    let run = run_with("twosites", &shipped_builder(&[]), quick, limit_bytes, false)?;
    let team = run
        .team
        .as_ref()
        .ok_or_else(|| StudyError::Other("no team".into()))?;
    let world = run
        .world
        .as_ref()
        .ok_or_else(|| StudyError::Other("no scene".into()))?;
    let m = &run.main;
    let r = m.reference;
    let mut files = vec![OutFile::new("multi/twosites.json", json_bytes(&run))];
    let mut blocks = Vec::new();
    let best_alone = m.alone.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let opt_text = match m.optimum {
        Some(o) => format!(
            "the exact joint optimum is {o:.3} (backward induction over {} joint states, {} joint moves)",
            m.joint_states, m.joint_evaluations
        ),
        None => format!(
            "the exact joint optimum was refused ({}); the reference is the {} {:.3}",
            m.joint_refused.clone().unwrap_or_default(),
            r.label(),
            m.reference_value
        ),
    };
    blocks.push(Block::Paragraph(format!(
        "Two UAVs on the shipped two-site scene (examples/scenes/twosites: {} x {} cells, {} moves, the users in two groups, separation {} cell, the team's {} minus the energy; docs/model.md §12): {opt_text}. Each UAV alone reaches at most {} (its own exact optimum), so the second UAV buys {}{:.3} ({:+.2}% over the better single UAV). The sequential plan (one UAV planned exactly at a time around the fixed path of the ones before) reaches {}.",
        m.cells[0],
        m.cells[1],
        m.budget_moves,
        run.params.min_separation_cells,
        team.mission().spec().params.metric.name(),
        m.alone
            .iter()
            .enumerate()
            .map(|(i, a)| format!("{a:.3} (UAV {i})"))
            .collect::<Vec<_>>()
            .join(" and "),
        if r.is_exact() { "" } else { "at least " },
        m.reference_value - best_alone,
        100.0 * (m.reference_value - best_alone) / best_alone.abs(),
        m.sequential.map_or_else(
            || m.sequential_note.clone().unwrap_or_default(),
            |v| format!(
                "{v:.3}, {:.3} below the {} (UAVs planned in the order {:?})",
                m.reference_value - v,
                r.label(),
                m.sequential_order
            )
        ),
    )));
    let mut add = |name: &str, caption: String, f: Figure, blocks: &mut Vec<Block>| {
        files.push(OutFile::new(format!("multi/{name}.png"), f.png.clone()));
        files.push(OutFile::new(
            format!("multi/{name}.svg"),
            f.svg.clone().into_bytes(),
        ));
        blocks.push(Block::Figure(ReportFigure::png(caption, &f)));
    };
    let f = joint_trajectory_figure(
        world,
        team.mission(),
        run.altitude_m,
        &format!(
            "twosites: the {} of {} UAVs, {:.2}",
            r.label(),
            m.uavs,
            m.reference_value
        ),
        &m.reference_cells,
    )?;
    add(
        if r.is_exact() {
            "trajectories_optimum"
        } else {
            "trajectories_lower_bound"
        },
        format!(
            "The {}'s joint flight over one UAV's rate map (one colour per UAV, the users, the zones): each UAV takes one group of users.",
            r.label()
        ),
        f,
        &mut blocks,
    );
    let gap_head = r.gap_label();
    let mut rows = Vec::new();
    let row = |what: String, v: f64, how: &str| {
        vec![
            what,
            format!("{v:.3}"),
            format!("{:.3}", m.reference_value - v),
            format!(
                "{:.2}",
                100.0 * (m.reference_value - v) / m.reference_value.abs()
            ),
            how.to_string(),
        ]
    };
    if let Some(o) = m.optimum {
        rows.push(row(
            "exact joint optimum".into(),
            o,
            "backward induction over (joint cells, moves made)",
        ));
    }
    if let Some(v) = m.sequential {
        rows.push(row(
            "sequential plan".into(),
            v,
            "each UAV exact given the ones before (a lower bound)",
        ));
    }
    for l in [Learner::IndependentQ, Learner::JointQ] {
        if let Some((mean, _)) = m.learner_mean(l) {
            let n = m.runs.iter().filter(|x| x.learner == l).count();
            rows.push(row(
                format!("{} (mean of {n} seeds)", l.name()),
                mean,
                &format!("{} episodes, greedy flight", run.params.episodes),
            ));
        }
    }
    for (l, why) in &m.skipped {
        rows.push(vec![
            l.name().to_string(),
            "-".into(),
            "-".into(),
            "-".into(),
            format!("skipped: {why}"),
        ]);
    }
    for (i, a) in m.alone.iter().enumerate() {
        rows.push(row(
            format!("UAV {i} alone"),
            *a,
            "its own exact optimum (one UAV serves every user)",
        ));
    }
    blocks.push(Block::Table(Table {
        caption: Some(format!(
            "The team's return by method, its {gap_head} and the single-UAV optima (what the second UAV buys). `aru multi` reruns it, with the independent learners' gap against the number of UAVs."
        )),
        header: vec![
            "policy".into(),
            "return".into(),
            gap_head.into(),
            format!("{gap_head} (%)"),
            "how".into(),
        ],
        rows,
    }));
    add(
        "greedy_curves",
        format!(
            "The learners' greedy return while learning (mean over the seeds) against the {}.",
            r.label()
        ),
        greedy_curves_figure(&run)?,
        &mut blocks,
    );
    Ok((
        files,
        aru_report::Section {
            title: "Several UAVs: two UAVs on the two-site scene".into(),
            blocks,
        },
    ))
}
