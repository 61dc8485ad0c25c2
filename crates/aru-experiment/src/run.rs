//! Runs: on a [`Setup`] (everything a run needs that does not depend on its seed),
//! [`run_one`] trains one method with one seed, on separate random streams for learning and
//! for the greedy evaluation flight, flies the policy and computes its optimality gap;
//! [`run_seeds`] does that for many seeds in parallel, each run on its own streams, so results
//! do not depend on the thread count.

use crate::error::ExperimentError;
use crate::method::Method;
use crate::policy::Policy;
use crate::rng::{ExpRng, Stream, stream_rng};
use crate::setup::Setup;
use crate::world::World;
use aru_rl::Env;
use aru_rl::learn::EpisodeRecord;
use aru_uav::energy::Flight;
use aru_uav::scenario::Scenario;
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// The greedy trajectory of a policy flown once in the true environment.
#[derive(Debug, Clone, Serialize)]
pub struct Trajectory {
    /// Visited states, A first.
    pub states: Vec<usize>,
    /// Cell centres of the visited states, `[x_m, y_m, h_m]`.
    pub points_m: Vec<[f64; 3]>,
    /// Undiscounted return of the flight.
    pub return_: f64,
    /// Ended in B.
    pub reached_goal: bool,
    /// Steps taken.
    pub steps: usize,
    /// Length, time and energy along the cell centres.
    pub flight: Flight,
}

/// One greedy evaluation during learning (docs/model.md §8).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EvalPoint {
    /// Episodes of learning done.
    pub episode: usize,
    /// Mean undiscounted return of `rl.eval_episodes` greedy flights (own random stream).
    pub mean_return: f64,
    /// Fraction of those flights that reached B.
    pub reached: f64,
    /// The exact expected return of the greedy policy then (the scenario's policy return).
    pub expected_return: f64,
}

/// One run of one method with one seed.
#[derive(Debug)]
pub struct RunOutput {
    /// The run's seed.
    pub seed: u64,
    /// Per-episode records.
    pub episodes: Vec<EpisodeRecord>,
    /// The learned (or DP) policy.
    pub policy: Box<dyn Policy>,
    /// Environment steps in learning (for `mdp`: in the flown episodes).
    pub steps_total: u64,
    /// Wall-clock time of the training, s (for `mdp`: with its recorded flights).
    pub wall_s: f64,
    /// Wall-clock time until the policy existed, s (for `mdp`: the known model and value iteration).
    pub policy_time_s: f64,
    /// The greedy evaluations during learning, every `rl.eval_every` episodes.
    pub eval_curve: Vec<EvalPoint>,
    /// The greedy trajectory from A.
    pub trajectory: Trajectory,
    /// The exact expected undiscounted return of the policy in the environment, within the
    /// step limit.
    pub policy_expected_return: f64,
    /// `optimum - policy_expected_return` (against a lower bound when the optimum is one).
    pub optimality_gap: f64,
    /// The policy's expected discounted return from A on the known model at `rl.gamma`, where
    /// the setup has a [`Setup::discounted_optimum`].
    pub policy_discounted_return: Option<f64>,
}

/// Flies `policy` once from A, drawing from `rng`.
pub fn fly(setup: &Setup, world: &mut World, policy: &dyn Policy, rng: &mut ExpRng) -> Trajectory {
    let max_steps = Scenario::max_steps(world);
    let mut s = world.reset(rng);
    let mut states = vec![s];
    let mut return_ = 0.0;
    for _ in 0..max_steps {
        let st = world.step(policy.action(s), rng);
        return_ += st.reward;
        states.push(st.next_state);
        s = st.next_state;
        if st.terminated || st.truncated {
            break;
        }
    }
    let points_m: Vec<[f64; 3]> = states.iter().map(|&s| world.centre_m(s)).collect();
    let reached_goal = states.last().is_some_and(|&s| world.is_goal(s));
    let flight = setup
        .power
        .flight(&points_m, setup.speed_mps, world.step_time_s());
    Trajectory {
        return_,
        steps: states.len().saturating_sub(1),
        states,
        points_m,
        reached_goal,
        flight,
    }
}

/// The exact expected undiscounted return of `policy` from A within the step limit, in the
/// environment the learners train in (the scenario's own policy return: the known model
/// where it is exact, the walk over visited sets under the paper rule).
pub fn policy_expected_return(setup: &Setup, policy: &dyn Policy) -> f64 {
    let actions: Vec<usize> = (0..setup.known.num_states())
        .map(|s| policy.action(s))
        .collect();
    setup.world.policy_return(&setup.known, &actions)
}

/// Flies `policy` `setup.eval_episodes` times on `rng` and computes its exact expected return.
pub fn evaluate(
    setup: &Setup,
    world: &mut World,
    policy: &dyn Policy,
    rng: &mut ExpRng,
    episode: usize,
) -> EvalPoint {
    let n = setup.eval_episodes.max(1);
    let (mut sum, mut reached) = (0.0, 0usize);
    for _ in 0..n {
        let t = fly(setup, world, policy, rng);
        sum += t.return_;
        reached += t.reached_goal as usize;
    }
    EvalPoint {
        episode,
        mean_return: sum / n as f64,
        reached: reached as f64 / n as f64,
        expected_return: policy_expected_return(setup, policy),
    }
}

/// Trains `method` once with `seed` (learning on the seed's learning stream, greedy
/// evaluations every `rl.eval_every` episodes on its checkpoint stream), then flies the
/// policy once on the seed's evaluation stream; `tick` is called after every episode.
pub fn run_one(
    setup: &Setup,
    method: &dyn Method,
    seed: u64,
    tick: &(dyn Fn() + Sync),
) -> Result<RunOutput, ExperimentError> {
    let mut rng = stream_rng(seed, Stream::Learning);
    let mut world = setup.world.clone();
    let mut eval_world = setup.world.clone();
    let mut eval_rng = stream_rng(seed, Stream::Checkpoint);
    let mut eval_curve = Vec::new();
    let mut checkpoint = |episode: usize, p: &dyn Policy| {
        eval_curve.push(evaluate(setup, &mut eval_world, p, &mut eval_rng, episode));
    };
    let t0 = Instant::now();
    let trained = method.train(setup, &mut world, &mut rng, tick, &mut checkpoint)?;
    let wall_s = t0.elapsed().as_secs_f64();
    let trajectory = fly(
        setup,
        &mut world,
        trained.policy.as_ref(),
        &mut stream_rng(seed, Stream::Evaluation),
    );
    let policy_expected_return = policy_expected_return(setup, trained.policy.as_ref());
    let policy_discounted_return = policy_discounted_return(setup, trained.policy.as_ref());
    Ok(RunOutput {
        seed,
        episodes: trained.episodes,
        policy: trained.policy,
        steps_total: trained.steps_total,
        wall_s,
        policy_time_s: trained.policy_time_s,
        eval_curve,
        trajectory,
        policy_expected_return,
        optimality_gap: setup.optimum.value - policy_expected_return,
        policy_discounted_return,
    })
}

/// The expected discounted return of `policy` from A on the known model at `rl.gamma`, where
/// the setup has a discounted optimum (gamma < 1, an exact known model).
pub fn policy_discounted_return(setup: &Setup, policy: &dyn Policy) -> Option<f64> {
    setup.discounted_optimum?;
    let actions: Vec<usize> = (0..setup.known.num_states())
        .map(|s| policy.action(s))
        .collect();
    let o = aru_rl::dp::DpOptions::new(setup.learn.gamma);
    aru_rl::dp::evaluate_policy(&setup.known, &actions, &o)
        .ok()
        .map(|v| aru_rl::dp::start_value(&setup.known, &v))
}

/// Runs `method` for every seed in parallel; results in seed order.
pub fn run_seeds(
    setup: &Setup,
    method: &dyn Method,
    seeds: &[u64],
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<RunOutput>, ExperimentError> {
    seeds
        .par_iter()
        .map(|&s| run_one(setup, method, s, tick))
        .collect()
}
