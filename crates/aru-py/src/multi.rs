//! `aru._aru.MultiEnv`: several UAVs in one airspace (`aru_uav::multi`, docs/model.md §12),
//! the engine behind `aru.multi` (PettingZoo's `ParallelEnv` in `python/aru/multi.py`). It
//! holds the team and its cursor; the moves, rewards, masks and the exact joint optimum are
//! the library's. Deterministic: no random stream.

use crate::config;
use crate::errors::{arg_error, config_error, experiment_error};
use aru_experiment::World;
use aru_uav::multi::{MAX_UAVS, MultiMission, MultiParams};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A cell `(ix, iy)`.
type Cell = (usize, usize);

/// A team of UAVs.
#[pyclass(module = "aru._aru", name = "MultiEnv")]
#[derive(Clone)]
pub struct MultiEnv {
    team: MultiMission,
    world: World,
    name: String,
    /// Codes visited this episode, the start first (for render).
    path: Vec<[usize; MAX_UAVS]>,
    return_: f64,
    started: bool,
}

impl MultiEnv {
    fn uav(&self, i: usize) -> PyResult<usize> {
        if i < self.team.uavs() {
            Ok(i)
        } else {
            Err(arg_error(
                "uav",
                format!(
                    "= {i} is out of range; allowed 0 to {}",
                    self.team.uavs() - 1
                ),
            ))
        }
    }
}

#[pymethods]
impl MultiEnv {
    /// `MultiEnv(config=None)`: the team of `[multi]` over the configuration's mission;
    /// `None` is the shipped two-site scene (`examples/scenes/twosites.toml`).
    #[new]
    #[pyo3(signature = (config=None))]
    fn new(config: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let shipped = config.is_none_or(|c| c.is_none());
        let (b, valid, name) = if shipped {
            let b = aru_study::multi::shipped_builder(&[]);
            let v = b
                .build()
                .map_err(|e| config_error(&e.to_string(), e.hint()))?;
            (b, v, "twosites".to_string())
        } else {
            let b = config::builder(config)?;
            let v = config::build(&b)?;
            (b, v, "config".to_string())
        };
        let params = b
            .section::<MultiParams>("multi")
            .map_err(|e| config_error(&e.to_string(), e.hint()))?;
        let team =
            aru_experiment::multi::team(&valid, &params).map_err(|e| experiment_error(&e))?;
        let world = World::Mission(Box::new(team.mission().clone()));
        let start = team.start_codes();
        Ok(Self {
            team,
            world,
            name,
            path: vec![start],
            return_: 0.0,
            started: false,
        })
    }

    /// Number of UAVs.
    #[getter]
    fn uavs(&self) -> usize {
        self.team.uavs()
    }
    /// Actions of one UAV (north, south, east, west, and hover when on).
    #[getter]
    fn num_actions(&self) -> usize {
        self.team.num_actions()
    }
    /// The action names.
    #[getter]
    fn action_names(&self) -> Vec<&'static str> {
        aru_uav::mission::ACTION_NAMES[..self.team.num_actions()].to_vec()
    }
    /// `(cells_x, cells_y)`.
    #[getter]
    fn shape(&self) -> (usize, usize) {
        self.team.shape()
    }
    /// The budget in moves.
    #[getter]
    fn budget(&self) -> usize {
        self.team.budget()
    }
    /// Moves made in this episode.
    #[getter]
    fn steps(&self) -> usize {
        self.team.steps()
    }
    /// Whether the flight has ended.
    #[getter]
    fn ended(&self) -> bool {
        self.team.is_done()
    }
    /// The team's return so far.
    #[getter]
    fn episode_return(&self) -> f64 {
        self.return_
    }
    /// Every UAV's `(ix, iy)` and whether it has landed.
    fn positions(&self) -> Vec<(usize, usize, bool)> {
        let codes = self.team.codes();
        let (nx, _) = self.team.shape();
        (0..self.team.uavs())
            .map(|i| {
                if self.team.airborne(&codes, i) {
                    (codes[i] % nx, codes[i] / nx, false)
                } else {
                    let l = self.team.landings()[i];
                    (l % nx, l / nx, true)
                }
            })
            .collect()
    }
    /// Start and landing cells `(ix, iy)` of every UAV.
    fn starts_landings(&self) -> (Vec<Cell>, Vec<Cell>) {
        let (nx, _) = self.team.shape();
        let xy = |c: &usize| (c % nx, c / nx);
        (
            self.team.starts().iter().map(xy).collect(),
            self.team.landings().iter().map(xy).collect(),
        )
    }
    /// The legal actions of UAV `uav` now: one int8 `0`/`1` per action (all zeros once it
    /// has landed).
    fn action_mask(&self, uav: usize) -> PyResult<Vec<i8>> {
        let i = self.uav(uav)?;
        let codes = self.team.codes();
        let na = self.team.num_actions();
        if !self.team.airborne(&codes, i) || self.team.is_done() {
            return Ok(vec![0; na]);
        }
        let m = self.team.legal_at(codes[i]);
        Ok((0..na).map(|a| (m >> a & 1) as i8).collect())
    }
    /// Starts a flight.
    fn reset(&mut self) {
        self.team.reset();
        self.path.clear();
        self.path.push(self.team.codes());
        self.return_ = 0.0;
        self.started = true;
    }
    /// One joint move, one action per UAV (a landed UAV's is ignored): a dict with the team
    /// `reward`, `ended`, `landed` (per UAV), `conflicts` (UAVs sent back), `refused` (a
    /// masked action was taken: the flight ends) and the team `metric`.
    fn step<'py>(&mut self, py: Python<'py>, actions: Vec<i64>) -> PyResult<Bound<'py, PyDict>> {
        if !self.started {
            return Err(PyRuntimeError::new_err(
                "step() before reset(): call reset() to start an episode",
            ));
        }
        let k = self.team.uavs();
        if actions.len() != k {
            return Err(PyValueError::new_err(format!(
                "actions has {} entries; allowed exactly {k} (one per UAV)",
                actions.len()
            )));
        }
        let mut a = [0usize; MAX_UAVS];
        for (i, &x) in actions.iter().enumerate() {
            if x < 0 || x as usize >= self.team.num_actions() {
                return Err(arg_error(
                    &format!("actions[{i}]"),
                    format!(
                        "= {x} is out of range; allowed 0 to {}",
                        self.team.num_actions() - 1
                    ),
                ));
            }
            a[i] = x as usize;
        }
        let o = self
            .team
            .step(&a)
            .map_err(|m| PyRuntimeError::new_err(m.to_string()))?;
        self.return_ += o.reward;
        self.path.push(o.codes);
        let d = PyDict::new(py);
        d.set_item("reward", o.reward)?;
        d.set_item("ended", o.end)?;
        d.set_item(
            "landed",
            (0..k)
                .map(|i| !self.team.airborne(&o.codes, i))
                .collect::<Vec<bool>>(),
        )?;
        d.set_item("conflicts", o.conflicts)?;
        d.set_item("refused", o.refused)?;
        d.set_item("metric", o.metric)?;
        Ok(d)
    }
    /// The exact joint optimum (backward induction over the joint states), refused before
    /// any work beyond the memory limit (`max_memory_mb`, default `ARU_MAX_MEMORY_MB` or half
    /// the machine) or the time limit: a dict with its `value`, the joint `actions` (one list
    /// per move) and every UAV's `cells` `(ix, iy)` along it.
    #[pyo3(signature = (max_memory_mb=None))]
    fn joint_optimum<'py>(
        &self,
        py: Python<'py>,
        max_memory_mb: Option<u64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let limit = max_memory_mb.map_or_else(aru_front::memory::default_limit_bytes, |mb| {
            mb.saturating_mul(1_000_000)
        });
        let opt = aru_experiment::multi::joint_optimum(&self.team, limit)
            .map_err(|e| experiment_error(&e))?;
        let k = self.team.uavs();
        let (nx, _) = self.team.shape();
        let d = PyDict::new(py);
        d.set_item("value", opt.value)?;
        d.set_item(
            "actions",
            opt.actions
                .iter()
                .map(|a| a[..k].to_vec())
                .collect::<Vec<_>>(),
        )?;
        d.set_item(
            "cells",
            self.team
                .cells_along(&opt.codes)
                .into_iter()
                .map(|cs| cs.into_iter().map(|c| (c % nx, c / nx)).collect::<Vec<_>>())
                .collect::<Vec<_>>(),
        )?;
        d.set_item("joint_states", opt.states)?;
        Ok(d)
    }
    /// The map (one UAV's user metric per cell, the users, the zones) with every UAV's path
    /// so far in its own colour, as an `(height, width, 3)` uint8 array.
    #[pyo3(signature = (width_px=640, height_px=560))]
    fn render_rgb<'py>(
        &self,
        py: Python<'py>,
        width_px: u32,
        height_px: u32,
    ) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
        use numpy::{PyArray1, PyArrayMethods};
        if !(160..=4096).contains(&width_px) || !(160..=4096).contains(&height_px) {
            return Err(PyValueError::new_err(format!(
                "render size {width_px} x {height_px} px is out of range; allowed 160 to 4096 px per side"
            )));
        }
        let (nx, _) = self.team.shape();
        let cells: Vec<Vec<[usize; 2]>> = self
            .team
            .cells_along(&self.path)
            .into_iter()
            .map(|cs| cs.into_iter().map(|c| [c % nx, c / nx]).collect())
            .collect();
        let title = format!(
            "aru multi ({}): move {} of {}, return {:.3}",
            self.name,
            self.team.steps(),
            self.team.budget(),
            self.return_
        );
        let img = aru_study::multi::joint_trajectory_rgb(
            &self.world,
            self.team.mission(),
            &title,
            &cells,
            width_px,
            height_px,
        )
        .map_err(|e| PyRuntimeError::new_err(format!("cannot draw the map: {e}")))?;
        let (w, h) = (img.width as usize, img.height as usize);
        PyArray1::from_vec(py, img.pixels).reshape([h, w, 3])
    }
    /// The grid as text, north up: `0`-`3` the airborne UAVs, `#` a blocked cell, `.` the
    /// rest; then the move and the return.
    fn render_ansi(&self) -> String {
        let (nx, ny) = self.team.shape();
        let codes = self.team.codes();
        let mut grid: Vec<u8> = (0..nx * ny)
            .map(|c| {
                if self.team.mission().is_blocked_cell(c) {
                    b'#'
                } else {
                    b'.'
                }
            })
            .collect();
        for i in 0..self.team.uavs() {
            if self.team.airborne(&codes, i) {
                grid[codes[i]] = b'0' + i as u8;
            }
        }
        let mut s = String::new();
        for iy in (0..ny).rev() {
            s.push_str(std::str::from_utf8(&grid[iy * nx..(iy + 1) * nx]).unwrap_or(""));
            s.push('\n');
        }
        s.push_str(&format!(
            "move {} of {}, return {:.3}\n",
            self.team.steps(),
            self.team.budget(),
            self.return_
        ));
        s
    }
    fn __copy__(&self) -> Self {
        self.clone()
    }
    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }
}
