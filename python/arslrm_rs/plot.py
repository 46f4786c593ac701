"""Matplotlib helpers for arslrm_rs results.

Every function draws into ``ax`` (by default the current axes,
``matplotlib.pyplot.gca()``), returns the artists it made in a dict and never
calls ``plt.show()``. matplotlib is imported inside the functions, so
``import arslrm_rs.plot`` works without it (install the ``plot`` extra:
``pip install arslrm-rs[plot]``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Dict, Mapping, Optional

import numpy as np

from ._core import PLANNER_COLOURS

if TYPE_CHECKING:  # pragma: no cover - typing only
    from matplotlib.axes import Axes

    from ._core import Flight, Plan, Scenario

__all__ = ["PLANNER_COLOURS", "plot_tau_map", "plot_plan", "plot_flight", "plot_obstacles"]


def _axes(ax: Optional["Axes"]) -> "Axes":
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    return plt.gca()


def _finite(a: Any) -> np.ndarray:
    """A float array with every non-finite value replaced by NaN (a gap)."""
    a = np.asarray(a, dtype=float)
    return np.where(np.isfinite(a), a, np.nan)


def plot_obstacles(scenario: "Scenario", ax: Optional["Axes"] = None, **kwargs: Any) -> list:
    """Draws the scenario's obstacles as grey patches; returns the patches."""
    from matplotlib.patches import Polygon

    ax = _axes(ax)
    style = {"facecolor": "0.6", "edgecolor": "0.3", "linewidth": 1.0, "zorder": 3}
    style.update(kwargs)
    patches = []
    for ob in scenario.obstacles:
        patch = Polygon(np.asarray(ob["polygon"], dtype=float), closed=True, **style)
        ax.add_patch(patch)
        patches.append(patch)
    return patches


def _limits_box(scenario: "Scenario", ax: "Axes") -> Any:
    from matplotlib.patches import Rectangle

    lim = scenario.limits
    (x0, x1), (z0, z1) = lim["x"], lim["z"]
    box = Rectangle(
        (x0, z0), x1 - x0, z1 - z0, fill=False, edgecolor="red", linewidth=1.5, zorder=4
    )
    ax.add_patch(box)
    return box


def _frame(scenario: "Scenario", ax: "Axes", pad: float = 0.5) -> None:
    lim = scenario.limits
    (x0, x1), (z0, z1) = lim["x"], lim["z"]
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(z0 - pad, z1 + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")


def plot_tau_map(
    scenario: "Scenario",
    ax: Optional["Axes"] = None,
    *,
    aero: bool = True,
    cmap: str = "viridis",
    vmax: Optional[float] = None,
) -> Dict[str, Any]:
    """The tau-map of a scenario (Fig. 15 of the paper).

    A pcolormesh of tau at every grid node (as a rotor centre) over the
    operational limits, white where the point is non-flyable, with the
    obstacles as grey patches. Returns ``{"mesh": QuadMesh, "obstacles":
    [Polygon, ...]}``; pass ``result["mesh"]`` to ``fig.colorbar``.
    """
    import matplotlib

    ax = _axes(ax)
    m = scenario.tau_map(aero=aero)
    tau = np.ma.masked_invalid(m["tau"])
    colours = matplotlib.colormaps[cmap].with_extremes(bad="white")
    mesh = ax.pcolormesh(
        m["x"], m["z"], tau, shading="nearest", cmap=colours, vmin=1.0, vmax=vmax, zorder=1
    )
    patches = plot_obstacles(scenario, ax)
    _frame(scenario, ax, pad=0.0)
    ax.set_title(f"{scenario.name}: tau-map")
    return {"mesh": mesh, "obstacles": patches}


def _end_effector_path(
    q1: np.ndarray, q3: np.ndarray, q5: np.ndarray, q7: np.ndarray, l_b: float
) -> tuple:
    th = np.asarray(q5, dtype=float) + np.asarray(q7, dtype=float)
    return np.asarray(q1) + l_b * np.cos(th), np.asarray(q3) - l_b * np.sin(th)


def plot_plan(
    result: "Plan | Mapping[str, Any]", scenario: "Scenario", ax: Optional["Axes"] = None
) -> Dict[str, Any]:
    """A plan in its scene (Fig. 16-21): a :class:`arslrm_rs.Plan` or a parsed ``plan.json``.

    The colours are the core's (``arslrm_rs.PLANNER_COLOURS``).

    Planned paths (the reference; pitch 0) dashed and light, executed paths
    (the flight with aerodynamics, when the plan was executed) solid and dark,
    for the UAV centre and the end effector; obstacles, operational limits,
    goal, and the first violation if any. Returns the artists by name.
    """
    ax = _axes(ax)
    light, dark = PLANNER_COLOURS.get(str(result.get("planner")), ("0.6", "0.1"))
    l_b = scenario.vehicle.l_b
    out: Dict[str, Any] = {}
    out["obstacles"] = plot_obstacles(scenario, ax)
    out["limits"] = _limits_box(scenario, ax)
    goal = scenario.goal
    (out["goal"],) = ax.plot(
        [goal["point"][0]], [goal["point"][1]], "o", color="red", alpha=0.7, zorder=6,
        label="goal",
    )
    ref = result.get("reference")
    if ref is not None and len(ref["t"]) > 1:
        ex, ez = _end_effector_path(ref["q1"], ref["q3"], ref["q5"], ref["q7"], l_b)
        (out["planned_uav"],) = ax.plot(
            ref["q1"], ref["q3"], "--", color=light, linewidth=2.5, zorder=5,
            label="planned UAV",
        )
        (out["planned_end_effector"],) = ax.plot(
            ex, ez, ":", color=light, linewidth=2.0, zorder=5, label="planned end effector"
        )
    ex_d = result.get("execution")
    if ex_d is not None:
        ex, ez = _end_effector_path(ex_d["q1"], ex_d["q3"], ex_d["q5"], ex_d["q7"], l_b)
        (out["executed_uav"],) = ax.plot(
            ex_d["q1"], ex_d["q3"], "-", color=dark, linewidth=2.0, zorder=5,
            label="executed UAV",
        )
        (out["executed_end_effector"],) = ax.plot(
            ex, ez, "-", color=dark, linewidth=1.2, zorder=5, label="executed end effector"
        )
        v = ex_d.get("first_violation")
        if v is not None:
            (out["violation"],) = ax.plot(
                [v["q"][0]], [v["q"][1]], "x", color="red", markersize=12, mew=2.5, zorder=7,
                label="first violation",
            )
    _frame(scenario, ax)
    ax.set_title(f"{scenario.name}: {result.get('planner', '')} seed {result.get('seed', '')}")
    return out


def plot_flight(
    flight: "Flight | Mapping[str, Any]",
    ax: Optional["Axes"] = None,
    *,
    margin: Optional[float] = None,
) -> Dict[str, Any]:
    """Altitude z (q3) against time, with the clearance on a twin axis.

    ``flight`` is a :class:`arslrm_rs.Flight` from :func:`arslrm_rs.fly` or
    the ``execution`` of a :class:`arslrm_rs.Plan`. ``margin`` (e.g.
    ``scenario.safety_margin``) draws the safety margin on the clearance axis.
    Returns ``{"z": Line2D, "clearance": Line2D, "clearance_ax": Axes,
    ["margin": Line2D]}``.
    """
    ax = _axes(ax)
    t = np.asarray(flight["t"], dtype=float)
    (z,) = ax.plot(t, flight["q3"], color="C0", label="z (q3)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("z [m]", color="C0")
    cax = ax.twinx()
    (c,) = cax.plot(t, _finite(flight["clearance"]), color="C1", label="clearance")
    cax.set_ylabel("clearance [m]", color="C1")
    out: Dict[str, Any] = {"z": z, "clearance": c, "clearance_ax": cax}
    if margin is not None:
        out["margin"] = cax.axhline(margin, color="C1", linestyle="--", linewidth=0.8)
    outcome = flight.get("outcome")
    if outcome is not None:
        ax.set_title(f"flight: {outcome}")
    return out

