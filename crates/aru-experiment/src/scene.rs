//! The one scene builder every command uses: the layout drawn from its own random stream
//! (`nodes.layout_seed`), the radio of `[radio]`, and, with `radio.fronthaul_model =
//! "mimo-ergodic"`, the MIMO fronthaul rates precomputed from `mimo.seed`.

use crate::check::Valid;
use crate::error::ExperimentError;
use crate::rng::{Stream, stream_rng};
use crate::spec::FronthaulModel;
use aru_mimo::capacity::{FronthaulSpec, chunk_rng, fronthaul_ergodic_bps_hz};
use aru_uav::scene::Scene;
use rayon::prelude::*;

/// The scene of a checked configuration.
pub fn build_scene(valid: &Valid) -> Result<Scene, ExperimentError> {
    let s = valid.spec();
    let mut scene = Scene::new(
        &valid.scene_spec(),
        &mut stream_rng(s.nodes.layout_seed, Stream::Layout),
    );
    if s.radio.fronthaul_model == FronthaulModel::MimoErgodic {
        let rates = fronthaul_rate_table(valid, &scene, s.mimo.seed)?;
        // One rate per sub-region by construction.
        scene.set_fronthaul_rates(rates);
    }
    Ok(scene)
}

/// One ergodic MIMO fronthaul rate per sub-region (bit/s/Hz, row-major): the UAV at each
/// sub-region centre at `uav.altitude_m`, associated with the tower of lowest path loss, a
/// `uav.tx_antennas` ULA to the tower's `array_rows x array_cols` URA over the geometric
/// channel of `[mimo]` (`paths`, `rician_k_db`, `large_scale`), `mimo.fronthaul_trials` draws,
/// LoS drawn with the fronthaul A2G `P_LoS`. Sub-region `i` draws from the RNG `(seed, i)`, so
/// the table does not depend on the thread count.
pub fn fronthaul_rate_table(
    valid: &Valid,
    scene: &Scene,
    seed: u64,
) -> Result<Vec<f64>, ExperimentError> {
    let s = valid.spec();
    let m = &s.mimo;
    let spec = FronthaulSpec {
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
    };
    let layout = &scene.layout;
    let h = s.uav.altitude_m;
    (0..layout.subregions())
        .into_par_iter()
        .map(|i| {
            let c = layout.subregion_centre(i);
            let uav = [c[0], c[1], h];
            let (tower, _) = scene.fronthaul(uav);
            let mut rng = chunk_rng(seed, i as u64);
            fronthaul_ergodic_bps_hz(&spec, uav, layout.towers_m[tower], &mut rng)
                .map(|e| e.mean)
                .map_err(ExperimentError::Fronthaul)
        })
        .collect()
}
