//! The optimum is what its name says, adversarially: hand-written and random policies, flown in
//! the environment the learners train in, never beat it; the greedy evaluation runs on its own
//! random stream; a fixed policy's evaluation curve is flat and converged from the start.

use aru_config::{MethodKind, load};
use aru_experiment::method::method;
use aru_experiment::rng::{Stream, stream_rng};
use aru_experiment::run::fly;
use aru_experiment::{Policy, SavedPolicy, Setup, run_one};
use aru_rl::Env;
use aru_uav::grid::{EAST, NORTH};
use aru_uav::scenario::ScenarioKind;
use aru_uav::scenario::{OptimumKind, Scenario};
use rand::{RngExt, SeedableRng};

fn setup(sets: &[&str], kind: ScenarioKind, episodes: usize) -> Setup {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let v = load(&[], &sets).unwrap();
    Setup::new(&v, kind, episodes).unwrap()
}

/// A fixed action per state.
#[derive(Debug)]
struct Fixed(Vec<usize>, usize);

impl Policy for Fixed {
    fn action(&self, s: usize) -> usize {
        self.0[s]
    }
    fn value(&self, _: usize) -> f64 {
        0.0
    }
    fn num_states(&self) -> usize {
        self.0.len()
    }
    fn num_actions(&self) -> usize {
        self.1
    }
    fn saved(&self) -> SavedPolicy {
        unimplemented!("not saved in these tests")
    }
}

/// Flies `p` `n` times; mean and standard error of the undiscounted return.
fn flown(s: &Setup, p: &dyn Policy, n: usize) -> (f64, f64) {
    let mut w = s.world.clone();
    let mut rng = stream_rng(99, Stream::Evaluation);
    let xs: Vec<f64> = (0..n)
        .map(|_| fly(s, &mut w, p, &mut rng).return_)
        .collect();
    let m = xs.iter().sum::<f64>() / n as f64;
    let var = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64;
    (m, (var / n as f64).sqrt())
}

#[test]
fn no_hand_written_or_random_policy_beats_the_exact_optimum() {
    for (sets, kind) in [
        (vec![], ScenarioKind::Grid),
        (vec!["grid.energy_weight=0.8"], ScenarioKind::Grid),
        (
            vec!["grid.reward=inverse-sigmoid", "grid.energy_weight=1.2"],
            ScenarioKind::Grid,
        ),
        (vec![], ScenarioKind::Updown),
    ] {
        let s = setup(&sets, kind, 10);
        assert_eq!(s.optimum.kind, OptimumKind::Exact, "{sets:?}");
        let ns = s.known.num_states();
        let na = s.world.num_actions();
        let opt = s.optimum.value;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let mut best = f64::NEG_INFINITY;
        for _ in 0..2000 {
            let a: Vec<usize> = (0..ns).map(|_| rng.random_range(0..na)).collect();
            let r = s.world.policy_return(&s.known, &a);
            best = best.max(r);
            assert!(
                r <= opt + 1e-9,
                "{sets:?}: a random policy earns {r} > optimum {opt}"
            );
        }
        assert!(best < opt + 1e-9);
        if kind == ScenarioKind::Grid {
            // The hand-written shortest path (east, then north), flown: its mean return is its
            // exact return within the flights' error, and below the optimum.
            let a: Vec<usize> = (0..ns)
                .map(|st| {
                    let c = s.world.centre_m(st);
                    let g = s.world.goal_centre_m();
                    if c[0] < g[0] - 1e-6 { EAST } else { NORTH }
                })
                .collect();
            let exact = s.world.policy_return(&s.known, &a);
            let (m, se) = flown(&s, &Fixed(a, na), 4000);
            assert!(
                (m - exact).abs() < 4.0 * se + 1e-9,
                "{sets:?}: {m} ± {se} vs {exact}"
            );
            assert!(
                m <= opt + 4.0 * se,
                "{sets:?}: flown {m} ± {se} beats {opt}"
            );
        }
    }
}

#[test]
fn the_paper_rule_optimum_beats_the_sweep_and_the_lower_bound_is_labelled() {
    // 4 x 4: exact over (cell, visited set); the boustrophedon sweep cannot beat it.
    let s = setup(
        &["grid.reward_rule=paper", "grid.cells_x=4", "grid.cells_y=4"],
        ScenarioKind::Grid,
        10,
    );
    assert_eq!(s.optimum.kind, OptimumKind::Exact);
    let (name, stationary) = s.world.baseline().unwrap();
    assert_eq!(name, "best cell-stationary policy");
    assert!(stationary <= s.optimum.value + 1e-9);
    // The sweep visits every cell once: a cell-stationary policy, so no better than the best.
    let aru_experiment::World::Grid(g) = &s.world else {
        panic!("a gridworld")
    };
    let (_, sweep) = g.sweep().unwrap();
    assert!(sweep <= stationary + 1e-12, "{sweep} vs {stationary}");
    // 6 x 6 (36 cells): no exact optimum; the sweep is the lower bound, and labelled so.
    let s = setup(
        &[
            "grid.reward_rule=paper",
            "grid.cells_x=6",
            "grid.cells_y=6",
            "grid.quadrature=2",
        ],
        ScenarioKind::Grid,
        10,
    );
    assert_eq!(s.optimum.kind, OptimumKind::LowerBound);
    let aru_experiment::World::Grid(g) = &s.world else {
        panic!("a gridworld")
    };
    assert_eq!(s.optimum.value, g.sweep().unwrap().1);
}

#[test]
fn greedy_evaluation_has_its_own_stream() {
    // Changing the number of evaluation flights (or switching them off) changes nothing that
    // was learned.
    let run = |eval_every: usize, eval_episodes: usize| {
        let mut s = setup(&[], ScenarioKind::Grid, 300);
        s.eval_every = eval_every;
        s.eval_episodes = eval_episodes;
        run_one(&s, method(MethodKind::QLearning).as_ref(), 3, &|| {}).unwrap()
    };
    let a = run(50, 1);
    let b = run(50, 25);
    let c = run(0, 1);
    let returns = |r: &aru_experiment::RunOutput| -> Vec<f64> {
        r.episodes.iter().map(|e| e.return_).collect()
    };
    assert_eq!(returns(&a), returns(&b));
    assert_eq!(returns(&a), returns(&c));
    assert_eq!(a.policy_expected_return, b.policy_expected_return);
    assert_eq!(a.eval_curve.len(), 6);
    assert!(c.eval_curve.is_empty());
    // The exact expected return at each checkpoint does not depend on the flights either.
    for (x, y) in a.eval_curve.iter().zip(&b.eval_curve) {
        assert_eq!(x.episode, y.episode);
        assert_eq!(x.expected_return, y.expected_return);
    }
    // The last checkpoint is the final policy.
    assert_eq!(
        a.eval_curve.last().unwrap().expected_return,
        a.policy_expected_return
    );
}

#[test]
fn a_fixed_policy_is_flat_and_converged_from_the_first_evaluation() {
    let mut s = setup(&["rl.gamma=1.0"], ScenarioKind::Grid, 400);
    s.eval_every = 100;
    let r = run_one(&s, method(MethodKind::Mdp).as_ref(), 1, &|| {}).unwrap();
    assert_eq!(r.eval_curve.len(), 4);
    assert!(
        r.eval_curve
            .iter()
            .all(|p| p.expected_return == r.policy_expected_return)
    );
    assert!((r.policy_expected_return - s.optimum.value).abs() < 1e-9);
    let curve: Vec<(usize, f64)> = r
        .eval_curve
        .iter()
        .map(|p| (p.episode, p.expected_return))
        .collect();
    assert_eq!(
        aru_experiment::stats::convergence(&curve, Some(s.optimum.value)),
        Some(100)
    );
    // Its time to policy is the value iteration alone, well below the run with its flights.
    assert!(r.policy_time_s <= r.wall_s);
}
