//! The planner's configuration (Algorithm 1, the cost weights).

use crate::error::{in_range, FieldError};
use serde::{Deserialize, Serialize};

/// Largest `planner.iterations` (and `max_iterations`).
pub const MAX_ITERATIONS: usize = 10_000_000;
/// Largest seed: TOML integers are 64-bit signed.
pub const MAX_SEED: u64 = i64::MAX as u64;
/// Largest MP-ARM-RADA ensemble (perturbed worlds).
pub const MAX_ENSEMBLE: usize = 64;

/// How the planner prices the energy of a motion (`planner.energy_model`);
/// see `plan/cost.rs` for the formulas and sources.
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

/// Planner configuration (section 4, Algorithm 1).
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
    /// Cost weight of the UAV's energy `p1` (Fig. 10); default 1.
    pub p1: f64,
    /// Cost weight of the arm's energy and travel `p2` (Fig. 10); default 1.
    pub p2: f64,
    /// Price of the arm joint's travel, in units of the time it takes at
    /// `w_max` priced at the cost model's price of time (hover power plus
    /// `p_time`): a radian costs `arm_travel_weight · (P_hover + p_time) / w_max`
    /// J (816 J/rad by default, see `plan/cost.rs`); 0 prices the arm by its
    /// motor's energy alone; default 1.
    pub arm_travel_weight: f64,
    /// Cost weight of time \[J/s\]; default 0 (with `energy_model = "rotor_power"`
    /// hover power already prices time; set 5 with `"mechanical_work"` for the earlier model).
    pub p_time: f64,
    /// Energy model of the cost (`"rotor_power"` or `"mechanical_work"`); default `"rotor_power"`.
    pub energy_model: EnergyModel,
    /// Air density ρ \[kg/m³\] of the rotor-power model; default 1.225 (ISA sea level).
    pub rho: f64,
    /// Number of rotor disks of radius `vehicle.r` sharing the lift; default 4
    /// (Table 1's vehicle is a quadrotor: each side of the planar model is a pair of rotors).
    pub rotor_disks: u32,
    /// Hover figure of merit of the rotors (ideal / actual power), in (0, 1]; default 0.65
    /// (definition: Leishman, *Principles of Helicopter Aerodynamics*, 2nd ed., 2006, ch. 2,
    /// where full-scale rotors reach 0.7-0.8 and small low-Reynolds rotors less; the
    /// project's physics notes give 0.6-0.75 for small multirotor propellers).
    pub figure_of_merit: f64,
    /// Motor + ESC efficiency of the rotor drives (shaft / electrical power), in (0, 1];
    /// default 0.85 (typical 0.8-0.9 of outrunner BLDC motors with their ESC near hover load).
    pub motor_efficiency: f64,
    /// Mechanical (gear) efficiency of the arm drive, in (0, 1]; default 0.8 (a geared servo).
    pub arm_efficiency: f64,
    /// Arm motor copper loss referred to the joint, `R / k_t²` \[W/(N m)²\]: the holding
    /// power is `arm_copper_loss · T7²`; default 0.9 (the order of a 12 V geared servo of
    /// the 8 N m class, ≈ 60 W at stall: 60 / 8² ≈ 0.9; Table 1 gives no motor).
    pub arm_copper_loss: f64,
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
    /// The first rounds draw 1, 2, 4, … samples up to it (samples of one
    /// round do not see each other, so a young tree grows a node per round).
    /// The tree depends on it, not on the thread count.
    pub batch: usize,
    /// MP-ARM-RADA: perturbed worlds (from `[uncertainty]`) each edge is
    /// flown in besides the nominal one; default 8.
    pub ensemble: usize,
    /// MP-ARM-RADA: clearance \[m\] each perturbed world must keep beyond
    /// the safety margin (the nominal world keeps the margin): finitely
    /// many sampled worlds leave worse ones unsampled, and the buffer covers
    /// them; default 0.05 (on the bridge, seeds 1-10, 200 perturbed flights
    /// each: 4.5 % of flights crash with 0.03, 1.8 % with 0.05).
    pub ensemble_buffer: f64,
    /// MP-ARM-RADA: clearance \[m\] the nominal world must keep beyond the
    /// safety margin, with the operational limits shrunk by as much: the
    /// response to a gust or noise at the plan's closest instant, which M
    /// sampled worlds, each with its gusts at random times, rarely test;
    /// default 0 (on the bridge, seeds 1-10, with `ensemble_buffer = 0.03`:
    /// 0.02 and 0.03 lower the crashed flights from 4.5 % to 3.6 and 2.9 %,
    /// less than 0.02 more on the members does).
    pub ensemble_nominal_buffer: f64,
    /// MP-ARM-RADA: how many of the `ensemble` worlds (at most all) are
    /// corner worlds (the strongest gust straight up once per window, see
    /// [`crate::uncertainty::Perturbation::corner`]); default 0: on the
    /// bridge, two of eight leave 20 of 50 seeds unsolved at 2000 iterations.
    pub ensemble_corners: usize,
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
            p1: 1.0,
            p2: 1.0,
            arm_travel_weight: 1.0,
            p_time: 0.0,
            energy_model: EnergyModel::RotorPower,
            rho: 1.225,
            rotor_disks: 4,
            figure_of_merit: 0.65,
            motor_efficiency: 0.85,
            arm_efficiency: 0.8,
            arm_copper_loss: 0.9,
            rewire_subtree_max: 64,
            resolution: 0.02,
            shortcut_attempts: 200,
            smooth: true,
            a_max: 1.5,
            j_max: 3.0,
            alpha_max: 1.5,
            batch: 32,
            ensemble: 8,
            ensemble_buffer: 0.05,
            ensemble_nominal_buffer: 0.0,
            ensemble_corners: 0,
        }
    }
}

impl PlannerConfig {
    /// Checks the configuration; the error names the first bad field.
    pub fn validate(&self) -> Result<(), FieldError> {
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
        if self.rotor_disks == 0 || self.rotor_disks > 64 {
            return Err(FieldError::new(
                "rotor_disks",
                format!("must be in [1, 64], got {}", self.rotor_disks),
            ));
        }
        let checks: [(&'static str, f64, f64, f64); 21] = [
            ("time_limit_s", self.time_limit_s, 0.0, 1e6),
            ("goal_bias", self.goal_bias, 0.0, 1.0),
            ("step_xz", self.step_xz, 1e-3, 100.0),
            ("step_arm", self.step_arm, 1e-3, std::f64::consts::PI),
            ("arm_metric_weight", self.arm_metric_weight, 0.0, 100.0),
            ("k_rrt", self.k_rrt, 1.0, 100.0),
            ("v_max", self.v_max, 0.05, 20.0),
            ("w_max", self.w_max, 0.05, 20.0),
            ("p1", self.p1, 0.0, 1e6),
            ("p2", self.p2, 0.0, 1e6),
            ("arm_travel_weight", self.arm_travel_weight, 0.0, 1e6),
            ("a_max", self.a_max, 0.01, 50.0),
            ("j_max", self.j_max, 0.01, 1000.0),
            ("alpha_max", self.alpha_max, 0.01, 1000.0),
            ("p_time", self.p_time, 0.0, 1e6),
            ("resolution", self.resolution, 1e-4, 1.0),
            ("rho", self.rho, 0.01, 10.0),
            ("figure_of_merit", self.figure_of_merit, 0.05, 1.0),
            ("motor_efficiency", self.motor_efficiency, 0.05, 1.0),
            ("arm_efficiency", self.arm_efficiency, 0.05, 1.0),
            ("arm_copper_loss", self.arm_copper_loss, 0.0, 1e3),
        ];
        for (name, v, lo, hi) in checks {
            in_range(name, v, lo, hi)?;
        }
        if self.ensemble == 0 || self.ensemble > MAX_ENSEMBLE {
            return Err(FieldError::new(
                "ensemble",
                format!(
                    "must be in [1, {MAX_ENSEMBLE}] perturbed worlds, got {}",
                    self.ensemble
                ),
            ));
        }
        for (name, b) in [
            ("ensemble_buffer", self.ensemble_buffer),
            ("ensemble_nominal_buffer", self.ensemble_nominal_buffer),
        ] {
            if !(b.is_finite() && (0.0..=1.0).contains(&b)) {
                return Err(FieldError::new(
                    name,
                    format!("must be in [0, 1] m, got {}", crate::error::num(b)),
                ));
            }
        }
        if self.ensemble_corners > 64 {
            return Err(FieldError::new(
                "ensemble_corners",
                format!("must be in [0, 64], got {}", self.ensemble_corners),
            ));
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
