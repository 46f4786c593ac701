//! The parry2d footprint queries the closed-form ones (`fast.rs`) replaced:
//! kept as the reference the tests (and the footprint benchmark) compare
//! with. Not on any hot path.

use super::contact::Contact;
use super::{Clearance, Scene, StateCheck};
use crate::geometry::{rotor_positions, Footprint, P2};
use crate::math;
use crate::params::VehicleParams;
use parry2d_f64::math::{Isometry, Point, Vector};
use parry2d_f64::query::{self, PointQuery};
use parry2d_f64::shape::{Cuboid, Segment};

/// The footprint as parry2d shapes: the body box and its pose, the arm.
fn shapes(fp: &Footprint) -> (Cuboid, Isometry<f64>, Segment) {
    let body = Cuboid::new(Vector::new(fp.half_extents[0], fp.half_extents[1]));
    // parry's rotation angle maps x to (cos a, sin a); the body axis is (cos q5, -sin q5).
    let body_pos = Isometry::new(Vector::new(fp.centre[0], fp.centre[1]), -fp.pitch);
    let arm = Segment::new(
        Point::new(fp.centre[0], fp.centre[1]),
        Point::new(fp.tip[0], fp.tip[1]),
    );
    (body, body_pos, arm)
}

impl Scene {
    /// Reference of [`Scene::clearance`]: parry2d distance queries (GJK).
    ///
    /// Pieces whose bounding box is already farther than the best distance so
    /// far are skipped: the result is the same, only cheaper.
    pub fn clearance_reference(&self, fp: &Footprint) -> Clearance {
        let (body, body_pos, arm) = shapes(fp);
        let id = Isometry::identity();
        let (lo, hi) = fp.bounds();
        let mut best = Clearance {
            distance: f64::INFINITY,
            obstacle: None,
        };
        for part in &self.parts {
            let gap_x = (part.lo[0] - hi[0]).max(lo[0] - part.hi[0]).max(0.0);
            let gap_z = (part.lo[1] - hi[1]).max(lo[1] - part.hi[1]).max(0.0);
            if math::hypot(gap_x, gap_z) >= best.distance {
                continue;
            }
            let d_body = query::distance(&body_pos, &body, &id, &part.shape).unwrap_or(0.0);
            let d_arm = query::distance(&id, &arm, &id, &part.shape).unwrap_or(0.0);
            let d = d_body.min(d_arm);
            if d < best.distance {
                best = Clearance {
                    distance: d,
                    obstacle: Some(part.obstacle),
                };
            }
        }
        best
    }

    /// Reference of [`Scene::check`] (parry2d clearance).
    pub fn check_reference(&self, fp: &Footprint) -> StateCheck {
        StateCheck {
            clearance: self.clearance_reference(fp),
            limit_slack: self.limit_slack(fp),
        }
    }

    /// Reference of [`Scene::is_collision`] (parry2d clearance).
    pub fn is_collision_reference(&self, fp: &Footprint) -> bool {
        self.check_reference(fp).is_collision(self.safety_margin)
    }

    /// Reference of [`Scene::contact`] (parry2d distance queries).
    pub fn contact_reference(&self, p: &VehicleParams, q: &[f64; 4]) -> Contact {
        let fp = Footprint::new(p, q);
        let (left, right) = rotor_positions(p, q);
        let (s, c) = math::sin_cos(q[2]);
        let half = [p.r * c, -p.r * s];
        let disk = |r: P2| {
            Segment::new(
                Point::new(r[0] - half[0], r[1] - half[1]),
                Point::new(r[0] + half[0], r[1] + half[1]),
            )
        };
        let (dl, dr) = (disk(left), disk(right));
        let (body, body_pos, arm) = shapes(&fp);
        let tip = Point::new(fp.tip[0], fp.tip[1]);
        let id = Isometry::identity();
        let per_piece = self.parts.iter().map(|part| {
            let d = |g: &dyn parry2d_f64::shape::Shape, pos: &Isometry<f64>| {
                query::distance(pos, g, &id, &part.shape).unwrap_or(0.0)
            };
            let d_body = d(&body, &body_pos);
            let d_arm = d(&arm, &id);
            let d_tip = part.shape.distance_to_point(&id, &tip, true);
            let (d_l, d_r) = (d(&dl, &id), d(&dr, &id));
            (part.obstacle, [d_body, d_arm, d_tip, d_l, d_r])
        });
        self.nearest_contact(p, q, per_piece)
    }
}
