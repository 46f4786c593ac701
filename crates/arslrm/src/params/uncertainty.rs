//! How the flown world may differ from the planner's model: the scenario
//! table `[uncertainty]` (beyond the paper; sampled by [`crate::uncertainty`]).
//!
//! Every relative spread is the half-width of a uniform distribution around
//! the nominal value (`±20 %` draws a factor in `[0.8, 1.2]`), each quantity
//! independently. The defaults and where they come from:
//! * τ coefficients ±20 %: eq. (9) is a bench fit of one rotor (section 3);
//!   the fits of the literature for the same law differ by tens of percent,
//!   and a vehicle's four interacting rotors are not one bench rotor.
//! * masses ±5 %, inertias ±10 %, λ_b ±10 %: a weighed vehicle's payload,
//!   battery and wiring; inertias are computed from CAD, not measured.
//! * wind: a steady horizontal component up to 1 m/s and discrete 1-cosine
//!   gusts (EASA CS-25 § 25.341 shape) up to 1.5 m/s, in any direction of the
//!   plane, one per 8 s window, gradient time 0.5-2 s. A uniform field: near
//!   a deck the real wind is shielded and recirculates — a simplification.
//! * drag: linear rotor drag `m d v_rel`, `d = 0.35 s⁻¹` (the order Faessler
//!   et al., RA-L 2018, identified on a quadrotor), plus quadratic body drag
//!   `½ ρ C_d A |v_rel| v_rel`, `C_d A = 0.1 m²` (a 0.5 m box, `C_d ≈ 1`).
//! * feedback noise (white, Gaussian, per controller sample): 3 mm on the
//!   position, 2 mrad on the angles, 0.01 m/s and 0.01 rad/s on the rates —
//!   an RTK-GNSS/motion-capture and IMU class estimate.

use crate::error::{in_range, FieldError};
use serde::{Deserialize, Serialize};

/// The `[uncertainty]` table: distributions of the perturbed worlds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UncertaintyConfig {
    /// Relative spread of the ceiling-fit coefficients `k1`, `k2` and of the
    /// ground-effect coefficient (`1/16` in eq. 8); default 0.2.
    pub tau_rel: f64,
    /// Relative spread of the masses `m_a`, `m_b`, `m_e`; default 0.05.
    pub mass_rel: f64,
    /// Relative spread of the inertias `i_a`, `i_b`; default 0.10.
    pub inertia_rel: f64,
    /// Relative spread of the arm's centre of mass `λ_b` (kept in \[0, 1\]); default 0.10.
    pub lambda_b_rel: f64,
    /// Largest steady horizontal wind \[m/s\] (uniform in `[-x, x]`); default 1.0.
    pub wind_steady_max: f64,
    /// Largest gust amplitude \[m/s\] (uniform in `[0, x]`, direction uniform); default 1.5.
    pub gust_max: f64,
    /// One gust per window of this length \[s\], starting anywhere it fits; default 8.
    pub gust_interval_s: f64,
    /// Range of the gust gradient time `t_g` \[s\] (the gust lasts `2 t_g`); default \[0.5, 2\].
    pub gust_time_s: [f64; 2],
    /// Linear rotor drag, mass-normalised `d` \[1/s\]: `F = m d v_rel`; default 0.35.
    pub rotor_drag: f64,
    /// Body drag area `C_d A` \[m²\]: `F = ½ ρ C_d A |v_rel| v_rel`; default 0.1.
    pub drag_area_m2: f64,
    /// Air density for the body drag \[kg/m³\]; default 1.225 (ISA sea level).
    pub air_density: f64,
    /// Standard deviation of the position feedback noise (q1, q3) \[m\]; default 0.003.
    pub noise_position_m: f64,
    /// Standard deviation of the angle feedback noise (q5, q7) \[rad\]; default 0.002.
    pub noise_angle_rad: f64,
    /// Standard deviation of the rate feedback noise (u1..u7) \[m/s, rad/s\]; default 0.01.
    pub noise_rate: f64,
}

impl Default for UncertaintyConfig {
    fn default() -> Self {
        Self {
            tau_rel: 0.2,
            mass_rel: 0.05,
            inertia_rel: 0.10,
            lambda_b_rel: 0.10,
            wind_steady_max: 1.0,
            gust_max: 1.5,
            gust_interval_s: 8.0,
            gust_time_s: [0.5, 2.0],
            rotor_drag: 0.35,
            drag_area_m2: 0.1,
            air_density: 1.225,
            noise_position_m: 0.003,
            noise_angle_rad: 0.002,
            noise_rate: 0.01,
        }
    }
}

impl UncertaintyConfig {
    /// No perturbation at all (no drag either): every sampled world is the nominal one.
    pub fn none() -> Self {
        Self {
            tau_rel: 0.0,
            mass_rel: 0.0,
            inertia_rel: 0.0,
            lambda_b_rel: 0.0,
            wind_steady_max: 0.0,
            gust_max: 0.0,
            rotor_drag: 0.0,
            drag_area_m2: 0.0,
            noise_position_m: 0.0,
            noise_angle_rad: 0.0,
            noise_rate: 0.0,
            ..Self::default()
        }
    }

    /// Checks the table; the error names the first bad field.
    pub fn validate(&self) -> Result<(), FieldError> {
        // A relative spread of 1 would allow a zero mass or a τ fit of 0.
        for (f, v) in [
            ("tau_rel", self.tau_rel),
            ("mass_rel", self.mass_rel),
            ("inertia_rel", self.inertia_rel),
            ("lambda_b_rel", self.lambda_b_rel),
        ] {
            in_range(f, v, 0.0, 0.9)?;
        }
        in_range("wind_steady_max", self.wind_steady_max, 0.0, 20.0)?;
        in_range("gust_max", self.gust_max, 0.0, 20.0)?;
        in_range("gust_interval_s", self.gust_interval_s, 0.1, 3600.0)?;
        let [lo, hi] = self.gust_time_s;
        in_range("gust_time_s", lo, 0.01, 3600.0)?;
        in_range("gust_time_s", hi, lo, 3600.0)?;
        if 2.0 * hi > self.gust_interval_s {
            return Err(FieldError::new(
                "gust_time_s",
                format!(
                    "a gust lasts 2 t_g, which must fit in gust_interval_s = {} s, got t_g up to {} s",
                    crate::error::num(self.gust_interval_s),
                    crate::error::num(hi)
                ),
            ));
        }
        in_range("rotor_drag", self.rotor_drag, 0.0, 10.0)?;
        in_range("drag_area_m2", self.drag_area_m2, 0.0, 10.0)?;
        in_range("air_density", self.air_density, 0.0, 2.0)?;
        in_range("noise_position_m", self.noise_position_m, 0.0, 1.0)?;
        in_range("noise_angle_rad", self.noise_angle_rad, 0.0, 1.0)?;
        in_range("noise_rate", self.noise_rate, 0.0, 10.0)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_name_the_field() {
        assert!(UncertaintyConfig::default().validate().is_ok());
        assert!(UncertaintyConfig::none().validate().is_ok());
        let bad = UncertaintyConfig {
            mass_rel: f64::NAN,
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "mass_rel");
        let bad = UncertaintyConfig {
            gust_time_s: [0.5, 5.0],
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "gust_time_s");
        let bad = UncertaintyConfig {
            tau_rel: 1.0,
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "tau_rel");
    }
}
