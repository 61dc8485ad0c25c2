//! `aru._aru.ScenarioInfo`: what one built scenario is, read-only and the same for every
//! episode and every copy: its sizes, names and units, its configuration, the geometry and
//! features of its states, its known model, and `aru train`'s optimum and policy returns.
//! [`crate::env::Env`] and [`crate::vector::VecEnv`] both expose it as `info`; the Python
//! classes delegate their scenario attributes to it (`python/aru/_info.py`).

use crate::config;
use crate::convert::word;
use crate::errors::arg_error;
use crate::model::Model;
use aru_uav::scenario::Scenario;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::Arc;

/// One known-model transition: `(state, action, next_state, probability, reward)`.
type Transition = (usize, usize, usize, f64, f64);

/// A built scenario, read-only (shared with the environment it came from).
#[pyclass(module = "aru._aru", name = "ScenarioInfo", frozen)]
#[derive(Clone)]
pub struct ScenarioInfo {
    model: Arc<Model>,
}

impl ScenarioInfo {
    pub fn new(model: Arc<Model>) -> Self {
        Self { model }
    }

    /// The optimum as a dict `value`, `kind`, `method`.
    pub fn optimum_dict<'py>(
        py: Python<'py>,
        o: &aru_uav::scenario::Optimum,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("value", o.value)?;
        d.set_item("kind", word(&o.kind)?)?;
        d.set_item("method", &o.method)?;
        Ok(d)
    }
}

#[pymethods]
impl ScenarioInfo {
    /// `"grid"`, `"updown"` or `"mission"`.
    #[getter]
    fn scenario(&self) -> &'static str {
        self.model.kind.name()
    }

    /// `"index"` or `"features"`.
    #[getter]
    fn observation(&self) -> PyResult<String> {
        self.model.observation.name()
    }

    /// The number of states.
    #[getter]
    fn num_states(&self) -> usize {
        self.model.num_states()
    }

    /// The number of actions.
    #[getter]
    fn num_actions(&self) -> usize {
        self.model.num_actions()
    }

    /// aru's step limit of an episode (truncation).
    #[getter]
    fn max_steps(&self) -> usize {
        self.model.max_steps
    }

    /// The state of A.
    #[getter]
    fn start_state(&self) -> usize {
        self.model.world.start_state()
    }

    /// The fewest steps from A to B.
    #[getter]
    fn shortest_steps(&self) -> usize {
        self.model.world.shortest_steps()
    }

    /// The actions' names, in order.
    #[getter]
    fn action_names(&self) -> Vec<&'static str> {
        self.model.world.action_names().to_vec()
    }

    /// The features' names, in order (`observation="features"`): seven, and for the mission
    /// an eighth, `moves_left`.
    #[getter]
    fn feature_names(&self) -> Vec<&'static str> {
        self.model.features.names.clone()
    }

    /// The features' lower bounds (the `Box`'s `low`).
    #[getter]
    fn feature_low(&self) -> Vec<f32> {
        self.model.features.low.clone()
    }

    /// The features' upper bounds (the `Box`'s `high`).
    #[getter]
    fn feature_high(&self) -> Vec<f32> {
        self.model.features.high.clone()
    }

    /// Whether some state has an action that is not legal (`info["action_mask"]` is not all
    /// ones): the mission with `mission.invalid_moves = "masked"`.
    #[getter]
    fn masks_actions(&self) -> bool {
        self.model.masks_actions
    }

    /// The link metric's name (`grid.metric`).
    #[getter]
    fn metric_name(&self) -> &'static str {
        self.model.world.metric_name()
    }

    /// The link metric's unit.
    #[getter]
    fn metric_unit(&self) -> &'static str {
        self.model.world.metric_unit()
    }

    /// UAV speed, m/s (the flight's time).
    #[getter]
    fn speed_mps(&self) -> f64 {
        self.model.speed_mps
    }

    /// Propulsion power at the UAV's speed, W (the flight's energy).
    #[getter]
    fn power_w(&self) -> f64 {
        self.model.power.power_w(self.model.speed_mps)
    }

    /// Whether `state` is B.
    fn is_goal(&self, state: usize) -> bool {
        state < self.model.num_states() && self.model.world.is_goal(state)
    }

    /// The checked configuration as TOML (every key; loads back as `config=`), as `aru config
    /// show` prints it.
    #[getter]
    fn config_toml(&self) -> String {
        self.model.valid.to_toml()
    }

    /// The checked configuration, a dict of sections (every key).
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t: toml::Table = self.model.valid.to_toml().parse().map_err(|e| {
            PyRuntimeError::new_err(format!("cannot read back the configuration: {e}"))
        })?;
        config::to_python(py, &toml::Value::Table(t))
    }

    /// Cell centre `[x_m, y_m, h_m]` of every state, `(num_states, 3)`.
    fn centres_m<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = self.model.centres_m.iter().flatten().copied().collect();
        PyArray1::from_vec(py, flat).reshape([self.model.num_states(), 3])
    }

    /// The feature vector of every state, `(num_states, len(feature_names))` float32.
    fn state_features<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let f = &self.model.features;
        let table = if f.table.is_empty() {
            f.build(&self.model.world)
        } else {
            f.table.clone()
        };
        PyArray1::from_vec(py, table).reshape([self.model.num_states(), f.dim])
    }

    /// The expected metric of every state (midpoint rule), in the metric's unit.
    fn expected_metric<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.model.world.expected_metric())
    }

    /// The expected reward of every state's cell.
    fn expected_reward<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.model.world.expected_reward())
    }

    /// The scenario's known model (what aru's DP solves): a dict of arrays `state`, `action`,
    /// `next_state`, `prob`, `reward` (one entry per transition), `terminal` and the ints
    /// `num_states`, `num_actions`, `start`.
    fn known_model<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let k = self.model.world.known_model();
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

    /// The best expected undiscounted return from A within `max_steps`, as `aru train`
    /// reports it: `{"value": float, "kind": "exact" | "lower-bound" | "unknown", "method":
    /// str}`. `"exact"` under the default `grid.reward_rule = "markov"` (and for the up/down
    /// MDP and the mission); the `"paper"` rule's optimum is exact only up to 16 cells.
    /// `"stationary"`: whether a stationary policy (one action per state, which is what an
    /// agent observing `"index"` or `"features"` can be) attains it, `True` / `False`, or
    /// `None` where it is not known (the `"paper"` rule); `"stationary_value"`: the exact
    /// return of the best stationary policy found (the optimum when it attains it, else a
    /// lower bound on the best stationary return: `aru_rl::horizon::stationary_optimum`).
    /// Where no stationary policy attains it, the time-aware observations (`"index-time"`,
    /// `"features-time"`) make it reachable. Computed once per configuration.
    fn optimum<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (o, st) =
            py.detach(|| -> PyResult<_> { Ok((self.model.optimum()?, self.model.stationary()?)) })?;
        let d = Self::optimum_dict(py, &o)?;
        match st {
            Some(st) => {
                d.set_item("stationary", st.attains)?;
                d.set_item("stationary_value", st.value)?;
            }
            None => {
                d.set_item("stationary", py.None())?;
                d.set_item("stationary_value", f64::NAN)?;
            }
        }
        Ok(d)
    }

    /// The number of `"index"` observations: `num_states`, or `num_states * (max_steps + 1)`
    /// for `"index-time"` (`Discrete`'s `n`).
    #[getter]
    fn num_observations(&self) -> usize {
        self.model.num_observations()
    }

    /// `optimum()["value"]`: `aru train`'s `best_expected_return`.
    fn best_expected_return(&self, py: Python<'_>) -> PyResult<f64> {
        Ok(py.detach(|| self.model.optimum())?.value)
    }

    /// The expected undiscounted return from A within `max_steps` of the deterministic policy
    /// `actions[state]` (anything `numpy.ascontiguousarray(actions, dtype=numpy.int64)`
    /// reads), as `aru train` computes `policy_expected_return`.
    fn policy_expected_return(&self, py: Python<'_>, actions: &Bound<'_, PyAny>) -> PyResult<f64> {
        let np = py.import("numpy")?;
        let kw = PyDict::new(py);
        kw.set_item("dtype", np.getattr("int64")?)?;
        let array = np.call_method("ascontiguousarray", (actions,), Some(&kw))?;
        let array: PyReadonlyArray1<'_, i64> = array.extract()?;
        let a = array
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

    /// The best expected undiscounted return from every state with the whole step limit
    /// left (`V_H`, `H = max_steps`, by backward induction on the known model;
    /// `optimal_values()[start_state]` is `optimum()["value"]` up to rounding), `(num_states,)`.
    fn optimal_values<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let setup = self.model.exact_setup("optimal_values()")?;
        let h = self.model.max_steps;
        let v = py.detach(|| aru_rl::horizon::optimal_values(&setup.known, h));
        Ok(PyArray1::from_vec(py, v))
    }

    /// An optimal policy. `time_dependent=False`: one action per state, `(num_states,)`
    /// int64, where a stationary policy attains the optimum (`optimum()["stationary"]`;
    /// refused otherwise). `time_dependent=True`: `(max_steps, num_states)` int64, row `t`
    /// the action after `t` steps (for the `"index-time"` / `"features-time"` observations).
    #[pyo3(signature = (time_dependent=false))]
    fn optimal_policy<'py>(
        &self,
        py: Python<'py>,
        time_dependent: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let setup = self.model.exact_setup("optimal_policy()")?;
        let (n, h) = (self.model.num_states(), self.model.max_steps);
        if time_dependent {
            let bytes = (h as u64).saturating_mul(n as u64).saturating_mul(16);
            let limit = aru_front::memory::default_limit_bytes();
            if bytes > limit {
                return Err(arg_error(
                    "time_dependent",
                    format!(
                        "= True: the policy of {h} steps x {n} states needs about {} MB, above the limit of {} MB (ARU_MAX_MEMORY_MB)",
                        bytes >> 20,
                        limit >> 20
                    ),
                ));
            }
            let pi = py.detach(|| aru_rl::horizon::time_dependent_policy(&setup.known, h));
            let pi: Vec<i64> = pi.into_iter().map(|a| a as i64).collect();
            return Ok(PyArray1::from_vec(py, pi).reshape([h, n])?.into_any());
        }
        let st = py.detach(|| self.model.stationary())?;
        match st {
            Some(st) if st.attains => {
                let pi: Vec<i64> = st.policy.iter().map(|&a| a as i64).collect();
                Ok(PyArray1::from_vec(py, pi).into_any())
            }
            Some(st) => Err(arg_error(
                "time_dependent",
                format!(
                    "= False: no stationary policy found attains the optimum ({} against {}): call optimal_policy(time_dependent=True), observed through \"index-time\" or \"features-time\"",
                    st.value, setup.optimum.value
                ),
            )),
            None => Err(arg_error(
                "time_dependent",
                "= False: whether a stationary policy attains the optimum is not known here (work limit): call optimal_policy(time_dependent=True)",
            )),
        }
    }

    /// The exact expected undiscounted return from A within `max_steps` of the stochastic
    /// stationary policy `probs`, `(num_states, num_actions)`, row `s` the probability of each
    /// action in `s` (rows of non-negative numbers summing to 1; only legal actions may have a
    /// probability; terminal states' rows are not read).
    fn stochastic_policy_expected_return(
        &self,
        py: Python<'_>,
        probs: &Bound<'_, PyAny>,
    ) -> PyResult<f64> {
        let setup = self
            .model
            .exact_setup("stochastic_policy_expected_return()")?;
        let (n, na) = (self.model.num_states(), self.model.num_actions());
        let p = float_table(py, probs, "probs", n, na)?;
        let known = &setup.known;
        for s in (0..n).filter(|&s| !known.is_terminal(s)) {
            let row = &p[s * na..(s + 1) * na];
            if let Some((a, &x)) = row
                .iter()
                .enumerate()
                .find(|(_, x)| !(**x >= 0.0 && x.is_finite()))
            {
                return Err(arg_error(
                    &format!("probs[{s}, {a}]"),
                    format!("= {x} is out of range; allowed 0 to 1"),
                ));
            }
            let sum: f64 = row.iter().sum();
            if (sum - 1.0).abs() > 1e-9 {
                return Err(arg_error(
                    &format!("probs[{s}]"),
                    format!("sums to {sum}; allowed 1 (within 1e-9)"),
                ));
            }
            let legal = self.model.legal_mask(&self.model.world, s);
            if let Some(a) = (0..na).find(|&a| row[a] > 0.0 && legal >> a & 1 == 0) {
                return Err(arg_error(
                    &format!("probs[{s}, {a}]"),
                    format!(
                        "= {} is out of range: action {a} is not legal in state {s}; allowed 0",
                        row[a]
                    ),
                ));
            }
        }
        let h = self.model.max_steps;
        Ok(py.detach(|| aru_rl::horizon::stochastic_policy_return(known, &p, h)))
    }

    /// The exact expected undiscounted return from A of the time-dependent policy `actions`,
    /// `(max_steps, num_states)` ints, row `t` the action after `t` steps (what an agent on
    /// the `"index-time"` / `"features-time"` observations is).
    fn time_policy_expected_return(
        &self,
        py: Python<'_>,
        actions: &Bound<'_, PyAny>,
    ) -> PyResult<f64> {
        let setup = self.model.exact_setup("time_policy_expected_return()")?;
        let (n, na, h) = (
            self.model.num_states(),
            self.model.num_actions(),
            self.model.max_steps,
        );
        let a = int_table(py, actions, "actions", h, n, na)?;
        Ok(py.detach(|| aru_rl::horizon::time_dependent_policy_return(&setup.known, &a, h)))
    }

    /// The legal actions of every state, `(num_states, num_actions)` int8, 1 for a legal action
    /// (what `info["action_mask"]` holds in that state).
    fn legal_actions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i8>>> {
        let (n, na) = (self.model.num_states(), self.model.num_actions());
        let mut m = vec![0i8; n * na];
        for s in 0..n {
            Model::write_mask(
                self.model.legal_mask(&self.model.world, s),
                &mut m[s * na..(s + 1) * na],
            );
        }
        PyArray1::from_vec(py, m).reshape([n, na])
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
        d.set_item("access_models", access_models(py, scene, l.subregions())?)?;
        let (nx, ny, _) = g.shape();
        d.set_item("cells", (nx, ny))?;
        let [cx, cy] = g.cell_size_m();
        d.set_item("cell_m", (cx, cy))?;
        let [hx, hy] = g.offset_half_width_m();
        d.set_item("offset_half_width_m", (hx, hy))?;
        d.set_item("altitude_m", spec.altitudes_m[0])?;
        d.set_item("start", (spec.start[0], spec.start[1]))?;
        d.set_item("goal", (spec.goal[0], spec.goal[1]))?;
        d.set_item("reward_rule", word(&spec.rule)?)?;
        let (moves, bump) = g.move_costs();
        d.set_item("move_costs", (moves[0], moves[1], moves[2], moves[3]))?;
        d.set_item("bump_cost", bump)?;
        d.set_item("landing_bonus", spec.landing_bonus)?;
        d.set_item("max_steps", g.max_steps())?;
        let r = g.reward_fn();
        d.set_item("reward_form", word(&r.form)?)?;
        d.set_item("normalisation", word(&r.normaliser.kind)?)?;
        d.set_item("normaliser_offset", r.normaliser.offset)?;
        d.set_item("normaliser_scale", r.normaliser.scale)?;
        d.set_item("minmax_floor", aru_uav::reward::MINMAX_FLOOR)?;
        d.set_item("path_loss_table", spec.path_loss_table)?;
        // The hover action's number (grid.hover_action), None without it.
        d.set_item("hover_action", g.hover_action())?;
        Ok(d)
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    fn __repr__(&self) -> PyResult<String> {
        Ok(format!(
            "aru._aru.ScenarioInfo(scenario={:?}, states={}, actions={}, observation={:?})",
            self.model.kind.name(),
            self.model.num_states(),
            self.model.num_actions(),
            self.model.observation.name()?
        ))
    }
}

/// Each sub-region's access A2G model as a dict (`a`, `b`, `eta_los_db`, `eta_nlos_db`,
/// `fc_hz`, `los_model`, `fspl_at_1m_db`).
fn access_models<'py>(
    py: Python<'py>,
    scene: &aru_uav::scene::Scene,
    n: usize,
) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for s in 0..n {
        let m = scene.access_model(s);
        let d = PyDict::new(py);
        d.set_item("a", m.env.a)?;
        d.set_item("b", m.env.b)?;
        d.set_item("eta_los_db", m.env.eta_los_db)?;
        d.set_item("eta_nlos_db", m.env.eta_nlos_db)?;
        d.set_item("fc_hz", m.fc_hz)?;
        d.set_item("los_model", word(&m.los)?)?;
        d.set_item(
            "fspl_at_1m_db",
            aru_radio::propagation::fspl_db(1.0, m.fc_hz),
        )?;
        out.append(d)?;
    }
    Ok(out)
}

/// `value` as a C-contiguous float64 table of `rows x cols` (`numpy.ascontiguousarray`).
fn float_table(
    py: Python<'_>,
    value: &Bound<'_, PyAny>,
    name: &str,
    rows: usize,
    cols: usize,
) -> PyResult<Vec<f64>> {
    let np = py.import("numpy")?;
    let kw = PyDict::new(py);
    kw.set_item("dtype", np.getattr("float64")?)?;
    let array = np.call_method("ascontiguousarray", (value,), Some(&kw))?;
    let shape: Vec<usize> = array.getattr("shape")?.extract()?;
    if shape != [rows, cols] {
        return Err(arg_error(
            name,
            format!("has shape {shape:?}; expected ({rows}, {cols})"),
        ));
    }
    let array: PyReadonlyArray2<'_, f64> = array.extract()?;
    Ok(array
        .as_slice()
        .map_err(|e| arg_error(name, format!("must be contiguous: {e}")))?
        .to_vec())
}

/// `value` as a table of `rows x cols` actions (integers in `0..num_actions`; floats refused).
fn int_table(
    py: Python<'_>,
    value: &Bound<'_, PyAny>,
    name: &str,
    rows: usize,
    cols: usize,
    num_actions: usize,
) -> PyResult<Vec<usize>> {
    let np = py.import("numpy")?;
    let array = np.call_method1("asarray", (value,))?;
    let kind: String = array.getattr("dtype")?.getattr("kind")?.extract()?;
    if kind != "i" && kind != "u" {
        return Err(arg_error(
            name,
            format!("must hold integers (action indices), got dtype kind {kind:?}"),
        ));
    }
    let kw = PyDict::new(py);
    kw.set_item("dtype", np.getattr("int64")?)?;
    let array = np.call_method("ascontiguousarray", (array,), Some(&kw))?;
    let shape: Vec<usize> = array.getattr("shape")?.extract()?;
    if shape != [rows, cols] {
        return Err(arg_error(
            name,
            format!("has shape {shape:?}; expected ({rows}, {cols})"),
        ));
    }
    let array: PyReadonlyArray2<'_, i64> = array.extract()?;
    let a = array
        .as_slice()
        .map_err(|e| arg_error(name, format!("must be contiguous: {e}")))?;
    if let Some((i, &bad)) = a
        .iter()
        .enumerate()
        .find(|(_, x)| **x < 0 || **x as u64 >= num_actions as u64)
    {
        return Err(arg_error(
            &format!("{name}[{}, {}]", i / cols, i % cols),
            format!("= {bad} is out of range; allowed 0 to {}", num_actions - 1),
        ));
    }
    Ok(a.iter().map(|&x| x as usize).collect())
}
