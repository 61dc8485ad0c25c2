//! `aru train`: one method on one scenario, over one or several seeds, with every file a
//! researcher needs to check and reuse the run.

use crate::output::{OutputSet, write_atomic, write_json};
use anyhow::{Context, Result};
use aru_config::{Builder, Valid};
use aru_experiment::method::{MAX_RECORDS_PER_RUN, method, record_every};
use aru_experiment::policy::PolicyFile;
use aru_experiment::stats::smoothing;
use aru_experiment::summary::TrainSummary;
use aru_experiment::{RunOutput, Setup, run_seeds};
use aru_front::files::flag;
use aru_study::figures::{chart, series, trajectory_figure};
use indicatif::{ProgressBar, ProgressStyle};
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
    let setup = {
        let sp = spinner("building the scenario, its known model and exact optimum");
        let s = Setup::new(&valid, rl.scenario, rl.episodes)?;
        sp.finish_and_clear();
        s
    };
    let pb = progress((rl.episodes * rl.seeds) as u64, rl.algo.name());
    let runs = run_seeds(
        &setup,
        method(rl.algo).as_ref(),
        &valid.train_seeds(),
        &|| pb.inc(1),
    )?;
    pb.finish_and_clear();
    let summary = TrainSummary::new(&valid, &setup, &runs, t0.elapsed().as_secs_f64());
    write_outputs(set.dir(), &valid, &setup, &runs, &summary)?;
    set.commit()
}

/// Writes every file of a training run into `out` (the staging directory of its output set).
pub fn write_outputs(
    out: &Path,
    valid: &Valid,
    setup: &Setup,
    runs: &[RunOutput],
    summary: &TrainSummary,
) -> Result<()> {
    let Some(first) = runs.first() else {
        return Err(anyhow::anyhow!("no run to write"));
    };
    let rl = &valid.spec().rl;
    let every = record_every(rl.episodes);
    if every > 1 {
        eprintln!(
            "note: {} episodes per run: episodes.csv and the learning curve keep every {every}th episode and the last {} (rl.window), at most {MAX_RECORDS_PER_RUN} records per run; the tail statistics are exact",
            rl.episodes, rl.window,
        );
    }
    let path = out.join("episodes.csv");
    let file = std::fs::File::create(&path)
        .with_context(|| format!("cannot create {}", path.display()))?;
    let w =
        aru_front::tables::write_episodes(std::io::BufWriter::with_capacity(1 << 16, file), runs)
            .and_then(|mut w| std::io::Write::flush(&mut w))
            .with_context(|| format!("cannot write {}", path.display()));
    w?;
    write_atomic(
        &out.join("evaluations.csv"),
        aru_front::tables::evaluations(runs).as_bytes(),
    )?;
    write_atomic(
        &out.join("trajectory.csv"),
        aru_front::tables::trajectory(&first.trajectory).as_bytes(),
    )?;
    write_json(
        &out.join("q_table.json"),
        &PolicyFile::of(valid, first.seed, first.policy.as_ref()),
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
    let fig = trajectory_figure(&setup.world, altitude, &t, &first.trajectory)?;
    write_atomic(&out.join("trajectory.png"), &fig.png)?;
    write_atomic(&out.join("trajectory.svg"), fig.svg.as_bytes())?;
    write_json(&out.join("summary.json"), summary)?;
    Ok(())
}
