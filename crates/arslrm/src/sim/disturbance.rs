//! What a perturbed world adds to the closed loop: an external force and
//! feedback noise. The paper's world has neither ([`Calm`]); the sampled
//! worlds of [`crate::uncertainty`] have both.

use crate::dynamics::State;

/// Wind and sensing errors, as pure functions of time and step (no state of
/// their own, so a flight continued from a stored [`super::SimState`] is
/// bit-identical to one flown whole).
pub trait Disturbance: Sync {
    /// What the controller is fed at step `k` when the plant is at `x`.
    fn feedback(&self, k: u64, x: &State) -> State;
    /// External force `(Fx, Fz)` \[N\] at the UAV's centre at step `k`,
    /// time `t = k dt` \[s\].
    fn force(&self, k: u64, t: f64, x: &State) -> [f64; 2];
    /// The force at step `k`, time `t`, as a drag law when it is one:
    /// `Some(d)` promises `force(k, t, x) == d.force(&x.u)` bit for bit for
    /// every `x`, so that flights stepped side by side can compute their
    /// drags together. `None` (the default): `force` is asked.
    #[inline(always)]
    fn drag(&self, _k: u64, _t: f64) -> Option<Drag> {
        None
    }
}

/// A drag force on the UAV in wind of velocity `wind` \[m/s\]:
/// `(linear + quadratic |r|) r`, with `r` the wind relative to the UAV.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drag {
    /// Wind velocity `(x, z)` \[m/s\].
    pub wind: [f64; 2],
    /// Coefficient of `r` \[N s/m\].
    pub linear: f64,
    /// Coefficient of `|r| r` \[N s²/m²\].
    pub quadratic: f64,
}

impl Drag {
    /// The force `(Fx, Fz)` \[N\] on a UAV moving at `(u[0], u[1])`.
    #[inline(always)]
    pub fn force(&self, u: &[f64; 4]) -> [f64; 2] {
        let r = [self.wind[0] - u[0], self.wind[1] - u[1]];
        let k = self.linear + self.quadratic * crate::math::hypot(r[0], r[1]);
        [k * r[0], k * r[1]]
    }
}

/// The drag laws of `W` flights and their velocities, for [`drag_lanes`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct DragIn<const W: usize> {
    w0: [f64; W],
    w1: [f64; W],
    u0: [f64; W],
    u1: [f64; W],
    linear: [f64; W],
    quadratic: [f64; W],
}

impl<const W: usize> Default for DragIn<W> {
    fn default() -> Self {
        Self {
            w0: [0.0; W],
            w1: [0.0; W],
            u0: [0.0; W],
            u1: [0.0; W],
            linear: [0.0; W],
            quadratic: [0.0; W],
        }
    }
}

impl<const W: usize> DragIn<W> {
    /// Lane `l` holds law `d` and velocities `u`.
    #[inline(always)]
    pub(crate) fn set(&mut self, l: usize, d: &Drag, u: &[f64; 4]) {
        (self.w0[l], self.w1[l]) = (d.wind[0], d.wind[1]);
        (self.u0[l], self.u1[l]) = (u[0], u[1]);
        (self.linear[l], self.quadratic[l]) = (d.linear, d.quadratic);
    }

    /// Lane `l`'s law and velocities.
    #[inline(always)]
    fn lane(&self, l: usize) -> (Drag, [f64; 4]) {
        let d = Drag {
            wind: [self.w0[l], self.w1[l]],
            linear: self.linear[l],
            quadratic: self.quadratic[l],
        };
        (d, [self.u0[l], self.u1[l], 0.0, 0.0])
    }
}

/// [`Drag::force`] of every lane in `on` into `out`, bit for bit: four lanes
/// to an AVX2 register where the CPU has it (`x4::hypot`), else lane by lane.
pub(crate) fn drag_lanes<const W: usize>(d: &DragIn<W>, on: &[bool; W], out: &mut [[f64; 2]; W]) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::trig::x4::avx2() && W.is_multiple_of(crate::trig::x4::N) {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { drag_x4(d, on, out) };
            return;
        }
    }
    for l in 0..W {
        if on[l] {
            let (law, u) = d.lane(l);
            out[l] = law.force(&u);
        }
    }
}

/// [`drag_lanes`] in AVX2 registers (the same operations in every lane).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn drag_x4<const W: usize>(d: &DragIn<W>, on: &[bool; W], out: &mut [[f64; 2]; W]) {
    use crate::trig::x4::{hypot, N, V};
    for at in (0..W).step_by(N) {
        if !on[at..at + N].iter().any(|&o| o) {
            continue;
        }
        let r0 = V::load(&d.w0, at).sub(V::load(&d.u0, at));
        let r1 = V::load(&d.w1, at).sub(V::load(&d.u1, at));
        let k = V::load(&d.linear, at).add(V::load(&d.quadratic, at).mul(hypot(r0, r1)));
        let (f0, f1) = (k.mul(r0).to_array(), k.mul(r1).to_array());
        for l in 0..N {
            if on[at + l] {
                out[at + l] = [f0[l], f1[l]];
            }
        }
    }
}

/// No disturbance: exact feedback, no external force (the paper's world).
#[derive(Clone, Copy, Debug, Default)]
pub struct Calm;

impl Disturbance for Calm {
    #[inline(always)]
    fn feedback(&self, _k: u64, x: &State) -> State {
        *x
    }
    #[inline(always)]
    fn force(&self, _k: u64, _t: f64, _x: &State) -> [f64; 2] {
        [0.0, 0.0]
    }
}

impl<D: Disturbance> Disturbance for &D {
    #[inline(always)]
    fn feedback(&self, k: u64, x: &State) -> State {
        (**self).feedback(k, x)
    }
    #[inline(always)]
    fn force(&self, k: u64, t: f64, x: &State) -> [f64; 2] {
        (**self).force(k, t, x)
    }
    #[inline(always)]
    fn drag(&self, k: u64, t: f64) -> Option<Drag> {
        (**self).drag(k, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lanes' drags are `Drag::force` bit for bit, in every lane that is
    /// on (and leave the others), over winds and speeds from calm to gale.
    #[test]
    fn drags_in_lanes_are_the_scalar_ones_bit_for_bit() {
        let mut seed = 11u64;
        let mut next = || {
            seed = crate::uncertainty::mix64(seed);
            crate::uncertainty::unit(seed) * 2.0 - 1.0
        };
        for round in 0..5_000 {
            let mut d = DragIn::<8>::default();
            let mut laws = Vec::new();
            let on: [bool; 8] = std::array::from_fn(|l| (round + l) % 3 != 0);
            for l in 0..8 {
                let scale = [1e-3, 0.5, 5.0, 40.0][(round + l) % 4];
                let law = Drag {
                    wind: [scale * next(), scale * next()],
                    linear: 0.3 * next().abs(),
                    quadratic: 0.05 * next().abs(),
                };
                let u = [scale * next(), scale * next(), next(), next()];
                // Exactly no relative wind on one axis now and then.
                let u = if round % 7 == 0 {
                    [law.wind[0], u[1], u[2], u[3]]
                } else {
                    u
                };
                d.set(l, &law, &u);
                laws.push((law, u));
            }
            let mut out = [[f64::NAN; 2]; 8];
            drag_lanes(&d, &on, &mut out);
            for (l, (law, u)) in laws.iter().enumerate() {
                let want = if on[l] { law.force(u) } else { [f64::NAN; 2] };
                assert_eq!(out[l].map(f64::to_bits), want.map(f64::to_bits), "lane {l}");
            }
        }
    }
}
