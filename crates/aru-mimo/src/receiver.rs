//! Receivers at the CU: zero-forcing and LMMSE from the known effective channel, LMMSE
//! estimated from pilots, and an MLP equaliser trained on pilots with Adam.
//!
//! Each linear receiver is a matrix `W` (`N_cu x N_t`) with `x_hat = y W`:
//! * ZF: `W = A^H (A A^H)^{-1}` for the linear end-to-end channel `A = g H_UL H_DL`
//!   (needs `N_t <= min(N_u, N_cu)`); exact without noise and nonlinearity;
//! * LMMSE (known channel): `W = (A^H A + R)^{-1} A^H` with the CU noise covariance `R`
//!   (UAV noise forwarded plus CU noise), made unbiased (each stream's gain `(A W)_kk` scaled
//!   to 1, as 16-QAM decisions need); it ignores the nonlinearity;
//! * LMMSE from pilots: the sample Wiener filter `W = (Y_p^H Y_p + d I)^{-1} Y_p^H X_p` with a
//!   ridge `d = 1e-9 tr(Y_p^H Y_p) / N_cu`, unbiased with the gains measured on the pilots; it
//!   knows neither the channel nor the noise.
//!
//! The MLP equaliser (`ReceiverKind::Mlp`) takes the pilot-LMMSE outputs (the real and
//! imaginary parts of the `N_t` streams: a sufficient projection of the rank-`N_u` received
//! signal) and learns a residual correction: `x_hat = z + MLP(z)`, tanh hidden layers,
//! trained per frame on that frame's pilots by minimising the mean squared symbol error with
//! Adam. It is trained with candle (`candle-core`, `candle-nn`), behind the `mlp` feature of
//! this crate: weights are initialised from the caller's RNG (Glorot uniform, the last layer
//! at zero so the untrained network is the LMMSE receiver), minibatches are shuffled with it,
//! and the trained weights can be written to and read from bytes. Inference and the weight
//! format are plain Rust and need no feature; without it, [`Mlp::train`] returns
//! [`MimoError::NoMlp`].

use crate::relay::Frame;
use crate::{C64, CMatrix, MimoError};
#[cfg(feature = "mlp")]
use candle_core::{DType, Device, Tensor, Var};
#[cfg(feature = "mlp")]
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use rand::Rng;
#[cfg(feature = "mlp")]
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// Which receiver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Hash, PartialOrd, Ord)]
#[serde(rename_all = "kebab-case")]
pub enum ReceiverKind {
    /// Zero-forcing from the known effective channel.
    Zf,
    /// LMMSE from the known effective channel and noise covariance.
    Lmmse,
    /// LMMSE estimated from the pilots.
    LmmsePilot,
    /// The MLP equaliser on the pilot-LMMSE outputs.
    Mlp,
}

impl ReceiverKind {
    /// Names as typed on the command line.
    pub const NAMES: [&'static str; 4] = ["zf", "lmmse", "lmmse-pilot", "mlp"];

    /// Parses a name.
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "zf" => Self::Zf,
            "lmmse" => Self::Lmmse,
            "lmmse-pilot" => Self::LmmsePilot,
            "mlp" => Self::Mlp,
            _ => return None,
        })
    }

    /// The name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Zf => "zf",
            Self::Lmmse => "lmmse",
            Self::LmmsePilot => "lmmse-pilot",
            Self::Mlp => "mlp",
        }
    }
}

/// Solves the Hermitian positive-definite system `M X = B` (Cholesky, with an LU fallback).
fn solve_hpd(m: CMatrix, b: &CMatrix) -> Result<CMatrix, MimoError> {
    if let Some(ch) = m.clone().cholesky() {
        return Ok(ch.solve(b));
    }
    m.lu()
        .solve(b)
        .ok_or_else(|| MimoError::Antennas("singular matrix in a linear receiver".into()))
}

/// Zero-forcing `W = A^H (A A^H)^{-1}` for `A` (`N_t x N_cu`).
pub fn zf_weights(a: &CMatrix) -> Result<CMatrix, MimoError> {
    let gram = a * a.adjoint();
    let inv = gram.try_inverse().ok_or_else(|| {
        MimoError::Antennas("zero-forcing: the effective channel is rank deficient".into())
    })?;
    Ok(a.adjoint() * inv)
}

/// LMMSE `W = (A^H A + R)^{-1} A^H` for unit-energy symbols and noise covariance `R`,
/// computed as `R^{-1} A^H (I + A R^{-1} A^H)^{-1}` (only an `N_t x N_t` inverse besides the
/// well-conditioned `R`).
pub fn lmmse_weights(a: &CMatrix, r: &CMatrix) -> Result<CMatrix, MimoError> {
    let z = solve_hpd(r.clone(), &a.adjoint())?;
    let nt = a.nrows();
    let inner = CMatrix::identity(nt, nt) + a * &z;
    let inv = inner
        .try_inverse()
        .ok_or_else(|| MimoError::Antennas("LMMSE: singular inner matrix".into()))?;
    Ok(z * inv)
}

/// The pilot Wiener filter `W = (Y_p^H Y_p + d I)^{-1} Y_p^H X_p`.
pub fn pilot_lmmse_weights(yp: &CMatrix, xp: &CMatrix) -> Result<CMatrix, MimoError> {
    let yh = yp.adjoint();
    let mut cov = &yh * yp;
    let n = cov.nrows();
    let tr: f64 = (0..n).map(|i| cov[(i, i)].re).sum();
    let ridge = 1e-9 * tr / n.max(1) as f64 + 1e-300;
    for i in 0..n {
        cov[(i, i)] += ridge;
    }
    solve_hpd(cov, &(yh * xp))
}

/// The linear receiver's weights for a frame (`pilots` first rows are the pilots).
pub fn linear_weights(
    kind: ReceiverKind,
    frame: &Frame,
    pilots: usize,
) -> Result<CMatrix, MimoError> {
    match kind {
        ReceiverKind::Zf => {
            let (nt, nu, ncu) = (frame.h_ul.nrows(), frame.h_ul.ncols(), frame.h_dl.ncols());
            if nt > nu.min(ncu) {
                return Err(MimoError::Antennas(format!(
                    "zero-forcing needs N_t <= N_r at every hop: N_t = {nt}, UAV N_u = {nu}, CU N_cu = {ncu}"
                )));
            }
            zf_weights(&frame.effective_channel())
        }
        ReceiverKind::Lmmse => {
            let a = frame.effective_channel();
            let mut w = lmmse_weights(&a, &frame.noise_covariance())?;
            // Unbiased LMMSE: stream k's signal gain (A W)_kk scaled to 1, so amplitude
            // decisions (16-QAM) see the constellation at its size.
            let aw = &a * &w;
            for k in 0..w.ncols() {
                let b = aw[(k, k)];
                if b.norm() > 1e-300 {
                    let inv = b.inv();
                    for z in w.column_mut(k).iter_mut() {
                        *z *= inv;
                    }
                }
            }
            Ok(w)
        }
        ReceiverKind::LmmsePilot | ReceiverKind::Mlp => {
            let yp = frame.y.rows(0, pilots).into_owned();
            let xp = frame.x.rows(0, pilots).into_owned();
            let mut w = pilot_lmmse_weights(&yp, &xp)?;
            // Unbiased from the pilots: gain of stream k = sum x_hat x^* / sum |x|^2.
            let zp = &yp * &w;
            for k in 0..w.ncols() {
                let mut num = C64::new(0.0, 0.0);
                let mut den = 0.0;
                for r in 0..pilots {
                    num += zp[(r, k)] * xp[(r, k)].conj();
                    den += xp[(r, k)].norm_sqr();
                }
                let b = num / den.max(1e-300);
                if b.norm() > 1e-300 {
                    let inv = b.inv();
                    for z in w.column_mut(k).iter_mut() {
                        *z *= inv;
                    }
                }
            }
            Ok(w)
        }
    }
}

/// Hyper-parameters of the MLP equaliser.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MlpSpec {
    /// Hidden layer widths.
    pub hidden: Vec<usize>,
    /// Passes over the pilots.
    pub epochs: usize,
    /// Minibatch size.
    pub batch: usize,
    /// Adam learning rate.
    pub learning_rate: f64,
}

impl MlpSpec {
    /// Range checks.
    pub fn check(&self) -> Result<(), MimoError> {
        if self.hidden.is_empty() || self.hidden.len() > 8 {
            return Err(MimoError::range(
                "mlp_hidden",
                format!("{:?}", self.hidden),
                "1 to 8 hidden layers",
            ));
        }
        if let Some(w) = self.hidden.iter().find(|w| !(1..=4096).contains(*w)) {
            return Err(MimoError::range("mlp_hidden", w, "widths 1 to 4096"));
        }
        if !(1..=100_000).contains(&self.epochs) {
            return Err(MimoError::range("mlp_epochs", self.epochs, "1 to 100000"));
        }
        if !(1..=1_000_000).contains(&self.batch) {
            return Err(MimoError::range("mlp_batch", self.batch, "1 to 1e6"));
        }
        if !(self.learning_rate.is_finite()
            && self.learning_rate > 0.0
            && self.learning_rate <= 1.0)
        {
            return Err(MimoError::range(
                "mlp_learning_rate",
                self.learning_rate,
                "(0, 1]",
            ));
        }
        Ok(())
    }
}

/// A trained MLP: `sizes[0]` inputs, then the hidden widths, then as many outputs as inputs;
/// layer `l` maps `sizes[l]` to `sizes[l + 1]` with weights row-major `out x in`.
#[derive(Debug, Clone, PartialEq)]
pub struct Mlp {
    sizes: Vec<usize>,
    weights: Vec<Vec<f32>>,
    biases: Vec<Vec<f32>>,
}

const MAGIC: &[u8; 8] = b"ARUMLP01";

impl Mlp {
    /// Layer sizes, inputs first.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// Number of trainable parameters.
    pub fn parameters(&self) -> usize {
        self.weights.iter().map(Vec::len).sum::<usize>()
            + self.biases.iter().map(Vec::len).sum::<usize>()
    }

    /// Applies the residual network to one feature vector, in place (`x <- x + f(x)`);
    /// `h0`, `h1` are scratch of at least the widest layer.
    pub fn apply(&self, x: &mut [f64], h0: &mut Vec<f64>, h1: &mut Vec<f64>) {
        h0.clear();
        h0.extend_from_slice(x);
        let last = self.weights.len() - 1;
        for (l, (w, b)) in self.weights.iter().zip(&self.biases).enumerate() {
            let (nin, nout) = (self.sizes[l], self.sizes[l + 1]);
            h1.clear();
            for o in 0..nout {
                let row = &w[o * nin..(o + 1) * nin];
                let mut s = b[o] as f64;
                for (wi, xi) in row.iter().zip(h0.iter()) {
                    s += *wi as f64 * xi;
                }
                h1.push(if l == last { s } else { s.tanh() });
            }
            std::mem::swap(h0, h1);
        }
        for (xi, d) in x.iter_mut().zip(h0.iter()) {
            *xi += d;
        }
    }

    /// Whether this build can train an MLP ([`Mlp::train`]): aru-mimo's `mlp` feature.
    pub const CAN_TRAIN: bool = cfg!(feature = "mlp");

    /// Trains on `features` (`n x d`, row-major) toward `targets` (same shape);
    /// [`MimoError::NoMlp`] in a build without the `mlp` feature.
    pub fn train<R: Rng + ?Sized>(
        spec: &MlpSpec,
        features: &[f32],
        targets: &[f32],
        d: usize,
        rng: &mut R,
    ) -> Result<Self, MimoError> {
        spec.check()?;
        let n = features.len() / d.max(1);
        if n == 0 || features.len() != n * d || targets.len() != n * d {
            return Err(MimoError::range(
                "pilots",
                n,
                "at least one pilot, features and targets of equal shape",
            ));
        }
        Self::train_candle(spec, features, targets, n, d, rng)
    }

    #[cfg(not(feature = "mlp"))]
    fn train_candle<R: Rng + ?Sized>(
        _spec: &MlpSpec,
        _features: &[f32],
        _targets: &[f32],
        _n: usize,
        _d: usize,
        _rng: &mut R,
    ) -> Result<Self, MimoError> {
        Err(MimoError::NoMlp)
    }

    #[cfg(feature = "mlp")]
    fn train_candle<R: Rng + ?Sized>(
        spec: &MlpSpec,
        features: &[f32],
        targets: &[f32],
        n: usize,
        d: usize,
        rng: &mut R,
    ) -> Result<Self, MimoError> {
        let dev = Device::Cpu;
        let mut sizes = vec![d];
        sizes.extend_from_slice(&spec.hidden);
        sizes.push(d);
        let mut vars = Vec::new();
        let layers = sizes.len() - 1;
        for l in 0..layers {
            let (nin, nout) = (sizes[l], sizes[l + 1]);
            let lim = (6.0 / (nin + nout) as f64).sqrt();
            let w: Vec<f32> = if l + 1 == layers {
                vec![0.0; nin * nout]
            } else {
                (0..nin * nout)
                    .map(|_| rng.random_range(-lim..lim) as f32)
                    .collect()
            };
            vars.push(Var::from_tensor(&Tensor::from_vec(w, (nout, nin), &dev)?)?);
            vars.push(Var::from_tensor(&Tensor::zeros(nout, DType::F32, &dev)?)?);
        }
        let x_all = Tensor::from_vec(features.to_vec(), (n, d), &dev)?;
        let t_all = Tensor::from_vec(targets.to_vec(), (n, d), &dev)?;
        let mut opt = AdamW::new(
            vars.clone(),
            ParamsAdamW {
                lr: spec.learning_rate,
                beta1: 0.9,
                beta2: 0.999,
                eps: 1e-8,
                weight_decay: 0.0,
            },
        )?;
        let batch = spec.batch.min(n);
        let mut order: Vec<u32> = (0..n as u32).collect();
        for _ in 0..spec.epochs {
            // Fisher-Yates with the caller's RNG.
            for i in (1..n).rev() {
                let j = rng.random_range(0..=i);
                order.swap(i, j);
            }
            for chunk in order.chunks(batch) {
                let idx = Tensor::from_slice(chunk, chunk.len(), &dev)?;
                let xb = x_all.index_select(&idx, 0)?;
                let tb = t_all.index_select(&idx, 0)?;
                let out = forward(&vars, &xb)?;
                let loss = (out - tb)?.sqr()?.mean_all()?;
                opt.backward_step(&loss)?;
            }
        }
        let mut weights = Vec::with_capacity(layers);
        let mut biases = Vec::with_capacity(layers);
        for l in 0..layers {
            weights.push(vars[2 * l].as_tensor().flatten_all()?.to_vec1::<f32>()?);
            biases.push(vars[2 * l + 1].as_tensor().to_vec1::<f32>()?);
        }
        Ok(Self {
            sizes,
            weights,
            biases,
        })
    }

    /// The weights as bytes: `ARUMLP01`, the layer count and sizes (u32 little-endian), then
    /// each layer's weights and biases (f32 little-endian).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(16 + 4 * (self.sizes.len() + self.parameters()));
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&(self.sizes.len() as u32).to_le_bytes());
        for s in &self.sizes {
            out.extend_from_slice(&(*s as u32).to_le_bytes());
        }
        for (w, b) in self.weights.iter().zip(&self.biases) {
            for v in w.iter().chain(b) {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
        out
    }

    /// Reads weights written by [`Mlp::to_bytes`].
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, MimoError> {
        let bad = |m: &str| MimoError::Weights(m.to_string());
        if bytes.len() < 12 || &bytes[..8] != MAGIC {
            return Err(bad("not an aru MLP file (missing the ARUMLP01 header)"));
        }
        let mut pos = 8;
        let u32_at = |pos: &mut usize| -> Result<u32, MimoError> {
            let s = bytes.get(*pos..*pos + 4).ok_or_else(|| bad("truncated"))?;
            *pos += 4;
            Ok(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
        };
        let count = u32_at(&mut pos)? as usize;
        if !(3..=10).contains(&count) {
            return Err(bad("layer count out of range"));
        }
        let mut sizes = Vec::with_capacity(count);
        for _ in 0..count {
            let s = u32_at(&mut pos)? as usize;
            if !(1..=4096).contains(&s) {
                return Err(bad("layer size out of range"));
            }
            sizes.push(s);
        }
        if sizes[0] != sizes[count - 1] {
            return Err(bad("input and output sizes differ"));
        }
        let mut weights = Vec::new();
        let mut biases = Vec::new();
        for l in 0..count - 1 {
            let (nin, nout) = (sizes[l], sizes[l + 1]);
            let mut read = |k: usize| -> Result<Vec<f32>, MimoError> {
                let s = bytes
                    .get(pos..pos + 4 * k)
                    .ok_or_else(|| bad("truncated"))?;
                pos += 4 * k;
                Ok(s.chunks_exact(4)
                    .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                    .collect())
            };
            weights.push(read(nin * nout)?);
            biases.push(read(nout)?);
        }
        if pos != bytes.len() {
            return Err(bad("trailing bytes"));
        }
        if weights
            .iter()
            .chain(&biases)
            .flatten()
            .any(|v| !v.is_finite())
        {
            return Err(bad("non-finite weight"));
        }
        Ok(Self {
            sizes,
            weights,
            biases,
        })
    }
}

#[cfg(feature = "mlp")]
fn forward(vars: &[Var], x: &Tensor) -> candle_core::Result<Tensor> {
    let layers = vars.len() / 2;
    let mut h = x.clone();
    for l in 0..layers {
        let w = vars[2 * l].as_tensor();
        let b = vars[2 * l + 1].as_tensor();
        h = h.matmul(&w.t()?)?.broadcast_add(b)?;
        if l + 1 < layers {
            h = h.tanh()?;
        }
    }
    h + x
}

/// Stacks complex rows `n x k` into real features `n x 2k` (re, im interleaved).
pub fn to_features(z: &CMatrix) -> Vec<f32> {
    let (n, k) = z.shape();
    let mut out = Vec::with_capacity(n * 2 * k);
    for r in 0..n {
        for c in 0..k {
            out.push(z[(r, c)].re as f32);
            out.push(z[(r, c)].im as f32);
        }
    }
    out
}

/// Applies a trained MLP to every row of `z` (`n x N_t` complex) in place.
pub fn apply_mlp(mlp: &Mlp, z: &mut CMatrix) {
    let (n, k) = z.shape();
    let mut v = vec![0.0; 2 * k];
    let width = mlp.sizes().iter().copied().max().unwrap_or(1);
    let mut h0 = Vec::with_capacity(width);
    let mut h1 = Vec::with_capacity(width);
    for r in 0..n {
        for c in 0..k {
            v[2 * c] = z[(r, c)].re;
            v[2 * c + 1] = z[(r, c)].im;
        }
        mlp.apply(&mut v, &mut h0, &mut h1);
        for c in 0..k {
            z[(r, c)] = C64::new(v[2 * c], v[2 * c + 1]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn zf_inverts_a_known_channel() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut a = CMatrix::zeros(2, 6);
        crate::channel::rayleigh_into(&mut a, &mut rng);
        let w = zf_weights(&a).unwrap();
        let p = &a * &w;
        assert!((p - CMatrix::identity(2, 2)).norm() < 1e-12);
    }

    #[test]
    fn lmmse_tends_to_zf_at_vanishing_noise_and_shrinks_at_high_noise() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        let mut a = CMatrix::zeros(2, 4);
        crate::channel::rayleigh_into(&mut a, &mut rng);
        let r = CMatrix::identity(4, 4) * C64::new(1e-10, 0.0);
        let w = lmmse_weights(&a, &r).unwrap();
        assert!((w - zf_weights(&a).unwrap()).norm() < 1e-6);
        let r = CMatrix::identity(4, 4) * C64::new(1e6, 0.0);
        let w = lmmse_weights(&a, &r).unwrap();
        assert!((w - a.adjoint() * C64::new(1e-6, 0.0)).norm() < 1e-9);
    }

    #[cfg(not(feature = "mlp"))]
    #[test]
    fn without_the_feature_training_is_an_error_naming_it_and_weights_still_run() {
        let spec = MlpSpec {
            hidden: vec![4],
            epochs: 1,
            batch: 2,
            learning_rate: 1e-2,
        };
        let e = Mlp::train(
            &spec,
            &[0.5, 0.5],
            &[0.5, 0.5],
            2,
            &mut Xoshiro256PlusPlus::seed_from_u64(1),
        )
        .unwrap_err();
        assert_eq!(e, MimoError::NoMlp);
        let msg = e.to_string();
        assert!(
            msg.contains("no MLP equaliser") && msg.contains("feature `mlp` of aru-mimo"),
            "{msg}"
        );
        const { assert!(!Mlp::CAN_TRAIN) };
        // A stored MLP (2 -> 1 -> 2, every weight 0.5, biases 0) reads and runs in plain Rust.
        let mut bytes = b"ARUMLP01".to_vec();
        for v in [3u32, 2, 1, 2] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        for v in [0.5f32, 0.5, 0.0, 0.5, 0.5, 0.0, 0.0] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        let mlp = Mlp::from_bytes(&bytes).unwrap();
        assert_eq!(mlp.to_bytes(), bytes);
        let mut x = [0.2, 0.4];
        mlp.apply(&mut x, &mut Vec::new(), &mut Vec::new());
        let h = 0.3f64.tanh();
        assert!((x[0] - (0.2 + 0.5 * h)).abs() < 1e-7 && (x[1] - (0.4 + 0.5 * h)).abs() < 1e-7);
    }

    #[cfg(feature = "mlp")]
    #[test]
    fn mlp_learns_a_cubic_distortion_and_round_trips_bytes() {
        // Targets t, features z = t + 0.2 |t|^2 t: the residual net must learn the inverse.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let n = 512;
        let mut feats = Vec::new();
        let mut targs = Vec::new();
        for _ in 0..n {
            let t = [
                rng.random_range(-1.0f64..1.0),
                rng.random_range(-1.0f64..1.0),
            ];
            let m = t[0] * t[0] + t[1] * t[1];
            feats.extend([
                (t[0] * (1.0 + 0.2 * m)) as f32,
                (t[1] * (1.0 + 0.2 * m)) as f32,
            ]);
            targs.extend([t[0] as f32, t[1] as f32]);
        }
        let spec = MlpSpec {
            hidden: vec![16],
            epochs: 150,
            batch: 64,
            learning_rate: 1e-2,
        };
        let mse = |mlp: Option<&Mlp>| {
            let mut s = 0.0;
            let (mut h0, mut h1) = (Vec::new(), Vec::new());
            for k in 0..n {
                let mut v = [feats[2 * k] as f64, feats[2 * k + 1] as f64];
                if let Some(m) = mlp {
                    m.apply(&mut v, &mut h0, &mut h1);
                }
                s +=
                    (v[0] - targs[2 * k] as f64).powi(2) + (v[1] - targs[2 * k + 1] as f64).powi(2);
            }
            s / n as f64
        };
        let mlp = Mlp::train(
            &spec,
            &feats,
            &targs,
            2,
            &mut Xoshiro256PlusPlus::seed_from_u64(4),
        )
        .unwrap();
        let before = mse(None);
        let after = mse(Some(&mlp));
        assert!(after < before / 5.0, "{before} -> {after}");
        // Seeded: the same seed gives the same weights.
        let again = Mlp::train(
            &spec,
            &feats,
            &targs,
            2,
            &mut Xoshiro256PlusPlus::seed_from_u64(4),
        )
        .unwrap();
        assert_eq!(mlp, again);
        let bytes = mlp.to_bytes();
        assert_eq!(Mlp::from_bytes(&bytes).unwrap(), mlp);
        assert!(Mlp::from_bytes(&bytes[..bytes.len() - 1]).is_err());
        assert!(Mlp::from_bytes(b"nonsense").is_err());
    }
}
