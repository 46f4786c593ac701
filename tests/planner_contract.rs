//! The planner contract (after OMPL's PlannerTest), run on all three
//! validators: solve; same seed → same plan; same plan at any thread count;
//! closed-loop trees hold, at every node, exactly the flight a full
//! re-simulation from the root gives (rewires included); and what is executed
//! is what was validated.

use arslrm::aero::NoAero;
use arslrm::plan::edge::ClosedLoop;
use arslrm::plan::rrt_star::{search, GoalRegion, Hooks, SearchSpace};
use arslrm::plan::{plan_scenario, PlanStatus, PlannerKind};
use arslrm::scenario::Scenario;
use arslrm::sim::{PathReference, ReferenceSource, Segment};
use arslrm::world::World;

fn small() -> Scenario {
    Scenario::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/planner_small.toml"
    ))
    .unwrap()
}

fn in_pool<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn every_planner_solves_and_is_reproducible() {
    let scn = small();
    for kind in PlannerKind::ALL {
        let (_, a) = plan_scenario(&scn, kind, &Hooks::default()).unwrap();
        assert_eq!(a.status, PlanStatus::Solved, "{kind:?}");
        assert!(a.cost.is_finite() && a.cost > 0.0);
        let (_, b) = plan_scenario(&scn, kind, &Hooks::default()).unwrap();
        assert_eq!(a.waypoints, b.waypoints, "{kind:?}: same seed, same plan");
        assert_eq!(a.cost, b.cost);
        assert_eq!(a.reference, b.reference);
        // The reference is contiguous and starts at the start.
        let segs = &a.reference.segments;
        assert_eq!(segs[0].k0, 0);
        for w in segs.windows(2) {
            assert_eq!(w[1].k0, w[0].k_end());
        }
        assert_eq!(a.k_end, segs.last().unwrap().k_end() + 1000);
    }
}

#[test]
fn same_seed_same_tree_at_one_two_and_four_threads() {
    let scn = small();
    for kind in [PlannerKind::Da, PlannerKind::Ada] {
        let (_, a) = in_pool(1, || plan_scenario(&scn, kind, &Hooks::default()).unwrap());
        for threads in [2, 4] {
            let (_, b) = in_pool(threads, || {
                plan_scenario(&scn, kind, &Hooks::default()).unwrap()
            });
            assert_eq!(
                a.tree_edges, b.tree_edges,
                "{kind:?}: trees differ at {threads} threads"
            );
            assert_eq!(a.waypoints, b.waypoints);
            assert_eq!(a.cost.to_bits(), b.cost.to_bits());
            assert_eq!(a.validated_end, b.validated_end);
        }
    }
}

#[test]
fn executed_flight_is_the_validated_flight_bit_for_bit() {
    let scn = small();
    let (world, r) = plan_scenario(&scn, PlannerKind::Ada, &Hooks::default()).unwrap();
    assert!(r.rewires.0 > 0, "the test must cover rewired paths");
    let validated = r
        .validated_end
        .expect("a closed-loop plan keeps its validated end");
    let flight = world.fly(&r.reference, r.k_end, true, None).unwrap();
    assert!(flight.outcome.is_completed(), "{:?}", flight.outcome);
    assert_eq!(flight.state.k, validated.k);
    assert_eq!(flight.state.x, validated.x, "plant state differs");
    assert_eq!(
        flight.state.ctrl, validated.ctrl,
        "controller state differs"
    );
    assert_eq!(flight.state.cmd, validated.cmd);
}

#[test]
fn every_node_holds_the_flight_of_its_whole_path() {
    let scn = small();
    let world = World::new(&scn).unwrap();
    let sim = world.simulator(&NoAero).unwrap();
    let v = ClosedLoop { sim };
    let mut cfg = scn.planner;
    cfg.iterations = 250;
    let space = SearchSpace {
        params: &world.model.params,
        scene: &world.scene,
        cost: arslrm::plan::cost::CostModel::new(
            &world.model,
            &cfg,
            world.sim.dt,
            sim.ctrl_every(),
        ),
        goal: GoalRegion {
            point: scn.goal.point,
            tolerance: scn.goal.tolerance,
        },
        hold_steps: 200,
    };
    let tree = search(
        &space,
        &cfg,
        &v,
        world.start,
        world.start_state(),
        &Hooks::default(),
    );
    assert!(tree.rewires > 0, "rewires must be exercised");
    assert!(tree.nodes.len() > 50);
    for (i, node) in tree.nodes.iter().enumerate().skip(1) {
        let path = tree.path_to(i);
        let segments: Vec<Segment> = path.iter().skip(1).map(|&j| tree.nodes[j].seg).collect();
        // Times are consistent along the path.
        for w in segments.windows(2) {
            assert_eq!(w[1].k0, w[0].k_end());
        }
        let reference = PathReference {
            dt: world.sim.dt,
            segments,
        };
        let mut s = world.start_state();
        let out = sim.run(&mut s, &reference, node.arrival(), None, None);
        assert!(out.is_completed(), "node {i}: {out:?}");
        assert_eq!(
            s, node.data,
            "node {i}: stored state differs from a re-simulation from the root"
        );
        let _ = reference.at(0);
    }
}
