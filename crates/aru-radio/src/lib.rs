//! Radio model of the aerial radio unit (docs/model.md §2, §3, §5).
//!
//! * [`propagation`]: free-space loss, elevation angle, LoS probability and the
//!   air-to-ground (A2G) mean path loss of Al-Hourani et al., with environment presets.
//! * [`table`]: the A2G path loss tabulated over horizontal distance at one height
//!   difference (piecewise cubic, no transcendental call per evaluation).
//! * [`budget`]: thermal noise, dB/linear conversions, SINR with interferers, Shannon rate.
//! * [`rate_table`]: the Shannon rate of an SNR in dB, tabulated (cubic Hermite, 1e-9).
//! * [`logdistance`]: the log-distance path loss with an NLoS excess, and a user's rate.
//! * [`fronthaul_map`]: [`FronthaulRateMap`], a fronthaul rate given on a grid of positions
//!   times altitude levels (aru-mimo computes the nodes), interpolated for per-step queries.
//!
//! This crate knows nothing of reinforcement learning, files or terminals. Every
//! quantity carries its unit in its name (`_db`, `_dbm`, `_m`, `_hz`, `_deg`).

pub mod budget;
pub mod fronthaul_map;
pub mod logdistance;
pub mod propagation;
pub mod rate_table;
pub mod table;

pub use budget::{
    db_to_linear, dbm_to_mw, linear_to_db, mw_to_dbm, shannon_rate_bps_hz, sinr_db, sinr_linear,
    thermal_noise_dbm,
};
pub use fronthaul_map::{FronthaulGrid, FronthaulMapError, FronthaulNode, FronthaulRateMap};
pub use logdistance::{LogDistance, dbm_to_w, user_rate_bps_hz};
pub use propagation::{
    A2gModel, Environment, EnvironmentName, LosModel, PathLoss, SPEED_OF_LIGHT_MPS,
};
pub use rate_table::{RateTable, shannon_rate_of_db};
pub use table::{PathLossTable, TableError};
