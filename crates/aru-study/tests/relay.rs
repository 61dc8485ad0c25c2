//! The relay that binds (docs/model.md §7): with the limited fronthaul of the relay study the
//! fronthaul is the bottleneck over part of the radio scene, not all of it; the exact optimal
//! flight then differs from the one that ignores the fronthaul, keeps closer to the tower,
//! and the flight that ignores the fronthaul loses, under the limited scene's objective, more
//! than the comparisons' tolerance.

use aru_config::Builder;
use aru_study::parts::{RELAY_FREE_TX_DBM, RELAY_LIMITED_TX_DBM};
use aru_study::run::plan_study;

#[test]
fn the_limited_fronthaul_binds_over_part_of_the_area_and_changes_the_optimal_path() {
    let study = plan_study(&Builder::new(), true).expect("the quick study plans");
    let (r, map) = study
        .relay()
        .expect("DP")
        .expect("the relay study is planned");
    assert_eq!(
        (r.limited_tx_dbm, r.free_tx_dbm),
        (RELAY_LIMITED_TX_DBM, RELAY_FREE_TX_DBM)
    );
    // Part of the area, not all of it; never with the free fronthaul.
    assert!(
        (0.2..=0.8).contains(&r.binding_fraction),
        "{}",
        r.binding_fraction
    );
    assert_eq!(r.free_binding_fraction, 0.0);
    assert_eq!(map.margin.values.len(), r.map_points);
    // Both flights land by a shortest flight (18 moves on 10 x 10), and they differ.
    for p in [&r.optimal, &r.unconstrained] {
        assert!(p.reached_goal, "{}", p.name);
        assert_eq!(p.steps, 18, "{}", p.name);
    }
    assert!(r.cells_differing >= 2, "{}", r.cells_differing);
    // Ignoring the fronthaul costs return under the limited scene's objective (the optimum
    // is exact: the relative tolerance of the study's comparisons, 1e-6).
    let loss = r.optimal.expected_return - r.unconstrained.expected_return;
    assert!(
        loss > 1e-6 * r.optimal.expected_return.abs(),
        "{} vs {}",
        r.optimal.expected_return,
        r.unconstrained.expected_return
    );
    // What an engineer expects: the fronthaul-limited flight keeps closer to the tower and
    // spends fewer cells where the fronthaul binds.
    let (d_opt, d_free) = r.mean_tower_distance_m;
    assert!(d_opt < d_free, "{d_opt} m vs {d_free} m");
    assert!(
        r.binding_cells.0 <= r.binding_cells.1,
        "{:?}",
        r.binding_cells
    );
}
