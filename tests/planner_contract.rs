//! The planner contract (after OMPL's PlannerTest), run on all three
//! validators: solve; same seed → same plan; same plan at any thread count;
//! and what is executed is what was validated. (That closed-loop trees hold,
//! at every node, the flight of a full re-simulation from the root is tested
//! inside the crate, where the tree is: `plan::tests`.)

use arslrm::trajectory::TrajectoryKind;
use arslrm::{Hooks, PlanRequest, PlanResult, PlanStatus, PlannerKind, Scenario, World};

/// Plans without executing, on `threads` workers (None: the current pool).
fn plan_scenario(scn: &Scenario, kind: PlannerKind, threads: Option<usize>) -> (World, PlanResult) {
    let mut req = PlanRequest::new(scn.clone(), kind);
    req.execute = false;
    req.threads = threads;
    let run = req.run(&Hooks::default()).unwrap();
    (run.world, run.plan)
}

fn small() -> Scenario {
    Scenario::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/planner_small.toml"
    ))
    .unwrap()
}

#[test]
fn every_planner_solves_and_is_reproducible() {
    let scn = small();
    for kind in PlannerKind::ALL {
        let (_, a) = plan_scenario(&scn, kind, None);
        assert_eq!(a.status, PlanStatus::Solved, "{kind:?}");
        assert!(a.cost.is_finite() && a.cost > 0.0);
        let (_, b) = plan_scenario(&scn, kind, None);
        assert_eq!(a.waypoints, b.waypoints, "{kind:?}: same seed, same plan");
        assert_eq!(a.cost, b.cost);
        assert_eq!(a.reference, b.reference);
        // The edges are contiguous and start at the start; the flight ends
        // with the inspection hover after the reference's motion.
        let segs = &a.edges.segments;
        assert_eq!(segs[0].k0, 0);
        for w in segs.windows(2) {
            assert_eq!(w[1].k0, w[0].k_end());
        }
        let hold = (scn.sim.hold_s / scn.sim.dt).round() as u64;
        assert_eq!(a.k_end, a.reference.k_end() + hold);
    }
}

#[test]
fn same_seed_same_tree_at_one_two_and_four_threads() {
    let scn = small();
    for kind in PlannerKind::ALL {
        let (_, a) = plan_scenario(&scn, kind, Some(1));
        for threads in [2, 4] {
            let (_, b) = plan_scenario(&scn, kind, Some(threads));
            assert_eq!(
                a.tree_edges, b.tree_edges,
                "{kind:?}: trees differ at {threads} threads"
            );
            assert_eq!(a.waypoints, b.waypoints);
            assert_eq!(a.cost.to_bits(), b.cost.to_bits());
            assert_eq!(a.validated_end, b.validated_end);
            assert_eq!(a.reference, b.reference);
        }
    }
}

#[test]
fn executed_flight_is_the_validated_flight_bit_for_bit() {
    let scn = small();
    let (world, r) = plan_scenario(&scn, PlannerKind::Ada, None);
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
fn planners_that_read_no_tau_plan_while_the_map_is_built() {
    use arslrm::aero::TauField;
    let scn = small();
    for kind in PlannerKind::ALL {
        let mut req = PlanRequest::new(scn.clone(), kind);
        req.threads = Some(2);
        // `run` builds the τ-map beside the search for MP-ARM and
        // MP-ARM-DA; `run_in` is given a world whose map is built first.
        let beside = req.run(&Hooks::default()).unwrap();
        let first = req
            .run_in(World::new(&scn).unwrap(), &Hooks::default())
            .unwrap();
        assert_eq!(
            kind.reads_tau(),
            matches!(kind, PlannerKind::Ada | PlannerKind::Rada)
        );
        assert_eq!(beside.plan.waypoints, first.plan.waypoints, "{kind:?}");
        assert_eq!(beside.plan.reference, first.plan.reference, "{kind:?}");
        assert_eq!(beside.plan.cost.to_bits(), first.plan.cost.to_bits());
        // The executions (in the world with aerodynamics) agree in every
        // field, bit for bit, so the map they read is the built one.
        let exec = |r: &arslrm::PlanRun| format!("{:?}", r.execution.as_ref().expect("executed"));
        assert_eq!(exec(&beside), exec(&first), "{kind:?}");
        // And the world handed back holds the built map.
        let (a, b) = (beside.world.tau(), first.world.tau());
        assert_eq!(a.nodes(), b.nodes());
        assert_eq!(a.resolution(), b.resolution());
        let l = scn.scene.limits;
        for i in 0..=200 {
            for j in 0..=50 {
                let p = [
                    l.x[0] + (l.x[1] - l.x[0]) * i as f64 / 200.0,
                    l.z[0] + (l.z[1] - l.z[0]) * j as f64 / 50.0,
                ];
                assert_eq!(a.tau(p).to_bits(), b.tau(p).to_bits(), "{kind:?} {p:?}");
            }
        }
    }
}

#[test]
fn a_campaign_is_the_same_at_one_and_two_threads() {
    use arslrm::{CampaignHooks, CampaignRequest};
    let run = |threads| {
        let req = CampaignRequest {
            scenario: small(),
            planners: PlannerKind::ALL.to_vec(),
            runs: 3,
            first_seed: 5,
            threads: Some(threads),
            perturb: 6,
        };
        let mut c = req.run(&CampaignHooks::default()).unwrap();
        // Wall times differ by nature; everything else is computed.
        for r in &mut c.runs {
            r.planning_time_s = 0.0;
        }
        c.runs
    };
    let one = run(1);
    let order: Vec<_> = one
        .iter()
        .map(|r| (r.planner, r.trajectory, r.seed))
        .collect();
    let expected: Vec<_> = PlannerKind::ALL
        .iter()
        .flat_map(|&k| {
            [TrajectoryKind::RestToRest, TrajectoryKind::Smooth]
                .into_iter()
                .flat_map(move |t| (5..8).map(move |s| (k, t, s)))
        })
        .collect();
    assert_eq!(order, expected, "runs are reported in table order");
    assert!(one.iter().all(|r| r.risk_flights == Some(6)));
    assert_eq!(one, run(2));
}

#[test]
fn the_first_solution_is_recorded_at_the_sample_that_found_it() {
    // A budget that ends at the recorded sample still finds a path (the
    // same samples against the same tree); one sample less finds none.
    let scn = small();
    for kind in [PlannerKind::MpArm, PlannerKind::Da] {
        let (_, a) = plan_scenario(&scn, kind, None);
        let first = a.history[0];
        assert!(
            first.iteration > 1,
            "the fixture needs more than one sample"
        );
        assert!(first.time_s <= a.history.last().unwrap().time_s);
        let budget = |n: usize| {
            let mut s = scn.clone();
            s.planner.iterations = n;
            plan_scenario(&s, kind, None).1
        };
        let at = budget(first.iteration);
        assert_eq!(at.status, PlanStatus::Solved, "{kind:?}");
        assert_eq!(at.history[0].iteration, first.iteration);
        assert_eq!(at.history[0].cost, first.cost);
        let before = budget(first.iteration - 1);
        assert_ne!(before.status, PlanStatus::Solved, "{kind:?}");
    }
}

#[test]
fn an_unsolved_search_goes_on_to_its_first_solution_up_to_max_iterations() {
    // `max_iterations` extends only an unsolved search, in the same batches:
    // it stops at the end of the batch that found the first solution, with
    // the plan a plain budget of that many iterations gives.
    let scn = small();
    let batch = scn.planner.batch;
    for kind in [PlannerKind::MpArm, PlannerKind::Da] {
        // The rounds' ends, from the progress hook (called once per round).
        let ends = std::sync::Mutex::new(Vec::new());
        let progress = |p: &arslrm::Progress| ends.lock().unwrap().push(p.iteration);
        let mut req = PlanRequest::new(scn.clone(), kind);
        req.execute = false;
        let hooks = Hooks {
            progress: Some(&progress),
            ..Hooks::default()
        };
        let full = req.run(&hooks).unwrap().plan;
        let ends = ends.into_inner().unwrap();
        let first = full.history[0];
        let with = |n: usize, max: usize| {
            let mut s = scn.clone();
            s.planner.iterations = n;
            s.planner.max_iterations = max;
            plan_scenario(&s, kind, None).1
        };
        let short = first.iteration - 1;
        let ext = with(short, 100 * first.iteration);
        assert_eq!(ext.status, PlanStatus::Solved, "{kind:?}");
        assert_eq!(ext.history[0].iteration, first.iteration, "{kind:?}");
        assert_eq!(ext.history[0].cost, first.cost, "{kind:?}");
        // Rounds start small and grow to `batch`: the closed-loop planners'
        // hold 1, 2, 4, … samples, MP-ARM's one per 16 nodes of the tree (at
        // least one). The search stops at the end of the round holding the
        // first solution's sample.
        let sizes: Vec<usize> = std::iter::once(ends[0])
            .chain(ends.windows(2).map(|w| w[1] - w[0]))
            .collect();
        assert!(sizes.iter().all(|&b| (1..=batch).contains(&b)), "{kind:?}");
        if kind == PlannerKind::Da {
            let doubling: Vec<usize> = (0..sizes.len()).map(|r| batch.min(1 << r)).collect();
            assert_eq!(sizes[..sizes.len() - 1], doubling[..sizes.len() - 1]);
        } else {
            // A young tree: one sample per round until it holds 32 nodes.
            assert_eq!(sizes[..16], [1; 16]);
            let grown = &sizes[..sizes.len() - 1]; // the last may be cut by the budget
            assert!(grown.windows(2).all(|w| w[0] <= w[1]), "{sizes:?}");
        }
        let round_end = *ends.iter().find(|&&e| e >= first.iteration).unwrap();
        assert_eq!(ext.iterations, round_end, "{kind:?}");
        let plain = with(ext.iterations, 0);
        assert_eq!(ext.waypoints, plain.waypoints, "{kind:?}");
        assert_eq!(ext.cost, plain.cost, "{kind:?}");
        // A cap below the first solution leaves it unsolved, at the cap.
        let capped = with(short, short);
        assert_ne!(capped.status, PlanStatus::Solved, "{kind:?}");
        assert_eq!(capped.iterations, short);
        // A request's explicit budget is a hard one (the CLI's --iterations,
        // Python's iterations=): the scenario's extension is off.
        let mut s = scn.clone();
        s.planner.max_iterations = 100 * first.iteration;
        let mut req = PlanRequest::new(s, kind);
        req.execute = false;
        req.iterations = Some(short);
        let hard = req.run(&Hooks::default()).unwrap().plan;
        assert_ne!(hard.status, PlanStatus::Solved, "{kind:?}");
        assert_eq!(hard.iterations, short);
        // A solved search is not extended.
        let solved = with(full.iterations, 10 * full.iterations);
        assert_eq!(solved.iterations, full.iterations, "{kind:?}");
        assert_eq!(solved.waypoints, full.waypoints, "{kind:?}");
    }
}

#[test]
fn rada_keeps_its_nominal_buffer_in_the_executed_flight() {
    // The nominal member is what the execution flies, step for step: with
    // `ensemble.nominal_buffer = b`, the executed flight keeps margin + b.
    let scn = small();
    let run = |nominal_buffer: f64| {
        let mut s = scn.clone();
        s.planner.ensemble.nominal_buffer = nominal_buffer;
        s.planner.ensemble.members = 2;
        let req = PlanRequest::new(s, PlannerKind::Rada);
        let r = req.run(&Hooks::default()).unwrap();
        assert_eq!(r.plan.status, PlanStatus::Solved);
        r.execution.unwrap()
    };
    let margin = scn.scene.safety_margin;
    let plain = run(0.0);
    // A buffer 2 cm beyond what the plain plan keeps binds.
    let b = plain.min_clearance - margin + 0.02;
    let buffered = run(b);
    assert!(!buffered.collided);
    assert!(
        buffered.min_clearance >= margin + b,
        "{} < {}",
        buffered.min_clearance,
        margin + b
    );
}
