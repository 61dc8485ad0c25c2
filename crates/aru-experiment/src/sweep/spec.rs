//! Sweep specifications (`aru sweep`): a TOML text naming a base configuration, axes and a
//! number of seeds, parsed and checked here (unknown keys, empty axes, zipped rows of the
//! wrong length and keys on two axes are refused, each named with the spec and the axis).

use crate::sweep::SweepAxis;
use aru_config::Builder;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use toml::{Table, Value};

/// Most seeds per point.
pub const MAX_SEEDS: usize = 100_000;

/// Most runs in one sweep: the expansion holds an id and a record slot per run (about 100
/// bytes each, before any run), so 10^6 runs stay within a few hundred MB; a larger study is
/// several sweeps, which merge into one table.
pub const MAX_RUNS: usize = 1_000_000;

/// Most points in one sweep: every point's configuration is checked and kept (a few kB each)
/// before the first run, so 10^5 points stay within about a GB.
pub const MAX_POINTS: usize = 100_000;

/// Keys an axis may not move: the sweep itself sets them for every run (the seed of run `k` is
/// the sweep's `seed + k`), or they name a file whose bytes the sweep does not read per point.
pub const FIXED_KEYS: [(&str, &str); 3] = [
    (
        "rl.seed",
        "the sweep sets every run's seed (its `seed` plus the seed index)",
    ),
    ("rl.seeds", "the sweep's `seeds` sets the seeds per point"),
    (
        "scene.file",
        "a sweep flies one scene file (the base's); write one spec per scene file and merge their tables",
    ),
];

/// A sweep specification refused: one line naming the spec (and axis), with a hint.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct SpecError {
    /// What is wrong, starting with the spec's name.
    pub message: String,
    /// How to fix it, where known.
    pub hint: Option<String>,
}

pub(crate) fn err(name: &str, msg: impl fmt::Display, hint: Option<&str>) -> SpecError {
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
            if let Some((_, why)) = FIXED_KEYS.iter().find(|(f, _)| f == k) {
                return Err(err(
                    name,
                    format!("axis {i}: key `{k}` cannot be an axis: {why}"),
                    Some("remove the axis; set the key in [base] or `set` instead"),
                ));
            }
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
    let points = axes
        .iter()
        .try_fold(1usize, |n: usize, a| n.checked_mul(a.values.len()))
        .filter(|&n| n <= MAX_POINTS);
    if points.is_none() {
        return Err(err(
            name,
            format!(
                "more than {MAX_POINTS} points (the product of the axes' lengths): each point's configuration is checked and kept before the first run"
            ),
            Some("split the study into several sweeps (their tables merge)"),
        ));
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

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> Result<SweepSpec, SpecError> {
        parse_spec("s.toml", text)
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
}
