#!/usr/bin/env python3
"""Smoke test of an installed arslrm_rs wheel where no Rust exists: run by
scripts/test-all with a PATH that has no cargo or rustc, from a venv that has
only the wheel and its dependencies. Plans the bridge, flies it, exports it.

    wheel_smoke.py SCENARIOS_DIR
"""

import shutil
import sys
from pathlib import Path

import arslrm_rs as a

for tool in ("cargo", "rustc", "maturin"):
    assert shutil.which(tool) is None, f"{tool} is on PATH: not a machine without Rust"
here = Path(a.__file__).resolve()
assert "site-packages" in here.parts, f"arslrm_rs imported from {here}, not from the installed wheel"

scn = a.Scenario.load(Path(sys.argv[1]) / "bridge.toml")
plan = a.plan(scn, planner="ada", seed=1)
assert plan.solved and not plan.execution["collided"], plan
same = a.Plan.from_json(plan.to_json())
assert same.to_json() == plan.to_json()
sp = plan.trajectory(rate=10.0, frame="ned", pandas=False)
assert len(sp["t"]) > 10 and sp["t"][0] == 0.0
assert plan.export("px4", rate=10.0).startswith(b"timestamp,position[0]")
print(f"wheel ok: {here.parent}, {plan!r}")
