import _thread
import json
import copy as cp
import pickle
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest

import arslrm_rs as ar
from conftest import BRIDGE

REPO = Path(__file__).parents[2]
EXEC_COLUMNS = list(ar.TRACE_COLUMNS)
REFERENCE_COLUMNS = ("t", "q1", "q3", "q5", "q7", "v1", "v3", "v7", "a1", "a3", "a7")


def check_document(r, executed):
    assert isinstance(r, ar.Plan)
    assert r["schema_version"] == 2
    assert r["scenario"] == "bridge" == r.scenario
    planning = r["planning"]
    assert planning is r.planning
    assert isinstance(planning["solved"], bool) and planning["solved"] == r.solved
    assert planning["status"] == ("solved" if r.solved else "no_solution")
    assert planning["stop"] in ("iterations", "time_limit", "cancelled")
    ref = r.reference
    for c in REFERENCE_COLUMNS:
        assert isinstance(ref[c], np.ndarray) and ref[c].dtype == np.float64
        assert len(ref[c]) == ref["k_end"] + 1
    ex = r.execution
    if executed:
        n = len(ex["t"])
        assert n > 0
        for c in EXEC_COLUMNS:
            assert isinstance(ex[c], np.ndarray) and ex[c].dtype == np.float64, c
            assert len(ex[c]) == n, c
        assert ex["outcome"] in ("completed", "collision", "divergence")
        assert isinstance(ex["collided"], bool)
    else:
        assert ex is None
    assert "[limits]" in r["scenario_toml"] and r.scenario_toml == r["scenario_toml"]


def test_mp_arm_300_iterations_finds_no_path(bridge):
    r = ar.plan(bridge, planner="mp-arm", iterations=300, seed=1)
    check_document(r, executed=False)
    assert r.planner == r["planner"] == "mp-arm" and r.seed == r["seed"] == 1
    assert r.planning["iterations"] == 300
    assert r.solved is False and r.cost is None
    assert r.planning["waypoints"] == []
    assert "not executed" in repr(r)


@pytest.fixture(scope="module")
def solved(bridge):
    return ar.plan(bridge, planner="mp-arm", iterations=1000, seed=1)


def test_solved_plan_is_executed_and_reproducible(bridge, solved):
    a = solved
    check_document(a, executed=True)
    assert a.solved is True
    ex = a.execution
    ref = a.reference
    assert len(ex["t"]) == len(ref["t"]) or ex["outcome"] != "completed"
    wps = a.planning["waypoints"]
    assert wps[0] == list(bridge.start)
    b = ar.plan(bridge, planner="mp-arm", iterations=1000, seed=1)
    assert b.planning["waypoints"] == wps
    assert b.cost == a.cost == a.planning["cost"]
    assert b.reference["segments"] == ref["segments"]
    for c in EXEC_COLUMNS:
        np.testing.assert_array_equal(b.execution[c], ex[c])
    assert b.execution["first_violation"] == ex["first_violation"]
    text = repr(a)
    assert "mp-arm" in text and "seed=1" in text and f"{a.cost:.2f}" in text
    verdict = a.replay().verdict
    assert verdict in text


def deterministic(r):
    """What a planning run decides (not its wall-clock time nor its validation count)."""
    p = r.planning
    return (
        p["nodes"],
        p["iterations"],
        p["rewires"],
        p["rewires_refused"],
        [(c["iteration"], c["cost"]) for c in p["cost_history"]],
        p["waypoints"],
    )


def test_seed_changes_the_tree(bridge):
    a = ar.plan(bridge, planner="mp-arm", iterations=200, seed=1, execute=False)
    b = ar.plan(bridge, planner="mp-arm", iterations=200, seed=2, execute=False)
    assert a.execution is None and b.execution is None
    again = ar.plan(bridge, planner="mp-arm", iterations=200, seed=1, execute=False)
    assert deterministic(again) == deterministic(a)
    assert deterministic(a) != deterministic(b)
    assert a.reference["segments"] == again.reference["segments"]


@pytest.mark.parametrize(
    "name, kind", [("da", "mp-arm-da"), ("mp-arm-ada", "mp-arm-ada"), ("rada", "mp-arm-rada")]
)
def test_closed_loop_planners_with_threads(bridge, name, kind):
    r = ar.plan(bridge, planner=name, iterations=30, seed=3, threads=1, execute=False)
    check_document(r, executed=False)
    assert r.planner == kind
    assert r.planning["validations"] > 0


def test_planner_names_come_from_the_core():
    assert ar.PLANNERS == ("mp-arm", "mp-arm-da", "mp-arm-ada", "mp-arm-rada")
    assert set(ar.PLANNER_COLOURS) == set(ar.PLANNERS)
    for planned, executed in ar.PLANNER_COLOURS.values():
        assert planned.startswith("#") and executed.startswith("#")


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        (dict(planner="rrt"), ValueError, "unknown planner"),
        (dict(iterations=0), ValueError, r"planner.iterations: must be an integer in \[1, 10000000\], got 0"),
        (dict(iterations=-5), ValueError, r"planner.iterations: must be an integer in \[1, 10000000\], got -5"),
        (dict(iterations=10**30), ValueError, r"in \[1, 10000000\]"),
        (dict(seed=2**63 - 1, iterations=-1), ValueError, r"planner.iterations"),
        (dict(iterations=2.5), TypeError, "iterations"),
        (dict(iterations="10"), TypeError, "iterations"),
        (dict(seed=-1), ValueError, "seed"),
        (dict(seed=2**63), ValueError, r"planner.seed: must be an integer in \[0, 9223372036854775807\]"),
        (dict(seed=2**64), ValueError, "seed"),
        (dict(time_limit=float("nan")), ValueError, "planner.time_limit_s"),
        (dict(time_limit=0.0), ValueError, "planner.time_limit_s"),
        (dict(threads=257), ValueError, "threads"),
        (dict(planner="rada", ensemble=0), ValueError, "ensemble.members"),
        (dict(threads=-1), ValueError, "threads"),
        (dict(threads=1.0), TypeError, "threads"),
    ],
)
def test_plan_rejects_bad_arguments(bridge, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        ar.plan(bridge, **kwargs)


def test_time_limit_stops_the_search(bridge):
    r = ar.plan(bridge, planner="ada", iterations=10_000_000, time_limit=0.3, execute=False)
    assert r.planning["stop"] == "time_limit"
    assert r.planning["iterations"] < 10_000_000


@pytest.mark.skipif(
    threading.current_thread() is not threading.main_thread(),
    reason="signals are delivered to the main thread",
)
def test_ctrl_c_cancels_planning(bridge):
    timer = threading.Timer(0.5, _thread.interrupt_main)
    returned = []
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            returned.append(
                ar.plan(bridge, planner="ada", iterations=10_000_000, time_limit=60.0)
            )
    finally:
        timer.cancel()
        timer.join()
    assert returned == [], "plan itself raised KeyboardInterrupt (it did not run to the limit)"
    # The module still works afterwards.
    r = ar.plan(bridge, planner="mp-arm", iterations=50, seed=1, execute=False)
    assert r.planning["iterations"] == 50


def test_result_does_not_depend_on_the_thread_count(bridge):
    runs = [
        ar.plan(bridge, planner="mp-arm", iterations=400, seed=4, threads=n, execute=False)
        for n in (0, 1, 2, None)
    ]
    for r in runs[1:]:
        assert deterministic(r) == deterministic(runs[0])


def comparable(text):
    """plan.json without what may differ between two runs of the same plan:
    wall-clock times and the count of (speculative, parallel) validations."""
    doc = json.loads(text)
    doc["planning"].pop("time_s")
    doc["planning"].pop("validations")
    if doc["planning"].get("smoothing"):
        doc["planning"]["smoothing"].pop("time_s")
    for sample in doc["planning"]["cost_history"]:
        sample.pop("time_s")
    return doc


def test_to_json_is_the_cli_plan_json(solved, tmp_path, cli_exe):
    # mp-arm, 1000 iterations, seed 1 solves the bridge (the CLI writes no
    # plan.json for an unsolved run).
    out = tmp_path / "cli"
    exe = cli_exe
    subprocess.run(
        [str(exe), "plan", str(BRIDGE), "--planner", "mp-arm", "--iterations", "1000",
         "--seed", "1", "--quiet", "--out", str(out)],
        check=True, capture_output=True,
    )
    cli = (out / "plan.json").read_text()
    mine = solved.to_json()
    assert comparable(mine) == comparable(cli), (
        f"Plan.to_json() differs from the plan.json of {exe}"
    )


def test_from_json_round_trips(solved):
    text = solved.to_json()
    back = ar.Plan.from_json(text)
    assert back.to_json() == text
    assert (back.planner, back.seed, back.cost, back.solved) == (
        solved.planner, solved.seed, solved.cost, solved.solved
    )
    assert back.planning == solved.planning
    for c in REFERENCE_COLUMNS:
        np.testing.assert_array_equal(back.reference[c], solved.reference[c])
    for c in EXEC_COLUMNS:
        np.testing.assert_array_equal(back.execution[c], solved.execution[c])
    copy = pickle.loads(pickle.dumps(solved))
    assert isinstance(copy, ar.Plan) and copy.to_json() == text
    assert solved.tree is not None and solved.tree.shape[0] > 0
    for again in [copy, cp.copy(solved), cp.deepcopy(solved)] + [
        pickle.loads(pickle.dumps(solved, protocol=p)) for p in range(0, pickle.HIGHEST_PROTOCOL + 1)
    ]:
        assert again.to_json() == text
        np.testing.assert_array_equal(again.tree, solved.tree)
    assert pickle.loads(pickle.dumps(back)).tree is None, "a plan read from JSON has no tree"
    assert dict(solved.to_dict()).keys() == set(solved.keys())
    assert solved.get("missing", 3) == 3 and "planning" in solved
    with pytest.raises(KeyError):
        solved["missing"]


def test_replay_flies_the_same_flight(bridge, solved):
    f = solved.replay()
    assert isinstance(f, ar.Flight)
    for c in EXEC_COLUMNS:
        np.testing.assert_array_equal(f[c], solved.execution[c])
    assert f.outcome == solved.execution["outcome"]
    g = solved.replay(aero=False)
    assert g.aero is False and not np.array_equal(g.tau_left, f.tau_left)
    # At a finer step: every tenth row at the plan's instants, within the
    # scheme's error, and the violation (this flight has one: its last row, inside a
    # step) at the same time.
    dt = solved.reference["dt"]
    h = solved.replay(dt=dt / 10)
    v, w = f.violation, h.violation
    assert v is not None and w is not None and f.t[-1] == v["t"] and h.t[-1] == w["t"]
    assert abs(v["t"] - w["t"]) < 1e-6
    n = len(f.t) - 1  # the rows at the plan's steps
    assert len(h.t) - 1 == 10 * (n - 1) + int(round((w["t"] - f.t[n - 1]) / (dt / 10) + 0.5))
    np.testing.assert_allclose(h.t[: 10 * n : 10], f.t[:n], rtol=0, atol=1e-9)
    for c in ("q1", "q3", "q5", "q7"):
        gap = np.max(np.abs(h[c][: 10 * n : 10] - f[c][:n]))
        assert 0 < gap < 1e-6, (c, gap)
    with pytest.raises(ValueError, match="dt: must be the plan's step"):
        solved.replay(dt=dt / 2.5)
    # By another scheme than the plan's (rk3, the default): the same rows,
    # within the integration error.
    assert bridge.sim["scheme"] == "rk3"
    k = solved.replay(scheme="rk4")
    assert len(k.t) == len(f.t)
    gap = max(np.max(np.abs(k[c][:n] - f[c][:n])) for c in ("q1", "q3", "q5", "q7"))
    assert 0 < gap < 1e-6, gap
    with pytest.raises(ValueError, match="scheme: `rk5`: expected rk3 or rk4"):
        solved.replay(scheme="rk5")


@pytest.mark.parametrize(
    "text, exc, match",
    [
        ("{}", ar.DocumentError, "not a plan document"),
        ("not json", ar.DocumentError, "not a plan document"),
    ],
)
def test_from_json_rejects_bad_documents(text, exc, match):
    with pytest.raises(exc, match=match):
        ar.Plan.from_json(text)


def test_from_json_names_the_schema_version(solved):
    doc = json.loads(solved.to_json())
    doc["schema_version"] = 99
    with pytest.raises(ar.DocumentError, match="schema_version"):
        ar.Plan.from_json(json.dumps(doc), origin="old.json")


def test_risk_is_the_cli_risk_and_reproducible(solved, tmp_path, cli_exe):
    r1 = solved.risk(runs=12, threads=1)
    r2 = solved.risk(runs=12, threads=2)
    assert r1 == r2, "same seed, same risk at any thread count"
    risk = r1["risk"]
    assert risk["runs"] == 12 == len(risk["flights"])
    k = sum(f["collided"] for f in risk["flights"])
    assert risk["collisions"] == k and risk["probability"] == k / 12
    lo, hi = risk["interval"]
    assert 0.0 <= lo <= risk["probability"] <= hi <= 1.0
    assert r1["planner"] == solved.planner and r1["plan_seed"] == solved.seed
    # The CLI on the same plan.json gives the same document.
    plan_json = tmp_path / "plan.json"
    plan_json.write_text(solved.to_json())
    subprocess.run(
        [str(cli_exe), "risk", str(plan_json), "--runs", "12", "--quiet"],
        check=True, capture_output=True,
    )
    assert json.loads((tmp_path / "risk.json").read_text()) == r1
    assert solved.risk(runs=12, seed=99) != r1


@pytest.mark.parametrize("runs", [0, -1, 2.5])
def test_risk_rejects_bad_runs(solved, runs):
    with pytest.raises((ValueError, TypeError), match="runs"):
        solved.risk(runs=runs)
