"""The native OMPL harness from Python: build it, write its problem file, run it.

``arslrm-ompl`` (``arslrm_ompl.cpp``, ``scene.hpp``) reads the problem from a small text file
(``problem.hpp`` documents it) that :func:`problem_text` writes from an ``arslrm_rs.Scenario``:
the limits, the safety margin, the vehicle's arm length and body box, the planner's
resolution, goal bias, step, ``k_rrt`` and metric weight, the start, the goal and the
obstacles' convex pieces. The pieces are decomposed here exactly as the Rust core does
(``scene/polygon.rs``: counter-clockwise, collinear vertices dropped, ear clipping for a
non-convex polygon; then parry2d's ``ConvexPolygon::from_convex_polyline``, which drops
nearly collinear vertices), because ``arslrm_rs`` does not expose them; ``agree.py`` shows
that the result is the same scene.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
BUILD_SCRIPT = HERE / "build"

# Display names of the native planners (the table's rows) by their --planners id.
PLANNERS = {"RRTstar-cpp": "RRTstar", "InformedRRTstar-cpp": "InformedRRTstar"}
LABELS = {k: f"{v} (C++)" for k, v in PLANNERS.items()}


def build() -> Path:
    """Builds arslrm-ompl if needed (installing libompl-dev when missing, as root); its path."""
    out = subprocess.run(["bash", str(BUILD_SCRIPT)], check=True, stdout=subprocess.PIPE, text=True)
    return Path(out.stdout.strip().splitlines()[-1])


# ----------------------------------------------------------------------------
# Convex pieces as scene/polygon.rs and parry2d make them


def _cross(o, a, b):
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _signed_area(poly):
    n = len(poly)
    return sum(poly[i][0] * poly[(i + 1) % n][1] - poly[(i + 1) % n][0] * poly[i][1] for i in range(n)) * 0.5


def _normalise(polygon):
    """normalise_polygon (the scenario is already validated): counter-clockwise, no closing vertex."""
    poly = [tuple(map(float, p)) for p in polygon]
    if len(poly) >= 2 and poly[0] == poly[-1]:
        poly.pop()
    if _signed_area(poly) < 0.0:
        poly.reverse()
    return poly


def _convex_decomposition(poly):
    n = len(poly)
    if all(_cross(poly[i], poly[(i + 1) % n], poly[(i + 2) % n]) >= 0.0 for i in range(n)):
        return [[poly[i] for i in range(n) if abs(_cross(poly[(i + n - 1) % n], poly[i], poly[(i + 1) % n])) > 1e-12]]
    idx = list(range(n))
    out = []
    guard = 0
    while len(idx) > 3 and guard < 10 * n * n:
        guard += 1
        m = len(idx)
        clipped = False
        for k in range(m):
            ia, ib, ic = idx[(k + m - 1) % m], idx[k], idx[(k + 1) % m]
            a, b, c = poly[ia], poly[ib], poly[ic]
            if _cross(a, b, c) <= 1e-12:
                continue
            inside = any(
                j not in (ia, ib, ic)
                and _cross(a, b, poly[j]) >= 0.0
                and _cross(b, c, poly[j]) >= 0.0
                and _cross(c, a, poly[j]) >= 0.0
                for j in idx
            )
            if not inside:
                out.append([a, b, c])
                idx.pop(k)
                clipped = True
                break
        if not clipped:
            break
    if len(idx) == 3:
        tri = [poly[i] for i in idx]
        if abs(_cross(tri[0], tri[1], tri[2])) > 1e-12:
            out.append(tri)
    return out


def _parry_kept(points):
    """parry2d's ConvexPolygon::from_convex_polyline: the vertices it keeps (None: flat)."""
    eps_unit = 2.220446049250313e-16
    eps = math.sqrt(eps_unit)
    pts = list(points)
    normals = []
    for i1 in range(len(pts)):
        i2 = (i1 + 1) % len(pts)
        ab = (pts[i2][0] - pts[i1][0], pts[i2][1] - pts[i1][1])
        v = (ab[1], -ab[0])
        nrm = math.sqrt(v[0] * v[0] + v[1] * v[1])
        if nrm <= eps_unit:
            return None
        normals.append((v[0] / nrm, v[1] / nrm))
    dot = lambda a, b: a[0] * b[0] + a[1] * b[1]  # noqa: E731
    nremoved = 1 if dot(normals[0], normals[-1]) > 1.0 - eps else 0
    for i2 in range(1, len(pts)):
        if dot(normals[i2 - 1], normals[i2]) > 1.0 - eps:
            nremoved += 1
        else:
            pts[i2 - nremoved] = pts[i2]
            normals[i2 - nremoved] = normals[i2]
    pts = pts[: len(pts) - nremoved]
    return pts if len(pts) > 2 else None


def convex_pieces(obstacles):
    """(obstacle index, vertices) of every convex piece, in the scene's order."""
    out = []
    for i, ob in enumerate(obstacles):
        for piece in _convex_decomposition(_normalise(ob["polygon"])):
            kept = _parry_kept(piece)
            if kept is None:
                raise ValueError(f"obstacle {ob['name']}: degenerate (flat) piece")
            out.append((i, kept))
    return out


# ----------------------------------------------------------------------------
# The problem file


def problem_text(scn) -> str:
    r = repr
    lim, v, c, g = scn.limits, scn.vehicle, scn.planner, scn.goal
    lines = [
        f"# arslrm problem for arslrm-ompl, from {scn.origin} (written by benches/peers/native/native.py)",
        f"limits {r(lim['x'][0])} {r(lim['x'][1])} {r(lim['z'][0])} {r(lim['z'][1])}",
        f"safety_margin {r(scn.safety_margin)}",
        f"vehicle {r(v.l_b)} {r(v.w)} {r(v.h)}  # l_b w h",
        f"resolution {r(c['resolution'])}",
        "start " + " ".join(r(float(x)) for x in scn.start),
        f"goal {r(g['point'][0])} {r(g['point'][1])} {r(g['tolerance'])}",
        f"goal_bias {r(c['goal_bias'])}",
        f"step_xz {r(c['step_xz'])}",
        f"k_rrt {r(c['k_rrt'])}",
        f"arm_metric_weight {r(c['arm_metric_weight'])}",
    ]
    for i, pts in convex_pieces(scn.obstacles):
        lines.append(f"piece {i} {len(pts)} " + " ".join(f"{r(p[0])} {r(p[1])}" for p in pts)
                     + f"  # {scn.obstacles[i]['name']}")
    return "\n".join(lines) + "\n"


def write_problem(scn, path=None) -> Path:
    if path is None:
        fd, path = tempfile.mkstemp(prefix="arslrm-problem-", suffix=".txt")
        os.close(fd)
    Path(path).write_text(problem_text(scn))
    return Path(path)


# ----------------------------------------------------------------------------
# Runs


def run_plan(binary, problem, planner_id, seed, kind, val, foci=36, motion_check="edge-rs", timeout=None) -> dict:
    """One native run in its own process (the seed is set before OMPL's first RNG)."""
    cmd = [str(binary), "plan", str(problem), "--planner", PLANNERS[planner_id], "--seed", str(seed),
           "--time" if kind == "time" else "--iterations", repr(val) if kind == "time" else str(val),
           "--foci", str(foci), "--motion-check", motion_check]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    for line in out.stdout.splitlines():
        if line.startswith("{"):
            r = json.loads(line)
            r["budget"] = [kind, val]
            return r
    raise RuntimeError(f"arslrm-ompl failed ({' '.join(cmd)}), exit {out.returncode}:\n{out.stderr[-3000:]}")
