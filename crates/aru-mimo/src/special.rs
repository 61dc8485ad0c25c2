//! Special functions: the exponential integral `E1` (for the SISO Rayleigh ergodic capacity)
//! and the Gaussian tail `Q` (for SER in AWGN), closed-form oracles of the tests. (The
//! Student-t quantile of the paired comparison of receivers over frames is statrs', in
//! [`crate::sim`].)

/// Euler–Mascheroni constant.
const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;

/// The exponential integral `E1(x) = int_x^inf e^{-t} / t dt` for `x > 0` (NaN otherwise).
///
/// Power series `-gamma - ln x + sum (-1)^{k+1} x^k / (k k!)` for `x <= 1`, the continued
/// fraction of Numerical Recipes (modified Lentz) above; relative error about 1e-15.
pub fn e1(x: f64) -> f64 {
    if x.is_nan() || x <= 0.0 {
        return f64::NAN;
    }
    if x.is_infinite() {
        return 0.0;
    }
    if x <= 1.0 {
        let mut sum = 0.0;
        let mut term = 1.0; // x^k / k!
        for k in 1..200 {
            term *= x / k as f64;
            let add = term / k as f64;
            sum += if k % 2 == 1 { add } else { -add };
            if add < 1e-17 * sum.abs() {
                break;
            }
        }
        -EULER_GAMMA - x.ln() + sum
    } else {
        // E1(x) = e^{-x} / (x + 1 - 1/(x + 3 - 4/(x + 5 - ...))).
        let tiny = 1e-300;
        let mut b = x + 1.0;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..500 {
            let an = -((i * i) as f64);
            b += 2.0;
            d = 1.0 / (an * d + b);
            c = b + an / c;
            let del = c * d;
            h *= del;
            if (del - 1.0).abs() < 1e-16 {
                break;
            }
        }
        h * (-x).exp()
    }
}

/// The Gaussian tail probability `Q(x) = P(N(0,1) > x) = erfc(x / sqrt 2) / 2`.
#[inline]
pub fn q_function(x: f64) -> f64 {
    0.5 * libm::erfc(x / std::f64::consts::SQRT_2)
}

/// Ergodic capacity of the SISO Rayleigh channel, bit/s/Hz:
/// `E[log2(1 + snr |h|^2)] = log2(e) e^{1/snr} E1(1/snr)` for a linear `snr > 0`.
pub fn siso_rayleigh_ergodic_bps_hz(snr: f64) -> f64 {
    let inv = 1.0 / snr;
    // e^{1/snr} overflows for tiny SNR; the product is finite, use the asymptote there.
    if inv > 700.0 {
        return snr * std::f64::consts::LOG2_E;
    }
    std::f64::consts::LOG2_E * inv.exp() * e1(inv)
}

/// Symbol error rate of Gray QPSK in AWGN at a per-symbol SNR `Es/N0` (linear):
/// `2 Q(sqrt(snr)) - Q(sqrt(snr))^2`.
pub fn qpsk_ser_awgn(snr: f64) -> f64 {
    let q = q_function(snr.sqrt());
    2.0 * q - q * q
}

/// Symbol error rate of square 16-QAM in AWGN at a per-symbol SNR `Es/N0` (linear):
/// `1 - (1 - p)^2 = p (2 - p)` with `p = (3/2) Q(sqrt(snr / 5))` (per-rail error of 4-PAM;
/// the product form keeps its relative precision at small error rates).
pub fn qam16_ser_awgn(snr: f64) -> f64 {
    let p = 1.5 * q_function((snr / 5.0).sqrt());
    p * (2.0 - p)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn e1_published_values() {
        // Abramowitz & Stegun Table 5.1 / DLMF 6.
        assert!(
            rel(e1(1.0), 0.219_383_934_395_520_27) < 1e-14,
            "{}",
            e1(1.0)
        );
        assert!(rel(e1(0.5), 0.559_773_594_776_160_8) < 1e-14, "{}", e1(0.5));
        assert!(rel(e1(0.1), 1.822_923_958_419_390_6) < 1e-14, "{}", e1(0.1));
        assert!(
            rel(e1(2.0), 0.048_900_510_708_061_12) < 1e-13,
            "{}",
            e1(2.0)
        );
        assert!(
            rel(e1(5.0), 0.001_148_295_591_275_325_8) < 1e-13,
            "{}",
            e1(5.0)
        );
        assert!(
            rel(e1(10.0), 4.156_968_929_685_324e-6) < 1e-12,
            "{}",
            e1(10.0)
        );
        assert!(e1(0.0).is_nan() && e1(-1.0).is_nan());
    }

    #[test]
    fn e1_is_continuous_at_the_switch() {
        let a = e1(1.0 - 1e-12);
        let b = e1(1.0 + 1e-12);
        assert!((a - b).abs() < 1e-11);
    }

    #[test]
    fn q_function_values() {
        assert!((q_function(0.0) - 0.5).abs() < 1e-16);
        // Q(1) = 0.158655253931457, Q(3) = 1.349898031630095e-3.
        assert!(rel(q_function(1.0), 0.158_655_253_931_457_05) < 1e-14);
        assert!(rel(q_function(3.0), 1.349_898_031_630_094_6e-3) < 1e-13);
    }

    #[test]
    fn siso_capacity_limits() {
        // High SNR: log2(snr) - gamma log2(e); low SNR: snr log2(e).
        let snr: f64 = 1e6;
        let hi = snr.log2() - EULER_GAMMA * std::f64::consts::LOG2_E;
        assert!(
            (siso_rayleigh_ergodic_bps_hz(snr) - hi).abs() < 1e-4,
            "{}",
            siso_rayleigh_ergodic_bps_hz(snr) - hi
        );
        let lo = 1e-4;
        assert!(
            rel(
                siso_rayleigh_ergodic_bps_hz(lo),
                lo * std::f64::consts::LOG2_E
            ) < 1e-3
        );
        // 10 dB: 2.906 514 808 bit/s/Hz; 0 dB: 0.860 347 382 (mpmath, 25 digits).
        assert!((siso_rayleigh_ergodic_bps_hz(10.0) - 2.906_514_808_414_805).abs() < 1e-12);
        assert!((siso_rayleigh_ergodic_bps_hz(1.0) - 0.860_347_382_270_886).abs() < 1e-12);
    }

    #[test]
    fn ser_closed_forms_keep_precision_at_small_error_rates() {
        // 16-QAM at 25 dB: p = 1.5 Q(sqrt(316.23 / 5)), SER = 2p - p^2 ~ 2p to 1e-15.
        let snr = 10f64.powf(2.5);
        let p = 1.5 * q_function((snr / 5.0).sqrt());
        assert!(
            rel(qam16_ser_awgn(snr), 2.0 * p) < 1e-12,
            "{} {}",
            qam16_ser_awgn(snr),
            2.0 * p
        );
        let q = q_function(snr.sqrt());
        assert!(rel(qpsk_ser_awgn(snr), 2.0 * q) < 1e-12);
        // SNR -> 0: (M - 1) / M.
        assert!((qam16_ser_awgn(0.0) - 15.0 / 16.0).abs() < 1e-15);
        assert!((qpsk_ser_awgn(0.0) - 0.75).abs() < 1e-15);
    }
}
