//! Which part of the vehicle is nearest the scene: what a crash report names
//! (off the hot path: the collision monitor only needs the distance).

use super::Scene;
use crate::geometry::{rotor_positions, Footprint, P2};
use crate::params::VehicleParams;
use parry2d_f64::math::{Isometry, Point, Vector};
use parry2d_f64::query::{self, PointQuery};
use parry2d_f64::shape::{Cuboid, Segment};

/// A part of the vehicle, as a crash report names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VehiclePart {
    /// The rotor pair at `-d1` along the body axis (eq. 11).
    LeftRotor,
    /// The rotor pair at `+d1`.
    RightRotor,
    /// The body box elsewhere.
    Body,
    /// The arm link.
    Arm,
    /// The end effector at the arm's tip.
    EndEffector,
}

impl VehiclePart {
    /// The part in words.
    pub fn name(self) -> &'static str {
        match self {
            VehiclePart::LeftRotor => "left rotor",
            VehiclePart::RightRotor => "right rotor",
            VehiclePart::Body => "body",
            VehiclePart::Arm => "arm",
            VehiclePart::EndEffector => "end effector",
        }
    }
}

/// The nearest contact between the vehicle and the scene (or its limits).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Distance to the nearest obstacle \[m\].
    pub distance: f64,
    /// That obstacle (index in the scene).
    pub obstacle: Option<usize>,
    /// The part of the vehicle nearest it: a rotor disk when it is as near as
    /// the body box around it, the end effector when as near as the arm.
    pub part: VehiclePart,
}

/// Ties between a part and the larger part that contains it (a rotor disk on
/// the box's top edge, the tip on the arm) go to the smaller part.
const TIE: f64 = 1e-9;

impl Scene {
    /// The nearest contact of configuration `q`; without obstacles, the part
    /// whose point has the least slack inside the limits.
    pub fn contact(&self, p: &VehicleParams, q: &[f64; 4]) -> Contact {
        let fp = Footprint::new(p, q);
        let (left, right) = rotor_positions(p, q);
        let (s, c) = q[2].sin_cos();
        let half = [p.r * c, -p.r * s];
        let disk = |r: P2| {
            Segment::new(
                Point::new(r[0] - half[0], r[1] - half[1]),
                Point::new(r[0] + half[0], r[1] + half[1]),
            )
        };
        let (dl, dr) = (disk(left), disk(right));
        let body = Cuboid::new(Vector::new(fp.half_extents[0], fp.half_extents[1]));
        let body_pos = Isometry::new(Vector::new(fp.centre[0], fp.centre[1]), -fp.pitch);
        let arm = Segment::new(
            Point::new(fp.centre[0], fp.centre[1]),
            Point::new(fp.tip[0], fp.tip[1]),
        );
        let tip = Point::new(fp.tip[0], fp.tip[1]);
        let id = Isometry::identity();
        let mut best: Option<Contact> = None;
        for part in &self.parts {
            let d = |g: &dyn parry2d_f64::shape::Shape, pos: &Isometry<f64>| {
                query::distance(pos, g, &id, &part.shape).unwrap_or(0.0)
            };
            let d_body = d(&body, &body_pos);
            let d_arm = d(&arm, &id);
            let d_tip = part.shape.distance_to_point(&id, &tip, true);
            let (d_l, d_r) = (d(&dl, &id), d(&dr, &id));
            let (distance, which) = if d_body <= d_arm {
                let which = if d_l <= d_body + TIE && d_l <= d_r {
                    VehiclePart::LeftRotor
                } else if d_r <= d_body + TIE {
                    VehiclePart::RightRotor
                } else {
                    VehiclePart::Body
                };
                (d_body, which)
            } else if d_tip <= d_arm + TIE {
                (d_arm, VehiclePart::EndEffector)
            } else {
                (d_arm, VehiclePart::Arm)
            };
            if best.is_none_or(|b| distance < b.distance) {
                best = Some(Contact {
                    distance,
                    obstacle: Some(part.obstacle),
                    part: which,
                });
            }
        }
        best.unwrap_or_else(|| self.limits_contact(p, q))
    }

    /// The part of configuration `q` with the least slack inside the
    /// operational limits (the end effector or the body box), as a contact
    /// with no obstacle: what left the limits, or would first.
    pub fn limits_contact(&self, p: &VehicleParams, q: &[f64; 4]) -> Contact {
        let fp = Footprint::new(p, q);
        let body = fp
            .corners()
            .iter()
            .map(|&c| self.limits.slack(c))
            .fold(f64::INFINITY, f64::min);
        Contact {
            distance: f64::INFINITY,
            obstacle: None,
            part: if self.limits.slack(fp.tip) <= body {
                VehiclePart::EndEffector
            } else {
                VehiclePart::Body
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Limits, Obstacle};

    fn scene_with(polygon: Vec<P2>) -> Scene {
        Scene::new(
            Limits {
                x: [-10.0, 10.0],
                z: [-10.0, 10.0],
            },
            vec![Obstacle {
                name: "o".into(),
                polygon,
            }],
            0.1,
        )
        .unwrap()
    }

    fn rect(x0: f64, x1: f64, z0: f64, z1: f64) -> Vec<P2> {
        vec![[x0, z0], [x1, z0], [x1, z1], [x0, z1]]
    }

    #[test]
    fn names_the_part_nearest_the_obstacle() {
        let p = VehicleParams::default();
        // Arm hanging down (q7 = π/2): the box top is at z = 0.2, the tip at z = -1.
        let hang = [0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2];
        // A ceiling over the right rotor only (x ≥ 0.3): the right rotor's disk.
        let c = scene_with(rect(0.3, 3.0, 0.25, 1.0)).contact(&p, &hang);
        assert_eq!(c.part, VehiclePart::RightRotor);
        assert!((c.distance - 0.05).abs() < 1e-9, "{c:?}");
        // Over the left one.
        let c = scene_with(rect(-3.0, -0.3, 0.25, 1.0)).contact(&p, &hang);
        assert_eq!(c.part, VehiclePart::LeftRotor);
        // Over the middle of the box only (|x| < 0.1, the disks span 0.22-0.6): the body.
        let c = scene_with(rect(-0.1, 0.1, 0.25, 1.0)).contact(&p, &hang);
        assert_eq!(c.part, VehiclePart::Body);
        // A floor just under the tip: the end effector.
        let c = scene_with(rect(-1.0, 1.0, -2.0, -1.05)).contact(&p, &hang);
        assert_eq!(c.part, VehiclePart::EndEffector);
        assert!((c.distance - 0.05).abs() < 1e-9, "{c:?}");
        // A wall beside the middle of the arm: the arm.
        let c = scene_with(rect(0.05, 1.0, -0.8, -0.4)).contact(&p, &hang);
        assert_eq!(c.part, VehiclePart::Arm);
        assert!((c.distance - 0.05).abs() < 1e-9, "{c:?}");
        // The contact distance is the scene's clearance.
        let s = scene_with(rect(0.3, 3.0, 0.25, 1.0));
        let cl = s.clearance(&Footprint::new(&p, &hang));
        assert_eq!(s.contact(&p, &hang).distance, cl.distance);
    }

    #[test]
    fn the_limits_contact_names_the_part_nearest_the_boundary() {
        let p = VehicleParams::default();
        let free = Scene::new(
            Limits {
                x: [-10.0, 10.0],
                z: [-1.05, 10.0],
            },
            vec![],
            0.1,
        )
        .unwrap();
        // Arm hanging down: the tip (z = -1) is 0.05 m off the floor of the limits.
        let hang = [0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2];
        let c = free.contact(&p, &hang);
        assert_eq!((c.part, c.obstacle), (VehiclePart::EndEffector, None));
        assert_eq!(c, free.limits_contact(&p, &hang));
        // Arm pointing up: the box bottom (z = -0.2) is nearer the floor than the tip (z = 1).
        let up = [0.0, 0.0, 0.0, -std::f64::consts::FRAC_PI_2];
        assert_eq!(free.limits_contact(&p, &up).part, VehiclePart::Body);
    }
}
