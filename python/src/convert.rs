//! Conversions of Python arguments: numbers, vectors, integers, and
//! `serde_json` values to Python objects. Only types are checked here; a
//! range is the core's to check (its `FieldError` names the field).

use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use serde_json::Value;

/// `v` if finite, else `ValueError` naming the argument.
pub(crate) fn finite(v: f64, name: &str) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{name} must be a finite number, got {v}"
        )))
    }
}

/// `v` if finite and > 0, else `ValueError` naming the argument.
pub(crate) fn positive(v: f64, name: &str) -> PyResult<f64> {
    finite(v, name)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{name} must be > 0, got {v}"
        )))
    }
}

/// A 1-D float vector from any sequence or array (values not checked).
pub(crate) fn float_vector(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    if let Ok(a) = obj.downcast::<PyArray1<f64>>() {
        return Ok(a.readonly().as_array().to_vec());
    }
    if obj.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a sequence of numbers, not str"
        )));
    }
    if obj.downcast::<numpy::PyUntypedArray>().is_err() {
        if let Ok(v) = obj.extract::<Vec<f64>>() {
            return Ok(v);
        }
    }
    let np = numpy::get_array_module(obj.py())?;
    let kwargs = PyDict::new(obj.py());
    kwargs.set_item("dtype", "float64")?;
    let arr = np
        .getattr("asarray")?
        .call((obj,), Some(&kwargs))
        .map_err(|e| {
            PyTypeError::new_err(format!(
                "{name} must be a sequence of numbers: {}",
                e.value(obj.py())
            ))
        })?;
    let ndim: usize = arr.getattr("ndim")?.extract()?;
    if ndim == 0 {
        let ty = obj.get_type().name()?.to_string();
        return Err(PyTypeError::new_err(format!(
            "{name} must be a sequence of numbers, got {ty}"
        )));
    }
    if ndim != 1 {
        let shape = arr.getattr("shape")?.str()?.to_string();
        return Err(PyValueError::new_err(format!(
            "{name} must be one-dimensional, got shape {shape}"
        )));
    }
    let arr = arr.downcast_into::<PyArray1<f64>>()?;
    let v = arr.readonly().as_array().to_vec();
    Ok(v)
}

/// Exactly `N` floats (values not checked).
pub(crate) fn vector<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; N]> {
    let v = float_vector(obj, name)?;
    v.as_slice().try_into().map_err(|_| {
        PyValueError::new_err(format!(
            "{name} must have length {N}, got length {}",
            v.len()
        ))
    })
}

/// Exactly `N` finite floats.
pub(crate) fn fixed<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; N]> {
    let a = vector::<N>(obj, name)?;
    for (i, x) in a.iter().enumerate() {
        finite(*x, &format!("{name}[{i}]"))?;
    }
    Ok(a)
}

/// A float64 array copied from `v`.
pub(crate) fn array1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, v).into_any()
}

/// An optional integer argument as `T`: `None` stays `None`; a float or a
/// non-number is a `TypeError`; an integer outside `range` (the field's own
/// range, as the core checks it) is a `ValueError` naming that range.
pub(crate) fn int_arg<T>(
    obj: Option<&Bound<'_, PyAny>>,
    name: &str,
    range: std::ops::RangeInclusive<u64>,
) -> PyResult<Option<T>>
where
    T: TryFrom<u64>,
{
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    if obj.is_instance_of::<pyo3::types::PyBool>() || obj.is_instance_of::<pyo3::types::PyFloat>() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be an integer, got {}",
            obj.get_type().name()?
        )));
    }
    let out_of_range = || {
        PyValueError::new_err(format!(
            "{name}: must be an integer in [{}, {}], got {}",
            range.start(),
            range.end(),
            obj.str().map(|s| s.to_string()).unwrap_or_default()
        ))
    };
    let v: i128 = match obj.extract() {
        Ok(v) => v,
        Err(e) if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(obj.py()) => {
            return Err(out_of_range())
        }
        Err(_) => {
            return Err(PyTypeError::new_err(format!(
                "{name} must be an integer, got {}",
                obj.get_type().name()?
            )))
        }
    };
    let v = u64::try_from(v)
        .ok()
        .filter(|v| range.contains(v))
        .ok_or_else(out_of_range)?;
    T::try_from(v).map(Some).map_err(|_| out_of_range())
}

/// A `serde_json` value as a Python object (numbers stay int or float).
pub(crate) fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => (*b).into_pyobject(py)?.to_owned().into_any(),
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
            let list = PyList::empty(py);
            for x in a {
                list.append(json_to_py(py, x)?)?;
            }
            list.into_any()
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

/// Any serialisable value as a Python object (through `serde_json`).
pub(crate) fn to_py<'py, T: serde::Serialize>(
    py: Python<'py>,
    v: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let v = serde_json::to_value(v)
        .map_err(|e| crate::errors::ArslrmError::new_err(format!("internal error: {e}")))?;
    json_to_py(py, &v)
}
