//! The MIMO relay link of the aerial radio unit (docs/model.md §5; paper eq. 6; Heath et al. 2016).
//!
//! * [`array`](mod@array): half-wavelength ULA and URA steering vectors;
//! * [`channel`]: i.i.d. Rayleigh and the narrowband geometric channel (L paths, the first
//!   along the line of sight, Rician K-factor in LoS);
//! * [`capacity`]: equal-power log-det capacity, water-filling, Monte Carlo ergodic and outage
//!   capacity (parallel, bit-identical whatever the thread count), the fronthaul ergodic rate;
//! * [`fronthaul`]: [`fronthaul::build_map`], the ergodic fronthaul rate on a grid of
//!   positions times altitude levels, into an [`aru_radio::FronthaulRateMap`] (interpolated,
//!   for per-step queries);
//! * [`modulation`]: Gray-coded QPSK and 16-QAM with unit average energy, their AWGN SER and
//!   mutual information (the constellation-limited rate);
//! * [`relay`]: the signal chain UE -> UAV receiver amplifier (Rapp by default, third-order
//!   held at its peak, the paper-literal offset, or none) -> relay gain -> CU;
//! * [`receiver`]: zero-forcing, LMMSE (known channel and from pilots) and the MLP equaliser
//!   (candle, trained with Adam on pilots);
//! * [`sim`]: SER, BER, EVM, the unbiased post-equaliser SINR and the Gaussian-input and
//!   constellation-limited rates of each receiver on the same symbols, with every pair whose
//!   SINR order contradicts its SER order flagged and explained;
//! * [`special`]: the exponential integral E1 and the Gaussian Q function (test oracles), and
//!   the Gauss-Hermite rule.
//!
//! Row-vector convention throughout: a transmitted vector `x` is `1 x N_t`, a channel is
//! `N_t x N_r`, and `y = x H`. No file or terminal I/O; every random draw comes from an RNG
//! passed in, or, for parallel Monte Carlo, from one RNG per fixed chunk seeded from
//! `(seed, chunk index)`.

pub mod array;
pub mod capacity;
pub mod channel;
pub mod fronthaul;
pub mod modulation;
pub mod params;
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
pub use fronthaul::FronthaulMapSpec;
pub use modulation::Modulation;
pub use receiver::{Mlp, MlpSpec, ReceiverKind};
pub use relay::{
    Amplifier, DEFAULT_INPUT_BACKOFF_DB, DEFAULT_RAPP_SMOOTHNESS, Nonlinearity, RelaySpec,
    third_order_beta_at_backoff,
};
pub use sim::{
    OrderException, OrderReason, PairedDifference, PointResult, ReceiverMetrics, SerComparison,
    SimSpec, StreamMetrics, paired_ser_difference, simulate_point,
};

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
    /// This build cannot train an MLP equaliser (aru-mimo without its `mlp` feature).
    #[error(
        "this build has no MLP equaliser (feature `mlp` of aru-mimo; the `aru` command line enables it): use another receiver or load a trained MLP"
    )]
    NoMlp,
    /// Node data that does not fit its fronthaul map's grid.
    #[error("fronthaul rate map: {0}")]
    Map(#[from] aru_radio::FronthaulMapError),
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

#[cfg(feature = "mlp")]
impl From<candle_core::Error> for MimoError {
    fn from(e: candle_core::Error) -> Self {
        Self::Backend(e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;
    use serde::de::value::{Error, StrDeserializer};

    fn from_str<'a, T: Deserialize<'a>>(name: &'a str) -> Result<T, Error> {
        T::deserialize(StrDeserializer::<Error>::new(name))
    }

    #[test]
    fn config_enums_deserialise_from_their_names() {
        for n in Nonlinearity::NAMES {
            assert_eq!(
                from_str::<Nonlinearity>(n).ok(),
                Nonlinearity::from_name(n),
                "{n}"
            );
            assert!(Nonlinearity::from_name(n).is_some());
        }
        assert_eq!(
            from_str::<Nonlinearity>("rapp").unwrap(),
            Nonlinearity::Rapp
        );
        assert_eq!(
            from_str::<Nonlinearity>("none").unwrap(),
            Nonlinearity::None
        );
        assert!(from_str::<Nonlinearity>("Rapp").is_err());
        for n in Modulation::NAMES {
            assert_eq!(
                from_str::<Modulation>(n).ok(),
                Modulation::from_name(n),
                "{n}"
            );
        }
        for n in ReceiverKind::NAMES {
            assert_eq!(
                from_str::<ReceiverKind>(n).ok(),
                ReceiverKind::from_name(n),
                "{n}"
            );
        }
        assert_eq!(from_str::<LargeScale>("mean").unwrap(), LargeScale::Mean);
        assert_eq!(
            from_str::<LargeScale>("conditional").unwrap(),
            LargeScale::Conditional
        );
    }
}
