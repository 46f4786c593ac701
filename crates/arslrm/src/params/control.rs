//! The controller and the simulator: poles, limits, step and the controller period.

use crate::error::FieldError;
use serde::{Deserialize, Serialize};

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
                format!(
                    "must be in (0, 10000] Hz, got {}",
                    crate::error::num(self.rate_hz)
                ),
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
                format!(
                    "must be a finite number > 0 N, got {}",
                    crate::error::num(self.f_side_max)
                ),
            ));
        }
        if !(self.t7_max.is_finite() && self.t7_max > 0.0) {
            return Err(FieldError::new(
                "t7_max",
                format!(
                    "must be a finite number > 0 N m, got {}",
                    crate::error::num(self.t7_max)
                ),
            ));
        }
        if !(self.pitch_max.is_finite()
            && self.pitch_max > 0.0
            && self.pitch_max < std::f64::consts::FRAC_PI_2)
        {
            return Err(FieldError::new(
                "pitch_max",
                format!(
                    "must be in (0, pi/2) rad, got {}",
                    crate::error::num(self.pitch_max)
                ),
            ));
        }
        Ok(())
    }
}

/// The explicit Runge-Kutta scheme of the plant's fixed step (eq. 3 with
/// the inputs held over the step).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scheme {
    /// Ralston's third-order method, three stages (the minimum error bound
    /// of its class; Ralston 1962, Math. Comp. 16): the default, its error
    /// over the bridge campaign's flights at 5 ms is at most 2.3e-7 m
    /// (docs/performance.md).
    #[default]
    Rk3,
    /// The classical fourth-order method, four stages.
    Rk4,
}

impl Scheme {
    /// The scheme's name as the scenario spells it.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Rk3 => "rk3",
            Scheme::Rk4 => "rk4",
        }
    }

    /// Its order of accuracy.
    pub fn order(self) -> u32 {
        match self {
            Scheme::Rk3 => 3,
            Scheme::Rk4 => 4,
        }
    }
}

impl std::str::FromStr for Scheme {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "rk3" => Ok(Scheme::Rk3),
            "rk4" => Ok(Scheme::Rk4),
            _ => Err(format!("`{s}`: expected rk3 or rk4")),
        }
    }
}

/// Closed-loop simulator configuration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Fixed integration step \[s\]; default 0.005, the controller period:
    /// one step per controller sample, whose inputs it holds.
    /// `1/controller.rate_hz` must be a whole number of steps.
    pub dt: f64,
    /// Runge-Kutta scheme of each step; default `"rk3"` (Ralston's).
    pub scheme: Scheme,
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
            dt: 0.005,
            scheme: Scheme::Rk3,
            hold_s: 3.0,
            max_speed: 50.0,
            aero_every_step: false,
        }
    }
}

impl SimConfig {
    /// Checks the configuration; the error names the first bad field.
    pub fn validate(&self) -> Result<(), FieldError> {
        // Below 10 µs a flight of a minute is millions of steps per edge.
        if !(self.dt.is_finite() && (1e-5..=0.01).contains(&self.dt)) {
            return Err(FieldError::new(
                "dt",
                format!(
                    "must be in [1e-5, 0.01] s, got {}",
                    crate::error::num(self.dt)
                ),
            ));
        }
        if !(self.hold_s.is_finite() && (0.0..=120.0).contains(&self.hold_s)) {
            return Err(FieldError::new(
                "hold_s",
                format!(
                    "must be in [0, 120] s, got {}",
                    crate::error::num(self.hold_s)
                ),
            ));
        }
        if !(self.max_speed.is_finite() && self.max_speed > 0.0) {
            return Err(FieldError::new(
                "max_speed",
                format!(
                    "must be a finite number > 0, got {}",
                    crate::error::num(self.max_speed)
                ),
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
                "the controller period 1/{} Hz = {} s is not a whole number of sim.dt = {} s steps ({})",
                crate::error::num(ctrl.rate_hz),
                crate::error::num(period),
                crate::error::num(sim.dt),
                crate::error::num(steps)
            ),
        ));
    }
    Ok(whole as u64)
}

/// Most rows a flight may record (and steps a saved plan may ask to fly):
/// 50 min at the default 5 ms step (10 min at 1 ms), about 350 MB of
/// `plan.json`. A longer flight is refused before it is flown, naming
/// `sim.dt` (or the plan's `reference.k_end`).
pub const MAX_FLIGHT_ROWS: u64 = 600_000;
