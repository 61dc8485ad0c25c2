//! Finite-horizon dynamic programming: the best expected *undiscounted* return within a step
//! limit, and the expected return of a fixed policy within it.
//!
//! Episodes of the scenarios are cut after `max_steps` steps, so "the best achievable expected
//! return" is a finite-horizon quantity: backward induction `V_0 = 0`,
//! `V_{t+1}(s) = max_a [ r(s, a) + sum_{s'} p(s' | s, a) V_t(s') ]`, with terminal states at 0.
//! Unlike value iteration with gamma = 1 it needs no properness: a policy that loops simply
//! collects its rewards until the limit. Once `V_{t+1} = V_t` exactly, every later iterate is
//! the same (it is a fixed point of the Bellman operator), so the recursion stops early.
//!
//! An MDP's [`FiniteMdp::deadline_penalty`] `c` is charged to a trajectory still running at the
//! horizon (a crash at the step limit): `V_0(s) = -c` for a non-terminal `s`.

use crate::dp::{DpOptions, gamma_one_obstacle, start_value, value_iteration};
use crate::mdp::FiniteMdp;
use serde::Serialize;

/// One backward-induction step into `next` from `cur`; `policy` fixes the actions if given.
fn backup(mdp: &FiniteMdp, cur: &[f64], next: &mut [f64], policy: Option<&[usize]>) {
    let na = mdp.num_actions();
    for (s, v) in next.iter_mut().enumerate() {
        if mdp.is_terminal(s) {
            *v = 0.0;
            continue;
        }
        let q = |a: usize| {
            mdp.expected_reward(s, a) + mdp.outcomes(s, a).map(|(t, p, _)| p * cur[t]).sum::<f64>()
        };
        *v = match policy {
            Some(pi) => q(pi[s]),
            None => (0..na).map(q).fold(f64::NEG_INFINITY, f64::max),
        };
    }
}

/// `V_0`: 0 at a terminal state, minus the deadline penalty elsewhere (a flight still running
/// at the horizon).
fn at_horizon(mdp: &FiniteMdp) -> Vec<f64> {
    let c = mdp.deadline_penalty();
    (0..mdp.num_states())
        .map(|s| if mdp.is_terminal(s) { 0.0 } else { -c })
        .collect()
}

fn values(mdp: &FiniteMdp, horizon: usize, policy: Option<&[usize]>) -> Vec<f64> {
    let n = mdp.num_states();
    let mut cur = at_horizon(mdp);
    let mut next = vec![0.0; n];
    for _ in 0..horizon {
        backup(mdp, &cur, &mut next, policy);
        if next == cur {
            break;
        }
        std::mem::swap(&mut cur, &mut next);
    }
    cur
}

/// `V_H(s)` for every state: the best expected undiscounted return within `horizon` steps.
pub fn optimal_values(mdp: &FiniteMdp, horizon: usize) -> Vec<f64> {
    values(mdp, horizon, None)
}

/// The best expected undiscounted return from the start distribution within `horizon` steps.
pub fn optimal_value(mdp: &FiniteMdp, horizon: usize) -> f64 {
    start_value(mdp, &optimal_values(mdp, horizon))
}

/// The expected undiscounted return of the stationary `policy` (one action per state) from
/// the start distribution within `horizon` steps. Actions out of range are treated as 0.
pub fn policy_value(mdp: &FiniteMdp, policy: &[usize], horizon: usize) -> f64 {
    let na = mdp.num_actions();
    let pi: Vec<usize> = (0..mdp.num_states())
        .map(|s| policy.get(s).copied().filter(|&a| a < na).unwrap_or(0))
        .collect();
    start_value(mdp, &values(mdp, horizon, Some(&pi)))
}

/// How [`best_return`] found the optimum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum OptimumMethod {
    /// Every trajectory terminates within the horizon (the non-terminal states form a DAG no
    /// deeper than it), so the horizon does not bind: value iteration with gamma = 1.
    Acyclic,
    /// A deterministic MDP whose cycles all lose reward (a proper shortest-path problem): value
    /// iteration with gamma = 1, whose optimal path from the start ends within the horizon,
    /// and no trajectory that is still running at the horizon can beat it
    /// (`horizon * max reward <= V*`), so the finite-horizon optimum equals it.
    ShortestPath,
    /// Backward induction over the horizon, `O(horizon x transitions)`.
    BackwardInduction,
}

/// The best expected undiscounted return within a horizon, and how it was found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BestReturn {
    /// The value from the start distribution.
    pub value: f64,
    /// The method.
    pub method: OptimumMethod,
}

/// Work (state-action-successor updates) above which [`best_return`] refuses backward
/// induction by default.
pub const DEFAULT_MAX_WORK: u64 = 2_000_000_000;

/// The best expected undiscounted return from the start within `horizon` steps, without the
/// `O(horizon x transitions)` sweep where the structure allows (see [`OptimumMethod`]);
/// `None` when backward induction would take more than `max_work` updates.
pub fn best_return(mdp: &FiniteMdp, horizon: usize, max_work: u64) -> Option<BestReturn> {
    if let Some((depth, order)) = dag_order(mdp)
        && depth <= horizon
    {
        // One backward pass in reverse topological order: every successor's value is final
        // before its predecessors read it, so the values are exact in O(transitions).
        let values = dag_values(mdp, &order);
        let mut value = start_value(mdp, &values);
        if mdp.is_deterministic() {
            // The optimal flight's own return, summed in flight order as every policy's
            // return is ([`policy_return`]): the backward pass sums the same rewards in the
            // opposite order, which can differ in the last bits.
            let policy = dag_policy(mdp, &values);
            value = mdp
                .start()
                .iter()
                .map(|&(s, p)| p * walk(mdp, &policy, s, horizon).0)
                .sum();
        }
        return Some(BestReturn {
            value,
            method: OptimumMethod::Acyclic,
        });
    }
    if mdp.is_deterministic() && gamma_one_obstacle(mdp).is_none() {
        let o = DpOptions {
            tol: 1e-13,
            ..DpOptions::new(1.0)
        };
        if let Ok(sol) = value_iteration(mdp, &o) {
            let r_max = (0..mdp.num_states())
                .filter(|&s| !mdp.is_terminal(s))
                .flat_map(|s| (0..mdp.num_actions()).map(move |a| (s, a)))
                .map(|(s, a)| mdp.expected_reward(s, a))
                .fold(f64::NEG_INFINITY, f64::max);
            let c = mdp.deadline_penalty();
            let all_end = mdp.start().iter().all(|&(s0, _)| {
                walk(mdp, &sol.policy, s0, horizon).1
                    && horizon as f64 * r_max - c <= sol.values[s0]
            });
            if all_end {
                return Some(BestReturn {
                    value: start_value(mdp, &sol.values),
                    method: OptimumMethod::ShortestPath,
                });
            }
        }
    }
    let work = (horizon as u64).saturating_mul(mdp.num_transitions() as u64);
    (work <= max_work).then(|| BestReturn {
        value: optimal_value(mdp, horizon),
        method: OptimumMethod::BackwardInduction,
    })
}

/// The expected undiscounted return of a deterministic MDP's policy from state `s` within
/// `horizon` steps, and whether it terminated: the walk itself.
fn walk(mdp: &FiniteMdp, policy: &[usize], mut s: usize, horizon: usize) -> (f64, bool) {
    let mut g = 0.0;
    for _ in 0..horizon {
        if mdp.is_terminal(s) {
            return (g, true);
        }
        let a = policy
            .get(s)
            .copied()
            .filter(|&a| a < mdp.num_actions())
            .unwrap_or(0);
        g += mdp.expected_reward(s, a);
        s = mdp.outcomes(s, a).next().map_or(s, |o| o.0);
    }
    let landed = mdp.is_terminal(s);
    if !landed {
        g -= mdp.deadline_penalty();
    }
    (g, landed)
}

/// The optimal undiscounted values of an MDP whose non-terminal states form a DAG, from a
/// topological `order` of them (terminal states are 0).
fn dag_values(mdp: &FiniteMdp, order: &[usize]) -> Vec<f64> {
    dag_pass(mdp, order, None)
}

/// The greedy policy of optimal acyclic values (lowest action on ties; terminal states 0).
fn dag_policy(mdp: &FiniteMdp, v: &[f64]) -> Vec<usize> {
    let na = mdp.num_actions();
    (0..mdp.num_states())
        .map(|s| {
            if mdp.is_terminal(s) {
                return 0;
            }
            let q = |a: usize| {
                mdp.expected_reward(s, a)
                    + mdp.outcomes(s, a).map(|(t, p, _)| p * v[t]).sum::<f64>()
            };
            (1..na).fold(0, |best, a| if q(a) > q(best) { a } else { best })
        })
        .collect()
}

/// One pass in reverse topological order: the optimal values, or those of `policy`.
fn dag_pass(mdp: &FiniteMdp, order: &[usize], policy: Option<&[usize]>) -> Vec<f64> {
    let mut v = vec![0.0; mdp.num_states()];
    let na = mdp.num_actions();
    for &s in order.iter().rev() {
        let q = |a: usize| {
            mdp.expected_reward(s, a) + mdp.outcomes(s, a).map(|(t, p, _)| p * v[t]).sum::<f64>()
        };
        v[s] = match policy {
            Some(pi) => q(pi.get(s).copied().filter(|&a| a < na).unwrap_or(0)),
            None => (0..na).map(q).fold(f64::NEG_INFINITY, f64::max),
        };
    }
    v
}

/// When the non-terminal states form a DAG under every action: the depth (longest chain of
/// transitions before a terminal state) and a topological order of the non-terminal states;
/// `None` if some cycle exists.
fn dag_order(mdp: &FiniteMdp) -> Option<(usize, Vec<usize>)> {
    let n = mdp.num_states();
    let na = mdp.num_actions();
    let mut indeg = vec![0u32; n];
    for s in (0..n).filter(|&s| !mdp.is_terminal(s)) {
        for a in 0..na {
            for (t, _, _) in mdp.outcomes(s, a) {
                if !mdp.is_terminal(t) {
                    indeg[t] += 1;
                }
            }
        }
    }
    let mut depth = vec![1usize; n];
    let mut queue: Vec<usize> = (0..n)
        .filter(|&s| !mdp.is_terminal(s) && indeg[s] == 0)
        .collect();
    let mut order = Vec::with_capacity(n);
    let mut deepest = 0;
    while let Some(s) = queue.pop() {
        order.push(s);
        deepest = deepest.max(depth[s]);
        for a in 0..na {
            for (t, _, _) in mdp.outcomes(s, a) {
                if !mdp.is_terminal(t) {
                    depth[t] = depth[t].max(depth[s] + 1);
                    indeg[t] -= 1;
                    if indeg[t] == 0 {
                        queue.push(t);
                    }
                }
            }
        }
    }
    let non_terminal = (0..n).filter(|&s| !mdp.is_terminal(s)).count();
    (order.len() == non_terminal).then_some((deepest, order))
}

/// The expected undiscounted return of `policy` from the start within `horizon` steps:
/// walked in `O(horizon)` on a deterministic MDP, in one pass over a topological order where
/// the non-terminal states form a DAG no deeper than the horizon, by backward induction
/// otherwise.
pub fn policy_return(mdp: &FiniteMdp, policy: &[usize], horizon: usize) -> f64 {
    if !mdp.is_deterministic()
        && let Some((depth, order)) = dag_order(mdp)
        && depth <= horizon
    {
        // Every trajectory ends within the horizon: one pass, O(transitions).
        return start_value(mdp, &dag_pass(mdp, &order, Some(policy)));
    }
    if mdp.is_deterministic() {
        mdp.start()
            .iter()
            .map(|&(s, p)| p * walk(mdp, policy, s, horizon).0)
            .sum()
    } else {
        policy_value(mdp, policy, horizon)
    }
}

/// The greedy policy of `values` (one action per state, the lowest on ties; 0 in terminal
/// states): `argmax_a r(s, a) + sum_{s'} p(s' | s, a) values(s')`.
pub fn greedy_policy(mdp: &FiniteMdp, values: &[f64]) -> Vec<usize> {
    dag_policy(mdp, values)
}

/// Whether a stationary policy (one action per state, whatever the steps left) attains the
/// finite-horizon optimum, found by [`stationary_optimum`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stationary {
    /// The stationary policy's return equals the optimum (within `1e-9 max(1, |optimum|)`).
    pub attains: bool,
    /// The expected return of the best stationary policy tried: the optimum when `attains`,
    /// else a lower bound on the best stationary return.
    pub value: f64,
    /// That policy.
    pub policy: Vec<usize>,
}

/// Whether a stationary policy attains `optimum`, the best return within `horizon` steps.
/// The candidates are the greedy policies of the optimal values `V_h`, `h` steps left: every
/// `h` up to the horizon on a deterministic MDP (each walked in `O(horizon)`), the last two on
/// a stochastic one; the recursion stops at a fixed point, whose greedy policy is then the
/// same for every later `h`. Each candidate is evaluated exactly by [`policy_return`]; the
/// best is returned. `attains = false` means none of them does (the best stationary return is
/// at least `value`). `None` when the backward induction would take more than `max_work`
/// updates.
pub fn stationary_optimum(
    mdp: &FiniteMdp,
    horizon: usize,
    optimum: f64,
    max_work: u64,
) -> Option<Stationary> {
    let work = (horizon as u64).saturating_mul(mdp.num_transitions() as u64);
    if work > max_work {
        return None;
    }
    let n = mdp.num_states();
    let det = mdp.is_deterministic();
    let tol = 1e-9 * optimum.abs().max(1.0);
    let mut best: Option<Stationary> = None;
    let mut last: Vec<usize> = Vec::new();
    let mut cur = at_horizon(mdp);
    let mut next = vec![0.0; n];
    for h in 1..=horizon.max(1) {
        backup(mdp, &cur, &mut next, None);
        let fixed = next == cur;
        std::mem::swap(&mut cur, &mut next);
        if det || fixed || h + 1 >= horizon {
            let policy = greedy_policy(mdp, &cur);
            if policy != last {
                let value = policy_return(mdp, &policy, horizon);
                if best.as_ref().is_none_or(|b| value > b.value) {
                    best = Some(Stationary {
                        attains: value >= optimum - tol,
                        value,
                        policy: policy.clone(),
                    });
                }
                last = policy;
            }
        }
        if fixed || best.as_ref().is_some_and(|b| b.attains) {
            break;
        }
    }
    best
}

/// The expected undiscounted return from the start within `horizon` steps of the stochastic
/// stationary policy `probs` (`num_states x num_actions`, row-major; row `s` the probability
/// of each action in `s`), by backward induction (stopping at a fixed point). Rows of terminal
/// states are not read.
pub fn stochastic_policy_return(mdp: &FiniteMdp, probs: &[f64], horizon: usize) -> f64 {
    let (n, na) = (mdp.num_states(), mdp.num_actions());
    debug_assert_eq!(probs.len(), n * na);
    let mut cur = at_horizon(mdp);
    let mut next = vec![0.0; n];
    for _ in 0..horizon {
        for (s, v) in next.iter_mut().enumerate() {
            if mdp.is_terminal(s) {
                *v = 0.0;
                continue;
            }
            *v = (0..na)
                .filter(|&a| probs[s * na + a] != 0.0)
                .map(|a| {
                    let q = mdp.expected_reward(s, a)
                        + mdp.outcomes(s, a).map(|(t, p, _)| p * cur[t]).sum::<f64>();
                    probs[s * na + a] * q
                })
                .sum();
        }
        if next == cur {
            break;
        }
        std::mem::swap(&mut cur, &mut next);
    }
    start_value(mdp, &cur)
}

/// The optimal time-dependent policy within `horizon` steps: row `t` (`t = 0..horizon`, the
/// steps taken) holds the greedy action of every state with `horizon - t` steps left,
/// `greedy(V_{horizon - t - 1})` (lowest action on ties), `horizon x num_states` row-major.
/// Rows past a fixed point of the recursion repeat it.
pub fn time_dependent_policy(mdp: &FiniteMdp, horizon: usize) -> Vec<usize> {
    let n = mdp.num_states();
    let mut out = vec![0usize; horizon * n];
    let mut cur = at_horizon(mdp);
    let mut next = vec![0.0; n];
    let mut fixed = false;
    // Steps left k = 1..=horizon: the action uses V_{k-1} (= cur before the backup).
    for k in 1..=horizon {
        let row = horizon - k;
        let pi = greedy_policy(mdp, &cur);
        out[row * n..(row + 1) * n].copy_from_slice(&pi);
        if fixed {
            // Every earlier row (more steps left) is the same greedy policy.
            for r in 0..row {
                out.copy_within(row * n..(row + 1) * n, r * n);
            }
            break;
        }
        backup(mdp, &cur, &mut next, None);
        fixed = next == cur;
        std::mem::swap(&mut cur, &mut next);
    }
    out
}

/// The expected undiscounted return from the start within `horizon` steps of the
/// time-dependent policy `policy` (`horizon x num_states`, row `t` the action after `t`
/// steps), by backward induction. Actions out of range are treated as 0.
pub fn time_dependent_policy_return(mdp: &FiniteMdp, policy: &[usize], horizon: usize) -> f64 {
    let n = mdp.num_states();
    let na = mdp.num_actions();
    debug_assert_eq!(policy.len(), horizon * n);
    let mut cur = at_horizon(mdp);
    let mut next = vec![0.0; n];
    for row in (0..horizon).rev() {
        for (s, v) in next.iter_mut().enumerate() {
            if mdp.is_terminal(s) {
                *v = 0.0;
                continue;
            }
            let a = policy[row * n + s];
            let a = if a < na { a } else { 0 };
            *v = mdp.expected_reward(s, a)
                + mdp.outcomes(s, a).map(|(t, p, _)| p * cur[t]).sum::<f64>();
        }
        std::mem::swap(&mut cur, &mut next);
    }
    start_value(mdp, &cur)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mdp::Transition;

    /// A line 0 - 1 - 2 (terminal). Action 0 moves right (reward 1), action 1 stays (reward 0.5).
    fn line() -> FiniteMdp {
        FiniteMdp::new(
            3,
            2,
            vec![(0, 1.0)],
            vec![2],
            vec![
                Transition::new(0, 0, 1, 1.0, 1.0),
                Transition::new(0, 1, 0, 1.0, 0.5),
                Transition::new(1, 0, 2, 1.0, 1.0),
                Transition::new(1, 1, 1, 1.0, 0.5),
            ],
        )
        .unwrap()
    }

    #[test]
    fn hand_values() {
        let m = line();
        // Horizon 1: best is to stay or move, both... move gives 1 > 0.5.
        assert_eq!(optimal_value(&m, 1), 1.0);
        // Horizon 2: move twice = 2.
        assert_eq!(optimal_value(&m, 2), 2.0);
        // Horizon 10: staying 8 times then moving twice = 8 * 0.5 + 2 = 6 beats moving (2).
        assert_eq!(optimal_value(&m, 10), 6.0);
        // The "always move" policy gets 2 whatever the horizon >= 2; "always stay" 0.5 H.
        assert_eq!(policy_value(&m, &[0, 0, 0], 10), 2.0);
        assert_eq!(policy_value(&m, &[1, 1, 0], 10), 5.0);
        assert_eq!(policy_value(&m, &[0, 0, 0], 1), 1.0);
    }

    #[test]
    fn a_deadline_penalty_charges_the_flights_still_running_at_the_horizon() {
        let m = line().with_deadline_penalty(100.0);
        // Horizon 1: moving once leaves the flight running (1 - 100), staying too (0.5 - 100).
        assert_eq!(optimal_value(&m, 1), -99.0);
        // Horizon 2 and more: landing avoids the crash; staying until the last two steps still
        // pays (8 * 0.5 + 2 at horizon 10), as without the penalty.
        assert_eq!(optimal_value(&m, 2), 2.0);
        assert_eq!(optimal_value(&m, 10), 6.0);
        // "Always stay" crashes: 0.5 H - 100, walked or by induction.
        assert_eq!(policy_value(&m, &[1, 1, 0], 10), 5.0 - 100.0);
        assert_eq!(policy_return(&m, &[1, 1, 0], 10), 5.0 - 100.0);
        assert_eq!(policy_return(&m, &[0, 0, 0], 10), 2.0);
        let b = best_return(&m, 10, u64::MAX).unwrap();
        assert_eq!(b.value, 6.0);
    }

    #[test]
    fn best_return_takes_the_shortcuts_only_when_they_are_exact() {
        // The line with a paying "stay": backward induction (staying pays until the limit).
        let m = line();
        let b = best_return(&m, 10, u64::MAX).unwrap();
        assert_eq!((b.value, b.method), (6.0, OptimumMethod::BackwardInduction));
        assert_eq!(best_return(&m, 10, 5), None, "over the work budget");
        // With a costly stay the shortest path is exact and found without the sweep.
        let costly = FiniteMdp::new(
            3,
            2,
            vec![(0, 1.0)],
            vec![2],
            vec![
                Transition::new(0, 0, 1, 1.0, -1.0),
                Transition::new(0, 1, 0, 1.0, -0.5),
                Transition::new(1, 0, 2, 1.0, -1.0),
                Transition::new(1, 1, 1, 1.0, -0.5),
            ],
        )
        .unwrap();
        for h in [4, 10, 100] {
            let b = best_return(&costly, h, u64::MAX).unwrap();
            assert_eq!(b.method, OptimumMethod::ShortestPath);
            assert!((b.value - optimal_value(&costly, h)).abs() < 1e-9, "{h}");
            assert!((b.value + 2.0).abs() < 1e-9);
        }
        // Short horizons: staying (-0.5 a step) beats the path (-2) until 4 steps, and the
        // shortcut's condition (horizon x max reward <= V*) sees it, leaving it to the sweep.
        for (h, want) in [(1, -0.5), (2, -1.0), (3, -1.5)] {
            let b = best_return(&costly, h, u64::MAX).unwrap();
            assert_eq!(
                (b.value, b.method),
                (want, OptimumMethod::BackwardInduction)
            );
        }
        // A DAG: every trajectory ends within its depth.
        let dag = FiniteMdp::new(
            3,
            2,
            vec![(0, 1.0)],
            vec![2],
            vec![
                Transition::new(0, 0, 1, 0.5, 3.0),
                Transition::new(0, 0, 2, 0.5, 3.0),
                Transition::new(0, 1, 2, 1.0, 1.0),
                Transition::new(1, 0, 2, 1.0, 2.0),
                Transition::new(1, 1, 2, 1.0, 5.0),
            ],
        )
        .unwrap();
        let b = best_return(&dag, 2, u64::MAX).unwrap();
        assert_eq!(b.method, OptimumMethod::Acyclic);
        assert!((b.value - optimal_value(&dag, 2)).abs() < 1e-12);
        assert!((b.value - 5.5).abs() < 1e-12);
    }

    #[test]
    fn policy_return_walks_deterministic_models() {
        let m = line();
        for h in [1, 2, 5, 10] {
            for pol in [[0, 0, 0], [1, 1, 0], [1, 0, 0], [0, 1, 0]] {
                assert_eq!(
                    policy_return(&m, &pol, h),
                    policy_value(&m, &pol, h),
                    "{pol:?} {h}"
                );
            }
        }
    }

    #[test]
    fn one_pass_over_a_dag_equals_backward_induction() {
        // A stochastic DAG: 0 -> {1, 2}, 1 -> {2, 3}, 2 -> 3 (terminal), two actions each.
        let dag = FiniteMdp::new(
            4,
            2,
            vec![(0, 1.0)],
            vec![3],
            vec![
                Transition::new(0, 0, 1, 0.3, 1.0),
                Transition::new(0, 0, 2, 0.7, -2.0),
                Transition::new(0, 1, 2, 1.0, 0.5),
                Transition::new(1, 0, 2, 0.5, 4.0),
                Transition::new(1, 0, 3, 0.5, -1.0),
                Transition::new(1, 1, 3, 1.0, 2.0),
                Transition::new(2, 0, 3, 1.0, -3.0),
                Transition::new(2, 1, 3, 1.0, 1.0),
            ],
        )
        .unwrap();
        assert!(dag_order(&dag).is_some_and(|(d, _)| d == 3));
        for pol in [[0, 0, 0, 0], [1, 1, 1, 0], [0, 1, 0, 0], [1, 0, 1, 0]] {
            let one = policy_return(&dag, &pol, 5);
            let bi = policy_value(&dag, &pol, 5);
            assert!((one - bi).abs() < 1e-12, "{pol:?}: {one} vs {bi}");
        }
        let b = best_return(&dag, 5, u64::MAX).unwrap();
        assert_eq!(b.method, OptimumMethod::Acyclic);
        assert!((b.value - optimal_value(&dag, 5)).abs() < 1e-12);
    }

    #[test]
    fn stochastic_expectation() {
        // From 0, action 0 reaches the terminal 1 with p = 0.5 (reward 2) or stays (reward 0).
        let m = FiniteMdp::new(
            2,
            1,
            vec![(0, 1.0)],
            vec![1],
            vec![
                Transition::new(0, 0, 1, 0.5, 2.0),
                Transition::new(0, 0, 0, 0.5, 0.0),
            ],
        )
        .unwrap();
        // V_H = sum_{k<H} 0.5^k * 0.5 * 2 = 2 (1 - 0.5^H).
        for h in 1..20 {
            let want = 2.0 * (1.0 - 0.5f64.powi(h as i32));
            assert!((optimal_value(&m, h) - want).abs() < 1e-12);
        }
    }

    /// Every stationary policy of a small MDP, by brute force.
    fn all_policies(ns: usize, na: usize) -> Vec<Vec<usize>> {
        let mut out = vec![vec![]];
        for _ in 0..ns {
            out = out
                .into_iter()
                .flat_map(|p: Vec<usize>| {
                    (0..na).map(move |a| {
                        let mut q = p.clone();
                        q.push(a);
                        q
                    })
                })
                .collect();
        }
        out
    }

    /// A loop 0 <-> 1 with a costly exit to 2 (terminal) from 1: staying pays 1 per step,
    /// the exit pays `bonus`. With a short horizon the best is to loop then exit at the last
    /// step, which no stationary policy does.
    fn loop_exit(bonus: f64) -> FiniteMdp {
        FiniteMdp::new(
            3,
            2,
            vec![(0, 1.0)],
            vec![2],
            vec![
                Transition::new(0, 0, 1, 1.0, 1.0),
                Transition::new(0, 1, 1, 1.0, 1.0),
                Transition::new(1, 0, 0, 1.0, 1.0),
                Transition::new(1, 1, 2, 1.0, bonus),
            ],
        )
        .unwrap()
    }

    #[test]
    fn stationary_optimum_agrees_with_brute_force() {
        for (bonus, horizon) in [(0.5, 4), (5.0, 4), (5.0, 2), (1.5, 3), (10.0, 6)] {
            let m = loop_exit(bonus);
            let opt = optimal_value(&m, horizon);
            let best = all_policies(3, 2)
                .iter()
                .map(|p| policy_return(&m, p, horizon))
                .fold(f64::NEG_INFINITY, f64::max);
            let st = stationary_optimum(&m, horizon, opt, u64::MAX).unwrap();
            assert_eq!(
                st.attains,
                best >= opt - 1e-12,
                "bonus {bonus}, horizon {horizon}"
            );
            assert!(st.value <= best + 1e-12);
            // On these the greedy candidates find the best stationary policy.
            assert_eq!(st.value, best, "bonus {bonus}, horizon {horizon}");
            assert_eq!(st.value, policy_return(&m, &st.policy, horizon));
            if st.attains {
                assert!((st.value - opt).abs() < 1e-12);
            }
        }
        // Horizon 4, bonus 5: loop three steps then exit (3 + 5 = 8); a stationary policy
        // exits at step 2 (1 + 5 = 6) or never (4).
        let m = loop_exit(5.0);
        assert_eq!(optimal_value(&m, 4), 8.0);
        let st = stationary_optimum(&m, 4, 8.0, u64::MAX).unwrap();
        assert!(!st.attains);
        assert_eq!(st.value, 6.0);
        assert!(stationary_optimum(&m, 4, 8.0, 3).is_none());
    }

    #[test]
    fn stochastic_policy_return_is_the_mixture_of_deterministic_ones() {
        // One decision at state 0 then deterministic: the return is linear in the mixture.
        let m = line();
        for horizon in [1, 2, 5] {
            let stay = policy_return(&m, &[1, 1, 0], horizon);
            let go = policy_return(&m, &[0, 0, 0], horizon);
            let det = |a: usize| {
                let mut p = vec![0.0; 6];
                for s in 0..3 {
                    p[s * 2 + a] = 1.0;
                }
                p
            };
            assert_eq!(stochastic_policy_return(&m, &det(1), horizon), stay);
            assert_eq!(stochastic_policy_return(&m, &det(0), horizon), go);
        }
        // Uniform on the line, horizon 2 from 0: first step 0.5 * 1 + 0.5 * 0.5 = 0.75, then
        // from 1 (p 0.5): 0.75; from 0 (p 0.5): 0.75. Total 1.5.
        let u = vec![0.5; 6];
        assert!((stochastic_policy_return(&m, &u, 2) - 1.5).abs() < 1e-15);
    }

    #[test]
    fn the_time_dependent_policy_attains_the_optimum() {
        for (bonus, horizon) in [(0.5, 4), (5.0, 4), (5.0, 2), (1.5, 3), (10.0, 6), (10.0, 1)] {
            let m = loop_exit(bonus);
            let pi = time_dependent_policy(&m, horizon);
            assert_eq!(pi.len(), horizon * 3);
            let v = time_dependent_policy_return(&m, &pi, horizon);
            assert!(
                (v - optimal_value(&m, horizon)).abs() < 1e-12,
                "{bonus} {horizon}"
            );
            // A stationary policy repeated in every row returns what policy_return says.
            for st in all_policies(3, 2) {
                let rows: Vec<usize> = (0..horizon).flat_map(|_| st.iter().copied()).collect();
                assert_eq!(
                    time_dependent_policy_return(&m, &rows, horizon),
                    policy_return(&m, &st, horizon)
                );
            }
        }
        // Horizon 4, bonus 5: loop, loop, loop, exit: the rows at 1 differ by time.
        let pi = time_dependent_policy(&loop_exit(5.0), 4);
        assert_eq!(pi[3 * 3 + 1], 1);
        assert_eq!(pi[1], 0);
    }
}
