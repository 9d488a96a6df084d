//! JSON values to Python objects (the reports) and back (design tables given as dicts).

use crate::errors::bad;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::{Map, Number, Value};

/// A JSON value as the Python object `json.loads` would give.
pub fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| json_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A Python value (dict, list, tuple, str, bool, int, float or numpy scalar) as JSON; `at` names
/// it in errors.
pub fn py_to_json(o: &Bound<'_, PyAny>, at: &str) -> PyResult<Value> {
    if o.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(o.extract()?));
    }
    if o.is_instance_of::<PyInt>() {
        return Ok(Value::Number(Number::from(o.extract::<i64>()?)));
    }
    if o.is_instance_of::<PyFloat>() {
        let x: f64 = o.extract()?;
        return Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| bad(format!("{at}: `{x}` is not a finite number")));
    }
    if o.is_instance_of::<PyString>() {
        return Ok(Value::String(o.extract()?));
    }
    if let Ok(d) = o.cast::<PyDict>() {
        let mut m = Map::new();
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| bad(format!("{at}: keys must be strings, got {k}")))?;
            let value = py_to_json(&v, &format!("{at}.{key}"))?;
            m.insert(key, value);
        }
        return Ok(Value::Object(m));
    }
    if o.is_instance_of::<PyList>() || o.is_instance_of::<PyTuple>() || o.hasattr("tolist")? {
        let seq = if o.hasattr("tolist")? {
            o.call_method0("tolist")?
        } else {
            o.clone()
        };
        if !(seq.is_instance_of::<PyList>() || seq.is_instance_of::<PyTuple>()) {
            // A numpy scalar's tolist() is a Python scalar.
            return py_to_json(&seq, at);
        }
        let items = seq
            .try_iter()?
            .enumerate()
            .map(|(i, x)| py_to_json(&x?, &format!("{at}[{i}]")))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(Value::Array(items));
    }
    Err(bad(format!(
        "{at}: expected a number, string, list or dict, got {}",
        o.get_type()
    )))
}
