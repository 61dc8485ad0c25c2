//! The Python bindings of aru: the native module `aru._aru` of the `aru` package (built by
//! maturin from `python/`, whose pure-Python part wraps it in Gymnasium's and
//! Stable-Baselines3's APIs).
//!
//! * [`env::Env`]: one scenario environment on aru's seeded streams;
//! * [`vector::VecEnv`]: N copies stepped in one call, numpy arrays in and out;
//! * [`info::ScenarioInfo`]: what both expose as `info`, the scenario (sizes, names, the
//!   configuration, the states' geometry and features, the known model, the optimum);
//! * [`multi::MultiEnv`]: several UAVs, the engine of `aru.multi` (PettingZoo);
//! * [`train::train`]: one run of `aru train` (same numbers as the CLI);
//! * [`config`]: the `config=` argument as aru's configuration layers; [`errors`]: aru's
//!   errors as Python exceptions ([`errors::ConfigError`] is a `ValueError`).
//!
//! This is the only crate of the workspace that knows Python. It computes nothing the
//! libraries compute: it converts arguments and results, and reads the configuration and scene
//! files a user names through `aru_front::files`.

pub mod config;
pub mod convert;
pub mod env;
pub mod errors;
pub mod info;
pub mod model;
pub mod multi;
pub mod render;
pub mod train;
pub mod vector;

use aru_uav::features;
use pyo3::prelude::*;

/// The native part of the `aru` package.
#[pymodule]
fn _aru(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<env::Env>()?;
    m.add_class::<vector::VecEnv>()?;
    m.add_class::<info::ScenarioInfo>()?;
    m.add_class::<multi::MultiEnv>()?;
    m.add_function(wrap_pyfunction!(train::train, m)?)?;
    m.add_function(wrap_pyfunction!(train::config_toml, m)?)?;
    m.add_function(wrap_pyfunction!(train::default_config_toml, m)?)?;
    m.add_function(wrap_pyfunction!(train::parse_set, m)?)?;
    m.add_function(wrap_pyfunction!(train::spread, m)?)?;
    m.add("ConfigError", m.py().get_type::<errors::ConfigError>())?;
    m.add("N_FEATURES", features::N_FEATURES)?;
    m.add("FEATURE_NAMES", features::FEATURE_NAMES.to_vec())?;
    m.add("FEATURE_LOW", features::FEATURE_LOW.to_vec())?;
    m.add("FEATURE_HIGH", features::FEATURE_HIGH.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
