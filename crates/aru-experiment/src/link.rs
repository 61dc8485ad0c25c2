//! The MIMO relay link studies of `aru link` (docs/model.md §5): ergodic and outage capacity
//! by Monte Carlo, and the receivers' error rates against SNR and the nonlinearity. The
//! parameters come from `[mimo]` (checked with the rest of the configuration) and from a few
//! per-call antenna counts checked here.

use crate::check::Valid;
use crate::error::ExperimentError;
use crate::spec::ChannelKind;
use aru_mimo::capacity::{CapacitySpec, monte_carlo_capacity};
use aru_mimo::special::{qam16_ser_awgn, qpsk_ser_awgn, siso_rayleigh_ergodic_bps_hz};
use aru_mimo::{
    Array, ChannelModel, Mlp, MlpSpec, Modulation, ReceiverKind, ReceiverMetrics, RelaySpec,
    SimSpec, simulate_point,
};
use serde::Serialize;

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
    /// Its standard error.
    pub std_error: f64,
    /// Outage capacity, bit/s/Hz.
    pub outage_bps_hz: Option<f64>,
    /// Its 95% interval.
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
                std_error: r.std_error,
                outage_bps_hz: r.outage_bps_hz,
                outage_ci95: r.outage_ci95,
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
}

/// One (SNR, beta) point.
#[derive(Debug, Clone, Serialize)]
pub struct PointOut {
    /// SNR, dB.
    pub snr_db: f64,
    /// Nonlinearity coefficient.
    pub beta: f64,
    /// Closed-form AWGN SER for the end-to-end SNR (SISO awgn channel, beta = 0 only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub awgn_closed_form_ser: Option<f64>,
    /// Every receiver's metrics.
    pub receivers: Vec<ReceiverMetrics>,
    /// MLP SER minus LMMSE SER where both ran, and the verdict from their 95% intervals.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mlp_vs_lmmse: Option<Comparison>,
}

/// The MLP against a linear receiver on the same symbols.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    /// The linear receiver compared with.
    pub against: &'static str,
    /// MLP SER minus its SER.
    pub ser_difference: f64,
    /// `mlp better`, `mlp worse` or `no significant difference` (95% intervals).
    pub verdict: &'static str,
}

/// `summary.json` of a receiver study.
#[derive(Debug, Clone, Serialize)]
pub struct BerSummary {
    /// Modulation.
    pub modulation: &'static str,
    /// Channel.
    pub channel: String,
    /// Nonlinearity.
    pub nonlinearity: String,
    /// UE antennas.
    pub nt: usize,
    /// UAV antennas.
    pub nu: usize,
    /// CU antennas.
    pub ncu: usize,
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
    /// What the intervals are.
    pub interval: &'static str,
    /// The points, beta-major.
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

/// Error rates of `mimo.receivers` at every `mimo.snr_db` and `mimo.beta`.
pub fn ber(valid: &Valid, p: BerParams) -> Result<BerOut, ExperimentError> {
    let s = valid.spec();
    let m = &s.mimo;
    let receivers = m.receivers.clone();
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
    let mut points = Vec::new();
    let mut trained_mlp: Option<Mlp> = None;
    for &beta in &m.beta {
        for &snr_db in &m.snr_db {
            let spec = SimSpec {
                relay: RelaySpec {
                    nt,
                    nu,
                    ncu,
                    uplink: uplink.clone(),
                    fronthaul: fronthaul.clone(),
                    nonlinearity: m.nonlinearity,
                    beta,
                    rapp_smoothness: m.rapp_smoothness,
                    input_backoff_db: m.input_backoff_db,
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
            // noise (scaled by its SNR), so curves differ by SNR and beta only.
            let r = simulate_point(&spec, m.seed, p.mlp.as_ref()).map_err(ExperimentError::Mimo)?;
            if trained_mlp.is_none() {
                trained_mlp = r.mlp.clone();
            }
            let awgn_closed_form_ser = (m.channel == ChannelKind::Awgn && nt == 1 && beta == 0.0)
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
            let find = |k: ReceiverKind| r.receivers.iter().find(|x| x.receiver == k);
            let mlp_vs_lmmse = find(ReceiverKind::Mlp).and_then(|ml| {
                let (lin, against) = match find(ReceiverKind::Lmmse) {
                    Some(l) => (l, "lmmse"),
                    None => (find(ReceiverKind::LmmsePilot)?, "lmmse-pilot"),
                };
                let verdict = if ml.ser_ci95[1] < lin.ser_ci95[0] {
                    "mlp better"
                } else if ml.ser_ci95[0] > lin.ser_ci95[1] {
                    "mlp worse"
                } else {
                    "no significant difference"
                };
                Some(Comparison {
                    against,
                    ser_difference: ml.ser - lin.ser,
                    verdict,
                })
            });
            points.push(PointOut {
                snr_db,
                beta,
                awgn_closed_form_ser,
                receivers: r.receivers,
                mlp_vs_lmmse,
            });
        }
    }
    let summary = BerSummary {
        modulation: m.modulation.name(),
        channel: m.channel.name().to_string(),
        nonlinearity: serde_name(&m.nonlinearity),
        nt,
        nu,
        ncu,
        uav_noise: m.uav_noise,
        cu_snr_offset_db: m.cu_snr_offset_db,
        frames: m.frames,
        pilots_per_frame: m.pilots,
        data_per_frame: data,
        seed: m.seed,
        mlp,
        mlp_loaded_from: None,
        snr_definition: "per receive antenna: signal power N_t over UAV noise (unit-energy symbols, unit-power channel entries); CU: N_u over CU noise, at SNR + cu_snr_offset_db",
        interval: "95% Wilson score interval over all symbol decisions (given the drawn channels)",
        points,
    };
    Ok(BerOut {
        summary,
        receivers,
        trained_mlp,
    })
}

/// The name a value serialises to (an enum's configuration name).
pub fn serde_name<T: Serialize>(v: &T) -> String {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::String(s)) => s,
        _ => String::new(),
    }
}
