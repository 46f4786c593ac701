//! `plan` and the `Plan` it returns: a [`PlanRequest`] run by the core, kept
//! as its typed `plan.json` document ([`PlanDocument`]).

use std::str::FromStr;

use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use arslrm::params::{MAX_ENSEMBLE, MAX_ITERATIONS, MAX_SEED};
use arslrm::pipeline::{MAX_RISK_RUNS, MAX_THREADS};
use arslrm::report::json::ReferenceDoc;
use arslrm::{Hooks, PlanDocument, PlanRequest, PlannerKind, ReplayRequest, RiskRequest};

use crate::convert::{int_arg, json_to_py};
use crate::errors::{core_error, document_error, guarded, ArslrmError};
use crate::flight::{columns_first, PyFlight};
use crate::interrupt::interruptible;
use crate::record::PyRecord;
use crate::scenario::PyScenario;
use pyo3::pyclass_init::PyClassInitializer;

/// A typed result class of `arslrm_rs.results` (`Risk`, `Execution`).
fn result_class<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("arslrm_rs.results")?.getattr(name)
}

/// The sampled columns of the reference block, by name.
fn reference_columns_mut(r: &mut ReferenceDoc) -> [(&'static str, &mut Vec<f64>); 11] {
    r.columns_mut()
}

/// The document as nested dicts, the columns as numpy arrays copied from
/// the Rust vectors: they are taken out while the rest (segments, history,
/// measurements, ...) goes through serde, then put back.
fn document_dict<'py>(py: Python<'py>, doc: &mut PlanDocument) -> PyResult<Bound<'py, PyDict>> {
    let columns: Vec<Vec<f64>> = reference_columns_mut(&mut doc.reference)
        .into_iter()
        .map(|(_, c)| std::mem::take(c))
        .collect();
    let trace = doc.execution.as_mut().map(|e| std::mem::take(&mut e.trace));
    let value = serde_json::to_value(&*doc);
    for ((_, c), v) in reference_columns_mut(&mut doc.reference)
        .into_iter()
        .zip(columns)
    {
        *c = v;
    }
    if let (Some(e), Some(t)) = (doc.execution.as_mut(), trace) {
        e.trace = t;
    }
    let value = value.map_err(|e| ArslrmError::new_err(format!("internal error: {e}")))?;
    let d = json_to_py(py, &value)?.downcast_into::<PyDict>()?;
    let block = |name: &str| -> PyResult<Bound<'py, PyDict>> {
        d.get_item(name)?
            .ok_or_else(|| ArslrmError::new_err(format!("internal error: no {name}")))?
            .downcast_into::<PyDict>()
            .map_err(PyErr::from)
    };
    d.set_item(
        "reference",
        columns_first(py, doc.reference.columns(), &block("reference")?)?,
    )?;
    if let Some(e) = &doc.execution {
        let execution = columns_first(py, e.trace.columns(), &block("execution")?)?;
        d.set_item("execution", execution)?;
    }
    Ok(d)
}

/// A plan and (when solved and executed) its execution in the world with
/// aerodynamics: the `plan.json` document the CLI writes.
///
/// Its record is the document as dicts with numpy columns (built once).
#[pyclass(module = "arslrm_rs._core", name = "Plan", extends = PyRecord, frozen)]
pub(crate) struct PyPlan {
    doc: PlanDocument,
    /// The planner's tree edges `(parent, child)` in `(q1, q3, q7)`, when
    /// planned in this process (not part of plan.json).
    tree: Option<Vec<[[f64; 3]; 2]>>,
}

impl PyPlan {
    fn new(
        py: Python<'_>,
        mut doc: PlanDocument,
        tree: Option<Vec<[[f64; 3]; 2]>>,
    ) -> PyResult<Bound<'_, PyPlan>> {
        let data = document_dict(py, &mut doc)?;
        Bound::new(
            py,
            PyClassInitializer::from(PyRecord::new(data)).add_subclass(PyPlan { doc, tree }),
        )
    }
}

#[pymethods]
impl PyPlan {
    /// Reads a plan.json text (what to_json or the CLI wrote); raises DocumentError.
    #[staticmethod]
    #[pyo3(signature = (text, origin="<string>"))]
    fn from_json<'py>(py: Python<'py>, text: &str, origin: &str) -> PyResult<Bound<'py, PyPlan>> {
        let doc = guarded(|| Ok(py.allow_threads(|| PlanDocument::from_json(text, origin))))?
            .map_err(|e| document_error(py, &e))?;
        Self::new(py, doc, None)
    }

    /// The plan.json text (the CLI's file, byte for byte, for the same run).
    fn to_json(&self, py: Python<'_>) -> PyResult<String> {
        guarded(|| Ok(py.allow_threads(|| self.doc.to_json())))
    }

    /// Planner: "mp-arm", "mp-arm-da" or "mp-arm-ada".
    #[getter]
    fn planner(&self) -> &'static str {
        self.doc.planner.name()
    }
    /// Seed used.
    #[getter]
    fn seed(&self) -> u64 {
        self.doc.seed
    }
    /// Scenario name.
    #[getter]
    fn scenario(&self) -> &str {
        &self.doc.scenario
    }
    /// True when a path reaching the goal was found.
    #[getter]
    fn solved(&self) -> bool {
        self.doc.planning.solved
    }
    /// Cost CF of the chosen path (None without a solution).
    #[getter]
    fn cost(&self) -> Option<f64> {
        self.doc.planning.cost
    }
    /// How planning went: solved, status, stop, iterations, nodes, cost, waypoints, ...
    #[getter]
    fn planning<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        slf.as_super().get().require(slf.py(), "planning")
    }
    /// The reference: kind (`rest_to_rest` or `smooth`), t, q1, q3, q5, q7,
    /// v1, v3, v7, a1, a3, a7 (arrays), segments, knots, dt, k_end.
    #[getter]
    fn reference<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        slf.as_super().get().require(slf.py(), "reference")
    }
    /// The execution with aerodynamics (None when not executed), an
    /// `arslrm_rs.results.Execution`: every TRACE_COLUMNS array, the
    /// measurements, outcome, first_violation, divergence; item access as a dict.
    #[getter]
    fn execution<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        let block = slf.as_super().get().require(py, "execution")?;
        if block.is_none() {
            return Ok(block);
        }
        result_class(py, "Execution")?.call1((block,))
    }
    /// The planner's tree: float64 array of shape (n, 2, 3), edge i going
    /// from parent `tree[i, 0]` to child `tree[i, 1]`, both `(q1, q3, q7)`;
    /// None for a plan read from JSON.
    #[getter]
    fn tree<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(edges) = &self.tree else {
            return Ok(None);
        };
        let flat: Vec<f64> = edges.iter().flatten().flatten().copied().collect();
        let a = PyArray1::from_vec(py, flat).reshape([edges.len(), 2, 3])?;
        Ok(Some(a.into_any()))
    }
    /// The resolved scenario as TOML.
    #[getter]
    fn scenario_toml(&self) -> &str {
        &self.doc.scenario_toml
    }

    /// Flies the plan again from its embedded scenario (as `arslrm simulate`),
    /// or on purpose in the world of another `scenario` (as `simulate
    /// --scenario FILE`: the same step and start pose); `dt` flies it at a
    /// finer integration step (the plan's divided by a whole number, as
    /// `simulate --dt`), and `scheme` ("rk3" or "rk4", as `simulate
    /// --scheme`) by another Runge-Kutta scheme than the plan's, for
    /// checking the integration's accuracy.
    #[pyo3(signature = (*, aero=true, scenario=None, dt=None, scheme=None))]
    fn replay<'py>(
        &self,
        py: Python<'py>,
        aero: bool,
        scenario: Option<&Bound<'py, PyScenario>>,
        dt: Option<f64>,
        scheme: Option<&str>,
    ) -> PyResult<Bound<'py, PyFlight>> {
        let scheme = scheme
            .map(|s| s.parse::<arslrm::params::Scheme>())
            .transpose()
            .map_err(|m| crate::errors::field_error(&arslrm::FieldError::new("scheme", m)))?;
        let doc = self.doc.clone();
        let other = scenario.map(|s| {
            let s = s.get();
            (s.scn.clone(), s.origin.clone())
        });
        let exec = interruptible(py, move |cancel| {
            let mut req = ReplayRequest::new(doc, "plan", aero)?;
            if let Some((scn, origin)) = other {
                req = req.in_world(scn, &origin)?;
            }
            if let Some(dt) = dt {
                req = req.at_step(dt)?;
            }
            if let Some(s) = scheme {
                req = req.with_scheme(s);
            }
            req.run(Some(cancel))
        })?;
        PyFlight::new(py, exec)
    }

    /// The validated trajectory for a flight stack (as `arslrm export`),
    /// sampled at `rate` Hz in `frame` ("ned", "enu" or "plane"; the
    /// scenario's [frame] places the plane): a dict of numpy arrays, or a
    /// pandas DataFrame when `pandas` is true (None: when pandas imports).
    #[pyo3(signature = (*, rate=arslrm::export::DEFAULT_RATE_HZ, frame="ned", unsafe_ok=false, pandas=None))]
    fn trajectory<'py>(
        &self,
        py: Python<'py>,
        rate: f64,
        frame: &str,
        unsafe_ok: bool,
        pandas: Option<bool>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let which = arslrm::export::ColumnFrame::from_str(frame)
            .map_err(|m| crate::errors::field_error(&arslrm::FieldError::new("frame", m)))?;
        let doc = self.doc.clone();
        let cols = guarded(|| {
            Ok(py.allow_threads(|| {
                arslrm::export::Export::new(doc, "plan", unsafe_ok)?.columns(rate, which)
            }))
        })?
        .map_err(|e| crate::errors::export_error(py, &e))?;
        let d = PyDict::new(py);
        for (name, col) in cols {
            d.set_item(name, PyArray1::from_vec(py, col))?;
        }
        let want = match pandas {
            Some(w) => w,
            None => py.import("pandas").is_ok(),
        };
        if want {
            let pd = py.import("pandas")?;
            return pd.getattr("DataFrame")?.call1((d,));
        }
        Ok(d.into_any())
    }

    /// The file `arslrm export --format FORMAT` writes, as bytes: "px4"
    /// (CSV, or MCAP with `mcap`), "ros2" (MCAP), "poly" (JSON) or "csv".
    #[pyo3(signature = (format, *, rate=arslrm::export::DEFAULT_RATE_HZ, mcap=false, unsafe_ok=false))]
    fn export<'py>(
        &self,
        py: Python<'py>,
        format: &str,
        rate: f64,
        mcap: bool,
        unsafe_ok: bool,
    ) -> PyResult<Bound<'py, pyo3::types::PyBytes>> {
        let f = arslrm::export::Format::from_str(format)
            .map_err(|m| crate::errors::field_error(&arslrm::FieldError::new("format", m)))?;
        let doc = self.doc.clone();
        let bytes = guarded(|| {
            Ok(py.allow_threads(|| {
                arslrm::export::Export::new(doc, "plan", unsafe_ok)?.write(f, rate, mcap)
            }))
        })?
        .map_err(|e| crate::errors::export_error(py, &e))?;
        Ok(pyo3::types::PyBytes::new(py, &bytes))
    }

    /// The plan's risk (as `arslrm risk`): flown in `runs` perturbed worlds
    /// of its scenario's `[uncertainty]` (default 200): an `arslrm_rs.results.Risk`
    /// over the `risk.json` document (item access as a dict).
    #[pyo3(signature = (*, runs=None, seed=None, threads=None))]
    fn risk<'py>(
        &self,
        py: Python<'py>,
        runs: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        threads: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let doc = self.doc.clone();
        let runs = int_arg(runs, "runs", 1..=MAX_RISK_RUNS)?.unwrap_or(200);
        let seed = int_arg(seed, "seed", 0..=u64::MAX)?;
        let threads = int_arg(threads, "threads", 0..=MAX_THREADS as u64)?;
        let scenario = doc
            .scenario("plan")
            .map_err(|e| core_error(py, &e.into()))?;
        let req = RiskRequest {
            document: doc,
            scenario,
            runs,
            seed,
            threads,
        };
        req.validate().map_err(|e| core_error(py, &e))?;
        let report = interruptible(py, |cancel| req.run(Some(cancel), None))?;
        let value: serde_json::Value = serde_json::from_str(&report.to_json())
            .map_err(|e| ArslrmError::new_err(e.to_string()))?;
        result_class(py, "Risk")?.call1((json_to_py(py, &value)?,))
    }

    fn __repr__(&self) -> PyResult<String> {
        let cost = match self.doc.planning.cost {
            Some(c) => format!("{c:.2}"),
            None => "None".into(),
        };
        let execution = match &self.doc.execution {
            Some(e) => e.verdict(),
            None => "not executed".into(),
        };
        Ok(format!(
            "Plan(planner={:?}, seed={}, cost={cost}, execution: {execution})",
            self.doc.planner.name(),
            self.doc.seed
        ))
    }
    /// Pickling and `copy`: the plan.json text and the tree, rebuilt by
    /// `Plan._from_state`.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (String, Option<Vec<[[f64; 3]; 2]>>))> {
        let ctor = slf.get_type().getattr("_from_state")?;
        let me = slf.get();
        Ok((ctor, (me.to_json(py)?, me.tree.clone())))
    }

    /// Rebuilds a plan from what `__reduce__` gave (for pickle and copy).
    #[staticmethod]
    #[pyo3(signature = (text, tree))]
    fn _from_state<'py>(
        py: Python<'py>,
        text: &str,
        tree: Option<Vec<[[f64; 3]; 2]>>,
    ) -> PyResult<Bound<'py, PyPlan>> {
        let doc = guarded(|| Ok(py.allow_threads(|| PlanDocument::from_json(text, "<pickle>"))))?
            .map_err(|e| document_error(py, &e))?;
        Self::new(py, doc, tree)
    }
}

/// Plans the scenario with MP-ARM, -DA, -ADA or -RADA and (by default)
/// executes the plan in the world with aerodynamics.
#[pyfunction]
#[pyo3(signature = (scenario, *, planner="ada", seed=None, iterations=None, time_limit=None, threads=None, execute=true, ensemble=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn plan<'py>(
    py: Python<'py>,
    scenario: &Bound<'_, PyScenario>,
    planner: &str,
    seed: Option<&Bound<'_, PyAny>>,
    iterations: Option<&Bound<'_, PyAny>>,
    time_limit: Option<f64>,
    threads: Option<&Bound<'_, PyAny>>,
    execute: bool,
    ensemble: Option<&Bound<'_, PyAny>>,
) -> PyResult<Bound<'py, PyPlan>> {
    let kind = PlannerKind::from_str(planner).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let mut req = PlanRequest::new(scenario.get().scn.clone(), kind);
    req.seed = int_arg(seed, "planner.seed", 0..=MAX_SEED)?;
    req.iterations = int_arg(iterations, "planner.iterations", 1..=MAX_ITERATIONS as u64)?;
    req.time_limit_s = time_limit;
    req.threads = int_arg(threads, "threads", 0..=MAX_THREADS as u64)?;
    req.execute = execute;
    req.ensemble = int_arg(ensemble, "ensemble.members", 1..=MAX_ENSEMBLE as u64)?;
    // Refuse bad overrides before starting a thread.
    req.resolved().map_err(|e| core_error(py, &e))?;
    let doc = interruptible(py, |cancel| {
        let hooks = Hooks {
            cancel: Some(cancel),
            progress: None,
        };
        let run = req.run(&hooks)?;
        let tree = run.plan.tree_edges.iter().map(|&(a, b)| [a, b]).collect();
        Ok((run.document()?, tree))
    })?;
    PyPlan::new(py, doc.0, Some(doc.1))
}
