//! `sin` and `cos` together, in plain arithmetic that also runs in lanes.
//!
//! The closed loop needs `sin_cos` of the pitch and of the arm's absolute
//! angle every step; the C library's is an opaque call per flight. This one
//! is fdlibm's (as in musl): a three-part Cody-Waite reduction by π/2 and
//! the degree-13/14 kernels on `[-π/4, π/4]`, accurate to about one ulp,
//! branch-free up to `|x| < 2^19·π/2` (larger or non-finite arguments go
//! to `libm`'s). Because it is plain arithmetic, [`sin_cos_lanes`]
//! computes `W` of them side by side, each bit-identical to [`sin_cos`],
//! and it gives the same bits on every machine (no C library, no FMA).
//!
//! Used wherever a plan, a flight or a risk takes a sine or a cosine (see
//! [`math`](crate::math)): the plant step (`dynamics`), the step's pitch and
//! the rotor positions of the aerodynamic block (`sim`,
//! `geometry::rotor_positions`), the footprint and the collision checks, the
//! perturbed worlds' noise and wind, and the edge pricing (`cost`).

// fdlibm's constants, digit for digit as published.
#![allow(clippy::excessive_precision)]

/// `atan2` inlined (fdlibm's, bit for bit libm's), and in AVX2 lanes.
mod atan;
pub(crate) use atan::atan2;
#[cfg(target_arch = "x86_64")]
pub(crate) use atan::atan2_x4;

/// The AVX2 lanes: this module's `sin_cos`, the plant step of
/// `dynamics::step_lanes` and the operations of the lanes' controllers and
/// aerodynamic blocks, with x86-64 intrinsics.
#[cfg(target_arch = "x86_64")]
pub(crate) mod x4;

/// fdlibm's constants (shared with the AVX2 lanes, `x4`).
pub(crate) mod consts {
    /// `2/π`.
    pub(crate) const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
    /// π/2 in 33-bit parts (so `n · PIO2_k` is exact) and a last tail.
    pub(crate) const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00;
    pub(crate) const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
    pub(crate) const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;
    pub(crate) const PIO2_3T: f64 = 8.478_427_660_368_899_569_97e-32;
    /// `1.5 · 2^52`: adding and subtracting it rounds to an integer, and the
    /// integer's low bits are the low bits of the sum's mantissa.
    pub(crate) const TOINT: f64 = 6_755_399_441_055_744.0;
    /// Largest `|x|` reduced here: `2^19 · π/2` (then `n` has at most 20 bits
    /// and `n · PIO2_k` is exact).
    pub(crate) const MEDIUM: f64 = 823_549.664_582_499_1;

    pub(crate) const S1: f64 = -1.666_666_666_666_663_243_48e-01;
    pub(crate) const S2: f64 = 8.333_333_333_322_489_461_24e-03;
    pub(crate) const S3: f64 = -1.984_126_982_985_794_931_34e-04;
    pub(crate) const S4: f64 = 2.755_731_370_707_006_767_89e-06;
    pub(crate) const S5: f64 = -2.505_076_025_340_686_341_95e-08;
    pub(crate) const S6: f64 = 1.589_690_995_211_550_102_21e-10;

    pub(crate) const C1: f64 = 4.166_666_666_666_660_190_37e-02;
    pub(crate) const C2: f64 = -1.388_888_888_887_410_957_49e-03;
    pub(crate) const C3: f64 = 2.480_158_728_947_672_941_78e-05;
    pub(crate) const C4: f64 = -2.755_731_435_139_066_330_35e-07;
    pub(crate) const C5: f64 = 2.087_572_321_298_174_827_90e-09;
    pub(crate) const C6: f64 = -1.135_964_755_778_819_482_65e-11;
}
use consts::*;

/// `(sin x, cos x)`.
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if near(x) {
        reduced(x)
    } else {
        far_sin_cos(x)
    }
}

/// `W` of [`sin_cos`] side by side: lane `l` of the result is
/// `sin_cos(x[l])`, bit for bit.
#[inline(always)]
pub(crate) fn sin_cos_lanes<const W: usize>(x: &[f64; W]) -> ([f64; W], [f64; W]) {
    let (mut s, mut c) = ([0.0; W], [0.0; W]);
    let mut far = false;
    for l in 0..W {
        (s[l], c[l]) = reduced(x[l]);
        far |= !near(x[l]);
    }
    if far {
        for l in 0..W {
            if !near(x[l]) {
                (s[l], c[l]) = far_sin_cos(x[l]);
            }
        }
    }
    (s, c)
}

/// Four [`sin_cos`] at once, each bit-identical to it: in one AVX2
/// register where the CPU has it (`x4::sin_cos`), else [`sin_cos_lanes`].
#[inline]
pub(crate) fn sin_cos4(x: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::trig::x4::avx2() {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { sin_cos4_avx2(x) };
        }
    }
    sin_cos_lanes(x)
}

/// [`sin_cos4`] in an AVX2 register.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn sin_cos4_avx2(x: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
    const { assert!(crate::trig::x4::N == 4) };
    let (s, c) = crate::trig::x4::sin_cos(crate::trig::x4::V::load(x, 0));
    let (s, c) = (s.to_array(), c.to_array());
    (s, c)
}

/// `libm`'s `sin` and `cos` (musl's, with the full Payne-Hanek reduction),
/// out of line: LLVM would otherwise compute them on every call and select,
/// so the fast path would pay for both.
#[cold]
#[inline(never)]
fn far_sin_cos(x: f64) -> (f64, f64) {
    (libm::sin(x), libm::cos(x))
}

/// True when `x` is reduced here (false for NaN and infinities too).
#[inline(always)]
fn near(x: f64) -> bool {
    x.abs() < MEDIUM
}

/// The reduction and the kernels, for `|x| < MEDIUM`; no branches.
#[inline(always)]
fn reduced(x: f64) -> (f64, f64) {
    // x = n π/2 + (y0 + y1), |y0 + y1| ≤ π/4 (about), in three steps so
    // that arguments near a multiple of π/2 keep their relative precision.
    let t = x * INV_PIO2 + TOINT;
    let n = t.to_bits();
    let f = t - TOINT;
    // n·PIO2_k are exact (20 × 33 bits), and so is the first difference
    // (Sterbenz); the later ones keep their rounding errors `e2`, `e3`
    // (Fast2Sum), so `x - n π/2 = r + e2 + e3 - n·PIO2_3T` to about 150
    // bits. fdlibm takes the later parts only when the first cancels; here
    // they are always taken, so there is no branch.
    let r1 = x - f * PIO2_1;
    let w2 = f * PIO2_2;
    let r2 = r1 - w2;
    let e2 = (r1 - r2) - w2;
    let w3 = f * PIO2_3;
    let r = r2 - w3;
    let e3 = (r2 - r) - w3;
    let w = f * PIO2_3T - (e3 + e2);
    let y0 = r - w;
    let y1 = (r - y0) - w;
    let sin = kernel_sin(y0, y1);
    let cos = kernel_cos(y0, y1);
    // Quadrant n mod 4: (sin, cos), (cos, -sin), (-sin, -cos), (-cos, sin).
    let swap = n & 1 != 0;
    let (a, b) = if swap { (cos, sin) } else { (sin, cos) };
    let neg_a = (n & 2) << 62;
    let neg_b = (n.wrapping_add(1) & 2) << 62;
    (
        f64::from_bits(a.to_bits() ^ neg_a),
        f64::from_bits(b.to_bits() ^ neg_b),
    )
}

/// `sin(x + y)` for `|x| ≤ π/4`, `|y|` below half an ulp of `x` (fdlibm `__sin`).
#[inline(always)]
fn kernel_sin(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    x - ((z * (0.5 * y - v * r) - y) - v * S1)
}

/// `cos(x + y)` for `|x| ≤ π/4` (fdlibm `__cos`).
#[inline(always)]
fn kernel_cos(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

    /// Distance in ulps between two finite doubles of the same sign region.
    fn ulps(a: f64, b: f64) -> u64 {
        let key = |v: f64| {
            let i = v.to_bits() as i64;
            if i < 0 {
                i64::MIN - i
            } else {
                i
            }
        };
        key(a).abs_diff(key(b))
    }

    fn lcg(seed: &mut u64) -> f64 {
        crate::lcg_unit(seed)
    }

    /// Arguments of every kind: small, the planner's angles, large, near
    /// multiples of π/2 (where the reduction cancels), and tiny.
    fn arguments() -> Vec<f64> {
        let mut seed = 3;
        let mut xs = vec![0.0, -0.0, 1e-300, -1e-300, 5e-324, FRAC_PI_4, -FRAC_PI_4];
        for k in -40..=40 {
            let m = k as f64 * FRAC_PI_2;
            xs.extend([m, m.next_up(), m.next_down()]);
        }
        for _ in 0..20_000 {
            let u = lcg(&mut seed);
            xs.push((u - 0.5) * 4.0 * PI);
            xs.push((u - 0.5) * 200.0);
            xs.push((u - 0.5) * 1.6e6);
            xs.push((u - 0.5) * 1e-3);
        }
        xs
    }

    #[test]
    fn agrees_with_the_c_library_to_an_ulp() {
        let mut worst = 0;
        for x in arguments() {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            let d = ulps(s, s0).max(ulps(c, c0));
            worst = worst.max(d);
            assert!(d <= 1, "x = {x:e}: ({s:e}, {c:e}) against ({s0:e}, {c0:e})");
        }
        assert!(worst <= 1);
    }

    #[test]
    fn exact_values_symmetry_and_the_unit_circle() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
        for x in arguments() {
            let (s, c) = sin_cos(x);
            let (sn, cn) = sin_cos(-x);
            assert_eq!((sn, cn), (-s, c), "odd sine, even cosine at {x:e}");
            assert!((s * s + c * c - 1.0).abs() < 4e-16, "x = {x:e}");
        }
    }

    #[test]
    fn large_and_non_finite_arguments_go_to_libm() {
        for x in [1e6, -3e7, 1e300] {
            assert_eq!(sin_cos(x), (libm::sin(x), libm::cos(x)));
        }
        for x in [f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan());
        }
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
    }

    #[test]
    fn lanes_are_bit_identical_to_one_at_a_time() {
        let xs = arguments();
        let mut chunks = xs.chunks_exact(8).collect::<Vec<_>>();
        let odd = [0.3, f64::NAN, 2e6, -1.0, f64::INFINITY, 7.0, -0.0, 1e-9];
        chunks.push(&odd);
        for ch in chunks {
            let x: [f64; 8] = ch.try_into().unwrap();
            let (s, c) = sin_cos_lanes(&x);
            // And four at a time (AVX2 where the CPU has it).
            let (lo, hi) = (
                sin_cos4(&x[..4].try_into().unwrap()),
                sin_cos4(&x[4..].try_into().unwrap()),
            );
            for l in 0..8 {
                let (s1, c1) = sin_cos(x[l]);
                assert_eq!(s[l].to_bits(), s1.to_bits(), "{}", x[l]);
                assert_eq!(c[l].to_bits(), c1.to_bits(), "{}", x[l]);
                let (s4, c4) = if l < 4 { lo } else { hi };
                assert_eq!(s4[l % 4].to_bits(), s1.to_bits(), "{}", x[l]);
                assert_eq!(c4[l % 4].to_bits(), c1.to_bits(), "{}", x[l]);
            }
        }
    }
}
