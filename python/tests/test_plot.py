import json
import math

import numpy as np
import pytest

import arslrm_rs as ar

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.colors import to_hex, to_rgba  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

import arslrm_rs.plot as plot  # noqa: E402


@pytest.fixture(scope="module")
def mp_plan(bridge):
    """The paper's MP-ARM (rest-to-rest edges) on the bridge at a small budget:
    solved, and it crashes into the deck."""
    return ar.plan(bridge.with_values({"planner.smooth": False}), planner="mp-arm",
                   iterations=1000, seed=4)


def ax2d():
    return Figure().add_subplot()


def test_plot_tau_map(bridge, tmp_path):
    fig = Figure()
    ax = fig.add_subplot()
    art = plot.plot_tau_map(bridge, ax=ax, colorbar=True)
    assert len(art["obstacles"]) == len(bridge.obstacles)
    data = art["mesh"].get_array()
    assert np.ma.isMaskedArray(data) and data.mask.any(), "non-flyable cells are masked (blank)"
    m = bridge.tau_map()
    np.testing.assert_array_equal(data.mask.reshape(m["tau"].shape), ~np.isfinite(m["tau"]))
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x [m]", "z [m]")
    assert art["colorbar"].ax.get_ylabel() == "τ [-]"
    fig.savefig(tmp_path / "tau.png")


def test_plot_tau_map_on_current_axes(bridge):
    import matplotlib.pyplot as plt

    try:
        art = plot.plot_tau_map(bridge)
        assert art["mesh"].axes is plt.gca()
    finally:
        plt.close("all")


def test_arguments_are_scenario_first():
    with pytest.raises(TypeError, match="first argument is the Scenario"):
        plot.plot_plan({"planner": "mp-arm"}, None, ax=ax2d())


@pytest.mark.parametrize("effect", ["ground", "ceiling"])
def test_tau_curve_is_the_model(bridge, effect):
    ax = ax2d()
    art = plot.plot_tau_curve(bridge, effect, ax)
    x, tau = (np.asarray(a, dtype=float) for a in art["model"].get_data())
    assert ax.get_xlabel() == "z / R [-]" and "τ" in ax.get_ylabel()
    r = bridge.vehicle.r
    aero = bridge.aero
    k2 = aero["k2"] * {"cm": 0.01, "m": 1.0, "mm": 0.001}[aero["k2_unit"]]
    checked = 0
    for i in range(0, len(x), 37):
        # x is the distance from the surface over the rotor radius.
        try:
            want = ar.tau_ground(x[i] * r, r) if effect == "ground" else ar.tau_ceiling(x[i] * r, r, k1=aero["k1"], k2=k2)
        except ValueError:
            assert math.isnan(tau[i]), "non-flyable: a gap in the curve"
            continue
        assert tau[i] == pytest.approx(want, rel=1e-12)
        checked += 1
    assert checked > 5
    assert tau[-1] == pytest.approx(1.0, abs=0.02), "far from the surface there is no effect"
    assert art["tau_max"].get_ydata()[0] == aero["tau_max"]


def test_tau_surface_is_3d_with_units(bridge):
    fig = Figure()
    ax = fig.add_subplot(projection="3d")
    art = plot.plot_tau_surface(bridge, ax)
    assert art["surface"].axes is ax
    assert (ax.get_xlabel(), ax.get_ylabel(), ax.get_zlabel()) == ("x [m]", "z [m]", "τ [-]")
    with pytest.raises(TypeError, match="3-D"):
        plot.plot_tau_surface(bridge, ax2d())


@pytest.mark.parametrize("q", [(1.0, 9.5, 0.0, 0.0), (2.0, 7.0, 0.3, -1.2), (-0.5, 10.0, -0.4, 2.5)])
def test_vehicle_is_drawn_to_scale(bridge, q):
    p = bridge.vehicle
    art = plot.draw_vehicle(bridge, q, ax2d(), tau=(1.0, 1.5))
    ee = ar.end_effector(q, p)
    np.testing.assert_allclose(np.asarray(art["end_effector"].get_data()).ravel(), ee, atol=1e-12)
    arm = np.asarray(art["arm"].get_data(), dtype=float).T
    np.testing.assert_allclose(arm[0], q[:2], atol=1e-12)
    assert np.hypot(*(arm[1] - arm[0])) == pytest.approx(p.l_b)
    for disk, centre in zip(art["rotors"], ar.rotor_positions(q, p)):
        d = np.asarray(disk.get_data(), dtype=float).T
        np.testing.assert_allclose(d.mean(axis=0), centre, atol=1e-12)
        assert np.hypot(*(d[1] - d[0])) == pytest.approx(2 * p.r), "rotor disk of diameter 2r"
    body = art["body"].get_xy()[:4]
    sides = np.hypot(*(np.roll(body, -1, axis=0) - body).T)
    np.testing.assert_allclose(sorted(sides), sorted([p.w, p.w, p.h, p.h]))
    # The rotors coloured by tau: the low end and the high end of the range.
    cm = matplotlib.colormaps["jet"]
    assert to_rgba(art["rotors"][0].get_color()) == cm(0.0)
    assert to_rgba(art["rotors"][1].get_color()) == cm(1.0)


def test_snapshot_diagram(bridge, mp_plan):
    r = mp_plan
    ax = ax2d()
    art = plot.plot_plan(bridge, r, ax=ax)
    for k in ("planned_uav", "planned_end_effector", "executed_uav", "executed_end_effector", "limits", "goal", "margins"):
        assert k in art, k
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x [m]", "z [m]")
    light, dark = ar.PLANNER_COLOURS["mp-arm"]
    x, z = art["executed_uav"].get_data()
    np.testing.assert_array_equal(x, r.execution["q1"])
    assert art["executed_uav"].get_color() == dark and art["executed_uav"].get_linestyle() == "-"
    assert art["planned_uav"].get_color() == light and art["planned_uav"].get_linestyle() == "--"
    assert plot.PLANNER_COLOURS is ar.PLANNER_COLOURS
    assert len(art["margins"]) == len(bridge.obstacles)
    # Six snapshots 0, i1..i4, f, evenly spaced over the flight, the last one at its end.
    snaps = art["snapshots"]
    assert [s["label"].get_text() for s in snaps] == list(plot.SNAPSHOT_LABELS)
    idx = plot.snapshot_indices(r.execution)
    assert idx[0] == 0 and idx[-1] == len(r.execution["t"]) - 1
    for s, i in zip(snaps, idx):
        q = [r.execution[k][i] for k in ("q1", "q3", "q5", "q7")]
        np.testing.assert_allclose(np.ravel(s["end_effector"].get_data()), ar.end_effector(q, bridge.vehicle))
    # The first violation marked where it happened.
    v = r.execution["first_violation"]
    assert v is not None, "MP-ARM crashes into the deck here (the test needs a violation)"
    np.testing.assert_allclose(np.ravel(art["violation"].get_data()), v["q"][:2])
    assert to_hex(art["violation"].get_color()) == to_hex("red")
    labels = [t.get_text() for t in art["legend"].get_texts()]
    assert "planned UAV centre" in labels and "executed end effector" in labels
    assert any(l.startswith("first violation") for l in labels)


def test_snapshot_diagram_of_unsolved_and_json_plans(bridge, mp_plan):
    # 10 iterations cannot reach the goal of the bridge: the scene alone.
    u = ar.plan(bridge, planner="mp-arm", iterations=10, seed=1)
    assert not u.solved and u.execution is None
    art = plot.plot_plan(bridge, u, ax=ax2d())
    assert "executed_uav" not in art and "planned_uav" not in art
    assert {"obstacles", "limits", "goal"} <= set(art)
    # A parsed plan.json draws like the Plan it came from.
    art4 = plot.plot_plan(bridge, json.loads(mp_plan.to_json()), ax=ax2d())
    np.testing.assert_array_equal(art4["executed_uav"].get_data()[0], mp_plan.execution["q1"])


def test_joints_planned_against_executed(bridge, mp_plan):
    fig = Figure()
    art = plot.plot_joints(bridge, mp_plan, fig.subplots(4, 1))
    assert [a.get_ylabel() for a in art["axes"]] == ["q1 (x) [m]", "q3 (z) [m]", "q5 (pitch) [rad]", "q7 (arm) [rad]"]
    assert art["axes"][-1].get_xlabel() == "t [s]"
    light, dark = ar.PLANNER_COLOURS["mp-arm"]
    for k in ("q1", "q3", "q5", "q7"):
        np.testing.assert_array_equal(art["executed"][k].get_data()[1], mp_plan.execution[k])
        np.testing.assert_array_equal(art["planned"][k].get_data()[1], mp_plan.reference[k])
        assert art["executed"][k].get_color() == dark and art["planned"][k].get_color() == light
    t = mp_plan.execution["first_violation"]["t"]
    assert len(art["violation"]) == 4 and all(l.get_xdata()[0] == t for l in art["violation"])
    with pytest.raises(ValueError, match="4 axes"):
        plot.plot_joints(bridge, mp_plan, [ax2d()])


def test_flight_altitude_and_clearance(bridge):
    f = ar.fly(bridge, [bridge.start, (1.5, 8.5, 0.0)], durations=[3.0])
    ax = ax2d()
    art = plot.plot_flight(bridge, f, ax)
    assert {"z", "clearance", "clearance_ax", "margin"} <= set(art)
    assert art["margin"].get_ydata()[0] == bridge.safety_margin
    assert (ax.get_xlabel(), art["clearance_ax"].get_ylabel()) == ("t [s]", "clearance [m]")
    assert "margin" not in plot.plot_flight(None, f, ax2d())


def test_tree_over_the_scene(bridge, mp_plan):
    tree = mp_plan.tree
    assert tree.dtype == np.float64 and tree.ndim == 3 and tree.shape[1:] == (2, 3)
    assert tree.shape[0] == mp_plan.planning["nodes"] - 1, "one edge per node but the root"
    np.testing.assert_array_equal(tree[0, 0], bridge.start), "the root is the start"
    # Every child has a parent in the tree (the root aside): the edges form a tree.
    children = {tuple(c) for c in tree[:, 1]}
    assert all(tuple(p) in children or tuple(p) == tuple(bridge.start) for p in tree[:, 0])
    # The chosen waypoints are tree nodes, except those shortcuts made.
    wp = np.asarray(mp_plan.planning["waypoints"])
    off_tree = sum(tuple(w) not in children | {tuple(bridge.start)} for w in wp)
    assert off_tree <= mp_plan.planning["shortcuts"]
    ax = ax2d()
    art = plot.plot_tree(bridge, mp_plan, ax)
    assert isinstance(art["edges"], LineCollection)
    segs = art["edges"].get_segments()
    assert len(segs) == len(tree)
    np.testing.assert_array_equal(segs[5], tree[5, :, :2])
    assert ax.get_xlabel() == "x [m]"
    # A plan read from JSON has no tree.
    back = ar.Plan.from_json(mp_plan.to_json())
    assert back.tree is None
    with pytest.raises(ValueError, match="no tree"):
        plot.plot_tree(bridge, back, ax2d())


def test_weights_figure(bridge):
    plans = {"a": ar.plan(bridge, planner="mp-arm", seed=1, iterations=1000, execute=False)}
    ax = ax2d()
    art = plot.plot_weights(bridge, plans, ax)
    np.testing.assert_array_equal(art["uav"]["a"].get_data()[0], plans["a"].reference["q1"])
    assert "E_UAV" in art["uav"]["a"].get_label() and ax.get_ylabel() == "z [m]"


def test_campaign_box_plots():
    stats = {
        "mp-arm": {"time_s": [0.2, 0.3, 0.4], "cost": [1.0, 2.0, float("nan")]},
        "mp-arm-ada": {"time_s": [3.0, 3.5, 4.0], "cost": [5.0, 6.0, 7.0]},
    }
    fig = Figure()
    art = plot.plot_campaign(None, stats, fig.subplots(1, 3))
    assert art["metrics"] == ["time_s", "cost"], "metrics nobody has are left out"
    assert art["axes"][0].get_ylabel() == "planning time [s]"
    bp = art["boxes"]["time_s"]
    # The median line of each box sits at the median of the data.
    assert [m.get_ydata()[0] for m in bp["medians"]] == [0.3, 3.5]
    assert to_hex(bp["medians"][0].get_color()) == to_hex("red")
    assert to_hex(bp["boxes"][1].get_facecolor()) == ar.PLANNER_COLOURS["mp-arm-ada"][0]
    # NaN dropped: the cost box of MP-ARM has whiskers at 1 and 2.
    whisk = sorted(v for w in art["boxes"]["cost"]["whiskers"][:2] for v in w.get_ydata())
    assert (whisk[0], whisk[-1]) == (1.0, 2.0)
    assert [t.get_text() for t in art["axes"][0].get_xticklabels()] == ["MP-ARM", "ADA"]
    assert not fig.axes[2].get_visible()


def test_animation_frames_follow_the_flight(bridge, mp_plan, tmp_path):
    from matplotlib.animation import PillowWriter

    a = plot.animate_flight(bridge, mp_plan, frames=6)
    ex = mp_plan.execution
    assert a["indices"][0] == 0 and a["indices"][-1] == len(ex["t"]) - 1 and len(a["indices"]) == 6
    cm, norm = matplotlib.colormaps["jet"], matplotlib.colors.Normalize(1.0, 1.5)
    for frame in (2, 5):
        a["update"](frame)
        i = a["indices"][frame]
        d = a["state"]["vehicle"]
        q = [ex[k][i] for k in ("q1", "q3", "q5", "q7")]
        np.testing.assert_allclose(np.ravel(d["end_effector"].get_data()), ar.end_effector(q, bridge.vehicle))
        assert to_rgba(d["rotors"][0].get_color()) == cm(norm(ex["tau_left"][i]))
        assert to_rgba(d["rotors"][1].get_color()) == cm(norm(ex["tau_right"][i]))
        assert f"t = {ex['t'][i]:5.2f} s" in a["ax"].get_title()
    # Only one vehicle on the axes at a time (plus the one at the violation).
    assert len(a["ax"].patches) == len(plot.plot_plan(bridge, mp_plan, ax2d(), snapshots=False)["obstacles"]) * 2 + 1 + 1 + 1
    assert "COLLISION" in a["ax"].get_title(), "the last frame is past the violation"
    a["animation"].save(tmp_path / "f.gif", writer=PillowWriter(fps=5))
    from PIL import Image

    with Image.open(tmp_path / "f.gif") as im:
        assert im.n_frames == 6
