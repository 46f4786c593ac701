//! Many closed-loop flights stepped side by side, in `W` lanes.
//!
//! One flight's RK4 step is a chain of dependent operations: the processor
//! waits on each result's latency. Independent flights (the members of an
//! ensemble, the candidate edges of a planner batch) have independent
//! chains, so [`fly_lanes`] steps `W` of them together: the controller,
//! collision monitor and aerodynamic block stay per flight (they run one step
//! in five, or when a clearance budget runs out), and the plants move in one
//! structure-of-arrays RK4 step (`dynamics::rk4_lanes`). Each flight ends
//! exactly as [`Simulator::run`] would end it, bit for bit: the same code
//! before and after the plant, and a plant step with the same operations in
//! the same order. A lane whose flight ends takes the next one from the feed.

use super::{Cursor, Outcome, SimState, Simulator};
use crate::aero::TauField;
use crate::dynamics::{rk4_lanes, Inputs, LaneModels, State};
use crate::sim::Disturbance;
use crate::trajectory::ReferenceSource;

/// One flight for a lane: from `state`, following `reference`, to step `k_end`.
#[derive(Debug)]
pub struct LaneFlight<'s, T: TauField, D: Disturbance, R> {
    /// The closed loop it flies in (each flight may have its own world).
    pub sim: &'s Simulator<'s, T, D>,
    /// Where it starts.
    pub state: SimState,
    /// What it follows.
    pub reference: R,
    /// Step it stops at.
    pub k_end: u64,
    /// The caller's name for it, handed back with its end.
    pub tag: usize,
}

impl<T: TauField, D: Disturbance, R: Clone> Clone for LaneFlight<'_, T, D, R> {
    fn clone(&self) -> Self {
        Self {
            sim: self.sim,
            state: self.state,
            reference: self.reference.clone(),
            k_end: self.k_end,
            tag: self.tag,
        }
    }
}

/// Where [`fly_lanes`] gets its flights and where it reports their ends.
pub trait LaneFeed<'s, T: TauField, D: Disturbance, R> {
    /// The next flight to start, or `None` when there is none now (the
    /// lanes stop when every lane is idle and this gives `None`).
    fn next(&mut self) -> Option<LaneFlight<'s, T, D, R>>;
    /// Flight `tag` ended with `outcome` at `state` (for a completed flight,
    /// its state at `k_end`). Returning `false` stops every lane at once.
    fn done(&mut self, tag: usize, outcome: Outcome, state: &SimState) -> bool;
}

struct Active<'s, T: TauField, D: Disturbance, R> {
    flight: LaneFlight<'s, T, D, R>,
    cur: Cursor,
}

/// Flies every flight `feed` gives, `W` at a time (see the module doc).
/// Allocation-free.
#[allow(clippy::needless_range_loop)] // lane `l` indexes several arrays
pub fn fly_lanes<'s, const W: usize, T, D, R, F>(feed: &mut F)
where
    T: TauField + 's,
    D: Disturbance + 's,
    R: ReferenceSource,
    F: LaneFeed<'s, T, D, R>,
{
    let mut lanes: [Option<Active<'s, T, D, R>>; W] = std::array::from_fn(|_| None);
    let mut models: Option<LaneModels<W>> = None;
    let mut x = [State::default(); W];
    let mut inp = [Inputs::default(); W];
    let mut t5 = [(0.0, 1.0); W];
    let mut dt = 0.0;
    loop {
        // Fill idle lanes; a flight already at its end finishes at once.
        for l in 0..W {
            while lanes[l].is_none() {
                let Some(mut f) = feed.next() else { break };
                if f.state.k >= f.k_end {
                    let o = f.sim.finish(&mut f.state, None);
                    if !feed.done(f.tag, o, &f.state) {
                        return;
                    }
                    continue;
                }
                debug_assert!(dt == 0.0 || dt == f.sim.cfg.dt, "one step for all lanes");
                dt = f.sim.cfg.dt;
                match &mut models {
                    Some(m) => m.set(l, f.sim.model),
                    None => models = Some(LaneModels::splat(f.sim.model)),
                }
                let cur = f.sim.cursor(&f.state);
                t5[l] = crate::trig::sin_cos(f.state.x.q[2]);
                lanes[l] = Some(Active { flight: f, cur });
            }
        }
        let Some(p) = &models else { return };
        if lanes.iter().all(Option::is_none) {
            return;
        }
        // Before the plant, per flight.
        for l in 0..W {
            let Some(a) = &mut lanes[l] else { continue };
            let f = &mut a.flight;
            match f
                .sim
                .before_plant(&mut f.state, &mut a.cur, &f.reference, None, None, t5[l])
            {
                Ok(_) => {
                    x[l] = f.state.x;
                    inp[l] = f.state.inp;
                }
                Err(o) => {
                    let (tag, st) = (f.tag, f.state);
                    lanes[l] = None;
                    if !feed.done(tag, o, &st) {
                        return;
                    }
                }
            }
        }
        // The plants, together (idle lanes move whatever they last held),
        // and the new states' sin_cos(q5) for the next step.
        rk4_lanes(p, &mut x, &inp, &mut t5, dt);
        // After the plant, per flight.
        for l in 0..W {
            let Some(a) = &mut lanes[l] else { continue };
            let f = &mut a.flight;
            f.state.x = x[l];
            let ended = match f.sim.after_plant(&mut f.state, &mut a.cur) {
                Some(o) => Some(o),
                None if f.state.k >= f.k_end => Some(f.sim.finish(&mut f.state, None)),
                None => None,
            };
            if let Some(o) = ended {
                let (tag, st) = (f.tag, f.state);
                lanes[l] = None;
                if !feed.done(tag, o, &st) {
                    return;
                }
            }
        }
    }
}
