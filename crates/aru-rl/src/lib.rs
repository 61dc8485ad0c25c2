//! Tabular reinforcement learning on finite MDPs. Knows nothing of radios.
//!
//! - [`env`]: the [`Env`] trait every learner drives (the UAV scenarios implement it).
//! - [`mdp`]: [`FiniteMdp`], a validated compact transition model (and an `Env`), with its JSON
//!   file format.
//! - [`dp`]: value iteration, policy iteration, policy evaluation, Q from V, greedy policies,
//!   the gamma = 1 properness check, the maximum expected return.
//! - [`learn`]: Q-learning, SARSA, Expected SARSA, Double Q-learning; epsilon-greedy; the
//!   per-episode metrics and the discount-factor selection of docs/model.md §8; greedy rollouts.
//! - [`schedule`]: alpha and epsilon schedules. [`qtable`]: the Q table.
//! - [`gallery`]: textbook MDPs (gridworld, cliff walk) for tests and benchmarks.
//!
//! Invariants: no I/O, no RNG created here (every draw comes from the `&mut R` passed in), no
//! allocation per learning step.

pub mod dp;
pub mod env;
pub mod gallery;
pub mod horizon;
pub mod learn;
pub mod mdp;
pub mod qtable;
pub mod schedule;

pub use dp::{DpError, DpOptions, Evaluation, Method, Solution, Sweep};
pub use env::{Env, Step};
pub use learn::{
    Algorithm, EpisodeRecord, GammaSelection, LearnConfig, LearnError, LearnOutcome, Rollout,
};
pub use mdp::{FiniteMdp, MdpError, Transition};
pub use qtable::{QTable, full_mask};
pub use schedule::{Schedule, ScheduleKind};

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
