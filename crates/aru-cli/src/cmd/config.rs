//! `aru config`: print the embedded defaults, or the configuration as loaded.

use anyhow::{Context, Result};
use aru_config::{Builder, DEFAULT_TOML};
use std::io::Write;

/// Arguments of `aru config`.
#[derive(Debug, clap::Args)]
pub struct ConfigArgs {
    #[command(subcommand)]
    pub action: ConfigAction,
}

/// What `aru config` does.
#[derive(Debug, clap::Subcommand)]
pub enum ConfigAction {
    /// Print the embedded default configuration (commented TOML; loads back unchanged).
    Default,
    /// Print the configuration after --config and --set, as TOML (the run configuration, then
    /// the sections outside it, such as [reproduce]).
    Show,
}

/// Runs `aru config`.
pub fn run(args: &ConfigArgs, base: Builder) -> Result<()> {
    let text = match args.action {
        ConfigAction::Default => DEFAULT_TOML.to_string(),
        ConfigAction::Show => base.build()?.to_toml() + &base.outside_run_toml(),
    };
    std::io::stdout()
        .lock()
        .write_all(text.as_bytes())
        .context("cannot write to stdout")
}
