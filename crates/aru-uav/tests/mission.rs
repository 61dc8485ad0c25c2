//! The mission scenario (docs/model.md §11) on hand-checked cases: the landing rules as data
//! (on time, early, not landed), masks against bumps, hover, the battery budget, and its
//! exact optimum against brute force over every flight of a small grid.

mod support;

use aru_params::Section;
use aru_rl::Env;
use aru_rl::horizon::best_return;
use aru_uav::mission::{
    EAST, HOVER, InvalidMoves, Mission, MissionParams, NORTH, REFUSED_MOVE_REWARD, SOUTH, WEST,
};
use aru_uav::scene::Scene;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn scene() -> Scene {
    Scene::new(
        &support::scene_spec(),
        &mut Xoshiro256PlusPlus::seed_from_u64(3),
    )
}

fn params(f: impl FnOnce(&mut MissionParams)) -> MissionParams {
    let mut p = support::mission_params();
    p.cells_x = 3;
    p.cells_y = 3;
    p.budget_moves = 4;
    p.hover = false;
    f(&mut p);
    p
}

fn mission(p: &MissionParams) -> Mission {
    Mission::new(&scene(), &support::mission_spec_of(p, 150.0)).unwrap()
}

fn rng() -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(1)
}

/// Every flight of `mission` by brute force: the best return over all action sequences.
fn brute(m: &Mission) -> f64 {
    fn go(m: &Mission, prefix: &mut Vec<usize>, best: &mut f64) {
        let na = m.num_actions();
        for a in 0..na {
            prefix.push(a);
            let (g, cells, _) = m.fly_actions(prefix);
            let ended = cells.len() < prefix.len() + 1 || prefix.len() == m.budget();
            if ended || g <= REFUSED_MOVE_REWARD / 2.0 {
                if g > REFUSED_MOVE_REWARD / 2.0 {
                    *best = best.max(g);
                }
            } else {
                go(m, prefix, best);
            }
            prefix.pop();
        }
    }
    let mut best = f64::NEG_INFINITY;
    go(m, &mut Vec::new(), &mut best);
    best
}

#[test]
fn landing_rules_are_the_configured_multipliers() {
    let p = params(|p| {
        p.early_factor_per_move_left = -1.0;
        p.not_landed_factor = -9.0;
        p.not_landed_penalty = 5.0;
        p.landing_bonus = 2.0;
    });
    let m = mission(&p);
    let metric = |ix: usize, iy: usize| m.cell_metric()[iy * 3 + ix];
    // Out and back in two moves: an early landing with T - t = 2 moves left.
    let (g, _, landed) = m.fly_actions(&[NORTH, SOUTH]);
    let b = metric(0, 0);
    assert!(landed);
    let want = metric(0, 1) + (b + b * -2.0 + 2.0);
    assert!((g - want).abs() < 1e-12, "{g} vs {want}");
    // On time: out two, back two.
    let (g, cells, landed) = m.fly_actions(&[NORTH, EAST, WEST, SOUTH]);
    assert!(landed && cells.len() == 5);
    let want = metric(0, 1) + metric(1, 1) + metric(0, 1) + (b + 2.0);
    assert!((g - want).abs() < 1e-12);
    // Not back at move 4: the last base times -9, minus the penalty.
    let (g, _, landed) = m.fly_actions(&[NORTH, NORTH, EAST, EAST]);
    assert!(!landed);
    let last = metric(2, 2);
    let want = metric(0, 1) + metric(0, 2) + metric(1, 2) + (last - 10.0 * last - 5.0);
    assert!((g - want).abs() < 1e-9, "{g} vs {want}");
}

#[test]
fn masks_bumps_and_hover() {
    let m = mission(&params(|_| {}));
    // At the south-west corner only north and east are legal.
    assert_eq!(m.legal_actions(0), (1 << NORTH) | (1 << EAST));
    let mut w = m.clone();
    let mut r = rng();
    w.reset(&mut r);
    let st = w.step(SOUTH, &mut r);
    assert!(st.terminated && st.reward == REFUSED_MOVE_REWARD);
    assert_eq!(st.next_state, w.refused_state());
    // Bumps: every action legal, a move off the grid stays and pays the penalty.
    let m = mission(&params(|p| {
        p.invalid_moves = InvalidMoves::Bump;
        p.bump_penalty = 3.0;
        p.hover = true;
    }));
    assert_eq!(m.legal_actions(0), 0b11111);
    let (g, cells, _) = m.fly_actions(&[WEST]);
    assert_eq!(cells, vec![0, 0]);
    let (h, cells2, _) = m.fly_actions(&[HOVER]);
    assert_eq!(cells2, vec![0, 0]);
    assert!(
        (h - g - 3.0).abs() < 1e-12,
        "a bump is a hover plus the penalty"
    );
}

#[test]
fn the_battery_budget_converts_joules_at_the_cruise_speed() {
    let p = params(|_| {});
    let spec = support::mission_spec_of(&p, 150.0);
    let cell_m = 400.0 / 3.0;
    let e_move = spec.power.power_w(spec.speed_mps) * cell_m / spec.speed_mps;
    let q = params(|p| p.budget_j = 7.5 * e_move);
    let m = Mission::new(&scene(), &support::mission_spec_of(&q, 150.0)).unwrap();
    assert_eq!(m.budget(), 7);
}

#[test]
fn exact_optimum_equals_brute_force_and_refuses_unreachable_landings() {
    for (hover, invalid, landing, k) in [
        (false, InvalidMoves::Masked, [0, 0], 0.0),
        (true, InvalidMoves::Masked, [2, 2], 0.0),
        (true, InvalidMoves::Bump, [1, 2], -1.0),
        (false, InvalidMoves::Bump, [0, 0], -0.5),
    ] {
        let p = params(|p| {
            p.hover = hover;
            p.invalid_moves = invalid;
            p.landing = landing;
            p.early_factor_per_move_left = k;
        });
        let m = mission(&p);
        let known = m.known_model().to_mdp().unwrap();
        let exact = best_return(&known, m.budget(), u64::MAX).unwrap().value;
        let b = brute(&m);
        assert!(
            (exact - b).abs() < 1e-9,
            "{hover} {invalid:?} {landing:?}: {exact} vs {b}"
        );
    }
    // A landing 4 moves away with a budget of 3 cannot be reached.
    let p = params(|p| {
        p.landing = [2, 2];
        p.budget_moves = 3;
    });
    assert!(Mission::new(&scene(), &support::mission_spec_of(&p, 150.0)).is_err());
    // Bad keys name themselves.
    let mut p = params(|_| {});
    p.start = [5, 0];
    p.budget_moves = 0;
    let errs = p.check().unwrap_err();
    let fields: Vec<&str> = errs.iter().map(|e| e.field.as_str()).collect();
    assert!(
        fields.contains(&"start") && fields.contains(&"budget_moves"),
        "{fields:?}"
    );
}

/// Issue 23 row 15: the clones of a scenario (a vector environment's copies) share its
/// read-only per-state tables instead of copying them.
#[test]
fn clones_share_the_per_state_tables() {
    use aru_uav::grid::GridWorld;
    use aru_uav::scenario::Scenario;
    let g = GridWorld::new(&scene(), &support::grid_spec(150.0)).unwrap();
    let g2 = g.clone();
    assert_eq!(g.expected_metric().as_ptr(), g2.expected_metric().as_ptr());
    assert_eq!(g.expected_reward().as_ptr(), g2.expected_reward().as_ptr());
    let m = mission(&params(|_| {}));
    let m2 = m.clone();
    assert_eq!(m.cell_metric().as_ptr(), m2.cell_metric().as_ptr());
    assert_eq!(
        Scenario::expected_reward(&m).as_ptr(),
        Scenario::expected_reward(&m2).as_ptr()
    );
}
