//! The aerodynamic block (eq. 8-12) of `W` flights side by side (the lanes
//! of `sim::fly_lanes`), each lane bit-identical to the one-flight block.
//!
//! Each flight finds the surfaces below and above its two rotors on its
//! own (a map lookup, branchy and cheap: `TauField::lane_sides`); eq. (8)
//! and (9), the covered
//! fraction's blend, the product of the two sides (eq. 11) and eq. (10),
//! (12) are then evaluated four flights per AVX2 register, every operation
//! the scalar code's in its order (`AeroModel::side`, `block::apply`), its
//! branches as selects of both sides.

use super::AeroModel;

/// The per-rotor models and rotor offsets `d1` of `W` lanes, for
/// [`block_lanes`]; a lane whose τ field has no lane model
/// (`TauField::lane_model`) is off.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LaneAero<const W: usize> {
    on: [bool; W],
    r: [f64; W],
    k1: [f64; W],
    k2_m: [f64; W],
    tau_max: [f64; W],
    ground_dist_scale: [f64; W],
    d1: [f64; W],
}

impl<const W: usize> Default for LaneAero<W> {
    /// Every lane off.
    fn default() -> Self {
        let z = [0.0; W];
        Self {
            on: [false; W],
            r: z,
            k1: z,
            k2_m: z,
            tau_max: z,
            ground_dist_scale: z,
            d1: [1.0; W],
        }
    }
}

impl<const W: usize> LaneAero<W> {
    /// Lane `l` evaluates model `m` (off for `None`, and wherever the
    /// lanes do not run in AVX2 registers) with rotor offset `d1` \[m\].
    #[inline]
    pub(crate) fn set(&mut self, l: usize, m: Option<&AeroModel>, d1: f64) {
        self.on[l] = m.is_some() && in_registers::<W>();
        if let Some(m) = m {
            self.r[l] = m.r;
            self.k1[l] = m.k1;
            self.k2_m[l] = m.k2_m;
            self.tau_max[l] = m.tau_max;
            self.ground_dist_scale[l] = m.ground_dist_scale;
        }
        self.d1[l] = d1;
    }

    /// Whether lane `l` has a lane model.
    #[inline]
    pub(crate) fn on(&self, l: usize) -> bool {
        self.on[l]
    }
}

/// Whether [`block_lanes`] runs in AVX2 registers here.
#[inline]
fn in_registers<const W: usize>() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        crate::trig::x4::avx2() && W.is_multiple_of(crate::trig::x4::N)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// What the lanes' blocks are given: each lane's command out of effect and
/// the surfaces of its left and right rotors, as `TauField::lane_sides`
/// gives them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BlockIn<const W: usize> {
    f3: [f64; W],
    t2: [f64; W],
    /// `[d_below, f_below, d_above, f_above]` of the left and the right rotor.
    sides: [[[f64; W]; 4]; 2],
}

impl<const W: usize> Default for BlockIn<W> {
    fn default() -> Self {
        let z = [0.0; W];
        Self {
            f3: z,
            t2: z,
            sides: [[[1.0; W], z, [1.0; W], z]; 2],
        }
    }
}

impl<const W: usize> BlockIn<W> {
    /// Lane `l`'s command `(F3,OAE [N], T2,OAE [N m])` and its rotors' sides.
    #[inline(always)]
    pub(crate) fn set(&mut self, l: usize, (f3, t2): (f64, f64), sides: [[f64; 4]; 2]) {
        self.f3[l] = f3;
        self.t2[l] = t2;
        for (rotor, s) in sides.iter().enumerate() {
            for (i, v) in s.iter().enumerate() {
                self.sides[rotor][i][l] = *v;
            }
        }
    }
}

/// What the block gives a lane: `(F3, T2)` in effect and `(τ_L, τ_R)`.
pub(crate) type BlockOut = ((f64, f64), (f64, f64));

/// The block of every lane `l` that is `due` and on: `out[l]` becomes
/// `block::apply` of lane `l`'s command with `τ = m.tau_of(..)` of each
/// rotor's surfaces, bit for bit. Lanes are only on where they run in AVX2
/// registers; elsewhere the caller runs each flight's block alone.
pub(crate) fn block_lanes<const W: usize>(
    c: &LaneAero<W>,
    inp: &BlockIn<W>,
    due: &[bool; W],
    out: &mut [BlockOut; W],
) {
    #[cfg(target_arch = "x86_64")]
    {
        if in_registers::<W>() {
            // SAFETY: the CPU has AVX2 (`in_registers` checked it).
            unsafe { block_x4(c, inp, due, out) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (c, inp, due, out);
}

/// [`block_lanes`] four lanes at a time.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn block_x4<const W: usize>(
    c: &LaneAero<W>,
    inp: &BlockIn<W>,
    due: &[bool; W],
    out: &mut [BlockOut; W],
) {
    use crate::trig::x4::{lane_bits, N, V};
    use std::arch::x86_64::{_CMP_GT_OQ, _CMP_NLE_UQ};
    for at in (0..W).step_by(N) {
        let want = lane_bits(&due[..], at) & lane_bits(&c.on[..], at);
        if want == 0 {
            continue;
        }
        let k = |a: &[f64; W]| V::load(a, at);
        let (r, k1, k2, tau_max, scale, d1) = (
            k(&c.r),
            k(&c.k1),
            k(&c.k2_m),
            k(&c.tau_max),
            k(&c.ground_dist_scale),
            k(&c.d1),
        );
        let cst = |v: f64| r.splat(v);
        let (zero, one, inf) = (cst(0.0), cst(1.0), cst(f64::INFINITY));
        // `AeroModel::side` of one side of one rotor in each lane (1 where
        // there is no surface: `f = 0`).
        let side = |rotor: usize, ground: bool| {
            let at_side = |i: usize| V::load(&inp.sides[rotor][i + 2 * usize::from(!ground)], at);
            let (d, f) = (at_side(0), at_side(1));
            let full = if ground {
                // `models::tau_ground(d · scale, r)`.
                let z = d.mul(scale);
                let x = r.div(cst(4.0).mul(z));
                let den = one.sub(x.mul(x));
                let ok = z.cmp::<_CMP_GT_OQ>(zero).and(den.cmp::<_CMP_GT_OQ>(zero));
                V::select(ok, one.div(den), inf)
            } else {
                // `models::tau_ceiling(d, r, k1, k2)`.
                let zk = d.add(k2);
                let a = k1.mul(zk).mul(zk);
                let den = a.sub(r.mul(r));
                let ok = zk.cmp::<_CMP_GT_OQ>(zero).and(den.cmp::<_CMP_GT_OQ>(zero));
                V::select(ok, a.div(den), inf)
            };
            let val = V::select(
                full.cmp::<_CMP_GT_OQ>(tau_max),
                one.add(f.mul(tau_max.sub(one))),
                one.add(f.mul(full.sub(one))),
            );
            // `f <= 0` gives 1 (a NaN `f` goes on, as the scalar `if` does).
            V::select(f.cmp::<_CMP_NLE_UQ>(zero), val, one)
        };
        let tau_l = side(0, true).mul(side(0, false));
        let tau_r = side(1, true).mul(side(1, false));
        // Eq. (10) inverted, (12), (10): `block::apply`.
        let (f3, t2) = (V::load(&inp.f3, at), V::load(&inp.t2, at));
        let half = cst(0.5).mul(f3);
        let diff = cst(0.5).mul(t2).div(d1);
        let (a, b) = (tau_l.mul(half.add(diff)), tau_r.mul(half.sub(diff)));
        let (f3, t2) = (a.add(b).to_array(), d1.mul(a.sub(b)).to_array());
        let (tl, tr) = (tau_l.to_array(), tau_r.to_array());
        for l in 0..N {
            if want & (1 << l) != 0 {
                out[at + l] = ((f3[l], t2[l]), (tl[l], tr[l]));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::{block, Surface};

    /// Eight lanes of three models (one with the ground effect's distance
    /// scaled), surfaces from touching through the singular distances to
    /// far, partly covering, absent, and NaN: each lane's forces and τ are
    /// `tau_of` and `block::apply`'s, bit for bit.
    #[test]
    fn lanes_apply_the_block_as_one_flight_does() {
        let nominal = AeroModel {
            r: 0.19,
            k1: 6.924,
            k2_m: 0.03782,
            tau_max: 1.6,
            ground_dist_scale: 1.0,
            ground: true,
            ceiling: true,
        };
        let models = [
            nominal,
            AeroModel {
                k1: 5.0,
                tau_max: 1.3,
                ground_dist_scale: 1.2,
                ..nominal
            },
            AeroModel {
                r: 0.25,
                k2_m: 0.01,
                ..nominal
            },
        ];
        if !in_registers::<8>() {
            return; // no AVX2 lanes on this CPU: each flight runs its own block
        }
        let mut lc = LaneAero::<8>::default();
        for l in 0..8 {
            let m = (l != 5).then_some(&models[l % 3]);
            lc.set(l, m, 0.3 + 0.02 * l as f64);
        }
        let mut seed = 3u64;
        let mut next = || {
            seed = crate::uncertainty::mix64(seed);
            crate::uncertainty::unit(seed)
        };
        let (mut saturated, mut both) = (0, 0);
        let mut rotors = [[(None, None); 2]; 8];
        for round in 0..50_000 {
            let mut inp = BlockIn::<8>::default();
            let mut cmd = [(0.0, 0.0); 8];
            for l in 0..8 {
                let surface = |next: &mut dyn FnMut() -> f64| {
                    let u = next();
                    (u > 0.2).then(|| Surface {
                        d: if u > 0.99 {
                            f64::NAN
                        } else {
                            next() * 0.6 - 0.02
                        },
                        f: if u < 0.3 {
                            next() - 0.5
                        } else {
                            next().min(1.0)
                        },
                        id: 0,
                    })
                };
                rotors[l] = [0, 1].map(|_| (surface(&mut next), surface(&mut next)));
                cmd[l] = (40.0 + 30.0 * next(), 10.0 * next() - 5.0);
                inp.set(
                    l,
                    cmd[l],
                    rotors[l].map(|(b, a)| crate::aero::lane_sides(b, a)),
                );
                both += usize::from(rotors[l][0].0.is_some() && rotors[l][0].1.is_some() && l != 5);
            }
            let due: [bool; 8] = std::array::from_fn(|l| (round + l) % 7 != 0);
            let mut out = [((0.0, 0.0), (0.0, 0.0)); 8];
            block_lanes(&lc, &inp, &due, &mut out);
            for l in 0..8 {
                if !(due[l] && lc.on(l)) {
                    assert_eq!(out[l], ((0.0, 0.0), (0.0, 0.0)), "lane {l} untouched");
                    continue;
                }
                let m = &models[l % 3];
                let [tl, tr] = rotors[l].map(|(b, a)| m.tau_of(b, a));
                let want = (block::apply(cmd[l].0, cmd[l].1, tl, tr, lc.d1[l]), (tl, tr));
                let bits = |((a, b), (c, d)): BlockOut| [a, b, c, d].map(f64::to_bits);
                let at = &rotors[l];
                assert_eq!(bits(out[l]), bits(want), "round {round} lane {l}: {at:?}");
                let flags = rotors[l].map(|(b, a)| m.combine(b, a).non_flyable);
                saturated += usize::from(flags[0] || flags[1]);
            }
        }
        assert!(saturated > 10_000 && both > 50_000, "{saturated} {both}");
    }
}
