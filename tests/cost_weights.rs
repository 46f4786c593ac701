//! Fig. 10: the weights p1 (UAV energy) and p2 (arm energy) decide which
//! subsystem moves. The goal can be reached by rotating the arm alone or by
//! flying the UAV alone (or a mix); p1 ≫ p2 must favour the arm, p2 ≫ p1 the UAV.
//!
//! With the rotor-power energy model the UAV's energy is mostly hover power
//! (≈ 650 W electrical, so ≈ 2 kJ for this few-second motion) while the arm's
//! motor energy is a few joules; the arm's travel is priced at the hover
//! energy of its time at `w_max` (`objective.arm_travel_weight`, 816 J/rad), so
//! the two subsystems weigh comparable amounts and weights of 10 : 1 each way
//! show Fig. 10's trade-off (10^4 : 1 was needed before the travel price).

use arslrm::{Hooks, PlanRequest, PlannerKind, Scenario};

const SCENE: &str = r#"
name = "open"
safety_margin = 0.1
[limits]
x = [-4.0, 4.0]
z = [-4.0, 4.0]
[start]
q1 = 0.0
q3 = 0.0
q7 = 1.5707963267948966   # arm hanging down, end effector at (0, -1)
[goal]
point = [1.0, 0.0]        # reachable by raising the arm to horizontal
tolerance = 0.1
[sim]
hold_s = 0.0
[planner]
iterations = 2500
seed = 3
[objective]
p_time = 0.5
"#;

fn run(p1: f64, p2: f64) -> (f64, f64) {
    let mut scn = Scenario::from_toml_str(SCENE, "open").unwrap();
    scn.planner.objective.p1 = p1;
    scn.planner.objective.p2 = p2;
    let mut req = PlanRequest::new(scn, PlannerKind::MpArm);
    req.execute = false;
    let r = req.run(&Hooks::default()).unwrap().plan;
    let w = &r.waypoints;
    let uav: f64 = w
        .windows(2)
        .map(|p| (p[1][0] - p[0][0]).hypot(p[1][1] - p[0][1]))
        .sum();
    let arm: f64 = w
        .windows(2)
        .map(|p| arslrm::angles::wrap_angle(p[1][2] - p[0][2]).abs())
        .sum();
    (uav, arm)
}

#[test]
fn uav_weight_moves_the_arm_and_arm_weight_moves_the_uav() {
    let (uav_a, arm_a) = run(10.0, 1.0);
    let (uav_b, arm_b) = run(1.0, 10.0);
    // Visibly: a fifth more UAV path one way, twice the arm turn the other.
    assert!(
        uav_a * 1.2 < uav_b,
        "p1 >> p2 should move the UAV less: {uav_a} vs {uav_b}"
    );
    assert!(
        arm_a > 2.0 * arm_b,
        "p1 >> p2 should move the arm more: {arm_a} vs {arm_b}"
    );
}
