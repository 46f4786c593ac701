#!/usr/bin/env python3
"""arslrm beside its peers: OMPL (RRT*, Informed RRT*) and MuJoCo / NumPy / SciPy.

One command (``benches/peers/run``, which makes the venv and calls this file)
prints one table and writes every number as JSON. See ``README.md`` here.

Planning: MP-ARM (``arslrm_rs.plan(..., planner="mp-arm")``) against OMPL's
RRTstar and InformedRRTstar on the scenario's problem, with OMPL's state
validity checker calling the project's own footprint check
(``Scenario.is_collision((x, z, 0, q7))``: pitch 0, what MP-ARM's geometric
validator and state check use), its motion checks MP-ARM's own
(``Scenario.motion_valid``) and its goal region made of ``arslrm_rs.end_effector``.

Natively (``native/``): the same two OMPL planners in C++ (Debian's OMPL), with a C++ port
of the footprint check and of MP-ARM's certified edge check (``native/scene.hpp``), checked
state by state against ``arslrm_rs`` (``native/agree.py``) before any native timing.

Simulation: ``arslrm_rs.fly`` (closed loop, with and without aerodynamics)
per step, against MuJoCo (RK4, the same dt) on an MJCF of the same planar
4-DoF model, a NumPy RK4 of eq. 3-5 and ``scipy.integrate.solve_ivp``; the
MJCF's accelerations are first checked against ``arslrm_rs.Model``.
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from importlib import metadata
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_SCENARIO = ROOT / "scenarios" / "bridge.toml"

# ----------------------------------------------------------------------------
# The project's cost model and metric, re-implemented (crates/arslrm/src/cost.rs,
# plan/rrt_star/index.rs); checked against MP-ARM's own reported cost at run time.

QUAD = 32
MIN_EDGE_S = 0.5
MIN_JERK_PEAK = 1.875


def wrap(a: float) -> float:
    """(-pi, pi], as arslrm_rs.wrap_angle."""
    a = math.fmod(a + math.pi, 2.0 * math.pi)
    if a <= 0.0:
        a += 2.0 * math.pi
    return a - math.pi


def min_jerk(s: float):
    s2 = s * s
    return (
        s2 * s * (10.0 - 15.0 * s + 6.0 * s2),
        30.0 * s2 * (1.0 - 2.0 * s + s2),
        60.0 * s * (1.0 - 3.0 * s + 2.0 * s2),
    )


class CostModel:
    """`CF = p1 E_uav + p2 (E_arm + c_θ |Δq7|) + p_time T` of cost.rs, both energy
    models (`c_θ` the arm's travel price: `arm_travel_weight (P_hover + p_time) / w_max`)."""

    def __init__(self, scn):
        v = scn.vehicle
        c, o, d = scn.planner, scn.objective, v.drivetrain
        self.p1, self.p2, self.p_time = o["p1"], o["p2"], o["p_time"]
        self.v_max, self.w_max = c["v_max"], c["w_max"]
        self.m = v.total_mass()
        self.g = v.g
        self.k1 = v.l_b * v.xi1()
        self.j77 = v.i_b + v.l_b * v.l_b * v.xi2()
        self.dt = scn.sim["dt"]
        self.ctrl_every = max(1, round(1.0 / (scn.controller["rate_hz"] * self.dt)))
        self.rotor = o["energy_model"] == "rotor_power"
        self.two_rho_a = 2.0 * d["rho"] * d["rotor_disks"] * math.pi * v.r * v.r
        self.inv_eff = 1.0 / (d["figure_of_merit"] * d["motor_efficiency"])
        self.inv_eta_arm = 1.0 / d["arm_efficiency"]
        self.copper = d["arm_copper_loss"]
        self.table = [min_jerk((i + 0.5) / QUAD) for i in range(QUAD)]
        hover = self.rotor_power(self.m * self.g, 0.0) if self.rotor else 0.0
        self.travel_cost = o["arm_travel_weight"] * (hover + self.p_time) / self.w_max

    def steps(self, d) -> int:
        t = max(
            MIN_JERK_PEAK * math.hypot(d[0], d[1]) / self.v_max,
            MIN_JERK_PEAK * abs(d[2]) / self.w_max,
            MIN_EDGE_S,
        )
        period = self.ctrl_every * self.dt
        return max(1, math.ceil(t / period - 1e-9)) * self.ctrl_every

    def rotor_power(self, f, vc):
        vh2 = f / self.two_rho_a
        if vc > 0.0:
            h = 0.5 * vc
            p = f * (h + math.sqrt(h * h + vh2))
        else:
            p = f * math.sqrt(vh2)
        return p * self.inv_eff

    def edge(self, a, b) -> float:
        """Price of the edge a -> b, configurations (x, z, q7), the arm the short way."""
        d = (b[0] - a[0], b[1] - a[1], wrap(b[2] - a[2]))
        n = self.steps(d)
        tt = n * self.dt
        e_uav = e_arm = 0.0
        m, g, k1, j77 = self.m, self.g, self.k1, self.j77
        for sig, ds, dds in self.table:
            dsig, ddsig = ds / tt, dds / (tt * tt)
            vx, vz = d[0] * dsig, d[1] * dsig
            ax, az = d[0] * ddsig, d[1] * ddsig
            th = a[2] + d[2] * sig
            w = d[2] * dsig
            t7 = j77 * d[2] * ddsig - k1 * g * math.cos(th)
            if self.rotor:
                nx, nz = ax, az + g
                an = math.hypot(nx, nz)
                f = m * an
                vc = (vx * nx + vz * nz) / an if an > 0.0 else 0.0
                e_uav += self.rotor_power(f, vc)
                e_arm += abs(t7 * w) * self.inv_eta_arm + self.copper * t7 * t7
            else:
                e_uav += max(m * (ax * vx + (az + g) * vz), 0.0)
                e_arm += max(t7 * w, 0.0)
        h = tt / QUAD
        return (self.p1 * e_uav * h + self.p2 * (e_arm * h + self.travel_cost * abs(d[2]))
                + self.p_time * tt)

    def path(self, qs) -> float:
        return sum(self.edge(qs[i], qs[i + 1]) for i in range(len(qs) - 1))


def weighted_length(qs, w: float) -> float:
    """Path length in the planner's NEAREST metric sqrt(dx^2 + dz^2 + (w dq7)^2), q7 wrapped."""
    tot = 0.0
    for a, b in zip(qs, qs[1:]):
        tot += math.sqrt((b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2 + (w * wrap(b[2] - a[2])) ** 2)
    return tot


# ----------------------------------------------------------------------------
# Planning


def parse_budget(b: str):
    b = b.strip()
    if b.endswith("s"):
        return ("time", float(b[:-1]))
    return ("iterations", int(b.replace("_", "")))


def budget_label(kind, val):
    return f"{val:g} s" if kind == "time" else f"{val} it"


def mp_arm_label(threads: int) -> str:
    return "mp-arm" if threads == 1 else f"mp-arm ({threads} threads)"


def run_mp_arm(scn, seed, kind, val, threads, cost_model, w):
    import arslrm_rs as a

    kw = dict(iterations=val) if kind == "iterations" else dict(iterations=10_000_000, time_limit=val)
    t0 = time.perf_counter()
    p = a.plan(scn, planner="mp-arm", seed=seed, execute=False, threads=threads, **kw)
    wall = time.perf_counter() - t0
    pl = p.planning
    hist = pl["cost_history"]
    wps = [tuple(q) for q in pl["waypoints"]]
    r = {
        "planner": mp_arm_label(threads),
        "threads": threads,
        "seed": seed,
        "budget": [kind, val],
        "solved": bool(pl["solved"]),
        "iterations": pl["iterations"],
        "time_s": pl["time_s"],
        "call_wall_s": wall,
        "first_solution_s": hist[0]["time_s"] if hist else None,
        "first_solution_iteration": hist[0]["iteration"] if hist else None,
        "nodes": pl["nodes"],
        "validations": pl["validations"],
        "cost": pl["cost"],
        "cost_tree": pl["cost_tree"],
        "shortcuts": pl["shortcuts"],
    }
    if r["solved"]:
        r["weighted_length"] = weighted_length(wps, w)
        r["cost_repriced"] = cost_model.path(wps)
        r["waypoints"] = [list(q) for q in wps]
    return r


def ompl_worker(spec: dict) -> dict:
    """One OMPL run in a fresh process (RNG.setSeed works only before the first RNG)."""
    from ompl import util as ou

    ou.RNG.setSeed(int(spec["seed"]))
    ou.setLogLevel(ou.LOG_WARN)
    from ompl import base as ob, geometric as og

    sys.path[:0] = spec.get("sys_path", [])
    import arslrm_rs as a

    scn = a.Scenario.load(spec["scenario"])
    par = scn.vehicle
    lim = scn.limits
    goal = scn.goal
    cfg = scn.planner
    cost_model = CostModel(scn)
    l_b = par.l_b
    gx, gz = goal["point"]
    tol = goal["tolerance"]

    space = ob.SE2StateSpace()
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, lim["x"][0])
    bounds.setHigh(0, lim["x"][1])
    bounds.setLow(1, lim["z"][0])
    bounds.setHigh(1, lim["z"][1])
    space.setBounds(bounds)
    # SE2 distance = |dxz| + w |dq7| (OMPL sums the weighted subspace distances); w = the project's
    # arm_metric_weight (0.5, also OMPL's default), whose NEAREST metric is sqrt(dxz^2 + (w dq7)^2).
    space.setSubspaceWeight(1, cfg["arm_metric_weight"])
    # OMPL's own discrete motion validator ("ompl"): a compound space takes the max over its
    # subspaces of ceil(d_i / (fraction * extent_i)); this fraction makes a pure translation's
    # checks the project's (resolution metres apart) and over-resolves the arm 3.6x.
    r2_extent = math.hypot(lim["x"][1] - lim["x"][0], lim["z"][1] - lim["z"][0])
    space.setLongestValidSegmentFraction(cfg["resolution"] / r2_extent)
    si = ob.SpaceInformation(space)

    tm = {"validity_s": 0.0, "validity_n": 0, "motion_n": 0, "goal_s": 0.0, "goal_n": 0, "ptc_s": 0.0, "objective_s": 0.0, "objective_n": 0}
    pc = time.perf_counter
    is_collision = scn.is_collision

    def valid(st):
        t = pc()
        ok = not is_collision((st.getX(), st.getY(), 0.0, st.getYaw()))
        tm["validity_s"] += pc() - t
        tm["validity_n"] += 1
        return ok

    si.setStateValidityChecker(valid)
    res_m = cfg["resolution"]

    motion_valid = scn.motion_valid

    class EdgeRsMotionValidator(ob.MotionValidator):
        """edge.rs `Geometric::check_edge`, in one call (`Scenario.motion_valid`): every
        configuration of the edge (the arm the short way, pitch 0) certified clear by the
        clearance budgets of the poses it checks -- MP-ARM's own edge check, so the problems
        are identical."""

        def checkMotion(self, s1, s2):
            t = pc()
            ok = motion_valid((s1.getX(), s1.getY(), s1.getYaw()), (s2.getX(), s2.getY(), s2.getYaw()))
            tm["validity_s"] += pc() - t
            tm["motion_n"] += 1
            return ok

    if spec.get("motion_check", "edge-rs") == "edge-rs":
        mv = EdgeRsMotionValidator(si)
        si.setMotionValidator(mv)
    si.setup()
    # OMPL's discrete motion check's state count against a grid of `ceil(travel / resolution)`
    # on random pairs (what `--motion-check ompl` samples; edge.rs certifies the whole edge).
    chk_rng = np.random.default_rng(12345)
    seg_diff = 0
    s1, s2 = space.allocState(), space.allocState()
    for _ in range(200):
        p1 = chk_rng.uniform([lim["x"][0], lim["z"][0], -math.pi], [lim["x"][1], lim["z"][1], math.pi])
        p2 = p1 + chk_rng.uniform([-1.5, -1.5, -1.0], [1.5, 1.5, 1.0])
        for st, q in ((s1, p1), (s2, p2)):
            st.setX(float(q[0]))
            st.setY(float(q[1]))
            st.setYaw(wrap(float(q[2])))
        travel = math.hypot(p2[0] - p1[0], p2[1] - p1[1]) + abs(wrap(p2[2] - p1[2])) * l_b
        n_project = max(1, math.ceil(travel / cfg["resolution"]))
        seg_diff = max(seg_diff, abs(space.validSegmentCount(s1, s2) - n_project))
    rng = ou.RNG()
    end_effector = a.end_effector
    foci = int(spec.get("foci", 36)) if spec["planner"] == "InformedRRTstar" else 0

    class EndEffectorGoal(ob.GoalSampleableRegion):
        """The scenario's [goal]: end effector within `tolerance` of `point`; samples as MP-ARM's goal bias does."""

        def __init__(self, si):
            super().__init__(si)
            self.setThreshold(tol)
            self.k = 0

        def distanceGoal(self, st):
            t = pc()
            ex, ez = end_effector((st.getX(), st.getY(), 0.0, st.getYaw()), par)
            d = math.hypot(ex - gx, ez - gz)
            tm["goal_s"] += pc() - t
            tm["goal_n"] += 1
            return d

        def sampleGoal(self, st):
            if foci:
                # InformedRRTstar: a finite set of goal poses (the end effector on the point, the
                # arm at `foci` evenly spaced angles), cycled; its informed sampler takes them as
                # the foci of its prolate hyperspheroids (it asks for maxSampleCount() of them).
                th = -math.pi + 2.0 * math.pi * (self.k % foci + 0.5) / foci
                self.k += 1
                rad = phi = 0.0
            else:
                # index.rs `sample`: the arm angle uniform, the end effector within tolerance / 2.
                th = rng.uniformReal(-math.pi, math.pi)
                rad = 0.5 * tol * math.sqrt(rng.uniform01())
                phi = rng.uniformReal(-math.pi, math.pi)
            st.setX(gx + rad * math.cos(phi) - l_b * math.cos(th))
            st.setY(gz + rad * math.sin(phi) + l_b * math.sin(th))
            st.setYaw(wrap(th))

        def maxSampleCount(self):
            return foci if foci else 1 << 30

    class EnergyObjective(ob.OptimizationObjective):
        """The project's cost (cost.rs) per edge, re-implemented in Python."""

        def __init__(self, si):
            super().__init__(si)

        def stateCost(self, st):
            return ob.Cost(0.0)

        def isSymmetric(self):
            # Climbing costs more than descending: RRTstar must price a rewire in its own direction.
            return False

        def motionCost(self, s1, s2):
            t = pc()
            c = cost_model.edge((s1.getX(), s1.getY(), s1.getYaw()), (s2.getX(), s2.getY(), s2.getYaw()))
            tm["objective_s"] += pc() - t
            tm["objective_n"] += 1
            return ob.Cost(c)

    pdef = ob.ProblemDefinition(si)
    start = space.allocState()
    sx, sz, s7 = scn.start
    start.setX(sx)
    start.setY(sz)
    start.setYaw(wrap(s7))
    pdef.addStartState(start)
    g = EndEffectorGoal(si)
    pdef.setGoal(g)
    name = spec["planner"]
    if name == "RRTstar-energy":
        obj = EnergyObjective(si)
    else:
        obj = ob.PathLengthOptimizationObjective(si)
    pdef.setOptimizationObjective(obj)
    planner = og.InformedRRTstar(si) if name == "InformedRRTstar" else og.RRTstar(si)
    planner.setProblemDefinition(pdef)
    planner.setRange(cfg["step_xz"])
    planner.setGoalBias(cfg["goal_bias"])
    # k = k_rrt ln n as MP-ARM (OMPL: k = rewireFactor * e (1 + 1/d) ln n, d = 3).
    planner.setKNearest(True)
    planner.setRewireFactor(cfg["k_rrt"] / (math.e * (1.0 + 1.0 / 3.0)))
    planner.setup()

    kind, val = spec["budget"]
    first = []
    t0 = pc()

    def ptc():
        t = pc()
        it = planner.numIterations()
        if not first and math.isfinite(planner.bestCost().value()):
            first.append((t - t0, it))
        stop = (t - t0 >= val) if kind == "time" else (it >= val)
        tm["ptc_s"] += pc() - t
        return stop

    t0 = pc()
    status = planner.solve(ob.PlannerTerminationCondition(ptc))
    solve_s = pc() - t0
    solved = bool(pdef.hasExactSolution())
    r = {
        "planner": name,
        "seed": spec["seed"],
        "budget": [kind, val],
        "solved": solved,
        "status": status.asString(),
        "iterations": planner.numIterations(),
        "time_s": solve_s,
        "first_solution_s": first[0][0] if first else None,
        "first_solution_iteration": first[0][1] if first else None,
        "callbacks": tm,
        "segment_count_max_diff_vs_edge_rs": seg_diff if spec.get("motion_check", "edge-rs") == "ompl" else 0,
        "motion_check": spec.get("motion_check", "edge-rs"),
        "python_share": (tm["validity_s"] + tm["goal_s"] + tm["ptc_s"] + tm["objective_s"]) / solve_s,
    }
    r["iterations_per_s_without_callbacks"] = r["iterations"] / max(solve_s * (1.0 - r["python_share"]), 1e-12)
    if solved:
        path = pdef.getSolutionPath()
        qs = [(s.getX(), s.getY(), s.getYaw()) for s in path.getStates()]
        r["ompl_cost"] = planner.bestCost().value()
        r["weighted_length"] = weighted_length(qs, cfg["arm_metric_weight"])
        r["cost_repriced"] = cost_model.path(qs)
        r["waypoints"] = [list(q) for q in qs]
        # Every state of the solution again, by the project's check (problems identical by construction).
        r["path_states_valid"] = all(not scn.is_collision((q[0], q[1], 0.0, q[2])) for q in qs)
    return r


def run_ompl(spec, python, timeout):
    env = dict(os.environ)
    out = subprocess.run(
        [python, str(Path(__file__).resolve()), "--ompl-worker", json.dumps(spec)],
        capture_output=True,
        text=True,
        env=env,
        timeout=timeout,
    )
    for line in out.stdout.splitlines():
        if line.startswith("{"):
            return json.loads(line)
    raise RuntimeError(f"OMPL worker failed for {spec}:\n{out.stderr[-3000:]}")


def run_native(native, binary, problem, scn, planner, seed, kind, val, foci, motion_check, cost_model, w, timeout):
    """One native OMPL run (its own process); the path priced and re-checked here as the Python runs'."""
    r = native.run_plan(binary, problem, planner, seed, kind, val, foci=foci, motion_check=motion_check, timeout=timeout)
    r["planner_id"] = planner
    if r["solved"]:
        qs = [tuple(q) for q in r["waypoints"]]
        r["weighted_length"] = weighted_length(qs, w)
        r["cost_repriced"] = cost_model.path(qs)
        # The path again by the project's own checks, through arslrm_rs.
        r["path_states_valid"] = all(not scn.is_collision((q[0], q[1], 0.0, q[2])) for q in qs)
        r["path_edges_valid"] = all(scn.motion_valid(a, b) for a, b in zip(qs, qs[1:]))
    return r


def compare_native_python(runs):
    """Per native planner: does it search the same tree as OMPL's Python run with the same seed?
    (The same RNG stream, the same verdicts: then the first solution comes at the same iteration,
    and after the same number of iterations the path costs the same.)"""
    out = {}
    py = {(r["planner"], r["seed"], tuple(r["budget"])): r for r in runs if "planner_id" not in r}
    for r in runs:
        if "planner_id" not in r:
            continue
        base = r["planner"].replace(" (C++)", "")
        o = out.setdefault(r["planner"], {"python_planner": base, "runs_matched": 0, "same_first_iteration": 0,
                                          "iteration_budget_runs": 0, "same_cost": 0, "same_checks": 0})
        p = py.get((base, r["seed"], tuple(r["budget"])))
        if p is None or p.get("motion_check") != r.get("motion_check"):
            continue
        o["runs_matched"] += 1
        o["same_first_iteration"] += int(p.get("first_solution_iteration") == r.get("first_solution_iteration"))
        if r["budget"][0] == "iterations":
            o["iteration_budget_runs"] += 1
            o["same_cost"] += int(p.get("ompl_cost") == r.get("ompl_cost"))
            # The checks made: motion checks (edge-rs), or state checks (OMPL's discrete validator).
            if r.get("motion_check") == "ompl":
                same = p.get("callbacks", {}).get("validity_n") == r.get("counts", {}).get("state_validity")
            else:
                same = p.get("callbacks", {}).get("motion_n") == r.get("counts", {}).get("motion")
            o["same_checks"] += int(same)
    return out


def median(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def summarise_planning(runs):
    rows = []
    keys = []
    for r in runs:
        k = (r["planner"], tuple(r["budget"]))
        if k not in keys:
            keys.append(k)
    for planner, budget in keys:
        rs = [r for r in runs if r["planner"] == planner and tuple(r["budget"]) == budget]
        ok = [r for r in rs if r["solved"]]
        row = {
            "planner": planner,
            "budget": list(budget),
            "runs": len(rs),
            "solved": len(ok),
            "median_first_solution_s": median([r["first_solution_s"] for r in ok]),
            "median_first_solution_iteration": median([r["first_solution_iteration"] for r in ok]),
            "median_iterations": median([r["iterations"] for r in rs]),
            "median_time_s": median([r["time_s"] for r in rs]),
            "median_iterations_per_s": median([r["iterations"] / r["time_s"] for r in rs if r["time_s"] > 0]),
            "median_weighted_length": median([r.get("weighted_length") for r in ok]),
            "median_energy_cost_j": median([r.get("cost_repriced") for r in ok]),
        }
        if planner.startswith("mp-arm"):
            row["threads"] = rs[0]["threads"]
            row["median_cost_tree_j"] = median([r["cost_tree"] for r in ok])
            row["max_cost_reprice_rel_error"] = max(
                [abs(r["cost_repriced"] - r["cost"]) / r["cost"] for r in ok], default=None
            )
        elif "planner_id" in rs[0]:
            # Native OMPL: no Python in the loop; the path re-checked by arslrm_rs afterwards.
            row["native"] = True
            row["median_motion_checks"] = median([r.get("counts", {}).get("motion") for r in rs])
            row["median_certifier_poses"] = median([r.get("counts", {}).get("certifier_poses") for r in rs])
            row["all_path_states_valid"] = all(r.get("path_states_valid", True) for r in ok)
            row["all_path_edges_valid"] = all(r.get("path_edges_valid", True) for r in ok)
        else:
            row["median_python_share"] = median([r["python_share"] for r in rs])
            row["median_iterations_per_s_without_callbacks"] = median(
                [r.get("iterations_per_s_without_callbacks") for r in rs]
            )
            row["max_segment_count_diff_vs_edge_rs"] = max(r.get("segment_count_max_diff_vs_edge_rs", 0) for r in rs)
            row["all_path_states_valid"] = all(r.get("path_states_valid", True) for r in ok)
        rows.append(row)
    return rows


# ----------------------------------------------------------------------------
# Simulation


def mjcf(par) -> str:
    """The planar 4-DoF model of eq. 3-5: slide x, slide z, hinge pitch (q5), hinge arm (q7).

    The UAV body (m_a, I_a about y) sits at the pitch hinge; the arm turns about the same
    point; its rod (m_b, centre at lambda_b l_b, I_b about its centre) and the end effector
    (point mass m_e at l_b) are one rigid body. z is up; a hinge about +y by phi maps the
    body x axis to (cos phi, -sin phi) in (x, z), so the end effector is at
    (x + l_b cos(q5 + q7), z - l_b sin(q5 + q7)) and the lift (body z) is (sin q5, cos q5), as in the core.
    """
    mb, me, lam, l, ib = par.m_b, par.m_e, par.lambda_b, par.l_b, par.i_b
    marm = mb + me
    c = (mb * lam * l + me * l) / marm
    j_joint = ib + mb * (lam * l) ** 2 + me * l * l
    i_c = j_joint - marm * c * c
    ia = par.i_a
    return f"""<mujoco model="arslrm-planar">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.001" integrator="RK4" gravity="0 0 {-par.g!r}">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <body name="uav">
      <joint name="q1" type="slide" axis="1 0 0"/>
      <joint name="q3" type="slide" axis="0 0 1"/>
      <joint name="q5" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 0" mass="{par.m_a!r}" diaginertia="{ia!r} {ia!r} {ia!r}"/>
      <site name="rotors" pos="0 0 0"/>
      <body name="arm">
        <joint name="q7" type="hinge" axis="0 1 0"/>
        <inertial pos="{c!r} 0 0" mass="{marm!r}" diaginertia="{i_c!r} {i_c!r} {i_c!r}"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <general name="F3" site="rotors" gear="0 0 1 0 0 0"/>
    <motor name="T2" joint="q5"/>
    <motor name="T7" joint="q7"/>
  </actuator>
</mujoco>
"""


def np_accel(p, q, u, f3, t2, t7):
    """Eq. 3-5 closed form (dynamics.rs `accelerations`), NumPy scalars."""
    m, k1, j77, ia, g = p
    s5, c5 = np.sin(q[2]), np.cos(q[2])
    s57, c57 = np.sin(q[2] + q[3]), np.cos(q[2] + q[3])
    w = u[2] + u[3]
    w2 = w * w
    ks, kc = k1 * s57, k1 * c57
    b1 = f3 * s5 + kc * w2
    b2 = f3 * c5 - m * g - ks * w2
    b4 = t7 + kc * g
    u5d = (t2 - t7) / ia
    wd = (b4 + (ks * b1 + kc * b2) / m) / (j77 - k1 * k1 / m)
    return np.array([(b1 + ks * wd) / m, (b2 + kc * wd) / m, u5d, wd - u5d])


def check_mujoco(par, model_rs, n=200, seed=0):
    import mujoco

    mm = mujoco.MjModel.from_xml_string(mjcf(par))
    d = mujoco.MjData(mm)
    rng = np.random.default_rng(seed)
    worst = 0.0
    worst_m = 0.0
    for _ in range(n):
        q = rng.uniform([-5, 0, -0.6, -math.pi], [5, 10, 0.6, math.pi])
        u = rng.uniform(-2, 2, 4)
        f3, t2, t7 = rng.uniform(30, 80), rng.uniform(-3, 3), rng.uniform(-4, 4)
        d.qpos[:] = q
        d.qvel[:] = u
        d.ctrl[:] = (f3, t2, t7)
        mujoco.mj_forward(mm, d)
        ref = np.asarray(model_rs.accelerations(q, u, f3, t2, t7))
        worst = max(worst, float(np.max(np.abs(d.qacc - ref)) / max(np.max(np.abs(ref)), 1e-12)))
        M = np.zeros((4, 4))
        try:
            mujoco.mj_fullM(mm, d, M)  # MuJoCo >= 3.5: (m, d, dst)
        except TypeError:
            mujoco.mj_fullM(mm, M, d.qM)
        A = np.asarray(model_rs.mass_matrix(q))
        worst_m = max(worst_m, float(np.max(np.abs(M - A)) / np.max(np.abs(A))))
    return {"states": n, "max_rel_error_qacc": worst, "max_rel_error_mass_matrix": worst_m}


def best_of(fn, reps):
    ts = []
    out = None
    for _ in range(reps):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return min(ts), statistics.median(ts), out


def run_simulation(scn, reps, quick):
    import arslrm_rs as a
    import mujoco
    from scipy.integrate import solve_ivp

    par = scn.vehicle
    model = a.Model(par)
    dt = scn.sim["dt"]
    res = {"dt": dt}
    chk = check_mujoco(par, model)
    res["mujoco_check"] = chk
    rows = []

    # A flight above the deck, clear of everything and within the limits (25.4 s with the 3 s hover).
    wps = [(1.5, 10.0, 0.0), (4.5, 10.5, -0.8), (7.0, 10.3, -0.3), (3.0, 10.0, 0.0)]
    if quick:
        wps = wps[:2]
    a.fly(scn, wps, aero=True)  # warm-up: the scenario's world and tau-map are built on first use
    for aero in (False, True):
        tmin, tmed, f = best_of(lambda: a.fly(scn, wps, aero=aero), reps)
        steps = round(f.duration / dt)
        if f.outcome != "completed" or f.collided:
            raise RuntimeError(f"the benchmark flight did not complete cleanly ({f.verdict}): pick other waypoints")
        rows.append({
            "engine": f"arslrm fly, closed loop, {'aero (tau-map)' if aero else 'no aero'}",
            "what": "controller + " + ("aero block + tau lookups + " if aero else "") + "RK4 plant + trace, from Python",
            "steps": steps, "sim_s": f.duration, "wall_s": tmin, "wall_median_s": tmed,
            "steps_per_s": steps / tmin, "sim_s_per_wall_s": f.duration / tmin,
            "collided": bool(f.collided),
        })
    n = rows[0]["steps"]
    q0 = np.array([1.5, 10.0, 0.0, 0.3])
    u0 = np.array([0.2, -0.1, 0.05, 0.3])
    f3, t2, t7 = model.hover_inputs(q0[2] + q0[3])

    def rs_loop():
        q, u = q0, u0
        step = model.step
        for _ in range(n):
            q, u = step(q, u, f3, t2, t7, dt)
        return np.concatenate([q, u])

    def mj_model():
        mm = mujoco.MjModel.from_xml_string(mjcf(par))
        mm.opt.timestep = dt
        return mm

    mm = mj_model()

    def mj_loop():
        d = mujoco.MjData(mm)
        d.qpos[:] = q0
        d.qvel[:] = u0
        d.ctrl[:] = (f3, t2, t7)
        st = mujoco.mj_step
        for _ in range(n):
            st(mm, d)
        return np.concatenate([d.qpos, d.qvel])

    have_rollout = False
    try:
        from mujoco import rollout as mj_rollout

        have_rollout = True
    except ImportError:
        mj_rollout = None

    def mj_roll():
        d = mujoco.MjData(mm)
        d.qpos[:] = q0
        d.qvel[:] = u0
        mujoco.mj_forward(mm, d)
        nstate = mujoco.mj_stateSize(mm, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        x0 = np.zeros(nstate)
        mujoco.mj_getState(mm, d, x0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        ctrl = np.tile(np.array([f3, t2, t7]), (1, n, 1))
        state, _ = mj_rollout.rollout(mm, d, x0[None, :], ctrl)
        last = state[0, -1]
        # FULLPHYSICS: time, qpos, qvel, ...
        return np.concatenate([last[1:5], last[5:9]])

    p = (par.total_mass(), par.l_b * par.xi1(), par.i_b + par.l_b ** 2 * par.xi2(), par.i_a, par.g)

    def np_rk4():
        x = np.concatenate([q0, u0])
        h = dt
        def f(x):
            return np.concatenate([x[4:], np_accel(p, x[:4], x[4:], f3, t2, t7)])
        for _ in range(n):
            k1 = f(x)
            k2 = f(x + 0.5 * h * k1)
            k3 = f(x + 0.5 * h * k2)
            k4 = f(x + h * k3)
            x = x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        return x

    ivp_info = {}

    def ivp():
        def f(t, x):
            return np.concatenate([x[4:], np_accel(p, x[:4], x[4:], f3, t2, t7)])
        sol = solve_ivp(f, (0.0, n * dt), np.concatenate([q0, u0]), method="RK45", max_step=dt, rtol=1e-9, atol=1e-9)
        ivp_info.update(steps=len(sol.t) - 1, nfev=int(sol.nfev))
        return sol.y[:, -1]

    engines = [
        ("arslrm Model.step, open loop (Python loop)", "one Rust RK4 step per Python call, inputs held", rs_loop),
        ("NumPy RK4 of eq. 3-5 (Python loop)", "closed-form u' = A^-1 B in NumPy, inputs held", np_rk4),
        ("scipy solve_ivp RK45 (max_step = dt)", "adaptive RK45, rtol = atol = 1e-9, eq. 3-5 in NumPy", ivp),
        ("MuJoCo mj_step, RK4 (Python loop)", "MJCF of the same model, inputs held", mj_loop),
    ]
    if have_rollout:
        engines.append(("MuJoCo rollout, RK4", "mujoco.rollout, one call, inputs held", mj_roll))
    finals = {}
    for name, what, fn in engines:
        r = max(1, reps if "NumPy" not in name and "scipy" not in name else min(reps, 2))
        tmin, tmed, x = best_of(fn, r)
        steps = ivp_info.get("steps", n) if "scipy" in name else n
        row = {"engine": name, "what": what, "steps": steps, "sim_s": n * dt, "wall_s": tmin, "wall_median_s": tmed,
               "steps_per_s": steps / tmin, "sim_s_per_wall_s": n * dt / tmin}
        if "scipy" in name:
            row["nfev"] = ivp_info["nfev"]
        rows.append(row)
        finals[name] = np.asarray(x, dtype=float)
    ref = finals[engines[0][0]]
    for row in rows:
        if row["engine"] in finals:
            row["final_state_max_abs_diff_vs_model_step"] = float(np.max(np.abs(finals[row["engine"]] - ref)))
    res["open_loop_initial_state"] = {"q": q0.tolist(), "u": u0.tolist(), "inputs": [f3, t2, t7]}
    res["rows"] = rows
    res["flight_waypoints"] = [list(w) for w in wps]
    res["mujoco_rollout_available"] = have_rollout
    res["criterion"] = "cargo bench -p arslrm-bench --bench sim  # sim_1s/aero, sim_1s/no_aero, sim_1s/aero_every_step_dt1ms, sim_1s/aero_trace, ensemble_1s/*"
    return res


# ----------------------------------------------------------------------------
# Report


def machine():
    model = None
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    vers = {}
    for pkg in ("arslrm-rs", "ompl", "mujoco", "numpy", "scipy"):
        try:
            vers[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            vers[pkg] = None
    if vers["arslrm-rs"] is None:
        import arslrm_rs

        vers["arslrm-rs"] = getattr(arslrm_rs, "__version__", None)
    try:
        vers["libompl (C++)"] = subprocess.run(["pkg-config", "--modversion", "ompl"], capture_output=True,
                                               text=True).stdout.strip() or None
    except OSError:
        vers["libompl (C++)"] = None
    try:
        load = os.getloadavg()
    except OSError:
        load = None
    return {
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpu_count": os.cpu_count(),
        "cpu_model": model,
        "loadavg_at_start": load,
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "versions": vers,
    }


def fmt(x, spec):
    return "-" if x is None else format(x, spec)


def table(plan_rows, sim, native_doc=None):
    out = []
    if plan_rows:
        out.append("PLANNING  bridge, start -> end effector in the goal circle; medians over solved runs (first/len/cost) or all runs (it/s)")
        width = max([16] + [len(r["planner"]) + 1 for r in plan_rows])
        out.append(f"{'planner':<{width}}{'budget':>9}{'solved':>8}{'t_first s':>10}{'it_first':>9}{'it/s':>9}{'w-length':>10}{'cost J':>11}{'py share':>9}{'it/s w/o py':>12}")
        for r in plan_rows:
            out.append(
                f"{r['planner']:<{width}}{budget_label(*r['budget']):>9}{str(r['solved']) + '/' + str(r['runs']):>8}"
                f"{fmt(r['median_first_solution_s'], '.3f'):>10}{fmt(r['median_first_solution_iteration'], '.0f'):>9}"
                f"{fmt(r['median_iterations_per_s'], '.0f'):>9}{fmt(r['median_weighted_length'], '.2f'):>10}"
                f"{fmt(r['median_energy_cost_j'], '.0f'):>11}{fmt(r.get('median_python_share'), '.0%'):>9}"
                f"{fmt(r.get('median_iterations_per_s_without_callbacks'), '.0f'):>12}"
            )
        if native_doc:
            a = native_doc["agreement"]
            sets = ", ".join(f"{x['states']} {x['set'].split(' (')[0]}" for x in a["state_sets"])
            out.append(
                f"(C++): OMPL {native_doc['ompl_version']} in C++, the footprint check and edge.rs's certified edge check ported "
                f"(native/scene.hpp); against arslrm_rs on {a['states']} states ({sets}): {a['disagree']} verdicts differ, "
                f"clearance max |diff| {a['clearance_max_abs_diff_m']:.1e} m; on {a['edges']} edges {a['edges_disagree']} differ"
            )
            for name, c in native_doc.get("same_search_as_python", {}).items():
                if c["runs_matched"]:
                    out.append(
                        f"{name} vs {c['python_planner']} (Python), same seeds: first solution at the same iteration in "
                        f"{c['same_first_iteration']}/{c['runs_matched']} runs; same path cost and number of checks in "
                        f"{c['same_cost']}/{c['iteration_budget_runs']} and {c['same_checks']}/{c['iteration_budget_runs']} "
                        f"iteration-budget runs"
                    )
    if sim:
        if out:
            out.append("")
        c = sim["mujoco_check"]
        out.append(
            f"SIMULATION  dt = {sim['dt'] * 1e3:g} ms; MuJoCo vs eq. 3-5 on {c['states']} random states: "
            f"max rel. error qacc {c['max_rel_error_qacc']:.1e}, mass matrix {c['max_rel_error_mass_matrix']:.1e}"
        )
        if sim.get("rows"):
            out.append(f"{'engine':<52}{'steps':>7}{'steps/s':>12}{'sim s/wall s':>14}{'|dx| vs step':>14}")
            for r in sim["rows"]:
                out.append(
                    f"{r['engine']:<52}{r['steps']:>7}{r['steps_per_s']:>12.0f}{r['sim_s_per_wall_s']:>14.1f}"
                    f"{fmt(r.get('final_state_max_abs_diff_vs_model_step'), '.1e'):>14}"
                )
        else:
            out.append("  (table withheld: MuJoCo and eq. 3-5 disagree)")
        out.append(f"criterion figures (not run here): {sim['criterion']}")
    return "\n".join(out)


def parse_seeds(s: str):
    out = []
    for part in s.split(","):
        if "-" in part:
            a, b = part.split("-")
            out.extend(range(int(a), int(b) + 1))
        else:
            out.append(int(part))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "results.json"))
    ap.add_argument("--scenario", default=str(DEFAULT_SCENARIO))
    ap.add_argument("--seeds", default="1-10", help="e.g. 1-10 or 1,2,5")
    ap.add_argument("--budgets", default="0.2s,1s,5s,1000,3000,10000", help="time budgets end in s, others are iterations")
    ap.add_argument("--planners", default="mp-arm,RRTstar,RRTstar-cpp,InformedRRTstar,InformedRRTstar-cpp,RRTstar-energy",
                    help="RRTstar-cpp / InformedRRTstar-cpp: native OMPL (C++), rows 'RRTstar (C++)' / 'InformedRRTstar (C++)'")
    ap.add_argument("--mp-arm-threads", default="1,2",
                    help="MP-ARM worker threads, one set of rows per value (default 1,2; OMPL runs on one)")
    ap.add_argument("--no-native", action="store_true",
                    help="leave out the native OMPL planners (no build, no agreement check)")
    ap.add_argument("--energy-budgets", default="0.2s,1s,5s,1000",
                    help="budgets of RRTstar-energy (its Python objective makes 3000+ iterations take minutes per run)")
    ap.add_argument("--motion-check", choices=["edge-rs", "ompl"], default="edge-rs",
                    help="OMPL's motion checks: edge.rs's interpolation in Python (default, identical) or OMPL's discrete validator")
    ap.add_argument("--foci", type=int, default=36, help="goal poses InformedRRTstar's informed sampler uses as foci")
    ap.add_argument("--sim-reps", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="seeds 1-2, budgets 0.2s,1000, 2 sim reps, a short flight")
    ap.add_argument("--note", help="free text stored in the JSON (e.g. what else ran on the machine)")
    ap.add_argument("--no-plan", action="store_true")
    ap.add_argument("--no-sim", action="store_true")
    ap.add_argument("--ompl-worker", help=argparse.SUPPRESS)
    args = ap.parse_args()

    if args.ompl_worker:
        r = ompl_worker(json.loads(args.ompl_worker))
        print(json.dumps(r), flush=True)
        os._exit(0)  # skip nanobind's interpreter-exit leak report

    if args.quick:
        args.seeds, args.budgets, args.sim_reps = "1-2", "0.2s,1000", 2
        args.energy_budgets = "0.2s"
    import arslrm_rs as a

    # Like OMPL's planners, MP-ARM plans a path here: its rest-to-rest edges,
    # no smooth trajectory after the search (planner.smooth off).
    scn = a.Scenario.load(args.scenario).with_values({"planner.smooth": False})
    seeds = parse_seeds(args.seeds)
    budgets = [parse_budget(b) for b in args.budgets.split(",") if b.strip()]
    planners = [p.strip() for p in args.planners.split(",") if p.strip()]
    mp_threads = [int(t) for t in str(args.mp_arm_threads).split(",") if t.strip()]
    native_ids = None
    if args.no_native:
        planners = [p for p in planners if not p.endswith("-cpp")]
    if any(p.endswith("-cpp") for p in planners) and not args.no_plan:
        sys.path.insert(0, str(Path(__file__).resolve().parent / "native"))
        import native
        import agree

        native_ids = native.PLANNERS
        unknown = [p for p in planners if p.endswith("-cpp") and p not in native_ids]
        if unknown:
            ap.error(f"unknown native planner(s) {', '.join(unknown)} (have {', '.join(native_ids)})")
    doc = {
        "machine": machine(),
        "scenario": args.scenario,
        "seeds": seeds,
        "budgets": budgets,
        "energy_budgets": args.energy_budgets,
        "planners": planners,
        "mp_arm_threads": mp_threads,
        "motion_check": args.motion_check,
        "command": " ".join([Path(sys.argv[0]).name] + sys.argv[1:]),
        "note": args.note,
    }
    plan_runs = []
    if native_ids is not None:
        # Build the harness, write its problem file, and show that its footprint check is the
        # project's before any native timing.
        binary = native.build()
        problem_dir = Path(tempfile.mkdtemp(prefix="arslrm-peers-native-"))
        problem = native.write_problem(scn, problem_dir / "problem.txt")
        print("peers: native footprint check against arslrm_rs (native/agree.py)", file=sys.stderr, flush=True)
        agreement = agree.run(scn, binary, log=lambda m: print(m, file=sys.stderr, flush=True))
        if not agreement["agree"]:
            print("peers: the native footprint check disagrees with arslrm_rs: no native timing", file=sys.stderr)
            sys.exit(1)
        doc["native"] = {
            "binary": str(binary),
            "ompl_version": doc["machine"]["versions"].get("libompl (C++)"),
            "compiler": subprocess.run([os.environ.get("CXX", "g++"), "--version"], capture_output=True,
                                       text=True).stdout.splitlines()[0],
            "build_flags": (binary.parent / ".build-flags").read_text() if (binary.parent / ".build-flags").exists() else None,
            "problem": problem.read_text(),
            "agreement": agreement,
        }
    if not args.no_plan:
        cm = CostModel(scn)
        w = scn.planner["arm_metric_weight"]
        spec_path = [str(Path(a.__file__).resolve().parents[1])]
        i = 0
        energy_budgets = [parse_budget(b) for b in args.energy_budgets.split(",") if b.strip()]
        energy_budgets = [b for b in energy_budgets if b in budgets]
        jobs = []
        for planner in planners:
            for threads in (mp_threads if planner == "mp-arm" else [None]):
                for kind, val in (energy_budgets if planner == "RRTstar-energy" else budgets):
                    for seed in seeds:
                        jobs.append((planner, threads, kind, val, seed))
        total = len(jobs)
        for planner, threads, kind, val, seed in jobs:
            i += 1
            if planner == "mp-arm":
                r = run_mp_arm(scn, seed, kind, val, threads, cm, w)
            elif planner.endswith("-cpp"):
                limit = 60.0 + (10.0 * val if kind == "time" else 0.05 * val)
                try:
                    r = run_native(native, binary, problem, scn, planner, seed, kind, val, args.foci,
                                   args.motion_check, cm, w, limit)
                except subprocess.TimeoutExpired:
                    r = {"planner": native.LABELS[planner], "planner_id": planner, "seed": seed,
                         "budget": [kind, val], "solved": False, "iterations": 0, "time_s": float("nan"),
                         "first_solution_s": None, "first_solution_iteration": None,
                         "error": f"arslrm-ompl killed after {limit:.0f} s"}
            else:
                spec = {"planner": planner, "seed": seed, "budget": [kind, val], "scenario": str(args.scenario), "sys_path": spec_path, "foci": args.foci,
                        "motion_check": args.motion_check}
                limit = 60.0 + (10.0 * val if kind == "time" else 0.05 * val)
                try:
                    r = run_ompl(spec, sys.executable, limit)
                except subprocess.TimeoutExpired:
                    r = {"planner": planner, "seed": seed, "budget": [kind, val], "solved": False,
                         "iterations": 0, "time_s": float("nan"), "first_solution_s": None,
                         "first_solution_iteration": None, "python_share": None,
                         "error": f"worker killed after {limit:.0f} s"}
            plan_runs.append(r)
            print(
                f"[{i}/{total}] {r['planner']} {budget_label(kind, val)} seed {seed}: "
                f"{'solved' if r['solved'] else 'unsolved'}, {r['iterations']} it in {r['time_s']:.2f} s",
                file=sys.stderr, flush=True,
            )
        doc["planning"] = {"rows": summarise_planning(plan_runs), "runs": plan_runs}
        if native_ids is not None:
            doc["native"]["same_search_as_python"] = compare_native_python(plan_runs)
            shutil.rmtree(problem_dir, ignore_errors=True)
    sim = None
    if not args.no_sim:
        sim = run_simulation(scn, args.sim_reps, args.quick)
        c = sim["mujoco_check"]
        if max(c["max_rel_error_qacc"], c["max_rel_error_mass_matrix"]) > 1e-9:
            sim["agree"] = False
            sim["rows_withheld"] = sim.pop("rows")
        else:
            sim["agree"] = True
        doc["simulation"] = sim
    text = table(doc.get("planning", {}).get("rows"), sim, doc.get("native"))
    doc["table"] = text
    print(text)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(doc, indent=1) + "\n")
    print(f"\nwrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
