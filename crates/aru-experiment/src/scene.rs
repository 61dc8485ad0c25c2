//! The one scene builder every command uses: the layout drawn from its own random stream
//! (`nodes.layout_seed`), the radio of `[radio]`, and, with `radio.fronthaul_model =
//! "mimo-ergodic"`, the MIMO fronthaul rate map precomputed from `mimo.seed`.
//!
//! The map ([`aru_radio::FronthaulRateMap`], built by [`aru_mimo::fronthaul::build_map`])
//! holds the ergodic rate of the geometric channel at the nodes of a grid over the whole area
//! (spacing at most `mimo.fronthaul_spacing_m`) at each altitude level
//! ([`fronthaul_levels_m`]); the scene reads it at the UAV's position, bilinear in `x, y` and
//! exact at a level. By default the levels are every altitude the configuration flies, so the
//! map never interpolates in altitude for a configured flight; its accuracy against direct
//! Monte Carlo is stated in docs/model.md §5 and tested in `tests/fronthaul.rs`.

use crate::error::ExperimentError;
use crate::rng::{Stream, stream_rng};
use aru_config::Valid;
use aru_config::fronthaul::{fronthaul_levels_m, fronthaul_nodes_along};
use aru_mimo::FronthaulMapSpec;
use aru_mimo::capacity::FronthaulSpec;
use aru_mimo::fronthaul::build_map;
use aru_uav::scene::Scene;
use aru_uav::scene::{FronthaulModel, LosChoice};
use std::sync::Arc;

/// The scene of a checked configuration.
pub fn build_scene(valid: &Valid) -> Result<Scene, ExperimentError> {
    let s = valid.spec();
    let mut scene = Scene::new(
        &valid.scene_spec(),
        &mut stream_rng(s.nodes.layout_seed, Stream::Layout),
    );
    if let Some(city) = valid.city() {
        let c = &city.scene;
        scene.place(
            c.clusters
                .iter()
                .map(|k| [k.xy_m[0], k.xy_m[1], k.height_m.unwrap_or(s.nodes.height_m)])
                .collect(),
            c.clusters
                .iter()
                .map(|k| k.tx_power_dbm.unwrap_or(s.nodes.tx_power_dbm))
                .collect(),
            c.towers
                .iter()
                .map(|t| {
                    [
                        t.xy_m[0],
                        t.xy_m[1],
                        t.height_m.unwrap_or(s.towers.height_m),
                    ]
                })
                .collect(),
        );
        scene.set_city(
            city.scene.clone(),
            s.radio.los_model == LosChoice::Geometric,
        );
    }
    if s.radio.fronthaul_model == FronthaulModel::MimoErgodic {
        let map = build_map(&fronthaul_map_spec(valid, &scene), s.mimo.seed)
            .map_err(ExperimentError::Fronthaul)?;
        scene.set_fronthaul_map(Arc::new(map));
    }
    Ok(scene)
}

/// The fronthaul rate map of a checked configuration over `scene`: nodes over
/// `[0, area.x_m] x [0, area.y_m]`, spacing at most `mimo.fronthaul_spacing_m`, at
/// [`fronthaul_levels_m`], each node on the tower of lowest mean path loss; a `uav.tx_antennas`
/// ULA to the tower's `array_rows x array_cols` URA over the geometric channel of `[mimo]`
/// (`paths`, `rician_k_db`, `large_scale`), LoS drawn with the fronthaul A2G `P_LoS`,
/// `mimo.fronthaul_trials` draws per node.
pub fn fronthaul_map_spec(valid: &Valid, scene: &Scene) -> FronthaulMapSpec {
    let s = valid.spec();
    let m = &s.mimo;
    FronthaulMapSpec {
        link: FronthaulSpec {
            model: *scene.fronthaul_model(),
            tx_power_dbm: s.uav.tx_power_dbm,
            noise_dbm: scene.noise_dbm(),
            uav_antennas: s.uav.tx_antennas,
            tower_rows: s.towers.array_rows,
            tower_cols: s.towers.array_cols,
            paths: m.paths,
            k_factor_db: m.rician_k_db,
            trials: m.fronthaul_trials,
            large_scale: m.large_scale,
        },
        towers_m: scene.layout.towers_m.clone(),
        x_m: [0.0, s.area.x_m],
        y_m: [0.0, s.area.y_m],
        nx: fronthaul_nodes_along(s.area.x_m, m.fronthaul_spacing_m),
        ny: fronthaul_nodes_along(s.area.y_m, m.fronthaul_spacing_m),
        altitudes_m: fronthaul_levels_m(s),
    }
}
