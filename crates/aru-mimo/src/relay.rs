//! The relay signal chain (docs/model.md §5, paper eq. 6), row-vector convention.
//!
//! ```text
//! r    = x H_UL + n_UAV                      (1 x N_u; n_UAV ~ CN(0, s_u^2) per antenna)
//! y_UL = A(r)                                the UAV receiver's amplifier, per antenna:
//!        Rapp (default)  r / (1 + (|r| / A_sat)^(2p))^(1/(2p))
//!        third-order     r (1 + (3/2) beta |r|^2), held at its peak beyond the monotone region
//!        none            r
//! y_UL = x H_UL + (3/2) beta |x|^2 + n_UAV   paper-literal (needs N_t = N_u)
//! y_DL = g y_UL H_DL + n_CU                  (1 x N_cu; n_CU ~ CN(0, s_c^2) per antenna)
//! ```
//!
//! Symbols have unit average energy per stream and channels unit-power entries, so the
//! signal power per UAV receive antenna is `N_t` (1 for the identity channel) and
//! `snr = N_t / s_u^2`. The mean input power of the amplifier is that signal power plus
//! `s_u^2` (an ensemble mean over channels and symbols, fixed like a real amplifier's
//! saturation, not re-measured per frame); Rapp's saturation amplitude is
//! `A_sat = sqrt(P_in 10^(IBO / 10))` for the input back-off `IBO` in dB. The relay gain `g` is
//! an automatic gain control over the frame: `g^2 * mean ||y_UL||^2 = N_u`, i.e. the UAV
//! transmits unit power per antenna whatever the distortion; at the CU the signal power per
//! antenna is `N_u` and `snr_cu = N_u / s_c^2`, with `snr_cu = snr + cu_snr_offset_db`.
//!
//! The third-order polynomial `|y| = |r| (1 + b |r|^2)`, `b = (3/2) beta < 0`, rises only while
//! `|r|^2 < 1 / (3 |b|) = 1 / (4.5 |beta|)`; beyond, the raw polynomial folds back (its gain
//! turns negative at `|r|^2 = 1 / |b|` and then grows without bound), which no amplifier does.
//! Here the output holds its peak `(2/3) |r_c|` there, with the input's phase: a hard
//! limiter reached smoothly.

use crate::channel::ChannelModel;
use crate::modulation::Modulation;
use crate::{C64, CMatrix, MimoError};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

/// The amplifier (receiver nonlinearity) at the UAV, as named in the configuration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Nonlinearity {
    /// Rapp's saturating amplifier `y = r / (1 + (|r| / A_sat)^(2p))^(1/(2p))` per antenna,
    /// `p` = [`RelaySpec::rapp_smoothness`], `A_sat` from [`RelaySpec::input_backoff_db`]
    /// (the default).
    #[default]
    Rapp,
    /// `y = r + (3/2) beta |r|^2 r` per antenna, on the received signal with its noise, held
    /// at its peak beyond the monotone region (`|r|^2 >= 1 / (4.5 |beta|)`, beta < 0).
    ThirdOrder,
    /// The paper's printed `Y = X H + (3/2) beta |X|^2` (needs `N_t = N_u`): see
    /// [`Nonlinearity::note`].
    PaperLiteral,
    /// A linear receiver, `y = r`.
    None,
}

/// What [`Nonlinearity::note`] says of the paper-literal form.
const PAPER_LITERAL_NOTE: &str = "paper-literal nonlinearity: Y = XH + (3/2) beta |X|^2 adds (3/2) beta |x_j|^2 to UAV antenna j. It distorts nothing; it adds a real offset that ignores the channel. For constant-modulus symbols (QPSK, |x|^2 = 1) the offset is the constant (3/2) beta on every antenna, which ZF and LMMSE (linear, without an intercept) cannot remove: it biases every decision and sets an error floor. The MLP has biases, so it can learn the offset: an MLP advantage under this form is that intercept, not the equalisation of an amplifier. For 16-QAM the offset takes the three values (3/2) beta {0.2, 1, 1.8}.";

/// What [`Nonlinearity::note`] says of the third-order form.
const THIRD_ORDER_NOTE: &str = "third-order nonlinearity: y = r + (3/2) beta |r|^2 r is used only while |y| grows with |r| (|r|^2 < 1 / (4.5 |beta|) for beta < 0); beyond that point the output holds its peak, (2/3) of the input magnitude there, instead of folding back as the raw polynomial does.";

impl Nonlinearity {
    /// Names as typed in the configuration.
    pub const NAMES: [&'static str; 4] = ["rapp", "third-order", "paper-literal", "none"];

    /// Parses a name.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "rapp" => Some(Self::Rapp),
            "third-order" => Some(Self::ThirdOrder),
            "paper-literal" => Some(Self::PaperLiteral),
            "none" => Some(Self::None),
            _ => None,
        }
    }

    /// The name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rapp => "rapp",
            Self::ThirdOrder => "third-order",
            Self::PaperLiteral => "paper-literal",
            Self::None => "none",
        }
    }

    /// A caveat to print next to results obtained with this form: for `paper-literal`, that it
    /// is a constant offset no receiver without an intercept can remove; for `third-order`,
    /// that it is held at its peak instead of folding over. `None` for `rapp` and `none`.
    pub fn note(self) -> Option<&'static str> {
        match self {
            Self::PaperLiteral => Some(PAPER_LITERAL_NOTE),
            Self::ThirdOrder => Some(THIRD_ORDER_NOTE),
            Self::Rapp | Self::None => None,
        }
    }
}

/// A memoryless amplitude characteristic (AM/AM, no AM/PM) applied per antenna, resolved
/// from a [`RelaySpec`] by [`RelaySpec::amplifier`]. The paper-literal form is not one: it
/// depends on the transmitted symbols, not on the received signal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Amplifier {
    /// `y = r`.
    Linear,
    /// Rapp: `y = r / (1 + (|r| / a_sat)^(2p))^(1/(2p))`; `|y| < a_sat`, increasing in `|r|`.
    Rapp {
        /// Saturation (output) amplitude `A_sat`.
        a_sat: f64,
        /// Smoothness `p`.
        smoothness: f64,
    },
    /// `y = r (1 + b |r|^2)` with `b = (3/2) beta`, for `|r|^2 <= clip_r2`; beyond, `|y|` holds
    /// `peak` with the phase of `r`.
    ThirdOrder {
        /// `(3/2) beta`.
        b: f64,
        /// End of the monotone region, `|r|^2 = 1 / (3 |b|)` (infinite for `beta >= 0`).
        clip_r2: f64,
        /// `|y|` at and beyond `clip_r2` (infinite for `beta >= 0`).
        peak: f64,
    },
}

impl Amplifier {
    /// Rapp's amplifier with saturation amplitude `a_sat > 0` and smoothness `p` in [0.1, 100].
    pub fn rapp(a_sat: f64, smoothness: f64) -> Result<Self, MimoError> {
        if !(a_sat.is_finite() && a_sat > 0.0) {
            return Err(MimoError::range("a_sat", a_sat, "finite, > 0"));
        }
        check_smoothness(smoothness)?;
        Ok(Self::Rapp { a_sat, smoothness })
    }

    /// The third-order characteristic for `beta` in [-10, 10], held at its peak for beta < 0.
    pub fn third_order(beta: f64) -> Result<Self, MimoError> {
        check_beta(beta)?;
        let b = 1.5 * beta;
        Ok(if b < 0.0 {
            let clip_r2 = 1.0 / (3.0 * -b);
            Self::ThirdOrder {
                b,
                clip_r2,
                peak: clip_r2.sqrt() * (1.0 + b * clip_r2),
            }
        } else {
            Self::ThirdOrder {
                b,
                clip_r2: f64::INFINITY,
                peak: f64::INFINITY,
            }
        })
    }

    /// The output for the input `r`.
    #[inline]
    pub fn apply(&self, r: C64) -> C64 {
        match *self {
            Self::Linear => r,
            Self::Rapp { a_sat, smoothness } => {
                let a2 = r.norm_sqr();
                let x = a2 / (a_sat * a_sat);
                let denom = if smoothness == 2.0 {
                    // (1 + x^2)^(1/4): the default, without powf.
                    (1.0 + x * x).sqrt().sqrt()
                } else {
                    (1.0 + x.powf(smoothness)).powf(0.5 / smoothness)
                };
                r / denom
            }
            Self::ThirdOrder { b, clip_r2, peak } => {
                let a2 = r.norm_sqr();
                if a2 <= clip_r2 {
                    r * (1.0 + b * a2)
                } else {
                    r * (peak / a2.sqrt())
                }
            }
        }
    }

    /// The output magnitude for the input magnitude `a >= 0` (the AM/AM curve).
    pub fn output_magnitude(&self, a: f64) -> f64 {
        self.apply(C64::new(a, 0.0)).re
    }
}

fn check_beta(beta: f64) -> Result<(), MimoError> {
    if !(beta.is_finite() && (-10.0..=10.0).contains(&beta)) {
        return Err(MimoError::range("beta", beta, "finite, [-10, 10]"));
    }
    Ok(())
}

fn check_smoothness(p: f64) -> Result<(), MimoError> {
    if !(p.is_finite() && (0.1..=100.0).contains(&p)) {
        return Err(MimoError::range("rapp_smoothness", p, "finite, [0.1, 100]"));
    }
    Ok(())
}

/// The third-order `beta` whose peak input power `1 / (4.5 |beta|)` sits `input_backoff_db`
/// above `mean_input_power` (linear): `beta = -1 / (4.5 P_in 10^(IBO / 10))`. It puts the
/// third-order form's limit where Rapp's `A_sat` is for the same back-off, so the two can be
/// compared at equal drive.
pub fn third_order_beta_at_backoff(input_backoff_db: f64, mean_input_power: f64) -> f64 {
    -1.0 / (4.5 * mean_input_power * aru_radio::db_to_linear(input_backoff_db))
}

/// The default Rapp smoothness `p` (MODEL.md §5).
pub const DEFAULT_RAPP_SMOOTHNESS: f64 = 2.0;
/// The default input back-off of the Rapp amplifier over its mean input power, dB (MODEL.md §5).
pub const DEFAULT_INPUT_BACKOFF_DB: f64 = 3.0;

/// The relay link: antennas, channels, amplifier and noise.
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
    /// Amplifier form.
    pub nonlinearity: Nonlinearity,
    /// Third-order and paper-literal coefficient beta (negative: compression), [-10, 10].
    pub beta: f64,
    /// Rapp smoothness `p`, [0.1, 100] ([`DEFAULT_RAPP_SMOOTHNESS`] = 2).
    pub rapp_smoothness: f64,
    /// Rapp input back-off: `A_sat^2` over the mean input power, dB, [-30, 40]
    /// ([`DEFAULT_INPUT_BACKOFF_DB`] = 3).
    pub input_backoff_db: f64,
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
        check_beta(self.beta)?;
        check_smoothness(self.rapp_smoothness)?;
        if !(self.input_backoff_db.is_finite() && (-30.0..=40.0).contains(&self.input_backoff_db)) {
            return Err(MimoError::range(
                "input_backoff_db",
                self.input_backoff_db,
                "finite, [-30, 40] dB",
            ));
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

    /// Mean power at the input of a UAV amplifier: the signal power per antenna (`N_t`, or 1
    /// for the identity channel) plus the UAV noise variance.
    pub fn mean_input_power(&self) -> f64 {
        let signal = match self.uplink {
            ChannelModel::Identity => 1.0,
            ChannelModel::Rayleigh | ChannelModel::Geometric { .. } => self.nt as f64,
        };
        signal + self.uav_noise_var()
    }

    /// Rapp's saturation amplitude `A_sat = sqrt(P_in 10^(IBO / 10))`.
    pub fn saturation_amplitude(&self) -> f64 {
        (self.mean_input_power() * aru_radio::db_to_linear(self.input_backoff_db)).sqrt()
    }

    /// Whether the UAV front end is linear: `none`, or `third-order` / `paper-literal` with
    /// `beta = 0` (Rapp always compresses, however little).
    pub fn is_linear(&self) -> bool {
        match self.nonlinearity {
            Nonlinearity::None => true,
            Nonlinearity::ThirdOrder | Nonlinearity::PaperLiteral => self.beta == 0.0,
            Nonlinearity::Rapp => false,
        }
    }

    /// The per-antenna amplifier of this link (`Linear` for `none` and for `paper-literal`,
    /// whose offset [`simulate_frame`] adds apart).
    pub fn amplifier(&self) -> Result<Amplifier, MimoError> {
        match self.nonlinearity {
            Nonlinearity::Rapp => {
                Amplifier::rapp(self.saturation_amplitude(), self.rapp_smoothness)
            }
            Nonlinearity::ThirdOrder => Amplifier::third_order(self.beta),
            Nonlinearity::PaperLiteral | Nonlinearity::None => Ok(Amplifier::Linear),
        }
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
/// `spec` is checked first ([`RelaySpec::check`], else `MimoError`); the channel models are
/// mutable because the geometric one keeps its steering-vector scratch. The draws, in order:
/// `H_UL`, `H_DL`, the symbols, the UAV noise (symbol by symbol, antenna by antenna), the CU
/// noise; the amplifier form does not change them.
pub fn simulate_frame<R: Rng + ?Sized>(
    spec: &RelaySpec,
    uplink: &mut ChannelModel,
    fronthaul: &mut ChannelModel,
    n: usize,
    rng: &mut R,
) -> Result<Frame, MimoError> {
    spec.check()?;
    let amp = spec.amplifier()?;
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
    let paper = spec.nonlinearity == Nonlinearity::PaperLiteral;
    for k in 0..n {
        for j in 0..nu {
            let r = yu[(k, j)] + crate::channel::complex_normal(rng) * su;
            yu[(k, j)] = if paper {
                r + C64::new(b * x[(k, j)].norm_sqr(), 0.0)
            } else {
                amp.apply(r)
            };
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
    Ok(Frame {
        h_ul,
        h_dl,
        gain,
        uav_noise_var: su2,
        cu_noise_var: sc2,
        sym,
        x,
        y,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A refusal case: an edit of a valid spec and the field its error must name.
    type Refusal = (fn(&mut RelaySpec), &'static str);
    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn spec() -> RelaySpec {
        RelaySpec {
            nt: 2,
            nu: 2,
            ncu: 8,
            uplink: ChannelModel::Rayleigh,
            fronthaul: ChannelModel::Rayleigh,
            nonlinearity: Nonlinearity::None,
            beta: 0.0,
            rapp_smoothness: 2.0,
            input_backoff_db: 3.0,
            snr_db: 20.0,
            cu_snr_offset_db: 0.0,
            uav_noise: false,
            modulation: Modulation::Qpsk,
        }
    }

    /// SISO, identity channels, no UAV noise, 100 dB at the CU.
    fn siso(nonlinearity: Nonlinearity, beta: f64) -> RelaySpec {
        let mut s = spec();
        s.nt = 1;
        s.nu = 1;
        s.ncu = 1;
        s.uplink = ChannelModel::Identity;
        s.fronthaul = ChannelModel::Identity;
        s.nonlinearity = nonlinearity;
        s.beta = beta;
        s.snr_db = 100.0;
        s
    }

    fn run(s: &RelaySpec, n: usize, seed: u64) -> Frame {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let (mut u, mut d) = (s.uplink.clone(), s.fronthaul.clone());
        simulate_frame(s, &mut u, &mut d, n, &mut rng).unwrap()
    }

    #[test]
    fn noiseless_linear_chain_is_x_a() {
        let mut s = spec();
        s.snr_db = 100.0;
        let f = run(&s, 50, 1);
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
        // SISO identity channels, no noise, beta = -0.1, QPSK |x| = 1: y = x (1 - 0.15) exactly
        // (|x|^2 = 1 is inside the monotone region |r|^2 < 1/0.45), and the AGC undoes the
        // compression: g = 1 / 0.85.
        let f = run(&siso(Nonlinearity::ThirdOrder, -0.1), 10, 2);
        assert!((f.gain - 1.0 / 0.85).abs() < 1e-12, "{}", f.gain);
        for k in 0..10 {
            assert!((f.y[(k, 0)] - f.x[(k, 0)]).norm() < 1e-4);
        }
    }

    #[test]
    fn rapp_hand_value() {
        // SISO identity, no UAV noise: P_in = 1, A_sat^2 = 10^0.3 at 3 dB back-off; QPSK
        // |x| = 1 gives |y| = 1 / (1 + 10^-0.6)^(1/4) = 0.945 52, and the AGC undoes it.
        let mut s = siso(Nonlinearity::Rapp, 0.0);
        assert!((s.mean_input_power() - 1.0).abs() < 1e-15);
        assert!((s.saturation_amplitude() - 10f64.powf(0.15)).abs() < 1e-15);
        let f = run(&s, 10, 2);
        let y = 1.0 / (1.0 + 10f64.powf(-0.6)).powf(0.25);
        assert!((y - 0.945_52).abs() < 1e-5, "{y}");
        assert!((f.gain - 1.0 / y).abs() < 1e-12, "{}", f.gain);
        // 0 dB back-off, p = 1: |y| = 1 / sqrt(2) at |r| = A_sat.
        s.input_backoff_db = 0.0;
        s.rapp_smoothness = 1.0;
        let a = s.amplifier().unwrap();
        assert!((a.output_magnitude(1.0) - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15);
        // With UAV noise on a 2-stream Rayleigh uplink: P_in = N_t + s_u^2 = 2 + 2 / snr.
        let mut m = spec();
        m.uav_noise = true;
        m.snr_db = 10.0;
        assert!((m.mean_input_power() - 2.2).abs() < 1e-12);
    }

    #[test]
    fn third_order_holds_its_peak_instead_of_folding() {
        // beta = -0.1: b = -0.15, monotone while |r|^2 < 1 / 0.45 = 2.22; peak (2/3) sqrt(2.22).
        let a = Amplifier::third_order(-0.1).unwrap();
        let peak = (2.0 / 3.0) * (1.0f64 / 0.45).sqrt();
        assert!((a.output_magnitude((1.0f64 / 0.45).sqrt()) - peak).abs() < 1e-12);
        // |r|^2 = 4: the raw polynomial gives 2 (1 - 0.6) = 0.8 < peak; |r|^2 = 8 it gives
        // sqrt 8 (1 - 1.2) < 0 (fold-over); both are held at the peak here, phase kept.
        assert!((a.output_magnitude(2.0) - peak).abs() < 1e-12);
        let r = C64::from_polar(8f64.sqrt(), 0.7);
        let y = a.apply(r);
        assert!((y.norm() - peak).abs() < 1e-12 && (y.arg() - 0.7).abs() < 1e-12);
        // beta >= 0 (expansion) is monotone everywhere and not clipped.
        let e = Amplifier::third_order(0.2).unwrap();
        assert!((e.output_magnitude(3.0) - 3.0 * (1.0 + 0.3 * 9.0)).abs() < 1e-12);
        assert!(Amplifier::third_order(-11.0).is_err());
        assert!(Amplifier::third_order(f64::NAN).is_err());
        assert!(Amplifier::rapp(0.0, 2.0).is_err());
        assert!(Amplifier::rapp(1.0, 0.0).is_err());
    }

    #[test]
    fn matching_backoff_puts_the_third_order_peak_at_a_sat() {
        // beta at IBO 3 dB over P_in = 2: the peak input power is 2 * 10^0.3 = A_sat^2.
        let beta = third_order_beta_at_backoff(3.0, 2.0);
        let a = Amplifier::third_order(beta).unwrap();
        match a {
            Amplifier::ThirdOrder { clip_r2, .. } => {
                assert!((clip_r2 - 2.0 * 10f64.powf(0.3)).abs() < 1e-12)
            }
            _ => panic!("{a:?}"),
        }
        // The issue's beta = -0.1 is a back-off of 10 log10(2.22 / 2) = 0.46 dB at N_t = 2.
        assert!(
            (third_order_beta_at_backoff(10.0 * (1.0 / 0.9f64).log10(), 2.0) + 0.1).abs() < 1e-12
        );
    }

    #[test]
    fn linear_and_none_agree_and_rapp_at_large_backoff_is_linear() {
        // Same seed, same draws: `none` is the identity; Rapp 40 dB backed off differs from it
        // by less than 1e-7 relative (|r| / A_sat ~ 1e-2 for most samples).
        let mut s = spec();
        s.uav_noise = true;
        let lin = run(&s, 200, 5);
        s.nonlinearity = Nonlinearity::ThirdOrder;
        s.beta = 0.0;
        let third = run(&s, 200, 5);
        assert!((&lin.y - &third.y).norm() < 1e-12 * lin.y.norm());
        s.nonlinearity = Nonlinearity::Rapp;
        s.input_backoff_db = 40.0;
        let rapp = run(&s, 200, 5);
        assert!(
            (&lin.y - &rapp.y).norm() < 1e-5 * lin.y.norm(),
            "{}",
            (&lin.y - &rapp.y).norm() / lin.y.norm()
        );
        assert_eq!(lin.sym, rapp.sym);
    }

    #[test]
    fn paper_literal_adds_a_real_offset_and_needs_square_antennas() {
        let mut s = spec();
        s.nonlinearity = Nonlinearity::PaperLiteral;
        s.nu = 3;
        assert!(matches!(s.check(), Err(MimoError::Antennas(_))));
        let s = siso(Nonlinearity::PaperLiteral, 0.2);
        s.check().unwrap();
        let f = run(&s, 10, 3);
        // y = g (x + 0.3), |x| = 1.
        for k in 0..10 {
            let want = (f.x[(k, 0)] + 0.3) * f.gain;
            assert!((f.y[(k, 0)] - want).norm() < 1e-4);
        }
        let note = Nonlinearity::PaperLiteral.note().unwrap();
        assert!(
            note.contains("intercept") && note.contains("offset"),
            "{note}"
        );
        assert!(Nonlinearity::ThirdOrder.note().unwrap().contains("peak"));
        assert_eq!(Nonlinearity::Rapp.note(), None);
        assert_eq!(Nonlinearity::None.note(), None);
    }

    #[test]
    fn refusals_name_the_field() {
        let cases: [Refusal; 5] = [
            (|s| s.rapp_smoothness = 0.0, "rapp_smoothness"),
            (|s| s.rapp_smoothness = f64::INFINITY, "rapp_smoothness"),
            (|s| s.input_backoff_db = f64::NAN, "input_backoff_db"),
            (|s| s.input_backoff_db = 41.0, "input_backoff_db"),
            (|s| s.beta = -10.5, "beta"),
        ];
        for (edit, field) in cases {
            let mut s = spec();
            edit(&mut s);
            let e = s.check().unwrap_err();
            assert!(
                matches!(&e, MimoError::OutOfRange { name, .. } if *name == field),
                "{e}"
            );
            // simulate_frame refuses too (no panic).
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
            let (mut u, mut d) = (s.uplink.clone(), s.fronthaul.clone());
            assert_eq!(
                simulate_frame(&s, &mut u, &mut d, 4, &mut rng).unwrap_err(),
                e
            );
        }
        assert_eq!(Nonlinearity::default(), Nonlinearity::Rapp);
        assert_eq!(
            (DEFAULT_RAPP_SMOOTHNESS, DEFAULT_INPUT_BACKOFF_DB),
            (2.0, 3.0)
        );
        for n in Nonlinearity::NAMES {
            assert_eq!(Nonlinearity::from_name(n).map(|k| k.name()), Some(n));
        }
    }

    proptest! {
        #[test]
        fn rapp_is_below_saturation_and_increasing(
            a_sat in 0.01f64..100.0, p in 0.5f64..10.0, u in 0.0f64..50.0, v in 0.0f64..50.0,
            phase in -3.0f64..3.0,
        ) {
            let amp = Amplifier::rapp(a_sat, p).unwrap();
            let (lo, hi) = if u <= v { (u, v) } else { (v, u) };
            let (ylo, yhi) = (amp.output_magnitude(lo * a_sat), amp.output_magnitude(hi * a_sat));
            // Below A_sat (up to rounding at deep saturation) and never decreasing.
            prop_assert!(yhi <= a_sat * (1.0 + 1e-15), "{yhi} > {a_sat}");
            prop_assert!(yhi >= ylo * (1.0 - 1e-15), "{ylo} -> {yhi}");
            // Strictly, where the curve is not flat to rounding (|r| <= 2 A_sat).
            if hi <= 2.0 && hi - lo > 1e-6 {
                prop_assert!(yhi > ylo && yhi < a_sat, "{lo} {hi}: {ylo} {yhi}");
            }
            // Phase preserved (no AM/PM).
            let y = amp.apply(C64::from_polar(hi * a_sat, phase));
            if hi > 0.0 {
                prop_assert!((y.arg() - phase).abs() < 1e-12);
            }
        }

        #[test]
        fn third_order_never_folds_over(beta in -10.0f64..10.0, u in 0.0f64..30.0, v in 0.0f64..30.0) {
            let amp = Amplifier::third_order(beta).unwrap();
            let (lo, hi) = if u <= v { (u, v) } else { (v, u) };
            let (ylo, yhi) = (amp.output_magnitude(lo), amp.output_magnitude(hi));
            prop_assert!(ylo >= 0.0 && yhi.is_finite());
            prop_assert!(yhi >= ylo * (1.0 - 1e-15), "beta {beta}: |y({lo})| = {ylo} > |y({hi})| = {yhi}");
        }
    }
}
