//! The single-rotor τ models of section 3: τ = F3,IAE / F3,OAE (eq. 7).

use crate::math;
/// Ground effect, eq. (8) (Cheeseman-Bennett): `τ = 1 / (1 - (R / 4z)²)`.
///
/// `z` is the vertical distance \[m\] from the rotor centre to the surface
/// below, `r` the rotor radius \[m\]. Valid for `z > R/4`, where it is > 1 and
/// tends to 1 far from the ground; at `z ≤ R/4` the model has no meaning
/// (non-flyable) and this returns `f64::INFINITY`.
#[inline]
pub fn tau_ground(z: f64, r: f64) -> f64 {
    let x = r / (4.0 * z);
    let den = 1.0 - x * x;
    if z > 0.0 && den > 0.0 {
        1.0 / den
    } else {
        f64::INFINITY
    }
}

/// Ceiling effect, eq. (9): `τ = 1 / (1 - (1/k1) (R / (z + k2))²)`.
///
/// `z` is the vertical distance \[m\] from the rotor centre to the surface
/// above and `k2_m` the fit offset already converted to metres (the ratio
/// `R / (z + k2)` is dimensionless, so only `k2` carries the unit). Beyond the
/// singular distance `R/√k1 - k2` the model has no meaning and this returns
/// `f64::INFINITY`.
#[inline]
pub fn tau_ceiling(z: f64, r: f64, k1: f64, k2_m: f64) -> f64 {
    // 1 / (1 - (1/k1)(R/(z+k2))²) = k1 (z+k2)² / (k1 (z+k2)² - R²): one division.
    let zk = z + k2_m;
    let a = k1 * zk * zk;
    let den = a - r * r;
    if zk > 0.0 && den > 0.0 {
        a / den
    } else {
        f64::INFINITY
    }
}

/// Distance \[m\] at which eq. (8) is singular: `R / 4`.
pub fn ground_singular_distance(r: f64) -> f64 {
    r / 4.0
}

/// Distance \[m\] at which eq. (9) is singular: `R / √k1 - k2`.
pub fn ceiling_singular_distance(r: f64, k1: f64, k2_m: f64) -> f64 {
    r / k1.sqrt() - k2_m
}

/// Fraction of a rotor disk of radius 1 centred at 0 that lies at abscissa
/// `≤ u`: `½ + (u √(1-u²) + asin u) / π`, clamped to `[0, 1]`.
#[inline]
pub fn disk_fraction_below(u: f64) -> f64 {
    if u <= -1.0 {
        0.0
    } else if u >= 1.0 {
        1.0
    } else {
        0.5 + (u * (1.0 - u * u).sqrt() + math::asin(u)) * std::f64::consts::FRAC_1_PI
    }
}

/// Fraction of the area of a rotor disk (centre `x`, radius `r`) whose
/// projection falls on the interval `[a, b]`: how much of the rotor a
/// surface spanning `[a, b]` covers.
#[inline]
///
/// An end beyond the rotor's edge counts as exactly ±1 rotor radius, so a
/// fully covered rotor needs no `asin`.
pub fn coverage(x: f64, r: f64, a: f64, b: f64) -> f64 {
    let ua = if a > x - r { (a - x) / r } else { -1.0 };
    let ub = if b < x + r { (b - x) / r } else { 1.0 };
    (disk_fraction_below(ub) - disk_fraction_below(ua)).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    const R: f64 = 0.19;
    const K1: f64 = 6.924;
    const K2: f64 = 0.03782;

    #[test]
    fn values_of_the_model_notes() {
        assert!((tau_ground(R, R) - 16.0 / 15.0).abs() < 1e-12); // 1.067
        assert!((tau_ground(R / 2.0, R) - 4.0 / 3.0).abs() < 1e-12); // 1.333
        assert!((tau_ceiling(R, R, K1, K2) - 1.112).abs() < 5e-4);
        assert!((tau_ceiling(R / 2.0, R, K1, K2) - 1.420).abs() < 5e-4);
        assert!((tau_ceiling(0.3, R, K1, K2) - 1.048).abs() < 5e-4);
    }

    #[test]
    fn limits_far_and_near() {
        assert!((tau_ground(100.0, R) - 1.0).abs() < 1e-6);
        assert!((tau_ceiling(100.0, R, K1, K2) - 1.0).abs() < 1e-6);
        assert_eq!(tau_ground(R / 4.0, R), f64::INFINITY);
        assert_eq!(tau_ground(0.9 * R / 4.0, R), f64::INFINITY);
        let zc = ceiling_singular_distance(R, K1, K2);
        assert!((zc / R - 0.18).abs() < 0.01, "about 0.18 R: {}", zc / R);
        assert!(tau_ceiling(zc * 1.001, R, K1, K2) > 100.0);
        assert_eq!(tau_ceiling(zc * 0.999, R, K1, K2), f64::INFINITY);
        // Monotone decreasing with distance.
        let mut last = f64::INFINITY;
        for i in 1..200 {
            let z = 0.05 + 0.01 * i as f64;
            let t = tau_ground(z, R);
            assert!(t < last && t > 1.0);
            last = t;
        }
    }

    #[test]
    fn coverage_of_disk() {
        assert_eq!(coverage(0.0, R, -1.0, 1.0), 1.0);
        assert!((coverage(0.0, R, 0.0, 1.0) - 0.5).abs() < 1e-15);
        assert_eq!(coverage(0.0, R, 0.5, 1.0), 0.0);
        // Symmetric pieces add up.
        let a = coverage(0.0, R, -1.0, 0.05);
        let b = coverage(0.0, R, 0.05, 1.0);
        assert!((a + b - 1.0).abs() < 1e-15);
        // A thin strip through the centre: area ≈ 2R·δ / (π R²).
        let d = 1e-6;
        let s = coverage(0.0, R, -d / 2.0, d / 2.0);
        assert!((s - 2.0 * R * d / (std::f64::consts::PI * R * R)).abs() < 1e-12);
    }
}
