//! Closed-form footprint distances: the hot path of [`Scene::clearance`],
//! [`Scene::check`] and [`Scene::is_collision`] (MP-ARM's state and motion
//! validity, the simulators' collision monitor).
//!
//! The footprint is a box and a segment, the obstacles convex polygons, so
//! everything has a closed form (no GJK iterations, no allocation):
//!
//! * **Overlap** by the separating-axis theorem: two convex polygons are
//!   disjoint iff one of their edge normals separates them strictly; for the
//!   box those are its two body axes, for the arm segment its normal. On
//!   overlap (touching included) the distance is 0, as parry2d's GJK returns
//!   for intersecting shapes (`GJKResult::Intersection`).
//! * **Distance** of disjoint convex polygons, attained between a vertex of
//!   one and the boundary of the other: every piece vertex against the box
//!   (point-to-box in the box frame, `|max(|u| - hx, 0), max(|w| - hz, 0)|`)
//!   and every box corner against the piece's edges; for the arm every piece
//!   vertex against the segment and the tip against the edges. A point
//!   outside a convex polygon is nearest an edge whose outer half-plane holds
//!   it, so only those edges are measured. The arm's other end, the UAV
//!   centre, lies at least `min(w, h)/2` deeper inside the box than the box's
//!   boundary, so it never is the footprint's nearest point and is skipped.
//! * **Bounds**: a piece (or the box, or the arm) whose bounding-box gap, or
//!   an edge whose line distance, exceeds the distance to beat (best so far,
//!   or the margin for the boolean query) is skipped. The test leaves
//!   [`PRUNE_SLACK`] of room for rounding, so pruning never changes a value
//!   below the bound: the clearance and the boolean verdict come from the
//!   same numbers.
//!
//! parry2d (`reference.rs`) stays the reference the tests compare with.

use super::{Clearance, Scene, StateCheck};
use crate::geometry::{Footprint, P2};

/// Distances up to this are contact, as in parry2d's GJK (`eps_tol()`,
/// `10 * f64::EPSILON`): the origin counts as on the Minkowski difference.
const CONTACT_EPS: f64 = 10.0 * f64::EPSILON;

/// Room \[m\] a lower bound must clear before a piece or edge is skipped:
/// orders of magnitude above the rounding of coordinates of tens of metres
/// (~1e-14 m), orders below any geometric feature.
const PRUNE_SLACK: f64 = 1e-9;

/// How far \[m\] inside an edge's line a point still counts as on it
/// ([`faces`]): the rounding of the different expressions the overlap test
/// and the distances compute (~1e-15 m) with room to spare.
const ON_LINE: f64 = 1e-9;

/// A vertex of a convex piece and the edge to the next one (counter-clockwise).
#[derive(Clone, Copy, Debug)]
pub(super) struct Vertex {
    p: P2,
    /// Edge vector to the next vertex; its outward normal is `(e.z, -e.x)`.
    e: P2,
    /// `1 / |e|²`.
    inv: f64,
}

/// A convex piece of an obstacle: its vertices `verts[start..end]` in
/// [`Pieces::verts`] and its bounding box.
#[derive(Clone, Copy, Debug)]
pub(super) struct Piece {
    pub(super) obstacle: usize,
    lo: P2,
    hi: P2,
    /// The piece is an axis-aligned rectangle (its own bounding box): the
    /// queries take closed forms without edge loops.
    rect: bool,
    start: usize,
    end: usize,
}

/// All convex pieces of a scene, vertices in one array.
#[derive(Clone, Debug, Default)]
pub(super) struct Pieces {
    pub(super) pieces: Vec<Piece>,
    verts: Vec<Vertex>,
}

impl Pieces {
    /// Adds a convex piece of `obstacle` (vertices counter-clockwise, as
    /// parry2d holds them).
    pub(super) fn push(&mut self, obstacle: usize, pts: &[P2]) {
        debug_assert!(super::polygon::signed_area(pts) > 0.0, "{pts:?}");
        let start = self.verts.len();
        let n = pts.len();
        for (i, &p) in pts.iter().enumerate() {
            let e = sub(pts[(i + 1) % n], p);
            self.verts.push(Vertex {
                p,
                e,
                inv: 1.0 / dot(e, e),
            });
        }
        let (lo, hi) = super::polygon::bounds_of(pts);
        let at_corner =
            |p: &P2| (p[0] == lo[0] || p[0] == hi[0]) && (p[1] == lo[1] || p[1] == hi[1]);
        let rect = n == 4
            && pts.iter().all(at_corner)
            && self.verts[start..]
                .iter()
                .all(|v| (v.e[0] == 0.0) != (v.e[1] == 0.0));
        self.pieces.push(Piece {
            obstacle,
            lo,
            hi,
            rect,
            start,
            end: self.verts.len(),
        });
    }

    /// The vertices of piece `piece`.
    #[inline]
    pub(super) fn verts(&self, piece: &Piece) -> &[Vertex] {
        &self.verts[piece.start..piece.end]
    }

    /// The vertices of piece `piece`, counter-clockwise.
    pub(super) fn points(&self, piece: &Piece) -> impl Iterator<Item = P2> + '_ {
        self.verts(piece).iter().map(|v| v.p)
    }
}

#[inline(always)]
fn sub(a: P2, b: P2) -> P2 {
    [a[0] - b[0], a[1] - b[1]]
}

#[inline(always)]
fn dot(a: P2, b: P2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// Squared distance from `x` to the segment `a + t e`, `t ∈ [0, 1]` (`inv = 1/|e|²`).
#[inline(always)]
fn point_segment2(x: P2, a: P2, e: P2, inv: f64) -> f64 {
    let d = sub(x, a);
    let t = mn(mx(dot(d, e) * inv, 0.0), 1.0);
    let r = [d[0] - t * e[0], d[1] - t * e[1]];
    dot(r, r)
}

/// Whether a point at `h = n·(x - p)` from an edge's line (`inv = 1/|n|²`)
/// must be measured against that edge: on its outer side (or on the line, up
/// to [`ON_LINE`], so that a point the separating-axis test puts outside by
/// a rounding is measured too) and nearer the line than `√cut2`.
#[inline(always)]
fn faces(h: f64, inv: f64, cut2: f64) -> bool {
    let s2 = h * h.abs() * inv;
    (-ON_LINE * ON_LINE..=cut2).contains(&s2)
}

/// A squared distance `b2` with [`PRUNE_SLACK`] of room: at least
/// `(√b2 + PRUNE_SLACK)²`, as `2√b2 ≤ b2 + 1`. A feature whose lower bound
/// exceeds it cannot be (nor tie by rounding with) the nearest.
#[inline(always)]
fn relax(b2: f64) -> f64 {
    b2 + PRUNE_SLACK * (b2 + 1.0) + PRUNE_SLACK * PRUNE_SLACK
}

/// Squared distance from `x` to piece `p`'s bounding box.
#[inline(always)]
fn point_box2(x: P2, p: &Piece) -> f64 {
    let dx = mx(mx(p.lo[0] - x[0], x[0] - p.hi[0]), 0.0);
    let dz = mx(mx(p.lo[1] - x[1], x[1] - p.hi[1]), 0.0);
    dx * dx + dz * dz
}

/// Squared gap between two axis-aligned boxes (0 when they overlap).
#[inline(always)]
fn box_gap2(lo: P2, hi: P2, p: &Piece) -> f64 {
    let gx = mx(mx(p.lo[0] - hi[0], lo[0] - p.hi[0]), 0.0);
    let gz = mx(mx(p.lo[1] - hi[1], lo[1] - p.hi[1]), 0.0);
    gx * gx + gz * gz
}

/// A segment `a + t e` prepared for distance queries.
#[derive(Clone, Copy, Debug)]
pub(super) struct Seg {
    a: P2,
    b: P2,
    e: P2,
    /// `1 / |e|²`, 0 for a point.
    inv: f64,
    lo: P2,
    hi: P2,
}

impl Seg {
    pub(super) fn new(a: P2, b: P2) -> Self {
        let e = sub(b, a);
        let l2 = dot(e, e);
        Self {
            a,
            b,
            e,
            inv: if l2 > 0.0 { 1.0 / l2 } else { 0.0 },
            lo: [a[0].min(b[0]), a[1].min(b[1])],
            hi: [a[0].max(b[0]), a[1].max(b[1])],
        }
    }

    /// Squared distance to a convex piece (0 on overlap), exact when below
    /// `cut2`; `with_a: false` leaves end `a` out of the distance (not of the
    /// overlap test), for an end known not to be the nearest point.
    #[inline]
    pub(super) fn piece2(&self, p: &Piece, vs: &[Vertex], cut2: f64, with_a: bool) -> f64 {
        let gap2 = box_gap2(self.lo, self.hi, p);
        if gap2 > cut2 {
            return f64::INFINITY;
        }
        // The segment's normal as a separating axis (`lo == hi == 0` for a
        // point: no axis); the piece's vertices against the segment.
        let m = [self.e[1], -self.e[0]];
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut best = f64::INFINITY;
        for v in vs {
            let h = dot(m, sub(v.p, self.a));
            lo = lo.min(h);
            hi = hi.max(h);
            best = best.min(point_segment2(v.p, self.a, self.e, self.inv));
        }
        let mut separated = lo > 0.0 || hi < 0.0;
        if p.rect {
            // The piece is its bounding box: the world axes separate iff the
            // boxes do, and an end's distance is the point-to-box distance.
            if !(separated || gap2 > 0.0) {
                return 0.0;
            }
            best = best.min(point_box2(self.b, p));
            if with_a {
                best = best.min(point_box2(self.a, p));
            }
            return best;
        }
        for v in vs {
            let n = [v.e[1], -v.e[0]];
            let ha = dot(n, sub(self.a, v.p));
            let hb = dot(n, sub(self.b, v.p));
            separated |= ha > 0.0 && hb > 0.0;
            let thr2 = cut2.min(relax(best));
            if faces(hb, v.inv, thr2) {
                best = best.min(point_segment2(self.b, v.p, v.e, v.inv));
            }
            if with_a && faces(ha, v.inv, thr2) {
                best = best.min(point_segment2(self.a, v.p, v.e, v.inv));
            }
        }
        if separated {
            best
        } else {
            0.0
        }
    }
}

/// A footprint prepared for the closed-form queries.
#[derive(Clone, Copy, Debug)]
pub(super) struct Probe {
    c: P2,
    /// Body axes `a1 = (cos q5, -sin q5)`, `a3 = (sin q5, cos q5)`.
    a1: P2,
    a3: P2,
    hx: f64,
    hz: f64,
    /// The corners, as [`Footprint::corners`] computes them.
    pub(super) corners: [P2; 4],
    lo: P2,
    hi: P2,
    pub(super) arm: Seg,
}

impl Probe {
    #[inline]
    pub(super) fn new(fp: &Footprint) -> Self {
        let (s, c) = fp.pitch_sin_cos();
        let [hx, hz] = fp.half_extents;
        let o = fp.centre;
        // The same arithmetic as `Footprint::corners`, so the limit slack is too.
        let mk = |u: f64, v: f64| [o[0] + u * c + v * s, o[1] - u * s + v * c];
        let corners = [mk(-hx, -hz), mk(hx, -hz), mk(hx, hz), mk(-hx, hz)];
        let mut lo = corners[0];
        let mut hi = corners[0];
        for k in &corners[1..] {
            lo = [lo[0].min(k[0]), lo[1].min(k[1])];
            hi = [hi[0].max(k[0]), hi[1].max(k[1])];
        }
        Self {
            c: o,
            a1: [c, -s],
            a3: [s, c],
            hx,
            hz,
            corners,
            lo,
            hi,
            arm: Seg::new(fp.centre, fp.tip),
        }
    }

    /// Squared distance from the body box to a convex piece (0 on overlap),
    /// exact when below `cut2`.
    #[inline]
    pub(super) fn box2(&self, p: &Piece, vs: &[Vertex], cut2: f64) -> f64 {
        let gap2 = box_gap2(self.lo, self.hi, p);
        if gap2 > cut2 {
            return f64::INFINITY;
        }
        let (hx, hz) = (self.hx, self.hz);
        let (mut umin, mut umax) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut wmin, mut wmax) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut best = f64::INFINITY;
        for v in vs {
            // The piece's vertex in the body frame, against the box.
            let d = sub(v.p, self.c);
            let (u, w) = (dot(d, self.a1), dot(d, self.a3));
            umin = umin.min(u);
            umax = umax.max(u);
            wmin = wmin.min(w);
            wmax = wmax.max(w);
            let dx = (u.abs() - hx).max(0.0);
            let dz = (w.abs() - hz).max(0.0);
            best = best.min(dx * dx + dz * dz);
        }
        let mut separated = umin > hx || umax < -hx || wmin > hz || wmax < -hz;
        if p.rect {
            // The piece is its bounding box: the world axes separate iff the
            // boxes do; the corners against it in closed form.
            if !(separated || gap2 > 0.0) {
                return 0.0;
            }
            for k in &self.corners {
                best = best.min(point_box2(*k, p));
            }
            return best;
        }
        for v in vs {
            // The piece's edge: its normal as a separating axis, the corners
            // in its outer half-plane against it.
            let n = [v.e[1], -v.e[0]];
            let mut h_min = f64::INFINITY;
            for k in &self.corners {
                let h = dot(n, sub(*k, v.p));
                h_min = h_min.min(h);
                if faces(h, v.inv, cut2.min(relax(best))) {
                    best = best.min(point_segment2(*k, v.p, v.e, v.inv));
                }
            }
            separated |= h_min > 0.0;
        }
        if separated {
            best
        } else {
            0.0
        }
    }

    /// Squared distance to an axis-aligned rectangle piece (0 on overlap),
    /// exact when below `cut2`: [`Probe::box2`] and the arm's
    /// [`Seg::piece2`] in one pass, with the same arithmetic (the rectangle's
    /// vertex offsets from the centre are shared), overlap tests first.
    #[inline(always)]
    fn rect2(&self, p: &Piece, cut2: f64) -> f64 {
        let (c, a1, a3, arm) = (self.c, self.a1, self.a3, &self.arm);
        let xs = [p.lo[0] - c[0], p.hi[0] - c[0]];
        let zs = [p.lo[1] - c[1], p.hi[1] - c[1]];
        let mut best = f64::INFINITY;
        let gap2 = box_gap2(self.lo, self.hi, p);
        if gap2 <= cut2 {
            // The vertices in the body frame; `u = x a1x + z a1z` is separable,
            // so its extremes are sums of extremes (rounding is monotone).
            let (ux, uz) = (
                [xs[0] * a1[0], xs[1] * a1[0]],
                [zs[0] * a1[1], zs[1] * a1[1]],
            );
            let (wx, wz) = (
                [xs[0] * a3[0], xs[1] * a3[0]],
                [zs[0] * a3[1], zs[1] * a3[1]],
            );
            let (hx, hz) = (self.hx, self.hz);
            // `|`, not `||`: no branches to mispredict on random states.
            let separated = (gap2 > 0.0)
                | (mn(ux[0], ux[1]) + mn(uz[0], uz[1]) > hx)
                | (mx(ux[0], ux[1]) + mx(uz[0], uz[1]) < -hx)
                | (mn(wx[0], wx[1]) + mn(wz[0], wz[1]) > hz)
                | (mx(wx[0], wx[1]) + mx(wz[0], wz[1]) < -hz);
            let d = |i: usize| {
                let u = ux[i & 1] + uz[i >> 1];
                let w = wx[i & 1] + wz[i >> 1];
                let dx = mx(u.abs() - hx, 0.0);
                let dz = mx(w.abs() - hz, 0.0);
                dx * dx + dz * dz
            };
            let k = |i: usize| point_box2(self.corners[i], p);
            best = mn(
                mn(mn(d(0), d(1)), mn(d(2), d(3))),
                mn(mn(k(0), k(1)), mn(k(2), k(3))),
            );
            if !separated {
                return 0.0;
            }
        }
        let gap2 = box_gap2(arm.lo, arm.hi, p);
        if gap2 <= cut2.min(relax(best)) {
            let m = [arm.e[1], -arm.e[0]];
            let (hx, hz) = ([xs[0] * m[0], xs[1] * m[0]], [zs[0] * m[1], zs[1] * m[1]]);
            let separated = (gap2 > 0.0)
                | (mn(hx[0], hx[1]) + mn(hz[0], hz[1]) > 0.0)
                | (mx(hx[0], hx[1]) + mx(hz[0], hz[1]) < 0.0);
            let v = |i: usize| {
                let q = [
                    if i & 1 == 0 { p.lo[0] } else { p.hi[0] },
                    if i < 2 { p.lo[1] } else { p.hi[1] },
                ];
                point_segment2(q, arm.a, arm.e, arm.inv)
            };
            best = mn(
                best,
                mn(mn(v(0), v(1)), mn(mn(v(2), v(3)), point_box2(arm.b, p))),
            );
            if !separated {
                return 0.0;
            }
        }
        best
    }

    /// Squared distance to a piece (0 on overlap or contact), exact when
    /// below `cut2`.
    #[inline(always)]
    fn piece2(&self, p: &Piece, vs: &[Vertex], cut2: f64) -> f64 {
        let d2 = if p.rect {
            self.rect2(p, cut2)
        } else {
            self.convex2(p, vs, cut2)
        };
        contact_zero2(d2)
    }

    /// [`Probe::piece2`] for a piece that is not a rectangle (out of line:
    /// the rectangles' loop stays small).
    #[inline(never)]
    fn convex2(&self, p: &Piece, vs: &[Vertex], cut2: f64) -> f64 {
        let b2 = self.box2(p, vs, cut2);
        // The arm only counts where it is nearer than the box.
        b2.min(self.arm.piece2(p, vs, cut2.min(relax(b2)), false))
    }
}

/// Squared distances within [`CONTACT_EPS`] are 0 (parry2d's contact tolerance).
#[inline(always)]
pub(super) fn contact_zero2(d2: f64) -> f64 {
    if d2 <= CONTACT_EPS * CONTACT_EPS {
        0.0
    } else {
        d2
    }
}

/// The lesser of two numbers (`minsd`; the queries see no NaN from finite
/// footprints).
#[inline(always)]
fn mn(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// The greater of two numbers (`maxsd`).
#[inline(always)]
fn mx(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

impl Scene {
    /// Clearance of a prepared footprint: pieces in scene order, the first
    /// strictly nearest one wins (the reference's tie rule).
    #[inline]
    fn probe_clearance(&self, q: &Probe) -> Clearance {
        let mut best2 = f64::INFINITY;
        let mut obstacle = None;
        for p in &self.pieces.pieces {
            let d2 = q.piece2(p, self.pieces.verts(p), relax(best2));
            if d2 < best2 {
                best2 = d2;
                obstacle = Some(p.obstacle);
            }
        }
        Clearance {
            distance: best2.sqrt(),
            obstacle,
        }
    }

    /// Limit slack from a prepared footprint: the tip first, then the corners,
    /// as [`Scene::limit_slack`].
    #[inline]
    fn probe_slack(&self, fp: &Footprint, q: &Probe) -> f64 {
        let mut s = self.limits.slack(fp.tip);
        for c in q.corners {
            s = s.min(self.limits.slack(c));
        }
        s
    }

    /// Exact clearance from a footprint to the obstacles (0 when touching or
    /// overlapping, as parry2d's), in closed form (module `fast`).
    ///
    /// Equal to [`Scene::clearance_reference`] up to rounding (at most 6e-15 m
    /// apart on the random states of `tests/footprint_fast.rs`), not to the
    /// last bit: parry2d measures in the body frame through GJK. Where GJK
    /// stops short at its relative tolerance `√(10 ε)` ≈ 4.7e-8 and returns an
    /// upper bound, this is the exact distance (seen on random polygons, not on
    /// the scenarios). Plans stay deterministic (same seed, same plan) and
    /// equal the parry2d ones unless a clearance lies within that rounding of
    /// the margin.
    pub fn clearance(&self, fp: &Footprint) -> Clearance {
        self.probe_clearance(&Probe::new(fp))
    }

    /// Clearance and limit slack of a footprint.
    pub fn check(&self, fp: &Footprint) -> StateCheck {
        let q = Probe::new(fp);
        StateCheck {
            clearance: self.probe_clearance(&q),
            limit_slack: self.probe_slack(fp, &q),
        }
    }

    /// True when the footprint violates the safety margin or the limits: the
    /// verdict of `self.check(fp).is_collision(self.safety_margin)`, stopping
    /// at the limits or the first piece nearer than the margin.
    pub fn is_collision(&self, fp: &Footprint) -> bool {
        let q = Probe::new(fp);
        if self.probe_slack(fp, &q) < 0.0 {
            return true;
        }
        let margin = self.safety_margin;
        let cut2 = relax(margin * margin);
        self.pieces.pieces.iter().any(|p| {
            let d2 = q.piece2(p, self.pieces.verts(p), cut2);
            d2 <= cut2 && d2.sqrt() < margin
        })
    }
}
