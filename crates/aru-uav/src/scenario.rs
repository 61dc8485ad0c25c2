//! What every scenario offers beyond the [`Env`] contract the learners drive: its known model
//! for dynamic programming, the geometry of its states for figures, its start and goal, and
//! the shortest flight from A to B. The experiment runner works with any [`Scenario`]; a new
//! scenario is a new module implementing it.

use crate::cells::KnownModel;
use crate::scene::{Metric, Scene};
use aru_rl::Env;

/// A scenario of the aerial radio unit: an environment with a known model and a geometry.
pub trait Scenario: Env + Clone + Send + Sync {
    /// The scenario's name, as typed in `rl.scenario` (`grid`, `updown`).
    fn name(&self) -> &'static str;
    /// The scene the UAV flies over.
    fn scene(&self) -> &Scene;
    /// The link metric behind the reward.
    fn metric(&self) -> Metric;
    /// The names of the actions, indexed by action number.
    fn action_names(&self) -> &'static [&'static str];
    /// The known model: every transition with its probability and expected reward.
    fn known_model(&self) -> KnownModel;
    /// The centre `[x_m, y_m, h_m]` of a state's cell.
    fn centre_m(&self, state: usize) -> [f64; 3];
    /// The step limit of an episode.
    fn max_steps(&self) -> usize;
    /// A's state.
    fn start_state(&self) -> usize;
    /// Whether `state` is B.
    fn is_goal(&self, state: usize) -> bool;
    /// B's centre `[x_m, y_m, h_m]` (for figures).
    fn goal_centre_m(&self) -> [f64; 3];
    /// The fewest steps from A to B.
    fn shortest_steps(&self) -> usize;
    /// The expected metric of every state, in state order.
    fn expected_metric(&self) -> &[f64];
    /// The expected reward of every state's cell, in state order.
    fn expected_reward(&self) -> &[f64];
    /// The UAV's position after the last step (the cell centre after a reset).
    fn position_m(&self) -> [f64; 3];
    /// The metric at [`Scenario::position_m`] after the last step (NaN after a reset).
    fn last_metric(&self) -> f64;
    /// The cell edges along x and y, m (for figures).
    fn cell_edges_m(&self) -> (Vec<f64>, Vec<f64>);
}
