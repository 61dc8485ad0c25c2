//! Planning and running the study: every part expanded and checked as `aru sweep` does it,
//! its setups built, then every run of every part in one parallel pass, longest first; and
//! the DP studies' setups.

use crate::params::ReproduceParams;
use crate::parts::{BuiltinPart, builtin_parts, dp_cases, relay_cases};
use aru_config::{Builder, MethodKind, Valid};
use aru_experiment::sweep::{Plan, RunRecord, check_points, expand};
use aru_experiment::{ExperimentError, RunOutput, Setup};
use aru_uav::scenario::{Scenario, ScenarioKind};
use rayon::prelude::*;

/// A learning part: its definition, its plan (expansion, configurations, setups) and, once
/// run, every run's output and record, indexed like the expansion's runs (id order).
pub struct PartRun {
    /// The part.
    pub def: BuiltinPart,
    /// Its plan.
    pub plan: Plan,
    /// Its runs' outputs once run.
    pub outputs: Vec<RunOutput>,
    /// Its runs' records (with their summaries) once run.
    pub records: Vec<RunRecord>,
}

impl PartRun {
    /// The point of `method` at `variant` (the method is the last axis).
    pub fn point(&self, variant: usize, method: MethodKind) -> Option<usize> {
        let m = &self.def.methods;
        m.iter()
            .position(|x| *x == method)
            .map(|mi| variant * m.len() + mi)
    }

    /// The indices of the runs of `method` at `variant`, in seed order.
    fn run_indices(&self, variant: usize, method: MethodKind) -> &[usize] {
        match self.point(variant, method) {
            Some(p) => &self.plan.expanded.point_runs[p],
            None => &[],
        }
    }

    /// The outputs of `method` at `variant`, in seed order.
    pub fn runs(&self, variant: usize, method: MethodKind) -> Vec<&RunOutput> {
        self.run_indices(variant, method)
            .iter()
            .filter_map(|&i| self.outputs.get(i))
            .collect()
    }

    /// The records of `method` at `variant`, in seed order.
    pub fn records_of(&self, variant: usize, method: MethodKind) -> Vec<&RunRecord> {
        self.run_indices(variant, method)
            .iter()
            .filter_map(|&i| self.records.get(i))
            .collect()
    }

    /// The setup of `variant` (every method of a variant shares it).
    pub fn setup(&self, variant: usize) -> &Setup {
        let p = variant * self.def.methods.len();
        self.plan
            .setup(p)
            .or_else(|| self.plan.setups().first())
            .expect("a planned part has a setup for every point")
    }

    /// Number of variants (steps of the first axis).
    pub fn variants(&self) -> usize {
        self.def.labels.len()
    }
}

/// A DP study point: a label, its energy weight and its setup.
pub struct DpCase {
    /// Label.
    pub label: String,
    /// The energy weight.
    pub energy_weight: f64,
    /// The setup.
    pub setup: Setup,
}

/// The whole study.
pub struct Study {
    /// `--quick`.
    pub quick: bool,
    /// Episodes per run with Table I's settings.
    pub episodes: usize,
    /// Episodes per run with the tuned settings.
    pub tuned_episodes: usize,
    /// Seeds of every point (the sweep's: `rl.seed` plus the seed index).
    pub seeds: Vec<u64>,
    /// The base configuration.
    pub base: Valid,
    /// The learning parts.
    pub parts: Vec<PartRun>,
    /// The scene where the radio decides, DP only.
    pub radio: Option<DpCase>,
    /// The energy-link trade-off, DP only.
    pub pareto: Vec<DpCase>,
    /// The relay study, DP only: the radio scene with a limited fronthaul, then with one
    /// that never binds.
    pub relay: Vec<DpCase>,
    pub(crate) started: std::time::Instant,
}

/// Plans the study over `base` (the defaults with the user's `--config` and `--set`): every
/// point of every part built and checked, nothing run yet.
pub fn plan_study(base: &Builder, quick: bool) -> Result<Study, ExperimentError> {
    let started = std::time::Instant::now();
    let valid = base.build()?;
    let rp = base.section::<ReproduceParams>("reproduce")?;
    let sc = rp.scale(quick);
    // The sweep's seeds: run k of every point has seed rl.seed + k (as `aru sweep`).
    let seed = valid.spec().rl.seed;
    let seeds: Vec<u64> = (0..sc.seeds as u64).map(|k| seed.wrapping_add(k)).collect();
    let mut parts = Vec::new();
    for def in builtin_parts(base, quick)? {
        let ex = expand(&def.spec, def.base.clone())?;
        let configs = check_points(&def.spec.name, &ex)?;
        let plan = Plan::all(ex, configs)?;
        parts.push(PartRun {
            def,
            plan,
            outputs: Vec::new(),
            records: Vec::new(),
        });
    }
    let (radio, pareto) = dp_cases(base)?;
    let dp = |c: crate::parts::DpCaseDef| -> Result<DpCase, ExperimentError> {
        let v = c.base.build()?;
        Ok(DpCase {
            label: c.label,
            energy_weight: c.energy_weight,
            setup: Setup::new(&v, ScenarioKind::Grid, 1)?,
        })
    };
    Ok(Study {
        quick,
        episodes: sc.episodes.0,
        tuned_episodes: sc.tuned_episodes.0,
        seeds,
        base: valid,
        parts,
        radio: Some(dp(radio)?),
        pareto: pareto.into_iter().map(dp).collect::<Result<_, _>>()?,
        relay: relay_cases(base)?
            .into_iter()
            .map(dp)
            .collect::<Result<_, _>>()?,
        started,
    })
}

impl Study {
    /// Episodes of every run together.
    pub fn total_episodes(&self) -> u64 {
        self.parts.iter().map(|p| p.plan.total_episodes()).sum()
    }

    /// The per-episode records the study keeps, bytes (what its memory is, before it runs).
    pub fn record_bytes(&self) -> u64 {
        self.total_episodes()
            .saturating_mul(aru_experiment::limits::EPISODE_RECORD_BYTES)
            .saturating_mul(2)
    }

    /// Runs every part's runs in one parallel pass, longest first; `tick` is called after
    /// every episode.
    pub fn run(&mut self, tick: &(dyn Fn() + Sync)) -> Result<(), ExperimentError> {
        let mut jobs: Vec<(usize, usize)> = self
            .parts
            .iter()
            .enumerate()
            .flat_map(|(pi, p)| (0..p.plan.expanded.runs.len()).map(move |ri| (pi, ri)))
            .collect();
        // Longest first (by the step limit times episodes) so that no long run starts last.
        let cost = |&(pi, ri): &(usize, usize)| {
            let plan = &self.parts[pi].plan;
            plan.setup(plan.expanded.runs[ri].point).map_or(0, |s| {
                (Scenario::max_steps(&s.world) as u64).saturating_mul(s.learn.episodes as u64)
            })
        };
        jobs.sort_by_key(|j| std::cmp::Reverse(cost(j)));
        let parts = &self.parts;
        let outs: Vec<((usize, usize), RunOutput)> = jobs
            .par_iter()
            .map(|&(pi, ri)| parts[pi].plan.run(ri, tick).map(|o| ((pi, ri), o)))
            .collect::<Result<_, _>>()?;
        let mut slots: Vec<Vec<Option<RunOutput>>> = self
            .parts
            .iter()
            .map(|p| (0..p.plan.expanded.runs.len()).map(|_| None).collect())
            .collect();
        for ((pi, ri), o) in outs {
            slots[pi][ri] = Some(o);
        }
        for (part, s) in self.parts.iter_mut().zip(slots) {
            part.outputs = s.into_iter().flatten().collect();
            part.records = part
                .outputs
                .iter()
                .enumerate()
                .filter_map(|(i, o)| part.plan.record(i, o))
                .collect();
        }
        Ok(())
    }

    /// A part by name.
    pub fn part(&self, name: &str) -> Option<&PartRun> {
        self.parts.iter().find(|p| p.def.name == name)
    }
}
