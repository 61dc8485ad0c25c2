//! One evaluation of the access link's air-to-ground path loss under `[radio]` (`aru
//! pathloss`, docs/model.md §2): the environment `radio.access_environment`, the carrier
//! `radio.fc_hz` and the LoS form `radio.los_model`.

use aru_config::Valid;
use aru_radio::{A2gModel, PathLoss};

/// A path loss with an intermediate that is not finite (coordinates too large for the
/// squares of the distances).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the path loss between --uav {uav:?} and --ground {ground:?} is not finite: {out:?}")]
pub struct NotFinite {
    /// The UAV's position, m.
    pub uav: [f64; 3],
    /// The ground point, m.
    pub ground: [f64; 3],
    /// What was computed.
    pub out: PathLoss,
}

/// The access model of a configuration.
pub fn access_model(valid: &Valid) -> A2gModel {
    let r = &valid.spec().radio;
    A2gModel::new(
        valid.environment(r.access_environment),
        r.fc_hz,
        r.los_model.probabilistic(),
    )
}

/// The access path loss between the UAV at `uav` and the ground point `ground` (metres),
/// with every intermediate (distance, elevation, LoS probability, free-space part).
pub fn access_pathloss(
    valid: &Valid,
    uav: [f64; 3],
    ground: [f64; 3],
) -> Result<PathLoss, NotFinite> {
    let out = access_model(valid).evaluate(uav, ground);
    let all_finite = [
        out.distance_m,
        out.horizontal_m,
        out.elevation_deg,
        out.p_los,
        out.fspl_db,
        out.path_loss_db,
    ]
    .iter()
    .all(|v| v.is_finite());
    if all_finite {
        Ok(out)
    } else {
        Err(NotFinite { uav, ground, out })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_configured_model_is_evaluated_and_checked() {
        let v = aru_config::load(&[], &[]).unwrap();
        let p = access_pathloss(&v, [0.0, 0.0, 150.0], [150.0, 0.0, 0.0]).unwrap();
        assert!((p.elevation_deg - 45.0).abs() < 1e-9);
        assert!((p.horizontal_m - 150.0).abs() < 1e-9);
        assert!(p.path_loss_db >= p.fspl_db);
        assert_eq!(
            p,
            access_model(&v).evaluate([0.0, 0.0, 150.0], [150.0, 0.0, 0.0])
        );
        let e = access_pathloss(&v, [0.0, 0.0, 1e300], [0.0, 0.0, -1e300]).unwrap_err();
        assert!(
            e.to_string().starts_with("the path loss between --uav "),
            "{e}"
        );
    }
}
