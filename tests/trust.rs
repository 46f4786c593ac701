//! Files no name or edit can corrupt (issue 25): what a user or an attacker
//! can put in a name, a path or an edited file, against what the core writes
//! and reads.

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
