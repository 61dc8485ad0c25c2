//! Several UAVs (docs/model.md §12): the joint optimum against brute force over every joint
//! action sequence of tiny cases, the team of one against the mission's own exact optimum,
//! no random joint policy above the optimum, separation and swaps resolved by hand-checked
//! cases, and the keys that do not fit named.

mod support;

use aru_params::Section;
use aru_rl::horizon::best_return;
use aru_uav::mission::{EAST, HOVER, InvalidMoves, Mission, MissionParams, NORTH, SOUTH, WEST};
use aru_uav::multi::{MAX_UAVS, MultiMission, MultiParams};
use aru_uav::scene::Scene;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

fn scene() -> Scene {
    Scene::new(
        &support::scene_spec(),
        &mut Xoshiro256PlusPlus::seed_from_u64(3),
    )
}

fn mission(f: impl FnOnce(&mut MissionParams)) -> Mission {
    let mut p = support::mission_params();
    p.cells_x = 3;
    p.cells_y = 3;
    p.budget_moves = 4;
    p.hover = false;
    p.not_landed_penalty = 5.0;
    f(&mut p);
    Mission::new(&scene(), &support::mission_spec_of(&p, 150.0)).unwrap()
}

fn team(m: &Mission, f: impl FnOnce(&mut MultiParams)) -> MultiMission {
    let mut p: MultiParams = support::section("multi");
    p.starts = vec![[0, 0], [2, 0]];
    p.landings = vec![[0, 0], [2, 0]];
    f(&mut p);
    p.check().unwrap();
    MultiMission::new(m, &p).unwrap()
}

/// The best return over every joint action sequence (every UAV every action, masked ones
/// too: they are refused), by enumeration.
fn brute(w: &MultiMission) -> f64 {
    fn go(w: &MultiMission, codes: [usize; MAX_UAVS], t: usize) -> f64 {
        let na = w.num_actions();
        let k = w.uavs();
        let mut best = f64::NEG_INFINITY;
        let total = na.pow(k as u32);
        for mut j in 0..total {
            let mut a = [0usize; MAX_UAVS];
            for ai in a.iter_mut().take(k) {
                *ai = j % na;
                j /= na;
            }
            let o = w.outcome(&codes, t, &a);
            let g = o.reward + if o.end { 0.0 } else { go(w, o.codes, t + 1) };
            best = best.max(g);
        }
        best
    }
    go(w, w.start_codes(), 0)
}

#[test]
fn joint_optimum_equals_brute_force_on_tiny_cases() {
    type Case = (bool, InvalidMoves, usize, f64, &'static str, [[i64; 2]; 2]);
    let cases: Vec<Case> = vec![
        (
            false,
            InvalidMoves::Masked,
            1,
            0.0,
            "min-rate",
            [[0, 0], [2, 0]],
        ),
        (
            true,
            InvalidMoves::Masked,
            1,
            20.0,
            "sum-rate",
            [[0, 0], [2, 2]],
        ),
        (
            false,
            InvalidMoves::Bump,
            2,
            5.0,
            "min-rate",
            [[1, 1], [2, 2]],
        ),
        (
            true,
            InvalidMoves::Masked,
            2,
            1.0,
            "mean-rate",
            [[2, 0], [0, 0]],
        ),
    ];
    for (hover, invalid, sep, cost, metric, landings) in cases {
        let m = mission(|p| {
            p.hover = hover;
            p.invalid_moves = invalid;
            p.energy_cost_per_kj = cost;
            p.metric = serde_json::from_value(serde_json::json!(metric)).unwrap();
            p.landing_bonus = 0.5;
        });
        let w = team(&m, |p| {
            p.min_separation_cells = sep;
            p.landings = landings.to_vec();
            if sep == 2 {
                p.starts = vec![[0, 0], [2, 2]];
            }
        });
        let opt = w.joint_optimum();
        let b = brute(&w);
        assert!(
            (opt.value - b).abs() <= 1e-9 * b.abs().max(1.0),
            "{hover} {invalid:?} sep {sep} {metric}: DP {} brute {b}",
            opt.value
        );
        // The path flies to the optimum's value.
        let (g, path) = w.fly_actions(&opt.actions);
        assert!((g - opt.value).abs() <= 1e-9 * g.abs().max(1.0));
        assert_eq!(path, opt.codes);
        // Separation holds along it.
        for c in &path {
            for i in 0..2 {
                for j in i + 1..2 {
                    if w.airborne(c, i) && w.airborne(c, j) {
                        let (a, b) = (c[i], c[j]);
                        let d = (a % 3).abs_diff(b % 3).max((a / 3).abs_diff(b / 3));
                        assert!(d >= sep, "{c:?}");
                    }
                }
            }
        }
    }
}

#[test]
fn three_uavs_equal_brute_force() {
    let m = mission(|p| {
        p.budget_moves = 3;
        p.metric = aru_uav::mission::UserMetric::MinRate;
    });
    let w = team(&m, |p| {
        p.uavs = 3;
        p.starts = vec![[0, 0], [2, 0], [1, 2]];
        p.landings = vec![[0, 0], [2, 0], [1, 2]];
    });
    let opt = w.joint_optimum();
    let b = brute(&w);
    assert!(
        (opt.value - b).abs() <= 1e-9 * b.abs().max(1.0),
        "{} {b}",
        opt.value
    );
}

#[test]
fn a_team_of_one_is_the_mission() {
    for (hover, cost) in [(false, 0.0), (true, 30.0)] {
        let m = mission(|p| {
            p.cells_x = 4;
            p.cells_y = 3;
            p.budget_moves = 7;
            p.hover = hover;
            p.energy_cost_per_kj = cost;
            p.landing_bonus = 2.0;
            p.start = [1, 0];
            p.landing = [3, 2];
        });
        let w = team(&m, |p| {
            p.starts = vec![[1, 0], [0, 2]];
            p.landings = vec![[3, 2], [0, 2]];
        });
        let known = m.known_model().to_mdp().unwrap();
        let single = best_return(&known, m.budget(), u64::MAX).unwrap().value;
        let alone = w.alone(0).joint_optimum().value;
        assert!(
            (alone - single).abs() <= 1e-9 * single.abs().max(1.0),
            "{alone} {single}"
        );
        // Without energy costs the second UAV can only help (it may land at its first move).
        let both = w.joint_optimum().value;
        if cost == 0.0 {
            assert!(both >= alone - 1e-9 * alone.abs(), "{both} < {alone}");
        }
    }
}

#[test]
fn no_random_joint_policy_beats_the_optimum() {
    let m = mission(|p| {
        p.cells_x = 4;
        p.cells_y = 4;
        p.budget_moves = 8;
        p.hover = true;
        p.energy_cost_per_kj = 5.0;
    });
    let w = team(&m, |p| {
        p.starts = vec![[0, 0], [3, 3]];
        p.landings = vec![[0, 0], [3, 3]];
    });
    let opt = w.joint_optimum().value;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let mut best = f64::NEG_INFINITY;
    for _ in 0..20_000 {
        let mut w2 = w.clone();
        let mut codes = w2.reset();
        let mut g = 0.0;
        while !w2.is_done() {
            let mut a = [0usize; MAX_UAVS];
            for (i, ai) in a.iter_mut().enumerate().take(2) {
                if w2.airborne(&codes, i) {
                    let mask = w2.legal_at(codes[i]);
                    let legal: Vec<usize> = (0..5).filter(|&x| mask >> x & 1 == 1).collect();
                    *ai = legal[rng.random_range(0..legal.len())];
                }
            }
            let o = w2.step(&a).unwrap();
            g += o.reward;
            codes = o.codes;
        }
        assert!(g <= opt + 1e-9 * opt.abs(), "{g} > {opt}");
        best = best.max(g);
    }
    // Hand-written: both hover until the last move then land (they start on their landing).
    let hover_all = vec![[HOVER, HOVER, 0, 0]];
    let (g, _) = w.fly_actions(&hover_all);
    assert!(g <= opt + 1e-9 * opt.abs());
    assert!(best <= opt);
}

#[test]
fn conflicts_send_the_movers_back_and_swaps_are_refused() {
    let m = mission(|p| {
        p.hover = true;
        p.energy_cost_per_kj = 0.0;
    });
    let w = team(&m, |p| {
        p.starts = vec![[0, 1], [2, 1]];
        p.landings = vec![[0, 0], [2, 0]];
        p.conflict_penalty = 3.0;
    });
    let start = w.start_codes();
    // Both east/west into the middle cell: both go back, each paying the penalty.
    let o = w.outcome(&start, 0, &[EAST, WEST, 0, 0]);
    assert_eq!(o.conflicts, 2);
    assert_eq!(&o.codes[..2], &start[..2]);
    let hover = w.outcome(&start, 0, &[HOVER, HOVER, 0, 0]);
    assert!((hover.reward - 6.0 - o.reward).abs() < 1e-9);
    // One moves in next to the other: allowed at separation 1.
    let o = w.outcome(&start, 0, &[EAST, HOVER, 0, 0]);
    assert_eq!((o.conflicts, o.codes[0]), (0, 4));
    // A swap: 4 and 5 exchange cells.
    let codes = [4, 5, 9, 9];
    let o = w.outcome(&codes, 0, &[EAST, WEST, 0, 0]);
    assert_eq!((o.conflicts, o.codes[0], o.codes[1]), (2, 4, 5));
    // A follower: 4 moves east into 5 while 5 moves east out of it: allowed.
    let o = w.outcome(&[3, 4, 9, 9], 0, &[EAST, EAST, 0, 0]);
    assert_eq!((o.conflicts, o.codes[0], o.codes[1]), (0, 4, 5));
    // The one ahead leaves, the other follows; then it stays, and the follower goes back.
    let o = w.outcome(&[3, 4, 9, 9], 0, &[EAST, SOUTH, 0, 0]);
    assert_eq!((o.conflicts, o.codes[0], o.codes[1]), (0, 4, 1));
    let o = w.outcome(&[3, 4, 9, 9], 0, &[EAST, HOVER, 0, 0]);
    assert_eq!((o.conflicts, o.codes[0]), (1, 3));
    // Landing: entering one's landing cell lands (code 9), and the lander costs nothing after.
    let o = w.outcome(&start, 0, &[SOUTH, HOVER, 0, 0]);
    assert_eq!(o.codes[0], 9);
    assert!(!o.end);
    let o2 = w.outcome(&o.codes, 1, &[NORTH, SOUTH, 0, 0]);
    assert_eq!(o2.codes[1], 9);
    assert!(o2.end);
    // At move T a UAV that is not back stays where it is (drawn there), paying the penalty.
    let o = w.outcome(&start, 3, &[NORTH, HOVER, 0, 0]);
    assert!(o.end);
    assert_eq!(&o.codes[..2], &[6, 5]);
    let back = w.outcome(&[0, 2, 9, 9], 3, &[HOVER, HOVER, 0, 0]);
    assert_eq!(&back.codes[..2], &[9, 9]);
    // Separation 2: diagonal neighbours conflict.
    let w2 = team(&m, |p| {
        p.starts = vec![[0, 2], [2, 0]];
        p.landings = vec![[0, 2], [2, 0]];
        p.min_separation_cells = 2;
    });
    let o = w2.outcome(&w2.start_codes(), 0, &[EAST, NORTH, 0, 0]);
    assert_eq!(o.conflicts, 2);
    let o = w2.outcome(&w2.start_codes(), 0, &[EAST, HOVER, 0, 0]);
    assert_eq!(o.conflicts, 0);
}

#[test]
fn keys_that_do_not_fit_are_named() {
    let mut p: MultiParams = support::section("multi");
    p.uavs = 5;
    p.alpha = 0.0;
    let errs = p.check().unwrap_err();
    let fields: Vec<&str> = errs.iter().map(|e| e.field.as_str()).collect();
    assert!(
        fields.contains(&"uavs") && fields.contains(&"starts") && fields.contains(&"alpha"),
        "{fields:?}"
    );
    let m = mission(|_| {});
    let mut p: MultiParams = support::section("multi");
    p.starts = vec![[0, 0], [0, 0]];
    p.landings = vec![[0, 0], [7, 0]];
    let errs = MultiMission::new(&m, &p).unwrap_err();
    let fields: Vec<&str> = errs.iter().map(|e| e.field.as_str()).collect();
    assert_eq!(fields, ["multi.landings"], "{errs:?}");
    assert!(errs[0].message.contains("outside the 3 x 3 grid"));
    p.landings = vec![[0, 0], [2, 2]];
    let errs = MultiMission::new(&m, &p).unwrap_err();
    assert!(
        errs[0].field == "multi.starts" && errs[0].message.contains("0 cells apart"),
        "{errs:?}"
    );
    // cfoh's multiplicative factors are a single UAV's.
    let m = mission(|p| p.early_factor_per_move_left = -1.0);
    let p: MultiParams = support::section("multi");
    let errs = MultiMission::new(
        &m,
        &MultiParams {
            starts: vec![[0, 0], [2, 0]],
            landings: vec![[0, 0], [2, 0]],
            ..p
        },
    )
    .unwrap_err();
    assert_eq!(errs[0].field, "mission.early_factor_per_move_left");
    // Out of reach within the budget.
    let m = mission(|p| p.budget_moves = 1);
    let errs = MultiMission::new(
        &m,
        &MultiParams {
            starts: vec![[0, 0], [2, 0]],
            landings: vec![[0, 0], [0, 2]],
            ..support::section("multi")
        },
    )
    .unwrap_err();
    assert!(errs[0].message.contains("4 moves"), "{errs:?}");
    let _ = EAST;
}

/// The best joint return over every action sequence of the last planned UAV (`order`'s
/// last) with the others' actions those of `plan`, among the flights that leave the others'
/// codes as the plan has them: what planning that UAV exactly given the fixed path means.
fn brute_last(w: &MultiMission, plan: &aru_uav::multi::SequentialPlan) -> f64 {
    let t_max = w.budget();
    let last = *plan.order.last().unwrap();
    let pad = |p: &[[usize; MAX_UAVS]]| -> Vec<[usize; MAX_UAVS]> {
        let mut p = p.to_vec();
        while p.len() < t_max + 1 {
            p.push(*p.last().unwrap());
        }
        p
    };
    let fixed = pad(&plan.codes);
    let na = w.num_actions();
    let mut best = f64::NEG_INFINITY;
    for mut j in 0..na.pow(t_max as u32) {
        let mut acts = Vec::with_capacity(t_max);
        for t in 0..t_max {
            let mut a = plan.actions.get(t).copied().unwrap_or([0; MAX_UAVS]);
            a[last] = j % na;
            j /= na;
            acts.push(a);
        }
        let (g, path) = w.fly_actions(&acts);
        let path = pad(&path);
        let kept = (0..w.uavs())
            .filter(|&i| i != last)
            .all(|i| (0..=t_max).all(|t| path[t][i] == fixed[t][i]));
        if kept && g.is_finite() {
            best = best.max(g);
        }
    }
    best
}

#[test]
fn the_sequential_plan_is_exact_per_uav_and_below_the_joint_optimum() {
    type Case = (bool, usize, f64, &'static str, Vec<[i64; 2]>, Vec<[i64; 2]>);
    let cases: Vec<Case> = vec![
        (
            false,
            1,
            0.0,
            "min-rate",
            vec![[0, 0], [2, 0]],
            vec![[0, 0], [2, 0]],
        ),
        (
            true,
            1,
            20.0,
            "sum-rate",
            vec![[0, 0], [2, 0]],
            vec![[2, 2], [0, 0]],
        ),
        (
            true,
            2,
            1.0,
            "mean-rate",
            vec![[0, 0], [2, 2]],
            vec![[2, 0], [0, 2]],
        ),
        (
            true,
            1,
            5.0,
            "min-rate",
            vec![[0, 0], [2, 0], [1, 2]],
            vec![[0, 0], [2, 0], [1, 2]],
        ),
    ];
    let mut below = 0;
    for (hover, sep, cost, metric, starts, landings) in cases {
        let m = mission(|p| {
            p.hover = hover;
            p.energy_cost_per_kj = cost;
            p.metric = serde_json::from_value(serde_json::json!(metric)).unwrap();
            p.landing_bonus = 0.5;
            p.budget_moves = if starts.len() == 3 { 3 } else { 4 };
        });
        let w = team(&m, |p| {
            p.uavs = starts.len();
            p.min_separation_cells = sep;
            p.starts = starts.clone();
            p.landings = landings.clone();
        });
        let opt = w.joint_optimum().value;
        let orders: Vec<Vec<usize>> = if w.uavs() == 2 {
            vec![vec![0, 1], vec![1, 0]]
        } else {
            vec![vec![0, 1, 2], vec![2, 0, 1], vec![1, 2, 0]]
        };
        let mut planned = 0;
        for order in orders {
            let tag = format!("{hover} sep {sep} {metric} order {order:?}");
            let Some(plan) = w.sequential_plan(&order) else {
                println!("{tag}: no sequential plan");
                continue;
            };
            planned += 1;
            let tol = 1e-9 * opt.abs().max(1.0);
            assert!(plan.value <= opt + tol, "{tag}: {} > {opt}", plan.value);
            if plan.value < opt - tol {
                below += 1;
            }
            // The planner's value is the flown joint return of its plan.
            assert!(
                (plan.value - plan.planned_value).abs() <= tol,
                "{tag}: {} {}",
                plan.value,
                plan.planned_value
            );
            // The first UAV is planned alone, exactly.
            let first = w.alone(order[0]);
            let p1 = first.sequential_plan(&[0]).unwrap();
            let o1 = first.joint_optimum().value;
            assert!((p1.value - o1).abs() <= tol, "{tag}: {} {o1}", p1.value);
            // The last UAV is planned exactly given the others' fixed path.
            let b = brute_last(&w, &plan);
            assert!(
                (plan.value - b).abs() <= tol,
                "{tag}: plan {} brute {b}",
                plan.value
            );
            // The plan starts at the starts and keeps separation (it flies the model).
            assert_eq!(plan.codes[0], w.start_codes());
        }
        if sep == 2 {
            // Crossing corners with 2 cells of separation on 3 x 3: the first UAV planned
            // alone takes the centre, which leaves the second no cell, in either order; the
            // joint flight exists (the bound is a heuristic, the caller falls back).
            assert_eq!(planned, 0);
            assert!(opt.is_finite() && opt > -1.0e3, "{opt}");
        } else {
            assert!(planned > 0, "no order planned");
        }
    }
    // A lower bound, not the optimum: on some case the order costs something.
    assert!(
        below > 0,
        "every order reached the optimum: the test shows no bound"
    );
    assert!(w_refuses_bad_orders());
}

fn w_refuses_bad_orders() -> bool {
    let m = mission(|_| {});
    let w = team(&m, |_| {});
    w.sequential_plan(&[0, 0]).is_none()
        && w.sequential_plan(&[0]).is_none()
        && w.sequential_plan(&[0, 2]).is_none()
}
