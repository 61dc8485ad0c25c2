//! `aru scenario`: a published scenario reproduced from its authors' own definitions, held
//! against its exact optimum (`aru_study::published`): prints the optimum, its path, the
//! published figure's gap and the comparison table, and writes the figures and numbers.

use crate::cmd::train::spinner;
use crate::error::user_error;
use crate::output::{OutputSet, write_atomic};
use anyhow::{Context, Result};
use aru_study::published::{ALL, Options, find, present, run as run_published};
use std::path::PathBuf;

/// Arguments of `aru scenario`.
#[derive(Debug, clap::Args)]
pub struct ScenarioArgs {
    /// The published scenario (`bayerlein2018`); none lists them.
    pub name: Option<String>,
    /// Output directory (default `out/scenario/NAME`): absent, empty or an earlier aru
    /// output; its files are replaced together when the runs are done.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace --out even if it is not an aru output (everything in it is removed).
    #[arg(long)]
    pub force: bool,
    /// A tenth of the authors' episodes, 2 seeds, four budgets.
    #[arg(long)]
    pub quick: bool,
    /// Episodes of the authors' protocol (default: theirs).
    #[arg(long, value_name = "N")]
    pub episodes: Option<usize>,
    /// Seeds of each learner (default 4).
    #[arg(long, value_name = "N")]
    pub seeds: Option<usize>,
    /// The authors' saved Q table (cfoh's `Q-Learning-load.json`), imported and flown.
    #[arg(long, value_name = "FILE")]
    pub saved_table: Option<PathBuf>,
}

/// Runs `aru scenario`; `sets` are the global `--set`s, applied over the scenario.
pub fn run(
    args: &ScenarioArgs,
    global_config: Option<&std::path::Path>,
    sets: &[String],
) -> Result<()> {
    if global_config.is_some() {
        return Err(user_error(
            "--config cannot be used with `aru scenario`: a published scenario brings its own configuration",
            Some("use --set section.key=value to change one key of it, or aru train --config examples/scenes/NAME.toml".into()),
        ));
    }
    let Some(name) = &args.name else {
        for p in ALL.iter() {
            println!("{}  {}", p.name, p.title);
        }
        return Ok(());
    };
    let Some(p) = find(name) else {
        let names: Vec<&str> = ALL.iter().map(|p| p.name).collect();
        return Err(user_error(
            format!(
                "no published scenario {name:?}; allowed: {}",
                names.join(", ")
            ),
            Some("aru scenario lists them".into()),
        ));
    };
    let mut opts = if args.quick {
        Options::quick(p)
    } else {
        Options::full(p)
    };
    if let Some(e) = args.episodes {
        if !(1..=100_000_000).contains(&e) {
            return Err(user_error(
                format!("--episodes {e} is out of range; allowed 1 to 100000000"),
                None,
            ));
        }
        opts.episodes = e;
    }
    if let Some(s) = args.seeds {
        if !(1..=1000).contains(&s) {
            return Err(user_error(
                format!("--seeds {s} is out of range; allowed 1 to 1000"),
                None,
            ));
        }
        opts.seeds = s;
    }
    if let Some(path) = &args.saved_table {
        let shown = path.display().to_string();
        let text = aru_front::files::policy_text(path, &format!("--saved-table {shown}"))?;
        opts.saved_table_text = Some((shown, text));
    }
    opts.sets = sets.to_vec();
    // Checked before the output directory is claimed.
    p.valid(&opts.sets)?;
    let mut e = aru_experiment::limits::MemoryEstimate::default();
    e.push(
        format!(
            "per-episode records ({} seeds x {} episodes, while a learner runs)",
            opts.seeds, opts.episodes
        ),
        (opts.seeds as u64)
            .saturating_mul(
                opts.episodes
                    .min(aru_experiment::method::MAX_RECORDS_PER_RUN) as u64,
            )
            .saturating_mul(112),
    );
    crate::limits::enforce("aru scenario", &e, "lower --episodes or --seeds")?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/scenario").join(p.name));
    let set = OutputSet::begin(&out, "--out", "scenario", args.force)?;
    let sp = spinner(&format!(
        "{}: the exact optimum, the authors' protocol ({} episodes x {} seeds), SARSA, a tuned learner",
        p.name, opts.episodes, opts.seeds
    ));
    let result = run_published(p, &opts, &|| {})?;
    sp.finish_and_clear();
    let (files, _) = present(&result, ".")?;
    for f in files {
        let path = set.path(f.path.trim_start_matches("./"));
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
        }
        write_atomic(&path, &f.bytes)?;
    }
    let target = set.target().to_path_buf();
    set.commit()?;
    let o = &result.out;
    println!("{}", o.title);
    println!("exact optimum: {:.6} ({})", o.optimum, o.optimum_method);
    let path: Vec<String> = o
        .optimal_path
        .iter()
        .map(|c| format!("({},{})", c[0], c[1]))
        .collect();
    println!("optimal path [ix,iy], y north: {}", path.join(" "));
    println!(
        "published {:.2}: {:.4} below the optimum ({:.4}% of it)",
        o.optimum - o.published_gap,
        o.published_gap,
        100.0 * (o.optimum - o.published_gap) / o.optimum
    );
    println!();
    println!("{:<48} {:>14} {:>10}  how", "policy", "return", "fraction");
    for r in &o.rows {
        let time = r
            .wall_time_s
            .map_or(String::new(), |t| format!("; {t:.2} s per run"));
        println!(
            "{:<48} {:>14.6} {:>10.6}  {}{time}",
            r.what, r.return_, r.fraction_of_optimum, r.note
        );
    }
    println!();
    println!("figures and {}.json in {}", o.name, target.display());
    Ok(())
}
