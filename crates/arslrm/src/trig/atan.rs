//! `atan2` in fdlibm's operations (as the `libm` crate ports them from
//! FreeBSD's `e_atan2.c` and `s_atan.c`), inlined where the controller
//! computes its pitch reference every sample: the arguments it meets take
//! one path of libm's, here without the call and the special-case tests;
//! every other argument goes to `libm::atan2` itself. The bits are libm's
//! for every argument (tested against it). `atan2_x4` takes the same path
//! four flights at a time for the lanes' controllers.
//!
//! Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved.
//! Developed at SunSoft, a Sun Microsystems, Inc. business. Permission to
//! use, copy, modify, and distribute this software is freely granted,
//! provided that this notice is preserved.

// fdlibm's constants, digit for digit as published (two are π/4 and π/2).
#![allow(clippy::excessive_precision, clippy::approx_constant)]

/// `atan(0.5)`, `atan(1)`, `atan(1.5)`, `atan(∞)`: high parts.
const ATANHI: [f64; 4] = [
    4.63647609000806093515e-01,
    7.85398163397448278999e-01,
    9.82793723247329054082e-01,
    1.57079632679489655800e+00,
];

/// ... and low parts.
const ATANLO: [f64; 4] = [
    2.26987774529616870924e-17,
    3.06161699786838301793e-17,
    1.39033110312309984516e-17,
    6.12323399573676603587e-17,
];

/// The odd and even halves of the degree-22 polynomial on `[-7/16, 7/16]`.
const AT: [f64; 11] = [
    3.33333333333329318027e-01,
    -1.99999999998764832476e-01,
    1.42857142725034663711e-01,
    -1.11111104054623557880e-01,
    9.09088713343650656196e-02,
    -7.69187620504482999495e-02,
    6.66107313738753120669e-02,
    -5.83357013379057348645e-02,
    4.97687799461593236017e-02,
    -3.65315727442169155270e-02,
    1.62858201153657823623e-02,
];

/// `2^60`: below `|y| < x · 2^60` libm's exponent-gap test (`|y/x| ≥ 2^64`
/// gives ±π/2) cannot fire.
const GAP: f64 = 1_152_921_504_606_846_976.0;

/// Four-quadrant arctangent of `y / x` \[rad\], bit for bit `libm::atan2`.
/// For `x > 0` finite, `y ≠ 0` and `|y| < x · 2^60` (libm's path
/// `±atan(|y / x|)`) it runs inline; every other argument (zeros,
/// infinities, NaN, `x < 0`, huge ratios) goes to libm.
#[inline(always)]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    if x > 0.0 && x < f64::INFINITY && y != 0.0 && y.abs() < x * GAP {
        // libm: `atan(fabs(y / x))`, negated for y < 0 (`y / x` and
        // `|y| / x` differ only in sign, both exactly rounded).
        let z = atan_of_positive((y / x).abs());
        if y < 0.0 {
            -z
        } else {
            z
        }
    } else {
        libm::atan2(y, x)
    }
}

/// libm's `atan(t)` for `0 ≤ t < 2^64` (its sign handling and `t ≥ 2^66`
/// branch are not needed here).
#[inline(always)]
fn atan_of_positive(t: f64) -> f64 {
    let ix = (t.to_bits() >> 32) as u32;
    let (x, id) = if ix < 0x3fdc_0000 {
        // |t| < 7/16
        if ix < 0x3e40_0000 {
            // |t| < 2^-27
            return t;
        }
        (t, None)
    } else if ix < 0x3ff3_0000 {
        if ix < 0x3fe6_0000 {
            // 7/16 <= t < 11/16
            ((2. * t - 1.) / (2. + t), Some(0))
        } else {
            // 11/16 <= t < 19/16
            ((t - 1.) / (t + 1.), Some(1))
        }
    } else if ix < 0x4003_8000 {
        // 19/16 <= t < 39/16
        ((t - 1.5) / (1. + 1.5 * t), Some(2))
    } else {
        // 39/16 <= t < 2^66
        (-1. / t, Some(3))
    };
    let z = x * x;
    let w = z * z;
    let s1 = z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
    let s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
    match id {
        None => x - x * (s1 + s2),
        Some(i) => ATANHI[i] - (x * (s1 + s2) - ATANLO[i] - x),
    }
}

/// [`atan2`] in `N` lanes (`x4`), bit for bit: every lane of the inline
/// path takes `atan_of_positive`'s operations on its own range (each
/// range's numerator and denominator picked first, then one division for
/// all), and the other lanes in `want` get `libm::atan2` one at a time
/// (lanes outside `want` are left unspecified).
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn atan2_x4(y: super::x4::V, x: super::x4::V, want: u32) -> super::x4::V {
    use super::x4::V;
    use std::arch::x86_64::{_CMP_GT_OQ, _CMP_LT_OQ, _CMP_NEQ_UQ};
    let c = |v: f64| x.splat(v);
    let inline = x
        .cmp::<_CMP_GT_OQ>(c(0.0))
        .and(x.cmp::<_CMP_LT_OQ>(c(f64::INFINITY)))
        .and(y.cmp::<_CMP_NEQ_UQ>(c(0.0)))
        .and(y.abs().cmp::<_CMP_LT_OQ>(x.mul(c(GAP))));
    let t = y.div(x).abs();
    // The ranges by `t` itself: for t ≥ 0, `ix < 0x3fdc_0000` (its high
    // word) is `t < 7/16`, and so on.
    let below = |hi: u64| t.cmp::<_CMP_LT_OQ>(c(f64::from_bits(hi << 32)));
    let (tiny, r0, r1, r2, r3) = (
        below(0x3e40_0000),
        below(0x3fdc_0000),
        below(0x3fe6_0000),
        below(0x3ff3_0000),
        below(0x4003_8000),
    );
    let one = c(1.0);
    let pick = |a: V, b: V, cc: V, d: V, e: V| {
        V::select(
            r0,
            a,
            V::select(r1, b, V::select(r2, cc, V::select(r3, d, e))),
        )
    };
    // t / 1 is t: the first range's `x = t` in the same division.
    let num = pick(t, c(2.).mul(t).sub(one), t.sub(one), t.sub(c(1.5)), c(-1.));
    let den = pick(one, c(2.).add(t), t.add(one), one.add(c(1.5).mul(t)), t);
    let xr = num.div(den);
    let z = xr.mul(xr);
    let w = z.mul(z);
    let k = |i: usize| c(AT[i]);
    let s1 = z.mul(
        k(0).add(w.mul(k(2).add(w.mul(k(4).add(w.mul(k(6).add(w.mul(k(8).add(w.mul(k(10))))))))))),
    );
    let s2 = w.mul(k(1).add(w.mul(k(3).add(w.mul(k(5).add(w.mul(k(7).add(w.mul(k(9))))))))));
    let s = s1.add(s2);
    let small = xr.sub(xr.mul(s));
    let part = |a: &[f64; 4]| pick(c(0.0), c(a[0]), c(a[1]), c(a[2]), c(a[3]));
    let (hi, lo) = (part(&ATANHI), part(&ATANLO));
    let big = hi.sub(xr.mul(s).sub(lo).sub(xr));
    let z = V::select(tiny, t, V::select(r0, small, big));
    let z = z.neg_where(y.cmp::<_CMP_LT_OQ>(c(0.0)));
    let rest = want & !inline.bits();
    if rest == 0 {
        return z;
    }
    let (ya, xa) = (y.to_array(), x.to_array());
    z.patch(rest, |l| libm::atan2(ya[l], xa[l]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `atan2` and `libm::atan2` give the same bits (both NaN counts as same).
    fn same(got: f64, want: f64) -> bool {
        got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan())
    }

    /// The arguments of the tests: log-uniform magnitudes over 2^-80 ..
    /// 2^80, both signs, so every branch of atan (and each side of the
    /// inline path's bounds) is met; the special values against each other
    /// and everything; the thresholds exactly, as ratios over x = 1 and 3.
    fn arguments() -> Vec<(f64, f64)> {
        let mut seed = 5u64;
        let mut next = || crate::lcg_unit(&mut seed);
        let mut val = |span: f64| {
            let m = (2.0 * next() - 1.0) * span;
            let v = m.exp2() * (1.0 + next());
            if next() < 0.5 {
                -v
            } else {
                v
            }
        };
        let mut out: Vec<(f64, f64)> = (0..2_000_000)
            .map(|i| {
                let span = if i % 2 == 0 { 4.0 } else { 80.0 };
                (val(span), val(span))
            })
            .collect();
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            f64::MAX,
            -f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            7.0 / 16.0,
            11.0 / 16.0,
            19.0 / 16.0,
            39.0 / 16.0,
            2f64.powi(-27),
            GAP,
            GAP * (1.0 - f64::EPSILON),
            2f64.powi(64),
            0.5,
            1.5,
            2.0,
        ];
        for &y in &special {
            for &x in &special {
                out.extend([(y, x), (y * 0.999_999_9, x), (y, x * 1.000_000_1)]);
            }
        }
        for t in [
            7.0 / 16.0,
            11.0 / 16.0,
            19.0 / 16.0,
            39.0 / 16.0,
            2f64.powi(-27),
        ] {
            for x in [1.0, 3.0] {
                out.extend([(t * x, x), (-t * x, x)]);
            }
        }
        out
    }

    #[test]
    fn atan2_is_libm_s_bit_for_bit() {
        let args = arguments();
        let mut inline = 0;
        for &(y, x) in &args {
            let (got, want) = (atan2(y, x), libm::atan2(y, x));
            assert!(
                same(got, want),
                "atan2({y:e}, {x:e}): {got:e} against {want:e}"
            );
            inline += usize::from(x > 0.0 && y.abs() < x * GAP);
        }
        assert!(inline > 900_000, "{inline}");
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn atan2_in_lanes_is_libm_s_bit_for_bit() {
        if !crate::trig::x4::avx2() {
            return; // nothing to compare on this CPU: the lanes never run here
        }
        let args = arguments();
        for c in args.chunks(super::super::x4::N) {
            let mut ys = [1.0; 4];
            let mut xs = [1.0; 4];
            for (l, &(y, x)) in c.iter().enumerate() {
                (ys[l], xs[l]) = (y, x);
            }
            // SAFETY: the CPU has AVX2 (checked above).
            let got = unsafe { lanes(&ys, &xs) };
            for l in 0..c.len() {
                let want = libm::atan2(ys[l], xs[l]);
                assert!(
                    same(got[l], want),
                    "atan2({:e}, {:e}) in lane {l}: {:e} against {want:e}",
                    ys[l],
                    xs[l],
                    got[l]
                );
            }
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn lanes(y: &[f64; 4], x: &[f64; 4]) -> [f64; 4] {
        use super::super::x4::V;
        atan2_x4(V::load(y, 0), V::load(x, 0), 0b1111).to_array()
    }
}
