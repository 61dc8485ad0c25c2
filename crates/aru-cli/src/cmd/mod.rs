//! One module per subcommand. Each exposes an `Args` struct (clap) and a `run` function.

pub mod config;
pub mod energy;
pub mod eval;
pub mod link;
pub mod map;
pub mod mdp;
pub mod multi;
pub mod pathloss;
pub mod reproduce;
pub mod scenario;
pub mod sweep;
pub mod sweep_report;
pub mod train;
