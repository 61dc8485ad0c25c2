//! `aru link`: the MIMO relay link (MODEL.md §5).
//!
//! * `aru link capacity`: ergodic and outage capacity by Monte Carlo (JSON on stdout);
//! * `aru link ber`: SER/BER/EVM/rate of each receiver against SNR and beta, written to
//!   `DIR/ber.csv`, `DIR/ber.png|svg` and `DIR/summary.json`.
//!
//! Also [`fronthaul_rate_table`]: one ergodic MIMO fronthaul rate per sub-region, for
//! `radio.fronthaul_model = "mimo-ergodic"`.

use crate::config::mimo::{MimoSection, RECEIVER_NAMES};
use crate::config::{Config, Loaded};
use crate::error::user_error;
use crate::output::{ensure_dir, print_json, write_atomic, write_json};
use anyhow::{Context, Result};
use aru_mimo::capacity::{
    CapacitySpec, FronthaulSpec, LargeScale, chunk_rng, fronthaul_ergodic_bps_hz,
    monte_carlo_capacity,
};
use aru_mimo::special::{qam16_ser_awgn, qpsk_ser_awgn, siso_rayleigh_ergodic_bps_hz};
use aru_mimo::{
    Array, ChannelModel, MimoError, Mlp, MlpSpec, Modulation, Nonlinearity, ReceiverKind,
    RelaySpec, SimSpec, simulate_point,
};
use clap::Subcommand;
use rayon::prelude::*;
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `aru link`.
#[derive(Debug, clap::Args)]
pub struct LinkArgs {
    #[command(subcommand)]
    pub command: LinkCommand,
}

/// The `aru link` subcommands.
#[derive(Debug, Subcommand)]
pub enum LinkCommand {
    /// Ergodic and outage MIMO capacity by Monte Carlo; prints JSON rows.
    Capacity(CapacityArgs),
    /// Error rates of the ZF, LMMSE and MLP receivers against SNR and beta.
    Ber(BerArgs),
}

/// `aru link capacity`.
#[derive(Debug, clap::Args)]
pub struct CapacityArgs {
    /// Transmit antennas [default: uav.tx_antennas].
    #[arg(long, allow_hyphen_values = true)]
    pub nt: Option<i64>,
    /// Receive antennas [default: towers.array_rows x towers.array_cols].
    #[arg(long, allow_hyphen_values = true)]
    pub nr: Option<i64>,
    /// SNRs in dB, comma-separated: total transmit power over noise per receive antenna
    /// [default: mimo.snr_db].
    #[arg(long = "snr-db", value_name = "LIST", allow_hyphen_values = true)]
    pub snr_db: Option<String>,
    /// rayleigh | geometric [default: mimo.channel]. Geometric: ULA at the transmitter; at
    /// the receiver the tower URA when --nr equals its size, else a ULA.
    #[arg(long)]
    pub channel: Option<String>,
    /// Channel draws [default: mimo.trials].
    #[arg(long, allow_hyphen_values = true)]
    pub trials: Option<i64>,
    /// Outage probability in (0, 1) for the outage capacity [default: mimo.outage].
    #[arg(long, allow_hyphen_values = true)]
    pub outage: Option<f64>,
    /// Water-filling instead of equal power.
    #[arg(long)]
    pub water_filling: bool,
    /// Seed [default: mimo.seed].
    #[arg(long)]
    pub seed: Option<u64>,
}

/// `aru link ber`.
#[derive(Debug, clap::Args)]
pub struct BerArgs {
    /// qpsk | 16qam [default: mimo.modulation].
    #[arg(long)]
    pub modulation: Option<String>,
    /// SNRs in dB per receive antenna at the UAV (and the CU, plus mimo.cu_snr_offset_db)
    /// [default: mimo.snr_db].
    #[arg(long = "snr-db", value_name = "LIST", allow_hyphen_values = true)]
    pub snr_db: Option<String>,
    /// Nonlinearity coefficients, comma-separated [default: mimo.beta].
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    pub beta: Option<String>,
    /// Receivers, comma-separated: zf, lmmse, lmmse-pilot, mlp [default: mimo.receivers].
    #[arg(long, value_name = "LIST")]
    pub receiver: Option<String>,
    /// Data symbol vectors per point [default: mimo.symbols].
    #[arg(long, allow_hyphen_values = true)]
    pub symbols: Option<i64>,
    /// Block-fading frames per point [default: mimo.frames].
    #[arg(long, allow_hyphen_values = true)]
    pub frames: Option<i64>,
    /// Pilot symbol vectors per frame [default: mimo.pilots].
    #[arg(long, allow_hyphen_values = true)]
    pub pilots: Option<i64>,
    /// rayleigh | geometric | awgn [default: mimo.channel]; awgn needs --nt = --nu = --ncu.
    #[arg(long)]
    pub channel: Option<String>,
    /// third-order | paper-literal [default: mimo.nonlinearity].
    #[arg(long)]
    pub nonlinearity: Option<String>,
    /// UE antennas = streams [default: nodes.antennas].
    #[arg(long, allow_hyphen_values = true)]
    pub nt: Option<i64>,
    /// UAV antennas (receive = transmit) [default: uav.rx_antennas].
    #[arg(long, allow_hyphen_values = true)]
    pub nu: Option<i64>,
    /// CU antennas [default: towers.array_rows x towers.array_cols].
    #[arg(long, allow_hyphen_values = true)]
    pub ncu: Option<i64>,
    /// No noise at the UAV receiver (the paper's eq. 6: noise at the CU only).
    #[arg(long)]
    pub no_uav_noise: bool,
    /// Seed [default: mimo.seed].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write the MLP trained on the first frame of the first point to FILE.
    #[arg(long, value_name = "FILE")]
    pub save_mlp: Option<PathBuf>,
    /// Use the MLP in FILE for every frame instead of training one.
    #[arg(long, value_name = "FILE")]
    pub load_mlp: Option<PathBuf>,
}

/// Runs `aru link`.
pub fn run(args: &LinkArgs, cfg: &Loaded) -> Result<()> {
    match &args.command {
        LinkCommand::Capacity(a) => capacity(a, &cfg.config),
        LinkCommand::Ber(a) => ber(a, &cfg.config),
    }
}

fn mimo_err(e: MimoError) -> anyhow::Error {
    user_error(e.to_string(), None)
}

fn count(flag: &str, v: Option<i64>, default: i64, lo: i64, hi: i64) -> Result<usize> {
    let v = v.unwrap_or(default);
    if v < lo || v > hi {
        return Err(user_error(
            format!("{flag} {v}: must be an integer from {lo} to {hi}"),
            None,
        ));
    }
    Ok(v as usize)
}

fn list(flag: &str, s: Option<&str>, default: &[f64], lo: f64, hi: f64) -> Result<Vec<f64>> {
    let v = match s {
        Some(s) => {
            crate::parse::list(s).map_err(|e| user_error(format!("{flag} {s}: {e}"), None))?
        }
        None => default.to_vec(),
    };
    if v.is_empty() {
        return Err(user_error(
            format!("{flag}: needs at least one value"),
            None,
        ));
    }
    if let Some(x) = v
        .iter()
        .find(|x| !(x.is_finite() && **x >= lo && **x <= hi))
    {
        return Err(user_error(
            format!("{flag}: {x} is out of range; allowed [{lo}, {hi}]"),
            None,
        ));
    }
    Ok(v)
}

fn tower_antennas(cfg: &Config) -> i64 {
    cfg.towers.array_rows * cfg.towers.array_cols
}

/// The receive array of a geometric link with `n` elements: the tower URA if `n` matches it.
fn rx_array(cfg: &Config, n: usize) -> Array {
    if n as i64 == tower_antennas(cfg) {
        Array::ura(
            cfg.towers.array_rows as usize,
            cfg.towers.array_cols as usize,
        )
    } else {
        Array::ula(n)
    }
}

fn channel_model(
    name: &str,
    flag: &str,
    m: &MimoSection,
    tx: usize,
    rx: Array,
    allow_awgn: bool,
) -> Result<ChannelModel> {
    match name {
        "rayleigh" => Ok(ChannelModel::Rayleigh),
        "geometric" => {
            ChannelModel::geometric(Array::ula(tx), rx, m.paths as usize, m.rician_k_db, m.p_los)
                .map_err(mimo_err)
        }
        "awgn" if allow_awgn => Ok(ChannelModel::Identity),
        other => Err(user_error(
            format!(
                "{flag} `{other}` is not one of: rayleigh, geometric{}",
                if allow_awgn { ", awgn" } else { "" }
            ),
            None,
        )),
    }
}

#[derive(Serialize)]
struct CapacityRowOut {
    snr_db: f64,
    ergodic_bps_hz: f64,
    std_error: f64,
    outage_bps_hz: Option<f64>,
    outage_ci95: Option<[f64; 2]>,
    /// SISO Rayleigh only: log2(e) e^{1/snr} E1(1/snr).
    #[serde(skip_serializing_if = "Option::is_none")]
    closed_form_bps_hz: Option<f64>,
}

#[derive(Serialize)]
struct CapacityOut {
    nt: usize,
    nr: usize,
    channel: String,
    power: &'static str,
    trials: usize,
    outage_probability: f64,
    seed: u64,
    snr_definition: &'static str,
    rows: Vec<CapacityRowOut>,
}

fn capacity(a: &CapacityArgs, cfg: &Config) -> Result<()> {
    let m = &cfg.mimo;
    let nt = count("--nt", a.nt, cfg.uav.tx_antennas, 1, 1024)?;
    let nr = count("--nr", a.nr, tower_antennas(cfg), 1, 1024)?;
    let snr_db = list("--snr-db", a.snr_db.as_deref(), &m.snr_db, -100.0, 100.0)?;
    let trials = count("--trials", a.trials, m.trials, 1, 1_000_000_000)?;
    let outage = a.outage.unwrap_or(m.outage);
    if !(outage > 0.0 && outage < 1.0) {
        return Err(user_error(
            format!("--outage {outage}: must be strictly between 0 and 1"),
            Some("e.g. --outage 0.1 for the 10% outage capacity".into()),
        ));
    }
    if a.water_filling && nt.min(nr) > 64 {
        return Err(user_error(
            format!(
                "--water-filling supports min(--nt, --nr) <= 64, found {}",
                nt.min(nr)
            ),
            None,
        ));
    }
    let name = a.channel.as_deref().unwrap_or(&m.channel);
    let channel = channel_model(name, "--channel", m, nt, rx_array(cfg, nr), false)?;
    let seed = a.seed.unwrap_or(m.seed as u64);
    let spec = CapacitySpec {
        nt,
        nr,
        snr_db,
        trials,
        outage: Some(outage),
        water_filling: a.water_filling,
        channel,
    };
    let rows = monte_carlo_capacity(&spec, seed).map_err(mimo_err)?;
    let siso = nt == 1 && nr == 1 && name == "rayleigh" && !a.water_filling;
    let out = CapacityOut {
        nt,
        nr,
        channel: name.to_string(),
        power: if a.water_filling {
            "water-filling"
        } else {
            "equal"
        },
        trials,
        outage_probability: outage,
        seed,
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
    };
    print_json(&out)
}

#[derive(Serialize)]
struct PointOut {
    snr_db: f64,
    beta: f64,
    /// Closed-form AWGN SER for the end-to-end SNR (SISO awgn channel, beta = 0 only).
    #[serde(skip_serializing_if = "Option::is_none")]
    awgn_closed_form_ser: Option<f64>,
    receivers: Vec<aru_mimo::ReceiverMetrics>,
    /// MLP SER minus LMMSE SER where both ran, and the verdict from their 95% intervals.
    #[serde(skip_serializing_if = "Option::is_none")]
    mlp_vs_lmmse: Option<Comparison>,
}

#[derive(Serialize)]
struct Comparison {
    against: &'static str,
    ser_difference: f64,
    verdict: &'static str,
}

#[derive(Serialize)]
struct BerSummary {
    modulation: &'static str,
    channel: String,
    nonlinearity: String,
    nt: usize,
    nu: usize,
    ncu: usize,
    uav_noise: bool,
    cu_snr_offset_db: f64,
    frames: usize,
    pilots_per_frame: usize,
    data_per_frame: usize,
    seed: u64,
    mlp: MlpSpec,
    mlp_loaded_from: Option<String>,
    snr_definition: &'static str,
    interval: &'static str,
    points: Vec<PointOut>,
}

fn ber(a: &BerArgs, cfg: &Config) -> Result<()> {
    let m = &cfg.mimo;
    let mod_name = a.modulation.as_deref().unwrap_or(&m.modulation);
    let modulation = Modulation::from_name(mod_name).ok_or_else(|| {
        user_error(
            format!("--modulation `{mod_name}` is not one of: qpsk, 16qam"),
            None,
        )
    })?;
    let snrs = list("--snr-db", a.snr_db.as_deref(), &m.snr_db, -100.0, 100.0)?;
    let betas = list("--beta", a.beta.as_deref(), &m.beta, -10.0, 10.0)?;
    let names: Vec<String> = match &a.receiver {
        Some(s) => s.split(',').map(|x| x.trim().to_string()).collect(),
        None => m.receivers.clone(),
    };
    let mut receivers = Vec::new();
    for n in &names {
        let k = ReceiverKind::from_name(n).ok_or_else(|| {
            user_error(
                format!(
                    "--receiver `{n}` is not one of: {}",
                    RECEIVER_NAMES.join(", ")
                ),
                None,
            )
        })?;
        if !receivers.contains(&k) {
            receivers.push(k);
        }
    }
    if receivers.is_empty() {
        return Err(user_error("--receiver: needs at least one receiver", None));
    }
    let symbols = count("--symbols", a.symbols, m.symbols, 1, 100_000_000)?;
    let frames = count("--frames", a.frames, m.frames, 1, 100_000)?;
    let pilots = count("--pilots", a.pilots, m.pilots, 1, 1_000_000)?;
    let nt = count("--nt", a.nt, cfg.nodes.antennas, 1, 1024)?;
    let nu = count("--nu", a.nu, cfg.uav.rx_antennas, 1, 1024)?;
    let ncu = count("--ncu", a.ncu, tower_antennas(cfg), 1, 1024)?;
    if receivers.contains(&ReceiverKind::Zf) && nt > nu.min(ncu) {
        return Err(user_error(
            format!(
                "zero-forcing needs N_t <= N_r at every hop: --nt {nt}, --nu {nu}, --ncu {ncu}"
            ),
            Some("drop zf from --receiver or use fewer streams".into()),
        ));
    }
    if pilots < nt {
        return Err(user_error(
            format!("--pilots {pilots}: needs at least --nt = {nt}"),
            None,
        ));
    }
    let chan_name = a.channel.as_deref().unwrap_or(&m.channel);
    let uplink = channel_model(chan_name, "--channel", m, nt, Array::ula(nu), true)?;
    let fronthaul = channel_model(chan_name, "--channel", m, nu, rx_array(cfg, ncu), true)?;
    let nl_name = a.nonlinearity.as_deref().unwrap_or(&m.nonlinearity);
    let nonlinearity = Nonlinearity::from_name(nl_name).ok_or_else(|| {
        user_error(
            format!("--nonlinearity `{nl_name}` is not one of: third-order, paper-literal"),
            None,
        )
    })?;
    let seed = a.seed.unwrap_or(m.seed as u64);
    let mlp = MlpSpec {
        hidden: m.mlp_hidden.iter().map(|w| *w as usize).collect(),
        epochs: m.mlp_epochs as usize,
        batch: m.mlp_batch as usize,
        learning_rate: m.mlp_learning_rate,
    };
    let loaded = match &a.load_mlp {
        Some(p) => {
            let bytes = std::fs::read(p).map_err(|e| {
                user_error(
                    format!("--load-mlp {}: cannot read: {e}", p.display()),
                    None,
                )
            })?;
            Some(Mlp::from_bytes(&bytes).map_err(|e| {
                user_error(
                    format!("--load-mlp {}: {e}", p.display()),
                    Some("write one with --save-mlp".into()),
                )
            })?)
        }
        None => None,
    };
    let data = symbols.div_ceil(frames);
    let uav_noise = m.uav_noise && !a.no_uav_noise;
    let mut points = Vec::new();
    let mut saved: Option<Mlp> = None;
    ensure_dir(&a.out)?;
    for beta in &betas {
        for snr_db in &snrs {
            let spec = SimSpec {
                relay: RelaySpec {
                    nt,
                    nu,
                    ncu,
                    uplink: uplink.clone(),
                    fronthaul: fronthaul.clone(),
                    nonlinearity,
                    beta: *beta,
                    snr_db: *snr_db,
                    cu_snr_offset_db: m.cu_snr_offset_db,
                    uav_noise,
                    modulation,
                },
                receivers: receivers.clone(),
                frames,
                pilots,
                data,
                mlp: mlp.clone(),
            };
            // Common random numbers: every point draws the same channels, symbols and unit
            // noise (scaled by its SNR), so curves differ by SNR and beta only.
            let r = simulate_point(&spec, seed, loaded.as_ref()).map_err(mimo_err)?;
            if saved.is_none() {
                saved = r.mlp.clone();
            }
            let awgn_closed_form_ser =
                (chan_name == "awgn" && nt == 1 && *beta == 0.0).then(|| {
                    let su2 = spec.relay.uav_noise_var();
                    let sc2 = spec.relay.cu_noise_var();
                    // y = g (x + n_u) + n_c with g^2 (1 + s_u^2) = 1: SNR = 1 / (s_u^2 + s_c^2 (1 + s_u^2)).
                    let snr = 1.0 / (su2 + sc2 * (1.0 + su2));
                    match modulation {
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
                snr_db: *snr_db,
                beta: *beta,
                awgn_closed_form_ser,
                receivers: r.receivers,
                mlp_vs_lmmse,
            });
        }
    }
    // CSV.
    let mut csv = String::from(
        "modulation,snr_db,beta,receiver,symbols,symbol_errors,ser,ser_lo95,ser_hi95,bits,bit_errors,ber,ber_lo95,ber_hi95,evm_percent,sinr_db,rate_bps_hz\n",
    );
    for p in &points {
        for r in &p.receivers {
            csv.push_str(&format!(
                "{},{},{},{},{},{},{:e},{:e},{:e},{},{},{:e},{:e},{:e},{:.4},{:.4},{:.4}\n",
                modulation.name(),
                p.snr_db,
                p.beta,
                r.receiver.name(),
                r.symbols,
                r.symbol_errors,
                r.ser,
                r.ser_ci95[0],
                r.ser_ci95[1],
                r.bits,
                r.bit_errors,
                r.ber,
                r.ber_ci95[0],
                r.ber_ci95[1],
                r.evm_percent,
                r.sinr_db,
                r.rate_bps_hz
            ));
        }
    }
    write_atomic(&a.out.join("ber.csv"), csv.as_bytes())?;
    // Figure: SER against SNR, one curve per receiver and beta.
    let mut series = Vec::new();
    for (bi, beta) in betas.iter().enumerate() {
        for k in &receivers {
            let pts: Vec<&PointOut> = points.iter().filter(|p| p.beta == *beta).collect();
            let get = |f: &dyn Fn(&aru_mimo::ReceiverMetrics) -> f64| -> Vec<f64> {
                pts.iter()
                    .map(|p| {
                        p.receivers
                            .iter()
                            .find(|r| r.receiver == *k)
                            .map(f)
                            .unwrap_or(f64::NAN)
                    })
                    .collect()
            };
            series.push(aru_report::Series {
                name: format!("{}, beta = {beta}", k.name()),
                xs: pts.iter().map(|p| p.snr_db).collect(),
                ys: get(&|r| r.ser),
                band: Some((get(&|r| r.ser_ci95[0]), get(&|r| r.ser_ci95[1]))),
                dashed: bi % 2 == 1,
            });
        }
    }
    let title = format!(
        "SER of the {nt} x {nu} x {ncu} relay, {}, {chan_name}, {nl_name}",
        modulation.name()
    );
    let chart = aru_report::LineChart {
        title: &title,
        x_label: "SNR per receive antenna (dB)",
        y_label: "symbol error rate",
        series,
        hlines: Vec::new(),
        log_y: true,
    };
    match aru_report::line_chart(&chart, 900, 600) {
        Ok(fig) => {
            write_atomic(&a.out.join("ber.png"), &fig.png)?;
            write_atomic(&a.out.join("ber.svg"), fig.svg.as_bytes())?;
        }
        Err(e) => eprintln!("warning: ber.png/ber.svg not drawn: {e}"),
    }
    if let Some(p) = &a.save_mlp {
        match &saved {
            Some(mlp) => write_atomic(p, &mlp.to_bytes())
                .with_context(|| format!("--save-mlp {}", p.display()))?,
            None => {
                return Err(user_error(
                    format!(
                        "--save-mlp {}: no MLP was trained (add mlp to --receiver; --load-mlp skips training)",
                        p.display()
                    ),
                    None,
                ));
            }
        }
    }
    let summary = BerSummary {
        modulation: modulation.name(),
        channel: chan_name.to_string(),
        nonlinearity: nl_name.to_string(),
        nt,
        nu,
        ncu,
        uav_noise,
        cu_snr_offset_db: m.cu_snr_offset_db,
        frames,
        pilots_per_frame: pilots,
        data_per_frame: data,
        seed,
        mlp,
        mlp_loaded_from: a.load_mlp.as_ref().map(|p| p.display().to_string()),
        snr_definition: "per receive antenna: signal power N_t over UAV noise (unit-energy symbols, unit-power channel entries); CU: N_u over CU noise, at SNR + cu_snr_offset_db",
        interval: "95% Wilson score interval over all symbol decisions (given the drawn channels)",
        points,
    };
    write_json(&a.out.join("summary.json"), &summary)?;
    eprintln!(
        "wrote {}/ber.csv, ber.png, ber.svg, summary.json",
        a.out.display()
    );
    Ok(())
}

/// One ergodic MIMO fronthaul rate per sub-region (bit/s/Hz, row-major): the UAV at each
/// sub-region centre at `uav.altitude_m`, associated with the tower of lowest path loss, a
/// `uav.tx_antennas` ULA to the tower's `array_rows x array_cols` URA over the geometric
/// channel of `[mimo]` (`paths`, `rician_k_db`, `large_scale`), `mimo.fronthaul_trials` draws,
/// LoS drawn with the fronthaul A2G `P_LoS`. Sub-region `i` draws from the RNG `(seed, i)`, so
/// the table does not depend on the thread count.
pub fn fronthaul_rate_table(
    cfg: &Config,
    scene: &aru_uav::scene::Scene,
    seed: u64,
) -> Result<Vec<f64>> {
    let m = &cfg.mimo;
    let spec = FronthaulSpec {
        model: *scene.fronthaul_model(),
        tx_power_dbm: cfg.uav.tx_power_dbm,
        noise_dbm: scene.noise_dbm(),
        uav_antennas: cfg.uav.tx_antennas.max(1) as usize,
        tower_rows: cfg.towers.array_rows.max(1) as usize,
        tower_cols: cfg.towers.array_cols.max(1) as usize,
        paths: m.paths.max(1) as usize,
        k_factor_db: m.rician_k_db,
        trials: m.fronthaul_trials.max(1) as usize,
        large_scale: if m.large_scale == "mean" {
            LargeScale::Mean
        } else {
            LargeScale::Conditional
        },
    };
    let layout = &scene.layout;
    let h = cfg.uav.altitude_m;
    (0..layout.subregions())
        .into_par_iter()
        .map(|i| {
            let c = layout.subregion_centre(i);
            let uav = [c[0], c[1], h];
            let (tower, _) = scene.fronthaul(uav);
            let mut rng = chunk_rng(seed, i as u64);
            fronthaul_ergodic_bps_hz(&spec, uav, layout.towers_m[tower], &mut rng)
                .map(|e| e.mean)
                .map_err(mimo_err)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fronthaul_table_has_one_finite_rate_per_subregion_and_falls_with_distance() {
        let mut cfg = Config::default_config().unwrap();
        cfg.mimo.fronthaul_trials = 300;
        let scene = crate::runner::build_scene(&cfg).unwrap();
        let a = fronthaul_rate_table(&cfg, &scene, 1).unwrap();
        eprintln!("fronthaul rates (bit/s/Hz, row-major): {a:.2?}");
        assert_eq!(a.len(), scene.layout.subregions());
        assert!(a.iter().all(|r| r.is_finite() && *r > 0.0), "{a:?}");
        // The tower is at (0, 400): the sub-region next to it beats the far corner (400, 0).
        let near = scene.layout.subregion_at(40.0, 360.0);
        let far = scene.layout.subregion_at(360.0, 40.0);
        assert!(a[near] > a[far], "{} {}", a[near], a[far]);
        // Seeded and reproducible.
        assert_eq!(a, fronthaul_rate_table(&cfg, &scene, 1).unwrap());
    }
}
