//! The relay signal chain (docs/model.md §5, paper eq. 6), row-vector convention.
//!
//! ```text
//! r    = x H_UL + n_UAV                      (1 x N_u; n_UAV ~ CN(0, s_u^2) per antenna)
//! y_UL = r + (3/2) beta |r|^2 r              third-order, per antenna (default)
//! y_UL = x H_UL + (3/2) beta |x|^2 + n_UAV   paper-literal (needs N_t = N_u)
//! y_DL = g y_UL H_DL + n_CU                  (1 x N_cu; n_CU ~ CN(0, s_c^2) per antenna)
//! ```
//!
//! Symbols have unit average energy per stream and channels unit-power entries, so the
//! signal power per UAV receive antenna is `N_t` and `snr = N_t / s_u^2`. The relay gain `g`
//! is an automatic gain control over the frame: `g^2 * mean ||y_UL||^2 = N_u`, i.e. the UAV
//! transmits unit power per antenna whatever the distortion; at the CU the signal power per
//! antenna is `N_u` and `snr_cu = N_u / s_c^2`, with `snr_cu = snr + cu_snr_offset_db`.

use crate::channel::ChannelModel;
use crate::modulation::Modulation;
use crate::{C64, CMatrix, MimoError};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

/// The receiver nonlinearity at the UAV.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Nonlinearity {
    /// `y = r + (3/2) beta |r|^2 r` per antenna, on the received signal with its noise.
    ThirdOrder,
    /// The paper's printed `Y = X H + (3/2) beta |X|^2` (needs `N_t = N_u`).
    PaperLiteral,
}

impl Nonlinearity {
    /// Names as typed in the configuration.
    pub const NAMES: [&'static str; 2] = ["third-order", "paper-literal"];

    /// Parses a name.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "third-order" => Some(Self::ThirdOrder),
            "paper-literal" => Some(Self::PaperLiteral),
            _ => None,
        }
    }
}

/// The relay link: antennas, channels, nonlinearity and noise.
#[derive(Debug, Clone)]
pub struct RelaySpec {
    /// UE transmit antennas = streams, `N_t`.
    pub nt: usize,
    /// UAV antennas, receive and transmit (amplify-and-forward antenna by antenna), `N_u`.
    pub nu: usize,
    /// CU receive antennas, `N_cu`.
    pub ncu: usize,
    /// Uplink channel model (`N_t x N_u`).
    pub uplink: ChannelModel,
    /// Fronthaul channel model (`N_u x N_cu`).
    pub fronthaul: ChannelModel,
    /// Nonlinearity form.
    pub nonlinearity: Nonlinearity,
    /// Nonlinearity coefficient beta (negative: compression).
    pub beta: f64,
    /// SNR per UAV receive antenna, dB.
    pub snr_db: f64,
    /// CU SNR per antenna minus `snr_db`, dB.
    pub cu_snr_offset_db: f64,
    /// Whether the UAV receiver adds noise (the paper's eq. 6 has noise at the CU only).
    pub uav_noise: bool,
    /// Modulation.
    pub modulation: Modulation,
}

impl RelaySpec {
    /// Range checks.
    pub fn check(&self) -> Result<(), MimoError> {
        for (name, v) in [("nt", self.nt), ("nu", self.nu), ("ncu", self.ncu)] {
            if !(1..=1024).contains(&v) {
                return Err(MimoError::range(name, v, "1 to 1024"));
            }
        }
        if !(self.beta.is_finite() && (-10.0..=10.0).contains(&self.beta)) {
            return Err(MimoError::range("beta", self.beta, "finite, [-10, 10]"));
        }
        for (name, v) in [
            ("snr_db", self.snr_db),
            ("cu_snr_offset_db", self.cu_snr_offset_db),
        ] {
            if !(v.is_finite() && (-100.0..=100.0).contains(&v)) {
                return Err(MimoError::range(name, v, "finite, [-100, 100] dB"));
            }
        }
        if self.nonlinearity == Nonlinearity::PaperLiteral && self.nt != self.nu {
            return Err(MimoError::Antennas(format!(
                "the paper-literal nonlinearity Y = XH + (3/2) beta |X|^2 adds a 1 x N_t term to a 1 x N_u signal: it needs N_t = N_u, found N_t = {} and N_u = {}",
                self.nt, self.nu
            )));
        }
        self.uplink.check_shape(self.nt, self.nu)?;
        self.fronthaul.check_shape(self.nu, self.ncu)
    }

    /// UAV noise variance per antenna (0 without UAV noise).
    pub fn uav_noise_var(&self) -> f64 {
        if self.uav_noise {
            self.nt as f64 / aru_radio::db_to_linear(self.snr_db)
        } else {
            0.0
        }
    }

    /// CU noise variance per antenna.
    pub fn cu_noise_var(&self) -> f64 {
        self.nu as f64 / aru_radio::db_to_linear(self.snr_db + self.cu_snr_offset_db)
    }
}

/// One block-fading frame: channels fixed, `n` symbol vectors (pilots first, then data).
#[derive(Debug, Clone)]
pub struct Frame {
    /// Uplink channel, `N_t x N_u`.
    pub h_ul: CMatrix,
    /// Fronthaul channel, `N_u x N_cu`.
    pub h_dl: CMatrix,
    /// Relay gain.
    pub gain: f64,
    /// UAV noise variance per antenna.
    pub uav_noise_var: f64,
    /// CU noise variance per antenna.
    pub cu_noise_var: f64,
    /// Transmitted symbol indices, `n x N_t` (row-major: `sym[k * nt + i]`).
    pub sym: Vec<usize>,
    /// Transmitted symbols, `n x N_t`.
    pub x: CMatrix,
    /// Received at the CU, `n x N_cu`.
    pub y: CMatrix,
}

impl Frame {
    /// The linear part of the end-to-end channel, `A = g H_UL H_DL` (`N_t x N_cu`).
    pub fn effective_channel(&self) -> CMatrix {
        &self.h_ul * &self.h_dl * C64::new(self.gain, 0.0)
    }

    /// Covariance of the CU noise (UAV noise forwarded plus CU noise), `N_cu x N_cu`:
    /// `g^2 s_u^2 H_DL^H H_DL + s_c^2 I`.
    pub fn noise_covariance(&self) -> CMatrix {
        let n = self.h_dl.ncols();
        let mut r = self.h_dl.adjoint()
            * &self.h_dl
            * C64::new(self.gain * self.gain * self.uav_noise_var, 0.0);
        for i in 0..n {
            r[(i, i)] += self.cu_noise_var;
        }
        r
    }
}

/// Draws the channels, `n` random symbol vectors and the noise, and runs the chain.
/// `spec` must have passed [`RelaySpec::check`]; the channel models are mutable because the
/// geometric one keeps its steering-vector scratch.
pub fn simulate_frame<R: Rng + ?Sized>(
    spec: &RelaySpec,
    uplink: &mut ChannelModel,
    fronthaul: &mut ChannelModel,
    n: usize,
    rng: &mut R,
) -> Frame {
    let (nt, nu, ncu) = (spec.nt, spec.nu, spec.ncu);
    let mut h_ul = CMatrix::zeros(nt, nu);
    let mut h_dl = CMatrix::zeros(nu, ncu);
    uplink.sample_into(&mut h_ul, rng);
    fronthaul.sample_into(&mut h_dl, rng);
    let m = spec.modulation;
    let sym: Vec<usize> = (0..n * nt)
        .map(|_| rng.random_range(0..m.order()))
        .collect();
    let x = CMatrix::from_fn(n, nt, |k, i| m.point(sym[k * nt + i]));
    let su2 = spec.uav_noise_var();
    let sc2 = spec.cu_noise_var();
    let su = (su2).sqrt();
    let sc = sc2.sqrt();
    let mut yu = &x * &h_ul;
    let b = 1.5 * spec.beta;
    for k in 0..n {
        for j in 0..nu {
            let noise = crate::channel::complex_normal(rng) * su;
            let v = match spec.nonlinearity {
                Nonlinearity::ThirdOrder => {
                    let r = yu[(k, j)] + noise;
                    r + r * (b * r.norm_sqr())
                }
                Nonlinearity::PaperLiteral => {
                    yu[(k, j)] + noise + C64::new(b * x[(k, j)].norm_sqr(), 0.0)
                }
            };
            yu[(k, j)] = v;
        }
    }
    let mean_power = yu.iter().map(|z| z.norm_sqr()).sum::<f64>() / n.max(1) as f64;
    let gain = if mean_power > 0.0 {
        (nu as f64 / mean_power).sqrt()
    } else {
        1.0
    };
    let mut y = &yu * &h_dl * C64::new(gain, 0.0);
    for z in y.iter_mut() {
        *z += crate::channel::complex_normal(rng) * sc;
    }
    Frame {
        h_ul,
        h_dl,
        gain,
        uav_noise_var: su2,
        cu_noise_var: sc2,
        sym,
        x,
        y,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn spec() -> RelaySpec {
        RelaySpec {
            nt: 2,
            nu: 2,
            ncu: 8,
            uplink: ChannelModel::Rayleigh,
            fronthaul: ChannelModel::Rayleigh,
            nonlinearity: Nonlinearity::ThirdOrder,
            beta: 0.0,
            snr_db: 20.0,
            cu_snr_offset_db: 0.0,
            uav_noise: false,
            modulation: Modulation::Qpsk,
        }
    }

    #[test]
    fn noiseless_linear_chain_is_x_a() {
        let mut s = spec();
        s.snr_db = 100.0;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let (mut u, mut d) = (s.uplink.clone(), s.fronthaul.clone());
        let f = simulate_frame(&s, &mut u, &mut d, 50, &mut rng);
        let want = &f.x * f.effective_channel();
        let err = (&f.y - want).norm() / f.y.norm();
        assert!(err < 1e-4, "{err}");
        // The AGC makes the UAV transmit unit power per antenna.
        let p = (&f.x * &f.h_ul * C64::new(f.gain, 0.0))
            .iter()
            .map(|z| z.norm_sqr())
            .sum::<f64>()
            / 50.0;
        assert!((p - 2.0).abs() < 1e-9, "{p}");
    }

    #[test]
    fn third_order_hand_value() {
        // SISO identity channels, no noise, beta = -0.1, QPSK |x| = 1: y = x (1 - 0.15) exactly,
        // and the AGC undoes the compression: g = 1 / 0.85.
        let mut s = spec();
        s.nt = 1;
        s.nu = 1;
        s.ncu = 1;
        s.uplink = ChannelModel::Identity;
        s.fronthaul = ChannelModel::Identity;
        s.beta = -0.1;
        s.snr_db = 100.0;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        let (mut u, mut d) = (s.uplink.clone(), s.fronthaul.clone());
        let f = simulate_frame(&s, &mut u, &mut d, 10, &mut rng);
        assert!((f.gain - 1.0 / 0.85).abs() < 1e-12, "{}", f.gain);
        for k in 0..10 {
            assert!((f.y[(k, 0)] - f.x[(k, 0)]).norm() < 1e-4);
        }
    }

    #[test]
    fn paper_literal_adds_a_real_offset_and_needs_square_antennas() {
        let mut s = spec();
        s.nonlinearity = Nonlinearity::PaperLiteral;
        s.nu = 3;
        assert!(matches!(s.check(), Err(MimoError::Antennas(_))));
        s.nu = 1;
        s.nt = 1;
        s.ncu = 1;
        s.uplink = ChannelModel::Identity;
        s.fronthaul = ChannelModel::Identity;
        s.beta = 0.2;
        s.snr_db = 100.0;
        s.check().unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let (mut u, mut d) = (s.uplink.clone(), s.fronthaul.clone());
        let f = simulate_frame(&s, &mut u, &mut d, 10, &mut rng);
        // y = g (x + 0.3), |x| = 1.
        for k in 0..10 {
            let want = (f.x[(k, 0)] + 0.3) * f.gain;
            assert!((f.y[(k, 0)] - want).norm() < 1e-4);
        }
    }
}
