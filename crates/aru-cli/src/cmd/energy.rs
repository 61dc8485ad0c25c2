//! `aru energy`: the rotary-wing propulsion power model (docs/model.md §9).

use crate::output::print_json;
use anyhow::Result;
use aru_config::Builder;
use aru_experiment::energy::energy_report;

/// Arguments of `aru energy`.
#[derive(Debug, clap::Args)]
pub struct EnergyArgs {
    /// Horizontal speed in m/s, in [0, energy.u_tip_mps]; default: uav.speed_mps.
    #[arg(long = "speed-mps", value_name = "V", allow_hyphen_values = true)]
    pub speed_mps: Option<f64>,
}

/// Runs `aru energy`.
pub fn run(args: &EnergyArgs, base: Builder) -> Result<()> {
    let valid = base.build()?;
    let flag = match args.speed_mps {
        Some(v) => format!("--speed-mps {v}"),
        None => "uav.speed_mps".into(),
    };
    print_json(&energy_report(&valid, args.speed_mps, &flag)?)
}
