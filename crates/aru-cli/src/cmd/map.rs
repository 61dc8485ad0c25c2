//! `aru map`: a link metric or the objective over the area at one altitude, with a search for
//! a non-convexity witness (docs/model.md §4). Writes `map.csv`, `map.png`, `map.svg`,
//! `summary.json`.

use crate::output::{OutputSet, write_atomic, write_json};
use crate::parse;
use anyhow::Result;
use aru_config::Builder;
use aru_experiment::map::compute_map;
use aru_front::files::flag;
use aru_study::figures::map_figure;
use std::path::PathBuf;

/// Arguments of `aru map`.
#[derive(Debug, clap::Args)]
pub struct MapArgs {
    /// Metric: access-pl, fronthaul-pl (dB), sinr (dB), fronthaul-rate, e2e-rate, objective
    /// (bit/s/Hz); sets map.metric. With --set radio.fronthaul_model=mimo-ergodic the
    /// fronthaul rate is the ergodic MIMO rate at the UAV's position and altitude.
    #[arg(long, value_name = "METRIC")]
    pub metric: Option<String>,
    /// UAV altitude in metres; sets uav.altitude_m.
    #[arg(long = "altitude-m", value_name = "H", value_parser = parse::finite, allow_hyphen_values = true)]
    pub altitude_m: Option<f64>,
    /// Grid spacing in metres; sets map.resolution_m.
    #[arg(long = "resolution-m", value_name = "R", value_parser = parse::finite, allow_hyphen_values = true)]
    pub resolution_m: Option<f64>,
    /// Output directory: absent, empty or an earlier aru output; its files are replaced
    /// together when the map is done.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Replace --out even if it is not an aru output (everything in it is removed).
    #[arg(long)]
    pub force: bool,
}

/// Runs `aru map`.
pub fn run(args: &MapArgs, mut base: Builder) -> Result<()> {
    flag(&mut base, "--metric", "map.metric", args.metric.clone());
    flag(&mut base, "--altitude-m", "uav.altitude_m", args.altitude_m);
    flag(
        &mut base,
        "--resolution-m",
        "map.resolution_m",
        args.resolution_m,
    );
    let valid = base.build()?;
    crate::limits::enforce(
        "aru map",
        &aru_experiment::limits::map(&valid),
        "use a coarser --resolution-m",
    )?;
    let set = OutputSet::begin(&args.out, "--out", "map", args.force)?;
    let m = {
        let sp = crate::cmd::train::spinner("computing the map");
        let m = compute_map(&valid)?;
        sp.finish_and_clear();
        m
    };
    let s = &m.sampled;

    write_atomic(&set.path("map.csv"), aru_front::tables::map(s).as_bytes())?;

    let fig = map_figure(&m, &valid)?;
    write_atomic(&set.path("map.png"), &fig.png)?;
    write_atomic(&set.path("map.svg"), fig.svg.as_bytes())?;
    write_json(&set.path("summary.json"), &m.summary)?;
    set.commit()
}
