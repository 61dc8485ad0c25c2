//! `aru link`: the MIMO relay link (docs/model.md §5).
//!
//! * `aru link capacity`: ergodic and outage capacity by Monte Carlo (JSON on stdout);
//! * `aru link ber`: SER/BER/EVM/rate of each receiver against SNR and beta, written to
//!   `DIR/ber.csv`, `DIR/ber.png|svg` and `DIR/summary.json`.

use crate::config::{flag, flag_list, flag_names};
use crate::error::user_error;
use crate::output::{ensure_dir, print_json, write_atomic, write_json};
use anyhow::{Context, Result};
use aru_experiment::Builder;
use aru_experiment::link::{BerParams, CapacityParams, ber, capacity};
use aru_mimo::Mlp;
use clap::Subcommand;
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
    /// SNRs in dB, comma-separated: total transmit power over noise per receive antenna;
    /// sets mimo.snr_db.
    #[arg(long = "snr-db", value_name = "LIST", allow_hyphen_values = true)]
    pub snr_db: Option<String>,
    /// rayleigh | geometric; sets mimo.channel. Geometric: ULA at the transmitter; at the
    /// receiver the tower URA when --nr equals its size, else a ULA.
    #[arg(long)]
    pub channel: Option<String>,
    /// Channel draws; sets mimo.trials.
    #[arg(long, allow_hyphen_values = true)]
    pub trials: Option<i64>,
    /// Outage probability in (0, 1) for the outage capacity; sets mimo.outage.
    #[arg(long, allow_hyphen_values = true)]
    pub outage: Option<f64>,
    /// Water-filling instead of equal power.
    #[arg(long)]
    pub water_filling: bool,
    /// Seed; sets mimo.seed.
    #[arg(long, allow_hyphen_values = true)]
    pub seed: Option<i64>,
}

/// `aru link ber`.
#[derive(Debug, clap::Args)]
pub struct BerArgs {
    /// qpsk | 16qam; sets mimo.modulation.
    #[arg(long)]
    pub modulation: Option<String>,
    /// SNRs in dB per receive antenna at the UAV (and the CU, plus mimo.cu_snr_offset_db);
    /// sets mimo.snr_db.
    #[arg(long = "snr-db", value_name = "LIST", allow_hyphen_values = true)]
    pub snr_db: Option<String>,
    /// Nonlinearity coefficients, comma-separated; sets mimo.beta.
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    pub beta: Option<String>,
    /// Receivers, comma-separated: zf, lmmse, lmmse-pilot, mlp; sets mimo.receivers.
    #[arg(long, value_name = "LIST")]
    pub receiver: Option<String>,
    /// Data symbol vectors per point; sets mimo.symbols.
    #[arg(long, allow_hyphen_values = true)]
    pub symbols: Option<i64>,
    /// Block-fading frames per point; sets mimo.frames.
    #[arg(long, allow_hyphen_values = true)]
    pub frames: Option<i64>,
    /// Pilot symbol vectors per frame; sets mimo.pilots.
    #[arg(long, allow_hyphen_values = true)]
    pub pilots: Option<i64>,
    /// rayleigh | geometric | awgn; sets mimo.channel (awgn needs --nt = --nu = --ncu).
    #[arg(long)]
    pub channel: Option<String>,
    /// rapp | third-order | paper-literal | none; sets mimo.nonlinearity.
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
    /// No noise at the UAV receiver (the paper's eq. 6: noise at the CU only); sets
    /// mimo.uav_noise = false.
    #[arg(long)]
    pub no_uav_noise: bool,
    /// Seed; sets mimo.seed.
    #[arg(long, allow_hyphen_values = true)]
    pub seed: Option<i64>,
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
pub fn run(args: &LinkArgs, base: Builder) -> Result<()> {
    match &args.command {
        LinkCommand::Capacity(a) => run_capacity(a, base),
        LinkCommand::Ber(a) => run_ber(a, base),
    }
}

fn run_capacity(a: &CapacityArgs, mut b: Builder) -> Result<()> {
    flag_list(&mut b, "--snr-db", "mimo.snr_db", a.snr_db.as_deref())?;
    flag(&mut b, "--channel", "mimo.channel", a.channel.clone());
    flag(&mut b, "--trials", "mimo.trials", a.trials);
    flag(&mut b, "--outage", "mimo.outage", a.outage);
    flag(&mut b, "--seed", "mimo.seed", a.seed);
    let valid = b.build()?;
    let out = capacity(
        &valid,
        &CapacityParams {
            nt: a.nt,
            nr: a.nr,
            water_filling: a.water_filling,
        },
    )?;
    print_json(&out)
}

fn run_ber(a: &BerArgs, mut b: Builder) -> Result<()> {
    flag(
        &mut b,
        "--modulation",
        "mimo.modulation",
        a.modulation.clone(),
    );
    flag_list(&mut b, "--snr-db", "mimo.snr_db", a.snr_db.as_deref())?;
    flag_list(&mut b, "--beta", "mimo.beta", a.beta.as_deref())?;
    flag_names(
        &mut b,
        "--receiver",
        "mimo.receivers",
        a.receiver.as_deref(),
    );
    flag(&mut b, "--symbols", "mimo.symbols", a.symbols);
    flag(&mut b, "--frames", "mimo.frames", a.frames);
    flag(&mut b, "--pilots", "mimo.pilots", a.pilots);
    flag(&mut b, "--channel", "mimo.channel", a.channel.clone());
    flag(
        &mut b,
        "--nonlinearity",
        "mimo.nonlinearity",
        a.nonlinearity.clone(),
    );
    if a.no_uav_noise {
        flag(&mut b, "--no-uav-noise", "mimo.uav_noise", Some(false));
    }
    flag(&mut b, "--seed", "mimo.seed", a.seed);
    let valid = b.build()?;
    let mlp = match &a.load_mlp {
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
    ensure_dir(&a.out)?;
    let mut r = ber(
        &valid,
        BerParams {
            nt: a.nt,
            nu: a.nu,
            ncu: a.ncu,
            mlp,
        },
    )?;
    r.summary.mlp_loaded_from = a.load_mlp.as_ref().map(|p| p.display().to_string());
    let s = &r.summary;
    // CSV.
    let mut csv = String::from(
        "modulation,snr_db,beta,receiver,symbols,symbol_errors,ser,ser_lo95,ser_hi95,bits,bit_errors,ber,ber_lo95,ber_hi95,evm_percent,sinr_unbiased_db,rate_gaussian_bps_hz,rate_constellation_bps_hz\n",
    );
    for p in &s.points {
        for x in &p.receivers {
            csv.push_str(&format!(
                "{},{},{},{},{},{},{:e},{:e},{:e},{},{},{:e},{:e},{:e},{:.4},{:.4},{:.4},{:.4}\n",
                s.modulation,
                p.snr_db,
                p.beta,
                x.receiver.name(),
                x.symbols,
                x.symbol_errors,
                x.ser,
                x.ser_ci95[0],
                x.ser_ci95[1],
                x.bits,
                x.bit_errors,
                x.ber,
                x.ber_ci95[0],
                x.ber_ci95[1],
                x.evm_percent,
                x.sinr_unbiased_db,
                x.rate_gaussian_bps_hz,
                x.rate_constellation_bps_hz
            ));
        }
    }
    write_atomic(&a.out.join("ber.csv"), csv.as_bytes())?;
    // Figure: SER against SNR, one curve per receiver and beta.
    let betas = &valid.spec().mimo.beta;
    let mut series = Vec::new();
    for (bi, beta) in betas.iter().enumerate() {
        for k in &r.receivers {
            let pts: Vec<_> = s.points.iter().filter(|p| p.beta == *beta).collect();
            let get = |f: &dyn Fn(&aru_mimo::ReceiverMetrics) -> f64| -> Vec<f64> {
                pts.iter()
                    .map(|p| {
                        p.receivers
                            .iter()
                            .find(|x| x.receiver == *k)
                            .map(f)
                            .unwrap_or(f64::NAN)
                    })
                    .collect()
            };
            series.push(aru_report::Series {
                name: format!("{}, beta = {beta}", k.name()),
                xs: pts.iter().map(|p| p.snr_db).collect(),
                ys: get(&|x| x.ser),
                band: Some((get(&|x| x.ser_ci95[0]), get(&|x| x.ser_ci95[1]))),
                dashed: bi % 2 == 1,
            });
        }
    }
    let title = format!(
        "SER of the {} x {} x {} relay, {}, {}, {}",
        s.nt, s.nu, s.ncu, s.modulation, s.channel, s.nonlinearity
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
        match &r.trained_mlp {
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
    write_json(&a.out.join("summary.json"), &r.summary)?;
    eprintln!(
        "wrote {}/ber.csv, ber.png, ber.svg, summary.json",
        a.out.display()
    );
    Ok(())
}
