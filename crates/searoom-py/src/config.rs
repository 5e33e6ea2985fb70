//! Configuration and scenario documents between Python objects and the simulation's serde
//! types, through `pythonize`. A document comes in as a dict (or None) of plain values:
//! str, int, float, bool, None, list, tuple, dict, and numpy scalars as the Python numbers
//! they hold. Every error names the field (`shield.rule17.tcpa`), in the message and in the
//! exception's `path`.
//!
//! The value passes through serde's self-describing data model (`serde_json::Value`) on its
//! way to the target type, so that a value's own type decides what it is, as it did when the
//! documents crossed as JSON text: a bool is not a number and 1 is not `true` (pythonize's
//! typed entry points would take any truthy object as a bool, and `True` as 1.0).

use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyMapping, PyString, PyTuple, PyType};
use pythonize::{Depythonizer, pythonize};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;

use crate::error::{Error, Result};

/// Deepest nesting of dicts and lists in a document (a scenario is about 5 deep; the Python
/// layer refuses more than 64 before it calls in). A cycle is refused here too.
pub(crate) const MAX_DEPTH: usize = 128;

/// `obj` (absent or None: `{}`, the defaults) as the configuration type `T`; `what` names the
/// argument, the first segment of every error's field path (`config`, `shield`, `params`).
pub(crate) fn from_py<T: DeserializeOwned>(
    what: &str,
    obj: Option<&Bound<'_, PyAny>>,
) -> Result<T> {
    let value = match obj {
        Some(obj) => to_value(what, obj)?,
        None => Value::Object(Default::default()),
    };
    serde_path_to_error::deserialize(value).map_err(|e| at_path(what, e))
}

/// `obj` (None: `{}`) as a serde value, checked as [`from_py`] checks it.
pub(crate) fn to_value(what: &str, obj: &Bound<'_, PyAny>) -> Result<Value> {
    if obj.is_none() {
        return Ok(Value::Object(Default::default()));
    }
    let plain = plain(obj, what, 0)?;
    serde_path_to_error::deserialize(&mut Depythonizer::from_object(&plain))
        .map_err(|e| at_path(what, e))
}

/// `value` as Python objects, in the form `json.loads` gives: lists for every sequence, None
/// for a non-finite float.
pub(crate) fn to_py<'py>(py: Python<'py>, value: &impl Serialize) -> Result<Bound<'py, PyAny>> {
    let value = serde_json::to_value(value).map_err(|e| Error::Panic(e.to_string()))?;
    pythonize(py, &value).map_err(|e| Error::Py(e.into()))
}

/// A deserialization error as an argument error naming its field.
fn at_path<E: std::fmt::Display>(what: &str, e: serde_path_to_error::Error<E>) -> Error {
    let path = join(what, &e.path().to_string());
    let msg = format!("{path}: {}", e.inner());
    Error::field(path, msg)
}

/// `what` followed by serde_path_to_error's path (`.` for the root, `[0].x` or `a.b`).
fn join(what: &str, path: &str) -> String {
    match path {
        "." | "" => what.to_owned(),
        p if p.starts_with('[') => format!("{what}{p}"),
        p => format!("{what}.{p}"),
    }
}

/// `obj` rebuilt of the plain types pythonize maps the JSON way: numpy scalars as the Python
/// values they hold, tuples as lists, mappings as dicts with str keys, integers beyond 64 bits
/// as the nearest float (as JSON read them); NaN and infinities (an integer beyond any float
/// too), and values of any other type, refused naming their path.
fn plain<'py>(obj: &Bound<'py, PyAny>, path: &str, depth: usize) -> Result<Bound<'py, PyAny>> {
    let py = obj.py();
    if depth > MAX_DEPTH {
        return Err(Error::field(
            path.to_owned(),
            format!("{path}: nested more than {MAX_DEPTH} levels deep"),
        ));
    }
    if obj.is_none() || obj.is_instance_of::<PyBool>() || obj.is_instance_of::<PyString>() {
        return Ok(obj.clone());
    }
    if obj.is_instance_of::<PyInt>() {
        if obj.extract::<i64>().is_ok() || obj.extract::<u64>().is_ok() {
            return Ok(obj.clone());
        }
        // An integer beyond 64 bits is the nearest float, as JSON read it.
        return match obj.extract::<f64>() {
            Ok(x) => Ok(PyFloat::new(py, x).into_any()),
            Err(_) => Err(Error::field(
                path.to_owned(),
                format!("`{path}` is NaN or infinite; it must be finite"),
            )),
        };
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        if !f.value().is_finite() {
            return Err(Error::field(
                path.to_owned(),
                format!("`{path}` is NaN or infinite; it must be finite"),
            ));
        }
        return Ok(obj.clone());
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let out = PyList::empty(py);
        for (i, item) in obj.try_iter()?.enumerate() {
            out.append(plain(&item?, &format!("{path}[{i}]"), depth + 1)?)?;
        }
        return Ok(out.into_any());
    }
    if let Ok(map) = obj.cast::<PyMapping>() {
        let out = PyDict::new(py);
        for item in map.items()?.iter() {
            let (key, value) = item.extract::<(Bound<'py, PyAny>, Bound<'py, PyAny>)>()?;
            let Ok(name) = key.cast::<PyString>() else {
                return Err(Error::field(
                    path.to_owned(),
                    format!("{path}: keys must be strings, got {}", type_name(&key)),
                ));
            };
            let child = plain(&value, &format!("{path}.{}", name.to_cow()?), depth + 1)?;
            out.set_item(name, child)?;
        }
        return Ok(out.into_any());
    }
    if obj.is_instance(numpy_generic(py)?)? {
        // A numpy scalar (np.float32(1.0), np.int64(3), np.bool_(True)) is its Python value.
        let item = obj.call_method0(pyo3::intern!(py, "item"))?;
        if !item.is_instance(numpy_generic(py)?)? {
            return plain(&item, path, depth);
        }
    }
    Err(Error::field(
        path.to_owned(),
        format!(
            "{path}: {} is not a number, string, bool, list or dict",
            type_name(obj)
        ),
    ))
}

fn numpy_generic(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    static GENERIC: PyOnceLock<Py<PyType>> = PyOnceLock::new();
    GENERIC.import(py, "numpy", "generic")
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "object".to_owned())
}
