//! Scene files in the scenarios (issue 14): no-fly zones block moves (bumps), distances are
//! BFS around them, DP's optimal flight takes the hand-counted detour; geometric LoS gives the
//! hand-computed path loss, and the gridworld's per-cell LoS table agrees with the scene.

mod support;

use aru_rl::Env;
use aru_rl::dp::{DpOptions, value_iteration};
use aru_uav::cells::ScenarioError;
use aru_uav::grid::{EAST, GridSpec, GridWorld, NORTH};
use aru_uav::layout::LayoutSpec;
use aru_uav::scene::{Scene, SceneSpec};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::sync::Arc;

fn base() -> Scene {
    // The paper's scene with the clusters at their sub-regions' centres.
    Scene::new(
        &SceneSpec {
            layout: LayoutSpec {
                cluster_offset_m: 0.0,
                ..support::layout_spec()
            },
            ..support::scene_spec()
        },
        &mut Xoshiro256PlusPlus::seed_from_u64(3),
    )
}

fn with_city(geojson: &str, geometric: bool) -> Scene {
    let city = aru_scene::Scene::from_geojson(geojson, [400.0, 400.0]).unwrap();
    let mut s = base();
    s.set_city(Arc::new(city), geometric);
    s
}

fn fc(features: &[String]) -> String {
    format!(
        r#"{{"type": "FeatureCollection", "features": [{}]}}"#,
        features.join(",")
    )
}

fn rect(kind: &str, extra: &str, x0: f64, y0: f64, x1: f64, y1: f64) -> String {
    format!(
        r#"{{"type": "Feature", "properties": {{"kind": "{kind}"{extra}}}, "geometry": {{"type": "Polygon", "coordinates": [[[{x0}, {y0}], [{x1}, {y0}], [{x1}, {y1}], [{x0}, {y1}], [{x0}, {y0}]]]}}}}"#
    )
}

/// A wall of no-fly cells over column 2 (x in [160, 240]) from y = 0 to 320: rows 0 to 3 are
/// closed, row 4 open. From A = (0, 0) to B = (4, 0) the flight must go up to row 4, across
/// and down: 4 + 4 + 4 = 12 moves (Manhattan: 4).
fn corridor() -> Scene {
    with_city(&fc(&[rect("no-fly", "", 160.0, 0.0, 240.0, 320.0)]), false)
}

fn corridor_spec() -> GridSpec {
    let mut spec = support::grid_spec(150.0);
    spec.goal = [4, 0];
    // Each move costs 10 and each reward is in (0, 1): the shortest flight is the best one.
    spec.energy_weight = 10.0;
    spec
}

#[test]
fn the_corridor_forces_a_detour_of_twelve_moves() {
    let w = GridWorld::new(&corridor(), &corridor_spec()).unwrap();
    assert_eq!(w.distance_to_goal(w.start_state()), 12);
    assert_eq!(aru_uav::scenario::Scenario::shortest_steps(&w), 12);
    // BFS distances of a few cells, counted by hand: (1, 0) -> up 4, across 3, down 4 = 11;
    // (1, 4) -> 3 + 4 = 7; (3, 0) -> 1 (east then... no: (3,0) to (4,0) is 1 move).
    assert_eq!(w.distance_to_goal(w.state_of(1, 0, 0).unwrap()), 11);
    assert_eq!(w.distance_to_goal(w.state_of(1, 4, 0).unwrap()), 7);
    assert_eq!(w.distance_to_goal(w.state_of(3, 0, 0).unwrap()), 1);
    // DP's optimal flight on the known model takes exactly that detour.
    let km = w.known_model();
    let m = km.to_mdp().unwrap();
    let vi = value_iteration(&m, &DpOptions::new(1.0)).unwrap();
    let mut s = w.start_state();
    let mut path = vec![s];
    while !w.is_goal(s) && path.len() < 100 {
        s = w.next_state(s, vi.policy[s]);
        assert!(!w.is_blocked(s), "the flight never enters the zone");
        path.push(s);
    }
    assert_eq!(path.len() - 1, 12, "{path:?}");
    // It passes through the gap (2, 4).
    assert!(path.contains(&w.state_of(2, 4, 0).unwrap()));
    // The exact optimum equals the policy's return (both from the same known model).
    let opt = aru_rl::horizon::best_return(&m, w.max_steps(), u64::MAX).unwrap();
    let pv = aru_rl::horizon::policy_value(&m, &vi.policy, w.max_steps());
    assert!((opt.value - pv).abs() < 1e-9, "{opt:?} vs {pv}");
}

#[test]
fn a_move_into_a_no_fly_cell_is_a_bump() {
    let mut w = GridWorld::new(&corridor(), &corridor_spec()).unwrap();
    let from = w.state_of(1, 0, 0).unwrap();
    assert_eq!(w.next_state(from, EAST), from, "east of (1, 0) is the wall");
    assert_eq!(
        w.next_state(w.state_of(1, 4, 0).unwrap(), EAST),
        w.state_of(2, 4, 0).unwrap(),
        "the gap is open"
    );
    // In the environment: the UAV stays and pays the bump's cost, 0.945 x 10 hover energy.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    w.reset_at(from);
    let st = w.step(EAST, &mut rng);
    assert_eq!(st.next_state, from);
    let bump = w.energy_cost().of([0.0; 3], [0.0; 3]);
    assert!((bump - 9.45).abs() < 0.01, "{bump}");
    let x = w.last_metric();
    assert!((st.reward - (w.reward_fn().of(x) - bump)).abs() < 1e-12);
    // The known model never leads into a blocked cell and matches next_state.
    let km = w.known_model();
    for &(s, a, s2, p, _) in &km.transitions {
        assert_eq!(p, 1.0);
        assert_eq!(s2, w.next_state(s, a));
        // Blocked states stay in the model, unreachable, with self-loops.
        assert!(!w.is_blocked(s2) || s2 == s);
    }
    // Blocked cells: column 2, rows 0 to 3.
    let blocked: Vec<_> = (0..25).filter(|&s| w.is_blocked(s)).collect();
    assert_eq!(blocked, vec![2, 7, 12, 17]);
    let _ = NORTH;
}

#[test]
fn start_goal_and_reachability_are_checked() {
    let mut spec = corridor_spec();
    spec.start = [2, 1];
    let e = GridWorld::new(&corridor(), &spec).unwrap_err();
    assert!(
        matches!(e, ScenarioError::Blocked { which: "start", .. }),
        "{e}"
    );
    assert!(
        e.to_string().contains("start cell [2, 1] is blocked"),
        "{e}"
    );
    let mut spec = corridor_spec();
    spec.goal = [2, 0];
    let e = GridWorld::new(&corridor(), &spec).unwrap_err();
    assert!(e.to_string().contains("goal cell [2, 0] is blocked"), "{e}");
    // A wall over the full height cuts B off.
    let wall = with_city(&fc(&[rect("no-fly", "", 160.0, 0.0, 240.0, 400.0)]), false);
    let e = GridWorld::new(&wall, &corridor_spec()).unwrap_err();
    assert!(matches!(e, ScenarioError::Unreachable { .. }), "{e}");
    assert!(
        e.to_string()
            .contains("cannot be reached from start cell [0, 0]"),
        "{e}"
    );
}

#[test]
fn without_blocks_the_distance_is_manhattan() {
    let w = GridWorld::new(&base(), &support::grid_spec(150.0)).unwrap();
    for s in 0..25 {
        let (ix, iy, _) = w.cell_of(s);
        assert_eq!(w.distance_to_goal(s), (4 - ix) + (4 - iy));
    }
}

/// Free-space loss at 6 GHz, by hand: 20 log10(4 pi d f / c).
fn fspl(d: f64) -> f64 {
    20.0 * (4.0 * std::f64::consts::PI * d * 6e9 / 299_792_458.0).log10()
}

/// Cluster 12 sits at (200, 200, 1.5) (no offset) and serves sub-region 12 (x, y in
/// [160, 240]). A 30 m building over x in [205, 210], y in [195, 205] stands between it and a
/// UAV at (230, 200, h): at x = 205 (t = 1/6) the segment is at 1.5 + (h - 1.5) / 6 m.
fn city_between() -> Scene {
    with_city(
        &fc(&[rect(
            "building",
            r#", "height_m": 30"#,
            205.0,
            195.0,
            210.0,
            205.0,
        )]),
        true,
    )
}

#[test]
fn a_building_between_uav_and_node_makes_the_link_nlos() {
    let s = city_between();
    // UAV at 100 m: 1.5 + 98.5 / 6 = 17.9 m < 30 m: NLoS, Table I eta_NLoS = 20 dB.
    let uav = [230.0, 200.0, 100.0];
    let d = (30.0f64 * 30.0 + 98.5 * 98.5).sqrt();
    let want = fspl(d) + 20.0;
    let got = s.access_pl_db(uav);
    assert!((got - want).abs() < 1e-9, "{got} vs {want}");
}

#[test]
fn a_uav_above_the_roof_line_clears_the_building() {
    let s = city_between();
    // UAV at 200 m: 1.5 + 198.5 / 6 = 34.6 m > 30 m: LoS, eta_LoS = 1 dB.
    let uav = [230.0, 200.0, 200.0];
    let d = (30.0f64 * 30.0 + 198.5 * 198.5).sqrt();
    assert!((s.access_pl_db(uav) - (fspl(d) + 1.0)).abs() < 1e-9);
}

#[test]
fn a_building_behind_the_node_does_nothing() {
    let s = with_city(
        &fc(&[rect(
            "building",
            r#", "height_m": 30"#,
            185.0,
            195.0,
            190.0,
            205.0,
        )]),
        true,
    );
    let uav = [230.0, 200.0, 100.0];
    let d = (30.0f64 * 30.0 + 98.5 * 98.5).sqrt();
    assert!((s.access_pl_db(uav) - (fspl(d) + 1.0)).abs() < 1e-9);
    // The probabilistic model gives neither 1 nor 20 dB of excess.
    let p = base().access_pl_db(uav) - fspl(d);
    assert!(p > 1.0 + 1e-3 && p < 20.0 - 1e-3, "{p}");
}

#[test]
fn the_gridworld_steps_see_the_same_geometric_loss_as_the_scene() {
    // A city of 30 m blocks at every 40 m, the UAV at 60 m: many steps are in shadow.
    let mut feats = Vec::new();
    for i in 0..10 {
        for j in 0..10 {
            let (x, y) = (i as f64 * 40.0 + 8.0, j as f64 * 40.0 + 8.0);
            feats.push(rect(
                "building",
                r#", "height_m": 30"#,
                x,
                y,
                x + 14.0,
                y + 14.0,
            ));
        }
    }
    // Clusters sit at sub-region centres (40 + 80 k): in the streets (8..22 are buildings).
    let s = with_city(&fc(&feats), true);
    for table in [false, true] {
        let mut spec = support::grid_spec(60.0);
        spec.cells_x = 10;
        spec.cells_y = 10;
        spec.path_loss_table = table;
        let mut w = GridWorld::new(&s, &spec).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let (mut nlos, mut n) = (0, 0);
        for k in 0..4000 {
            if k % 50 == 0 {
                w.reset_at(k % 100);
            }
            let st = w.step(k % 4, &mut rng);
            let p = w.position_m();
            if table {
                // The free-space part from the table: within its bound of the formula.
                let e = (w.last_metric() - s.access_pl_db(p)).abs();
                assert!(e <= aru_radio::PathLossTable::MAX_ERROR_DB, "{e} at {p:?}");
            } else {
                assert_eq!(w.last_metric(), s.access_pl_db(p), "bit-identical at {p:?}");
            }
            let c = s.layout.served_cluster_m(s.layout.subregion_at(p[0], p[1]));
            if !s.city().unwrap().line_of_sight(p, c) {
                nlos += 1;
            }
            n += 1;
            let _ = st;
        }
        assert!(nlos > n / 20 && nlos < n, "{nlos} of {n} in shadow");
    }
}

#[test]
fn a_png_mask_is_at_most_as_large_as_the_largest_grid() {
    // One pixel per cell: the mask's limits are the gridworld's (aru-scene cannot name them).
    assert_eq!(aru_scene::MAX_PNG_SIDE, aru_uav::cells::MAX_CELLS_PER_SIDE);
    const { assert!(aru_scene::MAX_PNG_PIXELS <= aru_uav::cells::MAX_STATES) };
}
