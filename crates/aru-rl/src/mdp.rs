//! Finite MDPs: a validated, compact (CSR-like) transition model that dynamic programming
//! reads and that learners sample as an [`Env`].
//!
//! Layout: the transitions of the state-action pair `(s, a)` (flat index `s * A + a`) are the
//! range `offsets[i]..offsets[i + 1]` of three parallel arrays `next: u32`, `prob: f64`,
//! `reward: f64`; the expected reward `r(s, a) = sum p r` is stored once per pair. Memory is
//! `20 bytes * transitions + 12 bytes * S * A + S bytes` (plus the start distribution);
//! a deterministic MDP (one outcome per pair) also keeps a padded successor array of
//! `4 bytes * S * A` for the fast value-iteration sweep.
//! Terminal states are absorbing: they have no transitions and value 0. Transitions of
//! probability 0 are dropped at construction.

use crate::env::{Env, Step};
use rand::{Rng, RngExt};
use serde_json::Value;

/// Probabilities of each state-action pair (and of the start distribution) must sum to 1
/// within this tolerance.
pub const PROB_SUM_TOL: f64 = 1e-9;

/// One transition `(s, a) -> s'` with probability `prob` and reward `reward`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// State the transition leaves.
    pub state: usize,
    /// Action taken.
    pub action: usize,
    /// State the transition reaches.
    pub next_state: usize,
    /// Probability of this outcome given `(state, action)`, in `[0, 1]`.
    pub prob: f64,
    /// Reward of this outcome.
    pub reward: f64,
}

impl Transition {
    /// `(state, action) -> next_state` with probability `prob` and reward `reward`.
    pub const fn new(
        state: usize,
        action: usize,
        next_state: usize,
        prob: f64,
        reward: f64,
    ) -> Self {
        Self {
            state,
            action,
            next_state,
            prob,
            reward,
        }
    }
}

/// A refused MDP: every variant names the offending entry (indices as in the input, e.g.
/// `transitions[17]` is the 18th transition listed).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MdpError {
    /// The input text is empty (or only whitespace).
    #[error("the MDP file is empty")]
    Empty,
    /// The input is not valid JSON.
    #[error("invalid JSON at line {line}, column {column}: {message}")]
    Json {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the JSON parser found.
        message: String,
    },
    /// A field has the wrong type or shape, or is missing or unknown.
    #[error("{path}: {message}")]
    Field {
        /// Where, e.g. `transitions[3][1]` or `states`.
        path: String,
        /// What was expected and what was found.
        message: String,
    },
    /// `states` is 0.
    #[error("states: an MDP needs at least one state")]
    NoStates,
    /// `actions` is 0.
    #[error("actions: an MDP needs at least one action")]
    NoActions,
    /// The MDP is too large for the u32 indices of the compact layout.
    #[error("{what} = {value} exceeds the limit {limit}")]
    TooLarge {
        /// What is too large (`states`, `states * actions`, `transitions`).
        what: &'static str,
        /// Its value.
        value: usize,
        /// The largest allowed.
        limit: usize,
    },
    /// Far fewer transitions than non-terminal state-action pairs (checked for large MDPs
    /// only, before allocating; small ones name the first pair without a transition).
    #[error(
        "{needed} non-terminal state-action pairs need a transition each, but only {found} transitions are listed"
    )]
    TooFewTransitions {
        /// Non-terminal pairs (at least).
        needed: usize,
        /// Transitions listed.
        found: usize,
    },
    /// A state index is out of range.
    #[error("{entry}: state {state} is out of range (states are 0..{num_states})")]
    StateOutOfRange {
        /// The entry, e.g. `transitions[4]` or `terminal[0]`.
        entry: String,
        /// The state index given.
        state: usize,
        /// Number of states.
        num_states: usize,
    },
    /// An action index is out of range.
    #[error("{entry}: action {action} is out of range (actions are 0..{num_actions})")]
    ActionOutOfRange {
        /// The entry.
        entry: String,
        /// The action index given.
        action: usize,
        /// Number of actions.
        num_actions: usize,
    },
    /// A probability is NaN or infinite.
    #[error("{entry}: probability {prob} is not a finite number")]
    NonFiniteProbability {
        /// The entry.
        entry: String,
        /// The value given.
        prob: f64,
    },
    /// A probability is negative.
    #[error("{entry}: probability {prob} is negative")]
    NegativeProbability {
        /// The entry.
        entry: String,
        /// The value given.
        prob: f64,
    },
    /// A probability exceeds 1.
    #[error("{entry}: probability {prob} is greater than 1")]
    ProbabilityAboveOne {
        /// The entry.
        entry: String,
        /// The value given.
        prob: f64,
    },
    /// A reward is NaN or infinite.
    #[error("{entry}: reward {reward} is not a finite number")]
    NonFiniteReward {
        /// The entry.
        entry: String,
        /// The value given.
        reward: f64,
    },
    /// The probabilities of one state-action pair do not sum to 1.
    #[error("(s={state}, a={action}): probabilities sum to {sum}, not 1 (within {PROB_SUM_TOL:e})")]
    ProbabilitySum {
        /// State.
        state: usize,
        /// Action.
        action: usize,
        /// The sum found.
        sum: f64,
    },
    /// A non-terminal state-action pair has no transition.
    #[error("state {state}, action {action} has no transition and {state} is not terminal")]
    MissingTransition {
        /// State.
        state: usize,
        /// Action.
        action: usize,
    },
    /// A transition leaves a terminal (absorbing) state.
    #[error("{entry}: state {state} is terminal (absorbing) and cannot have transitions")]
    TerminalHasTransition {
        /// The entry.
        entry: String,
        /// The terminal state.
        state: usize,
    },
    /// A state is listed twice as terminal.
    #[error("{entry}: state {state} is listed as terminal twice")]
    DuplicateTerminal {
        /// The entry.
        entry: String,
        /// The state.
        state: usize,
    },
    /// The start distribution is empty.
    #[error("start: the start distribution is empty")]
    EmptyStart,
    /// The start distribution does not sum to 1.
    #[error("start: probabilities sum to {sum}, not 1 (within {PROB_SUM_TOL:e})")]
    StartSum {
        /// The sum found.
        sum: f64,
    },
    /// A start state is terminal (an episode would have no step).
    #[error("{entry}: start state {state} is terminal")]
    StartTerminal {
        /// The entry.
        entry: String,
        /// The state.
        state: usize,
    },
}

/// A validated finite MDP (see the module docs for the layout).
///
/// It is also an [`Env`]: `reset` draws a start state from the start distribution and `step`
/// samples a transition of the current state; reaching a terminal state sets `terminated`.
/// The MDP never truncates by itself (learners cut episodes at their `max_steps`).
#[derive(Debug, Clone, PartialEq)]
pub struct FiniteMdp {
    num_states: usize,
    num_actions: usize,
    start: Vec<(usize, f64)>,
    terminal: Vec<bool>,
    offsets: Vec<u32>,
    next: Vec<u32>,
    prob: Vec<f64>,
    reward: Vec<f64>,
    expected_reward: Vec<f64>,
    deterministic: bool,
    /// Deterministic MDPs only (else empty): the successor of every pair `s * A + a`, a
    /// terminal state's pairs pointing to itself (with expected reward 0, so a backup keeps its
    /// value at 0). Lets a value-iteration sweep skip `offsets` and the terminal test.
    det_next: Vec<u32>,
    /// What a trajectory still running at a horizon is charged (finite-horizon objectives
    /// only, [`crate::horizon`]): a crash at the step limit. 0 by default.
    deadline_penalty: f64,
    /// The `Env` cursor: the current state.
    current: usize,
}

fn entry(name: &str, i: usize) -> String {
    format!("{name}[{i}]")
}

impl FiniteMdp {
    /// Builds and validates an MDP. `start` lists `(state, probability)` pairs (summing to 1
    /// within [`PROB_SUM_TOL`]; repeated states add up), `terminal` the absorbing states.
    /// Every non-terminal `(s, a)` needs transitions whose probabilities sum to 1 within
    /// [`PROB_SUM_TOL`]; terminal states must have none. Several transitions may share
    /// `(s, a, s')` (e.g. different rewards). Errors name the first offending entry.
    pub fn new(
        num_states: usize,
        num_actions: usize,
        start: Vec<(usize, f64)>,
        terminal: Vec<usize>,
        transitions: Vec<Transition>,
    ) -> Result<FiniteMdp, MdpError> {
        if num_states == 0 {
            return Err(MdpError::NoStates);
        }
        if num_actions == 0 {
            return Err(MdpError::NoActions);
        }
        let limit = u32::MAX as usize;
        if num_states > limit {
            return Err(MdpError::TooLarge {
                what: "states",
                value: num_states,
                limit,
            });
        }
        let pairs = num_states
            .checked_mul(num_actions)
            .filter(|&p| p < limit)
            .ok_or(MdpError::TooLarge {
                what: "states * actions",
                value: num_states.saturating_mul(num_actions),
                limit: limit - 1,
            })?;
        if transitions.len() > limit {
            return Err(MdpError::TooLarge {
                what: "transitions",
                value: transitions.len(),
                limit,
            });
        }

        // A huge header with few transitions (a typo, or a hostile file) is refused before the
        // per-state arrays are allocated: every non-terminal pair needs a transition.
        let needed = num_states
            .saturating_sub(terminal.len())
            .saturating_mul(num_actions);
        if pairs > 10_000_000 && needed > transitions.len() {
            return Err(MdpError::TooFewTransitions {
                needed,
                found: transitions.len(),
            });
        }
        let mut is_terminal = vec![false; num_states];
        for (i, &s) in terminal.iter().enumerate() {
            if s >= num_states {
                return Err(MdpError::StateOutOfRange {
                    entry: entry("terminal", i),
                    state: s,
                    num_states,
                });
            }
            if is_terminal[s] {
                return Err(MdpError::DuplicateTerminal {
                    entry: entry("terminal", i),
                    state: s,
                });
            }
            is_terminal[s] = true;
        }

        // Start distribution: merge repeated states, keep first-appearance order.
        if start.is_empty() {
            return Err(MdpError::EmptyStart);
        }
        let mut start_merged: Vec<(usize, f64)> = Vec::new();
        let mut sum = 0.0;
        for (i, &(s, p)) in start.iter().enumerate() {
            let e = entry("start", i);
            if s >= num_states {
                return Err(MdpError::StateOutOfRange {
                    entry: e,
                    state: s,
                    num_states,
                });
            }
            check_prob(&e, p)?;
            if p > 0.0 && is_terminal[s] {
                return Err(MdpError::StartTerminal { entry: e, state: s });
            }
            sum += p;
            if p > 0.0 {
                match start_merged.iter_mut().find(|(t, _)| *t == s) {
                    Some(slot) => slot.1 += p,
                    None => start_merged.push((s, p)),
                }
            }
        }
        if sum.is_nan() || (sum - 1.0).abs() > PROB_SUM_TOL {
            return Err(MdpError::StartSum { sum });
        }

        // Validate every transition, then count per pair (CSR build by counting sort).
        let mut counts = vec![0u32; pairs + 1];
        for (i, t) in transitions.iter().enumerate() {
            let e = entry("transitions", i);
            if t.state >= num_states {
                return Err(MdpError::StateOutOfRange {
                    entry: e,
                    state: t.state,
                    num_states,
                });
            }
            if t.action >= num_actions {
                return Err(MdpError::ActionOutOfRange {
                    entry: e,
                    action: t.action,
                    num_actions,
                });
            }
            if t.next_state >= num_states {
                return Err(MdpError::StateOutOfRange {
                    entry: e,
                    state: t.next_state,
                    num_states,
                });
            }
            check_prob(&e, t.prob)?;
            if !t.reward.is_finite() {
                return Err(MdpError::NonFiniteReward {
                    entry: e,
                    reward: t.reward,
                });
            }
            if is_terminal[t.state] {
                return Err(MdpError::TerminalHasTransition {
                    entry: e,
                    state: t.state,
                });
            }
            if t.prob > 0.0 {
                counts[t.state * num_actions + t.action + 1] += 1;
            }
        }
        for i in 0..pairs {
            counts[i + 1] += counts[i];
        }
        let offsets = counts;
        let kept = offsets[pairs] as usize;
        let mut fill: Vec<u32> = offsets[..pairs].to_vec();
        let mut next = vec![0u32; kept];
        let mut prob = vec![0.0f64; kept];
        let mut reward = vec![0.0f64; kept];
        for t in transitions.iter().filter(|t| t.prob > 0.0) {
            let i = t.state * num_actions + t.action;
            let j = fill[i] as usize;
            fill[i] += 1;
            next[j] = t.next_state as u32;
            prob[j] = t.prob;
            reward[j] = t.reward;
        }
        drop(fill);

        let mut expected_reward = vec![0.0f64; pairs];
        let mut deterministic = true;
        for (s, &term) in is_terminal.iter().enumerate() {
            if term {
                continue;
            }
            for a in 0..num_actions {
                let i = s * num_actions + a;
                let (lo, hi) = (offsets[i] as usize, offsets[i + 1] as usize);
                if lo == hi {
                    // No transition with p > 0: either none listed or all zero.
                    let listed: f64 = transitions
                        .iter()
                        .filter(|t| t.state == s && t.action == a)
                        .map(|t| t.prob)
                        .sum();
                    if transitions.iter().any(|t| t.state == s && t.action == a) {
                        return Err(MdpError::ProbabilitySum {
                            state: s,
                            action: a,
                            sum: listed,
                        });
                    }
                    return Err(MdpError::MissingTransition {
                        state: s,
                        action: a,
                    });
                }
                let p_sum: f64 = prob[lo..hi].iter().sum();
                if p_sum.is_nan() || (p_sum - 1.0).abs() > PROB_SUM_TOL {
                    return Err(MdpError::ProbabilitySum {
                        state: s,
                        action: a,
                        sum: p_sum,
                    });
                }
                expected_reward[i] = (lo..hi).map(|j| prob[j] * reward[j]).sum();
                if hi - lo != 1 {
                    deterministic = false;
                }
            }
        }
        let det_next = if deterministic {
            (0..pairs)
                .map(|i| {
                    let j = offsets[i] as usize;
                    if j == offsets[i + 1] as usize {
                        (i / num_actions) as u32
                    } else {
                        next[j]
                    }
                })
                .collect()
        } else {
            Vec::new()
        };
        let current = start_merged[0].0;
        Ok(FiniteMdp {
            num_states,
            num_actions,
            start: start_merged,
            terminal: is_terminal,
            offsets,
            next,
            prob,
            reward,
            expected_reward,
            deterministic,
            det_next,
            deadline_penalty: 0.0,
            current,
        })
    }

    /// The same MDP with a trajectory still running at a horizon charged `penalty` (finite
    /// nonnegative; [`crate::horizon`]'s objectives subtract it, the discounted ones ignore it).
    pub fn with_deadline_penalty(mut self, penalty: f64) -> Self {
        self.deadline_penalty = if penalty.is_finite() {
            penalty.max(0.0)
        } else {
            0.0
        };
        self
    }

    /// What a trajectory still running at a horizon is charged.
    pub fn deadline_penalty(&self) -> f64 {
        self.deadline_penalty
    }

    /// Parses the JSON file format
    /// `{"states": S, "actions": A, "start": s0 or [[s, p], ...], "terminal": [s, ...],
    /// "transitions": [[s, a, s_next, prob, reward], ...]}` and validates it as [`FiniteMdp::new`]
    /// does. `terminal` may be omitted (no terminal state); an optional `"comment"` (any value) is
    /// ignored; any other key is refused (it is probably a typo).
    pub fn from_json_str(text: &str) -> Result<FiniteMdp, MdpError> {
        if text.trim().is_empty() {
            return Err(MdpError::Empty);
        }
        let root: Value = serde_json::from_str(text).map_err(|e| MdpError::Json {
            line: e.line(),
            column: e.column(),
            message: strip_position(&e.to_string()),
        })?;
        let obj = root
            .as_object()
            .ok_or_else(|| field("(top level)", "expected a JSON object", &root))?;
        for k in obj.keys() {
            if !matches!(
                k.as_str(),
                "states" | "actions" | "start" | "terminal" | "transitions" | "comment"
            ) {
                return Err(MdpError::Field {
                    path: k.clone(),
                    message: "unknown key (expected states, actions, start, terminal, transitions, comment)".into(),
                });
            }
        }
        let get = |k: &str| {
            obj.get(k).ok_or_else(|| MdpError::Field {
                path: k.into(),
                message: "missing".into(),
            })
        };
        let num_states = json_index(get("states")?, "states", "number of states")?;
        let num_actions = json_index(get("actions")?, "actions", "number of actions")?;
        let start_v = get("start")?;
        let start = match start_v {
            Value::Array(items) => {
                let mut out = Vec::with_capacity(items.len());
                for (i, it) in items.iter().enumerate() {
                    let p = entry("start", i);
                    let pair = it
                        .as_array()
                        .filter(|a| a.len() == 2)
                        .ok_or_else(|| field(&p, "expected [state, probability]", it))?;
                    let s = json_index(&pair[0], &format!("{p}[0]"), "state")?;
                    let pr = json_number(&pair[1], &format!("{p}[1]"), "probability")?;
                    out.push((s, pr));
                }
                out
            }
            other => vec![(
                json_index(other, "start", "start state or [[state, probability], ...]")?,
                1.0,
            )],
        };
        let terminal = match obj.get("terminal") {
            None => Vec::new(),
            Some(Value::Array(items)) => items
                .iter()
                .enumerate()
                .map(|(i, v)| json_index(v, &entry("terminal", i), "state"))
                .collect::<Result<Vec<_>, _>>()?,
            Some(other) => return Err(field("terminal", "expected an array of states", other)),
        };
        let tv = get("transitions")?;
        let items = tv.as_array().ok_or_else(|| {
            field(
                "transitions",
                "expected an array of [s, a, s_next, prob, reward]",
                tv,
            )
        })?;
        let mut transitions = Vec::with_capacity(items.len());
        for (i, it) in items.iter().enumerate() {
            let p = entry("transitions", i);
            let t = it
                .as_array()
                .filter(|a| a.len() == 5)
                .ok_or_else(|| field(&p, "expected [s, a, s_next, prob, reward]", it))?;
            transitions.push(Transition {
                state: json_index(&t[0], &format!("{p}[0]"), "state")?,
                action: json_index(&t[1], &format!("{p}[1]"), "action")?,
                next_state: json_index(&t[2], &format!("{p}[2]"), "next state")?,
                prob: json_number(&t[3], &format!("{p}[3]"), "probability")?,
                reward: json_number(&t[4], &format!("{p}[4]"), "reward")?,
            });
        }
        FiniteMdp::new(num_states, num_actions, start, terminal, transitions)
    }

    /// Number of states.
    pub fn num_states(&self) -> usize {
        self.num_states
    }
    /// Number of actions.
    pub fn num_actions(&self) -> usize {
        self.num_actions
    }
    /// Number of stored transitions (those of probability > 0).
    pub fn num_transitions(&self) -> usize {
        self.next.len()
    }
    /// The start distribution `(state, probability)` (repeated states merged).
    pub fn start(&self) -> &[(usize, f64)] {
        &self.start
    }
    /// Whether `state` is terminal (absorbing). Panics if `state >= num_states()`.
    pub fn is_terminal(&self, state: usize) -> bool {
        self.terminal[state]
    }
    /// Whether every non-terminal `(s, a)` has exactly one outcome.
    pub fn is_deterministic(&self) -> bool {
        self.deterministic
    }
    /// Expected reward `r(s, a) = sum_{s'} p(s' | s, a) r(s, a, s')` (0 for terminal states).
    pub fn expected_reward(&self, state: usize, action: usize) -> f64 {
        self.expected_reward[state * self.num_actions + action]
    }
    /// All expected rewards, row-major `s * A + a`.
    pub fn expected_rewards(&self) -> &[f64] {
        &self.expected_reward
    }
    /// The outcomes of `(state, action)`: iterator of `(next_state, prob, reward)`.
    pub fn outcomes(
        &self,
        state: usize,
        action: usize,
    ) -> impl Iterator<Item = (usize, f64, f64)> + '_ {
        let i = state * self.num_actions + action;
        (self.offsets[i] as usize..self.offsets[i + 1] as usize)
            .map(move |j| (self.next[j] as usize, self.prob[j], self.reward[j]))
    }
    /// Every stored transition, ordered by `(state, action)`.
    pub fn transitions(&self) -> impl Iterator<Item = Transition> + '_ {
        (0..self.num_states).flat_map(move |s| {
            (0..self.num_actions).flat_map(move |a| {
                self.outcomes(s, a).map(move |(n, p, r)| Transition {
                    state: s,
                    action: a,
                    next_state: n,
                    prob: p,
                    reward: r,
                })
            })
        })
    }
    /// Heap bytes held by the model (excluding the `Vec` headers).
    pub fn memory_bytes(&self) -> usize {
        self.offsets.len() * 4
            + self.next.len() * 4
            + self.prob.len() * 8
            + self.reward.len() * 8
            + self.expected_reward.len() * 8
            + self.det_next.len() * 4
            + self.terminal.len()
            + self.start.len() * 16
    }

    /// Samples one outcome of `(state, action)`: `(next_state, reward)`. A terminal state
    /// stays where it is with reward 0. Draws one uniform number only when the pair has more
    /// than one outcome. Panics if `state` or `action` is out of range.
    #[inline]
    pub fn sample<R: Rng + ?Sized>(
        &self,
        state: usize,
        action: usize,
        rng: &mut R,
    ) -> (usize, f64) {
        assert!(action < self.num_actions, "action {action} out of range");
        let i = state * self.num_actions + action;
        let (lo, hi) = (self.offsets[i] as usize, self.offsets[i + 1] as usize);
        if hi == lo {
            return (state, 0.0);
        }
        if hi - lo == 1 {
            return (self.next[lo] as usize, self.reward[lo]);
        }
        let u: f64 = rng.random();
        let mut acc = 0.0;
        for j in lo..hi - 1 {
            acc += self.prob[j];
            if u < acc {
                return (self.next[j] as usize, self.reward[j]);
            }
        }
        (self.next[hi - 1] as usize, self.reward[hi - 1])
    }

    /// Samples a start state.
    pub fn sample_start<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        if self.start.len() == 1 {
            return self.start[0].0;
        }
        let u: f64 = rng.random();
        let mut acc = 0.0;
        for &(s, p) in &self.start[..self.start.len() - 1] {
            acc += p;
            if u < acc {
                return s;
            }
        }
        self.start[self.start.len() - 1].0
    }

    // Raw CSR access for the solvers.
    pub(crate) fn raw(&self) -> RawMdp<'_> {
        RawMdp {
            num_actions: self.num_actions,
            terminal: &self.terminal,
            offsets: &self.offsets,
            next: &self.next,
            prob: &self.prob,
            expected_reward: &self.expected_reward,
            deterministic: self.deterministic,
            det_next: &self.det_next,
        }
    }
}

/// Borrowed CSR arrays for the solvers.
pub(crate) struct RawMdp<'a> {
    pub num_actions: usize,
    pub terminal: &'a [bool],
    pub offsets: &'a [u32],
    pub next: &'a [u32],
    pub prob: &'a [f64],
    pub expected_reward: &'a [f64],
    pub deterministic: bool,
    pub det_next: &'a [u32],
}

impl Env for FiniteMdp {
    fn num_states(&self) -> usize {
        self.num_states
    }
    fn num_actions(&self) -> usize {
        self.num_actions
    }
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> usize {
        self.current = self.sample_start(rng);
        self.current
    }
    #[inline]
    fn step<R: Rng + ?Sized>(&mut self, action: usize, rng: &mut R) -> Step {
        let s = self.current;
        if self.terminal[s] {
            return Step {
                next_state: s,
                reward: 0.0,
                terminated: true,
                truncated: false,
            };
        }
        let (next_state, reward) = self.sample(s, action, rng);
        self.current = next_state;
        Step {
            next_state,
            reward,
            terminated: self.terminal[next_state],
            truncated: false,
        }
    }
}

fn check_prob(e: &str, p: f64) -> Result<(), MdpError> {
    if !p.is_finite() {
        return Err(MdpError::NonFiniteProbability {
            entry: e.to_string(),
            prob: p,
        });
    }
    if p < 0.0 {
        return Err(MdpError::NegativeProbability {
            entry: e.to_string(),
            prob: p,
        });
    }
    if p > 1.0 + PROB_SUM_TOL {
        return Err(MdpError::ProbabilityAboveOne {
            entry: e.to_string(),
            prob: p,
        });
    }
    Ok(())
}

fn describe(v: &Value) -> String {
    let s = match v {
        Value::Null => "null".to_string(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => n.to_string(),
        Value::String(s) => format!("the string {s:?}"),
        Value::Array(a) => format!("an array of {} items", a.len()),
        Value::Object(_) => "an object".to_string(),
    };
    if s.len() > 60 {
        format!("{}...", &s[..s.floor_char_boundary(60)])
    } else {
        s
    }
}

fn field(path: &str, expected: &str, found: &Value) -> MdpError {
    MdpError::Field {
        path: path.to_string(),
        message: format!("{expected}, found {}", describe(found)),
    }
}

fn json_index(v: &Value, path: &str, what: &str) -> Result<usize, MdpError> {
    v.as_u64()
        .and_then(|u| usize::try_from(u).ok())
        .ok_or_else(|| {
            field(
                path,
                &format!("expected a non-negative integer ({what})"),
                v,
            )
        })
}

fn json_number(v: &Value, path: &str, what: &str) -> Result<f64, MdpError> {
    v.as_f64()
        .ok_or_else(|| field(path, &format!("expected a number ({what})"), v))
}

fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    const TWO: &str = r#"{"states": 2, "actions": 2, "start": 0, "terminal": [1],
        "transitions": [[0, 0, 0, 1.0, 0.0], [0, 1, 1, 0.5, 2.0], [0, 1, 0, 0.5, -1.0]]}"#;

    #[test]
    fn parses_and_computes_expected_rewards() {
        let m = FiniteMdp::from_json_str(TWO).unwrap();
        assert_eq!(
            (m.num_states(), m.num_actions(), m.num_transitions()),
            (2, 2, 3)
        );
        assert_eq!(m.start(), &[(0, 1.0)]);
        assert!(m.is_terminal(1) && !m.is_terminal(0));
        assert_eq!(m.expected_reward(0, 0), 0.0);
        assert_eq!(m.expected_reward(0, 1), 0.5);
        assert!(!m.is_deterministic());
        assert_eq!(m.transitions().count(), 3);
    }

    #[test]
    fn start_distribution_form() {
        let m = FiniteMdp::from_json_str(
            r#"{"states": 3, "actions": 1, "start": [[0, 0.25], [1, 0.75], [0, 0.0]],
            "terminal": [2], "transitions": [[0,0,2,1,0],[1,0,2,1,0]]}"#,
        )
        .unwrap();
        assert_eq!(m.start(), &[(0, 0.25), (1, 0.75)]);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let n = 20000;
        let ones = (0..n).filter(|_| m.sample_start(&mut rng) == 1).count();
        let f = ones as f64 / n as f64;
        assert!((f - 0.75).abs() < 0.02, "{f}");
    }

    #[test]
    fn sampling_frequencies_match_probabilities() {
        let mut m = FiniteMdp::from_json_str(TWO).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let n = 40000;
        let mut term = 0;
        for _ in 0..n {
            m.reset(&mut rng);
            let st = m.step(1, &mut rng);
            if st.terminated {
                assert_eq!((st.next_state, st.reward), (1, 2.0));
                term += 1;
            } else {
                assert_eq!((st.next_state, st.reward), (0, -1.0));
            }
            assert!(!st.truncated);
        }
        let f = term as f64 / n as f64;
        // 5 sigma of a binomial(40000, 0.5) is 0.0125.
        assert!((f - 0.5).abs() < 0.0125, "{f}");
    }

    fn err(json: &str) -> String {
        FiniteMdp::from_json_str(json).unwrap_err().to_string()
    }

    #[test]
    fn refuses_every_malformed_file() {
        let cases: &[(&str, &str)] = &[
            ("", "empty"),
            ("   \n", "empty"),
            ("{", "invalid JSON at line 1"),
            ("[1,2]", "(top level): expected a JSON object"),
            (
                r#"{"actions":1,"start":0,"transitions":[]}"#,
                "states: missing",
            ),
            (
                r#"{"states":1,"start":0,"transitions":[]}"#,
                "actions: missing",
            ),
            (
                r#"{"states":1,"actions":1,"transitions":[]}"#,
                "start: missing",
            ),
            (
                r#"{"states":1,"actions":1,"start":0}"#,
                "transitions: missing",
            ),
            (
                r#"{"states":0,"actions":1,"start":0,"transitions":[]}"#,
                "at least one state",
            ),
            (
                r#"{"states":1,"actions":0,"start":0,"transitions":[]}"#,
                "at least one action",
            ),
            (
                r#"{"states":-1,"actions":1,"start":0,"transitions":[]}"#,
                "states: expected a non-negative integer",
            ),
            (
                r#"{"states":1.5,"actions":1,"start":0,"transitions":[]}"#,
                "states: expected a non-negative integer",
            ),
            (
                r#"{"states":"2","actions":1,"start":0,"transitions":[]}"#,
                "the string \"2\"",
            ),
            (
                r#"{"states":1,"actions":1,"start":0,"transitions":[],"gama":1}"#,
                "gama: unknown key",
            ),
            (
                r#"{"states":1,"actions":1,"start":0,"transitions":{}}"#,
                "transitions: expected an array",
            ),
            (
                r#"{"states":1,"actions":1,"start":0,"terminal":3,"transitions":[]}"#,
                "terminal: expected an array",
            ),
            (
                r#"{"states":1,"actions":1,"start":0,"transitions":[[0,0,0,1]]}"#,
                "transitions[0]: expected [s, a, s_next, prob, reward]",
            ),
            (
                r#"{"states":1,"actions":1,"start":0,"transitions":[[0,0,0,1,"x"]]}"#,
                "transitions[0][4]: expected a number (reward)",
            ),
            (
                r#"{"states":1,"actions":1,"start":0,"transitions":[[0,0,0,null,0]]}"#,
                "transitions[0][3]: expected a number (probability), found null",
            ),
            (
                r#"{"states":2,"actions":1,"start":0,"terminal":[1],"transitions":[[0,0,1,1,0],[0,0,5,0,0]]}"#,
                "transitions[1]: state 5 is out of range (states are 0..2)",
            ),
            (
                r#"{"states":2,"actions":1,"start":0,"terminal":[1],"transitions":[[0,1,1,1,0]]}"#,
                "transitions[0]: action 1 is out of range (actions are 0..1)",
            ),
            (
                r#"{"states":2,"actions":1,"start":0,"terminal":[1],"transitions":[[0,0,1,1.2,0],[0,0,0,-0.2,0]]}"#,
                "transitions[0]: probability 1.2 is greater than 1",
            ),
            (
                r#"{"states":2,"actions":1,"start":0,"terminal":[1],"transitions":[[0,0,1,0.9,0],[0,0,0,-0.2,0]]}"#,
                "transitions[1]: probability -0.2 is negative",
            ),
            (
                r#"{"states":2,"actions":1,"start":0,"terminal":[1],"transitions":[[0,0,1,0.9,0]]}"#,
                "(s=0, a=0): probabilities sum to 0.9, not 1 (within 1e-9)",
            ),
            (
                r#"{"states":2,"actions":1,"start":0,"terminal":[1],"transitions":[[0,0,1,0,0]]}"#,
                "(s=0, a=0): probabilities sum to 0, not 1",
            ),
            (
                r#"{"states":3,"actions":2,"start":0,"terminal":[2],"transitions":[[0,0,2,1,0],[0,1,2,1,0],[1,1,2,1,0]]}"#,
                "state 1, action 0 has no transition and 1 is not terminal",
            ),
            (
                r#"{"states":2,"actions":1,"start":0,"terminal":[1],"transitions":[[0,0,1,1,0],[1,0,1,1,0]]}"#,
                "transitions[1]: state 1 is terminal",
            ),
            (
                r#"{"states":2,"actions":1,"start":0,"terminal":[1,1],"transitions":[[0,0,1,1,0]]}"#,
                "terminal[1]: state 1 is listed as terminal twice",
            ),
            (
                r#"{"states":2,"actions":1,"start":0,"terminal":[2],"transitions":[[0,0,1,1,0]]}"#,
                "terminal[0]: state 2 is out of range",
            ),
            (
                r#"{"states":2,"actions":1,"start":1,"terminal":[1],"transitions":[[0,0,1,1,0]]}"#,
                "start[0]: start state 1 is terminal",
            ),
            (
                r#"{"states":2,"actions":1,"start":7,"terminal":[1],"transitions":[[0,0,1,1,0]]}"#,
                "start[0]: state 7 is out of range",
            ),
            (
                r#"{"states":2,"actions":1,"start":[],"terminal":[1],"transitions":[[0,0,1,1,0]]}"#,
                "start distribution is empty",
            ),
            (
                r#"{"states":2,"actions":1,"start":[[0,0.5]],"terminal":[1],"transitions":[[0,0,1,1,0]]}"#,
                "start: probabilities sum to 0.5",
            ),
            (
                r#"{"states":2,"actions":1,"start":[[0]],"terminal":[1],"transitions":[[0,0,1,1,0]]}"#,
                "start[0]: expected [state, probability]",
            ),
            (
                r#"{"states":2,"actions":1,"start":[[0,"a"]],"terminal":[1],"transitions":[[0,0,1,1,0]]}"#,
                "start[0][1]: expected a number",
            ),
            (
                r#"{"states":2,"actions":1,"start":[[0,-1],[0,2]],"terminal":[1],"transitions":[[0,0,1,1,0]]}"#,
                "start[0]: probability -1 is negative",
            ),
            (
                r#"{"states":2,"actions":1,"start":0,"terminal":[1],"transitions":[[0,0,1,1,1e400]]}"#,
                "invalid JSON",
            ),
            (
                r#"{"states":5000000000,"actions":1,"start":0,"transitions":[]}"#,
                "states = 5000000000 exceeds the limit 4294967295",
            ),
            (
                r#"{"states":400000000,"actions":4,"start":0,"terminal":[1],"transitions":[[0,0,1,1,0]]}"#,
                "1599999996 non-terminal state-action pairs need a transition each, but only 1 transitions are listed",
            ),
        ];
        for (json, want) in cases {
            let got = err(json);
            assert!(
                got.contains(want),
                "input {json}\nwant `{want}`\ngot  `{got}`"
            );
        }
    }

    #[test]
    fn constructor_refuses_nan_and_inf() {
        let e = FiniteMdp::new(
            2,
            1,
            vec![(0, 1.0)],
            vec![1],
            vec![Transition::new(0, 0, 1, f64::NAN, 0.0)],
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "transitions[0]: probability NaN is not a finite number"
        );
        let e = FiniteMdp::new(
            2,
            1,
            vec![(0, 1.0)],
            vec![1],
            vec![Transition::new(0, 0, 1, 1.0, f64::NAN)],
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "transitions[0]: reward NaN is not a finite number"
        );
        let e = FiniteMdp::new(
            2,
            1,
            vec![(0, 1.0)],
            vec![1],
            vec![Transition::new(0, 0, 1, 1.0, f64::INFINITY)],
        )
        .unwrap_err();
        assert!(e.to_string().contains("reward inf"));
        let e = FiniteMdp::new(
            2,
            1,
            vec![(0, f64::NAN)],
            vec![1],
            vec![Transition::new(0, 0, 1, 1.0, 0.0)],
        )
        .unwrap_err();
        assert!(e.to_string().contains("start[0]: probability NaN"));
        let ts: Vec<_> = (0..17)
            .map(|_| Transition::new(0, 0, 1, 1.0 / 17.0, 0.0))
            .chain([Transition::new(0, 0, 1, -0.2, 0.0)])
            .collect();
        let e = FiniteMdp::new(2, 1, vec![(0, 1.0)], vec![1], ts).unwrap_err();
        assert_eq!(
            e.to_string(),
            "transitions[17]: probability -0.2 is negative"
        );
    }

    #[test]
    fn sum_tolerance_is_1e_9() {
        let mk = |d: f64| {
            FiniteMdp::new(
                2,
                1,
                vec![(0, 1.0)],
                vec![1],
                vec![
                    Transition::new(0, 0, 1, 0.5, 0.0),
                    Transition::new(0, 0, 0, 0.5 + d, 0.0),
                ],
            )
        };
        assert!(mk(5e-10).is_ok());
        assert!(mk(-5e-10).is_ok());
        assert!(matches!(
            mk(2e-9),
            Err(MdpError::ProbabilitySum {
                state: 0,
                action: 0,
                ..
            })
        ));
    }

    #[test]
    fn memory_is_proportional_to_transitions() {
        let m = FiniteMdp::from_json_str(TWO).unwrap();
        // 5 offsets * 4 + 3 * (4 + 8 + 8) + 4 pairs * 8 + 2 terminal flags + 1 start * 16
        assert_eq!(m.memory_bytes(), 20 + 60 + 32 + 2 + 16);
    }
}
