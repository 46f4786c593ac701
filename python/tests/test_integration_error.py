"""scripts/integration_error.py: the gap between a plan's flight and the
same plan flown at a finer step is the integration error: positive (another
step integrates differently), far below a millimetre, and zero at the
plan's own step."""

import importlib.util
from pathlib import Path

import arslrm_rs as ar

REPO = Path(__file__).parents[2]
spec = importlib.util.spec_from_file_location("integration_error", REPO / "scripts" / "integration_error.py")
ie = importlib.util.module_from_spec(spec)
spec.loader.exec_module(ie)


def test_the_gap_is_the_integration_error(bridge):
    plan = ar.plan(bridge.with_values({"planner.iterations": 600}), planner="mp-arm", seed=3)
    uav, arm = ie.gaps(plan, 10)
    assert 0 < uav < 1e-9 and 0 < arm < 1e-9, (uav, arm)
    assert ie.gaps(plan, 1) == (0.0, 0.0)
