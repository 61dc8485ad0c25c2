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

fn values(mdp: &FiniteMdp, horizon: usize, policy: Option<&[usize]>) -> Vec<f64> {
    let n = mdp.num_states();
    let c = mdp.deadline_penalty();
    let mut cur: Vec<f64> = (0..n)
        .map(|s| if mdp.is_terminal(s) { 0.0 } else { -c })
        .collect();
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
}
