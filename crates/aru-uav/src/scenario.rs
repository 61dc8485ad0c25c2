//! What every scenario offers beyond the [`Env`] contract the learners drive: its known model
//! for dynamic programming, the geometry of its states for figures, its start and goal, and
//! the shortest flight from A to B. The experiment runner works with any [`Scenario`]; a new
//! scenario is a new module implementing it.

use crate::cells::KnownModel;
use crate::reward::RewardRule;
use crate::scene::{Metric, Scene};
use aru_rl::horizon::{BestReturn, OptimumMethod, best_return, policy_return};
use aru_rl::{Env, FiniteMdp};
use serde::{Deserialize, Serialize};

/// Which scenario a run flies (`rl.scenario`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ScenarioKind {
    /// Scenario 1, the gridworld (docs/model.md §6).
    Grid,
    /// Scenario 2, the up/down MDP (docs/model.md §7).
    Updown,
    /// Scenario 3, the mission with a budget over ground users (docs/model.md §11).
    Mission,
}

impl ScenarioKind {
    /// The name, as typed.
    pub fn name(self) -> &'static str {
        match self {
            Self::Grid => "grid",
            Self::Updown => "updown",
            Self::Mission => "mission",
        }
    }
}

/// What a number called the optimum is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OptimumKind {
    /// The exact best expected return of the environment the learners train in.
    Exact,
    /// The best return found (a baseline or a method): the optimum is at least this.
    LowerBound,
    /// Not computed (too large for the work budget).
    Unknown,
}

/// The best expected return from A within the step limit, and what it is.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Optimum {
    /// The value (NaN when unknown).
    pub value: f64,
    /// Exact, a lower bound, or unknown.
    pub kind: OptimumKind,
    /// How it was found.
    pub method: String,
}

impl Optimum {
    /// From the known model when it is the environment in expectation.
    pub fn of_known_model(known: &FiniteMdp, horizon: usize, max_work: u64) -> Optimum {
        match best_return(known, horizon, max_work) {
            Some(BestReturn { value, method }) => Optimum {
                value,
                kind: OptimumKind::Exact,
                method: match method {
                    OptimumMethod::Acyclic => "value iteration (acyclic known model)",
                    OptimumMethod::ShortestPath => {
                        "value iteration (proper shortest-path known model, path within the step limit)"
                    }
                    OptimumMethod::BackwardInduction => "backward induction over the step limit",
                }
                .into(),
            },
            None => Optimum {
                value: f64::NAN,
                kind: OptimumKind::Unknown,
                method: "over the work budget".into(),
            },
        }
    }
}

/// A scenario of the aerial radio unit: an environment with a known model and a geometry.
pub trait Scenario: Env + Clone + Send + Sync {
    /// The scenario's name, as typed in `rl.scenario` (`grid`, `updown`, `mission`).
    fn name(&self) -> &'static str;
    /// The scene the UAV flies over.
    fn scene(&self) -> &Scene;
    /// The scene's link metric behind the reward; `None` when the scenario has its own (the
    /// mission's user metric), named by [`Scenario::metric_name`].
    fn metric(&self) -> Option<Metric>;
    /// The name of the metric behind the reward.
    fn metric_name(&self) -> &'static str {
        self.metric().map_or("metric", Metric::name)
    }
    /// Its unit.
    fn metric_unit(&self) -> &'static str {
        self.metric().map_or("", Metric::unit)
    }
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
    /// The gridworld's reward rule, where the scenario has one.
    fn rule(&self) -> Option<RewardRule>;
    /// The reward rule's name (`markov`, `paper`, `mission`).
    fn rule_name(&self) -> &'static str {
        self.rule().map_or("none", RewardRule::name)
    }
    /// The time of one step, s: a step that goes nowhere hovers that long.
    fn step_time_s(&self) -> f64;
    /// The state's place in a plan of the scenario, `(column, row, layer)`, for text and
    /// figures: the gridworld's cell and level; the up/down MDP's column and lateral position.
    fn plan_cell(&self, state: usize) -> (usize, usize, usize);
    /// Columns and rows of that plan.
    fn plan_shape(&self) -> (usize, usize);
    /// Whether the known model is this environment in expectation (then its optimum and a
    /// policy's return on it are exact).
    fn known_model_is_exact(&self) -> bool {
        true
    }
    /// The best expected return from A within the step limit. By default from the known
    /// model; a scenario whose known model is not exact overrides it.
    fn optimum(&self, known: &FiniteMdp, max_work: u64) -> Optimum {
        Optimum::of_known_model(known, self.max_steps(), max_work)
    }
    /// The exact expected return of a deterministic policy (one action per state) from A
    /// within the step limit. By default on the known model.
    fn policy_return(&self, known: &FiniteMdp, policy: &[usize]) -> f64 {
        policy_return(known, policy, self.max_steps())
    }
    /// A hand-written baseline and its exact expected return, where the scenario has one
    /// (the gridworld's boustrophedon sweep under the `paper` rule).
    fn baseline(&self) -> Option<(&'static str, f64)> {
        None
    }
}
