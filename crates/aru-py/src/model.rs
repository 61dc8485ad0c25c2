//! What the single and the vector environment share: a checked configuration, the scenario
//! built from it (the same [`World`] `aru train` builds), the geometry of its states, the
//! feature table of `observation="features"` ([`aru_uav::features`], with the moves left for
//! the mission), the legal actions of a state (`info["action_mask"]`), the flight model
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
use aru_uav::features::{FEATURE_HIGH, FEATURE_LOW, FEATURE_NAMES, N_FEATURES, feature_table};
use aru_uav::scenario::ScenarioKind;
use aru_uav::scenario::{Optimum, Scenario};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::OnceLock;
use toml::Value;

/// What an observation is; its word (`"index"`, `"features"`, `"index-time"`,
/// `"features-time"`) is its serde name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Observation {
    /// The state index (`Discrete(num_states)`).
    Index,
    /// The feature vector (`Box(low, high, (7,), float32)`; 8 for the mission).
    Features,
    /// The state and the steps taken `t`: `t * num_states + state`
    /// (`Discrete(num_states * (max_steps + 1))`), so a time-dependent optimum is reachable.
    IndexTime,
    /// The features and an eighth, `steps_left = (max_steps - t) / max_steps`.
    FeaturesTime,
}

impl Observation {
    pub fn parse(name: &str) -> PyResult<Self> {
        from_word(name).ok_or_else(|| {
            arg_error(
                "observation",
                format!(
                    "= {name:?} is not one of: \"index\", \"features\", \"index-time\", \"features-time\""
                ),
            )
        })
    }

    pub fn name(self) -> PyResult<String> {
        word(&self)
    }

    /// Whether the observation is built from the feature table.
    pub fn uses_features(self) -> bool {
        matches!(self, Observation::Features | Observation::FeaturesTime)
    }

    /// Whether the observation carries the steps taken.
    pub fn has_time(self) -> bool {
        matches!(self, Observation::IndexTime | Observation::FeaturesTime)
    }
}

/// The name of the time-aware observations' extra feature.
pub const STEPS_LEFT: &str = "steps_left";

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
    /// The features' names, bounds and table ([`Features`]; the table is empty unless
    /// `observation="features"`).
    pub features: Features,
    /// Every action's bit.
    pub full_mask: u64,
    /// The legal actions of every state of `world` (its bit set), looked up at every step
    /// of every copy that shares it.
    legal: Vec<u64>,
    /// Whether some state has an action that is not legal (the mission with
    /// `mission.invalid_moves = "masked"`).
    pub masks_actions: bool,
    pub speed_mps: f64,
    /// The power model behind the flight's time and energy (`aru train`'s).
    pub power: PowerModel,
    /// The time of a step that goes nowhere (it hovers), s.
    pub hover_time_s: f64,
    pub max_steps: usize,
    /// `aru train`'s run setup (known model, optimum), built on first use: the optimum and
    /// policy returns come from the experiment library's own functions.
    setup: OnceLock<Setup>,
    /// [`Model::stationary`], computed on first use.
    stationary: OnceLock<Option<aru_rl::horizon::Stationary>>,
}

impl Model {
    /// Builds scenario `scenario` (`"grid"` or `"updown"`, set as the key `rl.scenario` after
    /// the user's layers and named `origin`) from a `config=` argument.
    ///
    /// `max_steps` (Gymnasium's `max_episode_steps`) sets the scenario's own step limit after
    /// the user's layers: `grid.max_steps`, or the mission's budget `mission.budget_moves`
    /// (with `mission.budget_j = 0`); the up/down MDP's episodes last `updown.columns` steps,
    /// so another value is refused there.
    pub fn new(
        config: Option<&Bound<'_, PyAny>>,
        scenario: &str,
        origin: &str,
        observation: &str,
        max_steps: Option<i64>,
    ) -> PyResult<Model> {
        let observation = Observation::parse(observation)?;
        let mut b = config::builder(config)?;
        config::fix(
            &mut b,
            "rl.scenario",
            Value::String(scenario.into()),
            origin.to_string(),
        );
        let label = |k: i64| format!("max_episode_steps={k}");
        if let Some(k) = max_steps {
            if k < 1 {
                return Err(arg_error(
                    "max_episode_steps",
                    format!("= {k} is out of range; allowed 1 or more (or None: aru's own limit)"),
                ));
            }
            match scenario {
                "grid" => config::fix(&mut b, "grid.max_steps", Value::Integer(k), label(k)),
                "mission" => {
                    config::fix(&mut b, "mission.budget_moves", Value::Integer(k), label(k));
                    config::fix(&mut b, "mission.budget_j", Value::Float(0.0), label(k));
                }
                _ => {}
            }
        }
        let valid = config::build(&b)?;
        let model = Self::from_valid(valid, observation)?;
        if let Some(k) = max_steps
            && k as u64 != model.max_steps as u64
        {
            return Err(arg_error(
                "max_episode_steps",
                format!(
                    "= {k}: the {} scenario's episodes last {} steps (updown.columns); set that key instead",
                    model.kind.name(),
                    model.max_steps
                ),
            ));
        }
        Ok(model)
    }

    pub fn from_valid(valid: Valid, observation: Observation) -> PyResult<Model> {
        let kind = valid.spec().rl.scenario;
        let scene = build_scene(&valid).map_err(|e| experiment_error(&e))?;
        let world = World::build(&valid, kind, &scene).map_err(|e| experiment_error(&e))?;
        let n = world.num_states();
        let centres_m: Vec<[f64; 3]> = (0..n).map(|s| world.centre_m(s)).collect();
        if observation.has_time() && kind == ScenarioKind::Mission {
            return Err(arg_error(
                "observation",
                format!(
                    "= {:?}: the mission's observations carry the moves made already (\"index\" is t * cells + cell, \"features\" ends with moves_left); use \"index\" or \"features\"",
                    observation.name()?
                ),
            ));
        }
        let mut features = Features::of(&world, observation.uses_features());
        if observation == Observation::FeaturesTime {
            features.names.push(STEPS_LEFT);
            features.low.push(0.0);
            features.high.push(1.0);
        }
        let na = world.num_actions();
        let full_mask = if na >= 64 { u64::MAX } else { (1u64 << na) - 1 };
        let legal: Vec<u64> = (0..n).map(|s| world.legal_actions(s) & full_mask).collect();
        let masks_actions = legal.iter().any(|&m| m != full_mask);
        Ok(Model {
            kind,
            centres_m,
            features,
            full_mask,
            legal,
            masks_actions,
            speed_mps: valid.spec().uav.speed_mps,
            power: valid.power_model(),
            hover_time_s: world.step_time_s(),
            max_steps: Scenario::max_steps(&world),
            world,
            observation,
            valid,
            setup: OnceLock::new(),
            stationary: OnceLock::new(),
        })
    }

    pub fn num_states(&self) -> usize {
        self.centres_m.len()
    }

    pub fn num_actions(&self) -> usize {
        self.world.num_actions()
    }

    /// The `"index-time"` observation of state `s` after `t` steps: `t * num_states + s`.
    #[inline]
    pub fn time_index(&self, s: usize, t: usize) -> usize {
        t.min(self.max_steps) * self.num_states() + s
    }

    /// The `"features-time"` feature `steps_left` after `t` steps: `(max_steps - t) /
    /// max_steps`.
    #[inline]
    pub fn steps_left(&self, t: usize) -> f32 {
        (self.max_steps.saturating_sub(t) as f64 / self.max_steps.max(1) as f64) as f32
    }

    /// The number of observations of `"index"` / `"index-time"`.
    pub fn num_observations(&self) -> usize {
        if self.observation.has_time() {
            self.num_states() * (self.max_steps + 1)
        } else {
            self.num_states()
        }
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

    /// Whether a stationary policy attains the optimum (`aru_rl::horizon::stationary_optimum`
    /// on `aru train`'s known model over the step limit), where the known model is exact
    /// (`None` under the gridworld's `paper` rule, or beyond the work limit of the optimum).
    pub fn stationary(&self) -> PyResult<Option<&aru_rl::horizon::Stationary>> {
        if let Some(s) = self.stationary.get() {
            return Ok(s.as_ref());
        }
        let setup = self.setup()?;
        let st = if !setup.world.known_model_is_exact() || !setup.optimum.value.is_finite() {
            None
        } else {
            aru_rl::horizon::stationary_optimum(
                &setup.known,
                self.max_steps,
                setup.optimum.value,
                aru_rl::horizon::DEFAULT_MAX_WORK,
            )
        };
        Ok(self.stationary.get_or_init(|| st).as_ref())
    }

    /// `aru train`'s setup where its known model is the environment in expectation (every
    /// scenario but the gridworld's `paper` rule, whose reward depends on the cells visited):
    /// what the exact values and policies below are computed on.
    pub fn exact_setup(&self, what: &str) -> PyResult<&Setup> {
        let setup = self.setup()?;
        if !setup.world.known_model_is_exact() {
            return Err(arg_error(
                "grid.reward_rule",
                format!(
                    "= \"paper\": {what} needs a known model that is the environment in expectation, and the paper rule's reward depends on the cells visited (use \"markov\")"
                ),
            ));
        }
        Ok(setup)
    }

    /// The legal actions of `state` as a bit set (bit `a`: action `a` is legal).
    #[inline]
    pub fn legal_mask(&self, world: &World, state: usize) -> u64 {
        if std::ptr::eq(world, &self.world)
            && let Some(&m) = self.legal.get(state)
        {
            return m;
        }
        world.legal_actions(state) & self.full_mask
    }

    /// Writes the bit set `bits` as one `0`/`1` per action into `out` (`num_actions` long).
    #[inline]
    pub fn write_mask(bits: u64, out: &mut [i8]) {
        for (a, m) in out.iter_mut().enumerate() {
            *m = (bits >> a & 1) as i8;
        }
    }

    /// Whether `action` is legal in `state`.
    #[inline]
    pub fn is_legal(&self, world: &World, state: usize, action: usize) -> bool {
        self.legal_mask(world, state) >> action & 1 == 1
    }

    /// The error of an action that is not legal in `state` (a masked move of the mission,
    /// which the environment would otherwise take as a refused move that ends the flight with
    /// `aru_uav::mission::REFUSED_MOVE_REWARD`), naming it and the legal ones. `what` names
    /// the action as the message starts (`"action 1"`, `"actions[3] = 1"`), `whose` the state
    /// (`""`, `" of copy 3"`).
    #[cold]
    pub fn illegal_action(
        &self,
        world: &World,
        state: usize,
        action: usize,
        what: &str,
        whose: &str,
    ) -> PyErr {
        let legal = self.legal_mask(world, state);
        let names = world.action_names();
        let name = |a: usize| format!("{a} ({})", names.get(a).copied().unwrap_or("?"));
        let allowed: Vec<String> = (0..self.num_actions())
            .filter(|&a| legal >> a & 1 == 1)
            .map(name)
            .collect();
        let place = match world {
            World::Mission(m) => {
                let (ix, iy, t) = m.cell_of(state);
                format!(" (cell [{ix}, {iy}] after {t} of {} moves)", m.budget())
            }
            _ => String::new(),
        };
        PyValueError::new_err(format!(
            "{what} ({}) is not legal in state {state}{whose}{place}: the legal actions there \
             are {} (info[\"action_mask\"], action_masks())",
            names.get(action).copied().unwrap_or("?"),
            allowed.join(", ")
        ))
    }

    /// Refuses a step once the flight has ended, for a scenario that cannot go on after its
    /// end (the mission: a state past its budget does not exist).
    #[inline]
    pub fn check_not_ended(&self, ended: bool, whose: &str) -> PyResult<()> {
        if ended && self.kind == ScenarioKind::Mission {
            return Err(pyo3::exceptions::PyRuntimeError::new_err(format!(
                "the mission's flight{whose} has ended: call reset() to fly again"
            )));
        }
        Ok(())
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

/// The name of the mission's eighth feature.
pub const MOVES_LEFT: &str = "moves_left";

/// The features of `observation="features"`: [`aru_uav::features`]' seven of every state
/// (a function of the state's cell), and for the mission an eighth, `moves_left`, the moves
/// left over the budget `(T - t) / T` (0 in the refused state), so that the features determine
/// the state `(cell, t)` as its index does. A feature that is NaN (the metric of a blocked cell
/// or of the refused state, which no flight enters) is 0.
#[derive(Debug, Clone)]
pub struct Features {
    /// Features per state.
    pub dim: usize,
    pub names: Vec<&'static str>,
    pub low: Vec<f32>,
    pub high: Vec<f32>,
    /// `num_states x dim`, row-major (empty when not built).
    pub table: Vec<f32>,
}

impl Features {
    /// The features of `world`, with the table when `table`.
    pub fn of(world: &World, table: bool) -> Features {
        let mut names = FEATURE_NAMES.to_vec();
        let mut low = FEATURE_LOW.to_vec();
        let mut high = FEATURE_HIGH.to_vec();
        if let World::Mission(_) = world {
            names.push(MOVES_LEFT);
            low.push(0.0);
            high.push(1.0);
        }
        let mut f = Features {
            dim: names.len(),
            names,
            low,
            high,
            table: Vec::new(),
        };
        if table {
            f.table = f.build(world);
        }
        f
    }

    /// The table of every state of `world`.
    pub fn build(&self, world: &World) -> Vec<f32> {
        let base = feature_table(world);
        let World::Mission(m) = world else {
            return base;
        };
        let budget = m.budget();
        let mut out = Vec::with_capacity(world.num_states() * self.dim);
        for (s, row) in base.chunks_exact(N_FEATURES).enumerate() {
            out.extend(row.iter().map(|&v| if v.is_nan() { 0.0 } else { v }));
            let (_, _, t) = m.cell_of(s);
            let left = budget.saturating_sub(t) as f64 / budget as f64;
            out.push(left as f32);
        }
        out
    }

    /// The length of a feature observation (the table's row, and `steps_left` for
    /// `"features-time"`).
    #[inline]
    pub fn obs_dim(&self) -> usize {
        self.names.len()
    }

    /// The features of state `s` (built table only).
    #[inline]
    pub fn row(&self, s: usize) -> &[f32] {
        &self.table[s * self.dim..(s + 1) * self.dim]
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
