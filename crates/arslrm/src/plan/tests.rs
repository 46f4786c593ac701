//! The tree's contract, inside the crate (the tree is private): a
//! closed-loop tree holds, at every node, exactly the flight a full
//! re-simulation from the root gives, rewires included.

use super::edge::ClosedLoop;
use super::ext::LevelPose;
use super::rrt_star::{search, Hooks, Node, ParentCands, Rng, SearchSpace};
use crate::aero::NoAero;
use crate::cost::CostModel;
use crate::scenario::Scenario;
use crate::trajectory::{PathReference, Segment};
use crate::world::World;

fn small() -> Scenario {
    Scenario::from_toml_str(
        include_str!("../../../../tests/data/planner_small.toml"),
        "planner_small.toml",
    )
    .unwrap()
}

/// Grows a closed-loop (DA) tree on the small problem with `cfg` and checks
/// that every node holds exactly the state a whole re-simulation of its
/// root-to-node path gives; returns (nodes, rewires).
fn check_closed_loop_tree(cfg: &crate::params::PlannerConfig) -> (usize, u64) {
    let scn = small();
    let world = World::new(&scn).unwrap();
    let sim = world.simulator(&NoAero).unwrap();
    let v = ClosedLoop { sim };
    let cost = CostModel::new(&world.model, cfg, world.sim.dt, sim.ctrl_every());
    let level = LevelPose {
        params: &world.model.params,
        scene: &world.scene,
    };
    let space = SearchSpace {
        params: &world.model.params,
        scene: &world.scene,
        cost,
        valid: &level,
        objective: &cost,
        termination: None,
        goal: scn.goal,
        hold_steps: 200,
    };
    let tree = search(
        &space,
        cfg,
        &v,
        world.start.config(),
        world.start_state(),
        &Hooks::default(),
    );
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
    }
    (tree.nodes.len(), tree.rewires)
}

#[test]
fn every_node_holds_the_flight_of_its_whole_path() {
    let mut cfg = small().planner;
    cfg.iterations = 250;
    let (nodes, rewires) = check_closed_loop_tree(&cfg);
    assert!(rewires > 0, "rewires must be exercised");
    assert!(nodes > 50);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 6, ..Default::default() })]
    /// The same contract on random trees: any seed, tree size, step
    /// lengths, neighbourhood and rewire limit (the shape of the tree and
    /// the rewires it makes vary; the cached states must not drift).
    #[test]
    fn random_trees_hold_the_flight_of_every_whole_path(
        seed in 0..=i64::MAX as u64,
        iterations in 40usize..160,
        step_xz in 0.3..1.5f64,
        step_arm in 0.3..1.5f64,
        k_rrt in 2.0..12.0f64,
        goal_bias in 0.0..0.3f64,
        rewire_subtree_max in 1usize..64,
        batch in 1usize..48,
    ) {
        let mut cfg = small().planner;
        cfg.seed = seed;
        cfg.iterations = iterations;
        cfg.step_xz = step_xz;
        cfg.step_arm = step_arm;
        cfg.k_rrt = k_rrt;
        cfg.goal_bias = goal_bias;
        cfg.rewire_subtree_max = rewire_subtree_max;
        cfg.batch = batch;
        cfg.validate().unwrap();
        let (nodes, _) = check_closed_loop_tree(&cfg);
        proptest::prop_assert!(nodes > 1, "the tree grew");
    }
}

#[test]
fn every_rada_node_holds_each_members_flight_of_its_whole_path() {
    use crate::uncertainty::{ensemble_worlds, Ensemble};
    let scn = small();
    let world = World::new(&scn).unwrap();
    let mut cfg = scn.planner;
    cfg.iterations = 120;
    let worlds = ensemble_worlds(&world, cfg.seed, 3, 1);
    let members_scene = world.scene.tightened(cfg.ensemble.buffer);
    let v = Ensemble::new(
        world.simulator(&world.tau).unwrap(),
        &worlds,
        &members_scene,
    );
    let cost = CostModel::new(&world.model, &cfg, world.sim.dt, 5);
    let level = LevelPose {
        params: &world.model.params,
        scene: &world.scene,
    };
    let space = SearchSpace {
        params: &world.model.params,
        scene: &world.scene,
        cost,
        valid: &level,
        objective: &cost,
        termination: None,
        goal: scn.goal,
        hold_steps: 200,
    };
    let tree = search(
        &space,
        &cfg,
        &v,
        world.start.config(),
        v.root(&world),
        &Hooks::default(),
    );
    assert!(tree.nodes.len() > 20);
    for (i, node) in tree.nodes.iter().enumerate().skip(1) {
        let segments: Vec<Segment> = tree
            .path_to(i)
            .iter()
            .skip(1)
            .map(|&j| tree.nodes[j].seg)
            .collect();
        let reference = PathReference {
            dt: world.sim.dt,
            segments,
        };
        assert_eq!(node.data.len(), 4, "nominal + 3 members");
        // The nominal member: the ADA flight.
        let mut s = world.start_state();
        let sim = world.simulator(&world.tau).unwrap();
        assert!(sim
            .run(&mut s, &reference, node.arrival(), None, None)
            .is_completed());
        assert_eq!(s, node.data[0], "node {i}, nominal member");
        // Each perturbed member: its world flown whole, from the root.
        for (m, w) in worlds.iter().enumerate() {
            let mut s = w.hover_state(&world.start);
            let mut sim = w.simulator();
            sim.scene = &members_scene;
            sim.min_clearance_resolution = None;
            assert!(sim
                .run(&mut s, &reference, node.arrival(), None, None)
                .is_completed());
            assert_eq!(s, node.data[m + 1], "node {i}, member {m}");
        }
    }
}

#[test]
fn the_members_scene_grows_the_margin_and_shrinks_the_limits_by_the_buffer() {
    use crate::geometry::Footprint;
    let scn = small();
    let world = World::new(&scn).unwrap();
    let b = 0.03;
    let tight = world.scene.tightened(b);
    assert_eq!(tight.safety_margin, world.scene.safety_margin + b);
    let p = &world.model.params;
    // Level, arm down, the footprint's lowest point 0.02 m above the floor
    // of the limits: inside them, but not by the buffer.
    let z0 = world.scene.limits.z[0];
    let probe = Footprint::new(p, &[0.0, 2.0, 0.0, std::f64::consts::FRAC_PI_2]);
    let drop = 2.0 - world.scene.limit_slack(&probe) - z0;
    let fp = Footprint::new(
        p,
        &[0.0, z0 + drop + 0.02, 0.0, std::f64::consts::FRAC_PI_2],
    );
    let slack = world.scene.limit_slack(&fp);
    assert!((slack - 0.02).abs() < 1e-9, "{slack}");
    assert!((tight.limit_slack(&fp) - (0.02 - b)).abs() < 1e-9);
    assert!(!world
        .scene
        .check(&fp)
        .is_collision(world.scene.safety_margin));
    assert!(tight.check(&fp).is_collision(tight.safety_margin));
}

/// ADD's lazily priced candidates come out in exactly the order of pricing
/// them all and sorting by `(cost through, parent)`, with the same prices,
/// while pricing far fewer edges to find the cheapest one.
#[test]
fn lazy_candidates_come_in_the_order_of_pricing_them_all() {
    let scn = small();
    let world = World::new(&scn).unwrap();
    let cfg = scn.planner;
    let sim = world.simulator(&NoAero).unwrap();
    let cost = CostModel::new(&world.model, &cfg, world.sim.dt, sim.ctrl_every());
    let level = LevelPose {
        params: &world.model.params,
        scene: &world.scene,
    };
    let space = SearchSpace {
        params: &world.model.params,
        scene: &world.scene,
        cost,
        valid: &level,
        objective: &cost,
        termination: None,
        goal: scn.goal,
        hold_steps: 200,
    };
    let mut rng = Rng(<rand_chacha::ChaCha8Rng as rand_core::SeedableRng>::seed_from_u64(11));
    let mut unit = || rng.unit();
    let (mut priced_first, mut total) = (0usize, 0usize);
    for trial in 0..300 {
        let q = |u: &mut dyn FnMut() -> f64| [-3.0 + 7.0 * u(), 4.0 * u(), -3.1 + 6.2 * u()];
        let nodes: Vec<Node<()>> = (0..40)
            .map(|i| Node {
                q: q(&mut unit),
                parent: 0,
                seg: Segment {
                    k0: 5 * i,
                    n: 0,
                    from: [0.0; 3],
                    delta: [0.0; 3],
                },
                edge: Default::default(),
                // Tree costs of a few hundred to a few thousand joules; some
                // equal, so that ties are broken by index.
                cost: if i % 7 == 3 { 900.0 } else { 3000.0 * unit() },
                data: (),
                children: Vec::new(),
                goal_hold: None,
            })
            .collect();
        let to = q(&mut unit);
        let near: Vec<usize> = (0..nodes.len()).rev().collect();
        let expected = ParentCands::new(&space, &nodes, &near, &to).all(&space, &nodes);
        let mut lazy = ParentCands::new(&space, &nodes, &near, &to);
        let mut got = Vec::new();
        while let Some(c) = lazy.next(&space, &nodes) {
            if got.is_empty() {
                priced_first += lazy.unpriced;
            }
            got.push(c);
        }
        total += near.len();
        assert_eq!(got.len(), expected.len(), "trial {trial}");
        for (a, b) in got.iter().zip(&expected) {
            assert_eq!(
                (a.cost.to_bits(), a.parent, a.edge.total.to_bits()),
                (b.cost.to_bits(), b.parent, b.edge.total.to_bits()),
                "trial {trial}"
            );
        }
    }
    assert!(
        priced_first * 4 < total,
        "the first candidate cost {priced_first} pricings of {total}"
    );
}
