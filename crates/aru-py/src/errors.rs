//! aru's errors as Python exceptions. A refused configuration is [`ConfigError`], a subclass
//! of `ValueError` carrying aru's message (every problem, each with its key, where it was set
//! and the allowed range) and its hint; an experiment that fails for another reason is a
//! `RuntimeError` with the whole cause chain. Nothing in this crate panics on user input, so no
//! panic crosses into Python.

use aru_experiment::ExperimentError;
use pyo3::PyErr;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use std::error::Error;

pyo3::create_exception!(
    _aru,
    ConfigError,
    PyValueError,
    "A configuration aru refuses: every problem with its key, where it was set and the allowed range."
);

/// A [`ConfigError`] from aru's message and hint.
pub fn config_error(message: &str, hint: Option<&str>) -> PyErr {
    match hint {
        Some(h) => ConfigError::new_err(format!("{message}\nhint: {h}")),
        None => ConfigError::new_err(message.to_string()),
    }
}

/// A file the user named that cannot be used (`aru_front`'s reads) as a [`ConfigError`], its
/// hint on its own `hint:` line.
pub fn front_error(e: &aru_front::FrontError) -> PyErr {
    config_error(&e.message, e.hint.as_deref())
}

/// The message of an error and all its sources, `a: b: c`.
pub fn chain(e: &dyn Error) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        let m = c.to_string();
        if !s.ends_with(&m) {
            s.push_str(": ");
            s.push_str(&m);
        }
        cur = c.source();
    }
    s
}

/// An experiment error as a Python exception: configuration and scenario problems are
/// [`ConfigError`]s (a scenario is refused only because of its keys), the rest `RuntimeError`.
pub fn experiment_error(e: &ExperimentError) -> PyErr {
    match e {
        ExperimentError::Config(c) => config_error(&c.to_string(), c.hint()),
        ExperimentError::Scenario { .. } | ExperimentError::Param { .. } => {
            config_error(&chain(e), e.hint())
        }
        _ => match e.hint() {
            Some(h) => PyRuntimeError::new_err(format!("{}\nhint: {h}", chain(e))),
            None => PyRuntimeError::new_err(chain(e)),
        },
    }
}

/// A value error naming an argument and its allowed range.
pub fn arg_error(name: &str, message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{name} {message}"))
}
