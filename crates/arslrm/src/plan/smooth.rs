//! Smooth trajectories through the planned path (beyond the paper, whose
//! edges are rest-to-rest: the vehicle stops at every waypoint).
//!
//! After the search and the shortcuts, the path's waypoints become the knots
//! of a minimum-jerk spline (`trajectory::spline`: C² quintic pieces, the
//! knots' free velocities and accelerations from the closed-form QP of
//! Richter, Bry & Roy, ISRR 2013), which passes every intermediate waypoint
//! without stopping. Each edge is cut into pieces of at most [`PIECE_M`] of
//! travel, whose knots lie on the validated straight edge: they keep the
//! spline close to it, as Richter et al. add waypoints along a segment to
//! keep a polynomial inside its corridor, and give it pieces short enough to
//! cruise at `v_max`. The spline is timed ([`spline::allocate`]) to the
//! UAV's speed, acceleration and jerk limits and the arm's rate and angular
//! acceleration ([`limits`]: `planner.v_max`, `a_max`, `j_max`, `w_max`,
//! `alpha_max`, capped by the controller's pitch, thrust and joint-torque
//! limits).
//!
//! **Room.** The shortcuts tighten a path until its validation just holds:
//! the rest-to-rest flight grazes the safety margin (to ~10 µm), so any
//! other flight along it, however smooth, crosses the margin somewhere. The
//! intermediate knots are therefore moved away from the obstacles (and the
//! limits), along the gradient of their level pose's clearance, until they
//! keep [`PAD`] beyond the margin (or as far as they can, at most
//! [`PAD_MAX_MOVE`]); the end knots stay (the start, and the goal pose).
//!
//! **Validated by the planner's own validator, over the whole flight**:
//! MP-ARM checks the level footprint along the new geometric path; MP-ARM-DA
//! and MP-ARM-ADA fly it closed loop from the start to the end of the goal
//! hover; MP-ARM-RADA flies its ensemble. The flight goes piece by piece
//! from the state the last piece reached (a flight split at a knot is the
//! same flight, bit for bit), so a failure is known by its piece. A failing
//! piece is repaired, in this order, as its failures repeat: its knots get
//! [`PAD`] more room; it and its neighbours are slowed down (their limits
//! scaled by [`SLOW`]); both again; a stop at both its knots. One more
//! failure there, or [`MAX_ATTEMPTS`] in all, gives up and the plan keeps
//! its validated rest-to-rest edges. An unvalidated trajectory is never
//! returned, and what the closed-loop planners execute is the validated
//! flight.

use super::edge::EdgeValidator;
use super::rrt_star::SearchSpace;
use crate::control::Controller;
use crate::cost::EdgeCost;
use crate::dynamics::Model;
use crate::geometry::Footprint;
use crate::math;
use crate::params::{PlannerConfig, VehicleParams};
use crate::scene::Scene;
pub(crate) use crate::trajectory::spline::Limits;
use crate::trajectory::spline::{allocate, Peaks};
use crate::trajectory::SmoothReference;

/// Longest travel of one piece \[m\]: the UAV's distance, or the end
/// effector's arc `l_b |Δq7|`, whichever is longer. Pieces much longer
/// cannot cruise (a quintic's speed has no flat part); much shorter ones
/// need higher jerks to hold the same speed.
pub(crate) const PIECE_M: f64 = 0.8;
/// Pieces the path's first and last pieces are cut into.
const END_CUTS: usize = 3;
/// The factor a failing piece's limits (and its neighbours') are scaled by.
const SLOW: f64 = 0.7;
/// Most validation attempts before the plan keeps its rest-to-rest edges.
const MAX_ATTEMPTS: usize = 16;
/// Shortest piece the allocation starts from \[s\].
const T_MIN: f64 = 0.1;
/// Room an intermediate knot keeps beyond the safety margin and inside the
/// limits, and what a repair adds \[m\]: about twice the closed loop's
/// tracking error along a path (1-2 cm rms on the bridge).
pub(crate) const PAD: f64 = 0.03;
/// Farthest a knot is moved to make room \[m\].
const PAD_MAX_MOVE: f64 = 0.15;

/// The limits the smooth trajectory is timed to: the planner's `v_max`,
/// `a_max`, `j_max`, `w_max` and `alpha_max`, where the controller allows
/// them. At most half of what the pitch limit allows of a level
/// acceleration (`g tan pitch_max`), of what the thrust limit leaves above
/// hover (`2 f_side_max / m - g`), and of the angular acceleration the joint
/// torque leaves beside the arm's weight (`(t7_max - l_b ξ1 g) / J77`), so
/// that the feedback keeps the other half.
pub(crate) fn limits(model: &Model, controller: &Controller, cfg: &PlannerConfig) -> Limits {
    let c = &controller.cfg;
    let g = model.params.g;
    let pitch = g * math::tan(c.pitch_max);
    let thrust = 2.0 * c.f_side_max / model.total_mass() - g;
    let joint = (c.t7_max - model.arm_moment() * g) / model.arm_inertia();
    Limits {
        v: cfg.v_max,
        a: cfg
            .a_max
            .min(0.5 * pitch)
            .min(0.5 * thrust.max(0.0))
            .max(1e-3),
        j: cfg.j_max,
        w: cfg.w_max,
        alpha: cfg.alpha_max.min(0.5 * joint.max(0.0)).max(1e-3),
    }
}

/// What smoothing did, for `plan.json`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SmoothingReport {
    /// The plan flies the smooth trajectory (false: its rest-to-rest edges).
    pub applied: bool,
    /// Why not, when not applied.
    pub reason: Option<String>,
    /// Pieces of the spline (of the last attempt).
    pub pieces: usize,
    /// Intermediate knots where it stops (repairs).
    pub stops: usize,
    /// Pieces flown below the limits (repairs).
    pub slowed: usize,
    /// Validations made (1 when the first spline was valid).
    pub attempts: usize,
    /// The limits it was timed to.
    pub limits: Limits,
    /// The largest UAV speed \[m/s\], acceleration \[m/s²\] and jerk
    /// \[m/s³\], arm rate \[rad/s\] and acceleration \[rad/s²\] it reaches,
    /// over every integration step.
    pub peaks: PeaksDoc,
    /// Time spent smoothing and validating \[s\].
    pub time_s: f64,
}

/// [`Peaks`] in `plan.json`.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PeaksDoc {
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

impl From<Peaks> for PeaksDoc {
    fn from(p: Peaks) -> Self {
        Self {
            v: p.v,
            a: p.a,
            j: p.j,
            w: p.w,
            alpha: p.alpha,
        }
    }
}

/// A validated smooth trajectory.
pub(crate) struct Smoothed<D> {
    /// The reference (knots from step 0).
    pub(crate) reference: SmoothReference,
    /// Its price (the motion, without the goal hover).
    pub(crate) cost: EdgeCost,
    /// The validator's data at the end of the goal hover.
    pub(crate) end: D,
}

/// The knots along the path through `waypoints` (the arm unwrapped along
/// each edge's `delta`, the short way as the tree flew it): each edge cut
/// into `⌈travel / PIECE_M⌉` equal pieces, `travel` the longer of the UAV's
/// distance and the end effector's arc `l_b |Δq7|`; the path's first and
/// last pieces are cut again into [`END_CUTS`], since a start from rest is
/// an S-curve (acceleration rising, held, falling, then cruise) that one
/// quintic cannot follow.
pub(crate) fn knots_along(waypoints: &[[f64; 3]], deltas: &[[f64; 3]], l_b: f64) -> Vec<[f64; 3]> {
    let mut q = vec![waypoints[0]];
    let mut at = waypoints[0];
    let edges = deltas.len();
    for (i, d) in deltas.iter().enumerate() {
        let travel = math::hypot(d[0], d[1]).max(l_b * d[2].abs());
        let n = ((travel / PIECE_M - 1e-9).ceil() as usize).max(1);
        let mut fr: Vec<f64> = (1..=n).map(|m| m as f64 / n as f64).collect();
        if i == 0 {
            let f0 = fr[0];
            let cut = (1..END_CUTS).map(|j| f0 * j as f64 / END_CUTS as f64);
            fr = cut.chain(fr).collect();
        }
        if i == edges - 1 {
            let f0 = if fr.len() > 1 { fr[fr.len() - 2] } else { 0.0 };
            fr.pop();
            fr.extend((1..END_CUTS).map(|j| f0 + (1.0 - f0) * j as f64 / END_CUTS as f64));
            fr.push(1.0);
        }
        for f in fr {
            q.push([at[0] + f * d[0], at[1] + f * d[1], at[2] + f * d[2]]);
        }
        // The edge ends on its waypoint exactly (the arm unwrapped).
        let end = waypoints[i + 1];
        let last = q.len() - 1;
        q[last] = [end[0], end[1], at[2] + d[2]];
        at = q[last];
    }
    q
}

/// A knot of the smoothing: its place on the path's straight edges, the
/// room it must keep, and whether the spline stops there.
#[derive(Clone, Copy, Debug)]
struct KnotPlan {
    line: [f64; 3],
    pad: f64,
    stop: bool,
}

/// A piece of the smoothing: its limits' scale and its failures so far.
#[derive(Clone, Copy, Debug)]
struct PiecePlan {
    slow: f64,
    fails: u8,
}

/// Smooths the path through `waypoints` (edges `deltas`) and validates it
/// with `v` from `root` (the validator's data at the start, step 0); the
/// knots' room is [`PAD`] beyond `buffer`, what the validator keeps beyond
/// the margin (MP-ARM-RADA's ensemble buffer). `None` when no attempt
/// validates (the plan keeps its rest-to-rest edges).
pub(crate) fn smooth<V: EdgeValidator>(
    space: &SearchSpace<'_>,
    v: &V,
    root: &V::Data,
    waypoints: &[[f64; 3]],
    deltas: &[[f64; 3]],
    lim: &Limits,
    buffer: f64,
) -> (Option<Smoothed<V::Data>>, SmoothingReport) {
    let t0 = std::time::Instant::now();
    let dt = space.cost.dt();
    let period = space.cost.ctrl_every();
    let (params, scene) = (space.params, space.scene);
    let mut knots: Vec<KnotPlan> = knots_along(waypoints, deltas, params.l_b)
        .into_iter()
        .map(|line| KnotPlan {
            line,
            pad: buffer + PAD,
            stop: false,
        })
        .collect();
    let mut pieces = vec![
        PiecePlan {
            slow: 1.0,
            fails: 0,
        };
        knots.len() - 1
    ];
    let mut report = SmoothingReport {
        applied: false,
        reason: None,
        pieces: pieces.len(),
        stops: 0,
        slowed: 0,
        attempts: 0,
        limits: *lim,
        peaks: PeaksDoc::default(),
        time_s: 0.0,
    };
    let out = loop {
        if report.attempts == MAX_ATTEMPTS {
            report.reason = Some(format!(
                "no smooth trajectory validated in {MAX_ATTEMPTS} attempts"
            ));
            break None;
        }
        report.attempts += 1;
        let n = pieces.len();
        let line: Vec<[f64; 3]> = knots.iter().map(|k| k.line).collect();
        let pad: Vec<f64> = knots.iter().map(|k| k.pad).collect();
        let q = padded(params, scene, &line, &pad);
        let stop: Vec<bool> = knots.iter().map(|k| k.stop).collect();
        let slow: Vec<f64> = pieces.iter().map(|p| p.slow).collect();
        let timed = allocate(&q, &stop, &slow, lim, dt, period, T_MIN);
        let r = SmoothReference {
            dt,
            knots: timed.knots,
        };
        report.peaks = timed.peaks.into();
        report.pieces = n;
        match validate(space, v, root, &r) {
            Ok(end) => {
                let cost = (0..n)
                    .map(|i| space.objective.price_piece(&r.piece(i)))
                    .fold(EdgeCost::default(), |a, b| a.plus(&b));
                break Some(Smoothed {
                    reference: r,
                    cost,
                    end,
                });
            }
            Err(i) => {
                pieces[i].fails += 1;
                let more_room = |knots: &mut Vec<KnotPlan>| {
                    knots[i].pad += PAD;
                    knots[i + 1].pad += PAD;
                };
                let slower = |pieces: &mut Vec<PiecePlan>| {
                    for p in &mut pieces[i.saturating_sub(1)..(i + 2).min(n)] {
                        p.slow *= SLOW;
                    }
                };
                match pieces[i].fails {
                    1 => {
                        more_room(&mut knots);
                        split_at_tightest(params, scene, &mut knots, &mut pieces, i);
                    }
                    2 => more_room(&mut knots),
                    3 => {
                        more_room(&mut knots);
                        slower(&mut pieces);
                    }
                    4 => {
                        more_room(&mut knots);
                        knots[i].stop = true;
                        knots[i + 1].stop = true;
                    }
                    _ => {
                        report.reason = Some(format!(
                            "piece {i} of {n} failed validation at every repair (more room, slower, both, more room and a stop at both ends)"
                        ));
                        break None;
                    }
                }
            }
        }
    };
    let n = pieces.len();
    report.stops = knots[1..n].iter().filter(|k| k.stop).count();
    report.slowed = pieces.iter().filter(|p| p.slow < 1.0).count();
    report.time_s = t0.elapsed().as_secs_f64();
    (out, report)
}

/// Points a piece's straight line is sampled at for its tightest point.
const TIGHT_SAMPLES: usize = 8;

/// When the straight line of piece `i` has less [`room`] somewhere inside
/// (sampled at `1/8 … 7/8`) than its knot's pad and than both its ends, a
/// knot is inserted there (the piece becomes two, with its plan): a grazing
/// point between two roomy knots, which the knots' room alone would leave
/// where it is.
fn split_at_tightest(
    params: &VehicleParams,
    scene: &Scene,
    knots: &mut Vec<KnotPlan>,
    pieces: &mut Vec<PiecePlan>,
    i: usize,
) {
    let (a, b) = (knots[i].line, knots[i + 1].line);
    let pad = knots[i].pad.max(knots[i + 1].pad);
    let ends = room(params, scene, &a).min(room(params, scene, &b));
    let at = |f: f64| {
        [
            a[0] + f * (b[0] - a[0]),
            a[1] + f * (b[1] - a[1]),
            a[2] + f * (b[2] - a[2]),
        ]
    };
    let tightest = (1..TIGHT_SAMPLES)
        .map(|m| {
            let q = at(m as f64 / TIGHT_SAMPLES as f64);
            (room(params, scene, &q), q)
        })
        .min_by(|x, y| x.0.total_cmp(&y.0));
    if let Some((r, q)) = tightest {
        if r < pad && r < ends - 1e-3 {
            knots.insert(
                i + 1,
                KnotPlan {
                    line: q,
                    pad,
                    stop: false,
                },
            );
            pieces.insert(i + 1, pieces[i]);
        }
    }
}

/// The level pose's room at `q`: clearance beyond the margin, or slack
/// inside the limits, whichever is smaller \[m\] (negative: invalid).
fn room(params: &VehicleParams, scene: &Scene, q: &[f64; 3]) -> f64 {
    let chk = scene.check(&Footprint::new(params, &[q[0], q[1], 0.0, q[2]]));
    (chk.clearance.distance - scene.safety_margin).min(chk.limit_slack)
}

/// The knots `line` with each intermediate knot `j` moved (in x, z) until
/// its level pose has [`room`] of at least `pad[j]`: Newton steps along the
/// room's gradient (central differences of 1 mm; room is 1-Lipschitz in
/// the position, so its gradient has length ≤ 1), each at most 5 cm and in
/// all at most [`PAD_MAX_MOVE`]; a knot keeps the position with the most
/// room it reached. The first and last knots stay.
fn padded(params: &VehicleParams, scene: &Scene, line: &[[f64; 3]], pad: &[f64]) -> Vec<[f64; 3]> {
    const H: f64 = 1e-3;
    let mut out = line.to_vec();
    for j in 1..line.len().saturating_sub(1) {
        let mut q = line[j];
        let mut r = room(params, scene, &q);
        let mut best = (r, q);
        for _ in 0..6 {
            if r >= pad[j] {
                break;
            }
            let at = |dx: f64, dz: f64| room(params, scene, &[q[0] + dx, q[1] + dz, q[2]]);
            let g = [
                (at(H, 0.0) - at(-H, 0.0)) / (2.0 * H),
                (at(0.0, H) - at(0.0, -H)) / (2.0 * H),
            ];
            let g2 = g[0] * g[0] + g[1] * g[1];
            if g2.is_nan() || g2 <= 0.01 {
                break;
            }
            let f = ((pad[j] - r) / g2).min(0.05 / g2.sqrt());
            let next = [q[0] + f * g[0], q[1] + f * g[1], q[2]];
            let moved = math::hypot(next[0] - line[j][0], next[1] - line[j][1]);
            if moved > PAD_MAX_MOVE {
                break;
            }
            q = next;
            r = room(params, scene, &q);
            if r > best.0 {
                best = (r, q);
            }
        }
        out[j] = best.1;
    }
    out
}

/// Validates `r` piece by piece from `root`, then the goal hover: the data
/// at the end of the hover, or the index of the first piece that failed
/// (the last, when the hover fails).
fn validate<V: EdgeValidator>(
    space: &SearchSpace<'_>,
    v: &V,
    root: &V::Data,
    r: &SmoothReference,
) -> Result<V::Data, usize> {
    let n = r.knots.len() - 1;
    let mut data = root.clone();
    for i in 0..n {
        data = v
            .check_span(&data, r, r.knots[i].k, r.knots[i + 1].k)
            .ok_or(i)?;
    }
    let k = r.k_end();
    v.check_span(&data, r, k, k + space.hold_steps).ok_or(n - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn knots_lie_on_the_edges_and_end_on_the_waypoints() {
        let w = [[0.0, 0.0, 3.0], [2.0, 0.0, -3.0], [2.0, 0.5, -2.0]];
        // The arm the short way: 3 → -3 is +0.283 across π.
        let d = [
            crate::trajectory::delta(&w[0], &w[1]),
            crate::trajectory::delta(&w[1], &w[2]),
        ];
        let q = knots_along(&w, &d, 1.0);
        // 2 m → 3 pieces of 0.67 m, the first in thirds; then max(0.5, 1.0)
        // → 2 pieces, the last in thirds.
        assert_eq!(q.len(), 1 + (2 + 3) + (1 + 3));
        assert!((q[1][0] - 2.0 / 9.0).abs() < 1e-15 && (q[3][0] - 2.0 / 3.0).abs() < 1e-15);
        assert_eq!(q[5][0], 2.0);
        assert!((q[5][2] - (3.0 + d[0][2])).abs() < 1e-15);
        assert!((q[5][2] - (-3.0 + std::f64::consts::TAU)).abs() < 1e-12);
        assert!((q[7][1] - (0.25 + 0.25 / 3.0)).abs() < 1e-15);
        assert_eq!(q[9][..2], [2.0, 0.5]);
        // Unwrapped: the arm never jumps by 2π between knots.
        for p in q.windows(2) {
            assert!((p[1][2] - p[0][2]).abs() < 1.0);
            assert!(p[1][0].hypot(p[1][1] - p[0][1]) >= 0.0);
        }
    }
}
