#!/usr/bin/env python3
"""The integration error of executed flights: each plan of the bridge flown
at its own step and again at a step ``--refine`` times finer
(``Plan.replay(dt=...)``, the same reference and controller instants), the
largest UAV position and arm angle differences at the plan's steps, up to
1 s before a first violation (a flight pulled into the deck is unstable,
and any two integrations part there).

    .venv/bin/python scripts/integration_error.py --runs 50
"""

import argparse
import math
from pathlib import Path

import numpy as np

import arslrm_rs as ar

REPO = Path(__file__).resolve().parents[1]


def gaps(plan, refine):
    """(largest UAV position gap [m], largest arm gap [rad]) of one plan."""
    f = plan.replay()
    h = plan.replay(dt=plan.reference["dt"] / refine)
    fine = {c: h[c][::refine] for c in ("t", "q1", "q3", "q7")}
    n = min(len(f.t), len(fine["t"]))
    v = f.violation
    keep = f.t[:n] <= (v["t"] - 1.0 if v else math.inf)
    dp = np.hypot(fine["q1"][:n] - f.q1[:n], fine["q3"][:n] - f.q3[:n])[keep]
    da = np.abs(fine["q7"][:n] - f.q7[:n])[keep]
    return (dp.max(initial=0.0), da.max(initial=0.0))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=50, help="seeds 1..N per planner")
    ap.add_argument("--refine", type=int, default=10, help="steps of the fine flight per plan step")
    ap.add_argument("--planners", default="mp-arm,da,ada")
    args = ap.parse_args()
    scn = ar.Scenario.load(REPO / "scenarios" / "bridge.toml")
    print(f"bridge, seeds 1-{args.runs}, dt against dt/{args.refine}: largest gaps")
    for planner in args.planners.split(","):
        worst = np.zeros(2)
        for seed in range(1, args.runs + 1):
            plan = ar.plan(scn, planner=planner, seed=seed, threads=1)
            worst = np.maximum(worst, gaps(plan, args.refine))
        print(f"{planner:12s} UAV {worst[0]:.2e} m  arm {worst[1]:.2e} rad")


if __name__ == "__main__":
    main()
