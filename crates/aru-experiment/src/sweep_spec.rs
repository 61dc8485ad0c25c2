//! Sweep specifications (`aru sweep`): a TOML text naming a base configuration, axes and a
//! number of seeds, parsed and checked here, expanded into runs with stable ids, and the
//! record each run leaves behind, merged into one table.
//!
//! * [`parse_spec`]: the text into a [`SweepSpec`], refusing unknown keys, empty axes, zipped
//!   rows of the wrong length and keys on two axes, each named with the spec and the axis;
//! * [`SweepSpec::base_builder`] then [`expand`]: the resolved sweep (every key of the base
//!   configuration written out, see [`Expanded::resolved`]), its hash, the points and the runs,
//!   every point's configuration checked before anything runs;
//! * a run's id is `<point hash>-s<seed index>`, the point hash a 64-bit FNV-1a hash of the
//!   point's canonical overrides (`key=value` lines sorted by key): ids do not depend on the
//!   thread count, the shard split, the order of the axes or the values of other axes;
//! * a run's seed is the sweep seed plus its seed index, the same for every point (common
//!   random numbers: methods and settings are compared on the same seeds), so one run can be
//!   repeated alone with `aru train --set rl.seed=<seed>` on its point's configuration;
//! * shard `K` of `N` holds the runs whose position in id order is `K` modulo `N`;
//! * [`RunRecord::new`] turns a [`RunOutput`] into the record; [`merge_csv`] writes the table.

use crate::error::ExperimentError;
use crate::run::{RunOutput, Setup};
use crate::stats::convergence;
use crate::sweep::{Point, Sweep, SweepAxis, realise};
use aru_config::MethodKind;
use aru_config::Valid;
use aru_config::{Builder, ConfigError, Problem};
use aru_uav::scenario::{OptimumKind, Scenario};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use toml::{Table, Value};

/// Version of the record and resolved-spec format (part of the spec hash).
pub const FORMAT: u32 = 1;

/// Most seeds per point.
pub const MAX_SEEDS: usize = 100_000;

/// Most runs in one sweep.
pub const MAX_RUNS: usize = 10_000_000;

/// A sweep specification refused: one line naming the spec (and axis), with a hint.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct SpecError {
    /// What is wrong, starting with the spec's name.
    pub message: String,
    /// How to fix it, where known.
    pub hint: Option<String>,
}

fn err(name: &str, msg: impl fmt::Display, hint: Option<&str>) -> SpecError {
    SpecError {
        message: format!("sweep spec {name}: {msg}"),
        hint: hint.map(str::to_string),
    }
}

/// A parsed sweep specification.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpec {
    /// The name shown in messages (the file's path).
    pub name: String,
    /// Seed of the sweep: run `s` of every point has seed `seed + s`.
    pub seed: u64,
    /// Seeds per point.
    pub seeds: usize,
    /// A configuration file, relative to the spec's directory (read by the caller).
    pub config: Option<String>,
    /// `section.key=value` settings applied after the file and `[base]`.
    pub set: Vec<String>,
    /// Configuration keys written in the spec itself (`[base]`, as in a configuration file).
    pub base: Option<Table>,
    /// The axes, the first varying slowest.
    pub axes: Vec<SweepAxis>,
}

const TOP_KEYS: [&str; 6] = ["seed", "seeds", "config", "set", "base", "axis"];

/// 1-based line of the first line of `text` that starts with `key` (then spaces and `=`, or
/// `[key`), for messages.
fn line_of(text: &str, key: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            let t = l.trim_start();
            t.strip_prefix(key)
                .is_some_and(|r| r.trim_start().starts_with('=') || r.starts_with(']'))
                || t.strip_prefix('[')
                    .and_then(|r| r.trim_start_matches('[').strip_prefix(key))
                    .is_some()
        })
        .map(|i| i + 1)
}

fn at_line(text: &str, key: &str) -> String {
    line_of(text, key)
        .map(|l| format!(" (line {l})"))
        .unwrap_or_default()
}

/// Parses and checks the text of a sweep specification named `name`.
pub fn parse_spec(name: &str, text: &str) -> Result<SweepSpec, SpecError> {
    let table: Table = text.parse().map_err(|e: toml::de::Error| {
        let line = e
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        err(
            name,
            format!(
                "not valid TOML{}: {}",
                line.map(|l| format!(" at line {l}")).unwrap_or_default(),
                e.message().trim()
            ),
            None,
        )
    })?;
    for k in table.keys() {
        if !TOP_KEYS.contains(&k.as_str()) {
            let near = strsim_closest(k, &TOP_KEYS);
            return Err(err(
                name,
                format!(
                    "unknown key `{k}`{}; allowed keys: {}",
                    at_line(text, k),
                    TOP_KEYS.join(", ")
                ),
                Some(&match near {
                    Some(n) => format!("did you mean `{n}`?"),
                    None => {
                        "configuration keys go in `set = [...]`, in `[base]` or on an axis".into()
                    }
                }),
            ));
        }
    }
    let seed = match table.get("seed") {
        None => 1,
        Some(Value::Integer(i)) if *i >= 0 => *i as u64,
        Some(v) => {
            return Err(err(
                name,
                format!(
                    "`seed = {v}`{} must be an integer >= 0",
                    at_line(text, "seed")
                ),
                None,
            ));
        }
    };
    let seeds = match table.get("seeds") {
        None => 1,
        Some(Value::Integer(i)) if (1..=MAX_SEEDS as i64).contains(i) => *i as usize,
        Some(v) => {
            return Err(err(
                name,
                format!(
                    "`seeds = {v}`{} must be an integer in 1..={MAX_SEEDS}",
                    at_line(text, "seeds")
                ),
                None,
            ));
        }
    };
    let config = match table.get("config") {
        None => None,
        Some(Value::String(s)) if !s.is_empty() => Some(s.clone()),
        Some(v) => {
            return Err(err(
                name,
                format!("`config = {v}` must be a file name (a non-empty string)"),
                None,
            ));
        }
    };
    let set = match table.get("set") {
        None => Vec::new(),
        Some(Value::Array(a)) => a
            .iter()
            .map(|v| match v {
                Value::String(s) => Ok(s.clone()),
                other => Err(err(
                    name,
                    format!("`set` holds {other}: each entry is a \"section.key=value\" string"),
                    Some("e.g. set = [\"rl.episodes=500\"]"),
                )),
            })
            .collect::<Result<_, _>>()?,
        Some(v) => {
            return Err(err(
                name,
                format!("`set = {v}` must be a list of \"section.key=value\" strings"),
                None,
            ));
        }
    };
    let base = match table.get("base") {
        None => None,
        Some(Value::Table(t)) => Some(t.clone()),
        Some(v) => {
            return Err(err(
                name,
                format!("`base = {v}` must be a table ([base] holding [base.rl] ... sections)"),
                None,
            ));
        }
    };
    let raw_axes = match table.get("axis") {
        None => Vec::new(),
        Some(Value::Array(a)) => a.clone(),
        Some(_) => {
            return Err(err(
                name,
                "`axis` must be an array of tables, each written [[axis]]",
                None,
            ));
        }
    };
    let mut axes = Vec::with_capacity(raw_axes.len());
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    for (i, raw) in raw_axes.iter().enumerate() {
        let axis = parse_axis(name, i, raw)?;
        for k in &axis.keys {
            if let Some(j) = seen.insert(k.clone(), i) {
                return Err(err(
                    name,
                    format!("axis {i}: key `{k}` is already on axis {j}"),
                    Some("a key moves on one axis; zip keys that move together with keys = [...]"),
                ));
            }
        }
        axes.push(axis);
    }
    let runs = axes
        .iter()
        .try_fold(seeds, |n: usize, a| n.checked_mul(a.values.len()))
        .filter(|&n| n <= MAX_RUNS);
    if runs.is_none() {
        return Err(err(
            name,
            format!("more than {MAX_RUNS} runs (points times seeds)"),
            Some("split the study into several sweeps"),
        ));
    }
    Ok(SweepSpec {
        name: name.into(),
        seed,
        seeds,
        config,
        set,
        base,
        axes,
    })
}

fn strsim_closest<'a>(word: &str, allowed: &[&'a str]) -> Option<&'a str> {
    allowed
        .iter()
        .map(|a| (strsim::jaro_winkler(word, a), *a))
        .filter(|(s, _)| *s > 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, a)| a)
}

fn parse_axis(name: &str, i: usize, raw: &Value) -> Result<SweepAxis, SpecError> {
    let Value::Table(t) = raw else {
        return Err(err(name, format!("axis {i} must be a table"), None));
    };
    for k in t.keys() {
        if !["key", "keys", "values"].contains(&k.as_str()) {
            return Err(err(
                name,
                format!("axis {i}: unknown key `{k}`; allowed keys: key, keys, values"),
                None,
            ));
        }
    }
    let keys: Vec<String> = match (t.get("key"), t.get("keys")) {
        (Some(Value::String(k)), None) => vec![k.clone()],
        (None, Some(Value::Array(ks))) if !ks.is_empty() => ks
            .iter()
            .map(|k| match k {
                Value::String(s) => Ok(s.clone()),
                other => Err(err(
                    name,
                    format!("axis {i}: `keys` holds {other}, not a dotted key string"),
                    None,
                )),
            })
            .collect::<Result<_, _>>()?,
        (Some(_), Some(_)) => {
            return Err(err(
                name,
                format!("axis {i} has both `key` and `keys`"),
                Some(
                    "one key: key = \"rl.gamma\"; keys that move together: keys = [\"grid.cells_x\", \"grid.cells_y\"]",
                ),
            ));
        }
        _ => {
            return Err(err(
                name,
                format!("axis {i} needs `key = \"section.key\"` or a non-empty `keys = [...]`"),
                None,
            ));
        }
    };
    let dup: BTreeSet<&String> = keys.iter().collect();
    if dup.len() != keys.len() {
        return Err(err(
            name,
            format!("axis {i}: a key is repeated in `keys`"),
            None,
        ));
    }
    let values = match t.get("values") {
        Some(Value::Array(v)) if !v.is_empty() => v,
        Some(Value::Array(_)) => {
            return Err(err(
                name,
                format!("axis {i} (`{}`) has no values", keys.join("`, `")),
                Some("give at least one value, or remove the axis"),
            ));
        }
        _ => {
            return Err(err(
                name,
                format!("axis {i} (`{}`) needs `values = [...]`", keys.join("`, `")),
                None,
            ));
        }
    };
    let mut rows = Vec::with_capacity(values.len());
    for (j, v) in values.iter().enumerate() {
        let row = if keys.len() == 1 {
            vec![v.clone()]
        } else {
            match v {
                Value::Array(r) if r.len() == keys.len() => r.clone(),
                other => {
                    return Err(err(
                        name,
                        format!(
                            "axis {i} (`{}`), value {j} = {other}: a zipped axis needs rows of {} values, one per key",
                            keys.join("`, `"),
                            keys.len()
                        ),
                        Some("e.g. values = [[5, 5], [10, 10]]"),
                    ));
                }
            }
        };
        rows.push(row);
    }
    let distinct: BTreeSet<String> = rows.iter().map(|r| canonical_row(r)).collect();
    if distinct.len() != rows.len() {
        return Err(err(
            name,
            format!("axis {i} (`{}`) repeats a value", keys.join("`, `")),
            Some("each value once; more samples of a point are more seeds"),
        ));
    }
    Ok(SweepAxis { keys, values: rows })
}

fn canonical_row(r: &[Value]) -> String {
    r.iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

impl SweepSpec {
    /// Runs of the sweep: the seeds times the product of the axes' lengths (saturating).
    pub fn run_count(&self) -> usize {
        self.axes
            .iter()
            .fold(self.seeds, |n, a| n.saturating_mul(a.values.len()))
    }

    /// The base configuration: the embedded defaults, then the configuration file's text
    /// (`config`, named `config_name` in messages; the caller reads it), then `[base]`, then
    /// `set`.
    pub fn base_builder(&self, config: Option<(&str, &str)>) -> Builder {
        let mut b = Builder::new();
        if let Some((n, text)) = config {
            b.file(n, text);
        }
        if let Some(t) = &self.base {
            b.file(&format!("{} [base]", self.name), &t.to_string());
        }
        for s in &self.set {
            b.set_arg(s);
        }
        b
    }
}

/// 64-bit FNV-1a hash.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// One run of a sweep.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SweepRun {
    /// `<point hash>-s<seed index>`.
    pub id: String,
    /// Index of its point in expansion order.
    pub point: usize,
    /// Seed index, `0..seeds`.
    pub seed_index: usize,
    /// The run's seed, sweep seed + seed index.
    pub seed: u64,
}

/// A sweep expanded: its resolved text and hash, the points and the runs (in id order).
#[derive(Debug, Clone)]
pub struct Expanded {
    /// The resolved specification: seeds, axes and every key of the base configuration
    /// (`[base]`), with no file or `set` left to read. Parsing it gives the same hash.
    pub resolved: String,
    /// 16 hex digits of the FNV-1a hash of `resolved`.
    pub hash: String,
    /// The axis keys, in axis order (the table's value columns).
    pub columns: Vec<String>,
    /// The axes.
    pub axes: Vec<SweepAxis>,
    /// The points, in expansion order.
    pub points: Vec<Point>,
    /// The point hashes (16 hex digits), per point.
    pub point_ids: Vec<String>,
    /// The runs, sorted by id.
    pub runs: Vec<SweepRun>,
    /// The base configuration.
    pub base: Builder,
}

/// Expands `spec` over `base` (from [`SweepSpec::base_builder`]) without checking the points'
/// configurations (see [`check_points`]).
pub fn expand(spec: &SweepSpec, base: Builder) -> Result<Expanded, SpecError> {
    let mut doc = Table::new();
    doc.insert("seed".into(), Value::Integer(spec.seed as i64));
    doc.insert("seeds".into(), Value::Integer(spec.seeds as i64));
    let axes: Vec<Value> = spec
        .axes
        .iter()
        .map(|a| {
            let mut t = Table::new();
            if a.keys.len() == 1 {
                t.insert("key".into(), Value::String(a.keys[0].clone()));
                t.insert(
                    "values".into(),
                    Value::Array(a.values.iter().map(|r| r[0].clone()).collect()),
                );
            } else {
                t.insert(
                    "keys".into(),
                    Value::Array(a.keys.iter().cloned().map(Value::String).collect()),
                );
                t.insert(
                    "values".into(),
                    Value::Array(a.values.iter().cloned().map(Value::Array).collect()),
                );
            }
            Value::Table(t)
        })
        .collect();
    doc.insert("axis".into(), Value::Array(axes));
    // The run configuration only: the sections outside it (the study's [reproduce]) change
    // no run, so they are neither written out nor hashed.
    let mut base_table = base.table().clone();
    for name in aru_config::OUTSIDE_RUN {
        base_table.remove(name);
    }
    doc.insert("base".into(), Value::Table(base_table));
    let body = doc.to_string();
    let resolved = format!(
        "# aru sweep {FORMAT}: the sweep as resolved (every key of the base configuration).\n{body}"
    );
    let hash = format!("{:016x}", fnv1a(body.as_bytes()));
    let sweep = Sweep {
        axes: spec.axes.clone(),
        seeds: Vec::new(),
    };
    let points = sweep.points();
    let point_ids: Vec<String> = points.iter().map(point_id).collect();
    let mut seen: BTreeMap<&str, usize> = BTreeMap::new();
    for (i, id) in point_ids.iter().enumerate() {
        if let Some(j) = seen.insert(id, i) {
            return Err(err(
                &spec.name,
                format!("points {j} and {i} have the same id {id} (a hash collision)"),
                Some("change a value slightly; please report this"),
            ));
        }
    }
    let width = (spec.seeds.saturating_sub(1)).to_string().len().max(4);
    let mut runs: Vec<SweepRun> = Vec::with_capacity(points.len() * spec.seeds);
    for (p, pid) in point_ids.iter().enumerate() {
        for s in 0..spec.seeds {
            runs.push(SweepRun {
                id: format!("{pid}-s{s:0width$}"),
                point: p,
                seed_index: s,
                seed: spec.seed.wrapping_add(s as u64),
            });
        }
    }
    runs.sort_unstable_by(|a, b| a.id.cmp(&b.id));
    Ok(Expanded {
        resolved,
        hash,
        columns: spec.axes.iter().flat_map(|a| a.keys.clone()).collect(),
        axes: spec.axes.clone(),
        points,
        point_ids,
        runs,
        base,
    })
}

/// The hash of a point: FNV-1a of its `key=value` lines sorted by key, 16 hex digits.
pub fn point_id(p: &Point) -> String {
    let mut lines: Vec<String> = p
        .overrides
        .iter()
        .map(|(k, v)| format!("{k}={v}\n"))
        .collect();
    lines.sort();
    format!("{:016x}", fnv1a(lines.concat().as_bytes()))
}

/// The overrides of a point as `key = value, ...` for messages.
pub fn describe(p: &Point) -> String {
    p.overrides
        .iter()
        .map(|(k, v)| format!("{k} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Most problems listed when points are refused.
const MAX_LISTED: usize = 12;

/// Checks the configuration of every point (in parallel); all problems are reported, each
/// naming the spec, the point's id and values (its runs are `<id>-s...`), up to a dozen.
pub fn check_points(name: &str, ex: &Expanded) -> Result<Vec<Valid>, ExperimentError> {
    let results: Vec<Result<Valid, ConfigError>> = ex
        .points
        .par_iter()
        .map(|p| realise(&ex.base, p, &format!("{name} axis")))
        .collect();
    let mut valid = Vec::with_capacity(results.len());
    let mut problems: Vec<Problem> = Vec::new();
    let mut total = 0usize;
    for (i, r) in results.into_iter().enumerate() {
        match r {
            Ok(v) => valid.push(v),
            Err(e) => {
                total += e.problems.len();
                for mut pr in e.problems {
                    if problems.len() < MAX_LISTED {
                        pr.message = format!(
                            "{} (sweep {name}, point {} [{}], runs {}-s*)",
                            pr.message,
                            i,
                            describe(&ex.points[i]),
                            ex.point_ids[i]
                        );
                        problems.push(pr);
                    }
                }
            }
        }
    }
    if total > problems.len() {
        let more = total - problems.len();
        problems.push(Problem {
            key: None,
            origin: None,
            message: format!("... and {more} more problems in other points of {name}"),
            hint: None,
        });
    }
    if problems.is_empty() {
        Ok(valid)
    } else {
        Err(ConfigError { problems }.into())
    }
}

/// A shard `K/N` (0-based `K < N`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Index, `0..count`.
    pub index: usize,
    /// Number of shards, >= 1.
    pub count: usize,
}

impl Shard {
    /// Every run.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses `K/N`.
    pub fn parse(s: &str) -> Result<Shard, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("--shard {s}: expected K/N, e.g. 0/4"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| format!("--shard {s}: K must be an integer >= 0"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| format!("--shard {s}: N must be an integer >= 1"))?;
        if n == 0 || n > 1_000_000 {
            return Err(format!("--shard {s}: N must be in 1..=1000000"));
        }
        if k >= n {
            return Err(format!(
                "--shard {s}: K is 0-based, so it must be in 0..={} (cargo-mutants' convention; Slurm: $SLURM_ARRAY_TASK_ID with --array=0-{})",
                n - 1,
                n - 1
            ));
        }
        Ok(Shard { index: k, count: n })
    }

    /// Whether the run at `position` in id order is in this shard.
    pub fn holds(&self, position: usize) -> bool {
        position % self.count == self.index
    }
}

/// What a finished run leaves behind: one JSON file, `runs/<id>.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Record format.
    pub format: u32,
    /// Hash of the resolved spec the run belongs to.
    pub spec_hash: String,
    /// The run's id.
    pub run_id: String,
    /// Its point's values, one per axis key (as TOML values, strings quoted).
    pub values: Vec<String>,
    /// Seed index and seed.
    pub seed_index: usize,
    /// The seed.
    pub seed: u64,
    /// Method (`rl.algo`) and scenario (`rl.scenario`).
    pub method: String,
    /// Scenario.
    pub scenario: String,
    /// States of the scenario's known model.
    pub states: usize,
    /// Return of the greedy flight from A (evaluation stream).
    pub greedy_return: f64,
    /// Exact expected undiscounted return of the learned policy within the step limit.
    pub expected_return: f64,
    /// The best expected return (exact, or a lower bound).
    pub optimum: f64,
    /// Whether `optimum` is exact.
    pub optimum_exact: bool,
    /// `optimum - expected_return`.
    pub gap: f64,
    /// `gap / |optimum|`.
    pub relative_gap: f64,
    /// The greedy flight ended in B.
    pub success: bool,
    /// Steps of the greedy flight, and of a shortest path A to B.
    pub flight_steps: usize,
    /// Steps of a shortest path from A to B.
    pub shortest_steps: usize,
    /// Flight time, s, and propulsion energy, J, of the greedy flight.
    pub flight_time_s: f64,
    /// Propulsion energy, J.
    pub flight_energy_j: f64,
    /// First greedy evaluation from which all stay within 1% of the exact optimum (of the
    /// curve's final value where no exact optimum exists); `None`: never.
    pub convergence_episode: Option<usize>,
    /// First episode with the consistent ratio (eq. 9) at most `rl.delta`.
    pub ratio_episode: Option<usize>,
    /// Standard deviation of the per-episode average reward over the episodes.
    pub avg_reward_std: f64,
    /// Episodes, environment steps of learning.
    pub episodes: usize,
    /// Environment steps.
    pub steps_total: u64,
    /// Wall time until the policy existed, s (not reproducible).
    pub policy_time_s: f64,
    /// Wall time of the run, s (not reproducible).
    pub wall_s: f64,
}

impl RunRecord {
    /// The record of `out`, run `run` of point `values` with configuration `valid`.
    pub fn new(
        hash: &str,
        run: &SweepRun,
        values: Vec<String>,
        valid: &Valid,
        setup: &Setup,
        out: &RunOutput,
    ) -> RunRecord {
        let s = valid.spec();
        let o = &setup.optimum;
        let exact = o.kind == OptimumKind::Exact;
        let curve: Vec<(usize, f64)> = out
            .eval_curve
            .iter()
            .map(|p| (p.episode, p.expected_return))
            .collect();
        let ar: Vec<f64> = out.episodes.iter().map(|e| e.avg_reward).collect();
        let n = ar.len().max(1) as f64;
        let m = ar.iter().sum::<f64>() / n;
        let std = (ar.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt();
        let gap = o.value - out.policy_expected_return;
        RunRecord {
            format: FORMAT,
            spec_hash: hash.into(),
            run_id: run.id.clone(),
            values,
            seed_index: run.seed_index,
            seed: run.seed,
            method: s.rl.algo.name().into(),
            scenario: s.rl.scenario.name().into(),
            states: setup.known.num_states(),
            greedy_return: out.trajectory.return_,
            expected_return: out.policy_expected_return,
            optimum: o.value,
            optimum_exact: exact,
            gap,
            relative_gap: gap / o.value.abs().max(1e-12),
            success: out.trajectory.reached_goal,
            flight_steps: out.trajectory.steps,
            shortest_steps: Scenario::shortest_steps(&setup.world),
            flight_time_s: out.trajectory.flight.time_s,
            flight_energy_j: out.trajectory.flight.energy_j,
            convergence_episode: convergence(&curve, exact.then_some(o.value)),
            ratio_episode: out
                .episodes
                .iter()
                .position(|e| e.ratio_consistent <= s.rl.delta),
            avg_reward_std: std,
            episodes: out.episodes.len(),
            steps_total: out.steps_total,
            policy_time_s: out.policy_time_s,
            wall_s: out.wall_s,
        }
    }
}

/// The values of point `p` for the record, one per axis key (axis order).
pub fn point_values(p: &Point) -> Vec<String> {
    p.overrides.iter().map(|(_, v)| v.to_string()).collect()
}

/// The method of a point's configuration.
pub fn method_of(v: &Valid) -> MethodKind {
    v.spec().rl.algo
}

/// A value as a CSV cell: strings unquoted, quoted CSV-style when they hold `,` or `"`.
fn cell(s: &str) -> String {
    let s = s
        .strip_prefix('"')
        .and_then(|x| x.strip_suffix('"'))
        .unwrap_or(s);
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn num(x: f64) -> String {
    if x.is_finite() {
        // Shortest representation that reads back to the same f64: deterministic bytes.
        format!("{x}")
    } else {
        "NaN".into()
    }
}

fn opt(x: Option<usize>) -> String {
    x.map(|v| v.to_string()).unwrap_or_default()
}

/// The merged table: one row per record, sorted by run id, columns `run_id`, the axis keys,
/// then the metrics; with `times`, the two wall-clock columns last (they differ between
/// machines and runs; everything else is the same bytes whatever the threads or shards).
pub fn merge_csv(columns: &[String], records: &[RunRecord], times: bool) -> String {
    let mut rs: Vec<&RunRecord> = records.iter().collect();
    rs.sort_by(|a, b| a.run_id.cmp(&b.run_id));
    let mut out = String::with_capacity(256 * (rs.len() + 1));
    let mut head = vec!["run_id".to_string()];
    head.extend(columns.iter().map(|c| cell(c)));
    head.extend(
        [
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
        ]
        .map(String::from),
    );
    if times {
        head.push("policy_time_s".into());
        head.push("wall_s".into());
    }
    out.push_str(&head.join(","));
    out.push('\n');
    for r in rs {
        let mut row = vec![r.run_id.clone()];
        row.extend(r.values.iter().map(|v| cell(v)));
        row.extend([
            r.seed_index.to_string(),
            r.seed.to_string(),
            cell(&r.method),
            cell(&r.scenario),
            r.states.to_string(),
            num(r.greedy_return),
            num(r.expected_return),
            num(r.optimum),
            r.optimum_exact.to_string(),
            num(r.gap),
            num(r.relative_gap),
            r.success.to_string(),
            r.flight_steps.to_string(),
            r.shortest_steps.to_string(),
            num(r.flight_time_s),
            num(r.flight_energy_j),
            opt(r.convergence_episode),
            opt(r.ratio_episode),
            num(r.avg_reward_std),
            r.episodes.to_string(),
            r.steps_total.to_string(),
        ]);
        if times {
            row.push(num(r.policy_time_s));
            row.push(num(r.wall_s));
        }
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// Checks records against the expansion: the same spec hash, known ids, no id twice. Returns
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

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> Result<SweepSpec, SpecError> {
        parse_spec("s.toml", text)
    }

    #[test]
    fn fnv1a_matches_published_vectors() {
        // Test vectors of the FNV reference (http://www.isthe.com/chongo/tech/comp/fnv/).
        assert_eq!(fnv1a(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x85944171f73967e8);
    }

    #[test]
    fn malformed_specs_are_refused_with_the_axis_named() {
        let e = spec("seeds = 2\nfoo = 1\n").unwrap_err();
        assert!(e.message.contains("unknown key `foo` (line 2)"), "{e}");
        let e = spec("[[axis]]\nkey = \"rl.gamma\"\nvalues = []\n").unwrap_err();
        assert!(
            e.message.contains("axis 0 (`rl.gamma`) has no values"),
            "{e}"
        );
        let e = spec(
            "[[axis]]\nkey = \"rl.gamma\"\nvalues = [0.5]\n[[axis]]\nkeys = [\"grid.cells_x\", \"grid.cells_y\"]\nvalues = [[5, 5], [10]]\n",
        )
        .unwrap_err();
        assert!(e.message.contains("axis 1"), "{e}");
        assert!(e.message.contains("value 1 = [10]"), "{e}");
        let e = spec("[[axis]]\nkey = \"rl.gamma\"\nvalues = [0.5]\n[[axis]]\nkey = \"rl.gamma\"\nvalues = [0.6]\n").unwrap_err();
        assert!(e.message.contains("already on axis 0"), "{e}");
        let e = spec("seeds = 0\n").unwrap_err();
        assert!(e.message.contains("1..=100000"), "{e}");
        let e = spec("[[axis]]\nkey = \"rl.gamma\"\nvalues = [0.5, 0.5]\n").unwrap_err();
        assert!(e.message.contains("repeats a value"), "{e}");
    }

    fn expanded(text: &str) -> Expanded {
        let s = spec(text).unwrap();
        let b = s.base_builder(None);
        expand(&s, b).unwrap()
    }

    #[test]
    fn expansion_is_the_cartesian_product_with_stable_ids() {
        let a = expanded(
            "seed = 10\nseeds = 3\n[[axis]]\nkey = \"rl.algo\"\nvalues = [\"q-learning\", \"sarsa\"]\n[[axis]]\nkey = \"rl.gamma\"\nvalues = [0.5, 0.8]\n",
        );
        assert_eq!(a.points.len(), 4);
        assert_eq!(a.runs.len(), 12);
        // Seeds: sweep seed + seed index, whatever the point.
        for r in &a.runs {
            assert_eq!(r.seed, 10 + r.seed_index as u64);
            assert!(r.id.ends_with(&format!("-s{:04}", r.seed_index)));
        }
        // Changing the values of another axis leaves the ids of the unchanged points alone.
        let b = expanded(
            "seed = 10\nseeds = 3\n[[axis]]\nkey = \"rl.algo\"\nvalues = [\"q-learning\", \"sarsa\", \"mdp\"]\n[[axis]]\nkey = \"rl.gamma\"\nvalues = [0.5, 0.8]\n",
        );
        let ids_a: BTreeSet<&String> = a.runs.iter().map(|r| &r.id).collect();
        let ids_b: BTreeSet<&String> = b.runs.iter().map(|r| &r.id).collect();
        assert!(ids_a.is_subset(&ids_b));
        assert_ne!(a.hash, b.hash);
        // The resolved text parses back to the same hash.
        let again = expanded(&a.resolved);
        assert_eq!(again.hash, a.hash);
        assert_eq!(again.runs, a.runs);
    }

    #[test]
    fn shards_partition_the_runs() {
        for n in 1..6 {
            let mut seen = [0; 23];
            for k in 0..n {
                let s = Shard { index: k, count: n };
                for (i, c) in seen.iter_mut().enumerate() {
                    *c += s.holds(i) as usize;
                }
            }
            assert!(seen.iter().all(|&c| c == 1));
        }
        assert!(Shard::parse("2/2").unwrap_err().contains("0-based"));
        assert_eq!(Shard::parse("1/3").unwrap(), Shard { index: 1, count: 3 });
    }

    #[test]
    fn a_point_with_a_bad_value_is_named() {
        let a = expanded("[[axis]]\nkey = \"rl.gamma\"\nvalues = [0.5, 1.5]\n");
        let e = check_points("s.toml", &a).unwrap_err().to_string();
        assert!(e.contains("rl.gamma"), "{e}");
        assert!(e.contains("point 1 [rl.gamma = 1.5]"), "{e}");
        let a = expanded("[[axis]]\nkey = \"rl.gama\"\nvalues = [0.5]\n");
        let e = check_points("s.toml", &a).unwrap_err().to_string();
        assert!(e.contains("unknown key `gama`"), "{e}");
    }
}
