"""scripts/ab_bench.py: criterion's bencher lines parsed, two sides summarised."""

import importlib.util
from pathlib import Path

SCRIPT = Path(__file__).parents[2] / "scripts" / "ab_bench.py"
spec = importlib.util.spec_from_file_location("ab_bench", SCRIPT)
ab = importlib.util.module_from_spec(spec)
spec.loader.exec_module(ab)


def test_bencher_lines_are_parsed_and_other_lines_ignored():
    text = """
Benchmarking sim_1s/aero: Warming up for 3.0000 s
test sim_1s/aero ... bench:      153,412 ns/iter (+/- 2,001)
test flights_1s/lanes_w8 ... bench:       612345 ns/iter (+/- 9)
garbage test x ... bench: n/a
"""
    assert ab.parse_bencher(text) == {"sim_1s/aero": 153412.0, "flights_1s/lanes_w8": 612345.0}


def test_summary_pairs_rounds_and_keeps_benchmarks_every_round_measured():
    a = [{"x": 100.0, "y": 10.0}, {"x": 300.0, "y": 10.0}, {"x": 200.0}]
    b = [{"x": 50.0, "y": 5.0}, {"x": 330.0}, {"x": 100.0, "y": 1.0}]
    a_fast = [{"x": 90.0}, {"x": 80.0}, {}]
    b_fast = [{"x": 45.0}, {"x": 60.0}, {"x": 40.0}]
    rows = ab.summarise(a, b, a_fast, b_fast)
    # `y` is missing from some rounds: left out rather than compared unpaired.
    assert [r[0] for r in rows] == ["x"]
    name, amin, amed, bmin, bmed, lo, hi, fa, fb = rows[0]
    assert (amin, amed, bmin, bmed) == (100.0, 200.0, 50.0, 100.0)
    # Paired ratios B/A per round: 0.5, 1.1, 0.5.
    assert (lo, hi) == (0.5, 330.0 / 300.0)
    # The fastest samples over every round that wrote one.
    assert (fa, fb) == (80.0, 40.0)


def test_fastest_sample_is_read_from_criterion_s_sample_files(tmp_path):
    d = tmp_path / "flights_1s" / "lanes_w8" / "new"
    d.mkdir(parents=True)
    (d / "sample.json").write_text('{"iters": [1.0, 2.0, 4.0], "times": [30.0, 50.0, 120.0]}')
    # Per iteration 30, 25, 30; a benchmark without a file is left out.
    got = ab.fastest_samples(tmp_path, ["flights_1s/lanes_w8", "sim_1s/aero"])
    assert got == {"flights_1s/lanes_w8": 25.0}
