//! Methods: what turns a scenario into a [`Policy`]. The tabular learners of `aru-rl` and
//! dynamic programming on the scenario's known model implement [`Method`]; a method that is
//! not a Q table (a DQN, say) is one more implementation and one [`MethodKind`] variant,
//! without touching the runner.

use crate::error::ExperimentError;
use crate::policy::Policy;
use crate::rng::ExpRng;
use crate::run::Setup;
use crate::spec::MethodKind;
use crate::world::World;
use aru_rl::dp::{DpOptions, value_iteration};
use aru_rl::learn::{EpisodeRecord, LearnConfig, learn, q0_ratio};
use aru_rl::{Algorithm, Env};
use aru_uav::scenario::Scenario;
use std::ops::ControlFlow;

/// What training produced.
#[derive(Debug)]
pub struct Trained {
    /// The learned policy.
    pub policy: Box<dyn Policy>,
    /// One record per episode the method ran.
    pub episodes: Vec<EpisodeRecord>,
    /// Environment steps taken.
    pub steps_total: u64,
}

/// A method that trains on a scenario.
pub trait Method: Send + Sync {
    /// The method's name, as typed in `rl.algo`.
    fn name(&self) -> &'static str;
    /// Trains on `world` (a fresh clone of the setup's environment) with `setup.learn`'s
    /// episodes and parameters, drawing from `rng`; `tick` is called after every episode.
    fn train(
        &self,
        setup: &Setup,
        world: &mut World,
        rng: &mut ExpRng,
        tick: &(dyn Fn() + Sync),
    ) -> Result<Trained, ExperimentError>;
}

/// The method of a kind.
pub fn method(kind: MethodKind) -> Box<dyn Method> {
    match kind.algorithm() {
        Some(a) => Box::new(Tabular(a)),
        None => Box::new(DynamicProgramming),
    }
}

/// A tabular learner of `aru-rl`.
#[derive(Debug, Clone, Copy)]
pub struct Tabular(pub Algorithm);

impl Method for Tabular {
    fn name(&self) -> &'static str {
        self.0.name()
    }

    fn train(
        &self,
        setup: &Setup,
        world: &mut World,
        rng: &mut ExpRng,
        tick: &(dyn Fn() + Sync),
    ) -> Result<Trained, ExperimentError> {
        let cfg = LearnConfig {
            algorithm: self.0,
            ..setup.learn
        };
        let out = learn(world, &cfg, rng, |_| {
            tick();
            ControlFlow::Continue(())
        })
        .map_err(ExperimentError::Learn)?;
        Ok(Trained {
            policy: Box::new(out.q),
            episodes: out.episodes,
            steps_total: out.steps_total,
        })
    }
}

/// Value iteration on the scenario's known model (discount `rl.gamma`); the greedy policy is
/// then flown `rl.episodes` times in the true environment, recorded like a learner's
/// episodes (Q0 is then constant).
#[derive(Debug, Clone, Copy)]
pub struct DynamicProgramming;

impl Method for DynamicProgramming {
    fn name(&self) -> &'static str {
        "mdp"
    }

    fn train(
        &self,
        setup: &Setup,
        world: &mut World,
        rng: &mut ExpRng,
        tick: &(dyn Fn() + Sync),
    ) -> Result<Trained, ExperimentError> {
        let sol = value_iteration(&setup.known, &DpOptions::new(setup.learn.gamma))
            .map_err(ExperimentError::Dp)?;
        let (episodes, steps_total) = fly_episodes(setup, world, &sol.q, rng, tick);
        Ok(Trained {
            policy: Box::new(sol.q),
            episodes,
            steps_total,
        })
    }
}

/// Flies a fixed policy for `setup.learn.episodes` episodes, recording the same per-episode
/// metrics as the learners.
pub fn fly_episodes(
    setup: &Setup,
    world: &mut World,
    policy: &dyn Policy,
    rng: &mut ExpRng,
    tick: &(dyn Fn() + Sync),
) -> (Vec<EpisodeRecord>, u64) {
    let n = setup.learn.episodes;
    let w = setup.learn.window;
    let max_steps = Scenario::max_steps(world);
    let mut records = Vec::with_capacity(n);
    let mut window = vec![0.0f64; w];
    let mut window_disc = vec![0.0f64; w];
    let mut sum = 0.0;
    let mut sum_disc = 0.0;
    let gamma = setup.learn.gamma;
    let mut steps_total = 0u64;
    for episode in 0..n {
        let start_state = world.reset(rng);
        let q0 = policy.value(start_state);
        let mut s = start_state;
        let mut g = 0.0;
        let mut gd = 0.0;
        let mut disc = 1.0;
        let mut steps = 0;
        let mut terminated = false;
        let mut truncated = false;
        while steps < max_steps {
            let st = world.step(policy.action(s), rng);
            g += st.reward;
            gd += disc * st.reward;
            disc *= gamma;
            steps += 1;
            s = st.next_state;
            if st.terminated {
                terminated = true;
                break;
            }
            if st.truncated {
                truncated = true;
                break;
            }
        }
        if !terminated && steps >= max_steps {
            truncated = true;
        }
        steps_total += steps as u64;
        let slot = episode % w;
        sum += g - window[slot];
        window[slot] = g;
        sum_disc += gd - window_disc[slot];
        window_disc[slot] = gd;
        let running_ar = sum / (episode + 1).min(w) as f64;
        let running_ar_discounted = sum_disc / (episode + 1).min(w) as f64;
        records.push(EpisodeRecord {
            episode,
            start_state,
            return_: g,
            steps: steps.max(1),
            avg_reward: g / steps.max(1) as f64,
            q0,
            running_ar,
            ratio: q0_ratio(q0, running_ar),
            discounted_return: gd,
            running_ar_discounted,
            ratio_consistent: q0_ratio(q0, running_ar_discounted),
            terminated,
            truncated,
            alpha: 0.0,
            epsilon: 0.0,
        });
        tick();
    }
    (records, steps_total)
}
