//! `aru pathloss`: one A2G path-loss evaluation, printed as JSON.

use crate::error::user_error;
use crate::output::print_json;
use crate::parse;
use anyhow::Result;
use aru_config::Builder;
use aru_experiment::pathloss::access_pathloss;
use aru_front::files::flag;

/// Arguments of `aru pathloss`.
#[derive(Debug, clap::Args)]
pub struct PathlossArgs {
    /// UAV position X,Y,H in metres.
    #[arg(long, value_name = "X,Y,H", value_parser = parse::triple, allow_hyphen_values = true)]
    pub uav: [f64; 3],
    /// Ground point X,Y,Z in metres.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse::triple, allow_hyphen_values = true)]
    pub ground: [f64; 3],
    /// Environment preset (table-i, suburban, urban, dense-urban, highrise-urban, custom);
    /// sets radio.access_environment.
    #[arg(long, value_name = "PRESET")]
    pub env: Option<String>,
    /// Carrier frequency in Hz; sets radio.fc_hz.
    #[arg(long = "fc-hz", value_name = "F", value_parser = parse::finite, allow_hyphen_values = true)]
    pub fc_hz: Option<f64>,
    /// Use the paper-literal LoS probability 1/(1 + a exp(-b theta - a)) (radio.los_model).
    #[arg(long)]
    pub literal: bool,
}

/// Runs `aru pathloss`.
pub fn run(args: &PathlossArgs, mut base: Builder) -> Result<()> {
    flag(
        &mut base,
        "--env",
        "radio.access_environment",
        args.env.clone(),
    );
    flag(&mut base, "--fc-hz", "radio.fc_hz", args.fc_hz);
    if args.literal {
        flag(
            &mut base,
            "--literal",
            "radio.los_model",
            Some("paper-literal"),
        );
    }
    let valid = base.build()?;
    /// Coordinates beyond 1,000 km are no air-to-ground link (and overflow the squares).
    const MAX_COORD_M: f64 = 1e6;
    for (name, p) in [("--uav", args.uav), ("--ground", args.ground)] {
        if let Some(c) = p.iter().find(|c| c.abs() > MAX_COORD_M) {
            return Err(user_error(
                format!(
                    "{name} coordinate {} m is out of range; allowed -1e6 to 1e6 m",
                    aru_front::files::readable(*c)
                ),
                None,
            ));
        }
    }
    if args.uav[2] <= args.ground[2] {
        return Err(user_error(
            format!(
                "--uav height {} m must be above the --ground height {} m",
                args.uav[2], args.ground[2]
            ),
            None,
        ));
    }
    print_json(&access_pathloss(&valid, args.uav, args.ground)?)
}
