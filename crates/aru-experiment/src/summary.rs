//! One run's numbers, computed once: [`RunSummary`] is what `aru train`'s `summary.json` lists
//! per run, what a sweep record holds, what the study folds into its per-method statistics
//! and what the Python `aru.train` returns. [`TrainSummary`] is `aru train`'s `summary.json`.

use crate::run::RunOutput;
use crate::setup::Setup;
use crate::stats::{Spread, convergence, spread, tail_mean};
use aru_config::Valid;
use aru_rl::EpisodeRecord;
use aru_rl::learn::final_ratio;
use aru_uav::scenario::{Optimum, OptimumKind, Scenario};
use serde::{Deserialize, Serialize};

/// The numbers of one run of one method with one seed (docs/model.md §8): the behaviour over
/// the last `rl.window` episodes, the greedy flight from A, the exact expected return of the
/// learned policy and its gap to the optimum, the convergence of the greedy evaluations, and
/// the wall-clock times (the only fields that differ between two runs of the same seed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// The run's seed.
    pub seed: u64,
    /// Environment steps of learning (for `mdp`: of the flown episodes).
    pub steps_total: u64,
    /// Wall-clock time of the training, s (not reproducible).
    pub wall_time_s: f64,
    /// Mean average reward per episode over the last `rl.window` episodes (behaviour policy).
    pub final_avg_reward: f64,
    /// Mean return over the last `rl.window` episodes (behaviour policy).
    pub final_return: f64,
    /// Eq. 9's ratio as printed (Q0 against the undiscounted AR), mean over the last window.
    pub final_ratio: f64,
    /// Return of the greedy flight from A (evaluation stream).
    pub trajectory_return: f64,
    /// Steps of the greedy flight.
    pub trajectory_steps: usize,
    /// The greedy flight ended in B.
    pub reached_goal: bool,
    /// Length of the greedy flight along the cell centres, m.
    pub flight_length_m: f64,
    /// Its time, s.
    pub flight_time_s: f64,
    /// Its propulsion energy, J.
    pub flight_energy_j: f64,
    /// The exact expected undiscounted return of the policy from A within the step limit.
    pub policy_expected_return: f64,
    /// `optimum - policy_expected_return`.
    pub optimality_gap: f64,
    /// Eq. 9's ratio in the consistent form (AR of discounted returns), last window.
    pub final_ratio_consistent: f64,
    /// Time until the policy existed, s (for `mdp`: building the known model and value
    /// iteration; not
    /// reproducible).
    pub policy_time_s: f64,
    /// The first greedy evaluation from which the greedy policy's expected return stays
    /// within 1% of the exact optimum (of its own final value if there is none); null if it
    /// never does or no evaluation ran (`rl.eval_every = 0`).
    pub convergence_episode: Option<usize>,
    /// The greedy evaluation at the end of learning (null if none ran).
    pub final_greedy_mean_return: Option<f64>,
    /// The optimum the gap is measured against.
    pub optimum: f64,
    /// Whether it is exact, a lower bound or unknown.
    pub optimum_kind: OptimumKind,
    /// `optimality_gap / |optimum|`.
    pub relative_gap: f64,
    /// Steps of a shortest path from A to B.
    pub shortest_steps: usize,
    /// First episode whose ratio as printed is at most `rl.delta`.
    pub first_ratio_le_delta: Option<usize>,
    /// First episode whose consistent ratio is at most `rl.delta`.
    pub first_ratio_consistent_le_delta: Option<usize>,
    /// Standard deviation over the episodes of the behaviour policy's average reward.
    pub avg_reward_std: f64,
    /// Standard deviation of the greedy policy's expected return over the evaluations of the
    /// second half of the run (0 with none).
    pub greedy_std_over_evaluations: f64,
    /// Per-episode records kept (every episode up to 10^6; thinned beyond).
    pub episodes_recorded: usize,
    /// The discount factor of the objective the method optimised (`rl.gamma`).
    #[serde(default = "one")]
    pub objective_gamma: f64,
    /// Where `rl.gamma` < 1: the optimum of that objective, the best expected discounted
    /// return from A (null at gamma = 1, where the objective is the undiscounted `optimum`).
    #[serde(default)]
    pub discounted_optimum: Option<f64>,
    /// The policy's expected discounted return at `rl.gamma` (with `discounted_optimum`).
    #[serde(default)]
    pub policy_discounted_return: Option<f64>,
    /// The gap against the objective the method optimised: `discounted_optimum -
    /// policy_discounted_return` where gamma < 1, else `optimality_gap`.
    #[serde(default)]
    pub objective_gap: Option<f64>,
    /// `objective_gap` over the magnitude of that objective's optimum.
    #[serde(default)]
    pub objective_relative_gap: Option<f64>,
}

fn one() -> f64 {
    1.0
}

/// The population standard deviation (0 for no value).
fn std_dev(xs: impl Iterator<Item = f64> + Clone) -> f64 {
    let n = xs.clone().count().max(1) as f64;
    let m = xs.clone().sum::<f64>() / n;
    (xs.map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt()
}

fn first(
    records: &[EpisodeRecord],
    delta: f64,
    f: impl Fn(&EpisodeRecord) -> f64,
) -> Option<usize> {
    records.iter().find(|e| f(e) <= delta).map(|e| e.episode)
}

impl RunSummary {
    /// The summary of `out`, a run on `setup`, against the setup's optimum.
    pub fn of(setup: &Setup, out: &RunOutput) -> RunSummary {
        let w = setup.learn.window;
        let e = &out.episodes;
        let o = &setup.optimum;
        let curve: Vec<(usize, f64)> = out
            .eval_curve
            .iter()
            .map(|p| (p.episode, p.expected_return))
            .collect();
        let h = out.eval_curve.len() / 2;
        let gap = o.value - out.policy_expected_return;
        let t = &out.trajectory;
        let (objective_gap, objective_relative_gap) =
            match (setup.discounted_optimum, out.policy_discounted_return) {
                (Some(d), Some(p)) => (Some(d - p), Some((d - p) / d.abs().max(1e-12))),
                (Some(_), None) | (None, Some(_)) => (None, None),
                (None, None) if setup.learn.gamma < 1.0 => (None, None),
                (None, None) => (Some(gap), Some(gap / o.value.abs().max(1e-12))),
            };
        RunSummary {
            seed: out.seed,
            steps_total: out.steps_total,
            wall_time_s: out.wall_s,
            final_avg_reward: tail_mean(e, w, |r| r.avg_reward),
            final_return: tail_mean(e, w, |r| r.return_),
            final_ratio: final_ratio(e, w),
            trajectory_return: t.return_,
            trajectory_steps: t.steps,
            reached_goal: t.reached_goal,
            flight_length_m: t.flight.length_m,
            flight_time_s: t.flight.time_s,
            flight_energy_j: t.flight.energy_j,
            policy_expected_return: out.policy_expected_return,
            optimality_gap: gap,
            final_ratio_consistent: tail_mean(e, w, |r| r.ratio_consistent),
            policy_time_s: out.policy_time_s,
            convergence_episode: convergence(
                &curve,
                (o.kind == OptimumKind::Exact).then_some(o.value),
            ),
            final_greedy_mean_return: out.eval_curve.last().map(|p| p.mean_return),
            optimum: o.value,
            optimum_kind: o.kind,
            relative_gap: gap / o.value.abs().max(1e-12),
            shortest_steps: Scenario::shortest_steps(&setup.world),
            first_ratio_le_delta: first(e, setup.delta, |r| r.ratio),
            first_ratio_consistent_le_delta: first(e, setup.delta, |r| r.ratio_consistent),
            avg_reward_std: std_dev(e.iter().map(|r| r.avg_reward)),
            greedy_std_over_evaluations: std_dev(
                out.eval_curve[h..].iter().map(|p| p.expected_return),
            ),
            episodes_recorded: e.len(),
            objective_gamma: setup.learn.gamma,
            discounted_optimum: setup.discounted_optimum,
            policy_discounted_return: out.policy_discounted_return,
            objective_gap,
            objective_relative_gap,
        }
    }

    /// The same measured against `optimum` (a lower bound raised to the best policy found:
    /// the gaps change, the convergence does not, since a lower bound is no target).
    pub fn against(&self, optimum: &Optimum) -> RunSummary {
        let gap = optimum.value - self.policy_expected_return;
        let undiscounted = self.objective_gamma >= 1.0;
        RunSummary {
            optimum: optimum.value,
            optimum_kind: optimum.kind,
            optimality_gap: gap,
            relative_gap: gap / optimum.value.abs().max(1e-12),
            objective_gap: if undiscounted {
                Some(gap)
            } else {
                self.objective_gap
            },
            objective_relative_gap: if undiscounted {
                Some(gap / optimum.value.abs().max(1e-12))
            } else {
                self.objective_relative_gap
            },
            ..self.clone()
        }
    }

    /// The greedy flight reached B in the fewest steps.
    pub fn shortest_path(&self) -> bool {
        self.reached_goal && self.trajectory_steps == self.shortest_steps
    }
}

/// The setup's optimum, where it is a lower bound raised to the best policy any of `runs`
/// found (the optimum is at least each of them); an exact optimum is returned as it is.
pub fn best_known<'a>(setup: &Setup, runs: impl IntoIterator<Item = &'a RunSummary>) -> Optimum {
    let mut o = setup.optimum.clone();
    if o.kind == OptimumKind::LowerBound {
        for r in runs {
            if r.policy_expected_return > o.value {
                o.value = r.policy_expected_return;
                o.method =
                    "best policy found by the methods (more than 16 states: no exact optimum)"
                        .into();
            }
        }
    }
    o
}

/// The summaries of runs of one setup, against the best known optimum of all of them.
pub fn summaries(setup: &Setup, runs: &[RunOutput]) -> (Optimum, Vec<RunSummary>) {
    let own: Vec<RunSummary> = runs.iter().map(|r| RunSummary::of(setup, r)).collect();
    let optimum = best_known(setup, &own);
    let raised = own.iter().map(|s| s.against(&optimum)).collect();
    (optimum, raised)
}

/// `aru train`'s `summary.json`: the first run's flight and numbers, the optimum, every run's
/// [`RunSummary`] and, over several runs, their spreads.
#[derive(Debug, Serialize)]
pub struct TrainSummary {
    scenario: &'static str,
    algo: &'static str,
    episodes: usize,
    seed: u64,
    seeds: usize,
    steps_total: u64,
    /// Environment steps per second of learning (over `learning_time_s`).
    steps_per_second: f64,
    /// Time spent learning, summed over runs, s.
    learning_time_s: f64,
    /// `episodes.csv` and the learning curve hold every k-th episode (and the last
    /// `rl.window`) when a run has more than 10^6 episodes; 1 otherwise.
    episode_records_every: usize,
    /// The whole command, from the checked configuration to the results (before the files), s.
    wall_time_s: f64,
    final_avg_reward: f64,
    final_ratio: f64,
    trajectory: Vec<[f64; 3]>,
    trajectory_return: f64,
    trajectory_steps: usize,
    shortest_steps: usize,
    reached_goal: bool,
    flight_length_m: f64,
    flight_time_s: f64,
    flight_energy_j: f64,
    reward_rule: &'static str,
    best_expected_return: f64,
    optimum_kind: OptimumKind,
    optimum_method: String,
    policy_expected_return: f64,
    optimality_gap: f64,
    /// What `optimality_gap` is measured against: `exact optimum` or `lower bound`.
    gap_against: &'static str,
    runs: Vec<RunSummary>,
    across_runs: Option<Across>,
}

/// Spreads over the runs of `aru train --seeds K`.
#[derive(Debug, Serialize)]
struct Across {
    final_avg_reward: Spread,
    final_ratio: Spread,
    trajectory_return: Spread,
    optimality_gap: Spread,
    reached_goal_fraction: f64,
}

impl TrainSummary {
    /// The summary of `runs` (at least one) of `valid`'s method on `setup`; `wall_time_s` is
    /// the whole command's time so far.
    pub fn new(valid: &Valid, setup: &Setup, runs: &[RunOutput], wall_time_s: f64) -> Self {
        let rl = &valid.spec().rl;
        let (optimum, per_run) = summaries(setup, runs);
        let steps_total: u64 = runs.iter().map(|r| r.steps_total).sum();
        // Learning time (all runs, summed) for the rate; the whole command's time for
        // wall_time_s.
        let wall: f64 = runs.iter().map(|r| r.wall_s).sum();
        let col = |f: &dyn Fn(&RunSummary) -> f64| per_run.iter().map(f).collect::<Vec<f64>>();
        let across = (runs.len() > 1).then(|| Across {
            final_avg_reward: spread(&col(&|r| r.final_avg_reward)),
            final_ratio: spread(&col(&|r| r.final_ratio)),
            trajectory_return: spread(&col(&|r| r.trajectory_return)),
            optimality_gap: spread(&col(&|r| r.optimality_gap)),
            reached_goal_fraction: per_run.iter().filter(|r| r.reached_goal).count() as f64
                / per_run.len() as f64,
        });
        let f = &per_run[0];
        TrainSummary {
            scenario: rl.scenario.name(),
            algo: rl.algo.name(),
            episodes: rl.episodes,
            seed: rl.seed,
            seeds: rl.seeds,
            steps_total,
            steps_per_second: if wall > 0.0 {
                steps_total as f64 / wall
            } else {
                0.0
            },
            learning_time_s: wall,
            episode_records_every: crate::method::record_every(rl.episodes),
            wall_time_s,
            final_avg_reward: f.final_avg_reward,
            final_ratio: f.final_ratio,
            trajectory: runs[0].trajectory.points_m.clone(),
            trajectory_return: f.trajectory_return,
            trajectory_steps: f.trajectory_steps,
            shortest_steps: f.shortest_steps,
            reached_goal: f.reached_goal,
            flight_length_m: f.flight_length_m,
            flight_time_s: f.flight_time_s,
            flight_energy_j: f.flight_energy_j,
            reward_rule: setup.world.rule_name(),
            best_expected_return: optimum.value,
            optimum_kind: optimum.kind,
            optimum_method: optimum.method.clone(),
            policy_expected_return: f.policy_expected_return,
            optimality_gap: f.optimality_gap,
            gap_against: match optimum.kind {
                OptimumKind::Exact => "exact optimum",
                OptimumKind::LowerBound => "lower bound",
                OptimumKind::Unknown => "nothing (no optimum computed)",
            },
            runs: per_run,
            across_runs: across,
        }
    }
}
