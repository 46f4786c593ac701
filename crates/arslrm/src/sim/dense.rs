//! The flight between two steps: the cubic Hermite interpolant of the step
//! states (positions `q`, their derivatives `u`), a Runge-Kutta step's usual
//! dense output (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.6: third
//! order, local error `O(h⁴)`, as RK3's own), and a bound on how fast the footprint moves along it.

use crate::dynamics::State;

/// The state at fraction `s ∈ [0, 1]` of the step `x0 → x1` of length `h`
/// \[s\]: the Hermite cubic of each coordinate and its derivative.
#[inline]
pub(crate) fn at(x0: &State, x1: &State, h: f64, s: f64) -> State {
    let (s2, s3) = (s * s, s * s * s);
    let (h00, h10, h01, h11) = (
        2.0 * s3 - 3.0 * s2 + 1.0,
        s3 - 2.0 * s2 + s,
        -2.0 * s3 + 3.0 * s2,
        s3 - s2,
    );
    let mut x = State::default();
    for i in 0..4 {
        // The rate as a s² + b s + c.
        let d = (x1.q[i] - x0.q[i]) / h;
        let (u0, u1) = (x0.u[i], x1.u[i]);
        let (a, b) = (3.0 * (u0 + u1) - 6.0 * d, 6.0 * d - 4.0 * u0 - 2.0 * u1);
        x.q[i] = h00 * x0.q[i] + h * (h10 * u0 + h11 * u1) + h01 * x1.q[i];
        x.u[i] = (a * s + b) * s + u0;
    }
    x
}

/// A bound on the speed of every footprint point along the step \[m/s\]
/// (`dynamics::speed_bound` of the interpolant's rates). The rate of a
/// Hermite cubic is a quadratic Bézier curve with control points
/// `u0, 3 (q1 - q0)/h - u0 - u1, u1`, so it stays in their convex hull
/// (Farin, *Curves and Surfaces for CAGD*, §4-5): the UAV's speed is at most
/// the largest control point's norm, the pitch and absolute arm rates
/// (`u5`, `u5 + u7`) at most their largest control point's magnitude.
#[inline]
pub(crate) fn speed_bound(x0: &State, x1: &State, h: f64, body_radius: f64, l_b: f64) -> f64 {
    let inv_h = 1.0 / h;
    // The middle control point of coordinate i.
    let mid = |i: usize| 3.0 * (x1.q[i] - x0.q[i]) * inv_h - x0.u[i] - x1.u[i];
    let (mx, mz, m5, m7) = (mid(0), mid(1), mid(2), mid(3));
    let v2 = (x0.u[0] * x0.u[0] + x0.u[1] * x0.u[1])
        .max(mx * mx + mz * mz)
        .max(x1.u[0] * x1.u[0] + x1.u[1] * x1.u[1]);
    let pitch = x0.u[2].abs().max(m5.abs()).max(x1.u[2].abs());
    let arm = (x0.u[2] + x0.u[3])
        .abs()
        .max((m5 + m7).abs())
        .max((x1.u[2] + x1.u[3]).abs());
    v2.sqrt() + pitch * body_radius + arm * l_b
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(q: [f64; 4], u: [f64; 4]) -> State {
        State { q, u }
    }

    #[test]
    fn ends_are_the_step_states() {
        let x0 = state([1.0, 2.0, 0.1, -0.5], [0.3, -0.2, 0.05, 1.0]);
        let x1 = state([1.1, 1.9, 0.12, -0.4], [0.2, -0.1, 0.0, 0.9]);
        assert_eq!(at(&x0, &x1, 0.005, 0.0), x0);
        let e = at(&x0, &x1, 0.005, 1.0);
        for i in 0..4 {
            assert!((e.q[i] - x1.q[i]).abs() < 1e-15);
            assert!((e.u[i] - x1.u[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn reproduces_a_cubic_exactly() {
        // q(t) = t³ - t² + 2t + 1 over [0.2, 0.7]: a Hermite cubic is exact.
        let q = |t: f64| t * t * t - t * t + 2.0 * t + 1.0;
        let u = |t: f64| 3.0 * t * t - 2.0 * t + 2.0;
        let (t0, h) = (0.2, 0.5);
        let x0 = state([q(t0); 4], [u(t0); 4]);
        let x1 = state([q(t0 + h); 4], [u(t0 + h); 4]);
        for k in 0..=20 {
            let s = k as f64 / 20.0;
            let x = at(&x0, &x1, h, s);
            assert!((x.q[0] - q(t0 + s * h)).abs() < 1e-14);
            assert!((x.u[0] - u(t0 + s * h)).abs() < 1e-13);
        }
    }

    #[test]
    fn speed_bound_covers_every_instant() {
        // A step whose speed peaks inside (u goes 1 → -1 through a larger
        // excursion): the bound must cover every sampled instant.
        let (br, lb) = (0.3, 1.0);
        let mut seed = 7u64;
        for _ in 0..500 {
            let mut r = || 2.0 * crate::lcg_unit(&mut seed) - 1.0;
            let x0 = state([r(), r(), r(), r()], [r(), r(), r(), r()]);
            let x1 = state(
                [
                    x0.q[0] + 0.01 * r(),
                    x0.q[1] + 0.01 * r(),
                    x0.q[2] + 0.01 * r(),
                    x0.q[3] + 0.01 * r(),
                ],
                [r(), r(), r(), r()],
            );
            let h = 0.005;
            let v = speed_bound(&x0, &x1, h, br, lb);
            for k in 0..=200 {
                let x = at(&x0, &x1, h, k as f64 / 200.0);
                let point = crate::dynamics::speed_bound(&x.u, br, lb);
                assert!(point <= v * (1.0 + 1e-12), "{point} > {v}");
            }
        }
    }
}
