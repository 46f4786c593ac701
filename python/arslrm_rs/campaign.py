"""Campaigns (the paper's validation) from Python: here, on an executor or on a Dask cluster.

:func:`campaign` plans every (planner, seed) run, flies each plan in the world
with aerodynamics (and, with ``perturb=K``, in K perturbed worlds for its
risk) and aggregates them as ``arslrm campaign`` does. Every run is a
function of (scenario, planner, seed) only, so the result is the same
wherever the runs are made and however they are batched, but for the
wall-clock fields (``planning_time_s``, ``total_time_s``, ``started_unix_s``):

* ``client=None`` (the default): in this process, on the core's threads, as
  ``arslrm campaign`` does (``client=False`` is the same, its old spelling);
* ``client=<distributed.Client>`` (or a scheduler address): the runs are
  mapped in batches over the cluster's workers. Nothing is sent to the
  workers at call time (each task carries the scenario's TOML text), and the
  batches depend on the number of runs only, so a cluster that starts with
  no worker and adapts (``cluster.adapt(minimum=0, ...)``) works, and a
  worker that dies only costs its batch, which the scheduler (or, after
  ``retries``, this function) runs again;
* ``client=<executor>``: anything with ``submit(fn, *args)`` returning
  futures with ``.result()`` — ``concurrent.futures.ProcessPoolExecutor`` /
  ``ThreadPoolExecutor``, submitit's ``AutoExecutor``, ...

``checkpoint="runs.jsonl"`` streams each finished batch's runs to a JSON-lines
file (one line per (planner, seed) run, fsync'ed per batch), and
``resume=True`` continues an interrupted campaign from it: the runs already
there are not made again, and the result equals an uninterrupted campaign's.
``Campaign.to_pandas()`` gives the runs as a DataFrame.

Needs ``distributed`` (``pip install distributed``) only with a Dask client,
``pandas`` only for :meth:`Campaign.to_pandas`.
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import json
import math
import operator
import os
import sys
import threading
import time
import uuid
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Iterable, List, Optional, Tuple, Union

from . import _core

__all__ = ["Campaign", "CheckpointError", "campaign", "DEFAULT_PLANNERS", "default_batch_size"]

#: The paper's three planners.
DEFAULT_PLANNERS = ("mp-arm", "da", "ada")

#: Most (planner, seed) runs in one batch by default.
MAX_BATCH = 16
#: Batches a campaign is cut into by default, when it has enough runs.
TARGET_BATCHES = 32
#: Most core threads in one call (the core's ``MAX_THREADS``).
MAX_THREADS = 256
#: The checkpoint format's version (the header's ``arslrm_campaign_checkpoint``).
CHECKPOINT_VERSION = 1

Job = Tuple[str, int]
PathLike = Union[str, "os.PathLike[str]"]


class CheckpointError(ValueError):
    """A checkpoint file is of another campaign, is not a checkpoint, or is in use."""


@dataclass
class Campaign:
    """A finished campaign: every run, the per-planner aggregates and its files.

    ``runs`` and ``aggregates`` are the lists of ``campaign.json`` (dicts, SI
    units); ``table`` is what ``arslrm campaign`` prints. Pickles.
    """

    document: dict[str, Any]
    table: str
    csv: str
    ompl_log: str = field(repr=False)

    @property
    def runs(self) -> list[dict[str, Any]]:
        """One dict per (planner, trajectory, seed): planner by planner, then
        trajectory, seeds ascending (the rows of ``campaign.csv``)."""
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

    def to_pandas(self) -> Any:
        """The runs as a ``pandas.DataFrame``: one row per entry of
        :attr:`runs` (as ``campaign.csv``), one column per field of a run
        (``planner``, ``seed``, ``trajectory``, ``solved``, ``cost``,
        ``collided``, ``risk``, ...: the columns of ``campaign.csv``, in its
        order; SI units, None/NaN where a run has no value). Needs pandas (``pip install pandas``)."""
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError("Campaign.to_pandas() needs pandas: pip install pandas") from e
        runs = self.runs
        # The columns of campaign.csv, in its order, then any other field.
        header = self.csv.split("\n", 1)[0].split(",") if self.csv else []
        keys = {k for r in runs for k in r}
        columns = [c for c in header if c in keys]
        columns += sorted(keys - set(columns))
        return pd.DataFrame.from_records(runs, columns=columns)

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


# --- the task -----------------------------------------------------------------

# Scenarios a worker has read, by (TOML digest, origin): a worker rebuilds
# the scenario of a campaign once, not once per batch.
_SCENARIOS: Dict[Tuple[str, str], _core.Scenario] = {}
_SCENARIOS_LOCK = threading.Lock()


def _scenario_of(toml: str, origin: str) -> _core.Scenario:
    key = (hashlib.sha256(toml.encode()).hexdigest(), origin)
    with _SCENARIOS_LOCK:
        scn = _SCENARIOS.get(key)
    if scn is None:
        scn = _core._scenario_from_toml(toml, origin)
        with _SCENARIOS_LOCK:
            if len(_SCENARIOS) >= 8:
                _SCENARIOS.clear()
            _SCENARIOS[key] = scn
    return scn


def _run_batch(toml: str, origin: str, spec: tuple, jobs: List[Job],
               threads: Optional[int], stop: Any = None) -> str:
    """One task: some (planner, seed) runs of the campaign whose scenario is
    ``toml``, made by the core without the GIL; their rows as a JSON array.
    ``stop`` (a ``threading.Event``, in this process only) cancels it."""
    scn = _scenario_of(toml, origin)
    jobs = [(str(p), int(s)) for p, s in jobs]
    if stop is None:
        return _core._campaign_batch(scn, spec, jobs, threads)
    return _core._campaign_batch(scn, spec, jobs, threads, stop)


def default_batch_size(runs: int) -> int:
    """The runs per batch of a campaign of ``runs`` (planner, seed) runs:
    about :data:`TARGET_BATCHES` batches, at most :data:`MAX_BATCH` runs each.
    A function of the work only, not of the workers present."""
    return max(1, min(MAX_BATCH, math.ceil(runs / TARGET_BATCHES)))


def _count(v: Any, name: str, lo: int, hi: int, note: str = "") -> int:
    """``v`` as an integer in [lo, hi], else a ValueError naming ``name``."""
    try:
        n = operator.index(v) if not isinstance(v, bool) else None
    except TypeError:
        n = None
    if n is None or not lo <= n <= hi:
        raise ValueError(f"{name}: must be in [{lo}, {hi}]{note}, got {v!r}")
    return n


def _batches(jobs: List[Job], size: int) -> List[List[Job]]:
    return [jobs[i:i + size] for i in range(0, len(jobs), size)]


# --- the checkpoint -------------------------------------------------------------

def _digest(toml: str) -> str:
    return hashlib.sha256(toml.encode()).hexdigest()


def _header(scenario: _core.Scenario, toml: str, spec: tuple, started: float) -> dict:
    planners, runs, seed, perturb = spec
    return {
        "arslrm_campaign_checkpoint": CHECKPOINT_VERSION,
        "arslrm_rs": _core.__version__,
        "scenario": scenario.name,
        "scenario_sha256": _digest(toml),
        "planners": list(planners),
        "runs": runs,
        "seed": seed,
        "perturb": perturb,
        "started_unix_s": started,
    }


#: The header fields a resume must match, and how they are named in an error.
_SAME = (("arslrm_campaign_checkpoint", "format"), ("arslrm_rs", "arslrm_rs version"),
         ("scenario_sha256", "scenario"), ("planners", "planners"), ("runs", "runs"),
         ("seed", "seed"), ("perturb", "perturb"))


def _check_header(path: str, there: dict, here: dict) -> None:
    diffs = []
    for key, name in _SAME:
        a, b = there.get(key), here[key]
        if a == b:
            continue
        if key == "scenario_sha256":
            diffs.append(f"scenario {there.get('scenario')!r} (sha256 {str(a)[:12]}) there, "
                         f"{here['scenario']!r} (sha256 {str(b)[:12]}) here")
        else:
            diffs.append(f"{name} {a!r} there, {b!r} here")
    if diffs:
        raise CheckpointError(
            f"checkpoint {path} is of another campaign ({'; '.join(diffs)}): resume it with "
            "the same scenario and runs/planners/seed/perturb, or pass another checkpoint path "
            "(or remove the file) to start over")


class _Checkpoint:
    """The JSON-lines file of a campaign's finished runs: a header line, then
    one line ``{"planner", "seed", "rows"}`` per (planner, seed) run, ``rows``
    being the run's records as the core returns them (one per trajectory)."""

    def __init__(self, path: str, header: dict, jobs: List[Job], resume: bool):
        self.path = path
        self.done: Dict[Job, list] = {}
        self.header = header
        wanted = set(jobs)
        exists = os.path.exists(path) and os.path.getsize(path) > 0
        if exists and not resume:
            raise CheckpointError(
                f"checkpoint {path} exists: pass resume=True to continue that campaign, "
                "or another path (or remove the file) to start over")
        self.file = open(path, "r+b" if exists else "wb")
        try:
            self._lock()
            keep = self._read(wanted) if exists else 0
            if keep == 0:
                self.file.seek(0)
                self.file.truncate()
                self._append([header])
            else:
                # A partial last line (a crash mid-write) goes: its runs are made again.
                self.file.truncate(keep)
                self.file.seek(keep)
        except BaseException:
            self.file.close()
            raise

    def _lock(self) -> None:
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX
            return
        try:
            fcntl.flock(self.file.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            raise CheckpointError(f"checkpoint {self.path} is in use by another campaign") from e

    def _read(self, wanted: set) -> int:
        """Reads the runs there; the length of the file's good part (0: no header)."""
        data = self.file.read()
        lines = data.split(b"\n")
        # The text after the last newline is a partial line; so is a last
        # line that does not read (a crash mid-write, or its zero fill).
        good = 0
        header = None
        for i, line in enumerate(lines[:-1]):
            try:
                rec = json.loads(line)
                if not isinstance(rec, dict):
                    raise ValueError("not an object")
            except ValueError as e:
                if i == len(lines) - 2:
                    break
                raise CheckpointError(
                    f"checkpoint {self.path}, line {i + 1} does not read ({e}): "
                    "not a campaign checkpoint, or damaged") from None
            if header is None:
                if "arslrm_campaign_checkpoint" not in rec:
                    raise CheckpointError(f"checkpoint {self.path} is not a campaign checkpoint "
                                          "(its first line is not a checkpoint header)")
                _check_header(self.path, rec, self.header)
                header = rec
                self.header = dict(self.header, started_unix_s=rec.get("started_unix_s",
                                                                       self.header["started_unix_s"]))
            else:
                try:
                    job = (str(rec["planner"]), int(rec["seed"]))
                    rows = list(rec["rows"])
                except (KeyError, TypeError, ValueError):
                    raise CheckpointError(f"checkpoint {self.path}, line {i + 1} is not a run "
                                          "(planner, seed, rows)") from None
                if job not in wanted:
                    raise CheckpointError(f"checkpoint {self.path}, line {i + 1}: {job[0]} seed "
                                          f"{job[1]} is not a run of this campaign")
                self.done.setdefault(job, rows)
            good += len(line) + 1
        return good if header is not None else 0

    def _append(self, records: List[dict]) -> None:
        text = "".join(json.dumps(r, separators=(",", ":")) + "\n" for r in records)
        self.file.write(text.encode())
        self.file.flush()
        os.fsync(self.file.fileno())

    def add(self, runs: Dict[Job, list]) -> None:
        self._append([{"planner": p, "seed": s, "rows": rows} for (p, s), rows in runs.items()])

    def close(self) -> None:
        self.file.close()


# --- the executors --------------------------------------------------------------

def _is_dask_client(c: Any) -> bool:
    try:
        import distributed
        if isinstance(c, distributed.Client):
            return True
    except ImportError:  # pragma: no cover - depends on the environment
        pass
    return all(callable(getattr(c, a, None)) for a in ("submit", "gather", "cancel", "scheduler_info"))


class _Runner:
    """Submits batches and waits for some of them, on one kind of executor."""

    def __init__(self, executor: Any, dask: bool, stop: Optional[threading.Event]):
        self.executor = executor
        self.dask = dask
        self.stop = stop  # passed to the tasks when they run in this process
        self.token = uuid.uuid4().hex[:8]

    def submit(self, args: tuple, index: int, attempt: int) -> Any:
        if self.dask:
            return self.executor.submit(_run_batch, *args, key=f"arslrm-campaign-{self.token}-"
                                        f"{index}-{attempt}", pure=False)
        if self.stop is not None:
            args = args + (self.stop,)
        return self.executor.submit(_run_batch, *args)

    def closed(self) -> bool:
        """The Dask client is closed (its futures will never finish)."""
        return self.dask and getattr(self.executor, "status", None) in ("closing", "closed")

    def wait(self, pending: List[Any], timeout: float) -> List[Any]:
        """Some finished futures of ``pending`` (none after ``timeout`` s)."""
        if self.dask:
            import distributed
            try:
                return list(distributed.wait(pending, timeout=timeout,
                                             return_when="FIRST_COMPLETED").done)
            except TimeoutError:
                return []
        if all(isinstance(f, cf.Future) for f in pending):
            return list(cf.wait(pending, timeout=timeout, return_when=cf.FIRST_COMPLETED).done)
        if all(callable(getattr(f, "done", None)) for f in pending):
            deadline = time.monotonic() + timeout
            while True:
                done = [f for f in pending if f.done()]
                if done or time.monotonic() >= deadline:
                    return done
                time.sleep(min(0.2, timeout))
        # Futures that cannot tell: the first one, when it is there.
        try:
            pending[0].result()
        except Exception:  # noqa: BLE001 - the caller reads it again
            pass
        return [pending[0]]

    def cancel(self, futures: List[Any]) -> None:
        if self.stop is not None:
            self.stop.set()
        if not futures:
            return
        if self.dask:
            try:
                self.executor.cancel(futures)
            except Exception:  # noqa: BLE001 - best effort: the client may be gone
                pass
            return
        for f in futures:
            c = getattr(f, "cancel", None)
            if callable(c):
                try:
                    c()
                except Exception:  # noqa: BLE001 - best effort
                    pass


def _rows_by_job(batch: List[Job], text: str, short: Callable[[str], str]) -> Dict[Job, list]:
    """A batch's rows (a JSON array, every job's rows in turn) by job."""
    rows = json.loads(text)
    if not batch or len(rows) % len(batch):
        raise RuntimeError(f"campaign: a batch of {len(batch)} runs returned {len(rows)} rows")
    per = len(rows) // len(batch)
    out = {}
    for i, job in enumerate(batch):
        mine = rows[i * per:(i + 1) * per]
        if any((short(r["planner"]), r["seed"]) != job for r in mine):
            raise RuntimeError(f"campaign: the rows of {job[0]} seed {job[1]} are not its own")
        out[job] = mine
    return out


def _progress_printer(total: int) -> Callable[[int, int], None]:
    def show(done: int, _total: int) -> None:
        end = "\n" if done >= total else ""
        print(f"\rcampaign: {done}/{total} runs", end=end, file=sys.stderr, flush=True)
    return show


# --- campaign ---------------------------------------------------------------------

def campaign(
    scenario: _core.Scenario,
    *,
    runs: int = 10,
    planners: Union[Iterable[str], str] = DEFAULT_PLANNERS,
    seed: int = 1,
    perturb: int = 0,
    client: Any = None,
    batch_size: Optional[int] = None,
    threads: Optional[int] = None,
    progress: Union[bool, Callable[[int, int], Any]] = False,
    checkpoint: Optional[PathLike] = None,
    resume: Union[bool, PathLike] = False,
    retries: int = 2,
) -> Campaign:
    """Plans with every planner over seeds ``seed .. seed + runs - 1``, flies
    each plan with aerodynamics (and in ``perturb`` perturbed worlds), and
    aggregates the runs. Every argument but ``scenario`` is keyword-only.

    ``planners``: names (``"mp-arm"``, ``"da"``, ``"ada"``, ``"rada"`` or the
    full names), as a list or one comma-separated string.

    ``client``: where the runs are made.

    * ``None`` (default): in this process, on the core's threads, as
      ``arslrm campaign`` does. ``False`` is the same (its old spelling).
    * a ``distributed.Client``, or a scheduler address (``"tcp://host:8786"``,
      connected for this call): the batches are Dask tasks. No cluster is
      ever started here, and nothing is sent to the workers at call time,
      so a cluster may start with no worker and adapt.
    * any executor with ``submit(fn, *args)`` returning futures with
      ``.result()`` (``concurrent.futures.ProcessPoolExecutor`` /
      ``ThreadPoolExecutor``, submitit's executors): one ``submit`` per batch.
      Its workers need ``arslrm_rs`` installed.

    On a client or an executor, and in this process with a ``checkpoint``
    or a ``progress``, the runs go out in batches of ``batch_size`` (planner,
    seed) runs (default :func:`default_batch_size`: about 32 batches, at most
    16 runs each — a function of the number of runs, not of the workers
    present).
    ``threads`` is the core's thread count inside each batch (default 1 on a
    client or executor, where the parallelism is across batches). In this
    process it is the thread count of the whole campaign (default, and 0:
    all cores).

    ``checkpoint``: a JSON-lines file the finished runs are streamed to, one
    batch at a time (appended, flushed and fsync'ed), after a header naming
    the scenario (its digest) and the arguments above that fix the runs. A
    file already there is refused unless ``resume``. ``resume=True`` (with
    ``checkpoint``), or ``resume="runs.jsonl"``, continues the campaign of
    that file: its runs are not made again, a partial last line (a crash
    mid-write) is dropped and its run made again, and the result equals the
    uninterrupted campaign's (``started_unix_s`` is the first call's,
    ``total_time_s`` this call's). A missing or empty file starts afresh, so
    the same call both starts and continues a campaign. A checkpoint of
    another scenario, planner list, runs, seed, perturb or ``arslrm_rs``
    version is refused (:class:`CheckpointError`).

    A batch that fails (an exception, a dead worker) is submitted again, up to
    ``retries`` more times; then the campaign cancels the rest and raises,
    the runs done so far staying in the checkpoint.

    ``progress``: ``True`` prints ``campaign: done/total runs`` to stderr as
    batches finish; a callable is called as ``progress(done, total)`` (runs
    counted in (planner, seed), those of a resumed checkpoint included) after
    each batch is in the checkpoint — an exception from it stops the campaign.
    Ctrl-C cancels the batches not yet started and raises ``KeyboardInterrupt``.
    """
    if isinstance(planners, str):
        planners = [p.strip() for p in planners.split(",")]
    if batch_size is not None and (isinstance(batch_size, bool) or not isinstance(batch_size, int)
                                   or batch_size < 1):
        raise ValueError(f"batch_size: must be an integer of at least 1, got {batch_size!r}")
    if threads is not None:
        threads = _count(threads, "threads", 0, MAX_THREADS, " (0 = all cores)")
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise ValueError(f"retries: must be an integer of at least 0, got {retries!r}")
    if not (progress is True or progress is False or callable(progress)):
        raise TypeError(f"progress: True, False or a callable (done, total), got {progress!r}")
    if resume is not False and resume is not True:
        path = os.fspath(resume)
        if checkpoint is not None and os.fspath(checkpoint) != path:
            raise ValueError(f"resume={path!r} and checkpoint={os.fspath(checkpoint)!r}: "
                             "name one checkpoint file")
        checkpoint = path
    elif resume and checkpoint is None:
        raise ValueError("resume=True needs checkpoint= (the file to continue), "
                         "or pass the file as resume=")
    spec = ([str(p) for p in planners], runs, seed, perturb)
    jobs: List[Job] = [(str(p), int(s)) for p, s in _core._campaign_jobs(scenario, spec)]
    # The spec as the core reads it, so that "da" and "mp-arm-da" are one campaign.
    spec = (list(dict.fromkeys(p for p, _ in jobs)), runs, seed, perturb)

    own = None
    if client is None or client is False:
        if checkpoint is None and progress is False:
            return _from_report(_core._campaign_local(scenario, spec,
                                                      0 if threads is None else threads))
        here = min(threads or os.cpu_count() or 1, len(jobs))
        executor = own = cf.ThreadPoolExecutor(max_workers=here, thread_name_prefix="arslrm")
        runner = _Runner(executor, dask=False, stop=threading.Event())
        task_threads: Optional[int] = 1
    else:
        task_threads = 1 if threads is None else threads
        if isinstance(client, str):
            try:
                import distributed
            except ImportError as e:  # pragma: no cover - depends on the environment
                raise ImportError("a scheduler address needs dask's `distributed` "
                                  "(pip install distributed)") from e
            client = own = distributed.Client(client)
            runner = _Runner(client, dask=True, stop=None)
        elif _is_dask_client(client):
            runner = _Runner(client, dask=True, stop=None)
        elif callable(getattr(client, "submit", None)):
            local = isinstance(client, cf.ThreadPoolExecutor)
            runner = _Runner(client, dask=False, stop=threading.Event() if local else None)
        else:
            raise TypeError("client: None (this process), a distributed.Client, a scheduler "
                            "address, or an executor with submit(fn, *args), got "
                            f"{type(client).__name__}")
    try:
        return _run(scenario, spec, jobs, runner, task_threads, batch_size, progress,
                    None if checkpoint is None else os.fspath(checkpoint), bool(resume), retries)
    finally:
        if own is not None:
            if isinstance(own, cf.Executor):
                own.shutdown(wait=True)
            else:
                own.close()


def _run(scenario: _core.Scenario, spec: tuple, jobs: List[Job], runner: _Runner,
         task_threads: Optional[int], batch_size: Optional[int],
         progress: Union[bool, Callable[[int, int], Any]], checkpoint: Optional[str],
         resume: bool, retries: int) -> Campaign:
    started = time.time()
    clock = time.perf_counter()
    toml = scenario.to_toml()
    origin = scenario.origin
    header = _header(scenario, toml, spec, started)
    ckpt = _Checkpoint(checkpoint, header, jobs, resume) if checkpoint else None
    try:
        done: Dict[Job, list] = dict(ckpt.done) if ckpt else {}
        if ckpt:
            started = ckpt.header["started_unix_s"]
        total = len(jobs)
        report = (_progress_printer(total) if progress is True
                  else progress if callable(progress) else None)
        names: Dict[str, str] = {}

        def short(name: str) -> str:
            if name not in names:
                names[name] = _core._campaign_jobs(scenario, ([name], 1, 0, 0))[0][0]
            return names[name]

        todo = [j for j in jobs if j not in done]
        batches = _batches(todo, batch_size or default_batch_size(total))
        args = [(toml, origin, spec, b, task_threads) for b in batches]
        pending: Dict[Any, Tuple[int, int]] = {}

        def kept() -> str:
            return (f"; the {len(done)} runs done are in {checkpoint} (resume=True continues)"
                    if ckpt else "")

        def closed() -> RuntimeError:
            return RuntimeError(f"campaign: the Dask client closed with {total - len(done)} "
                                f"runs to make{kept()}")

        try:
            for i in range(len(batches)):
                pending[runner.submit(args[i], i, 0)] = (i, 0)
            if report is not None and done:
                report(len(done), total)
            while pending:
                if runner.closed():
                    raise closed()
                for f in runner.wait(list(pending), timeout=0.5):
                    i, attempt = pending.pop(f)
                    try:
                        runs = _rows_by_job(batches[i], f.result(), short)
                    except Exception as e:  # noqa: BLE001 - a failed batch is retried
                        if runner.closed():
                            raise closed() from e
                        if attempt < retries:
                            pending[runner.submit(args[i], i, attempt + 1)] = (i, attempt + 1)
                            continue
                        _salvage(pending, batches, short, done, ckpt)
                        b = batches[i]
                        raise RuntimeError(
                            f"campaign: the batch of {len(b)} runs from {b[0][0]} seed {b[0][1]} "
                            f"failed {attempt + 1} times ({type(e).__name__}: {e}){kept()}") from e
                    done.update(runs)
                    if ckpt:
                        ckpt.add(runs)
                    if report is not None:
                        report(len(done), total)
        except BaseException:
            runner.cancel(list(pending))
            raise
        elapsed = time.perf_counter() - clock
        rows = [json.dumps(done[j]) for j in jobs]
        return _from_report(_core._campaign_report(scenario, spec, rows, started, elapsed))
    finally:
        if ckpt:
            ckpt.close()


def _salvage(pending: Dict[Any, Tuple[int, int]], batches: List[List[Job]],
             short: Callable[[str], str], done: Dict[Job, list],
             ckpt: Optional[_Checkpoint]) -> None:
    """Keeps the batches already finished when the campaign is about to raise."""
    for f in list(pending):
        ready = getattr(f, "done", None)
        if not (callable(ready) and ready()):
            continue
        i, _ = pending.pop(f)
        try:
            runs = _rows_by_job(batches[i], f.result(), short)
        except Exception:  # noqa: BLE001 - only the good ones are kept
            continue
        done.update(runs)
        if ckpt:
            ckpt.add(runs)
