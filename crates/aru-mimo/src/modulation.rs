//! Gray-coded QPSK and square 16-QAM with unit average symbol energy.
//!
//! QPSK: bit b0 sets the sign of I, b1 of Q (0 -> +), points `(+-1 +- j) / sqrt 2`.
//! 16-QAM: two Gray-coded 4-PAM rails `{-3, -1, 1, 3} / sqrt 10`, bits (b0 b1) on I and
//! (b2 b3) on Q with the Gray map 00 -> -3, 01 -> -1, 11 -> +1, 10 -> +3. Symbol index
//! `s = b0 b1 b2 b3` read as a binary number (b0 most significant), so the bit error count of
//! a decision is `popcount(s ^ s_hat)`.
//!
//! Also what a constellation can carry over AWGN: its symbol error rate, the SNR at which it
//! reaches a given SER, and its mutual information with equiprobable points (the
//! constellation-limited rate, at most `log2 M` bits per symbol), computed deterministically by
//! Gauss-Hermite quadrature on each rail: a square QAM with independent I and Q noise is two
//! PAMs, so `I_QAM(snr) = 2 I_PAM(snr)`.

use crate::C64;
use serde::{Deserialize, Serialize};

/// A modulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Modulation {
    /// Gray QPSK, 2 bits per symbol.
    Qpsk,
    /// Gray square 16-QAM, 4 bits per symbol.
    #[serde(rename = "16qam")]
    Qam16,
}

const PAM4_GRAY: [f64; 4] = [-3.0, -1.0, 3.0, 1.0]; // index = 2 bits (b_hi b_lo): 00,01,10,11

/// The mutual-information quadrature: the trapezoid rule in `u = w / s` (rail noise over its
/// standard deviation) with step `MI_STEP` on `[-MI_RANGE, MI_RANGE]`.
///
/// Why not Gauss-Hermite: the integrand `log sum_j exp(...)` bends sharply (over `s^2 / d`)
/// at the decision boundaries `w = -(a_i - a_j) / 2`, and a 160-point Gauss-Hermite rule
/// misses that by 1e-8 bit at 10 dB (its nodes are 0.17 apart there). On the real line the
/// trapezoid rule converges geometrically in the width of the strip where the integrand is
/// analytic: a bend at `u0 = d / (2s)` has poles at distance `pi / (2 u0)`, which costs
/// about `exp(-u0^2 / 2 - pi^2 / (u0 h))`: below 1e-20 for `h = 0.05` at every SNR. The
/// tests check it against Gauss-Legendre panels split at the bends.
const MI_STEP: f64 = 0.05;
/// Half-width of the quadrature range, standard deviations (the Gaussian beyond is 1e-31).
const MI_RANGE: f64 = 12.0;

/// The SNR range searched by [`Modulation::snr_for_ser`], linear (-40 dB to 80 dB).
const SNR_SEARCH: [f64; 2] = [1e-4, 1e8];

impl Modulation {
    /// Names as typed on the command line.
    pub const NAMES: [&'static str; 2] = ["qpsk", "16qam"];

    /// Parses `qpsk` or `16qam`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "qpsk" => Some(Self::Qpsk),
            "16qam" => Some(Self::Qam16),
            _ => None,
        }
    }

    /// The name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Qpsk => "qpsk",
            Self::Qam16 => "16qam",
        }
    }

    /// Number of points.
    pub fn order(self) -> usize {
        match self {
            Self::Qpsk => 4,
            Self::Qam16 => 16,
        }
    }

    /// Bits per symbol.
    pub fn bits(self) -> u32 {
        self.order().trailing_zeros()
    }

    /// The point of symbol index `s` (`0 <= s < order`).
    #[inline]
    pub fn point(self, s: usize) -> C64 {
        match self {
            Self::Qpsk => {
                let a = std::f64::consts::FRAC_1_SQRT_2;
                let i = if s & 0b10 == 0 { a } else { -a };
                let q = if s & 0b01 == 0 { a } else { -a };
                C64::new(i, q)
            }
            Self::Qam16 => {
                let k = 1.0 / 10f64.sqrt();
                C64::new(PAM4_GRAY[(s >> 2) & 3] * k, PAM4_GRAY[s & 3] * k)
            }
        }
    }

    /// The levels of one rail (in-phase or quadrature) for unit average symbol energy.
    pub fn rail_levels(self) -> &'static [f64] {
        const QPSK: [f64; 2] = [
            -std::f64::consts::FRAC_1_SQRT_2,
            std::f64::consts::FRAC_1_SQRT_2,
        ];
        // {-3, -1, 1, 3} / sqrt 10.
        const QAM16: [f64; 4] = [
            -0.948_683_298_050_513_8,
            -0.316_227_766_016_837_94,
            0.316_227_766_016_837_94,
            0.948_683_298_050_513_8,
        ];
        match self {
            Self::Qpsk => &QPSK,
            Self::Qam16 => &QAM16,
        }
    }

    /// Symbol error rate of minimum-distance decisions in complex AWGN at `Es/N0 = snr`
    /// (linear): [`crate::special::qpsk_ser_awgn`] or [`crate::special::qam16_ser_awgn`].
    pub fn ser_awgn(self, snr: f64) -> f64 {
        match self {
            Self::Qpsk => crate::special::qpsk_ser_awgn(snr),
            Self::Qam16 => crate::special::qam16_ser_awgn(snr),
        }
    }

    /// The `Es/N0` (linear) at which [`Modulation::ser_awgn`] equals `ser`: the AWGN SNR that
    /// would give the decisions' error rate. `None` if `ser` is 0, not finite, or outside what
    /// -40 dB to 80 dB gives (at most `(M - 1) / M`). Bisection on the dB scale to 1e-10 dB.
    pub fn snr_for_ser(self, ser: f64) -> Option<f64> {
        let (lo, hi) = (SNR_SEARCH[0], SNR_SEARCH[1]);
        if !(ser.is_finite() && ser > self.ser_awgn(hi) && ser < self.ser_awgn(lo)) {
            return None;
        }
        let (mut a, mut b) = (lo.log10(), hi.log10());
        while b - a > 1e-11 {
            let mid = 0.5 * (a + b);
            if self.ser_awgn(10f64.powf(mid)) > ser {
                a = mid;
            } else {
                b = mid;
            }
        }
        Some(10f64.powf(0.5 * (a + b)))
    }

    /// Mutual information between the equiprobable constellation and the output of a complex
    /// AWGN channel at `Es/N0 = snr` (linear), bits per symbol: the constellation-limited rate
    /// of one stream. Never above `log2 M` nor above the Gaussian-input `log2(1 + snr)`; 0 at
    /// `snr = 0`, `log2 M` at infinity, NaN for NaN.
    ///
    /// `I = 2 (log2 m - (1/m) sum_i E_w log2 sum_j exp(-((a_i - a_j)^2 + 2 (a_i - a_j) w) /
    /// (2 s^2)))` over the `m` rail levels `a_i`, rail noise `w ~ N(0, s^2)`, `s^2 = 1 / (2 snr)`;
    /// the expectation by the trapezoid rule in `w / s` (step 0.05, +-12 standard deviations,
    /// accurate to about 1e-13 bit at every SNR), the inner sum as a log-sum-exp.
    pub fn awgn_mutual_information_bits(self, snr: f64) -> f64 {
        if snr.is_nan() {
            return f64::NAN;
        }
        if snr <= 0.0 {
            return 0.0;
        }
        if snr.is_infinite() {
            return self.bits() as f64;
        }
        let levels = self.rail_levels();
        let m = levels.len() as f64;
        let s = (0.5 / snr).sqrt();
        let two_s2 = 2.0 * s * s;
        let steps = (MI_RANGE / MI_STEP).round() as i32;
        let norm = MI_STEP / (2.0 * std::f64::consts::PI).sqrt();
        let mut loss = 0.0;
        for &ai in levels {
            for k in -steps..=steps {
                let u = k as f64 * MI_STEP;
                let w = u * s;
                // log sum_j exp(e_j), e_i = 0, by the largest exponent.
                let mut e_max = 0.0f64;
                for &aj in levels {
                    let d = ai - aj;
                    e_max = e_max.max(-(d * d + 2.0 * d * w) / two_s2);
                }
                let mut sum = 0.0;
                for &aj in levels {
                    let d = ai - aj;
                    sum += (-(d * d + 2.0 * d * w) / two_s2 - e_max).exp();
                }
                loss += norm * (-0.5 * u * u).exp() * (e_max + sum.ln());
            }
        }
        let loss_bits = loss * std::f64::consts::LOG2_E / m;
        2.0 * (m.log2() - loss_bits).max(0.0)
    }

    /// The nearest point's index (minimum-distance decision).
    #[inline]
    pub fn decide(self, z: C64) -> usize {
        match self {
            Self::Qpsk => (usize::from(z.re < 0.0) << 1) | usize::from(z.im < 0.0),
            Self::Qam16 => {
                let k = 10f64.sqrt();
                (pam4_decide(z.re * k) << 2) | pam4_decide(z.im * k)
            }
        }
    }
}

/// Gray index of the nearest of {-3, -1, 1, 3}.
#[inline]
fn pam4_decide(v: f64) -> usize {
    if v < -2.0 {
        0b00
    } else if v < 0.0 {
        0b01
    } else if v < 2.0 {
        0b11
    } else {
        0b10
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_energy_and_decisions_round_trip() {
        for m in [Modulation::Qpsk, Modulation::Qam16] {
            let e: f64 =
                (0..m.order()).map(|s| m.point(s).norm_sqr()).sum::<f64>() / m.order() as f64;
            assert!((e - 1.0).abs() < 1e-12, "{m:?} {e}");
            for s in 0..m.order() {
                assert_eq!(m.decide(m.point(s)), s);
                assert_eq!(m.decide(m.point(s) * 1.1 + C64::new(0.01, -0.01)), s);
            }
        }
    }

    #[test]
    fn gray_neighbours_differ_in_one_bit() {
        // Every pair of nearest neighbours (distance = minimum distance) differs in one bit.
        for m in [Modulation::Qpsk, Modulation::Qam16] {
            let n = m.order();
            let dmin = (0..n)
                .flat_map(|a| (0..n).filter(move |b| *b != a).map(move |b| (a, b)))
                .map(|(a, b)| (m.point(a) - m.point(b)).norm())
                .fold(f64::INFINITY, f64::min);
            for a in 0..n {
                for b in 0..n {
                    if a != b && ((m.point(a) - m.point(b)).norm() - dmin).abs() < 1e-9 {
                        assert_eq!((a ^ b).count_ones(), 1, "{m:?} {a} {b}");
                    }
                }
            }
        }
    }

    #[test]
    fn hand_points() {
        let k = 1.0 / 10f64.sqrt();
        assert_eq!(
            Modulation::Qam16.point(0b0000),
            C64::new(-3.0 * k, -3.0 * k)
        );
        assert_eq!(Modulation::Qam16.point(0b1011), C64::new(3.0 * k, 1.0 * k));
        let a = std::f64::consts::FRAC_1_SQRT_2;
        assert_eq!(Modulation::Qpsk.point(0b10), C64::new(-a, a));
        assert_eq!(Modulation::from_name("16qam"), Some(Modulation::Qam16));
        assert_eq!(Modulation::from_name("8psk"), None);
        assert_eq!(Modulation::Qam16.bits(), 4);
    }

    /// `n`-point Gauss-Legendre nodes and weights on [-1, 1] (Newton on the Legendre
    /// recurrence from the Chebyshev guesses).
    fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
        (1..=n)
            .map(|i| {
                let mut x = (std::f64::consts::PI * (i as f64 - 0.25) / (n as f64 + 0.5)).cos();
                let mut dp = 1.0;
                for _ in 0..100 {
                    let (mut p0, mut p1) = (1.0, x);
                    for k in 2..=n {
                        let kf = k as f64;
                        let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
                        p0 = p1;
                        p1 = p2;
                    }
                    dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                    let dx = p1 / dp;
                    x -= dx;
                    if dx.abs() < 1e-16 {
                        break;
                    }
                }
                (x, 2.0 / ((1.0 - x * x) * dp * dp))
            })
            .collect()
    }

    /// The rail mutual information by an independent route: 20-point Gauss-Legendre panels
    /// of width at most s/10 around every bend (the decision boundaries) and at most 0.25 s
    /// elsewhere, over +-14 standard deviations, in the noise variable itself.
    fn pam_mi_legendre(levels: &[f64], snr: f64) -> f64 {
        let s = (0.5 / snr).sqrt();
        let gl = gauss_legendre(20);
        let m = levels.len() as f64;
        let f = |ai: f64, w: f64| -> f64 {
            let e: Vec<f64> = levels
                .iter()
                .map(|aj| -((ai - aj).powi(2) + 2.0 * (ai - aj) * w) / (2.0 * s * s))
                .collect();
            let mx = e.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let dens = (-0.5 * (w / s).powi(2)).exp() / (s * (2.0 * std::f64::consts::PI).sqrt());
            dens * (mx + e.iter().map(|v| (v - mx).exp()).sum::<f64>().ln())
        };
        let mut loss = 0.0;
        for &ai in levels {
            let bends: Vec<f64> = levels.iter().map(|aj| -(ai - aj) / 2.0).collect();
            let mut w = -14.0 * s;
            while w < 14.0 * s {
                let near = bends.iter().any(|b| (b - w).abs() < 2.0 * s);
                let width = if near { 0.1 * s } else { 0.25 * s };
                let hi = (w + width).min(14.0 * s);
                let (c, r) = (0.5 * (w + hi), 0.5 * (hi - w));
                loss += gl
                    .iter()
                    .map(|(x, wt)| wt * r * f(ai, c + r * x))
                    .sum::<f64>();
                w = hi;
            }
        }
        m.log2() - loss * std::f64::consts::LOG2_E / m
    }

    #[test]
    fn mutual_information_matches_an_independent_quadrature() {
        let mut worst: f64 = 0.0;
        for m in [Modulation::Qpsk, Modulation::Qam16] {
            for snr_db in [
                -10.0, -3.0, 0.0, 3.0, 6.0, 8.0, 10.0, 12.0, 13.0, 16.0, 20.0, 25.0, 30.0,
            ] {
                let snr = aru_radio::db_to_linear(snr_db);
                let got = m.awgn_mutual_information_bits(snr);
                let want = 2.0 * pam_mi_legendre(m.rail_levels(), snr);
                worst = worst.max((got - want).abs());
                assert!(
                    (got - want).abs() < 1e-11,
                    "{m:?} {snr_db} dB: {got} vs {want}"
                );
            }
        }
        eprintln!("worst |trapezoid - Gauss-Legendre| = {worst:e} bit");
    }

    #[test]
    fn mutual_information_published_values_and_limits() {
        // QPSK at Es/N0 = 0 dB is two BPSK rails at rail SNR 1: 2 x 0.4859, the binary-input
        // AWGN capacity at 0 dB (the tabulated four-digit value).
        let q = Modulation::Qpsk.awgn_mutual_information_bits(1.0);
        assert!((q / 2.0 - 0.4859).abs() < 1e-4, "{}", q / 2.0);
        for m in [Modulation::Qpsk, Modulation::Qam16] {
            let bits = m.bits() as f64;
            // High SNR: log2 M; low SNR: the Gaussian rate snr log2 e.
            assert!((m.awgn_mutual_information_bits(1e4) - bits).abs() < 1e-9);
            let lo = 1e-4;
            let r = m.awgn_mutual_information_bits(lo) / (lo * std::f64::consts::LOG2_E);
            assert!((r - 1.0).abs() < 1e-3, "{m:?} {r}");
            assert_eq!(m.awgn_mutual_information_bits(0.0), 0.0);
            assert_eq!(m.awgn_mutual_information_bits(f64::INFINITY), bits);
            assert!(m.awgn_mutual_information_bits(f64::NAN).is_nan());
            // Never above either bound, increasing in SNR, on a sweep -30 to 50 dB.
            let mut prev = 0.0;
            for k in 0..=800 {
                let snr = aru_radio::db_to_linear(-30.0 + 0.1 * k as f64);
                let i = m.awgn_mutual_information_bits(snr);
                assert!(i <= bits, "{m:?} {snr}: {i} > log2 M");
                assert!(i <= (1.0 + snr).log2(), "{m:?} {snr}: {i} > log2(1 + snr)");
                assert!(i >= prev, "{m:?} not increasing at {snr}");
                prev = i;
            }
        }
        // 16-QAM carries more than QPSK above a few dB, and QPSK is close to 16-QAM below 0 dB.
        let snr = aru_radio::db_to_linear(15.0);
        assert!(
            Modulation::Qam16.awgn_mutual_information_bits(snr)
                > Modulation::Qpsk.awgn_mutual_information_bits(snr) + 1.0
        );
    }

    #[test]
    fn square_qam_is_two_independent_rails() {
        // The complex formula on the 2-D points with complex noise (a product trapezoid rule
        // of step 0.1 standard deviations over +-9 per part) equals 2 I_PAM.
        let h = 0.1;
        let k_max = 90i32;
        for m in [Modulation::Qpsk, Modulation::Qam16] {
            for snr_db in [0.0, 8.0, 14.0] {
                let snr: f64 = aru_radio::db_to_linear(snr_db);
                let n0 = 1.0 / snr;
                let s = (n0 / 2.0).sqrt(); // per part
                let pts: Vec<C64> = (0..m.order()).map(|s| m.point(s)).collect();
                let mut loss = 0.0;
                for xi in &pts {
                    for a in -k_max..=k_max {
                        let ua = a as f64 * h;
                        let wa = (-0.5 * ua * ua).exp();
                        for b in -k_max..=k_max {
                            let ub = b as f64 * h;
                            let n = C64::new(ua, ub) * s;
                            let sum: f64 = pts
                                .iter()
                                .map(|xj| (-((xi - xj + n).norm_sqr() - n.norm_sqr()) / n0).exp())
                                .sum();
                            loss += wa * (-0.5 * ub * ub).exp() * sum.log2();
                        }
                    }
                }
                let loss = loss * h * h / (2.0 * std::f64::consts::PI);
                let direct = m.bits() as f64 - loss / pts.len() as f64;
                let got = m.awgn_mutual_information_bits(snr);
                assert!(
                    (got - direct).abs() < 1e-9,
                    "{m:?} {snr_db}: {got} vs {direct}"
                );
            }
        }
    }

    #[test]
    fn snr_for_ser_inverts_the_awgn_ser() {
        for m in [Modulation::Qpsk, Modulation::Qam16] {
            for snr_db in [-20.0, 0.0, 7.0, 15.0, 25.0] {
                let snr = aru_radio::db_to_linear(snr_db);
                let back = m.snr_for_ser(m.ser_awgn(snr)).unwrap();
                assert!(
                    (aru_radio::linear_to_db(back) - snr_db).abs() < 1e-8,
                    "{m:?} {snr_db}"
                );
            }
            assert_eq!(m.snr_for_ser(0.0), None);
            assert_eq!(m.snr_for_ser(0.99), None);
            assert_eq!(m.snr_for_ser(f64::NAN), None);
        }
    }
}
