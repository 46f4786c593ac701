//! Many closed-loop flights stepped side by side, in `W` lanes.
//!
//! One flight's Runge-Kutta step is a chain of dependent operations: the
//! processor waits on each result's latency. Independent flights (the
//! members of an ensemble, the candidate edges of a planner batch) have
//! independent chains, so [`fly_lanes`] steps `W` of them together: the
//! controllers update side by side at their samples
//! (`control::update_lanes`), and so do the aerodynamic blocks' formulas
//! (`aero::block_lanes`, from the surfaces each flight's τ field finds) and
//! the perturbed worlds' wind drags (`sim::drag_lanes`, where a
//! disturbance's force is a drag law, `Disturbance::drag`); the reference,
//! the τ lookups and the collision monitor stay per flight (the monitor's
//! exact checks when a clearance budget runs out), and the plants move in
//! one structure-of-arrays Runge-Kutta step (`dynamics::step_lanes`), each
//! flight's own state in place, which also gives the moved states' speed
//! bounds for the divergence check and (AVX2) the bounds over the steps for
//! the collision monitor. Each flight ends exactly as [`Simulator::run`]
//! would end it, bit for bit: the same code or the same operations in the
//! same order before and after the plant, and a plant step with the same
//! operations in the same order. A lane whose flight ends takes the next
//! one from the feed. The flights of one call may fly in different worlds,
//! even of two types ([`Either`]: the nominal world and perturbed ones).

use super::{
    drag_lanes, set_block, Cursor, Disturbance, Drag, DragIn, Outcome, SimState, Simulator,
};
use crate::aero::{block_lanes, AeroModel, BlockIn, BlockOut, LaneAero, TauField};
use crate::control::{update_lanes, Command, Controller, ControllerState, Fed, LaneControllers};
use crate::dynamics::{step_lanes, Inputs, LaneModels, Model, Plant, State, StepTrig};
use crate::params::Scheme;
use crate::trajectory::ReferenceSource;
use crate::trig::sin_cos4;

/// A closed loop a lane can fly: a [`Simulator`] (by reference), or
/// [`Either`] of two kinds of them.
pub(crate) trait LaneSim: Copy {
    /// The plant.
    fn model(&self) -> &Model;
    /// Integration step \[s\].
    fn dt(&self) -> f64;
    /// Runge-Kutta scheme of the step.
    fn scheme(&self) -> Scheme;
    /// The loop state of a flight starting at `s`.
    #[doc(hidden)]
    fn cursor(&self, s: &SimState) -> Cursor;
    /// The controller (the lanes run its update side by side).
    fn controller(&self) -> &Controller;
    /// [`Simulator::run`]'s controller sample (no cancel): what the
    /// controller is fed when the step is one, and whether its `sin_cos`
    /// are in it ([`Simulator::sample_raw`]).
    #[doc(hidden)]
    fn sample<R: ReferenceSource>(
        &self,
        s: &SimState,
        cur: &mut Cursor,
        reference: &R,
        tr: StepTrig,
    ) -> Option<(Fed, bool)>;
    /// [`Simulator::check_start`] (no trace).
    #[doc(hidden)]
    fn check_start(&self, s: &mut SimState) -> Result<(), Outcome>;
    /// [`Simulator::aero_due`].
    #[doc(hidden)]
    fn aero_due(&self, ticked: bool) -> bool;
    /// The τ field's lane model (`TauField::lane_model`) and the rotor
    /// offset `d1` \[m\], for the lanes' aerodynamic block.
    #[doc(hidden)]
    fn aero_lane(&self) -> (Option<&AeroModel>, f64);
    /// [`Simulator::rotor_sides`] of `s` (asked only with a lane model).
    #[doc(hidden)]
    fn rotor_sides(&self, s: &SimState, tr: StepTrig) -> [[f64; 4]; 2];
    /// [`Simulator::aero_block`] of `s`, alone: sets its inputs and τ.
    #[doc(hidden)]
    fn aero_block(&self, s: &mut SimState, tr: StepTrig);
    /// [`Simulator::add_force`].
    #[doc(hidden)]
    fn add_force(&self, s: &mut SimState);
    /// [`Simulator::drag`]: `add_force`'s force as a drag law, if it is one.
    #[doc(hidden)]
    fn drag(&self, s: &SimState) -> Option<Drag>;
    /// [`Simulator::run`]'s step after the plant (`v1`: the moved state's
    /// speed bound, `vd` the bound over the step when known, both computed
    /// with the plant step).
    #[doc(hidden)]
    fn after_plant(
        &self,
        s: &mut SimState,
        cur: &mut Cursor,
        v1: f64,
        vd: Option<f64>,
    ) -> Option<Outcome>;
    /// The end of a flight that reached its last step.
    #[doc(hidden)]
    fn finish(&self, s: &mut SimState) -> Outcome;
}

impl<T: TauField, D: Disturbance> LaneSim for &Simulator<'_, T, D> {
    fn model(&self) -> &Model {
        self.model
    }
    fn dt(&self) -> f64 {
        self.cfg.dt
    }
    fn scheme(&self) -> Scheme {
        self.cfg.scheme
    }
    #[inline(always)]
    fn cursor(&self, s: &SimState) -> Cursor {
        Simulator::cursor(self, s)
    }
    fn controller(&self) -> &Controller {
        self.controller
    }
    #[inline(always)]
    fn sample<R: ReferenceSource>(
        &self,
        s: &SimState,
        cur: &mut Cursor,
        reference: &R,
        tr: StepTrig,
    ) -> Option<(Fed, bool)> {
        // Without a cancel flag there is no other end here.
        Simulator::sample_raw(self, s, cur, reference, None, tr).unwrap_or(None)
    }
    #[inline(always)]
    fn check_start(&self, s: &mut SimState) -> Result<(), Outcome> {
        Simulator::check_start(self, s, None)
    }
    #[inline(always)]
    fn aero_due(&self, ticked: bool) -> bool {
        Simulator::aero_due(self, ticked)
    }
    fn aero_lane(&self) -> (Option<&AeroModel>, f64) {
        (self.tau.lane_model(), self.model.params.d1)
    }
    #[inline(always)]
    fn rotor_sides(&self, s: &SimState, tr: StepTrig) -> [[f64; 4]; 2] {
        Simulator::rotor_sides(self, &s.x, tr.t5)
    }
    #[inline(always)]
    fn aero_block(&self, s: &mut SimState, tr: StepTrig) {
        Simulator::aero_block(self, s, tr.t5);
    }
    #[inline(always)]
    fn add_force(&self, s: &mut SimState) {
        Simulator::add_force(self, s)
    }
    #[inline(always)]
    fn drag(&self, s: &SimState) -> Option<Drag> {
        Simulator::drag(self, s)
    }
    #[inline(always)]
    fn after_plant(
        &self,
        s: &mut SimState,
        cur: &mut Cursor,
        v1: f64,
        vd: Option<f64>,
    ) -> Option<Outcome> {
        Simulator::after_plant(self, s, cur, v1, vd)
    }
    fn finish(&self, s: &mut SimState) -> Outcome {
        Simulator::finish(self, s, None)
    }
}

/// One of two kinds of closed loop, for lanes that fly both (MP-ARM-RADA's
/// nominal world and its perturbed worlds).
#[derive(Clone, Copy, Debug)]
pub(crate) enum Either<A, B> {
    /// The first kind.
    Left(A),
    /// The second kind.
    Right(B),
}

macro_rules! either {
    ($e:expr, $s:ident => $body:expr) => {
        match $e {
            Either::Left($s) => $body,
            Either::Right($s) => $body,
        }
    };
}

impl<A: LaneSim, B: LaneSim> LaneSim for Either<A, B> {
    fn model(&self) -> &Model {
        either!(self, s => s.model())
    }
    fn dt(&self) -> f64 {
        either!(self, s => s.dt())
    }
    fn scheme(&self) -> Scheme {
        either!(self, s => s.scheme())
    }
    #[inline(always)]
    fn cursor(&self, st: &SimState) -> Cursor {
        either!(self, s => s.cursor(st))
    }
    fn controller(&self) -> &Controller {
        either!(self, s => s.controller())
    }
    #[inline(always)]
    fn sample<R: ReferenceSource>(
        &self,
        st: &SimState,
        cur: &mut Cursor,
        reference: &R,
        tr: StepTrig,
    ) -> Option<(Fed, bool)> {
        either!(self, s => s.sample(st, cur, reference, tr))
    }
    #[inline(always)]
    fn check_start(&self, st: &mut SimState) -> Result<(), Outcome> {
        either!(self, s => s.check_start(st))
    }
    #[inline(always)]
    fn aero_due(&self, ticked: bool) -> bool {
        either!(self, s => s.aero_due(ticked))
    }
    fn aero_lane(&self) -> (Option<&AeroModel>, f64) {
        either!(self, s => s.aero_lane())
    }
    #[inline(always)]
    fn rotor_sides(&self, st: &SimState, tr: StepTrig) -> [[f64; 4]; 2] {
        either!(self, s => s.rotor_sides(st, tr))
    }
    #[inline(always)]
    fn aero_block(&self, st: &mut SimState, tr: StepTrig) {
        either!(self, s => s.aero_block(st, tr))
    }
    #[inline(always)]
    fn add_force(&self, st: &mut SimState) {
        either!(self, s => s.add_force(st))
    }
    #[inline(always)]
    fn drag(&self, st: &SimState) -> Option<Drag> {
        either!(self, s => s.drag(st))
    }
    #[inline(always)]
    fn after_plant(
        &self,
        st: &mut SimState,
        cur: &mut Cursor,
        v1: f64,
        vd: Option<f64>,
    ) -> Option<Outcome> {
        either!(self, s => s.after_plant(st, cur, v1, vd))
    }
    fn finish(&self, st: &mut SimState) -> Outcome {
        either!(self, s => s.finish(st))
    }
}

/// One flight for a lane: from `state`, following `reference`, to step `k_end`.
#[derive(Clone, Debug)]
pub(crate) struct LaneFlight<S, R> {
    /// The closed loop it flies in (each flight may have its own world).
    pub(crate) sim: S,
    /// Where it starts.
    pub(crate) state: SimState,
    /// What it follows.
    pub(crate) reference: R,
    /// Step it stops at.
    pub(crate) k_end: u64,
    /// The caller's name for it, handed back with its end.
    pub(crate) tag: usize,
}

/// Where [`fly_lanes`] gets its flights and where it reports their ends.
pub(crate) trait LaneFeed<S, R> {
    /// The next flight to start, or `None` when there is none now (the
    /// lanes stop when every lane is idle and this gives `None`).
    fn next(&mut self) -> Option<LaneFlight<S, R>>;
    /// Flight `tag` ended with `outcome` at `state` (for a completed flight,
    /// its state at `k_end`). Returning `false` stops every lane at once.
    fn done(&mut self, tag: usize, outcome: Outcome, state: &SimState) -> bool;
    /// False when flight `tag` is no longer wanted: asked after every step,
    /// and such a flight is dropped from its lane without a [`LaneFeed::done`].
    #[inline(always)]
    fn wanted(&self, _tag: usize) -> bool {
        true
    }
}

/// Steps between asking the feed again for flights while a lane idles
/// (another thread's results may have made some).
const ASK_EVERY: u32 = 16;

struct Active<S, R> {
    flight: LaneFlight<S, R>,
    cur: Cursor,
}

/// `StepTrig::of` the fed state of every lane in `stale`, four lanes to a
/// `trig::sin_cos4` (bit for bit the scalar `sin_cos`).
fn fed_trig<const W: usize>(fed: &mut [Fed; W], stale: &[bool; W]) {
    for at in (0..W).step_by(4) {
        let n = (W - at).min(4);
        if !stale[at..at + n].iter().any(|&s| s) {
            continue;
        }
        let lane = |i: usize, f: fn(&Fed) -> f64| fed.get(at + i).map_or(0.0, f);
        let q5: [f64; 4] = std::array::from_fn(|i| lane(i, |f| f.x.q[2]));
        let q57: [f64; 4] = std::array::from_fn(|i| lane(i, |f| f.x.q[2] + f.x.q[3]));
        let (s5, c5) = sin_cos4(&q5);
        let (s57, c57) = sin_cos4(&q57);
        for i in 0..n {
            if stale[at + i] {
                fed[at + i].tr = StepTrig {
                    t5: (s5[i], c5[i]),
                    t57: (s57[i], c57[i]),
                };
            }
        }
    }
}

/// Flies every flight `feed` gives, `W` at a time (see the module doc).
/// Allocation-free. Lanes are filled lowest first, and four idle lanes of
/// one AVX2 register skip the plant step. The feed is asked for flights when
/// one ended, and every few steps while a lane idles; once it has none, the
/// call returns when every lane is idle.
#[allow(clippy::needless_range_loop)] // lane `l` indexes several arrays
pub(crate) fn fly_lanes<const W: usize, S, R, F>(feed: &mut F)
where
    S: LaneSim,
    R: ReferenceSource,
    F: LaneFeed<S, R>,
{
    let mut lanes: [Option<Active<S, R>>; W] = std::array::from_fn(|_| None);
    let mut models: Option<(LaneModels<W>, LaneControllers<W>)> = None;
    let mut aero = LaneAero::<W>::default();
    // What the plant moves in a lane without a flight.
    let mut spare = [State::default(); W];
    let spare_inputs = Inputs::default();
    // sin_cos of each lane's angles (renewed with the plant step).
    let mut tr = [StepTrig::default(); W];
    // Speed bounds of the moved states and over the steps (with the plant step).
    let mut v = [0.0; W];
    let mut vd = [0.0; W];
    let mut dt = 0.0;
    let mut scheme = Scheme::default();
    // Steps since the feed was last asked for flights (it is asked when a
    // flight ended, and every `ASK_EVERY` steps while a lane is idle).
    let mut since_ask = ASK_EVERY;
    // The per-step lane arrays, kept across steps: the flags are reset each
    // step, and an entry is used only where its flag is set this step, after
    // it was written. (The AVX2 paths load every lane of a register, but
    // keep the results of the flagged lanes only, so another lane's entry
    // left from an earlier step changes nothing.)
    let mut fed = [Fed::default(); W];
    let mut ctrl = [ControllerState::default(); W];
    let mut cmd = [Command::default(); W];
    let mut block_in = BlockIn::<W>::default();
    let mut block_out: [BlockOut; W] = [((0.0, 0.0), (0.0, 0.0)); W];
    let mut drag_in = DragIn::<W>::default();
    let mut drag_out = [[0.0; 2]; W];
    loop {
        // Fill idle lanes; a flight already at its end finishes at once.
        if since_ask >= ASK_EVERY && lanes.iter().any(Option::is_none) {
            since_ask = 0;
            'fill: for l in 0..W {
                while lanes[l].is_none() {
                    let Some(mut f) = feed.next() else {
                        break 'fill;
                    };
                    if f.state.k >= f.k_end {
                        let o = f.sim.finish(&mut f.state);
                        if !feed.done(f.tag, o, &f.state) {
                            return;
                        }
                        continue;
                    }
                    debug_assert!(dt == 0.0 || dt == f.sim.dt(), "one step for all lanes");
                    debug_assert!(
                        dt == 0.0 || scheme == f.sim.scheme(),
                        "one scheme for all lanes"
                    );
                    dt = f.sim.dt();
                    scheme = f.sim.scheme();
                    match &mut models {
                        Some((m, c)) => {
                            m.set(l, f.sim.model());
                            c.set(l, f.sim.controller());
                        }
                        None => {
                            models = Some((
                                LaneModels::splat(f.sim.model()),
                                LaneControllers::splat(f.sim.controller()),
                            ))
                        }
                    }
                    let (m, d1) = f.sim.aero_lane();
                    aero.set(l, m, d1);
                    let cur = f.sim.cursor(&f.state);
                    tr[l] = StepTrig::of(&f.state.x.q);
                    lanes[l] = Some(Active { flight: f, cur });
                }
            }
        }
        let Some((p, ctl)) = &models else { return };
        if lanes.iter().all(Option::is_none) {
            return;
        }
        since_ask = since_ask.saturating_add(1);
        // Before the plant: what each flight's controller is fed, the
        // controllers side by side, then the rest per flight.
        let mut due = [false; W];
        let mut stale = [false; W];
        for l in 0..W {
            let Some(a) = &mut lanes[l] else { continue };
            let f = &mut a.flight;
            if let Some((x, fresh)) = f.sim.sample(&f.state, &mut a.cur, &f.reference, tr[l]) {
                (fed[l], due[l], stale[l]) = (x, true, !fresh);
                ctrl[l] = f.state.ctrl;
            }
        }
        // The `sin_cos` of angles the feedback moved (perturbed worlds'
        // noise), four lanes at a time.
        if stale.iter().any(|&s| s) {
            fed_trig(&mut fed, &stale);
        }
        update_lanes(ctl, &fed, &mut ctrl, &mut cmd, &due);
        // The monitor's first checks, then the aerodynamic blocks: the
        // surfaces per flight, the formulas side by side.
        let mut live = [false; W];
        let mut block = [false; W];
        for l in 0..W {
            let Some(a) = &mut lanes[l] else { continue };
            let f = &mut a.flight;
            if due[l] {
                (f.state.ctrl, f.state.cmd) = (ctrl[l], cmd[l]);
            }
            match f.sim.check_start(&mut f.state) {
                Ok(()) => live[l] = true,
                Err(o) => {
                    let (tag, st) = (f.tag, f.state);
                    lanes[l] = None;
                    since_ask = ASK_EVERY;
                    if !feed.done(tag, o, &st) {
                        return;
                    }
                    continue;
                }
            }
            debug_assert_eq!(tr[l], StepTrig::of(&f.state.x.q));
            block[l] = f.sim.aero_due(due[l]);
            if block[l] && aero.on(l) {
                let cmd = (f.state.cmd.f3, f.state.cmd.t2);
                block_in.set(l, cmd, f.sim.rotor_sides(&f.state, tr[l]));
            }
        }
        if (0..W).any(|l| block[l] && aero.on(l)) {
            block_lanes(&aero, &block_in, &block, &mut block_out);
        }
        // Then the disturbances' forces: drag laws side by side, any other
        // force per flight.
        let mut drag = [false; W];
        for l in 0..W {
            let Some(a) = &mut lanes[l] else { continue };
            let s = &mut a.flight.state;
            if block[l] {
                if aero.on(l) {
                    let (force, tau) = block_out[l];
                    set_block(s, force, tau);
                } else {
                    a.flight.sim.aero_block(s, tr[l]);
                }
                match a.flight.sim.drag(s) {
                    Some(d) => {
                        drag_in.set(l, &d, &s.x.u);
                        drag[l] = true;
                    }
                    None => a.flight.sim.add_force(s),
                }
            }
            a.cur.x0 = s.x;
        }
        if drag.iter().any(|&d| d) {
            drag_lanes(&drag_in, &drag, &mut drag_out);
            for l in 0..W {
                if let (true, Some(a)) = (drag[l], &mut lanes[l]) {
                    let s = &mut a.flight.state;
                    [s.inp.fx, s.inp.fz] = drag_out[l];
                }
            }
        }
        // The plants, together, each flight's own state moved in place
        // (idle lanes move a spare state, or nothing when a whole register
        // is idle), the new states' sin_cos of both angles for the next step,
        // and (AVX2) the speed bounds over the steps.
        let have_vd = {
            let mut lanes = lanes.iter_mut().zip(&mut spare);
            let mut plants: [Plant<'_>; W] = std::array::from_fn(|_| match lanes.next() {
                Some((Some(a), _)) => {
                    let s = &mut a.flight.state;
                    Plant {
                        x: &mut s.x,
                        inp: &s.inp,
                    }
                }
                Some((None, x)) => Plant {
                    x,
                    inp: &spare_inputs,
                },
                None => unreachable!("W lanes"),
            });
            step_lanes(p, &mut plants, &mut tr, &mut v, &mut vd, dt, scheme, &live)
        };
        // After the plant, per flight.
        for l in 0..W {
            let Some(a) = &mut lanes[l] else { continue };
            let f = &mut a.flight;
            if !feed.wanted(f.tag) {
                lanes[l] = None;
                since_ask = ASK_EVERY;
                continue;
            }
            let ended =
                match f
                    .sim
                    .after_plant(&mut f.state, &mut a.cur, v[l], have_vd.then_some(vd[l]))
                {
                    Some(o) => Some(o),
                    None if f.state.k >= f.k_end => Some(f.sim.finish(&mut f.state)),
                    None => None,
                };
            if let Some(o) = ended {
                let (tag, st) = (f.tag, f.state);
                lanes[l] = None;
                since_ask = ASK_EVERY;
                if !feed.done(tag, o, &st) {
                    return;
                }
            }
        }
    }
}
