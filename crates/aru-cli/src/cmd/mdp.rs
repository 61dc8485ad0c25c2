//! `aru mdp`: solve (dynamic programming) or learn (Q-learning, SARSA, ...) a finite MDP read
//! from a JSON file (format: see `aru mdp solve --help`).
//!
//! Output: JSON on stdout. Every number in it is finite: values and Q entries are checked, and
//! the one timing figure, `steps_per_second`, is `steps / max(seconds, 1 ns)`. It is also the
//! only field that differs between two runs with the same seed (`--no-timing` leaves it out, so
//! that the whole output is identical byte for byte). `episodes.csv` has no timing; in it an
//! infinite ratio (Q0 + AR = 0 with Q0 != AR) is written `inf`.

use crate::error::user_error;
use crate::output::{OutputSet, print_json, write_atomic};
use crate::parse;
use anyhow::{Context, Result};
use aru_experiment::mdp_file::{self, LearnParams, MdpFileError, SolveParams};
use aru_front::Limits;
use aru_front::files::read_text;
use aru_rl::FiniteMdp;
use aru_rl::dp::{DpError, Method, Sweep};
use aru_rl::learn::{self, Algorithm};
use std::path::{Path, PathBuf};

const FORMAT_HINT: &str = "an MDP file is JSON: {\"states\": S, \"actions\": A, \"start\": s0 or [[s, p], ...], \"terminal\": [s, ...], \"transitions\": [[s, a, s_next, prob, reward], ...]}; see crates/aru-rl/examples-data/";

/// Arguments of `aru mdp`.
#[derive(Debug, clap::Args)]
pub struct MdpArgs {
    #[command(subcommand)]
    pub command: MdpCommand,
}

/// The `aru mdp` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum MdpCommand {
    /// Solve an MDP exactly by dynamic programming; prints method, iterations, values, policy, q.
    ///
    /// The file is JSON: {"states": S, "actions": A, "start": s0 or [[s, p], ...],
    /// "terminal": [s, ...], "transitions": [[s, a, s_next, prob, reward], ...]} (optional
    /// "comment"). Every non-terminal (s, a) needs transitions whose probabilities sum to 1
    /// (within 1e-9); terminal states are absorbing and have none.
    Solve(SolveArgs),
    /// Learn an MDP by sampling it (Q-learning, SARSA, Expected SARSA, Double Q-learning).
    Learn(LearnArgs),
}

/// DP method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// Value iteration until the largest change in a sweep is <= --tol.
    ValueIteration,
    /// Policy iteration (exact linear solves up to 600 states, iterative beyond).
    PolicyIteration,
}

/// Sweep kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SweepArg {
    /// In place, alternating forward and backward state order (fewest sweeps).
    Symmetric,
    /// In place, increasing state order.
    GaussSeidel,
    /// Synchronous (the residual is the Bellman residual ||TV - V||).
    Jacobi,
}

/// Arguments of `aru mdp solve`.
#[derive(Debug, clap::Args)]
pub struct SolveArgs {
    /// The MDP file (JSON).
    pub file: PathBuf,
    /// Discount factor in [0, 1]; 1 only if every policy terminates or pays a negative reward for looping.
    #[arg(long, value_parser = unit_interval)]
    pub gamma: f64,
    /// Solver.
    #[arg(long, value_enum, default_value = "value-iteration")]
    pub method: MethodArg,
    /// Stop when the largest change of a value in one sweep is <= T * max(1, max |V|).
    #[arg(long, value_name = "T", default_value = "1e-10", value_parser = parse::positive)]
    pub tol: f64,
    /// Sweep kind of value iteration (and of iterative policy evaluation).
    #[arg(long, value_enum, default_value = "symmetric")]
    pub sweep: SweepArg,
    /// Cap on sweeps / policy improvements; reaching it is an error.
    #[arg(long, value_name = "N", default_value_t = 1_000_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_iterations: u64,
}

/// Arguments of `aru mdp learn`.
#[derive(Debug, clap::Args)]
pub struct LearnArgs {
    /// The MDP file (JSON, as for `aru mdp solve`).
    pub file: PathBuf,
    /// Learning algorithm: q-learning, sarsa, expected-sarsa or double-q.
    #[arg(long, value_name = "ALGO", value_parser = aru_config::parse_name::<Algorithm>)]
    pub algo: Algorithm,
    /// Number of episodes (>= 1).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub episodes: u64,
    /// Learning rate in (0, 1] (the start value when --alpha-decay is given). Table I: 0.9.
    #[arg(long, value_name = "A", default_value_t = learn::DEFAULT_ALPHA, value_parser = parse::finite)]
    pub alpha: f64,
    /// Discount factor in [0, 1]. Table I: 0.8.
    #[arg(long, value_name = "G", default_value_t = learn::DEFAULT_GAMMA, value_parser = unit_interval)]
    pub gamma: f64,
    /// Exploration rate in [0, 1] of epsilon-greedy (the start value when --epsilon-decay is given). Table I: 0.3.
    #[arg(long, value_name = "E", default_value_t = learn::DEFAULT_EPSILON, value_parser = unit_interval)]
    pub epsilon: f64,
    /// Decay of alpha per episode: `linear:TO:EPISODES` (to TO over EPISODES episodes) or
    /// `exp:FLOOR:FACTOR` (multiplied by FACTOR each episode, never below FLOOR). Default: constant.
    #[arg(long, value_name = "SPEC")]
    pub alpha_decay: Option<String>,
    /// Decay of epsilon per episode, as --alpha-decay. Default: constant.
    #[arg(long, value_name = "SPEC")]
    pub epsilon_decay: Option<String>,
    /// Initial value of every Q entry.
    #[arg(long, value_name = "Q", default_value_t = 0.0, value_parser = parse::finite)]
    pub q_init: f64,
    /// Seed of the random number generator (xoshiro256++): same seed, same output.
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
    /// Steps after which an episode is truncated (learners bootstrap through truncation).
    #[arg(long, value_name = "M", default_value_t = learn::DEFAULT_MAX_STEPS as u64, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_steps: u64,
    /// Window W (episodes) of the running average return AR.
    #[arg(long, value_name = "W", default_value_t = learn::DEFAULT_WINDOW as u64, value_parser = clap::value_parser!(u64).range(1..))]
    pub window: u64,
    /// Also write DIR/episodes.csv with every per-episode metric (DIR: absent, empty or an
    /// earlier aru output, replaced whole).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace --out even if it is not an aru output (everything in it is removed).
    #[arg(long)]
    pub force: bool,
    /// Leave `steps_per_second` out of the JSON (the only field that depends on the clock).
    #[arg(long)]
    pub no_timing: bool,
}

/// Runs `aru mdp`.
pub fn run(args: &MdpArgs) -> Result<()> {
    match &args.command {
        MdpCommand::Solve(a) => solve(a),
        MdpCommand::Learn(a) => learn_cmd(a),
    }
}

fn unit_interval(s: &str) -> Result<f64, String> {
    let v = parse::finite(s)?;
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} is outside [0, 1]"))
    }
}

fn load(path: &Path) -> Result<FiniteMdp> {
    let text = read_text(path, Limits::DEFAULT.policy_bytes, "the MDP file")
        .map_err(|e| user_error(e.message, Some("give the path of a JSON MDP file".into())))?;
    FiniteMdp::from_json_str(&text)
        .map_err(|e| user_error(format!("{}: {e}", path.display()), Some(FORMAT_HINT.into())))
}

/// A failed solve or learning run, naming the file, with the flag that fixes it.
fn mdp_error(path: &Path, e: MdpFileError) -> anyhow::Error {
    let hint = match &e {
        MdpFileError::Dp(DpError::CannotTerminate { .. } | DpError::ImproperForGammaOne { .. }) => {
            Some("pass --gamma below 1 (e.g. --gamma 0.99)")
        }
        MdpFileError::Dp(DpError::NotConverged { .. }) => Some("raise --max-iterations or --tol"),
        MdpFileError::Dp(_) | MdpFileError::Learn(_) => None,
        MdpFileError::Overflow { .. } => Some("scale the rewards down or lower --gamma"),
        MdpFileError::Settings(_) => {
            Some("alpha values lie in (0, 1], epsilon values in [0, 1], decay factors in (0, 1]")
        }
        MdpFileError::Diverged => Some("lower --gamma or --alpha, or scale the rewards down"),
    };
    let message = match &e {
        MdpFileError::Settings(_) | MdpFileError::Learn(_) => e.to_string(),
        _ => format!("{}: {e}", path.display()),
    };
    user_error(message, hint.map(str::to_string))
}

fn solve(a: &SolveArgs) -> Result<()> {
    let mdp = load(&a.file)?;
    let p = SolveParams {
        gamma: a.gamma,
        method: match a.method {
            MethodArg::ValueIteration => Method::ValueIteration,
            MethodArg::PolicyIteration => Method::PolicyIteration,
        },
        tol: a.tol,
        sweep: match a.sweep {
            SweepArg::Symmetric => Sweep::Symmetric,
            SweepArg::GaussSeidel => Sweep::GaussSeidel,
            SweepArg::Jacobi => Sweep::Jacobi,
        },
        max_iterations: a.max_iterations,
    };
    print_json(&mdp_file::solve(&mdp, &p).map_err(|e| mdp_error(&a.file, e))?)
}

fn learn_cmd(a: &LearnArgs) -> Result<()> {
    let mdp = load(&a.file)?;
    let decay = |flag: &str, from: f64, spec: Option<&str>| {
        parse::schedule(from, spec).map_err(|why| {
            user_error(
                format!("{flag} `{}`: {why}", spec.unwrap_or_default()),
                Some(format!(
                    "use {flag} linear:TO:EPISODES or {flag} exp:FLOOR:FACTOR"
                )),
            )
        })
    };
    let p = LearnParams {
        algorithm: a.algo,
        episodes: a.episodes,
        gamma: a.gamma,
        alpha: decay("--alpha-decay", a.alpha, a.alpha_decay.as_deref())?,
        epsilon: decay("--epsilon-decay", a.epsilon, a.epsilon_decay.as_deref())?,
        q_init: a.q_init,
        max_steps: a.max_steps,
        window: a.window,
        seed: a.seed,
        timing: !a.no_timing,
    };
    p.config().map_err(|e| mdp_error(&a.file, e))?;
    crate::limits::enforce("aru mdp learn", &p.memory(&mdp), "use fewer --episodes")?;
    let set = match &a.out {
        Some(dir) => Some(OutputSet::begin(dir, "--out", "mdp learn", a.force)?),
        None => None,
    };
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(a.episodes),
        indicatif::ProgressDrawTarget::stderr(),
    );
    let learned = mdp_file::learn(&mdp, &p, &mut |done| {
        if done % 256 == 0 {
            bar.set_position(done);
        }
    });
    bar.finish_and_clear();
    let learned = learned.map_err(|e| mdp_error(&a.file, e))?;
    if let Some(set) = set {
        let path = set.path("episodes.csv");
        write_atomic(
            &path,
            aru_front::tables::mdp_episodes(&learned.episodes).as_bytes(),
        )
        .with_context(|| format!("cannot write {}", path.display()))?;
        set.commit()?;
    }
    print_json(&learned.out)
}
