#!/usr/bin/env python3
"""Section 6 under every choice the paper leaves open: the paper's three
planners on the bridge, seeds 1..N, for each variant of the defaults, each
plan flown with aerodynamics along its rest-to-rest edges (the paper's
reference) and its smooth trajectory.

    python3 scripts/section6.py                 # 50 seeds, writes docs/section6.md
    python3 scripts/section6.py --runs 10 --out /tmp/s6

Needs only Python 3.11 and the release binary (built with cargo when missing).
Each variant is scenarios/bridge.toml with a few values changed (written into
the output directory, checked by `arslrm check`), run by `arslrm campaign`;
the tables are made from its campaign.json. The criterion for the defaults is
stated in the output before any count.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import statistics as st
import subprocess
import sys
import time
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BRIDGE = REPO / "scenarios" / "bridge.toml"

#: (name, what it changes, {table: {key: value}}). The first is the defaults.
VARIANTS: list[tuple[str, str, dict[str, dict[str, object]]]] = [
    ("defaults", "rotor-power energy, 2000 iterations, shortcuts, z poles {0.8, 1.0, 1.2}, "
     "arm travel priced", {}),
    ("mechanical work", "energy_model = mechanical_work, p_time = 5 J/s (the earlier model)",
     {"objective": {"energy_model": "mechanical_work", "p_time": 5.0}}),
    ("8000 iterations", "iterations = max_iterations = 8000",
     {"planner": {"iterations": 8000, "max_iterations": 8000}}),
    ("no shortcuts", "shortcut_attempts = 0", {"planner": {"shortcut_attempts": 0}}),
    ("z poles x0.5", "poles_z = {0.4, 0.5, 0.6}: a softer height loop, a deeper ceiling band",
     {"controller": {"poles_z": [0.4, 0.5, 0.6]}}),
    ("z poles x2", "poles_z = {1.6, 2.0, 2.4}: a stiffer height loop, a shallower ceiling band",
     {"controller": {"poles_z": [1.6, 2.0, 2.4]}}),
    ("energy-only arm", "arm_travel_weight = 0: the arm priced by its motor's energy alone",
     {"objective": {"arm_travel_weight": 0.0}}),
]

#: Fig. 10's three weightings, MP-ARM-ADA only.
WEIGHTS = [(10.0, 1.0), (1.0, 1.0), (1.0, 10.0)]

CRITERION = """The defaults were fixed by this criterion before the counts below were
looked at: **converged** (the median best cost at the budget within 2 % of
its value at 4x the budget: compare the "8000 iterations" rows), **physical**
(the cost prices what the vehicle spends: rotor power by momentum theory, the
arm's motor, and the arm's travel at the price of the time it takes; the
controller's poles those of a heavy multirotor with an arm, section 2.3 and
`control.rs`), and **every term active** (a tenfold change of either weight
changes the plans: the Fig. 10 table). Smoothing is on by default because a
plan that stops at every waypoint spends a third of its flight stopping; the
rest-to-rest rows are the paper's reference."""


def toml_value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return repr(v)


def variant_text(base: str, changes: dict[str, dict[str, object]]) -> str:
    """`base` with `changes` applied: a key of a table already in the file is
    replaced on its line or appended to that table when it is the last one; a
    table not in the file is appended. The result is parsed back and checked."""
    lines = base.splitlines()
    tables = [i for i, l in enumerate(lines) if l.strip().startswith("[") and not l.strip().startswith("[[")]
    for table, kv in changes.items():
        header = [i for i in tables if lines[i].split("#")[0].strip() == f"[{table}]"]
        if header:
            start = header[0]
            end = next((i for i in range(start + 1, len(lines)) if lines[i].strip().startswith("[")), len(lines))
            for k, v in kv.items():
                at = [i for i in range(start + 1, end) if lines[i].split("=")[0].strip() == k]
                line = f"{k} = {toml_value(v)}"
                if at:
                    lines[at[0]] = line
                else:
                    lines.insert(end, line)
                    end += 1
        else:
            lines.append(f"[{table}]")
            lines.extend(f"{k} = {toml_value(v)}" for k, v in kv.items())
    text = "\n".join(lines) + "\n"
    parsed = tomllib.loads(text)
    for table, kv in changes.items():
        for k, v in kv.items():
            assert parsed[table][k] == v, (table, k, parsed[table][k], v)
    return text


def binary() -> Path:
    exe = REPO / "target" / "release" / "arslrm"
    if not exe.exists():
        subprocess.run(["cargo", "build", "--release", "-p", "arslrm-cli"], cwd=REPO, check=True)
    return exe


def campaign(exe: Path, toml: Path, out: Path, runs: int, planners: str) -> dict:
    subprocess.run([str(exe), "check", str(toml)], check=True, capture_output=True)
    subprocess.run([str(exe), "campaign", str(toml), "--runs", str(runs), "--planners", planners,
                    "--quiet", "--out", str(out)], check=True)
    return json.loads((out / "campaign.json").read_text())


def med(xs: list[float]) -> float:
    return st.median(xs) if xs else math.nan


def fmt(x: float, d: int = 2) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{d}f}"


def rows_of(doc: dict, planner: str, trajectory: str) -> list[dict]:
    return [r for r in doc["runs"] if r["planner"] == planner and r["trajectory"] == trajectory]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=50, help="seeds per planner (1..N)")
    p.add_argument("--out", type=Path, default=REPO / "out" / "section6")
    p.add_argument("--md", type=Path, default=REPO / "docs" / "section6.md",
                   help="the markdown tables (default docs/section6.md)")
    args = p.parse_args(argv)
    exe = binary()
    base = BRIDGE.read_text()
    args.out.mkdir(parents=True, exist_ok=True)
    started = time.time()
    docs = {}
    for name, _, changes in VARIANTS:
        slug = name.replace(" ", "-").replace(".", "")
        toml = args.out / f"{slug}.toml"
        toml.write_text(variant_text(base, changes))
        print(f"== {name}", file=sys.stderr, flush=True)
        docs[name] = campaign(exe, toml, args.out / slug, args.runs, "mp-arm,da,ada")
    weights = {}
    for p1, p2 in WEIGHTS:
        slug = f"weights-{p1:g}-{p2:g}"
        toml = args.out / f"{slug}.toml"
        toml.write_text(variant_text(base, {"objective": {"p1": p1, "p2": p2}}))
        print(f"== p1 = {p1:g}, p2 = {p2:g}", file=sys.stderr, flush=True)
        weights[(p1, p2)] = campaign(exe, toml, args.out / slug, args.runs, "ada")

    out = [f"# Section 6 under every choice the paper leaves open",
           "",
           f"`python3 scripts/section6.py --runs {args.runs}` ({time.time() - started:.0f} s on "
           f"{os.cpu_count()} cores): the bridge, seeds 1-{args.runs}, each plan flown with "
           "aerodynamics along its rest-to-rest edges (`r2r`, the paper's reference) and its "
           "smooth trajectory (`smooth`). Medians over the solved runs; arm rad is the executed "
           "flight's rotation, arm / least the reference's over the least rotation to its goal "
           "pose (the short way round); the rotor gap is the closest a rotor came to the surface "
           "above it.",
           "", CRITERION, ""]
    out += ["| variant | planner | collision-free r2r / smooth | aero/dyn r2r / smooth | median cost r2r | "
            "median arm rad r2r / smooth | arm / least r2r / smooth | flight s r2r / smooth | "
            "rotor gap to soffit m r2r |",
            "|---|---|---|---|---|---|---|---|---|"]
    for name, what, _ in VARIANTS:
        d = docs[name]
        for planner in ("mp-arm", "mp-arm-da", "mp-arm-ada"):
            agg = {a["trajectory"]: a for a in d["aggregates"] if a["planner"] == planner}
            r, s = agg["rest_to_rest"], agg.get("smooth")
            m = lambda a, k: (a[k]["median"] if a and a.get(k) else math.nan)  # noqa: E731
            out.append(
                f"| {name} | {planner} | {r['collision_free']}/{r['solved']} / "
                f"{s['collision_free'] if s else '-'}/{s['solved'] if s else '-'} | "
                f"{r['aerodynamic_crashes']}/{r['dynamic_crashes']} / "
                f"{(str(s['aerodynamic_crashes']) + '/' + str(s['dynamic_crashes'])) if s else '-'} | "
                f"{fmt(m(r, 'cost'))} | {fmt(m(r, 'arm_angular_displacement'))} / "
                f"{fmt(m(s, 'arm_angular_displacement'))} | {fmt(m(r, 'arm_rotation_ratio'))} / "
                f"{fmt(m(s, 'arm_rotation_ratio'))} | "
                f"{fmt(m(r, 'duration_s'), 1)} / {fmt(m(s, 'duration_s'), 1)} | "
                f"{fmt(m(r, 'min_rotor_gap_above'), 3)} |")
    out += ["", "Variants: " + "; ".join(f"**{n}**: {w}" for n, w, _ in VARIANTS) + ".", ""]

    # The paper's qualitative claims, checked on these runs.
    out += ["## The paper's claims, run by run", ""]
    for name, _, _ in VARIANTS:
        d = docs[name]
        lines = []
        for planner in ("mp-arm", "mp-arm-da"):
            rr = rows_of(d, planner, "rest_to_rest")
            ada = rows_of(d, "mp-arm-ada", "rest_to_rest")
            gap = med([r["min_rotor_gap_above"] for r in rr if r["min_rotor_gap_above"] is not None])
            gap_ada = med([r["min_rotor_gap_above"] for r in ada if r["min_rotor_gap_above"] is not None])
            crashes = [r for r in rr if r["collided"]]
            aero = [r for r in crashes if r["crash"] == "aerodynamic"]
            deck = [r for r in crashes if r["crash_obstacle"] == "deck"]
            lines.append(f"{planner}: median closest rotor gap to the soffit {fmt(gap, 3)} m "
                         f"(MP-ARM-ADA {fmt(gap_ada, 3)} m); {len(crashes)} crashes, "
                         f"{len(aero)} aerodynamic, {len(deck)} into the deck")
        ada_r = [r for r in rows_of(d, "mp-arm-ada", "rest_to_rest") if r["solved"]]
        ada_s = [r for r in rows_of(d, "mp-arm-ada", "smooth") if r["solved"]]
        def own_way(r: dict) -> float:
            least = r["least_arm_rotation"]
            return 2 * math.pi - least if r["arm_long_way"] else least

        for label, rs in (("rest-to-rest", ada_r), ("smooth", ada_s)):
            q = [r["reference_arm_rotation"] / r["least_arm_rotation"] for r in rs if r["least_arm_rotation"]]
            own = [r["reference_arm_rotation"] / own_way(r) for r in rs if own_way(r) > 0]
            within = sum(1 for x in own if x <= 1.05)
            long_way = sum(1 for r in rs if r["arm_long_way"])
            lines.append(f"MP-ARM-ADA {label}: arm travel over the least rotation (the short way) "
                         f"median {fmt(med(q), 3)}, largest {fmt(max(q) if q else math.nan, 3)}; "
                         f"{long_way} turn the long way round; over the least rotation the way each "
                         f"turns, median {fmt(med(own), 3)}, within 5 % in {within}/{len(own)} runs")
        out.append(f"- **{name}**: " + "; ".join(lines) + ".")
    out.append("")

    # Fig. 10: three weightings of MP-ARM-ADA.
    out += ["## Fig. 10: the weights p1 (UAV energy) and p2 (arm energy and travel), MP-ARM-ADA", "",
            "| p1 | p2 | median UAV energy kJ | median arm energy J | median arm travel rad | "
            "median UAV path m | collision-free r2r / smooth |", "|---|---|---|---|---|---|---|"]
    for (p1, p2), d in weights.items():
        rr = [r for r in rows_of(d, "mp-arm-ada", "rest_to_rest") if r["solved"]]
        agg = {a["trajectory"]: a for a in d["aggregates"]}
        out.append(f"| {p1:g} | {p2:g} | {fmt(med([r['e_uav'] for r in rr]) / 1e3)} | "
                   f"{fmt(med([r['e_arm'] for r in rr]), 1)} | "
                   f"{fmt(med([r['reference_arm_rotation'] for r in rr]))} | "
                   f"{fmt(med([r['uav_path_length'] for r in rr]))} | "
                   f"{agg['rest_to_rest']['collision_free']}/{agg['rest_to_rest']['solved']} / "
                   f"{agg['smooth']['collision_free']}/{agg['smooth']['solved']} |")
    out += ["", "Energies are the plans' (rest-to-rest edges); the UAV path is the executed one.", ""]
    text = "\n".join(out) + "\n"
    args.md.parent.mkdir(parents=True, exist_ok=True)
    args.md.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
