//! Angles: the arm joint turns a full 360°, so arm angles are compared and
//! interpolated on the circle, wrapped to `(-π, π]`.

use std::f64::consts::{PI, TAU};

/// Wraps an angle to `(-π, π]`.
///
/// ```
/// use arslrm::angles::wrap_angle;
/// use std::f64::consts::PI;
/// assert_eq!(wrap_angle(-PI), PI);
/// assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
/// ```
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let w = a - TAU * floor((a + PI) / TAU);
    if w <= -PI {
        w + TAU
    } else {
        w
    }
}

/// `f.floor()`, exact, without the C library's call for `|f| < 2^52` (the
/// planner wraps angle differences in its nearest-neighbour search).
#[inline(always)]
fn floor(f: f64) -> f64 {
    if f.abs() < 4503599627370496.0 {
        // Truncation towards zero is exact here; step down below a
        // negative; the sign of a zero is `f`'s (`floor(-0) = -0`).
        let t = f as i64 as f64;
        if t > f {
            t - 1.0
        } else {
            t.copysign(f)
        }
    } else {
        f.floor()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_into_the_half_open_interval() {
        for i in -100..=100 {
            let a = i as f64 * 0.37;
            let w = wrap_angle(a);
            assert!(w > -PI && w <= PI, "{a} -> {w}");
            assert!(((a - w) / TAU - ((a - w) / TAU).round()).abs() < 1e-9);
            assert_eq!(wrap_angle(w), w);
        }
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
    }

    #[test]
    fn floor_is_the_c_librarys() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut cases = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            1.0 - 1e-16,
            -1e-300,
            4503599627370495.5,
            -4503599627370495.5,
            4503599627370496.0,
            -4503599627370497.0,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for _ in 0..100_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            // Any sign and exponent up to 2^60, any mantissa.
            let e = (x >> 52) % 61;
            let m = f64::from_bits((x & ((1 << 52) - 1)) | (1023 << 52));
            let s = if x & 1 == 0 { 1.0 } else { -1.0 };
            cases.push(s * m * 2f64.powi(e as i32 - 3));
        }
        for f in cases {
            assert_eq!(floor(f).to_bits(), f.floor().to_bits(), "{f:e}");
        }
    }
}
