//! Sweeps as data: a base configuration, axes (one dotted key, or several keys that move
//! together, each with a list of values) and seeds expand into the cartesian product of
//! points times seeds, one expansion for `aru sweep` and `aru reproduce` alike:
//!
//! * [`spec`]: `aru sweep`'s specification (TOML), parsed and checked;
//! * [`expand`]: the resolved sweep, its hash, points and runs with stable ids, the shards,
//!   and every point's configuration checked before anything runs;
//! * [`plan`]: the checked points with their setups (points that differ only in the method
//!   share one [`crate::Setup`]: the scenario, its known model and its exact optimum are
//!   built once), a run of the sweep, its record, and the memory of a sweep run;
//! * [`record`]: what a finished run leaves behind ([`RunRecord`]: its point's values as
//!   typed TOML values and its [`crate::summary::RunSummary`]), the merged table (through the
//!   `csv` crate) and the check of records against the expansion.
//!
//! Runs execute in parallel, each on its own random streams, so the results do not depend on
//! the thread count, the shard split or the order.

pub mod expand;
pub mod plan;
pub mod record;
pub mod spec;

pub use expand::{Expanded, FORMAT, Shard, SweepRun, check_points, expand};
pub use plan::Plan;
pub use record::{RunRecord, merge_csv, missing_runs};
pub use spec::{SpecError, SweepSpec, parse_spec};

use aru_config::{Builder, ConfigError, Origin, Valid};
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

/// A point of a sweep: its index and the values its axes set.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Index in expansion order.
    pub index: usize,
    /// `(dotted key, value)` for every key of every axis.
    pub overrides: Vec<(String, Value)>,
}

impl Point {
    /// The values of the point, one per axis key, in axis order.
    pub fn values(&self) -> Vec<Value> {
        self.overrides.iter().map(|(_, v)| v.clone()).collect()
    }
}

/// The points of `axes` expanded as a cartesian product, in expansion order (the first axis
/// varies slowest, the last fastest).
pub fn points(axes: &[SweepAxis]) -> Vec<Point> {
    let mut out = vec![Vec::new()];
    for axis in axes {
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

/// The configuration of a point: the base with the point's values, checked. `label` names
/// the sweep in messages.
pub fn realise(base: &Builder, point: &Point, label: &str) -> Result<Valid, ConfigError> {
    let mut b = base.clone();
    for (k, v) in &point.overrides {
        b.set(k, v.clone(), Origin::other(format!("{label}: {k} = {v}")));
    }
    b.build()
}
