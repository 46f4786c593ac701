//! The planner's configuration (Algorithm 1), its objective (the cost
//! weights) and MP-ARM-RADA's ensemble.
//!
//! A scenario file keeps them in three tables: `[planner]` (the search and
//! the timing of its reference: [`PlannerConfig`]'s own fields),
//! `[objective]` ([`ObjectiveConfig`]) and `[ensemble]` ([`EnsembleConfig`]).
//! In Rust the two are fields of the planner's configuration,
//! `cfg.objective.p1` and `cfg.ensemble.members`, so that
//! `plan(world, goal, cfg, kind, hooks)` keeps taking one configuration;
//! `PlannerConfig`'s own serde form is the `[planner]` table alone (it skips
//! the two; the scenario reader fills them from their tables). The
//! drivetrain constants of the cost's rotor-power model belong to the
//! vehicle: [`crate::params::DrivetrainParams`], `[vehicle.drivetrain]`.

use crate::error::{in_range, FieldError};
use serde::{Deserialize, Serialize};

/// Largest `planner.iterations` (and `max_iterations`).
pub const MAX_ITERATIONS: usize = 10_000_000;
/// Largest seed: TOML integers are 64-bit signed.
pub const MAX_SEED: u64 = i64::MAX as u64;
/// Largest MP-ARM-RADA ensemble (`ensemble.members`, perturbed worlds).
pub const MAX_ENSEMBLE: usize = 64;

/// How the planner prices the energy of a motion (`objective.energy_model`);
/// see `cost.rs` for the formulas and sources.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EnergyModel {
    /// Electrical energy of the rotors by momentum theory (induced + climb
    /// power over a figure of merit and a motor/ESC efficiency) and of the arm
    /// motor (`|T7 ω| / η` plus copper loss); hovering costs. The default.
    RotorPower,
    /// The earlier model: positive mechanical work of the lift and of the arm
    /// joint only (hovering and descending are free); time must then be priced
    /// by `p_time` (the earlier default was `p_time = 5`).
    MechanicalWork,
}

/// Planner configuration (section 4, Algorithm 1): the `[planner]` table,
/// with the objective and the ensemble beside it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerConfig {
    /// Iteration budget of Algorithm 1; default 1500.
    pub iterations: usize,
    /// When no plan is found in `iterations`, the search goes on until its
    /// first solution, up to this many iterations in all (a value not above
    /// `iterations`, such as 0, extends nothing); default 0. A solved search
    /// stops at `iterations`.
    pub max_iterations: usize,
    /// Wall-clock limit \[s\] (0 = none); default 0.
    pub time_limit_s: f64,
    /// Seed of the portable RNG; default 1.
    pub seed: u64,
    /// Probability of sampling a goal pose; default 0.1.
    pub goal_bias: f64,
    /// STEER bound on the UAV displacement of one edge \[m\]; default 1.5.
    pub step_xz: f64,
    /// STEER bound on the arm rotation of one edge \[rad\]; default 1.0.
    pub step_arm: f64,
    /// Weight of the arm angle in the planning metric \[m/rad\]; default 0.5.
    pub arm_metric_weight: f64,
    /// RRT* neighbourhood: `k = k_rrt * ln(n)` nearest nodes; default 6 (≥ e(1+1/d)).
    pub k_rrt: f64,
    /// Cruise speed of the UAV in the reference \[m/s\]; default 0.8.
    pub v_max: f64,
    /// Cruise rate of the arm in the reference \[rad/s\]; default 0.8.
    pub w_max: f64,
    /// Largest subtree a rewire may re-validate by closed-loop simulation; default 64.
    pub rewire_subtree_max: usize,
    /// Scale of MP-ARM's edge certification \[m\]; default 0.02. Every pose
    /// along an edge is certified by the clearance budgets of the poses
    /// checked; a pose within `resolution / 1000` (at least 1 µm) of the
    /// margin or a limit refuses the edge (a path touching the margin cannot
    /// be certified).
    pub resolution: f64,
    /// Shortcut attempts on the solution path after the search (0 = none); default 200.
    pub shortcut_attempts: usize,
    /// Turn the path into a smooth trajectory that passes its waypoints
    /// without stopping (a minimum-jerk spline timed to `v_max`, `a_max`,
    /// `j_max`, `w_max`, `alpha_max`, validated by the planner's own validator;
    /// `plan/smooth.rs`); false flies the paper's rest-to-rest edges; default true.
    pub smooth: bool,
    /// UAV acceleration limit of the smooth trajectory \[m/s²\]; default 1.5
    /// (a feed-forward pitch of 8.7°, a third of the controller's 25° pitch
    /// limit, leaving two thirds to feedback). At most half of what the
    /// pitch limit and the thrust limit allow is used.
    pub a_max: f64,
    /// UAV jerk limit of the smooth trajectory \[m/s³\]; default 3 (the pitch
    /// reference then turns at most about `j / g` ≈ 0.3 rad/s, which the
    /// 8-12 rad/s pitch loop follows within ~0.03 rad).
    pub j_max: f64,
    /// Arm angular acceleration limit of the smooth trajectory \[rad/s²\];
    /// default 1.5 (0.23 N m of the joint's 4 N m; at most half the torque
    /// left beside the arm's weight is used).
    pub alpha_max: f64,
    /// Samples drawn, validated in parallel and inserted per round; default 32.
    /// Samples of one round do not see each other, so rounds start small:
    /// the closed-loop planners' rounds draw 1, 2, 4, … samples up to it,
    /// MP-ARM's at most one per 16 nodes of the tree.
    /// The tree depends on it, not on the thread count.
    pub batch: usize,
    /// The cost the search minimises (`[objective]`; not part of the
    /// `[planner]` table, so serde skips it here).
    #[serde(skip)]
    pub objective: ObjectiveConfig,
    /// MP-ARM-RADA's ensemble (`[ensemble]`; not part of the `[planner]`
    /// table, so serde skips it here).
    #[serde(skip)]
    pub ensemble: EnsembleConfig,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            iterations: 1500,
            max_iterations: 0,
            time_limit_s: 0.0,
            seed: 1,
            goal_bias: 0.1,
            step_xz: 1.5,
            step_arm: 1.0,
            arm_metric_weight: 0.5,
            k_rrt: 6.0,
            v_max: 0.8,
            w_max: 0.8,
            rewire_subtree_max: 64,
            resolution: 0.02,
            shortcut_attempts: 200,
            smooth: true,
            a_max: 1.5,
            j_max: 3.0,
            alpha_max: 1.5,
            batch: 32,
            objective: ObjectiveConfig::default(),
            ensemble: EnsembleConfig::default(),
        }
    }
}

impl PlannerConfig {
    /// Checks the configuration; the error names the first bad field: a
    /// search field by its name (`iterations`), the objective's and the
    /// ensemble's by their path from here (`objective.p1`, `ensemble.members`).
    pub fn validate(&self) -> Result<(), FieldError> {
        self.validate_search()?;
        self.objective
            .validate()
            .map_err(|e| e.within("objective"))?;
        self.ensemble.validate().map_err(|e| e.within("ensemble"))
    }

    /// Checks the search settings alone (the `[planner]` table).
    pub fn validate_search(&self) -> Result<(), FieldError> {
        if self.iterations == 0 || self.iterations > MAX_ITERATIONS {
            return Err(FieldError::new(
                "iterations",
                format!("must be in [1, {MAX_ITERATIONS}], got {}", self.iterations),
            ));
        }
        if self.max_iterations > MAX_ITERATIONS {
            return Err(FieldError::new(
                "max_iterations",
                format!(
                    "must be at most {MAX_ITERATIONS}, got {}",
                    self.max_iterations
                ),
            ));
        }
        if self.seed > MAX_SEED {
            return Err(FieldError::new(
                "seed",
                format!(
                    "must be at most {MAX_SEED} (TOML integers are 64-bit signed), got {}",
                    self.seed
                ),
            ));
        }
        if self.batch == 0 || self.batch > 1024 {
            return Err(FieldError::new(
                "batch",
                format!("must be in [1, 1024], got {}", self.batch),
            ));
        }
        if self.shortcut_attempts > 1_000_000 {
            return Err(FieldError::new(
                "shortcut_attempts",
                format!("must be at most 1000000, got {}", self.shortcut_attempts),
            ));
        }
        let checks: [(&'static str, f64, f64, f64); 12] = [
            ("time_limit_s", self.time_limit_s, 0.0, 1e6),
            ("goal_bias", self.goal_bias, 0.0, 1.0),
            ("step_xz", self.step_xz, 1e-3, 100.0),
            ("step_arm", self.step_arm, 1e-3, std::f64::consts::PI),
            ("arm_metric_weight", self.arm_metric_weight, 0.0, 100.0),
            ("k_rrt", self.k_rrt, 1.0, 100.0),
            ("v_max", self.v_max, 0.05, 20.0),
            ("w_max", self.w_max, 0.05, 20.0),
            ("a_max", self.a_max, 0.01, 50.0),
            ("j_max", self.j_max, 0.01, 1000.0),
            ("alpha_max", self.alpha_max, 0.01, 1000.0),
            ("resolution", self.resolution, 1e-4, 1.0),
        ];
        for (name, v, lo, hi) in checks {
            in_range(name, v, lo, hi)?;
        }
        Ok(())
    }
}

/// What the search minimises (Fig. 10): the `[objective]` table, reached as
/// `PlannerConfig::objective`. The cost of an edge is
/// `p1 E_uav + p2 (E_arm + c_θ |Δq7|) + p_time T` (`cost.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObjectiveConfig {
    /// Cost weight of the UAV's energy `p1` (Fig. 10); default 1.
    pub p1: f64,
    /// Cost weight of the arm's energy and travel `p2` (Fig. 10); default 1.
    pub p2: f64,
    /// Price of the arm joint's travel, in units of the time it takes at
    /// `w_max` priced at the cost model's price of time (hover power plus
    /// `p_time`): a radian costs `arm_travel_weight · (P_hover + p_time) / w_max`
    /// J (816 J/rad by default, see `cost.rs`); 0 prices the arm by its
    /// motor's energy alone; default 1.
    pub arm_travel_weight: f64,
    /// Cost weight of time \[J/s\]; default 0 (with `energy_model = "rotor_power"`
    /// hover power already prices time; set 5 with `"mechanical_work"` for the earlier model).
    pub p_time: f64,
    /// Energy model of the cost (`"rotor_power"` or `"mechanical_work"`); default `"rotor_power"`.
    pub energy_model: EnergyModel,
}

impl Default for ObjectiveConfig {
    fn default() -> Self {
        Self {
            p1: 1.0,
            p2: 1.0,
            arm_travel_weight: 1.0,
            p_time: 0.0,
            energy_model: EnergyModel::RotorPower,
        }
    }
}

impl ObjectiveConfig {
    /// Checks the weights; the error names the first bad field.
    pub fn validate(&self) -> Result<(), FieldError> {
        for (name, v) in [
            ("p1", self.p1),
            ("p2", self.p2),
            ("arm_travel_weight", self.arm_travel_weight),
            ("p_time", self.p_time),
        ] {
            in_range(name, v, 0.0, 1e6)?;
        }
        if self.p1 + self.p2 + self.p_time <= 0.0 {
            return Err(FieldError::new(
                "p1",
                "p1, p2 and p_time cannot all be zero",
            ));
        }
        Ok(())
    }
}

/// MP-ARM-RADA's ensemble of perturbed worlds: the `[ensemble]` table,
/// reached as `PlannerConfig::ensemble`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnsembleConfig {
    /// Perturbed worlds (from `[uncertainty]`) each edge is flown in besides
    /// the nominal one; default 8.
    pub members: usize,
    /// Clearance \[m\] each perturbed world must keep beyond the safety
    /// margin (the nominal world keeps the margin): finitely many sampled
    /// worlds leave worse ones unsampled, and the buffer covers them;
    /// default 0.05 (on the bridge, seeds 1-10, 200 perturbed flights each:
    /// 4.5 % of flights crash with 0.03, 1.8 % with 0.05).
    pub buffer: f64,
    /// Clearance \[m\] the nominal world must keep beyond the safety margin,
    /// with the operational limits shrunk by as much: the response to a gust
    /// or noise at the plan's closest instant, which M sampled worlds, each
    /// with its gusts at random times, rarely test; default 0 (on the bridge,
    /// seeds 1-10, with `buffer = 0.03`: 0.02 and 0.03 lower the crashed
    /// flights from 4.5 % to 3.6 and 2.9 %, less than 0.02 more on the
    /// members does).
    pub nominal_buffer: f64,
    /// How many of the `members` worlds (at most all) are corner worlds (the
    /// strongest gust straight up once per window, see
    /// [`crate::uncertainty::Perturbation::corner`]); default 0: on the
    /// bridge, two of eight leave 20 of 50 seeds unsolved at 2000 iterations.
    pub corners: usize,
}

impl Default for EnsembleConfig {
    fn default() -> Self {
        Self {
            members: 8,
            buffer: 0.05,
            nominal_buffer: 0.0,
            corners: 0,
        }
    }
}

impl EnsembleConfig {
    /// Checks the ensemble; the error names the first bad field.
    pub fn validate(&self) -> Result<(), FieldError> {
        if self.members == 0 || self.members > MAX_ENSEMBLE {
            return Err(FieldError::new(
                "members",
                format!(
                    "must be in [1, {MAX_ENSEMBLE}] perturbed worlds, got {}",
                    self.members
                ),
            ));
        }
        for (name, b) in [
            ("buffer", self.buffer),
            ("nominal_buffer", self.nominal_buffer),
        ] {
            if !(b.is_finite() && (0.0..=1.0).contains(&b)) {
                return Err(FieldError::new(
                    name,
                    format!("must be in [0, 1] m, got {}", crate::error::num(b)),
                ));
            }
        }
        if self.corners > 64 {
            return Err(FieldError::new(
                "corners",
                format!("must be in [0, 64], got {}", self.corners),
            ));
        }
        Ok(())
    }
}

/// The `[planner]` keys of earlier files that moved, each with its new
/// dotted path; a file that still has one is refused with that path.
pub const MOVED_PLANNER_KEYS: [(&str, &str); 15] = [
    ("rho", "vehicle.drivetrain.rho"),
    ("rotor_disks", "vehicle.drivetrain.rotor_disks"),
    ("figure_of_merit", "vehicle.drivetrain.figure_of_merit"),
    ("motor_efficiency", "vehicle.drivetrain.motor_efficiency"),
    ("arm_efficiency", "vehicle.drivetrain.arm_efficiency"),
    ("arm_copper_loss", "vehicle.drivetrain.arm_copper_loss"),
    ("p1", "objective.p1"),
    ("p2", "objective.p2"),
    ("arm_travel_weight", "objective.arm_travel_weight"),
    ("p_time", "objective.p_time"),
    ("energy_model", "objective.energy_model"),
    ("ensemble", "ensemble.members"),
    ("ensemble_buffer", "ensemble.buffer"),
    ("ensemble_nominal_buffer", "ensemble.nominal_buffer"),
    ("ensemble_corners", "ensemble.corners"),
];
