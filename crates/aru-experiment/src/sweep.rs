//! Sweeps as data: a base configuration, axes (one dotted key, or several keys that move
//! together, each with a list of values) and seeds expand into the cartesian product of
//! points times seeds. Every point's configuration is built and checked before anything
//! runs; points that differ only in the method share one [`Setup`] (the scenario, its known
//! model and its exact optimum are built once). Runs execute in parallel, each on its own
//! random streams, so the results do not depend on the thread count or the order.

use crate::error::ExperimentError;
use crate::method::method;
use crate::run::{RunOutput, Setup, run_one};
use aru_config::MethodKind;
use aru_config::Valid;
use aru_config::{Builder, ConfigError, Origin, Problem};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::sync::Arc;
use toml::Value;

/// One axis: keys that move together and their values, `values[i][k]` for key `k` at step `i`.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepAxis {
    /// Dotted keys, e.g. `["grid.cells_x", "grid.cells_y"]`.
    pub keys: Vec<String>,
    /// One row per step, one value per key.
    pub values: Vec<Vec<Value>>,
}

impl SweepAxis {
    /// An axis of one key.
    pub fn one(key: &str, values: impl IntoIterator<Item = Value>) -> Self {
        Self {
            keys: vec![key.into()],
            values: values.into_iter().map(|v| vec![v]).collect(),
        }
    }
}

/// A sweep: axes expanded as a cartesian product (the first axis varies slowest), times seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// The axes.
    pub axes: Vec<SweepAxis>,
    /// The seeds of every point.
    pub seeds: Vec<u64>,
}

/// A point of a sweep: its index and the values its axes set.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Index in expansion order.
    pub index: usize,
    /// `(dotted key, value)` for every key of every axis.
    pub overrides: Vec<(String, Value)>,
}

impl Sweep {
    /// The points, in expansion order (the last axis varies fastest).
    pub fn points(&self) -> Vec<Point> {
        let mut out = vec![Vec::new()];
        for axis in &self.axes {
            let mut next = Vec::with_capacity(out.len() * axis.values.len());
            for prefix in &out {
                for row in &axis.values {
                    let mut p: Vec<(String, Value)> = prefix.clone();
                    p.extend(axis.keys.iter().cloned().zip(row.iter().cloned()));
                    next.push(p);
                }
            }
            out = next;
        }
        out.into_iter()
            .enumerate()
            .map(|(index, overrides)| Point { index, overrides })
            .collect()
    }
}

/// The configuration of a point: the base with the point's values, checked. `label` names
/// the sweep in messages.
pub fn realise(base: &Builder, point: &Point, label: &str) -> Result<Valid, ConfigError> {
    let mut b = base.clone();
    for (k, v) in &point.overrides {
        b.set(k, v.clone(), Origin::other(format!("{label}: {k} = {v}")));
    }
    b.build()
}

/// A sweep ready to run: every point checked, setups shared where only the method differs.
pub struct Plan {
    /// Per point: its configuration.
    pub configs: Vec<Arc<Valid>>,
    /// Per point: the index of its setup in `setups`.
    pub setup_of: Vec<usize>,
    /// The distinct setups.
    pub setups: Vec<Setup>,
    /// The runs: `(point, seed)`, point-major.
    pub runs: Vec<(usize, u64)>,
}

impl Plan {
    /// Builds and checks every point of `sweep` over `base`; all problems of all points are
    /// reported together, each prefixed by its point.
    pub fn new(base: &Builder, sweep: &Sweep, label: &str) -> Result<Plan, ExperimentError> {
        let points = sweep.points();
        let mut configs = Vec::with_capacity(points.len());
        let mut problems = Vec::new();
        for p in &points {
            match realise(base, p, label) {
                Ok(v) => configs.push(Arc::new(v)),
                Err(e) => problems.extend(e.problems.into_iter().map(|mut pr: Problem| {
                    pr.message = format!("{} (point {}) {}", label, p.index, pr.message);
                    pr
                })),
            }
        }
        if !problems.is_empty() {
            return Err(ConfigError { problems }.into());
        }
        let mut setups: Vec<Setup> = Vec::new();
        let mut by_key: BTreeMap<String, usize> = BTreeMap::new();
        let mut setup_of = Vec::with_capacity(configs.len());
        for v in &configs {
            let key = setup_key(v);
            let i = match by_key.get(&key) {
                Some(&i) => i,
                None => {
                    let s = v.spec();
                    setups.push(Setup::new(v, s.rl.scenario, s.rl.episodes)?);
                    by_key.insert(key, setups.len() - 1);
                    setups.len() - 1
                }
            };
            setup_of.push(i);
        }
        let runs = (0..configs.len())
            .flat_map(|p| sweep.seeds.iter().map(move |&s| (p, s)))
            .collect();
        Ok(Plan {
            configs,
            setup_of,
            setups,
            runs,
        })
    }

    /// The method of a point.
    pub fn method(&self, point: usize) -> MethodKind {
        self.configs[point].spec().rl.algo
    }

    /// The setup of a point.
    pub fn setup(&self, point: usize) -> &Setup {
        &self.setups[self.setup_of[point]]
    }

    /// Episodes of every run together.
    pub fn total_episodes(&self) -> u64 {
        self.runs
            .iter()
            .map(|&(p, _)| self.setup(p).learn.episodes as u64)
            .sum()
    }

    /// Runs everything in parallel; outputs in the order of `runs`.
    pub fn execute(&self, tick: &(dyn Fn() + Sync)) -> Result<Vec<RunOutput>, ExperimentError> {
        self.runs
            .par_iter()
            .map(|&(p, seed)| run_one(self.setup(p), method(self.method(p)).as_ref(), seed, tick))
            .collect()
    }
}

/// What a setup depends on: the configuration without the method and the seeds.
pub fn setup_key(v: &Valid) -> String {
    let mut s = v.spec().clone();
    s.rl.algo = MethodKind::QLearning;
    s.rl.seed = 0;
    s.rl.seeds = 1;
    toml::to_string(&s).unwrap_or_default()
}
