"""arslrm_rs.campaign: on a real Dask LocalCluster (two worker processes) the
runs equal the in-process campaign's, whatever the workers and batches; the
work runs without the GIL; bad arguments name the argument."""

import pickle
import threading
from pathlib import Path

import pytest

import arslrm_rs as ar
from arslrm_rs import _core

distributed = pytest.importorskip("distributed")

SMALL = Path(__file__).parents[2] / "tests" / "data" / "planner_small.toml"
# Wall-clock fields: the only ones that may differ between two runs.
CLOCK = {"planning_time_s", "total_time_s", "started_unix_s"}


def _without_clock(items):
    return [{k: v for k, v in d.items() if k not in CLOCK} for d in items]


@pytest.fixture(scope="module")
def small() -> ar.Scenario:
    return ar.Scenario.load(SMALL)


@pytest.fixture(scope="module")
def local(small):
    return ar.campaign(small, runs=3, planners=["mp-arm", "da"], seed=2, perturb=3, client=False)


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


def test_client_none_starts_and_stops_its_own_cluster(small, local):
    got = ar.campaign(small, runs=3, planners="mp-arm", seed=2, perturb=3)
    want = [r for r in local.runs if r["planner"] == "mp-arm"]
    assert _without_clock(got.runs) == _without_clock(want)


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


@pytest.mark.parametrize("kwargs,needle", [
    ({"runs": 0}, "runs"),
    ({"planners": ["foo"]}, "planners"),
    ({"planners": ["da", "mp-arm-da"]}, "listed twice"),
    ({"seed": -1}, "seed"),
    ({"perturb": 10**7}, "perturb"),
    ({"batch_size": 0}, "batch_size"),
    ({"threads": 100_000}, "threads"),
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
