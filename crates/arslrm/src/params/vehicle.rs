//! The vehicle: Table 1.

use crate::error::{num, FieldError};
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
        Ok(())
    }
}
