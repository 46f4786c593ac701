//! `Params`: the vehicle parameters, from the core's one list of fields.
//!
//! No field is named here: the fields, their order and their defaults are
//! those `serde` sees on [`VehicleParams`] (`Default` is Table 1, unknown
//! names are refused by `deny_unknown_fields`), and every change is checked
//! by [`VehicleParams::validate`]. The numbers are the fields; the one table
//! inside, `drivetrain` (`[vehicle.drivetrain]`), is carried along unchanged
//! by every change and read as a dict (`Params.drivetrain`); the keyword
//! `drivetrain={...}` sets it.

use pyo3::exceptions::{PyAttributeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde::de::value::{Error as DeError, MapDeserializer};
use serde::Deserialize;

use arslrm::params::{DrivetrainParams, VehicleParams};

use crate::errors::{field_error, guarded, ArslrmError};

/// The fields of a value in declaration order, as `(name, number)`.
struct Fields(Vec<(String, f64)>);

impl<'de> Deserialize<'de> for Fields {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Fields;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a map of numbers")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut m: A) -> Result<Fields, A::Error> {
                /// A number, or a table (skipped: the drivetrain).
                #[derive(Deserialize)]
                #[serde(untagged)]
                enum Entry {
                    Number(f64),
                    Table(serde::de::IgnoredAny),
                }
                let mut v = Vec::new();
                while let Some((k, e)) = m.next_entry::<String, Entry>()? {
                    if let Entry::Number(x) = e {
                        v.push((k, x));
                    }
                }
                Ok(Fields(v))
            }
        }
        d.deserialize_map(Visit)
    }
}

/// The fields of `p`, in declaration order.
fn fields(p: &VehicleParams) -> PyResult<Vec<(String, f64)>> {
    serde_json::to_string(p)
        .and_then(|s| serde_json::from_str::<Fields>(&s))
        .map(|f| f.0)
        .map_err(|e| ArslrmError::new_err(format!("internal error: {e}")))
}

/// `base` with the fields in `changes` replaced, validated (its drivetrain
/// kept). An unknown name is a `TypeError` naming it, a bad value a
/// `ValueError` naming the field.
fn with_changes(base: &VehicleParams, changes: Vec<(String, f64)>) -> PyResult<VehicleParams> {
    let mut all = fields(base)?;
    for (name, v) in changes {
        match all.iter_mut().find(|(k, _)| *k == name) {
            Some(slot) => slot.1 = v,
            // serde refuses it by name (`deny_unknown_fields`).
            None => all.push((name, v)),
        }
    }
    let mut p = VehicleParams::deserialize(MapDeserializer::<_, DeError>::new(all.into_iter()))
        .map_err(|e| PyTypeError::new_err(format!("Params: {e}")))?;
    p.drivetrain = base.drivetrain;
    p.validate().map_err(|e| field_error(&e))?;
    Ok(p)
}

/// `Params(drivetrain={...})`: the keys of `[vehicle.drivetrain]`, the
/// others at their defaults (checked with the rest of the parameters).
fn drivetrain(v: &Bound<'_, PyAny>) -> PyResult<DrivetrainParams> {
    let d = v
        .downcast::<PyDict>()
        .map_err(|_| PyTypeError::new_err("Params: drivetrain must be a dict of its fields"))?;
    let mut map = serde_json::Map::new();
    for (k, x) in d.iter() {
        let name: String = k.extract()?;
        let value = match x.extract::<i64>() {
            Ok(i) if !x.is_instance_of::<pyo3::types::PyBool>() => serde_json::Value::from(i),
            _ => serde_json::Value::from(number(&x, &format!("drivetrain.{name}"))?),
        };
        map.insert(name, value);
    }
    serde_json::from_value(serde_json::Value::Object(map))
        .map_err(|e| PyTypeError::new_err(format!("Params: drivetrain: {e}")))
}

/// A Python number as `f64`, or `TypeError` naming the field.
fn number(v: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    if v.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "Params: {name} must be a number, got bool"
        )));
    }
    v.extract::<f64>().map_err(|_| {
        PyTypeError::new_err(format!(
            "Params: {name} must be a number, got {}",
            v.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })
}

/// Physical parameters of the vehicle (Table 1 of the paper), SI units.
#[pyclass(module = "arslrm_rs._core", name = "Params", eq)]
#[derive(Clone, PartialEq)]
pub(crate) struct PyParams {
    pub(crate) p: VehicleParams,
}

impl PyParams {
    /// The parameters given, or Table 1.
    pub(crate) fn or_default(params: Option<&PyParams>) -> VehicleParams {
        params.map_or_else(VehicleParams::default, |p| p.p)
    }
}

#[pymethods]
impl PyParams {
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn new(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut changes = Vec::new();
        let mut base = VehicleParams::default();
        if let Some(kw) = kwargs {
            for (k, v) in kw.iter() {
                let name: String = k.extract()?;
                if name == "drivetrain" {
                    base.drivetrain = drivetrain(&v)?;
                    continue;
                }
                changes.push((name.clone(), number(&v, &name)?));
            }
        }
        guarded(|| {
            Ok(Self {
                p: with_changes(&base, changes)?,
            })
        })
    }

    /// The drivetrain constants of the energy model (`[vehicle.drivetrain]`)
    /// as a dict (a copy; set them with `Params(drivetrain={...})`).
    #[getter]
    fn drivetrain<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::convert::to_py(py, &self.p.drivetrain)
    }

    fn __getattr__(&self, name: &str) -> PyResult<f64> {
        fields(&self.p)?
            .into_iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v)
            .ok_or_else(|| {
                PyAttributeError::new_err(format!("'Params' object has no attribute '{name}'"))
            })
    }

    fn __setattr__(&mut self, name: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        if !fields(&self.p)?.iter().any(|(k, _)| k == name) {
            return Err(PyAttributeError::new_err(format!(
                "'Params' object has no attribute '{name}'"
            )));
        }
        let v = number(value, name)?;
        self.p = guarded(|| with_changes(&self.p, vec![(name.to_string(), v)]))?;
        Ok(())
    }

    fn __delattr__(&mut self, name: &str) -> PyResult<()> {
        Err(PyAttributeError::new_err(format!(
            "cannot delete the Params field '{name}'"
        )))
    }

    fn __dir__(slf: &Bound<'_, Self>) -> PyResult<Vec<String>> {
        let mut names: Vec<String> = fields(&slf.borrow().p)?
            .into_iter()
            .map(|(k, _)| k)
            .collect();
        let ty = slf.get_type();
        for n in ty.dir()?.iter() {
            names.push(n.extract()?);
        }
        Ok(names)
    }

    /// m_a + m_b + m_e [kg].
    fn total_mass(&self) -> f64 {
        self.p.total_mass()
    }
    /// xi_1 = m_e + lambda_b m_b [kg].
    fn xi1(&self) -> f64 {
        self.p.xi1()
    }
    /// xi_2 = m_e + lambda_b^2 m_b [kg].
    fn xi2(&self) -> f64 {
        self.p.xi2()
    }
    /// The parameters as a dict of floats, in the core's field order.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in fields(&self.p)? {
            d.set_item(k, v)?;
        }
        Ok(d)
    }
    pub(crate) fn __repr__(&self) -> PyResult<String> {
        let mut body: Vec<String> = fields(&self.p)?
            .into_iter()
            .map(|(k, v)| format!("{k}={v:?}"))
            .collect();
        // The drivetrain when it is not the default, as a dict `eval` reads.
        if self.p.drivetrain != DrivetrainParams::default() {
            let v = serde_json::to_value(self.p.drivetrain)
                .map_err(|e| ArslrmError::new_err(format!("internal error: {e}")))?;
            let items: Vec<String> = v
                .as_object()
                .into_iter()
                .flatten()
                .map(|(k, v)| match v.as_u64() {
                    Some(n) => format!("'{k}': {n}"),
                    None => format!("'{k}': {:?}", v.as_f64().unwrap_or(f64::NAN)),
                })
                .collect();
            body.push(format!("drivetrain={{{}}}", items.join(", ")));
        }
        Ok(format!("Params({})", body.join(", ")))
    }
    /// Pickling (every protocol) and `copy`: the fields as a dict, rebuilt
    /// by `Params._from_dict`.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        let ctor = slf.get_type().getattr("_from_dict")?;
        let d = slf.borrow().to_dict(py)?;
        d.set_item("drivetrain", slf.borrow().drivetrain(py)?)?;
        Ok((ctor, (d,)))
    }

    /// Parameters from a dict of fields (what `__reduce__` gave).
    #[staticmethod]
    fn _from_dict(d: &Bound<'_, PyDict>) -> PyResult<Self> {
        Self::new(Some(d))
    }
}
