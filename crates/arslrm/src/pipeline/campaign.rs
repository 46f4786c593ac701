//! Campaigns (section 6): many seeded plans per planner, each executed in the
//! world with aerodynamics, summarised the way the paper reports them (how
//! many executions were collision-free; Fig. 22's statistics). The unit of
//! work is [`CampaignRequest::run_one`], a plain function of (planner, seed):
//! what a process pool or a cluster maps.
//!
//! With `planner.smooth` (the default) each plan is flown twice, side by
//! side: along its rest-to-rest edges (the paper's reference, a stop at
//! every waypoint) and along its smooth trajectory, so the paper's
//! comparison stays visible beside the smoothed one. Both come from the
//! same search; a run is a row per trajectory.

use super::{with_threads, Error, OutputSet, PlanRequest, PlanRun};
use crate::angles::wrap_angle;
use crate::error::FieldError;
use crate::plan::{CrashKind, Execution, Hooks, PlanResult, PlannerKind};
use crate::scenario::Scenario;
use crate::scene::VehiclePart;
use crate::trajectory::TrajectoryKind;
use crate::world::World;
use std::fmt::Write;
use std::sync::atomic::{AtomicBool, Ordering};

/// Most runs per planner a campaign may ask for.
pub const MAX_RUNS: u64 = 100_000;

fn rest_to_rest() -> TrajectoryKind {
    TrajectoryKind::RestToRest
}

/// One planned and executed run (of one of its trajectories).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunSummary {
    /// Planner.
    pub planner: PlannerKind,
    /// Seed.
    pub seed: u64,
    /// Which trajectory was flown: the plan's rest-to-rest edges (the
    /// paper's) or its smooth trajectory (`planner.smooth`).
    #[serde(default = "rest_to_rest")]
    pub trajectory: TrajectoryKind,
    /// For a smooth row: whether smoothing validated (false: the plan fell
    /// back to, and flew, its rest-to-rest edges).
    #[serde(default)]
    pub smooth_applied: Option<bool>,
    /// A path was found.
    pub solved: bool,
    /// Its cost `CF` (None without a solution).
    pub cost: Option<f64>,
    /// Planning time \[s\].
    pub planning_time_s: f64,
    /// Tree size.
    pub nodes: usize,
    /// The execution with aerodynamics violated the margin or the limits (None without a solution).
    pub collided: Option<bool>,
    /// Time of the first violation or divergence \[s\].
    pub violation_t: Option<f64>,
    /// Minimum clearance of the execution \[m\].
    pub min_clearance: Option<f64>,
    /// End-effector distance to the goal at the end \[m\].
    pub end_effector_error: Option<f64>,
    /// UAV path length \[m\].
    pub uav_path_length: Option<f64>,
    /// Arm angular displacement \[rad\].
    pub arm_angular_displacement: Option<f64>,
    /// UAV energy of the plan \[J\].
    pub e_uav: Option<f64>,
    /// Arm energy of the plan \[J\].
    pub e_arm: Option<f64>,
    /// For a crash: aerodynamic or dynamic.
    pub crash: Option<CrashKind>,
    /// For a crash: the part that hit.
    pub crash_part: Option<VehiclePart>,
    /// For a crash: the obstacle hit (None: the limits).
    pub crash_obstacle: Option<String>,
    /// For a dynamic crash: when the flight without aerodynamics crashed \[s\]
    /// (later than `violation_t`: aerodynamics brought the vehicle down first).
    pub no_aero_violation_t: Option<f64>,
    /// With `--perturb K`: K, the perturbed flights of the plan.
    pub risk_flights: Option<u64>,
    /// With `--perturb K`: how many of them collided.
    pub risk_collisions: Option<u64>,
    /// With `--perturb K`: the plan's collision probability.
    pub risk: Option<f64>,
    /// With `--perturb K`: the median minimum clearance of its perturbed flights \[m\].
    pub risk_median_clearance: Option<f64>,
    /// Iterations of Algorithm 1 the planner ran.
    #[serde(default)]
    pub iterations: usize,
    /// Flight time of the execution, motion and inspection hover \[s\].
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// Energy of the execution, UAV and arm (the planner's energy model on
    /// what was flown) \[J\].
    #[serde(default)]
    pub energy_j: Option<f64>,
    /// Arm joint travel of the reference `∫|ω| dt` \[rad\].
    #[serde(default)]
    pub reference_arm_rotation: Option<f64>,
    /// The least arm rotation from the start to the plan's goal pose: the
    /// short way round, `|wrap(Δq7)|` \[rad\] (a lower bound whichever way
    /// the structure lets the arm turn).
    #[serde(default)]
    pub least_arm_rotation: Option<f64>,
    /// True when the plan turns the arm the long way round (its net rotation
    /// is above π: the long way's least is `2π - least_arm_rotation`).
    #[serde(default)]
    pub arm_long_way: Option<bool>,
    /// Smallest vertical gap from a rotor centre to the surface above along
    /// the execution (up to a crash) \[m\]: how close it flew to a soffit.
    #[serde(default)]
    pub min_rotor_gap_above: Option<f64>,
}

impl RunSummary {
    /// The CSV header of [`RunSummary::csv_fields`].
    pub const CSV_HEADER: &'static str = "planner,seed,trajectory,smooth_applied,solved,cost,planning_time_s,nodes,collided,violation_t,min_clearance,end_effector_error,uav_path_length,arm_angular_displacement,e_uav,e_arm,crash,crash_part,crash_obstacle,no_aero_violation_t,risk_flights,risk_collisions,risk,risk_median_clearance,iterations,duration_s,energy_j,reference_arm_rotation,least_arm_rotation,arm_long_way,min_rotor_gap_above";

    /// One CSV row's fields, in [`RunSummary::CSV_HEADER`]'s order (empty
    /// cells for missing values; [`Campaign::to_csv`] quotes them).
    pub fn csv_fields(&self) -> Vec<String> {
        let o = |x: Option<f64>| x.map_or(String::new(), |v| v.to_string());
        let kind = match self.crash {
            Some(CrashKind::Aerodynamic) => "aerodynamic",
            Some(CrashKind::Dynamic) => "dynamic",
            None => "",
        };
        let b = |x: Option<bool>| x.map_or(String::new(), |v| v.to_string());
        vec![
            self.planner.name().to_string(),
            self.seed.to_string(),
            self.trajectory.name().to_string(),
            b(self.smooth_applied),
            self.solved.to_string(),
            o(self.cost),
            self.planning_time_s.to_string(),
            self.nodes.to_string(),
            b(self.collided),
            o(self.violation_t),
            o(self.min_clearance),
            o(self.end_effector_error),
            o(self.uav_path_length),
            o(self.arm_angular_displacement),
            o(self.e_uav),
            o(self.e_arm),
            kind.to_string(),
            self.crash_part.map_or("", |p| p.name()).to_string(),
            self.crash_obstacle.clone().unwrap_or_default(),
            o(self.no_aero_violation_t),
            self.risk_flights.map_or(String::new(), |k| k.to_string()),
            self.risk_collisions
                .map_or(String::new(), |k| k.to_string()),
            o(self.risk),
            o(self.risk_median_clearance),
            self.iterations.to_string(),
            o(self.duration_s),
            o(self.energy_j),
            o(self.reference_arm_rotation),
            o(self.least_arm_rotation),
            b(self.arm_long_way),
            o(self.min_rotor_gap_above),
        ]
    }

    /// The row of `plan` flown as `exec` (risk and planning time left to the caller).
    fn of(plan: &PlanResult, exec: Option<&Execution>, smooth_row: bool) -> Self {
        let solved = plan.status == crate::plan::PlanStatus::Solved;
        let crash = exec.and_then(|e| e.crash.as_ref());
        let net: f64 = plan.edges.segments.iter().map(|s| s.delta[2]).sum();
        let short = wrap_angle(net).abs();
        let long_way = net.abs() > std::f64::consts::PI;
        RunSummary {
            planner: plan
                .planner
                .expect("a campaign plans with the built-in strengths"),
            seed: plan.seed,
            trajectory: if smooth_row {
                TrajectoryKind::Smooth
            } else {
                TrajectoryKind::RestToRest
            },
            smooth_applied: smooth_row.then(|| plan.reference.kind() == TrajectoryKind::Smooth),
            solved,
            cost: solved.then_some(plan.cost),
            planning_time_s: plan.time_s,
            nodes: plan.nodes,
            collided: exec.map(|e| e.collided),
            violation_t: exec.and_then(|e| {
                e.violation
                    .as_ref()
                    .map(|v| v.t)
                    .or(e.divergence.map(|d| d.t))
            }),
            min_clearance: exec.map(|e| e.min_clearance).filter(|c| c.is_finite()),
            end_effector_error: exec.map(|e| e.end_effector_error),
            uav_path_length: exec.map(|e| e.uav_path_length),
            arm_angular_displacement: exec.map(|e| e.arm_angular_displacement),
            e_uav: solved.then_some(plan.e_uav),
            e_arm: solved.then_some(plan.e_arm),
            crash: crash.map(|c| c.kind),
            crash_part: crash.map(|c| c.part),
            crash_obstacle: crash.and_then(|c| c.obstacle.clone()),
            no_aero_violation_t: crash.and_then(|c| c.no_aero_violation_t),
            risk_flights: None,
            risk_collisions: None,
            risk: None,
            risk_median_clearance: None,
            iterations: plan.iterations,
            duration_s: exec.map(|e| e.duration),
            energy_j: exec.map(|e| e.energy_uav + e.energy_arm),
            reference_arm_rotation: solved.then_some(plan.arm_travel),
            least_arm_rotation: solved.then_some(short),
            arm_long_way: solved.then_some(long_way),
            min_rotor_gap_above: exec.and_then(|e| e.min_rotor_gap_above),
        }
    }
}

/// Median, quartiles and range of a sample (Fig. 22's box plots).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Stats {
    /// Sample size.
    pub n: usize,
    /// Smallest value.
    pub min: f64,
    /// First quartile (linear interpolation between order statistics).
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Largest value.
    pub max: f64,
}

impl Stats {
    /// Statistics of the finite values of `v` (None when there are none).
    ///
    /// ```
    /// use arslrm::Stats;
    /// let s = Stats::of([4.0, 1.0, f64::NAN, 3.0, 2.0]).unwrap();
    /// assert_eq!((s.n, s.min, s.median, s.max), (4, 1.0, 2.5, 4.0));
    /// ```
    pub fn of(v: impl IntoIterator<Item = f64>) -> Option<Stats> {
        let mut v: Vec<f64> = v.into_iter().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let q = |p: f64| {
            let h = p * (v.len() - 1) as f64;
            let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
            v[lo] + (h - lo as f64) * (v[hi] - v[lo])
        };
        Some(Stats {
            n: v.len(),
            min: v[0],
            q1: q(0.25),
            median: q(0.5),
            q3: q(0.75),
            max: v[v.len() - 1],
        })
    }
}

/// Per-planner (and trajectory) aggregate of a campaign.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Aggregate {
    /// Planner.
    pub planner: PlannerKind,
    /// Trajectory flown.
    #[serde(default = "rest_to_rest")]
    pub trajectory: TrajectoryKind,
    /// Smooth rows whose smoothing validated (the others flew their
    /// rest-to-rest edges); None for rest-to-rest rows.
    #[serde(default)]
    pub smooth_applied: Option<usize>,
    /// Runs.
    pub runs: usize,
    /// Runs that found a path.
    pub solved: usize,
    /// Solved runs whose execution with aerodynamics was collision-free.
    pub collision_free: usize,
    /// Crashes that do not happen without aerodynamics.
    pub aerodynamic_crashes: usize,
    /// Crashes that happen without aerodynamics too.
    pub dynamic_crashes: usize,
    /// Cost of the solved runs.
    pub cost: Option<Stats>,
    /// Planning time \[s\] of every run.
    pub planning_time_s: Option<Stats>,
    /// UAV path length \[m\] (Fig. 22; of a crashing run, up to the crash).
    pub uav_path_length: Option<Stats>,
    /// Arm angular displacement \[rad\] (Fig. 22).
    pub arm_angular_displacement: Option<Stats>,
    /// UAV energy of the plans \[J\].
    pub e_uav: Option<Stats>,
    /// Arm energy of the plans \[J\].
    pub e_arm: Option<Stats>,
    /// With `--perturb K`: the mean collision probability of the plans in
    /// their perturbed worlds.
    pub mean_risk: Option<f64>,
    /// Its 95 % Wilson interval, over all the perturbed flights taken as
    /// independent trials (every solved plan has the same K).
    pub risk_interval: Option<[f64; 2]>,
    /// Flight time of the executions \[s\].
    #[serde(default)]
    pub duration_s: Option<Stats>,
    /// Energy of the executions \[J\].
    #[serde(default)]
    pub energy_j: Option<Stats>,
    /// Arm joint travel of the references \[rad\].
    #[serde(default)]
    pub reference_arm_rotation: Option<Stats>,
    /// Each reference's arm travel over the least rotation to its goal pose
    /// (the short way round).
    #[serde(default)]
    pub arm_rotation_ratio: Option<Stats>,
    /// Smallest rotor gap to a surface above along the executions \[m\].
    #[serde(default)]
    pub min_rotor_gap_above: Option<Stats>,
}

impl Aggregate {
    /// Aggregates the runs of `planner` flying `trajectory` among `runs`.
    pub fn of(planner: PlannerKind, trajectory: TrajectoryKind, runs: &[RunSummary]) -> Aggregate {
        let mine: Vec<&RunSummary> = runs
            .iter()
            .filter(|r| r.planner == planner && r.trajectory == trajectory)
            .collect();
        let solved: Vec<&&RunSummary> = mine.iter().filter(|r| r.solved).collect();
        let of = |f: fn(&RunSummary) -> Option<f64>| Stats::of(solved.iter().filter_map(|r| f(r)));
        // (probability, collisions, flights) of each plan flown in perturbed worlds.
        let risks: Vec<(f64, u64, u64)> = solved
            .iter()
            .filter_map(|r| Some((r.risk?, r.risk_collisions?, r.risk_flights?)))
            .collect();
        Aggregate {
            planner,
            trajectory,
            smooth_applied: (trajectory == TrajectoryKind::Smooth).then(|| {
                mine.iter()
                    .filter(|r| r.smooth_applied == Some(true))
                    .count()
            }),
            runs: mine.len(),
            solved: solved.len(),
            collision_free: solved.iter().filter(|r| r.collided == Some(false)).count(),
            aerodynamic_crashes: mine
                .iter()
                .filter(|r| r.crash == Some(CrashKind::Aerodynamic))
                .count(),
            dynamic_crashes: mine
                .iter()
                .filter(|r| r.crash == Some(CrashKind::Dynamic))
                .count(),
            cost: of(|r| r.cost),
            planning_time_s: Stats::of(mine.iter().map(|r| r.planning_time_s)),
            uav_path_length: of(|r| r.uav_path_length),
            arm_angular_displacement: of(|r| r.arm_angular_displacement),
            e_uav: of(|r| r.e_uav),
            e_arm: of(|r| r.e_arm),
            mean_risk: (!risks.is_empty())
                .then(|| risks.iter().map(|r| r.0).sum::<f64>() / risks.len() as f64),
            risk_interval: (!risks.is_empty()).then(|| {
                let k = risks.iter().map(|r| r.1).sum();
                let n = risks.iter().map(|r| r.2).sum();
                super::wilson_interval(k, n)
            }),
            duration_s: of(|r| r.duration_s),
            energy_j: of(|r| r.energy_j),
            reference_arm_rotation: of(|r| r.reference_arm_rotation),
            arm_rotation_ratio: of(|r| {
                let (a, l) = (r.reference_arm_rotation?, r.least_arm_rotation?);
                (l > 1e-9).then(|| a / l)
            }),
            min_rotor_gap_above: of(|r| r.min_rotor_gap_above),
        }
    }

    /// The row's name: the planner's, with ` +smooth` for a smooth trajectory.
    pub fn label(&self) -> String {
        match self.trajectory {
            TrajectoryKind::RestToRest => self.planner.name().to_string(),
            TrajectoryKind::Smooth => format!("{} +smooth", self.planner.name()),
        }
    }
}

/// Called after each run with `(runs done, runs in all, the run)`.
pub type OnRun<'a> = &'a (dyn Fn(usize, usize, &RunSummary) + Sync);

/// Observation and termination of a campaign.
#[derive(Default)]
pub struct CampaignHooks<'a> {
    /// Stop as soon as this becomes true.
    pub cancel: Option<&'a AtomicBool>,
    /// Called after each run with `(runs done, runs in all, the run)`.
    pub on_run: Option<OnRun<'a>>,
}

/// The paper's validation: every planner over seeds `first_seed ..
/// first_seed + runs`, each plan executed with aerodynamics.
#[derive(Clone, Debug)]
pub struct CampaignRequest {
    /// The problem (its `[planner]` table, but the seed, applies to every run).
    pub scenario: Scenario,
    /// Planners, in table order (each once).
    pub planners: Vec<PlannerKind>,
    /// Seeds per planner.
    pub runs: u64,
    /// First seed.
    pub first_seed: u64,
    /// Worker threads (0: all cores; `None`: the calling thread's pool).
    pub threads: Option<usize>,
    /// Perturbed flights per plan (0: none), drawn from the scenario's
    /// `[uncertainty]` with the plan's seed.
    pub perturb: u64,
}

impl CampaignRequest {
    /// Checks runs, seeds and planners; errors name the option.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |f: &str, m: String| Err(Error::Request(FieldError::new(f, m)));
        if self.runs == 0 || self.runs > MAX_RUNS {
            return bad(
                "runs",
                format!("must be in [1, {MAX_RUNS}], got {}", self.runs),
            );
        }
        // The last run's seed, like any plan's, must be at most MAX_SEED.
        let max_seed = crate::params::MAX_SEED;
        if self
            .first_seed
            .checked_add(self.runs - 1)
            .is_none_or(|last| last > max_seed)
        {
            return bad(
                "first_seed",
                format!(
                    "the last run's seed first_seed + runs - 1 must be at most {max_seed} (a plan's largest seed), got {} + {} - 1",
                    self.first_seed, self.runs
                ),
            );
        }
        super::check_threads(self.threads)?;
        if self.perturb > super::MAX_RISK_RUNS {
            return bad(
                "perturb",
                format!(
                    "must be in [0, {}], got {}",
                    super::MAX_RISK_RUNS,
                    self.perturb
                ),
            );
        }
        if self.planners.is_empty() {
            return bad("planners", "name at least one planner".into());
        }
        for (i, p) in self.planners.iter().enumerate() {
            if self.planners[..i].contains(p) {
                return bad("planners", format!("{} is listed twice", p.name()));
            }
        }
        Ok(())
    }

    /// Plans with `planner` and `seed`, executes the plan with aerodynamics
    /// and summarises both (on the calling thread's pool): one row for its
    /// rest-to-rest edges and, with `planner.smooth`, one for its smooth
    /// trajectory ([`CampaignRequest::trajectories`]).
    pub fn run_one(
        &self,
        planner: PlannerKind,
        seed: u64,
        cancel: Option<&AtomicBool>,
    ) -> Result<Vec<RunSummary>, Error> {
        self.run_one_in(&World::new(&self.scenario)?, planner, seed, cancel)
    }

    /// The trajectories each plan is flown along: rest-to-rest, and smooth
    /// with `planner.smooth`.
    pub fn trajectories(&self) -> Vec<TrajectoryKind> {
        if self.scenario.planner.smooth {
            vec![TrajectoryKind::RestToRest, TrajectoryKind::Smooth]
        } else {
            vec![TrajectoryKind::RestToRest]
        }
    }

    /// [`CampaignRequest::run_one`] in the campaign's world, built once
    /// (`World::new(&self.scenario)`).
    fn run_one_in(
        &self,
        world: &World,
        planner: PlannerKind,
        seed: u64,
        cancel: Option<&AtomicBool>,
    ) -> Result<Vec<RunSummary>, Error> {
        let mut req = PlanRequest::new(self.scenario.clone(), planner);
        req.seed = Some(seed);
        let hooks = Hooks {
            cancel,
            progress: None,
        };
        let run = req.run_in(world.clone(), &hooks)?;
        let mut rows = Vec::with_capacity(2);
        // The rest-to-rest edges: the same plan when smoothing is off or fell
        // back, else flown again along its edges.
        let stops = if run.plan.rest_to_rest.is_some() {
            let plan = run.plan.rest_to_rest();
            let execution = run.execute(&plan, cancel)?;
            PlanRun {
                plan,
                execution,
                ..run.clone()
            }
        } else {
            let mut r = run.clone();
            if let Some(s) = &run.plan.smoothing {
                r.plan.time_s -= s.time_s;
            }
            r
        };
        for (row, smooth_row) in [(&stops, false), (&run, true)] {
            if smooth_row && !self.scenario.planner.smooth {
                continue;
            }
            let mut sum = RunSummary::of(&row.plan, row.execution.as_ref(), smooth_row);
            if self.perturb > 0 {
                if let Some(risk) = row.risk(self.perturb, seed, cancel)? {
                    sum.risk_flights = Some(risk.runs);
                    sum.risk_collisions = Some(risk.collisions);
                    sum.risk = Some(risk.probability);
                    sum.risk_median_clearance = risk.min_clearance.map(|m| m.median);
                }
            }
            rows.push(sum);
        }
        Ok(rows)
    }

    /// Runs the whole campaign: the (planner, seed) runs are spread over the
    /// worker threads (each plan also validates its edges in parallel) and
    /// reported in table order, so the result is the same at any thread count.
    /// Planning times are wall times measured while other runs share the cores.
    pub fn run(&self, hooks: &CampaignHooks<'_>) -> Result<Campaign, Error> {
        use rayon::prelude::*;
        use std::sync::atomic::AtomicUsize;
        self.validate()?;
        let started = std::time::SystemTime::now();
        let clock = std::time::Instant::now();
        let jobs = self.jobs();
        let world = World::new(&self.scenario)?;
        let total = jobs.len();
        let done = AtomicUsize::new(0);
        let stop_if_cancelled = || match hooks.cancel {
            Some(c) if c.load(Ordering::SeqCst) => Err(Error::Cancelled(format!(
                "after {} runs",
                done.load(Ordering::SeqCst)
            ))),
            _ => Ok(()),
        };
        let (runs, _) = with_threads(self.threads, || -> Result<Vec<Vec<RunSummary>>, Error> {
            jobs.par_iter()
                .with_max_len(1)
                .map(|&(kind, seed)| {
                    stop_if_cancelled()?;
                    let r = self.run_one_in(&world, kind, seed, hooks.cancel)?;
                    stop_if_cancelled()?;
                    let n = done.fetch_add(1, Ordering::SeqCst) + 1;
                    if let (Some(f), Some(last)) = (hooks.on_run, r.last()) {
                        f(n, total, last);
                    }
                    Ok(r)
                })
                .collect()
        })?;
        let runs = runs?.into_iter().flatten().collect();
        Ok(self.collect(runs, started, clock.elapsed().as_secs_f64()))
    }

    /// Runs some of the campaign's jobs one after the other on the request's
    /// threads (each plan validates its edges in parallel): the unit a
    /// cluster maps, in batches rather than one task per run. Errors if a
    /// job is not one of [`CampaignRequest::jobs`].
    pub fn run_batch(
        &self,
        jobs: &[(PlannerKind, u64)],
        cancel: Option<&AtomicBool>,
    ) -> Result<Vec<RunSummary>, Error> {
        self.validate()?;
        if let Some(&(k, s)) = jobs.iter().find(|&&(k, s)| self.job_index(k, s).is_none()) {
            return Err(Error::Request(FieldError::new(
                "jobs",
                format!("{} seed {s} is not a run of this campaign", k.name()),
            )));
        }
        let world = World::new(&self.scenario)?;
        let (runs, _) = with_threads(self.threads, || {
            jobs.iter()
                .map(|&(k, s)| {
                    if cancel.is_some_and(|c| c.load(Ordering::SeqCst)) {
                        return Err(Error::Cancelled(format!("before {} seed {s}", k.name())));
                    }
                    self.run_one_in(&world, k, s, cancel)
                })
                .collect::<Result<Vec<_>, Error>>()
        })?;
        Ok(runs?.into_iter().flatten().collect())
    }

    /// The (planner, seed) runs of the campaign, in table order: what
    /// [`CampaignRequest::run`] spreads over threads, and what a cluster maps
    /// in batches with [`CampaignRequest::run_one`].
    pub fn jobs(&self) -> Vec<(PlannerKind, u64)> {
        self.planners
            .iter()
            .flat_map(|&k| (self.first_seed..self.first_seed + self.runs).map(move |s| (k, s)))
            .collect()
    }

    /// Where the run (planner, seed) stands in [`CampaignRequest::jobs`]
    /// (None: not a run of this campaign).
    fn job_index(&self, planner: PlannerKind, seed: u64) -> Option<usize> {
        let p = self.planners.iter().position(|&k| k == planner)?;
        let s = seed
            .checked_sub(self.first_seed)
            .filter(|&s| s < self.runs)?;
        Some(p * self.runs as usize + s as usize)
    }

    /// Where a row stands in the campaign's table order: planner, then
    /// trajectory, then seed (None: not a row of this campaign).
    fn row_index(&self, r: &RunSummary) -> Option<usize> {
        let ts = self.trajectories();
        let t = ts.iter().position(|&t| t == r.trajectory)?;
        let p = self.planners.iter().position(|&k| k == r.planner)?;
        let s = r
            .seed
            .checked_sub(self.first_seed)
            .filter(|&s| s < self.runs)?;
        Some((p * ts.len() + t) * self.runs as usize + s as usize)
    }

    /// The campaign of runs made elsewhere (e.g. on a cluster), in any order:
    /// sorted into table order and aggregated as [`CampaignRequest::run`]
    /// does. `started` and `total_time_s` are the wall clock of the whole job.
    /// Errors if the runs are not exactly [`CampaignRequest::jobs`].
    pub fn collect_runs(
        &self,
        mut runs: Vec<RunSummary>,
        started: std::time::SystemTime,
        total_time_s: f64,
    ) -> Result<Campaign, Error> {
        self.validate()?;
        let ts = self.trajectories();
        let rows = self.planners.len() * ts.len() * self.runs as usize;
        let name = |r: &RunSummary| {
            format!(
                "{} seed {} ({})",
                r.planner.name(),
                r.seed,
                r.trajectory.name()
            )
        };
        let mut seen = vec![false; rows];
        for r in &runs {
            match self.row_index(r) {
                Some(i) if !seen[i] => seen[i] = true,
                Some(_) => {
                    return Err(Error::Request(FieldError::new(
                        "runs",
                        format!("{} is there twice", name(r)),
                    )))
                }
                None => {
                    return Err(Error::Request(FieldError::new(
                        "runs",
                        format!("{} is not a run of this campaign", name(r)),
                    )))
                }
            }
        }
        if let Some(i) = seen.iter().position(|s| !s) {
            let per_planner = ts.len() * self.runs as usize;
            let (p, rest) = (i / per_planner, i % per_planner);
            let (t, s) = (rest / self.runs as usize, rest % self.runs as usize);
            return Err(Error::Request(FieldError::new(
                "runs",
                format!(
                    "{} seed {} ({}) is missing",
                    self.planners[p].name(),
                    self.first_seed + s as u64,
                    ts[t].name()
                ),
            )));
        }
        runs.sort_by_key(|r| self.row_index(r));
        Ok(self.collect(runs, started, total_time_s))
    }

    fn collect(
        &self,
        runs: Vec<RunSummary>,
        started: std::time::SystemTime,
        total_time_s: f64,
    ) -> Campaign {
        let runs = {
            let mut runs = runs;
            runs.sort_by_key(|r| self.row_index(r));
            runs
        };
        let ts = self.trajectories();
        let aggregates = self
            .planners
            .iter()
            .flat_map(|&k| ts.iter().map(move |&t| (k, t)))
            .map(|(k, t)| Aggregate::of(k, t, &runs))
            .collect();
        Campaign {
            scenario: self.scenario.clone(),
            first_seed: self.first_seed,
            runs_per_planner: self.runs,
            perturb: self.perturb,
            runs,
            aggregates,
            started_unix_s: started
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0.0, |d| d.as_secs_f64()),
            total_time_s,
        }
    }
}

/// A finished campaign.
#[derive(Clone, Debug)]
pub struct Campaign {
    /// The scenario.
    pub scenario: Scenario,
    /// First seed.
    pub first_seed: u64,
    /// Seeds per planner.
    pub runs_per_planner: u64,
    /// Perturbed flights per plan (0: none).
    pub perturb: u64,
    /// Every run, planner by planner (each trajectory's runs together).
    pub runs: Vec<RunSummary>,
    /// One aggregate per planner and trajectory.
    pub aggregates: Vec<Aggregate>,
    /// When the campaign started \[s since 1970-01-01 UTC\].
    pub started_unix_s: f64,
    /// Its wall time, start to end \[s\].
    pub total_time_s: f64,
}

impl Campaign {
    /// The table `campaign` prints.
    pub fn table(&self) -> String {
        let mut s = format!(
            "{} · {} runs per planner · seeds {}..{} · executed with aerodynamics\n",
            self.scenario.name,
            self.runs_per_planner,
            self.first_seed,
            self.first_seed + self.runs_per_planner - 1
        );
        let _ = writeln!(
            s,
            "{:<19} {:>6} {:>14} {:>9} {:>11} {:>7} {:>8} {:>9} {:>6} {:>7} {:>8}{}",
            "planner",
            "solved",
            "collision-free",
            "aero/dyn",
            "median cost",
            "plan s",
            "flight s",
            "energy kJ",
            "UAV m",
            "arm rad",
            "arm/least",
            if self.aggregates.iter().any(|a| a.mean_risk.is_some()) {
                "  risk"
            } else {
                ""
            }
        );
        let med = |x: &Option<Stats>, k: f64| {
            x.map_or("-".to_string(), |v| format!("{:.2}", v.median * k))
        };
        let perturbed = self.aggregates.iter().any(|a| a.mean_risk.is_some());
        for a in &self.aggregates {
            let _ = write!(
                s,
                "{:<19} {:>6} {:>14} {:>9} {:>11} {:>7} {:>8} {:>9} {:>6} {:>7} {:>8}",
                a.label(),
                format!("{}/{}", a.solved, a.runs),
                format!("{}/{}", a.collision_free, a.solved),
                format!("{}/{}", a.aerodynamic_crashes, a.dynamic_crashes),
                med(&a.cost, 1.0),
                med(&a.planning_time_s, 1.0),
                med(&a.duration_s, 1.0),
                med(&a.energy_j, 1e-3),
                med(&a.uav_path_length, 1.0),
                med(&a.arm_angular_displacement, 1.0),
                med(&a.arm_rotation_ratio, 1.0),
            );
            if let (Some(m), Some([lo, hi])) = (a.mean_risk, a.risk_interval) {
                let _ = write!(
                    s,
                    "  {:>5.1} % [{:.1}, {:.1}]",
                    100.0 * m,
                    100.0 * lo,
                    100.0 * hi
                );
            }
            s.push('\n');
        }
        let _ = writeln!(
            s,
            "medians; flight s and energy kJ of the executions (hover included), arm rad executed, arm/least: the reference's arm travel over the least rotation to its goal pose"
        );
        if let Some(n) = self
            .aggregates
            .iter()
            .filter_map(|a| a.smooth_applied.map(|k| a.solved - k.min(a.solved)))
            .max()
            .filter(|&n| n > 0)
        {
            let _ = writeln!(
                s,
                "+smooth: the plan's smooth trajectory (up to {n} per planner fell back to the rest-to-rest edges)"
            );
        }
        if perturbed {
            let runs = self.runs.iter().find_map(|r| r.risk_flights).unwrap_or(0);
            let _ = writeln!(
                s,
                "risk: mean collision probability of the plans in {runs} perturbed worlds each ([uncertainty]), 95 % Wilson interval"
            );
        }
        s
    }

    /// `campaign.json`: every run, the aggregates and the resolved scenario.
    pub fn to_json(&self) -> String {
        let doc = serde_json::json!({
            "scenario": self.scenario.name,
            "first_seed": self.first_seed,
            "runs_per_planner": self.runs_per_planner,
            "perturb": self.perturb,
            "started_unix_s": self.started_unix_s,
            "total_time_s": self.total_time_s,
            "runs": self.runs,
            "aggregates": self.aggregates,
            "scenario_toml": self.scenario.to_toml_string(),
        });
        serde_json::to_string_pretty(&doc).expect("a campaign serialises to JSON")
    }

    /// `campaign.csv`: one row per run (fields quoted where they must be).
    pub fn to_csv(&self) -> String {
        let header: Vec<&str> = RunSummary::CSV_HEADER.split(',').collect();
        crate::report::csv_table(&header, self.runs.iter().map(RunSummary::csv_fields))
    }

    /// The files `arslrm campaign` writes.
    pub fn files(&self) -> OutputSet {
        let mut out = OutputSet::default();
        out.add("campaign.json", self.to_json());
        out.add("campaign.csv", self.to_csv());
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_job_s_index_is_its_place_in_the_jobs() {
        let scenario = Scenario::load(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../tests/data/planner_small.toml"
        ))
        .unwrap();
        let req = CampaignRequest {
            scenario,
            planners: vec![PlannerKind::Ada, PlannerKind::MpArm],
            runs: 3,
            first_seed: 5,
            threads: None,
            perturb: 0,
        };
        for (i, &(k, s)) in req.jobs().iter().enumerate() {
            assert_eq!(req.job_index(k, s), Some(i), "{k:?} {s}");
        }
        for (k, s) in [
            (PlannerKind::Ada, 4),
            (PlannerKind::Ada, 8),
            (PlannerKind::Da, 5),
            (PlannerKind::MpArm, 0),
        ] {
            assert_eq!(req.job_index(k, s), None, "{k:?} {s}");
        }
    }

    #[test]
    fn stats_are_order_statistics() {
        assert_eq!(Stats::of([]), None);
        assert_eq!(Stats::of([f64::NAN]), None);
        let s = Stats::of([3.0, 1.0, 2.0]).unwrap();
        assert_eq!((s.min, s.median, s.max, s.n), (1.0, 2.0, 3.0, 3));
        let s = Stats::of([4.0, 1.0, 2.0, 3.0]).unwrap();
        assert_eq!(s.median, 2.5);
        // Quartiles by linear interpolation (numpy's default): 1.75 and 3.25.
        assert_eq!((s.q1, s.q3), (1.75, 3.25));
    }
}
