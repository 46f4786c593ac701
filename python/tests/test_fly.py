import numpy as np
import pytest

import arslrm_rs as ar

COLUMNS = list(ar.TRACE_COLUMNS)


def test_trace_columns():
    assert ar.TRACE_COLUMNS == (
        "t", "q1", "q3", "q5", "q7", "u1", "u3", "u5", "u7", "f3_cmd", "t2_cmd", "t7",
        "f3", "t2", "tau_left", "tau_right", "clearance", "pitch_ref",
    )


def test_hover_at_the_start(bridge):
    f = ar.fly(bridge, [bridge.start], hold_s=2.0)
    assert isinstance(f, ar.Flight)
    assert f.outcome == f["outcome"] == "completed"
    assert f.violation is None and f.divergence is None and f["violation"] is None
    assert f.collided is False and f.verdict == "collision-free" and f.aero is True
    n = len(f.t)
    assert n == round(2.0 / bridge.sim["dt"]) + 1
    for c in COLUMNS:
        assert isinstance(f[c], np.ndarray) and f[c].dtype == np.float64
        assert len(f[c]) == n, c
        assert getattr(f, c) is f[c]
    m = f.measurements
    assert m["duration"] == pytest.approx(2.0) == f.duration
    assert f.min_clearance == pytest.approx(np.min(f.clearance))
    assert m["tracking_max"] < 0.02 and m["uav_path_length"] < 0.02
    assert set(m) | set(COLUMNS) | {"outcome", "collided", "violation", "first_violation",
                                   "divergence"} == set(f.keys())
    assert f["t"][-1] == pytest.approx(2.0)
    q1, q3, q7 = bridge.start
    assert np.max(np.abs(f["q3"] - q3)) < 0.02
    assert np.max(np.abs(f["q1"] - q1)) < 0.02
    assert np.max(np.abs(f["q7"] - q7)) < 0.02
    # The deck 1.2 m under the rotors gives a small ground effect.
    assert np.all(f["tau_left"] > 1.0) and np.all(f["tau_left"] < 1.01)
    assert np.all(np.isfinite(f["clearance"]))
    # Without aerodynamics tau is 1 and the hover is exact.
    g = ar.fly(bridge, [bridge.start], hold_s=2.0, aero=False)
    assert np.all(g["tau_left"] == 1.0)
    assert np.max(np.abs(g["q3"] - q3)) < 1e-9


def test_fly_into_the_deck_is_a_collision(bridge):
    q1, q3, q7 = bridge.start
    f = ar.fly(bridge, [bridge.start, (q1, 8.5, q7)], durations=[3.0])
    assert f.outcome == "collision" and f.collided is True
    v = f.violation
    assert v == f["first_violation"]
    assert f.verdict.startswith("COLLISION at t = ") and "`deck`" in f.verdict
    assert v["obstacle"] == "deck"
    assert v["out_of_limits"] is False
    # Found inside a step by conservative advancement: a pose within 1 um
    # of the margin is the violation (sim::GRAZE).
    assert bridge.safety_margin <= v["clearance"] < bridge.safety_margin + 1e-6
    assert 0.0 < v["t"] < 3.0
    assert len(v["q"]) == 4
    n = len(f["t"])
    assert all(len(f[c]) == n for c in COLUMNS)
    assert f["t"][-1] == pytest.approx(v["t"])


def test_moves_reach_their_waypoints(bridge):
    wps = [bridge.start, (3.0, 10.5, -0.5), (4.0, 10.0, -1.0)]
    f = ar.fly(bridge, wps, hold_s=3.0)
    assert f["outcome"] == "completed"
    x, z, q7 = wps[-1]
    assert f["q1"][-1] == pytest.approx(x, abs=0.02)
    assert f["q3"][-1] == pytest.approx(z, abs=0.02)
    assert f["q7"][-1] == pytest.approx(q7, abs=0.02)
    # Default durations: the planner's timing, at most 0.8 m/s peak, whole controller periods.
    dt = bridge.sim["dt"]
    t_move = 1.875 * max(np.hypot(1.5, 0.5) / 0.8, 0.5 / 0.8) + 1.875 * max(np.hypot(1, 0.5) / 0.8, 0.5 / 0.8)
    assert f["t"][-1] == pytest.approx(t_move + 3.0, abs=0.02)
    assert len(f["t"]) == round(f["t"][-1] / dt) + 1
    # Explicit durations: one number for all moves, or one per move.
    g = ar.fly(bridge, wps, durations=4.0, hold_s=0.0)
    assert g["t"][-1] == pytest.approx(8.0)
    h = ar.fly(bridge, wps, durations=[4.0, 2.0], hold_s=1.0)
    assert h["t"][-1] == pytest.approx(7.0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(waypoints=[]), "at least one"),
        (dict(waypoints=[(1.5, float("nan"), 0.0)]), r"waypoints\[0\]\[1\]"),
        (dict(waypoints=[(1.5, 10.0)]), r"waypoints\[0\] must have length 3"),
        (dict(waypoints=[(1.5, 10.0, 0.0), (2, 10, 0)], durations=[1.0, 2.0]), "durations"),
        (dict(waypoints=[(1.5, 10.0, 0.0), (2, 10, 0)], durations=[-1.0]), r"durations\[0\]"),
        (dict(waypoints=[(1.5, 10.0, 0.0), (2, 10, 0), (3, 10, 0)], durations=[1.0, 0.0]),
         r"^durations\[1\]: "),
        (dict(waypoints=[(1.5, 10.0, 0.0), (2, 10, 0)], durations=[700.0]), r"durations\[0\].*600"),
        (dict(waypoints=[(1.5, 10.0, 0.0), (2, 10, 0)], durations=float("inf")), "durations"),
        (dict(waypoints=[(1.5, 10.0, 0.0)], hold_s=-1.0), "hold_s"),
        (dict(waypoints=[(1.5, 10.0, 0.0)], hold_s=float("nan")), "hold_s"),
        (dict(waypoints=[(1.5, 10.0, 0.0)], hold_s=1e6), "600"),
        (dict(waypoints=[(1.5, 10.0, 0.0)], hold_s=1e17), r"^hold_s: .*600"),
        (dict(waypoints=[(1.5, 10.0, 0.0), (2, 10, 0)], durations=[400.0], hold_s=300.0),
         "600 s allowed"),
    ],
)
def test_fly_rejects_bad_input(bridge, kwargs, match):
    with pytest.raises(ValueError, match=match):
        ar.fly(bridge, **kwargs)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(waypoints="abc"),
        dict(waypoints=3),
        dict(waypoints=[(1.5, 10.0, 0.0), (2, 10, 0)], durations="1"),
        dict(waypoints=[(1.5, 10.0, 0.0)], hold_s="1"),
    ],
)
def test_fly_rejects_wrong_types(bridge, kwargs):
    with pytest.raises(TypeError):
        ar.fly(bridge, **kwargs)


def test_start_in_collision_is_reported_not_raised(bridge):
    f = ar.fly(bridge, [(1.5, 9.2, 0.0)], hold_s=1.0)
    assert f.outcome == "collision"
    assert f.violation["t"] == 0.0
    assert len(f.t) == 1


def test_flights_run_in_parallel_threads(bridge):
    from concurrent.futures import ThreadPoolExecutor

    wps = [bridge.start, (3.0, 10.5, -0.5)]
    serial = ar.fly(bridge, wps, hold_s=1.0)
    with ThreadPoolExecutor(max_workers=2) as pool:
        flights = list(pool.map(lambda _: ar.fly(bridge, wps, hold_s=1.0), range(4)))
    for f in flights:
        for c in COLUMNS:
            np.testing.assert_array_equal(f[c], serial[c])


def test_a_flight_pickles_and_copies_whole(bridge):
    import copy
    import pickle

    f = ar.fly(bridge, [bridge.start, (bridge.start[0] + 1.0, 8.5, bridge.start[2])], durations=[2.0])
    for back in [pickle.loads(pickle.dumps(f, protocol=p)) for p in range(0, pickle.HIGHEST_PROTOCOL + 1)] + [
        copy.copy(f),
        copy.deepcopy(f),
    ]:
        assert isinstance(back, ar.Flight) and back is not f
        assert back.keys() == f.keys()
        for k in ar.TRACE_COLUMNS:
            assert np.array_equal(back[k], f[k], equal_nan=True), k
        assert (back.outcome, back.collided, back.aero, back.verdict) == (f.outcome, f.collided, f.aero, f.verdict)
        assert back.measurements.keys() == f.measurements.keys()
        assert back.min_clearance == f.min_clearance and repr(back) == repr(f)
