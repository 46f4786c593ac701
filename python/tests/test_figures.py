"""python -m arslrm_rs.figures: the paper's figures in one command."""

import csv
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

import arslrm_rs as ar

pytest.importorskip("matplotlib")
from PIL import Image  # noqa: E402

from arslrm_rs import figures  # noqa: E402

SMALL = ["--runs", "2", "--iterations", "700", "--perturb", "2", "--planners", "mp-arm,ada", "--frames", "4"]


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    d = tmp_path_factory.mktemp("figs")
    assert figures.main(["--out", str(d), *SMALL]) == 0
    return d


def test_every_figure_is_written_whole_with_a_caption(out):
    stills = ["fig08-tau-curves", "fig09-tau-map", "fig15-tau-surface", "fig10-weights", "fig22-campaign"]
    for p in ("mp-arm", "ada"):
        stills += [f"snapshots-{p}", f"joints-{p}", f"tree-{p}"]
    captions = (out / "CAPTIONS.md").read_text()
    for stem in stills:
        with Image.open(out / f"{stem}.png") as im:
            assert im.size[0] > 500 and im.size[1] > 300, stem
        root = ET.parse(out / f"{stem}.svg").getroot()
        assert root.tag.endswith("svg")
        assert f"`{stem}.png`, `{stem}.svg`" in captions, stem
    for p in ("mp-arm", "ada"):
        with Image.open(out / f"flight-{p}.gif") as im:
            assert im.n_frames == 4
        assert f"`flight-{p}.gif`" in captions
    assert "Fig. 16" in captions and "Fig. 21" in captions and "Fig. 22" in captions
    assert f"python -m arslrm_rs.figures --out {out} " + " ".join(SMALL) in captions
    assert not [p.name for p in out.iterdir() if ".part" in p.name], "no temporary file left"


def test_campaign_csv_has_a_row_per_planner_and_seed(out):
    rows = list(csv.DictReader((out / "campaign.csv").read_text().splitlines()))
    assert [(r["planner"], r["seed"]) for r in rows] == [
        ("mp-arm", "1"), ("mp-arm", "2"), ("mp-arm-ada", "1"), ("mp-arm-ada", "2")
    ]
    for r in rows:
        if r["solved"] == "True":
            assert float(r["uav_path_length"]) > 0 and 0.0 <= float(r["risk"]) <= 1.0


@pytest.mark.parametrize(
    "args, message",
    [
        (["--runs", "0"], "--runs must be 1 or more"),
        (["--runs", "two"], "--runs must be an integer"),
        (["--planners", "mp-arm,fast"], "unknown planner 'fast'"),
        (["--perturb", "-1"], "--perturb must be 0 or more"),
        (["--formats", "gif"], "--formats"),
    ],
)
def test_bad_arguments_are_clear_errors(tmp_path, args, message):
    r = subprocess.run(
        [sys.executable, "-m", "arslrm_rs.figures", "--out", str(tmp_path / "x"), *args],
        capture_output=True, text=True,
    )
    assert r.returncode == 2 and message in r.stderr, r.stderr
    assert not (tmp_path / "x").exists(), "nothing written for bad arguments"


def test_ctrl_c_stops_cleanly(tmp_path, monkeypatch, capsys):
    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(figures.core, "plan", interrupted)
    assert figures.main(["--out", str(tmp_path), *SMALL]) == 130
    assert "interrupted" in capsys.readouterr().err
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names and not [n for n in names if ".part" in n], names
    assert "fig08-tau-curves.png" in names and "CAPTIONS.md" not in names


def test_weights_are_set_in_the_objective_table(bridge):
    s = figures.scenario_with_weights(bridge, 3.5, 0.25)
    assert (s.objective["p1"], s.objective["p2"]) == (3.5, 0.25)
    assert s.objective["p_time"] == bridge.objective["p_time"], "the other keys kept"
    assert s.planner == bridge.planner
    assert s.obstacles == bridge.obstacles
    # Twice: the keys are replaced, not duplicated (TOML refuses duplicates).
    t = figures.with_table_values(s.to_toml(), "objective", {"p1": 7.0})
    assert ar.Scenario.from_toml(t).objective["p1"] == 7.0
    # No [objective] table yet: it is added.
    text = "name = \"x\"\n[goal]\npoint = [1.0, 2.0]\n"
    assert figures.with_table_values(text, "objective", {"p2": 2.0}).endswith(
        "[objective]\np2 = 2.0\n"
    )
