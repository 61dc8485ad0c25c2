//! A [`Setup`]: everything a run needs that does not depend on its seed (the scenario, its
//! known model and exact best expected return, the learning parameters), built once and shared
//! by every run of every method on it.

use crate::error::ExperimentError;
use crate::scene::build_scene;
use crate::world::World;
use aru_config::Valid;
use aru_rl::Algorithm;
use aru_rl::learn::LearnConfig;
use aru_rl::mdp::FiniteMdp;
use aru_uav::energy::PowerModel;
use aru_uav::scenario::{Optimum, Scenario, ScenarioKind};
use aru_uav::scene::Scene;

/// Everything a run needs that does not change with the seed.
pub struct Setup {
    /// The scenario.
    pub kind: ScenarioKind,
    /// A fresh environment (cloned per run).
    pub world: World,
    /// The known model as an MDP.
    pub known: FiniteMdp,
    /// The best expected undiscounted return from A within the step limit, and whether it is
    /// exact or a lower bound (docs/model.md §6).
    pub optimum: Optimum,
    /// Wall-clock time to build the known model from the scenario's tables, s (part of the
    /// `mdp` method's time to its policy; not reproducible).
    pub model_time_s: f64,
    /// The optimum of the objective the methods optimise at `rl.gamma` < 1: the best expected
    /// discounted return from A on the known model (infinite horizon: the learners bootstrap
    /// through the step limit); `None` at gamma = 1 (the objective is the undiscounted one,
    /// [`Setup::optimum`]) or where the known model is not the environment (the paper rule).
    pub discounted_optimum: Option<f64>,
    /// The learning parameters (each method sets its own algorithm).
    pub learn: LearnConfig,
    /// UAV speed, m/s.
    pub speed_mps: f64,
    /// The power model.
    pub power: PowerModel,
    /// Greedy evaluation every this many episodes (0: never), `rl.eval_every`.
    pub eval_every: usize,
    /// Flights per evaluation, `rl.eval_episodes`.
    pub eval_episodes: usize,
    /// The threshold Delta of eq. 9's ratio, `rl.delta`.
    pub delta: f64,
}

impl Setup {
    /// The setup of scenario `kind` with `episodes` episodes per run, over the configuration's
    /// scene.
    pub fn new(
        valid: &Valid,
        kind: ScenarioKind,
        episodes: usize,
    ) -> Result<Setup, ExperimentError> {
        let scene = build_scene(valid)?;
        Self::with_scene(valid, kind, episodes, &scene)
    }

    /// The same over a scene already built (`scene` must come from `valid`).
    pub fn with_scene(
        valid: &Valid,
        kind: ScenarioKind,
        episodes: usize,
        scene: &Scene,
    ) -> Result<Setup, ExperimentError> {
        let world = World::build(valid, kind, scene)?;
        let t0 = std::time::Instant::now();
        let known = world
            .known_model()
            .to_mdp()
            .map_err(ExperimentError::Model)?;
        let model_time_s = t0.elapsed().as_secs_f64();
        let max_steps = Scenario::max_steps(&world);
        let optimum = world.optimum(&known, aru_rl::horizon::DEFAULT_MAX_WORK);
        let learn = valid.learn_config(Algorithm::QLearning, episodes, max_steps);
        let discounted_optimum = if learn.gamma < 1.0 && world.known_model_is_exact() {
            let o = aru_rl::dp::DpOptions::new(learn.gamma);
            aru_rl::dp::value_iteration(&known, &o)
                .ok()
                .map(|sol| sol.start_value(&known))
        } else {
            None
        };
        Ok(Setup {
            kind,
            model_time_s,
            discounted_optimum,
            learn,
            world,
            known,
            optimum,
            speed_mps: valid.spec().uav.speed_mps,
            power: valid.power_model(),
            eval_every: valid.spec().rl.eval_every,
            eval_episodes: valid.spec().rl.eval_episodes,
            delta: valid.spec().rl.delta,
        })
    }
}
