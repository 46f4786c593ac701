//! Python bindings of `arslrm` (the extension module `arslrm_rs._core`): a
//! thin front end over the core's jobs.
//!
//! * No Rust panic crosses into Python: every call into `arslrm` runs under
//!   `catch_unwind` ([`errors::guarded`]); a panic becomes `ArslrmError`.
//! * Arguments are converted here (a wrong type is a `TypeError`); ranges are
//!   checked by the core, whose `FieldError` becomes a `ValueError` naming
//!   the field.
//! * `fly` and `plan` run on a worker thread without the GIL
//!   ([`interrupt::interruptible`]); Ctrl-C sets the core's cancel flag and
//!   re-raises `KeyboardInterrupt`.

mod campaign;
mod convert;
mod errors;
mod flight;
mod interrupt;
mod model;
mod params;
mod plan;
mod record;
mod scenario;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use arslrm::sim::Trace;
use arslrm::PlannerKind;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    m.add_class::<params::PyParams>()?;
    m.add_class::<model::PyModel>()?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<record::PyRecord>()?;
    m.add_class::<flight::PyFlight>()?;
    m.add_class::<plan::PyPlan>()?;
    m.add_function(wrap_pyfunction!(model::rotor_positions, m)?)?;
    m.add_function(wrap_pyfunction!(model::end_effector, m)?)?;
    m.add_function(wrap_pyfunction!(model::tau_ground, m)?)?;
    m.add_function(wrap_pyfunction!(model::tau_ceiling, m)?)?;
    m.add_function(wrap_pyfunction!(model::wrap_angle, m)?)?;
    m.add_function(wrap_pyfunction!(model::aero_split, m)?)?;
    m.add_function(wrap_pyfunction!(model::aero_apply, m)?)?;
    m.add_function(wrap_pyfunction!(flight::fly, m)?)?;
    m.add_function(wrap_pyfunction!(plan::plan, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::_scenario_from_toml, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::_campaign_jobs, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::_campaign_batch, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::_campaign_report, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::_campaign_local, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::_write_files, m)?)?;
    m.add("TRACE_COLUMNS", PyTuple::new(py, Trace::COLUMNS)?)?;
    let names = PlannerKind::ALL.map(PlannerKind::name);
    m.add("PLANNERS", PyTuple::new(py, names)?)?;
    let colours = PyDict::new(py);
    for k in PlannerKind::ALL {
        colours.set_item(k.name(), k.colours())?;
    }
    m.add("PLANNER_COLOURS", colours)?;
    Ok(())
}
