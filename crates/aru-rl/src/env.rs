//! The environment interface every learner drives, and that the UAV scenarios implement.

use rand::Rng;

/// The outcome of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// State after the step.
    pub next_state: usize,
    /// Reward of the step.
    pub reward: f64,
    /// The episode ended in an absorbing terminal state: learners do not bootstrap.
    pub terminated: bool,
    /// The episode was cut (e.g. a step limit) in a non-terminal state: learners bootstrap
    /// through it as usual, then the episode restarts.
    pub truncated: bool,
}

/// A finite-state, finite-action episodic environment.
///
/// States are `0..num_states()`, actions `0..num_actions()`. By default every action is
/// allowed in every state; an environment that masks actions says which are legal in
/// [`Env::legal_actions`], and the learners then only choose and bootstrap over those. Every random draw comes from the RNG passed in, so a seeded RNG makes a run
/// reproducible. Implementations must not allocate in `step`.
pub trait Env {
    /// Number of states.
    fn num_states(&self) -> usize;
    /// Number of actions.
    fn num_actions(&self) -> usize;
    /// Starts an episode; returns the start state.
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> usize;
    /// Takes `action` in the current state.
    fn step<R: Rng + ?Sized>(&mut self, action: usize, rng: &mut R) -> Step;
    /// The actions legal in `state` as a bit set (bit `a` set: action `a` is legal), at least
    /// one in every state an episode can be in; every action by default. At most 64 actions
    /// can be masked.
    #[inline]
    fn legal_actions(&self, _state: usize) -> u64 {
        u64::MAX
    }
}
