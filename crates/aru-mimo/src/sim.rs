//! Error-rate simulation of the relay link: every receiver decides the same symbols of the
//! same frames, so their SER, BER, EVM, SINR and rates are compared on equal terms.
//!
//! The figures of merit must agree with the decisions (MODEL.md §5): the SINR is that of the
//! unbiased decision statistic, the Gaussian-input rate `log2(1 + SINR)` and the
//! constellation-limited rate (at most `log2 M` per stream) are reported apart, and every pair
//! of receivers whose SINR order contradicts its SER order is listed with the reason
//! ([`OrderException`]). Per-frame SERs allow a paired comparison over channel draws
//! ([`paired_ser_difference`]), which the Wilson intervals (given the channels) do not give.
//!
//! A point (one SNR, one beta) runs `frames` block-fading frames, each with fresh channels,
//! `pilots` known symbol vectors (for the pilot-LMMSE and the MLP) and `data` symbol vectors
//! on which every receiver is scored. Frames run in parallel; frame `f` draws its channels,
//! symbols and noise from the RNG `(seed, 2f)` and trains its MLP with `(seed, 2f + 1)`, and
//! the counts are combined in frame order: the result is the same whatever the thread count.

use crate::capacity::chunk_rng;
use crate::modulation::Modulation;
use crate::receiver::{Mlp, MlpSpec, ReceiverKind, apply_mlp, linear_weights, to_features};
use crate::relay::{RelaySpec, simulate_frame};
use crate::{C64, CMatrix, MimoError};
use rayon::prelude::*;
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// One simulated point.
#[derive(Debug, Clone)]
pub struct SimSpec {
    /// The link (its `snr_db` and `beta` are the point's).
    pub relay: RelaySpec,
    /// Receivers to score.
    pub receivers: Vec<ReceiverKind>,
    /// Block-fading frames (channel draws).
    pub frames: usize,
    /// Pilot symbol vectors per frame.
    pub pilots: usize,
    /// Data symbol vectors per frame.
    pub data: usize,
    /// MLP hyper-parameters.
    pub mlp: MlpSpec,
}

impl SimSpec {
    /// Range checks.
    pub fn check(&self) -> Result<(), MimoError> {
        self.relay.check()?;
        if self.receivers.is_empty() {
            return Err(MimoError::range("receivers", "[]", "at least one receiver"));
        }
        if !(1..=100_000).contains(&self.frames) {
            return Err(MimoError::range("frames", self.frames, "1 to 100000"));
        }
        if self.pilots < self.relay.nt || self.pilots > 1_000_000 {
            return Err(MimoError::range(
                "pilots",
                self.pilots,
                format!("{} (N_t) to 1e6", self.relay.nt),
            ));
        }
        if !(1..=100_000_000).contains(&self.data) {
            return Err(MimoError::range(
                "data symbols per frame",
                self.data,
                "1 to 1e8",
            ));
        }
        if self.receivers.contains(&ReceiverKind::Mlp) {
            self.mlp.check()?;
        }
        if self.receivers.contains(&ReceiverKind::Zf) {
            let r = &self.relay;
            if r.nt > r.nu.min(r.ncu) {
                return Err(MimoError::Antennas(format!(
                    "zero-forcing needs N_t <= N_r at every hop: N_t = {}, UAV N_u = {}, CU N_cu = {}",
                    r.nt, r.nu, r.ncu
                )));
            }
        }
        Ok(())
    }
}

/// Per-stream counts and moments of one receiver, with `e = s_hat - s`.
#[derive(Debug, Clone, Copy, Default)]
struct StreamCounts {
    symbols: u64,
    symbol_errors: u64,
    /// sum e conj(s).
    es: C64,
    /// sum |e|^2.
    ee: f64,
    /// sum |s|^2.
    ss: f64,
}

/// Error counts and moments of one receiver.
#[derive(Debug, Clone, Default)]
struct Counts {
    bits: u64,
    bit_errors: u64,
    streams: Vec<StreamCounts>,
    /// Symbol errors per frame, in frame order.
    frame_errors: Vec<u64>,
}

impl Counts {
    fn merge(&mut self, o: &Counts) {
        self.bits += o.bits;
        self.bit_errors += o.bit_errors;
        self.frame_errors.extend_from_slice(&o.frame_errors);
        if self.streams.is_empty() {
            self.streams = o.streams.clone();
        } else {
            for (a, b) in self.streams.iter_mut().zip(&o.streams) {
                a.symbols += b.symbols;
                a.symbol_errors += b.symbol_errors;
                a.es += b.es;
                a.ee += b.ee;
                a.ss += b.ss;
            }
        }
    }
}

/// SINRs are clamped to [-150, 150] dB (an error-free or a signal-free estimate).
const SINR_LIMITS: [f64; 2] = [1e-15, 1e15];

/// The unbiased figures of one stream from its moments: `(g, signal, error)` with
/// `g = E[s_hat s*] / E|s|^2`, signal `|g|^2 sum |s|^2`, error `sum |s_hat - g s|^2`.
/// With `e = s_hat - s`: `g = 1 + sum e s* / sum |s|^2` and
/// `sum |s_hat - g s|^2 = sum |e|^2 - |sum e s*|^2 / sum |s|^2` (no cancellation of large
/// terms when the error is small).
fn unbiased(c: &StreamCounts) -> (C64, f64, f64) {
    if c.ss <= 0.0 {
        return (C64::new(0.0, 0.0), 0.0, 0.0);
    }
    let g = C64::new(1.0, 0.0) + c.es / c.ss;
    let err = (c.ee - c.es.norm_sqr() / c.ss).max(0.0);
    (g, g.norm_sqr() * c.ss, err)
}

fn sinr_of(signal: f64, error: f64) -> f64 {
    if error > 0.0 {
        (signal / error).clamp(SINR_LIMITS[0], SINR_LIMITS[1])
    } else if signal > 0.0 {
        SINR_LIMITS[1]
    } else {
        SINR_LIMITS[0]
    }
}

/// The figures of merit of one stream of one receiver.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StreamMetrics {
    /// Stream (UE antenna) index.
    pub stream: usize,
    /// Symbol decisions scored on this stream.
    pub symbols: u64,
    /// Symbol errors on this stream.
    pub symbol_errors: u64,
    /// Symbol error rate of this stream.
    pub ser: f64,
    /// The unbiased gain `g = E[s_hat s*] / E|s|^2` of the decision statistic, `[re, im]`.
    pub gain: [f64; 2],
    /// Post-equaliser SINR of the unbiased decision statistic,
    /// `|g|^2 E|s|^2 / E|s_hat - g s|^2`, dB (clamped to [-150, 150] dB).
    pub sinr_unbiased_db: f64,
    /// Gaussian-input rate `log2(1 + SINR)`, bit/s/Hz: what a Gaussian codebook would carry
    /// if the error were Gaussian noise of that power.
    pub rate_gaussian_bps_hz: f64,
    /// Constellation-limited rate: the mutual information of the M-ary constellation over
    /// AWGN at this SINR, bit/s/Hz, at most `log2 M`.
    pub rate_constellation_bps_hz: f64,
}

/// Scores of one receiver at one point. Every moment is pooled over all data symbols of all
/// frames of the point (a fixed gain per stream, as the fixed decision regions see them); in
/// block fading the pooled SINR is the harmonic mean of the per-frame SINRs, so its rates
/// are at most the mean of the per-frame rates (Jensen): conservative.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReceiverMetrics {
    /// The receiver.
    pub receiver: ReceiverKind,
    /// Symbol decisions scored (data vectors x streams x frames).
    pub symbols: u64,
    /// Symbol errors.
    pub symbol_errors: u64,
    /// Symbol error rate.
    pub ser: f64,
    /// 95% Wilson interval of the SER (treats decisions as independent given the channels).
    pub ser_ci95: [f64; 2],
    /// Bits scored.
    pub bits: u64,
    /// Bit errors (Gray mapping).
    pub bit_errors: u64,
    /// Bit error rate.
    pub ber: f64,
    /// 95% Wilson interval of the BER.
    pub ber_ci95: [f64; 2],
    /// RMS error vector magnitude `sqrt(E|s_hat - s|^2)` relative to the unit symbol energy,
    /// percent (not unbiased: it counts a gain error as error).
    pub evm_percent: f64,
    /// Post-equaliser SINR of the unbiased decision statistic over all streams,
    /// `sum_k |g_k|^2 E|s_k|^2 / sum_k E|s_hat_k - g_k s_k|^2`, dB (clamped to [-150, 150]).
    /// A second moment: for a nonlinear receiver or a non-Gaussian error it need not order
    /// receivers as their SER does (see [`PointResult::order_exceptions`]).
    pub sinr_unbiased_db: f64,
    /// Sum over streams of the Gaussian-input rate `log2(1 + SINR_k)`, bit/s/Hz; not bounded
    /// by the constellation.
    pub rate_gaussian_bps_hz: f64,
    /// Sum over streams of the constellation-limited rate (AWGN mutual information of the
    /// constellation at `SINR_k`), bit/s/Hz; at most `N_t log2 M`.
    pub rate_constellation_bps_hz: f64,
    /// The AWGN `Es/N0` at which this modulation's SER equals the measured SER, dB: an SNR
    /// that agrees with the decisions by construction. `None` when no error was made (or
    /// the SER is beyond what -40 dB gives).
    pub ser_equivalent_snr_db: Option<f64>,
    /// Per stream.
    pub streams: Vec<StreamMetrics>,
    /// SER of each frame (channel draw), in frame order; their mean is `ser`.
    pub frame_ser: Vec<f64>,
}

/// Which of two receivers errs less, as a paired comparison over frames establishes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SerComparison {
    /// The first receiver's SER is lower (the interval of the difference is below 0).
    Lower,
    /// The first receiver's SER is higher (the interval is above 0).
    Higher,
    /// The interval contains 0.
    NotResolved,
}

/// The SER difference of two receivers on the same frames, paired frame by frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairedDifference {
    /// Mean over frames of `SER_a - SER_b` (= the difference of the pooled SERs).
    pub mean: f64,
    /// Student-t 95% interval of that mean over the frames: the uncertainty over channel
    /// draws, which the Wilson intervals (given the channels) leave out.
    pub ci95: [f64; 2],
    /// Number of frames.
    pub frames: usize,
    /// What the interval establishes.
    pub verdict: SerComparison,
}

/// The paired comparison of `a` against `b` over their frames (they must come from the same
/// point: same frames in the same order). `None` with fewer than 2 frames or different
/// frame counts. Frames are i.i.d. channel draws with equal symbol counts, so the per-frame
/// differences are i.i.d. and a Student-t interval with `frames - 1` degrees of freedom
/// applies (approximately: SERs are bounded, not Gaussian).
pub fn paired_ser_difference(a: &ReceiverMetrics, b: &ReceiverMetrics) -> Option<PairedDifference> {
    let n = a.frame_ser.len();
    if n < 2 || b.frame_ser.len() != n {
        return None;
    }
    let d = a.frame_ser.iter().zip(&b.frame_ser).map(|(x, y)| x - y);
    let mean = d.clone().sum::<f64>() / n as f64;
    let var = d.map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1) as f64;
    let half = student_t_975(n - 1) * (var / n as f64).sqrt();
    let ci95 = [mean - half, mean + half];
    let verdict = if ci95[1] < 0.0 {
        SerComparison::Lower
    } else if ci95[0] > 0.0 {
        SerComparison::Higher
    } else {
        SerComparison::NotResolved
    };
    Some(PairedDifference {
        mean,
        ci95,
        frames: n,
        verdict,
    })
}

/// The 97.5% quantile of Student's t with `df >= 1` degrees of freedom (the half-width
/// factor of a two-sided 95% interval: 12.706 at 1, 1.960 in the limit), by statrs.
fn student_t_975(df: usize) -> f64 {
    // `StudentsT::new` fails only for a non-positive or NaN scale or freedom.
    StudentsT::new(0.0, 1.0, df as f64)
        .map(|t| t.inverse_cdf(0.975))
        .unwrap_or(f64::NAN)
}

/// Wilson score interval at 95% for `k` successes in `n` trials.
pub fn wilson95(k: u64, n: u64) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let z = 1.959_963_984_540_054;
    let nf = n as f64;
    let p = k as f64 / nf;
    let denom = 1.0 + z * z / nf;
    let centre = (p + z * z / (2.0 * nf)) / denom;
    let half = z * (p * (1.0 - p) / nf + z * z / (4.0 * nf * nf)).sqrt() / denom;
    let lo = if k == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if k == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    [lo, hi]
}

impl ReceiverMetrics {
    fn from_counts(receiver: ReceiverKind, c: &Counts, m: Modulation) -> Self {
        let ratio = |k: u64, n: u64| if n == 0 { 0.0 } else { k as f64 / n as f64 };
        let mut streams = Vec::with_capacity(c.streams.len());
        let (mut signal, mut error, mut ee) = (0.0, 0.0, 0.0);
        let (mut symbols, mut symbol_errors) = (0, 0);
        for (k, sc) in c.streams.iter().enumerate() {
            let (g, sig, err) = unbiased(sc);
            signal += sig;
            error += err;
            ee += sc.ee;
            symbols += sc.symbols;
            symbol_errors += sc.symbol_errors;
            let sinr = sinr_of(sig, err);
            streams.push(StreamMetrics {
                stream: k,
                symbols: sc.symbols,
                symbol_errors: sc.symbol_errors,
                ser: ratio(sc.symbol_errors, sc.symbols),
                gain: [g.re, g.im],
                sinr_unbiased_db: aru_radio::linear_to_db(sinr),
                rate_gaussian_bps_hz: sinr.ln_1p() * std::f64::consts::LOG2_E,
                rate_constellation_bps_hz: m.awgn_mutual_information_bits(sinr),
            });
        }
        let ser = ratio(symbol_errors, symbols);
        Self {
            receiver,
            symbols,
            symbol_errors,
            ser,
            ser_ci95: wilson95(symbol_errors, symbols),
            bits: c.bits,
            bit_errors: c.bit_errors,
            ber: ratio(c.bit_errors, c.bits),
            ber_ci95: wilson95(c.bit_errors, c.bits),
            evm_percent: 100.0 * (ee / symbols.max(1) as f64).sqrt(),
            sinr_unbiased_db: aru_radio::linear_to_db(sinr_of(signal, error)),
            rate_gaussian_bps_hz: streams.iter().map(|s| s.rate_gaussian_bps_hz).sum(),
            rate_constellation_bps_hz: streams.iter().map(|s| s.rate_constellation_bps_hz).sum(),
            ser_equivalent_snr_db: m.snr_for_ser(ser).map(aru_radio::linear_to_db),
            streams,
            frame_ser: {
                let per_frame = (symbols / c.frame_errors.len().max(1) as u64).max(1);
                c.frame_errors
                    .iter()
                    .map(|e| *e as f64 / per_frame as f64)
                    .collect()
            },
        }
    }
}

/// Why two receivers' SINRs order them against their SERs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum OrderReason {
    /// The two SER 95% intervals overlap: the data do not establish which one errs less.
    SerNotResolved,
    /// One of them is the MLP, a nonlinear estimator.
    NonlinearReceiver,
    /// Both are linear receivers, but the UAV front end is not linear.
    FrontEndNonlinear,
    /// Both are linear receivers on a linear chain.
    NonGaussianError,
}

impl OrderReason {
    /// The explanation, for printing with the result.
    pub fn explanation(self) -> &'static str {
        match self {
            Self::SerNotResolved => {
                "the two SERs are within each other's 95% interval: the data do not establish which receiver errs less, so the SINR order contradicts nothing measured"
            }
            Self::NonlinearReceiver => {
                "the MLP is a nonlinear estimator trained for the mean squared error: it pulls its estimates toward the constellation points, which lowers the error energy of decisions that were right anyway without moving the wrong ones, so the SINR of its output overstates its decisions; trust the SER (and ser_equivalent_snr_db)"
            }
            Self::FrontEndNonlinear => {
                "both receivers are linear but the UAV front end is not (amplifier compression or the paper-literal offset): the residual error is not Gaussian, so its power (the SINR) need not order the error rates; trust the SER"
            }
            Self::NonGaussianError => {
                "both receivers are linear on a linear chain, but the residual inter-stream interference is discrete and the block fading mixes per-frame SINRs: the error is not Gaussian, so its pooled power need not order the error rates; trust the SER"
            }
        }
    }
}

/// A pair of receivers whose unbiased SINRs order them against their SERs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OrderException {
    /// The receiver with the lower SER.
    pub lower_ser: ReceiverKind,
    /// The receiver with the higher SINR (and the higher SER).
    pub higher_sinr: ReceiverKind,
    /// SERs of `[lower_ser, higher_sinr]`.
    pub ser: [f64; 2],
    /// Unbiased SINRs of `[lower_ser, higher_sinr]`, dB.
    pub sinr_unbiased_db: [f64; 2],
    /// Why.
    pub reason: OrderReason,
    /// [`OrderReason::explanation`].
    pub explanation: &'static str,
}

/// Every pair of receivers whose SERs differ and whose SINRs order them the other way.
fn order_exceptions(ms: &[ReceiverMetrics], linear_chain: bool) -> Vec<OrderException> {
    let mut out = Vec::new();
    for (i, a) in ms.iter().enumerate() {
        for b in &ms[i + 1..] {
            let (lo, hi) = match a.ser.total_cmp(&b.ser) {
                std::cmp::Ordering::Less => (a, b),
                std::cmp::Ordering::Greater => (b, a),
                std::cmp::Ordering::Equal => continue,
            };
            if lo.sinr_unbiased_db >= hi.sinr_unbiased_db {
                continue;
            }
            let reason = if lo.ser_ci95[1] >= hi.ser_ci95[0] {
                OrderReason::SerNotResolved
            } else if lo.receiver == ReceiverKind::Mlp || hi.receiver == ReceiverKind::Mlp {
                OrderReason::NonlinearReceiver
            } else if !linear_chain {
                OrderReason::FrontEndNonlinear
            } else {
                OrderReason::NonGaussianError
            };
            out.push(OrderException {
                lower_ser: lo.receiver,
                higher_sinr: hi.receiver,
                ser: [lo.ser, hi.ser],
                sinr_unbiased_db: [lo.sinr_unbiased_db, hi.sinr_unbiased_db],
                reason,
                explanation: reason.explanation(),
            });
        }
    }
    out
}

/// The result of one point.
#[derive(Debug, Clone)]
pub struct PointResult {
    /// One entry per requested receiver, in the requested order.
    pub receivers: Vec<ReceiverMetrics>,
    /// Pairs of receivers whose SINR order contradicts their SER order, with the reason.
    /// Empty when the SINRs order every pair of differing SERs as the SERs do.
    pub order_exceptions: Vec<OrderException>,
    /// The amplifier form's caveat ([`crate::Nonlinearity::note`]), to print with the result.
    pub note: Option<&'static str>,
    /// The MLP trained on frame 0 (when the MLP was trained rather than loaded).
    pub mlp: Option<Mlp>,
}

struct FrameOut {
    counts: Vec<Counts>,
    mlp: Option<Mlp>,
}

fn score(
    frame_x: &CMatrix,
    sym: &[usize],
    xhat: &CMatrix,
    pilots: usize,
    spec: &SimSpec,
) -> Counts {
    let m = spec.relay.modulation;
    let nt = spec.relay.nt;
    let bits = m.bits() as u64;
    let mut c = Counts {
        streams: vec![StreamCounts::default(); nt],
        ..Counts::default()
    };
    for k in 0..xhat.nrows() {
        for (i, st) in c.streams.iter_mut().enumerate() {
            let z = xhat[(k, i)];
            let x = frame_x[(pilots + k, i)];
            let s = sym[(pilots + k) * nt + i];
            let d = m.decide(z);
            st.symbols += 1;
            c.bits += bits;
            if d != s {
                st.symbol_errors += 1;
                c.bit_errors += (d ^ s).count_ones() as u64;
            }
            let e = z - x;
            st.es += e * x.conj();
            st.ee += e.norm_sqr();
            st.ss += x.norm_sqr();
        }
    }
    c.frame_errors = vec![c.streams.iter().map(|s| s.symbol_errors).sum()];
    c
}

fn run_frame(
    spec: &SimSpec,
    seed: u64,
    f: usize,
    loaded: Option<&Mlp>,
) -> Result<FrameOut, MimoError> {
    let mut rng = chunk_rng(seed, 2 * f as u64);
    let mut up = spec.relay.uplink.clone();
    let mut fh = spec.relay.fronthaul.clone();
    let frame = simulate_frame(
        &spec.relay,
        &mut up,
        &mut fh,
        spec.pilots + spec.data,
        &mut rng,
    )?;
    let yd = frame.y.rows(spec.pilots, spec.data).into_owned();
    let mut counts = Vec::with_capacity(spec.receivers.len());
    let mut pilot_w: Option<CMatrix> = None;
    let mut trained = None;
    for kind in &spec.receivers {
        let w = match kind {
            ReceiverKind::LmmsePilot | ReceiverKind::Mlp => {
                if pilot_w.is_none() {
                    pilot_w = Some(linear_weights(*kind, &frame, spec.pilots)?);
                }
                pilot_w.clone().unwrap_or_else(|| CMatrix::zeros(0, 0))
            }
            _ => linear_weights(*kind, &frame, spec.pilots)?,
        };
        let mut xhat = &yd * &w;
        if *kind == ReceiverKind::Mlp {
            let mlp = match loaded {
                Some(m) => m.clone(),
                None => {
                    let zp = frame.y.rows(0, spec.pilots) * &w;
                    let xp = frame.x.rows(0, spec.pilots).into_owned();
                    let mut train_rng = chunk_rng(seed, 2 * f as u64 + 1);
                    let m = Mlp::train(
                        &spec.mlp,
                        &to_features(&zp),
                        &to_features(&xp),
                        2 * spec.relay.nt,
                        &mut train_rng,
                    )?;
                    if f == 0 {
                        trained = Some(m.clone());
                    }
                    m
                }
            };
            if mlp.sizes()[0] != 2 * spec.relay.nt {
                return Err(MimoError::Weights(format!(
                    "the loaded MLP takes {} inputs; this link has N_t = {} streams ({} inputs)",
                    mlp.sizes()[0],
                    spec.relay.nt,
                    2 * spec.relay.nt
                )));
            }
            apply_mlp(&mlp, &mut xhat);
        }
        counts.push(score(&frame.x, &frame.sym, &xhat, spec.pilots, spec));
    }
    Ok(FrameOut {
        counts,
        mlp: trained,
    })
}

/// Simulates one point: every receiver on the same frames. `loaded` replaces MLP training.
pub fn simulate_point(
    spec: &SimSpec,
    seed: u64,
    loaded: Option<&Mlp>,
) -> Result<PointResult, MimoError> {
    spec.check()?;
    if loaded.is_none() && !Mlp::CAN_TRAIN && spec.receivers.contains(&ReceiverKind::Mlp) {
        return Err(MimoError::NoMlp);
    }
    let outs: Vec<Result<FrameOut, MimoError>> = (0..spec.frames)
        .into_par_iter()
        .map(|f| run_frame(spec, seed, f, loaded))
        .collect();
    let mut total = vec![Counts::default(); spec.receivers.len()];
    let mut mlp = None;
    for o in outs {
        let o = o?;
        for (t, c) in total.iter_mut().zip(&o.counts) {
            t.merge(c);
        }
        if mlp.is_none() {
            mlp = o.mlp;
        }
    }
    let receivers: Vec<ReceiverMetrics> = spec
        .receivers
        .iter()
        .zip(&total)
        .map(|(k, c)| ReceiverMetrics::from_counts(*k, c, spec.relay.modulation))
        .collect();
    Ok(PointResult {
        order_exceptions: order_exceptions(&receivers, spec.relay.is_linear()),
        receivers,
        note: spec.relay.nonlinearity.note(),
        mlp,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::channel::ChannelModel;
    use crate::modulation::Modulation;
    use crate::relay::Nonlinearity;
    use crate::special::{qam16_ser_awgn, qpsk_ser_awgn};

    fn mlp_spec() -> MlpSpec {
        MlpSpec {
            hidden: vec![32, 32],
            epochs: 60,
            batch: 64,
            learning_rate: 3e-3,
        }
    }

    fn awgn(modulation: Modulation, snr_db: f64) -> SimSpec {
        SimSpec {
            relay: RelaySpec {
                nt: 1,
                nu: 1,
                ncu: 1,
                uplink: ChannelModel::Identity,
                fronthaul: ChannelModel::Identity,
                nonlinearity: Nonlinearity::None,
                beta: 0.0,
                rapp_smoothness: 2.0,
                input_backoff_db: 3.0,
                snr_db,
                cu_snr_offset_db: 0.0,
                uav_noise: false,
                modulation,
            },
            receivers: vec![ReceiverKind::Zf, ReceiverKind::Lmmse],
            frames: 4,
            pilots: 16,
            data: 50_000,
            mlp: mlp_spec(),
        }
    }

    #[test]
    fn student_t_quantiles_match_published_tables() {
        // Two-sided 95% critical values of Student's t (any statistics table).
        for (df, t) in [
            (1, 12.706),
            (2, 4.303),
            (3, 3.182),
            (4, 2.776),
            (10, 2.228),
            (19, 2.093),
            (30, 2.042),
            (100, 1.984),
        ] {
            let q = student_t_975(df);
            assert!((q - t).abs() < 5e-4, "df {df}: {q} vs {t}");
        }
        // The Cauchy closed form at 1 degree of freedom, and the normal limit 1.959 964.
        let t1 = (0.475 * std::f64::consts::PI).tan();
        assert!((student_t_975(1) - t1).abs() < 1e-9, "{}", student_t_975(1));
        assert!((student_t_975(100_000) - 1.959_964).abs() < 1e-4);
        for df in 1..60 {
            assert!(student_t_975(df + 1) < student_t_975(df));
        }
        assert!(student_t_975(0).is_nan());
    }

    #[cfg(not(feature = "mlp"))]
    #[test]
    fn without_the_feature_an_untrained_mlp_is_an_error_and_a_loaded_one_runs() {
        let mut s = awgn(Modulation::Qpsk, 10.0);
        s.frames = 2;
        s.data = 200;
        s.receivers = vec![ReceiverKind::LmmsePilot, ReceiverKind::Mlp];
        let e = simulate_point(&s, 1, None).unwrap_err();
        assert_eq!(e, MimoError::NoMlp);
        assert!(e.to_string().contains("no MLP equaliser"), "{e}");
        // A stored 2 -> 1 -> 2 network with zero output weights: the pilot LMMSE exactly.
        let mut bytes = b"ARUMLP01".to_vec();
        for v in [3u32, 2, 1, 2] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        for v in [0.5f32, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        let mlp = Mlp::from_bytes(&bytes).unwrap();
        let r = simulate_point(&s, 1, Some(&mlp)).unwrap();
        assert_eq!(r.receivers[0].frame_ser, r.receivers[1].frame_ser);
        assert!(r.mlp.is_none());
    }

    #[test]
    fn wilson_hand_values() {
        // k = 0, n = 100: upper bound z^2 / (n + z^2) = 0.0370.
        let [lo, hi] = wilson95(0, 100);
        assert_eq!(lo, 0.0);
        assert!((hi - 3.8415 / 103.8415).abs() < 1e-4);
        let [lo, hi] = wilson95(50, 100);
        assert!(
            (lo - 0.4038).abs() < 1e-3 && (hi - 0.5962).abs() < 1e-3,
            "{lo} {hi}"
        );
    }

    #[test]
    fn qpsk_ser_in_awgn_matches_the_closed_form() {
        // SNR = Es/N0 per symbol (|x|^2 = 1, CU noise variance 1/snr), no UAV noise.
        for snr_db in [0.0, 4.0, 8.0] {
            let r = simulate_point(&awgn(Modulation::Qpsk, snr_db), 1, None).unwrap();
            let want = qpsk_ser_awgn(aru_radio::db_to_linear(snr_db));
            for m in &r.receivers {
                assert!(
                    m.ser_ci95[0] <= want && want <= m.ser_ci95[1],
                    "{snr_db} dB {:?}: {} not in {:?}",
                    m.receiver,
                    want,
                    m.ser_ci95
                );
            }
            // Gray QPSK: BER = Q(sqrt(snr)) exactly.
            let q = crate::special::q_function(aru_radio::db_to_linear(snr_db).sqrt());
            let zf = &r.receivers[0];
            assert!(
                zf.ber_ci95[0] <= q && q <= zf.ber_ci95[1],
                "BER {} vs {q}",
                zf.ber
            );
            // The unbiased SINR is the channel's SNR: 200 000 samples of the noise power,
            // relative standard error 0.2% (0.01 dB); the rates follow from it.
            for m in &r.receivers {
                assert!(
                    (m.sinr_unbiased_db - snr_db).abs() < 0.05,
                    "{:?} SINR {} dB at {snr_db} dB",
                    m.receiver,
                    m.sinr_unbiased_db
                );
                let sinr = aru_radio::db_to_linear(m.sinr_unbiased_db);
                assert!((m.rate_gaussian_bps_hz - (1.0 + sinr).log2()).abs() < 1e-12);
                let want = Modulation::Qpsk.awgn_mutual_information_bits(sinr);
                assert!((m.rate_constellation_bps_hz - want).abs() < 1e-12);
                // The SER-equivalent SNR agrees within the SER's interval.
                let [lo, hi] = m.ser_ci95;
                let eq = m.ser_equivalent_snr_db.unwrap();
                let (eq_hi, eq_lo) = (
                    aru_radio::linear_to_db(Modulation::Qpsk.snr_for_ser(lo.max(1e-300)).unwrap()),
                    aru_radio::linear_to_db(Modulation::Qpsk.snr_for_ser(hi).unwrap()),
                );
                assert!(
                    eq_lo <= snr_db && snr_db <= eq_hi,
                    "{eq_lo} {eq} {eq_hi} vs {snr_db}"
                );
            }
        }
    }

    #[test]
    fn qam16_ser_in_awgn_matches_the_closed_form() {
        for snr_db in [8.0, 14.0] {
            let r = simulate_point(&awgn(Modulation::Qam16, snr_db), 2, None).unwrap();
            let want = qam16_ser_awgn(aru_radio::db_to_linear(snr_db));
            let zf = &r.receivers[0];
            assert!(
                zf.ser_ci95[0] <= want && want <= zf.ser_ci95[1],
                "{snr_db} dB: {} vs {want} {:?}",
                zf.ser,
                zf.ser_ci95
            );
        }
    }

    #[test]
    fn zf_is_exact_without_noise_on_a_mimo_relay() {
        let mut s = awgn(Modulation::Qam16, 100.0);
        s.relay.nt = 2;
        s.relay.nu = 2;
        s.relay.ncu = 100;
        s.relay.uplink = ChannelModel::Rayleigh;
        s.relay.fronthaul = ChannelModel::Rayleigh;
        s.data = 2000;
        s.receivers = vec![ReceiverKind::Zf];
        let r = simulate_point(&s, 3, None).unwrap();
        let zf = &r.receivers[0];
        assert_eq!(zf.symbol_errors, 0);
        assert!(zf.evm_percent < 0.01, "{}", zf.evm_percent);
    }

    #[test]
    fn zf_refuses_more_streams_than_antennas() {
        let mut s = awgn(Modulation::Qpsk, 10.0);
        s.relay.nt = 2;
        s.relay.nu = 1;
        s.relay.uplink = ChannelModel::Rayleigh;
        s.relay.fronthaul = ChannelModel::Rayleigh;
        s.relay.ncu = 4;
        let e = simulate_point(&s, 0, None).unwrap_err();
        assert!(e.to_string().contains("N_t <= N_r"), "{e}");
    }

    #[cfg(feature = "mlp")]
    /// The 2 x 2 x 100 relay of the paper at a strong compression.
    fn strong(beta: f64, snr_db: f64) -> SimSpec {
        SimSpec {
            relay: RelaySpec {
                nt: 2,
                nu: 2,
                ncu: 100,
                uplink: ChannelModel::Rayleigh,
                fronthaul: ChannelModel::Rayleigh,
                nonlinearity: Nonlinearity::ThirdOrder,
                beta,
                rapp_smoothness: 2.0,
                input_backoff_db: 3.0,
                snr_db,
                cu_snr_offset_db: 0.0,
                uav_noise: true,
                modulation: Modulation::Qpsk,
            },
            receivers: vec![
                ReceiverKind::Lmmse,
                ReceiverKind::LmmsePilot,
                ReceiverKind::Mlp,
            ],
            frames: 4,
            pilots: 512,
            data: 4000,
            mlp: mlp_spec(),
        }
    }

    #[cfg(feature = "mlp")]
    /// `strong` with the amplifier and receivers of a point of the MLP study.
    fn point(nl: Nonlinearity, beta: f64, backoff_db: f64, snr_db: f64) -> SimSpec {
        let mut s = strong(beta, snr_db);
        s.relay.nonlinearity = nl;
        s.relay.input_backoff_db = backoff_db;
        s.data = 2000;
        s
    }

    #[cfg(feature = "mlp")]
    #[test]
    fn mlp_against_lmmse_on_the_same_symbols() {
        // Paired over 16 frames (channel draws), seed 1, 1000 vectors x 2 streams per frame;
        // BENCHMARKS.md has the full study (examples/mlp_vs_lmmse.rs, 32 frames).
        let paired =
            |a: &ReceiverMetrics, b: &ReceiverMetrics| paired_ser_difference(a, b).unwrap();
        // 1. Third-order with its peak near the mean input power (the beta = -0.1),
        //    25 dB: the known-channel LMMSE assumes the linear channel g H_UL H_DL and has an
        //    error floor (the two UAV antennas compress by different amounts); the MLP lowers
        //    it. Full study: -3.7e-2 [-5.8e-2, -1.7e-2].
        let mut s = point(Nonlinearity::ThirdOrder, -0.1, 0.0, 25.0);
        s.frames = 16;
        s.data = 1000;
        let r = simulate_point(&s, 1, None).unwrap();
        let (lmmse, mlp) = (&r.receivers[0], &r.receivers[2]);
        assert_eq!(lmmse.symbols, mlp.symbols);
        assert_eq!(lmmse.symbols, 32_000);
        let d = paired(mlp, lmmse);
        assert_eq!(d.verdict, SerComparison::Lower, "{d:?}");
        // 2. The default front end (Rapp, p = 2, 3 dB back-off) at 5 dB: the MLP is worse than
        //    the known-channel LMMSE (it only knows the pilots) and better than the pilot
        //    LMMSE it starts from. Full study: +4.8e-2 [+4.1e-2, +5.4e-2] and
        //    -7.8e-3 [-1.2e-2, -3.6e-3].
        let mut s = point(Nonlinearity::Rapp, 0.0, 3.0, 5.0);
        s.frames = 16;
        s.data = 1000;
        let r = simulate_point(&s, 1, None).unwrap();
        let (lmmse, pilot, mlp) = (&r.receivers[0], &r.receivers[1], &r.receivers[2]);
        assert_eq!(
            paired(mlp, lmmse).verdict,
            SerComparison::Higher,
            "{:?}",
            paired(mlp, lmmse)
        );
        assert_eq!(
            paired(mlp, pilot).verdict,
            SerComparison::Lower,
            "{:?}",
            paired(mlp, pilot)
        );
    }

    #[cfg(feature = "mlp")]
    /// Checks a point's `order_exceptions` against its receivers: exactly the pairs whose SERs
    /// differ and whose SINRs order them the other way, each with the reason the rules give.
    fn assert_exceptions_are_exactly_the_disagreements(r: &PointResult, linear_chain: bool) {
        let ms = &r.receivers;
        let mut want = Vec::new();
        for (i, a) in ms.iter().enumerate() {
            for b in &ms[i + 1..] {
                let (lo, hi) = if a.ser < b.ser { (a, b) } else { (b, a) };
                if lo.ser < hi.ser && lo.sinr_unbiased_db < hi.sinr_unbiased_db {
                    want.push((lo.receiver, hi.receiver));
                }
            }
        }
        let got: Vec<_> = r
            .order_exceptions
            .iter()
            .map(|e| (e.lower_ser, e.higher_sinr))
            .collect();
        assert_eq!(got, want);
        for e in &r.order_exceptions {
            let lo = ms.iter().find(|m| m.receiver == e.lower_ser).unwrap();
            let hi = ms.iter().find(|m| m.receiver == e.higher_sinr).unwrap();
            let overlap = lo.ser_ci95[1] >= hi.ser_ci95[0];
            let mlp = e.lower_ser == ReceiverKind::Mlp || e.higher_sinr == ReceiverKind::Mlp;
            let reason = match (overlap, mlp, linear_chain) {
                (true, _, _) => OrderReason::SerNotResolved,
                (false, true, _) => OrderReason::NonlinearReceiver,
                (false, false, false) => OrderReason::FrontEndNonlinear,
                (false, false, true) => OrderReason::NonGaussianError,
            };
            assert_eq!(e.reason, reason, "{e:?}");
            assert_eq!(e.explanation, reason.explanation());
        }
    }

    #[cfg(feature = "mlp")]
    #[test]
    fn figures_of_merit_agree_with_the_decisions_or_say_why_not() {
        // The case: no nonlinearity, 20 dB. 4 frames x 20 000 vectors x 2 streams =
        // 160 000 decisions each. The MLP errs more than the known-channel LMMSE, yet its
        // output has the higher unbiased SINR (it pulls its estimates toward the points):
        // flagged, with that reason. Measured, seed 1: LMMSE SER 1.18e-3 at 11.9 dB, MLP
        // 3.17e-3 at 15.4 dB (ZF 1.83e-3 at 11.5 dB, pilot LMMSE 3.59e-3 at 10.8 dB).
        let mut s = point(Nonlinearity::None, 0.0, 3.0, 20.0);
        s.data = 20_000;
        s.receivers = vec![
            ReceiverKind::Zf,
            ReceiverKind::Lmmse,
            ReceiverKind::LmmsePilot,
            ReceiverKind::Mlp,
        ];
        let r = simulate_point(&s, 1, None).unwrap();
        for m in &r.receivers {
            eprintln!(
                "{:?}: SER {:.2e} {:?}, SINR {:.1} dB",
                m.receiver, m.ser, m.ser_ci95, m.sinr_unbiased_db
            );
        }
        assert_exceptions_are_exactly_the_disagreements(&r, true);
        let e = r
            .order_exceptions
            .iter()
            .find(|e| e.lower_ser == ReceiverKind::Lmmse && e.higher_sinr == ReceiverKind::Mlp)
            .unwrap_or_else(|| panic!("{:#?}", r.receivers));
        assert_eq!(e.reason, OrderReason::NonlinearReceiver);
        // The linear receivers alone: their SINRs order them as their SERs do.
        assert!(
            r.order_exceptions
                .iter()
                .all(|e| e.lower_ser == ReceiverKind::Mlp || e.higher_sinr == ReceiverKind::Mlp),
            "{:#?}",
            r.order_exceptions
        );
        // No constellation-limited rate exceeds log2 M per stream (the issue saw a
        // "rate" of 15.1 bit/s/Hz from two QPSK streams), nor the Gaussian rate.
        let check_rates = |r: &PointResult, bits: f64| {
            for m in &r.receivers {
                for st in &m.streams {
                    assert!(st.rate_constellation_bps_hz <= bits, "{st:?}");
                    assert!(st.rate_constellation_bps_hz <= st.rate_gaussian_bps_hz + 1e-12);
                }
                assert!(m.rate_constellation_bps_hz <= 2.0 * bits);
                let sum: f64 = m.streams.iter().map(|s| s.rate_constellation_bps_hz).sum();
                assert!((sum - m.rate_constellation_bps_hz).abs() < 1e-12);
            }
        };
        check_rates(&r, 2.0);
        // Every amplifier, both modulations, low and high SNR: exceptions are exactly the
        // disagreeing pairs, with the rule's reason.
        for (nl, beta) in [
            (Nonlinearity::Rapp, 0.0),
            (Nonlinearity::ThirdOrder, -0.1),
            (Nonlinearity::PaperLiteral, -0.1),
            (Nonlinearity::None, 0.0),
        ] {
            for (modulation, snr_db) in [(Modulation::Qpsk, 10.0), (Modulation::Qam16, 25.0)] {
                let mut s = point(nl, beta, 0.0, snr_db);
                s.frames = 2;
                s.data = 2000;
                s.relay.modulation = modulation;
                s.mlp.epochs = 20;
                s.receivers = vec![
                    ReceiverKind::Zf,
                    ReceiverKind::Lmmse,
                    ReceiverKind::LmmsePilot,
                    ReceiverKind::Mlp,
                ];
                let r = simulate_point(&s, 2, None).unwrap();
                assert_exceptions_are_exactly_the_disagreements(&r, s.relay.is_linear());
                check_rates(&r, modulation.bits() as f64);
                assert_eq!(r.note, nl.note());
            }
        }
    }

    #[test]
    fn paired_difference_over_frames() {
        let mut s = awgn(Modulation::Qpsk, 4.0);
        s.frames = 3;
        s.data = 1000;
        let r = simulate_point(&s, 5, None).unwrap();
        let (zf, lmmse) = (&r.receivers[0], &r.receivers[1]);
        assert_eq!(zf.frame_ser.len(), 3);
        // The per-frame SERs average to the pooled SER.
        assert!((zf.frame_ser.iter().sum::<f64>() / 3.0 - zf.ser).abs() < 1e-15);
        let d = paired_ser_difference(zf, lmmse).unwrap();
        assert!((d.mean - (zf.ser - lmmse.ser)).abs() < 1e-15);
        // By hand: differences (0.1, 0.2, 0.3): mean 0.2, sd 0.1, t_2 = 4.3027 -> half width
        // 4.3027 x 0.1 / sqrt 3 = 0.2484: not resolved; (0.1, 0.11, 0.12) is.
        let (mut a, mut b) = (zf.clone(), zf.clone());
        a.frame_ser = vec![0.1, 0.2, 0.3];
        b.frame_ser = vec![0.0; 3];
        let d = paired_ser_difference(&a, &b).unwrap();
        assert!((d.mean - 0.2).abs() < 1e-15);
        assert!(
            (d.ci95[1] - d.mean - 4.302_653 * 0.1 / 3f64.sqrt()).abs() < 1e-6,
            "{d:?}"
        );
        assert_eq!(d.verdict, SerComparison::NotResolved);
        a.frame_ser = vec![0.1, 0.11, 0.12];
        assert_eq!(
            paired_ser_difference(&a, &b).unwrap().verdict,
            SerComparison::Higher
        );
        assert_eq!(
            paired_ser_difference(&b, &a).unwrap().verdict,
            SerComparison::Lower
        );
        b.frame_ser.pop();
        assert_eq!(paired_ser_difference(&a, &b), None);
    }

    #[test]
    fn unbiased_sinr_by_hand() {
        // s = (1, -1, 1, -1), s_hat = (0.6, -0.4, 0.5, -0.5): g = 2 / 4 = 0.5, residual
        // s_hat - g s = (0.1, 0.1, 0, 0), error 0.02, signal 0.25 x 4 = 1: SINR = 50.
        let s = [1.0, -1.0, 1.0, -1.0];
        let z = [0.6, -0.4, 0.5, -0.5];
        let mut c = StreamCounts::default();
        for (s, z) in s.iter().zip(&z) {
            let e = C64::new(z - s, 0.0);
            c.es += e * s;
            c.ee += e.norm_sqr();
            c.ss += s * s;
        }
        let (g, sig, err) = unbiased(&c);
        assert!((g - C64::new(0.5, 0.0)).norm() < 1e-15);
        assert!((sig - 1.0).abs() < 1e-15 && (err - 0.02).abs() < 1e-15);
        assert!((sinr_of(sig, err) - 50.0).abs() < 1e-12);
        // A phase-rotated estimate has the same SINR (g absorbs the rotation).
        let rot = C64::from_polar(1.0, 0.9);
        let mut d = StreamCounts::default();
        for (s, z) in s.iter().zip(&z) {
            let e = rot * z - s;
            d.es += e * s;
            d.ee += e.norm_sqr();
            d.ss += s * s;
        }
        let (g, sig, err) = unbiased(&d);
        assert!((g - rot * 0.5).norm() < 1e-15);
        assert!((sinr_of(sig, err) - 50.0).abs() < 1e-9);
        // Error-free and signal-free estimates are clamped, not infinite.
        assert_eq!(sinr_of(1.0, 0.0), SINR_LIMITS[1]);
        assert_eq!(sinr_of(0.0, 1.0), SINR_LIMITS[0]);
    }

    #[cfg(feature = "mlp")]
    #[test]
    fn same_seed_same_result_and_thread_count_does_not_matter() {
        let mut s = strong(-0.1, 20.0);
        s.frames = 3;
        s.data = 500;
        s.pilots = 128;
        s.mlp.epochs = 5;
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let a = one.install(|| simulate_point(&s, 4, None)).unwrap();
        let b = two.install(|| simulate_point(&s, 4, None)).unwrap();
        assert_eq!(a.receivers, b.receivers);
        assert_eq!(a.mlp, b.mlp);
        // A loaded MLP replaces training: with frame 0's weights, frame 0 scores the same.
        s.frames = 1;
        let t = simulate_point(&s, 4, None).unwrap();
        let l = simulate_point(&s, 4, t.mlp.as_ref()).unwrap();
        assert_eq!(t.receivers, l.receivers);
    }
}
