//! `aru link`: the MIMO relay link (docs/model.md §5).
//!
//! * `aru link capacity`: ergodic and outage capacity by Monte Carlo (JSON on stdout);
//! * `aru link ber`: SER/BER/EVM, unbiased SINR and rates of each receiver against SNR and the
//!   amplifier's drive (Rapp back-off, or beta), written to `DIR/ber.csv` (per receiver),
//!   `DIR/streams.csv` (per stream), `DIR/ber.png|svg` (SER), `DIR/rates.png|svg` (rates with
//!   the `N_t log2 M` ceiling) and `DIR/summary.json` (everything, with the SINR/SER order
//!   exceptions, the amplifier's note and the MLP-vs-LMMSE findings paired over frames).

use crate::error::user_error;
use crate::output::{OutputSet, print_json, write_atomic, write_json};
use anyhow::{Context, Result};
use aru_config::Builder;
use aru_experiment::link::{
    BerParams, CapacityParams, DriveGiven, ber, ber_memory, ber_notes, capacity, unused_drive,
};
use aru_front::files::{flag, flag_list, flag_names};
use aru_mimo::Mlp;
use aru_study::link_figures::ber_figures;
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
    /// Error rates, SINR and rates of the ZF, LMMSE and MLP receivers against SNR and the
    /// amplifier's back-off (rapp) or beta (third-order, paper-literal).
    Ber(Box<BerArgs>),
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
    /// Nonlinearity coefficients, comma-separated, for --nonlinearity third-order or
    /// paper-literal; sets mimo.beta.
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    pub beta: Option<String>,
    /// Input back-offs of the Rapp amplifier in dB, comma-separated, each in [-30, 40]
    /// (A_sat^2 = mean input power x 10^(back-off/10)); sets mimo.input_backoff_db.
    #[arg(long = "backoff-db", value_name = "LIST", allow_hyphen_values = true)]
    pub backoff_db: Option<String>,
    /// Smoothness p of the Rapp amplifier, in [0.1, 100]; sets mimo.rapp_smoothness.
    #[arg(long = "rapp-smoothness", value_name = "P", allow_hyphen_values = true)]
    pub rapp_smoothness: Option<f64>,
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
    /// UAV amplifier: rapp (the default: saturating, never folds over), third-order (held at
    /// its peak), paper-literal (the paper's constant offset) or none; sets mimo.nonlinearity.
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
    /// Output directory: absent, empty or an earlier aru output; its files are replaced
    /// together when the simulation is done.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Replace --out even if it is not an aru output (everything in it is removed).
    #[arg(long)]
    pub force: bool,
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
    crate::limits::enforce(
        "aru link capacity",
        &aru_experiment::limits::link_capacity(&valid),
        "use fewer --trials or SNR points",
    )?;
    let sp = crate::cmd::train::spinner(&format!(
        "{} channel draws at {} SNR point(s)",
        valid.spec().mimo.trials,
        valid.spec().mimo.snr_db.len()
    ));
    let out = capacity(
        &valid,
        &CapacityParams {
            nt: a.nt,
            nr: a.nr,
            water_filling: a.water_filling,
        },
    );
    sp.finish_and_clear();
    print_json(&out?)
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
    flag_list(
        &mut b,
        "--backoff-db",
        "mimo.input_backoff_db",
        a.backoff_db.as_deref(),
    )?;
    flag(
        &mut b,
        "--rapp-smoothness",
        "mimo.rapp_smoothness",
        a.rapp_smoothness,
    );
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
    let mut params = BerParams {
        nt: a.nt,
        nu: a.nu,
        ncu: a.ncu,
        mlp: None,
        receivers: None,
    };
    crate::limits::enforce(
        "aru link ber",
        &ber_memory(&valid, &params),
        "use fewer --symbols",
    )?;
    // A flag the amplifier form does not use would change nothing: refuse it.
    let given = DriveGiven {
        beta: a.beta.is_some(),
        backoff_db: a.backoff_db.is_some(),
        rapp_smoothness: a.rapp_smoothness.is_some(),
    };
    if let Some(u) = unused_drive(valid.spec().mimo.nonlinearity, given) {
        return Err(user_error(
            format!("{}: {}", u.flag, u.message),
            Some(u.hint),
        ));
    }
    // --save-mlp is checked before any work: an MLP must be trained, and FILE writable.
    let save_mlp = match &a.save_mlp {
        Some(p) => {
            if a.load_mlp.is_some()
                || !valid
                    .spec()
                    .mimo
                    .receivers
                    .contains(&aru_mimo::ReceiverKind::Mlp)
            {
                return Err(user_error(
                    format!(
                        "--save-mlp {}: no MLP would be trained (add mlp to --receiver; --load-mlp skips training)",
                        p.display()
                    ),
                    None,
                ));
            }
            let parent = match p.parent() {
                Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
                _ => PathBuf::from("."),
            };
            let tmp = tempfile::Builder::new()
                .prefix(".aru-tmp-")
                .tempfile_in(&parent)
                .map_err(|e| {
                    user_error(
                        format!(
                            "--save-mlp {}: cannot write in {}: {e}",
                            p.display(),
                            parent.display()
                        ),
                        Some("choose a file in a directory you can write to".into()),
                    )
                })?;
            Some((p, tmp))
        }
        None => None,
    };
    let set = OutputSet::begin(&a.out, "--out", "link ber", a.force)?;
    params.mlp = match &a.load_mlp {
        Some(p) => {
            let bytes = aru_front::files::read_bounded(
                p,
                aru_front::files::Limits::DEFAULT.model_bytes,
                "--load-mlp",
            )?;
            Some(Mlp::from_bytes(&bytes).map_err(|e| {
                user_error(
                    format!("--load-mlp {}: {e}", p.display()),
                    Some("write one with --save-mlp".into()),
                )
            })?)
        }
        None => None,
    };
    let sp = crate::cmd::train::spinner(&format!(
        "simulating {} frames x {} symbols at {} SNR point(s)",
        valid.spec().mimo.frames,
        valid.spec().mimo.symbols,
        valid.spec().mimo.snr_db.len()
    ));
    let r = ber(&valid, params);
    sp.finish_and_clear();
    let mut r = r?;
    r.summary.mlp_loaded_from = a.load_mlp.as_ref().map(|p| p.display().to_string());
    let s = &r.summary;
    let figures = ber_figures(s, &r.receivers);
    write_atomic(&set.path("ber.csv"), aru_front::tables::ber(s).as_bytes())?;
    write_atomic(
        &set.path("streams.csv"),
        aru_front::tables::streams(s).as_bytes(),
    )?;
    for (stem, fig) in &figures.drawn {
        write_atomic(&set.path(&format!("{stem}.png")), &fig.png)?;
        write_atomic(&set.path(&format!("{stem}.svg")), fig.svg.as_bytes())?;
    }
    for w in &figures.warnings {
        eprintln!("warning: {w}");
    }
    write_json(&set.path("summary.json"), s)?;
    if let Some((p, mut tmp)) = save_mlp {
        let Some(mlp) = &r.trained_mlp else {
            return Err(user_error(
                format!("--save-mlp {}: no MLP was trained", p.display()),
                None,
            ));
        };
        use std::io::Write as _;
        tmp.write_all(&mlp.to_bytes())
            .and_then(|_| tmp.flush())
            .with_context(|| format!("--save-mlp {}", p.display()))?;
        tmp.persist(p)
            .map_err(|e| e.error)
            .with_context(|| format!("--save-mlp {}", p.display()))?;
    }
    set.commit()?;
    for note in ber_notes(s) {
        eprintln!("note: {note}");
    }
    for f in &s.mlp_findings {
        eprintln!("{f}");
    }
    let mut wrote = vec!["ber.csv".to_string(), "streams.csv".into()];
    wrote.extend(figures.files());
    wrote.push("summary.json".into());
    eprintln!("wrote {}/{}", a.out.display(), wrote.join(", "));
    Ok(())
}
