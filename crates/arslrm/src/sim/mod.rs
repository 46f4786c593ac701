//! The closed-loop simulator (Fig. 13b): controller → aerodynamic block →
//! plant, integrated by fixed-step RK4.
//!
//! * The plant (eq. 3-5) is integrated with step `dt`; the controller is
//!   sampled every `period / dt` steps and its command held (zero-order hold).
//! * With each controller sample, τ is read at both rotor centres (eq. 11)
//!   and the command is passed through the aerodynamic block (eq. 10, 12);
//!   the resulting `(F3, T2, T7)` are held with the command (or renewed every
//!   step with `sim.aero_every_step`). A recorded row holds the state at `t`
//!   and exactly the forces that act over `[t, t + dt)`.
//! * Collisions: an exact footprint check (closed form, `scene/fast.rs`) gives a clearance budget;
//!   each step spends `dt · v_max`, where `v_max` bounds the speed of every
//!   footprint point, and a new exact check is made when it runs out. No
//!   state between checks can come closer than the margin unnoticed.
//! * A [`Disturbance`] (none in the paper's world: [`Calm`]) may add an
//!   external force at the UAV's centre, renewed with the aerodynamic block,
//!   and noise on what the controller is fed of `q` and `u`; both are pure
//!   functions of time and step, so a continued flight stays bit-identical.
//! * The whole state — plant, controller integrators, held command, step
//!   counter, collision budget — is one `Copy` value ([`SimState`]), so a
//!   flight can be stopped at a tree node and continued bit-for-bit.

mod disturbance;
mod lanes;
mod state;
mod trace;

pub use disturbance::{Calm, Disturbance};
pub use lanes::{fly_lanes, Either, LaneFeed, LaneFlight, LaneSim};
pub use state::{DivergenceReason, Outcome, OutcomeKind, SimState, Violation};
pub use trace::Trace;

use crate::aero::{block, TauField};
use crate::control::{Command, Controller};
use crate::dynamics::{Inputs, Model, State};
use crate::error::FieldError;
use crate::geometry::{rotor_positions_trig, Footprint};
use crate::params::{controller_steps, SimConfig};
use crate::scene::Scene;
use crate::trajectory::ReferenceSource;
use std::sync::atomic::{AtomicBool, Ordering};

/// The closed loop over one scene and τ field, in a world disturbed by `D`
/// (default: none). Cheap to share between threads.
#[derive(Clone, Copy, Debug)]
pub struct Simulator<'a, T: TauField, D: Disturbance = Calm> {
    /// Plant (in a perturbed world, not the model the controller inverts).
    pub model: &'a Model,
    /// Controller (it keeps the nominal model it was built for).
    pub controller: &'a Controller,
    /// Scene for collision checks.
    pub scene: &'a Scene,
    /// τ field (`NoAero` for the world without aerodynamics).
    pub tau: &'a T,
    /// Step and limits.
    pub cfg: SimConfig,
    /// Wind and feedback noise.
    pub disturbance: D,
    /// Minimum-clearance resolution \[m\]: with `Some(ε)`, exact checks are
    /// also made often enough that the reported minimum clearance is within
    /// `ε` of the true one (`None`: only the margin is guaranteed).
    pub min_clearance_resolution: Option<f64>,
    ctrl_every: u64,
    body_radius: f64,
}

/// Error building a simulator: a configuration field is out of range, or
/// the controller period is not a whole number of steps.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// Bad simulator or controller configuration.
    #[error(transparent)]
    Config(#[from] FieldError),
}

impl<'a, T: TauField> Simulator<'a, T> {
    /// Assembles a simulator; the controller period must be `n · dt`.
    pub fn new(
        model: &'a Model,
        controller: &'a Controller,
        scene: &'a Scene,
        tau: &'a T,
        cfg: SimConfig,
    ) -> Result<Self, SimError> {
        cfg.validate().map_err(|e| e.within("sim"))?;
        let ctrl_every = controller_steps(&controller.cfg, &cfg)?;
        Ok(Self {
            model,
            controller,
            scene,
            tau,
            cfg,
            disturbance: Calm,
            min_clearance_resolution: None,
            ctrl_every,
            body_radius: model.params.body_radius(),
        })
    }
}

impl<'a, T: TauField, D: Disturbance> Simulator<'a, T, D> {
    /// The same closed loop in a world disturbed by `d`.
    pub fn with_disturbance<E: Disturbance>(self, d: E) -> Simulator<'a, T, E> {
        Simulator {
            model: self.model,
            controller: self.controller,
            scene: self.scene,
            tau: self.tau,
            cfg: self.cfg,
            disturbance: d,
            min_clearance_resolution: self.min_clearance_resolution,
            ctrl_every: self.ctrl_every,
            body_radius: self.body_radius,
        }
    }

    /// Steps between controller samples.
    pub fn ctrl_every(&self) -> u64 {
        self.ctrl_every
    }

    /// Steady hover at `q = (q1, q3, 0, q7)`, at step 0.
    pub fn hover_start(&self, q1: f64, q3: f64, q7: f64) -> SimState {
        SimState::hover(self.controller, q1, q3, q7)
    }

    /// Time of a state \[s\].
    pub fn time(&self, s: &SimState) -> f64 {
        s.k as f64 * self.cfg.dt
    }

    #[inline]
    fn speed_bound(&self, x: &State) -> f64 {
        crate::dynamics::speed_bound(&x.u, self.body_radius, self.model.params.l_b)
    }

    /// Exact footprint check of the current state: renews the clearance
    /// budget and the minimum clearance; returns the clearance and, when the
    /// state violates the margin or the limits, the violation.
    #[inline]
    fn exact_update(&self, s: &mut SimState, margin: f64) -> (f64, Option<Violation>) {
        let chk = self
            .scene
            .check(&Footprint::new(&self.model.params, &s.x.q));
        let c = chk.clearance.distance;
        s.min_clearance = s.min_clearance.min(c);
        s.budget = (c - margin).min(chk.limit_slack);
        if let Some(eps) = self.min_clearance_resolution {
            // Between checks no state comes closer than `c - budget`.
            s.budget = s.budget.min(c - s.min_clearance + eps);
        }
        let violation = (s.budget < 0.0).then(|| Violation {
            t: self.time(s),
            q: s.x.q,
            clearance: c,
            obstacle: chk.clearance.obstacle,
            out_of_limits: chk.limit_slack < 0.0,
        });
        (c, violation)
    }

    /// Flies from `s` until step `k_end` (or the first violation), following
    /// `reference`. Records every step into `trace` when given (then every
    /// step also gets an exact clearance). Allocation-free without a trace.
    pub fn run<R: ReferenceSource>(
        &self,
        s: &mut SimState,
        reference: &R,
        k_end: u64,
        mut trace: Option<&mut Trace>,
        cancel: Option<&AtomicBool>,
    ) -> Outcome {
        let mut cur = self.cursor(s);
        while s.k < k_end {
            let t5 = crate::trig::sin_cos(s.x.q[2]);
            let t5 =
                match self.before_plant(s, &mut cur, reference, trace.as_deref_mut(), cancel, t5) {
                    Ok(t5) => t5,
                    Err(o) => return o,
                };
            s.x = self.model.rk4_step_trig(&s.x, &s.inp, self.cfg.dt, t5);
            if let Some(o) = self.after_plant(s, &mut cur, self.speed_bound(&s.x)) {
                return o;
            }
        }
        self.finish(s, trace)
    }

    /// The loop state of a flight starting at `s` (see [`Cursor`]).
    #[inline(always)]
    pub(crate) fn cursor(&self, s: &SimState) -> Cursor {
        Cursor {
            // Steps until the next controller sample (k ≡ 0 mod ctrl_every),
            // kept as a countdown so the loop needs no division per step.
            to_tick: (self.ctrl_every - s.k % self.ctrl_every) % self.ctrl_every,
            v_now: self.speed_bound(&s.x),
        }
    }

    /// The part of step `k` before the plant: controller sample, collision
    /// monitor, aerodynamic block, disturbance force, trace row. `t5` is
    /// `sin_cos(q5)` of the state (the lanes compute it side by side); it is
    /// handed back for the plant step, or how the flight ended.
    #[inline(always)]
    pub(crate) fn before_plant<R: ReferenceSource>(
        &self,
        s: &mut SimState,
        cur: &mut Cursor,
        reference: &R,
        trace: Option<&mut Trace>,
        cancel: Option<&AtomicBool>,
        t5: (f64, f64),
    ) -> Result<(f64, f64), Outcome> {
        let ticked = cur.to_tick == 0;
        if ticked {
            cur.to_tick = self.ctrl_every;
            if let Some(c) = cancel {
                if s.k.is_multiple_of(self.ctrl_every * 64) && c.load(Ordering::Relaxed) {
                    return Err(Outcome::Cancelled { t: self.time(s) });
                }
            }
            let fed = self.disturbance.feedback(s.k, &s.x);
            s.cmd = self
                .controller
                .update(&mut s.ctrl, &fed, &reference.at(s.k));
        }
        // Collision monitor (before the step: the state at time k).
        let recording = trace.is_some();
        let mut clearance = f64::NAN;
        if recording || s.budget < 0.0 {
            let (c, violation) = self.exact_update(s, self.scene.safety_margin);
            clearance = c;
            if let Some(v) = violation {
                if let Some(tr) = trace {
                    tr.push(self.time(s), &s.x, &s.cmd, &s.inp, s.tau, c);
                }
                return Err(Outcome::Collision(v));
            }
        }
        debug_assert_eq!(
            t5,
            crate::trig::sin_cos(s.x.q[2]),
            "sin_cos(q5) of the state"
        );
        if ticked || self.cfg.aero_every_step {
            (s.inp, s.tau) = self.aero_block(&s.x, &s.cmd, self.model.params.d1, t5);
            [s.inp.fx, s.inp.fz] = self.disturbance.force(s.k, self.time(s), &s.x);
        }
        if let Some(tr) = trace {
            tr.push(self.time(s), &s.x, &s.cmd, &s.inp, s.tau, clearance);
        }
        Ok(t5)
    }

    /// The part of a step after the plant has moved `s.x` to step `k + 1`
    /// (whose speed bound is `v1`): the step counter, divergence checks and
    /// the clearance budget.
    #[inline(always)]
    pub(crate) fn after_plant(
        &self,
        s: &mut SimState,
        cur: &mut Cursor,
        v1: f64,
    ) -> Option<Outcome> {
        debug_assert_eq!(v1.to_bits(), self.speed_bound(&s.x).to_bits());
        s.k += 1;
        cur.to_tick -= 1;
        let v0 = cur.v_now;
        cur.v_now = v1;
        if v1.is_nan() || v1 >= self.cfg.max_speed * 4.0 {
            return Some(Outcome::Divergence {
                t: self.time(s),
                reason: if v1.is_nan() {
                    DivergenceReason::StateNan
                } else {
                    DivergenceReason::SpeedRunaway
                },
            });
        }
        let fastest = s.x.u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if fastest > self.cfg.max_speed {
            return Some(Outcome::Divergence {
                t: self.time(s),
                reason: DivergenceReason::SpeedRunaway,
            });
        }
        s.budget -= self.cfg.dt * v0.max(v1);
        None
    }

    /// The end of a flight that reached its last step.
    ///
    /// The final state is covered by the budget (a lower bound on its slack);
    /// a recorded flight also gets its exact clearance in the last row. The
    /// check schedule depends only on the states, never on where a run was
    /// split, so a flight continued from a stored state is bit-identical.
    pub(crate) fn finish(&self, s: &mut SimState, trace: Option<&mut Trace>) -> Outcome {
        if let Some(tr) = trace {
            let (c, violation) = self.exact_update(s, self.scene.safety_margin);
            tr.push(self.time(s), &s.x, &s.cmd, &s.inp, s.tau, c);
            if let Some(v) = violation {
                return Outcome::Collision(v);
            }
        }
        Outcome::Completed
    }

    /// The aerodynamic block (eq. 10-12): what the plant receives for `cmd`,
    /// with `sin_cos(q5)` of the state already known.
    #[inline]
    fn aero_block(
        &self,
        x: &State,
        cmd: &Command,
        d1: f64,
        t5: (f64, f64),
    ) -> (Inputs, (f64, f64)) {
        let (l, r) = rotor_positions_trig(&self.model.params, &x.q, t5);
        let (tl, tr) = self.tau.tau_pair(l, r);
        let (f3, t2) = block::apply(cmd.f3, cmd.t2, tl, tr, d1);
        (
            Inputs {
                f3,
                t2,
                t7: cmd.t7,
                fx: 0.0,
                fz: 0.0,
            },
            (tl, tr),
        )
    }
}

/// What a flight's loop carries between steps besides its [`SimState`]
/// (both are derived from the state, so a flight may stop and go on).
#[doc(hidden)]
#[derive(Clone, Copy, Debug)]
pub struct Cursor {
    /// Steps until the next controller sample.
    to_tick: u64,
    /// Speed bound of the current state (`Simulator::speed_bound`).
    v_now: f64,
}

#[cfg(test)]
mod tests;
