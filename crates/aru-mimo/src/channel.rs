//! Small-scale MIMO channels, row-vector convention: `H` is `N_t x N_r` and `y = x H`.
//!
//! * i.i.d. Rayleigh: entries `CN(0, 1)`;
//! * geometric (Heath et al. 2016, docs/model.md §5): `H = sqrt(N_t N_r) sum_l g_l conj(a_t,l) a_r,l^T`
//!   with `sum_l E|g_l|^2 = 1`, so `E ||H||_F^2 = N_t N_r` as for Rayleigh. Out of LoS every
//!   path gain is `CN(0, 1/L)`; in LoS the first path (along the geometric line of sight) also
//!   carries a specular part: `g_1 = sqrt(K/(K+1)) e^{j phi} + CN(0, 1/((K+1) L))` and the
//!   others are `CN(0, 1/((K+1) L))` (Rician K-factor = specular over diffuse power). The
//!   other paths' directions are uniform on the sphere at each end.
//!
//! Large-scale gain (path loss) is not in `H`: callers put it in the SNR.

use crate::array::Array;
use crate::{C64, CMatrix, MimoError};
use rand::{Rng, RngExt};
use rand_distr::{Distribution, StandardNormal};

/// One `CN(0, 1)` draw.
#[inline]
pub fn complex_normal<R: Rng + ?Sized>(rng: &mut R) -> C64 {
    let re: f64 = StandardNormal.sample(rng);
    let im: f64 = StandardNormal.sample(rng);
    C64::new(
        re * std::f64::consts::FRAC_1_SQRT_2,
        im * std::f64::consts::FRAC_1_SQRT_2,
    )
}

/// Fills `h` with i.i.d. `CN(0, 1)` entries.
#[inline]
pub fn rayleigh_into<R: Rng + ?Sized>(h: &mut CMatrix, rng: &mut R) {
    for z in h.as_mut_slice() {
        *z = complex_normal(rng);
    }
}

/// A direction uniform on the unit sphere.
pub fn random_direction<R: Rng + ?Sized>(rng: &mut R) -> [f64; 3] {
    let z: f64 = rng.random_range(-1.0..=1.0);
    let phi: f64 = rng.random_range(0.0..std::f64::consts::TAU);
    let r = (1.0 - z * z).max(0.0).sqrt();
    [r * phi.cos(), r * phi.sin(), z]
}

/// The narrowband geometric channel between two arrays.
#[derive(Debug, Clone, PartialEq)]
pub struct GeometricChannel {
    /// Transmit array (`N_t` elements, the rows of `H`).
    pub tx: Array,
    /// Receive array (`N_r` elements, the columns of `H`).
    pub rx: Array,
    /// Number of paths `L >= 1`.
    pub paths: usize,
    /// Rician K-factor of the first path in LoS, linear.
    pub k_factor: f64,
    a_t: Vec<C64>,
    a_r: Vec<C64>,
}

impl GeometricChannel {
    /// A geometric channel; `k_factor_db` is the Rician K-factor in dB.
    pub fn new(tx: Array, rx: Array, paths: usize, k_factor_db: f64) -> Result<Self, MimoError> {
        if paths == 0 || paths > 1000 {
            return Err(MimoError::range("paths", paths, "1 to 1000"));
        }
        if !(-100.0..=100.0).contains(&k_factor_db) {
            return Err(MimoError::range(
                "k_factor_db",
                k_factor_db,
                "[-100, 100] dB",
            ));
        }
        if tx.is_empty() || rx.is_empty() {
            return Err(MimoError::Antennas(
                "a geometric channel needs at least one element at each end".into(),
            ));
        }
        let (nt, nr) = (tx.len(), rx.len());
        Ok(Self {
            tx,
            rx,
            paths,
            k_factor: aru_radio::db_to_linear(k_factor_db),
            a_t: vec![C64::new(0.0, 0.0); nt],
            a_r: vec![C64::new(0.0, 0.0); nr],
        })
    }

    /// Draws `H` (`N_t x N_r`) into `h`. `los_dir` is the unit direction from the transmitter
    /// toward the receiver (the receiver sees the opposite one); `None` draws it uniformly on
    /// the sphere. `los` says whether the link is in line of sight (Rician first path).
    pub fn sample_into<R: Rng + ?Sized>(
        &mut self,
        los_dir: Option<[f64; 3]>,
        los: bool,
        h: &mut CMatrix,
        rng: &mut R,
    ) {
        self.sample(los_dir, None, los, h, rng);
    }

    /// The steering vectors `(a_t, a_r)` of the first path along `dir` (transmit side; the
    /// receiver sees `-dir`), for [`GeometricChannel::sample_into_along`].
    pub(crate) fn los_steering(&self, dir: [f64; 3]) -> (Vec<C64>, Vec<C64>) {
        (
            self.tx.steering(dir),
            self.rx.steering([-dir[0], -dir[1], -dir[2]]),
        )
    }

    /// [`GeometricChannel::sample_into`] with the first path along the direction whose
    /// steering vectors [`GeometricChannel::los_steering`] computed: the same draws and the
    /// same `H`, without recomputing the fixed first path's steering.
    pub(crate) fn sample_into_along<R: Rng + ?Sized>(
        &mut self,
        steering: &(Vec<C64>, Vec<C64>),
        los: bool,
        h: &mut CMatrix,
        rng: &mut R,
    ) {
        self.sample(None, Some(steering), los, h, rng);
    }

    fn sample<R: Rng + ?Sized>(
        &mut self,
        los_dir: Option<[f64; 3]>,
        los_steering: Option<&(Vec<C64>, Vec<C64>)>,
        los: bool,
        h: &mut CMatrix,
        rng: &mut R,
    ) {
        let (nt, nr) = (self.tx.len(), self.rx.len());
        debug_assert_eq!(h.shape(), (nt, nr));
        h.fill(C64::new(0.0, 0.0));
        let l = self.paths as f64;
        let k = self.k_factor;
        let diffuse_sd = if los {
            (1.0 / ((k + 1.0) * l)).sqrt()
        } else {
            (1.0 / l).sqrt()
        };
        let amp = ((nt * nr) as f64).sqrt();
        for path in 0..self.paths {
            let fixed = if path == 0 { los_steering } else { None };
            let dirs = match fixed {
                Some(_) => None,
                None if path == 0 => {
                    let d = los_dir.unwrap_or_else(|| random_direction(rng));
                    Some((d, [-d[0], -d[1], -d[2]]))
                }
                None => Some((random_direction(rng), random_direction(rng))),
            };
            let mut g = complex_normal(rng) * diffuse_sd;
            if path == 0 && los {
                let phi: f64 = rng.random_range(0.0..std::f64::consts::TAU);
                g += C64::from_polar((k / (k + 1.0)).sqrt(), phi);
            }
            g *= amp;
            if let Some((dt, dr)) = dirs {
                self.tx.steering_into(dt, &mut self.a_t);
                self.rx.steering_into(dr, &mut self.a_r);
            }
            let (a_t, a_r) = match fixed {
                Some((t, r)) => (t.as_slice(), r.as_slice()),
                None => (self.a_t.as_slice(), self.a_r.as_slice()),
            };
            for (j, ar) in a_r.iter().enumerate() {
                let gar = g * ar;
                for (i, at) in a_t.iter().enumerate() {
                    h[(i, j)] += at.conj() * gar;
                }
            }
        }
    }
}

/// Which small-scale channel a link uses.
#[derive(Debug, Clone, PartialEq)]
pub enum ChannelModel {
    /// `H = I` (needs `N_t = N_r`): the AWGN channel, for closed-form checks.
    Identity,
    /// i.i.d. Rayleigh.
    Rayleigh,
    /// Geometric, with random directions and the link in LoS with probability `p_los`.
    Geometric {
        /// The channel.
        channel: GeometricChannel,
        /// Probability that the link is in LoS (Rician first path).
        p_los: f64,
    },
}

impl ChannelModel {
    /// A geometric model between `tx` and `rx` arrays with random directions.
    pub fn geometric(
        tx: Array,
        rx: Array,
        paths: usize,
        k_factor_db: f64,
        p_los: f64,
    ) -> Result<Self, MimoError> {
        if !(0.0..=1.0).contains(&p_los) {
            return Err(MimoError::range("p_los", p_los, "[0, 1]"));
        }
        Ok(Self::Geometric {
            channel: GeometricChannel::new(tx, rx, paths, k_factor_db)?,
            p_los,
        })
    }

    /// Draws one channel into `h` (its shape fixes `N_t x N_r`).
    pub fn sample_into<R: Rng + ?Sized>(&mut self, h: &mut CMatrix, rng: &mut R) {
        match self {
            Self::Identity => {
                h.fill(C64::new(0.0, 0.0));
                h.fill_diagonal(C64::new(1.0, 0.0));
            }
            Self::Rayleigh => rayleigh_into(h, rng),
            Self::Geometric { channel, p_los } => {
                let los = rng.random_bool(p_los.clamp(0.0, 1.0));
                channel.sample_into(None, los, h, rng);
            }
        }
    }

    /// Checks that the model fits an `nt x nr` channel.
    pub fn check_shape(&self, nt: usize, nr: usize) -> Result<(), MimoError> {
        match self {
            Self::Identity if nt != nr => Err(MimoError::Antennas(format!(
                "the identity (AWGN) channel needs as many transmit as receive antennas, found {nt} x {nr}"
            ))),
            Self::Geometric { channel, .. } if channel.tx.len() != nt || channel.rx.len() != nr => {
                Err(MimoError::Antennas(format!(
                    "the geometric channel's arrays have {} x {} elements, the link needs {nt} x {nr}",
                    channel.tx.len(),
                    channel.rx.len()
                )))
            }
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn rayleigh_entries_have_unit_power() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut h = CMatrix::zeros(2, 100);
        let mut sum = 0.0;
        let mut mean = C64::new(0.0, 0.0);
        let n = 2000;
        for _ in 0..n {
            rayleigh_into(&mut h, &mut rng);
            sum += h.iter().map(|z| z.norm_sqr()).sum::<f64>();
            mean += h.iter().sum::<C64>();
        }
        let count = (n * 200) as f64;
        // E|h|^2 = 1 with standard error 1/sqrt(count) = 0.0016.
        assert!((sum / count - 1.0).abs() < 0.01, "{}", sum / count);
        assert!((mean / count).norm() < 0.01);
    }

    #[test]
    fn geometric_power_is_nt_nr_in_and_out_of_los() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        let mut g = GeometricChannel::new(Array::ula(2), Array::ura(5, 4), 3, 10.0).unwrap();
        let mut h = CMatrix::zeros(2, 20);
        for los in [true, false] {
            let n = 20_000;
            let mut sum = 0.0;
            for _ in 0..n {
                g.sample_into(None, los, &mut h, &mut rng);
                sum += h.iter().map(|z| z.norm_sqr()).sum::<f64>();
            }
            let mean = sum / n as f64 / 40.0;
            assert!((mean - 1.0).abs() < 0.03, "los {los}: {mean}");
        }
    }

    #[test]
    fn single_path_pure_los_is_rank_one_with_known_entries() {
        // L = 1, K huge: H = sqrt(NtNr) e^{j phi} conj(a_t) a_r^T, |H_ij| = 1 for every entry.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut g = GeometricChannel::new(Array::ula(2), Array::ula(4), 1, 100.0).unwrap();
        let mut h = CMatrix::zeros(2, 4);
        let dir = [0.6, 0.8, 0.0];
        g.sample_into(Some(dir), true, &mut h, &mut rng);
        for z in h.iter() {
            assert!((z.norm() - 1.0).abs() < 1e-4, "{z}");
        }
        // Rank one: the 2 x 2 minors vanish.
        let m = h[(0, 0)] * h[(1, 1)] - h[(0, 1)] * h[(1, 0)];
        assert!(m.norm() < 1e-4);
        // Receive phase progression: arrival from -dir, element pitch 1/2: e^{-j pi 0.6}.
        let ratio = h[(0, 1)] / h[(0, 0)];
        let want = C64::from_polar(1.0, -std::f64::consts::PI * 0.6);
        assert!((ratio - want).norm() < 1e-4, "{ratio} {want}");
    }

    #[test]
    fn geometric_refuses_bad_parameters() {
        assert!(GeometricChannel::new(Array::ula(2), Array::ula(2), 0, 10.0).is_err());
        assert!(ChannelModel::geometric(Array::ula(2), Array::ula(2), 3, 10.0, 1.5).is_err());
        assert!(ChannelModel::Identity.check_shape(2, 3).is_err());
    }

    #[test]
    fn precomputed_first_path_gives_the_same_channel() {
        let mut g = GeometricChannel::new(Array::ula(2), Array::ura(25, 4), 3, 10.0).unwrap();
        let dir = crate::array::unit_direction([200.0, 100.0, 150.0], [0.0, 400.0, 25.0]);
        let st = g.los_steering(dir);
        let (mut a, mut b) = (CMatrix::zeros(2, 100), CMatrix::zeros(2, 100));
        let mut r1 = Xoshiro256PlusPlus::seed_from_u64(8);
        let mut r2 = Xoshiro256PlusPlus::seed_from_u64(8);
        for los in [true, false, true] {
            g.sample_into(Some(dir), los, &mut a, &mut r1);
            g.sample_into_along(&st, los, &mut b, &mut r2);
            assert_eq!(a, b);
        }
    }
}
