//! The UAV itself: `[uav]` (altitude and its range, speed, antennas, transmit power, the
//! in-cell offset of the served position), and what a scenario needs of it to fly.

use crate::energy::PowerModel;
use aru_params::{Checks, FieldError, Section};
use serde::{Deserialize, Serialize};

/// `[uav]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UavParams {
    /// Flight altitude, m.
    pub altitude_m: f64,
    /// Lowest allowed altitude, m.
    pub min_altitude_m: f64,
    /// Highest allowed altitude, m.
    pub max_altitude_m: f64,
    /// Cruise speed, m/s.
    pub speed_mps: f64,
    /// Fronthaul transmit power, dBm.
    pub tx_power_dbm: f64,
    /// Receive antennas (access).
    pub rx_antennas: usize,
    /// Transmit antennas (fronthaul).
    pub tx_antennas: usize,
    /// Half-width of the in-cell position offset, m.
    pub serve_offset_m: f64,
}

impl Section for UavParams {
    type Checked = ();
    fn check(&self) -> Result<(), Vec<FieldError>> {
        let mut c = Checks::new();
        c.range("min_altitude_m", self.min_altitude_m, 1.0, 10_000.0, " m");
        c.range(
            "max_altitude_m",
            self.max_altitude_m,
            self.min_altitude_m.max(1.0),
            10_000.0,
            " m (at least uav.min_altitude_m)",
        );
        c.range(
            "altitude_m",
            self.altitude_m,
            self.min_altitude_m,
            self.max_altitude_m,
            " m (uav.min_altitude_m to uav.max_altitude_m)",
        );
        c.positive("speed_mps", self.speed_mps, " m/s");
        c.range("tx_power_dbm", self.tx_power_dbm, -50.0, 60.0, " dBm");
        c.count("rx_antennas", self.rx_antennas, 1, 64);
        c.count("tx_antennas", self.tx_antennas, 1, 64);
        c.range("serve_offset_m", self.serve_offset_m, 0.0, 1.0e6, " m");
        c.finish(|| ())
    }
}

/// What a scenario needs of the UAV to fly: its altitude (2-D flights), cruise speed, in-cell
/// offset and power model, from checked `[uav]` and `[energy]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UavFlight {
    /// Flight altitude, m (`uav.altitude_m`).
    pub altitude_m: f64,
    /// Cruise speed, m/s.
    pub speed_mps: f64,
    /// Half-width of the in-cell position offset, m.
    pub serve_offset_m: f64,
    /// The rotary-wing power model.
    pub power: PowerModel,
}

impl UavFlight {
    /// The flight of checked `[uav]` and `[energy]` sections.
    pub fn new(uav: &UavParams, power: &PowerModel) -> Self {
        Self {
            altitude_m: uav.altitude_m,
            speed_mps: uav.speed_mps,
            serve_offset_m: uav.serve_offset_m,
            power: *power,
        }
    }
}
