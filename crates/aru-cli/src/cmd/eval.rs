//! `aru eval`: flies a saved greedy policy again, on the configuration it was trained with.

use crate::error::user_error;
use crate::output::print_json;
use anyhow::Result;
use aru_experiment::rng::{Stream, stream_rng};
use aru_experiment::run::fly;
use aru_experiment::{PolicyFile, Setup};
use aru_rl::Env;
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `aru eval`.
#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// The `q_table.json` written by `aru train` (its `config.toml` must be beside it).
    #[arg(long, value_name = "FILE")]
    pub q: PathBuf,
    /// Greedy flights to average over.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub episodes: u64,
    /// Seed of the flights' evaluation stream (in-cell positions, slips); default: the
    /// training seed, whose first flight is `aru train`'s trajectory.
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
}

#[derive(Debug, Serialize)]
struct EvalOut {
    scenario: &'static str,
    algo: &'static str,
    episodes: u64,
    seed: u64,
    trajectory: Vec<[f64; 3]>,
    trajectory_return: f64,
    trajectory_steps: usize,
    reached_goal: bool,
    flight_length_m: f64,
    flight_time_s: f64,
    flight_energy_j: f64,
    mean_return: f64,
    /// Student-t 95% half-width of `mean_return` (null for one flight).
    mean_return_ci95: Option<f64>,
    goal_fraction: f64,
    /// The exact expected return of this policy from A within the step limit.
    policy_expected_return: f64,
    /// The optimum of the same environment, and whether it is exact or a lower bound.
    best_expected_return: f64,
    optimum_kind: aru_uav::scenario::OptimumKind,
    optimum_method: String,
}

/// Runs `aru eval`; `sets` are the global `--set` overrides, applied after the saved config.
pub fn run(
    args: &EvalArgs,
    global_config: Option<&std::path::Path>,
    sets: &[String],
) -> Result<()> {
    if global_config.is_some() {
        return Err(user_error(
            "--config cannot be used with `aru eval`: it uses the config.toml saved beside the Q table",
            Some("use --set section.key=value to change one key of the saved configuration".into()),
        ));
    }
    if !(1..=10_000_000).contains(&args.episodes) {
        return Err(user_error(
            format!(
                "--episodes {} is out of range; allowed 1 to 10000000",
                args.episodes
            ),
            None,
        ));
    }
    let shown = args.q.display().to_string();
    let text = std::fs::read_to_string(&args.q).map_err(|e| {
        user_error(
            format!("--q {shown}: cannot read: {e}"),
            Some("give the q_table.json written by `aru train --out DIR`".into()),
        )
    })?;
    let saved =
        PolicyFile::from_json(&text).map_err(|e| user_error(format!("--q {shown}: {e}"), None))?;
    let cfg_path = args
        .q
        .parent()
        .map(|p| p.join("config.toml"))
        .unwrap_or_else(|| PathBuf::from("config.toml"));
    if !cfg_path.exists() {
        return Err(user_error(
            format!(
                "{} is missing: `aru eval` needs the configuration saved beside the Q table",
                cfg_path.display()
            ),
            None,
        ));
    }
    // The table records its training configuration: the file beside it must still be it.
    let as_saved = crate::config::saved(&cfg_path, &[])?.build()?;
    match &saved.config {
        Some(trained) => {
            let diff = aru_config::hash::differences(trained, &as_saved.flat());
            if !diff.is_empty() {
                let shown_keys: Vec<String> = diff
                    .iter()
                    .take(6)
                    .map(|d| {
                        format!(
                            "{} (trained {}, now {})",
                            d.key,
                            d.trained.as_deref().unwrap_or("absent"),
                            d.now.as_deref().unwrap_or("absent")
                        )
                    })
                    .collect();
                let more = diff.len().saturating_sub(6);
                return Err(user_error(
                    format!(
                        "{} (with the scene file it names) was edited after training: {} key{} differ{} from the configuration recorded in --q {shown}: {}{}",
                        cfg_path.display(),
                        diff.len(),
                        if diff.len() == 1 { "" } else { "s" },
                        if diff.len() == 1 { "s" } else { "" },
                        shown_keys.join(", "),
                        if more > 0 { format!(" and {more} more") } else { String::new() }
                    ),
                    Some("restore config.toml or train again; to fly the policy on a changed environment on purpose, keep the file and use --set KEY=VALUE".into()),
                ));
            }
        }
        None => eprintln!(
            "note: --q {shown} is a version-1 table, which records no training configuration; {} is trusted as it is",
            cfg_path.display()
        ),
    }
    let valid = crate::config::saved(&cfg_path, sets)?.build()?;
    let setup = Setup::new(&valid, saved.scenario, 1)?;
    let policy = saved.policy.into_policy();
    let (ns, na) = (setup.world.num_states(), setup.world.num_actions());
    if policy.num_states() != ns || policy.num_actions() != na {
        return Err(user_error(
            format!(
                "--q {shown}: the table is {} x {} but the saved configuration's {} scenario has {ns} states x {na} actions",
                policy.num_states(),
                policy.num_actions(),
                saved.scenario.name()
            ),
            None,
        ));
    }
    let seed = args.seed.unwrap_or(saved.seed);
    let mut rng = stream_rng(seed, Stream::Evaluation);
    let mut world = setup.world.clone();
    let mut first = None;
    let mut sum = 0.0;
    let mut sum_sq = 0.0;
    let mut goals = 0u64;
    for _ in 0..args.episodes {
        let t = fly(&setup, &mut world, policy.as_ref(), &mut rng);
        sum += t.return_;
        sum_sq += t.return_ * t.return_;
        goals += u64::from(t.reached_goal);
        if first.is_none() {
            first = Some(t);
        }
    }
    let Some(t) = first else {
        return Err(anyhow::anyhow!("no flight"));
    };
    let n = args.episodes as f64;
    let mean = sum / n;
    let ci95 = (args.episodes >= 2).then(|| {
        let var = ((sum_sq - n * mean * mean) / (n - 1.0)).max(0.0);
        aru_experiment::stats::student_t_quantile(0.975, args.episodes as usize - 1)
            * (var / n).sqrt()
    });
    let expected = aru_experiment::run::policy_expected_return(&setup, policy.as_ref());
    print_json(&EvalOut {
        scenario: saved.scenario.name(),
        algo: saved.algo.name(),
        episodes: args.episodes,
        seed,
        trajectory: t.points_m.clone(),
        trajectory_return: t.return_,
        trajectory_steps: t.steps,
        reached_goal: t.reached_goal,
        flight_length_m: t.flight.length_m,
        flight_time_s: t.flight.time_s,
        flight_energy_j: t.flight.energy_j,
        mean_return: mean,
        mean_return_ci95: ci95,
        goal_fraction: goals as f64 / args.episodes as f64,
        policy_expected_return: expected,
        best_expected_return: setup.optimum.value,
        optimum_kind: setup.optimum.kind,
        optimum_method: setup.optimum.method.clone(),
    })
}
