//! The closed-loop simulator (Fig. 13b): controller → aerodynamic block →
//! plant, integrated by a fixed-step explicit Runge-Kutta scheme
//! (`sim.scheme`: Ralston's RK3 by default, or RK4).
//!
//! * The plant (eq. 3-5) is integrated with step `dt`; the controller is
//!   sampled every `period / dt` steps and its command held (zero-order hold).
//!   By default `dt` is the controller period (5 ms): one step per sample,
//!   over which the plant's inputs are constant.
//! * With each controller sample, τ is read at both rotor centres (eq. 11)
//!   and the command is passed through the aerodynamic block (eq. 10, 12);
//!   the resulting `(F3, T2, T7)` are held with the command (or renewed every
//!   step with `sim.aero_every_step`). A recorded row holds the state at `t`
//!   and exactly the forces that act over `[t, t + dt)`.
//! * Collisions: between two steps the flight is the cubic Hermite
//!   interpolant of their states (`dense`). An exact footprint check (closed
//!   form, `scene/fast.rs`) gives a clearance budget; each step spends
//!   `dt · v`, where `v` bounds the speed of every footprint point along the
//!   interpolant. A step the budget does not cover is certified inside by
//!   conservative advancement (exact checks at the interpolated states, each
//!   clearing the next `slack / v` of time), which also finds the first
//!   violation's time inside the step. A checked pose less than [`GRAZE`]
//!   from the margin or the limits is a violation (a graze cannot be told
//!   from a contact in finitely many checks). The checks depend on the
//!   flight's states alone: a recorded flight (whose rows get their own
//!   clearances) ends exactly as an unrecorded one.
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

pub(crate) use disturbance::{drag_lanes, DragIn};
pub use disturbance::{Calm, Disturbance, Drag};
pub(crate) use lanes::{fly_lanes, Either, LaneFeed, LaneFlight, LaneSim};
pub use state::{DivergenceReason, Outcome, OutcomeKind, SimState, Violation};
pub use trace::Trace;

mod dense;

/// A checked pose closer than this to the safety margin (or the limits)
/// counts as a violation \[m\] (see the module doc).
pub const GRAZE: f64 = 1e-6;

use crate::aero::{block, TauField};
use crate::control::{Controller, Fed};
use crate::dynamics::{Inputs, Model, State, StepTrig};
use crate::error::FieldError;
use crate::geometry::{rotor_positions_trig, Footprint};
use crate::params::{controller_steps, Scheme, SimConfig};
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

    /// Exact footprint check of the monitor at time `t`, pose `q`: renews
    /// the minimum clearance; gives the clearance budget `q` leaves, or the
    /// violation when it is within [`GRAZE`] of the margin or the limits.
    #[inline]
    fn pose_check(&self, s: &mut SimState, t: f64, q: &[f64; 4]) -> Result<f64, Violation> {
        let chk = self.scene.check(&Footprint::new(&self.model.params, q));
        let c = chk.clearance.distance;
        s.min_clearance = s.min_clearance.min(c);
        let slack = (c - self.scene.safety_margin).min(chk.limit_slack);
        // NaN (a state that diverged) is a violation too.
        if slack < GRAZE || slack.is_nan() {
            return Err(Violation {
                t,
                q: *q,
                clearance: c,
                obstacle: chk.clearance.obstacle,
                out_of_limits: chk.limit_slack < GRAZE,
            });
        }
        Ok(match self.min_clearance_resolution {
            // Between checks no state comes closer than `c - budget`.
            Some(eps) => slack.min(c - s.min_clearance + eps),
            None => slack,
        })
    }

    /// The clearance of a recorded row (the recorder's own check: the
    /// monitor does not see it).
    #[inline]
    fn row_clearance(&self, q: &[f64; 4]) -> f64 {
        self.scene
            .check(&Footprint::new(&self.model.params, q))
            .clearance
            .distance
    }

    /// Flies one flight from each of `states`, all following `reference` to
    /// step `k_end`, eight side by side (the lanes of the planner's batched
    /// edge checks; AVX2 registers where the CPU has them). Each flight ends
    /// exactly as [`Simulator::run`] from the same state ends it, bit for
    /// bit; `states` are left where their flights ended, and the outcomes
    /// are returned in the same order.
    pub fn run_side_by_side<R: ReferenceSource>(
        &self,
        states: &mut [SimState],
        reference: &R,
        k_end: u64,
    ) -> Vec<Outcome> {
        struct Feed<'s, 'r, S, R> {
            sim: S,
            reference: &'r R,
            k_end: u64,
            states: &'s mut [SimState],
            next: usize,
            outcomes: Vec<Option<Outcome>>,
        }
        impl<'r, S: LaneSim, R: ReferenceSource> LaneFeed<S, &'r R> for Feed<'_, 'r, S, R> {
            fn next(&mut self) -> Option<LaneFlight<S, &'r R>> {
                let tag = self.next;
                let state = *self.states.get(tag)?;
                self.next += 1;
                Some(LaneFlight {
                    sim: self.sim,
                    state,
                    reference: self.reference,
                    k_end: self.k_end,
                    tag,
                })
            }
            fn done(&mut self, tag: usize, outcome: Outcome, state: &SimState) -> bool {
                self.states[tag] = *state;
                self.outcomes[tag] = Some(outcome);
                true
            }
        }
        let n = states.len();
        let mut feed = Feed {
            sim: self,
            reference,
            k_end,
            states,
            next: 0,
            outcomes: vec![None; n],
        };
        fly_lanes::<8, _, _, _>(&mut feed);
        feed.outcomes
            .into_iter()
            .map(|o| o.expect("every flight of the feed ends and is reported"))
            .collect()
    }

    /// Flies from `s` until step `k_end` (or the first violation), following
    /// `reference`. Records every step into `trace` when given (then every
    /// step also gets an exact clearance). Allocation-free without a trace.
    pub fn run<R: ReferenceSource>(
        &self,
        s: &mut SimState,
        reference: &R,
        k_end: u64,
        trace: Option<&mut Trace>,
        cancel: Option<&AtomicBool>,
    ) -> Outcome {
        // One loop per scheme, so that the step's stages stay inline.
        match self.cfg.scheme {
            Scheme::Rk3 => self.run_by::<3, R>(s, reference, k_end, trace, cancel),
            Scheme::Rk4 => self.run_by::<4, R>(s, reference, k_end, trace, cancel),
        }
    }

    /// [`Simulator::run`] by the scheme of `STAGES` stages.
    fn run_by<const STAGES: u8, R: ReferenceSource>(
        &self,
        s: &mut SimState,
        reference: &R,
        k_end: u64,
        mut trace: Option<&mut Trace>,
        cancel: Option<&AtomicBool>,
    ) -> Outcome {
        let mut cur = self.cursor(s);
        while s.k < k_end {
            let tr = StepTrig::of(&s.x.q);
            let tr =
                match self.before_plant(s, &mut cur, reference, trace.as_deref_mut(), cancel, tr) {
                    Ok(tr) => tr,
                    Err(o) => return o,
                };
            s.x = self.model.step_by::<STAGES>(&s.x, &s.inp, self.cfg.dt, tr);
            if let Some(o) = self.after_plant(s, &mut cur, self.speed_bound(&s.x), None) {
                if let (Some(tr), Outcome::Collision(v)) = (trace.as_deref_mut(), &o) {
                    // The monitor's own check of that pose gave its clearance.
                    tr.push(v.t, &s.x, &s.cmd, &s.inp, s.tau, v.clearance);
                }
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
            x0: s.x,
        }
    }

    /// The part of step `k` before the plant: controller sample
    /// ([`Simulator::sample`], then the controller), and
    /// [`Simulator::after_sample`]. `tr` holds `sin_cos(q5)` and
    /// `sin_cos(q5 + q7)` of the state (the lanes compute them side by side,
    /// with the plant step that reached it); they are handed back for the
    /// plant step, or how the flight ended.
    #[inline(always)]
    pub(crate) fn before_plant<R: ReferenceSource>(
        &self,
        s: &mut SimState,
        cur: &mut Cursor,
        reference: &R,
        trace: Option<&mut Trace>,
        cancel: Option<&AtomicBool>,
        tr: StepTrig,
    ) -> Result<StepTrig, Outcome> {
        let fed = self.sample(s, cur, reference, cancel, tr)?;
        if let Some(f) = &fed {
            s.cmd = self.controller.update_trig(&mut s.ctrl, &f.x, &f.r, f.tr);
        }
        self.after_sample(s, cur, fed.is_some(), trace, tr)
    }

    /// Whether step `k` is a controller sample, and if so what the
    /// controller is fed: the state through the disturbance's feedback, its
    /// `sin_cos` (the step's own `tr` when the angles are fed unchanged) and
    /// the reference. A cancelled flight ends here.
    #[inline(always)]
    pub(crate) fn sample<R: ReferenceSource>(
        &self,
        s: &SimState,
        cur: &mut Cursor,
        reference: &R,
        cancel: Option<&AtomicBool>,
        tr: StepTrig,
    ) -> Result<Option<Fed>, Outcome> {
        Ok(self
            .sample_raw(s, cur, reference, cancel, tr)?
            .map(|(mut f, fresh)| {
                if !fresh {
                    f.tr = StepTrig::of(&f.x.q);
                }
                f
            }))
    }

    /// [`Simulator::sample`] with the fed angles' `sin_cos` left to the
    /// caller when the feedback moved them: `(fed, fresh)`, where `fresh`
    /// says whether `fed.tr` holds them (the lanes compute the others four
    /// at a time).
    #[inline(always)]
    pub(crate) fn sample_raw<R: ReferenceSource>(
        &self,
        s: &SimState,
        cur: &mut Cursor,
        reference: &R,
        cancel: Option<&AtomicBool>,
        tr: StepTrig,
    ) -> Result<Option<(Fed, bool)>, Outcome> {
        if cur.to_tick != 0 {
            return Ok(None);
        }
        cur.to_tick = self.ctrl_every;
        if let Some(c) = cancel {
            if s.k.is_multiple_of(self.ctrl_every * 64) && c.load(Ordering::Relaxed) {
                return Err(Outcome::Cancelled { t: self.time(s) });
            }
        }
        let x = self.disturbance.feedback(s.k, &s.x);
        // Fed the state's own angles (no feedback noise on them): their
        // sines and cosines are the step's, bit for bit.
        let same = x.q[2].to_bits() == s.x.q[2].to_bits() && x.q[3].to_bits() == s.x.q[3].to_bits();
        let fed = Fed {
            x,
            tr,
            r: reference.at(s.k),
        };
        Ok(Some((fed, same)))
    }

    /// The rest of step `k` before the plant, once the controller has
    /// updated `s.cmd` (when the step `ticked`): collision monitor,
    /// aerodynamic block, disturbance force, trace row.
    #[inline(always)]
    pub(crate) fn after_sample(
        &self,
        s: &mut SimState,
        cur: &mut Cursor,
        ticked: bool,
        mut trace: Option<&mut Trace>,
        tr: StepTrig,
    ) -> Result<StepTrig, Outcome> {
        self.check_start(s, trace.as_deref_mut())?;
        debug_assert_eq!(tr, StepTrig::of(&s.x.q), "sin_cos of the state's angles");
        if self.aero_due(ticked) {
            self.aero_block(s, tr.t5);
            self.add_force(s);
        }
        if let Some(tr) = trace {
            let c = self.row_clearance(&s.x.q);
            tr.push(self.time(s), &s.x, &s.cmd, &s.inp, s.tau, c);
        }
        cur.x0 = s.x;
        Ok(tr)
    }

    /// Collision monitor of the first state of a flight (later states are
    /// covered by the steps that reach them, `after_plant`).
    #[inline(always)]
    pub(crate) fn check_start(
        &self,
        s: &mut SimState,
        trace: Option<&mut Trace>,
    ) -> Result<(), Outcome> {
        if s.budget < 0.0 {
            let q = s.x.q;
            match self.pose_check(s, self.time(s), &q) {
                Ok(b) => s.budget = b,
                Err(v) => {
                    if let Some(tr) = trace {
                        let c = v.clearance;
                        tr.push(self.time(s), &s.x, &s.cmd, &s.inp, s.tau, c);
                    }
                    return Err(Outcome::Collision(v));
                }
            }
        }
        Ok(())
    }

    /// Whether the aerodynamic block runs at a step (every controller
    /// sample, or every step with `sim.aero_every_step`).
    #[inline(always)]
    pub(crate) fn aero_due(&self, ticked: bool) -> bool {
        ticked || self.cfg.aero_every_step
    }

    /// The disturbance's external force over step `k`, renewed with the
    /// aerodynamic block.
    #[inline(always)]
    pub(crate) fn add_force(&self, s: &mut SimState) {
        [s.inp.fx, s.inp.fz] = self.disturbance.force(s.k, self.time(s), &s.x);
    }

    /// [`Simulator::add_force`]'s force as a drag law, when the disturbance
    /// gives one ([`Disturbance::drag`]).
    #[inline(always)]
    pub(crate) fn drag(&self, s: &SimState) -> Option<Drag> {
        self.disturbance.drag(s.k, self.time(s))
    }

    /// The part of a step after the plant has moved `s.x` to step `k + 1`
    /// (whose speed bound is `v1`): the step counter, divergence checks and
    /// the collision monitor over the step, whose speed bound
    /// (`dense::speed_bound`) is `vd` when the plant step computed it. On a
    /// collision inside the step, `s.x` becomes the interpolated state at
    /// the violation.
    #[inline(always)]
    pub(crate) fn after_plant(
        &self,
        s: &mut SimState,
        cur: &mut Cursor,
        v1: f64,
        vd: Option<f64>,
    ) -> Option<Outcome> {
        debug_assert_eq!(v1.to_bits(), self.speed_bound(&s.x).to_bits());
        s.k += 1;
        cur.to_tick -= 1;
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
        let h = self.cfg.dt;
        let dense =
            || dense::speed_bound(&cur.x0, &s.x, h, self.body_radius, self.model.params.l_b);
        let v = match vd {
            // A NaN bound: the lanes' and `f64::max`'s NaN may differ.
            Some(v) if !v.is_nan() => {
                debug_assert_eq!(v.to_bits(), dense().to_bits(), "the step's speed bound");
                v
            }
            _ => dense(),
        };
        let need = h * v;
        if s.budget >= need {
            s.budget -= need;
            return None;
        }
        self.certify_step(s, &cur.x0, v).map(Outcome::Collision)
    }

    /// Certifies the rest of the step `x0 → s.x` the budget does not cover,
    /// by conservative advancement along the interpolant at speed bound `v`
    /// (> 0): each exact check clears the next `slack / v` of time. Gives
    /// the first violation (then `s.x` is the state there), or renews the
    /// budget for the next step.
    #[cold]
    #[inline(never)]
    fn certify_step(&self, s: &mut SimState, x0: &State, v: f64) -> Option<Violation> {
        let h = self.cfg.dt;
        let t0 = (s.k - 1) as f64 * h;
        let x1 = s.x;
        // Time into the step still covered by the budget.
        let mut tau = s.budget / v;
        loop {
            let x = if tau < h {
                dense::at(x0, &x1, h, tau / h)
            } else {
                x1
            };
            let slack = match self.pose_check(s, t0 + tau.min(h), &x.q) {
                Ok(b) => b,
                Err(violation) => {
                    s.x = x;
                    return Some(violation);
                }
            };
            if tau >= h {
                s.budget = slack;
                return None;
            }
            // Each pass advances at least GRAZE / v: a step takes at most
            // h v / GRAZE checks.
            let reach = tau + slack / v;
            if reach >= h {
                s.budget = slack - (h - tau) * v;
                return None;
            }
            tau = reach;
        }
    }

    /// The end of a flight that reached its last step.
    ///
    /// The final state is covered by the step that reached it; a recorded
    /// flight also gets its clearance in the last row. The check schedule
    /// depends only on the states, never on where a run was split or whether
    /// it is recorded, so a flight continued from a stored state is
    /// bit-identical.
    pub(crate) fn finish(&self, s: &mut SimState, trace: Option<&mut Trace>) -> Outcome {
        if let Some(tr) = trace {
            let c = self.row_clearance(&s.x.q);
            tr.push(self.time(s), &s.x, &s.cmd, &s.inp, s.tau, c);
        }
        Outcome::Completed
    }

    /// The surfaces of the left and right rotors of state `x`
    /// (`sin_cos(q5)` = `t5`), as the τ field gives them to the lanes'
    /// aerodynamic block (`TauField::lane_sides`).
    #[inline(always)]
    pub(crate) fn rotor_sides(&self, x: &State, t5: (f64, f64)) -> [[f64; 4]; 2] {
        let (l, r) = rotor_positions_trig(&self.model.params, &x.q, t5);
        [self.tau.lane_sides(l), self.tau.lane_sides(r)]
    }

    /// The aerodynamic block (eq. 10-12): what the plant receives for the
    /// command `s.cmd`, with `sin_cos(q5)` of the state already known; sets
    /// `s.inp` (without the disturbance's force) and `s.tau`.
    #[inline(always)]
    pub(crate) fn aero_block(&self, s: &mut SimState, t5: (f64, f64)) {
        let (l, r) = rotor_positions_trig(&self.model.params, &s.x.q, t5);
        let tau = self.tau.tau_pair(l, r);
        let d1 = self.model.params.d1;
        let force = block::apply(s.cmd.f3, s.cmd.t2, tau.0, tau.1, d1);
        set_block(s, force, tau);
    }
}

/// The block's `(F3, T2)` in effect and `(τ_L, τ_R)` into `s`: the plant's
/// inputs with the command's `T7` (the disturbance's force is added after).
#[inline(always)]
pub(crate) fn set_block(s: &mut SimState, (f3, t2): (f64, f64), tau: (f64, f64)) {
    s.inp = Inputs {
        f3,
        t2,
        t7: s.cmd.t7,
        fx: 0.0,
        fz: 0.0,
    };
    s.tau = tau;
}

/// What a flight's loop carries between steps besides its [`SimState`]
/// (both are derived from the state, so a flight may stop and go on).
#[doc(hidden)]
#[derive(Clone, Copy, Debug)]
pub struct Cursor {
    /// Steps until the next controller sample.
    to_tick: u64,
    /// The state at the start of the step being taken.
    x0: State,
}

#[cfg(test)]
mod tests;
