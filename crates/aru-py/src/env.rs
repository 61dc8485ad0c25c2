//! `aru._aru.Env`: one scenario environment with its own random stream, the engine behind
//! `aru.UavEnv` (the Gymnasium class in `python/aru/envs.py`).
//!
//! **Random streams.** Every draw of an episode (the in-cell positions, the wind slips) comes
//! from one Xoshiro256++ stream, `aru_experiment::rng::stream_rng(seed, stream)`: `seed(S,
//! "learning")` gives exactly the stream `aru train --seed S` learns on, `"evaluation"` the one
//! its greedy flight is flown on. A reset does not reseed (and the scenarios draw nothing on
//! reset), so the episodes after `seed(S)` are the episodes `aru train` runs on seed S, and an
//! agent that draws its own random numbers from [`Env::draw_random`] / [`Env::draw_below`] in
//! the learner's order reproduces the Rust learner draw for draw.

use crate::config;
use crate::errors::arg_error;
use crate::model::{
    FEATURE_NAMES, FlightSoFar, Model, MoveCache, N_FEATURES, Observation, step_world,
};
use crate::render;
use aru_experiment::rng::{ExpRng, Stream, stream_rng};
use aru_rl::Env as _;
use aru_uav::scenario::Scenario;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rand::RngExt;

/// One known-model transition: `(state, action, next_state, probability, reward)`.
type Transition = (usize, usize, usize, f64, f64);

/// What `step` returns: `(obs, reward, terminated, truncated, info)`.
type StepResult<'py> = (Bound<'py, PyAny>, f64, bool, bool, Bound<'py, PyDict>);

/// Parses a stream name.
pub fn stream(name: &str) -> PyResult<Stream> {
    match name {
        "learning" => Ok(Stream::Learning),
        "evaluation" => Ok(Stream::Evaluation),
        other => Err(arg_error(
            "stream",
            format!("= {other:?} is not one of: \"learning\", \"evaluation\""),
        )),
    }
}

/// One environment.
#[pyclass(module = "aru._aru", name = "Env")]
#[derive(Clone)]
pub struct Env {
    pub model: Model,
    world: aru_experiment::World,
    rng: Option<ExpRng>,
    state: usize,
    flight: FlightSoFar,
    moves: MoveCache,
    return_: f64,
    steps: usize,
    ended: bool,
    started: bool,
    /// States visited this episode, A first (for render).
    path: Vec<usize>,
    renderer: render::Cache,
}

impl Env {
    fn obs<'py>(&self, py: Python<'py>, s: usize) -> PyResult<Bound<'py, PyAny>> {
        Ok(match self.model.observation {
            Observation::Index => s.into_pyobject(py)?.into_any(),
            Observation::Features => {
                let row = &self.model.features[s * N_FEATURES..(s + 1) * N_FEATURES];
                PyArray1::from_slice(py, row).into_any()
            }
        })
    }

    fn info<'py>(
        &self,
        py: Python<'py>,
        metric: f64,
        pos: [f64; 3],
    ) -> PyResult<Bound<'py, PyDict>> {
        let f = self.flight;
        let d = PyDict::new(py);
        d.set_item("state", self.state)?;
        d.set_item("link_metric", metric)?;
        d.set_item("position_m", PyArray1::from_slice(py, &pos))?;
        d.set_item("flight_length_m", f.length_m)?;
        d.set_item("flight_time_s", f.time_s)?;
        d.set_item("energy_j", f.energy_j)?;
        Ok(d)
    }

    fn rng(&mut self) -> PyResult<&mut ExpRng> {
        self.rng.as_mut().ok_or_else(|| {
            PyRuntimeError::new_err("the environment has no seed yet: call seed() first")
        })
    }
}

#[pymethods]
impl Env {
    /// `Env(scenario, config=None, observation="index", origin=None)`.
    #[new]
    #[pyo3(signature = (scenario, config=None, observation="index", origin=None))]
    fn new(
        scenario: &str,
        config: Option<&Bound<'_, PyAny>>,
        observation: &str,
        origin: Option<&str>,
    ) -> PyResult<Self> {
        let origin = origin
            .map(str::to_string)
            .unwrap_or_else(|| format!("scenario={scenario:?}"));
        let model = Model::new(config, scenario, &origin, observation)?;
        let world = model.world.clone();
        let state = world.start_state();
        Ok(Env {
            model,
            world,
            rng: None,
            state,
            flight: FlightSoFar::default(),
            moves: MoveCache::default(),
            return_: 0.0,
            steps: 0,
            ended: false,
            started: false,
            path: vec![state],
            renderer: render::Cache::default(),
        })
    }

    /// Seeds the random stream: `stream_rng(seed, "learning" | "evaluation")`.
    #[pyo3(signature = (seed, stream="learning"))]
    fn seed(&mut self, seed: &Bound<'_, PyAny>, stream: &str) -> PyResult<()> {
        let seed = config::seed_arg("seed", seed)?;
        self.rng = Some(stream_rng(seed, self::stream(stream)?));
        Ok(())
    }

    /// Whether a stream has been seeded.
    #[getter]
    fn seeded(&self) -> bool {
        self.rng.is_some()
    }

    /// Starts an episode at A (no draw, no reseed): `(obs, info)`.
    fn reset<'py>(&mut self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>)> {
        let Some(rng) = self.rng.as_mut() else {
            return Err(PyRuntimeError::new_err(
                "the environment has no seed yet: call seed() first",
            ));
        };
        let s = self.world.reset(rng);
        self.state = s;
        self.flight = FlightSoFar::default();
        self.return_ = 0.0;
        self.steps = 0;
        self.ended = false;
        self.started = true;
        self.path.clear();
        self.path.push(s);
        let pos = self.world.position_m();
        Ok((self.obs(py, s)?, self.info(py, f64::NAN, pos)?))
    }

    /// One step: `(obs, reward, terminated, truncated, info)`.
    fn step<'py>(&mut self, py: Python<'py>, action: i64) -> PyResult<StepResult<'py>> {
        if !self.started {
            return Err(PyRuntimeError::new_err(
                "step() before reset(): call reset() to start an episode",
            ));
        }
        let a = self.model.check_action(action)?;
        let Env {
            model,
            world,
            rng,
            state,
            flight,
            moves,
            ..
        } = self;
        let rng = rng
            .as_mut()
            .ok_or_else(|| PyRuntimeError::new_err("the environment has no seed yet"))?;
        let out = step_world(model, world, *state, a, flight, moves, rng);
        let st = out.step;
        self.state = st.next_state;
        self.return_ += st.reward;
        self.steps += 1;
        self.ended = st.terminated || st.truncated;
        if self.path.len() <= self.model.max_steps {
            self.path.push(st.next_state);
        }
        let obs = self.obs(py, st.next_state)?;
        let info = self.info(py, out.metric, out.position_m)?;
        Ok((obs, st.reward, st.terminated, st.truncated, info))
    }

    /// Whether the last step ended the episode (terminated or truncated).
    #[getter]
    fn ended(&self) -> bool {
        self.ended
    }

    /// The current state.
    #[getter]
    fn state(&self) -> usize {
        self.state
    }

    /// Undiscounted return of the episode so far.
    #[getter]
    fn episode_return(&self) -> f64 {
        self.return_
    }

    /// Steps taken in the episode.
    #[getter]
    fn episode_steps(&self) -> usize {
        self.steps
    }

    /// A uniform float in [0, 1) from the environment's stream (rand's `random::<f64>()`, as
    /// aru's learners draw it).
    fn draw_random(&mut self) -> PyResult<f64> {
        Ok(self.rng()?.random::<f64>())
    }

    /// A uniform integer in `0..n` from the environment's stream (rand's
    /// `random_range(0..n)` on `usize`, as aru's learners draw it).
    fn draw_below(&mut self, n: usize) -> PyResult<usize> {
        if n == 0 {
            return Err(arg_error("n", "= 0 is out of range; allowed 1 or more"));
        }
        Ok(self.rng()?.random_range(0..n))
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    // ---- the scenario -------------------------------------------------------------------

    #[getter]
    fn scenario(&self) -> &'static str {
        self.model.kind.name()
    }

    #[getter]
    fn observation(&self) -> &'static str {
        self.model.observation.name()
    }

    #[getter]
    fn num_states(&self) -> usize {
        self.model.num_states()
    }

    #[getter]
    fn num_actions(&self) -> usize {
        self.model.num_actions()
    }

    /// The step limit of an episode (truncation).
    #[getter]
    fn max_steps(&self) -> usize {
        self.model.max_steps
    }

    #[getter]
    fn start_state(&self) -> usize {
        self.world.start_state()
    }

    /// The fewest steps from A to B.
    #[getter]
    fn shortest_steps(&self) -> usize {
        self.world.shortest_steps()
    }

    #[getter]
    fn action_names(&self) -> Vec<&'static str> {
        self.world.action_names().to_vec()
    }

    #[getter]
    fn feature_names(&self) -> Vec<&'static str> {
        FEATURE_NAMES.to_vec()
    }

    #[getter]
    fn metric_name(&self) -> &'static str {
        self.world.metric().name()
    }

    #[getter]
    fn metric_unit(&self) -> &'static str {
        self.world.metric().unit()
    }

    /// UAV speed, m/s, and propulsion power at it, W (the flight's time and energy).
    #[getter]
    fn speed_mps(&self) -> f64 {
        self.model.speed_mps
    }

    #[getter]
    fn power_w(&self) -> f64 {
        self.model.power.power_w(self.model.speed_mps)
    }

    /// Whether `state` is B.
    fn is_goal(&self, state: usize) -> bool {
        state < self.model.num_states() && self.world.is_goal(state)
    }

    /// The checked configuration as TOML (every key), as `aru config show` prints it.
    #[getter]
    fn config_toml(&self) -> String {
        self.model.valid.to_toml()
    }

    /// The checked configuration as a dict of sections.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t: toml::Table = self.model.valid.to_toml().parse().map_err(|e| {
            PyRuntimeError::new_err(format!("cannot read back the configuration: {e}"))
        })?;
        config::to_python(py, &toml::Value::Table(t))
    }

    /// Cell centres `[x_m, y_m, h_m]` of every state, `(num_states, 3)`.
    fn centres_m<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = self.model.centres_m.iter().flatten().copied().collect();
        PyArray1::from_vec(py, flat).reshape([self.model.num_states(), 3])
    }

    /// The feature vector of every state, `(num_states, 7)` float32.
    fn state_features<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let table = if self.model.features.is_empty() {
            self.model.feature_table()
        } else {
            self.model.features.clone()
        };
        PyArray1::from_vec(py, table).reshape([self.model.num_states(), N_FEATURES])
    }

    /// The expected metric of every state (midpoint rule), in the metric's unit.
    fn expected_metric<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.world.expected_metric())
    }

    /// The expected reward of every state's cell.
    fn expected_reward<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.world.expected_reward())
    }

    /// The known model: a dict of arrays `state`, `action`, `next_state`, `prob`, `reward`
    /// (one entry per transition), `terminal` and the ints `num_states`, `num_actions`, `start`.
    fn known_model<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let k = self.world.known_model();
        let d = PyDict::new(py);
        let col =
            |f: &dyn Fn(&Transition) -> f64| -> Vec<f64> { k.transitions.iter().map(f).collect() };
        let icol = |f: &dyn Fn(&Transition) -> usize| -> Vec<i64> {
            k.transitions.iter().map(|t| f(t) as i64).collect()
        };
        d.set_item("num_states", k.num_states)?;
        d.set_item("num_actions", k.num_actions)?;
        d.set_item("start", k.start)?;
        d.set_item(
            "terminal",
            PyArray1::from_vec(py, k.terminal.iter().map(|&s| s as i64).collect()),
        )?;
        d.set_item("state", PyArray1::from_vec(py, icol(&|t| t.0)))?;
        d.set_item("action", PyArray1::from_vec(py, icol(&|t| t.1)))?;
        d.set_item("next_state", PyArray1::from_vec(py, icol(&|t| t.2)))?;
        d.set_item("prob", PyArray1::from_vec(py, col(&|t| t.3)))?;
        d.set_item("reward", PyArray1::from_vec(py, col(&|t| t.4)))?;
        Ok(d)
    }

    /// The best expected undiscounted return from A within the step limit, as `aru train`
    /// reports it: a dict `value`, `kind` (`"exact"`, `"lower-bound"` or `"unknown"`) and
    /// `method`. Computed once per configuration.
    fn optimum<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let o = py.detach(|| self.model.optimum())?;
        let d = PyDict::new(py);
        d.set_item("value", o.value)?;
        d.set_item("kind", optimum_kind(o.kind))?;
        d.set_item("method", o.method)?;
        Ok(d)
    }

    /// The expected undiscounted return from A within the step limit of the deterministic
    /// policy `actions[state]` (`aru train`'s `policy_expected_return`).
    fn policy_expected_return(
        &self,
        py: Python<'_>,
        actions: PyReadonlyArray1<'_, i64>,
    ) -> PyResult<f64> {
        let a = actions
            .as_slice()
            .map_err(|e| arg_error("actions", format!("must be contiguous: {e}")))?;
        let (n, na) = (self.model.num_states(), self.model.num_actions());
        if a.len() != n {
            return Err(arg_error(
                "actions",
                format!("has {} entries; expected one per state, {n}", a.len()),
            ));
        }
        if let Some((s, &bad)) = a
            .iter()
            .enumerate()
            .find(|(_, x)| **x < 0 || **x as u64 >= na as u64)
        {
            return Err(arg_error(
                &format!("actions[{s}]"),
                format!("= {bad} is out of range; allowed 0 to {}", na - 1),
            ));
        }
        let pi: Vec<usize> = a.iter().map(|&x| x as usize).collect();
        py.detach(|| self.model.policy_return(&pi))
    }

    /// The parameters of a 2-D gridworld with the `access-pl` metric, for a reimplementation
    /// outside Rust (the pure-Python reference of the benchmarks): area, sub-regions, clusters,
    /// each sub-region's A2G model, cells, offset box, altitude, A, B, the penalty rule, the step
    /// limit and the fitted reward. Refused for other scenarios and metrics.
    fn grid_parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let aru_experiment::World::Grid(g) = &self.model.world else {
            return Err(arg_error(
                "scenario",
                "must be \"grid\" for grid_parameters()",
            ));
        };
        let spec = g.spec();
        if spec.metric != aru_uav::scene::Metric::AccessPl || spec.altitudes_m.len() != 1 {
            return Err(arg_error(
                "grid",
                "parameters are given for a 2-D grid with grid.metric = \"access-pl\" only",
            ));
        }
        let scene = g.scene();
        let l = &scene.layout;
        let d = PyDict::new(py);
        d.set_item("area_m", (l.x_m, l.y_m))?;
        d.set_item("subregion_m", (l.subregion_x_m, l.subregion_y_m))?;
        d.set_item("subregions", (l.nx, l.ny))?;
        d.set_item(
            "clusters_m",
            l.clusters_m
                .iter()
                .map(|c| (c[0], c[1], c[2]))
                .collect::<Vec<_>>(),
        )?;
        let models = access_models(py, scene, l.subregions())?;
        d.set_item("access_models", models)?;
        let (nx, ny, _) = g.shape();
        d.set_item("cells", (nx, ny))?;
        let [cx, cy] = g.cell_size_m();
        d.set_item("cell_m", (cx, cy))?;
        let [hx, hy] = g.offset_half_width_m();
        d.set_item("offset_half_width_m", (hx, hy))?;
        d.set_item("altitude_m", spec.altitudes_m[0])?;
        d.set_item("start", (spec.start[0], spec.start[1]))?;
        d.set_item("goal", (spec.goal[0], spec.goal[1]))?;
        d.set_item(
            "reward_rule",
            match spec.rule {
                aru_uav::reward::RewardRule::Markov => "markov",
                aru_uav::reward::RewardRule::Paper => "paper",
            },
        )?;
        // The `markov` rule's step costs, from the scenario's own energy cost: north, south,
        // east, west, and a step that goes nowhere (a bump).
        let e = g.energy_cost();
        let o = [0.0, 0.0, 0.0];
        d.set_item(
            "move_costs",
            (
                e.of(o, [0.0, cy, 0.0]),
                e.of(o, [0.0, cy, 0.0]),
                e.of(o, [cx, 0.0, 0.0]),
                e.of(o, [cx, 0.0, 0.0]),
            ),
        )?;
        d.set_item("bump_cost", e.of(o, o))?;
        d.set_item("landing_bonus", spec.landing_bonus)?;
        d.set_item("max_steps", g.max_steps())?;
        let r = g.reward_fn();
        d.set_item(
            "reward_form",
            match r.form {
                aru_uav::reward::RewardForm::Sigmoid => "sigmoid",
                aru_uav::reward::RewardForm::InverseSigmoid => "inverse-sigmoid",
            },
        )?;
        d.set_item(
            "normalisation",
            match r.normaliser.kind {
                aru_uav::reward::Normalisation::MinMax => "minmax",
                aru_uav::reward::Normalisation::ZScore => "zscore",
                aru_uav::reward::Normalisation::None => "none",
            },
        )?;
        d.set_item("normaliser_offset", r.normaliser.offset)?;
        d.set_item("normaliser_scale", r.normaliser.scale)?;
        d.set_item("minmax_floor", aru_uav::reward::MINMAX_FLOOR)?;
        d.set_item("path_loss_table", spec.path_loss_table)?;
        Ok(d)
    }

    // ---- rendering ------------------------------------------------------------------------

    /// The map (the metric's heat map at the UAV's altitude, sub-regions, clusters, towers),
    /// A, B and the path so far, as an `(height, width, 3)` uint8 array.
    #[pyo3(signature = (width_px=640, height_px=560))]
    fn render_rgb<'py>(
        &mut self,
        py: Python<'py>,
        width_px: u32,
        height_px: u32,
    ) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
        let points: Vec<[f64; 3]> = self.path.iter().map(|&s| self.model.centres_m[s]).collect();
        let title = format!(
            "aru {}: step {}, return {:.3}",
            self.model.kind.name(),
            self.steps,
            self.return_
        );
        let img = self
            .renderer
            .rgb(&self.world, &points, &title, width_px, height_px)?;
        let (w, h) = (img.width as usize, img.height as usize);
        PyArray1::from_vec(py, img.pixels).reshape([h, w, 3])
    }

    /// The grid as text: `A`, `B`, `U` (the UAV), `*` (visited), `.`; then a status line.
    fn render_ansi(&self) -> String {
        render::ansi(
            &self.world,
            &self.path,
            self.state,
            self.steps,
            self.return_,
            self.world.last_metric(),
        )
    }

    fn __repr__(&self) -> String {
        format!(
            "aru._aru.Env(scenario={:?}, states={}, actions={}, observation={:?})",
            self.model.kind.name(),
            self.model.num_states(),
            self.model.num_actions(),
            self.model.observation.name()
        )
    }
}

/// The name of an optimum's kind.
pub fn optimum_kind(k: aru_uav::scenario::OptimumKind) -> &'static str {
    match k {
        aru_uav::scenario::OptimumKind::Exact => "exact",
        aru_uav::scenario::OptimumKind::LowerBound => "lower-bound",
        aru_uav::scenario::OptimumKind::Unknown => "unknown",
    }
}

/// Each sub-region's access A2G model as a dict (`a`, `b`, `eta_los_db`, `eta_nlos_db`,
/// `fc_hz`, `los_model`, `fspl_at_1m_db`).
fn access_models<'py>(
    py: Python<'py>,
    scene: &aru_uav::scene::Scene,
    n: usize,
) -> PyResult<Bound<'py, pyo3::types::PyList>> {
    let out = pyo3::types::PyList::empty(py);
    for s in 0..n {
        let m = scene.access_model(s);
        let d = PyDict::new(py);
        d.set_item("a", m.env.a)?;
        d.set_item("b", m.env.b)?;
        d.set_item("eta_los_db", m.env.eta_los_db)?;
        d.set_item("eta_nlos_db", m.env.eta_nlos_db)?;
        d.set_item("fc_hz", m.fc_hz)?;
        d.set_item(
            "los_model",
            match m.los {
                aru_radio::LosModel::Corrected => "corrected",
                aru_radio::LosModel::PaperLiteral => "paper-literal",
            },
        )?;
        d.set_item(
            "fspl_at_1m_db",
            aru_radio::propagation::fspl_db(1.0, m.fc_hz),
        )?;
        out.append(d)?;
    }
    Ok(out)
}
