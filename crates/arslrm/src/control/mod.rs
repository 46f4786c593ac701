//! The distributed controller of section 2.3 (Fig. 5-6): model inversion + PID.
//!
//! **UAV** (Fig. 6a). `D13⁻¹`: PIDs on the x and z errors give desired
//! accelerations `(a_x, a_z)`; inverting the translational dynamics
//! `m ẍ = F3 sin q5`, `m z̈ = F3 cos q5 - m g` (arm coupling left out) gives the
//! pitch reference `q5* = atan2(a_x, g + a_z)` and the lift
//! `F3 = m (g + a_z) / cos q5`. `K5⁻¹`/`D5⁻¹`: a PID on the pitch error through
//! the rotational dynamics `I22a q̈5 = T2` gives `T2` (the arm's reaction
//! torque is left out and rejected as a disturbance).
//!
//! **Arm** (Fig. 6b). `D7⁻¹`: `T7 = J77 (q̈7* + PID) - l_b ξ1 g cos(q5 + q7)`,
//! the arm's own inertia and gravity without the coupling; the error is wrapped
//! to `(-π, π]` so the joint works over the full 360°.
//!
//! **Gains by pole assignment.** With the inversion each loop's error obeys
//! `e''' + kd e'' + kp e' + ki e = 0`; for poles `-p1, -p2, -p3`:
//! `kd = p1+p2+p3`, `kp = p1p2+p1p3+p2p3`, `ki = p1p2p3`. Defaults
//! ([`ControllerConfig::default`], rad/s): x {0.6, 0.8, 1.0}, z {0.8, 1.0, 1.2},
//! pitch {8, 10, 12}, arm {3, 4, 5}. The z loop's stiffness is
//! `m kp = 5.35 · 2.96 ≈ 15.8 N/m`, inside the 5-50 N/m of heavy multirotors
//! with arms (model notes); the test `default_altitude_stiffness` checks it.
//!
//! **Limits and anti-windup.** Per-side thrust in `[0, f_side_max]` (lift
//! has priority over torque), `|T7| ≤ t7_max`, `|q5*| ≤ pitch_max`; an
//! integrator is frozen while its actuator is saturated in the direction its
//! error pushes (conditional integration).

mod lanes;
pub(crate) use lanes::{update_lanes, LaneControllers};

use crate::angles::wrap_angle;
use crate::dynamics::{Model, State, StepTrig};
use crate::math;
use crate::params::ControllerConfig;
use crate::trajectory::Reference;
use crate::trig::sin_cos;

/// PID gains of one loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains {
    /// Proportional gain \[1/s²\].
    pub kp: f64,
    /// Integral gain \[1/s³\].
    pub ki: f64,
    /// Derivative gain \[1/s\].
    pub kd: f64,
}

impl Gains {
    /// Gains placing the three closed-loop poles at `-p[0], -p[1], -p[2]`.
    pub fn from_poles(p: [f64; 3]) -> Self {
        Self {
            kd: p[0] + p[1] + p[2],
            kp: p[0] * p[1] + p[0] * p[2] + p[1] * p[2],
            ki: p[0] * p[1] * p[2],
        }
    }
}

/// What the controller commands (out of aerodynamic effect, after saturation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Command {
    /// Commanded lift `F3,OAE` \[N\].
    pub f3: f64,
    /// Commanded pitch torque `T2,OAE` \[N m\].
    pub t2: f64,
    /// Arm joint torque `T7` \[N m\].
    pub t7: f64,
    /// Pitch reference `q5*` \[rad\].
    pub pitch_ref: f64,
}

/// What the controller is fed at a sample: the state (with any feedback
/// noise), the `sin_cos` of its angles, and the reference.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Fed {
    /// The state it sees.
    pub(crate) x: State,
    /// `sin_cos` of `x`'s angles.
    pub(crate) tr: StepTrig,
    /// The reference at the sample.
    pub(crate) r: Reference,
}

/// Integrator states of the four loops.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControllerState {
    /// `∫ e_x dt` \[m s\].
    pub ix: f64,
    /// `∫ e_z dt` \[m s\].
    pub iz: f64,
    /// `∫ e_5 dt` \[rad s\].
    pub i5: f64,
    /// `∫ e_7 dt` \[rad s\].
    pub i7: f64,
}

/// The controller: configuration, gains and the model parameters it inverts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controller {
    /// Configuration (rates, poles, limits).
    pub cfg: ControllerConfig,
    /// x loop gains.
    pub gx: Gains,
    /// z loop gains.
    pub gz: Gains,
    /// Pitch loop gains.
    pub g5: Gains,
    /// Arm loop gains.
    pub g7: Gains,
    m: f64,
    g: f64,
    ia: f64,
    j77: f64,
    k1: f64,
    d1: f64,
    period: f64,
}

impl Controller {
    /// Controller for `model` with configuration `cfg`.
    pub fn new(model: &Model, cfg: ControllerConfig) -> Self {
        Self {
            cfg,
            gx: Gains::from_poles(cfg.poles_x),
            gz: Gains::from_poles(cfg.poles_z),
            g5: Gains::from_poles(cfg.poles_pitch),
            g7: Gains::from_poles(cfg.poles_arm),
            m: model.total_mass(),
            g: model.params.g,
            ia: model.params.i_a,
            j77: model.arm_inertia(),
            k1: model.arm_moment(),
            d1: model.params.d1,
            period: 1.0 / cfg.rate_hz,
        }
    }

    /// Sampling period \[s\].
    pub fn period(&self) -> f64 {
        self.period
    }

    /// Integrator values that make a still hover at configuration `q` an
    /// exact equilibrium of the closed loop (a bumpless start in flight).
    pub fn hover_state(&self, q: &[f64; 4]) -> ControllerState {
        let t7 = -self.k1 * self.g * sin_cos(q[2] + q[3]).1;
        ControllerState {
            i5: t7 / (self.ia * self.g5.ki),
            ..Default::default()
        }
    }

    /// The control law with integrators frozen: returns the command and the
    /// saturation flags `[x, z, pitch, arm]` as signs (+1 upper, -1 lower, 0 none).
    /// `tr` holds the `sin_cos` of `x`'s angles. Inlined: its three
    /// results go back in registers, not through memory. The lanes
    /// (`lanes::update_x4`) repeat its operations in AVX2 registers: a
    /// change here is one there (their test compares the bits).
    #[inline(always)]
    fn law(
        &self,
        st: &ControllerState,
        x: &State,
        r: &Reference,
        tr: StepTrig,
    ) -> (Command, [f64; 4], [f64; 4]) {
        let q = &x.q;
        let u = &x.u;
        // Translational loops (D13⁻¹).
        let ex = r.q[0] - q[0];
        let ez = r.q[1] - q[1];
        let ax = r.a[0] + self.gx.kd * (r.v[0] - u[0]) + self.gx.kp * ex + self.gx.ki * st.ix;
        let az = r.a[1] + self.gz.kd * (r.v[1] - u[1]) + self.gz.kp * ez + self.gz.ki * st.iz;
        let vert = (self.g + az).max(0.2 * self.g);
        let raw_pitch = math::atan2(ax, vert);
        let pm = self.cfg.pitch_max;
        let pitch_ref = raw_pitch.clamp(-pm, pm);
        let sat_x = if raw_pitch > pm {
            1.0
        } else if raw_pitch < -pm {
            -1.0
        } else {
            0.0
        };
        let c5 = tr.t5.1.max(0.5);
        let f_max = 2.0 * self.cfg.f_side_max;
        let f3_raw = self.m * vert / c5;
        let f3 = f3_raw.clamp(0.0, f_max);
        let sat_z = if f3_raw > f_max {
            1.0
        } else if self.g + az < 0.2 * self.g {
            -1.0
        } else {
            0.0
        };
        // Pitch loop (K5⁻¹, D5⁻¹).
        let e5 = pitch_ref - q[2];
        let t2_raw = self.ia * (self.g5.kp * e5 - self.g5.kd * u[2] + self.g5.ki * st.i5);
        let t2_lim = 2.0 * self.d1 * (0.5 * f3).min(self.cfg.f_side_max - 0.5 * f3).max(0.0);
        let t2 = t2_raw.clamp(-t2_lim, t2_lim);
        let sat_5 = if t2_raw > t2_lim {
            1.0
        } else if t2_raw < -t2_lim {
            -1.0
        } else {
            0.0
        };
        // Arm loop (D7⁻¹), error wrapped for the full 360° range.
        let e7 = wrap_angle(r.q[2] - q[3]);
        let alpha = r.a[2] + self.g7.kd * (r.v[2] - u[3]) + self.g7.kp * e7 + self.g7.ki * st.i7;
        let t7_raw = self.j77 * alpha - self.k1 * self.g * tr.t57.1;
        let t7 = t7_raw.clamp(-self.cfg.t7_max, self.cfg.t7_max);
        let sat_7 = if t7_raw > self.cfg.t7_max {
            1.0
        } else if t7_raw < -self.cfg.t7_max {
            -1.0
        } else {
            0.0
        };
        (
            Command {
                f3,
                t2,
                t7,
                pitch_ref,
            },
            [ex, ez, e5, e7],
            [sat_x, sat_z, sat_5, sat_7],
        )
    }

    /// One controller update: computes the command from the state and the
    /// reference, then advances the integrators by one period (frozen where
    /// the actuator saturates in the direction of the error).
    #[inline]
    pub fn update(&self, st: &mut ControllerState, x: &State, r: &Reference) -> Command {
        self.update_trig(st, x, r, StepTrig::of(&x.q))
    }

    /// [`Controller::update`] with the `sin_cos` of `x`'s angles already
    /// known (the simulator computes them once per step).
    #[inline(always)]
    pub(crate) fn update_trig(
        &self,
        st: &mut ControllerState,
        x: &State,
        r: &Reference,
        tr: StepTrig,
    ) -> Command {
        let (cmd, e, sat) = self.law(st, x, r, tr);
        let h = self.period;
        let integ = [&mut st.ix, &mut st.iz, &mut st.i5, &mut st.i7];
        for ((i, e), s) in integ.into_iter().zip(e).zip(sat) {
            if s == 0.0 || s * e < 0.0 {
                *i += h * e;
            }
        }
        cmd
    }

    /// The command the law gives now, without touching the integrators.
    pub fn peek(&self, st: &ControllerState, x: &State, r: &Reference) -> Command {
        self.law(st, x, r, StepTrig::of(&x.q)).0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::VehicleParams;

    #[test]
    fn default_altitude_stiffness() {
        let m = Model::new(VehicleParams::default());
        let c = Controller::new(&m, ControllerConfig::default());
        // (s+0.8)(s+1)(s+1.2): kp = 0.8 + 0.96 + 1.2 = 2.96 s⁻².
        assert!((c.gz.kp - 2.96).abs() < 1e-12);
        assert!((m.total_mass() * c.gz.kp - 15.836).abs() < 1e-9);
    }

    #[test]
    fn pole_assignment_gives_the_characteristic_polynomial() {
        let g = Gains::from_poles([1.0, 2.0, 3.0]);
        // (s+1)(s+2)(s+3) = s³ + 6 s² + 11 s + 6
        assert_eq!((g.kd, g.kp, g.ki), (6.0, 11.0, 6.0));
    }

    #[test]
    fn hover_command_is_the_equilibrium() {
        let m = Model::new(VehicleParams::default());
        let c = Controller::new(&m, ControllerConfig::default());
        let q = [0.0, 5.0, 0.0, 0.4];
        let st = c.hover_state(&q);
        let x = State { q, u: [0.0; 4] };
        let r = Reference {
            q: [0.0, 5.0, 0.4],
            ..Default::default()
        };
        let cmd = c.peek(&st, &x, &r);
        let h = m.hover_inputs(0.4);
        assert!((cmd.f3 - h.f3).abs() < 1e-12);
        assert!((cmd.t2 - h.t2).abs() < 1e-12);
        assert!((cmd.t7 - h.t7).abs() < 1e-12);
    }

    #[test]
    fn saturation_limits_each_side() {
        let m = Model::new(VehicleParams::default());
        let c = Controller::new(&m, ControllerConfig::default());
        let x = State {
            q: [0.0, 0.0, 0.0, 0.0],
            u: [0.0; 4],
        };
        // A huge climb and pitch demand.
        let r = Reference {
            q: [50.0, 100.0, 3.0],
            ..Default::default()
        };
        let mut st = ControllerState::default();
        let cmd = c.update(&mut st, &x, &r);
        let (fl, fr) = crate::aero::block::split(cmd.f3, cmd.t2, 0.41);
        let fm = c.cfg.f_side_max;
        assert!(fl >= -1e-9 && fl <= fm + 1e-9 && fr >= -1e-9 && fr <= fm + 1e-9);
        assert!(cmd.pitch_ref.abs() <= c.cfg.pitch_max + 1e-12);
        assert!(cmd.t7.abs() <= c.cfg.t7_max + 1e-12);
        // Saturated loops did not integrate.
        assert_eq!(st.iz, 0.0);
        assert_eq!(st.i7, 0.0);
    }
}
