//! User-facing errors: a one-line message, optionally with a `hint:` the binary prints after it.

use std::fmt;

/// An error caused by what the user typed or supplied, with an optional fix.
#[derive(Debug)]
pub struct UserError {
    /// What is wrong, naming the flag, key, file and line where there is one.
    pub message: String,
    /// How to fix it, where a fix is known.
    pub hint: Option<String>,
}

impl fmt::Display for UserError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for UserError {}

/// A [`UserError`] as an `anyhow::Error`.
pub fn user_error(message: impl Into<String>, hint: Option<String>) -> anyhow::Error {
    anyhow::Error::new(UserError {
        message: message.into(),
        hint,
    })
}

/// The first hint in an error's chain: of a [`UserError`], a refused configuration or an
/// experiment error.
pub fn find_hint(err: &anyhow::Error) -> Option<&str> {
    err.chain().find_map(|e| {
        if let Some(u) = e.downcast_ref::<UserError>() {
            u.hint.as_deref()
        } else if let Some(x) = e.downcast_ref::<aru_experiment::ExperimentError>() {
            x.hint()
        } else if let Some(c) = e.downcast_ref::<aru_config::ConfigError>() {
            c.hint()
        } else if let Some(f) = e.downcast_ref::<aru_front::FrontError>() {
            f.hint.as_deref()
        } else if let Some(s) = e.downcast_ref::<aru_study::StudyError>() {
            s.hint()
        } else {
            None
        }
    })
}

/// Whether the error is a closed standard output (`aru ... | head`): the program then ends
/// quietly, as other Unix tools do.
pub fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|e| {
        e.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
