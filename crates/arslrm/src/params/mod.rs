//! Parameters and configuration: plain serde data whose `Default` is the paper.
//!
//! [`VehicleParams`] defaults to Table 1 of the paper (SI units), with the
//! drivetrain constants of the energy model ([`DrivetrainParams`]). The other
//! structs configure the aerodynamic model (eq. 8-9), the controller (section
//! 2.3), the simulator and the planner (section 4) with its objective and
//! ensemble. Every struct rejects
//! unknown fields when read from a scenario file, so a typo is an error.

mod aero;
mod control;
mod frame;
mod planner;
mod uncertainty;
mod vehicle;

pub use aero::{AeroConfig, LengthUnit};
pub use control::{controller_steps, ControllerConfig, Scheme, SimConfig, MAX_FLIGHT_ROWS};
pub use frame::{Facing, FrameConfig};
pub use planner::{
    EnergyModel, EnsembleConfig, ObjectiveConfig, PlannerConfig, MAX_ENSEMBLE, MAX_ITERATIONS,
    MAX_SEED, MOVED_PLANNER_KEYS,
};
pub use uncertainty::UncertaintyConfig;
pub use vehicle::{DrivetrainParams, VehicleParams};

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
            dt: 0.02,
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
