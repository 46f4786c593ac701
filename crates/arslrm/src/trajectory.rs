//! The reference trajectory the controller tracks: rest-to-rest minimum-jerk
//! segments (one per tree edge) chained into a path, sampled at step `k`.
//!
//! The same polynomial [`min_jerk`] times the edges, prices them
//! (the planner's cost model) and drives the simulator, so what the planner
//! prices is exactly what is flown.

use crate::angles::wrap_angle;

/// A reference sample for `(q1, q3, q7)`: positions, velocities, accelerations.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reference {
    /// `(x, z, q7)` \[m, m, rad\].
    pub q: [f64; 3],
    /// Their time derivatives.
    pub v: [f64; 3],
    /// Their second time derivatives.
    pub a: [f64; 3],
}

/// The minimum-jerk profile `σ(s) = 10s³ - 15s⁴ + 6s⁵` at `s ∈ [0, 1]`:
/// `(σ, dσ/ds, d²σ/ds²)`. Rest to rest: `σ' = σ'' = 0` at both ends.
///
/// ```
/// use arslrm::trajectory::{min_jerk, MIN_JERK_PEAK};
/// assert_eq!(min_jerk(0.0), (0.0, 0.0, 0.0));
/// assert_eq!(min_jerk(1.0), (1.0, 0.0, 0.0));
/// assert_eq!(min_jerk(0.5).1, MIN_JERK_PEAK); // peak speed at mid-course
/// ```
#[inline]
pub fn min_jerk(s: f64) -> (f64, f64, f64) {
    let s2 = s * s;
    (
        s2 * s * (10.0 - 15.0 * s + 6.0 * s2),
        30.0 * s2 * (1.0 - 2.0 * s + s2),
        60.0 * s * (1.0 - 3.0 * s + 2.0 * s2),
    )
}

/// Ratio of the peak to the mean speed of a minimum-jerk motion (`σ'(½)`).
pub const MIN_JERK_PEAK: f64 = 1.875;

/// `(Δx, Δz, Δq7)` from `a` to `b`, the arm the short way round.
#[inline]
pub fn delta(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [b[0] - a[0], b[1] - a[1], wrap_angle(b[2] - a[2])]
}

/// A time-parameterized reference for `(q1, q3, q7)`, sampled at step `k`.
pub trait ReferenceSource {
    /// Reference at step `k` (time `k · dt`).
    fn at(&self, k: u64) -> Reference;
}

impl<R: ReferenceSource + ?Sized> ReferenceSource for &R {
    #[inline]
    fn at(&self, k: u64) -> Reference {
        (**self).at(k)
    }
}

/// Minimum-jerk rest-to-rest motion from `from` to `from + delta` over steps
/// `[k0, k0 + n]` along [`min_jerk`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Segment {
    /// First step.
    pub k0: u64,
    /// Duration in steps (> 0).
    pub n: u64,
    /// Start `(x, z, q7)`.
    pub from: [f64; 3],
    /// Displacement `(Δx, Δz, Δq7)`.
    pub delta: [f64; 3],
}

impl Segment {
    /// Last step of the segment.
    pub fn k_end(&self) -> u64 {
        self.k0 + self.n
    }

    /// End point `from + delta`.
    pub fn to(&self) -> [f64; 3] {
        [
            self.from[0] + self.delta[0],
            self.from[1] + self.delta[1],
            self.from[2] + self.delta[2],
        ]
    }

    /// Reference at step `k`, clamped to the segment.
    #[inline]
    pub fn eval(&self, k: u64, dt: f64) -> Reference {
        let kk = k.clamp(self.k0, self.k_end()) - self.k0;
        let s = kk as f64 / self.n as f64;
        let tt = self.n as f64 * dt;
        let (p, dp, ddp) = min_jerk(s);
        let (v, a) = (dp / tt, ddp / (tt * tt));
        let mut r = Reference::default();
        for i in 0..3 {
            r.q[i] = self.from[i] + self.delta[i] * p;
            r.v[i] = self.delta[i] * v;
            r.a[i] = self.delta[i] * a;
        }
        r
    }
}

/// A reference made of consecutive [`Segment`]s; before the first it holds the
/// start, after the last it holds the end.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PathReference {
    /// Integration step the step counts refer to \[s\].
    pub dt: f64,
    /// Segments in time order.
    pub segments: Vec<Segment>,
}

impl PathReference {
    /// Last step of the motion.
    pub fn k_end(&self) -> u64 {
        self.segments.last().map_or(0, |s| s.k_end())
    }
}

impl ReferenceSource for PathReference {
    #[inline]
    fn at(&self, k: u64) -> Reference {
        if self.segments.is_empty() {
            return Reference::default();
        }
        let i = self.segments.partition_point(|s| s.k_end() <= k);
        let i = i.min(self.segments.len() - 1);
        self.segments[i].eval(k, self.dt)
    }
}

/// One segment with its step length: the reference of a single tree edge.
#[derive(Clone, Copy, Debug)]
pub struct SegmentRef {
    /// The motion.
    pub seg: Segment,
    /// Step \[s\].
    pub dt: f64,
}

impl ReferenceSource for SegmentRef {
    #[inline]
    fn at(&self, k: u64) -> Reference {
        self.seg.eval(k, self.dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_jerk_segment_is_rest_to_rest() {
        let seg = Segment {
            k0: 100,
            n: 1000,
            from: [1.0, 2.0, 3.0],
            delta: [2.0, -1.0, 0.5],
        };
        let a = seg.eval(100, 1e-3);
        let b = seg.eval(1100, 1e-3);
        assert_eq!(a.q, [1.0, 2.0, 3.0]);
        assert_eq!(b.q, seg.to());
        for i in 0..3 {
            assert_eq!(a.v[i], 0.0);
            assert!(b.v[i].abs() < 1e-12 && b.a[i].abs() < 1e-9);
        }
        // Velocity is the derivative of position (central difference).
        let dt = 1e-3;
        let m = seg.eval(500, dt);
        let p = seg.eval(501, dt);
        let n = seg.eval(499, dt);
        for i in 0..3 {
            assert!(((p.q[i] - n.q[i]) / (2.0 * dt) - m.v[i]).abs() < 1e-4);
            assert!(((p.v[i] - n.v[i]) / (2.0 * dt) - m.a[i]).abs() < 1e-3);
        }
    }
}
