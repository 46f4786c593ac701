//! Vehicle geometry: rotor centres (eq. 11), end effector, and the footprint
//! (body box `w × h` at the actual pitch, arm segment, end effector) used for
//! clearance and collision checks.
//!
//! Conventions (model notes): x right, z up; the body axis `a1 = (cos q5, -sin q5)`,
//! the thrust axis `a3 = (sin q5, cos q5)`; the arm points along
//! `(cos θ, -sin θ)` with `θ = q5 + q7`.

use crate::math;
use crate::params::VehicleParams;
use crate::trig::sin_cos;

/// A point or vector in the vertical (x, z) plane \[m\].
pub type P2 = [f64; 2];

/// Rotor centres `((xL, zL), (xR, zR))` of eq. (11) for `q = (q1, q3, q5, q7)`.
#[inline]
pub fn rotor_positions(p: &VehicleParams, q: &[f64; 4]) -> (P2, P2) {
    rotor_positions_trig(p, q, sin_cos(q[2]))
}

/// [`rotor_positions`] with `sin_cos(q5)` already known.
#[inline]
pub fn rotor_positions_trig(p: &VehicleParams, q: &[f64; 4], (s5, c5): (f64, f64)) -> (P2, P2) {
    let left = [q[0] - p.d1 * c5 + p.d3 * s5, q[1] + p.d1 * s5 + p.d3 * c5];
    let right = [q[0] + p.d1 * c5 + p.d3 * s5, q[1] - p.d1 * s5 + p.d3 * c5];
    (left, right)
}

/// End-effector position: `(q1 + l_b cos θ, q3 - l_b sin θ)`, `θ = q5 + q7`.
#[inline]
pub fn end_effector(p: &VehicleParams, q: &[f64; 4]) -> P2 {
    let (s, c) = math::sin_cos(q[2] + q[3]);
    [q[0] + p.l_b * c, q[1] - p.l_b * s]
}

/// The vehicle's footprint in the plane for one configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    /// UAV centre of mass \[m\].
    pub centre: P2,
    /// Pitch `q5` \[rad\].
    pub pitch: f64,
    /// Body box half extents `(w/2, h/2)` \[m\].
    pub half_extents: P2,
    /// End effector (tip of the arm segment that starts at `centre`) \[m\].
    pub tip: P2,
}

impl Footprint {
    /// Footprint of configuration `q = (q1, q3, q5, q7)`.
    #[inline]
    pub fn new(p: &VehicleParams, q: &[f64; 4]) -> Self {
        Self {
            centre: [q[0], q[1]],
            pitch: q[2],
            half_extents: [0.5 * p.w, 0.5 * p.h],
            tip: end_effector(p, q),
        }
    }

    /// `sin_cos` of the pitch ([`math::sin_cos`]). A level footprint — every
    /// pose MP-ARM checks — gets its exact value `(±0, 1)` without the call.
    #[inline(always)]
    pub fn pitch_sin_cos(&self) -> (f64, f64) {
        if self.pitch == 0.0 {
            (self.pitch, 1.0)
        } else {
            math::sin_cos(self.pitch)
        }
    }

    /// Corners of the body box, counter-clockwise in the (x, z) plane.
    pub fn corners(&self) -> [P2; 4] {
        let (s, c) = self.pitch_sin_cos();
        // Body axes: a1 = (c, -s) (longitudinal), a3 = (s, c) (up).
        let [hx, hz] = self.half_extents;
        let mk = |u: f64, v: f64| {
            [
                self.centre[0] + u * c + v * s,
                self.centre[1] - u * s + v * c,
            ]
        };
        [mk(-hx, -hz), mk(hx, -hz), mk(hx, hz), mk(-hx, hz)]
    }

    /// Axis-aligned bounds `([xmin, zmin], [xmax, zmax])` of the whole footprint.
    pub fn bounds(&self) -> (P2, P2) {
        let (s, c) = self.pitch_sin_cos();
        let [hx, hz] = self.half_extents;
        let ex = hx * c.abs() + hz * s.abs();
        let ez = hx * s.abs() + hz * c.abs();
        let lo = [
            (self.centre[0] - ex).min(self.tip[0]),
            (self.centre[1] - ez).min(self.tip[1]),
        ];
        let hi = [
            (self.centre[0] + ex).max(self.tip[0]),
            (self.centre[1] + ez).max(self.tip[1]),
        ];
        (lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_pitch_sin_cos_is_the_math_modules() {
        for pitch in [0.0f64, -0.0, 1e-300, -0.3, 2.0] {
            let fp = Footprint {
                centre: [0.0; 2],
                pitch,
                half_extents: [0.3, 0.1],
                tip: [0.0; 2],
            };
            let (s, c) = fp.pitch_sin_cos();
            let (s0, c0) = math::sin_cos(pitch);
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (s0.to_bits(), c0.to_bits()),
                "{pitch}"
            );
        }
    }

    #[test]
    fn rotors_at_zero_pitch_sit_on_the_box_top() {
        let p = VehicleParams::default();
        let (l, r) = rotor_positions(&p, &[1.0, 2.0, 0.0, 0.3]);
        assert_eq!(l, [1.0 - 0.41, 2.2]);
        assert_eq!(r, [1.0 + 0.41, 2.2]);
    }

    #[test]
    fn rotors_at_plus_minus_30_degrees() {
        let p = VehicleParams::default();
        let a = 30f64.to_radians();
        let (l, r) = rotor_positions(&p, &[0.0, 0.0, a, 0.0]);
        // Positive pitch tilts thrust towards +x: the left rotor rises.
        let (s, c) = (0.5, 3f64.sqrt() / 2.0);
        assert!((l[0] - (-0.41 * c + 0.2 * s)).abs() < 1e-12);
        assert!((l[1] - (0.41 * s + 0.2 * c)).abs() < 1e-12);
        assert!((r[0] - (0.41 * c + 0.2 * s)).abs() < 1e-12);
        assert!((r[1] - (-0.41 * s + 0.2 * c)).abs() < 1e-12);
        let (l2, r2) = rotor_positions(&p, &[0.0, 0.0, -a, 0.0]);
        // Mirror symmetry about the vertical axis: the left rotor at -30° is the
        // right rotor at +30° reflected in x.
        assert!((l2[0] + r[0]).abs() < 1e-12 && (l2[1] - r[1]).abs() < 1e-12);
        assert!((r2[0] + l[0]).abs() < 1e-12 && (r2[1] - l[1]).abs() < 1e-12);
        // Rotor separation is always 2 d1.
        assert!(((r[0] - l[0]).hypot(r[1] - l[1]) - 0.82).abs() < 1e-12);
    }

    #[test]
    fn end_effector_direction() {
        let p = VehicleParams::default();
        let e = end_effector(&p, &[0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        assert!(
            e[0].abs() < 1e-12 && (e[1] + 1.0).abs() < 1e-12,
            "q7=pi/2 hangs down"
        );
        let e = end_effector(&p, &[0.0, 0.0, 0.2, -0.2]);
        assert!((e[0] - 1.0).abs() < 1e-12 && e[1].abs() < 1e-12);
    }

    #[test]
    fn corners_and_bounds_agree() {
        let p = VehicleParams::default();
        let f = Footprint::new(&p, &[0.5, 1.0, 0.3, 2.0]);
        let (lo, hi) = f.bounds();
        for c in f.corners().iter().chain(std::iter::once(&f.tip)) {
            assert!(c[0] >= lo[0] - 1e-12 && c[0] <= hi[0] + 1e-12);
            assert!(c[1] >= lo[1] - 1e-12 && c[1] <= hi[1] + 1e-12);
        }
        // The rotor centres lie on the top edge of the box (d3 = h/2, d1 + R = w/2).
        let (l, _) = rotor_positions(&p, &[0.5, 1.0, 0.3, 2.0]);
        let [_, _, tr, tl] = f.corners();
        let along = ((l[0] - tl[0]) * (tr[1] - tl[1]) - (l[1] - tl[1]) * (tr[0] - tl[0])).abs();
        assert!(along < 1e-12);
    }
}
