//! A finite MDP given as data (`aru mdp`, a JSON file: [`FiniteMdp::from_json_str`]) solved
//! by dynamic programming ([`solve`]) or learned by sampling it ([`learn`]), each with its
//! serialisable result. Every number in a result is finite: values and Q entries are checked
//! (an overflow or a divergence is an error), and the one timing figure,
//! `steps_per_second`, is `steps / max(seconds, 1 ns)`, left out on request so that two runs
//! with the same seed give the same result.

use crate::limits::{EPISODE_RECORD_BYTES, MemoryEstimate};
use aru_rl::dp::{self, DpError, DpOptions, Evaluation, Method, Sweep};
use aru_rl::learn::{self, Algorithm, LearnConfig, LearnError};
use aru_rl::{EpisodeRecord, FiniteMdp, Schedule};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;
use std::ops::ControlFlow;

/// Why an MDP could not be solved or learned.
#[derive(Debug, thiserror::Error)]
pub enum MdpFileError {
    /// Dynamic programming failed (no termination under gamma = 1, no convergence, ...).
    #[error("{0}")]
    Dp(#[source] DpError),
    /// The values are not finite: the rewards are too large for the discount.
    #[error("the values overflowed (rewards too large for gamma {gamma})")]
    Overflow {
        /// The discount factor.
        gamma: f64,
    },
    /// The learning settings are out of range.
    #[error("invalid learning settings: {0}")]
    Settings(#[source] LearnError),
    /// The learner refused the MDP or its settings while running.
    #[error("invalid learning settings: {0}")]
    Learn(#[source] LearnError),
    /// A Q entry became infinite or NaN.
    #[error("Q diverged to a non-finite value")]
    Diverged,
}

/// How to solve an MDP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveParams {
    /// Discount factor in [0, 1].
    pub gamma: f64,
    /// Value or policy iteration.
    pub method: Method,
    /// Relative tolerance of a sweep's largest change.
    pub tol: f64,
    /// Sweep kind of value iteration (and of iterative policy evaluation).
    pub sweep: Sweep,
    /// Cap on sweeps and policy improvements (reaching it is an error).
    pub max_iterations: u64,
}

/// A solved MDP.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolveOut {
    /// `value-iteration` or `policy-iteration`.
    pub method: &'static str,
    /// Discount factor.
    pub gamma: f64,
    /// `symmetric`, `gauss-seidel` or `jacobi`.
    pub sweep: &'static str,
    /// Sweeps (value iteration) or policy improvements (policy iteration).
    pub iterations: usize,
    /// The last sweep's largest change.
    pub residual: f64,
    /// Expected return from the start distribution.
    pub start_value: f64,
    /// `V*(s)`.
    pub values: Vec<f64>,
    /// A greedy optimal policy.
    pub policy: Vec<usize>,
    /// `Q*(s, a)`, one row per state.
    pub q: Vec<Vec<f64>>,
}

/// The name of a sweep kind.
fn sweep_name(s: Sweep) -> &'static str {
    match s {
        Sweep::Symmetric => "symmetric",
        Sweep::GaussSeidel => "gauss-seidel",
        Sweep::Jacobi => "jacobi",
    }
}

/// Solves `mdp` exactly by dynamic programming.
pub fn solve(mdp: &FiniteMdp, p: &SolveParams) -> Result<SolveOut, MdpFileError> {
    let opts = DpOptions {
        gamma: p.gamma,
        tol: p.tol,
        max_iterations: usize::try_from(p.max_iterations).unwrap_or(usize::MAX),
        sweep: p.sweep,
        evaluation: Evaluation::Auto,
    };
    let sol = match p.method {
        Method::ValueIteration => dp::value_iteration(mdp, &opts),
        Method::PolicyIteration => dp::policy_iteration(mdp, &opts),
    }
    .map_err(MdpFileError::Dp)?;
    if !(sol.q.is_finite() && sol.values.iter().all(|v| v.is_finite())) {
        return Err(MdpFileError::Overflow { gamma: p.gamma });
    }
    Ok(SolveOut {
        method: sol.method.name(),
        gamma: sol.gamma,
        sweep: sweep_name(p.sweep),
        iterations: sol.iterations,
        residual: sol.residual,
        start_value: sol.start_value(mdp),
        q: sol.q.to_rows(),
        values: sol.values,
        policy: sol.policy,
    })
}

/// How to learn an MDP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LearnParams {
    /// The learner.
    pub algorithm: Algorithm,
    /// Episodes (>= 1).
    pub episodes: u64,
    /// Discount factor in [0, 1].
    pub gamma: f64,
    /// Learning rate per episode.
    pub alpha: Schedule,
    /// Exploration rate per episode.
    pub epsilon: Schedule,
    /// Initial value of every Q entry.
    pub q_init: f64,
    /// Steps after which an episode is truncated.
    pub max_steps: u64,
    /// Window (episodes) of the running average return.
    pub window: u64,
    /// Seed of the random number generator (xoshiro256++).
    pub seed: u64,
    /// Report `steps_per_second` (the only figure that depends on the clock).
    pub timing: bool,
}

impl LearnParams {
    /// The learner's checked configuration.
    pub fn config(&self) -> Result<LearnConfig, MdpFileError> {
        let cfg = LearnConfig {
            algorithm: self.algorithm,
            episodes: usize::try_from(self.episodes).unwrap_or(usize::MAX),
            gamma: self.gamma,
            alpha: self.alpha,
            epsilon: self.epsilon,
            q_init: self.q_init,
            max_steps: usize::try_from(self.max_steps).unwrap_or(usize::MAX),
            // A window longer than the run averages over every episode so far, as the whole
            // run does: the same numbers, without a buffer of W slots (W may be 2^64 - 1).
            window: usize::try_from(self.window.min(self.episodes)).unwrap_or(usize::MAX),
        };
        cfg.check().map_err(MdpFileError::Settings)?;
        Ok(cfg)
    }

    /// The memory of learning `mdp` before any work: the per-episode records and the Q table.
    pub fn memory(&self, mdp: &FiniteMdp) -> MemoryEstimate {
        let mut e = MemoryEstimate::default();
        e.push(
            format!("per-episode records ({} episodes)", self.episodes),
            self.episodes
                .saturating_mul(EPISODE_RECORD_BYTES)
                .saturating_mul(2),
        );
        e.push(
            "Q table",
            (mdp.num_states() as u64)
                .saturating_mul(mdp.num_actions() as u64)
                .saturating_mul(16),
        );
        e
    }
}

/// A learned MDP as reported.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LearnOut {
    /// The learner's name.
    pub algo: &'static str,
    /// Seed.
    pub seed: u64,
    /// Discount factor.
    pub gamma: f64,
    /// Learning-rate schedule.
    pub alpha: Schedule,
    /// Exploration schedule.
    pub epsilon: Schedule,
    /// Initial Q value.
    pub q_init: f64,
    /// Step limit of an episode.
    pub max_steps: usize,
    /// Episodes run.
    pub episodes: usize,
    /// Episodes that reached a terminal state.
    pub episodes_terminated: usize,
    /// Return of each episode.
    pub episode_returns: Vec<f64>,
    /// Steps of each episode.
    pub episode_steps: Vec<usize>,
    /// The learned Q table, one row per state.
    pub q: Vec<Vec<f64>>,
    /// Its greedy policy.
    pub policy: Vec<usize>,
    /// Environment steps in all.
    pub steps_total: u64,
    /// Steps per second of wall-clock time (left out without timing).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steps_per_second: Option<f64>,
}

/// A learned MDP: the result, and every episode's record (`episodes.csv`).
#[derive(Debug, Clone)]
pub struct Learned {
    /// The result.
    pub out: LearnOut,
    /// One record per episode.
    pub episodes: Vec<EpisodeRecord>,
}

/// Learns `mdp` by sampling it; `progress` is told the episodes done after each episode.
pub fn learn(
    mdp: &FiniteMdp,
    p: &LearnParams,
    progress: &mut dyn FnMut(u64),
) -> Result<Learned, MdpFileError> {
    let cfg = p.config()?;
    let mut env = mdp.clone();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(p.seed);
    let t0 = std::time::Instant::now();
    let out = learn::learn(&mut env, &cfg, &mut rng, |r| {
        progress(r.episode as u64 + 1);
        ControlFlow::Continue(())
    })
    .map_err(MdpFileError::Learn)?;
    let secs = t0.elapsed().as_secs_f64();
    if !out.q.is_finite() {
        return Err(MdpFileError::Diverged);
    }
    let result = LearnOut {
        algo: cfg.algorithm.name(),
        seed: p.seed,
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
        steps_per_second: p.timing.then(|| out.steps_total as f64 / secs.max(1e-9)),
    };
    Ok(Learned {
        out: result,
        episodes: out.episodes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO_STATE: &str = include_str!("../../aru-rl/examples-data/two-state.json");
    const CLIFF: &str = include_str!("../../aru-rl/examples-data/cliff-walk.json");

    fn solve_params(gamma: f64) -> SolveParams {
        SolveParams {
            gamma,
            method: Method::ValueIteration,
            tol: 1e-10,
            sweep: Sweep::Symmetric,
            max_iterations: 1_000_000,
        }
    }

    fn learn_params() -> LearnParams {
        LearnParams {
            algorithm: Algorithm::Sarsa,
            episodes: 50,
            gamma: 0.9,
            alpha: Schedule::constant(0.5),
            epsilon: Schedule::constant(0.2),
            q_init: 0.0,
            max_steps: 1000,
            window: 10,
            seed: 3,
            timing: false,
        }
    }

    #[test]
    fn both_solvers_agree_and_name_their_settings() {
        let mdp = FiniteMdp::from_json_str(CLIFF).unwrap();
        let vi = solve(&mdp, &solve_params(1.0)).unwrap();
        let pi = solve(
            &mdp,
            &SolveParams {
                method: Method::PolicyIteration,
                sweep: Sweep::Jacobi,
                ..solve_params(1.0)
            },
        )
        .unwrap();
        assert_eq!((vi.method, vi.sweep), ("value-iteration", "symmetric"));
        assert_eq!((pi.method, pi.sweep), ("policy-iteration", "jacobi"));
        assert_eq!(vi.policy, pi.policy);
        assert!((vi.start_value - pi.start_value).abs() < 1e-6);
        assert_eq!(vi.q.len(), mdp.num_states());
        assert_eq!(sweep_name(Sweep::GaussSeidel), "gauss-seidel");
    }

    #[test]
    fn a_dp_failure_is_an_error() {
        // The two-state MDP loops for ever under some policy: gamma = 1 is refused.
        let mdp = FiniteMdp::from_json_str(TWO_STATE).unwrap();
        match solve(&mdp, &solve_params(1.0)) {
            Err(MdpFileError::Dp(_)) => {}
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn learning_is_reproducible_and_the_window_is_capped() {
        let mdp = FiniteMdp::from_json_str(TWO_STATE).unwrap();
        let p = learn_params();
        let mut calls = Vec::new();
        let a = learn(&mdp, &p, &mut |n| calls.push(n)).unwrap();
        let b = learn(&mdp, &p, &mut |_| {}).unwrap();
        assert_eq!(a.out, b.out);
        assert_eq!(calls, (1..=50).collect::<Vec<u64>>());
        assert_eq!(a.out.episodes, 50);
        assert_eq!(a.episodes.len(), 50);
        assert_eq!(a.out.steps_per_second, None);
        assert_eq!(a.out.algo, "sarsa");
        let timed = learn(&mdp, &LearnParams { timing: true, ..p }, &mut |_| {}).unwrap();
        assert!(timed.out.steps_per_second.is_some_and(f64::is_finite));
        let huge = LearnParams {
            window: u64::MAX,
            ..p
        };
        assert_eq!(huge.config().unwrap().window, 50);
    }

    #[test]
    fn bad_settings_are_refused_before_any_work() {
        let p = LearnParams {
            alpha: Schedule::constant(0.0),
            ..learn_params()
        };
        match p.config() {
            Err(e @ MdpFileError::Settings(_)) => {
                assert!(e.to_string().starts_with("invalid learning settings: "))
            }
            other => panic!("{other:?}"),
        }
        let mdp = FiniteMdp::from_json_str(TWO_STATE).unwrap();
        let e = learn_params().memory(&mdp);
        assert_eq!(
            e.total(),
            50 * EPISODE_RECORD_BYTES * 2 + mdp.num_states() as u64 * mdp.num_actions() as u64 * 16
        );
    }
}
