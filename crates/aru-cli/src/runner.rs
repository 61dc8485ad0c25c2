//! The experiment runner: builds a scenario from the configuration, runs one method over one
//! or several seeds (in parallel across cores, each run with its own RNG seeded from its seed,
//! so the results do not depend on the thread count), and collects what the commands write.

use crate::config::Config;
use crate::error::user_error;
use anyhow::{Context, Result, anyhow};
use aru_rl::dp::{DpOptions, value_iteration};
use aru_rl::learn::{EpisodeRecord, LearnConfig, greedy_rollout, learn, q0_ratio};
use aru_rl::mdp::FiniteMdp;
use aru_rl::schedule::Schedule;
use aru_rl::{Algorithm, Env, QTable, Step};
use aru_uav::energy::{Flight, PowerModel};
use aru_uav::grid::{GridSpec, GridWorld, KnownModel};
use aru_uav::reward::{Normalisation, RewardForm};
use aru_uav::scene::{Metric, Scene};
use aru_uav::updown::{Axis, UpDown, UpDownSpec};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::Serialize;
use std::ops::ControlFlow;
use std::time::Instant;

/// A method: a tabular learner, or DP on the known model flown in the true environment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Q-learning, SARSA, Expected SARSA, Double Q.
    Learn(Algorithm),
    /// Value iteration on the scenario's known model; the greedy policy is then flown.
    Mdp,
}

impl Method {
    /// Parses `q-learning`, `sarsa`, `expected-sarsa`, `double-q` or `mdp`.
    pub fn from_name(name: &str) -> Option<Self> {
        if name == "mdp" {
            Some(Self::Mdp)
        } else {
            Algorithm::from_name(name).map(Self::Learn)
        }
    }

    /// The method's name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Learn(a) => a.name(),
            Self::Mdp => "mdp",
        }
    }
}

/// Which scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ScenarioKind {
    /// Scenario 1, the gridworld.
    Grid,
    /// Scenario 2, the up/down MDP.
    Updown,
}

impl ScenarioKind {
    /// Parses `grid` or `updown`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "grid" => Some(Self::Grid),
            "updown" => Some(Self::Updown),
            _ => None,
        }
    }

    /// The name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Grid => "grid",
            Self::Updown => "updown",
        }
    }
}

/// A scenario environment: enum dispatch over the two scenarios.
#[derive(Debug, Clone)]
pub enum World {
    /// Scenario 1.
    Grid(Box<GridWorld>),
    /// Scenario 2.
    Updown(Box<UpDown>),
}

impl Env for World {
    fn num_states(&self) -> usize {
        match self {
            Self::Grid(g) => g.num_states(),
            Self::Updown(u) => u.num_states(),
        }
    }
    fn num_actions(&self) -> usize {
        match self {
            Self::Grid(g) => g.num_actions(),
            Self::Updown(u) => u.num_actions(),
        }
    }
    #[inline]
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> usize {
        match self {
            Self::Grid(g) => g.reset(rng),
            Self::Updown(u) => u.reset(rng),
        }
    }
    #[inline]
    fn step<R: Rng + ?Sized>(&mut self, action: usize, rng: &mut R) -> Step {
        match self {
            Self::Grid(g) => g.step(action, rng),
            Self::Updown(u) => u.step(action, rng),
        }
    }
}

impl World {
    /// The scene the world flies over.
    pub fn scene(&self) -> &Scene {
        match self {
            Self::Grid(g) => g.scene(),
            Self::Updown(u) => u.scene(),
        }
    }

    /// The scenario's known model.
    pub fn known_model(&self) -> KnownModel {
        match self {
            Self::Grid(g) => g.known_model(),
            Self::Updown(u) => u.known_model(),
        }
    }

    /// The centre of a state's cell, `[x_m, y_m, h_m]`.
    pub fn centre_m(&self, state: usize) -> [f64; 3] {
        match self {
            Self::Grid(g) => g.cell_centre_m(state),
            Self::Updown(u) => u.cell_centre_m(state),
        }
    }

    /// The step limit of an episode.
    pub fn max_steps(&self) -> usize {
        match self {
            Self::Grid(g) => g.max_steps(),
            Self::Updown(u) => u.shape().0,
        }
    }

    /// The start state A.
    pub fn start_state(&self) -> usize {
        match self {
            Self::Grid(g) => g.start_state(),
            Self::Updown(u) => u.start_state(),
        }
    }

    /// Whether `state` is B (gridworld: the goal cell; up/down: the last column in B's row).
    pub fn is_goal(&self, state: usize) -> bool {
        match self {
            Self::Grid(g) => g.is_goal(state),
            Self::Updown(u) => state == u.goal_state(),
        }
    }

    /// Expected reward of each state's cell (for the paper-literal finding).
    pub fn expected_reward(&self) -> &[f64] {
        match self {
            Self::Grid(g) => g.expected_reward(),
            Self::Updown(u) => u.expected_reward(),
        }
    }

    /// Expected metric of each state's cell.
    pub fn expected_metric(&self) -> &[f64] {
        match self {
            Self::Grid(g) => g.expected_metric(),
            Self::Updown(u) => u.expected_metric(),
        }
    }

    /// Shortest possible number of steps from A to B.
    pub fn shortest_steps(&self) -> usize {
        match self {
            Self::Grid(g) => g.distance_to_goal(g.start_state()),
            Self::Updown(u) => u.shape().0 - 1,
        }
    }
}

/// The independent random streams of a run: each draws from its own generator, seeded from
/// the run's seed and the stream, so that (for instance) the number of evaluation flights
/// cannot change what was learned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// Cluster offsets of the layout (seeded from `nodes.layout_seed`).
    Layout = 1,
    /// The method's own episodes (learning, or the MDP's flown episodes).
    Learning = 2,
    /// Greedy flights of the learned policy.
    Evaluation = 3,
}

/// The generator of `stream` for `seed`: Xoshiro256++ seeded (through SplitMix64) from a mix
/// of the two, so streams of one seed, and one stream of neighbouring seeds, are unrelated.
pub fn stream_rng(seed: u64, stream: Stream) -> Xoshiro256PlusPlus {
    let mut z = seed ^ (stream as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    Xoshiro256PlusPlus::seed_from_u64(z ^ (z >> 31))
}

/// Everything a run needs that does not change with the seed.
pub struct Setup {
    /// The scenario.
    pub kind: ScenarioKind,
    /// A fresh environment (cloned per run).
    pub world: World,
    /// The known model as an MDP.
    pub known: FiniteMdp,
    /// Best achievable expected undiscounted return from A on the known model within the step
    /// limit (finite-horizon DP).
    pub best_expected_return: f64,
    /// The learning parameters (for the learners) or the DP discount (for `mdp`).
    pub learn: LearnConfig,
    /// UAV speed, m/s.
    pub speed_mps: f64,
    /// The power model.
    pub power: PowerModel,
}

fn schedule(
    kind: &str,
    from: f64,
    to: f64,
    episodes: usize,
    decay_episodes: i64,
    rate: f64,
) -> Schedule {
    match kind {
        "linear" => Schedule::Linear {
            from,
            to,
            episodes: if decay_episodes > 0 {
                decay_episodes as usize
            } else {
                episodes.max(1)
            },
        },
        "exponential" => Schedule::Exponential {
            from,
            floor: to.min(from),
            decay: rate,
        },
        _ => Schedule::constant(from),
    }
}

/// The scene of a configuration (with the MIMO fronthaul table when configured).
pub fn build_scene(cfg: &Config) -> Result<Scene> {
    let mut scene = Scene::new(
        &cfg.scene_spec(),
        &mut stream_rng(cfg.nodes.layout_seed.max(0) as u64, Stream::Layout),
    );
    if cfg.radio.fronthaul_model == "mimo-ergodic" {
        let rates = crate::cmd::link::fronthaul_rate_table(
            cfg,
            &scene,
            cfg.nodes.layout_seed.max(0) as u64,
        )
        .context("cannot precompute the MIMO fronthaul rates")?;
        if !scene.set_fronthaul_rates(rates) {
            return Err(anyhow!(
                "the MIMO fronthaul table does not have one rate per sub-region"
            ));
        }
    }
    Ok(scene)
}

/// The gridworld spec of a configuration.
pub fn grid_spec(cfg: &Config) -> GridSpec {
    let g = &cfg.grid;
    let (sx, sy) = cfg.grid_cell(&g.start);
    let (gx, gy) = cfg.grid_cell(&g.goal);
    let altitudes_m = if g.altitude_levels_m.is_empty() {
        vec![cfg.uav.altitude_m]
    } else {
        g.altitude_levels_m.clone()
    };
    // 3-D: start at the level closest to uav.altitude_m.
    let start_level = altitudes_m
        .iter()
        .enumerate()
        .min_by(|a, b| {
            (a.1 - cfg.uav.altitude_m)
                .abs()
                .total_cmp(&(b.1 - cfg.uav.altitude_m).abs())
        })
        .map(|(i, _)| i)
        .unwrap_or(0);
    GridSpec {
        cells_x: g.cells_x.max(1) as usize,
        cells_y: g.cells_y.max(1) as usize,
        start: [sx, sy],
        start_level,
        goal: [gx, gy],
        metric: Metric::from_name(&g.metric).unwrap_or(Metric::AccessPl),
        reward: RewardForm::from_name(&g.reward).unwrap_or(RewardForm::Sigmoid),
        normalisation: Normalisation::from_name(&g.normalisation).unwrap_or(Normalisation::MinMax),
        penalty: g.penalty,
        max_steps: g.max_steps.max(0) as usize,
        altitudes_m,
        serve_offset_m: cfg.uav.serve_offset_m,
        quadrature: g.quadrature.max(1) as usize,
        path_loss_table: g.path_loss_table,
    }
}

/// The up/down spec of a configuration (columns and rows from `[grid]`, A's and B's rows from
/// `grid.start` and `grid.goal`).
pub fn updown_spec(cfg: &Config) -> UpDownSpec {
    let g = &cfg.grid;
    let (_, sy) = cfg.grid_cell(&g.start);
    let (_, gy) = cfg.grid_cell(&g.goal);
    let axis = Axis::from_name(&cfg.updown.axis).unwrap_or(Axis::Lateral);
    UpDownSpec {
        cells_x: g.cells_x.max(1) as usize,
        cells_y: g.cells_y.max(1) as usize,
        axis,
        start: match axis {
            Axis::Lateral => sy,
            Axis::Altitude => cfg.updown.altitude_levels_m.len().saturating_sub(1),
        },
        goal: match axis {
            Axis::Lateral => gy,
            Axis::Altitude => 0,
        },
        row: sy,
        altitude_m: cfg.uav.altitude_m,
        levels_m: cfg.updown.altitude_levels_m.clone(),
        p_slip: cfg.updown.p_slip,
        landing_bonus: cfg.updown.landing_bonus,
        metric: Metric::from_name(&g.metric).unwrap_or(Metric::AccessPl),
        reward: RewardForm::from_name(&g.reward).unwrap_or(RewardForm::Sigmoid),
        normalisation: Normalisation::from_name(&g.normalisation).unwrap_or(Normalisation::MinMax),
        serve_offset_m: cfg.uav.serve_offset_m,
        quadrature: g.quadrature.max(1) as usize,
        path_loss_table: g.path_loss_table,
    }
}

/// Turns a known model into an MDP.
pub fn known_mdp(m: &KnownModel) -> Result<FiniteMdp> {
    m.to_mdp()
        .map_err(|e| anyhow!("the scenario's known model is not a valid MDP: {e}"))
}

/// Builds everything a run needs from the configuration.
pub fn setup(cfg: &Config, kind: ScenarioKind, episodes: usize) -> Result<Setup> {
    let scene = build_scene(cfg)?;
    let world = match kind {
        ScenarioKind::Grid => World::Grid(Box::new(
            GridWorld::new(&scene, &grid_spec(cfg))
                .map_err(|e| user_error(format!("[grid]: {e}"), None))?,
        )),
        ScenarioKind::Updown => World::Updown(Box::new(
            UpDown::new(&scene, &updown_spec(cfg))
                .map_err(|e| user_error(format!("[updown]: {e}"), None))?,
        )),
    };
    let known = known_mdp(&world.known_model())?;
    let max_steps = world.max_steps();
    let best_expected_return = aru_rl::horizon::optimal_value(&known, max_steps);
    let rl = &cfg.rl;
    let learn = LearnConfig {
        algorithm: Algorithm::from_name(&rl.algo).unwrap_or(Algorithm::QLearning),
        episodes,
        gamma: rl.gamma,
        alpha: schedule(
            &rl.alpha_schedule,
            rl.alpha,
            rl.alpha_final,
            episodes,
            rl.decay_episodes,
            rl.decay_rate,
        ),
        epsilon: schedule(
            &rl.epsilon_schedule,
            rl.epsilon,
            rl.epsilon_final,
            episodes,
            rl.decay_episodes,
            rl.decay_rate,
        ),
        q_init: rl.q_init,
        max_steps,
        window: rl.window.max(1) as usize,
    };
    let e = &cfg.energy;
    let power = PowerModel {
        p0_w: e.p0_w,
        pi_w: e.pi_w,
        u_tip_mps: e.u_tip_mps,
        v0_mps: e.v0_mps,
        d0: e.d0,
        rho_kg_m3: e.rho_kg_m3,
        solidity: e.solidity,
        rotor_area_m2: e.rotor_area_m2,
    };
    Ok(Setup {
        kind,
        world,
        known,
        best_expected_return,
        learn,
        speed_mps: cfg.uav.speed_mps,
        power,
    })
}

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

/// One run of one method with one seed.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The run's seed.
    pub seed: u64,
    /// Per-episode records.
    pub episodes: Vec<EpisodeRecord>,
    /// The learned (or DP) Q table.
    pub q: QTable,
    /// Environment steps in learning (for `mdp`: in the flown episodes).
    pub steps_total: u64,
    /// Wall-clock time of the run, s.
    pub wall_s: f64,
    /// The greedy trajectory from A.
    pub trajectory: Trajectory,
    /// Expected undiscounted return of the greedy policy on the known model (same horizon).
    pub policy_expected_return: f64,
    /// `best_expected_return - policy_expected_return`.
    pub optimality_gap: f64,
}

/// Flies the greedy policy of `q` once from A.
pub fn fly<R: Rng + ?Sized>(
    setup: &Setup,
    world: &mut World,
    q: &QTable,
    rng: &mut R,
) -> Trajectory {
    let max_steps = world.max_steps();
    let roll = greedy_rollout(world, q, max_steps, rng);
    let mut states = Vec::with_capacity(roll.states.len() + 1);
    states.extend_from_slice(&roll.states);
    let points_m: Vec<[f64; 3]> = states.iter().map(|&s| world.centre_m(s)).collect();
    let reached_goal = states.last().is_some_and(|&s| world.is_goal(s));
    let flight = setup.power.flight(&points_m, setup.speed_mps);
    Trajectory {
        return_: roll.total_reward(),
        steps: states.len().saturating_sub(1),
        states,
        points_m,
        reached_goal,
        flight,
    }
}

fn greedy_policy(q: &QTable) -> Vec<usize> {
    (0..q.num_states()).map(|s| q.greedy_action(s)).collect()
}

/// Runs `method` once with `seed`; `tick` is called after every episode.
pub fn run_one(
    setup: &Setup,
    method: Method,
    seed: u64,
    tick: &(dyn Fn() + Sync),
) -> Result<RunOutput> {
    let mut rng = stream_rng(seed, Stream::Learning);
    let mut world = setup.world.clone();
    let t0 = Instant::now();
    let (q, episodes, steps_total) = match method {
        Method::Learn(algorithm) => {
            let cfg = LearnConfig {
                algorithm,
                ..setup.learn
            };
            let out = learn(&mut world, &cfg, &mut rng, |_| {
                tick();
                ControlFlow::Continue(())
            })
            .map_err(|e| user_error(format!("[rl]: {e}"), None))?;
            (out.q, out.episodes, out.steps_total)
        }
        Method::Mdp => {
            let sol = value_iteration(&setup.known, &DpOptions::new(setup.learn.gamma))
                .map_err(|e| anyhow!("value iteration on the known model failed: {e}"))?;
            let (episodes, steps) = fly_policy_episodes(setup, &mut world, &sol.q, &mut rng, tick);
            (sol.q, episodes, steps)
        }
    };
    let wall_s = t0.elapsed().as_secs_f64();
    let trajectory = fly(
        setup,
        &mut world,
        &q,
        &mut stream_rng(seed, Stream::Evaluation),
    );
    let policy_expected_return =
        aru_rl::horizon::policy_value(&setup.known, &greedy_policy(&q), world.max_steps());
    Ok(RunOutput {
        seed,
        episodes,
        q,
        steps_total,
        wall_s,
        trajectory,
        policy_expected_return,
        optimality_gap: setup.best_expected_return - policy_expected_return,
    })
}

/// Flies the greedy policy of a fixed Q table for `setup.learn.episodes` episodes, recording
/// the same per-episode metrics as the learners (Q0 is then constant).
fn fly_policy_episodes<R: Rng + ?Sized>(
    setup: &Setup,
    world: &mut World,
    q: &QTable,
    rng: &mut R,
    tick: &(dyn Fn() + Sync),
) -> (Vec<EpisodeRecord>, u64) {
    let n = setup.learn.episodes;
    let w = setup.learn.window;
    let max_steps = world.max_steps();
    let mut records = Vec::with_capacity(n);
    let mut window = vec![0.0f64; w];
    let mut sum = 0.0;
    let mut steps_total = 0u64;
    for episode in 0..n {
        let start_state = world.reset(rng);
        let q0 = q.max(start_state);
        let mut s = start_state;
        let mut g = 0.0;
        let mut steps = 0;
        let mut terminated = false;
        let mut truncated = false;
        while steps < max_steps {
            let st = world.step(q.greedy_action(s), rng);
            g += st.reward;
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
        let running_ar = sum / (episode + 1).min(w) as f64;
        records.push(EpisodeRecord {
            episode,
            start_state,
            return_: g,
            steps: steps.max(1),
            avg_reward: g / steps.max(1) as f64,
            q0,
            running_ar,
            ratio: q0_ratio(q0, running_ar),
            terminated,
            truncated,
            alpha: 0.0,
            epsilon: 0.0,
        });
        tick();
    }
    (records, steps_total)
}

/// Runs `method` for every seed in parallel; results in seed order.
pub fn run_seeds(
    setup: &Setup,
    method: Method,
    seeds: &[u64],
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<RunOutput>> {
    seeds
        .par_iter()
        .map(|&s| run_one(setup, method, s, tick))
        .collect()
}
