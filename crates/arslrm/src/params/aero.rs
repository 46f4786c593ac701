//! The aerodynamic model's configuration (eq. 8-9).

use crate::error::FieldError;
use serde::{Deserialize, Serialize};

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
                format!(
                    "must be a finite number > 0, got {}",
                    crate::error::num(self.k1)
                ),
            ));
        }
        if !(self.k2.is_finite() && self.k2 >= 0.0) {
            return Err(FieldError::new(
                "k2",
                format!(
                    "must be a finite number >= 0, got {}",
                    crate::error::num(self.k2)
                ),
            ));
        }
        if !(self.tau_max.is_finite() && self.tau_max > 1.0) {
            return Err(FieldError::new(
                "tau_max",
                format!(
                    "must be a finite number > 1, got {}",
                    crate::error::num(self.tau_max)
                ),
            ));
        }
        if !(self.map_resolution.is_finite()
            && self.map_resolution >= 0.005
            && self.map_resolution <= 1.0)
        {
            return Err(FieldError::new(
                "map_resolution",
                format!(
                    "must be in [0.005, 1] m, got {}",
                    crate::error::num(self.map_resolution)
                ),
            ));
        }
        Ok(())
    }
}
