//! A sweep expanded: its resolved text and hash, its points and its runs with stable ids.
//!
//! * [`expand`]: the resolved sweep (every key of the base configuration written out, see
//!   [`Expanded::resolved`]), its hash, the points and the runs; [`check_points`] checks
//!   every point's configuration before anything runs;
//! * a run's id is `<point hash>-s<seed index>`, the point hash a 64-bit FNV-1a hash of the
//!   point's canonical overrides (`key=value` lines sorted by key): ids do not depend on the
//!   thread count, the shard split, the order of the axes or the values of other axes;
//! * a run's seed is the sweep seed plus its seed index, the same for every point (common
//!   random numbers: methods and settings are compared on the same seeds), so one run can be
//!   repeated alone with `aru train --set rl.seed=<seed>` on its point's configuration;
//! * shard `K` of `N` holds the runs whose position in id order is `K` modulo `N`.

use crate::error::ExperimentError;
use crate::sweep::spec::{SpecError, SweepSpec, err};
use crate::sweep::{Point, SweepAxis, points, realise};
use aru_config::hash::fnv1a;
use aru_config::{Builder, ConfigError, Problem, Valid};
use rayon::prelude::*;
use std::collections::BTreeMap;
use toml::{Table, Value};

/// Version of the resolved-spec and record format (in the resolved text, so in the hash).
pub const FORMAT: u32 = 2;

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
    /// Per point: the indices into `runs` of its runs, in seed order.
    pub point_runs: Vec<Vec<usize>>,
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
    // The scene file's bytes are part of the sweep's identity (a comment, so the resolved text
    // parses as before; hashed with the rest): another file under the same name is another
    // sweep.
    let scene = match base.scene_content_hash() {
        Some(h) => format!("# scene.file content (FNV-1a 64): {h}\n"),
        None => String::new(),
    };
    let resolved = format!(
        "# aru sweep {FORMAT}: the sweep as resolved (every key of the base configuration).\n{scene}{body}"
    );
    let hash = format!("{:016x}", fnv1a(resolved.as_bytes()));
    let points = points(&spec.axes);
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
    let mut point_runs = vec![Vec::with_capacity(spec.seeds); points.len()];
    for (i, r) in runs.iter().enumerate() {
        point_runs[r.point].push(i);
    }
    for rs in &mut point_runs {
        rs.sort_by_key(|&i| runs[i].seed_index);
    }
    Ok(Expanded {
        point_runs,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::spec::parse_spec;
    use std::collections::BTreeSet;

    fn expanded(text: &str) -> Expanded {
        let s = parse_spec("s.toml", text).unwrap();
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
