//! The scene: polygonal obstacles, operational limits and the safety margin.
//!
//! Clearance is the distance from the vehicle's [`Footprint`] (body box at the
//! actual pitch, arm segment with the end effector at its tip) to the nearest
//! obstacle, 0 when they touch or overlap. A state is a *collision* when that
//! clearance is below the safety margin or any part of the footprint leaves
//! the operational limits (section 5, Fig. 14b).
//!
//! The queries are closed-form (`fast.rs`: separating axes, point–segment
//! distances, bounding-box pruning); the parry2d implementation they replaced
//! (`reference.rs`) is kept as the reference the tests compare them with.

use crate::error::FieldError;
use crate::geometry::{Footprint, P2};
use parry2d_f64::math::Point;
use parry2d_f64::shape::ConvexPolygon;

mod contact;
mod fast;
mod polygon;
mod reference;

pub use contact::{Contact, VehiclePart};

pub use polygon::normalise_polygon;
#[cfg(test)]
use polygon::signed_area;
use polygon::{bounds_of, convex_decomposition};

/// Axis-aligned operational limits \[m\] (solid red line of Fig. 14b).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// `[x_min, x_max]` \[m\].
    pub x: [f64; 2],
    /// `[z_min, z_max]` \[m\].
    pub z: [f64; 2],
}

impl Limits {
    /// Checks that both intervals are finite and non-empty (fields `x`, `z`).
    pub fn validate(&self) -> Result<(), FieldError> {
        for (n, r) in [("x", self.x), ("z", self.z)] {
            check_interval(n, r, "min < max")?;
        }
        Ok(())
    }

    /// Signed slack of a point: the distance to the nearest boundary, negative outside.
    #[inline]
    pub fn slack(&self, p: P2) -> f64 {
        (p[0] - self.x[0])
            .min(self.x[1] - p[0])
            .min(p[1] - self.z[0])
            .min(self.z[1] - p[1])
    }
}

/// A polygonal obstacle (a deck, a pillar, a pipe, the ground).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Obstacle {
    /// Name used in reports.
    pub name: String,
    /// Vertices `[x, z]` \[m\] of a simple polygon (either orientation).
    pub polygon: Vec<P2>,
}

/// An edge of an obstacle that faces up (a floor) or down (a ceiling); the
/// aerodynamic model reads surfaces from these (eq. 8-9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FacingEdge {
    /// Left end `(x, z)` (smaller x).
    pub a: P2,
    /// Right end `(x, z)` (larger x).
    pub b: P2,
    /// Obstacle index.
    pub obstacle: usize,
}

impl FacingEdge {
    /// Height of the edge at abscissa `x` (clamped to the edge's span).
    #[inline]
    pub fn height_at(&self, x: f64) -> f64 {
        let span = self.b[0] - self.a[0];
        if span <= 0.0 {
            return self.a[1].max(self.b[1]);
        }
        let t = ((x - self.a[0]) / span).clamp(0.0, 1.0);
        self.a[1] + t * (self.b[1] - self.a[1])
    }
}

/// Nearest obstacle to a footprint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearance {
    /// Distance \[m\] from the footprint to the nearest obstacle (0 when touching
    /// or overlapping; `f64::INFINITY` without obstacles).
    pub distance: f64,
    /// Index of that obstacle.
    pub obstacle: Option<usize>,
}

/// Result of checking one configuration against the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateCheck {
    /// Clearance to the obstacles.
    pub clearance: Clearance,
    /// Smallest slack of the footprint inside the limits (negative: outside).
    pub limit_slack: f64,
}

impl StateCheck {
    /// True when the state violates the safety margin or the limits.
    #[inline]
    pub fn is_collision(&self, margin: f64) -> bool {
        self.clearance.distance < margin || self.limit_slack < 0.0
    }
}

/// Longest obstacle name, in characters.
pub const MAX_NAME_CHARS: usize = 64;

/// Why an obstacle's name cannot be one (None: it can). Names go into CSV
/// cells (quoted there), SVG text and the terminal, so they are restricted
/// where they are read: at most [`MAX_NAME_CHARS`] characters, no control
/// characters (line breaks, tabs, escape sequences) and no invisible
/// formatting ones (zero-width, bidirectional overrides), no leading or
/// trailing blank. Commas, quotes and any other printable text are fine.
pub fn name_problem(name: &str) -> Option<String> {
    let n = name.chars().count();
    if n > MAX_NAME_CHARS {
        return Some(format!(
            "must be at most {MAX_NAME_CHARS} characters, got {n}"
        ));
    }
    if let Some(c) = name.chars().find(|&c| c.is_control() || is_format(c)) {
        return Some(format!(
            "must be printable text: it holds the control or formatting character U+{:04X}",
            c as u32
        ));
    }
    if name.trim() != name {
        return Some("must not start or end with a blank".into());
    }
    None
}

/// Unicode's format characters (category Cf): invisible, and some reorder
/// the text around them (bidirectional overrides).
fn is_format(c: char) -> bool {
    matches!(c as u32,
        0x00AD | 0x0600..=0x0605 | 0x061C | 0x06DD | 0x070F | 0x0890..=0x0891 | 0x08E2
        | 0x180E | 0x200B..=0x200F | 0x202A..=0x202E | 0x2060..=0x2064 | 0x2066..=0x206F
        | 0xFEFF | 0xFFF9..=0xFFFB | 0x110BD | 0x110CD | 0x13430..=0x1343F
        | 0x1BCA0..=0x1BCA3 | 0x1D173..=0x1D17A | 0xE0001 | 0xE0020..=0xE007F)
}

/// A convex piece as parry2d holds it (the reference implementation's).
#[derive(Clone, Debug)]
struct Part {
    obstacle: usize,
    shape: ConvexPolygon,
    lo: P2,
    hi: P2,
}

/// Obstacles, limits and margin, with their convex pieces (for the
/// closed-form queries and for the parry2d reference).
#[derive(Clone, Debug)]
pub struct Scene {
    /// Operational limits.
    pub limits: Limits,
    /// Obstacles as given.
    pub obstacles: Vec<Obstacle>,
    /// Safety margin \[m\]: a clearance below it is a collision.
    pub safety_margin: f64,
    parts: Vec<Part>,
    pieces: fast::Pieces,
    floors: Vec<FacingEdge>,
    ceilings: Vec<FacingEdge>,
}

impl Scene {
    /// Builds a scene, validating the limits (`limits.x`, `limits.z`), the
    /// margin (`safety_margin`), the obstacles' names and polygons
    /// (`obstacles[i].name`, `obstacles[i].polygon`) and decomposing every
    /// polygon into convex pieces.
    pub fn new(
        limits: Limits,
        obstacles: Vec<Obstacle>,
        safety_margin: f64,
    ) -> Result<Self, FieldError> {
        limits.validate().map_err(|e| e.within("limits"))?;
        if !(safety_margin.is_finite() && safety_margin >= 0.0) {
            return Err(FieldError::new(
                "safety_margin",
                format!(
                    "must be >= 0 m and finite, got {}",
                    crate::error::num(safety_margin)
                ),
            ));
        }
        for (i, ob) in obstacles.iter().enumerate() {
            if ob.name.trim().is_empty() {
                return Err(FieldError::new(
                    format!("obstacles[{i}].name"),
                    "must not be empty",
                ));
            }
            if let Some(why) = name_problem(&ob.name) {
                return Err(FieldError::new(format!("obstacles[{i}].name"), why));
            }
            if let Some(j) = obstacles[..i].iter().position(|o| o.name == ob.name) {
                return Err(FieldError::new(
                    format!("obstacles[{i}].name"),
                    format!(
                        "duplicate obstacle name `{}` (also obstacles[{j}])",
                        ob.name
                    ),
                ));
            }
        }
        let mut parts = Vec::new();
        let mut pieces = fast::Pieces::default();
        let mut floors = Vec::new();
        let mut ceilings = Vec::new();
        for (index, ob) in obstacles.iter().enumerate() {
            let err =
                |message: String| FieldError::new(format!("obstacles[{index}].polygon"), message);
            let poly = normalise_polygon(&ob.polygon).map_err(err)?;
            for tri in convex_decomposition(&poly) {
                let pts: Vec<Point<f64>> = tri.iter().map(|p| Point::new(p[0], p[1])).collect();
                let shape = ConvexPolygon::from_convex_polyline(pts)
                    .ok_or_else(|| err("degenerate (flat) piece".into()))?;
                let (lo, hi) = bounds_of(&tri);
                // The closed-form queries read the vertices parry2d kept (it
                // drops nearly collinear ones), so both measure one shape.
                let kept: Vec<P2> = shape.points().iter().map(|p| [p.x, p.y]).collect();
                pieces.push(index, &kept);
                parts.push(Part {
                    obstacle: index,
                    shape,
                    lo,
                    hi,
                });
            }
            // Counter-clockwise polygon: the outward normal of edge (p, q) is
            // (dz, -dx). Up-facing edges run right-to-left, down-facing left-to-right.
            let n = poly.len();
            for i in 0..n {
                let p = poly[i];
                let q = poly[(i + 1) % n];
                let dx = q[0] - p[0];
                if dx.abs() < 1e-12 {
                    continue; // vertical wall: no ground/ceiling effect (section 3)
                }
                if dx < 0.0 {
                    floors.push(FacingEdge {
                        a: q,
                        b: p,
                        obstacle: index,
                    });
                } else {
                    ceilings.push(FacingEdge {
                        a: p,
                        b: q,
                        obstacle: index,
                    });
                }
            }
        }
        Ok(Self {
            limits,
            obstacles,
            safety_margin,
            parts,
            pieces,
            floors,
            ceilings,
        })
    }

    /// Up-facing obstacle edges (sources of ground effect).
    pub fn floors(&self) -> &[FacingEdge] {
        &self.floors
    }

    /// Down-facing obstacle edges (sources of ceiling effect).
    pub fn ceilings(&self) -> &[FacingEdge] {
        &self.ceilings
    }

    /// The convex pieces the clearance measures, in scene order: the
    /// obstacle's index and the piece's vertices (counter-clockwise; an
    /// obstacle's polygon itself when convex, else its ear-clipped triangles,
    /// nearly collinear vertices dropped as parry2d does).
    pub fn convex_pieces(&self) -> impl Iterator<Item = (usize, Vec<P2>)> + '_ {
        self.pieces
            .pieces
            .iter()
            .map(|p| (p.obstacle, self.pieces.points(p).collect()))
    }

    /// The same scene with the safety margin grown and the operational
    /// limits shrunk by `buffer` \[m\]: where MP-ARM-RADA's perturbed members
    /// are checked (`ensemble.buffer`).
    pub fn tightened(&self, buffer: f64) -> Scene {
        let mut s = self.clone();
        s.safety_margin += buffer;
        for r in [&mut s.limits.x, &mut s.limits.z] {
            *r = [r[0] + buffer, r[1] - buffer];
        }
        s
    }

    /// Smallest slack of the footprint inside the operational limits.
    pub fn limit_slack(&self, fp: &Footprint) -> f64 {
        let mut s = self.limits.slack(fp.tip);
        for c in fp.corners() {
            s = s.min(self.limits.slack(c));
        }
        s
    }
}

/// Checks that an interval `[lo, hi]` is finite and non-empty; `need` says
/// what is required (e.g. `min < max`).
pub fn check_interval(field: &str, r: [f64; 2], need: &str) -> Result<(), FieldError> {
    if !(r[0].is_finite() && r[1].is_finite()) {
        return Err(FieldError::new(
            field,
            format!("must be finite, got [{}, {}]", r[0], r[1]),
        ));
    }
    if r[0] >= r[1] {
        return Err(FieldError::new(
            field,
            format!("[{}, {}] is empty or inverted (need {need})", r[0], r[1]),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::VehicleParams;

    fn rect(x0: f64, x1: f64, z0: f64, z1: f64) -> Vec<P2> {
        vec![[x0, z0], [x1, z0], [x1, z1], [x0, z1]]
    }

    fn scene(obs: Vec<Vec<P2>>) -> Scene {
        let obstacles = obs
            .into_iter()
            .enumerate()
            .map(|(i, polygon)| Obstacle {
                name: format!("o{i}"),
                polygon,
            })
            .collect();
        Scene::new(
            Limits {
                x: [-10.0, 10.0],
                z: [-10.0, 10.0],
            },
            obstacles,
            0.2,
        )
        .unwrap()
    }

    #[test]
    fn clearance_to_a_ceiling_is_the_box_top_gap() {
        let p = VehicleParams::default();
        let s = scene(vec![rect(-5.0, 5.0, 3.0, 4.0)]);
        // Arm hanging down, UAV centre at z=2: box top at 2.2, ceiling at 3.
        let fp = Footprint::new(&p, &[0.0, 2.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let c = s.clearance(&fp);
        assert!((c.distance - 0.8).abs() < 1e-9, "{c:?}");
        assert_eq!(c.obstacle, Some(0));
        // Arm pointing straight up reaches 3.0: touching.
        let fp = Footprint::new(&p, &[0.0, 2.0, 0.0, -std::f64::consts::FRAC_PI_2]);
        assert!(s.clearance(&fp).distance < 1e-9);
        assert!(s.is_collision(&fp));
    }

    #[test]
    fn pitched_box_corner_distance() {
        let p = VehicleParams::default();
        let s = scene(vec![rect(-5.0, 5.0, -4.0, -3.0)]);
        let a = 0.3f64;
        let fp = Footprint::new(&p, &[0.0, 0.0, a, -std::f64::consts::FRAC_PI_2 - a]);
        let lowest = fp
            .corners()
            .iter()
            .map(|c| c[1])
            .fold(f64::INFINITY, f64::min);
        assert!((s.clearance(&fp).distance - (lowest + 3.0)).abs() < 1e-9);
    }

    #[test]
    fn non_convex_polygon_is_decomposed() {
        let p = VehicleParams::default();
        // An L: the notch at x in [1, 3], z in [1, 3] is free space.
        let l = vec![
            [0.0, 0.0],
            [3.0, 0.0],
            [3.0, 1.0],
            [1.0, 1.0],
            [1.0, 3.0],
            [0.0, 3.0],
        ];
        let s = scene(vec![l]);
        let fp = Footprint::new(&p, &[2.2, 2.0, 0.0, -std::f64::consts::FRAC_PI_2]);
        let c = s.clearance(&fp).distance;
        // Body box spans x in [1.6, 2.8], z in [1.8, 2.2]: 0.6 from the wall at x=1,
        // 0.8 from the floor at z=1.
        assert!((c - 0.6).abs() < 1e-9, "{c}");
    }

    #[test]
    fn bad_polygons_are_rejected() {
        assert!(normalise_polygon(&[[0.0, 0.0], [1.0, 0.0]]).is_err());
        let bow = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
        assert!(normalise_polygon(&bow)
            .unwrap_err()
            .contains("self-intersecting"));
        assert!(normalise_polygon(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]).is_err());
        assert!(normalise_polygon(&[[0.0, 0.0], [f64::NAN, 0.0], [0.0, 1.0]]).is_err());
        // Clockwise input is accepted and reoriented.
        let cw = normalise_polygon(&[[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]).unwrap();
        assert!(signed_area(&cw) > 0.0);
    }

    #[test]
    fn facing_edges_of_a_rectangle() {
        let s = scene(vec![rect(-1.0, 2.0, 3.0, 4.0)]);
        assert_eq!(s.floors().len(), 1);
        assert_eq!(s.ceilings().len(), 1);
        assert_eq!(s.floors()[0].a, [-1.0, 4.0]);
        assert_eq!(s.ceilings()[0].a, [-1.0, 3.0]);
    }

    #[test]
    fn limits_are_checked() {
        assert!(Limits {
            x: [1.0, 0.0],
            z: [0.0, 1.0]
        }
        .validate()
        .is_err());
        let p = VehicleParams::default();
        let s = scene(vec![]);
        let fp = Footprint::new(&p, &[9.5, 0.0, 0.0, 0.0]);
        assert!(s.limit_slack(&fp) < 0.0, "arm tip at x=10.5");
        assert!(s.is_collision(&fp));
    }
}
