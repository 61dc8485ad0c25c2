//! `aru.train(...)`: one run of `aru train` (one method, one scenario, one seed) from Python,
//! through the same `aru_experiment::run_one`, so its numbers are the CLI's for the same
//! configuration and seed: the per-episode records, the learned Q table, the greedy flight on
//! the evaluation stream, and the exact optimum and gap. The numbers of the run are its
//! [`RunSummary`] (`aru train`'s `summary.json` lists the same per run), whole under the key
//! `"summary"`.

use crate::config;
use crate::convert;
use crate::errors::experiment_error;
use crate::info::ScenarioInfo;
use aru_experiment::method::method;
use aru_experiment::summary::{RunSummary, summaries};
use aru_experiment::{SavedPolicy, Setup, run_one};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use toml::Value;

/// `train(config=None, *, scenario=None, algo=None, episodes=None, seed=None)`: each argument
/// given sets its key (`rl.scenario`, `rl.algo`, `rl.episodes`, `rl.seed`) after `config`, as
/// `aru train`'s flags do. Returns a dict (see `aru/_aru.pyi`).
#[pyfunction]
#[pyo3(signature = (config=None, *, scenario=None, algo=None, episodes=None, seed=None))]
pub fn train<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    scenario: Option<&str>,
    algo: Option<&str>,
    episodes: Option<i64>,
    seed: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut b = config::builder(config)?;
    if let Some(s) = scenario {
        config::fix(
            &mut b,
            "rl.scenario",
            Value::String(s.into()),
            format!("train(scenario={s:?})"),
        );
    }
    if let Some(a) = algo {
        config::fix(
            &mut b,
            "rl.algo",
            Value::String(a.into()),
            format!("train(algo={a:?})"),
        );
    }
    if let Some(e) = episodes {
        config::fix(
            &mut b,
            "rl.episodes",
            Value::Integer(e),
            format!("train(episodes={e})"),
        );
    }
    if let Some(s) = seed {
        let v = config::seed_arg("seed", s)?;
        let v = i64::try_from(v).map_err(|_| {
            crate::errors::arg_error(
                "seed",
                format!("= {v} is out of range; allowed 0 to {}", i64::MAX),
            )
        })?;
        config::fix(
            &mut b,
            "rl.seed",
            Value::Integer(v),
            format!("train(seed={v})"),
        );
    }
    let valid = config::build(&b)?;
    let rl = valid.spec().rl.clone();
    let (run, setup) = py
        .detach(|| -> Result<_, aru_experiment::ExperimentError> {
            let setup = Setup::new(&valid, rl.scenario, rl.episodes)?;
            let run = run_one(&setup, method(rl.algo).as_ref(), rl.seed, &|| {})?;
            Ok((run, setup))
        })
        .map_err(|e| experiment_error(&e))?;

    // As `aru train` reports it: a lower bound is raised to the run's own policy.
    let (optimum, per_run) = summaries(&setup, std::slice::from_ref(&run));
    let summary: &RunSummary = &per_run[0];

    let d = PyDict::new(py);
    d.set_item("scenario", rl.scenario.name())?;
    d.set_item("algo", rl.algo.name())?;
    d.set_item("seed", summary.seed)?;
    d.set_item("episodes", rl.episodes)?;
    let SavedPolicy::Tabular { q } = run.policy.saved();
    let q_arr = PyArray1::from_slice(py, q.values()).reshape([q.num_states(), q.num_actions()])?;
    d.set_item("q", q_arr)?;
    let e = &run.episodes;
    let f = |g: &dyn Fn(&aru_rl::EpisodeRecord) -> f64| -> Vec<f64> { e.iter().map(g).collect() };
    d.set_item("episode_return", PyArray1::from_vec(py, f(&|r| r.return_)))?;
    d.set_item(
        "episode_steps",
        PyArray1::from_vec(py, e.iter().map(|r| r.steps as i64).collect()),
    )?;
    d.set_item("episode_q0", PyArray1::from_vec(py, f(&|r| r.q0)))?;
    d.set_item(
        "episode_running_ar",
        PyArray1::from_vec(py, f(&|r| r.running_ar)),
    )?;
    d.set_item(
        "episode_terminated",
        PyArray1::from_vec(py, e.iter().map(|r| r.terminated).collect()),
    )?;
    d.set_item(
        "episode_truncated",
        PyArray1::from_vec(py, e.iter().map(|r| r.truncated).collect()),
    )?;
    d.set_item("steps_total", summary.steps_total)?;
    let t = &run.trajectory;
    let traj = PyDict::new(py);
    traj.set_item(
        "states",
        PyArray1::from_vec(py, t.states.iter().map(|&s| s as i64).collect()),
    )?;
    let pts: Vec<f64> = t.points_m.iter().flatten().copied().collect();
    traj.set_item(
        "points_m",
        PyArray1::from_vec(py, pts).reshape([t.points_m.len(), 3])?,
    )?;
    traj.set_item("return", summary.trajectory_return)?;
    traj.set_item("steps", summary.trajectory_steps)?;
    traj.set_item("reached_goal", summary.reached_goal)?;
    traj.set_item("flight_length_m", summary.flight_length_m)?;
    traj.set_item("flight_time_s", summary.flight_time_s)?;
    traj.set_item("energy_j", summary.flight_energy_j)?;
    d.set_item("trajectory", traj)?;
    d.set_item("optimum", ScenarioInfo::optimum_dict(py, &optimum)?)?;
    d.set_item("best_expected_return", optimum.value)?;
    d.set_item("policy_expected_return", summary.policy_expected_return)?;
    d.set_item("optimality_gap", summary.optimality_gap)?;
    d.set_item("summary", convert::to_python(py, summary)?)?;
    d.set_item("config_toml", valid.to_toml())?;
    Ok(d)
}

/// `config_toml(config=None)`: the checked configuration as TOML (every key), as `aru config
/// show` prints it; raises `ConfigError` as any entry point would.
#[pyfunction]
#[pyo3(signature = (config=None))]
pub fn config_toml(config: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
    let b = config::builder(config)?;
    Ok(config::build(&b)?.to_toml())
}

/// The embedded defaults with their comments (`aru config default`).
#[pyfunction]
pub fn default_config_toml() -> &'static str {
    aru_config::DEFAULT_TOML
}

/// `parse_set(arg)`: one `section.key=value` argument as `aru --set` reads it, as `(key,
/// value)` for a `config=` dict (the value one TOML value, or a bare word as a string).
#[pyfunction]
pub fn parse_set<'py>(py: Python<'py>, arg: &str) -> PyResult<(String, Bound<'py, PyAny>)> {
    let Some((key, raw)) = arg.split_once('=') else {
        return Err(crate::errors::config_error(
            &format!("--set {arg}: expected section.key=value"),
            Some("e.g. --set uav.altitude_m=120"),
        ));
    };
    let v = aru_config::parse_value(raw.trim()).map_err(|m| {
        crate::errors::config_error(
            &format!("config key `{}` (set in --set {arg}): {m}", key.trim()),
            None,
        )
    })?;
    Ok((key.trim().to_string(), config::to_python(py, &v)?))
}

/// `spread(values)`: the summary of a sample as aru's study computes it
/// (`aru_experiment::stats::spread`): a dict `n`, `mean`, `ci95` (the half-width of the
/// Student-t 95% interval of the mean; `None` for fewer than two values), `median`, `q1`,
/// `q3`, `min`, `max`.
#[pyfunction]
pub fn spread<'py>(py: Python<'py>, values: Vec<f64>) -> PyResult<Bound<'py, PyDict>> {
    let s = aru_experiment::stats::spread(&values);
    let d = PyDict::new(py);
    d.set_item("n", s.n)?;
    d.set_item("mean", s.mean)?;
    d.set_item("ci95", s.ci95)?;
    d.set_item("median", s.median)?;
    d.set_item("q1", s.q1)?;
    d.set_item("q3", s.q3)?;
    d.set_item("min", s.min)?;
    d.set_item("max", s.max)?;
    Ok(d)
}
