//! The rotary-wing power model at one speed, with the maximum-endurance and maximum-range
//! speeds (docs/model.md §9).

use crate::error::ExperimentError;
use aru_config::Valid;
use aru_params::num;
use aru_uav::energy::PowerModel;
use serde::Serialize;

/// What `aru energy` prints.
#[derive(Debug, Clone, Serialize)]
pub struct EnergyReport {
    /// The speed evaluated, m/s.
    pub speed_mps: f64,
    /// Propulsion power at that speed, W.
    pub power_w: f64,
    /// Energy per metre at that speed, J/m (null in hover).
    pub energy_j_per_m: Option<f64>,
    /// Power in hover, `P0 + Pi`, W.
    pub hover_power_w: f64,
    /// Speed of least power, m/s.
    pub max_endurance_speed_mps: f64,
    /// Power at that speed, W.
    pub max_endurance_power_w: f64,
    /// Speed of least energy per metre, m/s.
    pub max_range_speed_mps: f64,
    /// Energy per metre at that speed, J/m.
    pub max_range_energy_j_per_m: f64,
    /// The model's parameters.
    pub model: PowerModel,
}

/// The power model of `[energy]` at `speed_mps` (hover allowed), default `uav.speed_mps`.
/// `flag` names the speed's origin in errors.
pub fn energy_report(
    valid: &Valid,
    speed_mps: Option<f64>,
    flag: &str,
) -> Result<EnergyReport, ExperimentError> {
    let model = valid.power_model();
    let speed_mps = speed_mps.unwrap_or(valid.spec().uav.speed_mps);
    let max = model.u_tip_mps;
    if !(speed_mps.is_finite() && (0.0..=max).contains(&speed_mps)) {
        return Err(ExperimentError::param_hint(
            flag,
            format!(
                "{} is out of range; allowed [0, {}] m/s (energy.u_tip_mps)",
                num(speed_mps),
                num(max)
            ),
            "e.g. --speed-mps 20",
        ));
    }
    let ve = model.max_endurance_speed_mps();
    let vr = model.max_range_speed_mps();
    Ok(EnergyReport {
        speed_mps,
        power_w: model.power_w(speed_mps),
        energy_j_per_m: (speed_mps > 0.0).then(|| model.energy_per_m_j(speed_mps)),
        hover_power_w: model.hover_power_w(),
        max_endurance_speed_mps: ve,
        max_endurance_power_w: model.power_w(ve),
        max_range_speed_mps: vr,
        max_range_energy_j_per_m: model.energy_per_m_j(vr),
        model,
    })
}
