//! Learners against oracles: DP's Q*, the Q of the uniform policy, the cliff walk's textbook
//! behaviour, and exact reproducibility.

use aru_rl::dp::{self, DpOptions};
use aru_rl::gallery::{self, CLIFF_COLS};
use aru_rl::learn::{self, Algorithm, LearnConfig, q0_ratio, select_gamma};
use aru_rl::{Env, FiniteMdp, QTable, Schedule, Step, Transition};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::ops::ControlFlow;

/// A small stochastic MDP: 3 non-terminal states, 2 actions, terminal 3; two start states.
fn stochastic() -> FiniteMdp {
    FiniteMdp::new(
        4,
        2,
        vec![(0, 0.7), (1, 0.3)],
        vec![3],
        vec![
            Transition::new(0, 0, 1, 0.8, 1.0),
            Transition::new(0, 0, 0, 0.2, -1.0),
            Transition::new(0, 1, 2, 0.6, 0.0),
            Transition::new(0, 1, 3, 0.4, 2.0),
            Transition::new(1, 0, 2, 0.5, 3.0),
            Transition::new(1, 0, 0, 0.5, 0.0),
            Transition::new(1, 1, 3, 1.0, 1.0),
            Transition::new(2, 0, 3, 0.9, 4.0),
            Transition::new(2, 0, 2, 0.1, -2.0),
            Transition::new(2, 1, 0, 1.0, 0.5),
        ],
    )
    .unwrap()
}

/// Q of the uniformly random policy, by fixed-point iteration on the model.
fn q_uniform(m: &FiniteMdp, gamma: f64) -> QTable {
    let (n, na) = (m.num_states(), m.num_actions());
    let mut q = QTable::new(n, na, 0.0);
    for _ in 0..10_000 {
        let mut next = QTable::new(n, na, 0.0);
        for s in 0..n {
            if m.is_terminal(s) {
                continue;
            }
            for a in 0..na {
                let boot: f64 = m
                    .outcomes(s, a)
                    .map(|(s2, p, _)| p * q.row(s2).iter().sum::<f64>() / na as f64)
                    .sum();
                next.set(s, a, m.expected_reward(s, a) + gamma * boot);
            }
        }
        q = next;
    }
    q
}

fn max_abs_diff(a: &QTable, b: &QTable, m: &FiniteMdp) -> f64 {
    let mut d: f64 = 0.0;
    for s in 0..m.num_states() {
        for x in 0..m.num_actions() {
            d = d.max((a.get(s, x) - b.get(s, x)).abs());
        }
    }
    d
}

fn run(m: &FiniteMdp, cfg: &LearnConfig, seed: u64) -> learn::LearnOutcome {
    let mut env = m.clone();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    learn::learn(&mut env, cfg, &mut rng, |_| ControlFlow::Continue(())).unwrap()
}

/// Uniform exploration with a decaying alpha: the off-policy learners converge to Q*, the
/// on-policy ones to the Q of the (uniform) behaviour policy.
fn converging(algorithm: Algorithm) -> LearnConfig {
    LearnConfig {
        episodes: 100_000,
        gamma: 0.8,
        alpha: Schedule::Exponential {
            from: 0.5,
            floor: 0.0002,
            decay: 0.9999,
        },
        epsilon: Schedule::constant(1.0),
        max_steps: 200,
        ..LearnConfig::new(algorithm, 0)
    }
}

#[test]
fn off_policy_learners_approach_dp_q_star() {
    let m = stochastic();
    let star = dp::value_iteration(&m, &DpOptions::new(0.8)).unwrap();
    for algo in [Algorithm::QLearning, Algorithm::DoubleQ] {
        for seed in [1, 2] {
            let out = run(&m, &converging(algo), seed);
            let d = max_abs_diff(&out.q, &star.q, &m);
            eprintln!("{} seed {seed}: max |Q - Q*| = {d}", algo.name());
            assert!(d < 0.08, "{}: max |Q - Q*| = {d}", algo.name());
            assert_eq!(out.q.greedy_policy()[..3], star.policy[..3]);
        }
    }
}

#[test]
fn on_policy_learners_approach_the_behaviour_policy_q() {
    let m = stochastic();
    let qu = q_uniform(&m, 0.8);
    let star = dp::value_iteration(&m, &DpOptions::new(0.8)).unwrap();
    // The oracles differ enough to tell the rules apart.
    assert!(max_abs_diff(&qu, &star.q, &m) > 0.5);
    for algo in [Algorithm::Sarsa, Algorithm::ExpectedSarsa] {
        for seed in [1, 2] {
            let out = run(&m, &converging(algo), seed);
            let d = max_abs_diff(&out.q, &qu, &m);
            eprintln!("{} seed {seed}: max |Q - Q_uniform| = {d}", algo.name());
            assert!(d < 0.08, "{}: max |Q - Q_uniform| = {d}", algo.name());
        }
    }
}

fn cliff_cfg(algorithm: Algorithm) -> LearnConfig {
    LearnConfig {
        episodes: 500,
        gamma: 1.0,
        alpha: Schedule::constant(0.5),
        epsilon: Schedule::constant(0.1),
        max_steps: 10_000,
        ..LearnConfig::new(algorithm, 0)
    }
}

#[test]
fn cliff_walk_sarsa_safe_q_learning_optimal() {
    // Sutton & Barto Example 6.6: with epsilon = 0.1, Q-learning learns the optimal path along
    // the cliff edge (13 steps, return -13) but does worse online; SARSA learns a safer path.
    let m = gallery::cliff_walk();
    let best = dp::max_expected_return(&m, &DpOptions::new(1.0)).unwrap();
    assert_eq!(best, -13.0);
    let edge_row = 2 * CLIFF_COLS + 1..3 * CLIFF_COLS - 1; // row 2, columns 1..=10
    for seed in [3, 4, 5] {
        let ql = run(&m, &cliff_cfg(Algorithm::QLearning), seed);
        let sa = run(&m, &cliff_cfg(Algorithm::Sarsa), seed);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
        let ql_path = learn::greedy_rollout(&mut m.clone(), &ql.q, 100, &mut rng);
        let sa_path = learn::greedy_rollout(&mut m.clone(), &sa.q, 100, &mut rng);
        assert!(ql_path.terminated && sa_path.terminated);
        assert_eq!(
            ql_path.total_reward(),
            -13.0,
            "Q-learning path {:?}",
            ql_path.states
        );
        assert!(
            ql_path
                .states
                .iter()
                .filter(|s| edge_row.contains(s))
                .count()
                == 10
        );
        assert!(
            sa_path.total_reward() < -13.0,
            "SARSA path {:?}",
            sa_path.states
        );
        assert!(
            !sa_path.states.iter().any(|s| edge_row.contains(s)),
            "SARSA walks the cliff edge: {:?}",
            sa_path.states
        );
        let online = |o: &learn::LearnOutcome| {
            o.episodes[400..].iter().map(|r| r.return_).sum::<f64>() / 100.0
        };
        let (q_on, s_on) = (online(&ql), online(&sa));
        eprintln!(
            "seed {seed}: online return Q-learning {q_on}, SARSA {s_on}; SARSA path {:?}",
            sa_path.states
        );
        assert!(s_on > q_on + 5.0, "online: SARSA {s_on}, Q-learning {q_on}");
    }
}

#[test]
fn same_seed_same_outcome_and_records_are_consistent() {
    let m = stochastic();
    for algo in Algorithm::ALL {
        let cfg = LearnConfig {
            episodes: 300,
            max_steps: 7,
            q_init: 0.25,
            ..LearnConfig::new(algo, 0)
        };
        let a = run(&m, &cfg, 42);
        let b = run(&m, &cfg, 42);
        assert_eq!(a, b);
        let c = run(&m, &cfg, 43);
        assert_ne!(a.episodes, c.episodes);
        assert_eq!(a.episodes.len(), 300);
        assert_eq!(
            a.steps_total,
            a.episodes.iter().map(|r| r.steps as u64).sum::<u64>()
        );
        assert!(a.q.is_finite());
        for (i, r) in a.episodes.iter().enumerate() {
            assert_eq!(r.episode, i);
            assert!(r.steps >= 1 && r.steps <= 7);
            assert!(r.terminated != r.truncated);
            assert_eq!(r.truncated, r.steps == 7 && !r.terminated);
            assert!((r.avg_reward - r.return_ / r.steps as f64).abs() < 1e-12);
            let lo = i.saturating_sub(99);
            let ar =
                a.episodes[lo..=i].iter().map(|x| x.return_).sum::<f64>() / (i - lo + 1) as f64;
            assert!((r.running_ar - ar).abs() < 1e-9);
            assert_eq!(r.ratio, q0_ratio(r.q0, r.running_ar));
            assert!(r.start_state == 0 || r.start_state == 1);
        }
        // Q0 of the first episode is the initial value.
        assert_eq!(a.episodes[0].q0, 0.25);
    }
}

#[test]
fn observer_sees_every_episode_and_can_stop() {
    let m = stochastic();
    let mut env = m.clone();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut seen = Vec::new();
    let cfg = LearnConfig::new(Algorithm::Sarsa, 50);
    let out = learn::learn(&mut env, &cfg, &mut rng, |r| {
        seen.push(r.episode);
        if r.episode == 9 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })
    .unwrap();
    assert_eq!(seen, (0..10).collect::<Vec<_>>());
    assert_eq!(out.episodes.len(), 10);
    assert!(out.stopped_early);
}

/// A hand-computed single update of each rule: a one-state MDP, one step per episode.
#[test]
fn one_step_updates_by_hand() {
    // State 0, actions 0/1, both lead to 0 (not terminal), reward 1 for a=0 and 0 for a=1;
    // max_steps 1 so every episode is one truncated step (bootstrap).
    let m = FiniteMdp::new(
        1,
        2,
        vec![(0, 1.0)],
        vec![],
        vec![
            Transition::new(0, 0, 0, 1.0, 1.0),
            Transition::new(0, 1, 0, 1.0, 0.0),
        ],
    )
    .unwrap();
    let cfg = |algo| LearnConfig {
        episodes: 1,
        gamma: 0.5,
        alpha: Schedule::constant(0.5),
        epsilon: Schedule::constant(0.0),
        q_init: 2.0,
        max_steps: 1,
        ..LearnConfig::new(algo, 0)
    };
    // Ties at Q = 2: the first action is random; whichever a is taken,
    // Q-learning: Q(0,a) = 2 + 0.5 (r + 0.5 * 2 - 2) = 1.5 + 0.5 r.
    for algo in [
        Algorithm::QLearning,
        Algorithm::Sarsa,
        Algorithm::ExpectedSarsa,
        Algorithm::DoubleQ,
    ] {
        let out = run(&m, &cfg(algo), 9);
        let r = out.episodes[0].return_;
        let a = if r == 1.0 { 0 } else { 1 };
        assert!(out.episodes[0].truncated);
        let want = match algo {
            Algorithm::DoubleQ => 0.5 * (2.0 + (1.5 + 0.5 * r)), // one of the two tables moved
            _ => 1.5 + 0.5 * r,
        };
        assert_eq!(out.q.get(0, a), want, "{}", algo.name());
        assert_eq!(out.q.get(0, 1 - a), 2.0);
    }
}

/// An Env that is not a FiniteMdp: a corridor that truncates itself after 3 steps.
struct Corridor {
    pos: usize,
    t: usize,
}

impl Env for Corridor {
    fn num_states(&self) -> usize {
        5
    }
    fn num_actions(&self) -> usize {
        2
    }
    fn reset<R: rand::Rng + ?Sized>(&mut self, _rng: &mut R) -> usize {
        self.pos = 0;
        self.t = 0;
        0
    }
    fn step<R: rand::Rng + ?Sized>(&mut self, action: usize, _rng: &mut R) -> Step {
        self.t += 1;
        self.pos = if action == 1 {
            self.pos + 1
        } else {
            self.pos.saturating_sub(1)
        };
        Step {
            next_state: self.pos,
            reward: if self.pos == 4 { 1.0 } else { 0.0 },
            terminated: self.pos == 4,
            truncated: self.t >= 6 && self.pos != 4,
        }
    }
}

#[test]
fn custom_env_truncation_and_rollout() {
    let mut env = Corridor { pos: 0, t: 0 };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let cfg = LearnConfig {
        episodes: 400,
        ..LearnConfig::new(Algorithm::QLearning, 0)
    };
    let out = learn::learn(&mut env, &cfg, &mut rng, |_| ControlFlow::Continue(())).unwrap();
    assert!(out.episodes.iter().all(|r| r.steps <= 6));
    assert!(out.episodes.iter().any(|r| r.truncated));
    let path = learn::greedy_rollout(&mut env, &out.q, 10, &mut rng);
    assert_eq!(path.states, vec![0, 1, 2, 3, 4]);
    assert_eq!(path.actions, vec![1, 1, 1, 1]);
    assert!(path.terminated && !path.truncated);
    // Q* of "right" in state 3 is 1, in state 0 gamma^3.
    assert!((out.q.get(3, 1) - 1.0).abs() < 1e-6);
    assert!((out.q.get(0, 1) - 0.8f64.powi(3)).abs() < 1e-3);
}

#[test]
fn gamma_selection() {
    let rec = |ratio: f64| learn::EpisodeRecord {
        episode: 0,
        start_state: 0,
        return_: 0.0,
        steps: 1,
        avg_reward: 0.0,
        q0: 0.0,
        running_ar: 0.0,
        ratio,
        discounted_return: 0.0,
        running_ar_discounted: 0.0,
        ratio_consistent: ratio,
        terminated: true,
        truncated: false,
        alpha: 0.9,
        epsilon: 0.3,
    };
    let a: Vec<_> = [5.0, 0.09, 0.07].map(rec).to_vec(); // last 2: mean 0.08
    let b: Vec<_> = [0.0, 0.2, 0.04].map(rec).to_vec(); // last 2: mean 0.12
    let c: Vec<_> = [9.0, 0.05, 0.05].map(rec).to_vec(); // 0.05
    let sel = select_gamma(&[(0.5, &a), (0.8, &b), (0.9, &c)], 2, 0.1);
    assert_eq!(sel.selected_gamma(), Some(0.9));
    assert!((sel.candidates[0].final_ratio - 0.08).abs() < 1e-12);
    assert!(!sel.candidates[1].qualifies);
    let none = select_gamma(&[(0.8, &b)], 2, 0.1);
    assert_eq!(none.selected, None);
    assert_eq!(learn::final_ratio(&[], 100), f64::INFINITY);
    assert_eq!(q0_ratio(0.0, 0.0), 0.0);
    assert_eq!(q0_ratio(1.0, -1.0), f64::INFINITY);
    assert!((q0_ratio(3.0, 1.0) - 0.5).abs() < 1e-15);
}

#[test]
fn refuses_bad_configs() {
    let m = stochastic();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let bad = [
        LearnConfig {
            episodes: 0,
            ..LearnConfig::new(Algorithm::QLearning, 1)
        },
        LearnConfig {
            gamma: 1.1,
            ..LearnConfig::new(Algorithm::QLearning, 1)
        },
        LearnConfig {
            alpha: Schedule::constant(0.0),
            ..LearnConfig::new(Algorithm::QLearning, 1)
        },
        LearnConfig {
            epsilon: Schedule::constant(1.5),
            ..LearnConfig::new(Algorithm::QLearning, 1)
        },
        LearnConfig {
            q_init: f64::NAN,
            ..LearnConfig::new(Algorithm::QLearning, 1)
        },
        LearnConfig {
            max_steps: 0,
            ..LearnConfig::new(Algorithm::QLearning, 1)
        },
        LearnConfig {
            window: 0,
            ..LearnConfig::new(Algorithm::QLearning, 1)
        },
    ];
    let names = [
        "episodes",
        "gamma",
        "alpha",
        "epsilon",
        "q_init",
        "max_steps",
        "window",
    ];
    for (cfg, name) in bad.iter().zip(names) {
        let e =
            learn::learn(&mut m.clone(), cfg, &mut rng, |_| ControlFlow::Continue(())).unwrap_err();
        assert!(e.to_string().starts_with(name), "{e}");
    }
}

#[test]
fn epsilon_greedy_ties_are_uniform() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let row = [1.0, 3.0, 3.0, 0.0, 3.0];
    let mut counts = [0usize; 5];
    for _ in 0..30_000 {
        counts[learn::epsilon_greedy(&row, 0.0, &mut rng)] += 1;
    }
    assert_eq!((counts[0], counts[3]), (0, 0));
    for &i in &[1, 2, 4] {
        assert!(
            (counts[i] as f64 / 30_000.0 - 1.0 / 3.0).abs() < 0.015,
            "{counts:?}"
        );
    }
    // eps = 1: uniform over all five.
    let mut counts = [0usize; 5];
    for _ in 0..50_000 {
        counts[learn::epsilon_greedy(&row, 1.0, &mut rng)] += 1;
    }
    for c in counts {
        assert!((c as f64 / 50_000.0 - 0.2).abs() < 0.01, "{counts:?}");
    }
}

#[test]
fn example_files_parse_and_solve_as_documented() {
    let cliff = FiniteMdp::from_json_str(include_str!("../examples-data/cliff-walk.json")).unwrap();
    assert_eq!(cliff, gallery::cliff_walk());
    let two = FiniteMdp::from_json_str(include_str!("../examples-data/two-state.json")).unwrap();
    let s = dp::policy_iteration(&two, &DpOptions::new(0.5)).unwrap();
    assert!((s.values[0] - 20.0 / 9.0).abs() < 1e-12 && (s.values[1] - 5.0).abs() < 1e-12);
    assert_eq!(s.policy, vec![1, 0, 0]);
    let s = dp::value_iteration(&two, &DpOptions::new(0.9)).unwrap();
    assert!((s.values[0] - 10.0).abs() < 1e-8 && (s.values[1] - 11.0).abs() < 1e-8);
    assert_eq!(s.policy, vec![0, 1, 0]);
    assert!(dp::value_iteration(&two, &DpOptions::new(1.0)).is_err());
}
