//! The exported trajectory sampled at a rate: the reference and its
//! derivatives (analytic, [`super::poly`]), the controller's model-inversion
//! feed-forward, the world frames, and what the validated flight predicts.

use super::poly::{piece_at, Derivatives, Piece};
use crate::dynamics::Model;
use crate::frame::{WorldFrame, V3};
use crate::math;
use crate::sim::Trace;

/// One exported instant. Plane quantities are `(x, z, q7)`; world vectors
/// are the UAV's centre of mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// Time from the plan's start \[s\].
    pub t: f64,
    /// Reference `(x, z, q7)` and its four time derivatives (plane).
    pub d: Derivatives,
    /// Feed-forward pitch `atan2(a_x, g + a_z)` \[rad\], its rate and acceleration.
    pub pitch: [f64; 3],
    /// Feed-forward `(F3, T2, T7)` \[N, N m, N m\] (see [`feed_forward`]).
    pub ff: [f64; 3],
    /// Position, velocity, acceleration and jerk in ENU.
    pub enu: [V3; 4],
    /// The same in NED.
    pub ned: [V3; 4],
    /// WGS84 `(lat°, lon°, h)` of the position (frames with a geodetic origin).
    pub geodetic: Option<[f64; 3]>,
    /// What the validated flight predicts here: `(τ left, τ right, clearance
    /// [m])`, linear between its steps (NaN past its end).
    pub predicted: [f64; 3],
    /// The flown configuration `(q1, q3, q5, q7)` of the validated flight
    /// (linear between steps; NaN past its end).
    pub flown: [f64; 4],
}

/// The controller's model-inversion blocks (section 2.3) evaluated on the
/// reference with zero tracking error: the pitch that tilts the lift onto
/// the reference acceleration, `F3 = m |a + g|` (D13⁻¹), the arm torque
/// `T7 = J77 q̈7 - l_b ξ1 g cos θ` (D7⁻¹, `θ = pitch + q7`), and
/// `T2 = T7 + I_a pitch''` (eq. 3, row 3 minus row 4). Returns
/// `([pitch, pitch', pitch''], [F3, T2, T7])`.
pub fn feed_forward(model: &Model, d: &Derivatives) -> ([f64; 3], [f64; 3]) {
    let g = model.params.g;
    let (n, dd) = (d[2][0], g + d[2][1]);
    let (n1, d1) = (d[3][0], d[3][1]);
    let (n2, d2) = (d[4][0], d[4][1]);
    let r2 = n * n + dd * dd;
    let pitch = math::atan2(n, dd);
    let num = n1 * dd - n * d1;
    let rate = num / r2;
    // d/dt of (n' D - n D') / (n² + D²).
    let acc = ((n2 * dd - n * d2) * r2 - num * 2.0 * (n * n1 + dd * d1)) / (r2 * r2);
    let f3 = model.total_mass() * r2.sqrt();
    let t7 = model.arm_inertia() * d[2][2] - model.arm_moment() * g * math::cos(pitch + d[0][2]);
    let t2 = t7 + model.params.i_a * acc;
    ([pitch, rate, acc], [f3, t2, t7])
}

/// Linear interpolation of the flight's columns at `t` (NaN past its end or
/// without a flight).
fn flight_at(trace: Option<&Trace>, t: f64) -> ([f64; 3], [f64; 4]) {
    let nan = ([f64::NAN; 3], [f64::NAN; 4]);
    let Some(tr) = trace else { return nan };
    let n = tr.t.len();
    // A nanosecond of slack at the end: `i / rate` and `k · dt` may differ
    // in the last bit at the final step.
    if n == 0 || t.is_nan() || t < tr.t[0] || t > tr.t[n - 1] + 1e-9 {
        return nan;
    }
    let t = t.min(tr.t[n - 1]);
    let i = tr.t.partition_point(|x| *x <= t).clamp(1, n) - 1;
    let j = (i + 1).min(n - 1);
    // At a step's instant (to a nanosecond: `i / rate` against `k · dt`)
    // the step's own values, exactly.
    let w = if j == i || t - tr.t[i] <= 1e-9 {
        0.0
    } else if tr.t[j] - t <= 1e-9 {
        1.0
    } else {
        (t - tr.t[i]) / (tr.t[j] - tr.t[i])
    };
    let lerp = |c: &[f64]| {
        if w == 1.0 {
            c[j]
        } else {
            c[i] + w * (c[j] - c[i])
        }
    };
    (
        [lerp(&tr.tau_left), lerp(&tr.tau_right), lerp(&tr.clearance)],
        std::array::from_fn(|k| lerp(&tr.q[k])),
    )
}

/// Samples the pieces at `t = i / rate`, `i = 0, 1, …` up to their end.
pub fn rows(
    pieces: &[Piece],
    rate_hz: f64,
    model: &Model,
    frame: &WorldFrame,
    flight: Option<&Trace>,
) -> Vec<Row> {
    let t_end = pieces.last().map_or(0.0, |p| p.t1);
    // The last index whose time is within a nanosecond of the end or before.
    let n = ((t_end + 1e-9) * rate_hz).floor() as usize;
    (0..=n)
        .map(|i| {
            let t = i as f64 / rate_hz;
            let d = piece_at(pieces, t).eval(t);
            let (pitch, ff) = feed_forward(model, &d);
            let enu: [V3; 4] = [
                frame.point_enu([d[0][0], d[0][1]]),
                frame.vector_enu([d[1][0], d[1][1]]),
                frame.vector_enu([d[2][0], d[2][1]]),
                frame.vector_enu([d[3][0], d[3][1]]),
            ];
            let ned = enu.map(crate::frame::enu_to_ned);
            let (predicted, flown) = flight_at(flight, t);
            Row {
                t,
                d,
                pitch,
                ff,
                enu,
                ned,
                geodetic: frame.geodetic_of_enu(enu[0]),
                predicted,
                flown,
            }
        })
        .collect()
}

/// The frame of [`columns`]' `x`, `y`, `z`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnFrame {
    /// The plan's plane: `x`, `z` (no `y`).
    Plane,
    /// East, north, up.
    Enu,
    /// North, east, down.
    Ned,
}

impl std::str::FromStr for ColumnFrame {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "plane" => Ok(ColumnFrame::Plane),
            "enu" => Ok(ColumnFrame::Enu),
            "ned" => Ok(ColumnFrame::Ned),
            _ => Err(format!("unknown frame `{s}`: expected plane, enu or ned")),
        }
    }
}

/// The rows as named columns in `frame`: `t`; the UAV's `x y z` (no `y` in
/// the plane), `vx …`, `ax …`, `jx …`; `yaw`, `yawspeed` (ENU or NED; 0 in
/// the plane); `pitch`, `pitch_rate`, `pitch_acc`; the arm's `q7`,
/// `q7_rate`, `q7_acc`; `f3_ff`, `t2_ff`, `t7_ff`; and the validated
/// flight's `tau_left`, `tau_right`, `clearance`.
pub fn columns(rows: &[Row], frame: ColumnFrame, yaw: f64) -> Vec<(&'static str, Vec<f64>)> {
    let col = |f: &dyn Fn(&Row) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    let mut out = vec![("t", col(&|r| r.t))];
    let names = [
        ["x", "y", "z"],
        ["vx", "vy", "vz"],
        ["ax", "ay", "az"],
        ["jx", "jy", "jz"],
    ];
    for (k, n) in names.iter().enumerate() {
        match frame {
            ColumnFrame::Plane => {
                out.push((n[0], col(&|r| r.d[k][0])));
                out.push((n[2], col(&|r| r.d[k][1])));
            }
            ColumnFrame::Enu | ColumnFrame::Ned => {
                for (i, name) in n.iter().enumerate() {
                    let c = if frame == ColumnFrame::Enu {
                        col(&|r| r.enu[k][i])
                    } else {
                        col(&|r| r.ned[k][i])
                    };
                    out.push((name, c));
                }
            }
        }
    }
    let yaw = if frame == ColumnFrame::Plane {
        0.0
    } else {
        yaw
    };
    out.push(("yaw", col(&|_| yaw)));
    out.push(("yawspeed", col(&|_| 0.0)));
    for (i, name) in ["pitch", "pitch_rate", "pitch_acc"].into_iter().enumerate() {
        out.push((name, col(&|r| r.pitch[i])));
    }
    for (i, name) in ["q7", "q7_rate", "q7_acc"].into_iter().enumerate() {
        out.push((name, col(&|r| r.d[i][2])));
    }
    for (i, name) in ["f3_ff", "t2_ff", "t7_ff"].into_iter().enumerate() {
        out.push((name, col(&|r| r.ff[i])));
    }
    for (i, name) in ["tau_left", "tau_right", "clearance"]
        .into_iter()
        .enumerate()
    {
        out.push((name, col(&|r| r.predicted[i])));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::VehicleParams;

    #[test]
    fn feed_forward_holds_a_hover_and_matches_the_model() {
        let model = Model::new(VehicleParams::default());
        let g = model.params.g;
        // Hover with the arm at q7: lift m g, no pitch, T7 holds the arm.
        let mut d = [[0.0; 3]; 5];
        d[0] = [1.0, 3.0, 0.4];
        let (p, ff) = feed_forward(&model, &d);
        assert_eq!(p, [0.0; 3]);
        assert!((ff[0] - model.total_mass() * g).abs() < 1e-12);
        let h = model.hover_inputs(0.4);
        assert!((ff[2] - h.t7).abs() < 1e-12 && (ff[1] - h.t2).abs() < 1e-12);
        // A steady horizontal acceleration a: pitch atan(a/g), F3 = m √(a² + g²).
        d[2] = [2.0, 0.0, 0.0];
        let (p, ff) = feed_forward(&model, &d);
        assert!((p[0] - (2.0f64 / g).atan()).abs() < 1e-15);
        assert!((ff[0] - model.total_mass() * (4.0 + g * g).sqrt()).abs() < 1e-12);
        assert_eq!((p[1], p[2]), (0.0, 0.0));
        // The pitch's rate and acceleration are the derivatives of the pitch
        // along a polynomial motion (central differences).
        let piece = Piece {
            t0: 0.0,
            duration: 2.0,
            t1: 2.0,
            c: [
                [0.0, 0.0, 0.3, 0.2, -0.1, 0.02],
                [0.0, 0.0, 0.1, -0.15, 0.05, 0.01],
                [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            ],
        };
        let (t, h) = (0.8, 1e-4);
        let at = |t: f64| feed_forward(&model, &piece.eval(t)).0;
        let (m, z, pl) = (at(t - h), at(t), at(t + h));
        assert!(((pl[0] - m[0]) / (2.0 * h) - z[1]).abs() < 1e-7);
        assert!(((pl[1] - m[1]) / (2.0 * h) - z[2]).abs() < 1e-6);
    }
}
