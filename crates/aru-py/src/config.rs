//! The `config=` argument of every Python entry point, turned into aru's layers exactly as
//! the command line does it: the embedded defaults, then a TOML file (`--config FILE`), then
//! single keys (`--set`), then what the entry point itself fixes (the environment id's
//! scenario, `aru.train`'s arguments), each key remembering where it was set. The same
//! [`Builder::build`] checks the result, so a bad key gets the CLI's message, with the file and
//! line or the dictionary entry that set it, raised as [`ConfigError`] (a `ValueError`).
//!
//! Accepted forms: `None`; a path (`str` or `os.PathLike`) to a TOML file; a mapping of dotted
//! keys (`{"grid.cells_x": 20}`; nested mappings are flattened, `{"grid": {"cells_x": 20}}`);
//! or a pair `(path, mapping)`, the mapping applied after the file.

use crate::errors::{ConfigError, config_error, front_error};
use aru_config::{Builder, Origin, Valid};
use aru_front::files;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyMapping, PyString, PyTuple};
use std::path::Path;
use toml::Value;

/// The builder of a `config=` argument (not yet checked).
pub fn builder(config: Option<&Bound<'_, PyAny>>) -> PyResult<Builder> {
    let mut b = Builder::new();
    let Some(config) = config else {
        return Ok(b);
    };
    if config.is_none() {
        return Ok(b);
    }
    // `(path, dict)`, or `[path, dict]` as a JSON round trip of the tuple gives it back
    // (gymnasium's `EnvSpec.to_json`).
    let items: Option<Vec<Bound<'_, PyAny>>> = if let Ok(t) = config.cast::<PyTuple>() {
        Some(t.iter().collect())
    } else if let Ok(l) = config.cast::<PyList>() {
        Some(l.iter().collect())
    } else {
        None
    };
    if let Some(items) = items {
        let [path, keys] = <[Bound<'_, PyAny>; 2]>::try_from(items).map_err(|items| {
            PyTypeError::new_err(format!(
                "config: a tuple (or a list, as JSON gives it back) must be (path, dict), got {} items",
                items.len()
            ))
        })?;
        if !path.is_none() {
            add_file(&mut b, &path)?;
        }
        if !keys.is_none() {
            add_mapping(&mut b, &keys)?;
        }
        return Ok(b);
    }
    if config.cast::<PyMapping>().is_ok() || config.cast::<PyDict>().is_ok() {
        add_mapping(&mut b, config)?;
        return Ok(b);
    }
    add_file(&mut b, config)?;
    Ok(b)
}

/// Sets `key` as the entry point's own choice (like a command's flag), named `label`.
pub fn fix(b: &mut Builder, key: &str, value: Value, label: String) {
    b.set(key, value, Origin::other(label));
}

/// Checks the layers: the valid configuration, or every problem as one [`ConfigError`]. The
/// scene file `scene.file` names, if any, is read here through `aru_front::files` (the front
/// ends read the files the user names, bounded in size; the libraries never do I/O), relative
/// to the TOML file that set the key or to the current directory, and the key set to its
/// absolute path.
pub fn build(b: &Builder) -> PyResult<Valid> {
    let mut b = b.clone();
    files::attach_scene_file(
        &mut b,
        "a relative path is relative to the configuration file that sets it (the current \
         directory for a dict entry)",
    )
    .map_err(|e| front_error(&e))?;
    b.build()
        .map_err(|e| config_error(&e.to_string(), e.hint()))
}

fn add_file(b: &mut Builder, path: &Bound<'_, PyAny>) -> PyResult<()> {
    let py = path.py();
    let os = py.import("os")?;
    let fspath = os.getattr("fspath")?.call1((path,)).map_err(|_| {
        PyTypeError::new_err(format!(
            "config: expected None, a TOML file path (str or os.PathLike), a dict of dotted keys \
             such as {{\"grid.cells_x\": 20}}, or (path, dict); got {}",
            type_name(path)
        ))
    })?;
    let Ok(name) = fspath.extract::<String>() else {
        return Err(PyTypeError::new_err(
            "config: the path must be text (a str path), not bytes",
        ));
    };
    files::add_config_file(b, Path::new(&name), "config").map_err(|e| front_error(&e))
}

fn add_mapping(b: &mut Builder, keys: &Bound<'_, PyAny>) -> PyResult<()> {
    let Ok(mapping) = keys.cast::<PyMapping>() else {
        return Err(PyTypeError::new_err(format!(
            "config: the second item of (path, dict) must be a dict of dotted keys, got {}",
            type_name(keys)
        )));
    };
    let mut leaves = Vec::new();
    flatten(mapping, "", &mut leaves, 0)?;
    for (key, value) in leaves {
        let label = format!("config[{key:?}]");
        match to_toml(&value) {
            Ok(v) => {
                b.set(&key, v, Origin::other(label));
            }
            Err(why) => {
                return Err(ConfigError::new_err(format!(
                    "config key `{key}` (set in {label}): {why}\nhint: a value is a bool, an int, \
                     a float, a str or a list of them"
                )));
            }
        }
    }
    Ok(())
}

/// How deep a configuration dict or a value's lists may nest: aru's keys have at most three
/// parts (`radio.custom.a`) and its values at most two list levels, so anything deeper is a
/// mistake or a cycle (which would otherwise recurse until the interpreter's stack overflows).
const MAX_DEPTH: usize = 8;

/// The most leaves of one configuration dict (aru has a few hundred keys).
const MAX_LEAVES: usize = 100_000;

/// The `(dotted key, value)` leaves of a mapping; nested mappings extend the key.
fn flatten<'py>(
    mapping: &Bound<'py, PyMapping>,
    prefix: &str,
    out: &mut Vec<(String, Bound<'py, PyAny>)>,
    depth: usize,
) -> PyResult<()> {
    if depth >= MAX_DEPTH {
        return Err(ConfigError::new_err(format!(
            "config: the dict nests deeper than {MAX_DEPTH} levels at `{prefix}` (a dict that contains itself?)\nhint: give dotted keys such as {{\"grid.cells_x\": 20}}"
        )));
    }
    for item in mapping.items()?.iter() {
        if out.len() >= MAX_LEAVES {
            return Err(ConfigError::new_err(format!(
                "config: more than {MAX_LEAVES} keys; aru has a few hundred"
            )));
        }
        let (k, v): (Bound<'py, PyAny>, Bound<'py, PyAny>) = item.extract()?;
        let Ok(k) = k.extract::<String>() else {
            return Err(PyTypeError::new_err(format!(
                "config: keys must be str such as \"grid.cells_x\", got {}",
                type_name(&k)
            )));
        };
        let key = if prefix.is_empty() {
            k
        } else {
            format!("{prefix}.{k}")
        };
        match v.cast::<PyMapping>() {
            Ok(sub) if v.cast::<PyString>().is_err() => flatten(sub, &key, out, depth + 1)?,
            _ => out.push((key, v)),
        }
    }
    Ok(())
}

/// A Python value as a TOML value: bool, int (also numpy integers), float, str, or a list or
/// tuple of those.
fn to_toml(v: &Bound<'_, PyAny>) -> Result<Value, String> {
    to_toml_at(v, 0)
}

fn to_toml_at(v: &Bound<'_, PyAny>, depth: usize) -> Result<Value, String> {
    if depth >= MAX_DEPTH {
        return Err(format!(
            "lists nest deeper than {MAX_DEPTH} levels (a list that contains itself?)"
        ));
    }
    if v.is_none() {
        return Err("None is not a configuration value".into());
    }
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(Value::Boolean(b.is_true()));
    }
    if v.cast::<PyString>().is_ok() {
        return v
            .extract::<String>()
            .map(Value::String)
            .map_err(|e| e.to_string());
    }
    if v.cast::<PyFloat>().is_err() {
        let is_int = v.cast::<PyInt>().is_ok() || v.hasattr("__index__").unwrap_or(false);
        if is_int {
            return v.extract::<i64>().map(Value::Integer).map_err(|_| {
                format!(
                    "{} does not fit in a 64-bit integer",
                    v.str().map(|s| s.to_string()).unwrap_or_default()
                )
            });
        }
    }
    if let Ok(x) = v.extract::<f64>() {
        return Ok(Value::Float(x));
    }
    if v.cast::<PyList>().is_ok() || v.cast::<PyTuple>().is_ok() {
        let mut out = Vec::new();
        for item in v.try_iter().map_err(|e| e.to_string())? {
            let item = item.map_err(|e| e.to_string())?;
            out.push(to_toml_at(&item, depth + 1)?);
        }
        return Ok(Value::Array(out));
    }
    Err(format!("{} is not a configuration value", type_name(v)))
}

fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "an object".into())
}

/// A TOML value as a Python object (tables become dicts).
pub fn to_python<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        Value::Float(x) => x.into_pyobject(py)?.into_any(),
        Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let items: PyResult<Vec<Bound<'py, PyAny>>> =
                a.iter().map(|x| to_python(py, x)).collect();
            PyList::new(py, items?)?.into_any()
        }
        Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, to_python(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A seed argument: a non-negative int of any size; one of 2^64 or more is folded to 64 bits
/// (`aru_experiment::rng::fold_seed`).
pub fn seed_arg(name: &str, v: &Bound<'_, PyAny>) -> PyResult<u64> {
    if v.cast::<PyBool>().is_ok() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be an int, got a bool"
        )));
    }
    if let Ok(s) = v.extract::<u64>() {
        return Ok(s);
    }
    let Ok(int) = v.cast::<PyInt>() else {
        return Err(PyTypeError::new_err(format!(
            "{name} must be an int, got {}",
            type_name(v)
        )));
    };
    let shown = || v.repr().map(|s| s.to_string()).unwrap_or_default();
    if int.lt(0)? {
        return Err(PyValueError::new_err(format!(
            "{name} = {} is out of range; allowed 0 or more",
            shown()
        )));
    }
    // A seed of 2^64 or more (Gymnasium's entropy seeds have 128 bits): its 64-bit words,
    // least significant first, folded by aru's experiment library.
    let bits: usize = int.call_method0("bit_length")?.extract()?;
    let bytes = bits.div_ceil(64) * 8;
    let raw: Vec<u8> = int.call_method1("to_bytes", (bytes, "little"))?.extract()?;
    let limbs: Vec<u64> = raw
        .chunks_exact(8)
        .map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
        .collect();
    Ok(aru_experiment::rng::fold_seed(&limbs))
}
