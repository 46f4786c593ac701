//! The risk of a plan: reproducible at any thread count, consistent with its
//! own flights, zero in the unperturbed world, and the worst case's causes
//! re-checked by flying it again.

use arslrm::params::UncertaintyConfig;
use arslrm::pipeline::assess;
use arslrm::uncertainty::{Perturbation, PerturbedWorld};
use arslrm::{Hooks, PlanRequest, PlannerKind, Scenario};

fn planned() -> arslrm::PlanRun {
    let scn = Scenario::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/planner_small.toml"
    ))
    .unwrap();
    PlanRequest::new(scn, PlannerKind::Ada)
        .run(&Hooks::default())
        .unwrap()
}

/// Strong perturbations, so that some flights of the small scene crash.
fn strong() -> UncertaintyConfig {
    UncertaintyConfig {
        tau_rel: 0.5,
        gust_max: 4.0,
        ..Default::default()
    }
}

/// The last step of the plan's nominal execution.
fn k_end(run: &arslrm::PlanRun) -> u64 {
    run.execution.as_ref().unwrap().flight.trace.len() as u64 - 1
}

fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
}

#[test]
fn same_seed_same_risk_at_one_and_two_threads() {
    let run = planned();
    let r = &run.plan.reference;
    let (k_end, u) = (k_end(&run), strong());
    let one = pool(1).install(|| assess(&run.world, r, k_end, &u, 24, 3, None, None).unwrap());
    let two = pool(2).install(|| assess(&run.world, r, k_end, &u, 24, 3, None, None).unwrap());
    assert_eq!(one, two);
    // The summary is what the flights say.
    let k = one.flights.iter().filter(|f| f.collided).count() as u64;
    assert_eq!(one.collisions, k);
    assert_eq!(one.probability, k as f64 / 24.0);
    assert!(one.interval[0] <= one.probability && one.probability <= one.interval[1]);
    let idx: Vec<u64> = one.flights.iter().map(|f| f.index).collect();
    assert_eq!(idx, (0..24).collect::<Vec<_>>());
    // Each flight is its world flown again on its own.
    for f in one.flights.iter().take(4) {
        let p = Perturbation::sample(&u, &run.world.model().params, 3, f.index);
        let (out, _) =
            PerturbedWorld::new(&run.world, p).fly(run.world.start(), r, k_end, None, None);
        assert_eq!(!out.is_completed(), f.collided, "world {}", f.index);
    }
    // A different seed draws other worlds.
    let other = assess(&run.world, r, k_end, &u, 24, 4, None, None).unwrap();
    assert_ne!(one.flights, other.flights);
}

#[test]
fn without_uncertainty_the_risk_is_the_nominal_outcome() {
    let run = planned();
    let exec = run.execution.as_ref().unwrap();
    assert!(
        !exec.collided,
        "the nominal ADA plan of the small scene is clear"
    );
    let (k_end, u) = (k_end(&run), UncertaintyConfig::none());
    let risk = assess(&run.world, &run.plan.reference, k_end, &u, 8, 1, None, None).unwrap();
    assert_eq!(risk.collisions, 0);
    // Every "perturbed" world is the nominal one: the same minimum clearance
    // (within the 5 mm resolution of unrecorded flights, never below the truth).
    for f in &risk.flights {
        assert!(f.min_clearance >= exec.min_clearance - 1e-12);
        assert!(
            f.min_clearance <= exec.min_clearance + 0.005 + 1e-9,
            "{f:?}"
        );
    }
}

#[test]
fn a_worst_case_cause_is_clear_when_flown_again() {
    let run = planned();
    let r = &run.plan.reference;
    let (k_end, u) = (k_end(&run), strong());
    let risk = assess(&run.world, r, k_end, &u, 24, 3, None, None).unwrap();
    assert!(
        risk.collisions > 0,
        "the strong perturbations crash some flights"
    );
    let w = risk.worst.unwrap();
    assert!(w.run.collided);
    let p = Perturbation::sample(&u, &run.world.model().params, 3, w.run.index);
    for part in arslrm::uncertainty::PerturbedPart::ALL {
        let q = p.without(part, &run.world.model().params);
        let (out, _) =
            PerturbedWorld::new(&run.world, q).fly(run.world.start(), r, k_end, None, None);
        assert_eq!(out.is_completed(), w.causes.contains(&part), "{part:?}");
    }
}
