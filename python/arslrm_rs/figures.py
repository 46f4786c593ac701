"""The paper's figures in one command.

    python -m arslrm_rs.figures --out DIR [--runs N] [--seed S] [--perturb K]
                                [--iterations N] [--planners LIST] [--scenario PATH] [--smooth]

plans the scenario (by default the bridge, ``scenarios/bridge.toml``) with
every planner for the seeds S..S+N-1, flies each plan with aerodynamics and
writes into DIR (the plans fly the paper's rest-to-rest edges, a stop at every
waypoint; ``--smooth`` flies the smooth trajectories, ``planner.smooth``), as PNG and SVG (animations as GIF, and MP4 when ffmpeg is on
the PATH):

- ``fig08-tau-curves``: τ against z/R, ground and ceiling effect, model curves;
- ``fig09-tau-map``: the τ-map as a heat map, non-flyable band blank;
- ``fig15-tau-surface``: the τ-map as a 3-D surface;
- ``fig10-weights``: plans of one planner and seed under three (p1, p2);
- ``snapshots-<planner>``: the snapshot diagram (Fig. 16/18/20), seed S;
- ``joints-<planner>``: planned against executed q1, q3, q5, q7 (Fig. 17/19/21);
- ``tree-<planner>``: the planner's tree over the scene;
- ``fig22-campaign``: box plots per planner over the N seeds (and ``campaign.csv``);
- ``flight-<planner>.gif`` (``.mp4``): an animation of the flight;
- ``CAPTIONS.md``: what each file shows and the command that regenerates it.

Every file is written to a temporary name and renamed, so an interrupted run
(Ctrl-C) leaves whole files only. Progress goes to stderr.
"""

from __future__ import annotations

import argparse
import csv
import io
import os
import shlex
import shutil
import sys
import time
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import _core as core
from . import plot

#: Short names accepted by --planners, in the paper's order, and the core's names.
PLANNER_NAMES: Dict[str, str] = {
    "mp-arm": "mp-arm",
    "da": "mp-arm-da",
    "ada": "mp-arm-ada",
    "rada": "mp-arm-rada",
}
#: The paper's figure numbers of the snapshot diagram and the joint plot.
PAPER_FIGURES = {"mp-arm": (16, 17), "mp-arm-da": (18, 19), "mp-arm-ada": (20, 21)}
#: (p1, p2) of the weights figure (Fig. 10): the UAV's energy weighed ten times the arm's
#: cost, both alike, the arm's ten times (the arm's travel is priced at the hover energy
#: of its time at w_max, so the two weigh comparable amounts at p1 = p2).
WEIGHTS: Tuple[Tuple[float, float], ...] = ((10.0, 1.0), (1.0, 1.0), (1.0, 10.0))

EXECUTION_METRICS = ("uav_path_length", "arm_angular_displacement", "energy_uav", "energy_arm")


def _log(msg: str) -> None:
    print(f"[figures] {msg}", file=sys.stderr, flush=True)


def default_scenario() -> Optional[Path]:
    """``scenarios/bridge.toml`` of the working directory, else of the source tree."""
    for base in (Path.cwd(), Path(__file__).resolve().parents[2]):
        p = base / "scenarios" / "bridge.toml"
        if p.is_file():
            return p
    return None


def with_table_values(text: str, table: str, values: Dict[str, float]) -> str:
    """The scenario TOML ``text`` with ``values`` set in its ``[table]`` table
    (existing keys replaced, the table added when missing). The text is the
    form ``Scenario.to_toml()`` writes: one ``key = value`` a line."""
    lines = text.splitlines()
    start = next((i for i, l in enumerate(lines) if l.strip() == f"[{table}]"), None)
    if start is None:
        lines += ["", f"[{table}]"]
        start = len(lines) - 1
    end = next(
        (i for i in range(start + 1, len(lines)) if lines[i].lstrip().startswith("[")), len(lines)
    )
    body = [
        l for l in lines[start + 1 : end] if l.split("=", 1)[0].strip() not in values
    ]
    new = [f"{k} = {float(v)!r}" for k, v in values.items()]
    return "\n".join(lines[: start + 1] + new + body + lines[end:]) + "\n"


def scenario_with_weights(scenario: core.Scenario, p1: float, p2: float) -> core.Scenario:
    """The scenario with cost weights p1, p2 (``[objective] p1``/``p2``), validated."""
    s = core.Scenario.from_toml(
        with_table_values(scenario.to_toml(), "objective", {"p1": p1, "p2": p2}),
        origin=f"{scenario.origin} (p1 = {p1:g}, p2 = {p2:g})",
    )
    if (s.objective["p1"], s.objective["p2"]) != (p1, p2):  # pragma: no cover - a broken rewrite
        raise RuntimeError("could not set p1, p2 in the scenario")
    return s


class Writer:
    """Writes the files of DIR through temporary names and records captions."""

    def __init__(self, out: Path, formats: Sequence[str], command: str) -> None:
        self.out = out
        self.formats = list(formats)
        self.command = command
        self.captions: List[Tuple[List[str], str]] = []
        self.written: List[Path] = []

    def _commit(self, name: str, write: Callable[[Path], None]) -> Path:
        final = self.out / name
        stem, ext = os.path.splitext(name)
        tmp = self.out / f".{stem}.part{ext}"
        try:
            write(tmp)
            os.replace(tmp, final)
        finally:
            if tmp.exists():
                tmp.unlink()
        self.written.append(final)
        return final

    def figure(self, fig: Any, stem: str, caption: str) -> None:
        names = []
        for fmt in self.formats:
            name = f"{stem}.{fmt}"
            self._commit(name, lambda p, fmt=fmt: fig.savefig(p, format=fmt, dpi=110))
            names.append(name)
        self.captions.append((names, caption))
        _log(f"wrote {', '.join(names)}")

    def text(self, name: str, text: str, caption: Optional[str] = None) -> None:
        self._commit(name, lambda p: p.write_text(text))
        if caption is not None:
            self.captions.append(([name], caption))
        _log(f"wrote {name}")

    def animation(self, anim: Any, stem: str, fps: float, caption: str) -> None:
        from matplotlib.animation import FFMpegWriter, PillowWriter

        names = [f"{stem}.gif"]
        self._commit(names[0], lambda p: anim.save(p, writer=PillowWriter(fps=fps)))
        if shutil.which("ffmpeg"):
            names.append(f"{stem}.mp4")
            self._commit(names[1], lambda p: anim.save(p, writer=FFMpegWriter(fps=fps)))
        self.captions.append((names, caption))
        _log(f"wrote {', '.join(names)}")

    def captions_md(self, header: str) -> str:
        out = [header, "", f"Regenerate every file: `{self.command}`", ""]
        for names, caption in self.captions:
            out.append(f"- {', '.join(f'`{n}`' for n in names)}: {caption}")
        return "\n".join(out) + "\n"


def _positive(kind: str) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{kind} must be an integer, not {text!r}") from None
        if v < (0 if kind == "--perturb" or kind == "--seed" else 1):
            lo = "0 or more" if kind in ("--perturb", "--seed") else "1 or more"
            raise argparse.ArgumentTypeError(f"{kind} must be {lo}, not {v}")
        return v

    return parse


def _planners(text: str) -> List[str]:
    out = []
    for name in (t.strip() for t in text.split(",") if t.strip()):
        full = PLANNER_NAMES.get(name, name if name in PLANNER_NAMES.values() else None)
        if full is None:
            raise argparse.ArgumentTypeError(
                f"unknown planner {name!r} (one of {', '.join(PLANNER_NAMES)})"
            )
        if full not in out:
            out.append(full)
    if not out:
        raise argparse.ArgumentTypeError("--planners: name at least one planner")
    return out


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m arslrm_rs.figures",
        description="Plans the scenario with every planner, flies the plans and writes the "
        "paper's figures (Fig. 8, 9, 10, 15, 16-21, 22, the flight videos, the trees) into DIR.",
    )
    p.add_argument("--out", required=True, type=Path, metavar="DIR", help="output directory")
    p.add_argument("--runs", type=_positive("--runs"), default=10, metavar="N",
                   help="seeds per planner of the campaign (Fig. 22), default 10")
    p.add_argument("--seed", type=_positive("--seed"), default=1, metavar="S",
                   help="first seed; the per-planner figures use it (default 1)")
    p.add_argument("--perturb", type=_positive("--perturb"), default=20, metavar="K",
                   help="perturbed worlds per plan for its risk (0: no risk panel), default 20")
    p.add_argument("--iterations", type=_positive("--iterations"), default=None, metavar="N",
                   help="planner iterations (default: the scenario's)")
    p.add_argument("--planners", type=_planners, default=list(PLANNER_NAMES.values()),
                   metavar="LIST", help="comma-separated subset of mp-arm,da,ada,rada (default all)")
    p.add_argument("--scenario", type=Path, default=None, metavar="PATH",
                   help="scenario TOML (default scenarios/bridge.toml)")
    p.add_argument("--frames", type=_positive("--frames"), default=100, metavar="F",
                   help="frames per animation (default 100; the flight is subsampled)")
    p.add_argument("--fps", type=_positive("--fps"), default=10, help="animation frames per second")
    p.add_argument("--no-animation", action="store_true", help="skip the GIF/MP4 animations")
    p.add_argument("--smooth", action="store_true",
                   help="fly the plans' smooth trajectories (planner.smooth) instead of the "
                   "paper's rest-to-rest edges")
    p.add_argument("--formats", default="png,svg", metavar="LIST",
                   help="still formats, comma-separated (default png,svg)")
    return p


def _command(argv: Sequence[str]) -> str:
    return "python -m arslrm_rs.figures " + shlex.join(list(argv))


def _tau_figures(w: Writer, scn: core.Scenario) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4), layout="constrained")
    a, b = fig.subplots(1, 2)
    plot.plot_tau_curve(scn, "ground", a)
    plot.plot_tau_curve(scn, "ceiling", b)
    w.figure(fig, "fig08-tau-curves",
             f"Fig. 8 (a, b): τ against distance over rotor radius z/R (R = {scn.vehicle.r:g} m) "
             "for the ground effect (eq. 8, dotted) and the ceiling effect (eq. 9 with the "
             "scenario's k1, k2, dashed); the grey line is τ = 1, the red one the clamp "
             "aero.tau_max. Model curves only: the paper's measured points are not in the toolkit.")
    fig = Figure(figsize=(10, 6), layout="constrained")
    plot.plot_tau_map(scn, fig.add_subplot(), colorbar=True)
    w.figure(fig, "fig09-tau-map",
             f"Fig. 9 / Fig. 15 seen from the side: the τ-map of {scn.name} (τ at each point "
             "taken as a rotor centre; blue low, red high), blank (white) where non-flyable, "
             "obstacles grey.")
    fig = Figure(figsize=(10, 7), layout="constrained")
    plot.plot_tau_surface(scn, fig.add_subplot(projection="3d"))
    # matplotlib#32272: a surface with left-out cells becomes a ragged
    # Poly3DCollection whose padding is uninitialised memory, projected before
    # it is masked; whatever is in it may overflow the projection's dot
    # product (a warning, now and then, about values never drawn).
    with np.errstate(over="ignore", invalid="ignore"):
        w.figure(fig, "fig15-tau-surface",
                 f"Fig. 15 (Fig. 9 for the bridge): the τ-map of {scn.name} as a 3-D surface over "
                 "(x, z); non-flyable cells are left out.")


def _risk(plan: core.Plan, perturb: int, seed: int) -> float:
    if perturb == 0 or not plan.solved:
        return float("nan")
    return float(plan.risk(runs=perturb, seed=seed)["risk"]["probability"])


def _campaign(
    scn: core.Scenario, planners: List[str], args: argparse.Namespace
) -> Tuple[Dict[str, core.Plan], Dict[str, Dict[str, List[float]]], List[Dict[str, Any]]]:
    first: Dict[str, core.Plan] = {}
    stats: Dict[str, Dict[str, List[float]]] = {p: {} for p in planners}
    rows: List[Dict[str, Any]] = []
    total, done, t0 = len(planners) * args.runs, 0, time.monotonic()
    for planner in planners:
        for seed in range(args.seed, args.seed + args.runs):
            plan = core.plan(scn, planner=planner, seed=seed, iterations=args.iterations)
            if seed == args.seed:
                first[planner] = plan
            ex = plan.execution
            row: Dict[str, Any] = {
                "planner": planner, "seed": seed, "solved": plan.solved,
                "outcome": ex["outcome"] if ex is not None else "unsolved",
                "time_s": plan.planning["time_s"],
                "cost": plan.cost if plan.cost is not None else float("nan"),
            }
            for k in EXECUTION_METRICS:
                row[k] = float(ex[k]) if ex is not None else float("nan")
            row["risk"] = _risk(plan, args.perturb, seed)
            rows.append(row)
            for k, v in row.items():
                if k not in ("planner", "seed", "solved", "outcome"):
                    stats[planner].setdefault(k, []).append(v)
            done += 1
            el = time.monotonic() - t0
            _log(f"{planner} seed {seed}: {row['outcome']}, cost {row['cost']:.1f}, "
                 f"risk {row['risk']:.2f} ({done}/{total}, {el:.0f} s, "
                 f"~{el / done * (total - done):.0f} s left)")
    return first, stats, rows


def _csv(rows: List[Dict[str, Any]]) -> str:
    buf = io.StringIO()
    if rows:
        wr = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        wr.writeheader()
        wr.writerows(rows)
    return buf.getvalue()


def _outcome(plan: core.Plan) -> str:
    ex = plan.execution
    if ex is None:
        return "not solved, nothing flown"
    v = ex["first_violation"]
    if v is None:
        return f"flown collision-free (min clearance {ex['min_clearance']:.3f} m)"
    crash = ex.get("crash") or {}
    return (f"first violation at t = {v['t']:.2f} s ({v.get('obstacle') or 'limits'}, "
            f"{crash.get('kind', '?')} crash, {crash.get('part', '?')}) marked")


def _planner_figures(w: Writer, scn: core.Scenario, plan: core.Plan, args: argparse.Namespace) -> None:
    from matplotlib.figure import Figure

    name = plan.planner
    short = next(k for k, v in PLANNER_NAMES.items() if v == name)
    snap, joints = PAPER_FIGURES.get(name, (None, None))
    ref = lambda n: f"Fig. {n}" if n else "no paper figure (the robust planner is not the paper's)"  # noqa: E731
    fig = Figure(figsize=(12, 7.5), layout="constrained")
    plot.plot_plan(scn, plan, fig.add_subplot())
    w.figure(fig, f"snapshots-{short}",
             f"{ref(snap)}: {name} seed {plan.seed}, snapshot diagram: obstacles, safety margins "
             "(dashed), operational limits (red), planned (light, dashed) and executed (dark, "
             "solid) paths of the UAV centre and the end effector (dotted/thin), the vehicle to "
             "scale at 0, i1..i4, f (evenly spaced in time over the executed flight); "
             + _outcome(plan) + ".")
    fig = Figure(figsize=(9, 9), layout="constrained")
    plot.plot_joints(scn, plan, fig.subplots(4, 1, sharex=True))
    w.figure(fig, f"joints-{short}",
             f"{ref(joints)}: {name} seed {plan.seed}, planned (dashed, light) against executed "
             "(solid, dark) q1, q3, q5, q7 over time; the red line is the first violation.")
    if plan.tree is not None:
        fig = Figure(figsize=(12, 7.5), layout="constrained")
        plot.plot_tree(scn, plan, fig.add_subplot())
        w.figure(fig, f"tree-{short}",
                 f"{name} seed {plan.seed}: the planner's tree ({len(plan.tree)} edges, UAV "
                 "centre of each node) over the scene, the chosen waypoints joined.")
    if not args.no_animation and plan.execution is not None:
        a = plot.animate_flight(scn, plan, frames=args.frames)
        w.animation(a["animation"], f"flight-{short}", args.fps,
                    f"the paper's video of {name} seed {plan.seed}: the flight ({len(a['indices'])} "
                    f"frames evenly spaced over {plan.execution['t'][-1]:.1f} s), the vehicle to "
                    "scale, its rotor disks coloured by the τ each sees.")


def _weights_figure(w: Writer, scn: core.Scenario, planner: str, args: argparse.Namespace) -> None:
    from matplotlib.figure import Figure

    plans = {}
    for p1, p2 in WEIGHTS:
        s = scenario_with_weights(scn, p1, p2)
        _log(f"weights: {planner} p1 = {p1:g}, p2 = {p2:g}")
        plans[f"p1 = {p1:g}, p2 = {p2:g}"] = core.plan(
            s, planner=planner, seed=args.seed, iterations=args.iterations, execute=False
        )
    fig = Figure(figsize=(12, 7.5), layout="constrained")
    plot.plot_weights(scn, plans, fig.add_subplot())
    w.figure(fig, "fig10-weights",
             f"Fig. 10: {planner} seed {args.seed} planned under the cost weights "
             + "; ".join(plans) + ": the UAV-centre path (solid) and the end-effector path "
             "(dotted) of each, with its UAV and arm energy.")


def run(argv: Sequence[str]) -> int:
    args = parser().parse_args(argv)
    formats = [f.strip() for f in args.formats.split(",") if f.strip()]
    bad = [f for f in formats if f not in ("png", "svg", "pdf")]
    if bad or not formats:
        parser().error(f"--formats: png, svg or pdf, not {','.join(bad) or 'nothing'}")
    path = args.scenario or default_scenario()
    if path is None:
        parser().error("no scenarios/bridge.toml here: pass --scenario PATH")
    import matplotlib

    matplotlib.use("Agg")
    scn = core.Scenario.load(path).with_values({"planner.smooth": bool(args.smooth)})
    args.out.mkdir(parents=True, exist_ok=True)
    w = Writer(args.out, formats, _command(argv))
    _log(f"{scn.name} from {path}: planners {', '.join(args.planners)}, seeds "
         f"{args.seed}..{args.seed + args.runs - 1}, risk over {args.perturb} worlds, "
         + ("smooth trajectories" if args.smooth else "the paper's rest-to-rest edges"))
    _tau_figures(w, scn)
    first, stats, rows = _campaign(scn, args.planners, args)
    for planner in args.planners:
        _planner_figures(w, scn, first[planner], args)
    weights_planner = "mp-arm-ada" if "mp-arm-ada" in args.planners else args.planners[0]
    _weights_figure(w, scn, weights_planner, args)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13, 6.5), layout="constrained")
    art = plot.plot_campaign(scn, stats, fig.subplots(2, 4))
    fig.suptitle(f"{scn.name}: {args.runs} seeds from {args.seed} per planner"
                 + (f", risk over {args.perturb} perturbed worlds" if args.perturb else ""))
    w.figure(fig, "fig22-campaign",
             f"Fig. 22: over seeds {args.seed}..{args.seed + args.runs - 1} of each planner, "
             "box plots (median red, box 25-75 %, whiskers to the extremes) of "
             + ", ".join(art["metrics"]) + "; execution metrics of the flight with "
             "aerodynamics (up to a crash); risk = collision probability over "
             f"{args.perturb} perturbed worlds. Per-run values in campaign.csv.")
    w.text("campaign.csv", _csv(rows),
           "one row per planner and seed: outcome, planning time [s], cost, UAV path length [m], "
           "arm displacement [rad], UAV and arm energy [J], risk.")
    shown = Path(path)
    try:  # a path under the working directory is shown relative to it
        shown = shown.resolve().relative_to(Path.cwd().resolve())
    except ValueError:
        pass
    w.text("CAPTIONS.md", w.captions_md(
        f"# Figures of {scn.name} ({shown})\n\nThe plans fly "
        + ("their smooth trajectories (`planner.smooth`)." if args.smooth
           else "the paper's rest-to-rest edges, a stop at every waypoint "
                "(`--smooth` for the smooth trajectories).")))
    _log(f"done: {len(w.written)} files in {args.out}")
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        return run(argv)
    except KeyboardInterrupt:
        print("[figures] interrupted: the files written so far are whole; rerun to finish",
              file=sys.stderr)
        return 130
    except (core.ArslrmError, OSError) as e:
        print(f"[figures] error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
