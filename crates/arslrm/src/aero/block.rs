//! The aerodynamic block of Fig. 13b: commanded `(F3, T2)` out of effect
//! (OAE) → per-side thrusts (eq. 10) → each multiplied by its rotor's τ
//! (eq. 12) → `(F3, T2)` in effect (IAE) that the plant receives.
//!
//! Each side stands for the pair of rotors of the quadrotor on that side.

/// Splits `(F3, T2)` into `(F_L, F_R)` by inverting eq. (10):
/// `F_L = F3/2 + T2/(2 d1)`, `F_R = F3/2 - T2/(2 d1)`.
#[inline]
pub fn split(f3: f64, t2: f64, d1: f64) -> (f64, f64) {
    let half = 0.5 * f3;
    let diff = 0.5 * t2 / d1;
    (half + diff, half - diff)
}

/// Eq. (10): `F3 = F_L + F_R`, `T2 = d1 (F_L - F_R)`.
#[inline]
pub fn combine(fl: f64, fr: f64, d1: f64) -> (f64, f64) {
    (fl + fr, d1 * (fl - fr))
}

/// Eq. (10) + (12): the force and torque the plant receives when the left
/// and right rotors see `τ_L`, `τ_R`.
#[inline]
pub fn apply(f3_oae: f64, t2_oae: f64, tau_l: f64, tau_r: f64, d1: f64) -> (f64, f64) {
    let (fl, fr) = split(f3_oae, t2_oae, d1);
    combine(tau_l * fl, tau_r * fr, d1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_tau_is_the_identity() {
        for (f3, t2) in [(52.5, 0.0), (40.0, 3.0), (70.0, -5.5), (0.0, 0.0)] {
            let (a, b) = apply(f3, t2, 1.0, 1.0, 0.41);
            assert!((a - f3).abs() < 1e-12 && (b - t2).abs() < 1e-12);
        }
    }

    #[test]
    fn unequal_tau_gives_the_pitch_torque_of_eq_10() {
        // Hover thrust, no commanded torque; the left rotor pair under a ceiling.
        let (f3, t2) = apply(52.5, 0.0, 1.2, 1.0, 0.41);
        let fl = 26.25 * 1.2;
        let fr = 26.25;
        assert!((f3 - (fl + fr)).abs() < 1e-12);
        assert!((t2 - 0.41 * (fl - fr)).abs() < 1e-12);
        assert!(t2 > 0.0, "more thrust on the left pitches towards +x");
        // Uniform τ scales both.
        let (f3, t2) = apply(50.0, 2.0, 1.1, 1.1, 0.41);
        assert!((f3 - 55.0).abs() < 1e-12 && (t2 - 2.2).abs() < 1e-12);
    }
}
