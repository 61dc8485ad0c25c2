//! MIMO capacity: equal-power log-det, water-filling, Monte Carlo ergodic and outage capacity,
//! and the ergodic fronthaul rate between a UAV position and a tower.
//!
//! SNR convention: `snr` is the total transmit power over the noise power per receive antenna
//! (linear), for a channel with unit-power entries, so `C = log2 det(I + (snr / N_t) H H^H)`.
//! The determinant is taken on the smaller Gram matrix (`H H^H` or `H^H H`, the same non-zero
//! eigenvalues): for the 2 x 100 fronthaul it is a 2 x 2 determinant in closed form.

use crate::array::{Array, unit_direction};
use crate::channel::{ChannelModel, GeometricChannel};
use crate::{C64, CMatrix, MimoError};
use aru_radio::A2gModel;
use rand::{Rng, RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Trials per Monte Carlo chunk: the unit of parallel work, each with its own RNG seeded from
/// `(seed, chunk index)`, results combined in chunk order.
pub const CHUNK_TRIALS: usize = 4096;

/// Writes the smaller Gram matrix of `h` into `g` (`m x m`, `m = min(N_t, N_r)`):
/// `H H^H` if `N_t <= N_r`, else `H^H H`. `g` must already be `m x m`.
pub fn gram_into(h: &CMatrix, g: &mut CMatrix) {
    let (nt, nr) = h.shape();
    debug_assert_eq!(g.shape(), (nt.min(nr), nt.min(nr)));
    if nt <= nr {
        if nt == 2 {
            // The fronthaul case: three sums over contiguous column pairs.
            let s = h.as_slice();
            let (mut g00, mut g11) = (0.0, 0.0);
            let mut g01 = C64::new(0.0, 0.0);
            for col in s.chunks_exact(2) {
                let (a, b) = (col[0], col[1]);
                g00 += a.norm_sqr();
                g11 += b.norm_sqr();
                g01 += a * b.conj();
            }
            g[(0, 0)] = C64::new(g00, 0.0);
            g[(1, 1)] = C64::new(g11, 0.0);
            g[(0, 1)] = g01;
            g[(1, 0)] = g01.conj();
            return;
        }
        g.fill(C64::new(0.0, 0.0));
        for j in 0..nr {
            let col = h.column(j);
            for a in 0..nt {
                for b in a..nt {
                    g[(a, b)] += col[a] * col[b].conj();
                }
            }
        }
    } else {
        g.fill(C64::new(0.0, 0.0));
        for a in 0..nr {
            for b in a..nr {
                let ca = h.column(a);
                let cb = h.column(b);
                let mut s = C64::new(0.0, 0.0);
                for i in 0..nt {
                    s += ca[i].conj() * cb[i];
                }
                g[(a, b)] = s;
            }
        }
    }
    let m = g.nrows();
    for a in 0..m {
        g[(a, a)].im = 0.0;
        for b in a + 1..m {
            g[(b, a)] = g[(a, b)].conj();
        }
    }
}

/// `log2 det(I + c G)` for a Hermitian positive semi-definite `G` and `c >= 0`, by closed form
/// for `m <= 2` and Cholesky otherwise (into the scratch `work`, same shape as `g`).
pub fn log2_det_i_plus(g: &CMatrix, c: f64, work: &mut CMatrix) -> f64 {
    let m = g.nrows();
    match m {
        0 => 0.0,
        1 => (c * g[(0, 0)].re).ln_1p() * std::f64::consts::LOG2_E,
        2 => {
            let a = 1.0 + c * g[(0, 0)].re;
            let d = 1.0 + c * g[(1, 1)].re;
            let det = a * d - c * c * g[(0, 1)].norm_sqr();
            det.max(f64::MIN_POSITIVE).log2()
        }
        _ => {
            // Cholesky L L^H of I + cG, log det = 2 sum ln L_kk.
            for a in 0..m {
                for b in 0..m {
                    work[(a, b)] = g[(a, b)] * c;
                }
                work[(a, a)] += 1.0;
            }
            let mut log_det = 0.0;
            for k in 0..m {
                let mut d = work[(k, k)].re;
                for p in 0..k {
                    d -= work[(k, p)].norm_sqr();
                }
                let lkk = d.max(f64::MIN_POSITIVE).sqrt();
                work[(k, k)] = C64::new(lkk, 0.0);
                log_det += lkk.ln();
                for i in k + 1..m {
                    let mut s = work[(i, k)];
                    for p in 0..k {
                        s -= work[(i, p)] * work[(k, p)].conj();
                    }
                    work[(i, k)] = s / lkk;
                }
            }
            2.0 * log_det * std::f64::consts::LOG2_E
        }
    }
}

/// Equal-power capacity `log2 det(I + (snr / N_t) H H^H)` in bit/s/Hz (allocates scratch).
pub fn capacity_equal_power_bps_hz(h: &CMatrix, snr: f64) -> f64 {
    let m = h.nrows().min(h.ncols());
    let mut g = CMatrix::zeros(m, m);
    let mut w = CMatrix::zeros(m, m);
    gram_into(h, &mut g);
    log2_det_i_plus(&g, snr / h.nrows() as f64, &mut w)
}

/// Eigenvalues (ascending) of a Hermitian matrix `g` (`m x m`), via the real symmetric
/// `2m x 2m` embedding `[[Re, -Im], [Im, Re]]` (each eigenvalue appears twice) and cyclic
/// Jacobi rotations. `work` is `2m x 2m` real scratch; `out` gets `m` values.
pub fn hermitian_eigenvalues(g: &CMatrix, work: &mut nalgebra::DMatrix<f64>, out: &mut Vec<f64>) {
    let m = g.nrows();
    out.clear();
    if m == 1 {
        out.push(g[(0, 0)].re);
        return;
    }
    if m == 2 {
        let a = g[(0, 0)].re;
        let d = g[(1, 1)].re;
        let half = 0.5 * (a + d);
        let disc = (0.25 * (a - d) * (a - d) + g[(0, 1)].norm_sqr()).sqrt();
        out.push(half - disc);
        out.push(half + disc);
        return;
    }
    let n = 2 * m;
    for a in 0..m {
        for b in 0..m {
            let z = g[(a, b)];
            work[(a, b)] = z.re;
            work[(a + m, b + m)] = z.re;
            work[(a, b + m)] = -z.im;
            work[(a + m, b)] = z.im;
        }
    }
    for _sweep in 0..100 {
        let mut off = 0.0;
        for p in 0..n {
            for q in p + 1..n {
                off += work[(p, q)] * work[(p, q)];
            }
        }
        if off < 1e-30 {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = work[(p, q)];
                if apq.abs() < 1e-300 {
                    continue;
                }
                let theta = (work[(q, q)] - work[(p, p)]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let akp = work[(k, p)];
                    let akq = work[(k, q)];
                    work[(k, p)] = c * akp - s * akq;
                    work[(k, q)] = s * akp + c * akq;
                }
                for k in 0..n {
                    let apk = work[(p, k)];
                    let aqk = work[(q, k)];
                    work[(p, k)] = c * apk - s * aqk;
                    work[(q, k)] = s * apk + c * aqk;
                }
            }
        }
    }
    let mut all: Vec<f64> = (0..n).map(|k| work[(k, k)]).collect();
    all.sort_by(f64::total_cmp);
    out.extend(all.iter().step_by(2).copied());
}

/// Water-filling capacity `max sum log2(1 + p_k lambda_k)` subject to `sum p_k = snr`, for the
/// eigenvalues `lambda_k` of `H H^H` (noise power 1). Returns the capacity in bit/s/Hz.
pub fn water_filling_bps_hz(eigenvalues: &[f64], snr: f64) -> f64 {
    // Active set: the largest eigenvalues; the water level mu = (snr + sum 1/lambda) / k.
    let mut lam: [f64; 64] = [0.0; 64];
    let mut n = 0;
    for &l in eigenvalues.iter().filter(|l| **l > 1e-300).take(64) {
        lam[n] = l;
        n += 1;
    }
    let lam = &mut lam[..n];
    lam.sort_by(|a, b| b.total_cmp(a));
    let mut k = lam.len();
    while k > 0 {
        let inv_sum: f64 = lam[..k].iter().map(|l| 1.0 / l).sum();
        let mu = (snr + inv_sum) / k as f64;
        if mu > 1.0 / lam[k - 1] {
            return lam[..k].iter().map(|l| (mu * l).log2()).sum();
        }
        k -= 1;
    }
    0.0
}

/// A Monte Carlo mean with its standard error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    /// Sample mean.
    pub mean: f64,
    /// Standard error of the mean (sample standard deviation / sqrt(n)).
    pub std_error: f64,
    /// Number of samples.
    pub n: usize,
}

/// Running mean and sum of squared deviations (Welford), combined in order (Chan et al.).
#[derive(Debug, Clone, Copy, Default)]
struct Moments {
    n: f64,
    mean: f64,
    m2: f64,
}

impl Moments {
    #[inline]
    fn push(&mut self, x: f64) {
        self.n += 1.0;
        let d = x - self.mean;
        self.mean += d / self.n;
        self.m2 += d * (x - self.mean);
    }

    fn merge(&mut self, o: &Moments) {
        if o.n == 0.0 {
            return;
        }
        let n = self.n + o.n;
        let d = o.mean - self.mean;
        self.mean += d * o.n / n;
        self.m2 += o.m2 + d * d * self.n * o.n / n;
        self.n = n;
    }

    fn estimate(&self) -> Estimate {
        let var = if self.n > 1.0 {
            self.m2 / (self.n - 1.0)
        } else {
            0.0
        };
        Estimate {
            mean: self.mean,
            std_error: (var / self.n.max(1.0)).sqrt(),
            n: self.n as usize,
        }
    }
}

/// What `aru link capacity` computes.
#[derive(Debug, Clone)]
pub struct CapacitySpec {
    /// Transmit antennas.
    pub nt: usize,
    /// Receive antennas.
    pub nr: usize,
    /// SNRs, dB (total transmit power over noise per receive antenna).
    pub snr_db: Vec<f64>,
    /// Channel draws (the same draws serve every SNR: common random numbers).
    pub trials: usize,
    /// Outage probability for the outage capacity, in (0, 1).
    pub outage: Option<f64>,
    /// Water-filling instead of equal power.
    pub water_filling: bool,
    /// The channel.
    pub channel: ChannelModel,
}

impl CapacitySpec {
    /// Range checks.
    pub fn check(&self) -> Result<(), MimoError> {
        if !(1..=1024).contains(&self.nt) {
            return Err(MimoError::range("nt", self.nt, "1 to 1024"));
        }
        if !(1..=1024).contains(&self.nr) {
            return Err(MimoError::range("nr", self.nr, "1 to 1024"));
        }
        if self.nt.min(self.nr) > 64 && self.water_filling {
            return Err(MimoError::Antennas(
                "water-filling supports min(nt, nr) <= 64".into(),
            ));
        }
        if self.snr_db.is_empty() {
            return Err(MimoError::range("snr_db", "[]", "at least one SNR"));
        }
        if let Some(s) = self
            .snr_db
            .iter()
            .find(|s| !(s.is_finite() && (-100.0..=100.0).contains(*s)))
        {
            return Err(MimoError::range("snr_db", s, "finite, [-100, 100] dB"));
        }
        if self.trials == 0 || self.trials > 1_000_000_000 {
            return Err(MimoError::range("trials", self.trials, "1 to 1e9"));
        }
        if let Some(p) = self.outage
            && !(p > 0.0 && p < 1.0)
        {
            return Err(MimoError::range("outage", p, "strictly between 0 and 1"));
        }
        self.channel.check_shape(self.nt, self.nr)
    }
}

/// One SNR's Monte Carlo capacity.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CapacityRow {
    /// SNR, dB.
    pub snr_db: f64,
    /// Ergodic (mean) capacity, bit/s/Hz.
    pub ergodic_bps_hz: f64,
    /// Standard error of the ergodic capacity, bit/s/Hz.
    pub std_error: f64,
    /// Outage capacity at the requested probability: the empirical p-quantile, bit/s/Hz.
    pub outage_bps_hz: Option<f64>,
    /// 95% confidence interval of the outage capacity from order statistics, bit/s/Hz.
    pub outage_ci95: Option<[f64; 2]>,
    /// Number of channel draws.
    pub trials: usize,
}

/// The RNG of chunk `chunk` of a run seeded with `seed` (SplitMix-style mixing).
pub fn chunk_rng(seed: u64, chunk: u64) -> Xoshiro256PlusPlus {
    let mut z = seed ^ chunk.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    Xoshiro256PlusPlus::seed_from_u64(z ^ (z >> 31))
}

/// Per-chunk state: buffers reused across trials (no allocation per trial).
struct Worker {
    channel: ChannelModel,
    h: CMatrix,
    g: CMatrix,
    work: CMatrix,
    eig_work: nalgebra::DMatrix<f64>,
    eig: Vec<f64>,
    scale: Vec<f64>,
    water_filling: bool,
}

impl Worker {
    fn new(spec: &CapacitySpec) -> Self {
        let m = spec.nt.min(spec.nr);
        Self {
            channel: spec.channel.clone(),
            h: CMatrix::zeros(spec.nt, spec.nr),
            g: CMatrix::zeros(m, m),
            work: CMatrix::zeros(m, m),
            eig_work: nalgebra::DMatrix::zeros(2 * m, 2 * m),
            eig: Vec::with_capacity(m),
            scale: spec
                .snr_db
                .iter()
                .map(|s| aru_radio::db_to_linear(*s))
                .collect(),
            water_filling: spec.water_filling,
        }
    }

    /// Draws one channel and writes the capacity at every SNR into `out`.
    #[inline]
    fn trial<R: Rng + ?Sized>(&mut self, rng: &mut R, out: &mut [f64]) {
        self.channel.sample_into(&mut self.h, rng);
        gram_into(&self.h, &mut self.g);
        let nt = self.h.nrows() as f64;
        if self.water_filling {
            hermitian_eigenvalues(&self.g, &mut self.eig_work, &mut self.eig);
            for (o, snr) in out.iter_mut().zip(&self.scale) {
                *o = water_filling_bps_hz(&self.eig, *snr);
            }
        } else {
            for (o, snr) in out.iter_mut().zip(&self.scale) {
                *o = log2_det_i_plus(&self.g, snr / nt, &mut self.work);
            }
        }
    }
}

struct ChunkOut {
    moments: Vec<Moments>,
    values: Vec<Vec<f64>>,
}

/// Ergodic (and optionally outage) capacity by Monte Carlo, parallel over fixed chunks of
/// [`CHUNK_TRIALS`] draws on the rayon pool; bit-identical for a seed whatever the thread count.
pub fn monte_carlo_capacity(spec: &CapacitySpec, seed: u64) -> Result<Vec<CapacityRow>, MimoError> {
    spec.check()?;
    let k = spec.snr_db.len();
    let chunks = spec.trials.div_ceil(CHUNK_TRIALS);
    let keep = spec.outage.is_some();
    let outs: Vec<ChunkOut> = (0..chunks)
        .into_par_iter()
        .map(|c| {
            let n = CHUNK_TRIALS.min(spec.trials - c * CHUNK_TRIALS);
            let mut rng = chunk_rng(seed, c as u64);
            let mut w = Worker::new(spec);
            let mut caps = vec![0.0; k];
            let mut moments = vec![Moments::default(); k];
            let mut values = if keep {
                vec![Vec::with_capacity(n); k]
            } else {
                Vec::new()
            };
            for _ in 0..n {
                w.trial(&mut rng, &mut caps);
                for (i, c) in caps.iter().enumerate() {
                    moments[i].push(*c);
                    if keep {
                        values[i].push(*c);
                    }
                }
            }
            ChunkOut { moments, values }
        })
        .collect();
    let mut rows = Vec::with_capacity(k);
    for (i, snr_db) in spec.snr_db.iter().enumerate() {
        let mut m = Moments::default();
        for o in &outs {
            m.merge(&o.moments[i]);
        }
        let est = m.estimate();
        let (outage_bps_hz, outage_ci95) = match spec.outage {
            Some(p) => {
                let mut all: Vec<f64> = outs
                    .iter()
                    .flat_map(|o| o.values[i].iter().copied())
                    .collect();
                all.sort_by(f64::total_cmp);
                let (q, ci) = quantile_with_ci(&all, p);
                (Some(q), Some(ci))
            }
            None => (None, None),
        };
        rows.push(CapacityRow {
            snr_db: *snr_db,
            ergodic_bps_hz: est.mean,
            std_error: est.std_error,
            outage_bps_hz,
            outage_ci95,
            trials: est.n,
        });
    }
    Ok(rows)
}

/// The empirical `p`-quantile of sorted values (the smallest `x` with `F_n(x) >= p`) and a
/// distribution-free 95% interval from the binomial order statistics `n p -/+ 1.96 sqrt(n p (1-p))`.
pub fn quantile_with_ci(sorted: &[f64], p: f64) -> (f64, [f64; 2]) {
    let n = sorted.len();
    if n == 0 {
        return (f64::NAN, [f64::NAN, f64::NAN]);
    }
    let idx = |r: f64| -> usize { (r.ceil() as isize - 1).clamp(0, n as isize - 1) as usize };
    let np = n as f64 * p;
    let half = 1.96 * (np * (1.0 - p)).sqrt();
    (
        sorted[idx(np)],
        [sorted[idx(np - half)], sorted[idx(np + half + 1.0)]],
    )
}

/// How the large-scale gain of the fronthaul is set per channel draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LargeScale {
    /// LoS drawn with probability `P_LoS`; path loss `FSPL + eta_LoS` or `FSPL + eta_NLoS`
    /// to match (the default).
    Conditional,
    /// The mean A2G path loss `FSPL + P_LoS eta_LoS + (1 - P_LoS) eta_NLoS` for every draw
    /// (LoS still drawn with probability `P_LoS` for the Rician first path).
    Mean,
}

/// The fronthaul link from the UAV to a tower.
#[derive(Debug, Clone)]
pub struct FronthaulSpec {
    /// A2G model of the fronthaul.
    pub model: A2gModel,
    /// UAV transmit power (total over its antennas), dBm.
    pub tx_power_dbm: f64,
    /// Noise power per receive antenna at the tower, dBm.
    pub noise_dbm: f64,
    /// UAV transmit antennas (half-wavelength ULA along x).
    pub uav_antennas: usize,
    /// Tower URA rows (along z).
    pub tower_rows: usize,
    /// Tower URA columns (along x).
    pub tower_cols: usize,
    /// Geometric paths L.
    pub paths: usize,
    /// Rician K-factor of the LoS path, dB.
    pub k_factor_db: f64,
    /// Channel draws.
    pub trials: usize,
    /// Large-scale gain per draw.
    pub large_scale: LargeScale,
}

impl FronthaulSpec {
    /// Range checks, naming the field.
    pub fn check(&self) -> Result<(), MimoError> {
        if !(1..=1_000_000_000).contains(&self.trials) {
            return Err(MimoError::range("trials", self.trials, "1 to 1e9"));
        }
        if !(1..=64).contains(&self.uav_antennas) {
            return Err(MimoError::range(
                "uav_antennas",
                self.uav_antennas,
                "1 to 64",
            ));
        }
        let nr = self.tower_rows.saturating_mul(self.tower_cols);
        if nr == 0 || nr > 1 << 20 {
            return Err(MimoError::range("tower_rows * tower_cols", nr, "1 to 2^20"));
        }
        if !(1..=1000).contains(&self.paths) {
            return Err(MimoError::range("paths", self.paths, "1 to 1000"));
        }
        for (name, v, lo, hi) in [
            ("k_factor_db", self.k_factor_db, -100.0, 100.0),
            ("tx_power_dbm", self.tx_power_dbm, -100.0, 100.0),
            ("noise_dbm", self.noise_dbm, -300.0, 100.0),
        ] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(MimoError::range(name, v, format!("finite, [{lo}, {hi}]")));
            }
        }
        Ok(())
    }
}

/// Ergodic equal-power capacity of the geometric fronthaul between `uav_m` and `tower_m`
/// (`[x, y, z]` in metres), bit/s/Hz, with its standard error. The first path follows the
/// geometric line of sight; the LoS state is drawn with the A2G model's `P_LoS`; the SNR is
/// `tx_power_dbm - PL - noise_dbm` (per receive antenna: the array gain is in `H`).
pub fn fronthaul_ergodic_bps_hz<R: Rng + ?Sized>(
    spec: &FronthaulSpec,
    uav_m: [f64; 3],
    tower_m: [f64; 3],
    rng: &mut R,
) -> Result<Estimate, MimoError> {
    spec.check()?;
    let nr = spec.tower_rows * spec.tower_cols;
    let mut geo = GeometricChannel::new(
        Array::ula(spec.uav_antennas),
        Array::ura(spec.tower_rows, spec.tower_cols),
        spec.paths,
        spec.k_factor_db,
    )?;
    let pl = spec.model.evaluate(uav_m, tower_m);
    let env = spec.model.env;
    let dir = unit_direction(uav_m, tower_m);
    let steering = geo.los_steering(dir);
    let nt = spec.uav_antennas;
    let m = nt.min(nr);
    let mut h = CMatrix::zeros(nt, nr);
    let mut g = CMatrix::zeros(m, m);
    let mut work = CMatrix::zeros(m, m);
    let mut mom = Moments::default();
    for _ in 0..spec.trials {
        let los = rng.random_bool(pl.p_los.clamp(0.0, 1.0));
        let pl_db = match spec.large_scale {
            LargeScale::Mean => pl.path_loss_db,
            LargeScale::Conditional => {
                pl.fspl_db + if los { env.eta_los_db } else { env.eta_nlos_db }
            }
        };
        let snr = aru_radio::db_to_linear(spec.tx_power_dbm - pl_db - spec.noise_dbm);
        geo.sample_into_along(&steering, los, &mut h, rng);
        gram_into(&h, &mut g);
        mom.push(log2_det_i_plus(&g, snr / nt as f64, &mut work));
    }
    Ok(mom.estimate())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::special::siso_rayleigh_ergodic_bps_hz;
    use aru_radio::{Environment, LosModel};

    fn spec(nt: usize, nr: usize, snr_db: Vec<f64>, trials: usize) -> CapacitySpec {
        CapacitySpec {
            nt,
            nr,
            snr_db,
            trials,
            outage: None,
            water_filling: false,
            channel: ChannelModel::Rayleigh,
        }
    }

    #[test]
    fn siso_rayleigh_matches_the_closed_form() {
        let snrs = vec![0.0, 10.0, 20.0];
        let rows = monte_carlo_capacity(&spec(1, 1, snrs.clone(), 200_000), 7).unwrap();
        for (r, s) in rows.iter().zip(&snrs) {
            let want = siso_rayleigh_ergodic_bps_hz(aru_radio::db_to_linear(*s));
            // Within 4 standard errors (a false alarm once in ~16 000 runs; the seed is fixed).
            assert!(
                (r.ergodic_bps_hz - want).abs() < 4.0 * r.std_error,
                "{s} dB: {} vs {want} (se {})",
                r.ergodic_bps_hz,
                r.std_error
            );
            assert!(r.std_error < 0.01);
        }
    }

    #[test]
    fn siso_outage_capacity_matches_the_exponential_quantile() {
        // |h|^2 ~ Exp(1): P(C < R) = 1 - exp(-(2^R - 1)/snr), so C_p = log2(1 - snr ln(1 - p)).
        let mut s = spec(1, 1, vec![10.0], 100_000);
        s.outage = Some(0.1);
        let r = &monte_carlo_capacity(&s, 3).unwrap()[0];
        let want = (1.0 - 10.0 * (0.9f64).ln()).log2();
        let got = r.outage_bps_hz.unwrap();
        let ci = r.outage_ci95.unwrap();
        assert!(ci[0] <= want && want <= ci[1], "{got} {ci:?} {want}");
        assert!((got - want).abs() < 0.02, "{got} {want}");
    }

    #[test]
    fn identity_channel_is_n_parallel_awgn_channels() {
        let mut h = CMatrix::zeros(3, 3);
        h.fill_diagonal(C64::new(1.0, 0.0));
        // log2 det(I + snr/3 I) = 3 log2(1 + snr/3).
        let c = capacity_equal_power_bps_hz(&h, 30.0);
        assert!((c - 3.0 * 11f64.log2()).abs() < 1e-12);
        // Water-filling on equal eigenvalues is equal power.
        assert!((water_filling_bps_hz(&[1.0, 1.0, 1.0], 30.0) - c).abs() < 1e-12);
    }

    #[test]
    fn water_filling_hand_case() {
        // lambda = (4, 1), snr = 1: mu = (1 + 1/4 + 1)/2 = 1.125 > 1 -> both active?
        // 1/lambda_2 = 1 < 1.125: yes. C = log2(1.125 * 4) + log2(1.125).
        let c = water_filling_bps_hz(&[1.0, 4.0], 1.0);
        assert!((c - (4.5f64.log2() + 1.125f64.log2())).abs() < 1e-12);
        // snr = 0.5: mu = (0.5 + 1.25)/2 = 0.875 < 1: only lambda = 4, C = log2(1 + 0.5 * 4).
        let c = water_filling_bps_hz(&[1.0, 4.0], 0.5);
        assert!((c - 3f64.log2()).abs() < 1e-12);
        // Water-filling is never below equal power.
        let eq = (1.0f64 + 0.25 * 4.0).log2() + (1.0f64 + 0.25).log2();
        assert!(c >= eq);
    }

    #[test]
    fn cholesky_and_closed_form_agree() {
        let mut rng = chunk_rng(1, 2);
        let mut h = CMatrix::zeros(3, 5);
        crate::channel::rayleigh_into(&mut h, &mut rng);
        let mut g = CMatrix::zeros(3, 3);
        gram_into(&h, &mut g);
        let mut w = CMatrix::zeros(3, 3);
        let c = log2_det_i_plus(&g, 2.0, &mut w);
        // nalgebra's determinant as the oracle.
        let full = CMatrix::identity(3, 3) + &h * h.adjoint() * C64::new(2.0, 0.0);
        let want = full.determinant().re.log2();
        assert!((c - want).abs() < 1e-10, "{c} {want}");
        // A tall H (5 x 3) goes through H^H H: same as the full 5 x 5 determinant.
        let ht = h.transpose();
        let full = CMatrix::identity(5, 5) + &ht * ht.adjoint() * C64::new(6.0 / 5.0, 0.0);
        let want = full.determinant().re.log2();
        assert!((capacity_equal_power_bps_hz(&ht, 6.0) - want).abs() < 1e-9);
        // Eigenvalues: their product is det, their sum the trace.
        let mut ew = nalgebra::DMatrix::zeros(6, 6);
        let mut e = Vec::new();
        hermitian_eigenvalues(&g, &mut ew, &mut e);
        let tr: f64 = (0..3).map(|i| g[(i, i)].re).sum();
        assert!((e.iter().sum::<f64>() - tr).abs() < 1e-9);
        assert!(
            (e.iter().product::<f64>() - g.determinant().re).abs()
                < 1e-8 * g.determinant().re.abs()
        );
    }

    #[test]
    fn capacity_increases_in_snr_and_in_nr() {
        let snrs = vec![-5.0, 0.0, 5.0, 10.0, 20.0];
        let mut prev_nr: Option<Vec<CapacityRow>> = None;
        for nr in [1, 2, 4, 8] {
            // Same seed: common random numbers across SNRs.
            let rows = monte_carlo_capacity(&spec(2, nr, snrs.clone(), 20_000), 11).unwrap();
            for w in rows.windows(2) {
                assert!(w[1].ergodic_bps_hz > w[0].ergodic_bps_hz);
            }
            if let Some(p) = prev_nr {
                for (a, b) in p.iter().zip(&rows) {
                    assert!(
                        b.ergodic_bps_hz > a.ergodic_bps_hz + 5.0 * (a.std_error + b.std_error)
                    );
                }
            }
            prev_nr = Some(rows);
        }
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let mut s = spec(2, 100, vec![0.0, 10.0], 3 * CHUNK_TRIALS + 17);
        s.outage = Some(0.05);
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let a = one.install(|| monte_carlo_capacity(&s, 5)).unwrap();
        let b = two.install(|| monte_carlo_capacity(&s, 5)).unwrap();
        assert_eq!(a, b);
        let c = two.install(|| monte_carlo_capacity(&s, 6)).unwrap();
        assert_ne!(a, c);
    }

    #[test]
    fn large_nr_capacity_approaches_the_array_gain_bound() {
        // 1 x Nr Rayleigh: C = log2(1 + snr |h|^2), |h|^2 ~ Gamma(Nr, 1); for large Nr,
        // E C ~ log2(1 + snr Nr) (Jensen upper bound, tight as Nr grows).
        let r = &monte_carlo_capacity(&spec(1, 100, vec![0.0], 20_000), 1).unwrap()[0];
        let bound = (1.0f64 + 100.0).log2();
        assert!(
            r.ergodic_bps_hz < bound && r.ergodic_bps_hz > bound - 0.02,
            "{}",
            r.ergodic_bps_hz
        );
    }

    #[test]
    fn refusals() {
        let mut s = spec(2, 2, vec![], 10);
        assert!(monte_carlo_capacity(&s, 0).is_err());
        s.snr_db = vec![f64::NAN];
        assert!(monte_carlo_capacity(&s, 0).is_err());
        s.snr_db = vec![0.0];
        s.outage = Some(1.0);
        assert!(monte_carlo_capacity(&s, 0).is_err());
        s.outage = None;
        s.trials = 0;
        assert!(monte_carlo_capacity(&s, 0).is_err());
    }

    #[test]
    fn fronthaul_rate_is_finite_and_drops_with_distance() {
        let fh = FronthaulSpec {
            model: A2gModel::new(Environment::TABLE_I, 6e9, LosModel::Corrected),
            tx_power_dbm: 30.0,
            noise_dbm: -97.0,
            uav_antennas: 2,
            tower_rows: 25,
            tower_cols: 4,
            paths: 3,
            k_factor_db: 10.0,
            trials: 2000,
            large_scale: LargeScale::Conditional,
        };
        let mut rng = chunk_rng(9, 0);
        let tower = [0.0, 400.0, 25.0];
        let near = fronthaul_ergodic_bps_hz(&fh, [40.0, 360.0, 150.0], tower, &mut rng).unwrap();
        let far = fronthaul_ergodic_bps_hz(&fh, [360.0, 40.0, 150.0], tower, &mut rng).unwrap();
        assert!(near.mean > far.mean + 1.0, "{near:?} {far:?}");
        // Upper bound: 2 streams at full array gain, log2 det <= 2 log2(1 + snr Nr / 2)
        // with the LoS-path loss (the smallest).
        let pl = fh.model.evaluate([40.0, 360.0, 150.0], tower);
        let snr = aru_radio::db_to_linear(30.0 - pl.fspl_db - 1.0 + 97.0);
        assert!(near.mean < 2.0 * (1.0 + snr * 100.0 / 2.0).log2() + 0.5);
        assert!(near.std_error > 0.0 && near.n == 2000);
    }

    proptest::proptest! {
        #[test]
        fn capacity_grows_with_snr_and_water_filling_never_loses(seed in 0u64..1000, nt in 1usize..5, nr in 1usize..9, snr_db in -20.0f64..40.0, d_db in 0.01f64..10.0) {
            let mut rng = chunk_rng(seed, 0);
            let mut h = CMatrix::zeros(nt, nr);
            crate::channel::rayleigh_into(&mut h, &mut rng);
            let snr = aru_radio::db_to_linear(snr_db);
            let c0 = capacity_equal_power_bps_hz(&h, snr);
            let c1 = capacity_equal_power_bps_hz(&h, snr * aru_radio::db_to_linear(d_db));
            proptest::prop_assert!(c1 > c0 && c0 > 0.0, "{c0} {c1}");
            // Water-filling over the eigenvalues of H H^H is at least equal power, and the
            // equal-power capacity from the eigenvalues matches the determinant.
            let m = nt.min(nr);
            let mut g = CMatrix::zeros(m, m);
            gram_into(&h, &mut g);
            let mut ew = nalgebra::DMatrix::zeros(2 * m, 2 * m);
            let mut e = Vec::new();
            hermitian_eigenvalues(&g, &mut ew, &mut e);
            let from_eig: f64 = e.iter().map(|l| (1.0 + snr / nt as f64 * l).log2()).sum();
            proptest::prop_assert!((from_eig - c0).abs() < 1e-8 * (1.0 + c0), "{from_eig} {c0}");
            proptest::prop_assert!(water_filling_bps_hz(&e, snr) >= c0 - 1e-9);
        }
    }
}
