//! The Bayerlein 2018 scenario (`examples/scenes/bayerlein2018.*`) against the definitions of
//! cfoh/UAV-Trajectory-Optimization's own code: `tests/data/cfoh/cfoh_oracle.json` is what its
//! `uavenv/uav2dgrid.py` computes (rates, LoS map, valid moves, rewards and end flags of
//! hand-written flights, its saved tables' greedy flights), dumped by
//! `tests/data/cfoh/dump_oracle.py` from a checkout of that repository, with an exact
//! optimum by a backward induction written in that script.

use aru_config::Builder;
use aru_experiment::Policy as _;
use aru_experiment::import::cfoh_q_table;
use aru_experiment::{Setup, World};
use aru_rl::Env;
use aru_uav::mission::{EAST, Mission, NORTH, SOUTH, WEST};
use aru_uav::scenario::{OptimumKind, Scenario, ScenarioKind};
use serde_json::Value;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn oracle() -> Value {
    let p = root().join("crates/aru-experiment/tests/data/cfoh/cfoh_oracle.json");
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn builder(sets: &[&str]) -> Builder {
    let dir = root().join("examples/scenes");
    let mut b = Builder::new();
    let toml = std::fs::read_to_string(dir.join("bayerlein2018.toml")).unwrap();
    b.file("bayerlein2018.toml", &toml);
    for s in sets {
        b.set_arg(s);
    }
    let geo = std::fs::read(dir.join("bayerlein2018.geojson")).unwrap();
    b.scene_file_bytes("bayerlein2018.geojson", geo);
    b
}

fn setup(sets: &[&str]) -> Setup {
    let valid = builder(sets).build().unwrap();
    Setup::new(&valid, ScenarioKind::Mission, 1).unwrap()
}

fn mission(s: &Setup) -> &Mission {
    match &s.world {
        World::Mission(m) => m,
        _ => unreachable!(),
    }
}

/// cfoh's action (UP, DOWN, LEFT, RIGHT) in aru's numbering.
fn action(cfoh: u64) -> usize {
    [NORTH, SOUTH, WEST, EAST][cfoh as usize]
}

/// aru's cell of cfoh's (col, row): rows count from the top there.
fn cell(col: usize, row: usize) -> usize {
    (14 - row) * 15 + col
}

#[test]
fn rates_los_and_moves_equal_cfoh_for_every_cell_and_user() {
    let o = oracle();
    let s = setup(&[]);
    let m = mission(&s);
    assert_eq!(m.users(), 2);
    let city = s.world.scene().city().unwrap();
    let users = &s.world.scene().layout.clusters_m;
    let mut worst = 0.0f64;
    for col in 0..15 {
        for row in 0..15 {
            let c = cell(col, row);
            let blocked = o["cells"]["obstacles"]
                .as_array()
                .unwrap()
                .iter()
                .any(|p| p[0] == col && p[1] == row);
            assert_eq!(m.is_blocked_cell(c), blocked, "({col},{row}) blocked");
            for u in 0..2 {
                let theirs = o["rate"][u][col][row].as_f64().unwrap();
                let ours = m.user_rates_at(c)[u];
                worst = worst.max((ours - theirs).abs() / theirs);
                let nlos = o["nlos"][u][col][row].as_u64().unwrap() == 1;
                let los = city.line_of_sight(m.cell_centre_m(c), users[u]);
                assert_eq!(los, !nlos, "LoS of user {u} at ({col},{row})");
            }
            if !blocked {
                let valid: u64 = o["valid_actions"][col][row]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|a| 1u64 << action(a.as_u64().unwrap()))
                    .sum();
                assert_eq!(m.legal_actions(c), valid, "valid moves at ({col},{row})");
            }
        }
    }
    // The same constants and the same order of operations: equal to the last bit.
    assert_eq!(worst, 0.0, "largest relative rate difference");
}

#[test]
fn rewards_and_end_flags_equal_cfoh_on_hand_written_flights() {
    let o = oracle();
    let s = setup(&[]);
    let mut w = s.world.clone();
    let mut rng = aru_experiment::rng::stream_rng(1, aru_experiment::rng::Stream::Evaluation);
    let paths = o["paths"].as_array().unwrap();
    assert!(paths.len() >= 6);
    for p in paths {
        let name = p["name"].as_str().unwrap();
        w.reset(&mut rng);
        let mut total = 0.0;
        let steps = p["steps"].as_array().unwrap();
        for (a, st) in p["actions"].as_array().unwrap().iter().zip(steps) {
            let step = w.step(action(a.as_u64().unwrap()), &mut rng);
            let [col, row, t] = [0, 1, 2].map(|i| st["state"][i].as_u64().unwrap() as usize);
            assert_eq!(step.next_state, t * 225 + cell(col, row), "{name}: state");
            assert_eq!(
                step.reward,
                st["reward"].as_f64().unwrap(),
                "{name}: reward at {t}"
            );
            let ends = st["terminated"].as_bool().unwrap() || st["truncated"].as_bool().unwrap();
            assert_eq!(step.terminated, ends, "{name}: end at move {t}");
            total += step.reward;
        }
        let theirs = p["total"].as_f64().unwrap();
        assert!(
            (total - theirs).abs() <= 1e-12 * theirs.abs(),
            "{name}: {total} vs {theirs}"
        );
    }
}

#[test]
fn exact_optimum_equals_an_independent_induction_and_no_saved_table_beats_it() {
    let o = oracle();
    let s = setup(&[]);
    assert_eq!(s.optimum.kind, OptimumKind::Exact);
    let theirs = o["optimum"]["value"].as_f64().unwrap();
    assert!(
        (s.optimum.value - theirs).abs() < 1e-9,
        "{} vs {theirs}",
        s.optimum.value
    );
    // Flying the optimal action sequence of the oracle gives the same value here.
    let m = mission(&s);
    let actions: Vec<usize> = o["optimum"]["actions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| action(a.as_u64().unwrap()))
        .collect();
    let (g, cells, landed) = m.fly_actions(&actions);
    assert!(landed && cells.len() == 51);
    assert!((g - s.optimum.value).abs() < 1e-9);
    // cfoh's saved tables flown greedily by cfoh's own code: below the optimum.
    for key in ["q_learning", "sarsa"] {
        let theirs = o["saved_table"][key]["total_return"].as_f64().unwrap();
        assert!(theirs < s.optimum.value, "{key}: {theirs}");
    }
}

/// cfoh's saved tables themselves (500 kB each, not kept here): with `ARU_CFOH_DIR` naming a
/// checkout of cfoh/UAV-Trajectory-Optimization, each is imported and flown, and its return
/// must be the one cfoh's own code flies (the oracle). Without it the test says so and passes.
#[test]
fn saved_tables_imported_fly_as_in_cfoh() {
    let Some(dir) = std::env::var_os("ARU_CFOH_DIR") else {
        eprintln!("ARU_CFOH_DIR is not set: cfoh's saved tables are not checked");
        return;
    };
    let o = oracle();
    let s = setup(&[]);
    let m = mission(&s);
    for (key, file) in [
        ("q_learning", "Q-Learning-load.json"),
        ("sarsa", "SARSA-load.json"),
    ] {
        let text = std::fs::read_to_string(PathBuf::from(&dir).join(file)).unwrap();
        let imp = cfoh_q_table(&text, m).unwrap();
        let mut w = s.world.clone();
        let t = aru_experiment::run::fly(
            &s,
            &mut w,
            &imp.q,
            &mut aru_experiment::rng::stream_rng(1, aru_experiment::rng::Stream::Evaluation),
        );
        let theirs = o["saved_table"][key]["total_return"].as_f64().unwrap();
        assert!(
            (t.return_ - theirs).abs() < 1e-9,
            "{file}: {} vs {theirs}",
            t.return_
        );
        assert!(t.reached_goal, "{file} lands");
        assert_eq!(
            imp.states,
            o["saved_table"][key]["states_in_table"].as_u64().unwrap() as usize
        );
    }
}

#[test]
fn the_optimum_against_the_budget_equals_the_oracle() {
    let o = oracle();
    let budgets = o["optimum"]["budgets"].as_array().unwrap();
    assert!(budgets.len() >= 10);
    for v in budgets {
        let t = v["flight_time"].as_u64().unwrap();
        let s = setup(&[&format!("mission.budget_moves={t}")]);
        let theirs = v["value"].as_f64().unwrap();
        assert!(
            (s.optimum.value - theirs).abs() < 1e-9 * theirs.abs().max(1.0),
            "budget {t}: {} vs {theirs}",
            s.optimum.value
        );
    }
}

#[test]
fn importer_reads_cfoh_keys_and_keeps_the_legal_moves() {
    let s = setup(&[]);
    let m = mission(&s);
    // Two states: at the start UP is best; at (1,13,2) RIGHT. Unlisted states are zeros.
    let text = r#"{"(0,14,0)": [5.0, 0.0, 0.0, 4.0], "(1,13,2)": [1.0, 2.0, 3.0, 9.0],
                   "round": 12, "epsilon": 0.5}"#;
    let imp = cfoh_q_table(text, m).unwrap();
    assert_eq!(
        (imp.states, imp.round, imp.epsilon),
        (2, Some(12), Some(0.5))
    );
    assert_eq!(imp.q.action(m.state_of(0, 0, 0)), NORTH);
    assert_eq!(imp.q.action(m.state_of(1, 1, 2)), EAST);
    // At the start (bottom-left) south and west are off the grid: never chosen.
    let start = m.state_of(0, 0, 0);
    assert_eq!(imp.q.legal(start), (1 << NORTH) | (1 << EAST));
    for (bad, what) in [
        (r#"{"(15,0,0)": [0,0,0,0]}"#, "outside"),
        (r#"{"(0,0,0)": [0,0,0]}"#, "4 numbers"),
        (r#"{"x": 1}"#, "not a state"),
        ("[1,2]", "not a JSON object"),
    ] {
        let e = cfoh_q_table(bad, m).unwrap_err();
        assert!(e.contains(what), "{bad}: {e}");
    }
}

/// What the optimal flight should look like, written before looking: it lands on time, it
/// never flies in either user's shadow, and it spends most of the flight at the cells of the
/// best worst-user rate; and no flight beats it: 3000 random legal flights and a hand-written
/// "fly to the best cell, hover, fly back" are all below it.
#[test]
fn the_optimal_flight_lands_avoids_the_shadow_and_nothing_beats_it() {
    use rand::{RngExt, SeedableRng};
    let s = setup(&[]);
    let m = mission(&s);
    let opt = s.optimum.value;
    let city = s.world.scene().city().unwrap();
    let users = s.world.scene().layout.clusters_m.clone();
    let dp = aru_experiment::run::run_one(
        &s,
        aru_experiment::method::method(aru_config::MethodKind::Mdp).as_ref(),
        1,
        &|| {},
    )
    .unwrap();
    let t = &dp.trajectory;
    assert!(t.reached_goal && t.steps == 50, "lands at move 50");
    assert!((t.return_ - opt).abs() < 1e-9);
    let cells: Vec<usize> = t.states.iter().map(|&st| st % 225).collect();
    // The start is in the second user's shadow: the flight leaves it by the shortest way and
    // enters it again only to land (no obstacle near the start: Manhattan distances).
    let lit = |c: usize| {
        users
            .iter()
            .all(|u| city.line_of_sight(m.cell_centre_m(c), *u))
    };
    let d = (0..225)
        .filter(|&c| !m.is_blocked_cell(c) && lit(c))
        .map(|c| c % 15 + c / 15)
        .min()
        .unwrap();
    let shadowed = cells.iter().filter(|&&c| !lit(c)).count();
    assert!(
        d >= 1 && shadowed <= 2 * d,
        "{shadowed} shadowed cells, nearest lit cell {d} moves"
    );
    let best = m
        .cell_metric()
        .iter()
        .enumerate()
        .filter(|(c, _)| !m.is_blocked_cell(*c))
        .map(|(_, &v)| v)
        .fold(f64::NEG_INFINITY, f64::max);
    let at_best = cells
        .iter()
        .filter(|&&c| m.cell_metric()[c] >= best - 1e-12)
        .count();
    assert!(
        at_best >= 15,
        "{at_best} of 51 cells at the best rate {best}"
    );
    // Random legal flights (uniform over the legal moves, some returning home by luck).
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
    let mut best_random = f64::NEG_INFINITY;
    for _ in 0..3000 {
        let mut w = s.world.clone();
        let mut st = w.reset(&mut rng);
        let mut g = 0.0;
        loop {
            let mask = w.legal_actions(st);
            let legal: Vec<usize> = (0..4).filter(|a| mask >> a & 1 == 1).collect();
            let step = w.step(legal[rng.random_range(0..legal.len())], &mut rng);
            g += step.reward;
            st = step.next_state;
            if step.terminated {
                break;
            }
        }
        best_random = best_random.max(g);
    }
    assert!(best_random < opt, "{best_random} >= {opt}");
    // Out along the optimal route to the best cell, hover by alternating with its
    // neighbour, back the same way: the same cells as the optimum in a fixed order.
    let out: Vec<usize> = vec![
        NORTH, NORTH, NORTH, NORTH, EAST, NORTH, EAST, EAST, EAST, NORTH, EAST, EAST, NORTH, EAST,
        NORTH, NORTH, EAST, NORTH,
    ];
    let back: Vec<usize> = vec![
        WEST, SOUTH, SOUTH, WEST, SOUTH, WEST, WEST, SOUTH, WEST, WEST, WEST, SOUTH, WEST, SOUTH,
        SOUTH, SOUTH, SOUTH,
    ];
    let hover = 50 - out.len() - back.len() - 1;
    let mut actions = out.clone();
    for k in 0..hover {
        actions.push(if k % 2 == 0 { SOUTH } else { NORTH });
    }
    actions.push(SOUTH);
    actions.extend(&back);
    let (g, _, landed) = m.fly_actions(&actions);
    assert!(g <= opt + 1e-9, "hand-written {g} > {opt}");
    assert!(landed);
}
