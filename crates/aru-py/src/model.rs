//! What the single and the vector environment share: a checked configuration, the scenario
//! built from it (the same [`World`] `aru train` builds), the geometry of its states, the
//! feature table of `observation="features"`, the flight model, and the known model for the
//! exact optimum.
//!
//! **Features** (`observation="features"`, float32, every entry in `[0, 1]` or `[-1, 1]`) are
//! a deterministic function of the state, so they are Markov whenever the cell state is, and a
//! policy over them is a policy over states whose expected return the known model gives exactly:
//!
//! | index | name | value |
//! |---|---|---|
//! | 0 | `x` | the cell centre's x over the area's width, [0, 1] |
//! | 1 | `y` | the cell centre's y over the area's depth, [0, 1] |
//! | 2 | `altitude` | `(h - h_min) / (h_max - h_min)` over the scenario's levels (0 with one), [0, 1] |
//! | 3 | `distance_to_goal` | horizontal distance from the cell centre to B's centre over the area's diagonal, [0, 1] |
//! | 4 | `link_metric` | the cell's expected link metric, min-max over every state's (0 if all equal), [0, 1] |
//! | 5, 6 | `tower_dx`, `tower_dy` | the horizontal unit vector from the cell centre to its associated tower (lowest path loss), [-1, 1] (0, 0 above the tower) |
//!
//! The metric the UAV measures at its drawn position after each step is in `info["link_metric"]`.

use crate::config;
use crate::errors::{arg_error, experiment_error};
use aru_config::Valid;
use aru_experiment::run::policy_expected_return;
use aru_experiment::scene::build_scene;
use aru_experiment::{Setup, World};
use aru_rl::{Env as _, QTable, Step};
use aru_uav::energy::PowerModel;
use aru_uav::scenario::ScenarioKind;
use aru_uav::scenario::{Optimum, Scenario};
use pyo3::prelude::*;
use std::sync::{Arc, OnceLock};
use toml::Value;

/// Number of features of `observation="features"`.
pub const N_FEATURES: usize = 7;
/// Their names, in order.
pub const FEATURE_NAMES: [&str; N_FEATURES] = [
    "x",
    "y",
    "altitude",
    "distance_to_goal",
    "link_metric",
    "tower_dx",
    "tower_dy",
];
/// Lower bounds of the features.
pub const FEATURE_LOW: [f32; N_FEATURES] = [0.0, 0.0, 0.0, 0.0, 0.0, -1.0, -1.0];
/// Upper bounds of the features.
pub const FEATURE_HIGH: [f32; N_FEATURES] = [1.0; N_FEATURES];

/// What an observation is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Observation {
    /// The state index (`Discrete(num_states)`).
    Index,
    /// The feature vector (`Box(low, high, (7,), float32)`).
    Features,
}

impl Observation {
    pub fn parse(name: &str) -> PyResult<Self> {
        match name {
            "index" => Ok(Self::Index),
            "features" => Ok(Self::Features),
            other => Err(arg_error(
                "observation",
                format!("= {other:?} is not one of: \"index\", \"features\""),
            )),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Index => "index",
            Self::Features => "features",
        }
    }
}

/// A built scenario and everything derived from it that does not change during an episode.
#[derive(Clone)]
pub struct Model {
    pub valid: Valid,
    pub kind: ScenarioKind,
    /// A fresh environment, as `aru train` builds it (cloned for every copy).
    pub world: World,
    pub observation: Observation,
    /// Cell centre `[x_m, y_m, h_m]` of every state.
    pub centres_m: Vec<[f64; 3]>,
    /// `num_states x N_FEATURES`, row-major.
    pub features: Vec<f32>,
    pub speed_mps: f64,
    /// The power model behind the flight's time and energy (`aru train`'s).
    pub power: PowerModel,
    /// The time of a step that goes nowhere (it hovers), s.
    pub hover_time_s: f64,
    pub max_steps: usize,
    /// `aru train`'s run setup (known model, optimum), built on first use: the optimum and
    /// policy returns come from the experiment library's own functions.
    setup: Arc<OnceLock<Setup>>,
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
        let speed_mps = valid.spec().uav.speed_mps;
        let power = valid.power_model();
        let hover_time_s = world.step_time_s();
        let max_steps = Scenario::max_steps(&world);
        let mut m = Model {
            kind,
            world,
            observation,
            centres_m,
            features: Vec::new(),
            speed_mps,
            power,
            hover_time_s,
            max_steps,
            valid,
            setup: Arc::new(OnceLock::new()),
        };
        if observation == Observation::Features {
            m.features = m.feature_table();
        }
        Ok(m)
    }

    pub fn num_states(&self) -> usize {
        self.centres_m.len()
    }

    pub fn num_actions(&self) -> usize {
        self.world.num_actions()
    }

    /// The feature table (see the module docs).
    pub fn feature_table(&self) -> Vec<f32> {
        let scene = self.world.scene();
        let (x_m, y_m) = (scene.layout.x_m, scene.layout.y_m);
        let diagonal_m = x_m.hypot(y_m);
        let (h_lo, h_hi) = self
            .centres_m
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| {
                (lo.min(c[2]), hi.max(c[2]))
            });
        let metric = self.world.expected_metric();
        let (m_lo, m_hi) = metric
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &m| {
                (lo.min(m), hi.max(m))
            });
        let goal = self.world.goal_centre_m();
        let unit = |v: f64, lo: f64, hi: f64| {
            if hi > lo {
                ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
            } else {
                0.0
            }
        };
        let mut out = Vec::with_capacity(self.num_states() * N_FEATURES);
        for (s, c) in self.centres_m.iter().enumerate() {
            let (tower, _) = scene.fronthaul(*c);
            let t = scene.layout.towers_m[tower];
            let (dx, dy) = (t[0] - c[0], t[1] - c[1]);
            let d = dx.hypot(dy);
            let (ux, uy) = if d > 1e-9 {
                (dx / d, dy / d)
            } else {
                (0.0, 0.0)
            };
            let to_goal_m = (goal[0] - c[0]).hypot(goal[1] - c[1]);
            let row = [
                unit(c[0], 0.0, x_m),
                unit(c[1], 0.0, y_m),
                unit(c[2], h_lo, h_hi),
                unit(to_goal_m, 0.0, diagonal_m),
                unit(metric[s], m_lo, m_hi),
                ux.clamp(-1.0, 1.0),
                uy.clamp(-1.0, 1.0),
            ];
            out.extend(row.iter().map(|&v| v as f32));
        }
        out
    }

    /// The length (m), time (s) and energy (J) of the move between two states' cell centres:
    /// `PowerModel::step_energy_j`, the term `PowerModel::flight` sums for the flight `aru
    /// train` reports (along the cell centres, in the same order, so the sums are equal).
    #[inline]
    pub fn segment(&self, from: usize, to: usize) -> (f64, f64, f64) {
        let (a, b) = (self.centres_m[from], self.centres_m[to]);
        let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let length_m = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let (energy_j, time_s) = self
            .power
            .step_energy_j(a, b, self.speed_mps, self.hover_time_s);
        (length_m, time_s, energy_j)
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
    /// policy `actions[state]`, through `aru_experiment::run::policy_expected_return` (the
    /// function `aru train` reports with).
    pub fn policy_return(&self, actions: &[usize]) -> PyResult<f64> {
        let (n, na) = (self.num_states(), self.num_actions());
        // The greedy policy of a one-hot table is `actions` (ties go to the lowest action,
        // and every other entry is 0 < 1).
        let mut q = QTable::new(n, na, 0.0);
        for (s, &a) in actions.iter().enumerate() {
            q.set(s, a, 1.0);
        }
        Ok(policy_expected_return(self.setup()?, &q))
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

/// The episode's flight so far, along the cell centres.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FlightSoFar {
    pub length_m: f64,
    pub time_s: f64,
    pub energy_j: f64,
}

/// Slots of a [`MoveCache`].
const MOVE_SLOTS: usize = 8;

/// The length, time and energy of the last few distinct moves, keyed by the exact bits of the
/// displacement between the two cell centres. [`Model::segment`] depends on nothing else, so a
/// hit returns the very value it would compute; a gridworld has a handful of distinct moves,
/// so the power model is evaluated a handful of times instead of once per step.
#[derive(Debug, Clone, Default)]
pub struct MoveCache {
    keys: [[u64; 3]; MOVE_SLOTS],
    values: [(f64, f64, f64); MOVE_SLOTS],
    len: usize,
    next: usize,
}

impl MoveCache {
    /// [`Model::segment`]`(from, to)`.
    #[inline]
    pub fn segment(&mut self, model: &Model, from: usize, to: usize) -> (f64, f64, f64) {
        let (a, b) = (model.centres_m[from], model.centres_m[to]);
        let key = [
            (b[0] - a[0]).to_bits(),
            (b[1] - a[1]).to_bits(),
            (b[2] - a[2]).to_bits(),
        ];
        if let Some(i) = self.keys[..self.len].iter().position(|k| *k == key) {
            return self.values[i];
        }
        let v = model.segment(from, to);
        let i = self.next;
        self.keys[i] = key;
        self.values[i] = v;
        self.len = (self.len + 1).min(MOVE_SLOTS);
        self.next = (i + 1) % MOVE_SLOTS;
        v
    }
}

/// Steps `world` from `state` with `action`, adding the move to `flight`.
#[inline]
pub fn step_world<R: rand::Rng + ?Sized>(
    model: &Model,
    world: &mut World,
    state: usize,
    action: usize,
    flight: &mut FlightSoFar,
    moves: &mut MoveCache,
    rng: &mut R,
) -> Outcome {
    let step = world.step(action, rng);
    let (l, t, e) = moves.segment(model, state, step.next_state);
    flight.length_m += l;
    flight.time_s += t;
    flight.energy_j += e;
    Outcome {
        step,
        metric: world.last_metric(),
        position_m: world.position_m(),
    }
}
