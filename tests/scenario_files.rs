//! Scenario fixture files in `tests/data/`: the good ones load and round-trip,
//! each bad one fails with the right field and line.

use arslrm::scenario::{Scenario, ScenarioError};

macro_rules! data {
    ($name:literal) => {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/", $name)
    };
}

fn load_err(path: &str) -> ScenarioError {
    match Scenario::load(path) {
        Ok(s) => panic!("{path} should fail to load, got {s:?}"),
        Err(e) => e,
    }
}

fn assert_round_trip(s: &Scenario) {
    let text = s.to_toml_string();
    let back = Scenario::from_toml_str(&text, "resolved.toml")
        .unwrap_or_else(|e| panic!("{e}\n--- resolved text ---\n{text}"));
    assert_eq!(back.name, s.name);
    assert_eq!(back.scene.limits, s.scene.limits);
    assert_eq!(back.scene.obstacles, s.scene.obstacles);
    assert_eq!(back.scene.safety_margin, s.scene.safety_margin);
    assert_eq!(back.start, s.start);
    assert_eq!(back.goal, s.goal);
    assert_eq!(back.vehicle, s.vehicle);
    assert_eq!(back.aero, s.aero);
    assert_eq!(back.controller, s.controller);
    assert_eq!(back.sim, s.sim);
    assert_eq!(back.planner, s.planner);
    assert_eq!(format!("{back:?}"), format!("{s:?}"));
    assert_eq!(
        back.to_toml_string(),
        text,
        "the resolved text is a fixed point"
    );
}

#[test]
fn minimal_file_loads_and_round_trips() {
    let s = Scenario::load(data!("minimal.toml")).unwrap();
    assert_eq!(s.name, "minimal");
    assert_eq!(s.scene.obstacles.len(), 1);
    assert_eq!(s.scene.obstacles[0].name, "deck");
    assert_eq!(s.scene.safety_margin, 0.2);
    assert_eq!(s.start.q(), [-3.0, 2.0, 0.0, std::f64::consts::FRAC_PI_2]);
    assert_eq!(s.goal.point, [2.0, 4.5]);
    assert_eq!(s.vehicle, Default::default());
    assert_eq!(s.aero, Default::default());
    assert_eq!(s.controller, Default::default());
    assert_eq!(s.sim, Default::default());
    assert_eq!(s.planner, Default::default());
    assert_round_trip(&s);
}

#[test]
fn full_file_loads_and_round_trips() {
    let s = Scenario::load(data!("full.toml")).unwrap();
    assert_eq!(s.name, "bridge");
    assert_eq!(s.scene.obstacles.len(), 2);
    assert_eq!(s.scene.obstacles[1].polygon.len(), 6);
    assert_eq!(s.vehicle.m_a, 4.5);
    assert_eq!(
        s.vehicle.m_b, 0.3,
        "unset vehicle fields keep their default"
    );
    assert!(!s.aero.ceiling && s.aero.ground);
    assert_eq!(s.aero.k2_unit, arslrm::params::LengthUnit::Mm);
    assert_eq!(s.controller.rate_hz, 100.0);
    assert_eq!(s.sim.dt, 0.0005);
    assert_eq!((s.planner.seed, s.planner.iterations), (42, 300));
    assert_eq!(s.vehicle.drivetrain.rho, 1.1);
    assert_eq!(s.vehicle.drivetrain.figure_of_merit, 0.7);
    assert_eq!(
        s.vehicle.drivetrain.rotor_disks, 4,
        "unset drivetrain fields keep their default"
    );
    assert_eq!(s.planner.objective.p_time, 2.0);
    assert_eq!(
        s.planner.objective.energy_model,
        arslrm::params::EnergyModel::MechanicalWork
    );
    assert_eq!(
        (s.planner.ensemble.members, s.planner.ensemble.buffer),
        (4, 0.03)
    );
    assert_round_trip(&s);
}

/// A parse error (syntax, type, unknown or missing key): line and column.
#[track_caller]
fn expect_parse(path: &str, line: usize, column: usize, contains: &str) {
    let e = load_err(path);
    let shown = e.to_string();
    match &e {
        ScenarioError::Parse {
            line: l, column: c, ..
        } => assert_eq!((*l, *c), (line, column), "{shown}"),
        other => panic!("expected a parse error, got {other:?}"),
    }
    assert_eq!(e.field(), None);
    assert_eq!(e.line(), Some(line));
    assert!(
        shown.starts_with(&format!("{path}:{line}:{column}: ")),
        "{shown}"
    );
    assert!(shown.contains(contains), "{shown:?} lacks {contains:?}");
}

/// A semantic error: field path and line.
#[track_caller]
fn expect_invalid(path: &str, field: &str, line: usize, contains: &str) {
    let e = load_err(path);
    let shown = e.to_string();
    assert!(matches!(e, ScenarioError::Invalid { .. }), "{e:?}");
    assert_eq!(e.field(), Some(field), "{shown}");
    assert_eq!(e.line(), Some(line), "{shown}");
    assert!(
        shown.starts_with(&format!("{path}:{line}: {field}: ")),
        "{shown}"
    );
    assert!(shown.contains(contains), "{shown:?} lacks {contains:?}");
}

#[test]
fn parse_errors() {
    expect_parse(data!("bad_syntax.toml"), 14, 8, "expected newline");
    // Bounds a file may not ask for: a hover longer than a flight may record,
    // an edge check that certifies nothing.
    expect_invalid(
        data!("bad_hold_rows.toml"),
        "sim.hold_s",
        24,
        "6000001 steps, more than the 600000 a flight may record",
    );
    expect_invalid(
        data!("bad_resolution_zero.toml"),
        "planner.resolution",
        23,
        "must be in [0.0001, 1], got 0",
    );
    // A file cut short in an entry: the parser itself gives no message.
    expect_parse(
        data!("bad_syntax_at_end.toml"),
        23,
        14,
        "the text ends here, in the middle of an entry",
    );
    expect_parse(
        data!("bad_scheme.toml"),
        19,
        10,
        "sim.scheme: unknown variant `rk5`, expected `rk3` or `rk4`",
    );
    expect_parse(
        data!("bad_unknown_field.toml"),
        3,
        1,
        "unknown field `safety_marign`",
    );
    expect_parse(
        data!("bad_unknown_table.toml"),
        22,
        2,
        "unknown field `plannr`",
    );
    expect_parse(data!("bad_wrong_type.toml"), 20, 13, "invalid type");
    let e = load_err(data!("bad_missing_goal.toml"));
    assert!(matches!(e, ScenarioError::Parse { .. }), "{e:?}");
    assert!(e.to_string().contains("missing field `goal`"), "{e}");
}

#[test]
fn io_error() {
    let e = load_err(data!("does_not_exist.toml"));
    assert!(matches!(e, ScenarioError::Io { .. }), "{e:?}");
    assert!(e.to_string().starts_with("cannot read "), "{e}");
    assert_eq!((e.field(), e.line()), (None, None));
}

#[test]
fn parameter_tables() {
    expect_invalid(
        data!("bad_nan_vehicle.toml"),
        "vehicle.m_a",
        24,
        "must be a finite number, got NaN",
    );
    expect_invalid(
        data!("bad_vehicle_lambda.toml"),
        "vehicle.lambda_b",
        23,
        "must be in [0, 1], got 1.5",
    );
    expect_invalid(
        data!("bad_sim_dt.toml"),
        "sim.dt",
        23,
        "must be in [1e-5, 0.01] s, got 0.02",
    );
    expect_invalid(
        data!("bad_name_path.toml"),
        "name",
        2,
        "it names the output directory",
    );
    expect_invalid(
        data!("bad_goal_at_start.toml"),
        "goal.point",
        19,
        "nothing to plan",
    );
    expect_invalid(
        data!("bad_heavy.toml"),
        "vehicle.m_a",
        23,
        "its rotors give at most",
    );
    expect_invalid(
        data!("bad_uncertainty.toml"),
        "uncertainty.gust_time_s",
        24,
        "must fit in gust_interval_s = 2 s",
    );
    expect_invalid(
        data!("bad_dt_rate.toml"),
        "controller.rate_hz",
        27,
        "not a whole number of sim.dt",
    );
}

#[test]
fn limits_margin_and_obstacles() {
    expect_invalid(
        data!("bad_limits_inverted.toml"),
        "limits.z",
        7,
        "[6, 0] is empty or inverted",
    );
    expect_invalid(
        data!("bad_negative_margin.toml"),
        "safety_margin",
        3,
        "must be >= 0",
    );
    expect_invalid(
        data!("bad_polygon_two_points.toml"),
        "obstacles[1].polygon",
        15,
        "at least 3 distinct points, got 2",
    );
    let path = data!("bad_polygon_self_intersecting.toml");
    expect_invalid(
        path,
        "obstacles[1].polygon",
        15,
        "self-intersecting: edge 0-1 crosses edge 2-3",
    );
    assert_eq!(
        load_err(path).to_string(),
        format!("{path}:15: obstacles[1].polygon: self-intersecting: edge 0-1 crosses edge 2-3")
    );
    expect_invalid(
        data!("bad_polygon_zero_area.toml"),
        "obstacles[0].polygon",
        11,
        "zero area",
    );
    expect_invalid(
        data!("bad_rect_inverted.toml"),
        "obstacles[0].rect.x",
        11,
        "[5, -5] is empty or inverted (need x0 < x1)",
    );
    expect_invalid(
        data!("bad_polygon_and_rect.toml"),
        "obstacles[0]",
        9,
        "not both",
    );
    expect_invalid(data!("bad_no_shape.toml"), "obstacles[0]", 9, "needs a");
    expect_invalid(
        data!("bad_duplicate_name.toml"),
        "obstacles[1].name",
        14,
        "duplicate obstacle name `deck`",
    );
    expect_invalid(
        data!("bad_empty_name.toml"),
        "obstacles[0].name",
        10,
        "must not be empty",
    );
    // Names reach CSV cells, SVG text and the terminal: printable text only.
    for (file, contains) in [
        (data!("bad_obstacle_name_newline.toml"), "U+000A"),
        (data!("bad_obstacle_name_escape.toml"), "U+001B"),
        (data!("bad_obstacle_name_bidi.toml"), "U+202E"),
        (
            data!("bad_obstacle_name_long.toml"),
            "at most 64 characters, got 65",
        ),
    ] {
        expect_invalid(file, "obstacles[1].name", 14, contains);
    }
}

#[test]
fn start_errors() {
    expect_invalid(
        data!("bad_start_inf.toml"),
        "start.q1",
        14,
        "must be a finite number, got -inf",
    );
    expect_invalid(
        data!("bad_start_collision.toml"),
        "start",
        17,
        "in collision: clearance 0.000 m to obstacle `post` is below the safety margin 0.2 m",
    );
    expect_invalid(
        data!("bad_start_outside.toml"),
        "start",
        13,
        "leaves the operational limits: the body box reaches x = -5.300, below limits.x[0] = -5",
    );
}

#[test]
fn goal_errors() {
    expect_invalid(
        data!("bad_goal_nan.toml"),
        "goal.point",
        19,
        "element [0] must be a finite number",
    );
    expect_invalid(
        data!("bad_goal_far.toml"),
        "goal.point",
        19,
        "no collision-free pose within the limits puts the end effector at [10, 4.5]: the arm is 1 m long",
    );
    expect_invalid(
        data!("bad_goal_in_obstacle.toml"),
        "goal.point",
        19,
        "no collision-free pose within the limits puts the end effector at [2, 5.5]",
    );
    expect_invalid(
        data!("bad_goal_tolerance.toml"),
        "goal.tolerance",
        20,
        "must be > 0 m, got -0.05",
    );
}

#[test]
fn the_corpus_of_bad_scenarios() {
    // (file, field, line, what the message must say)
    let invalid = [
        (
            "bad_limits_too_small.toml",
            "start",
            13,
            "leaves the operational limits",
        ),
        (
            "bad_start_in_ceiling_band.toml",
            "start",
            13,
            "is in collision",
        ),
        (
            "bad_uncertainty_mass.toml",
            "uncertainty.mass_rel",
            23,
            "must be in [0, 0.9], got 1.5",
        ),
        (
            "bad_uncertainty_negative_gust.toml",
            "uncertainty.gust_max",
            23,
            "got -1",
        ),
        (
            "bad_ensemble_zero.toml",
            "ensemble.members",
            23,
            "must be in [1, 64]",
        ),
        (
            "bad_ensemble_buffer.toml",
            "ensemble.buffer",
            23,
            "must be in [0, 1] m, got -0.01",
        ),
        (
            "bad_max_iterations.toml",
            "planner.max_iterations",
            23,
            "must be at most 10000000, got 20000000",
        ),
        (
            "bad_ensemble_nominal_buffer.toml",
            "ensemble.nominal_buffer",
            23,
            "must be in [0, 1] m, got 1.5",
        ),
        (
            "bad_ensemble_corners.toml",
            "ensemble.corners",
            23,
            "must be in [0, 64], got 65",
        ),
        ("bad_dt_tiny.toml", "sim.dt", 23, "got 1e-9"),
        // Keys of the earlier [planner] table: refused with their new place.
        (
            "bad_moved_rho.toml",
            "planner.rho",
            24,
            "moved to vehicle.drivetrain.rho",
        ),
        (
            "bad_moved_p1.toml",
            "planner.p1",
            23,
            "moved to objective.p1",
        ),
        (
            "bad_moved_ensemble_buffer.toml",
            "planner.ensemble_buffer",
            23,
            "moved to ensemble.buffer",
        ),
        ("bad_name_absolute.toml", "name", 2, "\"/abs/path\""),
        (
            "bad_goal_huge_tolerance.toml",
            "goal.point",
            19,
            "within 1e308 m",
        ),
        ("bad_thrust_zero.toml", "controller.f_side_max", 23, "> 0 N"),
        ("bad_k1_negative.toml", "aero.k1", 23, "got -6.9"),
    ];
    for (f, field, line, contains) in invalid {
        let path = format!("{}/../../tests/data/{f}", env!("CARGO_MANIFEST_DIR"));
        expect_invalid(&path, field, line, contains);
    }
    // Type errors name the field, in the words of the file format.
    let path = format!(
        "{}/../../tests/data/bad_iterations_nan.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    expect_parse(
        &path,
        23,
        14,
        "planner.iterations: invalid type: floating point `NaN`, expected a whole number >= 0",
    );
    let path = format!(
        "{}/../../tests/data/bad_uncertainty_unknown.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    expect_parse(&path, 23, 1, "unknown field `gust_maxx`");
    // Every bad file of the corpus is refused.
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data");
    let bad: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with("bad_"))
        .collect();
    assert!(bad.len() >= 40, "{} bad files", bad.len());
    for p in bad {
        assert!(Scenario::load(&p).is_err(), "{} loads", p.display());
    }
}
