//! An ensemble of closed loops flying one reference: the nominal world with
//! aerodynamics and M perturbed worlds (MP-ARM-RADA's edge check).

use super::{mix64, Drawn, Perturbation, PerturbedTau, PerturbedWorld};
use crate::aero::map::TauMap;
use crate::scene::Scene;
use crate::sim::{fly_lanes, Either, LaneFeed, LaneFlight, Outcome, SimState, Simulator};
use crate::trajectory::ReferenceSource;
use crate::world::World;
use std::sync::atomic::{AtomicUsize, Ordering};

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

/// A member's closed loop: the nominal world, or a perturbed one.
pub(crate) type MemberSim<'s, 'a> =
    Either<&'s Simulator<'a, TauMap>, &'s Simulator<'a, PerturbedTau<'a>, Drawn<'a>>>;

/// Lanes the perturbed members are flown in (`sim::fly_lanes`): the default
/// ensemble of 8 fills them once.
pub(crate) const LANES: usize = 8;

/// The nominal world with aerodynamics and M perturbed worlds. A state of the
/// ensemble is one [`SimState`] per member, the nominal first.
#[derive(Debug)]
pub struct Ensemble<'a> {
    nominal: Simulator<'a, TauMap>,
    worlds: &'a [PerturbedWorld<'a>],
    /// The perturbed members, their noise and wind kept as drawn ([`Drawn`]).
    members: Vec<Simulator<'a, PerturbedTau<'a>, Drawn<'a>>>,
    /// The perturbed member that last failed a flight of [`Ensemble::check`]
    /// in the lanes: the one it flies alone first. Only a hint: it orders
    /// the flights, never changes a verdict or a state.
    suspect: AtomicUsize,
}

impl Clone for Ensemble<'_> {
    fn clone(&self) -> Self {
        Self {
            nominal: self.nominal.clone(),
            worlds: self.worlds,
            members: self.members.clone(),
            suspect: AtomicUsize::new(self.suspect.load(Ordering::Relaxed)),
        }
    }
}

impl<'a> Ensemble<'a> {
    /// The ensemble of `nominal` and `worlds`; the perturbed members are
    /// checked against `members_scene` (the scene with the margin the
    /// members must keep, see `ensemble.buffer`).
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
                let drawn = Drawn::new(&w.perturbation, s.ctrl_every(), s.cfg.dt);
                s.with_disturbance(drawn)
            })
            .collect();
        Self {
            nominal,
            worlds,
            members,
            suspect: AtomicUsize::new(0),
        }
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
        std::iter::once(world.start_state())
            .chain(self.worlds.iter().map(|w| w.hover_state(&world.start)))
            .collect()
    }

    /// Flies every member from `states` to step `k_end`: the nominal member
    /// first, over the whole span (most rejections end there), then the
    /// perturbed members side by side in eight lanes (`sim::fly_lanes`),
    /// so the first crash anywhere stops them all. True when every member
    /// stayed clear; `states` then hold the members' states at `k_end` (each
    /// equal to its member's flight made whole, bit for bit).
    pub fn fly<R: ReferenceSource>(&self, states: &mut [SimState], r: &R, k_end: u64) -> bool {
        self.fly_solo(states, r, k_end, 0)
    }

    /// [`Ensemble::fly`] with the first `solo` perturbed members flown alone,
    /// one after another, each to its first violation, before the rest go
    /// into the lanes: same result and states as [`Ensemble::fly`] for any
    /// `solo`. Many rejections come at one member, and a crash alone stops
    /// only one flight, while an accepted edge has every member flown to the
    /// end, which the lanes do faster: MP-ARM-RADA's [`Ensemble::check`]
    /// flies one member alone (see `plan::edge`).
    pub fn fly_solo<R: ReferenceSource>(
        &self,
        states: &mut [SimState],
        r: &R,
        k_end: u64,
        solo: usize,
    ) -> bool {
        self.fly_split(states, r, k_end, 0..solo).is_ok()
    }

    /// MP-ARM-RADA's edge check: [`Ensemble::fly`]'s verdict, and on success
    /// its states, bit for bit. The nominal member flies first, then alone
    /// the perturbed member that last failed one of these checks in the
    /// lanes (a member that breaks one edge tends to break its neighbours:
    /// a rejection then costs one perturbed flight to its violation instead
    /// of a lane group's), then the rest side by side in the lanes. Which
    /// member flies alone depends on the order threads ran earlier checks;
    /// the verdict and the states do not (each member's flight is its own,
    /// and all must stay clear).
    pub fn check<R: ReferenceSource>(&self, states: &mut [SimState], r: &R, k_end: u64) -> bool {
        let first = self.suspect();
        match self.fly_split(states, r, k_end, first..first + 1) {
            Ok(()) => true,
            Err(failed) => {
                if let Some(i) = failed {
                    self.set_suspect(i);
                }
                false
            }
        }
    }

    /// The perturbed member flown alone first (index among the perturbed).
    pub(crate) fn suspect(&self) -> usize {
        self.suspect
            .load(Ordering::Relaxed)
            .min(self.members.len().saturating_sub(1))
    }

    /// Sets the perturbed member flown alone first: one that just failed
    /// beside others (also the tests of the order-independence).
    pub(crate) fn set_suspect(&self, i: usize) {
        self.suspect.store(i, Ordering::Relaxed);
    }

    /// Member `i`'s closed loop (0: the nominal world), for lanes that fly
    /// several edges' members together (`plan::batch`).
    pub(crate) fn member_sim(&self, i: usize) -> MemberSim<'_, 'a> {
        match i {
            0 => Either::Left(&self.nominal),
            _ => Either::Right(&self.members[i - 1]),
        }
    }

    /// The nominal member over the whole span (most rejections end there),
    /// then the perturbed members `alone` (clipped to the ensemble) one
    /// after another, each to its first violation, then the rest side by
    /// side in [`LANES`] lanes, where the first violation stops them all.
    /// `Err` on any violation, with the member whose violation stopped the
    /// lanes (`None` when the nominal member or one flown alone failed).
    fn fly_split<R: ReferenceSource>(
        &self,
        states: &mut [SimState],
        r: &R,
        k_end: u64,
        alone: std::ops::Range<usize>,
    ) -> Result<(), Option<usize>> {
        debug_assert_eq!(states.len(), self.len());
        let m = self.members.len();
        let alone = alone.start.min(m)..alone.end.min(m);
        if !self
            .nominal
            .run(&mut states[0], r, k_end, None, None)
            .is_completed()
        {
            return Err(None);
        }
        let members = &mut states[1..];
        if !alone.clone().all(|i| {
            self.members[i]
                .run(&mut members[i], r, k_end, None, None)
                .is_completed()
        }) {
            return Err(None);
        }
        let mut feed = Members {
            sims: &self.members,
            states: members,
            next: 0,
            alone,
            reference: r,
            k_end,
            failed: None,
        };
        fly_lanes::<LANES, _, _, _>(&mut feed);
        feed.failed.map_or(Ok(()), |i| Err(Some(i)))
    }

    /// Flies several ensemble states at once, ensemble `e` from `states[e]`
    /// along `references[e]` to step `k_ends[e]`: all members of all of them
    /// side by side in eight lanes (the nominal members beside the
    /// perturbed ones, as the planner's batches fly them, `plan::batch`);
    /// an ensemble's first failing member drops its other flights. Returns
    /// each ensemble's verdict; the states of an ensemble that stayed clear
    /// are [`Ensemble::fly`]'s, bit for bit.
    pub fn fly_many<R: ReferenceSource>(
        &self,
        states: &mut [Box<[SimState]>],
        references: &[R],
        k_ends: &[u64],
    ) -> Vec<bool> {
        assert!(
            states.len() == references.len() && states.len() == k_ends.len(),
            "one reference and one last step per ensemble state"
        );
        assert!(
            states.iter().all(|s| s.len() == self.len()) && self.len() <= 0xffff,
            "a state per member"
        );
        let mut feed = Many {
            ens: self,
            failed: vec![false; states.len()],
            states,
            references,
            k_ends,
            next: 0,
        };
        fly_lanes::<LANES, _, _, _>(&mut feed);
        feed.failed.iter().map(|f| !f).collect()
    }

    /// The same flights one member after another, each to its first
    /// violation (`fly_solo` with every member alone); same result as
    /// [`Ensemble::fly`].
    pub fn fly_sequential<R: ReferenceSource>(
        &self,
        states: &mut [SimState],
        r: &R,
        k_end: u64,
    ) -> bool {
        self.fly_solo(states, r, k_end, usize::MAX)
    }
}

/// Every member of several ensemble flights as one lane feed.
struct Many<'e, 'a, 's, R> {
    ens: &'e Ensemble<'a>,
    states: &'s mut [Box<[SimState]>],
    references: &'e [R],
    k_ends: &'s [u64],
    /// Next flight to start: ensemble `next / n`, member `next % n` (its
    /// tag: `ensemble << 16 | member`).
    next: usize,
    failed: Vec<bool>,
}

impl<'e, 'a, R: ReferenceSource> LaneFeed<MemberSim<'e, 'a>, &'e R> for Many<'e, 'a, '_, R> {
    fn next(&mut self) -> Option<LaneFlight<MemberSim<'e, 'a>, &'e R>> {
        let n = self.ens.len();
        loop {
            let (e, m) = (self.next / n, self.next % n);
            let state = *self.states.get(e)?.get(m)?;
            self.next += 1;
            if self.failed[e] {
                continue;
            }
            return Some(LaneFlight {
                sim: self.ens.member_sim(m),
                state,
                reference: &self.references[e],
                k_end: self.k_ends[e],
                tag: e << 16 | m,
            });
        }
    }

    fn done(&mut self, tag: usize, outcome: Outcome, state: &SimState) -> bool {
        let (e, m) = (tag >> 16, tag & 0xffff);
        self.states[e][m] = *state;
        if !outcome.is_completed() {
            self.failed[e] = true;
        }
        true
    }

    /// Asked every step of every lane: the tag holds the ensemble in its
    /// high bits (a shift, where a division by the members would cost).
    #[inline(always)]
    fn wanted(&self, tag: usize) -> bool {
        !self.failed[tag >> 16]
    }
}

/// The perturbed members as a lane feed: each starts from its state, and the
/// first that fails stops them all.
struct Members<'s, 'm, T: crate::aero::TauField, D: crate::sim::Disturbance, R> {
    sims: &'s [Simulator<'s, T, D>],
    states: &'m mut [SimState],
    next: usize,
    /// Members not to fly (flown alone before).
    alone: std::ops::Range<usize>,
    reference: &'s R,
    k_end: u64,
    /// The member whose violation stopped the lanes.
    failed: Option<usize>,
}

impl<'s, T, D, R> LaneFeed<&'s Simulator<'s, T, D>, &'s R> for Members<'s, '_, T, D, R>
where
    T: crate::aero::TauField,
    D: crate::sim::Disturbance,
    R: ReferenceSource,
{
    fn next(&mut self) -> Option<LaneFlight<&'s Simulator<'s, T, D>, &'s R>> {
        if self.alone.contains(&self.next) {
            self.next = self.alone.end;
        }
        let i = self.next;
        let sim = self.sims.get(i)?;
        self.next += 1;
        Some(LaneFlight {
            sim,
            state: self.states[i],
            reference: self.reference,
            k_end: self.k_end,
            tag: i,
        })
    }

    fn done(&mut self, tag: usize, outcome: Outcome, state: &SimState) -> bool {
        self.states[tag] = *state;
        if !outcome.is_completed() {
            self.failed = Some(tag);
        }
        self.failed.is_none()
    }
}
