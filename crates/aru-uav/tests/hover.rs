//! `grid.hover_action` (issue 25, deliverable 3): an explicit hover action, so that masking
//! the bumps does not remove hovering. Checked against the environment itself (hover stays
//! and pays the bump's cost), against brute force over every legal action sequence (the DP
//! optimum with and without hover), and on the cases where hovering provably cannot help
//! (every step costs more than the best link earns) and where it does (no energy cost, the
//! link reward of an interior cell).

mod support;

use aru_rl::Env;
use aru_rl::horizon::optimal_value;
use aru_uav::grid::{GridParams, GridWorld};
use aru_uav::reward::RewardRule;
use aru_uav::scene::Scene;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn scene() -> Scene {
    Scene::new(
        &support::scene_spec(),
        &mut Xoshiro256PlusPlus::seed_from_u64(7),
    )
}

fn world(sc: &Scene, p: &GridParams) -> GridWorld {
    GridWorld::new(sc, &support::grid_spec_of(p, 150.0)).expect("a valid grid")
}

/// The best return from A over every sequence of at most `depth` actions legal in the state
/// they are taken in (deterministic known model; B ends the flight), by enumeration.
fn brute(w: &GridWorld, depth: usize) -> f64 {
    let m = w.known_model();
    let na = m.num_actions;
    let mut next = vec![(0usize, 0.0f64); m.num_states * na];
    for &(s, a, s2, p, r) in &m.transitions {
        assert_eq!(p, 1.0);
        next[s * na + a] = (s2, r);
    }
    fn go(
        w: &GridWorld,
        next: &[(usize, f64)],
        terminal: &[usize],
        na: usize,
        s: usize,
        depth: usize,
    ) -> f64 {
        if depth == 0 || terminal.contains(&s) {
            return 0.0;
        }
        let legal = w.legal_actions(s);
        (0..na)
            .filter(|a| legal >> a & 1 == 1)
            .map(|a| {
                let (s2, r) = next[s * na + a];
                r + go(w, next, terminal, na, s2, depth - 1)
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }
    go(w, &next, &m.terminal, na, m.start, depth)
}

fn dp(w: &GridWorld, horizon: usize) -> f64 {
    optimal_value(&w.known_model().to_mdp().expect("a valid model"), horizon)
}

fn params(n: usize, hover: bool) -> GridParams {
    GridParams {
        cells_x: n,
        cells_y: n,
        quadrature: 4,
        hover_action: hover,
        ..support::grid_params()
    }
}

#[test]
fn hover_is_one_more_action_that_stays_at_the_bump_cost_and_masks_only_bumps() {
    let sc = scene();
    for levels in [vec![], vec![100.0, 150.0, 200.0]] {
        let base = GridParams {
            altitude_levels_m: levels.clone(),
            ..params(4, false)
        };
        let plain = world(&sc, &base);
        let mut w = world(
            &sc,
            &GridParams {
                hover_action: true,
                ..base.clone()
            },
        );
        let moves = if levels.is_empty() { 4 } else { 6 };
        assert_eq!(plain.num_actions(), moves);
        assert_eq!(plain.hover_action(), None);
        assert_eq!(w.num_actions(), moves + 1);
        assert_eq!(w.hover_action(), Some(moves));
        let names = aru_uav::scenario::Scenario::action_names(&w);
        assert_eq!(names.len(), moves + 1);
        assert_eq!(names[moves], "hover");
        assert_eq!(
            &names[..moves],
            aru_uav::scenario::Scenario::action_names(&plain)
        );
        let (_, bump) = w.move_costs();
        let m = w.known_model();
        let pm = plain.known_model();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut bumps = 0;
        for s in 0..w.num_states() {
            // Without the key every action is legal (the paper's action set).
            assert_eq!(plain.legal_actions(s), (1 << moves) - 1);
            let legal = w.legal_actions(s);
            assert_eq!(legal >> moves & 1, 1, "hover is always legal");
            for a in 0..moves {
                let stays = w.next_state(s, a) == s;
                bumps += usize::from(stays);
                assert_eq!(legal >> a & 1 == 0, stays, "state {s} action {a}");
                assert_eq!(w.next_state(s, a), plain.next_state(s, a));
            }
            assert_eq!(w.next_state(s, moves), s);
            if m.terminal.contains(&s) {
                continue;
            }
            // The known model: hover is the stay of the new cell's expected reward minus the
            // bump's cost; the moves are the plain model's.
            let row: Vec<_> = m.transitions.iter().filter(|t| t.0 == s).collect();
            let prow: Vec<_> = pm.transitions.iter().filter(|t| t.0 == s).collect();
            assert_eq!(row.len(), moves + 1);
            assert_eq!(&row[..moves], &prow[..]);
            let h = row[moves];
            assert_eq!((h.1, h.2), (moves, s));
            assert!((h.4 - (w.expected_reward()[s] - bump)).abs() < 1e-12);
            // The environment: hover stays and pays the bump's cost after the drawn link.
            w.reset_at(s);
            let st = w.step(moves, &mut rng);
            assert_eq!(st.next_state, s);
            let want = w.reward_fn().of(w.last_metric()) - bump;
            assert!((st.reward - want).abs() < 1e-12, "{} {want}", st.reward);
        }
        assert!(bumps > 0, "the edges bump");
    }
}

#[test]
fn the_optimum_with_hover_is_brute_force_and_never_below_the_plain_one() {
    let sc = scene();
    // Several reward settings on 3 x 3 within 6 steps (5^6 sequences): DP equals brute force
    // over the legal sequences with and without hover, and hover never lowers the optimum
    // (every plain sequence has a legal equivalent: a bump is a hover).
    for (w_e, link, bonus, rule) in [
        (1.0, 0.5, 0.0, RewardRule::Markov),
        (0.0, 1.0, 0.0, RewardRule::Markov),
        (0.3, 2.0, 1.0, RewardRule::Markov),
        (1.0, 0.5, 0.0, RewardRule::Paper),
    ] {
        let p = |hover| GridParams {
            energy_weight: w_e,
            link_weight: link,
            landing_bonus: bonus,
            reward_rule: rule,
            crash_penalty: aru_uav::grid::CrashPenalty::Value(0.0),
            max_steps: 6,
            ..params(3, hover)
        };
        let (plain, hover) = (world(&sc, &p(false)), world(&sc, &p(true)));
        let (bp, bh) = (brute(&plain, 6), brute(&hover, 6));
        let (dp_p, dp_h) = (dp(&plain, 6), dp(&hover, 6));
        assert!((bp - dp_p).abs() < 1e-9, "plain: brute {bp} dp {dp_p}");
        assert!((bh - dp_h).abs() < 1e-9, "hover: brute {bh} dp {dp_h}");
        assert!(dp_h >= dp_p - 1e-12, "{w_e} {link}: {dp_h} < {dp_p}");
    }
}

#[test]
fn hover_cannot_help_where_every_step_costs_more_than_a_link_earns() {
    // The default reward: link weight 0.5 below the hover's cost 0.945, the crash penalty: a
    // hover in a landing flight can be cut out (the rest of the flight is the same, earlier),
    // which gains its negative net reward, so the optimum never hovers and is the plain one.
    let sc = scene();
    for n in [4, 6] {
        let plain = world(&sc, &params(n, false));
        let hover = world(&sc, &params(n, true));
        let h = plain.max_steps();
        let (a, b) = (dp(&plain, h), dp(&hover, h));
        assert!((a - b).abs() < 1e-12, "{n}: plain {a} hover {b}");
    }
}

#[test]
fn hover_helps_where_an_interior_cell_earns_most_and_steps_are_free() {
    // No energy cost, no crash: the optimum collects link rewards for the whole limit. On
    // 4 x 4 within 7 steps the plain action set can stay only at an edge (a bump); with hover
    // the UAV also stays on an interior cell. Both optima are brute force.
    let sc = scene();
    let p = |hover| GridParams {
        energy_weight: 0.0,
        link_weight: 1.0,
        crash_penalty: aru_uav::grid::CrashPenalty::Value(0.0),
        max_steps: 7,
        ..params(4, hover)
    };
    let (plain, hover) = (world(&sc, &p(false)), world(&sc, &p(true)));
    let (bp, bh) = (brute(&plain, 7), brute(&hover, 7));
    assert!((bp - dp(&plain, 7)).abs() < 1e-9);
    assert!((bh - dp(&hover, 7)).abs() < 1e-9);
    // Where it helps: the best cell A can reach and sit on is interior.
    let er = hover.expected_reward();
    let interior = |s: usize| {
        let (ix, iy, _) = hover.cell_of(s);
        (1..3).contains(&ix) && (1..3).contains(&iy)
    };
    let best_edge = (0..16)
        .filter(|&s| !interior(s) && !hover.is_goal(s))
        .map(|s| er[s])
        .fold(f64::NEG_INFINITY, f64::max);
    let best_inner = (0..16)
        .filter(|&s| interior(s))
        .map(|s| er[s])
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        best_inner > best_edge,
        "this scene's best cell is interior: {best_inner} vs {best_edge}"
    );
    assert!(bh > bp + 1e-6, "hover {bh} plain {bp}");
}
