//! `aru eval`: a saved policy flown again, on its training configuration (or one the user
//! changed on purpose), on the evaluation stream of a seed.

use crate::error::ExperimentError;
use crate::policy::PolicyFile;
use crate::rng::{Stream, stream_rng};
use crate::run::{fly, policy_expected_return};
use crate::setup::Setup;
use crate::stats::Moments;
use aru_rl::Env;
use aru_uav::scenario::OptimumKind;
use serde::Serialize;

/// What `aru eval` prints.
#[derive(Debug, Serialize)]
pub struct EvalSummary {
    scenario: &'static str,
    algo: &'static str,
    episodes: u64,
    seed: u64,
    trajectory: Vec<[f64; 3]>,
    trajectory_return: f64,
    trajectory_steps: usize,
    reached_goal: bool,
    flight_length_m: f64,
    flight_time_s: f64,
    flight_energy_j: f64,
    mean_return: f64,
    /// Student-t 95% half-width of `mean_return` (null for one flight).
    mean_return_ci95: Option<f64>,
    goal_fraction: f64,
    /// The exact expected return of this policy from A within the step limit.
    policy_expected_return: f64,
    /// The optimum of the same environment, and whether it is exact or a lower bound.
    best_expected_return: f64,
    optimum_kind: OptimumKind,
    optimum_method: String,
}

/// Flies the policy of `saved` `episodes` (>= 1) times on `setup` (the scenario it names),
/// drawing from the evaluation stream of `seed`; the first flight is the trajectory.
pub fn fly_saved(
    setup: &Setup,
    saved: &PolicyFile,
    episodes: u64,
    seed: u64,
) -> Result<EvalSummary, ExperimentError> {
    let policy = saved.policy.clone().into_policy();
    let (ns, na) = (setup.world.num_states(), setup.world.num_actions());
    if policy.num_states() != ns || policy.num_actions() != na {
        return Err(ExperimentError::Policy(format!(
            "the table is {} x {} but the saved configuration's {} scenario has {ns} states x {na} actions",
            policy.num_states(),
            policy.num_actions(),
            saved.scenario.name()
        )));
    }
    let mut rng = stream_rng(seed, Stream::Evaluation);
    let mut world = setup.world.clone();
    let mut first = None;
    let mut returns = Moments::default();
    let mut goals = 0u64;
    for _ in 0..episodes.max(1) {
        let t = fly(setup, &mut world, policy.as_ref(), &mut rng);
        returns.add(t.return_);
        goals += u64::from(t.reached_goal);
        if first.is_none() {
            first = Some(t);
        }
    }
    let Some(t) = first else {
        return Err(ExperimentError::Policy("no flight".into()));
    };
    Ok(EvalSummary {
        scenario: saved.scenario.name(),
        algo: saved.algo.name(),
        episodes,
        seed,
        trajectory: t.points_m.clone(),
        trajectory_return: t.return_,
        trajectory_steps: t.steps,
        reached_goal: t.reached_goal,
        flight_length_m: t.flight.length_m,
        flight_time_s: t.flight.time_s,
        flight_energy_j: t.flight.energy_j,
        mean_return: returns.mean(),
        mean_return_ci95: returns.ci95(),
        goal_fraction: goals as f64 / returns.n() as f64,
        policy_expected_return: policy_expected_return(setup, policy.as_ref()),
        best_expected_return: setup.optimum.value,
        optimum_kind: setup.optimum.kind,
        optimum_method: setup.optimum.method.clone(),
    })
}
