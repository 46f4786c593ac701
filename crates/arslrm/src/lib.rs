//! # arslrm — motion planning with dynamics and aerodynamics awareness for
//! aerial long-reach manipulators
//!
//! The system of Caballero et al. (2020), "An Aerodynamic Extension for Motion
//! Planning with Dynamics Awareness in Aerial Long-Reach Manipulators".
//!
//! | paper | module |
//! |---|---|
//! | Table 1, parameters | [`params`] |
//! | eq. (3)-(5), Kane's equations of motion | [`dynamics`] |
//! | eq. (11), rotor centres; footprint | [`geometry`] |
//! | eq. (7)-(9), τ models; Fig. 9/15 τ-maps; eq. (10), (12) aerodynamic block | [`aero`] |
//! | section 2.3, model inversion + PID | [`control`] |
//! | closed-loop simulation (Fig. 13b) | [`sim`] |
//! | section 5, scenarios | [`scene`], [`scenario`], [`world`] |
//! | Fig. 10, the cost of a motion (energy, arm travel, time) | [`cost`] |
//! | section 4, Algorithm 1, MP-ARM / -DA / -ADA; section 6, execution | [`plan`] |
//! | min-jerk reference trajectories | [`trajectory`] |
//! | beyond the paper: the plane in the world (ENU, NED, WGS84); export for PX4 and ROS 2 | [`frame`], [`export`] |
//! | beyond the paper: perturbed worlds (plant, τ, wind, noise) | [`uncertainty`] |
//! | the jobs: plan → execute → document, replay, campaigns | [`pipeline`], [`report`] |
//!
//! Units are SI (m, kg, s, rad, N, N m) unless a name says otherwise. Frames:
//! x horizontal (right), z vertical (up); `q = (q1, q3, q5, q7)` = UAV centre
//! of mass x, z, UAV pitch, arm joint angle relative to the UAV.

pub mod aero;
pub mod angles;
pub mod control;
pub mod cost;
pub mod dynamics;
pub mod error;
pub mod export;
pub mod frame;
pub mod geometry;
pub mod math;
pub mod params;
pub mod pipeline;
pub mod plan;
pub mod report;
pub mod scenario;
pub mod scene;
pub mod sim;
pub mod trajectory;
pub(crate) mod trig;
pub mod uncertainty;
pub mod world;

/// A small deterministic generator for the unit tests and the τ fit's
/// bootstrap ([`aero::fit`]; no RNG dependency): Knuth's MMIX LCG, its top
/// 53 bits as a uniform number in `[0, 1)`.
pub(crate) fn lcg_unit(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64) / ((1u64 << 53) as f64)
}

pub use error::FieldError;
pub use pipeline::{
    Aggregate, Campaign, CampaignHooks, CampaignRequest, Error, FlightRequest, OutputSet,
    PlanRequest, PlanRun, ReplayRequest, Risk, RiskReport, RiskRequest, RunSummary, Stats,
};
pub use plan::{
    CostSample, Divergence, Execution, Hooks, PlanError, PlanResult, PlanStatus, PlannerKind,
    Progress, StopReason, UnknownPlanner, ViolationReport,
};
pub use report::{DocumentError, PlanDocument};
pub use scenario::{Goal, Scenario, ScenarioError, Start};
pub use world::{Flight, World};
