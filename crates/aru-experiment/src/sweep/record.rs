//! What a finished run of a sweep leaves behind, `runs/<id>.json`, and the merged table.

use crate::summary::RunSummary;
use crate::sweep::expand::Expanded;
use aru_uav::scenario::OptimumKind;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use toml::Value;

/// The record of one run: where it belongs (spec hash, run id, its point's values, typed as
/// the spec wrote them) and its [`RunSummary`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunRecord {
    /// Record format ([`crate::sweep::FORMAT`]).
    pub format: u32,
    /// Hash of the resolved spec the run belongs to.
    pub spec_hash: String,
    /// The run's id.
    pub run_id: String,
    /// Its point's values, one per axis key, in axis order.
    pub values: Vec<Value>,
    /// Seed index, `0..seeds` (the seed is in the summary: sweep seed + seed index).
    pub seed_index: usize,
    /// Method (`rl.algo`).
    pub method: String,
    /// Scenario (`rl.scenario`).
    pub scenario: String,
    /// States of the scenario's known model.
    pub states: usize,
    /// The run's numbers.
    pub summary: RunSummary,
}

impl RunRecord {
    /// The record without its wall-clock fields (two records of one run must agree on it).
    pub fn without_times(&self) -> RunRecord {
        let mut r = self.clone();
        r.summary.policy_time_s = 0.0;
        r.summary.wall_time_s = 0.0;
        r
    }

    /// The value of axis key number `column` (axis order) as a number, if it is one.
    pub fn number(&self, column: usize) -> Option<f64> {
        match self.values.get(column)? {
            Value::Integer(i) => Some(*i as f64),
            Value::Float(f) => Some(*f),
            _ => None,
        }
    }

    /// The value of axis key number `column` as text: a string as it is, anything else as
    /// TOML writes it.
    pub fn text(&self, column: usize) -> Option<String> {
        self.values.get(column).map(value_text)
    }
}

/// A configuration value as a table cell: a string as it is, anything else as TOML writes it.
pub fn value_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// A number as a cell: the shortest representation that reads back to the same f64
/// (deterministic bytes), `NaN` for a non-finite one.
fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        "NaN".into()
    }
}

fn opt(x: Option<usize>) -> String {
    x.map(|v| v.to_string()).unwrap_or_default()
}

/// The metric columns of the merged table, after `run_id` and the axis keys.
const METRIC_COLUMNS: [&str; 21] = [
    "seed_index",
    "seed",
    "method",
    "scenario",
    "states",
    "greedy_return",
    "expected_return",
    "optimum",
    "optimum_exact",
    "gap",
    "relative_gap",
    "success",
    "flight_steps",
    "shortest_steps",
    "flight_time_s",
    "flight_energy_j",
    "convergence_episode",
    "ratio_episode",
    "avg_reward_std",
    "episodes",
    "steps_total",
];

/// The merged table: one row per record, sorted by run id, columns `run_id`, the axis keys,
/// then the metrics; with `times`, the two wall-clock columns last (they differ between
/// machines and runs; everything else is the same bytes whatever the threads or shards).
pub fn merge_csv(columns: &[String], records: &[RunRecord], times: bool) -> String {
    let mut rs: Vec<&RunRecord> = records.iter().collect();
    rs.sort_by(|a, b| a.run_id.cmp(&b.run_id));
    let mut w = csv::WriterBuilder::new().from_writer(Vec::with_capacity(256 * (rs.len() + 1)));
    let mut head: Vec<&str> = vec!["run_id"];
    head.extend(columns.iter().map(String::as_str));
    head.extend(METRIC_COLUMNS);
    if times {
        head.extend(["policy_time_s", "wall_s"]);
    }
    // Writing into memory cannot fail; a failed record would be a bug in the csv crate.
    let mut ok = w.write_record(&head).is_ok();
    for r in rs {
        let s = &r.summary;
        let mut row = vec![r.run_id.clone()];
        row.extend(r.values.iter().map(value_text));
        row.extend([
            r.seed_index.to_string(),
            s.seed.to_string(),
            r.method.clone(),
            r.scenario.clone(),
            r.states.to_string(),
            num(s.trajectory_return),
            num(s.policy_expected_return),
            num(s.optimum),
            (s.optimum_kind == OptimumKind::Exact).to_string(),
            num(s.optimality_gap),
            num(s.relative_gap),
            s.reached_goal.to_string(),
            s.trajectory_steps.to_string(),
            s.shortest_steps.to_string(),
            num(s.flight_time_s),
            num(s.flight_energy_j),
            opt(s.convergence_episode),
            opt(s.first_ratio_consistent_le_delta),
            num(s.avg_reward_std),
            s.episodes_recorded.to_string(),
            s.steps_total.to_string(),
        ]);
        if times {
            row.push(num(s.policy_time_s));
            row.push(num(s.wall_time_s));
        }
        ok &= w.write_record(&row).is_ok();
    }
    debug_assert!(ok, "writing CSV into memory failed");
    let bytes = w.into_inner().unwrap_or_default();
    String::from_utf8(bytes).unwrap_or_default()
}

/// Checks records against the expansion: the same spec hash and record format, known ids, no
/// id twice, and each record's values, seed and method those its run id stands for. Returns
/// the ids of the runs that have no record (in id order).
pub fn missing_runs(ex: &Expanded, records: &[RunRecord]) -> Result<Vec<String>, String> {
    let mut have: BTreeSet<&str> = BTreeSet::new();
    let known: BTreeSet<&str> = ex.runs.iter().map(|r| r.id.as_str()).collect();
    for r in records {
        if r.spec_hash != ex.hash {
            return Err(format!(
                "record {} belongs to sweep {}, not to this sweep ({})",
                r.run_id, r.spec_hash, ex.hash
            ));
        }
        if r.format != crate::sweep::expand::FORMAT {
            return Err(format!(
                "record {} has format {}; this aru reads format {}",
                r.run_id,
                r.format,
                crate::sweep::expand::FORMAT
            ));
        }
        let Some(run) = ex.runs.iter().find(|x| x.id == r.run_id) else {
            return Err(format!("record {} is not a run of this sweep", r.run_id));
        };
        // The record must say what its run id says: its point's values, seed and method.
        let point = &ex.points[run.point];
        if r.values != point.values() {
            return Err(format!(
                "record {} holds the values {:?}, but its run is the point {:?}",
                r.run_id,
                r.values.iter().map(value_text).collect::<Vec<_>>(),
                point.values().iter().map(value_text).collect::<Vec<_>>()
            ));
        }
        if r.seed_index != run.seed_index || r.summary.seed != run.seed {
            return Err(format!(
                "record {} holds seed index {} and seed {}, but its run has seed index {} and seed {}",
                r.run_id, r.seed_index, r.summary.seed, run.seed_index, run.seed
            ));
        }
        if let Some((_, Value::String(algo))) = point.overrides.iter().find(|(k, _)| k == "rl.algo")
            && *algo != r.method
        {
            return Err(format!(
                "record {} is a run of {}, but its point sets rl.algo = {algo:?}",
                r.run_id, r.method
            ));
        }
        if !known.contains(r.run_id.as_str()) {
            return Err(format!("record {} is not a run of this sweep", r.run_id));
        }
        if !have.insert(&r.run_id) {
            return Err(format!("run {} has two records", r.run_id));
        }
    }
    Ok(ex
        .runs
        .iter()
        .filter(|r| !have.contains(r.id.as_str()))
        .map(|r| r.id.clone())
        .collect())
}
