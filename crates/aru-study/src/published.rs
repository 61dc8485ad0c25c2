//! Published scenarios reproduced from their authors' own definitions, each held against its
//! exact optimum: the scenario as embedded data (configuration and scene file), the numbers its
//! authors published, their learner's protocol run by aru, a tuned aru learner, and the optimum
//! against the flight budget. `aru scenario NAME` runs one; `aru reproduce` runs them all.
//!
//! One so far: [`BAYERLEIN2018`], Bayerlein, De Kerret and Gesbert (SPAWC 2018) as
//! cfoh/UAV-Trajectory-Optimization implements it (docs/model.md §11).

use crate::error::StudyError;
use crate::figures::{chart, trajectory_figure};
use crate::render::{OutFile, json_bytes};
use aru_config::{Builder, ConfigError, MethodKind, Valid};
use aru_experiment::import::cfoh_q_table;
use aru_experiment::method::method;
use aru_experiment::run::{fly, run_one, run_seeds};
use aru_experiment::summary::RunSummary;
use aru_experiment::{RunOutput, Setup, Trajectory, World};
use aru_report::{Block, Figure, ReportFigure, Section, Series, Table};
use aru_uav::scenario::{OptimumKind, Scenario, ScenarioKind};
use serde::Serialize;

/// A published scenario: its configuration and scene file as its authors' code defines them,
/// and what they published.
#[derive(Debug, Clone, Copy)]
pub struct Published {
    /// The name, as typed (`aru scenario NAME`).
    pub name: &'static str,
    /// One line: who and where.
    pub title: &'static str,
    /// The configuration (TOML), as `examples/scenes/NAME.toml`.
    pub toml: &'static str,
    /// The scene file's name (as the configuration's `scene.file` names it) and contents.
    pub scene: (&'static str, &'static str),
    /// The published return and what produced it.
    pub published: (f64, &'static str),
    /// The episodes of the published learner.
    pub published_episodes: usize,
    /// The return of the authors' saved table flown greedily by their own code, and its name.
    pub saved_table: Option<(f64, &'static str)>,
    /// The `--set`s of the tuned aru learner, and why they are what they are.
    pub tuned: (&'static [&'static str], &'static str),
    /// SARSA as the authors ran it: its `--set`s.
    pub sarsa: &'static [&'static str],
}

/// Bayerlein, De Kerret and Gesbert (SPAWC 2018) in cfoh/UAV-Trajectory-Optimization.
pub const BAYERLEIN2018: Published = Published {
    name: "bayerlein2018",
    title: "Bayerlein, De Kerret and Gesbert, SPAWC 2018, as cfoh/UAV-Trajectory-Optimization (0b1ce5c) implements it",
    toml: include_str!("../../../examples/scenes/bayerlein2018.toml"),
    scene: (
        "bayerlein2018.geojson",
        include_str!("../../../examples/scenes/bayerlein2018.geojson"),
    ),
    published: (
        2146.56,
        "cfoh's README: Q-learning, \"reward = 2146.56 after 800000 rounds\"",
    ),
    published_episodes: 800_000,
    // Flown by cfoh's own uav.py logic (crates/aru-experiment/tests/data/cfoh/cfoh_oracle.json);
    // aru's import of the file flies the same return (tests/bayerlein.rs, with ARU_CFOH_DIR).
    saved_table: Some((
        2146.55962926718,
        "Q-Learning-load.json (856,325 rounds), flown greedily by cfoh's code",
    )),
    tuned: (
        &[
            "rl.alpha=1.0",
            "rl.gamma=1.0",
            "rl.epsilon=0.0",
            "rl.epsilon_schedule=\"constant\"",
            "rl.q_init=2600.0",
        ],
        "optimistic initial values (2600 > 50 moves x the largest rate 49.97), alpha 1 (the \
         scenario is deterministic), gamma 1 (the budget is in the state), greedy",
    ),
    sarsa: &["rl.gamma=0.9"],
};

/// Every published scenario.
pub const ALL: [Published; 1] = [BAYERLEIN2018];

/// The published scenario `name`.
pub fn find(name: &str) -> Option<&'static Published> {
    ALL.iter().find(|p| p.name == name)
}

impl Published {
    /// The layers of the scenario with `sets` over it (the scene file's bytes attached).
    pub fn builder(&self, sets: &[String]) -> Builder {
        let mut b = Builder::new();
        b.file(&format!("{} (built in)", self.name), self.toml);
        for s in sets {
            b.set_arg(s);
        }
        b.scene_file_bytes(self.scene.0, self.scene.1.as_bytes().to_vec());
        b
    }

    /// The checked configuration with `sets`.
    pub fn valid(&self, sets: &[String]) -> Result<Valid, ConfigError> {
        self.builder(sets).build()
    }
}

/// How much to run.
#[derive(Debug, Clone)]
pub struct Options {
    /// Episodes of the authors' protocol (their learner's settings).
    pub episodes: usize,
    /// Seeds of each learner.
    pub seeds: usize,
    /// Episodes of the tuned learner.
    pub tuned_episodes: usize,
    /// Greedy evaluation every this many episodes of the tuned learner.
    pub tuned_eval_every: usize,
    /// The flight budgets of the optimum-against-budget curve.
    pub budgets: Vec<usize>,
    /// The authors' saved Q table (cfoh's JSON), when the user gives it: imported and flown.
    pub saved_table_text: Option<(String, String)>,
    /// `--set`s over the scenario (all of its runs).
    pub sets: Vec<String>,
}

impl Options {
    /// The full protocol: the published episodes, 4 seeds, budgets 10 to 100.
    pub fn full(p: &Published) -> Self {
        Self {
            episodes: p.published_episodes,
            seeds: 4,
            tuned_episodes: 20_000,
            tuned_eval_every: 10,
            budgets: (1..=10).map(|k| 10 * k).collect(),
            saved_table_text: None,
            sets: Vec::new(),
        }
    }
    /// `--quick`: a tenth of the episodes, 2 seeds, four budgets.
    pub fn quick(p: &Published) -> Self {
        Self {
            episodes: p.published_episodes / 10,
            seeds: 2,
            budgets: vec![10, 30, 50, 100],
            ..Self::full(p)
        }
    }
}

/// One learner's runs.
#[derive(Debug, Serialize)]
pub struct LearnerOut {
    /// What it is.
    pub label: String,
    /// The `--set`s over the scenario.
    pub sets: Vec<String>,
    /// Episodes per run.
    pub episodes: usize,
    /// Every run's numbers.
    pub runs: Vec<RunSummary>,
    /// Runs whose greedy policy's exact return is the optimum (within 1e-9 relative).
    pub at_optimum: usize,
    /// Runs whose greedy flight lands on time.
    pub landed: usize,
    /// Median, smallest and largest exact return of the greedy policies.
    pub median_return: f64,
    /// Smallest.
    pub min_return: f64,
    /// Largest.
    pub max_return: f64,
    /// Per run, the first greedy evaluation whose policy is exactly optimal (null: none).
    pub episodes_to_optimum: Vec<Option<usize>>,
    /// Median wall time of a run, s.
    pub median_wall_time_s: f64,
}

/// A row of the comparison table.
#[derive(Debug, Serialize)]
pub struct Row {
    /// What.
    pub what: String,
    /// Its return (greedy, undiscounted; a median over seeds for aru's learners).
    pub return_: f64,
    /// `return / optimum`.
    pub fraction_of_optimum: f64,
    /// How it was obtained.
    pub note: String,
    /// Median wall time of a run, s (aru's learners; not reproducible).
    pub wall_time_s: Option<f64>,
}

/// The results of one published scenario.
#[derive(Debug, Serialize)]
pub struct ScenarioOut {
    /// Name.
    pub name: &'static str,
    /// Title.
    pub title: &'static str,
    /// The exact optimum.
    pub optimum: f64,
    /// How it was found.
    pub optimum_method: String,
    /// The optimal flight's cells `[ix, iy]`, the start first.
    pub optimal_path: Vec<[usize; 2]>,
    /// The published return against the optimum.
    pub published_gap: f64,
    /// The comparison table.
    pub rows: Vec<Row>,
    /// The authors' protocol, SARSA as they ran it, and the tuned learner.
    pub learners: Vec<LearnerOut>,
    /// The optimum at each flight budget `(moves, optimum)`.
    pub budgets: Vec<(usize, f64)>,
}

/// A published scenario run: its numbers and what the figures need.
pub struct ScenarioRun {
    /// The numbers.
    pub out: ScenarioOut,
    setup: Setup,
    optimal: Trajectory,
    protocol: Vec<RunOutput>,
    tuned: Vec<RunOutput>,
}

fn median(mut xs: Vec<f64>) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    if n % 2 == 1 {
        xs[n / 2]
    } else {
        0.5 * (xs[n / 2 - 1] + xs[n / 2])
    }
}

fn is_optimal(value: f64, optimum: f64) -> bool {
    (value - optimum).abs() <= 1e-9 * optimum.abs().max(1.0)
}

/// Runs `method` on the scenario with `sets` over the options' own.
fn learner(
    p: &Published,
    opts: &Options,
    label: &str,
    kind: MethodKind,
    extra: &[String],
    episodes: usize,
    tick: &(dyn Fn() + Sync),
) -> Result<(LearnerOut, Vec<RunOutput>), StudyError> {
    let mut sets = opts.sets.clone();
    sets.extend_from_slice(extra);
    let valid = p.valid(&sets)?;
    let setup = Setup::new(&valid, ScenarioKind::Mission, episodes)?;
    let seeds: Vec<u64> = (1..=opts.seeds as u64).collect();
    let mut runs = run_seeds(&setup, method(kind).as_ref(), &seeds, tick)?;
    let o = setup.optimum.value;
    let summaries: Vec<RunSummary> = runs.iter().map(|r| RunSummary::of(&setup, r)).collect();
    let returns: Vec<f64> = summaries.iter().map(|s| s.policy_expected_return).collect();
    let out = LearnerOut {
        label: label.into(),
        sets: extra.to_vec(),
        episodes,
        at_optimum: returns.iter().filter(|&&v| is_optimal(v, o)).count(),
        landed: summaries.iter().filter(|s| s.reached_goal).count(),
        median_return: median(returns.clone()),
        min_return: returns.iter().copied().fold(f64::INFINITY, f64::min),
        max_return: returns.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        episodes_to_optimum: runs
            .iter()
            .map(|r| {
                r.eval_curve
                    .iter()
                    .find(|e| is_optimal(e.expected_return, o))
                    .map(|e| e.episode)
            })
            .collect(),
        median_wall_time_s: median(summaries.iter().map(|s| s.wall_time_s).collect()),
        runs: summaries,
    };
    // The figures need the flights and evaluations only (a record per episode is 112 B).
    for r in &mut runs {
        r.episodes = Vec::new();
    }
    Ok((out, runs))
}

/// Runs a published scenario: the exact optimum and its path, the authors' protocol, SARSA as
/// they ran it, the tuned learner, the authors' saved table when given, and the optimum
/// against the budget. `tick` is called after every episode of every run.
pub fn run(
    p: &Published,
    opts: &Options,
    tick: &(dyn Fn() + Sync),
) -> Result<ScenarioRun, StudyError> {
    let valid = p.valid(&opts.sets)?;
    let setup = Setup::new(&valid, ScenarioKind::Mission, 1)?;
    if setup.optimum.kind != OptimumKind::Exact {
        return Err(StudyError::Other(format!(
            "{}: the optimum is not exact ({})",
            p.name, setup.optimum.method
        )));
    }
    let opt = setup.optimum.value;
    let dp = run_one(&setup, method(MethodKind::Mdp).as_ref(), 1, tick)?;
    let optimal = dp.trajectory;
    let World::Mission(m) = &setup.world else {
        return Err(StudyError::Other(format!("{} is not a mission", p.name)));
    };
    let (nx, _) = m.shape();
    let optimal_path = optimal
        .states
        .iter()
        .map(|&s| {
            let (ix, iy, _) = m.cell_of(s);
            let _ = nx;
            [ix, iy]
        })
        .collect();
    let mut learners = Vec::new();
    let (protocol_out, protocol) = learner(
        p,
        opts,
        "aru Q-learning with the authors' settings",
        MethodKind::QLearning,
        &[],
        opts.episodes,
        tick,
    )?;
    let (sarsa_out, _) = learner(
        p,
        opts,
        "aru SARSA with the authors' settings",
        MethodKind::Sarsa,
        &p.sarsa.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
        opts.episodes,
        tick,
    )?;
    let mut tuned_sets: Vec<String> = p.tuned.0.iter().map(|s| s.to_string()).collect();
    tuned_sets.push(format!("rl.eval_every={}", opts.tuned_eval_every));
    let (tuned_out, tuned) = learner(
        p,
        opts,
        "aru Q-learning, tuned",
        MethodKind::QLearning,
        &tuned_sets,
        opts.tuned_episodes,
        tick,
    )?;
    let (published, published_by) = p.published;
    let mut rows = vec![Row {
        what: "published figure".into(),
        return_: published,
        fraction_of_optimum: published / opt,
        note: format!("{published_by} ({} episodes)", p.published_episodes),
        wall_time_s: None,
    }];
    if let Some((v, by)) = p.saved_table {
        rows.push(Row {
            what: "the authors' saved table".into(),
            return_: v,
            fraction_of_optimum: v / opt,
            note: by.into(),
            wall_time_s: None,
        });
    }
    if let Some((name, text)) = &opts.saved_table_text {
        let imp = cfoh_q_table(text, m).map_err(|e| StudyError::Other(format!("{name}: {e}")))?;
        let mut w = setup.world.clone();
        let t = fly(
            &setup,
            &mut w,
            &imp.q,
            &mut aru_experiment::rng::stream_rng(1, aru_experiment::rng::Stream::Evaluation),
        );
        rows.push(Row {
            what: "the authors' saved table, flown by aru".into(),
            return_: t.return_,
            fraction_of_optimum: t.return_ / opt,
            note: format!(
                "{name}: {} states, {} rounds; {}",
                imp.states,
                imp.round.map_or("?".into(), |r| r.to_string()),
                if t.reached_goal {
                    "lands on time"
                } else {
                    "does not land"
                }
            ),
            wall_time_s: None,
        });
    }
    for l in [&protocol_out, &sarsa_out, &tuned_out] {
        let reached: Vec<usize> = l.episodes_to_optimum.iter().flatten().copied().collect();
        rows.push(Row {
            what: l.label.clone(),
            return_: l.median_return,
            fraction_of_optimum: l.median_return / opt,
            note: format!(
                "median of {} seeds ({} episodes each); {} of {} at the optimum, {} land on time; range {:.2} to {:.2}{}",
                l.runs.len(),
                l.episodes,
                l.at_optimum,
                l.runs.len(),
                l.landed,
                l.min_return,
                l.max_return,
                if reached.is_empty() {
                    String::new()
                } else {
                    format!(
                        "; first optimal at episode {} (median over the seeds that reach it)",
                        median(reached.iter().map(|&e| e as f64).collect())
                    )
                },
            ),
            wall_time_s: Some(l.median_wall_time_s),
        });
    }
    rows.push(Row {
        what: "exact optimum".into(),
        return_: opt,
        fraction_of_optimum: 1.0,
        note: setup.optimum.method.clone(),
        wall_time_s: None,
    });
    learners.push(protocol_out);
    learners.push(sarsa_out);
    learners.push(tuned_out);
    let mut budgets = Vec::new();
    for &t in &opts.budgets {
        let mut sets = opts.sets.clone();
        sets.push(format!("mission.budget_moves={t}"));
        let v = p.valid(&sets)?;
        let s = Setup::new(&v, ScenarioKind::Mission, 1)?;
        budgets.push((t, s.optimum.value));
    }
    Ok(ScenarioRun {
        out: ScenarioOut {
            name: p.name,
            title: p.title,
            optimum: opt,
            optimum_method: setup.optimum.method.clone(),
            optimal_path,
            published_gap: opt - published,
            rows,
            learners,
            budgets,
        },
        setup,
        optimal,
        protocol,
        tuned,
    })
}

fn f2(x: f64) -> String {
    format!("{x:.2}")
}

/// The scenario's figures, its table and `NAME.json`, as files under `dir/` and one report
/// section.
pub fn present(run: &ScenarioRun, dir: &str) -> Result<(Vec<OutFile>, Section), StudyError> {
    let o = &run.out;
    let w = &run.setup.world;
    let h = w.centre_m(w.start_state())[2];
    let mut files = Vec::new();
    let mut blocks = vec![Block::Paragraph(format!(
        "{}. The exact optimum of the {}-move flight is {:.6} ({}); the published figure is {:.2} below it ({:.4}% of the optimum).",
        o.title,
        w.max_steps(),
        o.optimum,
        o.optimum_method,
        o.published_gap,
        100.0 * (o.optimum - o.published_gap) / o.optimum
    ))];
    let mut add = |name: &str, caption: String, f: Figure, blocks: &mut Vec<Block>| {
        files.push(OutFile::new(format!("{dir}/{name}.png"), f.png.clone()));
        files.push(OutFile::new(
            format!("{dir}/{name}.svg"),
            f.svg.clone().into_bytes(),
        ));
        blocks.push(Block::Figure(ReportFigure::png(caption, &f)));
    };
    let f = trajectory_figure(
        w,
        h,
        &format!("{}: exact optimum {:.3}", o.name, o.optimum),
        &run.optimal,
    )?;
    add(
        "optimal_trajectory",
        "The exact optimal flight over the worst user's rate (bit/s/Hz) at each cell: the obstacle (no value), its shadow (the dark cells) and the users (white).".into(),
        f,
        &mut blocks,
    );
    if let Some(r) = run.protocol.first() {
        let f = trajectory_figure(
            w,
            h,
            &format!(
                "aru Q-learning, the authors' settings, seed 1: {:.3}",
                r.policy_expected_return
            ),
            &r.trajectory,
        )?;
        add(
            "protocol_trajectory",
            format!(
                "The greedy flight of aru's Q-learning with the authors' settings after {} episodes (seed 1).",
                o.learners[0].episodes
            ),
            f,
            &mut blocks,
        );
    }
    blocks.push(Block::Table(Table {
        caption: Some(
            "Greedy undiscounted return of each policy and the fraction of the exact optimum it reaches.".into(),
        ),
        header: vec![
            "policy".into(),
            "return".into(),
            "fraction of optimum".into(),
            "how".into(),
        ],
        rows: o
            .rows
            .iter()
            .map(|r| {
                vec![
                    r.what.clone(),
                    format!("{:.6}", r.return_),
                    format!("{:.6}", r.fraction_of_optimum),
                    r.note.clone(),
                ]
            })
            .collect(),
    }));
    let xs: Vec<f64> = o.budgets.iter().map(|b| b.0 as f64).collect();
    let ys: Vec<f64> = o.budgets.iter().map(|b| b.1).collect();
    let f = chart(
        &format!("{}: the exact optimum against the flight budget", o.name),
        "flight budget (moves)",
        "exact optimum (bit/s/Hz summed over moves)",
        vec![Series {
            name: "exact optimum".into(),
            xs,
            ys,
            band: None,
            dashed: false,
        }],
        vec![],
        false,
    )?;
    add(
        "optimum_vs_budget",
        "The exact optimum for every flight budget (backward induction over (cell, moves left))."
            .into(),
        f,
        &mut blocks,
    );
    let curve = |name: &str, runs: &[RunOutput]| -> Series {
        let r = &runs[0];
        Series {
            name: name.into(),
            xs: r.eval_curve.iter().map(|p| p.episode as f64).collect(),
            ys: r.eval_curve.iter().map(|p| p.expected_return).collect(),
            band: None,
            dashed: false,
        }
    };
    let mut series = Vec::new();
    if !run.protocol.is_empty() && !run.protocol[0].eval_curve.is_empty() {
        series.push(curve("the authors' settings (seed 1)", &run.protocol));
    }
    if !series.is_empty() {
        let f = chart(
            &format!("{}: greedy return during learning", o.name),
            "episode",
            "exact return of the greedy policy",
            series,
            vec![(o.optimum, format!("exact optimum {:.3}", o.optimum))],
            false,
        )?;
        add(
            "learning_protocol",
            "The exact return of the greedy policy of aru's Q-learning with the authors' settings during learning.".into(),
            f,
            &mut blocks,
        );
    }
    if !run.tuned.is_empty() && !run.tuned[0].eval_curve.is_empty() {
        let f = chart(
            &format!("{}: greedy return of the tuned learner", o.name),
            "episode",
            "exact return of the greedy policy",
            vec![curve("tuned (seed 1)", &run.tuned)],
            vec![(o.optimum, format!("exact optimum {:.3}", o.optimum))],
            false,
        )?;
        add(
            "learning_tuned",
            format!(
                "The tuned learner's greedy return ({}).",
                BAYERLEIN2018.tuned.1
            ),
            f,
            &mut blocks,
        );
    }
    let path: Vec<String> = o
        .optimal_path
        .iter()
        .map(|c| format!("({},{})", c[0], c[1]))
        .collect();
    blocks.push(Block::Paragraph(format!(
        "The optimal flight's cells [ix, iy] (y north): {}.",
        path.join(" ")
    )));
    files.push(OutFile::new(
        format!("{dir}/{}.json", o.name),
        json_bytes(o),
    ));
    let _ = f2;
    Ok((
        files,
        Section {
            title: format!("Published scenario: {}", o.name),
            blocks,
        },
    ))
}
