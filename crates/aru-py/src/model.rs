//! What the single and the vector environment share: a checked configuration, the scenario
//! built from it (the same [`World`] `aru train` builds), the geometry of its states, the
//! feature table of `observation="features"` ([`aru_uav::features`]), the flight model
//! ([`aru_uav::energy::FlightMeter`]), and `aru train`'s setup for the exact optimum.
//!
//! The metric the UAV measures at its drawn position after each step is in `info["link_metric"]`.

use crate::config;
use crate::convert::{from_word, word};
use crate::errors::{arg_error, experiment_error};
use aru_config::Valid;
use aru_experiment::scene::build_scene;
use aru_experiment::{Setup, World};
use aru_rl::{Env as _, Step};
use aru_uav::energy::{FlightMeter, PowerModel};
use aru_uav::features::feature_table;
use aru_uav::scenario::ScenarioKind;
use aru_uav::scenario::{Optimum, Scenario};
use pyo3::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::OnceLock;
use toml::Value;

/// What an observation is; its word (`"index"`, `"features"`) is its serde name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Observation {
    /// The state index (`Discrete(num_states)`).
    Index,
    /// The feature vector (`Box(low, high, (7,), float32)`).
    Features,
}

impl Observation {
    pub fn parse(name: &str) -> PyResult<Self> {
        from_word(name).ok_or_else(|| {
            arg_error(
                "observation",
                format!("= {name:?} is not one of: \"index\", \"features\""),
            )
        })
    }

    pub fn name(self) -> PyResult<String> {
        word(&self)
    }
}

/// A built scenario and everything derived from it that does not change during an episode
/// (shared by `Arc` between an environment, its copies and its [`crate::info::ScenarioInfo`]).
pub struct Model {
    pub valid: Valid,
    pub kind: ScenarioKind,
    /// A fresh environment, as `aru train` builds it (cloned for every copy).
    pub world: World,
    pub observation: Observation,
    /// Cell centre `[x_m, y_m, h_m]` of every state.
    pub centres_m: Vec<[f64; 3]>,
    /// `num_states x N_FEATURES`, row-major (empty unless `observation="features"`).
    pub features: Vec<f32>,
    pub speed_mps: f64,
    /// The power model behind the flight's time and energy (`aru train`'s).
    pub power: PowerModel,
    /// The time of a step that goes nowhere (it hovers), s.
    pub hover_time_s: f64,
    pub max_steps: usize,
    /// `aru train`'s run setup (known model, optimum), built on first use: the optimum and
    /// policy returns come from the experiment library's own functions.
    setup: OnceLock<Setup>,
}

impl Model {
    /// Builds scenario `scenario` (`"grid"` or `"updown"`, set as the key `rl.scenario` after
    /// the user's layers and named `origin`) from a `config=` argument.
    pub fn new(
        config: Option<&Bound<'_, PyAny>>,
        scenario: &str,
        origin: &str,
        observation: &str,
    ) -> PyResult<Model> {
        let observation = Observation::parse(observation)?;
        let mut b = config::builder(config)?;
        config::fix(
            &mut b,
            "rl.scenario",
            Value::String(scenario.into()),
            origin.to_string(),
        );
        let valid = config::build(&b)?;
        Self::from_valid(valid, observation)
    }

    pub fn from_valid(valid: Valid, observation: Observation) -> PyResult<Model> {
        let kind = valid.spec().rl.scenario;
        let scene = build_scene(&valid).map_err(|e| experiment_error(&e))?;
        let world = World::build(&valid, kind, &scene).map_err(|e| experiment_error(&e))?;
        let n = world.num_states();
        let centres_m: Vec<[f64; 3]> = (0..n).map(|s| world.centre_m(s)).collect();
        let features = match observation {
            Observation::Features => feature_table(&world),
            Observation::Index => Vec::new(),
        };
        Ok(Model {
            kind,
            centres_m,
            features,
            speed_mps: valid.spec().uav.speed_mps,
            power: valid.power_model(),
            hover_time_s: world.step_time_s(),
            max_steps: Scenario::max_steps(&world),
            world,
            observation,
            valid,
            setup: OnceLock::new(),
        })
    }

    pub fn num_states(&self) -> usize {
        self.centres_m.len()
    }

    pub fn num_actions(&self) -> usize {
        self.world.num_actions()
    }

    /// A flight meter of this scenario, at zero (`aru train`'s flight along the cell centres).
    pub fn flight_meter(&self) -> FlightMeter {
        FlightMeter::new(self.power, self.speed_mps, self.hover_time_s)
    }

    /// `aru train`'s setup of this configuration (built once, on first use).
    pub fn setup(&self) -> PyResult<&Setup> {
        if let Some(s) = self.setup.get() {
            return Ok(s);
        }
        let episodes = self.valid.spec().rl.episodes;
        let s = Setup::with_scene(&self.valid, self.kind, episodes, self.world.scene())
            .map_err(|e| experiment_error(&e))?;
        Ok(self.setup.get_or_init(|| s))
    }

    /// The best expected undiscounted return from A within the step limit, as `aru train`
    /// reports it (exact, a lower bound, or unknown).
    pub fn optimum(&self) -> PyResult<Optimum> {
        Ok(self.setup()?.optimum.clone())
    }

    /// The expected undiscounted return from A within the step limit of the deterministic
    /// policy `actions[state]`: the scenario's own policy return on `aru train`'s known model,
    /// the function `aru_experiment::run::policy_expected_return` reports with.
    pub fn policy_return(&self, actions: &[usize]) -> PyResult<f64> {
        let setup = self.setup()?;
        Ok(setup.world.policy_return(&setup.known, actions))
    }

    /// Checks an action number.
    #[inline]
    pub fn check_action(&self, action: i64) -> PyResult<usize> {
        let na = self.num_actions();
        if action < 0 || action as u64 >= na as u64 {
            return Err(arg_error(
                "action",
                format!("{action} is out of range; allowed 0 to {}", na - 1),
            ));
        }
        Ok(action as usize)
    }
}

/// One step's outcome with what the info carries.
pub struct Outcome {
    pub step: Step,
    pub metric: f64,
    pub position_m: [f64; 3],
}

/// Steps `world` from `state` with `action`, adding the move to `meter`.
#[inline]
pub fn step_world<R: rand::Rng + ?Sized>(
    model: &Model,
    world: &mut World,
    state: usize,
    action: usize,
    meter: &mut FlightMeter,
    rng: &mut R,
) -> Outcome {
    let step = world.step(action, rng);
    meter.add(model.centres_m[state], model.centres_m[step.next_state]);
    Outcome {
        step,
        metric: world.last_metric(),
        position_m: world.position_m(),
    }
}
