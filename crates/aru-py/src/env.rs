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
//!
//! An `Env` holds only what changes during an episode (the world's state, the stream, the
//! flight so far, the path); the scenario itself is [`crate::info::ScenarioInfo`], its `info`.

use crate::config;
use crate::errors::arg_error;
use crate::info::ScenarioInfo;
use crate::model::{Model, Observation, step_world};
use crate::render;
use aru_experiment::rng::{ExpRng, Stream, stream_rng};
use aru_rl::Env as _;
use aru_uav::energy::FlightMeter;
use aru_uav::scenario::Scenario;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rand::RngExt;
use std::sync::Arc;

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
    model: Arc<Model>,
    world: aru_experiment::World,
    rng: Option<ExpRng>,
    state: usize,
    /// The episode's flight so far along the cell centres.
    meter: FlightMeter,
    return_: f64,
    steps: usize,
    ended: bool,
    started: bool,
    /// States visited this episode, A first (for render).
    path: Vec<usize>,
    renderer: render::Cache,
}

impl Env {
    /// The observation of state `s` after `self.steps` steps.
    fn obs<'py>(&self, py: Python<'py>, s: usize) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.model;
        Ok(match m.observation {
            Observation::Index => s.into_pyobject(py)?.into_any(),
            Observation::IndexTime => m.time_index(s, self.steps).into_pyobject(py)?.into_any(),
            Observation::Features => PyArray1::from_slice(py, m.features.row(s)).into_any(),
            Observation::FeaturesTime => {
                let mut v = m.features.row(s).to_vec();
                v.push(m.steps_left(self.steps));
                PyArray1::from_vec(py, v).into_any()
            }
        })
    }

    /// The legal actions of the current state, one int8 `0`/`1` per action.
    fn mask<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i8>> {
        let mut m = vec![0i8; self.model.num_actions()];
        Model::write_mask(self.model.legal_mask(&self.world, self.state), &mut m);
        PyArray1::from_vec(py, m)
    }

    fn step_info<'py>(
        &self,
        py: Python<'py>,
        metric: f64,
        pos: [f64; 3],
    ) -> PyResult<Bound<'py, PyDict>> {
        let f = self.meter.flight();
        let d = PyDict::new(py);
        d.set_item("state", self.state)?;
        d.set_item("link_metric", metric)?;
        d.set_item("position_m", PyArray1::from_slice(py, &pos))?;
        d.set_item("flight_length_m", f.length_m)?;
        d.set_item("flight_time_s", f.time_s)?;
        d.set_item("energy_j", f.energy_j)?;
        d.set_item("action_mask", self.mask(py))?;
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
    /// `Env(scenario, config=None, observation="index", origin=None, max_steps=None)`.
    #[new]
    #[pyo3(signature = (scenario, config=None, observation="index", origin=None, max_steps=None))]
    fn new(
        scenario: &str,
        config: Option<&Bound<'_, PyAny>>,
        observation: &str,
        origin: Option<&str>,
        max_steps: Option<i64>,
    ) -> PyResult<Self> {
        let origin = origin
            .map(str::to_string)
            .unwrap_or_else(|| format!("scenario={scenario:?}"));
        let model = Model::new(config, scenario, &origin, observation, max_steps)?;
        let world = model.world.clone();
        let state = world.start_state();
        let meter = model.flight_meter();
        Ok(Env {
            model: Arc::new(model),
            world,
            rng: None,
            state,
            meter,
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
        self.meter.reset();
        self.return_ = 0.0;
        self.steps = 0;
        self.ended = false;
        self.started = true;
        self.path.clear();
        self.path.push(s);
        let pos = self.world.position_m();
        Ok((self.obs(py, s)?, self.step_info(py, f64::NAN, pos)?))
    }

    /// One step: `(obs, reward, terminated, truncated, info)`. An action that is not legal in
    /// the current state (`info["action_mask"]`) is refused with a `ValueError` before the
    /// world moves; so is a step after the mission's flight has ended (`RuntimeError`).
    fn step<'py>(&mut self, py: Python<'py>, action: i64) -> PyResult<StepResult<'py>> {
        if !self.started {
            return Err(PyRuntimeError::new_err(
                "step() before reset(): call reset() to start an episode",
            ));
        }
        let a = self.model.check_action(action)?;
        self.model.check_not_ended(self.ended, "")?;
        if !self.model.is_legal(&self.world, self.state, a) {
            let what = format!("action {a}");
            return Err(self
                .model
                .illegal_action(&self.world, self.state, a, &what, ""));
        }
        let Env {
            model,
            world,
            rng,
            state,
            meter,
            ..
        } = self;
        let rng = rng
            .as_mut()
            .ok_or_else(|| PyRuntimeError::new_err("the environment has no seed yet"))?;
        let out = step_world(model, world, *state, a, meter, rng);
        let st = out.step;
        self.state = st.next_state;
        self.return_ += st.reward;
        self.steps += 1;
        self.ended = st.terminated || st.truncated;
        if self.path.len() <= self.model.max_steps {
            self.path.push(st.next_state);
        }
        let obs = self.obs(py, st.next_state)?;
        let info = self.step_info(py, out.metric, out.position_m)?;
        Ok((obs, st.reward, st.terminated, st.truncated, info))
    }

    /// The legal actions of the current state: an int8 array, 1 for a legal action (what
    /// `info["action_mask"]` holds; all ones unless the scenario masks actions).
    fn action_mask<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i8>> {
        self.mask(py)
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

    /// The scenario (read-only, the same for every episode).
    #[getter]
    fn info(&self) -> ScenarioInfo {
        ScenarioInfo::new(self.model.clone())
    }

    // ---- rendering ------------------------------------------------------------------------

    /// The map (the metric's heat map at the UAV's altitude, sub-regions, clusters, towers;
    /// the mission's per-cell user metric, its cells and users), A and B (the mission's start
    /// and landing cells) and the path so far, as an `(height, width, 3)` uint8 array.
    #[pyo3(signature = (width_px=640, height_px=560))]
    fn render_rgb<'py>(
        &mut self,
        py: Python<'py>,
        width_px: u32,
        height_px: u32,
    ) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
        let points: Vec<[f64; 3]> = self.path.iter().map(|&s| self.model.centres_m[s]).collect();
        let title = match &self.world {
            aru_experiment::World::Mission(m) => format!(
                "aru mission: move {} of {}, return {:.3}",
                m.cell_of(self.state).2.min(m.budget()),
                m.budget(),
                self.return_
            ),
            _ => format!(
                "aru {}: step {}, return {:.3}",
                self.model.kind.name(),
                self.steps,
                self.return_
            ),
        };
        let img = self
            .renderer
            .rgb(&self.world, &points, &title, width_px, height_px)?;
        let (w, h) = (img.width as usize, img.height as usize);
        PyArray1::from_vec(py, img.pixels).reshape([h, w, 3])
    }

    /// The grid as text: `A`, `B`, `U` (the UAV), `*` (visited), `.` (the mission: `S` start,
    /// `L` landing, `#` blocked, `u` a user); then a status line.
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

    fn __repr__(&self) -> PyResult<String> {
        Ok(format!(
            "aru._aru.Env(scenario={:?}, states={}, actions={}, observation={:?})",
            self.model.kind.name(),
            self.model.num_states(),
            self.model.num_actions(),
            self.model.observation.name()?
        ))
    }
}
