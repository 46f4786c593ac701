//! `fly` and the `Flight` it returns: waypoints flown by the core
//! ([`FlightRequest`]) in the scenario's cached world, measured like an
//! executed plan.

use pyo3::exceptions::{PyAttributeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::pyclass_init::PyClassInitializer;
use pyo3::types::{PyDict, PyString};

use arslrm::report::json::ExecutionDoc;
use arslrm::sim::{OutcomeKind, Trace};
use arslrm::{Execution, FlightRequest};

use crate::convert::{array1, float_vector, to_py, vector};
use crate::errors::{field_error, guarded};
use crate::interrupt::interruptible;
use crate::record::PyRecord;
use crate::scenario::PyScenario;

/// A dict with `columns` first (float64 arrays copied from the Rust
/// vectors), then the entries of `rest` that are not columns.
pub(crate) fn columns_first<'s, 'a, 'py>(
    py: Python<'py>,
    columns: impl IntoIterator<Item = (&'s str, &'a [f64])>,
    rest: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, col) in columns {
        d.set_item(name, array1(py, col))?;
    }
    for (k, v) in rest.iter() {
        if !d.contains(&k)? {
            d.set_item(k, v)?;
        }
    }
    Ok(d)
}

/// The `execution` block of `plan.json` as a dict: the columns as numpy
/// arrays straight from `trace`, then the measurements through serde (the
/// caller leaves the block's own trace empty so no column goes through JSON).
pub(crate) fn execution_dict<'py>(
    py: Python<'py>,
    block: &ExecutionDoc,
    trace: &Trace,
) -> PyResult<Bound<'py, PyDict>> {
    let rest = to_py(py, block)?.downcast_into::<PyDict>()?;
    columns_first(py, trace.columns(), &rest)
}

/// A recorded flight and its measurements (what `fly` returns).
///
/// Its record holds the columns, measurements, outcome, `violation`
/// (= `first_violation`), `divergence` and `crash`.
#[pyclass(module = "arslrm_rs._core", name = "Flight", extends = PyRecord, frozen)]
pub(crate) struct PyFlight {
    /// What the getters read of the core's execution (its trace and
    /// measurements are in the record).
    summary: FlightSummary,
}

/// The part of an [`Execution`] a `Flight` keeps beside its record.
#[derive(Clone, Debug)]
struct FlightSummary {
    outcome: OutcomeKind,
    collided: bool,
    aero: bool,
    duration: f64,
    verdict: String,
}

impl PyFlight {
    pub(crate) fn new(py: Python<'_>, mut exec: Execution) -> PyResult<Bound<'_, PyFlight>> {
        let trace = std::mem::take(&mut exec.flight.trace);
        let block = guarded(|| Ok(ExecutionDoc::new(&exec)))?;
        let d = execution_dict(py, &block, &trace)?;
        d.set_item("violation", d.get_item("first_violation")?)?;
        let summary = FlightSummary {
            outcome: exec.flight.outcome.kind(),
            collided: exec.collided,
            aero: exec.aero,
            duration: exec.duration,
            verdict: exec.verdict(),
        };
        Self::build(py, d, summary)
    }

    fn build<'py>(
        py: Python<'py>,
        data: Bound<'py, PyDict>,
        summary: FlightSummary,
    ) -> PyResult<Bound<'py, PyFlight>> {
        Bound::new(
            py,
            PyClassInitializer::from(PyRecord::new(data)).add_subclass(PyFlight { summary }),
        )
    }
}

/// Entries of a flight that are not a column nor one of the outcome fields.
fn is_measurement(key: &str) -> bool {
    !Trace::COLUMNS.contains(&key)
        && !matches!(
            key,
            "outcome" | "collided" | "violation" | "first_violation" | "divergence"
        )
}

#[pymethods]
impl PyFlight {
    /// How the flight ended: "completed", "collision" or "divergence".
    #[getter]
    fn outcome<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.summary.outcome)
    }
    /// The first violation {"t", "q", "clearance", "obstacle", "out_of_limits"}, or None.
    #[getter]
    fn violation<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        slf.as_super().get().require(slf.py(), "violation")
    }
    /// The divergence {"t", "reason"}, or None.
    #[getter]
    fn divergence<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        slf.as_super().get().require(slf.py(), "divergence")
    }
    /// True when the flight violated the margin or the limits, or diverged.
    #[getter]
    fn collided(&self) -> bool {
        self.summary.collided
    }
    /// Smallest exact clearance [m] (None without obstacles).
    #[getter]
    fn min_clearance<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        slf.as_super().get().require(slf.py(), "min_clearance")
    }
    /// The recorded columns (TRACE_COLUMNS) as a pandas DataFrame, one row
    /// per step (needs pandas: `pip install pandas`).
    fn to_pandas<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        let pd = py.import("pandas").map_err(|_| {
            pyo3::exceptions::PyImportError::new_err("to_pandas() needs pandas: pip install pandas")
        })?;
        let cols = pyo3::types::PyDict::new(py);
        for name in arslrm::sim::Trace::COLUMNS {
            cols.set_item(name, slf.as_super().get().require(py, name)?)?;
        }
        pd.getattr("DataFrame")?.call1((cols,))
    }
    /// The verdict in one line ("collision-free", "COLLISION at ...", "DIVERGED at ...").
    #[getter]
    fn verdict(&self) -> String {
        self.summary.verdict.clone()
    }
    /// True when flown with aerodynamic effects.
    #[getter]
    fn aero(&self) -> bool {
        self.summary.aero
    }
    /// The measurements (end-effector error, tracking, energies, path, duration, ...).
    #[getter]
    fn measurements<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(slf.py());
        for (k, v) in slf.as_super().get().data(slf.py()).iter() {
            if is_measurement(&k.extract::<String>()?) {
                out.set_item(k, v)?;
            }
        }
        Ok(out)
    }

    fn __getattr__<'py>(slf: &Bound<'py, Self>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        slf.as_super().get().item(slf.py(), name)?.ok_or_else(|| {
            PyAttributeError::new_err(format!("'Flight' object has no attribute '{name}'"))
        })
    }
    fn __repr__(&self) -> String {
        format!(
            "Flight({} world, {:.2} s, {})",
            if self.summary.aero { "aero" } else { "no-aero" },
            self.summary.duration,
            self.summary.verdict
        )
    }

    /// Pickling and `copy`: the record (columns and measurements) and what
    /// the getters read, rebuilt by `Flight._from_state`.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        (
            Bound<'py, PyDict>,
            Bound<'py, PyAny>,
            bool,
            bool,
            f64,
            String,
        ),
    )> {
        let ctor = slf.get_type().getattr("_from_state")?;
        let s = &slf.get().summary;
        let data = slf.as_super().get().data(py).copy()?;
        Ok((
            ctor,
            (
                data,
                to_py(py, &s.outcome)?,
                s.collided,
                s.aero,
                s.duration,
                s.verdict.clone(),
            ),
        ))
    }

    /// Rebuilds a flight from what `__reduce__` gave (for pickle and copy).
    #[staticmethod]
    fn _from_state<'py>(
        py: Python<'py>,
        data: Bound<'py, PyDict>,
        outcome: Bound<'py, PyAny>,
        collided: bool,
        aero: bool,
        duration: f64,
        verdict: String,
    ) -> PyResult<Bound<'py, PyFlight>> {
        let outcome: String = outcome.extract()?;
        let outcome: OutcomeKind = serde_json::from_value(serde_json::Value::String(outcome))
            .map_err(|e| PyTypeError::new_err(format!("Flight state: outcome: {e}")))?;
        let summary = FlightSummary {
            outcome,
            collided,
            aero,
            duration,
            verdict,
        };
        Self::build(py, data, summary)
    }
}

/// Durations [s] of the moves: None, one number for all, or a sequence.
fn durations_arg(obj: Option<&Bound<'_, PyAny>>, moves: usize) -> PyResult<Option<Vec<f64>>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    if let Ok(x) = obj.extract::<f64>() {
        return Ok(Some(vec![x; moves]));
    }
    float_vector(obj, "durations").map(Some)
}

/// Flies waypoints (q1, q3, q7) with the closed loop of the scenario, from
/// a level hover at the first; returns the recorded flight, measured.
#[pyfunction]
#[pyo3(signature = (scenario, waypoints, *, durations=None, aero=true, hold_s=None))]
pub(crate) fn fly<'py>(
    py: Python<'py>,
    scenario: &Bound<'_, PyScenario>,
    waypoints: &Bound<'_, PyAny>,
    durations: Option<&Bound<'_, PyAny>>,
    aero: bool,
    hold_s: Option<f64>,
) -> PyResult<Bound<'py, PyFlight>> {
    let sc = scenario.get();
    if waypoints.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(
            "waypoints must be a sequence of (q1, q3, q7)",
        ));
    }
    let mut wps = Vec::new();
    for (i, w) in waypoints.try_iter()?.enumerate() {
        wps.push(vector::<3>(&w?, &format!("waypoints[{i}]"))?);
    }
    let moves = wps.len().saturating_sub(1);
    let req = FlightRequest {
        waypoints: wps,
        durations: durations_arg(durations, moves)?,
        aero,
        hold_s,
    };
    // Refuse bad input before the world (and its τ-map) is built.
    req.validate().map_err(|e| field_error(&e))?;
    let world = sc.world(py)?;
    let scn = &sc.scn;
    let exec = interruptible(py, |cancel| req.run(scn, world, Some(cancel)))?;
    PyFlight::new(py, exec)
}
