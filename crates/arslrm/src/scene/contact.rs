//! Which part of the vehicle is nearest the scene: what a crash report names
//! (off the hot path: the collision monitor only needs the distance).

use super::fast::{contact_zero2, Probe, Seg};
use super::Scene;
use crate::geometry::{rotor_positions, Footprint, P2};
use crate::math;
use crate::params::VehicleParams;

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

/// The distance to one piece and the part nearest it, from the distances of
/// the body box, the arm, the tip and the two rotor disks (ties per [`TIE`]).
fn nearest_part(d_body: f64, d_arm: f64, d_tip: f64, d_l: f64, d_r: f64) -> (f64, VehiclePart) {
    if d_body <= d_arm {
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
    }
}

impl Scene {
    /// The nearest contact of configuration `q`; without obstacles, the part
    /// whose point has the least slack inside the limits. Closed-form
    /// distances (module `fast`, the numbers [`Scene::clearance`] uses, so the
    /// contact's distance is the clearance).
    pub fn contact(&self, p: &VehicleParams, q: &[f64; 4]) -> Contact {
        let fp = Footprint::new(p, q);
        let probe = Probe::new(&fp);
        let (left, right) = rotor_positions(p, q);
        let (s, c) = math::sin_cos(q[2]);
        let half = [p.r * c, -p.r * s];
        let disk = |r: P2| {
            Seg::new(
                [r[0] - half[0], r[1] - half[1]],
                [r[0] + half[0], r[1] + half[1]],
            )
        };
        let (dl, dr) = (disk(left), disk(right));
        let tip = Seg::new(fp.tip, fp.tip);
        let all = f64::INFINITY;
        let per_piece = self.pieces.pieces.iter().map(|part| {
            let vs = self.pieces.verts(part);
            let d = |d2: f64| contact_zero2(d2).sqrt();
            let d_body = d(probe.box2(part, vs, all));
            let d_arm = d(probe.arm.piece2(part, vs, all, false));
            let d_tip = tip.piece2(part, vs, all, true).sqrt();
            let (d_l, d_r) = (
                d(dl.piece2(part, vs, all, true)),
                d(dr.piece2(part, vs, all, true)),
            );
            (part.obstacle, [d_body, d_arm, d_tip, d_l, d_r])
        });
        self.nearest_contact(p, q, per_piece)
    }

    /// The nearest of the per-piece distances `(obstacle, [body, arm, tip,
    /// left rotor, right rotor])`, in scene order (the first strictly nearest
    /// wins); without pieces, [`Scene::limits_contact`].
    pub(super) fn nearest_contact(
        &self,
        p: &VehicleParams,
        q: &[f64; 4],
        per_piece: impl Iterator<Item = (usize, [f64; 5])>,
    ) -> Contact {
        let mut best: Option<Contact> = None;
        for (obstacle, [d_body, d_arm, d_tip, d_l, d_r]) in per_piece {
            let (distance, part) = nearest_part(d_body, d_arm, d_tip, d_l, d_r);
            if best.is_none_or(|b| distance < b.distance) {
                best = Some(Contact {
                    distance,
                    obstacle: Some(obstacle),
                    part,
                });
            }
        }
        best.unwrap_or_else(|| self.limits_contact(p, q))
    }

    /// What a violation at `q` touched: the limits' [`Scene::limits_contact`]
    /// when the footprint left them (`out_of_limits`), else the nearest
    /// obstacle's [`Scene::contact`]; with the obstacle's name.
    pub fn violation_contact(
        &self,
        p: &VehicleParams,
        q: &[f64; 4],
        out_of_limits: bool,
    ) -> (Contact, Option<String>) {
        let c = if out_of_limits {
            self.limits_contact(p, q)
        } else {
            self.contact(p, q)
        };
        let name = c
            .obstacle
            .and_then(|i| self.obstacles.get(i))
            .map(|o| o.name.clone());
        (c, name)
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
