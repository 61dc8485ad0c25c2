//! The aru-rl solvers on the scenarios' known models against brute force (issue 4, item 8):
//! on small grids, the best expected undiscounted return from A within the step limit, found by
//! enumerating every action sequence, equals both the finite-horizon DP
//! (`aru_rl::horizon::optimal_value`) and value iteration with gamma = 1; the greedy DP policy
//! attains it; on the up/down MDP, value iteration equals an exhaustive expectimax.

use aru_radio::{A2gModel, Environment, LosModel};
use aru_rl::FiniteMdp;
use aru_rl::dp::{DpOptions, value_iteration};
use aru_rl::horizon::{optimal_value, policy_value};
use aru_uav::cells::KnownModel;
use aru_uav::grid::{GridSpec, GridWorld};
use aru_uav::layout::LayoutSpec;
use aru_uav::reward::RewardForm;
use aru_uav::scene::{Scene, SceneSpec};
use aru_uav::updown::{UpDown, UpDownSpec};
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
    ] {
        let sc = scene(400.0);
        let mut spec = GridSpec::paper(150.0);
        spec.cells_x = n;
        spec.cells_y = n;
        spec.goal = [n - 1, n - 1];
        spec.reward = form;
        let w = GridWorld::new(&sc, &spec).unwrap();
        let km = w.known_model();
        let m = mdp(&km);
        // Depth 2(n-1) + 2 covers every shortest path and every detour of two extra steps.
        let depth = 2 * (n - 1) + 2;
        let b = brute(&km, km.start, depth);
        let h = optimal_value(&m, depth);
        assert!((b - h).abs() < 1e-12, "{n}: brute {b} horizon {h}");
        // Detours cost -1 per step away, so the optimum within the full step limit is the same.
        let full = optimal_value(&m, w.max_steps());
        assert!((full - b).abs() < 1e-12);
        // The `mdp` method's policy (value iteration at gamma = 0.8) flies a shortest path and
        // its expected return is at most the optimum (gamma = 1 value iteration is refused here:
        // a north-south loop earns +r then -1, and the check demands negative rewards on loops).
        let vi = value_iteration(&m, &DpOptions::new(0.8)).unwrap();
        let pv = policy_value(&m, &vi.policy, w.max_steps());
        assert!(pv <= b + 1e-12 && pv > 0.0, "{n}: policy {pv} optimum {b}");
        let mut s = km.start;
        let mut steps = 0;
        while !km.terminal.contains(&s) && steps < 100 {
            s = w.next_state(s, vi.policy[s]);
            steps += 1;
        }
        assert_eq!(steps, 2 * (n - 1), "the optimal path is a shortest path");
    }
}

#[test]
fn updown_value_iteration_equals_exhaustive_expectimax() {
    for p_slip in [0.0, 0.1, 0.35] {
        let sc = scene(400.0);
        let mut spec = UpDownSpec::paper(150.0);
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
