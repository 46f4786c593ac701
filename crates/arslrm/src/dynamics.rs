//! Planar multibody dynamics of the ARS-LRM: Kane's equations (3)-(5).
//!
//! `A(q) u̇ = B(q, u, F3, T2, T7)` with `q = (q1, q3, q5, q7)`, `u = q̇` (eq. 2).
//! The structure of `A` gives a closed-form solve: rows 3 and 4 differ only in
//! `I22a u̇5`, so `u̇5 = (B3 - B4) / I22a`; the rest is a 3×3 system in
//! `(u̇1, u̇3, ω̇)` with `ω = u5 + u7`, eliminated by hand. No LU, no heap.
//!
//! Eq. (3) is written once for `f64` (`eq3`): the one-flight step and the
//! portable lanes (`step_lanes` without AVX2) call it, lane by lane. The AVX2
//! lanes (`trig/x4.rs`) write it a second time with intrinsics: an intrinsic is
//! only inlined into a function compiled for AVX2, and a shared generic
//! kernel would reach it through a trait method that is not (`trig/x4.rs` says
//! why that costs more than the lanes save). The test
//! `lanes_step_like_one_flight_bit_for_bit_in_both_builds` holds the two to
//! the same bits.

use crate::params::{Scheme, VehicleParams};
use crate::trig::{sin_cos, sin_cos_lanes};
use nalgebra::{Matrix4, Vector4};

/// Generalized coordinates and speeds `(q, u)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct State {
    /// `(q1, q3, q5, q7)`: UAV x \[m\], UAV z \[m\], pitch \[rad\], arm joint \[rad\].
    pub q: [f64; 4],
    /// `(u1, u3, u5, u7)` = `q̇` (eq. 2).
    pub u: [f64; 4],
}

/// Generalized forces: lift `F3` \[N\] along `a3`, pitch torque `T2` \[N m\],
/// arm joint torque `T7` \[N m\], and an external force at the UAV's centre
/// `(Fx, Fz)` \[N\] (wind in a perturbed world; zero in the paper's model).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Inputs {
    /// Total lift `F3` \[N\].
    pub f3: f64,
    /// Pitch torque on the UAV `T2` \[N m\].
    pub t2: f64,
    /// Arm joint torque `T7` \[N m\].
    pub t7: f64,
    /// External horizontal force at the UAV's centre \[N\] (enters eq. 5's `B1`).
    pub fx: f64,
    /// External vertical force at the UAV's centre \[N\] (enters `B2`).
    pub fz: f64,
}

/// `sin_cos(q5)` and `sin_cos(q5 + q7)` of a state: what eq. (3), the
/// controller's inversion and the aerodynamic block read of its angles,
/// computed once per step and handed to each of them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct StepTrig {
    /// `sin_cos(q5)`.
    pub(crate) t5: (f64, f64),
    /// `sin_cos(q5 + q7)`.
    pub(crate) t57: (f64, f64),
}

impl StepTrig {
    /// The angles' sines and cosines of configuration `q`.
    #[inline(always)]
    pub(crate) fn of(q: &[f64; 4]) -> Self {
        // Side by side (two lanes, bit for bit two `sin_cos`): the two
        // angles' chains overlap.
        let (s, c) = sin_cos_lanes(&[q[2], q[2] + q[3]]);
        Self {
            t5: (s[0], c[0]),
            t57: (s[1], c[1]),
        }
    }
}

impl Default for StepTrig {
    /// The angles of `q5 = q7 = 0`.
    fn default() -> Self {
        Self {
            t5: (0.0, 1.0),
            t57: (0.0, 1.0),
        }
    }
}

/// The equations of motion, with the parameter combinations precomputed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Model {
    /// Parameters this model was built from.
    pub params: VehicleParams,
    m: f64,
    k1: f64,
    j77: f64,
    ia: f64,
    g: f64,
    inv_m: f64,
    inv_ia: f64,
    inv_schur: f64,
}

impl Model {
    /// Builds the model of `params` (assumed validated).
    pub fn new(params: VehicleParams) -> Self {
        let m = params.total_mass();
        let k1 = params.l_b * params.xi1();
        let j77 = params.i_b + params.l_b * params.l_b * params.xi2();
        Self {
            params,
            m,
            k1,
            j77,
            ia: params.i_a,
            g: params.g,
            inv_m: 1.0 / m,
            inv_ia: 1.0 / params.i_a,
            // Schur complement of the translational block: J77 - (l_b ξ1)² / m > 0.
            inv_schur: 1.0 / (j77 - k1 * k1 / m),
        }
    }

    /// Total mass `m_a + m_b + m_e` \[kg\].
    pub fn total_mass(&self) -> f64 {
        self.m
    }

    /// `l_b ξ_{m,1}` \[kg m\]: the arm's first mass moment about the joint.
    pub fn arm_moment(&self) -> f64 {
        self.k1
    }

    /// `I22b + l_b² ξ_{m,2}` \[kg m²\]: the arm's inertia about the joint.
    pub fn arm_inertia(&self) -> f64 {
        self.j77
    }

    /// Mass matrix `A(q)` of eq. (4).
    pub fn mass_matrix(&self, q: &[f64; 4]) -> Matrix4<f64> {
        let (s, c) = sin_cos(q[2] + q[3]);
        let a = -self.k1 * s;
        let b = -self.k1 * c;
        let j = self.j77;
        Matrix4::new(
            self.m,
            0.0,
            a,
            a, //
            0.0,
            self.m,
            b,
            b, //
            a,
            b,
            self.ia + j,
            j, //
            a,
            b,
            j,
            j,
        )
    }

    /// Forcing vector `B(q, u, F3, T2, T7)` of eq. (5).
    #[inline]
    pub fn forcing(&self, q: &[f64; 4], u: &[f64; 4], inp: &Inputs) -> [f64; 4] {
        let (s5, c5) = sin_cos(q[2]);
        let (s57, c57) = sin_cos(q[2] + q[3]);
        let w = u[2] + u[3];
        let w2 = w * w;
        let kc = self.k1 * c57;
        [
            inp.f3 * s5 + kc * w2 + inp.fx,
            inp.f3 * c5 - self.m * self.g - self.k1 * s57 * w2 + inp.fz,
            inp.t2 + kc * self.g,
            inp.t7 + kc * self.g,
        ]
    }

    /// Forcing vector as an nalgebra vector (for API users).
    pub fn forcing_vector(&self, q: &[f64; 4], u: &[f64; 4], inp: &Inputs) -> Vector4<f64> {
        Vector4::from(self.forcing(q, u, inp))
    }

    /// Generalized accelerations `u̇ = A⁻¹ B` (eq. 3), in closed form.
    #[inline]
    pub fn accelerations(&self, q: &[f64; 4], u: &[f64; 4], inp: &Inputs) -> [f64; 4] {
        self.accelerations_trig(sin_cos(q[2]), sin_cos(q[2] + q[3]), u, inp)
    }

    /// Eq. (3) with `sin_cos(q5)` and `sin_cos(q5 + q7)` already known.
    #[inline(always)]
    fn accelerations_trig(
        &self,
        (s5, c5): (f64, f64),
        (s57, c57): (f64, f64),
        u: &[f64; 4],
        inp: &Inputs,
    ) -> [f64; 4] {
        let c = Eq3Consts {
            m: self.m,
            k1: self.k1,
            g: self.g,
            inv_m: self.inv_m,
            inv_ia: self.inv_ia,
            inv_schur: self.inv_schur,
        };
        eq3(&c, inp, (s5, c5), (s57, c57), u[2] + u[3])
    }

    /// Kinetic energy `½ uᵀ A u` \[J\].
    pub fn kinetic_energy(&self, q: &[f64; 4], u: &[f64; 4]) -> f64 {
        let (s, c) = sin_cos(q[2] + q[3]);
        let w = u[2] + u[3];
        0.5 * self.m * (u[0] * u[0] + u[1] * u[1]) - self.k1 * w * (s * u[0] + c * u[1])
            + 0.5 * self.j77 * w * w
            + 0.5 * self.ia * u[2] * u[2]
    }

    /// Potential energy `g (m q3 - l_b ξ1 sin θ)` \[J\], `θ = q5 + q7`.
    pub fn potential_energy(&self, q: &[f64; 4]) -> f64 {
        self.g * (self.m * q[1] - self.k1 * sin_cos(q[2] + q[3]).0)
    }

    /// Total mechanical energy \[J\]: conserved when `F3 = T2 = T7 = 0`.
    pub fn energy(&self, s: &State) -> f64 {
        self.kinetic_energy(&s.q, &s.u) + self.potential_energy(&s.q)
    }

    /// Lift that holds the vehicle still with pitch 0 and the arm at absolute
    /// angle `θ`: hover needs `F3 = m g`, `T7 = -l_b ξ1 g cos θ`, `T2 = T7`.
    pub fn hover_inputs(&self, theta: f64) -> Inputs {
        let t7 = -self.k1 * self.g * sin_cos(theta).1;
        Inputs {
            f3: self.m * self.g,
            t2: t7,
            t7,
            ..Default::default()
        }
    }

    /// Derivative of the state `(q̇, u̇)` (eq. 2-3).
    pub fn derivative(&self, s: &State, inp: &Inputs) -> State {
        State {
            q: s.u,
            u: self.accelerations(&s.q, &s.u, inp),
        }
    }

    /// One classical RK4 step of length `dt` with inputs held constant.
    ///
    /// The stage angles differ from the step's by `h·u` (milliradians), so
    /// their sines and cosines come from the step's by the angle-addition
    /// formulas with a short Taylor series of the increment (exact to
    /// rounding for increments below 0.02 rad; larger ones call `sin_cos`):
    /// two `sin_cos` per step instead of eight.
    #[inline]
    pub fn rk4_step(&self, s: &State, inp: &Inputs, dt: f64) -> State {
        self.rk4_step_trig(s, inp, dt, sin_cos(s.q[2]))
    }

    /// [`Model::rk4_step`] with `sin_cos(q5)` of `s` already known.
    #[inline]
    pub fn rk4_step_trig(&self, s: &State, inp: &Inputs, dt: f64, t5: (f64, f64)) -> State {
        let t57 = sin_cos(s.q[2] + s.q[3]);
        self.step_by::<4>(s, inp, dt, StepTrig { t5, t57 })
    }

    /// One step of length `dt` with inputs held constant, by `scheme`
    /// (the stage angles' sines and cosines as in [`Model::rk4_step`]).
    #[inline]
    pub fn step(&self, s: &State, inp: &Inputs, dt: f64, scheme: Scheme) -> State {
        let tr = StepTrig::of(&s.q);
        match scheme {
            Scheme::Rk3 => self.step_by::<3>(s, inp, dt, tr),
            Scheme::Rk4 => self.step_by::<4>(s, inp, dt, tr),
        }
    }

    /// One step by the scheme of `STAGES` stages, 3 (Ralston's
    /// third-order method, Ralston 1962: nodes 0, 1/2, 3/4, each stage from
    /// the one before, weights 2/9, 3/9, 4/9) or 4 (classical RK4), with
    /// both angles' `sin_cos` of `s` already known.
    #[inline(always)]
    pub(crate) fn step_by<const STAGES: u8>(
        &self,
        s: &State,
        inp: &Inputs,
        dt: f64,
        tr: StepTrig,
    ) -> State {
        let StepTrig { t5, t57 } = tr;
        let a5 = s.q[2];
        let a57 = s.q[2] + s.q[3];
        let k1 = State {
            q: s.u,
            u: self.accelerations_trig(t5, t57, &s.u, inp),
        };
        let base = (a5, t5, a57, t57);
        let k2 = self.stage(&axpy(s, &k1, 0.5 * dt), inp, base);
        let c3 = if STAGES == 4 { 0.5 } else { 0.75 };
        let k3 = self.stage(&axpy(s, &k2, c3 * dt), inp, base);
        let mut out = *s;
        if STAGES == 4 {
            let k4 = self.stage(&axpy(s, &k3, dt), inp, base);
            let h6 = dt / 6.0;
            for i in 0..4 {
                out.q[i] += h6 * (k1.q[i] + 2.0 * k2.q[i] + 2.0 * k3.q[i] + k4.q[i]);
                out.u[i] += h6 * (k1.u[i] + 2.0 * k2.u[i] + 2.0 * k3.u[i] + k4.u[i]);
            }
        } else {
            let h9 = dt / 9.0;
            for i in 0..4 {
                out.q[i] += h9 * (2.0 * k1.q[i] + 3.0 * k2.q[i] + 4.0 * k3.q[i]);
                out.u[i] += h9 * (2.0 * k1.u[i] + 3.0 * k2.u[i] + 4.0 * k3.u[i]);
            }
        }
        out
    }

    /// One Runge-Kutta stage at `x`: its derivative, with the stage angles' sines
    /// and cosines shifted from the step's `(a5, t5)` and `(a57, t57)`.
    /// Inlined, so that the stages' chain stays in registers.
    #[inline(always)]
    fn stage(
        &self,
        x: &State,
        inp: &Inputs,
        (a5, t5, a57, t57): (f64, (f64, f64), f64, (f64, f64)),
    ) -> State {
        let d5 = x.q[2] - a5;
        let d57 = x.q[2] + x.q[3] - a57;
        // Both angles side by side, in two lanes.
        let (s, c) = shifted_lanes((&[t5.0, t57.0], &[t5.1, t57.1]), &[a5, a57], &[d5, d57]);
        State {
            q: x.u,
            u: self.accelerations_trig((s[0], c[0]), (s[1], c[1]), &x.u, inp),
        }
    }
}

/// The constants of `W` models side by side, for [`step_lanes`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct LaneModels<const W: usize> {
    m: [f64; W],
    k1: [f64; W],
    g: [f64; W],
    inv_m: [f64; W],
    inv_ia: [f64; W],
    inv_schur: [f64; W],
    body_radius: [f64; W],
    l_b: [f64; W],
}

impl<const W: usize> LaneModels<W> {
    /// Every lane holding `model`.
    pub(crate) fn splat(model: &Model) -> Self {
        let mut out = Self {
            m: [0.0; W],
            k1: [0.0; W],
            g: [0.0; W],
            inv_m: [0.0; W],
            inv_ia: [0.0; W],
            inv_schur: [0.0; W],
            body_radius: [0.0; W],
            l_b: [0.0; W],
        };
        for l in 0..W {
            out.set(l, model);
        }
        out
    }

    /// Lane `l` holds `model`.
    #[inline]
    pub(crate) fn set(&mut self, l: usize, model: &Model) {
        self.m[l] = model.m;
        self.k1[l] = model.k1;
        self.g[l] = model.g;
        self.inv_m[l] = model.inv_m;
        self.inv_ia[l] = model.inv_ia;
        self.inv_schur[l] = model.inv_schur;
        self.body_radius[l] = model.params.body_radius();
        self.l_b[l] = model.params.l_b;
    }
}

/// A bound on the speed of every footprint point \[m/s\] at velocities `u`:
/// the UAV's centre, the body's rotation at its corner radius
/// `body_radius`, the arm's at its length `l_b` (the simulator's divergence
/// check; along a step the monitor bounds the interpolant's, `sim::dense`).
#[inline(always)]
pub(crate) fn speed_bound(u: &[f64; 4], body_radius: f64, l_b: f64) -> f64 {
    (u[0] * u[0] + u[1] * u[1]).sqrt() + u[2].abs() * body_radius + (u[2] + u[3]).abs() * l_b
}

/// The model's constants that eq. (3) reads.
#[derive(Clone, Copy)]
struct Eq3Consts {
    m: f64,
    k1: f64,
    g: f64,
    inv_m: f64,
    inv_ia: f64,
    inv_schur: f64,
}

/// Eq. (3) solved in closed form: `u̇` from the inputs, `sin_cos(q5)`,
/// `sin_cos(q5 + q7)` and the arm's absolute rate `w = u5 + u7`. The only
/// `f64` copy of the equations of motion (module doc).
#[inline(always)]
fn eq3(
    c: &Eq3Consts,
    inp: &Inputs,
    (s5, c5): (f64, f64),
    (s57, c57): (f64, f64),
    w: f64,
) -> [f64; 4] {
    let w2 = w * w;
    let ks = c.k1 * s57;
    let kc = c.k1 * c57;
    let b1 = inp.f3 * s5 + kc * w2 + inp.fx;
    let b2 = inp.f3 * c5 - c.m * c.g - ks * w2 + inp.fz;
    let b4 = inp.t7 + kc * c.g;
    // Row 3 - row 4: I22a u̇5 = B3 - B4 = T2 - T7.
    let u5d = (inp.t2 - inp.t7) * c.inv_ia;
    // A13 = A14 = -ks, A23 = A24 = -kc; eliminate u̇1, u̇3 from row 4.
    let wd = (b4 + (ks * b1 + kc * b2) * c.inv_m) * c.inv_schur;
    let u1d = (b1 + ks * wd) * c.inv_m;
    let u3d = (b2 + kc * wd) * c.inv_m;
    [u1d, u3d, u5d, wd - u5d]
}

/// `W` lanes of `f64`, one per flight.
type Lane<const W: usize> = [f64; W];

/// The inputs of `W` flights, lane by lane.
#[derive(Clone, Copy)]
struct LaneInputs<const W: usize> {
    f3: Lane<W>,
    t2: Lane<W>,
    t7: Lane<W>,
    fx: Lane<W>,
    fz: Lane<W>,
}

/// Eq. (3) in `W` lanes: [`eq3`] in every lane, so each lane is
/// bit-identical to `Model::accelerations_trig`.
#[inline(always)]
fn accelerations_lanes<const W: usize>(
    p: &LaneModels<W>,
    inp: &LaneInputs<W>,
    (s5, c5): (&Lane<W>, &Lane<W>),
    (s57, c57): (&Lane<W>, &Lane<W>),
    u: &[Lane<W>; 4],
) -> [Lane<W>; 4] {
    let mut out = [[0.0; W]; 4];
    for l in 0..W {
        let c = Eq3Consts {
            m: p.m[l],
            k1: p.k1[l],
            g: p.g[l],
            inv_m: p.inv_m[l],
            inv_ia: p.inv_ia[l],
            inv_schur: p.inv_schur[l],
        };
        let i = Inputs {
            f3: inp.f3[l],
            t2: inp.t2[l],
            t7: inp.t7[l],
            fx: inp.fx[l],
            fz: inp.fz[l],
        };
        let a = eq3(&c, &i, (s5[l], c5[l]), (s57[l], c57[l]), u[2][l] + u[3][l]);
        for (o, a) in out.iter_mut().zip(a) {
            o[l] = a;
        }
    }
    out
}

/// `sin_cos(a + d)` from `(sin a, cos a)` in `W` lanes: the series of
/// [`series_shift`] in every lane, then `sin_cos` in the (rare) lanes whose
/// increment is too large for it (`|d| > 0.02`).
#[inline(always)]
fn shifted_lanes<const W: usize>(
    (s, c): (&Lane<W>, &Lane<W>),
    a: &Lane<W>,
    d: &Lane<W>,
) -> (Lane<W>, Lane<W>) {
    let (mut so, mut co) = ([0.0; W], [0.0; W]);
    let mut far = false;
    for l in 0..W {
        (so[l], co[l]) = series_shift((s[l], c[l]), d[l]);
        far |= d[l].abs() > 0.02;
    }
    if far {
        far_shifts(&mut so, &mut co, a, d);
    }
    (so, co)
}

/// The lanes of [`shifted_lanes`] whose increment is too large for the
/// series: out of line, so that the stages' common path keeps its registers.
#[cold]
#[inline(never)]
fn far_shifts<const W: usize>(so: &mut Lane<W>, co: &mut Lane<W>, a: &Lane<W>, d: &Lane<W>) {
    for l in 0..W {
        if d[l].abs() > 0.02 {
            (so[l], co[l]) = sin_cos(a[l] + d[l]);
        }
    }
}

/// One RK4 stage at `(xq, xu)` in `W` lanes (`Model::rk4_step_trig`'s `stage`).
#[inline(always)]
fn stage_lanes<const W: usize>(
    p: &LaneModels<W>,
    inp: &LaneInputs<W>,
    base: (&Lane<W>, &Lane<W>, &Lane<W>),
    base57: (&Lane<W>, &Lane<W>, &Lane<W>),
    xq: &[Lane<W>; 4],
    xu: &[Lane<W>; 4],
) -> [Lane<W>; 4] {
    let (mut d5, mut d57) = ([0.0; W], [0.0; W]);
    for l in 0..W {
        d5[l] = xq[2][l] - base.0[l];
        d57[l] = xq[2][l] + xq[3][l] - base57.0[l];
    }
    let t5 = shifted_lanes((base.1, base.2), base.0, &d5);
    let t57 = shifted_lanes((base57.1, base57.2), base57.0, &d57);
    accelerations_lanes(p, inp, (&t5.0, &t5.1), (&t57.0, &t57.1), xu)
}

/// `o = x + h k`, lane by lane.
#[inline(always)]
fn axpy_lanes<const W: usize>(x: &[Lane<W>; 4], k: &[Lane<W>; 4], h: f64) -> [Lane<W>; 4] {
    let mut o = *x;
    for i in 0..4 {
        for l in 0..W {
            o[i][l] += h * k[i][l];
        }
    }
    o
}

/// One lane of [`step_lanes`]: the flight's plant state, moved in place,
/// and the inputs it is moved under (a flight's own [`State`] and
/// [`Inputs`], so a step copies nothing per lane).
pub(crate) struct Plant<'a> {
    pub(crate) x: &'a mut State,
    pub(crate) inp: &'a Inputs,
}

/// `W` flights' [`Model::rk4_step_trig`] side by side: lane `l` moves
/// `plants[l].x` under `plants[l].inp` with the model in lane `l` of `p`,
/// bit-identical to the one-flight step (same operations, same order), but
/// the lanes' independent chains overlap instead of waiting on each other's
/// latency. `tr[l]` holds `sin_cos(q5)` and `sin_cos(q5 + q7)` of the state
/// and is renewed for the moved state (as `sin_cos` would give them: the
/// controller's next sample and the next step read them); `v[l]` gets the moved state's
/// [`speed_bound`] (the same bits). Returns true when it also put in `vd[l]`
/// the bound over the step (`sim::dense::speed_bound`, the same bits; the
/// AVX2 path), false when `vd` is left for the caller.
///
/// On x86-64 with AVX2 (detected at run time) the step runs four lanes per
/// register (`x4`, intrinsics in the same order) when `W` is a multiple of
/// four, and skips a register whose four lanes are not `live` (they keep
/// their states); else this generic code compiled for AVX2, which moves
/// every lane. Rust never fuses a multiply and an add, so every build gives
/// the same bits in the live lanes.
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn step_lanes<const W: usize>(
    p: &LaneModels<W>,
    plants: &mut [Plant<'_>; W],
    tr: &mut [StepTrig; W],
    v: &mut [f64; W],
    vd: &mut [f64; W],
    dt: f64,
    scheme: Scheme,
    live: &[bool; W],
) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::trig::x4::avx2() && W.is_multiple_of(crate::trig::x4::N) {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { step_lanes_x4(p, plants, tr, v, vd, dt, scheme, live) };
            return true;
        }
    }
    let mut x: [State; W] = std::array::from_fn(|l| *plants[l].x);
    let inp: [Inputs; W] = std::array::from_fn(|l| *plants[l].inp);
    #[cfg(target_arch = "x86_64")]
    {
        if crate::trig::x4::avx2() {
            // SAFETY: as above.
            unsafe { step_lanes_avx2(p, &mut x, &inp, tr, dt, scheme) };
        } else {
            step_lanes_generic(p, &mut x, &inp, tr, dt, scheme);
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        // Every lane is stepped; only the AVX2 path skips the dead ones.
        let _ = live;
        step_lanes_generic(p, &mut x, &inp, tr, dt, scheme);
    }
    for (l, (pl, x)) in plants.iter_mut().zip(x).enumerate() {
        *pl.x = x;
        v[l] = speed_bound(&x.u, p.body_radius[l], p.l_b[l]);
    }
    let _ = vd;
    false
}

/// [`step_lanes`] four lanes at a time in AVX2 registers (`x4::step_by`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
fn step_lanes_x4<const W: usize>(
    p: &LaneModels<W>,
    plants: &mut [Plant<'_>; W],
    tr: &mut [StepTrig; W],
    v: &mut [f64; W],
    vd: &mut [f64; W],
    dt: f64,
    scheme: Scheme,
    live: &[bool; W],
) {
    use crate::trig::x4::{Inputs as In4, Models, N, V};
    let inv_h = 1.0 / dt;
    for at in (0..W).step_by(N) {
        if !live[at..at + N].iter().any(|&l| l) {
            continue;
        }
        let pm = Models {
            m: V::load(&p.m, at),
            k1: V::load(&p.k1, at),
            g: V::load(&p.g, at),
            inv_m: V::load(&p.inv_m, at),
            inv_ia: V::load(&p.inv_ia, at),
            inv_schur: V::load(&p.inv_schur, at),
        };
        let inp4 = In4 {
            f3: V::from_array(std::array::from_fn(|l| plants[at + l].inp.f3)),
            t2: V::from_array(std::array::from_fn(|l| plants[at + l].inp.t2)),
            t7: V::from_array(std::array::from_fn(|l| plants[at + l].inp.t7)),
            fx: V::from_array(std::array::from_fn(|l| plants[at + l].inp.fx)),
            fz: V::from_array(std::array::from_fn(|l| plants[at + l].inp.fz)),
        };
        let mut q = V::transpose(std::array::from_fn(|l| V::load(&plants[at + l].x.q, 0)));
        let mut u = V::transpose(std::array::from_fn(|l| V::load(&plants[at + l].x.u, 0)));
        let t5 = (
            V::from_array(std::array::from_fn(|l| tr[at + l].t5.0)),
            V::from_array(std::array::from_fn(|l| tr[at + l].t5.1)),
        );
        let t57 = (
            V::from_array(std::array::from_fn(|l| tr[at + l].t57.0)),
            V::from_array(std::array::from_fn(|l| tr[at + l].t57.1)),
        );
        let (q0, u0) = (q, u);
        match scheme {
            Scheme::Rk3 => crate::trig::x4::step_by::<3>(&pm, &inp4, &mut q, &mut u, t5, t57, dt),
            Scheme::Rk4 => crate::trig::x4::step_by::<4>(&pm, &inp4, &mut q, &mut u, t5, t57, dt),
        }
        let (s5, c5) = crate::trig::x4::sin_cos(q[2]);
        let (s5, c5) = (s5.to_array(), c5.to_array());
        let (s57, c57) = crate::trig::x4::sin_cos(q[2].add(q[3]));
        let (s57, c57) = (s57.to_array(), c57.to_array());
        let br = V::load(&p.body_radius, at);
        let lb = V::load(&p.l_b, at);
        crate::trig::x4::speed_bound(&u, br, lb).store(v, at);
        crate::trig::x4::dense_speed_bound((&q0, &u0), (&q, &u), inv_h, br, lb).store(vd, at);
        for (l, (qs, us)) in V::transpose(q).into_iter().zip(V::transpose(u)).enumerate() {
            qs.store(&mut plants[at + l].x.q, 0);
            us.store(&mut plants[at + l].x.u, 0);
        }
        for l in 0..N {
            tr[at + l] = StepTrig {
                t5: (s5[l], c5[l]),
                t57: (s57[l], c57[l]),
            };
        }
    }
}

/// [`step_lanes_generic`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn step_lanes_avx2<const W: usize>(
    p: &LaneModels<W>,
    x: &mut [State; W],
    inp: &[Inputs; W],
    tr: &mut [StepTrig; W],
    dt: f64,
    scheme: Scheme,
) {
    step_lanes_generic(p, x, inp, tr, dt, scheme)
}

#[inline(always)]
fn step_lanes_generic<const W: usize>(
    p: &LaneModels<W>,
    x: &mut [State; W],
    inp: &[Inputs; W],
    tr: &mut [StepTrig; W],
    dt: f64,
    scheme: Scheme,
) {
    let mut q = [[0.0; W]; 4];
    let mut u = [[0.0; W]; 4];
    let mut li = LaneInputs {
        f3: [0.0; W],
        t2: [0.0; W],
        t7: [0.0; W],
        fx: [0.0; W],
        fz: [0.0; W],
    };
    let (mut s5, mut c5, mut a5, mut a57) = ([0.0; W], [0.0; W], [0.0; W], [0.0; W]);
    let (mut s57, mut c57) = ([0.0; W], [0.0; W]);
    for l in 0..W {
        for i in 0..4 {
            q[i][l] = x[l].q[i];
            u[i][l] = x[l].u[i];
        }
        li.f3[l] = inp[l].f3;
        li.t2[l] = inp[l].t2;
        li.t7[l] = inp[l].t7;
        li.fx[l] = inp[l].fx;
        li.fz[l] = inp[l].fz;
        (s5[l], c5[l]) = tr[l].t5;
        (s57[l], c57[l]) = tr[l].t57;
        a5[l] = q[2][l];
        a57[l] = q[2][l] + q[3][l];
    }
    let base = (&a5, &s5, &c5);
    let base57 = (&a57, &s57, &c57);
    let k1q = u;
    let k1u = accelerations_lanes(p, &li, (&s5, &c5), (&s57, &c57), &u);
    let (x2q, x2u) = (
        axpy_lanes(&q, &k1q, 0.5 * dt),
        axpy_lanes(&u, &k1u, 0.5 * dt),
    );
    let k2u = stage_lanes(p, &li, base, base57, &x2q, &x2u);
    // The third stage's node: 1/2 (RK4) or 3/4 (Ralston's RK3).
    let c3 = match scheme {
        Scheme::Rk4 => 0.5,
        Scheme::Rk3 => 0.75,
    };
    let (x3q, x3u) = (axpy_lanes(&q, &x2u, c3 * dt), axpy_lanes(&u, &k2u, c3 * dt));
    let k3u = stage_lanes(p, &li, base, base57, &x3q, &x3u);
    match scheme {
        Scheme::Rk4 => {
            let (x4q, x4u) = (axpy_lanes(&q, &x3u, dt), axpy_lanes(&u, &k3u, dt));
            let k4u = stage_lanes(p, &li, base, base57, &x4q, &x4u);
            let (k2q, k3q, k4q) = (x2u, x3u, x4u);
            let h6 = dt / 6.0;
            for i in 0..4 {
                for l in 0..W {
                    q[i][l] += h6 * (k1q[i][l] + 2.0 * k2q[i][l] + 2.0 * k3q[i][l] + k4q[i][l]);
                    u[i][l] += h6 * (k1u[i][l] + 2.0 * k2u[i][l] + 2.0 * k3u[i][l] + k4u[i][l]);
                }
            }
        }
        Scheme::Rk3 => {
            let (k2q, k3q) = (x2u, x3u);
            let h9 = dt / 9.0;
            for i in 0..4 {
                for l in 0..W {
                    q[i][l] += h9 * (2.0 * k1q[i][l] + 3.0 * k2q[i][l] + 4.0 * k3q[i][l]);
                    u[i][l] += h9 * (2.0 * k1u[i][l] + 3.0 * k2u[i][l] + 4.0 * k3u[i][l]);
                }
            }
        }
    }
    let (s5, c5) = sin_cos_lanes(&q[2]);
    let a57: Lane<W> = std::array::from_fn(|l| q[2][l] + q[3][l]);
    let (s57, c57) = sin_cos_lanes(&a57);
    for l in 0..W {
        for i in 0..4 {
            x[l].q[i] = q[i][l];
            x[l].u[i] = u[i][l];
        }
        tr[l] = StepTrig {
            t5: (s5[l], c5[l]),
            t57: (s57[l], c57[l]),
        };
    }
}

/// `sin_cos(a + d)` from `(sin a, cos a)` by the series of `d` (exact to
/// rounding for `|d| ≤ 0.02`).
#[inline(always)]
fn series_shift((s, c): (f64, f64), d: f64) -> (f64, f64) {
    let d2 = d * d;
    // Horner forms of the sine and cosine series, multiplications only.
    let sd = d * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0) * (1.0 - d2 * (1.0 / 42.0))));
    let cd = 1.0
        - d2 * 0.5
            * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0) * (1.0 - d2 * (1.0 / 56.0))));
    (s * cd + c * sd, c * cd - s * sd)
}

#[inline]
fn axpy(s: &State, d: &State, h: f64) -> State {
    let mut o = *s;
    for i in 0..4 {
        o.q[i] += h * d.q[i];
        o.u[i] += h * d.u[i];
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> Model {
        Model::new(VehicleParams::default())
    }

    /// Small deterministic generator for test states (no RNG dependency).
    fn lcg(seed: &mut u64) -> f64 {
        crate::lcg_unit(seed) * 2.0 - 1.0
    }

    #[test]
    fn lanes_step_like_one_flight_bit_for_bit_in_both_builds() {
        // Eight plants, states and inputs, some turning fast enough for the
        // stages' sin_cos fallback; the generic build and (where the CPU has
        // it) the AVX2 build against eight one-flight steps.
        let mut seed = 19;
        let mut models = Vec::new();
        for _ in 0..8 {
            let mut p = VehicleParams::default();
            p.m_a *= 1.0 + 0.1 * lcg(&mut seed);
            p.i_b *= 1.0 + 0.1 * lcg(&mut seed);
            models.push(Model::new(p));
        }
        let mut lm = LaneModels::<8>::splat(&models[0]);
        for (l, m) in models.iter().enumerate() {
            lm.set(l, m);
        }
        for round in 0..400 {
            let fast = if round % 10 == 0 { 60.0 } else { 3.0 };
            // Both schemes, every kind of round.
            let scheme = [Scheme::Rk3, Scheme::Rk4][(round / 10) % 2];
            let mut x = [State::default(); 8];
            let mut inp = [Inputs::default(); 8];
            for l in 0..8 {
                for i in 0..4 {
                    x[l].q[i] = 3.0 * lcg(&mut seed);
                    x[l].u[i] = fast * lcg(&mut seed);
                }
                inp[l] = Inputs {
                    f3: 52.0 + 10.0 * lcg(&mut seed),
                    t2: lcg(&mut seed),
                    t7: 2.0 * lcg(&mut seed),
                    fx: lcg(&mut seed),
                    fz: lcg(&mut seed),
                };
            }
            let dt = [1e-3, 5e-3][round % 2];
            let want: Vec<State> = (0..8)
                .map(|l| models[l].step(&x[l], &inp[l], dt, scheme))
                .collect();
            if scheme == Scheme::Rk4 {
                let t5 = x.map(|s| sin_cos(s.q[2]));
                for l in 0..8 {
                    let alone = models[l].rk4_step_trig(&x[l], &inp[l], dt, t5[l]);
                    assert_eq!(alone, want[l], "rk4_step_trig, lane {l}");
                }
            }
            let t5 = x.map(|s| StepTrig::of(&s.q));
            let (mut generic, mut t5g) = (x, t5);
            step_lanes_generic(&lm, &mut generic, &inp, &mut t5g, dt, scheme);
            let (mut dispatched, mut t5d) = (x, t5);
            // Some rounds leave lanes idle, a whole register among them.
            let live: [bool; 8] = if round % 3 == 1 {
                [true, false, true, true, false, false, false, false]
            } else {
                [true; 8]
            };
            let mut plants = {
                let mut lanes = dispatched.iter_mut().zip(&inp);
                std::array::from_fn(|_| {
                    let (x, inp) = lanes.next().expect("eight lanes");
                    Plant { x, inp }
                })
            };
            let (mut v, mut vd) = ([f64::NAN; 8], [f64::NAN; 8]);
            let filled = step_lanes(
                &lm,
                &mut plants,
                &mut t5d,
                &mut v,
                &mut vd,
                dt,
                scheme,
                &live,
            );
            // The bound over the step comes with the AVX2 lanes (the
            // simulator's debug builds check its bits against `dense`).
            #[cfg(target_arch = "x86_64")]
            assert_eq!(filled, crate::trig::x4::avx2());
            #[cfg(not(target_arch = "x86_64"))]
            assert!(!filled);
            for l in 0..8 {
                assert_eq!(generic[l], want[l], "generic, round {round}, lane {l}");
                // The renewed sin_cos of both angles, for the next step.
                let next = StepTrig::of(&want[l].q);
                assert_eq!(t5g[l], next, "round {round}, lane {l}");
            }
            // The live lanes (idle ones may keep their states) move as alone.
            let live_lanes: Vec<usize> = (0..8).filter(|&l| live[l]).collect();
            assert_eq!(live_lanes.len(), if round % 3 == 1 { 3 } else { 8 });
            for l in live_lanes {
                assert_eq!(
                    (dispatched[l], t5d[l]),
                    (want[l], StepTrig::of(&want[l].q)),
                    "dispatched, round {round}, lane {l}"
                );
                let m = &models[l];
                let want_v = speed_bound(&want[l].u, m.params.body_radius(), m.params.l_b);
                assert_eq!(
                    v[l].to_bits(),
                    want_v.to_bits(),
                    "speed, round {round}, lane {l}"
                );
            }
        }
    }

    #[test]
    fn closed_form_matches_the_linear_solve() {
        let m = model();
        let mut seed = 7;
        for _ in 0..200 {
            let q = [
                lcg(&mut seed) * 5.0,
                lcg(&mut seed) * 5.0,
                lcg(&mut seed) * 3.2,
                lcg(&mut seed) * 6.3,
            ];
            let u = [
                lcg(&mut seed) * 3.0,
                lcg(&mut seed) * 3.0,
                lcg(&mut seed) * 4.0,
                lcg(&mut seed) * 6.0,
            ];
            let inp = Inputs {
                f3: 50.0 + 20.0 * lcg(&mut seed),
                t2: 5.0 * lcg(&mut seed),
                t7: 3.0 * lcg(&mut seed),
                ..Default::default()
            };
            let a = m.mass_matrix(&q);
            let b = m.forcing_vector(&q, &u, &inp);
            let x = a.lu().solve(&b).unwrap();
            let y = m.accelerations(&q, &u, &inp);
            for i in 0..4 {
                // A is well conditioned (cond < 1e3): 1e-10 absolute is ample.
                assert!(
                    (x[i] - y[i]).abs() < 1e-10 * (1.0 + x[i].abs()),
                    "{x:?} vs {y:?}"
                );
            }
        }
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite() {
        let m = model();
        let mut seed = 11;
        for _ in 0..500 {
            let q = [0.0, 0.0, lcg(&mut seed) * 10.0, lcg(&mut seed) * 10.0];
            let a = m.mass_matrix(&q);
            assert_eq!(a, a.transpose());
            assert!(a.cholesky().is_some(), "A not SPD at {q:?}");
            let e = a.symmetric_eigenvalues();
            assert!(e.min() > 0.01, "{e}");
        }
    }

    #[test]
    fn shifted_trig_is_exact_to_rounding() {
        for k in 0..2000 {
            let a = -7.0 + 0.007 * k as f64;
            for d in [0.0, 1e-6, -3e-4, 0.005, -0.0199, 0.05, -0.3] {
                let (s, c) = a.sin_cos();
                let (s, c) = shifted_lanes((&[s], &[c]), &[a], &[d]);
                let (s, c) = (s[0], c[0]);
                let (s0, c0) = (a + d).sin_cos();
                assert!((s - s0).abs() < 4e-16 && (c - c0).abs() < 4e-16, "{a} {d}");
            }
        }
    }

    /// A state, inputs, and the derivative `f` of the held-input ODE.
    fn sample_step(m: &Model) -> (State, Inputs, impl Fn(&State) -> State + '_) {
        let s = State {
            q: [0.1, 2.0, 0.3, 1.1],
            u: [0.5, -0.2, 1.5, -2.5],
        };
        let inp = Inputs {
            f3: 55.0,
            t2: 0.7,
            t7: -0.4,
            ..Default::default()
        };
        let f = move |x: &State| State {
            q: x.u,
            u: m.accelerations(&x.q, &x.u, &inp),
        };
        (s, inp, f)
    }

    #[test]
    fn rk4_step_matches_a_plain_rk4_of_the_accelerations() {
        let m = model();
        let (s, inp, f) = sample_step(&m);
        let dt = 1e-3;
        let k1 = f(&s);
        let k2 = f(&axpy(&s, &k1, 0.5 * dt));
        let k3 = f(&axpy(&s, &k2, 0.5 * dt));
        let k4 = f(&axpy(&s, &k3, dt));
        let fast = m.rk4_step(&s, &inp, dt);
        assert_eq!(fast, m.step(&s, &inp, dt, Scheme::Rk4));
        for i in 0..4 {
            let q = s.q[i] + dt / 6.0 * (k1.q[i] + 2.0 * k2.q[i] + 2.0 * k3.q[i] + k4.q[i]);
            let u = s.u[i] + dt / 6.0 * (k1.u[i] + 2.0 * k2.u[i] + 2.0 * k3.u[i] + k4.u[i]);
            assert!((q - fast.q[i]).abs() < 1e-14 && (u - fast.u[i]).abs() < 1e-13);
        }
    }

    #[test]
    fn rk3_step_is_ralstons_tableau() {
        let m = model();
        let (s, inp, f) = sample_step(&m);
        let dt = 5e-3;
        // Butcher tableau: c = (0, 1/2, 3/4), a21 = 1/2, a31 = 0,
        // a32 = 3/4, b = (2/9, 1/3, 4/9).
        let k1 = f(&s);
        let k2 = f(&axpy(&s, &k1, 0.5 * dt));
        let k3 = f(&axpy(&s, &k2, 0.75 * dt));
        let fast = m.step(&s, &inp, dt, Scheme::Rk3);
        for i in 0..4 {
            let q = s.q[i] + dt * (2.0 / 9.0 * k1.q[i] + k2.q[i] / 3.0 + 4.0 / 9.0 * k3.q[i]);
            let u = s.u[i] + dt * (2.0 / 9.0 * k1.u[i] + k2.u[i] / 3.0 + 4.0 / 9.0 * k3.u[i]);
            assert!((q - fast.q[i]).abs() < 1e-14 && (u - fast.u[i]).abs() < 1e-13);
        }
    }

    #[test]
    fn schemes_converge_at_their_order() {
        // A fast turn under held inputs over 0.4 s: halving the step divides
        // the global error by 2^p (8 for RK3, 16 for RK4).
        let m = model();
        let s0 = State {
            q: [0.1, 2.0, 0.3, 1.1],
            u: [0.5, -0.2, 1.5, -4.0],
        };
        let inp = Inputs {
            f3: 58.0,
            t2: 2.0,
            t7: -1.5,
            ..Default::default()
        };
        let fly = |n: usize, scheme: Scheme| {
            let mut s = s0;
            for _ in 0..n {
                s = m.step(&s, &inp, 0.4 / n as f64, scheme);
            }
            s
        };
        let exact = fly(6400, Scheme::Rk4);
        let gap = |s: State| {
            (0..4)
                .map(|i| (s.q[i] - exact.q[i]).abs().max((s.u[i] - exact.u[i]).abs()))
                .fold(0.0, f64::max)
        };
        for scheme in [Scheme::Rk3, Scheme::Rk4] {
            let p = scheme.order() as i32;
            for n in [20, 40] {
                let ratio = gap(fly(n, scheme)) / gap(fly(2 * n, scheme));
                let want = 2f64.powi(p);
                assert!(
                    (0.8 * want..1.25 * want).contains(&ratio),
                    "{scheme:?} at {n} steps: error ratio {ratio}, want ~{want}"
                );
            }
        }
    }

    #[test]
    fn energy_is_conserved_with_zero_inputs() {
        let m = model();
        let mut s = State {
            q: [0.0, 10.0, 0.3, 1.0],
            u: [0.5, 1.0, 2.0, -3.0],
        };
        let e0 = m.energy(&s);
        let dt = 1e-3;
        let mut worst: f64 = 0.0;
        for _ in 0..10_000 {
            s = m.rk4_step(&s, &Inputs::default(), dt);
            worst = worst.max(((m.energy(&s) - e0) / e0).abs());
        }
        assert!(worst < 1e-6, "relative drift {worst}");
        // Free fall: the centre of mass of the whole system falls at g.
        let _ = s;
    }

    #[test]
    fn system_centre_of_mass_falls_at_g_and_drifts_uniformly() {
        // With no inputs the total linear momentum has ṗx = 0, ṗz = -m g.
        let m = model();
        let p = VehicleParams::default();
        let com = |s: &State| {
            let th = s.q[2] + s.q[3];
            let k = p.l_b * p.xi1() / m.total_mass();
            [s.q[0] + k * th.cos(), s.q[1] - k * th.sin()]
        };
        let mut s = State {
            q: [0.0, 0.0, 0.2, 0.7],
            u: [0.3, 0.0, 1.5, -2.0],
        };
        let c0 = com(&s);
        let v0x = {
            let th = s.q[2] + s.q[3];
            let k = p.l_b * p.xi1() / m.total_mass();
            s.u[0] - k * th.sin() * (s.u[2] + s.u[3])
        };
        let v0z = {
            let th = s.q[2] + s.q[3];
            let k = p.l_b * p.xi1() / m.total_mass();
            s.u[1] - k * th.cos() * (s.u[2] + s.u[3])
        };
        let t = 2.0;
        for _ in 0..2000 {
            s = m.rk4_step(&s, &Inputs::default(), 1e-3);
        }
        let c = com(&s);
        assert!((c[0] - (c0[0] + v0x * t)).abs() < 1e-8);
        assert!((c[1] - (c0[1] + v0z * t - 0.5 * 9.81 * t * t)).abs() < 1e-8);
    }

    #[test]
    fn hover_is_an_equilibrium() {
        let m = model();
        for th in [0.0, 0.7, std::f64::consts::FRAC_PI_2, 2.5, -1.0] {
            let s = State {
                q: [1.0, 2.0, 0.0, th],
                u: [0.0; 4],
            };
            let a = m.accelerations(&s.q, &s.u, &m.hover_inputs(th));
            for v in a {
                assert!(v.abs() < 1e-12, "{a:?} at {th}");
            }
        }
    }

    #[test]
    fn external_force_acts_at_the_uav_centre() {
        // Virtual work: a force (Fx, Fz) at the UAV's centre does Fx δq1 + Fz δq3,
        // so it is the generalised force [Fx, Fz, 0, 0]: A Δu̇ = [Fx, Fz, 0, 0].
        let m = model();
        let q = [0.3, 1.0, 0.2, 0.9];
        let u = [0.4, -0.2, 0.5, 1.1];
        let base = Inputs {
            f3: 55.0,
            t2: 1.3,
            t7: -0.7,
            ..Default::default()
        };
        let pushed = Inputs {
            fx: 2.5,
            fz: -1.5,
            ..base
        };
        let a0 = m.accelerations(&q, &u, &base);
        let a1 = m.accelerations(&q, &u, &pushed);
        let d = nalgebra::Vector4::from(std::array::from_fn::<f64, 4, _>(|i| a1[i] - a0[i]));
        let f = m.mass_matrix(&q) * d;
        for (i, want) in [2.5, -1.5, 0.0, 0.0].into_iter().enumerate() {
            assert!((f[i] - want).abs() < 1e-12, "{f:?}");
        }
    }

    #[test]
    fn mirror_symmetry() {
        // Reflecting x → -x maps (q1, q5, θ) to (-q1, -q5, π - θ) and flips T2, T7.
        let m = model();
        let q = [0.3, 1.0, 0.2, 0.9];
        let u = [0.4, -0.2, 0.5, 1.1];
        let inp = Inputs {
            f3: 55.0,
            t2: 1.3,
            t7: -0.7,
            ..Default::default()
        };
        let th = q[2] + q[3];
        let qm = [-q[0], q[1], -q[2], std::f64::consts::PI - th + q[2]];
        let um = [-u[0], u[1], -u[2], -u[3]];
        let im = Inputs {
            f3: inp.f3,
            t2: -inp.t2,
            t7: -inp.t7,
            ..Default::default()
        };
        let a = m.accelerations(&q, &u, &inp);
        let b = m.accelerations(&qm, &um, &im);
        let expect = [-a[0], a[1], -a[2], -a[3]];
        for i in 0..4 {
            assert!((b[i] - expect[i]).abs() < 1e-12, "{b:?} vs {expect:?}");
        }
    }
}
