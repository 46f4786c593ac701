//! `Model` (the equations of motion), the rotor geometry and the
//! aerodynamic formulas: direct calls into the core.

use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use arslrm::dynamics::{Inputs, Model, State};

use crate::convert::{array1, finite, fixed, positive};
use crate::errors::{field_error, guarded, ArslrmError};
use crate::params::PyParams;

/// The equations of motion (eq. 3-5) of a vehicle.
#[pyclass(module = "arslrm_rs._core", name = "Model", frozen)]
pub(crate) struct PyModel {
    m: Model,
}

fn inputs(f3: f64, t2: f64, t7: f64) -> PyResult<Inputs> {
    Ok(Inputs {
        f3: finite(f3, "f3")?,
        t2: finite(t2, "t2")?,
        t7: finite(t7, "t7")?,
        ..Default::default()
    })
}

#[pymethods]
impl PyModel {
    #[new]
    #[pyo3(signature = (params=None))]
    fn new(params: Option<PyRef<'_, PyParams>>) -> PyResult<Self> {
        let p = PyParams::or_default(params.as_deref());
        p.validate().map_err(|e| field_error(&e))?;
        guarded(|| Ok(Self { m: Model::new(p) }))
    }

    /// Pickling and `copy`: a model is its parameters.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (PyParams,))> {
        Ok((slf.get_type().into_any(), (slf.get().params(),)))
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

    fn __repr__(&self) -> PyResult<String> {
        Ok(format!(
            "Model({})",
            PyParams { p: self.m.params }.__repr__()?
        ))
    }
}

/// Rotor centres ((xL, zL), (xR, zR)) of eq. (11).
#[pyfunction]
#[pyo3(signature = (q, params=None))]
#[allow(clippy::type_complexity)]
pub(crate) fn rotor_positions(
    q: &Bound<'_, PyAny>,
    params: Option<PyRef<'_, PyParams>>,
) -> PyResult<((f64, f64), (f64, f64))> {
    let q = fixed::<4>(q, "q")?;
    let p = PyParams::or_default(params.as_deref());
    let (l, r) = guarded(|| Ok(arslrm::geometry::rotor_positions(&p, &q)))?;
    Ok(((l[0], l[1]), (r[0], r[1])))
}

/// End-effector position (x, z).
#[pyfunction]
#[pyo3(signature = (q, params=None))]
pub(crate) fn end_effector(
    q: &Bound<'_, PyAny>,
    params: Option<PyRef<'_, PyParams>>,
) -> PyResult<(f64, f64)> {
    let q = fixed::<4>(q, "q")?;
    let p = PyParams::or_default(params.as_deref());
    let e = guarded(|| Ok(arslrm::geometry::end_effector(&p, &q)))?;
    Ok((e[0], e[1]))
}

/// Ground effect, eq. (8): z = distance to the surface below [m], r = rotor radius [m].
#[pyfunction]
pub(crate) fn tau_ground(z: f64, r: f64) -> PyResult<f64> {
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
#[pyo3(signature = (z, r, *, k1=6.924, k2=0.03782))]
pub(crate) fn tau_ceiling(z: f64, r: f64, k1: f64, k2: f64) -> PyResult<f64> {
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
pub(crate) fn wrap_angle(a: f64) -> PyResult<f64> {
    let a = finite(a, "a")?;
    guarded(|| Ok(arslrm::angles::wrap_angle(a)))
}

/// Splits (F3, T2) into the side thrusts (F_L, F_R) by inverting eq. (10).
#[pyfunction]
pub(crate) fn aero_split(f3: f64, t2: f64, d1: f64) -> PyResult<(f64, f64)> {
    let (f3, t2, d1) = (finite(f3, "f3")?, finite(t2, "t2")?, positive(d1, "d1")?);
    guarded(|| Ok(arslrm::aero::block::split(f3, t2, d1)))
}

/// Eq. (10) + (12): the (F3, T2) the plant receives when the rotors see tau_l, tau_r.
#[pyfunction]
pub(crate) fn aero_apply(
    f3: f64,
    t2: f64,
    tau_l: f64,
    tau_r: f64,
    d1: f64,
) -> PyResult<(f64, f64)> {
    let (f3, t2) = (finite(f3, "f3")?, finite(t2, "t2")?);
    let (tau_l, tau_r) = (finite(tau_l, "tau_l")?, finite(tau_r, "tau_r")?);
    let d1 = positive(d1, "d1")?;
    guarded(|| Ok(arslrm::aero::block::apply(f3, t2, tau_l, tau_r, d1)))
}
