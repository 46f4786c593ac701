"""A sweep on a Dask cluster: safety margin x ceiling-effect strength (k1 scale)
on the bridge, every planner over the same seeds, each plan flown with
aerodynamics (and in perturbed worlds with --perturb K).

    python python/examples/sweep_margin_k1.py                      # a LocalCluster here
    python python/examples/sweep_margin_k1.py --scheduler tcp://head:8786   # a real cluster

Every cell is one `arslrm_rs.campaign` on the same client: its runs are
mapped in batches over the workers, and the numbers do not depend on how many
workers there are. Prints one table (collision-free executions and median
cost per planner, trajectory — the rest-to-rest edges and the smooth
trajectory of the same plans — and cell) and writes it as CSV with --csv FILE.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import arslrm_rs as ar

BRIDGE = Path(__file__).resolve().parents[2] / "scenarios" / "bridge.toml"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default=str(BRIDGE))
    p.add_argument("--scheduler", help="address of a running Dask scheduler "
                   "(default: start a LocalCluster with one worker per core)")
    p.add_argument("--margins", type=float, nargs="+", default=[0.15, 0.2, 0.25],
                   help="safety margins [m]")
    p.add_argument("--k1-scales", type=float, nargs="+", default=[0.8, 1.0, 1.2],
                   help="factors on the ceiling-effect coefficient k1 (eq. 9)")
    p.add_argument("--planners", nargs="+", default=["mp-arm", "ada"])
    p.add_argument("--runs", type=int, default=5, help="seeds per planner and cell")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--perturb", type=int, default=0, help="perturbed flights per plan (risk)")
    p.add_argument("--iterations", type=int, help="planner iteration budget")
    p.add_argument("--csv", type=Path, help="also write the table here")
    args = p.parse_args(argv)

    import distributed

    base = ar.Scenario.load(args.scenario)
    k1 = float(base.aero["k1"])
    if args.scheduler:
        client = distributed.Client(args.scheduler)
    else:
        client = distributed.Client(distributed.LocalCluster(threads_per_worker=1,
                                                             dashboard_address=":0"))
    print(f"cluster: {client}  dashboard: {client.dashboard_link}", file=sys.stderr)
    rows = []
    try:
        for margin in args.margins:
            for scale in args.k1_scales:
                changes = {"safety_margin": margin, "aero.k1": k1 * scale}
                if args.iterations:
                    changes["planner.iterations"] = args.iterations
                scn = base.with_values(changes)
                c = ar.campaign(scn, runs=args.runs, planners=args.planners, seed=args.seed,
                                perturb=args.perturb, client=client)
                for a in c.aggregates:
                    rows.append({
                        "safety_margin": margin, "k1_scale": scale, "planner": a["planner"],
                        "trajectory": a["trajectory"],
                        "solved": a["solved"], "runs": a["runs"],
                        "collision_free": a["collision_free"],
                        "median_cost": a["cost"]["median"] if a["cost"] else None,
                        "mean_risk": a["mean_risk"],
                    })
                print(f"margin {margin} m, k1 x {scale}: done", file=sys.stderr)
    finally:
        client.close()
        if not args.scheduler and client.cluster is not None:
            client.cluster.close()

    head = (f"{'margin m':>8} {'k1 x':>5} {'planner':<11} {'trajectory':<12} {'solved':>7} "
            f"{'coll-free':>9} {'median cost':>12} {'risk':>6}")
    print(head)
    for r in rows:
        cost = "-" if r["median_cost"] is None else f"{r['median_cost']:.1f}"
        risk = "-" if r["mean_risk"] is None else f"{100 * r['mean_risk']:.1f}%"
        print(f"{r['safety_margin']:>8} {r['k1_scale']:>5} {r['planner']:<11} {r['trajectory']:<12} "
              f"{r['solved']:>3}/{r['runs']:<3} {r['collision_free']:>4}/{r['solved']:<4} "
              f"{cost:>12} {risk:>6}")
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
