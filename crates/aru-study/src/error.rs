//! The study's errors.

use aru_experiment::ExperimentError;

/// Why the study (or a report) could not be made.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A configuration, a setup or a run failed.
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    /// A figure could not be drawn.
    #[error("cannot draw `{title}`")]
    Figure {
        /// Its title.
        title: String,
        /// Why.
        #[source]
        source: aru_report::ReportError,
    },
    /// A built-in configuration was refused (with the user's `--set`s over it).
    #[error(transparent)]
    Config(#[from] aru_config::ConfigError),
    /// Anything else, said in full.
    #[error("{0}")]
    Other(String),
    /// A part the report draws did not run.
    #[error("the study has no {0} part")]
    MissingPart(&'static str),
}

impl StudyError {
    /// How to fix it, where known.
    pub fn hint(&self) -> Option<&str> {
        match self {
            Self::Experiment(e) => e.hint(),
            _ => None,
        }
    }

    /// A figure's error with its title.
    pub fn figure(title: &str) -> impl FnOnce(aru_report::ReportError) -> StudyError + '_ {
        move |source| StudyError::Figure {
            title: title.to_string(),
            source,
        }
    }
}
