//! Gray-coded QPSK and square 16-QAM with unit average symbol energy.
//!
//! QPSK: bit b0 sets the sign of I, b1 of Q (0 -> +), points `(+-1 +- j) / sqrt 2`.
//! 16-QAM: two Gray-coded 4-PAM rails `{-3, -1, 1, 3} / sqrt 10`, bits (b0 b1) on I and
//! (b2 b3) on Q with the Gray map 00 -> -3, 01 -> -1, 11 -> +1, 10 -> +3. Symbol index
//! `s = b0 b1 b2 b3` read as a binary number (b0 most significant), so the bit error count of
//! a decision is `popcount(s ^ s_hat)`.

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
}
