//! The run configuration as typed data: one struct per TOML section. Each library owns its
//! sections (`GridParams` *is* `[grid]`, `PowerModel` is `[energy]`, `MimoParams` is
//! `[mimo]`, ...); the two sections no library owns, `[rl]` (the run: scenario, method,
//! learning, seeds, evaluation) and `[map]` (`aru map`'s defaults), are here. A [`Spec`] is
//! *unchecked*: [`Spec::check`] turns it into a [`crate::Valid`] or lists every violation.
//!
//! No default lives here: every key must be present, and the embedded
//! [`crate::DEFAULT_TOML`] supplies each one exactly once.

use aru_mimo::params::MimoParams;
use aru_params::{Checks, FieldError, Section, in_range, num};
use aru_rl::ScheduleKind;
use aru_scene::SceneFileParams;
use aru_uav::energy::PowerModel;
use aru_uav::grid::GridParams;
use aru_uav::layout::{AreaParams, NodesParams, TowersParams};
use aru_uav::mission::MissionParams;
use aru_uav::scenario::ScenarioKind;
use aru_uav::scene::{Metric, RadioParams};
use aru_uav::uav::UavParams;
use aru_uav::updown::UpDownParams;
use serde::{Deserialize, Serialize};

/// The whole run configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// `[area]`.
    pub area: AreaParams,
    /// `[uav]`.
    pub uav: UavParams,
    /// `[nodes]`.
    pub nodes: NodesParams,
    /// `[towers]`.
    pub towers: TowersParams,
    /// `[radio]`.
    pub radio: RadioParams,
    /// `[map]`.
    pub map: MapParams,
    /// `[rl]`.
    pub rl: RlParams,
    /// `[grid]`.
    pub grid: GridParams,
    /// `[updown]`.
    pub updown: UpDownParams,
    /// `[mission]`.
    pub mission: MissionParams,
    /// `[energy]`: the rotary-wing power model itself.
    pub energy: PowerModel,
    /// `[mimo]`.
    pub mimo: MimoParams,
    /// `[scene]`.
    pub scene: SceneFileParams,
}

/// `[map]`: defaults of `aru map`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapParams {
    /// The metric drawn.
    pub metric: Metric,
    /// Grid spacing, m (a rule with `[area]`).
    pub resolution_m: f64,
}

/// A method: a tabular learner, or dynamic programming on the known model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MethodKind {
    /// Q-learning.
    QLearning,
    /// SARSA.
    Sarsa,
    /// Expected SARSA.
    ExpectedSarsa,
    /// Double Q-learning.
    DoubleQ,
    /// Value iteration on the scenario's known model, the greedy policy then flown.
    Mdp,
}

impl MethodKind {
    /// The name, as typed.
    pub fn name(self) -> &'static str {
        match self {
            Self::QLearning => "q-learning",
            Self::Sarsa => "sarsa",
            Self::ExpectedSarsa => "expected-sarsa",
            Self::DoubleQ => "double-q",
            Self::Mdp => "mdp",
        }
    }
}

/// `[rl]`: the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RlParams {
    /// Scenario of `aru train`.
    pub scenario: ScenarioKind,
    /// Method of `aru train`.
    pub algo: MethodKind,
    /// Episodes per run.
    pub episodes: usize,
    /// Initial learning rate.
    pub alpha: f64,
    /// Its schedule.
    pub alpha_schedule: ScheduleKind,
    /// Its final value (linear, exponential).
    pub alpha_final: f64,
    /// Initial exploration rate.
    pub epsilon: f64,
    /// Its schedule.
    pub epsilon_schedule: ScheduleKind,
    /// Its final value.
    pub epsilon_final: f64,
    /// Episodes of a linear decay; 0 means all episodes.
    pub decay_episodes: usize,
    /// Factor per episode of an exponential decay.
    pub decay_rate: f64,
    /// Discount factor.
    pub gamma: f64,
    /// Initial Q value.
    pub q_init: f64,
    /// Seed of the first run.
    pub seed: u64,
    /// Independent runs.
    pub seeds: usize,
    /// Window W of the running average return.
    pub window: usize,
    /// Threshold Delta of the discount-factor selection.
    pub delta: f64,
    /// Candidates of the discount-factor selection.
    pub gamma_candidates: Vec<f64>,
    /// Greedy evaluation every this many episodes (0: never).
    pub eval_every: usize,
    /// Flights per greedy evaluation.
    pub eval_episodes: usize,
}

impl Section for RlParams {
    type Checked = ();
    fn check(&self) -> Result<(), Vec<FieldError>> {
        let mut c = Checks::new();
        c.count("episodes", self.episodes, 1, 100_000_000);
        if !(self.alpha.is_finite() && self.alpha > 0.0 && self.alpha <= 1.0) {
            c.push(
                "alpha",
                format!("{} is out of range; allowed (0, 1]", num(self.alpha)),
            );
        }
        c.range("alpha_final", self.alpha_final, 0.0, 1.0, "");
        c.range("epsilon", self.epsilon, 0.0, 1.0, "");
        c.range("epsilon_final", self.epsilon_final, 0.0, 1.0, "");
        c.count("decay_episodes", self.decay_episodes, 0, 100_000_000);
        c.range("decay_rate", self.decay_rate, 0.0, 1.0, "");
        c.range("gamma", self.gamma, 0.0, 1.0, "");
        c.range("q_init", self.q_init, -1.0e6, 1.0e6, "");
        c.range("seed", self.seed as f64, 0.0, i64::MAX as f64, "");
        c.count("seeds", self.seeds, 1, 10_000);
        if self.seed.checked_add(self.seeds as u64).is_none() {
            c.push(
                "seed",
                format!("{} + rl.seeds overflows 64 bits", self.seed),
            );
        }
        c.count("window", self.window, 1, 1_000_000);
        c.count("eval_every", self.eval_every, 0, 100_000_000);
        c.count("eval_episodes", self.eval_episodes, 1, 100_000);
        c.range("delta", self.delta, 0.0, 1.0e6, "");
        c.list("gamma_candidates", &self.gamma_candidates, 1, |g| {
            in_range(g, 0.0, 1.0, "")
        });
        c.finish(|| ())
    }
}
