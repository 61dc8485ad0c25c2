//! `aru reproduce`'s study as data: the paper's experiments as sweeps over a base
//! configuration (both reward forms, the discount-factor candidates, the grid sizes, the
//! paper-literal normalisation, scenario 2), run in one parallel pass, then reduced to the
//! tables and the claims' verdicts. Claims look methods up by name. The caller draws the
//! figures and writes the report from [`StudyRuns`] and [`Results`].

use crate::check::Valid;
use crate::error::ExperimentError;
use crate::link::serde_name;
use crate::load::{Builder, Origin};
use crate::map::sample;
use crate::run::{RunOutput, Setup};
use crate::scene::build_scene;
use crate::spec::{MethodKind, Spec};
use crate::stats::{Spread, convergence, spread, tail_mean};
use crate::sweep::{Plan, Sweep, SweepAxis};
use aru_radio::EnvironmentName;
use aru_rl::learn::final_ratio;
use aru_uav::convexity::{Grid, Witness, find_witness};
use aru_uav::scenario::Scenario;
use aru_uav::scene::Metric;
use serde::Serialize;
use toml::Value;

/// The methods of the paper's study, in the order of its tables.
pub const METHODS: [MethodKind; 3] = [MethodKind::QLearning, MethodKind::Sarsa, MethodKind::Mdp];
/// The reward forms of Fig. 5.
pub const FORMS: [&str; 2] = ["sigmoid", "inverse-sigmoid"];

/// A verdict on a claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Both parts of the claim held.
    Held,
    /// Neither held.
    DidNotHold,
    /// One part held.
    Mixed,
}

impl Verdict {
    /// The words of `results.json`.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Held => "held",
            Verdict::DidNotHold => "did not hold",
            Verdict::Mixed => "mixed",
        }
    }
}

/// A claim with its verdict and evidence: `(id, claim, verdict, evidence)`.
pub type ClaimVerdict = (&'static str, String, Verdict, String);

/// Results of one (variant, method) over its seeds.
#[derive(Debug, Clone, Serialize)]
pub struct MethodStats {
    pub method: &'static str,
    pub seeds: usize,
    pub final_avg_reward: Spread,
    pub final_return: Spread,
    pub final_ratio: Spread,
    /// Mean over seeds of the first episode with ratio <= Delta (seeds that never do count
    /// as the number of episodes); and how many seeds got there.
    pub first_episode_ratio_le_delta: f64,
    pub seeds_reaching_delta: usize,
    /// Std over episodes of the per-episode average reward (mean over seeds).
    pub avg_reward_std_over_episodes: f64,
    pub trajectory_return: Spread,
    pub trajectory_steps: Spread,
    pub shortest_steps: usize,
    pub shortest_path_fraction: f64,
    pub reached_goal_fraction: f64,
    pub flight_time_s: Spread,
    pub flight_energy_j: Spread,
    pub best_expected_return: f64,
    pub policy_expected_return: Spread,
    pub optimality_gap: Spread,
    pub episodes_to_converge: Spread,
    pub steps_to_converge: Spread,
    pub wall_time_s: Spread,
}

#[derive(Debug, Serialize)]
pub struct GammaRow {
    pub gamma: f64,
    pub final_ratio: Vec<f64>,
    pub qualifies: Vec<bool>,
}

#[derive(Debug, Serialize)]
pub struct GammaTable {
    pub methods: Vec<&'static str>,
    pub delta: f64,
    pub window: usize,
    pub rows: Vec<GammaRow>,
    pub selected: Vec<Option<f64>>,
}

#[derive(Debug, Serialize)]
pub struct SizeRow {
    pub cells_per_side: usize,
    pub cell_m: f64,
    pub methods: Vec<MethodStats>,
}

#[derive(Debug, Serialize)]
pub struct ClaimOut {
    pub id: &'static str,
    pub claim: String,
    pub verdict: &'static str,
    pub evidence: String,
}

#[derive(Debug, Serialize)]
pub struct LiteralRow {
    pub reward: &'static str,
    pub normalisation: &'static str,
    pub min_expected_reward: f64,
    pub max_expected_reward: f64,
    pub spread: f64,
    pub methods: Vec<MethodStats>,
}

#[derive(Debug, Serialize)]
pub struct Nonconvexity {
    pub metric: &'static str,
    pub altitude_m: f64,
    pub resolution_m: f64,
    pub nonconvex: bool,
    pub witness: Option<Witness>,
    pub violation: Option<f64>,
}

#[derive(Debug, Serialize)]
pub struct TableIRow {
    pub parameter: &'static str,
    pub value: String,
    pub key: &'static str,
}

#[derive(Debug, Serialize)]
pub struct Timing {
    pub total_s: f64,
    pub runs: usize,
    pub threads: usize,
}

#[derive(Debug, Serialize)]
pub struct Results {
    pub quick: bool,
    pub episodes: usize,
    pub seeds: Vec<u64>,
    pub delta: f64,
    pub table_i: Vec<TableIRow>,
    pub main: Vec<(String, Vec<MethodStats>)>,
    pub gamma_selection: GammaTable,
    pub grid_size_study: Vec<SizeRow>,
    pub paper_literal: Vec<LiteralRow>,
    pub updown: Vec<MethodStats>,
    pub nonconvexity: Nonconvexity,
    pub claims: Vec<ClaimOut>,
    pub timing: Timing,
}

/// The statistics of `method`'s runs on one setup.
pub fn stats(setup: &Setup, method: MethodKind, runs: &[&RunOutput], delta: f64) -> MethodStats {
    let w = setup.learn.window;
    let col =
        |f: &dyn Fn(&RunOutput) -> f64| spread(&runs.iter().map(|r| f(r)).collect::<Vec<_>>());
    let firsts: Vec<Option<usize>> = runs
        .iter()
        .map(|r| r.episodes.iter().position(|e| e.ratio <= delta))
        .collect();
    let n = setup.learn.episodes;
    let shortest = Scenario::shortest_steps(&setup.world);
    let conv: Vec<(f64, f64)> = runs.iter().map(|r| convergence(&r.episodes)).collect();
    let std_over = |r: &RunOutput| {
        let xs: Vec<f64> = r.episodes.iter().map(|e| e.avg_reward).collect();
        let m = xs.iter().sum::<f64>() / xs.len().max(1) as f64;
        (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / xs.len().max(1) as f64).sqrt()
    };
    let k = runs.len().max(1) as f64;
    MethodStats {
        method: method.name(),
        seeds: runs.len(),
        final_avg_reward: col(&|r| tail_mean(&r.episodes, w, |e| e.avg_reward)),
        final_return: col(&|r| tail_mean(&r.episodes, w, |e| e.return_)),
        final_ratio: col(&|r| final_ratio(&r.episodes, w)),
        first_episode_ratio_le_delta: firsts.iter().map(|f| f.unwrap_or(n) as f64).sum::<f64>() / k,
        seeds_reaching_delta: firsts.iter().filter(|f| f.is_some()).count(),
        avg_reward_std_over_episodes: runs.iter().map(|r| std_over(r)).sum::<f64>() / k,
        trajectory_return: col(&|r| r.trajectory.return_),
        trajectory_steps: col(&|r| r.trajectory.steps as f64),
        shortest_steps: shortest,
        shortest_path_fraction: runs
            .iter()
            .filter(|r| r.trajectory.reached_goal && r.trajectory.steps == shortest)
            .count() as f64
            / k,
        reached_goal_fraction: runs.iter().filter(|r| r.trajectory.reached_goal).count() as f64 / k,
        flight_time_s: col(&|r| r.trajectory.flight.time_s),
        flight_energy_j: col(&|r| r.trajectory.flight.energy_j),
        best_expected_return: setup.optimum.value,
        policy_expected_return: col(&|r| r.policy_expected_return),
        optimality_gap: col(&|r| r.optimality_gap),
        episodes_to_converge: spread(&conv.iter().map(|c| c.0).collect::<Vec<_>>()),
        steps_to_converge: spread(&conv.iter().map(|c| c.1).collect::<Vec<_>>()),
        wall_time_s: col(&|r| r.wall_s),
    }
}

fn verdict_of(a: bool, b: bool) -> Verdict {
    match (a, b) {
        (true, true) => Verdict::Held,
        (false, false) => Verdict::DidNotHold,
        _ => Verdict::Mixed,
    }
}

/// Three decimals, `n/a` if not finite.
pub fn f3(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.3}")
    } else {
        "n/a".into()
    }
}

/// `mean ± ci95` (the mean alone when the half-width is 0).
pub fn pm(s: &Spread) -> String {
    if s.ci95 > 0.0 {
        format!("{} ± {}", f3(s.mean), f3(s.ci95))
    } else {
        f3(s.mean)
    }
}

/// Table I of the paper as used by a configuration.
pub fn table_i(c: &Spec) -> Vec<TableIRow> {
    let r = |parameter, value: String, key| TableIRow {
        parameter,
        value,
        key,
    };
    let env = if c.radio.access_environment == EnvironmentName::Custom {
        format!("custom a = {}, b = {}", c.radio.custom.a, c.radio.custom.b)
    } else {
        c.radio.access_environment.name().to_string()
    };
    vec![
        r(
            "mu (a), psi (b), eta_LoS, eta_NLoS",
            format!("{env} environment"),
            "radio.access_environment",
        ),
        r("f_c", format!("{} GHz", c.radio.fc_hz / 1e9), "radio.fc_hz"),
        r("alpha", format!("{}", c.rl.alpha), "rl.alpha"),
        r("gamma", format!("{}", c.rl.gamma), "rl.gamma"),
        r("Delta", format!("{}", c.rl.delta), "rl.delta"),
        r("epsilon-greedy", format!("{}", c.rl.epsilon), "rl.epsilon"),
        r("x", format!("[0, {}] m", c.area.x_m), "area.x_m"),
        r("y", format!("[0, {}] m", c.area.y_m), "area.y_m"),
        r(
            "h",
            format!(
                "[{}, {}] m, flown at {} m",
                c.uav.min_altitude_m, c.uav.max_altitude_m, c.uav.altitude_m
            ),
            "uav.altitude_m",
        ),
        r("n_t UE", format!("{}", c.nodes.antennas), "nodes.antennas"),
        r(
            "n_r UAV",
            format!("{}", c.uav.rx_antennas),
            "uav.rx_antennas",
        ),
        r(
            "n_t UAV",
            format!("{}", c.uav.tx_antennas),
            "uav.tx_antennas",
        ),
        r(
            "n_r CU",
            format!(
                "{} ({} x {})",
                c.towers.array_rows * c.towers.array_cols,
                c.towers.array_rows,
                c.towers.array_cols
            ),
            "towers.array_rows",
        ),
        r(
            "sub-region",
            format!("{} x {} m", c.area.subregion_x_m, c.area.subregion_y_m),
            "area.subregion_x_m",
        ),
        r(
            "UAV speed V",
            format!("{} m/s", c.uav.speed_mps),
            "uav.speed_mps",
        ),
        r(
            "bandwidth, noise figure",
            format!(
                "{} MHz, {} dB",
                c.radio.bandwidth_hz / 1e6,
                c.radio.noise_figure_db
            ),
            "radio.bandwidth_hz",
        ),
        r(
            "powers: node, UAV",
            format!("{} dBm, {} dBm", c.nodes.tx_power_dbm, c.uav.tx_power_dbm),
            "nodes.tx_power_dbm",
        ),
        r(
            "reward",
            format!(
                "{} of {} ({})",
                c.grid.reward.name(),
                c.grid.metric.name(),
                serde_name(&c.grid.normalisation)
            ),
            "grid.reward",
        ),
    ]
}

fn by(stats: &[MethodStats], m: MethodKind) -> Option<&MethodStats> {
    stats.iter().find(|s| s.method == m.name())
}

/// The paper's claims, tested on the study's tables (docs/model.md §10).
pub fn claims(
    size_rows: &[SizeRow],
    main: &[(String, Vec<MethodStats>)],
    literal: &[LiteralRow],
    seeds: &[u64],
    episodes: usize,
    delta: f64,
) -> Vec<ClaimVerdict> {
    let mut claims = Vec::new();
    if let (Some(small), Some(large)) = (size_rows.first(), size_rows.last()) {
        let sm_ = &small.methods;
        let (Some(sq), Some(ss), Some(smd)) = (
            by(sm_, MethodKind::QLearning),
            by(sm_, MethodKind::Sarsa),
            by(sm_, MethodKind::Mdp),
        ) else {
            return claims;
        };
        let better = smd.policy_expected_return.mean
            >= sq
                .policy_expected_return
                .mean
                .max(ss.policy_expected_return.mean)
                - 1e-9;
        let faster = smd.wall_time_s.mean < sq.wall_time_s.mean.min(ss.wall_time_s.mean);
        claims.push((
            "mdp-small",
            "MDP does better on small grids and in less time.".to_string(),
            verdict_of(better, faster),
            format!(
                "On the {0} x {0} grid, the expected return of the greedy policy (known model) is {1} for MDP, {2} for Q-learning, {3} for SARSA; mean wall time per run {4} ms (MDP), {5} ms (Q-learning), {6} ms (SARSA).",
                small.cells_per_side,
                pm(&smd.policy_expected_return),
                pm(&sq.policy_expected_return),
                pm(&ss.policy_expected_return),
                f3(1e3 * smd.wall_time_s.mean),
                f3(1e3 * sq.wall_time_s.mean),
                f3(1e3 * ss.wall_time_s.mean)
            ),
        ));
        let lm = &large.methods;
        let (Some(lq), Some(ls), Some(lmd)) = (
            by(lm, MethodKind::QLearning),
            by(lm, MethodKind::Sarsa),
            by(lm, MethodKind::Mdp),
        ) else {
            return claims;
        };
        let sarsa_best = ls.policy_expected_return.mean
            >= lq
                .policy_expected_return
                .mean
                .max(lmd.policy_expected_return.mean)
                - 1e-9;
        let longer = ls.flight_time_s.mean > lmd.flight_time_s.mean;
        claims.push((
            "sarsa-large",
            "SARSA does better on larger grids at the cost of longer flights.".to_string(),
            verdict_of(sarsa_best, longer),
            format!(
                "On the {0} x {0} grid, expected return {1} (SARSA), {2} (Q-learning), {3} (MDP); flight time {4} s (SARSA), {5} s (Q-learning), {6} s (MDP).",
                large.cells_per_side,
                pm(&ls.policy_expected_return),
                pm(&lq.policy_expected_return),
                pm(&lmd.policy_expected_return),
                f3(ls.flight_time_s.mean),
                f3(lq.flight_time_s.mean),
                f3(lmd.flight_time_s.mean)
            ),
        ));
        let all: Vec<(usize, &MethodStats)> = size_rows
            .iter()
            .flat_map(|r| r.methods.iter().map(move |m| (r.cells_per_side, m)))
            .collect();
        let total = all.len() as f64;
        let short: f64 = all
            .iter()
            .map(|(_, m)| m.shortest_path_fraction)
            .sum::<f64>()
            / total.max(1.0);
        let verdict = if short >= 1.0 - 1e-12 {
            Verdict::Held
        } else if short <= 1e-12 {
            Verdict::DidNotHold
        } else {
            Verdict::Mixed
        };
        let detail: Vec<String> = all
            .iter()
            .map(|(n, m)| {
                format!(
                    "{n}x{n} {} {:.0}%",
                    m.method,
                    100.0 * m.shortest_path_fraction
                )
            })
            .collect();
        claims.push((
            "shortest-path",
            "The learned trajectory is the shortest path from A to B.".to_string(),
            verdict,
            format!("{:.0}% of the greedy trajectories (all sizes, methods and seeds) reach B in the minimum number of steps: {}.", 100.0 * short, detail.join(", ")),
        ));
    }
    let Some(ms) = main.first().map(|m| &m.1) else {
        return claims;
    };
    let (Some(mq), Some(mss), Some(mmd)) = (
        by(ms, MethodKind::QLearning),
        by(ms, MethodKind::Sarsa),
        by(ms, MethodKind::Mdp),
    ) else {
        return claims;
    };
    let mdp_first = mmd.first_episode_ratio_le_delta
        <= mq
            .first_episode_ratio_le_delta
            .min(mss.first_episode_ratio_le_delta);
    let sarsa_last = mss.first_episode_ratio_le_delta
        >= mq
            .first_episode_ratio_le_delta
            .max(mmd.first_episode_ratio_le_delta);
    claims.push((
        "delta-first",
        format!("MDP reaches the ratio <= Delta = {delta} sooner; SARSA is the slowest (Fig. 6)."),
        verdict_of(mdp_first, sarsa_last),
        format!(
            "First episode with ratio <= Delta (mean over seeds; seeds that never get there count as {episodes}): MDP {}, Q-learning {}, SARSA {} (seeds reaching it: {}, {}, {} of {}).",
            f3(mmd.first_episode_ratio_le_delta),
            f3(mq.first_episode_ratio_le_delta),
            f3(mss.first_episode_ratio_le_delta),
            mmd.seeds_reaching_delta,
            mq.seeds_reaching_delta,
            mss.seeds_reaching_delta,
            seeds.len()
        ),
    ));
    let mdp_flat = mmd.avg_reward_std_over_episodes
        < mq.avg_reward_std_over_episodes
            .min(mss.avg_reward_std_over_episodes);
    claims.push((
        "mdp-constant",
        "MDP's average reward per episode is almost constant (Fig. 5).".to_string(),
        if mdp_flat { Verdict::Held } else { Verdict::DidNotHold },
        format!(
            "Standard deviation over episodes of the average reward per episode (sigmoid reward): MDP {}, Q-learning {}, SARSA {}.",
            f3(mmd.avg_reward_std_over_episodes),
            f3(mq.avg_reward_std_over_episodes),
            f3(mss.avg_reward_std_over_episodes)
        ),
    ));
    if let Some(l) = literal.first() {
        claims.push((
            "literal-sigmoid",
            "Paper-literal reward: the sigmoid of the path loss in dB is 1.0 in every cell, so it carries no information.".to_string(),
            if l.spread < 1e-12 && (l.max_expected_reward - 1.0).abs() < 1e-12 { Verdict::Held } else { Verdict::DidNotHold },
            format!(
                "With normalisation none, the expected sigmoid reward per cell ranges over [{:.17}, {:.17}] (spread {:e}).",
                l.min_expected_reward, l.max_expected_reward, l.spread
            ),
        ));
    }
    claims
}

/// One part of the study: a sweep whose last axis is the method.
pub struct StudyPart {
    /// The part's name (`main`, `gamma`, `size`, `literal`, `updown`).
    pub name: &'static str,
    /// Its checked points and shared setups.
    pub plan: Plan,
    /// Its runs' outputs once run, in the plan's order.
    pub outputs: Vec<RunOutput>,
}

impl StudyPart {
    fn point(&self, variant: usize, method: MethodKind) -> Option<usize> {
        METHODS
            .iter()
            .position(|m| *m == method)
            .map(|mi| variant * METHODS.len() + mi)
    }

    /// The runs of `method` at the part's `variant` (its first axis' step), in seed order.
    pub fn runs(&self, variant: usize, method: MethodKind) -> Vec<&RunOutput> {
        let Some(p) = self.point(variant, method) else {
            return Vec::new();
        };
        self.plan
            .runs
            .iter()
            .zip(&self.outputs)
            .filter(|((q, _), _)| *q == p)
            .map(|(_, o)| o)
            .collect()
    }

    /// The setup of the part's `variant`.
    pub fn setup(&self, variant: usize) -> &Setup {
        self.plan.setup(variant * METHODS.len())
    }

    /// The statistics of every method at `variant`.
    pub fn stats(&self, variant: usize, delta: f64) -> Vec<MethodStats> {
        METHODS
            .iter()
            .map(|&m| stats(self.setup(variant), m, &self.runs(variant, m), delta))
            .collect()
    }
}

/// The whole study.
pub struct Study {
    /// `--quick`.
    pub quick: bool,
    /// Episodes per run.
    pub episodes: usize,
    /// Seeds of every method and variant.
    pub seeds: Vec<u64>,
    /// The base configuration.
    pub base: Valid,
    /// The grid sizes of the size part.
    pub sizes: Vec<usize>,
    /// The parts.
    pub parts: Vec<StudyPart>,
    started: std::time::Instant,
}

fn int(v: usize) -> Value {
    Value::Integer(v as i64)
}

fn string(s: &str) -> Value {
    Value::String(s.into())
}

/// Plans the study over `base` (the defaults with the user's `--config` and `--set`): every
/// point of every part built and checked, nothing run yet.
pub fn plan_study(base: &Builder, quick: bool) -> Result<Study, ExperimentError> {
    let started = std::time::Instant::now();
    let valid = base.build()?;
    let s = valid.spec();
    let rp = &s.reproduce;
    let (episodes, nseeds, sizes) = if quick {
        (
            rp.quick_episodes,
            rp.quick_seeds,
            rp.quick_grid_sizes.clone(),
        )
    } else {
        (rp.episodes, rp.seeds, rp.grid_sizes.clone())
    };
    let seeds: Vec<u64> = (0..nseeds as u64).map(|k| s.rl.seed + k).collect();
    let mut b = base.clone();
    let key = if quick {
        "reproduce.quick_episodes"
    } else {
        "reproduce.episodes"
    };
    b.set("rl.episodes", int(episodes), Origin::other(key));
    b.set(
        "rl.scenario",
        string("grid"),
        Origin::other("aru reproduce"),
    );
    let methods = SweepAxis::one("rl.algo", METHODS.iter().map(|m| string(m.name())));
    let part = |name: &'static str, axis: SweepAxis| -> Result<StudyPart, ExperimentError> {
        let sweep = Sweep {
            axes: vec![axis, methods.clone()],
            seeds: seeds.clone(),
        };
        Ok(StudyPart {
            name,
            plan: Plan::new(&b, &sweep, &format!("reproduce study ({name})"))?,
            outputs: Vec::new(),
        })
    };
    let zipped = |keys: &[&str], rows: Vec<Vec<Value>>| SweepAxis {
        keys: keys.iter().map(|k| k.to_string()).collect(),
        values: rows,
    };
    let parts = vec![
        part(
            "main",
            SweepAxis::one("grid.reward", FORMS.iter().map(|f| string(f))),
        )?,
        part(
            "gamma",
            SweepAxis::one(
                "rl.gamma",
                s.rl.gamma_candidates.iter().map(|&g| Value::Float(g)),
            ),
        )?,
        part(
            "size",
            zipped(
                &["grid.cells_x", "grid.cells_y", "grid.start", "grid.goal"],
                sizes
                    .iter()
                    .map(|&n| {
                        let cell = |a: i64, b: i64| {
                            Value::Array(vec![Value::Integer(a), Value::Integer(b)])
                        };
                        vec![int(n), int(n), cell(0, 0), cell(-1, -1)]
                    })
                    .collect(),
            ),
        )?,
        part(
            "literal",
            zipped(
                &["grid.reward", "grid.normalisation"],
                FORMS
                    .iter()
                    .map(|f| vec![string(f), string("none")])
                    .collect(),
            ),
        )?,
        part("updown", SweepAxis::one("rl.scenario", [string("updown")]))?,
    ];
    Ok(Study {
        quick,
        episodes,
        seeds,
        base: valid,
        sizes,
        parts,
        started,
    })
}

/// The non-convexity of the objective over the base scene.
pub struct Objective {
    /// The scene.
    pub scene: aru_uav::scene::Scene,
    /// The objective sampled over the area.
    pub sampled: crate::map::Sampled,
    /// What results.json reports.
    pub nonconvexity: Nonconvexity,
}

impl Study {
    /// Episodes of every run together.
    pub fn total_episodes(&self) -> u64 {
        self.parts.iter().map(|p| p.plan.total_episodes()).sum()
    }

    /// Runs every part's runs in one parallel pass.
    pub fn run(&mut self, tick: &(dyn Fn() + Sync)) -> Result<(), ExperimentError> {
        use rayon::prelude::*;
        let jobs: Vec<(usize, usize)> = self
            .parts
            .iter()
            .enumerate()
            .flat_map(|(pi, p)| (0..p.plan.runs.len()).map(move |ri| (pi, ri)))
            .collect();
        let parts = &self.parts;
        let mut outs: Vec<RunOutput> = jobs
            .par_iter()
            .map(|&(pi, ri)| {
                let plan = &parts[pi].plan;
                let (point, seed) = plan.runs[ri];
                crate::run::run_one(
                    plan.setup(point),
                    crate::method::method(plan.method(point)).as_ref(),
                    seed,
                    tick,
                )
            })
            .collect::<Result<_, _>>()?;
        for (pi, part) in self.parts.iter_mut().enumerate().rev() {
            let n = jobs.iter().filter(|(p, _)| *p == pi).count();
            part.outputs = outs.split_off(outs.len() - n);
        }
        Ok(())
    }

    /// A part by name.
    pub fn part(&self, name: &str) -> Option<&StudyPart> {
        self.parts.iter().find(|p| p.name == name)
    }

    /// The objective over the base scene, with its non-convexity witness.
    pub fn objective(&self) -> Result<Objective, ExperimentError> {
        let base = self.base.spec();
        let scene = build_scene(&self.base)?;
        let res_m = (base.area.x_m.min(base.area.y_m) / 80.0).max(1.0);
        let sampled = sample(&scene, Metric::Objective, base.uav.altitude_m, res_m);
        let witness = find_witness(
            &Grid {
                xs: &sampled.xs,
                ys: &sampled.ys,
                values: &sampled.values,
            },
            1e-9,
        );
        Ok(Objective {
            scene,
            nonconvexity: Nonconvexity {
                metric: "objective",
                altitude_m: base.uav.altitude_m,
                resolution_m: res_m,
                nonconvex: witness.is_some(),
                violation: witness.as_ref().map(Witness::violation),
                witness,
            },
            sampled,
        })
    }

    /// The tables and the claims.
    pub fn analyse(&self, nonconvexity: Nonconvexity) -> (Results, Vec<ClaimVerdict>) {
        let base = self.base.spec();
        let delta = base.rl.delta;
        let empty = |name| StudyPart {
            name,
            plan: Plan {
                configs: Vec::new(),
                setup_of: Vec::new(),
                setups: Vec::new(),
                runs: Vec::new(),
            },
            outputs: Vec::new(),
        };
        let (e_main, e_gamma, e_size, e_lit, e_ud) = (
            empty("main"),
            empty("gamma"),
            empty("size"),
            empty("literal"),
            empty("updown"),
        );
        let main_p = self.part("main").unwrap_or(&e_main);
        let gamma_p = self.part("gamma").unwrap_or(&e_gamma);
        let size_p = self.part("size").unwrap_or(&e_size);
        let lit_p = self.part("literal").unwrap_or(&e_lit);
        let ud_p = self.part("updown").unwrap_or(&e_ud);

        // Gamma selection.
        let mut rows = Vec::new();
        let mut per_method_best: Vec<Option<(f64, f64)>> = vec![None; METHODS.len()];
        for (vi, &g) in base.rl.gamma_candidates.iter().enumerate() {
            let w = gamma_p.setup(vi).learn.window;
            let mut ratios = Vec::new();
            let mut q = Vec::new();
            for (mi, &m) in METHODS.iter().enumerate() {
                let rs = gamma_p.runs(vi, m);
                let fr = rs.iter().map(|r| final_ratio(&r.episodes, w)).sum::<f64>()
                    / rs.len().max(1) as f64;
                let ok = fr <= delta;
                if ok && per_method_best[mi].is_none_or(|(_, b)| fr < b) {
                    per_method_best[mi] = Some((g, fr));
                }
                ratios.push(fr);
                q.push(ok);
            }
            rows.push(GammaRow {
                gamma: g,
                final_ratio: ratios,
                qualifies: q,
            });
        }
        let gamma_table = GammaTable {
            methods: METHODS.iter().map(|m| m.name()).collect(),
            delta,
            window: base.rl.window,
            rows,
            selected: per_method_best.iter().map(|b| b.map(|(g, _)| g)).collect(),
        };
        let size_rows: Vec<SizeRow> = self
            .sizes
            .iter()
            .enumerate()
            .map(|(vi, &n)| SizeRow {
                cells_per_side: n,
                cell_m: base.area.x_m / n as f64,
                methods: size_p.stats(vi, delta),
            })
            .collect();
        let literal: Vec<LiteralRow> = FORMS
            .iter()
            .enumerate()
            .map(|(vi, &form)| {
                let er = lit_p.setup(vi).world.expected_reward();
                let (lo, hi) = er
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                        (a.min(x), b.max(x))
                    });
                LiteralRow {
                    reward: form,
                    normalisation: "none",
                    min_expected_reward: lo,
                    max_expected_reward: hi,
                    spread: hi - lo,
                    methods: lit_p.stats(vi, delta),
                }
            })
            .collect();
        let main: Vec<(String, Vec<MethodStats>)> = FORMS
            .iter()
            .enumerate()
            .map(|(vi, f)| (f.to_string(), main_p.stats(vi, delta)))
            .collect();
        let updown = ud_p.stats(0, delta);
        let claims = claims(
            &size_rows,
            &main,
            &literal,
            &self.seeds,
            self.episodes,
            delta,
        );
        let claims_out = claims
            .iter()
            .map(|(id, c, v, e)| ClaimOut {
                id,
                claim: c.clone(),
                verdict: v.name(),
                evidence: e.clone(),
            })
            .collect();
        let runs = self.parts.iter().map(|p| p.outputs.len()).sum();
        let results = Results {
            quick: self.quick,
            episodes: self.episodes,
            seeds: self.seeds.clone(),
            delta,
            table_i: table_i(base),
            main,
            gamma_selection: gamma_table,
            grid_size_study: size_rows,
            paper_literal: literal,
            updown,
            nonconvexity,
            claims: claims_out,
            timing: Timing {
                total_s: self.started.elapsed().as_secs_f64(),
                runs,
                threads: rayon::current_num_threads(),
            },
        };
        (results, claims)
    }
}
