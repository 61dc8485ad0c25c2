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
use aru_rl::dp::{self, DpError, DpOptions, Evaluation, Sweep};
use aru_rl::learn::{self, Algorithm, LearnConfig};
use aru_rl::{FiniteMdp, Schedule};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    let text = std::fs::read_to_string(path).map_err(|e| {
        user_error(
            format!("cannot read the MDP file {}: {e}", path.display()),
            Some("give the path of a JSON MDP file".into()),
        )
    })?;
    FiniteMdp::from_json_str(&text)
        .map_err(|e| user_error(format!("{}: {e}", path.display()), Some(FORMAT_HINT.into())))
}

fn dp_error(path: &Path, e: DpError) -> anyhow::Error {
    let hint = match e {
        DpError::CannotTerminate { .. } | DpError::ImproperForGammaOne { .. } => {
            Some("pass --gamma below 1 (e.g. --gamma 0.99)".to_string())
        }
        DpError::NotConverged { .. } => Some("raise --max-iterations or --tol".to_string()),
        _ => None,
    };
    user_error(format!("{}: {e}", path.display()), hint)
}

#[derive(Serialize)]
struct SolveOutput {
    method: &'static str,
    gamma: f64,
    sweep: &'static str,
    iterations: usize,
    residual: f64,
    start_value: f64,
    values: Vec<f64>,
    policy: Vec<usize>,
    q: Vec<Vec<f64>>,
}

fn solve(a: &SolveArgs) -> Result<()> {
    let mdp = load(&a.file)?;
    let opts = DpOptions {
        gamma: a.gamma,
        tol: a.tol,
        max_iterations: usize::try_from(a.max_iterations).unwrap_or(usize::MAX),
        sweep: match a.sweep {
            SweepArg::Symmetric => Sweep::Symmetric,
            SweepArg::GaussSeidel => Sweep::GaussSeidel,
            SweepArg::Jacobi => Sweep::Jacobi,
        },
        evaluation: Evaluation::Auto,
    };
    let sol = match a.method {
        MethodArg::ValueIteration => dp::value_iteration(&mdp, &opts),
        MethodArg::PolicyIteration => dp::policy_iteration(&mdp, &opts),
    }
    .map_err(|e| dp_error(&a.file, e))?;
    if !(sol.q.is_finite() && sol.values.iter().all(|v| v.is_finite())) {
        return Err(user_error(
            format!(
                "{}: the values overflowed (rewards too large for gamma {})",
                a.file.display(),
                a.gamma
            ),
            Some("scale the rewards down or lower --gamma".into()),
        ));
    }
    let out = SolveOutput {
        method: sol.method.name(),
        gamma: sol.gamma,
        sweep: match a.sweep {
            SweepArg::Symmetric => "symmetric",
            SweepArg::GaussSeidel => "gauss-seidel",
            SweepArg::Jacobi => "jacobi",
        },
        iterations: sol.iterations,
        residual: sol.residual,
        start_value: sol.start_value(&mdp),
        values: sol.values.clone(),
        policy: sol.policy.clone(),
        q: sol.q.to_rows(),
    };
    print_json(&out)
}

/// Parses `linear:TO:EPISODES` or `exp:FLOOR:FACTOR` with start value `from`.
fn schedule(flag: &str, from: f64, spec: Option<&str>) -> Result<Schedule> {
    let Some(spec) = spec else {
        return Ok(Schedule::constant(from));
    };
    let bad = |why: String| {
        user_error(
            format!("{flag} `{spec}`: {why}"),
            Some(format!(
                "use {flag} linear:TO:EPISODES or {flag} exp:FLOOR:FACTOR"
            )),
        )
    };
    let parts: Vec<&str> = spec.split(':').map(str::trim).collect();
    match parts.as_slice() {
        ["linear", to, n] => {
            let to = parse::finite(to).map_err(bad)?;
            let episodes: usize = n
                .parse()
                .ok()
                .filter(|&e| e >= 1)
                .ok_or_else(|| bad(format!("EPISODES `{n}` is not an integer >= 1")))?;
            Ok(Schedule::Linear { from, to, episodes })
        }
        ["exp", floor, factor] => Ok(Schedule::Exponential {
            from,
            floor: parse::finite(floor).map_err(bad)?,
            decay: parse::finite(factor).map_err(bad)?,
        }),
        _ => Err(bad("expected linear:TO:EPISODES or exp:FLOOR:FACTOR".into())),
    }
}

#[derive(Serialize)]
struct LearnOutput {
    algo: &'static str,
    seed: u64,
    gamma: f64,
    alpha: Schedule,
    epsilon: Schedule,
    q_init: f64,
    max_steps: usize,
    episodes: usize,
    episodes_terminated: usize,
    episode_returns: Vec<f64>,
    episode_steps: Vec<usize>,
    q: Vec<Vec<f64>>,
    policy: Vec<usize>,
    steps_total: u64,
    #[serde(skip_serializing_if = "Option::is_none")]
    steps_per_second: Option<f64>,
}

fn learn_cmd(a: &LearnArgs) -> Result<()> {
    let mdp = load(&a.file)?;
    let cfg = LearnConfig {
        algorithm: a.algo,
        episodes: usize::try_from(a.episodes).unwrap_or(usize::MAX),
        gamma: a.gamma,
        alpha: schedule("--alpha-decay", a.alpha, a.alpha_decay.as_deref())?,
        epsilon: schedule("--epsilon-decay", a.epsilon, a.epsilon_decay.as_deref())?,
        q_init: a.q_init,
        max_steps: usize::try_from(a.max_steps).unwrap_or(usize::MAX),
        // A window longer than the run averages over every episode so far, as the whole run
        // does: the same numbers, without a buffer of W slots (W may be 2^64 - 1).
        window: usize::try_from(a.window.min(a.episodes)).unwrap_or(usize::MAX),
    };
    cfg.check().map_err(|e| {
        user_error(
            format!("invalid learning settings: {e}"),
            Some(
                "alpha values lie in (0, 1], epsilon values in [0, 1], decay factors in (0, 1]"
                    .into(),
            ),
        )
    })?;
    {
        let mut e = aru_experiment::limits::MemoryEstimate::default();
        e.push(
            format!("per-episode records ({} episodes)", a.episodes),
            a.episodes
                .saturating_mul(aru_experiment::limits::EPISODE_RECORD_BYTES)
                .saturating_mul(2),
        );
        e.push(
            "Q table",
            (mdp.num_states() as u64)
                .saturating_mul(mdp.num_actions() as u64)
                .saturating_mul(16),
        );
        crate::limits::enforce("aru mdp learn", &e, "use fewer --episodes")?;
    }
    let set = match &a.out {
        Some(dir) => Some(OutputSet::begin(dir, "--out", "mdp learn", a.force)?),
        None => None,
    };
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(a.episodes),
        indicatif::ProgressDrawTarget::stderr(),
    );
    let mut env = mdp.clone();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(a.seed);
    let t0 = Instant::now();
    let out = learn::learn(&mut env, &cfg, &mut rng, |r| {
        if r.episode % 256 == 255 {
            bar.set_position(r.episode as u64 + 1);
        }
        ControlFlow::Continue(())
    })
    .map_err(|e| user_error(format!("invalid learning settings: {e}"), None))?;
    let secs = t0.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if !out.q.is_finite() {
        return Err(user_error(
            format!("{}: Q diverged to a non-finite value", a.file.display()),
            Some("lower --gamma or --alpha, or scale the rewards down".into()),
        ));
    }
    if let Some(set) = set {
        let path = set.path("episodes.csv");
        write_atomic(
            &path,
            aru_front::tables::mdp_episodes(&out.episodes).as_bytes(),
        )
        .with_context(|| format!("cannot write {}", path.display()))?;
        set.commit()?;
    }
    let result = LearnOutput {
        algo: cfg.algorithm.name(),
        seed: a.seed,
        gamma: cfg.gamma,
        alpha: cfg.alpha,
        epsilon: cfg.epsilon,
        q_init: cfg.q_init,
        max_steps: cfg.max_steps,
        episodes: out.episodes.len(),
        episodes_terminated: out.episodes.iter().filter(|r| r.terminated).count(),
        episode_returns: out.episodes.iter().map(|r| r.return_).collect(),
        episode_steps: out.episodes.iter().map(|r| r.steps).collect(),
        q: out.q.to_rows(),
        policy: out.q.greedy_policy(),
        steps_total: out.steps_total,
        steps_per_second: (!a.no_timing).then(|| out.steps_total as f64 / secs.max(1e-9)),
    };
    print_json(&result)
}
