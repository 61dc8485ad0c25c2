//! The Python bindings of aru: the native module `aru._aru` of the `aru` package (built by
//! maturin from `python/`, whose pure-Python part wraps it in Gymnasium's and
//! Stable-Baselines3's APIs).
//!
//! * [`env::Env`]: one scenario environment on aru's seeded streams;
//! * [`vector::VecEnv`]: N copies stepped in one call, numpy arrays in and out;
//! * [`train::train`]: one run of `aru train` (same numbers as the CLI);
//! * [`config`]: the `config=` argument as aru's configuration layers; [`errors`]: aru's
//!   errors as Python exceptions ([`errors::ConfigError`] is a `ValueError`).
//!
//! This is the only crate of the workspace that knows Python; it reads the configuration file
//! a user names and nothing else.

pub mod config;
pub mod env;
pub mod errors;
pub mod model;
pub mod render;
pub mod train;
pub mod vector;

use pyo3::prelude::*;

/// The native part of the `aru` package.
#[pymodule]
fn _aru(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<env::Env>()?;
    m.add_class::<vector::VecEnv>()?;
    m.add_function(wrap_pyfunction!(train::train, m)?)?;
    m.add_function(wrap_pyfunction!(train::config_toml, m)?)?;
    m.add_function(wrap_pyfunction!(train::default_config_toml, m)?)?;
    m.add_function(wrap_pyfunction!(train::parse_set, m)?)?;
    m.add("ConfigError", m.py().get_type::<errors::ConfigError>())?;
    m.add("N_FEATURES", model::N_FEATURES)?;
    m.add("FEATURE_NAMES", model::FEATURE_NAMES.to_vec())?;
    m.add("FEATURE_LOW", model::FEATURE_LOW.to_vec())?;
    m.add("FEATURE_HIGH", model::FEATURE_HIGH.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
