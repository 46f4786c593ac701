"""scripts/section6.py: its variants are the bridge with exactly the values
it says changed, each a scenario the core loads."""

import importlib.util
import tomllib
from pathlib import Path

import arslrm_rs as ar

REPO = Path(__file__).parents[2]
SCRIPT = REPO / "scripts" / "section6.py"
spec = importlib.util.spec_from_file_location("section6", SCRIPT)
s6 = importlib.util.module_from_spec(spec)
spec.loader.exec_module(s6)


def test_every_variant_changes_what_it_names_and_nothing_else(tmp_path):
    base_text = (REPO / "scenarios" / "bridge.toml").read_text()
    base = tomllib.loads(base_text)
    assert s6.VARIANTS[0][2] == {}, "the first variant is the defaults"
    for name, _, changes in s6.VARIANTS + [("w", "", {"objective": {"p1": 10.0, "p2": 1.0}})]:
        text = s6.variant_text(base_text, changes)
        got = tomllib.loads(text)
        for table in set(got) | set(base):
            want = dict(base.get(table, {})) if isinstance(base.get(table, {}), dict) else base[table]
            if isinstance(want, dict):
                want.update(changes.get(table, {}))
            assert got[table] == want, (name, table)
        # The core reads it, with the changed values.
        path = tmp_path / "v.toml"
        path.write_text(text)
        scn = ar.Scenario.load(path)
        for table in ("planner", "objective"):
            for k, v in changes.get(table, {}).items():
                assert getattr(scn, table)[k] == v, (name, table, k)


def test_a_key_already_in_a_table_is_replaced_not_repeated():
    text = s6.variant_text('a = 1\n[planner]\niterations = 2000   # note\nseed = 3\n',
                           {"planner": {"iterations": 8000, "batch": 16}, "controller": {"poles_z": [1.0, 2.0, 3.0]}})
    assert text.count("iterations") == 1
    got = tomllib.loads(text)
    assert got == {"a": 1, "planner": {"iterations": 8000, "seed": 3, "batch": 16},
                   "controller": {"poles_z": [1.0, 2.0, 3.0]}}
