//! `Scenario`: a validated scenario file, with its world (τ-map included)
//! built once on first use and shared by every flight.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::OnceLock;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use arslrm::geometry::Footprint;
use arslrm::{Scenario, World};

use crate::convert::{finite, fixed, to_py};
use crate::errors::{guarded, panic_message, scenario_error, ArslrmError, SimulationError};
use crate::params::PyParams;

/// A validated planning problem (scenario file).
#[pyclass(module = "arslrm_rs._core", name = "Scenario", frozen)]
pub(crate) struct PyScenario {
    pub(crate) scn: Scenario,
    pub(crate) origin: String,
    world: OnceLock<World>,
}

impl PyScenario {
    fn from_core(scn: Scenario, origin: String) -> Self {
        Self {
            scn,
            origin,
            world: OnceLock::new(),
        }
    }

    /// The world of this scenario (built once, then shared).
    pub(crate) fn world(&self, py: Python<'_>) -> PyResult<&World> {
        if let Some(w) = self.world.get() {
            return Ok(w);
        }
        let built = py.allow_threads(|| {
            catch_unwind(AssertUnwindSafe(|| World::new(&self.scn)))
                .map_err(|p| panic_message(p.as_ref()))
        });
        let w = match built {
            Ok(Ok(w)) => w,
            Ok(Err(e)) => return Err(SimulationError::new_err(e.to_string())),
            Err(m) => {
                return Err(ArslrmError::new_err(format!(
                    "internal error (Rust panic): {m}"
                )))
            }
        };
        Ok(self.world.get_or_init(|| w))
    }

    fn footprint(&self, q: &Bound<'_, PyAny>) -> PyResult<Footprint> {
        let q = fixed::<4>(q, "q")?;
        Ok(Footprint::new(&self.scn.vehicle, &q))
    }
}

#[pymethods]
impl PyScenario {
    /// Reads and validates a scenario file; raises ScenarioError.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let origin = path.display().to_string();
        let r = guarded(|| Ok(Scenario::load(&path)))?;
        match r {
            Ok(s) => Ok(Self::from_core(s, origin)),
            Err(e) => Err(scenario_error(py, &e)),
        }
    }

    /// Parses and validates a scenario from TOML text; raises ScenarioError.
    #[staticmethod]
    #[pyo3(signature = (text, origin="<string>"))]
    fn from_toml(py: Python<'_>, text: &str, origin: &str) -> PyResult<Self> {
        let r = guarded(|| Ok(Scenario::from_toml_str(text, origin)))?;
        match r {
            Ok(s) => Ok(Self::from_core(s, origin.to_string())),
            Err(e) => Err(scenario_error(py, &e)),
        }
    }

    /// This scenario with fields replaced, named by their dotted paths in the
    /// file: `scn.with_values({"safety_margin": 0.25, "aero.k1": 6.2})`.
    /// Validated again as a file is; raises ScenarioError naming the field.
    #[pyo3(signature = (changes, origin=None))]
    fn with_values(
        &self,
        py: Python<'_>,
        changes: &Bound<'_, PyDict>,
        origin: Option<&str>,
    ) -> PyResult<Self> {
        let mut list = Vec::with_capacity(changes.len());
        for (k, v) in changes.iter() {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err("with_values: the keys are dotted field paths (str)")
            })?;
            list.push((key.clone(), toml_value(&v, &key)?));
        }
        let origin = origin.map_or_else(
            || match self.origin.ends_with(" (with_values)") {
                true => self.origin.clone(),
                false => format!("{} (with_values)", self.origin),
            },
            str::to_string,
        );
        let r = guarded(|| Ok(self.scn.with_changes(&list, &origin)))?;
        match r {
            Ok(s) => Ok(Self::from_core(s, origin)),
            Err(e) => Err(scenario_error(py, &e)),
        }
    }

    /// Scenario name.
    #[getter]
    fn name(&self) -> &str {
        &self.scn.name
    }
    /// Where the scenario was read from (file name or origin given to from_toml).
    #[getter]
    fn origin(&self) -> &str {
        &self.origin
    }
    /// Safety margin [m].
    #[getter]
    fn safety_margin(&self) -> f64 {
        self.scn.scene.safety_margin
    }
    /// Operational limits {"x": (min, max), "z": (min, max)} [m].
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let l = self.scn.scene.limits;
        let d = PyDict::new(py);
        d.set_item("x", (l.x[0], l.x[1]))?;
        d.set_item("z", (l.z[0], l.z[1]))?;
        Ok(d)
    }
    /// Obstacles: list of {"name": str, "polygon": [(x, z), ...]}.
    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for o in &self.scn.scene.obstacles {
            let d = PyDict::new(py);
            d.set_item("name", &o.name)?;
            let pts: Vec<(f64, f64)> = o.polygon.iter().map(|p| (p[0], p[1])).collect();
            d.set_item("polygon", pts)?;
            list.append(d)?;
        }
        Ok(list)
    }
    /// Start configuration (q1, q3, q7); the pitch starts at 0.
    #[getter]
    fn start(&self) -> (f64, f64, f64) {
        let s = self.scn.start;
        (s.q1, s.q3, s.q7)
    }
    /// Goal {"point": (x, z), "tolerance": float}.
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let g = self.scn.goal;
        let d = PyDict::new(py);
        d.set_item("point", (g.point[0], g.point[1]))?;
        d.set_item("tolerance", g.tolerance)?;
        Ok(d)
    }
    /// Vehicle parameters (a copy).
    #[getter]
    fn vehicle(&self) -> PyParams {
        PyParams {
            p: self.scn.vehicle,
        }
    }
    /// The [aero] table as a dict.
    #[getter]
    fn aero<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.scn.aero)
    }
    /// The [controller] table as a dict.
    #[getter]
    fn controller<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.scn.controller)
    }
    /// The [sim] table as a dict.
    #[getter]
    fn sim<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.scn.sim)
    }
    /// The [planner] table (the search settings) as a dict.
    #[getter]
    fn planner<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.scn.planner)
    }
    /// The [objective] table (the cost weights) as a dict.
    #[getter]
    fn objective<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.scn.planner.objective)
    }
    /// The [ensemble] table (MP-ARM-RADA's perturbed worlds) as a dict.
    #[getter]
    fn ensemble<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.scn.planner.ensemble)
    }

    /// The resolved scenario as TOML (every default written out).
    fn to_toml(&self) -> PyResult<String> {
        guarded(|| Ok(self.scn.to_toml_string()))
    }

    /// The tau-map over the limits: {"x": (nx,), "z": (nz,), "tau": (nz, nx)}, NaN where non-flyable.
    #[pyo3(signature = (*, aero=true))]
    fn tau_map<'py>(&self, py: Python<'py>, aero: bool) -> PyResult<Bound<'py, PyDict>> {
        let world = self.world(py)?;
        let (xs, zs, tau) = guarded(|| {
            let (xs, zs) = world.tau().nodes();
            let mut tau = Vec::with_capacity(xs.len() * zs.len());
            for z in &zs {
                for x in &xs {
                    tau.push(if aero {
                        let s = world.tau().sample([*x, *z]);
                        if s.non_flyable {
                            f64::NAN
                        } else {
                            s.tau
                        }
                    } else {
                        1.0
                    });
                }
            }
            Ok((xs, zs, tau))
        })?;
        let (nx, nz) = (xs.len(), zs.len());
        let tau = Array2::from_shape_vec((nz, nx), tau)
            .map_err(|e| ArslrmError::new_err(format!("internal error: {e}")))?;
        let d = PyDict::new(py);
        d.set_item("x", PyArray1::from_vec(py, xs))?;
        d.set_item("z", PyArray1::from_vec(py, zs))?;
        d.set_item("tau", tau.into_pyarray(py))?;
        Ok(d)
    }

    /// Exact tau at a rotor centre (x, z): {"tau", "tau_below", "tau_above", "non_flyable"}.
    fn tau_at<'py>(&self, py: Python<'py>, x: f64, z: f64) -> PyResult<Bound<'py, PyDict>> {
        let (x, z) = (finite(x, "x")?, finite(z, "z")?);
        let world = self.world(py)?;
        let s = guarded(|| Ok(world.tau().exact().sample([x, z])))?;
        let d = PyDict::new(py);
        d.set_item("tau", s.tau)?;
        d.set_item("tau_below", s.tau_below)?;
        d.set_item("tau_above", s.tau_above)?;
        d.set_item("non_flyable", s.non_flyable)?;
        Ok(d)
    }

    /// Distance [m] from the footprint at q = (q1, q3, q5, q7) to the nearest obstacle (inf without obstacles).
    fn clearance(&self, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        let fp = self.footprint(q)?;
        guarded(|| Ok(self.scn.scene.check(&fp).clearance.distance))
    }

    /// True when the footprint at q violates the safety margin or leaves the limits.
    fn is_collision(&self, q: &Bound<'_, PyAny>) -> PyResult<bool> {
        let fp = self.footprint(q)?;
        guarded(|| Ok(self.scn.scene.is_collision(&fp)))
    }

    /// MP-ARM's state check at q = (x, z, q7): the level footprint (pitch 0)
    /// keeps the margin and the limits (for an OMPL state validity checker).
    fn state_valid(&self, q: &Bound<'_, PyAny>) -> PyResult<bool> {
        let q = fixed::<3>(q, "q")?;
        guarded(|| Ok(arslrm::plan::geometric_state_valid(&self.scn, q)))
    }

    /// MP-ARM's edge check from a to b, each (x, z, q7): the level footprint
    /// at every pose between (the arm the short way) keeps the margin and the
    /// limits, certified as the planner checks its edges (for an OMPL motion validator).
    fn motion_valid(&self, a: &Bound<'_, PyAny>, b: &Bound<'_, PyAny>) -> PyResult<bool> {
        let a = fixed::<3>(a, "a")?;
        let b = fixed::<3>(b, "b")?;
        guarded(|| Ok(arslrm::plan::geometric_edge_valid(&self.scn, a, b)))
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, obstacles={}, origin={:?})",
            self.scn.name,
            self.scn.scene.obstacles.len(),
            self.origin
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String, String))> {
        let ctor = py
            .import("arslrm_rs._core")?
            .getattr("_scenario_from_toml")?;
        Ok((ctor, (self.to_toml()?, self.origin.clone())))
    }
}

/// Unpickling helper of Scenario.
#[pyfunction]
pub(crate) fn _scenario_from_toml(
    py: Python<'_>,
    text: &str,
    origin: &str,
) -> PyResult<PyScenario> {
    PyScenario::from_toml(py, text, origin)
}

/// A Python value as a TOML value: bool, int, float, str, or a list of them.
fn toml_value(v: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    use pyo3::types::{PyBool, PyFloat, PyInt, PyList, PyString, PyTuple};
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        let i: i64 = v.extract().map_err(|_| {
            PyValueError::new_err(format!("{key}: the integer does not fit in 64 bits"))
        })?;
        return Ok(toml::Value::Integer(i));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items = v
            .try_iter()?
            .map(|x| toml_value(&x?, key))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(items));
    }
    // numpy scalars (np.int64, np.bool_, np.float32) and arrays: their
    // Python equivalents, so that an integer stays an integer.
    if v.hasattr("dtype")? && v.hasattr("tolist")? {
        let native = v.call_method0("tolist")?;
        if !native.hasattr("dtype")? {
            return toml_value(&native, key);
        }
    }
    // other numbers (fractions, decimals)
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    Err(PyTypeError::new_err(format!(
        "{key}: a value must be a bool, int, float, str or list, got {}",
        v.get_type().name()?
    )))
}
