//! `aru config`: print the embedded defaults, or the configuration as loaded.

use anyhow::{Context, Result};
use aru_experiment::{Builder, DEFAULT_TOML};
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
    /// Print the configuration after --config and --set, as TOML.
    Show,
}

/// Runs `aru config`.
pub fn run(args: &ConfigArgs, base: Builder) -> Result<()> {
    let text = match args.action {
        ConfigAction::Default => DEFAULT_TOML.to_string(),
        ConfigAction::Show => base.build()?.to_toml(),
    };
    std::io::stdout()
        .lock()
        .write_all(text.as_bytes())
        .context("cannot write to stdout")
}
