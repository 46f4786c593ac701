#!/usr/bin/env python3
"""The native harness's footprint check against the project's: every verdict must agree.

Draws states (x, z, pitch 0, q7): ``--uniform`` uniform over the scenario's limits, and
``--near`` on the edge of the verdict, found by bisecting random short segments whose ends
``Scenario.is_collision`` judges differently, to a random depth (8-60 halvings, so from a few
mm down to the last bit off the boundary); of those, the ones whose ``Scenario.clearance`` is
within 5 mm of the safety margin count as the margin set (at least ``--near`` of them), the
others lie on the edge of the limits. For each state the C++ port's ``is_collision`` must equal
``arslrm_rs.Scenario.is_collision((x, z, 0, q7))``, and its clearance is compared with
``Scenario.clearance``. Then ``--edges`` random edges (up to 1.5 m and 3 rad, the arm the
short way, from valid uniform states, a third of them from states near the margin) must get ``Scenario.motion_valid``'s
verdict from the port of edge.rs's certified check.

Exit status 1 (and a message) on any disagreement. Used by peers.py before any native timing;
standalone:

    .venv-peers/bin/python benches/peers/native/agree.py [--scenario scenarios/bridge.toml] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import native  # noqa: E402

ROOT = HERE.parents[2]
NEAR_MM = 5.0


def _bisect_states(scn, rng, want, margin):
    """States on the edge of the verdict: (margin set, limit-edge set), bisection steps."""
    lim = scn.limits
    lo = np.array([lim["x"][0], lim["z"][0], -math.pi])
    hi = np.array([lim["x"][1], lim["z"][1], math.pi])
    is_collision, clearance = scn.is_collision, scn.clearance
    near, edge = [], []
    calls = 0
    tries = 0
    while len(near) < want:
        tries += 1
        if tries > 200 * want:
            raise RuntimeError(f"found only {len(near)} states near the margin in {tries} segments")
        a = rng.uniform(lo - 0.5, hi + 0.5)
        b = a + rng.uniform([-0.6, -0.6, -0.8], [0.6, 0.6, 0.8])
        ca = is_collision((a[0], a[1], 0.0, a[2]))
        cb = is_collision((b[0], b[1], 0.0, b[2]))
        calls += 2
        if ca == cb:
            continue
        depth = int(rng.integers(8, 61))
        for _ in range(depth):
            m = 0.5 * (a + b)
            cm = is_collision((m[0], m[1], 0.0, m[2]))
            calls += 1
            if cm == ca:
                a = m
            else:
                b = m
        # Both ends of the last bracket: one on each side of the verdict.
        for q in (a, b):
            q = (float(q[0]), float(q[1]), 0.0, float(q[2]))
            c = clearance(q)
            (near if abs(c - margin) < NEAR_MM * 1e-3 else edge).append(q)
    return near, edge, calls


def run(scn, binary, n_uniform=30_000, n_near=3_000, n_edges=20_000, seed=2026, log=print) -> dict:
    import arslrm_rs  # noqa: F401  (the scenario's module)

    rng = np.random.default_rng(seed)
    margin = scn.safety_margin
    lim = scn.limits
    t0 = time.perf_counter()
    uni = rng.uniform([lim["x"][0], lim["z"][0], -math.pi], [lim["x"][1], lim["z"][1], math.pi], size=(n_uniform, 3))
    uniform = [(float(x), float(z), 0.0, float(q7)) for x, z, q7 in uni]
    near, edge, bis_calls = _bisect_states(scn, rng, n_near, margin)
    states = uniform + near + edge
    sets = [("uniform over the limits", 0, len(uniform)),
            (f"within {NEAR_MM:g} mm of the margin (bisected)", len(uniform), len(uniform) + len(near)),
            ("on the edge of the limits (bisected)", len(uniform) + len(near), len(states))]
    py_t = time.perf_counter()
    ref = np.array([scn.is_collision(q) for q in states], dtype=bool)
    py_ns = 1e9 * (time.perf_counter() - py_t) / len(states)
    ref_c = np.array([scn.clearance(q) for q in states])

    with tempfile.TemporaryDirectory(prefix="arslrm-agree-") as tmp:
        tmp = Path(tmp)
        problem = native.write_problem(scn, tmp / "problem.txt")
        np.asarray(states, dtype="<f8").tofile(tmp / "states.f64")
        info = json.loads(subprocess.run([str(binary), "check", str(problem), str(tmp / "states.f64"), str(tmp / "out.f64")],
                                         check=True, capture_output=True, text=True).stdout)
        got = np.fromfile(tmp / "out.f64", dtype="<f8").reshape(-1, 3)

        # Edges: from valid uniform states (as a tree's edges start) and, a third, from states
        # on the margin (either side), up to 1.5 m and 3 rad.
        m = n_edges
        k = m // 3
        free = uni[~ref[: len(uniform)]]
        a = free[rng.integers(0, len(free), size=m)].copy()
        pick = rng.integers(0, len(near), size=k)
        a[:k] = np.array([(near[i][0], near[i][1], near[i][3]) for i in pick])
        r = 1.5 * np.sqrt(rng.uniform(0, 1, m))
        phi = rng.uniform(-math.pi, math.pi, m)
        turn = rng.uniform(-3.0, 3.0, m) * (rng.uniform(0, 1, m) < 0.8)
        short = rng.uniform(0, 1, m) < 0.3
        r[short] *= 0.05
        b = np.column_stack([a[:, 0] + r * np.cos(phi), a[:, 1] + r * np.sin(phi), a[:, 2] + turn])
        b[:, 2] = np.array([arslrm_rs.wrap_angle(float(t)) for t in b[:, 2]])
        edges = np.column_stack([a, b])
        edges.astype("<f8").tofile(tmp / "edges.f64")
        einfo = json.loads(subprocess.run([str(binary), "edges", str(problem), str(tmp / "edges.f64"), str(tmp / "eout.f64")],
                                          check=True, capture_output=True, text=True).stdout)
        egot = np.fromfile(tmp / "eout.f64", dtype="<f8").reshape(-1, 2)
    py_t = time.perf_counter()
    eref = np.array([scn.motion_valid(tuple(map(float, e[:3])), tuple(map(float, e[3:]))) for e in edges], dtype=bool)
    py_edge_us = 1e6 * (time.perf_counter() - py_t) / len(edges)

    mine = got[:, 0] != 0.0
    bad = np.nonzero(mine != ref)[0]
    finite = np.isfinite(ref_c) & np.isfinite(got[:, 1])
    dc = np.abs(got[finite, 1] - ref_c[finite])
    same_inf = bool(np.all(np.isfinite(ref_c) == np.isfinite(got[:, 1])))
    emine = egot[:, 0] != 0.0
    ebad = np.nonzero(emine != eref)[0]
    res = {
        "scenario": scn.origin,
        "seed": seed,
        "states": len(states),
        "state_sets": [{"set": name, "states": j - i, "collisions": int(ref[i:j].sum()),
                        "disagree": int(np.count_nonzero(mine[i:j] != ref[i:j]))} for name, i, j in sets],
        "bisection_calls": bis_calls,
        "near_margin_abs_max_m": float(max(abs(scn.clearance(q) - margin) for q in near)),
        "near_margin_abs_min_m": float(min(abs(scn.clearance(q) - margin) for q in near)),
        "disagree": int(len(bad)),
        "clearance_max_abs_diff_m": float(dc.max()) if dc.size else 0.0,
        "clearance_bit_identical": int(np.count_nonzero(got[finite, 1] == ref_c[finite])),
        "clearance_compared": int(finite.sum()),
        "clearance_infinite_same": same_inf,
        "edges": int(len(edges)),
        "edges_valid": int(eref.sum()),
        "edges_from_margin": int(k),
        "edges_disagree": int(len(ebad)),
        "valid_edge_poses_checked_median": float(np.median(egot[eref, 1])) if eref.any() else None,
        "edge_poses_checked_max": int(egot[:, 1].max()),
        "cpp_ns_per_is_collision": info["ns_per_query"],
        "cpp_ns_per_is_collision_batch1024": info["ns_per_query_batch1024"],
        "cpp_ns_per_edge": einfo["ns_per_query"],
        "python_ns_per_is_collision_call": py_ns,
        "python_us_per_motion_valid_call": py_edge_us,
        "wall_s": time.perf_counter() - t0,
    }
    res["agree"] = res["disagree"] == 0 and res["edges_disagree"] == 0 and same_inf
    for s in res["state_sets"]:
        log(f"agree: {s['states']:6d} states {s['set']}: {s['collisions']} collisions, {s['disagree']} disagree")
    log(f"agree: clearance |C++ - arslrm_rs| max {res['clearance_max_abs_diff_m']:.1e} m "
        f"({res['clearance_bit_identical']}/{res['clearance_compared']} bit-identical)")
    log(f"agree: {res['edges']} edges ({res['edges_from_margin']} from the margin): {res['edges_valid']} valid, "
        f"{res['edges_disagree']} disagree; a valid edge certified by {res['valid_edge_poses_checked_median']:.0f} poses "
        f"(median), an edge checked {res['edge_poses_checked_max']} at most")
    log(f"agree: C++ {res['cpp_ns_per_is_collision']:.0f} ns per is_collision (one pass; "
        f"{res['cpp_ns_per_is_collision_batch1024']:.0f} ns cycling 1024 prebuilt footprints), {res['cpp_ns_per_edge']:.0f} ns per edge; "
        f"through Python {res['python_ns_per_is_collision_call']:.0f} ns per is_collision call, "
        f"{res['python_us_per_motion_valid_call']:.1f} us per motion_valid call")
    if not res["agree"]:
        for i in bad[:10]:
            log(f"agree: DISAGREE state {states[i]}: arslrm_rs collision={bool(ref[i])}, C++ collision={bool(mine[i])}, "
                f"clearance {ref_c[i]!r} vs {got[i, 1]!r}")
        for i in ebad[:10]:
            log(f"agree: DISAGREE edge {edges[i, :3].tolist()} -> {edges[i, 3:].tolist()}: arslrm_rs {bool(eref[i])}, "
                f"C++ {bool(emine[i])}")
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "bridge.toml"))
    ap.add_argument("--binary", help="arslrm-ompl (default: build it with native/build)")
    ap.add_argument("--uniform", type=int, default=30_000)
    ap.add_argument("--near", type=int, default=3_000)
    ap.add_argument("--edges", type=int, default=20_000)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--out", help="write the counts as JSON")
    args = ap.parse_args()
    import arslrm_rs as a

    scn = a.Scenario.load(args.scenario)
    binary = Path(args.binary) if args.binary else native.build()
    res = run(scn, binary, args.uniform, args.near, args.edges, args.seed)
    if args.out:
        Path(args.out).write_text(json.dumps(res, indent=1) + "\n")
    if not res["agree"]:
        print("agree: FAILED: the native footprint check is not the project's", file=sys.stderr)
        sys.exit(1)
    print("agree: OK, every verdict agrees")


if __name__ == "__main__":
    main()
