//! `aru train`: one method on one scenario, over one or several seeds, with every file a
//! researcher needs to check and reuse the run.

use crate::config::flag;
use crate::figures::{chart, series, trajectory_map};
use crate::output::{OutputSet, write_atomic, write_json};
use anyhow::{Context, Result};
use aru_config::{Builder, Valid};
use aru_experiment::method::method;
use aru_experiment::policy::{POLICY_FORMAT_VERSION, PolicyFile};
use aru_experiment::run::best_known;
use aru_experiment::stats::{Spread, smoothing, spread, tail_mean};
use aru_experiment::{RunOutput, Setup, Trajectory, run_seeds};
use aru_rl::learn::final_ratio;
use aru_uav::scenario::OptimumKind;
use aru_uav::scenario::Scenario;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// Arguments of `aru train`.
#[derive(Debug, clap::Args)]
pub struct TrainArgs {
    /// Scenario: grid (gridworld, 4 actions) or updown (MDP with actions up and down);
    /// sets rl.scenario.
    #[arg(long, value_name = "SCENARIO")]
    pub scenario: Option<String>,
    /// Method: q-learning, sarsa, expected-sarsa, double-q or mdp; sets rl.algo.
    #[arg(long, value_name = "ALGO")]
    pub algo: Option<String>,
    /// Episodes per run; sets rl.episodes.
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    pub episodes: Option<i64>,
    /// Seed of the first run; sets rl.seed.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub seed: Option<i64>,
    /// Independent runs (seeds S, S+1, ...), in parallel; sets rl.seeds.
    #[arg(long, value_name = "K", allow_hyphen_values = true)]
    pub seeds: Option<i64>,
    /// Output directory: absent, empty or an earlier aru output; its files are replaced
    /// together when the run has finished.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Replace --out even if it is not an aru output (everything in it is removed).
    #[arg(long)]
    pub force: bool,
}

/// A progress bar over `total` episodes on stderr, hidden when stderr is not a terminal.
pub fn progress(total: u64, what: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} episodes ({eta})")
    {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_message(what.to_string());
    pb
}

/// Per-run fields of `summary.json`.
#[derive(Debug, Serialize)]
pub struct RunSummary {
    pub seed: u64,
    pub steps_total: u64,
    pub wall_time_s: f64,
    pub final_avg_reward: f64,
    pub final_return: f64,
    pub final_ratio: f64,
    pub trajectory_return: f64,
    pub trajectory_steps: usize,
    pub reached_goal: bool,
    pub flight_length_m: f64,
    pub flight_time_s: f64,
    pub flight_energy_j: f64,
    pub policy_expected_return: f64,
    pub optimality_gap: f64,
    /// Eq. 9's ratio in the consistent form (AR of discounted returns), last W episodes.
    pub final_ratio_consistent: f64,
    /// Time until the policy existed, s (for `mdp`: the value iteration alone).
    pub policy_time_s: f64,
    /// The first greedy evaluation from which the greedy policy's expected return stays
    /// within 1% of the exact optimum (of its own final value if there is none); null if it
    /// never does or no evaluation ran (`rl.eval_every = 0`).
    pub convergence_episode: Option<usize>,
    /// The greedy evaluation at the end of learning (null if none ran).
    pub final_greedy_mean_return: Option<f64>,
}

/// `summary.json`.
#[derive(Debug, Serialize)]
struct Summary {
    scenario: &'static str,
    algo: &'static str,
    episodes: usize,
    seed: u64,
    seeds: usize,
    steps_total: u64,
    /// Environment steps per second of learning (over `learning_time_s`).
    steps_per_second: f64,
    /// Time spent learning, summed over runs, s.
    learning_time_s: f64,
    /// `episodes.csv` and the learning curve hold every k-th episode (and the last
    /// `rl.window`) when a run has more than 10^6 episodes; 1 otherwise.
    episode_records_every: usize,
    /// The whole command, from the checked configuration to the results (before the files), s.
    wall_time_s: f64,
    final_avg_reward: f64,
    final_ratio: f64,
    trajectory: Vec<[f64; 3]>,
    trajectory_return: f64,
    trajectory_steps: usize,
    shortest_steps: usize,
    reached_goal: bool,
    flight_length_m: f64,
    flight_time_s: f64,
    flight_energy_j: f64,
    reward_rule: &'static str,
    best_expected_return: f64,
    optimum_kind: OptimumKind,
    optimum_method: String,
    policy_expected_return: f64,
    optimality_gap: f64,
    /// What `optimality_gap` is measured against: `exact optimum` or `lower bound`.
    gap_against: &'static str,
    runs: Vec<RunSummary>,
    across_runs: Option<Across>,
}

#[derive(Debug, Serialize)]
struct Across {
    final_avg_reward: Spread,
    final_ratio: Spread,
    trajectory_return: Spread,
    optimality_gap: Spread,
    reached_goal_fraction: f64,
}

/// Summaries of a run.
pub fn run_summary(setup: &Setup, r: &RunOutput) -> RunSummary {
    let w = setup.learn.window;
    RunSummary {
        seed: r.seed,
        steps_total: r.steps_total,
        wall_time_s: r.wall_s,
        final_avg_reward: tail_mean(&r.episodes, w, |e| e.avg_reward),
        final_return: tail_mean(&r.episodes, w, |e| e.return_),
        final_ratio: final_ratio(&r.episodes, w),
        trajectory_return: r.trajectory.return_,
        trajectory_steps: r.trajectory.steps,
        reached_goal: r.trajectory.reached_goal,
        flight_length_m: r.trajectory.flight.length_m,
        flight_time_s: r.trajectory.flight.time_s,
        flight_energy_j: r.trajectory.flight.energy_j,
        policy_expected_return: r.policy_expected_return,
        optimality_gap: r.optimality_gap,
        final_ratio_consistent: tail_mean(&r.episodes, w, |e| e.ratio_consistent),
        policy_time_s: r.policy_time_s,
        convergence_episode: None,
        final_greedy_mean_return: r.eval_curve.last().map(|p| p.mean_return),
    }
}

/// `evaluations.csv`: the greedy evaluations of every run (flown mean return, share reaching
/// B, exact expected return).
pub fn evaluations_csv(runs: &[RunOutput]) -> String {
    let mut s = String::from("seed,episode,mean_return,reached,expected_return\n");
    for r in runs {
        for p in &r.eval_curve {
            let _ = writeln!(
                s,
                "{},{},{},{},{}",
                r.seed, p.episode, p.mean_return, p.reached, p.expected_return
            );
        }
    }
    s
}

/// Writes `episodes.csv` for every run to `path`, streamed line by line (a run of 10^8
/// episodes is gigabytes of text, never held in memory).
pub fn write_episodes_csv(path: &Path, runs: &[RunOutput]) -> Result<()> {
    use std::io::Write as _;
    let file =
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut w = std::io::BufWriter::with_capacity(1 << 16, file);
    let mut go = || -> std::io::Result<()> {
        w.write_all(
            b"seed,episode,return,steps,avg_reward,q0,running_ar,ratio,terminated,truncated,alpha,epsilon\n",
        )?;
        for r in runs {
            for e in &r.episodes {
                writeln!(
                    w,
                    "{},{},{},{},{},{},{},{},{},{},{},{}",
                    r.seed,
                    e.episode,
                    e.return_,
                    e.steps,
                    e.avg_reward,
                    e.q0,
                    e.running_ar,
                    e.ratio,
                    e.terminated,
                    e.truncated,
                    e.alpha,
                    e.epsilon
                )?;
            }
        }
        w.flush()
    };
    go().with_context(|| format!("cannot write {}", path.display()))
}

/// `trajectory.csv` of one trajectory.
pub fn trajectory_csv(t: &Trajectory) -> String {
    let mut s = String::from("step,state,x_m,y_m,h_m\n");
    for (i, (st, p)) in t.states.iter().zip(&t.points_m).enumerate() {
        let _ = writeln!(s, "{i},{st},{},{},{}", p[0], p[1], p[2]);
    }
    s
}

/// Runs `aru train`.
pub fn run(args: &TrainArgs, mut base: Builder) -> Result<()> {
    flag(
        &mut base,
        "--scenario",
        "rl.scenario",
        args.scenario.clone(),
    );
    flag(&mut base, "--algo", "rl.algo", args.algo.clone());
    flag(&mut base, "--episodes", "rl.episodes", args.episodes);
    flag(&mut base, "--seed", "rl.seed", args.seed);
    flag(&mut base, "--seeds", "rl.seeds", args.seeds);
    let valid = base.build()?;
    let t0 = std::time::Instant::now();
    let rl = &valid.spec().rl;
    crate::limits::enforce(
        "aru train",
        &aru_experiment::limits::learning(
            &valid,
            rl.scenario,
            rl.episodes as u64,
            rl.seeds as u64,
            rayon::current_num_threads() as u64,
        ),
        "use fewer --episodes or --seeds, or a smaller grid",
    )?;
    let set = OutputSet::begin(&args.out, "--out", "train", args.force)?;
    let rl = &valid.spec().rl;
    let setup = {
        let sp = spinner("building the scenario, its known model and exact optimum");
        let s = Setup::new(&valid, rl.scenario, rl.episodes)?;
        sp.finish_and_clear();
        s
    };
    let seeds = valid.train_seeds();
    let pb = progress((rl.episodes * rl.seeds) as u64, rl.algo.name());
    let runs = run_seeds(&setup, method(rl.algo).as_ref(), &seeds, &|| pb.inc(1))?;
    pb.finish_and_clear();
    write_outputs(set.dir(), &valid, &setup, &runs, t0)?;
    set.commit()
}

/// A spinner with a message on stderr for a step that may take seconds, hidden when stderr
/// is not a terminal.
pub fn spinner(what: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new_spinner();
    pb.set_message(what.to_string());
    pb.enable_steady_tick(std::time::Duration::from_millis(120));
    pb
}

/// Writes every file of a training run into `out` (the staging directory of its output set);
/// `started` is when the command started, for `wall_time_s`.
pub fn write_outputs(
    out: &Path,
    valid: &Valid,
    setup: &Setup,
    runs: &[RunOutput],
    started: std::time::Instant,
) -> Result<()> {
    let Some(first) = runs.first() else {
        return Err(anyhow::anyhow!("no run to write"));
    };
    let rl = &valid.spec().rl;
    let every = aru_experiment::method::record_every(rl.episodes);
    if every > 1 {
        eprintln!(
            "note: {} episodes per run: episodes.csv and the learning curve keep every {every}th episode and the last {} (rl.window), at most {} records per run; the tail statistics are exact",
            rl.episodes,
            rl.window,
            aru_experiment::method::MAX_RECORDS_PER_RUN
        );
    }
    let optimum = best_known(setup, &runs.iter().collect::<Vec<_>>());
    let mut per_run: Vec<RunSummary> = runs.iter().map(|r| run_summary(setup, r)).collect();
    let target = (optimum.kind == OptimumKind::Exact).then_some(optimum.value);
    for (r, o) in per_run.iter_mut().zip(runs) {
        r.optimality_gap = optimum.value - r.policy_expected_return;
        let curve: Vec<(usize, f64)> = o
            .eval_curve
            .iter()
            .map(|p| (p.episode, p.expected_return))
            .collect();
        r.convergence_episode = aru_experiment::stats::convergence(&curve, target);
    }
    let steps_total: u64 = runs.iter().map(|r| r.steps_total).sum();
    // Learning time (all runs, summed) for the rate; the whole command's time for wall_time_s.
    let wall: f64 = runs.iter().map(|r| r.wall_s).sum();
    let col = |f: &dyn Fn(&RunSummary) -> f64| per_run.iter().map(f).collect::<Vec<f64>>();
    let across = (runs.len() > 1).then(|| Across {
        final_avg_reward: spread(&col(&|r| r.final_avg_reward)),
        final_ratio: spread(&col(&|r| r.final_ratio)),
        trajectory_return: spread(&col(&|r| r.trajectory_return)),
        optimality_gap: spread(&col(&|r| r.optimality_gap)),
        reached_goal_fraction: per_run.iter().filter(|r| r.reached_goal).count() as f64
            / per_run.len() as f64,
    });
    let f = &per_run[0];
    let summary = Summary {
        scenario: rl.scenario.name(),
        algo: rl.algo.name(),
        episodes: rl.episodes,
        seed: rl.seed,
        seeds: rl.seeds,
        steps_total,
        steps_per_second: if wall > 0.0 {
            steps_total as f64 / wall
        } else {
            0.0
        },
        learning_time_s: wall,
        episode_records_every: aru_experiment::method::record_every(rl.episodes),
        wall_time_s: started.elapsed().as_secs_f64(),
        final_avg_reward: f.final_avg_reward,
        final_ratio: f.final_ratio,
        trajectory: first.trajectory.points_m.clone(),
        trajectory_return: f.trajectory_return,
        trajectory_steps: f.trajectory_steps,
        shortest_steps: setup.world.shortest_steps(),
        reached_goal: f.reached_goal,
        flight_length_m: f.flight_length_m,
        flight_time_s: f.flight_time_s,
        flight_energy_j: f.flight_energy_j,
        reward_rule: setup.world.rule().name(),
        best_expected_return: optimum.value,
        optimum_kind: optimum.kind,
        optimum_method: optimum.method.clone(),
        policy_expected_return: f.policy_expected_return,
        optimality_gap: f.optimality_gap,
        gap_against: match optimum.kind {
            OptimumKind::Exact => "exact optimum",
            OptimumKind::LowerBound => "lower bound",
            OptimumKind::Unknown => "nothing (no optimum computed)",
        },
        runs: per_run,
        across_runs: across,
    };
    write_episodes_csv(&out.join("episodes.csv"), runs)?;
    write_atomic(
        &out.join("evaluations.csv"),
        evaluations_csv(runs).as_bytes(),
    )?;
    write_atomic(
        &out.join("trajectory.csv"),
        trajectory_csv(&first.trajectory).as_bytes(),
    )?;
    write_json(
        &out.join("q_table.json"),
        &PolicyFile {
            format_version: POLICY_FORMAT_VERSION,
            scenario: rl.scenario,
            algo: rl.algo,
            seed: first.seed,
            episodes: rl.episodes,
            config: Some(valid.flat()),
            config_hash: Some(valid.hash()),
            policy: first.policy.saved(),
        },
    )?;
    write_atomic(&out.join("config.toml"), valid.to_toml().as_bytes())?;

    let recs: Vec<&[aru_rl::EpisodeRecord]> = runs.iter().map(|r| r.episodes.as_slice()).collect();
    // Over the records kept (every k-th episode on long runs).
    let sm = smoothing(first.episodes.len());
    let name = rl.algo.name();
    let title = format!(
        "{name} on {}: average reward per episode",
        rl.scenario.name()
    );
    let fig = chart(
        &title,
        "episode",
        &format!("average reward G / steps (moving average {sm})"),
        vec![series(
            &if runs.len() > 1 {
                format!("{name}, mean of {} runs (95% band)", runs.len())
            } else {
                name.to_string()
            },
            &recs,
            |e| e.avg_reward,
            sm,
            false,
        )],
        vec![],
        false,
    )?;
    write_atomic(&out.join("learning_curve.png"), &fig.png)?;
    write_atomic(&out.join("learning_curve.svg"), fig.svg.as_bytes())?;
    let altitude = first
        .trajectory
        .points_m
        .first()
        .map(|p| p[2])
        .unwrap_or(valid.spec().uav.altitude_m);
    let t = format!(
        "{name}: greedy trajectory, {} steps",
        first.trajectory.steps
    );
    let goal = setup.world.goal_centre_m();
    let fig = trajectory_map(
        setup.world.scene(),
        valid.spec().grid.metric,
        altitude,
        &t,
        &first.trajectory,
        [goal[0], goal[1]],
    )?;
    write_atomic(&out.join("trajectory.png"), &fig.png)?;
    write_atomic(&out.join("trajectory.svg"), fig.svg.as_bytes())?;
    write_json(&out.join("summary.json"), &summary)?;
    Ok(())
}
