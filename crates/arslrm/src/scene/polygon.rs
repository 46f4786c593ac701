//! Simple polygons: validation (orientation, self-intersection, area) and
//! the decomposition into convex pieces that parry2d queries.

use crate::geometry::P2;

/// Bounding box `(lo, hi)` of points.
pub(super) fn bounds_of(pts: &[P2]) -> (P2, P2) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in pts {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

fn cross(o: P2, a: P2, b: P2) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

pub(super) fn signed_area(poly: &[P2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let p = poly[i];
            let q = poly[(i + 1) % n];
            p[0] * q[1] - q[0] * p[1]
        })
        .sum::<f64>()
        * 0.5
}

fn segments_cross(p1: P2, p2: P2, q1: P2, q2: P2) -> bool {
    let d1 = cross(q1, q2, p1);
    let d2 = cross(q1, q2, p2);
    let d3 = cross(p1, p2, q1);
    let d4 = cross(p1, p2, q2);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |a: P2, b: P2, p: P2, d: f64| {
        d == 0.0
            && p[0] >= a[0].min(b[0])
            && p[0] <= a[0].max(b[0])
            && p[1] >= a[1].min(b[1])
            && p[1] <= a[1].max(b[1])
    };
    on(q1, q2, p1, d1) || on(q1, q2, p2, d2) || on(p1, p2, q1, d3) || on(p1, p2, q2, d4)
}

/// Most vertices of one obstacle polygon (the simplicity check is quadratic).
pub(crate) const MAX_VERTICES: usize = 1024;

/// Validates a simple polygon and returns it counter-clockwise, without a
/// repeated closing vertex.
pub fn normalise_polygon(polygon: &[P2]) -> Result<Vec<P2>, String> {
    if polygon.len() > MAX_VERTICES {
        return Err(format!(
            "a polygon may have at most {MAX_VERTICES} vertices, got {} (simplify it)",
            polygon.len()
        ));
    }
    let mut poly: Vec<P2> = polygon.to_vec();
    if poly.len() >= 2 && poly.first() == poly.last() {
        poly.pop();
    }
    if poly.len() < 3 {
        return Err(format!(
            "a polygon needs at least 3 distinct points, got {}",
            poly.len()
        ));
    }
    if let Some((i, p)) = poly
        .iter()
        .enumerate()
        .find(|(_, p)| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(format!("point {i} is not finite: {p:?}"));
    }
    let n = poly.len();
    for i in 0..n {
        if poly[i] == poly[(i + 1) % n] {
            return Err(format!("points {i} and {} coincide", (i + 1) % n));
        }
    }
    for i in 0..n {
        for j in i + 1..n {
            // Adjacent edges share a vertex; skip them.
            if j == i + 1 || (i == 0 && j == n - 1) {
                continue;
            }
            if segments_cross(poly[i], poly[(i + 1) % n], poly[j], poly[(j + 1) % n]) {
                return Err(format!(
                    "self-intersecting: edge {i}-{} crosses edge {j}-{}",
                    (i + 1) % n,
                    (j + 1) % n
                ));
            }
        }
    }
    let area = signed_area(&poly);
    if area.abs() < 1e-9 {
        return Err("zero area".into());
    }
    if area < 0.0 {
        poly.reverse();
    }
    Ok(poly)
}

/// Splits a counter-clockwise simple polygon into convex pieces: the polygon
/// itself when convex, otherwise triangles by ear clipping.
pub(super) fn convex_decomposition(poly: &[P2]) -> Vec<Vec<P2>> {
    let n = poly.len();
    let convex = (0..n).all(|i| cross(poly[i], poly[(i + 1) % n], poly[(i + 2) % n]) >= 0.0);
    if convex {
        // Drop collinear vertices, which parry's convex polygon does not want.
        let pts: Vec<P2> = (0..n)
            .filter(|&i| cross(poly[(i + n - 1) % n], poly[i], poly[(i + 1) % n]).abs() > 1e-12)
            .map(|i| poly[i])
            .collect();
        return vec![pts];
    }
    let mut idx: Vec<usize> = (0..n).collect();
    let mut out = Vec::new();
    let mut guard = 0;
    while idx.len() > 3 && guard < 10 * n * n {
        guard += 1;
        let m = idx.len();
        let mut clipped = false;
        for k in 0..m {
            let (ia, ib, ic) = (idx[(k + m - 1) % m], idx[k], idx[(k + 1) % m]);
            let (a, b, c) = (poly[ia], poly[ib], poly[ic]);
            if cross(a, b, c) <= 1e-12 {
                continue;
            }
            let inside = idx.iter().any(|&j| {
                j != ia
                    && j != ib
                    && j != ic
                    && cross(a, b, poly[j]) >= 0.0
                    && cross(b, c, poly[j]) >= 0.0
                    && cross(c, a, poly[j]) >= 0.0
            });
            if !inside {
                out.push(vec![a, b, c]);
                idx.remove(k);
                clipped = true;
                break;
            }
        }
        if !clipped {
            break;
        }
    }
    if idx.len() == 3 {
        let tri = vec![poly[idx[0]], poly[idx[1]], poly[idx[2]]];
        if cross(tri[0], tri[1], tri[2]).abs() > 1e-12 {
            out.push(tri);
        }
    }
    out
}
