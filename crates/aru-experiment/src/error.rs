//! The library's errors. Each variant keeps its cause as a `#[source]`, so a caller printing
//! the chain shows what failed and why; [`ExperimentError::hint`] gives a fix where one is
//! known.

use aru_config::ConfigError;
use aru_mimo::MimoError;
use aru_rl::{DpError, LearnError, MdpError};
use aru_uav::cells::ScenarioError;

/// An experiment that cannot be set up or run.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// The configuration was refused (every problem listed).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A parameter of a command (not a configuration key) is out of range.
    #[error("{name} {message}")]
    Param {
        /// The parameter, as the caller names it (e.g. `--nt`).
        name: String,
        /// What is wrong, with the allowed range.
        message: String,
        /// A fix, where known.
        hint: Option<String>,
    },
    /// A scenario could not be built from a checked configuration (what the scene decides).
    #[error("the {scenario} scenario cannot be built")]
    Scenario {
        /// `grid` or `updown`.
        scenario: &'static str,
        /// Why.
        #[source]
        source: ScenarioError,
    },
    /// The scenario's known model is not a valid MDP.
    #[error("the scenario's known model is not a valid MDP")]
    Model(#[source] MdpError),
    /// Dynamic programming failed.
    #[error("dynamic programming on the known model failed")]
    Dp(#[source] DpError),
    /// A learner refused its parameters.
    #[error("the learner refused its parameters")]
    Learn(#[source] LearnError),
    /// The MIMO link refused its parameters.
    #[error("the MIMO link")]
    Mimo(#[source] MimoError),
    /// The MIMO fronthaul rates could not be precomputed.
    #[error(
        "cannot precompute the MIMO fronthaul rates (radio.fronthaul_model = \"mimo-ergodic\")"
    )]
    Fronthaul(#[source] MimoError),
    /// A saved policy that cannot be used.
    #[error("{0}")]
    Policy(String),

    /// A sweep specification refused.
    #[error(transparent)]
    Spec(#[from] crate::sweep::SpecError),
}

impl ExperimentError {
    /// A command parameter out of range.
    pub fn param(name: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Param {
            name: name.into(),
            message: message.into(),
            hint: None,
        }
    }

    /// The same with a hint.
    pub fn param_hint(
        name: impl Into<String>,
        message: impl Into<String>,
        hint: impl Into<String>,
    ) -> Self {
        Self::Param {
            name: name.into(),
            message: message.into(),
            hint: Some(hint.into()),
        }
    }

    /// How to fix it, where known.
    pub fn hint(&self) -> Option<&str> {
        match self {
            Self::Config(c) => c.hint(),
            Self::Param { hint, .. } => hint.as_deref(),
            Self::Scenario { source, .. } => source.hint(),
            Self::Dp(DpError::ImproperForGammaOne { .. } | DpError::CannotTerminate { .. }) => {
                Some("use rl.gamma < 1")
            }
            _ => None,
        }
    }
}
