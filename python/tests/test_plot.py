import numpy as np
import pytest

import arslrm_rs as ar

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

from matplotlib.figure import Figure  # noqa: E402

import arslrm_rs.plot as plot  # noqa: E402


def test_plot_tau_map(bridge, tmp_path):
    fig = Figure()
    ax = fig.add_subplot()
    art = plot.plot_tau_map(bridge, ax=ax)
    assert len(art["obstacles"]) == len(bridge.obstacles)
    data = art["mesh"].get_array()
    assert np.ma.isMaskedArray(data) and data.mask.any(), "non-flyable cells are masked (white)"
    fig.colorbar(art["mesh"], ax=ax)
    fig.savefig(tmp_path / "tau.png")
    assert (tmp_path / "tau.png").stat().st_size > 1000


def test_plot_tau_map_on_current_axes(bridge):
    import matplotlib.pyplot as plt

    try:
        art = plot.plot_tau_map(bridge)
        assert art["mesh"].axes is plt.gca()
    finally:
        plt.close("all")


def test_plot_plan_and_flight(bridge, tmp_path):
    r = ar.plan(bridge, planner="mp-arm", iterations=1000, seed=1)
    fig = Figure(figsize=(10, 4))
    ax1, ax2 = fig.subplots(1, 2)
    art = plot.plot_plan(r, bridge, ax=ax1)
    for k in ("planned_uav", "planned_end_effector", "executed_uav", "executed_end_effector", "limits", "goal"):
        assert k in art, k
    x, z = art["executed_uav"].get_data()
    np.testing.assert_array_equal(x, r.execution["q1"])
    assert art["executed_uav"].get_color() == ar.PLANNER_COLOURS["mp-arm"][1]
    assert plot.PLANNER_COLOURS is ar.PLANNER_COLOURS
    f = ar.fly(bridge, [bridge.start, (1.5, 8.5, 0.0)], durations=[3.0])
    art2 = plot.plot_flight(f, ax=ax2, margin=bridge.safety_margin)
    assert {"z", "clearance", "clearance_ax", "margin"} <= set(art2)
    fig.savefig(tmp_path / "plan.png")
    # An unsolved plan (no execution) still draws the scene: 10 iterations
    # cannot reach the goal of the bridge.
    u = ar.plan(bridge, planner="mp-arm", iterations=10, seed=1)
    assert not u.solved and u.execution is None
    art3 = plot.plot_plan(u, bridge, ax=Figure().add_subplot())
    assert "executed_uav" not in art3 and "planned_uav" not in art3
    assert {"obstacles", "limits", "goal"} <= set(art3)
    # A parsed plan.json draws like the Plan it came from.
    import json

    art4 = plot.plot_plan(json.loads(r.to_json()), bridge, ax=Figure().add_subplot())
    np.testing.assert_array_equal(art4["executed_uav"].get_data()[0], x)
