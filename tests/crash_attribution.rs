//! Crash attribution (section 6.4): a crash with aerodynamics is
//! *aerodynamic* when the same reference flown without aerodynamics is
//! clear, *dynamic* otherwise, and the report names the part that hit.

use arslrm::plan::CrashKind;
use arslrm::scene::VehiclePart;
use arslrm::{FlightRequest, Scenario, World};

/// A deck (soffit at z = 6) over x < 0, a pillar at x ∈ [4, 5], open ground.
fn scene() -> Scenario {
    Scenario::from_toml_str(
        r#"
name = "attribution"
safety_margin = 0.1
[limits]
x = [-8.0, 8.0]
z = [0.0, 9.0]
[[obstacles]]
name = "deck"
rect = { x = [-10.0, 0.0], z = [6.0, 7.0] }
[[obstacles]]
name = "pillar"
rect = { x = [4.0, 5.0], z = [0.0, 6.0] }
[start]
q1 = 2.0
q3 = 3.0
q7 = 1.5707963267948966
[goal]
point = [-2.0, 2.0]
tolerance = 0.2
"#,
        "attribution.toml",
    )
    .unwrap()
}

fn fly(scn: &Scenario, waypoints: Vec<[f64; 3]>, aero: bool) -> arslrm::Execution {
    let world = World::new(scn).unwrap();
    let req = FlightRequest {
        waypoints,
        durations: Some(vec![8.0]),
        aero,
        hold_s: Some(4.0),
    };
    req.run(scn, &world, None).unwrap()
}

#[test]
fn a_pass_close_under_the_deck_is_an_aerodynamic_crash_of_a_rotor() {
    let scn = scene();
    // Rotor centres (and the box top) 0.25 m under the soffit: clear by 0.15 m
    // of the 0.1 m margin if tracked exactly, but inside the band where the
    // ceiling effect pulls the height loop up.
    let z = 6.0 - 0.2 - 0.25;
    let wps = vec![
        [2.0, z, std::f64::consts::FRAC_PI_2],
        [-4.0, z, std::f64::consts::FRAC_PI_2],
    ];
    let dry = fly(&scn, wps.clone(), false);
    assert!(
        !dry.collided,
        "without aerodynamics it tracks: {}",
        dry.verdict()
    );
    let wet = fly(&scn, wps, true);
    assert!(wet.collided, "the ceiling effect pulls it into the deck");
    let c = wet.crash.expect("a crash with aerodynamics is attributed");
    assert_eq!(c.kind, CrashKind::Aerodynamic, "{}", c.line());
    assert!(
        matches!(c.part, VehiclePart::LeftRotor | VehiclePart::RightRotor),
        "{c:?}"
    );
    assert_eq!(c.obstacle.as_deref(), Some("deck"));
    let gap = c
        .rotor_gap_above
        .iter()
        .flatten()
        .fold(f64::INFINITY, |a, &g| a.min(g));
    assert!(gap < 0.25, "pulled up from 0.25 m: {gap}");
    assert!(c.tau.iter().any(|&t| t > 1.0), "{c:?}");
    assert_eq!(c.no_aero_violation_t, None);
}

#[test]
fn flying_into_the_pillar_is_a_dynamic_crash() {
    let scn = scene();
    let wps = vec![
        [2.0, 3.0, std::f64::consts::FRAC_PI_2],
        [6.5, 3.0, std::f64::consts::FRAC_PI_2],
    ];
    let wet = fly(&scn, wps, true);
    let c = wet.crash.expect("it crashes");
    assert_eq!(c.kind, CrashKind::Dynamic, "{}", c.line());
    assert_eq!(c.obstacle.as_deref(), Some("pillar"));
    // Level and the arm hanging down: the box's right side meets the pillar first.
    assert!(
        matches!(c.part, VehiclePart::Body | VehiclePart::RightRotor),
        "{c:?}"
    );
    assert!(c.no_aero_violation_t.is_some());
}

#[test]
fn clear_flights_and_flights_without_aerodynamics_carry_no_crash() {
    let scn = scene();
    let wps = vec![[2.0, 3.0, std::f64::consts::FRAC_PI_2], [1.0, 3.5, 1.0]];
    let e = fly(&scn, wps.clone(), true);
    assert!(!e.collided && e.crash.is_none());
    let wps = vec![
        [2.0, 3.0, std::f64::consts::FRAC_PI_2],
        [6.5, 3.0, std::f64::consts::FRAC_PI_2],
    ];
    let e = fly(&scn, wps, false);
    assert!(e.collided && e.crash.is_none());
}
