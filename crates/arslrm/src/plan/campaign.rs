//! Campaigns (section 6): many seeded plans per planner, each executed in the
//! world with aerodynamics, summarised the way the paper reports them (how
//! many executions were collision-free; Fig. 22's UAV path length and arm
//! angular displacement). The unit of work is [`run_one`], a plain function
//! of (scenario, planner, seed) — what a process pool or a Dask cluster maps.

use super::execute::execute;
use super::rrt_star::Hooks;
use super::{plan_scenario, PlanError, PlanStatus, PlannerKind};
use crate::scenario::Scenario;
use std::sync::atomic::AtomicBool;

/// One planned and executed run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunSummary {
    /// Planner.
    pub planner: &'static str,
    /// Seed.
    pub seed: u64,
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
    /// Time of the first violation \[s\].
    pub violation_t: Option<f64>,
    /// Minimum clearance of the execution \[m\].
    pub min_clearance: Option<f64>,
    /// End-effector distance to the goal at the end \[m\].
    pub end_effector_error: Option<f64>,
    /// UAV path length \[m\].
    pub uav_path_length: Option<f64>,
    /// Arm angular displacement \[rad\].
    pub arm_angular_displacement: Option<f64>,
}

/// Plans `scn` with `kind` and `seed`, executes the plan with aerodynamics
/// and summarises both.
pub fn run_one(
    scn: &Scenario,
    kind: PlannerKind,
    seed: u64,
    cancel: Option<&AtomicBool>,
) -> Result<RunSummary, PlanError> {
    let mut s = scn.clone();
    s.planner.seed = seed;
    let hooks = Hooks {
        cancel,
        progress: None,
    };
    let (world, r) = plan_scenario(&s, kind, &hooks)?;
    let mut out = RunSummary {
        planner: kind.name(),
        seed,
        solved: r.status == PlanStatus::Solved,
        cost: None,
        planning_time_s: r.time_s,
        nodes: r.nodes,
        collided: None,
        violation_t: None,
        min_clearance: None,
        end_effector_error: None,
        uav_path_length: None,
        arm_angular_displacement: None,
    };
    if out.solved {
        let e = execute(&world, &r, s.goal.point, true, cancel)?;
        out.cost = Some(r.cost);
        out.collided = Some(e.collided);
        out.violation_t = e.violation.map(|v| v.t).or(e.divergence.map(|d| d.0));
        out.min_clearance = Some(e.min_clearance).filter(|c| c.is_finite());
        out.end_effector_error = Some(e.end_effector_error);
        out.uav_path_length = Some(e.uav_path_length);
        out.arm_angular_displacement = Some(e.arm_angular_displacement);
    }
    Ok(out)
}

/// Per-planner aggregate of a campaign.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Aggregate {
    /// Planner.
    pub planner: &'static str,
    /// Runs.
    pub runs: usize,
    /// Runs that found a path.
    pub solved: usize,
    /// Solved runs whose execution with aerodynamics was collision-free.
    pub collision_free: usize,
    /// Median cost of the solved runs.
    pub median_cost: Option<f64>,
    /// Median planning time \[s\].
    pub median_planning_time_s: Option<f64>,
    /// Median UAV path length \[m\] (Fig. 22).
    pub median_uav_path_length: Option<f64>,
    /// Median arm angular displacement \[rad\] (Fig. 22).
    pub median_arm_angular_displacement: Option<f64>,
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// Aggregates the runs of one planner.
pub fn aggregate(planner: PlannerKind, runs: &[RunSummary]) -> Aggregate {
    let mine: Vec<&RunSummary> = runs
        .iter()
        .filter(|r| r.planner == planner.name())
        .collect();
    let solved: Vec<&&RunSummary> = mine.iter().filter(|r| r.solved).collect();
    Aggregate {
        planner: planner.name(),
        runs: mine.len(),
        solved: solved.len(),
        collision_free: solved.iter().filter(|r| r.collided == Some(false)).count(),
        median_cost: median(solved.iter().filter_map(|r| r.cost).collect()),
        median_planning_time_s: median(mine.iter().map(|r| r.planning_time_s).collect()),
        median_uav_path_length: median(solved.iter().filter_map(|r| r.uav_path_length).collect()),
        median_arm_angular_displacement: median(
            solved
                .iter()
                .filter_map(|r| r.arm_angular_displacement)
                .collect(),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians() {
        assert_eq!(median(vec![]), None);
        assert_eq!(median(vec![3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), Some(2.5));
    }
}
