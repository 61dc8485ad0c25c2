//! `aru reproduce`'s study as data (docs/model.md §10): the paper's experiments as sweeps over
//! a base configuration — Table I's settings (both reward forms, the discount-factor
//! candidates, small grids, the paper-literal normalisation, the paper's reward rule,
//! scenario 2) and the tuned settings of `configs/tuned.toml` (grid sizes up to 40 x 40, all
//! five methods) — run in one parallel pass, then reduced to tables, targets and the claims'
//! verdicts, each by a rule written beside it. Two dynamic-programming studies need no
//! learning: a scene where the radio decides the path, and the energy-link trade-off.
//! The caller draws the figures and writes the report from [`Study`] and [`Results`].

use crate::error::ExperimentError;
use crate::link::serde_name;
use crate::map::sample;
use crate::run::{RunOutput, Setup, Trajectory, best_known};
use crate::scene::build_scene;
use crate::stats::{Rate, Split, Spread, convergence, rate, split, spread, tail_mean};
use crate::sweep::{Plan, Sweep, SweepAxis};
use crate::sweep_spec::{Expanded, RunRecord, SweepSpec, expand, point_values};
use crate::world::World;
use aru_config::Valid;
use aru_config::{Builder, Origin};
use aru_config::{MethodKind, Spec};
use aru_radio::EnvironmentName;
use aru_rl::Env;
use aru_uav::convexity::{Grid, Witness, find_witness};
use aru_uav::grid::{EAST, NORTH, SOUTH, WEST};
use aru_uav::scenario::ScenarioKind;
use aru_uav::scenario::{Optimum, OptimumKind, Scenario};
use aru_uav::scene::Metric;
use serde::{Deserialize, Serialize};
use toml::Value;

/// The tuned settings shipped as `configs/tuned.toml` (decayed alpha and epsilon, gamma 0.99,
/// 10,000 episodes), which `aru reproduce` runs beside Table I's.
pub const TUNED_TOML: &str = include_str!("../../../configs/tuned.toml");

/// `examples/scenes/city.geojson`, embedded: the block city of `aru reproduce`'s city part.
pub const CITY_GEOJSON: &str = include_str!("../../../examples/scenes/city.geojson");

/// `[reproduce]`: the settings of the study (outside the run configuration: editing them
/// changes no run's configuration or hash).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReproduceParams {
    /// Episodes per run.
    pub episodes: usize,
    /// Seeds per method.
    pub seeds: usize,
    /// Grid sizes of the grid-size study.
    pub grid_sizes: Vec<usize>,
    /// Episodes with `--quick`.
    pub quick_episodes: usize,
    /// Seeds with `--quick`.
    pub quick_seeds: usize,
    /// Grid sizes with `--quick`.
    pub quick_grid_sizes: Vec<usize>,
    /// Grid sizes of the size study with Table I's settings.
    pub table_i_grid_sizes: Vec<usize>,
    /// The same with `--quick`.
    pub quick_table_i_grid_sizes: Vec<usize>,
    /// Episodes per run with the tuned settings (configs/tuned.toml).
    pub tuned_episodes: usize,
    /// The same with `--quick`.
    pub quick_tuned_episodes: usize,
}

impl aru_params::Section for ReproduceParams {
    type Checked = ReproduceParams;
    fn check(&self) -> Result<ReproduceParams, Vec<aru_params::FieldError>> {
        let mut c = aru_params::Checks::new();
        c.count("episodes", self.episodes, 1, 100_000_000);
        c.count("seeds", self.seeds, 1, 10_000);
        c.count("quick_episodes", self.quick_episodes, 1, 100_000_000);
        c.count("quick_seeds", self.quick_seeds, 1, 10_000);
        c.count("tuned_episodes", self.tuned_episodes, 1, 100_000_000);
        c.count(
            "quick_tuned_episodes",
            self.quick_tuned_episodes,
            1,
            100_000_000,
        );
        let most = aru_uav::cells::MAX_CELLS_PER_SIDE;
        for (field, sizes) in [
            ("grid_sizes", &self.grid_sizes),
            ("quick_grid_sizes", &self.quick_grid_sizes),
            ("table_i_grid_sizes", &self.table_i_grid_sizes),
            ("quick_table_i_grid_sizes", &self.quick_table_i_grid_sizes),
        ] {
            c.list(field, sizes, 1, |n| {
                (!(2..=most).contains(&n))
                    .then(|| format!("{n} is out of range; allowed 2 to {most} cells per side"))
            });
        }
        c.finish(|| self.clone())
    }
}

/// The methods of the paper's study (Table I settings).
pub const PAPER_METHODS: [MethodKind; 3] =
    [MethodKind::QLearning, MethodKind::Sarsa, MethodKind::Mdp];
/// Every method (the tuned size study).
pub const ALL_METHODS: [MethodKind; 5] = [
    MethodKind::QLearning,
    MethodKind::Sarsa,
    MethodKind::ExpectedSarsa,
    MethodKind::DoubleQ,
    MethodKind::Mdp,
];
/// The reward forms of Fig. 5.
pub const FORMS: [&str; 2] = ["sigmoid", "inverse-sigmoid"];
/// A relative gap at or below this is "within 1% of the optimum" (the target).
pub const TARGET_RELATIVE_GAP: f64 = 0.01;
/// Grid sizes of the target: Q-learning with the tuned settings within 1% of the exact
/// optimum, median over seeds.
pub const TARGET_SIZES: [usize; 3] = [10, 20, 40];

/// Which settings a part runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Settings {
    /// Table I of the paper (alpha 0.9, gamma 0.8, epsilon 0.3, all constant).
    TableI,
    /// `configs/tuned.toml` over the configuration.
    Tuned,
}

impl Settings {
    /// The name in the report.
    pub fn name(self) -> &'static str {
        match self {
            Settings::TableI => "Table I",
            Settings::Tuned => "tuned",
        }
    }
}

/// A verdict on a claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The rule says it held.
    Held,
    /// The rule says it did not.
    DidNotHold,
    /// The runs cannot decide it.
    NotTestable,
}

impl Verdict {
    /// The words of `results.json`.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Held => "held",
            Verdict::DidNotHold => "did not hold",
            Verdict::NotTestable => "not testable here",
        }
    }

    fn of(b: bool) -> Verdict {
        if b {
            Verdict::Held
        } else {
            Verdict::DidNotHold
        }
    }
}

/// A claim: its id, words, the rule that decides it, the verdict and the evidence.
#[derive(Debug, Clone, Serialize)]
pub struct ClaimOut {
    pub id: String,
    pub claim: String,
    pub rule: String,
    #[serde(serialize_with = "verdict_name")]
    pub verdict: Verdict,
    pub evidence: String,
    /// Confounds of the comparison, named.
    pub confounds: String,
}

fn verdict_name<S: serde::Serializer>(v: &Verdict, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(v.name())
}

/// Results of one method at one point of a part, over its seeds.
#[derive(Debug, Clone, Serialize)]
pub struct MethodStats {
    pub method: &'static str,
    pub seeds: usize,
    /// Exact expected undiscounted return of the greedy policy from A (in the environment the
    /// learners train in).
    pub policy_expected_return: Spread,
    /// `optimum - policy_expected_return` (against a lower bound where `optimum_kind` says so).
    pub optimality_gap: Spread,
    /// The gap over the optimum's magnitude: comparable across reward forms and grid sizes.
    pub relative_gap: Spread,
    /// Seeds whose relative gap is at most 1%.
    pub within_1pct: Rate,
    /// The greedy flight reached B.
    pub reached_goal: Rate,
    /// The greedy flight reached B in the fewest steps.
    pub shortest_path: Rate,
    pub shortest_steps: usize,
    /// Steps, time and energy of the greedy flight, over the seeds whose flight reached B.
    pub trajectory_steps: Split,
    pub flight_time_s: Split,
    pub flight_energy_j: Split,
    /// Behaviour-policy statistics (the learner explores) over the last W episodes.
    pub final_avg_reward: Spread,
    pub final_return: Spread,
    /// Eq. 9's ratio as printed (Q0 against the undiscounted AR) and the consistent form (AR
    /// over discounted returns), means over the last W episodes.
    pub final_ratio: Spread,
    pub final_ratio_consistent: Spread,
    /// First episode with the ratio (each form) <= Delta, over the seeds that got there.
    pub first_ratio_le_delta: Split,
    pub first_ratio_consistent_le_delta: Split,
    /// Standard deviation over episodes of the behaviour policy's average reward per episode.
    pub avg_reward_std_over_episodes: Spread,
    /// Standard deviation of the greedy policy's expected return over the evaluations of the
    /// second half of the run (the like-with-like flatness).
    pub greedy_std_over_evaluations: Spread,
    /// First evaluation from which the greedy return stays within 1% of the optimum (or of
    /// its own final value where no exact optimum exists), over the seeds that converged.
    pub convergence_episode: Split,
    /// Time until the policy existed (for MDP the value iteration alone), and the whole run.
    pub policy_time_s: Spread,
    pub wall_time_s: Spread,
}

/// The spread of the reward's metric over cells, in its own unit and in reward units.
#[derive(Debug, Clone, Serialize)]
pub struct MetricSpread {
    pub metric: &'static str,
    pub unit: &'static str,
    pub metric_min: f64,
    pub metric_max: f64,
    pub metric_span: f64,
    pub reward_min: f64,
    pub reward_max: f64,
    pub reward_span: f64,
}

/// A point of a part (a reward form, a gamma, a grid size, ...).
#[derive(Debug, Clone, Serialize)]
pub struct VariantOut {
    pub label: String,
    pub reward_rule: &'static str,
    /// The optimum the gaps are measured against: exact, or a lower bound raised to the best
    /// any method found.
    pub best_expected_return: f64,
    pub optimum_kind: OptimumKind,
    pub optimum_method: String,
    /// A hand-written baseline and its exact return (the paper rule's boustrophedon sweep).
    pub baseline: Option<(String, f64)>,
    pub metric_spread: MetricSpread,
    pub methods: Vec<MethodStats>,
}

/// One part's results.
#[derive(Debug, Clone, Serialize)]
pub struct PartOut {
    pub name: &'static str,
    pub settings: Settings,
    pub what: &'static str,
    pub variants: Vec<VariantOut>,
}

#[derive(Debug, Serialize)]
pub struct GammaRow {
    pub gamma: f64,
    pub final_ratio: Vec<f64>,
    pub final_ratio_consistent: Vec<f64>,
    pub qualifies: Vec<bool>,
    pub qualifies_consistent: Vec<bool>,
}

#[derive(Debug, Serialize)]
pub struct GammaTable {
    pub methods: Vec<&'static str>,
    pub delta: f64,
    pub window: usize,
    pub rows: Vec<GammaRow>,
    pub selected: Vec<Option<f64>>,
    pub selected_consistent: Vec<Option<f64>>,
}

/// The discounted DP policy's undiscounted return against the exact optimum.
#[derive(Debug, Serialize)]
pub struct GammaOptimum {
    pub gamma: f64,
    pub cells_per_side: usize,
    pub optimum: f64,
    pub dp_policy_return: f64,
    pub relative_gap: f64,
    pub lands: bool,
}

/// The target for one grid size.
#[derive(Debug, Serialize)]
pub struct Target {
    pub cells_per_side: usize,
    pub method: &'static str,
    pub median_relative_gap: f64,
    pub within_1pct: Rate,
    pub met: bool,
}

/// A trajectory summarised.
#[derive(Debug, Clone, Serialize)]
pub struct PathOut {
    pub name: String,
    pub steps: usize,
    pub reached_goal: bool,
    pub expected_return: f64,
    /// Sum of the expected link reward over the cells entered.
    pub link_reward: f64,
    pub flight_energy_j: f64,
    pub cells: Vec<[usize; 2]>,
}

/// The scene where the radio decides the path.
#[derive(Debug, Serialize)]
pub struct RadioOut {
    pub description: String,
    pub optimal: PathOut,
    pub shortest: PathOut,
    /// Cells of the optimal path not on the arbitrary shortest path.
    pub cells_differing: usize,
    pub metric_spread: MetricSpread,
}

/// One point of the energy-link trade-off.
#[derive(Debug, Clone, Serialize)]
pub struct ParetoPoint {
    pub energy_weight: f64,
    pub path: PathOut,
}

#[derive(Debug, Serialize)]
pub struct Nonconvexity {
    pub metric: &'static str,
    pub altitude_m: f64,
    pub resolution_m: f64,
    pub nonconvex: bool,
    pub witness: Option<Witness>,
    pub violation: Option<f64>,
}

#[derive(Debug, Serialize)]
pub struct TableIRow {
    pub parameter: &'static str,
    pub value: String,
    pub key: &'static str,
}

#[derive(Debug, Serialize)]
pub struct Timing {
    pub total_s: f64,
    pub runs: usize,
    pub threads: usize,
}

#[derive(Debug, Serialize)]
pub struct Results {
    pub quick: bool,
    pub episodes: usize,
    pub tuned_episodes: usize,
    pub seeds: Vec<u64>,
    pub delta: f64,
    pub reward_rule: &'static str,
    pub table_i: Vec<TableIRow>,
    pub tuned: String,
    pub parts: Vec<PartOut>,
    pub gamma_selection: GammaTable,
    pub gamma_and_optimum: Vec<GammaOptimum>,
    pub targets: Vec<Target>,
    pub radio: Option<RadioOut>,
    pub pareto: Vec<ParetoPoint>,
    pub pareto_range: String,
    pub nonconvexity: Nonconvexity,
    pub claims: Vec<ClaimOut>,
    pub timing: Timing,
}

/// The spread of `world`'s metric and link reward over its states.
pub fn metric_spread(world: &World) -> MetricSpread {
    let range = |xs: &[f64]| {
        xs.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            })
    };
    let m = Scenario::metric(world);
    let (lo, hi) = range(world.expected_metric());
    let (rlo, rhi) = range(world.expected_reward());
    MetricSpread {
        metric: m.name(),
        unit: m.unit(),
        metric_min: lo,
        metric_max: hi,
        metric_span: hi - lo,
        reward_min: rlo,
        reward_max: rhi,
        reward_span: rhi - rlo,
    }
}

fn std_dev(xs: &[f64]) -> f64 {
    let n = xs.len().max(1) as f64;
    let m = xs.iter().sum::<f64>() / n;
    (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt()
}

/// The statistics of `method`'s runs on one setup, against `optimum`.
pub fn stats(
    setup: &Setup,
    optimum: &Optimum,
    method: MethodKind,
    runs: &[&RunOutput],
    delta: f64,
) -> MethodStats {
    let w = setup.learn.window;
    let col =
        |f: &dyn Fn(&RunOutput) -> f64| spread(&runs.iter().map(|r| f(r)).collect::<Vec<_>>());
    let shortest = Scenario::shortest_steps(&setup.world);
    let gap = |r: &RunOutput| optimum.value - r.policy_expected_return;
    let rel = |r: &RunOutput| gap(r) / optimum.value.abs().max(1e-12);
    let target = (optimum.kind == OptimumKind::Exact).then_some(optimum.value);
    let first = |f: &dyn Fn(&aru_rl::EpisodeRecord) -> f64| {
        split(
            runs.iter()
                .map(|r| match r.episodes.iter().position(|e| f(e) <= delta) {
                    Some(i) => (true, i as f64),
                    None => (false, f64::NAN),
                }),
        )
    };
    let reached = |r: &RunOutput| r.trajectory.reached_goal;
    MethodStats {
        method: method.name(),
        seeds: runs.len(),
        policy_expected_return: col(&|r| r.policy_expected_return),
        optimality_gap: col(&gap),
        relative_gap: col(&rel),
        within_1pct: rate(runs.iter().map(|r| rel(r) <= TARGET_RELATIVE_GAP + 1e-12)),
        reached_goal: rate(runs.iter().map(|r| reached(r))),
        shortest_path: rate(
            runs.iter()
                .map(|r| reached(r) && r.trajectory.steps == shortest),
        ),
        shortest_steps: shortest,
        trajectory_steps: split(runs.iter().map(|r| (reached(r), r.trajectory.steps as f64))),
        flight_time_s: split(
            runs.iter()
                .map(|r| (reached(r), r.trajectory.flight.time_s)),
        ),
        flight_energy_j: split(
            runs.iter()
                .map(|r| (reached(r), r.trajectory.flight.energy_j)),
        ),
        final_avg_reward: col(&|r| tail_mean(&r.episodes, w, |e| e.avg_reward)),
        final_return: col(&|r| tail_mean(&r.episodes, w, |e| e.return_)),
        final_ratio: col(&|r| tail_mean(&r.episodes, w, |e| e.ratio)),
        final_ratio_consistent: col(&|r| tail_mean(&r.episodes, w, |e| e.ratio_consistent)),
        first_ratio_le_delta: first(&|e| e.ratio),
        first_ratio_consistent_le_delta: first(&|e| e.ratio_consistent),
        avg_reward_std_over_episodes: col(&|r| {
            std_dev(&r.episodes.iter().map(|e| e.avg_reward).collect::<Vec<_>>())
        }),
        greedy_std_over_evaluations: col(&|r| {
            let h = r.eval_curve.len() / 2;
            std_dev(
                &r.eval_curve[h..]
                    .iter()
                    .map(|p| p.expected_return)
                    .collect::<Vec<_>>(),
            )
        }),
        convergence_episode: split(runs.iter().map(|r| {
            let curve: Vec<(usize, f64)> = r
                .eval_curve
                .iter()
                .map(|p| (p.episode, p.expected_return))
                .collect();
            match convergence(&curve, target) {
                Some(e) => (true, e as f64),
                None => (false, f64::NAN),
            }
        })),
        policy_time_s: col(&|r| r.policy_time_s),
        wall_time_s: col(&|r| r.wall_s),
    }
}

/// Three decimals, `n/a` if not finite (and no `-0.000` for a rounding residue).
pub fn f3(x: f64) -> String {
    if !x.is_finite() {
        return "n/a".into();
    }
    let s = format!("{x:.3}");
    if s == "-0.000" { "0.000".into() } else { s }
}

/// `mean ± t-interval` (the mean alone for one seed).
pub fn pm(s: &Spread) -> String {
    match s.ci95 {
        Some(h) => format!("{} ± {}", f3(s.mean), f3(h)),
        None => f3(s.mean),
    }
}

/// `median [q1, q3]`.
pub fn mq(s: &Spread) -> String {
    if s.n == 0 {
        return "n/a".into();
    }
    format!("{} [{}, {}]", f3(s.median), f3(s.q1), f3(s.q3))
}

/// A rate as `k/n`.
pub fn kn(r: &Rate) -> String {
    format!("{}/{}", r.successes, r.n)
}

/// A bimodal outcome: `k/n reached; median [q1, q3] when reached`.
pub fn sp(s: &Split) -> String {
    if s.reached.successes == 0 {
        format!("{} (none)", kn(&s.reached))
    } else {
        format!("{}: {}", kn(&s.reached), mq(&s.when_reached))
    }
}

/// Table I of the paper as used by a configuration.
pub fn table_i(c: &Spec) -> Vec<TableIRow> {
    let r = |parameter, value: String, key| TableIRow {
        parameter,
        value,
        key,
    };
    let env = if c.radio.access_environment == EnvironmentName::Custom {
        format!("custom a = {}, b = {}", c.radio.custom.a, c.radio.custom.b)
    } else {
        c.radio.access_environment.name().to_string()
    };
    vec![
        r(
            "mu (a), psi (b), eta_LoS, eta_NLoS",
            format!("{env} environment"),
            "radio.access_environment",
        ),
        r("f_c", format!("{} GHz", c.radio.fc_hz / 1e9), "radio.fc_hz"),
        r("alpha", format!("{}", c.rl.alpha), "rl.alpha"),
        r("gamma", format!("{}", c.rl.gamma), "rl.gamma"),
        r("Delta", format!("{}", c.rl.delta), "rl.delta"),
        r("epsilon-greedy", format!("{}", c.rl.epsilon), "rl.epsilon"),
        r("x", format!("[0, {}] m", c.area.x_m), "area.x_m"),
        r("y", format!("[0, {}] m", c.area.y_m), "area.y_m"),
        r(
            "h",
            format!(
                "[{}, {}] m, flown at {} m",
                c.uav.min_altitude_m, c.uav.max_altitude_m, c.uav.altitude_m
            ),
            "uav.altitude_m",
        ),
        r("n_t UE", format!("{}", c.nodes.antennas), "nodes.antennas"),
        r(
            "n_r UAV",
            format!("{}", c.uav.rx_antennas),
            "uav.rx_antennas",
        ),
        r(
            "n_t UAV",
            format!("{}", c.uav.tx_antennas),
            "uav.tx_antennas",
        ),
        r(
            "n_r CU",
            format!(
                "{} ({} x {})",
                c.towers.array_rows * c.towers.array_cols,
                c.towers.array_rows,
                c.towers.array_cols
            ),
            "towers.array_rows",
        ),
        r(
            "sub-region",
            format!("{} x {} m", c.area.subregion_x_m, c.area.subregion_y_m),
            "area.subregion_x_m",
        ),
        r(
            "UAV speed V",
            format!("{} m/s", c.uav.speed_mps),
            "uav.speed_mps",
        ),
        r(
            "bandwidth, noise figure",
            format!(
                "{} MHz, {} dB",
                c.radio.bandwidth_hz / 1e6,
                c.radio.noise_figure_db
            ),
            "radio.bandwidth_hz",
        ),
        r(
            "powers: node, UAV",
            format!("{} dBm, {} dBm", c.nodes.tx_power_dbm, c.uav.tx_power_dbm),
            "nodes.tx_power_dbm",
        ),
        r(
            "reward",
            format!(
                "{} of {} ({}), rule {}, energy weight {}, landing bonus {}",
                c.grid.reward.name(),
                c.grid.metric.name(),
                serde_name(&c.grid.normalisation),
                serde_name(&c.grid.reward_rule),
                c.grid.energy_weight,
                c.grid.landing_bonus
            ),
            "grid.reward_rule",
        ),
    ]
}

/// One part of the study: a sweep whose last axis is the method.
pub struct StudyPart {
    /// The part's name.
    pub name: &'static str,
    /// What it shows, in words.
    pub what: &'static str,
    /// Its settings.
    pub settings: Settings,
    /// Its methods, in the order of the sweep's last axis.
    pub methods: Vec<MethodKind>,
    /// A label per variant (first axis step).
    pub labels: Vec<String>,
    /// Its checked points and shared setups.
    pub plan: Plan,
    /// The part as `aru sweep` expands it: resolved spec, hash, run ids (same points, in the
    /// same order, as `plan`).
    pub sweep: Expanded,
    /// Its runs' outputs once run, in the plan's order.
    pub outputs: Vec<RunOutput>,
}

impl StudyPart {
    fn point(&self, variant: usize, method: MethodKind) -> Option<usize> {
        self.methods
            .iter()
            .position(|m| *m == method)
            .map(|mi| variant * self.methods.len() + mi)
    }

    /// The runs of `method` at `variant`, in seed order.
    pub fn runs(&self, variant: usize, method: MethodKind) -> Vec<&RunOutput> {
        let Some(p) = self.point(variant, method) else {
            return Vec::new();
        };
        self.plan
            .runs
            .iter()
            .zip(&self.outputs)
            .filter(|((q, _), _)| *q == p)
            .map(|(_, o)| o)
            .collect()
    }

    /// The setup of `variant`.
    pub fn setup(&self, variant: usize) -> &Setup {
        self.plan.setup(variant * self.methods.len())
    }

    /// The optimum at `variant`: the setup's, a lower bound raised to the best policy any
    /// method found.
    pub fn optimum(&self, variant: usize) -> Optimum {
        let runs: Vec<&RunOutput> = self
            .methods
            .iter()
            .flat_map(|&m| self.runs(variant, m))
            .collect();
        best_known(self.setup(variant), &runs)
    }

    /// The variant's results.
    pub fn variant(&self, variant: usize, delta: f64) -> VariantOut {
        let setup = self.setup(variant);
        let o = self.optimum(variant);
        VariantOut {
            label: self.labels[variant].clone(),
            reward_rule: setup.world.rule().name(),
            best_expected_return: o.value,
            optimum_kind: o.kind,
            optimum_method: o.method.clone(),
            baseline: setup.world.baseline().map(|(n, v)| (n.to_string(), v)),
            metric_spread: metric_spread(&setup.world),
            methods: self
                .methods
                .iter()
                .map(|&m| stats(setup, &o, m, &self.runs(variant, m), delta))
                .collect(),
        }
    }

    /// Number of variants.
    pub fn variants(&self) -> usize {
        self.labels.len()
    }

    /// The sweep records of the part's runs, in run-id order: what `aru sweep run` writes for
    /// the part's built-in specification (the same ids, seeds, values and numbers; the
    /// wall-clock fields aside). Empty before the part has run.
    pub fn records(&self) -> Vec<RunRecord> {
        // The plan's runs are point-major, each point's seeds in order: run `s` of point `p`
        // is output `p * seeds + s`. The sweep's runs are already in id order.
        let seeds = self.plan.runs.len() / self.plan.configs.len().max(1);
        self.sweep
            .runs
            .iter()
            .filter_map(|run| {
                let i = run.point * seeds + run.seed_index;
                let o = self.outputs.get(i)?;
                debug_assert_eq!(self.plan.runs[i], (run.point, run.seed));
                Some(RunRecord::new(
                    &self.sweep.hash,
                    run,
                    point_values(&self.sweep.points[run.point]),
                    &self.plan.configs[run.point],
                    self.plan.setup(run.point),
                    o,
                ))
            })
            .collect()
    }
}

/// A dynamic-programming study point: a configuration and its setup.
pub struct DpCase {
    /// Label.
    pub label: String,
    /// The energy weight (Pareto) or NaN.
    pub energy_weight: f64,
    /// The setup.
    pub setup: Setup,
}

/// The whole study.
pub struct Study {
    /// `--quick`.
    pub quick: bool,
    /// Episodes per run (Table I) and with the tuned settings.
    pub episodes: usize,
    pub tuned_episodes: usize,
    /// Seeds of every method and variant.
    pub seeds: Vec<u64>,
    /// The base configuration.
    pub base: Valid,
    /// The parts.
    pub parts: Vec<StudyPart>,
    /// The radio-decides scene, DP only.
    pub radio: Option<DpCase>,
    /// The energy-link trade-off, DP only.
    pub pareto: Vec<DpCase>,
    started: std::time::Instant,
}

fn int(v: usize) -> Value {
    Value::Integer(v as i64)
}

fn string(s: &str) -> Value {
    Value::String(s.into())
}

fn cell(a: i64, b: i64) -> Value {
    Value::Array(vec![Value::Integer(a), Value::Integer(b)])
}

fn size_axis(sizes: &[usize]) -> SweepAxis {
    SweepAxis {
        keys: ["grid.cells_x", "grid.cells_y", "grid.start", "grid.goal"]
            .iter()
            .map(|k| k.to_string())
            .collect(),
        values: sizes
            .iter()
            .map(|&n| vec![int(n), int(n), cell(0, 0), cell(-1, -1)])
            .collect(),
    }
}

/// The sub-region environment map of the radio scenes: the bottom row of sub-regions
/// `highrise-urban`, the rest `suburban`.
fn radio_environment_map(spec: &Spec) -> Value {
    let nx = (spec.area.x_m / spec.area.subregion_x_m).ceil().max(1.0) as usize;
    let ny = (spec.area.y_m / spec.area.subregion_y_m).ceil().max(1.0) as usize;
    Value::Array(
        (0..nx * ny)
            .map(|i| string(if i < nx { "highrise-urban" } else { "suburban" }))
            .collect(),
    )
}

/// The energy weights of the trade-off: from just above the weight below which hovering
/// over the best cell pays more than landing, to 4.
pub const PARETO_WEIGHTS: [f64; 9] = [0.8, 0.85, 0.9, 0.95, 1.0, 1.25, 1.5, 2.0, 4.0];

/// One learning part of the study as a sweep specification: what `aru sweep run
/// reproduce:NAME` runs and what `aru reproduce` runs, through the same expansion
/// ([`crate::sweep_spec::expand`]), run ids, seeds and records.
pub struct BuiltinPart {
    /// The part's name.
    pub name: &'static str,
    /// What it shows, in words.
    pub what: &'static str,
    /// Its settings.
    pub settings: Settings,
    /// Its methods, in the order of the sweep's last axis.
    pub methods: Vec<MethodKind>,
    /// A label per variant (step of the first axis).
    pub labels: Vec<String>,
    /// The sweep: the seed (`rl.seed`), the seeds per point (`reproduce.seeds`), the part's
    /// axis, then `rl.algo`.
    pub spec: SweepSpec,
    /// The part's base configuration: the study's base with the part's settings.
    pub base: Builder,
}

/// Prefix of the built-in sweep specifications of `aru reproduce`.
pub const BUILTIN_PREFIX: &str = "reproduce:";
/// Prefix of the built-in specifications of `aru reproduce --quick`.
pub const BUILTIN_QUICK_PREFIX: &str = "reproduce-quick:";

/// The name of part `part`'s built-in sweep specification.
pub fn builtin_name(part: &str, quick: bool) -> String {
    if quick {
        format!("{BUILTIN_QUICK_PREFIX}{part}")
    } else {
        format!("{BUILTIN_PREFIX}{part}")
    }
}

/// The built-in sweep specification `name` (`reproduce:PART` or `reproduce-quick:PART`) over
/// the embedded defaults; `None` if `name` has neither prefix; an error naming the parts if
/// the part is unknown.
pub fn builtin(name: &str) -> Option<Result<BuiltinPart, String>> {
    let (quick, part) = if let Some(p) = name.strip_prefix(BUILTIN_QUICK_PREFIX) {
        (true, p)
    } else {
        (false, name.strip_prefix(BUILTIN_PREFIX)?)
    };
    let parts = match builtin_parts(&Builder::new(), quick) {
        Ok(p) => p,
        Err(e) => return Some(Err(format!("the embedded defaults: {e}"))),
    };
    let names: Vec<&str> = parts.iter().map(|p| p.name).collect();
    Some(parts.into_iter().find(|p| p.name == part).ok_or_else(|| {
        format!(
            "no built-in sweep `{name}`: the parts of aru reproduce are {}",
            names.join(", ")
        )
    }))
}

/// The learning parts of the study over `base` (the defaults with the user's `--config` and
/// `--set`), as sweep specifications; nothing is built or run.
pub fn builtin_parts(base: &Builder, quick: bool) -> Result<Vec<BuiltinPart>, ExperimentError> {
    let valid = base.build()?;
    let s = valid.spec();
    let rp = &base.section::<ReproduceParams>("reproduce")?;
    let (episodes, tuned_episodes, nseeds, sizes, t1_sizes) = if quick {
        (
            rp.quick_episodes,
            rp.quick_tuned_episodes,
            rp.quick_seeds,
            rp.quick_grid_sizes.clone(),
            rp.quick_table_i_grid_sizes.clone(),
        )
    } else {
        (
            rp.episodes,
            rp.tuned_episodes,
            rp.seeds,
            rp.grid_sizes.clone(),
            rp.table_i_grid_sizes.clone(),
        )
    };
    let (ep_key, tuned_key) = if quick {
        ("reproduce.quick_episodes", "reproduce.quick_tuned_episodes")
    } else {
        ("reproduce.episodes", "reproduce.tuned_episodes")
    };
    let mut table1 = base.clone();
    table1.set("rl.episodes", int(episodes), Origin::other(ep_key));
    table1.set(
        "rl.scenario",
        string("grid"),
        Origin::other("aru reproduce"),
    );
    let mut tuned = base.clone();
    tuned.file("configs/tuned.toml (embedded)", TUNED_TOML);
    tuned.set("rl.episodes", int(tuned_episodes), Origin::other(tuned_key));
    tuned.set(
        "rl.scenario",
        string("grid"),
        Origin::other("aru reproduce"),
    );

    // The block city (examples/scenes/city.geojson, embedded): 100 buildings of 14 to 120 m,
    // a no-fly zone across the middle, a tower on a roof and 25 clusters placed by hand; a
    // 10 x 10 grid at 100 m, so that the tallest buildings are obstacles too.
    let mut city = tuned.clone();
    {
        let o = || Origin::other("aru reproduce (city scene)");
        city.set("scene.file", string("examples/scenes/city.geojson"), o());
        city.scene_file_bytes(
            "examples/scenes/city.geojson (embedded)",
            CITY_GEOJSON.as_bytes().to_vec(),
        );
        for (k, v) in [
            ("grid.cells_x", int(10)),
            ("grid.cells_y", int(10)),
            ("grid.start", cell(0, 0)),
            ("grid.goal", cell(-1, -1)),
            ("uav.altitude_m", Value::Float(100.0)),
        ] {
            city.set(k, v, o());
        }
    }

    struct Def {
        name: &'static str,
        what: &'static str,
        settings: Settings,
        methods: Vec<MethodKind>,
        axis: SweepAxis,
        labels: Vec<String>,
    }
    let one = |key: &str, vals: Vec<Value>| SweepAxis::one(key, vals);
    let p3 = PAPER_METHODS.to_vec();
    let defs = vec![
        Def {
            name: "main",
            what: "Table I's settings on the default grid, both reward forms (Fig. 5-7). Under the inverse sigmoid R lies in [0.73, 1], close to a hover's cost of 0.945 of a move: hovering is cheap, and with Table I's gamma = 0.8 even the DP policy may not land while the exact undiscounted optimum does (see 'reached B').",
            settings: Settings::TableI,
            methods: p3.clone(),
            axis: one("grid.reward", FORMS.iter().map(|f| string(f)).collect()),
            labels: FORMS.iter().map(|f| format!("{f} reward")).collect(),
        },
        Def {
            name: "gamma",
            what: "Table I's settings with each candidate discount factor (eq. 9).",
            settings: Settings::TableI,
            methods: p3.clone(),
            axis: one(
                "rl.gamma",
                s.rl.gamma_candidates
                    .iter()
                    .map(|&g| Value::Float(g))
                    .collect(),
            ),
            labels: s
                .rl
                .gamma_candidates
                .iter()
                .map(|g| format!("gamma = {g}"))
                .collect(),
        },
        Def {
            name: "size-table-i",
            what: "Table I's settings per grid size.",
            settings: Settings::TableI,
            methods: p3.clone(),
            axis: size_axis(&t1_sizes),
            labels: t1_sizes.iter().map(|n| format!("{n} x {n}")).collect(),
        },
        Def {
            name: "size-tuned",
            what: "The tuned settings per grid size, all five methods.",
            settings: Settings::Tuned,
            methods: ALL_METHODS.to_vec(),
            axis: size_axis(&sizes),
            labels: sizes.iter().map(|n| format!("{n} x {n}")).collect(),
        },
        Def {
            name: "literal",
            what: "Paper-literal normalisation (none): the reward of the path loss in dB.",
            settings: Settings::TableI,
            methods: p3.clone(),
            axis: SweepAxis {
                keys: vec!["grid.reward".into(), "grid.normalisation".into()],
                values: FORMS
                    .iter()
                    .map(|f| vec![string(f), string("none")])
                    .collect(),
            },
            labels: FORMS
                .iter()
                .map(|f| format!("{f}, normalisation none"))
                .collect(),
        },
        Def {
            name: "paper-rule",
            what: "The paper's reward rule: exact optimum over (cell, visited set) on 4 x 4, a lower bound on 5 x 5.",
            settings: Settings::TableI,
            methods: p3.clone(),
            axis: SweepAxis {
                keys: [
                    "grid.reward_rule",
                    "grid.cells_x",
                    "grid.cells_y",
                    "grid.start",
                    "grid.goal",
                ]
                .iter()
                .map(|k| k.to_string())
                .collect(),
                values: [4usize, 5]
                    .iter()
                    .map(|&n| vec![string("paper"), int(n), int(n), cell(0, 0), cell(-1, -1)])
                    .collect(),
            },
            labels: vec!["paper rule, 4 x 4".into(), "paper rule, 5 x 5".into()],
        },
        Def {
            name: "updown",
            what: "Scenario 2, the up/down MDP.",
            settings: Settings::TableI,
            methods: p3,
            axis: one("rl.scenario", vec![string("updown")]),
            labels: vec!["scenario 2".into()],
        },
        Def {
            name: "city",
            what: "The block city of examples/scenes/city.geojson (100 buildings of 14 to 120 m, a no-fly zone over x 160-240 m, y 80-320 m, a tower on a roof, 25 clusters placed by hand) on a 10 x 10 grid at 100 m with the tuned settings: cells in the zone or in a building at least 100 m tall cannot be entered (a move into one is a bump), distances are shortest paths on the free cells, and the exact optimum is DP's on that model. With geometric LoS each link is LoS unless a building's prism cuts it; with the probabilistic (corrected) model the buildings only block cells.",
            settings: Settings::Tuned,
            methods: vec![
                MethodKind::Mdp,
                MethodKind::QLearning,
                MethodKind::ExpectedSarsa,
                MethodKind::Sarsa,
            ],
            axis: one(
                "radio.los_model",
                vec![string("geometric"), string("corrected")],
            ),
            labels: vec![
                "geometric LoS".into(),
                "probabilistic LoS (corrected)".into(),
            ],
        },
    ];
    let mut parts = Vec::new();
    for d in defs {
        let b = if d.name == "city" {
            &city
        } else if d.settings == Settings::Tuned {
            &tuned
        } else {
            &table1
        };
        parts.push(BuiltinPart {
            name: d.name,
            what: d.what,
            settings: d.settings,
            spec: SweepSpec {
                name: builtin_name(d.name, quick),
                seed: s.rl.seed,
                seeds: nseeds,
                config: None,
                set: Vec::new(),
                base: None,
                axes: vec![
                    d.axis,
                    SweepAxis::one("rl.algo", d.methods.iter().map(|m| string(m.name()))),
                ],
            },
            methods: d.methods,
            labels: d.labels,
            base: b.clone(),
        });
    }
    Ok(parts)
}

/// Plans the study over `base` (the defaults with the user's `--config` and `--set`): every
/// point of every part built and checked, nothing run yet. The learning parts are the
/// built-in sweep specifications of [`builtin_parts`], expanded as `aru sweep` expands them.
pub fn plan_study(base: &Builder, quick: bool) -> Result<Study, ExperimentError> {
    let started = std::time::Instant::now();
    let valid = base.build()?;
    let s = valid.spec();
    let rp = &base.section::<ReproduceParams>("reproduce")?;
    let (episodes, tuned_episodes, nseeds) = if quick {
        (rp.quick_episodes, rp.quick_tuned_episodes, rp.quick_seeds)
    } else {
        (rp.episodes, rp.tuned_episodes, rp.seeds)
    };
    // The sweep's seeds: run k of every point has seed rl.seed + k (as `aru sweep`).
    let seeds: Vec<u64> = (0..nseeds as u64)
        .map(|k| s.rl.seed.wrapping_add(k))
        .collect();
    let mut parts = Vec::new();
    for bp in builtin_parts(base, quick)? {
        let ex = expand(&bp.spec, bp.base.clone())?;
        let sweep = Sweep {
            axes: bp.spec.axes.clone(),
            seeds: seeds.clone(),
        };
        let plan = Plan::new(&bp.base, &sweep, &format!("reproduce study ({})", bp.name))?;
        parts.push(StudyPart {
            name: bp.name,
            what: bp.what,
            settings: bp.settings,
            methods: bp.methods,
            labels: bp.labels,
            plan,
            sweep: ex,
            outputs: Vec::new(),
        });
    }

    // The DP studies: a 10 x 10 grid over the base area with the bottom row of sub-regions in
    // highrise-urban and the end-to-end rate as the metric, gamma = 1 (the markov rule is a
    // proper shortest-path problem).
    let mut radio_base = base.clone();
    let o = || Origin::other("aru reproduce (radio scene)");
    for (k, v) in [
        ("rl.scenario", string("grid")),
        ("rl.algo", string("mdp")),
        ("rl.gamma", Value::Float(1.0)),
        ("rl.episodes", int(1)),
        ("rl.eval_every", int(0)),
        ("grid.reward_rule", string("markov")),
        ("grid.cells_x", int(10)),
        ("grid.cells_y", int(10)),
        ("grid.metric", string("e2e-rate")),
        ("grid.reward", string("sigmoid")),
        ("grid.normalisation", string("minmax")),
        ("grid.landing_bonus", Value::Float(0.0)),
        ("grid.altitude_levels_m", Value::Array(vec![])),
        ("radio.environment_map", radio_environment_map(s)),
    ] {
        radio_base.set(k, v, o());
    }
    let dp_case = |b: &Builder, label: String, w: f64| -> Result<DpCase, ExperimentError> {
        let v = b.build()?;
        Ok(DpCase {
            label,
            energy_weight: w,
            setup: Setup::new(&v, ScenarioKind::Grid, 1)?,
        })
    };
    let mut rb = radio_base.clone();
    rb.set("grid.start", cell(0, 0), o());
    rb.set("grid.goal", cell(9, 9), o());
    rb.set("grid.energy_weight", Value::Float(1.0), o());
    let radio = Some(dp_case(&rb, "radio decides".into(), 1.0)?);
    let mut pareto = Vec::new();
    for &w in &PARETO_WEIGHTS {
        let mut pb = radio_base.clone();
        pb.set("grid.start", cell(0, 0), o());
        pb.set("grid.goal", cell(9, 0), o());
        pb.set("grid.energy_weight", Value::Float(w), o());
        pareto.push(dp_case(&pb, format!("energy weight {w}"), w)?);
    }
    Ok(Study {
        quick,
        episodes,
        tuned_episodes,
        seeds,
        base: valid,
        parts,
        radio,
        pareto,
        started,
    })
}

/// The non-convexity of the objective over the base scene.
pub struct Objective {
    /// The scene.
    pub scene: aru_uav::scene::Scene,
    /// The objective sampled over the area.
    pub sampled: crate::map::Sampled,
    /// What results.json reports.
    pub nonconvexity: Nonconvexity,
}

/// The deterministic walk of `actions` from A in a gridworld, summarised, and its trajectory.
fn walk(setup: &Setup, name: &str, actions: &[usize]) -> (PathOut, Trajectory) {
    let world = &setup.world;
    let mut s = world.start_state();
    let mut states = vec![s];
    let World::Grid(g) = world else {
        unreachable!("the DP studies are gridworlds")
    };
    for _ in 0..world.max_steps() {
        if world.is_goal(s) {
            break;
        }
        s = g.next_state(s, actions[s]);
        states.push(s);
    }
    let points_m: Vec<[f64; 3]> = states.iter().map(|&s| world.centre_m(s)).collect();
    let flight = setup
        .power
        .flight(&points_m, setup.speed_mps, world.step_time_s());
    let reached = world.is_goal(s);
    let link_reward = states[1..]
        .iter()
        .map(|&s| world.expected_reward()[s])
        .sum();
    let expected_return = world.policy_return(&setup.known, actions);
    let path = PathOut {
        name: name.into(),
        steps: states.len() - 1,
        reached_goal: reached,
        expected_return,
        link_reward,
        flight_energy_j: flight.energy_j,
        cells: states
            .iter()
            .map(|&s| {
                let (x, y, _) = g.cell_of(s);
                [x, y]
            })
            .collect(),
    };
    let traj = Trajectory {
        states: states.clone(),
        points_m,
        return_: expected_return,
        reached_goal: reached,
        steps: states.len() - 1,
        flight,
    };
    (path, traj)
}

/// The DP policy of a case (value iteration at the case's gamma).
fn dp_actions(setup: &Setup) -> Result<Vec<usize>, ExperimentError> {
    let sol =
        aru_rl::dp::value_iteration(&setup.known, &aru_rl::dp::DpOptions::new(setup.learn.gamma))
            .map_err(ExperimentError::Dp)?;
    Ok((0..setup.known.num_states())
        .map(|s| sol.q.greedy_action(s))
        .collect())
}

/// "East until B's column, then north (or south)": one shortest path among many, chosen
/// without looking at the radio.
fn east_then_north(setup: &Setup) -> Vec<usize> {
    let World::Grid(g) = &setup.world else {
        unreachable!("the DP studies are gridworlds")
    };
    let goal = g.goal_states()[0];
    let (gx, gy, _) = g.cell_of(goal);
    (0..g.num_states())
        .map(|s| {
            let (x, y, _) = g.cell_of(s);
            if x < gx {
                EAST
            } else if x > gx {
                WEST
            } else if y < gy {
                NORTH
            } else {
                SOUTH
            }
        })
        .collect()
}

impl Study {
    /// Episodes of every run together.
    pub fn total_episodes(&self) -> u64 {
        self.parts.iter().map(|p| p.plan.total_episodes()).sum()
    }

    /// Runs every part's runs in one parallel pass, longest first.
    pub fn run(&mut self, tick: &(dyn Fn() + Sync)) -> Result<(), ExperimentError> {
        use rayon::prelude::*;
        let mut jobs: Vec<(usize, usize)> = self
            .parts
            .iter()
            .enumerate()
            .flat_map(|(pi, p)| (0..p.plan.runs.len()).map(move |ri| (pi, ri)))
            .collect();
        // Longest first (by the step limit times episodes) so that no long run starts last.
        let cost = |&(pi, ri): &(usize, usize)| {
            let plan = &self.parts[pi].plan;
            let setup = plan.setup(plan.runs[ri].0);
            (Scenario::max_steps(&setup.world) as u64).saturating_mul(setup.learn.episodes as u64)
        };
        jobs.sort_by_key(|j| std::cmp::Reverse(cost(j)));
        let parts = &self.parts;
        let outs: Vec<((usize, usize), RunOutput)> = jobs
            .par_iter()
            .map(|&(pi, ri)| {
                let plan = &parts[pi].plan;
                let (point, seed) = plan.runs[ri];
                crate::run::run_one(
                    plan.setup(point),
                    crate::method::method(plan.method(point)).as_ref(),
                    seed,
                    tick,
                )
                .map(|o| ((pi, ri), o))
            })
            .collect::<Result<_, _>>()?;
        let mut slots: Vec<Vec<Option<RunOutput>>> = self
            .parts
            .iter()
            .map(|p| (0..p.plan.runs.len()).map(|_| None).collect())
            .collect();
        for ((pi, ri), o) in outs {
            slots[pi][ri] = Some(o);
        }
        for (part, s) in self.parts.iter_mut().zip(slots) {
            part.outputs = s.into_iter().flatten().collect();
        }
        Ok(())
    }

    /// A part by name.
    pub fn part(&self, name: &str) -> Option<&StudyPart> {
        self.parts.iter().find(|p| p.name == name)
    }

    /// The objective over the base scene, with its non-convexity witness.
    pub fn objective(&self) -> Result<Objective, ExperimentError> {
        let base = self.base.spec();
        let scene = build_scene(&self.base)?;
        let res_m = (base.area.x_m.min(base.area.y_m) / 80.0).max(1.0);
        let sampled = sample(&scene, Metric::Objective, base.uav.altitude_m, res_m);
        let witness = find_witness(
            &Grid {
                xs: &sampled.xs,
                ys: &sampled.ys,
                values: &sampled.values,
            },
            1e-9,
        );
        Ok(Objective {
            scene,
            nonconvexity: Nonconvexity {
                metric: "objective",
                altitude_m: base.uav.altitude_m,
                resolution_m: res_m,
                nonconvex: witness.is_some(),
                violation: witness.as_ref().map(Witness::violation),
                witness,
            },
            sampled,
        })
    }

    /// The radio scene's optimal and arbitrary shortest paths, with their trajectories.
    pub fn radio(&self) -> Result<Option<(RadioOut, Trajectory, Trajectory)>, ExperimentError> {
        let Some(c) = &self.radio else {
            return Ok(None);
        };
        let (opt, t_opt) = walk(&c.setup, "optimal (DP)", &dp_actions(&c.setup)?);
        let (short, t_short) = walk(
            &c.setup,
            "east then north (a shortest path)",
            &east_then_north(&c.setup),
        );
        let differing = opt
            .cells
            .iter()
            .filter(|x| !short.cells.contains(x))
            .count();
        Ok(Some((
            RadioOut {
                description: "10 x 10 grid over the area, the bottom row of sub-regions in highrise-urban (radio.environment_map), the rest suburban; metric e2e-rate (min of access and fronthaul), sigmoid of min-max, markov rule with energy weight 1, A = (0, 0), B = (9, 9), gamma = 1. Every shortest path costs the same energy, so the radio alone decides among them.".into(),
                optimal: opt,
                shortest: short,
                cells_differing: differing,
                metric_spread: metric_spread(&c.setup.world),
            },
            t_opt,
            t_short,
        )))
    }

    /// The energy-link trade-off: the DP trajectory per energy weight.
    pub fn pareto(&self) -> Result<Vec<ParetoPoint>, ExperimentError> {
        self.pareto
            .iter()
            .map(|c| {
                let (p, _) = walk(&c.setup, &c.label, &dp_actions(&c.setup)?);
                Ok(ParetoPoint {
                    energy_weight: c.energy_weight,
                    path: p,
                })
            })
            .collect()
    }

    /// The discounted DP policy's undiscounted return against the exact optimum, for every
    /// gamma candidate and tuned grid size (the size study's setups).
    pub fn gamma_and_optimum(&self) -> Result<Vec<GammaOptimum>, ExperimentError> {
        let Some(p) = self.part("size-tuned") else {
            return Ok(Vec::new());
        };
        let mut gammas = self.base.spec().rl.gamma_candidates.clone();
        if let Some(s) = p.plan.setups.first() {
            gammas.push(s.learn.gamma);
        }
        gammas.sort_by(f64::total_cmp);
        gammas.dedup();
        let mut out = Vec::new();
        for v in 0..p.variants() {
            let setup = p.setup(v);
            let World::Grid(g) = &setup.world else {
                continue;
            };
            let n = g.shape().0;
            for &gamma in &gammas {
                let sol =
                    aru_rl::dp::value_iteration(&setup.known, &aru_rl::dp::DpOptions::new(gamma))
                        .map_err(ExperimentError::Dp)?;
                let actions: Vec<usize> = (0..setup.known.num_states())
                    .map(|s| sol.q.greedy_action(s))
                    .collect();
                let ret = setup.world.policy_return(&setup.known, &actions);
                let (path, _) = walk(setup, "", &actions);
                out.push(GammaOptimum {
                    gamma,
                    cells_per_side: n,
                    optimum: setup.optimum.value,
                    dp_policy_return: ret,
                    relative_gap: (setup.optimum.value - ret)
                        / setup.optimum.value.abs().max(1e-12),
                    lands: path.reached_goal,
                });
            }
        }
        Ok(out)
    }

    /// The tables, the targets and the claims.
    pub fn analyse(&self, nonconvexity: Nonconvexity) -> Result<Results, ExperimentError> {
        let base = self.base.spec();
        let delta = base.rl.delta;
        let parts: Vec<PartOut> = self
            .parts
            .iter()
            .map(|p| PartOut {
                name: p.name,
                settings: p.settings,
                what: p.what,
                variants: (0..p.variants()).map(|v| p.variant(v, delta)).collect(),
            })
            .collect();
        let gamma_selection = self.gamma_table(delta);
        let size = parts.iter().find(|p| p.name == "size-tuned");
        let targets: Vec<Target> = TARGET_SIZES
            .iter()
            .filter_map(|&n| {
                let v = size?
                    .variants
                    .iter()
                    .find(|v| v.label == format!("{n} x {n}"))?;
                let q = v
                    .methods
                    .iter()
                    .find(|m| m.method == MethodKind::QLearning.name())?;
                Some(Target {
                    cells_per_side: n,
                    method: q.method,
                    median_relative_gap: q.relative_gap.median,
                    within_1pct: q.within_1pct,
                    met: v.optimum_kind == OptimumKind::Exact
                        && q.relative_gap.median <= TARGET_RELATIVE_GAP + 1e-12,
                })
            })
            .collect();
        let radio = self.radio()?;
        let pareto = self.pareto()?;
        let claims = claims(
            &parts,
            &gamma_selection,
            &targets,
            radio.as_ref().map(|r| &r.0),
            delta,
        );
        let runs = self.parts.iter().map(|p| p.outputs.len()).sum();
        Ok(Results {
            quick: self.quick,
            episodes: self.episodes,
            tuned_episodes: self.tuned_episodes,
            seeds: self.seeds.clone(),
            delta,
            reward_rule: base.grid.reward_rule.name(),
            table_i: table_i(base),
            tuned: TUNED_TOML
                .lines()
                .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
                .collect::<Vec<_>>()
                .join("; "),
            parts,
            gamma_selection,
            gamma_and_optimum: self.gamma_and_optimum()?,
            targets,
            radio: radio.map(|r| r.0),
            pareto,
            pareto_range: format!(
                "energy weights {PARETO_WEIGHTS:?}: every one is above {:.3}, the weight below which hovering over the best cell (link reward at most 0.731 for the sigmoid; a hover costs 0.945 of a move) pays more than landing, so every point lands; landing bonus 0",
                0.731 / 0.945
            ),
            nonconvexity,
            claims,
            timing: Timing {
                total_s: self.started.elapsed().as_secs_f64(),
                runs,
                threads: rayon::current_num_threads(),
            },
        })
    }

    fn gamma_table(&self, delta: f64) -> GammaTable {
        let base = self.base.spec();
        let Some(p) = self.part("gamma") else {
            return GammaTable {
                methods: Vec::new(),
                delta,
                window: base.rl.window,
                rows: Vec::new(),
                selected: Vec::new(),
                selected_consistent: Vec::new(),
            };
        };
        let nm = p.methods.len();
        let mut best: Vec<Option<(f64, f64)>> = vec![None; nm];
        let mut best_c: Vec<Option<(f64, f64)>> = vec![None; nm];
        let mut rows = Vec::new();
        for (vi, &g) in base.rl.gamma_candidates.iter().enumerate() {
            let w = p.setup(vi).learn.window;
            let mut row = GammaRow {
                gamma: g,
                final_ratio: Vec::new(),
                final_ratio_consistent: Vec::new(),
                qualifies: Vec::new(),
                qualifies_consistent: Vec::new(),
            };
            for (mi, &m) in p.methods.iter().enumerate() {
                let rs = p.runs(vi, m);
                let mean = |f: &dyn Fn(&aru_rl::EpisodeRecord) -> f64| {
                    rs.iter().map(|r| tail_mean(&r.episodes, w, f)).sum::<f64>()
                        / rs.len().max(1) as f64
                };
                let (fr, fc) = (mean(&|e| e.ratio), mean(&|e| e.ratio_consistent));
                for (x, b, q) in [
                    (fr, &mut best[mi], &mut row.qualifies),
                    (fc, &mut best_c[mi], &mut row.qualifies_consistent),
                ] {
                    let ok = x <= delta;
                    if ok && b.is_none_or(|(_, v)| x < v) {
                        *b = Some((g, x));
                    }
                    q.push(ok);
                }
                row.final_ratio.push(fr);
                row.final_ratio_consistent.push(fc);
            }
            rows.push(row);
        }
        GammaTable {
            methods: p.methods.iter().map(|m| m.name()).collect(),
            delta,
            window: base.rl.window,
            rows,
            selected: best.iter().map(|b| b.map(|x| x.0)).collect(),
            selected_consistent: best_c.iter().map(|b| b.map(|x| x.0)).collect(),
        }
    }
}

fn find<'a>(parts: &'a [PartOut], name: &str) -> Option<&'a PartOut> {
    parts.iter().find(|p| p.name == name)
}

fn by(v: &VariantOut, m: MethodKind) -> Option<&MethodStats> {
    v.methods.iter().find(|s| s.method == m.name())
}

fn claim(
    id: &str,
    text: &str,
    rule: &str,
    verdict: Verdict,
    evidence: String,
    confounds: &str,
) -> ClaimOut {
    ClaimOut {
        id: id.into(),
        claim: text.into(),
        rule: rule.into(),
        verdict,
        evidence,
        confounds: confounds.into(),
    }
}

fn untestable(id: &str, text: &str, rule: &str, why: &str) -> ClaimOut {
    claim(id, text, rule, Verdict::NotTestable, why.into(), "")
}

/// The paper's claims (docs/model.md §10), each decided by the rule written beside it, on
/// the study's tables; methods are looked up by name.
pub fn claims(
    parts: &[PartOut],
    gamma: &GammaTable,
    targets: &[Target],
    radio: Option<&RadioOut>,
    delta: f64,
) -> Vec<ClaimOut> {
    let mut out = Vec::new();
    let (q, sa, md) = (MethodKind::QLearning, MethodKind::Sarsa, MethodKind::Mdp);
    let learners = [q, sa];

    // MDP does better on small grids and in less time.
    let text = "MDP does better on small grids and in less time.";
    let rule = "On the smallest grid of each size study: MDP's median expected return of the greedy policy is at least every learner's median, and MDP's median time to its policy (value iteration alone, not its recorded flights) is below every learner's median learning time. Held if both hold under both settings.";
    let conf = "MDP knows the model (transition and expected rewards) that the learners must sample; its time excludes the flights it records for the curves.";
    let mut parts_ok = Vec::new();
    let mut ev = Vec::new();
    for name in ["size-table-i", "size-tuned"] {
        let Some(v) = find(parts, name).and_then(|p| p.variants.first()) else {
            continue;
        };
        let Some(m) = by(v, md) else { continue };
        let ls: Vec<&MethodStats> = v.methods.iter().filter(|s| s.method != md.name()).collect();
        let better = ls
            .iter()
            .all(|l| m.policy_expected_return.median >= l.policy_expected_return.median - 1e-9);
        let faster = ls
            .iter()
            .all(|l| m.policy_time_s.median < l.policy_time_s.median);
        parts_ok.push(better && faster);
        ev.push(format!(
            "{} ({name}): median expected return MDP {} vs {}; median time to policy MDP {} ms vs {} ms.",
            v.label,
            f3(m.policy_expected_return.median),
            ls.iter()
                .map(|l| format!("{} {}", l.method, f3(l.policy_expected_return.median)))
                .collect::<Vec<_>>()
                .join(", "),
            f3(1e3 * m.policy_time_s.median),
            ls.iter()
                .map(|l| format!("{} {}", l.method, f3(1e3 * l.policy_time_s.median)))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    out.push(if parts_ok.is_empty() {
        untestable("mdp-small", text, rule, "No size study ran.")
    } else {
        claim(
            "mdp-small",
            text,
            rule,
            Verdict::of(parts_ok.iter().all(|&b| b)),
            ev.join(" "),
            conf,
        )
    });

    // SARSA does better on larger grids at the cost of longer flights.
    let text = "SARSA does better on larger grids at the cost of longer flights.";
    let rule = "On the largest grid of each size study: SARSA's median expected return is above Q-learning's and MDP's medians, and SARSA's median flight time (over flights that reached B) is above theirs. Held if both hold under both settings; not testable if a study has only one size.";
    let mut parts_ok = Vec::new();
    let mut ev = Vec::new();
    for name in ["size-table-i", "size-tuned"] {
        let Some(p) = find(parts, name) else { continue };
        if p.variants.len() < 2 {
            continue;
        }
        let v = &p.variants[p.variants.len() - 1];
        let (Some(s), Some(qq), Some(m)) = (by(v, sa), by(v, q), by(v, md)) else {
            continue;
        };
        let best = s.policy_expected_return.median > qq.policy_expected_return.median
            && s.policy_expected_return.median > m.policy_expected_return.median;
        let ft = |x: &MethodStats| x.flight_time_s.when_reached.median;
        let longer = ft(s) > ft(qq) && ft(s) > ft(m);
        parts_ok.push(best && longer);
        ev.push(format!(
            "{} ({name}): median expected return SARSA {}, Q-learning {}, MDP {}; median flight time SARSA {} s, Q-learning {} s, MDP {} s (reached B: {}, {}, {}).",
            v.label,
            f3(s.policy_expected_return.median),
            f3(qq.policy_expected_return.median),
            f3(m.policy_expected_return.median),
            f3(ft(s)),
            f3(ft(qq)),
            f3(ft(m)),
            kn(&s.reached_goal),
            kn(&qq.reached_goal),
            kn(&m.reached_goal)
        ));
    }
    out.push(if parts_ok.is_empty() {
        untestable("sarsa-large", text, rule, "No size study with two or more sizes ran.")
    } else {
        claim(
            "sarsa-large",
            text,
            rule,
            Verdict::of(parts_ok.iter().all(|&b| b)),
            ev.join(" "),
            "SARSA learns the value of its exploring policy, so its greedy policy keeps away from costly moves; MDP is exact, so 'better than MDP' is impossible beyond ties.",
        )
    });

    // The learned trajectory is the shortest path.
    let text = "The learned trajectory is the shortest path from A to B.";
    let rule = "Over every greedy trajectory of the main part (sigmoid reward) and the tuned size study (all methods, sizes and seeds): held if at least 95% reach B in the fewest steps.";
    let mut tot = (0usize, 0usize);
    let mut ev = Vec::new();
    for (name, vi) in [("main", Some(0)), ("size-tuned", None)] {
        let Some(p) = find(parts, name) else { continue };
        let vs: Vec<&VariantOut> = match vi {
            Some(i) => p.variants.get(i).into_iter().collect(),
            None => p.variants.iter().collect(),
        };
        for v in vs {
            for m in &v.methods {
                tot.0 += m.shortest_path.successes;
                tot.1 += m.shortest_path.n;
                ev.push(format!("{} {} {}", v.label, m.method, kn(&m.shortest_path)));
            }
        }
    }
    out.push(if tot.1 == 0 {
        untestable("shortest-path", text, rule, "No greedy trajectories.")
    } else {
        let f = tot.0 as f64 / tot.1 as f64;
        claim(
            "shortest-path",
            text,
            rule,
            Verdict::of(f >= 0.95),
            format!("{:.0}% ({}/{}) of the greedy trajectories are shortest paths: {}.", 100.0 * f, tot.0, tot.1, ev.join(", ")),
            "Under the markov rule with energy weight 1 every detour costs more than any cell pays, so the exact optimum is itself a shortest path here; the claim then tests whether the learners find the optimum's length.",
        )
    });
    if let Some(r) = radio {
        out.push(claim(
            "radio-decides",
            "Among shortest paths, the radio decides which one is optimal (scene of the radio study).",
            "Held if the DP path and the east-then-north shortest path have the same number of steps and the DP path's exact expected return is higher by more than 1e-9.",
            Verdict::of(r.optimal.steps == r.shortest.steps && r.optimal.expected_return > r.shortest.expected_return + 1e-9),
            format!(
                "DP: {} steps, expected return {}, link reward {}; east then north: {} steps, expected return {}, link reward {}; {} of the DP path's cells are off the other path.",
                r.optimal.steps, f3(r.optimal.expected_return), f3(r.optimal.link_reward),
                r.shortest.steps, f3(r.shortest.expected_return), f3(r.shortest.link_reward),
                r.cells_differing
            ),
            "",
        ));
    }

    let main = find(parts, "main");
    // MDP's average reward is almost constant.
    let text = "MDP's average reward per episode is almost constant (Fig. 5).";
    let rule = "Sigmoid reward, main part: held if MDP's median standard deviation over episodes of the behaviour curve (average reward per episode) is below half of every learner's median; repeated like with like on the greedy evaluation curves (standard deviation of the greedy policy's expected return over the second half of the evaluations).";
    match main.and_then(|p| p.variants.first()) {
        Some(v) if by(v, md).is_some() => {
            let m = by(v, md).unwrap_or(&v.methods[0]);
            let ls: Vec<&MethodStats> = learners.iter().filter_map(|&l| by(v, l)).collect();
            let flat = ls.iter().all(|l| {
                m.avg_reward_std_over_episodes.median < 0.5 * l.avg_reward_std_over_episodes.median
            });
            out.push(claim(
                "mdp-constant",
                text,
                rule,
                Verdict::of(flat),
                format!(
                    "Behaviour curves: median std over episodes MDP {}, {}. Greedy curves (like with like): MDP {}, {}.",
                    f3(m.avg_reward_std_over_episodes.median),
                    ls.iter().map(|l| format!("{} {}", l.method, f3(l.avg_reward_std_over_episodes.median))).collect::<Vec<_>>().join(", "),
                    f3(m.greedy_std_over_evaluations.median),
                    ls.iter().map(|l| format!("{} {}", l.method, f3(l.greedy_std_over_evaluations.median))).collect::<Vec<_>>().join(", "),
                ),
                "MDP's curve is a fixed greedy policy while the learners explore with epsilon = 0.3; only the in-cell randomness of the reward moves MDP's. On the greedy curves MDP is exactly flat (a fixed policy) and the learners' spread is their policy changing.",
            ));
        }
        _ => out.push(untestable(
            "mdp-constant",
            text,
            rule,
            "The main part did not run.",
        )),
    }

    // MDP reaches ratio <= Delta sooner; SARSA is the slowest.
    let text =
        format!("MDP reaches the ratio <= Delta = {delta} sooner; SARSA is the slowest (Fig. 6).");
    let rule = "Sigmoid reward, main part, each ratio form: the first episode with ratio <= Delta, median over the seeds that got there; a method reaching it in fewer seeds than another is slower than it. Held if, in the consistent form (like with like), MDP is first and SARSA last; the printed form is reported beside.";
    match main.and_then(|p| p.variants.first()) {
        Some(v) => {
            let key = |m: &MethodStats, consistent: bool| {
                let s = if consistent {
                    &m.first_ratio_consistent_le_delta
                } else {
                    &m.first_ratio_le_delta
                };
                // More seeds reaching it first, then the earlier median.
                (
                    std::cmp::Reverse(s.reached.successes),
                    if s.when_reached.n > 0 {
                        s.when_reached.median
                    } else {
                        f64::INFINITY
                    },
                )
            };
            let order = |consistent: bool| {
                let mut ms: Vec<&MethodStats> = v.methods.iter().collect();
                ms.sort_by(|a, b| {
                    let (ka, kb) = (key(a, consistent), key(b, consistent));
                    ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
                });
                ms.iter().map(|m| m.method).collect::<Vec<_>>()
            };
            let none = |consistent: bool| {
                v.methods.iter().all(|m| {
                    let s = if consistent {
                        &m.first_ratio_consistent_le_delta
                    } else {
                        &m.first_ratio_le_delta
                    };
                    s.reached.successes == 0
                })
            };
            let label = |consistent: bool, o: &[&str]| {
                if none(consistent) {
                    "no method reaches it".to_string()
                } else {
                    format!("order {}", o.join(" < "))
                }
            };
            let oc = order(true);
            let op = order(false);
            let held =
                !none(true) && oc.first() == Some(&md.name()) && oc.last() == Some(&sa.name());
            let detail = |consistent: bool| {
                v.methods
                    .iter()
                    .map(|m| {
                        let s = if consistent {
                            &m.first_ratio_consistent_le_delta
                        } else {
                            &m.first_ratio_le_delta
                        };
                        format!("{} {}", m.method, sp(s))
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            out.push(claim(
                "delta-first",
                &text,
                rule,
                Verdict::of(held),
                format!(
                    "Consistent form (AR over discounted returns): {} ({}). As printed (Q0 against undiscounted AR): {} ({}).",
                    label(true, &oc), detail(true), label(false, &op), detail(false)
                ),
                "MDP's Q0 is exact and fixed from the first episode, the learners' grows from 0; the printed ratio compares a discounted Q0 with an undiscounted AR and cannot reach 0 even for an exact method.",
            ));
        }
        None => out.push(untestable(
            "delta-first",
            &text,
            rule,
            "The main part did not run.",
        )),
    }

    // The inverse sigmoid deteriorates the average reward.
    let text = "The average reward deteriorates with the inverse-sigmoid reward (Fig. 5).";
    let rule = "Main part, on a scale the two forms share: the relative optimality gap (gap over the optimum's magnitude) of each form's greedy policies. Held if every method's median relative gap is larger under the inverse sigmoid than under the sigmoid. Raw average rewards are not compared: the sigmoid of min-max values lies in [0.5, 0.73], the inverse sigmoid in [0.73, 1].";
    match main.filter(|p| p.variants.len() >= 2) {
        Some(p) => {
            let (sg, inv) = (&p.variants[0], &p.variants[1]);
            let mut worse = true;
            let mut ev = Vec::new();
            for m in &sg.methods {
                let Some(mi) = inv.methods.iter().find(|x| x.method == m.method) else {
                    continue;
                };
                worse &= mi.relative_gap.median > m.relative_gap.median;
                ev.push(format!(
                    "{}: median relative gap {} (sigmoid) vs {} (inverse sigmoid); raw final average reward {} vs {}",
                    m.method,
                    f3(m.relative_gap.median),
                    f3(mi.relative_gap.median),
                    f3(m.final_avg_reward.median),
                    f3(mi.final_avg_reward.median)
                ));
            }
            out.push(claim(
                "inverse-sigmoid",
                text,
                rule,
                Verdict::of(worse),
                ev.join("; ") + ".",
                "The two forms define different problems (the inverse sigmoid rewards low loss, the sigmoid high loss): only a scale relative to each problem's own optimum compares them.",
            ));
        }
        None => out.push(untestable(
            "inverse-sigmoid",
            text,
            rule,
            "The main part did not run.",
        )),
    }

    // Paper-literal sigmoid carries no information.
    if let Some(v) = find(parts, "literal").and_then(|p| p.variants.first()) {
        let ms = &v.metric_spread;
        out.push(claim(
            "literal-sigmoid",
            "Paper-literal reward: the sigmoid of the path loss in dB is 1.0 in every cell, so it carries no information.",
            "Held if the expected sigmoid reward of every cell, with normalisation none, is exactly 1.0 (spread 0).",
            Verdict::of(ms.reward_span == 0.0 && ms.reward_max == 1.0),
            format!(
                "Expected reward per cell in [{:.17}, {:.17}] (spread {:e}) while the metric spans {:.3} {}.",
                ms.reward_min, ms.reward_max, ms.reward_span, ms.metric_span, ms.unit
            ),
            "",
        ));
    }

    // Gamma selection.
    if !gamma.rows.is_empty() {
        let sel = |v: &[Option<f64>]| {
            gamma
                .methods
                .iter()
                .zip(v)
                .map(|(m, s)| format!("{m} {}", s.map_or("none".to_string(), |g| g.to_string())))
                .collect::<Vec<_>>()
                .join(", ")
        };
        out.push(claim(
            "gamma-selection",
            "The discount factor selected by eq. 9 (smallest final ratio at or below Delta) is the paper's 0.8.",
            "Held if, in the consistent form, every method selects gamma = 0.8; the printed form is reported beside.",
            Verdict::of(gamma.selected_consistent.iter().all(|s| *s == Some(0.8))),
            format!("Selected (consistent form): {}. Selected (as printed): {}.", sel(&gamma.selected_consistent), sel(&gamma.selected)),
            "The ratio measures how well Q0 predicts the return, not how good the policy is: a gamma can qualify with a policy that never lands.",
        ));
    }

    // Targets.
    for t in targets {
        out.push(claim(
            &format!("target-{}", t.cells_per_side),
            &format!(
                "Target: Q-learning with the tuned settings within 1% of the exact optimum on {0} x {0} (median over seeds).",
                t.cells_per_side
            ),
            "Met if the optimum is exact and the median relative gap over seeds is at most 0.01.",
            Verdict::of(t.met),
            format!(
                "Median relative gap {}; {} seeds within 1%.",
                f3(t.median_relative_gap),
                kn(&t.within_1pct)
            ),
            "",
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn verdict_words() {
        assert_eq!(Verdict::NotTestable.name(), "not testable here");
        assert_eq!(Verdict::of(true), Verdict::Held);
        assert_eq!(Verdict::of(false), Verdict::DidNotHold);
    }
}
