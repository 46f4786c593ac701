//! The vehicle: Table 1.

use crate::error::{in_range, num, FieldError};
use crate::math;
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
    /// The drivetrain constants of the planner's rotor-power cost model
    /// (`[vehicle.drivetrain]`).
    pub drivetrain: DrivetrainParams,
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
            drivetrain: DrivetrainParams::default(),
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
        0.5 * math::hypot(self.w, self.h)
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
                return Err(FieldError::new(
                    name,
                    format!("must be > 0, got {}", num(v)),
                ));
            }
        }
        for (name, v) in non_negative {
            if v < 0.0 {
                return Err(FieldError::new(
                    name,
                    format!("must be >= 0, got {}", num(v)),
                ));
            }
        }
        if !(0.0..=1.0).contains(&self.lambda_b) {
            return Err(FieldError::new(
                "lambda_b",
                format!("must be in [0, 1], got {}", num(self.lambda_b)),
            ));
        }
        if self.d1 <= 0.0 {
            return Err(FieldError::new(
                "d1",
                "must be > 0: the pitch torque is d1 (F_L - F_R)",
            ));
        }
        self.drivetrain
            .validate()
            .map_err(|e| e.within("drivetrain"))
    }
}

/// The drivetrain: how the rotors and the arm motor turn electrical power
/// into lift and torque, for the planner's `"rotor_power"` energy model
/// (`cost.rs`). The `[vehicle.drivetrain]` table, `vehicle.drivetrain`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DrivetrainParams {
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
}

impl Default for DrivetrainParams {
    fn default() -> Self {
        Self {
            rho: 1.225,
            rotor_disks: 4,
            figure_of_merit: 0.65,
            motor_efficiency: 0.85,
            arm_efficiency: 0.8,
            arm_copper_loss: 0.9,
        }
    }
}

impl DrivetrainParams {
    /// Checks the constants; the error names the first bad field.
    pub fn validate(&self) -> Result<(), FieldError> {
        if self.rotor_disks == 0 || self.rotor_disks > 64 {
            return Err(FieldError::new(
                "rotor_disks",
                format!("must be in [1, 64], got {}", self.rotor_disks),
            ));
        }
        for (name, v, lo, hi) in [
            ("rho", self.rho, 0.01, 10.0),
            ("figure_of_merit", self.figure_of_merit, 0.05, 1.0),
            ("motor_efficiency", self.motor_efficiency, 0.05, 1.0),
            ("arm_efficiency", self.arm_efficiency, 0.05, 1.0),
            ("arm_copper_loss", self.arm_copper_loss, 0.0, 1e3),
        ] {
            in_range(name, v, lo, hi)?;
        }
        Ok(())
    }
}
