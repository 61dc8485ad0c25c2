//! Several UAVs (docs/model.md §12): the team of a configuration, the joint optimum with its
//! memory and time estimated and refused beyond the limit, the sequential single-UAV plan
//! (the lower bound a study uses in its place, labelled), and the two learners, independent
//! Q-learning (each UAV its own table over its own cell and the moves made: the common,
//! non-stationary baseline) and joint-action Q-learning over the joint state (where its table
//! fits), with their per-episode returns, greedy evaluation curves and gaps to the optimum.
//!
//! Both learners are undiscounted (the moves made are in the state, the flight is finite),
//! epsilon-greedy over the legal actions with epsilon decayed linearly over the episodes, and
//! break ties by the lowest action (in the greedy flight too). An independent learner's flight
//! ends for it when its UAV lands: its last target is the team reward of that move.

use crate::error::ExperimentError;
use crate::limits::MemoryEstimate;
use crate::rng::{ExpRng, Stream, stream_rng};
use aru_config::Valid;
use aru_uav::mission::Mission;
use aru_uav::multi::{
    JointOptimum, JointOutcome, MAX_UAVS, MultiMission, MultiParams, SequentialPlan,
};
use rand::{Rng, RngExt};
use serde::Serialize;

/// Joint moves the exact optimum may evaluate: about 120 ns each measured on this code (one
/// outcome with its association over 4 users, two UAVs: 1.42e6 in 0.17 s on `aru multi`'s
/// scene), so at most about 150 s of one core.
pub const MAX_JOINT_EVALUATIONS: u64 = 1_000_000_000;

/// Nanoseconds per joint move evaluated, for the time estimate (measured, rounded up).
pub const NS_PER_JOINT_EVALUATION: u64 = 150;

/// The team of a checked configuration and its `[multi]`, over the scene the configuration
/// builds: the single-UAV mission whose tables it flies, and the team.
pub fn team(valid: &Valid, params: &MultiParams) -> Result<MultiMission, ExperimentError> {
    let scene = crate::scene::build_scene(valid)?;
    let mission = Mission::new(&scene, &valid.mission_spec()).map_err(|source| {
        ExperimentError::Scenario {
            scenario: "mission",
            source,
        }
    })?;
    team_of(&mission, params)
}

/// The team of `params` over `mission`; a key that does not fit is named.
pub fn team_of(mission: &Mission, params: &MultiParams) -> Result<MultiMission, ExperimentError> {
    MultiMission::new(mission, params).map_err(|errors| {
        let e = &errors[0];
        ExperimentError::Param {
            name: format!("{}:", e.field),
            message: e.message.clone(),
            hint: (errors.len() > 1).then(|| {
                errors[1..]
                    .iter()
                    .map(|e| format!("{}: {}", e.field, e.message))
                    .collect::<Vec<_>>()
                    .join("; ")
            }),
        }
    })
}

/// The memory of the joint optimum (its value table).
pub fn joint_optimum_memory(team: &MultiMission) -> MemoryEstimate {
    let s = team.joint_size();
    let mut e = MemoryEstimate::default();
    e.push(
        format!(
            "the joint optimum's values ({} joint states x 8 B)",
            s.states
        ),
        s.value_bytes,
    );
    e
}

/// The memory of joint-action Q-learning (its table over joint states and joint actions).
pub fn joint_q_memory(team: &MultiMission) -> MemoryEstimate {
    let s = team.joint_size();
    let mut e = MemoryEstimate::default();
    e.push(
        format!(
            "the joint Q table ({} joint states x {} joint actions x 8 B)",
            s.states, s.joint_actions
        ),
        s.states.saturating_mul(s.joint_actions).saturating_mul(8),
    );
    e
}

/// The joint optimum, refused before any work when its value table exceeds `limit_bytes`
/// or its joint moves exceed [`MAX_JOINT_EVALUATIONS`] (the messages give the estimates).
pub fn joint_optimum(
    team: &MultiMission,
    limit_bytes: u64,
) -> Result<JointOptimum, ExperimentError> {
    check_joint(team, limit_bytes)?;
    Ok(team.joint_optimum())
}

/// `Ok` when the joint optimum fits the memory limit and the time limit.
pub fn check_joint(team: &MultiMission, limit_bytes: u64) -> Result<(), ExperimentError> {
    let s = team.joint_size();
    check_limits(
        "the joint optimum",
        &joint_optimum_memory(team),
        limit_bytes,
        s.evaluations,
        &format!(
            "{} joint states x {} joint actions",
            s.states, s.joint_actions
        ),
        "fewer UAVs (multi.uavs), fewer cells (mission.cells_x, cells_y) or a shorter budget (mission.budget_moves)",
    )
}

/// `Ok` when `memory` fits `limit_bytes` and `evaluations` (joint moves, `detail` says of
/// what) fit [`MAX_JOINT_EVALUATIONS`]; else the estimate against the limit, for `what`.
fn check_limits(
    what: &str,
    memory: &MemoryEstimate,
    limit_bytes: u64,
    evaluations: u64,
    detail: &str,
    hint: &str,
) -> Result<(), ExperimentError> {
    let refuse = |message: String| ExperimentError::Param {
        name: what.into(),
        message,
        hint: Some(hint.into()),
    };
    memory.check(limit_bytes).map_err(refuse)?;
    if evaluations > MAX_JOINT_EVALUATIONS {
        return Err(refuse(format!(
            "would evaluate up to {evaluations} joint moves ({detail}, about {} s); the limit is {MAX_JOINT_EVALUATIONS} (about {} s)",
            evaluations.saturating_mul(NS_PER_JOINT_EVALUATION) / 1_000_000_000,
            MAX_JOINT_EVALUATIONS * NS_PER_JOINT_EVALUATION / 1_000_000_000
        )));
    }
    Ok(())
}

/// The memory of the sequential single-UAV plan: one planner's value table over (its code,
/// moves made), reused by the next, and the fixed joint path (time-indexed occupancy).
pub fn sequential_memory(team: &MultiMission) -> MemoryEstimate {
    let s = team.sequential_size();
    let mut e = MemoryEstimate::default();
    e.push(
        format!(
            "the sequential plan's values ({} moves + 1 x {} codes x 8 B)",
            team.budget(),
            team.cells() + 1
        ),
        s.value_bytes,
    );
    e.push(
        "the fixed joint path (codes and actions per move)",
        s.occupancy_bytes,
    );
    e
}

/// Every order of `k` UAVs, the identity first.
fn orders(k: usize) -> Vec<Vec<usize>> {
    let mut out = vec![(0..k).collect::<Vec<_>>()];
    if k > 1 {
        let mut rest = Vec::new();
        for first in 0..k {
            let others: Vec<usize> = (0..k).filter(|&i| i != first).collect();
            for tail in orders(k - 1) {
                let mut o = vec![first];
                o.extend(tail.iter().map(|&j| others[j]));
                if o != out[0] {
                    rest.push(o);
                }
            }
        }
        out.extend(rest);
    }
    out
}

/// The best sequential single-UAV plan over the orders of the UAVs (every order while their
/// moves fit [`MAX_JOINT_EVALUATIONS`], else the UAVs' own order): a feasible joint flight,
/// its return exact, so a lower bound on the joint optimum. Refused before any work beyond
/// `limit_bytes` or the time limit; `Ok(None)` when no order yields a plan (a later UAV
/// boxed in by the fixed path of the earlier ones).
pub fn sequential_bound(
    team: &MultiMission,
    limit_bytes: u64,
) -> Result<Option<SequentialPlan>, ExperimentError> {
    let one = team.sequential_size().evaluations;
    check_limits(
        "the sequential plan",
        &sequential_memory(team),
        limit_bytes,
        one,
        &format!(
            "{} UAVs x {} moves x {} codes x {} actions",
            team.uavs(),
            team.budget(),
            team.cells() + 1,
            team.num_actions()
        ),
        "fewer cells (mission.cells_x, cells_y) or a shorter budget (mission.budget_moves)",
    )?;
    let mut all = orders(team.uavs());
    if one.saturating_mul(all.len() as u64) > MAX_JOINT_EVALUATIONS {
        all.truncate(1);
    }
    let mut best: Option<SequentialPlan> = None;
    for o in &all {
        if let Some(p) = team.sequential_plan(o)
            && best.as_ref().is_none_or(|b| p.value > b.value)
        {
            best = Some(p);
        }
    }
    Ok(best)
}

/// The learners.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Learner {
    /// Each UAV its own Q table over (its cell, moves made).
    IndependentQ,
    /// One Q table over (joint state, joint action).
    JointQ,
}

impl Learner {
    /// The name, as printed.
    pub fn name(self) -> &'static str {
        match self {
            Self::IndependentQ => "independent-q",
            Self::JointQ => "joint-q",
        }
    }
}

/// One learner's run.
#[derive(Debug, Clone, Serialize)]
pub struct LearnerRun {
    /// Which.
    pub learner: Learner,
    /// The seed.
    pub seed: u64,
    /// The return of every episode (exploring; written as a CSV table, not in JSON).
    #[serde(skip_serializing)]
    pub episode_returns: Vec<f64>,
    /// `(episodes done, greedy return)` every `eval_every` episodes and at the end.
    pub greedy_curve: Vec<(usize, f64)>,
    /// The final greedy flight's return.
    pub greedy_return: f64,
    /// The final greedy flight's joint actions.
    pub greedy_actions: Vec<[usize; MAX_UAVS]>,
    /// Joint moves resolved by sending a UAV back, in the final greedy flight.
    pub greedy_conflicts: usize,
}

fn epsilon(p: &MultiParams, episode: usize) -> f64 {
    let f = if p.episodes > 1 {
        episode as f64 / (p.episodes - 1) as f64
    } else {
        1.0
    };
    p.epsilon_start + (p.epsilon_final - p.epsilon_start) * f
}

/// The lowest legal action of `mask` with the largest `q`, or a uniformly random legal one
/// with probability `eps`.
#[inline]
fn choose<R: Rng + ?Sized>(q: &[f64], mask: u64, eps: f64, rng: &mut R) -> usize {
    if eps > 0.0 && rng.random::<f64>() < eps {
        let n = mask.count_ones();
        let mut k = rng.random_range(0..n);
        for a in 0..64 {
            if mask >> a & 1 == 1 {
                if k == 0 {
                    return a;
                }
                k -= 1;
            }
        }
    }
    let mut best = (f64::NEG_INFINITY, 0);
    for (a, &v) in q.iter().enumerate() {
        if mask >> a & 1 == 1 && v > best.0 {
            best = (v, a);
        }
    }
    best.1
}

#[inline]
fn max_legal(q: &[f64], mask: u64) -> f64 {
    q.iter()
        .enumerate()
        .filter(|(a, _)| mask >> a & 1 == 1)
        .fold(f64::NEG_INFINITY, |m, (_, &v)| m.max(v))
}

/// A tabular learner of the team: how it picks a joint action and how it learns from a move.
/// [`train`] flies the episodes and the greedy flights of both learners.
trait TeamLearner {
    /// The joint action at `codes` (the cursor of `env`), exploring with probability `eps`.
    fn act(
        &mut self,
        env: &MultiMission,
        codes: &[usize; MAX_UAVS],
        eps: f64,
        rng: &mut ExpRng,
    ) -> [usize; MAX_UAVS];
    /// Learns from move `m`; `env` has made it.
    fn learn(&mut self, env: &MultiMission, m: &Move, alpha: f64);
}

/// One move of an episode, for [`TeamLearner::learn`].
struct Move<'a> {
    /// Moves made before it.
    t: usize,
    /// The joint state it was made from.
    s: usize,
    /// The codes it was made from.
    codes: &'a [usize; MAX_UAVS],
    /// The joint action.
    a: &'a [usize; MAX_UAVS],
    /// Its outcome.
    out: &'a JointOutcome,
}

/// The greedy flight of `l` from the start (no exploration, so no draw), as joint actions.
fn greedy_flight(team: &MultiMission, l: &mut impl TeamLearner) -> Vec<[usize; MAX_UAVS]> {
    let mut w = team.clone();
    let mut codes = w.reset();
    let mut acts = Vec::new();
    let mut unused = stream_rng(0, Stream::Evaluation);
    while !w.is_done() {
        let a = l.act(&w, &codes, 0.0, &mut unused);
        acts.push(a);
        codes = w.step(&a).expect("a flight in progress").codes;
    }
    acts
}

/// `p.episodes` epsilon-greedy episodes of `l` on its seeded stream, a greedy evaluation
/// every `p.eval_every` and at the end.
fn train(
    team: &MultiMission,
    p: &MultiParams,
    seed: u64,
    learner: Learner,
    l: &mut impl TeamLearner,
) -> LearnerRun {
    let mut rng = stream_rng(seed, Stream::Learning);
    let mut env = team.clone();
    let mut returns = Vec::with_capacity(p.episodes);
    let mut curve = Vec::new();
    for e in 0..p.episodes {
        let eps = epsilon(p, e);
        let mut codes = env.reset();
        let mut g = 0.0;
        while !env.is_done() {
            let (t, s) = (env.steps(), env.state());
            let a = l.act(&env, &codes, eps, &mut rng);
            let out = env.step(&a).expect("a flight in progress");
            g += out.reward;
            let m = Move {
                t,
                s,
                codes: &codes,
                a: &a,
                out: &out,
            };
            l.learn(&env, &m, p.alpha);
            codes = out.codes;
        }
        returns.push(g);
        if (e + 1) % p.eval_every == 0 || e + 1 == p.episodes {
            curve.push((e + 1, team.fly_actions(&greedy_flight(team, l)).0));
        }
    }
    let acts = greedy_flight(team, l);
    finish(team, learner, seed, returns, curve, acts)
}

/// Independent Q-learning's tables: one per UAV over `(t, own cell)`.
struct Independent {
    q: Vec<f64>,
    per: usize,
    cells: usize,
    actions: usize,
}

impl Independent {
    #[inline]
    fn idx(&self, i: usize, t: usize, c: usize) -> usize {
        i * self.per + (t * self.cells + c) * self.actions
    }
}

impl TeamLearner for Independent {
    fn act(
        &mut self,
        env: &MultiMission,
        codes: &[usize; MAX_UAVS],
        eps: f64,
        rng: &mut ExpRng,
    ) -> [usize; MAX_UAVS] {
        let na = self.actions;
        let mut a = [0usize; MAX_UAVS];
        for (i, ai) in a.iter_mut().enumerate().take(env.uavs()) {
            if env.airborne(codes, i) {
                let o = self.idx(i, env.steps(), codes[i]);
                *ai = choose(&self.q[o..o + na], env.legal_at(codes[i]), eps, rng);
            }
        }
        a
    }
    fn learn(&mut self, env: &MultiMission, m: &Move, alpha: f64) {
        let (na, t, codes, a, out) = (self.actions, m.t, m.codes, m.a, m.out);
        for i in 0..env.uavs() {
            if !env.airborne(codes, i) {
                continue;
            }
            let target = if out.end || !env.airborne(&out.codes, i) {
                out.reward
            } else {
                let o2 = self.idx(i, t + 1, out.codes[i]);
                out.reward + max_legal(&self.q[o2..o2 + na], env.legal_at(out.codes[i]))
            };
            let o = self.idx(i, t, codes[i]) + a[i];
            let cell = &mut self.q[o];
            *cell += alpha * (target - *cell);
        }
    }
}

/// Independent Q-learning: `uavs` tables over `(t, own cell)`, one episode after another.
pub fn independent_q(team: &MultiMission, p: &MultiParams, seed: u64) -> LearnerRun {
    let (k, n, na, t_max) = (team.uavs(), team.cells(), team.num_actions(), team.budget());
    let per = (t_max + 1) * n * na;
    let mut l = Independent {
        q: vec![p.q_init; k * per],
        per,
        cells: n,
        actions: na,
    };
    train(team, p, seed, Learner::IndependentQ, &mut l)
}

fn finish(
    team: &MultiMission,
    learner: Learner,
    seed: u64,
    episode_returns: Vec<f64>,
    greedy_curve: Vec<(usize, f64)>,
    greedy_actions: Vec<[usize; MAX_UAVS]>,
) -> LearnerRun {
    let mut w = team.clone();
    let mut conflicts = 0;
    let mut g = 0.0;
    w.reset();
    for a in &greedy_actions {
        let o = w.step(a).expect("a flight in progress");
        g += o.reward;
        conflicts += o.conflicts;
    }
    LearnerRun {
        learner,
        seed,
        episode_returns,
        greedy_curve,
        greedy_return: g,
        greedy_actions,
        greedy_conflicts: conflicts,
    }
}

/// The joint action index `sum_i a_i A^i` and back.
fn joint_action_index(a: &[usize; MAX_UAVS], k: usize, na: usize) -> usize {
    (0..k).rev().fold(0, |s, i| s * na + a[i])
}

/// The legal joint actions at `codes` as a bit set over joint action indices (a landed UAV
/// takes action 0), into `out` (cleared first).
fn joint_mask(team: &MultiMission, codes: &[usize; MAX_UAVS], out: &mut [bool]) {
    let (k, na) = (team.uavs(), team.num_actions());
    for (j, slot) in out.iter_mut().enumerate() {
        let mut r = j;
        let mut ok = true;
        for i in 0..k {
            let a = r % na;
            r /= na;
            ok &= if team.airborne(codes, i) {
                team.legal_at(codes[i]) >> a & 1 == 1
            } else {
                a == 0
            };
        }
        *slot = ok;
    }
}

fn actions_of(j: usize, k: usize, na: usize) -> [usize; MAX_UAVS] {
    let mut a = [0usize; MAX_UAVS];
    let mut r = j;
    for ai in a.iter_mut().take(k) {
        *ai = r % na;
        r /= na;
    }
    a
}

/// The lowest legal joint action of `mask` with the largest `q`, or a uniformly random
/// legal one with probability `eps`.
#[inline]
fn pick(q: &[f64], mask: &[bool], eps: f64, rng: &mut ExpRng) -> usize {
    if eps > 0.0 && rng.random::<f64>() < eps {
        let n = mask.iter().filter(|&&m| m).count();
        let mut r = rng.random_range(0..n);
        for (j, &m) in mask.iter().enumerate() {
            if m {
                if r == 0 {
                    return j;
                }
                r -= 1;
            }
        }
    }
    let mut best = (f64::NEG_INFINITY, 0);
    for (j, (&v, &m)) in q.iter().zip(mask).enumerate() {
        if m && v > best.0 {
            best = (v, j);
        }
    }
    best.1
}

/// Joint-action Q-learning's table over (joint state, joint action) and its mask buffers.
struct Joint {
    q: Vec<f64>,
    joint_actions: usize,
    mask: Vec<bool>,
    mask2: Vec<bool>,
}

impl TeamLearner for Joint {
    fn act(
        &mut self,
        env: &MultiMission,
        codes: &[usize; MAX_UAVS],
        eps: f64,
        rng: &mut ExpRng,
    ) -> [usize; MAX_UAVS] {
        let (k, na, ja) = (env.uavs(), env.num_actions(), self.joint_actions);
        let s = env.state();
        joint_mask(env, codes, &mut self.mask);
        let j = pick(&self.q[s * ja..(s + 1) * ja], &self.mask, eps, rng);
        let a = actions_of(j, k, na);
        debug_assert_eq!(joint_action_index(&a, k, na), j);
        a
    }
    fn learn(&mut self, env: &MultiMission, m: &Move, alpha: f64) {
        let (ja, s, a, out) = (self.joint_actions, m.s, m.a, m.out);
        let target = if out.end {
            out.reward
        } else {
            let s2 = env.state();
            joint_mask(env, &out.codes, &mut self.mask2);
            out.reward
                + self.q[s2 * ja..(s2 + 1) * ja]
                    .iter()
                    .zip(&self.mask2)
                    .filter(|(_, m)| **m)
                    .fold(f64::NEG_INFINITY, |m, (&v, _)| m.max(v))
        };
        let cell = &mut self.q[s * ja + joint_action_index(a, env.uavs(), env.num_actions())];
        *cell += alpha * (target - *cell);
    }
}

/// Joint-action Q-learning: one table over (joint state, joint action). The caller checks
/// [`joint_q_memory`] first.
pub fn joint_q(team: &MultiMission, p: &MultiParams, seed: u64) -> LearnerRun {
    let ja = team.num_actions().pow(team.uavs() as u32);
    let states = team.num_states() - 1;
    let mut l = Joint {
        q: vec![p.q_init; states * ja],
        joint_actions: ja,
        mask: vec![false; ja],
        mask2: vec![false; ja],
    };
    train(team, p, seed, Learner::JointQ, &mut l)
}

/// What a team's learners are measured against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Reference {
    /// The exact joint optimum.
    ExactOptimum,
    /// The joint optimum was refused: the sequential single-UAV plan, a lower bound.
    SequentialPlan,
    /// The joint optimum was refused: the best learner's greedy flight, a lower bound.
    BestLearner,
}

impl Reference {
    /// The reference's label, as printed.
    pub fn label(self) -> &'static str {
        match self {
            Self::ExactOptimum => "exact joint optimum",
            Self::SequentialPlan => "lower bound (sequential plan)",
            Self::BestLearner => "lower bound (best learner's greedy flight)",
        }
    }
    /// The label of a gap to it.
    pub fn gap_label(self) -> &'static str {
        match self {
            Self::ExactOptimum => "gap to optimum",
            _ => "gap to lower bound",
        }
    }
    /// Whether it is the exact optimum.
    pub fn is_exact(self) -> bool {
        self == Self::ExactOptimum
    }
}

/// One team's study: the joint optimum (or, where it is refused, a labelled lower bound),
/// the sequential plan, each UAV alone, and the learners over seeds.
#[derive(Debug, Clone, Serialize)]
pub struct TeamStudy {
    /// UAVs.
    pub uavs: usize,
    /// Cells along x and y.
    pub cells: [usize; 2],
    /// The budget in moves.
    pub budget_moves: usize,
    /// The joint optimum's return (`None`: refused, see `joint_refused`).
    pub optimum: Option<f64>,
    /// Why the joint optimum was refused (its memory or time estimate against the limit).
    pub joint_refused: Option<String>,
    /// What the gaps are to: the exact optimum, else the larger lower bound.
    pub reference: Reference,
    /// Its return.
    pub reference_value: f64,
    /// Its joint actions.
    pub reference_actions: Vec<[usize; MAX_UAVS]>,
    /// Every UAV's cells along its flight (`[ix, iy]`), the start first.
    pub reference_cells: Vec<Vec<[usize; 2]>>,
    /// The best sequential single-UAV plan's exact joint return (`None`: see
    /// `sequential_note`).
    pub sequential: Option<f64>,
    /// The order of its UAVs.
    pub sequential_order: Vec<usize>,
    /// Its joint actions.
    pub sequential_actions: Vec<[usize; MAX_UAVS]>,
    /// Why there is no sequential plan.
    pub sequential_note: Option<String>,
    /// The best learner's final greedy flight: which learner, its seed and its return.
    pub best_learner: Option<(Learner, u64, f64)>,
    /// Joint states of the backward induction (its size, refused or not).
    pub joint_states: u64,
    /// Joint moves it evaluated (0 when refused).
    pub joint_evaluations: u64,
    /// Its wall time, s (not a result: varies run to run).
    pub optimum_wall_time_s: f64,
    /// The optimum of each UAV flying alone (its start and landing, the same users).
    pub alone: Vec<f64>,
    /// The learners' runs.
    pub runs: Vec<LearnerRun>,
    /// Why a learner did not run (its table beyond the memory limit), by learner.
    pub skipped: Vec<(Learner, String)>,
}

impl TeamStudy {
    /// The mean final greedy return of a learner over its seeds and its gap to the
    /// reference (`None` when it did not run).
    pub fn learner_mean(&self, l: Learner) -> Option<(f64, f64)> {
        let g: Vec<f64> = self
            .runs
            .iter()
            .filter(|r| r.learner == l)
            .map(|r| r.greedy_return)
            .collect();
        if g.is_empty() {
            return None;
        }
        let m = g.iter().sum::<f64>() / g.len() as f64;
        Some((m, self.reference_value - m))
    }
}

/// Every UAV's cells (`[ix, iy]`) along the codes of a flight.
fn cells_xy(team: &MultiMission, codes: &[[usize; MAX_UAVS]]) -> Vec<Vec<[usize; 2]>> {
    let nx = team.shape().0;
    team.cells_along(codes)
        .into_iter()
        .map(|cs| cs.into_iter().map(|c| [c % nx, c / nx]).collect())
        .collect()
}

/// The study of one team: the joint optimum where it fits `limit_bytes` and the time limit;
/// beyond, its refusal as a note and a labelled lower bound instead, the larger of the best
/// sequential plan and the best learner's greedy flight. Then each UAV alone, and `learners`
/// over `params.seeds` seeds from `seed` (joint-action Q-learning skipped, with the reason,
/// when its table exceeds the limit). Fails only when there is no reference at all.
pub fn study_team(
    team: &MultiMission,
    params: &MultiParams,
    learners: &[Learner],
    seed: u64,
    limit_bytes: u64,
) -> Result<TeamStudy, ExperimentError> {
    let clock = std::time::Instant::now();
    let (opt, joint_refused) = match joint_optimum(team, limit_bytes) {
        Ok(o) => (Some(o), None),
        Err(e) => (None, Some(e.to_string())),
    };
    let wall = clock.elapsed().as_secs_f64();
    let (sequential, sequential_note) = match sequential_bound(team, limit_bytes) {
        Ok(Some(p)) => (Some(p), None),
        Ok(None) => (
            None,
            Some("no order of the UAVs yields a sequential plan (a later UAV is boxed in by the earlier ones' fixed path)".to_string()),
        ),
        Err(e) => (None, Some(e.to_string())),
    };
    let alone = (0..team.uavs())
        .map(|i| team.alone(i).joint_optimum().value)
        .collect();
    let mut skipped = Vec::new();
    let mut jobs: Vec<(Learner, u64)> = Vec::new();
    for &l in learners {
        if l == Learner::JointQ
            && let Err(m) = joint_q_memory(team).check(limit_bytes)
        {
            skipped.push((l, m));
            continue;
        }
        for s in 0..params.seeds as u64 {
            jobs.push((l, seed + s));
        }
    }
    use rayon::prelude::*;
    let runs: Vec<LearnerRun> = jobs
        .par_iter()
        .map(|&(l, s)| match l {
            Learner::IndependentQ => independent_q(team, params, s),
            Learner::JointQ => joint_q(team, params, s),
        })
        .collect();
    // The reference: the optimum, else the larger lower bound (the plan on a tie).
    let best_run = runs.iter().fold(None::<&LearnerRun>, |b, r| match b {
        Some(b) if b.greedy_return >= r.greedy_return => Some(b),
        _ => Some(r),
    });
    let (reference, reference_value, reference_actions) = match (&opt, &sequential, best_run) {
        (Some(o), _, _) => (Reference::ExactOptimum, o.value, o.actions.clone()),
        (None, Some(p), r) if r.is_none_or(|r| r.greedy_return <= p.value) => {
            (Reference::SequentialPlan, p.value, p.actions.clone())
        }
        (None, _, Some(r)) => (
            Reference::BestLearner,
            r.greedy_return,
            r.greedy_actions.clone(),
        ),
        (None, _, None) => {
            return Err(ExperimentError::Param {
                name: "the joint optimum".into(),
                message: format!(
                    "{}; and no lower bound: {}",
                    joint_refused.unwrap_or_default(),
                    sequential_note.unwrap_or_default()
                ),
                hint: None,
            });
        }
    };
    let reference_cells = cells_xy(team, &team.fly_actions(&reference_actions).1);
    Ok(TeamStudy {
        uavs: team.uavs(),
        cells: [team.shape().0, team.shape().1],
        budget_moves: team.budget(),
        optimum: opt.as_ref().map(|o| o.value),
        joint_refused,
        reference,
        reference_value,
        reference_actions,
        reference_cells,
        sequential: sequential.as_ref().map(|p| p.value),
        sequential_order: sequential.as_ref().map_or(Vec::new(), |p| p.order.clone()),
        sequential_actions: sequential.map_or(Vec::new(), |p| p.actions),
        sequential_note,
        best_learner: best_run.map(|r| (r.learner, r.seed, r.greedy_return)),
        joint_states: team.joint_size().states,
        joint_evaluations: opt.as_ref().map_or(0, |o| o.evaluations),
        optimum_wall_time_s: wall,
        alone,
        runs,
        skipped,
    })
}

/// The team of `params` on a smaller grid of the same scene: `cells` per side, `budget`
/// moves, the first `uavs` of the south-west cells `[0, 0], [1, 0], [0, 1], [1, 1]` as starts
/// and landings (for the gap-against-N study).
pub fn small_team(
    valid: &Valid,
    params: &MultiParams,
    cells: usize,
    budget: usize,
    uavs: usize,
) -> Result<(MultiMission, MultiParams), ExperimentError> {
    let scene = crate::scene::build_scene(valid)?;
    let mut spec = valid.mission_spec();
    spec.params.cells_x = cells;
    spec.params.cells_y = cells;
    spec.params.budget_moves = budget;
    spec.params.budget_j = 0.0;
    spec.start = [0, 0];
    spec.landing = [0, 0];
    let mission = Mission::new(&scene, &spec).map_err(|source| ExperimentError::Scenario {
        scenario: "mission",
        source,
    })?;
    let corners: [[i64; 2]; 4] = [[0, 0], [1, 0], [0, 1], [1, 1]];
    let p = MultiParams {
        uavs,
        starts: corners[..uavs].to_vec(),
        landings: corners[..uavs].to_vec(),
        ..params.clone()
    };
    Ok((team_of(&mission, &p)?, p))
}
