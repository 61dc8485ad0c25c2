//! Dynamic programming on a known [`FiniteMdp`]: value iteration, policy iteration, policy
//! evaluation, Q from V, greedy policies, and the properness check that makes gamma = 1 safe.
//!
//! Conventions: terminal states are absorbing with value 0; `V(s) = max_a Q(s, a)` with
//! `Q(s, a) = r(s, a) + gamma * sum_{s'} p(s' | s, a) V(s')` and `r(s, a)` the expected reward.
//! gamma must lie in [0, 1]. gamma = 1 (undiscounted, a stochastic shortest-path problem) is
//! accepted when every policy reaches a terminal state with probability 1 ([`improper_state`]
//! is `None`), or, more generally, under the standard SSP conditions (Bertsekas & Tsitsiklis
//! 1996, §2.1) checked by [`gamma_one_obstacle`]: from every state some policy can terminate,
//! and every way of staying forever among non-terminal states earns a strictly negative
//! expected reward per step (so such policies have return -inf and can never be optimal, as
//! in a gridworld with a -1 step cost and walls). Both make V* finite and value and policy
//! iteration converge. Every iterative method is capped by `max_iterations` and reports
//! non-convergence as an error; nothing loops forever.

use crate::mdp::{FiniteMdp, RawMdp};
use crate::qtable::QTable;
use serde::Serialize;

/// Relative tolerance under which two action values count as tied when a DP policy is
/// extracted: the lowest action among those with `Q >= max - DP_TIE_TOL * max(1, |max|)` wins.
/// (Value and policy iteration compute the same Q by different roundings; this makes them pick
/// the same action on true ties.)
pub const DP_TIE_TOL: f64 = 1e-9;

/// Policy evaluations by direct solve are used up to this many states (dense LU, `O(S^3)`).
pub const EXACT_EVALUATION_MAX_STATES: usize = 600;

/// How a value-iteration sweep updates the values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sweep {
    /// In place, states in index order: each update already uses this sweep's new values.
    /// Converges to the same fixpoint (the Bellman operator and its Gauss-Seidel form share
    /// it) and usually in fewer sweeps.
    GaussSeidel,
    /// In place, alternating the index order: forward on even sweeps, backward on odd ones
    /// (symmetric Gauss-Seidel). Values then flow both ways along the state numbering in one
    /// pair of sweeps, which on gridworld-like numberings cuts the sweeps from ~ the diameter
    /// to a handful. Same fixpoint. The default.
    Symmetric,
    /// Synchronous (`V_{k+1} = T V_k`); the residual is then exactly the Bellman residual
    /// `||T V_k - V_k||_inf`.
    Jacobi,
}

/// How policy iteration evaluates each policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Evaluation {
    /// Direct linear solve when `S <= EXACT_EVALUATION_MAX_STATES`, iterative otherwise.
    Auto,
    /// Solve `(I - gamma P_pi) v = r_pi` exactly (dense LU with partial pivoting).
    Exact,
    /// Gauss-Seidel sweeps of the policy's Bellman operator until the change is `<= tol`.
    Iterative,
}

/// Options of the DP solvers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DpOptions {
    /// Discount factor in [0, 1].
    pub gamma: f64,
    /// Stop when the largest change of a value in one sweep is `<= tol * max(1, max_s |V(s)|)`
    /// (> 0; relative for large values, whose rounding would otherwise never let the change
    /// fall below an absolute tolerance).
    pub tol: f64,
    /// Cap on sweeps (value iteration, each iterative policy evaluation) and on policy
    /// improvements; exceeding it is [`DpError::NotConverged`].
    pub max_iterations: usize,
    /// Sweep kind of value iteration and iterative policy evaluation.
    pub sweep: Sweep,
    /// Policy-evaluation method of policy iteration and [`evaluate_policy`].
    pub evaluation: Evaluation,
}

impl DpOptions {
    /// gamma with the defaults: tol 1e-10, at most 1,000,000 iterations, symmetric Gauss-Seidel sweeps,
    /// automatic evaluation.
    pub fn new(gamma: f64) -> DpOptions {
        DpOptions {
            gamma,
            tol: 1e-10,
            max_iterations: 1_000_000,
            sweep: Sweep::Symmetric,
            evaluation: Evaluation::Auto,
        }
    }
}

/// A refused or failed DP computation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DpError {
    /// gamma outside [0, 1] or not finite.
    #[error("gamma = {gamma} is outside [0, 1]")]
    GammaOutOfRange {
        /// The value given.
        gamma: f64,
    },
    /// tol not a finite number > 0.
    #[error("tol = {tol} must be a finite number > 0")]
    BadTolerance {
        /// The value given.
        tol: f64,
    },
    /// gamma = 1 but no policy reaches a terminal state from `state`.
    #[error(
        "gamma = 1 needs a terminal state to be reachable, but from state {state} no policy ever reaches one; use gamma < 1"
    )]
    CannotTerminate {
        /// The lowest such state.
        state: usize,
    },
    /// gamma = 1 but some policy can stay among non-terminal states forever without paying
    /// for it: in `state`, `action` keeps the process among such states with expected reward
    /// `reward >= 0`.
    #[error(
        "gamma = 1 needs every policy to reach a terminal state or to pay for not doing so, but from state {state} action {action} can repeat forever among non-terminal states with expected reward {reward} >= 0 (returns may be infinite); use gamma < 1"
    )]
    ImproperForGammaOne {
        /// The lowest such state.
        state: usize,
        /// The lowest such action in it.
        action: usize,
        /// Its expected reward.
        reward: f64,
    },
    /// gamma = 1 but a cycle that a policy can repeat forever earns `total >= 0` per round.
    #[error(
        "gamma = 1 needs every cycle that a policy can repeat forever to lose reward, but the cycle through states {states:?} (actions {actions:?}) earns {total} >= 0 per round, so returns may be infinite; use gamma < 1"
    )]
    NonNegativeCycle {
        /// The cycle's states, in order.
        states: Vec<usize>,
        /// The action taken in each.
        actions: Vec<usize>,
        /// Its total reward per round.
        total: f64,
    },
    /// gamma = 1 and the policy being evaluated never terminates from `state`.
    #[error(
        "gamma = 1 needs the policy to reach a terminal state, but from state {state} it never does; use gamma < 1"
    )]
    ImproperPolicy {
        /// A state (the lowest) from which the policy never terminates.
        state: usize,
    },
    /// The iteration cap was reached.
    #[error(
        "{what} did not converge in {iterations} iterations (last change {residual:e}, tol {tol:e})"
    )]
    NotConverged {
        /// Which computation.
        what: &'static str,
        /// Iterations done.
        iterations: usize,
        /// The last change.
        residual: f64,
        /// The tolerance asked.
        tol: f64,
    },
    /// A policy or value vector has the wrong length.
    #[error("{what} has {len} entries, the MDP has {num_states} states")]
    WrongLength {
        /// `policy` or `values`.
        what: &'static str,
        /// Its length.
        len: usize,
        /// Number of states.
        num_states: usize,
    },
    /// A policy picks an action out of range.
    #[error("policy[{state}] = {action} is out of range (actions are 0..{num_actions})")]
    ActionOutOfRange {
        /// The state.
        state: usize,
        /// The action.
        action: usize,
        /// Number of actions.
        num_actions: usize,
    },
}

/// Which solver produced a [`Solution`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// [`value_iteration`].
    ValueIteration,
    /// [`policy_iteration`].
    PolicyIteration,
}

impl Method {
    /// `value-iteration` or `policy-iteration`.
    pub fn name(self) -> &'static str {
        match self {
            Method::ValueIteration => "value-iteration",
            Method::PolicyIteration => "policy-iteration",
        }
    }
}

/// The result of a DP solve.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// The solver.
    pub method: Method,
    /// Discount factor used.
    pub gamma: f64,
    /// Value iteration: sweeps; policy iteration: policy-improvement steps (evaluations).
    pub iterations: usize,
    /// Policy iteration: total sweeps of the iterative evaluations (0 when solved exactly);
    /// value iteration: equal to `iterations`.
    pub sweeps: usize,
    /// Value iteration: the last sweep's largest change; policy iteration: the last
    /// evaluation's (0 when solved exactly).
    pub residual: f64,
    /// Optimal values `V*(s)` (0 at terminal states).
    pub values: Vec<f64>,
    /// A greedy optimal policy (lowest action on ties within [`DP_TIE_TOL`]); terminal states get 0.
    pub policy: Vec<usize>,
    /// `Q*(s, a)` from `values`.
    pub q: QTable,
}

impl Solution {
    /// Expected return from the start distribution, `sum_s p0(s) V*(s)`.
    pub fn start_value(&self, mdp: &FiniteMdp) -> f64 {
        start_value(mdp, &self.values)
    }
}

fn check(opts: &DpOptions) -> Result<(), DpError> {
    if !(0.0..=1.0).contains(&opts.gamma) {
        return Err(DpError::GammaOutOfRange { gamma: opts.gamma });
    }
    if !(opts.tol.is_finite() && opts.tol > 0.0) {
        return Err(DpError::BadTolerance { tol: opts.tol });
    }
    Ok(())
}

fn check_proper(mdp: &FiniteMdp, gamma: f64) -> Result<(), DpError> {
    match gamma_one_obstacle(mdp) {
        Some(e) if gamma >= 1.0 => Err(e),
        _ => Ok(()),
    }
}

/// Why gamma = 1 is unsafe on `mdp`, or `None` when it is safe (a proper stochastic
/// shortest-path problem):
///
/// * [`DpError::CannotTerminate`] if from some state no policy reaches a terminal state;
/// * with deterministic transitions, [`DpError::NonNegativeCycle`] if some cycle a policy can
///   repeat forever among non-terminal states earns a total reward `>= 0` per round (found as
///   the cycle of largest mean reward, Howard's policy iteration for the maximum cycle mean);
///   when every such cycle loses reward, every policy that never terminates has return
///   `-inf`, so `V*` is finite and value and policy iteration converge, even where single
///   steps pay;
/// * with stochastic transitions, the conservative test: [`DpError::ImproperForGammaOne`] if
///   some state-action pair that keeps the process among such states has expected reward
///   `>= 0` (a stochastic MDP can be proper without passing it; aru's scenarios do not need
///   the general test).
pub fn gamma_one_obstacle(mdp: &FiniteMdp) -> Option<DpError> {
    let g = Graph::new(mdp);
    if let Some(state) = g
        .attractor(mdp)
        .iter()
        .enumerate()
        .position(|(s, a)| a.is_none() && !mdp.is_terminal(s))
    {
        return Some(DpError::CannotTerminate { state });
    }
    let w = g.non_terminating(mdp, |_, _| true);
    let na = mdp.num_actions();
    let stays = |s: usize, a: usize| mdp.outcomes(s, a).all(|(t, _, _)| w[t]);
    let mut first_free = None;
    for s in (0..mdp.num_states()).filter(|&s| w[s]) {
        for a in 0..na {
            let r = mdp.expected_reward(s, a);
            if r >= 0.0 && stays(s, a) {
                first_free = Some((s, a, r));
                break;
            }
        }
        if first_free.is_some() {
            break;
        }
    }
    let (state, action, reward) = first_free?;
    if !mdp.is_deterministic() {
        return Some(DpError::ImproperForGammaOne {
            state,
            action,
            reward,
        });
    }
    match max_mean_cycle(mdp, &w) {
        Some(c) if c.mean >= -1e-12 * c.scale => Some(DpError::NonNegativeCycle {
            states: c.states,
            actions: c.actions,
            total: c.total,
        }),
        Some(_) => None,
        // Howard's iteration did not settle within its cap: refuse rather than guess.
        None => Some(DpError::ImproperForGammaOne {
            state,
            action,
            reward,
        }),
    }
}

/// A cycle of a deterministic MDP with its mean and total reward per round.
struct Cycle {
    mean: f64,
    total: f64,
    /// Largest reward magnitude on the cycle (at least 1), for a relative tolerance.
    scale: f64,
    states: Vec<usize>,
    actions: Vec<usize>,
}

/// The cycle of largest mean reward among the states `w` (each with at least one action
/// whose successor stays in `w`) of a deterministic MDP, by Howard's policy iteration for the
/// maximum cycle mean (Cochet-Terrasson et al. 1998): each round evaluates the functional
/// graph of one chosen action per state (the mean of the cycle each state reaches and a
/// bias), then switches to a better action, first by mean, then by bias. `None` if it has not
/// settled within its iteration cap.
fn max_mean_cycle(mdp: &FiniteMdp, w: &[bool]) -> Option<Cycle> {
    let raw = mdp.raw();
    let na = raw.num_actions;
    let n = mdp.num_states();
    let succ = |s: usize, a: usize| raw.det_next[s * na + a] as usize;
    let rew = |s: usize, a: usize| raw.expected_reward[s * na + a];
    let ok = |s: usize, a: usize| w[succ(s, a)];
    let nodes: Vec<usize> = (0..n).filter(|&s| w[s]).collect();
    let mut pol = vec![usize::MAX; n];
    for &s in &nodes {
        pol[s] = (0..na)
            .filter(|&a| ok(s, a))
            .max_by(|&a, &b| rew(s, a).total_cmp(&rew(s, b)))?;
    }
    let mut eta = vec![f64::NEG_INFINITY; n];
    let mut x = vec![0.0f64; n];
    let mut stamp = vec![0u32; n];
    let mut path = Vec::new();
    let scale = nodes
        .iter()
        .flat_map(|&s| (0..na).filter(move |&a| ok(s, a)).map(move |a| (s, a)))
        .fold(1.0f64, |m, (s, a)| m.max(rew(s, a).abs()));
    let eps = 1e-12 * scale;
    for round in 1..=10_000u32 {
        // Value determination on the functional graph s -> succ(s, pol[s]).
        let base = round.wrapping_mul(2);
        for &s0 in &nodes {
            if stamp[s0] >= base {
                continue;
            }
            path.clear();
            let mut s = s0;
            while stamp[s] < base {
                stamp[s] = base;
                path.push(s);
                s = succ(s, pol[s]);
            }
            // `s` is on this path (a new cycle) or evaluated earlier (stamp base + 1).
            if stamp[s] == base && path.contains(&s) {
                let start = path.iter().position(|&v| v == s).unwrap_or(0);
                let cyc = &path[start..];
                let total: f64 = cyc.iter().map(|&v| rew(v, pol[v])).sum();
                let mean = total / cyc.len() as f64;
                x[s] = 0.0;
                eta[s] = mean;
                for &v in cyc[1..].iter().rev() {
                    eta[v] = mean;
                    x[v] = rew(v, pol[v]) - mean + x[succ(v, pol[v])];
                }
                for &v in cyc {
                    stamp[v] = base + 1;
                }
                path.truncate(start);
            }
            for &v in path.iter().rev() {
                let t = succ(v, pol[v]);
                eta[v] = eta[t];
                x[v] = rew(v, pol[v]) - eta[t] + x[t];
                stamp[v] = base + 1;
            }
        }
        // Improvement: first by the mean of the cycle reached, then by the bias.
        let mut changed = false;
        for &s in &nodes {
            let mut best = (eta[s], pol[s]);
            for a in (0..na).filter(|&a| ok(s, a)) {
                let t = succ(s, a);
                if eta[t] > best.0 + eps {
                    best = (eta[t], a);
                }
            }
            if best.1 != pol[s] {
                pol[s] = best.1;
                changed = true;
            }
        }
        if !changed {
            for &s in &nodes {
                let mut best = (x[s], pol[s]);
                for a in (0..na).filter(|&a| ok(s, a)) {
                    let t = succ(s, a);
                    if (eta[t] - eta[s]).abs() <= eps {
                        let v = rew(s, a) - eta[s] + x[t];
                        if v > best.0 + eps {
                            best = (v, a);
                        }
                    }
                }
                if best.1 != pol[s] {
                    pol[s] = best.1;
                    changed = true;
                }
            }
        }
        if !changed {
            let s0 = *nodes.iter().max_by(|&&a, &&b| eta[a].total_cmp(&eta[b]))?;
            // Walk to the cycle s0 reaches and collect it.
            let mut seen = vec![false; n];
            let mut s = s0;
            while !seen[s] {
                seen[s] = true;
                s = succ(s, pol[s]);
            }
            let mut states = vec![s];
            let mut t = succ(s, pol[s]);
            while t != s {
                states.push(t);
                t = succ(t, pol[t]);
            }
            let actions: Vec<usize> = states.iter().map(|&v| pol[v]).collect();
            let total: f64 = states.iter().map(|&v| rew(v, pol[v])).sum();
            return Some(Cycle {
                mean: total / states.len() as f64,
                total,
                scale,
                states,
                actions,
            });
        }
    }
    None
}

/// Reverse edges of an MDP: for each state, the pairs `s * A + a` with an edge into it.
struct Graph {
    rev_off: Vec<u32>,
    rev: Vec<u32>,
}

impl Graph {
    fn new(mdp: &FiniteMdp) -> Graph {
        let raw = mdp.raw();
        let n = mdp.num_states();
        let pairs = n * raw.num_actions;
        let mut rev_off = vec![0u32; n + 1];
        for &t in raw.next {
            rev_off[t as usize + 1] += 1;
        }
        for i in 0..n {
            rev_off[i + 1] += rev_off[i];
        }
        let mut fill = rev_off[..n].to_vec();
        let mut rev = vec![0u32; raw.next.len()];
        for i in 0..pairs {
            for j in raw.offsets[i] as usize..raw.offsets[i + 1] as usize {
                let t = raw.next[j] as usize;
                rev[fill[t] as usize] = i as u32;
                fill[t] += 1;
            }
        }
        Graph { rev_off, rev }
    }

    fn preds(&self, t: usize) -> &[u32] {
        &self.rev[self.rev_off[t] as usize..self.rev_off[t + 1] as usize]
    }

    /// For each non-terminal state, an action that reaches (with p > 0) a state closer to the
    /// terminal states (breadth-first backwards), or `None` if no terminal state is reachable.
    /// Following these actions terminates with probability 1 from every state that has one.
    fn attractor(&self, mdp: &FiniteMdp) -> Vec<Option<usize>> {
        self.attractor_with_order(mdp).0
    }

    /// [`Graph::attractor`] and the non-terminal states in the order they were reached
    /// (non-decreasing distance to the terminal states).
    fn attractor_with_order(&self, mdp: &FiniteMdp) -> (Vec<Option<usize>>, Vec<usize>) {
        let n = mdp.num_states();
        let na = mdp.num_actions();
        let mut act: Vec<Option<usize>> = vec![None; n];
        let mut done: Vec<bool> = (0..n).map(|s| mdp.is_terminal(s)).collect();
        let mut frontier: Vec<usize> = (0..n).filter(|&s| done[s]).collect();
        let mut next = Vec::new();
        let mut order = Vec::new();
        while !frontier.is_empty() {
            for &t in &frontier {
                for &i in self.preds(t) {
                    let (s, a) = (i as usize / na, i as usize % na);
                    if !done[s] {
                        done[s] = true;
                        act[s] = Some(a);
                        next.push(s);
                    }
                }
            }
            order.extend_from_slice(&next);
            std::mem::swap(&mut frontier, &mut next);
            next.clear();
        }
        (act, order)
    }

    /// The greatest fixpoint `W` (see [`improper_state`]) with actions restricted to `allowed`.
    fn non_terminating(
        &self,
        mdp: &FiniteMdp,
        allowed: impl Fn(usize, usize) -> bool,
    ) -> Vec<bool> {
        let raw = mdp.raw();
        let n = mdp.num_states();
        let na = raw.num_actions;
        // outside[i]: successors of pair i outside W (terminal states are never in W).
        let mut outside = vec![0u32; n * na];
        let mut in_w = vec![false; n];
        let mut alive = vec![0u32; n];
        let mut queue = Vec::new();
        for s in 0..n {
            if raw.terminal[s] {
                continue;
            }
            in_w[s] = true;
            for a in 0..na {
                let i = s * na + a;
                let lo = raw.offsets[i] as usize;
                let hi = raw.offsets[i + 1] as usize;
                outside[i] = raw.next[lo..hi]
                    .iter()
                    .filter(|&&t| raw.terminal[t as usize])
                    .count() as u32;
                if outside[i] == 0 && allowed(s, a) {
                    alive[s] += 1;
                }
            }
            if alive[s] == 0 {
                queue.push(s);
            }
        }
        while let Some(t) = queue.pop() {
            if !in_w[t] {
                continue;
            }
            in_w[t] = false;
            for &i in self.preds(t) {
                let i = i as usize;
                let (s, a) = (i / na, i % na);
                if outside[i] == 0 && allowed(s, a) && in_w[s] {
                    alive[s] -= 1;
                    if alive[s] == 0 {
                        queue.push(s);
                    }
                }
                outside[i] += 1;
            }
        }
        in_w
    }
}

/// `sum_s p0(s) values[s]`.
pub fn start_value(mdp: &FiniteMdp, values: &[f64]) -> f64 {
    mdp.start().iter().map(|&(s, p)| p * values[s]).sum()
}

/// The lowest state from which some policy never reaches a terminal state, or `None` when every
/// policy terminates with probability 1 (then gamma = 1 is safe).
///
/// Computes the greatest fixpoint `W = {non-terminal s : exists a whose successors (p > 0) all
/// lie in W}` by a worklist over reverse edges, in `O(transitions)`.
pub fn improper_state(mdp: &FiniteMdp) -> Option<usize> {
    Graph::new(mdp)
        .non_terminating(mdp, |_, _| true)
        .iter()
        .position(|&w| w)
}

/// The lowest state from which `policy` never reaches a terminal state, or `None` if it is
/// proper. Panics if `policy` is shorter than the number of states.
pub fn improper_state_of_policy(mdp: &FiniteMdp, policy: &[usize]) -> Option<usize> {
    Graph::new(mdp)
        .non_terminating(mdp, |s, a| policy[s] == a)
        .iter()
        .position(|&w| w)
}

/// One Bellman-optimality sweep over all states: in place in index order
/// (`Sweep::GaussSeidel`, and `Sweep::Symmetric`, whose alternation [`value_iteration`] does by
/// calling [`bellman_sweep_in_place`]), or into `scratch` then swapped (`Sweep::Jacobi`).
/// Returns the largest absolute change. Allocates nothing (after `scratch` has grown to the
/// size of `values`). Exposed for benchmarks and custom drivers.
pub fn bellman_sweep(
    mdp: &FiniteMdp,
    values: &mut Vec<f64>,
    scratch: &mut Vec<f64>,
    gamma: f64,
    sweep: Sweep,
) -> f64 {
    let raw = mdp.raw();
    match sweep {
        Sweep::GaussSeidel | Sweep::Symmetric => bellman_sweep_in_place(mdp, values, gamma, false),
        Sweep::Jacobi => {
            scratch.resize(values.len(), 0.0);
            let r = if raw.deterministic {
                sweep_det_jacobi(&raw, values, scratch, gamma)
            } else {
                sweep_jacobi(&raw, values, scratch, gamma)
            };
            std::mem::swap(values, scratch);
            r
        }
    }
}

/// One in-place (Gauss-Seidel) Bellman-optimality sweep, in increasing state order or, with
/// `reverse`, decreasing. Returns the largest absolute change.
pub fn bellman_sweep_in_place(
    mdp: &FiniteMdp,
    values: &mut [f64],
    gamma: f64,
    reverse: bool,
) -> f64 {
    let raw = mdp.raw();
    match (raw.deterministic, reverse) {
        (true, false) => sweep_det_gs(&raw, values, gamma, 0..values.len()),
        (true, true) => sweep_det_gs(&raw, values, gamma, (0..values.len()).rev()),
        (false, false) => sweep_gs(&raw, values, gamma, 0..values.len()),
        (false, true) => sweep_gs(&raw, values, gamma, (0..values.len()).rev()),
    }
}

#[inline(always)]
fn backup(raw: &RawMdp<'_>, v: &[f64], s: usize, gamma: f64) -> f64 {
    let na = raw.num_actions;
    let mut best = f64::NEG_INFINITY;
    for a in 0..na {
        let i = s * na + a;
        let (lo, hi) = (raw.offsets[i] as usize, raw.offsets[i + 1] as usize);
        let mut acc = 0.0;
        for (&t, &p) in raw.next[lo..hi].iter().zip(&raw.prob[lo..hi]) {
            acc += p * v[t as usize];
        }
        let q = raw.expected_reward[i] + gamma * acc;
        if q > best {
            best = q;
        }
    }
    best
}

/// Deterministic fast path: `Q(s, a) = r(s, a) + gamma V(det_next[s A + a])`, no offsets and no
/// terminal test (terminal pairs point to themselves with reward 0).
#[inline(always)]
fn backup_det(er: &[f64], nx: &[u32], v: &[f64], gamma: f64) -> f64 {
    let mut best = f64::NEG_INFINITY;
    for (&r, &t) in er.iter().zip(nx) {
        let q = r + gamma * v[t as usize];
        if q > best {
            best = q;
        }
    }
    best
}

fn sweep_gs(
    raw: &RawMdp<'_>,
    v: &mut [f64],
    gamma: f64,
    order: impl Iterator<Item = usize>,
) -> f64 {
    let mut res: f64 = 0.0;
    for s in order {
        if raw.terminal[s] {
            continue;
        }
        let new = backup(raw, v, s, gamma);
        res = res.max((new - v[s]).abs());
        v[s] = new;
    }
    res
}

fn sweep_det_gs(
    raw: &RawMdp<'_>,
    v: &mut [f64],
    gamma: f64,
    order: impl Iterator<Item = usize>,
) -> f64 {
    let na = raw.num_actions;
    let mut res: f64 = 0.0;
    for s in order {
        let r = s * na..s * na + na;
        let new = backup_det(&raw.expected_reward[r.clone()], &raw.det_next[r], v, gamma);
        res = res.max((new - v[s]).abs());
        v[s] = new;
    }
    res
}

fn sweep_jacobi(raw: &RawMdp<'_>, v: &[f64], out: &mut [f64], gamma: f64) -> f64 {
    let mut res: f64 = 0.0;
    for (s, o) in out.iter_mut().enumerate() {
        let new = if raw.terminal[s] {
            0.0
        } else {
            backup(raw, v, s, gamma)
        };
        res = res.max((new - v[s]).abs());
        *o = new;
    }
    res
}

fn sweep_det_jacobi(raw: &RawMdp<'_>, v: &[f64], out: &mut [f64], gamma: f64) -> f64 {
    let na = raw.num_actions;
    let mut res: f64 = 0.0;
    for (s, ((er, nx), o)) in raw
        .expected_reward
        .chunks_exact(na)
        .zip(raw.det_next.chunks_exact(na))
        .zip(out.iter_mut())
        .enumerate()
    {
        let new = backup_det(er, nx, v, gamma);
        res = res.max((new - v[s]).abs());
        *o = new;
    }
    res
}

/// Start values for undiscounted value iteration: the values of the attractor policy (toward
/// the terminal states), evaluated by in-place sweeps in breadth-first order from the terminal
/// states (exact in one sweep when the MDP is deterministic). They are a lower bound of V*, so
/// value iteration then rises monotonically to V* and in-place sweeps carry the improvements
/// far in one sweep, where starting from 0 (an upper bound when rewards are negative) lowers
/// values by about one step cost per sweep. `None` if the evaluation does not settle within
/// 10,000 sweeps (value iteration then starts from 0).
fn ssp_start_values(mdp: &FiniteMdp, opts: &DpOptions) -> Option<Vec<f64>> {
    let (act, order) = Graph::new(mdp).attractor_with_order(mdp);
    let na = mdp.num_actions();
    let raw = mdp.raw();
    let mut v = vec![0.0; mdp.num_states()];
    for _ in 0..opts.max_iterations.min(10_000) {
        let mut res: f64 = 0.0;
        for &s in &order {
            let i = s * na + act[s]?;
            let (lo, hi) = (raw.offsets[i] as usize, raw.offsets[i + 1] as usize);
            let mut acc = 0.0;
            for j in lo..hi {
                acc += raw.prob[j] * v[raw.next[j] as usize];
            }
            let new = raw.expected_reward[i] + acc;
            res = res.max((new - v[s]).abs());
            v[s] = new;
        }
        if converged(res, &v, opts.tol) {
            return Some(v);
        }
    }
    None
}

/// `residual <= tol * max(1, ||v||_inf)`.
fn converged(residual: f64, v: &[f64], tol: f64) -> bool {
    residual <= tol || residual <= tol * v.iter().fold(1.0f64, |m, x| m.max(x.abs()))
}

/// Value iteration from `V = 0`: sweeps until the largest change is `<= opts.tol` (relative,
/// see [`DpOptions::tol`]), then the greedy policy of the resulting Q. With gamma < 1 and
/// Jacobi sweeps the values are then within `change * gamma / (1 - gamma)` of `V*`.
pub fn value_iteration(mdp: &FiniteMdp, opts: &DpOptions) -> Result<Solution, DpError> {
    check(opts)?;
    check_proper(mdp, opts.gamma)?;
    let mut v = if opts.gamma >= 1.0 {
        ssp_start_values(mdp, opts).unwrap_or_else(|| vec![0.0; mdp.num_states()])
    } else {
        vec![0.0; mdp.num_states()]
    };
    let mut scratch = Vec::new();
    let mut residual = f64::INFINITY;
    let mut iterations = 0;
    while iterations < opts.max_iterations {
        residual = match opts.sweep {
            Sweep::Symmetric => {
                bellman_sweep_in_place(mdp, &mut v, opts.gamma, iterations % 2 == 1)
            }
            other => bellman_sweep(mdp, &mut v, &mut scratch, opts.gamma, other),
        };
        iterations += 1;
        if converged(residual, &v, opts.tol) {
            let q = q_from_values(mdp, &v, opts.gamma)?;
            let policy = greedy_policy(&q, mdp);
            return Ok(Solution {
                method: Method::ValueIteration,
                gamma: opts.gamma,
                iterations,
                sweeps: iterations,
                residual,
                values: v,
                policy,
                q,
            });
        }
    }
    Err(DpError::NotConverged {
        what: "value iteration",
        iterations,
        residual,
        tol: opts.tol,
    })
}

/// Policy iteration from the policy "action 0 everywhere" (with gamma = 1, a policy that
/// terminates if that one may not): evaluate (see
/// [`DpOptions::evaluation`]), improve greedily (an action changes only if another is better by
/// more than [`DP_TIE_TOL`], so it cannot cycle on ties), until the policy is stable.
pub fn policy_iteration(mdp: &FiniteMdp, opts: &DpOptions) -> Result<Solution, DpError> {
    check(opts)?;
    check_proper(mdp, opts.gamma)?;
    let n = mdp.num_states();
    let na = mdp.num_actions();
    // With gamma = 1 the first policy must terminate: follow the attractor (toward the
    // terminal states) where "action 0" might loop forever.
    let mut policy = if opts.gamma >= 1.0 && improper_state(mdp).is_some() {
        Graph::new(mdp)
            .attractor(mdp)
            .iter()
            .map(|a| a.unwrap_or(0))
            .collect()
    } else {
        vec![0usize; n]
    };
    let mut v = vec![0.0; n];
    let mut sweeps = 0;
    let mut residual = 0.0;
    let mut iterations = 0;
    loop {
        if iterations >= opts.max_iterations {
            return Err(DpError::NotConverged {
                what: "policy iteration",
                iterations,
                residual,
                tol: opts.tol,
            });
        }
        iterations += 1;
        let (sw, res) = evaluate_into(mdp, &policy, opts, &mut v)?;
        sweeps += sw;
        residual = res;
        let q = q_from_values(mdp, &v, opts.gamma)?;
        let mut changed = false;
        for s in 0..n {
            if mdp.is_terminal(s) {
                continue;
            }
            let row = q.row(s);
            let best = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let thr = best - DP_TIE_TOL * best.abs().max(1.0);
            if row[policy[s]] < thr {
                policy[s] = (0..na).find(|&a| row[a] >= thr).unwrap_or(policy[s]);
                changed = true;
            }
        }
        if !changed {
            let policy = greedy_policy(&q, mdp);
            return Ok(Solution {
                method: Method::PolicyIteration,
                gamma: opts.gamma,
                iterations,
                sweeps,
                residual,
                values: v,
                policy,
                q,
            });
        }
    }
}

/// The values of a deterministic `policy` (one action per state; terminal entries ignored).
/// With gamma = 1 the policy must reach a terminal state from every state
/// ([`DpError::ImproperPolicy`] otherwise). Returns the values.
pub fn evaluate_policy(
    mdp: &FiniteMdp,
    policy: &[usize],
    opts: &DpOptions,
) -> Result<Vec<f64>, DpError> {
    check(opts)?;
    let n = mdp.num_states();
    if policy.len() != n {
        return Err(DpError::WrongLength {
            what: "policy",
            len: policy.len(),
            num_states: n,
        });
    }
    for (s, &a) in policy.iter().enumerate() {
        if a >= mdp.num_actions() && !mdp.is_terminal(s) {
            return Err(DpError::ActionOutOfRange {
                state: s,
                action: a,
                num_actions: mdp.num_actions(),
            });
        }
    }
    if opts.gamma >= 1.0
        && let Some(state) = improper_state_of_policy(mdp, policy)
    {
        return Err(DpError::ImproperPolicy { state });
    }
    let mut v = vec![0.0; n];
    evaluate_into(mdp, policy, opts, &mut v)?;
    Ok(v)
}

/// Evaluates `policy` into `v` (warm start from `v`); returns (sweeps, last change).
fn evaluate_into(
    mdp: &FiniteMdp,
    policy: &[usize],
    opts: &DpOptions,
    v: &mut [f64],
) -> Result<(usize, f64), DpError> {
    let n = mdp.num_states();
    let exact = match opts.evaluation {
        Evaluation::Exact => true,
        Evaluation::Iterative => false,
        Evaluation::Auto => n <= EXACT_EVALUATION_MAX_STATES,
    };
    if exact {
        solve_exact(mdp, policy, opts.gamma, v);
        return Ok((0, 0.0));
    }
    let raw = mdp.raw();
    let na = raw.num_actions;
    let mut sweeps = 0;
    let mut res = f64::INFINITY;
    while sweeps < opts.max_iterations {
        res = 0.0;
        let reverse = opts.sweep == Sweep::Symmetric && sweeps % 2 == 1;
        for k in 0..n {
            let s = if reverse { n - 1 - k } else { k };
            if raw.terminal[s] {
                v[s] = 0.0;
                continue;
            }
            let i = s * na + policy[s];
            let (lo, hi) = (raw.offsets[i] as usize, raw.offsets[i + 1] as usize);
            let mut acc = 0.0;
            for j in lo..hi {
                acc += raw.prob[j] * v[raw.next[j] as usize];
            }
            let new = raw.expected_reward[i] + opts.gamma * acc;
            res = res.max((new - v[s]).abs());
            v[s] = new;
        }
        sweeps += 1;
        if converged(res, v, opts.tol) {
            return Ok((sweeps, res));
        }
    }
    Err(DpError::NotConverged {
        what: "policy evaluation",
        iterations: sweeps,
        residual: res,
        tol: opts.tol,
    })
}

/// Dense solve of `(I - gamma P_pi) v = r_pi` (terminal rows: `v = 0`) by Gaussian elimination
/// with partial pivoting. The matrix is non-singular for gamma < 1, and for gamma = 1 when the
/// policy is proper (checked by the callers).
fn solve_exact(mdp: &FiniteMdp, policy: &[usize], gamma: f64, v: &mut [f64]) {
    let n = mdp.num_states();
    let mut m = vec![0.0; n * n];
    let mut b = vec![0.0; n];
    for s in 0..n {
        m[s * n + s] = 1.0;
        if mdp.is_terminal(s) {
            continue;
        }
        b[s] = mdp.expected_reward(s, policy[s]);
        for (t, p, _) in mdp.outcomes(s, policy[s]) {
            m[s * n + t] -= gamma * p;
        }
    }
    for k in 0..n {
        let piv = (k..n)
            .max_by(|&i, &j| m[i * n + k].abs().total_cmp(&m[j * n + k].abs()))
            .unwrap_or(k);
        if piv != k {
            for c in 0..n {
                m.swap(k * n + c, piv * n + c);
            }
            b.swap(k, piv);
        }
        let d = m[k * n + k];
        if d == 0.0 {
            continue;
        }
        for i in k + 1..n {
            let f = m[i * n + k] / d;
            if f == 0.0 {
                continue;
            }
            for c in k..n {
                m[i * n + c] -= f * m[k * n + c];
            }
            b[i] -= f * b[k];
        }
    }
    for k in (0..n).rev() {
        let mut acc = b[k];
        for c in k + 1..n {
            acc -= m[k * n + c] * v[c];
        }
        let d = m[k * n + k];
        v[k] = if d == 0.0 { 0.0 } else { acc / d };
    }
}

/// `Q(s, a) = r(s, a) + gamma * sum p V(s')` for every pair (0 at terminal states).
pub fn q_from_values(mdp: &FiniteMdp, values: &[f64], gamma: f64) -> Result<QTable, DpError> {
    let n = mdp.num_states();
    if values.len() != n {
        return Err(DpError::WrongLength {
            what: "values",
            len: values.len(),
            num_states: n,
        });
    }
    let na = mdp.num_actions();
    let mut q = QTable::new(n, na, 0.0);
    for s in 0..n {
        if mdp.is_terminal(s) {
            continue;
        }
        for a in 0..na {
            let acc: f64 = mdp.outcomes(s, a).map(|(t, p, _)| p * values[t]).sum();
            q.set(s, a, mdp.expected_reward(s, a) + gamma * acc);
        }
    }
    Ok(q)
}

/// The greedy policy of `q`: in each state the lowest action whose value is within
/// [`DP_TIE_TOL`] (relative) of the maximum; terminal states get action 0.
pub fn greedy_policy(q: &QTable, mdp: &FiniteMdp) -> Vec<usize> {
    (0..q.num_states())
        .map(|s| {
            if mdp.is_terminal(s) {
                return 0;
            }
            let row = q.row(s);
            let best = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let thr = best - DP_TIE_TOL * best.abs().max(1.0);
            row.iter().position(|&x| x >= thr).unwrap_or(0)
        })
        .collect()
}

/// The maximum expected *undiscounted* return from the start distribution: value iteration
/// with gamma = 1. Needs gamma = 1 to be safe ([`gamma_one_obstacle`]; otherwise that error,
/// and the discounted optimum `value_iteration(..).start_value(..)` with gamma < 1 is the
/// quantity to use).
/// `opts.gamma` is ignored.
pub fn max_expected_return(mdp: &FiniteMdp, opts: &DpOptions) -> Result<f64, DpError> {
    let o = DpOptions {
        gamma: 1.0,
        ..*opts
    };
    Ok(value_iteration(mdp, &o)?.start_value(mdp))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mdp::Transition;
    use proptest::prelude::*;

    /// 0 --a0 (r=1)--> 1 --a0 (r=2)--> 2 (terminal); a1 in 0 stays (r=0); a1 in 1 goes to 2 (r=5).
    fn chain() -> FiniteMdp {
        FiniteMdp::new(
            3,
            2,
            vec![(0, 1.0)],
            vec![2],
            vec![
                Transition::new(0, 0, 1, 1.0, 1.0),
                Transition::new(0, 1, 0, 1.0, 0.0),
                Transition::new(1, 0, 2, 1.0, 2.0),
                Transition::new(1, 1, 2, 1.0, 5.0),
            ],
        )
        .unwrap()
    }

    #[test]
    fn hand_solved_chain() {
        // V(1) = 5; V(0) = max(1 + g*5, 0 + g*V(0)) = 1 + 5g.
        for &g in &[0.0, 0.5, 0.9] {
            for sweep in [Sweep::GaussSeidel, Sweep::Symmetric, Sweep::Jacobi] {
                let sol = value_iteration(
                    &chain(),
                    &DpOptions {
                        sweep,
                        ..DpOptions::new(g)
                    },
                )
                .unwrap();
                assert!((sol.values[1] - 5.0).abs() < 1e-9);
                assert!(
                    (sol.values[0] - (1.0 + 5.0 * g)).abs() < 1e-9,
                    "{g} {:?}",
                    sol.values
                );
                assert_eq!(sol.policy, vec![0, 1, 0]);
                assert!((sol.q.get(0, 1) - g * (1.0 + 5.0 * g)).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn gamma_one_refused_when_a_policy_loops() {
        // a1 in state 0 is a self-loop: that policy never terminates.
        let e = value_iteration(&chain(), &DpOptions::new(1.0)).unwrap_err();
        assert_eq!(
            e,
            DpError::NonNegativeCycle {
                states: vec![0],
                actions: vec![1],
                total: 0.0
            }
        );
        assert!(
            e.to_string()
                .contains("the cycle through states [0] (actions [1]) earns 0 >= 0"),
            "{e}"
        );
        assert_eq!(improper_state(&chain()), Some(0));
        assert_eq!(improper_state_of_policy(&chain(), &[0, 0, 0]), None);
        assert_eq!(improper_state_of_policy(&chain(), &[1, 0, 0]), Some(0));
        // Evaluating the proper policy with gamma = 1 is fine: 1 + 2 = 3.
        let v = evaluate_policy(&chain(), &[0, 0, 0], &DpOptions::new(1.0)).unwrap();
        assert!((v[0] - 3.0).abs() < 1e-12);
        assert!(matches!(
            evaluate_policy(&chain(), &[1, 0, 0], &DpOptions::new(1.0)),
            Err(DpError::ImproperPolicy { state: 0 })
        ));
    }

    /// Stochastic, gamma = 1 proper: from 0, a0 reaches 1 w.p. 0.5 (r=0) or stays (r=-1);
    /// a1 goes to terminal 2 with reward -3. From 1, a0 to 2 with r = 10.
    fn slippery() -> FiniteMdp {
        FiniteMdp::new(
            3,
            2,
            vec![(0, 1.0)],
            vec![2],
            vec![
                Transition::new(0, 0, 1, 0.5, 0.0),
                Transition::new(0, 0, 2, 0.5, -1.0),
                Transition::new(0, 1, 2, 1.0, -3.0),
                Transition::new(1, 0, 2, 1.0, 10.0),
                Transition::new(1, 1, 0, 1.0, 0.0),
            ],
        )
        .unwrap()
    }

    #[test]
    fn gamma_one_proper_hand_solved() {
        // a1 in 1 goes back to 0, but from 0 every action terminates w.p. >= 0.5... except the
        // loop 0 -a0-> 1 -a1-> 0 which terminates w.p. 0.5 per round: proper.
        let m = slippery();
        assert_eq!(improper_state(&m), None);
        // V(1) = max(10, V(0)); V(0) = max(0.5 V(1) - 0.5, -3) = 4.5, V(1) = 10.
        let vi = value_iteration(&m, &DpOptions::new(1.0)).unwrap();
        let pi = policy_iteration(&m, &DpOptions::new(1.0)).unwrap();
        for sol in [&vi, &pi] {
            assert!((sol.values[0] - 4.5).abs() < 1e-9, "{:?}", sol.values);
            assert!((sol.values[1] - 10.0).abs() < 1e-9);
            assert_eq!(sol.policy, vec![0, 0, 0]);
        }
        assert!((max_expected_return(&m, &DpOptions::new(0.3)).unwrap() - 4.5).abs() < 1e-9);
    }

    #[test]
    fn ties_pick_lowest_action() {
        let m = FiniteMdp::new(
            2,
            3,
            vec![(0, 1.0)],
            vec![1],
            vec![
                Transition::new(0, 0, 1, 1.0, 1.0),
                Transition::new(0, 1, 1, 1.0, 2.0),
                Transition::new(0, 2, 1, 1.0, 2.0),
            ],
        )
        .unwrap();
        for sol in [
            value_iteration(&m, &DpOptions::new(0.9)).unwrap(),
            policy_iteration(&m, &DpOptions::new(0.9)).unwrap(),
        ] {
            assert_eq!(sol.policy, vec![1, 0]);
        }
    }

    #[test]
    fn refuses_bad_options_and_caps_iterations() {
        let m = chain();
        assert!(matches!(
            value_iteration(&m, &DpOptions::new(1.5)),
            Err(DpError::GammaOutOfRange { .. })
        ));
        assert!(matches!(
            value_iteration(&m, &DpOptions::new(f64::NAN)),
            Err(DpError::GammaOutOfRange { .. })
        ));
        let o = DpOptions {
            tol: 0.0,
            ..DpOptions::new(0.5)
        };
        assert!(matches!(
            policy_iteration(&m, &o),
            Err(DpError::BadTolerance { .. })
        ));
        let o = DpOptions {
            max_iterations: 2,
            tol: 1e-300,
            ..DpOptions::new(0.999)
        };
        // Self-loop with reward 1 at gamma 0.999 needs thousands of sweeps.
        let loopy = FiniteMdp::new(
            1,
            1,
            vec![(0, 1.0)],
            vec![],
            vec![Transition::new(0, 0, 0, 1.0, 1.0)],
        )
        .unwrap();
        let e = value_iteration(&loopy, &o).unwrap_err();
        assert!(
            matches!(e, DpError::NotConverged { iterations: 2, .. }),
            "{e}"
        );
        let o = DpOptions {
            evaluation: Evaluation::Iterative,
            ..o
        };
        assert!(matches!(
            policy_iteration(&loopy, &o),
            Err(DpError::NotConverged { .. })
        ));
        assert!(matches!(
            evaluate_policy(&m, &[0, 0], &DpOptions::new(0.5)),
            Err(DpError::WrongLength { .. })
        ));
        assert!(matches!(
            evaluate_policy(&m, &[0, 2, 0], &DpOptions::new(0.5)),
            Err(DpError::ActionOutOfRange { .. })
        ));
    }

    #[test]
    fn closed_form_self_loop() {
        // V = 1 / (1 - g).
        let loopy = FiniteMdp::new(
            1,
            1,
            vec![(0, 1.0)],
            vec![],
            vec![Transition::new(0, 0, 0, 1.0, 1.0)],
        )
        .unwrap();
        let g = 0.8;
        let vi = value_iteration(
            &loopy,
            &DpOptions {
                tol: 1e-13,
                ..DpOptions::new(g)
            },
        )
        .unwrap();
        assert!((vi.values[0] - 5.0).abs() < 1e-11);
        let pi = policy_iteration(&loopy, &DpOptions::new(g)).unwrap();
        assert!((pi.values[0] - 5.0).abs() < 1e-12);
        assert_eq!((pi.iterations, pi.sweeps), (1, 0));
    }

    #[test]
    fn gamma_one_ssp_conditions() {
        // Gridworld with walls and a -1 step cost: "north" in the top row stays forever, but
        // pays for it, so gamma = 1 is safe; the optimum is minus the Manhattan distance.
        let g = crate::gallery::gridworld(3, 4).unwrap();
        assert_eq!(improper_state(&g), Some(0));
        assert_eq!(gamma_one_obstacle(&g), None);
        let o = DpOptions::new(1.0);
        let vi = value_iteration(&g, &o).unwrap();
        let pi = policy_iteration(&g, &o).unwrap();
        let pit = policy_iteration(
            &g,
            &DpOptions {
                evaluation: Evaluation::Iterative,
                ..o
            },
        )
        .unwrap();
        for s in 0..12 {
            let (r, c) = (s / 4, s % 4);
            let want = -(((2 - r) + (3 - c)) as f64);
            assert!((vi.values[s] - want).abs() < 1e-9, "{s}: {:?}", vi.values);
            assert!((pi.values[s] - want).abs() < 1e-9);
            assert!((pit.values[s] - want).abs() < 1e-9);
        }
        assert_eq!(max_expected_return(&g, &o).unwrap(), -5.0);
        // A free self-loop is refused, naming the state and action.
        let free = FiniteMdp::new(
            3,
            2,
            vec![(0, 1.0)],
            vec![2],
            vec![
                Transition::new(0, 0, 1, 1.0, -1.0),
                Transition::new(0, 1, 0, 1.0, -1.0),
                Transition::new(1, 0, 2, 1.0, -1.0),
                Transition::new(1, 1, 1, 1.0, 0.0),
            ],
        )
        .unwrap();
        assert_eq!(
            gamma_one_obstacle(&free),
            Some(DpError::NonNegativeCycle {
                states: vec![1],
                actions: vec![1],
                total: 0.0
            })
        );
        // A state that cannot reach the terminal state at all.
        let stuck = FiniteMdp::new(
            3,
            1,
            vec![(0, 1.0)],
            vec![2],
            vec![
                Transition::new(0, 0, 2, 1.0, 0.0),
                Transition::new(1, 0, 1, 1.0, -1.0),
            ],
        )
        .unwrap();
        let e = value_iteration(&stuck, &DpOptions::new(1.0)).unwrap_err();
        assert_eq!(e, DpError::CannotTerminate { state: 1 });
        assert!(
            e.to_string()
                .contains("from state 1 no policy ever reaches one")
        );
        // Both are fine with gamma < 1.
        assert!(value_iteration(&free, &DpOptions::new(0.99)).is_ok());
        assert!(value_iteration(&stuck, &DpOptions::new(0.99)).is_ok());
    }

    /// A 4-state ring 0 -> 1 -> 2 -> 0 (action 0) with exits to the terminal 3 (action 1).
    fn ring(r01: f64, r12: f64, r20: f64) -> FiniteMdp {
        FiniteMdp::new(
            4,
            2,
            vec![(0, 1.0)],
            vec![3],
            vec![
                Transition::new(0, 0, 1, 1.0, r01),
                Transition::new(1, 0, 2, 1.0, r12),
                Transition::new(2, 0, 0, 1.0, r20),
                Transition::new(0, 1, 3, 1.0, -1.0),
                Transition::new(1, 1, 3, 1.0, -1.0),
                Transition::new(2, 1, 3, 1.0, -1.0),
            ],
        )
        .unwrap()
    }

    #[test]
    fn gamma_one_by_cycles() {
        // A paying step inside a losing cycle: proper, accepted, and value iteration agrees
        // with policy iteration (the paying step is taken once, then the exit).
        let m = ring(2.0, -1.5, -1.5);
        assert_eq!(gamma_one_obstacle(&m), None);
        let o = DpOptions::new(1.0);
        let vi = value_iteration(&m, &o).unwrap();
        let pi = policy_iteration(&m, &o).unwrap();
        // From 0: 2 then exit from 1 = 1; from 2: exit = -1; from 1: exit = -1.
        assert!((vi.values[0] - 1.0).abs() < 1e-9, "{:?}", vi.values);
        assert!((pi.values[0] - 1.0).abs() < 1e-9);
        // A cycle that breaks even is refused, with the whole cycle named.
        let e = gamma_one_obstacle(&ring(2.0, -1.0, -1.0)).unwrap();
        match &e {
            DpError::NonNegativeCycle {
                states,
                actions,
                total,
            } => {
                let mut st = states.clone();
                st.sort();
                assert_eq!(st, vec![0, 1, 2]);
                assert_eq!(actions, &vec![0, 0, 0]);
                assert!(total.abs() < 1e-12);
            }
            other => panic!("{other}"),
        }
        // A gaining one too, even if every single step but one loses.
        assert!(matches!(
            gamma_one_obstacle(&ring(5.0, -1.0, -1.0)),
            Some(DpError::NonNegativeCycle { .. })
        ));
    }

    /// Random deterministic MDP (one successor per pair).
    fn arb_det_mdp() -> impl Strategy<Value = FiniteMdp> {
        (2usize..7, 1usize..4).prop_flat_map(|(n, na)| {
            prop::collection::vec((0..n, -3.0f64..2.0), (n - 1) * na).prop_map(move |outs| {
                let ts = outs
                    .iter()
                    .enumerate()
                    .map(|(i, &(t, r))| Transition::new(i / na, i % na, t, 1.0, r))
                    .collect();
                FiniteMdp::new(n, na, vec![(0, 1.0)], vec![n - 1], ts).unwrap()
            })
        })
    }

    /// The largest mean over every cycle of stationary deterministic policies that stay
    /// among the states `w`, by brute force over all such policies.
    fn brute_max_cycle_mean(m: &FiniteMdp, w: &[bool]) -> Option<f64> {
        let n = m.num_states();
        let na = m.num_actions();
        let succ = |s: usize, a: usize| m.outcomes(s, a).next().map(|o| o.0).unwrap_or(s);
        let mut best: Option<f64> = None;
        for code in 0..na.pow(n as u32) {
            let mut c = code;
            let pol: Vec<usize> = (0..n)
                .map(|_| {
                    let a = c % na;
                    c /= na;
                    a
                })
                .collect();
            if (0..n).any(|s| w[s] && !w[succ(s, pol[s])]) {
                continue;
            }
            for s0 in (0..n).filter(|&s| w[s]) {
                let mut s = s0;
                for _ in 0..n {
                    s = succ(s, pol[s]);
                }
                let (mut t, mut total, mut len) = (s, 0.0, 0);
                loop {
                    total += m.expected_reward(t, pol[t]);
                    len += 1;
                    t = succ(t, pol[t]);
                    if t == s {
                        break;
                    }
                }
                let mean = total / len as f64;
                best = Some(best.map_or(mean, |b: f64| b.max(mean)));
            }
        }
        best
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]
        #[test]
        fn gamma_one_cycle_check_matches_brute_force(m in arb_det_mdp()) {
            let g = Graph::new(&m);
            let w = g.non_terminating(&m, |_, _| true);
            let terminates = g.attractor(&m).iter().enumerate().all(|(s, a)| a.is_some() || m.is_terminal(s));
            let obstacle = gamma_one_obstacle(&m);
            if !terminates {
                let is_cannot_terminate = matches!(obstacle, Some(DpError::CannotTerminate { .. }));
                prop_assert!(is_cannot_terminate);
            } else {
                match brute_max_cycle_mean(&m, &w) {
                    Some(mean) if mean >= -1e-9 => {
                        let is_cycle = matches!(&obstacle, Some(DpError::NonNegativeCycle { .. }));
                        prop_assert!(is_cycle, "mean {} but {:?}", mean, obstacle);
                        if let Some(DpError::NonNegativeCycle { states, actions, total }) = &obstacle {
                            // The named cycle is a real cycle with that total.
                            let mut sum = 0.0;
                            for (i, (&s, &a)) in states.iter().zip(actions).enumerate() {
                                let t = m.outcomes(s, a).next().map(|o| o.0).unwrap();
                                prop_assert_eq!(t, states[(i + 1) % states.len()]);
                                sum += m.expected_reward(s, a);
                            }
                            prop_assert!((sum - total).abs() < 1e-9 && *total >= -1e-9);
                        }
                    }
                    _ => {
                        prop_assert!(obstacle.is_none(), "{:?}", obstacle);
                        prop_assert!(value_iteration(&m, &DpOptions::new(1.0)).is_ok());
                    }
                }
            }
        }
    }

    /// Random MDP with strictly negative rewards (an SSP with costs).
    fn arb_costly_mdp() -> impl Strategy<Value = FiniteMdp> {
        arb_mdp().prop_map(|m| {
            let ts: Vec<Transition> = m
                .transitions()
                .map(|x| Transition {
                    reward: -0.1 - x.reward.abs(),
                    ..x
                })
                .collect();
            FiniteMdp::new(
                m.num_states(),
                m.num_actions(),
                m.start().to_vec(),
                (0..m.num_states()).filter(|&s| m.is_terminal(s)).collect(),
                ts,
            )
            .unwrap()
        })
    }

    /// Random MDP: S states (last one terminal), A actions, up to 3 outcomes per pair.
    fn arb_mdp() -> impl Strategy<Value = FiniteMdp> {
        (2usize..9, 1usize..4).prop_flat_map(|(n, na)| {
            let pairs = (n - 1) * na;
            prop::collection::vec(
                prop::collection::vec((0..n, 0.05f64..1.0, -5.0f64..5.0), 1..4),
                pairs,
            )
            .prop_map(move |outs| {
                let mut ts = Vec::new();
                for (i, o) in outs.iter().enumerate() {
                    let total: f64 = o.iter().map(|x| x.1).sum();
                    for &(next, w, r) in o {
                        ts.push(Transition::new(i / na, i % na, next, w / total, r));
                    }
                }
                FiniteMdp::new(n, na, vec![(0, 1.0)], vec![n - 1], ts).unwrap()
            })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn vi_equals_pi_and_satisfies_bellman(m in arb_mdp(), g in 0.0f64..0.95) {
            let o = DpOptions { tol: 1e-12, ..DpOptions::new(g) };
            let vi = value_iteration(&m, &o).unwrap();
            let vj = value_iteration(&m, &DpOptions { sweep: Sweep::Jacobi, ..o }).unwrap();
            let pi = policy_iteration(&m, &o).unwrap();
            let pit = policy_iteration(&m, &DpOptions { evaluation: Evaluation::Iterative, ..o }).unwrap();
            let scale = vi.values.iter().fold(1.0f64, |m, x| m.max(x.abs()));
            let bound = scale * (1e-12 * g / (1.0 - g) * 10.0 + 1e-10);
            for s in 0..m.num_states() {
                prop_assert!((vi.values[s] - pi.values[s]).abs() < bound, "{:?} {:?}", vi.values, pi.values);
                prop_assert!((vj.values[s] - pi.values[s]).abs() < bound);
                prop_assert!((pit.values[s] - pi.values[s]).abs() < bound);
                // Bellman optimality of the exact PI values.
                let best = (0..m.num_actions()).map(|a| pi.q.get(s, a)).fold(f64::NEG_INFINITY, f64::max);
                if !m.is_terminal(s) {
                    prop_assert!((best - pi.values[s]).abs() < 1e-9);
                }
            }
            // The greedy policy's own value equals V*.
            let vp = evaluate_policy(&m, &pi.policy, &DpOptions { evaluation: Evaluation::Exact, ..o }).unwrap();
            for (x, y) in vp.iter().zip(&pi.values) {
                prop_assert!((x - y).abs() < 1e-9);
            }
        }

        #[test]
        fn gamma_one_vi_equals_pi_on_costly_mdps(m in arb_costly_mdp()) {
            let o = DpOptions { tol: 1e-12, ..DpOptions::new(1.0) };
            match gamma_one_obstacle(&m) {
                Some(DpError::CannotTerminate { .. }) => {
                    prop_assert!(value_iteration(&m, &o).is_err());
                }
                Some(e) => prop_assert!(false, "costly MDPs have no free loop: {}", e),
                None => {
                    let vi = value_iteration(&m, &o).unwrap();
                    let pi = policy_iteration(&m, &o).unwrap();
                    // VI stops when a sweep changes less than tol; at gamma = 1 its remaining
                    // error grows with the expected steps to terminate (a case with values
                    // near -250 differed by 3.1e-7), so the bound is relative to the values.
                    let scale = pi.values.iter().fold(1.0f64, |m, x| m.max(x.abs()));
                    for s in 0..m.num_states() {
                        prop_assert!((vi.values[s] - pi.values[s]).abs() < 1e-8 * scale, "{:?} {:?}", vi.values, pi.values);
                    }
                    prop_assert_eq!(improper_state_of_policy(&m, &pi.policy), None);
                }
            }
        }

        #[test]
        fn properness_matches_brute_force(m in arb_mdp()) {
            // Brute force over all deterministic stationary policies (enough: if some policy
            // avoids termination forever, a stationary deterministic one does).
            let n = m.num_states();
            let na = m.num_actions();
            let total = na.pow(n as u32);
            let mut any_improper = false;
            for code in 0..total {
                let mut c = code;
                let pol: Vec<usize> = (0..n).map(|_| { let a = c % na; c /= na; a }).collect();
                // Reachability of the terminal under pol, backwards.
                let mut reach = vec![false; n];
                for (s, r) in reach.iter_mut().enumerate() { *r = m.is_terminal(s); }
                loop {
                    let mut changed = false;
                    for s in 0..n {
                        if !reach[s] && m.outcomes(s, pol[s]).any(|(t2, _, _)| reach[t2]) {
                            reach[s] = true;
                            changed = true;
                        }
                    }
                    if !changed { break; }
                }
                if reach.iter().any(|r| !r) {
                    any_improper = true;
                }
                prop_assert_eq!(improper_state_of_policy(&m, &pol).is_some(), reach.iter().any(|r| !r));
            }
            prop_assert_eq!(improper_state(&m).is_some(), any_improper);
        }
    }
}
