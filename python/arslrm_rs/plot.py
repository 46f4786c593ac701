"""Matplotlib helpers for arslrm_rs results: the paper's figures.

Conventions of every function here:

- arguments in one order: ``scenario`` first (it gives the scene, the
  vehicle's geometry and the aerodynamic model), then the data (a plan, a
  flight, a configuration, ...), then ``ax=None``, then keyword-only options;
- ``ax`` is optional: by default the current axes (``plt.gca()``; for
  :func:`plot_joints` and :func:`plot_campaign`, which take a sequence of
  axes, new subplots of the current figure);
- the artists drawn are returned in a dict, by name; nothing calls
  ``plt.show()``;
- axes are labelled with their units (``x [m]``, ``t [s]``, ``τ [-]``);
- colours are the core's ``PLANNER_COLOURS`` (planned light, executed dark:
  MP-ARM blue, DA green, ADA orange, RADA purple, as in the paper).

matplotlib is imported inside the functions, so ``import arslrm_rs.plot``
works without it (install the ``plot`` extra: ``pip install arslrm-rs[plot]``).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from ._core import PLANNER_COLOURS, Scenario, end_effector, rotor_positions, tau_ceiling, tau_ground

if TYPE_CHECKING:  # pragma: no cover - typing only
    from matplotlib.axes import Axes

    from ._core import Flight, Plan

__all__ = [
    "PLANNER_COLOURS",
    "SNAPSHOT_LABELS",
    "CAMPAIGN_METRICS",
    "plot_obstacles",
    "plot_tau_curve",
    "plot_tau_map",
    "plot_tau_surface",
    "draw_vehicle",
    "snapshot_indices",
    "plot_plan",
    "plot_tree",
    "plot_joints",
    "plot_flight",
    "plot_weights",
    "plot_campaign",
    "animate_flight",
]

#: Labels of the vehicle snapshots of :func:`plot_plan` (the paper's 0, i1..i4, f).
SNAPSHOT_LABELS = ("0", "i1", "i2", "i3", "i4", "f")

#: Panels of :func:`plot_campaign` (Fig. 22): (key, axis label).
CAMPAIGN_METRICS: Tuple[Tuple[str, str], ...] = (
    ("time_s", "planning time [s]"),
    ("cost", "cost CF [-]"),
    ("uav_path_length", "UAV path length [m]"),
    ("arm_angular_displacement", "arm displacement [rad]"),
    ("energy_uav", "UAV energy [J]"),
    ("energy_arm", "arm energy [J]"),
    ("risk", "risk P(collision) [-]"),
)

_SHORT = {"mp-arm": "MP-ARM", "mp-arm-da": "DA", "mp-arm-ada": "ADA", "mp-arm-rada": "RADA"}


def _short(planner: str) -> str:
    return _SHORT.get(planner, planner)


def _axes(ax: Optional["Axes"]) -> "Axes":
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    return plt.gca()


def _need_scenario(scenario: Any, fn: str) -> None:
    if not isinstance(scenario, Scenario):
        raise TypeError(
            f"{fn}: the first argument is the Scenario (order: scenario, data, ax), "
            f"got {type(scenario).__name__}"
        )


def _finite(a: Any) -> np.ndarray:
    """A float array with every non-finite value replaced by NaN (a gap)."""
    a = np.asarray(a, dtype=float)
    return np.where(np.isfinite(a), a, np.nan)


def _colours(planner: Any) -> Tuple[str, str]:
    return PLANNER_COLOURS.get(str(planner), ("0.6", "0.1"))


def _k2_metres(aero: Mapping[str, Any]) -> float:
    unit = {"m": 1.0, "cm": 0.01, "mm": 0.001}[str(aero.get("k2_unit", "cm"))]
    return float(aero["k2"]) * unit


# ---------------------------------------------------------------- scene


def plot_obstacles(
    scenario: Scenario, ax: Optional["Axes"] = None, *, margin: bool = False, **style: Any
) -> Dict[str, Any]:
    """The obstacles as grey patches and, with ``margin=True``, the safety
    margin as a dashed outline ``scenario.safety_margin`` off each obstacle
    (rounded at the corners, as in Fig. 14b).

    Returns ``{"obstacles": [Polygon, ...], "margins": [patch, ...]}``.
    """
    from matplotlib.patches import FancyBboxPatch, Polygon

    _need_scenario(scenario, "plot_obstacles")
    ax = _axes(ax)
    st = {"facecolor": "0.6", "edgecolor": "0.3", "linewidth": 1.0, "zorder": 3}
    st.update(style)
    out: Dict[str, Any] = {"obstacles": [], "margins": []}
    m = scenario.safety_margin
    for ob in scenario.obstacles:
        poly = np.asarray(ob["polygon"], dtype=float)
        patch = Polygon(poly, closed=True, **st)
        ax.add_patch(patch)
        out["obstacles"].append(patch)
        if margin and m > 0:
            lo, hi = poly.min(axis=0), poly.max(axis=0)
            box = FancyBboxPatch(
                (lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1],
                boxstyle=f"round,pad={m},rounding_size={m}", fill=False,
                edgecolor="black", linestyle="--", linewidth=0.8, zorder=3.5,
            )
            ax.add_patch(box)
            out["margins"].append(box)
    return out


def _limits_box(scenario: Scenario, ax: "Axes") -> Any:
    from matplotlib.patches import Rectangle

    lim = scenario.limits
    (x0, x1), (z0, z1) = lim["x"], lim["z"]
    box = Rectangle(
        (x0, z0), x1 - x0, z1 - z0, fill=False, edgecolor="red", linewidth=1.5, zorder=4,
        label="operational limits",
    )
    ax.add_patch(box)
    return box


def _frame(scenario: Scenario, ax: "Axes", pad: float = 0.5) -> None:
    lim = scenario.limits
    (x0, x1), (z0, z1) = lim["x"], lim["z"]
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(z0 - pad, z1 + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")


# ---------------------------------------------------------------- aerodynamics


def tau_curve(scenario: Scenario, effect: str, ratio: Any) -> np.ndarray:
    """The model τ (eq. 8 ground, eq. 9 ceiling) at distances ``ratio * R``
    from the surface (R = ``scenario.vehicle.r``); NaN where non-flyable."""
    r = scenario.vehicle.r
    aero = scenario.aero
    out = []
    for x in np.asarray(ratio, dtype=float):
        try:
            if effect == "ground":
                out.append(tau_ground(x * r, r))
            elif effect == "ceiling":
                out.append(tau_ceiling(x * r, r, k1=aero["k1"], k2=_k2_metres(aero)))
            else:
                raise ValueError(f"effect: 'ground' or 'ceiling', not {effect!r}")
        except ValueError:
            if effect not in ("ground", "ceiling"):
                raise
            out.append(math.nan)
    return np.asarray(out, dtype=float)


def plot_tau_curve(
    scenario: Scenario,
    effect: str = "ground",
    ax: Optional["Axes"] = None,
    *,
    ratio_max: float = 6.0,
    samples: int = 400,
) -> Dict[str, Any]:
    """τ against distance over rotor radius, z/R (Fig. 8a ground, 8b ceiling).

    The model curve (ground: the classical eq. 8, dotted; ceiling: the fit of
    eq. 9 with the scenario's k1, k2, dashed), τ = 1 (no effect) and, when
    the scenario clamps τ, ``aero.tau_max``. The paper's measured points are
    not part of this toolkit. Returns ``{"model": Line2D, "unity": Line2D,
    ["tau_max": Line2D]}``.
    """
    _need_scenario(scenario, "plot_tau_curve")
    ax = _axes(ax)
    ratio = np.linspace(0.05, ratio_max, samples)
    tau = tau_curve(scenario, effect, ratio)
    style = ":" if effect == "ground" else "--"
    name = "eq. (8)" if effect == "ground" else "eq. (9), k1 = {:g}, k2 = {:g} m".format(
        scenario.aero["k1"], _k2_metres(scenario.aero)
    )
    (model,) = ax.plot(ratio, tau, style, color="black", linewidth=1.8, label=f"model {name}")
    out: Dict[str, Any] = {"model": model}
    out["unity"] = ax.axhline(1.0, color="0.5", linewidth=0.8, label="no effect (τ = 1)")
    tmax = scenario.aero.get("tau_max")
    if tmax is not None and np.isfinite(tmax):
        out["tau_max"] = ax.axhline(
            tmax, color="red", linewidth=0.8, linestyle="-.", label=f"tau_max = {tmax:g}"
        )
    finite = tau[np.isfinite(tau)]
    top = min(float(finite.max()) if finite.size else 2.0, 3.0)
    ax.set_ylim(0.9, max(top, (tmax or 1.0)) * 1.05)
    ax.set_xlim(0, ratio_max)
    ax.set_xlabel("z / R [-]")
    ax.set_ylabel("τ = F3 IAE / F3 OAE [-]")
    ax.set_title(f"{effect} effect (R = {scenario.vehicle.r:g} m)")
    ax.legend(loc="upper right", fontsize="small")
    return out


def _tau_grid(scenario: Scenario, aero: bool) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    m = scenario.tau_map(aero=aero)
    return np.asarray(m["x"]), np.asarray(m["z"]), np.asarray(m["tau"], dtype=float)


def plot_tau_map(
    scenario: Scenario,
    ax: Optional["Axes"] = None,
    *,
    aero: bool = True,
    cmap: str = "jet",
    vmax: Optional[float] = None,
    colorbar: bool = False,
) -> Dict[str, Any]:
    """The τ-map of a scenario as a heat map (Fig. 9/15, seen from the side).

    A pcolormesh of τ at every grid node (as a rotor centre) over the
    operational limits, blue (low) to red (high) as in the paper, blank
    (white) where the point is non-flyable, with the obstacles as grey
    patches. Returns ``{"mesh": QuadMesh, "obstacles": [Polygon, ...],
    ["colorbar": Colorbar]}``.
    """
    import matplotlib

    _need_scenario(scenario, "plot_tau_map")
    ax = _axes(ax)
    x, z, tau = _tau_grid(scenario, aero)
    colours = matplotlib.colormaps[cmap].with_extremes(bad="white")
    mesh = ax.pcolormesh(
        x, z, np.ma.masked_invalid(tau), shading="nearest", cmap=colours, vmin=1.0,
        vmax=vmax, zorder=1, rasterized=True,
    )
    out: Dict[str, Any] = {"mesh": mesh}
    out["obstacles"] = plot_obstacles(scenario, ax)["obstacles"]
    _frame(scenario, ax, pad=0.0)
    ax.set_title(f"{scenario.name}: τ-map (white: non-flyable)")
    if colorbar:
        out["colorbar"] = ax.figure.colorbar(mesh, ax=ax, label="τ [-]")
    return out


def plot_tau_surface(
    scenario: Scenario,
    ax: Optional["Axes"] = None,
    *,
    aero: bool = True,
    cmap: str = "jet",
) -> Dict[str, Any]:
    """The τ-map as a 3-D surface (Fig. 9, Fig. 15): τ over (x, z), the
    non-flyable cells left out (blank). ``ax`` must be a 3-D axes
    (``projection="3d"``); by default one is added to the current figure.
    Returns ``{"surface": Poly3DCollection}``.
    """
    _need_scenario(scenario, "plot_tau_surface")
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.gcf().add_subplot(projection="3d")
    if not hasattr(ax, "plot_surface"):
        raise TypeError("plot_tau_surface needs a 3-D axes (projection='3d')")
    x, z, tau = _tau_grid(scenario, aero)
    xx, zz = np.meshgrid(x, z)
    finite = tau[np.isfinite(tau)]
    vmax = float(finite.max()) if finite.size else 1.0
    surf = ax.plot_surface(
        xx, zz, np.ma.masked_invalid(tau), cmap=cmap, vmin=1.0, vmax=vmax,
        rstride=1, cstride=1, linewidth=0, antialiased=False, rasterized=True,
    )
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_zlabel("τ [-]")
    ax.set_title(f"{scenario.name}: τ-map")
    return {"surface": surf}


# ---------------------------------------------------------------- the vehicle


def _vehicle_geometry(scenario: Scenario, q: Sequence[float]) -> Dict[str, np.ndarray]:
    """Body corners, rotor disks and arm of configuration q (geometry.rs)."""
    p = scenario.vehicle
    q1, q3, q5, q7 = (float(v) for v in q)
    s, c = math.sin(q5), math.cos(q5)
    a1 = np.array([c, -s])  # body axis
    a3 = np.array([s, c])  # thrust axis
    centre = np.array([q1, q3])
    hx, hz = 0.5 * p.w, 0.5 * p.h
    body = np.array([centre + u * a1 + v * a3 for u, v in ((-hx, -hz), (hx, -hz), (hx, hz), (-hx, hz))])
    rl, rr = (np.asarray(r, dtype=float) for r in rotor_positions([q1, q3, q5, q7], p))
    ee = np.asarray(end_effector([q1, q3, q5, q7], p), dtype=float)
    return {
        "centre": centre,
        "body": body,
        "rotors": np.array([rl, rr]),
        "disks": np.array([[r - p.r * a1, r + p.r * a1] for r in (rl, rr)]),
        "masts": np.array([[centre + (-p.d1 if i == 0 else p.d1) * a1, r] for i, r in enumerate((rl, rr))]),
        "end_effector": ee,
    }


def draw_vehicle(
    scenario: Scenario,
    q: Sequence[float],
    ax: Optional["Axes"] = None,
    *,
    colour: str = "0.1",
    alpha: float = 0.25,
    tau: Optional[Tuple[float, float]] = None,
    tau_cmap: str = "jet",
    tau_range: Tuple[float, float] = (1.0, 1.5),
    label: Optional[str] = None,
    zorder: float = 6,
) -> Dict[str, Any]:
    """The vehicle drawn to scale at ``q = (q1, q3, q5, q7)`` (geometry.rs).

    Body box w × h at pitch q5 centred at (q1, q3), the two rotor disks
    (diameter 2r, along the body axis, at the rotor centres of eq. 11), the
    arm of length l_b from the centre at absolute angle q5 + q7 and the end
    effector at its tip. With ``tau = (tau_left, tau_right)`` the rotor disks
    are coloured by τ (``tau_cmap`` over ``tau_range``). ``label`` is written
    next to the body. Returns ``{"body": Polygon, "arm": Line2D,
    "end_effector": Line2D, "rotors": [Line2D, Line2D], ["label": Text]}``;
    the data of ``arm`` ends at the end effector and that of each rotor is
    centred on its rotor.
    """
    import matplotlib
    from matplotlib.patches import Polygon

    _need_scenario(scenario, "draw_vehicle")
    ax = _axes(ax)
    g = _vehicle_geometry(scenario, q)
    out: Dict[str, Any] = {}
    out["body"] = Polygon(g["body"], closed=True, facecolor=colour, edgecolor=colour,
                          alpha=None, linewidth=1.2, zorder=zorder)
    out["body"].set_facecolor(matplotlib.colors.to_rgba(colour, alpha))
    ax.add_patch(out["body"])
    (out["arm"],) = ax.plot(
        [g["centre"][0], g["end_effector"][0]], [g["centre"][1], g["end_effector"][1]], "-",
        color=colour, linewidth=2.2, zorder=zorder, solid_capstyle="round",
    )
    (out["end_effector"],) = ax.plot(
        [g["end_effector"][0]], [g["end_effector"][1]], "o", color=colour, markersize=4,
        zorder=zorder + 0.1,
    )
    norm = matplotlib.colors.Normalize(*tau_range)
    cm = matplotlib.colormaps[tau_cmap]
    out["rotors"] = []
    out["masts"] = []
    for i, disk in enumerate(g["disks"]):
        mast = g["masts"][i]
        (ml,) = ax.plot(mast[:, 0], mast[:, 1], "-", color=colour, linewidth=1.0, zorder=zorder)
        out["masts"].append(ml)
        c = colour if tau is None else cm(norm(float(tau[i])))
        (rl,) = ax.plot(disk[:, 0], disk[:, 1], "-", color=c, linewidth=3.0 if tau is None else 4.5,
                        zorder=zorder + 0.2, solid_capstyle="butt")
        out["rotors"].append(rl)
    if label is not None:
        top = g["body"][2]
        out["label"] = ax.text(top[0] + 0.05, top[1] + 0.12, label, color=colour,
                               fontsize=9, zorder=zorder + 0.3)
    return out


def snapshot_indices(flight: Mapping[str, Any], count: int = len(SNAPSHOT_LABELS)) -> List[int]:
    """The samples of the snapshots 0, i1…i4, f: ``count`` instants evenly
    spaced in time over the executed flight, first and last sample included
    (the same instants as the CLI's ``plan.svg``)."""
    n = len(flight["t"])
    if n == 0:
        return []
    return [((n - 1) * j) // (count - 1) for j in range(count)]


def _q_at(d: Mapping[str, Any], i: int) -> List[float]:
    return [float(d[k][i]) for k in ("q1", "q3", "q5", "q7")]


def _ee_path(scenario: Scenario, d: Mapping[str, Any]) -> Tuple[np.ndarray, np.ndarray]:
    l_b = scenario.vehicle.l_b
    th = np.asarray(d["q5"], dtype=float) + np.asarray(d["q7"], dtype=float)
    return np.asarray(d["q1"]) + l_b * np.cos(th), np.asarray(d["q3"]) - l_b * np.sin(th)


def plot_plan(
    scenario: Scenario,
    plan: "Plan | Mapping[str, Any]",
    ax: Optional["Axes"] = None,
    *,
    snapshots: bool = True,
    legend: bool = True,
) -> Dict[str, Any]:
    """The snapshot diagram of a plan (Fig. 16/18/20): a :class:`arslrm_rs.Plan`
    or a parsed ``plan.json``.

    Obstacles with their safety margins (dashed), operational limits (red),
    goal, planned paths (the reference; pitch 0) light and dashed, executed
    paths (the flight with aerodynamics) dark and solid, for the UAV centre
    and for the end effector; with ``snapshots`` the vehicle drawn to scale
    at the instants 0, i1…i4, f of :func:`snapshot_indices`; the first
    violation (a red cross at the UAV centre, the vehicle drawn in red
    there). Returns the artists by name (``"snapshots"``: the
    :func:`draw_vehicle` dicts).
    """
    _need_scenario(scenario, "plot_plan")
    ax = _axes(ax)
    light, dark = _colours(plan.get("planner"))
    out: Dict[str, Any] = {}
    obs = plot_obstacles(scenario, ax, margin=True)
    out["obstacles"], out["margins"] = obs["obstacles"], obs["margins"]
    if out["margins"]:
        out["margins"][0].set_label("safety margin")
    out["limits"] = _limits_box(scenario, ax)
    goal = scenario.goal
    (out["goal"],) = ax.plot(
        [goal["point"][0]], [goal["point"][1]], "o", color="red", alpha=0.7, zorder=8,
        label="goal (viewing point)",
    )
    ref = plan.get("reference")
    if ref is not None and len(ref["t"]) > 1:
        ex, ez = _ee_path(scenario, ref)
        (out["planned_uav"],) = ax.plot(
            ref["q1"], ref["q3"], "--", color=light, linewidth=2.5, zorder=5,
            label="planned UAV centre",
        )
        (out["planned_end_effector"],) = ax.plot(
            ex, ez, ":", color=light, linewidth=2.0, zorder=5, label="planned end effector"
        )
    exd = plan.get("execution")
    if exd is not None:
        ex, ez = _ee_path(scenario, exd)
        (out["executed_uav"],) = ax.plot(
            exd["q1"], exd["q3"], "-", color=dark, linewidth=2.0, zorder=5,
            label="executed UAV centre",
        )
        (out["executed_end_effector"],) = ax.plot(
            ex, ez, "-", color=dark, linewidth=1.0, zorder=5, label="executed end effector"
        )
        if snapshots:
            out["snapshots"] = [
                draw_vehicle(scenario, _q_at(exd, i), ax, colour=dark, label=lab)
                for lab, i in zip(SNAPSHOT_LABELS, snapshot_indices(exd))
            ]
        v = exd.get("first_violation")
        if v is not None:
            out["violation_vehicle"] = draw_vehicle(
                scenario, v["q"], ax, colour="red", alpha=0.15, zorder=7
            )
            what = v.get("obstacle") or ("limits" if v.get("out_of_limits") else "?")
            (out["violation"],) = ax.plot(
                [v["q"][0]], [v["q"][1]], "x", color="red", markersize=12, mew=2.5, zorder=9,
                label=f"first violation ({what}, t = {v['t']:.2f} s)",
            )
    _frame(scenario, ax)
    ax.set_title(f"{scenario.name}: {_short(str(plan.get('planner', '')))} seed {plan.get('seed', '')}")
    if legend:
        out["legend"] = ax.legend(loc="upper right", fontsize="x-small", framealpha=0.9)
    return out


def plot_tree(
    scenario: Scenario, plan: "Plan", ax: Optional["Axes"] = None, *, max_edges: Optional[int] = None
) -> Dict[str, Any]:
    """The planner's tree over the scene: every edge (parent → child, UAV
    centre (q1, q3)) of ``plan.tree`` as thin lines, the chosen waypoints
    joined on top. Needs a Plan from :func:`arslrm_rs.plan` (a Plan read
    from JSON has no tree: ValueError). Returns ``{"edges": LineCollection,
    "path": Line2D, "obstacles": [...], "limits": Rectangle}``.
    """
    from matplotlib.collections import LineCollection

    _need_scenario(scenario, "plot_tree")
    tree = getattr(plan, "tree", None)
    if tree is None:
        raise ValueError("plot_tree: this plan has no tree (read from JSON?): plan it with arslrm_rs.plan")
    ax = _axes(ax)
    light, dark = _colours(plan.get("planner"))
    edges = np.asarray(tree, dtype=float)
    if max_edges is not None:
        edges = edges[:max_edges]
    out: Dict[str, Any] = {}
    out["obstacles"] = plot_obstacles(scenario, ax, margin=True)["obstacles"]
    out["limits"] = _limits_box(scenario, ax)
    out["edges"] = LineCollection(edges[:, :, :2], colors=light, linewidths=0.5, zorder=4,
                                  label=f"tree ({len(edges)} edges)")
    ax.add_collection(out["edges"])
    wp = np.asarray(plan["planning"]["waypoints"], dtype=float).reshape(-1, 3)
    (out["path"],) = ax.plot(wp[:, 0], wp[:, 1], "o-", color=dark, markersize=3, linewidth=1.5,
                             zorder=5, label="chosen path (waypoints)")
    goal = scenario.goal["point"]
    (out["goal"],) = ax.plot([goal[0]], [goal[1]], "o", color="red", zorder=6, label="goal")
    _frame(scenario, ax)
    ax.set_title(f"{scenario.name}: {_short(str(plan.get('planner', '')))} tree, seed {plan.get('seed', '')}")
    ax.legend(loc="upper right", fontsize="x-small")
    return out


JOINTS = (("q1", "q1 (x) [m]"), ("q3", "q3 (z) [m]"), ("q5", "q5 (pitch) [rad]"), ("q7", "q7 (arm) [rad]"))


def plot_joints(
    scenario: Scenario,
    plan: "Plan | Mapping[str, Any]",
    ax: Optional[Sequence["Axes"]] = None,
) -> Dict[str, Any]:
    """Planned (dashed, light) against executed (solid, dark) q1, q3, q5, q7
    over time (Fig. 17/19/21), the collision instant (first violation) as a
    red vertical line. ``ax``: four axes (default: a 4 × 1 grid in the
    current figure). Returns ``{"axes": [...], "planned": {q: Line2D},
    "executed": {q: Line2D}, ["violation": [Line2D x4]]}``.
    """
    _need_scenario(scenario, "plot_joints")
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.gcf().subplots(4, 1, sharex=True)
    axes = list(np.ravel(ax))
    if len(axes) != 4:
        raise ValueError(f"plot_joints needs 4 axes, got {len(axes)}")
    light, dark = _colours(plan.get("planner"))
    out: Dict[str, Any] = {"axes": axes, "planned": {}, "executed": {}}
    ref, exd = plan.get("reference"), plan.get("execution")
    for a, (k, lab) in zip(axes, JOINTS):
        if ref is not None and len(ref["t"]) > 1:
            (out["planned"][k],) = a.plot(ref["t"], ref[k], "--", color=light, linewidth=2.0,
                                          label="planned")
        if exd is not None:
            (out["executed"][k],) = a.plot(exd["t"], exd[k], "-", color=dark, linewidth=1.3,
                                           label="executed")
        a.set_ylabel(lab)
        a.grid(True, linewidth=0.3)
    v = exd.get("first_violation") if exd is not None else None
    if v is not None:
        out["violation"] = [a.axvline(v["t"], color="red", linewidth=1.0) for a in axes]
        out["violation"][0].set_label(f"first violation t = {v['t']:.2f} s")
    axes[-1].set_xlabel("t [s]")
    if out["planned"] or out["executed"]:
        axes[0].legend(loc="best", fontsize="x-small")
    axes[0].set_title(f"{scenario.name}: {_short(str(plan.get('planner', '')))} seed {plan.get('seed', '')}")
    return out


def plot_flight(
    scenario: Optional[Scenario],
    flight: "Flight | Mapping[str, Any]",
    ax: Optional["Axes"] = None,
    *,
    margin: Optional[float] = None,
) -> Dict[str, Any]:
    """Altitude z (q3) against time, with the clearance on a twin axis.

    ``flight`` is a :class:`arslrm_rs.Flight` from :func:`arslrm_rs.fly` or
    the ``execution`` of a :class:`arslrm_rs.Plan`. The safety margin
    (``margin``, default ``scenario.safety_margin``; ``scenario`` may be
    None) is drawn on the clearance axis. Returns ``{"z": Line2D,
    "clearance": Line2D, "clearance_ax": Axes, ["margin": Line2D]}``.
    """
    if scenario is not None:
        _need_scenario(scenario, "plot_flight")
        if margin is None:
            margin = scenario.safety_margin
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


def plot_weights(
    scenario: Scenario,
    plans: Mapping[str, "Plan | Mapping[str, Any]"],
    ax: Optional["Axes"] = None,
) -> Dict[str, Any]:
    """The effect of the cost weights p1, p2 on a plan (Fig. 10): the planned
    UAV-centre (solid) and end-effector (dotted) paths of several plans of
    one scenario, ``plans`` keyed by a label (e.g. ``"p1 = 10, p2 = 1"``),
    each with its UAV and arm energy in the legend. Returns ``{"uav":
    {label: Line2D}, "end_effector": {label: Line2D}, "obstacles": [...]}``.
    """
    _need_scenario(scenario, "plot_weights")
    ax = _axes(ax)
    out: Dict[str, Any] = {"uav": {}, "end_effector": {}}
    out["obstacles"] = plot_obstacles(scenario, ax, margin=True)["obstacles"]
    out["limits"] = _limits_box(scenario, ax)
    for i, (label, p) in enumerate(plans.items()):
        ref = p.get("reference")
        if ref is None or len(ref["t"]) < 2:
            continue
        pl = p["planning"]
        colour = f"C{i}"
        (out["uav"][label],) = ax.plot(
            ref["q1"], ref["q3"], "-", color=colour, linewidth=2.0, zorder=5,
            label=f"{label}: E_UAV = {pl['e_uav']:.0f} J, E_arm = {pl['e_arm']:.1f} J",
        )
        ex, ez = _ee_path(scenario, ref)
        (out["end_effector"][label],) = ax.plot(ex, ez, ":", color=colour, linewidth=1.8, zorder=5)
    goal = scenario.goal["point"]
    (out["goal"],) = ax.plot([goal[0]], [goal[1]], "o", color="red", zorder=6)
    _frame(scenario, ax)
    ax.set_title(f"{scenario.name}: cost weights (UAV solid, end effector dotted)")
    ax.legend(loc="upper right", fontsize="x-small")
    return out


def plot_campaign(
    scenario: Optional[Scenario],
    stats: Mapping[str, Mapping[str, Sequence[float]]],
    ax: Optional[Sequence["Axes"]] = None,
    *,
    metrics: Sequence[Tuple[str, str]] = CAMPAIGN_METRICS,
) -> Dict[str, Any]:
    """Campaign statistics as box plots per planner (Fig. 22): one panel per
    metric (``metrics``: (key, axis label with unit)), one box per planner
    coloured with its executed colour, the median in red, whiskers to the
    extreme values (as the paper's). ``stats[planner][key]`` is the list of
    values over the seeds (NaNs dropped; a metric nobody has is left out).
    Returns ``{"axes": [...], "boxes": {key: dict of boxplot artists},
    "metrics": [key, ...]}``.
    """
    planners = list(stats)
    metrics = [m for m in metrics if any(len(_clean(stats[p].get(m[0], []))) for p in planners)]
    if ax is None:
        import matplotlib.pyplot as plt

        cols = min(4, max(1, len(metrics)))
        rows = max(1, math.ceil(len(metrics) / cols))
        ax = np.ravel(plt.gcf().subplots(rows, cols, squeeze=False))
    axes = list(np.ravel(ax))
    if len(axes) < len(metrics):
        raise ValueError(f"plot_campaign needs {len(metrics)} axes, got {len(axes)}")
    out: Dict[str, Any] = {"axes": axes[: len(metrics)], "boxes": {}, "metrics": [m[0] for m in metrics]}
    names = [_short(p) for p in planners]
    for a, (key, label) in zip(axes, metrics):
        data = [_clean(stats[p].get(key, [])) for p in planners]
        bp = a.boxplot(data, whis=(0, 100), patch_artist=True,
                       medianprops={"color": "red", "linewidth": 1.5})
        a.set_xticks(range(1, len(names) + 1), names)
        for patch, p in zip(bp["boxes"], planners):
            light, dark = _colours(p)
            patch.set_facecolor(light)
            patch.set_edgecolor(dark)
        a.set_ylabel(label)
        a.grid(True, axis="y", linewidth=0.3)
        out["boxes"][key] = bp
    for a in axes[len(metrics):]:
        a.set_visible(False)
    return out


def _clean(values: Sequence[float]) -> np.ndarray:
    a = np.asarray([v for v in values if v is not None], dtype=float)
    return a[np.isfinite(a)]


# ---------------------------------------------------------------- animation


def animate_flight(
    scenario: Scenario,
    plan: "Plan | Mapping[str, Any]",
    fig: Any = None,
    *,
    frames: int = 120,
    interval_ms: float = 80.0,
    tau_range: Tuple[float, float] = (1.0, 1.5),
) -> Dict[str, Any]:
    """An animation of a plan's flight (the paper's videos): the scene and
    the planned and executed paths, the vehicle drawn to scale moving along
    the execution with its rotor disks coloured by the τ each rotor sees
    (``tau_left``/``tau_right``, colour bar), the time and τ in the title,
    the first violation marked once reached. ``frames`` samples evenly
    spaced in time (the last one included). Save with
    ``anim.save(path, writer=PillowWriter(fps=...))``.

    Returns ``{"animation": FuncAnimation, "figure": Figure, "ax": Axes,
    "indices": [sample per frame], "update": the frame function, "state":
    {"vehicle": the draw_vehicle dict of the frame drawn last}}``.
    """
    import matplotlib
    from matplotlib.animation import FuncAnimation

    _need_scenario(scenario, "animate_flight")
    exd = plan.get("execution")
    if exd is None or len(exd["t"]) == 0:
        raise ValueError("animate_flight: the plan has no execution")
    if fig is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(8, 5.2), dpi=90)
    ax = fig.add_subplot()
    base = plot_plan(scenario, plan, ax, snapshots=False, legend=False)
    n = len(exd["t"])
    idx = sorted({round(i) for i in np.linspace(0, n - 1, max(2, min(frames, n)))})
    sm = matplotlib.cm.ScalarMappable(norm=matplotlib.colors.Normalize(*tau_range), cmap="jet")
    fig.colorbar(sm, ax=ax, label="rotor τ [-]", shrink=0.8)
    state: Dict[str, Any] = {"vehicle": None}
    planner = _short(str(plan.get("planner", "")))
    v = exd.get("first_violation")

    def update(frame: int) -> list:
        i = idx[frame]
        if state["vehicle"] is not None:
            d = state["vehicle"]
            for a in [d["body"], d["arm"], d["end_effector"], *d["rotors"], *d["masts"]]:
                a.remove()
        tl, tr = float(exd["tau_left"][i]), float(exd["tau_right"][i])
        state["vehicle"] = draw_vehicle(
            scenario, _q_at(exd, i), ax, colour=_colours(plan.get("planner"))[1],
            tau=(tl, tr), tau_range=tau_range, zorder=10,
        )
        t = float(exd["t"][i])
        hit = v is not None and t >= v["t"]
        if "violation" in base:
            base["violation"].set_visible(hit)
        ax.set_title(
            f"{scenario.name}: {planner}, t = {t:5.2f} s, τ L/R = {tl:.2f}/{tr:.2f}"
            + ("  COLLISION" if hit else "")
        )
        d = state["vehicle"]
        return [d["body"], d["arm"], d["end_effector"], *d["rotors"], *d["masts"]]

    update(0)
    anim = FuncAnimation(fig, update, frames=len(idx), interval=interval_ms, blit=False)
    return {"animation": anim, "ax": ax, "indices": idx, "update": update, "state": state,
            "figure": fig}
