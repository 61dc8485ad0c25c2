//! A sweep ready to run: its expansion, every point's checked configuration, and the setups
//! of the points it will run (shared where only the method and the seeds differ, built in
//! parallel, once each).

use crate::error::ExperimentError;
use crate::limits::{FIXED_BYTES, MemoryEstimate, learning};
use crate::method::method;
use crate::run::{RunOutput, run_one};
use crate::setup::Setup;
use crate::summary::RunSummary;
use crate::sweep::expand::Expanded;
use crate::sweep::record::RunRecord;
use aru_config::{MethodKind, Valid};
use rayon::prelude::*;
use std::collections::BTreeMap;

/// A sweep whose points are checked and whose setups are built.
pub struct Plan {
    /// The expansion: points, runs (in id order), hash.
    pub expanded: Expanded,
    /// Per point: its configuration.
    pub configs: Vec<Valid>,
    /// The distinct setups built.
    setups: Vec<Setup>,
    /// Per point: the index of its setup, if built.
    setup_of: Vec<Option<usize>>,
}

/// What a setup depends on: the configuration without the method and the seeds.
pub fn setup_key(v: &Valid) -> String {
    let mut s = v.spec().clone();
    s.rl.algo = MethodKind::QLearning;
    s.rl.seed = 0;
    s.rl.seeds = 1;
    toml::to_string(&s).unwrap_or_default()
}

impl Plan {
    /// The plan of the runs `runs` (indices into `expanded.runs`) of a sweep whose points'
    /// configurations are `configs` ([`crate::sweep::check_points`]): the setups those runs
    /// need, built in parallel (on the current rayon pool).
    pub fn new(
        expanded: Expanded,
        configs: Vec<Valid>,
        runs: &[usize],
    ) -> Result<Plan, ExperimentError> {
        let mut key_of_point: BTreeMap<usize, String> = BTreeMap::new();
        for &i in runs {
            let p = expanded.runs[i].point;
            key_of_point
                .entry(p)
                .or_insert_with(|| setup_key(&configs[p]));
        }
        let mut first_point: BTreeMap<&str, usize> = BTreeMap::new();
        for (&p, k) in &key_of_point {
            first_point.entry(k.as_str()).or_insert(p);
        }
        let keys: Vec<(&str, usize)> = first_point.into_iter().collect();
        let setups: Vec<Setup> = keys
            .par_iter()
            .map(|&(_, p)| {
                let s = configs[p].spec();
                Setup::new(&configs[p], s.rl.scenario, s.rl.episodes)
            })
            .collect::<Result<_, _>>()?;
        let index: BTreeMap<&str, usize> =
            keys.iter().enumerate().map(|(i, &(k, _))| (k, i)).collect();
        let mut setup_of = vec![None; configs.len()];
        for (&p, k) in &key_of_point {
            setup_of[p] = Some(index[k.as_str()]);
        }
        Ok(Plan {
            expanded,
            configs,
            setups,
            setup_of,
        })
    }

    /// The plan of every run of the sweep.
    pub fn all(expanded: Expanded, configs: Vec<Valid>) -> Result<Plan, ExperimentError> {
        let all: Vec<usize> = (0..expanded.runs.len()).collect();
        Self::new(expanded, configs, &all)
    }

    /// The setup of point `point` (built for the runs the plan was made for).
    pub fn setup(&self, point: usize) -> Option<&Setup> {
        self.setup_of[point].map(|i| &self.setups[i])
    }

    /// The distinct setups built.
    pub fn setups(&self) -> &[Setup] {
        &self.setups
    }

    /// The method of a point.
    pub fn method(&self, point: usize) -> MethodKind {
        self.configs[point].spec().rl.algo
    }

    /// Runs run `i` (an index into `expanded.runs`) of the plan; `tick` is called after every
    /// episode.
    pub fn run(&self, i: usize, tick: &(dyn Fn() + Sync)) -> Result<RunOutput, ExperimentError> {
        let r = &self.expanded.runs[i];
        let setup = self
            .setup(r.point)
            .ok_or_else(|| ExperimentError::Policy(format!("run {} was not planned", r.id)))?;
        run_one(setup, method(self.method(r.point)).as_ref(), r.seed, tick)
    }

    /// The record of run `i`'s output.
    pub fn record(&self, i: usize, out: &RunOutput) -> Option<RunRecord> {
        let r = &self.expanded.runs[i];
        let setup = self.setup(r.point)?;
        let s = self.configs[r.point].spec();
        Some(RunRecord {
            format: crate::sweep::FORMAT,
            spec_hash: self.expanded.hash.clone(),
            run_id: r.id.clone(),
            values: self.expanded.points[r.point].values(),
            seed_index: r.seed_index,
            method: s.rl.algo.name().into(),
            scenario: s.rl.scenario.name().into(),
            states: setup.known.num_states(),
            summary: RunSummary::of(setup, out),
        })
    }

    /// Episodes of every planned run together.
    pub fn total_episodes(&self) -> u64 {
        (0..self.expanded.runs.len())
            .filter_map(|i| self.setup(self.expanded.runs[i].point))
            .map(|s| s.learn.episodes as u64)
            .sum()
    }
}

/// The memory a sweep run needs at most, before any work: every distinct setup is held at
/// once and `jobs` runs are in flight (each with its records and Q table), so the sum over
/// the points' estimates of one run (an upper bound of the setups, which points share) plus
/// `jobs - 1` more of the largest.
pub fn memory(configs: &[Valid], jobs: usize) -> MemoryEstimate {
    let per_point: Vec<u64> = configs
        .iter()
        .map(|v| {
            let s = v.spec();
            // The program's fixed part is counted once below, not once per setup.
            learning(v, s.rl.scenario, s.rl.episodes as u64, 1, 1)
                .total()
                .saturating_sub(FIXED_BYTES)
        })
        .collect();
    let mut by_setup: BTreeMap<String, u64> = BTreeMap::new();
    for (v, b) in configs.iter().zip(&per_point) {
        let e = by_setup.entry(setup_key(v)).or_insert(0);
        *e = (*e).max(*b);
    }
    let largest = per_point.iter().copied().max().unwrap_or(0);
    let mut e = MemoryEstimate::default();
    e.push(
        format!("{} distinct setup(s) with one run each", by_setup.len()),
        by_setup.values().fold(0u64, |a, b| a.saturating_add(*b)),
    );
    e.push(
        format!("{} more run(s) in flight (--jobs)", jobs.saturating_sub(1)),
        largest.saturating_mul(jobs.saturating_sub(1) as u64),
    );
    e.push("program, figures and buffers", FIXED_BYTES);
    e
}
