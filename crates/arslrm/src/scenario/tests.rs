//! Unit tests of the scenario reader.

use super::checks::free_goal_pose;
use super::source::line_column;
use super::*;
use crate::geometry::Footprint;

const MINIMAL: &str = r#"name = "unit"
safety_margin = 0.2

[limits]
x = [-5.0, 5.0]
z = [0.0, 6.0]

[[obstacles]]
name = "deck"
rect = { x = [-5.0, 5.0], z = [5.0, 6.0] }

[start]
q1 = -3.0
q3 = 2.0
q7 = 1.5707963267948966

[goal]
point = [2.0, 4.5]
tolerance = 0.05
"#;

/// MINIMAL with `old` replaced by `new` (which must occur once).
fn edit(old: &str, new: &str) -> String {
    assert_eq!(MINIMAL.matches(old).count(), 1, "{old}");
    MINIMAL.replace(old, new)
}

fn err(text: &str) -> ScenarioError {
    Scenario::from_toml_str(text, "t.toml").expect_err("should fail")
}

#[test]
fn minimal_loads_with_defaults() {
    let s = Scenario::from_toml_str(MINIMAL, "t.toml").unwrap();
    assert_eq!(s.name, "unit");
    assert_eq!(s.scene.obstacles.len(), 1);
    assert_eq!(
        s.scene.obstacles[0].polygon,
        vec![[-5.0, 5.0], [5.0, 5.0], [5.0, 6.0], [-5.0, 6.0]]
    );
    assert_eq!(s.vehicle, VehicleParams::default());
    assert_eq!(s.planner, PlannerConfig::default());
    assert_eq!(s.start.q(), [-3.0, 2.0, 0.0, std::f64::consts::FRAC_PI_2]);
    assert!(!s
        .scene
        .is_collision(&Footprint::new(&s.vehicle, &s.start.q())));
}

#[test]
fn round_trip() {
    let s = Scenario::from_toml_str(MINIMAL, "t.toml").unwrap();
    let text = s.to_toml_string();
    let back = Scenario::from_toml_str(&text, "resolved.toml").unwrap();
    assert_eq!(format!("{s:?}"), format!("{back:?}"));
    assert_eq!(back.to_toml_string(), text);
}

#[test]
fn display_formats() {
    let e = err(&edit("x = [-5.0, 5.0]\nz", "x = [5.0, -5.0]\nz"));
    assert_eq!(e.field(), Some("limits.x"));
    assert_eq!(e.line(), Some(5));
    assert!(
        e.to_string()
            .starts_with("t.toml:5: limits.x: [5, -5] is empty"),
        "{e}"
    );
    let e = err(&edit("safety_margin = 0.2", "safety_margin = 0.2.5"));
    assert!(matches!(e, ScenarioError::Parse { line: 2, .. }), "{e:?}");
    assert!(e.to_string().starts_with("t.toml:2:"), "{e}");
    let e = ScenarioError::Invalid {
        origin: "a.toml".into(),
        field: "f".into(),
        line: None,
        message: "m".into(),
    };
    assert_eq!(e.to_string(), "a.toml: f: m");
}

#[test]
fn line_column_counts_characters() {
    assert_eq!(line_column("ab\ncé\nx", 0), (1, 1));
    assert_eq!(line_column("ab\ncé\nx", 3), (2, 1));
    assert_eq!(line_column("ab\ncé\nx", 7), (3, 1));
    assert_eq!(line_column("ab\ncé\nx", 6), (2, 3));
}

#[test]
fn unknown_and_missing_keys_are_parse_errors() {
    let e = err(&edit(
        "tolerance = 0.05",
        "tolerance = 0.05\ntolerence = 0.1",
    ));
    assert_eq!(e.line(), Some(20), "{e}");
    assert!(e.to_string().contains("tolerence"), "{e}");
    let e = err(&edit("q7 = 1.5707963267948966\n", ""));
    assert!(matches!(e, ScenarioError::Parse { .. }), "{e}");
    assert!(e.to_string().contains("q7"), "{e}");
    let e = err(&edit("[goal]", "[vehicle]\nm_a = \"five\"\n\n[goal]"));
    assert_eq!(e.line(), Some(18), "{e}");
}

#[test]
fn non_finite_numbers_name_the_field() {
    let e = err(&edit("q3 = 2.0", "q3 = nan"));
    assert_eq!((e.field(), e.line()), (Some("start.q3"), Some(14)));
    let e = err(&edit("point = [2.0, 4.5]", "point = [2.0, -inf]"));
    assert_eq!((e.field(), e.line()), (Some("goal.point"), Some(18)));
    assert!(e.to_string().contains("element [1]"), "{e}");
    let e = err(&edit("z = [5.0, 6.0]", "z = [5.0, inf]"));
    assert_eq!(
        (e.field(), e.line()),
        (Some("obstacles[0].rect.z"), Some(10))
    );
    let e = err(&edit(
        "rect = { x = [-5.0, 5.0], z = [5.0, 6.0] }",
        "polygon = [\n  [-5.0, 5.0],\n  [5.0, nan],\n  [0.0, 6.0],\n]",
    ));
    assert_eq!(
        (e.field(), e.line()),
        (Some("obstacles[0].polygon"), Some(12))
    );
    assert!(e.to_string().contains("element [1][1]"), "{e}");
}

#[test]
fn params_checks_are_prefixed() {
    let e = err(&format!("{MINIMAL}\n[aero]\nk1 = -1.0\n"));
    assert_eq!((e.field(), e.line()), (Some("aero.k1"), Some(22)));
    let e = err(&format!("{MINIMAL}\n[planner]\niterations = 0\n"));
    assert_eq!(
        (e.field(), e.line()),
        (Some("planner.iterations"), Some(22))
    );
    let e = err(&format!("{MINIMAL}\n[vehicle]\nm_a = 5.0\nd1 = 0.0\n"));
    assert_eq!((e.field(), e.line()), (Some("vehicle.d1"), Some(23)));
    let e = err(&format!(
        "{MINIMAL}\n[vehicle.drivetrain]\nrotor_disks = 0\n"
    ));
    assert_eq!(
        (e.field(), e.line()),
        (Some("vehicle.drivetrain.rotor_disks"), Some(22))
    );
    let e = err(&format!("{MINIMAL}\n[objective]\np1 = 0.0\np2 = 0.0\n"));
    assert_eq!((e.field(), e.line()), (Some("objective.p1"), Some(22)));
    let e = err(&format!("{MINIMAL}\n[ensemble]\nmembers = 65\n"));
    assert_eq!((e.field(), e.line()), (Some("ensemble.members"), Some(22)));
}

#[test]
fn a_moved_planner_key_names_its_new_place() {
    for (old, new) in crate::params::MOVED_PLANNER_KEYS {
        let value = if old == "energy_model" {
            "\"rotor_power\""
        } else {
            "1"
        };
        let e = err(&format!(
            "{MINIMAL}\n[planner]\niterations = 300\n{old} = {value}\n"
        ));
        assert_eq!(e.field(), Some(format!("planner.{old}").as_str()), "{e}");
        assert_eq!(e.line(), Some(23), "{e}");
        assert!(
            e.to_string()
                .ends_with(&format!(": planner.{old}: moved to {new}")),
            "{e}"
        );
        // The new place reads the key (with a valid value).
        let (table, key) = new.rsplit_once('.').unwrap();
        let ok = format!("{MINIMAL}\n[{table}]\n{key} = {value}\n");
        if !matches!(old, "p1" | "p_time" | "ensemble_buffer") {
            continue; // 1 is out of range for most; the format page checks the rest
        }
        Scenario::from_toml_str(&ok, "t").unwrap();
    }
    // An inline table, and the first moved key in file order.
    let e = err(&format!(
        "planner = {{ seed = 2, p2 = 1.0, rho = 1.0 }}\n{MINIMAL}"
    ));
    assert_eq!((e.field(), e.line()), (Some("planner.p2"), Some(1)), "{e}");
    // A sweep's change is refused the same way, without a line.
    let s = Scenario::from_toml_str(MINIMAL, "t").unwrap();
    let e = s
        .with_changes(&[("planner.p1".into(), toml::Value::Float(2.0))], "sweep")
        .unwrap_err();
    assert_eq!(e.to_string(), "sweep: planner.p1: moved to objective.p1");
}

#[test]
fn dt_must_divide_the_controller_period() {
    let e = err(&format!("{MINIMAL}\n[sim]\ndt = 0.0015\n"));
    assert_eq!(e.field(), Some("controller.rate_hz"));
    assert_eq!(e.line(), Some(22), "no [controller]: points at sim.dt");
    let ok = format!("{MINIMAL}\n[sim]\ndt = 0.0005\n[controller]\nrate_hz = 400.0\n");
    assert!(Scenario::from_toml_str(&ok, "t").is_ok());
    let ok = format!("{MINIMAL}\n[sim]\ndt = 0.002\n[controller]\nrate_hz = 100.0\n");
    assert!(Scenario::from_toml_str(&ok, "t").is_ok());
    let e = err(&format!("{MINIMAL}\n[controller]\nrate_hz = 3000.0\n"));
    assert_eq!(
        (e.field(), e.line()),
        (Some("controller.rate_hz"), Some(22))
    );
}

#[test]
fn obstacle_shapes() {
    let e = err(&edit(
        "rect = { x = [-5.0, 5.0], z",
        "rect = { x = [5.0, 5.0], z",
    ));
    assert_eq!(
        (e.field(), e.line()),
        (Some("obstacles[0].rect.x"), Some(10))
    );
    let e = err(&edit(
        "rect = {",
        "polygon = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]\nrect = {",
    ));
    assert_eq!((e.field(), e.line()), (Some("obstacles[0]"), Some(8)));
    let e = err(&edit("rect = { x = [-5.0, 5.0], z = [5.0, 6.0] }\n", ""));
    assert_eq!((e.field(), e.line()), (Some("obstacles[0]"), Some(8)));
    let e = err(&edit(
        "rect = { x = [-5.0, 5.0], z = [5.0, 6.0] }",
        "polygon = [[1.0, 1.0], [1.0, 1.0], [2.0, 1.0], [1.0, 2.0]]",
    ));
    assert_eq!(
        (e.field(), e.line()),
        (Some("obstacles[0].polygon"), Some(10))
    );
    assert!(e.to_string().contains("coincide"), "{e}");
    let e = err(&edit(
        "rect = { x = [-5.0, 5.0], z = [5.0, 6.0] }",
        "polygon = [[1.0, 1.0], [2.0, 1.0], [3.0, 1.0]]",
    ));
    assert!(e.to_string().contains("zero area"), "{e}");
    // Inline array of inline tables works too (before any table header).
    let text = edit(
        "[[obstacles]]\nname = \"deck\"\nrect = { x = [-5.0, 5.0], z = [5.0, 6.0] }\n",
        "",
    )
    .replace(
        "safety_margin = 0.2\n",
        "safety_margin = 0.2\nobstacles = [\n  { name = \"a\", rect = { x = [-5.0, 5.0], z = [5.0, 6.0] } },\n  { name = \"\", rect = { x = [0.0, 1.0], z = [0.0, 0.1] } },\n]\n",
    );
    let e = err(&text);
    assert_eq!((e.field(), e.line()), (Some("obstacles[1].name"), Some(5)));
}

#[test]
fn duplicate_names_and_margin() {
    let e = err(&edit(
        "[start]",
        "[[obstacles]]\nname = \"deck\"\nrect = { x = [-5.0, -4.0], z = [0.0, 0.1] }\n\n[start]",
    ));
    assert_eq!((e.field(), e.line()), (Some("obstacles[1].name"), Some(13)));
    let e = err(&edit("safety_margin = 0.2", "safety_margin = -0.1"));
    assert_eq!((e.field(), e.line()), (Some("safety_margin"), Some(2)));
}

#[test]
fn start_must_be_free_and_inside() {
    // Arm hanging down from z = 0.5 reaches z = -0.5.
    let e = err(&edit("q3 = 2.0", "q3 = 0.5"));
    assert_eq!((e.field(), e.line()), (Some("start"), Some(12)));
    assert!(
        e.to_string()
            .contains("end effector reaches z = -0.500, below limits.z[0] = 0"),
        "{e}"
    );
    // Box top at 4.9 is 0.1 below the deck.
    let e = err(&edit("q3 = 2.0", "q3 = 4.7"));
    assert_eq!(e.field(), Some("start"));
    assert!(
        e.to_string()
            .contains("clearance 0.100 m to obstacle `deck`"),
        "{e}"
    );
}

#[test]
fn goal_checks() {
    let e = err(&edit("tolerance = 0.05", "tolerance = 0.0"));
    assert_eq!((e.field(), e.line()), (Some("goal.tolerance"), Some(19)));
    // Inside the deck.
    let e = err(&edit("point = [2.0, 4.5]", "point = [2.0, 5.5]"));
    assert_eq!((e.field(), e.line()), (Some("goal.point"), Some(18)));
    assert!(e.to_string().contains("the arm is 1 m long"), "{e}");
    // Just below the deck by less than the margin, but the tolerance reaches free space.
    let e = err(&edit("point = [2.0, 4.5]", "point = [2.0, 4.85]"));
    assert_eq!(e.field(), Some("goal.point"));
    let ok = edit("point = [2.0, 4.5]", "point = [2.0, 4.85]")
        .replace("tolerance = 0.05", "tolerance = 0.1");
    let s = Scenario::from_toml_str(&ok, "t").unwrap();
    let q = free_goal_pose(&s.scene, &s.vehicle, &s.goal).unwrap();
    let ee = crate::geometry::end_effector(&s.vehicle, &q);
    assert!((ee[0] - 2.0).hypot(ee[1] - 4.85) <= 0.1);
}

#[test]
fn module_doc_example_is_valid() {
    let text: String = include_str!("mod.rs")
        .lines()
        .skip_while(|l| *l != "//! ```toml")
        .skip(1)
        .take_while(|l| *l != "//! ```")
        .map(|l| format!("{}\n", l.trim_start_matches("//!").trim_start()))
        .collect();
    assert!(text.contains("[goal]"), "{text}");
    let s = Scenario::from_toml_str(&text, "doc").unwrap();
    assert_eq!(s.scene.obstacles.len(), 2);
}

#[test]
fn io_error() {
    let e = Scenario::load("/nonexistent/x.toml").unwrap_err();
    assert!(
        e.to_string()
            .starts_with("cannot read /nonexistent/x.toml: "),
        "{e}"
    );
    assert_eq!((e.field(), e.line()), (None, None));
}

#[test]
fn names_that_are_not_one_plain_path_component_are_refused() {
    for bad in [
        "",
        "../../escaped",
        "/abs/path",
        ".hidden",
        " lead",
        "x/y",
        "tab\t",
    ] {
        let e = err(&edit(r#"name = "unit""#, &format!("name = {bad:?}")));
        assert_eq!(e.field(), Some("name"), "{bad:?}: {e}");
        assert_eq!(e.line(), Some(1), "{bad:?}");
    }
    assert!(Scenario::from_toml_str(
        &edit(r#"name = "unit""#, r#"name = "bridge 2.v1_a-x""#),
        "t"
    )
    .is_ok());
}

#[test]
fn polygons_are_bounded_and_steps_not_too_small() {
    // A 2000-vertex circle: refused at once, before the quadratic checks.
    let pts: Vec<String> = (0..2000)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / 2000.0;
            format!("[{}, {}]", 0.5 * a.cos(), 3.0 + 0.5 * a.sin())
        })
        .collect();
    let text = format!(
        "{MINIMAL}\n[[obstacles]]\nname = \"disk\"\npolygon = [{}]\n",
        pts.join(", ")
    );
    let e = err(&text);
    assert_eq!(e.field(), Some("obstacles[1].polygon"), "{e}");
    assert!(e.to_string().contains("at most 1024 vertices"), "{e}");
    let e = err(&format!("{MINIMAL}\n[sim]\ndt = 1e-9\n"));
    assert_eq!(e.field(), Some("sim.dt"), "{e}");
    assert!(e.to_string().contains("1e-9"), "{e}");
}

#[test]
fn with_changes_sets_dotted_fields_and_validates_them_again() {
    let s = Scenario::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/bridge.toml"
    ))
    .unwrap();
    let set = |k: &str, v: toml::Value| vec![(k.to_string(), v)];
    let c = s
        .with_changes(
            &[
                ("safety_margin".into(), toml::Value::Float(0.25)),
                ("aero.k1".into(), toml::Value::Float(6.0)),
                ("planner.iterations".into(), toml::Value::Integer(900)),
            ],
            "sweep",
        )
        .unwrap();
    assert_eq!(c.scene.safety_margin, 0.25);
    assert_eq!(c.aero.k1, 6.0);
    assert_eq!(c.planner.iterations, 900);
    // Everything else is the scenario's own.
    let back = c
        .with_changes(
            &[
                (
                    "safety_margin".into(),
                    toml::Value::Float(s.scene.safety_margin),
                ),
                ("aero.k1".into(), toml::Value::Float(s.aero.k1)),
                (
                    "planner.iterations".into(),
                    toml::Value::Integer(s.planner.iterations as i64),
                ),
            ],
            "sweep",
        )
        .unwrap();
    assert_eq!(back.to_toml_string(), s.to_toml_string());
    // A bad value, an unknown field, a missing table, a table in place of a value.
    let e = s
        .with_changes(&set("aero.k1", toml::Value::Float(-1.0)), "sweep")
        .unwrap_err();
    assert_eq!(e.field(), Some("aero.k1"), "{e}");
    assert!(e.to_string().starts_with("sweep:"), "{e}");
    let e = s
        .with_changes(&set("aero.k9", toml::Value::Float(1.0)), "sweep")
        .unwrap_err();
    assert!(e.to_string().contains("k9"), "{e}");
    let e = s
        .with_changes(&set("nope.k1", toml::Value::Float(1.0)), "sweep")
        .unwrap_err();
    assert_eq!(e.field(), Some("nope"), "{e}");
    let e = s
        .with_changes(&set("aero", toml::Value::Float(1.0)), "sweep")
        .unwrap_err();
    assert_eq!(e.field(), Some("aero"), "{e}");
    let e = s
        .with_changes(&set("aero..k1", toml::Value::Float(1.0)), "sweep")
        .unwrap_err();
    assert_eq!(e.field(), Some("aero..k1"), "{e}");
    let e = s
        .with_changes(&set("safety_margin.x", toml::Value::Float(1.0)), "sweep")
        .unwrap_err();
    assert_eq!(e.field(), Some("safety_margin"), "{e}");
    // The text the changes are read through is not the user's: errors name
    // the field, never a line of it.
    for (key, value, field) in [
        ("aero.k9", toml::Value::Float(1.0), "aero.k9"),
        (
            "planner.iterations",
            toml::Value::Float(300.0),
            "planner.iterations",
        ),
        ("planner.smooth", toml::Value::Integer(1), "planner.smooth"),
        ("sim.dt", toml::Value::Float(-1.0), "sim.dt"),
    ] {
        let e = s.with_changes(&set(key, value), "sweep").unwrap_err();
        assert_eq!(e.field(), Some(field), "{e}");
        assert!(e.to_string().starts_with("sweep: "), "no line: {e}");
    }
}

#[test]
fn a_field_is_named_from_its_line_in_toml_s_own_text() {
    let text = "name = \"x\"\n[aero]\nk1 = 1.0\n\n[[obstacles]]\nname = \"a\"\n\n[[obstacles]]\nname = \"b\"\nrect = { x = [0.0, 1.0] }\n[sim]\n";
    assert_eq!(super::field_at_line(text, 1), "name");
    assert_eq!(super::field_at_line(text, 3), "aero.k1");
    assert_eq!(super::field_at_line(text, 6), "obstacles[0].name");
    assert_eq!(super::field_at_line(text, 10), "obstacles[1].rect");
    assert_eq!(super::field_at_line(text, 11), "sim");
}
