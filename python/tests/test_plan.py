import _thread
import threading
import time

import numpy as np
import pytest

import arslrm_rs as ar

EXEC_COLUMNS = list(ar.TRACE_COLUMNS) + ["pitch_ref"]


def check_document(r):
    assert isinstance(r, dict)
    assert r["schema_version"] == 1
    assert r["scenario"] == "bridge"
    planning = r["planning"]
    assert isinstance(planning["solved"], bool)
    assert planning["status"] in ("solved", "no_solution")
    assert planning["stop"] in ("iterations", "time_limit", "cancelled")
    ref = r["reference"]
    for c in ("t", "q1", "q3", "q5", "q7"):
        assert isinstance(ref[c], np.ndarray) and ref[c].dtype == np.float64
        assert len(ref[c]) == ref["k_end"] + 1
    ex = r["execution"]
    if ex is not None:
        n = len(ex["t"])
        assert n > 0
        for c in EXEC_COLUMNS:
            assert isinstance(ex[c], np.ndarray), c
            assert len(ex[c]) == n, c
        assert ex["outcome"] in ("completed", "collision", "divergence")
        assert isinstance(ex["collided"], bool)
    assert "[limits]" in r["scenario_toml"]


def test_mp_arm_300_iterations(bridge):
    r = ar.plan(bridge, planner="mp-arm", iterations=300, seed=1)
    check_document(r)
    assert r["planner"] == "mp-arm" and r["seed"] == 1
    assert r["planning"]["iterations"] == 300
    if not r["planning"]["solved"]:
        assert r["execution"] is None


def test_solved_plan_is_executed_and_reproducible(bridge):
    a = ar.plan(bridge, planner="mp-arm", iterations=1000, seed=1)
    check_document(a)
    assert a["planning"]["solved"] is True
    ex = a["execution"]
    assert ex is not None
    ref = a["reference"]
    assert len(ex["t"]) == len(ref["t"]) or ex["outcome"] != "completed"
    wps = a["planning"]["waypoints"]
    assert wps[0] == list(bridge.start)
    b = ar.plan(bridge, planner="mp-arm", iterations=1000, seed=1)
    assert b["planning"]["waypoints"] == wps
    assert b["planning"]["cost"] == a["planning"]["cost"]
    assert b["reference"]["segments"] == ref["segments"]
    for c in EXEC_COLUMNS:
        np.testing.assert_array_equal(b["execution"][c], ex[c])
    assert b["execution"]["first_violation"] == ex["first_violation"]


def test_seed_changes_the_tree(bridge):
    a = ar.plan(bridge, planner="mp-arm", iterations=200, seed=1, execute=False)
    b = ar.plan(bridge, planner="mp-arm", iterations=200, seed=2, execute=False)
    assert a["execution"] is None and b["execution"] is None
    assert a["planning"]["nodes"] != b["planning"]["nodes"] or a["planning"] != b["planning"]


@pytest.mark.parametrize("name, kind", [("da", "mp-arm-da"), ("mp-arm-ada", "mp-arm-ada")])
def test_closed_loop_planners_with_threads(bridge, name, kind):
    r = ar.plan(bridge, planner=name, iterations=30, seed=3, threads=1, execute=False)
    check_document(r)
    assert r["planner"] == kind
    assert r["planning"]["validations"] > 0


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        (dict(planner="rrt"), ValueError, "unknown planner"),
        (dict(iterations=0), ValueError, "iterations"),
        (dict(iterations=2.5), TypeError, "iterations"),
        (dict(seed=-1), ValueError, "seed"),
        (dict(seed=2**64), ValueError, "seed"),
        (dict(time_limit=float("nan")), ValueError, "time_limit"),
        (dict(time_limit=0.0), ValueError, "time_limit"),
        (dict(threads=0), ValueError, "threads"),
    ],
)
def test_plan_rejects_bad_arguments(bridge, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        ar.plan(bridge, **kwargs)


def test_time_limit_stops_the_search(bridge):
    t0 = time.monotonic()
    r = ar.plan(bridge, planner="ada", iterations=10_000_000, time_limit=0.3, execute=False)
    assert r["planning"]["stop"] == "time_limit"
    assert time.monotonic() - t0 < 20


@pytest.mark.skipif(
    threading.current_thread() is not threading.main_thread(),
    reason="signals are delivered to the main thread",
)
def test_ctrl_c_cancels_planning(bridge):
    timer = threading.Timer(0.5, _thread.interrupt_main)
    t0 = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            ar.plan(bridge, planner="ada", iterations=10_000_000, time_limit=300.0)
    finally:
        timer.cancel()
        timer.join()
    assert time.monotonic() - t0 < 20
    # The module still works afterwards.
    r = ar.plan(bridge, planner="mp-arm", iterations=50, seed=1, execute=False)
    assert r["planning"]["iterations"] == 50


def test_result_does_not_depend_on_the_thread_count(bridge):
    runs = [
        ar.plan(bridge, planner="mp-arm", iterations=400, seed=4, threads=n, execute=False)
        for n in (1, 2)
    ]
    assert runs[0]["planning"]["waypoints"] == runs[1]["planning"]["waypoints"]
    assert runs[0]["planning"]["nodes"] == runs[1]["planning"]["nodes"]
