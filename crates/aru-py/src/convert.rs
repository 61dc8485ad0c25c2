//! Library values as Python objects: an enum as its word (its serde name, the word the
//! configuration and the CLI's JSON files use), and serde data as Python data.

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;

/// The word of a unit enum variant: its serde name (`OptimumKind::LowerBound` is
/// `"lower-bound"`).
pub fn word<T: Serialize>(x: &T) -> PyResult<String> {
    match serde_json::to_value(x) {
        Ok(Value::String(s)) => Ok(s),
        Ok(other) => Err(PyRuntimeError::new_err(format!(
            "expected a word, serialised as {other}"
        ))),
        Err(e) => Err(PyRuntimeError::new_err(format!("cannot serialise: {e}"))),
    }
}

/// The unit enum variant whose serde name is `w`, if any (the inverse of [`word`]).
pub fn from_word<T: DeserializeOwned>(w: &str) -> Option<T> {
    serde_json::from_value(Value::String(w.to_string())).ok()
}

/// `x` serialised with serde, as Python objects (`None` for null, dicts for objects).
pub fn to_python<'py, T: Serialize>(py: Python<'py>, x: &T) -> PyResult<Bound<'py, PyAny>> {
    let v = serde_json::to_value(x)
        .map_err(|e| PyRuntimeError::new_err(format!("cannot serialise: {e}")))?;
    json_to_python(py, &v)
}

/// A JSON value as a Python object.
pub fn json_to_python<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => {
            if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let items: PyResult<Vec<Bound<'py, PyAny>>> =
                a.iter().map(|x| json_to_python(py, x)).collect();
            PyList::new(py, items?)?.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_python(py, x)?)?;
            }
            d.into_any()
        }
    })
}
