//! The Shannon rate of an SNR in dB, `log2(1 + 10^(snr_db / 10))`, tabulated: a cubic
//! Hermite piece per 1/8 dB from [`RateTable::LO_DB`] to [`RateTable::HI_DB`], with the
//! exact value and slope at every node, so a per-step rate costs a multiply-add chain
//! instead of an exponential and a logarithm. Outside the range the exact formula is used.
//!
//! With `u = snr_db ln(10) / 10`, the rate is `softplus(u) / ln 2`, whose fourth derivative
//! in `snr_db` is at most `(ln 10 / 10)^4 * 0.125 / ln 2 < 5.1e-4`; the Hermite error bound
//! `h^4 / 384` times that is below `4e-10` bit/s/Hz at `h = 1/8` dB.

use crate::budget::shannon_rate_bps_hz;
use std::sync::LazyLock;

/// The table shared by every user, built on first use (1,040 segments, 33 KB).
static TABLE: LazyLock<RateTable> = LazyLock::new(RateTable::new);

/// `log2(1 + 10^(snr_db / 10))`, from the shared table inside its range, exactly outside.
#[inline]
pub fn shannon_rate_of_db(snr_db: f64) -> f64 {
    TABLE.rate_bps_hz(snr_db)
}

/// The tabulated Shannon rate (see the module docs).
#[derive(Debug, Clone)]
pub struct RateTable {
    /// Per segment `[c0, c1, c2, c3]` of `c0 + t (c1 + t (c2 + t c3))`, `t` in `[0, 1)`.
    coeffs: Vec<[f64; 4]>,
}

impl RateTable {
    /// Lowest tabulated SNR, dB (below it the rate is under 0.0015 bit/s/Hz).
    pub const LO_DB: f64 = -30.0;
    /// Highest tabulated SNR, dB.
    pub const HI_DB: f64 = 100.0;
    /// Segments per dB.
    const PER_DB: f64 = 8.0;
    /// The accuracy bound the tests assert, bit/s/Hz (the Hermite bound is 4e-10).
    pub const MAX_ERROR_BPS_HZ: f64 = 1e-9;

    /// Builds the table: `(HI_DB - LO_DB) * 8` segments.
    pub fn new() -> Self {
        let n = ((Self::HI_DB - Self::LO_DB) * Self::PER_DB) as usize;
        let h = 1.0 / Self::PER_DB;
        let value = |x: f64| shannon_rate_bps_hz(10f64.powf(x / 10.0));
        // d/dx log2(1 + 10^(x/10)) = (ln 10 / 10) / ln 2 * s / (1 + s), s = 10^(x/10).
        let slope = |x: f64| {
            let s = 10f64.powf(x / 10.0);
            std::f64::consts::LN_10 / 10.0 / std::f64::consts::LN_2 * s / (1.0 + s)
        };
        let coeffs = (0..n)
            .map(|i| {
                let (x0, x1) = (Self::LO_DB + i as f64 * h, Self::LO_DB + (i + 1) as f64 * h);
                let (p0, p1) = (value(x0), value(x1));
                let (m0, m1) = (slope(x0) * h, slope(x1) * h);
                [
                    p0,
                    m0,
                    3.0 * (p1 - p0) - 2.0 * m0 - m1,
                    2.0 * (p0 - p1) + m0 + m1,
                ]
            })
            .collect();
        Self { coeffs }
    }

    /// `log2(1 + 10^(snr_db / 10))`, bit/s/Hz.
    #[inline]
    pub fn rate_bps_hz(&self, snr_db: f64) -> f64 {
        let t = (snr_db - Self::LO_DB) * Self::PER_DB;
        // `t < len` is false for NaN too, which takes the exact formula.
        if t >= 0.0 && t < self.coeffs.len() as f64 {
            let i = t as usize;
            let u = t - i as f64;
            let c = &self.coeffs[i];
            c[0] + u * (c[1] + u * (c[2] + u * c[3]))
        } else {
            shannon_rate_bps_hz(10f64.powf(snr_db / 10.0))
        }
    }
}

impl Default for RateTable {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_within_its_bound_of_the_formula_everywhere() {
        let exact = |x: f64| shannon_rate_bps_hz(10f64.powf(x / 10.0));
        let t = RateTable::new();
        let mut worst = 0.0f64;
        // Every segment at 7 interior points and its nodes, and beyond both ends.
        let mut x = RateTable::LO_DB - 5.0;
        while x < RateTable::HI_DB + 5.0 {
            let err = (t.rate_bps_hz(x) - exact(x)).abs();
            worst = worst.max(err);
            x += 1.0 / 64.0 + 1e-7;
        }
        assert!(worst <= RateTable::MAX_ERROR_BPS_HZ, "{worst:e}");
        // Outside the range and at the limits the formula itself.
        for x in [-200.0, -30.0000001, 100.0, 150.0] {
            assert_eq!(t.rate_bps_hz(x), exact(x));
        }
        assert!(t.rate_bps_hz(f64::NAN).is_nan());
        assert_eq!(shannon_rate_of_db(20.0), t.rate_bps_hz(20.0));
        // Monotone, as the formula is: the minimum of two rates is the rate of the smaller SNR.
        let mut prev = t.rate_bps_hz(RateTable::LO_DB);
        let mut x = RateTable::LO_DB;
        while x < RateTable::HI_DB {
            x += 0.01;
            let r = t.rate_bps_hz(x);
            assert!(r >= prev, "{x}");
            prev = r;
        }
    }
}
