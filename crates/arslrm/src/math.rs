//! The floating-point functions of every path that reaches a plan, a flight
//! or a risk, from pure Rust: the `libm` crate (musl's algorithms, ported),
//! `trig::sin_cos` (fdlibm's, in plain arithmetic) and `trig::atan2`
//! (libm's common path, inlined). The platform's C library is not used: its x86-64 variants
//! change with the CPU (FMA kernels), so the last bits, and then a verdict,
//! could differ between machines. `sqrt` and the four operations are
//! IEEE 754 exact everywhere and stay `f64`'s.

/// `sqrt(a² + b²)` without overflow (musl's `hypot`).
#[inline]
pub fn hypot(a: f64, b: f64) -> f64 {
    libm::hypot(a, b)
}

/// Natural logarithm.
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// Base-10 logarithm.
#[inline]
pub fn log10(x: f64) -> f64 {
    libm::log10(x)
}

/// `x^y`.
#[inline]
pub fn powf(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

/// Cube root.
#[inline]
pub fn cbrt(x: f64) -> f64 {
    libm::cbrt(x)
}

/// Four-quadrant arctangent of `y / x` \[rad\] (`libm`'s, bit for bit;
/// `trig::atan2` runs its common path inline).
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    crate::trig::atan2(y, x)
}

/// Arcsine \[rad\].
#[inline]
pub fn asin(x: f64) -> f64 {
    libm::asin(x)
}

/// Tangent.
#[inline]
pub fn tan(x: f64) -> f64 {
    libm::tan(x)
}

/// Sine and cosine (`trig::sin_cos`: fdlibm's, bit-identical on every machine).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    crate::trig::sin_cos(x)
}

/// Sine.
#[inline]
pub fn sin(x: f64) -> f64 {
    crate::trig::sin_cos(x).0
}

/// Cosine.
#[inline]
pub fn cos(x: f64) -> f64 {
    crate::trig::sin_cos(x).1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values worked by hand or exact in binary.
    #[test]
    fn exact_cases() {
        assert_eq!(hypot(3.0, 4.0), 5.0);
        assert_eq!(hypot(1e300, 1e300), 1e300 * std::f64::consts::SQRT_2);
        assert_eq!(ln(1.0), 0.0);
        assert_eq!(log10(1000.0), 3.0);
        assert_eq!(powf(2.0, 10.0), 1024.0);
        assert_eq!(powf(4.0, 1.5), 8.0);
        assert_eq!(cbrt(27.0), 3.0);
        assert_eq!(atan2(1.0, 1.0), std::f64::consts::FRAC_PI_4);
        assert_eq!(atan2(0.0, -1.0), std::f64::consts::PI);
        assert_eq!(asin(1.0), std::f64::consts::FRAC_PI_2);
        assert_eq!(tan(0.0), 0.0);
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert!((ln(std::f64::consts::E) - 1.0).abs() <= f64::EPSILON);
    }
}
