"""Campaigns (the paper's validation) from Python, locally or on a Dask cluster.

:func:`campaign` plans every (planner, seed) run, flies each plan in the world
with aerodynamics (and, with ``perturb=K``, in K perturbed worlds for its
risk) and aggregates them as ``arslrm campaign`` does. The runs are mapped in
batches over a ``distributed.Client``; every run is a function of
(scenario, planner, seed) only, so the result is the same for any number of
workers, and the same as ``client=False`` (this process, the core's threads)
but for the wall-clock fields (``planning_time_s``, ``total_time_s``).

Needs ``distributed`` (``pip install distributed``) unless ``client=False``.
"""

from __future__ import annotations

import json
import math
import os
import time
import uuid
from dataclasses import dataclass, field
from typing import Any, Iterable

from . import _core

__all__ = ["Campaign", "campaign", "DEFAULT_PLANNERS"]

#: The paper's three planners.
DEFAULT_PLANNERS = ("mp-arm", "da", "ada")


@dataclass
class Campaign:
    """A finished campaign: every run, the per-planner aggregates and its files.

    ``runs`` and ``aggregates`` are the lists of ``campaign.json`` (dicts, SI
    units); ``table`` is what ``arslrm campaign`` prints.
    """

    document: dict[str, Any]
    table: str
    csv: str
    ompl_log: str = field(repr=False)

    @property
    def runs(self) -> list[dict[str, Any]]:
        """One dict per (planner, seed), planner by planner, seeds ascending."""
        return self.document["runs"]

    @property
    def aggregates(self) -> list[dict[str, Any]]:
        """One dict per planner: solved, collision-free, statistics, risk."""
        return self.document["aggregates"]

    def to_json(self) -> str:
        """``campaign.json``."""
        return json.dumps(self.document, indent=2)

    def to_csv(self) -> str:
        """``campaign.csv``: one row per run."""
        return self.csv

    def to_ompl_log(self) -> str:
        """The campaign as an OMPL benchmark log (``ompl_benchmark_statistics.py``)."""
        return self.ompl_log

    def write(self, out_dir: str | os.PathLike[str]) -> list[str]:
        """Writes ``campaign.json``, ``campaign.csv`` and ``campaign.log``
        (OMPL's format) into ``out_dir`` as the CLI does: each to a temporary
        name renamed into place under the directory's lock, so that two
        writers leave one whole set; returns the paths."""
        return _core._write_files(os.fspath(out_dir), [
            ("campaign.json", self.to_json()),
            ("campaign.csv", self.csv),
            ("campaign.log", self.ompl_log),
        ])

    def __repr__(self) -> str:
        d = self.document
        return (f"Campaign(scenario={d['scenario']!r}, planners="
                f"{[a['planner'] for a in self.aggregates]}, runs per planner="
                f"{d['runs_per_planner']}, first seed={d['first_seed']})")


def _from_report(rep: dict[str, str]) -> Campaign:
    return Campaign(document=json.loads(rep["json"]), table=rep["table"],
                    csv=rep["csv"], ompl_log=rep["ompl_log"])


def _run_batch(scenario: _core.Scenario, spec: tuple, jobs: list[tuple[str, int]],
               threads: int | None) -> str:
    """One Dask task: some (planner, seed) runs, made by the core without the GIL."""
    return _core._campaign_batch(scenario, spec, jobs, threads)


def _batches(jobs: list[tuple[str, int]], size: int) -> list[list[tuple[str, int]]]:
    return [jobs[i:i + size] for i in range(0, len(jobs), size)]


def campaign(
    scenario: _core.Scenario,
    runs: int = 10,
    planners: Iterable[str] = DEFAULT_PLANNERS,
    seed: int = 1,
    perturb: int = 0,
    client: Any = None,
    *,
    batch_size: int | None = None,
    threads: int | None = None,
    progress: bool = False,
) -> Campaign:
    """Plans with every planner over seeds ``seed .. seed + runs - 1``, flies
    each plan with aerodynamics (and in ``perturb`` perturbed worlds), and
    aggregates the runs.

    ``planners``: names (``"mp-arm"``, ``"da"``, ``"ada"``, ``"rada"`` or the
    full names), as a list or one comma-separated string.
    ``client``: a ``distributed.Client`` to map the runs over, or a scheduler
    address (``"tcp://host:8786"``, connected for this call); ``None`` starts
    a ``LocalCluster`` (one single-threaded worker process per core) for this
    call; ``False`` runs everything in this process on the core's threads, as
    ``arslrm campaign`` does (no Dask needed).

    The runs go to the workers in batches of ``batch_size`` (default: enough
    for about four batches per worker thread), not one task per run.
    ``threads`` is the core's thread count inside each task (default 1 on a
    cluster, where the parallelism is across tasks; all cores with
    ``client=False``; 0 also means all cores).
    ``progress=True`` shows ``distributed.progress`` (a bar in a terminal, a
    widget in a notebook); the tasks are also on the cluster's dashboard.
    Ctrl-C cancels the tasks not yet started and raises ``KeyboardInterrupt``.
    """
    if isinstance(planners, str):
        planners = [p.strip() for p in planners.split(",")]
    spec = ([str(p) for p in planners], runs, seed, perturb)
    jobs = [tuple(j) for j in _core._campaign_jobs(scenario, spec)]
    if client is False:
        return _from_report(_core._campaign_local(scenario, spec, 0 if threads is None else threads))
    if batch_size is not None and (isinstance(batch_size, bool) or not isinstance(batch_size, int)
                                   or batch_size < 1):
        raise ValueError(f"batch_size: must be an integer of at least 1, got {batch_size!r}")
    task_threads = 1 if threads is None else threads
    try:
        import distributed
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("arslrm_rs.campaign needs dask's `distributed` "
                          "(pip install distributed), or pass client=False") from e
    own = None
    if isinstance(client, str):
        client = own = distributed.Client(client)
    elif client is None:
        cores = os.cpu_count() or 1
        cluster = distributed.LocalCluster(n_workers=cores, threads_per_worker=1,
                                           processes=True, dashboard_address=":0")
        client = own = distributed.Client(cluster)
    elif not hasattr(client, "submit") or not hasattr(client, "nthreads"):
        raise TypeError("client: a distributed.Client, a scheduler address, None (a "
                        f"LocalCluster) or False (this process), got {type(client).__name__}")
    try:
        started = time.time()
        clock = time.perf_counter()
        workers = max(1, sum(client.nthreads().values()))
        size = batch_size or max(1, math.ceil(len(jobs) / (4 * workers)))
        token = uuid.uuid4().hex[:8]
        [scn] = client.scatter([scenario], broadcast=True)
        futures = [
            client.submit(_run_batch, scn, spec, batch, task_threads,
                          key=f"arslrm-campaign-{token}-{i}", pure=False)
            for i, batch in enumerate(_batches(jobs, size))
        ]
        try:
            if progress:
                distributed.progress(futures)
            done = client.gather(futures)
        except KeyboardInterrupt:
            client.cancel(futures)
            raise
        total = time.perf_counter() - clock
        return _from_report(_core._campaign_report(scenario, spec, done, started, total))
    finally:
        if own is not None:
            cluster = own.cluster if isinstance(own.cluster, distributed.LocalCluster) else None
            own.close()
            if cluster is not None:
                cluster.close()

