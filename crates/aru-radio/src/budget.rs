//! Link budget (docs/model.md §3; paper eq. 1-2): noise, SINR with interferers, Shannon rate.

/// Thermal noise power in dBm: `-174 dBm/Hz + 10 log10(B) + NF`.
#[inline]
pub fn thermal_noise_dbm(bandwidth_hz: f64, noise_figure_db: f64) -> f64 {
    -174.0 + 10.0 * bandwidth_hz.log10() + noise_figure_db
}

/// dB to a linear power ratio.
#[inline]
pub fn db_to_linear(db: f64) -> f64 {
    10f64.powf(db / 10.0)
}

/// Linear power ratio to dB.
#[inline]
pub fn linear_to_db(linear: f64) -> f64 {
    10.0 * linear.log10()
}

/// dBm to milliwatts.
#[inline]
pub fn dbm_to_mw(dbm: f64) -> f64 {
    db_to_linear(dbm)
}

/// Milliwatts to dBm.
#[inline]
pub fn mw_to_dbm(mw: f64) -> f64 {
    linear_to_db(mw)
}

/// Linear SINR: signal over noise plus the sum of the interferers, all in dBm.
pub fn sinr_linear(signal_dbm: f64, interferers_dbm: &[f64], noise_dbm: f64) -> f64 {
    let denom_mw =
        dbm_to_mw(noise_dbm) + interferers_dbm.iter().map(|&i| dbm_to_mw(i)).sum::<f64>();
    dbm_to_mw(signal_dbm) / denom_mw
}

/// SINR in dB: signal over noise plus the sum of the interferers, all in dBm.
pub fn sinr_db(signal_dbm: f64, interferers_dbm: &[f64], noise_dbm: f64) -> f64 {
    linear_to_db(sinr_linear(signal_dbm, interferers_dbm, noise_dbm))
}

/// Shannon spectral efficiency `log2(1 + SINR)` in bit/s/Hz for a linear SINR.
#[inline]
pub fn shannon_rate_bps_hz(sinr_linear: f64) -> f64 {
    sinr_linear.ln_1p() / std::f64::consts::LN_2
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn noise_floor() {
        // 10 MHz, NF 7 dB: -174 + 70 + 7 = -97 dBm.
        assert!((thermal_noise_dbm(10e6, 7.0) - -97.0).abs() < 1e-12);
        assert!((thermal_noise_dbm(1.0, 0.0) - -174.0).abs() < 1e-12);
    }

    #[test]
    fn sinr_hand_values() {
        // No interferers: SNR = signal - noise.
        assert!((sinr_db(-60.0, &[], -97.0) - 37.0).abs() < 1e-12);
        // Interferer equal to noise halves the SINR: -3.0103 dB.
        let s = sinr_db(-90.0, &[-97.0], -97.0);
        assert!((s - (7.0 - 10.0 * 2f64.log10())).abs() < 1e-12, "{s}");
        // Two equal interferers far above noise: ~ signal - interferer - 3.01 dB.
        let s = sinr_db(-50.0, &[-60.0, -60.0], -200.0);
        assert!((s - (10.0 - 10.0 * 2f64.log10())).abs() < 1e-9, "{s}");
    }

    #[test]
    fn rate_hand_values() {
        assert!((shannon_rate_bps_hz(1.0) - 1.0).abs() < 1e-15);
        assert!((shannon_rate_bps_hz(3.0) - 2.0).abs() < 1e-15);
        assert!((shannon_rate_bps_hz(1023.0) - 10.0).abs() < 1e-12);
        assert_eq!(shannon_rate_bps_hz(0.0), 0.0);
    }

    proptest! {
        #[test]
        fn rate_increases_in_sinr(a in 0.0f64..1e6, d in 1e-6f64..1e3) {
            prop_assert!(shannon_rate_bps_hz(a + d) > shannon_rate_bps_hz(a));
        }

        #[test]
        fn db_round_trip(x in -200.0f64..200.0) {
            prop_assert!((linear_to_db(db_to_linear(x)) - x).abs() < 1e-9);
        }
    }
}
