//! The MCAP formats: PX4 setpoints as ROS 2 messages, and the `ros2` file —
//! the UAV's and the arm's trajectories as `trajectory_msgs` and a Foxglove
//! scene of the validated flight (obstacles extruded along the plane's
//! normal, the vehicle to scale, the planned and flown paths, τ as colour).
//! Everything is in ENU, frame `map`.

use super::ros2::msgs::{
    Color, CubePrimitive, CylinderPrimitive, Duration, Header, JointTrajectory,
    JointTrajectoryPoint, LinePrimitive, MultiDofJointTrajectory, MultiDofJointTrajectoryPoint,
    Point, Pose, Quaternion, SceneEntity, SceneUpdate, SpherePrimitive, Time, TrajectorySetpoint,
    Transform, TriangleListPrimitive, Twist, Vector3,
};
use super::ros2::{McapOut, Ros2Error};
use super::{Export, Row};
use crate::frame::{WorldFrame, V3};
use crate::geometry::{end_effector, rotor_positions, P2};
use crate::params::Facing;

/// Topic of the UAV's trajectory (`trajectory_msgs/msg/MultiDOFJointTrajectory`).
pub const TOPIC_UAV: &str = "/arslrm/uav_trajectory";
/// Topic of the arm's trajectory (`trajectory_msgs/msg/JointTrajectory`).
pub const TOPIC_ARM: &str = "/arslrm/arm_trajectory";
/// Topic of the static scene: obstacles and paths (`foxglove_msgs/msg/SceneUpdate`).
pub const TOPIC_SCENE: &str = "/arslrm/scene";
/// Topic of the vehicle at each instant of the validated flight.
pub const TOPIC_VEHICLE: &str = "/arslrm/vehicle";
/// Topic of PX4's setpoints (px4_msgs' `TrajectorySetpoint`, as the uXRCE-DDS bridge names it).
pub const TOPIC_PX4: &str = "/fmu/in/trajectory_setpoint";
/// The frame every message is in.
pub const FRAME_ID: &str = "map";
/// How far obstacles are extruded either side of the plane \[m\].
pub const EXTRUDE_HALF_DEPTH: f64 = 2.0;
/// The static scene is sent again every this many seconds, so that a
/// viewer that seeks into the file shows it without reading from the start.
pub const SCENE_PERIOD_S: f64 = 1.0;

fn ns(t: f64) -> u64 {
    (t * 1e9).round() as u64
}

fn point(v: V3) -> Point {
    Point {
        x: v[0],
        y: v[1],
        z: v[2],
    }
}

fn vector(v: V3) -> Vector3 {
    Vector3 {
        x: v[0],
        y: v[1],
        z: v[2],
    }
}

fn quaternion(q: [f64; 4]) -> Quaternion {
    Quaternion {
        x: q[0],
        y: q[1],
        z: q[2],
        w: q[3],
    }
}

fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

/// τ as colour: grey-green at τ = 1 (free air) to red at `tau_max` (the
/// non-flyable limit), linear in between.
pub fn tau_color(tau: f64, tau_max: f64) -> Color {
    let c = if tau.is_finite() {
        ((tau - 1.0) / (tau_max - 1.0)).clamp(0.0, 1.0)
    } else {
        1.0
    };
    rgba(0.3 + 0.7 * c, 0.7 - 0.6 * c, 0.3 - 0.2 * c, 1.0)
}

/// PX4's setpoints, one message per row at its time.
pub fn px4(rows: &[Row], yaw_ned: f64) -> Result<Vec<u8>, Ros2Error> {
    let mut out = McapOut::new()?;
    let ch = out.add_channel::<TrajectorySetpoint>(TOPIC_PX4)?;
    let f = |v: &V3| v.map(|x| x as f32);
    for r in rows {
        let msg = TrajectorySetpoint {
            timestamp: super::text::micros(r.t),
            position: f(&r.ned[0]),
            velocity: f(&r.ned[1]),
            acceleration: f(&r.ned[2]),
            jerk: f(&r.ned[3]),
            yaw: yaw_ned as f32,
            yawspeed: 0.0,
        };
        out.write(&ch, ns(r.t), &msg)?;
    }
    out.finish()
}

/// Triangles `[i, j, k]` of a simple polygon (either orientation), by ear clipping.
pub fn triangulate(poly: &[P2]) -> Vec<[usize; 3]> {
    let n = poly.len();
    let area: f64 = (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum();
    let ccw = area > 0.0;
    let cross = |a: P2, b: P2, c: P2| (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    let mut idx: Vec<usize> = (0..n).collect();
    let mut out = Vec::with_capacity(n.saturating_sub(2));
    while idx.len() > 3 {
        let m = idx.len();
        let ear = (0..m).find(|&i| {
            let (a, b, c) = (idx[(i + m - 1) % m], idx[i], idx[(i + 1) % m]);
            let turn = cross(poly[a], poly[b], poly[c]);
            let convex = if ccw { turn > 0.0 } else { turn < 0.0 };
            convex
                && idx.iter().all(|&p| {
                    if p == a || p == b || p == c {
                        return true;
                    }
                    let s = [
                        cross(poly[a], poly[b], poly[p]),
                        cross(poly[b], poly[c], poly[p]),
                        cross(poly[c], poly[a], poly[p]),
                    ];
                    let inside = if ccw {
                        s.iter().all(|&x| x >= 0.0)
                    } else {
                        s.iter().all(|&x| x <= 0.0)
                    };
                    !inside
                })
        });
        // A degenerate remainder (collinear points) has no ear: fan it.
        let i = ear.unwrap_or(1);
        out.push([idx[(i + m - 1) % m], idx[i], idx[(i + 1) % m]]);
        idx.remove(i);
    }
    if idx.len() == 3 {
        out.push([idx[0], idx[1], idx[2]]);
    }
    out
}

/// The obstacles as prisms: each polygon extruded `±EXTRUDE_HALF_DEPTH`
/// along the plane's normal (both caps and every side).
fn obstacle_triangles(ex: &Export) -> TriangleListPrimitive {
    let f = &ex.frame;
    let n = f.normal_enu();
    let at = |p: P2, s: f64| {
        let e = f.point_enu(p);
        point([e[0] + s * n[0], e[1] + s * n[1], e[2] + s * n[2]])
    };
    let mut points = Vec::new();
    for o in &ex.scenario.scene.obstacles {
        let poly = &o.polygon;
        for [a, b, c] in triangulate(poly) {
            for s in [-EXTRUDE_HALF_DEPTH, EXTRUDE_HALF_DEPTH] {
                points.extend([at(poly[a], s), at(poly[b], s), at(poly[c], s)]);
            }
        }
        for i in 0..poly.len() {
            let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
            let (h, l) = (EXTRUDE_HALF_DEPTH, -EXTRUDE_HALF_DEPTH);
            points.extend([at(p, l), at(q, l), at(q, h), at(p, l), at(q, h), at(p, h)]);
        }
    }
    TriangleListPrimitive {
        pose: Pose::default(),
        points,
        color: rgba(0.55, 0.55, 0.6, 0.8),
        ..Default::default()
    }
}

fn line(points: Vec<Point>, color: Color, thickness: f64) -> LinePrimitive {
    LinePrimitive {
        kind: LinePrimitive::LINE_STRIP,
        pose: Pose::default(),
        thickness,
        scale_invariant: false,
        points,
        color,
        ..Default::default()
    }
}

/// An empty entity `id` at `t` in [`FRAME_ID`], kept until replaced (lifetime 0).
fn entity(t: Time, id: &str) -> SceneEntity {
    SceneEntity {
        timestamp: t,
        frame_id: FRAME_ID.into(),
        id: id.into(),
        ..Default::default()
    }
}

/// The vehicle at configuration `q` (the validated flight's), to scale:
/// the body box, a pair of rotors per side of the planar model (each
/// side's pair `±d1` along the normal) coloured by that side's τ, the arm
/// and the end effector.
fn vehicle(ex: &Export, q: [f64; 4], tau: [f64; 2], t: Time) -> SceneEntity {
    let f: &WorldFrame = &ex.frame;
    let p = &ex.scenario.vehicle;
    let att = f.attitude_enu(q[2]);
    let centre = f.point_enu([q[0], q[1]]);
    let n = f.normal_enu();
    let tau_max = ex.scenario.aero.tau_max;
    let (l, r) = rotor_positions(p, &q);
    let mut cylinders = Vec::with_capacity(4);
    for (side, tau) in [(l, tau[0]), (r, tau[1])] {
        let c = f.point_enu(side);
        for s in [-p.d1, p.d1] {
            cylinders.push(CylinderPrimitive {
                pose: Pose {
                    position: point([c[0] + s * n[0], c[1] + s * n[1], c[2]]),
                    orientation: quaternion(att),
                },
                size: vector([2.0 * p.r, 2.0 * p.r, 0.02]),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: tau_color(tau, tau_max),
            });
        }
    }
    let tip = f.point_enu(end_effector(p, &q));
    let body = CubePrimitive {
        pose: Pose {
            position: point(centre),
            orientation: quaternion(att),
        },
        // The box's own axes are the body's (forward, left, up): `w` along
        // the plane's a1, `2 d1` (the rotor pairs' span) along the normal.
        size: match f.config.facing {
            Facing::PlusX | Facing::MinusX => vector([p.w, 2.0 * p.d1, p.h]),
            Facing::PlusY | Facing::MinusY => vector([2.0 * p.d1, p.w, p.h]),
        },
        color: rgba(0.2, 0.2, 0.25, 1.0),
    };
    SceneEntity {
        cubes: vec![body],
        cylinders,
        lines: vec![line(
            vec![point(centre), point(tip)],
            rgba(0.5, 0.3, 0.7, 1.0),
            0.03,
        )],
        spheres: vec![SpherePrimitive {
            pose: Pose {
                position: point(tip),
                orientation: Quaternion::default(),
            },
            size: vector([0.06, 0.06, 0.06]),
            color: rgba(0.5, 0.3, 0.7, 1.0),
        }],
        ..entity(t, "vehicle")
    }
}

/// The `ros2` file: both trajectories at `t = 0`, the static scene every
/// [`SCENE_PERIOD_S`], and the vehicle at every row the validated flight covers.
pub fn ros2(ex: &Export, rows: &[Row]) -> Result<Vec<u8>, Ros2Error> {
    let f = &ex.frame;
    let mut out = McapOut::new()?;
    let uav = out.add_channel::<MultiDofJointTrajectory>(TOPIC_UAV)?;
    let arm = out.add_channel::<JointTrajectory>(TOPIC_ARM)?;
    let scene = out.add_channel::<SceneUpdate>(TOPIC_SCENE)?;
    let veh = out.add_channel::<SceneUpdate>(TOPIC_VEHICLE)?;
    let header = Header {
        stamp: Time::default(),
        frame_id: FRAME_ID.into(),
    };
    let mut uav_msg = MultiDofJointTrajectory {
        header: header.clone(),
        joint_names: vec!["uav".into()],
        points: Vec::with_capacity(rows.len()),
    };
    let mut arm_msg = JointTrajectory {
        header,
        joint_names: vec!["arm_joint".into()],
        points: Vec::with_capacity(rows.len()),
    };
    for r in rows {
        let time_from_start = Duration::from_secs_f64(r.t)?;
        let w = |x: f64| vector(f.pitch_rate_enu(x));
        uav_msg.points.push(MultiDofJointTrajectoryPoint {
            transforms: vec![Transform {
                translation: vector(r.enu[0]),
                rotation: quaternion(f.attitude_enu(r.pitch[0])),
            }],
            velocities: vec![Twist {
                linear: vector(r.enu[1]),
                angular: w(r.pitch[1]),
            }],
            accelerations: vec![Twist {
                linear: vector(r.enu[2]),
                angular: w(r.pitch[2]),
            }],
            time_from_start,
        });
        arm_msg.points.push(JointTrajectoryPoint {
            positions: vec![r.d[0][2]],
            velocities: vec![r.d[1][2]],
            accelerations: vec![r.d[2][2]],
            effort: vec![r.ff[2]],
            time_from_start,
        });
    }
    out.write(&uav, 0, &uav_msg)?;
    out.write(&arm, 0, &arm_msg)?;

    // The static scene: obstacles, the planned and the flown UAV paths.
    let planned: Vec<Point> = rows.iter().map(|r| point(r.enu[0])).collect();
    let flown: Vec<Point> = rows
        .iter()
        .filter(|r| r.flown[0].is_finite())
        .map(|r| point(f.point_enu([r.flown[0], r.flown[1]])))
        .collect();
    let obstacles = obstacle_triangles(ex);
    let t_end = rows.last().map_or(0.0, |r| r.t);
    let mut k = 0u64;
    loop {
        let t = k as f64 * SCENE_PERIOD_S;
        if t > t_end && k > 0 {
            break;
        }
        let stamp = Time::from_nanos(ns(t))?;
        let msg = SceneUpdate {
            deletions: Vec::new(),
            entities: vec![
                SceneEntity {
                    triangles: vec![obstacles.clone()],
                    ..entity(stamp, "obstacles")
                },
                SceneEntity {
                    lines: vec![
                        line(planned.clone(), rgba(0.12, 0.47, 0.71, 1.0), 0.02),
                        line(flown.clone(), rgba(1.0, 0.5, 0.05, 1.0), 0.02),
                    ],
                    ..entity(stamp, "paths")
                },
            ],
        };
        out.write(&scene, ns(t), &msg)?;
        k += 1;
    }

    for r in rows.iter().filter(|r| r.flown[0].is_finite()) {
        let stamp = Time::from_nanos(ns(r.t))?;
        let msg = SceneUpdate {
            deletions: Vec::new(),
            entities: vec![vehicle(
                ex,
                r.flown,
                [r.predicted[0], r.predicted[1]],
                stamp,
            )],
        };
        out.write(&veh, ns(r.t), &msg)?;
    }
    out.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ear_clipping_covers_the_polygon_once() {
        // An L (non-convex), both orientations: the triangles' areas sum to
        // the polygon's, and each has the polygon's orientation.
        let l = vec![
            [0.0, 0.0],
            [3.0, 0.0],
            [3.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ];
        for poly in [l.clone(), l.iter().rev().copied().collect::<Vec<_>>()] {
            let tris = triangulate(&poly);
            assert_eq!(tris.len(), 4);
            let signed = |[a, b, c]: [usize; 3]| {
                let (a, b, c) = (poly[a], poly[b], poly[c]);
                0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
            };
            let sum: f64 = tris.iter().map(|t| signed(*t)).sum();
            assert!((sum.abs() - 4.0).abs() < 1e-12);
            assert!(tris.iter().all(|t| signed(*t) * sum > 0.0));
        }
    }

    #[test]
    fn tau_colours_run_from_free_air_to_the_limit() {
        let (a, b) = (tau_color(1.0, 2.0), tau_color(2.0, 2.0));
        assert!(a.g > a.r && b.r > b.g);
        assert_eq!(tau_color(5.0, 2.0), b);
        assert_eq!(tau_color(f64::INFINITY, 2.0), b);
    }
}
