//! `aru eval`: flies a saved greedy policy again, on the configuration it was trained with.

use crate::error::user_error;
use crate::output::print_json;
use anyhow::Result;
use aru_experiment::eval::fly_saved;
use aru_experiment::{PolicyFile, Setup};
use aru_front::files::saved_config;
use std::path::PathBuf;

/// Arguments of `aru eval`.
#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// The `q_table.json` written by `aru train` (its `config.toml` must be beside it), or with
    /// `--format cfoh` a table saved by cfoh/UAV-Trajectory-Optimization.
    #[arg(long, value_name = "FILE")]
    pub q: PathBuf,
    /// `aru` (a table of `aru train`) or `cfoh` (cfoh's `Q-Learning-load.json`: flown on the
    /// mission of `--config`, e.g. examples/scenes/bayerlein2018.toml).
    #[arg(long, value_enum, default_value = "aru")]
    pub format: TableFormat,
    /// Greedy flights to average over.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub episodes: u64,
    /// Seed of the flights' evaluation stream (in-cell positions, slips); default: the
    /// training seed, whose first flight is `aru train`'s trajectory.
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
}

/// The format of `--q`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TableFormat {
    /// `aru train`'s `q_table.json`.
    Aru,
    /// cfoh/UAV-Trajectory-Optimization's saved table (`"(col,row,t)"` keys).
    Cfoh,
}

/// Runs `aru eval`; `sets` are the global `--set` overrides, applied after the saved config.
pub fn run(
    args: &EvalArgs,
    global_config: Option<&std::path::Path>,
    sets: &[String],
) -> Result<()> {
    if args.format == TableFormat::Cfoh {
        return run_cfoh(args, global_config, sets);
    }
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
    let text = aru_front::files::policy_text(&args.q, &format!("--q {shown}"))?;
    let saved =
        PolicyFile::from_json(&text).map_err(|e| user_error(format!("--q {shown}: {e}"), None))?;
    saved.check_recorded().map_err(|e| {
        user_error(
            format!("--q {shown}: {e}"),
            Some("train again (aru train --out DIR writes q_table.json and config.toml)".into()),
        )
    })?;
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
    let as_saved = saved_config(&cfg_path, &[])?
        .scene_memory_limit(crate::limits::limit_bytes())
        .build()?;
    match saved.differences(&as_saved) {
        Some(diff) if !diff.is_empty() => {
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
        Some(_) => {}
        None => eprintln!(
            "note: --q {shown} is a version-1 table, which records no training configuration; {} is trusted as it is",
            cfg_path.display()
        ),
    }
    let valid = saved_config(&cfg_path, sets)?
        .scene_memory_limit(crate::limits::limit_bytes())
        .build()?;
    let setup = Setup::new(&valid, saved.scenario, 1)?;
    let seed = args.seed.unwrap_or(saved.seed);
    let out = fly_saved(&setup, &saved, args.episodes, seed)
        .map_err(|e| user_error(format!("--q {shown}: {e}"), None))?;
    print_json(&out)
}

/// `aru eval --format cfoh`: cfoh's saved table imported onto the mission of `--config` and
/// flown like an aru table (its exact return, the optimum beside it).
fn run_cfoh(
    args: &EvalArgs,
    global_config: Option<&std::path::Path>,
    sets: &[String],
) -> Result<()> {
    let Some(config) = global_config else {
        return Err(user_error(
            "--format cfoh needs --config: the mission the table was learned on",
            Some("e.g. aru --config examples/scenes/bayerlein2018.toml eval --format cfoh --q Q-Learning-load.json".into()),
        ));
    };
    let valid = aru_front::files::command_line(Some(config), sets)?
        .scene_memory_limit(crate::limits::limit_bytes())
        .build()?;
    if valid.spec().rl.scenario != aru_uav::scenario::ScenarioKind::Mission {
        return Err(user_error(
            format!(
                "--format cfoh: {} sets rl.scenario = \"{}\"; cfoh's tables are missions",
                config.display(),
                valid.spec().rl.scenario.name()
            ),
            Some("use a mission configuration, e.g. examples/scenes/bayerlein2018.toml".into()),
        ));
    }
    let shown = args.q.display().to_string();
    let text = aru_front::files::policy_text(&args.q, &format!("--q {shown}"))?;
    let setup = Setup::new(&valid, aru_uav::scenario::ScenarioKind::Mission, 1)?;
    let aru_experiment::World::Mission(m) = &setup.world else {
        unreachable!("a mission setup holds a mission");
    };
    let imported = aru_experiment::import::cfoh_q_table(&text, m)
        .map_err(|e| user_error(format!("--q {shown}: {e}"), None))?;
    let saved = PolicyFile::of(&valid, valid.spec().rl.seed, &imported.q);
    let seed = args.seed.unwrap_or(saved.seed);
    let out = fly_saved(&setup, &saved, args.episodes, seed)
        .map_err(|e| user_error(format!("--q {shown}: {e}"), None))?;
    eprintln!(
        "note: --q {shown}: {} states of cfoh's table, {} rounds",
        imported.states,
        imported.round.map_or("?".into(), |r| r.to_string())
    );
    print_json(&out)
}
