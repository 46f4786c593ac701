//! [`Controller::update_trig`] for `W` flights side by side (the lanes of
//! `sim::fly_lanes`), each lane bit-identical to the one-flight update.
//!
//! With AVX2, four lanes per register: every operation of the control law
//! is the scalar law's in its order (never fused), its branches become
//! selects of both sides, and `atan2` is the lanes' `trig::atan2_x4`; the
//! other CPUs update lane by lane with the scalar code.

use super::{Command, Controller, ControllerState, Fed};

/// The constants of `W` controllers side by side, for [`update_lanes`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct LaneControllers<const W: usize> {
    /// Each lane's controller (the lane-by-lane path).
    ctl: [Controller; W],
    /// Gains of the x, z, pitch and arm loops.
    kp: [[f64; W]; 4],
    ki: [[f64; W]; 4],
    kd: [[f64; W]; 4],
    m: [f64; W],
    g: [f64; W],
    /// `0.2 g`, the least vertical acceleration the inversion uses.
    g02: [f64; W],
    ia: [f64; W],
    j77: [f64; W],
    /// `k1 g`, the arm's gravity torque per `cos(q5 + q7)`.
    k1g: [f64; W],
    /// `2 d1`.
    d1x2: [f64; W],
    period: [f64; W],
    pitch_max: [f64; W],
    f_side_max: [f64; W],
    /// `2 f_side_max`.
    f_max: [f64; W],
    t7_max: [f64; W],
}

impl<const W: usize> LaneControllers<W> {
    /// Every lane holding `c`.
    pub(crate) fn splat(c: &Controller) -> Self {
        let z = [0.0; W];
        let mut out = Self {
            ctl: [*c; W],
            kp: [z; 4],
            ki: [z; 4],
            kd: [z; 4],
            m: z,
            g: z,
            g02: z,
            ia: z,
            j77: z,
            k1g: z,
            d1x2: z,
            period: z,
            pitch_max: z,
            f_side_max: z,
            f_max: z,
            t7_max: z,
        };
        for l in 0..W {
            out.set(l, c);
        }
        out
    }

    /// Lane `l` holds `c` (each constant computed as the scalar law does).
    #[inline]
    pub(crate) fn set(&mut self, l: usize, c: &Controller) {
        self.ctl[l] = *c;
        for (i, g) in [c.gx, c.gz, c.g5, c.g7].into_iter().enumerate() {
            self.kp[i][l] = g.kp;
            self.ki[i][l] = g.ki;
            self.kd[i][l] = g.kd;
        }
        self.m[l] = c.m;
        self.g[l] = c.g;
        self.g02[l] = 0.2 * c.g;
        self.ia[l] = c.ia;
        self.j77[l] = c.j77;
        self.k1g[l] = c.k1 * c.g;
        self.d1x2[l] = 2.0 * c.d1;
        self.period[l] = c.period;
        self.pitch_max[l] = c.cfg.pitch_max;
        self.f_side_max[l] = c.cfg.f_side_max;
        self.f_max[l] = 2.0 * c.cfg.f_side_max;
        self.t7_max[l] = c.cfg.t7_max;
    }
}

/// [`Controller::update_trig`] of every lane `l` with `due[l]`: lane `l`'s
/// controller fed `fed[l]`, its integrators `st[l]` advanced, its command
/// written to `cmd[l]` (the other lanes' are left as they are).
pub(crate) fn update_lanes<const W: usize>(
    c: &LaneControllers<W>,
    fed: &[Fed; W],
    st: &mut [ControllerState; W],
    cmd: &mut [Command; W],
    due: &[bool; W],
) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::trig::x4::avx2() && W.is_multiple_of(crate::trig::x4::N) {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { update_x4(c, fed, st, cmd, due) };
            return;
        }
    }
    for l in 0..W {
        if due[l] {
            let f = &fed[l];
            cmd[l] = c.ctl[l].update_trig(&mut st[l], &f.x, &f.r, f.tr);
        }
    }
}

/// [`update_lanes`] four lanes at a time in AVX2 registers: `Controller::law`
/// and the integrator update, operation for operation.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn update_x4<const W: usize>(
    c: &LaneControllers<W>,
    fed: &[Fed; W],
    st: &mut [ControllerState; W],
    cmd: &mut [Command; W],
    due: &[bool; W],
) {
    use crate::trig::x4::{clamp, lane_bits, max, min, N, V};
    use std::arch::x86_64::{_CMP_EQ_OQ, _CMP_GT_OQ, _CMP_LE_OQ, _CMP_LT_OQ};
    use std::f64::consts::{PI, TAU};
    for at in (0..W).step_by(N) {
        let want = lane_bits(&due[..], at);
        if want == 0 {
            continue;
        }
        let k = |a: &[f64; W]| V::load(a, at);
        let fd = |g: fn(&Fed) -> f64| V::from_array(std::array::from_fn(|l| g(&fed[at + l])));
        let si =
            |g: fn(&ControllerState) -> f64| V::from_array(std::array::from_fn(|l| g(&st[at + l])));
        let q = V::transpose(std::array::from_fn(|l| V::load(&fed[at + l].x.q, 0)));
        let u = V::transpose(std::array::from_fn(|l| V::load(&fed[at + l].x.u, 0)));
        let (ix, iz, i5, i7) = (si(|s| s.ix), si(|s| s.iz), si(|s| s.i5), si(|s| s.i7));
        let cst = |v: f64| q[0].splat(v);
        let (zero, one) = (cst(0.0), cst(1.0));
        // +1 above `hi`, -1 below `lo`, else 0 (the law's saturation flags).
        let flag = |raw: V, hi: V, lo: V| {
            V::select(
                raw.cmp::<_CMP_GT_OQ>(hi),
                one,
                V::select(raw.cmp::<_CMP_LT_OQ>(lo), one.neg(), zero),
            )
        };
        // Translational loops (D13⁻¹).
        let ex = fd(|f| f.r.q[0]).sub(q[0]);
        let ez = fd(|f| f.r.q[1]).sub(q[1]);
        let ax = fd(|f| f.r.a[0])
            .add(k(&c.kd[0]).mul(fd(|f| f.r.v[0]).sub(u[0])))
            .add(k(&c.kp[0]).mul(ex))
            .add(k(&c.ki[0]).mul(ix));
        let az = fd(|f| f.r.a[1])
            .add(k(&c.kd[1]).mul(fd(|f| f.r.v[1]).sub(u[1])))
            .add(k(&c.kp[1]).mul(ez))
            .add(k(&c.ki[1]).mul(iz));
        let gaz = k(&c.g).add(az);
        let g02 = k(&c.g02);
        let vert = max(gaz, g02);
        let raw_pitch = crate::trig::atan2_x4(ax, vert, want);
        let pm = k(&c.pitch_max);
        let pitch_ref = clamp(raw_pitch, pm.neg(), pm);
        let sat_x = flag(raw_pitch, pm, pm.neg());
        let c5 = max(fd(|f| f.tr.t5.1), cst(0.5));
        let f_max = k(&c.f_max);
        let f3_raw = k(&c.m).mul(vert).div(c5);
        let f3 = clamp(f3_raw, zero, f_max);
        let sat_z = V::select(
            f3_raw.cmp::<_CMP_GT_OQ>(f_max),
            one,
            V::select(gaz.cmp::<_CMP_LT_OQ>(g02), one.neg(), zero),
        );
        // Pitch loop (K5⁻¹, D5⁻¹).
        let e5 = pitch_ref.sub(q[2]);
        let t2_raw = k(&c.ia).mul(
            k(&c.kp[2])
                .mul(e5)
                .sub(k(&c.kd[2]).mul(u[2]))
                .add(k(&c.ki[2]).mul(i5)),
        );
        let half = cst(0.5).mul(f3);
        let t2_lim = k(&c.d1x2).mul(max(min(half, k(&c.f_side_max).sub(half)), zero));
        let t2 = clamp(t2_raw, t2_lim.neg(), t2_lim);
        let sat_5 = flag(t2_raw, t2_lim, t2_lim.neg());
        // Arm loop (D7⁻¹): `angles::wrap_angle` of the error.
        let a = fd(|f| f.r.q[2]).sub(q[3]);
        let w = a.sub(cst(TAU).mul(a.add(cst(PI)).div(cst(TAU)).floor()));
        let e7 = V::select(w.cmp::<_CMP_LE_OQ>(cst(-PI)), w.add(cst(TAU)), w);
        let alpha = fd(|f| f.r.a[2])
            .add(k(&c.kd[3]).mul(fd(|f| f.r.v[2]).sub(u[3])))
            .add(k(&c.kp[3]).mul(e7))
            .add(k(&c.ki[3]).mul(i7));
        let t7_raw = k(&c.j77).mul(alpha).sub(k(&c.k1g).mul(fd(|f| f.tr.t57.1)));
        let t7_max = k(&c.t7_max);
        let t7 = clamp(t7_raw, t7_max.neg(), t7_max);
        let sat_7 = flag(t7_raw, t7_max, t7_max.neg());
        // Integrators: frozen where saturated in the error's direction.
        let h = k(&c.period);
        let integrate = |i: V, e: V, s: V| {
            let go = s
                .cmp::<_CMP_EQ_OQ>(zero)
                .or(s.mul(e).cmp::<_CMP_LT_OQ>(zero));
            V::select(go, i.add(h.mul(e)), i).to_array()
        };
        let ix = integrate(ix, ex, sat_x);
        let iz = integrate(iz, ez, sat_z);
        let i5 = integrate(i5, e5, sat_5);
        let i7 = integrate(i7, e7, sat_7);
        let (f3, t2, t7, pitch_ref) = (
            f3.to_array(),
            t2.to_array(),
            t7.to_array(),
            pitch_ref.to_array(),
        );
        for l in 0..N {
            if want & (1 << l) != 0 {
                st[at + l] = ControllerState {
                    ix: ix[l],
                    iz: iz[l],
                    i5: i5[l],
                    i7: i7[l],
                };
                cmd[at + l] = Command {
                    f3: f3[l],
                    t2: t2[l],
                    t7: t7[l],
                    pitch_ref: pitch_ref[l],
                };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{Model, State, StepTrig};
    use crate::params::{ControllerConfig, VehicleParams};
    use crate::trajectory::Reference;

    /// Eight lanes of two controllers, fed states from hover to far off
    /// (every loop saturating either way, the arm error across ±π), NaN
    /// and infinities: each lane's command and integrators are the scalar
    /// update's, bit for bit, and lanes not due are left alone.
    #[test]
    fn lanes_update_as_the_scalar_controller_does() {
        let m = Model::new(VehicleParams::default());
        let a = Controller::new(&m, ControllerConfig::default());
        let b = Controller::new(
            &m,
            ControllerConfig {
                poles_pitch: [4.0, 5.0, 6.0],
                t7_max: 3.0,
                pitch_max: 0.3,
                ..ControllerConfig::default()
            },
        );
        let mut lc = LaneControllers::<8>::splat(&a);
        for l in (1..8).step_by(2) {
            lc.set(l, &b);
        }
        let mut seed = 11u64;
        let mut next = |span: f64| {
            seed = crate::uncertainty::mix64(seed);
            (crate::uncertainty::unit(seed) * 2.0 - 1.0) * span
        };
        let specials = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0];
        let (mut saturated, mut nan) = (0, 0);
        for round in 0..20_000 {
            // Scale 0.01 .. 100: near hover to far beyond every limit.
            let span = 10f64.powf(next(2.0));
            let mut fed = [Fed::default(); 8];
            let mut st = [ControllerState::default(); 8];
            for l in 0..8 {
                let mut x = State {
                    q: std::array::from_fn(|_| next(span)),
                    u: std::array::from_fn(|_| next(span)),
                };
                let mut r = Reference {
                    q: std::array::from_fn(|_| next(span)),
                    v: std::array::from_fn(|_| next(span)),
                    a: std::array::from_fn(|_| next(span)),
                };
                if round % 97 == l {
                    let v = specials[round % specials.len()];
                    match round % 3 {
                        0 => x.u[round % 4] = v,
                        1 => r.a[round % 3] = v,
                        _ => x.q[round % 4] = v,
                    }
                }
                fed[l] = Fed {
                    x,
                    tr: StepTrig::of(&x.q),
                    r,
                };
                st[l] = ControllerState {
                    ix: next(span),
                    iz: next(span),
                    i5: next(span),
                    i7: next(span),
                };
            }
            let due: [bool; 8] = std::array::from_fn(|l| (round + l) % 5 != 0);
            let mut want_st = st;
            let mut want_cmd = [Command::default(); 8];
            for l in 0..8 {
                if due[l] {
                    let c = if l % 2 == 0 { &a } else { &b };
                    let f = &fed[l];
                    want_cmd[l] = c.update_trig(&mut want_st[l], &f.x, &f.r, f.tr);
                }
            }
            let mut got_cmd = [Command::default(); 8];
            update_lanes(&lc, &fed, &mut st, &mut got_cmd, &due);
            for l in 0..8 {
                let bits = |c: &Command| [c.f3, c.t2, c.t7, c.pitch_ref].map(f64::to_bits);
                let sbits = |s: &ControllerState| [s.ix, s.iz, s.i5, s.i7].map(f64::to_bits);
                assert_eq!(
                    bits(&got_cmd[l]),
                    bits(&want_cmd[l]),
                    "round {round} lane {l}"
                );
                assert_eq!(sbits(&st[l]), sbits(&want_st[l]), "round {round} lane {l}");
                let cm = &want_cmd[l];
                saturated += usize::from(due[l] && cm.t7.abs() == lc.t7_max[l]);
                nan += usize::from(due[l] && (cm.f3.is_nan() || cm.t7.is_nan()));
            }
        }
        // The cases were met.
        assert!(saturated > 10_000 && nan > 10, "{saturated} {nan}");
    }
}
