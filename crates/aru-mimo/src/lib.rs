//! The MIMO relay link of the aerial radio unit (docs/model.md §5; paper eq. 6; Heath et al. 2016).
//!
//! * [`array`]: half-wavelength ULA and URA steering vectors;
//! * [`channel`]: i.i.d. Rayleigh and the narrowband geometric channel (L paths, the first
//!   along the line of sight, Rician K-factor in LoS);
//! * [`capacity`]: equal-power log-det capacity, water-filling, Monte Carlo ergodic and outage
//!   capacity (parallel, bit-identical whatever the thread count), the fronthaul ergodic rate;
//! * [`modulation`]: Gray-coded QPSK and 16-QAM with unit average energy;
//! * [`relay`]: the signal chain UE -> nonlinear UAV receiver -> relay gain -> CU;
//! * [`receiver`]: zero-forcing, LMMSE (known channel and from pilots) and the MLP equaliser
//!   (candle, trained with Adam on pilots);
//! * [`sim`]: SER, BER, EVM and achievable rate of each receiver on the same symbols;
//! * [`special`]: the exponential integral E1 and the Gaussian Q function (test oracles).
//!
//! Row-vector convention throughout: a transmitted vector `x` is `1 x N_t`, a channel is
//! `N_t x N_r`, and `y = x H`. No file or terminal I/O; every random draw comes from an RNG
//! passed in, or, for parallel Monte Carlo, from one RNG per fixed chunk seeded from
//! `(seed, chunk index)`.

pub mod array;
pub mod capacity;
pub mod channel;
pub mod modulation;
pub mod receiver;
pub mod relay;
pub mod sim;
pub mod special;

use thiserror::Error;

/// Complex numbers in double precision.
pub type C64 = num_complex::Complex64;
/// A dense complex matrix (column-major, nalgebra).
pub type CMatrix = nalgebra::DMatrix<C64>;

pub use array::Array;
pub use capacity::{
    CapacityRow, CapacitySpec, Estimate, FronthaulSpec, LargeScale, capacity_equal_power_bps_hz,
    fronthaul_ergodic_bps_hz, monte_carlo_capacity, water_filling_bps_hz,
};
pub use channel::{ChannelModel, GeometricChannel};
pub use modulation::Modulation;
pub use receiver::{Mlp, MlpSpec, ReceiverKind};
pub use relay::{Nonlinearity, RelaySpec};
pub use sim::{PointResult, ReceiverMetrics, SimSpec, simulate_point};

/// Errors of the MIMO link, naming the offending parameter.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MimoError {
    /// A parameter is out of its allowed range.
    #[error("{name} = {value} is out of range: {allowed}")]
    OutOfRange {
        /// The parameter.
        name: &'static str,
        /// Its value, as text.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// Antenna counts that a receiver or model cannot work with.
    #[error("{0}")]
    Antennas(String),
    /// A stored MLP could not be read.
    #[error("MLP weights: {0}")]
    Weights(String),
    /// The machine-learning backend failed.
    #[error("MLP backend: {0}")]
    Backend(String),
}

impl MimoError {
    pub(crate) fn range(
        name: &'static str,
        value: impl ToString,
        allowed: impl Into<String>,
    ) -> Self {
        Self::OutOfRange {
            name,
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

impl From<candle_core::Error> for MimoError {
    fn from(e: candle_core::Error) -> Self {
        Self::Backend(e.to_string())
    }
}
