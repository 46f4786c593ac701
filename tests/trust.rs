//! Files no name or edit can corrupt (issue 25): what a user or an attacker
//! can put in a name, a path or an edited file, against what the core writes
//! and reads.

use arslrm::params::Scheme;
use arslrm::pipeline::OutputSet;
use arslrm::{Campaign, PlannerKind, RunSummary, Scenario};

fn small() -> Scenario {
    Scenario::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/planner_small.toml"
    ))
    .unwrap()
}

/// Names a scenario may hold (printable text) that CSV must quote.
const AWKWARD: [&str; 4] = [
    "slab, north face",
    "the \"deck\"",
    "quote\" and, comma",
    "Überbau 橋",
];

fn read_csv(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

#[test]
fn campaign_csv_quotes_an_obstacle_name_and_reads_back_whole() {
    for name in AWKWARD {
        let mut scn = small();
        scn.scene.obstacles[0].name = name.to_string();
        let row = RunSummary {
            planner: PlannerKind::MpArm,
            seed: 1,
            trajectory: arslrm::trajectory::TrajectoryKind::RestToRest,
            smooth_applied: None,
            solved: true,
            cost: Some(1.0),
            planning_time_s: 0.1,
            nodes: 3,
            collided: Some(true),
            violation_t: Some(0.5),
            min_clearance: Some(0.1),
            end_effector_error: Some(0.0),
            uav_path_length: Some(1.0),
            arm_angular_displacement: Some(0.0),
            e_uav: Some(1.0),
            e_arm: Some(0.0),
            crash: Some(arslrm::plan::CrashKind::Dynamic),
            crash_part: Some(arslrm::scene::VehiclePart::Body),
            crash_obstacle: Some(name.to_string()),
            no_aero_violation_t: None,
            risk_flights: None,
            risk_collisions: None,
            risk: None,
            risk_median_clearance: None,
            iterations: 10,
            duration_s: Some(0.5),
            energy_j: Some(1.0),
            reference_arm_rotation: Some(0.0),
            least_arm_rotation: Some(0.0),
            arm_long_way: Some(false),
            min_rotor_gap_above: None,
        };
        let c = Campaign {
            scenario: scn,
            first_seed: 1,
            runs_per_planner: 1,
            perturb: 0,
            runs: vec![row.clone(), row],
            aggregates: vec![],
            started_unix_s: 0.0,
            total_time_s: 0.0,
        };
        let (header, rows) = read_csv(&c.to_csv());
        let col = header.iter().position(|h| h == "crash_obstacle").unwrap();
        assert_eq!(rows.len(), 2);
        for r in rows {
            assert_eq!(r.len(), header.len(), "{name:?}");
            assert_eq!(r[col], name);
        }
    }
}

#[test]
fn risk_csv_quotes_an_obstacle_name_and_reads_back_whole() {
    // A real risk of a real plan, its crash's obstacle renamed.
    let run = arslrm::PlanRequest::new(small(), PlannerKind::MpArm)
        .run(&Default::default())
        .unwrap();
    let mut risk = run.risk(3, 1, None).unwrap().unwrap();
    for name in AWKWARD {
        for f in &mut risk.flights {
            f.obstacle = Some(name.to_string());
        }
        let (header, rows) = read_csv(&risk.to_csv());
        let col = header.iter().position(|h| h == "obstacle").unwrap();
        assert_eq!(rows.len(), 3);
        for r in rows {
            assert_eq!(r.len(), header.len());
            assert_eq!(r[col], name);
        }
    }
}

#[test]
fn an_output_directory_under_a_file_is_refused_before_any_work() {
    let dir = std::env::temp_dir().join(format!("arslrm-trust-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("a_file");
    std::fs::write(&file, "x").unwrap();
    for target in [
        file.clone(),
        file.join("sub"),
        file.join("sub").join("deeper"),
    ] {
        let e = OutputSet::check_target(&target).unwrap_err().to_string();
        assert!(e.contains("not a directory"), "{}: {e}", target.display());
    }
    // A directory to be made under existing directories is fine.
    OutputSet::check_target(&dir.join("new").join("deeper")).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A plan of the small scenario (smooth or rest-to-rest), as `plan.json`
/// text and as JSON.
fn plan_json_of(smooth: bool) -> (String, serde_json::Value) {
    let mut scn = small();
    scn.planner.smooth = smooth;
    let run = arslrm::PlanRequest::new(scn, PlannerKind::MpArm)
        .run(&Default::default())
        .unwrap();
    let text = run.document().unwrap().to_json();
    let v = serde_json::from_str(&text).unwrap();
    (text, v)
}

/// `v` as a document with its digests recomputed (what a careful editor does).
fn redigested(mut v: serde_json::Value) -> String {
    let doc: arslrm::PlanDocument = serde_json::from_value(v.clone()).unwrap();
    v["digests"]["reference"] = doc.reference.digest().into();
    v["digests"]["scenario"] = arslrm::report::json::text_digest(&doc.scenario_toml).into();
    serde_json::to_string(&v).unwrap()
}

fn refused(text: &str) -> String {
    match arslrm::ReplayRequest::from_json(text, "plan.json", true) {
        Ok(_) => panic!("an edited plan.json was accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_plan_json_whose_parts_do_not_belong_together_is_refused_naming_the_part() {
    for smooth in [false, true] {
        parts_that_do_not_belong_together_are_refused(plan_json_of(smooth));
    }
}

fn parts_that_do_not_belong_together_are_refused((text, v): (String, serde_json::Value)) {
    arslrm::ReplayRequest::from_json(&text, "plan.json", true).unwrap();
    // Another scene swapped in.
    let mut w = v.clone();
    let bridge = Scenario::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/bridge.toml"
    ))
    .unwrap();
    w["scenario_toml"] = bridge.to_toml_string().into();
    assert!(refused(&serde_json::to_string(&w).unwrap())
        .contains("scenario_toml does not match digests.scenario"));
    // ...and with its digest recomputed, the reference does not start at its start.
    let e = refused(&redigested(w));
    assert!(e.contains("not at the scenario's start"), "{e}");
    // An edited segment, column or step count.
    for edit in [
        |w: &mut serde_json::Value| w["reference"]["segments"][0]["delta"][0] = 1e308.into(),
        |w: &mut serde_json::Value| w["reference"]["q1"][5] = 3.5.into(),
        |w: &mut serde_json::Value| w["reference"]["k_end"] = 1_000_000.into(),
    ] {
        let mut w = v.clone();
        edit(&mut w);
        let e = refused(&serde_json::to_string(&w).unwrap());
        assert!(
            e.contains("digests.reference") || e.contains("reference.k_end"),
            "{e}"
        );
    }
}

#[test]
fn an_edited_reference_is_refused_even_with_its_digests_recomputed() {
    for smooth in [false, true] {
        edits_are_refused(plan_json_of(smooth).1);
    }
}

fn edits_are_refused(v: serde_json::Value) {
    type Edit = fn(&mut serde_json::Value);
    // Each edit, and what the refusal may say (the first check it fails).
    let cases: [(Edit, &[&str]); 6] = [
        // A column that disagrees with the reference's definition.
        (
            |w| w["reference"]["q3"][10] = 9.0.into(),
            &["is not what the reference's"],
        ),
        // The path moved: it no longer starts at the start.
        (
            |w| w["reference"]["segments"][0]["from"][0] = 0.25.into(),
            &["not at the scenario's start", "is not what the reference's"],
        ),
        // A segment far out of the scene.
        (
            |w| w["reference"]["segments"][0]["delta"][0] = 1e308.into(),
            &[
                "outside the scenario's limits",
                "is not what the reference's",
            ],
        ),
        // No motion, yet solved.
        (
            |w| w["reference"]["segments"] = serde_json::json!([]),
            &["planning.solved is true", "is not what the reference's"],
        ),
        // Longer than a flight may be.
        (
            |w| w["reference"]["k_end"] = 1_000_000.into(),
            &["more than the 600000"],
        ),
        // A step that is no step.
        (|w| w["reference"]["dt"] = 0.0.into(), &["reference.dt"]),
    ];
    for (edit, want) in cases {
        let mut w = v.clone();
        edit(&mut w);
        let e = refused(&redigested(w));
        assert!(want.iter().any(|x| e.contains(x)), "{want:?}: {e}");
    }
}

#[test]
fn a_plan_flown_on_purpose_in_another_world_says_so() {
    let (text, _) = plan_json_of(true);
    let mut other = small();
    other.name = "small-windy".into();
    other.aero.ceiling = false;
    // The world changes, not the integration: the plan's scheme is kept.
    other.sim.scheme = Scheme::Rk4;
    let req = arslrm::ReplayRequest::from_json(&text, "plan.json", true)
        .unwrap()
        .in_world(other, "windy.toml")
        .unwrap();
    assert_eq!(req.scenario.sim.scheme, Scheme::Rk3);
    assert_eq!(req.file_name(), "flight-replay-in-small-windy.csv");
    assert!(
        req.world_line().contains("ANOTHER world"),
        "{}",
        req.world_line()
    );
    req.run(None).unwrap();
    // Another step, or another start, is not the same plan.
    let mut other = small();
    other.start.q1 += 0.5;
    let e = arslrm::ReplayRequest::from_json(&text, "plan.json", true)
        .unwrap()
        .in_world(other, "moved.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("not at the scenario's start"), "{e}");
}

/// `simulate --dt`: the same reference flown at a finer step. At the plan's
/// own step it is the executed flight, bit for bit; ten times finer it has
/// ten times the rows and stays within RK4's error of the flight at the
/// plan's step (the controller samples at the same instants); a step that
/// does not divide the plan's, or a flight too long to record, is refused.
#[test]
fn a_plan_replayed_at_a_finer_step_differs_by_the_integration_error_only() {
    for kind in [PlannerKind::Ada, PlannerKind::MpArm] {
        let run = arslrm::PlanRequest::new(small(), kind)
            .run(&Default::default())
            .unwrap();
        let exec = run.execution.as_ref().unwrap();
        let json = run.document().unwrap().to_json();
        let load = || arslrm::ReplayRequest::from_json(&json, "plan.json", true).unwrap();
        let dt = run.scenario.sim.dt;
        let same = load().at_step(dt).unwrap().run(None).unwrap();
        assert_eq!(same.flight.trace, exec.flight.trace, "{kind:?}");
        let fine_req = load().at_step(dt / 10.0).unwrap();
        assert!(fine_req.file_name().starts_with("flight-replay-dt-"));
        let fine = fine_req.run(None).unwrap();
        let (a, b) = (&exec.flight.trace, &fine.flight.trace);
        assert_eq!(b.t.len(), 10 * (a.t.len() - 1) + 1, "{kind:?}");
        let mut worst: f64 = 0.0;
        for (k, ta) in a.t.iter().enumerate() {
            assert!((b.t[10 * k] - ta).abs() < 1e-9 * (1.0 + ta), "t at {k}");
            for j in 0..4 {
                worst = worst.max((b.q[j][10 * k] - a.q[j][k]).abs());
            }
        }
        assert!(worst > 0.0, "{kind:?}: another step integrates differently");
        assert!(worst < 1e-6, "{kind:?}: {worst} m or rad apart");
        for (bad, says) in [
            (3e-4, "divided by a whole number"),
            (0.0, "positive"),
            (f64::NAN, "positive"),
            (dt / 5000.0, "more than the 600000"),
        ] {
            let e = load().at_step(bad).unwrap_err().to_string();
            assert!(e.contains("dt") && e.contains(says), "{bad}: {e}");
        }
    }
}

/// `with_scheme` flies the same reference by another Runge-Kutta scheme:
/// the plan's own is a no-op, the other differs by the integration error
/// only and is named in the flight file's name.
#[test]
fn a_plan_replayed_by_another_scheme_differs_by_the_integration_error_only() {
    let run = arslrm::PlanRequest::new(small(), PlannerKind::Ada)
        .run(&Default::default())
        .unwrap();
    assert_eq!(run.scenario.sim.scheme, Scheme::Rk3, "the default");
    let exec = run.execution.as_ref().unwrap();
    let json = run.document().unwrap().to_json();
    let load = || arslrm::ReplayRequest::from_json(&json, "plan.json", true).unwrap();
    let own = load().with_scheme(Scheme::Rk3);
    assert_eq!(own.file_name(), "flight-replay.csv");
    assert_eq!(own.run(None).unwrap().flight.trace, exec.flight.trace);
    let rk4 = load().with_scheme(Scheme::Rk4);
    assert_eq!(rk4.file_name(), "flight-replay-rk4.csv");
    let other = rk4.run(None).unwrap();
    let (a, b) = (&exec.flight.trace, &other.flight.trace);
    assert_eq!(a.t, b.t);
    let worst = (0..4)
        .flat_map(|j| a.q[j].iter().zip(&b.q[j]).map(|(x, y)| (x - y).abs()))
        .fold(0.0, f64::max);
    assert!(worst > 0.0, "another scheme integrates differently");
    assert!(worst < 1e-6, "{worst} m or rad apart");
    let fine = load().at_step(run.scenario.sim.dt / 10.0).unwrap();
    assert_eq!(
        fine.with_scheme(Scheme::Rk4).file_name(),
        "flight-replay-dt-0.0005-rk4.csv"
    );
}

/// A plan written before `sim.scheme` existed names no scheme in its
/// scenario: it was flown by RK4, and is flown again by RK4, bit for bit.
#[test]
fn a_plan_written_before_schemes_is_flown_again_by_rk4() {
    let mut scn = small();
    scn.sim.scheme = Scheme::Rk4;
    let run = arslrm::PlanRequest::new(scn, PlannerKind::Da)
        .run(&Default::default())
        .unwrap();
    let recorded = &run.execution.as_ref().unwrap().flight.trace;
    // The file as a build before sim.scheme wrote it.
    let mut v: serde_json::Value =
        serde_json::from_str(&run.document().unwrap().to_json()).unwrap();
    let toml = v["scenario_toml"].as_str().unwrap().to_string();
    assert_eq!(toml.matches("scheme = \"rk4\"\n").count(), 1, "{toml}");
    v["scenario_toml"] = toml.replace("scheme = \"rk4\"\n", "").into();
    let old = redigested(v);
    let req = arslrm::ReplayRequest::from_json(&old, "old.json", true).unwrap();
    assert_eq!(req.scenario.sim.scheme, Scheme::Rk4);
    assert_eq!(&req.run(None).unwrap().flight.trace, recorded);
    // By today's default it is another flight.
    let rk3 = req.with_scheme(Scheme::Rk3).run(None).unwrap();
    assert_ne!(&rk3.flight.trace, recorded);
}
