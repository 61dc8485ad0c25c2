//! The MIMO relay link studies of `aru link` (docs/model.md §5): ergodic and outage capacity
//! by Monte Carlo, and the receivers' error rates against SNR and the amplifier's drive (the
//! input back-off of the Rapp amplifier, beta of the third-order and paper-literal forms). The
//! parameters come from `[mimo]` (checked with the rest of the configuration) and from a few
//! per-call antenna counts checked here.
//!
//! Every receiver is scored on the same frames. The MLP is judged against LMMSE by the paired
//! SER difference over frames (channel draws, [`paired_ser_difference`]), not by the Wilson
//! intervals over symbols, which hold the channels fixed: [`MlpFinding`], one per point, and
//! [`mlp_findings`] for a configuration.

use crate::error::ExperimentError;
use crate::limits::MemoryEstimate;
use aru_config::Valid;
use aru_mimo::capacity::{CapacitySpec, monte_carlo_capacity};
use aru_mimo::params::ChannelKind;
use aru_mimo::special::{qam16_ser_awgn, qpsk_ser_awgn, siso_rayleigh_ergodic_bps_hz};
use aru_mimo::{
    Array, ChannelModel, Mlp, MlpSpec, Modulation, Nonlinearity, OrderException, RelaySpec,
    SerComparison, SimSpec, paired_ser_difference, simulate_point,
};
use serde::Serialize;

/// The receivers and their metrics, as [`BerOut`] and [`PointOut`] hold them.
pub use aru_mimo::{ReceiverKind, ReceiverMetrics};

/// Largest antenna count of a link end.
const MAX_ANTENNAS: i64 = 1024;

fn count(flag: &str, v: Option<i64>, default: usize) -> Result<usize, ExperimentError> {
    match v {
        None => Ok(default),
        Some(v) if (1..=MAX_ANTENNAS).contains(&v) => Ok(v as usize),
        Some(v) => Err(ExperimentError::param(
            flag,
            format!("{v}: must be an integer from 1 to {MAX_ANTENNAS}"),
        )),
    }
}

fn tower_antennas(valid: &Valid) -> usize {
    valid.spec().towers.array_rows * valid.spec().towers.array_cols
}

/// The receive array of a geometric link with `n` elements: the tower URA if `n` matches it.
fn rx_array(valid: &Valid, n: usize) -> Array {
    let t = &valid.spec().towers;
    if n == tower_antennas(valid) {
        Array::ura(t.array_rows, t.array_cols)
    } else {
        Array::ula(n)
    }
}

fn channel_model(valid: &Valid, tx: usize, rx: Array) -> Result<ChannelModel, ExperimentError> {
    let m = &valid.spec().mimo;
    match m.channel {
        ChannelKind::Rayleigh => Ok(ChannelModel::Rayleigh),
        ChannelKind::Geometric => {
            ChannelModel::geometric(Array::ula(tx), rx, m.paths, m.rician_k_db, m.p_los)
                .map_err(ExperimentError::Mimo)
        }
        ChannelKind::Awgn => Ok(ChannelModel::Identity),
    }
}

/// Parameters of a capacity study beyond `[mimo]`.
#[derive(Debug, Clone, Default)]
pub struct CapacityParams {
    /// Transmit antennas (`--nt`); default `uav.tx_antennas`.
    pub nt: Option<i64>,
    /// Receive antennas (`--nr`); default the tower array's size.
    pub nr: Option<i64>,
    /// Water-filling instead of equal power.
    pub water_filling: bool,
}

/// One SNR of a capacity study.
#[derive(Debug, Clone, Serialize)]
pub struct CapacityRowOut {
    /// SNR, dB.
    pub snr_db: f64,
    /// Ergodic capacity, bit/s/Hz.
    pub ergodic_bps_hz: f64,
    /// Its standard error; null from a single draw, which cannot estimate it.
    pub std_error: Option<f64>,
    /// Outage capacity, bit/s/Hz.
    pub outage_bps_hz: Option<f64>,
    /// Its 95% interval from order statistics; null when the draws are too few for the
    /// normal approximation of the binomial count (`n min(p, 1 - p) < 5`).
    pub outage_ci95: Option<[f64; 2]>,
    /// SISO Rayleigh only: log2(e) e^{1/snr} E1(1/snr).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closed_form_bps_hz: Option<f64>,
}

/// A capacity study's result.
#[derive(Debug, Clone, Serialize)]
pub struct CapacityOut {
    /// Transmit antennas.
    pub nt: usize,
    /// Receive antennas.
    pub nr: usize,
    /// Channel name.
    pub channel: String,
    /// `equal` or `water-filling`.
    pub power: &'static str,
    /// Channel draws.
    pub trials: usize,
    /// Outage probability.
    pub outage_probability: f64,
    /// Seed.
    pub seed: u64,
    /// What the SNR means.
    pub snr_definition: &'static str,
    /// One row per SNR.
    pub rows: Vec<CapacityRowOut>,
}

/// Ergodic and outage capacity of `[mimo]`'s channel at `mimo.snr_db`.
pub fn capacity(valid: &Valid, p: &CapacityParams) -> Result<CapacityOut, ExperimentError> {
    let s = valid.spec();
    let m = &s.mimo;
    let nt = count("--nt", p.nt, s.uav.tx_antennas)?;
    let nr = count("--nr", p.nr, tower_antennas(valid))?;
    if m.channel == ChannelKind::Awgn {
        return Err(ExperimentError::param_hint(
            "--channel",
            "awgn has no fading to average over; allowed for capacity: rayleigh, geometric",
            "use --channel rayleigh or --channel geometric",
        ));
    }
    if p.water_filling && nt.min(nr) > 64 {
        return Err(ExperimentError::param(
            "--water-filling",
            format!("supports min(--nt, --nr) <= 64, found {}", nt.min(nr)),
        ));
    }
    let channel = channel_model(valid, nt, rx_array(valid, nr))?;
    let spec = CapacitySpec {
        nt,
        nr,
        snr_db: m.snr_db.clone(),
        trials: m.trials,
        outage: Some(m.outage),
        water_filling: p.water_filling,
        channel,
    };
    let rows = monte_carlo_capacity(&spec, m.seed).map_err(ExperimentError::Mimo)?;
    let siso = nt == 1 && nr == 1 && m.channel == ChannelKind::Rayleigh && !p.water_filling;
    Ok(CapacityOut {
        nt,
        nr,
        channel: m.channel.name().to_string(),
        power: if p.water_filling {
            "water-filling"
        } else {
            "equal"
        },
        trials: m.trials,
        outage_probability: m.outage,
        seed: m.seed,
        snr_definition: "total transmit power over noise power per receive antenna; unit-power channel entries; C = log2 det(I + SNR/N_t H H^H)",
        rows: rows
            .into_iter()
            .map(|r| CapacityRowOut {
                closed_form_bps_hz: siso
                    .then(|| siso_rayleigh_ergodic_bps_hz(aru_radio::db_to_linear(r.snr_db))),
                snr_db: r.snr_db,
                ergodic_bps_hz: r.ergodic_bps_hz,
                std_error: (m.trials >= 2).then_some(r.std_error),
                outage_bps_hz: r.outage_bps_hz,
                outage_ci95: r
                    .outage_ci95
                    .filter(|_| m.trials as f64 * m.outage.min(1.0 - m.outage) >= 5.0),
            })
            .collect(),
    })
}

/// Parameters of a receiver study beyond `[mimo]`.
#[derive(Debug, Clone, Default)]
pub struct BerParams {
    /// UE antennas = streams (`--nt`); default `nodes.antennas`.
    pub nt: Option<i64>,
    /// UAV antennas (`--nu`); default `uav.rx_antennas`.
    pub nu: Option<i64>,
    /// CU antennas (`--ncu`); default the tower array's size.
    pub ncu: Option<i64>,
    /// An MLP to use for every frame instead of training one.
    pub mlp: Option<Mlp>,
    /// Receivers to score instead of `mimo.receivers`.
    pub receivers: Option<Vec<ReceiverKind>>,
}

/// Which amplifier parameter the points of a receiver study sweep: the one
/// `mimo.nonlinearity` uses (Rapp ignores beta; the third-order and paper-literal forms ignore
/// the back-off; a linear front end has neither).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Drive {
    /// `mimo.input_backoff_db` (Rapp).
    InputBackoff,
    /// `mimo.beta` (third-order, paper-literal).
    Beta,
    /// Nothing (`none`): one point per SNR.
    Linear,
}

impl Drive {
    /// The parameter `nonlinearity` uses.
    pub fn of(nonlinearity: Nonlinearity) -> Self {
        match nonlinearity {
            Nonlinearity::Rapp => Self::InputBackoff,
            Nonlinearity::ThirdOrder | Nonlinearity::PaperLiteral => Self::Beta,
            Nonlinearity::None => Self::Linear,
        }
    }

    /// The configuration key swept, if any.
    pub fn key(self) -> Option<&'static str> {
        match self {
            Self::InputBackoff => Some("mimo.input_backoff_db"),
            Self::Beta => Some("mimo.beta"),
            Self::Linear => None,
        }
    }
}

/// One (SNR, drive) point.
#[derive(Debug, Clone, Serialize)]
pub struct PointOut {
    /// SNR, dB.
    pub snr_db: f64,
    /// Nonlinearity coefficient beta (third-order and paper-literal; `null` otherwise).
    pub beta: Option<f64>,
    /// Input back-off of the Rapp amplifier, dB (`null` for the other forms).
    pub input_backoff_db: Option<f64>,
    /// Closed-form AWGN SER for the end-to-end SNR (SISO awgn channel with a linear chain:
    /// a linear front end, or a memoryless amplifier on QPSK without UAV noise, whose
    /// constant-modulus input it only scales).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub awgn_closed_form_ser: Option<f64>,
    /// Every receiver's metrics.
    pub receivers: Vec<ReceiverMetrics>,
    /// Pairs of receivers whose unbiased SINRs order them against their SERs, each with the
    /// reason and its explanation; empty when every SINR order agrees with the SER order.
    pub order_exceptions: Vec<OrderException>,
    /// The amplifier form's caveat (paper-literal: a constant offset; third-order: held at
    /// its peak), to read with the results.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub amplifier_note: Option<&'static str>,
    /// The MLP against LMMSE (else LMMSE-pilot), paired over frames, where both ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mlp_vs_lmmse: Option<MlpFinding>,
}

/// What a paired comparison over frames establishes about the MLP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum MlpVerdict {
    /// Lower SER: the 95% interval of the paired difference is below 0.
    Better,
    /// Higher SER: the interval is above 0.
    Worse,
    /// The interval contains 0, or fewer than 2 frames.
    NotResolved,
}

impl MlpVerdict {
    /// `better than`, `worse than`, `not resolved vs`.
    fn phrase(self) -> &'static str {
        match self {
            Self::Better => "better than",
            Self::Worse => "worse than",
            Self::NotResolved => "not resolved vs",
        }
    }
}

/// The MLP against a linear receiver at one point, paired frame by frame on the same symbols.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MlpFinding {
    /// SNR, dB.
    pub snr_db: f64,
    /// beta of the point (third-order, paper-literal), else `null`.
    pub beta: Option<f64>,
    /// Input back-off of the point (Rapp), dB, else `null`.
    pub input_backoff_db: Option<f64>,
    /// The receiver compared with: `lmmse` (known channel), else `lmmse-pilot`.
    pub against: &'static str,
    /// What the paired interval establishes.
    pub verdict: MlpVerdict,
    /// Mean over frames of `SER_mlp - SER_against` (the difference of the pooled SERs).
    pub ser_difference: f64,
    /// Student-t 95% interval of that mean over frames (`null` with fewer than 2 frames).
    pub ci95: Option<[f64; 2]>,
    /// Frames (channel draws) paired.
    pub frames: usize,
    /// The finding in plain words, e.g. `20 dB, rapp back-off 3 dB: MLP better than LMMSE,
    /// paired over 32 frames: SER difference -9.9e-3, 95% interval [-2.0e-2, -1.4e-4]`.
    pub finding: String,
}

/// A point's drive in words: `rapp back-off 3 dB`, `third-order beta -0.1`, `linear front end`.
fn drive_words(nl: Nonlinearity, beta: Option<f64>, backoff_db: Option<f64>) -> String {
    match (nl, beta, backoff_db) {
        (Nonlinearity::Rapp, _, Some(b)) => format!("rapp back-off {b} dB"),
        (Nonlinearity::ThirdOrder | Nonlinearity::PaperLiteral, Some(b), _) => {
            format!("{} beta {b}", nl.name())
        }
        _ => "linear front end".into(),
    }
}

/// The MLP's finding at a point from its receivers' metrics: against `lmmse` if it ran, else
/// `lmmse-pilot`; `None` without the MLP or either linear receiver.
pub fn mlp_finding(
    receivers: &[ReceiverMetrics],
    nonlinearity: Nonlinearity,
    snr_db: f64,
    beta: Option<f64>,
    input_backoff_db: Option<f64>,
) -> Option<MlpFinding> {
    let find = |k: ReceiverKind| receivers.iter().find(|x| x.receiver == k);
    let ml = find(ReceiverKind::Mlp)?;
    let (lin, against, name) = match find(ReceiverKind::Lmmse) {
        Some(l) => (l, "lmmse", "LMMSE"),
        None => (
            find(ReceiverKind::LmmsePilot)?,
            "lmmse-pilot",
            "LMMSE-pilot",
        ),
    };
    let at = format!(
        "{snr_db} dB, {}",
        drive_words(nonlinearity, beta, input_backoff_db)
    );
    let frames = ml.frame_ser.len();
    let (verdict, ser_difference, ci95, finding) = match paired_ser_difference(ml, lin) {
        Some(d) => {
            let verdict = match d.verdict {
                SerComparison::Lower => MlpVerdict::Better,
                SerComparison::Higher => MlpVerdict::Worse,
                SerComparison::NotResolved => MlpVerdict::NotResolved,
            };
            let finding = format!(
                "{at}: MLP {} {name}, paired over {} frames: SER difference {:+.1e}, 95% interval [{:+.1e}, {:+.1e}]",
                verdict.phrase(),
                d.frames,
                d.mean,
                d.ci95[0],
                d.ci95[1]
            );
            (verdict, d.mean, Some(d.ci95), finding)
        }
        None => (
            MlpVerdict::NotResolved,
            ml.ser - lin.ser,
            None,
            format!(
                "{at}: MLP not resolved vs {name}: {frames} frame, and a paired comparison needs at least 2 (mimo.frames)"
            ),
        ),
    };
    Some(MlpFinding {
        snr_db,
        beta,
        input_backoff_db,
        against,
        verdict,
        ser_difference,
        ci95,
        frames,
        finding,
    })
}

/// `summary.json` of a receiver study.
#[derive(Debug, Clone, Serialize)]
pub struct BerSummary {
    /// Modulation.
    pub modulation: &'static str,
    /// Channel.
    pub channel: String,
    /// Nonlinearity (amplifier form).
    pub nonlinearity: String,
    /// Rapp smoothness p (Rapp only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rapp_smoothness: Option<f64>,
    /// The configuration key the points sweep besides the SNR (`null` for a linear front end).
    pub swept: Option<&'static str>,
    /// The amplifier form's caveat, once for the study (also on every point).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub amplifier_note: Option<&'static str>,
    /// UE antennas.
    pub nt: usize,
    /// UAV antennas.
    pub nu: usize,
    /// CU antennas.
    pub ncu: usize,
    /// What the constellation carries at most: `N_t log2 M`, bit/s/Hz (the ceiling of every
    /// constellation-limited rate).
    pub rate_ceiling_bps_hz: f64,
    /// UAV receiver noise on.
    pub uav_noise: bool,
    /// CU SNR minus UAV SNR, dB.
    pub cu_snr_offset_db: f64,
    /// Frames per point.
    pub frames: usize,
    /// Pilots per frame.
    pub pilots_per_frame: usize,
    /// Data symbols per frame.
    pub data_per_frame: usize,
    /// Seed.
    pub seed: u64,
    /// MLP parameters.
    pub mlp: MlpSpec,
    /// Where a loaded MLP came from (set by the caller).
    pub mlp_loaded_from: Option<String>,
    /// What the SNR means.
    pub snr_definition: &'static str,
    /// What the SER/BER intervals are.
    pub interval: &'static str,
    /// What the MLP-vs-LMMSE intervals are.
    pub paired_interval: &'static str,
    /// The MLP against LMMSE at every point, in words (point order).
    pub mlp_findings: Vec<String>,
    /// The points, drive-major (all SNRs of the first back-off or beta, then the next).
    pub points: Vec<PointOut>,
}

/// A receiver study: its summary, and the MLP trained on the first frame of the first point.
#[derive(Debug)]
pub struct BerOut {
    /// The summary.
    pub summary: BerSummary,
    /// The receivers, in order.
    pub receivers: Vec<ReceiverKind>,
    /// The first trained MLP.
    pub trained_mlp: Option<Mlp>,
}

/// Error rates of the receivers (`mimo.receivers`, or `p.receivers`) at every `mimo.snr_db`
/// and every value of the amplifier parameter `mimo.nonlinearity` uses ([`Drive`]).
pub fn ber(valid: &Valid, p: BerParams) -> Result<BerOut, ExperimentError> {
    let s = valid.spec();
    let m = &s.mimo;
    let receivers = p.receivers.clone().unwrap_or_else(|| m.receivers.clone());
    if receivers.is_empty() {
        return Err(ExperimentError::param(
            "mimo.receivers (--receiver)",
            "[]: at least one receiver",
        ));
    }
    let nt = count("--nt", p.nt, s.nodes.antennas)?;
    let nu = count("--nu", p.nu, s.uav.rx_antennas)?;
    let ncu = count("--ncu", p.ncu, tower_antennas(valid))?;
    if receivers.contains(&ReceiverKind::Zf) && nt > nu.min(ncu) {
        return Err(ExperimentError::param_hint(
            "--receiver",
            format!(
                "zf: zero-forcing needs N_t <= N_r at every hop: --nt {nt}, --nu {nu}, --ncu {ncu}"
            ),
            "drop zf from --receiver or use fewer streams",
        ));
    }
    if m.pilots < nt {
        return Err(ExperimentError::param(
            "--pilots",
            format!("{}: needs at least --nt = {nt}", m.pilots),
        ));
    }
    let uplink = channel_model(valid, nt, Array::ula(nu))?;
    let fronthaul = channel_model(valid, nu, rx_array(valid, ncu))?;
    let mlp = MlpSpec {
        hidden: m.mlp_hidden.clone(),
        epochs: m.mlp_epochs,
        batch: m.mlp_batch,
        learning_rate: m.mlp_learning_rate,
    };
    let data = m.symbols.div_ceil(m.frames);
    let drive = Drive::of(m.nonlinearity);
    let drives: Vec<(Option<f64>, Option<f64>)> = match drive {
        Drive::InputBackoff => m
            .input_backoff_db
            .iter()
            .map(|b| (None, Some(*b)))
            .collect(),
        Drive::Beta => m.beta.iter().map(|b| (Some(*b), None)).collect(),
        Drive::Linear => vec![(None, None)],
    };
    let mut points = Vec::new();
    let mut trained_mlp: Option<Mlp> = None;
    for &(beta, backoff_db) in &drives {
        for &snr_db in &m.snr_db {
            let spec = SimSpec {
                relay: RelaySpec {
                    nt,
                    nu,
                    ncu,
                    uplink: uplink.clone(),
                    fronthaul: fronthaul.clone(),
                    nonlinearity: m.nonlinearity,
                    // The parameter a form does not use is inert; any checked value will do.
                    beta: beta.unwrap_or(0.0),
                    rapp_smoothness: m.rapp_smoothness,
                    input_backoff_db: backoff_db.unwrap_or(m.input_backoff_db[0]),
                    snr_db,
                    cu_snr_offset_db: m.cu_snr_offset_db,
                    uav_noise: m.uav_noise,
                    modulation: m.modulation,
                },
                receivers: receivers.clone(),
                frames: m.frames,
                pilots: m.pilots,
                data,
                mlp: mlp.clone(),
            };
            // Common random numbers: every point draws the same channels, symbols and unit
            // noise (scaled by its SNR), so curves differ by SNR and drive only.
            let r = simulate_point(&spec, m.seed, p.mlp.as_ref()).map_err(ExperimentError::Mimo)?;
            if trained_mlp.is_none() {
                trained_mlp = r.mlp.clone();
            }
            // A linear chain, or a memoryless amplifier that only scales a constant-modulus
            // input (QPSK without UAV noise; the relay gain removes the scale).
            let scaled_only = !m.uav_noise
                && m.modulation == Modulation::Qpsk
                && matches!(
                    m.nonlinearity,
                    Nonlinearity::Rapp | Nonlinearity::ThirdOrder
                );
            let awgn_closed_form_ser = (m.channel == ChannelKind::Awgn
                && nt == 1
                && (spec.relay.is_linear() || scaled_only))
                .then(|| {
                    let su2 = spec.relay.uav_noise_var();
                    let sc2 = spec.relay.cu_noise_var();
                    // y = g (x + n_u) + n_c with g^2 (1 + s_u^2) = 1: SNR = 1 / (s_u^2 + s_c^2 (1 + s_u^2)).
                    let snr = 1.0 / (su2 + sc2 * (1.0 + su2));
                    match m.modulation {
                        Modulation::Qpsk => qpsk_ser_awgn(snr),
                        Modulation::Qam16 => qam16_ser_awgn(snr),
                    }
                });
            let mlp_vs_lmmse = mlp_finding(&r.receivers, m.nonlinearity, snr_db, beta, backoff_db);
            points.push(PointOut {
                snr_db,
                beta,
                input_backoff_db: backoff_db,
                awgn_closed_form_ser,
                receivers: r.receivers,
                order_exceptions: r.order_exceptions,
                amplifier_note: r.note,
                mlp_vs_lmmse,
            });
        }
    }
    let summary = BerSummary {
        modulation: m.modulation.name(),
        channel: m.channel.name().to_string(),
        nonlinearity: m.nonlinearity.name().to_string(),
        rapp_smoothness: (m.nonlinearity == Nonlinearity::Rapp).then_some(m.rapp_smoothness),
        swept: drive.key(),
        amplifier_note: m.nonlinearity.note(),
        nt,
        nu,
        ncu,
        rate_ceiling_bps_hz: (nt as u32 * m.modulation.bits()) as f64,
        uav_noise: m.uav_noise,
        cu_snr_offset_db: m.cu_snr_offset_db,
        frames: m.frames,
        pilots_per_frame: m.pilots,
        data_per_frame: data,
        seed: m.seed,
        mlp,
        mlp_loaded_from: None,
        snr_definition: "per receive antenna: signal power N_t over UAV noise (unit-energy symbols, unit-power channel entries); CU: N_u over CU noise, at SNR + cu_snr_offset_db",
        interval: "ser_ci95, ber_ci95: 95% Wilson score intervals over all symbol decisions, given the drawn channels (they leave out the uncertainty over channel draws)",
        paired_interval: "mlp_vs_lmmse: mean over frames of the per-frame SER difference (MLP minus the other) with its Student-t 95% interval over the frames (channel draws), the MLP better or worse only when the interval excludes 0",
        mlp_findings: points
            .iter()
            .filter_map(|p| p.mlp_vs_lmmse.as_ref().map(|f| f.finding.clone()))
            .collect(),
        points,
    };
    Ok(BerOut {
        summary,
        receivers,
        trained_mlp,
    })
}

/// The memory of a receiver study before any work ([`crate::limits::link_ber`]), with the
/// antenna counts of `p` or their defaults (a count out of range is refused later, by [`ber`]).
pub fn ber_memory(valid: &Valid, p: &BerParams) -> MemoryEstimate {
    let s = valid.spec();
    let dim = |x: Option<i64>, d: usize| x.map_or(d as u64, |v| v.max(0) as u64);
    crate::limits::link_ber(
        valid,
        dim(p.nt, s.nodes.antennas),
        dim(p.nu, s.uav.rx_antennas),
        dim(p.ncu, tower_antennas(valid)),
    )
}

/// The amplifier parameters a caller gave explicitly (flags `--beta`, `--backoff-db`,
/// `--rapp-smoothness`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DriveGiven {
    /// `--beta` (`mimo.beta`).
    pub beta: bool,
    /// `--backoff-db` (`mimo.input_backoff_db`).
    pub backoff_db: bool,
    /// `--rapp-smoothness` (`mimo.rapp_smoothness`).
    pub rapp_smoothness: bool,
}

/// An amplifier parameter given that `mimo.nonlinearity` does not use: it would change
/// nothing, so it is refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnusedDrive {
    /// The flag, e.g. `--beta`.
    pub flag: &'static str,
    /// Why it is refused (without the flag).
    pub message: String,
    /// What to do instead.
    pub hint: String,
}

/// The first amplifier parameter in `given` that `nonlinearity` does not use ([`Drive`]), if
/// any: beta is for third-order and paper-literal, the back-off and smoothness for rapp.
pub fn unused_drive(nonlinearity: Nonlinearity, given: DriveGiven) -> Option<UnusedDrive> {
    let drive = Drive::of(nonlinearity);
    let backoff_flag = if given.backoff_db {
        "--backoff-db"
    } else {
        "--rapp-smoothness"
    };
    [
        (given.beta, "--beta", Drive::Beta, "--backoff-db"),
        (
            given.backoff_db || given.rapp_smoothness,
            backoff_flag,
            Drive::InputBackoff,
            "--beta",
        ),
    ]
    .into_iter()
    .find(|&(g, _, wanted, _)| g && drive != wanted)
    .map(|(_, flag, _, use_instead)| UnusedDrive {
        flag,
        message: format!(
            "mimo.nonlinearity = \"{}\" does not use it (rapp uses --backoff-db and --rapp-smoothness; third-order and paper-literal use --beta; none uses neither)",
            nonlinearity.name()
        ),
        hint: match drive {
            Drive::Linear => format!("drop {flag}, or choose --nonlinearity"),
            _ => format!("use {use_instead}, or choose --nonlinearity"),
        },
    })
}

/// What to read with a receiver study's results, one line each, in order: the amplifier
/// form's caveat, the points where unbiased SINR and SER order two receivers differently,
/// and the receiver points without a symbol error (which a log SER axis cannot show).
pub fn ber_notes(s: &BerSummary) -> Vec<String> {
    let mut notes = Vec::new();
    if let Some(note) = s.amplifier_note {
        notes.push(note.to_string());
    }
    let exceptions: usize = s.points.iter().map(|p| p.order_exceptions.len()).sum();
    if exceptions > 0 {
        notes.push(format!(
            "{exceptions} pair(s) of receivers whose unbiased SINR orders them against their SER, each with its reason: summary.json, points[].order_exceptions"
        ));
    }
    let error_free = s
        .points
        .iter()
        .flat_map(|p| &p.receivers)
        .filter(|x| x.symbol_errors == 0)
        .count();
    if error_free > 0 {
        notes.push(format!(
            "{error_free} receiver point(s) had no symbol error: a zero SER has no place on the log axis of ber.png, so those curves stop short; their 95% upper bounds are in ber.csv (ser_hi95)"
        ));
    }
    notes
}

/// The MLP against the known-channel LMMSE at every (SNR, drive) point of a configuration's
/// receiver study, paired over its `mimo.frames` frames: runs the study with the receivers
/// `lmmse` and `mlp` only (the MLP's decisions do not depend on which other receivers run:
/// same frames, same training stream) and gives each point's [`MlpFinding`], whose `finding`
/// is the plain-language verdict.
pub fn mlp_findings(valid: &Valid) -> Result<Vec<MlpFinding>, ExperimentError> {
    let out = ber(
        valid,
        BerParams {
            receivers: Some(vec![ReceiverKind::Lmmse, ReceiverKind::Mlp]),
            ..BerParams::default()
        },
    )?;
    Ok(out
        .summary
        .points
        .into_iter()
        .filter_map(|p| p.mlp_vs_lmmse)
        .collect())
}

/// The name a value serialises to (an enum's configuration name).
pub fn serde_name<T: Serialize>(v: &T) -> String {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::String(s)) => s,
        _ => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(sets: &[&str]) -> Valid {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        aru_config::load(&[], &sets).expect("config")
    }

    #[test]
    fn a_drive_flag_the_amplifier_does_not_use_is_refused() {
        let given = |beta, backoff_db, rapp_smoothness| DriveGiven {
            beta,
            backoff_db,
            rapp_smoothness,
        };
        assert_eq!(
            unused_drive(Nonlinearity::Rapp, given(false, true, true)),
            None
        );
        assert_eq!(
            unused_drive(Nonlinearity::PaperLiteral, given(true, false, false)),
            None
        );
        assert_eq!(
            unused_drive(Nonlinearity::None, DriveGiven::default()),
            None
        );
        let u = unused_drive(Nonlinearity::Rapp, given(true, false, false)).unwrap();
        assert_eq!(u.flag, "--beta");
        assert!(
            u.message
                .starts_with("mimo.nonlinearity = \"rapp\" does not use it"),
            "{}",
            u.message
        );
        assert_eq!(u.hint, "use --backoff-db, or choose --nonlinearity");
        let u = unused_drive(Nonlinearity::ThirdOrder, given(false, false, true)).unwrap();
        assert_eq!(u.flag, "--rapp-smoothness");
        assert_eq!(u.hint, "use --beta, or choose --nonlinearity");
        let u = unused_drive(Nonlinearity::None, given(false, true, true)).unwrap();
        assert_eq!(u.flag, "--backoff-db");
        assert_eq!(u.hint, "drop --backoff-db, or choose --nonlinearity");
        // --beta is named first when both are wrong.
        let u = unused_drive(Nonlinearity::None, given(true, true, false)).unwrap();
        assert_eq!(u.flag, "--beta");
    }

    #[test]
    fn ber_memory_uses_the_default_antenna_counts() {
        let v = config(&[]);
        let s = v.spec();
        let d = crate::limits::link_ber(
            &v,
            s.nodes.antennas as u64,
            s.uav.rx_antennas as u64,
            tower_antennas(&v) as u64,
        );
        assert_eq!(ber_memory(&v, &BerParams::default()).total(), d.total());
        let p = BerParams {
            nt: Some(3),
            nu: Some(-1),
            ncu: Some(5),
            ..BerParams::default()
        };
        assert_eq!(
            ber_memory(&v, &p).total(),
            crate::limits::link_ber(&v, 3, 0, 5).total()
        );
    }

    #[test]
    fn ber_notes_count_what_the_figures_cannot_show() {
        let v = config(&[
            "mimo.snr_db=[10.0, 20.0]",
            "mimo.frames=2",
            "mimo.symbols=400",
            "mimo.nonlinearity=\"paper-literal\"",
        ]);
        let mut s = ber(
            &v,
            BerParams {
                receivers: Some(vec![ReceiverKind::Zf, ReceiverKind::Lmmse]),
                ..BerParams::default()
            },
        )
        .unwrap()
        .summary;
        for p in &mut s.points {
            p.order_exceptions.clear();
            for r in &mut p.receivers {
                r.symbol_errors = 1;
            }
        }
        let notes = ber_notes(&s);
        assert_eq!(notes, vec![s.amplifier_note.unwrap().to_string()]);
        s.amplifier_note = None;
        assert!(ber_notes(&s).is_empty());
        s.points[0].receivers[1].symbol_errors = 0;
        s.points[1].receivers[0].symbol_errors = 0;
        let notes = ber_notes(&s);
        assert_eq!(notes.len(), 1);
        assert!(
            notes[0].starts_with("2 receiver point(s) had no symbol error: "),
            "{notes:?}"
        );
    }
}
