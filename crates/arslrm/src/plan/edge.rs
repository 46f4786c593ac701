//! Edge validators: how the planner decides an edge is safe (OMPL's motion
//! validator). Each implements the public [`MotionValidator`] and the crate's
//! batch path ([`EdgeValidator`]); four strengths (the paper's three and one beyond it):
//!
//! * [`Geometric`] — MP-ARM: the level footprint (pitch 0) at every
//!   configuration along the edge, certified from a finite set of poses by
//!   their clearance budgets.
//! * [`ClosedLoop`] with [`NoAero`](crate::aero::NoAero) — MP-ARM-DA: the
//!   controlled system is simulated along the edge (Fig. 12).
//! * [`ClosedLoop`] with the scene's τ-map — MP-ARM-ADA: the same simulation
//!   with the aerodynamic block in the loop (Fig. 13).
//! * [`Ensemble`](crate::uncertainty::Ensemble) — MP-ARM-RADA (beyond the paper): the MP-ARM-ADA flight
//!   plus the same edge flown in M perturbed worlds; valid only if all stay
//!   clear. One edge at a time ([`Ensemble::check`](crate::uncertainty::Ensemble::check),
//!   the shortcuts): the nominal member first, then alone the perturbed
//!   member that last failed (both stop at their first violation: most
//!   rejections end there), then the other M - 1 side by side in AVX2 lanes.
//!
//! ADD and the rewires check a whole batch at once ([`EdgeValidator::add_batch`]):
//! the closed-loop validators fly the flights of different samples side by
//! side in lanes (`plan::batch`; MP-ARM-RADA in the same member order),
//! with the same parents, states and hovers as one check after another.
//! A strength of one's own is a public [`MotionValidator`](super::MotionValidator),
//! checked through the plain batch path (`ext::Motion`).
//!
//! Closed-loop validation is **root to candidate**: each node keeps the full
//! simulator state at its arrival, and an edge is flown from its parent's
//! state, so the flight of a candidate is the flight of its whole path from
//! the root — without re-simulating that path.

use super::batch::{add_batch_in_lanes, add_batch_plain, BatchJob, BatchResult, LaneChecks};
use super::ext::MotionValidator;
use crate::aero::TauField;
use crate::geometry::Footprint;
use crate::math;
use crate::params::VehicleParams;
use crate::scene::Scene;
use crate::sim::{SimState, Simulator};
use crate::trajectory::{ReferenceSource, Segment, SegmentRef, SmoothReference};
use crate::uncertainty::{Ensemble, MemberSim};
use std::sync::atomic::AtomicU64;
use std::time::Instant;

/// The search's edge validator: a [`MotionValidator`] (what a node keeps,
/// the edge, hover and smooth-piece checks) with the crate's batch path.
pub(crate) trait EdgeValidator: MotionValidator {
    /// True when checking an edge costs far more than pricing it (a
    /// closed-loop flight against a 32-node quadrature): ADD then prices a
    /// sample's every candidate up front, so that idle threads can check
    /// later ones speculatively. Otherwise candidates are priced lazily.
    const PRICE_ALL: bool;
    /// ADD's checks of a batch (used when [`EdgeValidator::PRICE_ALL`]):
    /// per sample, the first valid candidate in order and, in the goal
    /// region, its hover (see [`BatchResult`]). Closed-loop validators fly
    /// the samples' flights side by side in lanes (`plan::batch`).
    fn add_batch(
        &self,
        jobs: &[BatchJob<'_, Self::Data>],
        hold_steps: u64,
        t0: Instant,
        validations: &AtomicU64,
    ) -> Vec<BatchResult<Self::Data>>
    where
        Self: Sized,
    {
        add_batch_plain(self, jobs, hold_steps, t0, validations)
    }
}

/// The level footprint (pitch 0) at `q = (x, z, q7)` keeps the margin and
/// the limits: MP-ARM's state check, used along its edges, on every steered
/// sample of the tree and by [`geometric_state_valid`](super::geometric_state_valid).
pub(crate) fn level_pose_valid(params: &VehicleParams, scene: &Scene, q: &[f64; 3]) -> bool {
    !scene.is_collision(&Footprint::new(params, &[q[0], q[1], 0.0, q[2]]))
}

/// Room \[m\] a clearance budget keeps for rounding: far above the rounding
/// of the poses and the distances (~1e-15 m), far below any distance that
/// matters.
const SKIP_SLACK: f64 = 1e-9;

/// A pose whose clearance budget is below `planner.resolution` times this
/// (and below [`GRAZE_MIN`]) refuses an edge: no finite number of checks
/// certifies a path that touches the margin, and this bounds the checks of
/// one edge by `travel / max(resolution · GRAZE, GRAZE_MIN) + 1`.
const GRAZE: f64 = 1e-3;

/// The smallest graze floor \[m\] (1 µm), whatever `planner.resolution`.
const GRAZE_MIN: f64 = 1e-6;

/// MP-ARM: the level footprint along an edge, certified pose to pose.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Geometric<'a> {
    /// Vehicle geometry.
    pub(crate) params: &'a VehicleParams,
    /// Scene to check against.
    pub(crate) scene: &'a Scene,
    /// `planner.resolution` \[m\]: a budget below `resolution · GRAZE`
    /// refuses the edge.
    pub(crate) resolution: f64,
}

/// Walks a polyline of level poses `(x, z, q7)` and certifies every pose on
/// it, not only its vertices. Between two poses no footprint point moves
/// more than the footprint travel `|Δ(x, z)| + l_b |Δq7|` (the box
/// translates, a point of the arm at radius `r ≤ l_b` also turns by
/// `Δq7`), and the clearance and the limit slack are 1-Lipschitz in that
/// displacement. So a checked pose with budget `b` (clearance above the
/// margin, or limit slack, whichever is less) clears the next `b` of travel,
/// and the next check is where that runs out.
struct Certifier<'a> {
    v: &'a Geometric<'a>,
    /// Travel still certified beyond the last point reached \[m\].
    left: f64,
    /// Smallest budget a checked pose may have \[m\].
    floor: f64,
}

impl<'a> Certifier<'a> {
    /// Starts at pose `q`, checked; `None` when it is not clear.
    fn start(v: &'a Geometric<'a>, q: &[f64; 3]) -> Option<Self> {
        let mut c = Self {
            v,
            left: 0.0,
            floor: (v.resolution * GRAZE).max(GRAZE_MIN),
        };
        c.left = c.budget(q)?;
        Some(c)
    }

    /// The budget at `q` less [`SKIP_SLACK`]; `None` when it is below the
    /// floor (a violation, or a graze no check can certify past).
    #[inline]
    fn budget(&self, q: &[f64; 3]) -> Option<f64> {
        let chk = self
            .v
            .scene
            .check(&Footprint::new(self.v.params, &[q[0], q[1], 0.0, q[2]]));
        let margin = self.v.scene.safety_margin;
        let b = (chk.clearance.distance - margin).min(chk.limit_slack) - SKIP_SLACK;
        (b >= self.floor).then_some(b)
    }

    /// Certifies the straight piece from `a` (already reached) to `b`.
    fn advance(&mut self, a: &[f64; 3], b: &[f64; 3]) -> Option<()> {
        let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let travel = math::hypot(d[0], d[1]) + d[2].abs() * self.v.params.l_b;
        let mut done = 0.0;
        while travel - done > self.left {
            done += self.left;
            let s = done / travel;
            let q = [a[0] + s * d[0], a[1] + s * d[1], a[2] + s * d[2]];
            self.left = self.budget(&q)?;
        }
        self.left -= travel - done;
        Some(())
    }
}

impl EdgeValidator for Geometric<'_> {
    const PRICE_ALL: bool = false;
}

impl MotionValidator for Geometric<'_> {
    type Data = ();
    const PATH_DEPENDENT: bool = false;

    /// Every pose of the straight edge keeps the margin and the limits,
    /// certified by [`Certifier`] (the end pose is checked too: it is a node).
    fn check_edge(&self, _parent: &(), seg: &Segment) -> Option<()> {
        let d = &seg.delta;
        let end = [seg.from[0] + d[0], seg.from[1] + d[1], seg.from[2] + d[2]];
        let mut c = Certifier::start(self, &seg.from)?;
        c.advance(&seg.from, &end)?;
        c.budget(&end).map(|_| ())
    }

    fn check_hold(&self, _at: &(), _seg: &Segment, _steps: u64) -> Option<()> {
        // A static pose already checked as the edge's end.
        Some(())
    }

    /// Every pose of the reference's polyline through its poses at the
    /// integration steps `k0 ..= k1` (steps of a smooth reference are ~1 mm
    /// apart, and the flight is flown at them), certified by [`Certifier`].
    fn check_span(&self, _: &(), r: &SmoothReference, k0: u64, k1: u64) -> Option<()> {
        // Positions as the reference gives them (its piece, evaluated here
        // without the search for it at every step).
        let piece = r.piece_of(k0, k1);
        let at = |k: u64| match &piece {
            Some((p, a, n)) => p.position((k - a) as f64 / *n as f64),
            None => r.at(k).q,
        };
        let mut prev = at(k0);
        let mut c = Certifier::start(self, &prev)?;
        for k in k0 + 1..=k1 {
            let q = at(k);
            c.advance(&prev, &q)?;
            prev = q;
        }
        Some(())
    }
}

/// MP-ARM-DA / MP-ARM-ADA: closed-loop simulation of the edge from the
/// parent's simulator state; `T` is the τ field of the simulated world.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ClosedLoop<'a, T: TauField> {
    /// The simulator (model, controller, scene, τ field).
    pub(crate) sim: Simulator<'a, T>,
}

impl<T: TauField> MotionValidator for ClosedLoop<'_, T> {
    type Data = SimState;
    const PATH_DEPENDENT: bool = true;

    fn check_edge(&self, parent: &SimState, seg: &Segment) -> Option<SimState> {
        debug_assert_eq!(parent.k, seg.k0, "an edge starts where its parent arrived");
        let mut s = *parent;
        let r = SegmentRef {
            seg: *seg,
            dt: self.sim.cfg.dt,
        };
        self.sim
            .run(&mut s, &r, seg.k_end(), None, None)
            .is_completed()
            .then_some(s)
    }

    fn check_hold(&self, at: &SimState, seg: &Segment, steps: u64) -> Option<SimState> {
        let mut s = *at;
        let r = SegmentRef {
            seg: *seg,
            dt: self.sim.cfg.dt,
        };
        self.sim
            .run(&mut s, &r, at.k + steps, None, None)
            .is_completed()
            .then_some(s)
    }

    fn check_span(
        &self,
        from: &SimState,
        r: &SmoothReference,
        k0: u64,
        k1: u64,
    ) -> Option<SimState> {
        debug_assert_eq!(from.k, k0, "a span starts where the flight is");
        let mut s = *from;
        self.sim
            .run(&mut s, r, k1, None, None)
            .is_completed()
            .then_some(s)
    }

    fn flown_state(data: &SimState) -> Option<SimState> {
        Some(*data)
    }
}

impl<T: TauField> EdgeValidator for ClosedLoop<'_, T> {
    const PRICE_ALL: bool = true;

    fn add_batch(
        &self,
        jobs: &[BatchJob<'_, SimState>],
        hold_steps: u64,
        t0: Instant,
        validations: &AtomicU64,
    ) -> Vec<BatchResult<SimState>> {
        add_batch_in_lanes(self, jobs, hold_steps, t0, validations)
    }
}

impl<'a, T: TauField> LaneChecks for ClosedLoop<'a, T> {
    type Sim<'s>
        = &'s Simulator<'a, T>
    where
        Self: 's;
    fn members(&self) -> usize {
        1
    }
    fn sim(&self, _i: usize) -> Self::Sim<'_> {
        &self.sim
    }
    fn step(&self) -> f64 {
        self.sim.cfg.dt
    }
    fn member_state(data: &SimState, _i: usize) -> SimState {
        *data
    }
    fn data_of(states: &[SimState]) -> SimState {
        states[0]
    }
    fn stages(&self) -> (Vec<usize>, Vec<usize>) {
        (vec![0], vec![1])
    }
}

impl MotionValidator for Ensemble<'_> {
    type Data = Box<[SimState]>;
    const PATH_DEPENDENT: bool = true;

    fn check_edge(&self, parent: &Self::Data, seg: &Segment) -> Option<Self::Data> {
        debug_assert_eq!(
            parent[0].k, seg.k0,
            "an edge starts where its parent arrived"
        );
        let r = SegmentRef {
            seg: *seg,
            dt: self.dt(),
        };
        let mut out: Box<[SimState]> = parent.clone();
        self.check(&mut out, &r, seg.k_end()).then_some(out)
    }

    fn check_hold(&self, at: &Self::Data, seg: &Segment, steps: u64) -> Option<Self::Data> {
        let r = SegmentRef {
            seg: *seg,
            dt: self.dt(),
        };
        let mut out: Box<[SimState]> = at.clone();
        self.check(&mut out, &r, at[0].k + steps).then_some(out)
    }

    fn check_span(
        &self,
        from: &Self::Data,
        r: &SmoothReference,
        k0: u64,
        k1: u64,
    ) -> Option<Self::Data> {
        debug_assert_eq!(from[0].k, k0, "a span starts where the flights are");
        let mut out: Box<[SimState]> = from.clone();
        self.check(&mut out, r, k1).then_some(out)
    }

    /// The nominal member's state: what the execution flies.
    fn flown_state(data: &Self::Data) -> Option<SimState> {
        Some(data[0])
    }
}

impl EdgeValidator for Ensemble<'_> {
    const PRICE_ALL: bool = true;

    fn add_batch(
        &self,
        jobs: &[BatchJob<'_, Self::Data>],
        hold_steps: u64,
        t0: Instant,
        validations: &AtomicU64,
    ) -> Vec<BatchResult<Self::Data>> {
        add_batch_in_lanes(self, jobs, hold_steps, t0, validations)
    }
}

/// [`Ensemble::check`]'s order across samples: the nominal member, then
/// the perturbed member that last failed, then the rest.
impl<'a> LaneChecks for Ensemble<'a> {
    type Sim<'s>
        = MemberSim<'s, 'a>
    where
        Self: 's;
    fn members(&self) -> usize {
        self.len()
    }
    fn sim(&self, i: usize) -> Self::Sim<'_> {
        self.member_sim(i)
    }
    fn step(&self) -> f64 {
        self.dt()
    }
    fn member_state(data: &Box<[SimState]>, i: usize) -> SimState {
        data[i]
    }
    fn data_of(states: &[SimState]) -> Box<[SimState]> {
        states.into()
    }
    fn stages(&self) -> (Vec<usize>, Vec<usize>) {
        let n = self.len();
        if n == 1 {
            return (vec![0], vec![1]);
        }
        let first = 1 + self.suspect();
        let order = std::iter::once(0)
            .chain(std::iter::once(first))
            .chain((1..n).filter(|&i| i != first))
            .collect();
        (order, if n == 2 { vec![1, 2] } else { vec![1, 2, n] })
    }
    fn failed(&self, i: usize) {
        if i > 0 {
            self.set_suspect(i - 1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::rrt_star::Rng;
    use crate::scenario::Scenario;
    use std::f64::consts::PI;

    /// The certified check against a fine sampling (1 mm of footprint
    /// travel, a twentieth of `resolution`): a valid edge has no fine pose
    /// out of the margin or the limits, and an edge whose fine poses all keep
    /// a budget above the graze floor plus the sampling's own uncertainty is
    /// valid. On edges in the open, grazing and through the bridge's deck
    /// and pillar, and beyond its limits.
    #[test]
    fn geometric_edges_are_certified_between_their_poses() {
        let scn = Scenario::load(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/bridge.toml"
        ))
        .unwrap();
        let v = Geometric {
            params: &scn.vehicle,
            scene: &scn.scene,
            resolution: 0.02,
        };
        let fine = 1e-3;
        // The smallest budget over fine poses of the edge.
        let fine_budget = |seg: &Segment| {
            let d = &seg.delta;
            let travel = d[0].hypot(d[1]) + d[2].abs() * v.params.l_b;
            let n = ((travel / fine).ceil() as usize).max(1);
            (0..=n)
                .map(|i| {
                    let s = i as f64 / n as f64;
                    let q = [
                        seg.from[0] + s * d[0],
                        seg.from[1] + s * d[1],
                        0.0,
                        seg.from[2] + s * d[2],
                    ];
                    let chk = v.scene.check(&Footprint::new(v.params, &q));
                    (chk.clearance.distance - v.scene.safety_margin).min(chk.limit_slack)
                })
                .fold(f64::INFINITY, f64::min)
        };
        let mut rng = Rng(<rand_chacha::ChaCha8Rng as rand_core::SeedableRng>::seed_from_u64(3));
        let mut unit = move || rng.unit();
        let (mut valid, mut invalid, mut grazing) = (0, 0, 0);
        for t in 0..4_000 {
            let from = [
                -2.0 + 11.0 * unit(),
                6.0 + 6.5 * unit(),
                PI * (2.0 * unit() - 1.0),
            ];
            // Short and long edges, some pure arm turns, some pure moves.
            let len = if t % 3 == 0 { 0.1 } else { 1.5 } * unit();
            let dir = 2.0 * PI * unit();
            let turn = match t % 5 {
                0 => 0.0,
                _ => (2.0 * unit() - 1.0) * if t % 7 == 0 { 3.0 } else { 1.0 },
            };
            let (dx, dz) = if t % 11 == 0 {
                (0.0, 0.0)
            } else {
                (len * dir.cos(), len * dir.sin())
            };
            let seg = Segment {
                k0: 0,
                n: 1,
                from,
                delta: [dx, dz, turn],
            };
            let got = v.check_edge(&(), &seg).is_some();
            let b = fine_budget(&seg);
            if got {
                valid += 1;
                grazing += usize::from(b < 0.01);
                assert!(
                    b >= 0.0,
                    "edge {t} valid with a fine pose at budget {b}: {seg:?}"
                );
            } else {
                invalid += 1;
                // Between fine poses the budget falls by at most half a step.
                assert!(
                    b < v.resolution * GRAZE + fine,
                    "edge {t} refused with every fine pose at budget {b} or more: {seg:?}"
                );
            }
        }
        assert!(
            valid > 500 && invalid > 500 && grazing > 20,
            "{valid} valid ({grazing} within 1 cm of the margin), {invalid} invalid"
        );
    }
}
