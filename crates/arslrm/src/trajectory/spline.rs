//! Minimum-jerk splines through knots, and the time allocation that fits
//! them to the vehicle's limits.
//!
//! **Pieces.** A spline is a chain of quintic pieces; each is the quintic
//! Hermite interpolant of its two knots' position, velocity and acceleration
//! ([`Quintic`]), so position, velocity and acceleration are continuous by
//! construction (C²) and jerk is bounded.
//!
//! **Shape.** Given the durations, the free knots' velocities and
//! accelerations minimise the integrated squared jerk `∫ |d³q/dt³|² dt`
//! (the minimum-jerk criterion of Flash & Hogan, J. Neurosci. 5(7), 1985).
//! With the positions fixed this is an unconstrained quadratic programme in
//! the knots' free derivatives, solved in closed form as Richter, Bry & Roy
//! do for minimum snap ("Polynomial trajectory planning for aggressive
//! quadrotor flight in dense indoor environments", ISRR 2013, Springer
//! STAR 114, 2016, §3): one linear solve, here block tridiagonal because a
//! piece couples only its two knots ([`min_jerk_knots`]). At a free knot the
//! optimum also makes jerk and snap continuous. A knot marked as a stop
//! keeps `v = a = 0` (the first and last always do).
//!
//! **Time.** The durations are the pieces' times, scaled as in Mellinger &
//! Kumar ("Minimum snap trajectory generation and control for quadrotors",
//! ICRA 2011, §IV: a piece's velocity scales as `1/T`, its acceleration as
//! `1/T²`, its jerk as `1/T³`). [`allocate`] starts from the cruise time of
//! each piece and rescales every piece by its own worst limit ratio until
//! each is at (or below) its limits; a last uniform rescaling, which keeps
//! the shape, makes every piece satisfy them, and the result is checked at
//! every integration step.

use super::{Knot, SmoothReference};
use crate::math;

/// Position, velocity and acceleration of the three references `(x, z, q7)`
/// at a knot \[m, m/s, m/s²; rad, rad/s, rad/s²\].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KnotState {
    /// `(x, z, q7)`.
    pub q: [f64; 3],
    /// Their velocities.
    pub v: [f64; 3],
    /// Their accelerations.
    pub a: [f64; 3],
}

/// One piece: per axis the quintic `p(s) = Σ c_j s^j`, `s = t / T ∈ [0, 1]`,
/// interpolating its knots' position, velocity and acceleration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quintic {
    /// Coefficients of `s⁰ … s⁵` per axis.
    pub c: [[f64; 6]; 3],
    /// Duration `T` \[s\].
    pub t: f64,
}

/// A sample of a piece: `(q, v, a, jerk)` of the three axes.
pub type Sample = ([f64; 3], [f64; 3], [f64; 3], [f64; 3]);

impl Quintic {
    /// The quintic Hermite piece from `k0` to `k1` over `t` seconds: with
    /// `c0 = p0, c1 = T v0, c2 = T² a0 / 2` and the remaining end conditions
    /// `Δ = p1 - c0 - c1 - c2`, `V = T v1 - c1 - 2 c2`, `A = T² a1 - 2 c2`:
    /// `c3 = 10Δ - 4V + A/2`, `c4 = -15Δ + 7V - A`, `c5 = 6Δ - 3V + A/2`.
    #[allow(clippy::needless_range_loop)] // axis `i` indexes three arrays
    pub fn new(k0: &KnotState, k1: &KnotState, t: f64) -> Self {
        let mut c = [[0.0; 6]; 3];
        for i in 0..3 {
            let c0 = k0.q[i];
            let c1 = t * k0.v[i];
            let c2 = 0.5 * t * t * k0.a[i];
            let d = k1.q[i] - c0 - c1 - c2;
            let v = t * k1.v[i] - c1 - 2.0 * c2;
            let a = t * t * k1.a[i] - 2.0 * c2;
            c[i] = [
                c0,
                c1,
                c2,
                10.0 * d - 4.0 * v + 0.5 * a,
                -15.0 * d + 7.0 * v - a,
                6.0 * d - 3.0 * v + 0.5 * a,
            ];
        }
        Self { c, t }
    }

    /// Position at `s ∈ [0, 1]` (as [`Quintic::sample`]'s, bit for bit).
    #[inline]
    pub fn position(&self, s: f64) -> [f64; 3] {
        let mut q = [0.0; 3];
        for (qi, c) in q.iter_mut().zip(&self.c) {
            *qi = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
        }
        q
    }

    /// The peaks of speed, acceleration and jerk over `s = i / m`,
    /// `i = 0 ..= m` (each value as [`Quintic::sample`] gives it).
    pub fn peaks(&self, m: u64) -> Peaks {
        let (it, it2) = (1.0 / self.t, 1.0 / (self.t * self.t));
        let it3 = it2 * it;
        let (mut v2, mut a2, mut j2, mut w, mut al) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for i in 0..=m {
            let s = i as f64 / m as f64;
            let mut v = [0.0; 3];
            let mut a = [0.0; 3];
            let mut j = [0.0; 3];
            for ax in 0..3 {
                let c = &self.c[ax];
                v[ax] = (c[1]
                    + s * (2.0 * c[2] + s * (3.0 * c[3] + s * (4.0 * c[4] + s * 5.0 * c[5]))))
                    * it;
                a[ax] = (2.0 * c[2] + s * (6.0 * c[3] + s * (12.0 * c[4] + s * 20.0 * c[5]))) * it2;
                j[ax] = (6.0 * c[3] + s * (24.0 * c[4] + s * 60.0 * c[5])) * it3;
            }
            v2 = v2.max(v[0] * v[0] + v[1] * v[1]);
            a2 = a2.max(a[0] * a[0] + a[1] * a[1]);
            j2 = j2.max(j[0] * j[0] + j[1] * j[1]);
            w = w.max(v[2].abs());
            al = al.max(a[2].abs());
        }
        Peaks {
            v: v2.sqrt(),
            a: a2.sqrt(),
            j: j2.sqrt(),
            w,
            alpha: al,
        }
    }

    /// Position, velocity, acceleration and jerk (time derivatives) at `s ∈ [0, 1]`.
    #[inline]
    pub fn sample(&self, s: f64) -> Sample {
        let (it, it2) = (1.0 / self.t, 1.0 / (self.t * self.t));
        let it3 = it2 * it;
        let mut out = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
        for i in 0..3 {
            let c = &self.c[i];
            out.0[i] = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
            out.1[i] = (c[1]
                + s * (2.0 * c[2] + s * (3.0 * c[3] + s * (4.0 * c[4] + s * 5.0 * c[5]))))
                * it;
            out.2[i] = (2.0 * c[2] + s * (6.0 * c[3] + s * (12.0 * c[4] + s * 20.0 * c[5]))) * it2;
            out.3[i] = (6.0 * c[3] + s * (24.0 * c[4] + s * 60.0 * c[5])) * it3;
        }
        out
    }
}

/// `G[k][l] = ∫₀¹ H_k''' H_l''' ds` of the quintic Hermite basis in the
/// order `(p0, T v0, T² a0, p1, T v1, T² a1)` (exact integers).
const GRAM: [[f64; 6]; 6] = [
    [720.0, 360.0, 60.0, -720.0, 360.0, -60.0],
    [360.0, 192.0, 36.0, -360.0, 168.0, -24.0],
    [60.0, 36.0, 9.0, -60.0, 24.0, -3.0],
    [-720.0, -360.0, -60.0, 720.0, -360.0, 60.0],
    [360.0, 168.0, 24.0, -360.0, 192.0, -36.0],
    [-60.0, -24.0, -3.0, 60.0, -36.0, 9.0],
];

type M2 = [[f64; 2]; 2];
/// A block's right-hand side: rows `(v, a)`, one column per axis.
type R2 = [[f64; 3]; 2];

fn mul(a: &M2, b: &M2) -> M2 {
    [
        [
            a[0][0] * b[0][0] + a[0][1] * b[1][0],
            a[0][0] * b[0][1] + a[0][1] * b[1][1],
        ],
        [
            a[1][0] * b[0][0] + a[1][1] * b[1][0],
            a[1][0] * b[0][1] + a[1][1] * b[1][1],
        ],
    ]
}

fn mul_r(a: &M2, r: &R2) -> R2 {
    let mut o = [[0.0; 3]; 2];
    for j in 0..3 {
        o[0][j] = a[0][0] * r[0][j] + a[0][1] * r[1][j];
        o[1][j] = a[1][0] * r[0][j] + a[1][1] * r[1][j];
    }
    o
}

fn transpose(a: &M2) -> M2 {
    [[a[0][0], a[1][0]], [a[0][1], a[1][1]]]
}

fn inverse(a: &M2) -> M2 {
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let id = 1.0 / det;
    [[a[1][1] * id, -a[0][1] * id], [-a[1][0] * id, a[0][0] * id]]
}

/// The knots of the minimum-jerk spline through the positions `q` with piece
/// durations `t` \[s\] (`t.len() == q.len() - 1`, all `> 0`): the free
/// knots' velocities and accelerations minimise `Σ ∫ |jerk|² dt`; `stop[i]`
/// pins knot `i` at rest, and the first and last knots always are.
///
/// The normal equations are block tridiagonal in the knots' `(v, a)` (each
/// piece's cost `xᵀ Q x`, `x = (p0, v0, a0, p1, v1, a1)`, `Q = D G D / T⁵`,
/// `D = diag(1, T, T², 1, T, T²)`, couples only its two knots), symmetric
/// positive definite, and solved by block elimination (the block Thomas
/// algorithm) for the three axes at once.
pub fn min_jerk_knots(q: &[[f64; 3]], stop: &[bool], t: &[f64]) -> Vec<KnotState> {
    let n = q.len();
    assert!(n >= 2 && t.len() == n - 1 && stop.len() == n);
    let fixed = |j: usize| j == 0 || j == n - 1 || stop[j];
    let mut diag = vec![[[0.0; 2]; 2]; n];
    let mut up = vec![[[0.0; 2]; 2]; n - 1];
    let mut rhs = vec![[[0.0; 3]; 2]; n];
    for (i, &ti) in t.iter().enumerate() {
        let d = [1.0, ti, ti * ti, 1.0, ti, ti * ti];
        let s = 1.0 / (ti * ti * ti * ti * ti);
        let qq = |k: usize, l: usize| GRAM[k][l] * d[k] * d[l] * s;
        for r in 0..2 {
            for c in 0..2 {
                diag[i][r][c] += qq(1 + r, 1 + c);
                diag[i + 1][r][c] += qq(4 + r, 4 + c);
                up[i][r][c] += qq(1 + r, 4 + c);
            }
            for ax in 0..3 {
                rhs[i][r][ax] -= qq(1 + r, 0) * q[i][ax] + qq(1 + r, 3) * q[i + 1][ax];
                rhs[i + 1][r][ax] -= qq(4 + r, 0) * q[i][ax] + qq(4 + r, 3) * q[i + 1][ax];
            }
        }
    }
    // A fixed knot's (v, a) = 0: its row is the identity, its couplings go.
    for j in 0..n {
        if fixed(j) {
            diag[j] = [[1.0, 0.0], [0.0, 1.0]];
            rhs[j] = [[0.0; 3]; 2];
            if j > 0 {
                up[j - 1] = [[0.0; 2]; 2];
            }
            if j < n - 1 {
                up[j] = [[0.0; 2]; 2];
            }
        }
    }
    // Block elimination, then back substitution.
    let mut cp = vec![[[0.0; 2]; 2]; n];
    let mut dp = vec![[[0.0; 3]; 2]; n];
    for j in 0..n {
        let (m, r) = if j == 0 {
            (diag[0], rhs[0])
        } else {
            let lt = transpose(&up[j - 1]);
            let lc = mul(&lt, &cp[j - 1]);
            let ld = mul_r(&lt, &dp[j - 1]);
            let mut m = diag[j];
            let mut r = rhs[j];
            for a in 0..2 {
                for b in 0..2 {
                    m[a][b] -= lc[a][b];
                }
                for ax in 0..3 {
                    r[a][ax] -= ld[a][ax];
                }
            }
            (m, r)
        };
        let mi = inverse(&m);
        if j < n - 1 {
            cp[j] = mul(&mi, &up[j]);
        }
        dp[j] = mul_r(&mi, &r);
    }
    let mut y = vec![[[0.0; 3]; 2]; n];
    y[n - 1] = dp[n - 1];
    for j in (0..n - 1).rev() {
        let cy = mul_r(&cp[j], &y[j + 1]);
        for a in 0..2 {
            for ax in 0..3 {
                y[j][a][ax] = dp[j][a][ax] - cy[a][ax];
            }
        }
    }
    (0..n)
        .map(|j| KnotState {
            q: q[j],
            v: if fixed(j) { [0.0; 3] } else { y[j][0] },
            a: if fixed(j) { [0.0; 3] } else { y[j][1] },
        })
        .collect()
}

/// The limits a smooth reference is timed to: UAV speed, acceleration and
/// jerk (magnitudes in the `(x, z)` plane) and the arm's rate and angular
/// acceleration.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Limits {
    /// UAV speed \[m/s\].
    pub v: f64,
    /// UAV acceleration \[m/s²\].
    pub a: f64,
    /// UAV jerk \[m/s³\].
    pub j: f64,
    /// Arm joint rate \[rad/s\].
    pub w: f64,
    /// Arm joint angular acceleration \[rad/s²\].
    pub alpha: f64,
}

/// The largest values of a piece (or a whole reference) against [`Limits`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Peaks {
    /// UAV speed \[m/s\].
    pub v: f64,
    /// UAV acceleration \[m/s²\].
    pub a: f64,
    /// UAV jerk \[m/s³\].
    pub j: f64,
    /// Arm rate \[rad/s\].
    pub w: f64,
    /// Arm angular acceleration \[rad/s²\].
    pub alpha: f64,
}

impl Peaks {
    /// Folds one sample in.
    #[inline]
    pub fn add(&mut self, (_, v, a, j): &Sample) {
        self.v = self.v.max((v[0] * v[0] + v[1] * v[1]).sqrt());
        self.a = self.a.max((a[0] * a[0] + a[1] * a[1]).sqrt());
        self.j = self.j.max((j[0] * j[0] + j[1] * j[1]).sqrt());
        self.w = self.w.max(v[2].abs());
        self.alpha = self.alpha.max(a[2].abs());
    }

    /// The factor by which the piece's time must grow (> 1) or may shrink
    /// (< 1) to meet `lim` scaled by `slow ∈ (0, 1]`: the largest of the
    /// ratios `v / v_max`, `(a / a_max)^½`, `(j / j_max)^⅓` (and the arm's),
    /// the powers of a piece's time each scales with.
    pub fn ratio(&self, lim: &Limits, slow: f64) -> f64 {
        let s2 = slow * slow;
        (self.v / (slow * lim.v))
            .max((self.a / (s2 * lim.a)).sqrt())
            .max(cbrt(self.j / (s2 * slow * lim.j)))
            .max(self.w / (slow * lim.w))
            .max((self.alpha / (s2 * lim.alpha)).sqrt())
    }
}

/// `x^⅓` for `x ≥ 0` by Newton's iteration in plain arithmetic (the same
/// bits on every machine, unlike the C library's `cbrt`).
fn cbrt(x: f64) -> f64 {
    if x.is_nan() || x <= 0.0 || x.is_infinite() {
        return if x.is_nan() { x } else { x.max(0.0) };
    }
    // A start above the root (x ≥ 1: x itself; else 1), then Newton from
    // above converges monotonically.
    let mut r = if x >= 1.0 { x } else { 1.0 };
    for _ in 0..200 {
        let next = r - (r - x / (r * r)) / 3.0;
        if next >= r {
            break;
        }
        r = next;
    }
    r
}

/// Samples per piece in the allocation's peak estimates (ends included: `SAMPLES + 1`).
const SAMPLES: u64 = 16;
/// The share of each limit the sampled allocation aims at, so that the
/// peaks between samples stay within the limit (checked at every step).
const AIM: f64 = 0.99;
/// Allocation rounds (each a solve and a sampling of every piece).
const ROUNDS: usize = 60;
/// The most a round shortens a piece.
const SHRINK: f64 = 0.85;

/// The peaks of a piece, sampled at `SAMPLES + 1` evenly spaced points.
pub fn sampled_peaks(p: &Quintic) -> Peaks {
    p.peaks(SAMPLES)
}

/// A timed spline: the knots (with their steps) and the peaks it reaches at
/// the integration steps.
#[derive(Clone, Debug, PartialEq)]
pub struct Timed {
    /// Knots at whole controller periods, from step `k0`.
    pub knots: Vec<Knot>,
    /// The largest speed, acceleration and jerk over every integration step.
    pub peaks: Peaks,
}

/// Times the minimum-jerk spline through `q` (with `stop` as in
/// [`min_jerk_knots`]) to `lim`, piece `i` to `lim` scaled by `slow[i]`:
/// durations in whole periods of `period` steps of `dt`, at least
/// `t_min` \[s\], starting at step 0. Every piece is within its limits at
/// every integration step.
///
/// The cruise times (UAV length over its speed, arm rotation over its rate)
/// are first scaled uniformly to the largest [`Peaks::ratio`]: a uniform
/// scaling keeps the spline's shape (the minimum-jerk spline of times `sT`
/// is that of `T` slowed by `s`), so every piece is then within its limits
/// and the worst at one. Each round then shortens every piece by its own
/// slack (its ratio, by at most a factor 0.85, to a power that halves when a
/// round fails), solves the spline again and rescales it uniformly to be
/// feasible; a round is kept only when it shortens the whole. Every kept
/// iterate is feasible and shorter than the last, and the pieces end near
/// their limits: close to the least time for these knots (a descent, not an
/// optimum). The times are then rounded up to whole periods and the limits
/// checked at every integration step (rescaled again if rounding broke one).
pub fn allocate(
    q: &[[f64; 3]],
    stop: &[bool],
    slow: &[f64],
    lim: &Limits,
    dt: f64,
    period: u64,
    t_min: f64,
) -> Timed {
    let n = q.len() - 1;
    assert!(n >= 1 && slow.len() == n && stop.len() == n + 1);
    let aim = Limits {
        v: lim.v * AIM,
        a: lim.a * AIM,
        j: lim.j * AIM,
        w: lim.w * AIM,
        alpha: lim.alpha * AIM,
    };
    let mut t: Vec<f64> = (0..n)
        .map(|i| {
            let (a, b) = (q[i], q[i + 1]);
            let l = math::hypot(b[0] - a[0], b[1] - a[1]);
            (l / (slow[i] * lim.v))
                .max((b[2] - a[2]).abs() / (slow[i] * lim.w))
                .max(t_min)
        })
        .collect();
    let ratios = |t: &[f64]| -> Vec<f64> {
        let ks = min_jerk_knots(q, stop, t);
        (0..n)
            .map(|i| sampled_peaks(&Quintic::new(&ks[i], &ks[i + 1], t[i])).ratio(&aim, slow[i]))
            .collect()
    };
    // Scaled uniformly to its largest ratio: feasible, the worst piece at a limit.
    let feasible = |t: &mut Vec<f64>| -> Vec<f64> {
        let mut r = ratios(t);
        let m = r.iter().copied().fold(0.0, f64::max);
        if m > 0.0 && m.is_finite() {
            t.iter_mut().for_each(|x| *x *= m);
            r.iter_mut().for_each(|x| *x /= m);
        }
        r
    };
    let mut r = feasible(&mut t);
    let mut total: f64 = t.iter().sum();
    // Shorten every piece by its slack to the power β (β halves when a step
    // does not shorten the whole, and doubles back up to 1 when it does).
    let mut halvings = 0u32;
    for _ in 0..ROUNDS {
        let mut tn: Vec<f64> = t
            .iter()
            .zip(&r)
            .map(|(&ti, &ri)| {
                let mut f = ri.clamp(SHRINK, 1.0);
                for _ in 0..halvings {
                    f = f.sqrt();
                }
                (ti * f).max(t_min)
            })
            .collect();
        let rn = feasible(&mut tn);
        let sum: f64 = tn.iter().sum();
        if sum < total * (1.0 - 1e-9) {
            let gain = 1.0 - sum / total;
            (t, r, total) = (tn, rn, sum);
            halvings = halvings.saturating_sub(1);
            if gain < 1e-4 {
                break;
            }
        } else {
            halvings += 1;
            if halvings > 6 {
                break;
            }
        }
    }
    let period_s = period as f64 * dt;
    // Whole periods, checked at every step: a piece that a peak between the
    // samples took past its limit is slowed by its own ratio (the others
    // keep theirs); after a few rounds, all are (a uniform scaling).
    for round in 0.. {
        let steps: Vec<u64> = t
            .iter()
            .map(|&ti| ((ti / period_s - 1e-9).ceil().max(1.0) as u64) * period)
            .collect();
        let tt: Vec<f64> = steps.iter().map(|&s| s as f64 * dt).collect();
        let ks = min_jerk_knots(q, stop, &tt);
        let mut k = 0u64;
        let knots: Vec<Knot> = ks
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let kn = Knot {
                    k,
                    q: s.q,
                    v: s.v,
                    a: s.a,
                };
                if i < n {
                    k += steps[i];
                }
                kn
            })
            .collect();
        let r = SmoothReference { dt, knots };
        let (peaks, ratios) = r.step_peaks(lim, slow);
        let worst = ratios.iter().copied().fold(0.0, f64::max);
        if worst <= 1.0 {
            return Timed {
                knots: r.knots,
                peaks,
            };
        }
        for (ti, &ri) in t.iter_mut().zip(&ratios) {
            if round >= 4 {
                *ti = *ti * worst * (1.0 + 1e-6) + period_s;
            } else if ri > 1.0 {
                *ti = tt_of(*ti, period_s) * ri * (1.0 + 1e-6);
            }
        }
    }
    unreachable!("the loop returns")
}

/// `t` rounded up to whole periods of `period_s`, as the steps take it.
fn tt_of(t: f64, period_s: f64) -> f64 {
    (t / period_s - 1e-9).ceil().max(1.0) * period_s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn knot(q: [f64; 3], v: [f64; 3], a: [f64; 3]) -> KnotState {
        KnotState { q, v, a }
    }

    #[test]
    fn a_quintic_meets_its_end_conditions() {
        let k0 = knot([1.0, -2.0, 0.5], [0.3, -0.1, 0.2], [0.05, 0.4, -0.3]);
        let k1 = knot([2.5, 1.0, -1.0], [-0.2, 0.6, 0.1], [0.2, -0.1, 0.7]);
        let p = Quintic::new(&k0, &k1, 1.7);
        let (q0, v0, a0, _) = p.sample(0.0);
        let (q1, v1, a1, _) = p.sample(1.0);
        for i in 0..3 {
            assert!((q0[i] - k0.q[i]).abs() < 1e-12 && (q1[i] - k1.q[i]).abs() < 1e-12);
            assert!((v0[i] - k0.v[i]).abs() < 1e-12 && (v1[i] - k1.v[i]).abs() < 1e-12);
            assert!((a0[i] - k0.a[i]).abs() < 1e-12 && (a1[i] - k1.a[i]).abs() < 1e-11);
        }
        // Derivatives by central differences in time.
        let h = 1e-5;
        let s = 0.37;
        let (qm, vm, am, _) = p.sample(s - h / p.t);
        let (qp, vp, ap, _) = p.sample(s + h / p.t);
        let (_, v, a, j) = p.sample(s);
        for i in 0..3 {
            assert!(((qp[i] - qm[i]) / (2.0 * h) - v[i]).abs() < 1e-8);
            assert!(((vp[i] - vm[i]) / (2.0 * h) - a[i]).abs() < 1e-8);
            assert!(((ap[i] - am[i]) / (2.0 * h) - j[i]).abs() < 1e-7);
        }
    }

    #[test]
    fn rest_to_rest_is_the_minimum_jerk_profile() {
        // Both ends at rest: the piece is min-jerk's 10s³ - 15s⁴ + 6s⁵.
        let p = Quintic::new(
            &knot([0.0; 3], [0.0; 3], [0.0; 3]),
            &knot([2.0, -1.0, 0.5], [0.0; 3], [0.0; 3]),
            3.0,
        );
        for i in 0..=20 {
            let s = i as f64 / 20.0;
            let (sig, ds, dds) = super::super::min_jerk(s);
            let (q, v, a, _) = p.sample(s);
            for (ax, d) in [2.0, -1.0, 0.5].iter().enumerate() {
                assert!((q[ax] - d * sig).abs() < 1e-13);
                assert!((v[ax] - d * ds / 3.0).abs() < 1e-13);
                assert!((a[ax] - d * dds / 9.0).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn the_gram_matrix_is_the_jerk_integral() {
        // ∫ jerk² dt of a piece by Gauss-Legendre (exact for degree 4)
        // against xᵀ D G D x / T⁵.
        let k0 = knot([0.3, 0.0, 0.0], [0.5, 0.0, 0.0], [-0.2, 0.0, 0.0]);
        let k1 = knot([1.4, 0.0, 0.0], [0.1, 0.0, 0.0], [0.6, 0.0, 0.0]);
        let t = 1.3;
        let p = Quintic::new(&k0, &k1, t);
        let (r, w) = ((3.0f64 / 5.0).sqrt(), [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0]);
        let mut integral = 0.0;
        for (i, s) in [-r, 0.0, r].into_iter().enumerate() {
            let j = p.sample(0.5 * (s + 1.0)).3[0];
            integral += 0.5 * w[i] * j * j * t;
        }
        let x = [k0.q[0], k0.v[0], k0.a[0], k1.q[0], k1.v[0], k1.a[0]];
        let d = [1.0, t, t * t, 1.0, t, t * t];
        let mut quad = 0.0;
        for k in 0..6 {
            for l in 0..6 {
                quad += x[k] * d[k] * GRAM[k][l] * d[l] * x[l];
            }
        }
        quad /= t.powi(5);
        assert!(
            (integral - quad).abs() < 1e-10 * quad,
            "{integral} vs {quad}"
        );
    }

    /// The spline's total squared jerk.
    fn jerk_cost(q: &[[f64; 3]], t: &[f64], ks: &[KnotState]) -> f64 {
        let (r, w) = ((3.0f64 / 5.0).sqrt(), [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0]);
        let mut c = 0.0;
        for i in 0..q.len() - 1 {
            let p = Quintic::new(&ks[i], &ks[i + 1], t[i]);
            for (g, s) in [-r, 0.0, r].into_iter().enumerate() {
                let j = p.sample(0.5 * (s + 1.0)).3;
                c += 0.5 * w[g] * t[i] * (j[0] * j[0] + j[1] * j[1] + j[2] * j[2]);
            }
        }
        c
    }

    #[test]
    fn the_solved_knots_minimise_the_jerk_and_make_it_continuous() {
        let q = [
            [0.0, 0.0, 0.0],
            [1.0, 0.5, 0.3],
            [2.0, 0.2, -0.4],
            [2.5, 1.5, 0.1],
            [4.0, 1.0, 0.2],
        ];
        let t = [1.2, 0.9, 1.7, 1.1];
        let stop = [false; 5];
        let ks = min_jerk_knots(&q, &stop, &t);
        let best = jerk_cost(&q, &t, &ks);
        // Any perturbation of a free derivative raises the cost.
        for j in 1..4 {
            for ax in 0..3 {
                for (d, e) in [(1e-3, 0.0), (-1e-3, 0.0), (0.0, 1e-3), (0.0, -1e-3)] {
                    let mut p = ks.clone();
                    p[j].v[ax] += d;
                    p[j].a[ax] += e;
                    assert!(jerk_cost(&q, &t, &p) > best, "knot {j} axis {ax}");
                }
            }
        }
        // Ends at rest; jerk and snap continuous at the free knots.
        assert_eq!(ks[0].v, [0.0; 3]);
        assert_eq!(ks[4].a, [0.0; 3]);
        for j in 1..4 {
            let a = Quintic::new(&ks[j - 1], &ks[j], t[j - 1]);
            let b = Quintic::new(&ks[j], &ks[j + 1], t[j]);
            let (ja, jb) = (a.sample(1.0).3, b.sample(0.0).3);
            for ax in 0..3 {
                assert!(
                    (ja[ax] - jb[ax]).abs() < 1e-8 * (1.0 + ja[ax].abs()),
                    "{j} {ax}"
                );
                let sa = (24.0 * a.c[ax][4] + 120.0 * a.c[ax][5]) / a.t.powi(4);
                let sb = 24.0 * b.c[ax][4] / b.t.powi(4);
                assert!((sa - sb).abs() < 1e-7 * (1.0 + sa.abs()), "snap {j} {ax}");
            }
        }
    }

    #[test]
    fn a_stop_knot_is_at_rest() {
        let q = [[0.0; 3], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [2.0, 1.0, 0.0]];
        let ks = min_jerk_knots(&q, &[false, true, false, false], &[1.0, 1.0, 1.0]);
        assert_eq!(ks[1].v, [0.0; 3]);
        assert_eq!(ks[1].a, [0.0; 3]);
        assert!(ks[2].v[0] != 0.0);
    }

    #[test]
    fn collinear_knots_stay_on_their_line_and_mirror() {
        // Equal pieces along a line: the knots move forward along it, and
        // the spline is symmetric in time (v even, a odd about the middle).
        let q: Vec<[f64; 3]> = (0..=6).map(|i| [i as f64 * 0.5, 0.0, 0.0]).collect();
        let ks = min_jerk_knots(&q, &[false; 7], &[0.7; 6]);
        for (i, k) in ks.iter().enumerate() {
            assert_eq!((k.v[1], k.a[1], k.v[2], k.a[2]), (0.0, 0.0, 0.0, 0.0));
            assert!(k.v[0] >= 0.0);
            let m = &ks[6 - i];
            assert!((k.v[0] - m.v[0]).abs() < 1e-12 && (k.a[0] + m.a[0]).abs() < 1e-12);
        }
        assert!(ks[1..6].iter().all(|k| k.v[0] > 0.0));
    }

    #[test]
    fn newton_cube_roots() {
        for x in [0.0, 1e-9, 0.3, 1.0, 8.0, 27.5, 1e9] {
            let r = cbrt(x);
            assert!((r * r * r - x).abs() <= 1e-12 * x.max(1e-300), "{x}: {r}");
        }
    }

    #[test]
    fn allocation_meets_every_limit_at_every_step() {
        let q = [
            [1.5, 10.0, 0.0],
            [3.0, 10.0, -0.5],
            [6.9, 9.5, -1.8],
            [6.9, 8.2, -1.2],
            [5.5, 6.8, -1.0],
            [1.4, 7.3, -2.8],
        ];
        let lim = Limits {
            v: 0.8,
            a: 1.5,
            j: 3.0,
            w: 0.8,
            alpha: 1.5,
        };
        let slow = [1.0, 1.0, 0.5, 1.0, 1.0];
        let stop = [false, false, false, true, false, false];
        let timed = allocate(&q, &stop, &slow, &lim, 1e-3, 5, 0.1);
        let r = SmoothReference {
            dt: 1e-3,
            knots: timed.knots.clone(),
        };
        let (pk, ratios) = r.step_peaks(&lim, &slow);
        assert!(ratios.iter().all(|&x| x <= 1.0), "{pk:?} {ratios:?}");
        assert_eq!(pk, timed.peaks);
        // Each limit is reached somewhere (the allocation is tight).
        assert!(pk.v > 0.95 * lim.v, "{pk:?}");
        for (i, k) in r.knots.iter().enumerate() {
            assert_eq!(k.k % 5, 0);
            assert_eq!(k.q, q[i]);
        }
        assert_eq!(r.knots[3].v, [0.0; 3]);
        // The slowed piece keeps half the limits.
        let p = Quintic::new(
            &r.knots[2].state(),
            &r.knots[3].state(),
            (r.knots[3].k - r.knots[2].k) as f64 * 1e-3,
        );
        assert!(sampled_peaks(&p).ratio(&lim, 0.5) <= 1.0 + 1e-9);
    }
}
