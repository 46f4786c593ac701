#!/usr/bin/env python3
"""The integration error of executed flights: each plan of the bridge flown
at its own step and scheme and again at a step ``--refine`` times finer by
RK4 (``Plan.replay(dt=..., scheme="rk4")``, the same reference and
controller instants), the largest UAV position and arm angle differences at
the plan's steps, up to 1 s before a first violation (a flight pulled into
the deck is unstable, and any two integrations part there).

    .venv/bin/python scripts/integration_error.py --runs 50
    .venv/bin/python scripts/integration_error.py --runs 50 --scheme rk4

By default the plans are made and flown at the scenario's sim.dt (5 ms) by
its sim.scheme (rk3) and again at dt/50 = 0.1 ms, each plan both as its
smooth trajectory and as its rest-to-rest edges (the two rows of each
campaign run).
"""

import argparse
import math
from pathlib import Path

import numpy as np

import arslrm_rs as ar

REPO = Path(__file__).resolve().parents[1]


def flights(plan, refine, scheme="rk4"):
    """The plan's flight at its own step and scheme, and by `scheme` (None:
    the plan's) at a step `refine` times finer."""
    return plan.replay(), plan.replay(dt=plan.reference["dt"] / refine, scheme=scheme)


def gaps(plan, refine, flown=None, scheme="rk4"):
    """(largest UAV position gap [m], largest arm gap [rad]) of one plan, at
    the plan's steps (a collided flight's last row, at its violation inside
    a step, is left out), up to 1 s before the first violation."""
    f, h = flown or flights(plan, refine, scheme)
    fine = {c: h[c][::refine] for c in ("t", "q1", "q3", "q7")}
    n = min(len(f.t) - (f.violation is not None), len(fine["t"]))
    v = f.violation
    keep = f.t[:n] <= (v["t"] - 1.0 if v else math.inf)
    dp = np.hypot(fine["q1"][:n] - f.q1[:n], fine["q3"][:n] - f.q3[:n])[keep]
    da = np.abs(fine["q7"][:n] - f.q7[:n])[keep]
    return (dp.max(initial=0.0), da.max(initial=0.0))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=50, help="seeds 1..N per planner")
    ap.add_argument("--refine", type=int, default=50, help="steps of the fine flight per plan step")
    ap.add_argument("--planners", default="mp-arm,da,ada")
    ap.add_argument("--trajectories", default="smooth,rest_to_rest")
    ap.add_argument("--scheme", default=None, help="sim.scheme of the plans (default: the scenario's)")
    args = ap.parse_args()
    base = ar.Scenario.load(REPO / "scenarios" / "bridge.toml")
    if args.scheme:
        base = base.with_values({"sim.scheme": args.scheme})
    dt, scheme = base.sim["dt"], base.sim["scheme"]
    print(
        f"bridge, seeds 1-{args.runs}, {scheme} at dt = {dt} s against rk4 at dt/{args.refine}:"
        " largest gaps"
    )
    for trajectory in args.trajectories.split(","):
        scn = base.with_values({"planner.smooth": trajectory == "smooth"})
        for planner in args.planners.split(","):
            worst, flips, crashes, dt_v = np.zeros(2), 0, 0, 0.0
            for seed in range(1, args.runs + 1):
                plan = ar.plan(scn, planner=planner, seed=seed, threads=1)
                f, h = flown = flights(plan, args.refine)
                worst = np.maximum(worst, gaps(plan, args.refine, flown))
                flips += f.collided != h.collided
                if f.violation and h.violation:
                    crashes += 1
                    dt_v = max(dt_v, abs(f.violation["t"] - h.violation["t"]))
            print(
                f"{planner:8s} {trajectory:13s} UAV {worst[0]:.2e} m  arm {worst[1]:.2e} rad"
                f"  verdicts differing {flips}/{args.runs}"
                f"  violation times of {crashes} crashes within {dt_v:.1e} s"
            )


if __name__ == "__main__":
    main()
