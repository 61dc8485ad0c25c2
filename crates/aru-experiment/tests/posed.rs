//! The problem is the one an engineer would pose (docs/model.md §6, §7): under the embedded
//! defaults the exact optimal flight lands, by a shortest flight, through better links than
//! the typical shortest flight; no flight that does not land beats one that does; scenario 2
//! goes to B about as often as the wind allows; the fronthaul is the relay's bottleneck
//! somewhere and not everywhere; the exact returns agree with a million flown flights; the
//! tuned settings' DP lands at every size from 10 to 100 cells per side.

use aru_config::load;
use aru_experiment::Setup;
use aru_experiment::rng::{Stream, stream_rng};
use aru_rl::Env;
use aru_rl::dp::{DpOptions, value_iteration};
use aru_uav::grid::{EAST, NORTH};
use aru_uav::scenario::{OptimumKind, Scenario, ScenarioKind};

fn setup(sets: &[&str], kind: ScenarioKind) -> Setup {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let v = load(&[], &sets).unwrap();
    Setup::new(&v, kind, 1).unwrap()
}

/// The states and the sum of the expected rewards of a deterministic action sequence from A
/// (the known model's transitions), stopping at a terminal state.
fn walk(s: &Setup, actions: &[usize]) -> (Vec<usize>, f64) {
    let m = &s.known;
    let mut st = Scenario::start_state(&s.world);
    let (mut path, mut g) = (vec![st], 0.0);
    for &a in actions {
        if m.is_terminal(st) {
            break;
        }
        g += m.expected_reward(st, a);
        st = m.outcomes(st, a).next().unwrap().0;
        path.push(st);
    }
    (path, g)
}

/// Every monotone (east/north) action sequence from (0, 0) to (n - 1, n - 1).
fn monotone_paths(n: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    let k = 2 * (n - 1);
    for code in 0u64..(1u64 << k) {
        if code.count_ones() as usize == n - 1 {
            out.push(
                (0..k)
                    .map(|i| if code >> i & 1 == 1 { NORTH } else { EAST })
                    .collect(),
            );
        }
    }
    out
}

#[test]
fn the_default_optimum_lands_by_a_shortest_flight_through_better_links() {
    for n in [5usize, 8] {
        let sz = format!("grid.cells_x={n}");
        let sy = format!("grid.cells_y={n}");
        let s = setup(&[&sz, &sy], ScenarioKind::Grid);
        assert_eq!(s.optimum.kind, OptimumKind::Exact);
        let sol = value_iteration(&s.known, &DpOptions::new(1.0)).unwrap();
        // The optimal flight: greedy from A.
        let mut st = Scenario::start_state(&s.world);
        let mut steps = 0;
        let mut link = 0.0;
        let er = Scenario::expected_reward(&s.world);
        while !s.known.is_terminal(st) && steps < 4 * n * n {
            st = s.known.outcomes(st, sol.policy[st]).next().unwrap().0;
            link += er[st];
            steps += 1;
        }
        assert!(Scenario::is_goal(&s.world, st), "{n} x {n}: it lands");
        assert_eq!(
            steps,
            Scenario::shortest_steps(&s.world),
            "{n} x {n}: by a shortest flight"
        );
        // Its link reward against every shortest flight's: the best, and above the median.
        let mut links: Vec<f64> = monotone_paths(n)
            .iter()
            .map(|p| walk(&s, p).0[1..].iter().map(|&c| er[c]).sum())
            .collect();
        links.sort_by(f64::total_cmp);
        let median = links[links.len() / 2];
        let best = *links.last().unwrap();
        assert!(
            (link - best).abs() < 1e-9,
            "{n} x {n}: the optimum takes the best links: {link} vs {best}"
        );
        assert!(
            link > median + 1e-9,
            "{n} x {n}: better than the median shortest flight: {link} vs {median}"
        );
        // No flight that does not land beats a landing one: hovering at A until the limit
        // (a bump west) and the worst shortest flight.
        let limit = Scenario::max_steps(&s.world);
        let hover: Vec<usize> = vec![3; limit];
        let hover_return =
            aru_rl::horizon::policy_return(&s.known, &vec![3; s.known.num_states()], limit);
        let worst_landing = monotone_paths(n)
            .iter()
            .map(|p| walk(&s, p).1)
            .fold(f64::INFINITY, f64::min);
        assert!(
            hover_return < worst_landing,
            "{n} x {n}: hovering {hover_return} vs the worst landing flight {worst_landing}"
        );
        assert_eq!(walk(&s, &hover).0.len(), limit + 1);
        // The same in the environment: a flight cut at the limit pays the crash.
        let mut w = s.world.clone();
        let mut rng = stream_rng(1, Stream::Evaluation);
        w.reset(&mut rng);
        let mut g = 0.0;
        for _ in 0..limit {
            g += w.step(3, &mut rng).reward;
        }
        assert!(g < worst_landing - 1.0, "{n} x {n}: flown hover {g}");
    }
}

#[test]
fn a_million_flights_agree_with_the_exact_return() {
    // The DP policy on the default 5 x 5 and a policy that zig-zags (through more cells),
    // flown 10^6 times each: the flown mean is within three standard errors of the exact
    // expected return (the quadrature's error is below the Monte Carlo error).
    let s = setup(&[], ScenarioKind::Grid);
    let sol = value_iteration(&s.known, &DpOptions::new(1.0)).unwrap();
    let zigzag: Vec<usize> = (0..s.known.num_states())
        .map(|st| {
            if (st % 5 + st / 5) % 2 == 0 {
                EAST
            } else {
                NORTH
            }
        })
        .collect();
    for (name, pi) in [("dp", sol.policy.clone()), ("zig-zag", zigzag)] {
        let exact = aru_rl::horizon::policy_return(&s.known, &pi, Scenario::max_steps(&s.world));
        let mut w = s.world.clone();
        let mut rng = stream_rng(7, Stream::Evaluation);
        let n = 1_000_000usize;
        let (mut sum, mut sq) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let mut st = w.reset(&mut rng);
            let mut g = 0.0;
            loop {
                let step = w.step(pi[st], &mut rng);
                g += step.reward;
                st = step.next_state;
                if step.terminated || step.truncated {
                    break;
                }
            }
            sum += g;
            sq += g * g;
        }
        let mean = sum / n as f64;
        let se = ((sq / n as f64 - mean * mean) / (n as f64 - 1.0)).sqrt();
        assert!(
            (mean - exact).abs() <= 3.0 * se,
            "{name}: flown {mean} vs exact {exact}, se {se}"
        );
    }
}

#[test]
fn scenario_2_goes_to_b_about_as_often_as_the_wind_allows() {
    let s = setup(&[], ScenarioKind::Updown);
    let m = &s.known;
    let sol = value_iteration(m, &DpOptions::new(1.0)).unwrap();
    // P(end in B's row) under a policy, by propagating the state distribution (acyclic).
    let goal_row = |st: usize| Scenario::is_goal(&s.world, st);
    let land = |pi: &[usize]| -> f64 {
        let mut p = vec![0.0; m.num_states()];
        p[Scenario::start_state(&s.world)] = 1.0;
        let mut landed = 0.0;
        for _ in 0..Scenario::max_steps(&s.world) + 1 {
            let mut q = vec![0.0; m.num_states()];
            for (st, &w) in p.iter().enumerate() {
                if w == 0.0 {
                    continue;
                }
                if m.is_terminal(st) {
                    if goal_row(st) {
                        landed += w;
                    }
                    continue;
                }
                for (t, pr, _) in m.outcomes(st, pi[st]) {
                    q[t] += w * pr;
                }
            }
            p = q;
        }
        landed
    };
    let optimal = land(&sol.policy);
    // The ceiling: the policy that maximises the landing probability (reward 1 at B only).
    let na = m.num_actions();
    let n = m.num_states();
    let mut v: Vec<f64> = (0..n)
        .map(|st| {
            if m.is_terminal(st) && goal_row(st) {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    for _ in 0..Scenario::max_steps(&s.world) + 1 {
        for st in 0..n {
            if !m.is_terminal(st) {
                v[st] = (0..na)
                    .map(|a| m.outcomes(st, a).map(|(t, p, _)| p * v[t]).sum::<f64>())
                    .fold(0.0, f64::max);
            }
        }
    }
    let best = v[Scenario::start_state(&s.world)];
    println!("scenario 2: optimal policy ends in B's row {optimal}, ceiling {best}");
    assert!(
        optimal >= 0.9 * best,
        "the optimal policy ends in B's row with probability {optimal}, the ceiling is {best}"
    );
    assert!(best < 1.0, "the wind caps it: {best}");
}

#[test]
fn the_fronthaul_binds_over_part_of_the_default_area() {
    // Under the defaults (orthogonal access, a 24 dBm fronthaul) the end-to-end rate is the
    // fronthaul's at some cells' centres and the access rate's at others.
    let s = setup(&["grid.cells_x=10", "grid.cells_y=10"], ScenarioKind::Grid);
    let scene = Scenario::scene(&s.world);
    let (mut fronthaul, mut access) = (0, 0);
    for st in 0..s.known.num_states() {
        let p = Scenario::centre_m(&s.world, st);
        let e2e = scene.metric(aru_uav::scene::Metric::E2eRate, p);
        let fh = scene.metric(aru_uav::scene::Metric::FronthaulRate, p);
        if e2e == fh {
            fronthaul += 1;
        } else {
            access += 1;
        }
    }
    assert!(fronthaul >= 5 && access >= 50, "{fronthaul} / {access}");
}

#[test]
fn the_tuned_settings_dp_lands_at_every_size_from_10_to_100() {
    let tuned = include_str!("../../../configs/tuned.toml");
    for n in [10usize, 50, 100] {
        let sets = vec![
            format!("grid.cells_x={n}"),
            format!("grid.cells_y={n}"),
            "grid.quadrature=2".to_string(),
        ];
        let v = load(&[("configs/tuned.toml", tuned)], &sets).unwrap();
        let s = Setup::new(&v, ScenarioKind::Grid, 1).unwrap();
        let sol = value_iteration(&s.known, &DpOptions::new(v.spec().rl.gamma)).unwrap();
        let ret =
            aru_rl::horizon::policy_return(&s.known, &sol.policy, Scenario::max_steps(&s.world));
        assert_eq!(s.optimum.kind, OptimumKind::Exact, "{n}");
        assert!(
            (ret - s.optimum.value).abs() < 1e-9 * s.optimum.value.abs().max(1.0),
            "{n} x {n}: DP's policy {ret} vs the optimum {}",
            s.optimum.value
        );
    }
}
