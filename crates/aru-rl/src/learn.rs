//! Tabular learners driven through the [`Env`] trait: Q-learning, SARSA, Expected SARSA and
//! Double Q-learning, with epsilon-greedy exploration, alpha/epsilon schedules and the
//! per-episode metrics of docs/model.md §8.
//!
//! Update rules (Sutton & Barto, 2nd ed., §6.4-6.7), with `T` the target:
//! - Q-learning: `T = r + gamma * max_a' Q(s', a')`.
//! - SARSA: `T = r + gamma * Q(s', a')` with `a'` the epsilon-greedy action actually taken next
//!   (chosen before the update, as in the book's pseudo-code).
//! - Expected SARSA: `T = r + gamma * sum_a' pi(a' | s') Q(s', a')`, `pi` the epsilon-greedy
//!   policy of this episode (ties uniform): `eps * mean_a Q(s', a) + (1 - eps) * max_a Q(s', a)`.
//! - Double Q-learning (van Hasselt 2010): with probability 1/2 update `QA` with
//!   `T = r + gamma * QB(s', argmax_a QA(s', a))` (lowest index on ties), else the mirror
//!   image. Actions are epsilon-greedy on `(QA + QB) / 2`, which is the table returned.
//!
//! Then `Q(s, a) += alpha * (T - Q(s, a))`. At termination the target is `r` (no bootstrap);
//! in an environment that masks actions ([`Env::legal_actions`]) every choice, maximum and
//! expectation above ranges over the legal actions of the state (exploration uniform over
//! them), and the returned table carries the masks;
//! at truncation (the environment's `truncated` flag, or `max_steps` steps) the target
//! bootstraps as usual and the episode ends. Nothing is allocated per step.

use crate::env::Env;
use crate::qtable::{QTable, full_mask, masked_max, row_max};
use crate::schedule::{Schedule, ScheduleError};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;

/// The learning algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algorithm {
    /// Off-policy TD control (Watkins).
    QLearning,
    /// On-policy TD control.
    Sarsa,
    /// SARSA with the expectation over the next action.
    ExpectedSarsa,
    /// Double Q-learning (two tables).
    DoubleQ,
}

impl Algorithm {
    /// All algorithms.
    pub const ALL: [Algorithm; 4] = [
        Algorithm::QLearning,
        Algorithm::Sarsa,
        Algorithm::ExpectedSarsa,
        Algorithm::DoubleQ,
    ];

    /// `q-learning`, `sarsa`, `expected-sarsa`, `double-q`.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::QLearning => "q-learning",
            Algorithm::Sarsa => "sarsa",
            Algorithm::ExpectedSarsa => "expected-sarsa",
            Algorithm::DoubleQ => "double-q",
        }
    }
}

/// Table I of the paper: learning rate.
pub const DEFAULT_ALPHA: f64 = 0.9;
/// Table I of the paper: discount factor.
pub const DEFAULT_GAMMA: f64 = 0.8;
/// Table I of the paper: exploration rate.
pub const DEFAULT_EPSILON: f64 = 0.3;
/// Episodes of the running average return AR (docs/model.md §8).
pub const DEFAULT_WINDOW: usize = 100;
/// Step limit of an episode when none is given *(chosen here)*.
pub const DEFAULT_MAX_STEPS: usize = 10_000;

/// Configuration of a learning run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LearnConfig {
    /// Algorithm.
    pub algorithm: Algorithm,
    /// Number of episodes (>= 1).
    pub episodes: usize,
    /// Discount factor in [0, 1].
    pub gamma: f64,
    /// Learning rate per episode, values in (0, 1].
    pub alpha: Schedule,
    /// Exploration rate per episode, values in [0, 1].
    pub epsilon: Schedule,
    /// Initial value of every Q entry (finite).
    pub q_init: f64,
    /// Steps after which an episode is truncated (>= 1).
    pub max_steps: usize,
    /// Window W of the running average return AR (>= 1).
    pub window: usize,
}

impl LearnConfig {
    /// Table I defaults (alpha 0.9, gamma 0.8, epsilon 0.3, all constant), Q init 0,
    /// `max_steps` [`DEFAULT_MAX_STEPS`], window [`DEFAULT_WINDOW`].
    pub fn new(algorithm: Algorithm, episodes: usize) -> LearnConfig {
        LearnConfig {
            algorithm,
            episodes,
            gamma: DEFAULT_GAMMA,
            alpha: Schedule::constant(DEFAULT_ALPHA),
            epsilon: Schedule::constant(DEFAULT_EPSILON),
            q_init: 0.0,
            max_steps: DEFAULT_MAX_STEPS,
            window: DEFAULT_WINDOW,
        }
    }

    /// Checks every field, naming the first bad one.
    pub fn check(&self) -> Result<(), LearnError> {
        if self.episodes == 0 {
            return Err(LearnError::Invalid {
                field: "episodes",
                message: "must be >= 1".into(),
            });
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return Err(LearnError::Invalid {
                field: "gamma",
                message: format!("{} is outside [0, 1]", self.gamma),
            });
        }
        self.alpha.check("alpha", 0.0, 1.0, true, "(0, 1]")?;
        self.epsilon.check("epsilon", 0.0, 1.0, false, "[0, 1]")?;
        if !self.q_init.is_finite() {
            return Err(LearnError::Invalid {
                field: "q_init",
                message: format!("{} is not a finite number", self.q_init),
            });
        }
        if self.max_steps == 0 {
            return Err(LearnError::Invalid {
                field: "max_steps",
                message: "must be >= 1".into(),
            });
        }
        if self.window == 0 {
            return Err(LearnError::Invalid {
                field: "window",
                message: "must be >= 1".into(),
            });
        }
        Ok(())
    }
}

/// A refused learning run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LearnError {
    /// A configuration field is out of range.
    #[error("{field}: {message}")]
    Invalid {
        /// The field.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// A schedule is out of range.
    #[error(transparent)]
    Schedule(#[from] ScheduleError),
    /// The environment has no state or no action.
    #[error("the environment has {num_states} states and {num_actions} actions; both must be >= 1")]
    EmptyEnv {
        /// States.
        num_states: usize,
        /// Actions.
        num_actions: usize,
    },
}

/// The record of one finished episode (docs/model.md §8).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Episode index, from 0.
    pub episode: usize,
    /// The start state the environment returned on reset.
    pub start_state: usize,
    /// Undiscounted return G = sum of rewards.
    #[serde(rename = "return")]
    pub return_: f64,
    /// Steps taken (>= 1).
    pub steps: usize,
    /// G / steps.
    pub avg_reward: f64,
    /// `max_a Q(start, a)` at the start of the episode (before its updates).
    pub q0: f64,
    /// Running AR: mean return of the last `window` episodes, this one included.
    pub running_ar: f64,
    /// [`q0_ratio`]`(q0, running_ar)`, the ratio as printed in the paper (eq. 9): a
    /// discounted value against an undiscounted return; may be `+inf`.
    pub ratio: f64,
    /// Discounted return `sum_t gamma^t r_t` of the episode (what Q0 estimates).
    pub discounted_return: f64,
    /// Mean discounted return of the last `window` episodes, this one included.
    pub running_ar_discounted: f64,
    /// [`q0_ratio`]`(q0, running_ar_discounted)`: the consistent form of eq. 9, which an exact
    /// method drives to 0.
    pub ratio_consistent: f64,
    /// Ended in a terminal state.
    pub terminated: bool,
    /// Cut by the step limit or by the environment.
    pub truncated: bool,
    /// alpha used in this episode.
    pub alpha: f64,
    /// epsilon used in this episode.
    pub epsilon: f64,
}

/// The result of [`learn`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LearnOutcome {
    /// The learned Q table (Double Q: `(QA + QB) / 2`).
    pub q: QTable,
    /// Double Q only: the two tables `(QA, QB)`.
    pub double_tables: Option<(QTable, QTable)>,
    /// One record per finished episode.
    pub episodes: Vec<EpisodeRecord>,
    /// Total environment steps.
    pub steps_total: u64,
    /// The observer stopped the run before `episodes` episodes.
    pub stopped_early: bool,
}

/// `|Q0 - AR| / |Q0 + AR|` (paper eq. 9). When `Q0 + AR = 0` the ratio is `0` if also
/// `Q0 = AR` (both 0: estimate and returns agree) and `+inf` otherwise.
pub fn q0_ratio(q0: f64, ar: f64) -> f64 {
    let num = (q0 - ar).abs();
    let den = (q0 + ar).abs();
    if den == 0.0 {
        if num == 0.0 { 0.0 } else { f64::INFINITY }
    } else {
        num / den
    }
}

/// Epsilon-greedy: with probability `eps` a uniform action, else a greedy one with ties broken
/// uniformly at random. Draws nothing when `eps == 0` and the maximum is unique.
#[inline]
pub fn epsilon_greedy<R: Rng + ?Sized>(row: &[f64], eps: f64, rng: &mut R) -> usize {
    if eps > 0.0 && rng.random::<f64>() < eps {
        return rng.random_range(0..row.len());
    }
    greedy_random_tie(row, rng)
}

/// [`epsilon_greedy`] over the legal actions `mask` (non-empty) of a row: with probability
/// `eps` a uniform legal action, else a greedy legal one with ties broken uniformly at random.
/// With every action legal it is [`epsilon_greedy`], draw for draw.
#[inline]
pub fn epsilon_greedy_legal<R: Rng + ?Sized>(
    row: &[f64],
    mask: u64,
    eps: f64,
    rng: &mut R,
) -> usize {
    if mask == full_mask(row.len()) {
        return epsilon_greedy(row, eps, rng);
    }
    if eps > 0.0 && rng.random::<f64>() < eps {
        return nth_bit(mask, rng.random_range(0..mask.count_ones() as usize));
    }
    let m = masked_max(row, mask);
    let mut count = 0usize;
    let mut bits = mask;
    while bits != 0 {
        let i = bits.trailing_zeros() as usize;
        if row[i] == m {
            count += 1;
        }
        bits &= bits - 1;
    }
    let mut k = if count > 1 {
        rng.random_range(0..count)
    } else {
        0
    };
    let mut bits = mask;
    while bits != 0 {
        let i = bits.trailing_zeros() as usize;
        if row[i] == m {
            if k == 0 {
                return i;
            }
            k -= 1;
        }
        bits &= bits - 1;
    }
    mask.trailing_zeros() as usize
}

/// The index of the `k`-th set bit of `mask` (from the lowest).
#[inline]
fn nth_bit(mut mask: u64, k: usize) -> usize {
    for _ in 0..k {
        mask &= mask - 1;
    }
    mask.trailing_zeros() as usize
}

/// A greedy action, ties broken uniformly at random (one draw only when there is a tie).
#[inline]
pub fn greedy_random_tie<R: Rng + ?Sized>(row: &[f64], rng: &mut R) -> usize {
    let mut m = row[0];
    let mut best = 0;
    let mut count = 1usize;
    for (i, &v) in row.iter().enumerate().skip(1) {
        if v > m {
            m = v;
            best = i;
            count = 1;
        } else if v == m {
            count += 1;
        }
    }
    if count == 1 {
        return best;
    }
    let mut k = rng.random_range(0..count);
    for (i, &v) in row.iter().enumerate() {
        if v == m {
            if k == 0 {
                return i;
            }
            k -= 1;
        }
    }
    best
}

/// Expected value of a row under epsilon-greedy with uniform ties, over the legal actions.
#[inline]
fn expected_value(row: &[f64], mask: u64, eps: f64) -> f64 {
    if mask == full_mask(row.len()) {
        let mean = row.iter().sum::<f64>() / row.len() as f64;
        return eps * mean + (1.0 - eps) * row_max(row);
    }
    let mut sum = 0.0;
    let mut bits = mask;
    while bits != 0 {
        sum += row[bits.trailing_zeros() as usize];
        bits &= bits - 1;
    }
    eps * (sum / mask.count_ones() as f64) + (1.0 - eps) * masked_max(row, mask)
}

/// Runs `cfg.episodes` episodes of `cfg.algorithm` on `env`, calling `observer` after every
/// episode with its record; `ControlFlow::Break(())` stops the run (the outcome then has
/// `stopped_early`). Every draw comes from `rng`: the same seed gives the same outcome, bit
/// for bit.
pub fn learn<E, R, F>(
    env: &mut E,
    cfg: &LearnConfig,
    rng: &mut R,
    mut observer: F,
) -> Result<LearnOutcome, LearnError>
where
    E: Env + ?Sized,
    R: Rng + ?Sized,
    F: FnMut(&EpisodeRecord) -> ControlFlow<()>,
{
    learn_observed(env, cfg, rng, |r, _| observer(r))
}

/// [`learn`], the observer also given the table after the episode's updates (Double Q: the
/// average of the two), e.g. to evaluate the greedy policy during learning.
pub fn learn_observed<E, R, F>(
    env: &mut E,
    cfg: &LearnConfig,
    rng: &mut R,
    observer: F,
) -> Result<LearnOutcome, LearnError>
where
    E: Env + ?Sized,
    R: Rng + ?Sized,
    F: FnMut(&EpisodeRecord, &QTable) -> ControlFlow<()>,
{
    learn_thinned(env, cfg, 1, rng, observer)
}

/// Whether episode `ep` of `episodes` is kept when every `every`-th record is: the episodes
/// `0, every, 2 every, ...` and the last `window` (so that every tail statistic over the last
/// `window` episodes is exact).
pub fn keeps_record(ep: usize, episodes: usize, every: usize, window: usize) -> bool {
    every <= 1 || ep.is_multiple_of(every) || ep.saturating_add(window) >= episodes
}

/// The per-episode records of a run, for learners and for fixed policies alike: the running
/// averages of the undiscounted and the discounted return over the last `window` episodes
/// (this one included, each the plain mean of the window's returns), the two forms of eq. 9's
/// ratio, and the thinning of long runs ([`keeps_record`]). Allocation-free per episode.
#[derive(Debug, Clone)]
pub struct Recorder {
    episodes: usize,
    every: usize,
    returns: Vec<f64>,
    discounted: Vec<f64>,
    records: Vec<EpisodeRecord>,
}

/// One finished episode as a learner or a flown policy sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Episode {
    /// The start state.
    pub start_state: usize,
    /// `max_a Q(start, a)` (the policy's value of the start) before the episode.
    pub q0: f64,
    /// Undiscounted return.
    pub return_: f64,
    /// Discounted return.
    pub discounted_return: f64,
    /// Steps taken (>= 1).
    pub steps: usize,
    /// Ended in a terminal state.
    pub terminated: bool,
    /// Cut by the step limit or by the environment.
    pub truncated: bool,
    /// alpha used (0 for a fixed policy).
    pub alpha: f64,
    /// epsilon used (0 for a fixed policy).
    pub epsilon: f64,
}

impl Recorder {
    /// A recorder for a run of `episodes` episodes with running averages over `window`
    /// (>= 1) episodes, keeping every `every`-th record and the last `window`.
    pub fn new(episodes: usize, window: usize, every: usize) -> Self {
        let every = every.max(1);
        let window = window.max(1);
        let kept = episodes.div_ceil(every).saturating_add(window);
        Self {
            episodes,
            every,
            returns: vec![0.0; window],
            discounted: vec![0.0; window],
            records: Vec::with_capacity(kept.min(episodes).min(1 << 20)),
        }
    }

    /// Records episode `ep`; returns its record and whether it was kept.
    #[inline]
    pub fn record(&mut self, ep: usize, e: &Episode) -> (EpisodeRecord, bool) {
        let w = self.returns.len();
        self.returns[ep % w] = e.return_;
        self.discounted[ep % w] = e.discounted_return;
        let filled = (ep + 1).min(w);
        let running_ar = self.returns[..filled].iter().sum::<f64>() / filled as f64;
        let running_ar_discounted = self.discounted[..filled].iter().sum::<f64>() / filled as f64;
        let rec = EpisodeRecord {
            episode: ep,
            start_state: e.start_state,
            return_: e.return_,
            steps: e.steps,
            avg_reward: e.return_ / e.steps as f64,
            q0: e.q0,
            running_ar,
            ratio: q0_ratio(e.q0, running_ar),
            discounted_return: e.discounted_return,
            running_ar_discounted,
            ratio_consistent: q0_ratio(e.q0, running_ar_discounted),
            terminated: e.terminated,
            truncated: e.truncated,
            alpha: e.alpha,
            epsilon: e.epsilon,
        };
        let keep = keeps_record(ep, self.episodes, self.every, w);
        if keep {
            self.records.push(rec);
        }
        (rec, keep)
    }

    /// Keeps a record that thinning dropped (the last episode of a run stopped early).
    pub fn keep(&mut self, rec: EpisodeRecord) {
        self.records.push(rec);
    }

    /// The kept records, in episode order.
    pub fn into_records(self) -> Vec<EpisodeRecord> {
        self.records
    }
}

/// [`learn_observed`] keeping only every `record_every`-th episode's record and the last
/// `cfg.window` ([`keeps_record`]), so that memory stays bounded on long runs; learning, the
/// observer (called on every episode) and the Q table are exactly those of the full run.
pub fn learn_thinned<E, R, F>(
    env: &mut E,
    cfg: &LearnConfig,
    record_every: usize,
    rng: &mut R,
    mut observer: F,
) -> Result<LearnOutcome, LearnError>
where
    E: Env + ?Sized,
    R: Rng + ?Sized,
    F: FnMut(&EpisodeRecord, &QTable) -> ControlFlow<()>,
{
    cfg.check()?;
    let (ns, na) = (env.num_states(), env.num_actions());
    if ns == 0 || na == 0 {
        return Err(LearnError::EmptyEnv {
            num_states: ns,
            num_actions: na,
        });
    }
    let legal = legal_masks(env, ns, na)?;
    let table = |n: usize, init: f64| {
        let q = QTable::new(n, na, init);
        match (&legal, n) {
            (Some(l), n) if n == ns => q.with_legal(l.clone()).expect("masks checked"),
            _ => q,
        }
    };
    let mut q = table(ns, cfg.q_init);
    let double = cfg.algorithm == Algorithm::DoubleQ;
    let (mut qa, mut qb) = if double {
        (table(ns, cfg.q_init), table(ns, cfg.q_init))
    } else {
        (QTable::new(0, na, 0.0), QTable::new(0, na, 0.0))
    };
    let mut recorder = Recorder::new(cfg.episodes, cfg.window, record_every);
    let mut steps_total: u64 = 0;
    let mut stopped_early = false;
    let gamma = cfg.gamma;

    for ep in 0..cfg.episodes {
        let alpha = cfg.alpha.value(ep);
        let eps = cfg.epsilon.value(ep);
        let start = env.reset(rng);
        let q0 = q.max(start);
        let ctx = StepCtx {
            alpha,
            eps,
            gamma,
            max_steps: cfg.max_steps,
        };
        let (g, gd, steps, terminated, truncated) = match cfg.algorithm {
            Algorithm::QLearning => {
                run_episode::<Q_LEARNING, _, _>(env, &mut q, &mut qa, &mut qb, start, &ctx, rng)
            }
            Algorithm::Sarsa => {
                run_episode::<SARSA, _, _>(env, &mut q, &mut qa, &mut qb, start, &ctx, rng)
            }
            Algorithm::ExpectedSarsa => {
                run_episode::<EXPECTED_SARSA, _, _>(env, &mut q, &mut qa, &mut qb, start, &ctx, rng)
            }
            Algorithm::DoubleQ => {
                run_episode::<DOUBLE_Q, _, _>(env, &mut q, &mut qa, &mut qb, start, &ctx, rng)
            }
        };
        steps_total += steps as u64;
        let (rec, keep) = recorder.record(
            ep,
            &Episode {
                start_state: start,
                q0,
                return_: g,
                discounted_return: gd,
                steps,
                terminated,
                truncated,
                alpha,
                epsilon: eps,
            },
        );
        if observer(&rec, &q).is_break() {
            stopped_early = ep + 1 < cfg.episodes;
            if !keep {
                recorder.keep(rec);
            }
            break;
        }
    }
    Ok(LearnOutcome {
        q,
        double_tables: double.then_some((qa, qb)),
        episodes: recorder.into_records(),
        steps_total,
        stopped_early,
    })
}

/// The legal actions of every state, `None` when the environment masks nothing.
fn legal_masks<E: Env + ?Sized>(
    env: &E,
    ns: usize,
    na: usize,
) -> Result<Option<Vec<u64>>, LearnError> {
    let full = full_mask(na);
    let masks: Vec<u64> = (0..ns).map(|s| env.legal_actions(s) & full).collect();
    if masks.iter().all(|&m| m == full) {
        return Ok(None);
    }
    if na > 64 {
        return Err(LearnError::Invalid {
            field: "actions",
            message: format!("{na} actions: at most 64 can be masked"),
        });
    }
    if let Some(s) = masks.iter().position(|&m| m == 0) {
        return Err(LearnError::Invalid {
            field: "actions",
            message: format!("state {s} has no legal action"),
        });
    }
    Ok(Some(masks))
}

const Q_LEARNING: u8 = 0;
const SARSA: u8 = 1;
const EXPECTED_SARSA: u8 = 2;
const DOUBLE_Q: u8 = 3;

/// The per-episode constants of the step loop.
struct StepCtx {
    alpha: f64,
    eps: f64,
    gamma: f64,
    max_steps: usize,
}

/// One episode from `start`, the algorithm fixed at compile time (no per-step dispatch).
/// Returns (return, discounted return, steps, terminated, truncated).
#[inline(never)]
fn run_episode<const ALG: u8, E, R>(
    env: &mut E,
    q: &mut QTable,
    qa: &mut QTable,
    qb: &mut QTable,
    start: usize,
    ctx: &StepCtx,
    rng: &mut R,
) -> (f64, f64, usize, bool, bool)
where
    E: Env + ?Sized,
    R: Rng + ?Sized,
{
    let StepCtx {
        alpha,
        eps,
        gamma,
        max_steps,
    } = *ctx;
    let na = q.num_actions();
    let masked = q.is_masked();
    let choose = |q: &QTable, s: usize, rng: &mut R| {
        if masked {
            epsilon_greedy_legal(q.row(s), q.legal(s), eps, rng)
        } else {
            epsilon_greedy(q.row(s), eps, rng)
        }
    };
    let mut s = start;
    let mut a = choose(q, s, rng);
    let mut g = 0.0;
    let mut gd = 0.0;
    let mut disc = 1.0;
    let mut steps = 0usize;
    loop {
        let st = env.step(a, rng);
        steps += 1;
        let r = st.reward;
        g += r;
        gd += disc * r;
        disc *= gamma;
        let s2 = st.next_state;
        let trunc = !st.terminated && (st.truncated || steps >= max_steps);
        let mut next_a = usize::MAX;
        let i = s * na + a;
        match ALG {
            Q_LEARNING => {
                let boot = if st.terminated {
                    0.0
                } else {
                    gamma * q.max(s2)
                };
                let e = q.values_mut();
                e[i] += alpha * (r + boot - e[i]);
            }
            SARSA => {
                let boot = if st.terminated {
                    0.0
                } else {
                    next_a = choose(q, s2, rng);
                    gamma * q.get(s2, next_a)
                };
                let e = q.values_mut();
                e[i] += alpha * (r + boot - e[i]);
            }
            EXPECTED_SARSA => {
                let boot = if st.terminated {
                    0.0
                } else {
                    gamma * expected_value(q.row(s2), q.legal(s2), eps)
                };
                let e = q.values_mut();
                e[i] += alpha * (r + boot - e[i]);
            }
            _ => {
                let (upd, other) = if rng.next_u64() >> 63 == 0 {
                    (&mut *qa, &*qb)
                } else {
                    (&mut *qb, &*qa)
                };
                let boot = if st.terminated {
                    0.0
                } else {
                    gamma * other.get(s2, upd.greedy_action(s2))
                };
                let e = upd.values_mut();
                e[i] += alpha * (r + boot - e[i]);
                q.values_mut()[i] = 0.5 * (qa.values()[i] + qb.values()[i]);
            }
        }
        if st.terminated || trunc {
            return (g, gd, steps, st.terminated, trunc);
        }
        s = s2;
        a = if next_a == usize::MAX {
            choose(q, s, rng)
        } else {
            next_a
        };
    }
}

/// A trajectory of the greedy policy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rollout {
    /// Visited states, the start first (`actions.len() + 1` entries).
    pub states: Vec<usize>,
    /// Actions taken.
    pub actions: Vec<usize>,
    /// Rewards received.
    pub rewards: Vec<f64>,
    /// Ended in a terminal state.
    pub terminated: bool,
    /// Stopped by `max_steps` or by the environment before terminating.
    pub truncated: bool,
}

impl Rollout {
    /// The undiscounted return.
    pub fn total_reward(&self) -> f64 {
        self.rewards.iter().sum()
    }
}

/// Runs the greedy policy of `q` (lowest action on ties, so the path is reproducible) from
/// `env.reset` for at most `max_steps` steps. Panics if `q` is smaller than the environment.
pub fn greedy_rollout<E, R>(env: &mut E, q: &QTable, max_steps: usize, rng: &mut R) -> Rollout
where
    E: Env + ?Sized,
    R: Rng + ?Sized,
{
    let mut s = env.reset(rng);
    let mut out = Rollout {
        states: vec![s],
        actions: Vec::new(),
        rewards: Vec::new(),
        terminated: false,
        truncated: false,
    };
    for _ in 0..max_steps {
        let a = q.greedy_action(s);
        let st = env.step(a, rng);
        out.actions.push(a);
        out.rewards.push(st.reward);
        out.states.push(st.next_state);
        s = st.next_state;
        if st.terminated {
            out.terminated = true;
            return out;
        }
        if st.truncated {
            break;
        }
    }
    out.truncated = true;
    out
}

/// The final ratio of one candidate: the mean of `ratio` over the last `window` episodes (all
/// of them if fewer); `+inf` for no episode or if any of those ratios is infinite.
pub fn final_ratio(records: &[EpisodeRecord], window: usize) -> f64 {
    let w = window.max(1).min(records.len());
    if w == 0 {
        return f64::INFINITY;
    }
    records[records.len() - w..]
        .iter()
        .map(|r| r.ratio)
        .sum::<f64>()
        / w as f64
}

/// One candidate discount factor in [`select_gamma`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GammaCandidate {
    /// The candidate gamma.
    pub gamma: f64,
    /// Its [`final_ratio`].
    pub final_ratio: f64,
    /// `final_ratio <= delta`.
    pub qualifies: bool,
}

/// The result of [`select_gamma`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GammaSelection {
    /// Every candidate, in the order given.
    pub candidates: Vec<GammaCandidate>,
    /// Index (into `candidates`) of the selected gamma, `None` if none qualifies.
    pub selected: Option<usize>,
}

impl GammaSelection {
    /// The selected gamma.
    pub fn selected_gamma(&self) -> Option<f64> {
        self.selected.map(|i| self.candidates[i].gamma)
    }
}

/// The default threshold Delta of the discount-factor selection.
pub const DEFAULT_DELTA: f64 = 0.1;

/// Discount-factor selection (paper eq. 9, docs/model.md §8): for each `(gamma, records)` the final
/// ratio over the last `window` episodes; the selected candidate is the one with the smallest
/// final ratio among those `<= delta` (the first on an exact tie), or none.
pub fn select_gamma(runs: &[(f64, &[EpisodeRecord])], window: usize, delta: f64) -> GammaSelection {
    let candidates: Vec<GammaCandidate> = runs
        .iter()
        .map(|&(gamma, recs)| {
            let f = final_ratio(recs, window);
            GammaCandidate {
                gamma,
                final_ratio: f,
                qualifies: f <= delta,
            }
        })
        .collect();
    let mut selected: Option<usize> = None;
    for (i, c) in candidates.iter().enumerate() {
        if c.qualifies
            && selected.is_none_or(|j| c.final_ratio.total_cmp(&candidates[j].final_ratio).is_lt())
        {
            selected = Some(i);
        }
    }
    GammaSelection {
        candidates,
        selected,
    }
}

#[cfg(test)]
mod thinning_tests {
    use super::*;
    use crate::gallery;
    use rand::SeedableRng;

    #[test]
    fn thinned_records_are_the_full_runs_records_at_the_kept_episodes() {
        let mut cfg = LearnConfig::new(Algorithm::QLearning, 1000);
        cfg.window = 7;
        let run = |every: usize| {
            let mut env = gallery::gridworld(4, 5).unwrap();
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
            let mut seen = 0usize;
            let out = learn_thinned(&mut env, &cfg, every, &mut rng, |_, _| {
                seen += 1;
                ControlFlow::Continue(())
            })
            .unwrap();
            (out, seen)
        };
        let (full, seen_full) = run(1);
        let (thin, seen_thin) = run(64);
        assert_eq!(
            (seen_full, seen_thin),
            (1000, 1000),
            "the observer sees every episode"
        );
        assert_eq!(full.q, thin.q, "learning is untouched");
        assert_eq!(full.episodes.len(), 1000);
        let want: Vec<&EpisodeRecord> = full
            .episodes
            .iter()
            .filter(|r| r.episode % 64 == 0 || r.episode >= 1000 - 7)
            .collect();
        assert_eq!(want.len(), 16 + 7);
        assert_eq!(thin.episodes.len(), want.len());
        for (a, b) in thin.episodes.iter().zip(want) {
            assert_eq!(a, b);
        }
        assert_eq!(
            final_ratio(&thin.episodes, cfg.window),
            final_ratio(&full.episodes, cfg.window)
        );
    }
}

#[cfg(test)]
mod mask_tests {
    use super::*;
    use crate::env::Step;
    use rand::SeedableRng;

    /// States 0 -> 1 -> 2 (terminal). In state 0 action 1 is masked: taken, it would pay 100
    /// (the env panics instead). In state 1 action 0 pays 1 and action 1 pays 0.5, both legal.
    #[derive(Clone)]
    struct Masked {
        s: usize,
    }
    impl Env for Masked {
        fn num_states(&self) -> usize {
            3
        }
        fn num_actions(&self) -> usize {
            2
        }
        fn reset<R: Rng + ?Sized>(&mut self, _rng: &mut R) -> usize {
            self.s = 0;
            0
        }
        fn step<R: Rng + ?Sized>(&mut self, action: usize, _rng: &mut R) -> Step {
            assert!(
                self.legal_actions(self.s) >> action & 1 == 1,
                "masked action taken"
            );
            let (next, reward) = match (self.s, action) {
                (0, _) => (1, 0.0),
                (1, 0) => (2, 1.0),
                _ => (2, 0.5),
            };
            self.s = next;
            Step {
                next_state: next,
                reward,
                terminated: next == 2,
                truncated: false,
            }
        }
        fn legal_actions(&self, state: usize) -> u64 {
            if state == 0 { 0b01 } else { 0b11 }
        }
    }

    #[test]
    fn learners_choose_and_bootstrap_over_legal_actions_only() {
        for alg in Algorithm::ALL {
            let mut cfg = LearnConfig::new(alg, 300);
            cfg.epsilon = Schedule::constant(0.5);
            cfg.gamma = 1.0;
            cfg.q_init = 50.0; // optimistic: an unmasked learner would try action 1 in state 0
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
            let out = learn(&mut Masked { s: 0 }, &cfg, &mut rng, |_| {
                ControlFlow::Continue(())
            })
            .unwrap();
            let q = &out.q;
            assert!(q.is_masked(), "{alg:?}");
            assert_eq!(q.greedy_action(0), 0, "{alg:?}");
            assert_eq!(q.greedy_action(1), 0, "{alg:?}");
            // The masked entry was never updated; Q-learning's value of state 0 is the
            // legal route's 1.
            assert_eq!(q.get(0, 1), 50.0, "{alg:?}");
            if alg == Algorithm::QLearning {
                assert!((q.max(0) - 1.0).abs() < 1e-6, "{}", q.max(0));
            }
        }
    }

    #[test]
    fn legal_epsilon_greedy_is_uniform_over_legal_actions() {
        let row = [0.0, 5.0, 1.0, 9.0];
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(2);
        let mut counts = [0usize; 4];
        for _ in 0..40_000 {
            counts[epsilon_greedy_legal(&row, 0b0110, 1.0, &mut rng)] += 1;
        }
        assert_eq!(counts[0] + counts[3], 0);
        assert!(
            (counts[1] as f64 / 40_000.0 - 0.5).abs() < 0.02,
            "{counts:?}"
        );
        // Greedy over the legal ones: 1 (5.0), not 3 (9.0, masked).
        assert_eq!(epsilon_greedy_legal(&row, 0b0110, 0.0, &mut rng), 1);
        // All legal: the unmasked draw, draw for draw.
        let mut a = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(9);
        let mut b = a.clone();
        for _ in 0..1000 {
            assert_eq!(
                epsilon_greedy_legal(&row, 0b1111, 0.3, &mut a),
                epsilon_greedy(&row, 0.3, &mut b)
            );
        }
    }
}
