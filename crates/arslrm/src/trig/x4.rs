//! Four flights per AVX2 register: the plant step of
//! `dynamics::step_lanes` and the `sin_cos` of `trig`, written with x86-64
//! intrinsics, and the operations the lanes' controller
//! (`control::update_lanes`) and `atan2` are written in.
//!
//! The generic lane code (`[f64; W]` arrays and loops over lanes) leaves its
//! temporaries in memory: at W = 8 the RK4 step was bound by loads and
//! stores, not by arithmetic. Here every temporary is a [`V`]: `R`
//! `__m256d` of four lanes each (`R = 1`; `fly_lanes`' eight lanes are two
//! `V` stepped one after the other). `R = 1` because two live registers
//! per value spill out of the sixteen `ymm` registers (the measurements
//! are in the commit history). `trig::sin_cos4`
//! fills one register. Every operation is the scalar
//! code's operation in the scalar code's order (never fused: `_mm256_mul_pd`
//! and `_mm256_add_pd` round as `*` and `+` do), so each lane stays
//! bit-identical to the one-flight step. Lanes whose increment or argument
//! is out of the series' or the reduction's range are redone one at a time
//! by the scalar code, as the generic lanes do.
//!
//! Only compiled for x86-64. Every function here is compiled for AVX2
//! (`#[target_feature]`), so it can only be called from code that is too,
//! after [`avx2`] (which checks the CPU). (Plain `#[inline(always)]`
//! helpers calling the intrinsics can be left as calls in a build that
//! does not inline them, which costs more than the lanes save.)

use std::arch::x86_64::*;

/// True when the AVX2 lanes run: the CPU has AVX2 and the environment
/// variable `ARSLRM_NO_AVX2` is unset, empty or `0` (read once per process).
/// With it set, the lanes take the portable code, which gives the same bits:
/// `scripts/test-all` checks that.
#[inline]
pub(crate) fn avx2() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| {
        std::arch::is_x86_feature_detected!("avx2")
            && std::env::var_os("ARSLRM_NO_AVX2").is_none_or(|v| v.is_empty() || v == "0")
    })
}

/// Bit `l` set where `lanes[at + l]` is true, for the `N` lanes from `at`.
#[inline]
pub(crate) fn lane_bits(lanes: &[bool], at: usize) -> u32 {
    (0..N).filter(|&l| lanes[at + l]).fold(0, |m, l| m | 1 << l)
}

/// Registers per [`V`].
const R: usize = 1;

/// Lanes per [`V`].
pub(crate) const N: usize = 4 * R;

/// `N` `f64`, one per flight, in `R` AVX2 registers.
#[derive(Clone, Copy)]
pub(crate) struct V([__m256d; R]);

impl V {
    /// The lanes of `a`.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn from_array(a: [f64; N]) -> Self {
        Self::load(&a, 0)
    }

    /// Lanes `at..at + N` of `a`.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn load(a: &[f64], at: usize) -> Self {
        let s = &a[at..at + N];
        // SAFETY: `s` holds `N` `f64` (the slice index checked it).
        Self(std::array::from_fn(|r| unsafe {
            _mm256_loadu_pd(s.as_ptr().add(4 * r))
        }))
    }

    /// Every lane `v` (`self` is only there to keep call sites short).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn splat(self, v: f64) -> Self {
        Self([_mm256_set1_pd(v); R])
    }

    /// Stores the lanes into `a[at..at + N]`.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn store(self, a: &mut [f64], at: usize) {
        let s = &mut a[at..at + N];
        for r in 0..R {
            // SAFETY: `s` holds `N` `f64` (the slice index checked it).
            unsafe { _mm256_storeu_pd(s.as_mut_ptr().add(4 * r), self.0[r]) };
        }
    }

    /// The 4 × 4 transpose of `rows` (lane `l` of result `i` is lane `i`
    /// of `rows[l]`): four flights' `[f64; 4]` to one register per
    /// component and back, in whole-register loads and stores (a
    /// flight's state written lane by lane and then read in wider pieces
    /// stalls the processor's store forwarding).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn transpose(rows: [Self; 4]) -> [Self; 4] {
        const { assert!(R == 1, "a 4 x 4 transpose of one register each") };
        let [a, b, c, d] = rows.map(|v| v.0[0]);
        let (t0, t1) = (_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b));
        let (t2, t3) = (_mm256_unpacklo_pd(c, d), _mm256_unpackhi_pd(c, d));
        [
            Self([_mm256_permute2f128_pd(t0, t2, 0x20)]),
            Self([_mm256_permute2f128_pd(t1, t3, 0x20)]),
            Self([_mm256_permute2f128_pd(t0, t2, 0x31)]),
            Self([_mm256_permute2f128_pd(t1, t3, 0x31)]),
        ]
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn to_array(self) -> [f64; N] {
        let mut o = [0.0; N];
        for r in 0..R {
            // SAFETY: `o[4r..4r + 4]` holds four `f64`.
            unsafe { _mm256_storeu_pd(o.as_mut_ptr().add(4 * r), self.0[r]) };
        }
        o
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn add(mut self, b: Self) -> Self {
        for r in 0..R {
            self.0[r] = _mm256_add_pd(self.0[r], b.0[r]);
        }
        self
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn sub(mut self, b: Self) -> Self {
        for r in 0..R {
            self.0[r] = _mm256_sub_pd(self.0[r], b.0[r]);
        }
        self
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn mul(mut self, b: Self) -> Self {
        for r in 0..R {
            self.0[r] = _mm256_mul_pd(self.0[r], b.0[r]);
        }
        self
    }

    /// `self * b` for a constant `b`.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn mulc(self, b: f64) -> Self {
        self.mul(self.splat(b))
    }

    /// `√x` (`_mm256_sqrt_pd` rounds as `f64::sqrt` does).
    #[inline]
    #[target_feature(enable = "avx2")]
    fn sqrt(mut self) -> Self {
        for r in 0..R {
            self.0[r] = _mm256_sqrt_pd(self.0[r]);
        }
        self
    }

    /// `|x|` (the sign bit cleared, as `f64::abs`).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn abs(mut self) -> Self {
        for r in 0..R {
            self.0[r] = _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0[r]);
        }
        self
    }

    /// `self / b` (`_mm256_div_pd` rounds as `/` does).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn div(mut self, b: Self) -> Self {
        for r in 0..R {
            self.0[r] = _mm256_div_pd(self.0[r], b.0[r]);
        }
        self
    }

    /// `⌊x⌋`, exact (rounding towards -∞; `floor(-0) = -0`, NaN stays NaN).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn floor(mut self) -> Self {
        for r in 0..R {
            self.0[r] = _mm256_round_pd::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(self.0[r]);
        }
        self
    }

    /// The lanes where `self` compares true with `b` under predicate `P`
    /// (`_CMP_LT_OQ`: `x < b`, false for NaN, as Rust's `<`).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn cmp<const P: i32>(self, b: Self) -> M {
        M(std::array::from_fn(|r| {
            _mm256_cmp_pd::<P>(self.0[r], b.0[r])
        }))
    }

    /// `a` in the lanes of `m`, `b` in the others.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn select(m: M, a: Self, b: Self) -> Self {
        Self(std::array::from_fn(|r| {
            _mm256_blendv_pd(b.0[r], a.0[r], m.0[r])
        }))
    }

    /// `-x` (the sign bit flipped, as unary `-`).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn neg(mut self) -> Self {
        for r in 0..R {
            self.0[r] = _mm256_xor_pd(self.0[r], _mm256_set1_pd(-0.0));
        }
        self
    }

    /// `-x` in the lanes of `m` (the sign bit flipped, as unary `-`).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn neg_where(mut self, m: M) -> Self {
        for r in 0..R {
            let sign = _mm256_and_pd(m.0[r], _mm256_set1_pd(-0.0));
            self.0[r] = _mm256_xor_pd(self.0[r], sign);
        }
        self
    }

    /// Bit `l` set where lane `l` compares true with `b` under predicate
    /// `P` (`_CMP_GT_OQ`: `x > b`, false for NaN; `_CMP_NLT_UQ`: `!(x < b)`,
    /// true for NaN).
    #[inline]
    #[target_feature(enable = "avx2")]
    fn mask<const P: i32>(self, b: f64) -> u32 {
        let mut m = 0;
        for r in 0..R {
            let c = _mm256_cmp_pd::<P>(self.0[r], _mm256_set1_pd(b));
            m |= (_mm256_movemask_pd(c) as u32) << (4 * r);
        }
        m
    }

    /// `self` with the lanes in `mask` replaced by `f(l)`.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn patch(self, mask: u32, f: impl Fn(usize) -> f64) -> Self {
        let mut a = self.to_array();
        for (l, v) in a.iter_mut().enumerate() {
            if mask & (1 << l) != 0 {
                *v = f(l);
            }
        }
        Self::load(&a, 0)
    }
}

/// Lanes where a comparison held: each lane all ones or all zeros.
#[derive(Clone, Copy)]
pub(crate) struct M([__m256d; R]);

impl M {
    /// The lanes in both.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn and(self, b: Self) -> Self {
        Self(std::array::from_fn(|r| _mm256_and_pd(self.0[r], b.0[r])))
    }

    /// The lanes in either.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn or(self, b: Self) -> Self {
        Self(std::array::from_fn(|r| _mm256_or_pd(self.0[r], b.0[r])))
    }

    /// Bit `l` set where lane `l` is in the mask.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(crate) fn bits(self) -> u32 {
        let mut m = 0;
        for r in 0..R {
            m |= (_mm256_movemask_pd(self.0[r]) as u32) << (4 * r);
        }
        m
    }
}

/// `x + h k` lane by lane (`dynamics::axpy`).
#[inline]
#[target_feature(enable = "avx2")]
fn axpy(x: &[V; 4], k: &[V; 4], h: V) -> [V; 4] {
    std::array::from_fn(|i| x[i].add(h.mul(k[i])))
}

/// `trig::sin_cos` in `N` lanes (its `reduced` and kernels, then the C
/// library's for lanes out of the reduction's range).
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn sin_cos(x: V) -> (V, V) {
    use crate::trig::consts::*;
    let c = |v: f64| x.splat(v);
    let t = x.mulc(INV_PIO2).add(c(TOINT));
    let f = t.sub(c(TOINT));
    let r1 = x.sub(f.mulc(PIO2_1));
    let w2 = f.mulc(PIO2_2);
    let r2 = r1.sub(w2);
    let e2 = r1.sub(r2).sub(w2);
    let w3 = f.mulc(PIO2_3);
    let r = r2.sub(w3);
    let e3 = r2.sub(r).sub(w3);
    let w = f.mulc(PIO2_3T).sub(e3.add(e2));
    let y0 = r.sub(w);
    let y1 = r.sub(y0).sub(w);
    // kernel_sin(y0, y1)
    let z = y0.mul(y0);
    let zw = z.mul(z);
    let rs = c(S2)
        .add(z.mul(c(S3).add(z.mulc(S4))))
        .add(z.mul(zw).mul(c(S5).add(z.mulc(S6))));
    let v = z.mul(y0);
    let half = c(0.5);
    let sin = y0.sub(z.mul(half.mul(y1).sub(v.mul(rs))).sub(y1).sub(v.mulc(S1)));
    // kernel_cos(y0, y1)
    let rc = z
        .mul(c(C1).add(z.mul(c(C2).add(z.mulc(C3)))))
        .add(zw.mul(zw).mul(c(C4).add(z.mul(c(C5).add(z.mulc(C6))))));
    let hz = half.mul(z);
    let one = c(1.0);
    let wc = one.sub(hz);
    let cos = wc.add(one.sub(wc).sub(hz).add(z.mul(rc).sub(y0.mul(y1))));
    // Quadrant, from the low bits of `t`: swap where n is odd, negate by
    // bit 1 of n and of n + 1.
    let mut sq = sin;
    let mut cq = cos;
    for r in 0..R {
        {
            let n = _mm256_castpd_si256(t.0[r]);
            let one_i = _mm256_set1_epi64x(1);
            let two_i = _mm256_set1_epi64x(2);
            let swap = _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(n, one_i), one_i));
            let a = _mm256_blendv_pd(sin.0[r], cos.0[r], swap);
            let b = _mm256_blendv_pd(cos.0[r], sin.0[r], swap);
            let neg_a = _mm256_slli_epi64::<62>(_mm256_and_si256(n, two_i));
            let neg_b =
                _mm256_slli_epi64::<62>(_mm256_and_si256(_mm256_add_epi64(n, one_i), two_i));
            sq.0[r] = _mm256_xor_pd(a, _mm256_castsi256_pd(neg_a));
            cq.0[r] = _mm256_xor_pd(b, _mm256_castsi256_pd(neg_b));
        }
    }
    let far = x.abs().mask::<_CMP_NLT_UQ>(MEDIUM);
    if far != 0 {
        let xs = x.to_array();
        sq = sq.patch(far, |l| crate::trig::sin_cos(xs[l]).0);
        cq = cq.patch(far, |l| crate::trig::sin_cos(xs[l]).1);
    }
    (sq, cq)
}

/// `dynamics::shifted_lanes` in `N` lanes: the series of `series_shift`, then
/// `sin_cos(a + d)` one lane at a time where `|d| > 0.02`.
#[inline]
#[target_feature(enable = "avx2")]
fn shifted((s, c): (V, V), a: V, d: V) -> (V, V) {
    let d2 = d.mul(d);
    let one = d.splat(1.0);
    let sd = d.mul(
        one.sub(
            d2.mulc(1.0 / 6.0)
                .mul(one.sub(d2.mulc(1.0 / 20.0).mul(one.sub(d2.mulc(1.0 / 42.0))))),
        ),
    );
    let cd = one.sub(
        d2.mulc(0.5).mul(
            one.sub(
                d2.mulc(1.0 / 12.0)
                    .mul(one.sub(d2.mulc(1.0 / 30.0).mul(one.sub(d2.mulc(1.0 / 56.0))))),
            ),
        ),
    );
    let mut so = s.mul(cd).add(c.mul(sd));
    let mut co = c.mul(cd).sub(s.mul(sd));
    let far = d.abs().mask::<_CMP_GT_OQ>(0.02);
    if far != 0 {
        let (aa, dd) = (a.to_array(), d.to_array());
        so = so.patch(far, |l| crate::trig::sin_cos(aa[l] + dd[l]).0);
        co = co.patch(far, |l| crate::trig::sin_cos(aa[l] + dd[l]).1);
    }
    (so, co)
}

/// `dynamics::speed_bound` in `N` lanes (the same operations).
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn speed_bound(u: &[V; 4], body_radius: V, l_b: V) -> V {
    u[0].mul(u[0])
        .add(u[1].mul(u[1]))
        .sqrt()
        .add(u[2].abs().mul(body_radius))
        .add(u[2].add(u[3]).abs().mul(l_b))
}

/// `2^e`, exactly (`e` within the normal exponents).
const fn pow2(e: i64) -> f64 {
    f64::from_bits(((0x3ff + e) as u64) << 52)
}

/// musl's `hypot` scales up when the smaller magnitude is below this
/// (`ey < 0x3ff - 450`).
const HYPOT_SMALL: f64 = pow2(-450);
/// musl's `hypot` scales down from this larger magnitude on (`ex > 0x3ff + 510`).
const HYPOT_LARGE: f64 = pow2(511);
/// Below this ratio of the magnitudes the exponents differ by at most 64
/// (musl returns `x + y` beyond 64).
const HYPOT_SPREAD: f64 = pow2(64);

/// `math::hypot` (musl's `hypot`) lane by lane, bit for bit: its plain
/// case, `√(((ly + lx) + hy) + hx)` of the exact squares `h + l` of the
/// larger and the smaller magnitude (Dekker's split), in every lane; the
/// lanes where musl would scale, return early or see a zero, an infinity
/// or a NaN are redone by it.
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn hypot(x: V, y: V) -> V {
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ax.cmp::<_CMP_LT_OQ>(ay);
    let (hi, lo) = (V::select(swap, ay, ax), V::select(swap, ax, ay));
    // musl's plain case (no scaling, `ex - ey ≤ 64`, no zero, all finite),
    // or a subset of it: NaN fails every test.
    let plain = lo
        .cmp::<_CMP_GE_OQ>(lo.splat(HYPOT_SMALL))
        .and(hi.cmp::<_CMP_LT_OQ>(hi.splat(HYPOT_LARGE)))
        .and(hi.cmp::<_CMP_LT_OQ>(lo.mulc(HYPOT_SPREAD)));
    // `sq` of libm's `hypot`: `x² = hi + lo` exactly.
    let sq = |x: V| {
        let xc = x.mulc(134_217_728.0 + 1.0);
        let xh = x.sub(xc).add(xc);
        let xl = x.sub(xh);
        let h = x.mul(x);
        let l = xh.mul(xh).sub(h).add(xh.mulc(2.0).mul(xl)).add(xl.mul(xl));
        (h, l)
    };
    let (hx, lx) = sq(hi);
    let (hy, ly) = sq(lo);
    let out = ly.add(lx).add(hy).add(hx).sqrt();
    let redo = !plain.bits() & ((1 << N) - 1);
    if redo == 0 {
        return out;
    }
    let (xs, ys) = (x.to_array(), y.to_array());
    // `math::hypot` is libm's (named here directly: `math` builds on `trig`).
    out.patch(redo, |l| libm::hypot(xs[l], ys[l]))
}

/// `f64::max` lane by lane: `_mm256_max_pd` (which gives `b` when either is
/// NaN) with the lanes where only `b` is NaN set to `a`.
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn max(a: V, b: V) -> V {
    V(std::array::from_fn(|r| {
        nan_rule(_mm256_max_pd(a.0[r], b.0[r]), a.0[r], b.0[r])
    }))
}

/// `f64::max`'s and `f64::min`'s NaN rule on `m`, the `_mm256_max_pd` or
/// `_mm256_min_pd` of `a` and `b` (`b` where either is NaN): `a` where
/// only `b` is NaN.
#[inline]
#[target_feature(enable = "avx2")]
fn nan_rule(m: __m256d, a: __m256d, b: __m256d) -> __m256d {
    _mm256_blendv_pd(m, a, _mm256_cmp_pd::<_CMP_UNORD_Q>(b, b))
}

/// `f64::min` lane by lane: `_mm256_min_pd` (which gives `b` when either is
/// NaN) with the lanes where only `b` is NaN set to `a`.
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn min(a: V, b: V) -> V {
    V(std::array::from_fn(|r| {
        nan_rule(_mm256_min_pd(a.0[r], b.0[r]), a.0[r], b.0[r])
    }))
}

/// `x.clamp(lo, hi)` lane by lane, in `f64::clamp`'s operations (`lo`
/// where `x < lo`, then `hi` where `x > hi`: NaN stays NaN).
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn clamp(x: V, lo: V, hi: V) -> V {
    let x = V::select(x.cmp::<_CMP_LT_OQ>(lo), lo, x);
    V::select(x.cmp::<_CMP_GT_OQ>(hi), hi, x)
}

/// `sim::dense::speed_bound` of `N` steps `(q0, u0) → (q1, u1)`, with
/// `inv_h = 1 / h` (the same operations; lanes whose bound is NaN, where
/// the two NaN rules could pick different NaNs, are the caller's to redo).
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn dense_speed_bound(
    (q0, u0): (&[V; 4], &[V; 4]),
    (q1, u1): (&[V; 4], &[V; 4]),
    inv_h: f64,
    body_radius: V,
    l_b: V,
) -> V {
    let inv_h = body_radius.splat(inv_h);
    let mid: [V; 4] =
        std::array::from_fn(|i| q1[i].sub(q0[i]).mulc(3.0).mul(inv_h).sub(u0[i]).sub(u1[i]));
    let v2 = max(
        max(
            u0[0].mul(u0[0]).add(u0[1].mul(u0[1])),
            mid[0].mul(mid[0]).add(mid[1].mul(mid[1])),
        ),
        u1[0].mul(u1[0]).add(u1[1].mul(u1[1])),
    );
    let pitch = max(max(u0[2].abs(), mid[2].abs()), u1[2].abs());
    let arm = max(
        max(u0[2].add(u0[3]).abs(), mid[2].add(mid[3]).abs()),
        u1[2].add(u1[3]).abs(),
    );
    v2.sqrt().add(pitch.mul(body_radius)).add(arm.mul(l_b))
}

/// The constants of `N` models (`dynamics::LaneModels`).
#[derive(Clone, Copy)]
pub(crate) struct Models {
    pub(crate) m: V,
    pub(crate) k1: V,
    pub(crate) g: V,
    pub(crate) inv_m: V,
    pub(crate) inv_ia: V,
    pub(crate) inv_schur: V,
}

/// The inputs of `N` flights.
#[derive(Clone, Copy)]
pub(crate) struct Inputs {
    pub(crate) f3: V,
    pub(crate) t2: V,
    pub(crate) t7: V,
    pub(crate) fx: V,
    pub(crate) fz: V,
}

/// Eq. (3) in `N` lanes (`Model::accelerations_trig`, same operations).
#[inline]
#[target_feature(enable = "avx2")]
fn accelerations(
    p: &Models,
    inp: &Inputs,
    (s5, c5): (V, V),
    (s57, c57): (V, V),
    u: &[V; 4],
) -> [V; 4] {
    let w = u[2].add(u[3]);
    let w2 = w.mul(w);
    let ks = p.k1.mul(s57);
    let kc = p.k1.mul(c57);
    let b1 = inp.f3.mul(s5).add(kc.mul(w2)).add(inp.fx);
    let b2 = inp.f3.mul(c5).sub(p.m.mul(p.g)).sub(ks.mul(w2)).add(inp.fz);
    let b4 = inp.t7.add(kc.mul(p.g));
    let u5d = inp.t2.sub(inp.t7).mul(p.inv_ia);
    let wd = b4
        .add(ks.mul(b1).add(kc.mul(b2)).mul(p.inv_m))
        .mul(p.inv_schur);
    [
        b1.add(ks.mul(wd)).mul(p.inv_m),
        b2.add(kc.mul(wd)).mul(p.inv_m),
        u5d,
        wd.sub(u5d),
    ]
}

/// One stage at `(xq, xu)` (`Model::stage`): a macro, so that it is
/// always inlined (a `#[target_feature]` function cannot be
/// `#[inline(always)]`, and LLVM left `stage` a call whose arrays went
/// through memory).
macro_rules! stage {
    ($p:expr, $inp:expr, ($a5:expr, $t5:expr, $a57:expr, $t57:expr), $xq:expr, $xu:expr) => {{
        let (xq, xu): (&[V; 4], &[V; 4]) = ($xq, $xu);
        let d5 = xq[2].sub($a5);
        let d57 = xq[2].add(xq[3]).sub($a57);
        accelerations(
            $p,
            $inp,
            shifted($t5, $a5, d5),
            shifted($t57, $a57, d57),
            xu,
        )
    }};
}

/// One step of `N` flights by the scheme of `STAGES` stages, 3 (Ralston's
/// RK3) or 4 (RK4), with `Model::step_by`'s operations: `q`, `u` are moved
/// in place; `t5`, `t57` are `sin_cos(q5)` and `sin_cos(q5 + q7)` of the
/// start.
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn step_by<const STAGES: u8>(
    p: &Models,
    inp: &Inputs,
    q: &mut [V; 4],
    u: &mut [V; 4],
    t5: (V, V),
    t57: (V, V),
    dt: f64,
) {
    let a5 = q[2];
    let a57 = q[2].add(q[3]);
    let k1u = accelerations(p, inp, t5, t57, u);
    let half = a5.splat(0.5 * dt);
    let (x2q, x2u) = (axpy(q, u, half), axpy(u, &k1u, half));
    let k2u = stage!(p, inp, (a5, t5, a57, t57), &x2q, &x2u);
    let c3 = a5.splat(if STAGES == 4 { 0.5 * dt } else { 0.75 * dt });
    let (x3q, x3u) = (axpy(q, &x2u, c3), axpy(u, &k2u, c3));
    let k3u = stage!(p, inp, (a5, t5, a57, t57), &x3q, &x3u);
    let k1q = *u;
    if STAGES == 4 {
        let full = a5.splat(dt);
        let (x4q, x4u) = (axpy(q, &x3u, full), axpy(u, &k3u, full));
        let k4u = stage!(p, inp, (a5, t5, a57, t57), &x4q, &x4u);
        let h6 = a5.splat(dt / 6.0);
        let two = a5.splat(2.0);
        for i in 0..4 {
            let dq = k1q[i].add(two.mul(x2u[i])).add(two.mul(x3u[i])).add(x4u[i]);
            let du = k1u[i].add(two.mul(k2u[i])).add(two.mul(k3u[i])).add(k4u[i]);
            q[i] = q[i].add(h6.mul(dq));
            u[i] = u[i].add(h6.mul(du));
        }
    } else {
        let h9 = a5.splat(dt / 9.0);
        let (two, three, four) = (a5.splat(2.0), a5.splat(3.0), a5.splat(4.0));
        for i in 0..4 {
            let dq = two.mul(k1q[i]).add(three.mul(x2u[i])).add(four.mul(x3u[i]));
            let du = two.mul(k1u[i]).add(three.mul(k2u[i])).add(four.mul(k3u[i]));
            q[i] = q[i].add(h9.mul(dq));
            u[i] = u[i].add(h9.mul(du));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lanes_switch_reads_the_environment_once() {
        let off = std::env::var_os("ARSLRM_NO_AVX2").is_some_and(|v| !v.is_empty() && v != "0");
        assert_eq!(avx2(), std::arch::is_x86_feature_detected!("avx2") && !off);
        assert_eq!(avx2(), avx2());
    }

    #[test]
    fn sin_cos_in_lanes_is_the_scalar_one_bit_for_bit() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return; // nothing to compare on this CPU: the lanes never run here
        }
        // Every quadrant, the reduction's edge, beyond it, and the specials.
        let mut xs = vec![
            0.0,
            -0.0,
            1e-300,
            std::f64::consts::FRAC_PI_4,
            std::f64::consts::FRAC_PI_2,
            -std::f64::consts::PI,
            823_549.6,
            -823_549.7,
            1e6,
            1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let mut seed = 5u64;
        for i in 0..40_000 {
            seed = crate::uncertainty::mix64(seed);
            let r = crate::uncertainty::unit(seed) * 2.0 - 1.0;
            xs.push(r * [4.0, 40.0, 4e3, 9e5][i % 4]);
        }
        for c in xs.chunks_exact(N) {
            // SAFETY: the CPU has AVX2 (checked above).
            let (s, co) = unsafe { lanes(c) };
            for l in 0..N {
                let (ws, wc) = crate::trig::sin_cos(c[l]);
                assert_eq!(s[l].to_bits(), ws.to_bits(), "sin {}", c[l]);
                assert_eq!(co[l].to_bits(), wc.to_bits(), "cos {}", c[l]);
            }
        }
    }

    #[test]
    fn hypot_in_lanes_is_the_scalar_one_bit_for_bit() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return; // nothing to compare on this CPU: the lanes never run here
        }
        // Zeros, subnormals, the scaling thresholds, far-apart magnitudes,
        // equal ones, the specials; then random pairs over many exponents.
        let edge = [
            0.0,
            -0.0,
            5e-324,
            2.2e-308,
            HYPOT_SMALL,
            f64::from_bits(HYPOT_SMALL.to_bits() - 1),
            HYPOT_LARGE,
            f64::from_bits(HYPOT_LARGE.to_bits() - 1),
            1e-3,
            1.0,
            3.0,
            -4.0,
            1.8e19,
            1.9e19,
            1e300,
            f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let mut pairs: Vec<(f64, f64)> = edge
            .iter()
            .flat_map(|&a| edge.iter().map(move |&b| (a, b)))
            .collect();
        let mut seed = 9u64;
        let mut next = || {
            seed = crate::uncertainty::mix64(seed);
            crate::uncertainty::unit(seed) * 2.0 - 1.0
        };
        for i in 0..40_000 {
            let (a, b) = (next(), next());
            let (ea, eb) = ([0, 3, -20, 60, -300][i % 5], [0, -5, 30, -66, 250][i % 5]);
            pairs.push((a * 2f64.powi(ea), b * 2f64.powi(eb)));
        }
        for c in pairs.chunks(N) {
            let x: [f64; N] = std::array::from_fn(|l| c.get(l).map_or(1.0, |p| p.0));
            let y: [f64; N] = std::array::from_fn(|l| c.get(l).map_or(1.0, |p| p.1));
            // SAFETY: the CPU has AVX2 (checked above).
            let h = unsafe { hypot_lanes(&x, &y) };
            for l in 0..N {
                let want = crate::math::hypot(x[l], y[l]);
                assert_eq!(h[l].to_bits(), want.to_bits(), "hypot({}, {})", x[l], y[l]);
            }
        }
    }

    #[target_feature(enable = "avx2")]
    fn hypot_lanes(x: &[f64; N], y: &[f64; N]) -> [f64; N] {
        hypot(V::load(x, 0), V::load(y, 0)).to_array()
    }

    #[target_feature(enable = "avx2")]
    fn lanes(c: &[f64]) -> ([f64; N], [f64; N]) {
        let (s, co) = sin_cos(V::load(c, 0));
        (s.to_array(), co.to_array())
    }
}
