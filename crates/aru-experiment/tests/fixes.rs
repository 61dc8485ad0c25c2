//! Bugs fixed with the experiment library, each with the test that failed before the fix.

use aru_config::load;
use aru_experiment::map::compute_map;
use aru_experiment::scene::build_scene;

fn fronthaul_rates(sets: &[&str]) -> Vec<f64> {
    let mut all: Vec<String> = vec![
        "radio.fronthaul_model=mimo-ergodic".into(),
        "mimo.fronthaul_trials=200".into(),
    ];
    all.extend(sets.iter().map(|s| s.to_string()));
    let scene = build_scene(&load(&[], &all).expect("config")).expect("scene");
    let mut v = Vec::new();
    for i in 0..scene.layout.subregions() {
        let c = scene.layout.subregion_centre(i);
        v.push(scene.metrics([c[0], c[1], 150.0]).fronthaul_rate_bps_hz);
    }
    v
}

/// The MIMO fronthaul table was seeded from `nodes.layout_seed`; it follows `mimo.seed`.
#[test]
fn the_mimo_fronthaul_table_follows_mimo_seed() {
    let a = fronthaul_rates(&["mimo.seed=1", "nodes.layout_seed=1"]);
    assert_ne!(a, fronthaul_rates(&["mimo.seed=2", "nodes.layout_seed=1"]));
    // The table does not depend on the cluster layout (sub-region centres and towers only).
    assert_eq!(a, fronthaul_rates(&["mimo.seed=1", "nodes.layout_seed=2"]));
}

/// `aru map` built its scene without the configured fronthaul model; one builder now serves
/// every command, so the objective map follows `mimo-ergodic` (the paper's sum form, where
/// the fronthaul rate enters everywhere; under `min` the access link is the bottleneck).
#[test]
fn the_objective_map_uses_the_configured_fronthaul_model() {
    let map = |model: &str| {
        let v = load(
            &[],
            &[
                format!("radio.fronthaul_model={model}"),
                "radio.objective=paper-sum".into(),
                "map.metric=objective".into(),
                "map.resolution_m=40".into(),
                "mimo.fronthaul_trials=200".into(),
            ],
        )
        .expect("config");
        compute_map(&v).expect("map").sampled.values
    };
    let (scalar, mimo) = (map("scalar"), map("mimo-ergodic"));
    assert_eq!(scalar.len(), mimo.len());
    assert!(
        scalar
            .iter()
            .zip(&mimo)
            .any(|(a, b)| a.to_bits() != b.to_bits()),
        "the objective must change with the fronthaul model"
    );
}

/// A section's error is named by its own key, prefixed by the configuration layer from the
/// section's local field name (no table maps field names back to keys): the up/down MDP's
/// columns are `updown.columns`, the gridworld's `grid.cells_x`.
#[test]
fn section_errors_name_their_own_keys() {
    for (set, key) in [
        ("updown.columns=1", "updown.columns"),
        ("grid.cells_x=1", "grid.cells_x"),
        ("updown.p_slip=2", "updown.p_slip"),
        ("radio.custom.a=-1", "radio.custom.a"),
        ("energy.v0_mps=0", "energy.v0_mps"),
    ] {
        let e = load(&[], &[set.to_string()]).unwrap_err();
        assert_eq!(e.problems[0].key.as_deref(), Some(key), "{set}: {e}");
        assert!(
            e.to_string()
                .contains(&format!("config key `{key}` (set in --set {set})"))
        );
    }
}
