//! The aru-rl solvers on the scenarios' known models against brute force (issue 4, item 8):
//! on small grids, the best expected undiscounted return from A within the step limit, found by
//! enumerating every action sequence, equals both the finite-horizon DP
//! (`aru_rl::horizon::optimal_value`) and value iteration with gamma = 1; the greedy DP policy
//! attains it; on the up/down MDP, value iteration equals an exhaustive expectimax.

mod support;

use aru_radio::{A2gModel, Environment, LosModel};
use aru_rl::FiniteMdp;
use aru_rl::dp::{DpOptions, value_iteration};
use aru_rl::horizon::{optimal_value, policy_value};
use aru_uav::cells::KnownModel;
use aru_uav::grid::GridWorld;
use aru_uav::layout::LayoutSpec;
use aru_uav::reward::RewardForm;
use aru_uav::scene::{Scene, SceneSpec};
use aru_uav::updown::UpDown;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn scene(side_m: f64) -> Scene {
    let m = A2gModel::new(Environment::TABLE_I, 6e9, LosModel::Corrected);
    Scene::new(
        &SceneSpec {
            layout: LayoutSpec {
                x_m: side_m,
                y_m: side_m,
                subregion_x_m: side_m / 5.0,
                subregion_y_m: side_m / 5.0,
                cluster_offset_m: 10.0,
                node_height_m: 1.5,
                towers_xy_m: vec![[0.0, side_m]],
                tower_height_m: 25.0,
            },
            access: m,
            access_by_subregion: vec![],
            fronthaul: m,
            bandwidth_hz: 10e6,
            noise_figure_db: 7.0,
            node_tx_power_dbm: 20.0,
            uav_tx_power_dbm: 30.0,
            tower_antennas: 100,
            access_interference: aru_uav::scene::AccessInterference::CoChannel,
            objective: aru_uav::scene::ObjectiveForm::Min,
        },
        &mut Xoshiro256PlusPlus::seed_from_u64(3),
    )
}

fn mdp(m: &KnownModel) -> FiniteMdp {
    m.to_mdp().unwrap()
}

/// The best return over every action sequence of at most `depth` steps (deterministic model).
fn brute(m: &KnownModel, s: usize, depth: usize) -> f64 {
    if depth == 0 || m.terminal.contains(&s) {
        return 0.0;
    }
    let mut best = f64::NEG_INFINITY;
    for a in 0..m.num_actions {
        let mut v = 0.0;
        for &(_, _, s2, p, r) in m.transitions.iter().filter(|t| t.0 == s && t.1 == a) {
            v += p * (r + brute(m, s2, depth - 1));
        }
        best = best.max(v);
    }
    best
}

#[test]
fn grid_dp_equals_brute_force_over_all_paths() {
    for (n, form) in [
        (3usize, RewardForm::Sigmoid),
        (3, RewardForm::InverseSigmoid),
        (4, RewardForm::Sigmoid),
        (4, RewardForm::InverseSigmoid),
    ] {
        let sc = scene(400.0);
        let mut spec = support::grid_spec(150.0);
        spec.cells_x = n;
        spec.cells_y = n;
        spec.goal = [n - 1, n - 1];
        spec.reward = form;
        // A step limit short enough to enumerate every path within it (4^8 and 4^8 paths),
        // long enough for every shortest path and detours of two extra steps.
        spec.max_steps = 2 * (n - 1) + 2;
        let mut w = GridWorld::new(&sc, &spec).unwrap();
        let km = w.known_model();
        let m = mdp(&km);
        let b = brute(&km, km.start, w.max_steps());
        let h = optimal_value(&m, w.max_steps());
        assert!((b - h).abs() < 1e-12, "{n}: brute {b} horizon {h}");
        let opt = aru_rl::horizon::best_return(&m, w.max_steps(), u64::MAX).unwrap();
        assert!((opt.value - b).abs() < 1e-9, "{n}: {opt:?} vs {b}");
        // gamma = 1 is accepted (every cycle loses). Its policy is optimal without a step
        // limit; within this short one a trajectory cut by the limit can do better (hovering
        // over a good cell costs little under the inverse sigmoid), which best_return detects:
        // it then takes the backward induction, and the policy is at most the optimum.
        let vi = value_iteration(&m, &DpOptions::new(1.0)).unwrap();
        let pv = policy_value(&m, &vi.policy, w.max_steps());
        assert!(pv <= b + 1e-9, "{n}: policy {pv} optimum {b}");
        if opt.method == aru_rl::horizon::OptimumMethod::ShortestPath {
            assert!((pv - b).abs() < 1e-9, "{n}: policy {pv} optimum {b}");
        }
        if form == RewardForm::Sigmoid {
            assert!(
                (pv - b).abs() < 1e-9,
                "{n}: the sigmoid's shortest path is optimal"
            );
            let mut s = km.start;
            let mut steps = 0;
            while !km.terminal.contains(&s) && steps < 100 {
                s = w.next_state(s, vi.policy[s]);
                steps += 1;
            }
            assert_eq!(steps, 2 * (n - 1), "the optimal path is a shortest path");
        }
        // Flown many times in the environment (random in-cell positions), the DP policy's
        // mean return is the DP value within its confidence interval.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(17);
        let flights = 4000;
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..flights {
            let mut s = aru_rl::Env::reset(&mut w, &mut rng);
            let mut g = 0.0;
            for _ in 0..w.max_steps() {
                let st = aru_rl::Env::step(&mut w, vi.policy[s], &mut rng);
                g += st.reward;
                s = st.next_state;
                if st.terminated {
                    break;
                }
            }
            sum += g;
            sum2 += g * g;
        }
        let mean = sum / flights as f64;
        let se = ((sum2 / flights as f64 - mean * mean) / flights as f64).sqrt();
        assert!(
            (mean - pv).abs() < 4.0 * se + 1e-9,
            "{n}: flown {mean} ± {se}, DP {pv}"
        );
    }
}

#[test]
fn updown_value_iteration_equals_exhaustive_expectimax() {
    for p_slip in [0.0, 0.1, 0.35] {
        let sc = scene(400.0);
        let mut spec = support::updown_spec(150.0);
        spec.p_slip = p_slip;
        let u = UpDown::new(&sc, &spec).unwrap();
        let km = u.known_model();
        let m = mdp(&km);
        let b = brute(&km, km.start, spec.cells_x);
        let vi = value_iteration(&m, &DpOptions::new(1.0)).unwrap();
        assert!(
            (vi.start_value(&m) - b).abs() < 1e-9,
            "p_slip {p_slip}: vi {} brute {b}",
            vi.start_value(&m)
        );
        assert!((optimal_value(&m, spec.cells_x) - b).abs() < 1e-12);
    }
}
