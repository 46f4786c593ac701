//! Python bindings of `arslrm` (the extension module `arslrm_rs._core`).
//!
//! Conventions shared by every binding:
//!
//! * No Rust panic crosses into Python: every body that calls into `arslrm`
//!   runs under [`std::panic::catch_unwind`] and a panic becomes
//!   `ArslrmError`.
//! * Numeric inputs are validated first: a NaN or an infinity raises
//!   `ValueError` naming the argument, and so does an array of the wrong
//!   length or shape.
//! * Long calls (`fly`, `plan`) run on a worker thread without the GIL while
//!   the calling thread polls for signals; Ctrl-C sets the cancel flag the
//!   core polls, waits for the worker to stop and re-raises
//!   `KeyboardInterrupt`.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::OnceLock;
use std::time::Duration;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyException, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use serde_json::Value;

use arslrm::aero::NoAero;
use arslrm::dynamics::{Inputs, Model, State};
use arslrm::geometry::Footprint;
use arslrm::params::VehicleParams;
use arslrm::plan::cost::CostModel;
use arslrm::plan::rrt_star::Hooks;
use arslrm::plan::{PlanStatus, PlannerKind};
use arslrm::scenario::{Scenario, ScenarioError as CoreScenarioError};
use arslrm::sim::{Outcome, PathReference, Segment, Trace};
use arslrm::world::World;

pyo3::create_exception!(
    arslrm_rs._core,
    ArslrmError,
    PyException,
    "Base class of every error raised by arslrm_rs (a Rust panic is reported as this class)."
);
pyo3::create_exception!(
    arslrm_rs._core,
    ScenarioError,
    ArslrmError,
    "A scenario file could not be read, parsed or validated; the message names file:line: field."
);
pyo3::create_exception!(
    arslrm_rs._core,
    SimulationError,
    ArslrmError,
    "The closed-loop simulator could not be assembled."
);
pyo3::create_exception!(
    arslrm_rs._core,
    PlanningError,
    ArslrmError,
    "The planner refused to start (invalid start pose or planner configuration)."
);

/// Longest flight `fly` records \[s of simulated time\] (memory: ~150 B per step).
const MAX_FLIGHT_S: f64 = 600.0;
/// How often the calling thread checks for signals during a long call.
const SIGNAL_POLL: Duration = Duration::from_millis(50);
/// Stack of the worker thread of a long call.
const WORKER_STACK: usize = 16 << 20;

// ---------------------------------------------------------------------------
// Panics, validation, conversions.

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    }
}

fn panic_error(payload: &(dyn std::any::Any + Send)) -> PyErr {
    ArslrmError::new_err(format!(
        "internal error (Rust panic): {}",
        panic_message(payload)
    ))
}

/// Runs `f`, turning a Rust panic into `ArslrmError`.
fn guarded<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => Err(panic_error(p.as_ref())),
    }
}

fn finite(v: f64, name: &str) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{name} must be a finite number, got {v}"
        )))
    }
}

fn positive(v: f64, name: &str) -> PyResult<f64> {
    finite(v, name)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{name} must be > 0, got {v}"
        )))
    }
}

/// A 1-D float vector from any sequence or array (length checked by the caller).
fn float_vector(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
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

/// Exactly `N` finite floats.
fn fixed<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; N]> {
    let v = float_vector(obj, name)?;
    let a: [f64; N] = v.as_slice().try_into().map_err(|_| {
        PyValueError::new_err(format!(
            "{name} must have length {N}, got length {}",
            v.len()
        ))
    })?;
    for (i, x) in a.iter().enumerate() {
        if !x.is_finite() {
            return Err(PyValueError::new_err(format!(
                "{name}[{i}] must be a finite number, got {x}"
            )));
        }
    }
    Ok(a)
}

fn array1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, v).into_any()
}

/// An integer argument in `[lo, hi]`; a float or a non-number is a TypeError.
fn int_arg(obj: &Bound<'_, PyAny>, name: &str, lo: i128, hi: i128) -> PyResult<i128> {
    let v: i128 = obj
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("{name} must be an integer")))?;
    if v < lo || v > hi {
        return Err(PyValueError::new_err(format!(
            "{name} must be in [{lo}, {hi}], got {v}"
        )));
    }
    Ok(v)
}

fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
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

fn scenario_error(py: Python<'_>, e: &CoreScenarioError) -> PyErr {
    let err = ScenarioError::new_err(e.to_string());
    let value = err.value(py);
    let (origin, field, line) = match e {
        CoreScenarioError::Io { path, .. } => (path.clone(), None, None),
        CoreScenarioError::Parse { origin, line, .. } => (origin.clone(), None, Some(*line)),
        CoreScenarioError::Invalid {
            origin,
            field,
            line,
            ..
        } => (origin.clone(), Some(field.clone()), *line),
    };
    // Best effort: the message alone is the contract.
    let _ = value.setattr("origin", origin);
    let _ = value.setattr("field", field);
    let _ = value.setattr("line", line);
    err
}

/// Runs `work` on a worker thread without the GIL; the calling thread checks
/// for signals every [`SIGNAL_POLL`]. On an exception from a signal handler
/// (Ctrl-C: `KeyboardInterrupt`) it sets `cancel`, waits for the worker to
/// stop and returns that exception.
fn interruptible<T: Send>(
    py: Python<'_>,
    cancel: &AtomicBool,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    std::thread::scope(|s| {
        let (tx, rx) = mpsc::channel::<()>();
        let handle = std::thread::Builder::new()
            .name("arslrm-worker".into())
            .stack_size(WORKER_STACK)
            .spawn_scoped(s, move || {
                let r = work();
                let _ = tx.send(());
                r
            })
            .map_err(|e| ArslrmError::new_err(format!("cannot start a worker thread: {e}")))?;
        let mut rx = rx;
        let mut interrupted: Option<PyErr> = None;
        loop {
            let (r, back) = py.allow_threads(move || {
                let r = rx.recv_timeout(SIGNAL_POLL);
                (r, rx)
            });
            rx = back;
            match r {
                Ok(()) | Err(mpsc::RecvTimeoutError::Disconnected) => break,
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if interrupted.is_none() {
                        if let Err(e) = py.check_signals() {
                            cancel.store(true, Ordering::SeqCst);
                            interrupted = Some(e);
                        }
                    }
                }
            }
        }
        let joined = py.allow_threads(|| handle.join());
        if let Some(e) = interrupted {
            return Err(e);
        }
        joined.map_err(|p| panic_error(p.as_ref()))
    })
}

// ---------------------------------------------------------------------------
// Params.

const PARAM_NAMES: [&str; 13] = [
    "m_a", "i_a", "m_b", "lambda_b", "i_b", "m_e", "w", "h", "d1", "d3", "r", "l_b", "g",
];

fn param_slot<'a>(p: &'a mut VehicleParams, name: &str) -> Option<&'a mut f64> {
    Some(match name {
        "m_a" => &mut p.m_a,
        "i_a" => &mut p.i_a,
        "m_b" => &mut p.m_b,
        "lambda_b" => &mut p.lambda_b,
        "i_b" => &mut p.i_b,
        "m_e" => &mut p.m_e,
        "w" => &mut p.w,
        "h" => &mut p.h,
        "d1" => &mut p.d1,
        "d3" => &mut p.d3,
        "r" => &mut p.r,
        "l_b" => &mut p.l_b,
        "g" => &mut p.g,
        _ => return None,
    })
}

fn param_values(p: &VehicleParams) -> [f64; 13] {
    [
        p.m_a, p.i_a, p.m_b, p.lambda_b, p.i_b, p.m_e, p.w, p.h, p.d1, p.d3, p.r, p.l_b, p.g,
    ]
}

fn validate_params(p: &VehicleParams) -> PyResult<()> {
    p.validate()
        .map_err(|(field, message)| PyValueError::new_err(format!("{field}: {message}")))
}

/// Physical parameters of the vehicle (Table 1 of the paper), SI units.
#[pyclass(module = "arslrm_rs._core", name = "Params", eq)]
#[derive(Clone, PartialEq)]
struct PyParams {
    p: VehicleParams,
}

impl PyParams {
    fn set(&mut self, name: &str, v: f64) -> PyResult<()> {
        let mut p = self.p;
        if let Some(slot) = param_slot(&mut p, name) {
            *slot = v;
        }
        validate_params(&p)?;
        self.p = p;
        Ok(())
    }
}

#[pymethods]
impl PyParams {
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn new(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut p = VehicleParams::default();
        if let Some(kw) = kwargs {
            for (k, v) in kw.iter() {
                let key: String = k.extract()?;
                let Some(slot) = param_slot(&mut p, &key) else {
                    return Err(PyTypeError::new_err(format!(
                        "Params() got an unexpected keyword argument '{key}' (known: {})",
                        PARAM_NAMES.join(", ")
                    )));
                };
                *slot = v.extract::<f64>().map_err(|_| {
                    PyTypeError::new_err(format!("Params(): {key} must be a number"))
                })?;
            }
        }
        validate_params(&p)?;
        Ok(Self { p })
    }

    /// UAV mass [kg].
    #[getter]
    fn m_a(&self) -> f64 {
        self.p.m_a
    }
    #[setter]
    fn set_m_a(&mut self, v: f64) -> PyResult<()> {
        self.set("m_a", v)
    }
    /// UAV pitch moment of inertia [kg m^2].
    #[getter]
    fn i_a(&self) -> f64 {
        self.p.i_a
    }
    #[setter]
    fn set_i_a(&mut self, v: f64) -> PyResult<()> {
        self.set("i_a", v)
    }
    /// Arm mass [kg].
    #[getter]
    fn m_b(&self) -> f64 {
        self.p.m_b
    }
    #[setter]
    fn set_m_b(&mut self, v: f64) -> PyResult<()> {
        self.set("m_b", v)
    }
    /// Arm centre of mass as a fraction of l_b.
    #[getter]
    fn lambda_b(&self) -> f64 {
        self.p.lambda_b
    }
    #[setter]
    fn set_lambda_b(&mut self, v: f64) -> PyResult<()> {
        self.set("lambda_b", v)
    }
    /// Arm moment of inertia about its centre of mass [kg m^2].
    #[getter]
    fn i_b(&self) -> f64 {
        self.p.i_b
    }
    #[setter]
    fn set_i_b(&mut self, v: f64) -> PyResult<()> {
        self.set("i_b", v)
    }
    /// End-effector point mass [kg].
    #[getter]
    fn m_e(&self) -> f64 {
        self.p.m_e
    }
    #[setter]
    fn set_m_e(&mut self, v: f64) -> PyResult<()> {
        self.set("m_e", v)
    }
    /// Body box width [m].
    #[getter]
    fn w(&self) -> f64 {
        self.p.w
    }
    #[setter]
    fn set_w(&mut self, v: f64) -> PyResult<()> {
        self.set("w", v)
    }
    /// Body box height [m].
    #[getter]
    fn h(&self) -> f64 {
        self.p.h
    }
    #[setter]
    fn set_h(&mut self, v: f64) -> PyResult<()> {
        self.set("h", v)
    }
    /// Longitudinal rotor offset [m].
    #[getter]
    fn d1(&self) -> f64 {
        self.p.d1
    }
    #[setter]
    fn set_d1(&mut self, v: f64) -> PyResult<()> {
        self.set("d1", v)
    }
    /// Vertical rotor offset [m].
    #[getter]
    fn d3(&self) -> f64 {
        self.p.d3
    }
    #[setter]
    fn set_d3(&mut self, v: f64) -> PyResult<()> {
        self.set("d3", v)
    }
    /// Rotor radius R [m].
    #[getter]
    fn r(&self) -> f64 {
        self.p.r
    }
    #[setter]
    fn set_r(&mut self, v: f64) -> PyResult<()> {
        self.set("r", v)
    }
    /// Arm length [m].
    #[getter]
    fn l_b(&self) -> f64 {
        self.p.l_b
    }
    #[setter]
    fn set_l_b(&mut self, v: f64) -> PyResult<()> {
        self.set("l_b", v)
    }
    /// Gravity acceleration [m/s^2].
    #[getter]
    fn g(&self) -> f64 {
        self.p.g
    }
    #[setter]
    fn set_g(&mut self, v: f64) -> PyResult<()> {
        self.set("g", v)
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
    /// The parameters as a dict of floats.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in PARAM_NAMES.iter().zip(param_values(&self.p)) {
            d.set_item(k, v)?;
        }
        Ok(d)
    }
    fn __repr__(&self) -> String {
        let body: Vec<String> = PARAM_NAMES
            .iter()
            .zip(param_values(&self.p))
            .map(|(k, v)| format!("{k}={v:?}"))
            .collect();
        format!("Params({})", body.join(", "))
    }
    fn __getnewargs_ex__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        Ok((PyTuple::empty(py), self.to_dict(py)?))
    }
}

fn params_or_default(params: Option<&PyParams>) -> VehicleParams {
    params.map_or_else(VehicleParams::default, |p| p.p)
}

// ---------------------------------------------------------------------------
// Model.

/// The equations of motion (eq. 3-5) of a vehicle.
#[pyclass(module = "arslrm_rs._core", name = "Model", frozen)]
struct PyModel {
    m: Model,
}

fn inputs(f3: f64, t2: f64, t7: f64) -> PyResult<Inputs> {
    Ok(Inputs {
        f3: finite(f3, "f3")?,
        t2: finite(t2, "t2")?,
        t7: finite(t7, "t7")?,
    })
}

#[pymethods]
impl PyModel {
    #[new]
    #[pyo3(signature = (params=None))]
    fn new(params: Option<PyRef<'_, PyParams>>) -> PyResult<Self> {
        let p = params_or_default(params.as_deref());
        validate_params(&p)?;
        guarded(|| Ok(Self { m: Model::new(p) }))
    }

    /// The parameters of this model (a copy).
    #[getter]
    fn params(&self) -> PyParams {
        PyParams { p: self.m.params }
    }

    /// Mass matrix A(q) of eq. (4), a 4x4 float64 array.
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = fixed::<4>(q, "q")?;
        let a = guarded(|| Ok(self.m.mass_matrix(&q)))?;
        let mut v = Vec::with_capacity(16);
        for i in 0..4 {
            for j in 0..4 {
                v.push(a[(i, j)]);
            }
        }
        let arr = Array2::from_shape_vec((4, 4), v)
            .map_err(|e| ArslrmError::new_err(format!("internal error: {e}")))?;
        Ok(arr.into_pyarray(py).into_any())
    }

    /// Forcing vector B(q, u, F3, T2, T7) of eq. (5), shape (4,).
    fn forcing<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        f3: f64,
        t2: f64,
        t7: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (q, u) = (fixed::<4>(q, "q")?, fixed::<4>(u, "u")?);
        let inp = inputs(f3, t2, t7)?;
        let b = guarded(|| Ok(self.m.forcing(&q, &u, &inp)))?;
        Ok(array1(py, &b))
    }

    /// Generalized accelerations A^-1 B (eq. 3), shape (4,).
    fn accelerations<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        f3: f64,
        t2: f64,
        t7: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (q, u) = (fixed::<4>(q, "q")?, fixed::<4>(u, "u")?);
        let inp = inputs(f3, t2, t7)?;
        let a = guarded(|| Ok(self.m.accelerations(&q, &u, &inp)))?;
        Ok(array1(py, &a))
    }

    /// Total mechanical energy [J].
    fn energy(&self, q: &Bound<'_, PyAny>, u: &Bound<'_, PyAny>) -> PyResult<f64> {
        let (q, u) = (fixed::<4>(q, "q")?, fixed::<4>(u, "u")?);
        guarded(|| Ok(self.m.energy(&State { q, u })))
    }

    /// Kinetic energy 1/2 u^T A u [J].
    fn kinetic_energy(&self, q: &Bound<'_, PyAny>, u: &Bound<'_, PyAny>) -> PyResult<f64> {
        let (q, u) = (fixed::<4>(q, "q")?, fixed::<4>(u, "u")?);
        guarded(|| Ok(self.m.kinetic_energy(&q, &u)))
    }

    /// Potential energy [J].
    fn potential_energy(&self, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        let q = fixed::<4>(q, "q")?;
        guarded(|| Ok(self.m.potential_energy(&q)))
    }

    /// Inputs (f3, t2, t7) that hold the vehicle still, level, with the arm at absolute angle theta.
    fn hover_inputs(&self, theta: f64) -> PyResult<(f64, f64, f64)> {
        let theta = finite(theta, "theta")?;
        let i = guarded(|| Ok(self.m.hover_inputs(theta)))?;
        Ok((i.f3, i.t2, i.t7))
    }

    /// One classical RK4 step of length dt with the inputs held: returns (q, u).
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        f3: f64,
        t2: f64,
        t7: f64,
        dt: f64,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (q, u) = (fixed::<4>(q, "q")?, fixed::<4>(u, "u")?);
        let inp = inputs(f3, t2, t7)?;
        let dt = positive(dt, "dt")?;
        let s = guarded(|| Ok(self.m.rk4_step(&State { q, u }, &inp, dt)))?;
        Ok((array1(py, &s.q), array1(py, &s.u)))
    }

    fn __repr__(&self) -> String {
        format!("Model({})", PyParams { p: self.m.params }.__repr__())
    }
}

// ---------------------------------------------------------------------------
// Geometry and aerodynamics.

/// Rotor centres ((xL, zL), (xR, zR)) of eq. (11).
#[pyfunction]
#[pyo3(signature = (q, params=None))]
#[allow(clippy::type_complexity)]
fn rotor_positions(
    q: &Bound<'_, PyAny>,
    params: Option<PyRef<'_, PyParams>>,
) -> PyResult<((f64, f64), (f64, f64))> {
    let q = fixed::<4>(q, "q")?;
    let p = params_or_default(params.as_deref());
    let (l, r) = guarded(|| Ok(arslrm::geometry::rotor_positions(&p, &q)))?;
    Ok(((l[0], l[1]), (r[0], r[1])))
}

/// End-effector position (x, z).
#[pyfunction]
#[pyo3(signature = (q, params=None))]
fn end_effector(q: &Bound<'_, PyAny>, params: Option<PyRef<'_, PyParams>>) -> PyResult<(f64, f64)> {
    let q = fixed::<4>(q, "q")?;
    let p = params_or_default(params.as_deref());
    let e = guarded(|| Ok(arslrm::geometry::end_effector(&p, &q)))?;
    Ok((e[0], e[1]))
}

/// Ground effect, eq. (8): z = distance to the surface below [m], r = rotor radius [m].
#[pyfunction]
fn tau_ground(z: f64, r: f64) -> PyResult<f64> {
    let z = positive(z, "z")?;
    let r = positive(r, "r")?;
    let t = guarded(|| Ok(arslrm::aero::models::tau_ground(z, r)))?;
    if !t.is_finite() {
        return Err(PyValueError::new_err(format!(
            "non-flyable point: eq. (8) is singular for z <= R/4 = {} m, got z = {z} m",
            arslrm::aero::models::ground_singular_distance(r)
        )));
    }
    Ok(t)
}

/// Ceiling effect, eq. (9), in metres: z = distance to the surface above, k2 in metres.
#[pyfunction]
#[pyo3(signature = (z, r, k1=6.924, k2=0.03782))]
fn tau_ceiling(z: f64, r: f64, k1: f64, k2: f64) -> PyResult<f64> {
    let z = positive(z, "z")?;
    let r = positive(r, "r")?;
    let k1 = positive(k1, "k1")?;
    let k2 = finite(k2, "k2")?;
    if k2 < 0.0 {
        return Err(PyValueError::new_err(format!("k2 must be >= 0, got {k2}")));
    }
    let t = guarded(|| Ok(arslrm::aero::models::tau_ceiling(z, r, k1, k2)))?;
    if !t.is_finite() {
        return Err(PyValueError::new_err(format!(
            "non-flyable point: eq. (9) is singular for z <= R/sqrt(k1) - k2 = {} m, got z = {z} m",
            arslrm::aero::models::ceiling_singular_distance(r, k1, k2)
        )));
    }
    Ok(t)
}

/// Wraps an angle to (-pi, pi].
#[pyfunction]
fn wrap_angle(a: f64) -> PyResult<f64> {
    let a = finite(a, "a")?;
    guarded(|| Ok(arslrm::control::wrap_angle(a)))
}

/// Splits (F3, T2) into the side thrusts (F_L, F_R) by inverting eq. (10).
#[pyfunction]
fn aero_split(f3: f64, t2: f64, d1: f64) -> PyResult<(f64, f64)> {
    let (f3, t2, d1) = (finite(f3, "f3")?, finite(t2, "t2")?, positive(d1, "d1")?);
    guarded(|| Ok(arslrm::aero::block::split(f3, t2, d1)))
}

/// Eq. (10) + (12): the (F3, T2) the plant receives when the rotors see tau_l, tau_r.
#[pyfunction]
fn aero_apply(f3: f64, t2: f64, tau_l: f64, tau_r: f64, d1: f64) -> PyResult<(f64, f64)> {
    let (f3, t2) = (finite(f3, "f3")?, finite(t2, "t2")?);
    let (tau_l, tau_r) = (finite(tau_l, "tau_l")?, finite(tau_r, "tau_r")?);
    let d1 = positive(d1, "d1")?;
    guarded(|| Ok(arslrm::aero::block::apply(f3, t2, tau_l, tau_r, d1)))
}

// ---------------------------------------------------------------------------
// Scenario.

/// A validated planning problem (scenario file).
#[pyclass(module = "arslrm_rs._core", name = "Scenario", frozen)]
struct PyScenario {
    scn: Scenario,
    origin: String,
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
    fn world(&self, py: Python<'_>) -> PyResult<&World> {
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

fn serde_dict<'py>(
    py: Python<'py>,
    v: Result<Value, serde_json::Error>,
) -> PyResult<Bound<'py, PyAny>> {
    let v = v.map_err(|e| ArslrmError::new_err(e.to_string()))?;
    json_to_py(py, &v)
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
        serde_dict(py, serde_json::to_value(self.scn.aero))
    }
    /// The [controller] table as a dict.
    #[getter]
    fn controller<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serde_dict(py, serde_json::to_value(self.scn.controller))
    }
    /// The [sim] table as a dict.
    #[getter]
    fn sim<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serde_dict(py, serde_json::to_value(self.scn.sim))
    }
    /// The [planner] table as a dict.
    #[getter]
    fn planner<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serde_dict(py, serde_json::to_value(self.scn.planner))
    }

    /// The resolved scenario as TOML (every default written out).
    fn to_toml(&self) -> PyResult<String> {
        guarded(|| Ok(self.scn.to_toml_string()))
    }

    /// The tau-map over the limits: {"x": (nx,), "z": (nz,), "tau": (nz, nx)}, NaN where non-flyable.
    #[pyo3(signature = (aero=true))]
    fn tau_map<'py>(&self, py: Python<'py>, aero: bool) -> PyResult<Bound<'py, PyDict>> {
        let world = self.world(py)?;
        let (xs, zs, tau) = guarded(|| {
            let (xs, zs) = world.tau.nodes();
            let mut tau = Vec::with_capacity(xs.len() * zs.len());
            for z in &zs {
                for x in &xs {
                    tau.push(if aero {
                        let s = world.tau.sample([*x, *z]);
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
        let s = guarded(|| Ok(world.tau.exact().sample([x, z])))?;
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
fn _scenario_from_toml(py: Python<'_>, text: &str, origin: &str) -> PyResult<PyScenario> {
    PyScenario::from_toml(py, text, origin)
}

// ---------------------------------------------------------------------------
// Flights.

fn outcome_name(o: &Outcome) -> &'static str {
    match o {
        Outcome::Completed => "completed",
        Outcome::Collision(_) => "collision",
        Outcome::Divergence { .. } => "divergence",
        Outcome::Cancelled { .. } => "cancelled",
    }
}

/// Trace columns (and pitch_ref) as numpy arrays into `d`.
fn trace_into(py: Python<'_>, d: &Bound<'_, PyDict>, tr: &Trace) -> PyResult<()> {
    for c in Trace::COLUMNS {
        d.set_item(c, array1(py, tr.column(c).unwrap_or(&[])))?;
    }
    d.set_item("pitch_ref", array1(py, &tr.pitch_ref))?;
    Ok(())
}

fn outcome_into(
    py: Python<'_>,
    d: &Bound<'_, PyDict>,
    scn: &Scenario,
    o: &Outcome,
) -> PyResult<()> {
    d.set_item("outcome", outcome_name(o))?;
    match o {
        Outcome::Collision(v) => {
            let vd = PyDict::new(py);
            vd.set_item("t", v.t)?;
            vd.set_item("q", (v.q[0], v.q[1], v.q[2], v.q[3]))?;
            vd.set_item("clearance", v.clearance)?;
            vd.set_item(
                "obstacle",
                v.obstacle
                    .and_then(|i| scn.scene.obstacles.get(i))
                    .map(|o| o.name.clone()),
            )?;
            vd.set_item("out_of_limits", v.out_of_limits)?;
            d.set_item("violation", vd)?;
        }
        _ => d.set_item("violation", py.None())?,
    }
    match o {
        Outcome::Divergence { t, reason } => {
            let dd = PyDict::new(py);
            dd.set_item("t", *t)?;
            dd.set_item("reason", *reason)?;
            d.set_item("divergence", dd)?;
        }
        _ => d.set_item("divergence", py.None())?,
    }
    Ok(())
}

/// Durations [s] of the moves: None, one number for all, or one per move.
fn durations_arg(obj: Option<&Bound<'_, PyAny>>, moves: usize) -> PyResult<Option<Vec<f64>>> {
    let Some(obj) = obj else { return Ok(None) };
    if obj.is_none() {
        return Ok(None);
    }
    let v = if let Ok(x) = obj.extract::<f64>() {
        vec![x; moves]
    } else {
        float_vector(obj, "durations")?
    };
    if v.len() != moves {
        return Err(PyValueError::new_err(format!(
            "durations must have one entry per move (len(waypoints) - 1 = {moves}), got {}",
            v.len()
        )));
    }
    for (i, d) in v.iter().enumerate() {
        positive(*d, &format!("durations[{i}]"))?;
    }
    Ok(Some(v))
}

/// Flies a sequence of waypoints (q1, q3, q7) with the closed loop of the
/// scenario; returns the recorded columns and how the flight ended.
#[pyfunction]
#[pyo3(signature = (scenario, waypoints, durations=None, aero=true, hold_s=None))]
fn fly<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyScenario>,
    waypoints: &Bound<'py, PyAny>,
    durations: Option<&Bound<'py, PyAny>>,
    aero: bool,
    hold_s: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let sc = scenario.get();
    // Waypoints.
    if waypoints.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(
            "waypoints must be a sequence of (q1, q3, q7)",
        ));
    }
    let mut wps: Vec<[f64; 3]> = Vec::new();
    for (i, w) in waypoints.try_iter()?.enumerate() {
        wps.push(fixed::<3>(&w?, &format!("waypoints[{i}]"))?);
    }
    if wps.is_empty() {
        return Err(PyValueError::new_err(
            "waypoints must hold at least one (q1, q3, q7)",
        ));
    }
    let durations = durations_arg(durations, wps.len() - 1)?;
    let hold_s = match hold_s {
        Some(h) => {
            let h = finite(h, "hold_s")?;
            if h < 0.0 {
                return Err(PyValueError::new_err(format!(
                    "hold_s must be >= 0, got {h}"
                )));
            }
            h
        }
        None => sc.scn.sim.hold_s,
    };
    let base = sc.world(py)?;
    let scn = &sc.scn;
    let (mut world, reference, k_total) = guarded(|| {
        let dt = base.sim.dt;
        let ctrl_every = base
            .simulator(&NoAero)
            .map_err(|e| SimulationError::new_err(e.to_string()))?
            .ctrl_every();
        let cost = CostModel::new(&base.model, &scn.planner, dt, ctrl_every);
        let mut segments = Vec::with_capacity(wps.len());
        let mut k = 0u64;
        for (i, pair) in wps.windows(2).enumerate() {
            let (a, b) = (pair[0], pair[1]);
            // The arm moves literally from a[2] to b[2] (no wrapping).
            let delta = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let n = match &durations {
                Some(d) => {
                    let steps = (d[i] / dt).round().max(1.0);
                    if steps > MAX_FLIGHT_S / dt {
                        return Err(PyValueError::new_err(format!(
                            "durations[{i}] = {} s is longer than the {MAX_FLIGHT_S} s a flight may last",
                            d[i]
                        )));
                    }
                    let periods = (steps as u64).div_ceil(ctrl_every);
                    periods.max(1) * ctrl_every
                }
                None => cost.steps(&delta),
            };
            segments.push(Segment {
                k0: k,
                n,
                from: a,
                delta,
            });
            k += n;
        }
        let k_motion = k;
        if segments.is_empty() {
            // A hover: one still segment (the reference holds its end).
            segments.push(Segment {
                k0: 0,
                n: ctrl_every,
                from: wps[0],
                delta: [0.0; 3],
            });
        }
        let k_total = k_motion + (hold_s / dt).round() as u64;
        if k_total as f64 * dt > MAX_FLIGHT_S {
            return Err(PyValueError::new_err(format!(
                "the flight would last {} s, more than the {MAX_FLIGHT_S} s allowed",
                k_total as f64 * dt
            )));
        }
        let reference = PathReference { dt, segments };
        Ok((base.clone(), reference, k_total))
    })?;
    world.start = wps[0];
    let cancel = AtomicBool::new(false);
    let flight = interruptible(py, &cancel, || {
        catch_unwind(AssertUnwindSafe(|| {
            world.fly(&reference, k_total, aero, Some(&cancel))
        }))
    })?;
    let flight = match flight {
        Ok(Ok(f)) => f,
        Ok(Err(e)) => return Err(SimulationError::new_err(e.to_string())),
        Err(p) => return Err(panic_error(p.as_ref())),
    };
    let d = PyDict::new(py);
    trace_into(py, &d, &flight.trace)?;
    outcome_into(py, &d, scn, &flight.outcome)?;
    Ok(d)
}

fn planner_kind(s: &str) -> PyResult<PlannerKind> {
    match s.to_ascii_lowercase().as_str() {
        "mp-arm" | "mparm" | "mp_arm" => Ok(PlannerKind::MpArm),
        "da" | "mp-arm-da" => Ok(PlannerKind::Da),
        "ada" | "mp-arm-ada" => Ok(PlannerKind::Ada),
        _ => Err(PyValueError::new_err(format!(
            "unknown planner {s:?}: expected \"mp-arm\", \"da\" (\"mp-arm-da\") or \"ada\" (\"mp-arm-ada\")"
        ))),
    }
}

/// Plans the scenario with MP-ARM, -DA or -ADA and (by default) executes the
/// plan in the world with aerodynamics; returns the plan.json document with
/// the reference and execution columns as numpy arrays.
#[pyfunction]
#[pyo3(signature = (scenario, planner="ada", seed=None, iterations=None, time_limit=None, threads=None, execute=true))]
#[allow(clippy::too_many_arguments)]
fn plan<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyScenario>,
    planner: &str,
    seed: Option<&Bound<'py, PyAny>>,
    iterations: Option<&Bound<'py, PyAny>>,
    time_limit: Option<f64>,
    threads: Option<&Bound<'py, PyAny>>,
    execute: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let kind = planner_kind(planner)?;
    let mut scn = scenario.get().scn.clone();
    if let Some(s) = seed.filter(|s| !s.is_none()) {
        // plan.json embeds the scenario as TOML, whose integers are i64.
        scn.planner.seed = int_arg(s, "seed", 0, i64::MAX as i128)? as u64;
    }
    if let Some(n) = iterations.filter(|s| !s.is_none()) {
        scn.planner.iterations = int_arg(n, "iterations", 1, 10_000_000)? as usize;
    }
    if let Some(t) = time_limit {
        scn.planner.time_limit_s = positive(t, "time_limit")?;
        if t > 1e6 {
            return Err(PyValueError::new_err(format!(
                "time_limit must be at most 1e6 s, got {t}"
            )));
        }
    }
    let threads = match threads.filter(|s| !s.is_none()) {
        Some(t) => Some(int_arg(t, "threads", 1, 1024)? as usize),
        None => None,
    };
    let cancel = AtomicBool::new(false);
    let scn_ref = &scn;
    let cancel_ref = &cancel;
    let work = move || -> Result<_, PyErrLater> {
        let hooks = Hooks {
            cancel: Some(cancel_ref),
            progress: None,
        };
        let planned = match threads {
            Some(n) => {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| {
                        PyErrLater::Arslrm(format!("cannot start the worker threads: {e}"))
                    })?;
                pool.install(|| arslrm::plan::plan_scenario(scn_ref, kind, &hooks))
            }
            None => arslrm::plan::plan_scenario(scn_ref, kind, &hooks),
        };
        let (world, result) = planned.map_err(|e| match e {
            arslrm::plan::PlanError::Sim(s) => PyErrLater::Simulation(s.to_string()),
            other => PyErrLater::Planning(other.to_string()),
        })?;
        let exec = if execute && result.status == PlanStatus::Solved {
            Some(
                arslrm::plan::execute::execute(
                    &world,
                    &result,
                    scn_ref.goal.point,
                    true,
                    Some(cancel_ref),
                )
                .map_err(|e| PyErrLater::Simulation(e.to_string()))?,
            )
        } else {
            None
        };
        let doc = arslrm::report::plan_json(scn_ref, &result, exec.as_ref());
        Ok((result, exec, doc))
    };
    let out = interruptible(py, &cancel, || catch_unwind(AssertUnwindSafe(work)))?;
    let (result, exec, mut doc) = match out {
        Ok(r) => r.map_err(PyErrLater::into_py)?,
        Err(p) => return Err(panic_error(p.as_ref())),
    };
    // Columns go to numpy straight from the Rust data (exact, inf kept).
    let ref_cols = ["t", "q1", "q3", "q5", "q7"];
    if let Some(r) = doc.get_mut("reference").and_then(Value::as_object_mut) {
        for c in ref_cols {
            r.remove(c);
        }
    }
    let exec_cols: Vec<&str> = Trace::COLUMNS
        .iter()
        .copied()
        .chain(std::iter::once("pitch_ref"))
        .collect();
    if let Some(e) = doc.get_mut("execution").and_then(Value::as_object_mut) {
        for c in &exec_cols {
            e.remove(*c);
        }
    }
    let d = json_to_py(py, &doc)?.downcast_into::<PyDict>()?;
    if let Some(r) = d.get_item("reference")? {
        let r = r.downcast_into::<PyDict>()?;
        let (t, cols) = guarded(|| {
            Ok(arslrm::report::reference_columns(
                &result.reference,
                result.k_end,
                1,
            ))
        })?;
        r.set_item("t", PyArray1::from_vec(py, t))?;
        for (name, c) in ref_cols[1..].iter().zip(cols) {
            r.set_item(*name, PyArray1::from_vec(py, c))?;
        }
    }
    if let Some(ex) = &exec {
        if let Some(e) = d.get_item("execution")? {
            let e = e.downcast_into::<PyDict>()?;
            trace_into(py, &e, &ex.flight.trace)?;
            e.set_item("outcome", outcome_name(&ex.flight.outcome))?;
        }
    }
    Ok(d)
}

/// An error made on a worker thread, raised once back with the GIL.
enum PyErrLater {
    Arslrm(String),
    Simulation(String),
    Planning(String),
}

impl PyErrLater {
    fn into_py(self) -> PyErr {
        match self {
            PyErrLater::Arslrm(m) => ArslrmError::new_err(m),
            PyErrLater::Simulation(m) => SimulationError::new_err(m),
            PyErrLater::Planning(m) => PlanningError::new_err(m),
        }
    }
}

// ---------------------------------------------------------------------------
// The module.

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("ArslrmError", py.get_type::<ArslrmError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("PlanningError", py.get_type::<PlanningError>())?;
    m.add_class::<PyParams>()?;
    m.add_class::<PyModel>()?;
    m.add_class::<PyScenario>()?;
    m.add_function(wrap_pyfunction!(rotor_positions, m)?)?;
    m.add_function(wrap_pyfunction!(end_effector, m)?)?;
    m.add_function(wrap_pyfunction!(tau_ground, m)?)?;
    m.add_function(wrap_pyfunction!(tau_ceiling, m)?)?;
    m.add_function(wrap_pyfunction!(wrap_angle, m)?)?;
    m.add_function(wrap_pyfunction!(aero_split, m)?)?;
    m.add_function(wrap_pyfunction!(aero_apply, m)?)?;
    m.add_function(wrap_pyfunction!(fly, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(_scenario_from_toml, m)?)?;
    let trace_columns: Vec<&str> = Trace::COLUMNS.to_vec();
    m.add("TRACE_COLUMNS", PyTuple::new(py, trace_columns)?)?;
    Ok(())
}
