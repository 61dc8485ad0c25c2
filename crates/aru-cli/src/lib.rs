//! The `aru` command line. This crate is the only one that touches files and the terminal:
//! it parses flags and configuration, runs the libraries and writes their results.

pub mod cmd;
pub mod error;
pub mod limits;
pub mod output;
pub mod parse;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// aru: an aerial radio unit (a UAV carrying an O-RAN radio unit) that serves IoT sub-regions,
/// relays their uplink over a MIMO wireless fronthaul to a CU/DU tower, and learns its
/// trajectory with Q-learning, SARSA and dynamic programming.
#[derive(Debug, Parser)]
#[command(name = "aru", version, propagate_version = true)]
pub struct Cli {
    /// Configuration file (TOML); only the keys it sets change the embedded defaults.
    #[arg(long, global = true, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Override one configuration key, e.g. --set uav.altitude_m=120 (repeatable, applied in order).
    #[arg(long = "set", global = true, value_name = "SECTION.KEY=VALUE")]
    pub sets: Vec<String>,
    /// Refuse, before any work, a command whose estimated memory exceeds MB megabytes
    /// [default: half of this machine's memory].
    #[arg(long, global = true, value_name = "MB", env = "ARU_MAX_MEMORY_MB")]
    pub max_memory_mb: Option<u64>,
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Reproduce the paper's study with the embedded defaults: figures, tables, claims, report.
    Reproduce(cmd::reproduce::ReproduceArgs),
    /// A published scenario from its authors' own definitions against its exact optimum
    /// (`aru scenario bayerlein2018`); none lists them.
    Scenario(cmd::scenario::ScenarioArgs),
    /// Several UAVs in one airspace: the exact joint optimum, the learners' gaps, one UAV
    /// alone (the shipped two-site scene, or --config's).
    Multi(cmd::multi::MultiArgs),
    /// Train one method on a scenario (one or several seeds): curves, Q table, trajectory.
    Train(cmd::train::TrainArgs),
    /// Fly a saved policy again on the configuration it was trained with.
    Eval(cmd::eval::EvalArgs),
    /// Heat map of a link metric or the objective over the area, with a non-convexity witness.
    Map(cmd::map::MapArgs),
    /// Air-to-ground path loss between one UAV position and one ground point (JSON).
    Pathloss(cmd::pathloss::PathlossArgs),
    /// Propulsion power of the rotary-wing UAV: power at a speed, endurance and range speeds.
    Energy(cmd::energy::EnergyArgs),
    /// Solve (dynamic programming) or learn (Q-learning, SARSA...) a finite MDP from a JSON file.
    Mdp(cmd::mdp::MdpArgs),
    /// The MIMO relay link: capacity and receivers' error rates.
    Link(cmd::link::LinkArgs),
    /// Print the default configuration, or the configuration as loaded.
    Config(cmd::config::ConfigArgs),
    /// Sweeps: many runs from a spec, in parallel, resumable, sharded (Slurm), merged, reported.
    Sweep(cmd::sweep::SweepArgs),
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    limits::set(cli.max_memory_mb);
    if let Command::Eval(a) = &cli.command {
        return cmd::eval::run(a, cli.config.as_deref(), &cli.sets);
    }
    if let Command::Scenario(a) = &cli.command {
        return cmd::scenario::run(a, cli.config.as_deref(), &cli.sets);
    }
    if let Command::Multi(a) = &cli.command {
        return cmd::multi::run(a, cli.config.as_deref(), &cli.sets);
    }
    if let Command::Sweep(a) = &cli.command {
        return cmd::sweep::run(a, cli.config.as_deref(), &cli.sets);
    }
    let mut base = aru_front::files::command_line(cli.config.as_deref(), &cli.sets)?;
    base.scene_memory_limit(limits::limit_bytes());
    match &cli.command {
        Command::Config(a) => cmd::config::run(a, base),
        Command::Pathloss(a) => cmd::pathloss::run(a, base),
        Command::Map(a) => cmd::map::run(a, base),
        Command::Mdp(a) => cmd::mdp::run(a),
        Command::Link(a) => cmd::link::run(a, base),
        Command::Energy(a) => cmd::energy::run(a, base),
        Command::Train(a) => cmd::train::run(a, base),
        Command::Reproduce(a) => cmd::reproduce::run(a, base),
        Command::Eval(_) | Command::Sweep(_) | Command::Scenario(_) | Command::Multi(_) => Ok(()),
    }
}

/// The binary's entry point: parse, run, print the error chain and a hint, set the exit code.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = e.exit_code();
            let _ = e.print();
            return ExitCode::from(code.clamp(0, 255) as u8);
        }
    };
    let result = run(cli);
    // ARU_REPORT_PEAK_MEMORY=1: the process's peak resident memory on stderr (what the memory
    // estimates are tested against; the kernel's per-process high-water mark, which a parent's
    // wait4 cannot give: it inherits the parent's own peak across fork and exec).
    if std::env::var_os("ARU_REPORT_PEAK_MEMORY").is_some()
        && let Ok(status) = std::fs::read_to_string("/proc/self/status")
        && let Some(line) = status.lines().find(|l| l.starts_with("VmHWM:"))
    {
        eprintln!(
            "aru: peak resident memory {}",
            line.trim_start_matches("VmHWM:").trim()
        );
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if error::is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            if let Some(h) = error::find_hint(&e) {
                eprintln!("hint: {h}");
            }
            ExitCode::FAILURE
        }
    }
}
