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
use aru_experiment::link::{BerParams, BerSummary, CapacityParams, Drive, PointOut, ber, capacity};
use aru_front::files::{flag, flag_list, flag_names};
use aru_mimo::{Mlp, ReceiverKind, ReceiverMetrics};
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
    {
        let sp = valid.spec();
        let dim = |x: Option<i64>, d: usize| x.map_or(d as u64, |v| v.max(0) as u64);
        crate::limits::enforce(
            "aru link ber",
            &aru_experiment::limits::link_ber(
                &valid,
                dim(a.nt, sp.nodes.antennas),
                dim(a.nu, sp.uav.rx_antennas),
                dim(a.ncu, sp.towers.array_rows * sp.towers.array_cols),
            ),
            "use fewer --symbols",
        )?;
    }
    // A flag the amplifier form does not use would change nothing: refuse it.
    let nl = valid.spec().mimo.nonlinearity;
    let drive = Drive::of(nl);
    for (given, name, wanted, use_instead) in [
        (a.beta.is_some(), "--beta", Drive::Beta, "--backoff-db"),
        (
            a.backoff_db.is_some() || a.rapp_smoothness.is_some(),
            if a.backoff_db.is_some() {
                "--backoff-db"
            } else {
                "--rapp-smoothness"
            },
            Drive::InputBackoff,
            "--beta",
        ),
    ] {
        if given && drive != wanted {
            return Err(user_error(
                format!(
                    "{name}: mimo.nonlinearity = \"{}\" does not use it (rapp uses --backoff-db and --rapp-smoothness; third-order and paper-literal use --beta; none uses neither)",
                    nl.name()
                ),
                Some(match drive {
                    Drive::Linear => format!("drop {name}, or choose --nonlinearity"),
                    _ => format!("use {use_instead}, or choose --nonlinearity"),
                }),
            ));
        }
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
    let sp = crate::cmd::train::spinner(&format!(
        "simulating {} frames x {} symbols at {} SNR point(s)",
        valid.spec().mimo.frames,
        valid.spec().mimo.symbols,
        valid.spec().mimo.snr_db.len()
    ));
    let r = ber(
        &valid,
        BerParams {
            nt: a.nt,
            nu: a.nu,
            ncu: a.ncu,
            mlp,
            receivers: None,
        },
    );
    sp.finish_and_clear();
    let mut r = r?;
    r.summary.mlp_loaded_from = a.load_mlp.as_ref().map(|p| p.display().to_string());
    let s = &r.summary;
    write_atomic(&set.path("ber.csv"), aru_front::tables::ber(s).as_bytes())?;
    write_atomic(
        &set.path("streams.csv"),
        aru_front::tables::streams(s).as_bytes(),
    )?;
    let mut drawn = Vec::new();
    for (name, chart) in [
        ("ber", ser_chart(s, &r.receivers)),
        ("rates", rate_chart(s, &r.receivers)),
    ] {
        let (title, series, hlines, log_y, y_label) = chart;
        let chart = aru_report::LineChart {
            title: &title,
            x_label: "SNR per receive antenna (dB)",
            y_label,
            series,
            hlines,
            log_y,
        };
        match aru_report::line_chart(&chart, 900, 600) {
            Ok(fig) => {
                write_atomic(&set.path(&format!("{name}.png")), &fig.png)?;
                write_atomic(&set.path(&format!("{name}.svg")), fig.svg.as_bytes())?;
                drawn.push(format!("{name}.png, {name}.svg"));
            }
            // E.g. no positive SER to draw on a log axis (no errors at all).
            Err(e) => eprintln!("warning: {name}.png/{name}.svg not drawn: {e}"),
        }
    }
    write_json(&set.path("summary.json"), &r.summary)?;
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
    let s = &r.summary;
    if let Some(note) = s.amplifier_note {
        eprintln!("note: {note}");
    }
    let exceptions: usize = s.points.iter().map(|p| p.order_exceptions.len()).sum();
    if exceptions > 0 {
        eprintln!(
            "note: {exceptions} pair(s) of receivers whose unbiased SINR orders them against their SER, each with its reason: summary.json, points[].order_exceptions"
        );
    }
    let error_free = s
        .points
        .iter()
        .flat_map(|p| &p.receivers)
        .filter(|x| x.symbol_errors == 0)
        .count();
    if error_free > 0 {
        eprintln!(
            "note: {error_free} receiver point(s) had no symbol error: a zero SER has no place on the log axis of ber.png, so those curves stop short; their 95% upper bounds are in ber.csv (ser_hi95)"
        );
    }
    for f in &s.mlp_findings {
        eprintln!("{f}");
    }
    drawn.insert(0, "ber.csv, streams.csv".into());
    drawn.push("summary.json".into());
    eprintln!("wrote {}/{}", a.out.display(), drawn.join(", "));
    Ok(())
}

/// `ber.csv`: one row per point and receiver. The first 18 columns are those of earlier
/// versions (beta empty where the amplifier form does not use it); new columns come last.
/// A point's drive as a legend suffix: `, back-off 3 dB`, `, beta = -0.1` or nothing.
fn drive_label(p: &PointOut) -> String {
    match (p.beta, p.input_backoff_db) {
        (_, Some(b)) => format!(", back-off {b} dB"),
        (Some(b), _) => format!(", beta = {b}"),
        _ => String::new(),
    }
}

/// The points of each drive value, in order (all SNRs of one back-off or beta together).
fn by_drive(s: &BerSummary) -> Vec<Vec<&PointOut>> {
    let mut groups: Vec<Vec<&PointOut>> = Vec::new();
    for p in &s.points {
        match groups.last_mut() {
            Some(g) if g[0].beta == p.beta && g[0].input_backoff_db == p.input_backoff_db => {
                g.push(p)
            }
            _ => groups.push(vec![p]),
        }
    }
    groups
}

/// One receiver's value at each point of a group (NaN where it did not run).
fn values(pts: &[&PointOut], k: ReceiverKind, f: &dyn Fn(&ReceiverMetrics) -> f64) -> Vec<f64> {
    pts.iter()
        .map(|p| {
            p.receivers
                .iter()
                .find(|x| x.receiver == k)
                .map(f)
                .unwrap_or(f64::NAN)
        })
        .collect()
}

/// The amplifier in a figure title: `rapp p = 2`, `third-order (held at its peak)`,
/// `paper-literal (constant offset, see summary.json)`, `linear`.
fn amplifier_title(s: &BerSummary) -> String {
    match (s.nonlinearity.as_str(), s.rapp_smoothness) {
        ("rapp", Some(p)) => format!("rapp p = {p}"),
        ("third-order", _) => "third-order (held at its peak)".into(),
        ("paper-literal", _) => "paper-literal (a constant offset: see the note)".into(),
        (other, _) => other.to_string(),
    }
}

type Chart = (
    String,
    Vec<aru_report::Series>,
    Vec<(f64, String)>,
    bool,
    &'static str,
);

/// SER against SNR, one curve per receiver and drive value, with the Wilson bands.
fn ser_chart(s: &BerSummary, receivers: &[ReceiverKind]) -> Chart {
    let mut series = Vec::new();
    for (gi, pts) in by_drive(s).iter().enumerate() {
        for k in receivers {
            series.push(aru_report::Series {
                name: format!("{}{}", k.name(), drive_label(pts[0])),
                xs: pts.iter().map(|p| p.snr_db).collect(),
                ys: values(pts, *k, &|x| x.ser),
                band: Some((
                    values(pts, *k, &|x| x.ser_ci95[0]),
                    values(pts, *k, &|x| x.ser_ci95[1]),
                )),
                dashed: gi % 2 == 1,
            });
        }
    }
    let title = format!(
        "SER of the {} x {} x {} relay, {}, {}, {}",
        s.nt,
        s.nu,
        s.ncu,
        s.modulation,
        s.channel,
        amplifier_title(s)
    );
    (title, series, Vec::new(), true, "symbol error rate")
}

/// The constellation-limited rate (solid) and the Gaussian-input rate log2(1 + SINR) (dashed)
/// against SNR, summed over streams, with the ceiling `N_t log2 M` drawn.
fn rate_chart(s: &BerSummary, receivers: &[ReceiverKind]) -> Chart {
    let mut series = Vec::new();
    for pts in by_drive(s) {
        for k in receivers {
            let xs: Vec<f64> = pts.iter().map(|p| p.snr_db).collect();
            let d = drive_label(pts[0]);
            series.push(aru_report::Series {
                name: format!("{}{d}, constellation", k.name()),
                xs: xs.clone(),
                ys: values(&pts, *k, &|x| x.rate_constellation_bps_hz),
                band: None,
                dashed: false,
            });
            series.push(aru_report::Series {
                name: format!("{}{d}, Gaussian input", k.name()),
                xs,
                ys: values(&pts, *k, &|x| x.rate_gaussian_bps_hz),
                band: None,
                dashed: true,
            });
        }
    }
    let title = format!(
        "Rates of the {} x {} x {} relay, {}, {}",
        s.nt,
        s.nu,
        s.ncu,
        s.modulation,
        amplifier_title(s)
    );
    let ceiling = vec![(
        s.rate_ceiling_bps_hz,
        format!(
            "N_t log2 M = {} bit/s/Hz ({} carries no more)",
            s.rate_ceiling_bps_hz, s.modulation
        ),
    )];
    (
        title,
        series,
        ceiling,
        false,
        "rate, sum over streams (bit/s/Hz)",
    )
}
