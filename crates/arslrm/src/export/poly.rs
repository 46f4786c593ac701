//! A plan's reference as polynomial pieces in time: what the `poly` format
//! writes and what every other format is evaluated from (analytically, up
//! to the fourth derivative; nothing is differentiated numerically).

use crate::trajectory::{PlanReference, Segment, SmoothReference};
use serde::Serialize;

/// One piece of the reference on `[t0, t0 + duration]`: per axis
/// `(x, z, q7)` the quintic `p(τ) = Σ c_j τ^j`, `τ = t - t0` in seconds
/// \[m, m, rad\]. A hold is a piece whose only non-zero coefficient is `c_0`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Piece {
    /// Start \[s\] from the plan's start.
    pub t0: f64,
    /// Length \[s\] (the coefficients' time scale).
    pub duration: f64,
    /// End \[s\]: the end step times the step, as the reference counts it
    /// (`t0 + duration` up to rounding), so that a knot's instant belongs to
    /// the piece that starts there, as in the reference.
    pub t1: f64,
    /// Coefficients of `τ⁰ … τ⁵` per axis `(x, z, q7)`.
    pub c: [[f64; 6]; 3],
}

/// `(position, velocity, acceleration, jerk, snap)` of the three axes.
pub type Derivatives = [[f64; 3]; 5];

impl Piece {
    /// A hold at `q` over `[t0, t0 + duration]`.
    fn hold(t0: f64, t1: f64, q: [f64; 3]) -> Self {
        let mut c = [[0.0; 6]; 3];
        for (ci, qi) in c.iter_mut().zip(q) {
            ci[0] = qi;
        }
        Self {
            t0,
            duration: t1 - t0,
            t1,
            c,
        }
    }

    /// A rest-to-rest segment: `from + Δ σ(τ/T)`, `σ(s) = 10s³ - 15s⁴ + 6s⁵`.
    fn segment(s: &Segment, dt: f64) -> Self {
        let tt = s.n as f64 * dt;
        let (t3, t4, t5) = (tt * tt * tt, tt * tt * tt * tt, tt * tt * tt * tt * tt);
        let c = std::array::from_fn(|i| {
            let d = s.delta[i];
            [
                s.from[i],
                0.0,
                0.0,
                10.0 * d / t3,
                -15.0 * d / t4,
                6.0 * d / t5,
            ]
        });
        Self {
            t0: s.k0 as f64 * dt,
            duration: tt,
            t1: s.k_end() as f64 * dt,
            c,
        }
    }

    /// Position and its first four time derivatives at `t` (clamped to the piece).
    pub fn eval(&self, t: f64) -> Derivatives {
        let x = (t - self.t0).clamp(0.0, self.duration);
        let mut out = [[0.0; 3]; 5];
        for (i, c) in self.c.iter().enumerate() {
            out[0][i] = c[0] + x * (c[1] + x * (c[2] + x * (c[3] + x * (c[4] + x * c[5]))));
            out[1][i] =
                c[1] + x * (2.0 * c[2] + x * (3.0 * c[3] + x * (4.0 * c[4] + x * 5.0 * c[5])));
            out[2][i] = 2.0 * c[2] + x * (6.0 * c[3] + x * (12.0 * c[4] + x * 20.0 * c[5]));
            out[3][i] = 6.0 * c[3] + x * (24.0 * c[4] + x * 60.0 * c[5]);
            out[4][i] = 24.0 * c[4] + x * 120.0 * c[5];
        }
        out
    }
}

/// The pieces of `reference` from 0 to `t_end` \[s\] (the motion, then the
/// inspection hover), gaps and the hover as holds.
pub fn pieces(reference: &PlanReference, t_end: f64) -> Vec<Piece> {
    let mut out: Vec<Piece> = Vec::new();
    let push = |p: Piece, out: &mut Vec<Piece>| {
        let (t, q) = match out.last() {
            Some(last) => (last.t1, last.eval(last.t1)[0]),
            None => (0.0, p.eval(p.t0)[0]),
        };
        if p.t0 > t {
            out.push(Piece::hold(t, p.t0, q));
        }
        out.push(p);
    };
    match reference {
        PlanReference::RestToRest(r) => {
            for s in &r.segments {
                push(Piece::segment(s, r.dt), &mut out);
            }
        }
        PlanReference::Smooth(r) => {
            for i in 0..r.knots.len().saturating_sub(1) {
                push(smooth_piece(r, i), &mut out);
            }
        }
    }
    let (t, q) = match out.last() {
        Some(last) => (last.t1, last.eval(last.t1)[0]),
        None => (0.0, start_of(reference)),
    };
    if t_end > t || out.is_empty() {
        out.push(Piece::hold(t, t_end.max(t), q));
    }
    out
}

/// Where a reference with no motion holds.
fn start_of(reference: &PlanReference) -> [f64; 3] {
    match reference {
        PlanReference::RestToRest(r) => r.segments.first().map_or([0.0; 3], |s| s.from),
        PlanReference::Smooth(r) => r.knots.first().map_or([0.0; 3], |k| k.q),
    }
}

/// Piece `i` of a smooth reference: its quintic in `s = τ/T`, rescaled to `τ`.
fn smooth_piece(r: &SmoothReference, i: usize) -> Piece {
    let q = r.piece(i);
    let mut c = q.c;
    for ci in &mut c {
        let mut scale = 1.0;
        for cj in ci.iter_mut() {
            *cj /= scale;
            scale *= q.t;
        }
    }
    Piece {
        t0: r.knots[i].k as f64 * r.dt,
        duration: q.t,
        t1: r.knots[i + 1].k as f64 * r.dt,
        c,
    }
}

/// The piece holding `t` (the first or the last outside them); `pieces` is
/// non-empty and in time order.
pub fn piece_at(pieces: &[Piece], t: f64) -> &Piece {
    let i = pieces.partition_point(|p| p.t1 <= t);
    &pieces[i.min(pieces.len() - 1)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{Knot, PathReference, ReferenceSource};

    #[test]
    fn pieces_equal_the_reference_at_every_step() {
        let dt = 0.005;
        let path = PathReference {
            dt,
            segments: vec![
                Segment {
                    k0: 0,
                    n: 300,
                    from: [-4.0, 2.0, 1.5],
                    delta: [2.0, 0.5, -1.0],
                },
                Segment {
                    k0: 300,
                    n: 220,
                    from: [-2.0, 2.5, 0.5],
                    delta: [3.0, -0.2, 0.3],
                },
            ],
        };
        let smooth = SmoothReference {
            dt,
            knots: vec![
                Knot {
                    k: 0,
                    q: [-4.0, 2.0, 1.5],
                    v: [0.0; 3],
                    a: [0.0; 3],
                },
                Knot {
                    k: 250,
                    q: [-2.0, 2.5, 0.5],
                    v: [0.8, 0.1, -0.2],
                    a: [0.1, -0.05, 0.02],
                },
                Knot {
                    k: 480,
                    q: [1.0, 2.3, 0.8],
                    v: [0.0; 3],
                    a: [0.0; 3],
                },
            ],
        };
        for r in [
            PlanReference::RestToRest(path),
            PlanReference::Smooth(smooth),
        ] {
            let k_end = r.k_end() + 200;
            let ps = pieces(&r, k_end as f64 * dt);
            // Contiguous, from 0 to the end of the hover.
            assert_eq!(ps[0].t0, 0.0);
            for w in ps.windows(2) {
                assert!((w[0].t1 - w[1].t0).abs() < 1e-12);
            }
            assert!((ps.last().unwrap().t1 - k_end as f64 * dt).abs() < 1e-12);
            for k in 0..=k_end {
                let t = k as f64 * dt;
                let d = piece_at(&ps, t).eval(t);
                let (q, v, a, j) = r.sample(k);
                let x = r.at(k);
                assert_eq!(x.q, q);
                for i in 0..3 {
                    assert!((d[0][i] - q[i]).abs() < 1e-12, "{k} q{i}");
                    assert!((d[1][i] - v[i]).abs() < 1e-11, "{k} v{i}");
                    assert!((d[2][i] - a[i]).abs() < 1e-10, "{k} a{i}");
                    assert!((d[3][i] - j[i]).abs() < 1e-8, "{k} j{i}");
                }
            }
            // Snap is the derivative of jerk (central difference of the
            // analytic jerk inside a piece).
            let p = &ps[1];
            let (t, h) = (p.t0 + 0.37 * p.duration, 1e-5);
            let fd = (p.eval(t + h)[3][0] - p.eval(t - h)[3][0]) / (2.0 * h);
            assert!((fd - p.eval(t)[4][0]).abs() < 1e-6 * (1.0 + fd.abs()));
        }
    }
}
