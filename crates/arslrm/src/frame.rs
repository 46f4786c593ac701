//! The plan's plane in the world (`[frame]`): plane ↔ ENU (ROS REP-103/105,
//! x east, y north, z up) ↔ NED (PX4: x north, y east, z down), and the local
//! ENU frame ↔ WGS84 when the frame is anchored at a geodetic point.
//!
//! The plane's axes are `x` (heading `ψ`, clockwise from north), `z` (up) and
//! its normal `y = z × x`, so `(x, y, z)` is right-handed and the pitch `q5`
//! and arm angle `θ = q5 + q7` turn about `+y` (the body axis
//! `a1 = (cos q5, -sin q5)` of [`crate::geometry`] is `R_y(q5)` applied to `x`).
//! In ENU: `x = (sin ψ, cos ψ, 0)`, `y = (-cos ψ, sin ψ, 0)`, `z = (0, 0, 1)`.
//!
//! The body frame is FLU (REP-103: forward, left, up) in ENU and FRD in NED;
//! its forward axis points along the plane's `facing` axis. A vehicle's
//! attitude is `R = R_z(α) R_y(q5) R_z(φ)`, `α = π/2 - ψ` (the plane's x as
//! an ENU yaw), `φ` the facing angle; its yaw setpoint is `α + φ` in ENU and
//! `ψ - φ` in NED (clockwise from north).

use crate::angles::wrap_angle;
use crate::geometry::P2;
use crate::math;
use crate::params::FrameConfig;

/// A vector in a right-handed 3-D frame \[m, m/s, …\].
pub type V3 = [f64; 3];

/// WGS84 semi-major axis \[m\].
pub const WGS84_A: f64 = 6_378_137.0;
/// WGS84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;

/// The resolved `[frame]`: unit axes and origin, computed once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldFrame {
    /// The table it came from.
    pub config: FrameConfig,
    /// The plane's x axis in ENU.
    pub x_enu: V3,
    /// The plane's normal `y = z × x` in ENU.
    pub y_enu: V3,
    /// The plane's origin in ENU \[m\].
    pub origin_enu: V3,
    /// Yaw of the vehicle's nose in ENU \[rad\], counter-clockwise from east, in `(-π, π]`.
    pub yaw_enu: f64,
    /// Yaw of the vehicle's nose in NED \[rad\], clockwise from north, in `(-π, π]`.
    pub yaw_ned: f64,
}

/// `(sin, cos)` of an angle in degrees, exact at multiples of 90° (so a
/// plane along a compass axis maps with no `6e-17` residues).
pub fn sin_cos_deg(deg: f64) -> (f64, f64) {
    let r = deg.rem_euclid(360.0);
    if r == 0.0 {
        (0.0, 1.0)
    } else if r == 90.0 {
        (1.0, 0.0)
    } else if r == 180.0 {
        (0.0, -1.0)
    } else if r == 270.0 {
        (-1.0, 0.0)
    } else {
        math::sin_cos(r.to_radians())
    }
}

impl WorldFrame {
    /// The mapping of a (validated) `[frame]` table.
    pub fn new(config: &FrameConfig) -> Self {
        let psi = config.heading_deg.to_radians();
        let (s, c) = sin_cos_deg(config.heading_deg);
        let alpha = std::f64::consts::FRAC_PI_2 - psi;
        let phi = config.facing.angle();
        Self {
            config: *config,
            x_enu: [s, c, 0.0],
            y_enu: [-c, s, 0.0],
            origin_enu: config.origin_enu_m,
            yaw_enu: wrap_angle(alpha + phi),
            yaw_ned: wrap_angle(psi - phi),
        }
    }

    /// A plane point `(x, z)` \[m\] in ENU.
    pub fn point_enu(&self, p: P2) -> V3 {
        let v = self.vector_enu(p);
        [
            self.origin_enu[0] + v[0],
            self.origin_enu[1] + v[1],
            self.origin_enu[2] + v[2],
        ]
    }

    /// A plane vector `(x, z)` (a velocity, an acceleration) in ENU.
    pub fn vector_enu(&self, v: P2) -> V3 {
        [v[0] * self.x_enu[0], v[0] * self.x_enu[1], v[1]]
    }

    /// A plane point `(x, z)` in NED \[m\].
    pub fn point_ned(&self, p: P2) -> V3 {
        enu_to_ned(self.point_enu(p))
    }

    /// A plane vector `(x, z)` in NED.
    pub fn vector_ned(&self, v: P2) -> V3 {
        enu_to_ned(self.vector_enu(v))
    }

    /// An ENU point back in the plane: `((x, z), y)`, `y` its distance
    /// along the normal (0 for a point of the plane).
    pub fn plane_of_enu(&self, p: V3) -> (P2, f64) {
        let d = [
            p[0] - self.origin_enu[0],
            p[1] - self.origin_enu[1],
            p[2] - self.origin_enu[2],
        ];
        let x = d[0] * self.x_enu[0] + d[1] * self.x_enu[1];
        let y = d[0] * self.y_enu[0] + d[1] * self.y_enu[1];
        ([x, d[2]], y)
    }

    /// The plane's normal `+y` in ENU (what an obstacle is extruded along).
    pub fn normal_enu(&self) -> V3 {
        self.y_enu
    }

    /// Attitude of the vehicle at pitch `q5` as a unit quaternion
    /// `(x, y, z, w)` of the FLU body in ENU: `R_z(α) R_y(q5) R_z(φ)`.
    pub fn attitude_enu(&self, q5: f64) -> [f64; 4] {
        let alpha = std::f64::consts::FRAC_PI_2 - self.config.heading_deg.to_radians();
        let phi = self.config.facing.angle();
        let qz = |a: f64| {
            let (s, c) = math::sin_cos(0.5 * a);
            [0.0, 0.0, s, c]
        };
        let (s, c) = math::sin_cos(0.5 * q5);
        quat_mul(quat_mul(qz(alpha), [0.0, s, 0.0, c]), qz(phi))
    }

    /// The vehicle's angular velocity in ENU for a pitch rate `q5'` \[rad/s\]
    /// (a turn about the plane's normal).
    pub fn pitch_rate_enu(&self, rate: f64) -> V3 {
        [rate * self.y_enu[0], rate * self.y_enu[1], 0.0]
    }

    /// WGS84 latitude \[deg\], longitude \[deg\] and altitude \[m\] of an ENU
    /// point (None when the frame has no `geodetic_origin`).
    pub fn geodetic_of_enu(&self, p: V3) -> Option<[f64; 3]> {
        self.config.geodetic_origin.map(|g| enu_to_geodetic(g, p))
    }
}

/// ENU → NED: `(n, e, d) = (y, x, -z)` (the map is its own inverse).
pub fn enu_to_ned(v: V3) -> V3 {
    [v[1], v[0], -v[2]]
}

/// NED → ENU.
pub fn ned_to_enu(v: V3) -> V3 {
    enu_to_ned(v)
}

/// Hamilton product of quaternions `(x, y, z, w)`.
pub fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

/// Rotates `v` by the unit quaternion `q = (x, y, z, w)`.
pub fn quat_rotate(q: [f64; 4], v: V3) -> V3 {
    let p = quat_mul(
        quat_mul(q, [v[0], v[1], v[2], 0.0]),
        [-q[0], -q[1], -q[2], q[3]],
    );
    [p[0], p[1], p[2]]
}

/// WGS84 geodetic `(lat°, lon°, h)` → Earth-centred Earth-fixed \[m\].
pub fn geodetic_to_ecef([lat, lon, h]: [f64; 3]) -> V3 {
    let e2 = WGS84_F * (2.0 - WGS84_F);
    let (sp, cp) = math::sin_cos(lat.to_radians());
    let (sl, cl) = math::sin_cos(lon.to_radians());
    let n = WGS84_A / (1.0 - e2 * sp * sp).sqrt();
    [
        (n + h) * cp * cl,
        (n + h) * cp * sl,
        (n * (1.0 - e2) + h) * sp,
    ]
}

/// ECEF \[m\] → WGS84 geodetic `(lat°, lon°, h)`, by Bowring's iteration on
/// the latitude (converged to below 1e-14 rad; fine at any altitude of flight).
pub fn ecef_to_geodetic([x, y, z]: V3) -> [f64; 3] {
    let e2 = WGS84_F * (2.0 - WGS84_F);
    let lon = math::atan2(y, x);
    let p = math::hypot(x, y);
    let mut lat = math::atan2(z, p * (1.0 - e2));
    let mut h = 0.0;
    for _ in 0..10 {
        let (sp, cp) = math::sin_cos(lat);
        let n = WGS84_A / (1.0 - e2 * sp * sp).sqrt();
        h = if cp.abs() > 1e-10 {
            p / cp - n
        } else {
            z.abs() / sp.abs() - n * (1.0 - e2)
        };
        let next = math::atan2(z, p * (1.0 - e2 * n / (n + h)));
        let done = (next - lat).abs() < 1e-14;
        lat = next;
        if done {
            break;
        }
    }
    [lat.to_degrees(), lon.to_degrees(), h]
}

/// The ENU axes `(e, n, u)` in ECEF at the geodetic point `g`.
fn enu_axes([lat, lon, _]: [f64; 3]) -> [V3; 3] {
    let (sp, cp) = math::sin_cos(lat.to_radians());
    let (sl, cl) = math::sin_cos(lon.to_radians());
    [
        [-sl, cl, 0.0],
        [-sp * cl, -sp * sl, cp],
        [cp * cl, cp * sl, sp],
    ]
}

/// A point `p` of the local ENU frame anchored at the geodetic point `g` → WGS84.
pub fn enu_to_geodetic(g: [f64; 3], p: V3) -> [f64; 3] {
    let o = geodetic_to_ecef(g);
    let [e, n, u] = enu_axes(g);
    let x: V3 = std::array::from_fn(|i| o[i] + p[0] * e[i] + p[1] * n[i] + p[2] * u[i]);
    ecef_to_geodetic(x)
}

/// A WGS84 point `q` in the local ENU frame anchored at `g` \[m\].
pub fn geodetic_to_enu(g: [f64; 3], q: [f64; 3]) -> V3 {
    let (o, x) = (geodetic_to_ecef(g), geodetic_to_ecef(q));
    let d: V3 = std::array::from_fn(|i| x[i] - o[i]);
    let [e, n, u] = enu_axes(g);
    let dot = |a: &V3| a[0] * d[0] + a[1] * d[1] + a[2] * d[2];
    [dot(&e), dot(&n), dot(&u)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{Facing, FrameConfig};

    fn frame(heading_deg: f64, facing: Facing, origin: V3) -> WorldFrame {
        WorldFrame::new(&FrameConfig {
            origin_enu_m: origin,
            heading_deg,
            facing,
            geodetic_origin: None,
        })
    }

    fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
    }

    #[test]
    fn hand_worked_plane_to_enu_and_ned() {
        // Default: x east, normal north; the plane's coordinates are ENU's.
        let f = WorldFrame::new(&FrameConfig::default());
        assert!(close(&f.point_enu([2.0, 5.0]), &[2.0, 0.0, 5.0], 1e-15));
        assert!(close(&f.point_ned([2.0, 5.0]), &[0.0, 2.0, -5.0], 1e-15));
        assert!(close(&f.y_enu, &[0.0, 1.0, 0.0], 1e-15));
        // Nose east: ENU yaw 0, NED yaw 90°.
        assert!(f.yaw_enu.abs() < 1e-15);
        assert!((f.yaw_ned - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        // Heading 0 (x north), origin (10, 20, 3): a point 2 m along x and
        // 5 m up is 22 m north; its normal is z × north = west.
        let f = frame(0.0, Facing::PlusX, [10.0, 20.0, 3.0]);
        assert!(close(&f.point_enu([2.0, 5.0]), &[10.0, 22.0, 8.0], 1e-14));
        assert!(close(&f.point_ned([2.0, 5.0]), &[22.0, 10.0, -8.0], 1e-14));
        assert!(close(&f.y_enu, &[-1.0, 0.0, 0.0], 1e-15));
        assert!((f.yaw_ned).abs() < 1e-15);
        // Heading 30°, facing −x: the nose points to 210°; x = (½, √3/2).
        let f = frame(30.0, Facing::MinusX, [0.0; 3]);
        let h = 3f64.sqrt() / 2.0;
        assert!(close(&f.point_enu([1.0, 0.0]), &[0.5, h, 0.0], 1e-15));
        assert!((f.yaw_ned - (-150f64).to_radians()).abs() < 1e-15);
        assert!((f.yaw_enu - (-120f64).to_radians()).abs() < 1e-15);
        // Facing the normal +y: heading 90 → nose north, NED yaw 0.
        let f = frame(90.0, Facing::PlusY, [0.0; 3]);
        assert!(f.yaw_ned.abs() < 1e-15);
        assert!((f.yaw_enu - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }

    #[test]
    fn round_trips_plane_enu_ned() {
        let mut seed = 11u64;
        let mut r = || crate::lcg_unit(&mut seed);
        for _ in 0..1000 {
            let facing = [Facing::PlusX, Facing::MinusX, Facing::PlusY, Facing::MinusY]
                [(4.0 * r()) as usize];
            let f = frame(
                720.0 * r() - 360.0,
                facing,
                [1e3 * r() - 500.0, 1e3 * r(), 50.0 * r()],
            );
            let p = [20.0 * r() - 10.0, 10.0 * r()];
            let enu = f.point_enu(p);
            let (back, y) = f.plane_of_enu(enu);
            assert!(close(&back, &p, 1e-12) && y.abs() < 1e-12);
            assert!(close(&ned_to_enu(f.point_ned(p)), &enu, 0.0));
            assert!(close(&enu_to_ned(enu_to_ned(enu)), &enu, 0.0));
            // The axes are orthonormal and right-handed: x × y = up.
            let (x, y) = (f.x_enu, f.y_enu);
            assert!((x[0] * y[1] - x[1] * y[0] - 1.0).abs() < 1e-15);
            assert!((x[0] * y[0] + x[1] * y[1]).abs() < 1e-15);
        }
    }

    #[test]
    fn attitude_turns_the_body_as_the_plane_model_does() {
        // With the nose along +x, the body's forward axis is a1 = (cos q5,
        // -sin q5) in the plane and its up axis a3 = (sin q5, cos q5).
        for facing in [Facing::PlusX, Facing::MinusX, Facing::PlusY, Facing::MinusY] {
            let f = frame(37.0, facing, [0.0; 3]);
            let q5 = 0.3;
            let q = f.attitude_enu(q5);
            let n = q.iter().map(|c| c * c).sum::<f64>();
            assert!((n - 1.0).abs() < 1e-15);
            let up = quat_rotate(q, [0.0, 0.0, 1.0]);
            let (s, c) = (q5.sin(), q5.cos());
            assert!(close(&up, &f.vector_enu([s, c]), 1e-15), "{facing:?}");
            // At q5 = 0 the nose is the facing axis, at the frame's ENU yaw.
            let nose = quat_rotate(f.attitude_enu(0.0), [1.0, 0.0, 0.0]);
            assert!(close(
                &nose,
                &[f.yaw_enu.cos(), f.yaw_enu.sin(), 0.0],
                1e-15
            ));
            // The nose at q5: ±a1 facing along x, ±y (which the pitch turns
            // about) facing the normal.
            let a1 = f.vector_enu([c, -s]);
            let y = f.y_enu;
            let nose = match facing {
                Facing::PlusX => a1,
                Facing::MinusX => a1.map(|v| -v),
                Facing::PlusY => y,
                Facing::MinusY => y.map(|v| -v),
            };
            let fwd = quat_rotate(q, [1.0, 0.0, 0.0]);
            assert!(close(&fwd, &nose, 1e-15), "{facing:?}");
        }
    }

    #[test]
    fn geodetic_hand_cases_and_round_trips() {
        // On the equator at the prime meridian: ECEF (a, 0, 0).
        assert!(close(
            &geodetic_to_ecef([0.0, 0.0, 0.0]),
            &[WGS84_A, 0.0, 0.0],
            1e-9
        ));
        // At the pole: z = b = a (1 - f).
        let b = WGS84_A * (1.0 - WGS84_F);
        assert!(close(
            &geodetic_to_ecef([90.0, 0.0, 0.0]),
            &[0.0, 0.0, b],
            1e-6
        ));
        // 100 m up is +100 m altitude; 1000 m east on the equator turns the
        // longitude by atan(1000 / a) and raises the ellipsoid height by
        // √(a² + 1000²) - a.
        let g = [0.0, 0.0, 0.0];
        let up = enu_to_geodetic(g, [0.0, 0.0, 100.0]);
        assert!(close(&up, &[0.0, 0.0, 100.0], 1e-9));
        let east = enu_to_geodetic(g, [1000.0, 0.0, 0.0]);
        let dlon = (1000.0 / WGS84_A).atan().to_degrees();
        let dh = (WGS84_A * WGS84_A + 1e6).sqrt() - WGS84_A;
        assert!(close(&east, &[0.0, dlon, dh], 1e-9));
        // Round trips anywhere (Seville, the Arctic, the antimeridian).
        for g in [
            [37.41, -6.0, 30.0],
            [78.2, 15.6, 10.0],
            [-33.9, 179.99, 0.0],
        ] {
            for p in [[10.0, -20.0, 5.0], [500.0, 800.0, 60.0]] {
                let q = enu_to_geodetic(g, p);
                assert!(close(&geodetic_to_enu(g, q), &p, 1e-6), "{g:?} {p:?}");
            }
        }
    }
}
