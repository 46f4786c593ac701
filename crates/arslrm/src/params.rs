//! Parameters and configuration: plain serde data whose `Default` is the paper.
//!
//! [`VehicleParams`] defaults to Table 1 of the paper (SI units). The other
//! structs configure the aerodynamic model (eq. 8-9), the controller (section
//! 2.3), the simulator and the planner (section 4). Every struct rejects
//! unknown fields when read from a scenario file, so a typo is an error.

use crate::error::{in_range, FieldError};
use serde::{Deserialize, Serialize};

/// Physical parameters of the ARS-LRM (Table 1). SI units throughout.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleParams {
    /// UAV mass `m_a` \[kg\]; default 5.
    pub m_a: f64,
    /// UAV pitch moment of inertia `I22a` \[kg m²\]; default 0.093.
    pub i_a: f64,
    /// Arm mass `m_b` \[kg\]; default 0.3.
    pub m_b: f64,
    /// Arm centre-of-mass position as a fraction of `l_b` (`λ_b ∈ [0, 1]`); default 0.5.
    pub lambda_b: f64,
    /// Arm moment of inertia about its own centre of mass `I22b` \[kg m²\]; default 0.025.
    pub i_b: f64,
    /// End-effector point mass `m_e` \[kg\]; default 0.05.
    pub m_e: f64,
    /// Body box width `w` \[m\]; default 1.2.
    pub w: f64,
    /// Body box height `h` \[m\]; default 0.4.
    pub h: f64,
    /// Longitudinal rotor offset from the UAV centre of mass `d1` \[m\]; default 0.41.
    pub d1: f64,
    /// Vertical rotor offset from the UAV centre of mass `d3` \[m\]; default 0.2.
    pub d3: f64,
    /// Rotor radius `R` \[m\]; default 0.19.
    pub r: f64,
    /// Arm length `l_b` \[m\]; default 1.
    pub l_b: f64,
    /// Gravity acceleration `g` \[m/s²\]; default 9.81.
    pub g: f64,
}

impl Default for VehicleParams {
    fn default() -> Self {
        Self {
            m_a: 5.0,
            i_a: 0.093,
            m_b: 0.3,
            lambda_b: 0.5,
            i_b: 0.025,
            m_e: 0.05,
            w: 1.2,
            h: 0.4,
            d1: 0.41,
            d3: 0.2,
            r: 0.19,
            l_b: 1.0,
            g: 9.81,
        }
    }
}

impl VehicleParams {
    /// Total mass `m_a + m_b + m_e` \[kg\].
    pub fn total_mass(&self) -> f64 {
        self.m_a + self.m_b + self.m_e
    }
    /// `ξ_{m,1} = m_e + λ_b m_b` \[kg\] (eq. 4-5).
    pub fn xi1(&self) -> f64 {
        self.m_e + self.lambda_b * self.m_b
    }
    /// `ξ_{m,2} = m_e + λ_b² m_b` \[kg\] (eq. 4).
    pub fn xi2(&self) -> f64 {
        self.m_e + self.lambda_b * self.lambda_b * self.m_b
    }
    /// Half-diagonal of the body box \[m\]: the farthest a body point is from the UAV centre.
    pub fn body_radius(&self) -> f64 {
        0.5 * self.w.hypot(self.h)
    }

    /// Checks physical consistency; the error names the first bad field.
    pub fn validate(&self) -> Result<(), FieldError> {
        let positive = [
            ("m_a", self.m_a),
            ("i_a", self.i_a),
            ("i_b", self.i_b),
            ("w", self.w),
            ("h", self.h),
            ("r", self.r),
            ("l_b", self.l_b),
            ("g", self.g),
        ];
        let non_negative = [
            ("m_b", self.m_b),
            ("m_e", self.m_e),
            ("d1", self.d1),
            ("d3", self.d3),
        ];
        for (name, v) in positive.iter().chain(non_negative.iter()) {
            if !v.is_finite() {
                return Err(FieldError::new(
                    name.to_string(),
                    format!("must be a finite number, got {v}"),
                ));
            }
        }
        for (name, v) in positive {
            if v <= 0.0 {
                return Err(FieldError::new(name, format!("must be > 0, got {v}")));
            }
        }
        for (name, v) in non_negative {
            if v < 0.0 {
                return Err(FieldError::new(name, format!("must be >= 0, got {v}")));
            }
        }
        if !(0.0..=1.0).contains(&self.lambda_b) {
            return Err(FieldError::new(
                "lambda_b",
                format!("must be in [0, 1], got {}", self.lambda_b),
            ));
        }
        if self.d1 <= 0.0 {
            return Err(FieldError::new(
                "d1",
                "must be > 0: the pitch torque is d1 (F_L - F_R)",
            ));
        }
        Ok(())
    }
}

/// Length unit in which the ceiling-effect fit (eq. 9) takes `R`, `z` and `k2`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LengthUnit {
    /// Metres.
    M,
    /// Centimetres (the reading that reproduces the paper's pull towards the deck).
    Cm,
    /// Millimetres.
    Mm,
}

impl LengthUnit {
    /// Size of one unit in metres.
    pub fn metres(self) -> f64 {
        match self {
            LengthUnit::M => 1.0,
            LengthUnit::Cm => 0.01,
            LengthUnit::Mm => 0.001,
        }
    }
}

/// Aerodynamic model configuration (section 3, eq. 8-9).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AeroConfig {
    /// Model the ground effect (eq. 8) of surfaces below a rotor; default true.
    pub ground: bool,
    /// Model the ceiling effect (eq. 9) of surfaces above a rotor; default true.
    pub ceiling: bool,
    /// Ceiling-effect fit coefficient `k1` (dimensionless); default 6.924.
    pub k1: f64,
    /// Ceiling-effect fit offset `k2`, in `k2_unit`; default 3.782.
    pub k2: f64,
    /// Unit of `k2` (and of `R`, `z` inside the fit); default `"cm"` (see the model notes).
    pub k2_unit: LengthUnit,
    /// Full-coverage τ above which a rotor position is non-flyable; default 2.
    pub tau_max: f64,
    /// Cell size of the precomputed τ-map \[m\]; default 0.05.
    pub map_resolution: f64,
}

impl Default for AeroConfig {
    fn default() -> Self {
        Self {
            ground: true,
            ceiling: true,
            k1: 6.924,
            k2: 3.782,
            k2_unit: LengthUnit::Cm,
            tau_max: 2.0,
            map_resolution: 0.05,
        }
    }
}

impl AeroConfig {
    /// `k2` in metres.
    pub fn k2_m(&self) -> f64 {
        self.k2 * self.k2_unit.metres()
    }

    /// Checks the configuration; the error names the first bad field.
    pub fn validate(&self) -> Result<(), FieldError> {
        if !(self.k1.is_finite() && self.k1 > 0.0) {
            return Err(FieldError::new(
                "k1",
                format!("must be a finite number > 0, got {}", self.k1),
            ));
        }
        if !(self.k2.is_finite() && self.k2 >= 0.0) {
            return Err(FieldError::new(
                "k2",
                format!("must be a finite number >= 0, got {}", self.k2),
            ));
        }
        if !(self.tau_max.is_finite() && self.tau_max > 1.0) {
            return Err(FieldError::new(
                "tau_max",
                format!("must be a finite number > 1, got {}", self.tau_max),
            ));
        }
        if !(self.map_resolution.is_finite()
            && self.map_resolution >= 0.005
            && self.map_resolution <= 1.0)
        {
            return Err(FieldError::new(
                "map_resolution",
                format!("must be in [0.005, 1] m, got {}", self.map_resolution),
            ));
        }
        Ok(())
    }
}

/// Controller configuration (section 2.3): closed-loop poles and actuator limits.
///
/// Each loop is a PID on top of a model inversion, so its error obeys
/// `e''' + kd e'' + kp e' + ki e = 0`; the three poles given here (as decay
/// rates in rad/s, i.e. the poles are `-p`) fix `kd, kp, ki`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// Controller sampling rate \[Hz\]; default 200. `1/rate_hz` must be a multiple of `sim.dt`.
    pub rate_hz: f64,
    /// Horizontal position loop poles \[rad/s\]; default `[0.6, 0.8, 1.0]`.
    pub poles_x: [f64; 3],
    /// Vertical position loop poles \[rad/s\]; default `[0.8, 1.0, 1.2]`.
    pub poles_z: [f64; 3],
    /// Pitch loop poles \[rad/s\]; default `[8, 10, 12]`.
    pub poles_pitch: [f64; 3],
    /// Arm joint loop poles \[rad/s\]; default `[3, 4, 5]`.
    pub poles_arm: [f64; 3],
    /// Maximum thrust of one side (a pair of rotors) \[N\]; default 45.
    pub f_side_max: f64,
    /// Maximum arm joint torque magnitude \[N m\]; default 4.
    pub t7_max: f64,
    /// Maximum commanded pitch magnitude \[rad\]; default 0.4363 (25°).
    pub pitch_max: f64,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            rate_hz: 200.0,
            poles_x: [0.6, 0.8, 1.0],
            poles_z: [0.8, 1.0, 1.2],
            poles_pitch: [8.0, 10.0, 12.0],
            poles_arm: [3.0, 4.0, 5.0],
            f_side_max: 45.0,
            t7_max: 4.0,
            pitch_max: 25.0_f64.to_radians(),
        }
    }
}

impl ControllerConfig {
    /// Checks the configuration; the error names the first bad field.
    pub fn validate(&self) -> Result<(), FieldError> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && self.rate_hz <= 10_000.0) {
            return Err(FieldError::new(
                "rate_hz",
                format!("must be in (0, 10000] Hz, got {}", self.rate_hz),
            ));
        }
        for (name, poles) in [
            ("poles_x", self.poles_x),
            ("poles_z", self.poles_z),
            ("poles_pitch", self.poles_pitch),
            ("poles_arm", self.poles_arm),
        ] {
            if poles.iter().any(|p| !(p.is_finite() && *p > 0.0)) {
                return Err(FieldError::new(
                    name.to_string(),
                    format!(
                        "poles are decay rates and must be finite and > 0 rad/s, got {poles:?}"
                    ),
                ));
            }
        }
        if !(self.f_side_max.is_finite() && self.f_side_max > 0.0) {
            return Err(FieldError::new(
                "f_side_max",
                format!("must be a finite number > 0 N, got {}", self.f_side_max),
            ));
        }
        if !(self.t7_max.is_finite() && self.t7_max > 0.0) {
            return Err(FieldError::new(
                "t7_max",
                format!("must be a finite number > 0 N m, got {}", self.t7_max),
            ));
        }
        if !(self.pitch_max.is_finite()
            && self.pitch_max > 0.0
            && self.pitch_max < std::f64::consts::FRAC_PI_2)
        {
            return Err(FieldError::new(
                "pitch_max",
                format!("must be in (0, pi/2) rad, got {}", self.pitch_max),
            ));
        }
        Ok(())
    }
}

/// Closed-loop simulator configuration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Fixed RK4 step \[s\]; default 0.001.
    pub dt: f64,
    /// Time the vehicle keeps hovering at the end of a plan before the flight
    /// ends \[s\] (the inspection itself); default 3.
    pub hold_s: f64,
    /// A speed above this is a divergence \[m/s or rad/s\]; default 50.
    pub max_speed: f64,
    /// Evaluate the aerodynamic block (eq. 10-12) at every integration step;
    /// by default it is evaluated with each controller sample and held with
    /// the command it modifies (τ moves by < 0.2 % over one 5 ms period at
    /// 1 m/s, 0.3 m under a deck). Default false.
    pub aero_every_step: bool,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            dt: 0.001,
            hold_s: 3.0,
            max_speed: 50.0,
            aero_every_step: false,
        }
    }
}

impl SimConfig {
    /// Checks the configuration; the error names the first bad field.
    pub fn validate(&self) -> Result<(), FieldError> {
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= 0.002) {
            return Err(FieldError::new(
                "dt",
                format!("must be in (0, 0.002] s, got {}", self.dt),
            ));
        }
        if !(self.hold_s.is_finite() && (0.0..=120.0).contains(&self.hold_s)) {
            return Err(FieldError::new(
                "hold_s",
                format!("must be in [0, 120] s, got {}", self.hold_s),
            ));
        }
        if !(self.max_speed.is_finite() && self.max_speed > 0.0) {
            return Err(FieldError::new(
                "max_speed",
                format!("must be a finite number > 0, got {}", self.max_speed),
            ));
        }
        Ok(())
    }
}

/// Integration steps per controller period: `1 / rate_hz` must be a whole
/// number `n ≥ 1` of `sim.dt` steps (the controller samples and holds).
pub fn controller_steps(ctrl: &ControllerConfig, sim: &SimConfig) -> Result<u64, FieldError> {
    let period = 1.0 / ctrl.rate_hz;
    let steps = period / sim.dt;
    let whole = steps.round();
    if whole < 1.0 || !whole.is_finite() || (steps - whole).abs() > 1e-9 * steps {
        return Err(FieldError::new(
            "controller.rate_hz",
            format!(
                "the controller period 1/{} Hz = {period} s is not a whole number of sim.dt = {} s steps ({steps})",
                ctrl.rate_hz, sim.dt
            ),
        ));
    }
    Ok(whole as u64)
}

/// Planner configuration (section 4, Algorithm 1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerConfig {
    /// Iteration budget of Algorithm 1; default 1500.
    pub iterations: usize,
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
    /// Cost weight of the arm's energy `p2` (Fig. 10); default 1.
    pub p2: f64,
    /// Cost weight of time \[J/s\]; default 5.
    pub p_time: f64,
    /// Largest subtree a rewire may re-validate by closed-loop simulation; default 64.
    pub rewire_subtree_max: usize,
    /// Geometric interpolation resolution of MP-ARM edges \[m\]; default 0.02.
    pub resolution: f64,
    /// Shortcut attempts on the solution path after the search (0 = none); default 200.
    pub shortcut_attempts: usize,
    /// Samples drawn, validated in parallel and inserted per round; default 32.
    /// The tree depends on it, not on the thread count.
    pub batch: usize,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            iterations: 1500,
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
            p_time: 5.0,
            rewire_subtree_max: 64,
            resolution: 0.02,
            shortcut_attempts: 200,
            batch: 32,
        }
    }
}

impl PlannerConfig {
    /// Checks the configuration; the error names the first bad field.
    pub fn validate(&self) -> Result<(), FieldError> {
        if self.iterations == 0 || self.iterations > 10_000_000 {
            return Err(FieldError::new(
                "iterations",
                format!("must be in [1, 10000000], got {}", self.iterations),
            ));
        }
        if self.seed > i64::MAX as u64 {
            return Err(FieldError::new(
                "seed",
                format!(
                    "must be at most {} (TOML integers are 64-bit signed), got {}",
                    i64::MAX,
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
            ("p1", self.p1, 0.0, 1e6),
            ("p2", self.p2, 0.0, 1e6),
            ("p_time", self.p_time, 0.0, 1e6),
            ("resolution", self.resolution, 1e-4, 1.0),
        ];
        for (name, v, lo, hi) in checks {
            in_range(name, v, lo, hi)?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_table_1_and_valid() {
        let p = VehicleParams::default();
        assert_eq!(p.total_mass(), 5.35);
        assert!((p.xi1() - 0.2).abs() < 1e-15);
        assert!((p.xi2() - 0.125).abs() < 1e-15);
        assert!(p.validate().is_ok());
        assert!(AeroConfig::default().validate().is_ok());
        assert!(ControllerConfig::default().validate().is_ok());
        assert!(SimConfig::default().validate().is_ok());
        assert!(PlannerConfig::default().validate().is_ok());
    }

    #[test]
    fn invalid_values_name_the_field() {
        let p = VehicleParams {
            m_a: f64::NAN,
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "m_a");
        let p = VehicleParams {
            lambda_b: 1.5,
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "lambda_b");
        let s = SimConfig {
            dt: 0.01,
            ..Default::default()
        };
        assert_eq!(s.validate().unwrap_err().field, "dt");
    }

    #[test]
    fn ceiling_unit_conversion() {
        let a = AeroConfig::default();
        assert!((a.k2_m() - 0.03782).abs() < 1e-15);
    }
}
