//! The log-distance path loss with a LoS/NLoS excess (docs/model.md §11): the channel of the
//! mission scenarios published with a grid and a few ground users (Bayerlein et al. 2018, as
//! implemented in cfoh/UAV-Trajectory-Optimization), beside Al-Hourani's A2G model.
//!
//! `PL(d) = L0 + 10 n log10(d / d0) + (NLoS ? eta_nlos : 0)` dB, or as a linear gain
//! `g(d) = 10^(-L0/10) (d / d0)^(-n) beta`, `beta = 10^(-eta_nlos/10)` in NLoS and 1 in LoS.
//! The gain is computed in the linear form (one `powf` of the distance), which is how the
//! published code computes it, so the two agree to the last bit where their constants do.

use serde::{Deserialize, Serialize};

/// A log-distance path loss: reference loss at a reference distance, an exponent and an
/// excess loss in NLoS.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogDistance {
    /// Loss at the reference distance, dB.
    pub ref_loss_db: f64,
    /// Reference distance, m.
    pub ref_distance_m: f64,
    /// Path-loss exponent.
    pub exponent: f64,
    /// Excess loss of a non-line-of-sight link, dB (a shadowing factor `beta = 10^(-x/10)`).
    pub nlos_excess_db: f64,
}

impl LogDistance {
    /// The linear power gain at distance `distance_m` (> 0), LoS or not.
    #[inline]
    pub fn gain(&self, distance_m: f64, los: bool) -> f64 {
        let beta = if los {
            1.0
        } else {
            10f64.powf(-self.nlos_excess_db / 10.0)
        };
        let reference = if self.ref_loss_db == 0.0 {
            1.0
        } else {
            10f64.powf(-self.ref_loss_db / 10.0)
        };
        let ratio = if self.ref_distance_m == 1.0 {
            distance_m
        } else {
            distance_m / self.ref_distance_m
        };
        reference * ratio.powf(-self.exponent) * beta
    }

    /// The path loss at `distance_m`, dB.
    pub fn path_loss_db(&self, distance_m: f64, los: bool) -> f64 {
        self.ref_loss_db
            + 10.0 * self.exponent * (distance_m / self.ref_distance_m).log10()
            + if los { 0.0 } else { self.nlos_excess_db }
    }
}

/// The Shannon rate `log2(1 + P g / N)` in bit/s/Hz of a link of linear gain `gain` with
/// transmit power `tx_power_w` and noise power `noise_w` (both W; the noise may be a density
/// in W/Hz, when the rate is per hertz of a noise-density link).
#[inline]
pub fn user_rate_bps_hz(tx_power_w: f64, gain: f64, noise_w: f64) -> f64 {
    (1.0 + tx_power_w * gain / noise_w).log2()
}

/// dBm to W, as `10^(dBm/10) / 1000`.
#[inline]
pub fn dbm_to_w(dbm: f64) -> f64 {
    10f64.powf(dbm / 10.0) / 1000.0
}

#[cfg(test)]
mod tests {
    use super::*;

    const FREE: LogDistance = LogDistance {
        ref_loss_db: 0.0,
        ref_distance_m: 1.0,
        exponent: 2.0,
        nlos_excess_db: 20.0,
    };

    #[test]
    fn gain_and_loss_agree() {
        for &d in &[1.0, 10.0, 106.0, 1234.5] {
            for los in [true, false] {
                let from_gain = -10.0 * FREE.gain(d, los).log10();
                assert!(
                    (from_gain - FREE.path_loss_db(d, los)).abs() < 1e-11,
                    "{d} {los}"
                );
            }
        }
        // Closed forms: 20 log10(100) = 40 dB in LoS, +20 dB in NLoS.
        assert!((FREE.path_loss_db(100.0, true) - 40.0).abs() < 1e-12);
        assert!((FREE.path_loss_db(100.0, false) - 60.0).abs() < 1e-12);
        assert_eq!(FREE.gain(100.0, true), 1e-4);
        let m = LogDistance {
            ref_loss_db: 30.0,
            ref_distance_m: 10.0,
            exponent: 3.5,
            nlos_excess_db: 10.0,
        };
        // At the reference distance the loss is the reference loss.
        assert!((m.path_loss_db(10.0, true) - 30.0).abs() < 1e-12);
        assert!((-10.0 * m.gain(100.0, false).log10() - (30.0 + 35.0 + 10.0)).abs() < 1e-10);
    }

    #[test]
    fn rate_closed_form() {
        // 15 dBm over 40 dB against -174 dBm/Hz: SNR = 10^((15 - 40 + 174) / 10).
        let snr = 10f64.powf(14.9);
        let r = user_rate_bps_hz(dbm_to_w(15.0), FREE.gain(100.0, true), dbm_to_w(-174.0));
        assert!((r - (1.0 + snr).log2()).abs() < 1e-12, "{r}");
        assert_eq!(user_rate_bps_hz(1.0, 0.0, 1.0), 0.0);
    }
}
