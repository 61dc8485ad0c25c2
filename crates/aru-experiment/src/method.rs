//! Methods: what turns a scenario into a [`Policy`]. The tabular learners of `aru-rl` and
//! dynamic programming on the scenario's known model implement [`Method`]; a method that is
//! not a Q table (a DQN, say) is one more implementation and one [`MethodKind`] variant,
//! without touching the runner.

use crate::error::ExperimentError;
use crate::policy::Policy;
use crate::rng::ExpRng;
use crate::setup::Setup;
use crate::world::World;
use aru_config::MethodKind;
use aru_rl::dp::{DpOptions, value_iteration};
use aru_rl::learn::{Episode, EpisodeRecord, LearnConfig, Recorder, learn_thinned};
use aru_rl::{Algorithm, Env};
use aru_uav::scenario::Scenario;
use std::ops::ControlFlow;
use std::time::Instant;

/// What training produced.
#[derive(Debug)]
pub struct Trained {
    /// The learned policy.
    pub policy: Box<dyn Policy>,
    /// One record per episode the method ran.
    pub episodes: Vec<EpisodeRecord>,
    /// Environment steps taken.
    pub steps_total: u64,
    /// Wall-clock time until the policy existed, s: the whole learning for a learner, the
    /// dynamic programming alone for `mdp` (not its recorded flights).
    pub policy_time_s: f64,
}

/// Called with `(episodes done, the greedy policy then)` every `rl.eval_every` episodes.
pub type Checkpoint<'a> = dyn FnMut(usize, &dyn Policy) + 'a;

/// A method that trains on a scenario.
pub trait Method: Send + Sync {
    /// The method's name, as typed in `rl.algo`.
    fn name(&self) -> &'static str;
    /// Trains on `world` (a fresh clone of the setup's environment) with `setup.learn`'s
    /// episodes and parameters, drawing from `rng`; `tick` is called after every episode,
    /// `checkpoint` after every `setup.eval_every`-th (never if 0) with the greedy policy.
    fn train(
        &self,
        setup: &Setup,
        world: &mut World,
        rng: &mut ExpRng,
        tick: &(dyn Fn() + Sync),
        checkpoint: &mut Checkpoint<'_>,
    ) -> Result<Trained, ExperimentError>;
}

/// The method of a kind (every kind named: a new [`MethodKind`] does not compile until it
/// has its method here).
pub fn method(kind: MethodKind) -> Box<dyn Method> {
    match kind {
        MethodKind::QLearning => Box::new(Tabular(Algorithm::QLearning)),
        MethodKind::Sarsa => Box::new(Tabular(Algorithm::Sarsa)),
        MethodKind::ExpectedSarsa => Box::new(Tabular(Algorithm::ExpectedSarsa)),
        MethodKind::DoubleQ => Box::new(Tabular(Algorithm::DoubleQ)),
        MethodKind::Mdp => Box::new(DynamicProgramming),
    }
}

/// Per-episode records kept per run at most (plus the last `rl.window`): a longer run keeps
/// every k-th episode's record ([`record_every`]), so memory stays bounded (10^6 records are
/// 112 MB); learning and the tail statistics over the last `rl.window` episodes are exact.
pub const MAX_RECORDS_PER_RUN: usize = 1_000_000;

/// The k of a run of `episodes`: 1 up to [`MAX_RECORDS_PER_RUN`] episodes.
pub fn record_every(episodes: usize) -> usize {
    episodes.div_ceil(MAX_RECORDS_PER_RUN).max(1)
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
        checkpoint: &mut Checkpoint<'_>,
    ) -> Result<Trained, ExperimentError> {
        let cfg = LearnConfig {
            algorithm: self.0,
            ..setup.learn
        };
        let t0 = Instant::now();
        let every = record_every(cfg.episodes);
        let eval_every = setup.eval_every;
        let out = learn_thinned(world, &cfg, every, rng, |r, q| {
            tick();
            if eval_every > 0 && (r.episode + 1) % eval_every == 0 {
                checkpoint(r.episode + 1, q);
            }
            ControlFlow::Continue(())
        })
        .map_err(ExperimentError::Learn)?;
        Ok(Trained {
            policy: Box::new(out.q),
            episodes: out.episodes,
            steps_total: out.steps_total,
            policy_time_s: t0.elapsed().as_secs_f64(),
        })
    }
}

/// Value iteration on the scenario's known model (discount `rl.gamma`); the greedy policy is
/// then flown `rl.episodes` times in the true environment, recorded like a learner's
/// episodes (Q0 is then constant), and evaluated at the same checkpoints as a learner. Its
/// `policy_time_s` is the value iteration alone.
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
        checkpoint: &mut Checkpoint<'_>,
    ) -> Result<Trained, ExperimentError> {
        let t0 = Instant::now();
        let sol = value_iteration(&setup.known, &DpOptions::new(setup.learn.gamma))
            .map_err(ExperimentError::Dp)?;
        // Its time to the policy: building the known model (timed with the setup) and solving it.
        let policy_time_s = setup.model_time_s + t0.elapsed().as_secs_f64();
        let (episodes, steps_total) = fly_episodes(setup, world, &sol.q, rng, tick);
        let every = setup.eval_every;
        if every > 0 {
            for e in (every..=setup.learn.episodes).step_by(every) {
                checkpoint(e, &sol.q);
            }
        }
        Ok(Trained {
            policy: Box::new(sol.q),
            episodes,
            steps_total,
            policy_time_s,
        })
    }
}

/// Flies a fixed policy for `setup.learn.episodes` episodes, recorded by the learners' own
/// [`Recorder`] (Q0 is the policy's value of the start, alpha and epsilon 0).
pub fn fly_episodes(
    setup: &Setup,
    world: &mut World,
    policy: &dyn Policy,
    rng: &mut ExpRng,
    tick: &(dyn Fn() + Sync),
) -> (Vec<EpisodeRecord>, u64) {
    let n = setup.learn.episodes;
    let max_steps = Scenario::max_steps(world);
    let mut recorder = Recorder::new(n, setup.learn.window, record_every(n));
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
        recorder.record(
            episode,
            &Episode {
                start_state,
                q0,
                return_: g,
                discounted_return: gd,
                steps: steps.max(1),
                terminated,
                truncated,
                alpha: 0.0,
                epsilon: 0.0,
            },
        );
        tick();
    }
    (recorder.into_records(), steps_total)
}
