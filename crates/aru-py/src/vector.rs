//! `aru._aru.VecEnv`: N copies of one scenario stepped in one call, each with its own random
//! stream, numpy arrays in and out. The engine behind `aru.UavVectorEnv` (Gymnasium) and
//! `aru.sb3.AruVecEnv` (Stable-Baselines3).
//!
//! Copy `i` is exactly a single [`crate::env::Env`] seeded with the same seed: the same world,
//! the same stream, the same draws in the same order. The autoreset mode decides what happens
//! after a copy's episode ends:
//!
//! * `"next-step"` (Gymnasium's default): the step that ends it returns its last observation;
//!   on the next call the copy's action is ignored and it is reset instead (reward 0, not
//!   terminated, not truncated, metric NaN, flight 0).
//! * `"same-step"` (Stable-Baselines3's `VecEnv`): the copy is reset within the step that ended
//!   it; the observation returned is the new episode's first, the last one is in `final_obs`.
//!
//! The step loop writes into buffers allocated once; each call then copies them into fresh
//! numpy arrays (so a caller may keep what it was given).
//!
//! **Shared worlds.** A gridworld under the `markov` rule reads nothing of an episode but its
//! state and step count, so its copies hold no world of their own: each chunk of copies is
//! stepped by one scratch world resumed at every copy's episode in turn
//! ([`aru_uav::grid::GridWorld::resume_at`]), and a copy is its stream, state, step count and
//! flight meter (about 0.5 KB, contiguous). N = 16,384 copies then read the same few worlds
//! instead of 16,384 boxed worlds (each with its own visit stamps, a few KB apart), which is
//! what made a step 3x dearer there than at N = 1024. Other scenarios (and the `paper` rule,
//! which reads the cells visited) keep one world per copy. The draws are the same either way.

use crate::config;
use crate::convert::{from_word, word};
use crate::env::stream;
use crate::errors::arg_error;
use crate::info::ScenarioInfo;
use crate::model::{Model, Observation, step_world};
use aru_experiment::World;
use aru_experiment::rng::{ExpRng, stream_rng};
use aru_rl::Env as _;
use aru_uav::energy::FlightMeter;
use aru_uav::scenario::Scenario;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Largest number of copies.
pub const MAX_ENVS: usize = 1 << 20;

/// When a copy whose episode ended is reset; its word is its serde name.
#[derive(Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum Autoreset {
    NextStep,
    SameStep,
}

/// Per-copy episode state.
#[derive(Clone)]
struct Copy {
    /// The copy's own world, or `None` where the copies share the scratch worlds.
    world: Option<World>,
    rng: Option<ExpRng>,
    state: usize,
    /// The episode's flight so far along the cell centres.
    meter: FlightMeter,
    /// The previous step ended the episode (next-step mode: reset on this call).
    pending_reset: bool,
    /// Reset at least once.
    started: bool,
    /// Steps taken in the episode (the time-aware observations).
    steps: usize,
}

/// What one call returns, per copy.
struct Buffers {
    obs_index: Vec<i64>,
    obs_features: Vec<f32>,
    reward: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    state: Vec<i64>,
    metric: Vec<f64>,
    position_m: Vec<f64>,
    length_m: Vec<f64>,
    time_s: Vec<f64>,
    energy_j: Vec<f64>,
    /// The legal actions of `state`, `n x num_actions` `0`/`1`.
    mask: Vec<i8>,
    /// Same-step mode: the copy's episode ended in this step.
    done: Vec<bool>,
    final_index: Vec<i64>,
    final_features: Vec<f32>,
}

impl Buffers {
    fn new(n: usize, model: &Model) -> Self {
        let f = if model.observation.uses_features() {
            n * model.features.obs_dim()
        } else {
            0
        };
        Buffers {
            obs_index: vec![0; n],
            obs_features: vec![0.0; f],
            reward: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            state: vec![0; n],
            metric: vec![f64::NAN; n],
            position_m: vec![0.0; 3 * n],
            length_m: vec![0.0; n],
            time_s: vec![0.0; n],
            energy_j: vec![0.0; n],
            mask: vec![0; n * model.num_actions()],
            done: vec![false; n],
            final_index: vec![0; n],
            final_features: vec![0.0; f],
        }
    }
}

/// A range of copies' slots in [`Buffers`] (slot `i` of the view is its `i`-th copy), so
/// that chunks of copies can be stepped on different threads.
struct Out<'a> {
    obs_index: &'a mut [i64],
    obs_features: &'a mut [f32],
    reward: &'a mut [f64],
    terminated: &'a mut [bool],
    truncated: &'a mut [bool],
    state: &'a mut [i64],
    metric: &'a mut [f64],
    position_m: &'a mut [f64],
    length_m: &'a mut [f64],
    time_s: &'a mut [f64],
    energy_j: &'a mut [f64],
    mask: &'a mut [i8],
    done: &'a mut [bool],
    final_index: &'a mut [i64],
    final_features: &'a mut [f32],
}

impl Buffers {
    /// Every slot.
    fn view(&mut self) -> Out<'_> {
        Out {
            obs_index: &mut self.obs_index,
            obs_features: &mut self.obs_features,
            reward: &mut self.reward,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
            state: &mut self.state,
            metric: &mut self.metric,
            position_m: &mut self.position_m,
            length_m: &mut self.length_m,
            time_s: &mut self.time_s,
            energy_j: &mut self.energy_j,
            mask: &mut self.mask,
            done: &mut self.done,
            final_index: &mut self.final_index,
            final_features: &mut self.final_features,
        }
    }
}

impl<'a> Out<'a> {
    /// The first `k` copies' slots and the rest (`fd` features and `na` actions per copy).
    fn split(self, k: usize, fd: usize, na: usize) -> (Out<'a>, Out<'a>) {
        fn cut<T>(v: &mut [T], at: usize) -> (&mut [T], &mut [T]) {
            v.split_at_mut(at.min(v.len()))
        }
        let (oi, oi2) = cut(self.obs_index, k);
        let (of, of2) = cut(self.obs_features, k * fd);
        let (r, r2) = cut(self.reward, k);
        let (te, te2) = cut(self.terminated, k);
        let (tr, tr2) = cut(self.truncated, k);
        let (st, st2) = cut(self.state, k);
        let (me, me2) = cut(self.metric, k);
        let (po, po2) = cut(self.position_m, 3 * k);
        let (le, le2) = cut(self.length_m, k);
        let (ti, ti2) = cut(self.time_s, k);
        let (en, en2) = cut(self.energy_j, k);
        let (ma, ma2) = cut(self.mask, k * na);
        let (dn, dn2) = cut(self.done, k);
        let (fi, fi2) = cut(self.final_index, k);
        let (ff, ff2) = cut(self.final_features, k * fd);
        (
            Out {
                obs_index: oi,
                obs_features: of,
                reward: r,
                terminated: te,
                truncated: tr,
                state: st,
                metric: me,
                position_m: po,
                length_m: le,
                time_s: ti,
                energy_j: en,
                mask: ma,
                done: dn,
                final_index: fi,
                final_features: ff,
            },
            Out {
                obs_index: oi2,
                obs_features: of2,
                reward: r2,
                terminated: te2,
                truncated: tr2,
                state: st2,
                metric: me2,
                position_m: po2,
                length_m: le2,
                time_s: ti2,
                energy_j: en2,
                mask: ma2,
                done: dn2,
                final_index: fi2,
                final_features: ff2,
            },
        )
    }
}

/// Copies at and above which a step runs in chunks on rayon's threads (below, one thread:
/// the chunks' hand-off would cost more than it saves).
pub const PARALLEL_MIN_ENVS: usize = 512;

/// N environments.
#[pyclass(module = "aru._aru", name = "VecEnv")]
pub struct VecEnv {
    model: Arc<Model>,
    copies: Vec<Copy>,
    /// The worlds that step the copies without one of their own: one per chunk of copies
    /// (at least two per rayon thread, a power of two, so every chunk of
    /// [`VecEnv::step_split`] has one).
    scratch: Vec<World>,
    mode: Autoreset,
    actions: Vec<i64>,
    out: Buffers,
}

/// Writes state `s`'s observation after `t` steps into slot `i`.
#[inline]
fn write_obs(model: &Model, index: &mut [i64], features: &mut [f32], i: usize, s: usize, t: usize) {
    match model.observation {
        Observation::Index => index[i] = s as i64,
        Observation::IndexTime => index[i] = model.time_index(s, t) as i64,
        Observation::Features => {
            let d = model.features.dim;
            features[i * d..(i + 1) * d].copy_from_slice(model.features.row(s))
        }
        Observation::FeaturesTime => {
            let (d, o) = (model.features.dim, model.features.obs_dim());
            features[i * o..i * o + d].copy_from_slice(model.features.row(s));
            features[i * o + d] = model.steps_left(t);
        }
    }
}

/// Writes the legal actions of `c`'s state `s` into slot `i`.
#[inline]
fn write_mask(model: &Model, c: &Copy, mask: &mut [i8], i: usize, s: usize) {
    let na = model.num_actions();
    Model::write_mask(
        model.legal_mask(own_or_model(model, c), s),
        &mut mask[i * na..(i + 1) * na],
    );
}

/// The copy's world for what depends on the state alone (the legal actions): its own, or the
/// model's.
#[inline]
fn own_or_model<'a>(model: &'a Model, c: &'a Copy) -> &'a World {
    c.world.as_ref().unwrap_or(&model.world)
}

/// The world that steps a copy: its own, or `scratch` resumed at the copy's episode (`state`
/// after `steps` steps).
#[inline]
fn world_for<'a>(
    own: &'a mut Option<World>,
    scratch: &'a mut World,
    state: usize,
    steps: usize,
) -> &'a mut World {
    match own {
        Some(w) => w,
        None => {
            if let World::Grid(g) = scratch {
                g.resume_at(state, steps);
            }
            scratch
        }
    }
}

/// Whether the copies of `world` can share scratch worlds: a gridworld under the `markov`
/// rule (see the module docs).
fn shares_worlds(world: &World) -> bool {
    matches!(world, World::Grid(g) if g.spec().rule == aru_uav::reward::RewardRule::Markov)
}

impl VecEnv {
    /// Starts copy `i`'s episode and records its first observation and info.
    #[inline]
    fn reset_copy(model: &Model, c: &mut Copy, scratch: &mut World, out: &mut Out<'_>, i: usize) {
        let w = world_for(&mut c.world, scratch, c.state, c.steps);
        // Guarded by the callers: every copy is seeded before its first reset.
        if let Some(rng) = c.rng.as_mut() {
            c.state = w.reset(rng);
        } else {
            c.state = w.start_state();
        }
        c.meter.reset();
        c.steps = 0;
        c.pending_reset = false;
        c.started = true;
        write_obs(model, out.obs_index, out.obs_features, i, c.state, c.steps);
        out.reward[i] = 0.0;
        out.terminated[i] = false;
        out.truncated[i] = false;
        out.state[i] = c.state as i64;
        out.metric[i] = f64::NAN;
        out.position_m[3 * i..3 * i + 3].copy_from_slice(&w.position_m());
        out.length_m[i] = 0.0;
        out.time_s[i] = 0.0;
        out.energy_j[i] = 0.0;
        write_mask(model, c, out.mask, i, c.state);
    }

    /// The step loop over every copy: no allocation, no Python; from
    /// [`PARALLEL_MIN_ENVS`] copies on, in about one chunk per rayon thread, split in halves
    /// by `rayon::join` (each copy has its own stream, so the results are the same whatever
    /// the threads).
    fn step_loop(&mut self) {
        let VecEnv {
            model,
            copies,
            scratch,
            mode,
            actions,
            out,
        } = self;
        let n = copies.len();
        let fd = out.obs_features.len() / n.max(1);
        let na = model.num_actions();
        let threads = rayon::current_num_threads().max(1);
        let model: &Model = model;
        let mode = *mode;
        if n < PARALLEL_MIN_ENVS || threads == 1 {
            Self::step_range(model, mode, copies, &mut scratch[0], actions, out.view());
            return;
        }
        let chunk = n.div_ceil(threads).max(PARALLEL_MIN_ENVS / 2);
        Self::step_split(
            model,
            mode,
            copies,
            scratch,
            actions,
            out.view(),
            fd,
            na,
            chunk,
        );
    }

    /// [`VecEnv::step_range`] over halves on rayon's threads (`rayon::join`: no allocation)
    /// down to `chunk` copies.
    #[allow(clippy::too_many_arguments)]
    fn step_split(
        model: &Model,
        mode: Autoreset,
        copies: &mut [Copy],
        scratch: &mut [World],
        actions: &[i64],
        out: Out<'_>,
        fd: usize,
        na: usize,
        chunk: usize,
    ) {
        // A chunk (or a range with one scratch world left) is stepped on this thread.
        if copies.len() <= chunk || scratch.len() < 2 {
            Self::step_range(model, mode, copies, &mut scratch[0], actions, out);
            return;
        }
        let k = copies.len() / 2;
        let (o1, o2) = out.split(k, fd, na);
        let (c1, c2) = copies.split_at_mut(k);
        let (a1, a2) = actions.split_at(k);
        let half = scratch.len() / 2;
        let (s1, s2) = scratch.split_at_mut(half);
        rayon::join(
            || Self::step_split(model, mode, c1, s1, a1, o1, fd, na, chunk),
            || Self::step_split(model, mode, c2, s2, a2, o2, fd, na, chunk),
        );
    }

    /// Steps `copies` with `actions` into `out` (slot `i` the `i`-th copy).
    fn step_range(
        model: &Model,
        mode: Autoreset,
        copies: &mut [Copy],
        scratch: &mut World,
        actions: &[i64],
        mut out: Out<'_>,
    ) {
        let out = &mut out;
        for (i, c) in copies.iter_mut().enumerate() {
            out.done[i] = false;
            if mode == Autoreset::NextStep && c.pending_reset {
                Self::reset_copy(model, c, scratch, out, i);
                continue;
            }
            // Every started copy has a stream (checked by `step`).
            let Some(rng) = c.rng.as_mut() else {
                continue;
            };
            let w = world_for(&mut c.world, scratch, c.state, c.steps);
            let o = step_world(model, w, c.state, actions[i] as usize, &mut c.meter, rng);
            let st = o.step;
            c.state = st.next_state;
            c.steps += 1;
            write_obs(
                model,
                out.obs_index,
                out.obs_features,
                i,
                st.next_state,
                c.steps,
            );
            out.reward[i] = st.reward;
            out.terminated[i] = st.terminated;
            out.truncated[i] = st.truncated;
            out.state[i] = st.next_state as i64;
            out.metric[i] = o.metric;
            out.position_m[3 * i..3 * i + 3].copy_from_slice(&o.position_m);
            let f = c.meter.flight();
            out.length_m[i] = f.length_m;
            out.time_s[i] = f.time_s;
            out.energy_j[i] = f.energy_j;
            // The mask of the info's state (the last one in same-step mode, as the info is).
            write_mask(model, c, out.mask, i, st.next_state);
            let ended = st.terminated || st.truncated;
            match mode {
                Autoreset::NextStep => c.pending_reset = ended,
                Autoreset::SameStep => {
                    if ended {
                        out.done[i] = true;
                        write_obs(
                            model,
                            out.final_index,
                            out.final_features,
                            i,
                            st.next_state,
                            c.steps,
                        );
                        if let Some(rng) = c.rng.as_mut() {
                            c.state = world_for(&mut c.world, scratch, c.state, c.steps).reset(rng);
                        }
                        c.meter.reset();
                        c.steps = 0;
                        write_obs(model, out.obs_index, out.obs_features, i, c.state, c.steps);
                    }
                }
            }
        }
    }

    fn obs_array<'py>(
        &self,
        py: Python<'py>,
        index: &[i64],
        features: &[f32],
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.copies.len();
        Ok(match self.model.observation {
            Observation::Index | Observation::IndexTime => {
                PyArray1::from_slice(py, index).into_any()
            }
            Observation::Features | Observation::FeaturesTime => {
                let a = PyArray2::<f32>::zeros(py, [n, self.model.features.obs_dim()], false);
                // SAFETY: `a` was just created here, is C-contiguous and no other reference to
                // its data exists yet.
                unsafe { a.as_slice_mut() }
                    .map_err(|e| PyRuntimeError::new_err(format!("{e}")))?
                    .copy_from_slice(features);
                a.into_any()
            }
        })
    }

    /// `n x num_actions` int8 masks as an array.
    fn mask_array<'py>(&self, py: Python<'py>, mask: &[i8]) -> PyResult<Bound<'py, PyArray2<i8>>> {
        PyArray1::from_slice(py, mask).reshape([self.copies.len(), self.model.num_actions()])
    }

    /// `(obs, rewards, terminations, truncations, info)` of the buffers.
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let n = self.copies.len();
        let o = &self.out;
        let obs = self.obs_array(py, &o.obs_index, &o.obs_features)?;
        let info = PyDict::new(py);
        info.set_item("state", PyArray1::from_slice(py, &o.state))?;
        info.set_item("link_metric", PyArray1::from_slice(py, &o.metric))?;
        info.set_item(
            "position_m",
            PyArray1::from_slice(py, &o.position_m).reshape([n, 3])?,
        )?;
        info.set_item("flight_length_m", PyArray1::from_slice(py, &o.length_m))?;
        info.set_item("flight_time_s", PyArray1::from_slice(py, &o.time_s))?;
        info.set_item("energy_j", PyArray1::from_slice(py, &o.energy_j))?;
        info.set_item("action_mask", self.mask_array(py, &o.mask)?)?;
        if self.mode == Autoreset::SameStep {
            info.set_item("done", PyArray1::from_slice(py, &o.done))?;
            info.set_item(
                "final_obs",
                self.obs_array(py, &o.final_index, &o.final_features)?,
            )?;
        }
        pyo3::types::PyTuple::new(
            py,
            [
                obs,
                PyArray1::from_slice(py, &o.reward).into_any(),
                PyArray1::from_slice(py, &o.terminated).into_any(),
                PyArray1::from_slice(py, &o.truncated).into_any(),
                info.into_any(),
            ],
        )
    }
}

#[pymethods]
impl VecEnv {
    /// `VecEnv(num_envs, scenario, config=None, observation="index", autoreset="next-step",
    /// origin=None, max_steps=None)`.
    #[new]
    #[pyo3(signature = (num_envs, scenario, config=None, observation="index", autoreset="next-step", origin=None, max_steps=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        num_envs: i64,
        scenario: &str,
        config: Option<&Bound<'_, PyAny>>,
        observation: &str,
        autoreset: &str,
        origin: Option<&str>,
        max_steps: Option<i64>,
    ) -> PyResult<Self> {
        if !(1..=MAX_ENVS as i64).contains(&num_envs) {
            return Err(arg_error(
                "num_envs",
                format!("= {num_envs} is out of range; allowed 1 to {MAX_ENVS}"),
            ));
        }
        let mode: Autoreset = from_word(autoreset).ok_or_else(|| {
            arg_error(
                "autoreset",
                format!("= {autoreset:?} is not one of: \"next-step\", \"same-step\""),
            )
        })?;
        let origin = origin
            .map(str::to_string)
            .unwrap_or_else(|| format!("scenario={scenario:?}"));
        let model = Model::new(config, scenario, &origin, observation, max_steps)?;
        let n = num_envs as usize;
        // A copy may hold its own world (its visit stamps; see the module docs on shared
        // worlds): estimated as if every copy did, and refused before they are built, with the
        // command line's limit (ARU_MAX_MEMORY_MB, or half of the memory).
        let states = aru_rl::Env::num_states(&model.world) as u64;
        let limit = aru_front::memory::default_limit_bytes();
        if let Err(m) = aru_experiment::limits::vector_env(states, n as u64).check(limit) {
            return Err(arg_error(
                "num_envs",
                format!(
                    "= {num_envs}: {m} (ARU_MAX_MEMORY_MB)\nhint: use fewer copies or a smaller grid, or set ARU_MAX_MEMORY_MB if the machine has the memory"
                ),
            ));
        }
        let start = model.world.start_state();
        let shared = shares_worlds(&model.world);
        let copies = (0..n)
            .map(|_| Copy {
                world: (!shared).then(|| model.world.clone()),
                rng: None,
                state: start,
                meter: model.flight_meter(),
                pending_reset: false,
                started: false,
                steps: 0,
            })
            .collect();
        let out = Buffers::new(n, &model);
        let chunks = 2 * rayon::current_num_threads().max(1).next_power_of_two();
        let scratch = (0..chunks).map(|_| model.world.clone()).collect();
        Ok(VecEnv {
            model: Arc::new(model),
            copies,
            scratch,
            mode,
            actions: vec![0; n],
            out,
        })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.copies.len()
    }

    /// Seeds copy `i`'s stream with `stream_rng(seed, stream)`.
    #[pyo3(signature = (i, seed, stream="learning"))]
    fn seed(&mut self, i: usize, seed: &Bound<'_, PyAny>, stream: &str) -> PyResult<()> {
        let n = self.copies.len();
        let seed = config::seed_arg(&format!("seed[{i}]"), seed)?;
        let stream = self::stream(stream)?;
        let c = self.copies.get_mut(i).ok_or_else(|| {
            arg_error(
                "i",
                format!("= {i} is out of range; allowed 0 to {}", n - 1),
            )
        })?;
        c.rng = Some(stream_rng(seed, stream));
        Ok(())
    }

    /// Whether copy `i` has a seeded stream.
    fn seeded(&self, i: usize) -> bool {
        self.copies.get(i).is_some_and(|c| c.rng.is_some())
    }

    /// Resets every copy (or those where `mask` is true): `(obs, info)` of every copy (the
    /// others keep their last observation and info).
    #[pyo3(signature = (mask=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        mask: Option<PyReadonlyArray1<'py, bool>>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let n = self.copies.len();
        let mask: Option<Vec<bool>> = match &mask {
            Some(m) => {
                let m = m
                    .as_slice()
                    .map_err(|e| arg_error("reset_mask", format!("must be contiguous: {e}")))?;
                if m.len() != n {
                    return Err(arg_error(
                        "reset_mask",
                        format!("has {} entries; expected num_envs = {n}", m.len()),
                    ));
                }
                Some(m.to_vec())
            }
            None => None,
        };
        for (i, c) in self.copies.iter().enumerate() {
            if mask.as_ref().is_none_or(|m| m[i]) && c.rng.is_none() {
                return Err(PyRuntimeError::new_err(format!(
                    "copy {i} has no seed yet: call seed() first"
                )));
            }
        }
        let VecEnv {
            model,
            copies,
            scratch,
            out,
            ..
        } = self;
        let mut view = out.view();
        for (i, c) in copies.iter_mut().enumerate() {
            if mask.as_ref().is_none_or(|m| m[i]) {
                Self::reset_copy(model, c, &mut scratch[0], &mut view, i);
                view.done[i] = false;
            }
        }
        let t = self.outputs(py)?;
        Ok((t.get_item(0)?, t.get_item(4)?))
    }

    /// Steps every copy with `actions` (int64, one per copy): `(obs, rewards, terminations,
    /// truncations, info)`, info holding arrays `state`, `link_metric`, `position_m`,
    /// `flight_length_m`, `flight_time_s`, `energy_j`, `action_mask` (`num_envs x
    /// num_actions` int8: the legal actions of `state`) (and in same-step mode `done` and
    /// `final_obs`). An action that is not legal in its copy's state is refused with a
    /// `ValueError` before any copy moves.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray1<'py, i64>,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let n = self.copies.len();
        if actions.len() != n {
            return Err(arg_error(
                "actions",
                format!("has {} entries; expected num_envs = {n}", actions.len()),
            ));
        }
        let a = actions
            .as_slice()
            .map_err(|e| arg_error("actions", format!("must be contiguous: {e}")))?;
        let na = self.model.num_actions() as u64;
        for (i, (&x, c)) in a.iter().zip(&self.copies).enumerate() {
            let ignored = self.mode == Autoreset::NextStep && c.pending_reset;
            if !ignored && (x < 0 || x as u64 >= na) {
                return Err(arg_error(
                    &format!("actions[{i}]"),
                    format!("= {x} is out of range; allowed 0 to {}", na - 1),
                ));
            }
            if !c.started {
                return Err(PyRuntimeError::new_err(format!(
                    "copy {i} was never reset: call reset() first"
                )));
            }
            if !ignored
                && !self
                    .model
                    .is_legal(own_or_model(&self.model, c), c.state, x as usize)
            {
                return Err(self.model.illegal_action(
                    own_or_model(&self.model, c),
                    c.state,
                    x as usize,
                    &format!("actions[{i}] = {x}"),
                    &format!(" of copy {i}"),
                ));
            }
        }
        self.actions.copy_from_slice(a);
        py.detach(|| self.step_loop());
        self.outputs(py)
    }

    /// The legal actions of every copy's current state, `(num_envs, num_actions)` int8, 1 for
    /// a legal action (all ones unless the scenario masks actions).
    fn action_masks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i8>>> {
        let na = self.model.num_actions();
        let mut m = vec![0i8; self.copies.len() * na];
        for (i, c) in self.copies.iter().enumerate() {
            write_mask(&self.model, c, &mut m, i, c.state);
        }
        PyArray1::from_vec(py, m).reshape([self.copies.len(), na])
    }

    /// The scenario (read-only, the same for every copy).
    #[getter]
    fn info(&self) -> ScenarioInfo {
        ScenarioInfo::new(self.model.clone())
    }

    /// `"next-step"` or `"same-step"`.
    #[getter]
    fn autoreset(&self) -> PyResult<String> {
        word(&self.mode)
    }

    fn __repr__(&self) -> PyResult<String> {
        Ok(format!(
            "aru._aru.VecEnv(num_envs={}, scenario={:?}, states={}, observation={:?}, autoreset={:?})",
            self.copies.len(),
            self.model.kind.name(),
            self.model.num_states(),
            self.model.observation.name()?,
            self.autoreset()?
        ))
    }
}
