//! An ensemble of closed loops flying one reference: the nominal world with
//! aerodynamics and M perturbed worlds (MP-ARM-RADA's edge check).

use super::{mix64, Perturbation, PerturbedTau, PerturbedWorld};
use crate::aero::map::TauMap;
use crate::scene::Scene;
use crate::sim::{SimState, Simulator};
use crate::trajectory::ReferenceSource;
use crate::world::World;

/// The perturbed worlds of an MP-ARM-RADA plan with seed `seed`: drawn from
/// the world's `[uncertainty]` on a stream of their own (disjoint from the
/// worlds `risk` flies a plan in with the same seed, which stay a test set).
pub fn ensemble_worlds(
    world: &World,
    seed: u64,
    m: usize,
    corners: usize,
) -> Vec<PerturbedWorld<'_>> {
    let stream = mix64(seed ^ 0x5241_4441_454e_5345); // "RADAENSE"
    let (u, v) = (&world.uncertainty, &world.model.params);
    let corners = corners.min(m);
    (0..m)
        .map(|i| {
            let p = if i < corners {
                Perturbation::corner(u, v, stream, i as u64, i, corners)
            } else {
                Perturbation::sample(u, v, stream, i as u64)
            };
            PerturbedWorld::new(world, p)
        })
        .collect()
}

/// Steps the perturbed members fly between two looks at each other: a crash
/// anywhere stops them all within this many steps.
pub const LOCKSTEP: u64 = 100;

/// The nominal world with aerodynamics and M perturbed worlds. A state of the
/// ensemble is one [`SimState`] per member, the nominal first.
#[derive(Clone, Debug)]
pub struct Ensemble<'a> {
    nominal: Simulator<'a, TauMap>,
    members: Vec<Simulator<'a, PerturbedTau<'a>, &'a Perturbation>>,
}

impl<'a> Ensemble<'a> {
    /// The ensemble of `nominal` and `worlds`; the perturbed members are
    /// checked against `members_scene` (the scene with the margin the
    /// members must keep, see `planner.ensemble_buffer`).
    pub fn new(
        nominal: Simulator<'a, TauMap>,
        worlds: &'a [PerturbedWorld<'a>],
        members_scene: &'a Scene,
    ) -> Self {
        let members = worlds
            .iter()
            .map(|w| {
                let mut s = w.simulator();
                s.scene = members_scene;
                // Only the margin matters for validation.
                s.min_clearance_resolution = None;
                s
            })
            .collect();
        Self { nominal, members }
    }

    /// Members, the nominal one included.
    pub fn len(&self) -> usize {
        1 + self.members.len()
    }

    /// Never empty (the nominal member).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Integration step \[s\].
    pub fn dt(&self) -> f64 {
        self.nominal.cfg.dt
    }

    /// Every member hovering at the world's start (each in its plant's own hover).
    pub fn root(&self, world: &World) -> Box<[SimState]> {
        let st = &world.start;
        std::iter::once(world.start_state())
            .chain(self.members.iter().map(|m| {
                let mut s = SimState::hover(m.controller, st.q1, st.q3, st.q7);
                s.ctrl = super::hover_integrators(m.controller, &world.model, m.model, &s.x.q);
                s
            }))
            .collect()
    }

    /// Flies every member from `states` to step `k_end`: the nominal member
    /// first, over the whole span (most rejections end there), then the
    /// perturbed members in lockstep, [`LOCKSTEP`] steps at a time, so the
    /// first crash anywhere stops them all. True when every member stayed
    /// clear; `states` then hold the members' states at `k_end` (each equal
    /// to its member's flight made whole, bit for bit).
    pub fn fly<R: ReferenceSource>(&self, states: &mut [SimState], r: &R, k_end: u64) -> bool {
        debug_assert_eq!(states.len(), self.len());
        let k0 = states[0].k;
        if !self
            .nominal
            .run(&mut states[0], r, k_end, None, None)
            .is_completed()
        {
            return false;
        }
        let mut k = k0;
        while k < k_end {
            let next = (k + LOCKSTEP).min(k_end);
            for (sim, s) in self.members.iter().zip(states[1..].iter_mut()) {
                if !sim.run(s, r, next, None, None).is_completed() {
                    return false;
                }
            }
            k = next;
        }
        true
    }

    /// The same flights one member after another, each to its first
    /// violation; same result as [`Ensemble::fly`]. MP-ARM-RADA's edge check
    /// uses this one: `plan bridge.toml --planner rada` plans in 6.8 s with it
    /// against 8.0 s in lockstep (same plan; measured before
    /// `planner.ensemble_buffer`), and `benches/sim.rs`
    /// (`ensemble_1s`) measures it faster on a clean flight too.
    pub fn fly_sequential<R: ReferenceSource>(
        &self,
        states: &mut [SimState],
        r: &R,
        k_end: u64,
    ) -> bool {
        if !self
            .nominal
            .run(&mut states[0], r, k_end, None, None)
            .is_completed()
        {
            return false;
        }
        self.members
            .iter()
            .zip(states[1..].iter_mut())
            .all(|(sim, s)| sim.run(s, r, k_end, None, None).is_completed())
    }
}
