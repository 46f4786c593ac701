//! `Record`, the base of `Flight` and `Plan`: a result read like a
//! dictionary, over a dict of numpy columns and values built once.

use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Dictionary-style read access to a result (`r[key]`, `key in r`,
/// `r.get`, `r.keys()`, `r.to_dict()`).
#[pyclass(module = "arslrm_rs._core", name = "Record", subclass, frozen)]
pub(crate) struct PyRecord {
    data: Py<PyDict>,
}

impl PyRecord {
    /// A record over `data`.
    pub(crate) fn new(data: Bound<'_, PyDict>) -> Self {
        Self {
            data: data.unbind(),
        }
    }

    /// The entry `key`, if present.
    pub(crate) fn item<'py>(
        &self,
        py: Python<'py>,
        key: &str,
    ) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.data.bind(py).get_item(key)
    }

    /// The entry `key`; `KeyError` when absent.
    pub(crate) fn require<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        self.item(py, key)?
            .ok_or_else(|| PyKeyError::new_err(key.to_string()))
    }

    /// The underlying dict.
    pub(crate) fn data<'py>(&self, py: Python<'py>) -> &Bound<'py, PyDict> {
        self.data.bind(py)
    }
}

#[pymethods]
impl PyRecord {
    fn __getitem__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        self.require(py, key)
    }
    fn __contains__(&self, py: Python<'_>, key: &str) -> PyResult<bool> {
        Ok(self.item(py, key)?.is_some())
    }
    /// The value of `key`, or `default`.
    #[pyo3(signature = (key, default=None))]
    fn get<'py>(
        &self,
        py: Python<'py>,
        key: &str,
        default: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        Ok(self
            .item(py, key)?
            .or(default)
            .unwrap_or_else(|| py.None().into_bound(py)))
    }
    /// The names item access knows.
    fn keys<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.data(py).keys().into_any()
    }
    /// Everything as a dict (a shallow copy; nested dicts and arrays are shared).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.data(py).copy()
    }
}
