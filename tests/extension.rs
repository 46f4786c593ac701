//! The planner's public extension points (`arslrm::plan::ext`): strengths
//! written outside the crate, through the same search as the built-ins.

use arslrm::aero::NoAero;
use arslrm::plan::{plan, plan_with, CostModel, LevelPose, MotionValidator, Progress, Strength};
use arslrm::sim::{SimState, Simulator};
use arslrm::trajectory::{ReferenceSource, Segment, SegmentRef, SmoothReference};
use arslrm::{Hooks, PlanStatus, PlannerKind, Scenario, StopReason, World};

fn small() -> (Scenario, World) {
    let scn = Scenario::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/planner_small.toml"
    ))
    .unwrap();
    let world = World::new(&scn).unwrap();
    (scn, world)
}

/// Refuses every edge, hover and smooth piece.
struct RejectAll;

impl MotionValidator for RejectAll {
    type Data = ();
    const PATH_DEPENDENT: bool = false;
    fn check_edge(&self, _: &(), _: &Segment) -> Option<()> {
        None
    }
    fn check_hold(&self, _: &(), _: &Segment, _: u64) -> Option<()> {
        None
    }
    fn check_span(&self, _: &(), _: &SmoothReference, _: u64, _: u64) -> Option<()> {
        None
    }
}

/// MP-ARM-DA's check written with the public simulator: each edge flown
/// from the parent's state without aerodynamics.
struct PublicClosedLoop<'a> {
    sim: Simulator<'a, NoAero>,
}

impl PublicClosedLoop<'_> {
    fn fly(&self, from: &SimState, r: &impl ReferenceSource, k_end: u64) -> Option<SimState> {
        let mut s = *from;
        self.sim
            .run(&mut s, r, k_end, None, None)
            .is_completed()
            .then_some(s)
    }
}

impl MotionValidator for PublicClosedLoop<'_> {
    type Data = SimState;
    const PATH_DEPENDENT: bool = true;
    fn check_edge(&self, parent: &SimState, seg: &Segment) -> Option<SimState> {
        let r = SegmentRef {
            seg: *seg,
            dt: self.sim.cfg.dt,
        };
        self.fly(parent, &r, seg.k_end())
    }
    fn check_hold(&self, at: &SimState, seg: &Segment, steps: u64) -> Option<SimState> {
        let r = SegmentRef {
            seg: *seg,
            dt: self.sim.cfg.dt,
        };
        self.fly(at, &r, at.k + steps)
    }
    fn check_span(
        &self,
        from: &SimState,
        r: &SmoothReference,
        _: u64,
        k1: u64,
    ) -> Option<SimState> {
        self.fly(from, r, k1)
    }
    fn flown_state(data: &SimState) -> Option<SimState> {
        Some(*data)
    }
}

#[test]
fn a_validator_that_rejects_every_edge_finds_no_solution() {
    let (scn, world) = small();
    let mut cfg = scn.planner;
    cfg.iterations = 200;
    cfg.max_iterations = 200;
    let strength = Strength {
        name: "reject-all".into(),
        state_validity: &LevelPose::of_world(&world),
        motion_validator: RejectAll,
        root: (),
        objective: &CostModel::of_world(&world, &cfg).unwrap(),
        termination: None,
    };
    let r = plan_with(&world, scn.goal, &cfg, &strength, &Hooks::default()).unwrap();
    assert_eq!(r.status, PlanStatus::NoSolution);
    assert_eq!(r.nodes, 1, "only the root: no edge was accepted");
    assert_eq!(r.iterations, 200);
    assert!(r.cost.is_infinite() && r.waypoints.is_empty());
    assert_eq!((r.planner, r.strength.as_str()), (None, "reject-all"));
}

#[test]
fn a_custom_strength_with_the_da_checks_plans_what_mp_arm_da_plans() {
    let (scn, world) = small();
    let cfg = scn.planner;
    let builtin = plan(&world, scn.goal, &cfg, PlannerKind::Da, &Hooks::default()).unwrap();
    assert_eq!(builtin.status, PlanStatus::Solved);
    assert!(builtin.rewires.0 > 0, "the comparison must cover rewires");
    let strength = Strength {
        name: "public-da".into(),
        state_validity: &LevelPose::of_world(&world),
        motion_validator: PublicClosedLoop {
            sim: world.simulator(&NoAero).unwrap(),
        },
        root: world.start_state(),
        objective: &CostModel::of_world(&world, &cfg).unwrap(),
        termination: None,
    };
    let custom = plan_with(&world, scn.goal, &cfg, &strength, &Hooks::default()).unwrap();
    assert_eq!(custom.tree_edges, builtin.tree_edges, "same tree");
    assert_eq!(custom.waypoints, builtin.waypoints);
    assert_eq!(custom.cost.to_bits(), builtin.cost.to_bits());
    assert_eq!(custom.reference, builtin.reference);
    assert_eq!(custom.validated_end, builtin.validated_end);
    assert_eq!(custom.rewires, builtin.rewires);
    assert_eq!(
        (custom.planner, custom.strength.as_str()),
        (None, "public-da")
    );
    assert_eq!(
        (builtin.planner, builtin.strength.as_str()),
        (Some(PlannerKind::Da), "mp-arm-da")
    );
}

#[test]
fn a_termination_stops_the_search_at_the_round_it_asks() {
    let (scn, world) = small();
    let mut cfg = scn.planner;
    cfg.iterations = 5000;
    cfg.max_iterations = 5000;
    let stop_at_50 = |p: &Progress| p.iteration >= 50;
    let strength = Strength {
        name: "stop-at-50".into(),
        state_validity: &LevelPose::of_world(&world),
        motion_validator: RejectAll,
        root: (),
        objective: &CostModel::of_world(&world, &cfg).unwrap(),
        termination: Some(&stop_at_50),
    };
    let r = plan_with(&world, scn.goal, &cfg, &strength, &Hooks::default()).unwrap();
    assert_eq!(r.stop, StopReason::Terminated);
    // Asked before every round: it stops at the first round boundary at or past 50.
    assert!(
        r.iterations >= 50 && r.iterations < 50 + cfg.batch.max(1),
        "{} iterations",
        r.iterations
    );
}
