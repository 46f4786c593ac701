// A closed-form C++ port of arslrm's footprint check, for the native OMPL harness.
//
// Line for line from the Rust core (crates/arslrm/src):
//   trig.rs            sin_cos: fdlibm's reduction and kernels in plain arithmetic
//   libm (musl) hypot  as math::hypot
//   angles.rs          wrap_angle
//   geometry.rs        end_effector, Footprint (box at the pitch, arm segment)
//   scene/fast.rs      Pieces, Seg, Probe (box2, rect2, convex2), clearance, check, is_collision
//   scene/mod.rs       Limits::slack, StateCheck
//   plan/edge.rs       Geometric::check_edge and its Certifier (the certified motion check)
//   plan/mod.rs        geometric_edge_valid (from wrapped, the arm the short way)
//
// The arithmetic is written in the same order as the Rust, and the build turns off
// floating-point contraction (-ffp-contract=off: no fused multiply-adds) and any fast-math,
// so the numbers are the Rust's to the bit: agree.py compares verdicts and clearances with
// arslrm_rs. The convex pieces come from the driver (native.py decomposes the scenario's
// polygons as scene/polygon.rs and parry2d do) in the problem file.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

namespace arslrm {

using P2 = std::array<double, 2>;

inline std::uint64_t to_bits(double x) {
    std::uint64_t u;
    std::memcpy(&u, &x, sizeof u);
    return u;
}

inline double from_bits(std::uint64_t u) {
    double x;
    std::memcpy(&x, &u, sizeof x);
    return x;
}

// Rust's f64::min / f64::max: the other operand when one is NaN (inline: GCC calls libm's
// fmin/fmax, which costs more than the query around it).
inline double fmin_rs(double a, double b) { return (a < b || b != b) ? a : b; }
inline double fmax_rs(double a, double b) { return (a > b || b != b) ? a : b; }

// ---------------------------------------------------------------------------
// trig.rs: sin_cos

namespace trig {
constexpr double INV_PIO2 = 0.636619772367581343075535053490057448;  // std::f64::consts::FRAC_2_PI
constexpr double PIO2_1 = 1.57079632673412561417e+00;
constexpr double PIO2_2 = 6.07710050630396597660e-11;
constexpr double PIO2_3 = 2.02226624871116645580e-21;
constexpr double PIO2_3T = 8.47842766036889956997e-32;
constexpr double TOINT = 6755399441055744.0;
constexpr double MEDIUM = 823549.6645824991;

constexpr double S1 = -1.66666666666666324348e-01;
constexpr double S2 = 8.33333333332248946124e-03;
constexpr double S3 = -1.98412698298579493134e-04;
constexpr double S4 = 2.75573137070700676789e-06;
constexpr double S5 = -2.50507602534068634195e-08;
constexpr double S6 = 1.58969099521155010221e-10;

constexpr double C1 = 4.16666666666666019037e-02;
constexpr double C2 = -1.38888888888741095749e-03;
constexpr double C3 = 2.48015872894767294178e-05;
constexpr double C4 = -2.75573143513906633035e-07;
constexpr double C5 = 2.08757232129817482790e-09;
constexpr double C6 = -1.13596475577881948265e-11;

inline double kernel_sin(double x, double y) {
    double z = x * x;
    double w = z * z;
    double r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    double v = z * x;
    return x - ((z * (0.5 * y - v * r) - y) - v * S1);
}

inline double kernel_cos(double x, double y) {
    double z = x * x;
    double w = z * z;
    double r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    double hz = 0.5 * z;
    w = 1.0 - hz;
    return w + (((1.0 - w) - hz) + (z * r - x * y));
}

inline void reduced(double x, double &s_out, double &c_out) {
    double t = x * INV_PIO2 + TOINT;
    std::uint64_t n = to_bits(t);
    double f = t - TOINT;
    double r1 = x - f * PIO2_1;
    double w2 = f * PIO2_2;
    double r2 = r1 - w2;
    double e2 = (r1 - r2) - w2;
    double w3 = f * PIO2_3;
    double r = r2 - w3;
    double e3 = (r2 - r) - w3;
    double w = f * PIO2_3T - (e3 + e2);
    double y0 = r - w;
    double y1 = (r - y0) - w;
    double sn = kernel_sin(y0, y1);
    double cs = kernel_cos(y0, y1);
    bool swap = (n & 1) != 0;
    double a = swap ? cs : sn;
    double b = swap ? sn : cs;
    std::uint64_t neg_a = (n & 2) << 62;
    std::uint64_t neg_b = ((n + 1) & 2) << 62;
    s_out = from_bits(to_bits(a) ^ neg_a);
    c_out = from_bits(to_bits(b) ^ neg_b);
}
}  // namespace trig

// (sin x, cos x), bit for bit trig.rs's for |x| < 2^19 pi/2 (beyond: the C library's,
// where the Rust takes musl's; the planner's angles never get there).
inline void sin_cos(double x, double &s, double &c) {
    if (std::fabs(x) < trig::MEDIUM) {
        trig::reduced(x, s, c);
    } else {
        s = std::sin(x);
        c = std::cos(x);
    }
}

// ---------------------------------------------------------------------------
// musl's hypot (the libm crate's, math::hypot)

inline void hypot_sq(double x, double &hi, double &lo) {
    const double SPLIT = 134217728. + 1.;
    double xc = x * SPLIT;
    double xh = x - xc + xc;
    double xl = x - xh;
    hi = x * x;
    lo = xh * xh - hi + 2. * xh * xl + xl * xl;
}

inline double hypot(double x, double y) {
    const double x1p700 = from_bits(0x6bb0000000000000ULL);
    const double x1p_700 = from_bits(0x1430000000000000ULL);
    std::uint64_t uxi = to_bits(x) & (~0ULL >> 1);
    std::uint64_t uyi = to_bits(y) & (~0ULL >> 1);
    if (uxi < uyi) {
        std::uint64_t t = uxi;
        uxi = uyi;
        uyi = t;
    }
    std::int64_t ex = static_cast<std::int64_t>(uxi >> 52);
    std::int64_t ey = static_cast<std::int64_t>(uyi >> 52);
    x = from_bits(uxi);
    y = from_bits(uyi);
    if (ey == 0x7ff) return y;
    if (ex == 0x7ff || uyi == 0) return x;
    if (ex - ey > 64) return x + y;
    double z = 1.;
    if (ex > 0x3ff + 510) {
        z = x1p700;
        x *= x1p_700;
        y *= x1p_700;
    } else if (ey < 0x3ff - 450) {
        z = x1p_700;
        x *= x1p700;
        y *= x1p700;
    }
    double hx, lx, hy, ly;
    hypot_sq(x, hx, lx);
    hypot_sq(y, hy, ly);
    return z * std::sqrt(ly + lx + hy + hx);
}

// ---------------------------------------------------------------------------
// angles.rs: wrap_angle, to (-pi, pi]

constexpr double PI = 3.141592653589793;
constexpr double TAU = 6.283185307179586;

inline double wrap_angle(double a) {
    double w = a - TAU * std::floor((a + PI) / TAU);
    return w <= -PI ? w + TAU : w;
}

// ---------------------------------------------------------------------------
// geometry.rs

struct Vehicle {
    double l_b;  // arm length [m]
    double w;    // body box width [m]
    double h;    // body box height [m]
};

inline P2 end_effector(const Vehicle &p, const double q[4]) {
    double s, c;
    sin_cos(q[2] + q[3], s, c);
    return {q[0] + p.l_b * c, q[1] - p.l_b * s};
}

struct Footprint {
    P2 centre;
    double pitch;
    P2 half_extents;
    P2 tip;

    Footprint(const Vehicle &p, const double q[4])
        : centre{q[0], q[1]}, pitch(q[2]), half_extents{0.5 * p.w, 0.5 * p.h}, tip(end_effector(p, q)) {}

    void pitch_sin_cos(double &s, double &c) const {
        if (pitch == 0.0) {
            s = pitch;
            c = 1.0;
        } else {
            sin_cos(pitch, s, c);
        }
    }
};

// ---------------------------------------------------------------------------
// scene/fast.rs

constexpr double EPSILON = std::numeric_limits<double>::epsilon();
constexpr double CONTACT_EPS = 10.0 * EPSILON;
constexpr double PRUNE_SLACK = 1e-9;
constexpr double ON_LINE = 1e-9;

inline P2 sub(P2 a, P2 b) { return {a[0] - b[0], a[1] - b[1]}; }
inline double dot(P2 a, P2 b) { return a[0] * b[0] + a[1] * b[1]; }
inline double mn(double a, double b) { return a < b ? a : b; }
inline double mx(double a, double b) { return a > b ? a : b; }

struct Vertex {
    P2 p;
    P2 e;
    double inv;
};

struct Piece {
    std::size_t obstacle;
    P2 lo, hi;
    bool rect;
    std::size_t start, end;
};

inline double point_segment2(P2 x, P2 a, P2 e, double inv) {
    P2 d = sub(x, a);
    double t = mn(mx(dot(d, e) * inv, 0.0), 1.0);
    P2 r = {d[0] - t * e[0], d[1] - t * e[1]};
    return dot(r, r);
}

inline bool faces(double h, double inv, double cut2) {
    double s2 = h * std::fabs(h) * inv;
    return (-ON_LINE * ON_LINE) <= s2 && s2 <= cut2;
}

inline double relax(double b2) { return b2 + PRUNE_SLACK * (b2 + 1.0) + PRUNE_SLACK * PRUNE_SLACK; }

inline double point_box2(P2 x, const Piece &p) {
    double dx = mx(mx(p.lo[0] - x[0], x[0] - p.hi[0]), 0.0);
    double dz = mx(mx(p.lo[1] - x[1], x[1] - p.hi[1]), 0.0);
    return dx * dx + dz * dz;
}

inline double box_gap2(P2 lo, P2 hi, const Piece &p) {
    double gx = mx(mx(p.lo[0] - hi[0], lo[0] - p.hi[0]), 0.0);
    double gz = mx(mx(p.lo[1] - hi[1], lo[1] - p.hi[1]), 0.0);
    return gx * gx + gz * gz;
}

inline double contact_zero2(double d2) { return d2 <= CONTACT_EPS * CONTACT_EPS ? 0.0 : d2; }

struct Seg {
    P2 a, b, e;
    double inv;
    P2 lo, hi;

    Seg() = default;
    Seg(P2 a_, P2 b_) : a(a_), b(b_) {
        e = sub(b, a);
        double l2 = dot(e, e);
        inv = l2 > 0.0 ? 1.0 / l2 : 0.0;
        lo = {fmin_rs(a[0], b[0]), fmin_rs(a[1], b[1])};
        hi = {fmax_rs(a[0], b[0]), fmax_rs(a[1], b[1])};
    }

    double piece2(const Piece &p, const Vertex *vs, std::size_t nv, double cut2, bool with_a) const {
        double gap2 = box_gap2(lo, hi, p);
        if (gap2 > cut2) return std::numeric_limits<double>::infinity();
        P2 m = {e[1], -e[0]};
        double lo_h = std::numeric_limits<double>::infinity();
        double hi_h = -std::numeric_limits<double>::infinity();
        double best = std::numeric_limits<double>::infinity();
        for (std::size_t i = 0; i < nv; ++i) {
            const Vertex &v = vs[i];
            double h = dot(m, sub(v.p, a));
            lo_h = fmin_rs(lo_h, h);
            hi_h = fmax_rs(hi_h, h);
            best = fmin_rs(best, point_segment2(v.p, a, e, inv));
        }
        bool separated = lo_h > 0.0 || hi_h < 0.0;
        if (p.rect) {
            if (!(separated || gap2 > 0.0)) return 0.0;
            best = fmin_rs(best, point_box2(b, p));
            if (with_a) best = fmin_rs(best, point_box2(a, p));
            return best;
        }
        for (std::size_t i = 0; i < nv; ++i) {
            const Vertex &v = vs[i];
            P2 n = {v.e[1], -v.e[0]};
            double ha = dot(n, sub(a, v.p));
            double hb = dot(n, sub(b, v.p));
            separated |= ha > 0.0 && hb > 0.0;
            double thr2 = fmin_rs(cut2, relax(best));
            if (faces(hb, v.inv, thr2)) best = fmin_rs(best, point_segment2(b, v.p, v.e, v.inv));
            if (with_a && faces(ha, v.inv, thr2)) best = fmin_rs(best, point_segment2(a, v.p, v.e, v.inv));
        }
        return separated ? best : 0.0;
    }
};

struct Probe {
    P2 c, a1, a3;
    double hx, hz;
    std::array<P2, 4> corners;
    P2 lo, hi;
    Seg arm;

    explicit Probe(const Footprint &fp) {
        double s, cc;
        fp.pitch_sin_cos(s, cc);
        hx = fp.half_extents[0];
        hz = fp.half_extents[1];
        P2 o = fp.centre;
        auto mk = [&](double u, double v) -> P2 { return {o[0] + u * cc + v * s, o[1] - u * s + v * cc}; };
        corners = {mk(-hx, -hz), mk(hx, -hz), mk(hx, hz), mk(-hx, hz)};
        lo = corners[0];
        hi = corners[0];
        for (int k = 1; k < 4; ++k) {
            lo = {fmin_rs(lo[0], corners[k][0]), fmin_rs(lo[1], corners[k][1])};
            hi = {fmax_rs(hi[0], corners[k][0]), fmax_rs(hi[1], corners[k][1])};
        }
        c = o;
        a1 = {cc, -s};
        a3 = {s, cc};
        arm = Seg(fp.centre, fp.tip);
    }

    double box2(const Piece &p, const Vertex *vs, std::size_t nv, double cut2) const {
        double gap2 = box_gap2(lo, hi, p);
        if (gap2 > cut2) return std::numeric_limits<double>::infinity();
        const double inf = std::numeric_limits<double>::infinity();
        double umin = inf, umax = -inf, wmin = inf, wmax = -inf;
        double best = inf;
        for (std::size_t i = 0; i < nv; ++i) {
            P2 d = sub(vs[i].p, c);
            double u = dot(d, a1), w = dot(d, a3);
            umin = fmin_rs(umin, u);
            umax = fmax_rs(umax, u);
            wmin = fmin_rs(wmin, w);
            wmax = fmax_rs(wmax, w);
            double dx = fmax_rs(std::fabs(u) - hx, 0.0);
            double dz = fmax_rs(std::fabs(w) - hz, 0.0);
            best = fmin_rs(best, dx * dx + dz * dz);
        }
        bool separated = umin > hx || umax < -hx || wmin > hz || wmax < -hz;
        if (p.rect) {
            if (!(separated || gap2 > 0.0)) return 0.0;
            for (const P2 &k : corners) best = fmin_rs(best, point_box2(k, p));
            return best;
        }
        for (std::size_t i = 0; i < nv; ++i) {
            const Vertex &v = vs[i];
            P2 n = {v.e[1], -v.e[0]};
            double h_min = inf;
            for (const P2 &k : corners) {
                double h = dot(n, sub(k, v.p));
                h_min = fmin_rs(h_min, h);
                if (faces(h, v.inv, fmin_rs(cut2, relax(best)))) best = fmin_rs(best, point_segment2(k, v.p, v.e, v.inv));
            }
            separated |= h_min > 0.0;
        }
        return separated ? best : 0.0;
    }

    double rect2(const Piece &p, double cut2) const {
        double xs[2] = {p.lo[0] - c[0], p.hi[0] - c[0]};
        double zs[2] = {p.lo[1] - c[1], p.hi[1] - c[1]};
        double best = std::numeric_limits<double>::infinity();
        double gap2 = box_gap2(lo, hi, p);
        if (gap2 <= cut2) {
            double ux[2] = {xs[0] * a1[0], xs[1] * a1[0]};
            double uz[2] = {zs[0] * a1[1], zs[1] * a1[1]};
            double wx[2] = {xs[0] * a3[0], xs[1] * a3[0]};
            double wz[2] = {zs[0] * a3[1], zs[1] * a3[1]};
            bool separated = (gap2 > 0.0) | (mn(ux[0], ux[1]) + mn(uz[0], uz[1]) > hx) |
                             (mx(ux[0], ux[1]) + mx(uz[0], uz[1]) < -hx) |
                             (mn(wx[0], wx[1]) + mn(wz[0], wz[1]) > hz) |
                             (mx(wx[0], wx[1]) + mx(wz[0], wz[1]) < -hz);
            auto d = [&](int i) {
                double u = ux[i & 1] + uz[i >> 1];
                double w = wx[i & 1] + wz[i >> 1];
                double dx = mx(std::fabs(u) - hx, 0.0);
                double dz = mx(std::fabs(w) - hz, 0.0);
                return dx * dx + dz * dz;
            };
            auto k = [&](int i) { return point_box2(corners[i], p); };
            best = mn(mn(mn(d(0), d(1)), mn(d(2), d(3))), mn(mn(k(0), k(1)), mn(k(2), k(3))));
            if (!separated) return 0.0;
        }
        gap2 = box_gap2(arm.lo, arm.hi, p);
        if (gap2 <= fmin_rs(cut2, relax(best))) {
            P2 m = {arm.e[1], -arm.e[0]};
            double hxs[2] = {xs[0] * m[0], xs[1] * m[0]};
            double hzs[2] = {zs[0] * m[1], zs[1] * m[1]};
            bool separated = (gap2 > 0.0) | (mn(hxs[0], hxs[1]) + mn(hzs[0], hzs[1]) > 0.0) |
                             (mx(hxs[0], hxs[1]) + mx(hzs[0], hzs[1]) < 0.0);
            auto v = [&](int i) {
                P2 q = {(i & 1) == 0 ? p.lo[0] : p.hi[0], i < 2 ? p.lo[1] : p.hi[1]};
                return point_segment2(q, arm.a, arm.e, arm.inv);
            };
            best = mn(best, mn(mn(v(0), v(1)), mn(mn(v(2), v(3)), point_box2(arm.b, p))));
            if (!separated) return 0.0;
        }
        return best;
    }

    double convex2(const Piece &p, const Vertex *vs, std::size_t nv, double cut2) const {
        double b2 = box2(p, vs, nv, cut2);
        return fmin_rs(b2, arm.piece2(p, vs, nv, fmin_rs(cut2, relax(b2)), false));
    }

    double piece2(const Piece &p, const Vertex *vs, std::size_t nv, double cut2) const {
        double d2 = p.rect ? rect2(p, cut2) : convex2(p, vs, nv, cut2);
        return contact_zero2(d2);
    }
};

// ---------------------------------------------------------------------------
// scene/mod.rs: limits, the scene, its queries

struct Limits {
    P2 x, z;
    double slack(P2 p) const {
        return fmin_rs(fmin_rs(fmin_rs(p[0] - x[0], x[1] - p[0]), p[1] - z[0]), z[1] - p[1]);
    }
};

struct Clearance {
    double distance;
    long obstacle;  // -1: none
};

struct StateCheck {
    Clearance clearance;
    double limit_slack;
};

struct Scene {
    Limits limits;
    double safety_margin = 0.0;
    std::vector<Piece> pieces;
    std::vector<Vertex> verts;

    // Pieces::push: a convex piece, vertices counter-clockwise.
    void push(std::size_t obstacle, const std::vector<P2> &pts) {
        std::size_t start = verts.size();
        std::size_t n = pts.size();
        for (std::size_t i = 0; i < n; ++i) {
            P2 e = sub(pts[(i + 1) % n], pts[i]);
            verts.push_back({pts[i], e, 1.0 / dot(e, e)});
        }
        P2 lo = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
        P2 hi = {-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
        for (const P2 &p : pts)
            for (int k = 0; k < 2; ++k) {
                lo[k] = fmin_rs(lo[k], p[k]);
                hi[k] = fmax_rs(hi[k], p[k]);
            }
        bool rect = n == 4;
        for (const P2 &p : pts)
            rect = rect && (p[0] == lo[0] || p[0] == hi[0]) && (p[1] == lo[1] || p[1] == hi[1]);
        for (std::size_t i = start; i < verts.size(); ++i)
            rect = rect && ((verts[i].e[0] == 0.0) != (verts[i].e[1] == 0.0));
        pieces.push_back({obstacle, lo, hi, rect, start, verts.size()});
    }

    Clearance probe_clearance(const Probe &q) const {
        double best2 = std::numeric_limits<double>::infinity();
        long obstacle = -1;
        for (const Piece &p : pieces) {
            double d2 = q.piece2(p, &verts[p.start], p.end - p.start, relax(best2));
            if (d2 < best2) {
                best2 = d2;
                obstacle = static_cast<long>(p.obstacle);
            }
        }
        return {std::sqrt(best2), obstacle};
    }

    double probe_slack(const Footprint &fp, const Probe &q) const {
        double s = limits.slack(fp.tip);
        for (const P2 &c : q.corners) s = fmin_rs(s, limits.slack(c));
        return s;
    }

    Clearance clearance(const Footprint &fp) const { return probe_clearance(Probe(fp)); }

    StateCheck check(const Footprint &fp) const {
        Probe q(fp);
        return {probe_clearance(q), probe_slack(fp, q)};
    }

    bool is_collision(const Footprint &fp) const {
        Probe q(fp);
        if (probe_slack(fp, q) < 0.0) return true;
        double margin = safety_margin;
        double cut2 = relax(margin * margin);
        for (const Piece &p : pieces) {
            double d2 = q.piece2(p, &verts[p.start], p.end - p.start, cut2);
            if (d2 <= cut2 && std::sqrt(d2) < margin) return true;
        }
        return false;
    }
};

// ---------------------------------------------------------------------------
// plan/edge.rs: the level pose check and the certified edge check (Geometric)

inline bool level_pose_valid(const Vehicle &v, const Scene &scene, const double q[3]) {
    double q4[4] = {q[0], q[1], 0.0, q[2]};
    return !scene.is_collision(Footprint(v, q4));
}

constexpr double SKIP_SLACK = 1e-9;
constexpr double GRAZE = 1e-3;
constexpr double GRAZE_MIN = 1e-6;

struct Geometric {
    const Vehicle *params;
    const Scene *scene;
    double resolution;
    mutable std::uint64_t poses_checked = 0;  // certifier budgets computed (statistics only)

    // Certifier::budget: the pose's budget less SKIP_SLACK; false below the floor.
    bool budget(const double q[3], double floor, double &b) const {
        ++poses_checked;
        double q4[4] = {q[0], q[1], 0.0, q[2]};
        StateCheck chk = scene->check(Footprint(*params, q4));
        b = fmin_rs(chk.clearance.distance - scene->safety_margin, chk.limit_slack) - SKIP_SLACK;
        return b >= floor;
    }

    // Geometric::check_edge for the segment from `from`, delta `d`.
    bool check_edge(const double from[3], const double d[3]) const {
        double floor = fmax_rs(resolution * GRAZE, GRAZE_MIN);
        double end[3] = {from[0] + d[0], from[1] + d[1], from[2] + d[2]};
        double left;
        if (!budget(from, floor, left)) return false;
        // Certifier::advance(from, end)
        double dd[3] = {end[0] - from[0], end[1] - from[1], end[2] - from[2]};
        double travel = arslrm::hypot(dd[0], dd[1]) + std::fabs(dd[2]) * params->l_b;
        double done = 0.0;
        while (travel - done > left) {
            done += left;
            double s = done / travel;
            double q[3] = {from[0] + s * dd[0], from[1] + s * dd[1], from[2] + s * dd[2]};
            if (!budget(q, floor, left)) return false;
        }
        left -= travel - done;
        double b;
        return budget(end, floor, b);
    }

    // plan/mod.rs geometric_edge_valid: a to b, each (x, z, q7), the arm the short way.
    bool edge_valid(const double a[3], const double b[3]) const {
        double from[3] = {a[0], a[1], wrap_angle(a[2])};
        double d[3] = {b[0] - from[0], b[1] - from[1], wrap_angle(b[2] - from[2])};
        return check_edge(from, d);
    }
};

}  // namespace arslrm
