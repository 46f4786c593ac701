//! The jobs the front ends run, whole: a request is validated once, run, and
//! gives a result that knows how to document itself. The CLI and the Python
//! module only parse arguments, show progress and print.
//!
//! | request | result | CLI |
//! |---|---|---|
//! | [`PlanRequest`] | [`PlanRun`]: plan, execution with aerodynamics, `plan.json` | `plan` |
//! | [`ReplayRequest`] | [`Execution`] of a saved plan | `simulate` |
//! | [`FlightRequest`] | [`Execution`] of waypoints | (Python `fly`) |
//! | [`CampaignRequest`] | [`Campaign`]: every planner over many seeds | `campaign` |
//! | [`RiskRequest`] | [`RiskReport`]: a saved plan in perturbed worlds | `risk` |

mod campaign;
mod flight;
mod ompl_log;
mod output;
mod risk;

pub use campaign::{
    Aggregate, Campaign, CampaignHooks, CampaignRequest, OnRun, RunSummary, Stats, MAX_RUNS,
};
pub use flight::{read_plan, FlightRequest, ReplayRequest, MAX_FLIGHT_S, MAX_PLAN_JSON_BYTES};
pub use ompl_log::Host;
pub use output::OutputSet;
pub use risk::{
    assess, wilson_interval, OnFlight, Risk, RiskReport, RiskRequest, RiskRun, WorstCase,
    MAX_RISK_RUNS,
};

use crate::error::FieldError;
use crate::plan::{plan, Execution, Hooks, PlanError, PlanResult, PlanStatus, PlannerKind};
use crate::report::{svg, DocumentError, PlanDocument};
use crate::scenario::{Scenario, ScenarioError};
use crate::sim::SimError;
use crate::world::World;
use std::sync::atomic::Ordering;

/// Most worker threads a request may ask for.
pub const MAX_THREADS: usize = 256;

/// Everything that can stop a job.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The scenario file does not load.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A request's override or option is out of range.
    #[error("{0}")]
    Request(FieldError),
    /// The planner refused to start.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The simulator could not be assembled.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A saved plan does not read.
    #[error(transparent)]
    Document(#[from] DocumentError),
    /// Stopped by the cancel flag.
    #[error("interrupted {0}")]
    Cancelled(String),
    /// Reading or writing a file failed.
    #[error("{path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// What failed.
        message: String,
    },
    /// The worker threads could not be started.
    #[error("cannot start the worker threads: {0}")]
    Threads(String),
}

/// Checks a thread count: at most [`MAX_THREADS`] (0 = all cores).
pub(crate) fn check_threads(threads: Option<usize>) -> Result<(), Error> {
    match threads {
        Some(n) if n > MAX_THREADS => Err(Error::Request(FieldError::new(
            "threads",
            format!("must be in [0, {MAX_THREADS}] (0 = all cores), got {n}"),
        ))),
        _ => Ok(()),
    }
}

/// Runs `f` on a new pool of `threads` workers (0: all cores), or on the
/// calling thread's pool (`None`: the global one, all cores, unless called
/// inside another pool); returns its result and the thread count.
pub(crate) fn with_threads<R: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> R + Send,
) -> Result<(R, usize), Error> {
    check_threads(threads)?;
    let Some(n) = threads else {
        return Ok((f(), rayon::current_num_threads()));
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .map_err(|e| Error::Threads(e.to_string()))?;
    let used = pool.current_num_threads();
    Ok((pool.install(f), used))
}

/// A planning job: a scenario, a planner strength, overrides of the
/// scenario's `[planner]` table, and whether to execute the plan.
///
/// ```no_run
/// use arslrm::{Hooks, PlanRequest, PlannerKind, Scenario};
/// let scn = Scenario::load("scenarios/bridge.toml")?;
/// let mut req = PlanRequest::new(scn, PlannerKind::Ada);
/// req.seed = Some(7);
/// let run = req.run(&Hooks::default())?;
/// println!("{}", run.summary());
/// std::fs::write("plan.json", run.document()?.to_json())?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct PlanRequest {
    /// The problem.
    pub scenario: Scenario,
    /// Planner strength.
    pub planner: PlannerKind,
    /// Seed (default: `planner.seed` of the scenario).
    pub seed: Option<u64>,
    /// Iteration budget, a hard one: it also turns `planner.max_iterations`
    /// off (default: `planner.iterations`, extended as the scenario says).
    pub iterations: Option<usize>,
    /// MP-ARM-RADA's perturbed worlds per edge (default: `ensemble.members`).
    pub ensemble: Option<usize>,
    /// Wall-clock limit \[s\] (default: `planner.time_limit_s`; a
    /// time-limited run is not reproducible).
    pub time_limit_s: Option<f64>,
    /// Worker threads (0: all cores; `None`: the calling thread's pool). The
    /// plan does not depend on it.
    pub threads: Option<usize>,
    /// Execute the plan in the world with aerodynamics (default true).
    pub execute: bool,
}

impl PlanRequest {
    /// Plans `scenario` with `planner`, the scenario's own settings, and executes the plan.
    pub fn new(scenario: Scenario, planner: PlannerKind) -> Self {
        Self {
            scenario,
            planner,
            seed: None,
            iterations: None,
            ensemble: None,
            time_limit_s: None,
            threads: None,
            execute: true,
        }
    }

    /// The scenario with the overrides applied, validated: an error names
    /// the `planner.…` field an override set.
    pub fn resolved(&self) -> Result<Scenario, Error> {
        let mut scn = self.scenario.clone();
        if let Some(s) = self.seed {
            scn.planner.seed = s;
        }
        if let Some(n) = self.iterations {
            scn.planner.iterations = n;
            scn.planner.max_iterations = 0;
        }
        if let Some(m) = self.ensemble {
            scn.planner.ensemble.members = m;
        }
        if let Some(t) = self.time_limit_s {
            if !(t.is_finite() && t > 0.0) {
                return Err(Error::Request(FieldError::new(
                    "planner.time_limit_s",
                    format!(
                        "a time limit must be a positive number of seconds, got {}",
                        crate::error::num(t)
                    ),
                )));
            }
            scn.planner.time_limit_s = t;
        }
        // Each part named by its table in the file (`ensemble.members`).
        scn.planner
            .validate_search()
            .map_err(|e| e.within("planner"))
            .and_then(|()| {
                scn.planner
                    .ensemble
                    .validate()
                    .map_err(|e| e.within("ensemble"))
            })
            .and_then(|()| {
                scn.planner
                    .objective
                    .validate()
                    .map_err(|e| e.within("objective"))
            })
            .map_err(Error::Request)?;
        check_threads(self.threads)?;
        Ok(scn)
    }

    /// Builds the world and plans (on `threads` workers), then executes the
    /// plan when solved and asked to. A cancelled run is an error: nothing
    /// half-done comes back. MP-ARM and MP-ARM-DA, which read no τ, plan
    /// while the world's τ-map is built (`World::new_beside`).
    pub fn run(&self, hooks: &Hooks<'_>) -> Result<PlanRun, Error> {
        let scenario = self.resolved()?;
        let (built, threads) = with_threads(self.threads, || {
            if self.planner.reads_tau() {
                let world = World::new(&scenario)?;
                let planned = self.plan_in(&world, &scenario, hooks);
                Ok((world, planned))
            } else {
                World::new_beside(&scenario, |w| self.plan_in(w, &scenario, hooks))
            }
        })?;
        let (world, planned) = built?;
        self.execute_in(scenario, world, planned?, threads, hooks)
    }

    /// [`PlanRequest::run`] in a world already built from this request's
    /// scenario (`World::new`; the overrides — seed, budget, ensemble — do
    /// not change the world): what a campaign does, building the τ-map once
    /// for all its runs.
    pub fn run_in(&self, world: World, hooks: &Hooks<'_>) -> Result<PlanRun, Error> {
        let scenario = self.resolved()?;
        let (planned, threads) =
            with_threads(self.threads, || self.plan_in(&world, &scenario, hooks))?;
        self.execute_in(scenario, world, planned?, threads, hooks)
    }

    /// The search of `scenario` (this request resolved) in `world`.
    fn plan_in(
        &self,
        world: &World,
        scenario: &Scenario,
        hooks: &Hooks<'_>,
    ) -> Result<PlanResult, Error> {
        Ok(plan(
            world,
            scenario.goal,
            &scenario.planner,
            self.planner,
            hooks,
        )?)
    }

    /// After the search (on `threads` workers): the execution of a solved
    /// plan when asked for, unless cancelled.
    fn execute_in(
        &self,
        scenario: Scenario,
        world: World,
        result: PlanResult,
        threads: usize,
        hooks: &Hooks<'_>,
    ) -> Result<PlanRun, Error> {
        let cancelled = || hooks.cancel.is_some_and(|c| c.load(Ordering::SeqCst));
        if cancelled() {
            return Err(Error::Cancelled(format!(
                "after {} iterations",
                result.iterations
            )));
        }
        let execution = if self.execute {
            execute_plan(&world, &scenario, &result, hooks.cancel)?
        } else {
            None
        };
        Ok(PlanRun {
            scenario,
            world,
            plan: result,
            execution,
            threads,
        })
    }
}

/// Flies a solved `plan` in `world` with aerodynamics and measures it, a
/// crash attributed (None for an unsolved plan); an error when cancelled.
fn execute_plan(
    world: &World,
    scenario: &Scenario,
    plan: &PlanResult,
    cancel: Option<&std::sync::atomic::AtomicBool>,
) -> Result<Option<Execution>, Error> {
    if plan.status != PlanStatus::Solved {
        return Ok(None);
    }
    check_flight_rows(plan.k_end, world.sim.dt, "sim.dt")?;
    let e = crate::plan::execute_plan(world, plan, scenario.goal.point, cancel)?;
    if cancel.is_some_and(|c| c.load(Ordering::SeqCst)) {
        return Err(Error::Cancelled("during execution".into()));
    }
    Ok(e)
}

/// Refuses a flight of steps `0..=k_end` of `dt` that would record more
/// than [`MAX_FLIGHT_ROWS`](crate::report::json::MAX_FLIGHT_ROWS) rows; the
/// error names `field`.
pub(crate) fn check_flight_rows(k_end: u64, dt: f64, field: &str) -> Result<(), Error> {
    let max = crate::report::json::MAX_FLIGHT_ROWS;
    if k_end.saturating_add(1) > max {
        return Err(Error::Request(FieldError::new(
            field,
            format!(
                "the flight lasts {:.1} s, {} steps of {} s: more than the {max} a flight may record (raise sim.dt, or shorten the flight)",
                k_end as f64 * dt,
                k_end.saturating_add(1),
                crate::error::num(dt)
            ),
        )));
    }
    Ok(())
}

/// A finished planning job.
#[derive(Clone, Debug)]
pub struct PlanRun {
    /// The scenario as planned (overrides applied).
    pub scenario: Scenario,
    /// Its world (model, controller, scene, τ-map).
    pub world: World,
    /// The plan.
    pub plan: PlanResult,
    /// Its execution in the world with aerodynamics (solved and asked for).
    pub execution: Option<Execution>,
    /// Worker threads used.
    pub threads: usize,
}

impl PlanRun {
    /// Flies `plan` (e.g. [`PlanResult::rest_to_rest`] of this run's plan)
    /// in this run's world with aerodynamics, as the run flew its own.
    pub fn execute(
        &self,
        plan: &PlanResult,
        cancel: Option<&std::sync::atomic::AtomicBool>,
    ) -> Result<Option<Execution>, Error> {
        execute_plan(&self.world, &self.scenario, plan, cancel)
    }

    /// The plan's risk: its reference flown in `runs` worlds of the study
    /// `seed` drawn from the scenario's `[uncertainty]` (None without a solution).
    pub fn risk(
        &self,
        runs: u64,
        seed: u64,
        cancel: Option<&std::sync::atomic::AtomicBool>,
    ) -> Result<Option<Risk>, Error> {
        if !self.solved() {
            return Ok(None);
        }
        let u = &self.scenario.uncertainty;
        let r = &self.plan.reference;
        assess(&self.world, r, self.plan.k_end, u, runs, seed, cancel, None).map(Some)
    }

    /// True when a path was found.
    pub fn solved(&self) -> bool {
        self.plan.status == PlanStatus::Solved
    }

    /// The `plan.json` document ([`DocumentError::NotBuiltIn`] when the
    /// run's plan is of a strength of one's own).
    pub fn document(&self) -> Result<PlanDocument, DocumentError> {
        PlanDocument::new(&self.scenario, &self.plan, self.execution.as_ref())
    }

    /// `plan.svg`: scene, planned and executed paths, the vehicle at 0, i1…i4, f.
    pub fn svg(&self) -> String {
        svg::render_svg(
            &self.world,
            &self.scenario,
            &self.plan,
            self.execution.as_ref(),
        )
    }

    /// The files `arslrm plan` writes: `plan.json` (with the executed
    /// flight's columns) and `plan.svg`. What described an earlier plan in
    /// the same directory goes with them: its `risk.json`, `risk.csv`, the
    /// replays `simulate` wrote (`flight-replay*.csv`, `flight-no-aero*.csv`)
    /// and a `flight.csv` of earlier versions (which repeated the columns;
    /// `simulate` writes them as CSV, bit for bit).
    pub fn files(&self) -> Result<OutputSet, DocumentError> {
        let mut out = OutputSet::default();
        out.add("plan.json", self.document()?.to_json());
        out.replaces("flight.csv", "");
        out.add("plan.svg", self.svg());
        out.replaces("risk.json", "");
        out.replaces("risk.csv", "");
        out.replaces("flight-replay", ".csv");
        out.replaces("flight-no-aero", ".csv");
        Ok(out)
    }

    /// The printed summary: a header, the planning line and, when executed,
    /// the execution lines.
    pub fn summary(&self) -> String {
        let r = &self.plan;
        let dash = |x: f64| {
            if x.is_finite() {
                format!("{x:.2}")
            } else {
                "-".into()
            }
        };
        let mut s = format!(
            "{} · {} · seed {} · {} thread(s)\n",
            self.scenario.name, r.strength, r.seed, self.threads
        );
        s.push_str(&format!(
            "planning: {} · cost {} (tree {}, {} shortcuts) · {} nodes · {} iterations · {:.2} s · {} validations · rewires {}/{} refused",
            if self.solved() { "solved" } else { "NOT solved" },
            dash(r.cost),
            dash(r.cost_tree),
            r.shortcuts,
            r.nodes,
            r.iterations,
            r.time_s,
            r.validations,
            r.rewires.0,
            r.rewires.1
        ));
        if let Some(line) = self.trajectory_line() {
            s.push('\n');
            s.push_str(&line);
        }
        if let Some(e) = &self.execution {
            s.push('\n');
            s.push_str(&execution_summary(e));
        }
        s
    }

    /// What the plan flies, in a line: the smooth trajectory against its
    /// rest-to-rest edges, or why it keeps the edges.
    fn trajectory_line(&self) -> Option<String> {
        let r = &self.plan;
        let dt = r.reference.dt();
        let s = r.smoothing.as_ref()?;
        Some(match &r.rest_to_rest {
            Some(rr) => format!(
                "trajectory: smooth · {} pieces{}{} · {} validation{} · motion {:.1} s (rest-to-rest {:.1} s) · cost {:.2} (rest-to-rest {:.2}) · peaks {:.2} m/s, {:.2} m/s², {:.2} m/s³, arm {:.2} rad/s",
                s.pieces,
                if s.stops > 0 { format!(", {} stops", s.stops) } else { String::new() },
                if s.slowed > 0 { format!(", {} slowed", s.slowed) } else { String::new() },
                s.attempts,
                if s.attempts == 1 { "" } else { "s" },
                r.reference.k_end() as f64 * dt,
                r.edges.k_end() as f64 * dt,
                r.cost,
                rr.cost,
                s.peaks.v,
                s.peaks.a,
                s.peaks.j,
                s.peaks.w,
            ),
            None => format!(
                "trajectory: rest-to-rest ({})",
                s.reason.as_deref().unwrap_or("smoothing did not apply")
            ),
        })
    }
}

/// Two lines on an execution: verdict, then measurements (and a third on a
/// crash's cause).
pub fn execution_summary(e: &Execution) -> String {
    let mut s = format!(
        "executed {}: {}\n  {}",
        e.world_name(),
        e.verdict(),
        e.metrics_line()
    );
    if let Some(c) = &e.crash {
        s.push_str("\n  ");
        s.push_str(&c.line());
    }
    s
}
