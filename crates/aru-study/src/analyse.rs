//! The study's numbers, and only numbers: each part's statistics per variant and method (a
//! fold of the runs' [`RunSummary`]s), the discount-factor tables, the targets, the DP
//! studies' paths and the objective's non-convexity. The claims are decided on these and on
//! the records ([`crate::claims`]); the report is drawn from them ([`crate::present`]).

use crate::claims::{
    Claim, Context, GammaTable, Group, RadioEvidence, STUDY_SCOPE, Verdict, decide, decide_one,
    gamma_table,
};
use crate::params::TUNED_TOML;
use crate::parts::{PARETO_WEIGHTS, Settings};
use crate::run::{DpCase, PartRun, Study};
use aru_config::{MethodKind, Spec};
use aru_experiment::map::sample;
use aru_experiment::scene::build_scene;
use aru_experiment::stats::{Rate, Split, Spread, rate, split, spread};
use aru_experiment::summary::{RunSummary, best_known};
use aru_experiment::{ExperimentError, Setup, Trajectory, World};
use aru_radio::EnvironmentName;
use aru_rl::Env;
use aru_uav::convexity::{Grid, Witness, find_witness};
use aru_uav::grid::{EAST, NORTH, SOUTH, WEST};
use aru_uav::scenario::{Optimum, OptimumKind, Scenario};
use aru_uav::scene::Metric;
use serde::Serialize;

/// A relative gap at or below this is "within 1% of the optimum" (the target).
pub const TARGET_RELATIVE_GAP: f64 = 0.01;
/// Grid sizes of the target: Q-learning with the tuned settings within 1% of the exact
/// optimum, median over seeds.
pub const TARGET_SIZES: [usize; 3] = [10, 20, 40];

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
    /// The discount factor the method optimised, and its gap against that objective's
    /// optimum (the discounted optimum at gamma < 1; the undiscounted gap at gamma = 1), over
    /// the seeds where it is known.
    pub objective_gamma: f64,
    pub objective_gap: Spread,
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
    /// Every shortest (monotone) flight from A to B: how many, the median of their exact
    /// expected returns, and the fraction the optimal flight beats.
    pub shortest_flights: usize,
    pub median_shortest_return: f64,
    pub beats_fraction: f64,
}

/// The relay study: the radio scene with a limited fronthaul, where the relay's
/// `min(access, fronthaul)` binds over part of the area, against the same scene with a
/// fronthaul that never binds.
#[derive(Debug, Serialize)]
pub struct RelayOut {
    pub description: String,
    /// The limited and the never-binding fronthaul's transmit power, dBm.
    pub limited_tx_dbm: f64,
    pub free_tx_dbm: f64,
    /// The altitude of the map and the flight, m.
    pub altitude_m: f64,
    /// Map points (every `resolution_m`) and the share of them where the limited fronthaul's
    /// rate is below the access rate (the fronthaul binds), and the same share with the
    /// never-binding fronthaul.
    pub map_points: usize,
    pub binding_fraction: f64,
    pub free_binding_fraction: f64,
    /// The DP path of the limited scene.
    pub optimal: PathOut,
    /// The DP path of the never-binding scene flown in the limited scene: its return is the
    /// limited scene's objective, so `optimal - unconstrained` is what ignoring the fronthaul
    /// costs.
    pub unconstrained: PathOut,
    pub cells_differing: usize,
    /// The mean distance of each path's cells (after A) to the nearest tower, m: the limited
    /// scene's optimal path, then the unconstrained one.
    pub mean_tower_distance_m: (f64, f64),
    /// The cells of each path (after A) where the limited fronthaul binds at the cell centre.
    pub binding_cells: (usize, usize),
}

/// The relay study's figure data: the fronthaul rate minus the access rate (bit/s/Hz) over
/// the area in the limited scene, and both paths.
#[derive(Debug, Clone)]
pub struct RelayMap {
    pub margin: aru_experiment::map::Sampled,
    pub optimal: Trajectory,
    pub unconstrained: Trajectory,
}

/// The exact expected return of every monotone flight (the shortest ones on a grid without
/// blocked cells) from A to B, on the known model.
fn monotone_returns(setup: &Setup) -> Vec<f64> {
    let World::Grid(g) = &setup.world else {
        return Vec::new();
    };
    let goal = g.goal_states()[0];
    let (gx, gy, _) = g.cell_of(goal);
    let (ax, ay, _) = g.cell_of(g.start_state());
    let (sx, sy) = (
        if gx >= ax { EAST } else { WEST },
        if gy >= ay { NORTH } else { SOUTH },
    );
    let (nx, ny) = (gx.abs_diff(ax), gy.abs_diff(ay));
    let m = &setup.known;
    let mut out = Vec::new();
    // Depth first over (moves along x left, moves along y left), with the return so far.
    let mut stack = vec![(g.start_state(), nx, ny, 0.0f64)];
    while let Some((s, kx, ky, ret)) = stack.pop() {
        if kx == 0 && ky == 0 {
            out.push(ret);
            continue;
        }
        for (a, left) in [(sx, kx), (sy, ky)] {
            if left > 0 {
                let r = m.expected_reward(s, a);
                let t = m.outcomes(s, a).next().map_or(s, |o| o.0);
                let (kx2, ky2) = if a == sx { (kx - 1, ky) } else { (kx, ky - 1) };
                stack.push((t, kx2, ky2, ret + r));
            }
        }
    }
    out
}

/// One point of the energy-link trade-off.
#[derive(Debug, Clone, Serialize)]
pub struct ParetoPoint {
    pub energy_weight: f64,
    pub path: PathOut,
}

#[derive(Debug, Clone, Serialize)]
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
    pub relay: Option<RelayOut>,
    pub pareto: Vec<ParetoPoint>,
    pub pareto_range: String,
    pub nonconvexity: Nonconvexity,
    pub claims: Vec<Claim>,
    /// Each claim decided on each part alone: `(part, [(claim id, verdict)])`.
    pub claims_by_part: Vec<(&'static str, Vec<(&'static str, Verdict)>)>,
    /// The window W of the final ratios, `rl.window`.
    pub window: usize,
    pub timing: Timing,
    /// The radio scene's DP and east-then-north trajectories (for its figures).
    #[serde(skip)]
    pub radio_trajectories: Option<(Trajectory, Trajectory)>,
    /// The relay study's figure data.
    #[serde(skip)]
    pub relay_map: Option<RelayMap>,
}

/// The spread of `world`'s metric and link reward over its states.
pub fn metric_spread(world: &World) -> MetricSpread {
    let range = |xs: &[f64]| {
        xs.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            })
    };
    let (lo, hi) = range(world.expected_metric());
    let (rlo, rhi) = range(world.expected_reward());
    MetricSpread {
        metric: world.metric_name(),
        unit: world.metric_unit(),
        metric_min: lo,
        metric_max: hi,
        metric_span: hi - lo,
        reward_min: rlo,
        reward_max: rhi,
        reward_span: rhi - rlo,
    }
}

/// The statistics of `method`'s runs at one point, a fold of their summaries, against
/// `optimum` (the variant's: a lower bound raised to the best any method found).
pub fn stats(optimum: &Optimum, method: MethodKind, runs: &[&RunSummary]) -> MethodStats {
    let col =
        |f: &dyn Fn(&RunSummary) -> f64| spread(&runs.iter().map(|r| f(r)).collect::<Vec<_>>());
    let shortest = runs.first().map_or(0, |r| r.shortest_steps);
    let gap = |r: &RunSummary| optimum.value - r.policy_expected_return;
    let rel = |r: &RunSummary| gap(r) / optimum.value.abs().max(1e-12);
    let when = |x: Option<usize>| match x {
        Some(e) => (true, e as f64),
        None => (false, f64::NAN),
    };
    MethodStats {
        method: method.name(),
        seeds: runs.len(),
        policy_expected_return: col(&|r| r.policy_expected_return),
        optimality_gap: col(&gap),
        relative_gap: col(&rel),
        objective_gamma: runs.first().map_or(1.0, |r| r.objective_gamma),
        objective_gap: spread(
            &runs
                .iter()
                .map(|r| {
                    if r.objective_gamma >= 1.0 {
                        gap(r)
                    } else {
                        r.objective_gap.unwrap_or(f64::NAN)
                    }
                })
                .collect::<Vec<_>>(),
        ),
        within_1pct: rate(runs.iter().map(|r| rel(r) <= TARGET_RELATIVE_GAP + 1e-12)),
        reached_goal: rate(runs.iter().map(|r| r.reached_goal)),
        shortest_path: rate(runs.iter().map(|r| r.shortest_path())),
        shortest_steps: shortest,
        trajectory_steps: split(
            runs.iter()
                .map(|r| (r.reached_goal, r.trajectory_steps as f64)),
        ),
        flight_time_s: split(runs.iter().map(|r| (r.reached_goal, r.flight_time_s))),
        flight_energy_j: split(runs.iter().map(|r| (r.reached_goal, r.flight_energy_j))),
        final_avg_reward: col(&|r| r.final_avg_reward),
        final_return: col(&|r| r.final_return),
        final_ratio: col(&|r| r.final_ratio),
        final_ratio_consistent: col(&|r| r.final_ratio_consistent),
        first_ratio_le_delta: split(runs.iter().map(|r| when(r.first_ratio_le_delta))),
        first_ratio_consistent_le_delta: split(
            runs.iter().map(|r| when(r.first_ratio_consistent_le_delta)),
        ),
        avg_reward_std_over_episodes: col(&|r| r.avg_reward_std),
        greedy_std_over_evaluations: col(&|r| r.greedy_std_over_evaluations),
        convergence_episode: split(runs.iter().map(|r| when(r.convergence_episode))),
        policy_time_s: col(&|r| r.policy_time_s),
        wall_time_s: col(&|r| r.wall_time_s),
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
                aru_experiment::link::serde_name(&c.grid.normalisation),
                aru_experiment::link::serde_name(&c.grid.reward_rule),
                c.grid.energy_weight,
                c.grid.landing_bonus
            ),
            "grid.reward_rule",
        ),
    ]
}

/// The non-convexity of the objective over the base scene.
pub struct Objective {
    /// The scene.
    pub scene: aru_uav::scene::Scene,
    /// The objective sampled over the area.
    pub sampled: aru_experiment::map::Sampled,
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

impl PartRun {
    /// The optimum at `variant`: the setup's, a lower bound raised to the best policy any
    /// method found.
    pub fn optimum(&self, variant: usize) -> Optimum {
        let runs: Vec<&RunSummary> = self
            .def
            .methods
            .iter()
            .flat_map(|&m| self.records_of(variant, m))
            .map(|r| &r.summary)
            .collect();
        best_known(self.setup(variant), runs)
    }

    /// The variant's results.
    pub fn variant(&self, variant: usize) -> VariantOut {
        let setup = self.setup(variant);
        let o = self.optimum(variant);
        VariantOut {
            label: self.def.labels[variant].clone(),
            reward_rule: setup.world.rule_name(),
            best_expected_return: o.value,
            optimum_kind: o.kind,
            optimum_method: o.method.clone(),
            baseline: setup.world.baseline().map(|(n, v)| (n.to_string(), v)),
            metric_spread: metric_spread(&setup.world),
            methods: self
                .def
                .methods
                .iter()
                .map(|&m| {
                    let rs: Vec<&RunSummary> = self
                        .records_of(variant, m)
                        .into_iter()
                        .map(|r| &r.summary)
                        .collect();
                    stats(&o, m, &rs)
                })
                .collect(),
        }
    }

    /// The part as a group of runs the claims are decided on.
    pub fn group(&self) -> Group<'_> {
        Group {
            name: self.def.name.to_string(),
            axes: &self.plan.expanded.axes,
            records: self.records.iter().collect(),
        }
    }
}

impl Study {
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
        let mut all = monotone_returns(&c.setup);
        all.sort_by(f64::total_cmp);
        let median = if all.is_empty() {
            f64::NAN
        } else if all.len() % 2 == 1 {
            all[all.len() / 2]
        } else {
            0.5 * (all[all.len() / 2 - 1] + all[all.len() / 2])
        };
        let beaten = all
            .iter()
            .filter(|&&r| r < opt.expected_return - 1e-9)
            .count();
        Ok(Some((
            RadioOut {
                description: "10 x 10 grid over the area, the bottom row of sub-regions in highrise-urban (radio.environment_map), the rest suburban; metric e2e-rate (min of access and fronthaul, orthogonal access), the linear reward over min-max, markov rule with energy weight 1, A = (0, 0), B = (9, 9), gamma = 1. Every shortest path costs the same energy, so the radio alone decides among them.".into(),
                shortest_flights: all.len(),
                median_shortest_return: median,
                beats_fraction: beaten as f64 / all.len().max(1) as f64,
                optimal: opt,
                shortest: short,
                cells_differing: differing,
                metric_spread: metric_spread(&c.setup.world),
            },
            t_opt,
            t_short,
        )))
    }

    /// The relay study (see [`RelayOut`]), with its figure's data.
    pub fn relay(&self) -> Result<Option<(RelayOut, RelayMap)>, ExperimentError> {
        let [limited, free] = &self.relay[..] else {
            return Ok(None);
        };
        let (opt, t_opt) = walk(
            &limited.setup,
            "optimal (DP), limited fronthaul",
            &dp_actions(&limited.setup)?,
        );
        let (unc, t_unc) = walk(
            &limited.setup,
            "optimal with a never-binding fronthaul, flown with the limited one",
            &dp_actions(&free.setup)?,
        );
        let scene = limited.setup.world.scene();
        let altitude_m = limited.setup.world.centre_m(0)[2];
        let res_m = (scene.layout.x_m.min(scene.layout.y_m) / 80.0).max(1.0);
        // The fronthaul rate minus the access rate at every map point (below 0: it binds).
        let margin_of = |scene: &aru_uav::scene::Scene| {
            let sinr = sample(scene, Metric::Sinr, altitude_m, res_m);
            let fronthaul = sample(scene, Metric::FronthaulRate, altitude_m, res_m);
            let m: Vec<f64> = sinr
                .values
                .iter()
                .zip(&fronthaul.values)
                .map(|(&s, &f)| f - aru_radio::shannon_rate_bps_hz(aru_radio::db_to_linear(s)))
                .collect();
            (sinr.xs, sinr.ys, m)
        };
        let binding =
            |m: &[f64]| m.iter().filter(|&&x| x < 0.0).count() as f64 / m.len().max(1) as f64;
        let (xs, ys, margin) = margin_of(scene);
        let binding_fraction = binding(&margin);
        let free_binding_fraction = binding(&margin_of(free.setup.world.scene()).2);
        let towers = &scene.layout.towers_m;
        let path_stats = |t: &Trajectory| {
            let pts = &t.points_m[1..];
            let d = pts
                .iter()
                .map(|p| {
                    towers
                        .iter()
                        .map(|q| (p[0] - q[0]).hypot(p[1] - q[1]))
                        .fold(f64::INFINITY, f64::min)
                })
                .sum::<f64>()
                / pts.len().max(1) as f64;
            let binding = pts
                .iter()
                .filter(|&&p| {
                    let m = scene.metrics(p);
                    m.fronthaul_rate_bps_hz < m.access_rate_bps_hz
                })
                .count();
            (d, binding)
        };
        let (d_opt, b_opt) = path_stats(&t_opt);
        let (d_unc, b_unc) = path_stats(&t_unc);
        let differing = opt.cells.iter().filter(|x| !unc.cells.contains(x)).count();
        let tx = |c: &DpCase| c.setup.world.scene().uav_tx_power_dbm();
        Ok(Some((
            RelayOut {
                description: format!(
                    "The scene where the radio decides (10 x 10, bottom row highrise-urban, A = (0, 0), B = (9, 9), e2e-rate, linear reward, gamma = 1) with the UAV's fronthaul transmit power at {} dBm, where the relay's min(access, fronthaul) is the fronthaul over part of the area, against {} dBm, where the fronthaul never binds. The fronthaul is the scalar link to the tower with the array's gain (radio.fronthaul_model = scalar); the access links are orthogonal.",
                    tx(limited),
                    tx(free)
                ),
                limited_tx_dbm: tx(limited),
                free_tx_dbm: tx(free),
                altitude_m,
                map_points: margin.len(),
                binding_fraction,
                free_binding_fraction,
                cells_differing: differing,
                mean_tower_distance_m: (d_opt, d_unc),
                binding_cells: (b_opt, b_unc),
                optimal: opt,
                unconstrained: unc,
            },
            RelayMap {
                margin: aru_experiment::map::Sampled {
                    xs,
                    ys,
                    values: margin,
                },
                optimal: t_opt,
                unconstrained: t_unc,
            },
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
        if let Some(s) = p.plan.setups().first() {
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

    /// The tables, the targets and, decided on them, the claims.
    pub fn analyse(&self, objective: &Objective) -> Result<Results, ExperimentError> {
        let nonconvexity = objective.nonconvexity.clone();
        let base = self.base.spec();
        let delta = base.rl.delta;
        let parts: Vec<PartOut> = self
            .parts
            .iter()
            .map(|p| PartOut {
                name: p.def.name,
                settings: p.def.settings,
                what: p.def.what,
                variants: (0..p.variants()).map(|v| p.variant(v)).collect(),
            })
            .collect();
        let gamma_selection = self
            .part("gamma")
            .and_then(|p| gamma_table(&p.group(), delta))
            .unwrap_or(GammaTable {
                methods: Vec::new(),
                delta,
                rows: Vec::new(),
                selected: Vec::new(),
                selected_consistent: Vec::new(),
            });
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
        let radio_trajectories = radio.as_ref().map(|(_, a, b)| (a.clone(), b.clone()));
        let pareto = self.pareto()?;
        let (relay, relay_map) = self.relay()?.unzip();
        let literal = parts
            .iter()
            .find(|p| p.name == "literal")
            .and_then(|p| p.variants.first())
            .map(|v| {
                let m = &v.metric_spread;
                (m.reward_min, m.reward_max, m.metric_span, m.unit)
            });
        let cx = Context {
            delta,
            radio: radio.as_ref().map(|(r, _, _)| RadioEvidence {
                optimal: (
                    r.optimal.steps,
                    r.optimal.expected_return,
                    r.optimal.link_reward,
                ),
                shortest: (
                    r.shortest.steps,
                    r.shortest.expected_return,
                    r.shortest.link_reward,
                ),
                cells_differing: r.cells_differing,
                median_shortest: r.median_shortest_return,
                shortest_flights: r.shortest_flights,
                beats_fraction: r.beats_fraction,
            }),
            literal,
        };
        let scope = |id: &str| -> Vec<Group<'_>> {
            let names = STUDY_SCOPE
                .iter()
                .find(|(c, _)| *c == id)
                .map_or(&[][..], |(_, p)| *p);
            names
                .iter()
                .filter_map(|n| self.part(n))
                .map(|p| p.group())
                .collect()
        };
        let claims = decide(scope, &cx);
        let alone = Context {
            delta,
            ..Context::default()
        };
        let claims_by_part = self
            .parts
            .iter()
            .map(|p| {
                let g = [p.group()];
                (
                    p.def.name,
                    claims
                        .iter()
                        .map(|c| (c.id, decide_one(c.id, &g, &alone).verdict))
                        .collect(),
                )
            })
            .collect();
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
            relay,
            pareto,
            pareto_range: format!(
                "energy weights {PARETO_WEIGHTS:?}: every one is above {:.3}, the weight below which hovering over the best cell (linear reward of the end-to-end rate, at most grid.link_weight = {} per step; a hover costs 0.945 of a move) would pay more than landing, so every point lands; landing bonus 0",
                base.grid.link_weight / 0.945,
                base.grid.link_weight
            ),
            nonconvexity,
            claims,
            claims_by_part,
            window: base.rl.window,
            timing: Timing {
                total_s: self.started.elapsed().as_secs_f64(),
                runs,
                threads: rayon::current_num_threads(),
            },
            radio_trajectories,
            relay_map,
        })
    }
}
