//! Campaigns from Python: the request is validated here once and its runs are
//! made by the core, in this process (`_campaign_local`, as the CLI does) or
//! in batches wherever a Dask worker calls `_campaign_batch`; either way the
//! same core code aggregates them (`_campaign_report`). The Python side is
//! `arslrm_rs.campaign`.

use std::str::FromStr;
use std::time::{Duration, UNIX_EPOCH};

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use arslrm::params::MAX_SEED;
use arslrm::pipeline::{Host, OutputSet, MAX_RISK_RUNS, MAX_RUNS, MAX_THREADS};
use arslrm::{Campaign, CampaignHooks, CampaignRequest, PlannerKind, RunSummary};

use crate::convert::int_arg;
use crate::errors::{core_error, ArslrmError};
use crate::interrupt::{interruptible, interruptible_until};
use crate::scenario::PyScenario;

/// `arslrm_rs.campaign`'s arguments that fix the runs: `(planners, runs, seed, perturb)`.
type Spec<'py> = (
    Vec<String>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
);

/// The validated request of a campaign's spec.
fn request(
    py: Python<'_>,
    scenario: &Bound<'_, PyScenario>,
    (planners, runs, seed, perturb): Spec<'_>,
    threads: Option<&Bound<'_, PyAny>>,
) -> PyResult<CampaignRequest> {
    let planners = planners
        .iter()
        .map(|p| {
            PlannerKind::from_str(p).map_err(|e| PyValueError::new_err(format!("planners: {e}")))
        })
        .collect::<PyResult<Vec<_>>>()?;
    let req = CampaignRequest {
        scenario: scenario.get().scn.clone(),
        planners,
        runs: int_arg(Some(&runs), "runs", 1..=MAX_RUNS)?.unwrap_or(0),
        first_seed: int_arg(Some(&seed), "seed", 0..=MAX_SEED)?.unwrap_or(0),
        threads: int_arg(threads, "threads", 0..=MAX_THREADS as u64)?,
        perturb: int_arg(Some(&perturb), "perturb", 0..=MAX_RISK_RUNS)?.unwrap_or(0),
    };
    req.validate().map_err(|e| core_error(py, &e))?;
    Ok(req)
}

fn json_error(e: serde_json::Error) -> PyErr {
    ArslrmError::new_err(format!("campaign runs do not read: {e}"))
}

/// The campaign's files and table, as a dict of strings.
fn report<'py>(py: Python<'py>, c: &Campaign) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("json", c.to_json())?;
    d.set_item("csv", c.to_csv())?;
    d.set_item("table", c.table())?;
    d.set_item("ompl_log", c.to_ompl_log(&Host::this_machine()))?;
    Ok(d)
}

/// The (planner, seed) jobs of a campaign, in table order (validates the arguments).
#[pyfunction]
#[pyo3(signature = (scenario, spec))]
pub(crate) fn _campaign_jobs(
    py: Python<'_>,
    scenario: &Bound<'_, PyScenario>,
    spec: Spec<'_>,
) -> PyResult<Vec<(String, u64)>> {
    let req = request(py, scenario, spec, None)?;
    Ok(req
        .jobs()
        .into_iter()
        .map(|(k, s)| (k.short_name().to_string(), s))
        .collect())
}

/// Plans and flies some jobs of a campaign, one after the other, without the
/// GIL; their summaries as a JSON array (what a Dask task returns). `stop`:
/// an object with `is_set()` (a `threading.Event`) that cancels the batch
/// when set, for a batch on a thread that gets no Ctrl-C.
#[pyfunction]
#[pyo3(signature = (scenario, spec, jobs, threads=None, stop=None))]
pub(crate) fn _campaign_batch(
    py: Python<'_>,
    scenario: &Bound<'_, PyScenario>,
    spec: Spec<'_>,
    jobs: Vec<(String, u64)>,
    threads: Option<&Bound<'_, PyAny>>,
    stop: Option<&Bound<'_, PyAny>>,
) -> PyResult<String> {
    let req = request(py, scenario, spec, threads)?;
    let jobs = jobs
        .iter()
        .map(|(p, s)| {
            PlannerKind::from_str(p)
                .map(|k| (k, *s))
                .map_err(|e| PyValueError::new_err(format!("jobs: {e}")))
        })
        .collect::<PyResult<Vec<_>>>()?;
    let stop = stop.filter(|s| !s.is_none());
    let done = interruptible_until(py, stop, |cancel| req.run_batch(&jobs, Some(cancel)))?;
    serde_json::to_string(&done).map_err(json_error)
}

/// Aggregates runs made elsewhere (JSON arrays from `_campaign_batch`, in any
/// order) into the campaign's files and table.
#[pyfunction]
#[pyo3(signature = (scenario, spec, batches, started_unix_s, total_time_s))]
pub(crate) fn _campaign_report<'py>(
    py: Python<'py>,
    scenario: &Bound<'_, PyScenario>,
    spec: Spec<'_>,
    batches: Vec<String>,
    started_unix_s: f64,
    total_time_s: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let req = request(py, scenario, spec, None)?;
    let mut all = Vec::new();
    for b in &batches {
        let mut v: Vec<RunSummary> = serde_json::from_str(b).map_err(json_error)?;
        all.append(&mut v);
    }
    let started = UNIX_EPOCH + Duration::from_secs_f64(started_unix_s.max(0.0));
    let c = req
        .collect_runs(all, started, total_time_s)
        .map_err(|e| core_error(py, &e))?;
    report(py, &c)
}

/// The whole campaign in this process, on the core's thread pool (as `arslrm campaign`).
#[pyfunction]
#[pyo3(signature = (scenario, spec, threads=None))]
pub(crate) fn _campaign_local<'py>(
    py: Python<'py>,
    scenario: &Bound<'_, PyScenario>,
    spec: Spec<'_>,
    threads: Option<&Bound<'_, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let req = request(py, scenario, spec, threads)?;
    let c = interruptible(py, |cancel| {
        req.run(&CampaignHooks {
            cancel: Some(cancel),
            on_run: None,
        })
    })?;
    report(py, &c)
}

/// Writes `(name, text)` files into `dir` as the CLI does: each to a
/// temporary name renamed into place, the renames under the directory's
/// lock, so that two writers leave one whole set (`Campaign.write`).
#[pyfunction]
#[pyo3(signature = (dir, files))]
pub(crate) fn _write_files(
    py: Python<'_>,
    dir: std::path::PathBuf,
    files: Vec<(String, String)>,
) -> PyResult<Vec<String>> {
    let mut set = OutputSet::default();
    for (name, text) in &files {
        if name.is_empty() || name.contains(['/', '\\']) || name == "." || name == ".." {
            return Err(PyValueError::new_err(format!(
                "files: {name:?} is not a plain file name"
            )));
        }
        set.add(name, text.as_bytes());
    }
    py.allow_threads(|| set.write_to(&dir))
        .map_err(|e| core_error(py, &e))?;
    Ok(files
        .iter()
        .map(|(n, _)| dir.join(n).to_string_lossy().into_owned())
        .collect())
}
