"""arslrm_rs.campaign: on a real Dask LocalCluster (two worker processes, one,
none that adapts up, one killed mid-campaign) and on concurrent.futures
executors the runs equal the in-process campaign's, whatever the workers and
batches; a checkpointed campaign resumes to the same result; the work runs
without the GIL; bad arguments name the argument."""

import concurrent.futures as cf
import json
import multiprocessing
import os
import pickle
import signal
import sys
import threading
from pathlib import Path

import pytest

import arslrm_rs as ar
from arslrm_rs import _core
from arslrm_rs.campaign import CheckpointError

distributed = pytest.importorskip("distributed")

SMALL = Path(__file__).parents[2] / "tests" / "data" / "planner_small.toml"
# Wall-clock fields: the only ones that may differ between two runs.
CLOCK = {"planning_time_s", "total_time_s", "started_unix_s"}


def _without_clock(items):
    return [{k: v for k, v in d.items() if k not in CLOCK} for d in items]


def _document(c):
    """A campaign's document but for the wall-clock fields."""
    d = {k: v for k, v in c.document.items() if k not in CLOCK}
    d["runs"] = _without_clock(d["runs"])
    d["aggregates"] = _without_clock(d["aggregates"])
    return d


ARGS = dict(runs=3, planners=["mp-arm", "da"], seed=2, perturb=3)


@pytest.fixture(scope="module")
def small() -> ar.Scenario:
    return ar.Scenario.load(SMALL)


@pytest.fixture(scope="module")
def local(small):
    return ar.campaign(small, **ARGS, client=False)


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as c:
        yield c


TRAJECTORIES = ("rest_to_rest", "smooth")


def test_the_local_campaign_is_the_cli_s(local):
    # Each plan flown along its rest-to-rest edges and its smooth trajectory.
    assert [(a["planner"], a["trajectory"]) for a in local.aggregates] == [
        (p, t) for p in ("mp-arm", "mp-arm-da") for t in TRAJECTORIES]
    assert [(r["planner"], r["trajectory"], r["seed"]) for r in local.runs] == [
        (p, t, s) for p in ("mp-arm", "mp-arm-da") for t in TRAJECTORIES for s in (2, 3, 4)]
    assert "mp-arm-da +smooth" in local.table and "risk" in local.table
    assert local.to_csv().splitlines()[0].startswith("planner,seed,trajectory,smooth_applied,solved,")
    assert len(local.to_csv().splitlines()) == 13
    for r in local.runs:
        assert r["risk_flights"] == (3 if r["solved"] else None)
        assert (r["smooth_applied"] is None) == (r["trajectory"] == "rest_to_rest")
    assert local.document["perturb"] == 3


@pytest.mark.parametrize("workers,batch_size", [(2, 1), (2, 4), (1, None)])
def test_a_dask_campaign_equals_the_local_one(small, local, cluster, workers, batch_size):
    if workers == 2:
        client_ctx = distributed.Client(cluster)
    else:
        client_ctx = distributed.Client(
            distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                     dashboard_address=":0"))
    with client_ctx as client:
        assert len(client.nthreads()) == workers
        got = ar.campaign(small, runs=3, planners=["mp-arm", "da"], seed=2, perturb=3,
                          client=client, batch_size=batch_size)
        if workers == 1:
            client.cluster.close()
    assert _without_clock(got.runs) == _without_clock(local.runs)
    assert _without_clock(got.aggregates) == _without_clock(local.aggregates)
    assert got.document["total_time_s"] > 0
    # The OMPL log has the same runs (the time column aside).
    assert got.to_ompl_log().count("\n3 runs\n") == 4


def test_client_none_runs_here_and_starts_no_cluster(small, local, monkeypatch):
    def no_cluster(*a, **k):
        raise AssertionError("a LocalCluster was started")

    monkeypatch.setattr(distributed, "LocalCluster", no_cluster)
    monkeypatch.setattr(distributed, "Client", no_cluster)
    assert _document(ar.campaign(small, **ARGS)) == _document(local)
    got = ar.campaign(small, runs=3, planners="mp-arm", seed=2, perturb=3)
    want = [r for r in local.runs if r["planner"] == "mp-arm"]
    assert _without_clock(got.runs) == _without_clock(want)
    # In this process but batch by batch (as with a checkpoint or progress).
    seen = []
    got = ar.campaign(small, **ARGS, progress=lambda done, total: seen.append((done, total)),
                      batch_size=2, threads=2)
    assert _document(got) == _document(local)
    assert seen == [(2, 6), (4, 6), (6, 6)]


def test_every_option_is_keyword_only(small):
    with pytest.raises(TypeError):
        ar.campaign(small, 3)


def test_an_adaptive_cluster_that_starts_with_no_worker(small, local):
    # Nothing goes to the workers at call time and the batches do not depend
    # on the workers present: the cluster adapts up from nothing.
    with distributed.LocalCluster(n_workers=0, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster:
        cluster.adapt(minimum=0, maximum=2, interval="200ms")
        with distributed.Client(cluster) as client:
            assert client.nthreads() == {}
            got = ar.campaign(small, **ARGS, client=client)
    assert _document(got) == _document(local)


def test_a_worker_killed_mid_campaign_costs_only_its_batch(small, local):
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster, \
            distributed.Client(cluster) as client:
        client.wait_for_workers(2)
        before = set(client.run(os.getpid).values())
        killed = []

        def kill_a_busy_worker(done, total):
            # After the first batch: SIGKILL the process of a worker running one.
            if killed:
                return
            busy = {w for w, keys in client.processing().items() if keys}
            for nanny in cluster.workers.values():
                if nanny.worker_address in busy:
                    os.kill(nanny.pid, signal.SIGKILL)
                    killed.append(nanny.pid)
                    return

        got = ar.campaign(small, **ARGS, client=client, batch_size=1,
                          progress=kill_a_busy_worker)
        assert killed, "a worker was busy after the first batch"
        client.wait_for_workers(2, timeout=60)
        after = set(client.run(os.getpid).values())
    assert killed[0] in before and killed[0] not in after, "its nanny started another"
    assert _document(got) == _document(local)


@pytest.mark.parametrize("kind", ["processes", "threads"])
def test_a_concurrent_futures_executor(small, local, kind):
    if kind == "processes":
        ex = cf.ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn"))
    else:
        ex = cf.ThreadPoolExecutor(max_workers=2)
    with ex:
        got = ar.campaign(small, **ARGS, client=ex, batch_size=2)
    assert _document(got) == _document(local)


class Stop(Exception):
    pass


def _stop_after(k):
    def progress(done, total):
        if done >= k:
            raise Stop(done)
    return progress


def _lines(path):
    return path.read_text().splitlines()


def test_a_checkpointed_campaign_resumes_to_the_same_result(small, local, tmp_path):
    ck = tmp_path / "runs.jsonl"
    with pytest.raises(Stop):
        ar.campaign(small, **ARGS, batch_size=2, checkpoint=ck, progress=_stop_after(2))
    header, *runs = [json.loads(x) for x in _lines(ck)]
    assert header["scenario"] == "small" and header["seed"] == 2 and header["runs"] == 3
    assert header["planners"] == ["mp-arm", "da"] and header["perturb"] == 3
    assert [(r["planner"], r["seed"]) for r in runs] == [("mp-arm", 2), ("mp-arm", 3)]
    # Each run's rows as the core gives them: both trajectories of its plan.
    assert [row["trajectory"] for row in runs[0]["rows"]] == list(TRAJECTORIES)
    with pytest.raises(CheckpointError, match="exists: pass resume=True"):
        ar.campaign(small, **ARGS, checkpoint=ck)
    seen = []
    got = ar.campaign(small, **ARGS, batch_size=2, checkpoint=ck, resume=True,
                      progress=lambda done, total: seen.append(done))
    assert seen == [2, 4, 6], "the two runs of the checkpoint were not made again"
    assert _document(got) == _document(local)
    assert got.document["started_unix_s"] == header["started_unix_s"]
    assert len(_lines(ck)) == 1 + 6
    # Resuming a finished campaign makes nothing and gives the same result.
    with cf.ThreadPoolExecutor(1) as ex:
        again = ar.campaign(small, **ARGS, client=ex, resume=ck,
                            progress=lambda done, total: seen.append(done))
    assert seen[3:] == [6] and _document(again) == _document(local)
    assert pickle.loads(pickle.dumps(got)).document == got.document


def test_a_partial_last_line_is_made_again(small, local, tmp_path):
    ck = tmp_path / "runs.jsonl"
    ar.campaign(small, **ARGS, checkpoint=ck)
    lines = ck.read_text().splitlines(keepends=True)
    assert len(lines) == 7
    # A crash while the fourth run was written: three runs and half a line.
    ck.write_text("".join(lines[:4]) + lines[4][:len(lines[4]) // 2])
    seen = []
    got = ar.campaign(small, **ARGS, checkpoint=ck, resume=True,
                      progress=lambda done, total: seen.append(done))
    assert seen[0] == 3 and seen[-1] == 6
    assert _document(got) == _document(local)
    back = [json.loads(x) for x in _lines(ck)]
    assert len(back) == 7
    assert sorted((r["planner"], r["seed"]) for r in back[1:]) == sorted(
        (p, s) for p in ("mp-arm", "da") for s in (2, 3, 4))


def test_a_resume_of_another_campaign_is_refused(small, tmp_path):
    ck = tmp_path / "runs.jsonl"
    with pytest.raises(Stop):
        ar.campaign(small, **ARGS, checkpoint=ck, progress=_stop_after(1))
    text = ck.read_text()
    other = small.with_values({"safety_margin": 0.2})
    with pytest.raises(CheckpointError, match=r"another campaign \(scenario 'small' \(sha256 "
                       r"[0-9a-f]{12}\) there, 'small' \(sha256 [0-9a-f]{12}\) here\)"):
        ar.campaign(other, **ARGS, checkpoint=ck, resume=True)
    with pytest.raises(CheckpointError, match="seed 2 there, 5 here"):
        ar.campaign(small, **dict(ARGS, seed=5), checkpoint=ck, resume=True)
    with pytest.raises(CheckpointError, match=r"planners \['mp-arm', 'da'\] there, \['mp-arm'\] here"):
        ar.campaign(small, **dict(ARGS, planners="mp-arm"), checkpoint=ck, resume=True)
    with pytest.raises(CheckpointError, match="perturb 3 there, 0 here"):
        ar.campaign(small, **dict(ARGS, perturb=0), checkpoint=ck, resume=True)
    assert ck.read_text() == text, "a refused resume leaves the checkpoint as it was"
    # "da" and "mp-arm-da" are one planner: that resume goes on.
    ar.campaign(small, **dict(ARGS, planners=["mp-arm", "mp-arm-da"]), checkpoint=ck,
                resume=True)
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"x": 1}\n')
    with pytest.raises(CheckpointError, match="not a campaign checkpoint"):
        ar.campaign(small, **ARGS, checkpoint=bad, resume=True)
    with pytest.raises(ValueError, match="resume=True needs checkpoint"):
        ar.campaign(small, **ARGS, resume=True)


class _Flaky:
    """An executor whose batches fail their first `fails` attempts, but the
    first batch, which the failures wait for."""

    def __init__(self, fails):
        self.pool = cf.ThreadPoolExecutor(max_workers=2)
        self.fails = fails
        self.attempts = {}
        self.lock = threading.Lock()
        self.first_done = threading.Event()

    def submit(self, fn, *args):
        first = tuple(args[3][0])
        with self.lock:
            n = self.attempts[first] = self.attempts.get(first, 0) + 1
        if first != ("mp-arm", 2) and n <= self.fails:
            def boom():
                self.first_done.wait(30)
                raise OSError(f"worker lost (attempt {n})")
            return self.pool.submit(boom)
        f = self.pool.submit(fn, *args)
        f.add_done_callback(lambda _: self.first_done.set())
        return f


def test_a_failed_batch_is_retried_then_raises_keeping_the_runs_done(small, local, tmp_path):
    flaky = _Flaky(fails=2)
    got = ar.campaign(small, **ARGS, client=flaky, batch_size=1)
    assert _document(got) == _document(local)
    assert sorted(set(flaky.attempts.values())) == [1, 3]
    ck = tmp_path / "runs.jsonl"
    with pytest.raises(RuntimeError, match=r"failed 2 times \(OSError: worker lost.*"
                       r"in .*runs.jsonl \(resume=True continues\)"):
        ar.campaign(small, **ARGS, client=_Flaky(fails=5), batch_size=1, retries=1,
                    checkpoint=ck)
    runs = [json.loads(x) for x in _lines(ck)[1:]]
    assert ("mp-arm", 2) in [(r["planner"], r["seed"]) for r in runs]
    got = ar.campaign(small, **ARGS, checkpoint=ck, resume=True)
    assert _document(got) == _document(local)


def test_to_pandas_has_a_row_per_run(local, monkeypatch):
    pd = pytest.importorskip("pandas")
    df = local.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert len(df) == len(local.runs) == 12
    assert list(df.columns) == local.to_csv().splitlines()[0].split(",")
    assert list(df["planner"].unique()) == ["mp-arm", "mp-arm-da"]
    assert list(df["seed"][:3]) == [2, 3, 4] and df["risk_flights"].max() == 3
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match="pip install pandas"):
        local.to_pandas()


def test_a_scheduler_address_is_connected_for_the_call(small, local, cluster):
    got = ar.campaign(small, runs=3, planners="mp-arm, da", seed=2, perturb=3,
                      client=cluster.scheduler_address)
    assert _without_clock(got.runs) == _without_clock(local.runs)
    with pytest.raises(TypeError, match="client"):
        ar.campaign(small, runs=1, planners="mp-arm", client=42)


def test_results_and_scenarios_pickle(small, local):
    back = pickle.loads(pickle.dumps(local))
    assert back.runs == local.runs and back.table == local.table
    assert pickle.loads(pickle.dumps(small)).to_toml() == small.to_toml()


def test_write_puts_the_three_files(local, tmp_path):
    paths = local.write(tmp_path / "out")
    names = sorted(Path(p).name for p in paths)
    assert names == ["campaign.csv", "campaign.json", "campaign.log"]
    assert (tmp_path / "out" / "campaign.log").read_text().startswith("arslrm version ")
    assert not [p for p in (tmp_path / "out").iterdir() if p.name.endswith(".tmp")]


def test_a_batch_runs_without_the_gil(small):
    jobs = [("da", s) for s in range(1, 5)]
    out = {}

    def work():
        out["json"] = _core._campaign_batch(small, (["da"], 4, 1, 0), jobs, 1)

    t = threading.Thread(target=work)
    t.start()
    spins = 0
    while t.is_alive():
        spins += 1
    t.join()
    assert "mp-arm-da" in out["json"]
    # With the GIL held for the whole batch this thread would not run at all.
    assert spins > 10_000, spins


def test_a_set_stop_event_cancels_a_batch(bridge):
    # How a batch on a thread of this process (which gets no Ctrl-C) is stopped.
    stop = threading.Event()
    stop.set()
    with pytest.raises(KeyboardInterrupt):
        _core._campaign_batch(bridge, (["ada"], 4, 1, 50), [("ada", s) for s in range(1, 5)], 1,
                              stop)


@pytest.mark.parametrize("kwargs,needle", [
    ({"runs": 0}, "runs"),
    ({"planners": ["foo"]}, "planners"),
    ({"planners": ["da", "mp-arm-da"]}, "listed twice"),
    ({"seed": -1}, "seed"),
    ({"perturb": 10**7}, "perturb"),
    ({"batch_size": 0}, "batch_size"),
    ({"threads": 100_000}, "threads"),
    ({"threads": 300, "progress": print}, r"threads: must be in \[0, 256\]"),
    ({"retries": -1}, "retries"),
])
def test_bad_arguments_name_the_argument(small, kwargs, needle):
    args = {"runs": 2, "planners": ["mp-arm"], "seed": 1, "perturb": 0}
    args.update(kwargs)
    client = None if "batch_size" in kwargs else False
    with pytest.raises(ValueError, match=needle):
        ar.campaign(small, client=client, **args)


def test_a_batch_refuses_jobs_outside_its_campaign(small):
    with pytest.raises(ValueError, match="not a run of this campaign"):
        _core._campaign_batch(small, (["mp-arm"], 2, 1, 0), [("mp-arm", 9)], 1)
    with pytest.raises(ValueError, match="missing"):
        _core._campaign_report(small, (["mp-arm"], 2, 1, 0), ["[]"], 0.0, 0.0)


def test_with_values_sweeps_a_field(small):
    changed = small.with_values({"safety_margin": 0.15, "aero.k1": 6.0,
                                 "planner.iterations": 321})
    assert changed.safety_margin == 0.15
    assert "k1 = 6.0" in changed.to_toml() and "iterations = 321" in changed.to_toml()
    with pytest.raises(ar.ScenarioError, match="aero.k1"):
        small.with_values({"aero.k1": -1.0})
    with pytest.raises(ar.ScenarioError, match="nope"):
        small.with_values({"nope.x": 1.0})
    with pytest.raises(TypeError):
        small.with_values({"aero.k1": object()})


def test_the_sweep_example_runs(tmp_path, capsys):
    import importlib.util

    path = Path(__file__).parents[1] / "examples" / "sweep_margin_k1.py"
    spec = importlib.util.spec_from_file_location("sweep_margin_k1", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path / "sweep.csv"
    assert mod.main(["--scenario", str(SMALL), "--margins", "0.2", "0.25", "--k1-scales", "1.0",
                     "--planners", "mp-arm", "--runs", "2", "--csv", str(out)]) == 0
    table = capsys.readouterr().out
    # Two margins, each plan flown rest-to-rest and smooth.
    assert "margin m" in table and table.count("mp-arm") == 4
    assert table.count("rest_to_rest") == 2 and table.count("smooth") == 2
    lines = out.read_text().splitlines()
    assert lines[0].startswith("safety_margin,k1_scale,planner,trajectory,solved")
    assert len(lines) == 5


def test_a_campaign_whose_client_dies_resumes_from_its_checkpoint(small, local, cluster, tmp_path):
    ck = tmp_path / "runs.jsonl"
    client = distributed.Client(cluster)

    def die(done, total):
        if done >= 2:
            client.close()

    with pytest.raises(RuntimeError, match="client closed with [1-4] runs to make; the [2-5] runs done "
                       r"are in .*runs.jsonl \(resume=True continues\)"):
        ar.campaign(small, **ARGS, client=client, batch_size=1, checkpoint=ck, progress=die)
    assert client.status == "closed"
    kept = len(_lines(ck)) - 1
    assert 2 <= kept < 6
    seen = []
    got = ar.campaign(small, **ARGS, checkpoint=ck, resume=True,
                      progress=lambda done, total: seen.append(done))
    assert seen[0] == kept and _document(got) == _document(local)
