//! The reference trajectories the controller tracks, sampled at step `k`:
//!
//! * [`PathReference`]: rest-to-rest minimum-jerk segments, one per tree
//!   edge, chained into a path (the paper's: the vehicle stops at every
//!   waypoint). The same polynomial [`min_jerk`] times the edges, prices them
//!   (the planner's cost model) and drives the simulator, so what the
//!   planner prices is exactly what is flown.
//! * [`SmoothReference`]: a minimum-jerk spline through the path's
//!   waypoints ([`spline`]), continuous in velocity and acceleration,
//!   passing intermediate waypoints without stopping, timed to the
//!   vehicle's limits.
//! * [`PlanReference`]: either, as a plan flies it.

pub mod spline;

use crate::angles::wrap_angle;
use spline::{KnotState, Limits, Peaks, Quintic};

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

impl PathReference {
    /// Jerk at step `k` (`Δ σ‴(s) / T³` of its segment; 0 before the first
    /// and after the last).
    pub fn jerk(&self, k: u64) -> [f64; 3] {
        let i = self.segments.partition_point(|s| s.k_end() <= k);
        let Some(seg) = self.segments.get(i) else {
            return [0.0; 3];
        };
        if k < seg.k0 {
            return [0.0; 3];
        }
        let s = (k - seg.k0) as f64 / seg.n as f64;
        let tt = seg.n as f64 * self.dt;
        // σ‴ of 10s³ - 15s⁴ + 6s⁵.
        let j = (60.0 - 360.0 * s + 360.0 * s * s) / (tt * tt * tt);
        [seg.delta[0] * j, seg.delta[1] * j, seg.delta[2] * j]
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

/// A knot of a [`SmoothReference`]: at step `k` the reference is at `q`
/// with velocity `v` and acceleration `a` (`(x, z, q7)`, the arm unwrapped:
/// it turns continuously, past ±π if need be).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Knot {
    /// Step.
    pub k: u64,
    /// `(x, z, q7)` \[m, m, rad\].
    pub q: [f64; 3],
    /// Their velocities \[m/s, m/s, rad/s\].
    pub v: [f64; 3],
    /// Their accelerations \[m/s², m/s², rad/s²\].
    pub a: [f64; 3],
}

impl Knot {
    /// Its position, velocity and acceleration.
    pub fn state(&self) -> KnotState {
        KnotState {
            q: self.q,
            v: self.v,
            a: self.a,
        }
    }
}

/// A smooth reference: quintic Hermite pieces between consecutive
/// [`Knot`]s (position, velocity and acceleration continuous; see
/// [`spline`]). Before the first knot it holds the first; after the last,
/// the last, at rest. The first and last knots are at rest.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SmoothReference {
    /// Integration step the step counts refer to \[s\].
    pub dt: f64,
    /// Knots in step order (at least two, steps strictly increasing).
    pub knots: Vec<Knot>,
}

impl SmoothReference {
    /// Last step of the motion (the last knot's).
    pub fn k_end(&self) -> u64 {
        self.knots.last().map_or(0, |k| k.k)
    }

    /// Piece `i` (from knot `i` to knot `i + 1`).
    pub fn piece(&self, i: usize) -> Quintic {
        let (a, b) = (&self.knots[i], &self.knots[i + 1]);
        Quintic::new(&a.state(), &b.state(), (b.k - a.k) as f64 * self.dt)
    }

    /// The piece that holds steps `k0 ..= k1`, with its first step and
    /// length in steps (None when they span more than one piece, or lie
    /// outside the motion).
    pub fn piece_of(&self, k0: u64, k1: u64) -> Option<(Quintic, u64, u64)> {
        let i = self.knots.partition_point(|kn| kn.k <= k0);
        if i == 0 || i >= self.knots.len() || k1 > self.knots[i].k {
            return None;
        }
        let (a, b) = (self.knots[i - 1].k, self.knots[i].k);
        Some((self.piece(i - 1), a, b - a))
    }

    /// Position, velocity, acceleration and jerk at step `k`.
    pub fn sample(&self, k: u64) -> spline::Sample {
        let n = self.knots.len();
        if n == 0 {
            return Default::default();
        }
        let i = self.knots.partition_point(|kn| kn.k <= k);
        if i == 0 || i >= n {
            let kn = if i == 0 {
                &self.knots[0]
            } else {
                &self.knots[n - 1]
            };
            return (kn.q, [0.0; 3], [0.0; 3], [0.0; 3]);
        }
        let (a, b) = (&self.knots[i - 1], &self.knots[i]);
        let s = (k - a.k) as f64 / (b.k - a.k) as f64;
        self.piece(i - 1).sample(s)
    }

    /// The largest UAV speed, acceleration and jerk and arm rate and
    /// acceleration over every integration step, and each piece's ratio
    /// ([`Peaks::ratio`]) to `lim` scaled by `slow[piece]` (1 where `slow`
    /// has no entry) over its steps.
    pub fn step_peaks(&self, lim: &Limits, slow: &[f64]) -> (Peaks, Vec<f64>) {
        let mut all = Peaks::default();
        let mut ratios = Vec::with_capacity(self.knots.len());
        for i in 0..self.knots.len().saturating_sub(1) {
            let n = self.knots[i + 1].k - self.knots[i].k;
            let pk = self.piece(i).peaks(n);
            ratios.push(pk.ratio(lim, slow.get(i).copied().unwrap_or(1.0)));
            all.v = all.v.max(pk.v);
            all.a = all.a.max(pk.a);
            all.j = all.j.max(pk.j);
            all.w = all.w.max(pk.w);
            all.alpha = all.alpha.max(pk.alpha);
        }
        (all, ratios)
    }
}

impl ReferenceSource for SmoothReference {
    #[inline]
    fn at(&self, k: u64) -> Reference {
        let (q, v, a, _) = self.sample(k);
        Reference { q, v, a }
    }
}

/// What a plan flies: the paper's rest-to-rest path or a smooth trajectory.
#[derive(Clone, Debug, PartialEq)]
pub enum PlanReference {
    /// Rest-to-rest minimum-jerk segments, one per path edge.
    RestToRest(PathReference),
    /// A minimum-jerk spline through the path's waypoints.
    Smooth(SmoothReference),
}

impl PlanReference {
    /// Last step of the motion (before the inspection hover).
    pub fn k_end(&self) -> u64 {
        match self {
            PlanReference::RestToRest(r) => r.k_end(),
            PlanReference::Smooth(r) => r.k_end(),
        }
    }

    /// Integration step \[s\].
    pub fn dt(&self) -> f64 {
        match self {
            PlanReference::RestToRest(r) => r.dt,
            PlanReference::Smooth(r) => r.dt,
        }
    }

    /// The same reference counted in steps `m` times finer (`dt / m`): every
    /// segment's and knot's step times `m`, so that step `m k` here is step
    /// `k` there and the curve in time is the same.
    pub fn refined(&self, m: u64) -> PlanReference {
        let dt = self.dt() / m as f64;
        match self {
            PlanReference::RestToRest(r) => PlanReference::RestToRest(PathReference {
                dt,
                segments: r
                    .segments
                    .iter()
                    .map(|s| Segment {
                        k0: s.k0 * m,
                        n: s.n * m,
                        ..*s
                    })
                    .collect(),
            }),
            PlanReference::Smooth(r) => PlanReference::Smooth(SmoothReference {
                dt,
                knots: r.knots.iter().map(|k| Knot { k: k.k * m, ..*k }).collect(),
            }),
        }
    }

    /// Rest-to-rest or smooth.
    pub fn kind(&self) -> TrajectoryKind {
        match self {
            PlanReference::RestToRest(_) => TrajectoryKind::RestToRest,
            PlanReference::Smooth(_) => TrajectoryKind::Smooth,
        }
    }

    /// Position, velocity, acceleration and jerk at step `k`.
    pub fn sample(&self, k: u64) -> spline::Sample {
        match self {
            PlanReference::Smooth(r) => r.sample(k),
            PlanReference::RestToRest(r) => {
                let x = r.at(k);
                (x.q, x.v, x.a, r.jerk(k))
            }
        }
    }
}

impl ReferenceSource for PlanReference {
    #[inline]
    fn at(&self, k: u64) -> Reference {
        match self {
            PlanReference::RestToRest(r) => r.at(k),
            PlanReference::Smooth(r) => r.at(k),
        }
    }
}

/// The two kinds of reference a plan may fly.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum TrajectoryKind {
    /// The paper's: rest-to-rest minimum-jerk edges, a stop at every waypoint.
    RestToRest,
    /// A minimum-jerk spline through the waypoints, timed to the limits.
    Smooth,
}

impl TrajectoryKind {
    /// `rest_to_rest` or `smooth`.
    pub fn name(self) -> &'static str {
        match self {
            TrajectoryKind::RestToRest => "rest_to_rest",
            TrajectoryKind::Smooth => "smooth",
        }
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
