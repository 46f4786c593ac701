//! The meaning of a scenario: everything a well-formed file can still get
//! wrong, each error naming the field and its line.

use super::raw::RawScenario;
use super::source::{non_finite_in_table, Source};
use super::{Goal, Scenario, ScenarioError, MAX_MAP_NODES};
use crate::error::{num, num_p};
use crate::geometry::Footprint;
use crate::math;
use crate::params::controller_steps;
use crate::params::VehicleParams;
use crate::scene::{check_interval, Limits, Obstacle, Scene};

/// Number of samples of the arm direction when looking for a goal pose.
const GOAL_ANGLE_SAMPLES: usize = 720;

/// A level (pitch 0) configuration whose end effector is within the goal
/// tolerance and whose footprint is inside the limits and collision-free.
pub(super) fn free_goal_pose(
    scene: &Scene,
    vehicle: &VehicleParams,
    goal: &Goal,
) -> Option<[f64; 4]> {
    let mut targets = vec![goal.point];
    for radius in [0.5, 0.95] {
        for k in 0..8 {
            let a = k as f64 * std::f64::consts::FRAC_PI_4;
            let r = radius * goal.tolerance;
            targets.push([
                goal.point[0] + r * math::cos(a),
                goal.point[1] + r * math::sin(a),
            ]);
        }
    }
    for target in targets {
        for i in 0..GOAL_ANGLE_SAMPLES {
            let th = std::f64::consts::TAU * i as f64 / GOAL_ANGLE_SAMPLES as f64;
            let (s, c) = math::sin_cos(th);
            let q = [
                target[0] - vehicle.l_b * c,
                target[1] + vehicle.l_b * s,
                0.0,
                th,
            ];
            if !scene.is_collision(&Footprint::new(vehicle, &q)) {
                return Some(q);
            }
        }
    }
    None
}

/// Describes the worst way a footprint leaves the limits, if it does.
fn limit_violation(limits: &Limits, fp: &Footprint) -> Option<String> {
    let [c0, c1, c2, c3] = fp.corners();
    let points = [
        ("end effector", fp.tip),
        ("body box", c0),
        ("body box", c1),
        ("body box", c2),
        ("body box", c3),
    ];
    let mut worst: Option<(f64, String)> = None;
    for (part, p) in points {
        for (axis, k, range) in [("x", 0, limits.x), ("z", 1, limits.z)] {
            let candidates = [
                (
                    range[0] - p[k],
                    format!("below limits.{axis}[0] = {}", num(range[0])),
                ),
                (
                    p[k] - range[1],
                    format!("above limits.{axis}[1] = {}", num(range[1])),
                ),
            ];
            for (excess, side) in candidates {
                if excess > 0.0 && worst.as_ref().is_none_or(|(w, _)| excess > *w) {
                    worst = Some((
                        excess,
                        format!("the {part} reaches {axis} = {}, {side}", num_p(p[k], 3)),
                    ));
                }
            }
        }
    }
    worst.map(|(_, m)| m)
}

fn obstacle_name(scene: &Scene, index: Option<usize>) -> String {
    index
        .and_then(|i| scene.obstacles.get(i))
        .map_or_else(|| "?".to_string(), |o| format!("`{}`", o.name))
}

/// Reads the file's structure into a validated [`Scenario`].
pub(super) fn build(raw: RawScenario, src: &Source<'_>) -> Result<Scenario, ScenarioError> {
    // Any NaN or infinity anywhere (TOML allows `nan` and `inf`).
    if let Some((field, span, message)) = non_finite_in_table(src.doc.as_table(), "") {
        return Err(src.invalid_at(field, span, message));
    }

    // The parameter tables' own checks.
    let checks = [
        ("vehicle", raw.vehicle.validate()),
        ("aero", raw.aero.validate()),
        ("controller", raw.controller.validate()),
        ("sim", raw.sim.validate()),
        ("planner", raw.planner.validate_search()),
        ("objective", raw.objective.validate()),
        ("ensemble", raw.ensemble.validate()),
        ("uncertainty", raw.uncertainty.validate()),
        ("frame", raw.frame.validate()),
    ];
    for (table, result) in checks {
        result.map_err(|e| src.field_error(e.within(table)))?;
    }
    // The controller period must be a whole number of simulation steps (no
    // [controller] table: the line of sim.dt).
    controller_steps(&raw.controller, &raw.sim).map_err(|e| {
        let line = src.line_of(&e.field).or_else(|| src.line_of("sim.dt"));
        src.with_line(e, line)
    })?;

    // The inspection hover alone must fit in a recorded flight.
    let hold_rows = (raw.sim.hold_s / raw.sim.dt).round() + 1.0;
    let max_rows = crate::params::MAX_FLIGHT_ROWS;
    if hold_rows > max_rows as f64 {
        return Err(src.invalid(
            "sim.hold_s",
            format!(
                "{} s at sim.dt = {} s is {hold_rows} steps, more than the {max_rows} a flight may record",
                num(raw.sim.hold_s),
                num(raw.sim.dt)
            ),
        ));
    }
    // The name becomes a directory name under out/: keep it one plain component.
    let name_ok = !raw.name.is_empty()
        && raw.name.len() <= 64
        && !raw.name.starts_with(['.', ' '])
        && !raw.name.ends_with(' ')
        && raw
            .name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.' | ' '));
    if !name_ok {
        return Err(src.invalid(
            "name",
            format!(
                "must be 1-64 letters, digits, spaces, '-', '_' or '.', not starting with '.' or a space (it names the output directory), got {:?}",
                raw.name
            ),
        ));
    }
    // The rotors must lift the vehicle with room to control it.
    let weight = raw.vehicle.total_mass() * raw.vehicle.g;
    let thrust = 2.0 * raw.controller.f_side_max;
    if weight >= 0.9 * thrust {
        return Err(src.invalid(
            "vehicle.m_a",
            format!(
                "the vehicle weighs {weight:.4e} N, but its rotors give at most 2 × controller.f_side_max = {} N \
                 (hover must leave at least 10 % of the thrust for control)",
                num(thrust)
            ),
        ));
    }

    // Limits, margin and obstacles: the scene checks them.
    raw.limits
        .validate()
        .map_err(|e| src.field_error(e.within("limits")))?;
    // The τ-map covers the limits: keep it to a sane size (memory and build time).
    let h = raw.aero.map_resolution;
    let nodes = ((raw.limits.x[1] - raw.limits.x[0]) / h + 2.0)
        * ((raw.limits.z[1] - raw.limits.z[0]) / h + 2.0);
    if nodes > MAX_MAP_NODES {
        // The line of map_resolution, or of the limits when it is not written.
        let line = src
            .line_of("aero.map_resolution")
            .or_else(|| src.line_of("limits.x"));
        let e = crate::error::FieldError::new(
            "aero.map_resolution",
            format!(
                "the τ-map over limits {:?} × {:?} at {h} m would have {nodes:.3e} nodes (at most {}): \
                 coarsen aero.map_resolution or shrink the limits",
                raw.limits.x,
                raw.limits.z,
                MAX_MAP_NODES as u64
            ),
        );
        return Err(src.with_line(e, line));
    }
    let mut obstacles = Vec::with_capacity(raw.obstacles.len());
    for (i, ob) in raw.obstacles.into_iter().enumerate() {
        let base = format!("obstacles[{i}]");
        let polygon = match (ob.polygon, ob.rect) {
            (Some(_), Some(_)) => {
                return Err(src.invalid(base, "give either `polygon` or `rect`, not both"))
            }
            (None, None) => {
                return Err(src.invalid(base, "needs a `polygon` or a `rect`"));
            }
            (Some(polygon), None) => polygon,
            (None, Some(rect)) => {
                check_interval(&format!("{base}.rect.x"), rect.x, "x0 < x1")
                    .and_then(|()| check_interval(&format!("{base}.rect.z"), rect.z, "z0 < z1"))
                    .map_err(|e| src.field_error(e))?;
                let ([x0, x1], [z0, z1]) = (rect.x, rect.z);
                vec![[x0, z0], [x1, z0], [x1, z1], [x0, z1]]
            }
        };
        obstacles.push(Obstacle {
            name: ob.name,
            polygon,
        });
    }
    let scene =
        Scene::new(raw.limits, obstacles, raw.safety_margin).map_err(|e| src.field_error(e))?;

    let goal = raw.goal;
    goal.validate()
        .map_err(|e| src.field_error(e.within("goal")))?;

    // Start pose: inside the limits and collision-free.
    let start = raw.start;
    let vehicle = raw.vehicle;
    let fp = Footprint::new(&vehicle, &start.q());
    let check = scene.check(&fp);
    let pose = format!(
        "(q1, q3, q7) = ({}, {}, {})",
        num(start.q1),
        num(start.q3),
        num(start.q7)
    );
    if check.limit_slack < 0.0 {
        let how = limit_violation(&scene.limits, &fp).unwrap_or_default();
        return Err(src.invalid(
            "start",
            format!("the start pose {pose} leaves the operational limits: {how}"),
        ));
    }
    if check.clearance.distance < scene.safety_margin {
        return Err(src.invalid(
            "start",
            format!(
                "the start pose {pose} is in collision: clearance {} m to obstacle {} is below the safety margin {} m",
                num_p(check.clearance.distance, 3),
                obstacle_name(&scene, check.clearance.obstacle),
                num(scene.safety_margin)
            ),
        ));
    }

    // Goal: not already reached at the start (there would be nothing to plan).
    if goal.reached_by(fp.tip) {
        return Err(src.invalid(
            "goal.point",
            format!(
                "the start pose {pose} already puts the end effector within {} m of [{}, {}]: nothing to plan",
                num(goal.tolerance),
                num(goal.point[0]),
                num(goal.point[1])
            ),
        ));
    }

    // Goal: some level pose reaches it.
    if free_goal_pose(&scene, &vehicle, &goal).is_none() {
        return Err(src.invalid(
            "goal.point",
            format!(
                "no collision-free pose within the limits puts the end effector at [{}, {}]: the arm is {} m long \
                 (pitch 0, tolerance {} m, safety margin {} m)",
                num(goal.point[0]),
                num(goal.point[1]),
                num(vehicle.l_b),
                num(goal.tolerance),
                num(scene.safety_margin)
            ),
        ));
    }

    Ok(Scenario {
        name: raw.name,
        scene,
        start,
        goal,
        vehicle,
        aero: raw.aero,
        controller: raw.controller,
        sim: raw.sim,
        planner: crate::params::PlannerConfig {
            objective: raw.objective,
            ensemble: raw.ensemble,
            ..raw.planner
        },
        uncertainty: raw.uncertainty,
        frame: raw.frame,
    })
}
